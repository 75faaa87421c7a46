//! The generic FMI 2.0 Co-Simulation glue: the standard's state machine, argument checks,
//! logging, FMU states, and the [`Model`] trait a model implements to be exported.
//!
//! The glue knows a model only through its variable table ([`ModelInfo`]) and the few
//! functions of [`Model`]; [`crate::export_fmi2!`] turns a `Model` into the 34 `extern "C"`
//! functions of the standard.
//!
//! Policy (documented in the README): a refused call (wrong state, bad argument) returns
//! `fmi2Error`, logs why, and changes nothing, so the importer may go on with the instance.
//! A panic inside the FMU is caught, logged, and puts the instance in the fatal state
//! (`fmi2Fatal`); only `fmi2FreeInstance` is then accepted.

use crate::state;
use crate::table::{Causality, ModelInfo, VarSpec, VariableType};
use fmi2_sys::*;
use std::collections::HashSet;
use std::ffi::{CStr, CString, c_char};
use std::panic::{AssertUnwindSafe, catch_unwind};

/// The values of an instance, one typed array per storage type, indexed by [`VarSpec::slot`].
/// Enumerations are stored with the Integers (FMI 2.0 accesses them with fmi2Get/SetInteger).
#[derive(Clone, Debug, PartialEq)]
pub struct Values {
    pub real: Vec<f64>,
    pub integer: Vec<i32>,
    pub boolean: Vec<bool>,
    /// UTF-8, without NUL: fmi2SetString accepts only such strings, and fmi2GetString refuses a
    /// model's string with a NUL in it.
    pub string: Vec<String>,
}

/// Why a model refused something: its own error type, boxed (`?` converts any
/// `std::error::Error`, and `"text".into()` or `format!(..).into()` make one from a message).
/// The glue logs it with its `Display` and returns fmi2Error.
pub type ModelError = Box<dyn std::error::Error + Send + Sync + 'static>;

/// What fmi2Instantiate tells a model about where it runs.
#[derive(Clone, Debug)]
pub struct Environment<'a> {
    /// `instanceName`, as the importer named this instance (not empty).
    pub instance_name: &'a str,
    /// `fmuResourceLocation` as the importer passed it (a URI), if it passed one.
    pub resource_location: Option<&'a str>,
    /// The FMU's `resources/` directory as a local path: `resource_location` decoded
    /// ([`crate::resource::file_uri_to_path`]). `None` when the importer passed no location or
    /// one that is not a local `file:` URI; a model that needs its resources refuses then.
    pub resource_dir: Option<std::path::PathBuf>,
    /// `visible`: the importer allows the FMU to interact with the user.
    pub visible: bool,
}

/// What a model provides to be exported. Everything it sees is safe Rust.
///
/// A value of the type is the model's per-instance data (what it needs beyond [`Values`]:
/// tables read from its resources, a cursor into them); a model without any is a unit struct.
/// That data is not part of an FMU state: what depends on the values (a table chosen by a
/// parameter) is rebuilt in [`Model::initialize`] and [`Model::restored`].
pub trait Model: Sized + 'static {
    /// The variable table generated from the model description.
    const INFO: &'static ModelInfo;

    /// The per-instance data of a new instance (fmi2Instantiate). On `Err` no instance is
    /// created and the importer is told why.
    fn instantiate(env: &Environment<'_>) -> Result<Self, ModelError>;

    /// Checks a Real value beyond the `min`/`max` of the XML (which the glue checks itself).
    fn check_real(_var: &VarSpec, _value: f64) -> Result<(), ModelError> {
        Ok(())
    }

    /// Checks an Integer (or Enumeration) value beyond the XML's `min`/`max`.
    fn check_integer(_var: &VarSpec, _value: i32) -> Result<(), ModelError> {
        Ok(())
    }

    /// Checks that the parameters in `values` fit together (each already passed its own
    /// checks). The glue calls it before every [`Model::initialize`] and on a deserialized
    /// state past initialization.
    fn check_parameters(_values: &Values) -> Result<(), ModelError> {
        Ok(())
    }

    /// Computes the initial state and outputs from the start values (in initialization mode,
    /// and at `fmi2ExitInitializationMode`); the parameters passed
    /// [`Model::check_parameters`]. The place to load what depends on parameters (a table
    /// chosen by an Integer parameter). On `Err` the glue keeps the values as they were.
    fn initialize(&mut self, values: &mut Values) -> Result<(), ModelError>;

    /// Recomputes the outputs from the state and the current inputs (after inputs change).
    fn update_outputs(&mut self, values: &mut Values);

    /// Advances `h > 0` seconds from time `t` with the inputs held. `events`, present only when
    /// the importer enabled the `logEvents` category, receives what happened inside the step.
    ///
    /// Reads the inputs, parameters and state, never the outputs: the glue does not recompute
    /// them before the step (they may be stale after an input changed). On `Ok` the outputs must
    /// be those of the new state, as [`Model::update_outputs`] computes them: the glue does not
    /// recompute them after the step either. All or nothing: on `Err` nothing was changed, and
    /// no step may let a non-finite value out (refuse it instead).
    fn do_step(
        &mut self,
        values: &mut Values,
        t: f64,
        h: f64,
        events: Option<&mut dyn FnMut(String)>,
    ) -> Result<(), ModelError>;

    /// fmi2SetFMUstate is about to put `values` back (`initialized`: the state is past
    /// initialization). Rebuild the per-instance data that depends on them; on `Err` the state
    /// is not set and nothing changes. The default keeps the data as it is.
    fn restored(&mut self, _values: &Values, _initialized: bool) -> Result<(), ModelError> {
        Ok(())
    }

    /// Directional derivatives of the unknowns `unknown` with respect to the knowns `known`,
    /// `dv_unknown = J dv_known`, by Real slots. The default refuses.
    fn directional_derivative(
        &self,
        _values: &Values,
        _unknown: &[usize],
        _known: &[usize],
        _dv_known: &[f64],
        _dv_unknown: &mut [f64],
    ) -> Result<(), ModelError> {
        Err("directional derivatives are not provided by this FMU".into())
    }
}

/// The states of the FMI 2.0 Co-Simulation state machine (standard, section 4.2.4).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum Phase {
    Instantiated = 1,
    InitializationMode = 2,
    StepComplete = 4,
    StepInProgress = 8,
    StepFailed = 16,
    StepCanceled = 32,
    Terminated = 64,
    Error = 128,
}

