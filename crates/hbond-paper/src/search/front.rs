//! The analysis of the rows of a search: their ranking by score
//! ([`ranked`]), the Pareto front of the statements on the specimen against
//! those on the cells ([`pareto`]), the statements a choice of parameters
//! decides ([`contested`]) and the best row that reproduces a statement
//! ([`best_with`]).

use super::file::Row;
use crate::statements::{Scale, Verdict, STATEMENTS};

/// The rows in order of score (best first; the order of the grid between
/// equal scores).
pub fn ranked(rows: &[Row]) -> Vec<&Row> {
    let mut v: Vec<&Row> = rows.iter().filter(|r| r.error.is_none()).collect();
    v.sort_by_key(|r| std::cmp::Reverse(r.score()));
    v
}

/// The Pareto front of the statements on the specimen against those on the
/// cells: the rows no other row beats on both (at least as many of each,
/// more of one), one per pair of counts (the best score, then the first),
/// by decreasing specimen count.
pub fn pareto(rows: &[Row]) -> Vec<&Row> {
    let obj = |r: &Row| (r.yes_on(Scale::Specimen), r.yes_on(Scale::Cells));
    let ok: Vec<&Row> = ranked(rows);
    let mut front: Vec<&Row> = Vec::new();
    for r in &ok {
        let (a, b) = obj(r);
        let dominated = ok.iter().any(|o| {
            let (x, y) = obj(o);
            x >= a && y >= b && (x > a || y > b)
        });
        if !dominated && !front.iter().any(|f| obj(f) == (a, b)) {
            front.push(r);
        }
    }
    front.sort_by_key(|r| std::cmp::Reverse(obj(r)));
    front
}

/// The statements whose verdict is not the same on every row: the ones a
/// choice of parameters decides.
pub fn contested(rows: &[Row]) -> Vec<usize> {
    let ok = ranked(rows);
    (0..STATEMENTS.len())
        .filter(|&i| {
            let first = ok.first().map(|r| r.verdicts[i]);
            ok.iter().any(|r| Some(r.verdicts[i]) != first)
        })
        .collect()
}

/// How many rows reproduce statement `i`, and the largest number of
/// statements reproduced by a row that reproduces it.
pub fn best_with(rows: &[Row], i: usize) -> (usize, Option<&Row>) {
    let ok = ranked(rows);
    let with: Vec<&&Row> = ok
        .iter()
        .filter(|r| r.verdicts[i] == Verdict::Yes)
        .collect();
    (with.len(), with.first().map(|r| **r))
}
