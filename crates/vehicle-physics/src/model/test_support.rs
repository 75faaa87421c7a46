//! Helpers shared by the tests of the model's parts.
//!
//! Every expected value here is written out independently of the implementation (plain
//! `tanh`, `cosh`, `atan`, ... of the textbook solutions), never by calling the module's
//! helpers.

use proptest::prelude::*;

use crate::model::*;

/// Relative difference, with `b` the reference; exact zeros compare as 0.
pub(crate) fn rel(a: f64, b: f64) -> f64 {
    if a == b {
        0.0
    } else {
        (a - b).abs() / b.abs().max(a.abs())
    }
}

pub(crate) fn at(v: f64) -> State {
    State { x: 0.0, v }
}

/// Runs `n` steps of `h`.
pub(crate) fn steps(p: &Params, u: &Inputs, mut s: State, h: f64, n: usize) -> State {
    for _ in 0..n {
        s = advance(p, u, s, h);
    }
    s
}

/// The scenarios shared by the step-size and energy tests: (name, params, inputs, v0).
pub(crate) fn scenarios() -> Vec<(&'static str, Params, Inputs, f64)> {
    let p = Params::default();
    let no_drag = Params { c_d: 0.0, ..p };
    vec![
        (
            "accelerate from rest",
            p,
            Inputs::still_air(2000.0, 0.0, 0.0),
            0.0,
        ),
        ("coast at speed", p, Inputs::still_air(0.0, 0.0, 0.0), 40.0),
        (
            "brake to a stop, hold",
            p,
            Inputs::still_air(0.0, 3000.0, 0.0),
            30.0,
        ),
        (
            "climb, stop, roll back",
            p,
            Inputs::still_air(0.0, 0.0, 0.15),
            15.0,
        ),
        (
            "downhill above terminal",
            p,
            Inputs::still_air(0.0, 0.0, -0.1),
            60.0,
        ),
        (
            "reverse, stop, drive",
            p,
            Inputs::still_air(1500.0, 0.0, 0.0),
            -20.0,
        ),
        (
            "no drag, brake uphill",
            no_drag,
            Inputs::still_air(0.0, 800.0, 0.05),
            25.0,
        ),
    ]
}

/// A deterministic pseudo-random sequence (xorshift64*), uniform in [0, 1).
pub(crate) struct Rng(pub(crate) u64);

impl Rng {
    pub(crate) fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [0, `scale`) with probability `p`, else exactly 0 (an input that is off).
    pub(crate) fn some(&mut self, p: f64, scale: f64) -> f64 {
        if self.next() < p {
            scale * self.next()
        } else {
            0.0
        }
    }

    /// Exactly 0 with probability `p_zero`, else `draw(self)` (standstill, still air...).
    pub(crate) fn zero_or(&mut self, p_zero: f64, draw: impl FnOnce(&mut Rng) -> f64) -> f64 {
        if self.next() < p_zero {
            0.0
        } else {
            draw(self)
        }
    }
}

/// Energy balance error of one step, relative to the energy flows, beyond the rounding of
/// the kinetic energy itself: `v` is stored to 1/2 ulp, so `1/2 m (v1² - v0²)` cannot be
/// known better than about `m v² eps` however exact the flows are.
pub(crate) fn step_balance(m: f64, s0: State, s1: State, e: &Energy) -> f64 {
    let dke = 0.5 * m * (s1.v - s0.v) * (s1.v + s0.v);
    let vmax = s0.v.abs().max(s1.v.abs());
    let scale = e.traction.abs() + e.brake + e.roll + e.linear + e.aero.abs() + e.potential.abs();
    let floor = 2.0 * m * vmax * vmax * f64::EPSILON;
    let excess = ((e.net() - dke).abs() - floor).max(0.0);
    if excess == 0.0 { 0.0 } else { excess / scale }
}

