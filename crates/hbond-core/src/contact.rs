//! Contact states, failure modes and the contact law (docs/theory.md §3–4).
//!
//! A contact is a closed set of states (§3.3): [`ContactState::Bonded`] (the
//! particle–bond–particle triad, eqs. 3–4 of the paper, docs/theory.md
//! eq. (11): stiffness `kn = knp·knb/(2knb + knp)`), [`ContactState::Broken`]
//! (an unbonded grain contact, `kn' = knp/2` by eq. (12), compressive and
//! frictional, eqs. (14)–(15)) and [`ContactState::Open`] (no force). The
//! incremental law is eq. (13), the rotation-constraint flag `g` eq. (16).
//! Bonds fail in one of three [`FailureMode`]s (§4, eqs. (17)–(21)).

use crate::params::{Envelope, Material, Scheme};
use serde::{Deserialize, Serialize};

/// Direction of sliding `ξ = ±1` of a Broken contact at the Coulomb limit.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Slip {
    /// Below the Coulomb limit: the tangential force is elastic.
    Stick,
    /// Sliding with `Ft = +μ Fn`.
    Positive,
    /// Sliding with `Ft = −μ Fn`.
    Negative,
}

impl Slip {
    /// `ξ`: +1, −1, or 0 when sticking.
    #[inline]
    pub fn xi(self) -> f64 {
        match self {
            Slip::Stick => 0.0,
            Slip::Positive => 1.0,
            Slip::Negative => -1.0,
        }
    }
}

/// The state of one contact of a cell.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum ContactState {
    /// Intact bond: linear elastic in both directions, carries tension, never slides.
    Bonded,
    /// Bond broken (or never bonded): compressive only, elasto-frictional.
    /// Contact 2 carries no tangential force and is always [`Slip::Stick`].
    Broken(Slip),
    /// No contact, no force. A cell with an Open contact is collapsed.
    Open,
}

impl ContactState {
    /// The name used in `cells.csv`: `bonded`, `broken`, `sliding` or `open`.
    pub fn as_str(self) -> &'static str {
        match self {
            ContactState::Bonded => "bonded",
            ContactState::Broken(Slip::Stick) => "broken",
            ContactState::Broken(_) => "sliding",
            ContactState::Open => "open",
        }
    }

    /// True for a sliding Broken contact.
    #[inline]
    pub fn is_sliding(self) -> bool {
        matches!(self, ContactState::Broken(Slip::Positive | Slip::Negative))
    }
}

/// How a bond failed (docs/theory.md §4, eqs. (17)–(19)).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FailureMode {
    /// `Fn ≥ Rnc`: the contact stays, Broken, with the zero-force length `d0 = d + Fn/kn'`.
    Compression,
    /// `Fn ≤ −Rnt`: the contact opens at once; its cell collapses.
    Traction,
    /// `|Ft| ≥ Rs` (contact 1 only): Broken if `Fn > 0`, else Open.
    Shear,
}

impl FailureMode {
    /// All modes, in the order of the output columns.
    pub const ALL: [FailureMode; 3] = [
        FailureMode::Compression,
        FailureMode::Traction,
        FailureMode::Shear,
    ];

    /// `compression`, `traction` or `shear`.
    pub fn as_str(self) -> &'static str {
        match self {
            FailureMode::Compression => "compression",
            FailureMode::Traction => "traction",
            FailureMode::Shear => "shear",
        }
    }

    /// Index in [`FailureMode::ALL`].
    #[inline]
    pub fn index(self) -> usize {
        self as usize
    }
}

