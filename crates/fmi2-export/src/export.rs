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
            pub unsafe extern "C" fn fmi2SetDebugLogging(
                c: fmi2Component,
                on: fmi2Boolean,
                n: usize,
                cats: *const fmi2String,
            ) -> fmi2Status {
                unsafe { g::set_debug_logging::<M>(c, on, n, cats) }
            }
            const _: fmi2SetDebugLoggingTYPE = fmi2SetDebugLogging;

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

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
                unsafe { g::free_instance::<M>(c) }
            }
            const _: fmi2FreeInstanceTYPE = fmi2FreeInstance;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetupExperiment(
                c: fmi2Component,
                tol_defined: fmi2Boolean,
                tol: fmi2Real,
                start: fmi2Real,
                stop_defined: fmi2Boolean,
                stop: fmi2Real,
            ) -> fmi2Status {
                unsafe { g::setup_experiment::<M>(c, tol_defined, tol, start, stop_defined, stop) }
            }
            const _: fmi2SetupExperimentTYPE = fmi2SetupExperiment;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
                unsafe { g::enter_initialization_mode::<M>(c) }
            }
            const _: fmi2EnterInitializationModeTYPE = fmi2EnterInitializationMode;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
                unsafe { g::exit_initialization_mode::<M>(c) }
            }
            const _: fmi2ExitInitializationModeTYPE = fmi2ExitInitializationMode;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
                unsafe { g::terminate::<M>(c) }
            }
            const _: fmi2TerminateTYPE = fmi2Terminate;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
                unsafe { g::reset::<M>(c) }
            }
            const _: fmi2ResetTYPE = fmi2Reset;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetReal(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2Real,
            ) -> fmi2Status {
                unsafe { g::get_real::<M>(c, vr, n, v) }
            }
            const _: fmi2GetRealTYPE = fmi2GetReal;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetInteger(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2Integer,
            ) -> fmi2Status {
                unsafe { g::get_integer::<M>(c, vr, n, v) }
            }
            const _: fmi2GetIntegerTYPE = fmi2GetInteger;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetBoolean(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2Boolean,
            ) -> fmi2Status {
                unsafe { g::get_boolean::<M>(c, vr, n, v) }
            }
            const _: fmi2GetBooleanTYPE = fmi2GetBoolean;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetString(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2String,
            ) -> fmi2Status {
                unsafe { g::get_string::<M>(c, vr, n, v) }
            }
            const _: fmi2GetStringTYPE = fmi2GetString;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetReal(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2Real,
            ) -> fmi2Status {
                unsafe { g::set_real::<M>(c, vr, n, v) }
            }
            const _: fmi2SetRealTYPE = fmi2SetReal;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetInteger(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2Integer,
            ) -> fmi2Status {
                unsafe { g::set_integer::<M>(c, vr, n, v) }
            }
            const _: fmi2SetIntegerTYPE = fmi2SetInteger;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetBoolean(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2Boolean,
            ) -> fmi2Status {
                unsafe { g::set_boolean::<M>(c, vr, n, v) }
            }
            const _: fmi2SetBooleanTYPE = fmi2SetBoolean;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetString(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2String,
            ) -> fmi2Status {
                unsafe { g::set_string::<M>(c, vr, n, v) }
            }
            const _: fmi2SetStringTYPE = fmi2SetString;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetFMUstate(
                c: fmi2Component,
                s: *mut fmi2FMUstate,
            ) -> fmi2Status {
                unsafe { g::get_fmu_state::<M>(c, s) }
            }
            const _: fmi2GetFMUstateTYPE = fmi2GetFMUstate;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetFMUstate(
                c: fmi2Component,
                s: fmi2FMUstate,
            ) -> fmi2Status {
                unsafe { g::set_fmu_state::<M>(c, s) }
            }
            const _: fmi2SetFMUstateTYPE = fmi2SetFMUstate;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2FreeFMUstate(
                c: fmi2Component,
                s: *mut fmi2FMUstate,
            ) -> fmi2Status {
                unsafe { g::free_fmu_state::<M>(c, s) }
            }
            const _: fmi2FreeFMUstateTYPE = fmi2FreeFMUstate;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
                c: fmi2Component,
                s: fmi2FMUstate,
                size: *mut usize,
            ) -> fmi2Status {
                unsafe { g::serialized_fmu_state_size::<M>(c, s, size) }
            }
            const _: fmi2SerializedFMUstateSizeTYPE = fmi2SerializedFMUstateSize;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SerializeFMUstate(
                c: fmi2Component,
                s: fmi2FMUstate,
                bytes: *mut fmi2Byte,
                size: usize,
            ) -> fmi2Status {
                unsafe { g::serialize_fmu_state::<M>(c, s, bytes, size) }
            }
            const _: fmi2SerializeFMUstateTYPE = fmi2SerializeFMUstate;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
                c: fmi2Component,
                bytes: *const fmi2Byte,
                size: usize,
                s: *mut fmi2FMUstate,
            ) -> fmi2Status {
                unsafe { g::deserialize_fmu_state::<M>(c, bytes, size, s) }
            }
            const _: fmi2DeSerializeFMUstateTYPE = fmi2DeSerializeFMUstate;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
                c: fmi2Component,
                v_unknown: *const fmi2ValueReference,
                n_unknown: usize,
                v_known: *const fmi2ValueReference,
                n_known: usize,
                dv_known: *const fmi2Real,
                dv_unknown: *mut fmi2Real,
            ) -> fmi2Status {
                unsafe {
                    g::get_directional_derivative::<M>(
                        c, v_unknown, n_unknown, v_known, n_known, dv_known, dv_unknown,
                    )
                }
            }
            const _: fmi2GetDirectionalDerivativeTYPE = fmi2GetDirectionalDerivative;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
                c: fmi2Component,
                _vr: *const fmi2ValueReference,
                _n: usize,
                _order: *const fmi2Integer,
                _value: *const fmi2Real,
            ) -> fmi2Status {
                unsafe {
                    g::unsupported::<M>(
                        c,
                        "fmi2SetRealInputDerivatives",
                        allowed::SET_REAL_INPUT_DERIVATIVES,
                        "inputs are held constant over a step (canInterpolateInputs=\"false\")",
                    )
                }
            }
            const _: fmi2SetRealInputDerivativesTYPE = fmi2SetRealInputDerivatives;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
                c: fmi2Component,
                _vr: *const fmi2ValueReference,
                _n: usize,
                _order: *const fmi2Integer,
                _value: *mut fmi2Real,
            ) -> fmi2Status {
                unsafe {
                    g::unsupported::<M>(
                        c,
                        "fmi2GetRealOutputDerivatives",
                        allowed::GET_REAL_OUTPUT_DERIVATIVES,
                        "output derivatives are not provided (maxOutputDerivativeOrder=\"0\")",
                    )
                }
            }
            const _: fmi2GetRealOutputDerivativesTYPE = fmi2GetRealOutputDerivatives;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2DoStep(
                c: fmi2Component,
                t: fmi2Real,
                h: fmi2Real,
                no_set_prior: fmi2Boolean,
            ) -> fmi2Status {
                unsafe { g::do_step::<M>(c, t, h, no_set_prior) }
            }
            const _: fmi2DoStepTYPE = fmi2DoStep;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
                unsafe {
                    g::unsupported::<M>(
                        c,
                        "fmi2CancelStep",
                        allowed::CANCEL_STEP,
                        "fmi2DoStep is synchronous: there is never a step to cancel",
                    )
                }
            }
            const _: fmi2CancelStepTYPE = fmi2CancelStep;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetStatus(
                c: fmi2Component,
                kind: c_int,
                value: *mut fmi2Status,
            ) -> fmi2Status {
                unsafe { g::get_status::<M, _>(c, "fmi2GetStatus", kind, value, |_, _| None) }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetRealStatus(
                c: fmi2Component,
                kind: c_int,
                value: *mut fmi2Real,
            ) -> fmi2Status {
                unsafe {
                    g::get_status::<M, _>(c, "fmi2GetRealStatus", kind, value, |inst, k| {
                        (k == fmi2StatusKind::fmi2LastSuccessfulTime).then(|| inst.time())
                    })
                }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetIntegerStatus(
                c: fmi2Component,
                kind: c_int,
                value: *mut fmi2Integer,
            ) -> fmi2Status {
                unsafe {
                    g::get_status::<M, _>(c, "fmi2GetIntegerStatus", kind, value, |_, _| None)
                }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetBooleanStatus(
                c: fmi2Component,
                kind: c_int,
                value: *mut fmi2Boolean,
            ) -> fmi2Status {
                unsafe {
                    g::get_status::<M, _>(c, "fmi2GetBooleanStatus", kind, value, |_, k| {
                        // The slave never asks to end the simulation early.
                        (k == fmi2StatusKind::fmi2Terminated).then_some(fmi2False)
                    })
                }
            }

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetStringStatus(
                c: fmi2Component,
                kind: c_int,
                value: *mut fmi2String,
            ) -> fmi2Status {
                unsafe { g::get_status::<M, _>(c, "fmi2GetStringStatus", kind, value, |_, _| None) }
            }

            // Model Exchange (crate::me).
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2EnterEventMode(c: fmi2Component) -> fmi2Status {
                unsafe { $crate::me::enter_event_mode::<M>(c) }
            }
            const _: fmi2EnterEventModeTYPE = fmi2EnterEventMode;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2NewDiscreteStates(
                c: fmi2Component,
                info: *mut fmi2EventInfo,
            ) -> fmi2Status {
                unsafe { $crate::me::new_discrete_states::<M>(c, info) }
            }
            const _: fmi2NewDiscreteStatesTYPE = fmi2NewDiscreteStates;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2EnterContinuousTimeMode(c: fmi2Component) -> fmi2Status {
                unsafe { $crate::me::enter_continuous_time_mode::<M>(c) }
            }
            const _: fmi2EnterContinuousTimeModeTYPE = fmi2EnterContinuousTimeMode;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2CompletedIntegratorStep(
                c: fmi2Component,
                no_set_prior: fmi2Boolean,
                enter_event_mode: *mut fmi2Boolean,
                terminate: *mut fmi2Boolean,
            ) -> fmi2Status {
                unsafe {
                    $crate::me::completed_integrator_step::<M>(
                        c,
                        no_set_prior,
                        enter_event_mode,
                        terminate,
                    )
                }
            }
            const _: fmi2CompletedIntegratorStepTYPE = fmi2CompletedIntegratorStep;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetTime(c: fmi2Component, t: fmi2Real) -> fmi2Status {
                unsafe { $crate::me::set_time::<M>(c, t) }
            }
            const _: fmi2SetTimeTYPE = fmi2SetTime;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetContinuousStates(
                c: fmi2Component,
                x: *const fmi2Real,
                nx: usize,
            ) -> fmi2Status {
                unsafe { $crate::me::set_continuous_states::<M>(c, x, nx) }
            }
            const _: fmi2SetContinuousStatesTYPE = fmi2SetContinuousStates;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetDerivatives(
                c: fmi2Component,
                dx: *mut fmi2Real,
                nx: usize,
            ) -> fmi2Status {
                unsafe { $crate::me::get_derivatives::<M>(c, dx, nx) }
            }
            const _: fmi2GetDerivativesTYPE = fmi2GetDerivatives;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetEventIndicators(
                c: fmi2Component,
                z: *mut fmi2Real,
                ni: usize,
            ) -> fmi2Status {
                unsafe { $crate::me::get_event_indicators::<M>(c, z, ni) }
            }
            const _: fmi2GetEventIndicatorsTYPE = fmi2GetEventIndicators;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetContinuousStates(
                c: fmi2Component,
                x: *mut fmi2Real,
                nx: usize,
            ) -> fmi2Status {
                unsafe { $crate::me::get_continuous_states::<M>(c, x, nx) }
            }
            const _: fmi2GetContinuousStatesTYPE = fmi2GetContinuousStates;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetNominalsOfContinuousStates(
                c: fmi2Component,
                x_nominal: *mut fmi2Real,
                nx: usize,
            ) -> fmi2Status {
                unsafe { $crate::me::get_nominals_of_continuous_states::<M>(c, x_nominal, nx) }
            }
            const _: fmi2GetNominalsOfContinuousStatesTYPE = fmi2GetNominalsOfContinuousStates;
        }
    };
}
