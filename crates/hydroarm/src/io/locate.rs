//! Where in the file a field is: line numbers and dotted field paths for error messages.
//!
//! Field paths name tables and keys as a reader sees them, with 1-based indices for arrays:
//! `link[2].cylinders[1].diameter`, `model.name`, `tool`. For a file that parses as TOML the
//! positions come from the parser's spans (exact for inline tables and multi-line arrays);
//! for one that does not, a line scan of the table headers stands in.

use std::ops::Range;

use toml::de::{DeTable, DeValue};
use toml::Spanned;

use crate::error::Error;

/// The table a header line opens: `(name, is an array of tables)`.
fn header(line: &str) -> Option<(String, bool)> {
    let t = line.trim();
    if let Some(rest) = t.strip_prefix("[[") {
        return rest.split("]]").next().map(|n| (n.trim().to_string(), true));
    }
    if let Some(rest) = t.strip_prefix('[') {
        return rest.split(']').next().map(|n| (n.trim().to_string(), false));
    }
    None
}

/// The key a `key = value` line sets.
fn key_of(line: &str) -> Option<&str> {
    let t = line.trim_start();
    if t.starts_with('#') || t.starts_with('[') {
        return None;
    }
    t.split_once('=').map(|(k, _)| k.trim().trim_matches('"'))
}

/// 1-based line of byte `offset`.
fn line_of(text: &str, offset: usize) -> usize {
    let end = offset.min(text.len());
    text.as_bytes()[..end].iter().filter(|&&b| b == b'\n').count() + 1
}

/// Text safe for a one-line message: control characters (a newline in a quoted key, say)
/// are written as escapes.
pub fn one_line(s: &str) -> String {
    if s.chars().any(char::is_control) {
        s.chars().map(|c| if c.is_control() { c.escape_default().to_string() } else { c.to_string() }).collect()
    } else {
        s.to_string()
    }
}

/// The dotted field path at a 1-based line, from the table headers above it (used when the
/// text is not valid TOML, so that no parse tree is at hand).
pub(crate) fn field_at(text: &str, line: usize) -> String {
    let lines: Vec<&str> = text.lines().collect();
    let mut table = String::new();
    let mut index = 0;
    let mut counts = std::collections::HashMap::<String, usize>::new();
    for l in lines.iter().take(line.saturating_sub(1)) {
        if let Some((name, array)) = header(l) {
            if array {
                let c = counts.entry(name.clone()).or_default();
                *c += 1;
                index = *c;
            } else {
                index = 0;
            }
            table = name;
        }
    }
    let here = lines.get(line.saturating_sub(1)).copied().unwrap_or("");
    if let Some((name, array)) = header(here) {
        let c = counts.get(&name).copied().unwrap_or(0) + usize::from(array);
        return if array { format!("{name}[{c}]") } else { name };
    }
    let prefix = if index > 0 { format!("{table}[{index}]") } else { table };
    match (key_of(here), prefix.is_empty()) {
        (Some(k), true) => k.to_string(),
        (Some(k), false) => format!("{prefix}.{k}"),
        (None, _) => prefix,
    }
}

fn contains(span: &Range<usize>, offset: usize) -> bool {
    span.contains(&offset) || (span.is_empty() && span.start == offset)
}

/// The deepest field whose key or value spans `offset`, as a path; `None` if none does.
/// Tables opened by a header span only their header, so every branch is searched.
fn path_at(value: &Spanned<DeValue<'_>>, offset: usize, path: &str, depth: usize) -> Option<(usize, String)> {
    let here = contains(&value.span(), offset).then(|| (depth, path.to_string()));
    let below = match value.get_ref() {
        DeValue::Table(t) => t
            .iter()
            .filter_map(|(k, v)| {
                let p =
                    if path.is_empty() { one_line(k.get_ref()) } else { format!("{path}.{}", one_line(k.get_ref())) };
                let at_key = contains(&k.span(), offset).then(|| (depth + 1, p.clone()));
                path_at(v, offset, &p, depth + 1).into_iter().chain(at_key).max_by_key(|(d, _)| *d)
            })
            .max_by_key(|(d, _)| *d),
        DeValue::Array(a) => a
            .iter()
            .enumerate()
            .filter_map(|(i, v)| path_at(v, offset, &format!("{path}[{}]", i + 1), depth + 1))
            .max_by_key(|(d, _)| *d),
        _ => None,
    };
    below.into_iter().chain(here).max_by_key(|(d, _)| *d)
}

/// One step of a field path: a key, then 1-based indices into arrays.
fn steps(field: &str) -> Vec<(&str, Vec<usize>)> {
    field
        .split('.')
        .map(|part| {
            let mut pieces = part.split('[');
            let key = pieces.next().unwrap_or("");
            let idx = pieces.filter_map(|p| p.trim_end_matches(']').parse::<usize>().ok()).collect();
            (key, idx)
        })
        .collect()
}

