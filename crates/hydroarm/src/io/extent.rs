//! How much a model file may hold, checked before it is parsed.
//!
//! A TOML parser builds the whole document before the schema sees its first key, and a
//! value costs a parse tree node of tens of bytes: a 10 MB file of short numbers is some
//! five million values, a gigabyte of tree and seconds of work, before "unknown key" or
//! "expected a number" can be said. So a scan over the lexer's tokens (no tree, nothing
//! allocated per token) counts first what the document holds — the values in each array,
//! all the values, the keys — and refuses a file past a stated limit with the line and the
//! field where it crosses it. A real arm's file holds a few thousand values.

use toml_parser::lexer::TokenKind;
use toml_parser::Source;

use super::locate;
use crate::error::Error;

/// How much a file may hold.
#[derive(Clone, Copy, Debug)]
pub struct Limits {
    /// The most values one array may hold.
    pub array: usize,
    /// The most values (in arrays, and the keys' own) a file may hold.
    pub values: usize,
    /// The most keys a file may set.
    pub keys: usize,
}

/// The limits of a model file: an array of 100,000 values (an inline waypoint trajectory of
/// 100,000 samples), a million values, 100,000 keys.
pub const LIMITS: Limits = Limits { array: 100_000, values: 1_000_000, keys: 100_000 };

/// What a file holds, as far as the scan tells: where its long arrays of plain values are
/// (no table in them, at least [`LONG_ARRAY`] bytes), outermost first, as the byte offsets of
/// their `[` and `]`.
#[derive(Debug, Default)]
pub struct Extent {
    plain: Vec<(usize, usize)>,
}

/// An array this long (bytes) or longer is left out of the skeleton; a real model file's
/// arrays (a point, a 6×6 matrix, a value per joint) are far shorter, and stay in it with
/// their values, so that the schema reads them as it reads the file.
const LONG_ARRAY: usize = 4096;

/// Below this many bytes of long arrays a file is parsed as it is (see [`Extent::skeleton`]).
const SKELETON_GAIN: usize = 64 * 1024;

impl Extent {
    /// The file without the values of its long arrays — each emptied but for its line
    /// breaks, so every key keeps its line — if that drops at least [`SKELETON_GAIN`] bytes.
    /// It has every key of the file, in the same tables and order, so the schema finds an
    /// unknown key in it as in the file, without building a parse tree of those values first.
    /// (Any other fault it shows may be the emptying's: only an unknown key is taken from it.)
    pub fn skeleton(&self, text: &str) -> Option<String> {
        let mut out = String::with_capacity(text.len().min(1 << 16));
        let (mut at, mut dropped) = (0usize, 0usize);
        for &(start, end) in &self.plain {
            if start < at {
                continue; // inside an array already emptied
            }
            out.push_str(&text[at..=start]);
            let inner = &text[start + 1..end];
            out.extend(inner.chars().filter(|&c| c == '\n'));
            dropped += inner.len();
            at = end;
        }
        if dropped < SKELETON_GAIN {
            return None;
        }
        out.push_str(&text[at..]);
        Some(out)
    }
}

/// What a value nests in.
enum Frame {
    /// An array: its values so far, where it opens, whether a value comes next (after `[` or
    /// `,`: a float's `.` and its digits are more tokens of one value), and whether a table
    /// is in it (at any depth).
    Array { values: usize, start: usize, next: bool, tables: bool },
    /// An inline table.
    Table,
}

/// Refuse `text` (labelled `file`) if it holds more than [`LIMITS`]. Faults of TOML itself
/// are left to the parser: the scan only counts.
pub fn check(text: &str, file: &str) -> Result<Extent, Error> {
    check_within(text, file, LIMITS)
}

