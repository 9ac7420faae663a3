//! The scene's keys derived from its types: the JSON Schema that schemars
//! derives for [`Scene`](crate::scene::Scene) (and through it for the
//! core's parameter types) walked into one [`Node`] per key, with what the
//! key may hold ([`Alt`]) and when it is required ([`Required`]).
//!
//! The walk knows JSON Schema's shapes, not hbond's keys: an object's
//! properties, a list's items (`stages[]`), a union tagged by a constant
//! property (the stage `type`, the strength `distribution`), a union of
//! one-key mappings (`{strain: x}`), a set of strings (an enum), and
//! `null` for an `Option`. The one key the types do not hold is
//! `fabric.directions: auto` and its `fabric.error`, which the scene
//! parser takes out before deserializing; [`nodes`] adds them.

use serde_json::{Map, Value as J};

/// One thing a key may hold.
#[derive(Clone, Debug, PartialEq)]
pub enum Alt {
    /// A number (`f64`).
    Float,
    /// A whole number; `unsigned` when the type has no negative values.
    Integer {
        /// No negative values (`usize`, `u64`).
        unsigned: bool,
    },
    /// `true` or `false`.
    Bool,
    /// A string.
    String,
    /// A file path.
    Path,
    /// A mapping of keys to values.
    Mapping,
    /// A list.
    List,
    /// A list of one kind of value.
    ListOf(Box<Alt>),
    /// `null`.
    Null,
    /// One literal value (a variant of an enum, `auto`).
    Word(String),
    /// A mapping of one key to a value (`{strain: x}`).
    Single(String),
    /// A mapping of one of several kinds, tagged by one of its keys: `a
    /// distribution`.
    Named(String),
}

/// When a key must be given.
#[derive(Clone, Debug, PartialEq)]
pub enum Required {
    /// Never: it has a default.
    No,
    /// Always.
    Yes,
    /// In some variants of a tagged union: `of` among `all`.
    In {
        /// The tags of the variants that require the key.
        of: Vec<String>,
        /// The tags of every variant.
        all: Vec<String>,
    },
}

/// One key of the scene, as derived from the types.
#[derive(Clone, Debug, PartialEq)]
pub struct Node {
    /// Dotted path; `[]` stands for any index of a list, and `<mode>` for
    /// any of the keys of a mapping whose keys share one definition.
    pub path: String,
    /// What the key may hold.
    pub alts: Vec<Alt>,
    /// When it must be given.
    pub required: Required,
    /// Other names serde accepts for the key.
    pub aliases: Vec<String>,
    /// Whether the key has keys under it.
    pub parent: bool,
}

/// The placeholder of the keys of a mapping whose every key has the same
/// definition (the strengths `compression`, `traction`, `shear`), under
/// which the keys of that definition are listed once.
pub const PLACEHOLDERS: &[(&str, &str)] = &[("Strength", "<mode>")];

/// The JSON Schema of a scene, derived by schemars.
pub fn root() -> J {
    let generator = schemars::generate::SchemaSettings::draft2020_12().into_generator();
    let schema = generator.into_root_schema_for::<crate::scene::Scene>();
    serde_json::to_value(schema).unwrap_or(J::Null)
}

/// Every key of a scene, parents before their keys.
pub fn nodes() -> Vec<Node> {
    let root = root();
    let empty = Map::new();
    let defs = root.get("$defs").and_then(J::as_object).unwrap_or(&empty);
    let mut w = Walker {
        defs,
        out: Vec::new(),
    };
    w.kids("", &root);
    add_auto(&mut w.out);
    w.out
}

/// `fabric.directions: auto` and `fabric.error` (docs/theory.md §11.1):
/// the scene parser reads them before the types do
/// ([`AutoDirections`](crate::scene::AutoDirections)).
fn add_auto(out: &mut Vec<Node>) {
    let Some(i) = out.iter().position(|n| n.path == "fabric.directions") else {
        return;
    };
    out[i].alts.push(Alt::Word("auto".into()));
    out.insert(
        i + 1,
        Node {
            path: "fabric.error".into(),
            alts: vec![Alt::Float],
            required: Required::No,
            aliases: Vec::new(),
            parent: false,
        },
    );
}

/// A key under a parent, and its schema.
struct Kid<'a> {
    seg: String,
    schema: &'a J,
    required: Required,
    /// What the key may hold, when its schema alone does not say (the tag
    /// of a union: every variant's constant).
    alts: Option<Vec<Alt>>,
}

struct Walker<'a> {
    defs: &'a Map<String, J>,
    out: Vec<Node>,
}

/// `a` + `.b`, or `a` + `[]`.
fn join(path: &str, seg: &str) -> String {
    if path.is_empty() {
        seg.to_string()
    } else if seg == "[]" {
        format!("{path}[]")
    } else {
        format!("{path}.{seg}")
    }
}

/// The variants of a union (`oneOf` or `anyOf`).
pub(crate) fn variants(s: &J) -> Option<&Vec<J>> {
    s.get("oneOf")
        .or_else(|| s.get("anyOf"))
        .and_then(J::as_array)
}

