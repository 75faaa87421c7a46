//! The packaged FMU's binary for the platform this test is compiled for, through its C API.
//!
//! Compiled for `x86_64-pc-windows-gnu` and run under Wine (`scripts/win64-test`, or
//! `cargo test --release --target x86_64-pc-windows-gnu --test win64_fmu` with the runner of
//! `.cargo/config.toml`), it loads `binaries/win64/VehicleBody.dll` from `fmus/VehicleBody.fmu`:
//! the Windows binary, tested for real. Compiled natively on Linux it loads
//! `binaries/linux64/VehicleBody.so` from the same FMU and writes the reference for the
//! bit-identity check: one fixed scenario's outputs as hex `f64` bits, which the Windows run
//! compares against its own, value by value.
//!
//! Package first: `cargo run --release -- package --platform all`.
#![deny(unsafe_op_in_unsafe_fn)]

use std::ffi::{CStr, CString, c_int, c_void};
use std::path::{Path, PathBuf};
use std::sync::{Mutex, OnceLock};
use vehicle_body::fmi2::types::*;
use vehicle_body::package::PLATFORMS;
use vehicle_body::vehicle::MODEL_INFO;

// ---------------------------------------------------------------------------------------------
// Loading: the FMU's binary for this platform, unzipped once per test process.

/// The platform folder, binary name and file of this test's own platform.
#[cfg(windows)]
const PLATFORM: &str = "win64";
#[cfg(windows)]
const EXT: &str = "dll";
#[cfg(not(windows))]
const PLATFORM: &str = "linux64";
#[cfg(not(windows))]
const EXT: &str = "so";

/// `VEHICLE_BODY_FMU` or the crate's `fmus/VehicleBody.fmu`.
fn fmu_path() -> PathBuf {
    std::env::var_os("VEHICLE_BODY_FMU")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("fmus/VehicleBody.fmu"))
}

/// Scratch space of this test, shared by the native and the cross-compiled run:
/// `<target dir>/tmp/win64_fmu`. (`CARGO_TARGET_TMPDIR` is `<target dir>/<triple>/tmp` when
/// cross-compiling.) An absolute Linux path: under Wine it is reached through the drive Z:,
/// which maps `/`.
fn scratch() -> PathBuf {
    let tmp = Path::new(env!("CARGO_TARGET_TMPDIR"));
    let mut target = tmp.parent().unwrap_or(tmp);
    let is_triple = |d: &Path| {
        let name = d.file_name().and_then(|n| n.to_str());
        PLATFORMS.iter().any(|p| Some(p.target) == name)
    };
    if is_triple(target) {
        target = target.parent().unwrap_or(target);
    }
    target.join("tmp").join("win64_fmu")
}

/// FNV-1a 64 of a file, to tie the two platforms' results to the same FMU.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ *b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

struct Fmu {
    fmu_hash: u64,
    get_types_platform: fmi2GetTypesPlatformTYPE,
    get_version: fmi2GetVersionTYPE,
    instantiate: unsafe extern "C" fn(
        fmi2String,
        c_int,
        fmi2String,
        fmi2String,
        *const fmi2CallbackFunctions,
        fmi2Boolean,
        fmi2Boolean,
    ) -> fmi2Component,
    free_instance: fmi2FreeInstanceTYPE,
    setup_experiment: fmi2SetupExperimentTYPE,
    enter_initialization_mode: fmi2EnterInitializationModeTYPE,
    exit_initialization_mode: fmi2ExitInitializationModeTYPE,
    terminate: fmi2TerminateTYPE,
    reset: fmi2ResetTYPE,
    get_real: fmi2GetRealTYPE,
    set_real: fmi2SetRealTYPE,
    get_boolean: fmi2GetBooleanTYPE,
    set_boolean: fmi2SetBooleanTYPE,
    get_integer: fmi2GetIntegerTYPE,
    get_fmu_state: fmi2GetFMUstateTYPE,
    set_fmu_state: fmi2SetFMUstateTYPE,
    free_fmu_state: fmi2FreeFMUstateTYPE,
    serialized_fmu_state_size: fmi2SerializedFMUstateSizeTYPE,
    serialize_fmu_state: fmi2SerializeFMUstateTYPE,
    deserialize_fmu_state: fmi2DeSerializeFMUstateTYPE,
    do_step: fmi2DoStepTYPE,
    cancel_step: fmi2CancelStepTYPE,
    get_real_status: unsafe extern "C" fn(fmi2Component, c_int, *mut fmi2Real) -> fmi2Status,
    get_boolean_status: unsafe extern "C" fn(fmi2Component, c_int, *mut fmi2Boolean) -> fmi2Status,
    // Kept loaded for the whole process: the function pointers above point into it.
    _lib: libloading::Library,
}

