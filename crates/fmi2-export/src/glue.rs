//! The generic FMI 2.0 glue: the standard's state machine, argument checks, logging, the input
//! policy and FMU states, for any [`Model`]; Co-Simulation here, the Model Exchange functions
//! over the same instance in [`crate::me`].
//!
//! The glue knows a model only through its variable table ([`crate::table::ModelInfo`]) and the
//! few functions of [`Model`]; [`crate::export_fmi2!`] turns a `Model` into the 44 `extern "C"`
//! functions of the standard.
//!
//! Policy (documented in the README): a refused call (wrong state, bad argument) returns
//! `fmi2Error`, logs why ([`Error`]), and changes nothing, so the importer may go on with the
//! instance. A finite input outside its [min, max] is clipped, with `fmi2Warning` and one message
//! the first time per variable and run. A panic inside the FMU is caught, logged, and puts the
//! instance in the fatal state (`fmi2Fatal`); only `fmi2FreeInstance` is then accepted.

pub use crate::error::Error;
// The model's side, re-exported: a binding names them through the glue.
pub use crate::model::{Derivatives, DiscreteState, Environment, Model, ModelError, Step, Values};
use crate::state;
pub use crate::state::{ComponentState, Phase};
use crate::table::{Causality, VarSpec, Variability, VariableType};
use fmi2_sys::*;
use std::collections::HashSet;
use std::ffi::{CStr, CString, c_char};
use std::panic::{AssertUnwindSafe, catch_unwind};

/// The states in which each function may be called (bit masks of [`Phase`]): the tables of the
/// standard for Co-Simulation (4.2.4) and Model Exchange (3.2.3; its event and continuous-time
/// modes, [`crate::me`]).
pub mod allowed {
    use super::Phase::*;
    /// A set of phases.
    pub type Mask = u16;
    const ANY: Mask = Instantiated as Mask
        | InitializationMode as Mask
        | StepComplete as Mask
        | StepInProgress as Mask
        | StepFailed as Mask
        | StepCanceled as Mask
        | Terminated as Mask
        | Error as Mask
        | ME_MODES;
    /// Model Exchange's event and continuous-time modes.
    pub const ME_MODES: Mask = EventMode as Mask | ContinuousTimeMode as Mask;
    const ALL_BUT_IN_PROGRESS: Mask = ANY & !(StepInProgress as Mask);
    pub const SET_DEBUG_LOGGING: Mask = ANY;
    pub const SETUP_EXPERIMENT: Mask = Instantiated as Mask;
    pub const ENTER_INITIALIZATION_MODE: Mask = Instantiated as Mask;
    pub const EXIT_INITIALIZATION_MODE: Mask = InitializationMode as Mask;
    pub const TERMINATE: Mask = StepComplete as Mask | StepFailed as Mask | ME_MODES;
    pub const RESET: Mask = ALL_BUT_IN_PROGRESS;
    pub const GET: Mask = InitializationMode as Mask
        | StepComplete as Mask
        | StepFailed as Mask
        | StepCanceled as Mask
        | Terminated as Mask
        | Error as Mask
        | ME_MODES;
    /// In continuous-time mode only continuous inputs (the glue checks the variable).
    pub const SET: Mask =
        Instantiated as Mask | InitializationMode as Mask | StepComplete as Mask | ME_MODES;
    pub const FMU_STATE: Mask = ALL_BUT_IN_PROGRESS;
    pub const DIRECTIONAL_DERIVATIVE: Mask = GET;
    pub const SET_REAL_INPUT_DERIVATIVES: Mask =
        Instantiated as Mask | InitializationMode as Mask | StepComplete as Mask;
    pub const GET_REAL_OUTPUT_DERIVATIVES: Mask = StepComplete as Mask
        | StepFailed as Mask
        | StepCanceled as Mask
        | Terminated as Mask
        | Error as Mask;
    pub const DO_STEP: Mask = StepComplete as Mask;
    pub const CANCEL_STEP: Mask = StepInProgress as Mask;
    pub const GET_STATUS: Mask =
        StepComplete as Mask | StepInProgress as Mask | StepFailed as Mask | Terminated as Mask;
    // Model Exchange (3.2.3).
    pub const ENTER_EVENT_MODE: Mask = ME_MODES;
    pub const NEW_DISCRETE_STATES: Mask = EventMode as Mask;
    pub const ENTER_CONTINUOUS_TIME_MODE: Mask = EventMode as Mask;
    pub const COMPLETED_INTEGRATOR_STEP: Mask = ContinuousTimeMode as Mask;
    pub const SET_TIME: Mask = ME_MODES;
    pub const SET_CONTINUOUS_STATES: Mask = ContinuousTimeMode as Mask;
    pub const GET_ME: Mask =
        InitializationMode as Mask | Terminated as Mask | Error as Mask | ME_MODES;
    /// The nominals are fixed by the model: FMI 2.0's table allows them before initialization
    /// too (PyFMI reads them right after fmi2Instantiate, to scale its tolerances).
    pub const GET_NOMINALS: Mask = GET_ME | Instantiated as Mask;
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

/// One instance of a model: what `fmi2Component` points to (the importer's "instance"; the
/// loader's `Instance` is the importer side).
pub struct Component<M: Model> {
    logger: Logger,
    logging_on: bool,
    /// One flag per category of `M::INFO.log_categories`.
    categories: Vec<bool>,
    /// Set after a panic: nothing but fmi2FreeInstance is accepted.
    fatal: bool,
    pub(crate) core: ComponentState,
    /// Instantiated as fmi2ModelExchange (else Co-Simulation).
    pub(crate) model_exchange: bool,
    /// FMU states handed out by this instance and not yet freed.
    states: HashSet<usize>,
    /// The model's per-instance data.
    pub(crate) model: M,
    /// Per variable of `M::INFO.variables`: a clipped input was reported in this run.
    warned: Vec<bool>,
    /// The last refusal, for diagnostics and for tests that match its variant.
    last_error: Option<Error>,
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

/// Relative tolerance on communication points: importers accumulate `t += h` in floating point.
fn time_tolerance(t: f64) -> f64 {
    1e-9 * t.abs().max(1.0)
}

/// A non-empty array of `n` elements, at a pointer that `is_null` or not, may be taken as a
/// slice: it is not NULL and not longer than [`MAX_NVR`].
fn check_array(is_null: bool, n: usize, what: &'static str) -> Result<(), Error> {
    if is_null {
        return Err(Error::NullArray { what, n });
    }
    if n > MAX_NVR {
        return Err(Error::TooManyElements {
            what,
            n,
            max: MAX_NVR,
        });
    }
    Ok(())
}

/// `*const T` with `n` elements as a slice; NULL is only allowed for `n == 0`.
///
/// # Safety
/// A non-null `p` must point to `n` readable elements.
unsafe fn slice_in<'a, T>(p: *const T, n: usize, what: &'static str) -> Result<&'a [T], Error> {
    if n == 0 {
        return Ok(&[]);
    }
    check_array(p.is_null(), n, what)?;
    // SAFETY: p is non-null and the caller guarantees n elements.
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

/// As [`slice_in`], for output arrays.
///
/// # Safety
/// A non-null `p` must point to `n` writable elements.
unsafe fn slice_out<'a, T>(p: *mut T, n: usize, what: &'static str) -> Result<&'a mut [T], Error> {
    if n == 0 {
        return Ok(&mut []);
    }
    check_array(p.is_null(), n, what)?;
    // SAFETY: p is non-null and the caller guarantees n writable elements.
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

