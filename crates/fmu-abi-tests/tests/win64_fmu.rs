//! The FMU's binary for the platform this test is compiled for, through the loader.
//!
//! Compiled for `x86_64-pc-windows-gnu` and run under Wine (`scripts/win64-test`, or
//! `cargo test --release --target x86_64-pc-windows-gnu --test win64_fmu` with the runner of
//! `.cargo/config.toml`), the loader loads `binaries/win64/VehicleBody.dll`: the Windows binary,
//! tested for real. Compiled for `aarch64-unknown-linux-gnu` and run under qemu-user
//! (`scripts/aarch64-test`), it loads `binaries/aarch64-linux/VehicleBody.so` the same way.
//! Compiled natively on x86-64 Linux it loads `binaries/linux64/VehicleBody.so` and writes the
//! reference for the bit-identity check: one fixed scenario's outputs as hex `f64` bits, which
//! the Windows and the AArch64 runs compare against their own, value by value.
//!
//! Which FMU: `VEHICLE_BODY_FMU` when set (`scripts/win64-test` and `scripts/aarch64-test` set
//! it to the FMU that `vehicle-body package --platform linux64,win64` or `linux64,aarch64-linux`
//! wrote, so the shipped artifact is what is tested, both runs from the same file); otherwise
//! one packaged from the library this test build compiled (`tests/common`), so that a bare
//! `cargo test` tests the current code. The cross-platform
//! comparison needs the former: without it the win64 run says so and does not compare.
#![deny(unsafe_op_in_unsafe_fn)]

use fmi2_loader::{self as loader, CallbackEnvironment, Error, Fmu, FmuState, StepOutcome};
use fmi2_sys::*;
use fmu_package::PLATFORMS;
use std::ffi::CString;
use std::path::{Path, PathBuf};
use vehicle_body::MODEL_INFO;

// ---------------------------------------------------------------------------------------------
// Opening the FMU.

/// The FMU named by `VEHICLE_BODY_FMU`, if set.
fn fmu_from_env() -> Option<PathBuf> {
    std::env::var_os("VEHICLE_BODY_FMU").map(PathBuf::from)
}

/// `VEHICLE_BODY_FMU`, or the FMU packaged from this test build's library.
fn fmu_path() -> PathBuf {
    fmu_from_env().unwrap_or_else(|| fmu_abi_tests::fmu().to_path_buf())
}

/// This test's platform folder (`win64` under Wine).
fn platform() -> &'static str {
    loader::fmu::platform_folder().expect("a platform FMUs have a folder for")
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

/// FNV-1a 64 of the FMU file, to tie the two platforms' results to the same package.
fn fmu_hash() -> u64 {
    let bytes = std::fs::read(fmu_path()).expect("the FMU was opened before");
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ *b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// The packaged FMU, with this platform's binary loaded; a clear message when it is missing.
fn open() -> Fmu {
    let path = fmu_path();
    Fmu::open(&path).unwrap_or_else(|e| {
        panic!(
            "cannot open {} for {}: {e}\n(VEHICLE_BODY_FMU names an FMU packaged with \
             `cargo run --release -- package --platform linux64,<this platform>`)",
            path.display(),
            platform()
        )
    })
}

// ---------------------------------------------------------------------------------------------
// Helpers over the loader's instance.

use fmi2Status as S;
const OK: fmi2Status = S::fmi2OK;
const ERROR: fmi2Status = S::fmi2Error;

/// The status a call returned: fmi2OK for success, the FMU's status for an FMI error.
fn status<T>(r: Result<T, Error>) -> fmi2Status {
    match r {
        Ok(_) => OK,
        Err(Error::Fmi(e)) => e.status,
        Err(e) => panic!("not an FMI status: {e}"),
    }
}

/// The log of a refused call, to check that it says why.
fn refusal<T: std::fmt::Debug>(r: Result<T, Error>) -> String {
    match r {
        Err(Error::Fmi(e)) if e.status == ERROR => e
            .log
            .iter()
            .map(|m| m.to_string())
            .collect::<Vec<_>>()
            .join("\n"),
        other => panic!("expected fmi2Error, got {other:?}"),
    }
}

fn vr(name: &str) -> fmi2ValueReference {
    MODEL_INFO
        .by_name(name)
        .unwrap_or_else(|| panic!("no variable {name}"))
        .value_reference
}

/// The Real outputs the scenario records, in file order: every one the model description
/// declares (the states v, x and the energies among them).
fn outputs() -> Vec<&'static str> {
    use fmi2_export::table::{Causality, VariableType};
    MODEL_INFO
        .variables
        .iter()
        .filter(|v| v.causality == Causality::Output && v.ty == VariableType::Real)
        .map(|v| v.name)
        .collect()
}

