//! The node set's run on the wire (the sample codec): every value of a [`Sample`] as a flat
//! list of numbers (published by `plant_sim` as a `std_msgs/Float64MultiArray`),
//! the controller's terms the same way, and the [`TraceJoiner`] that joins
//! the two by stamp into the [`Trace`] the batch simulator would have made,
//! so `trace.csv`, `summary.json` and the plots come from the same code.
//!
//! The codec is lossless: `decode_sample(&encode_sample(s, t))` gives back
//! `s` and `t` exactly (flags travel as 0/1, bit fields as integers, the
//! motor setting as its displacement fraction).

use crate::faults::Injected;
use crate::runner::Trace;
use crate::signals::{Command, ControlTerms, Sample};
use std::collections::BTreeMap;
use wl_control::Faults;
use wl_model::{MotorSetting, PlantInput, PlantOutput, PlantState, WHEEL_NAMES};

/// Names of the numbers of an encoded sample, in order (units in the suffix,
/// as in `trace.csv`). The last one is the stamp of the command in force.
pub fn sample_fields() -> Vec<String> {
    let mut f: Vec<String> = Vec::new();
    let mut s = |n: &str| f.push(n.to_string());
    for n in [
        "t_s",
        "engine_speed_rad_s",
        "governor_ref_rad_s",
        "governor_lagged_rad_s",
        "engine_stalled",
        "stroke",
        "p_a_pa",
        "p_b_pa",
        "distance_m",
        "x_m",
        "y_m",
        "yaw_rad",
        "speed_mps",
        "accel_mps2",
    ] {
        s(n);
    }
    let per_wheel = |f: &mut Vec<String>, n: &str| {
        for w in WHEEL_NAMES {
            f.push(format!("{n}_{w}"));
        }
    };
    per_wheel(&mut f, "wheel_rad_s");
    for n in [
        "brake_torque_nm",
        "dp_pa",
        "q_pump_a_m3_s",
        "q_leak_a_m3_s",
        "q_relief_a_m3_s",
        "q_charge_a_m3_s",
        "q_compress_a_m3_s",
        "relief_flow_m3_s",
        "relief_open",
        "engine_torque_nm",
        "pump_torque_nm",
        "engine_torque_max_nm",
        "engine_power_w",
        "hydraulic_power_w",
        "relief_power_w",
        "out_engine_stalled",
        "engine_at_full_load",
        "brake_power_w",
    ] {
        f.push(n.into());
    }
    for n in [
        "q_motor_a_m3_s",
        "motor_torque_nm",
        "slip",
        "tire_force_n",
        "normal_force_n",
        "wheel_ground_speed_mps",
        "wheel_brake_torque_nm",
    ] {
        per_wheel(&mut f, n);
    }
    for n in [
        "engine_speed_cmd_rad_s",
        "stroke_cmd",
        "motor_fraction",
        "articulation_rad",
        "pitch_rad",
    ] {
        f.push(n.into());
    }
    per_wheel(&mut f, "friction");
    for n in [
        "service_brake_cmd_nm",
        "resistance_n",
        "setpoint_mps",
        "command_engine_speed_rad_s",
        "command_stroke",
        "command_service_brake_nm",
        "engine_energy_j",
        "relief_energy_j",
        "brake_energy_j",
        "fuel_g",
        "faults_injected",
        "command_stamp_s",
    ] {
        f.push(n.into());
    }
    f
}

fn flag(b: bool) -> f64 {
    f64::from(u8::from(b))
}

