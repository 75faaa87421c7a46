//! Random call sequences over the interfaces beside FMI 2.0 Co-Simulation (which
//! tests/robustness.rs covers): FMI 2.0 Model Exchange, FMI 3.0 Co-Simulation and FMI 3.0 Model
//! Exchange, in-process through the exported `extern "C"` functions.
//!
//! Each sequence calls every function of the interface, in every state the sequence reaches, with
//! valid and hostile arguments (wrong state, NULL pointers, wrong lengths, NaN and infinities,
//! unknown value references, foreign, freed and bogus FMU states, damaged and forged serialized
//! states, a NULL instance). An oracle written from the standards' state tables (FMI 2.0 section
//! 3.2.3; FMI 3.0 sections 3.2 and 4.3; not the glue's masks) and from the model description
//! says which calls must succeed and which must be refused; it checks:
//!
//! - every status (OK, Warning for the first clip of an input in a run, Error) and the state the
//!   call leaves the instance in; one error message for each refused call; never fmi*Fatal;
//! - a refused call changes nothing: the FMU state (read back through a serialized FMU state)
//!   and everything a get returns are the same before and after it;
//! - what the gets return: the inputs and parameters as set (clipped), the FMI 3 independent
//!   variable `time`, the Model Exchange states as set and consistent with the Real variables
//!   they are (and their derivatives), the nominals and event indicators of the model
//!   description; under FMI 3 Co-Simulation every output bit for bit against the physics (the
//!   reference of common/robust.rs);
//! - after the sequence, the accepted calls alone, replayed on a fresh instance, give the same
//!   state and values (so the refused calls in between changed nothing, in sum), and after
//!   fmi*Reset a standard run gives the results of a fresh instance.
//!
//! The numbers of continuous states and event indicators, and the variables that are states and
//! derivatives, come from the model descriptions (the FMI 2 XML through fmi2-schema, the FMI 3
//! XML of the packaged archive), never from constants here.
//!
//! `VB_LONG_TESTS=1` runs more and longer sequences; `VB_FUZZ_SEED=<u64>|random` picks the seed
//! (each test adds its own offset; each prints the seed it ran, and a failure names it).

mod common;
#[path = "common/robust.rs"]
mod robust;

use fmi2_export::model::Model;
use fmi2_export::state::{self as st2, ComponentState, Phase};
use fmi2_sys::*;
use fmi3_export::types::*;
use proptest::prelude::*;
use robust::{
    Damage, Kind, N_REAL, Ptrs, REALS, RefState, Slot, TimeArg, any_damage, any_real, any_slot,
    any_step, any_time_arg, any_vr, array_ok, arrays, clipped, is_boolean, kind_of, params_ok,
    set_refusal, tol, vr_of,
};
use std::cell::RefCell;
use std::collections::HashMap;
use std::ffi::{c_char, c_void};
use std::ptr::{null, null_mut};
use std::sync::OnceLock;
use std::time::{Duration, Instant};
use vehicle_body::fmi2_exports as f2;
use vehicle_body::fmi3_exports as f3;
use vehicle_body::{MODEL_INFO, VehicleBody, vr};

fn seed() -> u64 {
    robust::seed(0x5eed_4e1f_2026)
}

// ------------------------------------------------------------------------------------------
// The interfaces and what their model descriptions say
// ------------------------------------------------------------------------------------------

#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
enum Iface {
    Fmi2Me,
    Fmi3Cs,
    Fmi3Me,
}

impl Iface {
    fn me(self) -> bool {
        self != Iface::Fmi3Cs
    }
    fn fmi3(self) -> bool {
        self != Iface::Fmi2Me
    }
    fn desc(self) -> &'static Desc {
        if self.fmi3() { desc3() } else { desc2() }
    }
}

/// The Model Exchange interface as a model description declares it.
#[derive(Debug)]
struct Desc {
    /// Value references of the continuous states, in their order.
    states: Vec<u32>,
    /// Value references of their derivatives, in the same order.
    derivatives: Vec<u32>,
    /// The nominal of each state (1 where none is declared).
    nominals: Vec<f64>,
    n_z: usize,
    /// FMI 3: the independent variable and the event indicators' Float64 variables.
    time_vr: Option<u32>,
    z_vrs: Vec<u32>,
}

impl Desc {
    /// The length of the Model Exchange array `which` (0 states, 1 derivatives, 2 event
    /// indicators, 3 nominals).
    fn me_len(&self, which: u8) -> usize {
        if which == 2 {
            self.n_z
        } else {
            self.states.len()
        }
    }
}

/// The FMI 2 model description through fmi2-schema: the derivatives of ModelStructure, the
/// states their `derivative` attributes name, numberOfEventIndicators.
fn desc2() -> &'static Desc {
    static D: OnceLock<Desc> = OnceLock::new();
    D.get_or_init(|| {
        let md = fmi2_schema::ModelDescription::from_xml(vehicle_body::MODEL_DESCRIPTION_XML)
            .expect("the FMI 2 model description parses");
        let mut states = Vec::new();
        let mut derivatives = Vec::new();
        let mut nominals = Vec::new();
        for u in &md.model_structure.derivatives {
            let der = md.unknown_variable(u);
            let k = der.derivative().expect("a derivative names its state") as usize;
            let state = &md.model_variables[k - 1];
            derivatives.push(der.value_reference);
            states.push(state.value_reference);
            nominals.push(nominal_of(&format!("{state:?}")));
        }
        Desc {
            states,
            derivatives,
            nominals,
            n_z: md.number_of_event_indicators.unwrap_or(0) as usize,
            time_vr: None,
            z_vrs: Vec::new(),
        }
    })
}

/// The `nominal` in a variable's debug text (fmi2-schema keeps it as `nominal: Some(x)`), else 1.
fn nominal_of(debug: &str) -> f64 {
    debug
        .split("nominal: Some(")
        .nth(1)
        .and_then(|r| r.split(')').next())
        .and_then(|x| x.parse().ok())
        .unwrap_or(1.0)
}

/// `name="..."` of one XML element's text.
fn attr<'a>(element: &'a str, name: &str) -> Option<&'a str> {
    let key = format!(" {name}=\"");
    let start = element.find(&key)? + key.len();
    Some(&element[start..start + element[start..].find('"')?])
}

/// The elements `<tag .../>` (or `<tag ...>`) of `xml`, each as its text up to its `>`.
fn elements<'a>(xml: &'a str, tag: &str) -> Vec<&'a str> {
    let open = format!("<{tag} ");
    xml.match_indices(&open)
        .map(|(i, _)| &xml[i..i + xml[i..].find('>').unwrap()])
        .collect()
}

/// The FMI 3 model description of the packaged archive: ContinuousStateDerivative in
/// ModelStructure, the states their Float64s' `derivative` attributes name, the EventIndicator
/// elements, the independent variable.
fn desc3() -> &'static Desc {
    static D: OnceLock<Desc> = OnceLock::new();
    D.get_or_init(|| {
        let file = std::fs::File::open(common::fmu3()).unwrap();
        let mut zip = zip::ZipArchive::new(file).unwrap();
        let mut xml = String::new();
        std::io::Read::read_to_string(&mut zip.by_name("modelDescription.xml").unwrap(), &mut xml)
            .unwrap();
        let floats = elements(&xml, "Float64");
        let vr = |e: &str| -> u32 { attr(e, "valueReference").unwrap().parse().unwrap() };
        let float = |r: u32| *floats.iter().find(|e| vr(e) == r).unwrap();
        let mut states = Vec::new();
        let mut derivatives = Vec::new();
        let mut nominals = Vec::new();
        for d in elements(&xml, "ContinuousStateDerivative") {
            let der = vr(d);
            let state: u32 = attr(float(der), "derivative").unwrap().parse().unwrap();
            derivatives.push(der);
            states.push(state);
            nominals.push(attr(float(state), "nominal").map_or(1.0, |x| x.parse().unwrap()));
        }
        let z_vrs: Vec<u32> = elements(&xml, "EventIndicator")
            .iter()
            .map(|e| vr(e))
            .collect();
        let time_vr = floats
            .iter()
            .find(|e| attr(e, "causality") == Some("independent"))
            .map(|e| vr(e));
        Desc {
            states,
            derivatives,
            nominals,
            n_z: z_vrs.len(),
            time_vr,
            z_vrs,
        }
    })
}

// ------------------------------------------------------------------------------------------
// The oracle: the standards' state tables
// ------------------------------------------------------------------------------------------

/// The states the three interfaces have (FMI 2 ME: instantiated, initialization, event,
/// continuous-time, terminated; FMI 3 CS: Instantiated, Initialization Mode, Step Mode,
/// Terminated; FMI 3 ME: as FMI 2 ME).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum St {
    Instantiated,
    Init,
    Step,
    Event,
    Cont,
    Terminated,
}

impl St {
    fn index(self) -> usize {
        self as usize
    }
    /// The state of the glue's serialized phase, as far as this interface has it.
    fn of(p: Phase) -> Option<St> {
        Some(match p {
            Phase::Instantiated => St::Instantiated,
            Phase::InitializationMode => St::Init,
            Phase::StepComplete => St::Step,
            Phase::EventMode => St::Event,
            Phase::ContinuousTimeMode => St::Cont,
            Phase::Terminated => St::Terminated,
            _ => return None,
        })
    }
}

/// The functions, grouped where the tables treat them alike.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum F {
    SetDebugLogging,
    SetupExperiment,
    EnterInit,
    ExitInit,
    Terminate,
    Reset,
    Get,
    Set,
    FmuState,
    DirectionalDerivative,
    DoStep,
    EnterEventMode,
    NewDiscreteStates,
    EnterContinuousTimeMode,
    CompletedIntegratorStep,
    SetTime,
    SetContinuousStates,
    GetMe,
    GetNumber,
}

/// May `f` be called in `s` (of `iface`)? From the standards' tables, for the capabilities this
/// FMU declares (FMI 3 CS without Event Mode; no CS functions on an ME instance and no ME
/// functions on a CS instance).
fn allowed(iface: Iface, f: F, s: St) -> bool {
    use St::*;
    let me = iface.me();
    match f {
        F::SetDebugLogging | F::Reset | F::FmuState => true,
        F::SetupExperiment => !iface.fmi3() && s == Instantiated,
        F::EnterInit => s == Instantiated,
        F::ExitInit => s == Init,
        F::Terminate => {
            if me {
                matches!(s, Event | Cont)
            } else {
                s == Step
            }
        }
        F::Get | F::DirectionalDerivative => s != Instantiated,
        F::Set => s != Terminated,
        F::DoStep => !me && s == Step,
        F::EnterEventMode | F::SetTime => me && matches!(s, Event | Cont),
        F::NewDiscreteStates | F::EnterContinuousTimeMode => me && s == Event,
        F::CompletedIntegratorStep | F::SetContinuousStates => me && s == Cont,
        F::GetMe => me && matches!(s, Init | Event | Cont | Terminated),
        F::GetNumber => me && iface.fmi3(),
    }
}

/// May a variable of `kind` be set in `s`? Fixed parameters before initialization ends, tunable
/// ones also between steps and in event mode, continuous inputs anywhere a set is allowed
/// (continuous-time mode: only they); outputs never.
fn settable(kind: Kind, s: St) -> bool {
    match kind {
        Kind::Output => false,
        Kind::Fixed => matches!(s, St::Instantiated | St::Init),
        Kind::Tunable => s != St::Cont,
        Kind::Input => true,
    }
}

// ------------------------------------------------------------------------------------------
// Calls
// ------------------------------------------------------------------------------------------

