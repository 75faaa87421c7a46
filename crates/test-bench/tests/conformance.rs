//! FMI 2.0 Co-Simulation conformance of all three FMUs of the bench (VehicleBody, DriveCycle,
//! Driver), driven by each FMU's modelDescription.xml as the loader reads it (no variable is
//! named here), through our loader (`fmi2-loader`; raw calls through `Instance::with_raw` where
//! the typed API cannot make a wrong call).
//!
//! 1. The standard's table (FMI 2.0.4, section 4.2.4): every Co-Simulation function in every
//!    state. Allowed calls return fmi2OK (the status queries may say fmi2Discard for a kind a
//!    synchronous slave has no value for) and move to the standard's next state; forbidden ones
//!    return fmi2Error, log why, change nothing (the serialized state is byte-identical), and
//!    the instance goes on.
//! 2. The *error* state: the glue refuses a bad call without entering it (a refused call
//!    changes nothing), so the column is checked as what it promises: after an fmi2Error, the
//!    functions the standard still allows (get for debugging, the FMU state functions, reset,
//!    free) work, and so does the rest of a normal life.
//! 3. NULL and empty arrays, unknown value references and references of another type.
//! 4. Setting each variable in each state by its causality, variability and initial.
//! 5. Non-finite values refused; out-of-range inputs clipped, with one warning per variable
//!    and run; out-of-range parameters refused.
//! 6. FMU states: get/set and serialize/deserialize (into another instance too) continue bit
//!    for bit; corrupted or truncated states are refused; fmi2Reset equals a fresh instance.
//! 7. A random sequence of calls per FMU (proptest; more cases with `VB_LONG_TESTS=1`): every
//!    call's status is the table's, every output finite, and a replay from a saved state is
//!    bit-identical.
//!
//! States *stepInProgress*, *stepFailed* and *stepCanceled* cannot be reached: the FMUs are
//! synchronous (`canRunAsynchronuously="false"`) and a step returns fmi2OK or fmi2Error.

mod common;

use std::ffi::{CString, c_char};
use std::ptr::{null, null_mut};

use common::{each, snapshot};
use fmi2_loader::{Causality, Error, Fmu, Initial, Instance, Value, Variability, VariableType};
use fmi2_sys::{fmi2FMUstate, fmi2Status, fmi2StatusKind, fmi2ValueReference};
use proptest::prelude::*;

const OK: fmi2Status = fmi2Status::fmi2OK;
const WARNING: fmi2Status = fmi2Status::fmi2Warning;
const DISCARD: fmi2Status = fmi2Status::fmi2Discard;
const ERROR: fmi2Status = fmi2Status::fmi2Error;

/// The states a synchronous FMU can be driven into, plus *error* (see the module's notes).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum St {
    Instantiated,
    Init,
    StepComplete,
    Terminated,
    Error,
}

const REACHABLE: [St; 4] = [St::Instantiated, St::Init, St::StepComplete, St::Terminated];

use St::{Error as Err_, Init, Instantiated as Inst, StepComplete as Done, Terminated as Term};

/// The bit of state `s` in the standard's table for Co-Simulation (FMI 2.0.4, 4.2.4; the tests'
/// one oracle, `fmi2_sys::state_table`).
fn bit(s: St) -> u8 {
    use fmi2_sys::state_table as table;
    match s {
        Inst => table::INSTANTIATED,
        Init => table::INITIALIZATION_MODE,
        Done => table::STEP_COMPLETE,
        Term => table::TERMINATED,
        Err_ => table::ERROR,
    }
}

/// Whether the table lets `function` be called in state `s`.
fn standard(function: &str, s: St) -> bool {
    fmi2_sys::state_table::allowed(function) & bit(s) != 0
}

/// The functions called on a live instance: the standard's 34 (`fmi2_sys::FUNCTION_NAMES`)
/// but fmi2Instantiate, fmi2FreeInstance, fmi2GetVersion and fmi2GetTypesPlatform, which are
/// checked on their own.
fn functions() -> Vec<&'static str> {
    const OWN: [&str; 4] = [
        "fmi2GetTypesPlatform",
        "fmi2GetVersion",
        "fmi2Instantiate",
        "fmi2FreeInstance",
    ];
    fmi2_sys::FUNCTION_NAMES
        .into_iter()
        .filter(|f| !OWN.contains(f))
        .collect()
}

/// Functions whose capability the model description denies: refused in every state.
fn denied(fmu: &Fmu) -> Vec<&'static str> {
    let cs = fmu.model_description().co_simulation.as_ref();
    fmi2_loader::Fmi2Functions::not_declared(cs.expect("a CS FMU"))
}

/// The status an allowed call returns.
fn allowed_status(function: &str, status: fmi2Status) -> bool {
    match function {
        // "fmi2Discard is returned also if the slave is not able to return the required
        // status information" (no asynchronous step: no pending status, no string status).
        "fmi2GetStatus" | "fmi2GetIntegerStatus" | "fmi2GetStringStatus" => {
            status == OK || status == DISCARD
        }
        _ => status == OK,
    }
}

fn next_state(function: &str, from: St) -> St {
    let to = fmi2_sys::state_table::transition(function, bit(from));
    [Inst, Init, Done, Term, Err_]
        .into_iter()
        .find(|s| bit(*s) == to)
        .expect("a transition of the table ends in one of the five states")
}

/// The status of a loader call (`Ok`: fmi2OK or fmi2Warning as the FMU said).
fn status<T>(r: Result<T, Error>) -> fmi2Status {
    match r {
        Ok(_) => OK,
        Err(Error::Fmi(e)) => e.status,
        Err(e) => panic!("not an FMI status: {e}"),
    }
}

// --- The model description's variables --------------------------------------------------------

