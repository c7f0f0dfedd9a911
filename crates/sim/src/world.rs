//! The world: the plant on the scenario's terrain, stepped at its fixed
//! step, with the command in force held between control ticks.
//!
//! The batch runner ([`crate::run`]) steps it once per step and samples its
//! driver every control period; the `plant_sim` node steps it up to the wall
//! clock ([`World::advance_to`]) whenever a command arrives and at every
//! tick. Both therefore compute the physics, the terrain pitch, the friction
//! under each wheel and the recorded samples with the same code.
//!
//! The world also holds what only the node set needs: the operator's yaw
//! rate turned into an articulation angle ([`articulation_for_yaw_rate`]),
//! the wheel angles (integrated motor speeds, for `/joint_states`) and the
//! stamp of the command in force, which the recorder uses to join each
//! sample with the controller's terms.

use crate::faults::Injected;
use crate::scenario::Scenario;
use crate::signals::{Command, ControlTerms, Observation, OfferedSetpoint, Sample};
use wl_model::{step, wheel_speed_ratios, PlantInput, PlantOutput, PlantParams, PlantState};

/// Below this speed the yaw-rate request is solved as if the machine moved
/// this fast, so a yaw rate at standstill articulates the frame (as an
/// articulated loader does) instead of asking for an infinite angle.
pub const STEER_SPEED_FLOOR_MPS: f64 = 0.5;

/// The articulation angle at which the machine, moving at `speed_mps`, turns
/// at `yaw_rate_rad_s`, within `±max_rad`. Inverts the path-curvature
/// relation of [`wheel_speed_ratios`] by bisection (curvature grows with
/// the angle); positive yaw rate (left) gives a positive angle.
pub fn articulation_for_yaw_rate(
    plant: &PlantParams,
    yaw_rate_rad_s: f64,
    speed_mps: f64,
    max_rad: f64,
) -> f64 {
    if yaw_rate_rad_s == 0.0 || !yaw_rate_rad_s.is_finite() || max_rad <= 0.0 {
        return 0.0;
    }
    let v = speed_mps.abs().max(STEER_SPEED_FLOOR_MPS);
    // Driving backwards turns the other way for the same angle.
    let want = (yaw_rate_rad_s / v).abs();
    let curvature = |g: f64| wheel_speed_ratios(plant, g).1.abs();
    let (mut lo, mut hi) = (0.0, max_rad);
    if curvature(hi) <= want {
        lo = hi;
    } else {
        for _ in 0..50 {
            let mid = 0.5 * (lo + hi);
            if curvature(mid) < want {
                lo = mid;
            } else {
                hi = mid;
            }
        }
    }
    let sign = yaw_rate_rad_s.signum() * if speed_mps < 0.0 { -1.0 } else { 1.0 };
    sign * lo
}

/// One recorded sample and the stamp of the command in force during it.
#[derive(Debug, Clone, PartialEq)]
pub struct Recorded {
    /// The sample, as the batch runner records it.
    pub sample: Sample,
    /// Stamp (s) of the plant state the command in force answered.
    pub command_stamp_s: f64,
}

/// The plant on its terrain, stepped at a fixed step.
#[derive(Debug, Clone)]
pub struct World {
    scn: Scenario,
    plant: PlantParams,
    dt: f64,
    out_every: u64,
    k: u64,
    x: PlantState,
    out: PlantOutput,
    last_input: PlantInput,
    cmd: Command,
    cmd_stamp_s: f64,
    operator_setpoint_mps: Option<f64>,
    yaw_rate_rad_s: f64,
    max_articulation_rad: f64,
    /// How fast the yaw-rate steering may move the articulation.
    max_steer_rate_rad_s: f64,
    /// The articulation the yaw-rate steering holds now.
    steer_rad: f64,
    engine_energy_j: f64,
    relief_energy_j: f64,
    brake_energy_j: f64,
    fuel_g: f64,
    wheel_angle_rad: [f64; 4],
    articulation_rate_rad_s: f64,
    swash_rate_per_s: f64,
    /// The loading cycle's pile phase in progress: (cycle, phase) and the
    /// path position where it began (how far the machine has pushed in).
    pile_from: Option<((usize, usize), f64)>,
    recorded: Vec<Recorded>,
}

impl World {
    /// The machine at rest at the start of `scn`, stepped every `step_s`,
    /// recording a sample every `scn.output_period_s`.
    pub fn new(scn: Scenario, plant: PlantParams, step_s: f64) -> Self {
        let x = PlantState::at_rest(&plant);
        let out = PlantOutput {
            dp_pa: x.dp_pa(),
            ..PlantOutput::default()
        };
        let cmd = Command {
            engine_speed_rad_s: x.engine_speed_rad_s,
            stroke: 0.0,
            service_brake_nm: 0.0,
            terms: ControlTerms::default(),
        };
        let out_every = ((scn.output_period_s / step_s).round() as u64).max(1);
        Self {
            last_input: PlantInput {
                motor_setting: scn.motor_setting,
                friction: [scn.friction; 4],
                ..PlantInput::new(cmd.engine_speed_rad_s, 0.0)
            },
            scn,
            plant,
            dt: step_s,
            out_every,
            k: 0,
            x,
            out,
            cmd,
            cmd_stamp_s: f64::NAN,
            operator_setpoint_mps: None,
            yaw_rate_rad_s: 0.0,
            max_articulation_rad: 0.0,
            max_steer_rate_rad_s: f64::INFINITY,
            steer_rad: 0.0,
            engine_energy_j: 0.0,
            relief_energy_j: 0.0,
            brake_energy_j: 0.0,
            fuel_g: 0.0,
            wheel_angle_rad: [0.0; 4],
            articulation_rate_rad_s: 0.0,
            swash_rate_per_s: 0.0,
            pile_from: None,
            recorded: Vec::new(),
        }
    }

