//! The data series' polylines, written without plotters' SVG backend.
//!
//! plotters formats every coordinate of a path through `write!` and then
//! escapes the whole point list character by character: for the run's
//! figures (some 20 curves of up to 2000 points each, drawn twice) that was
//! most of the time `simulate` spent plotting. Here each curve is written
//! with `itoa` into a fragment of its own, and plotters draws a placeholder
//! path in its place, so the layer order stays what the drawing code says;
//! [`Fragments::splice`] swaps the placeholders for the fragments once the
//! document is done. The bytes are those plotters would write: the same
//! element and attributes, and dashes cut by plotters' own algorithm
//! (`DashedPathElement`), one polyline per dash.

use plotters::prelude::*;
use plotters::style::ShapeStyle;

/// A point in the SVG's pixels (plotters' `BackendCoord`).
type BackendCoord = (i32, i32);

use crate::plot::PlotError;

/// The placeholder path's style: a colour and width no figure uses.
const MARK_COLOR: RGBColor = RGBColor(1, 2, 3);
const MARK_WIDTH: u32 = 977;

/// How the placeholder begins in plotters' output.
const MARK_HEAD: &str =
    "<polyline fill=\"none\" opacity=\"1\" stroke=\"#010203\" stroke-width=\"977\" points=\"";
/// How every path element ends.
const TAIL: &str = "\"/>\n";

/// The curves written so far, in drawing order.
#[derive(Default)]
pub(super) struct Fragments {
    done: Vec<String>,
}

impl Fragments {
    /// The style of the placeholder to draw where the last fragment goes.
    pub(super) fn mark() -> ShapeStyle {
        MARK_COLOR.stroke_width(MARK_WIDTH)
    }

    /// Writes `points` as plotters draws a path of `style` (nothing for a
    /// transparent colour), solid or cut into dashes of `dash` (`on`, `off`
    /// pixels) as `DashedPathElement` cuts them.
    pub(super) fn push(
        &mut self,
        points: &[BackendCoord],
        style: &ShapeStyle,
        dash: Option<(i32, i32)>,
    ) {
        let color = style.color.to_backend_color();
        let mut out = String::new();
        if color.alpha != 0.0 {
            let (r, g, b) = color.rgb;
            let head = format!(
                "<polyline fill=\"none\" opacity=\"{}\" stroke=\"#{r:02X}{g:02X}{b:02X}\" stroke-width=\"{}\" points=\"",
                color.alpha, style.stroke_width
            );
            let mut path = |pts: &[BackendCoord]| {
                out.push_str(&head);
                let mut n = itoa::Buffer::new();
                for &(x, y) in pts {
                    out.push_str(n.format(x));
                    out.push(',');
                    out.push_str(n.format(y));
                    out.push(' ');
                }
                out.push_str(TAIL);
            };
            match dash {
                None => path(points),
                Some((on, off)) => dashes(points, on, off, path),
            }
        }
        self.done.push(out);
    }

    /// `svg` with each placeholder replaced by its fragment, in order.
    pub(super) fn splice(self, svg: &str) -> Result<String, PlotError> {
        let extra: usize = self.done.iter().map(String::len).sum();
        let mut out = String::with_capacity(svg.len() + extra);
        let mut rest = svg;
        let mut fragments = self.done.into_iter();
        while let Some(at) = rest.find(MARK_HEAD) {
            let end = rest[at..]
                .find(TAIL)
                .map(|e| at + e + TAIL.len())
                .ok_or_else(|| PlotError::Draw("unterminated curve placeholder".into()))?;
            let f = fragments
                .next()
                .ok_or_else(|| PlotError::Draw("a curve placeholder without its curve".into()))?;
            out.push_str(&rest[..at]);
            out.push_str(&f);
            rest = &rest[end..];
        }
        if fragments.next().is_some() {
            return Err(PlotError::Draw("a curve without its placeholder".into()));
        }
        out.push_str(rest);
        Ok(out)
    }
}

fn to_f((x, y): BackendCoord) -> (f32, f32) {
    (x as f32, y as f32)
}

fn to_i((x, y): (f32, f32)) -> BackendCoord {
    (x.round() as i32, y.round() as i32)
}

/// plotters' `DashedPathElement::draw` (0.3.7), step for step in `f32`, so
/// the dashes fall on the same pixels: `on` pixels drawn, `off` skipped,
/// measured along the path; each dash goes to `path`.
fn dashes(points: &[BackendCoord], on: i32, off: i32, mut path: impl FnMut(&[BackendCoord])) {
    let mut rest = points.iter().copied();
    let Some(first) = rest.next() else {
        return;
    };
    let mut start = to_f(first);
    let on = on.max(0) as f32;
    if on == 0.0 {
        return;
    }
    let off = off.max(0) as f32;
    let mut dist = 0.0f32;
    let mut solid = true;
    let mut queue = vec![to_i(start)];
    for curr in rest {
        let end = to_f(curr);
        while start != end {
            let (dx, dy) = (end.0 - start.0, end.1 - start.1);
            let d = dx.hypot(dy);
            let size = if solid { on } else { off };
            let left = size - dist;
            if left < d {
                let t = left / d;
                start = (start.0 + dx * t, start.1 + dy * t);
                dist += left;
            } else {
                start = end;
                dist += d;
            }
            if solid {
                queue.push(to_i(start));
            }
            if size <= dist {
                if solid {
                    path(&queue);
                    queue.clear();
                } else {
                    queue.push(to_i(start));
                }
                dist = 0.0;
                solid = !solid;
            }
        }
    }
    if queue.len() > 1 {
        path(&queue);
    }
}
