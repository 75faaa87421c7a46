//! The 34 FMI 2.0 Co-Simulation functions of a loaded shared library, resolved once at load
//! time to the function-pointer types of `fmi2-sys`.
//!
//! # What is required
//! The loader is as liberal as FMI Library: a function is **required** at load only if every
//! Co-Simulation FMU needs it (instantiate, set up, step, get and set values, ...) or if a
//! capability flag of `<CoSimulation>` says the FMU has it (`canGetAndSetFMUstate="true"` requires
//! `fmi2GetFMUstate`, `fmi2SetFMUstate` and `fmi2FreeFMUstate`; see [`Fmi2Functions::requirement`]).
//! A missing required function refuses the FMU at load ([`LoadError::MissingSymbols`]), naming
//! the function and the flag. Any other function may be missing (FMI Library's `BouncingBall2`
//! exports none of the state functions): the safe API then answers
//! [`Error::NotProvided`](crate::Error::NotProvided) when it is called, and the raw table holds
//! a placeholder that returns `fmi2Error` and touches no argument.
//!
//! # Model Exchange
//! With `<ModelExchange>` the 10 Model Exchange functions ([`Fmi2MeFunctions`]) are required
//! too, and its capability flags require the same functions as Co-Simulation's (one binary
//! serves both). An FMU with Model Exchange only need not export `fmi2DoStep`, nor any function
//! that only a Co-Simulation flag requires.

use std::path::Path;

use fmi2_schema::{CoSimulation, ModelExchange};
use fmi2_sys::*;

use super::error::LoadError;

macro_rules! fmi2_functions {
    ($($name:ident: $ty:ty $(= $flag:literal ($($arg:ty),*))? $([cs_only ($($carg:ty),*)])?,)*) => {
        /// The resolved entry points, one field per FMI function, named as in C.
        ///
        /// The pointers are valid only while the library they came from is loaded: use them
        /// through [`Fmu::functions`](super::Fmu::functions) or
        /// [`Instance::with_raw`](super::Instance::with_raw), which tie them to a live
        /// library. Calling any of them is `unsafe`: the caller must satisfy the FMI 2.0
        /// contract (valid component, array lengths, state machine) or accept whatever the
        /// FMU does with invalid arguments. A function the FMU does not export (and need not:
        /// see the [module documentation](self)) is a placeholder that returns `fmi2Error`;
        /// [`Fmu::provides`](super::Fmu::provides) tells which.
        #[allow(non_snake_case)]
        #[derive(Clone, Copy, Debug)]
        pub struct Fmi2Functions {
            $(pub $name: $ty,)*
        }

        impl Fmi2Functions {
            /// The C names in field order (the order of [`FUNCTION_NAMES`]).
            pub const NAMES: &'static [&'static str] = &[$(stringify!($name),)*];

            /// The capability flag of `<CoSimulation>` that makes `function` required, `None`
            /// for the functions every FMU must export, `Some("")` for those that no flag
            /// requires (the status functions).
            pub fn requirement(function: &str) -> Option<&'static str> {
                match function {
                    $($(stringify!($name) => Some($flag),)?)*
                    _ => None,
                }
            }

            /// Resolves the functions; all missing required ones are reported together. Also
            /// returns the names of the optional functions the library does not export.
            ///
            /// # Safety
            /// The library's symbols of these names must have the FMI 2.0 signatures (the
            /// types of `fmi2-sys`): this cannot be checked at run time.
            #[allow(non_snake_case)]
            pub(crate) unsafe fn resolve(
                lib: &libloading::Library,
                path: &Path,
                declared: &Declared<'_>,
            ) -> Result<(Fmi2Functions, Vec<&'static str>), LoadError> {
                let mut missing = Vec::new();
                let mut absent = Vec::new();
                $(
                    // SAFETY: the symbol's type is the FMI declaration (caller's contract).
                    let $name: Option<$ty> =
                        match unsafe { lib.get::<$ty>(concat!(stringify!($name), "\0").as_bytes()) } {
                            Ok(sym) => Some(*sym),
                            Err(_) => {
                                let name = stringify!($name);
                                match Fmi2Functions::requirement(name) {
                                    Some(flag) if !declared.capability(flag) => absent.push(name),
                                    None if declared.cs.is_none() && CO_SIMULATION_ONLY.contains(&name) => {
                                        absent.push(name)
                                    }
                                    flag => missing.push((name, flag)),
                                }
                                None
                            }
                        };
                )*
                if !missing.is_empty() {
                    return Err(LoadError::MissingSymbols {
                        path: path.to_owned(),
                        symbols: missing.iter().map(|m| m.0).collect(),
                        flags: missing.iter().map(|m| m.1).collect(),
                    });
                }
                let functions = Fmi2Functions {
                    $($name: fmi2_functions!(@field $name $(, $($arg),*)? $(, $($carg),*)?),)*
                };
                Ok((functions, absent))
            }
        }
    };
    // A required function: resolved, or the load failed above.
    (@field $name:ident) => {
        $name.expect("a missing required function fails the load")
    };
    // An optional function, or one only Co-Simulation requires (`[cs_only (...)]`): resolved,
    // or a placeholder of its exact type (the coercion to the field's type checks the signature
    // written here against fmi2-sys).
    (@field $name:ident, $($arg:ty),*) => {
        $name.unwrap_or({
            unsafe extern "C" fn absent($(_: $arg),*) -> fmi2Status {
                fmi2Status::fmi2Error
            }
            absent
        })
    };
}

