//! The FMI 3.0 Co-Simulation glue for any [`Model`], layered on the FMI 2.0 glue
//! ([`fmi2_export::glue`]) as the Reference FMUs layer `fmi2Functions.c` and `fmi3Functions.c`
//! on one model instance: an FMI 3 instance owns one FMI 2 [`Component`], checks the FMI 3
//! state machine and arguments, translates the types (`fmi3Boolean` is C's `bool`, FMI 3 passes
//! the number of values, the logger has another signature, the resources come as a path), and
//! calls the FMI 2 glue for everything else. So the input policy (clipping with one warning per
//! variable and run, non-finite values refused), the value checks, the FMU states and their
//! serialization, the directional derivatives and the step are the same code, and the results
//! bit for bit the same, in both versions.
//!
//! What this FMU provides in FMI 3.0: Co-Simulation without Event Mode, intermediate update,
//! clocks, configuration mode, adjoint derivatives or output derivatives; and Model Exchange
//! over the FMI 2 glue's ([`fmi2_export::me`]: its modes, event update and getters, with the FMI
//! 3 state table and argument translation here). Every other function is exported and refused
//! with `fmi3Error` and a message (never a crash). Scheduled Execution instantiation returns
//! NULL, with a message.
//!
//! Messages: the FMI 2 glue's messages reach the FMI 3 logger with the FMI 3 function's name in
//! front (it names its own FMI 2 function) and without the FMI 2 printf escaping.

use crate::error::Error;
use fmi2_export::glue::{self as g2, Component, MAX_NVR, Model, Phase};
use fmi2_sys::*;
use fmi3_sys::*;
use std::cell::Cell;
use std::ffi::{CStr, CString, c_int, c_void};
use std::marker::PhantomData;
use std::ptr::{null, null_mut};

/// The FMI 3.0 states this FMU enters: Co-Simulation's (section 4.3.1) without Event Mode,
/// Configuration Mode or Intermediate Update Mode, and Model Exchange's (section 3.2) Event Mode
/// and Continuous-Time Mode.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum State {
    Instantiated = 1,
    InitializationMode = 2,
    StepMode = 4,
    Terminated = 8,
    EventMode = 16,
    ContinuousTimeMode = 32,
}

impl State {
    /// The FMI 3 state of an FMI 2 phase. The FMI 2 glue enters only instantiated,
    /// initializationMode, stepComplete, terminated and, for Model Exchange, eventMode and
    /// continuousTimeMode (it refuses to restore a state in any other phase), so the rest is
    /// unreachable; it counts as terminated.
    pub fn of(phase: Phase) -> State {
        match phase {
            Phase::Instantiated => State::Instantiated,
            Phase::InitializationMode => State::InitializationMode,
            Phase::StepComplete => State::StepMode,
            Phase::EventMode => State::EventMode,
            Phase::ContinuousTimeMode => State::ContinuousTimeMode,
            _ => State::Terminated,
        }
    }

    /// The standard's name of the state.
    pub fn name(self) -> &'static str {
        match self {
            State::Instantiated => "Instantiated",
            State::InitializationMode => "Initialization Mode",
            State::StepMode => "Step Mode",
            State::Terminated => "Terminated",
            State::EventMode => "Event Mode",
            State::ContinuousTimeMode => "Continuous-Time Mode",
        }
    }
}

/// The states in which each function may be called (bit masks of [`State`]). Each is a subset
/// of the FMI 2 glue's mask for the function it calls, so the FMI 2 glue never refuses a call
/// for its state that this table allowed. Whether the instance is one of Model Exchange is the
/// FMI 2 glue's check (a Co-Simulation instance never enters the ME modes).
pub mod allowed {
    use super::State::*;
    /// Model Exchange's Event Mode and Continuous-Time Mode.
    pub const ME_MODES: u8 = EventMode as u8 | ContinuousTimeMode as u8;
    pub const ANY: u8 = Instantiated as u8
        | InitializationMode as u8
        | StepMode as u8
        | Terminated as u8
        | ME_MODES;
    pub const SET_DEBUG_LOGGING: u8 = ANY;
    pub const ENTER_INITIALIZATION_MODE: u8 = Instantiated as u8;
    pub const EXIT_INITIALIZATION_MODE: u8 = InitializationMode as u8;
    pub const TERMINATE: u8 = StepMode as u8 | ME_MODES;
    pub const RESET: u8 = ANY;
    pub const GET: u8 = InitializationMode as u8 | StepMode as u8 | Terminated as u8 | ME_MODES;
    /// In Continuous-Time Mode only continuous inputs (the FMI 2 glue checks the variable).
    pub const SET: u8 = Instantiated as u8 | InitializationMode as u8 | StepMode as u8 | ME_MODES;
    pub const FMU_STATE: u8 = ANY;
    pub const DIRECTIONAL_DERIVATIVE: u8 = GET;
    pub const DO_STEP: u8 = StepMode as u8;
    // Model Exchange (section 3.2).
    pub const ENTER_EVENT_MODE: u8 = ME_MODES;
    pub const UPDATE_DISCRETE_STATES: u8 = EventMode as u8;
    pub const ENTER_CONTINUOUS_TIME_MODE: u8 = EventMode as u8;
    pub const COMPLETED_INTEGRATOR_STEP: u8 = ContinuousTimeMode as u8;
    pub const SET_TIME: u8 = ME_MODES;
    pub const SET_CONTINUOUS_STATES: u8 = ContinuousTimeMode as u8;
    /// The states, derivatives, event indicators and nominals.
    pub const GET_ME: u8 = InitializationMode as u8 | Terminated as u8 | ME_MODES;
    /// The numbers of states and event indicators (fixed by the model description).
    pub const GET_NUMBER: u8 = ANY;
}

/// The importer's logger, and the FMI 3 function being called (whose name replaces the FMI 2
/// function's name in the FMI 2 glue's messages).
struct Sink {
    log: fmi3LogMessageCallback,
    env: fmi3InstanceEnvironment,
    function: Cell<&'static str>,
}

impl Sink {
    fn log(&self, status: fmi3Status, category: &str, msg: &str) {
        let Some(log) = self.log else { return };
        let cat = CString::new(category).unwrap_or_default();
        let msg = CString::new(msg.replace('\0', "\\0")).unwrap_or_default();
        // SAFETY: the importer's logger, with valid NUL-terminated strings.
        unsafe { log(self.env, status, cat.as_ptr(), msg.as_ptr()) }
    }
}