#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
enum Op {
    /// FMI 2 only (FMI 3 passes the experiment to fmi3EnterInitializationMode).
    Setup {
        start: f64,
        stop: Option<f64>,
    },
    Enter {
        start: f64,
        stop: Option<f64>,
    },
    Exit,
    Terminate,
    Reset,
    /// The usual start: (setup,) enter, set the values, exit; ME: one event update and on to
    /// continuous-time mode (if `to_cont`).
    Boot {
        start: f64,
        stop: Option<f64>,
        values: Vec<(u32, f64)>,
        to_cont: bool,
    },
    SetReal {
        vrs: Vec<u32>,
        vals: Vec<f64>,
        ptrs: Ptrs,
        /// FMI 3: nValues - nValueReferences.
        count_delta: i8,
    },
    GetReal {
        vrs: Vec<u32>,
        ptrs: Ptrs,
        count_delta: i8,
    },
    SetBoolean {
        vrs: Vec<u32>,
        vals: Vec<bool>,
        ptrs: Ptrs,
    },
    GetBoolean {
        vrs: Vec<u32>,
        ptrs: Ptrs,
    },
    DoStep {
        t: TimeArg,
        h: f64,
        null_outs: bool,
    },
    Probe,
    SetDebugLogging {
        on: bool,
        cat: Option<usize>,
        unknown: bool,
    },
    GetState(Slot),
    SetState(Slot),
    FreeState(Slot),
    Serialize {
        slot: Slot,
        delta: i64,
    },
    Deserialize {
        blob: usize,
        damage: Damage,
        into: Slot,
    },
    /// The current state under another phase, with a valid checksum.
    Forge {
        phase: usize,
        into: Slot,
    },
    DirectionalDerivative {
        unknown: Vec<u32>,
        known: Vec<u32>,
        count_delta: i8,
    },
    EnterEventMode,
    /// FMI 2: `null` passes no fmi2EventInfo (refused); FMI 3: all out arguments NULL (allowed).
    NewDiscreteStates {
        null: bool,
    },
    EnterContinuousTimeMode,
    /// `null`: 0 none, 1 enterEventMode, 2 terminateSimulation NULL.
    CompletedIntegratorStep {
        null: u8,
    },
    SetTime(f64),
    SetContinuousStates {
        vals: Vec<f64>,
        null: bool,
    },
    /// `which`: 0 states, 1 derivatives, 2 event indicators, 3 nominals; `n` = the right length
    /// plus `delta`.
    GetMe {
        which: u8,
        delta: i8,
        null: bool,
    },
    /// FMI 3: 0 continuous states, 1 event indicators.
    GetNumber {
        which: u8,
        null: bool,
    },
    /// Function `k` (modulo the list) with a NULL instance.
    NullInstance(usize),
}

fn count_delta() -> impl Strategy<Value = i8> {
    prop_oneof![12 => Just(0i8), 1 => -2i8..3]
}

/// Real value references: the model's, the Booleans', unknown ones, and (FMI 3) the
/// independent variable and the event indicators.
fn any_vr_of(extra: Vec<u32>) -> BoxedStrategy<u32> {
    if extra.is_empty() {
        any_vr().boxed()
    } else {
        prop_oneof![8 => any_vr(), 1 => prop::sample::select(extra)].boxed()
    }
}

fn any_op(iface: Iface) -> impl Strategy<Value = Op> {
    let d = iface.desc();
    let nx = d.states.len();
    let extra: Vec<u32> = d
        .time_vr
        .into_iter()
        .chain(d.z_vrs.iter().copied())
        .collect();
    let vr = any_vr_of(extra);
    let start = prop_oneof![4 => Just(0.0), 1 => any_real()];
    let stop = prop::option::of(prop_oneof![3 => 1.0..1e4f64, 1 => any_real()]);
    let lifecycle = prop_oneof![
        (start.clone(), stop.clone()).prop_map(|(start, stop)| Op::Setup { start, stop }),
        (start.clone(), stop.clone()).prop_map(|(start, stop)| Op::Enter { start, stop }),
        Just(Op::Exit),
        Just(Op::Terminate),
        Just(Op::Reset),
        (
            prop_oneof![3 => Just(0.0), 1 => -100.0..100.0f64],
            prop::option::of(10.0..1e4f64),
            robust::boot_values(),
            prop::bool::weighted(0.7),
        )
            .prop_map(|(start, stop, values, to_cont)| Op::Boot {
                start,
                stop,
                values,
                to_cont
            }),
    ];
    let vrs = prop::collection::vec(vr.clone(), 0..5);
    let values = prop_oneof![
        6 => (0usize..4)
            .prop_flat_map(move |n| (
                prop::collection::vec(vr.clone(), n),
                prop::collection::vec(any_real(), n),
                robust::any_ptrs(),
                count_delta()
            ))
            .prop_map(|(vrs, vals, ptrs, count_delta)| Op::SetReal { vrs, vals, ptrs, count_delta }),
        4 => (vrs.clone(), robust::any_ptrs(), count_delta())
            .prop_map(|(vrs, ptrs, count_delta)| Op::GetReal { vrs, ptrs, count_delta }),
        2 => (0usize..3)
            .prop_flat_map(|n| (
                prop::collection::vec(robust::boolean_vr(), n),
                prop::collection::vec(any::<bool>(), n),
                robust::any_ptrs()
            ))
            .prop_map(|(vrs, vals, ptrs)| Op::SetBoolean { vrs, vals, ptrs }),
        1 => (
            prop::collection::vec(prop_oneof![Just(vr::CLIP_TO_LIMITS), Just(vr::LIMIT_EXCEEDED), any_vr()], 0..3),
            robust::any_ptrs()
        )
            .prop_map(|(vrs, ptrs)| Op::GetBoolean { vrs, ptrs }),
        3 => Just(Op::Probe),
    ];
    let states = prop_oneof![
        4 => any_slot().prop_map(Op::GetState),
        3 => any_slot().prop_map(Op::SetState),
        3 => any_slot().prop_map(Op::FreeState),
        2 => (any_slot(), prop_oneof![6 => Just(0i64), 1 => -3i64..4])
            .prop_map(|(slot, delta)| Op::Serialize { slot, delta }),
        2 => (0usize..16, any_damage(), any_slot())
            .prop_map(|(blob, damage, into)| Op::Deserialize { blob, damage, into }),
        2 => (0usize..10, any_slot()).prop_map(|(phase, into)| Op::Forge { phase, into }),
    ];
    let state_vrs = d.states.clone();
    let me = prop_oneof![
        3 => Just(Op::EnterEventMode),
        3 => prop::bool::weighted(0.1).prop_map(|null| Op::NewDiscreteStates { null }),
        3 => Just(Op::EnterContinuousTimeMode),
        3 => prop_oneof![8 => Just(0u8), 1 => 1u8..3].prop_map(|null| Op::CompletedIntegratorStep { null }),
        3 => prop_oneof![6 => 0.0..100.0f64, 1 => any_real()].prop_map(Op::SetTime),
        4 => (
            prop_oneof![
                10 => prop::collection::vec(prop_oneof![6 => -50.0..1e3f64, 1 => any_real()], nx),
                1 => prop::collection::vec(any_real(), 0..nx + 3)
            ],
            prop::bool::weighted(0.05)
        )
            .prop_map(|(vals, null)| Op::SetContinuousStates { vals, null }),
        5 => (0u8..4, prop_oneof![10 => Just(0i8), 1 => -2i8..3], prop::bool::weighted(0.05))
            .prop_map(|(which, delta, null)| Op::GetMe { which, delta, null }),
        1 => (0u8..2, prop::bool::weighted(0.1)).prop_map(|(which, null)| Op::GetNumber { which, null }),
    ];
    let steps = (any_time_arg(), any_step(), prop::bool::weighted(0.2))
        .prop_map(|(t, h, null_outs)| Op::DoStep { t, h, null_outs });
    let misc = prop_oneof![
        2 => (any::<bool>(), prop::option::of(0usize..5), prop::bool::weighted(0.1))
            .prop_map(|(on, cat, unknown)| Op::SetDebugLogging { on, cat, unknown }),
        3 => (
            prop::collection::vec(prop_oneof![4 => vr_of(|k| k == Kind::Output), 1 => any_vr()], 0..4),
            prop::collection::vec(prop_oneof![
                4 => vr_of(|k| k == Kind::Input),
                2 => prop::sample::select(state_vrs),
                1 => any_vr()
            ], 0..4),
            count_delta()
        )
            .prop_map(|(unknown, known, count_delta)| Op::DirectionalDerivative { unknown, known, count_delta }),
        1 => (0usize..64).prop_map(Op::NullInstance),
    ];
    // Co-Simulation steps more; Model Exchange switches modes and moves its states more (and
    // each calls the other's functions now and then, to be refused).
    let (w_me, w_steps) = if iface.me() { (10, 1) } else { (1, 7) };
    prop_oneof![
        5 => lifecycle,
        7 => values,
        4 => states,
        w_me => me,
        w_steps => steps,
        2 => misc,
    ]
}

fn any_sequence(iface: Iface, max_len: usize) -> impl Strategy<Value = (bool, Vec<Op>)> {
    (
        prop::bool::weighted(0.2),
        prop::collection::vec(any_op(iface), 1..max_len),
    )
}

// ------------------------------------------------------------------------------------------
// The harness
// ------------------------------------------------------------------------------------------

/// The log records of one instance: (status, category, message).
#[derive(Default)]
struct Log(RefCell<Vec<(i32, String, String)>>);

unsafe extern "C" fn capture3(
    env: fmi3InstanceEnvironment,
    status: fmi3Status,
    category: fmi3String,
    message: fmi3String,
) {
    let log = unsafe { &*(env as *const Log) };
    if let Ok(mut recs) = log.0.try_borrow_mut() {
        recs.push((status.0, robust::lossy(category), robust::lossy(message)));
    }
}

/// Methods of [`Inst`] calling the function of its version, FMI 3 or FMI 2, with the arguments
/// after the instance each takes; the status as a number.
macro_rules! either_version {
    ($(
        $name:ident($($arg:ident: $ty:ty),*) =
            $f3:ident($($a3:expr),*) | $f2:ident($($a2:expr),*);
    )*) => {$(
        unsafe fn $name(&self, $($arg: $ty),*) -> i32 {
            unsafe {
                if self.iface.fmi3() {
                    f3::$f3(self.p, $($a3),*).0
                } else {
                    f2::$f2(self.p, $($a2),*).0
                }
            }
        }
    )*};
}

/// An instance of one interface and its log.
struct Inst {
    iface: Iface,
    p: *mut c_void,
    log: Box<Log>,
    /// FMI 2: the logger's records (robust.rs's capturing logger) and its callbacks.
    sink2: Option<(Box<robust::Sink>, Box<fmi2CallbackFunctions>)>,
}

impl Inst {
    fn new(iface: Iface, logging_on: bool) -> Inst {
        let log = Box::new(Log::default());
        let guid = std::ffi::CString::new(MODEL_INFO.guid).unwrap();
        let env = &*log as *const Log as *mut c_void;
        let (p, sink2) = unsafe {
            match iface {
                Iface::Fmi2Me => {
                    let (c, sink, cb) = robust::instantiate_raw(
                        Some(c"robust me"),
                        fmi2Type::fmi2ModelExchange as i32,
                        Some(&guid),
                        logging_on,
                    );
                    (c, Some((sink, cb)))
                }
                Iface::Fmi3Cs => (
                    f3::fmi3InstantiateCoSimulation(
                        c"robust cs".as_ptr(),
                        guid.as_ptr(),
                        null(),
                        false,
                        logging_on,
                        false,
                        false,
                        null(),
                        0,
                        env,
                        Some(capture3),
                        None,
                    ),
                    None,
                ),
                Iface::Fmi3Me => (
                    f3::fmi3InstantiateModelExchange(
                        c"robust me".as_ptr(),
                        guid.as_ptr(),
                        null(),
                        false,
                        logging_on,
                        env,
                        Some(capture3),
                    ),
                    None,
                ),
            }
        };
        assert!(!p.is_null(), "{iface:?}: instantiation refused");
        Inst {
            iface,
            p,
            log,
            sink2,
        }
    }

