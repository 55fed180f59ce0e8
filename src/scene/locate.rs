//! Naming the field of a serde error: where each key, value and table of a TOML text sits, as
//! field paths such as `walls[1].motion.gamma`, and the turning of a `toml` error span into that
//! path ([`schema_error`]). The scanner ([`scan`]) is lenient and never fails: it is run only
//! on text that already parsed as TOML.
//!
//! Serde's internally tagged enums (`[particles]` by `builder`, a wall's `motion` by `kind`)
//! buffer their fields before choosing the variant, so an error inside one carries the span of
//! the whole table. [`schema_error`] then deserializes the variant's own struct, chosen by the
//! tag, at that path alone ([`focus`]): that second pass goes through the `toml` deserializer
//! and its error carries the span of the bad value.

use super::format::{CsvSpec, HexagonalSpec, ListSpec, PouredSpec, Scene, VibratingSpec};
use crate::util::error::SceneError;
use serde::de::{DeserializeSeed, Deserializer, IgnoredAny, MapAccess, SeqAccess, Visitor};
use serde::Deserialize;
use std::marker::PhantomData;
use std::path::Path;

/// Line and column (1-based, column in characters) of a byte offset.
pub(crate) fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let mut line = 1;
    let mut col = 1;
    for (i, c) in text.char_indices() {
        if i >= offset {
            break;
        }
        if c == '\n' {
            line += 1;
            col = 1;
        } else {
            col += 1;
        }
    }
    (line, col)
}

/// One step of a field path.
#[derive(Debug, Clone, PartialEq)]
pub enum Seg {
    /// A table key.
    Key(String),
    /// An array index.
    Index(usize),
}

/// A field path as written in messages: `walls[1].motion.gamma`.
pub fn fmt_path(p: &[Seg]) -> String {
    let mut s = String::new();
    for seg in p {
        match seg {
            Seg::Key(k) => {
                if !s.is_empty() {
                    s.push('.');
                }
                s.push_str(k);
            }
            Seg::Index(i) => s.push_str(&format!("[{i}]")),
        }
    }
    s
}

/// What an [`Entry`] spans.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Kind {
    /// A key (one part of a dotted key).
    Key,
    /// A value.
    Value,
    /// A `[table]` or `[[array of tables]]` header and its body.
    Table,
}

/// A key, value or table of the text, with its byte span and field path.
#[derive(Debug, Clone)]
pub struct Entry {
    /// First byte.
    pub start: usize,
    /// One past the last byte.
    pub end: usize,
    /// The field path.
    pub path: Vec<Seg>,
    /// What it is.
    pub kind: Kind,
}

const MAX_DEPTH: usize = 64;

fn is_bare(c: u8) -> bool {
    c.is_ascii_alphanumeric() || c == b'_' || c == b'-'
}

struct Scanner<'a> {
    b: &'a [u8],
    pos: usize,
    out: Vec<Entry>,
}

