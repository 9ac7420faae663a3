//! The scene reference: every key of a scene with its type, default, unit
//! and meaning, as printed by `hbond schema` and as the README's
//! "Scene reference" section (a test keeps the two identical).

/// One key of the scene format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Key {
    /// Dotted path; `stages[].x` is a key of every stage of that type.
    pub path: &'static str,
    /// YAML type.
    pub ty: &'static str,
    /// For a key with a value in the resolved default scene, a remark
    /// printed after that value (the value itself is read from the code, so
    /// it never goes stale); for the other keys, the whole default
    /// (`required` if the key may not be left out).
    pub default: &'static str,
    /// SI unit, `-` for none.
    pub unit: &'static str,
    /// What the key means.
    pub meaning: &'static str,
}

const fn k(
    path: &'static str,
    ty: &'static str,
    default: &'static str,
    unit: &'static str,
    meaning: &'static str,
) -> Key {
    Key {
        path,
        ty,
        default,
        unit,
        meaning,
    }
}

/// Every key of a scene, in the order of the scene format.
pub const KEYS: &[Key] = &[
    k("name", "string", "", "-", "Name of the scene; the default output directory is `hbond-out/<name>`."),
    k("material", "mapping", "(the paper's material below, bonded)", "-", "Grain and bond material (docs/theory.md §2.1, §3, §4). Every key left out, at any level, takes the default below: the paper's calibrated material (docs/paper.md)."),
    k("material.radius", "float > 0", "", "m", "Grain radius `r`."),
    k("material.particle_stiffness.normal", "float > 0", "", "N/m", "Particle normal stiffness `knp`."),
    k("material.particle_stiffness.tangential", "float > 0", "", "N/m", "Particle tangential stiffness `ktp`."),
    k("material.friction_angle_deg", "float in (0, 90)", "", "deg", "Inter-particle friction angle `φ`; `μ = tan φ`."),
    k("material.rotation_constraint", "bool", "", "-", "The flag `g`: `true` is the H-bond paper's model (g = 1), `false` the 2011 H-model (g = 0)."),
    k("material.bond", "mapping or null", "(the bond below)", "-", "The solid bond; `null` for an unbonded specimen."),
    k("material.bond.stiffness.normal", "float > 0", "", "N/m", "Bond normal stiffness `knb`, in series with the particles."),
    k("material.bond.stiffness.tangential", "float > 0", "", "N/m", "Bond tangential stiffness `ktb`."),
    k("material.bond.strength.compression", "float >= 0, null or a distribution", "", "N", "Compressive strength `Rnc`: the bond fails when `Fn >= Rnc`; `null` or `.inf`: never. A mapping with a `distribution` key instead draws each bond's strength (docs/theory.md §13.1, eqs. (67)–(70))."),
    k("material.bond.strength.traction", "float >= 0, null or a distribution", "", "N", "Tensile strength `Rnt`, a magnitude: the bond fails when `Fn <= -Rnt`; `null` or `.inf`: never; or a distribution, as `compression`."),
    k("material.bond.strength.shear", "float >= 0, null or a distribution", "", "N", "Shear strength `Rs` (contact 1): the bond fails when the magnitude of `Ft` reaches `Rs`; `null` or `.inf`: never; or a distribution, as `compression`."),
    k("material.bond.strength.<mode>.distribution", "weibull, lognormal, normal or uniform", "required (a distribution)", "-", "The distribution of one strength (`<mode>` is `compression`, `traction` or `shear`): `{distribution: weibull, scale: S, modulus: m}` (eq. (67), mean `S Γ(1 + 1/m)`), `{distribution: lognormal, mean: M, cov: c}` (eq. (68)), `{distribution: normal, mean: M, std: s}`, truncated at zero by redrawing (eq. (69)), or `{distribution: uniform, min: a, max: b}` (eq. (70))."),
    k("material.bond.strength.<mode>.scale", "float > 0", "required (weibull)", "N", "Weibull: the scale `S`."),
    k("material.bond.strength.<mode>.modulus", "float > 0", "required (weibull)", "-", "Weibull: the modulus `m`; the larger, the narrower (`m → ∞` is a fixed strength `S`)."),
    k("material.bond.strength.<mode>.mean", "float > 0", "required (lognormal, normal)", "N", "Lognormal, normal: the mean `M` (of the untruncated normal)."),
    k("material.bond.strength.<mode>.cov", "float > 0", "required (lognormal)", "-", "Lognormal: the coefficient of variation `c` of the strength."),
    k("material.bond.strength.<mode>.std", "float >= 0", "required (normal)", "N", "Normal: the standard deviation `s`."),
    k("material.bond.strength.<mode>.min", "float >= 0", "required (uniform)", "N", "Uniform: the lower bound `a`."),
    k("material.bond.strength.<mode>.max", "float >= min", "required (uniform)", "N", "Uniform: the upper bound `b`."),
    k("material.bond.correlation", "independent or same", "", "-", "Drawn strengths of one bond: each from its own quantile, or the three from one quantile (a bond weak in one mode is weak in every mode; docs/theory.md §13.1)."),
    k("material.bond.fraction", "float in [0, 1]", "", "-", "Probability that a bond exists, drawn for bond 1 and bond 2 of each cell; a missing bond is an unbonded contact from the start (docs/theory.md §13.2, eq. (71))."),
    k("material.bond.seed", "unsigned integer", "", "-", "Seed of the draws; each draw is a pure function of the seed, the orientation, the replica and the bond (docs/theory.md §13.3)."),
    k("material.bond.envelope", "independent or elliptic", "", "-", "Bond failure criterion: the paper's three independent limits, or the coupled `(Fn/Rn)² + (Ft/Rs)² >= 1` with `Rn = Rnc` for `Fn >= 0` and `Rnt` for `Fn < 0` (docs/theory.md §13.4, eqs. (73)–(76))."),
    k("fabric.opening_angle_deg", "float in (30, 90)", "", "deg", "Initial opening angle `α0` of the cells."),
    k("fabric.directions", "integer >= 2 or auto", "", "-", "Number `N` of cell orientations `θi = iπ/N`. `auto`: a pilot run at 90 directions estimates its direction error `e` (of the peak \\|q\\|), and the run goes on at `N = 90 (3 e / error)^r`, `r = 1` (`r = 2` with drawn bonds), rounded up to a multiple of 4, at least 90 (docs/theory.md §11.1, eq. (64a)); `summary.json` says why (`directions_choice`), and the run warns, naming the N to use, when its own estimate ends above `error`."),
    k("fabric.error", "float in (0, 1)", "0.01 (with `directions: auto` only)", "-", "Target of `directions: auto`: the run's direction error relative to the peak \\|q\\| (0.01 is 1 %); refused with a count of directions."),
    k("fabric.anisotropy.amplitude", "float in [0, 1)", "", "-", "Amplitude `a` of the orientation weights `1 + a cos 2(θ − θa)`."),
    k("fabric.anisotropy.direction_deg", "float", "", "deg", "Direction `θa` of the most populated orientation."),
    k("fabric.cell_volume", "hexagon, box_in, box_out or polygon", "", "-", "Cell-volume convention (docs/theory.md §8): the 2011 H-model's hexagon l1 (l2 − 2r cos α), which is not the hexagon's area, the box through the grain centres, the box around the grains, or the true area of the hexagon through the centres (hbond's variant)."),
    k("fabric.cells_per_direction", "integer >= 1", "", "-", "Cells `k` per orientation, each of weight `w/k` with its own draws (docs/theory.md §13.3, eq. (72)); with drawn strengths, `k > 1` smooths the response in θ."),
    k("numerics.scheme", "event or plain", "", "-", "`event` locates every contact event inside an increment; `plain` tests the limits at its end."),
    k("numerics.stress_tolerance", "float in (0, 1)", "", "-", "Relative tolerance on the controlled stresses."),
    k("numerics.max_events_per_step", "integer in [1, 1000]", "", "-", "Cap on the events located in one cell in one increment."),
    k("numerics.recontact", "bool", "", "-", "Let collapsed cells re-form when their contacts close (docs/theory.md §6.2)."),
    k("numerics.threads", "integer in [0, 1024]", "", "-", "Worker threads; 0 uses all cores."),
    k("numerics.max_iterations", "integer in [1, 1000]", "", "-", "Newton iterations per increment before the fallbacks."),
    k("numerics.max_step_cuts", "integer in [0, 40]", "", "-", "Halvings of an increment before the stage stops with an error."),
    k("numerics.kinematics", "euler or exponential", "", "-", "Update of the cell lengths: forward Euler (docs/theory.md §2.2, eq. (7)) or the exact exponential solution (eq. (8))."),
    k("numerics.symmetry", "auto or off", "", "-", "Use the mirror symmetry θ ↔ π − θ when it holds (half the cells computed)."),
    k("numerics.equilibrium_corrections", "integer in [0, 20]", "", "-", "Newton corrections of each cell's equilibrium at the end of an increment; 0 is the one-shot residual-corrected scheme (docs/theory.md §5.2, §10.1)."),
    k("stages", "list", "required", "-", "Loading stages, run in order; each has a `type`."),
    k("stages[].type", "isotropic, biaxial, proportional, general, cyclic or constant_p", "required", "-", "The kind of stage. Each step of a stage is three linear constraint rows `Σ a σ + Σ b ε = c` over 11, 22, 12 (docs/theory.md §12, eq. (65))."),
    k("stages[].name", "string", "stageN", "-", "Name of the stage in the outputs (N counts from 1)."),
    k("stages[].steps", "integer in [1, 100000000]", "required (not cyclic)", "-", "Number of equal increments; at most 10⁸ per stage (`hbond_core::params::MAX_STEPS_PER_STAGE`)."),
    k("stages[].pressure", "float", "required (isotropic)", "Pa", "Isotropic: `σ11 = σ22` ramped to this value, `ε12 = 0`."),
    k("stages[].lateral_stress", "float", "required (biaxial)", "Pa", "Biaxial: `σ22` held at this value (ramped from the current one), `ε12 = 0`."),
    k("stages[].axial_strain", "float in (-0.5, 0.5)", "required (biaxial, proportional, constant_p)", "-", "Axial strain added to `ε11` over the stage. Constant_p: at constant `p = (σ11 + σ22)/2`, held at its value at the start of the stage, with `ε12 = 0`."),
    k("stages[].lambda", "float", "required (proportional)", "-", "Proportional: `δε22 = λ δε11`; -1 is isochoric."),
    k("stages[].e11", "{strain: x} or {stress: x}", "{strain: 0}", "- or Pa", "General: component 11, a total strain increment over the stage or a stress target at its end (ramped); `s11` is a synonym."),
    k("stages[].e22", "{strain: x} or {stress: x}", "{strain: 0}", "- or Pa", "General: component 22, as `e11`; `s22` is a synonym."),
    k("stages[].e12", "{strain: x} or {stress: x}", "{strain: 0}", "- or Pa", "General: the tensor shear component 12, as `e11`; `s12` is a synonym."),
    k("stages[].control", "mapping", "required (cyclic)", "-", "Cyclic: the one driven component, `{e11: {amplitude: A}}` (strain) or `{s11: {amplitude: A}}` (stress). Each cycle is a triangle wave from the value at the start of the stage up to start + A, down to start − A and back to the start; `ε12 = 0`."),
    k("stages[].control.e11.amplitude", "float in (0, 0.5)", "required (cyclic, strain)", "-", "Cyclic: the amplitude `A` of `ε11`."),
    k("stages[].control.s11.amplitude", "float > 0", "required (cyclic, stress)", "Pa", "Cyclic: the amplitude `A` of `σ11`. A load the specimen cannot carry stops the stage with the steps before it kept."),
    k("stages[].lateral", "stress or isochoric", "stress", "-", "Cyclic: `stress` holds `σ22` at its value at the start of the stage (drained); `isochoric` imposes `δε22 = −δε11` (the undrained test of a dry analogue)."),
    k("stages[].cycles", "integer >= 1", "required (cyclic)", "-", "Cyclic: the number of cycles; `history.csv` numbers them in `cycle`."),
    k("stages[].steps_per_cycle", "integer >= 4, a multiple of 4", "required (cyclic)", "-", "Cyclic: the steps of one cycle, a quarter cycle being `steps_per_cycle / 4` equal steps; the stage has `cycles × steps_per_cycle` steps."),
    k("output.dir", "path", "hbond-out/<name>", "-", "Output directory (`-o DIR` overrides it)."),
    k("output.every", "integer >= 1", "", "-", "Write every n-th step to `history.csv` and `cells.csv`; the last step of each stage is always written."),
    k("output.track_orientations_deg", "list of floats", "", "deg", "Orientations whose cells go to `cells.csv`; each is the nearest discrete orientation."),
];