    /// The records logged since the last call, as (status, category).
    fn take_logs(&self) -> Vec<(i32, String, String)> {
        match &self.sink2 {
            Some((sink, _)) => std::mem::take(&mut *sink.recs.borrow_mut())
                .into_iter()
                .map(|r| (r.status, r.category, r.message))
                .collect(),
            None => self.log.0.take(),
        }
    }

    fn free(&self) {
        unsafe {
            if self.iface.fmi3() {
                f3::fmi3FreeInstance(self.p)
            } else {
                f2::fmi2FreeInstance(self.p)
            }
        }
    }

    // The FMU state functions and the Real gets and sets of either version.
    either_version! {
        get_state(s: *mut *mut c_void) = fmi3GetFMUState(s) | fmi2GetFMUstate(s);
        set_state(s: *mut c_void) = fmi3SetFMUState(s) | fmi2SetFMUstate(s);
        free_state(s: *mut *mut c_void) = fmi3FreeFMUState(s) | fmi2FreeFMUstate(s);
        state_size(s: *mut c_void, n: *mut usize) =
            fmi3SerializedFMUStateSize(s, n) | fmi2SerializedFMUstateSize(s, n);
        serialize(s: *mut c_void, buf: *mut u8, n: usize) =
            fmi3SerializeFMUState(s, buf, n) | fmi2SerializeFMUstate(s, buf as *mut c_char, n);
        deserialize(buf: *const u8, n: usize, s: *mut *mut c_void) =
            fmi3DeserializeFMUState(buf, n, s)
                | fmi2DeSerializeFMUstate(buf as *const c_char, n, s);
        get_real(vr: *const u32, n: usize, out: *mut f64, nv: usize) =
            fmi3GetFloat64(vr, n, out, nv) | fmi2GetReal(vr, n, out);
        set_real(vr: *const u32, n: usize, x: *const f64, nv: usize) =
            fmi3SetFloat64(vr, n, x, nv) | fmi2SetReal(vr, n, x);
    }
    /// `which`: 0 states, 1 derivatives, 2 event indicators, 3 nominals.
    unsafe fn get_me(&self, which: u8, out: *mut f64, n: usize) -> i32 {
        let p = self.p;
        unsafe {
            if self.iface.fmi3() {
                match which {
                    0 => f3::fmi3GetContinuousStates(p, out, n),
                    1 => f3::fmi3GetContinuousStateDerivatives(p, out, n),
                    2 => f3::fmi3GetEventIndicators(p, out, n),
                    _ => f3::fmi3GetNominalsOfContinuousStates(p, out, n),
                }
                .0
            } else {
                match which {
                    0 => f2::fmi2GetContinuousStates(p, out, n),
                    1 => f2::fmi2GetDerivatives(p, out, n),
                    2 => f2::fmi2GetEventIndicators(p, out, n),
                    _ => f2::fmi2GetNominalsOfContinuousStates(p, out, n),
                }
                .0
            }
        }
    }

    /// The instance's state as a serialized FMU state holds it (NULL if the FMU refuses).
    fn snapshot(&self) -> Option<ComponentState> {
        unsafe {
            let mut s = null_mut();
            if self.get_state(&mut s) != 0 {
                return None;
            }
            let mut n = 0;
            assert_eq!(self.state_size(s, &mut n), 0);
            let mut buf = vec![0u8; n];
            assert_eq!(self.serialize(s, buf.as_mut_ptr(), n), 0);
            assert_eq!(self.free_state(&mut s), 0);
            Some(
                st2::deserialize(&MODEL_INFO, VehicleBody::DISCRETE_STATES, &buf)
                    .expect("the FMU's own state parses"),
            )
        }
    }
}

const OK: i32 = 0;
const WARNING: i32 = 1;
const ERROR: i32 = 3;

/// Phase, time, start and stop time (bits), the inputs and parameters (bits), the Boolean
/// parameter.
type SeenCore = (Phase, u64, u64, Option<u64>, Vec<u64>, bool);

/// What an importer can see of an instance: its FMU state (phase, times, inputs and parameters,
/// the Boolean parameter) and, where gets are allowed, every value a get returns.
#[derive(Debug, PartialEq)]
struct Seen {
    core: Option<SeenCore>,
    gets: Vec<(u8, Vec<u64>)>,
}

use robust::Stats;

/// What an FMU state holds, as the reference sees it.
#[derive(Clone, Debug)]
struct Saved {
    st: St,
    m: RefState,
    xs: Option<Vec<f64>>,
}

struct Harness {
    iface: Iface,
    d: &'static Desc,
    f: Inst,
    other: Inst,
    other_state: usize,
    st: St,
    /// Inputs, parameters, times (and for Co-Simulation everything) as the reference has them.
    m: RefState,
    /// Model Exchange: the continuous states, where the reference knows them.
    xs: Option<Vec<f64>>,
    /// Just initialized: the states must be x0 and v0.
    fresh_states: bool,
    warned: [bool; N_REAL],
    held: Vec<usize>,
    stale: Vec<usize>,
    states: HashMap<usize, Saved>,
    blobs: Vec<(Vec<u8>, Saved)>,
    bogus: [u64; 4],
    /// The accepted calls, for the replay; `None` once one cannot be replayed by value.
    accepted: Option<Vec<Op>>,
    stats: Stats,
    at: String,
    seed: u64,
}

fn bits(x: &[f64]) -> Vec<u64> {
    x.iter().map(|v| v.to_bits()).collect()
}

/// The shadow of a state the FMU holds (from a forged or restored core).
fn shadow_of(core: &ComponentState) -> RefState {
    let mut m = RefState::fresh();
    for vr in 0..N_REAL as u32 {
        m.r[vr as usize] = core.values.real[robust::real_slot(vr)];
    }
    m.clip = core.values.boolean[robust::boolean_slot(vr::CLIP_TO_LIMITS)];
    m.time = core.time;
    m.start = core.start_time;
    m.stop = core.stop_time;
    m
}

impl Harness {
    fn new(iface: Iface, logging_on: bool, seed: u64) -> Harness {
        let f = Inst::new(iface, logging_on);
        let other = Inst::new(iface, false);
        let mut s = null_mut();
        let blob;
        unsafe {
            assert_eq!(other.set_real(&vr::F_TRACTION, 1, &5.0, 1), OK);
            assert_eq!(other.get_state(&mut s), OK);
            let mut n = 0;
            assert_eq!(other.state_size(s, &mut n), OK);
            let mut buf = vec![0u8; n];
            assert_eq!(other.serialize(s, buf.as_mut_ptr(), n), OK);
            blob = buf;
        }
        let mut other_m = RefState::fresh();
        other_m.r[vr::F_TRACTION as usize] = 5.0;
        f.take_logs();
        Harness {
            iface,
            d: iface.desc(),
            f,
            other,
            other_state: s as usize,
            st: St::Instantiated,
            m: RefState::fresh(),
            xs: None,
            fresh_states: false,
            warned: [false; N_REAL],
            held: Vec::new(),
            stale: Vec::new(),
            states: HashMap::new(),
            blobs: vec![(
                blob,
                Saved {
                    st: St::Instantiated,
                    m: other_m,
                    xs: None,
                },
            )],
            bogus: [0; 4],
            accepted: Some(Vec::new()),
            stats: Stats {
                calls: 6,
                ..Stats::default()
            },
            at: String::new(),
            seed,
        }
    }

    fn fail(&self, what: String) -> ! {
        panic!(
            "{:?} (seed {}), at {}: {what}\nreference: state {:?}, {:?}, states {:?}",
            self.iface, self.seed, self.at, self.st, self.m, self.xs
        );
    }

    fn ok(&self, f: F) -> bool {
        allowed(self.iface, f, self.st)
    }

    /// The outputs can be computed (initialization mode needs consistent parameters).
    fn refresh_ok(&self) -> bool {
        self.st != St::Init || params_ok(&self.m.r)
    }

    fn saved(&self) -> Saved {
        Saved {
            st: self.st,
            m: self.m.clone(),
            xs: self.xs.clone(),
        }
    }

    /// Holds the state `p` the FMU returned for the pointer `p0` it was passed, standing for
    /// `saved` now: for NULL a new state (never NULL itself), else the same pointer.
    fn hold(&mut self, p0: usize, p: usize, saved: Saved) {
        if p0 == 0 {
            if p == 0 {
                self.fail("OK and a NULL state".into());
            }
            self.held.push(p);
        } else if p != p0 {
            self.fail("the state pointer changed".into());
        }
        self.states.insert(p, saved);
    }

    fn restore(&mut self, s: Saved) {
        self.st = s.st;
        self.m = s.m;
        self.xs = s.xs;
        self.fresh_states = false;
    }

