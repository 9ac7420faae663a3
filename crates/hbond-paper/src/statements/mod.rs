//! The statements of the paper about its Figs. 9 to 21, each a predicate
//! on the seven paper runs: the rows of `docs/paper.md`, in its order and
//! with its numbers (9.1 to 21.2).
//!
//! A check reads the runs through the [`analysis`](hbond_figures::analysis) module
//! (peaks, onsets, rates, jumps, the failure sequence of a cell, the
//! domains) and returns a [`Verdict`]. The thresholds say what the words
//! of the paper mean here ("a higher peak": 20 % above the unbonded peak;
//! "coincides": within 0.1 % of ε1), and each check's comment says what
//! makes it `Yes` and what only `Partly`. The verdicts of `docs/paper.md`
//! are these checks on the paper scenes (a test holds the two together),
//! and the search of the parameter space ([`crate::search`]) counts them.
//!
//! The cells of the paper (45°, 47°, 49°, 53°, 53.5°, 55°, 71°) are the
//! orientations of the fabric nearest to them ([`Run::orientation`](crate::Run::orientation)), so
//! that the checks also run on coarser fabrics than the paper's 360
//! directions.
//!
//! This module owns the statements ([`STATEMENTS`]), their verdicts and
//! tallies, and their codes in a search file; the checks themselves are
//! private: `measure` (what the checks share), `specimen_checks`
//! (Figs. 9–15) and `cell_checks` (Figs. 16–21).

mod cell_checks;
mod measure;
mod specimen_checks;

use crate::Runs;
use cell_checks::*;
use specimen_checks::*;

/// The verdict of one statement on a set of runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Verdict {
    /// hbond shows what the paper says, within the thresholds of the check.
    Yes,
    /// A part of the statement holds (the check says which).
    Partly,
    /// The statement does not hold.
    No,
    /// Too vague to test: `docs/paper.md` keeps a written verdict, and the
    /// counts list it apart.
    Untestable,
}

impl Verdict {
    /// Every verdict, in the order of the counts.
    pub const ALL: [Verdict; 4] = [
        Verdict::Yes,
        Verdict::Partly,
        Verdict::No,
        Verdict::Untestable,
    ];

    /// The word of `docs/paper.md`: `yes`, `partly`, `no`, `untestable`.
    pub fn as_str(self) -> &'static str {
        match self {
            Verdict::Yes => "yes",
            Verdict::Partly => "partly",
            Verdict::No => "no",
            Verdict::Untestable => "untestable",
        }
    }

    /// One letter, for a compact code of every verdict: `y`, `p`, `n`, `u`.
    pub fn letter(self) -> char {
        match self {
            Verdict::Yes => 'y',
            Verdict::Partly => 'p',
            Verdict::No => 'n',
            Verdict::Untestable => 'u',
        }
    }

    /// The verdict of a [`letter`](Verdict::letter).
    pub fn from_letter(c: char) -> Option<Verdict> {
        Verdict::ALL.into_iter().find(|v| v.letter() == c)
    }

    /// `Yes` if `yes`, else `Partly` if `partly`, else `No`.
    pub fn grade(yes: bool, partly: bool) -> Verdict {
        if yes {
            Verdict::Yes
        } else if partly {
            Verdict::Partly
        } else {
            Verdict::No
        }
    }

    /// `Yes` if all of `n` parts hold, `Partly` if some do, `No` if none.
    pub fn of_parts(holding: usize, n: usize) -> Verdict {
        Verdict::grade(holding == n, holding > 0)
    }
}

/// What a statement is about: the two objectives of the search.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Scale {
    /// The specimen (Figs. 9 to 15): stresses, strains, failure ratio and
    /// rate.
    Specimen,
    /// The cells (Figs. 16 to 21): the failure maps and domains, the
    /// tracked cells.
    Cells,
}

/// One statement of the paper and its check.
#[derive(Clone, Copy, Debug)]
pub struct Statement {
    /// Its number in `docs/paper.md`: the figure, a dot, the rank.
    pub id: &'static str,
    /// What it is about.
    pub scale: Scale,
    /// The paper's words, shortened.
    pub text: &'static str,
    /// The predicate on the seven runs.
    pub check: fn(&Runs) -> Verdict,
}

impl Statement {
    /// Whether the statement has a check (not a written verdict).
    pub fn testable(&self) -> bool {
        !std::ptr::fn_addr_eq(self.check, untestable as fn(&Runs) -> Verdict)
    }
}

/// How many statements have each verdict.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Tally {
    /// Reproduced.
    pub yes: usize,
    /// Partly reproduced.
    pub partly: usize,
    /// Not reproduced.
    pub no: usize,
    /// Not testable (a written verdict).
    pub untestable: usize,
}