/// The functions every Co-Simulation FMU must export that a Model Exchange-only FMU need not
/// (the others of Co-Simulation have a capability flag, false without `<CoSimulation>`).
const CO_SIMULATION_ONLY: &[&str] = &["fmi2DoStep"];

/// What the model description declares, for what the loader requires of the library: the
/// interfaces, and their capability flags (one binary serves both, so a flag of either
/// requires its functions).
pub(crate) struct Declared<'a> {
    pub(crate) cs: Option<&'a CoSimulation>,
    pub(crate) me: Option<&'a ModelExchange>,
}

impl Declared<'_> {
    fn capability(&self, flag: &str) -> bool {
        self.cs.is_some_and(|cs| capability(cs, flag))
            || self.me.is_some_and(|me| match flag {
                "canGetAndSetFMUstate" => me.can_get_and_set_fmu_state,
                "canSerializeFMUstate" => me.can_serialize_fmu_state,
                "providesDirectionalDerivative" => me.provides_directional_derivative,
                _ => false,
            })
    }
}

impl Fmi2Functions {
    /// The functions whose capability flag `cs` leaves false: the standard forbids calling them
    /// at all (an FMU returns fmi2Error for them in every state). The status functions, which no
    /// flag requires, are not among them.
    pub fn not_declared(cs: &CoSimulation) -> Vec<&'static str> {
        Fmi2Functions::NAMES
            .iter()
            .copied()
            .filter(|name| {
                matches!(Fmi2Functions::requirement(name),
                    Some(flag) if !flag.is_empty() && !capability(cs, flag))
            })
            .collect()
    }
}

/// Whether the capability `flag` of [`Fmi2Functions::requirement`] is declared.
fn capability(cs: &CoSimulation, flag: &str) -> bool {
    match flag {
        "canGetAndSetFMUstate" => cs.can_get_and_set_fmu_state,
        "canSerializeFMUstate" => cs.can_serialize_fmu_state,
        "providesDirectionalDerivative" => cs.provides_directional_derivative,
        "canInterpolateInputs" => cs.can_interpolate_inputs,
        "maxOutputDerivativeOrder" => cs.max_output_derivative_order > 0,
        "canRunAsynchronuously" => cs.can_run_asynchronuously,
        _ => false,
    }
}

