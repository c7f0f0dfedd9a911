//! Standard messages ↔ the cores' types. Plain mapping of fields (names,
//! units, the REP 103 sign of pitch); nothing is computed here that the
//! cores do not already give, beside the one check the cores cannot make
//! (an orientation must be a unit quaternion: [`grade_checked`]).
//!
//! Pitch: the cores use the *grade*, nose-up positive. ROS (REP 103, x
//! forward, z up) rotates nose-up by a *negative* angle about y, so the
//! orientation published for grade θ is `from_rpy(0, −θ, yaw)` and the grade
//! read back is `−q.pitch()` ([`wl_attitude`], whose [`wl_attitude::grade_read`]
//! gives the batch simulator and the node container the same bits).

use wl_msgs::builtin_interfaces::Time;
use wl_msgs::diagnostic_msgs::{DiagnosticArray, DiagnosticStatus, KeyValue};
use wl_msgs::geometry_msgs::{
    Point, Pose, PoseStamped, PoseWithCovariance, Quaternion, Twist, TwistWithCovariance, Vector3,
};
use wl_msgs::nav_msgs::{Odometry, Path};
use wl_msgs::sensor_msgs::{Imu, JointState};
use wl_msgs::std_msgs::{Float64MultiArray, Header};
use wl_msgs::topics::joints;
use wl_node_core::plant::PlantSnapshot;
use wl_node_core::{Diagnostic, DriveCommand, Stamp, StateSample};
use wl_sim::{PlantReading, Terrain};

/// A stamp from simulated seconds.
pub fn stamp(t_s: f64) -> Time {
    Time::from_secs_f64(t_s)
}

/// Simulated seconds from a header.
pub fn secs(h: &Header) -> f64 {
    h.stamp.as_secs_f64()
}

/// A header's stamp as the cores' identity of a state (exact nanoseconds).
pub fn stamp_of(h: &Header) -> Stamp {
    Stamp(h.stamp.to_nanos())
}

/// The wire form of a core's stamp (exact).
pub fn time(s: Stamp) -> Time {
    Time::from_nanos(s.0)
}

/// The DDS source timestamp of a sample (a lockstep replay sets it to the
/// state's time a `/cmd_vel` is for).
pub fn source_stamp(info: &ros2_client::MessageInfo) -> Option<Stamp> {
    info.source_timestamp().map(|t| Stamp(t.to_nanos()))
}

/// The operator's input of a Twist.
pub fn twist(t: &Twist) -> wl_node_core::Twist {
    wl_node_core::Twist {
        speed_mps: t.linear.x,
        yaw_rate_rad_s: t.angular.z,
    }
}

/// A `/joint_states` sample as the controller cores take it.
pub fn state_sample(js: &JointState) -> StateSample {
    StateSample {
        stamp: stamp_of(&js.header),
        input: plant_reading(js, 0.0),
    }
}

/// The tf frame ids of one machine (`odom`, `base_link`, `imu_link`,
/// `terrain`), prefixed with its namespace as multi-robot setups name
/// them: `loader1/odom` under `/loader1`, plain `odom` in the root.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Frames {
    prefix: String,
}

impl Frames {
    /// The frames of the machine in namespace `ns` (`/`, `/a/b`).
    pub fn for_namespace(ns: &str) -> Self {
        let p = ns.trim_matches('/');
        Self {
            prefix: if p.is_empty() {
                String::new()
            } else {
                format!("{p}/")
            },
        }
    }

    /// `frame` of this machine (an empty frame id stays empty).
    pub fn name(&self, frame: &str) -> String {
        if frame.is_empty() || self.prefix.is_empty() {
            frame.to_owned()
        } else {
            format!("{}{frame}", self.prefix)
        }
    }

    /// The header's frame, made this machine's.
    pub fn header(&self, h: &mut Header) {
        h.frame_id = self.name(&h.frame_id);
    }
}

/// The orientation of a machine on grade `grade_rad` heading `yaw_rad`
/// (REP 103, [`wl_attitude::orientation`]).
pub fn orientation(grade_rad: f64, yaw_rad: f64) -> Quaternion {
    wl_attitude::orientation(grade_rad, yaw_rad).into()
}

