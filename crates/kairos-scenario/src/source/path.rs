//! Field paths: `arms[1].controller.beta` parsed into segments and formatted back.

use std::fmt::Write as _;

/// One step of a field path.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(super) enum Seg {
    /// A table key (or an enum variant written as a key).
    Key(String),
    /// A 0-based array index.
    Index(usize),
    /// A step serde could not name (non-string map key); shown as `?`.
    Unknown,
}

impl Seg {
    pub(super) fn from_serde(segment: &serde_path_to_error::Segment) -> Self {
        use serde_path_to_error::Segment;
        match segment {
            Segment::Seq { index } => Self::Index(*index),
            Segment::Map { key } => Self::Key(key.clone()),
            Segment::Enum { variant } => Self::Key(variant.clone()),
            Segment::Unknown => Self::Unknown,
        }
    }
}

/// Formats a path as `arms[0].links[2].mass`; keys that are not bare TOML keys are quoted.
pub(super) fn format_path(path: &[Seg]) -> String {
    let mut out = String::new();
    for seg in path {
        match seg {
            Seg::Index(index) => {
                out.push('[');
                out.push_str(&index.to_string());
                out.push(']');
            }
            Seg::Key(key) => {
                if !out.is_empty() {
                    out.push('.');
                }
                push_key(&mut out, key);
            }
            Seg::Unknown => {
                if !out.is_empty() {
                    out.push('.');
                }
                out.push('?');
            }
        }
    }
    out
}

pub(super) fn is_bare_key(key: &str) -> bool {
    !key.is_empty()
        && key
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
}

/// Appends `key` bare if possible, else as a TOML basic string.
pub(super) fn push_key(out: &mut String, key: &str) {
    if is_bare_key(key) {
        out.push_str(key);
        return;
    }
    out.push('"');
    for c in key.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\t' => out.push_str("\\t"),
            '\r' => out.push_str("\\r"),
            c if c.is_control() => {
                // Writing to a `String` cannot fail.
                let _ = write!(out, "\\u{:04X}", u32::from(c));
            }
            c => out.push(c),
        }
    }
    out.push('"');
}

/// Splits a field path (`arms[1]."odd key".k3[0]`) into steps. Parsing stops at the first
/// malformed character; the steps read so far are kept, so `locate` falls back to them.
pub(super) fn parse_path(field: &str) -> Vec<Seg> {
    let mut chars = field.chars().peekable();
    let mut path = Vec::new();
    let mut expect_key = true;
    loop {
        match chars.peek() {
            None => break,
            Some('[') => {
                chars.next();
                let mut digits = String::new();
                while let Some(c) = chars.next_if(char::is_ascii_digit) {
                    digits.push(c);
                }
                match (digits.parse::<usize>(), chars.next()) {
                    (Ok(index), Some(']')) => path.push(Seg::Index(index)),
                    _ => break,
                }
                expect_key = false;
            }
            Some('.') if !expect_key => {
                chars.next();
                expect_key = true;
            }
            Some(_) if expect_key => match parse_key(&mut chars) {
                Some(key) => {
                    path.push(Seg::Key(key));
                    expect_key = false;
                }
                None => break,
            },
            Some(_) => break,
        }
    }
    path
}

/// Reads one bare, `"basic"` or `'literal'` key.
pub(super) fn parse_key(chars: &mut std::iter::Peekable<std::str::Chars<'_>>) -> Option<String> {
    let mut key = String::new();
    match chars.peek() {
        Some('"') => {
            chars.next();
            loop {
                match chars.next()? {
                    '"' => return Some(key),
                    '\\' => match chars.next()? {
                        'n' => key.push('\n'),
                        't' => key.push('\t'),
                        'r' => key.push('\r'),
                        'u' => {
                            let hex: String = (0..4).filter_map(|_| chars.next()).collect();
                            key.push(char::from_u32(u32::from_str_radix(&hex, 16).ok()?)?);
                        }
                        c => key.push(c),
                    },
                    c => key.push(c),
                }
            }
        }
        Some('\'') => {
            chars.next();
            loop {
                match chars.next()? {
                    '\'' => return Some(key),
                    c => key.push(c),
                }
            }
        }
        _ => {
            while let Some(c) =
                chars.next_if(|c| c.is_ascii_alphanumeric() || *c == '_' || *c == '-')
            {
                key.push(c);
            }
            (!key.is_empty()).then_some(key)
        }
    }
}
