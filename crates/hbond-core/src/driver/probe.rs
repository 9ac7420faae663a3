//! Response probes: small increments in every direction of the (11, 22)
//! plane from copies of a state, with the normalised second-order work of
//! the response ([`super::second_order_work`]; docs/theory.md §12).
//!
//! A strain probe imposes `dε = size (cos ψ, sin ψ, 0)`. A stress probe
//! imposes `dσ = size (cos ψ, sin ψ)` on `(σ11, σ22)` with `σ12` held (or
//! `ε12 = 0` on a mirror-reduced model, whose `σ12` vanishes). The model
//! probed is never changed: each direction runs on its own copy.
//!
//! **How a stress probe is solved.** The incremental response of a state
//! is piecewise linear and positively homogeneous in the strain increment:
//! each contact that slides under loading sticks under unloading, so the
//! tangent depends on the direction of `dε` and the loading and unloading
//! branches meet at `dε = 0` (incremental nonlinearity). The driver's
//! Newton starts from the tangent of the committed state, which is that of
//! the last loading step, and on such a kink it can cycle between the
//! branches without converging, at every size alike (a step cut is the
//! same problem scaled): a stress probe of pure unloading was reported as
//! "cannot be held". A stress probe is therefore solved in the direction
//! space first, where the response is a map of the circle of strain
//! directions onto the circle of stress directions (docs/theory.md §12):
//!
//! 1. The response to strain increments in `n` directions of the
//!    (11, 22) plane (a scan, at a magnitude whose stress response is a
//!    thousandth of the probe) brackets every strain direction whose
//!    stress lies along the probe.
//! 2. In the bracket of the stiffest response (the smallest strain), the
//!    direction is found by regula falsi on the angle between the response
//!    and the probe, the magnitude being rescaled to the probe at every
//!    evaluation; the strain is then exactly the incremental response
//!    wherever no bond fails.
//! 3. Where no bracket exists, no strain increment gives the stress
//!    increment: the state cannot be controlled in that direction (a loss
//!    of controllability, not a numerical failure), and the probe is not
//!    `ok`, with the status [`ProbeStatus::Unreachable`].
//! 4. Where the bracket closes on one strain direction without reaching
//!    the stress, the response jumps there: at that direction a cell
//!    switches between sliding and sticking (the two contacts of a cell
//!    are coupled, and the friction is not associated, so the incremental
//!    response need not be continuous in the direction), and the stress
//!    directions across the jump, a sector of a fraction of a degree, are
//!    held by no increment ([`ProbeStatus::Jump`]). The driver's Newton
//!    could still converge there on a state far away, past a cascade of
//!    bond failures (7.6 % of strain for a probe of 1 kPa): that is not a
//!    response of the state to the probe, and it is not reported.
//!
//! Without the mirror reduction (`σ12` held as a third unknown) and when
//! the direction search does not converge, a semi-smooth Newton (the
//! tangent of each trial state) and then the driver's increment are tried.
//!
//! **Incremental or not.** A probe that breaks bonds or collapses or
//! re-forms cells crosses a threshold at a finite distance from the state:
//! its response is no longer the incremental (tangent) response, and can
//! be far larger (a failure cascade held at the probed stress). Such a
//! probe is `ok` (the increment was held) but not `incremental`; so is a
//! stress probe whose strain exceeds twice the largest strain per unit of
//! stress of the incremental response ([`Probe::incremental`]).

use super::{second_order_work, solve_block, Driver, System};
use crate::driver::Constraint;
use crate::error::{HbondError, Reason, Result};
use crate::model::Model;
use serde::{Deserialize, Serialize};

/// The most directions of one probe.
pub const MAX_DIRECTIONS: usize = 100_000;

/// The default size of a strain probe: `1e-5`.
pub const DEFAULT_STRAIN_SIZE: f64 = 1e-5;

/// The default size of a stress probe, as a fraction of the mean stress
/// `|p|` of the state probed: `1e-4` ([`default_size`]).
pub const DEFAULT_STRESS_FRACTION: f64 = 1e-4;

/// Strain directions of the scan that brackets a stress probe's direction.
const SCAN: usize = 720;

