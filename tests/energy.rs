//! The energy outputs `E_traction`, `E_brake`, `E_aero`, `E_roll`, `E_slope` of the packaged FMU,
//! through our loader, against formulas written here and never taken from the physics crate:
//!
//! 1. the work-energy balance `1/2 m (v² - v0²) = E_traction - E_brake - E_aero - E_roll -
//!    E_slope` after every step of random drives (random inputs, slopes, stops, roll-backs,
//!    clipping, step sizes from 1e-4 s to 100 s), to 1e-9 relative;
//! 2. closed forms for constant forces: drag-free constant acceleration, `tanh` from rest and
//!    a braked coast-down to a stop with drag (the `∫ tanh³` and `∫ tan³` integrals);
//! 3. a numeric quadrature of the FMU's own force outputs times its speed at 1 ms steps, against
//!    the energies of the same drive taken in 1 s steps;
//! 4. the energies start at 0, fmi2Reset clears them, and FMU states (get/set, serialized) carry
//!    them.
mod common;

use common::Rng;
use fmi2_loader::{Fmu, Instance};

/// The five energy outputs, in this order everywhere below.
const E_NAMES: [&str; 5] = ["E_traction", "E_brake", "E_aero", "E_roll", "E_slope"];

/// Table 1 (the FMU's defaults), written out.
const M: f64 = 1524.0;
const G: f64 = 9.81;
const CR: f64 = 0.013;
const K: f64 = 0.5 * 1.202 * 0.31 * 2.26;

fn open() -> Fmu {
    Fmu::open(common::fmu()).expect("open the packaged FMU")
}

/// An initialized instance with the given start values.
fn init(fmu: &Fmu, sets: &[(&str, f64)]) -> Instance {
    common::initialized(fmu, "energy", sets)
}

fn energies(inst: &mut Instance) -> [f64; 5] {
    let mut e = [0.0; 5];
    for (x, name) in e.iter_mut().zip(E_NAMES) {
        *x = inst.get_real_by_name(name).unwrap();
    }
    e
}

/// Steps from 0 to `t_end` in steps of `h` (a divisor of `t_end`), the inputs held.
fn run_in_steps(inst: &mut Instance, t_end: f64, h: f64) {
    let n = (t_end / h).round() as usize;
    for i in 0..n {
        inst.do_step(i as f64 * h, h, true).unwrap();
    }
}

fn set_inputs(inst: &mut Instance, ft: f64, fb: f64, theta: f64) {
    inst.set_real_by_name("F_traction", ft).unwrap();
    inst.set_real_by_name("F_brake", fb).unwrap();
    inst.set_real_by_name("theta", theta).unwrap();
}

/// One step of a random drive from `t`: random traction, brake, slope (and, if `windy`, a head-
/// or tailwind) held over a random step of 1e-4 s to 100 s. The speed after it, and whether the
/// car came to a stop in it.
fn random_step(inst: &mut Instance, rng: &mut Rng, t: &mut f64, windy: bool) -> (f64, bool) {
    let ft = rng.or_zero(0.7, 5000.0);
    let fb = rng.or_zero(0.4, 9000.0);
    let theta = rng.or_zero(0.6, 0.2) * (2.0 * rng.uniform() - 1.0).signum();
    set_inputs(inst, ft, fb, theta);
    if windy {
        let wind = rng.or_zero(0.8, 30.0) * (2.0 * rng.uniform() - 1.0);
        inst.set_real_by_name("v_wind", wind).unwrap();
    }
    let h = 10f64.powf(rng.range(-4.0, 2.0));
    let before = inst.get_real_by_name("v").unwrap();
    inst.do_step(*t, h, true).unwrap();
    *t += h;
    let v = inst.get_real_by_name("v").unwrap();
    (v, before != 0.0 && v == 0.0)
}

/// `|got - expected| <= rel |expected| + floor`, with a message.
fn assert_close(what: &str, got: f64, expected: f64, rel: f64, floor: f64) {
    assert!(
        (got - expected).abs() <= rel * expected.abs() + floor,
        "{what}: got {got}, expected {expected} (diff {:e})",
        got - expected
    );
}