/// Instantiated (logging on), set up from `start` without a stop time, initialized.
fn stepping(fmu: &Fmu, start: f64) -> loader::Instance {
    let mut i = fmu.instantiate("win64-test", true).expect("instantiate");
    i.setup_experiment(None, start, None).unwrap();
    i.enter_initialization_mode().unwrap();
    i.exit_initialization_mode().unwrap();
    i
}

fn step(i: &mut loader::Instance, t: f64, h: f64) -> fmi2Status {
    match i.do_step(t, h, true) {
        Ok(StepOutcome::Completed) => OK,
        Ok(other) => panic!("step from {t} by {h}: {other:?}"),
        Err(e) => status::<()>(Err(e)),
    }
}

fn get(i: &mut loader::Instance, name: &str) -> f64 {
    i.get_real_by_name(name)
        .unwrap_or_else(|e| panic!("get {name}: {e}"))
}

/// Every Real variable (inputs, parameters, outputs) as bits, in table order.
fn all_reals(i: &mut loader::Instance) -> Vec<u64> {
    let vrs: Vec<_> = MODEL_INFO
        .variables
        .iter()
        .filter(|v| v.ty == fmi2_export::table::VariableType::Real)
        .map(|v| v.value_reference)
        .collect();
    i.get_real(&vrs)
        .unwrap()
        .into_iter()
        .map(f64::to_bits)
        .collect()
}

fn time(i: &mut loader::Instance) -> f64 {
    i.get_real_status(fmi2StatusKind::fmi2LastSuccessfulTime)
        .unwrap()
}

/// `fmi2Instantiate` called directly, for what the loader never sends (a wrong GUID, Model
/// Exchange): returns whether the component was NULL, and the log.
fn raw_instantiate(fmu: &Fmu, guid: &str, fmu_type: fmi2Type) -> (bool, Vec<String>) {
    let env = CallbackEnvironment::new();
    let name = CString::new("raw").unwrap();
    let guid = CString::new(guid).unwrap();
    let uri = CString::new(fmu.resource_uri()).unwrap();
    let f = fmu.functions();
    // SAFETY: valid strings and callbacks; a non-NULL component is freed at once.
    let c = unsafe {
        (f.fmi2Instantiate)(
            name.as_ptr(),
            fmu_type,
            guid.as_ptr(),
            uri.as_ptr(),
            env.callbacks(),
            fmi2False,
            fmi2True,
        )
    };
    let null = c.is_null();
    if !null {
        unsafe { (f.fmi2FreeInstance)(c) };
    }
    let log = env.messages().iter().map(|m| m.to_string()).collect();
    (null, log)
}

// ---------------------------------------------------------------------------------------------
// Identity, instantiation.

#[test]
fn identity_and_all_34_functions() {
    let fmu = open();
    assert_eq!(fmu.get_types_platform(), "default");
    assert_eq!(fmu.get_version(), "2.0");
    assert_eq!(loader::Fmi2Functions::NAMES, FUNCTION_NAMES.as_slice());
    let binary = fmu.binary_path().to_string_lossy().replace('\\', "/");
    let ext = if platform() == "win64" { "dll" } else { "so" };
    assert!(
        binary.ends_with(&format!("binaries/{}/VehicleBody.{ext}", platform())),
        "{binary}"
    );
}

