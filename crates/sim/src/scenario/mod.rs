//! Scenario files: terrain, setpoint profile, optional fixed actuator
//! commands, duration and model. Parsed from YAML text (the caller reads
//! the file), checked once, and turned into SI.
//!
//! The checked scenario is here; `parse` reads it from YAML (the raw
//! shapes serde fills, and the checks that turn them into SI).

mod parse;

use crate::faults::FaultWindow;
use crate::terrain::Terrain;
use serde::Deserialize;
use wl_model::{MotorSetting, VehicleModel};

/// How the machine is driven.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// Engine speed and stroke follow the scenario's `commands` profiles.
    Fixed,
    /// Power-management optimiser only (the thesis's open loop).
    OpenLoop,
    /// Optimiser plus gain-scheduled PID on the speed error.
    Feedback,
    /// Feedback plus feed-forward from the measured pitch.
    FeedbackFf,
    /// Feedback and feed-forward with look-ahead: engine raised and stroke
    /// fed forward from the terrain map ahead (beyond the thesis).
    Predictive,
}

impl Mode {
    /// Every mode, in the order the docs list them.
    pub const ALL: [Mode; 5] = [
        Mode::Fixed,
        Mode::OpenLoop,
        Mode::Feedback,
        Mode::FeedbackFf,
        Mode::Predictive,
    ];

    /// Name as written in scenarios and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Mode::Fixed => "fixed",
            Mode::OpenLoop => "open_loop",
            Mode::Feedback => "feedback",
            Mode::FeedbackFf => "feedback_ff",
            Mode::Predictive => "predictive",
        }
    }
    /// Parses a name.
    pub fn from_name(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|m| m.name() == s)
    }
}

/// A bad scenario: which file, which key, what is wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}: {key}: {reason}")]
pub struct ScenarioError {
    /// Scenario file.
    pub file: String,
    /// Key path, e.g. `terrain.segments[1].length_m` (or the YAML location).
    pub key: String,
    /// What is wrong.
    pub reason: String,
}

/// A piecewise-constant profile: each value holds from its time on.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Profile {
    /// (time, value) in time order; the first time is 0.
    pub steps: Vec<(f64, f64)>,
}

impl Profile {
    /// A constant.
    pub fn constant(v: f64) -> Self {
        Self {
            steps: vec![(0.0, v)],
        }
    }
    /// Value at `t_s`.
    pub fn at(&self, t_s: f64) -> f64 {
        let mut v = self.steps.first().map_or(0.0, |s| s.1);
        for &(t, x) in &self.steps {
            if t <= t_s {
                v = x;
            } else {
                break;
            }
        }
        v
    }
    /// Times at which the value changes (after 0).
    pub fn change_times(&self) -> impl Iterator<Item = f64> + '_ {
        self.steps
            .windows(2)
            .filter(|w| w[1].1 != w[0].1)
            .map(|w| w[1].0)
    }
}

/// A stretch where one wheel (or all) has a different surface friction.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FrictionPatch {
    /// Wheel indices the patch is under.
    pub wheels: Vec<usize>,
    /// Path position where it starts.
    pub from_m: f64,
    /// Path position where it ends.
    pub to_m: f64,
    /// Friction coefficient on the patch.
    pub friction: f64,
}

/// Fixed actuator commands, for open-loop tests of the plant alone.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Commands {
    /// Engine governor setpoint.
    pub engine_speed_rad_s: Profile,
    /// Pump stroke, fraction.
    pub stroke: Profile,
}

/// The resistance a pile puts up while the bucket is pushed into it
/// (penetration): it builds from zero in proportion to how far the machine
/// has pushed in since the phase began, up to `force_n` at `fill_m` (the
/// bucket full), and holds there.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Pile {
    /// Resistance with the bucket full.
    pub force_n: f64,
    /// How far the machine pushes in to fill the bucket.
    pub fill_m: f64,
}

impl Pile {
    /// The resistance after pushing in `depth_m` (none before the pile).
    pub fn resistance_n(&self, depth_m: f64) -> f64 {
        self.force_n * (depth_m / self.fill_m).clamp(0.0, 1.0)
    }
}

/// One phase of a loading cycle: a speed held for a time, maybe in a pile.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CyclePhase {
    /// Name (`to_pile`, `penetrate`, ...), as the summary reports it.
    pub name: String,
    /// The operator's speed setpoint (negative: reversing).
    pub setpoint_mps: f64,
    /// How long the phase lasts.
    pub duration_s: f64,
    /// The pile pushed into during the phase, if any.
    pub pile: Option<Pile>,
}

/// A short loading cycle (the V-cycle wheel loaders are judged by), run
/// `count` times from t = 0: its phases give the setpoint profile, and the
/// pile phases a resistance. The summary reports each cycle.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Cycle {
    /// How many cycles are run, one after the other.
    pub count: usize,
    /// The phases of one cycle, in order.
    pub phases: Vec<CyclePhase>,
}

