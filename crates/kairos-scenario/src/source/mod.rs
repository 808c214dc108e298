//! A scenario file's text, parsed once so that any field path can be turned into a
//! line and column, and serde errors into [`ScenarioError`]s.
//!
//! Spans come from `toml`'s own parser ([`toml::de::DeTable`]), the same parser that
//! [`Source::deserialize`] runs, so the file accepted here is exactly the file the
//! deserializer accepts and both agree on every position.

//!
//! - [`path`]: field paths (`arms[1].controller.beta`) parsed and formatted;
//! - [`spans`]: the span tree of the document and byte offsets as lines and columns;
//! - [`messages`]: serde's and toml's errors turned into one-line, located reasons.

mod messages;
mod path;
mod spans;

use std::fmt;
use std::io::{self, Read};
use std::path::Path;

use serde::de::DeserializeOwned;
use toml::de::DeTable;

use crate::error::{ScenarioError, one_line};
use crate::limits::MAX_FILE_BYTES;
use messages::*;
use path::*;
use spans::*;

/// Reads a scenario or sweep file as text: a regular file (a FIFO or a device would block
/// or never end) of at most [`MAX_FILE_BYTES`], read through a bounded reader so a file
/// that grows meanwhile cannot make it allocate more.
///
/// # Errors
///
/// [`ScenarioError::io`] (at `(file)`, 1:1) when it is missing, not a regular file, too
/// large, unreadable or not UTF-8.
pub fn read_text(path: &Path) -> Result<String, ScenarioError> {
    let fail = |e: io::Error| ScenarioError::io(path, &e);
    let not_regular = |m: &std::fs::Metadata| -> Option<io::Error> {
        let kind = m.file_type();
        if kind.is_file() {
            return None;
        }
        if kind.is_dir() {
            return Some(io::ErrorKind::IsADirectory.into());
        }
        Some(io::Error::other(format!(
            "not a regular file ({})",
            kairos_files::kind_words(&kind)
        )))
    };
    let meta = std::fs::metadata(path).map_err(fail)?;
    if let Some(e) = not_regular(&meta) {
        return Err(fail(e));
    }
    let file = std::fs::File::open(path).map_err(fail)?;
    // The file opened may not be the one checked (a rename in between): check it again.
    let meta = file.metadata().map_err(fail)?;
    if let Some(e) = not_regular(&meta) {
        return Err(fail(e));
    }
    let too_large = || {
        io::Error::other(format!(
            "larger than {MAX_FILE_BYTES} bytes, the limit for scenario and sweep files"
        ))
    };
    if meta.len() > MAX_FILE_BYTES {
        return Err(fail(too_large()));
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    file.take(MAX_FILE_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(fail)?;
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(fail(too_large()));
    }
    String::from_utf8(bytes).map_err(|e| fail(io::Error::new(io::ErrorKind::InvalidData, e)))
}

/// A scenario file's text, parsed once for span lookups.
#[derive(Clone)]
pub struct Source {
    /// The file name as displayed in errors.
    path: String,
    /// The whole file.
    text: String,
    /// Spans of every key and value of the document.
    root: Node,
}

impl fmt::Debug for Source {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Source")
            .field("path", &self.path)
            .field("bytes", &self.text.len())
            .finish_non_exhaustive()
    }
}

impl Source {
    /// Reads and parses the scenario file at `path`.
    ///
    /// A file that cannot be read (missing, a directory, not UTF-8, ...) gives
    /// [`ScenarioError::io`]; a syntax error is reported as by [`Source::new`].
    ///
    /// # Errors
    ///
    /// The file cannot be read, or is not valid TOML.
    pub fn read(path: &Path) -> Result<Self, ScenarioError> {
        Self::new(path, read_text(path)?)
    }

    /// Parses TOML syntax; a syntax error becomes a [`ScenarioError`] located at the
    /// error's span (field = the dotted key path if known, else `(syntax)`).
    ///
    /// The key path of a syntax error is recovered from the partial document the parser
    /// could still build: it is the innermost `key = value` whose line (or multi-line value)
    /// holds the error, or, for a duplicate key, the earlier definition of that key.
    ///
    /// # Errors
    ///
    /// The text is not valid TOML (the first syntax error is reported).
    pub fn new(path: &Path, text: String) -> Result<Self, ScenarioError> {
        let path = path.display().to_string();
        let (root, errors) = DeTable::parse_recoverable(&text);
        let root = Node::from_table(&root);
        match errors.first() {
            Some(err) => Err(syntax_error(&path, &text, &root, err)),
            None => Ok(Self { path, text, root }),
        }
    }