/// The FMI 2 glue's logger calls, passed on to the FMI 3 logger (`env` is the [`Sink`]).
///
/// # Safety
/// `env` is a live [`Sink`]; the strings are NUL-terminated (the FMI 2 glue passes them so).
unsafe extern "C" fn relay(
    env: fmi2ComponentEnvironment,
    _instance_name: fmi2String,
    status: fmi2Status,
    category: fmi2String,
    message: fmi2String,
) {
    // SAFETY: per the contract.
    let sink = unsafe { &*(env as *const Sink) };
    let Some(log) = sink.log else { return };
    // SAFETY: per the contract.
    let msg = unsafe { CStr::from_ptr(message) }.to_string_lossy();
    let text = CString::new(fmi3_message(&msg, sink.function.get())).unwrap_or_default();
    // SAFETY: the importer's logger, with valid NUL-terminated strings.
    unsafe { log(sink.env, status3(status), category, text.as_ptr()) }
}

/// An FMI 2 glue message as the FMI 3 logger gets it: the FMI 2 escaping of `%` and `#` undone
/// (FMI 3 messages are plain text), and the FMI 2 function name that starts it
/// (`fmi2SetReal: ...`, or only `fmi2SetReal` under logCalls) replaced by `function`; FMI 2
/// names elsewhere in the text by their FMI 3 names (and `fmuGUID` by `instantiationToken`).
pub fn fmi3_message(fmi2_message: &str, function: &str) -> String {
    let mut text = fmi2_message.replace("%%", "%").replace("##", "#");
    // The FMI 2 glue's state names, as FMI 3 names the states (its masks are subsets of the
    // FMI 2 glue's, so this is a safety net: no FMI 3 call should reach an FMI 2 refusal).
    for phase in [
        Phase::Instantiated,
        Phase::InitializationMode,
        Phase::StepComplete,
        Phase::EventMode,
        Phase::ContinuousTimeMode,
        Phase::Terminated,
    ] {
        let fmi2 = format!("in state {};", phase.name());
        if text.contains(&fmi2) {
            text = text.replace(&fmi2, &format!("in state {};", State::of(phase).name()));
        }
    }
    if let Some(rest) = text.strip_prefix("fmi2") {
        let end = rest.find(':').unwrap_or(rest.len());
        if end > 0 && rest[..end].bytes().all(|b| b.is_ascii_alphanumeric()) {
            text = format!("{function}{}", &rest[end..]);
        }
    }
    // FMI 2's fmuGUID argument is FMI 3's instantiationToken.
    fmi3_names(&text).replace("fmuGUID", "instantiationToken")
}

/// Every other FMI 2 name in `text` (`... until fmi2Reset`, `set it before
/// fmi2ExitInitializationMode`): `fmi2` and an identifier that starts with a capital, as FMI 3
/// names it; a lone `fmi2` is kept.
fn fmi3_names(text: &str) -> String {
    const RENAMED: &[(&str, &str)] = &[
        ("SetReal", "SetFloat64"),
        ("GetReal", "GetFloat64"),
        ("SetInteger", "SetInt32"),
        ("GetInteger", "GetInt32"),
        ("Real", "Float64"),
        ("Integer", "Int32"),
        ("SetupExperiment", "EnterInitializationMode"),
        ("NewDiscreteStates", "UpdateDiscreteStates"),
        ("GetDerivatives", "GetContinuousStateDerivatives"),
        ("GetFMUstate", "GetFMUState"),
        ("SetFMUstate", "SetFMUState"),
        ("FreeFMUstate", "FreeFMUState"),
        ("SerializedFMUstateSize", "SerializedFMUStateSize"),
        ("SerializeFMUstate", "SerializeFMUState"),
        ("DeSerializeFMUstate", "DeserializeFMUState"),
        ("FMUstate", "FMUState"),
        ("Component", "Instance"),
    ];
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(at) = rest.find("fmi2") {
        out.push_str(&rest[..at]);
        let after = &rest[at + 4..];
        let end = after
            .find(|c: char| !c.is_ascii_alphanumeric())
            .unwrap_or(after.len());
        let ident = &after[..end];
        if ident.starts_with(|c: char| c.is_ascii_uppercase()) {
            let name = RENAMED
                .iter()
                .find(|(fmi2, _)| *fmi2 == ident)
                .map_or(ident, |(_, fmi3)| fmi3);
            out.push_str("fmi3");
            out.push_str(name);
        } else {
            out.push_str("fmi2");
            out.push_str(ident);
        }
        rest = &after[end..];
    }
    out.push_str(rest);
    out
}

/// An FMI 2 status as FMI 3 has it: the same numbers, and no `fmi2Pending` (the FMI 2 glue's
/// step is synchronous; anything else would be a fault, reported as an error).
pub fn status3(s: fmi2Status) -> fmi3Status {
    if (0..=4).contains(&s.0) {
        fmi3Status(s.0)
    } else {
        fmi3Status::fmi3Error
    }
}

fn failed(s: fmi3Status) -> bool {
    !matches!(s, fmi3Status::fmi3OK | fmi3Status::fmi3Warning)
}

/// One FMI 3 instance of a model: what `fmi3Instance` points to.
pub struct Instance<M: Model> {
    /// The FMI 2 instance that holds the model, its values and its FMU states.
    inner: fmi2Component,
    /// Boxed: the FMI 2 instance keeps its address as its logger's environment.
    sink: Box<Sink>,
    /// The last refusal of the FMI 3 layer (the FMI 2 glue's own are
    /// [`Component::last_error`]).
    last_error: Option<Error>,
    /// The value reference of the independent variable `time` ([`crate::time_value_reference`]).
    time_vr: u32,
    _model: PhantomData<M>,
}

impl<M: Model> Instance<M> {
    /// The FMI 2 instance underneath.
    pub fn component(&self) -> &Component<M> {
        // SAFETY: `inner` is the live instance this one created and frees.
        unsafe { &*(self.inner as *const Component<M>) }
    }

    /// The FMI 3 state.
    pub fn state(&self) -> State {
        State::of(self.component().phase())
    }

    /// Why the FMI 3 layer last refused a call (its message went to the log).
    pub fn last_error(&self) -> Option<&Error> {
        self.last_error.as_ref()
    }

    fn refuse(&mut self, function: &str, e: Error) -> fmi3Status {
        self.sink.log(
            fmi3Status::fmi3Error,
            g2::LOG_STATUS_ERROR,
            &format!("{function}: {e}"),
        );
        self.last_error = Some(e);
        fmi3Status::fmi3Error
    }
}

