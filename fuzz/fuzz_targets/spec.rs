//! A tire spec from any bytes: parsing and validation never panic, and every
//! refusal names a field (`fuzz/checks.rs`, which the normal test suite runs on the
//! checked-in corpus).
#![no_main]

#[allow(dead_code)]
#[path = "../checks.rs"]
mod checks;

libfuzzer_sys::fuzz_target!(|data: &[u8]| checks::spec(data));
