//! The vehicle body of the paper (Eq. 1 to 4, Table 1) as pure physics: no FMI, no I/O.
//!
//! - [`model`]: parameters, inputs, state; the forces; the exact closed-form step.
//! - [`hybrid`]: the same body as a hybrid system for a host's integrator (Model Exchange): the
//!   right-hand side in a discrete mode, the event indicator and the event update.
//! - [`road_load`]: the one definition of the road load and of the measured limits (with the
//!   power cap), which the FMU binding, the demand, the driver's feedforward, the linearization
//!   and the J2951 ratings all call.
#![deny(unsafe_op_in_unsafe_fn)]

pub mod hybrid;
pub mod model;
pub mod road_load;

pub use model::*;
pub use road_load::{Limits, RoadLoad, RoadLoadCoefficients};
