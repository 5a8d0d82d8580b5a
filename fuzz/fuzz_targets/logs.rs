#![no_main]
//! Fuzz target: see `rovpilot::fuzzing::logs` for the property it checks.
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| rovpilot::fuzzing::logs(data));