impl Scanner<'_> {
    fn peek(&self) -> Option<u8> {
        self.b.get(self.pos).copied()
    }
    fn at(&self, k: usize) -> Option<u8> {
        self.b.get(self.pos + k).copied()
    }
    fn skip_ws(&mut self) {
        while matches!(self.peek(), Some(b' ' | b'\t')) {
            self.pos += 1;
        }
    }
    fn skip_line(&mut self) {
        while !matches!(self.peek(), None | Some(b'\n')) {
            self.pos += 1;
        }
    }
    fn skip_ws_nl(&mut self) {
        loop {
            let p = self.pos;
            self.skip_ws();
            if self.peek() == Some(b'#') {
                self.skip_line();
            }
            if matches!(self.peek(), Some(b'\n' | b'\r')) {
                self.pos += 1;
            }
            if self.pos == p {
                break;
            }
        }
    }
    fn lossy(&self, s: usize, e: usize) -> String {
        let e = e.min(self.b.len());
        let s = s.min(e);
        String::from_utf8_lossy(&self.b[s..e]).into_owned()
    }

    /// A bare or quoted key: its text and span.
    fn simple_key(&mut self) -> Option<(String, usize, usize)> {
        let start = self.pos;
        match self.peek()? {
            q @ (b'"' | b'\'') => {
                self.pos += 1;
                let s = self.pos;
                while let Some(c) = self.peek() {
                    if c == b'\\' && q == b'"' {
                        self.pos += 2;
                        continue;
                    }
                    if c == q || c == b'\n' {
                        break;
                    }
                    self.pos += 1;
                }
                let text = self.lossy(s, self.pos);
                if self.peek() == Some(q) {
                    self.pos += 1;
                }
                self.pos = self.pos.min(self.b.len());
                Some((text, start, self.pos))
            }
            c if is_bare(c) => {
                while matches!(self.peek(), Some(c) if is_bare(c)) {
                    self.pos += 1;
                }
                Some((self.lossy(start, self.pos), start, self.pos))
            }
            _ => None,
        }
    }

    /// A dotted key after `prefix`; records an entry for each of its parts.
    fn dotted_key(&mut self, prefix: &[Seg]) -> Option<Vec<Seg>> {
        let mut path = prefix.to_vec();
        loop {
            self.skip_ws();
            let (k, s, e) = self.simple_key()?;
            path.push(Seg::Key(k));
            self.out.push(Entry {
                start: s,
                end: e,
                path: path.clone(),
                kind: Kind::Key,
            });
            self.skip_ws();
            if self.peek() == Some(b'.') {
                self.pos += 1;
            } else {
                return Some(path);
            }
        }
    }

    fn keyval(&mut self, prefix: &[Seg], depth: usize) {
        let Some(path) = self.dotted_key(prefix) else {
            return;
        };
        self.skip_ws();
        if self.peek() != Some(b'=') {
            return;
        }
        self.pos += 1;
        self.skip_ws();
        self.value(path, depth);
    }

    fn string(&mut self, q: u8) {
        let triple = self.at(1) == Some(q) && self.at(2) == Some(q);
        self.pos += if triple { 3 } else { 1 };
        while let Some(c) = self.peek() {
            if c == b'\\' && q == b'"' {
                self.pos += 2;
                continue;
            }
            if triple {
                if c == q && self.at(1) == Some(q) && self.at(2) == Some(q) {
                    self.pos += 3;
                    while self.peek() == Some(q) {
                        self.pos += 1;
                    }
                    break;
                }
            } else if c == q {
                self.pos += 1;
                break;
            } else if c == b'\n' {
                break;
            }
            self.pos += 1;
        }
        self.pos = self.pos.min(self.b.len());
    }

    fn value(&mut self, path: Vec<Seg>, depth: usize) {
        let start = self.pos;
        if depth > MAX_DEPTH {
            self.skip_line();
            return;
        }
        match self.peek() {
            None => return,
            Some(b'{') => {
                self.pos += 1;
                loop {
                    self.skip_ws_nl();
                    match self.peek() {
                        None => break,
                        Some(b'}') => {
                            self.pos += 1;
                            break;
                        }
                        Some(b',') => self.pos += 1,
                        Some(_) => {
                            let p = self.pos;
                            self.keyval(&path, depth + 1);
                            if self.pos == p {
                                self.pos += 1;
                            }
                        }
                    }
                }
            }
            Some(b'[') => {
                self.pos += 1;
                let mut idx = 0;
                loop {
                    self.skip_ws_nl();
                    match self.peek() {
                        None => break,
                        Some(b']') => {
                            self.pos += 1;
                            break;
                        }
                        Some(b',') => {
                            self.pos += 1;
                            idx += 1;
                        }
                        Some(_) => {
                            let p = self.pos;
                            let mut q = path.clone();
                            q.push(Seg::Index(idx));
                            self.value(q, depth + 1);
                            if self.pos == p {
                                self.pos += 1;
                            }
                        }
                    }
                }
            }
            Some(q @ (b'"' | b'\'')) => self.string(q),
            Some(_) => {
                while !matches!(
                    self.peek(),
                    None | Some(b',' | b']' | b'}' | b'\n' | b'\r' | b'#')
                ) {
                    self.pos += 1;
                }
                let mut e = self.pos;
                while e > start && matches!(self.b[e - 1], b' ' | b'\t') {
                    e -= 1;
                }
                self.out.push(Entry {
                    start,
                    end: e,
                    path,
                    kind: Kind::Value,
                });
                return;
            }
        }
        self.out.push(Entry {
            start,
            end: self.pos,
            path,
            kind: Kind::Value,
        });
    }
}

