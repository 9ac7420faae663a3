//! Scene paths and where a value came from: the segments of a path
//! (`stages[1].e11.strain`), the 1-based line and column of a path in YAML
//! text (a deserializer seed that walks down the path and fails on purpose
//! at its node, so that serde_yaml attaches the node's location), and the
//! `--set` override that put a value there.

use super::SceneError;
use serde::de::{self, DeserializeSeed, IgnoredAny, MapAccess, SeqAccess, Visitor};
use std::cell::Cell;
use std::fmt;

/// One segment of a scene path: a mapping key or a list index.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) enum Seg {
    Key(String),
    Index(usize),
}

/// Split a scene path (`stages[1].e11.strain`, `stages.1.steps`) into segments.
pub(crate) fn segments(path: &str) -> Vec<Seg> {
    let mut out = Vec::new();
    for part in path.replace('[', ".").replace(']', "").split('.') {
        if part.is_empty() || part == "?" {
            continue;
        }
        match part.parse::<usize>() {
            Ok(i) => out.push(Seg::Index(i)),
            Err(_) => out.push(Seg::Key(part.to_string())),
        }
    }
    out
}

/// Render segments as a scene path, `stages[1].steps`.
pub(crate) fn render_path(segs: &[Seg]) -> String {
    let mut s = String::new();
    for seg in segs {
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

/// The error of the walk at its node; the walk sets its flag as it fails
/// there, so a syntax error of the text is not taken for the node.
const FOUND: &str = "the node of the path";

/// Fails at whatever node it is given, and says so in its flag.
struct Here<'a>(&'a Cell<bool>);

impl Here<'_> {
    fn found<E: de::Error>(&self) -> E {
        self.0.set(true);
        E::custom(FOUND)
    }
}

impl<'de> Visitor<'de> for Here<'_> {
    type Value = ();
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("any node")
    }
    fn visit_bool<E: de::Error>(self, _: bool) -> Result<(), E> {
        Err(self.found())
    }
    fn visit_i64<E: de::Error>(self, _: i64) -> Result<(), E> {
        Err(self.found())
    }
    fn visit_u64<E: de::Error>(self, _: u64) -> Result<(), E> {
        Err(self.found())
    }
    fn visit_f64<E: de::Error>(self, _: f64) -> Result<(), E> {
        Err(self.found())
    }
    fn visit_str<E: de::Error>(self, _: &str) -> Result<(), E> {
        Err(self.found())
    }
    fn visit_unit<E: de::Error>(self) -> Result<(), E> {
        Err(self.found())
    }
    fn visit_none<E: de::Error>(self) -> Result<(), E> {
        Err(self.found())
    }
    fn visit_some<D: de::Deserializer<'de>>(self, _: D) -> Result<(), D::Error> {
        Err(self.found())
    }
    fn visit_seq<A: SeqAccess<'de>>(self, _: A) -> Result<(), A::Error> {
        Err(self.found())
    }
    fn visit_map<A: MapAccess<'de>>(self, _: A) -> Result<(), A::Error> {
        Err(self.found())
    }
    fn visit_enum<A: de::EnumAccess<'de>>(self, _: A) -> Result<(), A::Error> {
        Err(self.found())
    }
}

/// Walks down its path; at its end, fails at the node.
struct Walk<'a>(&'a [Seg], &'a Cell<bool>);

impl<'de> DeserializeSeed<'de> for Walk<'_> {
    type Value = ();
    fn deserialize<D: de::Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
        if self.0.is_empty() {
            d.deserialize_any(Here(self.1))
        } else {
            d.deserialize_any(self)
        }
    }
}

/// A mapping key: fails at the key itself when it is the last segment.
struct Key<'a> {
    want: &'a str,
    last: bool,
    found: &'a Cell<bool>,
}

impl<'de> DeserializeSeed<'de> for Key<'_> {
    type Value = bool;
    fn deserialize<D: de::Deserializer<'de>>(self, d: D) -> Result<bool, D::Error> {
        d.deserialize_any(self)
    }
}

