//! What the types do not say about a key: its range, its unit and its
//! meaning, for the scene reference (`hbond schema`, the README).
//!
//! Which keys exist, what each may hold, its default and when it is
//! required come from the types (`tree`); a test keeps this table and the
//! types to the same keys, and another holds every [`Range`] against the
//! validators of the core, so that the reference cannot promise a range the
//! validator does not keep.

use hbond_core::params::MAX_STEPS_PER_STAGE;

/// The valid range of a number.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Range {
    /// `> a`.
    Above(f64),
    /// `>= a`.
    AtLeast(f64),
    /// `>= ` the sibling key named (a uniform distribution's `max` is at
    /// least its `min`).
    AtLeastKey(&'static str),
    /// `in (a, b)`.
    Open(f64, f64),
    /// `in [a, b]`.
    Closed(f64, f64),
    /// `in [a, b)`.
    RightOpen(f64, f64),
    /// `>= min` and a multiple of `of`.
    MultipleOf {
        /// The least value.
        min: f64,
        /// The values are multiples of it.
        of: f64,
    },
}

impl Range {
    /// The range as the reference writes it, `in (0, 90)` or `>= 2`; `ge`
    /// is how `>=` is written (`>=` in the table, `≥` in a message).
    pub fn render(&self, ge: &str) -> String {
        match *self {
            Range::Above(a) => format!("> {a}"),
            Range::AtLeast(a) => format!("{ge} {a}"),
            Range::AtLeastKey(k) => format!("{ge} {k}"),
            Range::Open(a, b) => format!("in ({a}, {b})"),
            Range::Closed(a, b) => format!("in [{a}, {b}]"),
            Range::RightOpen(a, b) => format!("in [{a}, {b})"),
            Range::MultipleOf { min, of } => format!("{ge} {min}, a multiple of {of}"),
        }
    }
}

/// What the reference says of one key beyond its type.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Note {
    /// Dotted path, as the derived keys spell it (`stages[].steps`,
    /// `material.bond.strength.<mode>.scale`).
    pub path: &'static str,
    /// The valid range of a number.
    pub range: Option<Range>,
    /// For a key with a value in the resolved default scene, a remark
    /// printed after that value (the value itself is read from the code);
    /// for a key without one, the default as the reference writes it. Empty
    /// for a required key, whose "required (…)" is derived from the types.
    pub default: &'static str,
    /// SI unit, `-` for none.
    pub unit: &'static str,
    /// What the key means.
    pub meaning: &'static str,
}

const fn n(
    path: &'static str,
    range: Option<Range>,
    default: &'static str,
    unit: &'static str,
    meaning: &'static str,
) -> Note {
    Note {
        path,
        range,
        default,
        unit,
        meaning,
    }
}

