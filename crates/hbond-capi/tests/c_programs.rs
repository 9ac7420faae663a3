//! The C programs of `tests/c/`, compiled with the system C compiler and
//! linked to `libhbond_capi.a`: the biaxial path against `hbond_core::Points`
//! bit for bit (plain and under AddressSanitizer), and the misuse cases.

use crate::util::{check, compile_c, scratch, Link};
use hbond_core::driver::{Driver, Recorder};
use hbond_core::params::Stage;
use hbond_core::{FailureKind, Model, Points};
use std::path::Path;
use std::process::Command;

// The path of tests/c/biaxial.c: these constants must equal its own.
const N: usize = 4;
const STEPS: usize = 100;
const D: f64 = 1.0e-4;
const P: f64 = 1.0e5;
const TOL: f64 = 1.0e-9;
const MAX_IT: usize = 25;
const YAML: &str = "fabric: {directions: 60}\nnumerics: {threads: 1}\n";
const FACTORS: [f64; N] = [1.0, 0.9, 1.1, 0.8];
const SHEAR: [f64; N] = [0.0, 0.0, 0.2, -0.1];
const JUMP: [f64; 3] = [0.6, -0.15, 0.05];

/// One step at constant lateral stress, as `step()` of biaxial.c: Newton
/// on each point's Δε22 with the consistent tangent, then commit. The
/// last tangents.
fn step(pts: &mut Points, de22: &mut [f64; N]) -> Vec<[[f64; 3]; 3]> {
    let mut de: Vec<[f64; 3]> = (0..N).map(|i| [D, de22[i], SHEAR[i] * D]).collect();
    let mut last = Vec::new();
    for _ in 0..MAX_IT {
        let r = pts
            .integrate(&de, true)
            .expect("a step of the biaxial path");
        let (stress, tangent) = (r.stress.to_vec(), r.tangent.expect("asked for").to_vec());
        let mut done = true;
        for i in 0..N {
            let res = stress[i][1] - P;
            if res.abs() > TOL * P {
                done = false;
                de[i][1] -= res / tangent[i][1][1];
            }
        }
        last = tangent;
        if done {
            break;
        }
    }
    for i in 0..N {
        de22[i] = de[i][1];
    }
    assert!(pts.update(), "a trial to commit");
    last
}

/// The last increment, cut on a point failure as `jump()` of biaxial.c.
/// The failed attempts.
fn jump(pts: &mut Points) -> usize {
    let (mut rest, mut scale, mut failures) = (1.0f64, 1.0f64, 0);
    while rest > 1e-12 {
        let part = if scale < rest { scale } else { rest };
        let de = vec![[part * JUMP[0], part * JUMP[1], part * JUMP[2]]; N];
        match pts.integrate(&de, false) {
            Err(f) => {
                assert_eq!(f.kind, FailureKind::IncrementTooLarge);
                pts.revert();
                scale = part * f.step_factor;
                failures += 1;
                assert!(failures <= 20);
            }
            Ok(_) => {
                assert!(pts.update());
                rest -= part;
            }
        }
    }
    failures
}

/// The reference of biaxial.c: the path on `hbond_core::Points`, built as
/// the C interface documents (the sections of `YAML`, an isotropic
/// consolidation of 100 steps, `Points::from_model`), as raw doubles.
fn reference() -> Vec<f64> {
    let s = hbond_io::scene::sections_from_str(YAML).expect("the path's YAML");
    let mut m = Model::new(s.material, s.fabric, s.numerics).expect("a model");
    let stage = Stage::Isotropic {
        name: Some("consolidation".into()),
        steps: hbond_capi::HBOND_CONSOLIDATION_STEPS,
        pressure: P,
    };
    Driver::new(&mut m)
        .run_stage(0, &stage, &mut Recorder::default())
        .expect("the consolidation");
    let mut pts = Points::from_model(&m, N).expect("points");
    pts.set_strength_factors(&FACTORS).expect("factors");
    let mut out = Vec::new();
    let mut de22 = [-0.3 * D; N];
    for _ in 0..STEPS {
        let tangent = step(&mut pts, &mut de22);
        out.extend((0..N).flat_map(|i| pts.stress(i)));
        out.extend(tangent.iter().flatten().flatten());
    }
    for i in 0..N {
        assert!(pts.bond_failure_ratio(i) > 0.0, "bonds break on the path");
    }
    out.push(jump(&mut pts) as f64);
    out.extend((0..N).flat_map(|i| pts.stress(i)));
    out.extend((0..N).flat_map(|i| pts.strain(i)));
    out.extend((0..N).map(|i| pts.bond_failure_ratio(i)));
    out
}

