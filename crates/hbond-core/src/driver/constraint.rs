//! The constraint rows of a step (docs/theory.md §9.4, eqs. (50)–(53)):
//! [`Constraint`], its right-hand side [`Rhs`], and the rows each stage
//! resolves to at each step ([`Stage::constraints`]).

use crate::params::{Amplitude, Component, Lateral, Stage};

/// The right-hand side of one [`Constraint`] row over one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Rhs {
    /// A kinematic row (no stress term): `Σ b δε = increment` over the
    /// step. On a row with a stress term: `Σ a σ + Σ b ε` changes by
    /// `increment` over the step.
    Increment(f64),
    /// A row with a stress term: `Σ a σ + Σ b ε = c` at the end of the
    /// step. `c` goes from `begin` to `end` over the step (eq. (50)); a cut
    /// step splits it at the midpoint. On a kinematic row: `Σ b ε = end`.
    Target {
        /// `c` at the start of the step.
        begin: f64,
        /// `c` at its end.
        end: f64,
    },
}

/// One linear constraint row of a step (docs/theory.md §9.4, eqs.
/// (52)–(53)): `Σ aᵢ σᵢ + Σ bᵢ εᵢ = c`, over the components 11, 22, 12.
///
/// A step has three rows. Strain control of a component (`b = e_j`, an
/// [`Rhs::Increment`]), stress control (`a = e_j`, an [`Rhs::Target`]),
/// the proportional path `δε22 = λ δε11` (two strain rows), the isochoric
/// `δε11 + δε22 = 0` and a constant `p` (`a = (½, ½, 0)`) are all rows.
/// The driver eliminates the kinematic rows (those without a stress term)
/// and solves the others by Newton with the macro tangent.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Constraint {
    /// The stress coefficients `a` (11, 22, 12).
    pub stress: [f64; 3],
    /// The strain coefficients `b` (11, 22, 12).
    pub strain: [f64; 3],
    /// The right-hand side `c`.
    pub rhs: Rhs,
}

const COMPONENTS: [&str; 3] = ["11", "22", "12"];

impl Constraint {
    /// Strain control of component `j`: `δεj = increment` over the step.
    pub fn strain(j: usize, increment: f64) -> Constraint {
        let mut b = [0.0; 3];
        b[j] = 1.0;
        Constraint {
            stress: [0.0; 3],
            strain: b,
            rhs: Rhs::Increment(increment),
        }
    }

    /// Stress control of component `j`: `σj` from `begin` to `end` over the step.
    pub fn stress(j: usize, begin: f64, end: f64) -> Constraint {
        let mut a = [0.0; 3];
        a[j] = 1.0;
        Constraint {
            stress: a,
            strain: [0.0; 3],
            rhs: Rhs::Target { begin, end },
        }
    }

    /// True for a row without a stress term.
    pub fn is_kinematic(&self) -> bool {
        self.stress == [0.0; 3]
    }

    /// The row over the first or the second half of its step: a strain
    /// increment halved, a target split at its midpoint.
    pub fn half(&self, second: bool) -> Constraint {
        let rhs = match self.rhs {
            Rhs::Increment(g) => Rhs::Increment(g * 0.5),
            Rhs::Target { begin, end } => {
                let mid = 0.5 * (begin + end);
                if second {
                    Rhs::Target { begin: mid, end }
                } else {
                    Rhs::Target { begin, end: mid }
                }
            }
        };
        Constraint { rhs, ..*self }
    }

    /// The row of a relaxation (docs/theory.md §9.5): kinematic rows
    /// frozen (no increment), targets kept.
    pub fn frozen(&self) -> Constraint {
        match self.rhs {
            Rhs::Increment(_) => Constraint {
                rhs: Rhs::Increment(0.0),
                ..*self
            },
            Rhs::Target { .. } => *self,
        }
    }

