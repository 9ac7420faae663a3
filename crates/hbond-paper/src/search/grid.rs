//! The parameter space of the search: a point of it ([`ParamSet`], with
//! its cell-volume convention [`Volume`]), the `--set` overrides that put a
//! paper scene at that point, and the sets to run: a [`Grid`] of every
//! combination of its values, or the finer sets around some ([`refine`]).

use std::collections::HashSet;

/// The cell-volume conventions of the search (docs/theory.md §8).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Volume {
    /// `l1 (l2 − 2r cos α)`, eq. (45): the default.
    Hexagon,
    /// The area of the hexagon through the grain centres, eq. (48).
    Polygon,
    /// The box through the grain centres `l1 l2`, eq. (46).
    BoxIn,
}

impl Volume {
    /// The three, in the order of the grids.
    pub const ALL: [Volume; 3] = [Volume::Hexagon, Volume::Polygon, Volume::BoxIn];

    /// The scene's name of the convention (`fabric.cell_volume`).
    pub fn as_str(self) -> &'static str {
        match self {
            Volume::Hexagon => "hexagon",
            Volume::Polygon => "polygon",
            Volume::BoxIn => "box_in",
        }
    }

    /// The convention named `s`.
    pub fn parse(s: &str) -> Option<Volume> {
        Volume::ALL.into_iter().find(|v| v.as_str() == s)
    }
}

/// One point of the parameter space. The particle normal stiffness `knp`,
/// the radius, the friction angle, the strengths and the loadings are
/// those of the paper scenes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamSet {
    /// The initial opening angle α0 \[deg\] (`fabric.opening_angle_deg`).
    pub alpha0: f64,
    /// `kt/kn`: `ktp = kt/kn · knp` and `ktb = kt/kn · knb`.
    pub kt_kn: f64,
    /// `knb/knp`: the bond stiffnesses over the particle ones, normal and
    /// tangential.
    pub knb_knp: f64,
    /// The rotation constraint: `g = 1` (true) or `g = 0`, eq. (16).
    pub g: bool,
    /// The cell volume.
    pub volume: Volume,
}

/// `x` rounded to 1e-6, so that the values of a grid print short.
fn round6(x: f64) -> f64 {
    (x * 1e6).round() / 1e6
}

