//! Behaviour of `wl_analysis::plot` as a user of the crate sees it: what ends
//! up in the SVG, and that bad input gives errors or gaps, never panics.

use wl_analysis::plot::{
    decimate_min_max, render_bode_svg, render_svg, write_svg, Bode, BodeCurve, Figure, LineStyle,
    Margin, Panel, PlotError, Series,
};

/// Contents of all `<text>` elements, trimmed.
fn texts(svg: &str) -> Vec<String> {
    svg.split("<text")
        .skip(1)
        .filter_map(|chunk| {
            let start = chunk.find('>')? + 1;
            let end = chunk.find("</text>")?;
            Some(chunk[start..end].trim().to_string())
        })
        .collect()
}

/// Point lists of all polylines drawn in `stroke` colour.
fn polylines(svg: &str, stroke: &str) -> Vec<Vec<(i32, i32)>> {
    svg.split("<polyline")
        .skip(1)
        .filter(|c| c.contains(&format!("stroke=\"{stroke}\"")))
        .filter_map(|c| {
            let pts = c.split("points=\"").nth(1)?.split('"').next()?;
            Some(
                pts.split_whitespace()
                    .filter_map(|p| {
                        let (x, y) = p.split_once(',')?;
                        Some((x.parse().ok()?, y.parse().ok()?))
                    })
                    .collect(),
            )
        })
        .collect()
}

fn time(n: usize, dt: f64) -> Vec<f64> {
    (0..n).map(|i| i as f64 * dt).collect()
}

fn three_panels() -> Figure {
    let t = time(2001, 0.01);
    let sp: Vec<f64> = t.iter().map(|&t| if t < 5.0 { 0.0 } else { 2.0 }).collect();
    let v: Vec<f64> = t
        .iter()
        .map(|&t| {
            if t < 5.0 {
                0.0
            } else {
                2.0 * (1.0 - (-(t - 5.0)).exp())
            }
        })
        .collect();
    let p: Vec<f64> = t.iter().map(|&t| 100.0 + 50.0 * (t * 0.7).sin()).collect();
    Figure::new("Step response of the cruise controller", "Time [s]")
        .with_panel(
            Panel::new("Vehicle speed", "v [m/s]")
                .with_series(Series::dashed("setpoint", t.clone(), sp))
                .with_series(Series::new("measured", t.clone(), v)),
        )
        .with_panel(
            Panel::new("HP pressure", "p [bar]").with_series(Series::new("lonely", t.clone(), p)),
        )
        .with_panel(
            Panel::new("Engine", "n_e [rpm]")
                .with_series(Series::new("n_e", t.clone(), vec![1500.0; t.len()]))
                .with_series(Series::new(
                    "n_ref < n_max",
                    vec![0.0, 20.0],
                    vec![1600.0, 1600.0],
                ))
                .with_series(
                    Series::new("idle", vec![0.0, 20.0], vec![800.0, 800.0])
                        .with_style(LineStyle::Dotted),
                ),
        )
        .with_shade(4.0, 6.0, "ramp")
        .with_marker(12.5, "bucket fill")
}

#[test]
fn three_panel_figure_has_titles_labels_and_legends() {
    let svg = render_svg(&three_panels()).expect("renders");
    assert!(svg.starts_with("<svg"));
    assert!(svg.trim_end().ends_with("</svg>"));
    let t = texts(&svg);
    for want in [
        "Step response of the cruise controller",
        "Time [s]",
        "Vehicle speed",
        "v [m/s]",
        "HP pressure",
        "p [bar]",
        "Engine",
        "n_e [rpm]",
        "setpoint",
        "measured",
        "n_e",
        "idle",
        "ramp",
        "bucket fill",
    ] {
        assert!(
            t.iter().any(|s| s == want),
            "missing text {want:?} in {t:?}"
        );
    }
    // Special characters are escaped, not emitted raw.
    assert!(t.iter().any(|s| s == "n_ref &lt; n_max"), "{t:?}");
    // A single-series panel gets no legend: its label is not printed.
    assert!(!t.iter().any(|s| s == "lonely"));
    // Time ticks appear once, under the bottom panel only.
    assert_eq!(t.iter().filter(|s| *s == "10").count(), 1, "{t:?}");
}

