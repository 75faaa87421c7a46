//! The FMI 3.0 Co-Simulation and Model Exchange interfaces through the exported `extern "C"`
//! functions, in-process (`vehicle_body::fmi3_exports`): every function in every state the FMU
//! enters, in each interface, allowed or refused as the FMI 3 state machine says, never a crash;
//! the same results as the FMI 2 interface bit for bit (steps, FMU states, serialized states,
//! directional derivatives; Model Exchange's derivatives, event indicators and event updates);
//! the FMI 2 glue's input policy and messages reaching the FMI 3 logger under FMI 3 names.
use fmi3_export::glue::{Instance, State};
use fmi3_export::types::*;
use std::cell::RefCell;
use std::ffi::{CStr, CString, c_void};
use std::ptr::{null, null_mut};
use std::rc::Rc;
use vehicle_body::fmi2_exports as f2;
use vehicle_body::fmi3_exports::*;
use vehicle_body::{MODEL_INFO, VehicleBody, real, vr};

const OK: fmi3Status = fmi3Status::fmi3OK;
const WARNING: fmi3Status = fmi3Status::fmi3Warning;
const ERROR: fmi3Status = fmi3Status::fmi3Error;

/// The continuous states under Model Exchange: x, v and the six energies.
const NX: usize = 8;

/// One log record: status, category, message.
type Rec = (fmi3Status, String, String);

/// The log of one instance; in an `Rc` so that its address, the instance environment, stays put
/// and stays valid when the handle moves (a `Box` moved into [`Fmu`] would reassert unique
/// access and invalidate the pointer the FMU holds: Miri reports that).
struct Log(RefCell<Vec<Rec>>);

unsafe extern "C" fn capture(
    env: fmi3InstanceEnvironment,
    status: fmi3Status,
    category: fmi3String,
    message: fmi3String,
) {
    let log = unsafe { &*(env as *const Log) };
    let text = |s: fmi3String| unsafe { CStr::from_ptr(s) }.to_string_lossy().into_owned();
    log.0
        .borrow_mut()
        .push((status, text(category), text(message)));
}

/// An instance and its log.
struct Fmu {
    inst: fmi3Instance,
    log: Rc<Log>,
}

impl Fmu {
    fn new(logging_on: bool) -> Fmu {
        Fmu::with_token(MODEL_INFO.guid, logging_on).expect("instantiated")
    }

    fn with_token(token: &str, logging_on: bool) -> Result<Fmu, Vec<Rec>> {
        Fmu::instantiate(false, token, logging_on)
    }

    /// A Model Exchange instance.
    fn model_exchange(logging_on: bool) -> Fmu {
        Fmu::instantiate(true, MODEL_INFO.guid, logging_on).expect("instantiated")
    }

    fn instantiate(me: bool, token: &str, logging_on: bool) -> Result<Fmu, Vec<Rec>> {
        let log = Rc::new(Log(RefCell::new(Vec::new())));
        let token = CString::new(token).unwrap();
        let inst = unsafe {
            if me {
                fmi3InstantiateModelExchange(
                    c"car".as_ptr(),
                    token.as_ptr(),
                    c"/tmp/no such dir/resources/".as_ptr(),
                    false,
                    logging_on,
                    Rc::as_ptr(&log) as *mut c_void,
                    Some(capture),
                )
            } else {
                fmi3InstantiateCoSimulation(
                    c"car".as_ptr(),
                    token.as_ptr(),
                    c"/tmp/no such dir/resources/".as_ptr(),
                    false,
                    logging_on,
                    false,
                    false,
                    null(),
                    0,
                    Rc::as_ptr(&log) as *mut c_void,
                    Some(capture),
                    None,
                )
            }
        };
        if inst.is_null() {
            Err(log.0.take())
        } else {
            Ok(Fmu { inst, log })
        }
    }

    fn take_logs(&self) -> Vec<Rec> {
        self.log.0.take()
    }

    fn instance(&self) -> &Instance<VehicleBody> {
        unsafe { &*(self.inst as *const Instance<VehicleBody>) }
    }

    fn state(&self) -> State {
        self.instance().state()
    }

    fn set(&self, vr: u32, x: f64) -> fmi3Status {
        unsafe { fmi3SetFloat64(self.inst, &vr, 1, &x, 1) }
    }

    fn get(&self, vr: u32) -> f64 {
        let mut x = f64::NAN;
        assert_eq!(unsafe { fmi3GetFloat64(self.inst, &vr, 1, &mut x, 1) }, OK);
        x
    }

    /// Brought to `state` the standard way, moving at 10 m/s once initialized.
    fn in_state(state: State) -> Fmu {
        Fmu::brought_to(false, state)
    }

    /// A Model Exchange instance brought to `state` the standard way, moving at 10 m/s once
    /// initialized.
    fn me_in_state(state: State) -> Fmu {
        Fmu::brought_to(true, state)
    }

    /// A Co-Simulation or (`me`) a Model Exchange instance brought to `state` the standard way,
    /// moving at 10 m/s once initialized.
    fn brought_to(me: bool, state: State) -> Fmu {
        let f = Fmu::instantiate(me, MODEL_INFO.guid, false).expect("instantiated");
        assert_eq!(f.set(real::V0 as u32, 10.0), OK);
        unsafe {
            if state != Instantiated {
                assert_eq!(
                    fmi3EnterInitializationMode(f.inst, false, 0.0, 0.0, true, 1000.0),
                    OK
                );
            }
            if !matches!(state, Instantiated | InitializationMode) {
                assert_eq!(fmi3ExitInitializationMode(f.inst), OK);
                assert_eq!(f.state(), if me { EventMode } else { StepMode });
            }
            if state == ContinuousTimeMode {
                assert_eq!(fmi3EnterContinuousTimeMode(f.inst), OK);
            }
            if state == Terminated {
                assert_eq!(fmi3Terminate(f.inst), OK);
            }
        }
        assert_eq!(f.state(), state);
        f.take_logs();
        f
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        unsafe { fmi3FreeInstance(self.inst) };
    }
}

/// vr of the Real variable `name`.
fn vr(name: &str) -> u32 {
    MODEL_INFO.by_name(name).unwrap().value_reference
}

use State::*;
const ALL: &[State] = &[Instantiated, InitializationMode, StepMode, Terminated];
const GET: &[State] = &[InitializationMode, StepMode, Terminated];
const SET: &[State] = &[Instantiated, InitializationMode, StepMode];
const NONE: &[State] = &[];

type Call = fn(fmi3Instance) -> fmi3Status;

/// Rows of [`calls`] for the types this FMU has no variables of: each function `f` called as
/// `f(i, args…)`, allowed in `states`.
macro_rules! no_variables {
    ($states:expr, $args:tt: $($f:ident)+) => {
        [$(no_variables!(@row $states, $args, $f)),+]
    };
    (@row $states:expr, ($($arg:expr),*), $f:ident) => {
        (stringify!($f), $states, (|i| unsafe { $f(i, $($arg),*) }) as Call)
    };
}

/// `use_state` on an FMU state of `i` taken just before (fmi3GetFMUState) and freed after
/// (fmi3FreeFMUState); its status.
///
/// # Safety
/// `i` is an instance of this FMU (or a pointer the FMU must refuse).
unsafe fn on_a_state(
    i: fmi3Instance,
    use_state: impl FnOnce(fmi3FMUState) -> fmi3Status,
) -> fmi3Status {
    let mut s = null_mut();
    unsafe { fmi3GetFMUState(i, &mut s) };
    let st = use_state(s);
    unsafe { fmi3FreeFMUState(i, &mut s) };
    st
}

