//! The C types of the FMI 3.0 standard headers (`fmi3PlatformTypes.h`, `fmi3FunctionTypes.h`),
//! written by hand as `fmi2-sys` is for FMI 2.0, so that the FMU needs no bindgen/libclang. The
//! exporter (`fmi3-export`) checks each of its functions against these types at compile time.
//!
//! The differences from FMI 2.0 that matter at the ABI: `fmi3Boolean` is C's `bool` (one byte),
//! not an `int`; the logger is not variadic and gets no instance name; value references are
//! `uint32_t`; every get/set takes the number of values besides the number of references (arrays).
#![allow(non_camel_case_types, non_upper_case_globals, non_snake_case)]

use std::ffi::{c_char, c_int, c_void};

pub type fmi3Instance = *mut c_void;
pub type fmi3InstanceEnvironment = *mut c_void;
pub type fmi3FMUState = *mut c_void;
pub type fmi3ValueReference = u32;
pub type fmi3Float32 = f32;
pub type fmi3Float64 = f64;
pub type fmi3Int8 = i8;
pub type fmi3UInt8 = u8;
pub type fmi3Int16 = i16;
pub type fmi3UInt16 = u16;
pub type fmi3Int32 = i32;
pub type fmi3UInt32 = u32;
pub type fmi3Int64 = i64;
pub type fmi3UInt64 = u64;
/// C `bool`: a C caller passes only 0 or 1 (a `_Bool` holds nothing else).
pub type fmi3Boolean = bool;
pub type fmi3Char = c_char;
pub type fmi3String = *const fmi3Char;
pub type fmi3Byte = u8;
pub type fmi3Binary = *const fmi3Byte;
pub type fmi3Clock = bool;

pub const fmi3True: fmi3Boolean = true;
pub const fmi3False: fmi3Boolean = false;
pub const fmi3ClockActive: fmi3Clock = true;
pub const fmi3ClockInactive: fmi3Clock = false;

/// `fmi3Status`: a C `int` (the enum's size), not a Rust enum, so that a value outside 0..=4
/// from a foreign FMU is a value to check, not undefined behaviour. The constants are used like
/// enum variants, also in patterns.
#[repr(transparent)]
#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct fmi3Status(pub c_int);

impl fmi3Status {
    pub const fmi3OK: fmi3Status = fmi3Status(0);
    pub const fmi3Warning: fmi3Status = fmi3Status(1);
    pub const fmi3Discard: fmi3Status = fmi3Status(2);
    pub const fmi3Error: fmi3Status = fmi3Status(3);
    pub const fmi3Fatal: fmi3Status = fmi3Status(4);

    /// The status from a raw C integer; anything out of range is treated as `fmi3Fatal`.
    pub fn from_raw(raw: c_int) -> fmi3Status {
        if (0..=4).contains(&raw) {
            fmi3Status(raw)
        } else {
            fmi3Status::fmi3Fatal
        }
    }

    /// The standard's name, as loggers print it.
    pub fn name(self) -> &'static str {
        match self {
            fmi3Status::fmi3OK => "fmi3OK",
            fmi3Status::fmi3Warning => "fmi3Warning",
            fmi3Status::fmi3Discard => "fmi3Discard",
            fmi3Status::fmi3Error => "fmi3Error",
            fmi3Status::fmi3Fatal => "fmi3Fatal",
            _ => "(not an fmi3Status)",
        }
    }
}

impl std::fmt::Debug for fmi3Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.name() {
            "(not an fmi3Status)" => write!(f, "fmi3Status({})", self.0),
            name => f.write_str(name),
        }
    }
}

/// `fmi3DependencyKind` (written by fmi3GetVariableDependencies): a C `int`, as [`fmi3Status`].
#[repr(transparent)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct fmi3DependencyKind(pub c_int);

