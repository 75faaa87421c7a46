//! The exact step: [`advance`], and the paper's model's closed form (no `F1`, no wind).
//!
//! # The solution used without `F1` and wind
//!
//! Write `D = F_t - m g sin(theta)` (the driving force, signed), `R = F_b + Cr m g cos(theta)` (the
//! magnitude of the forces that oppose motion; `cos` is taken as 0 beyond `|theta| = pi/2`, where
//! the normal force would pull) and `k = 1/2 rho_a C_d A_f`. While the car moves in
//! direction `sigma = sgn(v)`, its speed `u = |v|` and distance `y = |x - x0|` obey
//!
//! ```text
//! m du/dt = f - k u²,   f = sigma D - R (constant),   dy/dt = u,
//! ```
//!
//! (`m` here is the inertial mass `m + m_rot`), a Riccati equation with a closed-form solution.
//! With `beta = k/m`, `gamma = sqrt(|f| k)/m`, `w = sqrt(|f|/k)`, `r = u0/w` and `tau = gamma t`:
//!
//! - `f > 0` (tanh below `w`, coth above it): `u = (u0 + w tanh tau) / (1 + r tanh tau)`,
//!   `beta y = ln(cosh tau + r sinh tau)`;
//! - `f < 0` (tan): `u = (u0 cos tau - w sin tau) / (cos tau + r sin tau)`,
//!   `beta y = ln(cos tau + r sin tau)`, until the stop at `gamma t_s = atan(r)`, where
//!   `beta y_s = 1/2 ln(1 + r²)`;
//! - `tau -> 0` (covers `f = 0`, `k = 0`, tiny steps): `u = (u0 + a t) / (1 + beta u0 t)` and
//!   `y = ln(1 + beta (u0 t + a t²/2)) / beta`, exact for `f = 0` or `k = 0` and correct to
//!   `O(tau²)` otherwise.
//!
//! The forms are chosen so that no term cancels catastrophically (details at `glide`). At standstill
//! `R` acts as static friction: the car is held while `|D| <= R`. A car that decelerates to a stop
//! inside a step stops exactly there (`stop`); the rest of the step starts from standstill. Since
//! the stop needs `sigma D < R`, a restart can only be in the opposite direction with `-sigma D >
//! R`, and then it accelerates and never stops again within the step: a step has at most two
//! moving segments, no loop, no root finding.

use super::energy::Energy;
use super::forces::{Setup, paper_model};
use super::params::{Inputs, Params, State};
use super::wind::step_general;

/// Whether the step can take the paper's model's code path with the inertia `m + m_rot`: no
/// linear term and no wind (the rotating mass only changes the inertia, which that path takes as
/// a number).
#[inline(always)]
fn fast_path(p: &Params, u: &Inputs) -> bool {
    ((p.f1.to_bits() | u.v_wind.to_bits()) << 1) == 0
}

/// Exact state after holding `u` for `h >= 0` seconds, from `s`.
///
/// Any step size gives the same result as many smaller steps (to rounding), so an FMI master may
/// choose its communication step freely. Total: `h <= 0` (or NaN) returns `s` unchanged, and it
/// never panics. The result is finite whenever the exact one is representable; the tests check
/// this over an envelope far beyond any car (m from 0.01 to 1e8 kg, forces to 1e10 N, |v| to
/// 1e10 m/s, h from 1e-15 to 1e8 s, any slope). Only magnitudes near the f64 limits (1e±300),
/// where the exact result itself overflows, give infinities and then NaN. Does not compute the
/// energy terms; see [`advance_with_energy`].
pub fn advance(p: &Params, u: &Inputs, s: State, h: f64) -> State {
    if paper_model(p, u) {
        step_fast::<false>(p, u, s, h, p.m).0
    } else {
        advance_extended(p, u, s, h)
    }
}

/// [`advance`], plus the energy flows of the step, each in closed form.
///
/// A separate function so that plain stepping does not pay for the extra transcendental
/// functions; both share one implementation, so the states they return are identical.
pub fn advance_with_energy(p: &Params, u: &Inputs, s: State, h: f64) -> (State, Energy) {
    if paper_model(p, u) {
        step_fast::<true>(p, u, s, h, p.m)
    } else {
        advance_with_energy_extended(p, u, s, h)
    }
}

