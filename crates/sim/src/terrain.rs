//! Terrain along the machine's path: segments of constant slope joined into
//! an elevation profile. The machine's pitch is that of the line through the
//! ground under its two axles, so a change of grade is felt over one
//! wheelbase, not as a step.

use serde::{Deserialize, Serialize};

/// One stretch of constant grade.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Segment {
    /// Name shown in the summary and plots (e.g. "ramp").
    pub name: String,
    /// Start, measured along the path from the machine's start position.
    pub start_m: f64,
    /// Length along the path.
    pub length_m: f64,
    /// Grade, uphill positive.
    pub slope_rad: f64,
}

/// The terrain: contiguous segments from 0 m, flat beyond the last one.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Terrain {
    /// Segments in path order.
    pub segments: Vec<Segment>,
    /// Elevation at each segment start (one more entry: the end of the last).
    elevation_m: Vec<f64>,
}

impl Terrain {
    /// Builds the profile from (name, length, slope) in path order.
    pub fn new(parts: &[(String, f64, f64)]) -> Self {
        let mut segments = Vec::with_capacity(parts.len());
        let mut elevation_m = vec![0.0];
        let (mut s, mut z) = (0.0, 0.0);
        for (name, length_m, slope_rad) in parts {
            segments.push(Segment {
                name: name.clone(),
                start_m: s,
                length_m: *length_m,
                slope_rad: *slope_rad,
            });
            s += length_m;
            // Lengths are measured along the path, so the rise is L·sin θ.
            z += length_m * slope_rad.sin();
            elevation_m.push(z);
        }
        Self {
            segments,
            elevation_m,
        }
    }

    /// Flat ground everywhere.
    pub fn flat() -> Self {
        Self::new(&[])
    }

    /// Total length of the described terrain.
    pub fn length_m(&self) -> f64 {
        self.segments.last().map_or(0.0, |s| s.start_m + s.length_m)
    }

    /// Elevation at path position `s_m` (flat before 0 and after the end).
    pub fn elevation_m(&self, s_m: f64) -> f64 {
        if self.segments.is_empty() || s_m <= 0.0 {
            return 0.0;
        }
        for (i, seg) in self.segments.iter().enumerate() {
            if s_m <= seg.start_m + seg.length_m {
                return self.elevation_m[i] + (s_m - seg.start_m) * seg.slope_rad.sin();
            }
        }
        self.elevation_m[self.segments.len()]
    }

    /// Grade of the segment under the point `s_m`.
    pub fn slope_at(&self, s_m: f64) -> f64 {
        self.segment_index(s_m)
            .map_or(0.0, |i| self.segments[i].slope_rad)
    }

    /// Which segment holds the point `s_m`.
    pub fn segment_index(&self, s_m: f64) -> Option<usize> {
        self.segments
            .iter()
            .position(|seg| s_m >= seg.start_m && s_m < seg.start_m + seg.length_m)
    }

    /// The terrain as the look-ahead's elevation profile: its vertices,
    /// level ground 1 km before and after.
    pub fn profile(&self) -> Option<wl_control::ElevationProfile> {
        let end = self.length_m();
        let mut pts = vec![(-1000.0, 0.0)];
        pts.extend(
            self.segments
                .iter()
                .zip(&self.elevation_m)
                .map(|(s, &z)| (s.start_m, z)),
        );
        pts.push((end, self.elevation_m(end)));
        pts.push((end + 1000.0, self.elevation_m(end)));
        pts.dedup_by(|a, b| a.0 <= b.0);
        wl_control::ElevationProfile::new(&pts)
    }

    /// Pitch of a machine whose reference point is at `s_m`, with axles
    /// `ahead_m` in front and `behind_m` behind it.
    pub fn machine_pitch(&self, s_m: f64, ahead_m: f64, behind_m: f64) -> f64 {
        let (zf, zr) = (
            self.elevation_m(s_m + ahead_m),
            self.elevation_m(s_m - behind_m),
        );
        let span = ahead_m + behind_m;
        let rise = zf - zr;
        // Chord over the wheelbase; the path length equals the chord on a straight grade.
        (rise / span).clamp(-1.0, 1.0).asin()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp() -> Terrain {
        Terrain::new(&[
            ("flat".into(), 10.0, 0.0),
            ("ramp".into(), 20.0, 10f64.to_radians()),
            ("top".into(), 10.0, 0.0),
        ])
    }

    #[test]
    fn elevation_rises_by_length_times_sine() {
        let t = ramp();
        assert_eq!(t.elevation_m(5.0), 0.0);
        // 20 m at 10°: 20·sin 10° = 3.4730 m
        assert!((t.elevation_m(30.0) - 3.472_963_6).abs() < 1e-6);
        assert!((t.elevation_m(100.0) - 3.472_963_6).abs() < 1e-6);
        assert_eq!(t.length_m(), 40.0);
    }

    #[test]
    fn pitch_is_the_slope_inside_a_segment_and_blends_at_joints() {
        let t = ramp();
        assert!((t.machine_pitch(20.0, 1.0, 1.0) - 10f64.to_radians()).abs() < 1e-12);
        assert_eq!(t.machine_pitch(3.0, 1.0, 1.0), 0.0);
        // At the foot, one axle on the flat and one on the ramp: about half the grade.
        let half = t.machine_pitch(10.0, 1.0, 1.0);
        assert!(half > 0.04 && half < 0.1, "{half}");
        assert_eq!(t.segment_index(15.0), Some(1));
        assert_eq!(t.segment_index(45.0), None);
    }
}
