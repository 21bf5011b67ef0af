//! Name the field of a TOML/serde error from its byte span: "rules[1].A", "design.lambda".
//! A heuristic over the file text (table headers and `key =` lines); "toml" when it cannot tell.

use std::ops::Range;

/// 1-based line and column of a byte offset.
pub(super) fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let offset = floor_char_boundary(text, offset.min(text.len()));
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

fn floor_char_boundary(text: &str, mut i: usize) -> usize {
    while i > 0 && !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// `[name]` or `[[name]]` on a line of its own (not a row of a multi-line matrix).
fn header(line: &str) -> Option<(&str, bool)> {
    let l = line.split('#').next().unwrap_or("").trim();
    let (inner, array) = if let Some(x) = l.strip_prefix("[[").and_then(|x| x.strip_suffix("]]")) {
        (x.trim(), true)
    } else if let Some(x) = l.strip_prefix('[').and_then(|x| x.strip_suffix(']')) {
        (x.trim(), false)
    } else {
        return None;
    };
    let ok = inner.starts_with(|c: char| c.is_ascii_alphabetic() || c == '_')
        && inner
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == '.');
    ok.then_some((inner, array))
}

/// The bare key of a `key = value` line.
fn key_of(line: &str) -> Option<&str> {
    let (k, _) = line.split_once('=')?;
    let k = k.trim();
    let ok = !k.is_empty()
        && k.chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    ok.then_some(k)
}

/// The table path ("design", "rules[1]") in force at `line_no` (0-based), and whether `line_no`
/// is that table's header line.
fn table_at(lines: &[&str], line_no: usize) -> (String, bool) {
    let mut path = String::new();
    let mut counts: Vec<(String, usize)> = Vec::new();
    let mut is_header = false;
    for (k, l) in lines.iter().enumerate().take(line_no + 1) {
        if let Some((name, array)) = header(l) {
            path = if array {
                let c = match counts.iter_mut().find(|(n, _)| n == name) {
                    Some((_, c)) => {
                        *c += 1;
                        *c
                    }
                    None => {
                        counts.push((name.to_string(), 0));
                        0
                    }
                };
                format!("{name}[{c}]")
            } else {
                name.to_string()
            };
            is_header = k == line_no;
        }
    }
    (path, is_header)
}

fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_string()
    } else {
        format!("{path}.{key}")
    }
}

/// Field named by an error at `span`; `missing` is the field name of a "missing field" error.
pub(super) fn field_at(text: &str, span: Option<Range<usize>>, missing: Option<&str>) -> String {
    let Some(span) = span else {
        return missing.map_or_else(|| "toml".to_string(), str::to_string);
    };
    let lines: Vec<&str> = text.split('\n').collect();
    let (line, _) = line_col(text, span.start);
    let line_no = line.saturating_sub(1).min(lines.len().saturating_sub(1));
    let (table, on_header) = table_at(&lines, line_no);
    if let Some(m) = missing {
        // serde reports a missing field on the table that lacks it; the top level spans all.
        let whole = span.start == 0 && span.end >= text.trim_end().len();
        return join(if whole { "" } else { &table }, m);
    }
    if on_header {
        return if table.is_empty() {
            "toml".into()
        } else {
            table
        };
    }
    // The key of this line, or of the line a multi-line value started on.
    for l in lines[..=line_no].iter().rev() {
        if header(l).is_some() {
            break;
        }
        if let Some(k) = key_of(l) {
            return join(&table, k);
        }
    }
    if table.is_empty() {
        "toml".into()
    } else {
        table
    }
}

/// 1-based line where `field` ("rules[1].A", "design.lambda", "C") is written, if it can be
/// found: the inverse of [`field_at`] for the errors found after parsing.
pub(super) fn line_of(text: &str, field: &str) -> Option<usize> {
    let lines: Vec<&str> = text.split('\n').collect();
    let mut parts = field.split('.');
    let first = parts.next()?;
    let second = parts.next();
    let bare = |s: &str| s.split('[').next().unwrap_or(s).to_string();
    // `name[k]` of an array of tables: its k-th header.
    let (table, nth) = match first.split_once('[') {
        Some((t, rest)) => (
            t.to_string(),
            rest.trim_end_matches(']').parse::<usize>().ok(),
        ),
        None => (first.to_string(), None),
    };
    let header_line = |name: &str, nth: usize| {
        lines
            .iter()
            .enumerate()
            .filter(|(_, l)| header(l).is_some_and(|(n, _)| n == name))
            .nth(nth)
            .map(|(k, _)| k)
    };
    let key_line = |from: usize, key: &str| {
        lines
            .iter()
            .enumerate()
            .skip(from)
            .take_while(|(k, l)| *k == from || header(l).is_none())
            .find(|(_, l)| key_of(l) == Some(key))
            .map(|(k, _)| k)
    };
    let found = match (second, header_line(&table, nth.unwrap_or(0))) {
        // A key inside a table.
        (Some(key), Some(h)) => key_line(h, &bare(key)).or(Some(h)),
        (None, Some(h)) => Some(h),
        // A top-level key ("C", "states[1]").
        (None, None) => key_line(0, &bare(first)),
        (Some(_), None) => None,
    };
    found.map(|k| k + 1)
}
