//! Analysis and figures for the wheel-loader hydrostatic drive.
//!
//! This crate turns logged or simulated runs into things an engineer reads:
//! the [`plot`] module, which writes thesis-style SVG figures (stacked
//! time-series panels, XY characteristics, Bode diagrams with stability
//! margins), and [`linear`], which linearises the drive about steady points
//! and analyses the closed loop (margins, poles, step metrics), and
//! [`thesis_plant`], which recovers the thesis's own linear plant from its
//! published closed-loop poles, and [`plant_fit`], which fits the plant's
//! sizes to the thesis's facts jointly, and [`least_squares`], which fits
//! what only runs can evaluate.
//!
//! The crate has no ROS dependency and does no I/O beyond writing the files
//! it is asked to write, so it can be used from the CLI, tests and notebooks.

#![deny(missing_docs)]

pub mod gain_check;
pub mod least_squares;
pub mod linear;
pub mod plant_fit;
pub mod plot;
pub mod thesis_plant;
