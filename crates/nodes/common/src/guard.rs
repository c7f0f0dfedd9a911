//! The nodes' side of the safety guards (docs/safety.md): the check of an
//! orientation message the pure cores cannot read (the stamp checks, the
//! rate limit of warnings and the fault summary are in `wl_node_core`).

use wl_msgs::geometry_msgs::Quaternion;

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
    let g = crate::convert::grade(q);
    if g.is_finite() {
        Ok(g)
    } else {
        Err("orientation gives no pitch".into())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn non_unit_and_non_finite_quaternions_are_refused() {
        let q = crate::convert::orientation(0.1, 0.3);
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
}
