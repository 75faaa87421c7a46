//! Numerical extremes through the C API: steps from 1e-12 s to 1e6 s, forces up to 1e9 N,
//! slopes of +-pi/2, speeds near 0, and a run of 10^6 steps (10^7 with `VB_LONG_TESTS=1`).
//!
//! Every step: the FMU's v and x are bit-identical to `model::advance` over the same steps, no
//! output is NaN or infinite, and braking never reverses the car. Every run: the energy balance
//! `traction work - dissipation = delta(kinetic + potential)` holds to 1e-9 relative, with the
//! work and losses from `model::advance_with_energy` over the same steps.

#[path = "common/robust.rs"]
mod robust;

use fmi2_sys::*;
use robust::*;
use std::f64::consts::FRAC_PI_2;
use std::time::Instant;
use vehicle_body::fmi2_exports as fmu;
use vehicle_body::vr;
use vehicle_physics::{self as model, Energy, Inputs, Params, State};

fn long() -> bool {
    std::env::var("VB_LONG_TESTS").is_ok_and(|v| v == "1")
}

/// Neumaier-compensated sum: 10^7 energy terms without losing the balance to rounding.
#[derive(Clone, Copy, Default)]
struct Sum {
    s: f64,
    c: f64,
}

impl Sum {
    fn add(&mut self, x: f64) {
        let t = self.s + x;
        if self.s.abs() >= x.abs() {
            self.c += (self.s - t) + x;
        } else {
            self.c += (x - t) + self.s;
        }
        self.s = t;
    }
    fn get(&self) -> f64 {
        self.s + self.c
    }
}

/// The energy flows of a run, summed step by step.
#[derive(Default)]
struct Ledger {
    traction: Sum,
    brake: Sum,
    roll: Sum,
    aero: Sum,
    potential: Sum,
}

impl Ledger {
    fn add(&mut self, e: &Energy) {
        self.traction.add(e.traction);
        self.brake.add(e.brake);
        self.roll.add(e.roll);
        self.aero.add(e.aero);
        self.potential.add(e.potential);
    }

    /// `|(traction - dissipation) - (dKE + dPE)|` relative to the largest flow.
    fn imbalance(&self, m: f64, v0: f64, v1: f64) -> f64 {
        let (t, b, r, a, p) = (
            self.traction.get(),
            self.brake.get(),
            self.roll.get(),
            self.aero.get(),
            self.potential.get(),
        );
        let (ke0, ke1) = (0.5 * m * v0 * v0, 0.5 * m * v1 * v1);
        let lhs = t - (b + r + a);
        let rhs = (ke1 - ke0) + p;
        let scale = t.abs().max(b).max(r).max(a).max(p.abs()).max(ke0).max(ke1);
        if scale == 0.0 {
            0.0
        } else {
            (lhs - rhs).abs() / scale
        }
    }
}

