//! The figures of the loading paths: `hbond plot` of a cyclic run draws its
//! loops by cycle, and `hbond probe --plot` the response envelope and the
//! second-order work by direction (docs/theory.md §12).

use crate::util::Sandbox;

/// A small drained cyclic test: 36 directions, 2 cycles of 5e-3 (above
/// the first bond failures).
const CYCLIC: &str = "\
name: small-cyclic
fabric: {directions: 36}
stages:
  - {name: consolidation, type: isotropic, pressure: 1.0e5, steps: 20}
  - name: cycles
    type: cyclic
    control: {e11: {amplitude: 5.0e-3}}
    lateral: stress
    cycles: 2
    steps_per_cycle: 16
";

#[test]
fn a_cyclic_run_plots_its_loops_by_cycle() {
    let s = Sandbox::new();
    s.write("cyclic.yaml", CYCLIC);
    s.ok(&["run", "cyclic.yaml", "-o", "out", "--quiet"]);
    s.ok(&["plot", "out"]);
    let svg = s.read("out/cycles.svg");
    assert!(
        svg.contains("Cyclic loading (small-cyclic): loops and bond failures by cycle"),
        "the title"
    );
    assert!(
        svg.contains("cycle 1") && svg.contains("cycle 2"),
        "a curve per cycle"
    );
    assert!(svg.contains("Bond failures per cycle"));
    assert!(s
        .read("out/second_order_work.svg")
        .contains("Second-order work"));
    assert!(
        !s.path().join("out/p_q.svg").exists(),
        "no stress path without a constant_p stage"
    );
}

#[test]
fn probe_plot_writes_the_envelope_and_w2() {
    let s = Sandbox::new();
    s.ok(&[
        "probe",
        "paper-biaxial-bonded",
        "--after",
        "consolidation",
        "--directions",
        "12",
        "--set",
        "fabric.directions=36",
        "--plot",
        "-o",
        "out",
    ]);
    assert!(s
        .read("out/probe_envelope.svg")
        .contains("Response envelope"));
    assert!(
        s.read("out/probe_w2.svg").contains("w2 &lt; 0: none")
            || s.read("out/probe_w2.svg").contains("w2 < 0: none")
    );
}