/// The grade (nose-up positive) of an orientation ([`wl_attitude::grade`]).
pub fn grade(q: &Quaternion) -> f64 {
    wl_attitude::grade(&(*q).into())
}

/// A quaternion further than this from unit length is refused.
pub const QUATERNION_NORM_TOLERANCE: f64 = 0.01;

/// The grade of an orientation, or why it is refused (not finite, or not a
/// unit quaternion: a rotation cannot be read from it).
pub fn grade_checked(q: &Quaternion) -> Result<f64, String> {
    let n = (q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w).sqrt();
    if !n.is_finite() {
        return Err("orientation is not finite".into());
    }
    if (n - 1.0).abs() > QUATERNION_NORM_TOLERANCE {
        return Err(format!(
            "orientation is not a unit quaternion (norm {n:.4})"
        ));
    }
    let g = grade(q);
    if g.is_finite() {
        Ok(g)
    } else {
        Err("orientation gives no pitch".into())
    }
}

/// `/joint_states` of a state of the world, stamped with its time.
pub fn joint_states(w: &PlantSnapshot) -> JointState {
    let (x, o) = (&w.state, &w.output);
    let mut js = JointState {
        header: Header::new(stamp(w.t_s), "base_link"),
        ..JointState::default()
    };
    let mut push = |name: &str, p: f64, v: f64, e: f64| {
        js.name.push(name.into());
        js.position.push(p);
        js.velocity.push(v);
        js.effort.push(e);
    };
    for i in 0..4 {
        push(
            joints::WHEELS[i],
            w.wheel_angle_rad[i],
            x.wheel_speed_rad_s[i],
            o.motor_torque_nm[i],
        );
    }
    push(
        joints::ARTICULATION,
        w.articulation_rad,
        w.articulation_rate_rad_s,
        f64::NAN,
    );
    push(
        joints::ENGINE,
        f64::NAN,
        x.engine_speed_rad_s,
        o.engine_torque_nm,
    );
    push(
        joints::PUMP_SWASH,
        x.stroke,
        w.swash_rate_per_s,
        o.pump_torque_nm,
    );
    push(joints::HYDROSTAT, f64::NAN, o.q_pump_a_m3_s, o.dp_pa);
    push(joints::SERVICE_BRAKE, f64::NAN, f64::NAN, x.brake_torque_nm);
    js
}

fn joint(js: &JointState, name: &str) -> Option<usize> {
    js.name.iter().position(|n| n == name)
}

fn at(v: &[f64], i: usize) -> Option<f64> {
    v.get(i).copied()
}

/// What the controllers read from `/joint_states` (the setpoint comes from
/// `/cmd_vel`, the pitch from `/imu`; the IMU's age is set by the caller);
/// `None` when a joint is missing, the value arrays are not as long as the
/// names (they disagree) or a value read is not finite.
pub fn plant_reading(js: &JointState, pitch_rad: f64) -> Option<PlantReading> {
    let n = js.name.len();
    if js.position.len() != n || js.velocity.len() != n || js.effort.len() != n {
        return None;
    }
    let finite = |v: Option<f64>| v.filter(|x| x.is_finite());
    let mut motor = [0.0; 4];
    for (i, w) in joints::WHEELS.iter().enumerate() {
        motor[i] = finite(at(&js.velocity, joint(js, w)?))?;
    }
    let t_s = secs(&js.header);
    Some(PlantReading {
        t_s: finite(Some(t_s))?,
        setpoint: (),
        motor_speed_rad_s: motor,
        engine_speed_rad_s: finite(at(&js.velocity, joint(js, joints::ENGINE)?))?,
        dp_pa: finite(at(&js.effort, joint(js, joints::HYDROSTAT)?))?,
        pitch_rad,
        distance_m: f64::NAN,
        stroke: finite(at(&js.position, joint(js, joints::PUMP_SWASH)?))?,
        imu_age_s: 0.0,
        state_fresh: true,
    })
}