    /// Lets the operator's yaw rate steer, up to `max_rad` of articulation
    /// (0, the default, ignores yaw rates).
    pub fn with_max_articulation(mut self, max_rad: f64) -> Self {
        self.max_articulation_rad = max_rad;
        self
    }

    /// The yaw-rate steering moves the articulation at most `rate_rad_s`
    /// (the steering cylinders' speed; unlimited by default).
    pub fn with_max_steer_rate(mut self, rate_rad_s: f64) -> Self {
        self.max_steer_rate_rad_s = rate_rad_s;
        self
    }

    /// The scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.scn
    }

    /// The machine's parameters.
    pub fn plant(&self) -> &PlantParams {
        &self.plant
    }

    /// Steps done.
    pub fn steps(&self) -> u64 {
        self.k
    }

    /// Simulated time, `steps × step`.
    pub fn time_s(&self) -> f64 {
        self.k as f64 * self.dt
    }

    /// The plant state.
    pub fn state(&self) -> &PlantState {
        &self.x
    }

    /// Outputs of the last step.
    pub fn output(&self) -> &PlantOutput {
        &self.out
    }

    /// Inputs of the last step (commands, articulation, pitch, friction).
    pub fn input(&self) -> &PlantInput {
        &self.last_input
    }

    /// The command in force.
    pub fn command(&self) -> &Command {
        &self.cmd
    }

    /// Wheel angles, integrated from the motor speeds.
    pub fn wheel_angle_rad(&self) -> [f64; 4] {
        self.wheel_angle_rad
    }

    /// Articulation rate over the last step.
    pub fn articulation_rate_rad_s(&self) -> f64 {
        self.articulation_rate_rad_s
    }

    /// Swash-plate rate over the last step, fraction of stroke per second.
    pub fn swash_rate_per_s(&self) -> f64 {
        self.swash_rate_per_s
    }

    /// Fuel burnt so far.
    pub fn fuel_g(&self) -> f64 {
        self.fuel_g
    }

    /// Heat the service brakes took in so far.
    pub fn brake_energy_j(&self) -> f64 {
        self.brake_energy_j
    }

    /// Engine energy delivered so far.
    pub fn engine_energy_j(&self) -> f64 {
        self.engine_energy_j
    }

    /// The true pitch of the machine on the terrain now.
    pub fn pitch_rad(&self) -> f64 {
        let v = &self.plant.vehicle;
        self.scn.terrain.machine_pitch(
            self.x.distance_m,
            v.cog_to_front_axle_m,
            v.cog_to_rear_axle_m,
        )
    }

    /// The operator's setpoint (recorded in the samples) at time `t_s`: the
    /// one set by [`Self::set_operator`], else the scenario's profile.
    pub fn setpoint_mps(&self, t_s: f64) -> f64 {
        self.operator_setpoint_mps
            .unwrap_or_else(|| self.scn.setpoint_mps.at(t_s))
    }

    /// What the driver's sensors see now. The pitch is the grade as the
    /// cruise controller node reads it from the plant's `/odom` orientation
    /// (grade and heading through the quaternion, [`wl_attitude::grade_read`]):
    /// its last bits reach the controller's steady-state inverse, so the
    /// batch run and the node set in lockstep agree bit for bit.
    pub fn observation(&self) -> Observation {
        let t = self.time_s();
        Observation {
            t_s: t,
            setpoint: OfferedSetpoint {
                mps: self.setpoint_mps(t),
                received: true,
            },
            motor_speed_rad_s: self.x.wheel_speed_rad_s,
            engine_speed_rad_s: self.x.engine_speed_rad_s,
            dp_pa: self.out.dp_pa,
            pitch_rad: wl_attitude::grade_read(self.pitch_rad(), self.x.yaw_rad),
            distance_m: self.x.distance_m,
            stroke: self.x.stroke,
            imu_age_s: 0.0,
            state_fresh: true,
        }
    }

    /// Puts `cmd` in force; `stamp_s` is the time of the state it answers.
    pub fn set_command(&mut self, cmd: Command, stamp_s: f64) {
        self.cmd = cmd;
        self.cmd_stamp_s = stamp_s;
    }

    /// The operator's input: speed setpoint (recorded only; the controller
    /// acts on it) and yaw rate (steers, see [`Self::with_max_articulation`]).
    pub fn set_operator(&mut self, setpoint_mps: f64, yaw_rate_rad_s: f64) {
        self.operator_setpoint_mps = Some(setpoint_mps);
        self.yaw_rate_rad_s = yaw_rate_rad_s;
    }

    /// The operator's yaw rate alone (the setpoint stays the scenario's).
    pub fn set_yaw_rate(&mut self, yaw_rate_rad_s: f64) {
        self.yaw_rate_rad_s = yaw_rate_rad_s;
    }

    /// One plant step with the command in force.
    pub fn step_once(&mut self) {
        let t = self.time_s();
        let (ahead, behind) = (
            self.plant.vehicle.cog_to_front_axle_m,
            self.plant.vehicle.cog_to_rear_axle_m,
        );
        let x = &self.x;
        let pitch = self.scn.terrain.machine_pitch(x.distance_m, ahead, behind);
        let want = articulation_for_yaw_rate(
            &self.plant,
            self.yaw_rate_rad_s,
            x.speed_mps,
            self.max_articulation_rad,
        );
        let max_step = self.max_steer_rate_rad_s * self.dt;
        let steer = if max_step.is_finite() {
            self.steer_rad + (want - self.steer_rad).clamp(-max_step, max_step)
        } else {
            want
        };
        self.steer_rad = steer;
        let resistance_n = self.pile_resistance_n(t);
        let x = &self.x;
        let input = PlantInput {
            engine_speed_cmd_rad_s: self.cmd.engine_speed_rad_s,
            stroke_cmd: self.cmd.stroke,
            motor_setting: self.scn.motor_setting,
            articulation_rad: self.scn.articulation_rad.at(t) + steer,
            pitch_rad: pitch,
            friction: self.scn.friction_at(x.distance_m, ahead, behind),
            service_brake_nm: self.cmd.service_brake_nm,
            resistance_n,
        };
        let (nx, o) = step(&self.plant, x, &input, self.dt);
        self.engine_energy_j += o.engine_power_w * self.dt;
        self.relief_energy_j += o.relief_power_w * self.dt;
        self.brake_energy_j += o.brake_power_w * self.dt;
        self.fuel_g += self
            .plant
            .engine
            .fuel_rate_g_s(x.engine_speed_rad_s, o.engine_torque_nm)
            * self.dt;
        for i in 0..4 {
            self.wheel_angle_rad[i] += nx.wheel_speed_rad_s[i] * self.dt;
        }
        self.articulation_rate_rad_s =
            (input.articulation_rad - self.last_input.articulation_rad) / self.dt;
        self.swash_rate_per_s = (nx.stroke - self.x.stroke) / self.dt;
        self.x = nx;
        self.out = o;
        self.k += 1;
        if self.k.is_multiple_of(self.out_every) {
            // Only the samples record the setpoint: looked up for them alone.
            let setpoint = self.setpoint_mps(t);
            self.recorded.push(Recorded {
                sample: Sample {
                    state: self.x.clone(),
                    out: self.out.clone(),
                    input: input.clone(),
                    setpoint_mps: setpoint,
                    command: self.cmd,
                    engine_energy_j: self.engine_energy_j,
                    relief_energy_j: self.relief_energy_j,
                    brake_energy_j: self.brake_energy_j,
                    fuel_g: self.fuel_g,
                    faults_injected: Injected::at(&self.scn.faults, self.time_s()),
                },
                command_stamp_s: self.cmd_stamp_s,
            });
        }
        self.last_input = input;
    }

    /// The resistance of the loading cycle's pile at `t_s`: in a pile phase
    /// it builds with how far the machine has pushed in since the phase
    /// began (`Pile::resistance_n`); elsewhere there is none.
    fn pile_resistance_n(&mut self, t_s: f64) -> f64 {
        let Some(c) = &self.scn.cycle else {
            return 0.0;
        };
        let Some(at) = c.at(t_s) else {
            self.pile_from = None;
            return 0.0;
        };
        let Some(pile) = c.phases[at.1].pile else {
            self.pile_from = None;
            return 0.0;
        };
        let d = self.x.distance_m;
        let from = match self.pile_from {
            Some((k, from)) if k == at => from,
            _ => {
                self.pile_from = Some((at, d));
                d
            }
        };
        pile.resistance_n(d - from)
    }

    /// Steps until simulated time reaches `t_s` (never backwards); returns
    /// the number of steps taken.
    pub fn advance_to(&mut self, t_s: f64) -> u64 {
        let target = ((t_s / self.dt) + 1e-6).floor();
        let mut n = 0;
        while (self.k as f64) < target {
            self.step_once();
            n += 1;
        }
        n
    }

    /// Takes the samples recorded since the last call.
    pub fn take_recorded(&mut self) -> Vec<Recorded> {
        std::mem::take(&mut self.recorded)
    }

    /// Takes the samples recorded since the last call, keeping the buffer
    /// (the batch runner drains after every step, so it never grows).
    pub fn drain_recorded(&mut self) -> std::vec::Drain<'_, Recorded> {
        self.recorded.drain(..)
    }
}
