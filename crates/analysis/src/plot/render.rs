//! Layout and drawing with plotters' SVG backend.
//!
//! Public figure types are lowered to a [`Spec`] (panels of series plus
//! annotations over a linear or log10 x axis) so that time-series and Bode
//! figures share one layout engine and look alike.
//!
//! Layout is done here rather than by plotters because the SVG backend
//! cannot measure text: all widths come from [`data::text_width`], and every
//! plot rectangle of a figure gets the same left and right edge so the
//! panels' time axes line up exactly.

use std::ops::Range;

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::data::{self, Rect, Ticks};
use super::{LineStyle, Marker, PlotError, Shade};

/// Scale of the shared x axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum XScale {
    Linear,
    /// Values are drawn at log10(x); x ≤ 0 is treated like NaN.
    Log10,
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

/// matplotlib's "tab10" minus the two palest entries: distinct on screen and
/// in print, and familiar to readers of engineering plots.
const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];

/// Colour of the `i`-th series of a panel.
pub(crate) fn palette(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// Tints of shaded intervals, one per distinct label.
const TINTS: [RGBColor; 4] = [
    RGBColor(70, 130, 200),
    RGBColor(230, 150, 40),
    RGBColor(60, 170, 90),
    RGBColor(170, 90, 180),
];

pub(crate) const TEXT: RGBColor = RGBColor(33, 33, 33);
const TICK_TEXT: RGBColor = RGBColor(68, 68, 68);
const GRID_MAJOR: RGBColor = RGBColor(221, 221, 221);
const GRID_MINOR: RGBColor = RGBColor(241, 241, 241);
const FRAME: RGBColor = RGBColor(110, 110, 110);
const REF: RGBColor = RGBColor(110, 110, 110);
const MARKER: RGBColor = RGBColor(70, 70, 70);
const BOX_FILL: RGBColor = RGBColor(248, 248, 248);
const BOX_EDGE: RGBColor = RGBColor(200, 200, 200);

const FONT: &str = "sans-serif";
/// plotters-svg writes `font-size = size / 1.24`; sizes below are real px.
const SVG_FONT_SCALE: f64 = 1.24;
const FIG_TITLE_PX: f64 = 17.0;
const PANEL_TITLE_PX: f64 = 13.5;
const LABEL_PX: f64 = 12.5;
const TICK_PX: f64 = 11.5;
const LEGEND_PX: f64 = 11.5;
const STRIP_PX: f64 = 11.0;

const MARGIN: i32 = 12;
const FIG_TITLE_H: i32 = 34;
const PANEL_TITLE_H: i32 = 22;
const PANEL_TITLE_EMPTY_H: i32 = 8;
const PANEL_GAP: i32 = 12;
const STRIP_ROW_H: i32 = 15;
const MAX_STRIP_ROWS: usize = 3;
const TICK_LEN: i32 = 4;
/// plotters puts labels 2 × tick length from the axis.
const X_TICK_AREA: i32 = 2 * TICK_LEN + 16;
const X_LABEL_H: i32 = 20;
const Y_LABEL_W: i32 = 20;
const LEGEND_GAP: i32 = 16;
const LEGEND_SAMPLE: i32 = 28;
const LEGEND_ROW_H: i32 = 17;
const INFO_ROW_H: i32 = 16;
const INFO_PAD: i32 = 6;
/// Right margin without a legend: room for half of the last x tick label.
const RIGHT_MIN: i32 = 24;

fn draw_err<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError::Draw(e.to_string())
}

fn style(px: f64, color: RGBColor, font_style: FontStyle) -> TextStyle<'static> {
    (FONT, px * SVG_FONT_SCALE, font_style)
        .into_font()
        .color(&color)
}

