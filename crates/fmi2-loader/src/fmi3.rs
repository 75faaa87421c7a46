//! FMI 3.0 Co-Simulation, on the loader's FMI 2.0 layers: the same archive extraction, shared
//! library loading, model description (FMI 3.0's read into the FMI 2.0 model by
//! [`ModelDescription::from_fmi3_xml`]), log sink ([`CallbackEnvironment`], with FMI 3.0's
//! non-variadic logger) and errors; [`run`](crate::run) drives either version.
//!
//! What it covers: what a Co-Simulation run needs. Instantiation without event mode and without
//! early return, initialization, `fmi3DoStep`, termination, and get/set of the scalar
//! `Float64`, `Int32`, `Boolean` and `String` variables (the types the model description reader
//! accepts). Model Exchange, Scheduled Execution, FMU states, clocks and arrays are not
//! implemented.

use std::ffi::c_void;
use std::path::{Path, PathBuf};
use std::ptr::NonNull;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use fmi2_schema::{ModelDescription, Value, VariableType};
use fmi2_sys::fmi2Status;
use fmi3_sys::*;

use crate::error::{Error, FmiError, LoadError};
use crate::fmu::{Extracted, debug_fmu, fmi3_platform_tuple, load_binary, open_archive};
use crate::functions::required_functions;
use crate::instance::{CStrings, StepOutcome, c_string, check_lengths, copy_string};
use crate::logger::{CallbackEnvironment, LogMessage, log_message_fmi3};

required_functions! {
    /// The FMI 3.0 functions a Co-Simulation run calls, resolved at load; all required (else
    /// [`LoadError::MissingFmi3Symbols`] naming every missing one).
    #[derive(Clone, Copy)]
    struct Fmi3CsFunctions,
    missing: |path, symbols| LoadError::MissingFmi3Symbols { path, symbols },
    {
        fmi3InstantiateCoSimulation: fmi3InstantiateCoSimulationTYPE,
        fmi3FreeInstance: fmi3FreeInstanceTYPE,
        fmi3EnterInitializationMode: fmi3EnterInitializationModeTYPE,
        fmi3ExitInitializationMode: fmi3ExitInitializationModeTYPE,
        fmi3Terminate: fmi3TerminateTYPE,
        fmi3DoStep: fmi3DoStepTYPE,
        fmi3GetFloat64: fmi3GetFloat64TYPE,
        fmi3SetFloat64: fmi3SetFloat64TYPE,
        fmi3GetInt32: fmi3GetInt32TYPE,
        fmi3SetInt32: fmi3SetInt32TYPE,
        fmi3GetBoolean: fmi3GetBooleanTYPE,
        fmi3SetBoolean: fmi3SetBooleanTYPE,
        fmi3GetString: fmi3GetStringTYPE,
        fmi3SetString: fmi3SetStringTYPE,
    }
}

/// The loaded library, shared by the [`Fmu3`] and its instances (fields drop in order: the
/// library is unloaded before the extracted directory is removed).
struct Library3 {
    functions: Fmi3CsFunctions,
    /// Set once any call returned `fmi3Fatal`: no further call into the FMU, and the library is
    /// never unloaded (as for FMI 2.0).
    fatal: AtomicBool,
    lib: Option<libloading::Library>,
    _dir: Option<tempfile::TempDir>,
}

impl Drop for Library3 {
    fn drop(&mut self) {
        if self.fatal.load(Ordering::SeqCst) {
            if let Some(lib) = self.lib.take() {
                std::mem::forget(lib);
            }
        }
    }
}

/// An opened FMI 3.0 FMU: its model description (in the FMI 2.0 model) and the loaded binary
/// of its Co-Simulation interface.
pub struct Fmu3 {
    lib: Arc<Library3>,
    md: Arc<ModelDescription>,
    root: PathBuf,
}

impl std::fmt::Debug for Fmu3 {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        debug_fmu(f, "Fmu3", &self.md, &self.root).finish()
    }
}

impl Fmu3 {
    /// Opens an FMI 3.0 `.fmu` archive: extracts it (as [`Fmu::open`](crate::Fmu::open) does),
    /// reads its model description and loads `binaries/<platform tuple>/<modelIdentifier>` of
    /// `<CoSimulation>`.
    pub fn open(path: impl AsRef<Path>) -> Result<Fmu3, LoadError> {
        open_archive(
            path.as_ref(),
            ModelDescription::from_fmi3_xml,
            Fmu3::load_parsed,
        )
    }