/// Every function of `fmi3Functions.h` that takes an instance (the three instantiate functions,
/// fmi3FreeInstance and fmi3GetVersion aside), with arguments valid in any state, and the
/// states in which the FMI 3 state machine and this FMU's capabilities allow it.
fn calls() -> Vec<(&'static str, &'static [State], Call)> {
    let mut calls: Vec<(&'static str, &'static [State], Call)> = vec![
        ("fmi3SetDebugLogging", ALL, |i| unsafe {
            fmi3SetDebugLogging(i, true, 0, null())
        }),
        ("fmi3EnterInitializationMode", &[Instantiated], |i| unsafe {
            fmi3EnterInitializationMode(i, false, 0.0, 0.0, false, 0.0)
        }),
        (
            "fmi3ExitInitializationMode",
            &[InitializationMode],
            |i| unsafe { fmi3ExitInitializationMode(i) },
        ),
        ("fmi3EnterEventMode", NONE, |i| unsafe {
            fmi3EnterEventMode(i)
        }),
        ("fmi3Terminate", &[StepMode], |i| unsafe {
            fmi3Terminate(i)
        }),
        ("fmi3Reset", ALL, |i| unsafe { fmi3Reset(i) }),
        ("fmi3GetFloat64", GET, |i| unsafe {
            let mut x = [0.0; 2];
            fmi3GetFloat64(i, [vr::V, vr::A].as_ptr(), 2, x.as_mut_ptr(), 2)
        }),
        ("fmi3GetBoolean", GET, |i| unsafe {
            let mut b = [true; 2];
            fmi3GetBoolean(
                i,
                [vr::CLIP_TO_LIMITS, vr::LIMIT_EXCEEDED].as_ptr(),
                2,
                b.as_mut_ptr(),
                2,
            )
        }),
        ("fmi3GetBinary", GET, |i| unsafe {
            fmi3GetBinary(i, null(), 0, null_mut(), null_mut(), 0)
        }),
        ("fmi3GetClock", GET, |i| unsafe {
            fmi3GetClock(i, null(), 0, null_mut())
        }),
        ("fmi3SetFloat64", SET, |i| unsafe {
            fmi3SetFloat64(
                i,
                [vr::F_TRACTION, vr::F_BRAKE].as_ptr(),
                2,
                [100.0, 0.0].as_ptr(),
                2,
            )
        }),
        ("fmi3SetBoolean", SET, |i| unsafe {
            fmi3SetBoolean(i, [vr::CLIP_TO_LIMITS].as_ptr(), 1, [true].as_ptr(), 1)
        }),
        ("fmi3SetBinary", SET, |i| unsafe {
            fmi3SetBinary(i, null(), 0, null(), null(), 0)
        }),
        ("fmi3SetClock", SET, |i| unsafe {
            fmi3SetClock(i, null(), 0, null())
        }),
        ("fmi3GetNumberOfVariableDependencies", NONE, |i| unsafe {
            let mut n = 0;
            fmi3GetNumberOfVariableDependencies(i, 14, &mut n)
        }),
        ("fmi3GetVariableDependencies", NONE, |i| unsafe {
            fmi3GetVariableDependencies(i, 14, null_mut(), null_mut(), null_mut(), null_mut(), 0)
        }),
        ("fmi3GetFMUState", ALL, |i| unsafe {
            let mut s = null_mut();
            let st = fmi3GetFMUState(i, &mut s);
            fmi3FreeFMUState(i, &mut s);
            st
        }),
        ("fmi3SetFMUState", ALL, |i| unsafe {
            on_a_state(i, |s| fmi3SetFMUState(i, s))
        }),
        ("fmi3FreeFMUState", ALL, |i| unsafe {
            let mut s = null_mut();
            fmi3GetFMUState(i, &mut s);
            fmi3FreeFMUState(i, &mut s)
        }),
        ("fmi3SerializedFMUStateSize", ALL, |i| unsafe {
            on_a_state(i, |s| {
                let mut n = 0;
                fmi3SerializedFMUStateSize(i, s, &mut n)
            })
        }),
        ("fmi3SerializeFMUState", ALL, |i| unsafe {
            on_a_state(i, |s| {
                let mut buf = vec![0u8; 4096];
                fmi3SerializeFMUState(i, s, buf.as_mut_ptr(), buf.len())
            })
        }),
        ("fmi3DeserializeFMUState", ALL, |i| unsafe {
            on_a_state(i, |s| {
                let mut n = 0;
                fmi3SerializedFMUStateSize(i, s, &mut n);
                let mut buf = vec![0u8; n];
                fmi3SerializeFMUState(i, s, buf.as_mut_ptr(), n);
                let mut t = null_mut();
                let st = fmi3DeserializeFMUState(i, buf.as_ptr(), n, &mut t);
                fmi3FreeFMUState(i, &mut t);
                st
            })
        }),
        ("fmi3GetDirectionalDerivative", GET, |i| unsafe {
            da_df_traction(fmi3GetDirectionalDerivative, i)
        }),
        ("fmi3GetAdjointDerivative", NONE, |i| unsafe {
            da_df_traction(fmi3GetAdjointDerivative, i)
        }),
        ("fmi3EnterConfigurationMode", NONE, |i| unsafe {
            fmi3EnterConfigurationMode(i)
        }),
        ("fmi3ExitConfigurationMode", NONE, |i| unsafe {
            fmi3ExitConfigurationMode(i)
        }),
        ("fmi3GetIntervalDecimal", NONE, |i| unsafe {
            fmi3GetIntervalDecimal(i, null(), 0, null_mut(), null_mut())
        }),
        ("fmi3GetIntervalFraction", NONE, |i| unsafe {
            fmi3GetIntervalFraction(i, null(), 0, null_mut(), null_mut(), null_mut())
        }),
        ("fmi3GetShiftDecimal", NONE, |i| unsafe {
            fmi3GetShiftDecimal(i, null(), 0, null_mut())
        }),
        ("fmi3GetShiftFraction", NONE, |i| unsafe {
            fmi3GetShiftFraction(i, null(), 0, null_mut(), null_mut())
        }),
        ("fmi3SetIntervalDecimal", NONE, |i| unsafe {
            fmi3SetIntervalDecimal(i, null(), 0, null())
        }),
        ("fmi3SetIntervalFraction", NONE, |i| unsafe {
            fmi3SetIntervalFraction(i, null(), 0, null(), null())
        }),
        ("fmi3SetShiftDecimal", NONE, |i| unsafe {
            fmi3SetShiftDecimal(i, null(), 0, null())
        }),
        ("fmi3SetShiftFraction", NONE, |i| unsafe {
            fmi3SetShiftFraction(i, null(), 0, null(), null())
        }),
        ("fmi3EvaluateDiscreteStates", NONE, |i| unsafe {
            fmi3EvaluateDiscreteStates(i)
        }),
        ("fmi3UpdateDiscreteStates", NONE, |i| unsafe {
            let mut b = [false; 5];
            let mut t = 0.0;
            let p = b.as_mut_ptr();
            fmi3UpdateDiscreteStates(i, p, p.add(1), p.add(2), p.add(3), p.add(4), &mut t)
        }),
        ("fmi3EnterContinuousTimeMode", NONE, |i| unsafe {
            fmi3EnterContinuousTimeMode(i)
        }),
        ("fmi3CompletedIntegratorStep", NONE, |i| unsafe {
            let (mut a, mut b) = (false, false);
            fmi3CompletedIntegratorStep(i, true, &mut a, &mut b)
        }),
        ("fmi3SetTime", NONE, |i| unsafe { fmi3SetTime(i, 1.0) }),
        ("fmi3SetContinuousStates", NONE, |i| unsafe {
            let mut x = [0.0; NX];
            x[1] = 1.0;
            fmi3SetContinuousStates(i, x.as_ptr(), NX)
        }),
        ("fmi3GetContinuousStateDerivatives", NONE, |i| unsafe {
            let mut x = [0.0; NX];
            fmi3GetContinuousStateDerivatives(i, x.as_mut_ptr(), NX)
        }),
        ("fmi3GetEventIndicators", NONE, |i| unsafe {
            let mut x = [0.0; 1];
            fmi3GetEventIndicators(i, x.as_mut_ptr(), 1)
        }),
        ("fmi3GetContinuousStates", NONE, |i| unsafe {
            let mut x = [0.0; NX];
            fmi3GetContinuousStates(i, x.as_mut_ptr(), NX)
        }),
        ("fmi3GetNominalsOfContinuousStates", NONE, |i| unsafe {
            let mut x = [0.0; NX];
            fmi3GetNominalsOfContinuousStates(i, x.as_mut_ptr(), NX)
        }),
        ("fmi3GetNumberOfEventIndicators", NONE, |i| unsafe {
            let mut n = 0;
            fmi3GetNumberOfEventIndicators(i, &mut n)
        }),
        ("fmi3GetNumberOfContinuousStates", NONE, |i| unsafe {
            let mut n = 0;
            fmi3GetNumberOfContinuousStates(i, &mut n)
        }),
        ("fmi3EnterStepMode", NONE, |i| unsafe {
            fmi3EnterStepMode(i)
        }),
        ("fmi3GetOutputDerivatives", NONE, |i| unsafe {
            let mut x = 0.0;
            fmi3GetOutputDerivatives(i, [vr::V].as_ptr(), 1, [1].as_ptr(), &mut x, 1)
        }),
        ("fmi3DoStep", &[StepMode], |i| unsafe {
            let (mut a, mut b, mut c, mut t) = (true, true, true, f64::NAN);
            let st = fmi3DoStep(i, 0.0, 0.1, false, &mut a, &mut b, &mut c, &mut t);
            if st == OK {
                assert!(!a && !b && !c && t == 0.1, "fmi3DoStep's outputs");
            }
            st
        }),
        ("fmi3ActivateModelPartition", NONE, |i| unsafe {
            fmi3ActivateModelPartition(i, 0, 0.0)
        }),
    ];
    // The types this FMU has no variables of: called with none (NULL arrays, count 0).
    calls.extend(no_variables!(GET, (null(), 0, null_mut(), 0):
        fmi3GetFloat32 fmi3GetInt8 fmi3GetUInt8 fmi3GetInt16 fmi3GetUInt16
        fmi3GetInt32 fmi3GetUInt32 fmi3GetInt64 fmi3GetUInt64 fmi3GetString));
    calls.extend(no_variables!(SET, (null(), 0, null(), 0):
        fmi3SetFloat32 fmi3SetInt8 fmi3SetUInt8 fmi3SetInt16 fmi3SetUInt16
        fmi3SetInt32 fmi3SetUInt32 fmi3SetInt64 fmi3SetUInt64 fmi3SetString));
    calls
}