/// Every energy against its closed form `expected` (in [`E_NAMES`]' order) after a run in steps
/// of `h`, to 1e-9 relative (an expected 0 exactly).
fn assert_energies(e: &[f64; 5], expected: [f64; 5], h: f64) {
    for ((name, got), want) in E_NAMES.iter().zip(e).zip(expected) {
        assert_close(&format!("{name} at h = {h}"), *got, want, 1e-9, 0.0);
    }
}

/// Balance error relative to the energy flows: `|ΔKE - net| / Σ|E|`, less the rounding of
/// `1/2 m (v² - v0²)` itself (v is stored to 1/2 ulp).
fn balance_error(m: f64, v0: f64, v: f64, e: &[f64; 5]) -> f64 {
    let dke = 0.5 * m * (v - v0) * (v + v0);
    let net = e[0] - e[1] - e[2] - e[3] - e[4];
    let scale: f64 = e.iter().map(|x| x.abs()).sum();
    let vmax = v.abs().max(v0.abs());
    let floor = 2.0 * m * vmax * vmax * f64::EPSILON;
    let excess = ((net - dke).abs() - floor).max(0.0);
    if excess == 0.0 { 0.0 } else { excess / scale }
}

/// A random drive's start speed: at rest half the time, else uniform in `[-5, 40)` m/s.
fn random_v0(rng: &mut Rng) -> f64 {
    if rng.chance(0.5) {
        0.0
    } else {
        rng.range(-5.0, 40.0)
    }
}

/// 40 random drives of 150 [`random_step`]s each (`windy`: with wind), drawn from seed `seed`:
/// `start` draws a drive's instance, the mass of its kinetic energy and its `v0`; after every
/// step `terms` reads the five terms of the balance (asserting what else it must) and says them
/// for a failure's message; the balance must hold to 1e-9 relative. Returns the number of steps,
/// of stops, and the worst balance error.
fn random_drives(
    seed: u64,
    windy: bool,
    start: impl Fn(&mut Rng) -> (Instance, f64, f64),
    mut terms: impl FnMut(&mut Instance) -> ([f64; 5], String),
) -> (usize, usize, f64) {
    let mut rng = Rng::new(seed);
    let (mut steps, mut stops, mut worst) = (0, 0, 0.0_f64);
    for case in 0..40 {
        let (mut inst, m, v0) = start(&mut rng);
        let mut t = 0.0;
        for _ in 0..150 {
            let (v, stopped) = random_step(&mut inst, &mut rng, &mut t, windy);
            stops += stopped as usize;
            let (e, shown) = terms(&mut inst);
            let err = balance_error(m, v0, v, &e);
            assert!(
                err < 1e-9,
                "case {case}, t = {t}: {shown}, v0 {v0}, v {v}: {err:e}"
            );
            worst = worst.max(err);
            steps += 1;
        }
    }
    (steps, stops, worst)
}

#[test]
fn energy_balance_holds_after_every_step_at_any_step_size() {
    let fmu = open();
    let start = |rng: &mut Rng| {
        let m = rng.range(800.0, 3000.0);
        let v0 = random_v0(rng);
        let clip = rng.chance(0.3);
        let mut inst = init(
            &fmu,
            &[("m", m), ("v0", v0), ("x0", rng.range(-50.0, 50.0))],
        );
        inst.set_boolean_by_name("clip_to_limits", clip).unwrap();
        (inst, m, v0)
    };
    let terms = |inst: &mut Instance| {
        let e = energies(inst);
        assert!(
            e[1] >= 0.0 && e[2] >= 0.0 && e[3] >= 0.0,
            "losses >= 0: {e:?}"
        );
        (e, format!("{e:?}"))
    };
    let (steps, stops, worst) = random_drives(13, false, start, terms);
    assert!(stops > 100, "the drives must stop often: {stops}");
    println!("energy balance: {steps} steps, {stops} stops, worst {worst:.1e} relative");
}

