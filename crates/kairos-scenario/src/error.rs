//! The one error type of scenario loading: a single line naming file, line, column and field.

use std::io;
use std::path::Path;

/// One thing wrong with a scenario file, located at a field.
///
/// Displays as a single line `file:line:column: field: reason`, e.g.
/// `scenarios/cell.toml:14:9: arms[1].controller.beta: must lie in (0, 1), got 1.2`.
///
/// `line` and `column` are 1-based; `column` counts characters (Unicode scalar values),
/// not bytes. `field` is a path such as `arms[0].links[2].mass` (0-based indices), or one
/// of the placeholders `(file)` (the file could not be read), `(syntax)` (a TOML syntax
/// error whose key is unknown) and `(document)` (the document as a whole).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{file}:{line}:{column}: {field}: {reason}")]
pub struct ScenarioError {
    /// The scenario file, as given by the caller (`Path::display`).
    pub file: String,
    /// 1-based line of the offending value.
    pub line: usize,
    /// 1-based column of the offending value, in characters.
    pub column: usize,
    /// Path of the offending field, e.g. `arms[1].controller.beta`.
    pub field: String,
    /// What is wrong, on one line.
    pub reason: String,
}

impl ScenarioError {
    /// An error for a scenario file that could not be read at all (missing, a directory,
    /// permission denied, not UTF-8, ...).
    ///
    /// Such an error has no position inside the file: it is reported at line 1, column 1,
    /// with the placeholder field `(file)`, e.g.
    /// `scenarios/cell.toml:1:1: (file): cannot read: is a directory`.
    #[must_use]
    pub fn io(file: &Path, err: &io::Error) -> Self {
        let what = match err.kind() {
            io::ErrorKind::NotFound => "no such file".to_owned(),
            io::ErrorKind::IsADirectory => "is a directory".to_owned(),
            io::ErrorKind::PermissionDenied => "permission denied".to_owned(),
            io::ErrorKind::InvalidData => format!("not valid UTF-8 text ({err})"),
            _ => err.to_string(),
        };
        Self {
            file: file.display().to_string(),
            line: 1,
            column: 1,
            field: "(file)".to_owned(),
            reason: one_line(&format!("cannot read: {what}")),
        }
    }
}

/// Collapses all whitespace runs (including newlines) into single spaces and trims the ends,
/// so that a message always fits the one-line error format.
pub(crate) fn one_line(text: &str) -> String {
    text.split_whitespace().collect::<Vec<_>>().join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_is_the_one_line_format() {
        let err = ScenarioError {
            file: "scenarios/cell.toml".to_owned(),
            line: 14,
            column: 9,
            field: "arms[1].controller.beta".to_owned(),
            reason: "must lie in (0, 1), got 1.2".to_owned(),
        };
        assert_eq!(
            err.to_string(),
            "scenarios/cell.toml:14:9: arms[1].controller.beta: must lie in (0, 1), got 1.2"
        );
    }

    #[test]
    fn io_error_for_a_missing_file() {
        let path = Path::new("scenarios/nope.toml");
        let err = io::Error::from(io::ErrorKind::NotFound);
        let e = ScenarioError::io(path, &err);
        assert_eq!(
            e.to_string(),
            "scenarios/nope.toml:1:1: (file): cannot read: no such file"
        );
    }

    #[test]
    fn io_error_for_a_directory_comes_from_the_real_os_error() {
        let dir = std::env::temp_dir();
        let Err(err) = std::fs::read_to_string(&dir) else {
            panic!("reading a directory as a file succeeded");
        };
        let e = ScenarioError::io(&dir, &err);
        assert_eq!((e.line, e.column, e.field.as_str()), (1, 1, "(file)"));
        assert_eq!(e.reason, "cannot read: is a directory");
        assert_eq!(e.file, dir.display().to_string());
    }

    #[test]
    fn io_error_message_is_one_line() {
        let err = io::Error::other("first line\nsecond line\r\n  third");
        let e = ScenarioError::io(Path::new("a.toml"), &err);
        assert_eq!(
            e.to_string(),
            "a.toml:1:1: (file): cannot read: first line second line third"
        );
    }

    #[test]
    fn one_line_collapses_whitespace() {
        assert_eq!(one_line("  a\n\tb   c \n"), "a b c");
        assert_eq!(one_line(""), "");
    }
}