/// The contact law and cell constants, precomputed from a [`Material`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactLaw {
    /// Grain radius `r`.
    pub radius: f64,
    /// Bonded normal stiffness `kn` (paper eq. 3, docs/theory.md eq. (11)); equals
    /// `kn_broken` for an unbonded specimen.
    pub kn_bonded: f64,
    /// Bonded tangential stiffness `kt` (paper eq. 4, docs/theory.md eq. (11)).
    pub kt_bonded: f64,
    /// Unbonded normal stiffness `kn' = knp/2` (paper eq. 7, docs/theory.md eq. (12)).
    pub kn_broken: f64,
    /// Unbonded tangential stiffness `kt' = ktp/2` (paper eq. 8, docs/theory.md eq. (12)).
    pub kt_broken: f64,
    /// Friction coefficient `μ = tan φ`.
    pub mu: f64,
    /// The rotation-constraint flag `g` (1 or 0) of docs/theory.md §3.4, eq. (16).
    pub g: f64,
    /// Compressive strength `Rnc` (may be infinite).
    pub rnc: f64,
    /// Tensile strength magnitude `Rnt`.
    pub rnt: f64,
    /// Shear strength `Rs`.
    pub rs: f64,
    /// Whether contacts start Bonded.
    pub bonded: bool,
    /// The failure criterion of contact 1's bond (docs/theory.md §13.4).
    pub envelope: Envelope,
    /// Event location or plain stepping.
    pub scheme: Scheme,
    /// Cap on the located events per increment.
    pub max_events: usize,
    /// Re-contact of collapsed cells.
    pub recontact: bool,
    /// Equilibrium corrections after each increment (0: the one-shot scheme of
    /// docs/theory.md §5.2; see §10.1).
    pub corrections: usize,
}

impl ContactLaw {
    /// Build the law of a validated material.
    pub fn new(m: &Material, scheme: Scheme, max_events: usize, recontact: bool) -> Self {
        Self::with_corrections(m, scheme, max_events, recontact, 8)
    }

    /// As [`ContactLaw::new`], with `corrections` equilibrium corrections per increment.
    pub fn with_corrections(
        m: &Material,
        scheme: Scheme,
        max_events: usize,
        recontact: bool,
        corrections: usize,
    ) -> Self {
        let knp = m.particle_stiffness.normal;
        let ktp = m.particle_stiffness.tangential;
        let (kn_b, kt_b, rnc, rnt, rs) = match &m.bond {
            Some(b) => (
                series(knp, b.stiffness.normal),
                series(ktp, b.stiffness.tangential),
                b.strength.compression,
                b.strength.traction,
                b.strength.shear,
            ),
            None => (
                knp / 2.0,
                ktp / 2.0,
                f64::INFINITY,
                f64::INFINITY,
                f64::INFINITY,
            ),
        };
        ContactLaw {
            radius: m.radius,
            kn_bonded: kn_b,
            kt_bonded: kt_b,
            kn_broken: knp / 2.0,
            kt_broken: ktp / 2.0,
            mu: m.friction_angle_deg.to_radians().tan(),
            g: if m.rotation_constraint { 1.0 } else { 0.0 },
            rnc,
            rnt,
            rs,
            bonded: m.bond.is_some(),
            envelope: m.bond.map_or(Envelope::Independent, |b| b.envelope),
            scheme,
            max_events,
            recontact,
            corrections,
        }
    }

    /// Normal and tangential stiffness of a contact in `state`.
    #[inline]
    pub fn stiffness(&self, state: ContactState) -> (f64, f64) {
        match state {
            ContactState::Bonded => (self.kn_bonded, self.kt_bonded),
            ContactState::Broken(_) => (self.kn_broken, self.kt_broken),
            ContactState::Open => (0.0, 0.0),
        }
    }
}

/// Stiffness of the triad particle–bond–particle in series (paper eqs. 3–4,
/// docs/theory.md eq. (11)):
/// `kp·kb / (2 kb + kp)`.
#[inline]
pub fn series(kp: f64, kb: f64) -> f64 {
    kp * kb / (2.0 * kb + kp)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_material_bond_is_softer_than_broken_contact() {
        // docs/theory.md §3.1, eqs. (11)–(12): knb = knp gives kn = knp/3 < kn' = knp/2.
        let m = Material::default();
        let law = ContactLaw::new(&m, Scheme::Event, 16, true);
        approx::assert_relative_eq!(law.kn_bonded, 2.0e8 / 3.0, max_relative = 1e-15);
        approx::assert_relative_eq!(law.kn_broken, 1.0e8, max_relative = 1e-15);
        approx::assert_relative_eq!(law.kt_bonded, 2.4e8 / 3.0, max_relative = 1e-15);
    }

    #[test]
    fn infinitely_stiff_bond_gives_the_unbonded_stiffness() {
        approx::assert_relative_eq!(series(2.0, 1e300), 1.0, max_relative = 1e-12);
    }

    #[test]
    fn state_names() {
        assert_eq!(ContactState::Broken(Slip::Negative).as_str(), "sliding");
        assert_eq!(ContactState::Broken(Slip::Stick).as_str(), "broken");
        assert_eq!(FailureMode::Shear.as_str(), "shear");
    }
}
