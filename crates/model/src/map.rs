//! Lookup maps: the thesis's bilinear efficiency tables (Tables 1-3), its
//! Appendix B piecewise-constant band maps, and 1-D curves (engine torque).
//!
//! Maps are validated once when built (deserializing runs the same checks),
//! so lookups cannot fail: outside the table they clamp to the edge, as the
//! thesis's Simulink lookup tables do.

use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Why a map could not be built.
#[derive(Debug, Clone, PartialEq)]
pub enum MapError {
    /// An axis has fewer than two points or is not strictly increasing.
    BadAxis(&'static str),
    /// The value grid does not have rows × columns entries.
    Shape {
        /// Rows expected (first axis length).
        rows: usize,
        /// Columns expected (second axis length).
        cols: usize,
    },
    /// A value is NaN or infinite.
    NonFinite,
}

impl std::fmt::Display for MapError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            MapError::BadAxis(a) => {
                write!(
                    f,
                    "axis `{a}` needs at least two finite, strictly increasing points"
                )
            }
            MapError::Shape { rows, cols } => {
                write!(f, "values must be {rows} rows of {cols} columns")
            }
            MapError::NonFinite => write!(f, "values must be finite"),
        }
    }
}

impl std::error::Error for MapError {}

/// A strictly increasing breakpoint axis, with the reciprocal of each
/// interval kept beside it so a lookup multiplies instead of dividing.
///
/// `hint` is the interval the last scan found: the plant's inputs move
/// little in a millisecond, so the next lookup is usually in it, and two
/// comparisons replace the scan (ramp_10deg, simplified: 298 -> 280 M
/// instructions). It only ever picks the interval the scan would, so no
/// result depends on it; a relaxed atomic keeps the maps `Sync`, and a
/// hint another thread moved is a miss, not an error.
#[derive(Debug)]
struct Axis {
    points: Vec<f64>,
    inv_step: Vec<f64>,
    hint: AtomicUsize,
}

impl Clone for Axis {
    fn clone(&self) -> Self {
        Self {
            points: self.points.clone(),
            inv_step: self.inv_step.clone(),
            hint: AtomicUsize::new(0),
        }
    }
}

/// Equal breakpoints are equal axes (`inv_step` follows from them, `hint`
/// is a cache).
impl PartialEq for Axis {
    fn eq(&self, o: &Self) -> bool {
        self.points == o.points
    }
}

impl Axis {
    fn new(name: &'static str, points: Vec<f64>) -> Result<Self, MapError> {
        if points.len() < 2
            || points.iter().any(|v| !v.is_finite())
            || points.windows(2).any(|w| w[1] <= w[0])
        {
            return Err(MapError::BadAxis(name));
        }
        let inv_step = points.windows(2).map(|w| 1.0 / (w[1] - w[0])).collect();
        Ok(Self {
            points,
            inv_step,
            hint: AtomicUsize::new(0),
        })
    }

    fn len(&self) -> usize {
        self.points.len()
    }

    /// Index `i` and weight `w` so that `x ≈ points[i]·(1-w) + points[i+1]·w`,
    /// clamped: `w` is 0 below the first point and for NaN, 1 above the last.
    #[inline(always)]
    fn bracket(&self, x: f64) -> (usize, f64) {
        let p = &self.points[..];
        let last = p.len() - 1;
        // The last interval again: `p[h] <= x < p[h + 1]` is what the scan
        // below would find for it (false for NaN, which falls through).
        let h = self.hint.load(Ordering::Relaxed);
        if h < last && p[h] <= x && x < p[h + 1] {
            return (h, (x - p[h]) * self.inv_step[h]);
        }
        if x.is_nan() || x <= p[0] {
            return (0, 0.0);
        }
        if x >= p[last] {
            return (last - 1, 1.0);
        }
        // Tables here have 4-7 points: a linear scan beats a binary search
        // (and inlines; counting the points below `x` vectorised into a
        // call of 50 instructions). A point equal to `x` starts the next
        // interval (weight 0), so a lookup on a breakpoint returns its
        // value exactly. `x < p[last]`, so the scan stops at `last - 1`;
        // the bound only spares the index checks.
        let mut i = 0;
        while i + 1 < last && p[i + 1] <= x {
            i += 1;
        }
        self.hint.store(i, Ordering::Relaxed);
        (i, (x - p[i]) * self.inv_step[i])
    }
}