/// The FMU's binary for this platform, loaded once.
fn fmu() -> &'static Fmu {
    static FMU: OnceLock<Fmu> = OnceLock::new();
    FMU.get_or_init(|| {
        let path = fmu_path();
        let bytes = std::fs::read(&path).unwrap_or_else(|e| {
            panic!(
                "cannot read {}: {e}; package it first: cargo run --release -- package --platform all",
                path.display()
            )
        });
        let entry = format!("binaries/{PLATFORM}/{}.{EXT}", MODEL_INFO.model_identifier);
        let mut zip = zip::ZipArchive::new(std::io::Cursor::new(&bytes)).expect("FMU is a zip");
        let mut file = zip.by_name(&entry).unwrap_or_else(|_| {
            panic!(
                "{} has no {entry}; package it with: cargo run --release -- package --platform all",
                path.display()
            )
        });
        let dir = scratch().join(PLATFORM);
        std::fs::create_dir_all(&dir).unwrap();
        let lib_path = dir.join(format!("{}.{EXT}", MODEL_INFO.model_identifier));
        let mut out = std::fs::File::create(&lib_path).unwrap();
        std::io::copy(&mut file, &mut out).unwrap();
        drop(out);
        // SAFETY: our own FMU binary; its initialisers do nothing but set up Rust's runtime.
        let lib = unsafe { libloading::Library::new(&lib_path) }
            .unwrap_or_else(|e| panic!("loading {}: {e}", lib_path.display()));
        macro_rules! sym {
            ($name:literal) => {
                // SAFETY: the FMI 2.0 function of that name has this signature (the exporter
                // checks its definitions against the same types at compile time).
                *unsafe { lib.get(concat!($name, "\0").as_bytes()) }
                    .unwrap_or_else(|e| panic!("{} does not export {}: {e}", entry, $name))
            };
        }
        // Every one of the 34 functions must be exported under its plain name.
        for name in FUNCTION_NAMES {
            // SAFETY: only looked up, not called.
            let found = unsafe { lib.get::<*const c_void>(name.as_bytes()) }.is_ok();
            assert!(found, "{entry} does not export {name}");
        }
        Fmu {
            fmu_hash: fnv1a(&bytes),
            get_types_platform: sym!("fmi2GetTypesPlatform"),
            get_version: sym!("fmi2GetVersion"),
            instantiate: sym!("fmi2Instantiate"),
            free_instance: sym!("fmi2FreeInstance"),
            setup_experiment: sym!("fmi2SetupExperiment"),
            enter_initialization_mode: sym!("fmi2EnterInitializationMode"),
            exit_initialization_mode: sym!("fmi2ExitInitializationMode"),
            terminate: sym!("fmi2Terminate"),
            reset: sym!("fmi2Reset"),
            get_real: sym!("fmi2GetReal"),
            set_real: sym!("fmi2SetReal"),
            get_boolean: sym!("fmi2GetBoolean"),
            set_boolean: sym!("fmi2SetBoolean"),
            get_integer: sym!("fmi2GetInteger"),
            get_fmu_state: sym!("fmi2GetFMUstate"),
            set_fmu_state: sym!("fmi2SetFMUstate"),
            free_fmu_state: sym!("fmi2FreeFMUstate"),
            serialized_fmu_state_size: sym!("fmi2SerializedFMUstateSize"),
            serialize_fmu_state: sym!("fmi2SerializeFMUstate"),
            deserialize_fmu_state: sym!("fmi2DeSerializeFMUstate"),
            do_step: sym!("fmi2DoStep"),
            cancel_step: sym!("fmi2CancelStep"),
            get_real_status: sym!("fmi2GetRealStatus"),
            get_boolean_status: sym!("fmi2GetBooleanStatus"),
            _lib: lib,
        }
    })
}

// ---------------------------------------------------------------------------------------------
// One instance, with its log.

use fmi2Status::{fmi2Error as ERROR, fmi2OK as OK};

/// The messages the FMU logged, as `status|category|message`.
type Log = Mutex<Vec<String>>;

/// The logger, declared without the C varargs (Rust cannot define a variadic function); the FMU
/// passes none, and on x86-64 (SysV and Win64) a variadic callee reads its named arguments
/// exactly as a non-variadic one does.
unsafe extern "C" fn logger(
    env: fmi2ComponentEnvironment,
    _instance: fmi2String,
    status: c_int,
    category: fmi2String,
    message: fmi2String,
) {
    let text = |s: fmi2String| {
        if s.is_null() {
            "(null)".to_string()
        } else {
            // SAFETY: the FMU passes NUL-terminated strings.
            unsafe { CStr::from_ptr(s) }.to_string_lossy().into_owned()
        }
    };
    // SAFETY: env is the Log that `Instance::new` boxed, alive while the instance is.
    let log = unsafe { &*(env as *const Log) };
    log.lock()
        .unwrap()
        .push(format!("{status}|{}|{}", text(category), text(message)));
}

