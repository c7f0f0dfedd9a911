//! Drawing a laid-out figure with plotters' SVG backend: the figure title,
//! each panel (shading, grid, reference lines, series, stems, frame, titles,
//! legend and info column), the label strip and the x label.

use std::ops::Range;

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::layout::{shade_span, Layout, PanelLayout};
use super::lines::Fragments;
use super::spec::{PanelSpec, SeriesSpec, Spec};
use super::style::{
    draw_err, fit_text, style, text_width, BOX_EDGE, BOX_FILL, FIG_TITLE_PX, FRAME, GRID_MAJOR,
    GRID_MINOR, INFO_PAD, INFO_ROW_H, LABEL_PX, LEGEND_GAP, LEGEND_PX, LEGEND_ROW_H, LEGEND_SAMPLE,
    MARGIN, MARKER, PANEL_TITLE_H, PANEL_TITLE_PX, REF, STRIP_PX, STRIP_ROW_H, TEXT, TICK_LEN,
    TICK_PX, TICK_TEXT, X_TICK_AREA, Y_LABEL_W,
};
use crate::plot::data::{self, Rect, Ticks};
use crate::plot::{LineStyle, PlotError};

/// Draws the figure into an SVG document.
pub(super) fn figure(spec: &Spec, layout: &Layout) -> Result<String, PlotError> {
    let mut buf = String::new();
    let mut lines = Fragments::default();
    {
        let root = SVGBackend::with_string(&mut buf, (spec.width, layout.page.height as u32))
            .into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        let ctx = Ctx {
            root: &root,
            spec,
            layout,
        };
        draw_title(&ctx)?;
        let n = spec.panels.len();
        for (i, (p, l)) in spec.panels.iter().zip(&layout.panels).enumerate() {
            draw_panel(&ctx, p, l, i + 1 == n, &mut lines)?;
        }
        draw_strip(&ctx)?;
        draw_x_label(&ctx)?;
        root.present().map_err(draw_err)?;
    }
    lines.splice(&buf)
}

/// What every drawing step needs.
struct Ctx<'a, 'b> {
    root: &'a DrawingArea<SVGBackend<'b>, Shift>,
    spec: &'a Spec<'a>,
    layout: &'a Layout,
}

fn draw_title(ctx: &Ctx) -> Result<(), PlotError> {
    let spec = ctx.spec;
    if !spec.title.is_empty() {
        let width = spec.width as i32;
        let st = style(FIG_TITLE_PX, TEXT, FontStyle::Bold).pos(Pos::new(HPos::Center, VPos::Top));
        let t = fit_text(
            spec.title,
            FIG_TITLE_PX,
            f64::from(width - 2 * MARGIN),
            true,
        );
        ctx.root
            .draw_text(&t, &st, (width / 2, MARGIN))
            .map_err(draw_err)?;
    }
    Ok(())
}

/// Shade and marker labels in the strip above the first panel.
fn draw_strip(ctx: &Ctx) -> Result<(), PlotError> {
    let strip = &ctx.layout.strip;
    if let Some(first) = ctx.layout.panels.first() {
        let top = first.plot_top - strip.height;
        for s in &strip.labels {
            let st = style(STRIP_PX, s.color, FontStyle::Italic)
                .pos(Pos::new(HPos::Center, VPos::Center));
            let yc = top + s.row as i32 * STRIP_ROW_H + STRIP_ROW_H / 2;
            ctx.root
                .draw_text(&s.text, &st, (s.center.round() as i32, yc))
                .map_err(draw_err)?;
        }
    }
    Ok(())
}

