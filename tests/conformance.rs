//! FMI 2.0 Co-Simulation conformance of the packaged VehicleBody FMU, through our loader only
//! (`Fmu::open` on the `.fmu` that `common::fmu()` packages from this build's library; raw calls
//! through `Instance::with_raw` / `Fmu::functions` where the typed API prevents a wrong call).
//!
//! Sections:
//! 1. the standard's state table: every one of the 34 functions in every reachable state;
//! 2. fmi2Instantiate refusals (wrong GUID, ...), NULL and out-of-range arguments;
//! 3. independent instances, 16 threads over a UDDS force trace;
//! 4. fmi2Reset, FMU state get/set/serialize, corrupted and truncated states;
//! 5. exactness through the C API (bit-exact against `model::advance`, 1e-9 against formulas);
//! 6. every bad input: documented status, nothing changed.
//!
//! States: the FMU is synchronous and refuses bad calls without changing state, so only
//! *instantiated*, *initializationMode*, *stepComplete* and *terminated* can be reached.
//! *stepInProgress* needs an asynchronous `fmi2DoStep` (`canRunAsynchronuously="false"`),
//! *stepFailed*/*stepCanceled* need a step that returns fmi2Discard/fmi2Pending (ours return
//! fmi2OK or fmi2Error, and a refused step leaves the instance in stepComplete), and *error* is
//! never entered (README: "a call ... with a bad argument, returns fmi2Error ... and changes
//! nothing"). Their columns of the table are encoded below but cannot be driven.
mod common;

use std::ffi::{CStr, CString, c_char, c_int};
use std::ptr::{null, null_mut};

use drive_cycles::Cycle;
use fmi2_export::model::Model;
use fmi2_export::state;
use fmi2_export::state::{ComponentState, Phase};
use fmi2_loader::{
    CallbackEnvironment, Causality, Error, Fmi2Functions, Fmu, Instance, LogMessage, Value,
    Variability, VariableType,
};
use fmi2_sys::*;
use vehicle_body::{MODEL_INFO, VehicleBody};
use vehicle_physics::{self as model, Inputs, Params, State};
use vehicle_verify::demand;

use common::{H as UDDS_H, Rng, SUBSTEPS as UDDS_SUBSTEPS};

// ------------------------------------------------------------------------------------------
// Harness
// ------------------------------------------------------------------------------------------

fn open() -> Fmu {
    Fmu::open(common::fmu()).expect("open the packaged FMU")
}

fn vr(inst: &Instance, name: &str) -> fmi2ValueReference {
    inst.model_description()
        .variable(name)
        .unwrap_or_else(|| panic!("no variable {name}"))
        .value_reference
}

/// Value references of all Real and all Boolean variables, in model-description order.
fn all_vrs(inst: &Instance) -> (Vec<u32>, Vec<u32>) {
    let md = inst.model_description();
    let of = |t: VariableType| {
        md.model_variables
            .iter()
            .filter(|v| v.variable_type() == t)
            .map(|v| v.value_reference)
            .collect::<Vec<_>>()
    };
    (of(VariableType::Real), of(VariableType::Boolean))
}

/// The Real outputs, in model-description order.
fn output_vrs(inst: &Instance) -> Vec<u32> {
    inst.model_description()
        .value_references(Causality::Output, VariableType::Real)
}

/// The energy outputs, in the order of the physics' energy flows (traction, brake, aero, roll,
/// potential, linear): the names `verify` reads.
const ENERGIES: [&str; 6] = vehicle_verify::Energy::OUTPUTS;

/// The index in [`ENERGIES`] of the energy whose derivative is the output `name` (a power).
fn energy_of_power(md: &fmi2_loader::ModelDescription, name: &str) -> Option<usize> {
    let state = md.variable(name)?.derivative()? as usize;
    let energy = md.model_variables[state - 1].name.as_str();
    ENERGIES.iter().position(|n| *n == energy)
}

fn bits(xs: &[f64]) -> Vec<u64> {
    xs.iter().map(|x| x.to_bits()).collect()
}

/// The instance's complete FMU state as the FMU serializes it (phase, time, stop time, every
/// value, bit for bit): two equal snapshots mean nothing observable changed.
fn snapshot(inst: &mut Instance) -> Vec<u8> {
    let s = inst.get_fmu_state().expect("fmi2GetFMUstate");
    inst.serialize_fmu_state(&s).expect("serialize")
}

/// The FMU's own serialized state decoded (format of `src/fmi2/state.rs`), to observe the phase.
fn decode(bytes: &[u8]) -> ComponentState {
    state::deserialize(&MODEL_INFO, VehicleBody::DISCRETE_STATES, bytes)
        .expect("a state the FMU wrote decodes")
}

fn phase(inst: &mut Instance) -> Phase {
    decode(&snapshot(inst)).phase
}

fn errors_in(log: &[LogMessage]) -> Vec<&LogMessage> {
    log.iter()
        .filter(|m| m.status == fmi2Status::fmi2Error)
        .collect()
}

/// Asserts that the FMU logged (during the last call) an fmi2Error message in category
/// logStatusError that names `function`.
fn assert_logged_error(log: &[LogMessage], function: &str, context: &str) {
    assert!(
        log.iter().any(|m| m.status == fmi2Status::fmi2Error
            && m.category == "logStatusError"
            && m.message.contains(function)),
        "{context}: no logStatusError message naming {function}; log: {log:#?}"
    );
}

/// The four states the FMU can be driven into.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Reach {
    Instantiated,
    InitializationMode,
    StepComplete,
    Terminated,
}

const REACHABLE: [Reach; 4] = [
    Reach::Instantiated,
    Reach::InitializationMode,
    Reach::StepComplete,
    Reach::Terminated,
];

impl Reach {
    fn phase(self) -> Phase {
        match self {
            Reach::Instantiated => Phase::Instantiated,
            Reach::InitializationMode => Phase::InitializationMode,
            Reach::StepComplete => Phase::StepComplete,
            Reach::Terminated => Phase::Terminated,
        }
    }
    /// The communication point the instance is at after [`drive`].
    fn time(self) -> f64 {
        match self {
            Reach::Instantiated | Reach::InitializationMode => 0.0,
            Reach::StepComplete | Reach::Terminated => 0.5,
        }
    }
}

/// A fresh instance driven into `state` with the typed API (one step of 0.5 s under 2 kN of
/// traction for the stepping states, so that the car moves).
fn drive(fmu: &Fmu, state: Reach) -> Instance {
    let mut inst = fmu.instantiate("table", false).expect("instantiate");
    if state == Reach::Instantiated {
        return inst;
    }
    inst.setup_experiment(None, 0.0, None).unwrap();
    inst.enter_initialization_mode().unwrap();
    if state == Reach::InitializationMode {
        // Materialize the output cache (see `refused_calls_may_fill_the_output_cache`), so that
        // byte-equal snapshots mean "nothing changed".
        let (r, b) = all_vrs(&inst);
        inst.get_real(&r).unwrap();
        inst.get_boolean(&b).unwrap();
        return inst;
    }
    inst.exit_initialization_mode().unwrap();
    inst.set_real_by_name("F_traction", 2000.0).unwrap();
    inst.do_step(0.0, 0.5, true).unwrap();
    if state == Reach::StepComplete {
        return inst;
    }
    inst.terminate().unwrap();
    inst
}

/// From whatever state `inst` is in, runs the rest of a normal life with the typed API and
/// asserts every call succeeds: the instance "can go on".
fn go_on(inst: &mut Instance, context: &str) {
    fn fail(context: &str, what: &str, e: Error) -> ! {
        panic!("{context}: instance cannot go on ({what}): {e}")
    }
    let mut p = phase(inst);
    if p == Phase::Terminated {
        inst.reset().unwrap_or_else(|e| fail(context, "reset", e));
        p = Phase::Instantiated;
    }
    if p == Phase::Instantiated {
        inst.setup_experiment(None, 0.0, None)
            .unwrap_or_else(|e| fail(context, "setup", e));
        inst.enter_initialization_mode()
            .unwrap_or_else(|e| fail(context, "enter", e));
        p = Phase::InitializationMode;
    }
    if p == Phase::InitializationMode {
        inst.exit_initialization_mode()
            .unwrap_or_else(|e| fail(context, "exit", e));
    }
    let t = inst
        .get_real_status(fmi2StatusKind::fmi2LastSuccessfulTime)
        .unwrap_or_else(|e| fail(context, "time", e));
    inst.set_real_by_name("F_traction", 1000.0)
        .unwrap_or_else(|e| fail(context, "set", e));
    inst.do_step(t, 0.25, true)
        .unwrap_or_else(|e| fail(context, "step", e));
    let v = inst
        .get_real_by_name("v")
        .unwrap_or_else(|e| fail(context, "get", e));
    assert!(
        v.is_finite() && v > 0.0,
        "{context}: v = {v} after going on"
    );
    inst.terminate()
        .unwrap_or_else(|e| fail(context, "terminate", e));
}

// ------------------------------------------------------------------------------------------
// 1. The state table
// ------------------------------------------------------------------------------------------

// The states of FMI 2.0 Co-Simulation as bits, and the standard's table of the functions that
// can be called in each: the tests' one oracle (`fmi2_sys::state_table`), written from the
// standard, not from the FMU's masks. The variables used for the Set calls follow its footnotes
// (see [`settable_reals`]).
use fmi2_sys::state_table::{
    CO_SIMULATION as STANDARD, INITIALIZATION_MODE as INIT, INSTANTIATED as INST,
    STEP_COMPLETE as DONE, TERMINATED as TERM,
};

/// Functions whose capability flag is false in the model description: the standard forbids
/// calling them at all, and the README documents fmi2Error for them in every state.
fn not_provided(fmu: &Fmu) -> Vec<&'static str> {
    let cs = fmu.model_description().co_simulation.as_ref();
    fmi2_loader::Fmi2Functions::not_declared(cs.expect("a CS FMU"))
}

fn state_bit(s: Reach) -> u8 {
    match s {
        Reach::Instantiated => INST,
        Reach::InitializationMode => INIT,
        Reach::StepComplete => DONE,
        Reach::Terminated => TERM,
    }
}

/// What an allowed call returns: fmi2OK, except the status queries whose kind has no value for
/// a synchronous slave (the standard: "fmi2Discard is returned also if the slave is not able to
/// return the required status information").
fn allowed_status(function: &str) -> fmi2Status {
    match function {
        "fmi2GetStatus" | "fmi2GetIntegerStatus" | "fmi2GetStringStatus" => fmi2Status::fmi2Discard,
        _ => fmi2Status::fmi2OK,
    }
}

/// The state after an allowed call from `from`: the oracle's transition, on the glue's phases
/// (whose serialized byte is the table's state bit).
fn transition(function: &str, from: Phase) -> Phase {
    let to = fmi2_sys::state_table::transition(function, from.to_u8());
    Phase::from_u8(to).expect("the table's states are Co-Simulation phases")
}

/// Real variables a Set may address in `s` (the table's footnotes): before initialization
/// inputs and `initial="exact"` parameters; in stepComplete inputs and tunable parameters. In
/// the other states the inputs (whose Set is refused there by the table).
fn settable_reals(inst: &Instance, s: Reach) -> Vec<(u32, f64)> {
    inst.model_description()
        .model_variables
        .iter()
        .filter(|v| v.variable_type() == VariableType::Real)
        .filter(|v| match (s, v.causality) {
            (_, Causality::Input) => true,
            (Reach::Instantiated | Reach::InitializationMode, Causality::Parameter) => true,
            (Reach::StepComplete, Causality::Parameter) => v.variability == Variability::Tunable,
            _ => false,
        })
        .map(|v| {
            let start = match v.start() {
                Some(Value::Real(x)) => x,
                other => panic!("{} has start {other:?}", v.name),
            };
            (v.value_reference, start)
        })
        .collect()
}

/// A raw FMU state of `c`, freed by the caller.
///
/// # Safety
/// `c` is a live component of `f`'s library.
unsafe fn raw_state(f: &Fmi2Functions, c: fmi2Component) -> fmi2FMUstate {
    let mut s: fmi2FMUstate = null_mut();
    let st = unsafe { (f.fmi2GetFMUstate)(c, &mut s) };
    assert_eq!(st, fmi2Status::fmi2OK, "fmi2GetFMUstate for a helper state");
    assert!(!s.is_null());
    s
}