/// A sample as numbers, in [`sample_fields`] order. The command's terms are
/// not included: they come from the controller ([`encode_terms`]).
pub fn encode_sample(s: &Sample, command_stamp_s: f64) -> Vec<f64> {
    let (x, o, i) = (&s.state, &s.out, &s.input);
    let mut v = vec![
        x.t_s,
        x.engine_speed_rad_s,
        x.governor_ref_rad_s,
        x.governor_lagged_rad_s,
        flag(x.engine_stalled),
        x.stroke,
        x.p_a_pa,
        x.p_b_pa,
        x.distance_m,
        x.x_m,
        x.y_m,
        x.yaw_rad,
        x.speed_mps,
        x.accel_mps2,
    ];
    v.extend_from_slice(&x.wheel_speed_rad_s);
    v.extend_from_slice(&[
        x.brake_torque_nm,
        o.dp_pa,
        o.q_pump_a_m3_s,
        o.q_leak_a_m3_s,
        o.q_relief_a_m3_s,
        o.q_charge_a_m3_s,
        o.q_compress_a_m3_s,
        o.relief_flow_m3_s,
        flag(o.relief_open),
        o.engine_torque_nm,
        o.pump_torque_nm,
        o.engine_torque_max_nm,
        o.engine_power_w,
        o.hydraulic_power_w,
        o.relief_power_w,
        flag(o.engine_stalled),
        flag(o.engine_at_full_load),
        o.brake_power_w,
    ]);
    for a in [
        &o.q_motor_a_m3_s,
        &o.motor_torque_nm,
        &o.slip,
        &o.tire_force_n,
        &o.normal_force_n,
        &o.wheel_ground_speed_mps,
        &o.brake_torque_nm,
    ] {
        v.extend_from_slice(a);
    }
    v.extend_from_slice(&[
        i.engine_speed_cmd_rad_s,
        i.stroke_cmd,
        i.motor_setting.fraction(),
        i.articulation_rad,
        i.pitch_rad,
    ]);
    v.extend_from_slice(&i.friction);
    v.extend_from_slice(&[
        i.service_brake_nm,
        i.resistance_n,
        s.setpoint_mps,
        s.command.engine_speed_rad_s,
        s.command.stroke,
        s.command.service_brake_nm,
        s.engine_energy_j,
        s.relief_energy_j,
        s.brake_energy_j,
        s.fuel_g,
        f64::from(s.faults_injected.bits()),
        command_stamp_s,
    ]);
    v
}

struct Cursor<'a>(std::slice::Iter<'a, f64>);

impl Cursor<'_> {
    fn f(&mut self) -> Option<f64> {
        self.0.next().copied()
    }
    fn b(&mut self) -> Option<bool> {
        self.f().map(|v| v != 0.0)
    }
    /// A bit field that travelled as a number.
    fn bits<T: TryFrom<u64>>(&mut self) -> Option<T> {
        let v = self.f()?;
        (v >= 0.0 && v.fract() == 0.0)
            .then(|| T::try_from(v as u64).ok())
            .flatten()
    }
    fn four(&mut self) -> Option<[f64; 4]> {
        Some([self.f()?, self.f()?, self.f()?, self.f()?])
    }
}

/// The inverse of [`encode_sample`]: the sample (terms zero, region −1) and
/// the command stamp; `None` if `v` has the wrong length.
pub fn decode_sample(v: &[f64]) -> Option<(Sample, f64)> {
    if v.len() != sample_fields().len() {
        return None;
    }
    let mut c = Cursor(v.iter());
    let state = PlantState {
        t_s: c.f()?,
        engine_speed_rad_s: c.f()?,
        governor_ref_rad_s: c.f()?,
        governor_lagged_rad_s: c.f()?,
        engine_stalled: c.b()?,
        stroke: c.f()?,
        p_a_pa: c.f()?,
        p_b_pa: c.f()?,
        distance_m: c.f()?,
        x_m: c.f()?,
        y_m: c.f()?,
        yaw_rad: c.f()?,
        speed_mps: c.f()?,
        accel_mps2: c.f()?,
        wheel_speed_rad_s: c.four()?,
        brake_torque_nm: c.f()?,
    };
    let mut out = PlantOutput {
        dp_pa: c.f()?,
        q_pump_a_m3_s: c.f()?,
        q_leak_a_m3_s: c.f()?,
        q_relief_a_m3_s: c.f()?,
        q_charge_a_m3_s: c.f()?,
        q_compress_a_m3_s: c.f()?,
        relief_flow_m3_s: c.f()?,
        relief_open: c.b()?,
        engine_torque_nm: c.f()?,
        pump_torque_nm: c.f()?,
        engine_torque_max_nm: c.f()?,
        engine_power_w: c.f()?,
        hydraulic_power_w: c.f()?,
        relief_power_w: c.f()?,
        engine_stalled: c.b()?,
        engine_at_full_load: c.b()?,
        brake_power_w: c.f()?,
        ..PlantOutput::default()
    };
    out.q_motor_a_m3_s = c.four()?;
    out.motor_torque_nm = c.four()?;
    out.slip = c.four()?;
    out.tire_force_n = c.four()?;
    out.normal_force_n = c.four()?;
    out.wheel_ground_speed_mps = c.four()?;
    out.brake_torque_nm = c.four()?;
    let input = PlantInput {
        engine_speed_cmd_rad_s: c.f()?,
        stroke_cmd: c.f()?,
        motor_setting: if c.f()? < 0.75 {
            MotorSetting::Half
        } else {
            MotorSetting::Full
        },
        articulation_rad: c.f()?,
        pitch_rad: c.f()?,
        friction: c.four()?,
        service_brake_nm: c.f()?,
        resistance_n: c.f()?,
    };
    let setpoint_mps = c.f()?;
    let command = Command {
        engine_speed_rad_s: c.f()?,
        stroke: c.f()?,
        service_brake_nm: c.f()?,
        terms: ControlTerms {
            region: -1.0,
            ..ControlTerms::default()
        },
    };
    let sample = Sample {
        state,
        out,
        input,
        setpoint_mps,
        command,
        engine_energy_j: c.f()?,
        relief_energy_j: c.f()?,
        brake_energy_j: c.f()?,
        fuel_g: c.f()?,
        faults_injected: Injected::from_bits(c.bits()?),
    };
    Some((sample, c.f()?))
}

