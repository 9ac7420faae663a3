//! Golden outputs: the sha256 of every file `hbond run` writes for each
//! built-in scene at 90 directions. A refactor must keep them; a change that
//! moves results on purpose regenerates them with `HBOND_UPDATE_GOLDEN=1`
//! and says so in its commit.
//!
//! `summary.json` is hashed with its `wall_time_s` removed.

use crate::util::Sandbox;
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

const SCENES: [&str; 4] = [
    "paper-biaxial-bonded",
    "paper-biaxial-unbonded",
    "proportional",
    "general",
];
const FILES: [&str; 5] = [
    "history.csv",
    "failures.csv",
    "cells.csv",
    "summary.json",
    "scene.yaml",
];

/// `tests/golden/sha256.txt` at the top of the workspace.
fn golden_file() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/golden/sha256.txt")
}

fn digest(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// The file's bytes, with the wall time taken out of `summary.json`.
fn stable_bytes(path: &Path) -> Vec<u8> {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    if path.file_name().is_some_and(|n| n == "summary.json") {
        // By its text: parsing floats and writing them again would depend on
        // serde_json's features.
        let text = String::from_utf8(bytes).unwrap();
        let kept: Vec<&str> = text
            .lines()
            .filter(|l| !l.trim_start().starts_with("\"wall_time_s\":"))
            .collect();
        assert!(kept.len() < text.lines().count(), "no wall_time_s line");
        return kept.join("\n").into_bytes();
    }
    bytes
}

#[test]
fn built_in_scenes_write_the_golden_bytes() {
    let tmp = Sandbox::new();
    let mut got = BTreeMap::new();
    for scene in SCENES {
        let yaml = tmp.ok(&["example", scene]).stdout;
        let file = tmp.path().join(format!("{scene}.yaml"));
        std::fs::write(&file, yaml).unwrap();
        let out = format!("out-{scene}");
        tmp.ok(&[
            "run",
            file.to_str().unwrap(),
            "--quiet",
            "-o",
            &out,
            "--set",
            "fabric.directions=90",
        ]);
        for f in FILES {
            let bytes = stable_bytes(&tmp.path().join(&out).join(f));
            got.insert(format!("{scene}/{f}"), digest(&bytes));
        }
    }
    let text: String = got.iter().map(|(k, v)| format!("{v}  {k}\n")).collect();
    if std::env::var_os("HBOND_UPDATE_GOLDEN").is_some() {
        std::fs::write(golden_file(), &text).unwrap();
        return;
    }
    let want = std::fs::read_to_string(golden_file()).expect("tests/golden/sha256.txt");
    let want: BTreeMap<String, String> = want
        .lines()
        .filter_map(|l| l.split_once("  "))
        .map(|(h, k)| (k.to_string(), h.to_string()))
        .collect();
    let changed: Vec<&String> = got.keys().filter(|k| want.get(*k) != got.get(*k)).collect();
    assert!(
        changed.is_empty() && want.len() == got.len(),
        "outputs differ from tests/golden/sha256.txt: {changed:?} \
         (a deliberate change regenerates it with HBOND_UPDATE_GOLDEN=1)"
    );
}