/// Serialized form of [`Curve`]: the breakpoints and values.
#[derive(Serialize, Deserialize)]
struct CurveData {
    x: Vec<f64>,
    y: Vec<f64>,
}

/// A 1-D piecewise-linear curve, clamped at its ends.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "CurveData", into = "CurveData")]
pub struct Curve {
    x: Axis,
    y: Vec<f64>,
    max_y: f64,
}

impl TryFrom<CurveData> for Curve {
    type Error = MapError;
    fn try_from(d: CurveData) -> Result<Self, MapError> {
        Self::new(d.x, d.y)
    }
}

impl From<Curve> for CurveData {
    fn from(c: Curve) -> Self {
        Self {
            x: c.x.points,
            y: c.y,
        }
    }
}

impl Curve {
    /// Builds a curve; `x` strictly increasing.
    pub fn new(x: Vec<f64>, y: Vec<f64>) -> Result<Self, MapError> {
        let x = Axis::new("x", x)?;
        if y.len() != x.len() {
            return Err(MapError::Shape {
                rows: x.len(),
                cols: 1,
            });
        }
        if y.iter().any(|v| !v.is_finite()) {
            return Err(MapError::NonFinite);
        }
        let max_y = y.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Ok(Self { x, y, max_y })
    }
    /// Interpolated value at `x`.
    #[inline]
    pub fn eval(&self, x: f64) -> f64 {
        let (i, w) = self.x.bracket(x);
        self.y[i] * (1.0 - w) + self.y[i + 1] * w
    }
    /// Breakpoints.
    pub fn x(&self) -> &[f64] {
        &self.x.points
    }
    /// Values at the breakpoints.
    pub fn y(&self) -> &[f64] {
        &self.y
    }
    /// Largest value of the curve (at a breakpoint, since it is piecewise linear).
    pub fn max_y(&self) -> f64 {
        self.max_y
    }
}

/// Serialized form of [`Table2`]: both axes and the row-major values.
#[derive(Serialize, Deserialize)]
struct Table2Data {
    rows: Vec<f64>,
    cols: Vec<f64>,
    values: Vec<f64>,
}

/// A 2-D table with bilinear interpolation, clamped at the edges.
///
/// `values[i][j]` belongs to `rows[i]`, `cols[j]` (the thesis prints its
/// tables with pressure down the rows).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "Table2Data", into = "Table2Data")]
pub struct Table2 {
    rows: Axis,
    cols: Axis,
    values: Vec<f64>,
}

impl TryFrom<Table2Data> for Table2 {
    type Error = MapError;
    fn try_from(d: Table2Data) -> Result<Self, MapError> {
        let nc = d.cols.len().max(1);
        let rows = d.values.chunks(nc).map(<[f64]>::to_vec).collect();
        Self::new(d.rows, d.cols, rows)
    }
}

impl From<Table2> for Table2Data {
    fn from(t: Table2) -> Self {
        Self {
            rows: t.rows.points,
            cols: t.cols.points,
            values: t.values,
        }
    }
}