/// What a probe imposes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ProbeControl {
    /// Strain increments `dε = size (cos ψ, sin ψ, 0)` in `(ε11, ε22)`,
    /// `ε12` held: the response is the stress increment.
    Strain,
    /// Stress increments `dσ = size (cos ψ, sin ψ)` \[Pa\] in `(σ11, σ22)`,
    /// `σ12` held: the response is the strain increment. Where no strain
    /// increment gives that stress increment (past a limit point in that
    /// direction) it cannot be held, and that direction is not `ok`.
    Stress,
}

impl ProbeControl {
    /// `strain` or `stress`.
    pub fn as_str(self) -> &'static str {
        match self {
            ProbeControl::Strain => "strain",
            ProbeControl::Stress => "stress",
        }
    }
}

impl std::str::FromStr for ProbeControl {
    type Err = HbondError;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "strain" => Ok(ProbeControl::Strain),
            "stress" => Ok(ProbeControl::Stress),
            _ => Err(HbondError::invalid(
                "control",
                format!("`{s}`"),
                Reason::UnknownChoice("must be `strain` or `stress`".into()),
            )),
        }
    }
}

/// How a probe direction ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ProbeStatus {
    /// The increment was held: the response is in the probe.
    Held,
    /// No strain increment of the incremental response gives the stress
    /// increment's direction: the state cannot be controlled in that
    /// direction (a loss of controllability of the state, not a numerical
    /// failure; stress probes of a mirror-reduced model).
    Unreachable,
    /// The stress increment lies in a jump of the incremental response: a
    /// cell switches between sliding and sticking (or a bond fails) at one
    /// strain direction and the stress jumps across the probe's direction
    /// there, so no increment holds it without that jump.
    Jump,
    /// The increment could not be solved (a stress probe that neither the
    /// direction search nor the driver's Newton holds; a strain that would
    /// invert the specimen).
    Unsolved,
}

impl ProbeStatus {
    /// `held`, `unreachable`, `jump` or `unsolved`.
    pub fn as_str(self) -> &'static str {
        match self {
            ProbeStatus::Held => "held",
            ProbeStatus::Unreachable => "unreachable",
            ProbeStatus::Jump => "jump",
            ProbeStatus::Unsolved => "unsolved",
        }
    }
}

/// The default probe size for `model`: [`DEFAULT_STRAIN_SIZE`] for a strain
/// probe; for a stress probe [`DEFAULT_STRESS_FRACTION`] of the mean stress
/// `|p| = |σ11 + σ22| / 2` \[Pa\] (10 Pa at p = 100 kPa). That is a tenth of
/// the stress a default strain probe makes (`1e-5` times a stiffness of
/// order `1e8` Pa is 1 kPa): small enough to stay incremental (no bond
/// reaches its strength) in most states, and far above the solve
/// tolerance. At `p = 0` it is the stress of a default strain probe on the
/// particle stiffness, `1e-5 knp / r`.
pub fn default_size(model: &Model, control: ProbeControl) -> f64 {
    match control {
        ProbeControl::Strain => DEFAULT_STRAIN_SIZE,
        ProbeControl::Stress => {
            let s = model.stress();
            let p = 0.5 * (s[0] + s[1]).abs();
            if p.is_finite() && p > 0.0 {
                DEFAULT_STRESS_FRACTION * p
            } else {
                let m = model.material();
                DEFAULT_STRAIN_SIZE * m.particle_stiffness.normal / m.radius
            }
        }
    }
}

/// The response to one probe direction.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Probe {
    /// The direction `ψ` \[deg\] in the (11, 22) plane, from axis 11.
    pub angle_deg: f64,
    /// The strain increment `[dε11, dε22, dε12]`.
    pub strain: [f64; 3],
    /// The stress increment `[dσ11, dσ22, dσ12]` \[Pa\].
    pub stress: [f64; 3],
    /// The normalised second-order work `dσ:dε / (|dσ| |dε|)`.
    pub second_order_work: f64,
    /// False when the increment could not be held (a stress probe past a
    /// limit point, a strain that would invert the specimen); the
    /// increments and the work are then 0.
    pub ok: bool,
    /// How it ended: `ok` is `status == Held`; otherwise why it could not
    /// be held.
    pub status: ProbeStatus,
    /// Bond failures the probe triggered (0 for an incremental response).
    pub failures: usize,
    /// True when the response is the incremental one: no bond failed, no
    /// cell collapsed or re-formed, and (stress probe) the strain is at
    /// most twice `size` over the smallest stiffness of the scan. False:
    /// the probe crossed a threshold at a finite distance from the state,
    /// and its response depends on the size (take a smaller `size`).
    pub incremental: bool,
}

