//! Variable-name grammar (FMI 2.0 spec 2.2.9, the grammar fmpy checks) and XML-legal text.

use crate::info::NamingConvention;

/// Text that XML 1.0 can carry: no control characters except tab, LF, CR; no U+FFFE/U+FFFF.
pub(crate) fn check_xml_text(s: &str) -> Result<(), String> {
    match s.chars().find(|&c| {
        (c < ' ' && !matches!(c, '\t' | '\n' | '\r')) || c == '\u{FFFE}' || c == '\u{FFFF}'
    }) {
        Some(c) => Err(format!(
            "contains the character U+{:04X}, which XML 1.0 cannot carry",
            c as u32
        )),
        None => Ok(()),
    }
}

/// Checks a variable name against the naming convention.
pub(crate) fn check_name(name: &str, naming: NamingConvention) -> Result<(), String> {
    if name.is_empty() {
        return Err("empty name".into());
    }
    check_xml_text(name)?;
    match naming {
        NamingConvention::Flat => match name.chars().find(|c| matches!(c, '\r' | '\n' | '\t')) {
            Some(c) => Err(format!("flat names must not contain {c:?}")),
            None => Ok(()),
        },
        NamingConvention::Structured => {
            let mut p = Parser {
                s: name.as_bytes(),
                i: 0,
            };
            p.name().and_then(|_| {
                if p.i == p.s.len() {
                    Ok(())
                } else {
                    Err(p.err("unexpected character"))
                }
            })
        }
    }
}

/// name := identifier | "der(" identifier ("," unsignedInteger)? ")"
/// identifier := bname arrayIndices? ("." bname arrayIndices?)*
/// bname := nondigit (nondigit | digit)* | qname
/// arrayIndices := "[" unsignedInteger ("," unsignedInteger)* "]"
struct Parser<'a> {
    s: &'a [u8],
    i: usize,
}

impl Parser<'_> {
    fn err(&self, what: &str) -> String {
        format!("not a structured name: {what} at byte {}", self.i)
    }
    fn peek(&self) -> Option<u8> {
        self.s.get(self.i).copied()
    }
    fn eat(&mut self, c: u8) -> bool {
        if self.peek() == Some(c) {
            self.i += 1;
            true
        } else {
            false
        }
    }
    fn name(&mut self) -> Result<(), String> {
        if self.s.starts_with(b"der(") {
            self.i = 4;
            self.identifier()?;
            if self.eat(b',') {
                self.unsigned()?;
            }
            return if self.eat(b')') {
                Ok(())
            } else {
                Err(self.err("expected ')'"))
            };
        }
        self.identifier()
    }
    fn identifier(&mut self) -> Result<(), String> {
        loop {
            self.bname()?;
            if self.peek() == Some(b'[') {
                self.indices()?;
            }
            if !self.eat(b'.') {
                return Ok(());
            }
        }
    }
    fn bname(&mut self) -> Result<(), String> {
        match self.peek() {
            Some(b'\'') => self.qname(),
            Some(c) if c == b'_' || c.is_ascii_alphabetic() => {
                while self
                    .peek()
                    .is_some_and(|c| c == b'_' || c.is_ascii_alphanumeric())
                {
                    self.i += 1;
                }
                Ok(())
            }
            _ => Err(self.err("expected a letter, '_' or a quoted name")),
        }
    }
    fn qname(&mut self) -> Result<(), String> {
        const QCHAR: &[u8] = b"!#$%&()*+,-./:;<>=?@[]^{}|~ ";
        self.i += 1;
        let start = self.i;
        loop {
            match self.peek() {
                Some(b'\'') if self.i > start => {
                    self.i += 1;
                    return Ok(());
                }
                Some(b'\\') => {
                    self.i += 1;
                    match self.peek() {
                        Some(
                            b'\'' | b'"' | b'?' | b'\\' | b'a' | b'b' | b'f' | b'n' | b'r' | b't'
                            | b'v',
                        ) => self.i += 1,
                        _ => return Err(self.err("bad escape in quoted name")),
                    }
                }
                Some(c) if c == b'_' || c.is_ascii_alphanumeric() || QCHAR.contains(&c) => {
                    self.i += 1
                }
                _ => return Err(self.err("bad character in quoted name")),
            }
        }
    }
    fn indices(&mut self) -> Result<(), String> {
        self.i += 1;
        loop {
            self.unsigned()?;
            if self.eat(b']') {
                return Ok(());
            }
            if !self.eat(b',') {
                return Err(self.err("expected ',' or ']' (no spaces in indices)"));
            }
        }
    }
    fn unsigned(&mut self) -> Result<(), String> {
        let start = self.i;
        while self.peek().is_some_and(|c| c.is_ascii_digit()) {
            self.i += 1;
        }
        if self.i == start {
            Err(self.err("expected digits"))
        } else {
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn structured_grammar() {
        for ok in [
            "u",
            "x[1]",
            "K[1,2]",
            "a.b[3].c",
            "der(x)",
            "der(x[2],2)",
            "'quoted name'",
            "_y2",
        ] {
            assert_eq!(check_name(ok, NamingConvention::Structured), Ok(()), "{ok}");
        }
        for bad in [
            "", "1x", "K[1, 2]", "x[]", "x[1", "a..b", "der(x", "x y", "'a\\q'",
        ] {
            assert!(
                check_name(bad, NamingConvention::Structured).is_err(),
                "{bad}"
            );
        }
        assert!(check_name("x y", NamingConvention::Flat).is_ok());
        assert!(check_name("x\ty", NamingConvention::Flat).is_err());
    }

    #[test]
    fn control_characters_are_not_xml() {
        assert!(check_xml_text("a\u{1}b").unwrap_err().contains("U+0001"));
        assert!(check_xml_text("tab\tand\nnewline").is_ok());
    }
}