impl Table2 {
    /// Builds a table from its axes and row-major values.
    pub fn new(rows: Vec<f64>, cols: Vec<f64>, values: Vec<Vec<f64>>) -> Result<Self, MapError> {
        let rows = Axis::new("rows", rows)?;
        let cols = Axis::new("cols", cols)?;
        if values.len() != rows.len() || values.iter().any(|r| r.len() != cols.len()) {
            return Err(MapError::Shape {
                rows: rows.len(),
                cols: cols.len(),
            });
        }
        let values: Vec<f64> = values.into_iter().flatten().collect();
        if values.iter().any(|v| !v.is_finite()) {
            return Err(MapError::NonFinite);
        }
        Ok(Self { rows, cols, values })
    }
    /// Bilinear value at (`row_x`, `col_x`).
    #[inline]
    pub fn eval(&self, row_x: f64, col_x: f64) -> f64 {
        // The arithmetic of `TableRow::eval`, in one piece: a lookup at
        // one point pays for no row handle (the plant's maps, the fuel map).
        let (i, wi) = self.rows.bracket(row_x);
        let (j, wj) = self.cols.bracket(col_x);
        let nc = self.cols.len();
        let (l, u) = (
            &self.values[i * nc + j..i * nc + j + 2],
            &self.values[(i + 1) * nc + j..(i + 1) * nc + j + 2],
        );
        let a = l[0] * (1.0 - wj) + l[1] * wj;
        let b = u[0] * (1.0 - wj) + u[1] * wj;
        a * (1.0 - wi) + b * wi
    }

    /// The table at `row_x`, to be read at many columns: an inverse over
    /// the column input at one row input finds the row interval once.
    /// `t.row(r).eval(c)` is `t.eval(r, c)`, bit for bit.
    #[inline]
    pub fn row(&self, row_x: f64) -> TableRow<'_> {
        let (i, wi) = self.rows.bracket(row_x);
        let nc = self.cols.len();
        let (lower, upper) = self.values[i * nc..(i + 2) * nc].split_at(nc);
        TableRow {
            cols: &self.cols,
            lower,
            upper,
            wi,
        }
    }
    /// Smallest and largest entry.
    pub fn value_range(&self) -> (f64, f64) {
        self.values
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
                (lo.min(v), hi.max(v))
            })
    }
}

/// A [`Table2`] at one row input ([`Table2::row`]): the two rows around
/// it and its weight between them.
#[derive(Debug, Clone, Copy)]
pub struct TableRow<'a> {
    cols: &'a Axis,
    lower: &'a [f64],
    upper: &'a [f64],
    wi: f64,
}

impl TableRow<'_> {
    /// Bilinear value at `col_x` (the same arithmetic as [`Table2::eval`]).
    #[inline(always)]
    pub fn eval(&self, col_x: f64) -> f64 {
        let (j, wj) = self.cols.bracket(col_x);
        let (l, u) = (&self.lower[j..j + 2], &self.upper[j..j + 2]);
        let a = l[0] * (1.0 - wj) + l[1] * wj;
        let b = u[0] * (1.0 - wj) + u[1] * wj;
        a * (1.0 - self.wi) + b * self.wi
    }

    /// The column breakpoints. Between two of them, and beyond the ends
    /// where it clamps, the row is linear in the column input: a caller
    /// can invert a function of it piece by piece instead of bisecting
    /// (the controller's steady-state stroke). [`Self::eval`] on a
    /// breakpoint returns its value exactly.
    #[inline]
    pub fn cols(&self) -> &[f64] {
        &self.cols.points
    }

    /// The row's value at column breakpoint `k` of [`Self::cols`]: what
    /// [`Self::eval`] gives there, without finding the interval again (a
    /// piecewise inverse reads every breakpoint).
    #[inline]
    pub fn at_col(&self, k: usize) -> f64 {
        self.lower[k] * (1.0 - self.wi) + self.upper[k] * self.wi
    }
}

/// A piecewise-constant map over bands of two inputs (thesis Appendix B).
///
/// Band `k` of an input covers `(edges[k], edges[k+1]]`, the first band also
/// includes its lower edge; an input outside every band gives `outside`,
/// exactly as the thesis's Simulink "if" blocks do.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BandMap {
    in1_edges: Vec<f64>,
    in2_edges: Vec<f64>,
    values: Vec<f64>,
    outside: f64,
}