/// Every key, value and `[table]` of `text` with its span and field path.
pub fn scan(text: &str) -> Vec<Entry> {
    let mut s = Scanner {
        b: text.as_bytes(),
        pos: 0,
        out: Vec::new(),
    };
    let mut prefix: Vec<Seg> = Vec::new();
    // arrays of tables seen so far (key path, number of elements)
    let mut aot: Vec<(Vec<String>, usize)> = Vec::new();
    let mut open: Option<usize> = None;
    loop {
        s.skip_ws_nl();
        let Some(c) = s.peek() else { break };
        if c != b'[' {
            let p = s.pos;
            s.keyval(&prefix, 0);
            if s.pos == p {
                s.pos += 1;
            }
            continue;
        }
        let start = s.pos;
        if let Some(i) = open {
            s.out[i].end = start;
        }
        let double = s.at(1) == Some(b'[');
        s.pos += if double { 2 } else { 1 };
        let mut keys: Vec<String> = Vec::new();
        let mut spans: Vec<(usize, usize)> = Vec::new();
        loop {
            s.skip_ws();
            match s.simple_key() {
                Some((k, a, b)) => {
                    keys.push(k);
                    spans.push((a, b));
                }
                None => break,
            }
            s.skip_ws();
            if s.peek() == Some(b'.') {
                s.pos += 1;
            } else {
                break;
            }
        }
        s.skip_ws();
        for _ in 0..2 {
            if s.peek() == Some(b']') {
                s.pos += 1;
            }
        }
        let mut path = Vec::new();
        for n in 0..keys.len() {
            let kp = &keys[..=n];
            path.push(Seg::Key(keys[n].clone()));
            s.out.push(Entry {
                start: spans[n].0,
                end: spans[n].1,
                path: path.clone(),
                kind: Kind::Key,
            });
            if double && n + 1 == keys.len() {
                aot.retain(|(p, _)| !(p.len() > kp.len() && p.starts_with(kp)));
                let idx = match aot.iter_mut().find(|(p, _)| p.as_slice() == kp) {
                    Some(e) => {
                        e.1 += 1;
                        e.1 - 1
                    }
                    None => {
                        aot.push((kp.to_vec(), 1));
                        0
                    }
                };
                path.push(Seg::Index(idx));
            } else if let Some((_, c)) = aot.iter().find(|(p, _)| p.as_slice() == kp) {
                path.push(Seg::Index(c.saturating_sub(1)));
            }
        }
        s.out.push(Entry {
            start,
            end: text.len(),
            path: path.clone(),
            kind: Kind::Table,
        });
        open = Some(s.out.len() - 1);
        prefix = path;
    }
    s.out
}

/// The entry a serde error span points at: exactly a key, exactly a value, a `[table]`
/// starting there, or else the smallest entry containing the span.
pub fn resolve(entries: &[Entry], start: usize, end: usize) -> Option<&Entry> {
    let exact = |k: Kind| {
        entries
            .iter()
            .find(|e| e.kind == k && e.start == start && e.end == end)
    };
    exact(Kind::Key)
        .or_else(|| exact(Kind::Value))
        .or_else(|| {
            entries
                .iter()
                .find(|e| e.kind == Kind::Table && e.start == start)
        })
        .or_else(|| {
            entries
                .iter()
                .filter(|e| e.start <= start && end <= e.end && e.start < e.end)
                .min_by_key(|e| e.end - e.start)
        })
}

/// A TOML syntax error with its line and column. An integer beyond TOML's signed 64 bits (a
/// seed of 2^63 or more) is a syntax error to the parser: it is reported against its field.
pub(crate) fn syntax_error(text: &str, file: &str, err: &toml::de::Error) -> SceneError {
    let span = err.span();
    let (line, column) = span.as_ref().map_or((1, 1), |s| line_col(text, s.start));
    let msg: Vec<&str> = err.message().lines().map(str::trim).collect();
    let mut message = format!("TOML syntax error: {}", msg.join("; "));
    if err.message().contains("fit in target type") {
        if let Some(s) = &span {
            let entries = scan(text);
            if let Some(e) = resolve(&entries, s.start, s.end).filter(|e| e.kind == Kind::Value) {
                message = format!(
                    "field `{}` = {}: does not fit a TOML integer (signed 64-bit: [{}, {}])",
                    fmt_path(&e.path),
                    text.get(e.start..e.end).unwrap_or("?").trim(),
                    i64::MIN,
                    i64::MAX
                );
            }
        }
    }
    SceneError::Parse {
        file: file.to_string(),
        line,
        column,
        message,
    }
}

