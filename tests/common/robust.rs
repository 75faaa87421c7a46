//! Shared harness of the robustness tests: a hostile importer that calls the FMU's
//! `extern "C"` functions in-process, an independent reference model of the FMI 2.0
//! Co-Simulation state machine and of the FMU's documented behaviour, random call sequences
//! (proptest strategies), and an executor that checks every returned status, every value and
//! every log message against the reference.
//!
//! The reference is written from the standard (section 4.2.4, the allowed-state table), the
//! README ("C API behaviour") and the model description, not from the glue: its masks and set
//! rules are spelled out here again on purpose. The variables (value references, kinds, min,
//! max, start values) are the XML's, read with the schema's parser ([`REALS`]) and named through
//! the generated `vr` constants; the outputs that are not states are the binding's `outputs` of
//! the reference's own state and applied inputs.
#![allow(dead_code)]

use fmi2_sys::*;
use proptest::prelude::*;
use serde::{Deserialize, Serialize, de::DeserializeOwned};
use std::cell::RefCell;
use std::collections::HashMap;
use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};
use vehicle_body::fmi2_exports as fmu;
use vehicle_physics::{self as model, Inputs, Params, State};

pub const GUID: &str = "{8c4e810f-3df3-4a00-8276-176fa3c9f001}";
/// The log categories of the model description.
pub const CATEGORIES: [&str; 5] = [
    "logEvents",
    "logStatusWarning",
    "logStatusError",
    "logStatusFatal",
    "logCalls",
];
const CAT_EVENTS: usize = 0;
const CAT_WARNING: usize = 1;
const CAT_CALLS: usize = 4;
#[allow(non_upper_case_globals)]
pub const fmi2OK: fmi2Status = fmi2Status::fmi2OK;
#[allow(non_upper_case_globals)]
pub const fmi2Warning: fmi2Status = fmi2Status::fmi2Warning;
#[allow(non_upper_case_globals)]
pub const fmi2Discard: fmi2Status = fmi2Status::fmi2Discard;
#[allow(non_upper_case_globals)]
pub const fmi2Error: fmi2Status = fmi2Status::fmi2Error;
/// The glue's bound on array lengths (README: huge `nvr` is refused).
pub const MAX_NVR: usize = fmi2_export::glue::MAX_NVR;

/// Why the glue refused the last refused call on `f`: the typed reason, so that tests match
/// variants rather than message text.
pub fn last_error(f: &Fmu) -> Option<&fmi2_export::Error> {
    // SAFETY: `f.c` is a live VehicleBody instance of this process's glue, and no call on it is
    // running while `f` is borrowed.
    let inst = unsafe { &*(f.c as *const fmi2_export::glue::Component<vehicle_body::VehicleBody>) };
    inst.last_error()
}

// ------------------------------------------------------------------------------------------
// Logger
// ------------------------------------------------------------------------------------------

/// One call of the logger callback.
#[derive(Clone, Debug)]
pub struct Rec {
    pub name: String,
    pub status: c_int,
    pub category: String,
    pub message: String,
}

/// What `componentEnvironment` points to: the records of one instance.
#[derive(Default)]
pub struct Sink {
    pub recs: RefCell<Vec<Rec>>,
}

/// A string the FMU passed (`<NULL>` for NULL).
pub fn lossy(p: *const c_char) -> String {
    if p.is_null() {
        "<NULL>".into()
    } else {
        // SAFETY: the FMU passes NUL-terminated strings (and we check it does, by reading them).
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }
}

/// The logger, with the fixed arguments only. `status` is an `fmi2Status`, a transparent `c_int`,
/// so that a bad value from the FMU is recorded (as its raw number) rather than being UB here.
unsafe extern "C" fn capture(
    env: *mut c_void,
    name: *const c_char,
    status: fmi2Status,
    category: *const c_char,
    message: *const c_char,
) {
    if env.is_null() {
        return;
    }
    // SAFETY: env is the Sink the test passed in the callbacks; it outlives the instance.
    let sink = unsafe { &*(env as *const Sink) };
    if let Ok(mut recs) = sink.recs.try_borrow_mut() {
        recs.push(Rec {
            name: lossy(name),
            status: status.0,
            category: lossy(category),
            message: lossy(message),
        });
    }
}

/// The capturing logger as the standard's variadic type. Stable Rust cannot define a C-variadic
/// function; on x86-64 SysV (and AArch64 Linux) a variadic call passes the fixed arguments
/// exactly as a non-variadic call does (plus `%al`, which a non-variadic callee ignores), and the
/// FMU passes no variadic arguments. Not for Miri, which rightly calls this a signature mismatch.
pub fn capturing_logger() -> fmi2CallbackLogger {
    fmi2_sys::variadic_logger(capture)
}

/// Is `msg` a printf format without conversions and without `#...#` references, i.e. is every
/// `%` and every `#` doubled (FMI 2.0, section 2.1.5)?
pub fn escaped_ok(msg: &str) -> bool {
    let b = msg.as_bytes();
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' || b[i] == b'#' {
            if i + 1 < b.len() && b[i + 1] == b[i] {
                i += 2;
                continue;
            }
            return false;
        }
        i += 1;
    }
    true
}

/// `s` as the FMU writes it into a message: `%` -> `%%`, `#` -> `##`.
pub fn escape(s: &str) -> String {
    s.replace('%', "%%").replace('#', "##")
}

// ------------------------------------------------------------------------------------------
// Instances
// ------------------------------------------------------------------------------------------

/// An instance, its callbacks and its log sink (boxed: the FMU keeps the env pointer).
pub struct Fmu {
    pub c: fmi2Component,
    pub name: String,
    pub sink: Box<Sink>,
    pub cb: Box<fmi2CallbackFunctions>,
}

pub fn callbacks(logger: fmi2CallbackLogger, env: *mut c_void) -> Box<fmi2CallbackFunctions> {
    Box::new(fmi2CallbackFunctions {
        logger,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: env,
    })
}

/// `fmi2Instantiate` with raw arguments and a capturing logger; returns the component (maybe
/// NULL) and the sink with what was logged.
pub fn instantiate_raw(
    name: Option<&CStr>,
    fmu_type: c_int,
    guid: Option<&CStr>,
    logging_on: bool,
) -> (fmi2Component, Box<Sink>, Box<fmi2CallbackFunctions>) {
    let sink = Box::new(Sink::default());
    let cb = callbacks(capturing_logger(), &*sink as *const Sink as *mut c_void);
    let c = unsafe {
        fmu::fmi2Instantiate(
            name.map_or(std::ptr::null(), |n| n.as_ptr()),
            fmu_type,
            guid.map_or(std::ptr::null(), |g| g.as_ptr()),
            c"file:///nonexistent".as_ptr(),
            &*cb,
            fmi2False,
            logging_on as fmi2Boolean,
        )
    };
    (c, sink, cb)
}

impl Fmu {
    /// A good Co-Simulation instance with the capturing logger.
    pub fn new(name: &str, logging_on: bool) -> Fmu {
        let cname = CString::new(name).unwrap();
        let guid = CString::new(GUID).unwrap();
        let (c, sink, cb) = instantiate_raw(Some(&cname), 1, Some(&guid), logging_on);
        assert!(!c.is_null(), "fmi2Instantiate refused a good instantiation");
        Fmu {
            c,
            name: name.into(),
            sink,
            cb,
        }
    }

    pub fn take_logs(&self) -> Vec<Rec> {
        std::mem::take(&mut *self.sink.recs.borrow_mut())
    }

    pub fn free(self) {
        unsafe { fmu::fmi2FreeInstance(self.c) };
    }
}

// ------------------------------------------------------------------------------------------
// The reference model
// ------------------------------------------------------------------------------------------

/// The Co-Simulation states, with the bit values the serialized format uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Ph {
    Instantiated = 1,
    Init = 2,
    StepComplete = 4,
    InProgress = 8,
    StepFailed = 16,
    StepCanceled = 32,
    Terminated = 64,
    Error = 128,
}

impl Ph {
    pub fn from_bits(b: u8) -> Option<Ph> {
        use Ph::*;
        [
            Instantiated,
            Init,
            StepComplete,
            InProgress,
            StepFailed,
            StepCanceled,
            Terminated,
            Error,
        ]
        .into_iter()
        .find(|p| *p as u8 == b)
    }
    pub fn index(self) -> usize {
        (self as u8).trailing_zeros() as usize
    }
}

/// Allowed states per function: the table of FMI 2.0, section 4.2.4 (Co-Simulation), from the
/// tests' one oracle, `fmi2_sys::state_table`, whose state bits are [`Ph`]'s.
pub mod mask {
    use fmi2_sys::state_table::allowed;
    pub const ANY: u8 = fmi2_sys::state_table::ANY;
    pub const SET_DEBUG_LOGGING: u8 = allowed("fmi2SetDebugLogging");
    pub const SETUP_EXPERIMENT: u8 = allowed("fmi2SetupExperiment");
    pub const ENTER_INIT: u8 = allowed("fmi2EnterInitializationMode");
    pub const EXIT_INIT: u8 = allowed("fmi2ExitInitializationMode");
    pub const TERMINATE: u8 = allowed("fmi2Terminate");
    pub const RESET: u8 = allowed("fmi2Reset");
    pub const GET: u8 = allowed("fmi2GetReal");
    pub const SET: u8 = allowed("fmi2SetReal");
    pub const FMU_STATE: u8 = allowed("fmi2GetFMUstate");
    pub const DIRECTIONAL_DERIVATIVE: u8 = allowed("fmi2GetDirectionalDerivative");
    pub const SET_REAL_INPUT_DERIVATIVES: u8 = allowed("fmi2SetRealInputDerivatives");
    pub const GET_REAL_OUTPUT_DERIVATIVES: u8 = allowed("fmi2GetRealOutputDerivatives");
    pub const DO_STEP: u8 = allowed("fmi2DoStep");
    pub const CANCEL_STEP: u8 = allowed("fmi2CancelStep");
    pub const GET_STATUS: u8 = allowed("fmi2GetStatus");

    // Ph's bits are the table's.
    const _: () = {
        use super::Ph;
        use fmi2_sys::state_table as t;
        assert!(
            Ph::Instantiated as u8 == t::INSTANTIATED && Ph::Init as u8 == t::INITIALIZATION_MODE
        );
        assert!(
            Ph::StepComplete as u8 == t::STEP_COMPLETE
                && Ph::InProgress as u8 == t::STEP_IN_PROGRESS
        );
        assert!(
            Ph::StepFailed as u8 == t::STEP_FAILED && Ph::StepCanceled as u8 == t::STEP_CANCELED
        );
        assert!(Ph::Terminated as u8 == t::TERMINATED && Ph::Error as u8 == t::ERROR);
    };
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Input,
    Fixed,
    Tunable,
    Output,
}

/// A Real variable of the model description.
#[derive(Clone, Copy, Debug)]
pub struct RVar {
    pub vr: u32,
    pub name: &'static str,
    pub kind: Kind,
    pub min: f64,
    pub max: f64,
    /// The start value (NaN for the calculated outputs, which have none).
    pub start: f64,
}

const HALF_PI: f64 = std::f64::consts::FRAC_PI_2;

/// Number of Real variables (value references 0..N_REAL), from the model description.
pub const N_REAL: usize = vehicle_body::MODEL_INFO.n_real;

