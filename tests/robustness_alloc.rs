//! Memory: no leak through the C API. A counting `#[global_allocator]` (this test binary only)
//! tracks the live bytes of the current thread; every scenario must bring them back to where
//! they were: instantiate/free cycles, freeing in every state after every kind of refused call
//! with FMU states still allocated, and random call sequences.
//!
//! `VB_LONG_TESTS=1` runs more random sequences.

#[path = "common/robust.rs"]
mod robust;

use fmi2_sys::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use robust::*;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::ffi::{CString, c_char};
use std::time::Instant;
use vehicle_body::fmi2_exports as fmu;
use vehicle_body::vr;

struct Counting;

thread_local! {
    /// Bytes allocated minus bytes freed by this thread (const-initialized: no allocation).
    static LIVE: Cell<isize> = const { Cell::new(0) };
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

fn add(n: isize) {
    // try_with: the allocator also runs while thread-locals are being torn down.
    let _ = LIVE.try_with(|l| l.set(l.get() + n));
    if n > 0 {
        let _ = ALLOCATIONS.try_with(|a| a.set(a.get() + 1));
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            add(layout.size() as isize);
        }
        p
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc_zeroed(layout) };
        if !p.is_null() {
            add(layout.size() as isize);
        }
        p
    }
    unsafe fn dealloc(&self, p: *mut u8, layout: Layout) {
        unsafe { System.dealloc(p, layout) };
        add(-(layout.size() as isize));
    }
    unsafe fn realloc(&self, p: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let q = unsafe { System.realloc(p, layout, new_size) };
        if !q.is_null() {
            add(new_size as isize - layout.size() as isize);
        }
        q
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

fn live() -> isize {
    LIVE.with(|l| l.get())
}

fn allocations() -> u64 {
    ALLOCATIONS.with(|a| a.get())
}

fn long() -> bool {
    std::env::var("VB_LONG_TESTS").is_ok_and(|v| v == "1")
}

/// Runs `f` and asserts that it leaves the live bytes as they were.
fn no_leak<R>(what: &str, f: impl FnOnce() -> R) -> R {
    // The reference's table is read from the XML once, on first use: not a leak of `f`.
    std::sync::LazyLock::force(&REALS);
    let before = live();
    let r = f();
    let after = live();
    assert_eq!(after, before, "{what}: {} bytes leaked", after - before);
    r
}

#[test]
fn instantiate_free_cycles_leak_nothing() {
    let n = 100_000;
    let guid = CString::new(GUID).unwrap();
    let sink = Box::new(Sink::default());
    let cb = callbacks(
        capturing_logger(),
        &*sink as *const Sink as *mut std::ffi::c_void,
    );
    let quiet = callbacks(None, std::ptr::null_mut());
    // Warm up (lazy statics of std), then count.
    unsafe {
        fmu::fmi2FreeInstance(fmu::fmi2Instantiate(
            c"w".as_ptr(),
            1,
            guid.as_ptr(),
            std::ptr::null(),
            &*cb,
            0,
            1,
        ))
    };
    *sink.recs.borrow_mut() = Vec::new();
    let a0 = allocations();
    let t0 = Instant::now();
    let mut refused = 0;
    no_leak("instantiate/free cycles", || {
        for k in 0..n {
            let cbp = if k % 2 == 0 { &*cb } else { &*quiet };
            // Every 10th cycle a refused instantiation (wrong type or GUID): NULL, nothing kept.
            // (fmuType 0, Model Exchange, is accepted: it is freed like the others.)
            let (ty, g) = match k % 10 {
                3 => (2, guid.as_ptr()),
                5 => (0, guid.as_ptr()),
                7 => (1, c"{wrong}".as_ptr()),
                _ => (1, guid.as_ptr()),
            };
            let c = unsafe {
                fmu::fmi2Instantiate(
                    c"cycle".as_ptr(),
                    ty,
                    g,
                    std::ptr::null(),
                    cbp,
                    0,
                    (k % 4 == 0) as i32,
                )
            };
            if c.is_null() {
                refused += 1;
            }
            unsafe { fmu::fmi2FreeInstance(c) };
            sink.recs.borrow_mut().clear();
        }
        *sink.recs.borrow_mut() = Vec::new();
    });
    // The refused ones were refused, and only they: every 10th cycle twice (k % 10 = 3, 7).
    let expected = (0..n).filter(|k| matches!(k % 10, 3 | 7)).count();
    assert_eq!(refused, expected, "refused instantiations");
    println!(
        "{n} instantiate/free cycles ({refused} refused instantiations) in {:.2?}, {} allocations, \
         0 bytes leaked",
        t0.elapsed(),
        allocations() - a0
    );
}

/// The calls an importer can get wrong, each refused in (nearly) every state.
type ErrorCall = (&'static str, Box<dyn Fn(fmi2Component) -> fmi2Status>);

fn error_calls() -> Vec<ErrorCall> {
    let bogus = 0x1000 as fmi2FMUstate;
    vec![
        (
            "SetReal unknown vr",
            Box::new(|c| unsafe { fmu::fmi2SetReal(c, [999].as_ptr(), 1, [1.0].as_ptr()) }),
        ),
        (
            "SetReal NaN",
            Box::new(|c| unsafe { fmu::fmi2SetReal(c, [0].as_ptr(), 1, [f64::NAN].as_ptr()) }),
        ),
        (
            "SetReal negative mass",
            Box::new(|c| unsafe { fmu::fmi2SetReal(c, [vr::M].as_ptr(), 1, [-1.0].as_ptr()) }),
        ),
        (
            "SetReal output",
            Box::new(|c| unsafe { fmu::fmi2SetReal(c, [vr::V].as_ptr(), 1, [1.0].as_ptr()) }),
        ),
        (
            "SetReal NULL",
            Box::new(|c| unsafe { fmu::fmi2SetReal(c, std::ptr::null(), 3, std::ptr::null()) }),
        ),
        (
            "SetReal huge nvr",
            Box::new(|c| unsafe { fmu::fmi2SetReal(c, [0].as_ptr(), usize::MAX, [0.0].as_ptr()) }),
        ),
        (
            "GetReal unknown vr",
            Box::new(|c| unsafe {
                fmu::fmi2GetReal(c, [0, 999].as_ptr(), 2, [0.0; 2].as_mut_ptr())
            }),
        ),
        (
            "GetString",
            Box::new(|c| unsafe {
                fmu::fmi2GetString(c, [0].as_ptr(), 1, [std::ptr::null(); 1].as_mut_ptr())
            }),
        ),
        (
            "SetBoolean output",
            Box::new(|c| unsafe {
                fmu::fmi2SetBoolean(c, [vr::LIMIT_EXCEEDED].as_ptr(), 1, [1].as_ptr())
            }),
        ),
        (
            "DoStep h < 0",
            Box::new(|c| unsafe { fmu::fmi2DoStep(c, 0.0, -1.0, 0) }),
        ),
        (
            "DoStep wrong t",
            Box::new(|c| unsafe { fmu::fmi2DoStep(c, 123.0, 1.0, 0) }),
        ),
        (
            "ExitInit",
            Box::new(|c| unsafe { fmu::fmi2ExitInitializationMode(c) }),
        ),
        (
            "Setup NaN",
            Box::new(|c| unsafe { fmu::fmi2SetupExperiment(c, 0, 0.0, f64::NAN, 0, 0.0) }),
        ),
        (
            "SetDebugLogging unknown",
            Box::new(|c| unsafe {
                fmu::fmi2SetDebugLogging(c, 1, 1, [c"nope%s".as_ptr()].as_ptr())
            }),
        ),
        (
            "SetFMUstate bogus",
            Box::new(move |c| unsafe { fmu::fmi2SetFMUstate(c, bogus) }),
        ),
        (
            "FreeFMUstate bogus",
            Box::new(move |c| unsafe { fmu::fmi2FreeFMUstate(c, &mut { bogus }) }),
        ),
        (
            "GetFMUstate bogus",
            Box::new(move |c| unsafe { fmu::fmi2GetFMUstate(c, &mut { bogus }) }),
        ),
        (
            "DeSerialize garbage",
            Box::new(|c| unsafe {
                let mut s = std::ptr::null_mut();
                fmu::fmi2DeSerializeFMUstate(c, [1 as c_char; 40].as_ptr(), 40, &mut s)
            }),
        ),
        (
            "DeSerialize forged",
            Box::new(|c| unsafe {
                let b = forge(8, &RefState::fresh(), false);
                let mut s = std::ptr::null_mut();
                fmu::fmi2DeSerializeFMUstate(c, b.as_ptr() as *const c_char, b.len(), &mut s)
            }),
        ),
        (
            "Serialize too small",
            Box::new(|c| unsafe {
                let mut s = std::ptr::null_mut();
                let _ = fmu::fmi2GetFMUstate(c, &mut s);
                let mut buf = [0 as c_char; 8];
                fmu::fmi2SerializeFMUstate(c, s, buf.as_mut_ptr(), 8)
            }),
        ),
        (
            "GetRealStatus bad kind",
            Box::new(|c| unsafe { fmu::fmi2GetRealStatus(c, 99, &mut 0.0) }),
        ),
        (
            "DirectionalDerivative of an input",
            Box::new(|c| unsafe {
                fmu::fmi2GetDirectionalDerivative(
                    c,
                    [0].as_ptr(),
                    1,
                    [0].as_ptr(),
                    1,
                    [1.0].as_ptr(),
                    [0.0].as_mut_ptr(),
                )
            }),
        ),
        (
            "CancelStep",
            Box::new(|c| unsafe { fmu::fmi2CancelStep(c) }),
        ),
        (
            "SetRealInputDerivatives",
            Box::new(|c| unsafe {
                fmu::fmi2SetRealInputDerivatives(c, [0].as_ptr(), 1, [1].as_ptr(), [0.0].as_ptr())
            }),
        ),
        ("Terminate", Box::new(|c| unsafe { fmu::fmi2Terminate(c) })),
    ]
}

/// Brings a fresh instance into state `s` (0 instantiated, 1 init, 2 step complete,
/// 3 terminated): every state the FMU enters (it never enters step failed, canceled or error,
/// and refuses FMU states that claim them).
fn into_state(c: fmi2Component, s: usize) {
    unsafe {
        if (1..=3).contains(&s) {
            assert_eq!(fmu::fmi2EnterInitializationMode(c), fmi2OK);
        }
        if (2..=3).contains(&s) {
            assert_eq!(fmu::fmi2ExitInitializationMode(c), fmi2OK);
            assert_eq!(fmu::fmi2DoStep(c, 0.0, 0.5, 0), fmi2OK);
        }
        if s == 3 {
            assert_eq!(fmu::fmi2Terminate(c), fmi2OK);
        }
    }
}

#[test]
fn free_in_every_state_after_every_error_leaks_nothing() {
    let errors = error_calls();
    let mut cases = 0;
    let mut refused = 0;
    // Warm-up: one full scenario, uncounted.
    let f = Fmu::new("warm", true);
    into_state(f.c, 2);
    f.free();
    let t0 = Instant::now();
    for state in 0..4 {
        for (name, call) in &errors {
            for outstanding in 0..3 {
                no_leak(
                    &format!("state {state}, {name}, {outstanding} FMU states"),
                    || {
                        let f = Fmu::new("leak", state % 2 == 0);
                        into_state(f.c, state);
                        unsafe {
                            // FMU states the importer never frees: one taken, one deserialized.
                            for k in 0..outstanding {
                                let mut s = std::ptr::null_mut();
                                assert_eq!(fmu::fmi2GetFMUstate(f.c, &mut s), fmi2OK);
                                if k == 1 {
                                    let mut buf = vec![0u8; serialized_len()];
                                    assert_eq!(
                                        fmu::fmi2SerializeFMUstate(
                                            f.c,
                                            s,
                                            buf.as_mut_ptr() as *mut c_char,
                                            buf.len()
                                        ),
                                        fmi2OK
                                    );
                                    let mut t = std::ptr::null_mut();
                                    assert_eq!(
                                        fmu::fmi2DeSerializeFMUstate(
                                            f.c,
                                            buf.as_ptr() as *const c_char,
                                            buf.len(),
                                            &mut t
                                        ),
                                        fmi2OK
                                    );
                                }
                            }
                        }
                        if call(f.c) != fmi2OK {
                            refused += 1;
                        }
                        f.free();
                    },
                );
                cases += 1;
            }
        }
    }
    println!(
        "free after an error: {cases} instances (4 states x {} error kinds x 0-2 FMU states \
         outstanding), {refused} calls refused, in {:.2?}: 0 bytes leaked",
        errors.len(),
        t0.elapsed()
    );
    assert!(refused > cases * 3 / 4);
}

#[test]
fn random_sequences_leak_nothing() {
    let cases = if long() { 3_000 } else { 300 };
    let mut runner = TestRunner::new_with_rng(
        Config {
            cases,
            failure_persistence: None,
            ..Config::default()
        },
        TestRng::from_seed(RngAlgorithm::ChaCha, &[7; 32]),
    );
    // Warm-up: the fresh-instance reference run and lazily initialized statics.
    let _ = standard_run_reference();
    let _ = run_sequence(true, &[Op::Probe]);
    let total = std::cell::RefCell::new(Stats::default());
    let t0 = Instant::now();
    let result = runner.run(&any_sequence(100), |(logging_on, ops)| {
        let s = no_leak("random sequence", || run_sequence(logging_on, &ops));
        total.borrow_mut().add(&s);
        Ok(())
    });
    if let Err(e) = result {
        panic!("{e}");
    }
    let s = total.into_inner();
    println!(
        "random sequences under the counting allocator: {} sequences, {} FMI calls, {} instances, \
         in {:.2?}: 0 bytes leaked",
        s.sequences,
        s.calls,
        s.instances,
        t0.elapsed()
    );
}

/// The counter itself: an instance that is never freed shows up.
#[test]
fn the_counter_sees_a_leaked_instance() {
    let before = live();
    let guid = CString::new(GUID).unwrap();
    let quiet = callbacks(None, std::ptr::null_mut());
    let mark = live();
    let c = unsafe {
        fmu::fmi2Instantiate(
            c"leaked".as_ptr(),
            1,
            guid.as_ptr(),
            std::ptr::null(),
            &*quiet,
            0,
            0,
        )
    };
    assert!(!c.is_null());
    let leaked = live() - mark;
    assert!(leaked > 0, "an unfreed instance is not counted");
    unsafe { fmu::fmi2FreeInstance(c) };
    assert_eq!(live(), mark);
    drop((guid, quiet));
    assert_eq!(live(), before);
    println!("one instance holds {leaked} bytes");
}