impl fmi3DependencyKind {
    pub const fmi3Independent: fmi3DependencyKind = fmi3DependencyKind(0);
    pub const fmi3Constant: fmi3DependencyKind = fmi3DependencyKind(1);
    pub const fmi3Fixed: fmi3DependencyKind = fmi3DependencyKind(2);
    pub const fmi3Tunable: fmi3DependencyKind = fmi3DependencyKind(3);
    pub const fmi3Discrete: fmi3DependencyKind = fmi3DependencyKind(4);
    pub const fmi3Dependent: fmi3DependencyKind = fmi3DependencyKind(5);
}

/// `fmi3IntervalQualifier` (written by fmi3GetInterval*): a C `int`, as [`fmi3Status`].
#[repr(transparent)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct fmi3IntervalQualifier(pub c_int);

impl fmi3IntervalQualifier {
    pub const fmi3IntervalNotYetKnown: fmi3IntervalQualifier = fmi3IntervalQualifier(0);
    pub const fmi3IntervalUnchanged: fmi3IntervalQualifier = fmi3IntervalQualifier(1);
    pub const fmi3IntervalChanged: fmi3IntervalQualifier = fmi3IntervalQualifier(2);
}

/// `fmi3LogMessageCallback`: `void (*)(instanceEnvironment, status, category, message)`; not
/// variadic, and the message is plain text (no printf format).
pub type fmi3LogMessageCallback =
    Option<unsafe extern "C" fn(fmi3InstanceEnvironment, fmi3Status, fmi3String, fmi3String)>;
pub type fmi3ClockUpdateCallback = Option<unsafe extern "C" fn(fmi3InstanceEnvironment)>;
pub type fmi3IntermediateUpdateCallback = Option<
    unsafe extern "C" fn(
        fmi3InstanceEnvironment,
        fmi3Float64,
        fmi3Boolean,
        fmi3Boolean,
        fmi3Boolean,
        fmi3Boolean,
        *mut fmi3Boolean,
        *mut fmi3Float64,
    ),
>;
pub type fmi3LockPreemptionCallback = Option<unsafe extern "C" fn()>;
pub type fmi3UnlockPreemptionCallback = Option<unsafe extern "C" fn()>;

// The function-pointer types of `fmi3FunctionTypes.h`, one per function, in the header's order.
// An importer resolves symbols to these types; the exporter's definitions must match them.
pub type fmi3GetVersionTYPE = unsafe extern "C" fn() -> *const c_char;
pub type fmi3SetDebugLoggingTYPE =
    unsafe extern "C" fn(fmi3Instance, fmi3Boolean, usize, *const fmi3String) -> fmi3Status;
