//! The VehicleBody benchmarks (`cargo bench`); results and how to read them in BENCHMARKS.md.
//!
//! Groups (filter with `cargo bench -- <group>`):
//! - `physics`: the exact step (`model::advance`) alone, the floor of everything else;
//! - `cosim`: one co-simulation step through the C ABI of the packaged FMU (set 3 inputs,
//!   `fmi2DoStep`, get 3 outputs), via our loader and via the raw function pointers;
//! - `closed_loop`: UDDS followed by the project's driver (`verify::driver`) through the FMU at
//!   1, 10 and 100 ms communication steps, and on the physics directly; at 10 ms also all that
//!   `verify` times as `closed_loop.runtime_s` (the loop, its trace and metrics);
//! - `integrators`: explicit Euler and RK4 of the same ODE beside the exact step, with their
//!   errors printed before the timings;
//! - `demand`: the force-demand verification of the three cycles;
//! - `package`: zipping the FMU.
//!
//! Instruction counts (stable where wall-clock times are not): `benches/callgrind.sh`, which
//! runs this binary under callgrind with `VB_CALLGRIND=<workload>` and `VB_ITERS=<n>`.

mod support;

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::measurement::Measurement;
use criterion::{BatchSize, Criterion, Throughput};
use drive_cycles::Cycle;
use fmi2_sys::{fmi2Status, fmi2True};
use vehicle_physics::Limits;
use vehicle_physics::{self as model, Inputs, Params, State};
use vehicle_verify::rating::Keep;
use vehicle_verify::{CsvStep, demand, fmu_plant};

use support::LoaderPlant;
use support::integrators::{self, METHODS, STEPS};
use vehicle_verify::driver::Trace;

/// The per-step scenario of `physics` and `cosim`: 1000 N of traction from 20 m/s, 10 ms steps.
/// The car settles at its terminal speed (about 44 m/s): the common "driving" branch (tanh) of
/// the exact step, identical in both groups, so their ratio is the cost of the C API.
const STEADY_F: f64 = 1000.0;
const STEADY_V0: f64 = 20.0;
const H: f64 = 0.01;
const STEADY: Inputs = Inputs {
    f_traction: STEADY_F,
    f_brake: 0.0,
    theta: 0.0,
    v_wind: 0.0,
};
/// Where the scenario starts: at 20 m/s.
const STEADY_START: State = State {
    x: 0.0,
    v: STEADY_V0,
};

fn udds() -> Cycle {
    Cycle::builtin("udds").expect("built-in cycle")
}

/// The inputs and states a UDDS closed loop at 10 ms passes through, for the physics replay.
fn udds_trace() -> Vec<(Inputs, State)> {
    let mut trace = Trace::default();
    support::closed_loop_model(&udds(), H, &mut trace);
    support::replay(&trace)
}

/// Runs the demand verification of all three cycles: exact peaks and the limits' verdict.
fn verify_cycles(cycles: &[Cycle], p: &Params, limits: &Limits) -> usize {
    let mut pass = 0;
    for cycle in cycles {
        let s = demand::summarize(cycle, p, 0.0);
        pass += demand::check(limits, &s).pass as usize;
    }
    pass
}

fn physics<M: Measurement>(c: &mut Criterion<M>) {
    let p = Params::default();
    let mut g = c.benchmark_group("physics");
    g.warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    g.throughput(Throughput::Elements(1));
    g.bench_function("advance/steady_10ms", |b| {
        let mut s = STEADY_START;
        b.iter(|| {
            s = model::advance(black_box(&p), black_box(&STEADY), s, black_box(H));
            s
        })
    });
    g.bench_function("advance+forces/steady_10ms", |b| {
        // What the FMU's physics computes per step: the step and the output forces after it.
        let mut s = STEADY_START;
        b.iter(|| {
            s = model::advance(black_box(&p), black_box(&STEADY), s, black_box(H));
            model::forces(black_box(&p), black_box(&STEADY), s.v)
        })
    });
    g.bench_function("advance_with_energy/steady_10ms", |b| {
        // The step with its closed-form energy flows: what the FMU's E_* outputs cost.
        let mut s = STEADY_START;
        b.iter(|| {
            let (s1, e) =
                model::advance_with_energy(black_box(&p), black_box(&STEADY), s, black_box(H));
            s = s1;
            e
        })
    });
    let trace = udds_trace();
    g.throughput(Throughput::Elements(trace.len() as u64));
    g.bench_function("advance/udds_trace_10ms", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for (u, s) in &trace {
                acc += model::advance(&p, black_box(u), *s, black_box(H)).v;
            }
            acc
        })
    });
    g.bench_function("advance_with_energy/udds_trace_10ms", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for (u, s) in &trace {
                let (s1, e) = model::advance_with_energy(&p, black_box(u), *s, black_box(H));
                acc += s1.v + e.aero;
            }
            acc
        })
    });
    g.finish();
}