/// The Real variables, by value reference (0..N_REAL), read from modelDescription.xml with the
/// schema's parser (not from the glue's generated table, which
/// `reference_table_is_the_model_description` checks against it).
pub static REALS: std::sync::LazyLock<Vec<RVar>> = std::sync::LazyLock::new(|| {
    use fmi2_schema::{Causality, ModelDescription, Variability, VariableType};
    let md = ModelDescription::from_xml(vehicle_body::MODEL_DESCRIPTION_XML).expect("the XML");
    let mut reals: Vec<RVar> = md
        .model_variables
        .iter()
        .filter(|v| v.variable_type() == VariableType::Real)
        .map(|v| RVar {
            vr: v.value_reference,
            name: String::leak(v.name.clone()),
            kind: match (v.causality, v.variability) {
                (Causality::Input, _) => Kind::Input,
                (Causality::Parameter, Variability::Fixed) => Kind::Fixed,
                (Causality::Parameter, Variability::Tunable) => Kind::Tunable,
                (Causality::Output, _) => Kind::Output,
                other => panic!("{}: {other:?} is none of the reference's kinds", v.name),
            },
            min: v
                .min()
                .and_then(|x| x.as_f64())
                .unwrap_or(f64::NEG_INFINITY),
            max: v.max().and_then(|x| x.as_f64()).unwrap_or(f64::INFINITY),
            start: v.start().and_then(|x| x.as_f64()).unwrap_or(f64::NAN),
        })
        .collect();
    reals.sort_by_key(|v| v.vr);
    assert!(
        reals.iter().enumerate().all(|(k, v)| v.vr as usize == k) && reals.len() == N_REAL,
        "the reference indexes the Real variables by value reference: they must be 0..N_REAL"
    );
    reals
});

use vehicle_body::vr;
/// The energy outputs (E_traction, E_brake, E_aero, E_roll, E_slope, E_F1) by value reference,
/// in the order of [`energy_terms`]: accumulated over the steps like the state, so they are kept
/// in the reference's core, not derived.
pub const ENERGY: [usize; 6] = [
    vr::E_TRACTION as usize,
    vr::E_BRAKE as usize,
    vr::E_AERO as usize,
    vr::E_ROLL as usize,
    vr::E_SLOPE as usize,
    vr::E_F1 as usize,
];

/// A step's energy flows in the order of [`ENERGY`] (the physics books exactly what the
/// outputs are defined as: the XML's descriptions of E_*).
pub fn energy_terms(e: &model::Energy) -> [f64; 6] {
    [e.traction, e.brake, e.aero, e.roll, e.potential, e.linear]
}

/// Whether `vr` is a Boolean variable's: clip_to_limits or limit_exceeded.
pub fn is_boolean(vr: u32) -> bool {
    vr == vr::CLIP_TO_LIMITS || vr == vr::LIMIT_EXCEEDED
}
/// Indices into the reference's value arrays (by value reference).
const V: usize = vr::V as usize;
const X: usize = vr::X as usize;
const V0: usize = vr::V0 as usize;
const X0: usize = vr::X0 as usize;

/// The start values of the XML (NaN for the calculated outputs, which have none).
pub fn real_starts() -> [f64; N_REAL] {
    std::array::from_fn(|k| REALS[k].start)
}

/// Why setting `x` into `var` in phase `ph` is refused, if it is. A finite input outside its
/// range is not refused but clipped ([`clipped`]).
pub fn set_refusal(var: &RVar, ph: Ph, x: f64) -> Option<&'static str> {
    match var.kind {
        Kind::Output => return Some("output"),
        Kind::Fixed if !matches!(ph, Ph::Instantiated | Ph::Init) => return Some("fixed"),
        Kind::Input if x.is_finite() => return None,
        _ => {}
    }
    value_refusal(var, x)
}

/// What a set of `x` into `var` stores (the input policy: finite inputs are clipped to their
/// range), and whether that is a clip.
pub fn clipped(var: &RVar, x: f64) -> (f64, bool) {
    if var.kind == Kind::Input && (x < var.min || x > var.max) {
        (x.max(var.min).min(var.max), true)
    } else {
        (x, false)
    }
}

/// Why `x` is not a value of `var` (finite, min/max, m > 0).
pub fn value_refusal(var: &RVar, x: f64) -> Option<&'static str> {
    if !x.is_finite() {
        Some("not finite")
    } else if x < var.min {
        Some("below min")
    } else if x > var.max {
        Some("above max")
    } else if var.vr == vr::M && x <= 0.0 {
        Some("m <= 0")
    } else {
        None
    }
}

pub fn params_of(r: &[f64; N_REAL]) -> Params {
    let at = |vr: u32| r[vr as usize];
    Params {
        m: at(vr::M),
        g: at(vr::G),
        cr: at(vr::CR),
        rho_a: at(vr::RHO_A),
        a_f: at(vr::A_F),
        c_d: at(vr::C_D),
        m_rot: at(vr::M_ROT),
        f1: at(vr::F1),
    }
}

/// The physics' own consistency check of the parameters (`fmi2ExitInitializationMode` uses it).
pub fn params_ok(r: &[f64; N_REAL]) -> bool {
    params_of(r).check().is_ok()
}

/// The forces acting after the optional clipping, and the limit flag, as the model description
/// documents them (clip_to_limits, limit_exceeded).
pub fn applied(r: &[f64; N_REAL], clip: bool) -> (Inputs, bool) {
    let at = |vr: u32| r[vr as usize];
    let (ft, fb, v) = (at(vr::F_TRACTION), at(vr::F_BRAKE), r[V]);
    let (ft_max, fb_max, p_max) = (
        at(vr::F_TRACTION_MAX),
        at(vr::F_BRAKE_MAX),
        at(vr::P_TRACTION_MAX),
    );
    let exceeded = ft > ft_max || fb > fb_max || ft * v.abs() > p_max;
    let (ft, fb) = if clip {
        let pl = if v != 0.0 {
            p_max / v.abs()
        } else {
            f64::INFINITY
        };
        (ft.min(ft_max).min(pl), fb.min(fb_max))
    } else {
        (ft, fb)
    };
    (
        Inputs {
            f_traction: ft,
            f_brake: fb,
            theta: at(vr::THETA),
            v_wind: at(vr::V_WIND),
        },
        exceeded,
    )
}

/// The part of an instance an FMU state holds, as the reference sees it.
#[derive(Clone, Debug, PartialEq)]
pub struct RefState {
    pub phase: Ph,
    pub time: f64,
    pub start: f64,
    pub stop: Option<f64>,
    /// By value reference. `v`, `x` and the energies ([`ENERGY`]) are the state; the
    /// other outputs are derived.
    pub r: [f64; N_REAL],
    pub clip: bool,
}

impl RefState {
    pub fn fresh() -> RefState {
        RefState {
            phase: Ph::Instantiated,
            time: 0.0,
            start: 0.0,
            stop: None,
            r: real_starts(),
            clip: false,
        }
    }

    /// The values a get returns: in initialization mode the state is (v0, x0); the outputs are
    /// the forces at the current state and inputs.
    pub fn visible(&self) -> ([f64; N_REAL], bool) {
        let mut r = self.r;
        if self.phase == Ph::Init {
            r[V] = r[V0];
            r[X] = r[X0];
            // Energy since initialization: none yet.
            for k in ENERGY {
                r[k] = 0.0;
            }
        }
        let p = params_of(&r);
        let (u, exceeded) = applied(&r, self.clip);
        // The outputs that are not states are a function of the state and the applied inputs:
        // the binding's (`vehicle_body::outputs`, checked against the physics by name in
        // tests/conformance.rs), so that this reference of the state machine, the set rules
        // and the state follows every output the XML declares.
        let out = vehicle_body::outputs(&p, &u, r[V], exceeded);
        for (vr, y) in vehicle_body::vars::Outputs::REAL_VRS
            .iter()
            .zip(out.reals())
        {
            r[*vr as usize] = y;
        }
        (r, exceeded)
    }

    /// One step of `h` from `t` (the checks passed).
    pub fn step(&mut self, t: f64, h: f64) {
        let p = params_of(&self.r);
        let (u, _) = applied(&self.r, self.clip);
        let (s, e) = model::advance_with_energy(
            &p,
            &u,
            State {
                x: self.r[X],
                v: self.r[V],
            },
            h,
        );
        self.r[V] = s.v;
        self.r[X] = s.x;
        for (k, de) in ENERGY.into_iter().zip(energy_terms(&e)) {
            self.r[k] += de;
        }
        self.time = t + h;
    }
}

/// The tolerance on communication points (README: relative 1e-9).
pub fn tol(t: f64) -> f64 {
    1e-9 * t.abs().max(1.0)
}

/// Why a `fmi2DoStep(t, h)` in step complete is refused, if it is.
pub fn step_refusal(core: &RefState, t: f64, h: f64) -> Option<&'static str> {
    if !t.is_finite() {
        return Some("t not finite");
    }
    if !(h.is_finite() && h > 0.0) {
        return Some("h");
    }
    if (t - core.time).abs() > tol(core.time) {
        return Some("t is not now");
    }
    if !(t + h).is_finite() {
        return Some("t + h overflows");
    }
    if let Some(stop) = core.stop
        && t + h > stop + tol(stop)
    {
        return Some("past stop");
    }
    None
}

/// Would the FMU accept this core from a (checksum-valid) serialized state? It must be a state
/// the FMU could have been in: a phase the FMU enters (never a step in progress, failed or
/// canceled, nor error: fmi2DoStep is synchronous and refused calls change nothing), finite
/// times, every input and parameter a value a set would have accepted, and consistent
/// parameters once initialization is over.
pub fn restore_refusal(core: &RefState) -> Option<&'static str> {
    if !matches!(
        core.phase,
        Ph::Instantiated | Ph::Init | Ph::StepComplete | Ph::Terminated
    ) {
        return Some("a phase the FMU never enters");
    }
    if !core.time.is_finite() || !core.start.is_finite() {
        return Some("time");
    }
    if let Some(stop) = core.stop
        && !(stop.is_finite() && stop >= core.start)
    {
        return Some("stop");
    }
    for var in REALS.iter().filter(|v| v.kind != Kind::Output) {
        if let Some(why) = value_refusal(var, core.r[var.vr as usize]) {
            return Some(why);
        }
    }
    if !matches!(core.phase, Ph::Instantiated | Ph::Init) && !params_ok(&core.r) {
        return Some("parameters");
    }
    None
}

// ------------------------------------------------------------------------------------------
// The serialized-state format (src/fmi2/state.rs documents it), written again for forging
// ------------------------------------------------------------------------------------------