/// # Safety
/// As [`raw_state`]; `s` is a live state of `c`.
unsafe fn raw_free(f: &Fmi2Functions, c: fmi2Component, mut s: fmi2FMUstate) {
    let st = unsafe { (f.fmi2FreeFMUstate)(c, &mut s) };
    assert_eq!(st, fmi2Status::fmi2OK, "fmi2FreeFMUstate of a helper state");
    assert!(s.is_null(), "fmi2FreeFMUstate sets the pointer to NULL");
}

/// Calls `function` on `inst` (in state `s`) through the raw function pointers, with valid
/// arguments; returns its status. fmi2FreeInstance consumes the instance (`None` afterwards).
fn call(fmu: &Fmu, slot: &mut Option<Instance>, s: Reach, function: &str) -> fmi2Status {
    let t = s.time();
    if function == "fmi2GetTypesPlatform" {
        // SAFETY: no arguments; returns a static string.
        let p = unsafe { CStr::from_ptr((fmu.functions().fmi2GetTypesPlatform)()) };
        assert_eq!(p.to_str().unwrap(), "default");
        return fmi2Status::fmi2OK;
    }
    if function == "fmi2GetVersion" {
        // SAFETY: as above.
        let p = unsafe { CStr::from_ptr((fmu.functions().fmi2GetVersion)()) };
        assert_eq!(p.to_str().unwrap(), "2.0");
        return fmi2Status::fmi2OK;
    }
    if function == "fmi2Instantiate" {
        let env = CallbackEnvironment::new();
        let name = CString::new("second").unwrap();
        let guid = CString::new(fmu.model_description().guid.clone()).unwrap();
        let uri = CString::new(fmu.resource_uri()).unwrap();
        let f = fmu.functions();
        // SAFETY: valid strings and callbacks that outlive the instance (freed below).
        let c = unsafe {
            (f.fmi2Instantiate)(
                name.as_ptr(),
                fmi2Type::fmi2CoSimulation,
                guid.as_ptr(),
                uri.as_ptr(),
                env.callbacks(),
                fmi2False,
                fmi2False,
            )
        };
        assert!(!c.is_null(), "a second instance can be created");
        // SAFETY: c is the live component just created, freed once.
        unsafe { (f.fmi2FreeInstance)(c) };
        assert!(errors_in(&env.messages()).is_empty());
        return fmi2Status::fmi2OK;
    }
    if function == "fmi2FreeInstance" {
        let inst = slot.take().unwrap();
        let env = inst.environment().clone();
        drop(inst); // the loader calls fmi2FreeInstance
        assert!(
            errors_in(&env.messages()).is_empty(),
            "fmi2FreeInstance in {s:?} logged errors: {:?}",
            env.messages()
        );
        return fmi2Status::fmi2OK;
    }

    let inst = slot.as_mut().unwrap();
    let (real_vrs, bool_vrs) = all_vrs(inst);
    let set_reals = settable_reals(inst, s);
    let clip = vr(inst, "clip_to_limits");
    let (a_ref, v_ref, ft_ref) = (vr(inst, "a"), vr(inst, "v"), vr(inst, "F_traction"));
    // A serialized state of this very instance, for fmi2DeSerializeFMUstate.
    let own_bytes = snapshot(inst);
    let category = CString::new("logEvents").unwrap();

    inst.with_raw(|f, c| {
        // SAFETY (whole block): `c` is the live component of `f`'s library; every array passed
        // has the announced number of elements; raw states are freed before returning.
        unsafe {
            match function {
                "fmi2SetDebugLogging" => {
                    let cats = [category.as_ptr()];
                    (f.fmi2SetDebugLogging)(c, fmi2True, 1, cats.as_ptr())
                }
                "fmi2SetupExperiment" => {
                    (f.fmi2SetupExperiment)(c, fmi2False, 0.0, 0.0, fmi2False, 0.0)
                }
                "fmi2EnterInitializationMode" => (f.fmi2EnterInitializationMode)(c),
                "fmi2ExitInitializationMode" => (f.fmi2ExitInitializationMode)(c),
                "fmi2Terminate" => (f.fmi2Terminate)(c),
                "fmi2Reset" => (f.fmi2Reset)(c),
                "fmi2GetReal" => {
                    let mut out = vec![f64::NAN; real_vrs.len()];
                    let st =
                        (f.fmi2GetReal)(c, real_vrs.as_ptr(), real_vrs.len(), out.as_mut_ptr());
                    if st == fmi2Status::fmi2OK {
                        // Parameters and inputs always have values; outputs once initialized.
                        assert!(
                            out.iter().all(|x| x.is_finite()),
                            "GetReal in {s:?}: {out:?}"
                        );
                    }
                    st
                }
                "fmi2GetInteger" => (f.fmi2GetInteger)(c, null(), 0, null_mut()),
                "fmi2GetBoolean" => {
                    let mut out = vec![7; bool_vrs.len()];
                    let st =
                        (f.fmi2GetBoolean)(c, bool_vrs.as_ptr(), bool_vrs.len(), out.as_mut_ptr());
                    if st == fmi2Status::fmi2OK {
                        assert!(out.iter().all(|b| *b == fmi2True || *b == fmi2False));
                    }
                    st
                }
                "fmi2GetString" => (f.fmi2GetString)(c, null(), 0, null_mut()),
                "fmi2SetReal" => {
                    let (v, x): (Vec<u32>, Vec<f64>) = set_reals.iter().copied().unzip();
                    (f.fmi2SetReal)(c, v.as_ptr(), v.len(), x.as_ptr())
                }
                "fmi2SetInteger" => (f.fmi2SetInteger)(c, null(), 0, null()),
                "fmi2SetBoolean" => (f.fmi2SetBoolean)(c, &clip, 1, &fmi2False),
                "fmi2SetString" => (f.fmi2SetString)(c, null(), 0, null()),
                "fmi2GetFMUstate" => {
                    let mut st: fmi2FMUstate = null_mut();
                    let r = (f.fmi2GetFMUstate)(c, &mut st);
                    if r == fmi2Status::fmi2OK {
                        assert!(!st.is_null());
                        raw_free(f, c, st);
                    }
                    r
                }
                "fmi2SetFMUstate" => {
                    let st = raw_state(f, c);
                    let r = (f.fmi2SetFMUstate)(c, st);
                    raw_free(f, c, st);
                    r
                }
                "fmi2FreeFMUstate" => {
                    let mut st = raw_state(f, c);
                    let r = (f.fmi2FreeFMUstate)(c, &mut st);
                    assert!(st.is_null(), "freed state pointer is set to NULL");
                    r
                }
                "fmi2SerializedFMUstateSize" => {
                    let st = raw_state(f, c);
                    let mut size = 0usize;
                    let r = (f.fmi2SerializedFMUstateSize)(c, st, &mut size);
                    assert_eq!(size, own_bytes.len());
                    raw_free(f, c, st);
                    r
                }
                "fmi2SerializeFMUstate" => {
                    let st = raw_state(f, c);
                    let mut buf = vec![0u8; own_bytes.len()];
                    let r = (f.fmi2SerializeFMUstate)(c, st, buf.as_mut_ptr().cast(), buf.len());
                    assert_eq!(buf, own_bytes);
                    raw_free(f, c, st);
                    r
                }
                "fmi2DeSerializeFMUstate" => {
                    let mut st: fmi2FMUstate = null_mut();
                    let r = (f.fmi2DeSerializeFMUstate)(
                        c,
                        own_bytes.as_ptr().cast(),
                        own_bytes.len(),
                        &mut st,
                    );
                    if r == fmi2Status::fmi2OK {
                        raw_free(f, c, st);
                    }
                    r
                }
                "fmi2GetDirectionalDerivative" => {
                    // d a / d F_traction: 1/m while moving, 0 while held at standstill; v is a
                    // state and does not depend on the inputs at the same instant.
                    let (unk, kn, dk) = ([a_ref, v_ref], [ft_ref], [1.0]);
                    let mut du = [f64::NAN; 2];
                    let r = (f.fmi2GetDirectionalDerivative)(
                        c,
                        unk.as_ptr(),
                        2,
                        kn.as_ptr(),
                        1,
                        dk.as_ptr(),
                        du.as_mut_ptr(),
                    );
                    if r == fmi2Status::fmi2OK {
                        let moving = matches!(s, Reach::StepComplete | Reach::Terminated);
                        let expected = if moving { 1.0 / 1524.0 } else { 0.0 };
                        assert_eq!(du, [expected, 0.0], "directional derivative in {s:?}");
                    }
                    r
                }
                "fmi2SetRealInputDerivatives" => {
                    (f.fmi2SetRealInputDerivatives)(c, &ft_ref, 1, &1, &0.0)
                }
                "fmi2GetRealOutputDerivatives" => {
                    let mut out = f64::NAN;
                    (f.fmi2GetRealOutputDerivatives)(c, &v_ref, 1, &1, &mut out)
                }
                "fmi2DoStep" => (f.fmi2DoStep)(c, t, 0.1, fmi2True),
                "fmi2CancelStep" => (f.fmi2CancelStep)(c),
                "fmi2GetStatus" => {
                    let mut out = fmi2Status::fmi2OK;
                    (f.fmi2GetStatus)(c, fmi2StatusKind::fmi2DoStepStatus, &mut out)
                }
                "fmi2GetRealStatus" => {
                    let mut out = f64::NAN;
                    let r =
                        (f.fmi2GetRealStatus)(c, fmi2StatusKind::fmi2LastSuccessfulTime, &mut out);
                    if r == fmi2Status::fmi2OK {
                        assert_eq!(out, t, "fmi2LastSuccessfulTime");
                    }
                    r
                }
                "fmi2GetIntegerStatus" => {
                    let mut out = 0;
                    (f.fmi2GetIntegerStatus)(c, fmi2StatusKind::fmi2DoStepStatus, &mut out)
                }
                "fmi2GetBooleanStatus" => {
                    let mut out = 7;
                    let r = (f.fmi2GetBooleanStatus)(c, fmi2StatusKind::fmi2Terminated, &mut out);
                    if r == fmi2Status::fmi2OK {
                        assert_eq!(out, fmi2False, "the slave never asks to terminate");
                    }
                    r
                }
                "fmi2GetStringStatus" => {
                    let mut out: fmi2String = null();
                    (f.fmi2GetStringStatus)(c, fmi2StatusKind::fmi2PendingStatus, &mut out)
                }
                other => panic!("no call for {other}"),
            }
        }
    })
}

/// Observation, not a failure: a refused call that gets past the state check may first bring
/// the FMU's output cache up to date (fmi2GetReal with an unknown value reference,
/// fmi2GetDirectionalDerivative): the serialized state then differs in the `dirty` flag and
/// the output slots only, and every value reads back the same. Nothing observable through
/// get/set/step changes; the byte-exact comparisons elsewhere start from a filled cache.
#[test]
fn refused_calls_may_fill_the_output_cache() {
    let fmu = open();
    type Refused = fn(&Fmi2Functions, fmi2Component, u32) -> fmi2Status;
    // (function, Cr, v0, call): the second is refused by the model after the cache was filled,
    // at standstill on the edge of static friction (Cr = 0, no force: not differentiable).
    let cases: [(&str, f64, f64, Refused); 2] = [
        ("fmi2GetReal", 0.013, 5.0, |f, c, _| {
            let mut out = 0.0;
            // SAFETY: one element.
            unsafe { (f.fmi2GetReal)(c, &9999, 1, &mut out) }
        }),
        ("fmi2GetDirectionalDerivative", 0.0, 0.0, |f, c, a| {
            let mut du = 0.0;
            // SAFETY: one element each.
            unsafe { (f.fmi2GetDirectionalDerivative)(c, &a, 1, &0, 1, &1.0, &mut du) }
        }),
    ];
    for (function, cr, v0, refused) in cases {
        let setup = |inst: &mut Instance| {
            inst.setup_experiment(None, 0.0, None).unwrap();
            inst.enter_initialization_mode().unwrap();
            inst.set_real_by_name("Cr", cr).unwrap();
            inst.set_real_by_name("v0", v0).unwrap();
        };
        let mut inst = fmu.instantiate("cache", false).unwrap();
        setup(&mut inst);
        let before = decode(&snapshot(&mut inst));
        assert!(before.dirty);
        let v = vr(&inst, "v");
        assert_eq!(
            inst.with_raw(|f, c| refused(f, c, v)),
            fmi2Status::fmi2Error
        );
        let after = decode(&snapshot(&mut inst));
        let outputs: Vec<usize> = MODEL_INFO
            .variables
            .iter()
            .filter(|v| v.causality == fmi2_export::table::Causality::Output)
            .filter(|v| v.ty == fmi2_export::table::VariableType::Real)
            .map(|v| v.slot)
            .collect();
        let strip = |c: &ComponentState| {
            let mut c = c.clone();
            c.dirty = false;
            for &i in &outputs {
                c.values.real[i] = 0.0;
            }
            c.values.boolean.iter_mut().for_each(|b| *b = false);
            // The Model Exchange mode, which initialization computes with the outputs.
            c.values.discrete.iter_mut().for_each(|d| *d = 0);
            c
        };
        assert_eq!(
            strip(&after),
            strip(&before),
            "{function}: only the cache may change"
        );
        assert!(
            !after.dirty,
            "{function}: the cache was filled (the observation)"
        );
        let mut fresh = fmu.instantiate("cache2", false).unwrap();
        setup(&mut fresh);
        assert_eq!(
            read_all(&mut inst),
            read_all(&mut fresh),
            "{function}: values read back"
        );
    }
}

