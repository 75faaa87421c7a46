//! 64 instances on 8 threads, each a full WLTC class 2 closed loop through the packaged FMU
//! (our loader, the verify driver), bit-identical to the same runs one after another on one
//! thread. Each instance has its own mass, so a mix-up between instances would show.
mod common;

use drive_cycles::Cycle;
use fmi2_loader::Fmu;
use std::sync::atomic::{AtomicUsize, Ordering};
use vehicle_verify::{self as verify, fmu_plant};

const INSTANCES: usize = 64;
const THREADS: usize = 8;

/// FNV-1a over the bits of every recorded value of the run: time, speed, position, acceleration
/// and the forces the driver applied, at every communication point.
fn run_digest(fmu: &Fmu, cycle: &Cycle, k: usize, step: f64) -> (u64, usize) {
    let mass = format!("{}", 1400.0 + 4.0 * k as f64);
    let resolved = fmu_plant::resolve(fmu, &[("m".to_string(), mass)]).unwrap();
    let (cl, trace) = verify::closed_loop(fmu, &resolved, cycle, step).unwrap();
    assert!(
        cl.epa.violations.is_empty(),
        "instance {k} left the EPA band"
    );
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |x: f64| {
        for b in x.to_bits().to_le_bytes() {
            h ^= b as u64;
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    for (i, t) in trace.t.iter().enumerate() {
        let o = &trace.out[i];
        let c = &trace.cmd[i];
        for x in [
            *t,
            o.v,
            o.x,
            o.a,
            o.f_traction_applied,
            o.f_brake_applied,
            c.f_traction,
            c.f_brake,
        ] {
            eat(x);
        }
    }
    (h, cl.steps)
}

#[test]
fn sixty_four_wltc_closed_loops_on_eight_threads_match_one_thread() {
    let fmu = Fmu::open(common::fmu()).unwrap();
    let cycle = Cycle::builtin("wltc_class2").unwrap();
    // The default communication step of `verify`; 0.1 s unless the long tests are asked for.
    let step = if std::env::var_os("VB_LONG_TESTS").is_some() {
        verify::DEFAULT_STEP_S
    } else {
        0.1
    };
    let t0 = std::time::Instant::now();
    let serial: Vec<(u64, usize)> = (0..INSTANCES)
        .map(|k| run_digest(&fmu, &cycle, k, step))
        .collect();
    let t_serial = t0.elapsed();
    let next = AtomicUsize::new(0);
    let t0 = std::time::Instant::now();
    let mut parallel = vec![(0, 0); INSTANCES];
    std::thread::scope(|s| {
        let handles: Vec<_> = (0..THREADS)
            .map(|_| {
                s.spawn(|| {
                    let mut mine = vec![];
                    loop {
                        let k = next.fetch_add(1, Ordering::Relaxed);
                        if k >= INSTANCES {
                            break mine;
                        }
                        mine.push((k, run_digest(&fmu, &cycle, k, step)));
                    }
                })
            })
            .collect();
        for h in handles {
            for (k, d) in h.join().unwrap() {
                parallel[k] = d;
            }
        }
    });
    let t_parallel = t0.elapsed();
    let steps: usize = serial.iter().map(|d| d.1).sum();
    println!(
        "{INSTANCES} WLTC class 2 closed loops at {step} s ({steps} steps): one thread {t_serial:.2?}, \
         {THREADS} threads {t_parallel:.2?}"
    );
    assert_eq!(
        parallel, serial,
        "a threaded run differs from its single-threaded twin"
    );
    // Different masses give different runs: the digests are not all the same.
    assert!(serial.windows(2).all(|w| w[0].0 != w[1].0));
}