/// The key of the scene format at a scene path (`stages[2].steps` is the
/// key `stages[].steps`).
pub fn key(path: &str) -> Option<&'static Key> {
    let mut generic = String::new();
    let mut chars = path.chars().peekable();
    while let Some(c) = chars.next() {
        generic.push(c);
        if c == '[' {
            while chars.peek().is_some_and(|d| d.is_ascii_digit()) {
                chars.next();
            }
        }
    }
    KEYS.iter().find(|k| k.path == generic)
}

/// The resolved scene of a file that gives nothing but a stage: every default.
fn defaults() -> serde_yaml::Value {
    crate::scene::from_str("stages: [{type: isotropic, pressure: 1.0e5, steps: 1}]")
        .map(|s| s.to_plain_value())
        .unwrap_or(serde_yaml::Value::Null)
}

/// The default value at a dotted path, when it is a scalar or an empty list.
fn default_value(defaults: &serde_yaml::Value, path: &str) -> Option<String> {
    use serde_yaml::Value;
    let mut v = defaults;
    for part in path.split('.') {
        v = v.get(part)?;
    }
    Some(match v {
        Value::Bool(b) => b.to_string(),
        Value::String(s) => s.clone(),
        Value::Number(n) if n.is_f64() => {
            let x = n.as_f64()?;
            if x != 0.0 && !(1e-3..1e4).contains(&x.abs()) {
                format!("{x:e}")
            } else {
                format!("{x:?}")
            }
        }
        Value::Number(n) => n.to_string(),
        Value::Sequence(s) if s.is_empty() => "[]".into(),
        _ => return None,
    })
}

