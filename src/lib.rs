pub mod cli;
pub mod core;
pub mod figures;
pub mod plot;
pub mod report;
pub mod service;
pub mod spec;