pub type fmi3InstantiateModelExchangeTYPE = unsafe extern "C" fn(
    fmi3String,
    fmi3String,
    fmi3String,
    fmi3Boolean,
    fmi3Boolean,
    fmi3InstanceEnvironment,
    fmi3LogMessageCallback,
) -> fmi3Instance;
pub type fmi3InstantiateCoSimulationTYPE = unsafe extern "C" fn(
    fmi3String,
    fmi3String,
    fmi3String,
    fmi3Boolean,
    fmi3Boolean,
    fmi3Boolean,
    fmi3Boolean,
    *const fmi3ValueReference,
    usize,
    fmi3InstanceEnvironment,
    fmi3LogMessageCallback,
    fmi3IntermediateUpdateCallback,
) -> fmi3Instance;
pub type fmi3InstantiateScheduledExecutionTYPE = unsafe extern "C" fn(
    fmi3String,
    fmi3String,
    fmi3String,
    fmi3Boolean,
    fmi3Boolean,
    fmi3InstanceEnvironment,
    fmi3LogMessageCallback,
    fmi3ClockUpdateCallback,
    fmi3LockPreemptionCallback,
    fmi3UnlockPreemptionCallback,
) -> fmi3Instance;
pub type fmi3FreeInstanceTYPE = unsafe extern "C" fn(fmi3Instance);
pub type fmi3EnterInitializationModeTYPE = unsafe extern "C" fn(
    fmi3Instance,
    fmi3Boolean,
    fmi3Float64,
    fmi3Float64,
    fmi3Boolean,
    fmi3Float64,
) -> fmi3Status;
pub type fmi3ExitInitializationModeTYPE = unsafe extern "C" fn(fmi3Instance) -> fmi3Status;
pub type fmi3EnterEventModeTYPE = unsafe extern "C" fn(fmi3Instance) -> fmi3Status;
pub type fmi3TerminateTYPE = unsafe extern "C" fn(fmi3Instance) -> fmi3Status;
pub type fmi3ResetTYPE = unsafe extern "C" fn(fmi3Instance) -> fmi3Status;
/// `fmi3Get<Type>TYPE` and `fmi3Set<Type>TYPE` for the value types whose get and set pass one
/// array of values and its length: all but Binary and Clock, which are written out below.
macro_rules! get_set_types {
    ($($get:ident, $set:ident: $t:ty;)*) => {$(
        pub type $get = unsafe extern "C" fn(
            fmi3Instance,
            *const fmi3ValueReference,
            usize,
            *mut $t,
            usize,
        ) -> fmi3Status;
        pub type $set = unsafe extern "C" fn(
            fmi3Instance,
            *const fmi3ValueReference,
            usize,
            *const $t,
            usize,
        ) -> fmi3Status;
    )*};
}
get_set_types! {
    fmi3GetFloat32TYPE, fmi3SetFloat32TYPE: fmi3Float32;
    fmi3GetFloat64TYPE, fmi3SetFloat64TYPE: fmi3Float64;
    fmi3GetInt8TYPE, fmi3SetInt8TYPE: fmi3Int8;
    fmi3GetUInt8TYPE, fmi3SetUInt8TYPE: fmi3UInt8;
    fmi3GetInt16TYPE, fmi3SetInt16TYPE: fmi3Int16;
    fmi3GetUInt16TYPE, fmi3SetUInt16TYPE: fmi3UInt16;
    fmi3GetInt32TYPE, fmi3SetInt32TYPE: fmi3Int32;
    fmi3GetUInt32TYPE, fmi3SetUInt32TYPE: fmi3UInt32;
    fmi3GetInt64TYPE, fmi3SetInt64TYPE: fmi3Int64;
    fmi3GetUInt64TYPE, fmi3SetUInt64TYPE: fmi3UInt64;
    fmi3GetBooleanTYPE, fmi3SetBooleanTYPE: fmi3Boolean;
    fmi3GetStringTYPE, fmi3SetStringTYPE: fmi3String;
}
pub type fmi3GetBinaryTYPE = unsafe extern "C" fn(
    fmi3Instance,
    *const fmi3ValueReference,
    usize,
    *mut usize,
    *mut fmi3Binary,
    usize,
) -> fmi3Status;
pub type fmi3GetClockTYPE = unsafe extern "C" fn(
    fmi3Instance,
    *const fmi3ValueReference,
    usize,
    *mut fmi3Clock,
) -> fmi3Status;
pub type fmi3SetBinaryTYPE = unsafe extern "C" fn(
    fmi3Instance,
    *const fmi3ValueReference,
    usize,
    *const usize,
    *const fmi3Binary,
    usize,
) -> fmi3Status;
pub type fmi3SetClockTYPE = unsafe extern "C" fn(
    fmi3Instance,
    *const fmi3ValueReference,
    usize,
    *const fmi3Clock,
) -> fmi3Status;
pub type fmi3GetNumberOfVariableDependenciesTYPE =
    unsafe extern "C" fn(fmi3Instance, fmi3ValueReference, *mut usize) -> fmi3Status;