pub fn fnv1a(data: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in data {
        h ^= *b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// The slot of Real value reference `vr` in the serialized array.
pub fn real_slot(vr: u32) -> usize {
    vehicle_body::MODEL_INFO
        .lookup(fmi2_export::table::VariableType::Real, vr)
        .unwrap()
        .slot
}

pub fn boolean_slot(vr: u32) -> usize {
    vehicle_body::MODEL_INFO
        .lookup(fmi2_export::table::VariableType::Boolean, vr)
        .unwrap()
        .slot
}

/// Bytes in the FMU's format with a valid checksum: `phase` raw, reals by VR (written to their
/// slots), `dirty` set so that the FMU recomputes the outputs before anyone reads them.
pub fn forge(phase: u8, core: &RefState, limit_exceeded: bool) -> Vec<u8> {
    let mut reals = [0.0; N_REAL];
    for vr in 0..N_REAL as u32 {
        reals[real_slot(vr)] = core.r[vr as usize];
    }
    let mut bools = [0u8; 2];
    bools[boolean_slot(vr::CLIP_TO_LIMITS)] = core.clip as u8;
    bools[boolean_slot(vr::LIMIT_EXCEEDED)] = limit_exceeded as u8;
    let mut payload = vec![phase];
    payload.extend_from_slice(&core.time.to_le_bytes());
    payload.extend_from_slice(&core.start.to_le_bytes());
    payload.push(core.stop.is_some() as u8);
    payload.extend_from_slice(&core.stop.unwrap_or(0.0).to_le_bytes());
    payload.push(1);
    payload.extend_from_slice(&(N_REAL as u32).to_le_bytes());
    for x in reals {
        payload.extend_from_slice(&x.to_le_bytes());
    }
    payload.extend_from_slice(&0u32.to_le_bytes()); // no Integers
    payload.extend_from_slice(&2u32.to_le_bytes());
    payload.extend_from_slice(&bools);
    payload.extend_from_slice(&0u32.to_le_bytes()); // no Strings
    payload.extend_from_slice(&1u32.to_le_bytes()); // one discrete state: the ME mode,
    payload.extend_from_slice(&2i32.to_le_bytes()); // held (Co-Simulation does not use it)
    let mut out = b"FMI2CORE".to_vec();
    out.extend_from_slice(&3u32.to_le_bytes()); // format version
    out.extend_from_slice(&(GUID.len() as u32).to_le_bytes());
    out.extend_from_slice(GUID.as_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&payload);
    let sum = fnv1a(&out);
    out.extend_from_slice(&sum.to_le_bytes());
    out
}

/// The length of every serialized state of this FMU.
pub fn serialized_len() -> usize {
    forge(1, &RefState::fresh(), false).len()
}

// ------------------------------------------------------------------------------------------
// Random calls
// ------------------------------------------------------------------------------------------

/// How the arrays of a get/set are passed.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub enum Ptrs {
    /// Both arrays, `nvr` = their length.
    Normal,
    /// `vr` NULL (with the announced length).
    NullVr,
    /// `value` NULL.
    NullValue,
    /// Both NULL and `nvr` = 0: allowed.
    NullEmpty,
    /// The real (short) arrays with a huge `nvr`: must be refused before any read.
    Huge(usize),
}

/// The `fmi2DoStep` current communication point.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub enum TimeArg {
    Now,
    /// Now plus this fraction of the tolerance (|f| < 1: accepted).
    Near(f64),
    /// Now plus this absolute offset.
    Off(f64),
    Abs(f64),
}

/// Which FMU state pointer the importer passes.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub enum Slot {
    /// One handed out earlier (index modulo the number held).
    Held(usize),
    /// `*state == NULL`: a new one.
    New,
    /// A pointer the FMU never handed out.
    Bogus(usize),
    /// One freed earlier.
    Stale(usize),
    /// The pointer to the state itself is NULL.
    NullArg,
    /// A state of another instance.
    Other,
}

/// How a serialized state is damaged before it is given back.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub enum Damage {
    None,
    Flip(usize, u8),
    Truncate(usize),
    Append(Vec<u8>),
    NullBytes,
    /// A `size` far beyond any state (the buffer itself is the real one).
    HugeSize,
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Cat {
    Known(usize),
    Unknown,
    Null,
    BadUtf8,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub enum Op {
    Setup {
        tol_def: bool,
        tol: f64,
        start: f64,
        stop_def: bool,
        stop: f64,
    },
    Enter,
    Exit,
    /// Setup, enter, set the values, exit: the usual start of a simulation, as four calls.
    Boot {
        start: f64,
        stop: Option<f64>,
        values: Vec<(u32, f64)>,
    },
    Terminate,
    Reset,
    SetReal {
        vrs: Vec<u32>,
        vals: Vec<f64>,
        ptrs: Ptrs,
    },
    GetReal {
        vrs: Vec<u32>,
        ptrs: Ptrs,
    },
    SetBoolean {
        vrs: Vec<u32>,
        vals: Vec<i32>,
        ptrs: Ptrs,
    },
    GetBoolean {
        vrs: Vec<u32>,
        ptrs: Ptrs,
    },
    /// Get/Set Integer/String (`which` 0..4): the FMU has none of these variables.
    NoSuchType {
        which: u8,
        vrs: Vec<u32>,
        ptrs: Ptrs,
    },
    DoStep {
        t: TimeArg,
        h: f64,
        no_set_prior: i32,
    },
    /// Get every variable and compare with the reference.
    Probe,
    SetDebugLogging {
        on: bool,
        cats: Vec<Cat>,
        null_array: bool,
    },
    GetState(Slot),
    SetState(Slot),
    FreeState(Slot),
    StateSize {
        slot: Slot,
        null_size: bool,
    },
    Serialize {
        slot: Slot,
        delta: i64,
        null_buf: bool,
    },
    Deserialize {
        blob: usize,
        damage: Damage,
        into: Slot,
    },
    /// A hostile state with a valid checksum.
    Forge {
        phase: u8,
        time: f64,
        start: f64,
        stop: Option<f64>,
        /// (value reference 0..=13, value) overrides of the current inputs/parameters.
        edits: Vec<(u32, f64)>,
        v: f64,
        x: f64,
        clip: bool,
        into: Slot,
    },
    /// `which`: 0 GetStatus, 1 Real, 2 Integer, 3 Boolean, 4 String.
    Status {
        which: u8,
        kind: i32,
        null_value: bool,
    },
    DirectionalDerivative {
        unknown: Vec<u32>,
        known: Vec<u32>,
    },
    /// `which`: 0 SetRealInputDerivatives, 1 GetRealOutputDerivatives, 2 CancelStep.
    Unsupported(u8),
}

/// Real numbers an importer may send: plausible, special and arbitrary bit patterns.
pub fn any_real() -> impl Strategy<Value = f64> {
    prop_oneof![
        5 => 0.0..3000.0f64,
        2 => -1e4..1e4f64,
        1 => -1.6..1.6f64,
        2 => prop::sample::select(vec![
            0.0,
            -0.0,
            f64::NAN,
            -f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MAX,
            f64::MIN,
            f64::MIN_POSITIVE,
            5e-324,
            -5e-324,
            1e300,
            -1e300,
            1e9,
            -1e9,
            1e-12,
            HALF_PI,
            -HALF_PI,
            HALF_PI + 2.3e-16,
            -HALF_PI - 2.3e-16,
        ]),
        1 => any::<f64>(),
    ]
}

/// The kind of Real value reference `vr`, if it is one.
pub fn kind_of(vr: u32) -> Option<Kind> {
    REALS.get(vr as usize).map(|v| v.kind)
}

/// A Real value reference whose kind passes `pick`.
pub fn vr_of(pick: fn(Kind) -> bool) -> impl Strategy<Value = u32> + Clone {
    prop::sample::select(
        REALS
            .iter()
            .filter(|v| pick(v.kind))
            .map(|v| v.vr)
            .collect::<Vec<_>>(),
    )
}

/// A Real value reference that is an input or a parameter.
pub fn settable_vr() -> impl Strategy<Value = u32> + Clone {
    vr_of(|k| k != Kind::Output)
}

pub fn any_vr() -> impl Strategy<Value = u32> {
    prop_oneof![
        8 => 0u32..N_REAL as u32,
        1 => Just(vr::CLIP_TO_LIMITS),
        1 => Just(vr::LIMIT_EXCEEDED),
        1 => N_REAL as u32..200,
        1 => any::<u32>(),
    ]
}

pub fn any_ptrs() -> impl Strategy<Value = Ptrs> {
    prop_oneof![
        20 => Just(Ptrs::Normal),
        1 => Just(Ptrs::NullVr),
        1 => Just(Ptrs::NullValue),
        1 => Just(Ptrs::NullEmpty),
        1 => prop::sample::select(vec![MAX_NVR + 1, usize::MAX, usize::MAX / 8]).prop_map(Ptrs::Huge),
    ]
}

pub fn any_step() -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => (-12.0..6.0f64).prop_map(|e| 10f64.powf(e)),
        3 => prop::sample::select(vec![0.01, 0.1, 1.0]),
        2 => prop::sample::select(vec![
            0.0,
            -0.0,
            -1.0,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            5e-324,
            1e300,
            f64::MAX,
        ]),
    ]
}

pub fn any_time_arg() -> impl Strategy<Value = TimeArg> {
    prop_oneof![
        12 => Just(TimeArg::Now),
        2 => (-0.99..0.99f64).prop_map(TimeArg::Near),
        1 => prop::sample::select(vec![1e-6, -1e-6, 1.0, -1.0, 1e-8]).prop_map(TimeArg::Off),
        1 => any_real().prop_map(TimeArg::Abs),
    ]
}

pub fn any_slot() -> impl Strategy<Value = Slot> {
    prop_oneof![
        8 => (0usize..8).prop_map(Slot::Held),
        4 => Just(Slot::New),
        1 => (0usize..4).prop_map(Slot::Bogus),
        1 => (0usize..8).prop_map(Slot::Stale),
        1 => Just(Slot::NullArg),
        1 => Just(Slot::Other),
    ]
}

pub fn any_damage() -> impl Strategy<Value = Damage> {
    prop_oneof![
        6 => Just(Damage::None),
        4 => (any::<usize>(), 1u8..=255).prop_map(|(i, x)| Damage::Flip(i, x)),
        2 => any::<usize>().prop_map(Damage::Truncate),
        1 => prop::collection::vec(any::<u8>(), 1..8).prop_map(Damage::Append),
        1 => Just(Damage::NullBytes),
        1 => Just(Damage::HugeSize),
    ]
}

fn any_cat() -> impl Strategy<Value = Cat> {
    prop_oneof![
        8 => (0usize..5).prop_map(Cat::Known),
        1 => Just(Cat::Unknown),
        1 => Just(Cat::Null),
        1 => Just(Cat::BadUtf8),
    ]
}

fn sets() -> impl Strategy<Value = Op> {
    (0usize..4)
        .prop_flat_map(|n| {
            (
                prop::collection::vec(any_vr(), n),
                prop::collection::vec(any_real(), n),
                any_ptrs(),
            )
        })
        .prop_map(|(vrs, vals, ptrs)| Op::SetReal { vrs, vals, ptrs })
}

fn vr_list() -> impl Strategy<Value = Vec<u32>> {
    prop::collection::vec(any_vr(), 0..5)
}

/// A Boolean value reference: mostly clip_to_limits, the one settable, sometimes any.
pub fn boolean_vr() -> impl Strategy<Value = u32> {
    prop_oneof![
        3 => Just(vr::CLIP_TO_LIMITS),
        1 => Just(vr::LIMIT_EXCEEDED),
        1 => any_vr()
    ]
}

/// The values a simulation's start sets in initialization mode: mostly plausible inputs and
/// parameters, sometimes any value of any settable variable.
pub fn boot_values() -> impl Strategy<Value = Vec<(u32, f64)>> {
    prop::collection::vec(
        prop_oneof![
            (Just(vr::F_TRACTION), 0.0..5000.0f64),
            (Just(vr::F_BRAKE), 0.0..8000.0f64),
            (Just(vr::THETA), -0.3..0.3f64),
            (Just(vr::V0), -5.0..40.0f64),
            (Just(vr::M), 500.0..3000.0f64),
            (settable_vr(), any_real()),
        ],
        0..4,
    )
}