impl<'de> Visitor<'de> for Key<'_> {
    type Value = bool;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a key")
    }
    fn visit_str<E: de::Error>(self, k: &str) -> Result<bool, E> {
        let hit = k == self.want;
        if hit && self.last {
            // Fail inside the key's own deserializer, so the key's location is attached.
            return Err(Here(self.found).found());
        }
        Ok(hit)
    }
    fn visit_bool<E: de::Error>(self, _: bool) -> Result<bool, E> {
        Ok(false)
    }
    fn visit_i64<E: de::Error>(self, _: i64) -> Result<bool, E> {
        Ok(false)
    }
    fn visit_u64<E: de::Error>(self, _: u64) -> Result<bool, E> {
        Ok(false)
    }
    fn visit_f64<E: de::Error>(self, _: f64) -> Result<bool, E> {
        Ok(false)
    }
    fn visit_unit<E: de::Error>(self) -> Result<bool, E> {
        Ok(false)
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<bool, A::Error> {
        while seq.next_element::<IgnoredAny>()?.is_some() {}
        Ok(false)
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<bool, A::Error> {
        while map.next_entry::<IgnoredAny, IgnoredAny>()?.is_some() {}
        Ok(false)
    }
}

impl<'de> Visitor<'de> for Walk<'_> {
    type Value = ();
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a mapping or a list")
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<(), A::Error> {
        let Some(Seg::Key(want)) = self.0.first() else {
            while map.next_entry::<IgnoredAny, IgnoredAny>()?.is_some() {}
            return Ok(());
        };
        let last = self.0.len() == 1;
        let found = self.1;
        while let Some(hit) = map.next_key_seed(Key { want, last, found })? {
            if hit {
                map.next_value_seed(Walk(&self.0[1..], found))?;
            } else {
                map.next_value::<IgnoredAny>()?;
            }
        }
        Ok(())
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<(), A::Error> {
        let Some(Seg::Index(want)) = self.0.first() else {
            while seq.next_element::<IgnoredAny>()?.is_some() {}
            return Ok(());
        };
        let mut i = 0;
        loop {
            let found = if i == *want {
                seq.next_element_seed(Walk(&self.0[1..], self.1))?
            } else {
                seq.next_element::<IgnoredAny>()?.map(|_| ())
            };
            if found.is_none() {
                return Ok(());
            }
            i += 1;
        }
    }
    fn visit_bool<E: de::Error>(self, _: bool) -> Result<(), E> {
        Ok(())
    }
    fn visit_i64<E: de::Error>(self, _: i64) -> Result<(), E> {
        Ok(())
    }
    fn visit_u64<E: de::Error>(self, _: u64) -> Result<(), E> {
        Ok(())
    }
    fn visit_f64<E: de::Error>(self, _: f64) -> Result<(), E> {
        Ok(())
    }
    fn visit_str<E: de::Error>(self, _: &str) -> Result<(), E> {
        Ok(())
    }
    fn visit_unit<E: de::Error>(self) -> Result<(), E> {
        Ok(())
    }
}

/// The 1-based line and column of the node at `path` in `text`; the
/// node's key when the path ends in a key.
pub(super) fn find(text: &str, path: &[Seg]) -> Option<(usize, usize)> {
    if path.is_empty() {
        return None;
    }
    let de = serde_yaml::Deserializer::from_str(text);
    let found = Cell::new(false);
    match Walk(path, &found).deserialize(de) {
        Err(e) if found.get() => e.location().map(|l| (l.line(), l.column())),
        _ => None,
    }
}
/// Locate an error at `segs`: in `--set` when an override set that path
/// (or a key under or above it), else in the text.
pub(super) fn located(
    segs: &[Seg],
    message: String,
    text: Option<&str>,
    overrides: &[(String, String)],
) -> SceneError {
    let path = render_path(segs);
    for (k, v) in overrides {
        let ks = segments(k);
        let n = ks.len().min(segs.len());
        if n > 0 && ks[..n] == segs[..n] {
            return SceneError {
                path,
                line: None,
                column: None,
                message: format!("{message} (from `--set {k}={v}`)"),
            };
        }
    }
    // A `type` set by `--set` changes which keys its mapping may have: an
    // error at one of them comes from that override, not from a line of
    // the file (which, for a built-in scene, the user has never seen).
    for (k, v) in overrides {
        let ks = segments(k);
        let Some((Seg::Key(last), parent)) = ks.split_last() else {
            continue;
        };
        if last == "type" && segs.len() > parent.len() && segs[..parent.len()] == *parent {
            let at = render_path(parent);
            return SceneError {
                path,
                line: None,
                column: None,
                message: format!(
                    "{message} (from `--set {k}={v}`: it makes `{at}` of type `{v}` with the keys \
                     it had, and a `--set` cannot remove a key; change a type in a scene file, \
                     e.g. one written by `hbond example NAME > scene.yaml`)"
                ),
            };
        }
    }
    let loc = text.and_then(|t| find(t, segs));
    SceneError {
        path,
        line: loc.map(|l| l.0),
        column: loc.map(|l| l.1),
        message,
    }
}
