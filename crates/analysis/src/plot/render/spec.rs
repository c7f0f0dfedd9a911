//! What the layout engine takes: a figure lowered from the public
//! [`Figure`](crate::plot::Figure) or [`Bode`](crate::plot::Bode) types.

use plotters::style::RGBColor;

use crate::plot::{LineStyle, Marker, PlotError, Shade};

/// Scale of the shared x axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum XScale {
    Linear,
    /// Values are drawn at log10(x); x ≤ 0 is treated like NaN.
    Log10,
}

impl XScale {
    /// Position of the data value `v` on the axis (log10 for a log axis).
    pub fn to_axis(self, v: f64) -> f64 {
        match self {
            XScale::Linear => v,
            XScale::Log10 if v > 0.0 => v.log10(),
            XScale::Log10 => f64::NAN,
        }
    }
}

/// A figure ready for layout.
pub(crate) struct Spec<'a> {
    pub title: &'a str,
    pub x_label: &'a str,
    pub x_scale: XScale,
    pub x_range: Option<(f64, f64)>,
    /// Fraction of the data span added on both sides of an automatic x range.
    pub x_pad: f64,
    pub panels: Vec<PanelSpec<'a>>,
    pub shades: &'a [Shade],
    pub markers: &'a [Marker],
    pub width: u32,
    pub panel_height: u32,
}

/// One panel ready for layout.
pub(crate) struct PanelSpec<'a> {
    pub title: &'a str,
    pub y_label: &'a str,
    pub y_range: Option<(f64, f64)>,
    pub series: Vec<SeriesSpec<'a>>,
    /// Show a legend (only ever drawn when there are two or more series).
    pub legend: bool,
    /// Place y ticks at multiples of 15/45/90° instead of 1-2-5 steps.
    pub degree_ticks: bool,
    /// Dashed grey horizontal reference lines (0 dB, −180°).
    pub ref_lines: Vec<f64>,
    /// Thin dotted vertical lines in a colour (crossover frequencies).
    pub v_lines: Vec<(f64, RGBColor)>,
    /// Thick vertical bars with an end dot (gain and phase margins).
    pub stems: Vec<Stem>,
    /// Text box in the column right of the plot.
    pub info: Vec<InfoLine>,
    /// Y values an automatic range must include.
    pub include_y: Vec<f64>,
}

impl<'a> PanelSpec<'a> {
    pub fn new(title: &'a str, y_label: &'a str, y_range: Option<(f64, f64)>) -> Self {
        Self {
            title,
            y_label,
            y_range,
            series: Vec::new(),
            legend: true,
            degree_ticks: false,
            ref_lines: Vec::new(),
            v_lines: Vec::new(),
            stems: Vec::new(),
            info: Vec::new(),
            include_y: Vec::new(),
        }
    }
}

/// One curve ready for drawing.
pub(crate) struct SeriesSpec<'a> {
    pub label: &'a str,
    pub x: &'a [f64],
    pub y: &'a [f64],
    pub style: LineStyle,
    pub color: RGBColor,
}

/// A vertical bar from `y0` to `y1` at `x` (x in data units, not log).
pub(crate) struct Stem {
    pub x: f64,
    pub y0: f64,
    pub y1: f64,
    pub color: RGBColor,
}

/// One line of an info box.
pub(crate) struct InfoLine {
    pub text: String,
    pub color: RGBColor,
    pub bold: bool,
}

impl Spec<'_> {
    /// Refuses what cannot be laid out: series whose x and y differ in
    /// length, no panels, sizes outside what fits.
    pub fn check(&self) -> Result<(), PlotError> {
        check_size(self)?;
        for p in &self.panels {
            for s in &p.series {
                if s.x.len() != s.y.len() {
                    return Err(PlotError::LengthMismatch {
                        panel: p.title.to_string(),
                        series: s.label.to_string(),
                        x_len: s.x.len(),
                        y_len: s.y.len(),
                    });
                }
            }
        }
        Ok(())
    }
}

fn check_size(spec: &Spec) -> Result<(), PlotError> {
    if spec.panels.is_empty() {
        return Err(PlotError::NoPanels(spec.title.to_string()));
    }
    if !(320..=16_000).contains(&spec.width) {
        return Err(PlotError::InvalidSize(format!(
            "width {} px is outside 320…16000",
            spec.width
        )));
    }
    if !(100..=4_000).contains(&spec.panel_height) {
        return Err(PlotError::InvalidSize(format!(
            "panel height {} px is outside 100…4000",
            spec.panel_height
        )));
    }
    if spec.panels.len() > 64 {
        return Err(PlotError::InvalidSize(format!(
            "{} panels; at most 64 fit one figure",
            spec.panels.len()
        )));
    }
    Ok(())
}