    pub(crate) fn load_parsed(dir: Extracted, md: ModelDescription) -> Result<Fmu3, LoadError> {
        let Extracted { root, guard } = dir;
        let identifier = md
            .co_simulation_identifier()
            .ok_or(LoadError::NotFmi3CoSimulation)?;
        let folder = fmi3_platform_tuple().ok_or(LoadError::UnsupportedFmi3Platform {
            os: std::env::consts::OS,
            arch: std::env::consts::ARCH,
        })?;
        // SAFETY: loading runs the library's initialisers (trusting the FMU's code is inherent
        // in importing it).
        let (binary, lib) = unsafe { load_binary(&root, folder, identifier) }?;
        // SAFETY: an FMI 3.0 binary exports these names with the standard's signatures.
        let functions = unsafe { Fmi3CsFunctions::resolve(&lib, &binary) }?;
        Ok(Fmu3 {
            lib: Arc::new(Library3 {
                functions,
                fatal: AtomicBool::new(false),
                lib: Some(lib),
                _dir: guard,
            }),
            md: Arc::new(md),
            root,
        })
    }

    pub fn model_description(&self) -> &ModelDescription {
        &self.md
    }

    /// The directory the FMU was extracted to.
    pub fn directory(&self) -> &Path {
        &self.root
    }

    /// The `resourcePath` of `fmi3InstantiateCoSimulation`: the absolute path of `resources/`
    /// with a trailing separator (FMI 3.0 passes a path, not a URI).
    pub fn resource_path(&self) -> String {
        let mut p = self.root.join("resources").to_string_lossy().into_owned();
        p.push(std::path::MAIN_SEPARATOR);
        p
    }

    /// `fmi3InstantiateCoSimulation`, not visible, without event mode and early return.
    pub fn instantiate(&self, instance_name: &str, logging_on: bool) -> Result<Instance3, Error> {
        if self.lib.fatal.load(Ordering::SeqCst) {
            return Err(Error::FatalEarlier);
        }
        let c_name = c_string(instance_name)?;
        let token = c_string(&self.md.guid)?;
        let resources = c_string(&self.resource_path())?;
        let env = CallbackEnvironment::new();
        env.set_fmi3_instance_name(instance_name);
        // SAFETY: the strings are NUL-terminated and live during the call; the environment
        // pointer and the logger stay valid until after fmi3FreeInstance (the instance holds
        // `env`); no required intermediate variables (NULL, 0).
        let instance = unsafe {
            (self.lib.functions.fmi3InstantiateCoSimulation)(
                c_name.as_ptr(),
                token.as_ptr(),
                resources.as_ptr(),
                false,
                logging_on,
                false,
                false,
                std::ptr::null(),
                0,
                env.environment_pointer(),
                Some(log_message_fmi3),
                None,
            )
        };
        let Some(instance) = NonNull::new(instance) else {
            return Err(Error::Instantiate3Failed {
                instance_name: instance_name.to_owned(),
                log: env.take_messages(),
            });
        };
        Ok(Instance3 {
            instance,
            lib: self.lib.clone(),
            env,
            md: self.md.clone(),
        })
    }
}

/// The type of `fmi3Get<Type>` for the values `T`.
type Get3<T> = unsafe extern "C" fn(
    fmi3Instance,
    *const fmi3ValueReference,
    usize,
    *mut T,
    usize,
) -> fmi3Status;
/// The type of `fmi3Set<Type>` for the values `T`.
type Set3<T> = unsafe extern "C" fn(
    fmi3Instance,
    *const fmi3ValueReference,
    usize,
    *const T,
    usize,
) -> fmi3Status;

/// How an `fmi3DoStep` that did not fail ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Step3 {
    /// `Completed` for `fmi3OK`/`fmi3Warning` without `terminateSimulation`; `Discarded` for
    /// `fmi3Discard` or a request to terminate.
    pub outcome: StepOutcome,
    pub terminate_simulation: bool,
    /// `lastSuccessfulTime`: the time the FMU reached.
    pub last_successful_time: f64,
}

/// One FMI 3.0 Co-Simulation instance; dropping it calls `fmi3FreeInstance`.
pub struct Instance3 {
    instance: NonNull<c_void>,
    lib: Arc<Library3>,
    /// Dropped after `fmi3FreeInstance` (see `Drop`): the FMU may log while being freed.
    env: Arc<CallbackEnvironment>,
    md: Arc<ModelDescription>,
}

// SAFETY: the instance pointer is only used through `&mut self` (no two calls overlap); FMI 3.0
// instances, like FMI 2.0's, have no thread affinity.
unsafe impl Send for Instance3 {}

impl Drop for Instance3 {
    fn drop(&mut self) {
        if !self.lib.fatal.load(Ordering::SeqCst) {
            // SAFETY: the instance came from this library and is freed once, here.
            unsafe { (self.lib.functions.fmi3FreeInstance)(self.instance.as_ptr()) };
        }
    }
}

