//! Errors of world files, and the source map that lets every error name its file, line,
//! column and field path (`robots[2].x`).
//!
//! Serde only reports a byte span; the [`SourceMap`] re-reads the file as a spanned TOML
//! tree to turn spans into field paths (for parse errors) and field paths into lines (for
//! the semantic checks that run after deserialisation, which know the path but not the
//! span). Values inside internally tagged tables (`kind = "..."`) are buffered by serde,
//! which loses their spans; for those the error points at the table, and an unknown key
//! is looked up by name inside it.

use thiserror::Error;
use toml::Spanned;
use toml::de::{DeTable, DeValue};

/// Something wrong with a world file. Messages are lowercase and start with
/// `file:line:column:` where the position is known.
#[derive(Debug, Error)]
pub enum WorldError {
    /// The file could not be read. The message includes what the OS said, so `source()` is
    /// `None` and a chain of causes names it once.
    #[error("{file}: cannot read the world file: {io}")]
    Read {
        /// The file as given.
        file: String,
        /// What the OS said.
        io: std::io::Error,
    },
    /// Malformed TOML, an unknown field, a missing field or a value of the wrong type.
    #[error("{}: {message}", at(file, *line, *column, path.as_deref(), message))]
    Parse {
        /// The file (or the name given to [`super::parse`]).
        file: String,
        /// 1-based line, when known.
        line: Option<usize>,
        /// 1-based column (in characters), when known.
        column: Option<usize>,
        /// The field path, when known (`walls[3].width`).
        path: Option<String>,
        /// What is wrong, from the TOML parser or serde.
        message: String,
    },
    /// A well-formed file that describes an impossible or unsupported world.
    #[error("{}: {message}", at(file, *line, *column, Some(path.as_str()), message))]
    Invalid {
        /// The file (or the name given to [`super::parse`]).
        file: String,
        /// 1-based line of the field (or of its table, when the field was left out).
        line: Option<usize>,
        /// 1-based column.
        column: Option<usize>,
        /// The field path (`robots[2]`, `boundary.points[3]`).
        path: String,
        /// What is wrong and the valid range.
        message: String,
    },
    /// A `--set` setting ([`super::Setting`]) that does not fit the world: a misspelt key,
    /// a value of the wrong type or out of range. The file itself was valid.
    #[error("{file} with --set {settings}: {message}")]
    Setting {
        /// The file (or bundled world) the settings were applied to.
        file: String,
        /// The settings, as given.
        settings: String,
        /// The field path, when known.
        path: Option<String>,
        /// What is wrong (with the field path) and the valid range.
        message: String,
    },
}

impl WorldError {
    /// The file the error is about.
    pub fn file(&self) -> &str {
        match self {
            Self::Read { file, .. }
            | Self::Parse { file, .. }
            | Self::Invalid { file, .. }
            | Self::Setting { file, .. } => file,
        }
    }

    /// The field path the error is about, when known.
    pub fn path(&self) -> Option<&str> {
        match self {
            Self::Read { .. } => None,
            Self::Parse { path, .. } | Self::Setting { path, .. } => path.as_deref(),
            Self::Invalid { path, .. } => Some(path),
        }
    }

    /// The 1-based line the error is about, when known.
    pub fn line(&self) -> Option<usize> {
        match self {
            Self::Read { .. } | Self::Setting { .. } => None,
            Self::Parse { line, .. } | Self::Invalid { line, .. } => *line,
        }
    }
}

impl WorldError {
    /// This error, found in the world that `settings` produced from `file`, as an error of
    /// the settings: its line numbers would point into a file the user never saw.
    pub(crate) fn under_settings(self, file: &str, settings: String) -> Self {
        let (path, message) = match self {
            Self::Read { io, .. } => (None, io.to_string()),
            Self::Parse { path, message, .. } => (path, message),
            Self::Invalid { path, message, .. } => (Some(path), message),
            Self::Setting { path, message, .. } => (path, message),
        };
        let message = match path
            .as_deref()
            .filter(|p| !p.is_empty() && !message.starts_with(p))
        {
            Some(p) => format!("{p}: {message}"),
            None => message,
        };
        Self::Setting {
            file: file.to_owned(),
            settings,
            path,
            message,
        }
    }
}