pub type fmi3GetVariableDependenciesTYPE = unsafe extern "C" fn(
    fmi3Instance,
    fmi3ValueReference,
    *mut usize,
    *mut fmi3ValueReference,
    *mut usize,
    *mut fmi3DependencyKind,
    usize,
) -> fmi3Status;
pub type fmi3GetFMUStateTYPE = unsafe extern "C" fn(fmi3Instance, *mut fmi3FMUState) -> fmi3Status;
pub type fmi3SetFMUStateTYPE = unsafe extern "C" fn(fmi3Instance, fmi3FMUState) -> fmi3Status;
pub type fmi3FreeFMUStateTYPE = unsafe extern "C" fn(fmi3Instance, *mut fmi3FMUState) -> fmi3Status;
pub type fmi3SerializedFMUStateSizeTYPE =
    unsafe extern "C" fn(fmi3Instance, fmi3FMUState, *mut usize) -> fmi3Status;
pub type fmi3SerializeFMUStateTYPE =
    unsafe extern "C" fn(fmi3Instance, fmi3FMUState, *mut fmi3Byte, usize) -> fmi3Status;
pub type fmi3DeserializeFMUStateTYPE =
    unsafe extern "C" fn(fmi3Instance, *const fmi3Byte, usize, *mut fmi3FMUState) -> fmi3Status;
pub type fmi3GetDirectionalDerivativeTYPE = unsafe extern "C" fn(
    fmi3Instance,
    *const fmi3ValueReference,
    usize,
    *const fmi3ValueReference,
    usize,
    *const fmi3Float64,
    usize,
    *mut fmi3Float64,
    usize,
) -> fmi3Status;
pub type fmi3GetAdjointDerivativeTYPE = unsafe extern "C" fn(
    fmi3Instance,
    *const fmi3ValueReference,
    usize,
    *const fmi3ValueReference,
    usize,
    *const fmi3Float64,
    usize,
    *mut fmi3Float64,
    usize,
) -> fmi3Status;
pub type fmi3EnterConfigurationModeTYPE = unsafe extern "C" fn(fmi3Instance) -> fmi3Status;
pub type fmi3ExitConfigurationModeTYPE = unsafe extern "C" fn(fmi3Instance) -> fmi3Status;
pub type fmi3GetIntervalDecimalTYPE = unsafe extern "C" fn(
    fmi3Instance,
    *const fmi3ValueReference,
    usize,
    *mut fmi3Float64,
    *mut fmi3IntervalQualifier,
) -> fmi3Status;
pub type fmi3GetIntervalFractionTYPE = unsafe extern "C" fn(
    fmi3Instance,
    *const fmi3ValueReference,
    usize,
    *mut fmi3UInt64,
    *mut fmi3UInt64,
    *mut fmi3IntervalQualifier,
) -> fmi3Status;
pub type fmi3GetShiftDecimalTYPE = unsafe extern "C" fn(
    fmi3Instance,
    *const fmi3ValueReference,
    usize,
    *mut fmi3Float64,
) -> fmi3Status;
pub type fmi3GetShiftFractionTYPE = unsafe extern "C" fn(
    fmi3Instance,
    *const fmi3ValueReference,
    usize,
    *mut fmi3UInt64,
    *mut fmi3UInt64,
) -> fmi3Status;
pub type fmi3SetIntervalDecimalTYPE = unsafe extern "C" fn(
    fmi3Instance,
    *const fmi3ValueReference,
    usize,
    *const fmi3Float64,
) -> fmi3Status;
pub type fmi3SetIntervalFractionTYPE = unsafe extern "C" fn(
    fmi3Instance,
    *const fmi3ValueReference,
    usize,
    *const fmi3UInt64,
    *const fmi3UInt64,
) -> fmi3Status;
pub type fmi3SetShiftDecimalTYPE = unsafe extern "C" fn(
    fmi3Instance,
    *const fmi3ValueReference,
    usize,
    *const fmi3Float64,
) -> fmi3Status;
pub type fmi3SetShiftFractionTYPE = unsafe extern "C" fn(
    fmi3Instance,
    *const fmi3ValueReference,
    usize,
    *const fmi3UInt64,
    *const fmi3UInt64,
) -> fmi3Status;
pub type fmi3EvaluateDiscreteStatesTYPE = unsafe extern "C" fn(fmi3Instance) -> fmi3Status;
pub type fmi3UpdateDiscreteStatesTYPE = unsafe extern "C" fn(
    fmi3Instance,
    *mut fmi3Boolean,
    *mut fmi3Boolean,
    *mut fmi3Boolean,
    *mut fmi3Boolean,
    *mut fmi3Boolean,
    *mut fmi3Float64,
) -> fmi3Status;
pub type fmi3EnterContinuousTimeModeTYPE = unsafe extern "C" fn(fmi3Instance) -> fmi3Status;
pub type fmi3CompletedIntegratorStepTYPE = unsafe extern "C" fn(
    fmi3Instance,
    fmi3Boolean,
    *mut fmi3Boolean,
    *mut fmi3Boolean,
) -> fmi3Status;
pub type fmi3SetTimeTYPE = unsafe extern "C" fn(fmi3Instance, fmi3Float64) -> fmi3Status;
pub type fmi3SetContinuousStatesTYPE =
    unsafe extern "C" fn(fmi3Instance, *const fmi3Float64, usize) -> fmi3Status;