/// Drag-free (`C_d = 0`) constant traction from rest on a slope: constant acceleration
/// `a = (F - m g sin θ - Cr m g cos θ) / m`, `x = a T²/2`, every work force times distance.
#[test]
fn constant_forces_without_drag_are_force_times_distance() {
    let fmu = open();
    let (f, theta, t_end) = (2200.0, 0.04_f64, 37.0_f64);
    for h in [0.001, 0.37, 37.0] {
        let mut inst = init(&fmu, &[("C_d", 0.0)]);
        set_inputs(&mut inst, f, 150.0, theta);
        run_in_steps(&mut inst, t_end, h);
        let a = (f - 150.0 - M * G * theta.sin() - CR * M * G * theta.cos()) / M;
        let x = 0.5 * a * t_end * t_end;
        let e = energies(&mut inst);
        // No drag, no aero loss.
        let roll = CR * M * G * theta.cos() * x;
        let slope = M * G * theta.sin() * x;
        assert_energies(&e, [f * x, 150.0 * x, 0.0, roll, slope], h);
    }
}

/// Constant traction `F` from rest on a level road: `v = w tanh(γ t)` with `w = sqrt(f/k)`,
/// `γ = sqrt(f k)/m`, `f = F - Cr m g`, so `x = ln cosh(γT) / β` (β = k/m) and
/// `E_aero = ∫ k v³ dt = k w³/γ (ln cosh(γT) - tanh²(γT)/2)`.
#[test]
fn traction_from_rest_matches_the_tanh_closed_form() {
    let fmu = open();
    let ft = 1800.0;
    let t_end = 60.0;
    let f = ft - CR * M * G;
    let (w, gamma) = ((f / K).sqrt(), (f * K).sqrt() / M);
    let y = gamma * t_end;
    let ln_cosh = y - std::f64::consts::LN_2 + (-2.0 * y).exp().ln_1p();
    let x = ln_cosh * M / K;
    let aero = K * w.powi(3) / gamma * (ln_cosh - 0.5 * y.tanh().powi(2));
    for h in [0.01, 1.0, 60.0] {
        let mut inst = init(&fmu, &[]);
        set_inputs(&mut inst, ft, 0.0, 0.0);
        run_in_steps(&mut inst, t_end, h);
        let e = energies(&mut inst);
        assert_close(
            &format!("x at h = {h}"),
            inst.get_real_by_name("x").unwrap(),
            x,
            1e-9,
            0.0,
        );
        assert_energies(&e, [ft * x, 0.0, aero, CR * M * G * x, 0.0], h);
    }
}

/// Braking from `v0` with drag to a stop inside a step, then held: `v = c tan(φ0 - ω t)` with
/// `c = sqrt(α/β)`, `ω = sqrt(αβ)`, `α = (F_b + Cr m g)/m`, `φ0 = atan(v0/c)`; the stop distance
/// is `ln(1 + v0²/c²) / (2β)` and `E_aero = k c³/ω ∫_0^φ0 tan³ = k c³/ω (tan²φ0/2 + ln cos φ0)`.
/// Everything the car had is gone: `E_brake + E_roll + E_aero = 1/2 m v0²`.
#[test]
fn braked_stop_matches_the_tan_closed_form() {
    let fmu = open();
    let (v0, fb) = (30.0, 3000.0);
    let beta = K / M;
    let alpha = (fb + CR * M * G) / M;
    let (c, omega) = ((alpha / beta).sqrt(), (alpha * beta).sqrt());
    let phi0 = (v0 / c).atan();
    let x_stop = (v0 * v0 / (c * c)).ln_1p() / (2.0 * beta);
    let aero = K * c.powi(3) / omega * (0.5 * phi0.tan().powi(2) + phi0.cos().ln());
    let t_stop = phi0 / omega;
    assert!(t_stop < 20.0);
    for h in [0.003_f64, 0.7, 20.0] {
        let mut inst = init(&fmu, &[("v0", v0)]);
        set_inputs(&mut inst, 0.0, fb, 0.0);
        run_in_steps(&mut inst, 20.0, h);
        assert_eq!(inst.get_real_by_name("v").unwrap(), 0.0);
        let e = energies(&mut inst);
        assert_energies(&e, [0.0, fb * x_stop, aero, CR * M * G * x_stop, 0.0], h);
        assert_close(
            &format!("losses at h = {h}"),
            e[1] + e[2] + e[3],
            0.5 * M * v0 * v0,
            1e-9,
            0.0,
        );
    }
}

