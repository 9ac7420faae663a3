//! Parameter sweeps: axes of values, their combinations, one summary row
//! per run and the streaming `sweep.csv`.
//!
//! An [`Axis`] is one dimension of a sweep: a single scene key and its
//! values (`--set KEY=V1,V2`), or a group of *linked* keys that move
//! together (`--link K1,K2=V1,V2`: the keys are zipped, not crossed, so a
//! linked group is one axis). A [`Sweep`] is the Cartesian product of its
//! axes, the last varying fastest; each [`Combination`] has its run number,
//! label and directory name. [`Sweep::resolve`] validates every
//! combination's scene before anything runs and refuses the sweep with the
//! list of invalid combinations. [`run_one`] runs one combination into a
//! [`SweepRow`], and [`SweepCsv`] writes the rows to `sweep.csv` as they
//! finish, flushed, so an interrupted sweep keeps its rows.
//!
//! The `hbond sweep` command (which runs the combinations in parallel with
//! rayon) and the wheel's `hbond.sweep` (threads or Dask tasks) share all
//! of it, so that both give the same rows for the same grid.
//!
//! This module owns the axes, their product and the directory names of the
//! combinations; `row` owns the summary row of one run
//! ([`SweepRow`]) and running one combination ([`run_one`]); `csv` owns
//! `sweep.csv` ([`SweepCsv`], [`read_csv`], [`write_csv`]).

mod csv;
mod row;

pub use self::csv::{read_csv, write_csv, SweepCsv};
pub use row::{header, run_one, Field, SweepRow, SweepStatus, SWEEP_COLUMNS};

use crate::output::OutputError;
use crate::scene::{self, Scene, SceneError};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// Why a sweep cannot run, or could not write its files.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// An axis is malformed: no values, a key swept twice, or a linked
    /// value without one part per key.
    #[error("{0}")]
    Axis(String),
    /// Some combinations make an invalid scene; nothing was run.
    #[error("{}", render_invalid(.invalid, *.total))]
    Invalid {
        /// The invalid combinations, in run order.
        invalid: Vec<Invalid>,
        /// The number of combinations of the sweep.
        total: usize,
    },
    /// The sweep directory or `sweep.csv` could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// A file of a sweep directory (`sweep.csv`, `sweep.yaml`, a run's
    /// files) could not be read back.
    #[error("cannot read {}: {reason}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// Why, with the line when there is one.
        reason: String,
    },
    /// The output directory of a sweep is not usable: it is a file, or it
    /// holds a sweep or a run that was neither resumed nor replaced.
    #[error("{0}")]
    Dir(String),
    /// A sweep asked to resume differs from the one in its directory (its
    /// grid or its scene); the message names what differs.
    #[error("cannot resume the sweep in {}: {what}", dir.display())]
    Mismatch {
        /// The sweep directory.
        dir: PathBuf,
        /// What differs, with both values.
        what: String,
    },
}

/// A combination whose scene is invalid.
#[derive(Clone, Debug, PartialEq)]
pub struct Invalid {
    /// Its run number.
    pub run: usize,
    /// Its label, `key=value, ...`.
    pub label: String,
    /// Why its scene is refused.
    pub error: SceneError,
}

/// At most this many invalid combinations are listed in a message.
const LISTED: usize = 100;

fn render_invalid(invalid: &[Invalid], total: usize) -> String {
    let mut s = format!(
        "{} of {} combinations make an invalid scene; nothing was run:",
        invalid.len(),
        total
    );
    for i in invalid.iter().take(LISTED) {
        s.push_str(&format!("\n  run {} ({}): {}", i.run, i.label, i.error));
    }
    if invalid.len() > LISTED {
        s.push_str(&format!("\n  ... and {} more", invalid.len() - LISTED));
    }
    s
}

/// One axis of a sweep: one key, or a group of linked keys, and its points.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Axis {
    /// The dotted scene paths: one for `--set`, one or more for `--link`.
    pub keys: Vec<String>,
    /// The points of the axis; each has one value (a YAML scalar) per key.
    pub points: Vec<Vec<String>>,
}

impl Axis {
    /// One key and its values.
    pub fn single(key: impl Into<String>, values: Vec<String>) -> Axis {
        Axis {
            keys: vec![key.into()],
            points: values.into_iter().map(|v| vec![v]).collect(),
        }
    }