    /// The file name as it appears in errors.
    #[must_use]
    pub fn path(&self) -> &str {
        &self.path
    }

    /// The whole text of the file.
    #[must_use]
    pub fn text(&self) -> &str {
        &self.text
    }

    /// Deserializes the whole document into `T`.
    ///
    /// Serde errors become a [`ScenarioError`] whose `field` is the path of the offending
    /// field (`arms[0].links[2].mass`, 0-based indices) and whose position is that of the
    /// offending value:
    ///
    /// * unknown key (`#[serde(deny_unknown_fields)]`): the field is the unknown key itself,
    ///   located at the key; reason `unknown key; expected one of: a, b, c`;
    /// * missing key: the field is the missing key (`arms[1].name`), located at the table
    ///   that lacks it (its `[header]` or `{`), or 1:1 for the top level;
    /// * wrong type / invalid value: located at the value, reason like
    ///   `expected a float, found string "fast"`;
    /// * unknown enum variant: located at the value, reason
    ///   `unknown variant "pid"; expected one of: tbg, pd`;
    /// * any other message (custom `Deserialize` impls) is kept, made one line.
    ///
    /// `nan` and `inf` are ordinary floats here; range checks belong to validation.
    ///
    /// # Errors
    ///
    /// The document does not match `T`; the first mismatch is reported.
    pub fn deserialize<T: DeserializeOwned>(&self) -> Result<T, ScenarioError> {
        let de = toml::de::Deserializer::parse(&self.text)
            .map_err(|err| syntax_error(&self.path, &self.text, &self.root, &err))?;
        serde_path_to_error::deserialize(de).map_err(|err| self.serde_error(&err))
    }

    /// Line and column (1-based, column in characters) of the value at a field path like
    /// `arms[1].controller.beta`, `arms[0].k3[2]` or `dt`.
    ///
    /// Tables defined by a `[header]` or `[[header]]` are located at their header (an array
    /// of tables such as `arms` at its first `[[arms]]`), inline tables and arrays at their
    /// opening bracket, dotted-key tables (`a.b = 1` for `a`) at their key. A path that does not exist falls back to
    /// its nearest existing ancestor, and finally to 1:1. Keys that are not bare keys are
    /// written quoted, as in TOML: `labels."left arm"`.
    #[must_use]
    pub fn locate(&self, field: &str) -> (usize, usize) {
        let (node, _) = self.root.find(&parse_path(field));
        line_col(&self.text, node.span.start)
    }

    /// Builds a [`ScenarioError`] located at `field` (see [`Source::locate`]).
    #[must_use]
    pub fn error(&self, field: &str, reason: impl Into<String>) -> ScenarioError {
        let (line, column) = self.locate(field);
        ScenarioError {
            file: self.path.clone(),
            line,
            column,
            field: field.replace(['\r', '\n'], " "),
            reason: one_line(&reason.into()),
        }
    }

    /// Line and column of the key that ends `path` if it exists, else of the nearest
    /// existing ancestor's value.
    fn locate_key(&self, path: &[Seg]) -> (usize, usize) {
        let offset = match self.root.find(path) {
            (_, Some(key_span)) => key_span.start,
            (node, None) => node.span.start,
        };
        line_col(&self.text, offset)
    }

    /// Turns a serde error with its path into a located, one-line [`ScenarioError`].
    fn serde_error(&self, err: &serde_path_to_error::Error<toml::de::Error>) -> ScenarioError {
        let mut path: Vec<Seg> = err.path().iter().map(Seg::from_serde).collect();
        let inner = err.inner();
        let message = inner.message();
        let at_span = inner.span().map(|span| line_col(&self.text, span.start));

        let (reason, position) = if let Some((key, expected)) = unknown_field(message) {
            let reason = unknown_key_reason(expected);
            if path.last() == Some(&Seg::Key(key.to_owned())) {
                let position = at_span.unwrap_or_else(|| self.locate_key(&path));
                (reason, position)
            } else {
                // The value was buffered by serde (internally tagged enum, flatten):
                // the path stops at the enclosing table, so name the key ourselves.
                path.push(Seg::Key(key.to_owned()));
                (reason, self.locate_key(&path))
            }
        } else if let Some(key) = missing_field(message) {
            // Located at the table that lacks the key (toml gives its span).
            let position = at_span.unwrap_or_else(|| self.locate_segs(&path));
            path.push(Seg::Key(key.to_owned()));
            ("missing required key".to_owned(), position)
        } else {
            let position = at_span.unwrap_or_else(|| self.locate_segs(&path));
            (describe(message), position)
        };

        let field = if path.is_empty() {
            "(document)".to_owned()
        } else {
            format_path(&path)
        };
        ScenarioError {
            file: self.path.clone(),
            line: position.0,
            column: position.1,
            field,
            reason,
        }
    }