/// `(value reference, start)` of the variables accessed as `ty` (Enumerations as Integer) that
/// the standard lets a master set in `s`: before and during initialization, inputs and
/// variables with `initial="exact"` or `"approx"` that are not constant; in stepComplete,
/// inputs and tunable parameters.
fn settable(inst: &Instance, ty: VariableType, s: St) -> Vec<(u32, Value)> {
    inst.model_description()
        .model_variables
        .iter()
        .filter(|v| v.variable_type().access_type() == ty)
        .filter(|v| may_set(v.causality, v.variability, v.initial, s))
        .map(|v| {
            (
                v.value_reference,
                v.start().expect("a settable variable has a start"),
            )
        })
        .collect()
}

/// The standard's rule (FMI 2.0.4, 4.2.4, footnotes of the table, and 2.2.7's `initial`).
fn may_set(c: Causality, var: Variability, initial: Option<Initial>, s: St) -> bool {
    // A parameter's default `initial` is exact; an input has none.
    let initial = initial.or((c == Causality::Parameter).then_some(Initial::Exact));
    let not_constant = var != Variability::Constant;
    match s {
        Inst => {
            c == Causality::Input
                || (not_constant && matches!(initial, Some(Initial::Exact | Initial::Approx)))
        }
        Init => c == Causality::Input || (not_constant && initial == Some(Initial::Exact)),
        Done => c == Causality::Input || (c == Causality::Parameter && var == Variability::Tunable),
        Term | Err_ => false,
    }
}

/// Value references of every variable accessed as `ty`.
fn all_of(inst: &Instance, ty: VariableType) -> Vec<u32> {
    inst.model_description()
        .model_variables
        .iter()
        .filter(|v| v.variable_type().access_type() == ty)
        .map(|v| v.value_reference)
        .collect()
}

/// A value reference that no variable accessed as `ty` has: one of another type if the FMU
/// has one (a wrong type), else an unused number.
fn not_of(inst: &Instance, ty: VariableType) -> u32 {
    let mine = all_of(inst, ty);
    inst.model_description()
        .model_variables
        .iter()
        .map(|v| v.value_reference)
        .find(|r| !mine.contains(r))
        .unwrap_or_else(|| mine.iter().max().map_or(0, |m| m + 1000))
}

fn real_inputs(inst: &Instance) -> Vec<(u32, f64, Option<f64>, Option<f64>)> {
    inst.model_description()
        .model_variables
        .iter()
        .filter(|v| v.causality == Causality::Input && v.variable_type() == VariableType::Real)
        .map(|v| {
            let r = |x: Option<Value>| match x {
                Some(Value::Real(x)) => Some(x),
                _ => None,
            };
            (
                v.value_reference,
                r(v.start()).expect("an input has a start"),
                r(v.min()),
                r(v.max()),
            )
        })
        .collect()
}

fn set_values(inst: &mut Instance, vals: &[(u32, Value)]) -> fmi2Status {
    let mut worst = OK;
    for (r, v) in vals {
        let st = match v {
            Value::Real(x) => status(inst.set_real(&[*r], &[*x])),
            Value::Integer(x) => status(inst.set_integer(&[*r], &[*x])),
            Value::Boolean(x) => status(inst.set_boolean(&[*r], &[*x])),
            Value::String(x) => status(inst.set_string(&[*r], &[x.as_str()])),
        };
        if st != OK {
            worst = st;
        }
    }
    worst
}

// --- Driving an instance ---------------------------------------------------------------------

const T0: f64 = 0.0;
const H: f64 = 0.5;

/// A fresh instance in `s` (the stepping states after one step of `H`).
fn drive(fmu: &Fmu, s: St) -> Instance {
    let mut inst = fmu.instantiate("conformance", false).expect("instantiate");
    if s != Inst {
        inst.setup_experiment(None, T0, None).unwrap();
        inst.enter_initialization_mode().unwrap();
    }
    if matches!(s, Done | Term) {
        inst.exit_initialization_mode().unwrap();
        inst.do_step(T0, H, true).unwrap();
    }
    if s == Term {
        inst.terminate().unwrap();
    }
    if s != Inst {
        // Bring the outputs up to date: equal snapshots then mean "nothing changed".
        let r = all_of(&inst, VariableType::Real);
        inst.get_real(&r).unwrap();
    }
    inst
}

fn time_of(s: St) -> f64 {
    if matches!(s, Done | Term) { T0 + H } else { T0 }
}

/// A fresh instance driven into `s` given to `refuse`, whose calls the FMU must all refuse: after
/// them the instance is unchanged (its [`snapshot`]) and goes on from `s` ([`go_on`]).
fn refusals(fmu: &Fmu, s: St, context: &str, refuse: impl FnOnce(&mut Instance)) {
    let mut inst = drive(fmu, s);
    let before = snapshot(&mut inst);
    refuse(&mut inst);
    assert_eq!(snapshot(&mut inst), before, "{context}: changed");
    go_on(&mut inst, s, context);
}

/// From `s`, the rest of a normal life; every call must succeed.
fn go_on(inst: &mut Instance, s: St, context: &str) {
    let mut s = s;
    if s == Term {
        inst.reset()
            .unwrap_or_else(|e| panic!("{context}: reset: {e}"));
        s = Inst;
    }
    if s == Inst {
        inst.setup_experiment(None, T0, None)
            .unwrap_or_else(|e| panic!("{context}: setup: {e}"));
        inst.enter_initialization_mode()
            .unwrap_or_else(|e| panic!("{context}: enter: {e}"));
        s = Init;
    }
    if s == Init {
        inst.exit_initialization_mode()
            .unwrap_or_else(|e| panic!("{context}: exit: {e}"));
    }
    let t = inst
        .get_real_status(fmi2StatusKind::fmi2LastSuccessfulTime)
        .unwrap_or_else(|e| panic!("{context}: time: {e}"));
    inst.do_step(t, 0.25, true)
        .unwrap_or_else(|e| panic!("{context}: cannot go on: {e}"));
    let r = all_of(inst, VariableType::Real);
    let out = inst.get_real(&r).unwrap();
    assert!(out.iter().all(|x| x.is_finite()), "{context}: {out:?}");
    inst.terminate()
        .unwrap_or_else(|e| panic!("{context}: terminate: {e}"));
}