    /// Linked keys and their points, checked: at least one key, no key
    /// twice, at least one point, one value per key in every point.
    pub fn linked(keys: Vec<String>, points: Vec<Vec<String>>) -> Result<Axis, SweepError> {
        let a = Axis { keys, points };
        a.check()?;
        Ok(a)
    }

    /// The number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// True when the axis has no point.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    fn name(&self) -> String {
        self.keys.join(",")
    }

    fn check(&self) -> Result<(), SweepError> {
        if self.keys.is_empty() || self.keys.iter().any(|k| k.trim().is_empty()) {
            return Err(SweepError::Axis(format!(
                "`{}`: an empty key; give dotted scene paths such as material.bond.strength.shear",
                self.name()
            )));
        }
        for (i, k) in self.keys.iter().enumerate() {
            if self.keys[..i].contains(k) {
                return Err(SweepError::Axis(format!(
                    "`{k}` is linked to itself: a key appears once in a link"
                )));
            }
        }
        if self.points.is_empty() {
            return Err(SweepError::Axis(format!(
                "`{}`: no values; give at least one",
                self.name()
            )));
        }
        for p in &self.points {
            if p.len() != self.keys.len() {
                return Err(SweepError::Axis(format!(
                    "`{}`: the point {} has {} values for {} keys; give one value for every key, or one for all",
                    self.name(),
                    p.join(":"),
                    p.len(),
                    self.keys.len()
                )));
            }
            if let Some(k) = self.keys.iter().zip(p).find(|(_, v)| v.trim().is_empty()) {
                return Err(SweepError::Axis(format!("`{}`: an empty value", k.0)));
            }
        }
        Ok(())
    }
}

/// Split `text` on `sep` outside brackets and braces, trimming the parts.
fn split_top(text: &str, sep: char) -> Vec<String> {
    let mut parts = Vec::new();
    let (mut depth, mut cur) = (0i32, String::new());
    for ch in text.chars() {
        match ch {
            '[' | '{' => depth += 1,
            ']' | '}' => depth -= 1,
            _ => {}
        }
        if ch == sep && depth == 0 {
            parts.push(cur.trim().to_string());
            cur.clear();
        } else {
            cur.push(ch);
        }
    }
    parts.push(cur.trim().to_string());
    parts
}

/// Parse `KEY=V1,V2,...` (`hbond sweep --set`) into an axis; commas inside
/// brackets do not split, so `output.track_orientations_deg=[45, 49],[71]`
/// has two values.
pub fn parse_set(s: &str) -> Result<Axis, String> {
    let (key, vals) = scene::parse_assignment(s)?;
    let values = split_top(&vals, ',');
    if values.iter().any(String::is_empty) {
        return Err(format!("`{s}` has an empty value; write KEY=V1,V2,..."));
    }
    Ok(Axis::single(key, values))
}

/// Parse `K1,K2,...=V1,V2,...` (`hbond sweep --link`) into one axis of
/// linked keys: each value goes to every key, and a value `A:B:...` (one
/// part per key) gives each key its own, so `a,b=1:2,3:4` runs `a=1, b=2`
/// then `a=3, b=4`.
pub fn parse_link(s: &str) -> Result<Axis, String> {
    let (keys, vals) = scene::parse_assignment(s)?;
    let keys = split_top(&keys, ',');
    let mut points = Vec::new();
    for v in split_top(&vals, ',') {
        if v.is_empty() {
            return Err(format!(
                "`{s}` has an empty value; write K1,K2=V1,V2,... or K1,K2=A1:B1,A2:B2,..."
            ));
        }
        let parts = split_top(&v, ':');
        points.push(if parts.len() == 1 {
            vec![v; keys.len()]
        } else if parts.len() == keys.len() {
            parts
        } else {
            return Err(format!(
                "`{s}`: the value `{v}` has {} parts for {} keys; give one part per key \
                 (K1,K2=A:B) or one value for all",
                parts.len(),
                keys.len()
            ));
        });
    }
    Axis::linked(keys, points).map_err(|e| e.to_string())
}

/// One run of a sweep: its number, label, directory and values.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Combination {
    /// Run number, from 0, in the order of the product.
    pub run: usize,
    /// The run's directory name, `007_shear=8e5_traction=3e5`.
    pub dir: String,
    /// `shear=8e5, traction=3e5`: short keys (see [`Sweep::short_names`]).
    pub label: String,
    /// The value of every key of the sweep, in the order of
    /// [`Sweep::keys`].
    pub values: Vec<String>,
}

