//! Layout and drawing with plotters' SVG backend.
//!
//! Public figure types are lowered to a [`Spec`] (panels of series plus
//! annotations over a linear or log10 x axis) so that time-series and Bode
//! figures share one layout engine and look alike. [`layout`] decides where
//! everything goes, [`draw`] draws it, [`style`] says how it looks.

mod draw;
mod layout;
mod lines;
mod spec;
mod style;

pub(crate) use spec::{InfoLine, PanelSpec, SeriesSpec, Spec, Stem, XScale};
pub(crate) use style::{palette, TEXT};

use super::PlotError;

/// Lays out and draws a figure.
pub(crate) fn render(spec: &Spec) -> Result<String, PlotError> {
    let layout = layout::Layout::of(spec)?;
    draw::figure(spec, &layout)
}
