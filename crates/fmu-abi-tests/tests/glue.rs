//! The generic glue through the VehicleBody's exported `extern "C"` functions, in-process, with
//! a NULL logger: these run under Miri (`scripts/miri`), which checks every pointer use, the
//! FMU-state bookkeeping and that nothing leaks. The capturing logger (C-variadic) and the random
//! sequences are in `tests/robustness*.rs`.
use fmi2_export::glue;
use fmi2_export::model::Model;
use fmi2_export::state::{self, ComponentState, Phase};
use fmi2_export::types::*;
use std::ffi::c_char;
use vehicle_body::fmi2_exports::*;
use vehicle_body::{MODEL_INFO, VehicleBody, vr};

use fmu_abi_tests::serialize;
use std::ptr::{null, null_mut};

const OK: fmi2Status = fmi2Status::fmi2OK;
const ERROR: fmi2Status = fmi2Status::fmi2Error;
const WARNING: fmi2Status = fmi2Status::fmi2Warning;
const DISCARD: fmi2Status = fmi2Status::fmi2Discard;

fn guid() -> std::ffi::CString {
    std::ffi::CString::new(MODEL_INFO.guid).unwrap()
}

fn quiet() -> fmi2CallbackFunctions {
    fmi2CallbackFunctions::default()
}

fn new_instance(logging_on: bool) -> fmi2Component {
    let g = guid();
    let cb = quiet();
    let c = unsafe {
        fmi2Instantiate(
            c"t".as_ptr(),
            1,
            g.as_ptr(),
            null(),
            &cb,
            0,
            logging_on as i32,
        )
    };
    assert!(!c.is_null());
    c
}

fn initialized() -> fmi2Component {
    let c = new_instance(true);
    unsafe {
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 1, 100.0), OK);
        assert_eq!(fmi2EnterInitializationMode(c), OK);
        assert_eq!(
            fmi2SetReal(
                c,
                [vr::F_TRACTION, vr::V0].as_ptr(),
                2,
                [1500.0, 2.0].as_ptr()
            ),
            OK
        );
        assert_eq!(fmi2ExitInitializationMode(c), OK);
    }
    c
}

fn get(c: fmi2Component, vr: u32) -> f64 {
    let mut x = f64::NAN;
    assert_eq!(unsafe { fmi2GetReal(c, &vr, 1, &mut x) }, OK);
    x
}

#[test]
fn lifecycle_values_and_steps() {
    let c = initialized();
    unsafe {
        assert_eq!(get(c, vr::V), 2.0);
        assert_eq!(fmi2DoStep(c, 0.0, 0.5, 1), OK);
        assert_eq!(fmi2DoStep(c, 0.5, 0.5, 0), OK);
        let v = get(c, vr::V);
        assert!(v > 2.0 && v.is_finite());
        // Fixed parameter after initialization, output, NaN: refused.
        assert_eq!(fmi2SetReal(c, [vr::M].as_ptr(), 1, [1.0].as_ptr()), ERROR);
        assert_eq!(fmi2SetReal(c, [vr::V].as_ptr(), 1, [1.0].as_ptr()), ERROR);
        assert_eq!(
            fmi2SetReal(c, [vr::F_TRACTION].as_ptr(), 1, [f64::NAN].as_ptr()),
            ERROR
        );
        assert_eq!(get(c, vr::F_TRACTION), 1500.0);
        // A negative brake is clipped to 0: a warning the first time, then silently.
        assert_eq!(
            fmi2SetReal(c, [vr::F_BRAKE].as_ptr(), 1, [-1.0].as_ptr()),
            WARNING
        );
        assert_eq!(
            fmi2SetReal(c, [vr::F_BRAKE].as_ptr(), 1, [-2.0].as_ptr()),
            OK
        );
        assert_eq!(get(c, vr::F_BRAKE), 0.0);
        // Booleans: the tunable flag is settable, the output flag not.
        assert_eq!(
            fmi2SetBoolean(c, [vr::CLIP_TO_LIMITS].as_ptr(), 1, [7].as_ptr()),
            OK
        );
        assert_eq!(
            fmi2SetBoolean(c, [vr::LIMIT_EXCEEDED].as_ptr(), 1, [1].as_ptr()),
            ERROR
        );
        let mut b = [-1; 2];
        assert_eq!(
            fmi2GetBoolean(
                c,
                [vr::CLIP_TO_LIMITS, vr::LIMIT_EXCEEDED].as_ptr(),
                2,
                b.as_mut_ptr()
            ),
            OK
        );
        assert_eq!(b[0], 1);
        // Wrong time, past the stop time, h <= 0: refused, time unchanged.
        assert_eq!(fmi2DoStep(c, 0.5, 1.0, 0), ERROR);
        assert_eq!(fmi2DoStep(c, 1.0, 200.0, 0), ERROR);
        assert_eq!(fmi2DoStep(c, 1.0, 0.0, 0), ERROR);
        let mut t = 0.0;
        assert_eq!(fmi2GetRealStatus(c, 2, &mut t), OK);
        assert_eq!(t, 1.0);
        let mut s = OK;
        assert_eq!(fmi2GetStatus(c, 0, &mut s), DISCARD);
        assert_eq!(fmi2Terminate(c), OK);
        assert_eq!(fmi2DoStep(c, 1.0, 1.0, 0), ERROR);
        assert_eq!(fmi2Reset(c), OK);
        assert_eq!(fmi2GetReal(c, [vr::V].as_ptr(), 1, &mut t), ERROR);
        fmi2FreeInstance(c);
    }
}