/// Probe `model` in `directions` directions `ψ_i = 360° i / directions`
/// with increments of magnitude `size` (a strain, or a stress in Pa; see
/// [`default_size`]), each from a copy of the model. The model itself is
/// unchanged.
///
/// A stress probe is solved to the tolerance `numerics.stress_tolerance`
/// relative to the probe (`max(size, 1e-6 max|σ|)`, eq. (56) with the probe
/// as its scale), not to the stress, so that a small probe is resolved;
/// the module documentation says how.
pub fn probe(
    model: &Model,
    directions: usize,
    size: f64,
    control: ProbeControl,
) -> Result<Vec<Probe>> {
    if directions == 0 || directions > MAX_DIRECTIONS {
        return Err(HbondError::invalid(
            "directions",
            directions,
            Reason::OutOfRange(format!("must lie in [1, {MAX_DIRECTIONS}]")),
        ));
    }
    if !(size.is_finite() && size > 0.0) {
        return Err(HbondError::invalid(
            "size",
            size,
            Reason::OutOfRange("must be a finite number > 0".into()),
        ));
    }
    if control == ProbeControl::Strain && size >= 0.5 {
        return Err(HbondError::invalid(
            "size",
            size,
            Reason::OutOfRange("a strain probe must lie in (0, 0.5): the cell kinematics (docs/theory.md §2.2) is small-strain".into()),
        ));
    }
    let (e0, s0) = (model.strain(), model.stress());
    let mirrored = model.orientations().mirrored;
    let scale = size
        .max(1e-6 * s0.iter().fold(0.0f64, |a, v| a.max(v.abs())))
        .max(1e-12 * model.material().particle_stiffness.normal);
    let tol = model.numerics().stress_tolerance * scale;
    let scan = (control == ProbeControl::Stress && mirrored).then(|| Scan::new(model, size));
    let (failures0, active0) = (model.failures().len(), model.active_fraction());
    let mut out = Vec::with_capacity(directions);
    for i in 0..directions {
        let angle_deg = 360.0 * i as f64 / directions as f64;
        let (sin, cos) = angle_deg.to_radians().sin_cos();
        let mut copy = model.clone();
        let status = match control {
            ProbeControl::Strain => {
                let rows = [
                    Constraint::strain(0, size * cos),
                    Constraint::strain(1, size * sin),
                    Constraint::strain(2, 0.0),
                ];
                held(Driver::new(&mut copy).increment(&rows, 0).is_ok())
            }
            ProbeControl::Stress => {
                let target = [size * cos, size * sin];
                let rows = [
                    Constraint::stress(0, s0[0], s0[0] + target[0]),
                    Constraint::stress(1, s0[1], s0[1] + target[1]),
                    if mirrored {
                        Constraint::strain(2, 0.0)
                    } else {
                        Constraint::stress(2, s0[2], s0[2])
                    },
                ];
                let mut status = ProbeStatus::Unsolved;
                if let Some(scan) = &scan {
                    let brackets = scan.brackets(target);
                    if brackets.is_empty() {
                        status = ProbeStatus::Unreachable;
                    }
                    for j in brackets {
                        match scan_solve(&mut copy, scan, j, target, tol) {
                            Search::Held => {
                                status = ProbeStatus::Held;
                                break;
                            }
                            // A jump without an event (a switch between
                            // sliding and sticking): no increment holds it.
                            Search::Jump => status = ProbeStatus::Jump,
                            Search::Failed => {}
                        }
                    }
                }
                if status == ProbeStatus::Unsolved {
                    status = held(
                        semi_smooth(&mut copy, &rows, tol) || {
                            let mut d = Driver::new(&mut copy);
                            d.scale = Some(scale);
                            d.increment(&rows, 0).is_ok()
                        },
                    );
                }
                status
            }
        };
        let solved = status == ProbeStatus::Held;
        let delta = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
        let (de, ds) = (delta(copy.strain(), e0), delta(copy.stress(), s0));
        let finite = de.iter().chain(&ds).all(|v| v.is_finite());
        out.push(if solved && finite {
            let failures = copy.failures().len() - failures0;
            let within = scan.as_ref().is_none_or(|s| {
                let n = |v: [f64; 3]| (v[0] * v[0] + v[1] * v[1] + 2.0 * v[2] * v[2]).sqrt();
                n(de) <= 2.0 * n(ds) / s.stiffness_min
            });
            Probe {
                angle_deg,
                strain: de,
                stress: ds,
                second_order_work: second_order_work(ds, de),
                ok: true,
                status,
                failures,
                incremental: failures == 0 && copy.active_fraction() == active0 && within,
            }
        } else {
            Probe {
                angle_deg,
                strain: [0.0; 3],
                stress: [0.0; 3],
                second_order_work: 0.0,
                ok: false,
                status: if status == ProbeStatus::Held {
                    ProbeStatus::Unsolved
                } else {
                    status
                },
                failures: 0,
                incremental: false,
            }
        });
    }
    Ok(out)
}

