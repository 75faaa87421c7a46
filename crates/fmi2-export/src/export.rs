//! [`export_fmi2!`](crate::export_fmi2): the 34 `extern "C"` functions of FMI 2.0
//! Co-Simulation and the 10 of Model Exchange for one [`Model`](super::glue::Model), each a thin
//! call into the generic glue ([`crate::glue`], [`crate::me`]). A Co-Simulation-only model
//! exports the Model Exchange functions too; they refuse every call (no instance of Model
//! Exchange can be created).
//!
//! Enum arguments (`fmi2Type`, `fmi2StatusKind`) are taken as `c_int`, so that an out-of-range
//! value from an importer is refused instead of being undefined behaviour; every other
//! signature is checked against the standard's function types at compile time.

/// Exports `$model` (a type implementing [`Model`](crate::glue::Model)) as the FMI 2.0
/// Co-Simulation and Model Exchange C API. Invoke once per shared library.
#[macro_export]
macro_rules! export_fmi2 {
    ($model:ty) => {
        #[allow(non_snake_case, clippy::missing_safety_doc)]
        pub mod fmi2_exports {
            use super::*;
            use std::ffi::{c_char, c_int};
            use $crate::glue::{self as g, allowed};
            use $crate::me;
            // The model's module may have these in scope already (`use super::*`).
            #[allow(unused_imports)]
            use $crate::types::*;
            type M = $model;

            // The enum-typed functions take c_int: same size and ABI as the enums.
            const _: () = assert!(std::mem::size_of::<fmi2Type>() == std::mem::size_of::<c_int>());
            const _: () =
                assert!(std::mem::size_of::<fmi2StatusKind>() == std::mem::size_of::<c_int>());

            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
                g::get_types_platform()
            }
            const _: fmi2GetTypesPlatformTYPE = fmi2GetTypesPlatform;

            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetVersion() -> *const c_char {
                g::get_version()
            }
            const _: fmi2GetVersionTYPE = fmi2GetVersion;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Instantiate(
                name: fmi2String,
                fmu_type: c_int,
                guid: fmi2String,
                resources: fmi2String,
                functions: *const fmi2CallbackFunctions,
                visible: fmi2Boolean,
                logging_on: fmi2Boolean,
            ) -> fmi2Component {
                // Passed on raw: the glue refuses anything but Co-Simulation and says which.
                unsafe {
                    g::instantiate::<M>(
                        name, fmu_type, guid, resources, functions, visible, logging_on,
                    )
                }
            }

            // Each a call of its glue function with its arguments.
            $crate::extern_calls! {
                fmi2SetDebugLogging: fmi2SetDebugLoggingTYPE (c: fmi2Component, on: fmi2Boolean, n: usize, cats: *const fmi2String) -> fmi2Status = g::set_debug_logging::<M>;
                fmi2FreeInstance: fmi2FreeInstanceTYPE (c: fmi2Component) = g::free_instance::<M>;
                fmi2SetupExperiment: fmi2SetupExperimentTYPE (c: fmi2Component, tol_defined: fmi2Boolean, tol: fmi2Real, start: fmi2Real, stop_defined: fmi2Boolean, stop: fmi2Real) -> fmi2Status = g::setup_experiment::<M>;
                fmi2EnterInitializationMode: fmi2EnterInitializationModeTYPE (c: fmi2Component) -> fmi2Status = g::enter_initialization_mode::<M>;
                fmi2ExitInitializationMode: fmi2ExitInitializationModeTYPE (c: fmi2Component) -> fmi2Status = g::exit_initialization_mode::<M>;
                fmi2Terminate: fmi2TerminateTYPE (c: fmi2Component) -> fmi2Status = g::terminate::<M>;
                fmi2Reset: fmi2ResetTYPE (c: fmi2Component) -> fmi2Status = g::reset::<M>;
                fmi2GetReal: fmi2GetRealTYPE (c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2Real) -> fmi2Status = g::get_real::<M>;
                fmi2GetInteger: fmi2GetIntegerTYPE (c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2Integer) -> fmi2Status = g::get_integer::<M>;
                fmi2GetBoolean: fmi2GetBooleanTYPE (c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2Boolean) -> fmi2Status = g::get_boolean::<M>;
                fmi2GetString: fmi2GetStringTYPE (c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2String) -> fmi2Status = g::get_string::<M>;
                fmi2SetReal: fmi2SetRealTYPE (c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2Real) -> fmi2Status = g::set_real::<M>;
                fmi2SetInteger: fmi2SetIntegerTYPE (c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2Integer) -> fmi2Status = g::set_integer::<M>;
                fmi2SetBoolean: fmi2SetBooleanTYPE (c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2Boolean) -> fmi2Status = g::set_boolean::<M>;
                fmi2SetString: fmi2SetStringTYPE (c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2String) -> fmi2Status = g::set_string::<M>;
                fmi2GetFMUstate: fmi2GetFMUstateTYPE (c: fmi2Component, s: *mut fmi2FMUstate) -> fmi2Status = g::get_fmu_state::<M>;
                fmi2SetFMUstate: fmi2SetFMUstateTYPE (c: fmi2Component, s: fmi2FMUstate) -> fmi2Status = g::set_fmu_state::<M>;
                fmi2FreeFMUstate: fmi2FreeFMUstateTYPE (c: fmi2Component, s: *mut fmi2FMUstate) -> fmi2Status = g::free_fmu_state::<M>;
                fmi2SerializedFMUstateSize: fmi2SerializedFMUstateSizeTYPE (c: fmi2Component, s: fmi2FMUstate, size: *mut usize) -> fmi2Status = g::serialized_fmu_state_size::<M>;
                fmi2SerializeFMUstate: fmi2SerializeFMUstateTYPE (c: fmi2Component, s: fmi2FMUstate, bytes: *mut fmi2Byte, size: usize) -> fmi2Status = g::serialize_fmu_state::<M>;
                fmi2DeSerializeFMUstate: fmi2DeSerializeFMUstateTYPE (c: fmi2Component, bytes: *const fmi2Byte, size: usize, s: *mut fmi2FMUstate) -> fmi2Status = g::deserialize_fmu_state::<M>;
                fmi2GetDirectionalDerivative: fmi2GetDirectionalDerivativeTYPE (c: fmi2Component, v_unknown: *const fmi2ValueReference, n_unknown: usize, v_known: *const fmi2ValueReference, n_known: usize, dv_known: *const fmi2Real, dv_unknown: *mut fmi2Real) -> fmi2Status = g::get_directional_derivative::<M>;
                fmi2DoStep: fmi2DoStepTYPE (c: fmi2Component, t: fmi2Real, h: fmi2Real, no_set_prior: fmi2Boolean) -> fmi2Status = g::do_step::<M>;

                // Model Exchange (crate::me).
                fmi2EnterEventMode: fmi2EnterEventModeTYPE (c: fmi2Component) -> fmi2Status = me::enter_event_mode::<M>;
                fmi2NewDiscreteStates: fmi2NewDiscreteStatesTYPE (c: fmi2Component, info: *mut fmi2EventInfo) -> fmi2Status = me::new_discrete_states::<M>;
                fmi2EnterContinuousTimeMode: fmi2EnterContinuousTimeModeTYPE (c: fmi2Component) -> fmi2Status = me::enter_continuous_time_mode::<M>;
                fmi2CompletedIntegratorStep: fmi2CompletedIntegratorStepTYPE (c: fmi2Component, no_set_prior: fmi2Boolean, enter_event_mode: *mut fmi2Boolean, terminate: *mut fmi2Boolean) -> fmi2Status = me::completed_integrator_step::<M>;
                fmi2SetTime: fmi2SetTimeTYPE (c: fmi2Component, t: fmi2Real) -> fmi2Status = me::set_time::<M>;
                fmi2SetContinuousStates: fmi2SetContinuousStatesTYPE (c: fmi2Component, x: *const fmi2Real, nx: usize) -> fmi2Status = me::set_continuous_states::<M>;
                fmi2GetDerivatives: fmi2GetDerivativesTYPE (c: fmi2Component, dx: *mut fmi2Real, nx: usize) -> fmi2Status = me::get_derivatives::<M>;
                fmi2GetEventIndicators: fmi2GetEventIndicatorsTYPE (c: fmi2Component, z: *mut fmi2Real, ni: usize) -> fmi2Status = me::get_event_indicators::<M>;
                fmi2GetContinuousStates: fmi2GetContinuousStatesTYPE (c: fmi2Component, x: *mut fmi2Real, nx: usize) -> fmi2Status = me::get_continuous_states::<M>;
                fmi2GetNominalsOfContinuousStates: fmi2GetNominalsOfContinuousStatesTYPE (c: fmi2Component, x_nominal: *mut fmi2Real, nx: usize) -> fmi2Status = me::get_nominals_of_continuous_states::<M>;
            }

            // Refused: what this FMU does not provide.
            $crate::extern_fns! {
                fmi2SetRealInputDerivatives: fmi2SetRealInputDerivativesTYPE (c: fmi2Component, _vr: *const fmi2ValueReference, _n: usize, _order: *const fmi2Integer, _value: *const fmi2Real) -> fmi2Status {
                    g::unsupported::<M>(c, "fmi2SetRealInputDerivatives", allowed::SET_REAL_INPUT_DERIVATIVES, "inputs are held constant over a step (canInterpolateInputs=\"false\")")
                }
                fmi2GetRealOutputDerivatives: fmi2GetRealOutputDerivativesTYPE (c: fmi2Component, _vr: *const fmi2ValueReference, _n: usize, _order: *const fmi2Integer, _value: *mut fmi2Real) -> fmi2Status {
                    g::unsupported::<M>(c, "fmi2GetRealOutputDerivatives", allowed::GET_REAL_OUTPUT_DERIVATIVES, "output derivatives are not provided (maxOutputDerivativeOrder=\"0\")")
                }
                fmi2CancelStep: fmi2CancelStepTYPE (c: fmi2Component) -> fmi2Status {
                    g::unsupported::<M>(c, "fmi2CancelStep", allowed::CANCEL_STEP, "fmi2DoStep is synchronous: there is never a step to cancel")
                }
            }

            // The statuses ([`g::get_status`]): each the answer it has, for the kinds it has one.
            $crate::status_getters! {
                fmi2GetStatus: fmi2Status = |_, _| None;
                fmi2GetRealStatus: fmi2Real =
                    |inst, k| (k == fmi2StatusKind::fmi2LastSuccessfulTime).then(|| inst.time());
                fmi2GetIntegerStatus: fmi2Integer = |_, _| None;
                // The slave never asks to end the simulation early.
                fmi2GetBooleanStatus: fmi2Boolean =
                    |_, k| (k == fmi2StatusKind::fmi2Terminated).then_some(fmi2False);
                fmi2GetStringStatus: fmi2String = |_, _| None;
            }
        }
    };
}