#[test]
fn instantiate_checks_guid_and_type() {
    let fmu = open();
    let (null, log) = raw_instantiate(
        &fmu,
        "{00000000-0000-0000-0000-000000000000}",
        fmi2Type::fmi2CoSimulation,
    );
    assert!(null, "a wrong GUID must give NULL");
    assert!(
        log.iter().any(|m| m.contains("fmi2Error")
            && m.contains("logStatusError")
            && m.contains("fmuGUID")),
        "the refusal is logged as an error naming the GUID: {log:?}"
    );
    // The model description declares <ModelExchange>: the same binary accepts it.
    let (null, _) = raw_instantiate(&fmu, MODEL_INFO.guid, fmi2Type::fmi2ModelExchange);
    assert!(!null, "Model Exchange gives an instance");
    let (null, _) = raw_instantiate(&fmu, MODEL_INFO.guid, fmi2Type::fmi2CoSimulation);
    assert!(!null, "the right GUID gives an instance");
    // Two independent instances at once.
    let mut a = stepping(&fmu, 0.0);
    let mut b = stepping(&fmu, 0.0);
    a.set_real_by_name("F_traction", 1000.0).unwrap();
    assert_eq!(step(&mut a, 0.0, 1.0), OK);
    assert_eq!(step(&mut b, 0.0, 1.0), OK);
    assert!(get(&mut a, "v") > 0.0);
    assert_eq!(get(&mut b, "v"), 0.0);
}

// ---------------------------------------------------------------------------------------------
// The state machine: every transition, and the calls each state refuses.

#[test]
fn every_state_transition() {
    let fmu = open();
    let mut i = fmu.instantiate("states", true).unwrap();
    // instantiated: set yes; get, step, exit, terminate no.
    assert_eq!(status(i.set_real_by_name("F_traction", 100.0)), OK);
    assert_eq!(status(i.get_real_by_name("v")), ERROR);
    let why = refusal(i.do_step(0.0, 0.1, true));
    assert!(why.contains("not allowed"), "{why}");
    assert_eq!(status(i.exit_initialization_mode()), ERROR);
    assert_eq!(status(i.terminate()), ERROR);
    // instantiated -> instantiated (setup) -> initialization mode
    assert_eq!(status(i.setup_experiment(None, 0.0, None)), OK);
    assert_eq!(status(i.enter_initialization_mode()), OK);
    // initialization mode: get and set yes; setup, enter, step, terminate no.
    assert_eq!(get(&mut i, "v"), 0.0);
    assert_eq!(status(i.set_real_by_name("v0", 3.0)), OK);
    assert_eq!(status(i.setup_experiment(None, 0.0, None)), ERROR);
    assert_eq!(status(i.enter_initialization_mode()), ERROR);
    assert_eq!(step(&mut i, 0.0, 0.1), ERROR);
    assert_eq!(status(i.terminate()), ERROR);
    // -> step complete
    assert_eq!(status(i.exit_initialization_mode()), OK);
    assert_eq!(get(&mut i, "v"), 3.0, "v starts at v0");
    assert_eq!(status(i.setup_experiment(None, 0.0, None)), ERROR);
    assert_eq!(status(i.enter_initialization_mode()), ERROR);
    assert_eq!(status(i.exit_initialization_mode()), ERROR);
    let why = refusal(i.set_real_by_name("m", 1000.0));
    assert!(
        why.contains('m'),
        "a fixed parameter after initialization: {why}"
    );
    // step complete -> step complete (doStep); cancelStep has nothing to cancel.
    assert_eq!(step(&mut i, 0.0, 0.5), OK);
    assert_eq!(time(&mut i), 0.5);
    assert_eq!(status(i.cancel_step()), ERROR);
    assert!(
        !i.get_boolean_status(fmi2StatusKind::fmi2Terminated)
            .unwrap()
    );
    // -> terminated: get yes; step, set, terminate no.
    assert_eq!(status(i.terminate()), OK);
    let v_end = get(&mut i, "v");
    assert_eq!(step(&mut i, 0.5, 0.5), ERROR);
    assert_eq!(status(i.set_real_by_name("F_traction", 1.0)), ERROR);
    assert_eq!(status(i.terminate()), ERROR);
    assert_eq!(get(&mut i, "v"), v_end);
    // terminated -> instantiated (reset): values back to their start values.
    assert_eq!(status(i.reset()), OK);
    assert_eq!(status(i.get_real_by_name("v")), ERROR);
    assert_eq!(step(&mut i, 0.0, 0.1), ERROR);
    assert_eq!(status(i.setup_experiment(None, 0.0, None)), OK);
    assert_eq!(status(i.enter_initialization_mode()), OK);
    assert_eq!(get(&mut i, "v0"), 0.0, "reset restores start values");
    assert_eq!(get(&mut i, "F_traction"), 0.0);
    assert_eq!(status(i.exit_initialization_mode()), OK);
    // step complete -> instantiated (reset), and once more through to stepping.
    assert_eq!(step(&mut i, 0.0, 1.0), OK);
    assert_eq!(status(i.reset()), OK);
    assert_eq!(step(&mut i, 1.0, 1.0), ERROR);
    assert_eq!(status(i.setup_experiment(None, 10.0, None)), OK);
    assert_eq!(status(i.enter_initialization_mode()), OK);
    assert_eq!(status(i.exit_initialization_mode()), OK);
    assert_eq!(step(&mut i, 10.0, 1.0), OK);
    assert_eq!(time(&mut i), 11.0);
    // Types the FMU has no variables of: refused, and the instance goes on.
    assert_eq!(status(i.get_integer(&[vr("v")])), ERROR);
    assert_eq!(step(&mut i, 11.0, 1.0), OK);
}