impl Cycle {
    /// Length of one cycle.
    pub fn period_s(&self) -> f64 {
        self.phases.iter().map(|p| p.duration_s).sum()
    }

    /// Start of phase `phase` of cycle `cycle`.
    pub fn phase_start_s(&self, cycle: usize, phase: usize) -> f64 {
        cycle as f64 * self.period_s()
            + self.phases[..phase.min(self.phases.len())]
                .iter()
                .map(|p| p.duration_s)
                .sum::<f64>()
    }

    /// (cycle, phase) in force at `t_s`; `None` before 0 and after the last cycle.
    pub fn at(&self, t_s: f64) -> Option<(usize, usize)> {
        let period = self.period_s();
        if t_s.is_nan() || t_s < 0.0 || period <= 0.0 {
            return None;
        }
        let cycle = (t_s / period).floor() as usize;
        if cycle >= self.count {
            return None;
        }
        let mut end = cycle as f64 * period;
        for (j, p) in self.phases.iter().enumerate() {
            end += p.duration_s;
            if t_s < end {
                return Some((cycle, j));
            }
        }
        // Rounding at the cycle's end: its last phase.
        Some((cycle, self.phases.len() - 1))
    }
}

/// A checked scenario, in SI.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// File it was read from (named in errors).
    pub file: String,
    /// Short name (used in output file names).
    pub name: String,
    /// What it shows.
    pub description: String,
    /// Length of the run.
    pub duration_s: f64,
    /// Vehicle model, unless the caller overrides it.
    pub model: Option<VehicleModel>,
    /// Drive mode: `fixed` when commands are given, else the scenario's or feedback_ff.
    pub mode: Mode,
    /// Trace sample period.
    pub output_period_s: f64,
    /// Terrain.
    pub terrain: Terrain,
    /// The terrain as the controller's map has it (mode `predictive`): the
    /// true terrain unless `controller_map` makes it wrong on purpose.
    pub map_terrain: Terrain,
    /// Surface friction away from patches.
    pub friction: f64,
    /// Friction patches.
    pub friction_patches: Vec<FrictionPatch>,
    /// Speed setpoint profile, m/s (no steps when the scenario gives none: 0 m/s).
    pub setpoint_mps: Profile,
    /// Fixed commands, if any.
    pub commands: Option<Commands>,
    /// Articulation angle profile.
    pub articulation_rad: Profile,
    /// Motor displacement setting.
    pub motor_setting: MotorSetting,
    /// Injected faults (see [`crate::faults`]).
    pub faults: Vec<FaultWindow>,
    /// The loading cycle the setpoint comes from, if the scenario is one.
    pub cycle: Option<Cycle>,
}

impl Scenario {
    /// Level ground with the default friction (0.8), no setpoint profile
    /// (0 m/s) and no fixed commands, lasting `duration_s`: the world of a
    /// node set run without a scenario file, driven by `/cmd_vel`.
    pub fn flat(name: &str, duration_s: f64) -> Self {
        Self {
            file: "<none>".into(),
            name: name.into(),
            description: "level ground, driven by the operator".into(),
            duration_s,
            model: None,
            mode: Mode::FeedbackFf,
            output_period_s: 0.01,
            terrain: Terrain::flat(),
            map_terrain: Terrain::flat(),
            friction: 0.8,
            friction_patches: Vec::new(),
            setpoint_mps: Profile { steps: Vec::new() },
            commands: None,
            articulation_rad: Profile::constant(0.0),
            motor_setting: MotorSetting::default(),
            faults: Vec::new(),
            cycle: None,
        }
    }

    /// Can `mode` drive this scenario? `fixed` needs the `commands`
    /// section, the controller modes a `setpoint` profile. The CLI's
    /// `--mode` override goes through the same check.
    pub fn check_mode(&self, mode: Mode) -> Result<(), ScenarioError> {
        let err = |key: &str, reason: String| ScenarioError {
            file: self.file.clone(),
            key: key.into(),
            reason,
        };
        if mode == Mode::Fixed && self.commands.is_none() {
            return Err(err("mode", "`fixed` needs a `commands` section".into()));
        }
        if mode != Mode::Fixed && self.setpoint_mps.steps.is_empty() {
            return Err(err(
                "setpoint",
                format!("mode `{}` needs a speed setpoint profile", mode.name()),
            ));
        }
        Ok(())
    }

