//! toml's syntax errors and serde's type errors turned into located, one-line reasons.

use std::ops::Range;

use crate::error::{ScenarioError, one_line};

use super::path::*;
use super::spans::*;

/// A syntax error located at its span, with the key path recovered where possible.
pub(super) fn syntax_error(
    path: &str,
    text: &str,
    root: &Node,
    err: &toml::de::Error,
) -> ScenarioError {
    let span = err.span().unwrap_or(0..0);
    let (line, column) = line_col(text, span.start);
    let message = err.message();
    let message = message
        .strip_suffix(", expected nothing")
        .unwrap_or(message);
    let field = syntax_field(text, root, message, &span)
        .map_or_else(|| "(syntax)".to_owned(), |path| format_path(&path));
    ScenarioError {
        file: path.to_owned(),
        line,
        column,
        field,
        reason: one_line(&format!("TOML syntax error: {message}")),
    }
}

/// The key path a syntax error belongs to, from the partially parsed document.
pub(super) fn syntax_field(
    text: &str,
    root: &Node,
    message: &str,
    span: &Range<usize>,
) -> Option<Vec<Seg>> {
    let mut entries = Vec::new();
    root.entries(&mut Vec::new(), &mut entries);
    let at = span.start;

    if message.starts_with("duplicate key") {
        // The span is the repeated key; name the last definition of the same key text up to
        // it (a repeated `[header]` is itself in the recovered document, at the error).
        let repeated = text.get(span.clone())?;
        if let Some((path, _)) = entries
            .iter()
            .filter(|(_, e)| {
                e.key_span.start <= at && text.get(e.key_span.clone()) == Some(repeated)
            })
            .max_by_key(|(_, e)| e.key_span.start)
        {
            return Some(path.clone());
        }
    }

    // The innermost `key = value` whose line, or multi-line value, holds the error.
    // Header tables and implicit (dotted-key) tables have their value span at or before
    // their key: they are walked through but never chosen themselves.
    entries
        .into_iter()
        .filter(|(_, e)| {
            let assigned = e.value.span.start >= e.key_span.end;
            let line_end = text
                .get(e.key_span.start..)
                .and_then(|rest| rest.find('\n'))
                .map_or(text.len(), |i| e.key_span.start + i);
            let end = e.value.span.end.max(line_end);
            assigned && e.key_span.start <= at && at <= end
        })
        .max_by_key(|(path, e)| (path.len(), e.key_span.start))
        .map(|(path, _)| path)
}

/// `unknown field ⟨name⟩, expected …` (serde's wording, with backticks) → the name and the
/// part after it.
pub(super) fn unknown_field(message: &str) -> Option<(&str, &str)> {
    let rest = message.strip_prefix("unknown field `")?;
    let end = rest
        .rfind("`, expected ")
        .or_else(|| rest.rfind("`, there are no fields"))?;
    Some((&rest[..end], &rest[end + 2..]))
}

/// `missing field ⟨name⟩` (serde's wording, with backticks) → the name.
pub(super) fn missing_field(message: &str) -> Option<&str> {
    message.strip_prefix("missing field `")?.strip_suffix('`')
}

/// The backtick-quoted names of a serde `expected …` list, in order.
pub(super) fn backticked(list: &str) -> Vec<&str> {
    list.split('`').skip(1).step_by(2).collect()
}

/// Lists names as `one of: a, b` (or `: a` for a single one).
pub(super) fn one_of(names: &[&str]) -> String {
    match names {
        [one] => format!(": {one}"),
        _ => format!(" one of: {}", names.join(", ")),
    }
}

pub(super) fn unknown_key_reason(expected: &str) -> String {
    let names = backticked(expected);
    if names.is_empty() {
        "unknown key; this table takes no keys".to_owned()
    } else {
        format!("unknown key; expected{}", one_of(&names))
    }
}

/// Rewrites serde's messages into TOML terms, on one line; unknown messages are kept.
pub(super) fn describe(message: &str) -> String {
    if let Some(rest) = message.strip_prefix("unknown variant `") {
        let end = rest
            .rfind("`, expected ")
            .or_else(|| rest.rfind("`, there are no variants"));
        if let Some(end) = end {
            let names = backticked(&rest[end + 2..]);
            let variant = &rest[..end];
            return one_line(&if names.is_empty() {
                format!("unknown variant {variant:?}; no variants are allowed")
            } else {
                format!("unknown variant {variant:?}; expected{}", one_of(&names))
            });
        }
    }
    for prefix in ["invalid type: ", "invalid value: "] {
        if let Some((found, expected)) = message
            .strip_prefix(prefix)
            .and_then(|rest| rest.rsplit_once(", expected "))
        {
            return one_line(&format!(
                "expected {}, found {}",
                toml_expected(expected),
                toml_found(found)
            ));
        }
    }
    if let Some((found, expected)) = message
        .strip_prefix("invalid length ")
        .and_then(|rest| rest.rsplit_once(", expected "))
    {
        return one_line(&format!("expected {expected}, found {found} element(s)"));
    }
    one_line(message)
}

/// serde's description of the expected Rust type, in TOML words.
pub(super) fn toml_expected(expected: &str) -> String {
    let range = |min: i128, max: i128| format!("an integer from {min} to {max}");
    match expected {
        "f32" | "f64" => "a float".to_owned(),
        "i8" => range(i8::MIN.into(), i8::MAX.into()),
        "i16" => range(i16::MIN.into(), i16::MAX.into()),
        "i32" => range(i32::MIN.into(), i32::MAX.into()),
        "i64" | "isize" => "an integer".to_owned(),
        "u8" => range(0, u8::MAX.into()),
        "u16" => range(0, u16::MAX.into()),
        "u32" => range(0, u32::MAX.into()),
        "u64" | "usize" => "a non-negative integer".to_owned(),
        "a sequence" => "an array".to_owned(),
        "a map" => "a table".to_owned(),
        e if e.starts_with("struct ") || e.starts_with("internally tagged enum ") => {
            "a table".to_owned()
        }
        e if e.starts_with("tuple struct ") => "an array".to_owned(),
        e => e.to_owned(),
    }
}

/// serde's description of the value found, in TOML words.
pub(super) fn toml_found(found: &str) -> String {
    match found {
        "sequence" => "an array".to_owned(),
        "map" => "a table".to_owned(),
        f => match f.strip_prefix("floating point ") {
            Some(value) => format!("float {value}"),
            None => f.to_owned(),
        },
    }
}
