//! The `terrain_pitch` core, the IMU: for every `/odom` sample it advances
//! [`wl_sim::imu::ImuSim`] (path position from the odometry's speed, the
//! terrain's pitch under the axles, noise, bias and delay) and says the
//! measured grade, stamped like the odometry; every report period the
//! terrain ahead of the machine as the scenario's map has it.

use crate::report::kv;
use crate::{DiagLevel, Diagnostic, Outbox, RunConfig, Rx, SourceLock, Stamp, Throttle};
use wl_sim::imu::{ImuSim, Reading};
use wl_sim::Terrain;

/// What terrain_pitch publishes.
#[derive(Debug, Clone, PartialEq)]
pub enum PitchMsg {
    /// `/imu`.
    Imu {
        /// The odometry's stamp.
        stamp: Stamp,
        /// The measured grade.
        grade_rad: f64,
        /// The heading, from the odometry.
        yaw_rad: f64,
        /// The noise's standard deviation (the orientation's covariance).
        noise_std_rad: f64,
    },
    /// `/terrain_ahead`: the map from `from_m` over `horizon_m`, a pose every
    /// `spacing_m` (the shell encodes it from [`PitchCore::map_terrain`]).
    TerrainAhead {
        /// The stamp of the last odometry.
        stamp_s: f64,
        /// Path position it starts at.
        from_m: f64,
        /// Its length.
        horizon_m: f64,
        /// Pose spacing.
        spacing_m: f64,
    },
}

/// The IMU's state between events.
#[derive(Debug)]
pub struct PitchCore {
    run: RunConfig,
    imu: ImuSim,
    readings: u64,
    last_t_s: f64,
    last: Option<Reading>,
    odom: SourceLock,
    warn_input: Throttle,
    out: Outbox<PitchMsg>,
}

impl PitchCore {
    /// The IMU of the run `run`.
    pub fn new(run: RunConfig) -> Self {
        let v = &run.config.plant.plant.vehicle;
        let imu = ImuSim::new(
            run.config.terrain_pitch.imu,
            run.scenario.terrain.clone(),
            v.cog_to_front_axle_m,
            v.cog_to_rear_axle_m,
        );
        Self {
            imu,
            readings: 0,
            last_t_s: 0.0,
            last: None,
            odom: run.source_lock(3, "/odom", false),
            warn_input: Throttle::per_second(),
            out: Outbox::default(),
            run,
        }
    }

    /// What it said since the last drain.
    pub fn outbox(&mut self) -> &mut Outbox<PitchMsg> {
        &mut self.out
    }

    /// The terrain as the map has it (the scenario's `controller_map` may
    /// make it wrong on purpose).
    pub fn map_terrain(&self) -> &Terrain {
        &self.run.scenario.map_terrain
    }

    /// The true terrain's length.
    pub fn terrain_length_m(&self) -> f64 {
        self.imu.terrain().length_m()
    }

    /// The stamp of the last odometry (s).
    pub fn last_stamp_s(&self) -> f64 {
        self.last_t_s
    }

    /// An `/odom` sample: stamp, speed along the path, heading.
    pub fn on_odom(&mut self, rx: Rx, stamp: Stamp, speed_mps: f64, yaw_rad: f64) {
        let foreign = self.odom.foreign_writers();
        if !self.odom.admit(rx, &mut self.out) {
            if self.odom.foreign_writers() > foreign {
                self.on_report();
            }
            return;
        }
        let t = stamp.secs();
        let r = self.imu.observe(t, speed_mps);
        self.out.publish(PitchMsg::Imu {
            stamp,
            grade_rad: r.measured_pitch_rad,
            yaw_rad,
            noise_std_rad: self.run.config.terrain_pitch.imu.noise_std_rad,
        });
        self.readings += 1;
        self.last_t_s = t;
        self.last = Some(r);
    }

    /// A sample of `topic` that could not be decoded.
    pub fn on_undecodable(&mut self, rx: Rx, topic: &str, err: &str) {
        let msg = format!("bad {topic} sample: {err}");
        self.out.warn_limited(&mut self.warn_input, rx.now, &msg);
    }

    /// Discovery says the writer `source` is gone.
    pub fn on_writer_lost(&mut self, source: crate::SourceId) {
        self.odom.lost(source);
    }

    /// A parameter set took effect.
    pub fn on_parameters(&mut self, c: &wl_params::MachineConfig) {
        self.run.config.terrain_pitch = c.terrain_pitch.clone();
        self.imu.set_params(c.terrain_pitch.imu);
    }

    /// The slow period: the terrain ahead, and the diagnostics.
    pub fn on_report(&mut self) {
        let tp = &self.run.config.terrain_pitch;
        self.out.publish(PitchMsg::TerrainAhead {
            stamp_s: self.last_t_s,
            from_m: self.imu.distance_m(),
            horizon_m: tp.path_horizon_m,
            spacing_m: tp.path_spacing_m,
        });
        let mut values = vec![
            kv("readings", self.readings),
            kv("distance_m", self.imu.distance_m()),
            kv("foreign_odom_refused", self.odom.refused()),
        ];
        if let Some(r) = &self.last {
            values.push(kv("true_pitch_rad", r.true_pitch_rad));
            values.push(kv("measured_pitch_rad", r.measured_pitch_rad));
        }
        let (level, message) = self
            .odom
            .take_alarm()
            .unwrap_or((DiagLevel::Ok, "running".into()));
        self.out.diagnostic(Diagnostic {
            stamp_s: self.last_t_s,
            level,
            message,
            values,
        });
    }

    /// The node stops: its summary line.
    pub fn on_stop(&mut self) {
        self.out.info(format!(
            "stopping after {} readings at {:.1} m",
            self.readings,
            self.imu.distance_m()
        ));
    }
}
