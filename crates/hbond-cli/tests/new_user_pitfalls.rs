//! What a new user hits in the first hour, beyond [`first_hour`](super::first_hour):
//! figures that agree with the history and the README, warnings and
//! refusals that name what to do (a key set twice, a sweep without a swept
//! key, a run over the output limit), `hbond resume` saying where it goes
//! on from, and stress probes held, flagged and scaled as documented.

use crate::util::{rows, text, Sandbox};

/// A `<text>` of an SVG: its anchor point, its `text-anchor` and its text.
#[derive(Debug)]
struct Label {
    x: f64,
    y: f64,
    anchor: String,
    text: String,
}

/// The value of the attribute `name` in the tag text `tag`.
fn attr<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let key = format!(" {name}=\"");
    let i = tag.find(&key)? + key.len();
    Some(&tag[i..i + tag[i..].find('"')?])
}

/// Every `<text>` of an SVG written by plotters.
fn labels(svg: &str) -> Vec<Label> {
    let mut out = Vec::new();
    for part in svg.split("<text").skip(1) {
        let Some(end) = part.find('>') else { continue };
        let tag = &part[..end];
        let body = &part[end + 1..part.find("</text>").unwrap_or(part.len())];
        out.push(Label {
            x: attr(tag, "x")
                .and_then(|v| v.parse().ok())
                .unwrap_or(f64::NAN),
            y: attr(tag, "y")
                .and_then(|v| v.parse().ok())
                .unwrap_or(f64::NAN),
            anchor: attr(tag, "text-anchor").unwrap_or("start").to_string(),
            text: body.trim().to_string(),
        });
    }
    out
}

/// Every `<polyline>` of an SVG: its stroke colour and its points.
fn polylines(svg: &str) -> Vec<(String, Vec<(f64, f64)>)> {
    let mut out = Vec::new();
    for part in svg.split("<polyline").skip(1) {
        let tag = &part[..part.find("/>").unwrap_or(part.len())];
        let stroke = attr(tag, "stroke").unwrap_or("").to_string();
        let points = attr(tag, "points")
            .unwrap_or("")
            .split_whitespace()
            .filter_map(|p| {
                let (x, y) = p.split_once(',')?;
                Some((x.parse().ok()?, y.parse().ok()?))
            })
            .collect();
        out.push((stroke, points));
    }
    out
}

/// The y axis of the panel whose left edge is past `x0`: the map from a
/// pixel row to a value, fitted on its numeric tick labels (right-aligned).
fn y_axis(svg: &str, x0: f64, x1: f64) -> impl Fn(f64) -> f64 {
    let ticks: Vec<(f64, f64)> = labels(svg)
        .into_iter()
        .filter(|l| l.anchor == "end" && l.x > x0 && l.x < x1)
        .filter_map(|l| Some((l.y, l.text.parse::<f64>().ok()?)))
        .collect();
    assert!(ticks.len() >= 2, "y ticks of the panel: {ticks:?}");
    let (a, b) = (ticks[0], ticks[ticks.len() - 1]);
    move |py| a.1 + (py - a.0) * (b.1 - a.1) / (b.0 - a.0)
}

/// The column `name` of `history.csv`, as numbers, for the rows of `stage`.
fn history_column(history: &str, stage: &str, name: &str) -> Vec<f64> {
    let i = crate::util::header(history)
        .split(',')
        .position(|c| c == name)
        .unwrap_or_else(|| panic!("no column {name}"));
    rows(history)
        .iter()
        .filter(|r| &r[0] == stage)
        .map(|r| r[i].parse().unwrap())
        .collect()
}