/// The `extern "C"` functions of [`export_fmi2!`](crate::export_fmi2) and of fmi3-export's
/// `export_fmi3!` that pass their arguments on to one glue function. Each entry
/// `name: TYPE (arguments) -> status = glue;` is a `#[no_mangle] pub unsafe extern "C" fn` of
/// the arguments that calls `glue` with them in their order, its signature checked against the
/// standard's function type `TYPE` at compile time.
#[doc(hidden)]
#[macro_export]
macro_rules! extern_calls {
    ($($name:ident: $ty:ident ($($arg:ident: $argty:ty),* $(,)?) $(-> $ret:ty)? = $glue:path;)*) => {
        $(
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn $name($($arg: $argty),*) $(-> $ret)? {
                unsafe { $glue($($arg),*) }
            }
            const _: $ty = $name;
        )*
    };
}

/// The other `extern "C"` functions of [`export_fmi2!`](crate::export_fmi2) and
/// `export_fmi3!`: each entry `name: TYPE (arguments) -> status { body }` is a
/// `#[no_mangle] pub unsafe extern "C" fn` whose body is `body` (an unsafe block), its signature
/// checked against the standard's function type `TYPE` at compile time.
#[doc(hidden)]
#[macro_export]
macro_rules! extern_fns {
    ($($name:ident: $ty:ident ($($arg:ident: $argty:ty),* $(,)?) -> $ret:ty { $($body:tt)* })*) => {
        $(
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn $name($($arg: $argty),*) -> $ret {
                unsafe { $($body)* }
            }
            const _: $ty = $name;
        )*
    };
}

/// The `fmi2Get*Status` functions of [`export_fmi2!`](crate::export_fmi2): each entry
/// `name: value type = answer;` is a `#[no_mangle] pub unsafe extern "C" fn` that answers
/// through [`crate::glue::get_status`] with `answer`. They take the `fmi2StatusKind` as `c_int`,
/// so their signatures are not those of the standard's function types.
#[doc(hidden)]
#[macro_export]
macro_rules! status_getters {
    ($($name:ident: $t:ty = $answer:expr;)*) => {
        $(
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn $name(c: fmi2Component, kind: c_int, value: *mut $t) -> fmi2Status {
                unsafe { g::get_status::<M, _>(c, stringify!($name), kind, value, $answer) }
            }
        )*
    };
}