/// Shortens `s` with an ellipsis in the middle until it fits `max_w` pixels.
///
/// The middle, because labels of one legend tend to share a prefix and
/// differ at the end ("pressure p_A", "pressure p_B").
fn fit_text(s: &str, px: f64, max_w: f64, bold: bool) -> String {
    let width = |t: &str| {
        if bold {
            data::text_width_bold(t, px)
        } else {
            data::text_width(t, px)
        }
    };
    if width(s) <= max_w {
        return s.to_string();
    }
    let chars: Vec<char> = s.chars().collect();
    let mut keep = chars.len();
    while keep > 0 {
        keep -= 1;
        let head = keep.div_ceil(2);
        let tail = keep - head;
        let t: String = chars[..head]
            .iter()
            .chain(std::iter::once(&'…'))
            .chain(&chars[chars.len() - tail..])
            .collect();
        if width(&t) <= max_w {
            return t;
        }
    }
    "…".to_string()
}

/// Everything about one panel that drawing needs.
struct PanelLayout {
    plot_top: i32,
    plot_h: i32,
    title_top: i32,
    y_range: (f64, f64),
    y_ticks: Ticks,
    /// Decimated series in axis space (x already log10 for log axes).
    data: Vec<(Vec<f64>, Vec<f64>)>,
    legend: bool,
}

struct StripLabel {
    text: String,
    center: f64,
    row: usize,
    color: RGBColor,
}

