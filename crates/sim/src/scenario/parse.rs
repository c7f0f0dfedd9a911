//! Scenario files read: the raw shapes serde fills from the YAML, and the
//! checks that turn them into a [`Scenario`] in SI, naming file and key.

use super::{
    Commands, Cycle, CyclePhase, FrictionPatch, Mode, Pile, Profile, Scenario, ScenarioError,
};
use crate::faults::{FaultKind, FaultWindow};
use crate::terrain::Terrain;
use serde::Deserialize;
use wl_model::units::{deg_to_rad, kmh_to_mps, rpm_to_rad_s};
use wl_model::{MotorSetting, VehicleModel, WHEEL_NAMES};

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
struct RawPile {
    force_kn: f64,
    fill_m: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCyclePhase {
    name: String,
    speed_kmh: f64,
    duration_s: f64,
    pile: Option<RawPile>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCycle {
    count: usize,
    phases: Vec<RawCyclePhase>,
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
    cycle: Option<RawCycle>,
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

/// The setpoint profile of `count` cycles from t = 0, then standstill.
fn cycle_setpoint(c: &Cycle) -> Profile {
    let mut steps: Vec<(f64, f64)> = Vec::new();
    for k in 0..c.count {
        for (j, p) in c.phases.iter().enumerate() {
            steps.push((c.phase_start_s(k, j), p.setpoint_mps));
        }
    }
    steps.push((c.phase_start_s(c.count, 0), 0.0));
    Profile { steps }
}

impl Ctx<'_> {
    /// Checks a `cycle` section: at least one phase, each of a positive
    /// duration and a speed in the setpoint's range, piles with a positive
    /// force and fill; the cycles must fit in the run.
    fn cycle(&self, c: &RawCycle, duration_s: f64) -> Result<Cycle, ScenarioError> {
        if c.count == 0 {
            return Err(self.err("cycle.count", "must be at least 1"));
        }
        if c.phases.is_empty() {
            return Err(self.err("cycle.phases", "needs at least one phase"));
        }
        let mut phases = Vec::with_capacity(c.phases.len());
        for (i, p) in c.phases.iter().enumerate() {
            let key = format!("cycle.phases[{i}]");
            if p.name.is_empty() {
                return Err(self.err(format!("{key}.name"), "must not be empty"));
            }
            let speed = self.num(&format!("{key}.speed_kmh"), p.speed_kmh, -60.0, 60.0)?;
            let duration = self.num(&format!("{key}.duration_s"), p.duration_s, 1e-3, 3600.0)?;
            let pile = match &p.pile {
                None => None,
                Some(pl) => Some(Pile {
                    force_n: 1e3
                        * self.num(&format!("{key}.pile.force_kn"), pl.force_kn, 0.0, 1e3)?,
                    fill_m: self.num(&format!("{key}.pile.fill_m"), pl.fill_m, 1e-3, 100.0)?,
                }),
            };
            phases.push(CyclePhase {
                name: p.name.clone(),
                setpoint_mps: kmh_to_mps(speed),
                duration_s: duration,
                pile,
            });
        }
        let cycle = Cycle {
            count: c.count,
            phases,
        };
        let total = cycle.phase_start_s(cycle.count, 0);
        if total > duration_s {
            return Err(self.err(
                "cycle.count",
                format!(
                    "{} cycles of {:.3} s take {total:.3} s, more than duration_s {duration_s}",
                    c.count,
                    cycle.period_s()
                ),
            ));
        }
        Ok(cycle)
    }
}

impl Scenario {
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

        let cycle = match &raw.cycle {
            None => None,
            Some(c) => Some(ctx.cycle(c, duration_s)?),
        };
        if cycle.is_some() && !raw.setpoint.is_empty() {
            return Err(ctx.err(
                "setpoint",
                "a scenario with a `cycle` takes its setpoint from the cycle's phases: give one or the other",
            ));
        }
        // An empty setpoint stays empty: only the controller modes need one.
        let setpoint: Vec<(f64, f64)> = raw.setpoint.iter().map(|s| (s.t_s, s.speed_kmh)).collect();
        let setpoint_mps = if let Some(c) = &cycle {
            cycle_setpoint(c)
        } else if setpoint.is_empty() {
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
            cycle,
        };
        scenario.check_mode(mode)?;
        Ok(scenario)
    }
}
