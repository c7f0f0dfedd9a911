//! The world core the plant node steps in real time (`wl_sim::World`), with
//! the shipped machine.

use crate::util::config;
use wl_model::wheel_speed_ratios;
use wl_sim::world::articulation_for_yaw_rate;
use wl_sim::{Command, ControlTerms, Scenario, World};

#[test]
fn world_advance_to_steps_to_the_time_and_never_back() {
    let c = config();
    let mut w = World::new(Scenario::flat("w", 10.0), c.plant.plant.clone(), 1e-3);
    assert_eq!(w.advance_to(0.0105), 10);
    assert_eq!(w.advance_to(0.005), 0);
    assert!((w.time_s() - 0.010).abs() < 1e-12);
    w.set_command(
        Command {
            engine_speed_rad_s: 150.0,
            stroke: 0.3,
            service_brake_nm: 0.0,
            terms: ControlTerms::default(),
        },
        0.01,
    );
    w.advance_to(0.02);
    // One sample per 10 ms output period, each with the stamp of its command.
    let r = w.take_recorded();
    assert_eq!(r.len(), 2);
    assert!(r[0].command_stamp_s.is_nan());
    assert_eq!(r[1].command_stamp_s, 0.01);
    assert_eq!(r[1].sample.input.stroke_cmd, 0.3);
    assert!(w.take_recorded().is_empty());
}

#[test]
fn world_a_yaw_rate_turns_the_machine_the_way_asked_within_the_stop() {
    let p = config().plant.plant;
    let g = articulation_for_yaw_rate(&p, 0.2, 3.0, 0.7);
    assert!(g > 0.0 && g < 0.7, "{g}");
    let (_, per_m) = wheel_speed_ratios(&p, g);
    assert!((per_m * 3.0 - 0.2).abs() < 1e-9, "{per_m}");
    assert_eq!(articulation_for_yaw_rate(&p, -0.2, 3.0, 0.7), -g);
    assert_eq!(articulation_for_yaw_rate(&p, 50.0, 3.0, 0.7), 0.7);
    assert_eq!(articulation_for_yaw_rate(&p, 0.0, 3.0, 0.7), 0.0);
    // Backwards, the same angle turns the other way.
    assert_eq!(articulation_for_yaw_rate(&p, 0.2, -3.0, 0.7), -g);
}

#[test]
fn world_steering_by_yaw_rate_makes_the_odometry_turn() {
    let c = config();
    let mut w = World::new(Scenario::flat("w", 20.0), c.plant.plant.clone(), 1e-3)
        .with_max_articulation(c.plant.max_articulation_rad);
    w.set_command(
        Command {
            engine_speed_rad_s: 150.0,
            stroke: 0.5,
            service_brake_nm: 0.0,
            terms: ControlTerms::default(),
        },
        0.0,
    );
    w.set_operator(0.0, 0.1);
    w.advance_to(10.0);
    assert!(w.state().speed_mps > 1.0);
    assert!(w.state().yaw_rad > 0.3, "{}", w.state().yaw_rad);
    assert!(w.input().articulation_rad > 0.0);
}