/// The value to store for `x` set on the Real variable `var`, and whether it was clipped.
///
/// The input policy (README, C API): a finite input outside the XML's [min, max] is clipped to
/// it (a controller's rounding must not stop a co-simulation); a parameter outside is refused
/// (a parameter is set once, by a person or a script, and clipping it would silently simulate
/// another system); non-finite values are always refused. The model's own check sees the
/// value as stored.
fn checked_real<M: Model>(var: &VarSpec, x: f64) -> Result<(f64, bool), Error> {
    if !x.is_finite() {
        return Err(Error::NotFinite {
            name: var.name,
            value: x,
        });
    }
    let (stored, clipped) = within_range(var, x, x)?;
    M::check_real(var, stored).map_err(|source| Error::ValueRefused {
        name: var.name,
        value: stored,
        source,
    })?;
    Ok((stored, clipped))
}

/// As [`checked_real`], for an Integer (or Enumeration) variable.
fn checked_integer<M: Model>(var: &VarSpec, i: i32) -> Result<(i32, bool), Error> {
    let (stored, clipped) = within_range(var, f64::from(i), i)?;
    M::check_integer(var, stored).map_err(|source| Error::ValueRefused {
        name: var.name,
        value: f64::from(stored),
        source,
    })?;
    Ok((stored, clipped))
}

/// A value inside the range must be exactly what is stored; so `value` is returned untouched
/// and a bound only where it was crossed (bounds of Integers are integers: `T::from_bound`).
#[inline(always)]
fn within_range<T: Bound>(var: &VarSpec, x: f64, value: T) -> Result<(T, bool), Error> {
    // The common case, a value inside its range, in two compares and no select.
    let below = matches!(var.min, Some(min) if x < min);
    let above = matches!(var.max, Some(max) if x > max);
    if !(below | above) {
        return Ok((value, false));
    }
    outside_range(var, x)
}