/// `file:line:column: path`, leaving the path out when the message starts with it.
fn at(
    file: &str,
    line: Option<usize>,
    column: Option<usize>,
    path: Option<&str>,
    message: &str,
) -> String {
    let mut s = file.to_owned();
    if let Some(line) = line {
        s.push_str(&format!(":{line}"));
        if let Some(column) = column {
            s.push_str(&format!(":{column}"));
        }
    }
    if let Some(path) = path.filter(|p| !p.is_empty() && !message.starts_with(p)) {
        s.push_str(": ");
        s.push_str(path);
    }
    s
}

/// 1-based (line, column) of byte `offset` in `text`; the column counts characters.
pub(crate) fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let offset = (0..=offset)
        .rev()
        .find(|&o| text.is_char_boundary(o))
        .unwrap_or(0);
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, text[line_start..offset].chars().count() + 1)
}

/// One step of a field path.
#[derive(Debug, Clone, PartialEq)]
enum Step<'a> {
    Key(&'a str),
    Index(usize),
}

fn steps(path: &str) -> Vec<Step<'_>> {
    let mut out = Vec::new();
    for part in path.split('.') {
        let (name, mut rest) = part.split_once('[').map_or((part, ""), |(n, r)| (n, r));
        if !name.is_empty() {
            out.push(Step::Key(name));
        }
        while let Some((index, tail)) = rest.split_once(']') {
            if let Ok(i) = index.parse() {
                out.push(Step::Index(i));
            }
            rest = tail.strip_prefix('[').unwrap_or(tail);
        }
    }
    out
}

/// A spanned view of the file's TOML tree: field paths ↔ positions.
pub(crate) struct SourceMap<'t> {
    file: String,
    text: &'t str,
    root: Option<Spanned<DeTable<'t>>>,
}

impl<'t> SourceMap<'t> {
    /// The map of `text`; a file that does not parse has an empty map (positions then come
    /// from the parse error itself).
    pub(crate) fn new(file: &str, text: &'t str) -> Self {
        Self {
            file: file.to_owned(),
            text,
            root: DeTable::parse(text).ok(),
        }
    }

    pub(crate) fn file(&self) -> &str {
        &self.file
    }