/// [`advance`] with a rotating mass, `F1` or wind, out of line with the same signature, so that
/// leaving the paper's model is a compare and a jump and its path keeps its code, registers and
/// stack frame. With the rotating mass alone it is still the paper's model's code, with the
/// inertia `m + m_rot`.
#[inline(never)]
fn advance_extended(p: &Params, u: &Inputs, s: State, h: f64) -> State {
    if fast_path(p, u) {
        step_fast::<false>(p, u, s, h, p.inertial_mass()).0
    } else {
        step_general::<false>(p, u, s, h).0
    }
}

/// [`advance_with_energy`] with a rotating mass, `F1` or wind (see [`advance_extended`]).
#[inline(never)]
fn advance_with_energy_extended(p: &Params, u: &Inputs, s: State, h: f64) -> (State, Energy) {
    if fast_path(p, u) {
        step_fast::<true>(p, u, s, h, p.inertial_mass())
    } else {
        step_general::<true>(p, u, s, h)
    }
}

/// The step without `F1` and wind: at most one motion segment up to a stop, the standstill rule,
/// and one more motion segment (see the module documentation for why there can be no more).
/// `ENERGY` is a compile-time switch so that [`advance`] contains no energy code. This is the
/// code of the paper's model unchanged, with the inertia `m` passed in: `p.m` itself for the
/// paper's model, `m + m_rot` with a rotating mass.
#[inline(always)]
pub(super) fn step_fast<const ENERGY: bool>(
    p: &Params,
    u: &Inputs,
    s: State,
    h: f64,
    m: f64,
) -> (State, Energy) {
    let mut e = Energy::default();
    if h.is_nan() || h <= 0.0 {
        return (s, e);
    }
    let c = Setup::new(p, u);
    let mut x = s.x;
    // Time left for the standstill rule; only reached with the car at rest.
    let mut t = h;
    if s.v != 0.0 {
        let sigma = s.v.signum();
        let u0 = s.v.abs();
        let f = sigma * c.d - c.resist;
        let stopped = if f < 0.0 {
            let (ts, ys) = stop(m, c.k, -f, u0);
            if ts < h {
                x += sigma * ys;
                if ENERGY {
                    e.add_segment(&c, u.f_traction, m, sigma, f, u0, ys);
                }
                t = h - ts;
                true
            } else {
                false
            }
        } else {
            false
        };
        if !stopped {
            let (u1, y) = glide(m, c.k, f, u0, h);
            if ENERGY {
                e.add_segment(&c, u.f_traction, m, sigma, f, u0, y);
            }
            return (
                State {
                    x: x + sigma * y,
                    v: sigma * u1,
                },
                e,
            );
        }
    }
    // At rest for the remaining time t: static friction holds, or the car starts in the direction
    // of D. After a stop, that direction is necessarily the opposite of the motion before it.
    if c.d.abs() <= c.resist {
        return (State { x, v: 0.0 }, e);
    }
    let sigma = c.d.signum();
    let f = c.d.abs() - c.resist;
    let (u1, y) = glide(m, c.k, f, 0.0, t);
    if ENERGY {
        e.add_segment(&c, u.f_traction, m, sigma, f, 0.0, y);
    }
    (
        State {
            x: x + sigma * y,
            v: sigma * u1,
        },
        e,
    )
}

/// Below this `tau = gamma t`, [`glide`] uses the `tau -> 0` form: its relative error is about
/// `tau²/3 < 4e-17`, under the rounding of the exact forms, which would lose accuracy there.
const TAU_TINY: f64 = 1e-8;
/// From this `tau` on, [`glide`] writes `cosh tau + r sinh tau` as `e^tau D` to avoid overflow;
/// below it, the half-angle form that keeps full relative accuracy for small `tau`.
const TAU_BIG: f64 = 2.0;