#[test]
fn null_and_bad_arguments() {
    let n = null_mut();
    let g = guid();
    let cb = quiet();
    unsafe {
        assert_eq!(fmi2DoStep(n, 0.0, 1.0, 0), ERROR);
        assert_eq!(
            fmi2GetReal(n, [vr::F_TRACTION].as_ptr(), 1, [0.0].as_mut_ptr()),
            ERROR
        );
        assert_eq!(fmi2SetFMUstate(n, n), ERROR);
        assert_eq!(fmi2Reset(n), ERROR);
        fmi2FreeInstance(n);
        // Refused instantiations: NULL callbacks, no such fmuType, GUID. (Model Exchange is
        // accepted: tests/model_exchange.rs.)
        assert!(fmi2Instantiate(c"x".as_ptr(), 1, g.as_ptr(), null(), null(), 0, 0).is_null());
        assert!(fmi2Instantiate(c"x".as_ptr(), 0, g.as_ptr(), null(), null(), 0, 0).is_null());
        assert!(fmi2Instantiate(c"x".as_ptr(), 7, g.as_ptr(), null(), &cb, 0, 0).is_null());
        assert!(fmi2Instantiate(c"x".as_ptr(), 1, c"{x}".as_ptr(), null(), &cb, 0, 0).is_null());
        assert!(fmi2Instantiate(null(), 1, g.as_ptr(), null(), &cb, 0, 0).is_null());
        assert!(fmi2Instantiate(c"x".as_ptr(), 1, null(), null(), &cb, 0, 0).is_null());
    }
    let c = initialized();
    let vr = [0u32];
    let mut r = [-1.0];
    unsafe {
        // NULL arrays: fine with nvr = 0, refused with nvr > 0; huge nvr refused unread.
        assert_eq!(fmi2GetReal(c, null(), 0, null_mut()), OK);
        assert_eq!(fmi2SetReal(c, null(), 0, null()), OK);
        assert_eq!(fmi2GetInteger(c, null(), 0, null_mut()), OK);
        assert_eq!(fmi2SetString(c, null(), 0, null()), OK);
        assert_eq!(fmi2GetReal(c, null(), 1, r.as_mut_ptr()), ERROR);
        assert_eq!(fmi2GetReal(c, vr.as_ptr(), 1, null_mut()), ERROR);
        assert_eq!(fmi2SetBoolean(c, vr.as_ptr(), 1, null()), ERROR);
        assert_eq!(fmi2SetDebugLogging(c, 1, 3, null()), ERROR);
        for big in [glue::MAX_NVR + 1, usize::MAX] {
            assert_eq!(fmi2GetReal(c, vr.as_ptr(), big, r.as_mut_ptr()), ERROR);
            assert_eq!(fmi2SetReal(c, vr.as_ptr(), big, r.as_ptr()), ERROR);
            assert_eq!(
                fmi2GetString(c, vr.as_ptr(), big, [null(); 1].as_mut_ptr()),
                ERROR
            );
        }
        // Wrong types, unknown and duplicate references; a refused get writes nothing.
        assert_eq!(
            fmi2GetString(c, vr.as_ptr(), 1, [null(); 1].as_mut_ptr()),
            ERROR
        );
        assert_eq!(
            fmi2GetReal(
                c,
                [vr::F_TRACTION, vr::CLIP_TO_LIMITS].as_ptr(),
                2,
                [-1.0; 2].as_mut_ptr()
            ),
            ERROR
        );
        let mut two = [-1.0; 2];
        assert_eq!(
            fmi2GetReal(c, [vr::F_TRACTION, 4000].as_ptr(), 2, two.as_mut_ptr()),
            ERROR
        );
        assert_eq!(two, [-1.0, -1.0]);
        assert_eq!(
            fmi2SetReal(
                c,
                [vr::F_BRAKE, vr::F_BRAKE].as_ptr(),
                2,
                [5.0, 6.0].as_ptr()
            ),
            OK
        );
        assert_eq!(get(c, vr::F_BRAKE), 6.0);
        // Status kinds outside the enum, NULL value.
        assert_eq!(fmi2GetRealStatus(c, 9, r.as_mut_ptr()), ERROR);
        assert_eq!(fmi2GetBooleanStatus(c, -1, [0].as_mut_ptr()), ERROR);
        assert_eq!(fmi2GetRealStatus(c, 2, null_mut()), ERROR);
        // Categories: unknown, NULL, invalid UTF-8.
        let bad = [b'l', 0xff, 0];
        for cat in [c"nope".as_ptr(), null(), bad.as_ptr() as *const c_char] {
            assert_eq!(fmi2SetDebugLogging(c, 1, 1, [cat].as_ptr()), ERROR);
        }
        assert_eq!(
            fmi2SetDebugLogging(c, 1, 1, [c"logEvents".as_ptr()].as_ptr()),
            OK
        );
        // A step whose end time overflows, and one whose result would not be finite.
        assert_eq!(fmi2Reset(c), OK);
        assert_eq!(fmi2EnterInitializationMode(c), OK);
        assert_eq!(fmi2ExitInitializationMode(c), OK);
        assert_eq!(fmi2DoStep(c, 0.0, f64::MAX, 0), OK);
        assert_eq!(fmi2DoStep(c, f64::MAX, f64::MAX, 0), ERROR);
        assert_eq!(fmi2Reset(c), OK);
        assert_eq!(
            fmi2SetReal(c, [vr::F_TRACTION].as_ptr(), 1, [f64::MAX].as_ptr()),
            OK
        );
        assert_eq!(fmi2EnterInitializationMode(c), OK);
        assert_eq!(fmi2ExitInitializationMode(c), OK);
        assert_eq!(fmi2DoStep(c, 0.0, 1.0, 0), ERROR);
        assert_eq!(get(c, vr::V), 0.0);
        assert_eq!(get(c, vr::X), 0.0);
        fmi2FreeInstance(c);
    }
}

