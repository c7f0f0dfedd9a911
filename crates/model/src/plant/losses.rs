//! The units' efficiencies (maps or lumped leakage) and the torques they give.

use super::vehicle::Vehicle;
use crate::params::{MapSource, PlantParams, VolumetricLoss};

pub(super) struct Efficiencies {
    pub(super) pump_volumetric: f64,
    pub(super) motor_volumetric: [f64; 4],
    pub(super) motor_hydromechanical: [f64; 4],
}

pub(super) fn efficiencies<V: Vehicle>(
    p: &PlantParams,
    stroke: f64,
    dp_abs: f64,
    wheel: &[f64; 4],
) -> Efficiencies {
    let lumped = p.circuit.volumetric_loss == VolumetricLoss::LumpedLeakage;
    let bands = p.circuit.map_source == MapSource::AppendixB;
    let s = stroke.abs();
    let pump_volumetric = if lumped {
        1.0
    } else if bands {
        p.pump.volumetric_efficiency_bands.eval(s, dp_abs)
    } else {
        p.pump.volumetric_efficiency.eval(dp_abs, s)
    };
    let mut mv = [1.0; 4];
    let mut mh = [1.0; 4];
    let m = &p.motor;
    if V::DISTINCT_WHEELS == 1 {
        let n = wheel[0].abs();
        if !lumped {
            mv[0] = m.volumetric_efficiency.eval(dp_abs, n);
        }
        mh[0] = if bands {
            m.hydromechanical_efficiency_bands.eval(n, dp_abs)
        } else {
            m.hydromechanical_efficiency.eval(dp_abs, n)
        };
    } else {
        // One pressure for every motor: each table's row is found once.
        let volumetric = m.volumetric_efficiency.row(dp_abs);
        let hydromechanical = m.hydromechanical_efficiency.row(dp_abs);
        for i in 0..V::DISTINCT_WHEELS {
            let n = wheel[i].abs();
            if !lumped {
                mv[i] = volumetric.eval(n);
            }
            mh[i] = if bands {
                m.hydromechanical_efficiency_bands.eval(n, dp_abs)
            } else {
                hydromechanical.eval(n)
            };
        }
    }
    // The simplified model turns all four wheels alike: copy the one lookup.
    for i in V::DISTINCT_WHEELS..4 {
        mv[i] = mv[0];
        mh[i] = mh[0];
    }
    Efficiencies {
        pump_volumetric,
        motor_volumetric: mv,
        motor_hydromechanical: mh,
    }
}

/// Torque on a shaft whose displacement is `d` under `dp`: the efficiency
/// reduces torque when the shaft is driven by oil and raises it when the
/// shaft drives the oil.
#[inline]
pub(super) fn unit_torque(d: f64, dp: f64, eta: f64, motoring: bool) -> f64 {
    if motoring {
        d * dp * eta
    } else {
        d * dp / eta
    }
}