/// A drive command as a `JointState` (as topic_based_ros2_control uses it):
/// `pump_swash` position = stroke, `engine` velocity = engine speed,
/// `service_brake` effort = brake torque (N·m, the four wheels together);
/// the interfaces not commanded are NaN. The stamp is the answered state's,
/// exactly.
pub fn command(c: &DriveCommand) -> JointState {
    JointState {
        header: Header::new(time(c.stamp), ""),
        name: vec![
            joints::PUMP_SWASH.into(),
            joints::ENGINE.into(),
            joints::SERVICE_BRAKE.into(),
        ],
        position: vec![c.stroke, f64::NAN, f64::NAN],
        velocity: vec![f64::NAN, c.engine_speed_rad_s, f64::NAN],
        effort: vec![f64::NAN, f64::NAN, c.service_brake_nm],
    }
}

/// A drive command read back; `None` when a joint is missing or a value
/// is not finite. A command without a `service_brake` joint (a peer that
/// commands only the pump and the engine) leaves the brake released; one
/// with it must give a finite effort.
pub fn drive_command(js: &JointState) -> Option<DriveCommand> {
    let stroke = at(&js.position, joint(js, joints::PUMP_SWASH)?)?;
    let engine = at(&js.velocity, joint(js, joints::ENGINE)?)?;
    let brake = match joint(js, joints::SERVICE_BRAKE) {
        Some(i) => at(&js.effort, i)?,
        None => 0.0,
    };
    (stroke.is_finite() && engine.is_finite() && brake.is_finite()).then_some(DriveCommand {
        stamp: stamp_of(&js.header),
        stroke,
        engine_speed_rad_s: engine,
        service_brake_nm: brake,
    })
}

/// `/odom`: pose in `odom` (z = terrain elevation, orientation with the
/// grade), speed along the path and yaw rate in `base_link`.
pub fn odometry(w: &PlantSnapshot) -> Odometry {
    let x = &w.state;
    Odometry {
        header: Header::new(stamp(w.t_s), "odom"),
        child_frame_id: "base_link".into(),
        pose: PoseWithCovariance {
            pose: Pose {
                position: Point::new(x.x_m, x.y_m, w.elevation_m),
                orientation: orientation(w.pitch_rad, x.yaw_rad),
            },
            covariance: [0.0; 36],
        },
        twist: TwistWithCovariance {
            twist: Twist {
                linear: Vector3::new(x.speed_mps, 0.0, 0.0),
                angular: Vector3::new(0.0, 0.0, w.yaw_rate_rad_s),
            },
            covariance: [0.0; 36],
        },
    }
}

/// `/imu` carrying the measured grade (and the heading from `/odom`); rates
/// and accelerations are marked not provided.
pub fn imu(stamp: Time, grade_rad: f64, yaw_rad: f64, noise_std_rad: f64) -> Imu {
    let var = noise_std_rad.max(1e-4).powi(2);
    Imu {
        header: Header::new(stamp, "imu_link"),
        orientation: orientation(grade_rad, yaw_rad),
        orientation_covariance: [var, 0.0, 0.0, 0.0, var, 0.0, 0.0, 0.0, var],
        angular_velocity: Vector3::default(),
        angular_velocity_covariance: Imu::NOT_PROVIDED,
        linear_acceleration: Vector3::default(),
        linear_acceleration_covariance: Imu::NOT_PROVIDED,
    }
}

/// The terrain from `from_m` to `from_m + horizon_m` along the path, a pose
/// every `spacing_m`: x = path position, z = elevation, orientation = grade.
pub fn terrain_path(
    terrain: &Terrain,
    from_m: f64,
    horizon_m: f64,
    spacing_m: f64,
    stamp_s: f64,
) -> Path {
    let header = Header::new(stamp(stamp_s), "terrain");
    let n = (horizon_m / spacing_m).floor() as usize;
    let poses = (0..=n)
        .map(|i| {
            let s = from_m + i as f64 * spacing_m;
            PoseStamped {
                header: header.clone(),
                pose: Pose {
                    position: Point::new(s, 0.0, terrain.elevation_m(s)),
                    orientation: orientation(terrain.slope_at(s), 0.0),
                },
            }
        })
        .collect();
    Path { header, poses }
}

/// The look-ahead's map from a terrain path (x = path position, z =
/// elevation); `None` unless it has two or more increasing poses.
pub fn terrain_profile(path: &Path) -> Option<wl_control::ElevationProfile> {
    let points: Vec<(f64, f64)> = path
        .poses
        .iter()
        .map(|p| (p.pose.position.x, p.pose.position.z))
        .collect();
    wl_control::ElevationProfile::new(&points)
}