/// A sweep: the Cartesian product of its axes, the last axis varying
/// fastest.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Sweep {
    axes: Vec<Axis>,
    combinations: Vec<Combination>,
}

impl Sweep {
    /// The product of `axes`, checked: every axis well formed and no key
    /// swept twice. No axis gives a single run with the scene as it is.
    pub fn new(axes: Vec<Axis>) -> Result<Sweep, SweepError> {
        let mut seen: Vec<&str> = Vec::new();
        for a in &axes {
            a.check()?;
            for k in &a.keys {
                if seen.contains(&k.as_str()) {
                    return Err(SweepError::Axis(format!(
                        "`{k}` is swept twice; give its values once (link it to move it with another key)"
                    )));
                }
                seen.push(k);
            }
        }
        let shorts = short_names(&axes);
        let mut points: Vec<Vec<&[String]>> = vec![Vec::new()];
        for a in &axes {
            points = points
                .into_iter()
                .flat_map(|prefix| {
                    a.points.iter().map(move |p| {
                        let mut q = prefix.clone();
                        q.push(p.as_slice());
                        q
                    })
                })
                .collect();
        }
        let width = points.len().saturating_sub(1).to_string().len().max(3);
        let combinations = points
            .into_iter()
            .enumerate()
            .map(|(run, p)| {
                let values: Vec<String> = p.into_iter().flatten().cloned().collect();
                let pairs: Vec<String> = shorts
                    .iter()
                    .zip(&values)
                    .map(|(k, v)| format!("{k}={v}"))
                    .collect();
                Combination {
                    run,
                    dir: sanitize(&format!("{run:0width$}_{}", pairs.join("_"))),
                    label: pairs.join(", "),
                    values,
                }
            })
            .collect();
        Ok(Sweep { axes, combinations })
    }

    /// The axes.
    pub fn axes(&self) -> &[Axis] {
        &self.axes
    }

    /// Every key, axis by axis: the parameter columns of `sweep.csv`.
    pub fn keys(&self) -> Vec<String> {
        self.axes.iter().flat_map(|a| a.keys.clone()).collect()
    }

    /// The combinations, in run order.
    pub fn combinations(&self) -> &[Combination] {
        &self.combinations
    }

    /// The number of runs.
    pub fn len(&self) -> usize {
        self.combinations.len()
    }

    /// True for a sweep without runs (never: no axis gives one run).
    pub fn is_empty(&self) -> bool {
        self.combinations.is_empty()
    }

    /// The overrides of a combination: `fixed`, then its own values.
    pub fn overrides(&self, fixed: &[(String, String)], c: &Combination) -> Vec<(String, String)> {
        fixed
            .iter()
            .cloned()
            .chain(self.keys().into_iter().zip(c.values.iter().cloned()))
            .collect()
    }

    /// The scene of every combination: the scene `text` (YAML) with the
    /// `fixed` overrides, then the combination's values. Every combination
    /// is validated before any runs; when one or more are invalid, the
    /// error lists them all with their messages.
    pub fn resolve(
        &self,
        text: &str,
        fixed: &[(String, String)],
    ) -> Result<Vec<Scene>, SweepError> {
        let mut scenes = Vec::with_capacity(self.len());
        let mut invalid = Vec::new();
        for c in &self.combinations {
            match scene::from_str_with(text, &self.overrides(fixed, c)) {
                Ok(s) => scenes.push(s),
                Err(error) => invalid.push(Invalid {
                    run: c.run,
                    label: c.label.clone(),
                    error,
                }),
            }
        }
        if invalid.is_empty() {
            Ok(scenes)
        } else {
            Err(SweepError::Invalid {
                invalid,
                total: self.len(),
            })
        }
    }

    /// The short name of every key in labels and directory names: its last
    /// segment, or the whole key when two keys share a last segment.
    pub fn short_names(&self) -> Vec<String> {
        short_names(&self.axes)
    }
}

