//! The table of bad scenes: each case is a scene and the fragments its
//! message must contain. The tests of hbond-io check the library's error
//! for every case; the tests of hbond-cli include this file (by `#[path]`)
//! and run a few cases through the binary. It depends on nothing but std.

/// A valid stage list, appended to scenes that test something else.
pub const STAGES: &str = "stages:\n  - {type: isotropic, pressure: 1.0e5, steps: 2}\n";

/// A bonded material whose bond block a case can edit.
pub const BOND: &str = "  bond:\n    stiffness: {normal: 2.0e8, tangential: 1.0e8}\n";

/// A bad scene and what its error must say.
pub struct Case {
    /// What the case tests.
    pub what: &'static str,
    /// The scene.
    pub yaml: String,
    /// The error's path.
    pub path: &'static str,
    /// The line of the offending key, when the parser gives it.
    pub line: Option<usize>,
    /// Fragments of the rendered message (the value, the range, the reason).
    pub fragments: &'static [&'static str],
}

pub fn case(
    what: &'static str,
    yaml: impl Into<String>,
    path: &'static str,
    line: Option<usize>,
    fragments: &'static [&'static str],
) -> Case {
    Case {
        what,
        yaml: yaml.into(),
        path,
        line,
        fragments,
    }
}

/// `head`, followed by the valid [`STAGES`].
pub fn with_stages(head: &str) -> String {
    format!("{head}{STAGES}")
}

