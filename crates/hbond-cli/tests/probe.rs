//! `hbond probe`: the response of a state to probes in every direction,
//! with bad input named by its flag.

use crate::util::{header, rows, text, Sandbox};

#[test]
fn probe_writes_one_row_per_direction_and_names_bad_flags() {
    let s = Sandbox::new();
    let out = s.ok(&[
        "probe",
        "paper-biaxial-bonded",
        "--after",
        "consolidation",
        "--directions",
        "12",
        "--set",
        "fabric.directions=36",
        "-o",
        "out",
    ]);
    assert!(
        text(&out.stdout).contains("w2 <= 0 in: none"),
        "an elastic state"
    );
    let csv = s.read("out/probe.csv");
    assert_eq!(
        header(&csv),
        "angle_deg,de11,de22,de12,ds11,ds22,ds12,w2,ok,status,failures,incremental"
    );
    assert_eq!(rows(&csv).len(), 12);
    let bad = s.run(&[
        "probe",
        "paper-biaxial-bonded",
        "--after",
        "sheer",
        "-o",
        "x",
    ]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(text(&bad.stderr).contains("`--after`: `sheer` names no stage"));
    let bad = s.run(&[
        "probe",
        "paper-biaxial-bonded",
        "--after",
        "shear",
        "--size",
        "-1e-5",
        "-o",
        "x",
    ]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(text(&bad.stderr).contains("`--size`"));
}
