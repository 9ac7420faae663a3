//! Regression tests of what a new user meets first: defaults of keys left
//! out, the comments on defaults, a run directory that is not forced, the
//! README's list of commands and figures, overflowing numbers named.

use hbond_io::scene;
use serde_yaml::{Mapping, Value};

const STAGES: &str = "stages:\n  - {type: isotropic, pressure: 1.0e5, steps: 10}\n";

/// The scalar (and list) leaves under `v`, by their path of keys.
fn leaves(v: &Value, path: &mut Vec<String>, out: &mut Vec<(Vec<String>, Value)>) {
    match v {
        Value::Mapping(m) => {
            for (k, child) in m {
                path.push(k.as_str().expect("a string key").to_string());
                leaves(child, path, out);
                path.pop();
            }
        }
        leaf => out.push((path.clone(), leaf.clone())),
    }
}

/// A mapping holding only `leaf` at `path`, every sibling at every level
/// left out.
fn only(path: &[String], leaf: &Value) -> Value {
    path.iter().rev().fold(leaf.clone(), |inner, k| {
        let mut m = Mapping::new();
        m.insert(Value::String(k.clone()), inner);
        Value::Mapping(m)
    })
}

/// `v` without the key at `path`.
fn without(v: &Value, path: &[String]) -> Value {
    let mut v = v.clone();
    let mut at = &mut v;
    for k in &path[..path.len() - 1] {
        at = at.get_mut(k.as_str()).expect("the path exists");
    }
    at.as_mapping_mut()
        .expect("a mapping")
        .remove(path[path.len() - 1].as_str());
    v
}