#[test]
fn loggingon_false_then_one_category_turns_on_that_one() {
    let c = new_instance(false);
    unsafe {
        assert_eq!(
            fmi2SetDebugLogging(c, 1, 1, [c"logEvents".as_ptr()].as_ptr()),
            OK
        );
    }
    // Only after the call: a reference held across it would alias the glue's &mut.
    let inst = unsafe { &*(c as *const glue::Component<vehicle_body::VehicleBody>) };
    assert!(inst.category_on(glue::LOG_EVENTS));
    assert!(!inst.category_on(glue::LOG_CALLS));
    unsafe { fmi2FreeInstance(c) };
}

fn deserialize(c: fmi2Component, bytes: &[u8], size: usize) -> (fmi2Status, fmi2FMUstate) {
    let mut s = null_mut();
    let got = unsafe { fmi2DeSerializeFMUstate(c, bytes.as_ptr() as *const c_char, size, &mut s) };
    (got, s)
}

#[test]
fn fmu_states_pointers_and_serialization() {
    let c = initialized();
    let other = new_instance(false);
    unsafe {
        assert_eq!(fmi2DoStep(c, 0.0, 1.0, 0), OK);
        let v1 = get(c, vr::V);
        let mut s = null_mut();
        assert_eq!(fmi2GetFMUstate(c, &mut s), OK);
        let kept = s;
        assert_eq!(fmi2GetFMUstate(c, &mut s), OK, "reusing a state");
        assert_eq!(s, kept);
        assert_eq!(fmi2DoStep(c, 1.0, 1.0, 0), OK);
        assert_eq!(fmi2SetFMUstate(c, s), OK);
        assert_eq!(get(c, vr::V), v1);
        // Pointers not handed out: a local, another instance's state, NULL. Never read.
        let mut local = 0u64;
        let bogus = &mut local as *mut u64 as fmi2FMUstate;
        let mut os = null_mut();
        assert_eq!(fmi2GetFMUstate(other, &mut os), OK);
        for p in [bogus, os] {
            assert_eq!(fmi2SetFMUstate(c, p), ERROR);
            assert_eq!(fmi2GetFMUstate(c, &mut { p }), ERROR);
            assert_eq!(fmi2FreeFMUstate(c, &mut { p }), ERROR);
            assert_eq!(fmi2SerializedFMUstateSize(c, p, &mut 0), ERROR);
        }
        assert_eq!(fmi2SetFMUstate(c, null_mut()), ERROR);
        assert_eq!(fmi2GetFMUstate(c, null_mut()), ERROR);
        assert_eq!(fmi2FreeFMUstate(c, null_mut()), OK);
        assert_eq!(fmi2FreeFMUstate(c, &mut null_mut()), OK);
        // Serialization: round trip; every truncation and a flip in every 7th byte refused.
        let bytes = serialize(c, s);
        let mut buf = vec![0u8; bytes.len() - 1];
        assert_eq!(
            fmi2SerializeFMUstate(c, s, buf.as_mut_ptr() as *mut c_char, buf.len()),
            ERROR
        );
        assert_eq!(fmi2SerializeFMUstate(c, s, null_mut(), bytes.len()), ERROR);
        let (got, t) = deserialize(c, &bytes, bytes.len());
        assert_eq!(got, OK);
        assert_eq!(fmi2SetFMUstate(c, t), OK);
        assert_eq!(get(c, vr::V), v1);
        for len in (0..bytes.len()).step_by(5) {
            assert_eq!(
                deserialize(c, &bytes[..len], len).0,
                ERROR,
                "truncated to {len}"
            );
        }
        for i in (0..bytes.len()).step_by(7) {
            let mut b = bytes.clone();
            b[i] ^= 0x5a;
            assert_eq!(deserialize(c, &b, b.len()), (ERROR, null_mut()), "byte {i}");
        }
        let mut longer = bytes.clone();
        longer.push(0);
        assert_eq!(deserialize(c, &longer, longer.len()).0, ERROR);
        assert_eq!(deserialize(c, &bytes, isize::MAX as usize + 1).0, ERROR);
        assert_eq!(deserialize(c, &bytes, usize::MAX).0, ERROR);
        let mut z = null_mut();
        assert_eq!(fmi2DeSerializeFMUstate(c, null(), 8, &mut z), ERROR);
        // A state of another instance of the same FMU deserializes fine.
        let (got, u) = deserialize(c, &serialize(other, os), bytes.len());
        assert_eq!(got, OK);
        // Free one, then its pointer is stale.
        let mut f = t;
        assert_eq!(fmi2FreeFMUstate(c, &mut f), OK);
        assert!(f.is_null());
        assert_eq!(fmi2SetFMUstate(c, t), ERROR);
        let _ = u;
        // s and u stay allocated: fmi2FreeInstance frees them (Miri checks for leaks).
        fmi2FreeInstance(c);
        fmi2FreeInstance(other);
    }
}