/// The rate panel of `bond_failure.svg` is labelled "% of all
/// bonds per % of ε1" and peaked near 10,000 for shear on the default
/// scene, 100 × the rate recomputed from `history.csv` (about 107).
#[test]
fn the_failure_rate_panel_equals_the_rate_of_the_history() {
    let s = Sandbox::new();
    s.ok(&["run", "-o", "out", "--quiet", "--plot"]);
    let svg = s.read("out/bond_failure.svg");
    let history = s.read("out/history.csv");
    // The figure is two panels side by side; the rate is the right one.
    let width: f64 = attr(&svg, "width").unwrap().parse().unwrap();
    let half = 0.5 * width;
    let value = y_axis(&svg, half, width);
    // The shear curve: the mode's colour, in the right panel, the longest
    // of its polylines (the other is its legend's swatch).
    let shear = "#3CA0E6";
    let curve = polylines(&svg)
        .into_iter()
        .filter(|(c, p)| c == shear && p.first().is_some_and(|q| q.0 > half))
        .max_by_key(|(_, p)| p.len())
        .expect("the shear rate curve")
        .1;
    let drawn = curve
        .iter()
        .map(|p| value(p.1))
        .fold(f64::NEG_INFINITY, f64::max);
    // The same rate from the history, over the panel's windows (1/80 of
    // the strain range of the loading stage), both in % per %, from the
    // origin of the stage: the end of the consolidation, at ε1 = 0.
    let before = history_column(&history, "consolidation", "failed_shear");
    let mut e = vec![0.0];
    e.extend(history_column(&history, "shear", "eps11_stage"));
    let mut r = vec![before[before.len() - 1]];
    r.extend(history_column(&history, "shear", "failed_shear"));
    let w = (e[e.len() - 1] - e[0]) / 80.0;
    let (mut s0, mut peak) = (0, f64::NEG_INFINITY);
    for k in 1..e.len() {
        if e[k] - e[s0] >= w {
            peak = peak.max((r[k] - r[s0]) / (e[k] - e[s0]));
            s0 = k;
        }
    }
    assert!(
        peak > 50.0 && peak < 200.0,
        "the shear rate of the history peaks at {peak} % per %"
    );
    assert!(
        (drawn - peak).abs() < 0.02 * peak,
        "the panel peaks at {drawn} % per %, the history at {peak}"
    );
    assert!(svg.contains("dR/dε1 [% of all bonds per % of ε1]"));
}

/// An isotropic-only scene warned of a 112.5 % direction error,
/// relative to a peak `q` of round-off ("extreme q −0.0 kPa"), and
/// suggested 81,000 directions.
#[test]
fn an_isotropic_scene_has_no_direction_warning() {
    let s = Sandbox::new();
    s.write(
        "iso.yaml",
        "name: iso\nstages:\n  - {name: consolidation, type: isotropic, pressure: 1.0e5, steps: 10}\n",
    );
    let out = s.ok(&["run", "iso.yaml", "-o", "out"]);
    let (stdout, stderr) = (text(&out.stdout), text(&out.stderr));
    assert!(!stderr.contains("warning"), "{stderr}");
    assert!(!stdout.contains("-0.0 kPa"), "{stdout}");
    assert!(
        stdout.contains("|q| stays under 0.1 % of the peak |p|"),
        "{stdout}"
    );
    let line = stdout
        .lines()
        .find(|l| l.contains("direction error"))
        .unwrap();
    assert!(line.contains("% of peak |p|, q being negligible"), "{line}");
    let summary: serde_json::Value = serde_json::from_str(&s.read("out/summary.json")).unwrap();
    let de = &summary["direction_error"];
    assert_eq!(de["q_negligible"], true, "{de}");
    assert_eq!(de["relative_to_peak_q"], 0.0, "{de}");
    assert!(de["relative_to_peak_p"].as_f64().unwrap() < 1e-12, "{de}");
    // No more directions suggested than the run's own.
    assert_eq!(
        de["directions_for_half_percent"], summary["scene"]["fabric"]["directions"],
        "{de}"
    );
    // A biaxial test keeps its error relative to its peak q.
    let out = s.ok(&["run", "-o", "biaxial", "--set", "fabric.directions=36"]);
    let stdout = text(&out.stdout);
    assert!(
        stdout.contains("% of peak q (the run's estimate"),
        "{stdout}"
    );
    assert!(stdout.contains("peak q     "), "{stdout}");
}

/// `hbond sweep` reported the peak at the total strain, where
/// `hbond run` leads with the strain from the start of its stage, and
/// `sweep_q_eps1.svg` started every curve with the flat stretch of the
/// consolidation.
#[test]
fn a_sweep_measures_strain_as_a_run_does() {
    let s = Sandbox::new();
    let out = s.ok(&[
        "sweep",
        "-o",
        "sw",
        "--plot",
        "--set",
        "material.bond.strength.shear=5e5,6e5",
        "--set",
        "fabric.directions=36",
    ]);
    let table = text(&out.stdout);
    assert!(table.contains("at ε1 [%] of its stage (total)"), "{table}");
    for (run, dir) in [("0", "000_shear=5e5"), ("1", "001_shear=6e5")] {
        let summary: serde_json::Value =
            serde_json::from_str(&s.read(&format!("sw/{dir}/summary.json"))).unwrap();
        let peak = &summary["peak"];
        let stage = 100.0 * peak["eps11_stage"].as_f64().unwrap();
        let total = 100.0 * peak["eps11"].as_f64().unwrap();
        assert!(total > stage + 0.05, "a consolidation strain: {peak}");
        let want = format!("{stage:.3} ({total:.3})");
        let line = table
            .lines()
            .find(|l| l.trim_start().starts_with(&format!("{run} ")))
            .unwrap();
        assert!(line.contains(&want), "{want} in {line}");
        // And the run's own summary leads with the same number.
        let own = s.ok(&[
            "run",
            &format!("sw/{dir}/scene.yaml"),
            "-o",
            &format!("own{run}"),
        ]);
        assert!(
            text(&own.stdout).contains(&format!("at ε1 = {stage:.4} % from the start of stage")),
            "{}",
            text(&own.stdout)
        );
    }
    // The figure: strain from the end of the consolidation, as the runs'
    // figures, so that no curve starts with a flat stretch at q = 0.
    let svg = s.read("sw/sweep_q_eps1.svg");
    assert!(
        svg.contains("axial strain ε1 from the end of consolidation [%]"),
        "the sweep figure's axis"
    );
    let height: f64 = attr(&svg, "height").unwrap().parse().unwrap();
    let q = y_axis(&svg, 0.0, 0.2 * height);
    let curves: Vec<Vec<(f64, f64)>> = polylines(&svg)
        .into_iter()
        .map(|(_, p)| p)
        .filter(|p| p.len() > 100)
        .collect();
    assert_eq!(curves.len(), 2, "two curves");
    for c in curves {
        let flat = c.iter().take_while(|p| q(p.1).abs() < 1.0).count();
        assert!(flat <= 2, "{flat} points at q = 0 before the curve rises");
    }
}

