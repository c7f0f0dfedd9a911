//! Terrain along the machine's path: segments of constant slope joined into
//! an elevation profile. The machine's pitch is that of the line through the
//! ground under its two axles, so a change of grade is felt over one
//! wheelbase, not as a step. A grade transition length rounds each joint
//! into a vertical curve (the grade changes linearly along it), as a real
//! ramp's foot is: the thesis's machine takes about 2 s to go from level
//! to the full 10° (its fig. 35 pressure rise), longer than its wheelbase.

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
/// Built only by [`Terrain::new`], which derives the elevations and sines
/// from the segments.
#[derive(Debug, Clone, PartialEq)]
pub struct Terrain {
    segments: Vec<Segment>,
    /// Elevation at each segment start (one more entry: the end of the last).
    elevation_m: Vec<f64>,
    /// Sine of each segment's grade: the plant asks for the elevation twice
    /// a step, and a sine costs more than the rest of the lookup.
    sines: Vec<f64>,
    /// Length along the path over which the grade changes at each joint
    /// (centred on it); 0 is a sharp joint.
    transition_m: f64,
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
        let sines = segments.iter().map(|g| g.slope_rad.sin()).collect();
        Self {
            segments,
            elevation_m,
            sines,
            transition_m: 0.0,
        }
    }

    /// The same terrain with each change of grade spread over
    /// `transition_m` of path, centred on the joint: the grade's sine
    /// changes linearly there (a parabolic vertical curve), and beyond the
    /// curve the elevation is the sharp profile's. The caller keeps it at
    /// most the shortest segment (the scenario file is checked so).
    pub fn with_transition(mut self, transition_m: f64) -> Self {
        self.transition_m = transition_m.max(0.0);
        self
    }

    /// Segments in path order.
    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// The grade transition length.
    pub fn transition_m(&self) -> f64 {
        self.transition_m
    }

    /// Joints as (path position, sine of the grade before, after), the end
    /// of the last segment included (level ground after it).
    fn joints(&self) -> impl Iterator<Item = (f64, f64, f64)> + '_ {
        (0..=self.segments.len()).map(move |i| {
            let (before, after) = self.joint_sines(i);
            (self.joint_at(i), before, after)
        })
    }

    /// Where joint `i` is (the end of the last segment for the last joint).
    fn joint_at(&self, i: usize) -> f64 {
        self.segments
            .get(i)
            .map_or_else(|| self.length_m(), |g| g.start_m)
    }

    /// The sines of the grade before and after joint `i`.
    fn joint_sines(&self, i: usize) -> (f64, f64) {
        let before = if i == 0 { 0.0 } else { self.sines[i - 1] };
        let after = self.sines.get(i).copied().unwrap_or(0.0);
        (before, after)
    }

    /// The joints whose curve holds `s_m` (`0 < u < transition`, `u` the
    /// distance from the curve's start), with their `u`: the plant asks
    /// twice a step, so the sines are taken only for those.
    fn curves_at(&self, s_m: f64) -> impl Iterator<Item = (f64, f64, f64)> + '_ {
        let l = self.transition_m;
        (0..=self.segments.len()).filter_map(move |i| {
            let u = s_m - (self.joint_at(i) - 0.5 * l);
            (u > 0.0 && u < l).then(|| {
                let (before, after) = self.joint_sines(i);
                (u, before, after)
            })
        })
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
        let l = self.transition_m;
        let mut z = self.sharp_elevation_m(s_m);
        if l > 0.0 {
            // Inside a joint's curve: the parabola less the sharp corner.
            for (u, before, after) in self.curves_at(s_m) {
                let d = after - before;
                z += d * u * u / (2.0 * l) - d * (u - 0.5 * l).max(0.0);
            }
        }
        z
    }

    /// Elevation of the profile with sharp joints.
    fn sharp_elevation_m(&self, s_m: f64) -> f64 {
        if self.segments.is_empty() || s_m <= 0.0 {
            return 0.0;
        }
        for (i, seg) in self.segments.iter().enumerate() {
            if s_m <= seg.start_m + seg.length_m {
                return self.elevation_m[i] + (s_m - seg.start_m) * self.sines[i];
            }
        }
        self.elevation_m[self.segments.len()]
    }

    /// Grade of the ground at the point `s_m` (the segment's, or on a
    /// grade transition the curve's there).
    pub fn slope_at(&self, s_m: f64) -> f64 {
        let l = self.transition_m;
        let mut sine = self.segment_index(s_m).map_or(0.0, |i| self.sines[i]);
        if l > 0.0 {
            for (u, before, after) in self.curves_at(s_m) {
                sine = before + (after - before) * u / l;
            }
        }
        sine.clamp(-1.0, 1.0).asin()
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
                .map(|s| (s.start_m, self.elevation_m(s.start_m))),
        );
        // A grade transition as chords 0.5 m apart or less.
        let l = self.transition_m;
        if l > 0.0 {
            let k = (l / 0.5).ceil().max(2.0) as usize;
            let curves: Vec<f64> = self.joints().map(|(at, _, _)| at).collect();
            for at in curves {
                for j in 0..=k {
                    let x = at - 0.5 * l + l * j as f64 / k as f64;
                    pts.push((x, self.elevation_m(x)));
                }
            }
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        }
        pts.push((end + 0.5 * l, self.elevation_m(end + 0.5 * l)));
        pts.push((end + 1000.0, self.elevation_m(end + 0.5 * l)));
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

    /// A transition rounds the joint: the grade rises linearly over it, the
    /// elevation is continuous and meets the sharp profile beyond it, and
    /// the machine's pitch takes the transition's length (not one
    /// wheelbase) to reach the grade.
    #[test]
    fn a_grade_transition_spreads_the_change_of_grade_over_its_length() {
        let sharp = ramp();
        let t = ramp().with_transition(6.0);
        let s10 = 10f64.to_radians().sin();
        // Beyond the curves the profiles agree.
        for x in [5.0, 14.0, 20.0, 26.0, 34.0, 50.0] {
            assert!(
                (t.elevation_m(x) - sharp.elevation_m(x)).abs() < 1e-12,
                "{x}"
            );
        }
        // Continuous, and the grade's sine linear across the foot (7-13 m).
        let mut last = t.elevation_m(6.0);
        for k in 1..=80 {
            let x = 6.0 + k as f64 * 0.1;
            let z = t.elevation_m(x);
            assert!((z - last).abs() < 0.1 * s10 + 1e-9, "jump at {x}");
            last = z;
        }
        assert!((t.slope_at(10.0).sin() - 0.5 * s10).abs() < 1e-12);
        assert!((t.slope_at(8.5).sin() - 0.25 * s10).abs() < 1e-12);
        assert_eq!(t.slope_at(6.9), 0.0);
        assert!((t.slope_at(13.1) - 10f64.to_radians()).abs() < 1e-12);
        // The crest (27-33 m) too, back to level.
        assert!((t.slope_at(30.0).sin() - 0.5 * s10).abs() < 1e-12);
        // Pitch: with axles 1 m either side the sharp foot is at full grade
        // 1 m past the joint; the rounded one only 4 m past it.
        assert!((sharp.machine_pitch(11.0, 1.0, 1.0) - 10f64.to_radians()).abs() < 1e-9);
        assert!(t.machine_pitch(11.0, 1.0, 1.0) < 0.8 * 10f64.to_radians());
        assert!((t.machine_pitch(14.0, 1.0, 1.0) - 10f64.to_radians()).abs() < 1e-9);
        // The map follows the curve.
        let map = t.profile().expect("a profile");
        for x in [8.0, 10.0, 12.0, 29.0, 31.0] {
            assert!(
                (map.elevation_m(x) - t.elevation_m(x)).abs() < 2e-3,
                "map at {x}"
            );
        }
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