/// A default as Markdown: the value as code, a remark after it as text.
fn default_cell(key: &Key, defaults: &serde_yaml::Value) -> String {
    if let Some(v) = default_value(defaults, key.path) {
        return if key.default.is_empty() {
            format!("`{v}`")
        } else {
            format!("`{v}` {}", key.default)
        };
    }
    let d = key.default;
    if d.starts_with('(') || d.starts_with("required") {
        return d.to_string();
    }
    for sep in [" (", " when "] {
        if let Some(i) = d.find(sep) {
            return format!("`{}`{}", &d[..i], &d[i..]);
        }
    }
    format!("`{d}`")
}

/// The scene reference as Markdown, the text of `hbond schema`.
pub fn render() -> String {
    let defaults = defaults();
    let mut s = String::new();
    s.push_str(
        "Every key of a scene file (YAML, SI units, compression positive). A key\n\
         that is not listed is an error; a key left out takes its default. Any\n\
         scalar can be overridden from the command line with\n\
         `--set path=value`, such as `--set material.bond.strength.shear=8e5` or\n\
         `--set stages[1].steps=200`. `hbond validate SCENE` prints a scene\n\
         with every default filled in.\n\n",
    );
    s.push_str("| key | type | default | unit | meaning |\n");
    s.push_str("| --- | --- | --- | --- | --- |\n");
    for key in KEYS {
        s.push_str(&format!(
            "| `{}` | {} | {} | {} | {} |\n",
            key.path,
            key.ty,
            default_cell(key, &defaults),
            key.unit,
            key.meaning
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_yaml::Value;

    fn leaves(prefix: &str, v: &Value, out: &mut Vec<(String, Value)>) {
        match v {
            Value::Mapping(m) if !m.is_empty() => {
                for (k, x) in m {
                    let k = k.as_str().unwrap();
                    let p = if prefix.is_empty() {
                        k.to_string()
                    } else {
                        format!("{prefix}.{k}")
                    };
                    leaves(&p, x, out);
                }
            }
            _ => out.push((prefix.to_string(), v.clone())),
        }
    }

    fn key(path: &str) -> &'static Key {
        KEYS.iter()
            .find(|k| k.path == path)
            .unwrap_or_else(|| panic!("`{path}` is not in the scene reference"))
    }

    /// Every key of a resolved scene is documented, and its default is
    /// read from the code, not written by hand.
    #[test]
    fn every_resolved_key_is_documented_with_its_default() {
        let v = defaults();
        let mut out = Vec::new();
        leaves("", &v, &mut out);
        assert!(out.len() > 20);
        for (path, _) in out {
            if path == "stages" {
                continue;
            }
            let k = key(&path);
            assert!(
                default_value(&v, &path).is_some(),
                "`{path}` has no printable default"
            );
            assert!(
                k.default.is_empty() || k.default.starts_with('('),
                "`{path}`: write only a remark in parentheses, the value comes from the code"
            );
        }
        let text = render();
        assert!(
            text.contains("| `fabric.directions` | integer >= 2 or auto | `360` |"),
            "{text}"
        );
        assert!(text.contains(
            "| `material.bond.strength.shear` | float >= 0, null or a distribution | `6e5` |"
        ));
    }

    /// Every stage key of every stage type is documented.
    #[test]
    fn every_stage_key_is_documented() {
        let text = "stages:\n\
            - {name: a, type: isotropic, pressure: 1.0e5, steps: 1}\n\
            - {name: b, type: biaxial, lateral_stress: 1.0e5, axial_strain: 0.01, steps: 1}\n\
            - {name: c, type: proportional, lambda: -1, axial_strain: 0.01, steps: 1}\n\
            - {name: d, type: general, steps: 1, e11: {strain: 0.01}, e22: {stress: 1.0e5}, e12: {strain: 0}}\n\
            - {name: e, type: cyclic, control: {e11: {amplitude: 1.0e-3}}, lateral: isochoric, cycles: 2, steps_per_cycle: 8}\n\
            - {name: f, type: constant_p, axial_strain: 0.01, steps: 1}\n";
        let s = crate::scene::from_str(text).unwrap();
        let v = serde_yaml::to_value(&s.stages).unwrap();
        for stage in v.as_sequence().unwrap() {
            for (k, _) in stage.as_mapping().unwrap() {
                key(&format!("stages[].{}", k.as_str().unwrap()));
            }
        }
        key("stages[].type");
        key("stages[].control.e11.amplitude");
        key("stages[].control.s11.amplitude");
    }

    /// The stage types listed are the types the parser accepts, and the
    /// lateral conditions of a cyclic stage too.
    #[test]
    fn documented_stage_types_are_the_accepted_ones() {
        for (path, text) in [
            ("stages[].type", "stages: [{type: zzz, steps: 1}]"),
            (
                "stages[].lateral",
                "stages: [{type: cyclic, control: {e11: {amplitude: 1e-3}}, lateral: zzz, cycles: 1, steps_per_cycle: 4}]",
            ),
        ] {
            let documented: Vec<String> = key(path)
                .ty
                .replace(" or ", ", ")
                .split(", ")
                .map(|v| format!("`{v}`"))
                .collect();
            let e = crate::scene::from_str(text).unwrap_err();
            let valid = e.message.split("(valid: ").nth(1).unwrap_or_default();
            let valid = valid.split(')').next().unwrap_or_default();
            let accepted: Vec<String> = valid.split(", ").map(str::to_string).collect();
            assert_eq!(documented, accepted, "`{path}`: {e}");
        }
    }

    /// The values listed for a key with a closed set of values are exactly
    /// the values the parser accepts.
    #[test]
    fn documented_choices_are_the_accepted_values() {
        let base = "stages: [{type: isotropic, pressure: 1.0e5, steps: 1}]";
        for path in [
            "fabric.cell_volume",
            "numerics.scheme",
            "numerics.kinematics",
            "numerics.symmetry",
            "material.bond.correlation",
            "material.bond.envelope",
        ] {
            let documented: Vec<String> = key(path)
                .ty
                .replace(" or ", ", ")
                .split(", ")
                .map(|v| format!("`{v}`"))
                .collect();
            let e = crate::scene::from_str_with(base, &[(path.into(), "zzz".into())]).unwrap_err();
            let valid = e.message.split("(valid: ").nth(1).unwrap_or_default();
            let valid = valid.split(')').next().unwrap_or_default();
            let accepted: Vec<String> = valid.split(", ").map(str::to_string).collect();
            assert_eq!(documented, accepted, "`{path}`: {e}");
        }
    }

    /// The default of `fabric.error` in the reference is the code's.
    #[test]
    fn the_default_target_of_auto_is_documented() {
        let d = crate::directions::DEFAULT_ERROR;
        assert!(render().contains(&format!("| `fabric.error` | float in (0, 1) | `{d}` (with")));
        let s = crate::scene::from_str(
            "fabric: {directions: auto}\nstages: [{type: isotropic, pressure: 1e5, steps: 1}]",
        )
        .unwrap();
        assert_eq!(s.directions_auto.unwrap().target(), d);
        // The rule as the reference states it is the code's.
        use crate::directions::{MARGIN, MULTIPLE, PILOT_DIRECTIONS};
        let rule = format!(
            "`N = {PILOT_DIRECTIONS} ({MARGIN} e / error)^r`, `r = 1` (`r = 2` with drawn bonds), \
             rounded up to a multiple of {MULTIPLE}, at least {PILOT_DIRECTIONS}"
        );
        assert!(render().contains(&rule), "{rule}");
    }

    #[test]
    fn documented_paths_are_unique() {
        for (i, a) in KEYS.iter().enumerate() {
            assert!(
                KEYS[i + 1..].iter().all(|b| b.path != a.path),
                "{} twice",
                a.path
            );
        }
    }
}