/// The first backquoted word of a serde message (`unknown field `dtt`, ...` gives `dtt`).
fn quoted_name(message: &str, prefix: &str) -> Option<String> {
    let rest = message.strip_prefix(prefix)?.strip_prefix('`')?;
    Some(rest[..rest.find('`')?].to_string())
}

/// Turn a serde error on syntactically valid TOML into a message naming the field path.
pub(crate) fn schema_error(text: &str, file: &str, err: &toml::de::Error) -> SceneError {
    let entries = scan(text);
    let message = err.message().trim().to_string();
    let mut span = err.span();
    let locate = |span: &Option<std::ops::Range<usize>>| {
        span.as_ref()
            .and_then(|s| resolve(&entries, s.start, s.end))
            .map(|e| (e.path.clone(), e.kind))
            .unwrap_or((Vec::new(), Kind::Table))
    };
    let (mut path, mut kind) = locate(&span);
    // errors inside internally tagged enums point at the whole enum: look again at the variant
    if let Some(e2) = variant_error(text, &path) {
        let span2 = e2.span();
        let (p2, k2) = locate(&span2);
        if p2.len() > path.len() && p2.starts_with(&path) {
            (span, path, kind) = (span2, p2, k2);
        }
    }
    let unknown = quoted_name(&message, "unknown field ");
    let missing = quoted_name(&message, "missing field ");
    if let (Some(k), true) = (&unknown, kind != Kind::Key) {
        // the span is the enclosing table: find the offending key inside it
        let (s, e) = span.as_ref().map_or((0, text.len()), |r| (r.start, r.end));
        if let Some(hit) = entries.iter().find(|x| {
            x.kind == Kind::Key
                && x.start >= s
                && x.end <= e
                && x.path.len() > path.len()
                && x.path.starts_with(&path)
                && x.path.last() == Some(&Seg::Key(k.clone()))
        }) {
            path = hit.path.clone();
            span = Some(hit.start..hit.end);
        } else {
            path.push(Seg::Key(k.clone()));
        }
    }
    let (line, column) = span.map_or((1, 1), |s| line_col(text, s.start));
    let here = fmt_path(&path);
    let message = if let Some(k) = unknown {
        let rest = message
            .strip_prefix(&format!("unknown field `{k}`"))
            .unwrap_or("");
        format!("unknown field `{here}`{rest}")
    } else if let Some(k) = missing {
        path.push(Seg::Key(k));
        format!("missing required field `{}`", fmt_path(&path))
    } else if here.is_empty() {
        message
    } else {
        format!("field `{here}`: {message}")
    };
    SceneError::Parse {
        file: file.to_string(),
        line,
        column,
        message,
    }
}

/// Deserializes the variant struct of `tag` at `path` (see [`focus`]).
type VariantPass = fn(&str, &[Seg], &str) -> Option<toml::de::Error>;

/// The variant struct of each `builder` of `[particles]`, by tag (the serde names of
/// [`super::ParticlesSpec`]'s variants).
pub(crate) const BUILDERS: [(&str, VariantPass); 4] = [
    ("list", focus::<ListSpec>),
    ("csv", focus::<CsvSpec>),
    ("poured", focus::<PouredSpec>),
    ("hexagonal", focus::<HexagonalSpec>),
];

/// The fields of a tagged variant that has none (`kind = "static"`): the tag alone.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct NoFields {}

/// The variant struct of each wall motion `kind` ([`super::MotionSpec`]; `static` has no
/// fields).
pub(crate) const MOTIONS: [(&str, VariantPass); 2] = [
    ("static", focus::<NoFields>),
    ("vibrating", focus::<VibratingSpec>),
];

/// The tags of [`MOTIONS`] whose serde variant is a unit variant. Serde lets a unit variant of
/// an internally tagged enum ignore every other key of its table, where a struct variant
/// refuses them (`deny_unknown_fields`); [`unused_fields`] gives these the same rule.
const UNIT_MOTIONS: [&str; 1] = ["static"];