/// An initialized instance with the given parameters and start speed.
fn start(p: &Params, v0: f64) -> Fmu {
    let f = Fmu::new("numeric", false);
    unsafe {
        assert_eq!(fmu::fmi2SetupExperiment(f.c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
        assert_eq!(fmu::fmi2EnterInitializationMode(f.c), fmi2OK);
        let vr = [3, 4, 5, 6, 7, 8, vr::V0];
        let val = [p.m, p.g, p.cr, p.rho_a, p.a_f, p.c_d, v0];
        assert_eq!(fmu::fmi2SetReal(f.c, vr.as_ptr(), 7, val.as_ptr()), fmi2OK);
        assert_eq!(fmu::fmi2ExitInitializationMode(f.c), fmi2OK);
    }
    f
}

fn set_inputs(f: &Fmu, u: &Inputs) {
    let vr = [vr::F_TRACTION, vr::F_BRAKE, vr::THETA];
    let val = [u.f_traction, u.f_brake, u.theta];
    let got = unsafe { fmu::fmi2SetReal(f.c, vr.as_ptr(), 3, val.as_ptr()) };
    assert_eq!(got, fmi2OK, "inputs {u:?} refused: {:?}", f.take_logs());
}

fn all_outputs(f: &Fmu) -> [f64; N_REAL] {
    let vr: Vec<u32> = (0..N_REAL as u32).collect();
    let mut out = [0.0; N_REAL];
    let got = unsafe { fmu::fmi2GetReal(f.c, vr.as_ptr(), N_REAL, out.as_mut_ptr()) };
    assert_eq!(got, fmi2OK);
    out
}

/// Would a step from speed `v` with inputs `u` be allowed to change the sign of the speed?
/// Only when the net driving force beats brake and rolling resistance in the new direction
/// (rolling back on a hill, driving out of a roll-back): never because of the brake.
fn may_reverse(p: &Params, u: &Inputs, v: f64) -> bool {
    let d = u.f_traction - p.m * p.g * u.theta.sin();
    let r = u.f_brake + p.cr * p.m * p.g * u.theta.cos().max(0.0);
    (v > 0.0 && -d > r) || (v < 0.0 && d > r)
}

/// Sets `u` unless it is `last`, the inputs set before (as a master sets only what changed).
fn set_changed_inputs(f: &Fmu, last: &mut Option<Inputs>, u: Inputs) {
    if *last != Some(u) {
        set_inputs(f, &u);
        *last = Some(u);
    }
}

/// What one scenario checked.
#[derive(Debug, Default)]
struct Report {
    steps: u64,
    max_imbalance: f64,
}

/// Steps the FMU and the reference together through `steps` steps of `h` (inputs from
/// `inputs(k)`), checking every step; returns the figures.
fn run(p: &Params, v0: f64, h: f64, steps: u64, inputs: impl Fn(u64) -> Inputs) -> Report {
    let f = start(p, v0);
    let mut s = State { x: 0.0, v: v0 };
    let mut ledger = Ledger::default();
    let mut t = 0.0;
    let mut last = None;
    for k in 0..steps {
        let u = inputs(k);
        set_changed_inputs(&f, &mut last, u);
        let got = unsafe { fmu::fmi2DoStep(f.c, t, h, fmi2True) };
        assert_eq!(
            got,
            fmi2OK,
            "step {k} of {h} s refused: {:?}",
            f.take_logs()
        );
        t += h;
        let before = s;
        s = model::advance(p, &u, s, h);
        let (s2, e) = model::advance_with_energy(p, &u, before, h);
        assert_eq!(
            (s2.v.to_bits(), s2.x.to_bits()),
            (s.v.to_bits(), s.x.to_bits()),
            "advance and advance_with_energy differ"
        );
        ledger.add(&e);
        let out = all_outputs(&f);
        let ctx = || format!("step {k}, h = {h:e}, {u:?}, {p:?}, from {before:?}");
        for (name, vr, want) in [("v", vr::V, s.v), ("x", vr::X, s.x)] {
            let got = out[vr as usize];
            assert_eq!(
                got.to_bits(),
                want.to_bits(),
                "{name}: {got} vs {want} at {}",
                ctx()
            );
        }
        for (vr, x) in out.iter().enumerate() {
            assert!(x.is_finite(), "{} = {x} at {}", REALS[vr].name, ctx());
        }
        if before.v != 0.0 && s.v != 0.0 && before.v.signum() != s.v.signum() {
            assert!(
                may_reverse(p, &u, before.v),
                "speed reversed: {} -> {} at {}",
                before.v,
                s.v,
                ctx()
            );
        }
        if u.f_brake > 0.0 && !may_reverse(p, &u, before.v) {
            assert!(
                s.v * before.v >= 0.0,
                "braking reversed the car at {}",
                ctx()
            );
        }
    }
    let imbalance = ledger.imbalance(p.m, v0, s.v);
    assert!(
        imbalance <= 1e-9,
        "energy balance off by {imbalance:e} (h = {h:e}, {steps} steps, {p:?})"
    );
    f.free();
    Report {
        steps,
        max_imbalance: imbalance,
    }
}

const STEP_SIZES: [f64; 13] = [
    1e-12, 1e-9, 1e-6, 1e-3, 0.01, 0.1, 1.0, 10.0, 100.0, 1e3, 1e4, 1e5, 1e6,
];

#[test]
fn step_sizes_from_1e_minus_12_to_1e6_seconds() {
    let p = Params::default();
    let mut worst: f64 = 0.0;
    let mut steps = 0;
    for h in STEP_SIZES {
        // Accelerate from rest; brake to a stop from 30 m/s; roll back down a hill; drive up it.
        let scenarios: [(f64, Inputs); 4] = [
            (0.0, Inputs::still_air(2000.0, 0.0, 0.0)),
            (30.0, Inputs::still_air(0.0, 5000.0, 0.0)),
            (5.0, Inputs::still_air(0.0, 0.0, 0.1)),
            (-3.0, Inputs::still_air(2500.0, 0.0, 0.05)),
        ];
        for (v0, u) in scenarios {
            let r = run(&p, v0, h, 200, |_| u);
            worst = worst.max(r.max_imbalance);
            steps += r.steps;
        }
    }
    println!("step sizes 1e-12..1e6 s: {steps} steps, worst energy imbalance {worst:e}");
}

#[test]
fn any_step_size_gives_the_same_motion() {
    // 100 s in steps of 0.001 s and in one step: the closed form does not depend on h.
    let p = Params::default();
    let u = Inputs::still_air(1800.0, 0.0, 0.03);
    let fine = run(&p, 2.0, 1e-3, 100_000, |_| u);
    assert_eq!(fine.steps, 100_000);
    let a = (0..100_000).fold(State { x: 0.0, v: 2.0 }, |s, _| {
        model::advance(&p, &u, s, 1e-3)
    });
    let b = model::advance(&p, &u, State { x: 0.0, v: 2.0 }, 100.0);
    assert!((a.v - b.v).abs() <= 1e-9 * b.v.abs(), "{a:?} vs {b:?}");
    assert!((a.x - b.x).abs() <= 1e-9 * b.x.abs(), "{a:?} vs {b:?}");
}

#[test]
fn forces_up_to_1e9_newton_slopes_of_half_pi_speeds_near_zero() {
    let p = Params::default();
    let forces = [0.0, 1.0, 1e3, 1e6, 1e9];
    let thetas = [
        0.0,
        FRAC_PI_2,
        -FRAC_PI_2,
        FRAC_PI_2 * (1.0 - f64::EPSILON),
        -FRAC_PI_2 * (1.0 - f64::EPSILON),
        0.3,
        -0.3,
    ];
    let speeds = [
        0.0,
        5e-324,
        -5e-324,
        f64::MIN_POSITIVE,
        1e-300,
        -1e-12,
        30.0,
        -50.0,
    ];
    let hs = [1e-12, 1e-3, 1.0, 1e3, 1e6];
    let mut runs = 0;
    let mut steps = 0;
    let mut worst: f64 = 0.0;
    for &ft in &forces {
        for &fb in &forces {
            for &theta in &thetas {
                for &v0 in &speeds {
                    for &h in &hs {
                        let u = Inputs::still_air(ft, fb, theta);
                        let r = run(&p, v0, h, 4, |_| u);
                        worst = worst.max(r.max_imbalance);
                        runs += 1;
                        steps += r.steps;
                    }
                }
            }
        }
    }
    println!(
        "extremes: {runs} runs, {steps} steps (forces 0..1e9 N, slopes to +-pi/2, speeds from \
         5e-324 m/s, steps 1e-12..1e6 s), worst energy imbalance {worst:e}"
    );
}

/// Inputs beyond any car (F up to f64::MAX N) or steps up to f64::MAX s overflow the
/// arithmetic (the model gives v = inf for F >= 1e308 N, then NaN). The FMU refuses such a step
/// with fmi2Error and changes nothing; no output is ever NaN or infinite after a step, and the
/// instance goes on with sane inputs.
#[test]
fn overflowing_inputs_are_refused_never_nan() {
    let p = Params::default();
    let mut refused = 0;
    for (ft, h) in [
        (f64::MAX, 1.0),
        (1e308, 1e-3),
        (1e300, 1e-3),
        (2000.0, f64::MAX),
        (f64::MAX, f64::MAX),
        (1e9, 1e300),
    ] {
        let f = start(&p, 10.0);
        let before = all_outputs(&f);
        set_inputs(&f, &Inputs::still_air(ft, 0.0, 0.0));
        let mut t = 0.0;
        for _ in 0..3 {
            let got = unsafe { fmu::fmi2DoStep(f.c, t, h, fmi2True) };
            let out = all_outputs(&f);
            for (vr, x) in out.iter().enumerate() {
                // P_traction = F v may be infinite from the input alone (F = f64::MAX): the
                // rounded product. Never NaN; the state always finite; all finite after a step.
                assert!(
                    !x.is_nan(),
                    "{} is NaN after F = {ft:e}, h = {h:e}",
                    REALS[vr].name
                );
                assert!(
                    x.is_finite()
                        || (got != fmi2OK && vr != vr::V as usize && vr != vr::X as usize),
                    "{} = {x} after F = {ft:e}, h = {h:e}",
                    REALS[vr].name
                );
            }
            if got != fmi2OK {
                assert_eq!(got, fmi2Error);
                assert_eq!(
                    (out[vr::V as usize], out[vr::X as usize]),
                    (before[vr::V as usize], before[vr::X as usize]),
                    "a refused step moved"
                );
                refused += 1;
                break;
            }
            t += h;
        }
        set_inputs(&f, &Inputs::still_air(1000.0, 0.0, 0.0));
        let got = unsafe { fmu::fmi2DoStep(f.c, t, 1.0, fmi2True) };
        assert_eq!(
            got,
            fmi2OK,
            "the instance does not go on: {:?}",
            f.take_logs()
        );
        f.free();
    }
    assert!(refused >= 4);
}

/// 10^6 steps (10^7 with VB_LONG_TESTS=1) of a drive: accelerate, coast uphill, brake to a stop,
/// creep downhill, each for 2.5 s at 1 ms; timed, and checked against the reference.
#[test]
fn million_steps_in_one_run() {
    let n: u64 = if long() { 10_000_000 } else { 1_000_000 };
    let p = Params::default();
    let h = 1e-3;
    let drive = |k: u64| match (k / 2500) % 4 {
        0 => Inputs::still_air(2500.0, 0.0, 0.0),
        1 => Inputs::still_air(0.0, 0.0, 0.02),
        2 => Inputs::still_air(0.0, 4000.0, 0.0),
        _ => Inputs::still_air(300.0, 0.0, -0.05),
    };
    let every = 1000;
    // The FMU alone, timed: DoStep every step, the inputs when they change, v and x read back.
    let f = start(&p, 0.0);
    let mut got = Vec::with_capacity((n / every) as usize + 1);
    let mut t = 0.0;
    let mut last = None;
    let mut nonfinite = 0u64;
    let vr = [vr::V, vr::X];
    let mut out = [0.0; 2];
    let t0 = Instant::now();
    for k in 0..n {
        set_changed_inputs(&f, &mut last, drive(k));
        let s = unsafe { fmu::fmi2DoStep(f.c, t, h, fmi2True) };
        let g = unsafe { fmu::fmi2GetReal(f.c, vr.as_ptr(), 2, out.as_mut_ptr()) };
        if s != fmi2OK || g != fmi2OK {
            panic!("step {k} refused: {:?}", f.take_logs());
        }
        nonfinite += (!out[0].is_finite() || !out[1].is_finite()) as u64;
        t += h;
        if (k + 1) % every == 0 {
            got.push((out[0].to_bits(), out[1].to_bits()));
        }
    }
    let fmu_time = t0.elapsed();
    f.free();
    assert_eq!(nonfinite, 0);
    // The reference over the same steps: states bit for bit, energies summed.
    let t1 = Instant::now();
    let mut s = State { x: 0.0, v: 0.0 };
    let mut ledger = Ledger::default();
    let mut stops = 0u64;
    for k in 0..n {
        let u = drive(k);
        let before = s;
        s = model::advance(&p, &u, s, h);
        let (s2, e) = model::advance_with_energy(&p, &u, before, h);
        assert_eq!(
            (s2.v.to_bits(), s2.x.to_bits()),
            (s.v.to_bits(), s.x.to_bits())
        );
        ledger.add(&e);
        stops += (before.v != 0.0 && s.v == 0.0) as u64;
        if u.f_brake > 0.0 {
            assert!(
                s.v * before.v >= 0.0,
                "braking reversed the car at step {k}"
            );
        }
        if (k + 1) % every == 0 {
            let (v, x) = got[(k / every) as usize];
            assert_eq!(
                (v, x),
                (s.v.to_bits(), s.x.to_bits()),
                "step {k}: FMU ({}, {}) vs reference {s:?}",
                f64::from_bits(v),
                f64::from_bits(x)
            );
        }
    }
    let imbalance = ledger.imbalance(p.m, 0.0, s.v);
    println!(
        "{n} steps of 1 ms in one run: FMU {fmu_time:.2?} ({:.0} ns per DoStep + GetReal), \
         reference {:.2?}; {stops} stops; final v = {} m/s, x = {} m; energy imbalance {imbalance:e} \
         (traction work {:.6e} J)",
        fmu_time.as_nanos() as f64 / n as f64,
        t1.elapsed(),
        s.v,
        s.x,
        ledger.traction.get()
    );
    assert!(stops > 0);
    assert!(imbalance <= 1e-9, "energy balance off by {imbalance:e}");
}
