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

/// What a value nests in.
enum Frame {
    /// An array: its values so far, where it opens, and whether a value comes next (after
    /// `[` or `,`: a float's `.` and its digits are more tokens of one value).
    Array { values: usize, start: usize, next: bool },
    /// An inline table.
    Table,
}

/// Refuse `text` (labelled `file`) if it holds more than [`LIMITS`]. Faults of TOML itself
/// are left to the parser: the scan only counts.
pub fn check(text: &str, file: &str) -> Result<(), Error> {
    check_within(text, file, LIMITS)
}

/// [`check`] against `limits`.
pub fn check_within(text: &str, file: &str, limits: Limits) -> Result<(), Error> {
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
            TokenKind::LeftSquareBracket => stack.push(Frame::Array { values: 0, start: at, next: true }),
            TokenKind::LeftCurlyBracket => stack.push(Frame::Table),
            TokenKind::RightSquareBracket | TokenKind::RightCurlyBracket => {
                stack.pop();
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
    Ok(())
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
    fn a_real_model_file_is_far_inside_the_limits() {
        for (name, text) in crate::io::BUILTIN {
            check_within(text, name, limits(1000, 20_000, 5_000)).unwrap();
        }
    }
}