impl Phase {
    pub fn from_u8(b: u8) -> Option<Phase> {
        use Phase::*;
        [
            Instantiated,
            InitializationMode,
            StepComplete,
            StepInProgress,
            StepFailed,
            StepCanceled,
            Terminated,
            Error,
        ]
        .into_iter()
        .find(|p| *p as u8 == b)
    }

    pub fn name(self) -> &'static str {
        match self {
            Phase::Instantiated => "instantiated",
            Phase::InitializationMode => "initialization mode",
            Phase::StepComplete => "step complete",
            Phase::StepInProgress => "step in progress",
            Phase::StepFailed => "step failed",
            Phase::StepCanceled => "step canceled",
            Phase::Terminated => "terminated",
            Phase::Error => "error",
        }
    }
}

/// The states in which each function may be called (bit masks of [`Phase`]).
pub mod allowed {
    use super::Phase::*;
    const ANY: u8 = Instantiated as u8
        | InitializationMode as u8
        | StepComplete as u8
        | StepInProgress as u8
        | StepFailed as u8
        | StepCanceled as u8
        | Terminated as u8
        | Error as u8;
    const ALL_BUT_IN_PROGRESS: u8 = ANY & !(StepInProgress as u8);
    pub const SET_DEBUG_LOGGING: u8 = ANY;
    pub const SETUP_EXPERIMENT: u8 = Instantiated as u8;
    pub const ENTER_INITIALIZATION_MODE: u8 = Instantiated as u8;
    pub const EXIT_INITIALIZATION_MODE: u8 = InitializationMode as u8;
    pub const TERMINATE: u8 = StepComplete as u8 | StepFailed as u8;
    pub const RESET: u8 = ALL_BUT_IN_PROGRESS;
    pub const GET: u8 = InitializationMode as u8
        | StepComplete as u8
        | StepFailed as u8
        | StepCanceled as u8
        | Terminated as u8
        | Error as u8;
    pub const SET: u8 = Instantiated as u8 | InitializationMode as u8 | StepComplete as u8;
    pub const FMU_STATE: u8 = ALL_BUT_IN_PROGRESS;
    pub const DIRECTIONAL_DERIVATIVE: u8 = GET;
    pub const SET_REAL_INPUT_DERIVATIVES: u8 = SET;
    pub const GET_REAL_OUTPUT_DERIVATIVES: u8 =
        StepComplete as u8 | StepFailed as u8 | StepCanceled as u8 | Terminated as u8 | Error as u8;
    pub const DO_STEP: u8 = StepComplete as u8;
    pub const CANCEL_STEP: u8 = StepInProgress as u8;
    pub const GET_STATUS: u8 =
        StepComplete as u8 | StepInProgress as u8 | StepFailed as u8 | Terminated as u8;
}

/// Log categories the glue uses; the model description must declare them (a test checks).
pub const LOG_STATUS_ERROR: &str = "logStatusError";
pub const LOG_STATUS_WARNING: &str = "logStatusWarning";
pub const LOG_STATUS_FATAL: &str = "logStatusFatal";
pub const LOG_EVENTS: &str = "logEvents";
pub const LOG_CALLS: &str = "logCalls";

/// No importer passes this many value references; refusing more keeps a garbage `nvr` from
/// turning into an out-of-bounds read.
pub const MAX_NVR: usize = 1 << 20;

/// The part of an instance that an FMU state saves and restores.
#[derive(Clone, Debug, PartialEq)]
pub struct Core {
    pub phase: Phase,
    pub time: f64,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    /// Outputs must be recomputed before they are read (an input changed).
    pub dirty: bool,
    pub values: Values,
}

/// One instance of a model: what `fmi2Component` points to.
pub struct Instance<M: Model> {
    logger: Logger,
    logging_on: bool,
    /// One flag per category of `M::INFO.log_categories`.
    categories: Vec<bool>,
    /// Set after a panic: nothing but fmi2FreeInstance is accepted.
    fatal: bool,
    core: Core,
    /// FMU states handed out by this instance and not yet freed.
    states: HashSet<usize>,
    /// The model's per-instance data.
    model: M,
    /// The strings the last fmi2GetString handed out: FMI requires them to stay valid until the
    /// next call on the instance, so they live here until the next fmi2GetString replaces them.
    strings_out: Vec<CString>,
}

/// `%` and `#` have meanings in FMI log messages (printf format, `#r12#` variable references):
/// escape them so that the message reaches the user as written.
pub fn escape_log_message(msg: &str) -> CString {
    let mut s = String::with_capacity(msg.len() + 8);
    for ch in msg.chars() {
        match ch {
            '%' => s.push_str("%%"),
            '#' => s.push_str("##"),
            '\0' => s.push_str("\\0"),
            c => s.push(c),
        }
    }
    CString::new(s).unwrap_or_default()
}

/// The core of a freshly instantiated model: start values, phase Instantiated, time 0.
pub fn fresh_core(info: &ModelInfo) -> Core {
    Core {
        phase: Phase::Instantiated,
        time: 0.0,
        start_time: 0.0,
        stop_time: None,
        dirty: true,
        values: Values {
            real: info.real_starts(),
            integer: info.integer_starts(),
            boolean: info.boolean_starts(),
            string: info.string_starts(),
        },
    }
}

/// Relative tolerance on communication points: importers accumulate `t += h` in floating point.
fn time_tolerance(t: f64) -> f64 {
    1e-9 * t.abs().max(1.0)
}

/// `*const T` with `n` elements as a slice; NULL is only allowed for `n == 0`.
///
/// # Safety
/// A non-null `p` must point to `n` readable elements.
unsafe fn slice_in<'a, T>(p: *const T, n: usize, what: &str) -> Result<&'a [T], String> {
    if n == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err(format!("{what} is NULL but {n} elements were announced"));
    }
    if n > MAX_NVR {
        return Err(format!(
            "{n} elements in {what} is more than the FMU accepts ({MAX_NVR})"
        ));
    }
    // SAFETY: p is non-null and the caller guarantees n elements.
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

