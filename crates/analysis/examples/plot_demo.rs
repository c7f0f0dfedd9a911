//! Writes demo figures (time series, Bode, XY) with synthetic drive data so
//! the look of `wl_analysis::plot` can be checked by eye.
//!
//! `cargo run -p wl-analysis --example plot_demo [OUT_DIR]` (default `/tmp`)
//! writes `plot-demo.svg`, `bode-demo.svg` and `xy-demo.svg`.

use std::error::Error;
use std::path::PathBuf;

use wl_analysis::plot::{
    write_bode_svg, write_svg, Bode, BodeCurve, Figure, LineStyle, Margin, Panel, Series,
};

/// Piecewise-linear speed setpoint with ramps, and the ramp intervals.
fn setpoint(t: f64) -> f64 {
    let knots = [
        (0.0, 0.0),
        (2.0, 0.0),
        (7.0, 3.0),
        (20.0, 3.0),
        (23.0, 1.5),
        (35.0, 1.5),
        (40.0, 4.0),
        (60.0, 4.0),
    ];
    for w in knots.windows(2) {
        let ((t0, v0), (t1, v1)) = (w[0], w[1]);
        if t <= t1 {
            return v0 + (v1 - v0) * ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
        }
    }
    4.0
}

/// Frequency response of `Kp (1 + 1/(Ti s)) · G(s)` with a lightly damped
/// drive, a pump lag and a transport delay.
fn open_loop(label: &str, kp: f64, w: &[f64]) -> BodeCurve {
    let (wn, zeta, ti, tp, delay) = (6.0, 0.35, 2.0, 0.1, 0.02);
    let (mag_db, phase_deg) = w
        .iter()
        .map(|&w| {
            let re = 1.0 - (w / wn).powi(2);
            let im = 2.0 * zeta * w / wn;
            let drive = 1.0 / re.hypot(im);
            let pump = 1.0 / (1.0 + (w * tp).powi(2)).sqrt();
            let pi = kp * (1.0 + 1.0 / (w * ti).powi(2)).sqrt();
            let phase = -im.atan2(re) - (w * tp).atan() - (1.0 / (w * ti)).atan() - w * delay;
            (20.0 * (drive * pump * pi).log10(), phase.to_degrees())
        })
        .unzip();
    BodeCurve {
        label: label.to_string(),
        freq_rad_s: w.to_vec(),
        mag_db,
        phase_deg,
    }
}

/// First crossing of `level` by `v`, linearly interpolated in log frequency.
fn crossing(w: &[f64], v: &[f64], level: f64) -> Option<(f64, usize, f64)> {
    (1..w.len()).find_map(|i| {
        let (a, b) = (v[i - 1] - level, v[i] - level);
        (a.signum() != b.signum()).then(|| {
            let t = a / (a - b);
            let lw = w[i - 1].log10() + t * (w[i].log10() - w[i - 1].log10());
            (10f64.powf(lw), i, t)
        })
    })
}

/// Gain and phase margins read off a sampled response, as analysis code would.
fn margins_of(c: &BodeCurve) -> Margin {
    let lerp = |v: &[f64], i: usize, t: f64| v[i - 1] + t * (v[i] - v[i - 1]);
    let gc = crossing(&c.freq_rad_s, &c.mag_db, 0.0);
    let pc = crossing(&c.freq_rad_s, &c.phase_deg, -180.0);
    Margin {
        label: c.label.clone(),
        gain_margin_db: pc.map(|(_, i, t)| -lerp(&c.mag_db, i, t)),
        phase_margin_deg: gc.map(|(_, i, t)| 180.0 + lerp(&c.phase_deg, i, t)),
        gain_crossover_rad_s: gc.map(|g| g.0),
        phase_crossover_rad_s: pc.map(|p| p.0),
    }
}