#[test]
fn state_table_covers_the_34_functions_of_the_standard() {
    let mut table: Vec<&str> = STANDARD.iter().map(|(n, _)| *n).collect();
    let mut names = Fmi2Functions::NAMES.to_vec();
    table.sort_unstable();
    names.sort_unstable();
    assert_eq!(table, names);
    assert_eq!(names.len(), 34);
    let md = open().model_description().clone();
    let cs = md.co_simulation.unwrap();
    assert!(!cs.can_interpolate_inputs);
    assert_eq!(cs.max_output_derivative_order, 0);
    assert!(!cs.can_run_asynchronuously, "stepInProgress is unreachable");
    assert!(cs.can_get_and_set_fmu_state && cs.can_serialize_fmu_state);
    assert!(!cs.can_be_instantiated_only_once_per_process);
}

/// Every function in every reachable state: an allowed call returns its documented status and
/// moves to the standard's next state; a forbidden one returns fmi2Error, logs why, changes
/// nothing (the serialized state is identical byte for byte), and the instance goes on.
#[test]
fn every_function_in_every_state_follows_the_standard_table() {
    let fmu = open();
    let not_provided = not_provided(&fmu);
    let mut calls = 0;
    let mut refused = 0;
    for s in REACHABLE {
        for (function, mask) in STANDARD {
            let context = format!("{function} in {s:?}");
            let mut slot = Some(drive(&fmu, s));
            let inst = slot.as_mut().unwrap();
            assert_eq!(phase(inst), s.phase(), "drive to {s:?}");
            let before = snapshot(inst);
            let seq = inst.environment().next_seq();
            let allowed = mask & state_bit(s) != 0;
            let expected = if !allowed || not_provided.contains(&function) {
                fmi2Status::fmi2Error
            } else {
                allowed_status(function)
            };
            let status = call(&fmu, &mut slot, s, function);
            calls += 1;
            assert_eq!(status, expected, "{context}: status");
            let Some(inst) = slot.as_mut() else {
                continue; // fmi2FreeInstance
            };
            let log = inst.environment().messages_since(seq);
            if expected == fmi2Status::fmi2Error {
                refused += 1;
                assert_logged_error(&log, function, &context);
                assert_eq!(
                    snapshot(inst),
                    before,
                    "{context}: a refused call changed the instance"
                );
            } else {
                assert!(
                    errors_in(&log).is_empty(),
                    "{context}: allowed call logged errors {log:#?}"
                );
                assert_eq!(
                    phase(inst),
                    transition(function, s.phase()),
                    "{context}: next state"
                );
            }
            go_on(inst, &context);
        }
    }
    assert_eq!(calls, 4 * 34);
    println!("state table: {calls} calls in 4 states, {refused} refused with fmi2Error");
}

// ------------------------------------------------------------------------------------------
// 2. fmi2Instantiate refusals, NULL and out-of-range arguments
// ------------------------------------------------------------------------------------------

/// A copy of the extracted FMU whose modelDescription.xml carries another GUID: the loader
/// passes that GUID to fmi2Instantiate, as a master does with a mismatched XML and binary.
#[test]
fn wrong_guid_makes_instantiate_return_null_with_a_logged_reason() {
    let fmu = open();
    let dir = tempfile::tempdir().unwrap();
    copy_dir(fmu.directory(), dir.path());
    let md_path = dir.path().join("modelDescription.xml");
    let xml = std::fs::read_to_string(&md_path).unwrap();
    let guid = &fmu.model_description().guid;
    let wrong = "{00000000-0000-0000-0000-000000000000}";
    assert_eq!(xml.matches(guid.as_str()).count(), 1);
    std::fs::write(&md_path, xml.replace(guid.as_str(), wrong)).unwrap();
    let other = Fmu::from_directory(dir.path()).expect("the copy loads");
    assert_eq!(other.model_description().guid, wrong);
    let err = other.instantiate("wrong-guid", false).unwrap_err();
    let Error::InstantiateFailed { instance_name, log } = &err else {
        panic!("expected InstantiateFailed, got {err}");
    };
    assert_eq!(instance_name, "wrong-guid");
    assert!(
        log.iter().any(|m| m.status == fmi2Status::fmi2Error
            && m.category == "logStatusError"
            && m.message.contains("fmuGUID")
            && m.message.contains(wrong)
            && m.message.contains(guid.as_str())),
        "the loader's error carries the FMU's explanation: {log:#?}"
    );
    assert!(err.to_string().contains("fmuGUID"), "{err}");
    // The right GUID from the same binary still works.
    drop(fmu.instantiate("right-guid", false).expect("instantiate"));
}

fn copy_dir(from: &std::path::Path, to: &std::path::Path) {
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let target = to.join(entry.file_name());
        if entry.file_type().unwrap().is_dir() {
            std::fs::create_dir_all(&target).unwrap();
            copy_dir(&entry.path(), &target);
        } else {
            std::fs::copy(entry.path(), target).unwrap();
        }
    }
}

/// `fmi2Instantiate` with an `int` where the header has the `fmi2Type` enum, so that an
/// out-of-range value can be passed without undefined behaviour on the Rust side.
type InstantiateInt = unsafe extern "C" fn(
    fmi2String,
    c_int,
    fmi2String,
    fmi2String,
    *const fmi2CallbackFunctions,
    fmi2Boolean,
    fmi2Boolean,
) -> fmi2Component;

#[test]
fn instantiate_refuses_bad_arguments_with_null_and_a_message() {
    let fmu = open();
    let f = fmu.functions();
    // SAFETY: same ABI: fmi2Type is a C enum, an int.
    let instantiate: InstantiateInt = unsafe { std::mem::transmute(f.fmi2Instantiate) };
    let guid = CString::new(fmu.model_description().guid.clone()).unwrap();
    let uri = CString::new(fmu.resource_uri()).unwrap();
    let name = CString::new("x").unwrap();
    let empty = CString::new("").unwrap();
    let bad_guid = CString::new("{not-our-guid}").unwrap();
    // (Model Exchange, fmuType 0, is accepted: tests/model_exchange.rs.)
    let cases: [(&str, *const c_char, c_int, *const c_char, &str); 5] = [
        ("wrong GUID", name.as_ptr(), 1, bad_guid.as_ptr(), "fmuGUID"),
        ("NULL GUID", name.as_ptr(), 1, null(), "fmuGUID"),
        (
            "fmuType 7",
            name.as_ptr(),
            7,
            guid.as_ptr(),
            "fmuType 7 is not an fmi2Type",
        ),
        (
            "NULL instance name",
            null(),
            1,
            guid.as_ptr(),
            "instanceName",
        ),
        (
            "empty instance name",
            empty.as_ptr(),
            1,
            guid.as_ptr(),
            "instanceName",
        ),
    ];
    for (what, n, ty, g, expect) in cases {
        let env = CallbackEnvironment::new();
        // SAFETY: valid or NULL strings; callbacks outlive the call.
        let c = unsafe { instantiate(n, ty, g, uri.as_ptr(), env.callbacks(), 0, 0) };
        assert!(c.is_null(), "{what}: fmi2Instantiate must return NULL");
        let log = env.messages();
        assert!(
            log.iter()
                .any(|m| m.status == fmi2Status::fmi2Error && m.message.contains(expect)),
            "{what}: log {log:#?}"
        );
    }
    // NULL callback functions: nothing to log with, NULL all the same.
    // SAFETY: the FMU checks the pointer before use.
    let c = unsafe { instantiate(name.as_ptr(), 1, guid.as_ptr(), uri.as_ptr(), null(), 0, 0) };
    assert!(c.is_null());
    // A NULL logger is legal (callbacks without logger): the instance works silently.
    let cb = fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: null_mut(),
    };
    // SAFETY: valid strings; `cb` outlives the instance.
    let c = unsafe { instantiate(name.as_ptr(), 1, bad_guid.as_ptr(), uri.as_ptr(), &cb, 0, 0) };
    assert!(c.is_null(), "wrong GUID without a logger");
    // SAFETY: as above.
    let c = unsafe { instantiate(name.as_ptr(), 1, guid.as_ptr(), uri.as_ptr(), &cb, 0, 0) };
    assert!(!c.is_null());
    // SAFETY: a refused call on a live instance whose logger is NULL must not crash.
    unsafe {
        assert_eq!((f.fmi2DoStep)(c, 0.0, 1.0, 0), fmi2Status::fmi2Error);
        (f.fmi2FreeInstance)(c);
    }
}

/// `fmi2GetStatus` & co. with an `int` kind, to pass values outside `fmi2StatusKind`.
type GetRealStatusInt = unsafe extern "C" fn(fmi2Component, c_int, *mut fmi2Real) -> fmi2Status;