/// 200 000 random cases over a wide envelope (with `extended`, also `F1`, `m_rot` and wind):
/// everything finite, `advance` is `advance_with_energy`'s state, the losses are >= 0,
/// braking never reverses the car, held cars stay put.
pub(crate) fn random_extremes(seed: u64, extended: bool) {
    let mut rng = Rng(seed);
    let mut lg = |lo: f64, hi: f64, p_zero: f64| -> f64 {
        rng.zero_or(p_zero, |r| 10f64.powf(lo + (hi - lo) * r.next()))
    };
    for _ in 0..200_000 {
        let mut p = Params {
            m: lg(-2.0, 8.0, 0.0),
            g: lg(-1.0, 2.0, 0.1),
            cr: lg(-6.0, 0.3, 0.1),
            rho_a: lg(-8.0, 4.0, 0.1),
            a_f: 1.0,
            c_d: 1.0,
            ..Params::default()
        };
        if extended {
            p.m_rot = lg(-2.0, 8.0, 0.5);
            p.f1 = lg(-6.0, 6.0, 0.2);
        }
        let theta = if lg(0.0, 1.0, 0.5) == 0.0 {
            0.0
        } else {
            20.0 * (lg(-6.0, 0.0, 0.0) - 0.5)
        };
        let sw = if extended && lg(0.0, 1.0, 0.5) == 0.0 {
            -1.0
        } else {
            1.0
        };
        let mut u = Inputs::still_air(lg(-9.0, 10.0, 0.2), lg(-9.0, 10.0, 0.3), theta);
        if extended {
            u.v_wind = sw * lg(-6.0, 4.0, 0.2);
        }
        let sign = if lg(0.0, 1.0, 0.5) == 0.0 { -1.0 } else { 1.0 };
        let s0 = State {
            x: 0.0,
            v: sign * lg(-300.0, 10.0, 0.2),
        };
        let h = lg(-15.0, 8.0, 0.0);
        let (s, e) = advance_with_energy(&p, &u, s0, h);
        assert_eq!(s, advance(&p, &u, s0, h));
        let fr = forces(&p, &u, s0.v);
        let all_finite = [
            s.x,
            s.v,
            e.traction,
            e.brake,
            e.roll,
            e.aero,
            e.potential,
            e.linear,
        ]
        .iter()
        .chain(&[
            fr.a,
            fr.f_aero,
            fr.f_roll,
            fr.f_slope,
            fr.f_brake,
            fr.f_linear,
        ])
        .all(|z| z.is_finite());
        assert!(all_finite, "{p:?} {u:?} {s0:?} {h:e}: {s:?} {e:?} {fr:?}");
        assert!(e.brake >= 0.0 && e.roll >= 0.0 && e.linear >= 0.0, "{e:?}");
        let k = p.drag_k();
        let d = u.f_traction - p.m * p.g * theta.sin() - k * u.v_wind * u.v_wind.abs();
        let r = u.f_brake + p.cr * p.m * p.g * theta.cos().max(0.0);
        if s.v * s0.v < 0.0 {
            assert!(
                d.abs() > r && d * s.v > 0.0,
                "{p:?} {u:?} {s0:?} {h:e}: {s:?}"
            );
        }
        if s0.v == 0.0 && d.abs() <= r {
            assert_eq!(s, s0);
        }
    }
}

/// The cost of `advance` and `advance_with_energy` per step, `n` steps per case, printed.
pub(crate) fn time_steps(p: &Params, cases: &[(&str, Inputs, f64)], n: usize) {
    for &(name, u, v0) in cases {
        let t0 = std::time::Instant::now();
        let mut acc = 0.0;
        for i in 0..n {
            let s = advance(
                p,
                std::hint::black_box(&u),
                at(std::hint::black_box(v0)),
                std::hint::black_box(1e-3 * (1 + (i & 7)) as f64),
            );
            acc += s.v + s.x;
        }
        let ns = t0.elapsed().as_nanos() as f64 / n as f64;
        let t0 = std::time::Instant::now();
        for i in 0..n {
            let (s, e) = advance_with_energy(
                p,
                std::hint::black_box(&u),
                at(std::hint::black_box(v0)),
                std::hint::black_box(1e-3 * (1 + (i & 7)) as f64),
            );
            acc += s.v + e.aero;
        }
        let ns_e = t0.elapsed().as_nanos() as f64 / n as f64;
        eprintln!("{name}: advance {ns:.1} ns, with energy {ns_e:.1} ns ({acc:.3e})");
    }
}