fmi2_functions! {
    fmi2GetTypesPlatform: fmi2GetTypesPlatformTYPE,
    fmi2GetVersion: fmi2GetVersionTYPE,
    fmi2SetDebugLogging: fmi2SetDebugLoggingTYPE,
    fmi2Instantiate: fmi2InstantiateTYPE,
    fmi2FreeInstance: fmi2FreeInstanceTYPE,
    fmi2SetupExperiment: fmi2SetupExperimentTYPE,
    fmi2EnterInitializationMode: fmi2EnterInitializationModeTYPE,
    fmi2ExitInitializationMode: fmi2ExitInitializationModeTYPE,
    fmi2Terminate: fmi2TerminateTYPE,
    fmi2Reset: fmi2ResetTYPE,
    fmi2GetReal: fmi2GetRealTYPE,
    fmi2GetInteger: fmi2GetIntegerTYPE,
    fmi2GetBoolean: fmi2GetBooleanTYPE,
    fmi2GetString: fmi2GetStringTYPE,
    fmi2SetReal: fmi2SetRealTYPE,
    fmi2SetInteger: fmi2SetIntegerTYPE,
    fmi2SetBoolean: fmi2SetBooleanTYPE,
    fmi2SetString: fmi2SetStringTYPE,
    fmi2GetFMUstate: fmi2GetFMUstateTYPE = "canGetAndSetFMUstate" (fmi2Component, *mut fmi2FMUstate),
    fmi2SetFMUstate: fmi2SetFMUstateTYPE = "canGetAndSetFMUstate" (fmi2Component, fmi2FMUstate),
    fmi2FreeFMUstate: fmi2FreeFMUstateTYPE = "canGetAndSetFMUstate" (fmi2Component, *mut fmi2FMUstate),
    fmi2SerializedFMUstateSize: fmi2SerializedFMUstateSizeTYPE =
        "canSerializeFMUstate" (fmi2Component, fmi2FMUstate, *mut usize),
    fmi2SerializeFMUstate: fmi2SerializeFMUstateTYPE =
        "canSerializeFMUstate" (fmi2Component, fmi2FMUstate, *mut fmi2Byte, usize),
    fmi2DeSerializeFMUstate: fmi2DeSerializeFMUstateTYPE =
        "canSerializeFMUstate" (fmi2Component, *const fmi2Byte, usize, *mut fmi2FMUstate),
    fmi2GetDirectionalDerivative: fmi2GetDirectionalDerivativeTYPE =
        "providesDirectionalDerivative" (
            fmi2Component,
            *const fmi2ValueReference,
            usize,
            *const fmi2ValueReference,
            usize,
            *const fmi2Real,
            *mut fmi2Real
        ),
    fmi2SetRealInputDerivatives: fmi2SetRealInputDerivativesTYPE =
        "canInterpolateInputs" (
            fmi2Component,
            *const fmi2ValueReference,
            usize,
            *const fmi2Integer,
            *const fmi2Real
        ),
    fmi2GetRealOutputDerivatives: fmi2GetRealOutputDerivativesTYPE =
        "maxOutputDerivativeOrder" (
            fmi2Component,
            *const fmi2ValueReference,
            usize,
            *const fmi2Integer,
            *mut fmi2Real
        ),
    fmi2DoStep: fmi2DoStepTYPE [cs_only (fmi2Component, fmi2Real, fmi2Real, fmi2Boolean)],
    fmi2CancelStep: fmi2CancelStepTYPE = "canRunAsynchronuously" (fmi2Component),
    fmi2GetStatus: fmi2GetStatusTYPE = "" (fmi2Component, fmi2StatusKind, *mut fmi2Status),
    fmi2GetRealStatus: fmi2GetRealStatusTYPE = "" (fmi2Component, fmi2StatusKind, *mut fmi2Real),
    fmi2GetIntegerStatus: fmi2GetIntegerStatusTYPE =
        "" (fmi2Component, fmi2StatusKind, *mut fmi2Integer),
    fmi2GetBooleanStatus: fmi2GetBooleanStatusTYPE =
        "" (fmi2Component, fmi2StatusKind, *mut fmi2Boolean),
    fmi2GetStringStatus: fmi2GetStringStatusTYPE =
        "" (fmi2Component, fmi2StatusKind, *mut fmi2String),
}

