//! The span tree of a TOML document (every key and value), and byte offsets as 1-based
//! lines and columns.

use std::ops::Range;

use toml::Spanned;
use toml::de::{DeTable, DeValue};

use super::path::*;

/// Spans of one TOML value and, for tables and arrays, of everything inside it.
#[derive(Debug, Clone)]
pub(super) struct Node {
    /// Byte span of the value; for `[header]` tables the header, for the root `0..0`.
    pub(super) span: Range<usize>,
    pub(super) kind: Kind,
}

#[derive(Debug, Clone)]
pub(super) enum Kind {
    Scalar,
    Array(Vec<Node>),
    Table(Vec<Entry>),
}

#[derive(Debug, Clone)]
pub(super) struct Entry {
    pub(super) key: String,
    pub(super) key_span: Range<usize>,
    pub(super) value: Node,
}

impl Node {
    pub(super) fn from_table(table: &Spanned<DeTable<'_>>) -> Self {
        Self {
            span: table.span(),
            kind: Self::table_kind(table.get_ref()),
        }
    }

    pub(super) fn from_value(value: &Spanned<DeValue<'_>>) -> Self {
        let kind = match value.get_ref() {
            DeValue::Table(table) => Self::table_kind(table),
            DeValue::Array(array) => Kind::Array(array.iter().map(Self::from_value).collect()),
            _ => Kind::Scalar,
        };
        Self {
            span: value.span(),
            kind,
        }
    }

    pub(super) fn table_kind(table: &DeTable<'_>) -> Kind {
        Kind::Table(
            table
                .iter()
                .map(|(key, value)| Entry {
                    key: key.get_ref().to_string(),
                    key_span: key.span(),
                    value: Self::from_value(value),
                })
                .collect(),
        )
    }

    /// The deepest node along `path`, and the span of the key that led to it if the whole
    /// path was found and ends with a key.
    pub(super) fn find(&self, path: &[Seg]) -> (&Node, Option<Range<usize>>) {
        let mut node = self;
        let mut key_span = None;
        for seg in path {
            let next = match (&node.kind, seg) {
                (Kind::Table(entries), Seg::Key(key)) => entries
                    .iter()
                    .find(|entry| &entry.key == key)
                    .map(|entry| (&entry.value, Some(entry.key_span.clone()))),
                (Kind::Array(items), Seg::Index(index)) => {
                    items.get(*index).map(|item| (item, None))
                }
                _ => None,
            };
            match next {
                Some((child, span)) => {
                    node = child;
                    key_span = span;
                }
                None => return (node, None),
            }
        }
        (node, key_span)
    }

    /// Every keyed entry below this node, with its full path.
    pub(super) fn entries<'a>(&'a self, path: &mut Vec<Seg>, out: &mut Vec<(Vec<Seg>, &'a Entry)>) {
        match &self.kind {
            Kind::Scalar => {}
            Kind::Array(items) => {
                for (index, item) in items.iter().enumerate() {
                    path.push(Seg::Index(index));
                    item.entries(path, out);
                    path.pop();
                }
            }
            Kind::Table(entries) => {
                for entry in entries {
                    path.push(Seg::Key(entry.key.clone()));
                    out.push((path.clone(), entry));
                    entry.value.entries(path, out);
                    path.pop();
                }
            }
        }
    }
}

/// 1-based line and column (in characters) of a byte offset; clamped to the text.
pub(super) fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let mut column = before[line_start..].chars().count() + 1;
    // A byte-order mark is invisible in editors: do not count it.
    if line_start == 0 && offset > 0 && text.starts_with('\u{feff}') {
        column -= 1;
    }
    (line, column)
}