/// A serialized state with a valid checksum but contents no instance could have.
#[test]
fn forged_states_are_refused() {
    let c = new_instance(false);
    let base = ComponentState::fresh(&MODEL_INFO, VehicleBody::DISCRETE_STATES);
    let forged = |f: &dyn Fn(&mut ComponentState)| {
        let mut core = base.clone();
        f(&mut core);
        state::serialize(&MODEL_INFO, &core)
    };
    let bad: [&dyn Fn(&mut ComponentState); 6] = [
        &|k| k.phase = Phase::StepInProgress,
        // A phase the glue never enters: not a state this FMU wrote.
        &|k| k.phase = Phase::StepFailed,
        &|k| k.time = f64::INFINITY,
        &|k| k.stop_time = Some(-1.0),
        &|k| k.values.real[vehicle_body::real::M] = -3.0,
        &|k| {
            k.phase = Phase::StepComplete;
            k.values.real[vehicle_body::real::M] = 1e300;
            k.values.real[vehicle_body::real::G] = 1e300;
        },
    ];
    for f in bad {
        let b = forged(f);
        assert_eq!(deserialize(c, &b, b.len()), (ERROR, null_mut()));
    }
    unsafe {
        fmi2FreeInstance(c);
    }
}

/// fmi2FreeInstance in every state with FMU states outstanding (Miri: no leak, no UB).
#[test]
fn free_in_every_state() {
    for stop in 0..4 {
        let c = new_instance(true);
        unsafe {
            let mut s = null_mut();
            assert_eq!(fmi2GetFMUstate(c, &mut s), OK);
            if stop >= 1 {
                assert_eq!(fmi2EnterInitializationMode(c), OK);
            }
            if stop >= 2 {
                assert_eq!(fmi2ExitInitializationMode(c), OK);
                let mut t = null_mut();
                assert_eq!(fmi2GetFMUstate(c, &mut t), OK);
                assert_eq!(fmi2DoStep(c, 0.0, -1.0, 0), ERROR);
            }
            if stop >= 3 {
                assert_eq!(fmi2Terminate(c), OK);
            }
            fmi2FreeInstance(c);
        }
    }
}
