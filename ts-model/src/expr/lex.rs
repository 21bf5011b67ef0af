//! The lexer: characters to tokens, with the size caps.

use super::{MAX_CHARS, MAX_OPERANDS};

#[derive(Debug, Clone, PartialEq)]
pub(super) enum Tok {
    Num(f64),
    Ident(String),
    Plus,
    Minus,
    Star,
    Slash,
    Caret,
    LParen,
    RParen,
    Comma,
}

impl Tok {
    pub(super) fn describe(&self) -> String {
        match self {
            Tok::Num(x) => format!("number {x}"),
            Tok::Ident(s) => format!("name '{s}'"),
            Tok::Plus => "'+'".into(),
            Tok::Minus => "'-'".into(),
            Tok::Star => "'*'".into(),
            Tok::Slash => "'/'".into(),
            Tok::Caret => "'^'".into(),
            Tok::LParen => "'('".into(),
            Tok::RParen => "')'".into(),
            Tok::Comma => "','".into(),
        }
    }
}

pub(super) struct Token {
    pub(super) tok: Tok,
    /// 1-based character column of the token's first character.
    pub(super) col: usize,
    /// Column just after the token.
    pub(super) end: usize,
}

pub(super) type PErr = (usize, String);

/// Tokens of `src`, refusing more than [`MAX_CHARS`] characters or [`MAX_OPERANDS`] operands
/// before the parser sees them.
pub(super) fn lex(src: &str) -> Result<Vec<Token>, PErr> {
    if src.len() > MAX_CHARS {
        return Err((
            1,
            format!(
                "expression has {} bytes, more than the {MAX_CHARS} accepted; split it",
                src.len()
            ),
        ));
    }
    let chars: Vec<char> = src.chars().collect();
    let mut out = Vec::new();
    let mut operands = 0usize;
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        let col = i + 1;
        if c.is_whitespace() {
            i += 1;
            continue;
        }
        let single = match c {
            '+' => Some(Tok::Plus),
            '-' => Some(Tok::Minus),
            '*' => Some(Tok::Star),
            '/' => Some(Tok::Slash),
            '^' => Some(Tok::Caret),
            '(' => Some(Tok::LParen),
            ')' => Some(Tok::RParen),
            ',' => Some(Tok::Comma),
            _ => None,
        };
        if let Some(tok) = single {
            out.push(Token {
                tok,
                col,
                end: col + 1,
            });
            i += 1;
        } else if c.is_ascii_digit() || c.is_ascii_alphabetic() || c == '.' || c == '_' {
            operands += 1;
            if operands > MAX_OPERANDS {
                return Err((
                    col,
                    format!(
                        "expression has more than {MAX_OPERANDS} operands (numbers and names); \
                         split it"
                    ),
                ));
            }
            let number = c.is_ascii_digit() || c == '.';
            i = if number {
                lex_number(&chars, i, &mut out)?
            } else {
                lex_name(&chars, i, &mut out)
            };
        } else {
            return Err((col, format!("unexpected character '{c}'")));
        }
    }
    Ok(out)
}

/// The number starting at `chars[i]`; returns the index after it.
pub(super) fn lex_number(
    chars: &[char],
    mut i: usize,
    out: &mut Vec<Token>,
) -> Result<usize, PErr> {
    let (start, col) = (i, i + 1);
    while i < chars.len() && (chars[i].is_ascii_digit() || chars[i] == '.') {
        i += 1;
    }
    // Exponent only if a digit follows ("2e" alone would be 2 times the constant e
    // written without '*', which we do not accept either: report it as malformed).
    if i < chars.len() && (chars[i] == 'e' || chars[i] == 'E') {
        i += 1;
        if i < chars.len() && (chars[i] == '+' || chars[i] == '-') {
            i += 1;
        }
        while i < chars.len() && chars[i].is_ascii_digit() {
            i += 1;
        }
    }
    let text: String = chars[start..i].iter().collect();
    let value: f64 = text
        .parse()
        .map_err(|_| (col, format!("malformed number '{text}'")))?;
    if !value.is_finite() {
        return Err((col, format!("number '{text}' is out of range")));
    }
    out.push(Token {
        tok: Tok::Num(value),
        col,
        end: i + 1,
    });
    Ok(i)
}

/// The name starting at `chars[i]`; returns the index after it.
pub(super) fn lex_name(chars: &[char], mut i: usize, out: &mut Vec<Token>) -> usize {
    let (start, col) = (i, i + 1);
    while i < chars.len() && (chars[i].is_ascii_alphanumeric() || chars[i] == '_') {
        i += 1;
    }
    out.push(Token {
        tok: Tok::Ident(chars[start..i].iter().collect()),
        col,
        end: i + 1,
    });
    i
}