impl BandMap {
    /// `in1_edges` has one more entry than there are rows of `values`, and
    /// `in2_edges` one more than columns. An upper edge may be `+inf`.
    pub fn new(
        in1_edges: Vec<f64>,
        in2_edges: Vec<f64>,
        values: Vec<Vec<f64>>,
        outside: f64,
    ) -> Result<Self, MapError> {
        for (name, e) in [("in1_edges", &in1_edges), ("in2_edges", &in2_edges)] {
            if e.len() < 2 || e.iter().any(|v| v.is_nan()) || e.windows(2).any(|w| w[1] <= w[0]) {
                return Err(MapError::BadAxis(name));
            }
        }
        let (r, c) = (in1_edges.len() - 1, in2_edges.len() - 1);
        if values.len() != r || values.iter().any(|row| row.len() != c) {
            return Err(MapError::Shape { rows: r, cols: c });
        }
        let values: Vec<f64> = values.into_iter().flatten().collect();
        if values.iter().any(|v| !v.is_finite()) || !outside.is_finite() {
            return Err(MapError::NonFinite);
        }
        Ok(Self {
            in1_edges,
            in2_edges,
            values,
            outside,
        })
    }

    fn band(edges: &[f64], x: f64) -> Option<usize> {
        if x.is_nan() || x < edges[0] {
            return None;
        }
        (0..edges.len() - 1).find(|&k| x <= edges[k + 1])
    }

