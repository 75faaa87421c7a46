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

            // Each a call of its glue function with its arguments.
            $crate::extern_calls! {
                fmi3SetDebugLogging: fmi3SetDebugLoggingTYPE (a0: fmi3Instance, a1: fmi3Boolean, a2: usize, a3: *const fmi3String) -> fmi3Status = g::set_debug_logging::<M>;
                fmi3InstantiateModelExchange: fmi3InstantiateModelExchangeTYPE (a0: fmi3String, a1: fmi3String, a2: fmi3String, a3: fmi3Boolean, a4: fmi3Boolean, a5: fmi3InstanceEnvironment, a6: fmi3LogMessageCallback) -> fmi3Instance = g::instantiate_model_exchange::<M>;
                fmi3InstantiateCoSimulation: fmi3InstantiateCoSimulationTYPE (a0: fmi3String, a1: fmi3String, a2: fmi3String, a3: fmi3Boolean, a4: fmi3Boolean, a5: fmi3Boolean, a6: fmi3Boolean, a7: *const fmi3ValueReference, a8: usize, a9: fmi3InstanceEnvironment, a10: fmi3LogMessageCallback, a11: fmi3IntermediateUpdateCallback) -> fmi3Instance = g::instantiate_co_simulation::<M>;
                fmi3FreeInstance: fmi3FreeInstanceTYPE (a0: fmi3Instance) = g::free_instance::<M>;
                fmi3EnterInitializationMode: fmi3EnterInitializationModeTYPE (a0: fmi3Instance, a1: fmi3Boolean, a2: fmi3Float64, a3: fmi3Float64, a4: fmi3Boolean, a5: fmi3Float64) -> fmi3Status = g::enter_initialization_mode::<M>;
                fmi3ExitInitializationMode: fmi3ExitInitializationModeTYPE (a0: fmi3Instance) -> fmi3Status = g::exit_initialization_mode::<M>;
                fmi3EnterEventMode: fmi3EnterEventModeTYPE (a0: fmi3Instance) -> fmi3Status = g::enter_event_mode::<M>;
                fmi3Terminate: fmi3TerminateTYPE (a0: fmi3Instance) -> fmi3Status = g::terminate::<M>;
                fmi3Reset: fmi3ResetTYPE (a0: fmi3Instance) -> fmi3Status = g::reset::<M>;
                fmi3GetFloat64: fmi3GetFloat64TYPE (a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *mut fmi3Float64, a4: usize) -> fmi3Status = g::get_float64::<M>;
                fmi3GetInt32: fmi3GetInt32TYPE (a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *mut fmi3Int32, a4: usize) -> fmi3Status = g::get_int32::<M>;
                fmi3GetInt64: fmi3GetInt64TYPE (a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *mut fmi3Int64, a4: usize) -> fmi3Status = g::get_int64::<M>;
                fmi3GetBoolean: fmi3GetBooleanTYPE (a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *mut fmi3Boolean, a4: usize) -> fmi3Status = g::get_boolean::<M>;
                fmi3GetString: fmi3GetStringTYPE (a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *mut fmi3String, a4: usize) -> fmi3Status = g::get_string::<M>;
                fmi3SetFloat64: fmi3SetFloat64TYPE (a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *const fmi3Float64, a4: usize) -> fmi3Status = g::set_float64::<M>;
                fmi3SetInt32: fmi3SetInt32TYPE (a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *const fmi3Int32, a4: usize) -> fmi3Status = g::set_int32::<M>;
                fmi3SetInt64: fmi3SetInt64TYPE (a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *const fmi3Int64, a4: usize) -> fmi3Status = g::set_int64::<M>;
                fmi3SetBoolean: fmi3SetBooleanTYPE (a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *const fmi3Boolean, a4: usize) -> fmi3Status = g::set_boolean::<M>;
                fmi3SetString: fmi3SetStringTYPE (a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *const fmi3String, a4: usize) -> fmi3Status = g::set_string::<M>;
                fmi3GetFMUState: fmi3GetFMUStateTYPE (a0: fmi3Instance, a1: *mut fmi3FMUState) -> fmi3Status = g::get_fmu_state::<M>;
                fmi3SetFMUState: fmi3SetFMUStateTYPE (a0: fmi3Instance, a1: fmi3FMUState) -> fmi3Status = g::set_fmu_state::<M>;
                fmi3FreeFMUState: fmi3FreeFMUStateTYPE (a0: fmi3Instance, a1: *mut fmi3FMUState) -> fmi3Status = g::free_fmu_state::<M>;
                fmi3SerializedFMUStateSize: fmi3SerializedFMUStateSizeTYPE (a0: fmi3Instance, a1: fmi3FMUState, a2: *mut usize) -> fmi3Status = g::serialized_fmu_state_size::<M>;
                fmi3SerializeFMUState: fmi3SerializeFMUStateTYPE (a0: fmi3Instance, a1: fmi3FMUState, a2: *mut fmi3Byte, a3: usize) -> fmi3Status = g::serialize_fmu_state::<M>;
                fmi3DeserializeFMUState: fmi3DeserializeFMUStateTYPE (a0: fmi3Instance, a1: *const fmi3Byte, a2: usize, a3: *mut fmi3FMUState) -> fmi3Status = g::deserialize_fmu_state::<M>;
                fmi3GetDirectionalDerivative: fmi3GetDirectionalDerivativeTYPE (a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *const fmi3ValueReference, a4: usize, a5: *const fmi3Float64, a6: usize, a7: *mut fmi3Float64, a8: usize) -> fmi3Status = g::get_directional_derivative::<M>;
                fmi3UpdateDiscreteStates: fmi3UpdateDiscreteStatesTYPE (a0: fmi3Instance, a1: *mut fmi3Boolean, a2: *mut fmi3Boolean, a3: *mut fmi3Boolean, a4: *mut fmi3Boolean, a5: *mut fmi3Boolean, a6: *mut fmi3Float64) -> fmi3Status = g::update_discrete_states::<M>;
                fmi3EnterContinuousTimeMode: fmi3EnterContinuousTimeModeTYPE (a0: fmi3Instance) -> fmi3Status = g::enter_continuous_time_mode::<M>;
                fmi3CompletedIntegratorStep: fmi3CompletedIntegratorStepTYPE (a0: fmi3Instance, a1: fmi3Boolean, a2: *mut fmi3Boolean, a3: *mut fmi3Boolean) -> fmi3Status = g::completed_integrator_step::<M>;
                fmi3SetTime: fmi3SetTimeTYPE (a0: fmi3Instance, a1: fmi3Float64) -> fmi3Status = g::set_time::<M>;
                fmi3SetContinuousStates: fmi3SetContinuousStatesTYPE (a0: fmi3Instance, a1: *const fmi3Float64, a2: usize) -> fmi3Status = g::set_continuous_states::<M>;
                fmi3GetContinuousStateDerivatives: fmi3GetContinuousStateDerivativesTYPE (a0: fmi3Instance, a1: *mut fmi3Float64, a2: usize) -> fmi3Status = g::get_continuous_state_derivatives::<M>;
                fmi3GetEventIndicators: fmi3GetEventIndicatorsTYPE (a0: fmi3Instance, a1: *mut fmi3Float64, a2: usize) -> fmi3Status = g::get_event_indicators::<M>;
                fmi3GetContinuousStates: fmi3GetContinuousStatesTYPE (a0: fmi3Instance, a1: *mut fmi3Float64, a2: usize) -> fmi3Status = g::get_continuous_states::<M>;
                fmi3GetNominalsOfContinuousStates: fmi3GetNominalsOfContinuousStatesTYPE (a0: fmi3Instance, a1: *mut fmi3Float64, a2: usize) -> fmi3Status = g::get_nominals_of_continuous_states::<M>;
                fmi3GetNumberOfEventIndicators: fmi3GetNumberOfEventIndicatorsTYPE (a0: fmi3Instance, a1: *mut usize) -> fmi3Status = g::get_number_of_event_indicators::<M>;
                fmi3GetNumberOfContinuousStates: fmi3GetNumberOfContinuousStatesTYPE (a0: fmi3Instance, a1: *mut usize) -> fmi3Status = g::get_number_of_continuous_states::<M>;
                fmi3DoStep: fmi3DoStepTYPE (a0: fmi3Instance, a1: fmi3Float64, a2: fmi3Float64, a3: fmi3Boolean, a4: *mut fmi3Boolean, a5: *mut fmi3Boolean, a6: *mut fmi3Boolean, a7: *mut fmi3Float64) -> fmi3Status = g::do_step::<M>;
            }

            // The Get and Set of the types this FMU has no variables of.
            $crate::no_variables_of_type! {
                fmi3Float32: fmi3GetFloat32 fmi3GetFloat32TYPE, fmi3SetFloat32 fmi3SetFloat32TYPE = "Float32";
                fmi3Int8: fmi3GetInt8 fmi3GetInt8TYPE, fmi3SetInt8 fmi3SetInt8TYPE = "Int8";
                fmi3UInt8: fmi3GetUInt8 fmi3GetUInt8TYPE, fmi3SetUInt8 fmi3SetUInt8TYPE = "UInt8";
                fmi3Int16: fmi3GetInt16 fmi3GetInt16TYPE, fmi3SetInt16 fmi3SetInt16TYPE = "Int16";
                fmi3UInt16: fmi3GetUInt16 fmi3GetUInt16TYPE, fmi3SetUInt16 fmi3SetUInt16TYPE = "UInt16";
                fmi3UInt32: fmi3GetUInt32 fmi3GetUInt32TYPE, fmi3SetUInt32 fmi3SetUInt32TYPE = "UInt32";
                fmi3UInt64: fmi3GetUInt64 fmi3GetUInt64TYPE, fmi3SetUInt64 fmi3SetUInt64TYPE = "UInt64";
            }

            // The refused ones, and the ones that pass on only some of their arguments.
            $crate::extern_fns! {
                fmi3InstantiateScheduledExecution: fmi3InstantiateScheduledExecutionTYPE (a0: fmi3String, a1: fmi3String, a2: fmi3String, a3: fmi3Boolean, a4: fmi3Boolean, a5: fmi3InstanceEnvironment, a6: fmi3LogMessageCallback, a7: fmi3ClockUpdateCallback, a8: fmi3LockPreemptionCallback, a9: fmi3UnlockPreemptionCallback) -> fmi3Instance { g::instantiate_refused("fmi3InstantiateScheduledExecution", "Scheduled Execution", a5, a6) }
                fmi3GetBinary: fmi3GetBinaryTYPE (a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *mut usize, a4: *mut fmi3Binary, a5: usize) -> fmi3Status { g::no_variables_of_type::<M>(a0, "fmi3GetBinary", allowed::GET, "Binary", a1, a2) }
                fmi3GetClock: fmi3GetClockTYPE (a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *mut fmi3Clock) -> fmi3Status { g::no_variables_of_type::<M>(a0, "fmi3GetClock", allowed::GET, "Clock", a1, a2) }
                fmi3SetBinary: fmi3SetBinaryTYPE (a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *const usize, a4: *const fmi3Binary, a5: usize) -> fmi3Status { g::no_variables_of_type::<M>(a0, "fmi3SetBinary", allowed::SET, "Binary", a1, a2) }
                fmi3SetClock: fmi3SetClockTYPE (a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *const fmi3Clock) -> fmi3Status { g::no_variables_of_type::<M>(a0, "fmi3SetClock", allowed::SET, "Clock", a1, a2) }
                fmi3GetNumberOfVariableDependencies: fmi3GetNumberOfVariableDependenciesTYPE (a0: fmi3Instance, a1: fmi3ValueReference, a2: *mut usize) -> fmi3Status { g::unsupported::<M>(a0, "fmi3GetNumberOfVariableDependencies", "variable dependencies are not provided at run time (the model description's ModelStructure lists them)") }
                fmi3GetVariableDependencies: fmi3GetVariableDependenciesTYPE (a0: fmi3Instance, a1: fmi3ValueReference, a2: *mut usize, a3: *mut fmi3ValueReference, a4: *mut usize, a5: *mut fmi3DependencyKind, a6: usize) -> fmi3Status { g::unsupported::<M>(a0, "fmi3GetVariableDependencies", "variable dependencies are not provided at run time (the model description's ModelStructure lists them)") }
                fmi3GetAdjointDerivative: fmi3GetAdjointDerivativeTYPE (a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *const fmi3ValueReference, a4: usize, a5: *const fmi3Float64, a6: usize, a7: *mut fmi3Float64, a8: usize) -> fmi3Status { g::unsupported::<M>(a0, "fmi3GetAdjointDerivative", "adjoint derivatives are not provided (providesAdjointDerivatives = false)") }
                fmi3EnterConfigurationMode: fmi3EnterConfigurationModeTYPE (a0: fmi3Instance) -> fmi3Status { g::unsupported::<M>(a0, "fmi3EnterConfigurationMode", "this FMU has no structural parameters, so no Configuration Mode") }
                fmi3ExitConfigurationMode: fmi3ExitConfigurationModeTYPE (a0: fmi3Instance) -> fmi3Status { g::unsupported::<M>(a0, "fmi3ExitConfigurationMode", "this FMU has no structural parameters, so no Configuration Mode") }
                fmi3GetIntervalDecimal: fmi3GetIntervalDecimalTYPE (a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *mut fmi3Float64, a4: *mut fmi3IntervalQualifier) -> fmi3Status { g::unsupported::<M>(a0, "fmi3GetIntervalDecimal", "this FMU has no clocks") }
                fmi3GetIntervalFraction: fmi3GetIntervalFractionTYPE (a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *mut fmi3UInt64, a4: *mut fmi3UInt64, a5: *mut fmi3IntervalQualifier) -> fmi3Status { g::unsupported::<M>(a0, "fmi3GetIntervalFraction", "this FMU has no clocks") }
                fmi3GetShiftDecimal: fmi3GetShiftDecimalTYPE (a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *mut fmi3Float64) -> fmi3Status { g::unsupported::<M>(a0, "fmi3GetShiftDecimal", "this FMU has no clocks") }
                fmi3GetShiftFraction: fmi3GetShiftFractionTYPE (a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *mut fmi3UInt64, a4: *mut fmi3UInt64) -> fmi3Status { g::unsupported::<M>(a0, "fmi3GetShiftFraction", "this FMU has no clocks") }
                fmi3SetIntervalDecimal: fmi3SetIntervalDecimalTYPE (a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *const fmi3Float64) -> fmi3Status { g::unsupported::<M>(a0, "fmi3SetIntervalDecimal", "this FMU has no clocks") }
                fmi3SetIntervalFraction: fmi3SetIntervalFractionTYPE (a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *const fmi3UInt64, a4: *const fmi3UInt64) -> fmi3Status { g::unsupported::<M>(a0, "fmi3SetIntervalFraction", "this FMU has no clocks") }
                fmi3SetShiftDecimal: fmi3SetShiftDecimalTYPE (a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *const fmi3Float64) -> fmi3Status { g::unsupported::<M>(a0, "fmi3SetShiftDecimal", "this FMU has no clocks") }
                fmi3SetShiftFraction: fmi3SetShiftFractionTYPE (a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *const fmi3UInt64, a4: *const fmi3UInt64) -> fmi3Status { g::unsupported::<M>(a0, "fmi3SetShiftFraction", "this FMU has no clocks") }
                fmi3EvaluateDiscreteStates: fmi3EvaluateDiscreteStatesTYPE (a0: fmi3Instance) -> fmi3Status { g::unsupported::<M>(a0, "fmi3EvaluateDiscreteStates", "this FMU has no clocks, so no discrete states to evaluate (providesEvaluateDiscreteStates = false)") }
                fmi3EnterStepMode: fmi3EnterStepModeTYPE (a0: fmi3Instance) -> fmi3Status { g::unsupported::<M>(a0, "fmi3EnterStepMode", "this FMU has no Event Mode (hasEventMode = false)") }
                fmi3GetOutputDerivatives: fmi3GetOutputDerivativesTYPE (a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *const fmi3Int32, a4: *mut fmi3Float64, a5: usize) -> fmi3Status { g::unsupported::<M>(a0, "fmi3GetOutputDerivatives", "output derivatives are not provided (maxOutputDerivativeOrder = 0)") }
                fmi3ActivateModelPartition: fmi3ActivateModelPartitionTYPE (a0: fmi3Instance, a1: fmi3ValueReference, a2: fmi3Float64) -> fmi3Status { g::unsupported::<M>(a0, "fmi3ActivateModelPartition", "a Scheduled Execution function: this FMU's FMI 3.0 interfaces are Co-Simulation and Model Exchange") }
            }
        }
    };
}

/// The `fmi3Get*` and `fmi3Set*` functions of the scalar types the FMU has no variables of:
/// each entry `type: get TYPE, set TYPE = "name";` exports both, refusing every value reference
/// ([`crate::glue::no_variables_of_type`]), their signatures checked against the standard's
/// function types at compile time.
#[doc(hidden)]
#[macro_export]
macro_rules! no_variables_of_type {
    ($($t:ty: $get:ident $get_ty:ident, $set:ident $set_ty:ident = $name:literal;)*) => {
        $crate::extern_fns! {
            $(
                $get: $get_ty (a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *mut $t, a4: usize) -> fmi3Status {
                    g::no_variables_of_type::<M>(a0, stringify!($get), allowed::GET, $name, a1, a2)
                }
                $set: $set_ty (a0: fmi3Instance, a1: *const fmi3ValueReference, a2: usize, a3: *const $t, a4: usize) -> fmi3Status {
                    g::no_variables_of_type::<M>(a0, stringify!($set), allowed::SET, $name, a1, a2)
                }
            )*
        }
    };
}