/// The states of a Model Exchange instance, in the order it passes through them.
const ME_ALL: &[State] = &[
    Instantiated,
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    Terminated,
];

/// The states in which a Model Exchange instance allows `name` (FMI 3.0, section 3.2, written
/// here from the standard's state machine, not taken from the glue; [`calls`] has the
/// arguments).
fn me_states(name: &str) -> &'static [State] {
    const GET_ME: &[State] = &[
        InitializationMode,
        EventMode,
        ContinuousTimeMode,
        Terminated,
    ];
    match name {
        "fmi3SetDebugLogging"
        | "fmi3Reset"
        | "fmi3GetNumberOfEventIndicators"
        | "fmi3GetNumberOfContinuousStates" => ME_ALL,
        n if n.contains("FMUState") => ME_ALL,
        "fmi3EnterInitializationMode" => &[Instantiated],
        "fmi3ExitInitializationMode" => &[InitializationMode],
        "fmi3EnterEventMode" | "fmi3Terminate" | "fmi3SetTime" => &[EventMode, ContinuousTimeMode],
        "fmi3UpdateDiscreteStates" | "fmi3EnterContinuousTimeMode" => &[EventMode],
        "fmi3CompletedIntegratorStep" | "fmi3SetContinuousStates" => &[ContinuousTimeMode],
        "fmi3GetContinuousStateDerivatives"
        | "fmi3GetEventIndicators"
        | "fmi3GetContinuousStates"
        | "fmi3GetNominalsOfContinuousStates"
        | "fmi3GetDirectionalDerivative" => GET_ME,
        // A Boolean input is discrete: not in Continuous-Time Mode.
        "fmi3SetBoolean" => &[Instantiated, InitializationMode, EventMode],
        n if n.starts_with("fmi3Get")
            && !matches!(
                n,
                "fmi3GetNumberOfVariableDependencies"
                    | "fmi3GetVariableDependencies"
                    | "fmi3GetAdjointDerivative"
                    | "fmi3GetOutputDerivatives"
            )
            && !n.starts_with("fmi3GetInterval")
            && !n.starts_with("fmi3GetShift") =>
        {
            GET_ME
        }
        n if n.starts_with("fmi3Set")
            && !n.starts_with("fmi3SetInterval")
            && !n.starts_with("fmi3SetShift") =>
        {
            &[
                Instantiated,
                InitializationMode,
                EventMode,
                ContinuousTimeMode,
            ]
        }
        _ => NONE,
    }
}

/// `call` (the function `name`) on `f`, which the state machine allows in `states`: OK and
/// silent if it is allowed in `f`'s state, else refused with one message, the state unchanged,
/// and the instance still usable. Whether it was allowed.
fn check_call(f: &Fmu, name: &str, call: Call, states: &[State]) -> bool {
    let state = f.state();
    let status = call(f.inst);
    let logs = f.take_logs();
    if states.contains(&state) {
        assert_eq!(status, OK, "{name} in {state:?}: {logs:?}");
        assert!(logs.is_empty(), "{name} in {state:?} logged {logs:?}");
        true
    } else {
        assert_eq!(status, ERROR, "{name} in {state:?}");
        assert_eq!(f.state(), state, "{name} in {state:?} changed the state");
        assert_eq!(logs.len(), 1, "{name} in {state:?}: {logs:?}");
        let (st, cat, msg) = &logs[0];
        assert_eq!((*st, cat.as_str()), (ERROR, "logStatusError"));
        assert!(msg.starts_with(&format!("{name}: ")), "{msg}");
        // The instance still works after the refusal.
        assert_eq!(unsafe { fmi3Reset(f.inst) }, OK);
        assert_eq!(f.state(), Instantiated);
        false
    }
}