    /// The controlled quantity, for messages: `sigma22`, `p`, or the
    /// combination (`sigma11 - sigma22`, `sigma11 + 100000000 eps11`).
    pub fn label(&self) -> String {
        let unit = |v: &[f64; 3]| {
            let nz: Vec<usize> = (0..3).filter(|&i| v[i] != 0.0).collect();
            (nz.len() == 1 && v[nz[0]] == 1.0).then(|| nz[0])
        };
        if self.strain == [0.0; 3] {
            if let Some(j) = unit(&self.stress) {
                return format!("sigma{}", COMPONENTS[j]);
            }
            if self.stress == [0.5, 0.5, 0.0] {
                return "p".into();
            }
        }
        if self.stress == [0.0; 3] {
            if let Some(j) = unit(&self.strain) {
                return format!("eps{}", COMPONENTS[j]);
            }
        }
        let mut out = String::new();
        for (name, v) in [("sigma", &self.stress), ("eps", &self.strain)] {
            for (j, c) in v.iter().enumerate() {
                if *c == 0.0 {
                    continue;
                }
                let sign = match (out.is_empty(), *c < 0.0) {
                    (true, false) => "",
                    (true, true) => "-",
                    (false, false) => " + ",
                    (false, true) => " - ",
                };
                let size = c.abs();
                let factor = if size == 1.0 {
                    String::new()
                } else {
                    format!("{size} ")
                };
                out.push_str(&format!("{sign}{factor}{name}{}", COMPONENTS[j]));
            }
        }
        out
    }
}

impl Stage {
    /// The three constraint rows of step `k` (1-based) of the stage,
    /// resolved against the stress `start` at the start of the stage
    /// (docs/theory.md §9.3–9.4). A stress target is ramped by eq. (50);
    /// a strain is added in equal increments.
    pub fn constraints(&self, k: usize, start: [f64; 3]) -> [Constraint; 3] {
        let steps = self.steps().max(1);
        let n = steps as f64;
        let t0 = k as f64 - 1.0;
        let ramp = |j: usize, end: f64| {
            Constraint::stress(
                j,
                start[j] + (end - start[j]) * t0 / steps as f64,
                start[j] + (end - start[j]) * k as f64 / steps as f64,
            )
        };
        let no_shear = Constraint::strain(2, 0.0);
        match self {
            Stage::Isotropic { pressure, .. } => [ramp(0, *pressure), ramp(1, *pressure), no_shear],
            Stage::Biaxial {
                lateral_stress,
                axial_strain,
                ..
            } => [
                Constraint::strain(0, axial_strain / n),
                ramp(1, *lateral_stress),
                no_shear,
            ],
            Stage::Proportional {
                lambda,
                axial_strain,
                ..
            } => [
                Constraint::strain(0, axial_strain / n),
                Constraint::strain(1, lambda * axial_strain / n),
                no_shear,
            ],
            Stage::General { e11, e22, e12, .. } => {
                let c = |j: usize, comp: &Option<Component>| match comp {
                    None => Constraint::strain(j, 0.0),
                    Some(Component::Strain(e)) => Constraint::strain(j, e / n),
                    Some(Component::Stress(s)) => ramp(j, *s),
                };
                [c(0, e11), c(1, e22), c(2, e12)]
            }
            Stage::Cyclic {
                control,
                lateral,
                steps_per_cycle,
                ..
            } => {
                let quarter = (steps_per_cycle / 4).max(1);
                let q = quarter as f64;
                // Position in the cycle: 1 ..= steps_per_cycle.
                let i = (k.max(1) - 1) % (4 * quarter) + 1;
                let axial = match (control.e11, control.s11) {
                    (Some(Amplitude { amplitude }), _) => {
                        let rising = i <= quarter || i > 3 * quarter;
                        Constraint::strain(
                            0,
                            if rising {
                                amplitude / q
                            } else {
                                -amplitude / q
                            },
                        )
                    }
                    (None, Some(Amplitude { amplitude })) => {
                        // The wave's fraction of A after position i: exactly
                        // 0 at the end of a cycle, so each cycle starts
                        // from the same target.
                        let w = |i: usize| {
                            let i = i as f64;
                            if i <= q {
                                i / q
                            } else if i <= 3.0 * q {
                                (2.0 * q - i) / q
                            } else {
                                (i - 4.0 * q) / q
                            }
                        };
                        Constraint::stress(
                            0,
                            start[0] + amplitude * w(i - 1),
                            start[0] + amplitude * w(i),
                        )
                    }
                    (None, None) => Constraint::strain(0, 0.0),
                };
                let side = match lateral {
                    Lateral::Stress => Constraint::stress(1, start[1], start[1]),
                    Lateral::Isochoric => Constraint {
                        stress: [0.0; 3],
                        strain: [1.0, 1.0, 0.0],
                        rhs: Rhs::Increment(0.0),
                    },
                };
                [axial, side, no_shear]
            }
            Stage::ConstantP { axial_strain, .. } => {
                let p = 0.5 * (start[0] + start[1]);
                [
                    Constraint::strain(0, axial_strain / n),
                    Constraint {
                        stress: [0.5, 0.5, 0.0],
                        strain: [0.0; 3],
                        rhs: Rhs::Target { begin: p, end: p },
                    },
                    no_shear,
                ]
            }
        }
    }
}