/// As [`slice_in`], for output arrays.
///
/// # Safety
/// A non-null `p` must point to `n` writable elements.
unsafe fn slice_out<'a, T>(p: *mut T, n: usize, what: &str) -> Result<&'a mut [T], String> {
    if n == 0 {
        return Ok(&mut []);
    }
    if p.is_null() {
        return Err(format!("{what} is NULL but {n} elements were announced"));
    }
    if n > MAX_NVR {
        return Err(format!(
            "{n} elements in {what} is more than the FMU accepts ({MAX_NVR})"
        ));
    }
    // SAFETY: p is non-null and the caller guarantees n writable elements.
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

/// Is `x` a value of the Real variable `var`: finite, within the XML's min/max, and accepted by
/// the model?
fn check_real_value<M: Model>(var: &VarSpec, x: f64) -> Result<(), String> {
    if !x.is_finite() {
        return Err(format!("{} = {x} is not a finite number", var.name));
    }
    if let Some(min) = var.min
        && x < min
    {
        return Err(format!("{} = {x} is below its minimum {min}", var.name));
    }
    if let Some(max) = var.max
        && x > max
    {
        return Err(format!("{} = {x} is above its maximum {max}", var.name));
    }
    M::check_real(var, x).map_err(|why| format!("{} = {x}: {why}", var.name))
}

/// Is `i` a value of the Integer (or Enumeration) variable `var`: within the XML's min/max, and
/// accepted by the model?
fn check_integer_value<M: Model>(var: &VarSpec, i: i32) -> Result<(), String> {
    let x = f64::from(i);
    if let Some(min) = var.min
        && x < min
    {
        return Err(format!("{} = {i} is below its minimum {min}", var.name));
    }
    if let Some(max) = var.max
        && x > max
    {
        return Err(format!("{} = {i} is above its maximum {max}", var.name));
    }
    M::check_integer(var, i).map_err(|why| format!("{} = {i}: {why}", var.name))
}

/// A deserialized state must be one the instance could have been in: the checksum proves the
/// bytes intact, not that the importer did not write them. Refused: a phase the glue never
/// enters (a step in progress could not even be reset), non-finite times, an
/// input or parameter no set would have accepted, and inconsistent parameters in a state past
/// initialization (fmi2ExitInitializationMode would have refused them).
fn check_restored<M: Model>(core: &Core) -> Result<(), String> {
    let bad = |what: String| Err(format!("serialized state is not a possible state: {what}"));
    // The glue never enters the other phases (fmi2DoStep is synchronous, refused calls change
    // nothing), so a state in one of them was not written by this FMU; set, stepInProgress
    // would leave an instance that accepts nothing but fmi2FreeInstance.
    if !matches!(
        core.phase,
        Phase::Instantiated | Phase::InitializationMode | Phase::StepComplete | Phase::Terminated
    ) {
        return bad(format!(
            "phase \"{}\" is one this FMU never enters",
            core.phase.name()
        ));
    }
    if !(core.time.is_finite() && core.start_time.is_finite()) {
        return bad(format!(
            "time {} and start time {} must be finite",
            core.time, core.start_time
        ));
    }
    if let Some(stop) = core.stop_time
        && !(stop.is_finite() && stop >= core.start_time)
    {
        return bad(format!(
            "stop time {stop} must be finite and >= start time {}",
            core.start_time
        ));
    }
    for var in M::INFO.variables {
        if !matches!(var.causality, Causality::Input | Causality::Parameter) {
            continue;
        }
        match var.ty.access_type() {
            VariableType::Real => {
                let x = core.values.real.get(var.slot).copied().unwrap_or(f64::NAN);
                check_real_value::<M>(var, x).or_else(bad)?;
            }
            VariableType::Integer => {
                let i = core.values.integer.get(var.slot).copied().unwrap_or(0);
                check_integer_value::<M>(var, i).or_else(bad)?;
            }
            _ => {}
        }
    }
    if !matches!(core.phase, Phase::Instantiated | Phase::InitializationMode) {
        M::check_parameters(&core.values).or_else(|e| bad(e.to_string()))?;
    }
    Ok(())
}

/// The importer's logger, with the name of the instance it speaks for.
struct Logger {
    name: CString,
    logger: fmi2CallbackLogger,
    env: fmi2ComponentEnvironment,
}

impl Logger {
    /// Passes `msg` to the importer (escaped, no varargs), whatever the category settings.
    fn log(&self, status: fmi2Status, category: &str, msg: &str) {
        let Some(logger) = self.logger else { return };
        let cat = CString::new(category).unwrap_or_default();
        let msg = escape_log_message(msg);
        // SAFETY: the importer's logger, called with valid NUL-terminated strings and no varargs.
        unsafe {
            logger(
                self.env,
                self.name.as_ptr(),
                status,
                cat.as_ptr(),
                msg.as_ptr(),
            )
        };
    }
}

impl<M: Model> Instance<M> {
    /// Errors, warnings and fatal errors always reach the importer; other messages only when
    /// their category is on.
    fn log(&self, status: fmi2Status, category: &str, msg: &str) {
        let always = matches!(
            status,
            fmi2Status::fmi2Error | fmi2Status::fmi2Fatal | fmi2Status::fmi2Warning
        );
        if always || self.category_on(category) {
            self.logger.log(status, category, msg);
        }
    }

    pub fn category_on(&self, category: &str) -> bool {
        self.logging_on
            && M::INFO
                .log_categories
                .iter()
                .position(|c| *c == category)
                .is_some_and(|i| self.categories[i])
    }

    fn error(&self, msg: &str) -> fmi2Status {
        self.log(fmi2Status::fmi2Error, LOG_STATUS_ERROR, msg);
        fmi2Status::fmi2Error
    }

    #[inline]
    fn check_phase(&self, function: &str, mask: u8) -> Result<(), fmi2Status> {
        if self.core.phase as u8 & mask != 0 {
            Ok(())
        } else {
            Err(self.refuse_in_phase(function))
        }
    }

    #[cold]
    #[inline(never)]
    fn refuse_in_phase(&self, function: &str) -> fmi2Status {
        self.error(&format!(
            "{function}: not allowed in state {}; nothing was changed",
            self.core.phase.name()
        ))
    }

    fn refresh_outputs(&mut self) -> Result<(), String> {
        if self.core.dirty {
            match self.core.phase {
                Phase::Instantiated => {}
                Phase::InitializationMode => {
                    M::check_parameters(&self.core.values).map_err(|e| e.to_string())?;
                    self.model
                        .initialize(&mut self.core.values)
                        .map_err(|e| e.to_string())?
                }
                _ => self.model.update_outputs(&mut self.core.values),
            }
            self.core.dirty = false;
        }
        Ok(())
    }

    fn lookup(&self, ty: VariableType, vr: fmi2ValueReference) -> Result<&'static VarSpec, String> {
        M::INFO
            .lookup(ty, vr)
            .ok_or_else(|| format!("no {} variable has value reference {vr}", ty.name()))
    }

    /// May `var` be set now? `Err` says why not.
    #[inline(always)]
    fn check_settable(&self, var: &VarSpec) -> Result<(), String> {
        let initialized = !matches!(
            self.core.phase,
            Phase::Instantiated | Phase::InitializationMode
        );
        var.settable(initialized)
            .map_err(|why| format!("{} cannot be set: {why}", var.name))
    }

    /// Writes `out[k]` for each `vr[k]` of storage type `ty` with `read(values, slot)`, after
    /// checking every reference first: a refused get writes nothing into the importer's array.
    fn get_values<C>(
        &mut self,
        ty: VariableType,
        vr: &[fmi2ValueReference],
        out: &mut [C],
        read: impl Fn(&Values, usize) -> C,
    ) -> Result<(), String> {
        self.refresh_outputs()?;
        for r in vr {
            self.lookup(ty, *r)?;
        }
        for (r, o) in vr.iter().zip(out.iter_mut()) {
            let var = self.lookup(ty, *r)?;
            *o = read(&self.core.values, var.slot);
        }
        Ok(())
    }

    /// Sets `vr[k]` of storage type `ty` to `val[k]`: `check` accepts each value (or says why
    /// not) before any is written, so a refused call sets nothing, then `write` stores them.
    fn set_values<X: Copy + Default>(
        &mut self,
        ty: VariableType,
        vr: &[fmi2ValueReference],
        val: &[X],
        check: impl Fn(&VarSpec, X) -> Result<(), String>,
        mut write: impl FnMut(&mut Values, usize, X),
    ) -> Result<(), String> {
        // A short call (a master setting its inputs) keeps the slots found by the check, so
        // each reference is looked up once.
        const SHORT: usize = 8;
        if vr.len() <= SHORT {
            let mut slots = [0usize; SHORT];
            for ((r, x), slot) in vr.iter().zip(val).zip(&mut slots) {
                let var = self.lookup(ty, *r)?;
                self.check_settable(var)?;
                check(var, *x)?;
                *slot = var.slot;
            }
            for (slot, x) in slots.iter().zip(val) {
                write(&mut self.core.values, *slot, *x);
            }
        } else {
            for (r, x) in vr.iter().zip(val) {
                let var = self.lookup(ty, *r)?;
                self.check_settable(var)?;
                check(var, *x)?;
            }
            for (r, x) in vr.iter().zip(val) {
                let slot = self.lookup(ty, *r)?.slot;
                write(&mut self.core.values, slot, *x);
            }
        }
        self.core.dirty = true;
        Ok(())
    }

    fn get_real(&mut self, vr: &[fmi2ValueReference], out: &mut [f64]) -> Result<(), String> {
        self.get_values(VariableType::Real, vr, out, |v, s| v.real[s])
    }

    fn set_real(&mut self, vr: &[fmi2ValueReference], val: &[f64]) -> Result<(), String> {
        self.set_values(
            VariableType::Real,
            vr,
            val,
            check_real_value::<M>,
            |v, s, x| v.real[s] = x,
        )
    }

    fn get_integer(
        &mut self,
        vr: &[fmi2ValueReference],
        out: &mut [fmi2Integer],
    ) -> Result<(), String> {
        self.get_values(VariableType::Integer, vr, out, |v, s| v.integer[s])
    }

    fn set_integer(
        &mut self,
        vr: &[fmi2ValueReference],
        val: &[fmi2Integer],
    ) -> Result<(), String> {
        self.set_values(
            VariableType::Integer,
            vr,
            val,
            check_integer_value::<M>,
            |v, s, i| v.integer[s] = i,
        )
    }

    fn get_boolean(
        &mut self,
        vr: &[fmi2ValueReference],
        out: &mut [fmi2Boolean],
    ) -> Result<(), String> {
        self.get_values(VariableType::Boolean, vr, out, |v, s| {
            v.boolean[s] as fmi2Boolean
        })
    }

    fn set_boolean(
        &mut self,
        vr: &[fmi2ValueReference],
        val: &[fmi2Boolean],
    ) -> Result<(), String> {
        self.set_values(
            VariableType::Boolean,
            vr,
            val,
            |_, _| Ok(()),
            |v, s, b| v.boolean[s] = b != fmi2False,
        )
    }

    /// The pointers written to `out` point into [`Instance::strings_out`], which keeps them
    /// until the next fmi2GetString on this instance (FMI 2.0, 2.1.7: valid at least until the
    /// next call).
    fn get_string(
        &mut self,
        vr: &[fmi2ValueReference],
        out: &mut [fmi2String],
    ) -> Result<(), String> {
        self.refresh_outputs()?;
        let mut copies = Vec::with_capacity(vr.len());
        for r in vr {
            let var = self.lookup(VariableType::String, *r)?;
            let text = &self.core.values.string[var.slot];
            copies.push(CString::new(text.as_str()).map_err(|_| {
                format!(
                    "{} holds a NUL character, which a C string cannot",
                    var.name
                )
            })?);
        }
        // A CString's bytes stay where they are when the Vec holding it moves.
        self.strings_out = copies;
        for (o, c) in out.iter_mut().zip(&self.strings_out) {
            *o = c.as_ptr();
        }
        Ok(())
    }

    /// Each string is copied before any is stored: the importer may pass back pointers that
    /// fmi2GetString handed out.
    ///
    /// # Safety
    /// Every non-null `val[k]` must point to a NUL-terminated string.
    unsafe fn set_string(
        &mut self,
        vr: &[fmi2ValueReference],
        val: &[fmi2String],
    ) -> Result<(), String> {
        let mut texts = Vec::with_capacity(vr.len());
        for (k, (r, p)) in vr.iter().zip(val).enumerate() {
            let var = self.lookup(VariableType::String, *r)?;
            self.check_settable(var)?;
            // SAFETY: the importer passes NUL-terminated strings (c_str refuses NULL).
            let text = unsafe { c_str(*p, &format!("value[{k}]")) }?;
            texts.push((var.slot, text.to_string()));
        }
        for (slot, text) in texts {
            self.core.values.string[slot] = text;
        }
        self.core.dirty = true;
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64) -> Result<(), String> {
        if !t.is_finite() {
            return Err(format!("currentCommunicationPoint = {t} is not finite"));
        }
        if !(h.is_finite() && h > 0.0) {
            return Err(format!(
                "communicationStepSize = {h} must be finite and > 0"
            ));
        }
        if !(t + h).is_finite() {
            // The time would become infinite, and no step could ever follow.
            return Err(format!(
                "a step from {t} by {h} ends beyond the largest representable time"
            ));
        }
        let now = self.core.time;
        if (t - now).abs() > time_tolerance(now) {
            return Err(format!(
                "currentCommunicationPoint = {t} is not the current time {now}"
            ));
        }
        if let Some(stop) = self.core.stop_time
            && t + h > stop + time_tolerance(stop)
        {
            return Err(format!(
                "a step from {t} by {h} ends at {}, past the stop time {stop} set in fmi2SetupExperiment",
                t + h
            ));
        }
        // No refresh_outputs first: the model's do_step does not read the outputs and leaves
        // them up to date (see Model::do_step), so outputs pending after an input change would
        // only be computed to be overwritten. It is all-or-nothing: on Err it changed nothing
        // (and outputs still pending stay pending).
        let log_events = self.category_on(LOG_EVENTS);
        let mut events = Vec::new();
        let mut sink = |e: String| events.push(e);
        self.model
            .do_step(
                &mut self.core.values,
                t,
                h,
                if log_events { Some(&mut sink) } else { None },
            )
            .map_err(|e| e.to_string())?;
        debug_assert!(
            self.core.values.real.iter().all(|x| x.is_finite()),
            "the model let an infinite value out of a step"
        );
        self.stepped(t + h);
        if log_events {
            for e in events {
                self.log(fmi2Status::fmi2OK, LOG_EVENTS, &e);
            }
        }
        Ok(())
    }

    /// After a successful model step to `time`: the outputs are those of the new state.
    #[inline]
    fn stepped(&mut self, time: f64) {
        self.core.time = time;
        self.core.dirty = false;
    }
}