/// Runs `f` on the instance behind `instance` after the checks every function makes: NULL
/// (`fmi3Error`), a panic earlier (`fmi3Fatal`), the state (`fmi3Error`, logged). `f` gets the
/// FMI 2 instance underneath to call the FMI 2 glue with.
///
/// # Safety
/// `instance` must be NULL or a live instance of `M` from this glue.
pub unsafe fn with_instance<M: Model>(
    instance: fmi3Instance,
    function: &'static str,
    mask: u8,
    f: impl FnOnce(&mut Instance<M>, fmi2Component) -> fmi3Status,
) -> fmi3Status {
    if instance.is_null() {
        return fmi3Status::fmi3Error;
    }
    // SAFETY: per the contract (FMI forbids concurrent calls on one instance).
    let inst = unsafe { &mut *(instance as *mut Instance<M>) };
    if inst.component().is_fatal() {
        return fmi3Status::fmi3Fatal;
    }
    let state = inst.state();
    if state as u8 & mask == 0 {
        return inst.refuse(function, Error::NotAllowedInState { state });
    }
    inst.sink.function.set(function);
    let inner = inst.inner;
    f(inst, inner)
}

/// A function this FMU does not provide (a mode it never enters, a capability it lacks):
/// `fmi3Error` with `why` in every state.
///
/// # Safety
/// As [`with_instance`].
pub unsafe fn unsupported<M: Model>(
    instance: fmi3Instance,
    function: &'static str,
    why: &'static str,
) -> fmi3Status {
    unsafe {
        with_instance::<M>(instance, function, allowed::ANY, |inst, _| {
            inst.refuse(function, Error::Unsupported(why))
        })
    }
}

pub fn get_version() -> *const std::ffi::c_char {
    c"3.0".as_ptr()
}

/// A native directory path as the `file:` URI the FMI 2 glue decodes
/// ([`fmi2_export::resource::file_uri_to_path`]): FMI 3 passes `resourcePath` as a path, FMI 2
/// `fmuResourceLocation` as a URI. (The loader's `fmi2_loader::file_uri` is the importer's
/// encoder; this one is the exporter's, from a path it did not choose.)
pub fn path_to_file_uri(path: &str) -> String {
    let mut text = path.replace('\\', "/");
    if !text.starts_with('/') {
        text.insert(0, '/'); // Windows: C:/x -> /C:/x
    }
    let mut uri = String::from("file://");
    for b in text.bytes() {
        match b {
            b'A'..=b'Z' | b'a'..=b'z' | b'0'..=b'9' | b'-' | b'.' | b'_' | b'~' | b'/' | b':' => {
                uri.push(b as char)
            }
            _ => uri.push_str(&format!("%{b:02X}")),
        }
    }
    uri
}

/// `fmi3InstantiateCoSimulation`: NULL, with a message when there is a logger, for a wrong
/// token, an empty name, `eventModeUsed` (this FMU has no Event Mode) or intermediate
/// variables (it has no intermediate update). `earlyReturnAllowed` is accepted either way: the
/// FMU never returns early.
///
/// # Safety
/// Pointer arguments must be NULL or valid as the standard says.
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate_co_simulation<M: Model>(
    instance_name: fmi3String,
    instantiation_token: fmi3String,
    resource_path: fmi3String,
    visible: fmi3Boolean,
    logging_on: fmi3Boolean,
    event_mode_used: fmi3Boolean,
    _early_return_allowed: fmi3Boolean,
    _required_intermediate_variables: *const fmi3ValueReference,
    n_required_intermediate_variables: usize,
    instance_environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
    _intermediate_update: fmi3IntermediateUpdateCallback,
) -> fmi3Instance {
    const FUNCTION: &str = "fmi3InstantiateCoSimulation";
    let sink = Box::new(Sink {
        log: log_message,
        env: instance_environment,
        function: Cell::new(FUNCTION),
    });
    let refuse = |e: Error| {
        sink.log(
            fmi3Status::fmi3Error,
            g2::LOG_STATUS_ERROR,
            &format!("{FUNCTION}: {e}; no instance was created"),
        );
        null_mut()
    };
    if event_mode_used {
        return refuse(Error::EventModeRequested);
    }
    if n_required_intermediate_variables > 0 {
        return refuse(Error::Unsupported(
            "this FMU provides no intermediate update (providesIntermediateUpdate = false)",
        ));
    }
    unsafe {
        instantiate::<M>(
            sink,
            fmi2Type::fmi2CoSimulation,
            instance_name,
            instantiation_token,
            resource_path,
            visible,
            logging_on,
        )
    }
}

/// `fmi3InstantiateModelExchange`: an FMI 3 instance over an FMI 2 Model Exchange instance
/// (NULL, with a message, when the model has no Model Exchange, for a wrong token or an empty
/// name: the FMI 2 glue's checks).
///
/// # Safety
/// Pointer arguments must be NULL or valid as the standard says.
pub unsafe fn instantiate_model_exchange<M: Model>(
    instance_name: fmi3String,
    instantiation_token: fmi3String,
    resource_path: fmi3String,
    visible: fmi3Boolean,
    logging_on: fmi3Boolean,
    instance_environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
) -> fmi3Instance {
    let sink = Box::new(Sink {
        log: log_message,
        env: instance_environment,
        function: Cell::new("fmi3InstantiateModelExchange"),
    });
    unsafe {
        instantiate::<M>(
            sink,
            fmi2Type::fmi2ModelExchange,
            instance_name,
            instantiation_token,
            resource_path,
            visible,
            logging_on,
        )
    }
}

/// The FMI 2 instance of `fmu_type` underneath a new FMI 3 instance, logging to `sink`.
///
/// # Safety
/// Pointer arguments must be NULL or valid as the standard says.
unsafe fn instantiate<M: Model>(
    sink: Box<Sink>,
    fmu_type: fmi2Type,
    instance_name: fmi3String,
    instantiation_token: fmi3String,
    resource_path: fmi3String,
    visible: fmi3Boolean,
    logging_on: fmi3Boolean,
) -> fmi3Instance {
    let uri = if resource_path.is_null() {
        None
    } else {
        // SAFETY: a non-null resourcePath is a NUL-terminated string.
        let path = unsafe { CStr::from_ptr(resource_path) }.to_string_lossy();
        Some(CString::new(path_to_file_uri(&path)).unwrap_or_default())
    };
    // The FMI 2 glue logs through `relay`, which passes each message on to the FMI 3 logger.
    let logger = sink.log.and_then(|_| variadic_logger(relay));
    let callbacks = fmi2CallbackFunctions {
        logger,
        componentEnvironment: &*sink as *const Sink as *mut c_void,
        ..Default::default()
    };
    // SAFETY: valid arguments per the contract; the glue copies the callbacks.
    let inner = unsafe {
        g2::instantiate::<M>(
            instance_name,
            fmu_type as c_int,
            instantiation_token,
            uri.as_ref().map_or(null(), |u| u.as_ptr()),
            &callbacks,
            fmi2Boolean::from(visible),
            fmi2Boolean::from(logging_on),
        )
    };
    if inner.is_null() {
        return null_mut();
    }
    Box::into_raw(Box::new(Instance::<M> {
        inner,
        sink,
        last_error: None,
        time_vr: crate::time_value_reference(M::INFO.variables.iter().map(|v| v.value_reference)),
        _model: PhantomData,
    })) as fmi3Instance
}