/// Declares a table of functions that are all required: a struct with one field per function
/// (named as in C) and its `resolve`, which returns all of them or, naming every missing one,
/// the error that `missing` makes of the library's path and the missing names.
macro_rules! required_functions {
    (
        $(#[$attr:meta])*
        $vis:vis struct $table:ident, missing: $missing:expr,
        { $($name:ident: $ty:ty,)* }
    ) => {
        $(#[$attr])*
        #[allow(non_snake_case)]
        $vis struct $table {
            $($vis $name: $ty,)*
        }

        impl $table {
            /// All of them, or the error naming every missing one.
            ///
            /// # Safety
            /// The library's symbols of these names must have the signatures of the fields'
            /// types: this cannot be checked at run time.
            #[allow(non_snake_case)]
            pub(crate) unsafe fn resolve(
                lib: &::libloading::Library,
                path: &::std::path::Path,
            ) -> Result<$table, $crate::error::LoadError> {
                let mut missing = Vec::new();
                $(
                    // SAFETY: the symbol's type is the FMI declaration (caller's contract).
                    let $name = unsafe { lib.get::<$ty>(concat!(stringify!($name), "\0").as_bytes()) }
                        .map(|sym| *sym)
                        .map_err(|_| missing.push(stringify!($name)))
                        .ok();
                )*
                match ($($name,)*) {
                    ($(Some($name),)*) => Ok($table { $($name,)* }),
                    _ => Err(($missing)(path.to_owned(), missing)),
                }
            }
        }
    };
}
pub(crate) use required_functions;

required_functions! {
    /// The 10 Model Exchange functions of FMI 2.0 (beyond the common ones), resolved at load when
    /// the model description has `<ModelExchange>`: the mirror of [`Fmi2Functions`] for the other
    /// interface. All 10 are required then (FMI Library refuses an ME FMU that lacks one of them),
    /// so a missing one refuses the FMU at load, named in [`LoadError::MissingSymbols`] (each as
    /// required by `<ModelExchange>`).
    #[derive(Clone, Copy, Debug)]
    pub struct Fmi2MeFunctions,
    missing: |path, symbols: Vec<&'static str>| LoadError::MissingSymbols {
        path,
        flags: vec![Some(MODEL_EXCHANGE_FLAG); symbols.len()],
        symbols,
    },
    {
        fmi2EnterEventMode: fmi2EnterEventModeTYPE,
        fmi2NewDiscreteStates: fmi2NewDiscreteStatesTYPE,
        fmi2EnterContinuousTimeMode: fmi2EnterContinuousTimeModeTYPE,
        fmi2CompletedIntegratorStep: fmi2CompletedIntegratorStepTYPE,
        fmi2SetTime: fmi2SetTimeTYPE,
        fmi2SetContinuousStates: fmi2SetContinuousStatesTYPE,
        fmi2GetDerivatives: fmi2GetDerivativesTYPE,
        fmi2GetEventIndicators: fmi2GetEventIndicatorsTYPE,
        fmi2GetContinuousStates: fmi2GetContinuousStatesTYPE,
        fmi2GetNominalsOfContinuousStates: fmi2GetNominalsOfContinuousStatesTYPE,
    }
}

impl Fmi2MeFunctions {
    /// The C names in field order (that of [`ME_FUNCTION_NAMES`]).
    pub const NAMES: &'static [&'static str] = &ME_FUNCTION_NAMES;
}

/// What [`LoadError::MissingSymbols`] names as the requirement of a Model Exchange function.
pub(crate) const MODEL_EXCHANGE_FLAG: &str = "<ModelExchange>";

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_are_the_standard_functions_in_order() {
        assert_eq!(Fmi2Functions::NAMES, &FUNCTION_NAMES[..]);
    }

    #[test]
    fn model_exchange_fields_are_the_standard_functions() {
        assert_eq!(Fmi2MeFunctions::NAMES, &ME_FUNCTION_NAMES[..]);
        assert_eq!(
            std::mem::size_of::<Fmi2MeFunctions>(),
            ME_FUNCTION_NAMES.len() * std::mem::size_of::<fmi2SetTimeTYPE>()
        );
    }

    #[test]
    fn requirements() {
        assert_eq!(Fmi2Functions::requirement("fmi2DoStep"), None);
        assert_eq!(
            Fmi2Functions::requirement("fmi2FreeFMUstate"),
            Some("canGetAndSetFMUstate")
        );
        assert_eq!(Fmi2Functions::requirement("fmi2GetRealStatus"), Some(""));
        let all = CoSimulation {
            can_get_and_set_fmu_state: true,
            can_serialize_fmu_state: true,
            provides_directional_derivative: true,
            can_interpolate_inputs: true,
            max_output_derivative_order: 1,
            can_run_asynchronuously: true,
            ..CoSimulation::default()
        };
        for name in Fmi2Functions::NAMES {
            match Fmi2Functions::requirement(name) {
                Some("") => assert!(!capability(&all, ""), "{name}"),
                Some(flag) => {
                    assert!(capability(&all, flag), "{name}: {flag}");
                    assert!(!capability(&CoSimulation::default(), flag), "{name}");
                }
                None => {}
            }
        }
    }
}