fn held(ok: bool) -> ProbeStatus {
    if ok {
        ProbeStatus::Held
    } else {
        ProbeStatus::Unsolved
    }
}

/// The outcome of the direction search in one bracket.
enum Search {
    /// Converged and committed.
    Held,
    /// The bracket closed on a direction across which the response jumps
    /// without a bond failure or a collapse.
    Jump,
    /// Anything else (a jump with events, a magnitude out of range, the
    /// iterations spent): the other solvers are tried.
    Failed,
}

/// The stress response of a mirror-reduced state to strain increments of
/// one magnitude in [`SCAN`] directions `φ_j` of the (ε11, ε22) plane
/// (`ε12 = 0`): which strain directions bracket a stress direction.
struct Scan {
    /// The strain magnitude of the scan.
    magnitude: f64,
    /// The stress increments `(dσ11, dσ22)` per direction.
    response: Vec<[f64; 2]>,
    /// The smallest `|dσ| / |dε|` of the scan \[Pa\].
    stiffness_min: f64,
}

impl Scan {
    /// The scan of `model` for stress probes of `size`: at the magnitude
    /// whose stress response is about `1e-3 size` along the stiffest
    /// component of the committed tangent, but no less than `1e-9` of the
    /// stress (so that round-off leaves the directions resolved).
    fn new(model: &Model, size: f64) -> Self {
        let mut copy = model.clone();
        let t = copy.tangent();
        let stiff = t
            .iter()
            .flatten()
            .fold(0.0f64, |a, v| a.max(v.abs()))
            .max(1e-12 * model.material().particle_stiffness.normal);
        let s0 = model.stress();
        let smax = s0.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let magnitude = ((1e-3 * size).max(1e-9 * smax) / stiff).min(1e-3);
        let mut stiffness_min = f64::INFINITY;
        let response = (0..SCAN)
            .map(|j| {
                let (sin, cos) = Self::angle(j).sin_cos();
                let s = copy.evaluate([magnitude * cos, magnitude * sin, 0.0], false);
                let ds = [s[0] - s0[0], s[1] - s0[1]];
                let k = ds[0].hypot(ds[1]) / magnitude;
                if k.is_finite() {
                    stiffness_min = stiffness_min.min(k);
                }
                ds
            })
            .collect();
        Scan {
            magnitude,
            response,
            stiffness_min,
        }
    }

    /// The strain direction `φ_j` \[rad\].
    fn angle(j: usize) -> f64 {
        std::f64::consts::TAU * j as f64 / SCAN as f64
    }

