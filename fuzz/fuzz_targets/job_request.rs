//! A job request body from any bytes, read and checked as `POST /v1/jobs` does:
//! never a panic, and a refusal is a 4xx that names its field when it is a 422
//! (`fuzz/checks.rs`, which the normal test suite runs on the checked-in corpus).
#![no_main]

#[allow(dead_code)]
#[path = "../checks.rs"]
mod checks;

libfuzzer_sys::fuzz_target!(|data: &[u8]| checks::job_request(data));