#[test]
fn every_model_exchange_function_in_every_state_is_allowed_or_refused_as_the_standard_says() {
    let (mut allowed, mut refused) = (0, 0);
    for &state in ME_ALL {
        for (name, _, call) in &calls() {
            if check_call(&Fmu::me_in_state(state), name, *call, me_states(name)) {
                allowed += 1;
            } else {
                refused += 1;
            }
        }
    }
    println!(
        "Model Exchange: {allowed} calls allowed, {refused} refused, in {} states",
        ME_ALL.len()
    );
    // The ones the mode switches and the ME getters left out: each is exercised above.
    assert!(allowed > 0 && refused > 0);
}

#[test]
fn every_function_in_every_state_is_allowed_or_refused_as_the_state_machine_says() {
    let calls = calls();
    // Every function of the header but the five that take no instance.
    assert_eq!(calls.len(), FUNCTION_NAMES.len() - 5);
    for name in FUNCTION_NAMES {
        let no_instance = matches!(
            name,
            "fmi3GetVersion"
                | "fmi3InstantiateModelExchange"
                | "fmi3InstantiateCoSimulation"
                | "fmi3InstantiateScheduledExecution"
                | "fmi3FreeInstance"
        );
        assert!(
            no_instance || calls.iter().any(|(n, _, _)| *n == name),
            "{name} is not tested"
        );
    }
    let (mut allowed, mut refused) = (0, 0);
    for &state in ALL {
        for (name, states, call) in &calls {
            if check_call(&Fmu::in_state(state), name, *call, states) {
                allowed += 1;
            } else {
                refused += 1;
            }
        }
    }
    assert_eq!(allowed + refused, ALL.len() * calls.len());
    println!(
        "{allowed} calls allowed, {refused} refused, in {} states",
        ALL.len()
    );
}

#[test]
fn a_null_instance_is_an_error_and_free_accepts_it() {
    for (name, _, call) in calls() {
        assert_eq!(call(null_mut()), ERROR, "{name}(NULL)");
    }
    unsafe { fmi3FreeInstance(null_mut()) };
    assert_eq!(
        unsafe { CStr::from_ptr(fmi3GetVersion()) }.to_str(),
        Ok("3.0")
    );
}

#[test]
fn refused_instantiations_return_null_and_say_why() {
    let logs = Fmu::with_token("{not the token}", false).err().unwrap();
    assert_eq!(logs.len(), 1);
    assert!(
        logs[0]
            .2
            .starts_with("fmi3InstantiateCoSimulation: instantiationToken"),
        "{logs:?}"
    );
    // Event mode asked for, an FMU without it.
    let log = Rc::new(Log(RefCell::new(Vec::new())));
    let env = Rc::as_ptr(&log) as *mut c_void;
    let token = CString::new(MODEL_INFO.guid).unwrap();
    let inst = unsafe {
        fmi3InstantiateCoSimulation(
            c"car".as_ptr(),
            token.as_ptr(),
            null(),
            false,
            false,
            true,
            false,
            null(),
            0,
            env,
            Some(capture),
            None,
        )
    };
    assert!(inst.is_null());
    assert!(log.0.take()[0].2.contains("hasEventMode = false"));
    // Model Exchange with a wrong token: the FMI 2 glue's check, under the FMI 3 name.
    let bad = CString::new("{not the token}").unwrap();
    let me = unsafe {
        fmi3InstantiateModelExchange(
            c"car".as_ptr(),
            bad.as_ptr(),
            null(),
            false,
            false,
            env,
            Some(capture),
        )
    };
    let se = unsafe {
        fmi3InstantiateScheduledExecution(
            c"car".as_ptr(),
            token.as_ptr(),
            null(),
            false,
            false,
            env,
            Some(capture),
            None,
            None,
            None,
        )
    };
    assert!(me.is_null() && se.is_null());
    let logs = log.0.take();
    assert_eq!(logs.len(), 2);
    assert!(logs[0].2.starts_with("fmi3InstantiateModelExchange: "));
    assert!(logs[1].2.starts_with("fmi3InstantiateScheduledExecution: "));
}

/// An FMI 2 Co-Simulation instance of the same library, initialized with `m` and `v0`.
fn fmi2_instance(m: f64, v0: f64) -> fmi2_export::types::fmi2Component {
    fmi2_instance_of(1, m, v0)
}

/// An FMI 2 instance of `fmu_type` (0: Model Exchange, 1: Co-Simulation), initialized with `m`
/// and `v0`.
fn fmi2_instance_of(fmu_type: i32, m: f64, v0: f64) -> fmi2_export::types::fmi2Component {
    use fmi2_export::types::*;
    let token = CString::new(MODEL_INFO.guid).unwrap();
    let cb = fmi2CallbackFunctions::default();
    unsafe {
        let c = f2::fmi2Instantiate(c"car".as_ptr(), fmu_type, token.as_ptr(), null(), &cb, 0, 0);
        assert!(!c.is_null());
        assert_eq!(
            f2::fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0),
            fmi2Status::fmi2OK
        );
        assert_eq!(f2::fmi2EnterInitializationMode(c), fmi2Status::fmi2OK);
        let vrs = [real::M as u32, real::V0 as u32];
        assert_eq!(
            f2::fmi2SetReal(c, vrs.as_ptr(), 2, [m, v0].as_ptr()),
            fmi2Status::fmi2OK
        );
        assert_eq!(f2::fmi2ExitInitializationMode(c), fmi2Status::fmi2OK);
        c
    }
}

fn fmi3_instance(m: f64, v0: f64) -> Fmu {
    fmi3_instance_of(Fmu::new(false), m, v0)
}

/// `f` (just instantiated) initialized with `m` and `v0`.
fn fmi3_instance_of(f: Fmu, m: f64, v0: f64) -> Fmu {
    unsafe {
        assert_eq!(
            fmi3EnterInitializationMode(f.inst, false, 0.0, 0.0, false, 0.0),
            OK
        );
        let vrs = [real::M as u32, real::V0 as u32];
        assert_eq!(
            fmi3SetFloat64(f.inst, vrs.as_ptr(), 2, [m, v0].as_ptr(), 2),
            OK
        );
        assert_eq!(fmi3ExitInitializationMode(f.inst), OK);
    }
    f
}

/// Every Real output's value reference.
fn outputs() -> Vec<u32> {
    MODEL_INFO
        .variables
        .iter()
        .filter(|v| {
            v.causality == fmi2_export::table::Causality::Output
                && v.ty == fmi2_export::table::VariableType::Real
        })
        .map(|v| v.value_reference)
        .collect()
}

/// A deterministic drive: traction, braking, slopes, wind, stops and roll-backs, steps of
/// different sizes.
fn drive(k: usize) -> ([f64; 4], f64) {
    let s = (k as f64 * 0.37).sin();
    let ft = if k % 97 < 60 {
        2400.0 * s.abs()
    } else {
        -300.0 * s
    };
    let fb = if k % 97 >= 70 { 5000.0 * s.abs() } else { 0.0 };
    let theta = 0.08 * (k as f64 * 0.011).cos();
    let wind = 8.0 * (k as f64 * 0.005).sin();
    let h = [0.01, 0.05, 0.1, 1.0, 0.003][k % 5];
    ([ft, fb, theta, wind], h)
}