/// Lays out and draws a figure.
pub(crate) fn render(spec: &Spec) -> Result<String, PlotError> {
    check_size(spec)?;
    for p in &spec.panels {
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
    let tx = |v: f64| match spec.x_scale {
        XScale::Linear => v,
        XScale::Log10 if v > 0.0 => v.log10(),
        XScale::Log10 => f64::NAN,
    };

    let (xlo, xhi) = x_range(spec, &tx)?;

    // Decimate in axis space; masking first keeps full resolution in a zoom.
    let prepared: Vec<Vec<(Vec<f64>, Vec<f64>)>> = spec
        .panels
        .iter()
        .map(|p| {
            p.series
                .iter()
                .map(|s| {
                    let xt: Vec<f64> = s.x.iter().map(|&v| tx(v)).collect();
                    // One column per pixel of the figure's width (the plot
                    // area is narrower): min/max per column keeps every peak.
                    let columns = spec.width as usize;
                    if spec.x_range.is_some() {
                        let (mx, my) = data::mask_x(&xt, s.y, xlo, xhi);
                        data::decimate_to_columns(&mx, &my, Some((xlo, xhi)), columns)
                    } else {
                        data::decimate_to_columns(&xt, s.y, Some((xlo, xhi)), columns)
                    }
                })
                .collect()
        })
        .collect();

    // Vertical layout, first pass: heights and y ticks.
    let n = spec.panels.len();
    let fig_title_h = if spec.title.is_empty() {
        MARGIN
    } else {
        MARGIN / 2 + FIG_TITLE_H
    };
    let mut panels = Vec::with_capacity(n);
    for (p, data) in spec.panels.iter().zip(prepared) {
        let title_h = if p.title.is_empty() {
            PANEL_TITLE_EMPTY_H
        } else {
            PANEL_TITLE_H
        };
        let plot_h = spec.panel_height as i32 - title_h - PANEL_GAP;
        let y_range = y_range(p, &data, (xlo, xhi))?;
        let target = (plot_h / 32).clamp(2, 10) as usize;
        let y_ticks = if p.degree_ticks {
            data::degree_ticks(y_range.0, y_range.1, target)
        } else {
            data::linear_ticks(y_range.0, y_range.1, target)
        };
        panels.push(PanelLayout {
            plot_top: title_h, // relative for now
            plot_h,
            title_top: 0,
            y_range,
            y_ticks,
            data,
            legend: p.legend && p.series.len() > 1,
        });
    }

    // Horizontal layout.
    let width = spec.width as i32;
    let tick_w = panels
        .iter()
        .flat_map(|p| p.y_ticks.labels())
        .map(|l| data::text_width(&l, TICK_PX))
        .fold(0.0, f64::max);
    let y_area_w = (tick_w.ceil() as i32 + 2 * TICK_LEN + 4).max(24);
    let plot_left = MARGIN + Y_LABEL_W + y_area_w;
    let max_col = (f64::from(width) * 0.3).max(120.0);
    let mut col_w = 0.0_f64;
    for (p, l) in spec.panels.iter().zip(&panels) {
        if l.legend {
            for s in &p.series {
                let w = data::text_width(s.label, LEGEND_PX) + f64::from(LEGEND_SAMPLE + 6);
                col_w = col_w.max(w);
            }
        }
        for line in &p.info {
            col_w = col_w.max(data::text_width(&line.text, LEGEND_PX) + f64::from(2 * INFO_PAD));
        }
    }
    let col_w = col_w.min(max_col).ceil() as i32;
    let right_w = if col_w > 0 {
        LEGEND_GAP + col_w + MARGIN
    } else {
        RIGHT_MIN
    };
    let plot_w = width - plot_left - right_w;
    if plot_w < 120 {
        return Err(PlotError::InvalidSize(format!(
            "{width} px leaves only {plot_w} px for the plot next to labels and legend"
        )));
    }
    let x_ticks = match spec.x_scale {
        XScale::Log10 => data::log_ticks(xlo, xhi),
        XScale::Linear => {
            let mut target = (plot_w / 90).clamp(2, 12) as usize;
            loop {
                let t = data::linear_ticks(xlo, xhi, target);
                let need: f64 = t
                    .labels()
                    .iter()
                    .map(|l| data::text_width(l, TICK_PX) + 16.0)
                    .sum();
                if need <= f64::from(plot_w) * 0.8 || target <= 2 {
                    break t;
                }
                target -= 1;
            }
        }
    };

    // Labels of shades and markers, packed into rows of a strip above panel 1.
    let tints = shade_tints(spec.shades);
    let to_px = |v: f64| f64::from(plot_left) + (v - xlo) / (xhi - xlo) * f64::from(plot_w);
    let mut strip = Vec::new();
    let mut rows: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut place = |text: &str, center: f64, color: RGBColor, may_add_row: bool| {
        let w = data::text_width(text, STRIP_PX);
        let left = (center - w / 2.0)
            .max(f64::from(plot_left))
            .min(f64::from(plot_left + plot_w) - w);
        let right = left + w;
        let free =
            |row: &Vec<(f64, f64)>| row.iter().all(|&(a, b)| right + 8.0 < a || left > b + 8.0);
        let row = rows
            .iter()
            .position(free)
            .or_else(|| (may_add_row && rows.len() < MAX_STRIP_ROWS).then_some(rows.len()));
        if let Some(row) = row {
            if row == rows.len() {
                rows.push(Vec::new());
            }
            rows[row].push((left, right));
            strip.push(StripLabel {
                text: text.to_string(),
                center: left + w / 2.0,
                row,
                color,
            });
        }
    };
    // Events first: a marker is worth more than the n-th "ramp" label, and a
    // repeated shade label is only written where it fits in an existing row
    // (its tint already says what it is).
    for m in spec.markers {
        let x = tx(m.x);
        if !m.label.is_empty() && x.is_finite() && x >= xlo && x <= xhi {
            place(&m.label, to_px(x), MARKER, true);
        }
    }
    let mut seen: Vec<&str> = Vec::new();
    for (s, tint) in spec.shades.iter().zip(&tints) {
        if let Some((a, b)) = shade_span(s, &tx, (xlo, xhi)) {
            if !s.label.is_empty() {
                let first = !seen.contains(&s.label.as_str());
                if first {
                    seen.push(&s.label);
                }
                place(&s.label, 0.5 * (to_px(a) + to_px(b)), darken(*tint), first);
            }
        }
    }
    let strip_h = rows.len() as i32 * STRIP_ROW_H + if rows.is_empty() { 0 } else { 2 };

    // Vertical layout, second pass: absolute positions.
    let mut y = fig_title_h;
    for (i, p) in panels.iter_mut().enumerate() {
        p.title_top = y;
        p.plot_top += y + if i == 0 { strip_h } else { 0 };
        y = p.plot_top + p.plot_h + PANEL_GAP;
    }
    let last_bottom = panels.last().map_or(y, |p| p.plot_top + p.plot_h);
    let x_label_h = if spec.x_label.is_empty() {
        0
    } else {
        X_LABEL_H
    };
    let height = last_bottom + X_TICK_AREA + x_label_h + MARGIN;

    let mut buf = String::new();
    {
        let root =
            SVGBackend::with_string(&mut buf, (spec.width, height as u32)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        let plot_cx = plot_left + plot_w / 2;
        if !spec.title.is_empty() {
            let st =
                style(FIG_TITLE_PX, TEXT, FontStyle::Bold).pos(Pos::new(HPos::Center, VPos::Top));
            let t = fit_text(
                spec.title,
                FIG_TITLE_PX,
                f64::from(width - 2 * MARGIN),
                true,
            );
            root.draw_text(&t, &st, (width / 2, MARGIN))
                .map_err(draw_err)?;
        }
        let ctx = Ctx {
            root: &root,
            spec,
            tx: &tx,
            x: (xlo, xhi),
            x_ticks: &x_ticks,
            tints: &tints,
            plot_left,
            plot_w,
            y_area_w,
            col_w,
        };
        for (i, (p, l)) in spec.panels.iter().zip(&panels).enumerate() {
            draw_panel(&ctx, p, l, i + 1 == n)?;
        }
        if let Some(first) = panels.first() {
            let top = first.plot_top - strip_h;
            for s in &strip {
                let st = style(STRIP_PX, s.color, FontStyle::Italic)
                    .pos(Pos::new(HPos::Center, VPos::Center));
                let yc = top + s.row as i32 * STRIP_ROW_H + STRIP_ROW_H / 2;
                root.draw_text(&s.text, &st, (s.center.round() as i32, yc))
                    .map_err(draw_err)?;
            }
        }
        if !spec.x_label.is_empty() {
            let st =
                style(LABEL_PX, TEXT, FontStyle::Normal).pos(Pos::new(HPos::Center, VPos::Top));
            root.draw_text(spec.x_label, &st, (plot_cx, last_bottom + X_TICK_AREA + 2))
                .map_err(draw_err)?;
        }
        root.present().map_err(draw_err)?;
    }
    Ok(buf)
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

/// Shared x range in axis space.
fn x_range(spec: &Spec, tx: &dyn Fn(f64) -> f64) -> Result<(f64, f64), PlotError> {
    let bad = |lo: f64, hi: f64| PlotError::InvalidRange {
        axis: "x".to_string(),
        lo,
        hi,
    };
    if let Some((lo, hi)) = spec.x_range {
        let (a, b) = (tx(lo), tx(hi));
        return if a.is_finite() && b.is_finite() && a < b {
            Ok((a, b))
        } else {
            Err(bad(lo, hi))
        };
    }
    let data = data::extent(spec.panels.iter().flat_map(|p| &p.series).flat_map(|s| {
        s.x.iter()
            .zip(s.y)
            .filter(|(x, y)| data::valid(tx(**x), **y))
            .map(|(x, _)| tx(*x))
    }));
    let events = || {
        data::extent(
            spec.shades
                .iter()
                .flat_map(|s| [s.start, s.end])
                .chain(spec.markers.iter().map(|m| m.x))
                .map(tx),
        )
    };
    let found = data.or_else(events);
    let (lo, hi) = match (spec.x_scale, found) {
        (XScale::Log10, Some((lo, hi))) => {
            let (a, b) = (lo.floor(), hi.ceil());
            if a == b {
                (a - 1.0, b + 1.0)
            } else {
                (a, b)
            }
        }
        (XScale::Log10, None) => (-1.0, 2.0),
        (XScale::Linear, Some((lo, hi))) if hi > lo => {
            let pad = spec.x_pad * (hi - lo);
            (lo - pad, hi + pad)
        }
        (XScale::Linear, Some((lo, hi))) => data::pad_range(lo, hi, 0.0),
        (XScale::Linear, None) => (0.0, 1.0),
    };
    if (hi - lo).is_finite() && hi > lo {
        Ok((lo, hi))
    } else {
        Err(bad(lo, hi))
    }
}

/// A panel's y range: the fixed one, or the data (inside the x range) padded.
fn y_range(
    p: &PanelSpec,
    data: &[(Vec<f64>, Vec<f64>)],
    (xlo, xhi): (f64, f64),
) -> Result<(f64, f64), PlotError> {
    let bad = |lo: f64, hi: f64| PlotError::InvalidRange {
        axis: format!("panel `{}`", p.title),
        lo,
        hi,
    };
    if let Some((lo, hi)) = p.y_range {
        return if lo.is_finite() && hi.is_finite() && lo < hi {
            Ok((lo, hi))
        } else {
            Err(bad(lo, hi))
        };
    }
    let ys = data.iter().flat_map(|(x, y)| {
        x.iter()
            .zip(y)
            .filter(move |(x, y)| data::valid(**x, **y) && **x >= xlo && **x <= xhi)
            .map(|(_, y)| *y)
    });
    let (lo, hi) = match data::extent(ys.chain(p.include_y.iter().copied())) {
        Some((lo, hi)) => data::pad_range(lo, hi, 0.05),
        None => (0.0, 1.0),
    };
    if (hi - lo).is_finite() && hi > lo {
        Ok((lo, hi))
    } else {
        Err(bad(lo, hi))
    }
}

/// One tint per distinct shade label, in order of first appearance.
fn shade_tints(shades: &[Shade]) -> Vec<RGBColor> {
    let mut labels: Vec<&str> = Vec::new();
    shades
        .iter()
        .map(|s| {
            let i = labels
                .iter()
                .position(|l| *l == s.label)
                .unwrap_or_else(|| {
                    labels.push(&s.label);
                    labels.len() - 1
                });
            TINTS[i % TINTS.len()]
        })
        .collect()
}

fn darken(c: RGBColor) -> RGBColor {
    RGBColor(
        (f64::from(c.0) * 0.6) as u8,
        (f64::from(c.1) * 0.6) as u8,
        (f64::from(c.2) * 0.6) as u8,
    )
}

/// Visible part of a shaded interval in axis space.
fn shade_span(s: &Shade, tx: &dyn Fn(f64) -> f64, (xlo, xhi): (f64, f64)) -> Option<(f64, f64)> {
    let (a, b) = (tx(s.start), tx(s.end));
    if !a.is_finite() || !b.is_finite() {
        return None;
    }
    let (a, b) = (a.min(b).max(xlo), a.max(b).min(xhi));
    (a < b).then_some((a, b))
}

/// Figure-wide values every panel needs.
struct Ctx<'a, 'b> {
    root: &'a DrawingArea<SVGBackend<'b>, Shift>,
    spec: &'a Spec<'a>,
    tx: &'a dyn Fn(f64) -> f64,
    x: (f64, f64),
    x_ticks: &'a Ticks,
    tints: &'a [RGBColor],
    plot_left: i32,
    plot_w: i32,
    y_area_w: i32,
    col_w: i32,
}

/// A linear axis whose ticks come from [`Ticks`] rather than plotters'
/// own algorithm, so tick labels are known before drawing (to size the
/// label area) and −180° or decades can be guaranteed to be labelled.
struct Axis {
    lo: f64,
    hi: f64,
    major: Vec<f64>,
    minor: Vec<f64>,
}

impl Axis {
    fn new(lo: f64, hi: f64, t: &Ticks) -> Self {
        Self {
            lo,
            hi,
            major: t.major.clone(),
            minor: t.minor.clone(),
        }
    }
}

impl Ranged for Axis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        let t = (value - self.lo) / (self.hi - self.lo);
        // `as` saturates (NaN → 0), so wild values cannot panic here.
        limit.0 + (t * f64::from(limit.1 - limit.0)).round() as i32
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.minor.clone()
        } else {
            self.major.clone()
        }
    }

    fn range(&self) -> Range<f64> {
        self.lo..self.hi
    }
}