    /// Everything an importer can see now, with the calls that read it.
    fn seen(&mut self) -> Seen {
        self.stats.calls += 4;
        let core = self.f.snapshot().map(|c| {
            let non_output: Vec<u64> = REALS
                .iter()
                .filter(|v| v.kind != Kind::Output)
                .map(|v| c.values.real[robust::real_slot(v.vr)].to_bits())
                .collect();
            (
                c.phase,
                c.time.to_bits(),
                c.start_time.to_bits(),
                c.stop_time.map(f64::to_bits),
                non_output,
                c.values.boolean[robust::boolean_slot(vr::CLIP_TO_LIMITS)],
            )
        });
        let mut gets = Vec::new();
        if self.ok(F::Get) && self.refresh_ok() {
            let mut vrs: Vec<u32> = (0..N_REAL as u32).collect();
            if let Some(t) = self.d.time_vr {
                vrs.push(t);
            }
            if self.iface == Iface::Fmi3Me {
                vrs.extend(&self.d.z_vrs);
            }
            let mut out = vec![0.0; vrs.len()];
            let got = unsafe {
                self.f
                    .get_real(vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), vrs.len())
            };
            if got != OK {
                self.fail(format!("a get of every Real returned {got}"));
            }
            gets.push((9, bits(&out)));
            let b = self.get_booleans();
            gets.push((8, b.iter().map(|x| *x as u64).collect()));
            self.stats.calls += 2;
            if self.ok(F::GetMe) {
                for which in 0..4u8 {
                    let n = self.d.me_len(which);
                    let mut out = vec![0.0; n];
                    let got = unsafe { self.f.get_me(which, out.as_mut_ptr(), n) };
                    if got != OK {
                        self.fail(format!("ME get {which} returned {got}"));
                    }
                    self.stats.calls += 1;
                    gets.push((which, bits(&out)));
                }
            }
        }
        self.f.take_logs();
        Seen { core, gets }
    }

    fn get_booleans(&self) -> [bool; 2] {
        let vrs = [vr::CLIP_TO_LIMITS, vr::LIMIT_EXCEEDED];
        unsafe {
            if self.iface.fmi3() {
                let mut b = [false; 2];
                let got = f3::fmi3GetBoolean(self.f.p, vrs.as_ptr(), 2, b.as_mut_ptr(), 2);
                if got.0 != OK {
                    self.fail(format!("fmi3GetBoolean returned {got:?}"));
                }
                b
            } else {
                let mut b = [-1; 2];
                let got = f2::fmi2GetBoolean(self.f.p, vrs.as_ptr(), 2, b.as_mut_ptr());
                if got.0 != OK || b.iter().any(|x| !matches!(x, 0 | 1)) {
                    self.fail(format!("fmi2GetBoolean returned {got:?} {b:?}"));
                }
                [b[0] != 0, b[1] != 0]
            }
        }
    }

    /// Counts a call, checks its status and its error message.
    fn check(&mut self, got: i32, want: i32, t0: Instant, null_instance: bool) {
        self.stats.max_call = self.stats.max_call.max(t0.elapsed());
        robust::HEARTBEAT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        self.stats.calls += 1;
        self.stats.by_phase[self.st.index()] += 1;
        match got {
            OK => self.stats.ok += 1,
            WARNING => self.stats.warning += 1,
            ERROR => self.stats.error += 1,
            _ => {}
        }
        if got != want {
            self.fail(format!("returned {got}, the reference says {want}"));
        }
        let recs = self.f.take_logs();
        let errors = recs.iter().filter(|r| r.0 == ERROR).count();
        let want_errors = (got == ERROR && !null_instance) as usize;
        if errors != want_errors || recs.iter().any(|r| r.0 == 4) {
            self.fail(format!("{errors} error records for status {got}: {recs:?}"));
        }
    }

    fn resolve(&self, slot: Slot) -> Option<*mut c_void> {
        robust::slot_pointer(
            slot,
            &self.held,
            &self.stale,
            &self.bogus,
            self.other_state as *mut c_void,
        )
    }

    fn is_ours(&self, p: *mut c_void) -> bool {
        !p.is_null() && self.states.contains_key(&(p as usize))
    }

    /// Runs one op. A call the oracle expects to be refused is checked to change nothing; an
    /// accepted call is recorded for the replay.
    fn run(&mut self, op: &Op) {
        if let Op::Boot {
            start,
            stop,
            values,
            to_cont,
        } = op
        {
            let (vrs, vals): (Vec<u32>, Vec<f64>) = values.iter().copied().unzip();
            let mut ops = vec![];
            if !self.iface.fmi3() {
                ops.push(Op::Setup {
                    start: *start,
                    stop: *stop,
                });
            }
            ops.push(Op::Enter {
                start: *start,
                stop: *stop,
            });
            ops.push(Op::SetReal {
                vrs,
                vals,
                ptrs: Ptrs::Normal,
                count_delta: 0,
            });
            ops.push(Op::Exit);
            if self.iface.me() {
                ops.push(Op::NewDiscreteStates { null: false });
                if *to_cont {
                    ops.push(Op::EnterContinuousTimeMode);
                }
            }
            for o in &ops {
                self.run(o);
            }
            return;
        }
        if matches!(op, Op::Probe) {
            self.probe();
            return;
        }
        if matches!(op, Op::Setup { .. }) && self.iface.fmi3() {
            return;
        }
        self.at = format!("{op:?}");
        let mut want = self.expect(op, false);
        let before = (want == ERROR).then(|| self.seen());
        let t0 = Instant::now();
        let out = self.call(op);
        if want == -1 {
            want = if out.status == OK { OK } else { ERROR };
        }
        self.check(out.status, want, t0, matches!(op, Op::NullInstance(_)));
        if let Some(before) = before {
            let after = self.seen();
            if before != after {
                self.fail(format!(
                    "a refused call changed the instance:\nbefore {before:?}\nafter  {after:?}"
                ));
            }
            self.stats.refusals_checked += 1;
            self.refused_wrote_nothing(op, &out);
            return;
        }
        self.expect(op, true);
        self.effects(op, out);
        if let Some(acc) = &mut self.accepted {
            acc.push(op.clone());
        }
    }

    /// The status the oracle expects for `op` now (-1: OK or Error, the model decides); with
    /// `apply`, updates the reference as the successful call does.
    fn expect(&mut self, op: &Op, apply: bool) -> i32 {
        let iface = self.iface;
        let yes = |b: bool| if b { OK } else { ERROR };
        match op {
            Op::Setup { start, stop } => {
                let ok = self.ok(F::SetupExperiment)
                    && start.is_finite()
                    && stop.is_none_or(|s| s.is_finite() && s >= *start);
                if ok && apply {
                    self.m.start = *start;
                    self.m.time = *start;
                    self.m.stop = *stop;
                }
                yes(ok)
            }
            Op::Enter { start, stop } => {
                let args_ok = !iface.fmi3()
                    || (start.is_finite() && stop.is_none_or(|s| s.is_finite() && s >= *start));
                let ok = self.ok(F::EnterInit) && args_ok;
                if ok && apply {
                    if iface.fmi3() {
                        self.m.start = *start;
                        self.m.stop = *stop;
                    }
                    self.m.time = self.m.start;
                    self.st = St::Init;
                }
                yes(ok)
            }
            Op::Exit => {
                let ok = self.ok(F::ExitInit) && params_ok(&self.m.r);
                if ok && apply {
                    self.st = if iface.me() { St::Event } else { St::Step };
                    self.m.r[vr::V as usize] = self.m.r[vr::V0 as usize];
                    self.m.r[vr::X as usize] = self.m.r[vr::X0 as usize];
                    for k in robust::ENERGY {
                        self.m.r[k] = 0.0;
                    }
                    self.xs = None;
                    self.fresh_states = true;
                }
                yes(ok)
            }
            Op::Terminate => self.transition(F::Terminate, St::Terminated, apply),
            Op::Reset => {
                if !self.ok(F::Reset) {
                    return ERROR;
                }
                if apply {
                    self.st = St::Instantiated;
                    self.m = RefState::fresh();
                    self.xs = None;
                    self.warned = [false; N_REAL];
                }
                OK
            }
            Op::SetReal {
                vrs,
                vals,
                ptrs,
                count_delta,
            } => {
                let (vp, xp, n) = arrays(vrs, vals.as_ptr(), *ptrs);
                let ok = self.ok(F::Set)
                    && (!iface.fmi3() || Self::count(n, *count_delta) == n)
                    && array_ok(n, vp, xp)
                    && vrs.iter().zip(vals).take(n).all(|(vr, x)| {
                        REALS.get(*vr as usize).is_some_and(|var| {
                            settable(var.kind, self.st)
                                && set_refusal(var, robust::Ph::Init, *x).is_none()
                        })
                    });
                let mut want = yes(ok);
                if ok {
                    let mut warned = self.warned;
                    let mut m = self.m.clone();
                    for (vr, x) in vrs.iter().zip(vals).take(n) {
                        let (stored, clip) = clipped(&REALS[*vr as usize], *x);
                        m.r[*vr as usize] = stored;
                        if clip && !std::mem::replace(&mut warned[*vr as usize], true) {
                            want = WARNING;
                        }
                    }
                    if apply {
                        self.warned = warned;
                        self.m = m;
                    }
                }
                want
            }
            Op::GetReal {
                vrs,
                ptrs,
                count_delta,
            } => {
                let (vp, xp, n) = arrays(vrs, null::<f64>(), *ptrs);
                let xp = if matches!(ptrs, Ptrs::NullValue | Ptrs::NullEmpty) {
                    xp
                } else {
                    std::ptr::dangling_mut::<f64>()
                };
                let ok = self.ok(F::Get)
                    && self.refresh_ok()
                    && (!iface.fmi3() || Self::count(n, *count_delta) == n)
                    && array_ok(n, vp, xp)
                    && vrs.iter().take(n).all(|vr| self.real_vr(*vr));
                yes(ok)
            }
            Op::SetBoolean { vrs, vals, ptrs } => {
                let (vp, xp, n) = arrays(vrs, vals.as_ptr(), *ptrs);
                let ok = self.ok(F::Set)
                    && array_ok(n, vp, xp)
                    && vrs
                        .iter()
                        .take(n)
                        .all(|vr| *vr == vr::CLIP_TO_LIMITS && settable(Kind::Tunable, self.st));
                if ok && apply {
                    for b in vals.iter().take(n) {
                        self.m.clip = *b;
                    }
                }
                yes(ok)
            }
            Op::GetBoolean { vrs, ptrs } => {
                let (vp, _, n) = arrays(vrs, null::<f64>(), *ptrs);
                let xp = if matches!(ptrs, Ptrs::NullValue | Ptrs::NullEmpty) {
                    null()
                } else {
                    std::ptr::dangling::<f64>()
                };
                let ok = self.ok(F::Get)
                    && self.refresh_ok()
                    && array_ok(n, vp, xp)
                    && vrs.iter().take(n).all(|vr| is_boolean(*vr));
                yes(ok)
            }
            Op::DoStep { t, h, .. } => {
                let t = self.time_arg(*t);
                let mut next = self.m.clone();
                let ok = self.ok(F::DoStep) && robust::step_refusal(&self.m, t, *h).is_none() && {
                    next.step(t, *h);
                    self.vis(&next).0.iter().all(|x| x.is_finite())
                };
                if ok && apply {
                    self.m = next;
                    self.stats.steps_ok += 1;
                }
                yes(ok)
            }
            Op::SetDebugLogging { unknown, .. } => yes(self.ok(F::SetDebugLogging) && !unknown),
            Op::EnterEventMode => self.transition(F::EnterEventMode, St::Event, apply),
            Op::NewDiscreteStates { null } => {
                yes(self.ok(F::NewDiscreteStates) && (iface.fmi3() || !null))
            }
            Op::EnterContinuousTimeMode => {
                self.transition(F::EnterContinuousTimeMode, St::Cont, apply)
            }
            Op::CompletedIntegratorStep { null } => {
                yes(self.ok(F::CompletedIntegratorStep) && *null == 0)
            }
            Op::SetTime(t) => {
                let ok = self.ok(F::SetTime) && t.is_finite();
                if ok && apply {
                    self.m.time = *t;
                }
                yes(ok)
            }
            Op::SetContinuousStates { vals, null } => {
                let nx = self.d.states.len();
                let ok = self.ok(F::SetContinuousStates)
                    && vals.len() == nx
                    && (nx == 0 || !null)
                    && vals.iter().all(|x| x.is_finite());
                if ok && apply {
                    self.xs = Some(vals.clone());
                    self.fresh_states = false;
                }
                yes(ok)
            }
            Op::GetMe { delta, null, which } => {
                let n = self.d.me_len(*which);
                // The nominals (3) are fixed: no computation, so no consistent parameters
                // needed, and FMI 2.0's table allows them before initialization too.
                let phase_ok = if *which == 3 {
                    self.ok(F::GetMe) || (!iface.fmi3() && self.st == St::Instantiated)
                } else {
                    self.ok(F::GetMe) && self.refresh_ok()
                };
                yes(phase_ok && Self::count(n, *delta) == n && (n == 0 || !null))
            }
            Op::GetNumber { null, .. } => yes(self.ok(F::GetNumber) && !null),
            Op::NullInstance(_) => ERROR,
            // The FMU state functions and the directional derivative: decided in `call`.
            Op::GetState(_)
            | Op::SetState(_)
            | Op::FreeState(_)
            | Op::Serialize { .. }
            | Op::Deserialize { .. }
            | Op::Forge { .. }
            | Op::DirectionalDerivative { .. } => self.expect_state_op(op),
            Op::Boot { .. } | Op::Probe => unreachable!(),
        }
    }

    /// A call `f` whose only effect is to move the instance to `to`: allowed or refused.
    fn transition(&mut self, f: F, to: St, apply: bool) -> i32 {
        if !self.ok(f) {
            return ERROR;
        }
        if apply {
            self.st = to;
        }
        OK
    }

    /// Is `vr` a Float64/Real a get may name now?
    fn real_vr(&self, vr: u32) -> bool {
        (vr as usize) < N_REAL
            || Some(vr) == self.d.time_vr
            // The event indicators: in Model Exchange where fmi3GetEventIndicators may be called,
            // in Co-Simulation wherever a get may (fmusim's recorder reads them after each step).
            || (self.d.z_vrs.contains(&vr)
                && match self.iface {
                    Iface::Fmi3Me => self.ok(F::GetMe),
                    Iface::Fmi3Cs => self.ok(F::Get),
                    Iface::Fmi2Me => false,
                })
    }

    fn time_arg(&self, t: TimeArg) -> f64 {
        let now = self.m.time;
        match t {
            TimeArg::Now => now,
            TimeArg::Near(f) => now + f * tol(now),
            TimeArg::Off(d) => now + d,
            TimeArg::Abs(a) => a,
        }
    }

    /// The expected status of the FMU state functions and the directional derivative.
    fn expect_state_op(&self, op: &Op) -> i32 {
        let allowed = self.ok(F::FmuState);
        let yes = |b: bool| if b && allowed { OK } else { ERROR };
        match op {
            Op::GetState(slot) => match self.resolve(*slot) {
                None => ERROR,
                Some(p) => yes(p.is_null() || self.is_ours(p)),
            },
            Op::SetState(slot) => yes(self.is_ours(self.resolve(*slot).unwrap_or(null_mut()))),
            Op::FreeState(slot) => match self.resolve(*slot) {
                None => yes(true),
                Some(p) => yes(p.is_null() || self.is_ours(p)),
            },
            Op::Serialize { slot, delta } => {
                let p = self.resolve(*slot).unwrap_or(null_mut());
                yes(self.is_ours(p) && *delta >= 0)
            }
            Op::Deserialize { damage, into, .. } => {
                let intact = matches!(damage, Damage::None);
                match self.resolve(*into) {
                    None => ERROR,
                    Some(p) => yes(intact && (p.is_null() || self.is_ours(p))),
                }
            }
            Op::Forge { phase, into } => {
                let ph = {
                    let all = forge_phases();
                    all[*phase % all.len()]
                };
                let runs = if self.iface.me() {
                    matches!(ph, Phase::EventMode | Phase::ContinuousTimeMode)
                } else {
                    ph == Phase::StepComplete
                };
                let possible = runs
                    || matches!(
                        ph,
                        Phase::Instantiated | Phase::InitializationMode | Phase::Terminated
                    );
                let consistent = matches!(ph, Phase::Instantiated | Phase::InitializationMode)
                    || params_ok(&self.m.r);
                match self.resolve(*into) {
                    None => ERROR,
                    Some(p) => yes(possible && consistent && (p.is_null() || self.is_ours(p))),
                }
            }
            Op::DirectionalDerivative {
                unknown,
                known,
                count_delta,
            } => {
                let structurally = self.ok(F::DirectionalDerivative)
                    && self.refresh_ok()
                    && (!self.iface.fmi3()
                        || Self::count(known.len(), *count_delta) == known.len())
                    && unknown.iter().all(|vr| kind_of(*vr) == Some(Kind::Output))
                    && known.iter().all(|vr| {
                        kind_of(*vr) == Some(Kind::Input)
                            || (self.iface.me() && self.d.states.contains(vr))
                    });
                // Past the structural checks the model may still refuse where it is not
                // differentiable: either answer, see `call`.
                if structurally { -1 } else { ERROR }
            }
            _ => unreachable!(),
        }
    }
}