#[test]
fn nan_inf_empty_and_constant_data_do_not_panic() {
    let t = time(100, 0.1);
    let mut y: Vec<f64> = t.iter().map(|t| t.sin()).collect();
    y[10] = f64::NAN;
    y[20] = f64::INFINITY;
    y[30] = f64::NEG_INFINITY;
    let mut tx = t.clone();
    tx[40] = f64::NAN;
    let fig = Figure::new("bad data", "t [s]")
        .with_panel(
            Panel::new("gaps", "y [-]")
                .with_series(Series::new("holes", t.clone(), y))
                .with_series(Series::new("bad x", tx, vec![0.5; t.len()]))
                .with_series(Series::new("empty", vec![], vec![]))
                .with_series(Series::new("single", vec![3.0], vec![0.2])),
        )
        .with_panel(Panel::new("all invalid", "y [-]").with_series(Series::new(
            "nan",
            t.clone(),
            vec![f64::NAN; t.len()],
        )))
        .with_panel(Panel::new("constant", "p [bar]").with_series(Series::new(
            "const",
            t.clone(),
            vec![200.0; t.len()],
        )))
        .with_panel(Panel::new("zero", "u [-]").with_series(Series::new(
            "zero",
            t.clone(),
            vec![0.0; t.len()],
        )))
        .with_panel(Panel::new("no series", "-"))
        .with_shade(f64::NAN, 3.0, "broken shade")
        .with_marker(f64::INFINITY, "broken marker");
    let svg = render_svg(&fig).expect("bad data is drawn as gaps");
    let t = texts(&svg);
    // The constant 200 bar gets a padded range with 200 in the middle.
    assert!(t.iter().any(|s| s == "200"), "{t:?}");
    assert!(
        t.iter().any(|s| s == "190") && t.iter().any(|s| s == "210"),
        "{t:?}"
    );
    // A zero signal gets ±1.
    assert!(
        t.iter().any(|s| s == "-1.0") && t.iter().any(|s| s == "1.0"),
        "{t:?}"
    );
    // No non-finite number leaks into coordinates.
    assert!(!svg.contains("NaN") && !svg.contains("inf"));

    // A figure with nothing valid at all still renders.
    let nothing = Figure::new("", "").with_panel(Panel::new("", "").with_series(Series::new(
        "x",
        vec![f64::NAN; 3],
        vec![f64::NAN; 3],
    )));
    render_svg(&nothing).expect("renders an empty frame");

    // Extreme but finite values do not panic either.
    let huge = Figure::new("huge", "t").with_panel(Panel::new("huge", "y").with_series(
        Series::new("h", vec![0.0, 1.0, 2.0], vec![-1e300, 1e300, 0.0]),
    ));
    let _ = render_svg(&huge);
    let overflow = Figure::new("o", "t").with_panel(Panel::new("o", "y").with_series(Series::new(
        "h",
        vec![0.0, 1.0],
        vec![-f64::MAX, f64::MAX],
    )));
    assert!(matches!(
        render_svg(&overflow),
        Err(PlotError::InvalidRange { .. })
    ));
}

#[test]
fn decimation_keeps_min_and_max() {
    let n = 600_000;
    let t = time(n, 1e-3);
    let mut y: Vec<f64> = t
        .iter()
        .map(|&t| (t * 2.0).sin() + 0.01 * (t * 977.0).sin())
        .collect();
    y[123_457] = 3.25;
    y[456_789] = -4.5;
    let (dx, dy) = decimate_min_max(&t, &y, 4000);
    assert!(dx.len() <= 4000);
    let max = dy.iter().cloned().fold(f64::MIN, f64::max);
    let min = dy.iter().cloned().fold(f64::MAX, f64::min);
    assert_eq!(max, 3.25);
    assert_eq!(min, -4.5);
    let i = dy.iter().position(|&v| v == 3.25).expect("max kept");
    assert_eq!(dx[i], t[123_457], "extreme keeps its time stamp");
}

