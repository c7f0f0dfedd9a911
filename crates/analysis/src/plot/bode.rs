//! Bode figures: magnitude and phase over a log frequency axis, with gain
//! and phase margins drawn as bars and listed in a text box, so a loop-shaping
//! result can be judged from the picture alone.

use std::path::Path;

use super::render::{self, InfoLine, PanelSpec, SeriesSpec, Spec, Stem, XScale};
use super::{write_file, LineStyle, PlotError};

/// One frequency response, e.g. the open loop L(jω) of a speed controller.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct BodeCurve {
    /// Legend text; also matches a [`Margin`] to this curve's colour.
    pub label: String,
    /// Frequencies in rad/s; non-positive or non-finite ones are skipped.
    pub freq_rad_s: Vec<f64>,
    /// |G(jω)| in dB, same length as `freq_rad_s`.
    pub mag_db: Vec<f64>,
    /// arg G(jω) in degrees (unwrapped or not), same length as `freq_rad_s`.
    pub phase_deg: Vec<f64>,
}

/// Stability margins of one loop, as computed by the analysis code.
///
/// `None` means "not available" (e.g. no −180° crossing, so no finite gain
/// margin); the text box says so rather than inventing a number.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Margin {
    /// Which loop; equal to a curve's label to share its colour.
    pub label: String,
    /// Gain margin in dB (positive = stable).
    pub gain_margin_db: Option<f64>,
    /// Phase margin in degrees (positive = stable).
    pub phase_margin_deg: Option<f64>,
    /// Frequency where |L| = 0 dB, in rad/s (where the phase margin is read).
    pub gain_crossover_rad_s: Option<f64>,
    /// Frequency where arg L = −180°, in rad/s (where the gain margin is read).
    pub phase_crossover_rad_s: Option<f64>,
}

/// A Bode figure: a magnitude panel over a phase panel.
#[derive(Debug, Clone, PartialEq)]
pub struct Bode {
    /// Heading of the figure.
    pub title: String,
    /// Frequency responses, drawn in palette order.
    pub curves: Vec<BodeCurve>,
    /// Margins to mark; each is drawn in the colour of the curve with the
    /// same label (or by position if none matches).
    pub margins: Vec<Margin>,
    /// Fixed frequency range in rad/s; `None` spans whole decades of the data.
    pub freq_range_rad_s: Option<(f64, f64)>,
    /// Total width in pixels (320…16000).
    pub width_px: u32,
    /// Height of each of the two panels, in pixels (100…4000).
    pub panel_height_px: u32,
}

impl Default for Bode {
    fn default() -> Self {
        Self {
            title: String::new(),
            curves: Vec::new(),
            margins: Vec::new(),
            freq_range_rad_s: None,
            width_px: 900,
            panel_height_px: 260,
        }
    }
}

impl Bode {
    /// Empty Bode figure of the default size.
    pub fn new(title: impl Into<String>) -> Self {
        Self {
            title: title.into(),
            ..Self::default()
        }
    }

    /// Adds a curve.
    pub fn with_curve(mut self, curve: BodeCurve) -> Self {
        self.curves.push(curve);
        self
    }

    /// Adds a set of margins.
    pub fn with_margin(mut self, margin: Margin) -> Self {
        self.margins.push(margin);
        self
    }
}

/// Linear interpolation of `v` at `w` over log10 frequency, on the first
/// segment of valid samples that brackets `w`.
fn interp_log(freq: &[f64], v: &[f64], w: f64) -> Option<f64> {
    if !w.is_finite() || w <= 0.0 {
        return None;
    }
    let lw = w.log10();
    freq.windows(2).zip(v.windows(2)).find_map(|(f, v)| {
        let ok = f[0] > 0.0 && f[1] > 0.0 && f[0].is_finite() && f[1].is_finite();
        if !ok || !v[0].is_finite() || !v[1].is_finite() {
            return None;
        }
        let (a, b) = (f[0].log10(), f[1].log10());
        let (lo, hi) = (a.min(b), a.max(b));
        if lw < lo || lw > hi {
            return None;
        }
        if a == b {
            return Some(v[0]);
        }
        Some(v[0] + (lw - a) / (b - a) * (v[1] - v[0]))
    })
}

fn finite_pos(v: Option<f64>) -> Option<f64> {
    v.filter(|w| w.is_finite() && *w > 0.0)
}

fn at(w: Option<f64>) -> String {
    match finite_pos(w) {
        Some(w) => format!(" at {} rad/s", super::data::fmt_sig(w, 3)),
        None => String::new(),
    }
}