/// A parameter value for a reader: three decimals at most, "2.83", "0.8".
pub fn short(x: f64) -> String {
    let s = format!("{x:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_string()
}

impl ParamSet {
    /// The paper scenes as they are (`examples/paper/`): the best set of
    /// the search (`docs/paper.md`).
    pub const PAPER: ParamSet = ParamSet {
        alpha0: 45.0,
        kt_kn: 1.2,
        knb_knp: 1.0,
        g: true,
        volume: Volume::Hexagon,
    };

    /// The paper scenes before the search: α0 = 47°, `kt/kn` = 0.8.
    pub const BEFORE: ParamSet = ParamSet {
        alpha0: 47.0,
        kt_kn: 0.8,
        ..ParamSet::PAPER
    };

    /// The `--set` overrides of this set on the paper scenes, `knp` being
    /// their particle normal stiffness \[N/m\], at `directions`
    /// orientations, each run on one thread.
    pub fn overrides(&self, knp: f64, directions: usize) -> Vec<(String, String)> {
        let knb = knp * self.knb_knp;
        [
            ("fabric.opening_angle_deg", format!("{}", self.alpha0)),
            ("fabric.directions", directions.to_string()),
            ("fabric.cell_volume", self.volume.as_str().into()),
            ("material.rotation_constraint", self.g.to_string()),
            (
                "material.particle_stiffness.tangential",
                format!("{:e}", knp * self.kt_kn),
            ),
            ("material.bond.stiffness.normal", format!("{knb:e}")),
            (
                "material.bond.stiffness.tangential",
                format!("{:e}", knb * self.kt_kn),
            ),
            ("numerics.threads", "1".into()),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .collect()
    }

    /// The same overrides as `HBOND_PAPER_SET` of `./scripts/paper` takes
    /// them (without the directions and threads).
    pub fn paper_set(&self, knp: f64) -> String {
        self.overrides(knp, 360)
            .iter()
            .filter(|(k, _)| !k.starts_with("numerics.") && k != "fabric.directions")
            .map(|(k, v)| format!("{k}={v}"))
            .collect::<Vec<_>>()
            .join(" ")
    }

    /// The identity of the set in a search file.
    pub fn key(&self) -> String {
        format!(
            "{}|{}|{}|{}|{}",
            self.alpha0,
            self.kt_kn,
            self.knb_knp,
            u8::from(self.g),
            self.volume.as_str()
        )
    }

    /// The parameters the unbonded run depends on (all but the bond).
    pub(super) fn unbonded_key(&self) -> String {
        format!(
            "{}|{}|{}|{}",
            self.alpha0,
            self.kt_kn,
            u8::from(self.g),
            self.volume.as_str()
        )
    }

    /// The set in words: "α0 = 47°, kt/kn = 0.8, knb/knp = 1, g = 1, hexagon".
    pub fn label(&self) -> String {
        format!(
            "α0 = {}°, kt/kn = {}, knb/knp = {}, g = {}, {}",
            short(self.alpha0),
            short(self.kt_kn),
            short(self.knb_knp),
            u8::from(self.g),
            self.volume.as_str()
        )
    }
}

/// A grid: every combination of its values.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    /// The opening angles α0 \[deg\].
    pub alpha0: Vec<f64>,
    /// The ratios `kt/kn`.
    pub kt_kn: Vec<f64>,
    /// The ratios `knb/knp`.
    pub knb_knp: Vec<f64>,
    /// The rotation constraints.
    pub g: Vec<bool>,
    /// The cell volumes.
    pub volume: Vec<Volume>,
}

impl Grid {
    /// The coarse grid of the study: α0 from 38° to 60° by 1°, `kt/kn` from
    /// 0.3 to 1.2 by 0.1, `knb/knp` in {0.25, 0.5, 1, 2, 4}, both `g` and the
    /// three cell volumes: 6900 sets.
    pub fn coarse() -> Grid {
        Grid {
            alpha0: (38..=60).map(f64::from).collect(),
            kt_kn: (3..=12).map(|i| f64::from(i) / 10.0).collect(),
            knb_knp: vec![0.25, 0.5, 1.0, 2.0, 4.0],
            g: vec![true, false],
            volume: Volume::ALL.to_vec(),
        }
    }

    /// The number of sets.
    pub fn len(&self) -> usize {
        self.alpha0.len() * self.kt_kn.len() * self.knb_knp.len() * self.g.len() * self.volume.len()
    }

    /// Whether the grid has no set.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Every set, `knb/knp` varying fastest (the sets that share an
    /// unbonded run are neighbours), then the volume, `g`, `kt/kn` and α0.
    pub fn sets(&self) -> Vec<ParamSet> {
        let mut v = Vec::with_capacity(self.len());
        for &alpha0 in &self.alpha0 {
            for &kt_kn in &self.kt_kn {
                for &g in &self.g {
                    for &volume in &self.volume {
                        for &knb_knp in &self.knb_knp {
                            v.push(ParamSet {
                                alpha0: round6(alpha0),
                                kt_kn: round6(kt_kn),
                                knb_knp: round6(knb_knp),
                                g,
                                volume,
                            });
                        }
                    }
                }
            }
        }
        v
    }
}

/// The finer grid around the sets `centres`: α0 ± 0.5° by 0.5°, `kt/kn`
/// ± 0.1 by 0.05 (within 0.3–1.2), `knb/knp` × 2^±½ (within 0.25–4),
/// with the centre's `g` and volume; the sets of `exclude` left out.
pub fn refine(centres: &[ParamSet], exclude: &[ParamSet]) -> Vec<ParamSet> {
    let mut seen: HashSet<String> = exclude.iter().map(ParamSet::key).collect();
    let mut v = Vec::new();
    for c in centres {
        for da in [-0.5, 0.0, 0.5] {
            for dk in [-0.1, -0.05, 0.0, 0.05, 0.1] {
                for fb in [-0.5f64, 0.0, 0.5] {
                    let s = ParamSet {
                        alpha0: round6(c.alpha0 + da),
                        kt_kn: round6(c.kt_kn + dk),
                        knb_knp: round6(c.knb_knp * fb.exp2()),
                        ..*c
                    };
                    let inside = (0.3 - 1e-9..=1.2 + 1e-9).contains(&s.kt_kn)
                        && (0.25 - 1e-9..=4.0 + 1e-9).contains(&s.knb_knp)
                        && s.alpha0 > 30.0
                        && s.alpha0 < 90.0;
                    if inside && seen.insert(s.key()) {
                        v.push(s);
                    }
                }
            }
        }
    }
    v
}
