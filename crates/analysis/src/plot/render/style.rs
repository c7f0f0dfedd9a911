//! The look of every figure: colours, fonts, sizes and spacing, and text
//! measured and fitted without a font engine.

use plotters::prelude::*;

use crate::plot::{PlotError, Shade};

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
pub(super) const TICK_TEXT: RGBColor = RGBColor(68, 68, 68);
pub(super) const GRID_MAJOR: RGBColor = RGBColor(221, 221, 221);
pub(super) const GRID_MINOR: RGBColor = RGBColor(241, 241, 241);
pub(super) const FRAME: RGBColor = RGBColor(110, 110, 110);
pub(super) const REF: RGBColor = RGBColor(110, 110, 110);
pub(super) const MARKER: RGBColor = RGBColor(70, 70, 70);
pub(super) const BOX_FILL: RGBColor = RGBColor(248, 248, 248);
pub(super) const BOX_EDGE: RGBColor = RGBColor(200, 200, 200);

const FONT: &str = "sans-serif";
/// plotters-svg writes `font-size = size / 1.24`; sizes below are real px.
const SVG_FONT_SCALE: f64 = 1.24;
pub(super) const FIG_TITLE_PX: f64 = 17.0;
pub(super) const PANEL_TITLE_PX: f64 = 13.5;
pub(super) const LABEL_PX: f64 = 12.5;
pub(super) const TICK_PX: f64 = 11.5;
pub(super) const LEGEND_PX: f64 = 11.5;
pub(super) const STRIP_PX: f64 = 11.0;

pub(super) const MARGIN: i32 = 12;
pub(super) const FIG_TITLE_H: i32 = 34;
pub(super) const PANEL_TITLE_H: i32 = 22;
pub(super) const PANEL_TITLE_EMPTY_H: i32 = 8;
pub(super) const PANEL_GAP: i32 = 12;
pub(super) const STRIP_ROW_H: i32 = 15;
pub(super) const MAX_STRIP_ROWS: usize = 3;
pub(super) const TICK_LEN: i32 = 4;
/// plotters puts labels 2 × tick length from the axis.
pub(super) const X_TICK_AREA: i32 = 2 * TICK_LEN + 16;
pub(super) const X_LABEL_H: i32 = 20;
pub(super) const Y_LABEL_W: i32 = 20;
pub(super) const LEGEND_GAP: i32 = 16;
pub(super) const LEGEND_SAMPLE: i32 = 28;
pub(super) const LEGEND_ROW_H: i32 = 17;
pub(super) const INFO_ROW_H: i32 = 16;
pub(super) const INFO_PAD: i32 = 6;
/// Right margin without a legend: room for half of the last x tick label.
pub(super) const RIGHT_MIN: i32 = 24;

pub(super) fn draw_err<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError::Draw(e.to_string())
}

pub(super) fn style(px: f64, color: RGBColor, font_style: FontStyle) -> TextStyle<'static> {
    (FONT, px * SVG_FONT_SCALE, font_style)
        .into_font()
        .color(&color)
}

/// Shortens `s` with an ellipsis in the middle until it fits `max_w` pixels.
///
/// The middle, because labels of one legend tend to share a prefix and
/// differ at the end ("pressure p_A", "pressure p_B").
pub(super) fn fit_text(s: &str, px: f64, max_w: f64, bold: bool) -> String {
    let width = |t: &str| {
        if bold {
            text_width_bold(t, px)
        } else {
            text_width(t, px)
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

/// Rough rendered width of `s` in pixels at font size `px` (DejaVu/Liberation
/// Sans metrics). The SVG backend cannot measure text, and plotters' own
/// estimate is too narrow, so layout uses this to keep labels apart.
pub(super) fn text_width(s: &str, px: f64) -> f64 {
    s.chars()
        .map(|c| match c {
            'i' | 'j' | 'l' | '.' | ',' | ':' | ';' | '\'' | '|' | '!' | ' ' => 0.32,
            '(' | ')' | '[' | ']' | 'f' | 't' | 'r' | '-' | '/' => 0.4,
            'm' | 'w' | 'M' | 'W' | '%' | '@' => 0.9,
            c if c.is_ascii_uppercase() => 0.7,
            c if c.is_ascii_digit() => 0.64,
            _ => 0.6,
        })
        .sum::<f64>()
        * px
}

/// [`text_width`] for bold text, which DejaVu/Liberation set about 12 % wider.
pub(super) fn text_width_bold(s: &str, px: f64) -> f64 {
    text_width(s, px) * 1.12
}

/// The colour of a label written for a shaded interval of tint `c`.
pub(super) fn darken(c: RGBColor) -> RGBColor {
    RGBColor(
        (f64::from(c.0) * 0.6) as u8,
        (f64::from(c.1) * 0.6) as u8,
        (f64::from(c.2) * 0.6) as u8,
    )
}

/// One tint per distinct shade label, in order of first appearance.
pub(super) fn shade_tints(shades: &[Shade]) -> Vec<RGBColor> {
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