/// The byte offset of a field path in the parse tree: the key of the deepest step found (or
/// the element, for an index), so that a missing key points at its table.
fn offset_of(doc: &Spanned<DeTable<'_>>, field: &str) -> Option<usize> {
    let mut table: &DeTable<'_> = doc.get_ref();
    let mut found = None;
    for (key, indices) in steps(field) {
        let Some((k, mut v)) = table.get_key_value(key) else { break };
        found = Some(k.span().start);
        for i in indices {
            match v.get_ref() {
                DeValue::Array(a) if i >= 1 && i <= a.len() => {
                    v = &a[i - 1];
                    found = Some(v.span().start);
                }
                _ => break,
            }
        }
        match v.get_ref() {
            DeValue::Table(t) => table = t,
            _ => break,
        }
    }
    found
}

/// The 1-based line of a dotted field path such as `link[2].cylinders[1].diameter` (or of
/// the nearest enclosing table or key the file has).
pub fn field_line(text: &str, field: &str) -> Option<usize> {
    let doc = DeTable::parse(text).ok()?;
    offset_of(&doc, field).map(|o| line_of(text, o))
}

/// Levenshtein distance.
fn distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = (row[j] + 1).min(cur + 1).min(prev + usize::from(ca != *cb));
            prev = cur;
        }
    }
    row[b.len()]
}

/// The nearest of `candidates` to `word`, if it is close enough to be a typo.
pub fn nearest<'a>(word: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    candidates
        .into_iter()
        .map(|c| (distance(word, c), c))
        .filter(|(d, c)| *d <= 2.max(c.len() / 3) && *d < word.chars().count())
        .min()
        .map(|(_, c)| c)
}

/// The key of a path's last step: `cylinders` for `link[2].cylinders[1]`.
fn last_key(field: &str) -> &str {
    let last = field.rsplit('.').next().unwrap_or("");
    last.split('[').next().unwrap_or(last)
}

/// Words between backticks in a serde message.
fn backticked(msg: &str) -> Vec<&str> {
    msg.split('`').skip(1).step_by(2).collect()
}

/// A serde message in the words of the model file: "expected WHAT, got WHAT".
pub(crate) fn reword(raw: &str) -> String {
    if let Some(rest) = raw.strip_prefix("invalid type: ") {
        if let Some((got, expected)) = rest.split_once(", expected ") {
            let expected = match expected {
                "f64" => "a number",
                "usize" | "u64" | "i64" => "an integer",
                "a string" | "string" => "a string",
                "a sequence" => "an array",
                other => other,
            };
            let got = match got {
                "map" => "a table",
                "sequence" => "an array",
                other => other,
            };
            let got = match got.split_once(' ') {
                Some(("floating", rest)) => {
                    format!("the number {}", rest.trim_start_matches("point ").trim_matches('`'))
                }
                Some(("integer", n)) => format!("the integer {}", n.trim_matches('`')),
                Some(("string", s)) => format!("the string {s}"),
                Some(("boolean", b)) => format!("the boolean {}", b.trim_matches('`')),
                _ => got.to_string(),
            };
            return format!("expected {expected}, got {got}");
        }
    }
    if let Some(rest) = raw.strip_prefix("invalid length ") {
        if let Some((got, expected)) = rest.split_once(", expected ") {
            return format!("expected {expected}, got {got} elements");
        }
    }
    if raw.starts_with("unknown variant") {
        if let Some((bad, allowed)) = backticked(raw).split_first() {
            let allowed: Vec<String> = allowed.iter().map(|a| format!("{a:?}")).collect();
            return format!("unknown value {bad:?} (expected {})", allowed.join(", "));
        }
    }
    if raw.contains("untagged enum GravitySpec") {
        return "expected a number (m/s², along -z of the base) or an array [gx, gy, gz]".into();
    }
    if raw.contains("untagged enum CdSpec") {
        return "expected a number or \"dnv\"".into();
    }
    if raw.contains("untagged enum PerJoint") {
        return "expected a number (every joint) or an array of numbers (one per joint)".into();
    }
    if raw.contains("untagged enum PerAxis") {
        return "expected a number (every axis) or an array of six numbers [x, y, z, roll, pitch, yaw]".into();
    }
    if raw.contains("untagged enum Matrix6") {
        return "expected six numbers (the diagonal) or six rows of six numbers".into();
    }
    raw.to_string()
}