/// `fmi3InstantiateScheduledExecution`: NULL, with a message to the logger. The FMI 3 archive
/// declares Co-Simulation and Model Exchange.
///
/// # Safety
/// `log_message` must be NULL or the importer's logger.
pub unsafe fn instantiate_refused(
    function: &'static str,
    interface: &'static str,
    instance_environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
) -> fmi3Instance {
    let sink = Sink {
        log: log_message,
        env: instance_environment,
        function: Cell::new(function),
    };
    sink.log(
        fmi3Status::fmi3Error,
        g2::LOG_STATUS_ERROR,
        &format!(
            "{function}: {}; no instance was created",
            Error::InterfaceNotProvided(interface)
        ),
    );
    null_mut()
}

/// `fmi3FreeInstance`: in every state; frees the FMU states the instance handed out.
///
/// # Safety
/// `instance` must be NULL or a live instance of `M`; it is invalid afterwards.
pub unsafe fn free_instance<M: Model>(instance: fmi3Instance) {
    if instance.is_null() {
        return;
    }
    // SAFETY: per the contract, from Box::into_raw in instantiate_co_simulation.
    let inst = unsafe { Box::from_raw(instance as *mut Instance<M>) };
    inst.sink.function.set("fmi3FreeInstance");
    // SAFETY: the instance's own FMI 2 instance, freed once; the sink outlives it.
    unsafe { g2::free_instance::<M>(inst.inner) };
}

/// `fmi3SetDebugLogging`.
///
/// # Safety
/// As [`with_instance`]; `categories` must hold `n` strings when non-null.
pub unsafe fn set_debug_logging<M: Model>(
    instance: fmi3Instance,
    logging_on: fmi3Boolean,
    n: usize,
    categories: *const fmi3String,
) -> fmi3Status {
    unsafe {
        with_instance::<M>(
            instance,
            "fmi3SetDebugLogging",
            allowed::SET_DEBUG_LOGGING,
            |_, c| {
                status3(g2::set_debug_logging::<M>(
                    c,
                    fmi2Boolean::from(logging_on),
                    n,
                    categories,
                ))
            },
        )
    }
}

/// `fmi3EnterInitializationMode`: the experiment (FMI 2's fmi2SetupExperiment), then
/// Initialization Mode. A refused experiment leaves the instance in Instantiated.
///
/// # Safety
/// As [`with_instance`].
pub unsafe fn enter_initialization_mode<M: Model>(
    instance: fmi3Instance,
    tolerance_defined: fmi3Boolean,
    tolerance: fmi3Float64,
    start_time: fmi3Float64,
    stop_time_defined: fmi3Boolean,
    stop_time: fmi3Float64,
) -> fmi3Status {
    unsafe {
        with_instance::<M>(
            instance,
            "fmi3EnterInitializationMode",
            allowed::ENTER_INITIALIZATION_MODE,
            |_, c| {
                let s = status3(g2::setup_experiment::<M>(
                    c,
                    fmi2Boolean::from(tolerance_defined),
                    tolerance,
                    start_time,
                    fmi2Boolean::from(stop_time_defined),
                    stop_time,
                ));
                if failed(s) {
                    return s;
                }
                status3(g2::enter_initialization_mode::<M>(c))
            },
        )
    }
}