    pub(crate) fn root(&self) -> Option<&DeTable<'t>> {
        self.root.as_ref().map(|r| r.get_ref())
    }

    /// The deepest existing node along `path` and its path (a missing field falls back to
    /// its table, so a defaulted value still points somewhere useful).
    fn node_of(&self, path: &str) -> Option<(String, &Spanned<DeValue<'t>>)> {
        let root = self.root.as_ref()?;
        let mut found = None;
        let mut here = String::new();
        let mut table: Option<&DeTable<'t>> = Some(root.get_ref());
        let mut value: Option<&Spanned<DeValue<'t>>> = None;
        for step in steps(path) {
            let next = match (&step, table, value) {
                (Step::Key(k), Some(t), _) => t.get(*k),
                (Step::Index(i), _, Some(v)) => v.get_ref().as_array().and_then(|a| a.get(*i)),
                _ => None,
            };
            let Some(next) = next else { break };
            here = match step {
                Step::Key(k) => join(&here, k),
                Step::Index(i) => format!("{here}[{i}]"),
            };
            // A `[[robots]]` entry's span is its header line; a key's value span is the value.
            found = Some((here.clone(), next));
            value = Some(next);
            table = next.get_ref().as_table();
        }
        found
    }

    fn span_of(&self, path: &str) -> Option<std::ops::Range<usize>> {
        self.node_of(path).map(|(_, v)| v.span())
    }

    /// (line, column) of `path`, or of its closest existing ancestor.
    pub(crate) fn position(&self, path: &str) -> (Option<usize>, Option<usize>) {
        match self.span_of(path) {
            Some(span) => {
                let (l, c) = line_column(self.text, span.start);
                (Some(l), Some(c))
            }
            None => (None, None),
        }
    }

    /// A semantic error at `path`.
    pub(crate) fn invalid(
        &self,
        path: impl Into<String>,
        message: impl Into<String>,
    ) -> WorldError {
        let path = path.into();
        let (line, column) = self.position(&path);
        WorldError::Invalid {
            file: self.file.clone(),
            line,
            column,
            path,
            message: message.into(),
        }
    }

    /// The path of the deepest node whose span holds `span` (keys count by their own span).
    fn path_at(&self, span: &std::ops::Range<usize>) -> Option<(String, std::ops::Range<usize>)> {
        let root = self.root.as_ref()?;
        let mut best = None;
        walk_table(root.get_ref(), span, "", &mut best);
        best
    }

    /// Converts a TOML/serde error into a [`WorldError::Parse`] with line, column and path.
    pub(crate) fn parse_error(&self, e: &toml::de::Error) -> WorldError {
        let message = e.message().trim().to_owned();
        let mut span = e.span();
        let mut path = None;
        if let Some(s) = span.clone()
            && let Some((p, node)) = self.path_at(&s)
        {
            // An unknown field inside a buffered (tagged) table: serde points at the table;
            // find the key by name inside it.
            if let Some(key) = unknown_field(&message)
                && let Some((kp, key_span)) = self.find_key_under(&p, &node, key)
            {
                path = Some(kp);
                span = Some(key_span);
            } else if let Some(kind) = wrong_type(&message)
                && let Some((kp, value_span)) = self
                    .node_of(&p)
                    .and_then(|(np, n)| find_value(n, &kind, np))
            {
                // A value of the wrong type inside a buffered table: the first value of
                // the type serde names, which is the one it choked on.
                path = Some(kp);
                span = Some(value_span);
            } else {
                path = Some(p);
            }
        }
        let (line, column) = match span {
            Some(s) => {
                let (l, c) = line_column(self.text, s.start);
                (Some(l), Some(c))
            }
            None => (None, None),
        };
        WorldError::Parse {
            file: self.file.clone(),
            line,
            column,
            path,
            message,
        }
    }

    /// The first key named `key` in the subtree at `path` (whose span serde reported as
    /// `span`; an array table reports its header, so look the node up by path), or inside
    /// the span itself for inline tables.
    fn find_key_under(
        &self,
        path: &str,
        span: &std::ops::Range<usize>,
        key: &str,
    ) -> Option<(String, std::ops::Range<usize>)> {
        if let Some((p, node)) = self.node_of(path)
            && let Some(found) = find_key_value(node, None, key, p)
        {
            return Some(found);
        }
        let root = self.root.as_ref()?;
        find_key(root.get_ref(), Some(span), key, "")
    }
}

/// The value a serde "invalid type: ..., expected ..." message names.
#[derive(Debug, PartialEq)]
enum ValueKind {
    String(String),
    Boolean(bool),
    Integer,
    Float,
    Array,
    Table,
    Datetime,
}

fn wrong_type(message: &str) -> Option<ValueKind> {
    let rest = message.strip_prefix("invalid type: ")?;
    let (what, _) = rest.rsplit_once(", expected")?;
    Some(if let Some(s) = what.strip_prefix("string ") {
        ValueKind::String(serde_json::from_str(s).ok()?)
    } else if let Some(b) = what.strip_prefix("boolean `") {
        ValueKind::Boolean(b.starts_with("true"))
    } else if what.starts_with("integer") {
        ValueKind::Integer
    } else if what.starts_with("floating point") {
        ValueKind::Float
    } else if what.starts_with("sequence") {
        ValueKind::Array
    } else if what.starts_with("map") {
        ValueKind::Table
    } else if what.contains("datetime") {
        ValueKind::Datetime
    } else {
        return None;
    })
}

/// The first value in `v` (below its top) of `kind`, with its path and span.
fn find_value(v: &Spanned<DeValue<'_>>, kind: &ValueKind, path: String) -> Found {
    let children: Vec<(String, &Spanned<DeValue<'_>>)> = match v.get_ref() {
        DeValue::Table(t) => t
            .iter()
            .map(|(k, v)| (join(&path, k.get_ref()), v))
            .collect(),
        DeValue::Array(a) => a
            .iter()
            .enumerate()
            .map(|(i, v)| (format!("{path}[{i}]"), v))
            .collect(),
        _ => return None,
    };
    for (p, child) in children {
        let hit = match (child.get_ref(), kind) {
            (DeValue::String(s), ValueKind::String(want)) => s.as_ref() == want,
            (DeValue::Boolean(b), ValueKind::Boolean(want)) => b == want,
            (DeValue::Integer(_), ValueKind::Integer)
            | (DeValue::Float(_), ValueKind::Float)
            | (DeValue::Array(_), ValueKind::Array)
            | (DeValue::Table(_), ValueKind::Table)
            | (DeValue::Datetime(_), ValueKind::Datetime) => true,
            _ => false,
        };
        if hit {
            return Some((p, child.span()));
        }
        if let Some(found) = find_value(child, kind, p) {
            return Some(found);
        }
    }
    None
}