type Chart<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<Axis, Axis>>;

fn draw_panel(ctx: &Ctx, p: &PanelSpec, l: &PanelLayout, bottom: bool) -> Result<(), PlotError> {
    let root = ctx.root;
    let (xlo, xhi) = ctx.x;
    let (ylo, yhi) = l.y_range;
    let x_area = if bottom { X_TICK_AREA } else { 0 };
    let area = root.clone().shrink(
        (ctx.plot_left - ctx.y_area_w, l.plot_top),
        (ctx.y_area_w + ctx.plot_w, l.plot_h + x_area),
    );
    let mut chart: Chart = ChartBuilder::on(&area)
        .margin(0)
        .x_label_area_size(x_area)
        .y_label_area_size(ctx.y_area_w)
        .build_cartesian_2d(
            Axis::new(xlo, xhi, ctx.x_ticks),
            Axis::new(ylo, yhi, &l.y_ticks),
        )
        .map_err(draw_err)?;

    // Shading first so grid and data stay on top of it.
    for (s, tint) in ctx.spec.shades.iter().zip(ctx.tints) {
        if let Some((a, b)) = shade_span(s, ctx.tx, ctx.x) {
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(a, ylo), (b, yhi)],
                    tint.mix(0.13).filled(),
                )))
                .map_err(draw_err)?;
        }
    }

    let xf = ctx.x_ticks.format;
    let yf = l.y_ticks.format;
    let x_fmt = move |v: &f64| xf.fmt(*v);
    let y_fmt = move |v: &f64| yf.fmt(*v);
    chart
        .configure_mesh()
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .bold_line_style(GRID_MAJOR.stroke_width(1))
        .light_line_style(GRID_MINOR.stroke_width(1))
        .axis_style(FRAME.stroke_width(1))
        .label_style(style(TICK_PX, TICK_TEXT, FontStyle::Normal))
        .set_all_tick_mark_size(TICK_LEN)
        .draw()
        .map_err(draw_err)?;

    for &y in &p.ref_lines {
        if y.is_finite() && y > ylo && y < yhi {
            chart
                .draw_series(DashedLineSeries::new(
                    [(xlo, y), (xhi, y)],
                    6,
                    4,
                    REF.stroke_width(1),
                ))
                .map_err(draw_err)?;
        }
    }
    let vline = |chart: &mut Chart, x: f64, color: RGBColor, dash: (i32, i32)| {
        if x.is_finite() && x > xlo && x < xhi {
            chart
                .draw_series(DashedLineSeries::new(
                    [(x, ylo), (x, yhi)],
                    dash.0,
                    dash.1,
                    color.stroke_width(1),
                ))
                .map_err(draw_err)?;
        }
        Ok::<(), PlotError>(())
    };
    for m in ctx.spec.markers {
        vline(&mut chart, (ctx.tx)(m.x), MARKER, (5, 3))?;
    }
    for &(x, color) in &p.v_lines {
        vline(&mut chart, (ctx.tx)(x), color, (2, 3))?;
    }

    let rect = Rect {
        x0: xlo,
        x1: xhi,
        y0: ylo,
        y1: yhi,
    };
    // References (dashed, dotted) go over measured lines so a signal that
    // tracks well does not hide its setpoint; markers go over both.
    let layer = |s: &SeriesSpec| match s.style {
        LineStyle::Solid | LineStyle::LinePoints => 0,
        LineStyle::Dashed | LineStyle::Dotted => 1,
        LineStyle::Points => 2,
    };
    let mut order: Vec<usize> = (0..p.series.len()).collect();
    order.sort_by_key(|&i| layer(&p.series[i]));
    for i in order {
        if let (Some(s), Some((x, y))) = (p.series.get(i), l.data.get(i)) {
            draw_series(&mut chart, s, data::clip_runs(x, y, &rect))?;
        }
    }

    for st in &p.stems {
        let x = (ctx.tx)(st.x);
        let runs = data::clip_runs(&[x, x], &[st.y0, st.y1], &rect);
        for run in &runs {
            chart
                .draw_series(LineSeries::new(
                    run.iter().copied(),
                    st.color.stroke_width(3),
                ))
                .map_err(draw_err)?;
        }
        if rect_contains(&rect, (x, st.y1)) {
            chart
                .draw_series(std::iter::once(Circle::new(
                    (x, st.y1),
                    4,
                    st.color.filled(),
                )))
                .map_err(draw_err)?;
        }
    }

    // Frame on top of everything, like a printed axes box. plotters draws
    // its axis lines one pixel outside the plotting area (left, bottom), so
    // the frame uses the same pixels instead of doubling them.
    let (xr, yr) = chart.plotting_area().get_pixel_range();
    root.draw(&Rectangle::new(
        [(xr.start - 1, yr.start), (xr.end - 1, yr.end)],
        FRAME.stroke_width(1),
    ))
    .map_err(draw_err)?;

    draw_titles(ctx, p, l)?;
    draw_column(ctx, p, l, xr.end)
}