macro_rules! delegate {
    ($(#[$doc:meta])* $name:ident, $fmi3:literal, $mask:expr, $fmi2:path) => {
        $(#[$doc])*
        ///
        /// # Safety
        /// As [`with_instance`].
        pub unsafe fn $name<M: Model>(instance: fmi3Instance) -> fmi3Status {
            unsafe { with_instance::<M>(instance, $fmi3, $mask, |_, c| status3($fmi2(c))) }
        }
    };
}

delegate!(
    /// `fmi3ExitInitializationMode`: computes the initial state and enters Step Mode
    /// (`eventModeUsed` is never true); inconsistent parameters are refused and the instance
    /// stays in Initialization Mode.
    exit_initialization_mode,
    "fmi3ExitInitializationMode",
    allowed::EXIT_INITIALIZATION_MODE,
    g2::exit_initialization_mode::<M>
);
delegate!(
    /// `fmi3Terminate`.
    terminate,
    "fmi3Terminate",
    allowed::TERMINATE,
    g2::terminate::<M>
);
delegate!(
    /// `fmi3Reset`: back to Instantiated with every start value; logging settings and the FMU
    /// states handed out stay.
    reset,
    "fmi3Reset",
    allowed::RESET,
    g2::reset::<M>
);

/// FMI 3 get/set functions take the number of values besides the number of references; with
/// scalar variables only, they must be equal.
fn check_counts(n_refs: usize, n_values: usize) -> Result<(), Error> {
    if n_refs == n_values {
        Ok(())
    } else {
        Err(Error::ValueCount { n_refs, n_values })
    }
}

/// A get or set: the number of values checked against the number of references, then `call`,
/// which reaches the FMI 2 glue (with the caller's array when the types agree, through a
/// converted copy when they do not).
///
/// # Safety
/// As [`with_instance`]; the arrays must hold their announced lengths when non-null.
unsafe fn same_type<M: Model>(
    instance: fmi3Instance,
    function: &'static str,
    mask: u8,
    n_refs: usize,
    n_values: usize,
    call: impl FnOnce(fmi2Component) -> fmi2Status,
) -> fmi3Status {
    unsafe {
        with_instance::<M>(instance, function, mask, |inst, c| {
            match check_counts(n_refs, n_values) {
                Ok(()) => status3(call(c)),
                Err(e) => inst.refuse(function, e),
            }
        })
    }
}

/// `fmi3GetFloat64`: the Reals of the model, the independent variable `time` (the current
/// time) and the event indicators the FMI 3 model description adds
/// ([`crate::event_indicator_value_reference`]: in a Model Exchange instance
/// fmi3GetEventIndicators' values, in a Co-Simulation instance those the model derives from its
/// state, wherever a get is allowed). A call without these goes to the FMI 2 glue as it is.
///
/// # Safety
/// As [`with_instance`]; the arrays must hold their announced lengths when non-null.
pub unsafe fn get_float64<M: Model>(
    instance: fmi3Instance,
    vr: *const fmi3ValueReference,
    n_refs: usize,
    values: *mut fmi3Float64,
    n_values: usize,
) -> fmi3Status {
    const FUNCTION: &str = "fmi3GetFloat64";
    unsafe {
        with_instance::<M>(instance, FUNCTION, allowed::GET, |inst, c| {
            if let Err(e) = check_counts(n_refs, n_values) {
                return inst.refuse(FUNCTION, e);
            }
            let n_z = M::ME.map_or(0, |me| me.n_event_indicators);
            let time_vr = inst.time_vr;
            let indicator = |r: u32| {
                (0..n_z).find(|k| crate::event_indicator_value_reference(time_vr, *k) == r)
            };
            let added = |r: u32| r == time_vr || indicator(r).is_some();
            if refused_before_read(vr, n_refs)
                || refused_before_read(values, n_refs)
                || !std::slice::from_raw_parts(vr, n_refs)
                    .iter()
                    .any(|r| added(*r))
            {
                return status3(g2::get_real::<M>(c, vr, n_refs, values));
            }
            // The model's Reals and the event indicators into copies, then each where it was
            // asked for: a refused call writes nothing.
            let refs = std::slice::from_raw_parts(vr, n_refs);
            let others: Vec<u32> = refs.iter().copied().filter(|r| !added(*r)).collect();
            let mut got = vec![0.0; others.len()];
            let mut status = status3(g2::get_real::<M>(
                c,
                others.as_ptr(),
                others.len(),
                got.as_mut_ptr(),
            ));
            if failed(status) {
                return status;
            }
            let mut z = vec![0.0; n_z];
            if refs.iter().any(|r| indicator(*r).is_some()) {
                let s = status3(fmi2_export::me::get_event_indicator_variables::<M>(
                    c,
                    z.as_mut_ptr(),
                    n_z,
                ));
                if failed(s) {
                    return s;
                }
                status = fmi3Status(status.0.max(s.0));
            }
            let time = inst.component().time();
            let out = std::slice::from_raw_parts_mut(values, n_refs);
            let mut got = got.into_iter();
            for (o, r) in out.iter_mut().zip(refs) {
                *o = if *r == time_vr {
                    time
                } else if let Some(k) = indicator(*r) {
                    z[k]
                } else {
                    got.next().unwrap_or(f64::NAN)
                };
            }
            status
        })
    }
}

/// `fmi3SetFloat64`: the FMI 2 glue's checks and input policy.
///
/// # Safety
/// As [`with_instance`]; the arrays must hold their announced lengths when non-null.
pub unsafe fn set_float64<M: Model>(
    instance: fmi3Instance,
    vr: *const fmi3ValueReference,
    n_refs: usize,
    values: *const fmi3Float64,
    n_values: usize,
) -> fmi3Status {
    const FUNCTION: &str = "fmi3SetFloat64";
    unsafe {
        with_instance::<M>(instance, FUNCTION, allowed::SET, |inst, c| {
            if let Err(e) = check_counts(n_refs, n_values) {
                return inst.refuse(FUNCTION, e);
            }
            if !refused_before_read(vr, n_refs)
                && std::slice::from_raw_parts(vr, n_refs).contains(&inst.time_vr)
            {
                return inst.refuse(FUNCTION, Error::TimeNotSettable);
            }
            status3(g2::set_real::<M>(c, vr, n_refs, values))
        })
    }
}

/// `fmi3GetInt32` (and `fmi3GetInt64`, through [`get_int64`]): the Integers of the model (FMI
/// 2 Integer, and Enumerations, which FMI 2 stores with them).
///
/// # Safety
/// As [`with_instance`]; the arrays must hold their announced lengths when non-null.
pub unsafe fn get_int32<M: Model>(
    instance: fmi3Instance,
    vr: *const fmi3ValueReference,
    n_refs: usize,
    values: *mut fmi3Int32,
    n_values: usize,
) -> fmi3Status {
    unsafe {
        same_type::<M>(
            instance,
            "fmi3GetInt32",
            allowed::GET,
            n_refs,
            n_values,
            |c| g2::get_integer::<M>(c, vr, n_refs, values),
        )
    }
}

/// `fmi3SetInt32`.
///
/// # Safety
/// As [`with_instance`]; the arrays must hold their announced lengths when non-null.
pub unsafe fn set_int32<M: Model>(
    instance: fmi3Instance,
    vr: *const fmi3ValueReference,
    n_refs: usize,
    values: *const fmi3Int32,
    n_values: usize,
) -> fmi3Status {
    unsafe {
        same_type::<M>(
            instance,
            "fmi3SetInt32",
            allowed::SET,
            n_refs,
            n_values,
            |c| g2::set_integer::<M>(c, vr, n_refs, values),
        )
    }
}

/// `fmi3GetString`: the pointers stay valid until the next fmi3GetString on the instance.
///
/// # Safety
/// As [`with_instance`]; the arrays must hold their announced lengths when non-null.
pub unsafe fn get_string<M: Model>(
    instance: fmi3Instance,
    vr: *const fmi3ValueReference,
    n_refs: usize,
    values: *mut fmi3String,
    n_values: usize,
) -> fmi3Status {
    unsafe {
        same_type::<M>(
            instance,
            "fmi3GetString",
            allowed::GET,
            n_refs,
            n_values,
            |c| g2::get_string::<M>(c, vr, n_refs, values),
        )
    }
}

/// `fmi3SetString`.
///
/// # Safety
/// As [`with_instance`]; the arrays must hold their announced lengths when non-null, each a
/// NUL-terminated string.
pub unsafe fn set_string<M: Model>(
    instance: fmi3Instance,
    vr: *const fmi3ValueReference,
    n_refs: usize,
    values: *const fmi3String,
    n_values: usize,
) -> fmi3Status {
    unsafe {
        same_type::<M>(
            instance,
            "fmi3SetString",
            allowed::SET,
            n_refs,
            n_values,
            |c| g2::set_string::<M>(c, vr, n_refs, values),
        )
    }
}

/// Whether the FMI 2 glue can refuse an array of `n` at `p` before reading it (empty, NULL, or
/// more than it ever reads): then the converting functions pass it on without converting.
fn refused_before_read<T>(p: *const T, n: usize) -> bool {
    n == 0 || p.is_null() || n > MAX_NVR
}

/// The values of an FMI 2 getter `get`, each converted by `convert` into the FMI 3 array
/// `values`: read into a buffer first, and written only when the read succeeds. A call refused
/// before it reads (no values, a null array, too many) goes to `get` with a null array, so that
/// the FMI 2 glue refuses it and nothing is written.
///
/// # Safety
/// `vr` and `values` must hold `n_refs` elements when non-null; `get` is a getter of the FMI 2
/// glue (with its own safety contract on `c` and `vr`).
unsafe fn get_converted<T: Copy + Default, U>(
    c: fmi2Component,
    vr: *const fmi3ValueReference,
    n_refs: usize,
    values: *mut U,
    get: unsafe fn(fmi2Component, *const fmi2ValueReference, usize, *mut T) -> fmi2Status,
    convert: impl Fn(T) -> U,
) -> fmi2Status {
    unsafe {
        if refused_before_read(values, n_refs) {
            return get(c, vr, n_refs, null_mut());
        }
        let mut buf = vec![T::default(); n_refs];
        let s = get(c, vr, n_refs, buf.as_mut_ptr());
        if !failed(status3(s)) {
            let out = std::slice::from_raw_parts_mut(values, n_refs);
            for (o, i) in out.iter_mut().zip(&buf) {
                *o = convert(*i);
            }
        }
        s
    }
}

/// `fmi3GetBoolean`: read as FMI 2 `int`s, written as C `bool`s; nothing is written when the
/// call is refused.
///
/// # Safety
/// As [`with_instance`]; the arrays must hold their announced lengths when non-null.
pub unsafe fn get_boolean<M: Model>(
    instance: fmi3Instance,
    vr: *const fmi3ValueReference,
    n_refs: usize,
    values: *mut fmi3Boolean,
    n_values: usize,
) -> fmi3Status {
    unsafe {
        same_type::<M>(
            instance,
            "fmi3GetBoolean",
            allowed::GET,
            n_refs,
            n_values,
            |c| {
                get_converted(c, vr, n_refs, values, g2::get_boolean::<M>, |i| {
                    i != fmi2False
                })
            },
        )
    }
}

/// `fmi3SetBoolean`.
///
/// # Safety
/// As [`with_instance`]; the arrays must hold their announced lengths when non-null.
pub unsafe fn set_boolean<M: Model>(
    instance: fmi3Instance,
    vr: *const fmi3ValueReference,
    n_refs: usize,
    values: *const fmi3Boolean,
    n_values: usize,
) -> fmi3Status {
    unsafe {
        same_type::<M>(
            instance,
            "fmi3SetBoolean",
            allowed::SET,
            n_refs,
            n_values,
            |c| {
                if refused_before_read(values, n_refs) {
                    return g2::set_boolean::<M>(c, vr, n_refs, null());
                }
                let ints: Vec<fmi2Boolean> = std::slice::from_raw_parts(values, n_refs)
                    .iter()
                    .map(|b| fmi2Boolean::from(*b))
                    .collect();
                g2::set_boolean::<M>(c, vr, n_refs, ints.as_ptr())
            },
        )
    }
}

/// `fmi3GetInt64`: the Integers and Enumerations (FMI 3 reads Enumerations as Int64).
///
/// # Safety
/// As [`with_instance`]; the arrays must hold their announced lengths when non-null.
pub unsafe fn get_int64<M: Model>(
    instance: fmi3Instance,
    vr: *const fmi3ValueReference,
    n_refs: usize,
    values: *mut fmi3Int64,
    n_values: usize,
) -> fmi3Status {
    unsafe {
        same_type::<M>(
            instance,
            "fmi3GetInt64",
            allowed::GET,
            n_refs,
            n_values,
            |c| get_converted(c, vr, n_refs, values, g2::get_integer::<M>, i64::from),
        )
    }
}

/// `fmi3SetInt64`: a value outside the 32-bit range of the model's Integers is refused.
///
/// # Safety
/// As [`with_instance`]; the arrays must hold their announced lengths when non-null.
pub unsafe fn set_int64<M: Model>(
    instance: fmi3Instance,
    vr: *const fmi3ValueReference,
    n_refs: usize,
    values: *const fmi3Int64,
    n_values: usize,
) -> fmi3Status {
    const FUNCTION: &str = "fmi3SetInt64";
    unsafe {
        with_instance::<M>(instance, FUNCTION, allowed::SET, |inst, c| {
            if let Err(e) = check_counts(n_refs, n_values) {
                return inst.refuse(FUNCTION, e);
            }
            if refused_before_read(values, n_refs) {
                return status3(g2::set_integer::<M>(c, vr, n_refs, null()));
            }
            let mut ints = Vec::with_capacity(n_refs);
            for (k, x) in std::slice::from_raw_parts(values, n_refs)
                .iter()
                .enumerate()
            {
                match i32::try_from(*x) {
                    Ok(i) => ints.push(i),
                    Err(_) => {
                        return inst.refuse(FUNCTION, Error::Int64OutOfRange { k, value: *x });
                    }
                }
            }
            status3(g2::set_integer::<M>(c, vr, n_refs, ints.as_ptr()))
        })
    }
}

/// A get or set of a type the model has no variable of (FMI 3's Float32, Int8, ..., Binary):
/// `fmi3OK` for no references, else `fmi3Error` naming the first.
///
/// # Safety
/// As [`with_instance`]; `vr` must hold `n_refs` references when non-null.
pub unsafe fn no_variables_of_type<M: Model>(
    instance: fmi3Instance,
    function: &'static str,
    mask: u8,
    type_name: &'static str,
    vr: *const fmi3ValueReference,
    n_refs: usize,
) -> fmi3Status {
    unsafe {
        with_instance::<M>(instance, function, mask, |inst, _| {
            if n_refs == 0 {
                return fmi3Status::fmi3OK;
            }
            let first = if vr.is_null() { None } else { Some(*vr) };
            inst.refuse(
                function,
                Error::NoVariableOfType {
                    type_name,
                    vr: first,
                },
            )
        })
    }
}

/// `fmi3DoStep`: synchronous, the inputs held over the step. The FMU never needs event
/// handling, never asks to terminate, never returns early; `lastSuccessfulTime` is the time
/// reached (the current time when the step was refused).
///
/// # Safety
/// As [`with_instance`]; the output pointers must be NULL or writable.
#[allow(clippy::too_many_arguments)]
pub unsafe fn do_step<M: Model>(
    instance: fmi3Instance,
    current_communication_point: fmi3Float64,
    communication_step_size: fmi3Float64,
    no_set_fmu_state_prior_to_current_point: fmi3Boolean,
    event_handling_needed: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
    early_return: *mut fmi3Boolean,
    last_successful_time: *mut fmi3Float64,
) -> fmi3Status {
    unsafe {
        with_instance::<M>(instance, "fmi3DoStep", allowed::DO_STEP, |inst, c| {
            let s = status3(g2::do_step::<M>(
                c,
                current_communication_point,
                communication_step_size,
                fmi2Boolean::from(no_set_fmu_state_prior_to_current_point),
            ));
            for flag in [event_handling_needed, terminate_simulation, early_return] {
                if !flag.is_null() {
                    *flag = false;
                }
            }
            if !last_successful_time.is_null() {
                *last_successful_time = inst.component().time();
            }
            s
        })
    }
}

/// `fmi3GetFMUState`.
///
/// # Safety
/// As [`with_instance`]; `state` must be NULL or point to a writable `fmi3FMUState`.
pub unsafe fn get_fmu_state<M: Model>(
    instance: fmi3Instance,
    state: *mut fmi3FMUState,
) -> fmi3Status {
    unsafe {
        with_instance::<M>(instance, "fmi3GetFMUState", allowed::FMU_STATE, |_, c| {
            status3(g2::get_fmu_state::<M>(c, state))
        })
    }
}

/// `fmi3SetFMUState`.
///
/// # Safety
/// As [`with_instance`].
pub unsafe fn set_fmu_state<M: Model>(instance: fmi3Instance, state: fmi3FMUState) -> fmi3Status {
    unsafe {
        with_instance::<M>(instance, "fmi3SetFMUState", allowed::FMU_STATE, |_, c| {
            status3(g2::set_fmu_state::<M>(c, state))
        })
    }
}

/// `fmi3FreeFMUState`.
///
/// # Safety
/// As [`with_instance`]; `state` must be NULL or point to a writable `fmi3FMUState`.
pub unsafe fn free_fmu_state<M: Model>(
    instance: fmi3Instance,
    state: *mut fmi3FMUState,
) -> fmi3Status {
    unsafe {
        with_instance::<M>(instance, "fmi3FreeFMUState", allowed::FMU_STATE, |_, c| {
            status3(g2::free_fmu_state::<M>(c, state))
        })
    }
}

/// `fmi3SerializedFMUStateSize`.
///
/// # Safety
/// As [`with_instance`]; `size` must be NULL or writable.
pub unsafe fn serialized_fmu_state_size<M: Model>(
    instance: fmi3Instance,
    state: fmi3FMUState,
    size: *mut usize,
) -> fmi3Status {
    unsafe {
        with_instance::<M>(
            instance,
            "fmi3SerializedFMUStateSize",
            allowed::FMU_STATE,
            |_, c| status3(g2::serialized_fmu_state_size::<M>(c, state, size)),
        )
    }
}

/// `fmi3SerializeFMUState`: the FMI 2 glue's bytes (the same in both versions).
///
/// # Safety
/// As [`with_instance`]; `bytes` must hold `size` writable bytes when non-null.
pub unsafe fn serialize_fmu_state<M: Model>(
    instance: fmi3Instance,
    state: fmi3FMUState,
    bytes: *mut fmi3Byte,
    size: usize,
) -> fmi3Status {
    unsafe {
        with_instance::<M>(
            instance,
            "fmi3SerializeFMUState",
            allowed::FMU_STATE,
            |_, c| status3(g2::serialize_fmu_state::<M>(c, state, bytes.cast(), size)),
        )
    }
}

/// `fmi3DeserializeFMUState`: refuses bytes that are not a complete, intact, possible state of
/// this model.
///
/// # Safety
/// As [`with_instance`]; `bytes` must hold `size` readable bytes when non-null; `state` must
/// be NULL or point to a writable `fmi3FMUState`.
pub unsafe fn deserialize_fmu_state<M: Model>(
    instance: fmi3Instance,
    bytes: *const fmi3Byte,
    size: usize,
    state: *mut fmi3FMUState,
) -> fmi3Status {
    unsafe {
        with_instance::<M>(
            instance,
            "fmi3DeserializeFMUState",
            allowed::FMU_STATE,
            |_, c| status3(g2::deserialize_fmu_state::<M>(c, bytes.cast(), size, state)),
        )
    }
}

/// `fmi3GetDirectionalDerivative`: `sensitivity = J seed` for output unknowns and input knowns
/// (scalars: `nSeed = nKnowns`, `nSensitivity = nUnknowns`).
///
/// # Safety
/// As [`with_instance`]; the arrays must hold their announced lengths when non-null.
#[allow(clippy::too_many_arguments)]
pub unsafe fn get_directional_derivative<M: Model>(
    instance: fmi3Instance,
    unknowns: *const fmi3ValueReference,
    n_unknowns: usize,
    knowns: *const fmi3ValueReference,
    n_knowns: usize,
    seed: *const fmi3Float64,
    n_seed: usize,
    sensitivity: *mut fmi3Float64,
    n_sensitivity: usize,
) -> fmi3Status {
    const FUNCTION: &str = "fmi3GetDirectionalDerivative";
    unsafe {
        with_instance::<M>(
            instance,
            FUNCTION,
            allowed::DIRECTIONAL_DERIVATIVE,
            |inst, c| {
                if let Err(e) = check_counts(n_knowns, n_seed)
                    .and_then(|()| check_counts(n_unknowns, n_sensitivity))
                {
                    return inst.refuse(FUNCTION, e);
                }
                status3(g2::get_directional_derivative::<M>(
                    c,
                    unknowns,
                    n_unknowns,
                    knowns,
                    n_knowns,
                    seed,
                    sensitivity,
                ))
            },
        )
    }
}

/// `fmi3EnterEventMode`: from Continuous-Time Mode (or Event Mode, as the FMI 2 glue allows).
///
/// # Safety
/// As [`with_instance`].
pub unsafe fn enter_event_mode<M: Model>(instance: fmi3Instance) -> fmi3Status {
    unsafe {
        with_instance::<M>(
            instance,
            "fmi3EnterEventMode",
            allowed::ENTER_EVENT_MODE,
            |_, c| status3(fmi2_export::me::enter_event_mode::<M>(c)),
        )
    }
}

/// `fmi3UpdateDiscreteStates`: one event update of the FMI 2 glue (fmi2NewDiscreteStates), its
/// `fmi2EventInfo` spread over the out arguments (each may be NULL); nothing is written when
/// the update is refused.
///
/// # Safety
/// As [`with_instance`]; the out arguments must be NULL or writable.
#[allow(clippy::too_many_arguments)]
pub unsafe fn update_discrete_states<M: Model>(
    instance: fmi3Instance,
    discrete_states_need_update: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
    nominals_of_continuous_states_changed: *mut fmi3Boolean,
    values_of_continuous_states_changed: *mut fmi3Boolean,
    next_event_time_defined: *mut fmi3Boolean,
    next_event_time: *mut fmi3Float64,
) -> fmi3Status {
    unsafe {
        with_instance::<M>(
            instance,
            "fmi3UpdateDiscreteStates",
            allowed::UPDATE_DISCRETE_STATES,
            |_, c| {
                let mut info = fmi2EventInfo::default();
                let s = status3(fmi2_export::me::new_discrete_states::<M>(c, &mut info));
                if failed(s) {
                    return s;
                }
                let out = |p: *mut fmi3Boolean, b: fmi2Boolean| {
                    if !p.is_null() {
                        *p = b != fmi2False;
                    }
                };
                out(discrete_states_need_update, info.newDiscreteStatesNeeded);
                out(terminate_simulation, info.terminateSimulation);
                out(
                    nominals_of_continuous_states_changed,
                    info.nominalsOfContinuousStatesChanged,
                );
                out(
                    values_of_continuous_states_changed,
                    info.valuesOfContinuousStatesChanged,
                );
                out(next_event_time_defined, info.nextEventTimeDefined);
                if !next_event_time.is_null() {
                    *next_event_time = info.nextEventTime;
                }
                s
            },
        )
    }
}

/// `fmi3EnterContinuousTimeMode`.
///
/// # Safety
/// As [`with_instance`].
pub unsafe fn enter_continuous_time_mode<M: Model>(instance: fmi3Instance) -> fmi3Status {
    unsafe {
        with_instance::<M>(
            instance,
            "fmi3EnterContinuousTimeMode",
            allowed::ENTER_CONTINUOUS_TIME_MODE,
            |_, c| status3(fmi2_export::me::enter_continuous_time_mode::<M>(c)),
        )
    }
}

/// `fmi3CompletedIntegratorStep`: the flags as the FMI 2 glue sets them (the model has no step
/// events); both must be non-NULL.
///
/// # Safety
/// As [`with_instance`]; the flags must be NULL or writable.
pub unsafe fn completed_integrator_step<M: Model>(
    instance: fmi3Instance,
    no_set_fmu_state_prior_to_current_point: fmi3Boolean,
    enter_event_mode: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
) -> fmi3Status {
    unsafe {
        with_instance::<M>(
            instance,
            "fmi3CompletedIntegratorStep",
            allowed::COMPLETED_INTEGRATOR_STEP,
            |_, c| {
                let (mut enter, mut terminate) = (fmi2False, fmi2False);
                let s = status3(fmi2_export::me::completed_integrator_step::<M>(
                    c,
                    fmi2Boolean::from(no_set_fmu_state_prior_to_current_point),
                    if enter_event_mode.is_null() {
                        null_mut()
                    } else {
                        &mut enter
                    },
                    if terminate_simulation.is_null() {
                        null_mut()
                    } else {
                        &mut terminate
                    },
                ));
                if !failed(s) {
                    *enter_event_mode = enter != fmi2False;
                    *terminate_simulation = terminate != fmi2False;
                }
                s
            },
        )
    }
}

/// `fmi3SetTime`.
///
/// # Safety
/// As [`with_instance`].
pub unsafe fn set_time<M: Model>(instance: fmi3Instance, time: fmi3Float64) -> fmi3Status {
    unsafe {
        with_instance::<M>(instance, "fmi3SetTime", allowed::SET_TIME, |_, c| {
            status3(fmi2_export::me::set_time::<M>(c, time))
        })
    }
}

/// `fmi3SetContinuousStates`: all finite, or nothing is set.
///
/// # Safety
/// As [`with_instance`]; `x` must hold `nx` values when non-null.
pub unsafe fn set_continuous_states<M: Model>(
    instance: fmi3Instance,
    x: *const fmi3Float64,
    nx: usize,
) -> fmi3Status {
    unsafe {
        with_instance::<M>(
            instance,
            "fmi3SetContinuousStates",
            allowed::SET_CONTINUOUS_STATES,
            |_, c| status3(fmi2_export::me::set_continuous_states::<M>(c, x, nx)),
        )
    }
}

/// The getters of Model Exchange, each the FMI 2 glue's (the same types, the same lengths).
macro_rules! me_getter {
    ($(#[$doc:meta])* $name:ident, $fmi3:literal, $fmi2:path) => {
        $(#[$doc])*
        ///
        /// # Safety
        /// As [`with_instance`]; the array must hold `n` writable values when non-null.
        pub unsafe fn $name<M: Model>(
            instance: fmi3Instance,
            out: *mut fmi3Float64,
            n: usize,
        ) -> fmi3Status {
            unsafe {
                with_instance::<M>(instance, $fmi3, allowed::GET_ME, |_, c| {
                    status3($fmi2(c, out, n))
                })
            }
        }
    };
}

me_getter!(
    /// `fmi3GetContinuousStates`.
    get_continuous_states,
    "fmi3GetContinuousStates",
    fmi2_export::me::get_continuous_states::<M>
);
me_getter!(
    /// `fmi3GetContinuousStateDerivatives` (FMI 2's fmi2GetDerivatives).
    get_continuous_state_derivatives,
    "fmi3GetContinuousStateDerivatives",
    fmi2_export::me::get_derivatives::<M>
);
me_getter!(
    /// `fmi3GetEventIndicators`.
    get_event_indicators,
    "fmi3GetEventIndicators",
    fmi2_export::me::get_event_indicators::<M>
);
me_getter!(
    /// `fmi3GetNominalsOfContinuousStates`.
    get_nominals_of_continuous_states,
    "fmi3GetNominalsOfContinuousStates",
    fmi2_export::me::get_nominals_of_continuous_states::<M>
);

/// `fmi3GetNumberOfContinuousStates` and `fmi3GetNumberOfEventIndicators`: the model's
/// numbers, for a Model Exchange instance only.
///
/// # Safety
/// As [`with_instance`]; `n` must be NULL or writable.
unsafe fn get_number<M: Model>(
    instance: fmi3Instance,
    function: &'static str,
    n: *mut usize,
    pick: fn(&fmi2_export::table::MeInfo) -> usize,
) -> fmi3Status {
    unsafe {
        with_instance::<M>(instance, function, allowed::GET_NUMBER, |inst, _| {
            let me = match M::ME {
                Some(me) if inst.component().is_model_exchange() => me,
                _ => {
                    return inst.refuse(function, Error::NotModelExchange);
                }
            };
            if n.is_null() {
                return inst.refuse(function, Error::NullArgument("the out argument"));
            }
            *n = pick(me);
            fmi3Status::fmi3OK
        })
    }
}

/// `fmi3GetNumberOfContinuousStates`.
///
/// # Safety
/// As [`get_number`].
pub unsafe fn get_number_of_continuous_states<M: Model>(
    instance: fmi3Instance,
    n: *mut usize,
) -> fmi3Status {
    unsafe {
        get_number::<M>(instance, "fmi3GetNumberOfContinuousStates", n, |me| {
            me.states.len()
        })
    }
}

/// `fmi3GetNumberOfEventIndicators`.
///
/// # Safety
/// As [`get_number`].
pub unsafe fn get_number_of_event_indicators<M: Model>(
    instance: fmi3Instance,
    n: *mut usize,
) -> fmi3Status {
    unsafe {
        get_number::<M>(instance, "fmi3GetNumberOfEventIndicators", n, |me| {
            me.n_event_indicators
        })
    }
}
