//! The exported FMI 2.0 Co-Simulation and Model Exchange C API, generic over a model. It knows no vehicle: a model
//! brings its equations (a [`model::Model`]), its XML and a short binding.
//!
//! - [`types`]: the C types of the standard headers (the `fmi2-sys` crate, shared with the
//!   importer).
//! - [`table`]: the variable table that a model's `build.rs` generates from its model
//!   description.
//! - [`model`]: the [`model::Model`] trait a model implements, its [`model::Values`].
//! - [`glue`]: the state machine, argument checks, logging, the input policy and FMU states.
//! - [`me`]: the Model Exchange functions and their state machine, over the same instance.
//! - [`resource`]: `fmuResourceLocation` (a `file:` URI) as a path.
//! - [`state`]: a component's state ([`state::Phase`], time, values) and its serialized bytes.
//! - `build` (feature `build`): for a model's `build.rs`, the generator of its Rust interface
//!   from the XML: the table, the slot and value-reference constants, the typed views (`vars`).
//! - [`error`]: why a call was refused ([`Error`]), by kind.
//! - [`export`]: the [`export_fmi2!`] macro that emits the 34 Co-Simulation and 10 Model Exchange `extern "C"` functions.
#[cfg(feature = "build")]
pub mod build;
pub mod error;
pub mod export;
pub mod glue;
pub mod me;
pub mod model;
pub mod resource;
pub mod state;
pub mod table;

#[cfg(test)]
mod tests;

pub use error::Error;
pub use fmi2_sys as types;