fn rect_contains(r: &Rect, (x, y): (f64, f64)) -> bool {
    x >= r.x0 && x <= r.x1 && y >= r.y0 && y <= r.y1
}

fn draw_series(
    chart: &mut Chart,
    s: &SeriesSpec,
    runs: Vec<Vec<(f64, f64)>>,
) -> Result<(), PlotError> {
    let line = s.color.stroke_width(2);
    let dot = |p: (f64, f64), r: u32| Circle::new(p, r, s.color.filled());
    for run in runs {
        let lines = matches!(
            s.style,
            LineStyle::Solid | LineStyle::Dashed | LineStyle::Dotted | LineStyle::LinePoints
        );
        if lines && run.len() == 1 {
            // An isolated sample between gaps: a dot, or it would vanish.
            chart
                .draw_series(run.iter().map(|&p| dot(p, 2)))
                .map_err(draw_err)?;
            continue;
        }
        match s.style {
            LineStyle::Solid => chart.draw_series(LineSeries::new(run, line)),
            LineStyle::Dashed => chart.draw_series(DashedLineSeries::new(run, 7, 4, line)),
            LineStyle::Dotted => chart.draw_series(DashedLineSeries::new(run, 2, 3, line)),
            LineStyle::Points => chart.draw_series(run.into_iter().map(|p| dot(p, 3))),
            LineStyle::LinePoints => {
                chart
                    .draw_series(LineSeries::new(run.iter().copied(), line))
                    .map_err(draw_err)?;
                chart.draw_series(run.into_iter().map(|p| dot(p, 3)))
            }
        }
        .map_err(draw_err)?;
    }
    Ok(())
}

