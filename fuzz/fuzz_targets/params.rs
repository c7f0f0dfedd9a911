//! Any bytes as a parameter file: parse, then build every node's parameters.
//! Errors are fine; a panic or a hang is a bug.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(file) = wl_params::ParamFile::parse(text, "fuzz.yaml") {
            let _ = wl_params::MachineConfig::from_file(&file);
            let _ = file.for_node("/plant_sim");
        }
        let _ = wl_params::parse_value(text);
    }
});
