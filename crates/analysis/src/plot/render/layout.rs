//! Where everything goes, in the order it is decided: the shared x range,
//! the series decimated to it, panel heights and y ticks, the columns left
//! and right of the plots, x ticks, the strip of shade and marker labels,
//! and last the panels' absolute positions.
//!
//! Layout is done here rather than by plotters because the SVG backend
//! cannot measure text: all widths come from [`text_width`], and every
//! plot rectangle of a figure gets the same left and right edge so the
//! panels' time axes line up exactly.

use plotters::style::RGBColor;

use super::spec::{PanelSpec, Spec, XScale};
use super::style::{
    darken, shade_tints, text_width, FIG_TITLE_H, INFO_PAD, LEGEND_GAP, LEGEND_PX, LEGEND_SAMPLE,
    MARGIN, MARKER, MAX_STRIP_ROWS, PANEL_GAP, PANEL_TITLE_EMPTY_H, PANEL_TITLE_H, RIGHT_MIN,
    STRIP_PX, STRIP_ROW_H, TICK_LEN, TICK_PX, X_LABEL_H, X_TICK_AREA, Y_LABEL_W,
};
use crate::plot::data::{self, Ticks};
use crate::plot::{PlotError, Shade};

/// A figure laid out: every position and tick drawing needs.
pub(super) struct Layout {
    pub x: XAxis,
    pub columns: Columns,
    /// One per panel of the spec, in order.
    pub panels: Vec<PanelLayout>,
    pub strip: Strip,
    /// Tint of each shaded interval of the spec, in order.
    pub tints: Vec<RGBColor>,
    pub page: Page,
}

impl Layout {
    /// Lays out a figure, or says why it cannot be.
    pub fn of(spec: &Spec) -> Result<Self, PlotError> {
        spec.check()?;
        let x = x_range(spec)?;
        let series = decimate(spec, x);
        let mut panels = measure_panels(spec, series, x)?;
        let columns = Columns::fit(spec, &panels)?;
        let x = XAxis {
            scale: spec.x_scale,
            lo: x.0,
            hi: x.1,
            ticks: x_ticks(spec.x_scale, x, columns.plot_w),
        };
        let tints = shade_tints(spec.shades);
        let strip = Strip::pack(spec, &x, &columns, &tints);
        let page = stack_panels(spec, &mut panels, strip.height);
        Ok(Self {
            x,
            columns,
            panels,
            strip,
            tints,
            page,
        })
    }
}

/// The shared x axis in axis space (log10 of the value on a log axis).
pub(super) struct XAxis {
    pub scale: XScale,
    pub lo: f64,
    pub hi: f64,
    pub ticks: Ticks,
}

impl XAxis {
    pub fn range(&self) -> (f64, f64) {
        (self.lo, self.hi)
    }
}

/// A series decimated in axis space.
pub(super) struct AxisSeries {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
}

/// Everything about one panel that drawing needs.
pub(super) struct PanelLayout {
    /// Height of the title row above the plot.
    pub title_h: i32,
    /// Top of the title row.
    pub title_top: i32,
    /// Top of the plot rectangle.
    pub plot_top: i32,
    pub plot_h: i32,
    pub y_range: (f64, f64),
    pub y_ticks: Ticks,
    /// One per series of the panel, in order.
    pub data: Vec<AxisSeries>,
    pub legend: bool,
}

/// The horizontal layout every panel shares.
pub(super) struct Columns {
    /// Left edge of the plot rectangles.
    pub plot_left: i32,
    pub plot_w: i32,
    /// Width of the y tick label area left of the plots.
    pub y_area_w: i32,
    /// Width of the legend and info column right of the plots (0 for none).
    pub col_w: i32,
}

/// Labels of shades and markers, packed into rows above the first panel.
pub(super) struct Strip {
    pub labels: Vec<StripLabel>,
    pub height: i32,
}

pub(super) struct StripLabel {
    pub text: String,
    /// Horizontal centre in pixels.
    pub center: f64,
    pub row: usize,
    pub color: RGBColor,
}

/// Vertical extent of the figure.
pub(super) struct Page {
    /// Bottom edge of the last plot rectangle.
    pub last_bottom: i32,
    pub height: i32,
}