fn draw_x_label(ctx: &Ctx) -> Result<(), PlotError> {
    if !ctx.spec.x_label.is_empty() {
        let c = &ctx.layout.columns;
        let plot_cx = c.plot_left + c.plot_w / 2;
        let st = style(LABEL_PX, TEXT, FontStyle::Normal).pos(Pos::new(HPos::Center, VPos::Top));
        let y = ctx.layout.page.last_bottom + X_TICK_AREA + 2;
        ctx.root
            .draw_text(ctx.spec.x_label, &st, (plot_cx, y))
            .map_err(draw_err)?;
    }
    Ok(())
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

/// One panel: its plot in layers from back to front, then its titles and
/// the column right of it.
fn draw_panel(
    ctx: &Ctx,
    p: &PanelSpec,
    l: &PanelLayout,
    bottom: bool,
    lines: &mut Fragments,
) -> Result<(), PlotError> {
    let xa = &ctx.layout.x;
    let c = &ctx.layout.columns;
    let (xlo, xhi) = xa.range();
    let (ylo, yhi) = l.y_range;
    let x_area = if bottom { X_TICK_AREA } else { 0 };
    let area = ctx.root.clone().shrink(
        (c.plot_left - c.y_area_w, l.plot_top),
        (c.y_area_w + c.plot_w, l.plot_h + x_area),
    );
    let mut chart: Chart = ChartBuilder::on(&area)
        .margin(0)
        .x_label_area_size(x_area)
        .y_label_area_size(c.y_area_w)
        .build_cartesian_2d(
            Axis::new(xlo, xhi, &xa.ticks),
            Axis::new(ylo, yhi, &l.y_ticks),
        )
        .map_err(draw_err)?;
    let rect = Rect {
        x0: xlo,
        x1: xhi,
        y0: ylo,
        y1: yhi,
    };
    // Shading first so grid and data stay on top of it.
    draw_shading(ctx, &mut chart, &rect)?;
    draw_grid(&mut chart, &xa.ticks, &l.y_ticks)?;
    draw_guides(ctx, &mut chart, p, &rect)?;
    draw_data(&mut chart, p, l, &rect, lines)?;
    draw_stems(ctx, &mut chart, p, &rect)?;
    let plot_right = draw_frame(ctx, &chart)?;
    draw_titles(ctx, p, l)?;
    draw_column(ctx, p, l, plot_right)
}

fn draw_shading(ctx: &Ctx, chart: &mut Chart, rect: &Rect) -> Result<(), PlotError> {
    for (s, tint) in ctx.spec.shades.iter().zip(&ctx.layout.tints) {
        if let Some((a, b)) = shade_span(s, &ctx.layout.x) {
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(a, rect.y0), (b, rect.y1)],
                    tint.mix(0.13).filled(),
                )))
                .map_err(draw_err)?;
        }
    }
    Ok(())
}

/// Grid lines, axes, tick marks and tick labels.
fn draw_grid(chart: &mut Chart, x_ticks: &Ticks, y_ticks: &Ticks) -> Result<(), PlotError> {
    let xf = x_ticks.format;
    let yf = y_ticks.format;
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
        .map_err(draw_err)
}

/// Horizontal reference lines, event markers and the panel's vertical lines.
fn draw_guides(ctx: &Ctx, chart: &mut Chart, p: &PanelSpec, rect: &Rect) -> Result<(), PlotError> {
    let (xlo, xhi, ylo, yhi) = (rect.x0, rect.x1, rect.y0, rect.y1);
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
    let scale = ctx.layout.x.scale;
    for m in ctx.spec.markers {
        vline(chart, scale.to_axis(m.x), MARKER, (5, 3))?;
    }
    for &(x, color) in &p.v_lines {
        vline(chart, scale.to_axis(x), color, (2, 3))?;
    }
    Ok(())
}

/// The panel's series, clipped to the plot.
fn draw_data(
    chart: &mut Chart,
    p: &PanelSpec,
    l: &PanelLayout,
    rect: &Rect,
    lines: &mut Fragments,
) -> Result<(), PlotError> {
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
        if let (Some(s), Some(d)) = (p.series.get(i), l.data.get(i)) {
            draw_series(chart, s, data::clip_runs(&d.x, &d.y, rect), lines)?;
        }
    }
    Ok(())
}

/// Margin bars, clipped to the plot, with a dot at their end.
fn draw_stems(ctx: &Ctx, chart: &mut Chart, p: &PanelSpec, rect: &Rect) -> Result<(), PlotError> {
    for st in &p.stems {
        let x = ctx.layout.x.scale.to_axis(st.x);
        let runs = data::clip_runs(&[x, x], &[st.y0, st.y1], rect);
        for run in &runs {
            chart
                .draw_series(LineSeries::new(
                    run.iter().copied(),
                    st.color.stroke_width(3),
                ))
                .map_err(draw_err)?;
        }
        if rect.contains((x, st.y1)) {
            chart
                .draw_series(std::iter::once(Circle::new(
                    (x, st.y1),
                    4,
                    st.color.filled(),
                )))
                .map_err(draw_err)?;
        }
    }
    Ok(())
}