/// Runs `f` on the instance behind `c`: NULL check, state check, panic guard.
///
/// # Safety
/// `c` must be NULL or a pointer returned by [`instantiate`] for the same `M` and not freed.
pub unsafe fn with_instance<M: Model>(
    c: fmi2Component,
    function: &str,
    mask: u8,
    f: impl FnOnce(&mut Instance<M>) -> Result<fmi2Status, String>,
) -> fmi2Status {
    if c.is_null() {
        return fmi2Status::fmi2Error;
    }
    // SAFETY: per the contract above, c is a live Instance<M> that no one else is using
    // (FMI forbids concurrent calls on one instance).
    let inst = unsafe { &mut *(c as *mut Instance<M>) };
    if inst.fatal {
        return fmi2Status::fmi2Fatal;
    }
    if let Err(status) = inst.check_phase(function, mask) {
        return status;
    }
    if inst.category_on(LOG_CALLS) {
        inst.log(fmi2Status::fmi2OK, LOG_CALLS, function);
    }
    match catch_unwind(AssertUnwindSafe(|| f(&mut *inst))) {
        Ok(Ok(status)) => status,
        Ok(Err(msg)) => inst.error(&format!("{function}: {msg}")),
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            inst.fatal = true;
            inst.log(
                fmi2Status::fmi2Fatal,
                LOG_STATUS_FATAL,
                &format!("{function}: internal error (panic: {what}); the instance is unusable"),
            );
            fmi2Status::fmi2Fatal
        }
    }
}

