//! The closed loop through the FMU does not allocate per step. A counting global allocator (this
//! test binary's only test, counting on its own thread) sees no allocation while the loop runs
//! once its trace has room.
mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use drive_cycles::Cycle;
use fmi2_loader::Fmu;
use vehicle_verify::driver::{self, Driver, DriverConfig, ModelPlant, Trace};
use vehicle_verify::fmu_plant::{self, FmuPlant};

struct Counting;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

fn note() {
    // `try_with`: the thread-locals may be gone while a thread shuts down.
    let _ = COUNTING.try_with(|on| {
        if on.get() {
            let _ = COUNT.try_with(|c| c.set(c.get() + 1));
        }
    });
}

// SAFETY: forwards to the system allocator; the bookkeeping touches only const thread-locals.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note();
        // SAFETY: the caller's contract is the system allocator's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: as above.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note();
        // SAFETY: as above.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// Allocations made by `f` on this thread.
fn allocations(f: impl FnOnce()) -> usize {
    COUNT.with(|c| c.set(0));
    COUNTING.with(|on| on.set(true));
    f();
    COUNTING.with(|on| on.set(false));
    COUNT.with(|c| c.get())
}

#[test]
fn the_closed_loop_does_not_allocate_per_step() {
    let cycle = Cycle::builtin("udds").unwrap();
    let fmu = Fmu::open(common::fmu()).unwrap();
    let resolved = fmu_plant::resolve(&fmu, &[]).unwrap();
    let p = resolved.params;
    let h = 0.01;
    let new_driver = || Driver::new(DriverConfig::for_mass(p.m), p, 0.0, resolved.limits);
    let mut trace = Trace::default();

    // Through the FMU: a first run sizes the trace; a second run, on a fresh instance, must not
    // allocate at all over its 136 900 steps.
    for round in 0..2 {
        let inst = fmu_plant::instantiate(&fmu, "alloc", &[], 0.0, cycle.end_s()).unwrap();
        let mut plant = FmuPlant::new(inst).unwrap();
        let mut d = new_driver();
        let n = allocations(|| driver::run(&mut plant, &mut d, &cycle, h, &mut trace).unwrap());
        if round == 1 {
            assert_eq!(
                n,
                0,
                "allocations in a closed loop of {} steps",
                trace.len() - 1
            );
        }
        plant.instance().terminate().unwrap();
    }
    assert_eq!(trace.len(), 136_901);

    // On the physics directly.
    let mut plant = ModelPlant::new(p, 0.0);
    let mut d = new_driver();
    let n = allocations(|| driver::run(&mut plant, &mut d, &cycle, h, &mut trace).unwrap());
    assert_eq!(n, 0);
}