#[test]
fn steps_are_bit_identical_to_fmi2() {
    use fmi2_export::types::fmi2Status;
    let c2 = fmi2_instance(1500.0, 3.0);
    let f3 = fmi3_instance(1500.0, 3.0);
    let ins = [0u32, 1, 2, vr("v_wind")];
    let outs = outputs();
    let (mut y2, mut y3) = (vec![0.0; outs.len()], vec![0.0; outs.len()]);
    let (mut t, mut stops) = (0.0, 0);
    for k in 0..20_000 {
        let (u, h) = drive(k);
        unsafe {
            assert_eq!(
                f2::fmi2SetReal(c2, ins.as_ptr(), 4, u.as_ptr()),
                fmi2Status::fmi2OK
            );
            assert_eq!(fmi3SetFloat64(f3.inst, ins.as_ptr(), 4, u.as_ptr(), 4), OK);
            assert_eq!(f2::fmi2DoStep(c2, t, h, 1), fmi2Status::fmi2OK);
            let mut last = f64::NAN;
            let (mut e, mut term, mut early) = (true, true, true);
            assert_eq!(
                fmi3DoStep(
                    f3.inst, t, h, true, &mut e, &mut term, &mut early, &mut last
                ),
                OK
            );
            t += h;
            assert_eq!(last.to_bits(), (t).to_bits());
            get_both(c2, &f3, &outs, &mut y2, &mut y3);
        }
        for (a, b) in y2.iter().zip(&y3) {
            assert_eq!(a.to_bits(), b.to_bits(), "step {k}");
        }
        if y3[0] == 0.0 {
            stops += 1;
        }
    }
    // The drive holds the car at rest part of the time (the hybrid branch is exercised).
    assert!(stops > 0);
    unsafe { f2::fmi2FreeInstance(c2) };
}

#[test]
fn fmu_states_round_trip_and_serialize_as_in_fmi2() {
    let f = fmi3_instance(1524.0, 12.0);
    let v = vr("v");
    unsafe {
        let mut s = null_mut();
        assert_eq!(fmi3GetFMUState(f.inst, &mut s), OK);
        let v_saved = f.get(v);
        let mut n = 0;
        assert_eq!(fmi3SerializedFMUStateSize(f.inst, s, &mut n), OK);
        let mut bytes = vec![0u8; n];
        assert_eq!(fmi3SerializeFMUState(f.inst, s, bytes.as_mut_ptr(), n), OK);
        for k in 0..50 {
            let (u, h) = drive(k);
            f.set(0, u[0]);
            let mut last = 0.0;
            let (mut a, mut b, mut c) = (false, false, false);
            let t = f.instance().component().time();
            assert_eq!(
                fmi3DoStep(f.inst, t, h, false, &mut a, &mut b, &mut c, &mut last),
                OK
            );
        }
        let v_after = f.get(v);
        assert_ne!(v_after, v_saved);
        assert_eq!(fmi3SetFMUState(f.inst, s), OK);
        assert_eq!(f.get(v).to_bits(), v_saved.to_bits());
        // Deserialized: the same state again, in this instance and in an FMI 2 instance of the
        // same library (one format for both versions).
        let mut t = null_mut();
        assert_eq!(
            fmi3DeserializeFMUState(f.inst, bytes.as_ptr(), n, &mut t),
            OK
        );
        assert_eq!(fmi3SetFMUState(f.inst, t), OK);
        assert_eq!(f.get(v).to_bits(), v_saved.to_bits());
        let c2 = fmi2_instance(1000.0, 0.0);
        let mut s2 = null_mut();
        assert_eq!(
            f2::fmi2DeSerializeFMUstate(c2, bytes.as_ptr().cast(), n, &mut s2),
            fmi2_export::types::fmi2Status::fmi2OK
        );
        assert_eq!(
            f2::fmi2SetFMUstate(c2, s2),
            fmi2_export::types::fmi2Status::fmi2OK
        );
        let mut v2 = 0.0;
        f2::fmi2GetReal(c2, &v, 1, &mut v2);
        assert_eq!(v2.to_bits(), v_saved.to_bits());
        f2::fmi2FreeFMUstate(c2, &mut s2);
        f2::fmi2FreeInstance(c2);
        // Damaged bytes are refused, and nothing is handed out.
        let mut bad = bytes.clone();
        bad[n / 2] ^= 0x40;
        let mut u = null_mut();
        assert_eq!(
            fmi3DeserializeFMUState(f.inst, bad.as_ptr(), n, &mut u),
            ERROR
        );
        assert!(u.is_null());
        // A state this instance did not hand out is refused without being dereferenced.
        let mut foreign = 0u64;
        assert_eq!(
            fmi3SetFMUState(f.inst, &mut foreign as *mut u64 as fmi3FMUState),
            ERROR
        );
        assert_eq!(fmi3FreeFMUState(f.inst, &mut s), OK);
        assert!(s.is_null());
        assert_eq!(fmi3FreeFMUState(f.inst, &mut t), OK);
    }
}

#[test]
fn directional_derivatives_equal_fmi2s() {
    let outs = outputs();
    let ins = [0u32, 1, 2, vr("v_wind")];
    for (v0, u) in [
        (20.0, [1000.0, 0.0, 0.03, 2.0]),
        (-1.5, [0.0, 300.0, 0.1, 0.0]),
        (5.0, [3000.0, 0.0, 0.0, -4.0]),
    ] {
        let c2 = fmi2_instance(1524.0, v0);
        let f3 = fmi3_instance(1524.0, v0);
        unsafe {
            f2::fmi2SetReal(c2, ins.as_ptr(), 4, u.as_ptr());
            assert_eq!(fmi3SetFloat64(f3.inst, ins.as_ptr(), 4, u.as_ptr(), 4), OK);
            for seed in [
                [1.0, 0.0, 0.0, 0.0],
                [0.0, 1.0, 0.0, 0.0],
                [0.3, -2.0, 5.0, 1.0],
            ] {
                let (d2, d3) = both_directional_derivatives(c2, &f3, &outs, &ins, &seed);
                assert_eq!(
                    d2.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                    d3.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
                );
                assert!(d3.iter().any(|d| *d != 0.0));
            }
            // A seed of the wrong length is refused.
            let (unknowns, knowns) = (&outs[..1], &ins[..2]);
            let st = derivative(
                fmi3GetDirectionalDerivative,
                f3.inst,
                unknowns,
                knowns,
                &[1.0],
                &mut [0.0],
            );
            assert_eq!(st, ERROR);
            f2::fmi2FreeInstance(c2);
        }
    }
}

