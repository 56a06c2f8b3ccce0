//! Where in the file a field is: line numbers and dotted field paths for error messages.

use crate::error::Error;

/// The table a line belongs to: `(name, index among [[name]] tables, 1-based)`.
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
    text[..offset.min(text.len())].matches('\n').count() + 1
}

/// The dotted field path at a 1-based line: `link[2].mass`, `model.name`, `tool`.
fn field_at(text: &str, line: usize) -> String {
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
        .filter(|(d, c)| *d <= 2.max(c.len() / 3))
        .min()
        .map(|(_, c)| c)
}

/// Words between backticks in a serde message.
fn backticked(msg: &str) -> Vec<&str> {
    msg.split('`').skip(1).step_by(2).collect()
}

/// Turn a TOML/serde error into a one-line model error with file, line and field.
pub fn toml_error(text: &str, file: &str, e: &toml::de::Error) -> Error {
    let line = e.span().map(|s| line_of(text, s.start));
    let mut field = line.map(|l| field_at(text, l)).unwrap_or_default();
    let raw = e.message().trim().replace('\n', " ");
    let message = if let Some(rest) = raw.strip_prefix("unknown field") {
        let words = backticked(rest);
        match words.split_first() {
            Some((bad, known)) => {
                let hint = nearest(bad, known.iter().copied())
                    .map(|k| format!(" (did you mean `{k}`?)"))
                    .unwrap_or_else(|| format!(" (known keys: {})", known.join(", ")));
                format!("unknown key `{bad}`{hint}")
            }
            None => raw.clone(),
        }
    } else if let Some(rest) = raw.strip_prefix("missing field") {
        let key = backticked(rest).first().copied().unwrap_or("").to_string();
        if !key.is_empty() {
            field = if field.is_empty() { key.clone() } else { format!("{field}.{key}") };
        }
        format!("missing required key `{key}`")
    } else {
        raw.clone()
    };
    // the field path already names the key; drop a duplicated "link[1].mass.mass"
    Error::Model { file: file.into(), line, field, message }
}

/// The 1-based line of a dotted field path such as `link[2].cylinders[1].diameter`.
pub fn field_line(text: &str, field: &str) -> Option<usize> {
    let mut parts = field.split('.');
    let first = parts.next()?;
    let (table, index) = match first.split_once('[') {
        Some((t, i)) => (t, i.trim_end_matches(']').parse::<usize>().ok()?),
        None => (first, 0),
    };
    let key = parts.next().map(|k| k.split('[').next().unwrap_or(k));
    let mut seen = 0;
    let mut inside = false;
    let mut table_line = None;
    for (n, l) in text.lines().enumerate() {
        if let Some((name, array)) = header(l) {
            inside = false;
            if name == table {
                if array {
                    seen += 1;
                    inside = seen == index;
                } else {
                    inside = index == 0;
                }
                if inside {
                    table_line = Some(n + 1);
                }
            }
            continue;
        }
        if inside {
            if let (Some(k), Some(want)) = (key_of(l), key) {
                if k == want {
                    return Some(n + 1);
                }
            }
        }
    }
    table_line
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_and_lines() {
        let text = "[model]\nname = \"x\"\n\n[[link]]\nmass = 1\n\n[[link]]\n# c\nmass = -1\ninertia = 3\n";
        assert_eq!(field_line(text, "link[2].mass"), Some(9));
        assert_eq!(field_line(text, "link[1].mass"), Some(5));
        assert_eq!(field_line(text, "model.name"), Some(2));
        assert_eq!(field_line(text, "link[2].com"), Some(7));
        assert_eq!(field_at(text, 10), "link[2].inertia");
        assert_eq!(field_at(text, 2), "model.name");
        assert_eq!(nearest("mas", ["name", "mass", "com"]), Some("mass"));
        assert_eq!(nearest("zzzzzz", ["name", "mass"]), None);
    }
}