/// Calls `function` on `inst` (in `s`) with valid arguments; returns its status.
fn call(inst: &mut Instance, s: St, function: &str) -> fmi2Status {
    let t = time_of(s);
    match function {
        "fmi2SetDebugLogging" => status(inst.set_debug_logging(false, &[])),
        "fmi2SetupExperiment" => status(inst.setup_experiment(None, T0, None)),
        "fmi2EnterInitializationMode" => status(inst.enter_initialization_mode()),
        "fmi2ExitInitializationMode" => status(inst.exit_initialization_mode()),
        "fmi2Terminate" => status(inst.terminate()),
        "fmi2Reset" => status(inst.reset()),
        "fmi2GetReal" => status(inst.get_real(&all_of(inst, VariableType::Real))),
        "fmi2GetInteger" => status(inst.get_integer(&all_of(inst, VariableType::Integer))),
        "fmi2GetBoolean" => status(inst.get_boolean(&all_of(inst, VariableType::Boolean))),
        "fmi2GetString" => status(inst.get_string(&all_of(inst, VariableType::String))),
        "fmi2SetReal" | "fmi2SetInteger" | "fmi2SetBoolean" | "fmi2SetString" => {
            let ty = match function {
                "fmi2SetReal" => VariableType::Real,
                "fmi2SetInteger" => VariableType::Integer,
                "fmi2SetBoolean" => VariableType::Boolean,
                _ => VariableType::String,
            };
            // The variables the state allows (in a state the table forbids, those settable
            // before initialization: the call is refused whatever the variable); none of the
            // type: an empty call, which the table governs all the same.
            let vals = if standard(function, s) {
                settable(inst, ty, s)
            } else {
                settable(inst, ty, Inst)
            };
            if vals.is_empty() {
                return empty_set(inst, ty);
            }
            set_values(inst, &vals)
        }
        "fmi2GetFMUstate" => status(inst.get_fmu_state()),
        "fmi2SetFMUstate"
        | "fmi2FreeFMUstate"
        | "fmi2SerializedFMUstateSize"
        | "fmi2SerializeFMUstate" => raw_state_call(inst, function),
        "fmi2DeSerializeFMUstate" => {
            let bytes = raw_serialized(inst);
            status(inst.deserialize_fmu_state(&bytes))
        }
        "fmi2GetDirectionalDerivative" => {
            let outs: Vec<u32> = outputs(inst);
            let ins: Vec<u32> = real_inputs(inst).iter().map(|i| i.0).collect();
            let (o, i) = (outs.first().copied(), ins.first().copied());
            match (o, i) {
                (Some(o), Some(i)) => status(inst.get_directional_derivative(&[o], &[i], &[1.0])),
                _ => status(inst.get_directional_derivative(&[], &[], &[])),
            }
        }
        "fmi2SetRealInputDerivatives" => {
            let ins: Vec<u32> = real_inputs(inst).iter().map(|i| i.0).take(1).collect();
            let n = ins.len();
            status(inst.set_real_input_derivatives(&ins, &vec![1; n], &vec![0.0; n]))
        }
        "fmi2GetRealOutputDerivatives" => {
            let outs: Vec<u32> = outputs(inst).into_iter().take(1).collect();
            let n = outs.len();
            status(inst.get_real_output_derivatives(&outs, &vec![1; n]))
        }
        "fmi2DoStep" => status(inst.do_step(t, 0.1, true)),
        "fmi2CancelStep" => status(inst.cancel_step()),
        "fmi2GetStatus" => status(inst.get_status(fmi2StatusKind::fmi2DoStepStatus)),
        "fmi2GetRealStatus" => status(inst.get_real_status(fmi2StatusKind::fmi2LastSuccessfulTime)),
        "fmi2GetIntegerStatus" => {
            status(inst.get_integer_status(fmi2StatusKind::fmi2LastSuccessfulTime))
        }
        "fmi2GetBooleanStatus" => status(inst.get_boolean_status(fmi2StatusKind::fmi2Terminated)),
        "fmi2GetStringStatus" => status(inst.get_string_status(fmi2StatusKind::fmi2PendingStatus)),
        other => panic!("no call for {other}"),
    }
}

fn outputs(inst: &Instance) -> Vec<u32> {
    inst.model_description()
        .value_references(Causality::Output, VariableType::Real)
}

/// A set of no variables of type `ty`, through the raw function (NULL arrays, count 0).
fn empty_set(inst: &mut Instance, ty: VariableType) -> fmi2Status {
    inst.with_raw(|f, c| {
        // SAFETY: a count of 0: the FMU reads no element.
        unsafe {
            match ty {
                VariableType::Real => (f.fmi2SetReal)(c, null(), 0, null()),
                VariableType::Integer => (f.fmi2SetInteger)(c, null(), 0, null()),
                VariableType::Boolean => (f.fmi2SetBoolean)(c, null(), 0, null()),
                _ => (f.fmi2SetString)(c, null(), 0, null()),
            }
        }
        .normalized()
    })
}

/// The serialized state through the raw functions (whatever the state: the FMU state
/// functions are allowed in all of them).
fn raw_serialized(inst: &mut Instance) -> Vec<u8> {
    inst.with_raw(|f, c| {
        let mut s: fmi2FMUstate = null_mut();
        // SAFETY: valid pointers; the state is freed below.
        unsafe {
            assert_eq!((f.fmi2GetFMUstate)(c, &mut s), OK);
            let mut n = 0usize;
            assert_eq!((f.fmi2SerializedFMUstateSize)(c, s, &mut n), OK);
            let mut bytes = vec![0u8; n];
            assert_eq!(
                (f.fmi2SerializeFMUstate)(c, s, bytes.as_mut_ptr().cast::<c_char>(), n),
                OK
            );
            assert_eq!((f.fmi2FreeFMUstate)(c, &mut s), OK);
            bytes
        }
    })
}

