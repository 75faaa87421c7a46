//! A general FMI 2.0 importer, the mirror of the exporter: Co-Simulation, and Model Exchange
//! ([`Fmu::instantiate_model_exchange`]) for an FMU whose two interfaces share one binary; and
//! FMI 3.0 Co-Simulation ([`Fmu3`], module [`fmi3`]) on the same layers, which the run
//! ([`run::run_fmu`]) drives for either version.
//!
//! ```no_run
//! use fmi2_loader::{Fmu, StepOutcome};
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let fmu = Fmu::open("model.fmu")?;
//! let mut inst = fmu.instantiate("inst", false)?;
//! inst.setup_experiment(None, 0.0, Some(1.0))?;
//! inst.enter_initialization_mode()?;
//! inst.exit_initialization_mode()?;
//! assert_eq!(inst.do_step(0.0, 0.1, true)?, StepOutcome::Completed);
//! let _h = inst.get_real_by_name("h")?;
//! inst.terminate()?;
//! # Ok(()) }
//! ```
//!
//! - [`fmu`]: open the archive, parse the model description, load the binary ([`Fmu`]).
//! - the typed `modelDescription.xml` is `fmi2-schema`'s, re-exported here.
//! - [`instance`]: the safe API of one instance ([`Instance`], [`FmuState`]).
//! - [`logger`]: the callbacks given to the FMU; how the variadic logger works and its limits.
//! - [`functions`]: the 34 entry points, resolved at load; which are required and which may be
//!   missing (they then give [`Error::NotProvided`] when called); the 10 Model Exchange ones
//!   ([`Fmi2MeFunctions`]), all required when the model description has `<ModelExchange>`.
//! - [`fmi3`]: FMI 3.0 Co-Simulation ([`Fmu3`], [`Instance3`]): the same extraction, library
//!   loading, log sink and errors; FMI 3.0's model description read into the FMI 2.0 model.
//! - [`run`]: an fmusim-like simulation run ([`run::run_fmu`]) of an FMI 2.0 or 3.0 FMU.
//! - [`assignment`]: `NAME=VALUE`, the one `--set` parser, with "did you mean".
//!
//! The C types are those of `fmi2-sys`, shared with the exporter.

pub mod assignment;
pub mod error;
pub mod fmi3;
pub mod fmu;
pub mod functions;
pub mod instance;
mod library;
pub mod logger;
pub mod run;

pub use assignment::{Assignment, SetError};
pub use error::{Error, FmiError, LoadError};
pub use fmi2_schema::{
    Causality, Initial, ModelDescription, ModelDescriptionError, ScalarVariable, Value,
    Variability, VariableKind, VariableType,
};
pub use fmi3::{Fmu3, Instance3, Step3};
pub use fmu::Fmu;
pub use functions::{Fmi2Functions, Fmi2MeFunctions};
pub use instance::{EventInfo, FmuState, Instance, StepEvent, StepOutcome};
pub use logger::{CallbackEnvironment, LogMessage};