/// [`within_range`] for a value below its minimum or above its maximum: clipped for an input,
/// refused otherwise. Out of line: a controller's rounding, not every set, comes here.
#[inline(never)]
fn outside_range<T: Bound>(var: &VarSpec, x: f64) -> Result<(T, bool), Error> {
    // Not below its minimum, so above its maximum (which is then declared).
    let below = matches!(var.min, Some(min) if x < min);
    let bound = if below {
        var.min.unwrap_or(f64::NEG_INFINITY)
    } else {
        var.max.unwrap_or(f64::INFINITY)
    };
    if var.causality == Causality::Input {
        return Ok((T::from_bound(bound), true));
    }
    let (name, value) = (var.name, x);
    Err(if below {
        Error::BelowMinimum {
            name,
            value,
            min: bound,
        }
    } else {
        Error::AboveMaximum {
            name,
            value,
            max: bound,
        }
    })
}

/// A min/max of the table as a value of the variable's type.
trait Bound: Copy {
    fn from_bound(b: f64) -> Self;
}

impl Bound for f64 {
    fn from_bound(b: f64) -> f64 {
        b
    }
}

impl Bound for i32 {
    /// The table's bounds of an Integer are the XML's integers, exact in f64.
    fn from_bound(b: f64) -> i32 {
        b as i32
    }
}

/// `[min, max]` for a message, `-inf`/`inf` where the XML declares no bound.
fn range_text(var: &VarSpec) -> String {
    format!(
        "[{}, {}]",
        var.min.unwrap_or(f64::NEG_INFINITY),
        var.max.unwrap_or(f64::INFINITY)
    )
}