fn callbacks(log: &Log) -> fmi2CallbackFunctions {
    type Plain =
        unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2String, c_int, fmi2String, fmi2String);
    // SAFETY: same ABI for the named arguments; see `logger`.
    let logger = unsafe {
        std::mem::transmute::<
            Plain,
            unsafe extern "C" fn(
                fmi2ComponentEnvironment,
                fmi2String,
                fmi2Status,
                fmi2String,
                fmi2String,
                ...
            ),
        >(logger)
    };
    fmi2CallbackFunctions {
        logger: Some(logger),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: log as *const Log as *mut c_void,
    }
}

fn vr(name: &str) -> fmi2ValueReference {
    MODEL_INFO
        .by_name(name)
        .unwrap_or_else(|| panic!("no variable {name}"))
        .value_reference
}

/// The Real outputs the scenario records, in file order.
const OUTPUTS: [&str; 9] = [
    "v",
    "x",
    "a",
    "F_aero",
    "F_roll",
    "F_slope",
    "F_traction_applied",
    "F_brake_applied",
    "P_traction",
];

struct Instance {
    c: fmi2Component,
    log: Box<Log>,
    f: &'static Fmu,
}

impl Instance {
    /// Instantiates with `guid` as Co-Simulation (`fmu_type` 1), logging on; `None` when the
    /// FMU returns NULL.
    fn try_new(guid: &str, fmu_type: c_int) -> (Option<Instance>, Vec<String>) {
        let f = fmu();
        let log: Box<Log> = Box::default();
        let cb = callbacks(&log);
        let name = CString::new("win64-test").unwrap();
        let guid = CString::new(guid).unwrap();
        let resources = CString::new("file:///nonexistent/resources").unwrap();
        // SAFETY: valid strings and callbacks that outlive the call (fmi2Instantiate copies them).
        let c = unsafe {
            (f.instantiate)(
                name.as_ptr(),
                fmu_type,
                guid.as_ptr(),
                resources.as_ptr(),
                &cb,
                fmi2False,
                fmi2True,
            )
        };
        if c.is_null() {
            let msgs = log.lock().unwrap().clone();
            (None, msgs)
        } else {
            (Some(Instance { c, log, f }), Vec::new())
        }
    }

    fn new() -> Instance {
        let (inst, log) = Instance::try_new(MODEL_INFO.guid, 1);
        inst.unwrap_or_else(|| panic!("fmi2Instantiate returned NULL: {log:?}"))
    }

    /// Instantiated, set up from t = 0 without a stop time, initialized: ready to step.
    fn stepping() -> Instance {
        let i = Instance::new();
        assert_eq!(i.setup(0.0), OK);
        assert_eq!(i.enter_init(), OK);
        assert_eq!(i.exit_init(), OK);
        i
    }

