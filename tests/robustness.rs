//! Robustness of the FMU's C API against a hostile importer, in-process through the exported
//! `extern "C"` functions (`vehicle::fmi2_exports`):
//!
//! - random call sequences with random arguments, every status, value and log record checked
//!   against an independent reference model of the FMI 2.0 CS state machine (`common/robust.rs`);
//! - NULL and bad pointers and arguments to every function.
//!
//! `VB_LONG_TESTS=1` runs more and longer sequences; `VB_FUZZ_SEED=<u64>|random` picks the seed
//! (shard `k` of the two runs from the seed + k; each prints the seed it ran).

#[path = "common/robust.rs"]
mod robust;

use fmi2_export::Error;
use fmi2_export::glue::Phase;
use fmi2_export::table::VariableType;
use fmi2_sys::*;
use robust::*;
use std::ffi::{CString, c_char};
use std::time::Duration;
use vehicle_body::fmi2_exports as fmu;
use vehicle_body::vr;

fn seed() -> u64 {
    robust::seed(0x5eed_f4d1_2024)
}

/// The random sequences in two shards of their own seeds, two tests that the harness runs on two
/// threads: the long run's 20,000 sequences took one core for over two minutes of CI while the
/// other idled.
#[test]
fn random_call_sequences_follow_the_reference_model_shard_0() {
    random_call_sequences(0);
}

#[test]
fn random_call_sequences_follow_the_reference_model_shard_1() {
    random_call_sequences(1);
}

/// Shard `shard` of 2: 10,000 sequences of up to 300 calls with `VB_LONG_TESTS=1`, else 2,000 of
/// up to 120 calls, from the seed `seed() + shard`.
fn random_call_sequences(shard: u64) {
    start_watchdog(Duration::from_secs(60));
    let (cases, max_len) = if long() { (10_000, 300) } else { (2_000, 120) };
    let seed = seed().wrapping_add(shard);
    let (s, took, result) =
        run_sequences(cases, seed, &any_sequence(max_len), |(logging_on, ops)| {
            run_sequence(logging_on, &ops)
        });
    let names = [
        "instantiated",
        "initializationMode",
        "stepComplete",
        "stepInProgress",
        "stepFailed",
        "stepCanceled",
        "terminated",
        "error",
    ];
    println!(
        "random sequences (shard {shard}, seed {seed}): {} sequences, {} FMI calls ({} OK, {} Error, {} Discard, \
         {} Warning), {} instances, {} log records, in {:.2?}; longest call {:?}",
        s.sequences,
        s.calls,
        s.ok,
        s.error,
        s.discard,
        s.warning,
        s.instances,
        s.log_records,
        took,
        s.max_call
    );
    println!("  calls by state: {}", counts_line(&names, &s.by_phase));
    println!(
        "  {} steps done, {} FMU states restored, {} deserializations accepted, {} refused \
         ({} forged), {} directional derivatives, {} steps refused for a non-finite result, \
         {} steps with a non-finite output",
        s.steps_ok,
        s.states_restored,
        s.deserialized_ok,
        s.deserialized_refused,
        s.forged_refused,
        s.derivatives_ok,
        s.nonfinite_refused,
        s.nonfinite_outputs
    );
    assert_eq!(
        s.nonfinite_outputs, 0,
        "a step produced a non-finite output"
    );
    panic_on_failure(
        result,
        &format!("{SUITE}/shard_{shard}"),
        seed,
        |(logging_on, ops)| (*logging_on, ops.clone()),
        &format!(
            "shard {shard}, seed {seed} (VB_FUZZ_SEED={})",
            seed.wrapping_sub(shard)
        ),
    );
    // The sequences must reach every state the FMU enters (instantiated, initialization mode,
    // step complete, terminated), and never one it does not: fmi2DoStep is synchronous and a
    // refused call changes nothing, and forged states in the other phases are refused.
    for (i, n) in names.iter().enumerate() {
        if matches!(i, 0 | 1 | 2 | 6) {
            assert!(s.by_phase[i] > 0, "no call was made in state {n}");
        } else {
            assert_eq!(s.by_phase[i], 0, "the instance was in state {n}");
        }
    }
    assert!(s.steps_ok > 1000 && s.states_restored > 100 && s.deserialized_ok > 100);
    assert!(
        s.warning > 10,
        "the sequences clip inputs: {} warnings",
        s.warning
    );
}

/// The name of this suite's saved cases (`tests/data/sequences/<SUITE>-*.ron`).
const SUITE: &str = "robustness";

/// The saved call lists (`tests/data/sequences/robustness-*.ron`, or the one file
/// `VB_REPLAY` names) replayed and checked as a random sequence is.
#[test]
fn replay_saved_sequences() {
    let cases = saved_cases::<(bool, Vec<Op>)>(SUITE);
    for (file, saved) in &cases {
        let (logging_on, ops) = &saved.case;
        println!(
            "{}: {} calls (from seed {})",
            file.display(),
            ops.len(),
            saved.seed
        );
        run_sequence(*logging_on, ops);
    }
    if std::env::var_os("VB_REPLAY").is_none() {
        assert!(!cases.is_empty(), "no saved case in tests/data/sequences");
    }
}