/// Every function that takes the component, called with NULL, returns fmi2Error (and
/// fmi2FreeInstance(NULL) does nothing); every pointer argument passed as NULL with a count
/// > 0 is refused in every reachable state; nothing crashes and the instance goes on.
#[test]
fn null_and_out_of_range_arguments_are_refused_without_crashing() {
    let fmu = open();
    let f = *fmu.functions();
    let e = fmi2Status::fmi2Error;
    let nc: fmi2Component = null_mut();
    let mut st: fmi2FMUstate = null_mut();
    let mut n = 0usize;
    // SAFETY: the FMU checks the component for NULL before anything else.
    unsafe {
        let results = [
            (f.fmi2SetDebugLogging)(nc, 1, 0, null()),
            (f.fmi2SetupExperiment)(nc, 0, 0.0, 0.0, 0, 0.0),
            (f.fmi2EnterInitializationMode)(nc),
            (f.fmi2ExitInitializationMode)(nc),
            (f.fmi2Terminate)(nc),
            (f.fmi2Reset)(nc),
            (f.fmi2GetReal)(nc, null(), 0, null_mut()),
            (f.fmi2GetInteger)(nc, null(), 0, null_mut()),
            (f.fmi2GetBoolean)(nc, null(), 0, null_mut()),
            (f.fmi2GetString)(nc, null(), 0, null_mut()),
            (f.fmi2SetReal)(nc, null(), 0, null()),
            (f.fmi2SetInteger)(nc, null(), 0, null()),
            (f.fmi2SetBoolean)(nc, null(), 0, null()),
            (f.fmi2SetString)(nc, null(), 0, null()),
            (f.fmi2GetFMUstate)(nc, &mut st),
            (f.fmi2SetFMUstate)(nc, null_mut()),
            (f.fmi2FreeFMUstate)(nc, &mut st),
            (f.fmi2SerializedFMUstateSize)(nc, null_mut(), &mut n),
            (f.fmi2SerializeFMUstate)(nc, null_mut(), null_mut(), 0),
            (f.fmi2DeSerializeFMUstate)(nc, null(), 0, &mut st),
            (f.fmi2GetDirectionalDerivative)(nc, null(), 0, null(), 0, null(), null_mut()),
            (f.fmi2SetRealInputDerivatives)(nc, null(), 0, null(), null()),
            (f.fmi2GetRealOutputDerivatives)(nc, null(), 0, null(), null_mut()),
            (f.fmi2DoStep)(nc, 0.0, 1.0, 0),
            (f.fmi2CancelStep)(nc),
            (f.fmi2GetStatus)(nc, fmi2StatusKind::fmi2DoStepStatus, null_mut()),
            (f.fmi2GetRealStatus)(nc, fmi2StatusKind::fmi2LastSuccessfulTime, null_mut()),
            (f.fmi2GetIntegerStatus)(nc, fmi2StatusKind::fmi2DoStepStatus, null_mut()),
            (f.fmi2GetBooleanStatus)(nc, fmi2StatusKind::fmi2Terminated, null_mut()),
            (f.fmi2GetStringStatus)(nc, fmi2StatusKind::fmi2PendingStatus, null_mut()),
        ];
        assert!(results.iter().all(|s| *s == e), "{results:?}");
        (f.fmi2FreeInstance)(nc);
    }

    let mut count = 0;
    for s in REACHABLE {
        let mut inst = drive(&fmu, s);
        let before = snapshot(&mut inst);
        let k = vr(&inst, "v");
        let ft = vr(&inst, "F_traction");
        let b = vr(&inst, "clip_to_limits");
        let statuses: Vec<(&str, fmi2Status)> = inst.with_raw(|f, c| {
            let mut out = [0.0f64; 1];
            let mut bout = [0; 1];
            // SAFETY: every NULL is announced with a count > 0 or where the standard passes a
            // pointer; the FMU must refuse them all before dereferencing.
            unsafe {
                let get_real_status: GetRealStatusInt = std::mem::transmute(f.fmi2GetRealStatus);
                vec![
                    (
                        "SetDebugLogging(NULL, n=1)",
                        (f.fmi2SetDebugLogging)(c, 1, 1, null()),
                    ),
                    (
                        "GetReal(vr=NULL)",
                        (f.fmi2GetReal)(c, null(), 1, out.as_mut_ptr()),
                    ),
                    ("GetReal(value=NULL)", (f.fmi2GetReal)(c, &k, 1, null_mut())),
                    (
                        "GetBoolean(value=NULL)",
                        (f.fmi2GetBoolean)(c, &b, 1, null_mut()),
                    ),
                    (
                        "GetBoolean(vr=NULL)",
                        (f.fmi2GetBoolean)(c, null(), 1, bout.as_mut_ptr()),
                    ),
                    (
                        "GetInteger(vr=NULL)",
                        (f.fmi2GetInteger)(c, null(), 1, null_mut()),
                    ),
                    (
                        "GetString(vr=NULL)",
                        (f.fmi2GetString)(c, null(), 1, null_mut()),
                    ),
                    ("SetReal(value=NULL)", (f.fmi2SetReal)(c, &ft, 1, null())),
                    ("SetReal(vr=NULL)", (f.fmi2SetReal)(c, null(), 1, &1.0)),
                    (
                        "SetBoolean(value=NULL)",
                        (f.fmi2SetBoolean)(c, &b, 1, null()),
                    ),
                    (
                        "SetInteger(vr=NULL)",
                        (f.fmi2SetInteger)(c, null(), 1, null()),
                    ),
                    (
                        "SetString(vr=NULL)",
                        (f.fmi2SetString)(c, null(), 1, null()),
                    ),
                    ("GetFMUstate(NULL)", (f.fmi2GetFMUstate)(c, null_mut())),
                    ("SetFMUstate(NULL)", (f.fmi2SetFMUstate)(c, null_mut())),
                    (
                        "SerializedFMUstateSize(NULL state)",
                        (f.fmi2SerializedFMUstateSize)(c, null_mut(), &mut 0),
                    ),
                    (
                        "SerializeFMUstate(NULL state)",
                        (f.fmi2SerializeFMUstate)(c, null_mut(), null_mut(), 0),
                    ),
                    (
                        "DeSerializeFMUstate(bytes=NULL)",
                        (f.fmi2DeSerializeFMUstate)(c, null(), 10, &mut null_mut()),
                    ),
                    (
                        "DeSerializeFMUstate(state=NULL)",
                        (f.fmi2DeSerializeFMUstate)(c, [0i8; 4].as_ptr(), 4, null_mut()),
                    ),
                    (
                        "GetStatus(value=NULL)",
                        (f.fmi2GetStatus)(c, fmi2StatusKind::fmi2DoStepStatus, null_mut()),
                    ),
                    (
                        "GetRealStatus(value=NULL)",
                        (f.fmi2GetRealStatus)(
                            c,
                            fmi2StatusKind::fmi2LastSuccessfulTime,
                            null_mut(),
                        ),
                    ),
                    (
                        "GetRealStatus(kind=99)",
                        get_real_status(c, 99, out.as_mut_ptr()),
                    ),
                    (
                        "GetRealStatus(kind=-1)",
                        get_real_status(c, -1, out.as_mut_ptr()),
                    ),
                    (
                        "GetBooleanStatus(value=NULL)",
                        (f.fmi2GetBooleanStatus)(c, fmi2StatusKind::fmi2Terminated, null_mut()),
                    ),
                    (
                        "GetStringStatus(value=NULL)",
                        (f.fmi2GetStringStatus)(c, fmi2StatusKind::fmi2PendingStatus, null_mut()),
                    ),
                ]
            }
        });
        for (what, status) in &statuses {
            assert_eq!(*status, e, "{what} in {s:?}");
            count += 1;
        }
        // fmi2FreeFMUstate(NULL) and of a NULL state are ignored, as the standard says.
        let ok = inst.with_raw(|f, c| {
            let mut st: fmi2FMUstate = null_mut();
            // SAFETY: NULL arguments the standard allows.
            unsafe {
                [
                    (f.fmi2FreeFMUstate)(c, null_mut()),
                    (f.fmi2FreeFMUstate)(c, &mut st),
                ]
            }
        });
        assert_eq!(
            ok,
            [fmi2Status::fmi2OK; 2],
            "fmi2FreeFMUstate(NULL) in {s:?}"
        );
        assert_eq!(
            snapshot(&mut inst),
            before,
            "NULL arguments changed the {s:?} instance"
        );
        go_on(&mut inst, &format!("NULL arguments in {s:?}"));
    }
    println!("NULL component: 30 functions refused; NULL/out-of-range arguments: {count} refusals");
}

// ------------------------------------------------------------------------------------------
// 3. Independent instances and threads
// ------------------------------------------------------------------------------------------

/// The UDDS force demand (paper's method, default parameters, flat road) as one
/// (traction, brake) pair per 1 s interval: the demand of the sample that ends the interval.
fn udds_forces() -> Vec<(f64, f64)> {
    let cycle = Cycle::builtin("udds").unwrap();
    let series = demand::series(&cycle, &Params::default(), 0.0);
    assert!(series.windows(2).all(|w| w[1].t_s - w[0].t_s == 1.0));
    series[1..]
        .iter()
        .map(|s| (s.f_traction_n, s.f_brake_n))
        .collect()
}

/// Runs the UDDS trace (forces held per 1 s, stepped at 0.1 s) on a fresh instance with mass
/// `m`; returns the bits of every Real output after every step.
fn run_udds(fmu: &Fmu, forces: &[(f64, f64)], m: f64) -> Vec<u64> {
    let mut inst = common::initialized(fmu, "udds", &[("m", m)]);
    let inputs = [vr(&inst, "F_traction"), vr(&inst, "F_brake")];
    let outs = output_vrs(&inst);
    common::step_forces(&mut inst, inputs, &outs, forces, 0.0)
}

/// The same trace with the physics called directly: v and x after every step.
fn udds_reference(forces: &[(f64, f64)], m: f64) -> Vec<(u64, u64)> {
    let p = Params {
        m,
        ..Params::default()
    };
    let mut s = State::default();
    let mut out = Vec::new();
    for &(f_traction, f_brake) in forces {
        let u = Inputs {
            f_traction,
            f_brake,
            theta: 0.0,
            v_wind: 0.0,
        };
        for _ in 0..UDDS_SUBSTEPS {
            s = model::advance(&p, &u, s, UDDS_H);
            out.push((s.v.to_bits(), s.x.to_bits()));
        }
    }
    out
}

#[test]
fn two_instances_with_different_parameters_step_independently() {
    let fmu = open();
    let mut a = fmu.instantiate("a", false).unwrap();
    let mut b = fmu.instantiate("b", false).unwrap();
    for (inst, m, cd) in [(&mut a, 1000.0, 0.25), (&mut b, 2500.0, 0.45)] {
        inst.setup_experiment(None, 0.0, None).unwrap();
        inst.enter_initialization_mode().unwrap();
        inst.set_real_by_name("m", m).unwrap();
        inst.set_real_by_name("C_d", cd).unwrap();
        inst.exit_initialization_mode().unwrap();
    }
    let mut rng = Rng::new(7);
    let mut ta = 0.0;
    let mut tb = 0.0;
    let (mut sa, mut sb) = (State::default(), State::default());
    let pa = Params {
        m: 1000.0,
        c_d: 0.25,
        ..Params::default()
    };
    let pb = Params {
        m: 2500.0,
        c_d: 0.45,
        ..Params::default()
    };
    for _ in 0..500 {
        // Interleave: random inputs and step sizes to each, in random order.
        let ua = Inputs {
            f_traction: rng.range(0.0, 3000.0),
            f_brake: if rng.chance(0.3) {
                rng.range(0.0, 4000.0)
            } else {
                0.0
            },
            theta: rng.range(-0.1, 0.1),
            v_wind: 0.0,
        };
        let ub = Inputs {
            f_traction: rng.range(0.0, 3000.0),
            f_brake: 0.0,
            theta: 0.0,
            v_wind: 0.0,
        };
        let (ha, hb) = (rng.log_uniform(1e-3, 5.0), rng.log_uniform(1e-3, 5.0));
        let first_a = rng.chance(0.5);
        for turn in 0..2 {
            if (turn == 0) == first_a {
                a.set_real_by_name("F_traction", ua.f_traction).unwrap();
                a.set_real_by_name("F_brake", ua.f_brake).unwrap();
                a.set_real_by_name("theta", ua.theta).unwrap();
                a.do_step(ta, ha, true).unwrap();
                ta += ha;
                sa = model::advance(&pa, &ua, sa, ha);
            } else {
                b.set_real_by_name("F_traction", ub.f_traction).unwrap();
                b.do_step(tb, hb, true).unwrap();
                tb += hb;
                sb = model::advance(&pb, &ub, sb, hb);
            }
        }
        for (inst, s, name) in [(&mut a, sa, "a"), (&mut b, sb, "b")] {
            let got = inst.get_real(&[vr(inst, "v"), vr(inst, "x")]).unwrap();
            assert_eq!(bits(&got), bits(&[s.v, s.x]), "instance {name}");
        }
    }
    assert_eq!(a.get_real_by_name("m").unwrap(), 1000.0);
    assert_eq!(b.get_real_by_name("m").unwrap(), 2500.0);
}