/// The probe summary said "1 cannot be held" without naming the
/// direction; `hbond probe` overwrote an earlier `probe.csv` silently, and
/// `hbond run --force` left a stale `probe.csv` beside the new run.
#[test]
fn probe_names_the_lost_directions_and_never_overwrites() {
    let s = Sandbox::new();
    let probe = |extra: &[&str]| {
        let mut a = vec![
            "probe",
            "paper-biaxial-bonded",
            "--after",
            "2",
            "--step",
            "150",
            "--control",
            "stress",
            "--size",
            "1000",
            "-o",
            "out",
        ];
        a.extend_from_slice(extra);
        s.run(&a)
    };
    let first = probe(&["--plot"]);
    assert!(first.status.success(), "{}", text(&first.stderr));
    let csv = s.read("out/probe.csv");
    let lost: Vec<String> = rows(&csv)
        .iter()
        .filter(|r| &r[8] == "false")
        .map(|r| format!("{}°", &r[0]))
        .collect();
    assert!(
        !lost.is_empty(),
        "the test needs a direction that cannot be held"
    );
    let stdout = text(&first.stdout);
    let want = format!(
        "cannot be held in: {} ({} of 36)",
        lost.join(", "),
        lost.len()
    );
    assert!(stdout.contains(&want), "{want} in\n{stdout}");
    // A second probe into the same directory refuses, naming the file.
    let again = probe(&[]);
    assert_eq!(again.status.code(), Some(2));
    let err = text(&again.stderr);
    assert!(
        err.contains("probe.csv") && err.contains("--force"),
        "{err}"
    );
    assert_eq!(s.read("out/probe.csv"), csv, "left as it was");
    // --force replaces it, and removes the figures of the earlier probe
    // (this one draws none).
    assert!(s.path().join("out/probe_envelope.svg").exists());
    let forced = probe(&["--force", "--directions", "24"]);
    assert!(forced.status.success(), "{}", text(&forced.stderr));
    assert_eq!(rows(&s.read("out/probe.csv")).len(), 24);
    assert!(!s.path().join("out/probe_envelope.svg").exists());
    assert!(!s.path().join("out/probe_w2.svg").exists());
    // A run into the directory names probe.csv, and --force removes it.
    let run = s.run(&[
        "run",
        "-o",
        "out",
        "--quiet",
        "--set",
        "fabric.directions=36",
    ]);
    assert_eq!(run.status.code(), Some(2));
    assert!(
        text(&run.stderr).contains("probe.csv"),
        "{}",
        text(&run.stderr)
    );
    s.ok(&[
        "run",
        "-o",
        "out",
        "--quiet",
        "--force",
        "--set",
        "fabric.directions=36",
    ]);
    assert!(
        !s.path().join("out/probe.csv").exists(),
        "a stale probe.csv"
    );
}

/// The legend boxes of an SVG: `(x0, y0, x1, y1)` of the grey-bordered rectangles.
fn legend_boxes(svg: &str) -> Vec<(f64, f64, f64, f64)> {
    svg.split("<rect")
        .skip(1)
        .map(|part| &part[..part.find("/>").unwrap_or(part.len())])
        .filter(|tag| attr(tag, "stroke") == Some("#828282") && attr(tag, "fill") == Some("none"))
        .map(|tag| {
            let v = |n| attr(tag, n).unwrap().parse::<f64>().unwrap();
            (v("x"), v("y"), v("x") + v("width"), v("y") + v("height"))
        })
        .collect()
}