/// A NUL-terminated C string as `&str`, or an error naming the argument.
///
/// # Safety
/// A non-null `s` must point to a NUL-terminated string.
unsafe fn c_str<'a>(s: fmi2String, what: &str) -> Result<&'a str, String> {
    if s.is_null() {
        return Err(format!("{what} is NULL"));
    }
    // SAFETY: non-null, NUL-terminated per the contract.
    unsafe { CStr::from_ptr(s) }
        .to_str()
        .map_err(|_| format!("{what} is not valid UTF-8"))
}

pub fn get_types_platform() -> *const c_char {
    c"default".as_ptr()
}

pub fn get_version() -> *const c_char {
    c"2.0".as_ptr()
}

/// `fmi2Instantiate`. `fmu_type` is the raw `fmi2Type` the importer passed (any `c_int`).
///
/// # Safety
/// Pointer arguments must be NULL or valid as the standard says.
pub unsafe fn instantiate<M: Model>(
    instance_name: fmi2String,
    fmu_type: std::ffi::c_int,
    fmu_guid: fmi2String,
    fmu_resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    if functions.is_null() {
        return std::ptr::null_mut();
    }
    // SAFETY: non-null, points to the importer's callback struct.
    let cb = unsafe { *functions };
    let result = catch_unwind(AssertUnwindSafe(|| {
        // Log through a throw-away instance so that even a refused instantiation is explained.
        let name = match unsafe { c_str(instance_name, "instanceName") } {
            Ok(n) if !n.is_empty() => Ok(n.to_string()),
            Ok(_) => Err("instanceName is empty".to_string()),
            Err(e) => Err(e),
        };
        let logger = Logger {
            name: CString::new(name.clone().unwrap_or_else(|_| "?".into())).unwrap_or_default(),
            logger: cb.logger,
            env: cb.componentEnvironment,
        };
        let refuse = |msg: String| {
            logger.log(
                fmi2Status::fmi2Error,
                LOG_STATUS_ERROR,
                &format!("fmi2Instantiate: {msg}; no instance was created"),
            );
            std::ptr::null_mut()
        };
        let name = match name {
            Ok(n) => n,
            Err(e) => return refuse(e),
        };
        if fmu_type != fmi2Type::fmi2CoSimulation as std::ffi::c_int {
            let what = if fmu_type == fmi2Type::fmi2ModelExchange as std::ffi::c_int {
                format!("Model Exchange (fmuType {fmu_type}) is not supported")
            } else {
                format!("fmuType {fmu_type} is not an fmi2Type")
            };
            return refuse(format!(
                "{} is a Co-Simulation FMU; {what}",
                M::INFO.model_identifier
            ));
        }
        match unsafe { c_str(fmu_guid, "fmuGUID") } {
            Ok(g) if g == M::INFO.guid => {}
            Ok(g) => {
                return refuse(format!(
                    "fmuGUID {g} does not match this binary's {} (the modelDescription.xml \
                     and the binary come from different builds)",
                    M::INFO.guid
                ));
            }
            Err(e) => return refuse(e),
        }
        // NULL is allowed: an FMU without resources needs no location.
        let resource_location = if fmu_resource_location.is_null() {
            None
        } else {
            match unsafe { c_str(fmu_resource_location, "fmuResourceLocation") } {
                Ok(r) => Some(r),
                Err(e) => return refuse(e),
            }
        };
        let env = Environment {
            instance_name: &name,
            resource_location,
            resource_dir: resource_location.and_then(crate::resource::file_uri_to_path),
            visible: visible != fmi2False,
        };
        let model = match M::instantiate(&env) {
            Ok(m) => m,
            Err(e) => return refuse(e.to_string()),
        };
        let inst = Box::new(Instance::<M> {
            logger,
            logging_on: logging_on != fmi2False,
            // As loggingOn: otherwise fmi2SetDebugLogging(true, ["logEvents"]) after
            // loggingOn = false would turn on every category, not just logEvents.
            categories: vec![logging_on != fmi2False; M::INFO.log_categories.len()],
            fatal: false,
            core: fresh_core(M::INFO),
            states: HashSet::new(),
            model,
            strings_out: Vec::new(),
        });
        inst.log(
            fmi2Status::fmi2OK,
            LOG_CALLS,
            "fmi2Instantiate: instance created",
        );
        Box::into_raw(inst) as fmi2Component
    }));
    result.unwrap_or(std::ptr::null_mut())
}