#[test]
fn free_instance_in_every_state() {
    let fmu = open();
    // instantiated
    drop(fmu.instantiate("a", false).unwrap());
    // initialization mode
    let mut i = fmu.instantiate("b", false).unwrap();
    i.setup_experiment(None, 0.0, None).unwrap();
    i.enter_initialization_mode().unwrap();
    drop(i);
    // step complete, with an FMU state alive: freed after the instance (the loader's order)
    let mut i = stepping(&fmu, 0.0);
    let state = i.get_fmu_state().unwrap();
    drop(i);
    drop(state);
    // terminated
    let mut i = stepping(&fmu, 0.0);
    i.terminate().unwrap();
    drop(i);
    // NULL is ignored
    unsafe { (fmu.functions().fmi2FreeInstance)(std::ptr::null_mut()) };
    // and the library still works
    let mut i = stepping(&fmu, 0.0);
    assert_eq!(step(&mut i, 0.0, 1.0), OK);
}

#[test]
fn stop_time_is_enforced() {
    let fmu = open();
    let mut i = fmu.instantiate("stop", true).unwrap();
    i.setup_experiment(None, 0.0, Some(1.0)).unwrap();
    i.enter_initialization_mode().unwrap();
    i.exit_initialization_mode().unwrap();
    assert_eq!(step(&mut i, 0.0, 0.75), OK);
    assert_eq!(step(&mut i, 0.75, 0.5), ERROR, "a step past the stop time");
    assert_eq!(time(&mut i), 0.75);
    assert_eq!(step(&mut i, 0.75, 0.25), OK);
}

// ---------------------------------------------------------------------------------------------
// Physics against the closed form.

