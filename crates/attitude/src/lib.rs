//! The machine's attitude as the nodes' messages carry it: a rotation
//! quaternion in REP 103 axes (x forward, z up) with tf2's roll-pitch-yaw
//! formulas, and the grade and heading a reader gets back from one.
//!
//! Below the message types and the simulator alike, and pure (`std` only):
//! `wl_msgs::geometry_msgs::Quaternion` computes through [`Rotation`], so
//! the batch simulator and the node container, which pass the grade in
//! memory, read it through [`grade_read`] with the same bits the cruise
//! controller node decodes from `/odom` and `/imu`.
//!
//! Grade: the cores use it nose-up positive. REP 103 rotates nose-up by a
//! *negative* angle about y, so the orientation of a machine on grade θ is
//! `from_rpy(0, −θ, yaw)` ([`orientation`]) and the grade read back is
//! `−pitch()` ([`grade`]). That round trip is exact to an ulp or so, not
//! to the bit: a controller that reads the grade from a quaternion sees
//! [`grade_read`] of it, and so must every run compared with it bit for bit.
//!
//! ```
//! use wl_attitude::{grade, grade_read, orientation};
//! let g = 10f64.to_radians();
//! assert_eq!(grade_read(g, 0.3), grade(&orientation(g, 0.3)));
//! assert!((grade_read(g, 0.3) - g).abs() < 1e-15);
//! ```
#![deny(missing_docs)]

/// A rotation quaternion: vector part (x, y, z), scalar part w.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rotation {
    /// x of the vector part.
    pub x: f64,
    /// y of the vector part.
    pub y: f64,
    /// z of the vector part.
    pub z: f64,
    /// Scalar part.
    pub w: f64,
}

impl Rotation {
    /// From roll (about x), pitch (about y) and yaw (about z) in radians,
    /// applied in the ROS/tf2 convention: `q = yaw(z) * pitch(y) * roll(x)`,
    /// the same as `tf2::Quaternion::setRPY`.
    pub fn from_rpy(roll: f64, pitch: f64, yaw: f64) -> Self {
        let (sr, cr) = (roll * 0.5).sin_cos();
        let (sp, cp) = (pitch * 0.5).sin_cos();
        let (sy, cy) = (yaw * 0.5).sin_cos();
        Self {
            x: sr * cp * cy - cr * sp * sy,
            y: cr * sp * cy + sr * cp * sy,
            z: cr * cp * sy - sr * sp * cy,
            w: cr * cp * cy + sr * sp * sy,
        }
    }

    /// Roll, pitch and yaw in radians (inverse of [`Self::from_rpy`]; pitch
    /// in `[-pi/2, pi/2]`). Works on non-unit quaternions too.
    pub fn to_rpy(&self) -> (f64, f64, f64) {
        let Self { x, y, z, w } = *self;
        let roll = (2.0 * (w * x + y * z)).atan2(w * w - x * x - y * y + z * z);
        let yaw = (2.0 * (w * z + x * y)).atan2(w * w + x * x - y * y - z * z);
        (roll, self.pitch(), yaw)
    }

    /// Pitch (right-handed rotation about y) in radians, in `[-pi/2, pi/2]`.
    /// In REP 103 axes a nose-up attitude is a *negative* pitch: the loader
    /// on a climb of grade θ has pitch −θ.
    ///
    /// Divides by the squared norm, so a slightly non-unit quaternion (as
    /// from a filter) still gives the right angle, and clamps so rounding
    /// near +-90 degrees cannot produce NaN. A zero quaternion gives 0.
    pub fn pitch(&self) -> f64 {
        let Self { x, y, z, w } = *self;
        let norm2 = w * w + x * x + y * y + z * z;
        if norm2 == 0.0 {
            return 0.0;
        }
        (2.0 * (w * y - z * x) / norm2).clamp(-1.0, 1.0).asin()
    }
}

/// The orientation of a machine on grade `grade_rad` (nose-up positive)
/// heading `yaw_rad`: `from_rpy(0, −grade, yaw)` (REP 103).
pub fn orientation(grade_rad: f64, yaw_rad: f64) -> Rotation {
    Rotation::from_rpy(0.0, -grade_rad, yaw_rad)
}

/// The grade (nose-up positive) of an orientation: `−pitch()`.
pub fn grade(q: &Rotation) -> f64 {
    -q.pitch()
}

/// The grade a reader of the orientation of a machine on grade `grade_rad`
/// heading `yaw_rad` gets back, to the bit: what the cruise controller node
/// reads from `/odom` (the plant's grade and heading) or `/imu` (the
/// measured grade and the heading [`heading_read`] gives).
pub fn grade_read(grade_rad: f64, yaw_rad: f64) -> f64 {
    grade(&orientation(grade_rad, yaw_rad))
}

/// The heading a reader of the same orientation gets back, to the bit:
/// what the terrain_pitch node reads from `/odom` and publishes on `/imu`.
pub fn heading_read(grade_rad: f64, yaw_rad: f64) -> f64 {
    orientation(grade_rad, yaw_rad).to_rpy().2
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Grades of the shipped scenarios' kind and beyond, both signs.
    const GRADES_DEG: [f64; 9] = [-30.0, -22.0, -10.0, -0.3, 0.0, 0.3, 6.0, 10.0, 30.0];

    #[test]
    fn the_round_trip_is_the_grade_to_an_ulp_or_two() {
        for deg in GRADES_DEG {
            let g = deg.to_radians();
            for yaw in [0.0, 0.3, -1.0, 3.0] {
                let r = grade_read(g, yaw);
                assert!(
                    (r - g).abs() <= 4.0 * f64::EPSILON * g.abs().max(f64::MIN_POSITIVE),
                    "{deg} deg heading {yaw}: {r} for {g}"
                );
                let h = heading_read(g, yaw);
                assert!((h - yaw).abs() < 1e-14, "{deg} deg heading {yaw}: {h}");
            }
        }
        // Level ground heading north-east reads level exactly.
        assert_eq!(grade_read(0.0, 0.7), 0.0);
        assert_eq!(heading_read(0.1, 0.0), 0.0);
    }

    #[test]
    fn the_round_trip_changes_last_bits_so_readers_must_take_it() {
        // Why grade_read exists: somewhere on a ramp the quaternion's bits
        // differ from the grade's, so a run that skips the round trip is not
        // the node set's, bit for bit.
        let moved = (0..1000)
            .map(|i| (i as f64 * 1e-3).to_radians() * 10.0)
            .filter(|&g| grade_read(g, 0.0) != g)
            .count();
        assert!(moved > 0, "every grade survived the round trip exactly");
    }

    #[test]
    fn nose_up_is_a_negative_rotation_about_y() {
        let q = orientation(0.1, 0.0);
        assert!(q.y < 0.0 && q.x == 0.0 && q.z == 0.0);
        let (r, p, y) = orientation(0.1, 0.5).to_rpy();
        assert!(r.abs() < 1e-15 && (p + 0.1).abs() < 1e-15 && (y - 0.5).abs() < 1e-15);
    }
}