fn cosim<M: Measurement>(c: &mut Criterion<M>) {
    let mut g = c.benchmark_group("cosim");
    g.warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    g.throughput(Throughput::Elements(1));
    let mut plant = LoaderPlant::new();
    let u = [STEADY_F, 0.0, 0.0];
    g.bench_function("set3_dostep_get3/loader", |b| {
        plant.restart_at(STEADY_V0);
        let mut t = 0.0;
        b.iter(|| {
            let out = plant.step(t, H, black_box(u));
            t += H;
            out
        })
    });
    g.bench_function("set3_dostep_get3/raw_c_abi", |b| {
        // The same calls straight through the function pointers of the loaded library: what
        // the FMU costs any C master, without our importer's checks and lock.
        plant.restart_at(STEADY_V0);
        let (vr_in, vr_out) = (plant.vr_in, plant.vr_out);
        plant.inst.with_raw(|f, c| {
            let mut t = 0.0;
            b.iter(|| {
                let out = raw_step(f, c, &vr_in, &vr_out, t, black_box(u));
                t += H;
                out
            })
        })
    });
    g.finish();
}

/// One co-simulation step straight through the function pointers: set 3, `fmi2DoStep`, get 3
/// (the `raw_c_abi` benchmark and the `cosim_raw` callgrind workload).
#[inline(always)]
fn raw_step(
    f: &fmi2_loader::Fmi2Functions,
    c: fmi2_sys::fmi2Component,
    vr_in: &[u32; 3],
    vr_out: &[u32; 3],
    t: f64,
    u: [f64; 3],
) -> [f64; 3] {
    let mut out = [0.0; 3];
    // SAFETY: a live, initialized component; arrays of 3 as announced.
    let st = unsafe {
        [
            (f.fmi2SetReal)(c, vr_in.as_ptr(), 3, u.as_ptr()),
            (f.fmi2DoStep)(c, t, H, fmi2True),
            (f.fmi2GetReal)(c, vr_out.as_ptr(), 3, out.as_mut_ptr()),
        ]
    };
    assert!(st.iter().all(|s| *s == fmi2Status::fmi2OK));
    out
}

fn closed_loop<M: Measurement>(c: &mut Criterion<M>) {
    let cycle = udds();
    let fmu = fmi2_loader::Fmu::open(support::fmu()).expect("open the FMU");
    let mut trace = Trace::default();
    let mut g = c.benchmark_group("closed_loop");
    g.warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3))
        .sample_size(10);
    for (label, h) in [("1ms", 0.001), ("10ms", 0.01), ("100ms", 0.1)] {
        let x = support::closed_loop_fmu(&fmu, &cycle, h, &mut trace);
        let steps = trace.len() - 1;
        println!(
            "closed_loop udds {label}: {steps} steps, distance {x:.1} m, max |v - v_cycle| {:.1e} m/s",
            support::max_speed_error(&trace)
        );
        g.throughput(Throughput::Elements(steps as u64));
        g.bench_function(format!("udds/fmu/{label}"), |b| {
            b.iter(|| support::closed_loop_fmu(&fmu, &cycle, h, &mut trace))
        });
        if h == H {
            g.bench_function(format!("udds/in_process_physics/{label}"), |b| {
                b.iter(|| support::closed_loop_model(&cycle, h, &mut trace))
            });
            // What `verify` times as `closed_loop.runtime_s`: instantiation, the loop rated as
            // it runs (EPA, J2951, peaks, binding, the plot's envelopes) keeping the rows its
            // renderings read, and the energies.
            let resolved = fmu_plant::resolve(&fmu, &[]).expect("resolve");
            let keep = verify_keep(&cycle, &resolved, h);
            g.bench_function(format!("udds/verify/{label}"), |b| {
                b.iter(|| verify_closed_loop(&fmu, &resolved, &cycle, h, &keep))
            });
        }
    }
    g.finish();
}