/// Constant traction from rest on the flat: m dv/dt = F - Cr m g - k v^2 with k = rho C_d A / 2,
/// so with alpha = (F - Cr m g)/m and beta = k/m,
///   v(t) = v_T tanh(t sqrt(alpha beta)),  v_T = sqrt(alpha / beta),
///   x(t) = ln(cosh(t sqrt(alpha beta))) / beta.
/// The tolerances are a few ulp of accumulated rounding over up to 6000 steps.
#[test]
fn constant_traction_from_rest_matches_closed_form() {
    let fmu = open();
    let (m, g, cr, rho, cd, af) = (1524.0, 9.81, 0.013, 1.202, 0.31, 2.26);
    let f_t = 2000.0_f64;
    let alpha = (f_t - cr * m * g) / m;
    let beta = 0.5 * rho * cd * af / m;
    let v_t = (alpha / beta).sqrt();
    let rate = (alpha * beta).sqrt();
    for h in [0.01, 0.5, 7.0] {
        let mut i = stepping(&fmu, 0.0);
        i.set_real_by_name("F_traction", f_t).unwrap();
        let n = (60.0 / h) as usize;
        let mut t = 0.0;
        let mut worst = (0.0_f64, 0.0_f64);
        for k in 1..=n {
            assert_eq!(step(&mut i, t, h), OK);
            t = k as f64 * h;
            let v_exact = v_t * (t * rate).tanh();
            // ln cosh = ln(1 + 2 sinh²(tau/2)): no cancellation at small tau, unlike ln(cosh).
            let x_exact = (2.0 * (0.5 * t * rate).sinh().powi(2)).ln_1p() / beta;
            let (v, x) = (get(&mut i, "v"), get(&mut i, "x"));
            let ev = (v - v_exact).abs() / v_exact;
            let ex = (x - x_exact).abs() / x_exact;
            worst = (worst.0.max(ev), worst.1.max(ex));
            assert!(
                ev < 1e-12 && ex < 1e-10,
                "h = {h}, t = {t}: v = {v} (exact {v_exact}, rel. error {ev:e}), \
                 x = {x} (exact {x_exact}, rel. error {ex:e})"
            );
        }
        // The acceleration output is the ODE's right-hand side at the current speed.
        let v = get(&mut i, "v");
        let a_exact = alpha - beta * v * v;
        let a = get(&mut i, "a");
        assert!((a - a_exact).abs() < 1e-12, "a = {a}, exact {a_exact}");
        eprintln!(
            "{} h = {h}: worst relative error v {:e}, x {:e}",
            platform(),
            worst.0,
            worst.1
        );
    }
}

// ---------------------------------------------------------------------------------------------
// FMU states.

#[test]
fn fmu_state_get_set_serialize_deserialize() {
    let fmu = open();
    let mut i = stepping(&fmu, 0.0);
    i.set_real_by_name("F_traction", 1800.0).unwrap();
    for k in 0..10 {
        assert_eq!(step(&mut i, k as f64, 1.0), OK);
    }
    let saved = i.get_fmu_state().unwrap();
    let at_save = all_reals(&mut i);
    let run = |i: &mut loader::Instance| -> Vec<Vec<u64>> {
        let t0 = time(i);
        i.set_real_by_name("F_brake", 900.0).unwrap();
        (0..5)
            .map(|k| {
                assert_eq!(step(i, t0 + k as f64 * 0.5, 0.5), OK);
                all_reals(i)
            })
            .collect()
    };
    let first = run(&mut i);
    assert_ne!(all_reals(&mut i), at_save);

    // Set back: the same values, and the same future, bit for bit.
    i.set_fmu_state(&saved).unwrap();
    assert_eq!(all_reals(&mut i), at_save);
    assert_eq!(time(&mut i), 10.0);
    assert_eq!(run(&mut i), first);

    // Through bytes: serialize, deserialize into a new state, set that.
    let bytes = i.serialize_fmu_state(&saved).unwrap();
    let restored = i.deserialize_fmu_state(&bytes).unwrap();
    i.set_fmu_state(&restored).unwrap();
    assert_eq!(all_reals(&mut i), at_save);
    assert_eq!(run(&mut i), first);
    assert_eq!(
        i.serialize_fmu_state(&restored).unwrap(),
        bytes,
        "serialization is stable"
    );

    // Into another instance.
    let mut j = stepping(&fmu, 0.0);
    let s = j.deserialize_fmu_state(&bytes).unwrap();
    j.set_fmu_state(&s).unwrap();
    assert_eq!(all_reals(&mut j), at_save);
    assert_eq!(run(&mut j), first);

    // Corrupted, truncated, empty: refused, and nothing changes.
    let before = all_reals(&mut i);
    let mut bad = bytes.clone();
    let mid = bad.len() / 2;
    bad[mid] ^= 0x40;
    assert_eq!(status(i.deserialize_fmu_state(&bad)), ERROR);
    assert_eq!(
        status(i.deserialize_fmu_state(&bytes[..bytes.len() - 1])),
        ERROR
    );
    assert_eq!(status(i.deserialize_fmu_state(&[])), ERROR);
    assert_eq!(all_reals(&mut i), before);

    // A pointer the instance did not hand out is refused, not dereferenced.
    let mut bogus = [0u64; 8];
    let st = i.with_raw(|f, c| unsafe { (f.fmi2SetFMUstate)(c, bogus.as_mut_ptr().cast()) });
    assert_eq!(st, ERROR);
    assert_eq!(all_reals(&mut i), before);
    drop((saved, restored, s));
}

