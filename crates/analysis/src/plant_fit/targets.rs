//! The thesis's facts about its machine, as the fit's targets.

use super::{Quantity, Target};

/// The thesis's facts as targets: the pressures, top speeds and part-load
/// speed, and per gain region `(name, centre speed km/h, natural frequency
/// rad/s of the thesis's plant there)` ([`crate::thesis_plant::RecoveredPlant`]).
/// The ramp's 250 bar is read as the steady climb at 13 km/h, ± 10 %: fig. 35
/// rises from 20 to 250 bar over the 2 s of the entry, and the machine then
/// climbs at its setpoint.
pub fn thesis_targets(region: &[(String, f64, f64)]) -> Vec<Target> {
    let mut t = vec![
        Target {
            name: "Δp on level ground at 13 km/h [bar] (5.1, fig. 41: the minimum)".into(),
            quantity: Quantity::DpBar {
                speed_kmh: 13.0,
                grade_deg: 0.0,
            },
            value: 20.0,
            tolerance: 2.0,
        },
        Target {
            name: "Δp climbing the 10° ramp at 13 km/h, steady [bar] (fig. 35: 20 → 250 bar)"
                .into(),
            quantity: Quantity::DpBar {
                speed_kmh: 13.0,
                grade_deg: 10.0,
            },
            value: 250.0,
            tolerance: 25.0,
        },
        Target {
            name: "top speed, full stroke, 2200 rpm [km/h] (5.1)".into(),
            quantity: Quantity::SpeedKmh {
                stroke: 1.0,
                engine_rpm: 2200.0,
                half_displacement: false,
            },
            value: 25.0,
            tolerance: 1.0,
        },
        Target {
            name: "top speed, motors at half displacement [km/h] (5.1)".into(),
            quantity: Quantity::SpeedKmh {
                stroke: 1.0,
                engine_rpm: 2200.0,
                half_displacement: true,
            },
            value: 50.0,
            tolerance: 2.5,
        },
        Target {
            name: "speed at stroke 0.8, 1000 rpm [km/h] (4)".into(),
            quantity: Quantity::SpeedKmh {
                stroke: 0.8,
                engine_rpm: 1000.0,
                half_displacement: false,
            },
            value: 9.0,
            tolerance: 0.5,
        },
    ];
    for (name, speed_kmh, wn) in region {
        t.push(Target {
            name: format!(
                "natural frequency, {name} region at {speed_kmh:.1} km/h [rad/s] (3.3: the thesis's plant)"
            ),
            quantity: Quantity::NaturalFrequency {
                speed_kmh: *speed_kmh,
                stroke_max: 0.8,
            },
            value: *wn,
            tolerance: 0.05 * wn,
        });
    }
    t
}