/// One of the FMU-state functions on a state taken just before, through the raw functions.
fn raw_state_call(inst: &mut Instance, function: &str) -> fmi2Status {
    inst.with_raw(|f, c| {
        let mut s: fmi2FMUstate = null_mut();
        // SAFETY: valid pointers; the state is freed before returning.
        unsafe {
            assert_eq!((f.fmi2GetFMUstate)(c, &mut s), OK);
            let mut n = 0usize;
            let st = match function {
                "fmi2SetFMUstate" => (f.fmi2SetFMUstate)(c, s),
                "fmi2SerializedFMUstateSize" => (f.fmi2SerializedFMUstateSize)(c, s, &mut n),
                "fmi2SerializeFMUstate" => {
                    assert_eq!((f.fmi2SerializedFMUstateSize)(c, s, &mut n), OK);
                    let mut bytes = vec![0u8; n];
                    (f.fmi2SerializeFMUstate)(c, s, bytes.as_mut_ptr().cast::<c_char>(), n)
                }
                "fmi2FreeFMUstate" => {
                    let st = (f.fmi2FreeFMUstate)(c, &mut s);
                    assert!(s.is_null(), "fmi2FreeFMUstate sets the pointer to NULL");
                    return st.normalized();
                }
                other => panic!("{other}"),
            };
            assert_eq!((f.fmi2FreeFMUstate)(c, &mut s), OK);
            st.normalized()
        }
    })
}

fn logged_error(inst: &Instance) -> bool {
    inst.log().iter().any(|m| m.category == "logStatusError")
}

// --- 1. The state table ----------------------------------------------------------------------

#[test]
fn every_function_in_every_state_follows_the_standard_table() {
    each(|name, fmu| {
        let denied = denied(fmu);
        let mut checked = 0;
        for s in REACHABLE {
            for function in functions() {
                let context = format!("{name}: {function} in {s:?}");
                let allowed = standard(function, s) && !denied.contains(&function);
                let mut inst = drive(fmu, s);
                let before = snapshot(&mut inst);
                inst.take_log();
                let st = call(&mut inst, s, function);
                if allowed {
                    assert!(allowed_status(function, st), "{context}: {st:?}");
                } else {
                    assert_eq!(st, ERROR, "{context}: a forbidden call");
                    assert!(logged_error(&inst), "{context}: refused without a reason");
                    assert_eq!(
                        snapshot(&mut inst),
                        before,
                        "{context}: refused, yet changed"
                    );
                }
                let after = if allowed { next_state(function, s) } else { s };
                go_on(&mut inst, after, &context);
                checked += 1;
            }
        }
        assert_eq!(checked, 4 * 30);
    });
}

#[test]
fn version_platform_instantiate_and_free() {
    each(|name, fmu| {
        assert_eq!(fmu.get_version(), "2.0", "{name}");
        assert_eq!(fmu.get_types_platform(), "default", "{name}");
        // Independent instances; a second one while the first is in every state.
        if fmu
            .model_description()
            .co_simulation
            .as_ref()
            .unwrap()
            .can_be_instantiated_only_once_per_process
        {
            return;
        }
        for s in REACHABLE {
            let mut a = drive(fmu, s);
            let before = snapshot(&mut a);
            let mut b = drive(fmu, Done);
            go_on(&mut b, Done, name);
            drop(b); // fmi2FreeInstance
            assert_eq!(
                snapshot(&mut a),
                before,
                "{name}: another instance changed it"
            );
            go_on(&mut a, s, name);
        }
        // fmi2FreeInstance(NULL) does nothing; fmi2Instantiate with a wrong GUID is NULL.
        // SAFETY: NULL is allowed.
        unsafe { (fmu.functions().fmi2FreeInstance)(null_mut()) };
        let f = fmu.functions();
        let env = fmi2_loader::CallbackEnvironment::new();
        let (iname, guid, uri) = (
            CString::new("wrong guid").unwrap(),
            CString::new("{00000000-0000-0000-0000-000000000000}").unwrap(),
            CString::new(fmu.resource_uri()).unwrap(),
        );
        // SAFETY: valid strings and callbacks that outlive the call.
        let c = unsafe {
            (f.fmi2Instantiate)(
                iname.as_ptr(),
                fmi2_sys::fmi2Type::fmi2CoSimulation,
                guid.as_ptr(),
                uri.as_ptr(),
                env.callbacks(),
                0,
                0,
            )
        };
        assert!(c.is_null(), "{name}: a wrong GUID was instantiated");
    });
}

// --- 2. The error state ----------------------------------------------------------------------

#[test]
fn after_an_error_the_error_columns_functions_work_and_nothing_changed() {
    each(|name, fmu| {
        for s in REACHABLE {
            let context = format!("{name}: after an fmi2Error in {s:?}");
            let mut inst = drive(fmu, s);
            let before = snapshot(&mut inst);
            // A bad argument in any state: a value reference no Real variable has.
            let bad = not_of(&inst, VariableType::Real);
            assert_eq!(status(inst.get_real(&[bad])), ERROR, "{context}");
            assert_eq!(snapshot(&mut inst), before, "{context}");
            for function in functions() {
                let in_error = standard(function, Err_)
                    && standard(function, s)
                    && !denied(fmu).contains(&function)
                    && function != "fmi2Reset";
                if in_error {
                    let st = call(&mut inst, s, function);
                    assert!(allowed_status(function, st), "{context}: {function} {st:?}");
                }
            }
            go_on(&mut inst, s, &context);
            // fmi2Reset from there: back to instantiated.
            let mut inst = drive(fmu, s);
            assert_eq!(status(inst.get_real(&[bad])), ERROR);
            inst.reset()
                .unwrap_or_else(|e| panic!("{context}: reset: {e}"));
            go_on(&mut inst, Inst, &context);
        }
    });
}