/// Whether `s` is `{type: null}`.
fn is_null(s: &J) -> bool {
    s.get("type").and_then(J::as_str) == Some("null")
}

/// The tag of a tagged union: the property every variant holds as a
/// constant string, with each variant's constant.
pub(crate) fn tag_of(vs: &[&J]) -> Option<(String, Vec<String>)> {
    let first = vs.first()?.get("properties")?.as_object()?;
    for (k, p) in first {
        let Some(_) = p.get("const").and_then(J::as_str) else {
            continue;
        };
        let consts: Option<Vec<String>> = vs
            .iter()
            .map(|v| {
                v.get("properties")?
                    .get(k)?
                    .get("const")?
                    .as_str()
                    .map(str::to_string)
            })
            .collect();
        if let Some(c) = consts {
            return Some((k.clone(), c));
        }
    }
    None
}

/// Whether a union's variants are mappings of one key each, told apart by
/// that key (`{strain: x}` or `{stress: x}`).
pub(crate) fn one_key_union(solid: &[&J]) -> bool {
    solid.len() > 1 && solid.iter().all(|v| single_key(v).is_some())
}

/// The key of a variant that is a mapping of exactly one required key.
pub(crate) fn single_key(v: &J) -> Option<&str> {
    let props = v.get("properties")?.as_object()?;
    let req = v.get("required")?.as_array()?;
    (props.len() == 1 && req.len() == 1)
        .then(|| req[0].as_str())
        .flatten()
}

/// Resolve a `$ref` to its definition, with the definition's name.
pub(crate) fn resolve<'a>(defs: &'a Map<String, J>, s: &'a J) -> (&'a J, Option<&'a str>) {
    let mut s = s;
    let mut name = None;
    while let Some(r) = s.get("$ref").and_then(J::as_str) {
        let n = r.trim_start_matches("#/$defs/");
        match defs.get(n) {
            Some(d) => {
                s = d;
                name = Some(n);
            }
            None => break,
        }
    }
    (s, name)
}

impl<'a> Walker<'a> {
    /// Add the node at `path` and the nodes under it.
    fn node(&mut self, path: &str, s: &'a J, required: Required, given: Option<Vec<Alt>>) {
        let aliases = s
            .get("x-aliases")
            .and_then(J::as_array)
            .map(|a| {
                a.iter()
                    .filter_map(|x| x.as_str().map(str::to_string))
                    .collect()
            })
            .unwrap_or_default();
        // An `Option` field that defaults to `None` is "left out", not `null`.
        let inline_null = s.get("$ref").is_none()
            && s.get("default").is_none_or(|d| d.is_null())
            && (variants(s).is_some_and(|v| v.iter().any(is_null))
                || s.get("type").and_then(J::as_array).is_some());
        let mut alts = given.unwrap_or_else(|| self.alts(s));
        if inline_null {
            alts.retain(|a| *a != Alt::Null);
        }
        let at = self.out.len();
        self.out.push(Node {
            path: path.to_string(),
            alts,
            required,
            aliases,
            parent: false,
        });
        let before = self.out.len();
        self.kids(path, s);
        self.out[at].parent = self.out.len() > before;
    }

    /// What a schema may hold.
    fn alts(&self, s: &'a J) -> Vec<Alt> {
        let (r, name) = resolve(self.defs, s);
        if let Some(vs) = variants(r) {
            let solid: Vec<&J> = vs
                .iter()
                .filter(|v| !is_null(v))
                .map(|v| resolve(self.defs, v).0)
                .collect();
            let mut out = if let (Some(_), Some(n)) = (tag_of(&solid), name) {
                vec![Alt::Named(n.to_ascii_lowercase())]
            } else if one_key_union(&solid) {
                solid
                    .iter()
                    .filter_map(|v| single_key(v).map(|k| Alt::Single(k.into())))
                    .collect()
            } else {
                vs.iter()
                    .filter(|v| !is_null(v))
                    .flat_map(|v| self.alts(v))
                    .collect()
            };
            if vs.iter().any(is_null) {
                out.push(Alt::Null);
            }
            return out;
        }
        if let Some(c) = r.get("const").and_then(J::as_str) {
            return vec![Alt::Word(c.into())];
        }
        let types: Vec<&str> = match r.get("type") {
            Some(J::String(t)) => vec![t.as_str()],
            Some(J::Array(ts)) => ts.iter().filter_map(J::as_str).collect(),
            _ => Vec::new(),
        };
        types
            .into_iter()
            .map(|t| match t {
                "number" => Alt::Float,
                "integer" => Alt::Integer {
                    unsigned: r.get("minimum").and_then(J::as_f64) == Some(0.0),
                },
                "boolean" => Alt::Bool,
                "string" if r.get("format").and_then(J::as_str) == Some("path") => Alt::Path,
                "string" => Alt::String,
                "object" => Alt::Mapping,
                "array" => match r.get("items").map(|i| self.alts(i)) {
                    Some(a) if a.len() == 1 && a[0] != Alt::Mapping && !is_named(&a[0]) => {
                        Alt::ListOf(Box::new(a[0].clone()))
                    }
                    _ => Alt::List,
                },
                _ => Alt::Null,
            })
            .collect()
    }