#[test]
fn the_input_policy_and_messages_are_fmi2s_under_fmi3_names() {
    let f = Fmu::in_state(StepMode);
    let fb = vr("F_brake");
    // A finite input below its minimum: clipped, one warning naming the variable, once per run.
    assert_eq!(f.set(fb, -5.0), WARNING);
    assert_eq!(f.get(fb), 0.0);
    let logs = f.take_logs();
    assert_eq!(logs.len(), 1, "{logs:?}");
    let (st, cat, msg) = &logs[0];
    assert_eq!((*st, cat.as_str()), (WARNING, "logStatusWarning"));
    assert!(
        msg.starts_with("fmi3SetFloat64: F_brake = -5 is outside"),
        "{msg}"
    );
    assert_eq!(f.set(fb, -7.0), OK);
    assert!(f.take_logs().is_empty());
    // NaN and infinity are refused, and change nothing.
    f.set(0, 100.0);
    assert_eq!(f.set(0, f64::NAN), ERROR);
    assert_eq!(f.set(0, f64::INFINITY), ERROR);
    assert_eq!(f.get(0), 100.0);
    let logs = f.take_logs();
    assert_eq!(logs.len(), 2);
    assert!(
        logs.iter()
            .all(|(s, _, m)| *s == ERROR && m.starts_with("fmi3SetFloat64: "))
    );
    // A fixed parameter after initialization, the number of values not the number of
    // references, a type the model has none of, Int64 outside Int32: refused.
    assert_eq!(f.set(real::M as u32, 1000.0), ERROR);
    unsafe {
        assert_eq!(
            fmi3SetFloat64(f.inst, [vr::F_TRACTION].as_ptr(), 1, [1.0, 2.0].as_ptr(), 2),
            ERROR
        );
        let mut x = 0.0f32;
        assert_eq!(
            fmi3GetFloat32(f.inst, [vr::F_TRACTION].as_ptr(), 1, &mut x, 1),
            ERROR
        );
        assert_eq!(
            fmi3SetInt64(
                f.inst,
                [vr::F_TRACTION].as_ptr(),
                1,
                [1i64 << 40].as_ptr(),
                1
            ),
            ERROR
        );
        let mut i = 0i32;
        assert_eq!(
            fmi3GetInt32(f.inst, [vr::F_TRACTION].as_ptr(), 1, &mut i, 1),
            ERROR
        );
        // Booleans cross as C bool both ways.
        assert_eq!(
            fmi3SetBoolean(f.inst, [vr::CLIP_TO_LIMITS].as_ptr(), 1, [true].as_ptr(), 1),
            OK
        );
        let mut b = [false; 2];
        assert_eq!(
            fmi3GetBoolean(
                f.inst,
                [vr::CLIP_TO_LIMITS, vr::LIMIT_EXCEEDED].as_ptr(),
                2,
                b.as_mut_ptr(),
                2
            ),
            OK
        );
        assert!(b[0]);
        // A refused get writes nothing.
        let mut y = [7.0; 2];
        assert_eq!(
            fmi3GetFloat64(f.inst, [vr::V, 999].as_ptr(), 2, y.as_mut_ptr(), 2),
            ERROR
        );
        assert_eq!(y, [7.0; 2]);
        let mut bb = [true; 2];
        assert_eq!(
            fmi3GetBoolean(
                f.inst,
                [vr::CLIP_TO_LIMITS, 999].as_ptr(),
                2,
                bb.as_mut_ptr(),
                2
            ),
            ERROR
        );
        assert_eq!(bb, [true; 2]);
    }
    let logs = f.take_logs();
    assert_eq!(logs.len(), 7, "{logs:?}");
    for (_, _, m) in &logs {
        assert!(m.starts_with("fmi3"), "{m}");
        assert!(!m.starts_with("fmi2"), "{m}");
    }
    // fmi3Reset starts a new run: the clip is reported again.
    unsafe {
        assert_eq!(fmi3Reset(f.inst), OK);
    }
    assert_eq!(f.set(fb, -1.0), WARNING);
}

#[test]
fn log_calls_and_messages_carry_fmi3_names_and_plain_text() {
    let f = Fmu::new(true);
    unsafe {
        assert_eq!(
            fmi3SetDebugLogging(f.inst, true, 1, [c"logCalls".as_ptr()].as_ptr()),
            OK
        );
    }
    f.take_logs();
    assert_eq!(f.set(0, 1.0), OK);
    let logs = f.take_logs();
    assert_eq!(logs.len(), 1, "{logs:?}");
    assert_eq!(logs[0].1, "logCalls");
    assert_eq!(logs[0].2, "fmi3SetFloat64");
    // An unknown category is refused with the FMI 3 name, and a % in it reaches the logger
    // unescaped (FMI 3 messages are not printf formats).
    unsafe {
        assert_eq!(
            fmi3SetDebugLogging(f.inst, true, 1, [c"50% #1".as_ptr()].as_ptr()),
            ERROR
        );
    }
    let logs = f.take_logs();
    let err = logs.iter().find(|(s, _, _)| *s == ERROR).unwrap();
    assert!(err.2.starts_with("fmi3SetDebugLogging: "), "{}", err.2);
    assert!(
        err.2.contains("50% #1") && !err.2.contains("%%"),
        "{}",
        err.2
    );
}

#[test]
fn the_messages_are_rewritten_only_where_they_name_an_fmi2_function() {
    use fmi3_export::glue::fmi3_message;
    assert_eq!(
        fmi3_message("fmi2GetReal: no", "fmi3GetFloat64"),
        "fmi3GetFloat64: no"
    );
    assert_eq!(fmi3_message("fmi2DoStep", "fmi3DoStep"), "fmi3DoStep");
    assert_eq!(fmi3_message("100%% of ##3", "fmi3DoStep"), "100% of #3");
    assert_eq!(
        fmi3_message("fmi2 is old: x", "fmi3DoStep"),
        "fmi2 is old: x"
    );
    assert_eq!(
        fmi3_export::glue::path_to_file_uri("/tmp/a b/r%s/"),
        "file:///tmp/a%20b/r%25s/"
    );
    assert_eq!(
        fmi3_export::glue::path_to_file_uri("C:\\FMU\\resources\\"),
        "file:///C:/FMU/resources/"
    );
}

#[test]
fn the_independent_variable_time_reads_the_current_time_and_is_not_settable() {
    let time =
        fmi3_export::time_value_reference(MODEL_INFO.variables.iter().map(|v| v.value_reference));
    assert!(
        MODEL_INFO
            .variables
            .iter()
            .all(|v| v.value_reference != time)
    );
    let f = Fmu::in_state(StepMode);
    let (mut a, mut b, mut c, mut last) = (false, false, false, 0.0);
    unsafe {
        assert_eq!(
            fmi3DoStep(f.inst, 0.0, 0.25, true, &mut a, &mut b, &mut c, &mut last),
            OK
        );
        // time among other variables, in any position; a refused call writes nothing.
        let mut y = [f64::NAN; 3];
        assert_eq!(
            fmi3GetFloat64(f.inst, [14, time, 15].as_ptr(), 3, y.as_mut_ptr(), 3),
            OK
        );
        assert_eq!(y[1], 0.25);
        assert_eq!(y[0].to_bits(), f.get(14).to_bits());
        assert_eq!(y[2].to_bits(), f.get(15).to_bits());
        let mut z = [7.0; 2];
        assert_eq!(
            fmi3GetFloat64(f.inst, [time, 999].as_ptr(), 2, z.as_mut_ptr(), 2),
            ERROR
        );
        assert_eq!(z, [7.0; 2]);
    }
    f.take_logs();
    assert_eq!(f.set(time, 3.0), ERROR);
    let logs = f.take_logs();
    assert!(
        logs[0]
            .2
            .starts_with("fmi3SetFloat64: the independent variable time"),
        "{logs:?}"
    );
}