    fn setup(&self, start: f64) -> fmi2Status {
        // SAFETY: live instance.
        unsafe { (self.f.setup_experiment)(self.c, fmi2False, 0.0, start, fmi2False, 0.0) }
    }
    fn enter_init(&self) -> fmi2Status {
        unsafe { (self.f.enter_initialization_mode)(self.c) }
    }
    fn exit_init(&self) -> fmi2Status {
        unsafe { (self.f.exit_initialization_mode)(self.c) }
    }
    fn terminate(&self) -> fmi2Status {
        unsafe { (self.f.terminate)(self.c) }
    }
    fn reset(&self) -> fmi2Status {
        unsafe { (self.f.reset)(self.c) }
    }
    fn step(&self, t: f64, h: f64) -> fmi2Status {
        unsafe { (self.f.do_step)(self.c, t, h, fmi2True) }
    }
    fn set(&self, name: &str, value: f64) -> fmi2Status {
        let r = vr(name);
        // SAFETY: one value reference, one value.
        unsafe { (self.f.set_real)(self.c, &r, 1, &value) }
    }
    fn set_bool(&self, name: &str, value: bool) -> fmi2Status {
        let r = vr(name);
        let b = value as fmi2Boolean;
        unsafe { (self.f.set_boolean)(self.c, &r, 1, &b) }
    }
    fn try_get(&self, name: &str) -> Result<f64, fmi2Status> {
        let r = vr(name);
        let mut v = f64::NAN;
        match unsafe { (self.f.get_real)(self.c, &r, 1, &mut v) } {
            OK => Ok(v),
            s => Err(s),
        }
    }
    fn get(&self, name: &str) -> f64 {
        self.try_get(name)
            .unwrap_or_else(|s| panic!("fmi2GetReal({name}) = {s:?}; log: {:?}", self.log()))
    }
    fn get_bool(&self, name: &str) -> bool {
        let r = vr(name);
        let mut b = -1;
        assert_eq!(unsafe { (self.f.get_boolean)(self.c, &r, 1, &mut b) }, OK);
        b != fmi2False
    }
    /// Every Real variable (inputs, parameters, outputs), as bits, in table order.
    fn all_reals(&self) -> Vec<u64> {
        let vrs: Vec<_> = MODEL_INFO
            .variables
            .iter()
            .filter(|v| v.ty == vehicle_body::fmi2::table::VarType::Real)
            .map(|v| v.value_reference)
            .collect();
        let mut out = vec![0.0; vrs.len()];
        let s = unsafe { (self.f.get_real)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        assert_eq!(s, OK, "log: {:?}", self.log());
        out.into_iter().map(f64::to_bits).collect()
    }
    fn outputs(&self) -> Vec<u64> {
        OUTPUTS.iter().map(|n| self.get(n).to_bits()).collect()
    }
    fn time(&self) -> f64 {
        let mut t = f64::NAN;
        // fmi2LastSuccessfulTime = 2
        let s = unsafe { (self.f.get_real_status)(self.c, 2, &mut t) };
        assert_eq!(s, OK);
        t
    }
    fn get_state(&self) -> fmi2FMUstate {
        let mut s: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(unsafe { (self.f.get_fmu_state)(self.c, &mut s) }, OK);
        assert!(!s.is_null());
        s
    }
    fn set_state(&self, s: fmi2FMUstate) -> fmi2Status {
        unsafe { (self.f.set_fmu_state)(self.c, s) }
    }
    fn free_state(&self, mut s: fmi2FMUstate) {
        assert_eq!(unsafe { (self.f.free_fmu_state)(self.c, &mut s) }, OK);
        assert!(s.is_null(), "fmi2FreeFMUstate sets the pointer to NULL");
    }
    fn serialize(&self, s: fmi2FMUstate) -> Vec<u8> {
        let mut size = 0usize;
        assert_eq!(
            unsafe { (self.f.serialized_fmu_state_size)(self.c, s, &mut size) },
            OK
        );
        let mut bytes = vec![0u8; size];
        let st = unsafe {
            (self.f.serialize_fmu_state)(self.c, s, bytes.as_mut_ptr() as *mut fmi2Byte, size)
        };
        assert_eq!(st, OK);
        bytes
    }
    fn deserialize(&self, bytes: &[u8]) -> Result<fmi2FMUstate, fmi2Status> {
        let mut s: fmi2FMUstate = std::ptr::null_mut();
        let st = unsafe {
            (self.f.deserialize_fmu_state)(
                self.c,
                bytes.as_ptr() as *const fmi2Byte,
                bytes.len(),
                &mut s,
            )
        };
        if st == OK { Ok(s) } else { Err(st) }
    }
    fn log(&self) -> Vec<String> {
        self.log.lock().unwrap().clone()
    }
    fn clear_log(&self) {
        self.log.lock().unwrap().clear();
    }
    /// The last message logged with status fmi2Error (3), for asserting on why.
    fn last_error(&self) -> String {
        self.log()
            .into_iter()
            .rev()
            .find(|m| m.starts_with("3|"))
            .unwrap_or_default()
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        // SAFETY: the instance was not freed before; `log` is dropped after this call.
        unsafe { (self.f.free_instance)(self.c) }
    }
}

// ---------------------------------------------------------------------------------------------
// Identity, instantiation.

#[test]
fn identity_functions() {
    let f = fmu();
    // SAFETY: static strings of the FMU.
    let platform = unsafe { CStr::from_ptr((f.get_types_platform)()) };
    let version = unsafe { CStr::from_ptr((f.get_version)()) };
    assert_eq!(platform.to_str().unwrap(), "default");
    assert_eq!(version.to_str().unwrap(), "2.0");
}

#[test]
fn instantiate_checks_guid_and_type() {
    let (inst, log) = Instance::try_new("{00000000-0000-0000-0000-000000000000}", 1);
    assert!(inst.is_none(), "a wrong GUID must give NULL");
    assert!(
        log.iter()
            .any(|m| m.starts_with("3|logStatusError|") && m.contains("fmuGUID")),
        "the refusal is logged as an error naming the GUID: {log:?}"
    );
    let (inst, log) = Instance::try_new(MODEL_INFO.guid, 0);
    assert!(inst.is_none(), "Model Exchange must give NULL");
    assert!(log.iter().any(|m| m.contains("Model Exchange")), "{log:?}");
    let (inst, _) = Instance::try_new(MODEL_INFO.guid, 7);
    assert!(inst.is_none(), "an invalid fmi2Type must give NULL");
    // Two independent instances at once.
    let a = Instance::stepping();
    let b = Instance::stepping();
    assert_eq!(a.set("F_traction", 1000.0), OK);
    assert_eq!(a.step(0.0, 1.0), OK);
    assert_eq!(b.step(0.0, 1.0), OK);
    assert!(a.get("v") > 0.0);
    assert_eq!(b.get("v"), 0.0);
}

// ---------------------------------------------------------------------------------------------
// The state machine: every transition, and the calls each state refuses.

#[test]
fn every_state_transition() {
    let i = Instance::new();
    // instantiated: set yes; get, step, exit, terminate no.
    assert_eq!(i.set("F_traction", 100.0), OK);
    assert_eq!(i.try_get("v"), Err(ERROR));
    assert_eq!(i.step(0.0, 0.1), ERROR);
    assert!(i.last_error().contains("not allowed"), "{}", i.last_error());
    assert_eq!(i.exit_init(), ERROR);
    assert_eq!(i.terminate(), ERROR);
    // instantiated -> instantiated (setup) -> initialization mode
    assert_eq!(i.setup(0.0), OK);
    assert_eq!(i.enter_init(), OK);
    // initialization mode: get and set yes; setup, enter, step, terminate no.
    assert_eq!(i.get("v"), 0.0);
    assert_eq!(i.set("v0", 3.0), OK);
    assert_eq!(i.setup(0.0), ERROR);
    assert_eq!(i.enter_init(), ERROR);
    assert_eq!(i.step(0.0, 0.1), ERROR);
    assert_eq!(i.terminate(), ERROR);
    // -> step complete
    assert_eq!(i.exit_init(), OK);
    assert_eq!(i.get("v"), 3.0, "v starts at v0");
    assert_eq!(i.setup(0.0), ERROR);
    assert_eq!(i.enter_init(), ERROR);
    assert_eq!(i.exit_init(), ERROR);
    assert_eq!(
        i.set("m", 1000.0),
        ERROR,
        "a fixed parameter after initialization"
    );
    // step complete -> step complete (doStep); cancelStep has nothing to cancel.
    assert_eq!(i.step(0.0, 0.5), OK);
    assert_eq!(i.time(), 0.5);
    assert_eq!(unsafe { (i.f.cancel_step)(i.c) }, ERROR);
    let mut terminated = -1;
    // fmi2Terminated = 3
    assert_eq!(
        unsafe { (i.f.get_boolean_status)(i.c, 3, &mut terminated) },
        OK
    );
    assert_eq!(terminated, fmi2False);
    // -> terminated: get yes; step, set, terminate no.
    assert_eq!(i.terminate(), OK);
    let v_end = i.get("v");
    assert_eq!(i.step(0.5, 0.5), ERROR);
    assert_eq!(i.set("F_traction", 1.0), ERROR);
    assert_eq!(i.terminate(), ERROR);
    assert_eq!(i.get("v"), v_end);
    // terminated -> instantiated (reset): values back to their start values.
    assert_eq!(i.reset(), OK);
    assert_eq!(i.try_get("v"), Err(ERROR));
    assert_eq!(i.step(0.0, 0.1), ERROR);
    assert_eq!(i.setup(0.0), OK);
    assert_eq!(i.enter_init(), OK);
    assert_eq!(i.get("v0"), 0.0, "reset restores start values");
    assert_eq!(i.get("F_traction"), 0.0);
    assert_eq!(i.exit_init(), OK);
    // step complete -> instantiated (reset), and once more through to stepping.
    assert_eq!(i.step(0.0, 1.0), OK);
    assert_eq!(i.reset(), OK);
    assert_eq!(i.step(1.0, 1.0), ERROR);
    assert_eq!(i.setup(10.0), OK);
    assert_eq!(i.enter_init(), OK);
    assert_eq!(i.exit_init(), OK);
    assert_eq!(i.step(10.0, 1.0), OK);
    assert_eq!(i.time(), 11.0);
    // Model-exchange-only and missing types: refused, instance goes on.
    let r = vr("v");
    let mut n = 0;
    assert_eq!(unsafe { (i.f.get_integer)(i.c, &r, 1, &mut n) }, ERROR);
    assert_eq!(i.step(11.0, 1.0), OK);
}

#[test]
fn free_instance_in_every_state() {
    // instantiated
    drop(Instance::new());
    // initialization mode
    let i = Instance::new();
    assert_eq!(i.setup(0.0), OK);
    assert_eq!(i.enter_init(), OK);
    drop(i);
    // step complete, with an FMU state the importer did not free
    let i = Instance::stepping();
    let _leaked = i.get_state();
    drop(i);
    // terminated
    let i = Instance::stepping();
    assert_eq!(i.terminate(), OK);
    drop(i);
    // NULL is ignored
    unsafe { (fmu().free_instance)(std::ptr::null_mut()) };
}

#[test]
fn stop_time_is_enforced() {
    let i = Instance::new();
    let f = i.f;
    assert_eq!(
        unsafe { (f.setup_experiment)(i.c, fmi2False, 0.0, 0.0, fmi2True, 1.0) },
        OK
    );
    assert_eq!(i.enter_init(), OK);
    assert_eq!(i.exit_init(), OK);
    assert_eq!(i.step(0.0, 0.75), OK);
    assert_eq!(i.step(0.75, 0.5), ERROR, "a step past the stop time");
    assert_eq!(i.time(), 0.75);
    assert_eq!(i.step(0.75, 0.25), OK);
}

// ---------------------------------------------------------------------------------------------
// Physics against the closed form.

/// Constant traction from rest on the flat: m dv/dt = F - Cr m g - k v^2 with k = rho C_d A / 2,
/// so with alpha = (F - Cr m g)/m and beta = k/m,
///   v(t) = v_T tanh(t sqrt(alpha beta)),  v_T = sqrt(alpha / beta),
///   x(t) = ln(cosh(t sqrt(alpha beta))) / beta.
#[test]
fn constant_traction_from_rest_matches_closed_form() {
    let (m, g, cr, rho, cd, af) = (1524.0, 9.81, 0.013, 1.202, 0.31, 2.26);
    let f_t = 2000.0_f64;
    let alpha = (f_t - cr * m * g) / m;
    let beta = 0.5 * rho * cd * af / m;
    let v_t = (alpha / beta).sqrt();
    let rate = (alpha * beta).sqrt();
    for h in [0.01, 0.5, 7.0] {
        let i = Instance::stepping();
        assert_eq!(i.set("F_traction", f_t), OK);
        let n = (60.0 / h) as usize;
        let mut t = 0.0;
        let mut worst = (0.0_f64, 0.0_f64);
        for k in 1..=n {
            assert_eq!(i.step(t, h), OK);
            t = k as f64 * h;
            let v_exact = v_t * (t * rate).tanh();
            let x_exact = (t * rate).cosh().ln() / beta;
            let (v, x) = (i.get("v"), i.get("x"));
            let ev = (v - v_exact).abs() / v_exact;
            let ex = (x - x_exact).abs() / x_exact;
            worst = (worst.0.max(ev), worst.1.max(ex));
            assert!(
                ev < 1e-9 && ex < 1e-9,
                "h = {h}, t = {t}: v = {v} (exact {v_exact}, rel. error {ev:e}), \
                 x = {x} (exact {x_exact}, rel. error {ex:e})"
            );
        }
        // The acceleration output is the ODE's right-hand side at the current speed.
        let v = i.get("v");
        let a_exact = alpha - beta * v * v;
        assert!((i.get("a") - a_exact).abs() < 1e-9, "a = {}", i.get("a"));
        eprintln!(
            "{PLATFORM} h = {h}: worst relative error v {:e}, x {:e}",
            worst.0, worst.1
        );
    }
}

// ---------------------------------------------------------------------------------------------
// FMU states.

#[test]
fn fmu_state_get_set_serialize_deserialize() {
    let i = Instance::stepping();
    assert_eq!(i.set("F_traction", 1800.0), OK);
    for k in 0..10 {
        assert_eq!(i.step(k as f64, 1.0), OK);
    }
    let saved = i.get_state();
    let at_save = i.all_reals();
    let run = |i: &Instance| -> Vec<Vec<u64>> {
        let t0 = i.time();
        assert_eq!(i.set("F_brake", 900.0), OK);
        (0..5)
            .map(|k| {
                assert_eq!(i.step(t0 + k as f64 * 0.5, 0.5), OK);
                i.all_reals()
            })
            .collect()
    };
    let first = run(&i);
    assert_ne!(i.all_reals(), at_save);

    // Set back: the same values, and the same future, bit for bit.
    assert_eq!(i.set_state(saved), OK);
    assert_eq!(i.all_reals(), at_save);
    assert_eq!(i.time(), 10.0);
    assert_eq!(run(&i), first);

    // Through bytes: serialize, deserialize into a new state, set that.
    let bytes = i.serialize(saved);
    let restored = i.deserialize(&bytes).expect("deserialize our own bytes");
    assert_eq!(i.set_state(restored), OK);
    assert_eq!(i.all_reals(), at_save);
    assert_eq!(run(&i), first);
    assert_eq!(i.serialize(restored), bytes, "serialization is stable");

    // Into another instance.
    let j = Instance::stepping();
    let s = j.deserialize(&bytes).expect("another instance accepts it");
    assert_eq!(j.set_state(s), OK);
    assert_eq!(j.all_reals(), at_save);
    assert_eq!(run(&j), first);
    j.free_state(s);

    // Corrupted, truncated, empty: refused, and nothing changes.
    let before = i.all_reals();
    let mut bad = bytes.clone();
    let mid = bad.len() / 2;
    bad[mid] ^= 0x40;
    assert_eq!(i.deserialize(&bad), Err(ERROR));
    assert_eq!(i.deserialize(&bytes[..bytes.len() - 1]), Err(ERROR));
    assert_eq!(i.deserialize(&[]), Err(ERROR));
    assert_eq!(i.all_reals(), before);

    // A pointer the instance did not hand out is refused.
    let mut bogus = 0u64;
    assert_eq!(i.set_state(&mut bogus as *mut u64 as fmi2FMUstate), ERROR);
    assert_eq!(i.all_reals(), before);

    i.free_state(restored);
    i.free_state(saved);
}

// ---------------------------------------------------------------------------------------------
// Bad input: fmi2Error, the reason logged, nothing changed.

#[test]
fn bad_input_is_refused_and_changes_nothing() {
    let i = Instance::stepping();
    assert_eq!(i.set("F_traction", 1500.0), OK);
    assert_eq!(i.step(0.0, 2.0), OK);
    assert_eq!(i.step(2.0, 2.0), OK);
    let before = i.all_reals();
    let t = i.time();
    let refuse = |what: &str, status: fmi2Status| {
        assert_eq!(status, ERROR, "{what} must be refused");
        assert!(
            i.last_error().contains("3|logStatusError|"),
            "{what}: the reason is logged: {:?}",
            i.log()
        );
        assert_eq!(i.all_reals(), before, "{what} changed a value");
        assert_eq!(i.time(), t, "{what} changed the time");
        i.clear_log();
    };
    refuse("F_traction = NaN", i.set("F_traction", f64::NAN));
    refuse("F_traction = +inf", i.set("F_traction", f64::INFINITY));
    refuse("F_traction = -1", i.set("F_traction", -1.0));
    refuse("F_brake = -0.5", i.set("F_brake", -0.5));
    refuse("F_brake = NaN", i.set("F_brake", f64::NAN));
    refuse("theta = 2", i.set("theta", 2.0));
    refuse("setting the output v", i.set("v", 1.0));
    refuse("step size 0", i.step(t, 0.0));
    refuse("step size -1", i.step(t, -1.0));
    refuse("step size NaN", i.step(t, f64::NAN));
    refuse("step size inf", i.step(t, f64::INFINITY));
    refuse("step from the wrong time", i.step(t + 1.0, 1.0));
    // A vector set with one bad value changes none of them.
    let vrs = [vr("F_traction"), vr("F_brake")];
    let vals = [100.0, f64::NAN];
    refuse("a vector with a NaN", unsafe {
        (i.f.set_real)(i.c, vrs.as_ptr(), 2, vals.as_ptr())
    });
    // NULL arrays with n > 0, unknown value references.
    refuse("NULL arrays", unsafe {
        (i.f.set_real)(i.c, std::ptr::null(), 1, std::ptr::null())
    });
    let unknown = 9999;
    refuse("unknown value reference", unsafe {
        (i.f.set_real)(i.c, &unknown, 1, &1.0)
    });
    // The instance goes on as if nothing happened.
    assert_eq!(i.step(t, 1.0), OK);
    assert!(i.get("v") > 0.0);

    // A non-positive mass before initialization: refused too.
    let j = Instance::new();
    assert_eq!(j.set("m", 0.0), ERROR);
    assert_eq!(j.set("m", -5.0), ERROR);
    assert_eq!(j.set("m", 1000.0), OK);
}

// ---------------------------------------------------------------------------------------------
// Bit identity across platforms.

/// A fixed scenario through the interesting regimes: pull-away, cruise, coast, braking to a stop
/// inside a step, a hill start with rolling back, downhill, clipping to the limits; step sizes
/// from 1 ms to 3 s. One line per step: time and every Real output as hex f64 bits, then the
/// boolean flag; at the end the serialized FMU state.
fn scenario() -> Vec<String> {
    let i = Instance::stepping();
    let mut lines = Vec::new();
    let mut t = 0.0_f64;
    let phases: &[(f64, f64, f64, bool, &[f64])] = &[
        // (F_traction, F_brake, theta, clip_to_limits, step sizes)
        (
            2400.0,
            0.0,
            0.0,
            false,
            &[0.001, 0.01, 0.1, 0.5, 1.0, 2.0, 3.0],
        ),
        (450.0, 0.0, 0.0, false, &[1.0, 1.0, 2.5]),
        (0.0, 0.0, 0.0, false, &[0.25, 3.0]),
        (0.0, 6000.0, 0.0, false, &[0.5, 1.0, 3.0, 1.0]),
        (0.0, 0.0, 0.08, false, &[0.5, 2.0, 1.0]),
        (0.0, 300.0, 0.08, false, &[0.7, 1.3]),
        (2500.0, 0.0, 0.08, false, &[0.5, 1.0, 2.0, 3.0]),
        (0.0, 0.0, -0.05, false, &[1.0, 3.0, 3.0]),
        (4000.0, 9000.0, 0.0, true, &[0.1, 1.0]),
        (4000.0, 0.0, -0.02, true, &[1.0, 2.0, 3.0]),
        (0.0, 8000.0, 0.0, true, &[0.5, 3.0, 3.0]),
    ];
    for &(ft, fb, theta, clip, steps) in phases {
        assert_eq!(i.set("F_traction", ft), OK);
        assert_eq!(i.set("F_brake", fb), OK);
        assert_eq!(i.set("theta", theta), OK);
        assert_eq!(i.set_bool("clip_to_limits", clip), OK);
        for &h in steps {
            assert_eq!(i.step(t, h), OK, "log: {:?}", i.log());
            t = i.time();
            let mut line = format!("t={:016x}", t.to_bits());
            for (name, bits) in OUTPUTS.iter().zip(i.outputs()) {
                line.push_str(&format!(" {name}={bits:016x}"));
            }
            line.push_str(&format!(
                " limit_exceeded={}",
                i.get_bool("limit_exceeded") as u8
            ));
            lines.push(line);
        }
    }
    let s = i.get_state();
    let bytes = i.serialize(s);
    i.free_state(s);
    lines.push(format!(
        "state={}",
        bytes.iter().map(|b| format!("{b:02x}")).collect::<String>()
    ));
    lines
}

fn bits_file(platform: &str) -> PathBuf {
    scratch().join(format!("{platform}.bits"))
}

/// Writes this platform's scenario results; on Windows compares them against linux64's.
#[test]
fn scenario_bits_match_linux64() {
    let header = format!("# fmu {:016x}", fmu().fmu_hash);
    let lines = scenario();
    let ours = std::iter::once(header.clone())
        .chain(lines.iter().cloned())
        .collect::<Vec<_>>()
        .join("\n")
        + "\n";
    std::fs::create_dir_all(scratch()).unwrap();
    std::fs::write(bits_file(PLATFORM), &ours).unwrap();
    eprintln!(
        "{PLATFORM}: {} steps written to {}",
        lines.len() - 1,
        bits_file(PLATFORM).display()
    );
    if PLATFORM == "linux64" {
        return;
    }
    let reference = bits_file("linux64");
    let theirs = std::fs::read_to_string(&reference).unwrap_or_else(|e| {
        panic!(
            "no linux64 reference at {} ({e}): run `cargo test --release --test win64_fmu` on \
             Linux with the same FMU first (scripts/win64-test does)",
            reference.display()
        )
    });
    let mut theirs = theirs.lines();
    assert_eq!(
        theirs.next(),
        Some(header.as_str()),
        "the linux64 reference comes from another FMU: rerun both from the same package"
    );
    let theirs: Vec<&str> = theirs.collect();
    assert_eq!(theirs.len(), lines.len(), "different number of steps");
    let mut diffs = Vec::new();
    for (k, (a, b)) in theirs.iter().zip(&lines).enumerate() {
        for (fa, fb) in a.split(' ').zip(b.split(' ')) {
            if fa != fb {
                diffs.push(describe(k, fa, fb));
            }
        }
    }
    // The linux64 state deserializes here and carries on exactly as ours does.
    let linux_state = theirs.last().unwrap().strip_prefix("state=").unwrap();
    let bytes: Vec<u8> = (0..linux_state.len())
        .step_by(2)
        .map(|k| u8::from_str_radix(&linux_state[k..k + 2], 16).unwrap())
        .collect();
    let i = Instance::stepping();
    let s = i
        .deserialize(&bytes)
        .expect("a state serialized by linux64 deserializes on win64");
    assert_eq!(i.set_state(s), OK);
    i.free_state(s);
    let t = i.time();
    assert_eq!(i.step(t, 1.5), OK);
    eprintln!(
        "{PLATFORM}: {} values compared with linux64, {} differ",
        lines.len() * (OUTPUTS.len() + 2),
        diffs.len()
    );
    assert!(
        diffs.is_empty(),
        "{PLATFORM} differs from linux64 in {} values:\n{}",
        diffs.len(),
        diffs.join("\n")
    );
}

/// `name=bits` pairs that differ, with both values and their distance in units of the last place.
fn describe(step: usize, a: &str, b: &str) -> String {
    let (name, va) = a.split_once('=').unwrap_or(("?", a));
    let vb = b.split_once('=').map_or(b, |(_, v)| v);
    match (u64::from_str_radix(va, 16), u64::from_str_radix(vb, 16)) {
        (Ok(x), Ok(y)) if va.len() == 16 => format!(
            "  step {step} {name}: linux64 {:e} ({va}), {PLATFORM} {:e} ({vb}), {} ulp",
            f64::from_bits(x),
            f64::from_bits(y),
            (x as i64).wrapping_sub(y as i64).unsigned_abs()
        ),
        _ => format!(
            "  step {step} {name}: linux64 {}, {PLATFORM} {}",
            shorten(va),
            shorten(vb)
        ),
    }
}

fn shorten(s: &str) -> String {
    if s.len() > 40 {
        format!("{}...", &s[..40])
    } else {
        s.to_string()
    }
}