#[test]
fn a_600_s_run_at_1_khz_gives_a_small_svg() {
    let n = 600_001;
    let t = time(n, 1e-3);
    let mut state = 0.3_f64;
    let noisy: Vec<f64> = t
        .iter()
        .map(|&t| {
            state = (state * 997.0 + 0.1).fract();
            (t * 0.05).sin() + 0.2 * state
        })
        .collect();
    let smooth: Vec<f64> = t.iter().map(|&t| (t * 0.05).sin()).collect();
    let mut fig = Figure::new("long run", "Time [s]");
    for k in 0..3 {
        fig = fig.with_panel(
            Panel::new(format!("panel {k}"), "y [-]")
                .with_series(Series::dashed("reference", t.clone(), smooth.clone()))
                .with_series(Series::new("noisy", t.clone(), noisy.clone())),
        );
    }
    let svg = render_svg(&fig).expect("renders");
    assert!(svg.len() < 2_000_000, "SVG is {} bytes", svg.len());
    // Each panel's 600 001-sample noisy series is drawn decimated to the
    // figure's pixel columns, a minimum and a maximum in each (the
    // two-point polylines are the legend samples).
    let columns = fig.width_px as usize;
    let mut lines = polylines(&svg, "#FF7F0E");
    lines.retain(|l| l.len() > 2);
    let points: usize = lines.iter().map(Vec::len).sum();
    assert_eq!(lines.len(), 3);
    assert!(points <= 3 * (2 * columns + 2), "{points} points drawn");
    assert!(points > 3 * columns, "{points} points drawn");
    eprintln!("600 s at 1 kHz, 3 panels x 2 series: {} bytes", svg.len());
}

#[test]
fn length_mismatch_is_an_error() {
    let fig = Figure::new("f", "t").with_panel(Panel::new("speed", "v").with_series(Series::new(
        "v",
        vec![0.0, 1.0, 2.0],
        vec![1.0],
    )));
    match render_svg(&fig) {
        Err(PlotError::LengthMismatch {
            panel,
            series,
            x_len,
            y_len,
        }) => {
            assert_eq!(
                (panel.as_str(), series.as_str(), x_len, y_len),
                ("speed", "v", 3, 1)
            );
        }
        other => panic!("expected LengthMismatch, got {other:?}"),
    }
    let bode = Bode::new("b").with_curve(BodeCurve {
        label: "L".into(),
        freq_rad_s: vec![1.0, 10.0],
        mag_db: vec![0.0, -20.0],
        phase_deg: vec![-90.0],
    });
    let err = render_bode_svg(&bode).expect_err("phase too short");
    assert!(matches!(err, PlotError::LengthMismatch { y_len: 1, .. }));
    assert!(err.to_string().contains("Phase"));
}

#[test]
fn invalid_sizes_and_ranges_are_errors() {
    let ok = three_panels();
    let narrow = Figure {
        width_px: 10,
        ..ok.clone()
    };
    assert!(matches!(
        render_svg(&narrow),
        Err(PlotError::InvalidSize(_))
    ));
    let flat = Figure {
        panel_height_px: 5,
        ..ok.clone()
    };
    assert!(matches!(render_svg(&flat), Err(PlotError::InvalidSize(_))));
    let empty = Figure::new("nothing", "t");
    assert!(matches!(render_svg(&empty), Err(PlotError::NoPanels(_))));
    let reversed = Figure {
        x_range: Some((10.0, 0.0)),
        ..ok.clone()
    };
    assert!(matches!(
        render_svg(&reversed),
        Err(PlotError::InvalidRange { .. })
    ));
    let mut bad_y = ok;
    bad_y.panels[0].y_range = Some((1.0, f64::NAN));
    assert!(matches!(
        render_svg(&bad_y),
        Err(PlotError::InvalidRange { .. })
    ));
}