// --- 3. NULL, empty, unknown and wrong-type arguments ------------------------------------------

#[test]
fn null_and_empty_arrays() {
    each(|name, fmu| {
        for s in [Init, Done, Term] {
            let context = format!("{name} in {s:?}");
            refusals(fmu, s, &context, |inst| {
                let r = all_of(inst, VariableType::Real)[0];
                let st = inst.with_raw(|f, c| {
                    let mut x = 0.0;
                    let mut i = 0;
                    let mut p: fmi2_sys::fmi2String = null();
                    // SAFETY: every non-NULL pointer is valid for one element; the FMU must refuse
                    // a NULL array with a count > 0 before reading it.
                    unsafe {
                        [
                            // Empty: allowed (count 0, NULL arrays).
                            ((f.fmi2GetReal)(c, null(), 0, null_mut()), OK),
                            ((f.fmi2GetInteger)(c, null(), 0, null_mut()), OK),
                            ((f.fmi2GetBoolean)(c, null(), 0, null_mut()), OK),
                            ((f.fmi2GetString)(c, null(), 0, null_mut()), OK),
                            // NULL with a count: refused.
                            ((f.fmi2GetReal)(c, null(), 1, &mut x), ERROR),
                            ((f.fmi2GetReal)(c, &r, 1, null_mut()), ERROR),
                            ((f.fmi2GetInteger)(c, null(), 1, &mut i), ERROR),
                            ((f.fmi2GetBoolean)(c, null(), 1, &mut i), ERROR),
                            ((f.fmi2GetString)(c, null(), 1, &mut p), ERROR),
                            ((f.fmi2SetReal)(c, null(), 1, &x), ERROR),
                            ((f.fmi2SetReal)(c, &r, 1, null()), ERROR),
                            ((f.fmi2SetInteger)(c, null(), 1, &i), ERROR),
                            ((f.fmi2SetBoolean)(c, null(), 1, &i), ERROR),
                            ((f.fmi2SetString)(c, null(), 1, &p), ERROR),
                            ((f.fmi2SetDebugLogging)(c, 1, 1, null()), ERROR),
                            ((f.fmi2GetFMUstate)(c, null_mut()), ERROR),
                            (
                                (f.fmi2SerializedFMUstateSize)(c, null_mut(), null_mut()),
                                ERROR,
                            ),
                            ((f.fmi2DeSerializeFMUstate)(c, null(), 4, null_mut()), ERROR),
                            (
                                (f.fmi2GetRealStatus)(
                                    c,
                                    fmi2StatusKind::fmi2LastSuccessfulTime,
                                    null_mut(),
                                ),
                                ERROR,
                            ),
                            // A NULL component, for every function that takes one.
                            ((f.fmi2GetReal)(null_mut(), &r, 1, &mut x), ERROR),
                            ((f.fmi2SetReal)(null_mut(), &r, 1, &x), ERROR),
                            ((f.fmi2DoStep)(null_mut(), 0.0, 0.1, 1), ERROR),
                            ((f.fmi2Terminate)(null_mut()), ERROR),
                            ((f.fmi2Reset)(null_mut()), ERROR),
                            (
                                (f.fmi2SetupExperiment)(null_mut(), 0, 0.0, 0.0, 0, 0.0),
                                ERROR,
                            ),
                            ((f.fmi2EnterInitializationMode)(null_mut()), ERROR),
                            ((f.fmi2ExitInitializationMode)(null_mut()), ERROR),
                            ((f.fmi2SetDebugLogging)(null_mut(), 0, 0, null()), ERROR),
                        ]
                    }
                    .into_iter()
                    .map(|(got, want)| (got.normalized(), want))
                    .collect::<Vec<_>>()
                });
                for (k, (got, want)) in st.iter().enumerate() {
                    // In terminated, empty gets are allowed too (the table), so the same.
                    assert_eq!(got, want, "{context}: case {k}");
                }
            });
        }
    });
}

#[test]
fn unknown_value_references_and_wrong_types_are_refused() {
    each(|name, fmu| {
        refusals(fmu, Done, name, |inst| {
            let mut n = 0;
            for (ty, value) in [
                (VariableType::Real, Value::Real(0.0)),
                (VariableType::Integer, Value::Integer(0)),
                (VariableType::Boolean, Value::Boolean(false)),
                (VariableType::String, Value::String("x".into())),
            ] {
                let max = inst
                    .model_description()
                    .model_variables
                    .iter()
                    .map(|v| v.value_reference)
                    .max()
                    .unwrap();
                for bad in [not_of(inst, ty), max + 1, u32::MAX] {
                    let context = format!("{name}: {ty:?} with value reference {bad}");
                    let get = match ty {
                        VariableType::Real => status(inst.get_real(&[bad])),
                        VariableType::Integer => status(inst.get_integer(&[bad])),
                        VariableType::Boolean => status(inst.get_boolean(&[bad])),
                        _ => status(inst.get_string(&[bad])),
                    };
                    let set = set_values(inst, &[(bad, value.clone())]);
                    assert_eq!((get, set), (ERROR, ERROR), "{context}");
                    n += 2;
                }
                // A good reference beside a bad one: the whole call is refused, nothing is set.
                if let Some((r, Value::Real(x))) =
                    settable(inst, VariableType::Real, Done).first().cloned()
                {
                    let bad = not_of(inst, VariableType::Real);
                    assert_eq!(status(inst.set_real(&[r, bad], &[x, 0.0])), ERROR);
                }
            }
            assert!(n >= 24);
        });
    });
}

// --- 4. Setting by causality, variability and initial ---------------------------------------------

