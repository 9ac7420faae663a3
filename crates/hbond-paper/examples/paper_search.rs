//! The search of the parameter space for the set that reproduces the H-bond
//! paper (`docs/paper.md`, "The search"). The work is done by
//! [`hbond_paper::search`]; `./scripts/paper-search` runs every stage.
//!
//! ```text
//! cargo run --release -p hbond-paper --example paper_search -- [OPTIONS] STAGE...
//! ```
//!
//! Stages, each resumable (its CSV file in `--out` is written as it goes):
//!
//! - `coarse`: the coarse grid ([`Grid::coarse`]) at 180 directions,
//!   `coarse.csv`;
//! - `refine`: a finer grid around the best sets and the Pareto front of
//!   the coarse grid, at 180 directions, `refine.csv`;
//! - `verify`: the best sets of both, the front, and the paper scenes as
//!   they are and as they were before the search, at 360 directions,
//!   `verify.csv`;
//! - `report`: `search.md` and the figures `search-map.svg`,
//!   `search-pareto.svg` into `--docs`;
//! - `all`: the four in order;
//! - `check [KEY=VALUE ...]`: the verdict of every statement for one set of
//!   `--set` overrides (none: the paper scenes), at `--directions`.
//!
//! Options: `--out DIR` (default `hbond-out/paper-search`), `--scenes DIR`
//! (`examples/paper`), `--docs DIR` (`docs/paper`), `--threads N` (default:
//! all cores), `--directions N` (for `check`, default 360). Ctrl-C stops a
//! stage after the sets under way; run it again to resume.

use hbond_paper::search::{self, Cost, Grid, MapPanel, Options, ParamSet, Row};
use hbond_paper::statements::{self, Tally, STATEMENTS};
use hbond_paper::Runs;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

/// The directions of the search and of the check of its best sets.
const SEARCH_DIRECTIONS: usize = 180;
const VERIFY_DIRECTIONS: usize = 360;
/// The best sets of the coarse grid refined, and the best sets verified.
const REFINE_TOP: usize = 20;
const VERIFY_TOP: usize = 12;

struct Config {
    out: PathBuf,
    scenes: PathBuf,
    docs: PathBuf,
    directions: usize,
    stages: Vec<String>,
    sets: Vec<(String, String)>,
}

fn usage() -> ! {
    eprintln!(
        "paper_search: usage: paper_search [--out DIR] [--scenes DIR] [--docs DIR] [--threads N] \
         [--directions N] coarse|refine|verify|report|all|check [KEY=VALUE ...]"
    );
    std::process::exit(2);
}

fn parse() -> Config {
    let mut c = Config {
        out: "hbond-out/paper-search".into(),
        scenes: "examples/paper".into(),
        docs: "docs/paper".into(),
        directions: VERIFY_DIRECTIONS,
        stages: Vec::new(),
        sets: Vec::new(),
    };
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut val = || args.next().unwrap_or_else(|| usage());
        match a.as_str() {
            "--out" => c.out = val().into(),
            "--scenes" => c.scenes = val().into(),
            "--docs" => c.docs = val().into(),
            "--threads" => {
                let n: usize = val().parse().unwrap_or_else(|_| usage());
                let _ = rayon::ThreadPoolBuilder::new()
                    .num_threads(n)
                    .build_global();
            }
            "--directions" => c.directions = val().parse().unwrap_or_else(|_| usage()),
            "-h" | "--help" => usage(),
            s if s.contains('=') => match hbond_io::scene::parse_assignment(s) {
                Ok(kv) => c.sets.push(kv),
                Err(e) => {
                    eprintln!("paper_search: {e}");
                    std::process::exit(2);
                }
            },
            s => c.stages.push(s.to_string()),
        }
    }
    if c.stages.is_empty() {
        usage();
    }
    c
}

fn fail(e: impl std::fmt::Display) -> ! {
    eprintln!("paper_search: {e}");
    std::process::exit(2);
}

/// The costs file of the study: one line per stage, the wall times of its
/// calls summed.
fn costs_path(c: &Config) -> PathBuf {
    c.out.join("costs.csv")
}

fn read_costs(c: &Config) -> Vec<Cost> {
    let Ok(text) = std::fs::read_to_string(costs_path(c)) else {
        return Vec::new();
    };
    text.lines()
        .skip(1)
        .filter_map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            Some(Cost {
                stage: f.first()?.to_string(),
                sets: f.get(1)?.parse().ok()?,
                runs: f.get(2)?.parse().ok()?,
                directions: f.get(3)?.parse().ok()?,
                wall_s: f.get(4)?.parse().ok()?,
            })
        })
        .collect()
}