#[test]
fn model_exchange_is_fmi2s_bit_for_bit() {
    use fmi2_export::types::{fmi2EventInfo, fmi2False, fmi2Status};
    const OK2: fmi2Status = fmi2Status::fmi2OK;
    let c2 = fmi2_instance_of(0, 1500.0, 3.0);
    let f3 = fmi3_instance_of(Fmu::model_exchange(false), 1500.0, 3.0);
    assert_eq!(f3.state(), EventMode);
    let time =
        fmi3_export::time_value_reference(MODEL_INFO.variables.iter().map(|v| v.value_reference));
    let z_vr = fmi3_export::event_indicator_value_reference(time, 0);
    let ins = [0u32, 1, 2, vr("v_wind")];
    let outs = outputs();
    let (mut nx, mut nz) = (0, 0);
    unsafe {
        assert_eq!(fmi3GetNumberOfContinuousStates(f3.inst, &mut nx), OK);
        assert_eq!(fmi3GetNumberOfEventIndicators(f3.inst, &mut nz), OK);
    }
    assert_eq!((nx, nz), (NX, 1));
    let (mut updates, mut changed, mut differing) = (0, 0, 0);
    // An event update on both: the same flags, the same states after it.
    let update = |updates: &mut usize, changed: &mut usize| unsafe {
        let mut info = fmi2EventInfo::default();
        assert_eq!(f2::fmi2NewDiscreteStates(c2, &mut info), OK2);
        let mut b = [true; 5];
        let mut next = f64::NAN;
        let p = b.as_mut_ptr();
        assert_eq!(
            fmi3UpdateDiscreteStates(
                f3.inst,
                p,
                p.add(1),
                p.add(2),
                p.add(3),
                p.add(4),
                &mut next
            ),
            OK
        );
        let flags = [
            info.newDiscreteStatesNeeded,
            info.terminateSimulation,
            info.nominalsOfContinuousStatesChanged,
            info.valuesOfContinuousStatesChanged,
            info.nextEventTimeDefined,
        ]
        .map(|x| x != fmi2False);
        assert_eq!(b, flags);
        assert_eq!(next.to_bits(), info.nextEventTime.to_bits());
        *updates += 1;
        *changed += usize::from(b[3]);
    };
    update(&mut updates, &mut changed);
    unsafe {
        assert_eq!(f2::fmi2EnterContinuousTimeMode(c2), OK2);
        assert_eq!(fmi3EnterContinuousTimeMode(f3.inst), OK);
    }
    let (mut x2, mut x3) = ([0.0; NX], [0.0; NX]);
    let (mut dx2, mut dx3) = ([0.0; NX], [0.0; NX]);
    let (mut z2, mut z3, mut zv) = ([0.0; 1], [0.0; 1], [0.0; 1]);
    let (mut y2, mut y3) = (vec![0.0; outs.len()], vec![0.0; outs.len()]);
    for k in 0..5_000 {
        let (u, h) = drive(k);
        let t = k as f64 * 0.01;
        // States through stops and roll-backs: v crosses 0, and is 0 exactly now and then.
        let mut s = [k as f64 * 1e3; NX];
        s[0] = k as f64 * 0.3;
        s[1] = if k % 17 == 0 {
            0.0
        } else {
            12.0 * (k as f64 * 0.05).sin()
        };
        unsafe {
            assert_eq!(f2::fmi2SetTime(c2, t), OK2);
            assert_eq!(fmi3SetTime(f3.inst, t), OK);
            assert_eq!(f2::fmi2SetReal(c2, ins.as_ptr(), 4, u.as_ptr()), OK2);
            assert_eq!(fmi3SetFloat64(f3.inst, ins.as_ptr(), 4, u.as_ptr(), 4), OK);
            assert_eq!(f2::fmi2SetContinuousStates(c2, s.as_ptr(), NX), OK2);
            assert_eq!(fmi3SetContinuousStates(f3.inst, s.as_ptr(), NX), OK);
            assert_eq!(f2::fmi2GetDerivatives(c2, dx2.as_mut_ptr(), NX), OK2);
            assert_eq!(
                fmi3GetContinuousStateDerivatives(f3.inst, dx3.as_mut_ptr(), NX),
                OK
            );
            assert_eq!(f2::fmi2GetEventIndicators(c2, z2.as_mut_ptr(), 1), OK2);
            assert_eq!(fmi3GetEventIndicators(f3.inst, z3.as_mut_ptr(), 1), OK);
            assert_eq!(fmi3GetFloat64(f3.inst, &z_vr, 1, zv.as_mut_ptr(), 1), OK);
            assert_eq!(f2::fmi2GetContinuousStates(c2, x2.as_mut_ptr(), NX), OK2);
            assert_eq!(fmi3GetContinuousStates(f3.inst, x3.as_mut_ptr(), NX), OK);
            get_both(c2, &f3, &outs, &mut y2, &mut y3);
            let (mut enter, mut term) = (true, true);
            assert_eq!(
                fmi3CompletedIntegratorStep(f3.inst, true, &mut enter, &mut term),
                OK
            );
            assert!(!enter && !term);
        }
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&dx3), bits(&dx2), "derivatives at k = {k}");
        assert_eq!(bits(&z3), bits(&z2), "event indicator at k = {k}");
        assert_eq!(bits(&zv), bits(&z2), "eventIndicator1 at k = {k}");
        assert_eq!(bits(&x3), bits(&x2), "states at k = {k}");
        assert_eq!(bits(&y3), bits(&y2), "outputs at k = {k}");
        differing += usize::from(dx2[1] != 0.0);
        // Every few samples an event: both switch the mode (the update may stop or release
        // the car), then continue.
        if h >= 0.1 {
            unsafe {
                assert_eq!(f2::fmi2EnterEventMode(c2), OK2);
                assert_eq!(fmi3EnterEventMode(f3.inst), OK);
            }
            update(&mut updates, &mut changed);
            unsafe {
                assert_eq!(f2::fmi2EnterContinuousTimeMode(c2), OK2);
                assert_eq!(fmi3EnterContinuousTimeMode(f3.inst), OK);
            }
        }
    }
    // The run covered events that changed the states and derivatives that are not 0.
    assert!(
        updates > 1000 && changed > 0 && differing > 1000,
        "{updates} {changed} {differing}"
    );
    unsafe { f2::fmi2FreeInstance(c2) };
}

/// The mode is part of the FMI 3 FMU state too: saved in Continuous-Time Mode after the solver
/// crossed v = 0 while braking (still the forward mode, the brake acting backward) and before
/// the event, restored into another instance through the serialized bytes, both continue
/// identically: the same derivatives now, the same stop at the event update.
#[test]
fn the_mode_between_a_zero_crossing_and_its_event_is_part_of_the_fmu_state() {
    let a = Fmu::me_in_state(ContinuousTimeMode);
    let b = Fmu::me_in_state(ContinuousTimeMode);
    let n_states = NX;
    let observe = |f: &Fmu| unsafe {
        let mut dx = vec![f64::NAN; n_states];
        let mut x = vec![f64::NAN; n_states];
        let mut z = [f64::NAN];
        assert_eq!(
            fmi3GetContinuousStateDerivatives(f.inst, dx.as_mut_ptr(), n_states),
            OK
        );
        assert_eq!(
            fmi3GetContinuousStates(f.inst, x.as_mut_ptr(), n_states),
            OK
        );
        assert_eq!(fmi3GetEventIndicators(f.inst, z.as_mut_ptr(), 1), OK);
        dx.iter()
            .chain(&x)
            .chain(&z)
            .map(|v| v.to_bits())
            .collect::<Vec<_>>()
    };
    let event = |f: &Fmu| unsafe {
        let mut b = [true; 5];
        let mut next = f64::NAN;
        let p = b.as_mut_ptr();
        assert_eq!(fmi3EnterEventMode(f.inst), OK);
        assert_eq!(
            fmi3UpdateDiscreteStates(f.inst, p, p.add(1), p.add(2), p.add(3), p.add(4), &mut next),
            OK
        );
        assert_eq!(fmi3EnterContinuousTimeMode(f.inst), OK);
        (b, observe(f))
    };
    unsafe {
        assert_eq!(a.set(vr("F_brake"), 3000.0), OK);
        assert_eq!(fmi3SetTime(a.inst, 2.0), OK);
        let mut s = [0.0; NX];
        s[..2].copy_from_slice(&[25.0, -1e-9]);
        assert_eq!(fmi3SetContinuousStates(a.inst, s.as_ptr(), NX), OK);
        let crossed = observe(&a);
        let dv = f64::from_bits(crossed[1]);
        assert!(
            dv < -1.0,
            "forward mode: the brake still acts backward ({dv})"
        );
        let mut saved = null_mut();
        assert_eq!(fmi3GetFMUState(a.inst, &mut saved), OK);
        let mut n = 0;
        assert_eq!(fmi3SerializedFMUStateSize(a.inst, saved, &mut n), OK);
        let mut bytes = vec![0u8; n];
        assert_eq!(
            fmi3SerializeFMUState(a.inst, saved, bytes.as_mut_ptr(), n),
            OK
        );
        let mut t = null_mut();
        assert_eq!(
            fmi3DeserializeFMUState(b.inst, bytes.as_ptr(), n, &mut t),
            OK
        );
        assert_eq!(fmi3SetFMUState(b.inst, t), OK);
        assert_eq!(b.state(), ContinuousTimeMode);
        assert_eq!(observe(&b), crossed);
        // a goes on to the event and is held; back to the saved state, it is where b is.
        let held = event(&a);
        assert_eq!(held.0, [false, false, false, true, false]);
        assert_eq!(fmi3SetFMUState(a.inst, saved), OK);
        assert_eq!(observe(&a), crossed);
        assert_eq!(event(&a), held);
        assert_eq!(event(&b), held);
        assert_eq!(fmi3FreeFMUState(a.inst, &mut saved), OK);
        assert_eq!(fmi3FreeFMUState(b.inst, &mut t), OK);
    }
}

