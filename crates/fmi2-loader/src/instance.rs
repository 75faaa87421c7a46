//! A Co-Simulation instance: the safe, `Result`-returning API over one `fmi2Component`.
//!
//! # Ownership and threads
//! The component lives in a `Core` behind `Arc<Mutex<..>>`, shared by the [`Instance`] and
//! every [`FmuState`] taken from it: a state can only be freed through its instance, so the
//! component is freed (`fmi2FreeInstance`) when the instance *and* all its states are gone. The
//! core holds an `Arc` to the library (the code outlives the instance) and to the
//! [`CallbackEnvironment`] (the logger's sink outlives `fmi2FreeInstance`, during which the FMU
//! may still log). Every call into the FMU holds the core's lock, so no two calls into one
//! component ever overlap, even when a state is dropped on another thread; the one exception is
//! a call of the instance while no [`FmuState`] exists, which needs no lock (see `call_raw`).
//!
//! `Instance` and `FmuState` are `Send` and `Sync`. `Send` assumes what FMI 2.0 masters
//! (fmpy, ...) assume: an instance has no affinity to the thread that created it. Different
//! instances of one FMU may run on different threads at the same time; an FMU that cannot allow
//! this must declare `canBeInstantiatedOnlyOncePerProcess`, which is enforced (per loaded
//! library).

use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::ptr::NonNull;
use std::sync::atomic::{Ordering, fence};
use std::sync::{Arc, Mutex, MutexGuard};

use fmi2_sys::*;

use super::error::{Error, FmiError};
use super::functions::{Fmi2Functions, Fmi2MeFunctions};
use super::library::Library;
use super::logger::{CallbackEnvironment, LogMessage};
use fmi2_schema::{ModelDescription, Value, VariableType};

struct Core {
    component: NonNull<c_void>,
    lib: Arc<Library>,
    /// Dropped after `fmi2FreeInstance` returned (field drops follow `Drop::drop`).
    _env: Arc<CallbackEnvironment>,
}

// SAFETY: the component pointer is only dereferenced by the FMU, and only while the core's
// mutex is held; FMI 2.0 instances have no thread affinity (module documentation).
unsafe impl Send for Core {}

impl Drop for Core {
    fn drop(&mut self) {
        if !self.lib.is_fatal() {
            // SAFETY: the component came from fmi2Instantiate of this library, is freed once
            // (here), and no state or call can use it afterwards (they hold this core).
            unsafe { (self.lib.functions.fmi2FreeInstance)(self.component.as_ptr()) };
        }
        self.lib.live_instances.fetch_sub(1, Ordering::SeqCst);
    }
}

type Shared = Arc<Mutex<Core>>;

fn lock(core: &Shared) -> MutexGuard<'_, Core> {
    // A panic in our code while holding the lock leaves no broken invariant in `Core`.
    core.lock().unwrap_or_else(|e| e.into_inner())
}

/// How a `fmi2DoStep` ended, when it did not fail.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StepOutcome {
    /// `fmi2OK` or `fmi2Warning`: the step was completed.
    Completed,
    /// `fmi2Discard`: the step was not (fully) completed; ask
    /// [`Instance::get_real_status`]`(fmi2LastSuccessfulTime)` and
    /// [`Instance::get_boolean_status`]`(fmi2Terminated)`.
    Discarded,
    /// `fmi2Pending`: asynchronous step still running (only if `canRunAsynchronuously`).
    Pending,
}

/// What `fmi2NewDiscreteStates` reports (`fmi2EventInfo`), with the booleans as `bool` and the
/// next event time as an `Option`.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct EventInfo {
    pub new_discrete_states_needed: bool,
    pub terminate_simulation: bool,
    pub nominals_of_continuous_states_changed: bool,
    pub values_of_continuous_states_changed: bool,
    /// `Some(nextEventTime)` when `nextEventTimeDefined`.
    pub next_event_time: Option<f64>,
}

impl From<fmi2EventInfo> for EventInfo {
    fn from(e: fmi2EventInfo) -> EventInfo {
        EventInfo {
            new_discrete_states_needed: e.newDiscreteStatesNeeded != fmi2False,
            terminate_simulation: e.terminateSimulation != fmi2False,
            nominals_of_continuous_states_changed: e.nominalsOfContinuousStatesChanged != fmi2False,
            values_of_continuous_states_changed: e.valuesOfContinuousStatesChanged != fmi2False,
            next_event_time: (e.nextEventTimeDefined != fmi2False).then_some(e.nextEventTime),
        }
    }
}

/// What `fmi2CompletedIntegratorStep` reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct StepEvent {
    /// `enterEventMode`: the FMU asks for an event (a step event) now.
    pub enter_event_mode: bool,
    /// `terminateSimulation`.
    pub terminate_simulation: bool,
}

/// One FMI 2.0 instance, Co-Simulation ([`Fmu::instantiate`](crate::Fmu::instantiate)) or Model
/// Exchange ([`Fmu::instantiate_model_exchange`](crate::Fmu::instantiate_model_exchange)). Dropping it frees the instance (once its
/// [`FmuState`]s are gone too).
pub struct Instance {
    core: Shared,
    /// The core's component and library, for the calls that need no lock (`call_raw`).
    direct: Direct,
    env: Arc<CallbackEnvironment>,
    md: Arc<ModelDescription>,
    name: String,
    /// The interface it was instantiated for.
    fmu_type: fmi2Type,
}

