//! Time-series and Bode figures as self-contained SVG files.
//!
//! The figures are laid out like those of a hydraulics thesis: panels stacked
//! over one shared x axis (tick numbers only under the bottom panel, the grid
//! in every panel), each with a title, a y label with unit, a light grid and,
//! when it holds more than one series, a legend in a column to the right of
//! the plot — outside the data, so it can never hide a curve. Shaded
//! x-intervals (e.g. "ramp" segments) and vertical markers run through all
//! panels and are labelled once, in a strip above the first panel.
//!
//! Bad data never panics: non-finite samples become gaps, empty series are
//! allowed, constant series get a padded range, and inconsistent input is a
//! [`PlotError`]. Long series are min/max-decimated to the figure's pixel
//! columns (see [`ColumnDecimator`]) so a 600 s run at 1 kHz still gives a
//! small file and every peak a pixel could show survives.
//!
//! Text is emitted as SVG `<text>` in the generic `sans-serif` family, so no
//! font files are needed to write a figure.
//!
//! ```
//! use wl_analysis::plot::{render_svg, Figure, Panel, Series};
//!
//! let t: Vec<f64> = (0..100).map(|i| i as f64 * 0.1).collect();
//! let v: Vec<f64> = t.iter().map(|t| 1.0 - (-t).exp()).collect();
//! let fig = Figure::new("Speed step", "Time [s]")
//!     .with_panel(
//!         Panel::new("Vehicle speed", "v [m/s]")
//!             .with_series(Series::dashed("setpoint", t.clone(), vec![1.0; t.len()]))
//!             .with_series(Series::new("measured", t, v)),
//!     )
//!     .with_shade(0.0, 2.0, "ramp");
//! let svg = render_svg(&fig)?;
//! assert!(svg.contains("Vehicle speed"));
//! # Ok::<(), wl_analysis::plot::PlotError>(())
//! ```

mod bode;
mod data;
mod render;

use std::path::{Path, PathBuf};

pub use bode::{render_bode_svg, write_bode_svg, Bode, BodeCurve, Margin};
pub use data::{decimate_min_max, decimate_to_columns, ColumnDecimator};

/// Why a figure could not be produced.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlotError {
    /// A series' coordinate vectors differ in length, so points cannot be paired.
    #[error("series `{series}` in panel `{panel}`: x has {x_len} values but y has {y_len}")]
    LengthMismatch {
        /// Title of the panel holding the series.
        panel: String,
        /// Label of the offending series.
        series: String,
        /// Length of the x (or frequency) vector.
        x_len: usize,
        /// Length of the y (or magnitude/phase) vector.
        y_len: usize,
    },
    /// The figure has nothing to draw a frame for.
    #[error("figure `{0}` has no panels")]
    NoPanels(String),
    /// Width or panel height is outside what can be laid out.
    #[error("invalid figure size: {0}")]
    InvalidSize(String),
    /// A requested or computed axis range is empty, reversed or not finite.
    #[error("invalid range for {axis}: ({lo}, {hi})")]
    InvalidRange {
        /// Which axis (panel title or "x").
        axis: String,
        /// Lower bound.
        lo: f64,
        /// Upper bound.
        hi: f64,
    },
    /// plotters reported a drawing failure.
    #[error("drawing failed: {0}")]
    Draw(String),
    /// The SVG could not be written.
    #[error("cannot write {path}: {source}")]
    Io {
        /// File that was being written.
        path: PathBuf,
        /// Underlying I/O error.
        source: std::io::Error,
    },
}

/// How a series is drawn; colour comes from the panel's palette by position.
///
/// Within a panel, solid lines are drawn first, then dashed and dotted
/// references, then markers, so a well-tracking signal never hides its
/// setpoint. The legend keeps the order of [`Panel::series`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LineStyle {
    /// Continuous line: measured or simulated signals.
    #[default]
    Solid,
    /// Dashed line: setpoints, references, commands.
    Dashed,
    /// Dotted line: limits, bounds, secondary references.
    Dotted,
    /// Markers only: steady-state operating points, XY scatter.
    Points,
    /// Line through markers: sparse measured characteristics.
    LinePoints,
}

/// One curve of a panel.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Series {
    /// Legend text (shown when the panel has more than one series).
    pub label: String,
    /// Abscissa, usually time in seconds. Must have the same length as `y`.
    pub x: Vec<f64>,
    /// Ordinate; NaN or infinite values are drawn as gaps.
    pub y: Vec<f64>,
    /// Line style.
    pub style: LineStyle,
}

impl Series {
    /// Solid series.
    pub fn new(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Self {
            label: label.into(),
            x,
            y,
            style: LineStyle::Solid,
        }
    }

    /// Dashed series, the convention for setpoints and references.
    pub fn dashed(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Self::new(label, x, y).with_style(LineStyle::Dashed)
    }

    /// Same series with another style.
    pub fn with_style(mut self, style: LineStyle) -> Self {
        self.style = style;
        self
    }
}