fn draw_titles(ctx: &Ctx, p: &PanelSpec, l: &PanelLayout) -> Result<(), PlotError> {
    let root = ctx.root;
    if !p.title.is_empty() {
        let st = style(PANEL_TITLE_PX, TEXT, FontStyle::Bold).pos(Pos::new(HPos::Left, VPos::Top));
        let t = fit_text(p.title, PANEL_TITLE_PX, f64::from(ctx.plot_w), true);
        root.draw_text(&t, &st, (ctx.plot_left, l.title_top + 4))
            .map_err(draw_err)?;
    }
    if !p.y_label.is_empty() {
        // Shrink a long label rather than let it run into the next panel.
        let avail = f64::from(l.plot_h + PANEL_TITLE_H);
        let w = data::text_width(p.y_label, LABEL_PX);
        let px = if w > avail {
            (LABEL_PX * avail / w).max(9.0)
        } else {
            LABEL_PX
        };
        let t = fit_text(p.y_label, px, avail, false);
        let st = style(px, TEXT, FontStyle::Normal)
            .transform(FontTransform::Rotate270)
            .pos(Pos::new(HPos::Center, VPos::Center));
        root.draw_text(&t, &st, (MARGIN + Y_LABEL_W / 2, l.plot_top + l.plot_h / 2))
            .map_err(draw_err)?;
    }
    Ok(())
}