/// [`check`] against `limits`.
pub fn check_within(text: &str, file: &str, limits: Limits) -> Result<Extent, Error> {
    let mut extent = Extent::default();
    let Limits { array: max_array, values: max_values, keys: max_keys } = limits;
    let mut stack: Vec<Frame> = vec![];
    let (mut values, mut keys) = (0usize, 0usize);
    // in a key's value (after `=`, until it ends); in a table header (`[a.b]`, to the newline)
    let (mut in_value, mut in_header) = (false, false);
    let fault = |offset: usize, message: String| {
        let line = text.as_bytes()[..offset.min(text.len())].iter().filter(|&&b| b == b'\n').count() + 1;
        Error::Model { file: file.into(), line: Some(line), field: locate::one_line(&locate::field_at(text, line)), message }
    };
    for token in Source::new(text).lex() {
        let kind = token.kind();
        let at = token.span().start();
        match kind {
            TokenKind::Eof => break,
            TokenKind::Whitespace | TokenKind::Comment => continue,
            TokenKind::Newline => {
                in_header = false;
                if stack.is_empty() {
                    in_value = false;
                }
                continue;
            }
            _ if in_header => continue,
            _ => {}
        }
        // a value where the innermost array expects one
        if let Some(Frame::Array { values: n, next, .. }) = stack.last_mut() {
            if *next && !matches!(kind, TokenKind::Comma | TokenKind::RightSquareBracket) {
                *n += 1;
                *next = false;
                values += 1;
            }
        }
        match kind {
            TokenKind::LeftSquareBracket if stack.is_empty() && !in_value => in_header = true,
            TokenKind::LeftSquareBracket => stack.push(Frame::Array { values: 0, start: at, next: true, tables: false }),
            TokenKind::LeftCurlyBracket => {
                for frame in stack.iter_mut() {
                    if let Frame::Array { tables, .. } = frame {
                        *tables = true;
                    }
                }
                stack.push(Frame::Table);
            }
            TokenKind::RightSquareBracket | TokenKind::RightCurlyBracket => {
                if let Some(Frame::Array { start, tables: false, .. }) = stack.pop() {
                    if at - start >= LONG_ARRAY {
                        extent.plain.push((start, at));
                    }
                }
                if stack.is_empty() {
                    in_value = false;
                }
            }
            TokenKind::Comma => {
                if let Some(Frame::Array { next, .. }) = stack.last_mut() {
                    *next = true;
                }
            }
            TokenKind::Equals => {
                keys += 1;
                if keys > max_keys {
                    return Err(fault(at, format!("the file sets more than {max_keys} keys: no model file needs so many")));
                }
                if stack.is_empty() {
                    in_value = true;
                }
            }
            _ if stack.is_empty() && in_value => {
                // a key's scalar value
                values += 1;
                in_value = false;
            }
            _ => {}
        }
        if let Some(Frame::Array { values: n, start, .. }) = stack.last() {
            if *n > max_array {
                return Err(fault(*start, format!("an array of more than {max_array} values: no model file needs one")));
            }
        }
        if values > max_values {
            return Err(fault(at, format!("the file holds more than {max_values} values: no model file needs so many")));
        }
    }
    // outermost first: an array closes after those inside it
    extent.plain.sort_unstable();
    Ok(extent)
}

#[cfg(test)]
mod tests {
    use super::*;

    const DOC: &str = "# a comment [1, 2, 3]\n\
        [model]\nname = \"a, [b]\"\n\n\
        [[joints]]\nx = [1.5, -2e3, [3, 4], {b = [5, 6, 7]}, 'q,']\n\
        y.z = { w = 1, v = [inf, nan] }\n\
        t = 1979-05-27T07:32:00\n";

    fn limits(array: usize, values: usize, keys: usize) -> Limits {
        Limits { array, values, keys }
    }

    #[test]
    fn it_counts_values_and_keys_as_toml_has_them() {
        // x: 5 values (a float's `.` and digits are one), its inner arrays 2 and 3; the
        // values: name, x's 5 + 2 + 3, v's 2, t: 14 values in all; keys: name, x, b, y.z, w,
        // v, t
        check_within(DOC, "d.toml", limits(5, 14, 7)).unwrap();
        let e = check_within(DOC, "d.toml", limits(4, 14, 7)).unwrap_err().to_string();
        assert_eq!(e, "d.toml:6: joints[1].x: an array of more than 4 values: no model file needs one");
        let e = check_within(DOC, "d.toml", limits(5, 13, 7)).unwrap_err().to_string();
        assert!(e.starts_with("d.toml:8: joints[1].t: the file holds more than 13 values"), "{e}");
        let e = check_within(DOC, "d.toml", limits(5, 14, 6)).unwrap_err().to_string();
        assert!(e.starts_with("d.toml:8: joints[1].t: the file sets more than 6 keys"), "{e}");
    }

