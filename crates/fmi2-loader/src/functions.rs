//! The 34 FMI 2.0 Co-Simulation functions of a loaded shared library, resolved once at load
//! time to the function-pointer types of [`crate::fmi2::types`].

use std::path::Path;

use fmi2_sys::*;

use super::error::LoadError;

macro_rules! fmi2_functions {
    ($($name:ident: $ty:ty,)*) => {
        /// The resolved entry points, one field per FMI function, named as in C.
        ///
        /// The pointers are valid only while the library they came from is loaded: use them
        /// through [`Fmu::functions`](super::Fmu::functions) or
        /// [`Instance::with_raw`](super::Instance::with_raw), which tie them to a live
        /// library. Calling any of them is `unsafe`: the caller must satisfy the FMI 2.0
        /// contract (valid component, array lengths, state machine) or accept whatever the
        /// FMU does with invalid arguments.
        #[allow(non_snake_case)]
        #[derive(Clone, Copy, Debug)]
        pub struct Fmi2Functions {
            $(pub $name: $ty,)*
        }

        impl Fmi2Functions {
            /// The C names in field order (the order of [`FUNCTION_NAMES`]).
            pub const NAMES: &'static [&'static str] = &[$(stringify!($name),)*];

            /// Resolves every function; all missing names are reported together.
            ///
            /// # Safety
            /// The library's symbols of these names must have the FMI 2.0 signatures (the
            /// types of [`crate::fmi2::types`]): this cannot be checked at run time.
            #[allow(non_snake_case)]
            pub(crate) unsafe fn resolve(
                lib: &libloading::Library,
                path: &Path,
            ) -> Result<Fmi2Functions, LoadError> {
                let mut missing = Vec::new();
                $(
                    // SAFETY: the symbol's type is the FMI declaration (caller's contract).
                    let $name: Option<$ty> =
                        match unsafe { lib.get::<$ty>(concat!(stringify!($name), "\0").as_bytes()) } {
                            Ok(sym) => Some(*sym),
                            Err(_) => {
                                missing.push(stringify!($name));
                                None
                            }
                        };
                )*
                if !missing.is_empty() {
                    return Err(LoadError::MissingSymbols { path: path.to_owned(), symbols: missing });
                }
                Ok(Fmi2Functions { $($name: $name.expect("checked above"),)* })
            }
        }
    };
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
    fmi2GetFMUstate: fmi2GetFMUstateTYPE,
    fmi2SetFMUstate: fmi2SetFMUstateTYPE,
    fmi2FreeFMUstate: fmi2FreeFMUstateTYPE,
    fmi2SerializedFMUstateSize: fmi2SerializedFMUstateSizeTYPE,
    fmi2SerializeFMUstate: fmi2SerializeFMUstateTYPE,
    fmi2DeSerializeFMUstate: fmi2DeSerializeFMUstateTYPE,
    fmi2GetDirectionalDerivative: fmi2GetDirectionalDerivativeTYPE,
    fmi2SetRealInputDerivatives: fmi2SetRealInputDerivativesTYPE,
    fmi2GetRealOutputDerivatives: fmi2GetRealOutputDerivativesTYPE,
    fmi2DoStep: fmi2DoStepTYPE,
    fmi2CancelStep: fmi2CancelStepTYPE,
    fmi2GetStatus: fmi2GetStatusTYPE,
    fmi2GetRealStatus: fmi2GetRealStatusTYPE,
    fmi2GetIntegerStatus: fmi2GetIntegerStatusTYPE,
    fmi2GetBooleanStatus: fmi2GetBooleanStatusTYPE,
    fmi2GetStringStatus: fmi2GetStringStatusTYPE,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_are_the_standard_functions_in_order() {
        assert_eq!(Fmi2Functions::NAMES, &FUNCTION_NAMES[..]);
    }
}
