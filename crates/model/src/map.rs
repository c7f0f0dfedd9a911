//! Lookup maps: the thesis's bilinear efficiency tables (Tables 1-3), its
//! Appendix B piecewise-constant band maps, and 1-D curves (engine torque).
//!
//! Maps are validated once when built, so lookups cannot fail: outside the
//! table they clamp to the edge, as the thesis's Simulink lookup tables do.

use serde::{Deserialize, Serialize};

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

fn check_axis(name: &'static str, axis: &[f64]) -> Result<(), MapError> {
    if axis.len() < 2
        || axis.iter().any(|v| !v.is_finite())
        || axis.windows(2).any(|w| w[1] <= w[0])
    {
        return Err(MapError::BadAxis(name));
    }
    Ok(())
}

/// Index `i` and weight `w` so that `x ≈ axis[i]·(1-w) + axis[i+1]·w`, clamped.
#[inline]
fn bracket(axis: &[f64], x: f64) -> (usize, f64) {
    let n = axis.len();
    if x.is_nan() || x <= axis[0] {
        return (0, 0.0);
    }
    if x >= axis[n - 1] {
        return (n - 2, 1.0);
    }
    // Tables here have 4-5 points: a linear scan beats a binary search.
    let mut i = 0;
    while x > axis[i + 1] {
        i += 1;
    }
    (i, (x - axis[i]) / (axis[i + 1] - axis[i]))
}

/// A 1-D piecewise-linear curve, clamped at its ends.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Curve {
    x: Vec<f64>,
    y: Vec<f64>,
}

impl Curve {
    /// Builds a curve; `x` strictly increasing.
    pub fn new(x: Vec<f64>, y: Vec<f64>) -> Result<Self, MapError> {
        check_axis("x", &x)?;
        if y.len() != x.len() {
            return Err(MapError::Shape {
                rows: x.len(),
                cols: 1,
            });
        }
        if y.iter().any(|v| !v.is_finite()) {
            return Err(MapError::NonFinite);
        }
        Ok(Self { x, y })
    }
    /// Interpolated value at `x`.
    #[inline]
    pub fn eval(&self, x: f64) -> f64 {
        let (i, w) = bracket(&self.x, x);
        self.y[i] * (1.0 - w) + self.y[i + 1] * w
    }
    /// Breakpoints.
    pub fn x(&self) -> &[f64] {
        &self.x
    }
    /// Values at the breakpoints.
    pub fn y(&self) -> &[f64] {
        &self.y
    }
    /// Largest value of the curve (at a breakpoint, since it is piecewise linear).
    pub fn max_y(&self) -> f64 {
        self.y.iter().copied().fold(f64::NEG_INFINITY, f64::max)
    }
}

/// A 2-D table with bilinear interpolation, clamped at the edges.
///
/// `values[i][j]` belongs to `rows[i]`, `cols[j]` (the thesis prints its
/// tables with pressure down the rows).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Table2 {
    rows: Vec<f64>,
    cols: Vec<f64>,
    values: Vec<f64>,
}

impl Table2 {
    /// Builds a table from its axes and row-major values.
    pub fn new(rows: Vec<f64>, cols: Vec<f64>, values: Vec<Vec<f64>>) -> Result<Self, MapError> {
        check_axis("rows", &rows)?;
        check_axis("cols", &cols)?;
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
        let (i, wi) = bracket(&self.rows, row_x);
        let (j, wj) = bracket(&self.cols, col_x);
        let nc = self.cols.len();
        let v00 = self.values[i * nc + j];
        let v01 = self.values[i * nc + j + 1];
        let v10 = self.values[(i + 1) * nc + j];
        let v11 = self.values[(i + 1) * nc + j + 1];
        let a = v00 * (1.0 - wj) + v01 * wj;
        let b = v10 * (1.0 - wj) + v11 * wj;
        a * (1.0 - wi) + b * wi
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

    #[test]
    fn bilinear_clamps_outside_and_on_nan() {
        let t = table1();
        assert_eq!(t.eval(0.0, -10.0), 0.90);
        assert_eq!(t.eval(1000.0, 1000.0), 0.9581);
        assert_eq!(t.eval(f64::NAN, 0.0), 0.90);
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
    fn curve_interpolates_and_clamps() {
        let c = Curve::new(vec![0.0, 1.0, 2.0], vec![10.0, 20.0, 0.0]).unwrap();
        assert_eq!(c.eval(0.5), 15.0);
        assert_eq!(c.eval(-1.0), 10.0);
        assert_eq!(c.eval(3.0), 0.0);
        assert_eq!(c.max_y(), 20.0);
    }
}