    #[test]
    fn the_skeleton_empties_long_arrays_and_keeps_every_line() {
        let long = |n: usize, sep: &str| (0..n).map(|k| format!("{k}.5")).collect::<Vec<_>>().join(sep);
        let text = format!("a = [{}]\nb = 2\n[t]\nc = [1, [2, 3]]\nd = [\n{}\n]\ne = [{{f = [{}]}}]\n", long(20_000, ", "), long(3, ",\n"), long(20_000, ","));
        let skeleton = check(&text, "s.toml").unwrap().skeleton(&text).unwrap();
        // the short arrays stay; the long ones are emptied, the one in a table too
        assert_eq!(skeleton, "a = []\nb = 2\n[t]\nc = [1, [2, 3]]\nd = [\n0.5,\n1.5,\n2.5\n]\ne = [{f = []}]\n");
        assert_eq!(skeleton.lines().count(), text.lines().count());
        // short arrays alone: nothing to gain, no skeleton
        assert!(check("a = [1, 2]\n", "s.toml").unwrap().skeleton("a = [1, 2]\n").is_none());
        // a long multi-line array keeps its line breaks
        let text = format!("[junk]\nx = [\n{}\n]\ny = 1\n", long(20_000, ",\n"));
        let skeleton = check(&text, "s.toml").unwrap().skeleton(&text).unwrap();
        assert_eq!(skeleton.lines().count(), text.lines().count());
        assert!(skeleton.ends_with("]\ny = 1\n") && skeleton.len() < 25_000);
    }

    #[test]
    fn an_unknown_key_past_a_long_array_reads_as_from_the_whole_file() {
        let base = crate::io::BUILTIN.iter().find(|(n, _)| *n == "lin2010").unwrap().1;
        for tail in ["\n[junk]\nx = [", "\n[[link]]\nmas = 1\nx = ["] {
            let text = format!("{base}{tail}{}]\n", vec!["1.5"; 50_000].join(","));
            // the skeleton alone says it (the values of the long array never parsed)
            let skeleton = check(&text, "big.toml").unwrap().skeleton(&text).expect("a long array");
            let early = toml::from_str::<super::super::FileSchema>(&skeleton).unwrap_err();
            assert!(early.message().starts_with("unknown field"), "{}", early.message());
            let got = crate::io::load_str(&text, "big.toml").unwrap_err().to_string();
            let whole = toml::from_str::<super::super::FileSchema>(&text).unwrap_err();
            let want = super::super::locate::toml_error(&text, "big.toml", &whole).to_string();
            assert_eq!(got, want);
            assert!(got.contains("unknown key"), "{got}");
        }
        // a long array that belongs: the file loads
        let n = 20_000;
        let t: Vec<String> = (0..n).map(|k| format!("{}", k as f64 * 1e-3)).collect();
        let q: Vec<String> = (0..n).map(|k| {
                let x = (k as f64 * 1e-3).sin() * 0.1;
                format!("[{x}, 0.0, {}]", -x)
            }).collect();
        let (head, rest) = base.split_at(base.find("[simulation.reference]").unwrap());
        let tail = &rest[rest.find("[simulation.controller]").unwrap()..];
        let text = format!("{head}[simulation.reference]\nkind = \"waypoints\"\nt = [{}]\nq = [{}]\n\n{tail}", t.join(", "), q.join(", "));
        assert!(check(&text, "w.toml").unwrap().skeleton(&text).is_some());
        crate::io::load_str(&text, "w.toml").unwrap();
        let doc = crate::io::parse_document(&text, "w.toml").unwrap();
        assert_eq!(doc["simulation"]["reference"]["t"].as_array().map(Vec::len), Some(n));
    }

    #[test]
    fn a_real_model_file_is_far_inside_the_limits() {
        for (name, text) in crate::io::BUILTIN {
            check_within(text, name, limits(1000, 20_000, 5_000)).unwrap();
        }
    }
}