/// The integrals of the FMU's own outputs, `∫ F v dt` by Simpson's rule over 1 ms steps, against
/// the energies of the same drive taken in 1 s steps. Forces are read at each communication
/// point, so inside a 1 s input piece they are the smooth functions of v the physics defines;
/// the pieces are integrated separately (the forces jump between them) and the traces are
/// smooth inside a piece except where the car stops, whose kink Simpson's rule tolerates to
/// about h² of one sub-step.
#[test]
fn energies_equal_a_quadrature_of_force_times_speed() {
    let fmu = open();
    let mut rng = Rng::new(7);
    let mut coarse = init(&fmu, &[]);
    let mut fine = init(&fmu, &[]);
    let names = [
        "v",
        "F_traction_applied",
        "F_brake_applied",
        "F_aero",
        "F_roll",
        "F_slope",
    ];
    let sample = |inst: &mut Instance| -> [f64; 5] {
        let r: Vec<f64> = names
            .iter()
            .map(|n| inst.get_real_by_name(n).unwrap())
            .collect();
        let v = r[0];
        // Traction work is signed; the losses are what the force takes from the car (a
        // resistive output is positive against forward motion); the slope term is m g sinθ dx.
        [r[1] * v, r[2] * v.abs(), r[3] * v, r[4] * v, r[5] * v]
    };
    let sub = 1000; // even, for Simpson
    let h = 1.0 / sub as f64;
    let mut quad = [0.0; 5];
    for piece in 0..400 {
        let t0 = piece as f64;
        let ft = rng.or_zero(0.7, 2500.0);
        let fb = rng.or_zero(0.3, 4000.0);
        let theta = rng.or_zero(0.5, 0.08) * (2.0 * rng.uniform() - 1.0).signum();
        set_inputs(&mut coarse, ft, fb, theta);
        set_inputs(&mut fine, ft, fb, theta);
        coarse.do_step(t0, 1.0, true).unwrap();
        let mut p = sample(&mut fine);
        for k in 0..sub {
            let w = if k == 0 {
                1.0
            } else if k % 2 == 1 {
                4.0
            } else {
                2.0
            };
            for (q, pk) in quad.iter_mut().zip(p) {
                *q += w * pk * h / 3.0;
            }
            fine.do_step(t0 + k as f64 * h, h, true).unwrap();
            p = sample(&mut fine);
        }
        for (q, pk) in quad.iter_mut().zip(p) {
            *q += pk * h / 3.0;
        }
    }
    let e_coarse = energies(&mut coarse);
    let e_fine = energies(&mut fine);
    let scale: f64 = e_coarse.iter().map(|x| x.abs()).sum();
    for i in 0..5 {
        // The same drive in 1 s and in 1 ms steps: the exact integration gives the same
        // energies whatever the step.
        assert_close(E_NAMES[i], e_fine[i], e_coarse[i], 1e-9, 1e-12 * scale);
        // The quadrature: its error is that of Simpson's rule at the stops' kinks.
        assert_close(E_NAMES[i], quad[i], e_coarse[i], 1e-8, 1e-10 * scale);
    }
    assert!(
        e_coarse[0] > 1e6 && e_coarse[1] > 1e4,
        "a real drive: {e_coarse:?}"
    );
    println!("quadrature: FMU {e_coarse:?}, Simpson {quad:?}");
}