    /// Add the nodes under `path`, whose schema is `s`.
    fn kids(&mut self, path: &str, s: &'a J) {
        let (r, name) = resolve(self.defs, s);
        let kids = self.kids_of(r);
        let shared = kids.len() > 1
            && kids.windows(2).all(|w| {
                w[0].schema.get("$ref").is_some()
                    && w[0].schema.get("$ref") == w[1].schema.get("$ref")
            });
        let placeholder = PLACEHOLDERS
            .iter()
            .find(|(n, _)| Some(*n) == name)
            .map(|(_, p)| *p);
        match (shared, placeholder) {
            (true, Some(p)) => {
                let first = kids[0].schema;
                for k in kids {
                    self.shared_key(&join(path, &k.seg), k.schema, k.required);
                }
                self.node(&join(path, p), first, Required::No, None);
            }
            _ => {
                for k in kids {
                    self.node(&join(path, &k.seg), k.schema, k.required, k.alts);
                }
            }
        }
    }

    /// One of the keys of a mapping whose keys share one definition: its
    /// own keys are listed once, under the placeholder.
    fn shared_key(&mut self, path: &str, s: &'a J, required: Required) {
        let alts = self.alts(s);
        self.out.push(Node {
            path: path.to_string(),
            alts,
            required,
            aliases: Vec::new(),
            parent: true,
        });
    }

    /// The keys directly under a resolved schema.
    fn kids_of(&self, r: &'a J) -> Vec<Kid<'a>> {
        if let Some(vs) = variants(r) {
            let solid: Vec<&J> = vs
                .iter()
                .filter(|v| !is_null(v))
                .map(|v| resolve(self.defs, v).0)
                .collect();
            if let Some((tag, consts)) = tag_of(&solid) {
                return tagged_kids(&solid, &tag, &consts);
            }
            if one_key_union(&solid) {
                return Vec::new();
            }
            return solid.into_iter().flat_map(|v| self.kids_of(v)).collect();
        }
        if let Some(items) = r.get("items") {
            // A list of plain values has no keys under it.
            if matches!(self.alts(items).as_slice(), [a] if !matches!(a, Alt::Mapping | Alt::Named(_)))
            {
                return Vec::new();
            }
            return vec![Kid {
                seg: "[]".into(),
                schema: items,
                required: Required::No,
                alts: None,
            }];
        }
        object_kids(r)
    }
}

fn is_named(a: &Alt) -> bool {
    matches!(a, Alt::Named(_))
}

/// The properties of an object, required when listed in `required`.
fn object_kids(r: &J) -> Vec<Kid<'_>> {
    let required: Vec<&str> = r
        .get("required")
        .and_then(J::as_array)
        .map(|a| a.iter().filter_map(J::as_str).collect())
        .unwrap_or_default();
    let Some(props) = r.get("properties").and_then(J::as_object) else {
        return Vec::new();
    };
    props
        .iter()
        .map(|(k, p)| Kid {
            seg: k.clone(),
            schema: p,
            required: if required.contains(&k.as_str()) {
                Required::Yes
            } else {
                Required::No
            },
            alts: None,
        })
        .collect()
}

/// The keys of a tagged union: the tag, then every other key of any
/// variant, required in the variants that require it.
fn tagged_kids<'a>(solid: &[&'a J], tag: &str, consts: &[String]) -> Vec<Kid<'a>> {
    let mut out: Vec<Kid<'a>> = Vec::new();
    let mut tag_schema = None;
    for (v, c) in solid.iter().zip(consts) {
        for k in object_kids(v) {
            if k.seg == tag {
                tag_schema.get_or_insert(k.schema);
                continue;
            }
            let req = k.required == Required::Yes;
            match out.iter_mut().find(|o| o.seg == k.seg) {
                Some(o) => {
                    if let (Required::In { of, .. }, true) = (&mut o.required, req) {
                        of.push(c.clone());
                    }
                }
                None => out.push(Kid {
                    seg: k.seg,
                    schema: k.schema,
                    required: Required::In {
                        of: if req { vec![c.clone()] } else { Vec::new() },
                        all: consts.to_vec(),
                    },
                    alts: None,
                }),
            }
        }
    }
    for k in &mut out {
        if let Required::In { of, all } = &k.required {
            if of.is_empty() {
                k.required = Required::No;
            } else if of.len() == all.len() {
                k.required = Required::Yes;
            }
        }
    }
    let mut all = Vec::new();
    if let Some(s) = tag_schema {
        all.push(Kid {
            seg: tag.to_string(),
            schema: s,
            required: Required::Yes,
            alts: Some(consts.iter().map(|c| Alt::Word(c.clone())).collect()),
        });
    }
    all.extend(out);
    all
}