// ---------------------------------------------------------------------------------------------
// Bad input: fmi2Error, the reason logged, nothing changed.

#[test]
fn bad_input_is_refused_and_changes_nothing() {
    let fmu = open();
    let mut i = stepping(&fmu, 0.0);
    i.set_real_by_name("F_traction", 1500.0).unwrap();
    assert_eq!(step(&mut i, 0.0, 2.0), OK);
    assert_eq!(step(&mut i, 2.0, 2.0), OK);
    let before = all_reals(&mut i);
    let t = time(&mut i);
    let mut refuse = |what: &str, call: &mut dyn FnMut(&mut loader::Instance) -> fmi2Status| {
        let seq = i.environment().next_seq();
        assert_eq!(call(&mut i), ERROR, "{what} must be refused");
        let log = i.environment().messages_since(seq);
        assert!(
            log.iter()
                .any(|m| m.status == ERROR && m.category == "logStatusError"),
            "{what}: the reason is logged: {log:?}"
        );
        assert_eq!(all_reals(&mut i), before, "{what} changed a value");
        assert_eq!(time(&mut i), t, "{what} changed the time");
    };
    let set = |name: &'static str, v: f64| {
        move |i: &mut loader::Instance| status(i.set_real_by_name(name, v))
    };
    refuse("F_traction = NaN", &mut set("F_traction", f64::NAN));
    refuse("F_traction = +inf", &mut set("F_traction", f64::INFINITY));
    // A finite input outside its range (F_brake = -0.5, theta = 2) is clipped with a warning,
    // not refused: tests/input_policy.rs. F_traction is signed.
    refuse("F_brake = NaN", &mut set("F_brake", f64::NAN));
    refuse("setting the output v", &mut set("v", 1.0));
    refuse("step size 0", &mut |i| step(i, t, 0.0));
    refuse("step size -1", &mut |i| step(i, t, -1.0));
    refuse("step size NaN", &mut |i| step(i, t, f64::NAN));
    refuse("step size inf", &mut |i| step(i, t, f64::INFINITY));
    refuse("step from the wrong time", &mut |i| step(i, t + 1.0, 1.0));
    refuse("a vector with one NaN", &mut |i| {
        status(i.set_real(&[vr("F_traction"), vr("F_brake")], &[100.0, f64::NAN]))
    });
    refuse("NULL arrays with n > 0", &mut |i| {
        i.with_raw(|f, c| unsafe { (f.fmi2SetReal)(c, std::ptr::null(), 1, std::ptr::null()) })
    });
    refuse("an unknown value reference", &mut |i| {
        status(i.set_real(&[9999], &[1.0]))
    });
    // The instance goes on as if nothing happened.
    assert_eq!(step(&mut i, t, 1.0), OK);
    assert!(get(&mut i, "v") > 0.0);

    // A non-positive mass: refused too.
    let mut j = fmu.instantiate("mass", true).unwrap();
    assert_eq!(status(j.set_real_by_name("m", 0.0)), ERROR);
    assert_eq!(status(j.set_real_by_name("m", -5.0)), ERROR);
    assert_eq!(status(j.set_real_by_name("m", 1000.0)), OK);
}