/// The one rule of every tagged table (`[particles]` by `builder`, each `motion` by `kind`): it
/// holds its tag and the fields of its variant, nothing else. Struct variants get it from
/// serde; for the unit variants ([`UNIT_MOTIONS`]) this second look deserializes the table
/// alone as a struct without fields. Returns the error of the first table with a key its
/// variant does not use, naming the key (its span is the key's).
fn unused_fields(text: &str, file: &str, doc: &toml::Table) -> Option<SceneError> {
    for list in ["walls", "surfaces"] {
        let Some(items) = doc.get(list).and_then(|v| v.as_array()) else {
            continue;
        };
        for (k, item) in items.iter().enumerate() {
            let Some(motion) = item.get("motion").and_then(|m| m.as_table()) else {
                continue;
            };
            let Some(kind) = motion.get("kind").and_then(|t| t.as_str()) else {
                continue;
            };
            // cheap look first: only a table with another key is deserialized again
            if !UNIT_MOTIONS.contains(&kind) || motion.len() == 1 {
                continue;
            }
            let path = [
                Seg::Key(list.to_string()),
                Seg::Index(k),
                Seg::Key("motion".into()),
            ];
            let (_, pass) = MOTIONS.iter().find(|(name, _)| *name == kind)?;
            let e = pass(text, &path, "kind")?;
            return Some(match schema_error(text, file, &e) {
                SceneError::Parse {
                    line,
                    column,
                    message,
                    ..
                } => SceneError::Parse {
                    file: file.to_string(),
                    line,
                    column,
                    message: message.replace(
                        ", there are no fields",
                        &format!(
                            ": kind = {kind:?} takes no other field (only `kind = \"vibrating\"` has `gamma` or `amplitude`, `frequency` and `phase`)"
                        ),
                    ),
                },
                other => other,
            });
        }
    }
    None
}

/// For an error at `path` inside `[particles]` or a wall's `motion`: the error of the variant
/// struct its tag names, deserialized alone at that table (None when the tag is missing or
/// unknown, or the variant alone deserializes).
fn variant_error(text: &str, path: &[Seg]) -> Option<toml::de::Error> {
    let doc: toml::Table = text.parse().ok()?;
    let (at, tag_key, tag, table): (&[Seg], &str, &str, &[(&str, VariantPass)]) = match path {
        [Seg::Key(p), ..] if p == "particles" => {
            let tag = doc.get("particles")?.get("builder")?.as_str()?;
            (&path[..1], "builder", tag, &BUILDERS)
        }
        [Seg::Key(w), Seg::Index(k), Seg::Key(m), ..]
            if (w == "walls" || w == "surfaces") && m == "motion" =>
        {
            let motion = doc.get(w.as_str())?.get(*k)?.get("motion")?;
            (&path[..3], "kind", motion.get("kind")?.as_str()?, &MOTIONS)
        }
        _ => return None,
    };
    let (_, pass) = table.iter().find(|(name, _)| *name == tag)?;
    pass(text, at, tag_key)
}

/// Deserialize `T` from the table at `path` of the TOML `text`, with the key `tag` skipped and
/// everything outside the path ignored; returns the error, whose span is that of the bad key or
/// value (the `toml` deserializer sets it).
fn focus<T: serde::de::DeserializeOwned>(
    text: &str,
    path: &[Seg],
    tag: &str,
) -> Option<toml::de::Error> {
    let seed = Focus::<T> {
        path,
        tag,
        out: PhantomData,
    };
    seed.deserialize(toml::Deserializer::new(text)).err()
}

/// Walks `path` through maps and sequences (ignoring every other entry) and deserializes `T`
/// at its end.
struct Focus<'a, T> {
    path: &'a [Seg],
    tag: &'a str,
    out: PhantomData<T>,
}

impl<'de, T: Deserialize<'de>> DeserializeSeed<'de> for Focus<'_, T> {
    type Value = ();

    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
        match self.path.first() {
            Some(Seg::Index(_)) => d.deserialize_seq(self),
            _ => d.deserialize_map(self),
        }
    }
}