#[test]
fn each_variable_is_settable_exactly_where_the_standard_says() {
    each(|name, fmu| {
        let md = fmu.model_description().clone();
        for s in REACHABLE {
            for v in &md.model_variables {
                // A value it can hold: its start, or for a calculated one a plain value.
                let value = v.start().unwrap_or(match v.variable_type().access_type() {
                    VariableType::Real => Value::Real(0.0),
                    VariableType::Integer => Value::Integer(0),
                    VariableType::Boolean => Value::Boolean(false),
                    _ => Value::String(String::new()),
                });
                let context = format!(
                    "{name}: set {} ({:?}, {:?}, {:?}) in {s:?}",
                    v.name, v.causality, v.variability, v.initial
                );
                let mut inst = drive(fmu, s);
                let before = snapshot(&mut inst);
                let st = set_values(&mut inst, &[(v.value_reference, value.clone())]);
                if may_set(v.causality, v.variability, v.initial, s) {
                    assert_eq!(st, OK, "{context}");
                    let back = inst.get_value(&v.name);
                    if s != Inst {
                        assert_eq!(back.unwrap(), value, "{context}: read back");
                    }
                } else {
                    assert_eq!(st, ERROR, "{context}");
                    assert_eq!(snapshot(&mut inst), before, "{context}: changed");
                }
                go_on(&mut inst, s, &context);
            }
        }
    });
}

// --- 5. Non-finite and out-of-range values --------------------------------------------------------

#[test]
fn non_finite_reals_are_refused_everywhere() {
    each(|name, fmu| {
        for s in [Inst, Init, Done] {
            refusals(fmu, s, &format!("{name} in {s:?}"), |inst| {
                for (r, _) in settable(inst, VariableType::Real, s) {
                    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                        assert_eq!(
                            status(inst.set_real(&[r], &[bad])),
                            ERROR,
                            "{name}: vr {r} = {bad} in {s:?}"
                        );
                    }
                }
                assert!(
                    s == Inst
                        || logged_error(inst)
                        || settable(inst, VariableType::Real, s).is_empty()
                );
            });
            // A step of NaN or infinite size, or at a wrong time.
            refusals(fmu, Done, &format!("{name}: steps"), |inst| {
                for (t, h) in [
                    (H, f64::NAN),
                    (H, f64::INFINITY),
                    (f64::NAN, 0.1),
                    (H + 1.0, 0.1),
                    (H, -0.1),
                    (H, 0.0),
                ] {
                    assert_eq!(
                        status(inst.do_step(t, h, true)),
                        ERROR,
                        "{name}: step ({t}, {h})"
                    );
                }
            });
        }
    });
}

#[test]
fn out_of_range_inputs_are_clipped_with_one_warning_and_parameters_refused() {
    each(|name, fmu| {
        let mut clipped = 0;
        for (r, _, min, max) in real_inputs(&fmu.instantiate("range", false).unwrap()) {
            for (bound, outside) in [(min, min.map(|m| m - 1.0)), (max, max.map(|m| m + 1.0))] {
                let (Some(bound), Some(outside)) = (bound, outside) else {
                    continue;
                };
                let mut inst = drive(fmu, Done);
                inst.take_log();
                assert_eq!(
                    status_with_warning(&mut inst, r, outside),
                    WARNING,
                    "{name}: vr {r}"
                );
                let warnings = |inst: &Instance| {
                    inst.log()
                        .iter()
                        .filter(|m| m.category == "logStatusWarning")
                        .count()
                };
                assert_eq!(warnings(&inst), 1, "{name}: vr {r}: one warning");
                assert_eq!(
                    inst.get_real(&[r]).unwrap(),
                    [bound],
                    "{name}: clipped to the bound"
                );
                // Again: clipped, silently, until fmi2Reset.
                assert_eq!(status_with_warning(&mut inst, r, outside * 2.0 - bound), OK);
                assert_eq!(warnings(&inst), 1, "{name}: vr {r}: still one warning");
                assert_eq!(inst.get_real(&[r]).unwrap(), [bound]);
                inst.reset().unwrap();
                inst.take_log();
                assert_eq!(
                    status_with_warning(&mut inst, r, outside),
                    WARNING,
                    "after reset"
                );
                go_on(&mut inst, Inst, name);
                clipped += 1;
            }
        }
        // Parameters outside their range are refused (before initialization).
        let mut inst = drive(fmu, Inst);
        let before = snapshot(&mut inst);
        let md = fmu.model_description().clone();
        for v in md
            .model_variables
            .iter()
            .filter(|v| v.causality == Causality::Parameter)
        {
            let r = v.value_reference;
            let st = match (v.min(), v.max()) {
                (Some(Value::Real(lo)), _) => status(inst.set_real(&[r], &[lo - 1.0])),
                (_, Some(Value::Real(hi))) => status(inst.set_real(&[r], &[hi + 1.0])),
                (Some(Value::Integer(lo)), _) => status(inst.set_integer(&[r], &[lo - 1])),
                _ => continue,
            };
            assert_eq!(st, ERROR, "{name}: parameter {} out of range", v.name);
        }
        assert_eq!(snapshot(&mut inst), before);
        println!("{name}: {clipped} bounds of inputs clipped");
    });
}

/// fmi2SetReal's raw status (the loader's typed call maps fmi2Warning to `Ok`).
fn status_with_warning(inst: &mut Instance, r: fmi2ValueReference, x: f64) -> fmi2Status {
    // SAFETY: one valid reference and value.
    inst.with_raw(|f, c| unsafe { (f.fmi2SetReal)(c, &r, 1, &x) }.normalized())
}

// --- 6. FMU states and reset ------------------------------------------------------------------------

/// Steps `n` times from `t` with inputs from `seed`; the bits of every Real after each step.
fn run(inst: &mut Instance, t: f64, n: usize, seed: u64) -> Vec<u64> {
    let inputs = real_inputs(inst);
    let reals = all_of(inst, VariableType::Real);
    let mut rng = seed;
    let mut out = Vec::new();
    for k in 0..n {
        for (r, start, min, max) in &inputs {
            rng = rng
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let u = (rng >> 11) as f64 / (1u64 << 53) as f64;
            let lo = min.unwrap_or(start - 5.0);
            let hi = max.unwrap_or(lo + 10.0).min(lo + 10.0);
            inst.set_real(&[*r], &[lo + u * (hi - lo)]).unwrap();
        }
        inst.do_step(t + k as f64 * 0.1, 0.1, true).unwrap();
        out.extend(inst.get_real(&reals).unwrap().iter().map(|x| x.to_bits()));
    }
    out
}

