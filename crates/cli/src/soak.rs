//! `wheel-loader soak-scenario`: writes the soak's seeded random scenario
//! (`wl_sim::soak`: setpoints, terrain and fault windows), the one the
//! soak tests run, so a soak of any length or seed can be run by hand with
//! `simulate` or `launch --lockstep` (docs/safety.md "Soak").

use anyhow::{bail, Context as _, Result};
use std::path::PathBuf;

/// Arguments of `soak-scenario`.
#[derive(clap::Args)]
pub struct Args {
    /// Seed of the schedule (the soak tests default to 7).
    #[arg(long, default_value_t = 7)]
    pub seed: u64,
    /// Simulated length, seconds.
    #[arg(long, default_value_t = 3600.0)]
    pub duration_s: f64,
    /// Scenario file to write (default: stdout).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// `wheel-loader soak-scenario`.
pub fn run(a: &Args) -> Result<()> {
    if !(a.duration_s.is_finite() && a.duration_s > 0.0) {
        bail!(
            "--duration-s must be a positive number of seconds, not {}",
            a.duration_s
        );
    }
    let text = wl_sim::soak::random_scenario(a.seed, a.duration_s);
    match &a.out {
        Some(p) => std::fs::write(p, text).with_context(|| format!("cannot write {}", p.display())),
        None => {
            print!("{text}");
            Ok(())
        }
    }
}
