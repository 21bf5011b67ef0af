//! Every text of the model file (strings and keys, at any depth) must be text that XML 1.0 can
//! carry: names, the description, expressions and parameter names reach modelDescription.xml.
//! Refused at parse time, naming the field, instead of when the XML is rendered.

use super::convert::{bad, Bad};
use toml::Value;

/// The first character XML 1.0 cannot carry (Char production: tab, LF, CR, U+0020..U+D7FF,
/// U+E000..U+FFFD, U+10000..; Rust `char` has no surrogates), with its 0-based char index.
pub fn xml_illegal_char(s: &str) -> Option<(usize, char)> {
    s.chars().enumerate().find(|&(_, c)| {
        (c < ' ' && !matches!(c, '\t' | '\n' | '\r')) || c == '\u{FFFE}' || c == '\u{FFFF}'
    })
}

fn refuse(field: &str, what: &str, at: usize, c: char) -> Result<(), Bad> {
    bad(
        field,
        format!(
            "{what} contains the character U+{:04X} at character {at}, which XML 1.0 cannot carry \
             (this text reaches modelDescription.xml); remove it",
            c as u32
        ),
    )
}

fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_string()
    } else {
        format!("{path}.{key}")
    }
}

fn walk(v: &Value, path: &str) -> Result<(), Bad> {
    match v {
        Value::String(s) => match xml_illegal_char(s) {
            Some((at, c)) => refuse(path, "the text", at, c),
            None => Ok(()),
        },
        Value::Array(items) => items
            .iter()
            .enumerate()
            .try_for_each(|(k, x)| walk(x, &format!("{path}[{k}]"))),
        Value::Table(t) => table(t, path),
        _ => Ok(()),
    }
}

fn table(t: &toml::Table, path: &str) -> Result<(), Bad> {
    for (key, v) in t {
        if let Some((at, c)) = xml_illegal_char(key) {
            let field = if path.is_empty() { "toml" } else { path };
            return refuse(field, "a key", at, c);
        }
        walk(v, &join(path, key))?;
    }
    Ok(())
}

/// Checks every string and key of the file's text (already known to be valid TOML).
pub(super) fn check(text: &str) -> Result<(), Bad> {
    match text.parse::<toml::Table>() {
        Ok(t) => table(&t, ""),
        // Cannot happen after a successful typed parse; the typed parse reported syntax errors.
        Err(_) => Ok(()),
    }
}
