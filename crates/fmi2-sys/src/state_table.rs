//! The state table of FMI 2.0 Co-Simulation (FMI 2.0.4, section 4.2.4, "functions that can be
//! called in a state"), written from the standard: in which states an importer may call each of
//! the 34 functions. It is the tests' one oracle of the state machine (the conformance suites
//! and the random call sequences); the exporter's glue (`crates/fmi2-export`) implements the
//! same rules in its own code and never reads this table, so the tests check one against the
//! other.
//!
//! Footnoted cells (a Get in stepFailed, stepCanceled or error "for debugging", a Set as the
//! variable's causality and variability allow) count as allowed. `fmi2Instantiate` is a
//! start/end function: calling it while *another* instance is in a state is always allowed.

/// The states, one bit each, in the standard's column order.
pub const INSTANTIATED: u8 = 1;
pub const INITIALIZATION_MODE: u8 = 2;
pub const STEP_COMPLETE: u8 = 4;
pub const STEP_IN_PROGRESS: u8 = 8;
pub const STEP_FAILED: u8 = 16;
pub const STEP_CANCELED: u8 = 32;
pub const TERMINATED: u8 = 64;
pub const ERROR: u8 = 128;
/// Every state.
pub const ANY: u8 = 0xff;

const GET: u8 =
    INITIALIZATION_MODE | STEP_COMPLETE | STEP_FAILED | STEP_CANCELED | TERMINATED | ERROR;
const SET: u8 = INSTANTIATED | INITIALIZATION_MODE | STEP_COMPLETE;
const STATUS: u8 = STEP_COMPLETE | STEP_IN_PROGRESS | STEP_FAILED | TERMINATED;

/// `(function, the states it may be called in)`, in the order of [`crate::FUNCTION_NAMES`].
pub const CO_SIMULATION: [(&str, u8); 34] = [
    ("fmi2GetTypesPlatform", ANY),
    ("fmi2GetVersion", ANY),
    ("fmi2SetDebugLogging", ANY),
    ("fmi2Instantiate", ANY),
    ("fmi2FreeInstance", ANY & !STEP_IN_PROGRESS),
    ("fmi2SetupExperiment", INSTANTIATED),
    ("fmi2EnterInitializationMode", INSTANTIATED),
    ("fmi2ExitInitializationMode", INITIALIZATION_MODE),
    ("fmi2Terminate", STEP_COMPLETE | STEP_FAILED),
    ("fmi2Reset", ANY & !STEP_IN_PROGRESS),
    ("fmi2GetReal", GET),
    ("fmi2GetInteger", GET),
    ("fmi2GetBoolean", GET),
    ("fmi2GetString", GET),
    ("fmi2SetReal", SET),
    ("fmi2SetInteger", SET),
    ("fmi2SetBoolean", SET),
    ("fmi2SetString", SET),
    ("fmi2GetFMUstate", ANY & !STEP_IN_PROGRESS),
    ("fmi2SetFMUstate", ANY & !STEP_IN_PROGRESS),
    ("fmi2FreeFMUstate", ANY & !STEP_IN_PROGRESS),
    ("fmi2SerializedFMUstateSize", ANY & !STEP_IN_PROGRESS),
    ("fmi2SerializeFMUstate", ANY & !STEP_IN_PROGRESS),
    ("fmi2DeSerializeFMUstate", ANY & !STEP_IN_PROGRESS),
    ("fmi2GetDirectionalDerivative", GET),
    ("fmi2SetRealInputDerivatives", SET),
    (
        "fmi2GetRealOutputDerivatives",
        STEP_COMPLETE | STEP_FAILED | STEP_CANCELED | TERMINATED | ERROR,
    ),
    ("fmi2DoStep", STEP_COMPLETE),
    ("fmi2CancelStep", STEP_IN_PROGRESS),
    ("fmi2GetStatus", STATUS),
    ("fmi2GetRealStatus", STATUS),
    ("fmi2GetIntegerStatus", STATUS),
    ("fmi2GetBooleanStatus", STATUS),
    ("fmi2GetStringStatus", STATUS),
];

/// The states `function` may be called in; a name that is no Co-Simulation function is a
/// compile-time error where the call is in a constant, and a panic otherwise.
pub const fn allowed(function: &str) -> u8 {
    let mut k = 0;
    while k < CO_SIMULATION.len() {
        if eq(CO_SIMULATION[k].0, function) {
            return CO_SIMULATION[k].1;
        }
        k += 1;
    }
    panic!("not an FMI 2.0 Co-Simulation function")
}

/// `a == b`, in a `const fn`.
const fn eq(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() != b.len() {
        return false;
    }
    let mut k = 0;
    while k < a.len() {
        if a[k] != b[k] {
            return false;
        }
        k += 1;
    }
    true
}

/// The state after an allowed call of `function` in state `from` that returns fmi2OK (the
/// transitions of the standard's state machine; every other function leaves the state).
pub fn transition(function: &str, from: u8) -> u8 {
    match function {
        "fmi2EnterInitializationMode" => INITIALIZATION_MODE,
        "fmi2ExitInitializationMode" => STEP_COMPLETE,
        "fmi2Terminate" => TERMINATED,
        "fmi2Reset" => INSTANTIATED,
        _ => from,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_has_every_function_once_in_the_headers_order() {
        let names: Vec<&str> = CO_SIMULATION.iter().map(|(n, _)| *n).collect();
        assert_eq!(names, crate::FUNCTION_NAMES);
        assert_eq!(allowed("fmi2DoStep"), STEP_COMPLETE);
        assert_eq!(
            allowed("fmi2GetReal") & INSTANTIATED,
            0,
            "no Get before initialization"
        );
        assert_eq!(transition("fmi2Reset", TERMINATED), INSTANTIATED);
        assert_eq!(transition("fmi2GetReal", TERMINATED), TERMINATED);
    }
}
