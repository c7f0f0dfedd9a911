//! The trace as CSV: one row per output sample, SI units, each column
//! named with its unit suffix.
//!
//! Line A's flows close: `q_pump_m3_s = q_motors_m3_s + q_leak_a_m3_s +
//! q_relief_a_m3_s − q_charge_a_m3_s + q_compress_a_m3_s` (`q_relief_m3_s`
//! is the relief flow's magnitude, either direction). Faults are bit
//! fields: `faults_injected` the scenario's windows open at the sample's
//! time ([`crate::Injected`]: 1 `imu_dropout`, 2 `setpoint_loss`,
//! 4 `setpoint_invalid`, 8 `state_loss`), `faults_reported` what the guards
//! reported at the tick whose command is in force (`wl_control::Faults`:
//! 1 `setpoint_rejected`, 2 `deadman`, 4 `imu_stale`, 8 `state_lost`,
//! 16 `engine_droop`, 32 `relief_open`, 64 `overspeed`).

use crate::runner::{Sample, Trace};
use std::io::{self, Write};
use wl_model::WHEEL_NAMES;

/// Column names (unit in the suffix: `_s`, `_m`, `_mps`, `_rad_s`, `_pa`,
/// `_m3_s`, `_nm`, `_w`, `_j`; `stroke` is a fraction, flags are 0/1).
pub fn columns() -> Vec<String> {
    let mut c: Vec<String> = [
        "t_s",
        "distance_m",
        "x_m",
        "y_m",
        "yaw_rad",
        "setpoint_mps",
        "reference_mps",
        "speed_mps",
        "accel_mps2",
        "engine_speed_cmd_rad_s",
        "engine_speed_rad_s",
        "stroke_cmd",
        "stroke",
        "dp_pa",
        "p_a_pa",
        "p_b_pa",
        "pitch_rad",
        "articulation_rad",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for w in WHEEL_NAMES {
        c.push(format!("wheel_{w}_rad_s"));
    }
    for w in WHEEL_NAMES {
        c.push(format!("slip_{w}"));
    }
    for s in [
        "q_pump_m3_s",
        "q_motors_m3_s",
        "q_relief_m3_s",
        "q_leak_a_m3_s",
        "q_relief_a_m3_s",
        "q_charge_a_m3_s",
        "q_compress_a_m3_s",
        "engine_torque_nm",
        "engine_torque_max_nm",
        "pump_torque_nm",
        "engine_power_w",
        "engine_energy_j",
        "relief_energy_j",
        "fuel_g",
        "relief_open",
        "engine_stalled",
        "ol_stroke",
        "p_term",
        "i_term",
        "d_term",
        "ff_term",
        "gain_region",
        "faults_injected",
        "faults_reported",
    ] {
        c.push(s.into());
    }
    c
}

/// A sample's values, in [`columns`] order (what a CSV row holds).
pub fn row(s: &Sample) -> Vec<f64> {
    let x = &s.state;
    let o = &s.out;
    let mut r = vec![
        x.t_s,
        x.distance_m,
        x.x_m,
        x.y_m,
        x.yaw_rad,
        s.setpoint_mps,
        s.command.terms.reference_mps,
        x.speed_mps,
        x.accel_mps2,
        s.input.engine_speed_cmd_rad_s,
        x.engine_speed_rad_s,
        s.input.stroke_cmd,
        x.stroke,
        x.dp_pa(),
        x.p_a_pa,
        x.p_b_pa,
        s.input.pitch_rad,
        s.input.articulation_rad,
    ];
    r.extend_from_slice(&x.wheel_speed_rad_s);
    r.extend_from_slice(&o.slip);
    r.extend_from_slice(&[
        o.q_pump_a_m3_s,
        o.q_motor_a_m3_s.iter().sum(),
        o.relief_flow_m3_s,
        o.q_leak_a_m3_s,
        o.q_relief_a_m3_s,
        o.q_charge_a_m3_s,
        o.q_compress_a_m3_s,
        o.engine_torque_nm,
        o.engine_torque_max_nm,
        o.pump_torque_nm,
        o.engine_power_w,
        s.engine_energy_j,
        s.relief_energy_j,
        s.fuel_g,
        f64::from(u8::from(o.relief_open)),
        f64::from(u8::from(o.engine_stalled)),
        s.command.terms.open_loop_stroke,
        s.command.terms.p,
        s.command.terms.i,
        s.command.terms.d,
        s.command.terms.ff,
        s.command.terms.region,
        f64::from(s.faults_injected.bits()),
        f64::from(s.command.terms.faults.bits()),
    ]);
    r
}

/// Writes the header and every sample.
pub fn write_csv(trace: &Trace, w: &mut dyn Write) -> io::Result<()> {
    writeln!(w, "{}", columns().join(","))?;
    for s in &trace.samples {
        let r = row(s);
        let mut line = String::with_capacity(r.len() * 12);
        for (i, v) in r.iter().enumerate() {
            if i > 0 {
                line.push(',');
            }
            // Shortest representation that round-trips: the CSV loses nothing.
            line.push_str(&format!("{v}"));
        }
        writeln!(w, "{line}")?;
    }
    w.flush()
}

#[cfg(test)]
mod tests {
    #[test]
    fn header_and_row_agree_in_length() {
        let s = crate::runner::Sample {
            state: wl_model::PlantState::default(),
            out: Default::default(),
            input: wl_model::PlantInput::new(0.0, 0.0),
            setpoint_mps: 0.0,
            command: crate::runner::Command {
                engine_speed_rad_s: 0.0,
                stroke: 0.0,
                terms: Default::default(),
            },
            engine_energy_j: 0.0,
            relief_energy_j: 0.0,
            fuel_g: 0.0,
            faults_injected: Default::default(),
        };
        assert_eq!(super::columns().len(), super::row(&s).len());
    }
}
