//! Where things are in a TOML scene: from a field path to its line, and back.
//!
//! serde gives typed values but forgets positions, and plume-core's validation names a
//! link and a field but knows nothing of files. Both are tied back to the text here,
//! through toml's span-keeping document tree ([`DeTable`]): a path such as
//! `link[1].joint.axis` finds the span of its key, and an error's byte offset finds
//! the deepest path that contains it.

use std::ops::Range;
use toml::de::{DeTable, DeValue};
use toml::Spanned;

/// One step of a field path.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) enum Seg {
    /// A table key.
    Key(String),
    /// An array element.
    Index(usize),
}

/// `Seg::Key` from a `&str`.
pub(crate) fn key(k: &str) -> Seg {
    Seg::Key(k.to_owned())
}

/// The parsed document, kept for its spans.
pub(crate) struct Doc<'i> {
    root: Spanned<DeTable<'i>>,
}

impl<'i> Doc<'i> {
    pub fn new(root: Spanned<DeTable<'i>>) -> Self {
        Self { root }
    }

    /// The document tree, to deserialize from.
    pub fn root(&self) -> &Spanned<DeTable<'i>> {
        &self.root
    }

    /// The span that best marks `path`: the key of its last table step (the line where
    /// the field is written), or the element itself for an array step.
    pub fn span(&self, path: &[Seg]) -> Option<Range<usize>> {
        let mut here: Option<&Spanned<DeValue<'i>>> = None;
        let mut best = None;
        for seg in path {
            match seg {
                Seg::Key(k) => {
                    let table = match here {
                        None => self.root.get_ref(),
                        Some(v) => v.get_ref().as_table()?,
                    };
                    let (key_span, v) = table.get_key_value(k.as_str())?;
                    best = Some(key_span.span());
                    here = Some(v);
                }
                Seg::Index(i) => {
                    let v = here?.get_ref().as_array()?.get(*i)?;
                    best = Some(v.span());
                    here = Some(v);
                }
            }
        }
        best
    }

    /// The span of `path`, or the nearest enclosing path that exists, or the start of
    /// the file.
    pub fn span_or_parent(&self, path: &[Seg]) -> Range<usize> {
        (0..=path.len())
            .rev()
            .find_map(|n| self.span(&path[..n]))
            .unwrap_or(0..0)
    }

    /// The deepest path whose key or value span contains byte offset `at`.
    pub fn path_at(&self, at: usize) -> Vec<Seg> {
        let mut path = Vec::new();
        descend_table(self.root.get_ref(), at, &mut path);
        path
    }

    /// A path written for people: `link "upper".joint.axis`, `world.dt`,
    /// `link[2].inertia[1]` (a link without a readable name keeps its index).
    pub fn display(&self, path: &[Seg]) -> String {
        let mut out = String::new();
        for (n, seg) in path.iter().enumerate() {
            match seg {
                Seg::Index(i) if n == 1 && path[0] == key("link") => match self.link_name(*i) {
                    Some(name) => {
                        out.truncate(0);
                        out.push_str(&format!("link \"{name}\""));
                    }
                    None => out.push_str(&format!("[{i}]")),
                },
                Seg::Index(i) => out.push_str(&format!("[{i}]")),
                Seg::Key(k) => {
                    if !out.is_empty() {
                        out.push('.');
                    }
                    out.push_str(k);
                }
            }
        }
        if out.is_empty() {
            out.push_str("(document)");
        }
        out
    }

    /// The `name` of the i-th `[[link]]`, if it is a string.
    pub fn link_name(&self, i: usize) -> Option<&str> {
        let links = self.root.get_ref().get("link")?.get_ref().as_array()?;
        links
            .get(i)?
            .get_ref()
            .as_table()?
            .get("name")?
            .get_ref()
            .as_str()
    }

    /// Every float in the document that is NaN or infinite, with its path and span.
    pub fn non_finite(&self) -> Vec<(Vec<Seg>, Range<usize>, String)> {
        let mut out = Vec::new();
        let mut path = Vec::new();
        for (k, v) in self.root.get_ref() {
            path.push(Seg::Key(k.get_ref().to_string()));
            scan_value(v, &mut path, &mut out);
            path.pop();
        }
        out.sort_by_key(|(_, span, _)| span.start);
        out
    }
}

fn contains(span: &Range<usize>, at: usize) -> bool {
    span.start <= at && at < span.end.max(span.start + 1)
}

fn descend_table(t: &DeTable<'_>, at: usize, path: &mut Vec<Seg>) {
    for (k, v) in t {
        if contains(&k.span(), at) {
            path.push(Seg::Key(k.get_ref().to_string()));
            return;
        }
        if contains(&v.span(), at) {
            path.push(Seg::Key(k.get_ref().to_string()));
            descend_value(v.get_ref(), at, path);
            return;
        }
    }
    // Tables written with `[header]` lines may not span their contents; look inside.
    for (k, v) in t {
        let mut inner = Vec::new();
        match v.get_ref() {
            DeValue::Table(sub) => descend_table(sub, at, &mut inner),
            DeValue::Array(_) => descend_value(v.get_ref(), at, &mut inner),
            _ => continue,
        }
        if !inner.is_empty() {
            path.push(Seg::Key(k.get_ref().to_string()));
            path.extend(inner);
            return;
        }
    }
}

fn descend_value(v: &DeValue<'_>, at: usize, path: &mut Vec<Seg>) {
    match v {
        DeValue::Table(t) => descend_table(t, at, path),
        DeValue::Array(items) => {
            for (i, item) in items.iter().enumerate() {
                if contains(&item.span(), at) {
                    path.push(Seg::Index(i));
                    descend_value(item.get_ref(), at, path);
                    return;
                }
            }
            for (i, item) in items.iter().enumerate() {
                if let DeValue::Table(t) = item.get_ref() {
                    let mut inner = Vec::new();
                    descend_table(t, at, &mut inner);
                    if !inner.is_empty() {
                        path.push(Seg::Index(i));
                        path.extend(inner);
                        return;
                    }
                }
            }
        }
        _ => {}
    }
}

fn scan_value(
    v: &Spanned<DeValue<'_>>,
    path: &mut Vec<Seg>,
    out: &mut Vec<(Vec<Seg>, Range<usize>, String)>,
) {
    match v.get_ref() {
        DeValue::Float(f) if f.as_str().parse::<f64>().is_ok_and(|x| !x.is_finite()) => {
            out.push((path.clone(), v.span(), f.as_str().to_owned()));
        }
        DeValue::Array(items) => {
            for (i, item) in items.iter().enumerate() {
                path.push(Seg::Index(i));
                scan_value(item, path, out);
                path.pop();
            }
        }
        DeValue::Table(t) => {
            for (k, item) in t {
                path.push(Seg::Key(k.get_ref().to_string()));
                scan_value(item, path, out);
                path.pop();
            }
        }
        _ => {}
    }
}