#[test]
fn fixed_ranges_clip_data_to_the_frame() {
    let t = time(1001, 0.01);
    let y: Vec<f64> = t.iter().map(|&t| 3.0 * (t * 2.0).sin()).collect();
    let fig = Figure {
        x_range: Some((2.0, 8.0)),
        ..Figure::new("clipped", "t [s]")
    }
    .with_panel(
        Panel::new("top", "y")
            .with_series(Series::new("y", t.clone(), y.clone()))
            .with_y_range(-1.0, 1.0),
    )
    .with_panel(Panel::new("bottom", "y").with_series(Series::new("y", t, y)));
    let svg = render_svg(&fig).expect("renders");
    // The first frame drawn is the top panel's plot rectangle.
    let frame = svg
        .split("<rect")
        .find(|r| r.contains("fill=\"none\""))
        .expect("frame");
    let attr = |name: &str| -> i32 {
        frame
            .split(&format!(" {name}=\""))
            .nth(1)
            .and_then(|s| s.split('"').next())
            .and_then(|s| s.parse().ok())
            .unwrap_or(-1)
    };
    let (x0, y0, w, h) = (attr("x"), attr("y"), attr("width"), attr("height"));
    let lines = polylines(&svg, "#1F77B4");
    let top: Vec<_> = lines
        .iter()
        .flatten()
        .filter(|(_, py)| *py <= y0 + h)
        .collect();
    assert!(!top.is_empty());
    for &&(px, py) in &top {
        assert!(
            px >= x0 && px <= x0 + w && py >= y0,
            "({px},{py}) outside {frame}"
        );
    }
}

#[test]
fn bode_marks_and_lists_margins() {
    let w: Vec<f64> = (0..200)
        .map(|i| 10f64.powf(-1.0 + 3.0 * i as f64 / 199.0))
        .collect();
    // L(s) = 4 / (s (1 + s)(1 + s/10)), sampled with a bad point and a zero.
    let mut freq = w.clone();
    freq[5] = 0.0;
    freq[6] = f64::NAN;
    let mag: Vec<f64> = w
        .iter()
        .map(|w| 20.0 * (4.0 / (w * (1.0 + w * w).sqrt() * (1.0 + w * w / 100.0).sqrt())).log10())
        .collect();
    let phase: Vec<f64> = w
        .iter()
        .map(|w| -90.0 - w.atan().to_degrees() - (w / 10.0).atan().to_degrees())
        .collect();
    let bode = Bode::new("Loop gain")
        .with_curve(BodeCurve {
            label: "L(jω)".into(),
            freq_rad_s: freq,
            mag_db: mag,
            phase_deg: phase,
        })
        .with_margin(Margin {
            label: "L(jω)".into(),
            gain_margin_db: Some(8.8),
            phase_margin_deg: Some(28.0),
            gain_crossover_rad_s: Some(1.8),
            phase_crossover_rad_s: Some(3.16),
        })
        .with_margin(Margin {
            label: "unknown".into(),
            ..Margin::default()
        });
    let svg = render_bode_svg(&bode).expect("renders");
    let t = texts(&svg);
    for want in [
        "Loop gain",
        "Frequency [rad/s]",
        "Magnitude [dB]",
        "Phase [deg]",
        "GM = 8.8 dB at 3.16 rad/s",
        "PM = 28.0° at 1.80 rad/s",
        "GM: n/a",
        "PM: n/a",
        "0.1",
        "1",
        "10",
        "100",
        "-180",
    ] {
        assert!(t.iter().any(|s| s == want), "missing {want:?} in {t:?}");
    }
}

#[test]
fn write_svg_writes_and_reports_io_errors() {
    let dir = std::env::temp_dir().join(format!("wl-analysis-plot-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join("fig.svg");
    write_svg(&three_panels(), &path).expect("written");
    let back = std::fs::read_to_string(&path).expect("readable");
    assert!(back.contains("Vehicle speed"));
    std::fs::remove_dir_all(&dir).ok();

    let missing = dir.join("no/such/dir/fig.svg");
    match write_svg(&three_panels(), &missing) {
        Err(PlotError::Io { path, .. }) => assert_eq!(path, missing),
        other => panic!("expected Io error, got {other:?}"),
    }
}