impl Instance3 {
    pub fn model_description(&self) -> &ModelDescription {
        &self.md
    }

    /// Removes and returns the messages the FMU logged.
    pub fn take_log(&self) -> Vec<LogMessage> {
        self.env.take_messages()
    }

    /// Calls `f` (unless a call returned `fmi3Fatal` before); its status and the log position
    /// before the call.
    fn call_raw(
        &mut self,
        f: impl FnOnce(&Fmi3CsFunctions, fmi3Instance) -> fmi3Status,
    ) -> Result<(fmi3Status, u64), Error> {
        if self.lib.fatal.load(Ordering::SeqCst) {
            return Err(Error::FatalEarlier);
        }
        let seq = self.env.next_seq();
        let status = fmi3Status::from_raw(f(&self.lib.functions, self.instance.as_ptr()).0);
        if status == fmi3Status::fmi3Fatal {
            self.lib.fatal.store(true, Ordering::SeqCst);
        }
        Ok((status, seq))
    }

    fn error(&self, function: &'static str, status: fmi3Status, seq: u64) -> Error {
        Error::Fmi(FmiError {
            function,
            status: fmi2Status::from_raw(status.0),
            log: self.env.messages_since(seq),
        })
    }

    /// `fmi3OK` and `fmi3Warning` are success, anything else an [`FmiError`].
    fn call(
        &mut self,
        function: &'static str,
        f: impl FnOnce(&Fmi3CsFunctions, fmi3Instance) -> fmi3Status,
    ) -> Result<(), Error> {
        let (status, seq) = self.call_raw(f)?;
        match status {
            fmi3Status::fmi3OK | fmi3Status::fmi3Warning => Ok(()),
            s => Err(self.error(function, s, seq)),
        }
    }

    /// `fmi3EnterInitializationMode` (which takes FMI 2.0's `fmi2SetupExperiment` arguments).
    pub fn enter_initialization_mode(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Result<(), Error> {
        // SAFETY: plain values.
        self.call("fmi3EnterInitializationMode", |f, i| unsafe {
            (f.fmi3EnterInitializationMode)(
                i,
                tolerance.is_some(),
                tolerance.unwrap_or(0.0),
                start_time,
                stop_time.is_some(),
                stop_time.unwrap_or(0.0),
            )
        })
    }

    pub fn exit_initialization_mode(&mut self) -> Result<(), Error> {
        // SAFETY: the instance is valid.
        self.call("fmi3ExitInitializationMode", |f, i| unsafe {
            (f.fmi3ExitInitializationMode)(i)
        })
    }

    pub fn terminate(&mut self) -> Result<(), Error> {
        // SAFETY: the instance is valid.
        self.call("fmi3Terminate", |f, i| unsafe { (f.fmi3Terminate)(i) })
    }

    /// `fmi3DoStep`; `fmi3Discard` and a request to terminate are outcomes, not errors.
    pub fn do_step(
        &mut self,
        current_communication_point: f64,
        communication_step_size: f64,
    ) -> Result<Step3, Error> {
        let mut event_handling_needed = false;
        let mut terminate_simulation = false;
        let mut early_return = false;
        let mut last_successful_time = current_communication_point;
        let (status, seq) = self.call_raw(|f, i| {
            // SAFETY: the out-pointers are valid for the call.
            unsafe {
                (f.fmi3DoStep)(
                    i,
                    current_communication_point,
                    communication_step_size,
                    true,
                    &mut event_handling_needed,
                    &mut terminate_simulation,
                    &mut early_return,
                    &mut last_successful_time,
                )
            }
        })?;
        match status {
            fmi3Status::fmi3OK | fmi3Status::fmi3Warning if !terminate_simulation => Ok(Step3 {
                outcome: StepOutcome::Completed,
                terminate_simulation,
                last_successful_time: current_communication_point + communication_step_size,
            }),
            fmi3Status::fmi3OK | fmi3Status::fmi3Warning | fmi3Status::fmi3Discard => Ok(Step3 {
                outcome: StepOutcome::Discarded,
                terminate_simulation,
                last_successful_time,
            }),
            s => Err(self.error("fmi3DoStep", s, seq)),
        }
    }

    /// `function` (`fmi3Get<Type>`, of the table by `get`): one value per (scalar) reference,
    /// each `init` before the call.
    fn get_values<T: Clone>(
        &mut self,
        function: &'static str,
        get: fn(&Fmi3CsFunctions) -> Get3<T>,
        vrs: &[fmi3ValueReference],
        init: T,
    ) -> Result<Vec<T>, Error> {
        let mut out = vec![init; vrs.len()];
        // SAFETY: one value per (scalar) reference.
        self.call(function, |f, i| unsafe {
            get(f)(i, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), out.len())
        })?;
        Ok(out)
    }