/// Motion in one direction for time `t`, without a stop inside it: the speed magnitude `u` obeys
/// `m du/dt = f - k u²` from `u(0) = u0 >= 0`. Returns `(u(t), y(t))`, `y` the distance covered.
///
/// For `f < 0` the caller guarantees `t` does not exceed the stop time of [`stop`] (up to
/// rounding; `u` is clamped at 0 so that rounding can never reverse the car). Numerics:
///
/// - every quantity is formed from terms of one sign, so there is no cancellation, except
///   `u0 cos tau - w sin tau` just before a stop, whose absolute error stays ~1 ulp of `u0`, and
///   `tau + ln(D)` for `tau >= 2`, where `ln(D) >= -ln 2` costs at most half a bit;
/// - `y` goes through `ln_1p` of a quantity that is small when `t` is, so a step of 1e-12 s from
///   rest still gives `y = a t²/2` to full precision;
/// - large `tau` never evaluates `cosh` or `sinh`: no overflow for `t` up to 1e6 s or beyond.
#[inline]
fn glide(m: f64, k: f64, f: f64, u0: f64, t: f64) -> (f64, f64) {
    let beta = k / m;
    let gamma = (f.abs() * k).sqrt() / m;
    let tau = gamma * t;
    if tau.is_nan() || tau < TAU_TINY {
        // tau ~ 0: also the exact solution when f = 0 (coasting on drag: u0 / (1 + beta u0 t))
        // or k = 0 (constant acceleration).
        let a = f / m;
        let u = (u0 + a * t) / (1.0 + beta * u0 * t);
        let z = u0 * t + 0.5 * a * t * t;
        let q = beta * z;
        let y = if q > 1.0 {
            libm::log1p(q) / beta
        } else {
            z * ln_1p_over(q)
        };
        return (u.max(0.0), y.max(0.0));
    }
    let w = (f.abs() / k).sqrt();
    let r = u0 / w;
    if f > 0.0 {
        let (th, beta_y) = if tau < TAU_BIG {
            // Half-angle hyperbolic functions from one expm1, all terms positive:
            // cosh tau - 1 + r sinh tau = 2 sh (sh + r ch).
            let e = libm::expm1(0.5 * tau);
            let inv = 1.0 / (e + 1.0);
            let sh = 0.5 * e * (e + 2.0) * inv;
            let ch = sh + inv;
            let th = 2.0 * sh * ch / (1.0 + 2.0 * sh * sh);
            (th, libm::log1p(2.0 * sh * (sh + r * ch)))
        } else {
            // cosh tau + r sinh tau = e^tau ((1 - eh) + r eh), eh = (1 - e^{-2 tau}) / 2.
            let big_e = libm::exp(-2.0 * tau);
            let eh = 0.5 * (1.0 - big_e);
            (
                (1.0 - big_e) / (1.0 + big_e),
                tau + libm::log((1.0 - eh) + r * eh),
            )
        };
        ((u0 + w * th) / (1.0 + r * th), beta_y / beta)
    } else {
        // Before the stop tau < atan(r) < pi/2, so cos tau > 0 and tan(tau/2) <= r/2:
        // cos tau - 1 + r sin tau = sin tau (r - tan(tau/2)) has no cancellation.
        let (sn, cs) = (libm::sin(tau), libm::cos(tau));
        let u = (u0 * cs - w * sn) / (cs + r * sn);
        let beta_y = libm::log1p(sn * (r - sn / (1.0 + cs)));
        (u.max(0.0), (beta_y / beta).max(0.0))
    }
}

/// Stop of a decelerating motion: `m du/dt = -fm - k u²` (`fm > 0`) from `u0 > 0`. Returns the
/// stop time and distance, in closed form (no root finding):
/// `t_s = atan(r) / gamma`, `y_s = ln(1 + r²) / (2 beta)` with `r² = k u0² / fm`,
/// written so that `k -> 0` (`t_s = m u0 / fm`, `y_s = m u0² / (2 fm)`) is continuous and exact.
#[inline]
fn stop(m: f64, k: f64, fm: f64, u0: f64) -> (f64, f64) {
    let rho = k * u0 * u0 / fm;
    if rho <= 1.0 {
        let lin_t = m * u0 / fm;
        (
            lin_t * atan_over(rho.sqrt()),
            0.5 * lin_t * u0 * ln_1p_over(rho),
        )
    } else {
        // rho > 0 implies k > 0, so gamma and beta are positive here.
        let gamma = (fm * k).sqrt() / m;
        (
            libm::atan(rho.sqrt()) / gamma,
            0.5 * libm::log1p(rho) * m / k,
        )
    }
}

