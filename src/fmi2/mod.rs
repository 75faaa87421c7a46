//! The exported FMI 2.0 Co-Simulation C API.
pub mod types;