// ---------------------------------------------------------------------------------------------
// Bit identity across platforms.

/// A fixed scenario through the interesting regimes: pull-away, cruise, coast, braking to a stop
/// inside a step, a hill start with rolling back, downhill, clipping to the limits; step sizes
/// from 1 ms to 3 s. One line per step: time and every Real output as hex f64 bits, then the
/// boolean flag; at the end the serialized FMU state.
fn scenario(fmu: &Fmu) -> Vec<String> {
    let mut i = stepping(fmu, 0.0);
    let mut lines = Vec::new();
    let mut t = 0.0_f64;
    type Phase = (f64, f64, f64, bool, &'static [f64]);
    let phases: &[Phase] = &[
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
    let outputs = outputs();
    let out_vrs: Vec<_> = outputs.iter().map(|n| vr(n)).collect();
    for &(ft, fb, theta, clip, steps) in phases {
        i.set_real(
            &[vr("F_traction"), vr("F_brake"), vr("theta")],
            &[ft, fb, theta],
        )
        .unwrap();
        i.set_boolean_by_name("clip_to_limits", clip).unwrap();
        for &h in steps {
            assert_eq!(step(&mut i, t, h), OK, "log: {:?}", i.log());
            t = time(&mut i);
            let mut line = format!("t={:016x}", t.to_bits());
            for (name, v) in outputs.iter().zip(i.get_real(&out_vrs).unwrap()) {
                line.push_str(&format!(" {name}={:016x}", v.to_bits()));
            }
            let flag = i.get_boolean_by_name("limit_exceeded").unwrap();
            line.push_str(&format!(" limit_exceeded={}", flag as u8));
            lines.push(line);
        }
    }
    let s = i.get_fmu_state().unwrap();
    let bytes = i.serialize_fmu_state(&s).unwrap();
    lines.push(format!(
        "state={}",
        bytes.iter().map(|b| format!("{b:02x}")).collect::<String>()
    ));
    lines
}

fn bits_file(platform: &str) -> PathBuf {
    scratch().join(format!("{platform}.bits"))
}

/// Writes this platform's scenario results; on win64 or aarch64-linux compares them against
/// linux64's.
#[test]
fn scenario_bits_match_linux64() {
    let fmu = open();
    let header = format!("# fmu {:016x}", fmu_hash());
    let lines = scenario(&fmu);
    let ours = std::iter::once(header.clone())
        .chain(lines.iter().cloned())
        .collect::<Vec<_>>()
        .join("\n")
        + "\n";
    std::fs::create_dir_all(scratch()).unwrap();
    std::fs::write(bits_file(platform()), &ours).unwrap();
    eprintln!(
        "{}: {} steps written to {}",
        platform(),
        lines.len() - 1,
        bits_file(platform()).display()
    );
    if platform() == "linux64" {
        return;
    }
    if fmu_from_env().is_none() {
        eprintln!(
            "{}: NOT compared with linux64: set VEHICLE_BODY_FMU to an FMU packaged with \
             --platform linux64,<this platform> and run this test on both platforms \
             (scripts/win64-test and scripts/aarch64-test do)",
            platform()
        );
        return;
    }
    let reference = bits_file("linux64");
    let theirs = std::fs::read_to_string(&reference).unwrap_or_else(|e| {
        panic!(
            "no linux64 reference at {} ({e}): run `cargo test --release --test win64_fmu` on \
             Linux with the same FMU first (scripts/win64-test and scripts/aarch64-test do)",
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
    let n_steps = lines.len() - 1;
    let mut diffs: Vec<Diff> = Vec::new();
    for (k, (a, b)) in theirs[..n_steps].iter().zip(&lines[..n_steps]).enumerate() {
        for (fa, fb) in a.split(' ').zip(b.split(' ')) {
            if fa != fb {
                diffs.push(Diff::new(k, fa, fb));
            }
        }
    }
    // The serialized states: same layout (header and length); the reals inside may differ only
    // as the outputs above do.
    let unhex = |hex: &str| -> Vec<u8> {
        (0..hex.len())
            .step_by(2)
            .map(|k| u8::from_str_radix(&hex[k..k + 2], 16).unwrap())
            .collect()
    };
    let linux_state = unhex(theirs[n_steps].strip_prefix("state=").unwrap());
    let our_state = unhex(lines[n_steps].strip_prefix("state=").unwrap());
    let header = 24 + MODEL_INFO.guid.len();
    assert_eq!(
        linux_state.len(),
        our_state.len(),
        "serialized state length"
    );
    assert_eq!(
        linux_state[..header],
        our_state[..header],
        "serialized state header"
    );
    // The state linux64 serialized deserializes here and carries on.
    let mut i = stepping(&fmu, 0.0);
    let s: FmuState = i
        .deserialize_fmu_state(&linux_state)
        .expect("a state serialized by linux64 deserializes here");
    i.set_fmu_state(&s).unwrap();
    let t = time(&mut i);
    assert_eq!(step(&mut i, t, 1.5), OK);

    let compared = n_steps * (outputs().len() + 2);
    let worst = diffs.iter().filter_map(|d| d.ulp).max().unwrap_or(0);
    let mut report = format!(
        "{}: {compared} values compared with linux64 bit for bit, {} differ (worst {worst} ulp)\n",
        platform(),
        diffs.len()
    );
    for d in &diffs {
        report.push_str(&d.text);
        report.push('\n');
    }
    std::fs::write(scratch().join("bit-identity.txt"), &report).unwrap();
    eprint!("{report}");
    // The physics takes its transcendental functions from the pure-Rust libm crate, not the
    // platform's C library (glibc on linux64, mingw-w64's libmingwex and msvcrt.dll on win64,
    // which round differently in the last bits), so the platforms must agree bit for bit.
    assert!(
        diffs.is_empty(),
        "{} differs from linux64 in {} values (worst {worst} ulp), see above: some arithmetic \
         comes from the platform's C math library again",
        platform(),
        diffs.len()
    );
}

/// One `name=bits` pair that differs between the platforms.
struct Diff {
    /// Distance in units in the last place, for two finite reals of the same sign.
    ulp: Option<u64>,
    text: String,
}

impl Diff {
    fn new(step: usize, a: &str, b: &str) -> Diff {
        let (name, va) = a.split_once('=').unwrap_or(("?", a));
        let vb = b.split_once('=').map_or(b, |(_, v)| v);
        let p = platform();
        match (u64::from_str_radix(va, 16), u64::from_str_radix(vb, 16)) {
            (Ok(x), Ok(y)) if va.len() == 16 && vb.len() == 16 => {
                let (fx, fy) = (f64::from_bits(x), f64::from_bits(y));
                let same_sign = fx.is_sign_negative() == fy.is_sign_negative();
                let ulp = (same_sign && fx.is_finite() && fy.is_finite()).then(|| x.abs_diff(y));
                Diff {
                    ulp,
                    text: format!(
                        "  step {step:2} {name:<18} linux64 {fx:<22e} {p} {fy:<22e} {}",
                        ulp.map_or("sign or class differs".to_string(), |u| format!("{u} ulp"))
                    ),
                }
            }
            _ => Diff {
                ulp: None,
                text: format!(
                    "  step {step:2} {name}: linux64 {}, {p} {}",
                    shorten(va),
                    shorten(vb)
                ),
            },
        }
    }
}

fn shorten(s: &str) -> String {
    if s.len() > 40 {
        format!("{}...", &s[..40])
    } else {
        s.to_string()
    }
}
