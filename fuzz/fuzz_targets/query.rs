//! A query string from any bytes, read by each route's query extractor and checked
//! against a stored tire as the route checks it: never a panic, and every refusal is
//! a 4xx; a 422 names its parameter (`fuzz/checks.rs`, which the normal test suite
//! runs on the checked-in corpus).
#![no_main]

#[allow(dead_code)]
#[path = "../checks.rs"]
mod checks;

libfuzzer_sys::fuzz_target!(|data: &[u8]| checks::query(data));