/// Renders a Bode figure to an SVG document in memory.
pub fn render_bode_svg(b: &Bode) -> Result<String, PlotError> {
    for c in &b.curves {
        for (panel, n) in [("Magnitude", c.mag_db.len()), ("Phase", c.phase_deg.len())] {
            if n != c.freq_rad_s.len() {
                return Err(PlotError::LengthMismatch {
                    panel: panel.to_string(),
                    series: c.label.clone(),
                    x_len: c.freq_rad_s.len(),
                    y_len: n,
                });
            }
        }
    }
    // The y labels say what each panel is; titles would only repeat them.
    let mut mag = PanelSpec::new("", "Magnitude [dB]", None);
    let mut phase = PanelSpec::new("", "Phase [deg]", None);
    phase.degree_ticks = true;
    phase.legend = false;
    mag.ref_lines.push(0.0);
    phase.ref_lines.push(-180.0);
    for (i, c) in b.curves.iter().enumerate() {
        let color = render::palette(i);
        // Responses often coincide (a gain change leaves the phase alone), so
        // styles cycle too and an upper curve never fully hides a lower one.
        let style = [LineStyle::Solid, LineStyle::Dashed, LineStyle::Dotted][i % 3];
        for (panel, y) in [(&mut mag, &c.mag_db), (&mut phase, &c.phase_deg)] {
            panel.series.push(SeriesSpec {
                label: &c.label,
                x: &c.freq_rad_s,
                y,
                style,
                color,
            });
        }
    }
    let mut info = Vec::new();
    for (j, m) in b.margins.iter().enumerate() {
        let curve = b.curves.iter().position(|c| c.label == m.label);
        let color = render::palette(curve.unwrap_or(j));
        let curve = curve.and_then(|i| b.curves.get(i));
        if let (Some(w), Some(gm)) = (
            finite_pos(m.phase_crossover_rad_s),
            m.gain_margin_db.filter(|g| g.is_finite()),
        ) {
            let y1 = curve
                .and_then(|c| interp_log(&c.freq_rad_s, &c.mag_db, w))
                .unwrap_or(-gm);
            mag.stems.push(Stem {
                x: w,
                y0: 0.0,
                y1,
                color,
            });
            mag.include_y.extend([0.0, y1]);
            mag.v_lines.push((w, color));
            phase.v_lines.push((w, color));
        }
        if let (Some(w), Some(pm)) = (
            finite_pos(m.gain_crossover_rad_s),
            m.phase_margin_deg.filter(|p| p.is_finite()),
        ) {
            // End the bar on the curve and start it on the −180° + k·360°
            // line the margin is counted from, so unwrapped phase works.
            let y1 = curve
                .and_then(|c| interp_log(&c.freq_rad_s, &c.phase_deg, w))
                .unwrap_or(-180.0 + pm);
            let y0 = -180.0 + 360.0 * ((y1 - pm + 180.0) / 360.0).round();
            if (y0 + 180.0).abs() > 1.0 {
                phase.ref_lines.push(y0);
            }
            phase.stems.push(Stem {
                x: w,
                y0,
                y1,
                color,
            });
            phase.include_y.extend([y0, y1]);
            mag.v_lines.push((w, color));
            phase.v_lines.push((w, color));
        }
        if !m.label.is_empty() {
            info.push(InfoLine {
                text: m.label.clone(),
                color,
                bold: true,
            });
        }
        let gm = match m.gain_margin_db {
            Some(g) if g.is_finite() => format!("GM = {g:.1} dB{}", at(m.phase_crossover_rad_s)),
            Some(g) if g > 0.0 => "GM = ∞".to_string(),
            _ => "GM: n/a".to_string(),
        };
        let pm = match m.phase_margin_deg {
            Some(p) if p.is_finite() => format!("PM = {p:.1}°{}", at(m.gain_crossover_rad_s)),
            _ => "PM: n/a".to_string(),
        };
        for text in [gm, pm] {
            info.push(InfoLine {
                text,
                color: render::TEXT,
                bold: false,
            });
        }
    }
    if b.curves.len() > 1 {
        phase.info = info;
    } else {
        mag.info = info;
    }
    let spec = Spec {
        title: &b.title,
        x_label: "Frequency [rad/s]",
        x_scale: XScale::Log10,
        x_range: b.freq_range_rad_s,
        x_pad: 0.0,
        panels: vec![mag, phase],
        shades: &[],
        markers: &[],
        width: b.width_px,
        panel_height: b.panel_height_px,
    };
    render::render(&spec)
}

/// Renders a Bode figure and writes it to `path`.
pub fn write_bode_svg(b: &Bode, path: &Path) -> Result<(), PlotError> {
    let svg = render_bode_svg(b)?;
    write_file(path, &svg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolation_over_log_frequency() {
        let f = [1.0, 10.0, 100.0];
        let v = [0.0, -20.0, -40.0];
        let y = interp_log(&f, &v, 10f64.sqrt()).unwrap_or(f64::NAN);
        assert!((y + 10.0).abs() < 1e-9);
        assert_eq!(interp_log(&f, &v, 1000.0), None);
        assert_eq!(interp_log(&f, &v, -1.0), None);
    }
}