pub type fmi3GetContinuousStateDerivativesTYPE =
    unsafe extern "C" fn(fmi3Instance, *mut fmi3Float64, usize) -> fmi3Status;
pub type fmi3GetEventIndicatorsTYPE =
    unsafe extern "C" fn(fmi3Instance, *mut fmi3Float64, usize) -> fmi3Status;
pub type fmi3GetContinuousStatesTYPE =
    unsafe extern "C" fn(fmi3Instance, *mut fmi3Float64, usize) -> fmi3Status;
pub type fmi3GetNominalsOfContinuousStatesTYPE =
    unsafe extern "C" fn(fmi3Instance, *mut fmi3Float64, usize) -> fmi3Status;
pub type fmi3GetNumberOfEventIndicatorsTYPE =
    unsafe extern "C" fn(fmi3Instance, *mut usize) -> fmi3Status;
pub type fmi3GetNumberOfContinuousStatesTYPE =
    unsafe extern "C" fn(fmi3Instance, *mut usize) -> fmi3Status;
pub type fmi3EnterStepModeTYPE = unsafe extern "C" fn(fmi3Instance) -> fmi3Status;
pub type fmi3GetOutputDerivativesTYPE = unsafe extern "C" fn(
    fmi3Instance,
    *const fmi3ValueReference,
    usize,
    *const fmi3Int32,
    *mut fmi3Float64,
    usize,
) -> fmi3Status;
pub type fmi3DoStepTYPE = unsafe extern "C" fn(
    fmi3Instance,
    fmi3Float64,
    fmi3Float64,
    fmi3Boolean,
    *mut fmi3Boolean,
    *mut fmi3Boolean,
    *mut fmi3Boolean,
    *mut fmi3Float64,
) -> fmi3Status;
pub type fmi3ActivateModelPartitionTYPE =
    unsafe extern "C" fn(fmi3Instance, fmi3ValueReference, fmi3Float64) -> fmi3Status;