/// The rows `verify` keeps of a closed loop at its default CSV step (computed before it times
/// the loop).
fn verify_keep(cycle: &Cycle, resolved: &fmu_plant::Resolved, h: f64) -> Keep {
    let d = demand::summarize(cycle, &resolved.params, resolved.theta);
    Keep::for_renderings(cycle, h, CsvStep::Samples, d.peak_traction_t_s)
}

/// The closed loop as `verify` runs and times it, keeping `keep`.
fn verify_closed_loop(
    fmu: &fmi2_loader::Fmu,
    resolved: &fmu_plant::Resolved,
    cycle: &Cycle,
    h: f64,
    keep: &Keep,
) -> vehicle_verify::ClosedLoop {
    vehicle_verify::closed_loop_keeping(fmu, resolved, cycle, h, keep.clone(), true)
        .expect("verify")
        .0
}

fn integrators<M: Measurement>(c: &mut Criterion<M>) {
    let p = Params::default();
    println!(
        "integrators: scenario 2000 N from rest for {0} s, then 4000 N brake for {0} s",
        integrators::PHASE_S
    );
    println!("integrators: errors against the exact solution with 1 ms steps, at the same points");
    println!(
        "integrators: {:<6} {:>5} {:>12} {:>12} {:>12} {:>12} {:>9} {:>10}",
        "method", "h s", "|dv| 20 s", "smooth |dv|", "max |dv|", "|dx| 40 s", "min v", "|v| 40 s"
    );
    for (name, step) in METHODS {
        for h in STEPS {
            let a = integrators::accuracy(step, &p, h);
            println!(
                "integrators: {name:<6} {h:>5} {:>12.3e} {:>12.3e} {:>12.3e} {:>12.3e} {:>9.4} {:>10.4}",
                a.v_err_accel, a.v_err_smooth, a.v_err_max, a.x_err_end, a.v_min, a.v_end
            );
        }
    }
    let mut g = c.benchmark_group("integrators");
    g.warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(1));
    for h in STEPS {
        let n = (2.0 * integrators::PHASE_S / h).round() as u64;
        g.throughput(Throughput::Elements(n));
        for (name, step) in METHODS {
            g.bench_function(format!("{name}/h={h}"), |b| {
                b.iter(|| integrators::run(step, black_box(&p), black_box(h)))
            });
        }
    }
    g.finish();
}

fn demand_group<M: Measurement>(c: &mut Criterion<M>) {
    let p = Params::default();
    let limits = Limits::default();
    let cycles = Cycle::builtins();
    let mut g = c.benchmark_group("demand");
    g.warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(2));
    g.bench_function("verify_3_cycles", |b| {
        b.iter(|| verify_cycles(black_box(&cycles), &p, &limits))
    });
    g.bench_function("parse_and_verify_3_cycles", |b| {
        b.iter(|| verify_cycles(&Cycle::builtins(), &p, &limits))
    });
    g.finish();
}

fn package_group<M: Measurement>(c: &mut Criterion<M>) {
    let lib = support::library();
    let out = support::out_dir().join("package-bench.fmu");
    let mut g = c.benchmark_group("package");
    g.warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(3))
        .sample_size(10);
    g.bench_function("write_fmu", |b| {
        b.iter_batched(
            || (),
            |()| {
                support::test_common::source()
                    .write_fmu(&out, &[(support::platform(), lib.clone())])
                    .unwrap()
            },
            BatchSize::PerIteration,
        )
    });
    g.finish();
}