/// Legend and info box in the column right of the plot.
fn draw_column(
    ctx: &Ctx,
    p: &PanelSpec,
    l: &PanelLayout,
    plot_right: i32,
) -> Result<(), PlotError> {
    let root = ctx.root;
    let x0 = plot_right + LEGEND_GAP;
    let text_max = f64::from(ctx.col_w - LEGEND_SAMPLE - 6);
    let mut y = l.plot_top + 4;
    if l.legend {
        let rows_fit = (l.plot_h / LEGEND_ROW_H).max(1) as usize;
        let n = p.series.len();
        let shown = if n > rows_fit { rows_fit - 1 } else { n };
        for s in p.series.iter().take(shown) {
            let yc = y + LEGEND_ROW_H / 2;
            let line = s.color.stroke_width(2);
            let (a, b) = ((x0, yc), (x0 + LEGEND_SAMPLE, yc));
            let mid = (x0 + LEGEND_SAMPLE / 2, yc);
            match s.style {
                LineStyle::Solid => root.draw(&PathElement::new(vec![a, b], line)),
                LineStyle::Dashed => root.draw(&DashedPathElement::new(vec![a, b], 7, 4, line)),
                LineStyle::Dotted => root.draw(&DashedPathElement::new(vec![a, b], 2, 3, line)),
                LineStyle::Points => root.draw(&Circle::new(mid, 3, s.color.filled())),
                LineStyle::LinePoints => {
                    root.draw(&PathElement::new(vec![a, b], line))
                        .map_err(draw_err)?;
                    root.draw(&Circle::new(mid, 3, s.color.filled()))
                }
            }
            .map_err(draw_err)?;
            let st =
                style(LEGEND_PX, TEXT, FontStyle::Normal).pos(Pos::new(HPos::Left, VPos::Center));
            let t = fit_text(s.label, LEGEND_PX, text_max, false);
            root.draw_text(&t, &st, (x0 + LEGEND_SAMPLE + 6, yc))
                .map_err(draw_err)?;
            y += LEGEND_ROW_H;
        }
        if shown < n {
            let st = style(LEGEND_PX, TICK_TEXT, FontStyle::Italic)
                .pos(Pos::new(HPos::Left, VPos::Center));
            root.draw_text(
                &format!("… {} more", n - shown),
                &st,
                (x0, y + LEGEND_ROW_H / 2),
            )
            .map_err(draw_err)?;
            y += LEGEND_ROW_H;
        }
        y += 8;
    }
    if !p.info.is_empty() {
        let h = p.info.len() as i32 * INFO_ROW_H + 2 * INFO_PAD;
        let bx = x0 - INFO_PAD;
        root.draw(&Rectangle::new(
            [(bx, y), (bx + ctx.col_w, y + h)],
            BOX_FILL.filled(),
        ))
        .map_err(draw_err)?;
        root.draw(&Rectangle::new(
            [(bx, y), (bx + ctx.col_w, y + h)],
            BOX_EDGE.stroke_width(1),
        ))
        .map_err(draw_err)?;
        for (i, line) in p.info.iter().enumerate() {
            let fs = if line.bold {
                FontStyle::Bold
            } else {
                FontStyle::Normal
            };
            let st = style(LEGEND_PX, line.color, fs).pos(Pos::new(HPos::Left, VPos::Center));
            let t = fit_text(
                &line.text,
                LEGEND_PX,
                f64::from(ctx.col_w - 2 * INFO_PAD),
                line.bold,
            );
            let yc = y + INFO_PAD + i as i32 * INFO_ROW_H + INFO_ROW_H / 2;
            root.draw_text(&t, &st, (x0, yc)).map_err(draw_err)?;
        }
    }
    Ok(())
}