/// The phases a forged state claims: every phase of the glue's serialized format.
fn forge_phases() -> Vec<Phase> {
    (0..=u8::MAX).filter_map(Phase::from_u8).collect()
}

/// What a call gave back besides its status.
#[derive(Default)]
struct Out {
    status: i32,
    /// The FMU state pointer before and after the call.
    p0: usize,
    p: usize,
    reals: Vec<f64>,
    ints: Vec<i32>,
    bools: Vec<bool>,
    bytes: Vec<u8>,
    /// Deserialize, forge: what the state holds.
    saved: Option<Saved>,
    /// Event update, completed integrator step, step: the flags (-1: not written, or NULL).
    flags: Vec<i32>,
    time: f64,
}

const SENTINEL: f64 = -12345.678;

impl Harness {
    /// The number of values an FMI 3 get/set is told: `n` plus `delta`.
    fn count(n: usize, delta: i8) -> usize {
        n.saturating_add_signed(delta as isize)
    }

    /// Makes the call of `op` and collects what it wrote.
    fn call(&mut self, op: &Op) -> Out {
        let f = &self.f;
        let p = f.p;
        let fmi3 = self.iface.fmi3();
        let mut o = Out::default();
        unsafe {
            o.status = match op {
                Op::Setup { start, stop } => {
                    f2::fmi2SetupExperiment(
                        p,
                        0,
                        0.0,
                        *start,
                        stop.is_some() as i32,
                        stop.unwrap_or(0.0),
                    )
                    .0
                }
                Op::Enter { start, stop } if fmi3 => {
                    f3::fmi3EnterInitializationMode(
                        p,
                        false,
                        0.0,
                        *start,
                        stop.is_some(),
                        stop.unwrap_or(0.0),
                    )
                    .0
                }
                Op::Enter { .. } => f2::fmi2EnterInitializationMode(p).0,
                Op::Exit if fmi3 => f3::fmi3ExitInitializationMode(p).0,
                Op::Exit => f2::fmi2ExitInitializationMode(p).0,
                Op::Terminate if fmi3 => f3::fmi3Terminate(p).0,
                Op::Terminate => f2::fmi2Terminate(p).0,
                Op::Reset if fmi3 => f3::fmi3Reset(p).0,
                Op::Reset => f2::fmi2Reset(p).0,
                Op::SetReal {
                    vrs,
                    vals,
                    ptrs,
                    count_delta,
                } => {
                    let (vp, xp, n) = arrays(vrs, vals.as_ptr(), *ptrs);
                    f.set_real(vp, n, xp, Self::count(n, *count_delta))
                }
                Op::GetReal {
                    vrs,
                    ptrs,
                    count_delta,
                } => {
                    o.reals = vec![SENTINEL; vrs.len()];
                    let (vp, xp, n) = arrays(vrs, o.reals.as_mut_ptr(), *ptrs);
                    f.get_real(vp, n, xp, Self::count(n, *count_delta))
                }
                Op::SetBoolean { vrs, vals, ptrs } => {
                    if fmi3 {
                        let (vp, xp, n) = arrays(vrs, vals.as_ptr(), *ptrs);
                        f3::fmi3SetBoolean(p, vp, n, xp, n).0
                    } else {
                        let ints: Vec<i32> = vals.iter().map(|b| *b as i32).collect();
                        let (vp, xp, n) = arrays(vrs, ints.as_ptr(), *ptrs);
                        f2::fmi2SetBoolean(p, vp, n, xp).0
                    }
                }
                Op::GetBoolean { vrs, ptrs } => {
                    if fmi3 {
                        o.bools = vec![true; vrs.len()];
                        let (vp, xp, n) = arrays(vrs, o.bools.as_mut_ptr(), *ptrs);
                        f3::fmi3GetBoolean(p, vp, n, xp, n).0
                    } else {
                        o.ints = vec![-77; vrs.len()];
                        let (vp, xp, n) = arrays(vrs, o.ints.as_mut_ptr(), *ptrs);
                        f2::fmi2GetBoolean(p, vp, n, xp).0
                    }
                }
                Op::DoStep { t, h, null_outs } => {
                    let t = self.time_arg(*t);
                    if fmi3 {
                        let mut b = [true; 3];
                        o.time = f64::NAN;
                        let s = if *null_outs {
                            f3::fmi3DoStep(
                                p,
                                t,
                                *h,
                                false,
                                null_mut(),
                                null_mut(),
                                null_mut(),
                                null_mut(),
                            )
                        } else {
                            let [b0, b1, b2] = &mut b;
                            f3::fmi3DoStep(p, t, *h, false, b0, b1, b2, &mut o.time)
                        };
                        if !*null_outs {
                            o.flags = b.iter().map(|x| *x as i32).collect();
                        }
                        s.0
                    } else {
                        f2::fmi2DoStep(p, t, *h, 0).0
                    }
                }
                Op::SetDebugLogging { on, cat, unknown } => {
                    let names: Vec<*const c_char> = if *unknown {
                        vec![c"logNoSuchCategory".as_ptr()]
                    } else {
                        cat.iter()
                            .map(|k| {
                                [
                                    c"logEvents",
                                    c"logStatusWarning",
                                    c"logStatusError",
                                    c"logStatusFatal",
                                    c"logCalls",
                                ][*k]
                                    .as_ptr()
                            })
                            .collect()
                    };
                    if fmi3 {
                        f3::fmi3SetDebugLogging(p, *on, names.len(), names.as_ptr()).0
                    } else {
                        f2::fmi2SetDebugLogging(p, *on as i32, names.len(), names.as_ptr()).0
                    }
                }
                Op::GetState(slot) => self.with_slot(*slot, &mut o, |s| f.get_state(s)),
                Op::SetState(slot) => f.set_state(self.resolve(*slot).unwrap_or(null_mut())),
                Op::FreeState(slot) => self.with_slot(*slot, &mut o, |s| f.free_state(s)),
                Op::Serialize { slot, delta } => {
                    let s = self.resolve(*slot).unwrap_or(null_mut());
                    o.p0 = s as usize;
                    let size = (robust::serialized_len() as i64 + delta).max(0) as usize;
                    o.bytes = vec![0xAA; size + 16];
                    f.serialize(s, o.bytes.as_mut_ptr(), size)
                }
                Op::Deserialize { blob, damage, into } => {
                    let (orig, saved) = self.blobs[blob % self.blobs.len()].clone();
                    let (bytes, size, null_bytes) = robust::damaged(&orig, damage);
                    let bp = if null_bytes { null() } else { bytes.as_ptr() };
                    o.saved = Some(saved);
                    self.deserialize_into(*into, bp, size, &mut o)
                }
                Op::Forge { phase, into } => {
                    let mut core = self
                        .f
                        .snapshot()
                        .expect("FMU states are allowed in every state");
                    if matches!(core.phase, Phase::Instantiated | Phase::InitializationMode) {
                        // Before initialization ends the state and the outputs hold nothing yet
                        // (whatever a get last computed, or the start values): the forged state
                        // of a later phase gets the initial state, so that it holds the same
                        // wherever the importer's refused calls made the FMU compute.
                        for var in REALS.iter().filter(|v| v.kind == Kind::Output) {
                            let x = match var.vr {
                                vr::V => core.values.real[robust::real_slot(vr::V0)],
                                vr::X => core.values.real[robust::real_slot(vr::X0)],
                                _ => 0.0,
                            };
                            core.values.real[robust::real_slot(var.vr)] = x;
                        }
                        // So do the model's discrete states (the Model Exchange mode, which a
                        // get in initialization mode computes): their start values.
                        core.values.discrete = VehicleBody::DISCRETE_STATES
                            .iter()
                            .map(|d| d.start)
                            .collect();
                    }
                    core.phase = {
                        let all = forge_phases();
                        all[*phase % all.len()]
                    };
                    core.dirty = true;
                    let bytes = st2::serialize(&MODEL_INFO, &core);
                    o.saved = St::of(core.phase).map(|st| Saved {
                        st,
                        m: shadow_of(&core),
                        xs: None,
                    });
                    self.deserialize_into(*into, bytes.as_ptr(), bytes.len(), &mut o)
                }
                Op::DirectionalDerivative {
                    unknown,
                    known,
                    count_delta,
                } => {
                    let seed = vec![1.0; known.len()];
                    o.reals = vec![-1.0; unknown.len()];
                    if fmi3 {
                        f3::fmi3GetDirectionalDerivative(
                            p,
                            unknown.as_ptr(),
                            unknown.len(),
                            known.as_ptr(),
                            known.len(),
                            seed.as_ptr(),
                            Self::count(known.len(), *count_delta),
                            o.reals.as_mut_ptr(),
                            unknown.len(),
                        )
                        .0
                    } else {
                        f2::fmi2GetDirectionalDerivative(
                            p,
                            unknown.as_ptr(),
                            unknown.len(),
                            known.as_ptr(),
                            known.len(),
                            seed.as_ptr(),
                            o.reals.as_mut_ptr(),
                        )
                        .0
                    }
                }
                Op::EnterEventMode if fmi3 => f3::fmi3EnterEventMode(p).0,
                Op::EnterEventMode => f2::fmi2EnterEventMode(p).0,
                Op::NewDiscreteStates { null } => {
                    if fmi3 {
                        let mut b = [true; 5];
                        let mut t = f64::NAN;
                        let s = if *null {
                            f3::fmi3UpdateDiscreteStates(
                                p,
                                null_mut(),
                                null_mut(),
                                null_mut(),
                                null_mut(),
                                null_mut(),
                                null_mut(),
                            )
                        } else {
                            let [b0, b1, b2, b3, b4] = &mut b;
                            f3::fmi3UpdateDiscreteStates(p, b0, b1, b2, b3, b4, &mut t)
                        };
                        if !*null {
                            o.flags = b.iter().map(|x| *x as i32).collect();
                        }
                        s.0
                    } else {
                        let mut info = fmi2EventInfo {
                            newDiscreteStatesNeeded: -1,
                            terminateSimulation: -1,
                            nominalsOfContinuousStatesChanged: -1,
                            valuesOfContinuousStatesChanged: -1,
                            nextEventTimeDefined: -1,
                            nextEventTime: f64::NAN,
                        };
                        let s = f2::fmi2NewDiscreteStates(
                            p,
                            if *null { null_mut() } else { &mut info },
                        );
                        o.flags = vec![
                            info.newDiscreteStatesNeeded,
                            info.terminateSimulation,
                            info.nominalsOfContinuousStatesChanged,
                            info.valuesOfContinuousStatesChanged,
                            info.nextEventTimeDefined,
                        ];
                        s.0
                    }
                }
                Op::EnterContinuousTimeMode if fmi3 => f3::fmi3EnterContinuousTimeMode(p).0,
                Op::EnterContinuousTimeMode => f2::fmi2EnterContinuousTimeMode(p).0,
                Op::CompletedIntegratorStep { null } => {
                    if fmi3 {
                        let (mut a, mut b) = (true, true);
                        let pa: *mut bool = if *null == 1 { null_mut() } else { &mut a };
                        let pb: *mut bool = if *null == 2 { null_mut() } else { &mut b };
                        let s = f3::fmi3CompletedIntegratorStep(p, true, pa, pb);
                        o.flags = vec![a as i32, b as i32];
                        s.0
                    } else {
                        let (mut a, mut b) = (-1, -1);
                        let pa: *mut i32 = if *null == 1 { null_mut() } else { &mut a };
                        let pb: *mut i32 = if *null == 2 { null_mut() } else { &mut b };
                        let s = f2::fmi2CompletedIntegratorStep(p, 1, pa, pb);
                        o.flags = vec![a, b];
                        s.0
                    }
                }
                Op::SetTime(t) if fmi3 => f3::fmi3SetTime(p, *t).0,
                Op::SetTime(t) => f2::fmi2SetTime(p, *t).0,
                Op::SetContinuousStates { vals, null } => {
                    let x = if *null {
                        std::ptr::null()
                    } else {
                        vals.as_ptr()
                    };
                    if fmi3 {
                        f3::fmi3SetContinuousStates(p, x, vals.len()).0
                    } else {
                        f2::fmi2SetContinuousStates(p, x, vals.len()).0
                    }
                }
                Op::GetMe { which, delta, null } => {
                    let right = self.d.me_len(*which);
                    let n = Self::count(right, *delta);
                    o.reals = vec![SENTINEL; n.max(right) + 2];
                    let out = if *null {
                        std::ptr::null_mut()
                    } else {
                        o.reals.as_mut_ptr()
                    };
                    f.get_me(*which, out, n)
                }
                Op::GetNumber { which, null } => {
                    o.ints = vec![-1];
                    let mut n = usize::MAX;
                    let np: *mut usize = if *null { null_mut() } else { &mut n };
                    let s = if *which == 0 {
                        f3::fmi3GetNumberOfContinuousStates(p, np)
                    } else {
                        f3::fmi3GetNumberOfEventIndicators(p, np)
                    };
                    o.ints = vec![n as i32];
                    s.0
                }
                Op::NullInstance(k) => null_instance_call(self.iface, *k),
                Op::Boot { .. } | Op::Probe => unreachable!(),
            };
        }
        o
    }

