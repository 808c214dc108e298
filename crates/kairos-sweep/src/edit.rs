//! Field paths of a scenario document (`arms[0].tasks[0].t_f`, `arms[*].controller.beta`)
//! and setting a value at one in the document's TOML table.

use toml::{Table, Value};

/// One step of a field path.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Seg {
    /// A table key.
    Key(String),
    /// An array element (from 0).
    Index(usize),
    /// Every element of an array (`[*]`).
    All,
}

/// Why a path is not a path, or cannot be set in a document.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct PathError(pub String);

/// Splits `arms[0].tasks[*].t_f` into its steps. Keys are bare TOML keys.
///
/// # Errors
/// A [`PathError`] for a step whose key is empty or not letters, digits, `_` or `-`, an
/// unclosed `[`, an index that is neither a number nor `*`, or text after a `]`.
pub fn parse(path: &str) -> Result<Vec<Seg>, PathError> {
    let bad = |why: &str| PathError(format!("{path:?} is not a field path: {why}"));
    let mut segs = Vec::new();
    for part in path.split('.') {
        let (key, mut rest) = part.split_at(part.find('[').unwrap_or(part.len()));
        if key.is_empty()
            || !key
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        {
            return Err(bad("each step is a key of letters, digits, _ or -"));
        }
        segs.push(Seg::Key(key.to_owned()));
        while !rest.is_empty() {
            let close = rest.find(']').ok_or_else(|| bad("unclosed ["))?;
            let inner = &rest[1..close];
            segs.push(if inner == "*" {
                Seg::All
            } else {
                Seg::Index(
                    inner
                        .parse()
                        .map_err(|_| bad("an index is a number or *"))?,
                )
            });
            rest = &rest[close + 1..];
            if !rest.is_empty() && !rest.starts_with('[') {
                return Err(bad("text after ]"));
            }
        }
    }
    Ok(segs)
}

/// The path with every `[*]` replaced by `[0]`: the first field it names, for messages.
pub fn first(segs: &[Seg]) -> String {
    let mut s = String::new();
    for seg in segs {
        match seg {
            Seg::Key(k) if s.is_empty() => s.push_str(k),
            Seg::Key(k) => {
                s.push('.');
                s.push_str(k);
            }
            Seg::Index(i) => s.push_str(&format!("[{i}]")),
            Seg::All => s.push_str("[0]"),
        }
    }
    s
}

/// Sets `value` at `path` in `doc`: a missing last key (or missing tables on the way) is
/// added, for the scenario's own validation to accept or refuse; an index past the end of
/// an array, or a step into a value that is not a table or array, is an error.
///
/// # Errors
/// A [`PathError`] naming the field: a path not starting with a key, an index past the end,
/// `[*]` over an empty array, a missing array, a step into a value of another type (`doc`
/// may then be set at the elements `[*]` reached before).
pub fn set(doc: &mut Table, path: &[Seg], value: &Value) -> Result<(), PathError> {
    let Some((Seg::Key(k), rest)) = path.split_first() else {
        return Err(PathError("a field path starts with a key".into()));
    };
    set_key(doc, k, rest, value, k)
}

fn set_key(t: &mut Table, k: &str, rest: &[Seg], value: &Value, at: &str) -> Result<(), PathError> {
    if rest.is_empty() {
        t.insert(k.to_owned(), value.clone());
        return Ok(());
    }
    if !t.contains_key(k) && matches!(rest[0], Seg::Key(_)) {
        t.insert(k.to_owned(), Value::Table(Table::new()));
    }
    match t.get_mut(k) {
        Some(v) => set_in(v, rest, value, at),
        None => Err(PathError(format!(
            "{at}: no such array in the base scenario"
        ))),
    }
}

fn set_in(v: &mut Value, path: &[Seg], value: &Value, at: &str) -> Result<(), PathError> {
    let Some((seg, rest)) = path.split_first() else {
        *v = value.clone();
        return Ok(());
    };
    let kind = v.type_str();
    match (seg, v) {
        (Seg::Key(k), Value::Table(t)) => set_key(t, k, rest, value, &format!("{at}.{k}")),
        (Seg::Index(i), Value::Array(a)) => {
            let n = a.len();
            match a.get_mut(*i) {
                Some(e) => set_in(e, rest, value, &format!("{at}[{i}]")),
                None => Err(PathError(format!(
                    "{at}[{i}]: index out of range, the base scenario has {n} element(s)"
                ))),
            }
        }
        (Seg::All, Value::Array(a)) if a.is_empty() => Err(PathError(format!(
            "{at}[*]: the array is empty in the base scenario"
        ))),
        (Seg::All, Value::Array(a)) => {
            for (i, e) in a.iter_mut().enumerate() {
                set_in(e, rest, value, &format!("{at}[{i}]"))?;
            }
            Ok(())
        }
        (Seg::Key(_), _) => Err(PathError(format!("{at}: is a {kind}, not a table"))),
        (_, _) => Err(PathError(format!("{at}: is a {kind}, not an array"))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn doc() -> Table {
        toml::from_str(
            "dt = 0.1\n[[arms]]\nname = 'a'\n[[arms.tasks]]\ngoal = [0, 1]\n[[arms]]\nname = 'b'\n",
        )
        .unwrap_or_default()
    }

    #[test]
    fn paths_parse_and_print() {
        let p = parse("arms[*].tasks[0].t_f").unwrap_or_default();
        assert_eq!(
            p,
            vec![
                Seg::Key("arms".into()),
                Seg::All,
                Seg::Key("tasks".into()),
                Seg::Index(0),
                Seg::Key("t_f".into())
            ]
        );
        assert_eq!(first(&p), "arms[0].tasks[0].t_f");
        assert!(parse("arms[x]").is_err());
        assert!(parse("arms..x").is_err());
        assert!(parse("arms[0]x").is_err());
    }

    #[test]
    fn set_edits_every_element_and_refuses_what_is_missing() {
        let mut d = doc();
        let v = Value::Float(0.5);
        assert!(
            set(
                &mut d,
                &parse("arms[*].controller.beta").unwrap_or_default(),
                &v
            )
            .is_ok()
        );
        assert_eq!(d["arms"][1]["controller"]["beta"].as_float(), Some(0.5));
        assert!(
            set(
                &mut d,
                &parse("arms[0].tasks[0].t_f").unwrap_or_default(),
                &v
            )
            .is_ok()
        );
        assert_eq!(d["arms"][0]["tasks"][0]["t_f"].as_float(), Some(0.5));
        let err = set(&mut d, &parse("arms[2].name").unwrap_or_default(), &v);
        assert_eq!(
            err.err().map(|e| e.0),
            Some("arms[2]: index out of range, the base scenario has 2 element(s)".into())
        );
        let err = set(&mut d, &parse("dt.x").unwrap_or_default(), &v);
        assert_eq!(
            err.err().map(|e| e.0),
            Some("dt: is a float, not a table".into())
        );
        assert!(
            set(
                &mut d,
                &parse("obstacles[0].radius").unwrap_or_default(),
                &v
            )
            .is_err()
        );
    }
}