/// The table.
pub fn cases() -> Vec<Case> {
    vec![
        // An unknown key, with a suggestion.
        case(
            "unknown key",
            with_stages("fabric:\n  opening_angle: 40\n"),
            "fabric.opening_angle",
            Some(2),
            &["unknown key `opening_angle`", "did you mean `opening_angle_deg`?"],
        ),
        case(
            "unknown key in a stage",
            "stages:\n  - {type: isotropic, pressure: 1.0e5, step: 2}\n",
            "stages[0].step",
            Some(2),
            &["unknown key `step`", "did you mean `steps`?", "(valid: `name`, `steps`, `pressure`)"],
        ),
        case(
            "unknown stage type",
            "stages:\n  - {type: isotropik, pressure: 1.0e5, steps: 2}\n",
            "stages[0].type",
            Some(2),
            &["unknown value `isotropik`", "did you mean `isotropic`?"],
        ),
        // A wrong type.
        case(
            "wrong type, integer",
            with_stages("fabric:\n  directions: many\n"),
            "fabric.directions",
            Some(2),
            &["invalid type: string \"many\"", "expected a whole number ≥ 2"],
        ),
        case(
            "wrong type, number",
            with_stages("material:\n  radius: large\n"),
            "material.radius",
            Some(2),
            &["invalid type: string \"large\"", "expected a number"],
        ),
        case(
            "negative integer",
            "stages:\n  - {type: isotropic, pressure: 1.0e5, steps: -3}\n",
            "stages[0].steps",
            Some(2),
            &["`-3`", "expected a whole number in [1, 100000000]"],
        ),
        // A missing required key.
        case(
            "missing stages",
            "fabric: {directions: 36}\n",
            "",
            None,
            &["missing required key `stages`"],
        ),
        case(
            "missing stage key",
            "stages:\n  - {type: isotropic, steps: 2}\n",
            "stages[0]",
            Some(2),
            &["missing required key `pressure`"],
        ),
        // A stiffness component left out takes its default
        // (tests/regression.rs): no longer an error.
        // A stiffness ≤ 0.
        case(
            "zero particle stiffness",
            with_stages("material:\n  particle_stiffness: {normal: 0, tangential: 1.0e8}\n"),
            "material.particle_stiffness.normal",
            Some(2),
            &["0 is invalid", "must be > 0"],
        ),
        case(
            "negative bond stiffness",
            with_stages(
                "material:\n  bond:\n    stiffness: {normal: 2.0e8, tangential: -1.0e8}\n    strength: {}\n",
            ),
            "material.bond.stiffness.tangential",
            Some(3),
            &["-100000000 is invalid", "must be > 0"],
        ),
        // A strength < 0.
        case(
            "negative strength",
            with_stages(&format!("material:\n{BOND}    strength: {{traction: -5.0e5}}\n")),
            "material.bond.strength.traction",
            Some(4),
            &["-500000 is invalid", "must be ≥ 0", ".inf or omitted"],
        ),
        // Strength distributions, the bonded fraction and the replicas
        // (docs/theory.md §13).
        case(
            "Weibull modulus 0",
            with_stages(&format!(
                "material:\n{BOND}    strength: {{compression: {{distribution: weibull, scale: 5.0e5, modulus: 0}}}}\n"
            )),
            "material.bond.strength.compression.modulus",
            None,
            &["0 is invalid", "Weibull modulus must be > 0"],
        ),
        case(
            "negative Weibull modulus",
            with_stages(&format!(
                "material:\n{BOND}    strength: {{shear: {{distribution: weibull, scale: 5.0e5, modulus: -2}}}}\n"
            )),
            "material.bond.strength.shear.modulus",
            None,
            &["-2 is invalid", "> 0"],
        ),
        case(
            "lognormal cov 0",
            with_stages(&format!(
                "material:\n{BOND}    strength: {{traction: {{distribution: lognormal, mean: 5.0e5, cov: 0}}}}\n"
            )),
            "material.bond.strength.traction.cov",
            None,
            &["0 is invalid", "coefficient of variation must be > 0"],
        ),
        case(
            "normal std < 0",
            with_stages(&format!(
                "material:\n{BOND}    strength: {{traction: {{distribution: normal, mean: 5.0e5, std: -1}}}}\n"
            )),
            "material.bond.strength.traction.std",
            None,
            &["-1 is invalid", "standard deviation must be ≥ 0"],
        ),
        case(
            "uniform min > max",
            with_stages(&format!(
                "material:\n{BOND}    strength: {{shear: {{distribution: uniform, min: 7.0e5, max: 5.0e5}}}}\n"
            )),
            "material.bond.strength.shear.min",
            None,
            &["700000 is invalid", "must be ≤ max = 500000"],
        ),
        case(
            "unknown distribution",
            with_stages(&format!(
                "material:\n{BOND}    strength: {{shear: {{distribution: gamma, mean: 5.0e5}}}}\n"
            )),
            "material.bond.strength.shear.distribution",
            Some(4),
            &["unknown value `gamma`", "`weibull`, `lognormal`, `normal`, `uniform`"],
        ),
        case(
            "fraction above 1",
            with_stages(&format!("material:\n{BOND}    fraction: 1.5\n")),
            "material.bond.fraction",
            None,
            &["1.5 is invalid", "[0, 1]"],
        ),
        case(
            "negative fraction",
            with_stages(&format!("material:\n{BOND}    fraction: -0.25\n")),
            "material.bond.fraction",
            None,
            &["-0.25 is invalid", "[0, 1]"],
        ),
        case(
            "no cell per direction",
            with_stages("fabric:\n  cells_per_direction: 0\n"),
            "fabric.cells_per_direction",
            None,
            &["0 is invalid", "at least 1 cell"],
        ),
        case(
            "unknown envelope",
            with_stages(&format!("material:\n{BOND}    envelope: round\n")),
            "material.bond.envelope",
            None,
            &["round", "independent", "elliptic"],
        ),
        // A friction angle outside (0°, 90°).
        case(
            "friction angle 90°",
            with_stages("material:\n  friction_angle_deg: 90\n"),
            "material.friction_angle_deg",
            Some(2),
            &["90 is invalid", "(0°, 90°)"],
        ),
        case(
            "friction angle 0°",
            with_stages("material:\n  friction_angle_deg: 0\n"),
            "material.friction_angle_deg",
            Some(2),
            &["0 is invalid", "(0°, 90°)"],
        ),
        // An opening angle outside the admissible range: which end, and why.
        case(
            "opening angle at the lower end",
            with_stages("fabric:\n  opening_angle_deg: 30\n"),
            "fabric.opening_angle_deg",
            Some(2),
            &["30 is invalid", "(30°, 90°)", "at or below 30° grains 2 and 6 overlap"],
        ),
        case(
            "opening angle at the upper end",
            with_stages("fabric:\n  opening_angle_deg: 95\n"),
            "fabric.opening_angle_deg",
            Some(2),
            &["95 is invalid", "(30°, 90°)", "at or above 90° grains 1 and 4 overlap"],
        ),
        // Fewer than 2 directions.
        case(
            "one direction",
            with_stages("fabric:\n  directions: 1\n"),
            "fabric.directions",
            Some(2),
            &["1 is invalid", "at least 2 orientations"],
        ),
        // An anisotropy amplitude ≥ 1.
        case(
            "anisotropy amplitude 1",
            with_stages("fabric:\n  anisotropy: {amplitude: 1.0}\n"),
            "fabric.anisotropy.amplitude",
            Some(2),
            &["1 is invalid", "[0, 1)", "must stay positive"],
        ),
        case(
            "negative anisotropy amplitude",
            with_stages("fabric:\n  anisotropy: {amplitude: -0.2}\n"),
            "fabric.anisotropy.amplitude",
            Some(2),
            &["-0.2 is invalid", "[0, 1)"],
        ),
        // `steps` of 0.
        case(
            "zero steps",
            "stages:\n  - {type: isotropic, pressure: 1.0e5, steps: 2}\n  - type: biaxial\n    \
             lateral_stress: 1.0e5\n    axial_strain: 0.1\n    steps: 0\n",
            "stages[1].steps",
            Some(6),
            &["0 is invalid", "at least 1 step"],
        ),
        // NaN or infinity anywhere.
        case(
            "NaN radius",
            with_stages("material:\n  radius: .nan\n"),
            "material.radius",
            Some(2),
            &["NaN is invalid", "finite"],
        ),
        case(
            "infinite stiffness",
            with_stages("material:\n  particle_stiffness: {normal: .inf, tangential: 1.0e8}\n"),
            "material.particle_stiffness.normal",
            Some(2),
            &["inf is invalid", "finite"],
        ),
        case(
            "NaN strength",
            with_stages(&format!("material:\n{BOND}    strength: {{shear: .nan}}\n")),
            "material.bond.strength.shear",
            Some(4),
            &["NaN is invalid", "≥ 0 (or .inf)"],
        ),
        case(
            "minus infinite strength",
            with_stages(&format!("material:\n{BOND}    strength: {{compression: -.inf}}\n")),
            "material.bond.strength.compression",
            Some(4),
            &["-inf is invalid", "≥ 0 (or .inf)"],
        ),
        case(
            "NaN friction angle",
            with_stages("material:\n  friction_angle_deg: .nan\n"),
            "material.friction_angle_deg",
            Some(2),
            &["NaN is invalid", "finite"],
        ),
        case(
            "NaN opening angle",
            with_stages("fabric:\n  opening_angle_deg: .nan\n"),
            "fabric.opening_angle_deg",
            Some(2),
            &["NaN is invalid", "finite"],
        ),
        case(
            "infinite anisotropy direction",
            with_stages("fabric:\n  anisotropy: {amplitude: 0.5, direction_deg: .inf}\n"),
            "fabric.anisotropy.direction_deg",
            Some(2),
            &["inf is invalid", "finite"],
        ),
        case(
            "NaN tolerance",
            with_stages("numerics:\n  stress_tolerance: .nan\n"),
            "numerics.stress_tolerance",
            Some(2),
            &["NaN is invalid", "finite"],
        ),
        case(
            "infinite pressure",
            "stages:\n  - {type: isotropic, pressure: .inf, steps: 2}\n",
            "stages[0].pressure",
            Some(2),
            &["inf is invalid", "finite"],
        ),
        case(
            "NaN lambda",
            "stages:\n  - {type: proportional, lambda: .nan, axial_strain: 0.01, steps: 2}\n",
            "stages[0].lambda",
            Some(2),
            &["NaN is invalid", "finite"],
        ),
        case(
            "infinite strain component",
            "stages:\n  - {type: general, steps: 2, e11: {strain: .inf}}\n",
            "stages[0].e11.strain",
            Some(2),
            &["inf is invalid", "finite"],
        ),
        case(
            "NaN stress component",
            "stages:\n  - {type: general, steps: 2, e11: {strain: 0.01}, s22: {stress: .nan}}\n",
            "stages[0].s22.stress",
            Some(2),
            &["NaN is invalid", "finite"],
        ),
        case(
            "infinite tracked orientation",
            with_stages("output:\n  track_orientations_deg: [45, .inf]\n"),
            "output.track_orientations_deg[1]",
            Some(2),
            &["inf is invalid", "finite angle"],
        ),
        // A strain beyond the small-strain range of one stage.
        case(
            "stage strain too large",
            "stages:\n  - {type: biaxial, lateral_stress: 1.0e5, axial_strain: 0.7, steps: 10}\n",
            "stages[0].axial_strain",
            Some(2),
            &["0.7 is invalid", "(−0.5, 0.5)"],
        ),
        // A general stage that controls no component...
        case(
            "general stage without components",
            "stages:\n  - {type: general, steps: 2}\n",
            "stages[0]",
            Some(2),
            &["must control at least one of e11/s11, e22/s22, e12/s12"],
        ),
        // ... or controls a stress that cannot be reached.
        case(
            "general stage pulling an unbonded specimen apart",
            "material: {bond: null}\n\
             stages:\n  - {type: general, steps: 2, s11: {stress: -1.0e5}, s22: {stress: -1.0e5}}\n",
            "stages[0]",
            Some(3),
            &["s11 + s22 = -200000", "controls a stress that cannot be reached", "σ11 + σ22 ≥ 0"],
        ),
        case(
            "isotropic tension without tensile strength",
            format!(
                "material:\n{BOND}    strength: {{traction: 0}}\n\
                 stages:\n  - {{type: isotropic, pressure: -1.0e4, steps: 2}}\n"
            ),
            "stages[0].pressure",
            Some(6),
            &["-10000 is invalid", "controls a stress that cannot be reached"],
        ),
        // An empty stage list.
        case(
            "empty stage list",
            "stages: []\n",
            "stages",
            Some(1),
            &["at least one stage is needed"],
        ),
    ]
}