/// Shared x range in axis space.
fn x_range(spec: &Spec) -> Result<(f64, f64), PlotError> {
    let tx = |v: f64| spec.x_scale.to_axis(v);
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
    data: &[AxisSeries],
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
    let ys = data.iter().flat_map(|s| {
        s.x.iter()
            .zip(&s.y)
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

/// Every series mapped to axis space and decimated to the figure's pixel
/// columns; masking to a fixed x range first keeps full resolution in a zoom.
fn decimate(spec: &Spec, (xlo, xhi): (f64, f64)) -> Vec<Vec<AxisSeries>> {
    spec.panels
        .iter()
        .map(|p| {
            p.series
                .iter()
                .map(|s| {
                    let xt: Vec<f64> = s.x.iter().map(|&v| spec.x_scale.to_axis(v)).collect();
                    // One column per pixel of the figure's width (the plot
                    // area is narrower): min/max per column keeps every peak.
                    let columns = spec.width as usize;
                    let (x, y) = if spec.x_range.is_some() {
                        let (mx, my) = data::mask_x(&xt, s.y, xlo, xhi);
                        data::decimate_to_columns(&mx, &my, Some((xlo, xhi)), columns)
                    } else {
                        data::decimate_to_columns(&xt, s.y, Some((xlo, xhi)), columns)
                    };
                    AxisSeries { x, y }
                })
                .collect()
        })
        .collect()
}

/// Vertical layout, first pass: each panel's heights, y range and y ticks.
fn measure_panels(
    spec: &Spec,
    series: Vec<Vec<AxisSeries>>,
    x: (f64, f64),
) -> Result<Vec<PanelLayout>, PlotError> {
    let mut panels = Vec::with_capacity(spec.panels.len());
    for (p, data) in spec.panels.iter().zip(series) {
        let title_h = if p.title.is_empty() {
            PANEL_TITLE_EMPTY_H
        } else {
            PANEL_TITLE_H
        };
        let plot_h = spec.panel_height as i32 - title_h - PANEL_GAP;
        let y_range = y_range(p, &data, x)?;
        let target = (plot_h / 32).clamp(2, 10) as usize;
        let y_ticks = if p.degree_ticks {
            data::degree_ticks(y_range.0, y_range.1, target)
        } else {
            data::linear_ticks(y_range.0, y_range.1, target)
        };
        panels.push(PanelLayout {
            title_h,
            title_top: 0,
            plot_top: 0,
            plot_h,
            y_range,
            y_ticks,
            data,
            legend: p.legend && p.series.len() > 1,
        });
    }
    Ok(panels)
}

impl Columns {
    /// Room for the widest y tick label left of the plots and for the
    /// widest legend or info line (at most 30 % of the width) right of them.
    fn fit(spec: &Spec, panels: &[PanelLayout]) -> Result<Self, PlotError> {
        let width = spec.width as i32;
        let tick_w = panels
            .iter()
            .flat_map(|p| p.y_ticks.labels())
            .map(|l| text_width(&l, TICK_PX))
            .fold(0.0, f64::max);
        let y_area_w = (tick_w.ceil() as i32 + 2 * TICK_LEN + 4).max(24);
        let plot_left = MARGIN + Y_LABEL_W + y_area_w;
        let max_col = (f64::from(width) * 0.3).max(120.0);
        let mut col_w = 0.0_f64;
        for (p, l) in spec.panels.iter().zip(panels) {
            if l.legend {
                for s in &p.series {
                    let w = text_width(s.label, LEGEND_PX) + f64::from(LEGEND_SAMPLE + 6);
                    col_w = col_w.max(w);
                }
            }
            for line in &p.info {
                col_w = col_w.max(text_width(&line.text, LEGEND_PX) + f64::from(2 * INFO_PAD));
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
        Ok(Self {
            plot_left,
            plot_w,
            y_area_w,
            col_w,
        })
    }
}

/// Decades on a log axis; on a linear one as many 1-2-5 ticks as fit the
/// plot width with room between their labels.
fn x_ticks(scale: XScale, (xlo, xhi): (f64, f64), plot_w: i32) -> Ticks {
    match scale {
        XScale::Log10 => data::log_ticks(xlo, xhi),
        XScale::Linear => {
            let mut target = (plot_w / 90).clamp(2, 12) as usize;
            loop {
                let t = data::linear_ticks(xlo, xhi, target);
                let need: f64 = t
                    .labels()
                    .iter()
                    .map(|l| text_width(l, TICK_PX) + 16.0)
                    .sum();
                if need <= f64::from(plot_w) * 0.8 || target <= 2 {
                    break t;
                }
                target -= 1;
            }
        }
    }
}

/// Places labels in the first row they fit without overlap.
struct StripPacker {
    left_px: f64,
    right_px: f64,
    /// Occupied (left, right) pixel spans of each row.
    rows: Vec<Vec<(f64, f64)>>,
    labels: Vec<StripLabel>,
}

impl StripPacker {
    /// Places `text` centred at `center` px (shifted to stay over the plot)
    /// in the first free row, opening a row only when `may_add_row`; a label
    /// that finds no room is dropped.
    fn place(&mut self, text: &str, center: f64, color: RGBColor, may_add_row: bool) {
        let w = text_width(text, STRIP_PX);
        let left = (center - w / 2.0).max(self.left_px).min(self.right_px - w);
        let right = left + w;
        let free =
            |row: &Vec<(f64, f64)>| row.iter().all(|&(a, b)| right + 8.0 < a || left > b + 8.0);
        let rows = &mut self.rows;
        let row = rows
            .iter()
            .position(free)
            .or_else(|| (may_add_row && rows.len() < MAX_STRIP_ROWS).then_some(rows.len()));
        if let Some(row) = row {
            if row == rows.len() {
                rows.push(Vec::new());
            }
            rows[row].push((left, right));
            self.labels.push(StripLabel {
                text: text.to_string(),
                center: left + w / 2.0,
                row,
                color,
            });
        }
    }
}

impl Strip {
    fn pack(spec: &Spec, x: &XAxis, columns: &Columns, tints: &[RGBColor]) -> Self {
        let (plot_left, plot_w) = (columns.plot_left, columns.plot_w);
        let (xlo, xhi) = x.range();
        let to_px = |v: f64| f64::from(plot_left) + (v - xlo) / (xhi - xlo) * f64::from(plot_w);
        let mut packer = StripPacker {
            left_px: f64::from(plot_left),
            right_px: f64::from(plot_left + plot_w),
            rows: Vec::new(),
            labels: Vec::new(),
        };
        // Events first: a marker is worth more than the n-th "ramp" label, and a
        // repeated shade label is only written where it fits in an existing row
        // (its tint already says what it is).
        for m in spec.markers {
            let x = spec.x_scale.to_axis(m.x);
            if !m.label.is_empty() && x.is_finite() && x >= xlo && x <= xhi {
                packer.place(&m.label, to_px(x), MARKER, true);
            }
        }
        let mut seen: Vec<&str> = Vec::new();
        for (s, tint) in spec.shades.iter().zip(tints) {
            if let Some((a, b)) = shade_span(s, x) {
                if !s.label.is_empty() {
                    let first = !seen.contains(&s.label.as_str());
                    if first {
                        seen.push(&s.label);
                    }
                    packer.place(&s.label, 0.5 * (to_px(a) + to_px(b)), darken(*tint), first);
                }
            }
        }
        let rows = packer.rows.len();
        Self {
            labels: packer.labels,
            height: rows as i32 * STRIP_ROW_H + if rows == 0 { 0 } else { 2 },
        }
    }
}

/// Visible part of a shaded interval in axis space.
pub(super) fn shade_span(s: &Shade, x: &XAxis) -> Option<(f64, f64)> {
    let (a, b) = (x.scale.to_axis(s.start), x.scale.to_axis(s.end));
    if !a.is_finite() || !b.is_finite() {
        return None;
    }
    let (a, b) = (a.min(b).max(x.lo), a.max(b).min(x.hi));
    (a < b).then_some((a, b))
}

/// Vertical layout, second pass: absolute positions below the figure
/// title, the strip above the first panel.
fn stack_panels(spec: &Spec, panels: &mut [PanelLayout], strip_h: i32) -> Page {
    let mut y = if spec.title.is_empty() {
        MARGIN
    } else {
        MARGIN / 2 + FIG_TITLE_H
    };
    for (i, p) in panels.iter_mut().enumerate() {
        p.title_top = y;
        p.plot_top = p.title_h + y + if i == 0 { strip_h } else { 0 };
        y = p.plot_top + p.plot_h + PANEL_GAP;
    }
    let last_bottom = panels.last().map_or(y, |p| p.plot_top + p.plot_h);
    let x_label_h = if spec.x_label.is_empty() {
        0
    } else {
        X_LABEL_H
    };
    Page {
        last_bottom,
        height: last_bottom + X_TICK_AREA + x_label_h + MARGIN,
    }
}