pub fn any_op() -> impl Strategy<Value = Op> {
    let lifecycle = prop_oneof![
        (
            any::<bool>(),
            any_real(),
            prop_oneof![4 => Just(0.0), 1 => any_real()],
            any::<bool>(),
            prop_oneof![3 => 1.0..1e4f64, 1 => any_real()]
        )
            .prop_map(|(tol_def, tol, start, stop_def, stop)| Op::Setup {
                tol_def,
                tol,
                start,
                stop_def,
                stop
            }),
        Just(Op::Enter),
        Just(Op::Exit),
        Just(Op::Terminate),
        Just(Op::Reset),
        (
            prop_oneof![3 => Just(0.0), 1 => -100.0..100.0f64],
            prop::option::of(10.0..1e4f64),
            boot_values()
        )
            .prop_map(|(start, stop, values)| Op::Boot {
                start,
                stop,
                values
            }),
    ];
    let values = prop_oneof![
        6 => sets(),
        4 => (vr_list(), any_ptrs()).prop_map(|(vrs, ptrs)| Op::GetReal { vrs, ptrs }),
        2 => (0usize..3)
            .prop_flat_map(|n| (
                prop::collection::vec(boolean_vr(), n),
                prop::collection::vec(prop_oneof![Just(0), Just(1), any::<i32>()], n),
                any_ptrs()
            ))
            .prop_map(|(vrs, vals, ptrs)| Op::SetBoolean { vrs, vals, ptrs }),
        2 => (
            prop::collection::vec(
                prop_oneof![Just(vr::CLIP_TO_LIMITS), Just(vr::LIMIT_EXCEEDED), any_vr()],
                0..3
            ),
            any_ptrs()
        )
            .prop_map(|(vrs, ptrs)| Op::GetBoolean { vrs, ptrs }),
        2 => (0u8..4, prop::collection::vec(any_vr(), 0..3), any_ptrs())
            .prop_map(|(which, vrs, ptrs)| Op::NoSuchType { which, vrs, ptrs }),
        3 => Just(Op::Probe),
    ];
    let steps = (
        any_time_arg(),
        any_step(),
        prop_oneof![Just(0), Just(1), any::<i32>()],
    )
        .prop_map(|(t, h, no_set_prior)| Op::DoStep { t, h, no_set_prior });
    let states = prop_oneof![
        4 => any_slot().prop_map(Op::GetState),
        3 => any_slot().prop_map(Op::SetState),
        3 => any_slot().prop_map(Op::FreeState),
        1 => (any_slot(), any::<bool>()).prop_map(|(slot, null_size)| Op::StateSize { slot, null_size }),
        3 => (any_slot(), prop_oneof![6 => Just(0i64), 1 => -3i64..4], prop::bool::weighted(0.1))
            .prop_map(|(slot, delta, null_buf)| Op::Serialize { slot, delta, null_buf }),
        3 => (0usize..16, any_damage(), any_slot())
            .prop_map(|(blob, damage, into)| Op::Deserialize { blob, damage, into }),
        2 => (
            prop_oneof![
                6 => prop::sample::select(vec![1u8, 2, 4, 16, 32, 64, 128]),
                1 => Just(8u8),
                1 => any::<u8>()
            ],
            prop_oneof![6 => 0.0..100.0f64, 1 => any_real()],
            prop_oneof![6 => Just(0.0), 1 => any_real()],
            prop::option::of(prop_oneof![3 => 100.0..1e4f64, 1 => any_real()]),
            prop::collection::vec((settable_vr(), any_real()), 0..3),
            (-100.0..100.0f64, -1e4..1e4f64),
            any::<bool>(),
            any_slot(),
        )
            .prop_map(|(phase, time, start, stop, edits, (v, x), clip, into)| Op::Forge {
                phase,
                time,
                start,
                stop,
                edits,
                v,
                x,
                clip,
                into
            }),
    ];
    let misc = prop_oneof![
        4 => (any::<bool>(), prop::collection::vec(any_cat(), 0..3), prop::bool::weighted(0.1))
            .prop_map(|(on, cats, null_array)| Op::SetDebugLogging { on, cats, null_array }),
        4 => (
            0u8..5,
            prop_oneof![4 => 0i32..4, 1 => any::<i32>()],
            prop::bool::weighted(0.1)
        )
            .prop_map(|(which, kind, null_value)| Op::Status { which, kind, null_value }),
        2 => (
            prop::collection::vec(prop_oneof![4 => vr_of(|k| k == Kind::Output), 1 => any_vr()], 0..4),
            prop::collection::vec(prop_oneof![4 => vr_of(|k| k == Kind::Input), 1 => any_vr()], 0..4)
        )
            .prop_map(|(unknown, known)| Op::DirectionalDerivative { unknown, known }),
        1 => (0u8..3).prop_map(Op::Unsupported),
    ];
    prop_oneof![
        5 => lifecycle,
        8 => values,
        6 => steps,
        5 => states,
        2 => misc,
    ]
}

/// A call sequence: how the instance is created (with `loggingOn`), then the calls.
pub fn any_sequence(max_len: usize) -> impl Strategy<Value = (bool, Vec<Op>)> {
    (any::<bool>(), prop::collection::vec(any_op(), 1..max_len))
}

// ------------------------------------------------------------------------------------------
// Runs: the long variant, the seed, the seeded runner
// ------------------------------------------------------------------------------------------

/// `VB_LONG_TESTS=1`: the long runs.
pub fn long() -> bool {
    std::env::var("VB_LONG_TESTS").is_ok_and(|v| v == "1")
}

/// The seed of the random sequences: `VB_FUZZ_SEED=<u64>|random`, else `default`.
pub fn seed(default: u64) -> u64 {
    match std::env::var("VB_FUZZ_SEED").as_deref() {
        Ok("random") => std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap()
            .as_nanos() as u64,
        Ok(s) => s.parse().expect("VB_FUZZ_SEED: a u64 or `random`"),
        Err(_) => default,
    }
}

/// A random sequence's case as a file that replays it: the seed and shard it came from, and the
/// call list (RON, which writes every f64 exactly, NaN, infinities and -0.0 included).
#[derive(Debug, Serialize, Deserialize)]
pub struct SavedCase<T> {
    /// The test (suite and shard) that generated it.
    pub test: String,
    /// The shard's seed (`VB_FUZZ_SEED` minus the shard's offset regenerates the whole run).
    pub seed: u64,
    /// The case: the logging flag and the calls.
    pub case: T,
}

/// Where a failing case is written: `target/fuzz-failures/<test>-<seed>.ron`.
fn failure_path(test: &str, seed: u64) -> std::path::PathBuf {
    let exe = std::env::current_exe().expect("current_exe");
    // target/<profile>/deps/<test binary>: three levels up is target/.
    let target = exe
        .ancestors()
        .nth(3)
        .map(std::path::Path::to_path_buf)
        .unwrap_or_else(std::env::temp_dir);
    target
        .join("fuzz-failures")
        .join(format!("{}-{seed}.ron", test.replace('/', "-")))
}

/// Writes the failing (shrunk) `case` of `test` to a file and returns a paragraph for the panic
/// message: where it is, how to replay it, and the call list itself.
pub fn save_failure<T: Serialize>(test: &str, seed: u64, case: T) -> String {
    let saved = SavedCase {
        test: test.to_string(),
        seed,
        case,
    };
    let text = ron::ser::to_string_pretty(&saved, ron::ser::PrettyConfig::default())
        .expect("a case serializes");
    let path = failure_path(test, seed);
    // The test file: the suite, the first part of the name.
    let suite = test.split('/').next().unwrap_or(test);
    let written = std::fs::create_dir_all(path.parent().expect("a folder"))
        .and_then(|_| std::fs::write(&path, &text));
    let file = match written {
        Ok(()) => format!(
            "saved as {}; replay it with VB_REPLAY={} cargo test --release -p vehicle-body \
             --test {suite} replay_saved_sequences -- --nocapture (copy it into \
             tests/data/sequences/ as {suite}-<what it shows>.ron to keep it as a regression test)",
            path.display(),
            path.display()
        ),
        Err(e) => format!("could not save it to {}: {e}", path.display()),
    };
    format!("the failing call list {file}:\n{text}")
}

/// The saved cases of the suite `suite` to replay: the file `VB_REPLAY` names, when it is set,
/// else every `tests/data/sequences/<suite>-*.ron` (the regression cases).
pub fn saved_cases<T: DeserializeOwned>(suite: &str) -> Vec<(std::path::PathBuf, SavedCase<T>)> {
    let files: Vec<std::path::PathBuf> = match std::env::var_os("VB_REPLAY") {
        Some(f) => vec![f.into()],
        None => {
            let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/sequences");
            let mut v: Vec<_> = std::fs::read_dir(&dir)
                .map(|d| {
                    d.filter_map(|e| e.ok().map(|e| e.path()))
                        .filter(|p| {
                            p.file_name().and_then(|n| n.to_str()).is_some_and(|n| {
                                n.starts_with(&format!("{suite}-")) && n.ends_with(".ron")
                            })
                        })
                        .collect()
                })
                .unwrap_or_default();
            v.sort();
            v
        }
    };
    files
        .into_iter()
        .filter_map(|f| {
            let text =
                std::fs::read_to_string(&f).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
            // VB_REPLAY may name another suite's file: that suite's replay test takes it.
            if !text.contains(&format!("test: \"{suite}/")) {
                return None;
            }
            let case: SavedCase<T> =
                ron::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
            Some((f, case))
        })
        .collect()
}

/// A proptest runner of `cases` cases from `seed` (ChaCha: the same sequences on every machine),
/// without failure persistence (the seed is the record).
pub fn seeded_runner(cases: u32, seed: u64) -> proptest::test_runner::TestRunner {
    use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
    let mut bytes = [0u8; 32];
    bytes[..8].copy_from_slice(&seed.to_le_bytes());
    TestRunner::new_with_rng(
        Config {
            cases,
            failure_persistence: None,
            max_shrink_iters: 4096,
            ..Config::default()
        },
        TestRng::from_seed(RngAlgorithm::ChaCha, &bytes),
    )
}

/// `cases` sequences of `strategy` from `seed` ([`seeded_runner`]), each run by `run`: their
/// [`Stats`] summed, the time they took, and the runner's result.
pub fn run_sequences<V: std::fmt::Debug>(
    cases: u32,
    seed: u64,
    strategy: &impl Strategy<Value = V>,
    run: impl Fn(V) -> Stats,
) -> (
    Stats,
    Duration,
    Result<(), proptest::test_runner::TestError<V>>,
) {
    let mut runner = seeded_runner(cases, seed);
    let total = RefCell::new(Stats::default());
    let t0 = Instant::now();
    let result = runner.run(strategy, |case| {
        total.borrow_mut().add(&run(case));
        Ok(())
    });
    (total.into_inner(), t0.elapsed(), result)
}

/// Panics if `result` is a failure, saying `what` and the error, after saving the failing case
/// as `saved(case)` under `test` and `seed` ([`save_failure`]).
pub fn panic_on_failure<V: std::fmt::Debug, T: Serialize>(
    result: Result<(), proptest::test_runner::TestError<V>>,
    test: &str,
    seed: u64,
    saved: impl FnOnce(&V) -> T,
    what: &str,
) {
    if let Err(e) = result {
        let file = match &e {
            proptest::test_runner::TestError::Fail(_, case) => {
                save_failure(test, seed, saved(case))
            }
            proptest::test_runner::TestError::Abort(_) => String::new(),
        };
        panic!("{what}: {e}\n{file}");
    }
}