/// The circles of an SVG of radius `r`: `(cx, cy, fill)`.
fn circles(svg: &str, r: &str) -> Vec<(f64, f64, String)> {
    svg.split("<circle")
        .skip(1)
        .map(|part| &part[..part.find("/>").unwrap_or(part.len())])
        .filter(|tag| attr(tag, "r") == Some(r))
        .map(|tag| {
            (
                attr(tag, "cx").unwrap().parse().unwrap(),
                attr(tag, "cy").unwrap().parse().unwrap(),
                attr(tag, "fill").unwrap_or("").to_string(),
            )
        })
        .collect()
}

/// The colour name of `#RRGGBB` by its strongest channel.
fn hue(hex: &str) -> &'static str {
    let c = |i: usize| u8::from_str_radix(&hex[1 + 2 * i..3 + 2 * i], 16).unwrap();
    let (r, g, b) = (c(0), c(1), c(2));
    if r >= g && r >= b {
        "red"
    } else if g >= b {
        "green"
    } else {
        "blue"
    }
}

/// The README gave the failure-map colours as compression red,
/// traction blue, shear green, where the figure draws green, red and
/// (light) blue; the legend of the bond-1 panel hid the traction points
/// near 4.1–4.3 % and 135–140°; the title of `probe_envelope.svg` ran off
/// both edges and its legend sat on the curve.
#[test]
fn figures_match_the_readme_and_their_legends_hide_nothing() {
    let s = Sandbox::new();
    s.ok(&["run", "-o", "out", "--quiet", "--plot"]);
    let svg = s.read("out/failure_map.svg");
    // The colours of the README's row of failure_map.svg.
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../README.md")).unwrap();
    let row = readme
        .lines()
        .find(|l| l.starts_with("| `failure_map.svg`"))
        .expect("the README's row of failure_map.svg");
    let labels = labels(&svg);
    for mode in ["compression", "traction", "shear"] {
        let said = row
            .split(&format!("{mode} "))
            .nth(1)
            .and_then(|t| t.split([',', ')']).next())
            .unwrap_or_else(|| panic!("the README names no colour for {mode}: {row}"));
        let said = said.split_whitespace().last().unwrap();
        // The legend swatch (a dot of radius 4) on the line of `mode (N cells)`.
        let label = labels
            .iter()
            .find(|l| l.text.starts_with(&format!("{mode} (")))
            .unwrap();
        let swatch = circles(&svg, "4")
            .into_iter()
            .min_by(|a, b| (a.1 - label.y).abs().total_cmp(&(b.1 - label.y).abs()))
            .unwrap();
        assert_eq!(
            hue(&swatch.2),
            said,
            "{mode}: README says {said}, the figure draws {}",
            swatch.2
        );
    }
    // No failure dot under a legend.
    let boxes = legend_boxes(&svg);
    assert_eq!(boxes.len(), 2, "a legend per panel");
    for (x, y, _) in circles(&svg, "3") {
        for b in &boxes {
            assert!(
                !(x + 3.0 > b.0 && x - 3.0 < b.2 && y + 3.0 > b.1 && y - 3.0 < b.3),
                "a failure at ({x}, {y}) under the legend {b:?}"
            );
        }
    }
    // The probe envelope: a title that fits its width, a legend off the curve.
    s.ok(&[
        "probe",
        "paper-biaxial-bonded",
        "--after",
        "2",
        "--step",
        "150",
        "-o",
        "probe",
        "--plot",
    ]);
    let svg = s.read("probe/probe_envelope.svg");
    let width: f64 = attr(&svg, "width").unwrap().parse().unwrap();
    let title = svg
        .split("<text")
        .skip(1)
        .find(|t| t.contains("Response envelope"))
        .unwrap();
    let size: f64 = attr(title, "font-size").unwrap().parse().unwrap();
    let text = &title[title.find('>').unwrap() + 1..title.find("</text>").unwrap()].trim();
    // About 0.5 em a glyph of sans-serif (DejaVu Sans measures 0.47 on this title).
    assert!(
        0.5 * size * text.chars().count() as f64 <= width - 20.0,
        "the title, {} glyphs at {size} px, overflows {width} px",
        text.chars().count()
    );
    let boxes = legend_boxes(&svg);
    assert_eq!(boxes.len(), 1);
    let b = boxes[0];
    let curve = polylines(&svg)
        .into_iter()
        .filter(|(c, _)| c == "#141414")
        .max_by_key(|(_, p)| p.len())
        .unwrap()
        .1;
    for (i, w) in curve.windows(2).enumerate() {
        for k in 0..=20 {
            let f = k as f64 / 20.0;
            let (x, y) = (
                w[0].0 + f * (w[1].0 - w[0].0),
                w[0].1 + f * (w[1].1 - w[0].1),
            );
            assert!(
                !(x > b.0 && x < b.2 && y > b.1 && y < b.3),
                "segment {i} of the envelope at ({x}, {y}) under the legend {b:?}"
            );
        }
    }
}

