//! The exported FMI 3.0 Co-Simulation and Model Exchange C API, generic over the same model
//! trait as the FMI 2.0 glue ([`fmi2_export::model::Model`]). It knows no vehicle, and it copies
//! nothing of the FMI 2 glue: an FMI 3 instance is an FMI 2 instance underneath ([`glue`]), so
//! the variable table, the input policy, the checks, the FMU states and their serialization, the
//! resources, the model's step and its Model Exchange equations are [`fmi2_export`]'s, in both
//! versions.
//!
//! - [`types`]: the C types of the FMI 3.0 headers (the `fmi3-sys` crate).
//! - [`glue`]: the FMI 3 state machines (Co-Simulation, Model Exchange) and calls, translated to
//!   the FMI 2 glue.
//! - [`error`]: why the FMI 3 layer refused a call.
//! - [`export`]: the [`export_fmi3!`] macro that emits all the `extern "C"` functions of
//!   `fmi3Functions.h`.
//! - `model_description` (feature `xml`): the FMI 3.0 `modelDescription.xml` written from the
//!   FMI 2.0 one, so the variables have one source of truth.
pub mod error;
pub mod export;
pub mod glue;
#[cfg(feature = "xml")]
pub mod model_description;

pub use error::Error;

/// The name of the independent variable, which FMI 3.0 requires (exactly one) and FMI 2.0 does
/// not: the FMI 3 model description declares it, the FMI 3 glue answers fmi3GetFloat64 for it
/// with the current time.
pub const TIME_NAME: &str = "time";

/// The value reference of [`TIME_NAME`]: one more than the largest of the model's variables
/// (`vrs`), so it is free in FMI 3's single value-reference space. The model description
/// writer and the glue both derive it so, from the same variables.
pub fn time_value_reference(vrs: impl IntoIterator<Item = u32>) -> u32 {
    vrs.into_iter().max().map_or(0, |m| m + 1)
}

/// The name of the `k`-th event indicator (0-based; the name counts from 1). FMI 3.0 lists
/// event indicators as variables in `<ModelStructure>`, FMI 2.0 only counts them
/// (`numberOfEventIndicators`): the FMI 3 model description declares one local Float64 for
/// each, and the FMI 3 glue answers fmi3GetFloat64 for it with fmi3GetEventIndicators' value.
pub fn event_indicator_name(k: usize) -> String {
    format!("eventIndicator{}", k + 1)
}

/// The value reference of the `k`-th event indicator: the ones after `time`
/// ([`time_value_reference`]), so they are free as well.
pub fn event_indicator_value_reference(time_vr: u32, k: usize) -> u32 {
    time_vr + 1 + k as u32
}

pub use fmi3_sys as types;

// For export_fmi3!: the macros that write its functions, shared with FMI 2.
#[doc(hidden)]
pub use fmi2_export::{extern_calls, extern_fns};