/// A deserialized state must be one the instance could have been in: the checksum proves the
/// bytes intact, not that the importer did not write them. Refused: a phase the glue never
/// enters (a step in progress could not even be reset), non-finite times, an
/// input or parameter no set would have accepted, and inconsistent parameters in a state past
/// initialization (fmi2ExitInitializationMode would have refused them).
fn check_restored<M: Model>(core: &ComponentState, model_exchange: bool) -> Result<(), Error> {
    let bad = |why: String| Err(Error::ImpossibleState { why });
    // The glue never enters the other phases (fmi2DoStep is synchronous, refused calls change
    // nothing), so a state in one of them was not written by this FMU; set, stepInProgress
    // would leave an instance that accepts nothing but fmi2FreeInstance. An instance enters the
    // phases of its own interface only.
    let running = if model_exchange {
        matches!(core.phase, Phase::EventMode | Phase::ContinuousTimeMode)
    } else {
        core.phase == Phase::StepComplete
    };
    if !(running
        || matches!(
            core.phase,
            Phase::Instantiated | Phase::InitializationMode | Phase::Terminated
        ))
    {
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
            // The glue stores inputs clipped: a stored value outside the range was not stored
            // by it.
            VariableType::Real => {
                let x = core.values.real.get(var.slot).copied().unwrap_or(f64::NAN);
                match checked_real::<M>(var, x) {
                    Ok((_, false)) => {}
                    Ok((_, true)) => {
                        bad(format!("{} = {x} is outside {}", var.name, range_text(var)))?
                    }
                    Err(e) => bad(e.to_string())?,
                }
            }
            VariableType::Integer => {
                let i = core.values.integer.get(var.slot).copied().unwrap_or(0);
                match checked_integer::<M>(var, i) {
                    Ok((_, false)) => {}
                    Ok((_, true)) => {
                        bad(format!("{} = {i} is outside {}", var.name, range_text(var)))?
                    }
                    Err(e) => bad(e.to_string())?,
                }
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

impl<M: Model> Component<M> {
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
    fn check_phase(&mut self, function: &str, mask: allowed::Mask) -> Result<(), fmi2Status> {
        if self.core.phase as allowed::Mask & mask != 0 {
            Ok(())
        } else {
            Err(self.refuse_in_phase(function))
        }
    }

    #[cold]
    #[inline(never)]
    fn refuse_in_phase(&mut self, function: &str) -> fmi2Status {
        let e = if self.core.phase == Phase::Terminated && function == "fmi2Terminate" {
            Error::AlreadyTerminated
        } else {
            Error::NotAllowedInState {
                phase: self.core.phase,
            }
        };
        let status = self.error(&format!("{function}: {e}"));
        self.last_error = Some(e);
        status
    }

    pub(crate) fn refresh_outputs(&mut self) -> Result<(), Error> {
        if self.core.dirty {
            match self.core.phase {
                Phase::Instantiated => {}
                Phase::InitializationMode => {
                    M::check_parameters(&self.core.values).map_err(Error::Model)?;
                    self.model
                        .initialize(&mut self.core.values)
                        .map_err(Error::Model)?
                }
                _ if self.model_exchange => self.model.me_update_outputs(&mut self.core.values),
                _ => self.model.update_outputs(&mut self.core.values),
            }
            self.core.dirty = false;
        }
        Ok(())
    }

    /// The variable of type `ty` with reference `vr`. The error is built only on a miss (`ok_or`
    /// would build and drop an `Error` on every lookup: a third of a short call's instructions).
    #[inline(always)]
    pub(crate) fn lookup(
        &self,
        ty: VariableType,
        vr: fmi2ValueReference,
    ) -> Result<&'static VarSpec, Error> {
        match M::INFO.lookup(ty, vr) {
            Some(var) => Ok(var),
            None => Err(no_such_variable(ty, vr)),
        }
    }

    /// May `var` be set now? `Err` says why not.
    ///
    /// The common case is decided by two compares: an input may be set in every phase that
    /// allows a set, except a discrete one in continuous-time mode. Everything else (parameters,
    /// refusals) takes [`Component::check_settable_slow`], which decides the same for inputs.
    #[inline(always)]
    fn check_settable(&self, var: &VarSpec) -> Result<(), Error> {
        if var.causality == Causality::Input
            && (var.variability == Variability::Continuous
                || self.core.phase != Phase::ContinuousTimeMode)
        {
            return Ok(());
        }
        self.check_settable_slow(var)
    }

    /// [`Component::check_settable`] for any variable, out of line.
    #[inline(never)]
    fn check_settable_slow(&self, var: &VarSpec) -> Result<(), Error> {
        let initialized = !matches!(
            self.core.phase,
            Phase::Instantiated | Phase::InitializationMode
        );
        var.settable(initialized)
            .map_err(|why| Error::NotSettable {
                name: var.name,
                why,
            })?;
        if self.core.phase == Phase::ContinuousTimeMode
            && !(var.causality == Causality::Input && var.variability == Variability::Continuous)
        {
            return Err(Error::NotSettable {
                name: var.name,
                why: "in continuous-time mode only continuous inputs may be set (enter event mode first)",
            });
        }
        Ok(())
    }

    /// Writes `out[k]` for each `vr[k]` of storage type `ty` with `read(values, slot)`, after
    /// checking every reference first: a refused get writes nothing into the importer's array.
    fn get_values<C>(
        &mut self,
        ty: VariableType,
        vr: &[fmi2ValueReference],
        out: &mut [C],
        read: impl Fn(&Values, usize) -> C,
    ) -> Result<(), Error> {
        self.refresh_outputs()?;
        // A short call (a master reading its outputs) keeps the slots found by the check, so
        // each reference is looked up once.
        const SHORT: usize = 16;
        if vr.len() <= SHORT {
            let mut slots = [0usize; SHORT];
            for (r, slot) in vr.iter().zip(&mut slots) {
                *slot = self.lookup(ty, *r)?.slot;
            }
            for (slot, o) in slots.iter().zip(out.iter_mut()) {
                *o = read(&self.core.values, *slot);
            }
        } else {
            for r in vr {
                self.lookup(ty, *r)?;
            }
            for (r, o) in vr.iter().zip(out.iter_mut()) {
                let var = self.lookup(ty, *r)?;
                *o = read(&self.core.values, var.slot);
            }
        }
        Ok(())
    }

    /// Sets `vr[k]` of storage type `ty` to `val[k]`: `check` accepts each value (or says why
    /// not) and gives the value to store and whether it was clipped, before any is written, so
    /// a refused call sets nothing; then `write` stores them. A clipped input is reported once
    /// per variable and run (see [`Component::clipped`]).
    fn set_values<X: Copy + Default + std::fmt::Display>(
        &mut self,
        function: &str,
        ty: VariableType,
        vr: &[fmi2ValueReference],
        val: &[X],
        check: impl Fn(&VarSpec, X) -> Result<(X, bool), Error>,
        mut write: impl FnMut(&mut Values, usize, X),
    ) -> Result<fmi2Status, Error> {
        let mut status = fmi2Status::fmi2OK;
        // A short call (a master setting its inputs) keeps the slots found by the check, so
        // each reference is looked up once.
        const SHORT: usize = 8;
        if vr.len() <= SHORT {
            // The slots and values to store, and one bit per clipped value: the loop that
            // writes them tests no flag per value unless a value was clipped.
            let mut slots = [0usize; SHORT];
            let mut stores = [X::default(); SHORT];
            let mut clipped_bits = 0u8;
            let to = slots.iter_mut().zip(&mut stores);
            for (k, ((r, x), (slot, store))) in vr.iter().zip(val).zip(to).enumerate() {
                let var = self.lookup(ty, *r)?;
                self.check_settable(var)?;
                let (stored, clipped) = check(var, *x)?;
                *slot = var.slot;
                *store = stored;
                clipped_bits |= u8::from(clipped) << k;
            }
            for (slot, stored) in slots.iter().zip(&stores).take(vr.len()) {
                write(&mut self.core.values, *slot, *stored);
            }
            if clipped_bits != 0 {
                for k in (0..vr.len()).filter(|k| clipped_bits & (1 << k) != 0) {
                    status = self.clipped(function, ty, vr[k], val[k], stores[k], status);
                }
            }
        } else {
            for (r, x) in vr.iter().zip(val) {
                let var = self.lookup(ty, *r)?;
                self.check_settable(var)?;
                check(var, *x)?;
            }
            for (r, x) in vr.iter().zip(val) {
                let var = self.lookup(ty, *r)?;
                let (stored, clipped) = check(var, *x)?;
                write(&mut self.core.values, var.slot, stored);
                if clipped {
                    status = self.clipped(function, ty, *r, *x, stored, status);
                }
            }
        }
        self.core.dirty = true;
        Ok(status)
    }

    /// The input `vr` of type `ty` was set to `value`, outside its range, and `stored` clipped.
    /// The first time in a run (until fmi2Reset) for this variable: one fmi2Warning message in
    /// logStatusWarning naming the variable, the value and the range, and the call returns
    /// fmi2Warning. Later clips of the same variable are silent and return `status` (a
    /// controller's rounding at every step must not flood the log; `*_applied` outputs or a get
    /// show the value in use).
    #[cold]
    #[inline(never)]
    fn clipped<X: std::fmt::Display>(
        &mut self,
        function: &str,
        ty: VariableType,
        vr: fmi2ValueReference,
        value: X,
        stored: X,
        status: fmi2Status,
    ) -> fmi2Status {
        let Some(pos) = M::INFO.position(ty, vr) else {
            return status;
        };
        if std::mem::replace(&mut self.warned[pos], true) {
            return status;
        }
        let var = &M::INFO.variables[pos];
        self.log(
            fmi2Status::fmi2Warning,
            LOG_STATUS_WARNING,
            &format!(
                "{function}: {} = {value} is outside its range {}; clipped to {stored} (further \
                 values of {} outside the range are clipped without a message until fmi2Reset)",
                var.name,
                range_text(var),
                var.name
            ),
        );
        fmi2Status::fmi2Warning
    }

    fn get_real(&mut self, vr: &[fmi2ValueReference], out: &mut [f64]) -> Result<(), Error> {
        self.get_values(VariableType::Real, vr, out, |v, s| v.real[s])
    }

    fn set_real(&mut self, vr: &[fmi2ValueReference], val: &[f64]) -> Result<fmi2Status, Error> {
        self.set_values(
            "fmi2SetReal",
            VariableType::Real,
            vr,
            val,
            checked_real::<M>,
            |v, s, x| v.real[s] = x,
        )
    }

    fn get_integer(
        &mut self,
        vr: &[fmi2ValueReference],
        out: &mut [fmi2Integer],
    ) -> Result<(), Error> {
        self.get_values(VariableType::Integer, vr, out, |v, s| v.integer[s])
    }

    fn set_integer(
        &mut self,
        vr: &[fmi2ValueReference],
        val: &[fmi2Integer],
    ) -> Result<fmi2Status, Error> {
        self.set_values(
            "fmi2SetInteger",
            VariableType::Integer,
            vr,
            val,
            checked_integer::<M>,
            |v, s, i| v.integer[s] = i,
        )
    }

    fn get_boolean(
        &mut self,
        vr: &[fmi2ValueReference],
        out: &mut [fmi2Boolean],
    ) -> Result<(), Error> {
        self.get_values(VariableType::Boolean, vr, out, |v, s| {
            v.boolean[s] as fmi2Boolean
        })
    }

    fn set_boolean(
        &mut self,
        vr: &[fmi2ValueReference],
        val: &[fmi2Boolean],
    ) -> Result<fmi2Status, Error> {
        self.set_values(
            "fmi2SetBoolean",
            VariableType::Boolean,
            vr,
            val,
            |_, b| Ok((b, false)),
            |v, s, b| v.boolean[s] = b != fmi2False,
        )
    }

    /// The pointers written to `out` point into [`Component::strings_out`], which keeps them
    /// until the next fmi2GetString on this instance (FMI 2.0, 2.1.7: valid at least until the
    /// next call).
    fn get_string(
        &mut self,
        vr: &[fmi2ValueReference],
        out: &mut [fmi2String],
    ) -> Result<(), Error> {
        self.refresh_outputs()?;
        let mut copies = Vec::with_capacity(vr.len());
        for r in vr {
            let var = self.lookup(VariableType::String, *r)?;
            let text = &self.core.values.string[var.slot];
            copies.push(
                CString::new(text.as_str()).map_err(|_| Error::NulInString { name: var.name })?,
            );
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
    ) -> Result<fmi2Status, Error> {
        let mut texts = Vec::with_capacity(vr.len());
        for (k, (r, p)) in vr.iter().zip(val).enumerate() {
            let var = self.lookup(VariableType::String, *r)?;
            self.check_settable(var)?;
            // SAFETY: the importer passes NUL-terminated strings (c_str refuses NULL).
            let text = unsafe { c_str(*p, || format!("value[{k}]")) }?;
            texts.push((var.slot, text.to_string()));
        }
        for (slot, text) in texts {
            self.core.values.string[slot] = text;
        }
        self.core.dirty = true;
        Ok(fmi2Status::fmi2OK)
    }

    fn do_step(&mut self, t: f64, h: f64) -> Result<(), Error> {
        if !t.is_finite() {
            return Err(Error::TimeNotFinite { t });
        }
        if !(h.is_finite() && h > 0.0) {
            return Err(Error::BadStepSize { h });
        }
        if !(t + h).is_finite() {
            // The time would become infinite, and no step could ever follow.
            return Err(Error::StepEndOverflows { t, h });
        }
        let now = self.core.time;
        if (t - now).abs() > time_tolerance(now) {
            return Err(Error::NotCurrentTime { t, now });
        }
        if let Some(stop) = self.core.stop_time
            && t + h > stop + time_tolerance(stop)
        {
            return Err(Error::PastStopTime { t, h, stop });
        }
        // No refresh_outputs first: the model's do_step does not read the outputs and leaves
        // them up to date (see Model::do_step), so outputs pending after an input change would
        // only be computed to be overwritten. It is all-or-nothing: on Err it changed nothing
        // (and outputs still pending stay pending).
        if self.category_on(LOG_EVENTS) {
            return self.do_step_logged(t, h);
        }
        self.model
            .do_step(&mut self.core.values, Step { t, h, events: None })
            .map_err(Error::Model)?;
        self.stepped(t + h);
        Ok(())
    }

    /// [`Component::do_step`] with `logEvents` on: the model's events are collected during the
    /// step and logged after it (out of line: no event vector to create and drop per step
    /// otherwise).
    #[cold]
    #[inline(never)]
    fn do_step_logged(&mut self, t: f64, h: f64) -> Result<(), Error> {
        let mut events = Vec::new();
        let mut sink = |e: String| events.push(e);
        self.model
            .do_step(
                &mut self.core.values,
                Step {
                    t,
                    h,
                    events: Some(&mut sink),
                },
            )
            .map_err(Error::Model)?;
        self.stepped(t + h);
        for e in events {
            self.log(fmi2Status::fmi2OK, LOG_EVENTS, &e);
        }
        Ok(())
    }

    /// After a successful model step to `time`: the outputs are those of the new state.
    #[inline]
    fn stepped(&mut self, time: f64) {
        debug_assert!(
            self.core.values.real.iter().all(|x| x.is_finite()),
            "the model let an infinite value out of a step"
        );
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
    mask: allowed::Mask,
    f: impl FnOnce(&mut Component<M>) -> Result<fmi2Status, Error>,
) -> fmi2Status {
    if c.is_null() {
        return fmi2Status::fmi2Error;
    }
    // SAFETY: per the contract above, c is a live Component<M> that no one else is using
    // (FMI forbids concurrent calls on one instance).
    let inst = unsafe { &mut *(c as *mut Component<M>) };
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
        Ok(Err(e)) => {
            let status = inst.error(&format!("{function}: {e}"));
            inst.last_error = Some(e);
            status
        }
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

/// A reference no variable of type `ty` has: out of line, off the path of every lookup.
#[cold]
#[inline(never)]
fn no_such_variable(ty: VariableType, vr: fmi2ValueReference) -> Error {
    Error::NoSuchVariable { ty, vr }
}

/// A NUL-terminated C string as `&str`, or an error naming the argument.
///
/// # Safety
/// A non-null `s` must point to a NUL-terminated string.
unsafe fn c_str<'a>(s: fmi2String, what: impl FnOnce() -> String) -> Result<&'a str, Error> {
    if s.is_null() {
        return Err(Error::NullArgument { what: what() });
    }
    // SAFETY: non-null, NUL-terminated per the contract.
    unsafe { CStr::from_ptr(s) }
        .to_str()
        .map_err(|_| Error::NotUtf8 { what: what() })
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
        let name = match unsafe { c_str(instance_name, || "instanceName".into()) } {
            Ok(n) if !n.is_empty() => Ok(n.to_string()),
            Ok(_) => Err(Error::EmptyInstanceName),
            Err(e) => Err(e),
        };
        let logger = Logger {
            name: CString::new(name.as_deref().unwrap_or("?")).unwrap_or_default(),
            logger: cb.logger,
            env: cb.componentEnvironment,
        };
        let refuse = |e: Error| {
            logger.log(
                fmi2Status::fmi2Error,
                LOG_STATUS_ERROR,
                &format!("fmi2Instantiate: {e}; no instance was created"),
            );
            std::ptr::null_mut()
        };
        let name = match name {
            Ok(n) => n,
            Err(e) => return refuse(e),
        };
        let model_exchange = fmu_type == fmi2Type::fmi2ModelExchange as std::ffi::c_int;
        if fmu_type != fmi2Type::fmi2CoSimulation as std::ffi::c_int
            && !(model_exchange && M::ME.is_some())
        {
            return refuse(Error::NotCoSimulation {
                model_identifier: M::INFO.model_identifier,
                fmu_type,
                model_exchange: fmu_type == fmi2Type::fmi2ModelExchange as std::ffi::c_int,
            });
        }
        match unsafe { c_str(fmu_guid, || "fmuGUID".into()) } {
            Ok(g) if g == M::INFO.guid => {}
            Ok(g) => {
                return refuse(Error::GuidMismatch {
                    got: g.to_string(),
                    expected: M::INFO.guid,
                });
            }
            Err(e) => return refuse(e),
        }
        // NULL is allowed: an FMU without resources needs no location.
        let resource_location = if fmu_resource_location.is_null() {
            None
        } else {
            match unsafe { c_str(fmu_resource_location, || "fmuResourceLocation".into()) } {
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
            Err(e) => return refuse(Error::Model(e)),
        };
        let inst = Box::new(Component::<M> {
            logger,
            logging_on: logging_on != fmi2False,
            // As loggingOn: otherwise fmi2SetDebugLogging(true, ["logEvents"]) after
            // loggingOn = false would turn on every category, not just logEvents.
            categories: vec![logging_on != fmi2False; M::INFO.log_categories.len()],
            fatal: false,
            core: ComponentState::fresh(M::INFO, M::DISCRETE_STATES),
            model_exchange,
            states: HashSet::new(),
            model,
            warned: vec![false; M::INFO.variables.len()],
            last_error: None,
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
        let inst = unsafe { Box::from_raw(c as *mut Component<M>) };
        for s in &inst.states {
            // SAFETY: every registered pointer came from Box::into_raw of a ComponentState.
            drop(unsafe { Box::from_raw(*s as *mut ComponentState) });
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
                    let name = c_str(*cat, || format!("categories[{k}]"))?;
                    let i = M::INFO
                        .log_categories
                        .iter()
                        .position(|c| *c == name)
                        .ok_or_else(|| Error::UnknownLogCategory {
                            name: name.to_string(),
                            declared: M::INFO.log_categories,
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
                    return Err(Error::StartTimeNotFinite { start: start_time });
                }
                let stop = if stop_time_defined != fmi2False {
                    if !(stop_time.is_finite() && stop_time >= start_time) {
                        return Err(Error::BadStopTime {
                            start: start_time,
                            stop: stop_time,
                        });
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
                M::check_parameters(&values).map_err(Error::Model)?;
                inst.model.initialize(&mut values).map_err(Error::Model)?;
                inst.core.values = values;
                // Model Exchange continues in event mode (the initial event iteration).
                inst.core.phase = if inst.model_exchange {
                    Phase::EventMode
                } else {
                    Phase::StepComplete
                };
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
            inst.core = ComponentState::fresh(M::INFO, M::DISCRETE_STATES);
            // A new run: a clipped input is reported again.
            inst.warned.iter_mut().for_each(|w| *w = false);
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
                    inst.$setm(vr, val)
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
                return Err(Error::NullArgument {
                    what: "FMUstate".into(),
                });
            }
            inst.store_state(state, inst.core.clone())?;
            Ok(fmi2Status::fmi2OK)
        })
    }
}

impl<M: Model> Component<M> {
    /// Writes `core` into the state `*slot` (reusing it when it is ours, else a new one).
    ///
    /// # Safety
    /// `slot` must point to a writable `fmi2FMUstate`.
    unsafe fn store_state(
        &mut self,
        slot: *mut fmi2FMUstate,
        core: ComponentState,
    ) -> Result<(), Error> {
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

    fn our_state(&mut self, s: fmi2FMUstate) -> Result<&mut ComponentState, Error> {
        if s.is_null() {
            return Err(Error::NullArgument {
                what: "FMUstate".into(),
            });
        }
        if !self.states.contains(&(s as usize)) {
            return Err(Error::ForeignFmuState {
                address: s as usize,
            });
        }
        // SAFETY: registered pointers are live Boxes of ComponentState owned by this instance.
        Ok(unsafe { &mut *(s as *mut ComponentState) })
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
                .map_err(Error::Model)?;
            inst.core = core;
            // Outputs saved up to date are computed again: they depend on the model's
            // per-instance data too (Model Exchange's mode), which `restored` just rebuilt from
            // the values, and were computed with the data of that time. From the same values
            // and data they come out the same, so the state reads back as it was saved. Should
            // that fail, they stay pending, and the next get says why.
            if !inst.core.dirty {
                inst.core.dirty = true;
                let _ = inst.refresh_outputs();
            }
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
            drop(Box::from_raw(*state as *mut ComponentState));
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
                    return Err(Error::NullArgument {
                        what: "size".into(),
                    });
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
                return Err(Error::BufferTooSmall {
                    size,
                    needed: data.len(),
                });
            }
            if bytes.is_null() {
                return Err(Error::NullArgument {
                    what: "serializedState".into(),
                });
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
                return Err(Error::NullArgument {
                    what: "FMUstate".into(),
                });
            }
            if bytes.is_null() {
                return Err(Error::NullArgument {
                    what: "serializedState".into(),
                });
            }
            if size > isize::MAX as usize {
                // No buffer is this large; a slice of it would be undefined behaviour (and
                // aborts the process in debug builds).
                return Err(Error::ImpossibleSize { size });
            }
            let data = std::slice::from_raw_parts(bytes as *const u8, size);
            let core = state::deserialize(M::INFO, M::DISCRETE_STATES, data)?;
            check_restored::<M>(&core, inst.model_exchange)?;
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
                let slots = |vrs: &[u32], wanted: Causality| -> Result<Vec<usize>, Error> {
                    vrs.iter()
                        .map(|r| {
                            let var = inst.lookup(VariableType::Real, *r)?;
                            if var.causality == wanted {
                                Ok(var.slot)
                            } else {
                                Err(Error::WrongCausality {
                                    name: var.name,
                                    vr: *r,
                                    causality: var.causality,
                                    wanted,
                                })
                            }
                        })
                        .collect()
                };
                let us = slots(unknown, Causality::Output)?;
                // Model Exchange: the continuous states are knowns too (the Jacobian of the
                // derivatives).
                let ks = match M::ME.filter(|_| inst.model_exchange) {
                    Some(me) => known
                        .iter()
                        .map(|r| {
                            let var = inst.lookup(VariableType::Real, *r)?;
                            if me.states.contains(&var.slot) {
                                Ok(var.slot)
                            } else {
                                slots(std::slice::from_ref(r), Causality::Input).map(|s| s[0])
                            }
                        })
                        .collect::<Result<Vec<_>, Error>>()?,
                    None => slots(known, Causality::Input)?,
                };
                inst.refresh_outputs()?;
                let request = Derivatives {
                    model_exchange: inst.model_exchange,
                    unknown: &us,
                    known: &ks,
                    dv_known: dk,
                    dv_unknown: du,
                };
                inst.model
                    .directional_derivative(&inst.core.values, request)
                    .map_err(Error::Model)?;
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
    mask: allowed::Mask,
    why: &'static str,
) -> fmi2Status {
    unsafe { with_instance::<M>(c, function, mask, |_| Err(Error::Unsupported(why))) }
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
    answer: impl FnOnce(&Component<M>, fmi2StatusKind) -> Option<T>,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, function, allowed::GET_STATUS, |inst| {
            if value.is_null() {
                return Err(Error::NullArgument {
                    what: "value".into(),
                });
            }
            let kind = status_kind(kind).ok_or(Error::NotAStatusKind(kind))?;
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

impl<M: Model> Component<M> {
    /// The current communication point.
    pub fn time(&self) -> f64 {
        self.core.time
    }

    /// The state of the instance (for a glue of another FMI version layered on this one).
    pub fn phase(&self) -> Phase {
        self.core.phase
    }

    /// Whether the instance was instantiated for Model Exchange.
    pub fn is_model_exchange(&self) -> bool {
        self.model_exchange
    }

    /// A panic made the instance unusable: only fmi2FreeInstance is accepted.
    pub fn is_fatal(&self) -> bool {
        self.fatal
    }

    /// Why the last refused call on this instance was refused (its message went to the log).
    pub fn last_error(&self) -> Option<&Error> {
        self.last_error.as_ref()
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