impl std::fmt::Debug for Instance {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Instance")
            .field("name", &self.name)
            .finish_non_exhaustive()
    }
}

/// What [`Instance`] keeps of its core to call the FMU without taking the core's lock.
struct Direct {
    component: NonNull<c_void>,
    lib: Arc<Library>,
}

// SAFETY: as for `Core`: the pointer is only passed to the FMU, by `Instance::call_raw` through
// `&mut Instance` and only while no other thread can call into the component.
unsafe impl Send for Direct {}
// SAFETY: `&Direct` is never used to call the FMU (`call_raw` takes `&mut Instance`).
unsafe impl Sync for Direct {}

/// A saved FMU state (`fmi2FMUstate`), freed with `fmi2FreeFMUstate` through its instance
/// when dropped.
pub struct FmuState {
    core: Shared,
    state: fmi2FMUstate,
}

// SAFETY: the state pointer is only passed to the FMU while the owning core's mutex is held.
unsafe impl Send for FmuState {}
// SAFETY: `&FmuState` gives no access to the pointer except through the core's mutex.
unsafe impl Sync for FmuState {}

impl std::fmt::Debug for FmuState {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FmuState")
            .field("state", &self.state)
            .finish()
    }
}

impl Drop for FmuState {
    fn drop(&mut self) {
        let core = lock(&self.core);
        if !core.lib.is_fatal() && !self.state.is_null() && core.lib.provides("fmi2FreeFMUstate") {
            // SAFETY: the state was returned by this component's fmi2GetFMUstate or
            // fmi2DeSerializeFMUstate and is freed once; the component is alive (we hold it).
            // A failure cannot be reported from drop; the FMU has logged it.
            unsafe {
                (core.lib.functions.fmi2FreeFMUstate)(core.component.as_ptr(), &mut self.state)
            };
        }
    }
}

/// Calls `f` on `component` (the caller holds the core's lock, or needs none) unless an earlier
/// call was fatal: the status (an out-of-range one from a misbehaving FMU counts as fatal) and
/// the log position before the call.
fn call_component(
    lib: &Library,
    component: NonNull<c_void>,
    env: &CallbackEnvironment,
    f: impl FnOnce(&Fmi2Functions, fmi2Component) -> fmi2Status,
) -> Result<(fmi2Status, u64), Error> {
    if lib.is_fatal() {
        return Err(Error::FatalEarlier);
    }
    let seq = env.next_seq();
    let status = f(&lib.functions, component.as_ptr()).normalized();
    if status == fmi2Status::fmi2Fatal {
        lib.fatal.store(true, Ordering::SeqCst);
    }
    Ok((status, seq))
}

/// The type of the Model Exchange functions that fill an array of reals (`fmi2GetDerivatives`
/// and three others).
type GetRealsFn = unsafe extern "C" fn(fmi2Component, *mut fmi2Real, usize) -> fmi2Status;

fn fmi_bool(b: bool) -> fmi2Boolean {
    if b { fmi2True } else { fmi2False }
}

pub(crate) fn c_string(s: &str) -> Result<CString, Error> {
    CString::new(s).map_err(|_| Error::Nul(s.to_owned()))
}

/// Strings as C strings, and their pointers, valid while this lives.
pub(crate) struct CStrings {
    _owned: Vec<CString>,
    pub(crate) pointers: Vec<*const c_char>,
}

impl CStrings {
    /// [`Error::Nul`] for the first string with a NUL byte.
    pub(crate) fn new<S: AsRef<str>>(strings: &[S]) -> Result<CStrings, Error> {
        let owned = strings
            .iter()
            .map(|s| c_string(s.as_ref()))
            .collect::<Result<Vec<_>, _>>()?;
        // A `CString`'s buffer does not move with it: the pointers stay valid in the struct.
        let pointers = owned.iter().map(|s| s.as_ptr()).collect();
        Ok(CStrings {
            _owned: owned,
            pointers,
        })
    }
}

/// [`Error::LengthMismatch`] unless `function` is given as many values as value references.
pub(crate) fn check_lengths(
    function: &'static str,
    references: usize,
    values: usize,
) -> Result<(), Error> {
    if references == values {
        Ok(())
    } else {
        Err(Error::LengthMismatch {
            function,
            references,
            values,
        })
    }
}

