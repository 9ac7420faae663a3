//! The report of a study (`docs/paper/search.md`): the Markdown tables of
//! rows and of statements reproduced together, the cost of each stage
//! ([`Cost`]) and the whole document ([`report`]).

use super::file::Row;
use super::front::{best_with, pareto, ranked};
use super::grid::{short, ParamSet};
use super::runner::duration;
use crate::statements::{Scale, Verdict, STATEMENTS};
use std::collections::HashSet;
use std::fmt::Write as _;

/// The Markdown table of rows: the set, the counts and the verdicts of the
/// `ids`.
pub fn rows_table(rows: &[&Row], ids: &[&str]) -> String {
    let mut s =
        String::from("| α0 [°] | kt/kn | knb/knp | g | volume | yes | partly | specimen | cells |");
    for id in ids {
        let _ = write!(s, " {id} |");
    }
    s.push_str("\n| ---: | ---: | ---: | ---: | --- | ---: | ---: | ---: | ---: |");
    for _ in ids {
        s.push_str(" --- |");
    }
    s.push('\n');
    for r in rows {
        let t = r.tally();
        let p = &r.set;
        let _ = write!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            short(p.alpha0),
            short(p.kt_kn),
            short(p.knb_knp),
            u8::from(p.g),
            p.volume.as_str(),
            t.yes,
            t.partly,
            r.yes_on(Scale::Specimen),
            r.yes_on(Scale::Cells)
        );
        for id in ids {
            let v = r.verdict(id).map_or("?", Verdict::as_str);
            let _ = write!(s, " {v} |");
        }
        s.push('\n');
    }
    s
}

/// How many rows reproduce both statement `a` and statement `b`.
pub fn together(rows: &[Row], a: &str, b: &str) -> usize {
    ranked(rows)
        .iter()
        .filter(|r| r.verdict(a) == Some(Verdict::Yes) && r.verdict(b) == Some(Verdict::Yes))
        .count()
}

/// The Markdown table of [`together`]: a row per statement of `rows_ids`,
/// a column per statement of `cols_ids`; the first column counts the rows
/// that reproduce the row's statement.
pub fn together_table(rows: &[Row], rows_ids: &[&str], cols_ids: &[&str]) -> String {
    let mut s = String::from("| | alone |");
    for c in cols_ids {
        let _ = write!(s, " {c} |");
    }
    s.push_str("\n| --- | ---: |");
    for _ in cols_ids {
        s.push_str(" ---: |");
    }
    s.push('\n');
    let _ = write!(s, "| alone | |");
    for c in cols_ids {
        let _ = write!(s, " {} |", together(rows, c, c));
    }
    s.push('\n');
    for r in rows_ids {
        let _ = write!(s, "| {r} | {} |", together(rows, r, r));
        for c in cols_ids {
            let _ = write!(s, " {} |", together(rows, r, c));
        }
        s.push('\n');
    }
    s
}

/// Wall time and size of one stage of a study.
#[derive(Clone, Debug, PartialEq)]
pub struct Cost {
    /// The stage.
    pub stage: String,
    /// Its parameter sets.
    pub sets: usize,
    /// Its runs (seven per set, less the unbonded runs shared).
    pub runs: usize,
    /// Directions of the runs.
    pub directions: usize,
    /// Wall time \[s\] (of the calls that ran it).
    pub wall_s: f64,
}

/// The runs of a set of sets: six per set, plus one unbonded run per
/// (α0, `kt/kn`, `g`, volume).
pub fn runs_of(sets: &[ParamSet]) -> usize {
    let u: HashSet<String> = sets.iter().map(ParamSet::unbonded_key).collect();
    6 * sets.len() + u.len()
}

/// The report of a study: the search file rows of each stage, and their
/// costs.
pub fn report(coarse: &[Row], refined: &[Row], verified: &[Row], costs: &[Cost]) -> String {
    let mut s = String::from(
        "# The search of the parameter space\n\nWritten by `./scripts/paper-search` \
         (`crates/hbond-paper/examples/paper_search.rs`, `crates/hbond-paper/src/search/`); \
         `docs/paper.md` discusses it. Each set runs the seven paper scenes and checks the 53 \
         statements of `docs/paper.md` (`crates/hbond-paper/src/statements/`); \
         \"yes\" counts the statements reproduced, \"specimen\" and \"cells\" those of Figs. 9–15 \
         and of Figs. 16–21.\n",
    );
    s.push_str("\n## Cost\n\n| stage | sets | runs | directions | wall time |\n| --- | ---: | ---: | ---: | ---: |\n");
    for c in costs {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} |",
            c.stage,
            c.sets,
            c.runs,
            c.directions,
            duration(c.wall_s)
        );
    }
    let all: Vec<Row> = coarse.iter().chain(refined).cloned().collect();
    let ids: Vec<&str> = [
        "9.4", "9.7", "11.2", "10.5", "16.5", "16.6", "17.1", "17.2", "19.4", "21.1",
    ]
    .to_vec();
    s.push_str("\n## Best sets at 360 directions\n\n");
    let v = ranked(verified);
    s.push_str(&rows_table(&v, &ids));
    s.push_str("\n## Best sets of the search (180 directions)\n\n");
    let r = ranked(&all);
    s.push_str(&rows_table(&r[..r.len().min(20)], &ids));
    s.push_str(
        "\n## Pareto front: statements on the specimen against the cells (180 directions)\n\n",
    );
    s.push_str(&rows_table(&pareto(&all), &ids));
    s.push_str(
        "\n## Statements reproduced together (sets of the coarse and the fine grids, 180 directions)\n\n",
    );
    s.push_str(&together_table(
        &all,
        &["9.2", "9.3", "9.4", "9.7", "11.1", "11.2", "13.5"],
        &["16.5", "16.6", "17.1", "17.2", "19.4", "19.5", "21.1"],
    ));
    s.push_str("\n## Each statement: how many sets reproduce it, and the best of them\n\n");
    s.push_str("| # | paper | sets (of ");
    let _ = write!(
        s,
        "{}) | best set with it | its yes |\n| --- | --- | ---: | --- | ---: |\n",
        r.len()
    );
    for (i, st) in STATEMENTS.iter().enumerate() {
        let (n, best) = best_with(&all, i);
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} |",
            st.id,
            st.text,
            n,
            best.map_or("none".into(), |b| b.set.label()),
            best.map_or("–".into(), |b| b.score().0.to_string())
        );
    }
    s
}
