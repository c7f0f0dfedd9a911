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

use crate::runner::{SampleSink, Trace};
use crate::signals::Sample;
use std::io::{self, Write};
use wl_model::WHEEL_NAMES;

/// Column names (unit in the suffix: `_s`, `_m`, `_mps`, `_rad_s`, `_pa`,
/// `_m3_s`, `_n`, `_nm`, `_w`, `_j`; `stroke` is a fraction, flags are 0/1).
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
        "resistance_n",
        "service_brake_cmd_nm",
        "brake_torque_nm",
        "brake_power_w",
        "brake_energy_j",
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
    let mut r = Vec::with_capacity(64);
    row_into(s, &mut r);
    r
}

/// [`row`] into `r` (cleared first), so a writer reuses one buffer.
fn row_into(s: &Sample, r: &mut Vec<f64>) {
    let x = &s.state;
    let o = &s.out;
    r.clear();
    r.extend_from_slice(&[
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
    ]);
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
        s.input.resistance_n,
        s.input.service_brake_nm,
        x.brake_torque_nm,
        o.brake_power_w,
        s.brake_energy_j,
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
}

/// One value as the CSV holds it: integers (flags, bit fields, whole
/// numbers) as integers, everything else as the shortest decimal that
/// parses back to the same `f64` (Żmij's algorithm, many times faster than
/// `format!`). `-0` keeps its sign and `NaN`, `inf`, `-inf` are spelled as
/// Rust and pandas read them, so every value reads back bit for bit.
pub fn push_value(line: &mut String, v: f64, floats: &mut zmij::Buffer) {
    if v == 0.0 {
        // Many columns rest at zero (brake, resistance, flags).
        if v.is_sign_negative() {
            line.push('-');
        }
        line.push('0');
        return;
    }
    // 2^53: every integer up to it is exact in an f64 and in an i64, so
    // the round trip through i64 tells an integer (and costs no `trunc`
    // call); NaN fails the bound.
    if v.abs() < 9.007_199_254_740_992e15 {
        let i = v as i64;
        if i as f64 == v {
            line.push_str(itoa::Buffer::new().format(i));
            return;
        }
    }
    line.push_str(floats.format(v));
}

/// Streams samples to CSV as they come (header first), so a run of any
/// length needs one line's memory; the first I/O error is kept and
/// returned by [`CsvWriter::finish`].
pub struct CsvWriter<W: Write> {
    w: W,
    line: String,
    values: Vec<f64>,
    floats: zmij::Buffer,
    error: Option<io::Error>,
    rows: u64,
}

impl<W: Write> CsvWriter<W> {
    /// Writes the header to `w`.
    pub fn new(mut w: W) -> Self {
        let error = writeln!(w, "{}", columns().join(",")).err();
        Self {
            w,
            line: String::with_capacity(2048),
            values: Vec::with_capacity(64),
            floats: zmij::Buffer::new(),
            error,
            rows: 0,
        }
    }

    /// Writes one sample's row.
    pub fn write(&mut self, s: &Sample) {
        if self.error.is_some() {
            return;
        }
        self.line.clear();
        row_into(s, &mut self.values);
        for (i, v) in self.values.iter().enumerate() {
            if i > 0 {
                self.line.push(',');
            }
            push_value(&mut self.line, *v, &mut self.floats);
        }
        self.line.push('\n');
        self.rows += 1;
        if let Err(e) = self.w.write_all(self.line.as_bytes()) {
            self.error = Some(e);
        }
    }

    /// Flushes; the rows written, or the first error.
    pub fn finish(mut self) -> io::Result<u64> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        self.w.flush()?;
        Ok(self.rows)
    }
}

impl<W: Write> SampleSink for CsvWriter<W> {
    fn sample(&mut self, s: &Sample) {
        self.write(s);
    }
}

/// Writes the header and every sample.
pub fn write_csv(trace: &Trace, w: &mut dyn Write) -> io::Result<()> {
    let mut c = CsvWriter::new(w);
    for s in &trace.samples {
        c.write(s);
    }
    c.finish().map(|_| ())
}

/// Parses `trace.csv` text back into its header and rows (what analysis
/// code and the tests read; the values are the ones written, bit for bit).
pub fn parse_csv(text: &str) -> Result<(Vec<String>, Vec<Vec<f64>>), String> {
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .ok_or("empty trace")?
        .split(',')
        .map(String::from)
        .collect();
    let mut rows = Vec::new();
    for (i, l) in lines.enumerate() {
        let r = l
            .split(',')
            .map(|v| v.parse::<f64>())
            .collect::<Result<Vec<f64>, _>>()
            .map_err(|e| format!("row {}: {e}", i + 1))?;
        if r.len() != header.len() {
            return Err(format!(
                "row {}: {} values for {} columns",
                i + 1,
                r.len(),
                header.len()
            ));
        }
        rows.push(r);
    }
    Ok((header, rows))
}

#[cfg(test)]
mod tests {
    #[test]
    fn header_and_row_agree_in_length() {
        let s = crate::signals::Sample {
            state: wl_model::PlantState::default(),
            out: Default::default(),
            input: wl_model::PlantInput::new(0.0, 0.0),
            setpoint_mps: 0.0,
            command: crate::signals::Command {
                engine_speed_rad_s: 0.0,
                stroke: 0.0,
                service_brake_nm: 0.0,
                terms: Default::default(),
            },
            engine_energy_j: 0.0,
            relief_energy_j: 0.0,
            brake_energy_j: 0.0,
            fuel_g: 0.0,
            faults_injected: Default::default(),
        };
        assert_eq!(super::columns().len(), super::row(&s).len());
    }

    #[test]
    fn awkward_values_read_back_bit_for_bit() {
        let values = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.1,
            1.0 / 3.0,
            -2.5e-308,
            f64::MIN_POSITIVE,
            5e-324,
            f64::MAX,
            f64::MIN,
            9.007_199_254_740_992e15,
            9.007_199_254_740_993e15,
            -4_503_599_627_370_497.0,
            1e21,
            123_456_789.125,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::EPSILON,
            2.0e7 + 1e-8,
        ];
        let mut floats = zmij::Buffer::new();
        for v in values {
            let mut s = String::new();
            super::push_value(&mut s, v, &mut floats);
            let back: f64 = s.parse().expect("parses");
            assert!(
                back.to_bits() == v.to_bits() || (v.is_nan() && back.is_nan()),
                "{v:e} -> {s} -> {back:e}"
            );
        }
    }
}
