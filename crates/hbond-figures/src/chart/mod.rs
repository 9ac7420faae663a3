//! The chart layer of every SVG figure: `hbond plot`, the paper figures and
//! the work-precision study.
//!
//! A figure is an SVG file ([`svg`], or [`figure`] with a title line) whose
//! drawing area is split into panels; a panel is a [`Chart`] (curves,
//! vertical and horizontal marker [`Line`]s, labelled [`Mark`]s), a
//! [`FailureMap`] (orientation against strain at failure) or a
//! [`ForcePlane`] (contact 1 in the (Fn, Ft) plane with the bond strength
//! box and the Coulomb lines). Colours: a few named ones, a [`palette`] for
//! overlaid curves and one colour per failure mode ([`ModeColours`]).
//!
//! Each concern is a module, every public item re-exported here:
//! [`colour`], [`range`], [`layout`] (the figure and what its panels
//! share), and one module per panel: [`curves`], [`failure_map`],
//! [`force_plane`].
//!
//! Text is written as SVG `<text>` elements in a generic `sans-serif`
//! family, so no font is needed to draw the figures, only to view them.

use plotters::coord::Shift;
use plotters::prelude::*;

/// A drawing area of an SVG figure.
pub type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

/// The result of drawing: an error is a message.
pub type DrawResult = Result<(), String>;

/// `t!(x)`: `x?`, any drawing error turned into its message (exported for
/// the figures of `hbond-paper`, which draw on this layer).
#[macro_export]
#[doc(hidden)]
macro_rules! t {
    ($e:expr) => {
        $e.map_err(|e| e.to_string())?
    };
}
pub use crate::t;

/// The legend glyph of a dashed line: three dashes (a macro, as the
/// composed element's type depends on the backend).
macro_rules! dashed_legend {
    ($x:expr, $y:expr, $c:expr) => {{
        let st = $c.stroke_width(2);
        EmptyElement::at(($x, $y))
            + PathElement::new(vec![(0, 0), (5, 0)], st)
            + PathElement::new(vec![(8, 0), (13, 0)], st)
            + PathElement::new(vec![(16, 0), (21, 0)], st)
    }};
}

pub mod colour;
pub mod curves;
pub mod failure_map;
pub mod force_plane;
pub mod layout;
pub mod range;

pub use colour::{
    mode_colour, pale, palette, ModeColours, BLUE, BONDED, FONT, GREEN, GREY, INK, LIGHT, MODES,
    MODES_FIG12, ORANGE, PURPLE, RED, UNBONDED,
};
pub use curves::{curve, line, mark, Band, Chart, Curve, Line, Mark};
pub use failure_map::FailureMap;
pub use force_plane::{Envelope, ForcePlane};
pub use layout::{figure, side_by_side, svg, swatch, Panel};
pub use range::{clip, span, span0, tick};

#[cfg(test)]
mod tests {
    use super::*;
    use hbond_core::FailureMode;

    #[test]
    fn spans_are_never_empty() {
        assert_eq!(span([], 0.1), (0.0, 1.0));
        let (a, b) = span([2.0, 2.0], 0.1);
        assert!(a < 2.0 && b > 2.0);
        assert_eq!(span([f64::NAN, 1.0, 3.0, f64::INFINITY], 0.5), (0.0, 4.0));
        assert_eq!(span0([1.0, 3.0], 0.0), (0.0, 3.0));
        assert_eq!(span0([-1.0, 3.0], 0.0), (-1.0, 3.0));
    }

    #[test]
    fn ticks_have_the_decimals_of_the_axis() {
        assert_eq!(tick(600.0, 1000.0), "600");
        assert_eq!(tick(0.24, 1.0), "0.2");
        assert_eq!(tick(0.25, 0.5), "0.25");
        assert_eq!(tick(-0.0001, 1.0), "0.0");
    }

    #[test]
    fn clipping_keeps_one_point_beyond_each_end() {
        let p: Vec<(f64, f64)> = (0..10).map(|i| (i as f64, i as f64)).collect();
        let c = clip(&p, (2.5, 5.5));
        assert_eq!(
            c,
            [(2.5, 2.0), (3.0, 3.0), (4.0, 4.0), (5.0, 5.0), (5.5, 6.0)]
        );
    }

    #[test]
    fn mode_colours_are_distinct() {
        for pal in [MODES, MODES_FIG12] {
            let c: Vec<RGBColor> = FailureMode::ALL.iter().map(|&m| pal.of(m)).collect();
            assert!(c[0] != c[1] && c[1] != c[2] && c[0] != c[2]);
        }
        assert_eq!(palette(0), palette(10));
        assert_eq!(mode_colour(FailureMode::Shear), MODES.shear);
    }
}