#[test]
fn energies_start_at_zero_and_reset_and_travel_with_the_fmu_state() {
    let fmu = open();
    let mut inst = init(&fmu, &[("v0", 20.0), ("x0", 5.0)]);
    assert_eq!(
        energies(&mut inst),
        [0.0; 5],
        "nothing has happened at initialization"
    );
    set_inputs(&mut inst, 1500.0, 200.0, 0.03);
    inst.do_step(0.0, 3.0, true).unwrap();
    let mid = energies(&mut inst);
    assert!(mid.iter().all(|e| *e != 0.0), "{mid:?}");
    let saved = inst.get_fmu_state().unwrap();
    let bytes = inst.serialize_fmu_state(&saved).unwrap();
    inst.do_step(3.0, 4.0, true).unwrap();
    let end = energies(&mut inst);
    assert_ne!(end, mid);
    inst.set_fmu_state(&saved).unwrap();
    assert_eq!(
        energies(&mut inst),
        mid,
        "fmi2SetFMUstate restores the energies"
    );
    inst.do_step(3.0, 4.0, true).unwrap();
    assert_eq!(
        energies(&mut inst),
        end,
        "and the step after it is the same"
    );
    let restored = inst.deserialize_fmu_state(&bytes).unwrap();
    inst.set_fmu_state(&restored).unwrap();
    assert_eq!(
        energies(&mut inst),
        mid,
        "a serialized state carries the energies"
    );

    inst.reset().unwrap();
    inst.setup_experiment(None, 0.0, None).unwrap();
    inst.enter_initialization_mode().unwrap();
    inst.exit_initialization_mode().unwrap();
    assert_eq!(
        energies(&mut inst),
        [0.0; 5],
        "fmi2Reset clears the energies"
    );
}

/// The energies are accumulated, not instantaneous: they have no direct feedthrough from the
/// inputs (empty dependencies), and changing an input between steps does not change them.
#[test]
fn energies_do_not_depend_on_the_inputs_at_the_same_instant() {
    let fmu = open();
    let mut inst = init(&fmu, &[("v0", 10.0)]);
    set_inputs(&mut inst, 1000.0, 0.0, 0.0);
    inst.do_step(0.0, 1.0, true).unwrap();
    let before = energies(&mut inst);
    set_inputs(&mut inst, 0.0, 5000.0, 0.1);
    assert_eq!(energies(&mut inst), before);
    let md = inst.model_description().clone();
    for name in E_NAMES {
        let var = md.variable(name).expect("declared");
        assert_eq!(var.unit(), Some("J"), "{name}");
    }
}

/// The balance with the road-load extensions,
/// `1/2 (m + m_rot) (v² - v0²) = E_traction - E_brake - E_aero - E_roll - E_slope - E_F1`,
/// after every step of random drives with a rotating mass, a linear term and a varying head- or
/// tailwind (E_F1 a separate output, not inside E_roll), to 1e-9 relative; E_F1 >= 0, while E_aero
/// turns negative in some drives (a tailwind faster than the car pushed it).
#[test]
fn energy_balance_holds_with_rotating_mass_f1_and_wind() {
    let fmu = open();
    let start = |rng: &mut Rng| {
        let m = rng.range(800.0, 3000.0);
        let m_rot = rng.or_zero(0.8, 200.0);
        let f1 = rng.or_zero(0.8, 30.0);
        let v0 = random_v0(rng);
        let inst = init(&fmu, &[("m", m), ("m_rot", m_rot), ("F1", f1), ("v0", v0)]);
        (inst, m + m_rot, v0)
    };
    let mut pushed = 0;
    let terms = |inst: &mut Instance| {
        let e5 = energies(inst);
        let e_f1 = inst.get_real_by_name("E_F1").unwrap();
        assert!(e5[1] >= 0.0 && e5[3] >= 0.0 && e_f1 >= 0.0, "losses >= 0");
        if e5[2] < 0.0 {
            pushed += 1;
        }
        // E_F1 joins the losses: the balance with six terms (summed with E_aero first, which
        // can only shrink the scale balance_error divides by: the stricter bound).
        let e = [e5[0], e5[1], e5[2] + e_f1, e5[3], e5[4]];
        (e, format!("{e5:?} E_F1 {e_f1}"))
    };
    let (steps, stops, worst) = random_drives(151, true, start, terms);
    assert!(stops > 50, "the drives must stop often: {stops}");
    assert!(pushed > 0, "some drives must be pushed by a tailwind");
    println!(
        "energy balance with m_rot, F1, wind: {steps} steps, {stops} stops, {pushed} pushed, worst {worst:.1e} relative"
    );
}