/// The 75 functions of `fmi3Functions.h`, in the order of the header. An FMU exports all of
/// them, whatever its interface types and capabilities (FMI 3.0, section 2.2.1).
pub const FUNCTION_NAMES: [&str; 75] = [
    "fmi3GetVersion",
    "fmi3SetDebugLogging",
    "fmi3InstantiateModelExchange",
    "fmi3InstantiateCoSimulation",
    "fmi3InstantiateScheduledExecution",
    "fmi3FreeInstance",
    "fmi3EnterInitializationMode",
    "fmi3ExitInitializationMode",
    "fmi3EnterEventMode",
    "fmi3Terminate",
    "fmi3Reset",
    "fmi3GetFloat32",
    "fmi3GetFloat64",
    "fmi3GetInt8",
    "fmi3GetUInt8",
    "fmi3GetInt16",
    "fmi3GetUInt16",
    "fmi3GetInt32",
    "fmi3GetUInt32",
    "fmi3GetInt64",
    "fmi3GetUInt64",
    "fmi3GetBoolean",
    "fmi3GetString",
    "fmi3GetBinary",
    "fmi3GetClock",
    "fmi3SetFloat32",
    "fmi3SetFloat64",
    "fmi3SetInt8",
    "fmi3SetUInt8",
    "fmi3SetInt16",
    "fmi3SetUInt16",
    "fmi3SetInt32",
    "fmi3SetUInt32",
    "fmi3SetInt64",
    "fmi3SetUInt64",
    "fmi3SetBoolean",
    "fmi3SetString",
    "fmi3SetBinary",
    "fmi3SetClock",
    "fmi3GetNumberOfVariableDependencies",
    "fmi3GetVariableDependencies",
    "fmi3GetFMUState",
    "fmi3SetFMUState",
    "fmi3FreeFMUState",
    "fmi3SerializedFMUStateSize",
    "fmi3SerializeFMUState",
    "fmi3DeserializeFMUState",
    "fmi3GetDirectionalDerivative",
    "fmi3GetAdjointDerivative",
    "fmi3EnterConfigurationMode",
    "fmi3ExitConfigurationMode",
    "fmi3GetIntervalDecimal",
    "fmi3GetIntervalFraction",
    "fmi3GetShiftDecimal",
    "fmi3GetShiftFraction",
    "fmi3SetIntervalDecimal",
    "fmi3SetIntervalFraction",
    "fmi3SetShiftDecimal",
    "fmi3SetShiftFraction",
    "fmi3EvaluateDiscreteStates",
    "fmi3UpdateDiscreteStates",
    "fmi3EnterContinuousTimeMode",
    "fmi3CompletedIntegratorStep",
    "fmi3SetTime",
    "fmi3SetContinuousStates",
    "fmi3GetContinuousStateDerivatives",
    "fmi3GetEventIndicators",
    "fmi3GetContinuousStates",
    "fmi3GetNominalsOfContinuousStates",
    "fmi3GetNumberOfEventIndicators",
    "fmi3GetNumberOfContinuousStates",
    "fmi3EnterStepMode",
    "fmi3GetOutputDerivatives",
    "fmi3DoStep",
    "fmi3ActivateModelPartition",
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_are_those_of_the_c_types() {
        assert_eq!(std::mem::size_of::<fmi3Boolean>(), 1);
        assert_eq!(
            std::mem::size_of::<fmi3Status>(),
            std::mem::size_of::<c_int>()
        );
        assert_eq!(std::mem::size_of::<fmi3ValueReference>(), 4);
        assert_eq!(
            std::mem::size_of::<fmi3LogMessageCallback>(),
            std::mem::size_of::<*const c_void>()
        );
    }

    #[test]
    fn out_of_range_statuses_are_fatal() {
        assert_eq!(fmi3Status::from_raw(3), fmi3Status::fmi3Error);
        assert_eq!(fmi3Status::from_raw(5), fmi3Status::fmi3Fatal);
        assert_eq!(fmi3Status::from_raw(-1), fmi3Status::fmi3Fatal);
        assert_eq!(format!("{:?}", fmi3Status(7)), "fmi3Status(7)");
    }

    #[test]
    fn function_names_are_unique_fmi3_names() {
        let mut names = FUNCTION_NAMES.to_vec();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), FUNCTION_NAMES.len());
        assert!(FUNCTION_NAMES.iter().all(|n| n.starts_with("fmi3")));
    }
}