/// Under Model Exchange the knowns are the inputs and the continuous states: FMI 3's
/// directional derivatives of every Float64 output with respect to both are FMI 2's, bit for
/// bit, in the forward and backward modes and held; the speed moves some of them.
#[test]
fn model_exchange_directional_derivatives_with_the_states_equal_fmi2s() {
    use fmi2_export::types::fmi2Status;
    let outs = outputs();
    let me = vehicle_body::MODEL_EXCHANGE.unwrap();
    let vr_of = |slot: usize| MODEL_INFO.real_at(slot).unwrap().value_reference;
    let knowns: Vec<u32> = [0u32, 1, 2, vr("v_wind")]
        .into_iter()
        .chain(me.states.iter().map(|s| vr_of(*s)))
        .collect();
    let n = knowns.len();
    for (v0, u) in [
        (20.0, [1000.0, 200.0, 0.03, 2.0]),
        (-1.5, [0.0, 300.0, 0.1, 0.0]),
        (0.0, [100.0, 3000.0, 0.0, 1.0]),
    ] {
        let c2 = fmi2_instance_of(0, 1524.0, v0);
        let f3 = fmi3_instance_of(Fmu::model_exchange(false), 1524.0, v0);
        unsafe {
            assert_eq!(
                f2::fmi2SetReal(
                    c2,
                    [vr::F_TRACTION, vr::F_BRAKE, vr::THETA, vr::V_WIND].as_ptr(),
                    4,
                    u.as_ptr()
                ),
                fmi2Status::fmi2OK
            );
            assert_eq!(
                fmi3SetFloat64(
                    f3.inst,
                    [vr::F_TRACTION, vr::F_BRAKE, vr::THETA, vr::V_WIND].as_ptr(),
                    4,
                    u.as_ptr(),
                    4
                ),
                OK
            );
            let mut moved_by_v = false;
            for k in 0..n {
                let mut seed = vec![0.0; n];
                seed[k] = 1.0;
                let (d2, d3) = both_directional_derivatives(c2, &f3, &outs, &knowns, &seed);
                assert_eq!(
                    d2.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                    d3.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                    "v0 = {v0}, known {}",
                    knowns[k]
                );
                if knowns[k] == vr("v") {
                    let a = outs.iter().position(|o| *o == vr("a")).unwrap();
                    moved_by_v = d3[a] != 0.0;
                }
            }
            // Moving, a depends on v (drag, F1); held, not at all.
            assert_eq!(moved_by_v, v0 != 0.0, "v0 = {v0}");
            f2::fmi2FreeInstance(c2);
        }
    }
}

/// `fmi3GetDirectionalDerivative`, or `fmi3GetAdjointDerivative` (the same signature), through
/// `f` on `i`, each array's length that of its slice.
///
/// # Safety
/// `i` is an instance of this FMU (or a pointer the FMU must refuse).
unsafe fn derivative(
    f: fmi3GetDirectionalDerivativeTYPE,
    i: fmi3Instance,
    unknowns: &[fmi3ValueReference],
    knowns: &[fmi3ValueReference],
    seed: &[f64],
    sensitivity: &mut [f64],
) -> fmi3Status {
    unsafe {
        f(
            i,
            unknowns.as_ptr(),
            unknowns.len(),
            knowns.as_ptr(),
            knowns.len(),
            seed.as_ptr(),
            seed.len(),
            sensitivity.as_mut_ptr(),
            sensitivity.len(),
        )
    }
}

/// [`derivative`] of `a` with respect to `F_traction`, seed 1.
///
/// # Safety
/// As [`derivative`].
unsafe fn da_df_traction(f: fmi3GetDirectionalDerivativeTYPE, i: fmi3Instance) -> fmi3Status {
    unsafe { derivative(f, i, &[vr::A], &[vr::F_TRACTION], &[1.0], &mut [0.0]) }
}

/// The Reals `outs` through `fmi2GetReal` on `c2` into `y2` and through `fmi3GetFloat64` on
/// `f3` into `y3`.
///
/// # Safety
/// `c2` is an FMI 2 instance of this FMU.
unsafe fn get_both(
    c2: fmi2_export::types::fmi2Component,
    f3: &Fmu,
    outs: &[u32],
    y2: &mut [f64],
    y3: &mut [f64],
) {
    unsafe {
        f2::fmi2GetReal(c2, outs.as_ptr(), outs.len(), y2.as_mut_ptr());
        fmi3GetFloat64(
            f3.inst,
            outs.as_ptr(),
            outs.len(),
            y3.as_mut_ptr(),
            outs.len(),
        );
    }
}

/// `fmi2GetDirectionalDerivative` on `c2` and `fmi3GetDirectionalDerivative` on `f3` of the
/// unknowns `outs` with respect to `knowns` for `seed`, both OK.
fn both_directional_derivatives(
    c2: fmi2_export::types::fmi2Component,
    f3: &Fmu,
    outs: &[u32],
    knowns: &[u32],
    seed: &[f64],
) -> (Vec<f64>, Vec<f64>) {
    let (mut d2, mut d3) = (vec![f64::NAN; outs.len()], vec![f64::NAN; outs.len()]);
    unsafe {
        let s2 = f2::fmi2GetDirectionalDerivative(
            c2,
            outs.as_ptr(),
            outs.len(),
            knowns.as_ptr(),
            knowns.len(),
            seed.as_ptr(),
            d2.as_mut_ptr(),
        );
        assert_eq!(s2, fmi2_export::types::fmi2Status::fmi2OK);
        let s3 = derivative(
            fmi3GetDirectionalDerivative,
            f3.inst,
            outs,
            knowns,
            seed,
            &mut d3,
        );
        assert_eq!(s3, OK);
    }
    (d2, d3)
}