#[test]
fn fmu_states_continue_bit_identically_in_this_and_another_instance() {
    each(|name, fmu| {
        let mut inst = drive(fmu, Done);
        run(&mut inst, H, 7, 1);
        let t = inst
            .get_real_status(fmi2StatusKind::fmi2LastSuccessfulTime)
            .unwrap();
        let saved = inst.get_fmu_state().unwrap();
        let bytes = inst.serialize_fmu_state(&saved).unwrap();
        let first = run(&mut inst, t, 30, 2);
        let continues_the_same = |inst: &mut Instance, what: &str| {
            assert_eq!(run(inst, t, 30, 2), first, "{name}: {what}");
        };
        inst.set_fmu_state(&saved).unwrap();
        continues_the_same(&mut inst, "after fmi2SetFMUstate");
        let restored = inst.deserialize_fmu_state(&bytes).unwrap();
        inst.set_fmu_state(&restored).unwrap();
        continues_the_same(&mut inst, "after deserialization");
        // Into another instance, in another state (instantiated): it continues the same.
        let mut other = drive(fmu, Inst);
        let s = other.deserialize_fmu_state(&bytes).unwrap();
        other.set_fmu_state(&s).unwrap();
        continues_the_same(&mut other, "in another instance");
        // Updating a state in place.
        let mut s = inst.get_fmu_state().unwrap();
        let after = snapshot(&mut inst);
        inst.set_fmu_state(&saved).unwrap();
        inst.update_fmu_state(&mut s).unwrap();
        assert_ne!(
            inst.serialize_fmu_state(&s).unwrap(),
            after,
            "{name}: updated"
        );
        // Corrupted and truncated states are refused and change nothing.
        let before = snapshot(&mut inst);
        for bad in [
            bytes[..bytes.len() / 2].to_vec(),
            Vec::new(),
            bytes.iter().map(|b| b ^ 0x5a).collect(),
            [bytes.as_slice(), b"tail"].concat(),
        ] {
            assert_eq!(
                status(inst.deserialize_fmu_state(&bad)),
                ERROR,
                "{name}: {} bytes",
                bad.len()
            );
        }
        assert_eq!(snapshot(&mut inst), before);
        // A too small buffer for fmi2SerializeFMUstate.
        let st = inst.with_raw(|f, c| {
            let mut s: fmi2FMUstate = null_mut();
            let mut buf = [0u8; 4];
            // SAFETY: valid pointers; the state is freed below.
            unsafe {
                (f.fmi2GetFMUstate)(c, &mut s);
                let st = (f.fmi2SerializeFMUstate)(c, s, buf.as_mut_ptr().cast(), buf.len());
                (f.fmi2FreeFMUstate)(c, &mut s);
                st.normalized()
            }
        });
        assert_eq!(st, ERROR, "{name}: a 4-byte buffer");
        go_on(&mut inst, Done, name);
    });
}

#[test]
fn reset_equals_a_fresh_instance() {
    each(|name, fmu| {
        let fresh = {
            let mut inst = drive(fmu, Done);
            run(&mut inst, H, 20, 3)
        };
        let mut inst = drive(fmu, Done);
        // Change every settable parameter a little before (fixed ones need instantiated).
        run(&mut inst, H, 13, 4);
        inst.terminate().unwrap();
        inst.reset().unwrap();
        inst.setup_experiment(None, T0, None).unwrap();
        inst.enter_initialization_mode().unwrap();
        inst.exit_initialization_mode().unwrap();
        inst.do_step(T0, H, true).unwrap();
        assert_eq!(run(&mut inst, H, 20, 3), fresh, "{name}: after fmi2Reset");
        // Reset from stepComplete without terminating, too.
        let mut inst = drive(fmu, Done);
        run(&mut inst, H, 5, 4);
        inst.reset().unwrap();
        assert_eq!(
            snapshot(&mut inst),
            snapshot(&mut drive(fmu, Inst)),
            "{name}: reset state"
        );
    });
}

// --- 7. Random call sequences ----------------------------------------------------------------------

fn cases() -> u32 {
    if std::env::var_os("VB_LONG_TESTS").is_some_and(|v| v == "1") {
        400
    } else {
        24
    }
}

/// One call of a random sequence: a function of the table (by index) and a value in [0, 1).
fn op() -> impl Strategy<Value = (usize, f64, f64)> {
    (0..functions().len() + 4, 0.0..1.0f64, -0.5..1.5f64)
}