/// `ln(1 + q) / q` for `q >= 0`, with its limit 1 at `q = 0`.
#[inline]
pub(super) fn ln_1p_over(q: f64) -> f64 {
    if q == 0.0 { 1.0 } else { libm::log1p(q) / q }
}

/// `atan(q) / q` for `q >= 0`, with its limit 1 at `q = 0`.
#[inline]
pub(super) fn atan_over(q: f64) -> f64 {
    if q == 0.0 { 1.0 } else { libm::atan(q) / q }
}

/// `(e^x - 1) / x` with its limit 1 at `x = 0`.
#[inline]
pub(super) fn expm1_over(x: f64) -> f64 {
    if x == 0.0 { 1.0 } else { libm::expm1(x) / x }
}

/// `1 - (e^x - 1)/x` for `x <= 0`, accurate near 0 where it is about `-x/2` and the direct
/// formula would cancel: a Taylor polynomial for `|x| <= 1/4` (truncation below 1e-18
/// relative), the direct formula beyond (at most 3 bits lost).
#[inline]
pub(super) fn one_minus_expm1_over(x: f64) -> f64 {
    if x < -0.25 {
        return 1.0 - libm::expm1(x) / x;
    }
    // -(x/2! + x²/3! + ... + x^13/14!), Horner (plain multiply-add: f64::mul_add is a libm
    // call on targets built without FMA).
    const C: [f64; 13] = [
        1.0 / 2.0,
        1.0 / 6.0,
        1.0 / 24.0,
        1.0 / 120.0,
        1.0 / 720.0,
        1.0 / 5040.0,
        1.0 / 40320.0,
        1.0 / 362880.0,
        1.0 / 3628800.0,
        1.0 / 39916800.0,
        1.0 / 479001600.0,
        1.0 / 6227020800.0,
        1.0 / 87178291200.0,
    ];
    let mut acc = 0.0_f64;
    for &ci in C.iter().rev() {
        acc = acc * x + ci;
    }
    -x * acc
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::test_support::*;
    use crate::model::*;

    use std::f64::consts::{FRAC_PI_2, LN_2};

    /// `ln cosh tau`, accurate for all tau >= 0 (series where `cosh` would round to 1).
    fn ln_cosh(tau: f64) -> f64 {
        if tau < 1e-3 {
            let t2 = tau * tau;
            t2 / 2.0 - t2 * t2 / 12.0 + t2 * t2 * t2 / 45.0
        } else if tau < 300.0 {
            // cosh - 1 = 2 sinh²(tau/2), so that ln_1p keeps the precision of small values.
            (2.0 * (0.5 * tau).sinh().powi(2)).ln_1p()
        } else {
            tau - LN_2
        }
    }

    /// Single steps of `ts` from rest against the textbook tanh solution under the constant net
    /// force `f` (its sign the direction of motion) and drag: `v = sign(f) v_T tanh(tau)`,
    /// `x = sign(f) ln cosh(tau) / beta`. Every step moves in the direction of `f`; the worst
    /// relative errors of `v` and `x`, printed under `name`, are below 1e-14.
    fn check_from_rest(name: &str, p: &Params, u: &Inputs, f: f64, ts: &[f64]) {
        let sigma = f.signum();
        let (alpha, beta) = (f.abs() / p.m, p.drag_k() / p.m);
        let v_t = (alpha / beta).sqrt();
        let (mut ev, mut ex) = (0.0_f64, 0.0_f64);
        for &t in ts {
            let tau = t * (alpha * beta).sqrt();
            let s = advance(p, u, at(0.0), t);
            assert!(s.v * sigma > 0.0, "{name}, t {t:e}: {s:?}");
            ev = ev.max(rel(s.v, sigma * v_t * tau.tanh()));
            ex = ex.max(rel(s.x, sigma * ln_cosh(tau) / beta));
        }
        eprintln!("{name}: worst rel err v {ev:.1e}, x {ex:.1e}");
        assert!(ev < 1e-14 && ex < 1e-14, "{name}: v {ev:e} x {ex:e}");
    }

    #[test]
    fn accelerates_from_rest_toward_terminal_speed() {
        let p = Params::default();
        let u = Inputs::still_air(2000.0, 0.0, 0.0);
        let f = 2000.0 - p.cr * p.m * p.g;
        let ts = [
            1e-12, 1e-9, 1e-6, 1e-3, 0.1, 1.0, 10.0, 60.0, 300.0, 1e3, 1e4, 1e6,
        ];
        check_from_rest("accelerate from rest", &p, &u, f, &ts);
        // At 1e6 s it is at the terminal speed, to the last bit or so.
        let v_t = (f / p.drag_k()).sqrt();
        assert!(rel(advance(&p, &u, at(0.0), 1e6).v, v_t) < 1e-15);
    }

    #[test]
    fn coasts_down_on_drag_alone() {
        let p = Params {
            cr: 0.0,
            ..Params::default()
        };
        let u = Inputs::still_air(0.0, 0.0, 0.0);
        let beta = p.drag_k() / p.m;
        let (mut ev, mut ex) = (0.0_f64, 0.0_f64);
        for v0 in [40.0, -40.0, 1e-6, 3e5] {
            for t in [1e-12, 1e-6, 1e-2, 1.0, 100.0, 1e4, 1e6] {
                let s = advance(&p, &u, at(v0), t);
                let b = beta * v0.abs() * t;
                ev = ev.max(rel(s.v, v0 / (1.0 + b)));
                ex = ex.max(rel(s.x, v0.signum() * b.ln_1p() / beta));
            }
        }
        eprintln!("aero coast-down: worst rel err v {ev:.1e}, x {ex:.1e}");
        assert!(ev < 1e-15 && ex < 1e-15, "v {ev:e} x {ex:e}");
    }

    #[test]
    fn brakes_to_an_exact_stop_and_stays() {
        let p = Params::default();
        let k = p.drag_k();
        let (mut et, mut ex) = (0.0_f64, 0.0_f64);
        for (v0, f_b, theta) in [
            (30.0_f64, 5000.0, 0.0_f64),
            (-30.0, 5000.0, 0.0),
            (50.0, 7460.0, -0.05),
            (1e-3, 300.0, 0.0),
        ] {
            let u = Inputs::still_air(0.0, f_b, theta);
            let sg: f64 = v0.signum();
            // Net decelerating force along the motion, and the textbook tan solution.
            let fm = f_b + p.cr * p.m * p.g * theta.cos() + sg * p.m * p.g * theta.sin();
            let (alpha, beta) = (fm / p.m, k / p.m);
            let gamma = (alpha * beta).sqrt();
            let w = (alpha / beta).sqrt();
            let t_s = (v0.abs() / w).atan() / gamma;
            let x_s = sg * (beta * v0 * v0 / alpha).ln_1p() / (2.0 * beta);

            let before = advance(&p, &u, at(v0), t_s * (1.0 - 1e-6));
            assert!(before.v * sg > 0.0, "still moving just before the stop");
            let half = advance(&p, &u, at(v0), t_s / 2.0);
            et = et.max(rel(
                half.v,
                sg * w * ((v0.abs() / w).atan() - gamma * t_s / 2.0).tan(),
            ));
            let after = advance(&p, &u, at(v0), t_s * (1.0 + 1e-9));
            assert_eq!(after.v, 0.0, "stopped just after t_s");
            ex = ex.max(rel(after.x, x_s));
            let long = advance(&p, &u, at(v0), 1e4);
            assert_eq!(long.v, 0.0);
            ex = ex.max(rel(long.x, x_s));
            // Many steps: never the other sign, same stop position.
            let mut s = at(v0);
            for _ in 0..20_000 {
                s = advance(&p, &u, s, t_s / 5000.0);
                assert!(s.v * sg >= 0.0, "braking reversed the car: {s:?}");
            }
            assert_eq!(s.v, 0.0);
            ex = ex.max(rel(s.x, x_s));
        }
        eprintln!("braking to a stop: worst rel err v(t_s/2) {et:.1e}, stop position {ex:.1e}");
        assert!(et < 1e-13 && ex < 1e-12, "{et:e} {ex:e}");
    }

    #[test]
    fn holds_on_a_slope() {
        let p = Params::default();
        let theta: f64 = 0.1;
        let pull = p.m * p.g * theta.sin();
        let roll = p.cr * p.m * p.g * theta.cos();
        let s0 = State { x: 123.0, v: 0.0 };
        for u in [
            Inputs::still_air(0.0, 1.000001 * (pull - roll), theta),
            Inputs::still_air(0.0, 1.000001 * (pull + roll), -theta),
            Inputs::still_air(500.0, 7460.0, theta),
            Inputs::still_air(0.0, 0.0, 0.5 * p.cr), // rolling resistance alone holds on a gentle slope
        ] {
            for h in [1e-12, 1e-3, 1.0, 1e6] {
                assert_eq!(advance(&p, &u, s0, h), s0);
            }
            assert_eq!(steps(&p, &u, s0, 0.01, 1000), s0);
            let (s, e) = advance_with_energy(&p, &u, s0, 10.0);
            assert_eq!(s, s0);
            assert_eq!(e, Energy::default());
        }
    }

    #[test]
    fn rolls_back_with_too_little_brake() {
        let p = Params::default();
        let theta: f64 = 0.2;
        let u = Inputs::still_air(0.0, 500.0, theta);
        // Down the hill, the slope force beats the brake and rolling resistance.
        let f = p.m * p.g * theta.sin() - 500.0 - p.cr * p.m * p.g * theta.cos();
        let ts = [1e-9, 0.5, 5.0, 50.0, 500.0];
        check_from_rest("roll back from rest", &p, &u, -f, &ts);
    }

    #[test]
    fn climbs_stops_and_rolls_back() {
        let p = Params::default();
        let theta: f64 = 0.15;
        let u = Inputs::still_air(0.0, 0.0, theta);
        let (sn, cs) = theta.sin_cos();
        let beta = p.drag_k() / p.m;
        let v0 = 15.0;
        // Up: tan branch until the stop.
        let a_up = p.g * (sn + p.cr * cs);
        let t_s = (v0 * (beta / a_up).sqrt()).atan() / (a_up * beta).sqrt();
        let x_s = (beta * v0 * v0 / a_up).ln_1p() / (2.0 * beta);
        // Back: tanh branch from rest, aero, roll opposing the backward motion.
        let a_back = p.g * (sn - p.cr * cs);
        let (mut ev, mut ex) = (0.0_f64, 0.0_f64);
        for dt in [1e-3, 1.0, 20.0, 200.0] {
            let tau = dt * (a_back * beta).sqrt();
            let v = -(a_back / beta).sqrt() * tau.tanh();
            let x = x_s - ln_cosh(tau) / beta;
            let one = advance(&p, &u, at(v0), t_s + dt);
            ev = ev.max(rel(one.v, v));
            ex = ex.max(rel(one.x, x));
        }
        let many = steps(&p, &u, at(v0), (t_s + 20.0) / 10_000.0, 10_000);
        let tau = 20.0 * (a_back * beta).sqrt();
        ev = ev.max(rel(many.v, -(a_back / beta).sqrt() * tau.tanh()));
        ex = ex.max(rel(many.x, x_s - ln_cosh(tau) / beta));
        eprintln!("climb, stop, roll back: worst rel err v {ev:.1e}, x {ex:.1e}");
        assert!(ev < 1e-9 && ex < 1e-9, "v {ev:e} x {ex:e}");
    }

    #[test]
    fn one_big_step_equals_many_small_ones() {
        let (mut ev, mut ex) = (0.0_f64, 0.0_f64);
        for (name, p, u, v0) in scenarios() {
            let one = advance(&p, &u, at(v0), 100.0);
            let many = steps(&p, &u, at(v0), 1e-3, 100_000);
            let (dv, dx) = (rel(many.v, one.v), rel(many.x, one.x));
            assert!(dv < 1e-9 && dx < 1e-9, "{name}: {one:?} vs {many:?}");
            ev = ev.max(dv);
            ex = ex.max(dx);
        }
        eprintln!("100 s vs 1e5 x 1 ms: worst rel diff v {ev:.1e}, x {ex:.1e}");
    }

    #[test]
    fn tiny_steps_keep_relative_accuracy() {
        let p = Params::default();
        let k = p.drag_k();
        let mut worst = 0.0_f64;
        for h in [1e-12, 1e-10, 1e-8] {
            // From rest: x = a h²/2 (next term relative ~ (gamma h)² < 1e-19).
            let a = (2000.0 - p.cr * p.m * p.g) / p.m;
            let s = advance(&p, &Inputs::still_air(2000.0, 0.0, 0.0), at(0.0), h);
            worst = worst.max(rel(s.v, a * h)).max(rel(s.x, 0.5 * a * h * h));
            // Braking from a crawl: x to second order; v - v0 to the resolution of v itself.
            let v0 = 1e-3;
            let a = -(3000.0 + p.cr * p.m * p.g + k * v0 * v0) / p.m;
            let s = advance(&p, &Inputs::still_air(0.0, 3000.0, 0.0), at(v0), h);
            assert!((s.v - v0 - a * h).abs() <= 2.0 * v0 * f64::EPSILON);
            worst = worst.max(rel(s.x, v0 * h + 0.5 * a * h * h));
        }
        eprintln!("tiny steps: worst rel err {worst:.1e}");
        assert!(worst < 1e-14, "{worst:e}");
    }

    #[test]
    fn extremes_are_finite_and_never_reversed_by_braking() {
        let base = Params::default();
        let params = [
            base,
            Params { c_d: 0.0, ..base },
            Params { rho_a: 0.0, ..base },
            Params { cr: 0.0, ..base },
            Params { m: 1.0, ..base },
            Params { m: 1e7, ..base },
            Params {
                rho_a: 1e3,
                c_d: 10.0,
                ..base
            },
        ];
        let hs = [0.0, 1e-12, 1e-9, 1e-3, 1.0, 100.0, 1e4, 1e6];
        let forces_t = [0.0, 1.0, 2500.0, 1e9];
        let forces_b = [0.0, 7460.0, 1e9];
        let thetas = [0.0, 0.3, -0.3, FRAC_PI_2, -FRAC_PI_2, 3.0, -3.0];
        let v0s = [
            0.0, 1e-300, -1e-300, 1e-12, -1e-12, 30.0, -30.0, 1e6, -1e6, 1e10, -1e10,
        ];
        let mut n = 0;
        for p in &params {
            for &f_t in &forces_t {
                for &f_b in &forces_b {
                    for &theta in &thetas {
                        let u = Inputs::still_air(f_t, f_b, theta);
                        let d = f_t - p.m * p.g * theta.sin();
                        let r = f_b + p.cr * p.m * p.g * theta.cos().max(0.0);
                        for &v0 in &v0s {
                            let fr = forces(p, &u, v0);
                            assert!(
                                [fr.a, fr.f_aero, fr.f_roll, fr.f_slope, fr.f_brake]
                                    .iter()
                                    .all(|z| z.is_finite()),
                                "{p:?} {u:?} {v0}: {fr:?}"
                            );
                            for &h in &hs {
                                let s0 = State { x: 1.0, v: v0 };
                                let (s, e) = advance_with_energy(p, &u, s0, h);
                                assert_eq!(s, advance(p, &u, s0, h));
                                assert!(
                                    s.x.is_finite() && s.v.is_finite(),
                                    "{p:?} {u:?} {s0:?} {h}: {s:?}"
                                );
                                assert!(
                                    [e.traction, e.brake, e.roll, e.aero, e.potential]
                                        .iter()
                                        .all(|z| z.is_finite()),
                                    "{p:?} {u:?} {s0:?} {h}: {e:?}"
                                );
                                assert!(e.brake >= 0.0 && e.roll >= 0.0 && e.aero >= 0.0);
                                // A sign change needs the driving force (slope pull or
                                // traction) to exceed brake + roll, in the new direction.
                                if s.v * v0 < 0.0 {
                                    assert!(
                                        d.abs() > r && d * s.v > 0.0,
                                        "reversed by braking: {p:?} {u:?} {s0:?} {h}: {s:?}"
                                    );
                                }
                                // Held cars stay put.
                                if v0 == 0.0 && d.abs() <= r {
                                    assert_eq!(s, s0);
                                }
                                n += 1;
                            }
                        }
                    }
                }
            }
        }
        assert!(n > 10_000);
    }

    mod composition {
        use super::*;
        use proptest::prelude::*;

        proptest! {
            /// The three textbook branches over random parameters, flat road, no brake:
            /// tanh below and coth above the terminal speed, tan while braking.
            #[test]
            fn matches_the_textbook_branches(
                m in 100.0..1e5f64,
                k in 0.01..10.0f64,
                f in 1.0..1e5f64,
                ratio in 0.0..3.0f64,
                tau in 1e-3..15.0f64,
                drive in proptest::bool::ANY,
            ) {
                let w = (f / k).sqrt();
                let (gamma, beta) = ((f * k).sqrt() / m, k / m);
                let v0 = ratio * w;
                let p = Params { m, g: 9.81, cr: 0.0, rho_a: 2.0 * k, a_f: 1.0, c_d: 1.0, ..Params::default() };
                let (v, x, t) = if drive {
                    let t = tau / gamma;
                    if ratio < 1.0 {
                        let a0 = ratio.atanh();
                        let phi = a0 + tau;
                        // cosh phi - cosh a0 = 2 sinh((phi + a0)/2) sinh(tau/2)
                        let d = 2.0 * (0.5 * (phi + a0)).sinh() * (0.5 * tau).sinh();
                        (w * phi.tanh(), (d / a0.cosh()).ln_1p() / beta, t)
                    } else if ratio > 1.0 {
                        let a0 = (1.0 / ratio).atanh();
                        let phi = a0 + tau;
                        // sinh phi - sinh a0 = 2 cosh((phi + a0)/2) sinh(tau/2)
                        let d = 2.0 * (0.5 * (phi + a0)).cosh() * (0.5 * tau).sinh();
                        (w / phi.tanh(), (d / a0.sinh()).ln_1p() / beta, t)
                    } else {
                        (w, w * t, t)
                    }
                } else {
                    // Braking: stay clear of the stop, where tan(small) loses relative accuracy.
                    let a0 = ratio.atan();
                    let tau = tau.min(0.9 * a0);
                    let t = tau / gamma;
                    let psi = a0 - tau;
                    // cos psi - cos a0 = 2 sin((a0 + psi)/2) sin(tau/2)
                    let d = 2.0 * (0.5 * (a0 + psi)).sin() * (0.5 * tau).sin();
                    (w * psi.tan(), (d / a0.cos()).ln_1p() / beta, t)
                };
                prop_assume!(t > 0.0 && x > 0.0);
                let u = Inputs { f_traction: if drive { f } else { 0.0 },
                                 f_brake: if drive { 0.0 } else { f }, theta: 0.0, v_wind: 0.0 };
                let s = advance(&p, &u, State { x: 0.0, v: v0 }, t);
                prop_assert!(rel(s.v, v) < 1e-13, "v {} vs {v}", s.v);
                prop_assert!(rel(s.x, x) < 1e-13, "x {} vs {x}", s.x);
            }
        }

        proptest! {
            #[test]
            fn advance_composes(
                p in params(false),
                u in inputs(false),
                v0 in prop_oneof![Just(0.0), -60.0..60.0f64],
                h1 in step(),
                h2 in step(),
            ) {
                composes(&p, &u, v0, h1, h2, 1e-11, 0.0)?;
            }
        }
    }

    /// Random inputs over a generous engineering envelope (log-uniform magnitudes, any slope):
    /// everything stays finite, braking never reverses the car, and held cars stay put.
    #[test]
    fn random_extremes_stay_finite() {
        random_extremes(12345, false);
    }

    /// Rough cost per step, release build: `cargo test --release --lib model::closed_form::tests::cost --
    /// --ignored --nocapture`.
    #[test]
    #[ignore]
    fn cost() {
        let p = Params::default();
        let cases = [
            ("cruise", Inputs::still_air(400.0, 0.0, 0.0), 25.0),
            ("brake+stop", Inputs::still_air(0.0, 7000.0, 0.0), 0.05),
            ("hill", Inputs::still_air(1000.0, 0.0, 0.05), 10.0),
            ("held", Inputs::still_air(0.0, 1000.0, 0.0), 0.0),
        ];
        time_steps(&p, &cases, 5_000_000);
    }
}