/// The reference's table, read from the XML with the schema's parser, agrees with the variable
/// table the build generated from it.
#[test]
fn reference_table_is_the_model_description() {
    use fmi2_export::table::{Causality, Variability, VariableType};
    let info = &vehicle_body::MODEL_INFO;
    for var in REALS.iter() {
        let spec = info.lookup(VariableType::Real, var.vr).expect(var.name);
        assert_eq!(spec.name, var.name);
        let kind = match (spec.causality, spec.variability) {
            (Causality::Input, _) => Kind::Input,
            (Causality::Parameter, Variability::Fixed) => Kind::Fixed,
            (Causality::Parameter, Variability::Tunable) => Kind::Tunable,
            (Causality::Output, _) => Kind::Output,
            other => panic!("{}: {other:?}", var.name),
        };
        assert_eq!(kind, var.kind, "{}", var.name);
        assert_eq!(
            spec.min.unwrap_or(f64::NEG_INFINITY),
            var.min,
            "{}",
            var.name
        );
        assert_eq!(spec.max.unwrap_or(f64::INFINITY), var.max, "{}", var.name);
    }
    assert_eq!(info.n_real, REALS.len());
    assert_eq!(info.variables.len(), REALS.len() + 2);
    assert_eq!(info.guid, GUID);
    assert_eq!(info.log_categories, CATEGORIES);
    let starts = real_starts();
    for vr in 0..N_REAL as u32 {
        let a = info.real_starts()[real_slot(vr)];
        let b = starts[vr as usize];
        assert!(
            a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
            "start of vr {vr}"
        );
    }
    assert_eq!(serialized_len(), {
        let f = Fmu::new("len", false);
        let mut s = std::ptr::null_mut();
        let mut n = 0;
        unsafe {
            assert_eq!(fmu::fmi2GetFMUstate(f.c, &mut s), fmi2Status::fmi2OK);
            assert_eq!(
                fmu::fmi2SerializedFMUstateSize(f.c, s, &mut n),
                fmi2Status::fmi2OK
            );
        }
        f.free();
        n
    });
}

// ------------------------------------------------------------------------------------------
// Part 3: pointers and arguments
// ------------------------------------------------------------------------------------------

/// Every function that takes an instance returns fmi2Error for NULL (and FreeInstance does
/// nothing), whatever the other arguments.
#[test]
fn null_instance_is_refused_by_every_function() {
    let n = std::ptr::null_mut();
    let vr = [0u32];
    let mut r = [0.0];
    let mut i = [0];
    let mut s: [fmi2String; 1] = [std::ptr::null()];
    let mut st: fmi2FMUstate = std::ptr::null_mut();
    let mut size = 0usize;
    let mut buf = [0 as c_char; 8];
    let mut status = fmi2OK;
    unsafe {
        let results = [
            fmu::fmi2SetDebugLogging(n, 1, 0, std::ptr::null()),
            fmu::fmi2SetupExperiment(n, 0, 0.0, 0.0, 0, 0.0),
            fmu::fmi2EnterInitializationMode(n),
            fmu::fmi2ExitInitializationMode(n),
            fmu::fmi2Terminate(n),
            fmu::fmi2Reset(n),
            fmu::fmi2GetReal(n, vr.as_ptr(), 1, r.as_mut_ptr()),
            fmu::fmi2GetInteger(n, vr.as_ptr(), 1, i.as_mut_ptr()),
            fmu::fmi2GetBoolean(n, vr.as_ptr(), 1, i.as_mut_ptr()),
            fmu::fmi2GetString(n, vr.as_ptr(), 1, s.as_mut_ptr()),
            fmu::fmi2SetReal(n, vr.as_ptr(), 1, r.as_ptr()),
            fmu::fmi2SetInteger(n, vr.as_ptr(), 1, i.as_ptr()),
            fmu::fmi2SetBoolean(n, vr.as_ptr(), 1, i.as_ptr()),
            fmu::fmi2SetString(n, vr.as_ptr(), 1, s.as_ptr()),
            fmu::fmi2GetFMUstate(n, &mut st),
            fmu::fmi2SetFMUstate(n, st),
            fmu::fmi2FreeFMUstate(n, &mut st),
            fmu::fmi2SerializedFMUstateSize(n, st, &mut size),
            fmu::fmi2SerializeFMUstate(n, st, buf.as_mut_ptr(), 8),
            fmu::fmi2DeSerializeFMUstate(n, buf.as_ptr(), 8, &mut st),
            fmu::fmi2GetDirectionalDerivative(
                n,
                vr.as_ptr(),
                1,
                vr.as_ptr(),
                1,
                r.as_ptr(),
                r.as_mut_ptr(),
            ),
            fmu::fmi2SetRealInputDerivatives(n, vr.as_ptr(), 1, i.as_ptr(), r.as_ptr()),
            fmu::fmi2GetRealOutputDerivatives(n, vr.as_ptr(), 1, i.as_ptr(), r.as_mut_ptr()),
            fmu::fmi2DoStep(n, 0.0, 0.1, 0),
            fmu::fmi2CancelStep(n),
            fmu::fmi2GetStatus(n, 0, &mut status),
            fmu::fmi2GetRealStatus(n, 2, r.as_mut_ptr()),
            fmu::fmi2GetIntegerStatus(n, 0, i.as_mut_ptr()),
            fmu::fmi2GetBooleanStatus(n, 3, i.as_mut_ptr()),
            fmu::fmi2GetStringStatus(n, 0, s.as_mut_ptr()),
        ];
        for (k, got) in results.iter().enumerate() {
            assert_eq!(*got, fmi2Error, "function #{k} with a NULL instance");
        }
        fmu::fmi2FreeInstance(n);
        assert!(st.is_null() && size == 0 && r[0] == 0.0 && i[0] == 0 && s[0].is_null());
        assert_eq!(
            std::ffi::CStr::from_ptr(fmu::fmi2GetTypesPlatform()),
            c"default"
        );
        assert_eq!(std::ffi::CStr::from_ptr(fmu::fmi2GetVersion()), c"2.0");
    }
}