    /// [`Source::locate`] for an already split path.
    fn locate_segs(&self, path: &[Seg]) -> (usize, usize) {
        let (node, _) = self.root.find(path);
        line_col(&self.text, node.span.start)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, Deserialize, PartialEq)]
    #[serde(deny_unknown_fields)]
    struct Doc {
        dt: f64,
        arms: Vec<Arm>,
    }

    #[derive(Debug, Deserialize, PartialEq)]
    #[serde(deny_unknown_fields)]
    struct Arm {
        name: String,
        controller: Controller,
        #[serde(default)]
        tasks: Vec<Task>,
    }

    #[derive(Debug, Deserialize, PartialEq)]
    #[serde(deny_unknown_fields)]
    struct Controller {
        kind: Kind,
        beta: f64,
        k3: Vec<f64>,
    }

    #[derive(Debug, Deserialize, PartialEq)]
    #[serde(rename_all = "lowercase")]
    enum Kind {
        Tbg,
        Pd,
    }

    #[derive(Debug, Deserialize, PartialEq)]
    #[serde(deny_unknown_fields)]
    struct Task {
        goal: [f64; 2],
        t: f64,
    }

    /// Line numbers matter: the tests below point into this text.
    const CELL: &str = r#"# Two arms sharing a cell.
dt = 0.01

[[arms]]
name = "left"
controller = { kind = "tbg", beta = 0.5, k3 = [1.0, 1.0] }

[[arms.tasks]]
goal = [0.0, 1.5]
t = 1.0

[[arms.tasks]]
goal = [0.5, 2.0]
t = 2.0

[[arms]]
name = "right"
controller = { kind = "tbg", beta = 0.25, k3 = [2.0, 3.0] }

