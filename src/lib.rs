//! VehicleBody: the longitudinal vehicle body of the paper "Simple model verification of Proton
//! Perdana longitudinal dynamic using standard drive cycles" as an exact FMI 2.0 Co-Simulation FMU.
//!
//! - [`model`]: the physics (Eq. 1 to 4), exact integration; knows nothing of FMI.
//! - [`fmi2`]: the exported C API: the standard's types, a generic glue layer, and the binding of
//!   the variable table (generated from `modelDescription/modelDescription.xml`) to the model.
//! - [`loader`]: a general FMI 2.0 Co-Simulation importer, the mirror of the exporter.
//! - [`cycles`], [`demand`]: drive cycles and the paper's force-demand verification.
//! - [`verify`]: the verification end to end, with a closed loop through the FMU.
#![deny(unsafe_op_in_unsafe_fn)]

pub mod cycles;
pub mod demand;
pub mod fmi2;
pub mod linearize;
pub mod loader;
pub mod model;
pub mod package;
pub mod vehicle;
pub mod verify;