/// The keys of the reference, in the order of the scene format.
#[rustfmt::skip]
pub const NOTES: &[Note] = &[
    n("name", None, "", "-", "Name of the scene; the default output directory is `hbond-out/<name>`."),
    n("material", None, "(the paper's material below, bonded)", "-", "Grain and bond material (docs/theory.md §2.1, §3, §4). Every key left out, at any level, takes the default below: the paper's calibrated material (docs/paper.md)."),
    n("material.radius", Some(Range::Above(0.0)), "", "m", "Grain radius `r`."),
    n("material.particle_stiffness.normal", Some(Range::Above(0.0)), "", "N/m", "Particle normal stiffness `knp`."),
    n("material.particle_stiffness.tangential", Some(Range::Above(0.0)), "", "N/m", "Particle tangential stiffness `ktp`."),
    n("material.friction_angle_deg", Some(Range::Open(0.0, 90.0)), "", "deg", "Inter-particle friction angle `φ`; `μ = tan φ`."),
    n("material.rotation_constraint", None, "", "-", "The flag `g`: `true` is the H-bond paper's model (g = 1), `false` the 2011 H-model (g = 0)."),
    n("material.bond", None, "(the bond below)", "-", "The solid bond; `null` for an unbonded specimen."),
    n("material.bond.stiffness.normal", Some(Range::Above(0.0)), "", "N/m", "Bond normal stiffness `knb`, in series with the particles."),
    n("material.bond.stiffness.tangential", Some(Range::Above(0.0)), "", "N/m", "Bond tangential stiffness `ktb`."),
    n("material.bond.strength.compression", Some(Range::AtLeast(0.0)), "", "N", "Compressive strength `Rnc`: the bond fails when `Fn >= Rnc`; `null` or `.inf`: never. A mapping with a `distribution` key instead draws each bond's strength (docs/theory.md §13.1, eqs. (67)–(70))."),
    n("material.bond.strength.traction", Some(Range::AtLeast(0.0)), "", "N", "Tensile strength `Rnt`, a magnitude: the bond fails when `Fn <= -Rnt`; `null` or `.inf`: never; or a distribution, as `compression`."),
    n("material.bond.strength.shear", Some(Range::AtLeast(0.0)), "", "N", "Shear strength `Rs` (contact 1): the bond fails when the magnitude of `Ft` reaches `Rs`; `null` or `.inf`: never; or a distribution, as `compression`."),
    n("material.bond.strength.<mode>.distribution", None, "required (a distribution)", "-", "The distribution of one strength (`<mode>` is `compression`, `traction` or `shear`): `{distribution: weibull, scale: S, modulus: m}` (eq. (67), mean `S Γ(1 + 1/m)`), `{distribution: lognormal, mean: M, cov: c}` (eq. (68)), `{distribution: normal, mean: M, std: s}`, truncated at zero by redrawing (eq. (69)), or `{distribution: uniform, min: a, max: b}` (eq. (70))."),
    n("material.bond.strength.<mode>.scale", Some(Range::Above(0.0)), "", "N", "Weibull: the scale `S`."),
    n("material.bond.strength.<mode>.modulus", Some(Range::Above(0.0)), "", "-", "Weibull: the modulus `m`; the larger, the narrower (`m → ∞` is a fixed strength `S`)."),
    n("material.bond.strength.<mode>.mean", Some(Range::Above(0.0)), "", "N", "Lognormal, normal: the mean `M` (of the untruncated normal)."),
    n("material.bond.strength.<mode>.cov", Some(Range::Above(0.0)), "", "-", "Lognormal: the coefficient of variation `c` of the strength."),
    n("material.bond.strength.<mode>.std", Some(Range::AtLeast(0.0)), "", "N", "Normal: the standard deviation `s`."),
    n("material.bond.strength.<mode>.min", Some(Range::AtLeast(0.0)), "", "N", "Uniform: the lower bound `a`."),
    n("material.bond.strength.<mode>.max", Some(Range::AtLeastKey("min")), "", "N", "Uniform: the upper bound `b`."),
    n("material.bond.correlation", None, "", "-", "Drawn strengths of one bond: each from its own quantile, or the three from one quantile (a bond weak in one mode is weak in every mode; docs/theory.md §13.1)."),
    n("material.bond.fraction", Some(Range::Closed(0.0, 1.0)), "", "-", "Probability that a bond exists, drawn for bond 1 and bond 2 of each cell; a missing bond is an unbonded contact from the start (docs/theory.md §13.2, eq. (71))."),
    n("material.bond.seed", None, "", "-", "Seed of the draws; each draw is a pure function of the seed, the orientation, the replica and the bond (docs/theory.md §13.3)."),
    n("material.bond.envelope", None, "", "-", "Bond failure criterion: the paper's three independent limits, or the coupled `(Fn/Rn)² + (Ft/Rs)² >= 1` with `Rn = Rnc` for `Fn >= 0` and `Rnt` for `Fn < 0` (docs/theory.md §13.4, eqs. (73)–(76))."),
    n("fabric.opening_angle_deg", Some(Range::Open(30.0, 90.0)), "", "deg", "Initial opening angle `α0` of the cells."),
    n("fabric.directions", Some(Range::AtLeast(2.0)), "", "-", "Number `N` of cell orientations `θi = iπ/N`. `auto`: a pilot run at 90 directions estimates its direction error `e` (of the peak \\|q\\|), and the run goes on at `N = 90 (3 e / error)^r`, `r = 1` (`r = 2` with drawn bonds), rounded up to a multiple of 4, at least 90 (docs/theory.md §11.1, eq. (64a)); `summary.json` says why (`directions_choice`), and the run warns, naming the N to use, when its own estimate ends above `error`."),
    n("fabric.error", Some(Range::Open(0.0, 1.0)), "0.01 (with `directions: auto` only)", "-", "Target of `directions: auto`: the run's direction error relative to the peak \\|q\\| (0.01 is 1 %); refused with a count of directions."),
    n("fabric.anisotropy.amplitude", Some(Range::RightOpen(0.0, 1.0)), "", "-", "Amplitude `a` of the orientation weights `1 + a cos 2(θ − θa)`."),
    n("fabric.anisotropy.direction_deg", None, "", "deg", "Direction `θa` of the most populated orientation."),
    n("fabric.cell_volume", None, "", "-", "Cell-volume convention (docs/theory.md §8): the 2011 H-model's hexagon l1 (l2 − 2r cos α), which is not the hexagon's area, the box through the grain centres, the box around the grains, or the true area of the hexagon through the centres (hbond's variant)."),
    n("fabric.cells_per_direction", Some(Range::AtLeast(1.0)), "", "-", "Cells `k` per orientation, each of weight `w/k` with its own draws (docs/theory.md §13.3, eq. (72)); with drawn strengths, `k > 1` smooths the response in θ."),
    n("numerics.scheme", None, "", "-", "`event` locates every contact event inside an increment; `plain` tests the limits at its end."),
    n("numerics.stress_tolerance", Some(Range::Open(0.0, 1.0)), "", "-", "Relative tolerance on the controlled stresses."),
    n("numerics.max_events_per_step", Some(Range::Closed(1.0, 1000.0)), "", "-", "Cap on the events located in one cell in one increment."),
    n("numerics.recontact", None, "", "-", "Let collapsed cells re-form when their contacts close (docs/theory.md §6.2)."),
    n("numerics.threads", Some(Range::Closed(0.0, 1024.0)), "", "-", "Worker threads; 0 uses all cores."),
    n("numerics.max_iterations", Some(Range::Closed(1.0, 1000.0)), "", "-", "Newton iterations per increment before the fallbacks."),
    n("numerics.max_step_cuts", Some(Range::Closed(0.0, 40.0)), "", "-", "Halvings of an increment before the stage stops with an error."),
    n("numerics.kinematics", None, "", "-", "Update of the cell lengths: forward Euler (docs/theory.md §2.2, eq. (7)) or the exact exponential solution (eq. (8))."),
    n("numerics.symmetry", None, "", "-", "Use the mirror symmetry θ ↔ π − θ when it holds (half the cells computed)."),
    n("numerics.equilibrium_corrections", Some(Range::Closed(0.0, 20.0)), "", "-", "Newton corrections of each cell's equilibrium at the end of an increment; 0 is the one-shot residual-corrected scheme (docs/theory.md §5.2, §10.1)."),
    n("stages", None, "", "-", "Loading stages, run in order; each has a `type`."),
    n("stages[].type", None, "", "-", "The kind of stage. Each step of a stage is three linear constraint rows `Σ a σ + Σ b ε = c` over 11, 22, 12 (docs/theory.md §12, eq. (65))."),
    n("stages[].name", None, "stageN", "-", "Name of the stage in the outputs (N counts from 1)."),
    n("stages[].steps", Some(Range::Closed(1.0, MAX_STEPS_PER_STAGE as f64)), "", "-", "Number of equal increments; at most 10⁸ per stage (`hbond_core::params::MAX_STEPS_PER_STAGE`)."),
    n("stages[].pressure", None, "", "Pa", "Isotropic: `σ11 = σ22` ramped to this value, `ε12 = 0`."),
    n("stages[].lateral_stress", None, "", "Pa", "Biaxial: `σ22` held at this value (ramped from the current one), `ε12 = 0`."),
    n("stages[].axial_strain", Some(Range::Open(-0.5, 0.5)), "", "-", "Axial strain added to `ε11` over the stage. Constant_p: at constant `p = (σ11 + σ22)/2`, held at its value at the start of the stage, with `ε12 = 0`."),
    n("stages[].lambda", None, "", "-", "Proportional: `δε22 = λ δε11`; -1 is isochoric."),
    n("stages[].e11", None, "{strain: 0}", "- or Pa", "General: component 11, a total strain increment over the stage or a stress target at its end (ramped); `s11` is a synonym."),
    n("stages[].e22", None, "{strain: 0}", "- or Pa", "General: component 22, as `e11`; `s22` is a synonym."),
    n("stages[].e12", None, "{strain: 0}", "- or Pa", "General: the tensor shear component 12, as `e11`; `s12` is a synonym."),
    n("stages[].control", None, "", "-", "Cyclic: the one driven component, `{e11: {amplitude: A}}` (strain) or `{s11: {amplitude: A}}` (stress). Each cycle is a triangle wave from the value at the start of the stage up to start + A, down to start − A and back to the start; `ε12 = 0`."),
    n("stages[].control.e11.amplitude", Some(Range::Open(0.0, 0.5)), "required (cyclic, strain)", "-", "Cyclic: the amplitude `A` of `ε11`."),
    n("stages[].control.s11.amplitude", Some(Range::Above(0.0)), "required (cyclic, stress)", "Pa", "Cyclic: the amplitude `A` of `σ11`. A load the specimen cannot carry stops the stage with the steps before it kept."),
    n("stages[].lateral", None, "stress", "-", "Cyclic: `stress` holds `σ22` at its value at the start of the stage (drained); `isochoric` imposes `δε22 = −δε11` (the undrained test of a dry analogue)."),
    n("stages[].cycles", Some(Range::AtLeast(1.0)), "", "-", "Cyclic: the number of cycles; `history.csv` numbers them in `cycle`."),
    n("stages[].steps_per_cycle", Some(Range::MultipleOf { min: 4.0, of: 4.0 }), "", "-", "Cyclic: the steps of one cycle, a quarter cycle being `steps_per_cycle / 4` equal steps; the stage has `cycles × steps_per_cycle` steps."),
    n("output.dir", None, "hbond-out/<name>", "-", "Output directory (`-o DIR` overrides it)."),
    n("output.every", Some(Range::AtLeast(1.0)), "", "-", "Write every n-th step to `history.csv` and `cells.csv`; the last step of each stage is always written."),
    n("output.track_orientations_deg", None, "", "deg", "Orientations whose cells go to `cells.csv`; each is the nearest discrete orientation."),
];