    /// The scan intervals `[φ_j, φ_j+1]` across which the response turns
    /// through the direction of `target` (on its side), stiffest first.
    fn brackets(&self, target: [f64; 2]) -> Vec<usize> {
        let n = self.response.len();
        let mut found: Vec<(f64, usize)> = (0..n)
            .filter_map(|j| {
                let (a, b) = (self.response[j], self.response[(j + 1) % n]);
                let (ga, gb) = (cross(target, a), cross(target, b));
                let along = dot(target, a) > 0.0 && dot(target, b) > 0.0;
                (along && (ga <= 0.0) != (gb <= 0.0))
                    .then(|| (-(dot(target, a) + dot(target, b)), j))
            })
            .collect();
        found.sort_by(|a, b| a.0.total_cmp(&b.0));
        found.into_iter().map(|(_, j)| j).collect()
    }
}

fn cross(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

fn dot(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

/// The sine of the angle from `target` to the response `ds`.
fn turn(target: [f64; 2], ds: [f64; 2]) -> f64 {
    cross(target, ds) / (target[0].hypot(target[1]) * ds[0].hypot(ds[1]))
}

/// Solve the stress probe `target` on a mirror-reduced `model` in the scan
/// interval `j`: regula falsi (Illinois) on the strain direction, the
/// magnitude rescaled to the probe at every evaluation. Commits once the
/// stress is within `tol` of the target.
fn scan_solve(model: &mut Model, scan: &Scan, j: usize, target: [f64; 2], tol: f64) -> Search {
    let s0 = model.stress();
    let size = target[0].hypot(target[1]);
    let n = scan.response.len();
    let (mut a, mut b) = (Scan::angle(j), Scan::angle(j + 1));
    let (mut ga, mut gb) = (
        turn(target, scan.response[j]),
        turn(target, scan.response[(j + 1) % n]),
    );
    // The homogeneous estimate of the magnitude from the bracket's ends.
    let mut r = scan.magnitude * size
        / (0.5 * (dot(target, scan.response[j]) + dot(target, scan.response[(j + 1) % n])) / size);
    let mut side = 0i8;
    for it in 0..200 {
        let mut m = (a * gb - b * ga) / (gb - ga);
        if !m.is_finite() || it % 4 == 3 || (m - a) * (m - b) >= 0.0 {
            m = 0.5 * (a + b);
        }
        if !(r.is_finite() && r > 0.0 && r < 0.5) {
            return Search::Failed;
        }
        let (sin, cos) = m.sin_cos();
        let s = model.evaluate([r * cos, r * sin, 0.0], false);
        let ds = [s[0] - s0[0], s[1] - s0[1]];
        if !(ds[0].is_finite() && ds[1].is_finite()) {
            return Search::Failed;
        }
        if (ds[0] - target[0]).abs() <= tol && (ds[1] - target[1]).abs() <= tol {
            model.commit();
            return Search::Held;
        }
        let along = dot(target, ds) / size;
        if along > 0.0 {
            r *= (size / along).clamp(0.1, 10.0);
        }
        let gm = turn(target, ds);
        if (gm <= 0.0) == (ga <= 0.0) {
            a = m;
            ga = gm;
            if side == -1 {
                gb *= 0.5;
            }
            side = -1;
        } else {
            b = m;
            gb = gm;
            if side == 1 {
                ga *= 0.5;
            }
            side = 1;
        }
        if (b - a).abs() <= 4.0 * f64::EPSILON * a.abs().max(b.abs()) {
            // The bracket closed on a direction without reaching the
            // stress: the response jumps across it. Without an event on
            // either side it is a switch between sliding and sticking.
            let mut events = 0;
            for x in [a, b] {
                let (sin, cos) = x.sin_cos();
                let _ = model.evaluate([r * cos, r * sin, 0.0], false);
                events += model.trial_events();
            }
            model.discard_trial();
            return if events == 0 {
                Search::Jump
            } else {
                Search::Failed
            };
        }
    }
    model.discard_trial();
    Search::Failed
}

/// Newton on the probe rows with the tangent of each trial state (the
/// generalised Jacobian of the piece it lies on), from the predictor of the
/// committed tangent. Commits and returns true once converged within `tol`.
fn semi_smooth(model: &mut Model, rows: &[Constraint; 3], tol: f64) -> bool {
    let (s0, e0) = (model.stress(), model.strain());
    let Ok(sys) = System::new(rows, &s0, &e0) else {
        return false;
    };
    let n = sys.free.len();
    let t = model.tangent();
    let Some(mut x) = solve_block(&sys.jacobian(&t), n, &sys.predictor(&t, &s0, &e0)) else {
        return false;
    };
    for _ in 0..model.numerics().max_iterations {
        if !x.iter().all(|v| v.is_finite() && v.abs() < 0.5) {
            return false;
        }
        let de = sys.compose(&x);
        let s = model.evaluate(de, true);
        let r = sys.residual(&s, &e0, &de);
        if !r.iter().all(|v| v.is_finite()) {
            return false;
        }
        if r.iter().all(|v| v.abs() <= tol) {
            model.commit();
            return true;
        }
        let Some(t) = model.trial_tangent() else {
            return false;
        };
        let neg: Vec<f64> = r.iter().map(|v| -v).collect();
        let Some(dx) = solve_block(&sys.jacobian(&t), n, &neg) else {
            return false;
        };
        x = x.iter().zip(&dx).map(|(a, b)| a + b).collect();
    }
    model.discard_trial();
    false
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::driver::Recorder;
    use crate::params::{Fabric, Material, Numerics, Stage};

    /// The paper's bonded biaxial test at shear step 150 (ε1 = 1.5 %, past
    /// the peak, q ≈ 272 kPa, 60 % of the bonds failed), as `hbond probe
    /// paper-biaxial-bonded --after 2 --step 150` probes it.
    fn past_the_peak() -> Model {
        let stages = [
            Stage::Isotropic {
                name: None,
                steps: 100,
                pressure: 1e5,
            },
            Stage::Biaxial {
                name: None,
                steps: 1000,
                lateral_stress: 1e5,
                axial_strain: 0.10,
            },
        ];
        let mut m = Model::for_stages(
            Material::default(),
            Fabric::default(),
            Numerics::default(),
            &stages,
        )
        .expect("valid");
        let mut rec = Recorder::default();
        let mut d = Driver::new(&mut m);
        d.start(&stages, &mut rec).expect("valid");
        d.run_stage(0, &stages[0], &mut rec).expect("runs");
        d.run_stage_until(1, &stages[1], 150, &mut rec)
            .expect("runs");
        assert!(m.failures().len() > 100, "past the first failures");
        m
    }

    /// A stress probe of pure axial unloading (ψ = 180°) is held at every
    /// size, and its strain is the strain probe that gives that stress:
    /// elastic, so the same per pascal at every size (to the geometric
    /// update of the cells). The driver's Newton,
    /// started from the loading tangent, cycled between the branches and
    /// reported it as "cannot be held" at 10 Pa and 100 Pa.
    #[test]
    fn a_stress_probe_of_axial_unloading_is_held_at_every_size() {
        let m = past_the_peak();
        let mut per_pa = Vec::new();
        for size in [10.0, 100.0, 1000.0, 1e4] {
            let p = probe(&m, 2, size, ProbeControl::Stress).unwrap();
            let u = p[1];
            assert_eq!(u.angle_deg, 180.0);
            assert!(u.ok && u.status == ProbeStatus::Held, "{size} Pa: {u:?}");
            assert!(u.incremental && u.failures == 0, "{size} Pa: {u:?}");
            assert!((u.stress[0] + size).abs() <= 1e-6 * size, "{u:?}");
            assert!(u.stress[1].abs() <= 1e-6 * size, "{u:?}");
            assert!(u.strain[0] < 0.0 && u.strain[1] > 0.0, "{u:?}");
            assert!(u.second_order_work > 0.0);
            // The strain found, imposed as a strain increment, gives the probe.
            let mut c = m.clone();
            let s = c.evaluate(u.strain, false);
            let s0 = m.stress();
            assert!((s[0] - s0[0] + size).abs() <= 1e-6 * size);
            assert!((s[1] - s0[1]).abs() <= 1e-6 * size);
            per_pa.push([u.strain[0] / size, u.strain[1] / size]);
        }
        for v in &per_pa {
            for k in 0..2 {
                // The same to the geometric update of the cells (|dε| ≈ 1e-4 at 10 kPa).
                let rel = (v[k] - per_pa[0][k]).abs() / per_pa[0][k].abs();
                assert!(rel < 1e-4, "{per_pa:?}");
            }
        }
    }

    /// Smaller stress probes hold at least as many directions as larger
    /// ones (the incremental response is homogeneous of degree one, and a
    /// larger probe can only add bond failures), and the one direction of
    /// this state that none holds, 30°, lies in a jump of the response: the
    /// same at every size. The driver's Newton held 19 of 36 at 10 Pa and
    /// 100 Pa, 35 at 1 kPa.
    #[test]
    fn smaller_stress_probes_hold_at_least_as_many_directions() {
        let m = past_the_peak();
        let mut last = usize::MAX;
        for size in [10.0, 100.0, 1000.0, 1e4] {
            let p = probe(&m, 36, size, ProbeControl::Stress).unwrap();
            let held = p.iter().filter(|q| q.ok).count();
            let lost: Vec<(f64, ProbeStatus)> = p
                .iter()
                .filter(|q| !q.ok)
                .map(|q| (q.angle_deg, q.status))
                .collect();
            eprintln!("stress probes of {size} Pa: {held} of 36 held; not: {lost:?}");
            assert!(
                held <= last,
                "{size} Pa: {held} held, {last} at a smaller size"
            );
            assert_eq!(lost, vec![(30.0, ProbeStatus::Jump)], "{size} Pa");
            last = held;
            for q in p.iter().filter(|q| q.ok) {
                let psi = q.angle_deg.to_radians();
                assert!((q.stress[0] - size * psi.cos()).abs() <= 1e-6 * size);
                assert!((q.stress[1] - size * psi.sin()).abs() <= 1e-6 * size);
            }
        }
    }

    /// A probe that breaks bonds is held but not incremental, and its
    /// strain per pascal exceeds that of a probe ten times smaller in the
    /// same direction; a probe without events is incremental, its strain
    /// per pascal that of the smaller probe.
    #[test]
    fn a_probe_that_breaks_bonds_is_flagged_not_incremental() {
        let m = past_the_peak();
        let small = probe(&m, 36, 100.0, ProbeControl::Stress).unwrap();
        let large = probe(&m, 36, 1000.0, ProbeControl::Stress).unwrap();
        assert!(small.iter().filter(|q| q.ok).all(|q| q.incremental));
        let broken: Vec<&Probe> = large.iter().filter(|q| q.failures > 0).collect();
        assert!(
            !broken.is_empty(),
            "the test needs a probe that breaks bonds"
        );
        for q in broken {
            assert!(q.ok && !q.incremental, "{q:?}");
            let s = small.iter().find(|s| s.angle_deg == q.angle_deg).unwrap();
            let n = |p: &Probe, size: f64| p.strain[0].hypot(p.strain[1]) / size;
            assert!(n(q, 1000.0) > 1.5 * n(s, 100.0), "{q:?} against {s:?}");
        }
        for (q, s) in large.iter().zip(&small) {
            if q.ok && q.failures == 0 {
                assert!(q.incremental, "{q:?}");
                let rel = (q.strain[0] / 1000.0 - s.strain[0] / 100.0).abs()
                    / (s.strain[0] / 100.0).abs().max(1e-12);
                assert!(rel < 1e-2, "{q:?} against {s:?}");
            }
        }
    }

    /// The default stress probe is 1e-4 of the mean stress; the default
    /// strain probe 1e-5.
    #[test]
    fn the_default_stress_probe_scales_with_the_mean_stress() {
        let m = past_the_peak();
        let s = m.stress();
        let p = 0.5 * (s[0] + s[1]);
        assert_eq!(default_size(&m, ProbeControl::Stress), 1e-4 * p);
        assert_eq!(default_size(&m, ProbeControl::Strain), 1e-5);
        let fresh =
            Model::new(Material::default(), Fabric::default(), Numerics::default()).expect("valid");
        assert_eq!(fresh.stress(), [0.0; 3]);
        assert_eq!(default_size(&fresh, ProbeControl::Stress), 1e-5 * 2e8 / 1.0);
    }
}
