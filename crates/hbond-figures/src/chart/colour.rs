//! The colours of the figures: a few named ones, a [`palette`] for
//! overlaid curves (and its [`pale`] shades) and one colour per failure
//! mode ([`ModeColours`]).

use hbond_core::FailureMode;
use plotters::prelude::*;

/// The font family of every text.
pub const FONT: &str = "sans-serif";
/// Near-black, for a single curve and a collapsed cell.
pub const INK: RGBColor = RGBColor(20, 20, 20);
/// Grey, for axes, frames and secondary marks.
pub const GREY: RGBColor = RGBColor(130, 130, 130);
/// Light grey, for an intact bond.
pub const LIGHT: RGBColor = RGBColor(200, 200, 200);
/// The bonded (cemented) specimen.
pub const BONDED: RGBColor = RGBColor(30, 30, 30);
/// The unbonded (reference) specimen.
pub const UNBONDED: RGBColor = RGBColor(120, 120, 120);
/// Blue.
pub const BLUE: RGBColor = RGBColor(30, 90, 200);
/// Red.
pub const RED: RGBColor = RGBColor(200, 40, 40);
/// Green.
pub const GREEN: RGBColor = RGBColor(20, 140, 60);
/// Orange.
pub const ORANGE: RGBColor = RGBColor(230, 130, 20);
/// Purple, for the bond strengths.
pub const PURPLE: RGBColor = RGBColor(150, 60, 160);

/// One colour per failure mode.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModeColours {
    /// Compression.
    pub compression: RGBColor,
    /// Traction.
    pub traction: RGBColor,
    /// Shear.
    pub shear: RGBColor,
}

impl ModeColours {
    /// The colour of `mode`.
    pub fn of(&self, mode: FailureMode) -> RGBColor {
        match mode {
            FailureMode::Compression => self.compression,
            FailureMode::Traction => self.traction,
            FailureMode::Shear => self.shear,
        }
    }

    /// `(mode, colour)` for the given modes, in that order.
    pub fn pairs(&self, modes: &[FailureMode]) -> Vec<(FailureMode, RGBColor)> {
        modes.iter().map(|&m| (m, self.of(m))).collect()
    }
}

/// The mode colours of every figure (those of the paper's Fig. 16):
/// compression green, shear light blue, traction red.
pub const MODES: ModeColours = ModeColours {
    compression: RGBColor(0, 110, 50),
    traction: RGBColor(215, 40, 40),
    shear: RGBColor(60, 160, 230),
};

/// The mode colours of the paper's Fig. 12: compression red, traction blue.
pub const MODES_FIG12: ModeColours = ModeColours {
    compression: RGBColor(215, 40, 40),
    traction: RGBColor(30, 80, 200),
    shear: GREEN,
};

/// The colour of a failure mode ([`MODES`]).
pub fn mode_colour(mode: FailureMode) -> RGBColor {
    MODES.of(mode)
}

/// The `i`-th of ten distinct colours, for overlaid curves (cycling).
pub fn palette(i: usize) -> RGBColor {
    const P: [RGBColor; 10] = [
        RGBColor(31, 119, 180),
        RGBColor(255, 127, 14),
        RGBColor(44, 160, 44),
        RGBColor(214, 39, 40),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(80, 80, 80),
        RGBColor(188, 189, 34),
        RGBColor(23, 190, 207),
    ];
    P[i % P.len()]
}

/// The `i`-th of five pale colours, for shaded bands (cycling).
pub fn pale(i: usize) -> RGBColor {
    const P: [RGBColor; 5] = [
        RGBColor(170, 200, 240),
        RGBColor(200, 200, 200),
        RGBColor(240, 180, 210),
        RGBColor(180, 230, 230),
        RGBColor(220, 220, 150),
    ];
    P[i % P.len()]
}