impl Tally {
    /// The counts of `verdicts`.
    pub fn of(verdicts: &[Verdict]) -> Tally {
        let n = |v: Verdict| verdicts.iter().filter(|&&x| x == v).count();
        Tally {
            yes: n(Verdict::Yes),
            partly: n(Verdict::Partly),
            no: n(Verdict::No),
            untestable: n(Verdict::Untestable),
        }
    }
}

/// Check every statement on the runs, in the order of [`STATEMENTS`].
pub fn check(runs: &Runs) -> Vec<Verdict> {
    STATEMENTS.iter().map(|s| (s.check)(runs)).collect()
}

/// The verdicts as one letter each ([`Verdict::letter`]), in the order of
/// [`STATEMENTS`].
pub fn code(verdicts: &[Verdict]) -> String {
    verdicts.iter().map(|v| v.letter()).collect()
}

/// The verdicts of a [`code`]; `None` if a letter is not a verdict's or
/// the length is not that of [`STATEMENTS`].
pub fn decode(code: &str) -> Option<Vec<Verdict>> {
    let v: Option<Vec<Verdict>> = code.chars().map(Verdict::from_letter).collect();
    v.filter(|v| v.len() == STATEMENTS.len())
}

/// The index of statement `id` in [`STATEMENTS`].
pub fn index(id: &str) -> Option<usize> {
    STATEMENTS.iter().position(|s| s.id == id)
}

/// The verdicts as a Markdown table: number, the paper's words, verdict.
pub fn table(verdicts: &[Verdict]) -> String {
    let mut s = String::from("| # | paper | verdict |\n| --- | --- | --- |\n");
    for (st, v) in STATEMENTS.iter().zip(verdicts) {
        s.push_str(&format!("| {} | {} | {} |\n", st.id, st.text, v.as_str()));
    }
    s
}

/// A statement about the specimen.
const fn specimen(id: &'static str, text: &'static str, check: fn(&Runs) -> Verdict) -> Statement {
    Statement {
        id,
        scale: Scale::Specimen,
        text,
        check,
    }
}

/// A statement about the cells.
const fn cells(id: &'static str, text: &'static str, check: fn(&Runs) -> Verdict) -> Statement {
    Statement {
        id,
        scale: Scale::Cells,
        text,
        check,
    }
}