/// `--set stages[1].type=proportional` pointed at a line and
/// column of the built-in scene, which the user never saw (the stage's old
/// key `lateral_stress`), instead of at the override that made it wrong.
#[test]
fn a_type_set_by_set_names_the_override_not_a_line() {
    let s = Sandbox::new();
    let file = s.ok(&["example", "paper-biaxial-bonded"]);
    s.write("scene.yaml", &text(&file.stdout));
    for scene in [None, Some("scene.yaml")] {
        let mut args = vec!["validate"];
        args.extend(scene);
        args.extend(["--set", "stages[1].type=proportional"]);
        let out = s.run(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = text(&out.stderr);
        assert!(err.contains("`stages[1].lateral_stress`"), "{err}");
        assert!(
            err.contains("(from `--set stages[1].type=proportional`"),
            "{err}"
        );
        assert!(err.contains("cannot remove a key"), "{err}");
        assert!(!err.contains("line "), "no location in a scene: {err}");
    }
    // A key of the file that no override touches keeps its line.
    s.write(
        "bad.yaml",
        "stages:\n  - {type: isotropic, pressure: 1.0e5, steps: 10, lateral: 1}\n",
    );
    let out = s.run(&["validate", "bad.yaml", "--set", "stages[0].steps=20"]);
    let err = text(&out.stderr);
    assert!(err.contains("(line 2, column"), "{err}");
    assert!(!err.contains("from `--set"), "{err}");
}

/// `hbond resume` did not say which step it resumes from.
#[test]
fn resume_says_where_it_goes_on_from() {
    use hbond_io::rows::HistoryRow;
    let s = Sandbox::new();
    s.write(
        "s.yaml",
        "name: resumed\nfabric: {directions: 360}\noutput: {every: 5}\nstages:\n\
         \x20 - {name: consolidation, type: isotropic, pressure: 1.0e5, steps: 50}\n\
         \x20 - {name: shear, type: biaxial, lateral_stress: 1.0e5, axial_strain: 0.1, steps: 30000}\n",
    );
    let mut child = s
        .cmd(&[
            "run",
            "s.yaml",
            "-o",
            "part",
            "--quiet",
            "--checkpoint-every",
            "500",
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let t0 = std::time::Instant::now();
    while !s.path().join("part/checkpoint.bin").exists() {
        assert!(child.try_wait().unwrap().is_none(), "ended too soon");
        assert!(t0.elapsed() < std::time::Duration::from_secs(60));
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    child.kill().unwrap();
    let _ = child.wait();
    // A copy resumed with --quiet prints nothing.
    std::fs::create_dir(s.path().join("copy")).unwrap();
    for e in std::fs::read_dir(s.path().join("part")).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), s.path().join("copy").join(e.file_name())).unwrap();
    }
    assert!(s.ok(&["resume", "copy", "--quiet"]).stdout.is_empty());
    let out = s.ok(&["resume", "part"]);
    let stdout = text(&out.stdout);
    let line = stdout.lines().next().unwrap();
    // `resuming part after step S of 30050: stage 2 `shear`, its step
    // S − 50 of 30000, at ε1 = x % from the start of the stage (y % total)`
    let rest = line
        .strip_prefix("resuming part after step ")
        .unwrap_or_else(|| panic!("{stdout}"));
    let step: usize = rest[..rest.find(' ').unwrap()].parse().unwrap();
    assert!(step >= 500 && step % 500 == 0, "{line}");
    assert!(
        rest.contains(&format!(
            "of 30050: stage 2 `shear`, its step {} of 30000",
            step - 50
        )),
        "{line}"
    );
    // The strains named are those of that step in the finished history.
    let history = s.read("part/history.csv");
    let rows = rows(&history);
    let c = |name| crate::util::column::<HistoryRow>(name);
    let row = rows
        .iter()
        .find(|r| r[c("step")].parse::<usize>().unwrap() == step)
        .unwrap();
    let pct = |name| 100.0 * row[c(name)].parse::<f64>().unwrap();
    let want = format!(
        "at ε1 = {:.4} % from the start of the stage ({:.4} % total)",
        pct("eps11_stage"),
        pct("eps11")
    );
    assert!(line.ends_with(&want), "{want} in {line}");
    assert!(stdout.contains("resumed: completed"), "{stdout}");
}

/// A sweep without a swept key printed "1 runs" and made a
/// `000_` directory; it is refused, with the way to sweep and `hbond run`.
#[test]
fn a_sweep_without_a_swept_key_is_refused() {
    let s = Sandbox::new();
    for extra in [
        vec![],
        vec!["--set", "stages[1].steps=20"],
        vec!["--link", "stages[0].pressure,stages[1].lateral_stress=2e5"],
    ] {
        let mut args = vec!["sweep", "-o", "sw"];
        args.extend(&extra);
        let out = s.run(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = text(&out.stderr);
        assert!(
            err.contains("a sweep needs a swept key: give at least one `--set KEY=V1,V2,...`"),
            "{err}"
        );
        assert!(err.contains("`hbond run`"), "{err}");
        assert!(!s.path().join("sw").exists(), "{args:?} made sw/");
        assert!(text(&out.stdout).is_empty());
    }
}

/// Two `--set` of one key kept the last silently; they are
/// refused, naming the key and both flags, in a run and in a sweep.
#[test]
fn a_key_set_twice_is_refused_naming_both_values() {
    let s = Sandbox::new();
    for cmd in ["run", "validate"] {
        let out = s.run(&[
            cmd,
            "--set",
            "stages[1].steps=40",
            "--set",
            "material.bond.strength.shear=8e5",
            "--set",
            "stages.1.steps=50",
        ]);
        assert_eq!(out.status.code(), Some(2), "{cmd}");
        let err = text(&out.stderr);
        assert!(
            err.contains(
                "`stages[1].steps` is set twice, by `--set stages[1].steps=40` and by `--set stages.1.steps=50`"
            ),
            "{cmd}: {err}"
        );
    }
    assert!(!s.path().join("hbond-out").exists(), "nothing was run");
    for (a, b) in [
        ("--set", "fabric.directions=36"),
        ("--set", "fabric.directions=36,72"),
        ("--link", "fabric.directions,stages[1].steps=36:20,72:30"),
    ] {
        let out = s.run(&[
            "sweep",
            "-o",
            "sw",
            "--set",
            "fabric.directions=18,24",
            a,
            b,
        ]);
        assert_eq!(out.status.code(), Some(2), "{a} {b}");
        let err = text(&out.stderr);
        assert!(
            err.contains(&format!(
                "`fabric.directions` is set twice, by `--set fabric.directions=18,24` and by `{a} {b}`"
            )),
            "{err}"
        );
        assert!(!s.path().join("sw").exists());
    }
}

/// The first line `child` writes to standard error (within 30 s), and
/// whether it was still running then (it is killed).
fn first_error_line(mut child: std::process::Child) -> (String, bool) {
    use std::io::Read;
    let mut err = String::new();
    let mut stderr = child.stderr.take().unwrap();
    let t0 = std::time::Instant::now();
    let mut buf = [0u8; 512];
    while !err.contains('\n') && t0.elapsed() < std::time::Duration::from_secs(30) {
        match stderr.read(&mut buf) {
            Ok(0) | Err(_) => break,
            Ok(n) => err.push_str(&String::from_utf8_lossy(&buf[..n])),
        }
    }
    let running = child.try_wait().unwrap().is_none();
    let _ = child.kill();
    let _ = child.wait();
    (err, running)
}

/// The notice of a large run ("208.0 GB of output") was printed,
/// and the run then started writing. Output estimated above 1 GB is
/// refused without `--yes`, in a run and in a sweep, before any file; a
/// long run under that only says so.
#[test]
fn a_run_over_the_output_limit_needs_yes() {
    let s = Sandbox::new();
    // 5e7 steps × 330 bytes a history row: 16.5 GB.
    s.write(
        "large.yaml",
        "fabric: {directions: 3600}\nstages: [{type: isotropic, pressure: 1.0e5, steps: 50000000}]\n",
    );
    let out = s.run(&["run", "large.yaml", "-o", "out"]);
    assert_eq!(out.status.code(), Some(2));
    let err = text(&out.stderr);
    for part in [
        "this run would write about 16.5 GB of output (50000000 steps at 3600 directions, a history row every step;",
        "over the limit of 1.0 GB for a start without --yes",
        "--set output.every=17",
        "fewer steps",
        "or give --yes to run it as it is",
    ] {
        assert!(err.contains(part), "{part} in {err}");
    }
    assert!(!s.path().join("out").exists(), "nothing written");
    // The way out it names brings it under the limit: it starts, with the
    // notice of a long run.
    let child = s
        .cmd(&[
            "run",
            "large.yaml",
            "-o",
            "every",
            "--set",
            "output.every=17",
        ])
        .stderr(std::process::Stdio::piped())
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let (err, running) = first_error_line(child);
    assert!(err.starts_with("hbond: this run is large"), "{err}");
    assert!(err.contains("971 MB of output"), "{err}");
    assert!(running, "it runs");
    // A sweep adds up its runs.
    let out = s.run(&[
        "sweep",
        "large.yaml",
        "-o",
        "sw",
        "--set",
        "stages[0].pressure=1e5,2e5",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = text(&out.stderr);
    assert!(
        err.contains("this sweep would write about 33.0 GB of output (2 runs;"),
        "{err}"
    );
    assert!(err.contains("--set output.every=33"), "{err}");
    assert!(!s.path().join("sw").exists(), "nothing written");
    // With --yes it starts, after the notice.
    let child = s
        .cmd(&["run", "large.yaml", "-o", "yes", "--yes"])
        .stderr(std::process::Stdio::piped())
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let (err, running) = first_error_line(child);
    assert!(err.starts_with("hbond: this run is large"), "{err}");
    assert!(running, "it runs");
    // Long but small (2e6 steps at 3600 directions, a row every 1000
    // steps: minutes, 0.7 MB): a notice, and it runs.
    s.write(
        "long.yaml",
        "fabric: {directions: 3600}\noutput: {every: 1000}\nstages: [{type: isotropic, pressure: 1.0e5, steps: 2000000}]\n",
    );
    let child = s
        .cmd(&["run", "long.yaml", "-o", "long"])
        .stderr(std::process::Stdio::piped())
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let (err, running) = first_error_line(child);
    assert!(err.starts_with("hbond: this run is large: about "), "{err}");
    assert!(!err.contains("error"), "{err}");
    assert!(running, "it runs");
}

/// `hbond probe paper-biaxial-bonded --after 2 --step 150 --control stress`
/// with `extra` arguments, into `dir`: its stdout, and `probe.csv` as
/// `(header, rows)`.
fn stress_probe(s: &Sandbox, dir: &str, extra: &[&str]) -> (String, Vec<String>, Vec<Vec<String>>) {
    let mut a = vec![
        "probe",
        "paper-biaxial-bonded",
        "--after",
        "2",
        "--step",
        "150",
        "--control",
        "stress",
        "-o",
        dir,
    ];
    a.extend_from_slice(extra);
    let out = s.ok(&a);
    let csv = s.read(&format!("{dir}/probe.csv"));
    let head: Vec<String> = crate::util::header(&csv)
        .split(',')
        .map(String::from)
        .collect();
    let body = rows(&csv)
        .iter()
        .map(|r| r.iter().map(String::from).collect())
        .collect();
    (text(&out.stdout), head, body)
}

/// The value of the column `name` of a `probe.csv` row.
fn probe_value<'a>(head: &[String], row: &'a [String], name: &str) -> &'a str {
    let i = head
        .iter()
        .position(|c| c == name)
        .unwrap_or_else(|| panic!("no column {name} in {head:?}"));
    &row[i]
}

/// At shear step 150 of the bonded biaxial test, stress probes of
/// 100 Pa could not hold 17 of 36 directions, pure axial unloading (180°)
/// among them, and held more at 1 kPa. The driver's Newton started from
/// the loading tangent and cycled between the loading and unloading
/// branches of the response. Now axial unloading is held at every size
/// from 10 Pa to 10 kPa, with the elastic response (the same strain per
/// pascal), and a smaller probe holds at least as many directions.
#[test]
fn stress_probes_of_unloading_are_held_at_every_size() {
    let s = Sandbox::new();
    let mut held_before = usize::MAX;
    let mut per_pa: Option<f64> = None;
    for size in ["10", "100", "1000", "10000"] {
        let dir = format!("p{size}");
        let (stdout, head, body) = stress_probe(&s, &dir, &["--size", size]);
        assert_eq!(body.len(), 36);
        let size: f64 = size.parse().unwrap();
        let unload = body
            .iter()
            .find(|r| probe_value(&head, r, "angle_deg") == "180")
            .expect("a row at 180°");
        let num = |name: &str| -> f64 { probe_value(&head, unload, name).parse().unwrap() };
        assert_eq!(
            probe_value(&head, unload, "ok"),
            "true",
            "{size} Pa: {unload:?}"
        );
        assert_eq!(probe_value(&head, unload, "status"), "held");
        assert_eq!(probe_value(&head, unload, "incremental"), "true");
        assert!((num("ds11") + size).abs() <= 1e-6 * size, "{unload:?}");
        assert!(num("ds22").abs() <= 1e-6 * size, "{unload:?}");
        assert!(num("de11") < 0.0 && num("de22") > 0.0 && num("w2") > 0.0);
        let k = num("de11") / size;
        let first = *per_pa.get_or_insert(k);
        assert!(
            (k - first).abs() <= 1e-4 * first.abs(),
            "{k} against {first}"
        );
        let held = body
            .iter()
            .filter(|r| probe_value(&head, r, "ok") == "true")
            .count();
        eprintln!("stress probes of {size} Pa: {held} of 36 held");
        assert!(held >= 35, "{size} Pa: {held} held\n{stdout}");
        assert!(
            held <= held_before,
            "{size} Pa holds {held}, a smaller probe {held_before}"
        );
        held_before = held;
        assert!(!stdout.contains("180°"), "{stdout}");
    }
}

/// At 1 kPa, 30° returned dε = (0.0758, −0.111) with `ok = true`:
/// the driver's Newton had converged on a state past a cascade of 58 bond
/// failures. The stress direction 30° lies in a jump of the incremental
/// response (a cell switching between sliding and sticking), which the
/// probe now reports as such; the probes that break bonds are held but
/// flagged `incremental = false`, in the CSV and in the summary.
#[test]
fn a_large_response_is_flagged_not_incremental() {
    let s = Sandbox::new();
    let (stdout, head, body) = stress_probe(&s, "out", &["--size", "1000"]);
    let num = |r: &[String], name: &str| -> f64 { probe_value(&head, r, name).parse().unwrap() };
    let at30 = body
        .iter()
        .find(|r| probe_value(&head, r, "angle_deg") == "30")
        .unwrap();
    assert_eq!(probe_value(&head, at30, "ok"), "false", "{at30:?}");
    assert_eq!(probe_value(&head, at30, "status"), "jump");
    assert!(
        stdout.contains("30°: the stress direction lies in a jump of the response"),
        "{stdout}"
    );
    let mut flagged = Vec::new();
    for r in body
        .iter()
        .filter(|r| probe_value(&head, r, "ok") == "true")
    {
        let de = num(r, "de11").hypot(num(r, "de22"));
        assert!(de < 1e-2, "a probe of 1 kPa with |dε| = {de}: {r:?}");
        let failures = num(r, "failures");
        let incremental = probe_value(&head, r, "incremental") == "true";
        assert_eq!(incremental, failures == 0.0, "{r:?}");
        if !incremental {
            flagged.push(format!("{}°", probe_value(&head, r, "angle_deg")));
        }
    }
    assert!(
        !flagged.is_empty(),
        "the test needs a probe that breaks bonds"
    );
    let line = stdout
        .lines()
        .find(|l| l.starts_with("not incremental in: "))
        .unwrap_or_else(|| panic!("no line `not incremental in:` in\n{stdout}"));
    for d in &flagged {
        assert!(line.contains(&format!("{d} (|dε| = ")), "{d} in {line}");
    }
    assert!(stdout.contains("take a smaller --size"), "{stdout}");
    // At 100 Pa no bond fails: every held probe is incremental.
    let (stdout, head, body) = stress_probe(&s, "small", &["--size", "100"]);
    assert!(body
        .iter()
        .filter(|r| probe_value(&head, r, "ok") == "true")
        .all(|r| probe_value(&head, r, "incremental") == "true"));
    assert!(stdout.contains("not incremental in: none"), "{stdout}");
}

/// `--size` defaulted to 1e-5 under stress control too, a probe of
/// 1e-5 Pa. A stress probe's default is now 1e-4 of the mean stress p of
/// the state probed, and the summary prints the size used.
#[test]
fn the_default_stress_probe_is_scaled_to_p_and_printed() {
    let s = Sandbox::new();
    s.ok(&["run", "paper-biaxial-bonded", "-o", "run", "--quiet"]);
    let history = s.read("run/history.csv");
    let i = |name: &str| {
        crate::util::header(&history)
            .split(',')
            .position(|c| c == name)
            .unwrap()
    };
    let state = rows(&history)
        .into_iter()
        .find(|r| &r[i("step")] == "250")
        .expect("global step 250");
    let p: f64 = state[i("p")].parse().unwrap();
    let (stdout, head, body) = stress_probe(&s, "out", &[]);
    let size = 1e-4 * p;
    let first = stdout.lines().next().unwrap();
    assert!(
        first.contains(&format!(
            "36 stress probes of {} Pa (the default: 1e-4 of the mean stress p = {:.4e} Pa)",
            (size * 1e3).round() / 1e3,
            p
        )),
        "{first}"
    );
    let at0 = &body[0];
    let ds11: f64 = probe_value(&head, at0, "ds11").parse().unwrap();
    assert!((ds11 - size).abs() <= 1e-6 * size, "{ds11} against {size}");
    // A strain probe keeps its default of 1e-5, and says so.
    let out = s.ok(&[
        "probe",
        "paper-biaxial-bonded",
        "--after",
        "2",
        "--step",
        "150",
        "-o",
        "strain",
    ]);
    assert!(
        text(&out.stdout).contains("36 strain probes of 1e-5 (the default)"),
        "{}",
        text(&out.stdout)
    );
}