/// Names of the numbers of encoded terms (`faults`: the bits of
/// `wl_control::Faults`, in `Fault::ALL` order).
pub const TERMS_FIELDS: [&str; 9] = [
    "stamp_s",
    "reference_mps",
    "open_loop_stroke",
    "p",
    "i",
    "d",
    "ff",
    "region",
    "faults",
];

/// The controller's terms for the state stamped `stamp_s`.
pub fn encode_terms(stamp_s: f64, t: &ControlTerms) -> Vec<f64> {
    vec![
        stamp_s,
        t.reference_mps,
        t.open_loop_stroke,
        t.p,
        t.i,
        t.d,
        t.ff,
        t.region,
        f64::from(t.faults.bits()),
    ]
}

/// The inverse of [`encode_terms`]; `None` if `v` has the wrong length or
/// the fault bits are not a bit field.
pub fn decode_terms(v: &[f64]) -> Option<(f64, ControlTerms)> {
    if v.len() != TERMS_FIELDS.len() {
        return None;
    }
    let mut c = Cursor(v.iter());
    let stamp = c.f()?;
    let terms = ControlTerms {
        reference_mps: c.f()?,
        open_loop_stroke: c.f()?,
        p: c.f()?,
        i: c.f()?,
        d: c.f()?,
        ff: c.f()?,
        region: c.f()?,
        faults: Faults::from_bits(c.bits()?),
    };
    Some((stamp, terms))
}

/// Stamps as integer microseconds, so a stamp that went through a ROS
/// `Time` and back still finds its partner.
fn key(stamp_s: f64) -> i64 {
    (stamp_s * 1e6).round() as i64
}

/// Joins the plant's samples with the controller's terms into a trace.
#[derive(Debug, Default, Clone)]
pub struct TraceJoiner {
    samples: BTreeMap<i64, (Sample, f64)>,
    terms: BTreeMap<i64, ControlTerms>,
}

impl TraceJoiner {
    /// An empty recording.
    pub fn new() -> Self {
        Self::default()
    }

    /// A plant sample (repeats of a time replace the earlier one).
    pub fn add_sample(&mut self, sample: Sample, command_stamp_s: f64) {
        self.samples
            .insert(key(sample.state.t_s), (sample, command_stamp_s));
    }

    /// The controller's terms for the state stamped `stamp_s`.
    pub fn add_terms(&mut self, stamp_s: f64, terms: ControlTerms) {
        self.terms.insert(key(stamp_s), terms);
    }

    /// Samples so far.
    pub fn len(&self) -> usize {
        self.samples.len()
    }

    /// No samples yet.
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// Samples answered by a command whose terms have not come (yet).
    pub fn terms_awaited(&self) -> usize {
        self.samples
            .values()
            .filter(|(_, stamp)| stamp.is_finite() && !self.terms.contains_key(&key(*stamp)))
            .count()
    }

    /// Time of the latest sample.
    pub fn last_time_s(&self) -> Option<f64> {
        self.samples.values().next_back().map(|s| s.0.state.t_s)
    }