/// 16 threads, each with its own instance (and its own mass, so that cross-talk would show),
/// run the full UDDS force trace at the same time; every output of every step is bit-identical
/// to the same run done alone on one thread, and v, x to the physics called directly.
#[test]
fn sixteen_threads_run_udds_bit_identical_to_single_threaded() {
    let fmu = open();
    let forces = udds_forces();
    assert_eq!(forces.len(), 1369);
    let masses: Vec<f64> = (0..16).map(|i| 1200.0 + 25.0 * i as f64).collect();
    let t0 = std::time::Instant::now();
    let alone: Vec<Vec<u64>> = masses.iter().map(|&m| run_udds(&fmu, &forces, m)).collect();
    let single = t0.elapsed();
    let barrier = std::sync::Barrier::new(masses.len());
    let t0 = std::time::Instant::now();
    let threaded: Vec<Vec<u64>> = std::thread::scope(|scope| {
        let handles: Vec<_> = masses
            .iter()
            .map(|&m| {
                let (fmu, forces, barrier) = (&fmu, &forces, &barrier);
                scope.spawn(move || {
                    barrier.wait();
                    run_udds(fmu, forces, m)
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let parallel = t0.elapsed();
    let n_out = output_vrs(&fmu.instantiate("count", false).unwrap()).len();
    for (i, (a, b)) in alone.iter().zip(&threaded).enumerate() {
        assert_eq!(a.len(), forces.len() * UDDS_SUBSTEPS * n_out);
        assert!(
            a == b,
            "thread {i} (m = {}) differs from its single-threaded run",
            masses[i]
        );
        let reference = udds_reference(&forces, masses[i]);
        for (k, (v, x)) in reference.iter().enumerate() {
            // Outputs in model-description order: v, x, a, ...
            assert_eq!(
                (a[k * n_out], a[k * n_out + 1]),
                (*v, *x),
                "m = {}, step {k}",
                masses[i]
            );
        }
    }
    // Different masses really give different runs (the comparison above is not vacuous).
    assert_ne!(alone[0], alone[15]);
    println!(
        "UDDS x16: {} steps each; single-threaded {single:?}, 16 threads {parallel:?}",
        forces.len() * UDDS_SUBSTEPS
    );
}

// ------------------------------------------------------------------------------------------
// 4. fmi2Reset and FMU states
// ------------------------------------------------------------------------------------------

/// Every variable's value, bit for bit: Reals then Booleans, in model-description order.
fn read_all(inst: &mut Instance) -> (Vec<u64>, Vec<bool>) {
    let (r, b) = all_vrs(inst);
    (
        bits(&inst.get_real(&r).unwrap()),
        inst.get_boolean(&b).unwrap(),
    )
}

/// Sets every parameter away from its start value, inputs too, runs a while with a stop time.
fn make_used(inst: &mut Instance, rng: &mut Rng) {
    inst.setup_experiment(Some(1e-6), 3.0, Some(100.0)).unwrap();
    inst.enter_initialization_mode().unwrap();
    let md = inst.model_description().clone();
    for v in &md.model_variables {
        if v.causality != Causality::Parameter {
            continue;
        }
        match v.start() {
            Some(Value::Real(x)) => inst
                .set_real(&[v.value_reference], &[x * 1.5 + 0.25])
                .unwrap(),
            Some(Value::Boolean(x)) => inst.set_boolean(&[v.value_reference], &[!x]).unwrap(),
            other => panic!("{}: {other:?}", v.name),
        }
    }
    inst.exit_initialization_mode().unwrap();
    let mut t = 3.0;
    for _ in 0..20 {
        inst.set_real_by_name("F_traction", rng.range(0.0, 3000.0))
            .unwrap();
        inst.set_real_by_name("F_brake", rng.range(0.0, 500.0))
            .unwrap();
        inst.set_real_by_name("theta", rng.range(-0.2, 0.2))
            .unwrap();
        inst.do_step(t, 1.0, true).unwrap();
        t += 1.0;
    }
}

/// A fixed scenario from initialization on: the bits of every output after every step.
fn scenario(inst: &mut Instance, seed: u64, steps: usize) -> Vec<u64> {
    let mut rng = Rng::new(seed);
    let outs = output_vrs(inst);
    let mut t = inst
        .get_real_status(fmi2StatusKind::fmi2LastSuccessfulTime)
        .unwrap();
    let mut out = Vec::new();
    for _ in 0..steps {
        inst.set_real_by_name("F_traction", rng.range(0.0, 3000.0))
            .unwrap();
        inst.set_real_by_name(
            "F_brake",
            if rng.chance(0.3) {
                rng.range(0.0, 6000.0)
            } else {
                0.0
            },
        )
        .unwrap();
        inst.set_real_by_name("theta", rng.range(-0.15, 0.15))
            .unwrap();
        let h = rng.log_uniform(1e-3, 10.0);
        inst.do_step(t, h, true).unwrap();
        t += h;
        out.push(t.to_bits());
        out.extend(bits(&inst.get_real(&outs).unwrap()));
    }
    out
}

/// fmi2Reset from each reachable state brings back every start value: after re-initializing,
/// every variable reads back bit-identical to a fresh instance's (and the ones with a start
/// attribute to the XML's), the stop time is gone, and a run is identical to a fresh run.
#[test]
fn reset_restores_every_start_value() {
    let fmu = open();
    let mut fresh = fmu.instantiate("fresh", false).unwrap();
    fresh.setup_experiment(None, 0.0, None).unwrap();
    fresh.enter_initialization_mode().unwrap();
    let fresh_init = read_all(&mut fresh);
    fresh.exit_initialization_mode().unwrap();
    let fresh_after = read_all(&mut fresh);
    let fresh_run = scenario(&mut fresh, 11, 50);

    // The XML's start values, as the importer sees them.
    let md = fresh.model_description().clone();
    let (real_vrs, bool_vrs) = all_vrs(&fresh);
    let mut with_start = 0;
    for v in &md.model_variables {
        let Some(start) = v.start() else { continue };
        with_start += 1;
        match start {
            Value::Real(x) => {
                let i = real_vrs
                    .iter()
                    .position(|r| *r == v.value_reference)
                    .unwrap();
                assert_eq!(
                    fresh_init.0[i],
                    x.to_bits(),
                    "{} reads its start value",
                    v.name
                );
            }
            Value::Boolean(x) => {
                let i = bool_vrs
                    .iter()
                    .position(|r| *r == v.value_reference)
                    .unwrap();
                assert_eq!(fresh_init.1[i], x, "{}", v.name);
            }
            other => panic!("{other:?}"),
        }
    }
    let settable = md
        .model_variables
        .iter()
        .filter(|v| matches!(v.causality, Causality::Input | Causality::Parameter))
        .count();
    assert_eq!(
        with_start, settable,
        "inputs and parameters have start values"
    );
    assert!(with_start >= 15, "the paper's 15 and the extensions");

    for from in REACHABLE {
        let mut rng = Rng::new(3);
        let mut inst = fmu.instantiate("reset", false).unwrap();
        make_used(&mut inst, &mut rng);
        match from {
            Reach::Instantiated => {
                inst.reset().unwrap();
                inst.set_real_by_name("m", 999.0).unwrap();
            }
            Reach::InitializationMode => {
                inst.reset().unwrap();
                inst.setup_experiment(None, 5.0, Some(6.0)).unwrap();
                inst.enter_initialization_mode().unwrap();
                inst.set_real_by_name("v0", 3.0).unwrap();
            }
            Reach::StepComplete => {}
            Reach::Terminated => inst.terminate().unwrap(),
        }
        assert_eq!(phase(&mut inst), from.phase());
        inst.reset().unwrap();
        assert_eq!(phase(&mut inst), Phase::Instantiated, "reset from {from:?}");
        inst.setup_experiment(None, 0.0, None).unwrap();
        inst.enter_initialization_mode().unwrap();
        assert_eq!(
            read_all(&mut inst),
            fresh_init,
            "after reset from {from:?}, init mode"
        );
        inst.exit_initialization_mode().unwrap();
        assert_eq!(
            read_all(&mut inst),
            fresh_after,
            "after reset from {from:?}, initialized"
        );
        // No stop time survives the reset (the used instance had 100, or 6).
        let run = scenario(&mut inst, 11, 50);
        assert!(
            run == fresh_run,
            "run after reset from {from:?} differs from a fresh run"
        );
        // Each step wrote its end time, then the outputs: the time of the last one.
        let t = f64::from_bits(run[run.len() - 1 - output_vrs(&inst).len()]);
        inst.do_step(t, 200.0, true)
            .unwrap_or_else(|e| panic!("reset from {from:?} kept a stop time: {e}"));
    }
}

/// Get/set FMU state and serialize/deserialize: the run resumes bit-identically (whole
/// trajectories compared), in the same instance, in another instance, and in an instance of
/// another load of the FMU; bytes round-trip exactly; states survive fmi2Reset.
#[test]
fn fmu_state_round_trips_and_resumes_bit_exactly() {
    let fmu = open();
    let mut inst = common::initialized(&fmu, "state", &[("v0", 12.0)]);
    let _prefix = scenario(&mut inst, 21, 150);
    let saved = inst.get_fmu_state().unwrap();
    let bytes = inst.serialize_fmu_state(&saved).unwrap();
    let tail = scenario(&mut inst, 22, 250);

    // Same instance, fmi2SetFMUstate.
    inst.set_fmu_state(&saved).unwrap();
    assert!(
        scenario(&mut inst, 22, 250) == tail,
        "resume after fmi2SetFMUstate"
    );
    // Same instance, from the bytes.
    let restored = inst.deserialize_fmu_state(&bytes).unwrap();
    assert_eq!(
        inst.serialize_fmu_state(&restored).unwrap(),
        bytes,
        "bytes round-trip"
    );
    inst.set_fmu_state(&restored).unwrap();
    assert!(
        scenario(&mut inst, 22, 250) == tail,
        "resume after deserialize"
    );
    // fmi2GetFMUstate into an existing state overwrites it in place.
    let mut reused = inst.get_fmu_state().unwrap();
    inst.set_fmu_state(&saved).unwrap();
    inst.update_fmu_state(&mut reused).unwrap();
    assert_eq!(inst.serialize_fmu_state(&reused).unwrap(), bytes);
    // States survive fmi2Reset (README) and bring the phase back with them.
    inst.reset().unwrap();
    inst.set_fmu_state(&saved).unwrap();
    assert_eq!(phase(&mut inst), Phase::StepComplete);
    assert!(
        scenario(&mut inst, 22, 250) == tail,
        "resume after reset + set"
    );

    // Another, fresh instance (still in instantiated), and another load of the FMU.
    let other_fmu = open();
    for (name, f) in [("same load", &fmu), ("other load", &other_fmu)] {
        let mut other = f.instantiate("other", false).unwrap();
        let s = other.deserialize_fmu_state(&bytes).unwrap();
        other.set_fmu_state(&s).unwrap();
        assert_eq!(snapshot(&mut other), bytes, "{name}");
        assert!(scenario(&mut other, 22, 250) == tail, "resume in {name}");
    }

    // A state taken in initialization mode, set in stepComplete, goes back to that mode.
    let mut a = fmu.instantiate("phases", false).unwrap();
    a.setup_experiment(None, 0.0, None).unwrap();
    a.enter_initialization_mode().unwrap();
    let in_init = a.get_fmu_state().unwrap();
    a.exit_initialization_mode().unwrap();
    let _ = scenario(&mut a, 1, 5);
    a.set_fmu_state(&in_init).unwrap();
    assert_eq!(phase(&mut a), Phase::InitializationMode);
    a.exit_initialization_mode().unwrap();
    let t = a
        .get_real_status(fmi2StatusKind::fmi2LastSuccessfulTime)
        .unwrap();
    assert_eq!(t, 0.0);
}

/// States the instance did not hand out are refused without being dereferenced: another
/// instance's state, a freed one, and garbage pointers.
#[test]
fn foreign_freed_and_garbage_state_pointers_are_refused() {
    let fmu = open();
    let mut a = drive(&fmu, Reach::StepComplete);
    let mut b = drive(&fmu, Reach::StepComplete);
    let before = snapshot(&mut a);
    let b_state = b.with_raw(|f, c| unsafe { raw_state(f, c) });
    let mut junk = [0u64; 64];
    let garbage: [fmi2FMUstate; 3] = [
        junk.as_mut_ptr().cast(),
        0x10 as fmi2FMUstate,
        usize::MAX as fmi2FMUstate,
    ];
    let statuses = a.with_raw(|f, c| {
        // SAFETY: the FMU must recognise these pointers as not its own before any use.
        unsafe {
            let freed = raw_state(f, c);
            raw_free(f, c, freed);
            let mut out = Vec::new();
            for s in [b_state, freed].iter().chain(&garbage) {
                let mut size = 0usize;
                let mut buf = [0i8; 512];
                let mut ptr = *s;
                out.push((f.fmi2SetFMUstate)(c, *s));
                out.push((f.fmi2SerializedFMUstateSize)(c, *s, &mut size));
                out.push((f.fmi2SerializeFMUstate)(
                    c,
                    *s,
                    buf.as_mut_ptr(),
                    buf.len(),
                ));
                out.push((f.fmi2FreeFMUstate)(c, &mut ptr));
                assert_eq!(ptr, *s, "a refused free leaves the pointer");
                out.push((f.fmi2GetFMUstate)(c, &mut ptr)); // overwrite-in-place of a foreign one
            }
            out
        }
    });
    assert_eq!(statuses.len(), 25);
    assert!(
        statuses.iter().all(|s| *s == fmi2Status::fmi2Error),
        "{statuses:?}"
    );
    assert_eq!(snapshot(&mut a), before);
    assert_eq!(junk, [0u64; 64], "the garbage state was not written");
    go_on(&mut a, "after foreign states");
    // b's state is still fine in b.
    b.with_raw(|f, c| unsafe {
        assert_eq!((f.fmi2SetFMUstate)(c, b_state), fmi2Status::fmi2OK);
        raw_free(f, c, b_state);
    });
}

/// FNV-1a 64, the checksum the serialized format documents (written here independently).
fn fnv1a(data: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in data {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// Deserializing `bytes` must be refused with fmi2Error and a logged reason.
fn assert_refused(inst: &mut Instance, bytes: &[u8], what: &str) {
    match inst.deserialize_fmu_state(bytes) {
        Err(Error::Fmi(e)) => {
            assert_eq!(e.status, fmi2Status::fmi2Error, "{what}");
            assert_logged_error(&e.log, "fmi2DeSerializeFMUstate", what);
        }
        Err(e) => panic!("{what}: unexpected error {e}"),
        Ok(_) => panic!("{what}: a damaged serialized state was accepted"),
    }
}

/// A corrupted serialized state (each byte flipped in turn with several patterns, and many
/// random multi-byte corruptions) or a truncated one (every shorter length) or an extended one
/// is refused with fmi2Error; the instance is unchanged and resumes its run bit-exactly.
#[test]
fn corrupted_or_truncated_serialized_states_are_refused() {
    let fmu = open();
    let mut inst = common::initialized(&fmu, "corrupt", &[]);
    let _ = scenario(&mut inst, 5, 40);
    let state = inst.get_fmu_state().unwrap();
    let good = inst.serialize_fmu_state(&state).unwrap();
    let tail = scenario(&mut inst, 6, 40);
    inst.set_fmu_state(&state).unwrap();
    let before = snapshot(&mut inst);
    assert_eq!(before, good);

    let mut attempts = 0;
    for i in 0..good.len() {
        for mask in [0x01u8, 0x02, 0x04, 0x08, 0x10, 0x20, 0x40, 0x80, 0xFF] {
            let mut bad = good.clone();
            bad[i] ^= mask;
            assert_refused(&mut inst, &bad, &format!("byte {i} ^ {mask:#04x}"));
            attempts += 1;
        }
    }
    let mut rng = Rng::new(99);
    for k in 0..3000 {
        let mut bad = good.clone();
        for _ in 0..2 + rng.below(30) {
            let i = rng.below(bad.len());
            bad[i] = bad[i].wrapping_add(1 + rng.below(255) as u8);
        }
        if bad != good {
            assert_refused(&mut inst, &bad, &format!("random corruption {k}"));
            attempts += 1;
        }
    }
    for len in 0..good.len() {
        assert_refused(&mut inst, &good[..len], &format!("truncated to {len}"));
        attempts += 1;
    }
    for extra in 1..=16 {
        let mut long = good.clone();
        long.extend(std::iter::repeat_n(0u8, extra));
        assert_refused(&mut inst, &long, &format!("extended by {extra}"));
        attempts += 1;
    }
    assert_eq!(
        snapshot(&mut inst),
        before,
        "refused states changed the instance"
    );
    assert!(
        scenario(&mut inst, 6, 40) == tail,
        "the instance resumes bit-exactly"
    );
    println!(
        "serialized state of {} bytes: {attempts} damaged variants refused",
        good.len()
    );
}

/// Offsets of the documented format (src/fmi2/state.rs) in a state of this FMU.
struct Layout {
    guid: usize,
    phase: usize,
    n_real: usize,
}

fn layout(bytes: &[u8]) -> Layout {
    let glen = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let payload = 16 + glen + 8;
    Layout {
        guid: 16,
        phase: payload,
        n_real: payload + 1 + 8 + 8 + 1 + 8 + 1,
    }
}

/// The state of an instance in stepComplete forged by `forge` (from the good bytes and their
/// [`Layout`]) into named variants: each, re-sealed with a correct checksum, is refused, and the
/// instance is unchanged and goes on.
fn refuses_sealed(
    fmu: &Fmu,
    what: &str,
    forge: impl FnOnce(&[u8], &Layout) -> Vec<(String, Vec<u8>)>,
) {
    let mut inst = drive(fmu, Reach::StepComplete);
    let good = snapshot(&mut inst);
    for (case, bytes) in forge(&good, &layout(&good)) {
        assert_refused(&mut inst, &reseal(bytes), &case);
    }
    assert_eq!(snapshot(&mut inst), good);
    go_on(&mut inst, &format!("after {what}"));
}

/// Re-seals `bytes` with a correct checksum, to test the checks behind the checksum.
fn reseal(mut bytes: Vec<u8>) -> Vec<u8> {
    let n = bytes.len() - 8;
    let sum = fnv1a(&bytes[..n]);
    bytes[n..].copy_from_slice(&sum.to_le_bytes());
    bytes
}

/// States with a valid checksum but wrong content are refused on their own merits: another
/// FMU's GUID, another format version, a wrong variable count, a flag that is not 0/1, a phase
/// byte that is no phase.
#[test]
fn sealed_but_inconsistent_states_are_refused() {
    let fmu = open();
    refuses_sealed(&fmu, "inconsistent states", |good, l| {
        assert_eq!(&good[..8], b"FMI2CORE");
        assert_eq!(
            reseal(good.to_vec()),
            good,
            "the checksum is FNV-1a as documented"
        );
        let mut cases: Vec<(String, Vec<u8>)> = Vec::new();
        let mut g = good.to_vec();
        g[l.guid + 1] ^= 0x01;
        cases.push(("another GUID".into(), g));
        let mut v = good.to_vec();
        v[8..12].copy_from_slice(&(state::FORMAT_VERSION + 1).to_le_bytes());
        cases.push(("the next format version".into(), v));
        let mut n = good.to_vec();
        n[l.n_real] -= 1;
        cases.push(("one Real fewer announced".into(), n));
        for p in [0u8, 3, 5, 255] {
            let mut b = good.to_vec();
            b[l.phase] = p;
            cases.push((format!("phase byte {p}"), b));
        }
        let mut f = good.to_vec();
        f[l.phase + 1 + 8 + 8] = 2; // stop-time flag
        cases.push(("stop-time flag 2".into(), f));
        cases
    });
}

// ------------------------------------------------------------------------------------------
// 5. Exactness through the C API
// ------------------------------------------------------------------------------------------

fn random_params(rng: &mut Rng) -> Params {
    Params {
        m: rng.range(500.0, 3000.0),
        g: rng.range(9.78, 9.83),
        cr: rng.range(0.005, 0.03),
        rho_a: rng.range(1.0, 1.3),
        a_f: rng.range(1.5, 3.0),
        c_d: rng.range(0.2, 0.5),
        ..Params::default()
    }
}

/// [`random_params`], and in half the cases a rotating mass and a linear road-load term.
fn random_extended_params(rng: &mut Rng) -> Params {
    let p = random_params(rng);
    if rng.chance(0.5) {
        return p;
    }
    Params {
        m_rot: rng.range(0.0, 150.0),
        f1: rng.range(0.0, 20.0),
        ..p
    }
}

/// A fresh instance initialized with `p`, `v0`, `x0`.
fn init_with(fmu: &Fmu, p: &Params, v0: f64, x0: f64) -> Instance {
    let named = Params::NAMES.into_iter().zip(p.to_array());
    let sets: Vec<_> = named.chain([("v0", v0), ("x0", x0)]).collect();
    common::initialized(fmu, "exact", &sets)
}

/// Random piecewise-constant traction, brake and slope, each piece held over 1 to 5 random
/// steps of 1e-4 s to 100 s: every output after every step equals the physics called directly
/// on the same sequence (`model::advance`, `model::forces`, the energies summed from
/// `model::advance_with_energy`), bit for bit.
#[test]
fn random_sequences_match_the_physics_bit_exactly() {
    let fmu = open();
    let mut rng = Rng::new(2024);
    let mut steps = 0;
    let mut stops = 0;
    let mut rollbacks = 0;
    let mut named = 0;
    for case in 0..60 {
        let p = random_extended_params(&mut rng);
        let windy = rng.chance(0.5);
        let v0 = if rng.chance(0.5) {
            0.0
        } else {
            rng.range(-5.0, 40.0)
        };
        let x0 = rng.range(-100.0, 100.0);
        let mut inst = init_with(&fmu, &p, v0, x0);
        let (ft, fb, th, wind) = (
            vr(&inst, "F_traction"),
            vr(&inst, "F_brake"),
            vr(&inst, "theta"),
            vr(&inst, "v_wind"),
        );
        let outs = output_vrs(&inst);
        let md = inst.model_description().clone();
        let out_names: Vec<&str> = md
            .model_variables
            .iter()
            .filter(|v| v.causality == Causality::Output && v.variable_type() == VariableType::Real)
            .map(|v| v.name.as_str())
            .collect();
        let mut s = State { x: x0, v: v0 };
        // The energies, accumulated step by step as the FMU does (same order, so bit for bit).
        let mut e = [0.0; 6];
        let mut t = 0.0;
        for _piece in 0..120 {
            let u = Inputs {
                f_traction: if rng.chance(0.2) {
                    0.0
                } else {
                    rng.range(0.0, 4000.0)
                },
                f_brake: if rng.chance(0.6) {
                    0.0
                } else {
                    rng.range(0.0, 8000.0)
                },
                theta: if rng.chance(0.3) {
                    0.0
                } else {
                    rng.range(-0.25, 0.25)
                },
                v_wind: if windy && rng.chance(0.7) {
                    rng.range(-15.0, 15.0)
                } else {
                    0.0
                },
            };
            inst.set_real(
                &[ft, fb, th, wind],
                &[u.f_traction, u.f_brake, u.theta, u.v_wind],
            )
            .unwrap();
            for _ in 0..1 + rng.below(5) {
                let h = rng.log_uniform(1e-4, 100.0);
                inst.do_step(t, h, true).unwrap();
                t += h;
                let before = s;
                let flows;
                (s, flows) = model::advance_with_energy(&p, &u, s, h);
                assert_eq!(s, model::advance(&p, &u, before, h), "one step, one state");
                for (acc, de) in e.iter_mut().zip([
                    flows.traction,
                    flows.brake,
                    flows.aero,
                    flows.roll,
                    flows.potential,
                    flows.linear,
                ]) {
                    *acc += de;
                }
                if before.v != 0.0 && s.v == 0.0 {
                    stops += 1;
                }
                if s.v < 0.0 && before.v >= 0.0 {
                    rollbacks += 1;
                }
                let f = model::forces(&p, &u, s.v);
                // The powers -f v of the forces, in the order of ENERGIES.
                let powers = [
                    u.f_traction * s.v,
                    0.0 - f.f_brake * s.v,
                    0.0 - f.f_aero * s.v,
                    0.0 - f.f_roll * s.v,
                    0.0 - f.f_slope * s.v,
                    0.0 - f.f_linear * s.v,
                ];
                // The physics of each output, by name; each power found as the derivative of its
                // energy in the XML.
                let physics = |name: &str| -> Option<f64> {
                    Some(match name {
                        "v" => s.v,
                        "x" => s.x,
                        "a" => f.a,
                        "F_aero" => 0.0 - f.f_aero,
                        "F_roll" => 0.0 - f.f_roll,
                        "F_slope" => 0.0 - f.f_slope,
                        "F_traction_applied" => u.f_traction,
                        "F_brake_applied" => u.f_brake,
                        _ => match ENERGIES.iter().position(|n| *n == name) {
                            Some(k) => e[k],
                            None => powers[energy_of_power(&md, name)?],
                        },
                    })
                };
                // The binding's outputs, for those the physics above does not name.
                let binding = vehicle_body::outputs(&p, &u, s.v, false);
                let of_binding = |name: &str| {
                    let k = vehicle_body::vars::Outputs::NAMES
                        .iter()
                        .filter(|n| md.variable(n).unwrap().variable_type() == VariableType::Real)
                        .position(|n| *n == name)?;
                    Some(binding.reals()[k])
                };
                let expected: Vec<f64> = out_names
                    .iter()
                    .map(|&name| {
                        let want = physics(name)
                            .or_else(|| of_binding(name))
                            .unwrap_or_else(|| panic!("output {name}: no reference"));
                        named += physics(name).is_some() as usize;
                        want
                    })
                    .collect();
                let got = inst.get_real(&outs).unwrap();
                assert_eq!(
                    bits(&got),
                    bits(&expected),
                    "case {case}, t = {t}: got {got:?}, expected {expected:?}"
                );
                steps += 1;
            }
        }
    }
    assert!(
        stops > 50 && rollbacks > 10,
        "stops {stops}, roll-backs {rollbacks}"
    );
    // v, x, a, the five forces, the six energies and their six powers: against the physics.
    assert_eq!(
        named,
        20 * steps,
        "outputs checked against the physics by name"
    );
    println!("bit-exact: {steps} random steps in 60 cases ({stops} stops, {rollbacks} roll-backs)");
}

/// `ln(cosh y)` for `y >= 0`, accurate to a few ulps relative.
fn ln_cosh(y: f64) -> f64 {
    if y < 1.0 {
        let s = (0.5 * y).sinh();
        (2.0 * s * s).ln_1p()
    } else {
        y - std::f64::consts::LN_2 + (-2.0 * y).exp().ln_1p()
    }
}

fn close(got: f64, expected: f64, floor: f64) -> bool {
    (got - expected).abs() <= 1e-9 * expected.abs() + floor
}

/// Independent analytic solutions, written here from the ODE
/// `m dv/dt = F_t - F_b - Cr m g - k v^2` (flat road), against the FMU stepped at random sizes
/// from 1e-4 s to 100 s, to 1e-9 relative:
/// - from rest with `F_t > F_b + Cr m g` (`f` the net force): `v = w tanh(g t)`,
///   `x = ln cosh(g t) / beta`, with `w = sqrt(f/k)`, `g = sqrt(f k)/m`, `beta = k/m`;
///   from rest with `F_t <= F_b + Cr m g`: held, `v = 0`, `x = x0`;
/// - coast-down (no traction, no brake) from `v0 > 0` with `R = Cr m g`:
///   `v = w tan(phi0 - g t)`, `phi0 = atan(v0/w)`, `w = sqrt(R/k)`, `g = sqrt(R k)/m`, until the
///   stop at `phi0/g`, then at rest; `beta x = ln(cos(phi0 - g t)/cos(phi0))`, written as
///   `ln(1 + r sin(g t) - 2 sin^2(g t/2))`, `r = v0/w`; stop distance `ln(1 + r^2)/(2 beta)`;
/// - coast-down on drag alone (`Cr = 0`): `v = v0/(1 + beta v0 t)`, `x = ln(1 + beta v0 t)/beta`.
///
/// Speeds near a stop carry the unavoidable cancellation of `phi0 - g t` (about 1 ulp of
/// `phi0` in either evaluation), so speeds get an absolute floor of 1e-13 v0 besides the
/// relative 1e-9.
#[test]
fn analytic_segments_from_rest_and_coast_downs_match_to_1e_minus_9() {
    let fmu = open();
    let mut rng = Rng::new(77);
    let mut checks = 0;
    let mut held = 0;
    let mut stopped = 0;
    for case in 0..450 {
        let kind = case % 3;
        let mut p = random_params(&mut rng);
        if kind == 2 {
            p.cr = 0.0;
        }
        let k = p.drag_k();
        let beta = k / p.m;
        let roll = p.cr * p.m * p.g;
        let v0 = if kind == 0 {
            0.0
        } else {
            rng.log_uniform(0.5, 60.0)
        };
        let mut inst = init_with(&fmu, &p, v0, 0.0);
        let (ft, fb) = if kind == 0 {
            // Mostly moving off, sometimes held by brake and rolling resistance.
            let fb = if rng.chance(0.5) {
                0.0
            } else {
                rng.range(0.0, 1500.0)
            };
            (rng.range(0.0, 5000.0), fb)
        } else {
            (0.0, 0.0)
        };
        inst.set_real_by_name("F_traction", ft).unwrap();
        inst.set_real_by_name("F_brake", fb).unwrap();
        let (v_ref, x_ref) = (vr(&inst, "v"), vr(&inst, "x"));
        let mut t = 0.0;
        for _ in 0..30 {
            let h = rng.log_uniform(1e-4, 100.0);
            inst.do_step(t, h, true).unwrap();
            t += h;
            let got = inst.get_real(&[v_ref, x_ref]).unwrap();
            let (v, x) = (got[0], got[1]);
            let (ve, xe, floor) = match kind {
                0 => {
                    let f = ft - fb - roll;
                    if f <= 0.0 {
                        held += 1;
                        (0.0, 0.0, 0.0)
                    } else {
                        let w = (f / k).sqrt();
                        let gam = (f * k).sqrt() / p.m;
                        (w * (gam * t).tanh(), ln_cosh(gam * t) / beta, 0.0)
                    }
                }
                1 => {
                    let w = (roll / k).sqrt();
                    let gam = (roll * k).sqrt() / p.m;
                    let r = v0 / w;
                    let phi0 = r.atan();
                    let tau = gam * t;
                    if tau >= phi0 {
                        stopped += 1;
                        (0.0, 0.5 * (r * r).ln_1p() / beta, 0.0)
                    } else {
                        let half = (0.5 * tau).sin();
                        let y = (r * tau.sin() - 2.0 * half * half).ln_1p() / beta;
                        (w * (phi0 - tau).tan(), y, 1e-13 * v0)
                    }
                }
                _ => {
                    let q = beta * v0 * t;
                    (v0 / (1.0 + q), q.ln_1p() / beta, 0.0)
                }
            };
            assert!(
                close(v, ve, floor),
                "case {case} (kind {kind}), t = {t}: v = {v}, expected {ve}"
            );
            assert!(
                close(x, xe, 0.0),
                "case {case} (kind {kind}), t = {t}: x = {x}, expected {xe}"
            );
            checks += 1;
        }
    }
    assert!(held > 20 && stopped > 100, "held {held}, stopped {stopped}");
    println!(
        "analytic: {checks} communication points in 450 segments ({held} held, {stopped} after a stop)"
    );
}

// ------------------------------------------------------------------------------------------
// 6. Bad inputs
// ------------------------------------------------------------------------------------------

type RawCall = Box<dyn Fn(&Fmi2Functions, fmi2Component) -> fmi2Status>;

fn raw(f: impl Fn(&Fmi2Functions, fmi2Component) -> fmi2Status + 'static) -> RawCall {
    Box::new(f)
}

fn set_real_call(vrs: Vec<u32>, values: Vec<f64>) -> RawCall {
    raw(move |f, c| {
        // SAFETY: both arrays have vrs.len() elements.
        unsafe { (f.fmi2SetReal)(c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    })
}

fn set_bool_call(vrs: Vec<u32>, values: Vec<fmi2Boolean>) -> RawCall {
    raw(move |f, c| {
        // SAFETY: both arrays have vrs.len() elements.
        unsafe { (f.fmi2SetBoolean)(c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    })
}

fn step_call(t: f64, h: f64) -> RawCall {
    // SAFETY: plain values.
    raw(move |f, c| unsafe { (f.fmi2DoStep)(c, t, h, fmi2True) })
}

/// An instance in stepComplete at t = 10 s, moving (v > 0, x > 0), with stop time 20 s.
fn moving(fmu: &Fmu) -> Instance {
    let mut inst = fmu.instantiate("bad", false).unwrap();
    inst.setup_experiment(None, 0.0, Some(20.0)).unwrap();
    inst.enter_initialization_mode().unwrap();
    inst.exit_initialization_mode().unwrap();
    inst.set_real_by_name("F_traction", 2000.0).unwrap();
    for i in 0..10 {
        inst.do_step(i as f64, 1.0, true).unwrap();
    }
    inst
}

/// Every bad input the README lists returns its documented status, fmi2Error, logs why, and
/// leaves v and x (read back) and the whole instance (serialized state) unchanged; the
/// instance then steps on normally.
#[test]
fn every_bad_input_is_refused_and_changes_nothing() {
    let fmu = open();
    let probe = fmu.instantiate("probe", false).unwrap();
    let r = |name: &str| vr(&probe, name);
    let (ft, fb, th) = (r("F_traction"), r("F_brake"), r("theta"));
    let half_pi = std::f64::consts::FRAC_PI_2;
    let nan = f64::NAN;
    let inf = f64::INFINITY;

    // (what, call, function named in the log) in stepComplete at t = 10, stop time 20.
    let mut cases: Vec<(String, RawCall, &str)> = Vec::new();
    let mut set = |what: String, vrs: Vec<u32>, values: Vec<f64>| {
        cases.push((what, set_real_call(vrs, values), "fmi2SetReal"));
    };
    for (name, vref) in [("F_traction", ft), ("F_brake", fb), ("theta", th)] {
        for x in [nan, inf, -inf] {
            set(format!("{name} = {x}"), vec![vref], vec![x]);
        }
    }
    // Finite inputs outside their range are clipped, not refused (tests/input_policy.rs).
    for name in ["F_traction_max", "F_brake_max", "P_traction_max"] {
        for x in [nan, inf, -1.0] {
            set(format!("tunable {name} = {x}"), vec![r(name)], vec![x]);
        }
    }
    for name in ["m", "g", "Cr", "rho_a", "A_f", "C_d", "v0", "x0"] {
        set(
            format!("fixed {name} after initialization"),
            vec![r(name)],
            vec![1.0],
        );
    }
    for v in &probe.model_description().model_variables {
        if v.causality == Causality::Output && v.variable_type() == VariableType::Real {
            set(
                format!("output {}", v.name),
                vec![v.value_reference],
                vec![0.0],
            );
        }
    }
    for bad in [23u32, 100, 101, 9999, u32::MAX] {
        set(
            format!("unknown Real value reference {bad}"),
            vec![bad],
            vec![0.0],
        );
    }
    set(
        "valid traction with NaN brake".into(),
        vec![ft, fb],
        vec![100.0, nan],
    );
    set(
        "valid traction with output v".into(),
        vec![ft, r("v")],
        vec![100.0, 1.0],
    );
    set(
        "valid traction with unknown vr".into(),
        vec![ft, 4242],
        vec![100.0, 0.0],
    );
    set(
        "m = -1 after initialization".into(),
        vec![r("m")],
        vec![-1.0],
    );
    let lim = r("limit_exceeded");
    cases.push((
        "Boolean output limit_exceeded".into(),
        set_bool_call(vec![lim], vec![1]),
        "fmi2SetBoolean",
    ));
    for bad in [0u32, 14, 102, u32::MAX] {
        cases.push((
            format!("unknown Boolean vr {bad}"),
            set_bool_call(vec![bad], vec![0]),
            "fmi2SetBoolean",
        ));
    }
    cases.push((
        "tunable Boolean with unknown vr".into(),
        set_bool_call(vec![r("clip_to_limits"), 7], vec![1, 0]),
        "fmi2SetBoolean",
    ));
    for bad in [0u32, 14, 100] {
        cases.push((
            format!("GetReal unknown/mistyped vr {bad}+9999"),
            raw(move |f, c| {
                let vrs = [bad, 9999];
                let mut out = [0.0; 2];
                // SAFETY: arrays of 2.
                unsafe { (f.fmi2GetReal)(c, vrs.as_ptr(), 2, out.as_mut_ptr()) }
            }),
            "fmi2GetReal",
        ));
        cases.push((
            format!("SetInteger vr {bad}"),
            raw(move |f, c| unsafe { (f.fmi2SetInteger)(c, &bad, 1, &1) }),
            "fmi2SetInteger",
        ));
        cases.push((
            format!("GetString vr {bad}"),
            raw(move |f, c| {
                let mut s: fmi2String = null();
                // SAFETY: one element each.
                unsafe { (f.fmi2GetString)(c, &bad, 1, &mut s) }
            }),
            "fmi2GetString",
        ));
    }
    // fmi2GetDirectionalDerivative: unknowns must be outputs, knowns inputs (README).
    let (a_ref, m_ref, v_out) = (r("a"), r("m"), r("v"));
    for (what, unknown, known) in [
        ("unknown is an input", ft, ft),
        ("unknown is a parameter", m_ref, ft),
        ("known is a parameter", a_ref, m_ref),
        ("known is an output", a_ref, v_out),
        ("unknown vr 9999", 9999, ft),
        ("known vr 9999", a_ref, 9999),
        ("known is a Boolean vr", a_ref, 100),
    ] {
        cases.push((
            format!("directional derivative: {what}"),
            raw(move |f, c| {
                let mut du = 0.0;
                // SAFETY: one element each.
                unsafe {
                    (f.fmi2GetDirectionalDerivative)(c, &unknown, 1, &known, 1, &1.0, &mut du)
                }
            }),
            "fmi2GetDirectionalDerivative",
        ));
    }
    for h in [0.0, -0.0, -1.0, -1e-300, nan, inf, -inf] {
        cases.push((format!("step size {h}"), step_call(10.0, h), "fmi2DoStep"));
    }
    for t in [10.001, 9.999, 0.0, 11.0, -10.0, nan, inf, 10.0 + 2e-8] {
        cases.push((
            format!("step from t = {t} (now 10)"),
            step_call(t, 0.5),
            "fmi2DoStep",
        ));
    }
    for h in [10.5, 10.0 + 1e-6, 1e9, f64::MAX] {
        cases.push((
            format!("step by {h} past the stop time 20"),
            step_call(10.0, h),
            "fmi2DoStep",
        ));
    }
    cases.push((
        "fmi2SetupExperiment after initialization".into(),
        raw(|f, c| unsafe { (f.fmi2SetupExperiment)(c, 0, 0.0, 0.0, 0, 0.0) }),
        "fmi2SetupExperiment",
    ));
    cases.push((
        "unknown log category".into(),
        raw(|f, c| {
            let cat = c"logEverything";
            // SAFETY: one valid string.
            unsafe { (f.fmi2SetDebugLogging)(c, 1, 1, [cat.as_ptr()].as_ptr()) }
        }),
        "fmi2SetDebugLogging",
    ));

    let n_moving = cases.len();
    let (v_ref, x_ref) = (r("v"), r("x"));
    for (what, raw_call, function) in &cases {
        let mut inst = moving(&fmu);
        let vx = inst.get_real(&[v_ref, x_ref]).unwrap();
        assert!(vx[0] > 0.0 && vx[1] > 0.0);
        let before = snapshot(&mut inst);
        let seq = inst.environment().next_seq();
        let status = inst.with_raw(|f, c| raw_call(f, c));
        assert_eq!(status, fmi2Status::fmi2Error, "{what}");
        assert_logged_error(&inst.environment().messages_since(seq), function, what);
        assert_eq!(
            bits(&inst.get_real(&[v_ref, x_ref]).unwrap()),
            bits(&vx),
            "{what}: v, x changed"
        );
        assert_eq!(snapshot(&mut inst), before, "{what}: the instance changed");
        // It goes on: the remaining 10 s up to the stop time.
        inst.do_step(10.0, 10.0, true)
            .unwrap_or_else(|e| panic!("{what}: cannot go on: {e}"));
    }

    // Before initialization (instantiated / initialization mode): parameters out of range.
    let mut early: Vec<(String, RawCall, &str)> = Vec::new();
    for x in [-1.0, 0.0, -0.0, nan, inf, -inf, -1e-300] {
        early.push((
            format!("m = {x}"),
            set_real_call(vec![r("m")], vec![x]),
            "fmi2SetReal",
        ));
    }
    for name in ["g", "Cr", "rho_a", "A_f", "C_d"] {
        for x in [-1.0, nan, inf] {
            early.push((
                format!("{name} = {x}"),
                set_real_call(vec![r(name)], vec![x]),
                "fmi2SetReal",
            ));
        }
    }
    for name in ["v0", "x0"] {
        for x in [nan, inf, -inf] {
            early.push((
                format!("{name} = {x}"),
                set_real_call(vec![r(name)], vec![x]),
                "fmi2SetReal",
            ));
        }
    }
    for name in ["v", "x", "a", "F_aero"] {
        early.push((
            format!("output {name}"),
            set_real_call(vec![r(name)], vec![1.0]),
            "fmi2SetReal",
        ));
    }
    let n_early = early.len();
    for init_mode in [false, true] {
        for (what, raw_call, function) in &early {
            let what = format!(
                "{what} in {}",
                if init_mode {
                    "initialization mode"
                } else {
                    "instantiated"
                }
            );
            let mut inst = fmu.instantiate("early", false).unwrap();
            inst.setup_experiment(None, 0.0, None).unwrap();
            if init_mode {
                inst.enter_initialization_mode().unwrap();
                inst.set_real_by_name("v0", 7.0).unwrap();
                inst.set_real_by_name("x0", 3.0).unwrap();
            }
            let before = snapshot(&mut inst);
            let seq = inst.environment().next_seq();
            assert_eq!(
                inst.with_raw(|f, c| raw_call(f, c)),
                fmi2Status::fmi2Error,
                "{what}"
            );
            assert_logged_error(&inst.environment().messages_since(seq), function, &what);
            assert_eq!(snapshot(&mut inst), before, "{what}: the instance changed");
            if !init_mode {
                inst.enter_initialization_mode().unwrap();
            }
            let vx = inst.get_real(&[v_ref, x_ref]).unwrap();
            let expected = if init_mode { [7.0, 3.0] } else { [0.0, 0.0] };
            assert_eq!(bits(&vx), bits(&expected), "{what}: v, x");
            assert_eq!(inst.get_real_by_name("m").unwrap(), 1524.0, "{what}");
            inst.exit_initialization_mode().unwrap();
            go_on(&mut inst, &what);
        }
    }

    // fmi2SetupExperiment with a bad time interval (instantiated).
    let mut setup_cases = 0;
    for (start, stop) in [(5.0, 4.0), (nan, 10.0), (0.0, nan), (inf, inf), (0.0, -inf)] {
        let mut inst = fmu.instantiate("setup", false).unwrap();
        let before = snapshot(&mut inst);
        let err = inst.setup_experiment(None, start, Some(stop)).unwrap_err();
        assert!(
            matches!(&err, Error::Fmi(e) if e.status == fmi2Status::fmi2Error),
            "{err}"
        );
        assert_logged_error(
            err.log(),
            "fmi2SetupExperiment",
            &format!("{start}..{stop}"),
        );
        assert_eq!(snapshot(&mut inst), before);
        go_on(&mut inst, "after a bad setup");
        setup_cases += 1;
    }

    // Parameters that pass each check but whose products overflow: fmi2ExitInitializationMode
    // refuses them and the instance stays in initialization mode, where it can be fixed.
    let mut inst = fmu.instantiate("overflow", false).unwrap();
    inst.setup_experiment(None, 0.0, None).unwrap();
    inst.enter_initialization_mode().unwrap();
    inst.set_real_by_name("m", 1e300).unwrap();
    inst.set_real_by_name("g", 1e10).unwrap();
    let before = snapshot(&mut inst);
    let err = inst.exit_initialization_mode().unwrap_err();
    assert_logged_error(err.log(), "fmi2ExitInitializationMode", "overflowing m*g");
    assert_eq!(snapshot(&mut inst), before);
    assert_eq!(phase(&mut inst), Phase::InitializationMode);
    inst.set_real_by_name("g", 9.81).unwrap();
    inst.set_real_by_name("m", 1524.0).unwrap();
    go_on(&mut inst, "after fixing m*g");

    // Controls: the edges of what is accepted (so that the refusals above are not vacuous).
    let mut inst = moving(&fmu);
    for (vrs, values) in [
        (vec![th], vec![half_pi]),
        (vec![th], vec![-half_pi]),
        (vec![ft, fb], vec![0.0, 0.0]),
        (vec![ft], vec![-0.0]),
        (vec![r("F_traction_max")], vec![0.0]),
    ] {
        assert_eq!(
            inst.with_raw(|f, c| set_real_call(vrs.clone(), values.clone())(f, c)),
            fmi2Status::fmi2OK
        );
    }
    inst.set_real(&[th], &[0.0]).unwrap();
    inst.set_boolean(&[r("clip_to_limits")], &[true]).unwrap();
    // Within the relative tolerance 1e-9 of the current time, a step is accepted; up to the
    // stop time exactly too.
    inst.do_step(10.0 + 5e-9, 5.0, true).unwrap();
    inst.do_step(15.0 + 5e-9, 5.0 - 5e-9, true).unwrap();
    println!(
        "bad inputs: {n_moving} cases in stepComplete, {} before initialization, {setup_cases} setups, 1 overflow",
        2 * n_early
    );
}

/// A sealed state whose phase is one the FMU never enters (stepInProgress, stepFailed,
/// stepCanceled, error) is not a state of this FMU and is refused like any other inconsistent
/// one. Accepting it would be worse than odd: set into an instance, stepInProgress allows
/// neither fmi2Reset nor fmi2SetFMUstate, so the instance could only be freed.
#[test]
fn sealed_states_with_phases_the_fmu_never_enters_are_refused() {
    let fmu = open();
    refuses_sealed(&fmu, "forged phases", |good, l| {
        let phases = [
            Phase::StepInProgress,
            Phase::StepFailed,
            Phase::StepCanceled,
            Phase::Error,
        ];
        let forged = |p: Phase| {
            let mut b = good.to_vec();
            b[l.phase] = p as u8;
            (format!("phase {}", p.name()), b)
        };
        phases.map(forged).into()
    });
}

/// A sealed state (correct checksum) holding values `fmi2SetReal` would refuse is refused too:
/// NaN or infinite inputs and parameters, a negative force, m <= 0, a slope beyond pi/2.
#[test]
fn sealed_states_with_values_the_fmu_would_refuse_are_refused() {
    let fmu = open();
    let md = fmu.model_description();
    refuses_sealed(&fmu, "forged values", |good, l| {
        let reals = l.n_real + 4;
        let slot = |name: &str| {
            // Real slots are in model-description order of the Real variables.
            md.model_variables
                .iter()
                .filter(|v| v.variable_type() == fmi2_loader::VariableType::Real)
                .position(|v| v.name == name)
                .unwrap()
        };
        let values = [
            ("m", 0.0),
            ("m", -1524.0),
            ("m", f64::NAN),
            ("F_brake", -1.0),
            ("F_traction", f64::INFINITY),
            ("theta", 2.0),
            ("Cr", f64::NAN),
        ];
        let forged = |(name, value): (&str, f64)| {
            let mut b = good.to_vec();
            let at = reals + 8 * slot(name);
            b[at..at + 8].copy_from_slice(&value.to_le_bytes());
            (format!("{name} = {value}"), b)
        };
        values.map(forged).into()
    });
}

/// PyFMI terminates twice. The second fmi2Terminate is refused (the standard allows it only
/// before the instance is terminated), with a message that says what happened, and changes
/// nothing: the FMU state and every value read back as before, and fmi2Reset still works.
#[test]
fn a_second_terminate_says_so_and_changes_nothing() {
    let fmu = open();
    let mut inst = drive(&fmu, Reach::StepComplete);
    inst.terminate().expect("the first fmi2Terminate");
    let before = snapshot(&mut inst);
    let (reals, _) = all_vrs(&inst);
    let values = bits(&inst.get_real(&reals).unwrap());
    inst.take_log();
    assert!(inst.terminate().is_err());
    let log = inst.take_log();
    assert_logged_error(&log, "fmi2Terminate", "the second fmi2Terminate");
    let msg = &errors_in(&log)[0].message;
    assert!(
        msg.contains("already terminated") && msg.contains("nothing was changed"),
        "{msg}"
    );
    assert_eq!(snapshot(&mut inst), before);
    assert_eq!(bits(&inst.get_real(&reals).unwrap()), values);
    inst.reset().expect("fmi2Reset after the refused call");
}