[[arms.tasks]]
goal = [1.0, 1.0]
t = 1.5
"#;

    fn source(text: &str) -> Source {
        match Source::new(Path::new("scenarios/cell.toml"), text.to_owned()) {
            Ok(source) => source,
            Err(err) => panic!("unexpected syntax error: {err}"),
        }
    }

    /// `CELL` with the first `from` replaced by `to` (which must be present).
    fn cell_with(from: &str, to: &str) -> String {
        assert!(CELL.contains(from), "test text lacks {from:?}");
        CELL.replacen(from, to, 1)
    }

    /// The error deserializing `text` as `T` gives; fails the test if there is none.
    fn deser_error<T: DeserializeOwned + fmt::Debug>(text: &str) -> ScenarioError {
        let err = match source(text).deserialize::<T>() {
            Ok(value) => panic!("expected an error, got {value:?}"),
            Err(err) => err,
        };
        assert!(!err.to_string().contains('\n'), "multi-line error: {err:?}");
        err
    }

    fn syntax_err(text: &str) -> ScenarioError {
        match Source::new(Path::new("scenarios/cell.toml"), text.to_owned()) {
            Ok(_) => panic!("expected a syntax error"),
            Err(err) => {
                assert!(!err.to_string().contains('\n'), "multi-line error: {err:?}");
                err
            }
        }
    }

    fn at(err: &ScenarioError) -> (usize, usize, &str) {
        (err.line, err.column, err.field.as_str())
    }

    #[test]
    fn valid_document_deserializes() {
        let doc: Doc = match source(CELL).deserialize() {
            Ok(doc) => doc,
            Err(err) => panic!("{err}"),
        };
        assert_eq!(doc.arms.len(), 2);
        assert_eq!(doc.arms[0].tasks[1].goal, [0.5, 2.0]);
        assert_eq!(doc.arms[1].controller.kind, Kind::Tbg);
        assert_eq!(doc.arms[1].controller.k3, vec![2.0, 3.0]);
    }

    #[test]
    fn nan_and_inf_are_accepted() {
        let text = cell_with("dt = 0.01", "dt = nan").replacen("beta = 0.5", "beta = -inf", 1);
        let doc: Doc = match source(&text).deserialize() {
            Ok(doc) => doc,
            Err(err) => panic!("{err}"),
        };
        assert!(doc.dt.is_nan());
        assert_eq!(doc.arms[0].controller.beta, f64::NEG_INFINITY);
    }

    #[test]
    fn unknown_top_level_key() {
        let err = deser_error::<Doc>(&cell_with("dt = 0.01\n", "dt = 0.01\nseed = 7\n"));
        assert_eq!(at(&err), (3, 1, "seed"));
        assert_eq!(err.reason, "unknown key; expected one of: dt, arms");
        assert_eq!(
            err.to_string(),
            "scenarios/cell.toml:3:1: seed: unknown key; expected one of: dt, arms"
        );
    }

    #[test]
    fn unknown_key_in_inline_table() {
        let err = deser_error::<Doc>(&cell_with(
            "k3 = [1.0, 1.0] }",
            "k3 = [1.0, 1.0], gamma = 2.0 }",
        ));
        assert_eq!(at(&err), (6, 59, "arms[0].controller.gamma"));
        assert_eq!(err.reason, "unknown key; expected one of: kind, beta, k3");
    }

    #[test]
    fn wrong_type_in_task_of_second_arm() {
        let err = deser_error::<Doc>(&cell_with("t = 1.5", "t = \"soon\""));
        assert_eq!(at(&err), (22, 5, "arms[1].tasks[0].t"));
        assert_eq!(err.reason, "expected a float, found string \"soon\"");
    }

    #[test]
    fn wrong_type_in_inline_array_element() {
        let err = deser_error::<Doc>(&cell_with("goal = [0.5, 2.0]", "goal = [0.5, true]"));
        assert_eq!(at(&err), (13, 14, "arms[0].tasks[1].goal[1]"));
        assert_eq!(err.reason, "expected a float, found boolean `true`");
    }

    #[test]
    fn table_where_a_number_belongs_and_vice_versa() {
        let err = deser_error::<Doc>(&cell_with("dt = 0.01", "dt = [0.01]"));
        assert_eq!(at(&err), (2, 6, "dt"));
        assert_eq!(err.reason, "expected a float, found an array");
        let err = deser_error::<Doc>(&cell_with(
            "controller = { kind = \"tbg\", beta = 0.25, k3 = [2.0, 3.0] }",
            "controller = 3",
        ));
        assert_eq!(at(&err), (18, 14, "arms[1].controller"));
        assert_eq!(err.reason, "expected a table, found integer `3`");
    }

    #[test]
    fn missing_required_key() {
        let err = deser_error::<Doc>(&cell_with("name = \"right\"\n", ""));
        // Located at the `[[arms]]` header of the table that lacks it.
        assert_eq!(at(&err), (16, 1, "arms[1].name"));
        assert_eq!(err.reason, "missing required key");

        let err = deser_error::<Doc>(&cell_with("beta = 0.5, ", ""));
        assert_eq!(at(&err), (6, 14, "arms[0].controller.beta"));

        let err = deser_error::<Doc>(&cell_with("dt = 0.01\n", ""));
        assert_eq!(at(&err), (1, 1, "dt"));
    }

    #[test]
    fn unknown_enum_variant() {
        let err = deser_error::<Doc>(&cell_with(
            "kind = \"tbg\", beta = 0.25",
            "kind = \"pid\", beta = 0.25",
        ));
        assert_eq!(at(&err), (18, 23, "arms[1].controller.kind"));
        assert_eq!(
            err.reason,
            "unknown variant \"pid\"; expected one of: tbg, pd"
        );
    }

    #[test]
    fn too_short_fixed_array() {
        let err = deser_error::<Doc>(&cell_with("goal = [1.0, 1.0]", "goal = [1.0]"));
        assert_eq!(at(&err), (21, 8, "arms[1].tasks[0].goal"));
        assert_eq!(
            err.reason,
            "expected an array of length 2, found 1 element(s)"
        );
    }

    #[test]
    fn columns_count_characters_not_bytes() {
        #[derive(Debug, Deserialize)]
        #[allow(dead_code)]
        struct Labels {
            s: String,
            x: f64,
        }
        #[derive(Debug, Deserialize)]
        #[allow(dead_code)]
        struct Top {
            l: Labels,
        }
        // "äöü" is 6 bytes but 3 characters.
        let err = deser_error::<Top>("l = { s = \"äöü\", x = \"y\" }\n");
        assert_eq!(at(&err), (1, 22, "l.x"));
        // A byte-order mark (3 bytes) is not counted.
        assert_eq!(line_col("\u{feff}a = 1", 3), (1, 1));
        assert_eq!(line_col("\u{feff}a = 1", 4), (1, 2));
        let err = deser_error::<Top>("\u{feff}l = { s = \"\", x = \"y\" }\n");
        assert_eq!(at(&err), (1, 19, "l.x"));
        assert_eq!(line_col("é\nü = 1", 3), (2, 1));
        assert_eq!(line_col("é\nü = 1", 5), (2, 2));
        assert_eq!(line_col("ab", 99), (1, 3));
        assert_eq!(line_col("é", 1), (1, 1));
    }

    #[test]
    fn syntax_error_in_inline_table_names_the_key() {
        let err = syntax_err(&cell_with("beta = 0.25", "beta = 0.2.5"));
        assert_eq!(at(&err), (18, 40, "arms[1].controller.beta"));
        assert_eq!(err.reason, "TOML syntax error: invalid float");
    }

    #[test]
    fn syntax_error_unterminated_string() {
        let err = syntax_err(&cell_with("name = \"right\"", "name = \"right"));
        assert_eq!(at(&err), (17, 14, "arms[1].name"));
        assert!(
            err.reason.starts_with("TOML syntax error: "),
            "{}",
            err.reason
        );
    }

    #[test]
    fn syntax_error_duplicate_key() {
        let err = syntax_err(&cell_with("t = 2.0\n", "t = 2.0\nt = 3.0\n"));
        assert_eq!(at(&err), (15, 1, "arms[0].tasks[1].t"));
        assert_eq!(err.reason, "TOML syntax error: duplicate key");
    }

    #[test]
    fn syntax_error_duplicate_table_header() {
        let text = "dt = 1\n[arms.x]\nz = 1\n[arms.x]\n";
        let err = syntax_err(text);
        assert_eq!(at(&err), (4, 7, "arms.x"));
        let err = syntax_err("a = { b = 1, b = 2 }\n");
        assert_eq!(at(&err), (1, 14, "a.b"));
    }

    #[test]
    fn syntax_error_in_multi_line_array_names_the_array() {
        let err = syntax_err("dt = 1\nk3 = [\n  1.0,\n  2.0 3.0,\n]\n");
        // toml points at the start of the bad token `2.0 3.0`.
        assert_eq!(at(&err), (4, 3, "k3"), "{err}");
    }

    #[test]
    fn syntax_error_on_a_header_line_has_no_key() {
        let err = syntax_err(&cell_with(
            "[[arms]]\nname = \"right\"",
            "[[arms]] x\nname = \"right\"",
        ));
        assert_eq!(at(&err), (16, 10, "(syntax)"));
    }

    #[test]
    fn syntax_error_without_a_key() {
        let err = syntax_err(&cell_with(
            "[[arms]]\nname = \"right\"",
            "[[arms\nname = \"right\"",
        ));
        assert_eq!(err.field, "(syntax)");
        assert_eq!((err.line, err.column), (16, 7));
        assert_eq!(
            err.to_string(),
            "scenarios/cell.toml:16:7: (syntax): TOML syntax error: unclosed array table, expected `]]`"
        );
    }

    #[test]
    fn locate_values() {
        let src = source(CELL);
        assert_eq!(src.locate("dt"), (2, 6));
        assert_eq!(src.locate("arms"), (4, 1));
        assert_eq!(src.locate("arms[1]"), (16, 1));
        assert_eq!(src.locate("arms[1].controller"), (18, 14));
        assert_eq!(src.locate("arms[1].controller.beta"), (18, 37));
        assert_eq!(src.locate("arms[0].tasks[1]"), (12, 1));
        assert_eq!(src.locate("arms[0].tasks[1].goal"), (13, 8));
        assert_eq!(src.locate("arms[0].controller.k3"), (6, 47));
        assert_eq!(src.locate("arms[0].controller.k3[1]"), (6, 53));
        assert_eq!(src.locate("arms[1].tasks[0].goal[1]"), (21, 14));
    }

    #[test]
    fn locate_falls_back_to_nearest_ancestor() {
        let src = source(CELL);
        // `k3` lives in the controller, not in the arm: fall back to the arm's header.
        assert_eq!(src.locate("arms[0].k3[1]"), (4, 1));
        assert_eq!(src.locate("arms[1].controller.gamma"), (18, 14));
        assert_eq!(src.locate("arms[0].controller.k3[7]"), (6, 47));
        assert_eq!(src.locate("arms[5].name"), (4, 1));
        assert_eq!(src.locate("arms[1].name.first"), (17, 8));
        assert_eq!(src.locate("nothing.here"), (1, 1));
        assert_eq!(src.locate(""), (1, 1));
        assert_eq!(src.locate("(document)"), (1, 1));
        assert_eq!(src.locate("arms[x]"), (4, 1));
    }

    #[test]
    fn locate_dotted_and_quoted_keys() {
        let text = "a.b = 1\n\"odd key\" = { 'x.y' = [1, 2] }\n[t.u]\nv = 3\n";
        let src = source(text);
        assert_eq!(src.locate("a.b"), (1, 7));
        assert_eq!(src.locate("\"odd key\".\"x.y\"[1]"), (2, 27));
        assert_eq!(src.locate("\"odd key\".'x.y'"), (2, 23));
        assert_eq!(src.locate("t.u.v"), (4, 5));
        assert_eq!(src.locate("t.u"), (3, 1));
    }

    #[test]
    fn quoted_keys_in_error_paths() {
        #[derive(Debug, Deserialize)]
        #[serde(deny_unknown_fields)]
        #[allow(dead_code)]
        struct Top {
            a: u8,
            n: usize,
        }
        let err = deser_error::<Top>("a = 1\n\"odd key\" = 2\n");
        assert_eq!(at(&err), (2, 1, "\"odd key\""));
        assert_eq!(err.reason, "unknown key; expected one of: a, n");
        let err = deser_error::<Top>("a = 1\nn = -1\n");
        assert_eq!(at(&err), (2, 5, "n"));
        assert_eq!(
            err.reason,
            "expected a non-negative integer, found integer `-1`"
        );
        let err = deser_error::<Top>("a = 300\nn = 1\n");
        assert_eq!(at(&err), (1, 5, "a"));
        assert_eq!(
            err.reason,
            "expected an integer from 0 to 255, found integer `300`"
        );
        let path = vec![
            Seg::Key("odd \"key\"\n\u{1}".to_owned()),
            Seg::Index(2),
            Seg::Key("b-c_1".to_owned()),
        ];
        let formatted = format_path(&path);
        assert_eq!(formatted, "\"odd \\\"key\\\"\\n\\u0001\"[2].b-c_1");
        assert_eq!(parse_path(&formatted), path);
    }

    #[test]
    fn error_builds_a_located_one_line_error() {
        let src = source(CELL);
        let err = src.error("arms[1].controller.beta", "must lie in (0, 1),\ngot 1.2");
        assert_eq!(
            err.to_string(),
            "scenarios/cell.toml:18:37: arms[1].controller.beta: must lie in (0, 1), got 1.2"
        );
        assert_eq!(src.path(), "scenarios/cell.toml");
        assert_eq!(src.text(), CELL);
    }

    /// Internally tagged enums are buffered by serde, which hides the inner path; the
    /// unknown or missing key is still named and located.
    #[test]
    fn tagged_enum_errors() {
        #[derive(Debug, Deserialize)]
        #[serde(deny_unknown_fields, tag = "kind", rename_all = "lowercase")]
        #[allow(dead_code)]
        enum Ctl {
            Tbg { beta: f64 },
            Pd { kp: f64 },
        }
        #[derive(Debug, Deserialize)]
        #[allow(dead_code)]
        struct Top {
            c: Ctl,
        }
        let err = deser_error::<Top>("c = { kind = \"tbg\", betx = 0.5 }\n");
        assert_eq!(at(&err), (1, 21, "c.betx"));
        assert_eq!(err.reason, "unknown key; expected: beta");
        let err = deser_error::<Top>("c = { kind = \"xx\" }\n");
        assert_eq!(at(&err), (1, 14, "c.kind"));
        assert_eq!(
            err.reason,
            "unknown variant \"xx\"; expected one of: tbg, pd"
        );
        let err = deser_error::<Top>("[c]\nbeta = 0.5\n");
        assert_eq!(at(&err), (1, 1, "c.kind"));
        assert_eq!(err.reason, "missing required key");
        // Approximate: a wrong type inside the variant is reported at the enclosing table.
        let err = deser_error::<Top>("\n[c]\nkind = \"pd\"\nkp = \"s\"\n");
        assert_eq!(at(&err), (2, 1, "c"));
        assert_eq!(err.reason, "expected a float, found string \"s\"");
    }

    #[test]
    fn read_reports_io_errors() {
        let dir = std::env::temp_dir();
        let Err(err) = Source::read(&dir) else {
            panic!("a directory was read as a scenario");
        };
        assert_eq!(at(&err), (1, 1, "(file)"));
        assert_eq!(err.reason, "cannot read: is a directory");
    }
}