    /// fmi*DeSerializeFMUstate of `size` bytes at `bp` into the state `into` names.
    unsafe fn deserialize_into(&self, into: Slot, bp: *const u8, size: usize, o: &mut Out) -> i32 {
        self.with_slot(into, o, |s| unsafe { self.f.deserialize(bp, size, s) })
    }

    /// `call` with a pointer to the FMU state `slot` names (NULL for none); the state pointer
    /// before and after the call noted in `o`.
    fn with_slot(
        &self,
        slot: Slot,
        o: &mut Out,
        call: impl FnOnce(*mut *mut c_void) -> i32,
    ) -> i32 {
        match self.resolve(slot) {
            None => call(null_mut()),
            Some(s0) => {
                let mut s = s0;
                let st = call(&mut s);
                (o.p0, o.p) = (s0 as usize, s as usize);
                st
            }
        }
    }

    /// A refused call wrote nothing into the importer's memory.
    fn refused_wrote_nothing(&self, op: &Op, o: &Out) {
        let untouched = match op {
            Op::GetReal { .. } | Op::GetMe { .. } => {
                o.reals.iter().all(|x| x.to_bits() == SENTINEL.to_bits())
            }
            Op::DirectionalDerivative { .. } => o.reals.iter().all(|x| *x == -1.0),
            Op::GetBoolean { .. } => o.ints.iter().all(|x| *x == -77) && o.bools.iter().all(|b| *b),
            Op::GetState(_) | Op::FreeState(_) | Op::Deserialize { .. } | Op::Forge { .. } => {
                o.p == o.p0
            }
            Op::Serialize { .. } => o.bytes.iter().all(|b| *b == 0xAA),
            Op::NewDiscreteStates { .. } => o.flags.iter().all(|f| *f == -1 || *f == 1),
            Op::CompletedIntegratorStep { .. } => o.flags.iter().all(|f| *f == -1 || *f == 1),
            Op::GetNumber { .. } => o.ints == [-1],
            _ => true,
        };
        if !untouched {
            self.fail("a refused call wrote into the importer's memory".into());
        }
    }

    /// After an accepted call: what it returned, and the FMU states it handed out or took.
    fn effects(&mut self, op: &Op, o: Out) {
        let fmi3 = self.iface.fmi3();
        match op {
            Op::GetReal { vrs, ptrs, .. } => {
                let (vis, _) = self.vis(&self.m);
                let n = arrays(vrs, null::<f64>(), *ptrs).2;
                for (vr, x) in vrs.iter().zip(&o.reals).take(n) {
                    let want = match kind_of(*vr) {
                        Some(Kind::Output) if self.iface.me() => continue,
                        Some(_) if self.iface.me() => self.m.r[*vr as usize],
                        Some(_) => vis[*vr as usize],
                        None if Some(*vr) == self.d.time_vr => self.m.time,
                        None => continue,
                    };
                    self.same(*vr, *x, want);
                }
            }
            Op::GetBoolean { vrs, ptrs } => {
                let (_, exceeded) = self.vis(&self.m);
                let n = arrays(vrs, null::<f64>(), *ptrs).2;
                for (k, vr) in vrs.iter().enumerate().take(n) {
                    let got = if fmi3 { o.bools[k] } else { o.ints[k] != 0 };
                    if !fmi3 && !matches!(o.ints[k], 0 | 1) {
                        self.fail(format!("fmi2GetBoolean wrote {}", o.ints[k]));
                    }
                    let want = if *vr == vr::CLIP_TO_LIMITS {
                        self.m.clip
                    } else if self.iface.me() {
                        continue;
                    } else {
                        exceeded
                    };
                    if got != want {
                        self.fail(format!("Boolean {vr} = {got}, the reference says {want}"));
                    }
                }
            }
            Op::DoStep { null_outs, .. }
                if fmi3 && !null_outs && (o.flags != [0, 0, 0] || o.time != self.m.time) =>
            {
                self.fail(format!("fmi3DoStep's outputs {:?} {}", o.flags, o.time));
            }
            Op::GetState(_) => self.hold(o.p0, o.p, self.saved()),
            Op::SetState(slot) => {
                let s = self.resolve(*slot).unwrap() as usize;
                self.restore(self.states[&s].clone());
                self.stats.states_restored += 1;
            }
            Op::FreeState(_) if o.p0 != 0 => {
                if o.p != 0 {
                    self.fail("fmi*FreeFMUstate did not set the state to NULL".into());
                }
                self.states.remove(&o.p0);
                self.held.retain(|h| *h != o.p0);
                self.stale.push(o.p0);
            }
            Op::Serialize { .. } => {
                let len = robust::serialized_len();
                if &o.bytes[..8] != b"FMI2CORE" || o.bytes[len..].iter().any(|b| *b != 0xAA) {
                    self.fail("fmi*SerializeFMUstate wrote something else".into());
                }
                let saved = self.states[&o.p0].clone();
                self.blobs.push((o.bytes[..len].to_vec(), saved));
            }
            Op::Deserialize { .. } | Op::Forge { .. } => {
                let Some(saved) = o.saved else {
                    self.fail("accepted a state in a phase this interface never enters".into());
                };
                self.hold(o.p0, o.p, saved);
            }
            Op::NewDiscreteStates { .. } => {
                self.stats.events += 1;
                // The states are unchanged unless the update says so (or was not told).
                // (flags[3]: valuesOfContinuousStatesChanged in both versions.)
                if o.flags.get(3) != Some(&0) {
                    self.xs = None;
                    self.fresh_states = false;
                }
                if o.flags.get(1).is_some_and(|t| *t != 0) {
                    self.fail("the event update asks to terminate".into());
                }
            }
            // The model has no step events and never asks to stop.
            Op::CompletedIntegratorStep { .. } if o.flags != [0, 0] => {
                self.fail(format!("completedIntegratorStep flags {:?}", o.flags));
            }
            Op::GetMe { which, .. } => {
                let nx = self.d.states.len();
                if *which == 3 && bits(&o.reals[..nx]) != bits(&self.d.nominals) {
                    self.fail(format!("nominals {:?}", &o.reals[..nx]));
                }
                if *which == 0
                    && let Some(xs) = &self.xs
                    && bits(&o.reals[..nx]) != bits(xs)
                {
                    self.fail(format!(
                        "states {:?}, the reference says {xs:?}",
                        &o.reals[..nx]
                    ));
                }
                let n = self.d.me_len(*which);
                if o.reals[n..]
                    .iter()
                    .any(|x| x.to_bits() != SENTINEL.to_bits())
                {
                    self.fail("a ME get wrote past its array".into());
                }
            }
            Op::GetNumber { which, .. } => {
                let want = if *which == 0 {
                    self.d.states.len()
                } else {
                    self.d.n_z
                };
                if o.ints != [want as i32] {
                    self.fail(format!(
                        "fmi3GetNumberOf*: {:?}, the model description {want}",
                        o.ints
                    ));
                }
            }
            _ => {}
        }
        if let Op::GetState(Slot::Stale(_))
        | Op::SetState(Slot::Stale(_))
        | Op::FreeState(Slot::Stale(_))
        | Op::Serialize {
            slot: Slot::Stale(_),
            ..
        }
        | Op::Deserialize {
            into: Slot::Stale(_),
            ..
        }
        | Op::Forge {
            into: Slot::Stale(_),
            ..
        } = op
        {
            // A freed state's address reused by a newer one: not the same pointer in a replay.
            self.accepted = None;
        }
    }

