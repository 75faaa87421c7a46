//! [`export_fmi3!`](crate::export_fmi3): every `extern "C"` function of `fmi3Functions.h` for
//! one [`Model`](fmi2_export::model::Model), each a thin call into [`crate::glue`]. An FMU exports
//! all of them whatever it supports (FMI 3.0, section 2.2.1); the ones of modes and capabilities
//! it lacks are refused there with a message. Each signature is checked against the standard's
//! function type ([`fmi3_sys`]) at compile time.
//!
//! The names do not collide with FMI 2's, so one library can export both ([`fmi2_export::export_fmi2!`]
//! beside this macro): one binary per platform serves the FMI 2 and the FMI 3 archive.

/// Exports `$model` (a type implementing [`Model`](fmi2_export::model::Model)) as the FMI 3.0
/// Co-Simulation and Model Exchange C API, in a module `fmi3_exports`. Invoke once per shared library.
#[macro_export]
macro_rules! export_fmi3 {
    ($model:ty) => {
        #[allow(non_snake_case, clippy::missing_safety_doc, clippy::too_many_arguments, unused_variables)]
        pub mod fmi3_exports {
            use super::*;
            use std::ffi::c_char;
            use $crate::glue as g;
            #[allow(unused_imports)]
            use $crate::glue::allowed;
            #[allow(unused_imports)]
            use $crate::types::*;
            type M = $model;

            #[unsafe(no_mangle)]
            pub extern "C" fn fmi3GetVersion() -> *const c_char {
                g::get_version()
            }
            const _: fmi3GetVersionTYPE = fmi3GetVersion;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetDebugLogging(a0: fmi3Instance, a1: fmi3Boolean, a2: usize, a3: *const fmi3String) -> fmi3Status {
                unsafe { g::set_debug_logging::<M>(a0, a1, a2, a3) }
            }
            const _: fmi3SetDebugLoggingTYPE = fmi3SetDebugLogging;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateModelExchange(a0: fmi3String, a1: fmi3String, a2: fmi3String, a3: fmi3Boolean, a4: fmi3Boolean, a5: fmi3InstanceEnvironment, a6: fmi3LogMessageCallback) -> fmi3Instance {
                unsafe { g::instantiate_model_exchange::<M>(a0, a1, a2, a3, a4, a5, a6) }
            }
            const _: fmi3InstantiateModelExchangeTYPE = fmi3InstantiateModelExchange;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateCoSimulation(a0: fmi3String, a1: fmi3String, a2: fmi3String, a3: fmi3Boolean, a4: fmi3Boolean, a5: fmi3Boolean, a6: fmi3Boolean, a7: *const fmi3ValueReference, a8: usize, a9: fmi3InstanceEnvironment, a10: fmi3LogMessageCallback, a11: fmi3IntermediateUpdateCallback) -> fmi3Instance {
                unsafe { g::instantiate_co_simulation::<M>(a0, a1, a2, a3, a4, a5, a6, a7, a8, a9, a10, a11) }
            }
            const _: fmi3InstantiateCoSimulationTYPE = fmi3InstantiateCoSimulation;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(a0: fmi3String, a1: fmi3String, a2: fmi3String, a3: fmi3Boolean, a4: fmi3Boolean, a5: fmi3InstanceEnvironment, a6: fmi3LogMessageCallback, a7: fmi3ClockUpdateCallback, a8: fmi3LockPreemptionCallback, a9: fmi3UnlockPreemptionCallback) -> fmi3Instance {
                unsafe { g::instantiate_refused("fmi3InstantiateScheduledExecution", "Scheduled Execution", a5, a6) }
            }
            const _: fmi3InstantiateScheduledExecutionTYPE = fmi3InstantiateScheduledExecution;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3FreeInstance(a0: fmi3Instance) {
                unsafe { g::free_instance::<M>(a0) }
            }
            const _: fmi3FreeInstanceTYPE = fmi3FreeInstance;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterInitializationMode(a0: fmi3Instance, a1: fmi3Boolean, a2: fmi3Float64, a3: fmi3Float64, a4: fmi3Boolean, a5: fmi3Float64) -> fmi3Status {
                unsafe { g::enter_initialization_mode::<M>(a0, a1, a2, a3, a4, a5) }
            }
            const _: fmi3EnterInitializationModeTYPE = fmi3EnterInitializationMode;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3ExitInitializationMode(a0: fmi3Instance) -> fmi3Status {
                unsafe { g::exit_initialization_mode::<M>(a0) }
            }
            const _: fmi3ExitInitializationModeTYPE = fmi3ExitInitializationMode;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterEventMode(a0: fmi3Instance) -> fmi3Status {
                unsafe { g::enter_event_mode::<M>(a0) }
            }
            const _: fmi3EnterEventModeTYPE = fmi3EnterEventMode;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3Terminate(a0: fmi3Instance) -> fmi3Status {
                unsafe { g::terminate::<M>(a0) }
            }
            const _: fmi3TerminateTYPE = fmi3Terminate;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3Reset(a0: fmi3Instance) -> fmi3Status {
                unsafe { g::reset::<M>(a0) }
            }
            const _: fmi3ResetTYPE = fmi3Reset;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetFloat32(a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *mut fmi3Float32, a4: usize) -> fmi3Status {
                unsafe { g::no_variables_of_type::<M>(a0, "fmi3GetFloat32", allowed::GET, "Float32", a1, a2) }
            }
            const _: fmi3GetFloat32TYPE = fmi3GetFloat32;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetFloat64(a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *mut fmi3Float64, a4: usize) -> fmi3Status {
                unsafe { g::get_float64::<M>(a0, a1, a2, a3, a4) }
            }
            const _: fmi3GetFloat64TYPE = fmi3GetFloat64;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetInt8(a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *mut fmi3Int8, a4: usize) -> fmi3Status {
                unsafe { g::no_variables_of_type::<M>(a0, "fmi3GetInt8", allowed::GET, "Int8", a1, a2) }
            }
            const _: fmi3GetInt8TYPE = fmi3GetInt8;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetUInt8(a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *mut fmi3UInt8, a4: usize) -> fmi3Status {
                unsafe { g::no_variables_of_type::<M>(a0, "fmi3GetUInt8", allowed::GET, "UInt8", a1, a2) }
            }
            const _: fmi3GetUInt8TYPE = fmi3GetUInt8;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetInt16(a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *mut fmi3Int16, a4: usize) -> fmi3Status {
                unsafe { g::no_variables_of_type::<M>(a0, "fmi3GetInt16", allowed::GET, "Int16", a1, a2) }
            }
            const _: fmi3GetInt16TYPE = fmi3GetInt16;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetUInt16(a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *mut fmi3UInt16, a4: usize) -> fmi3Status {
                unsafe { g::no_variables_of_type::<M>(a0, "fmi3GetUInt16", allowed::GET, "UInt16", a1, a2) }
            }
            const _: fmi3GetUInt16TYPE = fmi3GetUInt16;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetInt32(a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *mut fmi3Int32, a4: usize) -> fmi3Status {
                unsafe { g::get_int32::<M>(a0, a1, a2, a3, a4) }
            }
            const _: fmi3GetInt32TYPE = fmi3GetInt32;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetUInt32(a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *mut fmi3UInt32, a4: usize) -> fmi3Status {
                unsafe { g::no_variables_of_type::<M>(a0, "fmi3GetUInt32", allowed::GET, "UInt32", a1, a2) }
            }
            const _: fmi3GetUInt32TYPE = fmi3GetUInt32;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetInt64(a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *mut fmi3Int64, a4: usize) -> fmi3Status {
                unsafe { g::get_int64::<M>(a0, a1, a2, a3, a4) }
            }
            const _: fmi3GetInt64TYPE = fmi3GetInt64;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetUInt64(a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *mut fmi3UInt64, a4: usize) -> fmi3Status {
                unsafe { g::no_variables_of_type::<M>(a0, "fmi3GetUInt64", allowed::GET, "UInt64", a1, a2) }
            }
            const _: fmi3GetUInt64TYPE = fmi3GetUInt64;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetBoolean(a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *mut fmi3Boolean, a4: usize) -> fmi3Status {
                unsafe { g::get_boolean::<M>(a0, a1, a2, a3, a4) }
            }
            const _: fmi3GetBooleanTYPE = fmi3GetBoolean;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetString(a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *mut fmi3String, a4: usize) -> fmi3Status {
                unsafe { g::get_string::<M>(a0, a1, a2, a3, a4) }
            }
            const _: fmi3GetStringTYPE = fmi3GetString;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetBinary(a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *mut usize, a4: *mut fmi3Binary, a5: usize) -> fmi3Status {
                unsafe { g::no_variables_of_type::<M>(a0, "fmi3GetBinary", allowed::GET, "Binary", a1, a2) }
            }
            const _: fmi3GetBinaryTYPE = fmi3GetBinary;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetClock(a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *mut fmi3Clock) -> fmi3Status {
                unsafe { g::no_variables_of_type::<M>(a0, "fmi3GetClock", allowed::GET, "Clock", a1, a2) }
            }
            const _: fmi3GetClockTYPE = fmi3GetClock;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetFloat32(a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *const fmi3Float32, a4: usize) -> fmi3Status {
                unsafe { g::no_variables_of_type::<M>(a0, "fmi3SetFloat32", allowed::SET, "Float32", a1, a2) }
            }
            const _: fmi3SetFloat32TYPE = fmi3SetFloat32;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetFloat64(a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *const fmi3Float64, a4: usize) -> fmi3Status {
                unsafe { g::set_float64::<M>(a0, a1, a2, a3, a4) }
            }
            const _: fmi3SetFloat64TYPE = fmi3SetFloat64;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetInt8(a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *const fmi3Int8, a4: usize) -> fmi3Status {
                unsafe { g::no_variables_of_type::<M>(a0, "fmi3SetInt8", allowed::SET, "Int8", a1, a2) }
            }
            const _: fmi3SetInt8TYPE = fmi3SetInt8;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetUInt8(a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *const fmi3UInt8, a4: usize) -> fmi3Status {
                unsafe { g::no_variables_of_type::<M>(a0, "fmi3SetUInt8", allowed::SET, "UInt8", a1, a2) }
            }
            const _: fmi3SetUInt8TYPE = fmi3SetUInt8;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetInt16(a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *const fmi3Int16, a4: usize) -> fmi3Status {
                unsafe { g::no_variables_of_type::<M>(a0, "fmi3SetInt16", allowed::SET, "Int16", a1, a2) }
            }
            const _: fmi3SetInt16TYPE = fmi3SetInt16;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetUInt16(a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *const fmi3UInt16, a4: usize) -> fmi3Status {
                unsafe { g::no_variables_of_type::<M>(a0, "fmi3SetUInt16", allowed::SET, "UInt16", a1, a2) }
            }
            const _: fmi3SetUInt16TYPE = fmi3SetUInt16;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetInt32(a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *const fmi3Int32, a4: usize) -> fmi3Status {
                unsafe { g::set_int32::<M>(a0, a1, a2, a3, a4) }
            }
            const _: fmi3SetInt32TYPE = fmi3SetInt32;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetUInt32(a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *const fmi3UInt32, a4: usize) -> fmi3Status {
                unsafe { g::no_variables_of_type::<M>(a0, "fmi3SetUInt32", allowed::SET, "UInt32", a1, a2) }
            }
            const _: fmi3SetUInt32TYPE = fmi3SetUInt32;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetInt64(a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *const fmi3Int64, a4: usize) -> fmi3Status {
                unsafe { g::set_int64::<M>(a0, a1, a2, a3, a4) }
            }
            const _: fmi3SetInt64TYPE = fmi3SetInt64;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetUInt64(a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *const fmi3UInt64, a4: usize) -> fmi3Status {
                unsafe { g::no_variables_of_type::<M>(a0, "fmi3SetUInt64", allowed::SET, "UInt64", a1, a2) }
            }
            const _: fmi3SetUInt64TYPE = fmi3SetUInt64;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetBoolean(a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *const fmi3Boolean, a4: usize) -> fmi3Status {
                unsafe { g::set_boolean::<M>(a0, a1, a2, a3, a4) }
            }
            const _: fmi3SetBooleanTYPE = fmi3SetBoolean;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetString(a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *const fmi3String, a4: usize) -> fmi3Status {
                unsafe { g::set_string::<M>(a0, a1, a2, a3, a4) }
            }
            const _: fmi3SetStringTYPE = fmi3SetString;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetBinary(a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *const usize, a4: *const fmi3Binary, a5: usize) -> fmi3Status {
                unsafe { g::no_variables_of_type::<M>(a0, "fmi3SetBinary", allowed::SET, "Binary", a1, a2) }
            }
            const _: fmi3SetBinaryTYPE = fmi3SetBinary;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetClock(a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *const fmi3Clock) -> fmi3Status {
                unsafe { g::no_variables_of_type::<M>(a0, "fmi3SetClock", allowed::SET, "Clock", a1, a2) }
            }
            const _: fmi3SetClockTYPE = fmi3SetClock;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfVariableDependencies(a0: fmi3Instance, a1: fmi3ValueReference, a2: *mut usize) -> fmi3Status {
                unsafe { g::unsupported::<M>(a0, "fmi3GetNumberOfVariableDependencies", "variable dependencies are not provided at run time (the model description's ModelStructure lists them)") }
            }
            const _: fmi3GetNumberOfVariableDependenciesTYPE = fmi3GetNumberOfVariableDependencies;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetVariableDependencies(a0: fmi3Instance, a1: fmi3ValueReference, a2: *mut usize, a3: *mut fmi3ValueReference, a4: *mut usize, a5: *mut fmi3DependencyKind, a6: usize) -> fmi3Status {
                unsafe { g::unsupported::<M>(a0, "fmi3GetVariableDependencies", "variable dependencies are not provided at run time (the model description's ModelStructure lists them)") }
            }
            const _: fmi3GetVariableDependenciesTYPE = fmi3GetVariableDependencies;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetFMUState(a0: fmi3Instance, a1: *mut fmi3FMUState) -> fmi3Status {
                unsafe { g::get_fmu_state::<M>(a0, a1) }
            }
            const _: fmi3GetFMUStateTYPE = fmi3GetFMUState;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetFMUState(a0: fmi3Instance, a1: fmi3FMUState) -> fmi3Status {
                unsafe { g::set_fmu_state::<M>(a0, a1) }
            }
            const _: fmi3SetFMUStateTYPE = fmi3SetFMUState;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3FreeFMUState(a0: fmi3Instance, a1: *mut fmi3FMUState) -> fmi3Status {
                unsafe { g::free_fmu_state::<M>(a0, a1) }
            }
            const _: fmi3FreeFMUStateTYPE = fmi3FreeFMUState;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SerializedFMUStateSize(a0: fmi3Instance, a1: fmi3FMUState, a2: *mut usize) -> fmi3Status {
                unsafe { g::serialized_fmu_state_size::<M>(a0, a1, a2) }
            }
            const _: fmi3SerializedFMUStateSizeTYPE = fmi3SerializedFMUStateSize;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SerializeFMUState(a0: fmi3Instance, a1: fmi3FMUState, a2: *mut fmi3Byte, a3: usize) -> fmi3Status {
                unsafe { g::serialize_fmu_state::<M>(a0, a1, a2, a3) }
            }
            const _: fmi3SerializeFMUStateTYPE = fmi3SerializeFMUState;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3DeserializeFMUState(a0: fmi3Instance, a1: *const fmi3Byte, a2: usize, a3: *mut fmi3FMUState) -> fmi3Status {
                unsafe { g::deserialize_fmu_state::<M>(a0, a1, a2, a3) }
            }
            const _: fmi3DeserializeFMUStateTYPE = fmi3DeserializeFMUState;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetDirectionalDerivative(a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *const fmi3ValueReference, a4: usize, a5: *const fmi3Float64, a6: usize, a7: *mut fmi3Float64, a8: usize) -> fmi3Status {
                unsafe { g::get_directional_derivative::<M>(a0, a1, a2, a3, a4, a5, a6, a7, a8) }
            }
            const _: fmi3GetDirectionalDerivativeTYPE = fmi3GetDirectionalDerivative;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetAdjointDerivative(a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *const fmi3ValueReference, a4: usize, a5: *const fmi3Float64, a6: usize, a7: *mut fmi3Float64, a8: usize) -> fmi3Status {
                unsafe { g::unsupported::<M>(a0, "fmi3GetAdjointDerivative", "adjoint derivatives are not provided (providesAdjointDerivatives = false)") }
            }
            const _: fmi3GetAdjointDerivativeTYPE = fmi3GetAdjointDerivative;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterConfigurationMode(a0: fmi3Instance) -> fmi3Status {
                unsafe { g::unsupported::<M>(a0, "fmi3EnterConfigurationMode", "this FMU has no structural parameters, so no Configuration Mode") }
            }
            const _: fmi3EnterConfigurationModeTYPE = fmi3EnterConfigurationMode;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3ExitConfigurationMode(a0: fmi3Instance) -> fmi3Status {
                unsafe { g::unsupported::<M>(a0, "fmi3ExitConfigurationMode", "this FMU has no structural parameters, so no Configuration Mode") }
            }
            const _: fmi3ExitConfigurationModeTYPE = fmi3ExitConfigurationMode;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetIntervalDecimal(a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *mut fmi3Float64, a4: *mut fmi3IntervalQualifier) -> fmi3Status {
                unsafe { g::unsupported::<M>(a0, "fmi3GetIntervalDecimal", "this FMU has no clocks") }
            }
            const _: fmi3GetIntervalDecimalTYPE = fmi3GetIntervalDecimal;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetIntervalFraction(a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *mut fmi3UInt64, a4: *mut fmi3UInt64, a5: *mut fmi3IntervalQualifier) -> fmi3Status {
                unsafe { g::unsupported::<M>(a0, "fmi3GetIntervalFraction", "this FMU has no clocks") }
            }
            const _: fmi3GetIntervalFractionTYPE = fmi3GetIntervalFraction;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetShiftDecimal(a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *mut fmi3Float64) -> fmi3Status {
                unsafe { g::unsupported::<M>(a0, "fmi3GetShiftDecimal", "this FMU has no clocks") }
            }
            const _: fmi3GetShiftDecimalTYPE = fmi3GetShiftDecimal;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetShiftFraction(a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *mut fmi3UInt64, a4: *mut fmi3UInt64) -> fmi3Status {
                unsafe { g::unsupported::<M>(a0, "fmi3GetShiftFraction", "this FMU has no clocks") }
            }
            const _: fmi3GetShiftFractionTYPE = fmi3GetShiftFraction;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetIntervalDecimal(a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *const fmi3Float64) -> fmi3Status {
                unsafe { g::unsupported::<M>(a0, "fmi3SetIntervalDecimal", "this FMU has no clocks") }
            }
            const _: fmi3SetIntervalDecimalTYPE = fmi3SetIntervalDecimal;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetIntervalFraction(a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *const fmi3UInt64, a4: *const fmi3UInt64) -> fmi3Status {
                unsafe { g::unsupported::<M>(a0, "fmi3SetIntervalFraction", "this FMU has no clocks") }
            }
            const _: fmi3SetIntervalFractionTYPE = fmi3SetIntervalFraction;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetShiftDecimal(a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *const fmi3Float64) -> fmi3Status {
                unsafe { g::unsupported::<M>(a0, "fmi3SetShiftDecimal", "this FMU has no clocks") }
            }
            const _: fmi3SetShiftDecimalTYPE = fmi3SetShiftDecimal;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetShiftFraction(a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *const fmi3UInt64, a4: *const fmi3UInt64) -> fmi3Status {
                unsafe { g::unsupported::<M>(a0, "fmi3SetShiftFraction", "this FMU has no clocks") }
            }
            const _: fmi3SetShiftFractionTYPE = fmi3SetShiftFraction;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EvaluateDiscreteStates(a0: fmi3Instance) -> fmi3Status {
                unsafe { g::unsupported::<M>(a0, "fmi3EvaluateDiscreteStates", "this FMU has no clocks, so no discrete states to evaluate (providesEvaluateDiscreteStates = false)") }
            }
            const _: fmi3EvaluateDiscreteStatesTYPE = fmi3EvaluateDiscreteStates;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3UpdateDiscreteStates(a0: fmi3Instance, a1: *mut fmi3Boolean, a2: *mut fmi3Boolean, a3: *mut fmi3Boolean, a4: *mut fmi3Boolean, a5: *mut fmi3Boolean, a6: *mut fmi3Float64) -> fmi3Status {
                unsafe { g::update_discrete_states::<M>(a0, a1, a2, a3, a4, a5, a6) }
            }
            const _: fmi3UpdateDiscreteStatesTYPE = fmi3UpdateDiscreteStates;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterContinuousTimeMode(a0: fmi3Instance) -> fmi3Status {
                unsafe { g::enter_continuous_time_mode::<M>(a0) }
            }
            const _: fmi3EnterContinuousTimeModeTYPE = fmi3EnterContinuousTimeMode;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3CompletedIntegratorStep(a0: fmi3Instance, a1: fmi3Boolean, a2: *mut fmi3Boolean, a3: *mut fmi3Boolean) -> fmi3Status {
                unsafe { g::completed_integrator_step::<M>(a0, a1, a2, a3) }
            }
            const _: fmi3CompletedIntegratorStepTYPE = fmi3CompletedIntegratorStep;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetTime(a0: fmi3Instance, a1: fmi3Float64) -> fmi3Status {
                unsafe { g::set_time::<M>(a0, a1) }
            }
            const _: fmi3SetTimeTYPE = fmi3SetTime;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetContinuousStates(a0: fmi3Instance, a1: *const fmi3Float64, a2: usize) -> fmi3Status {
                unsafe { g::set_continuous_states::<M>(a0, a1, a2) }
            }
            const _: fmi3SetContinuousStatesTYPE = fmi3SetContinuousStates;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetContinuousStateDerivatives(a0: fmi3Instance, a1: *mut fmi3Float64, a2: usize) -> fmi3Status {
                unsafe { g::get_continuous_state_derivatives::<M>(a0, a1, a2) }
            }
            const _: fmi3GetContinuousStateDerivativesTYPE = fmi3GetContinuousStateDerivatives;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetEventIndicators(a0: fmi3Instance, a1: *mut fmi3Float64, a2: usize) -> fmi3Status {
                unsafe { g::get_event_indicators::<M>(a0, a1, a2) }
            }
            const _: fmi3GetEventIndicatorsTYPE = fmi3GetEventIndicators;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetContinuousStates(a0: fmi3Instance, a1: *mut fmi3Float64, a2: usize) -> fmi3Status {
                unsafe { g::get_continuous_states::<M>(a0, a1, a2) }
            }
            const _: fmi3GetContinuousStatesTYPE = fmi3GetContinuousStates;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNominalsOfContinuousStates(a0: fmi3Instance, a1: *mut fmi3Float64, a2: usize) -> fmi3Status {
                unsafe { g::get_nominals_of_continuous_states::<M>(a0, a1, a2) }
            }
            const _: fmi3GetNominalsOfContinuousStatesTYPE = fmi3GetNominalsOfContinuousStates;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfEventIndicators(a0: fmi3Instance, a1: *mut usize) -> fmi3Status {
                unsafe { g::get_number_of_event_indicators::<M>(a0, a1) }
            }
            const _: fmi3GetNumberOfEventIndicatorsTYPE = fmi3GetNumberOfEventIndicators;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfContinuousStates(a0: fmi3Instance, a1: *mut usize) -> fmi3Status {
                unsafe { g::get_number_of_continuous_states::<M>(a0, a1) }
            }
            const _: fmi3GetNumberOfContinuousStatesTYPE = fmi3GetNumberOfContinuousStates;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterStepMode(a0: fmi3Instance) -> fmi3Status {
                unsafe { g::unsupported::<M>(a0, "fmi3EnterStepMode", "this FMU has no Event Mode (hasEventMode = false)") }
            }
            const _: fmi3EnterStepModeTYPE = fmi3EnterStepMode;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetOutputDerivatives(a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *const fmi3Int32, a4: *mut fmi3Float64, a5: usize) -> fmi3Status {
                unsafe { g::unsupported::<M>(a0, "fmi3GetOutputDerivatives", "output derivatives are not provided (maxOutputDerivativeOrder = 0)") }
            }
            const _: fmi3GetOutputDerivativesTYPE = fmi3GetOutputDerivatives;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3DoStep(a0: fmi3Instance, a1: fmi3Float64, a2: fmi3Float64, a3: fmi3Boolean, a4: *mut fmi3Boolean, a5: *mut fmi3Boolean, a6: *mut fmi3Boolean, a7: *mut fmi3Float64) -> fmi3Status {
                unsafe { g::do_step::<M>(a0, a1, a2, a3, a4, a5, a6, a7) }
            }
            const _: fmi3DoStepTYPE = fmi3DoStep;

            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3ActivateModelPartition(a0: fmi3Instance, a1: fmi3ValueReference, a2: fmi3Float64) -> fmi3Status {
                unsafe { g::unsupported::<M>(a0, "fmi3ActivateModelPartition", "a Scheduled Execution function: this FMU's FMI 3.0 interfaces are Co-Simulation and Model Exchange") }
            }
            const _: fmi3ActivateModelPartitionTYPE = fmi3ActivateModelPartition;
        }
    };
}