/// `fmi2FreeInstance`: accepted in every state (also after a panic), and frees the FMU states
/// the instance handed out and the importer did not free.
///
/// # Safety
/// `c` must be NULL or a live instance of `M`; it is invalid afterwards.
pub unsafe fn free_instance<M: Model>(c: fmi2Component) {
    if c.is_null() {
        return;
    }
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: per the contract, c came from Box::into_raw in instantiate.
        let inst = unsafe { Box::from_raw(c as *mut Instance<M>) };
        for s in &inst.states {
            // SAFETY: every registered pointer came from Box::into_raw of a Core.
            drop(unsafe { Box::from_raw(*s as *mut Core) });
        }
    }));
}

/// `fmi2SetDebugLogging`.
///
/// # Safety
/// As [`with_instance`]; `categories` must hold `n` strings when non-null.
pub unsafe fn set_debug_logging<M: Model>(
    c: fmi2Component,
    logging_on: fmi2Boolean,
    n: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(
            c,
            "fmi2SetDebugLogging",
            allowed::SET_DEBUG_LOGGING,
            |inst| {
                let cats = slice_in(categories, n, "categories")?;
                let on = logging_on != fmi2False;
                let mut idx = Vec::with_capacity(n);
                for (k, cat) in cats.iter().enumerate() {
                    let name = c_str(*cat, &format!("categories[{k}]"))?;
                    let i = M::INFO
                        .log_categories
                        .iter()
                        .position(|c| *c == name)
                        .ok_or_else(|| {
                            format!(
                                "unknown log category {name:?}; the FMU declares {:?}",
                                M::INFO.log_categories
                            )
                        })?;
                    idx.push(i);
                }
                if idx.is_empty() {
                    inst.logging_on = on;
                    inst.categories.iter_mut().for_each(|c| *c = on);
                } else {
                    for i in idx {
                        inst.categories[i] = on;
                    }
                    inst.logging_on = inst.categories.iter().any(|c| *c);
                }
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

/// `fmi2SetupExperiment`.
///
/// # Safety
/// As [`with_instance`].
pub unsafe fn setup_experiment<M: Model>(
    c: fmi2Component,
    _tolerance_defined: fmi2Boolean,
    _tolerance: fmi2Real,
    start_time: fmi2Real,
    stop_time_defined: fmi2Boolean,
    stop_time: fmi2Real,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(
            c,
            "fmi2SetupExperiment",
            allowed::SETUP_EXPERIMENT,
            |inst| {
                if !start_time.is_finite() {
                    return Err(format!("startTime = {start_time} is not finite"));
                }
                let stop = if stop_time_defined != fmi2False {
                    if !(stop_time.is_finite() && stop_time >= start_time) {
                        return Err(format!(
                            "stopTime = {stop_time} must be finite and >= startTime = {start_time}"
                        ));
                    }
                    Some(stop_time)
                } else {
                    None
                };
                inst.core.start_time = start_time;
                inst.core.time = start_time;
                inst.core.stop_time = stop;
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

/// `fmi2EnterInitializationMode`.
///
/// # Safety
/// As [`with_instance`].
pub unsafe fn enter_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe {
        with_instance::<M>(
            c,
            "fmi2EnterInitializationMode",
            allowed::ENTER_INITIALIZATION_MODE,
            |inst| {
                inst.core.phase = Phase::InitializationMode;
                inst.core.time = inst.core.start_time;
                inst.core.dirty = true;
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

/// `fmi2ExitInitializationMode`: computes the initial state; inconsistent parameters are
/// refused and the instance stays in initialization mode.
///
/// # Safety
/// As [`with_instance`].
pub unsafe fn exit_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe {
        with_instance::<M>(
            c,
            "fmi2ExitInitializationMode",
            allowed::EXIT_INITIALIZATION_MODE,
            |inst| {
                let mut values = inst.core.values.clone();
                M::check_parameters(&values).map_err(|e| e.to_string())?;
                inst.model
                    .initialize(&mut values)
                    .map_err(|e| e.to_string())?;
                inst.core.values = values;
                inst.core.phase = Phase::StepComplete;
                inst.core.dirty = false;
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

/// `fmi2Terminate`.
///
/// # Safety
/// As [`with_instance`].
pub unsafe fn terminate<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, "fmi2Terminate", allowed::TERMINATE, |inst| {
            inst.core.phase = Phase::Terminated;
            Ok(fmi2Status::fmi2OK)
        })
    }
}

/// `fmi2Reset`: back to the instantiated state with every start value; logging settings and
/// the FMU states handed out stay.
///
/// # Safety
/// As [`with_instance`].
pub unsafe fn reset<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, "fmi2Reset", allowed::RESET, |inst| {
            inst.core = fresh_core(M::INFO);
            Ok(fmi2Status::fmi2OK)
        })
    }
}

macro_rules! get_set {
    ($get:ident, $set:ident, $t:ty, $gname:literal, $sname:literal, $getm:ident, $setm:ident) => {
        /// The standard's get function of this type.
        ///
        /// # Safety
        /// As [`with_instance`]; `vr` and `value` must hold `nvr` elements when non-null.
        pub unsafe fn $get<M: Model>(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: usize,
            value: *mut $t,
        ) -> fmi2Status {
            unsafe {
                with_instance::<M>(c, $gname, allowed::GET, |inst| {
                    let vr = slice_in(vr, nvr, "vr")?;
                    let out = slice_out(value, nvr, "value")?;
                    inst.$getm(vr, out)?;
                    Ok(fmi2Status::fmi2OK)
                })
            }
        }

        /// The standard's set function of this type: all values are checked before any is set.
        ///
        /// # Safety
        /// As [`with_instance`]; `vr` and `value` must hold `nvr` elements when non-null.
        pub unsafe fn $set<M: Model>(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            nvr: usize,
            value: *const $t,
        ) -> fmi2Status {
            unsafe {
                with_instance::<M>(c, $sname, allowed::SET, |inst| {
                    let vr = slice_in(vr, nvr, "vr")?;
                    let val = slice_in(value, nvr, "value")?;
                    inst.$setm(vr, val)?;
                    Ok(fmi2Status::fmi2OK)
                })
            }
        }
    };
}

get_set!(
    get_real,
    set_real,
    fmi2Real,
    "fmi2GetReal",
    "fmi2SetReal",
    get_real,
    set_real
);
get_set!(
    get_integer,
    set_integer,
    fmi2Integer,
    "fmi2GetInteger",
    "fmi2SetInteger",
    get_integer,
    set_integer
);
get_set!(
    get_boolean,
    set_boolean,
    fmi2Boolean,
    "fmi2GetBoolean",
    "fmi2SetBoolean",
    get_boolean,
    set_boolean
);

get_set!(
    get_string,
    set_string,
    fmi2String,
    "fmi2GetString",
    "fmi2SetString",
    get_string,
    set_string
);

/// `fmi2GetFMUstate`: a copy of the instance's state; reuses `*state` when it is one of ours.
///
/// # Safety
/// As [`with_instance`]; `state` must be NULL or point to a writable `fmi2FMUstate`.
pub unsafe fn get_fmu_state<M: Model>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, "fmi2GetFMUstate", allowed::FMU_STATE, |inst| {
            if state.is_null() {
                return Err("FMUstate is NULL".into());
            }
            inst.store_state(state, inst.core.clone())?;
            Ok(fmi2Status::fmi2OK)
        })
    }
}

impl<M: Model> Instance<M> {
    /// Writes `core` into the state `*slot` (reusing it when it is ours, else a new one).
    ///
    /// # Safety
    /// `slot` must point to a writable `fmi2FMUstate`.
    unsafe fn store_state(&mut self, slot: *mut fmi2FMUstate, core: Core) -> Result<(), String> {
        // SAFETY: non-null per the caller.
        let existing = unsafe { *slot };
        if existing.is_null() {
            let p = Box::into_raw(Box::new(core));
            self.states.insert(p as usize);
            // SAFETY: as above.
            unsafe { *slot = p as fmi2FMUstate };
        } else {
            let s = self.our_state(existing)?;
            *s = core;
        }
        Ok(())
    }

    fn our_state(&mut self, s: fmi2FMUstate) -> Result<&mut Core, String> {
        if s.is_null() {
            return Err("FMUstate is NULL".into());
        }
        if !self.states.contains(&(s as usize)) {
            return Err(format!(
                "FMUstate {s:p} was not handed out by this instance, or was freed already"
            ));
        }
        // SAFETY: registered pointers are live Boxes of Core owned by this instance.
        Ok(unsafe { &mut *(s as *mut Core) })
    }
}

/// `fmi2SetFMUstate`.
///
/// # Safety
/// As [`with_instance`].
pub unsafe fn set_fmu_state<M: Model>(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, "fmi2SetFMUstate", allowed::FMU_STATE, |inst| {
            let core = inst.our_state(state)?.clone();
            let initialized =
                !matches!(core.phase, Phase::Instantiated | Phase::InitializationMode);
            inst.model
                .restored(&core.values, initialized)
                .map_err(|e| e.to_string())?;
            inst.core = core;
            Ok(fmi2Status::fmi2OK)
        })
    }
}

/// `fmi2FreeFMUstate`: frees `*state` and sets it to NULL; NULL is accepted and does nothing.
///
/// # Safety
/// As [`with_instance`]; `state` must be NULL or point to a writable `fmi2FMUstate`.
pub unsafe fn free_fmu_state<M: Model>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, "fmi2FreeFMUstate", allowed::FMU_STATE, |inst| {
            if state.is_null() || (*state).is_null() {
                return Ok(fmi2Status::fmi2OK);
            }
            inst.our_state(*state)?;
            inst.states.remove(&(*state as usize));
            drop(Box::from_raw(*state as *mut Core));
            *state = std::ptr::null_mut();
            Ok(fmi2Status::fmi2OK)
        })
    }
}