/// Turn a TOML/serde error into a one-line model error with file, line and field. The field
/// path names the key; the message says what is wrong with it and does not repeat it.
pub fn toml_error(text: &str, file: &str, e: &toml::de::Error) -> Error {
    let span = e.span();
    let line = span.as_ref().map(|s| line_of(text, s.start));
    let mut field = match (&span, DeTable::parse(text)) {
        (Some(s), Ok(doc)) => {
            let root = Spanned::new(doc.span(), DeValue::Table(doc.into_inner()));
            path_at(&root, s.start, "", 0).map(|(_, p)| p).unwrap_or_default()
        }
        (Some(_), Err(_)) => line.map(|l| field_at(text, l)).unwrap_or_default(),
        (None, _) => String::new(),
    };
    let raw = e.message().trim();
    let message = if let Some(rest) = raw.strip_prefix("unknown field") {
        let words = backticked(rest);
        match words.split_first() {
            Some((bad, known)) => {
                // the span is the key's own (the path ends with it) or its table's
                if last_key(&field) != one_line(bad) {
                    field = if field.is_empty() { bad.to_string() } else { format!("{field}.{bad}") };
                }
                match nearest(bad, known.iter().copied()) {
                    Some(k) => format!("unknown key (did you mean `{k}`?)"),
                    None => format!("unknown key (known keys: {})", known.join(", ")),
                }
            }
            None => raw.replace('\n', " "),
        }
    } else if let Some(rest) = raw.strip_prefix("missing field") {
        let key = backticked(rest).first().copied().unwrap_or("").to_string();
        if !key.is_empty() {
            field = if field.is_empty() { key } else { format!("{field}.{key}") };
        }
        "required, but missing".to_string()
    } else if let Some(hint) = line.and_then(|l| text.lines().nth(l - 1)).and_then(numpy_repr) {
        hint
    } else {
        reword(&raw.replace('\n', " "))
    };
    Error::Model { file: file.into(), line, field: one_line(&field), message: one_line(&message) }
}

/// What is wrong with a value written as Python prints a NumPy number (`np.float64(1.0)`,
/// what `str()` of a list of NumPy scalars gives since NumPy 2): the words for it, if the
/// line holds one.
fn numpy_repr(line: &str) -> Option<String> {
    let start = ["np.", "numpy."].iter().filter_map(|p| line.find(p)).min()?;
    let rest = &line[start..];
    let open = rest.find('(')?;
    let name = &rest[..open];
    let known = ["float", "int", "uint", "bool", "str"];
    let kind = name.rsplit('.').next().unwrap_or("");
    if !known.iter().any(|k| kind.starts_with(k)) {
        return None;
    }
    let close = rest[open..].find(')')? + open;
    let inner = rest[open + 1..close].trim();
    Some(format!(
        "`{}` is how Python prints a NumPy number, not a TOML value: write the number itself, `{inner}` \
         (convert with float() before formatting)",
        &rest[..=close]
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numpy_printouts_are_named() {
        let text = "[model]\nname = \"x\"\n\n[[link]]\nmass = np.float64(1.0)\n";
        let e = toml::from_str::<crate::io::FileSchema>(text).unwrap_err();
        let shown = toml_error(text, "arm.toml", &e).to_string();
        assert!(shown.starts_with("arm.toml:5: "), "{shown}");
        assert!(shown.contains("`np.float64(1.0)` is how Python prints a NumPy number") && shown.contains("`1.0`"), "{shown}");
        assert_eq!(numpy_repr("com = [np.float64(0.1), 0.0, 0.0]").as_deref().map(|m| m.contains("`0.1`")), Some(true));
        assert_eq!(numpy_repr("name = \"np.linalg\""), None);
    }

    #[test]
    fn fields_and_lines() {
        let text = "[model]\nname = \"x\"\n\n[[link]]\nmass = 1\n\n[[link]]\n# c\nmass = -1\ninertia = 3\n\
                    cylinders = [\n  { from = [0, 0, 0], to = [1, 0, 0], diameter = 0.1 },\n  { from = [0, 0, 0],\n    diameter = 0.2 },\n]\n";
        assert_eq!(field_line(text, "link[2].mass"), Some(9));
        assert_eq!(field_line(text, "link[1].mass"), Some(5));
        assert_eq!(field_line(text, "model.name"), Some(2));
        assert_eq!(field_line(text, "link[2].com"), Some(7), "a missing key points at its table");
        assert_eq!(field_line(text, "link[2].cylinders[2].diameter"), Some(14));
        assert_eq!(field_line(text, "link[2].cylinders[2].to"), Some(13));
        assert_eq!(field_line(text, "link[2].cylinders[1].diameter"), Some(12));
        assert_eq!(field_line(text, "link"), Some(4));
        assert_eq!(field_line(text, "payload.mass"), None);
        assert_eq!(field_at(text, 10), "link[2].inertia");
        assert_eq!(field_at(text, 2), "model.name");
        assert_eq!(nearest("mas", ["name", "mass", "com"]), Some("mass"));
        assert_eq!(nearest("zzzzzz", ["name", "mass"]), None);
    }

    #[test]
    fn spans_to_paths() {
        let text = "[model]\nname = \"x\"\n[[link]]\nmass = 1\n[[link]]\ncylinders = [{ from = [0, 0, 0], d = 1 }]\n";
        let doc = DeTable::parse(text).unwrap();
        let root = Spanned::new(doc.span(), DeValue::Table(doc.into_inner()));
        let at = |needle: &str| path_at(&root, text.find(needle).unwrap(), "", 0).map(|(_, p)| p);
        assert_eq!(at("d = 1").as_deref(), Some("link[2].cylinders[1].d"));
        assert_eq!(at("0, 0]").as_deref(), Some("link[2].cylinders[1].from[2]"));
        assert_eq!(at("mass").as_deref(), Some("link[1].mass"));
        assert_eq!(at("\"x\"").as_deref(), Some("model.name"));
        assert_eq!(one_line("a\nb"), "a\\nb");
    }
}
