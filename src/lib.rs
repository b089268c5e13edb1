pub mod core;
pub mod plot;