/// `fmi2SerializedFMUstateSize`.
///
/// # Safety
/// As [`with_instance`]; `size` must be NULL or writable.
pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(
            c,
            "fmi2SerializedFMUstateSize",
            allowed::FMU_STATE,
            |inst| {
                let core = inst.our_state(state)?;
                if size.is_null() {
                    return Err("size is NULL".into());
                }
                *size = state::serialized_len(M::INFO, core);
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

/// `fmi2SerializeFMUstate`.
///
/// # Safety
/// As [`with_instance`]; `bytes` must hold `size` writable bytes when non-null.
pub unsafe fn serialize_fmu_state<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    bytes: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, "fmi2SerializeFMUstate", allowed::FMU_STATE, |inst| {
            let core = inst.our_state(state)?;
            let data = state::serialize(M::INFO, core);
            if size < data.len() {
                return Err(format!(
                    "size = {size} is too small; fmi2SerializedFMUstateSize says {}",
                    data.len()
                ));
            }
            if bytes.is_null() {
                return Err("serializedState is NULL".into());
            }
            std::ptr::copy_nonoverlapping(data.as_ptr(), bytes as *mut u8, data.len());
            Ok(fmi2Status::fmi2OK)
        })
    }
}

/// `fmi2DeSerializeFMUstate`: refuses bytes that are not a complete, intact state of this
/// model (magic, version, GUID, length, checksum, variable counts).
///
/// # Safety
/// As [`with_instance`]; `bytes` must hold `size` readable bytes when non-null; `state` must be
/// NULL or point to a writable `fmi2FMUstate`.
pub unsafe fn deserialize_fmu_state<M: Model>(
    c: fmi2Component,
    bytes: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, "fmi2DeSerializeFMUstate", allowed::FMU_STATE, |inst| {
            if state.is_null() {
                return Err("FMUstate is NULL".into());
            }
            if bytes.is_null() {
                return Err("serializedState is NULL".into());
            }
            if size > isize::MAX as usize {
                // No buffer is this large; a slice of it would be undefined behaviour (and
                // aborts the process in debug builds).
                return Err(format!("size = {size} cannot be the size of a buffer"));
            }
            let data = std::slice::from_raw_parts(bytes as *const u8, size);
            let core = state::deserialize(M::INFO, data)?;
            check_restored::<M>(&core)?;
            inst.store_state(state, core)?;
            Ok(fmi2Status::fmi2OK)
        })
    }
}

