pub mod core;
pub mod plot;
pub mod report;
pub mod spec;