fn add_cost(c: &Config, stage: &str, sets: &[ParamSet], directions: usize, wall: f64, reset: bool) {
    let mut costs = read_costs(c);
    let cost = Cost {
        stage: stage.into(),
        sets: sets.len(),
        runs: search::runs_of(sets),
        directions,
        wall_s: wall,
    };
    match costs.iter_mut().find(|x| x.stage == stage) {
        Some(x) if !reset => {
            x.wall_s += wall;
            x.sets = cost.sets;
            x.runs = cost.runs;
        }
        Some(x) => *x = cost,
        None => costs.push(cost),
    }
    let mut s = String::from("stage,sets,runs,directions,wall_s\n");
    for x in costs {
        s.push_str(&format!(
            "{},{},{},{},{:.1}\n",
            x.stage, x.sets, x.runs, x.directions, x.wall_s
        ));
    }
    if let Err(e) = std::fs::write(costs_path(c), s) {
        fail(e);
    }
}

/// Run one stage's sets into `file`; exit (resumable) if interrupted.
fn stage(
    c: &Config,
    name: &str,
    sets: &[ParamSet],
    directions: usize,
    stop: &AtomicBool,
) -> Vec<Row> {
    let file = c.out.join(format!("{name}.csv"));
    eprintln!(
        "==> {name}: {} sets at {directions} directions into {}",
        sets.len(),
        file.display()
    );
    let say = |l: &str| eprintln!("{l}");
    let opts = Options {
        directions,
        interrupt: Some(stop),
        progress: Some(&say),
        every: Duration::from_secs(5),
    };
    let s = search::run(&c.scenes, sets, &file, &opts).unwrap_or_else(|e| fail(e));
    // A stage run again from a complete file costs nothing more.
    if s.ran > 0 || s.skipped == 0 {
        add_cost(c, name, sets, directions, s.wall_s, s.skipped == 0);
    }
    if !s.complete {
        eprintln!(
            "paper_search: {name} interrupted after {} of {} sets; run again to resume",
            s.rows.len(),
            sets.len()
        );
        std::process::exit(130);
    }
    s.rows
}

fn read_complete(c: &Config, name: &str) -> Vec<Row> {
    let p = c.out.join(format!("{name}.csv"));
    let rows = search::read(&p).unwrap_or_else(|e| fail(e));
    if rows.is_empty() {
        fail(format!("{}: run the stage {name} first", p.display()));
    }
    rows
}

/// The centres of the refinement: the best sets and the Pareto front.
fn centres(rows: &[Row]) -> Vec<ParamSet> {
    let mut v: Vec<ParamSet> = search::ranked(rows)
        .iter()
        .take(REFINE_TOP)
        .map(|r| r.set)
        .collect();
    for r in search::pareto(rows) {
        if !v.contains(&r.set) {
            v.push(r.set);
        }
    }
    v
}

fn verify_sets(coarse: &[Row], refined: &[Row]) -> Vec<ParamSet> {
    let all: Vec<Row> = coarse.iter().chain(refined).cloned().collect();
    let mut v = vec![ParamSet::PAPER, ParamSet::BEFORE];
    for r in search::ranked(&all).iter().take(VERIFY_TOP) {
        if !v.contains(&r.set) {
            v.push(r.set);
        }
    }
    for r in search::pareto(&all) {
        if !v.contains(&r.set) {
            v.push(r.set);
        }
    }
    v
}

fn map_panels() -> Vec<MapPanel> {
    let p = |title: &str, ids: &[&'static str]| MapPanel {
        title: title.into(),
        ids: ids.to_vec(),
    };
    vec![
        p("statements reproduced (the most by one set)", &[]),
        p(
            "9.4 + 9.7: two peaks, then as the unbonded specimen",
            &["9.4", "9.7"],
        ),
        p(
            "9.2 + 13.5: the pronounced softening of the first peak",
            &["9.2", "13.5"],
        ),
        p(
            "11.1 + 11.3: λ = −0.8 rises, λ = −1.2 liquefies",
            &["11.1", "11.3"],
        ),
        p("11.2: the isochoric plateau", &["11.2"]),
        p("10.5: higher Rn converts to unbonded", &["10.5"]),
        p("16.5: domain C (both bonds in compression)", &["16.5"]),
        p("17.1: the cell 45° in domain C", &["17.1"]),
        p(
            "16.6: domain B (bond 1 compression, then bond 2 traction)",
            &["16.6"],
        ),
        p("17.2: the cells 47°, 49°, 53° in domain B", &["17.2"]),
        p(
            "19.4 + 21.1: bond 1 of 53.5° and 49° fails in compression",
            &["19.4", "21.1"],
        ),
        p(
            "9.3: the larger contractancy of the bonded specimen",
            &["9.3"],
        ),
    ]
}

