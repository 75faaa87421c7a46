//! The exported FMI 2.0 Co-Simulation C API, generic over a model. It knows no vehicle: a model
//! brings its equations (a [`glue::Model`]), its XML and a short binding.
//!
//! - [`types`]: the C types of the standard headers (the `fmi2-sys` crate, shared with the
//!   importer).
//! - [`table`]: the variable table that a model's `build.rs` generates from its model
//!   description.
//! - [`glue`]: the state machine, argument checks, logging and FMU states; the [`glue::Model`]
//!   trait.
//! - [`resource`]: `fmuResourceLocation` (a `file:` URI) as a path.
//! - [`state`]: the byte format of serialized FMU states.
//! - `build` (feature `build`): for a model's `build.rs`, the table generator.
//! - [`export`]: the [`export_fmi2!`] macro that emits the 34 `extern "C"` functions.
#[cfg(feature = "build")]
pub mod build;
pub mod export;
pub mod glue;
pub mod resource;
pub mod state;
pub mod table;

#[cfg(test)]
mod tests;

pub use fmi2_sys as types;