    /// What the reference's gets return in the current state (it reads its phase from `m`).
    fn vis(&self, m: &RefState) -> ([f64; N_REAL], bool) {
        let mut m = m.clone();
        m.phase = match self.st {
            St::Instantiated => robust::Ph::Instantiated,
            St::Init => robust::Ph::Init,
            St::Terminated => robust::Ph::Terminated,
            _ => robust::Ph::StepComplete,
        };
        m.visible()
    }

    fn same(&self, vr: u32, got: f64, want: f64) {
        if got.to_bits() != want.to_bits() && !(got.is_nan() && want.is_nan()) {
            self.fail(format!("vr {vr} = {got:e}, the reference says {want:e}"));
        }
    }

    /// Reads every value and checks it against the reference: the inputs and parameters as set,
    /// (CS) every output against the physics, (FMI 3) the time, (ME) the states and derivatives
    /// as the Real variables they are, the states as set, the nominals, the indicators.
    fn probe(&mut self) {
        self.at = "probe".into();
        if !(self.ok(F::Get) && self.refresh_ok()) {
            return;
        }
        let mut vrs: Vec<u32> = (0..N_REAL as u32).collect();
        vrs.extend(self.d.time_vr);
        let me3 = self.iface == Iface::Fmi3Me;
        if me3 {
            vrs.extend(&self.d.z_vrs);
        }
        let t0 = Instant::now();
        let mut r = vec![0.0; vrs.len()];
        let got = unsafe {
            self.f
                .get_real(vrs.as_ptr(), vrs.len(), r.as_mut_ptr(), vrs.len())
        };
        self.check(got, OK, t0, false);
        let (vis, exceeded) = self.vis(&self.m);
        for vr in 0..N_REAL as u32 {
            let k = REALS[vr as usize].kind;
            if !self.iface.me() {
                self.same(vr, r[vr as usize], vis[vr as usize]);
            } else if k != Kind::Output {
                self.same(vr, r[vr as usize], self.m.r[vr as usize]);
            }
        }
        if let Some(t) = self.d.time_vr {
            self.same(t, r[N_REAL], self.m.time);
        }
        let b = self.get_booleans();
        self.stats.calls += 1;
        if b[0] != self.m.clip || (!self.iface.me() && b[1] != exceeded) {
            self.fail(format!(
                "Booleans {b:?}, the reference {} {exceeded}",
                self.m.clip
            ));
        }
        if !self.ok(F::GetMe) {
            return;
        }
        let real = |vr: u32| -> f64 {
            let k = vrs.iter().position(|v| *v == vr).expect("a Real");
            r[k]
        };
        let mut me = Vec::new();
        for which in 0..4u8 {
            let n = self.d.me_len(which);
            let mut out = vec![0.0; n];
            let t0 = Instant::now();
            let got = unsafe { self.f.get_me(which, out.as_mut_ptr(), n) };
            self.check(got, OK, t0, false);
            me.push(out);
        }
        for (k, (s, d)) in self.d.states.iter().zip(&self.d.derivatives).enumerate() {
            self.same(*s, me[0][k], real(*s));
            self.same(*d, me[1][k], real(*d));
        }
        if me3 {
            for (k, z) in self.d.z_vrs.iter().enumerate() {
                self.same(*z, real(*z), me[2][k]);
            }
        }
        if bits(&me[3]) != bits(&self.d.nominals) {
            self.fail(format!("nominals {:?}", me[3]));
        }
        if self.fresh_states {
            for (s, start) in [(vr::V, vr::V0), (vr::X, vr::X0)] {
                if let Some(k) = self.d.states.iter().position(|x| *x == s) {
                    self.same(s, me[0][k], self.m.r[start as usize]);
                }
            }
        }
        match &self.xs {
            Some(xs) if bits(xs) != bits(&me[0]) => {
                self.fail(format!("states {:?}, the reference says {xs:?}", me[0]))
            }
            None if self.st != St::Init => self.xs = Some(me[0].clone()),
            _ => {}
        }
    }

    /// After the sequence: the accepted calls replayed on a fresh instance leave it as this one;
    /// fmi*Reset and a standard run give a fresh instance's results.
    fn finish(mut self, logging_on: bool) -> Stats {
        self.probe();
        if let Some(ops) = self.accepted.take() {
            let here = self.seen();
            let mut replay = Harness::new(self.iface, logging_on, self.seed);
            replay.accepted = None;
            for op in &ops {
                replay.run(op);
            }
            let there = replay.seen();
            if here != there {
                self.fail(format!(
                    "the accepted calls alone ({}) give another instance:\nhere  {here:?}\nthere {there:?}",
                    ops.len()
                ));
            }
            self.stats.calls += replay.stats.calls;
            self.stats.replayed += 1;
            replay.free();
        }
        self.at = "fmi*Reset, then a standard run".into();
        self.run(&Op::Reset);
        let got = standard_run(&self.f);
        let fresh = Inst::new(self.iface, false);
        let want = standard_run(&fresh);
        fresh.free();
        if got != want {
            self.fail(format!("after a reset {got:?}, a fresh instance {want:?}"));
        }
        self.stats.calls += 2 * STANDARD_RUN_CALLS;
        self.stats.sequences += 1;
        let stats = self.stats.clone();
        self.free();
        stats
    }

    fn free(self) {
        self.f.free();
        self.other.free();
    }
}

/// Function `k` of the interface with a NULL instance.
unsafe fn null_instance_call(iface: Iface, k: usize) -> i32 {
    let n = null_mut();
    let mut x = [0.0f64; 4];
    let xp = x.as_mut_ptr();
    let vr = [0u32];
    let mut s = null_mut();
    unsafe {
        if iface.fmi3() {
            let (mut a, mut b) = (false, false);
            let mut size = 0usize;
            match k % 16 {
                0 => f3::fmi3EnterInitializationMode(n, false, 0.0, 0.0, false, 0.0),
                1 => f3::fmi3ExitInitializationMode(n),
                2 => f3::fmi3EnterEventMode(n),
                3 => f3::fmi3UpdateDiscreteStates(n, &mut a, &mut b, &mut a, &mut b, &mut a, xp),
                4 => f3::fmi3EnterContinuousTimeMode(n),
                5 => f3::fmi3CompletedIntegratorStep(n, true, &mut a, &mut b),
                6 => f3::fmi3SetTime(n, 1.0),
                7 => f3::fmi3SetContinuousStates(n, xp, 2),
                8 => f3::fmi3GetContinuousStateDerivatives(n, xp, 2),
                9 => f3::fmi3GetEventIndicators(n, xp, 1),
                10 => f3::fmi3GetNumberOfContinuousStates(n, &mut size),
                11 => f3::fmi3GetFloat64(n, vr.as_ptr(), 1, xp, 1),
                12 => f3::fmi3SetFloat64(n, vr.as_ptr(), 1, xp, 1),
                13 => f3::fmi3DoStep(n, 0.0, 0.1, false, &mut a, &mut b, &mut a, xp),
                14 => f3::fmi3GetFMUState(n, &mut s),
                _ => f3::fmi3Reset(n),
            }
            .0
        } else {
            let (mut a, mut b) = (0, 0);
            let mut info = fmi2EventInfo::default();
            match k % 14 {
                0 => f2::fmi2EnterEventMode(n),
                1 => f2::fmi2NewDiscreteStates(n, &mut info),
                2 => f2::fmi2EnterContinuousTimeMode(n),
                3 => f2::fmi2CompletedIntegratorStep(n, 1, &mut a, &mut b),
                4 => f2::fmi2SetTime(n, 1.0),
                5 => f2::fmi2SetContinuousStates(n, xp, 2),
                6 => f2::fmi2GetDerivatives(n, xp, 2),
                7 => f2::fmi2GetEventIndicators(n, xp, 1),
                8 => f2::fmi2GetContinuousStates(n, xp, 2),
                9 => f2::fmi2GetNominalsOfContinuousStates(n, xp, 2),
                10 => f2::fmi2GetReal(n, vr.as_ptr(), 1, xp),
                11 => f2::fmi2SetupExperiment(n, 0, 0.0, 0.0, 0, 0.0),
                12 => f2::fmi2GetFMUstate(n, &mut s),
                _ => f2::fmi2Terminate(n),
            }
            .0
        }
    }
}

/// The calls of [`standard_run`] (about: for the count of calls only).
const STANDARD_RUN_CALLS: u64 = 130;

/// A standard simulation on an instantiated instance: traction up a slope from 3 m/s, a brake
/// pulse; Co-Simulation 20 steps of 0.1 s, Model Exchange 20 explicit Euler steps of the host
/// with an event at the brake pulse. The bit patterns of the final values.
fn standard_run(f: &Inst) -> Vec<u64> {
    let p = f.p;
    let fmi3 = f.iface.fmi3();
    let d = f.iface.desc();
    let set = |vrs: &[u32], x: &[f64]| unsafe {
        assert_eq!(f.set_real(vrs.as_ptr(), vrs.len(), x.as_ptr(), x.len()), OK)
    };
    unsafe {
        if fmi3 {
            assert_eq!(
                f3::fmi3EnterInitializationMode(p, false, 0.0, 0.0, true, 10.0).0,
                OK
            );
        } else {
            assert_eq!(f2::fmi2SetupExperiment(p, 0, 0.0, 0.0, 1, 10.0).0, OK);
            assert_eq!(f2::fmi2EnterInitializationMode(p).0, OK);
        }
        set(&[vr::F_TRACTION, vr::THETA, vr::V0], &[1500.0, 0.02, 3.0]);
        if fmi3 {
            assert_eq!(f3::fmi3ExitInitializationMode(p).0, OK);
        } else {
            assert_eq!(f2::fmi2ExitInitializationMode(p).0, OK);
        }
        let mut out = Vec::new();
        if f.iface.me() {
            let event_iteration = || {
                for _ in 0..10 {
                    let mut again = false;
                    if fmi3 {
                        let mut b = [false; 5];
                        let mut t = 0.0;
                        let [b0, b1, b2, b3, b4] = &mut b;
                        assert_eq!(
                            f3::fmi3UpdateDiscreteStates(p, b0, b1, b2, b3, b4, &mut t).0,
                            OK
                        );
                        again = b[0];
                    } else {
                        let mut info = fmi2EventInfo::default();
                        assert_eq!(f2::fmi2NewDiscreteStates(p, &mut info).0, OK);
                        again |= info.newDiscreteStatesNeeded != 0;
                    }
                    if !again {
                        return;
                    }
                }
                panic!("the event iteration does not settle");
            };
            let mode = |event: bool| {
                let s = match (fmi3, event) {
                    (true, true) => f3::fmi3EnterEventMode(p).0,
                    (true, false) => f3::fmi3EnterContinuousTimeMode(p).0,
                    (false, true) => f2::fmi2EnterEventMode(p).0,
                    (false, false) => f2::fmi2EnterContinuousTimeMode(p).0,
                };
                assert_eq!(s, OK);
            };
            event_iteration();
            mode(false);
            let nx = d.states.len();
            let mut x = vec![0.0; nx];
            let mut dx = vec![0.0; nx];
            assert_eq!(f.get_me(0, x.as_mut_ptr(), nx), OK);
            for k in 0..20 {
                if k == 12 {
                    mode(true);
                    set(&[vr::F_TRACTION, vr::F_BRAKE], &[0.0, 6000.0]);
                    event_iteration();
                    mode(false);
                    assert_eq!(f.get_me(0, x.as_mut_ptr(), nx), OK);
                }
                let t = (k + 1) as f64 * 0.1;
                assert_eq!(f.get_me(1, dx.as_mut_ptr(), nx), OK);
                for (xi, di) in x.iter_mut().zip(&dx) {
                    *xi += 0.1 * di;
                }
                let (mut a, mut b) = (0, 0);
                let (mut a3, mut b3) = (false, false);
                if fmi3 {
                    assert_eq!(f3::fmi3SetTime(p, t).0, OK);
                    assert_eq!(f3::fmi3SetContinuousStates(p, x.as_ptr(), nx).0, OK);
                    assert_eq!(
                        f3::fmi3CompletedIntegratorStep(p, true, &mut a3, &mut b3).0,
                        OK
                    );
                } else {
                    assert_eq!(f2::fmi2SetTime(p, t).0, OK);
                    assert_eq!(f2::fmi2SetContinuousStates(p, x.as_ptr(), nx).0, OK);
                    assert_eq!(f2::fmi2CompletedIntegratorStep(p, 1, &mut a, &mut b).0, OK);
                }
                let mut z = vec![0.0; d.n_z];
                assert_eq!(f.get_me(2, z.as_mut_ptr(), d.n_z), OK);
                out.extend(bits(&z));
            }
            out.extend(bits(&x));
        } else {
            let mut t = 0.0;
            for k in 0..20 {
                if k == 12 {
                    set(&[vr::F_TRACTION, vr::F_BRAKE], &[0.0, 6000.0]);
                }
                let (mut a, mut b, mut c, mut l) = (false, false, false, 0.0);
                assert_eq!(
                    f3::fmi3DoStep(p, t, 0.1, true, &mut a, &mut b, &mut c, &mut l).0,
                    OK
                );
                t += 0.1;
            }
        }
        let vrs: Vec<u32> = (0..N_REAL as u32).collect();
        let mut r = vec![0.0; N_REAL];
        assert_eq!(f.get_real(vrs.as_ptr(), N_REAL, r.as_mut_ptr(), N_REAL), OK);
        out.extend(bits(&r));
        f.take_logs();
        out
    }
}