impl<'de, T: Deserialize<'de>> Visitor<'de> for Focus<'_, T> {
    type Value = ();

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        write!(
            f,
            "a table or an array on the way to `{}`",
            fmt_path(self.path)
        )
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<(), A::Error> {
        match self.path.split_first() {
            None => {
                let skip = SkipTag { map, tag: self.tag };
                T::deserialize(serde::de::value::MapAccessDeserializer::new(skip))?;
            }
            Some((Seg::Key(k), rest)) => {
                while let Some(key) = map.next_key::<String>()? {
                    if key == *k {
                        map.next_value_seed(Focus::<T> {
                            path: rest,
                            tag: self.tag,
                            out: PhantomData,
                        })?;
                    } else {
                        map.next_value::<IgnoredAny>()?;
                    }
                }
            }
            Some((Seg::Index(_), _)) => {
                return Err(serde::de::Error::custom("expected an array, found a table"))
            }
        }
        Ok(())
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<(), A::Error> {
        let Some((Seg::Index(i), rest)) = self.path.split_first() else {
            return Err(serde::de::Error::custom("expected a table, found an array"));
        };
        let mut k = 0;
        loop {
            let more = if k == *i {
                seq.next_element_seed(Focus::<T> {
                    path: rest,
                    tag: self.tag,
                    out: PhantomData,
                })?
                .is_some()
            } else {
                seq.next_element::<IgnoredAny>()?.is_some()
            };
            if !more {
                return Ok(());
            }
            k += 1;
        }
    }
}

/// A map with the entry `tag` left out.
struct SkipTag<'t, A> {
    map: A,
    tag: &'t str,
}

impl<'de, A: MapAccess<'de>> MapAccess<'de> for SkipTag<'_, A> {
    type Error = A::Error;

    fn next_key_seed<K: DeserializeSeed<'de>>(
        &mut self,
        seed: K,
    ) -> Result<Option<K::Value>, A::Error> {
        let mut seed = seed;
        loop {
            match self.map.next_key_seed(KeyOrTag {
                seed,
                tag: self.tag,
            })? {
                None => return Ok(None),
                Some(Ok(key)) => return Ok(Some(key)),
                Some(Err(back)) => {
                    self.map.next_value::<IgnoredAny>()?;
                    seed = back;
                }
            }
        }
    }

    fn next_value_seed<V: DeserializeSeed<'de>>(&mut self, seed: V) -> Result<V::Value, A::Error> {
        self.map.next_value_seed(seed)
    }
}

/// A key seed that hands itself back (`Err`) when the key is `tag`.
struct KeyOrTag<'t, K> {
    seed: K,
    tag: &'t str,
}

impl<'de, K: DeserializeSeed<'de>> DeserializeSeed<'de> for KeyOrTag<'_, K> {
    type Value = Result<K::Value, K>;

    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        let key = String::deserialize(d)?;
        if key == self.tag {
            return Ok(Err(self.seed));
        }
        self.seed
            .deserialize(serde::de::value::StringDeserializer::<D::Error>::new(key))
            .map(Ok)
    }
}

impl Scene {
    /// Read and parse a scene file (no validation): only a regular file of at most
    /// [`super::MAX_SCENE_BYTES`] ([`crate::util::fs::read_regular`]).
    pub fn from_file(path: &Path) -> Result<Scene, SceneError> {
        let text = crate::util::fs::read_regular_string(path, super::MAX_SCENE_BYTES, "scene file")
            .map_err(|e| SceneError::Io {
                file: path.display().to_string(),
                message: e.to_string(),
            })?;
        Scene::from_toml_str(&text, &path.display().to_string())
    }

    /// Parse TOML text; `file` names the source in errors. Syntax errors give the line and
    /// column; unknown, missing and mistyped fields are named by their full path
    /// (`walls[1].motion.gama`).
    pub fn from_toml_str(text: &str, file: &str) -> Result<Scene, SceneError> {
        let doc = match text.parse::<toml::Table>() {
            Ok(doc) => doc,
            Err(e) => return Err(syntax_error(text, file, &e)),
        };
        let scene = toml::from_str::<Scene>(text).map_err(|e| schema_error(text, file, &e))?;
        match unused_fields(text, file, &doc) {
            Some(e) => Err(e),
            None => Ok(scene),
        }
    }
}