fn write_reference(path: &Path) -> usize {
    let values = reference();
    let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
    std::fs::write(path, bytes).expect("write the reference");
    values.len()
}

/// biaxial.c, compiled with `flags`, runs the path through the C interface
/// and finds every stress, tangent, strain and failure ratio of Rust's
/// `Points` bit for bit, the saved-and-loaded handle equal to the original,
/// and the point failure of the last increment reported and cut.
fn biaxial(name: &str, flags: &[&str], env: &[(&str, &str)]) {
    let dir = scratch(name);
    let reference = dir.join("reference.f64");
    let values = write_reference(&reference);
    assert_eq!(values, STEPS * N * 12 + 1 + N * 7);
    let exe = compile_c("biaxial", &dir, flags, Link::Static);
    let out = Command::new(&exe)
        .arg(&reference)
        .envs(env.iter().copied())
        .output()
        .expect("run biaxial");
    check(&format!("{}", exe.display()), &out);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains(&format!("{values} values equal bit for bit")),
        "{stdout}"
    );
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn biaxial_matches_rust_bit_for_bit() {
    biaxial("biaxial", &[], &[]);
}

/// The same program under AddressSanitizer (the C side instrumented, every
/// allocation of the Rust side through ASan's malloc), with leak detection
/// on and no suppressions: it exits cleanly, without a report. It runs
/// with `numerics.threads: 0` (a pool of every core), so the worker
/// threads are checked too, and the results equal the single-threaded
/// reference bit for bit.
#[test]
fn biaxial_is_clean_under_address_sanitizer() {
    biaxial(
        "biaxial-asan",
        &[
            "-fsanitize=address",
            "-fno-omit-frame-pointer",
            "-DTHREADS=0",
        ],
        &[(
            "ASAN_OPTIONS",
            "detect_leaks=1:abort_on_error=0:exitcode=23",
        )],
    );
}

/// misuse.c, compiled with `flags`: every misuse case gets its documented
/// status and a message naming the function and the argument (the program
/// checks each; here, that it ran them all and exited cleanly).
fn misuse(name: &str, flags: &[&str], env: &[(&str, &str)], link: Link) -> String {
    let dir = scratch(name);
    let exe = compile_c("misuse", &dir, flags, link);
    let out = Command::new(&exe)
        .envs(env.iter().copied())
        .output()
        .expect("run misuse");
    check(&format!("{}", exe.display()), &out);
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    let cases = stdout.lines().filter(|l| l.contains(" | ")).count();
    assert!(
        stdout.contains(&format!("misuse: {cases} cases hold")) && cases >= 60,
        "{stdout}"
    );
    // Every error line names the function it came from.
    for line in stdout.lines().filter(|l| l.contains(" | HBOND_ERR")) {
        assert!(
            line.contains(" | hbond_"),
            "a message without its function: {line}"
        );
    }
    stdout
}

#[test]
fn misuse_gets_documented_statuses() {
    let out = misuse("misuse", &[], &[], Link::Static);
    if let Ok(path) = std::env::var("HBOND_MISUSE_REPORT") {
        std::fs::write(path, out).expect("write the misuse report");
    }
}

/// The misuse cases under AddressSanitizer: double frees, foreign and
/// freed pointers are refused without being touched.
#[test]
fn misuse_is_clean_under_address_sanitizer() {
    misuse(
        "misuse-asan",
        &["-fsanitize=address", "-fno-omit-frame-pointer"],
        &[(
            "ASAN_OPTIONS",
            "detect_leaks=1:abort_on_error=0:exitcode=23",
        )],
        Link::Static,
    );
}

/// The same cases linked to the shared library, `-lhbond_capi`.
#[test]
fn misuse_links_to_the_shared_library() {
    misuse("misuse-shared", &[], &[], Link::Shared);
}