fn report(c: &Config) {
    let coarse = read_complete(c, "coarse");
    let refined = read_complete(c, "refine");
    let verified = read_complete(c, "verify");
    let costs = read_costs(c);
    let figures = c.docs.join("figures");
    if let Err(e) = std::fs::create_dir_all(&figures) {
        fail(e);
    }
    let text = search::report(&coarse, &refined, &verified, &costs);
    let md = c.docs.join("search.md");
    if let Err(e) = std::fs::write(&md, text) {
        fail(e);
    }
    println!("wrote {}", md.display());
    let all: Vec<Row> = coarse.iter().chain(&refined).cloned().collect();
    let map = figures.join("search-map.svg");
    let best = search::ranked(&verified).first().map(|r| r.set);
    let before = ParamSet::BEFORE;
    let mut marks = vec![(
        before.alpha0,
        before.kt_kn,
        "the paper scenes before the search",
    )];
    let mut named = vec![(before, "the paper scenes before the search")];
    if let Some(b) = best.filter(|b| *b != before) {
        marks.push((b.alpha0, b.kt_kn, "the best set at 360 directions"));
        named.push((b, "the best set at 360 directions"));
    }
    search::draw_map(
        &map,
        "The search: where each statement holds over (α0, kt/kn), coarse grid at 180 directions",
        &coarse,
        &map_panels(),
        &marks,
    )
    .unwrap_or_else(|e| fail(e));
    println!("wrote {}", map.display());
    let par = figures.join("search-pareto.svg");
    search::draw_pareto(
        &par,
        "The search: statements on the specimen against statements on the cells (every set at 180 directions; the Pareto front in red)",
        &all,
        &verified,
        &named,
    )
    .unwrap_or_else(|e| fail(e));
    println!("wrote {}", par.display());
}

fn check(c: &Config) {
    let set: Vec<(String, String)> = [
        ("fabric.directions".to_string(), c.directions.to_string()),
        ("numerics.threads".to_string(), "1".to_string()),
    ]
    .into_iter()
    .chain(c.sets.iter().cloned())
    .collect();
    let runs = Runs::simulate(&c.scenes, &set, None).unwrap_or_else(|e| fail(e));
    let v = statements::check(&runs);
    print!("{}", statements::table(&v));
    let t = Tally::of(&v);
    println!(
        "\n{} statements: {} yes, {} partly, {} no, {} untestable",
        STATEMENTS.len(),
        t.yes,
        t.partly,
        t.no,
        t.untestable
    );
}

fn main() {
    let c = parse();
    let stop = Arc::new(AtomicBool::new(false));
    {
        let s = Arc::clone(&stop);
        let _ = ctrlc::set_handler(move || {
            if s.swap(true, Ordering::SeqCst) {
                std::process::exit(130);
            }
            eprintln!("paper_search: stopping after the sets under way (Ctrl-C again to quit now)");
        });
    }
    if let Err(e) = std::fs::create_dir_all(&c.out) {
        fail(e);
    }
    let mut stages = Vec::new();
    for s in &c.stages {
        if s == "all" {
            stages.extend(["coarse", "refine", "verify", "report"].map(String::from));
        } else {
            stages.push(s.clone());
        }
    }
    for s in &stages {
        match s.as_str() {
            "coarse" => {
                stage(
                    &c,
                    "coarse",
                    &Grid::coarse().sets(),
                    SEARCH_DIRECTIONS,
                    &stop,
                );
            }
            "refine" => {
                let coarse = read_complete(&c, "coarse");
                let done: Vec<ParamSet> = coarse.iter().map(|r| r.set).collect();
                let sets = search::refine(&centres(&coarse), &done);
                stage(&c, "refine", &sets, SEARCH_DIRECTIONS, &stop);
            }
            "verify" => {
                let coarse = read_complete(&c, "coarse");
                let refined = read_complete(&c, "refine");
                let sets = verify_sets(&coarse, &refined);
                stage(&c, "verify", &sets, VERIFY_DIRECTIONS, &stop);
            }
            "report" => report(&c),
            "check" => check(&c),
            _ => usage(),
        }
    }
}