/// A labelled vector for the recording topics.
pub fn array(label: &str, data: Vec<f64>) -> Float64MultiArray {
    Float64MultiArray::vector(label, data)
}

/// A core's status as one node's `/diagnostics`.
pub fn diagnostic(node: &str, d: Diagnostic) -> DiagnosticArray {
    let values = d
        .values
        .into_iter()
        .map(|(key, value)| KeyValue { key, value })
        .collect();
    diagnostics(d.stamp_s, node, d.level.byte(), d.message, values)
}

/// One node's `/diagnostics`.
pub fn diagnostics(
    stamp_s: f64,
    node: &str,
    level: u8,
    message: impl Into<String>,
    values: Vec<KeyValue>,
) -> DiagnosticArray {
    DiagnosticArray {
        header: Header::new(stamp(stamp_s), ""),
        status: vec![DiagnosticStatus {
            level,
            name: format!("{node}: {}", node.replace('_', " ")),
            message: message.into(),
            hardware_id: "iha_wheel_loader".into(),
            values,
        }],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn non_unit_and_non_finite_quaternions_are_refused() {
        let q = orientation(0.1, 0.3);
        assert!((grade_checked(&q).expect("unit") - 0.1).abs() < 1e-12);
        let scaled = Quaternion {
            x: 2.0 * q.x,
            y: 2.0 * q.y,
            z: 2.0 * q.z,
            w: 2.0 * q.w,
        };
        assert!(grade_checked(&scaled).expect_err("norm 2").contains("unit"));
        assert!(grade_checked(&Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 0.0
        })
        .is_err());
        let nan = Quaternion { w: f64::NAN, ..q };
        assert!(grade_checked(&nan).is_err());
    }

    #[test]
    fn frames_carry_the_machine_s_namespace() {
        let f = Frames::for_namespace("/site/loader1");
        assert_eq!(f.name("odom"), "site/loader1/odom");
        assert_eq!(f.name(""), "");
        assert_eq!(Frames::for_namespace("/").name("base_link"), "base_link");
        let mut h = Header::new(stamp(1.0), "imu_link");
        Frames::for_namespace("/loader2").header(&mut h);
        assert_eq!(h.frame_id, "loader2/imu_link");
    }

    #[test]
    fn what_the_nodes_decode_is_what_the_batch_and_the_container_read() {
        // A grade and heading encoded into /odom or /imu (CDR copies the
        // doubles' bytes) and read back by the controller (grade) and
        // terrain_pitch (heading): bit for bit wl_attitude's round trips,
        // which the in-memory runs take.
        for deg in [-22.0, -10.0, -0.3, 0.0, 0.3, 6.0, 10.0, 22.0] {
            let g = f64::to_radians(deg) * 1.000_000_1;
            for yaw in [0.0, 0.3, -1.0, 3.0] {
                let q = orientation(g, yaw);
                assert_eq!(
                    grade(&q).to_bits(),
                    wl_attitude::grade_read(g, yaw).to_bits()
                );
                assert_eq!(
                    q.to_rpy().2.to_bits(),
                    wl_attitude::heading_read(g, yaw).to_bits()
                );
                let m = imu(stamp(1.0), g, yaw, 0.0);
                assert_eq!(grade_checked(&m.orientation), Ok(grade(&q)));
            }
        }
    }

    #[test]
    fn grade_survives_the_rep103_orientation() {
        for g in [-0.3, 0.0, 0.17453] {
            let q = orientation(g, 1.0);
            assert!((grade(&q) - g).abs() < 1e-12);
        }
        // Nose up is a negative rotation about y in REP 103.
        assert!(orientation(0.1, 0.0).y < 0.0);
    }

    #[test]
    fn commands_round_trip_and_reject_missing_values() {
        let d = DriveCommand {
            stamp: Stamp(1_250_000_001),
            stroke: 0.4,
            engine_speed_rad_s: 150.0,
            service_brake_nm: 2500.0,
        };
        let c = command(&d);
        assert_eq!(drive_command(&c), Some(d), "the stamp to the nanosecond");
        assert_eq!(
            c.effort.len(),
            c.name.len(),
            "every array as long as the names"
        );
        let mut no_brake = c.clone();
        no_brake.name.truncate(2);
        no_brake.position.truncate(2);
        no_brake.velocity.truncate(2);
        no_brake.effort.clear();
        assert_eq!(
            drive_command(&no_brake).map(|d| d.service_brake_nm),
            Some(0.0),
            "a peer's command without the brake joint leaves it released"
        );
        let mut bad_brake = c.clone();
        bad_brake.effort[2] = f64::NAN;
        assert_eq!(drive_command(&bad_brake), None);
        let mut bad = c.clone();
        bad.position[0] = f64::NAN;
        assert_eq!(drive_command(&bad), None);
        let mut short = c;
        short.velocity.clear();
        assert_eq!(drive_command(&short), None);
    }

    #[test]
    fn plant_reading_reads_the_joints_by_name() {
        let mut js = JointState::default();
        for (i, w) in joints::WHEELS.iter().enumerate() {
            js.name.push((*w).into());
            js.position.push(0.0);
            js.velocity.push(i as f64);
            js.effort.push(0.0);
        }
        assert_eq!(plant_reading(&js, 0.0), None, "engine missing");
        for (n, p, v, e) in [
            (joints::HYDROSTAT, f64::NAN, 0.0, 2e7),
            (joints::ENGINE, f64::NAN, 150.0, 300.0),
            (joints::PUMP_SWASH, 0.4, 0.0, 0.0),
        ] {
            js.name.push(n.into());
            js.position.push(p);
            js.velocity.push(v);
            js.effort.push(e);
        }
        let u = plant_reading(&js, 0.1).unwrap();
        assert_eq!(u.motor_speed_rad_s, [0.0, 1.0, 2.0, 3.0]);
        assert_eq!(
            (u.engine_speed_rad_s, u.dp_pa, u.pitch_rad, u.stroke),
            (150.0, 2e7, 0.1, 0.4)
        );
        assert!(u.state_fresh);
    }

    #[test]
    fn joint_states_whose_arrays_disagree_or_carry_non_finite_values_are_refused() {
        let mut good = JointState::default();
        for n in
            joints::WHEELS
                .iter()
                .chain(&[joints::ENGINE, joints::PUMP_SWASH, joints::HYDROSTAT])
        {
            good.name.push((*n).into());
            good.position.push(0.1);
            good.velocity.push(10.0);
            good.effort.push(1e6);
        }
        assert!(plant_reading(&good, 0.0).is_some());
        for cut in ["position", "velocity", "effort"] {
            let mut js = good.clone();
            match cut {
                "position" => js.position.truncate(3),
                "velocity" => js.velocity.truncate(5),
                _ => js.effort.clear(),
            }
            assert_eq!(plant_reading(&js, 0.0), None, "{cut} shorter than names");
        }
        let mut names_short = good.clone();
        names_short.name.truncate(2);
        assert_eq!(plant_reading(&names_short, 0.0), None, "names missing");
        for bad in [f64::NAN, f64::INFINITY] {
            let mut js = good.clone();
            js.velocity[0] = bad;
            assert_eq!(plant_reading(&js, 0.0), None, "wheel speed {bad}");
        }
    }

    #[test]
    fn the_terrain_path_has_elevation_and_grade() {
        let t = Terrain::new(&[("flat".into(), 10.0, 0.0), ("ramp".into(), 50.0, 0.2)]);
        let p = terrain_path(&t, 5.0, 20.0, 1.0, 3.0);
        assert_eq!(p.poses.len(), 21);
        let last = &p.poses[20].pose;
        assert_eq!(last.position.x, 25.0);
        assert!((last.position.z - 15.0 * 0.2f64.sin()).abs() < 1e-12);
        assert!((grade(&last.orientation) - 0.2).abs() < 1e-12);
        let map = terrain_profile(&p).unwrap();
        assert_eq!(map.span_m(), (5.0, 25.0));
        assert!((map.elevation_m(20.0) - t.elevation_m(20.0)).abs() < 1e-12);
        assert!(terrain_profile(&Path::default()).is_none());
    }
}