/// Plays `ops` on a fresh instance, tracking the state; asserts each status is the table's.
/// Returns the bits of every Real after each call where gets are allowed.
fn play(fmu: &Fmu, name: &str, ops: &[(usize, f64, f64)]) -> Vec<u64> {
    let denied = denied(fmu);
    let mut inst = drive(fmu, Inst);
    let mut s = Inst;
    let mut t = T0;
    let mut trace = Vec::new();
    let inputs = real_inputs(&inst);
    let reals = all_of(&inst, VariableType::Real);
    for (k, &(i, u, w)) in ops.iter().enumerate() {
        let context = format!("{name}: op {k} in {s:?}");
        if i >= functions().len() {
            // A step or an input: what a master does most.
            match i - functions().len() {
                0 | 1 if s == Done => {
                    let h = 0.01 + u;
                    assert_eq!(status(inst.do_step(t, h, true)), OK, "{context}: step");
                    t += h;
                }
                _ if matches!(s, Inst | Init | Done) && !inputs.is_empty() => {
                    let (r, start, min, max) = inputs[(u * inputs.len() as f64) as usize];
                    let lo = min.unwrap_or(start - 10.0);
                    let hi = max.unwrap_or(lo + 40.0);
                    // Sometimes outside [min, max]: clipped, OK or a warning.
                    let x = lo + w * (hi - lo);
                    let st = status_with_warning(&mut inst, r, x);
                    assert!(st == OK || st == WARNING, "{context}: input {x}: {st:?}");
                }
                _ => {}
            }
        } else {
            let function = functions()[i];
            if function == "fmi2DoStep" && s == Done {
                // Through the branch above, with the right time.
                continue;
            }
            let allowed = standard(function, s) && !denied.contains(&function);
            let before = if allowed {
                None
            } else {
                Some(snapshot(&mut inst))
            };
            let st = call_at(&mut inst, s, t, function);
            if allowed {
                assert!(
                    allowed_status(function, st),
                    "{context}: {function}: {st:?}"
                );
                s = next_state(function, s);
                if function == "fmi2Reset" {
                    t = T0;
                }
            } else {
                assert_eq!(st, ERROR, "{context}: {function}");
                assert_eq!(
                    Some(snapshot(&mut inst)),
                    before,
                    "{context}: {function} changed it"
                );
            }
        }
        if matches!(s, Init | Done | Term) {
            let out = inst.get_real(&reals).unwrap();
            assert!(out.iter().all(|x| x.is_finite()), "{context}: {out:?}");
            trace.extend(out.iter().map(|x| x.to_bits()));
        }
    }
    trace
}

/// [`call`] at communication point `t` (for fmi2DoStep; the other calls do not need it).
fn call_at(inst: &mut Instance, s: St, t: f64, function: &str) -> fmi2Status {
    if function == "fmi2DoStep" {
        return status(inst.do_step(t, 0.1, true));
    }
    call(inst, s, function)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn random_call_sequences_follow_the_table_and_replay_identically(
        ops in proptest::collection::vec(op(), 1..60)
    ) {
        each(|name, fmu| {
            let a = play(fmu, name, &ops);
            let b = play(fmu, name, &ops);
            assert_eq!(a, b, "{name}: the same calls, other results");
        });
    }
}

// --- 8. Robustness: threads and numerical extremes -----------------------------------------------

#[test]
fn instances_on_many_threads_compute_what_one_thread_does() {
    each(|name, fmu| {
        let alone: Vec<Vec<u64>> = (0..8)
            .map(|seed| run(&mut drive(fmu, Done), H, 40, seed))
            .collect();
        let together: Vec<Vec<u64>> = std::thread::scope(|scope| {
            let handles: Vec<_> = (0..8)
                .map(|seed| scope.spawn(move || run(&mut drive(fmu, Done), H, 40, seed)))
                .collect();
            handles.into_iter().map(|h| h.join().unwrap()).collect()
        });
        assert_eq!(together, alone, "{name}: threads changed the results");
    });
}

/// The last refusal was logged, in a message a person can read (numbers like 1e300 in short
/// form, not 301 digits), and changed nothing: the [`snapshot`] is still `before` (else the
/// failure says `what`).
fn refused_cleanly(inst: &mut Instance, name: &str, before: &[u8], what: &str) {
    let log = inst.take_log();
    let m = log
        .iter()
        .rev()
        .find(|m| m.category == "logStatusError")
        .unwrap_or_else(|| panic!("{name}: refused without a logged reason"));
    assert!(
        m.message.len() < 1000,
        "{name}: a {}-character message: {}",
        m.message.len(),
        m.message
    );
    assert_eq!(snapshot(inst), before, "{name}: {what}");
}

/// Extreme but finite inputs and step sizes: every call either succeeds with finite outputs,
/// or is refused with fmi2Error and changes nothing; the instance goes on afterwards.
#[test]
fn extreme_inputs_and_steps_give_finite_outputs_or_a_refusal() {
    each(|name, fmu| {
        let mut inst = drive(fmu, Done);
        let inputs = real_inputs(&inst);
        let reals = all_of(&inst, VariableType::Real);
        let mut t = H;
        let mut refused = 0;
        let extremes = [
            0.0,
            5e-324,
            -5e-324,
            1e-300,
            1e9,
            -1e9,
            1e300,
            -1e300,
            f64::MAX,
            f64::MIN,
        ];
        for (k, h) in [1e-12, 1e-6, 1e-3, 1.0, 1e3, 1e6].into_iter().enumerate() {
            for j in 0..extremes.len() {
                for (i, (r, ..)) in inputs.iter().enumerate() {
                    // Each input its own extreme, shifted per round.
                    let x = extremes[(j + i + k) % extremes.len()];
                    let before = snapshot(&mut inst);
                    let st = status_with_warning(&mut inst, *r, x);
                    if st == ERROR {
                        let what = format!("vr {r} = {x} refused, yet changed");
                        refused_cleanly(&mut inst, name, &before, &what);
                        refused += 1;
                    } else {
                        assert!(st == OK || st == WARNING, "{name}: vr {r} = {x}: {st:?}");
                    }
                }
                let before = snapshot(&mut inst);
                match status(inst.do_step(t, h, true)) {
                    OK => t += h,
                    ERROR => {
                        refused_cleanly(&mut inst, name, &before, "refused step changed it");
                        refused += 1;
                    }
                    st => panic!("{name}: step {h} at {t}: {st:?}"),
                }
                let out = inst.get_real(&reals).unwrap();
                let bad: Vec<_> = inst
                    .model_description()
                    .model_variables
                    .iter()
                    .filter(|v| v.variable_type() == VariableType::Real)
                    .zip(&out)
                    .filter(|(_, x)| !x.is_finite())
                    .map(|(v, x)| format!("{} = {x}", v.name))
                    .collect();
                assert!(
                    bad.is_empty(),
                    "{name}: after a step of {h} s at t = {t}: {bad:?}"
                );
            }
        }
        println!("{name}: {refused} extreme calls refused; t = {t}");
        go_on(&mut inst, Done, name);
    });
}