/// The field name of serde's "unknown field `x`, expected ..." message.
fn unknown_field(message: &str) -> Option<&str> {
    let rest = message.strip_prefix("unknown field `")?;
    rest.split_once('`').map(|(k, _)| k)
}

fn contains(outer: &std::ops::Range<usize>, inner: &std::ops::Range<usize>) -> bool {
    outer.start <= inner.start && inner.end <= outer.end
}

fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_owned()
    } else {
        format!("{path}.{key}")
    }
}

type Found = Option<(String, std::ops::Range<usize>)>;

fn walk_table(t: &DeTable<'_>, span: &std::ops::Range<usize>, path: &str, best: &mut Found) {
    for (k, v) in t.iter() {
        let kp = join(path, k.get_ref());
        if contains(&k.span(), span) {
            *best = Some((kp.clone(), k.span()));
        }
        walk_value(v, span, kp, best);
    }
}

fn walk_value(
    v: &Spanned<DeValue<'_>>,
    span: &std::ops::Range<usize>,
    path: String,
    best: &mut Found,
) {
    if contains(&v.span(), span) {
        *best = Some((path.clone(), v.span()));
    }
    match v.get_ref() {
        DeValue::Table(t) => walk_table(t, span, &path, best),
        DeValue::Array(a) => {
            for (i, item) in a.iter().enumerate() {
                walk_value(item, span, format!("{path}[{i}]"), best);
            }
        }
        _ => {}
    }
}

/// The first key named `key` in `t` (and below), restricted to `within` when given.
fn find_key(
    t: &DeTable<'_>,
    within: Option<&std::ops::Range<usize>>,
    key: &str,
    path: &str,
) -> Found {
    for (k, v) in t.iter() {
        let kp = join(path, k.get_ref());
        if k.get_ref() == key && within.is_none_or(|w| contains(w, &k.span())) {
            return Some((kp, k.span()));
        }
        if let Some(found) = find_key_value(v, within, key, kp) {
            return Some(found);
        }
    }
    None
}

fn find_key_value(
    v: &Spanned<DeValue<'_>>,
    within: Option<&std::ops::Range<usize>>,
    key: &str,
    path: String,
) -> Found {
    match v.get_ref() {
        DeValue::Table(t) => find_key(t, within, key, &path),
        DeValue::Array(a) => a
            .iter()
            .enumerate()
            .find_map(|(i, item)| find_key_value(item, within, key, format!("{path}[{i}]"))),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_and_column_count_characters() {
        let text = "a = 1\nbé = 2\n";
        assert_eq!(line_column(text, 0), (1, 1));
        assert_eq!(line_column(text, 6), (2, 1));
        assert_eq!(line_column(text, text.find('=').unwrap()), (1, 3));
        let second_eq = text.rfind('=').unwrap();
        assert_eq!(line_column(text, second_eq), (2, 4));
    }

    #[test]
    fn paths_split_into_keys_and_indices() {
        assert_eq!(
            steps("boundary.points[3][1]"),
            vec![
                Step::Key("boundary"),
                Step::Key("points"),
                Step::Index(3),
                Step::Index(1)
            ]
        );
    }

    #[test]
    fn positions_of_paths() {
        let text = "schema = 1\n[[robots]]\nx = 1\n[[robots]]\nx = 2\ny = 3\n";
        let map = SourceMap::new("w.toml", text);
        assert_eq!(map.position("robots[1].y"), (Some(6), Some(5)));
        // A missing field points at its table.
        assert_eq!(map.position("robots[0].y").0, Some(2));
        assert_eq!(map.position("nothing"), (None, None));
    }
}