/// Inputs with wind (also for the hybrid model's tests).
pub(crate) fn windy(f_traction: f64, f_brake: f64, theta: f64, v_wind: f64) -> Inputs {
    Inputs {
        f_traction,
        f_brake,
        theta,
        v_wind,
    }
}

/// `[traction, brake, roll, linear, aero, potential]`, J: the flows in the order of the wind
/// tests' reference.
pub(crate) fn flows(e: &Energy) -> [f64; 6] {
    [e.traction, e.brake, e.roll, e.linear, e.aero, e.potential]
}

/// Random parameters for the composition properties: mass, rolling resistance and drag (each
/// sometimes exactly 0) and, if `extended`, a rotating mass and `F1` (else both 0).
pub(crate) fn params(extended: bool) -> impl Strategy<Value = Params> {
    (
        300.0..5000.0f64,
        prop_oneof![Just(0.0), 0.0..0.05f64],
        prop_oneof![Just(0.0), 0.1..1.0f64],
        prop_oneof![Just(0.0), 0.0..300.0f64],
        prop_oneof![Just(0.0), 0.0..100.0f64],
    )
        .prop_map(move |(m, cr, c_d, m_rot, f1)| Params {
            m,
            cr,
            c_d,
            m_rot: if extended { m_rot } else { 0.0 },
            f1: if extended { f1 } else { 0.0 },
            ..Params::default()
        })
}

/// Random inputs (each sometimes exactly 0) and, if `wind`, a head- or tailwind (else still air).
pub(crate) fn inputs(wind: bool) -> impl Strategy<Value = Inputs> {
    (
        prop_oneof![Just(0.0), 0.0..5000.0f64],
        prop_oneof![Just(0.0), 0.0..8000.0f64],
        prop_oneof![Just(0.0), -0.4..0.4f64],
        prop_oneof![Just(0.0), -40.0..40.0f64],
    )
        .prop_map(move |(f_traction, f_brake, theta, v_wind)| Inputs {
            f_traction,
            f_brake,
            theta,
            v_wind: if wind { v_wind } else { 0.0 },
        })
}

/// Log-uniform step sizes from 1 µs to 1000 s.
pub(crate) fn step() -> impl Strategy<Value = f64> {
    (-6.0..3.0f64).prop_map(|e| 10f64.powf(e))
}

/// One step of `h1 + h2` against a step of `h1` and one of `h2`, from speed `v0`: the states
/// agree to 1e-11 of their scale, and each energy flow to `e_tol` of the flows' sum plus
/// `ke_floor` of the kinetic energy at the largest speed.
pub(crate) fn composes(
    p: &Params,
    u: &Inputs,
    v0: f64,
    h1: f64,
    h2: f64,
    e_tol: f64,
    ke_floor: f64,
) -> Result<(), TestCaseError> {
    let s0 = State { x: 0.0, v: v0 };
    let (whole, e_whole) = advance_with_energy(p, u, s0, h1 + h2);
    let (mid, e1) = advance_with_energy(p, u, s0, h1);
    let (parts, e2) = advance_with_energy(p, u, mid, h2);
    let v_scale = whole
        .v
        .abs()
        .max(mid.v.abs())
        .max(v0.abs())
        .max(u.v_wind.abs());
    let x_scale = whole.x.abs().max(mid.x.abs());
    prop_assert!(
        (whole.v - parts.v).abs() <= 1e-11 * v_scale,
        "v: {whole:?} vs {parts:?} (mid {mid:?})"
    );
    prop_assert!(
        (whole.x - parts.x).abs() <= 1e-11 * x_scale,
        "x: {whole:?} vs {parts:?} (mid {mid:?})"
    );
    let mut sum = e1;
    sum += e2;
    let e_scale = e_whole.traction.abs()
        + e_whole.brake
        + e_whole.roll
        + e_whole.linear
        + e_whole.aero.abs()
        + e_whole.potential.abs()
        + ke_floor * 0.5 * p.inertial_mass() * v_scale * v_scale;
    for (a, b) in flows(&e_whole).iter().zip(flows(&sum).iter()) {
        prop_assert!((a - b).abs() <= e_tol * e_scale, "{e_whole:?} vs {sum:?}");
    }
    Ok(())
}