/// Runs one workload `VB_ITERS` times: for callgrind (see `benches/callgrind.sh`), and for the
/// paired rounds of `benches/goals.sh`, which read the wall-clock time per iteration it prints
/// (the loop alone, after the set-up: packaging, loading, parsing).
fn callgrind(workload: &str) {
    let n: usize = std::env::var("VB_ITERS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1000);
    let p = Params::default();
    let mut sink = 0.0;
    // Restarted by each workload when its set-up is done.
    let mut started = Instant::now();
    match workload {
        "advance" => {
            let mut s = STEADY_START;
            started = Instant::now();
            for _ in 0..n {
                s = model::advance(black_box(&p), black_box(&STEADY), s, black_box(H));
            }
            sink += s.v;
        }
        "advance_with_energy" => {
            let mut s = STEADY_START;
            started = Instant::now();
            for _ in 0..n {
                let (s1, e) =
                    model::advance_with_energy(black_box(&p), black_box(&STEADY), s, black_box(H));
                s = s1;
                sink += e.aero;
            }
            sink += s.v;
        }
        "cosim" => {
            let mut plant = LoaderPlant::new();
            plant.restart_at(STEADY_V0);
            let mut t = 0.0;
            started = Instant::now();
            for _ in 0..n {
                sink += plant.step(t, H, black_box([STEADY_F, 0.0, 0.0]))[0];
                t += H;
            }
        }
        "cosim_raw" => {
            let mut plant = LoaderPlant::new();
            plant.restart_at(STEADY_V0);
            let (vr_in, vr_out) = (plant.vr_in, plant.vr_out);
            plant.inst.with_raw(|f, c| {
                let mut t = 0.0;
                started = Instant::now();
                for _ in 0..n {
                    sink += raw_step(f, c, &vr_in, &vr_out, t, black_box([STEADY_F, 0.0, 0.0]))[0];
                    t += H;
                }
            });
        }
        "closed_loop_10ms" => {
            let cycle = udds();
            let fmu = fmi2_loader::Fmu::open(support::fmu()).expect("open the FMU");
            let mut trace = Trace::default();
            started = Instant::now();
            for _ in 0..n {
                sink += support::closed_loop_fmu(&fmu, &cycle, H, &mut trace);
            }
        }
        "verify_10ms" => {
            let cycle = udds();
            let fmu = fmi2_loader::Fmu::open(support::fmu()).expect("open the FMU");
            let resolved = fmu_plant::resolve(&fmu, &[]).expect("resolve");
            let keep = verify_keep(&cycle, &resolved, H);
            started = Instant::now();
            for _ in 0..n {
                sink += verify_closed_loop(&fmu, &resolved, &cycle, H, &keep).distance_m;
            }
        }
        "demand" => {
            let cycles = Cycle::builtins();
            let limits = Limits::default();
            started = Instant::now();
            for _ in 0..n {
                sink += verify_cycles(black_box(&cycles), &p, &limits) as f64;
            }
        }
        other => panic!(
            "unknown workload {other:?}: advance, advance_with_energy, cosim, cosim_raw, closed_loop_10ms, verify_10ms, demand"
        ),
    }
    let ns = started.elapsed().as_secs_f64() * 1e9 / n as f64;
    println!("{workload} x {n}: {sink}; {ns:.1} ns per iteration");
}

fn main() {
    if let Ok(workload) = std::env::var("VB_CALLGRIND") {
        callgrind(&workload);
        return;
    }
    // CPU time of the bench thread by default (the machine is shared; see BENCHMARKS.md),
    // criterion's wall clock with VB_CLOCK=wall.
    #[cfg(target_os = "linux")]
    if std::env::var("VB_CLOCK").as_deref() != Ok("wall") {
        println!("clock: thread CPU time (VB_CLOCK=wall for wall-clock time)");
        run(Criterion::default().with_measurement(support::cpu_time::CpuTime));
        return;
    }
    println!("clock: wall");
    run(Criterion::default());
}

fn run<M: Measurement>(c: Criterion<M>) {
    let mut c = c.configure_from_args();
    physics(&mut c);
    cosim(&mut c);
    closed_loop(&mut c);
    integrators(&mut c);
    demand_group(&mut c);
    package_group(&mut c);
    c.final_summary();
}