    /// The trace, in time order; each sample gets the terms of the command
    /// in force (region −1 and zero terms when they never arrived). Also
    /// returns how many samples lacked their terms.
    pub fn into_trace(self, step_s: f64, control_period_s: f64) -> (Trace, usize) {
        let mut missing = 0;
        let samples = self
            .samples
            .into_values()
            .map(|(mut s, stamp)| {
                match self.terms.get(&key(stamp)) {
                    Some(t) if stamp.is_finite() => s.command.terms = *t,
                    _ => missing += 1,
                }
                s
            })
            .collect();
        (
            Trace {
                samples,
                step_s,
                control_period_s,
            },
            missing,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Sample {
        let x = PlantState {
            t_s: 1.25,
            engine_stalled: true,
            wheel_speed_rad_s: [1.0, 2.0, 3.0, 4.0],
            accel_mps2: -0.5,
            brake_torque_nm: 1500.0,
            ..PlantState::default()
        };
        let out = PlantOutput {
            dp_pa: 2.5e7,
            relief_open: true,
            slip: [0.1, 0.2, 0.3, 0.4],
            wheel_ground_speed_mps: [5.0, 6.0, 7.0, 8.0],
            hydraulic_power_w: 1234.5,
            brake_torque_nm: [375.0, 375.0, 374.0, 376.0],
            brake_power_w: 9.5e3,
            ..PlantOutput::default()
        };
        let mut input = PlantInput::new(150.0, 0.6);
        input.motor_setting = MotorSetting::Half;
        input.friction = [0.8, 0.05, 0.8, 0.8];
        input.service_brake_nm = 1600.0;
        input.resistance_n = 7500.0;
        Sample {
            state: x,
            out,
            input,
            setpoint_mps: 3.6,
            command: Command {
                engine_speed_rad_s: 150.0,
                stroke: 0.6,
                service_brake_nm: 1600.0,
                terms: ControlTerms {
                    region: -1.0,
                    ..ControlTerms::default()
                },
            },
            engine_energy_j: 1e6,
            relief_energy_j: 2.0,
            brake_energy_j: 4.0e4,
            fuel_g: 3.5,
            faults_injected: Injected::from_bits(0b1001),
        }
    }

    #[test]
    fn a_sample_survives_the_codec_exactly() {
        let s = sample();
        let v = encode_sample(&s, 1.24);
        assert_eq!(v.len(), sample_fields().len());
        assert_eq!(decode_sample(&v), Some((s, 1.24)));
        assert_eq!(decode_sample(&v[1..]), None);
        let mut names = sample_fields();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), v.len(), "field names are unique");
    }

    #[test]
    fn the_recorder_joins_terms_by_the_command_stamp() {
        let mut faults = Faults::default();
        faults.set(wl_control::Fault::StateLost, true);
        faults.set(wl_control::Fault::Overspeed, true);
        let terms = ControlTerms {
            reference_mps: 3.0,
            p: 0.1,
            region: 1.0,
            faults,
            ..ControlTerms::default()
        };
        let encoded = encode_terms(1.24, &terms);
        assert_eq!(encoded.len(), TERMS_FIELDS.len());
        let (stamp, back) = decode_terms(&encoded).unwrap();
        assert_eq!((stamp, back), (1.24, terms));
        assert_eq!(decode_terms(&encoded[1..]), None);
        let mut not_bits = encoded.clone();
        not_bits[8] = 0.5;
        assert_eq!(decode_terms(&not_bits), None);
        let mut r = TraceJoiner::new();
        let mut late = sample();
        late.state.t_s = 1.26;
        r.add_sample(late, f64::NAN);
        r.add_sample(sample(), 1.24);
        // A sample without a command has no terms to wait for.
        assert_eq!(r.terms_awaited(), 1);
        r.add_terms(1.240_000_000_1, terms);
        assert_eq!(r.terms_awaited(), 0);
        assert_eq!(r.last_time_s(), Some(1.26));
        let (trace, missing) = r.into_trace(1e-3, 0.01);
        assert_eq!(missing, 1);
        assert_eq!(trace.samples[0].state.t_s, 1.25);
        assert_eq!(trace.samples[0].command.terms, terms);
        assert_eq!(trace.samples[1].command.terms.region, -1.0);
    }
}