/// Asserts that the call returns fmi2Error and logs one error containing the needle.
macro_rules! refused {
    ($f:expr, $name:expr, $why:pat, $call:expr) => {{
        let got = $call;
        assert_eq!(got, fmi2Error, "{}", $name);
        assert_refused!($f, $name, $why);
    }};
}

/// The call logged one error naming `$function` ([`assert_error_logged`]) and the glue's reason
/// (its typed error) matches `$why`.
macro_rules! assert_refused {
    ($f:expr, $function:expr, $why:pat) => {
        assert_refused!($f, $function, $why if true)
    };
    ($f:expr, $function:expr, $why:pat if $guard:expr) => {{
        assert_error_logged($f, $function);
        let e = last_error($f);
        assert!(
            matches!(e, Some($why) if $guard),
            "{}: refused with {e:?}, expected {}",
            $function,
            stringify!($why)
        );
    }};
}

fn initialized(name: &str) -> Fmu {
    let f = Fmu::new(name, true);
    unsafe {
        assert_eq!(fmu::fmi2SetupExperiment(f.c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
        assert_eq!(fmu::fmi2EnterInitializationMode(f.c), fmi2OK);
        assert_eq!(fmu::fmi2ExitInitializationMode(f.c), fmi2OK);
    }
    f.take_logs();
    f
}

/// Asserts that the call logged exactly one error naming `function`, with a declared category
/// and escaped text; returns its message.
fn assert_error_logged(f: &Fmu, function: &str) -> String {
    let recs = f.take_logs();
    let errors: Vec<_> = recs.iter().filter(|r| r.status == 3).collect();
    assert_eq!(errors.len(), 1, "{function}: {recs:?}");
    let e = errors[0];
    assert_eq!(e.category, "logStatusError", "{e:?}");
    assert!(e.message.starts_with(function), "{e:?}");
    assert!(escaped_ok(&e.message), "{e:?}");
    e.message.clone()
}

#[test]
fn null_arrays_are_allowed_only_when_empty() {
    let f = initialized("nulls");
    let c = f.c;
    let null_vr: *const u32 = std::ptr::null();
    let vr = [0u32];
    let bvr = [vr::CLIP_TO_LIMITS];
    let mut r = [0.0];
    let mut b = [0];
    unsafe {
        // nvr = 0 with NULL arrays: allowed, for every get and set.
        assert_eq!(
            fmu::fmi2GetReal(c, null_vr, 0, std::ptr::null_mut()),
            fmi2OK
        );
        assert_eq!(fmu::fmi2SetReal(c, null_vr, 0, std::ptr::null()), fmi2OK);
        assert_eq!(
            fmu::fmi2GetBoolean(c, null_vr, 0, std::ptr::null_mut()),
            fmi2OK
        );
        assert_eq!(fmu::fmi2SetBoolean(c, null_vr, 0, std::ptr::null()), fmi2OK);
        assert_eq!(
            fmu::fmi2GetInteger(c, null_vr, 0, std::ptr::null_mut()),
            fmi2OK
        );
        assert_eq!(fmu::fmi2SetInteger(c, null_vr, 0, std::ptr::null()), fmi2OK);
        assert_eq!(
            fmu::fmi2GetString(c, null_vr, 0, std::ptr::null_mut()),
            fmi2OK
        );
        assert_eq!(fmu::fmi2SetString(c, null_vr, 0, std::ptr::null()), fmi2OK);
        assert_eq!(fmu::fmi2SetDebugLogging(c, 1, 0, std::ptr::null()), fmi2OK);
        f.take_logs();
        // nvr > 0 with a NULL array: refused, logged.
        refused!(
            &f,
            "fmi2GetReal",
            Error::NullArray { .. },
            fmu::fmi2GetReal(c, null_vr, 1, r.as_mut_ptr())
        );
        refused!(
            &f,
            "fmi2GetReal",
            Error::NullArray { .. },
            fmu::fmi2GetReal(c, vr.as_ptr(), 1, std::ptr::null_mut())
        );
        refused!(
            &f,
            "fmi2SetReal",
            Error::NullArray { .. },
            fmu::fmi2SetReal(c, null_vr, 1, r.as_ptr())
        );
        refused!(
            &f,
            "fmi2SetReal",
            Error::NullArray { .. },
            fmu::fmi2SetReal(c, vr.as_ptr(), 1, std::ptr::null())
        );
        refused!(
            &f,
            "fmi2GetBoolean",
            Error::NullArray { .. },
            fmu::fmi2GetBoolean(c, null_vr, 1, b.as_mut_ptr())
        );
        refused!(
            &f,
            "fmi2GetBoolean",
            Error::NullArray { .. },
            fmu::fmi2GetBoolean(c, bvr.as_ptr(), 1, std::ptr::null_mut())
        );
        refused!(
            &f,
            "fmi2SetBoolean",
            Error::NullArray { .. },
            fmu::fmi2SetBoolean(c, null_vr, 1, b.as_ptr())
        );
        refused!(
            &f,
            "fmi2SetBoolean",
            Error::NullArray { .. },
            fmu::fmi2SetBoolean(c, bvr.as_ptr(), 1, std::ptr::null())
        );
        refused!(
            &f,
            "fmi2GetInteger",
            Error::NullArray { .. },
            fmu::fmi2GetInteger(c, null_vr, 1, b.as_mut_ptr())
        );
        refused!(
            &f,
            "fmi2GetInteger",
            Error::NullArray { .. },
            fmu::fmi2GetInteger(c, vr.as_ptr(), 1, std::ptr::null_mut())
        );
        refused!(
            &f,
            "fmi2SetInteger",
            Error::NullArray { .. },
            fmu::fmi2SetInteger(c, vr.as_ptr(), 1, std::ptr::null())
        );
        refused!(
            &f,
            "fmi2GetString",
            Error::NullArray { .. },
            fmu::fmi2GetString(c, vr.as_ptr(), 1, std::ptr::null_mut())
        );
        refused!(
            &f,
            "fmi2SetString",
            Error::NullArray { .. },
            fmu::fmi2SetString(c, null_vr, 1, std::ptr::null())
        );
        refused!(
            &f,
            "fmi2SetDebugLogging",
            Error::NullArray { .. },
            fmu::fmi2SetDebugLogging(c, 1, 2, std::ptr::null())
        );
        assert_eq!(r[0], 0.0);
        assert_eq!(b[0], 0);
    }
    f.free();
}

#[test]
fn callbacks_null_and_logger_null() {
    let guid = CString::new(GUID).unwrap();
    unsafe {
        // NULL callbacks struct: no instance.
        let c = fmu::fmi2Instantiate(
            c"x".as_ptr(),
            1,
            guid.as_ptr(),
            std::ptr::null(),
            std::ptr::null(),
            0,
            1,
        );
        assert!(c.is_null());
        // NULL logger: works, silently, also through errors.
        let cb = callbacks(None, std::ptr::null_mut());
        let c = fmu::fmi2Instantiate(
            c"quiet".as_ptr(),
            1,
            guid.as_ptr(),
            std::ptr::null(),
            &*cb,
            0,
            1,
        );
        assert!(!c.is_null());
        assert_eq!(fmu::fmi2DoStep(c, 0.0, 1.0, 0), fmi2Error);
        assert_eq!(
            fmu::fmi2SetReal(c, [99u32].as_ptr(), 1, [1.0].as_ptr()),
            fmi2Error
        );
        assert_eq!(fmu::fmi2EnterInitializationMode(c), fmi2OK);
        assert_eq!(
            fmu::fmi2SetReal(c, [0u32].as_ptr(), 1, [1000.0].as_ptr()),
            fmi2OK
        );
        assert_eq!(fmu::fmi2ExitInitializationMode(c), fmi2OK);
        assert_eq!(fmu::fmi2DoStep(c, 0.0, 1.0, 0), fmi2OK);
        let mut s = fmi2OK;
        assert_eq!(fmu::fmi2GetStatus(c, 0, &mut s), fmi2Discard);
        let mut v = [0.0];
        assert_eq!(
            fmu::fmi2GetReal(c, [vr::V].as_ptr(), 1, v.as_mut_ptr()),
            fmi2OK
        );
        assert!(v[0] > 0.0);
        fmu::fmi2FreeInstance(c);
        // NULL logger with a refused instantiation: NULL, nothing to log through.
        let c = fmu::fmi2Instantiate(
            c"q".as_ptr(),
            2,
            guid.as_ptr(),
            std::ptr::null(),
            &*cb,
            0,
            1,
        );
        assert!(c.is_null());
    }
}

#[test]
fn refused_instantiations_return_null_and_say_why() {
    let guid = CString::new(GUID).unwrap();
    let bad_guid = c"{%s%n#r1#-not-it}";
    // (Model Exchange, fmuType 0, is accepted: tests/model_exchange.rs.)
    let cases: [(Option<&std::ffi::CStr>, i32, Option<&std::ffi::CStr>, &str); 7] = [
        (Some(c"type2"), 2, Some(&guid), "fmuType 2"),
        (Some(c"type-1"), -1, Some(&guid), "fmuType -1"),
        (
            Some(c"typemax"),
            i32::MAX,
            Some(&guid),
            "fmuType 2147483647",
        ),
        (Some(c"guid"), 1, Some(bad_guid), "{%%s%%n##r1##-not-it}"),
        (Some(c"noguid"), 1, None, "fmuGUID is NULL"),
        (None, 1, Some(&guid), "instanceName is NULL"),
        (Some(c""), 1, Some(&guid), "instanceName is empty"),
    ];
    for (name, ty, g, needle) in cases {
        let (c, sink, _cb) = instantiate_raw(name, ty, g, false);
        assert!(c.is_null(), "{needle}: an instance was created");
        let recs = sink.recs.borrow();
        assert_eq!(recs.len(), 1, "{needle}: {recs:?}");
        let r = &recs[0];
        assert_eq!(
            (r.status, r.category.as_str()),
            (3, "logStatusError"),
            "{r:?}"
        );
        assert!(r.message.starts_with("fmi2Instantiate"), "{r:?}");
        assert!(r.message.contains(needle), "{needle:?} not in {r:?}");
        assert!(escaped_ok(&r.message), "{r:?}");
    }
}

#[test]
fn wrong_type_value_references_and_duplicates() {
    let f = initialized("types");
    let c = f.c;
    unsafe {
        let real_vr = [vr::F_TRACTION];
        let mut s: [fmi2String; 1] = [std::ptr::null()];
        let mut i = [0];
        let mut r = [7.0];
        assert_eq!(
            fmu::fmi2GetString(c, real_vr.as_ptr(), 1, s.as_mut_ptr()),
            fmi2Error
        );
        assert_refused!(
            &f,
            "fmi2GetString",
            Error::NoSuchVariable {
                ty: VariableType::String,
                vr: 0
            }
        );
        assert!(s[0].is_null());
        assert_eq!(
            fmu::fmi2GetInteger(c, real_vr.as_ptr(), 1, i.as_mut_ptr()),
            fmi2Error
        );
        assert_refused!(
            &f,
            "fmi2GetInteger",
            Error::NoSuchVariable {
                ty: VariableType::Integer,
                ..
            }
        );
        assert_eq!(
            fmu::fmi2SetInteger(c, real_vr.as_ptr(), 1, i.as_ptr()),
            fmi2Error
        );
        assert_refused!(
            &f,
            "fmi2SetInteger",
            Error::NoSuchVariable {
                ty: VariableType::Integer,
                ..
            }
        );
        assert_eq!(
            fmu::fmi2GetBoolean(c, real_vr.as_ptr(), 1, i.as_mut_ptr()),
            fmi2Error
        );
        assert_refused!(
            &f,
            "fmi2GetBoolean",
            Error::NoSuchVariable {
                ty: VariableType::Boolean,
                ..
            }
        );
        assert_eq!(
            fmu::fmi2GetReal(c, [vr::CLIP_TO_LIMITS].as_ptr(), 1, r.as_mut_ptr()),
            fmi2Error
        );
        assert_refused!(
            &f,
            "fmi2GetReal",
            Error::NoSuchVariable {
                ty: VariableType::Real,
                vr: 100
            }
        );
        assert_eq!(r[0], 7.0);
        for bad in [N_REAL as u32, 99, 102, u32::MAX] {
            assert_eq!(
                fmu::fmi2SetReal(c, [bad].as_ptr(), 1, [1.0].as_ptr()),
                fmi2Error
            );
            assert_refused!(&f, "fmi2SetReal", Error::NoSuchVariable { vr, .. } if *vr == bad);
            assert_eq!(
                fmu::fmi2GetReal(c, [bad].as_ptr(), 1, r.as_mut_ptr()),
                fmi2Error
            );
            assert_refused!(&f, "fmi2GetReal", Error::NoSuchVariable { vr, .. } if *vr == bad);
        }
        // Duplicates: the last value wins; one bad element refuses the whole call.
        let vr = [vr::F_TRACTION, vr::F_TRACTION];
        assert_eq!(
            fmu::fmi2SetReal(c, vr.as_ptr(), 2, [10.0, 20.0].as_ptr()),
            fmi2OK
        );
        let vr3 = [vr::F_TRACTION, vr::F_BRAKE, 999];
        assert_eq!(
            fmu::fmi2SetReal(c, vr3.as_ptr(), 3, [30.0, 40.0, 1.0].as_ptr()),
            fmi2Error
        );
        assert_refused!(&f, "fmi2SetReal", Error::NoSuchVariable { vr: 999, .. });
        let mut out = [0.0; 3];
        let get = [vr::F_TRACTION, vr::F_BRAKE, vr::F_TRACTION];
        assert_eq!(
            fmu::fmi2GetReal(c, get.as_ptr(), 3, out.as_mut_ptr()),
            fmi2OK
        );
        assert_eq!(out, [20.0, 0.0, 20.0]);
        // A refused get writes nothing, even for the good elements before the bad one.
        let mut out = [-1.0; 2];
        assert_eq!(
            fmu::fmi2GetReal(c, [vr::F_TRACTION, 500].as_ptr(), 2, out.as_mut_ptr()),
            fmi2Error
        );
        assert_eq!(out, [-1.0, -1.0]);
        f.take_logs();
        // Outputs are never settable; fixed parameters not after initialization.
        assert_eq!(
            fmu::fmi2SetReal(c, [vr::V].as_ptr(), 1, [1.0].as_ptr()),
            fmi2Error
        );
        assert_refused!(&f, "fmi2SetReal", Error::NotSettable { name: "v", .. });
        assert_eq!(
            fmu::fmi2SetBoolean(c, [vr::LIMIT_EXCEEDED].as_ptr(), 1, [1].as_ptr()),
            fmi2Error
        );
        assert_refused!(
            &f,
            "fmi2SetBoolean",
            Error::NotSettable {
                name: "limit_exceeded",
                ..
            }
        );
        assert_eq!(
            fmu::fmi2SetReal(c, [vr::M].as_ptr(), 1, [1000.0].as_ptr()),
            fmi2Error
        );
        assert_refused!(&f, "fmi2SetReal", Error::NotSettable { name: "m", .. });
    }
    f.free();
}

#[test]
fn huge_nvr_is_refused_before_any_read() {
    let f = initialized("huge");
    let c = f.c;
    let vr = [0u32];
    let mut r = [0.0];
    let mut i = [0];
    let mut s: [fmi2String; 1] = [std::ptr::null()];
    let cats = [c"logEvents".as_ptr()];
    for n in [MAX_NVR + 1, usize::MAX / 2, usize::MAX] {
        unsafe {
            refused!(
                &f,
                "fmi2GetReal",
                Error::TooManyElements { .. },
                fmu::fmi2GetReal(c, vr.as_ptr(), n, r.as_mut_ptr())
            );
            refused!(
                &f,
                "fmi2SetReal",
                Error::TooManyElements { .. },
                fmu::fmi2SetReal(c, vr.as_ptr(), n, r.as_ptr())
            );
            refused!(
                &f,
                "fmi2GetBoolean",
                Error::TooManyElements { .. },
                fmu::fmi2GetBoolean(c, vr.as_ptr(), n, i.as_mut_ptr())
            );
            refused!(
                &f,
                "fmi2SetBoolean",
                Error::TooManyElements { .. },
                fmu::fmi2SetBoolean(c, vr.as_ptr(), n, i.as_ptr())
            );
            refused!(
                &f,
                "fmi2GetInteger",
                Error::TooManyElements { .. },
                fmu::fmi2GetInteger(c, vr.as_ptr(), n, i.as_mut_ptr())
            );
            refused!(
                &f,
                "fmi2SetInteger",
                Error::TooManyElements { .. },
                fmu::fmi2SetInteger(c, vr.as_ptr(), n, i.as_ptr())
            );
            refused!(
                &f,
                "fmi2GetString",
                Error::TooManyElements { .. },
                fmu::fmi2GetString(c, vr.as_ptr(), n, s.as_mut_ptr())
            );
            refused!(
                &f,
                "fmi2SetString",
                Error::TooManyElements { .. },
                fmu::fmi2SetString(c, vr.as_ptr(), n, s.as_ptr())
            );
            refused!(
                &f,
                "fmi2SetDebugLogging",
                Error::TooManyElements { .. },
                fmu::fmi2SetDebugLogging(c, 1, n, cats.as_ptr())
            );
            refused!(
                &f,
                "fmi2GetDirectionalDerivative",
                Error::TooManyElements { .. },
                fmu::fmi2GetDirectionalDerivative(
                    c,
                    vr.as_ptr(),
                    n,
                    vr.as_ptr(),
                    1,
                    r.as_ptr(),
                    r.as_mut_ptr(),
                )
            );
        }
    }
    f.free();
}

#[test]
fn status_functions_with_bad_kinds_and_states() {
    let f = Fmu::new("status", true);
    let c = f.c;
    let mut r = 0.0;
    let mut b = 7;
    unsafe {
        // Not in step complete: refused.
        assert_eq!(fmu::fmi2GetRealStatus(c, 2, &mut r), fmi2Error);
        assert_refused!(
            &f,
            "fmi2GetRealStatus",
            Error::NotAllowedInState {
                phase: Phase::Instantiated
            }
        );
        assert_eq!(fmu::fmi2EnterInitializationMode(c), fmi2OK);
        assert_eq!(fmu::fmi2ExitInitializationMode(c), fmi2OK);
        assert_eq!(fmu::fmi2DoStep(c, 0.0, 0.5, 0), fmi2OK);
        f.take_logs();
        for kind in [-1, 4, 17, i32::MIN, i32::MAX] {
            assert_eq!(fmu::fmi2GetRealStatus(c, kind, &mut r), fmi2Error);
            assert_refused!(&f, "fmi2GetRealStatus", Error::NotAStatusKind(k) if *k == kind);
            assert_eq!(fmu::fmi2GetBooleanStatus(c, kind, &mut b), fmi2Error);
            assert_refused!(&f, "fmi2GetBooleanStatus", Error::NotAStatusKind(_));
        }
        assert_eq!((r, b), (0.0, 7));
        assert_eq!(
            fmu::fmi2GetRealStatus(c, 2, std::ptr::null_mut()),
            fmi2Error
        );
        assert_refused!(&f, "fmi2GetRealStatus", Error::NullArgument { .. });
        assert_eq!(fmu::fmi2GetRealStatus(c, 2, &mut r), fmi2OK);
        assert_eq!(r, 0.5);
        assert_eq!(fmu::fmi2GetBooleanStatus(c, 3, &mut b), fmi2OK);
        assert_eq!(b, fmi2False);
        let mut i = 0;
        assert_eq!(fmu::fmi2GetIntegerStatus(c, 0, &mut i), fmi2Discard);
        let mut s: fmi2String = std::ptr::null();
        assert_eq!(fmu::fmi2GetStringStatus(c, 1, &mut s), fmi2Discard);
        assert!(s.is_null());
        // A discard is explained when warnings are logged.
        let recs = f.take_logs();
        assert!(
            recs.iter()
                .filter(|r| r.status == 2 && r.category == "logStatusWarning")
                .count()
                == 2,
            "{recs:?}"
        );
    }
    f.free();
}

#[test]
fn deserialize_with_an_impossible_size_is_refused() {
    let f = Fmu::new("size", false);
    let c = f.c;
    unsafe {
        let mut s = std::ptr::null_mut();
        assert_eq!(fmu::fmi2GetFMUstate(c, &mut s), fmi2OK);
        let mut buf = vec![0u8; serialized_len()];
        assert_eq!(
            fmu::fmi2SerializeFMUstate(c, s, buf.as_mut_ptr() as *mut c_char, buf.len()),
            fmi2OK
        );
        let mut t = std::ptr::null_mut();
        for size in [usize::MAX, isize::MAX as usize + 1] {
            assert_eq!(
                fmu::fmi2DeSerializeFMUstate(c, buf.as_ptr() as *const c_char, size, &mut t),
                fmi2Error
            );
            assert!(t.is_null());
        }
        assert_eq!(
            fmu::fmi2DeSerializeFMUstate(c, buf.as_ptr() as *const c_char, buf.len(), &mut t),
            fmi2OK
        );
        assert!(!t.is_null());
        // Freed at fmi2FreeInstance.
    }
    f.free();
}

/// A forged state (valid checksum) in stepInProgress would leave the instance unable to reset;
/// it is refused, and so are non-finite times and out-of-range inputs or parameters.
#[test]
fn forged_states_are_refused() {
    let f = Fmu::new("forged", true);
    let c = f.c;
    let mut bad = Vec::new();
    let base = RefState::fresh();
    bad.push((8u8, base.clone(), "step in progress"));
    let mut k = base.clone();
    k.time = f64::NAN;
    bad.push((4, k, "time"));
    let mut k = base.clone();
    k.stop = Some(-1.0);
    bad.push((4, k, "stop"));
    let mut k = base.clone();
    k.r[vr::M as usize] = -1.0;
    bad.push((1, k, "m"));
    let mut k = base.clone();
    k.r[vr::THETA as usize] = 3.0;
    bad.push((4, k, "theta"));
    let mut k = base.clone();
    k.r[vehicle_body::vr::G as usize] = 1e300;
    k.r[vr::M as usize] = 1e300;
    bad.push((4, k, "m*g"));
    let mut k = base.clone();
    k.r[vehicle_body::vr::G as usize] = 1e300;
    k.r[vr::M as usize] = 1e300;
    for (phase, core, what) in bad {
        let bytes = forge(phase, &core, false);
        let mut t = std::ptr::null_mut();
        let got = unsafe {
            fmu::fmi2DeSerializeFMUstate(c, bytes.as_ptr() as *const c_char, bytes.len(), &mut t)
        };
        assert_eq!(got, fmi2Error, "forged state ({what}) accepted");
        assert!(t.is_null());
        assert_refused!(&f, "fmi2DeSerializeFMUstate", Error::ImpossibleState { .. });
    }
    // Inconsistent parameters are fine before initialization (exit-init will refuse them).
    let bytes = forge(1, &k, false);
    let mut t = std::ptr::null_mut();
    let got = unsafe {
        fmu::fmi2DeSerializeFMUstate(c, bytes.as_ptr() as *const c_char, bytes.len(), &mut t)
    };
    assert_eq!(got, fmi2OK);
    unsafe {
        assert_eq!(fmu::fmi2SetFMUstate(c, t), fmi2OK);
        assert_eq!(fmu::fmi2EnterInitializationMode(c), fmi2OK);
        assert_eq!(fmu::fmi2ExitInitializationMode(c), fmi2Error);
        assert_eq!(fmu::fmi2Reset(c), fmi2OK);
    }
    f.free();
}

/// A step whose end time overflows is refused (the time would become infinite and no step could
/// follow).
#[test]
fn step_end_time_overflow_is_refused() {
    let f = initialized("overflow");
    let c = f.c;
    unsafe {
        assert_eq!(fmu::fmi2DoStep(c, 0.0, f64::MAX, 0), fmi2OK);
        let mut t = 0.0;
        assert_eq!(fmu::fmi2GetRealStatus(c, 2, &mut t), fmi2OK);
        assert_eq!(t, f64::MAX);
        f.take_logs();
        assert_eq!(fmu::fmi2DoStep(c, f64::MAX, f64::MAX, 0), fmi2Error);
        assert_refused!(&f, "fmi2DoStep", Error::StepEndOverflows { .. });
        assert_eq!(fmu::fmi2GetRealStatus(c, 2, &mut t), fmi2OK);
        assert_eq!(t, f64::MAX);
    }
    f.free();
}

/// `fmi2SetDebugLogging(true, ["logEvents"])` after `loggingOn = false` turns on events only.
#[test]
fn set_debug_logging_turns_on_only_the_categories_named() {
    let f = Fmu::new("cats", false);
    let c = f.c;
    unsafe {
        assert_eq!(
            fmu::fmi2SetDebugLogging(c, 1, 1, [c"logEvents".as_ptr()].as_ptr()),
            fmi2OK
        );
        assert_eq!(fmu::fmi2EnterInitializationMode(c), fmi2OK);
        let recs = f.take_logs();
        assert!(
            recs.is_empty(),
            "logCalls records although only logEvents is on: {recs:?}"
        );
        // An unknown category: refused, named (escaped), and nothing changed.
        let cats = [c"logCalls".as_ptr(), c"log%d#r3#".as_ptr()];
        assert_eq!(fmu::fmi2SetDebugLogging(c, 1, 2, cats.as_ptr()), fmi2Error);
        let message = assert_error_logged(&f, "fmi2SetDebugLogging");
        // The message itself is the subject here: the unknown name reaches the log escaped.
        assert!(message.contains("log%%d##r3##"), "{message}");
        assert!(matches!(
            last_error(&f),
            Some(Error::UnknownLogCategory { name, .. }) if name == "log%d#r3#"
        ));
        assert_eq!(fmu::fmi2ExitInitializationMode(c), fmi2OK);
        assert!(f.take_logs().is_empty());
    }
    f.free();
}

/// FreeInstance in every state, with FMU states outstanding, after errors (no crash here; the
/// leak check is in robustness_alloc.rs).
#[test]
fn free_in_every_state_with_states_outstanding() {
    for stop_at in 0..4 {
        let f = Fmu::new("free", true);
        let c = f.c;
        unsafe {
            let mut s = std::ptr::null_mut();
            assert_eq!(fmu::fmi2GetFMUstate(c, &mut s), fmi2OK);
            if stop_at > 0 {
                assert_eq!(fmu::fmi2EnterInitializationMode(c), fmi2OK);
                let mut s2 = std::ptr::null_mut();
                assert_eq!(fmu::fmi2GetFMUstate(c, &mut s2), fmi2OK);
            }
            if stop_at > 1 {
                assert_eq!(fmu::fmi2ExitInitializationMode(c), fmi2OK);
                assert_eq!(fmu::fmi2DoStep(c, 0.0, -1.0, 0), fmi2Error);
                assert_eq!(fmu::fmi2DoStep(c, 0.0, 1.0, 0), fmi2OK);
            }
            if stop_at > 2 {
                assert_eq!(fmu::fmi2Terminate(c), fmi2OK);
                assert_eq!(fmu::fmi2DoStep(c, 1.0, 1.0, 0), fmi2Error);
            }
        }
        f.free();
    }
}