/// `fmi2GetDirectionalDerivative`.
///
/// # Safety
/// As [`with_instance`]; the arrays must hold their announced lengths when non-null.
pub unsafe fn get_directional_derivative<M: Model>(
    c: fmi2Component,
    v_unknown: *const fmi2ValueReference,
    n_unknown: usize,
    v_known: *const fmi2ValueReference,
    n_known: usize,
    dv_known: *const fmi2Real,
    dv_unknown: *mut fmi2Real,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(
            c,
            "fmi2GetDirectionalDerivative",
            allowed::DIRECTIONAL_DERIVATIVE,
            |inst| {
                let unknown = slice_in(v_unknown, n_unknown, "vUnknown_ref")?;
                let known = slice_in(v_known, n_known, "vKnown_ref")?;
                let dk = slice_in(dv_known, n_known, "dvKnown")?;
                let du = slice_out(dv_unknown, n_unknown, "dvUnknown")?;
                let slots = |vrs: &[u32], want: &[Causality]| -> Result<Vec<usize>, String> {
                    vrs.iter()
                        .map(|r| {
                            let var = inst.lookup(VariableType::Real, *r)?;
                            if want.contains(&var.causality) {
                                Ok(var.slot)
                            } else {
                                Err(format!(
                                    "{} (value reference {r}) is a {}, not one of {:?}",
                                    var.name,
                                    var.causality.name(),
                                    want.iter().map(|c| c.name()).collect::<Vec<_>>()
                                ))
                            }
                        })
                        .collect()
                };
                let us = slots(unknown, &[Causality::Output])?;
                let ks = slots(known, &[Causality::Input])?;
                inst.refresh_outputs()?;
                inst.model
                    .directional_derivative(&inst.core.values, &us, &ks, dk, du)
                    .map_err(|e| e.to_string())?;
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

/// A function the FMU does not support (its capability flag is false): always `fmi2Error`.
///
/// # Safety
/// As [`with_instance`].
pub unsafe fn unsupported<M: Model>(
    c: fmi2Component,
    function: &'static str,
    mask: u8,
    why: &'static str,
) -> fmi2Status {
    unsafe { with_instance::<M>(c, function, mask, |_| Err(why.to_string())) }
}

/// `fmi2DoStep`: synchronous; the inputs are held over the step.
///
/// # Safety
/// As [`with_instance`].
pub unsafe fn do_step<M: Model>(
    c: fmi2Component,
    t: fmi2Real,
    h: fmi2Real,
    _no_set_prior: fmi2Boolean,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, "fmi2DoStep", allowed::DO_STEP, |inst| {
            inst.do_step(t, h)?;
            Ok(fmi2Status::fmi2OK)
        })
    }
}

/// `fmi2Get*Status`. `doStep` is synchronous, so most kinds have no value: `fmi2Discard`.
///
/// # Safety
/// As [`with_instance`]; `value` must be NULL or writable.
pub unsafe fn get_status<M: Model, T>(
    c: fmi2Component,
    function: &'static str,
    kind: std::ffi::c_int,
    value: *mut T,
    answer: impl FnOnce(&Instance<M>, fmi2StatusKind) -> Option<T>,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, function, allowed::GET_STATUS, |inst| {
            if value.is_null() {
                return Err("value is NULL".into());
            }
            let kind =
                status_kind(kind).ok_or_else(|| format!("{kind} is not an fmi2StatusKind"))?;
            match answer(inst, kind) {
                Some(v) => {
                    *value = v;
                    Ok(fmi2Status::fmi2OK)
                }
                None => {
                    inst.log(
                        fmi2Status::fmi2Discard,
                        LOG_STATUS_WARNING,
                        &format!("{function}: status kind {kind:?} is not available (fmi2DoStep is synchronous)"),
                    );
                    Ok(fmi2Status::fmi2Discard)
                }
            }
        })
    }
}

impl<M: Model> Instance<M> {
    /// The current communication point.
    pub fn time(&self) -> f64 {
        self.core.time
    }

    /// The model's per-instance data (for tests and diagnostics).
    pub fn model(&self) -> &M {
        &self.model
    }
}

/// Reads the raw 4-byte `fmi2StatusKind` the importer passed. Values outside the enum are UB in
/// Rust if typed as the enum, so the exported functions take a `c_int` and convert here.
pub fn status_kind(raw: std::ffi::c_int) -> Option<fmi2StatusKind> {
    match raw {
        0 => Some(fmi2StatusKind::fmi2DoStepStatus),
        1 => Some(fmi2StatusKind::fmi2PendingStatus),
        2 => Some(fmi2StatusKind::fmi2LastSuccessfulTime),
        3 => Some(fmi2StatusKind::fmi2Terminated),
        _ => None,
    }
}