/// Item 5: a key left out, at any level of `material`, `fabric`,
/// `numerics` and `output`, takes its default, as the README says: a
/// mapping holding one leaf alone (`material: {particle_stiffness: {normal:
/// 2e8}}`) and the full scene without any one key both resolve to the
/// scene of every default. Every mapping of the format is covered, present
/// and future.
#[test]
fn every_key_left_out_at_any_level_takes_its_default() {
    let base = scene::from_str(STAGES).expect("the stages alone are a scene");
    let full = base.to_plain_value();
    let stages = full.get("stages").expect("stages").clone();
    let mut all = Vec::new();
    for section in ["material", "fabric", "numerics", "output"] {
        let mut path = vec![section.to_string()];
        leaves(full.get(section).expect("a section"), &mut path, &mut all);
    }
    assert!(all.len() > 30, "{} leaves", all.len());
    let mut failures = Vec::new();
    for (path, leaf) in &all {
        let mut v = only(path, leaf);
        v.as_mapping_mut()
            .unwrap()
            .insert(Value::String("stages".into()), stages.clone());
        match scene::from_value(v) {
            Ok(s) if s == base => {}
            Ok(_) => failures.push(format!("{} alone: another scene", path.join("."))),
            Err(e) => failures.push(format!("{} alone: {e}", path.join("."))),
        }
        for cut in 1..=path.len() {
            match scene::from_value(without(&full, &path[..cut])) {
                Ok(s) if s == base => {}
                Ok(_) => failures.push(format!("without {}: another scene", path[..cut].join("."))),
                Err(e) => failures.push(format!("without {}: {e}", path[..cut].join("."))),
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Item 5, the issue's own cases: one stiffness given, the other takes its
/// default, in a scene and in the sections of a material point (the C
/// interface's YAML).
#[test]
fn one_stiffness_given_keeps_the_other_default() {
    let s = scene::from_str(&format!(
        "material:\n  particle_stiffness: {{normal: 3.0e8}}\n  bond: {{stiffness: {{tangential: 1.0e8}}}}\n{STAGES}"
    ))
    .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.material.particle_stiffness.normal, 3.0e8);
    assert_eq!(s.material.particle_stiffness.tangential, 2.4e8);
    let bond = s.material.bond.expect("bonded");
    assert_eq!(bond.stiffness.normal, 2.0e8);
    assert_eq!(bond.stiffness.tangential, 1.0e8);
    let sec = scene::sections_from_str("material: {particle_stiffness: {tangential: 3.0e8}}")
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(sec.material.particle_stiffness.normal, 2.0e8);
    assert_eq!(sec.material.particle_stiffness.tangential, 3.0e8);
}

/// Item 6: the comments of the built-in scenes and the docs that describe a
/// default say what the code does. Leaving `bond` out of the bonded scene
/// keeps the bond (the default), so its comment must not offer omitting it
/// for an unbonded specimen; `null` is the way.
#[test]
fn the_comments_on_defaults_hold() {
    let text = scene::builtin("paper-biaxial-bonded").expect("a built-in scene");
    let line = text
        .lines()
        .find(|l| l.trim_start().starts_with("bond:"))
        .expect("a bond line");
    let comment = line.split_once('#').map_or("", |c| c.1);
    assert!(comment.contains("null"), "{line}");
    assert!(!comment.contains("omit"), "{line}");
    // The claim the comment makes: without `bond`, the default bond.
    let without: String = {
        let mut skip = false;
        let mut out = String::new();
        for l in text.lines() {
            if l.trim_start().starts_with("bond:") {
                skip = true;
                continue;
            }
            if skip && l.starts_with("    ") {
                continue;
            }
            skip = false;
            out.push_str(l);
            out.push('\n');
        }
        out
    };
    let s = scene::from_str(&without).unwrap_or_else(|e| panic!("{e}\n{without}"));
    assert_eq!(s.material.bond, Some(hbond_core::params::Bond::default()));
    // docs/theory.md §8: the row of the cell-volume table marked as the
    // default has the default opening angle, and its volumes are those of
    // the code (eqs. (45)–(48), the initial cell, r = 1).
    let theory =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/theory.md"))
            .expect("docs/theory.md");
    let row = theory
        .lines()
        .find(|l| l.starts_with("| ") && l.contains("(default") && l.contains("°"))
        .expect("the default row of the cell-volume table");
    let cells: Vec<&str> = row.trim_matches('|').split('|').map(str::trim).collect();
    let alpha: f64 = cells[0].split('°').next().unwrap().parse().unwrap();
    let f = hbond_core::params::Fabric::default();
    assert_eq!(alpha, f.opening_angle_deg, "{row}");
    use hbond_core::fabric::cell_volume;
    use hbond_core::params::CellVolume::*;
    let a = alpha.to_radians();
    let (l1, l2) = (2.0 + 4.0 * a.cos(), 4.0 * a.sin());
    for (k, kind) in [Hexagon, Polygon, BoxIn, BoxOut].into_iter().enumerate() {
        let shown: f64 = cells[1 + k]
            .split_whitespace()
            .next()
            .unwrap()
            .parse()
            .unwrap();
        let v = cell_volume(kind, l1, l2, a, 1.0);
        assert!(
            (shown - v).abs() <= 0.005 + 1e-12,
            "{row}: {kind:?} is {v:.3}"
        );
    }
    // A strength left out is the default one, not infinite (§4.1).
    assert!(!theory.contains("A strength left out is\ninfinite"));
}

/// Item 10: the rule of a run's directory that `Result.save` shares with
/// `hbond run`: another run's files and figures refuse, named, and forcing
/// removes them and nothing else.
#[test]
fn a_run_directory_refuses_unless_forced() {
    use hbond_io::dir;
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    dir::prepare(d, false, "force=True").expect("an empty directory");
    std::fs::write(d.join("notes.txt"), "mine").unwrap();
    dir::prepare(d, false, "force=True").expect("no run's files");
    for f in ["history.csv", "summary.json", "cell_45deg.svg", "probe.csv"] {
        std::fs::write(d.join(f), "x").unwrap();
    }
    let e = dir::prepare(d, false, "force=True")
        .unwrap_err()
        .to_string();
    for part in [
        "history.csv",
        "summary.json",
        "cell_45deg.svg",
        "probe.csv",
        "force=True",
    ] {
        assert!(e.contains(part), "{e}");
    }
    assert!(d.join("history.csv").exists());
    dir::prepare(d, true, "force=True").unwrap();
    assert_eq!(dir::run_files(d), Vec::<String>::new());
    assert!(d.join("notes.txt").exists());
}

/// A file of the repository, as text.
fn repo_file(rel: &str) -> String {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel);
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// Item 14: the README keeps up with the code: its command table has every
/// subcommand of `hbond` (the variants of `enum Command`), its figure
/// tables every figure that `hbond plot` and `hbond probe --plot` write,
/// it says what `./scripts/paper` builds, and `Cargo.toml` states no
/// made-up repository.
#[test]
fn the_readme_lists_every_command_and_figure() {
    let readme = repo_file("README.md");
    let main = repo_file("crates/hbond-cli/src/main.rs");
    let body = main
        .split_once("enum Command {")
        .expect("enum Command in main.rs")
        .1;
    let body = &body[..body.find("\n}").expect("the end of enum Command")];
    let commands: Vec<String> = body
        .lines()
        .filter(|l| l.starts_with("    ") && !l.starts_with("     "))
        .filter_map(|l| {
            let name: String = l
                .trim()
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric())
                .collect();
            (name.chars().next().is_some_and(|c| c.is_ascii_uppercase())).then_some(name)
        })
        .map(|n| n.to_lowercase())
        .collect();
    assert!(commands.len() >= 9, "{commands:?}");
    for c in &commands {
        assert!(
            readme.contains(&format!("| `hbond {c}")),
            "the README's command table lacks `hbond {c}`"
        );
    }
    for f in hbond_io::dir::FIGURES.iter().chain(&["cell_<θ>deg.svg"]) {
        assert!(
            readme.contains(&format!("| `{f}` |")),
            "the README's figure tables lack `{f}`"
        );
    }
    let build = repo_file("scripts/paper")
        .lines()
        .find(|l| l.starts_with("cargo build"))
        .expect("scripts/paper builds")
        .to_string();
    let flat = readme.split_whitespace().collect::<Vec<_>>().join(" ");
    assert!(
        flat.contains(&format!("`{build}`")),
        "the README does not say that ./scripts/paper runs `{build}`"
    );
    assert!(!repo_file("Cargo.toml").contains("example.invalid"));
}

/// Item 15: a number too large for a double is an overflow, not a unit
/// mistake; `inf` (not YAML) suggests `.inf`; in a file and with `--set`.
#[test]
fn overflow_and_inf_are_named() {
    let e = scene::from_str(&format!(
        "material: {{bond: {{strength: {{shear: 1e400}}}}}}\n{STAGES}"
    ))
    .unwrap_err()
    .to_string();
    assert!(e.contains("material.bond.strength.shear"), "{e}");
    assert!(e.contains("`1e400` overflows") && e.contains(".inf"), "{e}");
    assert!(!e.contains("100 kPa"), "{e}");
    for (v, want) in [
        ("inf", ".inf"),
        ("-Infinity", ".inf"),
        ("1e400", "overflows"),
    ] {
        let e = scene::from_str_with(STAGES, &[("material.bond.strength.shear".into(), v.into())])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains(want) && e.contains(&format!("`{v}`")),
            "{v}: {e}"
        );
        assert!(e.contains("--set material.bond.strength.shear"), "{v}: {e}");
    }
}
