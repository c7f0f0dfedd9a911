//! Any bytes as a scenario file. Errors are fine; a panic or a hang is a bug.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(s) = wl_sim::Scenario::parse(text, "fuzz.yaml") {
            // Exercise what a run asks of a parsed scenario.
            let _ = s.terrain.machine_pitch(10.0, 1.0, 1.0);
            let _ = s.setpoint_mps.at(1.0);
            let _ = s.friction_at(5.0, 1.0, 1.0);
        }
    }
});