    /// Surface friction under each wheel when the machine's reference point
    /// is at `s_m` (front wheels are ahead of it, rear wheels behind).
    pub fn friction_at(&self, s_m: f64, front_ahead_m: f64, rear_behind_m: f64) -> [f64; 4] {
        let mut mu = [self.friction; 4];
        for patch in &self.friction_patches {
            for &w in &patch.wheels {
                let pos = if w < 2 {
                    s_m + front_ahead_m
                } else {
                    s_m - rear_behind_m
                };
                if pos >= patch.from_m && pos < patch.to_m {
                    mu[w] = patch.friction;
                }
            }
        }
        mu
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::faults::FaultKind;

    const GOOD: &str = "name: t\nduration_s: 10\nterrain:\n  segments:\n    - {length_m: 5, slope_deg: 0}\n    - {name: ramp, length_m: 10, slope_deg: 10}\nsetpoint:\n  - {t_s: 0, speed_kmh: 9}\n  - {t_s: 5, speed_kmh: 12}\n";

    #[test]
    fn parses_a_good_scenario_into_si() {
        let s = Scenario::parse(GOOD, "good.yaml").unwrap();
        assert_eq!(s.mode, Mode::FeedbackFf);
        assert!((s.setpoint_mps.at(1.0) - 2.5).abs() < 1e-12);
        assert!((s.setpoint_mps.at(6.0) - 12.0 / 3.6).abs() < 1e-12);
        assert_eq!(s.terrain.segments()[1].name, "ramp");
        assert_eq!(s.setpoint_mps.change_times().collect::<Vec<_>>(), vec![5.0]);
    }

    #[test]
    fn errors_name_the_file_and_the_key() {
        let bad = GOOD.replace("length_m: 10", "length_m: -10");
        let e = Scenario::parse(&bad, "bad.yaml").unwrap_err();
        assert_eq!(e.key, "terrain.segments[1].length_m");
        assert!(
            e.to_string()
                .starts_with("bad.yaml: terrain.segments[1].length_m"),
            "{e}"
        );

        let e =
            Scenario::parse(&GOOD.replace("duration_s", "durration_s"), "typo.yaml").unwrap_err();
        assert!(e.to_string().contains("durration_s"), "{e}");

        let e = Scenario::parse(&GOOD.replace("t_s: 5", "t_s: 0"), "order.yaml").unwrap_err();
        assert_eq!(e.key, "setpoint[1].t_s");

        let e = Scenario::parse(
            &GOOD.replace("speed_kmh: 12", "speed_kmh: .nan"),
            "nan.yaml",
        )
        .unwrap_err();
        assert!(e.reason.contains("finite"), "{e}");
    }

    #[test]
    fn fault_windows_are_parsed_and_checked() {
        let text = format!("{GOOD}faults:\n  - {{kind: imu_dropout, from_s: 1, to_s: 2}}\n  - {{kind: setpoint_invalid, from_s: 3, to_s: 4, value_kmh: .inf}}\n  - {{kind: setpoint_invalid, from_s: 5, to_s: 6}}\n");
        let s = Scenario::parse(&text, "f.yaml").unwrap();
        assert_eq!(s.faults.len(), 3);
        assert_eq!(s.faults[0].kind, FaultKind::ImuDropout);
        assert!(s.faults[0].active(1.5) && !s.faults[0].active(2.0));
        assert_eq!(s.faults[1].value_mps, f64::INFINITY);
        assert!(s.faults[2].value_mps.is_nan());
        let e = Scenario::parse(&text.replace("to_s: 2", "to_s: 0.5"), "f.yaml").unwrap_err();
        assert_eq!(e.key, "faults[0].to_s");
        let e = Scenario::parse(
            &text.replace(
                "imu_dropout, from_s: 1",
                "imu_dropout, value_kmh: 3, from_s: 1",
            ),
            "f.yaml",
        )
        .unwrap_err();
        assert_eq!(e.key, "faults[0].value_kmh");
        let e = Scenario::parse(&text.replace("imu_dropout", "gremlins"), "f.yaml").unwrap_err();
        assert!(e.to_string().contains("gremlins"), "{e}");
    }

    #[test]
    fn friction_patches_sit_under_the_right_axle() {
        let text = format!("{GOOD}friction_patches:\n  - {{wheel: front_left, from_m: 10, to_m: 20, friction: 0.05}}\n");
        let s = Scenario::parse(&text, "p.yaml").unwrap();
        assert_eq!(s.friction_at(9.5, 1.0, 1.0), [0.05, 0.8, 0.8, 0.8]);
        assert_eq!(s.friction_at(5.0, 1.0, 1.0), [0.8; 4]);
        let e = Scenario::parse(&text.replace("front_left", "nose"), "p.yaml").unwrap_err();
        assert_eq!(e.key, "friction_patches[0].wheel");
    }

    #[test]
    fn a_grade_transition_longer_than_a_segment_is_refused() {
        let with =
            |l: &str| GOOD.replace("terrain:\n", &format!("terrain:\n  transition_m: {l}\n"));
        let s = Scenario::parse(&with("4"), "t.yaml").expect("4 m fits the 5 m segment");
        assert_eq!(s.terrain.transition_m(), 4.0);
        assert_eq!(s.map_terrain.transition_m(), 4.0);
        let e = Scenario::parse(&with("6"), "t.yaml").unwrap_err();
        assert_eq!(e.key, "terrain.transition_m");
        let e = Scenario::parse(&with("-1"), "t.yaml").unwrap_err();
        assert_eq!(e.key, "terrain.transition_m");
    }
}