fn short_names(axes: &[Axis]) -> Vec<String> {
    let keys: Vec<&String> = axes.iter().flat_map(|a| &a.keys).collect();
    let last = |k: &str| k.rsplit('.').next().unwrap_or(k).to_string();
    keys.iter()
        .map(|k| {
            let l = last(k);
            if keys.iter().filter(|b| last(b) == l).count() > 1 {
                (*k).clone()
            } else {
                l
            }
        })
        .collect()
}

fn sanitize(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '.' | '-' | '+' | '=' | '_') {
                c
            } else {
                '_'
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn axis(key: &str, values: &[&str]) -> Axis {
        Axis::single(key, values.iter().map(|v| v.to_string()).collect())
    }

    #[test]
    fn set_axes_split_on_top_level_commas() {
        let a = parse_set("output.track_orientations_deg=[45, 49],[71]").unwrap();
        assert_eq!(a.points, vec![vec!["[45, 49]"], vec!["[71]"]]);
        let a = parse_set("material.bond.strength.shear=4e5, 6e5,8e5").unwrap();
        assert_eq!(a.keys, vec!["material.bond.strength.shear"]);
        assert_eq!(a.points, vec![vec!["4e5"], vec!["6e5"], vec!["8e5"]]);
        assert!(parse_set("a=1,,2").is_err());
        assert!(parse_set("a").is_err());
    }

    #[test]
    fn a_link_gives_every_key_each_value_or_one_part_each() {
        let a = parse_link("stages[0].pressure,stages[1].lateral_stress=1e5,2e5").unwrap();
        assert_eq!(
            a.keys,
            vec!["stages[0].pressure", "stages[1].lateral_stress"]
        );
        assert_eq!(a.points, vec![vec!["1e5", "1e5"], vec!["2e5", "2e5"]]);
        let a = parse_link("a,b=1:2,3:4").unwrap();
        assert_eq!(a.points, vec![vec!["1", "2"], vec!["3", "4"]]);
        let e = parse_link("a,b=1:2:3").unwrap_err();
        assert!(e.contains("3 parts for 2 keys"), "{e}");
        assert!(parse_link("a,a=1")
            .unwrap_err()
            .contains("linked to itself"));
        assert!(parse_link("a,b=").is_err());
    }

    #[test]
    fn a_linked_group_is_one_axis_of_the_product() {
        let s = Sweep::new(vec![
            axis("x", &["1", "2", "3"]),
            parse_link("a,b=10:20,30:40").unwrap(),
        ])
        .unwrap();
        assert_eq!(s.len(), 6);
        assert_eq!(s.keys(), vec!["x", "a", "b"]);
        let c = s.combinations();
        assert_eq!(c[0].values, vec!["1", "10", "20"]);
        assert_eq!(c[1].values, vec!["1", "30", "40"]);
        assert_eq!(c[5].values, vec!["3", "30", "40"]);
        assert_eq!(c[1].label, "x=1, a=30, b=40");
        assert_eq!(c[1].dir, "001_x=1_a=30_b=40");
    }

    #[test]
    fn a_key_swept_twice_is_refused() {
        let e = Sweep::new(vec![axis("a", &["1", "2"]), parse_link("b,a=1").unwrap()]).unwrap_err();
        assert!(e.to_string().contains("`a` is swept twice"), "{e}");
        let e = Sweep::new(vec![axis("a", &[])]).unwrap_err();
        assert!(e.to_string().contains("`a`: no values"), "{e}");
    }

    #[test]
    fn the_product_has_every_combination_once_the_last_axis_fastest() {
        let s = Sweep::new(vec![axis("a", &["1", "2"]), axis("b", &["x", "y", "z"])]).unwrap();
        let v: Vec<Vec<String>> = s.combinations().iter().map(|c| c.values.clone()).collect();
        assert_eq!(v.len(), 6);
        assert_eq!(v[0], vec!["1", "x"]);
        assert_eq!(v[5], vec!["2", "z"]);
        assert_eq!(Sweep::new(vec![]).unwrap().len(), 1);
    }

    #[test]
    fn short_names_stay_unique() {
        let s = Sweep::new(vec![
            axis("material.bond.stiffness.normal", &["1"]),
            axis("material.particle_stiffness.normal", &["1"]),
            axis("fabric.directions", &["90"]),
        ])
        .unwrap();
        assert_eq!(
            s.short_names(),
            vec![
                "material.bond.stiffness.normal",
                "material.particle_stiffness.normal",
                "directions"
            ]
        );
    }
}