/// `name count, name count, ...` of the calls made in each state.
pub fn counts_line(names: &[&str], counts: &[u64]) -> String {
    names
        .iter()
        .zip(counts)
        .map(|(n, c)| format!("{n} {c}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The FMU state pointer an importer passes for `slot`, from the states it holds (`held`),
/// those it freed (`stale`), a local that is no state (`bogus`) and another instance's
/// (`other`); `None` for a NULL pointer to the state.
pub fn slot_pointer(
    slot: Slot,
    held: &[usize],
    stale: &[usize],
    bogus: &[u64; 4],
    other: *mut c_void,
) -> Option<*mut c_void> {
    Some(match slot {
        Slot::Held(i) if !held.is_empty() => held[i % held.len()] as *mut c_void,
        Slot::Held(_) | Slot::New => std::ptr::null_mut(),
        Slot::Bogus(i) => &bogus[i % 4] as *const u64 as *mut c_void,
        Slot::Stale(i) => {
            // Only the freed addresses that no live state has taken again: the allocator may
            // hand a freed state's address to a newer state, and whether it does depends on the
            // heap's history (the order in which earlier instances freed their states), not on
            // the seed. A freed state is then always refused, and a seed replays exactly.
            let dead: Vec<usize> = stale
                .iter()
                .copied()
                .filter(|a| !held.contains(a))
                .collect();
            match dead.len() {
                0 => 0x1000 as *mut c_void,
                n => dead[i % n] as *mut c_void,
            }
        }
        Slot::NullArg => return None,
        Slot::Other => other,
    })
}

/// `orig` damaged as `damage` says: the bytes, the size to announce, and whether to pass NULL.
pub fn damaged(orig: &[u8], damage: &Damage) -> (Vec<u8>, usize, bool) {
    let mut bytes = orig.to_vec();
    let mut size = bytes.len();
    let mut null_bytes = false;
    match damage {
        Damage::None => {}
        Damage::Flip(i, x) => {
            let i = i % bytes.len();
            bytes[i] ^= x;
        }
        Damage::Truncate(k) => {
            bytes.truncate(k % bytes.len());
            size = bytes.len();
        }
        Damage::Append(extra) => {
            bytes.extend_from_slice(extra);
            size = bytes.len();
        }
        Damage::NullBytes => null_bytes = true,
        Damage::HugeSize => size = usize::MAX,
    }
    (bytes, size, null_bytes)
}

// ------------------------------------------------------------------------------------------
// The executor
// ------------------------------------------------------------------------------------------

/// [`Stats`] with the counters listed once: each a field, and summed by [`Stats::add`].
macro_rules! stats {
    ($($(#[$doc:meta])* $counter:ident,)*) => {
        /// Figures of a run.
        #[derive(Clone, Debug, Default)]
        pub struct Stats {
            $($(#[$doc])* pub $counter: u64,)*
            /// Calls made in each state (by `Ph::index`).
            pub by_phase: [u64; 8],
            pub max_call: Duration,
        }

        impl Stats {
            pub fn add(&mut self, o: &Stats) {
                $(self.$counter += o.$counter;)*
                for i in 0..8 {
                    self.by_phase[i] += o.by_phase[i];
                }
                self.max_call = self.max_call.max(o.max_call);
            }
        }
    };
}

stats! {
    sequences,
    /// FMI calls made (every extern "C" call, including probes and the final checks).
    calls,
    ok,
    error,
    discard,
    /// fmi2Warning: an input clipped to its range, the first time in its run.
    warning,
    instances,
    log_records,
    steps_ok,
    states_restored,
    deserialized_ok,
    deserialized_refused,
    forged_refused,
    nonfinite_outputs,
    nonfinite_refused,
    derivatives_ok,
    /// Refused calls checked to have changed nothing (robustness_interfaces.rs).
    refusals_checked,
    /// Sequences whose accepted calls, replayed alone, gave the same instance.
    replayed,
    /// Model Exchange event updates.
    events,
}

/// Incremented on every FMI call: the watchdog's sign of life.
pub static HEARTBEAT: AtomicU64 = AtomicU64::new(0);

/// Aborts the process if no FMI call returns for `limit` (a hang inside the FMU).
pub fn start_watchdog(limit: Duration) {
    static STARTED: std::sync::Once = std::sync::Once::new();
    STARTED.call_once(|| {
        std::thread::spawn(move || {
            let mut last = HEARTBEAT.load(Ordering::Relaxed);
            let mut since = Instant::now();
            loop {
                std::thread::sleep(Duration::from_millis(500));
                let now = HEARTBEAT.load(Ordering::Relaxed);
                if now != last {
                    last = now;
                    since = Instant::now();
                } else if since.elapsed() > limit && now > 0 {
                    eprintln!("watchdog: no FMI call returned for {limit:?}: the FMU hangs");
                    std::process::abort();
                }
            }
        });
    });
}

/// The hostile importer and its reference model for one instance.
pub struct Harness {
    pub fmu: Fmu,
    /// A second instance: its state pointer and its serialized state are offered to the first.
    pub other: Fmu,
    other_state: fmi2FMUstate,
    /// The reference.
    pub m: RefState,
    /// Logging categories on (reference of fmi2SetDebugLogging).
    pub cats: [bool; 5],
    /// FMU states handed out and not freed, as the importer holds them (addresses).
    held: Vec<usize>,
    stale: Vec<usize>,
    /// What each live FMU state holds, by address.
    states: HashMap<usize, RefState>,
    /// Serialized states with what they hold.
    blobs: Vec<(Vec<u8>, RefState)>,
    pub stats: Stats,
    /// The current call, for failure messages.
    at: String,
    /// A local the bogus state pointers point into (never dereferenced by a correct FMU).
    bogus: [u64; 4],
    /// By value reference: a clip of that input was reported in this run (until fmi2Reset).
    warned: [bool; N_REAL],
    /// The clip warnings the call just made must have logged.
    clip_warnings: usize,
}

impl Harness {
    pub fn new(logging_on: bool) -> Harness {
        let fmu = Fmu::new("robust %s #r0# instance", logging_on);
        let other = Fmu::new("other", false);
        // The other instance: F_traction = 5 set, in the instantiated state.
        let mut other_core = RefState::fresh();
        other_core.r[vr::F_TRACTION as usize] = 5.0;
        let mut other_state: fmi2FMUstate = std::ptr::null_mut();
        let mut blob = vec![0u8; serialized_len()];
        unsafe {
            assert_eq!(
                fmu::fmi2SetReal(other.c, &vr::F_TRACTION, 1, &5.0),
                fmi2Status::fmi2OK
            );
            assert_eq!(
                fmu::fmi2GetFMUstate(other.c, &mut other_state),
                fmi2Status::fmi2OK
            );
            assert_eq!(
                fmu::fmi2SerializeFMUstate(
                    other.c,
                    other_state,
                    blob.as_mut_ptr() as *mut fmi2Byte,
                    blob.len()
                ),
                fmi2Status::fmi2OK
            );
        }
        let logs = fmu.take_logs();
        let mut h = Harness {
            fmu,
            other,
            other_state,
            m: RefState::fresh(),
            cats: [logging_on; 5],
            held: Vec::new(),
            stale: Vec::new(),
            states: HashMap::new(),
            blobs: vec![(blob, other_core)],
            stats: Stats {
                instances: 2,
                calls: 5,
                ..Stats::default()
            },
            at: "fmi2Instantiate".into(),
            bogus: [0; 4],
            warned: [false; N_REAL],
            clip_warnings: 0,
        };
        // Instantiation logs a logCalls record when logging is on, nothing else.
        h.check_logs_of(logs, fmi2Status::fmi2OK, h.cats[CAT_CALLS], false, false);
        h
    }

    fn fail(&self, what: String) -> ! {
        panic!("{}: {what}\nreference: {:?}", self.at, self.m);
    }

    /// Counts a call and checks its status against the expectation.
    fn status(&mut self, got: fmi2Status, want: fmi2Status, t0: Instant) {
        self.stats.max_call = self.stats.max_call.max(t0.elapsed());
        HEARTBEAT.fetch_add(1, Ordering::Relaxed);
        self.stats.calls += 1;
        self.stats.by_phase[self.m.phase.index()] += 1;
        match got {
            fmi2Status::fmi2OK => self.stats.ok += 1,
            fmi2Status::fmi2Warning => self.stats.warning += 1,
            fmi2Status::fmi2Error => self.stats.error += 1,
            fmi2Status::fmi2Discard => self.stats.discard += 1,
            _ => {}
        }
        if got != want {
            self.fail(format!("returned {got:?}, the reference says {want:?}"));
        }
    }

    /// Checks what one call logged: declared categories, escaping, the instance name; exactly one
    /// `logStatusError` record for an error; a logCalls record iff that category is on and the
    /// call was allowed in the state; a warning for a discard iff warnings are on; events only
    /// from a step with `logEvents` on.
    fn check_logs_of(
        &mut self,
        recs: Vec<Rec>,
        got: fmi2Status,
        calls_log: bool,
        events_ok: bool,
        function_prefix_check: bool,
    ) {
        self.stats.log_records += recs.len() as u64;
        let mut errors = 0;
        let mut calls = 0;
        let mut warnings = 0;
        let mut clip_warnings = 0;
        for r in &recs {
            if !CATEGORIES.contains(&r.category.as_str()) {
                self.fail(format!("log record with undeclared category: {r:?}"));
            }
            if !escaped_ok(&r.message) {
                self.fail(format!("log message with an unescaped % or #: {r:?}"));
            }
            if r.name != self.fmu.name {
                self.fail(format!("log record with the wrong instance name: {r:?}"));
            }
            match (r.status, r.category.as_str()) {
                (3, "logStatusError") => {
                    errors += 1;
                    if function_prefix_check && !r.message.starts_with(self.at_function()) {
                        self.fail(format!("error message does not name the function: {r:?}"));
                    }
                }
                (0, "logCalls") => calls += 1,
                (2, "logStatusWarning") => warnings += 1,
                (1, "logStatusWarning") => clip_warnings += 1,
                (0, "logEvents") if events_ok && self.cats[CAT_EVENTS] => {}
                _ => self.fail(format!("unexpected log record {r:?}")),
            }
        }
        let want_errors = (got == fmi2Status::fmi2Error) as usize;
        if errors != want_errors {
            self.fail(format!(
                "{errors} error records for a call that returned {got:?}: {recs:?}"
            ));
        }
        if calls != calls_log as usize {
            self.fail(format!(
                "{calls} logCalls records, expected {}: {recs:?}",
                calls_log as usize
            ));
        }
        let want_warn = (got == fmi2Status::fmi2Discard && self.cats[CAT_WARNING]) as usize;
        if warnings != want_warn {
            self.fail(format!("{warnings} discard warnings, expected {want_warn}"));
        }
        let want_clips = std::mem::take(&mut self.clip_warnings);
        if clip_warnings != want_clips {
            self.fail(format!(
                "{clip_warnings} clip warnings, expected {want_clips}: {recs:?}"
            ));
        }
    }

    fn at_function(&self) -> &str {
        self.at.split(['(', ' ']).next().unwrap_or("")
    }

    /// Checks the logs of the call just made, allowed in the states `mask`.
    fn logs(&mut self, got: fmi2Status, mask: u8, events_ok: bool) {
        let recs = self.fmu.take_logs();
        let allowed = self.m.phase as u8 & mask != 0;
        let calls_log = allowed && self.cats[CAT_CALLS];
        self.check_logs_of(recs, got, calls_log, events_ok, true);
    }

    fn allowed(&self, mask: u8) -> bool {
        self.m.phase as u8 & mask != 0
    }

    fn resolve(&self, slot: Slot) -> Option<fmi2FMUstate> {
        slot_pointer(slot, &self.held, &self.stale, &self.bogus, self.other_state)
    }

    fn is_ours(&self, p: fmi2FMUstate) -> bool {
        !p.is_null() && self.states.contains_key(&(p as usize))
    }

    /// Runs one call and checks it.
    pub fn run(&mut self, op: &Op) {
        self.at = format!("{op:?}");
        let c = self.fmu.c;
        let t0 = Instant::now();
        match op {
            Op::Setup {
                tol_def,
                tol,
                start,
                stop_def,
                stop,
            } => {
                self.at = format!("fmi2SetupExperiment {op:?}");
                let got = unsafe {
                    fmu::fmi2SetupExperiment(
                        c,
                        *tol_def as i32,
                        *tol,
                        *start,
                        *stop_def as i32,
                        *stop,
                    )
                };
                let ok = self.allowed(mask::SETUP_EXPERIMENT)
                    && start.is_finite()
                    && (!stop_def || (stop.is_finite() && stop >= start));
                self.status(got, if ok { fmi2OK } else { fmi2Error }, t0);
                self.logs(got, mask::SETUP_EXPERIMENT, false);
                if ok {
                    self.m.start = *start;
                    self.m.time = *start;
                    self.m.stop = stop_def.then_some(*stop);
                }
            }
            Op::Enter => {
                self.at = "fmi2EnterInitializationMode".into();
                let got = unsafe { fmu::fmi2EnterInitializationMode(c) };
                let ok = self.allowed(mask::ENTER_INIT);
                self.status(got, if ok { fmi2OK } else { fmi2Error }, t0);
                self.logs(got, mask::ENTER_INIT, false);
                if ok {
                    self.m.phase = Ph::Init;
                    self.m.time = self.m.start;
                }
            }
            Op::Exit => {
                self.at = "fmi2ExitInitializationMode".into();
                let got = unsafe { fmu::fmi2ExitInitializationMode(c) };
                let ok = self.allowed(mask::EXIT_INIT) && params_ok(&self.m.r);
                self.status(got, if ok { fmi2OK } else { fmi2Error }, t0);
                self.logs(got, mask::EXIT_INIT, false);
                if ok {
                    self.m.phase = Ph::StepComplete;
                    self.m.r[V] = self.m.r[V0];
                    self.m.r[X] = self.m.r[X0];
                    for k in ENERGY {
                        self.m.r[k] = 0.0;
                    }
                }
            }
            Op::Boot {
                start,
                stop,
                values,
            } => {
                self.run(&Op::Setup {
                    tol_def: false,
                    tol: 0.0,
                    start: *start,
                    stop_def: stop.is_some(),
                    stop: stop.unwrap_or(0.0),
                });
                self.run(&Op::Enter);
                let (vrs, vals) = values.iter().copied().unzip();
                self.run(&Op::SetReal {
                    vrs,
                    vals,
                    ptrs: Ptrs::Normal,
                });
                self.run(&Op::Exit);
            }
            Op::Terminate => {
                self.at = "fmi2Terminate".into();
                let got = unsafe { fmu::fmi2Terminate(c) };
                let ok = self.allowed(mask::TERMINATE);
                self.status(got, if ok { fmi2OK } else { fmi2Error }, t0);
                self.logs(got, mask::TERMINATE, false);
                if ok {
                    self.m.phase = Ph::Terminated;
                }
            }
            Op::Reset => self.reset(),
            Op::SetReal { vrs, vals, ptrs } => {
                self.at = format!("fmi2SetReal {op:?}");
                let (vp, xp, n) = arrays(vrs, vals.as_ptr(), *ptrs);
                let got = unsafe { fmu::fmi2SetReal(c, vp, n, xp) };
                let ok = self.allowed(mask::SET)
                    && array_ok(n, vp, xp)
                    && vrs.iter().zip(vals).take(n).all(|(vr, x)| {
                        REALS
                            .get(*vr as usize)
                            .is_some_and(|var| set_refusal(var, self.m.phase, *x).is_none())
                    });
                let mut want = if ok { fmi2OK } else { fmi2Error };
                if ok {
                    for (vr, x) in vrs.iter().zip(vals).take(n) {
                        let (stored, clip) = clipped(&REALS[*vr as usize], *x);
                        self.m.r[*vr as usize] = stored;
                        if clip && !std::mem::replace(&mut self.warned[*vr as usize], true) {
                            self.clip_warnings += 1;
                            want = fmi2Warning;
                        }
                    }
                }
                self.status(got, want, t0);
                self.logs(got, mask::SET, false);
            }
            Op::GetReal { vrs, ptrs } => {
                self.at = format!("fmi2GetReal {op:?}");
                const SENTINEL: f64 = -12345.678;
                let mut out = vec![SENTINEL; vrs.len()];
                let (vp, op_, n) = arrays(vrs, out.as_mut_ptr(), *ptrs);
                let got = unsafe { fmu::fmi2GetReal(c, vp, n, op_) };
                let ok = self.allowed(mask::GET)
                    && self.refresh_ok()
                    && array_ok(n, vp, op_)
                    && vrs.iter().take(n).all(|vr| (*vr as usize) < REALS.len());
                self.status(got, if ok { fmi2OK } else { fmi2Error }, t0);
                self.logs(got, mask::GET, false);
                if ok && n > 0 {
                    let (vis, _) = self.m.visible();
                    for (vr, x) in vrs.iter().zip(&out) {
                        self.same(*vr, *x, vis[*vr as usize]);
                    }
                } else if out.iter().any(|x| x.to_bits() != SENTINEL.to_bits()) {
                    self.fail(format!("a refused fmi2GetReal wrote into value[]: {out:?}"));
                }
            }
            Op::SetBoolean { vrs, vals, ptrs } => {
                self.at = format!("fmi2SetBoolean {op:?}");
                let (vp, xp, n) = arrays(vrs, vals.as_ptr(), *ptrs);
                let got = unsafe { fmu::fmi2SetBoolean(c, vp, n, xp) };
                let ok = self.allowed(mask::SET)
                    && array_ok(n, vp, xp)
                    && vrs.iter().take(n).all(|vr| *vr == vr::CLIP_TO_LIMITS);
                self.status(got, if ok { fmi2OK } else { fmi2Error }, t0);
                self.logs(got, mask::SET, false);
                if ok {
                    for x in vals.iter().take(n) {
                        self.m.clip = *x != 0;
                    }
                }
            }
            Op::GetBoolean { vrs, ptrs } => {
                self.at = format!("fmi2GetBoolean {op:?}");
                const SENTINEL: i32 = -77;
                let mut out = vec![SENTINEL; vrs.len()];
                let (vp, op_, n) = arrays(vrs, out.as_mut_ptr(), *ptrs);
                let got = unsafe { fmu::fmi2GetBoolean(c, vp, n, op_) };
                let ok = self.allowed(mask::GET)
                    && self.refresh_ok()
                    && array_ok(n, vp, op_)
                    && vrs.iter().take(n).all(|vr| is_boolean(*vr));
                self.status(got, if ok { fmi2OK } else { fmi2Error }, t0);
                self.logs(got, mask::GET, false);
                if ok && n > 0 {
                    let (_, exceeded) = self.m.visible();
                    for (vr, b) in vrs.iter().zip(&out) {
                        let want = if *vr == vr::CLIP_TO_LIMITS {
                            self.m.clip
                        } else {
                            exceeded
                        };
                        if *b != want as i32 {
                            self.fail(format!("Boolean {vr} = {b}, reference {want}"));
                        }
                    }
                } else if out.iter().any(|x| *x != SENTINEL) {
                    self.fail(format!(
                        "a refused fmi2GetBoolean wrote into value[]: {out:?}"
                    ));
                }
            }
            Op::NoSuchType { which, vrs, ptrs } => {
                let names = [
                    "fmi2GetInteger",
                    "fmi2SetInteger",
                    "fmi2GetString",
                    "fmi2SetString",
                ];
                self.at = format!("{} {op:?}", names[*which as usize]);
                let mut ints = vec![-5i32; vrs.len()];
                let s = c"abc".as_ptr();
                let mut strs: Vec<fmi2String> = vec![s; vrs.len()];
                let (vp, ip, n) = arrays(vrs, ints.as_mut_ptr(), *ptrs);
                let (_, sp, _) = arrays(vrs, strs.as_mut_ptr(), *ptrs);
                let (got, mask) = unsafe {
                    match which {
                        0 => (fmu::fmi2GetInteger(c, vp, n, ip), mask::GET),
                        1 => (fmu::fmi2SetInteger(c, vp, n, ip), mask::SET),
                        2 => (fmu::fmi2GetString(c, vp, n, sp), mask::GET),
                        _ => (fmu::fmi2SetString(c, vp, n, sp), mask::SET),
                    }
                };
                // Every get computes pending outputs first, whatever the type and count, so
                // an empty get fails where the outputs cannot be computed.
                let get = mask == mask::GET;
                let ok = self.allowed(mask) && n == 0 && (!get || self.refresh_ok());
                self.status(got, if ok { fmi2OK } else { fmi2Error }, t0);
                self.logs(got, mask, false);
                if ints.iter().any(|i| *i != -5) || strs.iter().any(|p| *p != s) {
                    self.fail("fmi2Get/SetInteger/String wrote into value[]".into());
                }
            }
            Op::DoStep { t, h, no_set_prior } => {
                self.at = format!("fmi2DoStep {op:?}");
                let now = self.m.time;
                let t = match t {
                    TimeArg::Now => now,
                    TimeArg::Near(f) => now + f * tol(now),
                    TimeArg::Off(d) => now + d,
                    TimeArg::Abs(a) => *a,
                };
                let got = unsafe { fmu::fmi2DoStep(c, t, *h, *no_set_prior) };
                let mut next = self.m.clone();
                let ok = self.allowed(mask::DO_STEP) && step_refusal(&self.m, t, *h).is_none() && {
                    // A step with a non-finite result is refused and undone.
                    next.step(t, *h);
                    let finite = next.visible().0.iter().all(|x| x.is_finite());
                    self.stats.nonfinite_refused += !finite as u64;
                    finite
                };
                self.status(got, if ok { fmi2OK } else { fmi2Error }, t0);
                self.logs(got, mask::DO_STEP, true);
                if ok {
                    self.m = next;
                    self.stats.steps_ok += 1;
                    let (vis, _) = self.m.visible();
                    if vis.iter().any(|x| !x.is_finite()) {
                        if std::env::var("VB_DIAG").is_ok() {
                            let bad: Vec<_> = (0..N_REAL)
                                .filter(|i| !vis[*i].is_finite())
                                .map(|i| (REALS[i].name, vis[i]))
                                .collect();
                            eprintln!(
                                "NONFINITE h={h:e} t={t:e} bad={bad:?} r={:?}",
                                &self.m.r[..16]
                            );
                        }
                        self.stats.nonfinite_outputs += 1;
                    }
                }
            }
            Op::Probe => self.probe(),
            Op::SetDebugLogging {
                on,
                cats,
                null_array,
            } => {
                self.at = format!("fmi2SetDebugLogging {op:?}");
                let unknown = c"log%s#r1#Unknown";
                let bad: &[u8] = b"log\xff\xfe\0";
                let ptrs: Vec<fmi2String> = cats
                    .iter()
                    .map(|k| match k {
                        Cat::Known(i) => match i {
                            0 => c"logEvents".as_ptr(),
                            1 => c"logStatusWarning".as_ptr(),
                            2 => c"logStatusError".as_ptr(),
                            3 => c"logStatusFatal".as_ptr(),
                            _ => c"logCalls".as_ptr(),
                        },
                        Cat::Unknown => unknown.as_ptr(),
                        Cat::Null => std::ptr::null(),
                        Cat::BadUtf8 => bad.as_ptr() as *const c_char,
                    })
                    .collect();
                let arr = if *null_array {
                    std::ptr::null()
                } else {
                    ptrs.as_ptr()
                };
                let got = unsafe { fmu::fmi2SetDebugLogging(c, *on as i32, ptrs.len(), arr) };
                let ok = (ptrs.is_empty() || !null_array)
                    && cats.iter().all(|k| matches!(k, Cat::Known(_)));
                self.status(got, if ok { fmi2OK } else { fmi2Error }, t0);
                let recs = self.fmu.take_logs();
                if got == fmi2Error
                    && !null_array
                    && cats.iter().find(|k| !matches!(k, Cat::Known(_))).copied()
                        == Some(Cat::Unknown)
                    && !recs
                        .iter()
                        .any(|r| r.message.contains("log%%s##r1##Unknown"))
                {
                    self.fail(format!(
                        "the unknown category is not named, escaped: {recs:?}"
                    ));
                }
                let calls_log = self.cats[CAT_CALLS];
                self.check_logs_of(recs, got, calls_log, false, true);
                if ok {
                    if cats.is_empty() {
                        self.cats = [*on; 5];
                    } else {
                        for k in cats {
                            if let Cat::Known(i) = k {
                                self.cats[*i] = *on;
                            }
                        }
                    }
                }
            }
            Op::GetState(slot) => {
                self.at = format!("fmi2GetFMUstate {op:?}");
                let allowed = self.allowed(mask::FMU_STATE);
                match self.resolve(*slot) {
                    None => {
                        let got = unsafe { fmu::fmi2GetFMUstate(c, std::ptr::null_mut()) };
                        self.status(got, fmi2Error, t0);
                        self.logs(got, mask::FMU_STATE, false);
                    }
                    Some(p0) => {
                        let mut p = p0;
                        let got = unsafe { fmu::fmi2GetFMUstate(c, &mut p) };
                        let ok = allowed && (p0.is_null() || self.is_ours(p0));
                        self.status(got, if ok { fmi2OK } else { fmi2Error }, t0);
                        self.logs(got, mask::FMU_STATE, false);
                        if !ok || !p0.is_null() {
                            if p != p0 {
                                self.fail(format!("the state pointer changed: {p0:?} -> {p:?}"));
                            }
                        } else if p.is_null() {
                            self.fail("fmi2GetFMUstate returned OK and a NULL state".into());
                        } else {
                            self.held.push(p as usize);
                        }
                        if ok {
                            self.states.insert(p as usize, self.m.clone());
                        }
                    }
                }
            }
            Op::SetState(slot) => {
                self.at = format!("fmi2SetFMUstate {op:?}");
                let p = self.resolve(*slot).unwrap_or(std::ptr::null_mut());
                let got = unsafe { fmu::fmi2SetFMUstate(c, p) };
                let ok = self.allowed(mask::FMU_STATE) && self.is_ours(p);
                self.status(got, if ok { fmi2OK } else { fmi2Error }, t0);
                self.logs(got, mask::FMU_STATE, false);
                if ok {
                    self.m = self.states[&(p as usize)].clone();
                    self.stats.states_restored += 1;
                }
            }
            Op::FreeState(slot) => {
                self.at = format!("fmi2FreeFMUstate {op:?}");
                let allowed = self.allowed(mask::FMU_STATE);
                match self.resolve(*slot) {
                    None => {
                        let got = unsafe { fmu::fmi2FreeFMUstate(c, std::ptr::null_mut()) };
                        self.status(got, if allowed { fmi2OK } else { fmi2Error }, t0);
                        self.logs(got, mask::FMU_STATE, false);
                    }
                    Some(p0) => {
                        let mut p = p0;
                        let got = unsafe { fmu::fmi2FreeFMUstate(c, &mut p) };
                        let ok = allowed && (p0.is_null() || self.is_ours(p0));
                        self.status(got, if ok { fmi2OK } else { fmi2Error }, t0);
                        self.logs(got, mask::FMU_STATE, false);
                        if ok && !p0.is_null() {
                            if !p.is_null() {
                                self.fail("fmi2FreeFMUstate did not set the state to NULL".into());
                            }
                            let a = p0 as usize;
                            self.states.remove(&a);
                            self.held.retain(|h| *h != a);
                            self.stale.push(a);
                        } else if p != p0 {
                            self.fail("a refused fmi2FreeFMUstate changed the pointer".into());
                        }
                    }
                }
            }
            Op::StateSize { slot, null_size } => {
                self.at = format!("fmi2SerializedFMUstateSize {op:?}");
                let p = self.resolve(*slot).unwrap_or(std::ptr::null_mut());
                let mut size = 7usize;
                let sp = if *null_size {
                    std::ptr::null_mut()
                } else {
                    &mut size as *mut usize
                };
                let got = unsafe { fmu::fmi2SerializedFMUstateSize(c, p, sp) };
                let ok = self.allowed(mask::FMU_STATE) && self.is_ours(p) && !null_size;
                self.status(got, if ok { fmi2OK } else { fmi2Error }, t0);
                self.logs(got, mask::FMU_STATE, false);
                let want = if ok { serialized_len() } else { 7 };
                if size != want {
                    self.fail(format!("size = {size}, expected {want}"));
                }
            }
            Op::Serialize {
                slot,
                delta,
                null_buf,
            } => {
                self.at = format!("fmi2SerializeFMUstate {op:?}");
                let p = self.resolve(*slot).unwrap_or(std::ptr::null_mut());
                let len = serialized_len();
                let size = (len as i64 + delta).max(0) as usize;
                let mut buf = vec![0xAAu8; size + 16];
                let bp = if *null_buf {
                    std::ptr::null_mut()
                } else {
                    buf.as_mut_ptr() as *mut fmi2Byte
                };
                let got = unsafe { fmu::fmi2SerializeFMUstate(c, p, bp, size) };
                let ok =
                    self.allowed(mask::FMU_STATE) && self.is_ours(p) && size >= len && !null_buf;
                self.status(got, if ok { fmi2OK } else { fmi2Error }, t0);
                self.logs(got, mask::FMU_STATE, false);
                let written = if ok { len } else { 0 };
                if buf[written..].iter().any(|b| *b != 0xAA) {
                    self.fail("fmi2SerializeFMUstate wrote past the state".into());
                }
                if ok {
                    if buf[..8] != *b"FMI2CORE" {
                        self.fail("serialized state without the magic".into());
                    }
                    buf.truncate(len);
                    let core = self.states[&(p as usize)].clone();
                    self.blobs.push((buf, core));
                }
            }
            Op::Deserialize { blob, damage, into } => {
                self.at = format!("fmi2DeSerializeFMUstate {op:?}");
                let (orig, core) = self.blobs[blob % self.blobs.len()].clone();
                let (bytes, size, null_bytes) = damaged(&orig, damage);
                let intact = matches!(damage, Damage::None);
                self.deserialize(bytes, size, null_bytes, intact.then_some(core), *into, t0);
            }
            Op::Forge {
                phase,
                time,
                start,
                stop,
                edits,
                v,
                x,
                clip,
                into,
            } => {
                self.at = format!("fmi2DeSerializeFMUstate {op:?}");
                let mut core = self.m.clone();
                core.time = *time;
                core.start = *start;
                core.stop = *stop;
                for (vr, val) in edits {
                    core.r[*vr as usize] = *val;
                }
                core.r[V] = *v;
                core.r[X] = *x;
                // The derived outputs (the energies are kept: they are state).
                for vr in vehicle_body::vars::Outputs::REAL_VRS {
                    core.r[vr as usize] = f64::NAN;
                }
                core.clip = *clip;
                let bytes = forge(*phase, &core, true);
                let size = bytes.len();
                let accepted = match Ph::from_bits(*phase) {
                    Some(ph) => {
                        core.phase = ph;
                        restore_refusal(&core).is_none().then_some(core)
                    }
                    None => None,
                };
                if accepted.is_none() {
                    self.stats.forged_refused += 1;
                }
                self.deserialize(bytes, size, false, accepted, *into, t0);
            }
            Op::Status {
                which,
                kind,
                null_value,
            } => self.get_status(*which, *kind, *null_value, t0),
            Op::DirectionalDerivative { unknown, known } => {
                self.at = format!("fmi2GetDirectionalDerivative {op:?}");
                let dk = vec![1.0; known.len()];
                let mut du = vec![-1.0; unknown.len()];
                let got = unsafe {
                    fmu::fmi2GetDirectionalDerivative(
                        c,
                        unknown.as_ptr(),
                        unknown.len(),
                        known.as_ptr(),
                        known.len(),
                        dk.as_ptr(),
                        du.as_mut_ptr(),
                    )
                };
                // The glue's checks: the state, outputs of unknowns, inputs as knowns, outputs
                // computable. Past them, the model may still refuse where it is not
                // differentiable (the edge of static friction, an input exactly at a clipped
                // limit): then either status, with the error explained.
                let structurally_ok = self.allowed(mask::DIRECTIONAL_DERIVATIVE)
                    && self.refresh_ok()
                    && unknown.iter().all(|vr| kind_of(*vr) == Some(Kind::Output))
                    && known.iter().all(|vr| kind_of(*vr) == Some(Kind::Input));
                let want = if structurally_ok && got == fmi2OK {
                    fmi2OK
                } else {
                    fmi2Error
                };
                self.status(got, want, t0);
                self.logs(got, mask::DIRECTIONAL_DERIVATIVE, false);
                if got == fmi2OK {
                    self.stats.derivatives_ok += 1;
                    // v, x and the energies are states: they do not depend on the inputs at the
                    // same instant.
                    for (vr, d) in unknown.iter().zip(&du) {
                        let state =
                            *vr == vr::V || *vr == vr::X || ENERGY.contains(&(*vr as usize));
                        if state && *d != 0.0 {
                            self.fail(format!("d{vr}/d(inputs) = {d}, not 0"));
                        }
                    }
                } else if du.iter().any(|d| *d != -1.0) {
                    self.fail("a refused fmi2GetDirectionalDerivative wrote dvUnknown".into());
                }
            }
            Op::Unsupported(which) => {
                let vr = [0u32];
                let order = [1i32];
                let mut val = [0.0f64];
                let (got, mask) = unsafe {
                    match which {
                        0 => {
                            self.at = "fmi2SetRealInputDerivatives".into();
                            (
                                fmu::fmi2SetRealInputDerivatives(
                                    c,
                                    vr.as_ptr(),
                                    1,
                                    order.as_ptr(),
                                    val.as_ptr(),
                                ),
                                mask::SET_REAL_INPUT_DERIVATIVES,
                            )
                        }
                        1 => {
                            self.at = "fmi2GetRealOutputDerivatives".into();
                            (
                                fmu::fmi2GetRealOutputDerivatives(
                                    c,
                                    vr.as_ptr(),
                                    1,
                                    order.as_ptr(),
                                    val.as_mut_ptr(),
                                ),
                                mask::GET_REAL_OUTPUT_DERIVATIVES,
                            )
                        }
                        _ => {
                            self.at = "fmi2CancelStep".into();
                            (fmu::fmi2CancelStep(c), mask::CANCEL_STEP)
                        }
                    }
                };
                self.status(got, fmi2Error, t0);
                self.logs(got, mask, false);
            }
        }
    }

    fn deserialize(
        &mut self,
        bytes: Vec<u8>,
        size: usize,
        null_bytes: bool,
        accepted: Option<RefState>,
        into: Slot,
        t0: Instant,
    ) {
        let c = self.fmu.c;
        let bp = if null_bytes {
            std::ptr::null()
        } else {
            bytes.as_ptr() as *const fmi2Byte
        };
        let allowed = self.allowed(mask::FMU_STATE);
        match self.resolve(into) {
            None => {
                let got =
                    unsafe { fmu::fmi2DeSerializeFMUstate(c, bp, size, std::ptr::null_mut()) };
                self.status(got, fmi2Error, t0);
                self.logs(got, mask::FMU_STATE, false);
            }
            Some(p0) => {
                let mut p = p0;
                let got = unsafe { fmu::fmi2DeSerializeFMUstate(c, bp, size, &mut p) };
                let ok = allowed
                    && !null_bytes
                    && accepted.is_some()
                    && (p0.is_null() || self.is_ours(p0));
                self.status(got, if ok { fmi2OK } else { fmi2Error }, t0);
                self.logs(got, mask::FMU_STATE, false);
                if ok {
                    self.stats.deserialized_ok += 1;
                    if p0.is_null() {
                        if p.is_null() {
                            self.fail("OK and a NULL state".into());
                        }
                        self.held.push(p as usize);
                    } else if p != p0 {
                        self.fail("the state pointer changed".into());
                    }
                    self.states.insert(p as usize, accepted.unwrap());
                } else {
                    self.stats.deserialized_refused += 1;
                    if p != p0 {
                        self.fail(format!("a refused deserialization changed *state: {p:?}"));
                    }
                }
            }
        }
    }

    fn get_status(&mut self, which: u8, kind: i32, null_value: bool, t0: Instant) {
        let c = self.fmu.c;
        let names = [
            "fmi2GetStatus",
            "fmi2GetRealStatus",
            "fmi2GetIntegerStatus",
            "fmi2GetBooleanStatus",
            "fmi2GetStringStatus",
        ];
        self.at = format!("{} kind {kind} null {null_value}", names[which as usize]);
        let mut s = fmi2Warning;
        let mut r = -1.5f64;
        let mut i = -9i32;
        let mut b = -9i32;
        let mut p: fmi2String = c"untouched".as_ptr();
        let p0 = p;
        macro_rules! out {
            ($v:expr) => {
                if null_value { std::ptr::null_mut() } else { $v }
            };
        }
        let got = unsafe {
            match which {
                0 => fmu::fmi2GetStatus(c, kind, out!(&mut s)),
                1 => fmu::fmi2GetRealStatus(c, kind, out!(&mut r)),
                2 => fmu::fmi2GetIntegerStatus(c, kind, out!(&mut i)),
                3 => fmu::fmi2GetBooleanStatus(c, kind, out!(&mut b)),
                _ => fmu::fmi2GetStringStatus(c, kind, out!(&mut p)),
            }
        };
        let want = if !self.allowed(mask::GET_STATUS) || null_value || !(0..4).contains(&kind) {
            fmi2Error
        } else {
            match (which, kind) {
                (1, 2) | (3, 3) => fmi2OK,
                _ => fmi2Discard,
            }
        };
        self.status(got, want, t0);
        self.logs(got, mask::GET_STATUS, false);
        let (wr, wb) = if want == fmi2OK {
            (
                if which == 1 { self.m.time } else { -1.5 },
                if which == 3 { 0 } else { -9 },
            )
        } else {
            (-1.5, -9)
        };
        if s != fmi2Warning || r.to_bits() != wr.to_bits() || i != -9 || b != wb || p != p0 {
            self.fail(format!("status value: {s:?} {r} {i} {b}"));
        }
    }

    fn reset(&mut self) {
        self.at = "fmi2Reset".into();
        let t0 = Instant::now();
        let got = unsafe { fmu::fmi2Reset(self.fmu.c) };
        let ok = self.allowed(mask::RESET);
        self.status(got, if ok { fmi2OK } else { fmi2Error }, t0);
        self.logs(got, mask::RESET, false);
        if ok {
            self.m = RefState::fresh();
            self.warned = [false; N_REAL];
        }
    }

    /// Can the FMU compute its outputs now (initialization mode needs consistent parameters)?
    fn refresh_ok(&self) -> bool {
        self.m.phase != Ph::Init || params_ok(&self.m.r)
    }

    fn same(&self, vr: u32, got: f64, want: f64) {
        if got.to_bits() != want.to_bits() && !(got.is_nan() && want.is_nan()) {
            self.fail(format!(
                "{} (vr {vr}) = {got:e}, the reference says {want:e}",
                REALS[vr as usize].name
            ));
        }
    }

    /// Gets every variable and compares them with the reference, bit for bit.
    pub fn probe(&mut self) {
        self.at = "fmi2GetReal (probe: all)".into();
        let vrs: Vec<u32> = (0..N_REAL as u32).collect();
        let mut out = [0.0; N_REAL];
        let t0 = Instant::now();
        let got = unsafe { fmu::fmi2GetReal(self.fmu.c, vrs.as_ptr(), N_REAL, out.as_mut_ptr()) };
        let ok = self.allowed(mask::GET) && self.refresh_ok();
        self.status(got, if ok { fmi2OK } else { fmi2Error }, t0);
        self.logs(got, mask::GET, false);
        if ok {
            let (vis, exceeded) = self.m.visible();
            for vr in 0..N_REAL as u32 {
                self.same(vr, out[vr as usize], vis[vr as usize]);
            }
            self.at = "fmi2GetBoolean (probe: all)".into();
            let bvr = [vr::CLIP_TO_LIMITS, vr::LIMIT_EXCEEDED];
            let mut b = [-1i32; 2];
            let t0 = Instant::now();
            let got = unsafe { fmu::fmi2GetBoolean(self.fmu.c, bvr.as_ptr(), 2, b.as_mut_ptr()) };
            self.status(got, fmi2OK, t0);
            self.logs(got, mask::GET, false);
            if b != [self.m.clip as i32, exceeded as i32] {
                self.fail(format!(
                    "Booleans {b:?}, reference {} {exceeded}",
                    self.m.clip
                ));
            }
        }
    }

    /// After the random calls: the instance still answers as the reference says, `fmi2Reset`
    /// brings it back, and a standard simulation then gives the results of a fresh instance.
    pub fn finish(mut self) -> Stats {
        self.probe();
        self.reset();
        if self.m.phase != Ph::Instantiated {
            self.fail("fmi2Reset did not bring the instance back".into());
        }
        let got = standard_run(&self.fmu, &mut self.stats);
        if got != standard_run_reference() {
            self.fail(format!(
                "after fmi2Reset a standard run gives {got:?}, a fresh instance {:?}",
                standard_run_reference()
            ));
        }
        // Free with FMU states still allocated, and the other instance with its state.
        let mut stats = self.stats.clone();
        stats.sequences += 1;
        stats.calls += 2;
        unsafe {
            fmu::fmi2FreeInstance(self.fmu.c);
            fmu::fmi2FreeInstance(self.other.c);
        }
        stats
    }
}

pub fn array_ok<A, B>(n: usize, a: *const A, b: *const B) -> bool {
    n == 0 || (!a.is_null() && !b.is_null() && n <= MAX_NVR)
}

/// The arrays of a get/set as passed for `ptrs`, and the `nvr`.
pub fn arrays<T>(vrs: &[u32], vals: *const T, ptrs: Ptrs) -> (*const u32, *mut T, usize) {
    let n = vrs.len();
    match ptrs {
        Ptrs::Normal => (vrs.as_ptr(), vals as *mut T, n),
        Ptrs::NullVr => (std::ptr::null(), vals as *mut T, n),
        Ptrs::NullValue => (vrs.as_ptr(), std::ptr::null_mut(), n),
        Ptrs::NullEmpty => (std::ptr::null(), std::ptr::null_mut(), 0),
        Ptrs::Huge(big) => (vrs.as_ptr(), vals as *mut T, big),
    }
}

/// A standard simulation on an instantiated instance: 20 steps of 0.1 s with traction, a slope
/// and a brake pulse; returns the bit patterns of (v, x) at the end.
pub fn standard_run(f: &Fmu, stats: &mut Stats) -> (u64, u64) {
    let c = f.c;
    unsafe {
        assert_eq!(fmu::fmi2SetupExperiment(c, 0, 0.0, 0.0, 1, 10.0), fmi2OK);
        assert_eq!(fmu::fmi2EnterInitializationMode(c), fmi2OK);
        let vr = [vr::F_TRACTION, vr::THETA, vr::V0];
        assert_eq!(
            fmu::fmi2SetReal(c, vr.as_ptr(), 3, [1500.0, 0.02, 3.0].as_ptr()),
            fmi2OK
        );
        assert_eq!(fmu::fmi2ExitInitializationMode(c), fmi2OK);
        stats.calls += 4;
        let mut t = 0.0;
        for k in 0..20 {
            if k == 12 {
                let vr = [vr::F_TRACTION, vr::F_BRAKE];
                assert_eq!(
                    fmu::fmi2SetReal(c, vr.as_ptr(), 2, [0.0, 6000.0].as_ptr()),
                    fmi2OK
                );
                stats.calls += 1;
            }
            assert_eq!(fmu::fmi2DoStep(c, t, 0.1, 1), fmi2OK);
            t += 0.1;
            stats.calls += 1;
        }
        let mut out = [0.0; 2];
        assert_eq!(
            fmu::fmi2GetReal(c, [vr::V, vr::X].as_ptr(), 2, out.as_mut_ptr()),
            fmi2OK
        );
        stats.calls += 1;
        f.take_logs();
        (out[0].to_bits(), out[1].to_bits())
    }
}

/// [`standard_run`] on a fresh instance, computed once.
pub fn standard_run_reference() -> (u64, u64) {
    static REF: std::sync::OnceLock<(u64, u64)> = std::sync::OnceLock::new();
    *REF.get_or_init(|| {
        let f = Fmu::new("fresh", false);
        let r = standard_run(&f, &mut Stats::default());
        f.free();
        r
    })
}

/// Runs one random sequence end to end and returns its figures.
pub fn run_sequence(logging_on: bool, ops: &[Op]) -> Stats {
    let mut h = Harness::new(logging_on);
    for op in ops {
        h.run(op);
    }
    h.finish()
}