    /// The band value at (`in1`, `in2`), or `outside`.
    #[inline]
    pub fn eval(&self, in1: f64, in2: f64) -> f64 {
        match (
            Self::band(&self.in1_edges, in1),
            Self::band(&self.in2_edges, in2),
        ) {
            (Some(i), Some(j)) => self.values[i * (self.in2_edges.len() - 1) + j],
            _ => self.outside,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table1() -> Table2 {
        // Thesis Table 1 (motor volumetric efficiency), rows = bar, cols = rpm.
        Table2::new(
            vec![20.0, 100.0, 200.0, 300.0, 400.0],
            vec![0.0, 25.0, 50.0, 100.0],
            vec![
                vec![0.90, 0.9700, 0.9874, 0.9800],
                vec![0.85, 0.9489, 0.9744, 0.9872],
                vec![0.81, 0.9148, 0.9574, 0.9787],
                vec![0.77, 0.8723, 0.9361, 0.9680],
                vec![0.75, 0.8297, 0.9148, 0.9581],
            ],
        )
        .unwrap()
    }

    #[test]
    fn bilinear_hits_grid_points_and_midpoints() {
        let t = table1();
        assert_eq!(t.eval(200.0, 50.0), 0.9574);
        // Midway between 100 and 200 bar at 25 rpm: (0.9489 + 0.9148)/2 = 0.93185
        assert!((t.eval(150.0, 25.0) - 0.93185).abs() < 1e-12);
        // Centre of the cell (100..200 bar, 25..50 rpm):
        // (0.9489 + 0.9744 + 0.9148 + 0.9574)/4 = 0.948875
        assert!((t.eval(150.0, 37.5) - 0.948_875).abs() < 1e-12);
    }

    /// The lookup as first written: a scan for the interval, nothing kept.
    fn scan_as_first_written(p: &[f64], x: f64) -> (usize, f64) {
        if x.is_nan() || x <= p[0] {
            return (0, 0.0);
        }
        let last = p.len() - 1;
        if x >= p[last] {
            return (last - 1, 1.0);
        }
        let mut i = 0;
        while x >= p[i + 1] {
            i += 1;
        }
        (i, (x - p[i]) * (1.0 / (p[i + 1] - p[i])))
    }

    /// The interval kept from the last lookup never changes a result: a
    /// walk that creeps, turns back, jumps, lands on breakpoints and leaves
    /// the axis finds at every step what a scan from the start finds.
    #[test]
    fn a_lookup_after_any_other_finds_what_a_fresh_scan_finds() {
        let points = vec![20.0, 100.0, 200.0, 300.0, 400.0];
        let axis = Axis::new("rows", points.clone()).unwrap();
        let scan = |x: f64| scan_as_first_written(&points, x);
        let mut seed = 0x2545_f491_4f6c_dd1d_u64;
        let mut x = 150.0;
        let mut inputs = Vec::new();
        for k in 0..4000 {
            seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
            let u = (seed >> 11) as f64 / (1u64 << 53) as f64;
            x = match k % 50 {
                0 => -50.0 + 500.0 * u,                // a jump, off the axis too
                1 => points[(seed >> 7) as usize % 5], // a breakpoint
                2 => f64::NAN,
                3 => f64::INFINITY,
                4 => f64::NEG_INFINITY,
                _ if x.is_finite() => x + (u - 0.5) * 8.0, // creeping, both ways
                _ => 250.0,
            };
            inputs.push(x);
        }
        for &x in &inputs {
            let (i, w) = axis.bracket(x);
            let (si, sw) = scan(x);
            assert_eq!((i, w.to_bits()), (si, sw.to_bits()), "at {x}");
        }
    }

    #[test]
    fn bilinear_clamps_outside_and_on_nan() {
        let t = table1();
        assert_eq!(t.eval(0.0, -10.0), 0.90);
        assert_eq!(t.eval(1000.0, 1000.0), 0.9581);
        assert_eq!(t.eval(f64::NAN, 0.0), 0.90);
    }

    /// The lookups the inverse and the plant make through one row
    /// ([`Table2::row`]) equal the plain bilinear lookup bit for bit, on
    /// breakpoints, between them, outside the table and for NaN; and the
    /// interval found equals the one the first-written scan finds.
    #[test]
    fn a_row_reads_bit_for_bit_as_the_table() {
        let t = table1();
        let probe = |k: i32, lo: f64, hi: f64| lo + (hi - lo) * f64::from(k) / 97.0;
        let mut inputs: Vec<f64> = (-10..=107).map(|k| probe(k, 20.0, 400.0)).collect();
        inputs.extend([20.0, 100.0, 200.0, 300.0, 400.0, f64::NAN, f64::INFINITY]);
        let mut cols: Vec<f64> = (-10..=107).map(|k| probe(k, 0.0, 100.0)).collect();
        cols.extend([0.0, 25.0, 50.0, 100.0, f64::NAN, f64::NEG_INFINITY]);
        for &r in &inputs {
            let row = t.row(r);
            for &c in &cols {
                let plain = {
                    let scan = scan_as_first_written;
                    let (i, wi) = scan(&[20.0, 100.0, 200.0, 300.0, 400.0], r);
                    let (j, wj) = scan(&[0.0, 25.0, 50.0, 100.0], c);
                    let v = |a: usize, b: usize| t.values[a * 4 + b];
                    let a = v(i, j) * (1.0 - wj) + v(i, j + 1) * wj;
                    let b = v(i + 1, j) * (1.0 - wj) + v(i + 1, j + 1) * wj;
                    (i, j, a * (1.0 - wi) + b * wi)
                };
                let (i, _) = t.rows.bracket(r);
                let (j, _) = t.cols.bracket(c);
                assert_eq!((i, j), (plain.0, plain.1), "interval at ({r}, {c})");
                assert_eq!(row.eval(c).to_bits(), t.eval(r, c).to_bits(), "({r}, {c})");
                assert_eq!(row.cols(), &[0.0, 25.0, 50.0, 100.0]);
                for (k, &x) in row.cols().iter().enumerate() {
                    assert_eq!(row.at_col(k), row.eval(x), "({r}, col {k})");
                }
                assert_eq!(t.eval(r, c).to_bits(), plain.2.to_bits(), "({r}, {c})");
            }
        }
    }

    #[test]
    fn table_rejects_bad_shapes() {
        assert_eq!(
            Table2::new(vec![1.0, 2.0], vec![1.0, 2.0], vec![vec![1.0, 2.0]]),
            Err(MapError::Shape { rows: 2, cols: 2 })
        );
        assert_eq!(
            Table2::new(vec![2.0, 1.0], vec![1.0, 2.0], vec![vec![1.0; 2]; 2]),
            Err(MapError::BadAxis("rows"))
        );
        assert_eq!(
            Table2::new(vec![1.0, 2.0], vec![1.0, 2.0], vec![vec![1.0, f64::NAN]; 2]),
            Err(MapError::NonFinite)
        );
    }

    #[test]
    fn band_map_follows_appendix_b_edges() {
        // Appendix B hydro-mechanical map, first row and the outside value.
        let m = BandMap::new(
            vec![-5.0, 25.0, 50.0, 100.0],
            vec![0.0, 100.0, 200.0, 300.0, f64::INFINITY],
            vec![
                vec![0.66, 0.70, 0.74, 0.76],
                vec![0.845, 0.8675, 0.885, 0.895],
                vec![0.8712, 0.8989, 0.9161, 0.9184],
            ],
            0.66,
        )
        .unwrap();
        assert_eq!(m.eval(-5.0, 0.0), 0.66); // lower edge included in the first band
        assert_eq!(m.eval(25.0, 100.0), 0.66); // (.., 25] and [0, 100]
        assert_eq!(m.eval(25.1, 100.1), 0.8675);
        assert_eq!(m.eval(80.0, 1000.0), 0.9184); // open top band
        assert_eq!(m.eval(120.0, 50.0), 0.66); // outside every speed band
        assert_eq!(m.eval(-6.0, 50.0), 0.66);
    }

    #[test]
    fn breakpoints_give_their_values_exactly() {
        let t = table1();
        let rows = [20.0, 100.0, 200.0, 300.0, 400.0];
        let cols = [0.0, 25.0, 50.0, 100.0];
        let v = [
            [0.90, 0.9700, 0.9874, 0.9800],
            [0.85, 0.9489, 0.9744, 0.9872],
            [0.81, 0.9148, 0.9574, 0.9787],
            [0.77, 0.8723, 0.9361, 0.9680],
            [0.75, 0.8297, 0.9148, 0.9581],
        ];
        for (i, &r) in rows.iter().enumerate() {
            for (j, &c) in cols.iter().enumerate() {
                assert_eq!(t.eval(r, c), v[i][j], "at ({r}, {c})");
            }
        }
        let c = Curve::new(vec![0.0, 0.3, 0.7, 1.1], vec![1.0, 2.0, 5.0, 3.0]).unwrap();
        for (x, y) in [(0.0, 1.0), (0.3, 2.0), (0.7, 5.0), (1.1, 3.0)] {
            assert_eq!(c.eval(x), y);
        }
    }

    /// Deserializes `T` from named arrays, as a config file would hold them.
    fn from_arrays<T: Deserialize<'static>>(
        fields: &[(&'static str, &[f64])],
    ) -> Result<T, serde::de::value::Error> {
        use serde::de::value::{MapDeserializer, SeqDeserializer};
        let fields = fields
            .iter()
            .map(|&(k, v)| (k, SeqDeserializer::new(v.iter().copied())));
        T::deserialize(MapDeserializer::new(fields))
    }

    #[test]
    fn deserializing_checks_like_new() {
        let t: Table2 = from_arrays(&[
            ("rows", &[1.0, 2.0]),
            ("cols", &[1.0, 2.0]),
            ("values", &[1.0, 2.0, 3.0, 4.0]),
        ])
        .unwrap();
        assert_eq!(t.eval(1.5, 1.5), 2.5);
        let short: Result<Table2, _> = from_arrays(&[
            ("rows", &[1.0, 2.0]),
            ("cols", &[1.0, 2.0]),
            ("values", &[1.0, 2.0, 3.0]),
        ]);
        assert!(short.is_err());
        let unsorted: Result<Curve, _> = from_arrays(&[("x", &[2.0, 1.0]), ("y", &[1.0, 2.0])]);
        assert!(unsorted.is_err());
        let c: Curve = from_arrays(&[("x", &[0.0, 1.0]), ("y", &[3.0, 7.0])]).unwrap();
        assert_eq!((c.eval(0.25), c.max_y()), (4.0, 7.0));
    }

    #[test]
    fn curve_interpolates_and_clamps() {
        let c = Curve::new(vec![0.0, 1.0, 2.0], vec![10.0, 20.0, 0.0]).unwrap();
        assert_eq!(c.eval(0.5), 15.0);
        assert_eq!(c.eval(-1.0), 10.0);
        assert_eq!(c.eval(3.0), 0.0);
        assert_eq!(c.max_y(), 20.0);
    }
}