/// A string that `function` of the FMU returned, copied; NULL is [`Error::NullFromFmu`].
///
/// # Safety
/// `p` is NULL or a NUL-terminated string, valid during the call.
pub(crate) unsafe fn copy_string(
    function: &'static str,
    p: *const c_char,
) -> Result<String, Error> {
    if p.is_null() {
        return Err(Error::NullFromFmu {
            function,
            what: "string",
        });
    }
    // SAFETY: by the caller's contract.
    Ok(unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
}

impl Instance {
    /// `fmi2Instantiate` of the library's `fmu_type` interface (the caller checked that the
    /// FMU has it), with `resource_uri` as the resource location.
    pub(crate) fn new(
        lib: Arc<Library>,
        md: Arc<ModelDescription>,
        resource_uri: &str,
        instance_name: &str,
        fmu_type: fmi2Type,
        visible: bool,
        logging_on: bool,
    ) -> Result<Instance, Error> {
        if lib.is_fatal() {
            return Err(Error::FatalEarlier);
        }
        let c_name = c_string(instance_name)?;
        let guid = c_string(&md.guid)?;
        let uri = c_string(resource_uri)?;
        let once = match fmu_type {
            fmi2Type::fmi2ModelExchange => md
                .model_exchange
                .as_ref()
                .is_some_and(|m| m.can_be_instantiated_only_once_per_process),
            fmi2Type::fmi2CoSimulation => md
                .co_simulation
                .as_ref()
                .is_some_and(|c| c.can_be_instantiated_only_once_per_process),
        };
        let previous = lib.live_instances.fetch_add(1, Ordering::SeqCst);
        if once && previous > 0 {
            lib.live_instances.fetch_sub(1, Ordering::SeqCst);
            return Err(Error::AlreadyInstantiated);
        }
        let env = CallbackEnvironment::new();
        // SAFETY: all strings are NUL-terminated and live during the call (the FMU copies what
        // it keeps); the callback struct lives in `env`, which the core keeps until after
        // fmi2FreeInstance.
        let component = unsafe {
            (lib.functions.fmi2Instantiate)(
                c_name.as_ptr(),
                fmu_type,
                guid.as_ptr(),
                uri.as_ptr(),
                env.callbacks(),
                fmi_bool(visible),
                fmi_bool(logging_on),
            )
        };
        let Some(component) = NonNull::new(component) else {
            lib.live_instances.fetch_sub(1, Ordering::SeqCst);
            return Err(Error::InstantiateFailed {
                instance_name: instance_name.to_owned(),
                log: env.take_messages(),
            });
        };
        let direct = Direct {
            component,
            lib: lib.clone(),
        };
        let core = Core {
            component,
            lib,
            _env: env.clone(),
        };
        Ok(Instance {
            core: Arc::new(Mutex::new(core)),
            direct,
            env,
            md,
            name: instance_name.to_owned(),
            fmu_type,
        })
    }

    /// The interface this instance was instantiated for.
    pub fn fmu_type(&self) -> fmi2Type {
        self.fmu_type
    }

    pub fn name(&self) -> &str {
        &self.name
    }

    pub fn model_description(&self) -> &ModelDescription {
        &self.md
    }

    /// Everything the FMU logged (at most [`LOG_CAPACITY`](super::logger::LOG_CAPACITY)
    /// most recent messages).
    pub fn log(&self) -> Vec<LogMessage> {
        self.env.messages()
    }

    /// Removes and returns the collected messages.
    pub fn take_log(&self) -> Vec<LogMessage> {
        self.env.take_messages()
    }

    /// The callbacks and log sink of this instance.
    pub fn environment(&self) -> &Arc<CallbackEnvironment> {
        &self.env
    }

    /// Runs `f` with the raw functions and component while holding the instance's lock, for
    /// conformance tests that call any function with any arguments. Calling the functions is
    /// `unsafe`: the caller answers for the arguments. Do not free the component or call
    /// `fmi2FreeInstance`; the instance does that. Do not drop an [`FmuState`] of this
    /// instance inside `f`: its drop takes the same lock and would deadlock.
    pub fn with_raw<R>(&mut self, f: impl FnOnce(&Fmi2Functions, fmi2Component) -> R) -> R {
        let core = lock(&self.core);
        f(&core.lib.functions, core.component.as_ptr())
    }

    /// Calls `f` under the lock and returns the raw status (after a fatal check).
    ///
    /// Without the lock while the instance is the core's only holder: every [`FmuState`] holds
    /// the core (so none exists), and none can be made while `self` is borrowed mutably, so no
    /// other thread can call into the component meanwhile. The acquire fence pairs with the
    /// release decrement of a state dropped on another thread: its `fmi2FreeFMUstate` happened
    /// before this call. This saves a lock and an unlock per call on the co-simulation path.
    fn call_raw(
        &mut self,
        f: impl FnOnce(&Fmi2Functions, fmi2Component) -> fmi2Status,
    ) -> Result<(fmi2Status, u64), Error> {
        let _guard = if Arc::strong_count(&self.core) == 1 {
            fence(Ordering::Acquire);
            None
        } else {
            Some(lock(&self.core))
        };
        call_component(&self.direct.lib, self.direct.component, &self.env, f)
    }

    /// Calls `f` under the core's lock (whether or not states exist) and, on success, returns
    /// the lock still held: for the functions that return strings, valid only until the next
    /// call into the instance, which the lock keeps out while they are copied.
    fn call_locked(
        &self,
        function: &'static str,
        f: impl FnOnce(&Fmi2Functions, fmi2Component) -> fmi2Status,
    ) -> Result<MutexGuard<'_, Core>, Error> {
        let core = lock(&self.core);
        let result = call_component(&core.lib, core.component, &self.env, f)?;
        self.success(function, result)?;
        Ok(core)
    }

    fn error(&self, function: &'static str, status: fmi2Status, seq: u64) -> Error {
        Error::Fmi(FmiError {
            function,
            status,
            log: self.env.messages_since(seq),
        })
    }

    /// `fmi2OK` and `fmi2Warning` are success, anything else an [`FmiError`] of `function`
    /// with what the FMU logged since `seq`.
    fn success(
        &self,
        function: &'static str,
        (status, seq): (fmi2Status, u64),
    ) -> Result<(), Error> {
        match status {
            fmi2Status::fmi2OK | fmi2Status::fmi2Warning => Ok(()),
            s => Err(self.error(function, s, seq)),
        }
    }

    /// Calls `f`; `fmi2OK` and `fmi2Warning` are success, anything else an [`FmiError`]. A
    /// `function` the library does not export is [`Error::NotProvided`], without a call.
    fn call(
        &mut self,
        function: &'static str,
        f: impl FnOnce(&Fmi2Functions, fmi2Component) -> fmi2Status,
    ) -> Result<(), Error> {
        self.direct.lib.require(function)?;
        let result = self.call_raw(f)?;
        self.success(function, result)
    }

    /// Calls `f` with room for `n` values (each `init` before the call) and returns them, as
    /// [`call`](Self::call) does.
    fn get_values<T: Clone>(
        &mut self,
        function: &'static str,
        n: usize,
        init: T,
        f: impl FnOnce(&Fmi2Functions, fmi2Component, *mut T) -> fmi2Status,
    ) -> Result<Vec<T>, Error> {
        let mut out = vec![init; n];
        self.call(function, |functions, c| f(functions, c, out.as_mut_ptr()))?;
        Ok(out)
    }

    // --- Common functions -------------------------------------------------------------------

    /// `fmi2SetDebugLogging`; empty `categories` means all categories.
    pub fn set_debug_logging(
        &mut self,
        logging_on: bool,
        categories: &[&str],
    ) -> Result<(), Error> {
        let categories = CStrings::new(categories)?;
        let ptrs = &categories.pointers;
        self.call("fmi2SetDebugLogging", |f, c| {
            // SAFETY: `ptrs` holds `ptrs.len()` valid C strings, alive during the call.
            unsafe { (f.fmi2SetDebugLogging)(c, fmi_bool(logging_on), ptrs.len(), ptrs.as_ptr()) }
        })
    }

    /// `fmi2SetupExperiment`.
    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Result<(), Error> {
        self.call("fmi2SetupExperiment", |f, c| {
            // SAFETY: plain values.
            unsafe {
                (f.fmi2SetupExperiment)(
                    c,
                    fmi_bool(tolerance.is_some()),
                    tolerance.unwrap_or(0.0),
                    start_time,
                    fmi_bool(stop_time.is_some()),
                    stop_time.unwrap_or(0.0),
                )
            }
        })
    }

    pub fn enter_initialization_mode(&mut self) -> Result<(), Error> {
        // SAFETY: the component is valid (held by the core).
        self.call("fmi2EnterInitializationMode", |f, c| unsafe {
            (f.fmi2EnterInitializationMode)(c)
        })
    }

    pub fn exit_initialization_mode(&mut self) -> Result<(), Error> {
        // SAFETY: the component is valid.
        self.call("fmi2ExitInitializationMode", |f, c| unsafe {
            (f.fmi2ExitInitializationMode)(c)
        })
    }

    pub fn terminate(&mut self) -> Result<(), Error> {
        // SAFETY: the component is valid.
        self.call("fmi2Terminate", |f, c| unsafe { (f.fmi2Terminate)(c) })
    }

    pub fn reset(&mut self) -> Result<(), Error> {
        // SAFETY: the component is valid.
        self.call("fmi2Reset", |f, c| unsafe { (f.fmi2Reset)(c) })
    }

    // --- Get/set by value reference ---------------------------------------------------------

    pub fn get_real(&mut self, vrs: &[fmi2ValueReference]) -> Result<Vec<f64>, Error> {
        let mut out = vec![0.0; vrs.len()];
        self.get_real_into(vrs, &mut out)?;
        Ok(out)
    }

    /// `fmi2GetReal` into the caller's buffer, which must have one slot per value reference:
    /// no allocation on success, for loops that read outputs every communication step.
    pub fn get_real_into(
        &mut self,
        vrs: &[fmi2ValueReference],
        out: &mut [f64],
    ) -> Result<(), Error> {
        check_lengths("fmi2GetReal", vrs.len(), out.len())?;
        self.call("fmi2GetReal", |f, c| {
            // SAFETY: `out` has room for `vrs.len()` values (checked above).
            unsafe { (f.fmi2GetReal)(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) }
        })
    }

    pub fn get_integer(&mut self, vrs: &[fmi2ValueReference]) -> Result<Vec<i32>, Error> {
        // SAFETY: `out` has room for `vrs.len()` values.
        self.get_values("fmi2GetInteger", vrs.len(), 0, |f, c, out| unsafe {
            (f.fmi2GetInteger)(c, vrs.as_ptr(), vrs.len(), out)
        })
    }

    pub fn get_boolean(&mut self, vrs: &[fmi2ValueReference]) -> Result<Vec<bool>, Error> {
        // SAFETY: `out` has room for `vrs.len()` values.
        let out = self.get_values("fmi2GetBoolean", vrs.len(), fmi2False, |f, c, out| unsafe {
            (f.fmi2GetBoolean)(c, vrs.as_ptr(), vrs.len(), out)
        })?;
        Ok(out.into_iter().map(|b| b != fmi2False).collect())
    }

    /// The strings are copied at once: the FMU's pointers are valid only until its next call.
    pub fn get_string(&mut self, vrs: &[fmi2ValueReference]) -> Result<Vec<String>, Error> {
        let mut ptrs: Vec<fmi2String> = vec![std::ptr::null(); vrs.len()];
        let _lock = self.call_locked("fmi2GetString", |f, c| {
            // SAFETY: `ptrs` has room for `vrs.len()` pointers.
            unsafe { (f.fmi2GetString)(c, vrs.as_ptr(), vrs.len(), ptrs.as_mut_ptr()) }
        })?;
        // Copy while still holding the lock: no other call can invalidate the strings.
        ptrs.iter()
            // SAFETY: the strings of a successful fmi2GetString are NULL or NUL-terminated and
            // valid until the next call into the instance.
            .map(|&p| unsafe { copy_string("fmi2GetString", p) })
            .collect()
    }

    pub fn set_real(&mut self, vrs: &[fmi2ValueReference], values: &[f64]) -> Result<(), Error> {
        check_lengths("fmi2SetReal", vrs.len(), values.len())?;
        self.call("fmi2SetReal", |f, c| {
            // SAFETY: both arrays have `vrs.len()` elements.
            unsafe { (f.fmi2SetReal)(c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
        })
    }

    pub fn set_integer(&mut self, vrs: &[fmi2ValueReference], values: &[i32]) -> Result<(), Error> {
        check_lengths("fmi2SetInteger", vrs.len(), values.len())?;
        self.call("fmi2SetInteger", |f, c| {
            // SAFETY: both arrays have `vrs.len()` elements.
            unsafe { (f.fmi2SetInteger)(c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
        })
    }

    pub fn set_boolean(
        &mut self,
        vrs: &[fmi2ValueReference],
        values: &[bool],
    ) -> Result<(), Error> {
        check_lengths("fmi2SetBoolean", vrs.len(), values.len())?;
        let raw: Vec<fmi2Boolean> = values.iter().map(|&b| fmi_bool(b)).collect();
        self.call("fmi2SetBoolean", |f, c| {
            // SAFETY: both arrays have `vrs.len()` elements.
            unsafe { (f.fmi2SetBoolean)(c, vrs.as_ptr(), vrs.len(), raw.as_ptr()) }
        })
    }

    pub fn set_string<S: AsRef<str>>(
        &mut self,
        vrs: &[fmi2ValueReference],
        values: &[S],
    ) -> Result<(), Error> {
        check_lengths("fmi2SetString", vrs.len(), values.len())?;
        let strings = CStrings::new(values)?;
        let ptrs = &strings.pointers;
        self.call("fmi2SetString", |f, c| {
            // SAFETY: both arrays have `vrs.len()` elements; the strings live during the call.
            unsafe { (f.fmi2SetString)(c, vrs.as_ptr(), vrs.len(), ptrs.as_ptr()) }
        })
    }

    // --- Get/set by name --------------------------------------------------------------------

    /// The value reference of `name`, checking that it is accessed with `access` (Enumeration
    /// variables are accessed as Integer).
    pub fn value_reference(
        &self,
        name: &str,
        access: VariableType,
    ) -> Result<fmi2ValueReference, Error> {
        value_reference_in(&self.md, name, access)
    }

    pub fn get_real_by_name(&mut self, name: &str) -> Result<f64, Error> {
        let vr = self.value_reference(name, VariableType::Real)?;
        Ok(self.get_real(&[vr])?[0])
    }

    /// Integer and Enumeration variables.
    pub fn get_integer_by_name(&mut self, name: &str) -> Result<i32, Error> {
        let vr = self.value_reference(name, VariableType::Integer)?;
        Ok(self.get_integer(&[vr])?[0])
    }

    pub fn get_boolean_by_name(&mut self, name: &str) -> Result<bool, Error> {
        let vr = self.value_reference(name, VariableType::Boolean)?;
        Ok(self.get_boolean(&[vr])?[0])
    }

    pub fn get_string_by_name(&mut self, name: &str) -> Result<String, Error> {
        let vr = self.value_reference(name, VariableType::String)?;
        Ok(self.get_string(&[vr])?.remove(0))
    }

    pub fn set_real_by_name(&mut self, name: &str, value: f64) -> Result<(), Error> {
        let vr = self.value_reference(name, VariableType::Real)?;
        self.set_real(&[vr], &[value])
    }

    /// Integer and Enumeration variables.
    pub fn set_integer_by_name(&mut self, name: &str, value: i32) -> Result<(), Error> {
        let vr = self.value_reference(name, VariableType::Integer)?;
        self.set_integer(&[vr], &[value])
    }

    pub fn set_boolean_by_name(&mut self, name: &str, value: bool) -> Result<(), Error> {
        let vr = self.value_reference(name, VariableType::Boolean)?;
        self.set_boolean(&[vr], &[value])
    }

    pub fn set_string_by_name(&mut self, name: &str, value: &str) -> Result<(), Error> {
        let vr = self.value_reference(name, VariableType::String)?;
        self.set_string(&[vr], &[value])
    }

    /// Gets a variable of any type by name.
    pub fn get_value(&mut self, name: &str) -> Result<Value, Error> {
        let ty = self
            .md
            .variable(name)
            .ok_or_else(|| Error::UnknownVariable(name.to_owned()))?
            .variable_type();
        Ok(match ty.access_type() {
            VariableType::Real => Value::Real(self.get_real_by_name(name)?),
            VariableType::Boolean => Value::Boolean(self.get_boolean_by_name(name)?),
            VariableType::String => Value::String(self.get_string_by_name(name)?),
            _ => Value::Integer(self.get_integer_by_name(name)?),
        })
    }

    /// Sets a variable by name; the value's type must be the variable's access type.
    pub fn set_value(&mut self, name: &str, value: &Value) -> Result<(), Error> {
        match value {
            Value::Real(v) => self.set_real_by_name(name, *v),
            Value::Integer(v) => self.set_integer_by_name(name, *v),
            Value::Boolean(v) => self.set_boolean_by_name(name, *v),
            Value::String(v) => self.set_string_by_name(name, v),
        }
    }

    // --- Co-Simulation ----------------------------------------------------------------------

    /// `fmi2DoStep`. `fmi2Discard` and `fmi2Pending` are outcomes, not errors.
    pub fn do_step(
        &mut self,
        current_communication_point: f64,
        communication_step_size: f64,
        no_set_fmu_state_prior_to_current_point: bool,
    ) -> Result<StepOutcome, Error> {
        let (status, seq) = self.call_raw(|f, c| {
            // SAFETY: plain values.
            unsafe {
                (f.fmi2DoStep)(
                    c,
                    current_communication_point,
                    communication_step_size,
                    fmi_bool(no_set_fmu_state_prior_to_current_point),
                )
            }
        })?;
        match status {
            fmi2Status::fmi2OK | fmi2Status::fmi2Warning => Ok(StepOutcome::Completed),
            fmi2Status::fmi2Discard => Ok(StepOutcome::Discarded),
            fmi2Status::fmi2Pending => Ok(StepOutcome::Pending),
            s => Err(self.error("fmi2DoStep", s, seq)),
        }
    }

    pub fn cancel_step(&mut self) -> Result<(), Error> {
        // SAFETY: the component is valid.
        self.call("fmi2CancelStep", |f, c| unsafe { (f.fmi2CancelStep)(c) })
    }

    /// `fmi2GetStatus`. The value is read as a C `int` and mapped with
    /// [`fmi2Status::from_raw`], so an out-of-range value from the FMU is not UB.
    pub fn get_status(&mut self, kind: fmi2StatusKind) -> Result<fmi2Status, Error> {
        let mut raw: c_int = 0;
        self.call("fmi2GetStatus", |f, c| {
            // SAFETY: `raw` is an int, the size and alignment of the C enum fmi2Status.
            unsafe { (f.fmi2GetStatus)(c, kind, (&mut raw as *mut c_int).cast::<fmi2Status>()) }
        })?;
        Ok(fmi2Status::from_raw(raw))
    }

    pub fn get_real_status(&mut self, kind: fmi2StatusKind) -> Result<f64, Error> {
        let mut v = 0.0;
        // SAFETY: `v` is a valid out-pointer.
        self.call("fmi2GetRealStatus", |f, c| unsafe {
            (f.fmi2GetRealStatus)(c, kind, &mut v)
        })?;
        Ok(v)
    }

    pub fn get_integer_status(&mut self, kind: fmi2StatusKind) -> Result<i32, Error> {
        let mut v: fmi2Integer = 0;
        // SAFETY: `v` is a valid out-pointer.
        self.call("fmi2GetIntegerStatus", |f, c| unsafe {
            (f.fmi2GetIntegerStatus)(c, kind, &mut v)
        })?;
        Ok(v)
    }

    pub fn get_boolean_status(&mut self, kind: fmi2StatusKind) -> Result<bool, Error> {
        let mut v: fmi2Boolean = fmi2False;
        // SAFETY: `v` is a valid out-pointer.
        self.call("fmi2GetBooleanStatus", |f, c| unsafe {
            (f.fmi2GetBooleanStatus)(c, kind, &mut v)
        })?;
        Ok(v != fmi2False)
    }

    pub fn get_string_status(&mut self, kind: fmi2StatusKind) -> Result<String, Error> {
        let mut p: fmi2String = std::ptr::null();
        self.direct.lib.require("fmi2GetStringStatus")?;
        let _lock = self.call_locked("fmi2GetStringStatus", |f, c| {
            // SAFETY: `p` is a valid out-pointer.
            unsafe { (f.fmi2GetStringStatus)(c, kind, &mut p) }
        })?;
        // SAFETY: a successful call returns NULL or a NUL-terminated string valid until the next
        // call; the lock is still held.
        unsafe { copy_string("fmi2GetStringStatus", p) }
    }

    /// `fmi2SetRealInputDerivatives`.
    pub fn set_real_input_derivatives(
        &mut self,
        vrs: &[fmi2ValueReference],
        orders: &[i32],
        values: &[f64],
    ) -> Result<(), Error> {
        check_lengths("fmi2SetRealInputDerivatives", vrs.len(), orders.len())?;
        check_lengths("fmi2SetRealInputDerivatives", vrs.len(), values.len())?;
        self.call("fmi2SetRealInputDerivatives", |f, c| {
            // SAFETY: all three arrays have `vrs.len()` elements.
            unsafe {
                (f.fmi2SetRealInputDerivatives)(
                    c,
                    vrs.as_ptr(),
                    vrs.len(),
                    orders.as_ptr(),
                    values.as_ptr(),
                )
            }
        })
    }

    /// `fmi2GetRealOutputDerivatives`.
    pub fn get_real_output_derivatives(
        &mut self,
        vrs: &[fmi2ValueReference],
        orders: &[i32],
    ) -> Result<Vec<f64>, Error> {
        check_lengths("fmi2GetRealOutputDerivatives", vrs.len(), orders.len())?;
        // SAFETY: all three arrays have `vrs.len()` elements.
        self.get_values(
            "fmi2GetRealOutputDerivatives",
            vrs.len(),
            0.0,
            |f, c, out| unsafe {
                (f.fmi2GetRealOutputDerivatives)(c, vrs.as_ptr(), vrs.len(), orders.as_ptr(), out)
            },
        )
    }

    /// `fmi2GetDirectionalDerivative`: `dv_unknown = J * dv_known`.
    pub fn get_directional_derivative(
        &mut self,
        unknowns: &[fmi2ValueReference],
        knowns: &[fmi2ValueReference],
        dv_known: &[f64],
    ) -> Result<Vec<f64>, Error> {
        check_lengths("fmi2GetDirectionalDerivative", knowns.len(), dv_known.len())?;
        let n = unknowns.len();
        // SAFETY: array lengths match the counts passed (`n` values are written to `out`).
        self.get_values("fmi2GetDirectionalDerivative", n, 0.0, |f, c, out| unsafe {
            (f.fmi2GetDirectionalDerivative)(
                c,
                unknowns.as_ptr(),
                n,
                knowns.as_ptr(),
                knowns.len(),
                dv_known.as_ptr(),
                out,
            )
        })
    }

    // --- Model Exchange ---------------------------------------------------------------------

    /// The number of continuous states: the `<Derivatives>` of the model description's
    /// `<ModelStructure>` (FMI Library counts them the same way).
    pub fn number_of_continuous_states(&self) -> usize {
        self.md.model_structure.derivatives.len()
    }

    /// `numberOfEventIndicators` of the model description (0 when absent).
    pub fn number_of_event_indicators(&self) -> usize {
        self.md.number_of_event_indicators.unwrap_or(0) as usize
    }

    /// Calls the Model Exchange function `function` (after checking that this is a Model
    /// Exchange instance); `fmi2OK` and `fmi2Warning` are success.
    fn call_me(
        &mut self,
        function: &'static str,
        f: impl FnOnce(&Fmi2MeFunctions, fmi2Component) -> fmi2Status,
    ) -> Result<(), Error> {
        let me = match (self.fmu_type, self.direct.lib.me) {
            (fmi2Type::fmi2ModelExchange, Some(me)) => me,
            _ => return Err(Error::NotModelExchange { function }),
        };
        let result = self.call_raw(|_, c| f(&me, c))?;
        self.success(function, result)
    }

    /// `fmi2EnterEventMode`.
    pub fn enter_event_mode(&mut self) -> Result<(), Error> {
        // SAFETY: the component is valid.
        self.call_me("fmi2EnterEventMode", |f, c| unsafe {
            (f.fmi2EnterEventMode)(c)
        })
    }

    /// `fmi2NewDiscreteStates`: one step of the event iteration.
    pub fn new_discrete_states(&mut self) -> Result<EventInfo, Error> {
        let mut info = fmi2EventInfo::default();
        // SAFETY: `info` is a valid out-pointer to an fmi2EventInfo.
        self.call_me("fmi2NewDiscreteStates", |f, c| unsafe {
            (f.fmi2NewDiscreteStates)(c, &mut info)
        })?;
        Ok(info.into())
    }

    /// `fmi2EnterContinuousTimeMode`.
    pub fn enter_continuous_time_mode(&mut self) -> Result<(), Error> {
        // SAFETY: the component is valid.
        self.call_me("fmi2EnterContinuousTimeMode", |f, c| unsafe {
            (f.fmi2EnterContinuousTimeMode)(c)
        })
    }

    /// `fmi2CompletedIntegratorStep`.
    pub fn completed_integrator_step(
        &mut self,
        no_set_fmu_state_prior_to_current_point: bool,
    ) -> Result<StepEvent, Error> {
        let mut enter: fmi2Boolean = fmi2False;
        let mut terminate: fmi2Boolean = fmi2False;
        // SAFETY: both out-pointers are valid fmi2Booleans.
        self.call_me("fmi2CompletedIntegratorStep", |f, c| unsafe {
            (f.fmi2CompletedIntegratorStep)(
                c,
                fmi_bool(no_set_fmu_state_prior_to_current_point),
                &mut enter,
                &mut terminate,
            )
        })?;
        Ok(StepEvent {
            enter_event_mode: enter != fmi2False,
            terminate_simulation: terminate != fmi2False,
        })
    }

    /// `fmi2SetTime`.
    pub fn set_time(&mut self, time: f64) -> Result<(), Error> {
        // SAFETY: a plain value.
        self.call_me("fmi2SetTime", |f, c| unsafe { (f.fmi2SetTime)(c, time) })
    }

    /// `fmi2SetContinuousStates`; `x` must have one value per continuous state.
    pub fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), Error> {
        check_lengths(
            "fmi2SetContinuousStates",
            self.number_of_continuous_states(),
            x.len(),
        )?;
        // SAFETY: `x` has `x.len()` readable values.
        self.call_me("fmi2SetContinuousStates", |f, c| unsafe {
            (f.fmi2SetContinuousStates)(c, x.as_ptr(), x.len())
        })
    }

    /// A Model Exchange function that fills `n` reals (`fmi2GetContinuousStates` and the like),
    /// `function` of the table.
    fn get_me_reals(
        &mut self,
        name: &'static str,
        n: usize,
        function: fn(&Fmi2MeFunctions) -> GetRealsFn,
    ) -> Result<Vec<f64>, Error> {
        let mut out = vec![0.0; n];
        // SAFETY: `out` has room for `out.len()` values.
        self.call_me(name, |f, c| unsafe {
            function(f)(c, out.as_mut_ptr(), out.len())
        })?;
        Ok(out)
    }

    /// `fmi2GetContinuousStates`, one value per continuous state.
    pub fn get_continuous_states(&mut self) -> Result<Vec<f64>, Error> {
        let n = self.number_of_continuous_states();
        self.get_me_reals("fmi2GetContinuousStates", n, |f| f.fmi2GetContinuousStates)
    }

    /// `fmi2GetDerivatives`, one value per continuous state.
    pub fn get_derivatives(&mut self) -> Result<Vec<f64>, Error> {
        let n = self.number_of_continuous_states();
        self.get_me_reals("fmi2GetDerivatives", n, |f| f.fmi2GetDerivatives)
    }

    /// `fmi2GetEventIndicators`, one value per event indicator.
    pub fn get_event_indicators(&mut self) -> Result<Vec<f64>, Error> {
        let n = self.number_of_event_indicators();
        self.get_me_reals("fmi2GetEventIndicators", n, |f| f.fmi2GetEventIndicators)
    }

    /// `fmi2GetNominalsOfContinuousStates`, one value per continuous state.
    pub fn get_nominals_of_continuous_states(&mut self) -> Result<Vec<f64>, Error> {
        let n = self.number_of_continuous_states();
        self.get_me_reals("fmi2GetNominalsOfContinuousStates", n, |f| {
            f.fmi2GetNominalsOfContinuousStates
        })
    }

    // --- FMU state --------------------------------------------------------------------------

    /// `fmi2GetFMUstate` into a new state.
    pub fn get_fmu_state(&mut self) -> Result<FmuState, Error> {
        let mut state: fmi2FMUstate = std::ptr::null_mut();
        // SAFETY: `state` is NULL, so the FMU allocates a new state.
        self.call("fmi2GetFMUstate", |f, c| unsafe {
            (f.fmi2GetFMUstate)(c, &mut state)
        })?;
        self.new_state("fmi2GetFMUstate", state)
    }

    /// `fmi2GetFMUstate` into an existing state (overwritten in place by the FMU).
    pub fn update_fmu_state(&mut self, state: &mut FmuState) -> Result<(), Error> {
        self.own(state)?;
        let mut raw = state.state;
        // SAFETY: `raw` is a live state of this component.
        let r = self.call("fmi2GetFMUstate", |f, c| unsafe {
            (f.fmi2GetFMUstate)(c, &mut raw)
        });
        if !raw.is_null() {
            state.state = raw;
        }
        r
    }

    /// `fmi2SetFMUstate`.
    pub fn set_fmu_state(&mut self, state: &FmuState) -> Result<(), Error> {
        self.own(state)?;
        let raw = state.state;
        // SAFETY: `raw` is a live state of this component.
        self.call("fmi2SetFMUstate", |f, c| unsafe {
            (f.fmi2SetFMUstate)(c, raw)
        })
    }

    /// `fmi2SerializedFMUstateSize` + `fmi2SerializeFMUstate`.
    pub fn serialize_fmu_state(&mut self, state: &FmuState) -> Result<Vec<u8>, Error> {
        self.own(state)?;
        let raw = state.state;
        let mut size = 0usize;
        self.call("fmi2SerializedFMUstateSize", |f, c| {
            // SAFETY: `raw` is a live state of this component; `size` is a valid out-pointer.
            unsafe { (f.fmi2SerializedFMUstateSize)(c, raw, &mut size) }
        })?;
        let mut bytes = vec![0u8; size];
        self.call("fmi2SerializeFMUstate", |f, c| {
            // SAFETY: `bytes` has `size` writable bytes.
            unsafe {
                (f.fmi2SerializeFMUstate)(c, raw, bytes.as_mut_ptr().cast::<fmi2Byte>(), size)
            }
        })?;
        Ok(bytes)
    }

    /// `fmi2DeSerializeFMUstate` into a new state.
    pub fn deserialize_fmu_state(&mut self, bytes: &[u8]) -> Result<FmuState, Error> {
        let mut state: fmi2FMUstate = std::ptr::null_mut();
        self.call("fmi2DeSerializeFMUstate", |f, c| {
            // SAFETY: `bytes` has `bytes.len()` readable bytes; `state` is NULL (new state).
            unsafe {
                (f.fmi2DeSerializeFMUstate)(
                    c,
                    bytes.as_ptr().cast::<fmi2Byte>(),
                    bytes.len(),
                    &mut state,
                )
            }
        })?;
        self.new_state("fmi2DeSerializeFMUstate", state)
    }

    /// The new `state` that `function` returned, freed with this instance's component.
    fn new_state(&self, function: &'static str, state: fmi2FMUstate) -> Result<FmuState, Error> {
        if state.is_null() {
            return Err(Error::NullFromFmu {
                function,
                what: "state",
            });
        }
        Ok(FmuState {
            core: self.core.clone(),
            state,
        })
    }

    fn own(&self, state: &FmuState) -> Result<(), Error> {
        if Arc::ptr_eq(&self.core, &state.core) {
            Ok(())
        } else {
            Err(Error::ForeignState)
        }
    }
}

/// The value reference of `name` in `md`, checking that it is accessed with `access`
/// (Enumeration variables are accessed as Integer); shared by the FMI 2.0 and 3.0 instances.
pub(crate) fn value_reference_in(
    md: &ModelDescription,
    name: &str,
    access: VariableType,
) -> Result<fmi2ValueReference, Error> {
    let v = md
        .variable(name)
        .ok_or_else(|| Error::UnknownVariable(name.to_owned()))?;
    if v.variable_type().access_type() != access.access_type() {
        return Err(Error::TypeMismatch {
            name: name.to_owned(),
            expected: access,
            actual: v.variable_type(),
        });
    }
    Ok(v.value_reference)
}