/// Frame on top of everything, like a printed axes box; returns the plot's
/// right edge in pixels. plotters draws its axis lines one pixel outside
/// the plotting area (left, bottom), so the frame uses the same pixels
/// instead of doubling them.
fn draw_frame(ctx: &Ctx, chart: &Chart) -> Result<i32, PlotError> {
    let (xr, yr) = chart.plotting_area().get_pixel_range();
    ctx.root
        .draw(&Rectangle::new(
            [(xr.start - 1, yr.start), (xr.end - 1, yr.end)],
            FRAME.stroke_width(1),
        ))
        .map_err(draw_err)?;
    Ok(xr.end)
}

fn draw_series(
    chart: &mut Chart,
    s: &SeriesSpec,
    runs: Vec<Vec<(f64, f64)>>,
    lines: &mut Fragments,
) -> Result<(), PlotError> {
    let line = s.color.stroke_width(2);
    let dot = |p: (f64, f64), r: u32| Circle::new(p, r, s.color.filled());
    for run in runs {
        let drawn_as_line = matches!(
            s.style,
            LineStyle::Solid | LineStyle::Dashed | LineStyle::Dotted | LineStyle::LinePoints
        );
        if drawn_as_line && run.len() == 1 {
            // An isolated sample between gaps: a dot, or it would vanish.
            chart
                .draw_series(run.iter().map(|&p| dot(p, 2)))
                .map_err(draw_err)?;
            continue;
        }
        match s.style {
            LineStyle::Solid => curve(chart, &run, &line, None, lines)?,
            LineStyle::Dashed => curve(chart, &run, &line, Some((7, 4)), lines)?,
            LineStyle::Dotted => curve(chart, &run, &line, Some((2, 3)), lines)?,
            LineStyle::Points => {
                chart
                    .draw_series(run.into_iter().map(|p| dot(p, 3)))
                    .map_err(draw_err)?;
            }
            LineStyle::LinePoints => {
                curve(chart, &run, &line, None, lines)?;
                chart
                    .draw_series(run.into_iter().map(|p| dot(p, 3)))
                    .map_err(draw_err)?;
            }
        }
    }
    Ok(())
}

/// A curve through `run`, solid or dashed (`on`, `off` pixels), as
/// `LineSeries` or `DashedLineSeries` would draw it: written by
/// [`Fragments`], with a placeholder drawn here for it.
fn curve(
    chart: &mut Chart,
    run: &[(f64, f64)],
    style: &ShapeStyle,
    dash: Option<(i32, i32)>,
    lines: &mut Fragments,
) -> Result<(), PlotError> {
    let Some(&first) = run.first() else {
        return Ok(());
    };
    let px: Vec<(i32, i32)> = run.iter().map(|p| chart.backend_coord(p)).collect();
    lines.push(&px, style, dash);
    chart
        .plotting_area()
        .draw(&PathElement::new(vec![first], Fragments::mark()))
        .map_err(draw_err)
}

fn draw_titles(ctx: &Ctx, p: &PanelSpec, l: &PanelLayout) -> Result<(), PlotError> {
    let root = ctx.root;
    let c = &ctx.layout.columns;
    if !p.title.is_empty() {
        let st = style(PANEL_TITLE_PX, TEXT, FontStyle::Bold).pos(Pos::new(HPos::Left, VPos::Top));
        let t = fit_text(p.title, PANEL_TITLE_PX, f64::from(c.plot_w), true);
        root.draw_text(&t, &st, (c.plot_left, l.title_top + 4))
            .map_err(draw_err)?;
    }
    if !p.y_label.is_empty() {
        // Shrink a long label rather than let it run into the next panel.
        let avail = f64::from(l.plot_h + PANEL_TITLE_H);
        let w = text_width(p.y_label, LABEL_PX);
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
    let c = &ctx.layout.columns;
    let x0 = plot_right + LEGEND_GAP;
    let text_max = f64::from(c.col_w - LEGEND_SAMPLE - 6);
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
            [(bx, y), (bx + c.col_w, y + h)],
            BOX_FILL.filled(),
        ))
        .map_err(draw_err)?;
        root.draw(&Rectangle::new(
            [(bx, y), (bx + c.col_w, y + h)],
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
                f64::from(c.col_w - 2 * INFO_PAD),
                line.bold,
            );
            let yc = y + INFO_PAD + i as i32 * INFO_ROW_H + INFO_ROW_H / 2;
            root.draw_text(&t, &st, (x0, yc)).map_err(draw_err)?;
        }
    }
    Ok(())
}