/// Every statement of `docs/paper.md`, in its order.
pub const STATEMENTS: [Statement; 53] = [
    specimen("9.1", "a higher stress peak occurs for the cemented specimen", s9_1),
    specimen("9.2", "followed by a more pronounced softening behavior", s9_2),
    specimen("9.3", "larger contractancy develops at small strains for the cemented specimen", s9_3),
    specimen("9.4", "the deviatoric stress curve exhibits two peaks", s9_4),
    specimen("9.5", "the first stress peak stems from an intense bond failure activity", s9_5),
    specimen("9.6", "some H-cells were in traction regime at failure … contact opening … stress decrease", s9_6),
    specimen("9.7", "the specimen evolves as the unbonded specimen: a second stress peak … softening", s9_7),
    specimen("10.1", "the increase in shear strength leads to an increase in the first peak stress", s10_1),
    specimen("10.2", "the failure of bond in shear occurs first, and affects … traction … change of stiffness", s10_2),
    specimen("10.3", "the increase in shear strength delays the bond failure in shear, and … in traction", s10_3),
    specimen("10.4", "the traction and compression strengths mainly affect the loading sequence …", untestable),
    specimen("10.5", "the increase in the traction strength makes the bonded specimen convert into an unbonded specimen", s10_5),
    specimen("10.6", "the increasing bond strength contributes to an increase in this peak stress", s10_6),
    specimen("11.1", "λ = −0.8: the deviatoric stress increases continuously", s11_1),
    specimen("11.2", "λ = −1: the deviatoric stress increases until it reaches a plateau", s11_2),
    specimen("11.3", "λ = −1.2: increases at first and then decreases … static liquefaction", s11_3),
    specimen("11.4", "the ordering of the three paths", s11_4),
    specimen("12.1", "the bonds fail in compression regime first, whatever the volumetric strain regime", s12_1),
    specimen("12.2", "this is all the more noticeable when the volumetric strain regime is contractant", s12_2),
    specimen("12.3", "then, the contacts behaving in a traction regime fail", s12_3),
    specimen("13.1", "the peak of the bond failure rate coincides with the peak stress", s13_1),
    specimen("13.2", "… and is followed by a sharp, subsequent decrease", s13_2),
    specimen("13.3", "the first peak (point A) corresponds to … compressive failure … no important effect", s13_3),
    specimen("13.4", "point B … nearly corresponds to the peak stress … tensile failure … massively", s13_4),
    specimen("13.5", "as the bonds break in traction … H-cells vanish … a noticeable softening", s13_5),
    specimen("14.1", "the bond failure ratio increases with two different regimes", s14_1),
    specimen("14.2", "A–B: compressive failure regime; B–D: shear and traction failure regime", s14_2),
    specimen("14.3", "Fig. 14b: the tensile failures take place massively at B", s14_3),
    specimen("15.1", "a strong contractancy followed with a quick volume change … massive bond failure", s15_1),
    specimen("15.2", "the lateral strain ε2 is first in compression and then gradually evolves into extension", s15_2),
    specimen("15.3", "a transition along some H-cell directions from a compression regime to a traction regime", s15_3),
    specimen("15.4", "the subsequent contact opening results in a sharp increase in the lateral strain", s15_4),
    cells("16.1", "whatever the bond category, the bonds break in compression regime first", s16_1),
    cells("16.2", "then, the bonds 2 break in a traction regime", s16_2),
    cells("16.3", "bonds start failing in shear and in traction (in that order)", s16_3),
    cells("16.4", "domain A: failure of bond 1 in shear and failure of bond 2 in traction", s16_4),
    cells("16.5", "domain C: both bond 1 and bond 2 experience failure in a compression regime", s16_5),
    cells("16.6", "domain B: failure of bond 1 in compression … making bond 2 break earlier in traction", s16_6),
    cells("17.1", "45°: the failure of bonds in compression as shown in the domain C", s17_1),
    cells("17.2", "47°, 49°, 53°: bond 1 in compression first and then bond 2 in traction (domain B)", s17_2),
    cells("17.3", "55°, 71°: dominated by the failure of bond 2 in a traction regime (domain A)", s17_3),
    cells("18.1", "53.5°: the H-cell is in compression first, whatever the meso-strain", s18_1),
    cells("18.2", "53.5°: εn goes from compression to extension, while εt is still in compression", s18_2),
    cells("19.1", "53.5°: the normal contact forces (Fn1, Fn2) are in compression first", s19_1),
    cells("19.2", "53.5°: εn takes negative values … Fn2 becomes a traction force", s19_2),
    cells("19.3", "53.5°: the normal contact force Fn1 remains in compression", s19_3),
    cells("19.4", "53.5°: Fn1 reaches the compression strength limit, causing the failure of bond 1", s19_4),
    cells("19.5", "53.5°: the residual contact law is activated and Ft1 reaches the Mohr-Coulomb limit", s19_5),
    cells("19.6", "53.5°: the H-cell meso-stress vanishes once the bond 2 brakes in traction", s19_6),
    cells("20.1", "49°: the H-cell is in contraction first along both axial and lateral directions", s20_1),
    cells("20.2", "49°: εn gradually decreases and reaches an extension regime", s20_2),
    cells("21.1", "49°: Fn1 reaches first the compression strength limit, making bond 1 fail", s21_1),
    cells("21.2", "49°: Fn2 evolves from compression to traction until the bond fails", s21_2),
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_statements_are_those_of_docs_paper_md_in_order() {
        let ids: Vec<&str> = STATEMENTS.iter().map(|s| s.id).collect();
        let mut expected = Vec::new();
        for (fig, n) in [
            (9, 7),
            (10, 6),
            (11, 4),
            (12, 3),
            (13, 5),
            (14, 3),
            (15, 4),
            (16, 6),
            (17, 3),
            (18, 2),
            (19, 6),
            (20, 2),
            (21, 2),
        ] {
            for i in 1..=n {
                expected.push(format!("{fig}.{i}"));
            }
        }
        assert_eq!(ids, expected);
        let cells = STATEMENTS
            .iter()
            .filter(|s| s.scale == Scale::Cells)
            .count();
        assert_eq!(cells, 21);
        assert_eq!(index("16.5"), Some(36));
    }

    #[test]
    fn verdicts_round_trip_through_their_code() {
        let v: Vec<Verdict> = (0..53).map(|i| Verdict::ALL[i % 4]).collect();
        let c = code(&v);
        assert_eq!(c.len(), 53);
        assert_eq!(decode(&c), Some(v.clone()));
        assert_eq!(decode("yy"), None);
        assert_eq!(decode(&c.replace('y', "x")), None);
        assert_eq!(
            Tally::of(&v),
            Tally {
                yes: 14,
                partly: 13,
                no: 13,
                untestable: 13
            }
        );
        assert_eq!(Verdict::of_parts(2, 2), Verdict::Yes);
        assert_eq!(Verdict::of_parts(1, 2), Verdict::Partly);
        assert_eq!(Verdict::of_parts(0, 3), Verdict::No);
    }
}