/// Runs one random sequence end to end and returns its figures.
fn run_sequence(iface: Iface, logging_on: bool, ops: &[Op], seed: u64) -> Stats {
    let mut h = Harness::new(iface, logging_on, seed);
    for op in ops {
        if matches!(op, Op::GetNumber { .. }) && !iface.fmi3() {
            continue;
        }
        h.run(op);
    }
    h.finish(logging_on)
}

/// `cases` sequences of up to `max_len` calls for `iface` from the seed `seed() + offset`, with
/// what they did printed, and the checks that they reached every state the interface has.
fn random_sequences(iface: Iface, offset: u64) {
    robust::start_watchdog(Duration::from_secs(60));
    // The long run: 2,000 sequences of up to 300 calls per shard; the default 300 of up to 100.
    let (cases, max_len) = if robust::long() {
        (2_000, 300)
    } else {
        (300, 100)
    };
    let seed = seed().wrapping_add(offset);
    let strategy = any_sequence(iface, max_len);
    let (s, took, result) = robust::run_sequences(cases, seed, &strategy, |(logging_on, ops)| {
        run_sequence(iface, logging_on, &ops, seed)
    });
    let names = [
        "instantiated",
        "initialization",
        "step",
        "event",
        "continuous-time",
        "terminated",
    ];
    println!(
        "{iface:?} random sequences (seed {seed}): {} sequences, {} FMI calls in all, {} of them \
         checked against the oracle ({} OK, {} Warning, {} Error), {} refusals checked to change \
         nothing, {} replays equal, {} steps, {} event updates, {} FMU states restored, in \
         {:.2?}; longest call {:?}",
        s.sequences,
        s.calls,
        s.ok + s.warning + s.error,
        s.ok,
        s.warning,
        s.error,
        s.refusals_checked,
        s.replayed,
        s.steps_ok,
        s.events,
        s.states_restored,
        took,
        s.max_call
    );
    println!(
        "  calls by state: {}",
        robust::counts_line(&names, &s.by_phase)
    );
    robust::panic_on_failure(
        result,
        &format!("{SUITE}/{iface:?}/shard_{}", offset % 100),
        seed,
        |(logging_on, ops)| (iface, *logging_on, ops.clone()),
        &format!(
            "{iface:?}, seed {seed} (VB_FUZZ_SEED={})",
            seed.wrapping_sub(offset)
        ),
    );
    for (k, n) in names.iter().enumerate() {
        let entered = match k {
            2 => !iface.me(),
            3 | 4 => iface.me(),
            _ => true,
        };
        if entered {
            assert!(s.by_phase[k] > 0, "{iface:?}: no call in state {n}");
        } else {
            assert_eq!(s.by_phase[k], 0, "{iface:?}: a call in state {n}");
        }
    }
    assert!(
        s.replayed > s.sequences / 2,
        "{} of {} replayed",
        s.replayed,
        s.sequences
    );
    assert!(s.states_restored > 10 && s.refusals_checked > 100);
    if iface.me() {
        assert!(s.events > 10);
    } else {
        assert!(s.steps_ok > 100);
    }
}

/// The name of this suite's saved cases (`tests/data/sequences/<SUITE>-*.ron`).
const SUITE: &str = "robustness_interfaces";

/// The saved call lists (`tests/data/sequences/robustness_interfaces-*.ron`, or the one file
/// `VB_REPLAY` names) replayed and checked as a random sequence is: the regression cases of
/// sequences that once failed.
#[test]
fn replay_saved_sequences() {
    let cases = robust::saved_cases::<(Iface, bool, Vec<Op>)>(SUITE);
    for (file, saved) in &cases {
        let (iface, logging_on, ops) = &saved.case;
        println!(
            "{}: {iface:?}, {} calls (from seed {})",
            file.display(),
            ops.len(),
            saved.seed
        );
        run_sequence(*iface, *logging_on, ops, saved.seed);
    }
    if std::env::var_os("VB_REPLAY").is_none() {
        assert!(!cases.is_empty(), "no saved case in tests/data/sequences");
    }
}

/// The tests of one interface: two shards of their own seeds, which the harness runs on two
/// threads.
macro_rules! shards {
    ($iface:expr, $offset:expr, $shard0:ident, $shard1:ident) => {
        #[test]
        fn $shard0() {
            random_sequences($iface, $offset);
        }

        #[test]
        fn $shard1() {
            random_sequences($iface, $offset + 1);
        }
    };
}

shards!(
    Iface::Fmi2Me,
    100,
    fmi2_model_exchange_random_sequences_shard_0,
    fmi2_model_exchange_random_sequences_shard_1
);
shards!(
    Iface::Fmi3Cs,
    200,
    fmi3_co_simulation_random_sequences_shard_0,
    fmi3_co_simulation_random_sequences_shard_1
);
shards!(
    Iface::Fmi3Me,
    300,
    fmi3_model_exchange_random_sequences_shard_0,
    fmi3_model_exchange_random_sequences_shard_1
);

/// The model descriptions are read, not assumed: both versions agree on the states, the
/// derivatives and the event indicators.
#[test]
fn both_model_descriptions_declare_the_same_model_exchange_interface() {
    let (a, b) = (desc2(), desc3());
    assert!(!a.states.is_empty() && a.n_z > 0, "{a:?}");
    assert_eq!(
        (&a.states, &a.derivatives, a.n_z),
        (&b.states, &b.derivatives, b.n_z)
    );
    assert_eq!(bits(&a.nominals), bits(&b.nominals));
    assert!(b.time_vr.is_some() && b.z_vrs.len() == b.n_z);
}

/// A Model Exchange instance of the FMI 2 interface without a logger, in initialization mode.
fn me_initializing() -> fmi2Component {
    let guid = std::ffi::CString::new(MODEL_INFO.guid).unwrap();
    let cb = fmi2CallbackFunctions::default();
    let ok = fmi2Status::fmi2OK;
    unsafe {
        let c = f2::fmi2Instantiate(
            c"regression".as_ptr(),
            fmi2Type::fmi2ModelExchange as i32,
            guid.as_ptr(),
            null(),
            &cb,
            0,
            0,
        );
        assert!(!c.is_null());
        assert_eq!(f2::fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), ok);
        assert_eq!(f2::fmi2EnterInitializationMode(c), ok);
        c
    }
}

/// The bits of the FMI 2 ME getter `which` ([`Inst::get_me`]'s numbering), of the length the
/// model description says.
fn me_values(c: fmi2Component, which: u8) -> Vec<u64> {
    let n = desc2().me_len(which);
    let mut out = vec![f64::NAN; n];
    let got = unsafe {
        match which {
            0 => f2::fmi2GetContinuousStates(c, out.as_mut_ptr(), n),
            1 => f2::fmi2GetDerivatives(c, out.as_mut_ptr(), n),
            _ => f2::fmi2GetEventIndicators(c, out.as_mut_ptr(), n),
        }
    };
    assert_eq!(got, fmi2Status::fmi2OK);
    bits(&out)
}

/// Found by the random sequences: an FMU state saved in initialization mode after a get (the
/// outputs up to date) and restored after a run that left the car moving gave event indicators
/// of the old run's mode (the mode is not in the FMU state; the glue restored the outputs as
/// saved, computed in the mode of that time). Now they are those the state had when saved.
#[test]
fn a_state_restored_in_initialization_mode_has_its_own_event_indicators() {
    let ok = fmi2Status::fmi2OK;
    let c = me_initializing();
    unsafe {
        // At rest on the level: held.
        let held = me_values(c, 2);
        let mut s = null_mut();
        assert_eq!(f2::fmi2GetFMUstate(c, &mut s), ok);
        // Downhill steep enough to roll off: initialized moving.
        assert_eq!(f2::fmi2SetReal(c, &vr::THETA, 1, &-0.0165), ok);
        assert_eq!(f2::fmi2ExitInitializationMode(c), ok);
        assert_ne!(me_values(c, 2), held, "the slope makes the car roll");
        assert_eq!(f2::fmi2SetFMUstate(c, s), ok);
        assert_eq!(
            me_values(c, 2),
            held,
            "the indicators of the state restored"
        );
        f2::fmi2FreeInstance(c);
    }
}

/// Found by the random sequences: an FMU state saved with up-to-date outputs (held at rest,
/// then the host moved the speed off 0 without an event) came back with derivatives that did
/// not belong to the mode the instance was restored in, until an input changed. Restoring now
/// computes the outputs again, and the mode is part of the FMU state: the derivatives right
/// after fmi2SetFMUstate are those after any change that recomputes them, and those of the held
/// mode that was saved (the event that would let the car go has not happened).
#[test]
fn a_restored_state_computes_its_derivatives_in_the_mode_restored() {
    let d = desc2();
    let nx = d.states.len();
    let ok = fmi2Status::fmi2OK;
    let c = me_initializing();
    unsafe {
        assert_eq!(f2::fmi2ExitInitializationMode(c), ok);
        let mut info = fmi2EventInfo::default();
        assert_eq!(f2::fmi2NewDiscreteStates(c, &mut info), ok);
        assert_eq!(f2::fmi2EnterContinuousTimeMode(c), ok);
        // Held at rest; the host sets a speed of 10 m/s (no event yet).
        let mut x: Vec<f64> = me_values(c, 0).into_iter().map(f64::from_bits).collect();
        let k = d
            .states
            .iter()
            .position(|s| *s == vr::V)
            .expect("v is a state");
        x[k] = 10.0;
        assert_eq!(f2::fmi2SetContinuousStates(c, x.as_ptr(), nx), ok);
        let held = me_values(c, 1);
        let mut s = null_mut();
        assert_eq!(f2::fmi2GetFMUstate(c, &mut s), ok);
        assert_eq!(f2::fmi2SetFMUstate(c, s), ok);
        let restored = me_values(c, 1);
        assert_eq!(f2::fmi2SetTime(c, 0.0), ok);
        assert_eq!(
            me_values(c, 1),
            restored,
            "derivatives after restoring, then after a refresh"
        );
        assert_eq!(restored, held, "restored held, the mode saved");
        f2::fmi2FreeInstance(c);
    }
}
