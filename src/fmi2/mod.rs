//! The exported FMI 2.0 Co-Simulation C API, generic over a model.
//!
//! - [`types`]: the C types of the standard headers (shared with the importer).
//! - [`table`]: the variable table that `build.rs` generates from the model description.
//! - [`glue`]: the state machine, argument checks, logging and FMU states; the [`glue::Model`]
//!   trait.
//! - [`state`]: the byte format of serialized FMU states.
//! - [`export`]: the `export_fmi2!` macro that emits the 34 `extern "C"` functions.
pub mod export;
pub mod glue;
pub mod state;
pub mod table;
pub mod types;
