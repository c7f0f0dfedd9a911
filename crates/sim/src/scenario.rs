//! Scenario files: terrain, setpoint profile, optional fixed actuator
//! commands, duration and model. Parsed from YAML text (the caller reads
//! the file), checked once, and turned into SI.

use crate::faults::{FaultKind, FaultWindow};
use crate::terrain::Terrain;
use serde::Deserialize;
use wl_model::units::{deg_to_rad, kmh_to_mps, rpm_to_rad_s};
use wl_model::{MotorSetting, VehicleModel, WHEEL_NAMES};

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
        [
            Mode::Fixed,
            Mode::OpenLoop,
            Mode::Feedback,
            Mode::FeedbackFf,
            Mode::Predictive,
        ]
        .into_iter()
        .find(|m| m.name() == s)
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

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawStep {
    t_s: f64,
    value: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSetpoint {
    t_s: f64,
    speed_kmh: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSegment {
    name: Option<String>,
    length_m: f64,
    slope_deg: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTerrain {
    friction: Option<f64>,
    /// Grade transition length at each joint, m (0: sharp).
    transition_m: Option<f64>,
    #[serde(default)]
    segments: Vec<RawSegment>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMapError {
    #[serde(default)]
    slope_error_deg: f64,
    #[serde(default)]
    shift_m: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCommands {
    engine_rpm: Vec<RawStep>,
    stroke_percent: Vec<RawStep>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPatch {
    wheel: String,
    from_m: f64,
    to_m: f64,
    friction: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFault {
    kind: FaultKind,
    from_s: f64,
    to_s: f64,
    value_kmh: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScenario {
    name: String,
    #[serde(default)]
    description: String,
    duration_s: f64,
    model: Option<VehicleModel>,
    mode: Option<Mode>,
    output_period_s: Option<f64>,
    terrain: Option<RawTerrain>,
    #[serde(default)]
    setpoint: Vec<RawSetpoint>,
    commands: Option<RawCommands>,
    #[serde(default)]
    articulation_deg: Vec<RawStep>,
    #[serde(default)]
    friction_patches: Vec<RawPatch>,
    motor_setting: Option<MotorSetting>,
    controller_map: Option<RawMapError>,
    #[serde(default)]
    faults: Vec<RawFault>,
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
}

/// The controller's wrong map: every sloped segment `slope_error_rad`
/// steeper (in its own direction), and everything `shift_m` further along
/// the path (a longer or shorter first segment, or a level lead-in).
fn map_parts(
    parts: &[(String, f64, f64)],
    slope_error_rad: f64,
    shift_m: f64,
) -> Vec<(String, f64, f64)> {
    let mut out: Vec<(String, f64, f64)> = parts
        .iter()
        .map(|(n, l, s)| {
            let s = if *s == 0.0 {
                0.0
            } else {
                s + slope_error_rad * s.signum()
            };
            (n.clone(), *l, s)
        })
        .collect();
    if shift_m > 0.0 {
        out.insert(0, ("map_shift".into(), shift_m, 0.0));
    } else if shift_m < 0.0 {
        let mut cut = -shift_m;
        while cut > 0.0 && !out.is_empty() {
            if out[0].1 > cut {
                out[0].1 -= cut;
                cut = 0.0;
            } else {
                cut -= out[0].1;
                out.remove(0);
            }
        }
    }
    out
}

struct Ctx<'a> {
    file: &'a str,
}

impl Ctx<'_> {
    fn err(&self, key: impl Into<String>, reason: impl Into<String>) -> ScenarioError {
        ScenarioError {
            file: self.file.into(),
            key: key.into(),
            reason: reason.into(),
        }
    }
    fn num(&self, key: &str, v: f64, lo: f64, hi: f64) -> Result<f64, ScenarioError> {
        if !v.is_finite() {
            return Err(self.err(key, format!("must be finite, found {v}")));
        }
        if v < lo || v > hi {
            return Err(self.err(key, format!("= {v}: must be in [{lo}, {hi}]")));
        }
        Ok(v)
    }
    /// Checks a step profile given in edge units (`field` names the value
    /// key, bounds in that unit) and converts each value to SI with `to_si`.
    fn profile(
        &self,
        key: &str,
        field: &str,
        steps: &[(f64, f64)],
        duration: f64,
        (lo, hi): (f64, f64),
        to_si: fn(f64) -> f64,
    ) -> Result<Profile, ScenarioError> {
        if steps.is_empty() {
            return Err(self.err(key, "needs at least one step"));
        }
        let mut out = Vec::with_capacity(steps.len());
        for (i, &(t, v)) in steps.iter().enumerate() {
            let t = self.num(&format!("{key}[{i}].t_s"), t, 0.0, duration)?;
            let v = to_si(self.num(&format!("{key}[{i}].{field}"), v, lo, hi)?);
            if i == 0 && t != 0.0 {
                return Err(self.err(format!("{key}[0].t_s"), "the first step must be at t_s = 0"));
            }
            if let Some(&(prev, _)) = out.last() {
                if t <= prev {
                    return Err(self.err(format!("{key}[{i}].t_s"), "times must increase"));
                }
            }
            out.push((t, v));
        }
        Ok(Profile { steps: out })
    }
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
        }
    }

    /// Parses and checks scenario text; `file` names it in errors.
    pub fn parse(text: &str, file: &str) -> Result<Self, ScenarioError> {
        let ctx = Ctx { file };
        let raw: RawScenario = serde_saphyr::from_str(text)
            .map_err(|e| ctx.err("(yaml)", e.to_string().replace('\n', " ")))?;
        if raw.name.is_empty()
            || !raw
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        {
            return Err(ctx.err("name", "must be non-empty letters, digits, '_' or '-'"));
        }
        let duration_s = ctx.num("duration_s", raw.duration_s, 1e-3, 24.0 * 3600.0)?;
        let output_period_s = ctx.num(
            "output_period_s",
            raw.output_period_s.unwrap_or(0.01),
            1e-3,
            10.0,
        )?;

        let (friction, terrain, map_terrain) = match &raw.terrain {
            None => (0.8, Terrain::flat(), Terrain::flat()),
            Some(t) => {
                let friction = ctx.num("terrain.friction", t.friction.unwrap_or(0.8), 0.0, 2.0)?;
                let mut parts = Vec::new();
                for (i, s) in t.segments.iter().enumerate() {
                    let length = ctx.num(
                        &format!("terrain.segments[{i}].length_m"),
                        s.length_m,
                        1e-3,
                        1e6,
                    )?;
                    let slope = ctx.num(
                        &format!("terrain.segments[{i}].slope_deg"),
                        s.slope_deg,
                        -45.0,
                        45.0,
                    )?;
                    parts.push((
                        s.name.clone().unwrap_or_else(|| format!("segment_{i}")),
                        length,
                        deg_to_rad(slope),
                    ));
                }
                let map = match &raw.controller_map {
                    None => parts.clone(),
                    Some(m) => {
                        let err = deg_to_rad(ctx.num(
                            "controller_map.slope_error_deg",
                            m.slope_error_deg,
                            -20.0,
                            20.0,
                        )?);
                        let shift = ctx.num("controller_map.shift_m", m.shift_m, -1e3, 1e3)?;
                        map_parts(&parts, err, shift)
                    }
                };
                // A curve longer than a segment would overlap its neighbour's.
                let shortest = parts.iter().map(|p| p.1).fold(1e3, f64::min);
                let transition = ctx.num(
                    "terrain.transition_m",
                    t.transition_m.unwrap_or(0.0),
                    0.0,
                    shortest,
                )?;
                (
                    friction,
                    Terrain::new(&parts).with_transition(transition),
                    Terrain::new(&map).with_transition(transition),
                )
            }
        };

        // An empty setpoint stays empty: only the controller modes need one.
        let setpoint: Vec<(f64, f64)> = raw.setpoint.iter().map(|s| (s.t_s, s.speed_kmh)).collect();
        let setpoint_mps = if setpoint.is_empty() {
            Profile { steps: Vec::new() }
        } else {
            ctx.profile(
                "setpoint",
                "speed_kmh",
                &setpoint,
                duration_s,
                (-60.0, 60.0),
                kmh_to_mps,
            )?
        };

        let commands = match &raw.commands {
            None => None,
            Some(c) => {
                let rpm: Vec<(f64, f64)> = c.engine_rpm.iter().map(|s| (s.t_s, s.value)).collect();
                let stroke: Vec<(f64, f64)> =
                    c.stroke_percent.iter().map(|s| (s.t_s, s.value)).collect();
                Some(Commands {
                    engine_speed_rad_s: ctx.profile(
                        "commands.engine_rpm",
                        "value",
                        &rpm,
                        duration_s,
                        (0.0, 5000.0),
                        rpm_to_rad_s,
                    )?,
                    stroke: ctx.profile(
                        "commands.stroke_percent",
                        "value",
                        &stroke,
                        duration_s,
                        (-100.0, 100.0),
                        |v| v / 100.0,
                    )?,
                })
            }
        };
        let mode = match (raw.mode, &commands) {
            (Some(m), _) => m,
            (None, Some(_)) => Mode::Fixed,
            (None, None) => Mode::FeedbackFf,
        };

        let art: Vec<(f64, f64)> = raw
            .articulation_deg
            .iter()
            .map(|s| (s.t_s, s.value))
            .collect();
        let articulation_rad = if art.is_empty() {
            Profile::constant(0.0)
        } else {
            ctx.profile(
                "articulation_deg",
                "value",
                &art,
                duration_s,
                (-45.0, 45.0),
                deg_to_rad,
            )?
        };

        let mut friction_patches = Vec::new();
        for (i, p) in raw.friction_patches.iter().enumerate() {
            let key = format!("friction_patches[{i}]");
            let wheels = if p.wheel == "all" {
                vec![0, 1, 2, 3]
            } else {
                match WHEEL_NAMES.iter().position(|w| *w == p.wheel) {
                    Some(w) => vec![w],
                    None => {
                        return Err(ctx.err(
                            format!("{key}.wheel"),
                            format!(
                                "= {:?}: must be `all` or one of {}",
                                p.wheel,
                                WHEEL_NAMES.join(", ")
                            ),
                        ))
                    }
                }
            };
            let from_m = ctx.num(&format!("{key}.from_m"), p.from_m, -1e6, 1e6)?;
            let to_m = ctx.num(&format!("{key}.to_m"), p.to_m, -1e6, 1e6)?;
            if to_m <= from_m {
                return Err(ctx.err(format!("{key}.to_m"), "must be beyond from_m"));
            }
            let friction = ctx.num(&format!("{key}.friction"), p.friction, 0.0, 2.0)?;
            friction_patches.push(FrictionPatch {
                wheels,
                from_m,
                to_m,
                friction,
            });
        }

        let mut faults = Vec::new();
        for (i, f) in raw.faults.iter().enumerate() {
            let key = format!("faults[{i}]");
            let from_s = ctx.num(&format!("{key}.from_s"), f.from_s, 0.0, duration_s)?;
            let to_s = ctx.num(&format!("{key}.to_s"), f.to_s, 0.0, f64::MAX)?;
            if to_s <= from_s {
                return Err(ctx.err(format!("{key}.to_s"), "must be after from_s"));
            }
            let value_mps = match (f.kind, f.value_kmh) {
                (FaultKind::SetpointInvalid, v) => kmh_to_mps(v.unwrap_or(f64::NAN)),
                (_, None) => f64::NAN,
                (k, Some(_)) => {
                    return Err(ctx.err(
                        format!("{key}.value_kmh"),
                        format!("only `setpoint_invalid` takes a value, not `{}`", k.name()),
                    ))
                }
            };
            faults.push(FaultWindow {
                kind: f.kind,
                from_s,
                to_s,
                value_mps,
            });
        }

        let scenario = Self {
            file: file.into(),
            name: raw.name,
            description: raw.description,
            duration_s,
            model: raw.model,
            mode,
            output_period_s,
            terrain,
            map_terrain,
            friction,
            friction_patches,
            setpoint_mps,
            commands,
            articulation_rad,
            motor_setting: raw.motor_setting.unwrap_or_default(),
            faults,
        };
        scenario.check_mode(mode)?;
        Ok(scenario)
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

    const GOOD: &str = "name: t\nduration_s: 10\nterrain:\n  segments:\n    - {length_m: 5, slope_deg: 0}\n    - {name: ramp, length_m: 10, slope_deg: 10}\nsetpoint:\n  - {t_s: 0, speed_kmh: 9}\n  - {t_s: 5, speed_kmh: 12}\n";

    #[test]
    fn parses_a_good_scenario_into_si() {
        let s = Scenario::parse(GOOD, "good.yaml").unwrap();
        assert_eq!(s.mode, Mode::FeedbackFf);
        assert!((s.setpoint_mps.at(1.0) - 2.5).abs() < 1e-12);
        assert!((s.setpoint_mps.at(6.0) - 12.0 / 3.6).abs() < 1e-12);
        assert_eq!(s.terrain.segments[1].name, "ramp");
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
