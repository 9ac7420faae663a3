//! Checkpoints: `hbond run --checkpoint-every N` killed with SIGKILL (or
//! stopped with Ctrl-C) after a checkpoint, then `hbond resume DIR`, leaves
//! the files of a run never stopped, byte for byte, but for `wall_time_s`.

use crate::util::{text, Sandbox};
use std::path::Path;
use std::process::{Child, Stdio};
use std::time::{Duration, Instant};

/// Long enough (about 2 s) to be killed after its first checkpoint, with
/// failures, collapses and tracked cells after it.
const SCENE: &str = "name: resumed\n\
    fabric: {directions: 360}\n\
    output: {every: 3, track_orientations_deg: [45, 53, 90]}\n\
    stages:\n  - {name: consolidation, type: isotropic, pressure: 1.0e5, steps: 50}\n\
    \x20 - {name: shear, type: biaxial, lateral_stress: 1.0e5, axial_strain: 0.1, steps: 30000}\n";

/// Every file of the run in `a` equals that in `b`; `summary.json` but for
/// its `wall_time_s` and its output directory.
fn assert_same_run(a: &Path, b: &Path) {
    for f in ["history.csv", "failures.csv", "cells.csv"] {
        let (x, y) = (
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
        );
        assert!(
            x == y,
            "{f} differs ({} against {} bytes)",
            x.len(),
            y.len()
        );
    }
    let strip = |p: &Path| -> serde_json::Value {
        let mut v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(p.join("summary.json")).unwrap())
                .unwrap();
        let o = v.as_object_mut().unwrap();
        assert!(o.remove("wall_time_s").unwrap().as_f64().unwrap() > 0.0);
        o["scene"]["output"].as_object_mut().unwrap().remove("dir");
        v
    };
    assert_eq!(strip(a), strip(b));
    assert!(
        !a.join("checkpoint.bin").exists(),
        "a completed run removes its checkpoint"
    );
}