/// One stacked plot of a [`Figure`]; all panels share the figure's x axis.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Panel {
    /// Heading above the plot ("Pump displacement").
    pub title: String,
    /// Y axis label with unit, e.g. `p [bar]`.
    pub y_label: String,
    /// Curves, drawn in order (later ones on top).
    pub series: Vec<Series>,
    /// Fixed y range; `None` fits the data with 5 % padding. Data outside a
    /// fixed range is clipped at the frame.
    pub y_range: Option<(f64, f64)>,
}

impl Panel {
    /// Empty panel with automatic y range.
    pub fn new(title: impl Into<String>, y_label: impl Into<String>) -> Self {
        Self {
            title: title.into(),
            y_label: y_label.into(),
            ..Self::default()
        }
    }

    /// Adds a series.
    pub fn with_series(mut self, series: Series) -> Self {
        self.series.push(series);
        self
    }

    /// Fixes the y range (e.g. 0…1 for a normalised command).
    pub fn with_y_range(mut self, lo: f64, hi: f64) -> Self {
        self.y_range = Some((lo, hi));
        self
    }
}

/// An x-interval shaded through all panels, e.g. a ramp or a load phase.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Shade {
    /// Start of the interval (x units).
    pub start: f64,
    /// End of the interval (x units).
    pub end: f64,
    /// Text written above the first panel; intervals with the same label get
    /// the same tint. Empty for no text.
    pub label: String,
}

/// A vertical line through all panels marking an event (gear shift, load).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Marker {
    /// Position (x units).
    pub x: f64,
    /// Text written above the first panel; empty for none.
    pub label: String,
}

/// A stack of panels over one x axis, rendered to SVG by [`render_svg`].
///
/// With a non-time x (steady speed over pump stroke, say) the same type
/// gives an XY figure; use [`LineStyle::Points`] for scatter data.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Heading of the whole figure.
    pub title: String,
    /// Label of the shared x axis with unit, e.g. `Time [s]`.
    pub x_label: String,
    /// Panels, top to bottom.
    pub panels: Vec<Panel>,
    /// Shaded intervals.
    pub shaded: Vec<Shade>,
    /// Vertical event markers.
    pub markers: Vec<Marker>,
    /// Fixed x range; `None` spans all finite data of all panels.
    pub x_range: Option<(f64, f64)>,
    /// Total width in pixels (320…16000).
    pub width_px: u32,
    /// Height of one panel including its title row, in pixels (100…4000).
    pub panel_height_px: u32,
}

impl Default for Figure {
    fn default() -> Self {
        Self {
            title: String::new(),
            x_label: String::new(),
            panels: Vec::new(),
            shaded: Vec::new(),
            markers: Vec::new(),
            x_range: None,
            width_px: 1000,
            panel_height_px: 220,
        }
    }
}

impl Figure {
    /// Empty figure of the default size (1000 px wide, 220 px per panel).
    pub fn new(title: impl Into<String>, x_label: impl Into<String>) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            ..Self::default()
        }
    }

    /// Adds a panel below the existing ones.
    pub fn with_panel(mut self, panel: Panel) -> Self {
        self.panels.push(panel);
        self
    }

    /// Adds a shaded interval.
    pub fn with_shade(mut self, start: f64, end: f64, label: impl Into<String>) -> Self {
        self.shaded.push(Shade {
            start,
            end,
            label: label.into(),
        });
        self
    }

    /// Adds a vertical marker.
    pub fn with_marker(mut self, x: f64, label: impl Into<String>) -> Self {
        self.markers.push(Marker {
            x,
            label: label.into(),
        });
        self
    }
}

/// Renders a figure to an SVG document in memory.
pub fn render_svg(fig: &Figure) -> Result<String, PlotError> {
    if fig.panels.is_empty() {
        return Err(PlotError::NoPanels(fig.title.clone()));
    }
    let scatter = fig
        .panels
        .iter()
        .flat_map(|p| &p.series)
        .any(|s| matches!(s.style, LineStyle::Points | LineStyle::LinePoints));
    let panels = fig
        .panels
        .iter()
        .map(|p| {
            let mut spec = render::PanelSpec::new(&p.title, &p.y_label, p.y_range);
            for (i, s) in p.series.iter().enumerate() {
                spec.series.push(render::SeriesSpec {
                    label: &s.label,
                    x: &s.x,
                    y: &s.y,
                    style: s.style,
                    color: render::palette(i),
                });
            }
            spec
        })
        .collect();
    let spec = render::Spec {
        title: &fig.title,
        x_label: &fig.x_label,
        x_scale: render::XScale::Linear,
        x_range: fig.x_range,
        x_pad: if scatter { 0.03 } else { 0.0 },
        panels,
        shades: &fig.shaded,
        markers: &fig.markers,
        width: fig.width_px,
        panel_height: fig.panel_height_px,
    };
    render::render(&spec)
}

/// Renders a figure and writes it to `path` (parent directory must exist).
pub fn write_svg(fig: &Figure, path: &Path) -> Result<(), PlotError> {
    let svg = render_svg(fig)?;
    write_file(path, &svg)
}

fn write_file(path: &Path, svg: &str) -> Result<(), PlotError> {
    std::fs::write(path, svg).map_err(|source| PlotError::Io {
        path: path.to_path_buf(),
        source,
    })
}
