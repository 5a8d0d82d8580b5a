#![no_main]
//! Fuzz target: see `rovpilot::fuzzing::model` for the property it checks.
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| rovpilot::fuzzing::model(data));