/// Wait for the first checkpoint of `child`, writing in `dir`, and a few
/// rows more (so that the resume has rows past the checkpoint to cut).
fn after_first_checkpoint(child: &mut Child, dir: &Path) {
    let t = Instant::now();
    let cp = dir.join("checkpoint.bin");
    while !cp.exists() {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before its first checkpoint"
        );
        assert!(
            t.elapsed() < Duration::from_secs(60),
            "no checkpoint after 60 s"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
    std::thread::sleep(Duration::from_millis(30));
    assert!(
        child.try_wait().unwrap().is_none(),
        "the run ended before it could be stopped"
    );
}

#[test]
fn sigkill_after_a_checkpoint_then_resume_gives_the_same_files() {
    let tmp = Sandbox::new();
    tmp.write("s.yaml", SCENE);
    tmp.ok(&["run", "s.yaml", "-o", "whole", "--quiet"]);
    let mut child = tmp
        .cmd(&[
            "run",
            "s.yaml",
            "-o",
            "part",
            "--quiet",
            "--checkpoint-every",
            "500",
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let part = tmp.path().join("part");
    after_first_checkpoint(&mut child, &part);
    child.kill().unwrap(); // SIGKILL on Unix
    assert!(!child.wait().unwrap().success());
    assert!(!part.join("summary.json").exists());
    // Copies to spoil: a changed scene and a garbled checkpoint are refused,
    // and leave the files as they were.
    for name in ["edited", "garbled"] {
        let dir = tmp.path().join(name);
        std::fs::create_dir(&dir).unwrap();
        for e in std::fs::read_dir(&part).unwrap() {
            let e = e.unwrap();
            std::fs::copy(e.path(), dir.join(e.file_name())).unwrap();
        }
    }
    let scene = tmp
        .read("edited/scene.yaml")
        .replace("every: 3", "every: 4");
    tmp.write("edited/scene.yaml", &scene);
    let mut cp = std::fs::read(tmp.path().join("garbled/checkpoint.bin")).unwrap();
    let mid = cp.len() / 2;
    cp[mid] ^= 0x10;
    std::fs::write(tmp.path().join("garbled/checkpoint.bin"), cp).unwrap();
    for (name, why) in [
        (
            "edited",
            "scene.yaml differs from the scene the checkpoint was taken with",
        ),
        (
            "garbled",
            "checkpoint.bin: corrupted hbond snapshot: checksum mismatch",
        ),
    ] {
        let before = std::fs::read(tmp.path().join(name).join("history.csv")).unwrap();
        let e = tmp.run(&["resume", name]);
        assert_eq!(e.status.code(), Some(2), "{name}");
        assert!(text(&e.stderr).contains(why), "{name}: {}", text(&e.stderr));
        let after = std::fs::read(tmp.path().join(name).join("history.csv")).unwrap();
        assert!(
            before == after,
            "{name}: a refused resume touched history.csv"
        );
    }
    let out = tmp.ok(&["resume", "part"]);
    assert!(
        text(&out.stdout).contains("completed"),
        "{}",
        text(&out.stdout)
    );
    assert_same_run(&part, &tmp.path().join("whole"));
    // Nothing is left to resume.
    let again = tmp.run(&["resume", "part"]);
    assert_eq!(again.status.code(), Some(2));
    assert!(
        text(&again.stderr).contains("no checkpoint.bin"),
        "{}",
        text(&again.stderr)
    );
}

/// Ctrl-C saves a checkpoint at the step it stops after: the resume goes
/// on from there, and the extra last row the interruption wrote is cut.
#[test]
fn ctrl_c_saves_a_checkpoint_and_resume_continues() {
    let tmp = Sandbox::new();
    tmp.write("s.yaml", SCENE);
    tmp.ok(&["run", "s.yaml", "-o", "whole", "--quiet"]);
    let mut child = tmp
        .cmd(&["run", "s.yaml", "-o", "part", "--checkpoint-every", "20000"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let part = tmp.path().join("part");
    let history = part.join("history.csv");
    let t = Instant::now();
    while std::fs::read_to_string(&history).map_or(0, |s| s.lines().count()) < 200 {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended too soon"
        );
        assert!(t.elapsed() < Duration::from_secs(60));
        std::thread::sleep(Duration::from_millis(2));
    }
    let pid = child.id().to_string();
    assert!(std::process::Command::new("kill")
        .args(["-INT", &pid])
        .status()
        .unwrap()
        .success());
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(130), "{}", text(&out.stderr));
    assert!(
        text(&out.stderr).contains("hbond resume"),
        "{}",
        text(&out.stderr)
    );
    assert!(part.join("checkpoint.bin").exists());
    tmp.ok(&["resume", "part", "--quiet"]);
    assert_same_run(&part, &tmp.path().join("whole"));
}

/// A resume refuses a directory without a run, and a run that ended (it
/// removed its checkpoint), with status 2 and the reason.
#[test]
fn resume_refuses_a_run_without_checkpoint() {
    let tmp = Sandbox::new();
    tmp.write("s.yaml", &SCENE.replace("steps: 30000", "steps: 300"));
    let nothing = tmp.run(&["resume", "missing"]);
    assert_eq!(nothing.status.code(), Some(2));
    assert!(
        text(&nothing.stderr).contains("scene.yaml"),
        "{}",
        text(&nothing.stderr)
    );
    tmp.ok(&[
        "run",
        "s.yaml",
        "-o",
        "r",
        "--quiet",
        "--checkpoint-every",
        "100",
    ]);
    assert!(!tmp.path().join("r/checkpoint.bin").exists());
    let e = tmp.run(&["resume", "r"]);
    assert_eq!(e.status.code(), Some(2));
    assert!(
        text(&e.stderr).contains("no checkpoint.bin"),
        "{}",
        text(&e.stderr)
    );
}

/// FNV-1a, 64 bits: the checksum of the snapshot frame.
fn fnv1a(parts: &[&[u8]]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for p in parts {
        for b in *p {
            h ^= u64::from(*b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    h
}

/// A checkpoint of a build before `fabric.directions: auto`, which had no
/// `choice` at the end of its state, still resumes, to the files of a run
/// never stopped. It is made from a fresh one of a run with a count: its
/// last payload byte (the `None` of the choice) cut, the frame's length and
/// checksum (header: magic 8, kind 1, version 2, length 8, checksum 8
/// bytes) made again.
#[test]
fn a_checkpoint_without_the_directions_choice_resumes() {
    let tmp = Sandbox::new();
    tmp.write("s.yaml", SCENE);
    tmp.ok(&["run", "s.yaml", "-o", "whole", "--quiet"]);
    let mut child = tmp
        .cmd(&[
            "run",
            "s.yaml",
            "-o",
            "old",
            "--quiet",
            "--checkpoint-every",
            "500",
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let old = tmp.path().join("old");
    after_first_checkpoint(&mut child, &old);
    child.kill().unwrap(); // SIGKILL on Unix
    assert!(!child.wait().unwrap().success());
    let path = old.join("checkpoint.bin");
    let mut cp = std::fs::read(&path).unwrap();
    assert_eq!(
        cp.last(),
        Some(&0),
        "a run with a count ends with no choice"
    );
    cp.pop();
    let len = (cp.len() - 27) as u64;
    cp[11..19].copy_from_slice(&len.to_le_bytes());
    let sum = fnv1a(&[&cp[..19], &cp[27..]]);
    cp[19..27].copy_from_slice(&sum.to_le_bytes());
    std::fs::write(&path, &cp).unwrap();
    let out = tmp.ok(&["resume", "old"]);
    assert!(
        text(&out.stdout).contains("completed"),
        "{}",
        text(&out.stdout)
    );
    assert_same_run(&old, &tmp.path().join("whole"));
    assert!(!tmp.read("old/summary.json").contains("directions_choice"));
}

/// A run of `fabric.directions: auto` killed after a checkpoint resumes
/// with its choice: the files of a run never stopped, and `summary.json`'s
/// `directions_choice` that of that run but for the pilot's wall time.
#[test]
fn an_auto_run_resumes_with_its_choice() {
    let tmp = Sandbox::new();
    let scene = SCENE.replace("{directions: 360}", "{directions: auto, error: 0.02}");
    tmp.write("s.yaml", &scene);
    tmp.ok(&["run", "s.yaml", "-o", "whole", "--quiet"]);
    let mut child = tmp
        .cmd(&[
            "run",
            "s.yaml",
            "-o",
            "part",
            "--quiet",
            "--checkpoint-every",
            "500",
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let part = tmp.path().join("part");
    after_first_checkpoint(&mut child, &part);
    child.kill().unwrap(); // SIGKILL on Unix
    assert!(!child.wait().unwrap().success());
    tmp.ok(&["resume", "part", "--quiet"]);
    let choice = |d: &str| -> serde_json::Value {
        let v: serde_json::Value =
            serde_json::from_str(&tmp.read(&format!("{d}/summary.json"))).unwrap();
        let mut c = v["directions_choice"].clone();
        assert!(c["directions"].as_u64().unwrap() > 90, "{c}");
        c.as_object_mut().unwrap().remove("pilot_wall_time_s");
        c
    };
    assert_eq!(choice("part"), choice("whole"));
    for f in ["history.csv", "failures.csv", "cells.csv"] {
        assert!(
            tmp.read(&format!("part/{f}")) == tmp.read(&format!("whole/{f}")),
            "{f} differs"
        );
    }
}