fn main() -> Result<(), Box<dyn Error>> {
    let out = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("/tmp"));

    // 60 s at 1 kHz: 60 000 samples per series, decimated on the way out.
    let dt = 1e-3;
    let t: Vec<f64> = (0..60_000).map(|i| i as f64 * dt).collect();
    let v_ref: Vec<f64> = t.iter().map(|&t| setpoint(t)).collect();
    let mut v = vec![0.0; t.len()];
    let mut eps = vec![0.0; t.len()];
    let mut p = vec![0.0; t.len()];
    let mut noise = 0.1_f64;
    for i in 1..t.len() {
        noise = (noise * 997.0 + 0.123).fract();
        let load = if t[i] > 45.0 && t[i] < 50.0 { 0.6 } else { 0.0 };
        let e = v_ref[i] - v[i - 1];
        eps[i] = (0.25 * v_ref[i] + 0.8 * e).clamp(-1.0, 1.0);
        v[i] = v[i - 1] + dt * (2.0 * (eps[i] * 4.2 - v[i - 1]) - load);
        p[i] = 40.0 + 120.0 * e.abs() + 150.0 * load + 3.0 * (noise - 0.5);
    }
    // A sensor dropout: the pressure log has NaN for half a second.
    for x in p.iter_mut().skip(30_000).take(500) {
        *x = f64::NAN;
    }
    let n_e: Vec<f64> = eps.iter().map(|e| 1500.0 + 300.0 * e.abs()).collect();

    let fig = Figure::new("Cruise control: speed steps with ramps", "Time [s]")
        .with_panel(
            Panel::new("Vehicle speed", "v [m/s]")
                .with_series(Series::dashed("setpoint", t.clone(), v_ref))
                .with_series(Series::new("simulated", t.clone(), v)),
        )
        .with_panel(
            Panel::new("Pump displacement", "ε_p [-]")
                .with_series(Series::new("command", t.clone(), eps))
                .with_y_range(-1.05, 1.05),
        )
        .with_panel(
            Panel::new("High-pressure line", "p_HP [bar]").with_series(Series::new(
                "p_A",
                t.clone(),
                p,
            )),
        )
        .with_panel(
            Panel::new("Diesel engine", "n_e [rpm]")
                .with_series(Series::new("n_e", t.clone(), n_e))
                .with_series(
                    Series::new("idle", vec![0.0, 60.0], vec![800.0, 800.0])
                        .with_style(LineStyle::Dotted),
                ),
        )
        .with_shade(2.0, 7.0, "ramp")
        .with_shade(20.0, 23.0, "ramp")
        .with_shade(35.0, 40.0, "ramp")
        .with_shade(45.0, 50.0, "bucket load")
        .with_marker(30.0, "sensor dropout");
    write_svg(&fig, &out.join("plot-demo.svg"))?;

    // Open loop of a PI speed controller on a second-order drive with a
    // first-order pump and a small transport delay.
    let w: Vec<f64> = (0..400)
        .map(|i| 10f64.powf(-2.0 + 4.0 * i as f64 / 399.0))
        .collect();
    let bode = Bode::new("Speed loop L(jω): PI controller, two gains")
        .with_curve(open_loop("K_p = 0.8", 0.8, &w))
        .with_curve(open_loop("K_p = 2.5", 2.5, &w));
    let margins: Vec<Margin> = bode.curves.iter().map(margins_of).collect();
    let bode = margins.into_iter().fold(bode, Bode::with_margin);
    write_bode_svg(&bode, &out.join("bode-demo.svg"))?;

    // Steady-state speed over pump stroke, measured points and a model line.
    let stroke: Vec<f64> = (0..=10).map(|i| i as f64 / 10.0).collect();
    let measured: Vec<f64> = stroke
        .iter()
        .map(|s| 4.2 * s - 0.3 * s * s + 0.05 * (s * 37.0).sin())
        .collect();
    let model: Vec<f64> = stroke.iter().map(|s| 4.2 * s - 0.3 * s * s).collect();
    let xy = Figure {
        width_px: 700,
        panel_height_px: 380,
        ..Figure::new("Steady-state speed characteristic", "Pump stroke ε_p [-]")
    }
    .with_panel(
        Panel::new("Speed over pump stroke at n_e = 1800 rpm", "v [m/s]")
            .with_series(
                Series::new("simulation", stroke.clone(), measured).with_style(LineStyle::Points),
            )
            .with_series(Series::dashed("model", stroke, model)),
    );
    write_svg(&xy, &out.join("xy-demo.svg"))?;
    Ok(())
}