    /// `function` (`fmi3Set<Type>`, of the table by `set`): one value per reference.
    fn set_values<T>(
        &mut self,
        function: &'static str,
        set: fn(&Fmi3CsFunctions) -> Set3<T>,
        vrs: &[fmi3ValueReference],
        values: &[T],
    ) -> Result<(), Error> {
        check_lengths(function, vrs.len(), values.len())?;
        // SAFETY: one value per reference (pointed-to strings live during the call; the FMU
        // copies them).
        self.call(function, |f, i| unsafe {
            set(f)(i, vrs.as_ptr(), vrs.len(), values.as_ptr(), values.len())
        })
    }

    pub fn get_float64(&mut self, vrs: &[fmi3ValueReference]) -> Result<Vec<f64>, Error> {
        self.get_values("fmi3GetFloat64", |f| f.fmi3GetFloat64, vrs, 0.0)
    }

    pub fn get_int32(&mut self, vrs: &[fmi3ValueReference]) -> Result<Vec<i32>, Error> {
        self.get_values("fmi3GetInt32", |f| f.fmi3GetInt32, vrs, 0)
    }

    pub fn get_boolean(&mut self, vrs: &[fmi3ValueReference]) -> Result<Vec<bool>, Error> {
        // Read as bytes, so that a value other than 0/1 from the FMU is not an invalid `bool`.
        let mut raw = vec![0u8; vrs.len()];
        // SAFETY: one value per (scalar) reference; a C `bool` is one byte.
        self.call("fmi3GetBoolean", |f, i| unsafe {
            (f.fmi3GetBoolean)(
                i,
                vrs.as_ptr(),
                vrs.len(),
                raw.as_mut_ptr().cast::<fmi3Boolean>(),
                raw.len(),
            )
        })?;
        Ok(raw.into_iter().map(|b| b != 0).collect())
    }

    pub fn get_string(&mut self, vrs: &[fmi3ValueReference]) -> Result<Vec<String>, Error> {
        let ptrs = self.get_values("fmi3GetString", |f| f.fmi3GetString, vrs, std::ptr::null())?;
        ptrs.into_iter()
            // SAFETY: the FMU returned NULL or NUL-terminated strings valid until the next call.
            .map(|p| unsafe { copy_string("fmi3GetString", p) })
            .collect()
    }

    pub fn set_float64(&mut self, vrs: &[fmi3ValueReference], values: &[f64]) -> Result<(), Error> {
        self.set_values("fmi3SetFloat64", |f| f.fmi3SetFloat64, vrs, values)
    }

    pub fn set_int32(&mut self, vrs: &[fmi3ValueReference], values: &[i32]) -> Result<(), Error> {
        self.set_values("fmi3SetInt32", |f| f.fmi3SetInt32, vrs, values)
    }

    pub fn set_boolean(
        &mut self,
        vrs: &[fmi3ValueReference],
        values: &[bool],
    ) -> Result<(), Error> {
        self.set_values("fmi3SetBoolean", |f| f.fmi3SetBoolean, vrs, values)
    }

    pub fn set_string<S: AsRef<str>>(
        &mut self,
        vrs: &[fmi3ValueReference],
        values: &[S],
    ) -> Result<(), Error> {
        // Also before the conversion, so that a length mismatch is reported before a NUL byte.
        check_lengths("fmi3SetString", vrs.len(), values.len())?;
        let strings = CStrings::new(values)?;
        self.set_values("fmi3SetString", |f| f.fmi3SetString, vrs, &strings.pointers)
    }

    /// The value reference of `name`, checking that it is accessed as `access` (as
    /// [`Instance::value_reference`](crate::Instance::value_reference)).
    pub fn value_reference(&self, name: &str, access: VariableType) -> Result<u32, Error> {
        crate::instance::value_reference_in(&self.md, name, access)
    }

    /// Sets a variable by name; the value's type must be the variable's.
    pub fn set_value(&mut self, name: &str, value: &Value) -> Result<(), Error> {
        match value {
            Value::Real(v) => {
                let vr = self.value_reference(name, VariableType::Real)?;
                self.set_float64(&[vr], &[*v])
            }
            Value::Integer(v) => {
                let vr = self.value_reference(name, VariableType::Integer)?;
                self.set_int32(&[vr], &[*v])
            }
            Value::Boolean(v) => {
                let vr = self.value_reference(name, VariableType::Boolean)?;
                self.set_boolean(&[vr], &[*v])
            }
            Value::String(v) => {
                let vr = self.value_reference(name, VariableType::String)?;
                self.set_string(&[vr], &[v])
            }
        }
    }
}
