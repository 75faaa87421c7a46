//! The general step, with the linear road-load term `F1` or wind (issue #15).
//!
//! # The general solution (`F1 > 0` or wind)
//!
//! Let `s = sigma w` be the wind along the motion and `q = u + s` the air speed along it. The aero
//! force on the car along its motion is `-k q|q|`, so in each regime `c = sgn(q)` the motion obeys
//! a constant-coefficient Riccati equation `m du/dt = f - F1 u - c k (u + s)²`. Every segment is
//! integrated in a variable `x` (see `Frame`) in which it reads
//!
//! ```text
//! m dx/dt = P(x) = F - B x - K x²,   B >= 0, K = k >= 0,   P decreasing along the motion,
//! ```
//!
//! with `x = u` (headwind, `s >= 0`), `x = q` (tailwind slower than the car) or `x = -u` (tailwind
//! faster than the car, the wind pushes). `P` is a quadratic (or linear for `k = 0`, constant for
//! `k = F1 = 0`); its discriminant `B² + 4 K F` is the same in every frame. The substitution
//! `x = (m/K) phi'/phi` turns the Riccati equation into the linear `phi'' + (B/m) phi' - (K F/m²)
//! phi = 0`, whose characteristic rates `lambda1,2 = K x±/m` (`x±` the roots of `P`) cover all the
//! cases at once: two real roots (exponential approach to `x+`, tanh/coth-like), a double root,
//! complex roots (tan-like, ending in a stop), `K = 0` (exponential, `F1` only) and `K = B = 0`
//! (constant force). With `G1 = t e[lambda1 t, lambda2 t]`, `G2 = t² e[0, lambda1 t, lambda2 t]`
//! (divided differences of `exp`) and `Phi = x0 G1 + (F/m) G2`:
//!
//! ```text
//! phi = 1 + K Phi/m,   y = ∫x dt = (m/K) ln(phi) = Phi ln(1 + q)/q (q = K Phi/m),
//! x(t) = (x0 G1' + (F/m) G1) / phi,
//! ```
//!
//! with no division by `K` or by the discriminant, so every limit (`k -> 0`, double root, `F = 0`)
//! is continuous; a power series in the two symmetric functions of the rates for short segments,
//! and, once `|lambda1 t| > 2`, the same solution around the attractor, `x = x+ + e0 X/(X + A Y)`,
//! `y = x+ t + (m/K) ln(X + A Y)` with `X = exp(-kappa t/m)`, `Y = 1 - X`, so nothing overflows.
//! The time to reach a level `xl` (a stop or the sign change of `q`) is closed-form too:
//! `t = m G ln(1 + kappa G)/(kappa G)` for real roots, `t = 2 m Q atan(omega Q)/(omega Q)`
//! otherwise (`kappa`, `omega` the square roots of `±(B² + 4KF)`, `G` and `Q` rational in `x0`,
//! `xl`).
//!
//! The events and the bound on their number: while the car moves in one direction, `q` obeys
//! `m dq/dt = f + F1 s - F1 q - k q|q|`, whose right-hand side strictly decreases with `q`
//! (`F1 > 0` or `k > 0`). So `q` moves monotonically towards the one root of that function and
//! crosses `q = 0` at most once; the car's speed `u = q - s` reaches 0 at most once, and that ends
//! the direction. As without wind, a stop needs `sigma D_s < R` (`D_s = D - k w|w|`, the driving
//! force at rest), so the car can only restart the other way, from `u = 0` with `P > 0`: its `q`
//! then rises monotonically and it never stops again. And `q` can change sign only in a direction
//! in which the wind blows from behind (`sigma w < 0`), which is one of the two directions at most:
//! so there is at most one sign change per step, and a step is at most three segments (sign
//! change, stop, restart; or stop, restart, sign change), written as straight code: no loop over
//! events, no root finding.

use super::closed_form::{atan_over, expm1_over, ln_1p_over};
use super::energy::Energy;
use super::forces::Setup;
use super::params::{Inputs, Params, State};

/// The variable a motion segment is integrated in, chosen so that it has an ODE
/// `m dx/dt = F - B x - K x²` with `B, K >= 0` (the cases `Quad` is built for) and so that the
/// car's speed and distance follow from it without cancellation. `s = sigma w` is the wind along
/// the motion, `u >= 0` the car's speed, `q = u + s` the air speed along the motion.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Frame {
    /// `s >= 0` (headwind or none), `q > 0`: `x = u`, `F = f - k s²`, `B = F1 + 2 k s`. The stop
    /// is `x = 0`.
    CarPlus,
    /// Tailwind slower than the car, `s < 0 < q`: `x = q`, `u = x + |s|`, `F = f + F1 s`,
    /// `B = F1`. The aero force changes sign at `x = 0`.
    AirPlus,
    /// Tailwind faster than the car, `q < 0`, the wind pushes: `x = -u` in `[s, 0]`,
    /// `F = -(f + k s²)`, `B = F1 + 2 k |s|`. The stop is `x = 0`, the sign change of `q` is `x = s`.
    CarMinus,
}

/// What ends a segment before the end of the step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Event {
    None,
    /// The car stops (`u = 0`).
    Stop,
    /// The air speed changes sign (`u = |s|` with a tailwind): the aero force reverses.
    Boundary,
}

/// One segment's outcome: end speed, distance, duration, what ended it and, with energy, the
/// linear loss and the aero work.
pub(super) struct Seg {
    u: f64,
    pub(super) y: f64,
    t: f64,
    event: Event,
    pub(super) e_linear: f64,
    pub(super) e_aero: f64,
}

/// The constants of a general step besides [`Setup`].
struct Wind {
    /// Inertial mass `m + m_rot`, kg.
    me: f64,
    /// `F1`, N/(m/s).
    b: f64,
    /// Drag constant, kg/m.
    k: f64,
    /// Wind speed, m/s (0 when `k = 0`: without drag the wind does nothing).
    w: f64,
    /// Driving force at standstill, `D_s = D - k w|w|`, N.
    ds: f64,
}

/// The step with `F1` or wind: at most two segments in the direction of motion (a sign change of
/// the air speed, then possibly a stop), the standstill rule with the wind's force, and at most
/// two more after a restart, three in all since only one direction can have the wind from behind
/// (module documentation: why there can be no more).
#[inline(always)]
pub(super) fn step_general<const ENERGY: bool>(
    p: &Params,
    u: &Inputs,
    s: State,
    h: f64,
) -> (State, Energy) {
    let mut e = Energy::default();
    if h.is_nan() || h <= 0.0 {
        return (s, e);
    }
    let c = Setup::new(p, u);
    let k = c.k;
    let w = if k == 0.0 { 0.0 } else { u.v_wind };
    let g = Wind {
        me: p.inertial_mass(),
        b: p.f1.max(0.0),
        k,
        w,
        ds: c.d - k * w * w.abs(),
    };
    let mut x = s.x;
    let mut t = h;
    if s.v != 0.0 {
        let sigma = s.v.signum();
        let (u1, y, used, stopped) = g.motion::<ENERGY>(&c, u, sigma, s.v.abs(), h, true, &mut e);
        x += sigma * y;
        if !stopped {
            return (State { x, v: sigma * u1 }, e);
        }
        t = h - used;
    }
    // At rest for the remaining time t: static friction holds against traction, slope and wind,
    // or the car starts in the direction of D_s. After a stop that is necessarily the opposite of
    // the motion before it (sigma D_s < R was the condition for the stop).
    if g.ds.abs() <= c.resist {
        return (State { x, v: 0.0 }, e);
    }
    let sigma = g.ds.signum();
    let (u1, y, _, _) = g.motion::<ENERGY>(&c, u, sigma, 0.0, t, false, &mut e);
    (
        State {
            x: x + sigma * y,
            v: sigma * u1,
        },
        e,
    )
}

impl Wind {
    /// Motion in direction `sigma` from speed `u0` for at most `t`: one segment, and a second one
    /// if the air speed changes sign. Returns `(end speed, distance, time used, stopped)`.
    /// `may_stop` is false after a restart, which accelerates (its `q` rises from `s`): rounding
    /// alone could otherwise report a stop at `t = 0`.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn motion<const ENERGY: bool>(
        &self,
        c: &Setup,
        u: &Inputs,
        sigma: f64,
        u0: f64,
        t: f64,
        may_stop: bool,
        e: &mut Energy,
    ) -> (f64, f64, f64, bool) {
        let s = sigma * self.w;
        let f = sigma * c.d - c.resist;
        let frame = if s >= 0.0 {
            Frame::CarPlus
        } else {
            let q0 = u0 + s;
            // At q = 0 exactly, the sign of dq/dt = (f + F1 s)/m picks the regime.
            if q0 > 0.0 || (q0 == 0.0 && f + self.b * s > 0.0) {
                Frame::AirPlus
            } else {
                Frame::CarMinus
            }
        };
        let first = self.segment::<ENERGY>(frame, s, f, u0, t, may_stop, true);
        if ENERGY {
            e.add_general(c, u.f_traction, sigma, &first);
        }
        match first.event {
            Event::None => (first.u, first.y, t, false),
            Event::Stop => (0.0, first.y, first.t, true),
            Event::Boundary => {
                // q is monotone: the other regime can only end in a stop, never cross back.
                let next = if frame == Frame::AirPlus {
                    Frame::CarMinus
                } else {
                    Frame::AirPlus
                };
                let second = self.segment::<ENERGY>(next, s, f, -s, t - first.t, may_stop, false);
                if ENERGY {
                    e.add_general(c, u.f_traction, sigma, &second);
                }
                let stopped = second.event == Event::Stop;
                let used = if stopped { first.t + second.t } else { t };
                (second.u, first.y + second.y, used, stopped)
            }
        }
    }

    /// One segment in `frame` from speed `u0 >= 0` for at most `t`, ending early at a stop (if
    /// `may_stop`) or at the sign change of the air speed (if `may_cross`), located exactly.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn segment<const ENERGY: bool>(
        &self,
        frame: Frame,
        s: f64,
        f: f64,
        u0: f64,
        t: f64,
        may_stop: bool,
        may_cross: bool,
    ) -> Seg {
        let Wind { me, b, k, .. } = *self;
        // The air speed magnitude at the start; `k z + F1/2` measures the distance from the
        // vertex of P in every frame and is formed here from terms of one sign.
        let fq = f + b * s; // m dq/dt at q = 0 (the net force when the air is still)
        let (quad, level) = match frame {
            Frame::CarPlus => {
                let z0 = u0 + s;
                let quad = Quad {
                    m: me,
                    f: f - k * s * s,
                    b: b + 2.0 * k * s,
                    k,
                    x0: u0,
                    a0: k * z0 + 0.5 * b,
                    p0: f - b * u0 - k * z0 * z0,
                    disc: b * b + 4.0 * k * fq,
                };
                let level =
                    (may_stop && quad.f < 0.0).then_some((0.0, k * s + 0.5 * b, Event::Stop));
                (quad, level)
            }
            Frame::AirPlus => {
                let z0 = u0 + s;
                let quad = Quad {
                    m: me,
                    f: fq,
                    b,
                    k,
                    x0: z0,
                    a0: k * z0 + 0.5 * b,
                    p0: f - b * u0 - k * z0 * z0,
                    disc: b * b + 4.0 * k * fq,
                };
                let level = (may_cross && fq < 0.0).then_some((0.0, 0.5 * b, Event::Boundary));
                (quad, level)
            }
            Frame::CarMinus => {
                let z0 = -(u0 + s);
                let quad = Quad {
                    m: me,
                    f: -(f + k * s * s),
                    b: b - 2.0 * k * s,
                    k,
                    x0: -u0,
                    a0: k * z0 + 0.5 * b,
                    p0: -(f - b * u0 + k * z0 * z0),
                    disc: b * b - 4.0 * k * fq,
                };
                // P decreases, so at most one of the two levels is ahead; the sign of P(x0)
                // says which.
                let level = if quad.p0 > 0.0 {
                    (may_stop && quad.f > 0.0).then_some((0.0, 0.5 * b - k * s, Event::Stop))
                } else {
                    (may_cross && fq > 0.0).then_some((s, 0.5 * b, Event::Boundary))
                };
                (quad, level)
            }
        };
        let (t_seg, event, x_level) = match level {
            Some((xl, al, ev)) => {
                let te = quad.time_to(xl, al);
                if te < t {
                    (te, ev, xl)
                } else {
                    (t, Event::None, 0.0)
                }
            }
            None => (t, Event::None, 0.0),
        };
        let gl = quad.glide::<ENERGY>(t_seg);
        // The end point: exactly the level at an event; otherwise clamped to the frame's domain
        // so that rounding can never reverse the car or cross a level unnoticed.
        let x1 = if event != Event::None {
            x_level
        } else if frame == Frame::CarMinus {
            gl.x1.max(s).min(0.0)
        } else {
            gl.x1.max(0.0)
        };
        let (u1, y, u2) = match frame {
            Frame::CarPlus => (x1, gl.y.max(0.0), gl.x2),
            Frame::AirPlus => {
                let y1 = gl.y.max(0.0);
                (x1 - s, y1 - s * t_seg, gl.x2 - 2.0 * s * y1 + s * s * t_seg)
            }
            Frame::CarMinus => (-x1, (-gl.y).max(0.0), gl.x2),
        };
        let (e_linear, e_aero) = if ENERGY {
            let e_linear = if b == 0.0 { 0.0 } else { b * u2 };
            // The work-energy theorem over the segment, each other term in closed form: the
            // constant forces' work f y, the linear loss, and the kinetic energy change from the
            // closed-form speed change (not from the rounded end speed, whose last bit would be
            // m v² eps, more than a short step's aero work).
            let dx = if event == Event::None {
                gl.dx
            } else {
                x_level - quad.x0
            };
            let du = if frame == Frame::CarMinus { -dx } else { dx };
            let dke = 0.5 * me * du * (2.0 * u0 + du);
            (e_linear, f * y - e_linear - dke)
        } else {
            (0.0, 0.0)
        };
        Seg {
            u: u1,
            y,
            t: t_seg,
            event,
            e_linear,
            e_aero,
        }
    }
}

/// One segment's ODE `m dx/dt = P(x) = F - B x - K x²`, `B >= 0`, `K >= 0`, from `x0`, on a path
/// where `P` decreases (`K x + B/2 >= 0`). The caller forms the quantities that would cancel if
/// computed from the others (`a0`, `p0`, `disc`) from the physical forces.
#[derive(Clone, Copy, Debug)]
struct Quad {
    /// Inertial mass, kg.
    m: f64,
    /// `F = P(0)`, N.
    f: f64,
    /// `B`, N/(m/s), >= 0.
    b: f64,
    /// `K`, kg/m, >= 0.
    k: f64,
    /// Start value.
    x0: f64,
    /// `K x0 + B/2 >= 0`: `K` times the distance of `x0` from the vertex of `P`.
    a0: f64,
    /// `P(x0)`, the net force at the start.
    p0: f64,
    /// The discriminant `B² + 4 K F`, the same in every frame.
    disc: f64,
}

/// What [`Quad::glide`] returns: `x(t)`, `∫x dt`, the change `x(t) - x0` in its own closed form
/// (not the difference of two rounded numbers: the energies need it to the precision of the
/// change itself) and, if asked, `∫x² dt`.
struct Glide {
    x1: f64,
    y: f64,
    dx: f64,
    x2: f64,
}

/// Beyond this `|lambda1 t|` the `Phi` form's exponentials grow (or `phi` shrinks) without bound,
/// and [`Quad::glide`] switches to the form around the attractor; there its distance term
/// dominates the logarithm at least 2 : ln 2, so no more than two bits can cancel.
const LAMBDA_BIG: f64 = 2.0;

impl Quad {
    /// `x(t)`, `∫0^t x` and (if `MOM`) `∫0^t x²`, for `t` up to the first level the motion
    /// reaches (the caller's [`Quad::time_to`]).
    ///
    /// Numerics, with `sigma = -B t/m` and `pi = -K F t²/m²` (the sum and product of the rates
    /// times `t`) and `d = kappa t/m` their difference:
    ///
    /// - `|sigma| + sqrt|pi| <= 1` (a short segment, both rates times `t` at most 1 in modulus):
    ///   the divided differences as power series in `sigma` and `pi`, with no cancellation;
    /// - real roots: `G1 = t e^{x1} (1 - e^{-d})/d`, `G2` from whichever divided-difference
    ///   formula keeps at least a quarter of the leading digits (`dd2`); once `|lambda1 t| > 2`
    ///   the form around the attractor `x+` (positive terms, at most two bits lost);
    /// - complex roots (a stop or a sign change of the air speed always ends them): `sin`/`cos` of
    ///   `theta = omega t/(2m)` with `sinc`; `phi` directly when it is small;
    /// - `x(t) = (x0 G1' + (F/m) G1)/phi`: no cancellation except near a stop, where the absolute
    ///   error stays about an ulp of `x0`, as in the paper's model's code.
    #[inline]
    fn glide<const MOM: bool>(&self, t: f64) -> Glide {
        let Quad {
            m,
            f,
            b,
            k,
            x0,
            a0,
            p0,
            disc,
        } = *self;
        if t.is_nan() || t <= 0.0 {
            return Glide {
                x1: x0,
                y: 0.0,
                dx: 0.0,
                x2: 0.0,
            };
        }
        let tm = t / m;
        let sigma = -b * tm;
        let pi = -(k * tm) * (f * tm);
        let rho = sigma.abs() + pi.abs().sqrt();
        if rho <= 1.0 {
            let [s0, s1, s2, s3] = series(sigma, pi, rho);
            let g1 = t * s1;
            let g2 = t * t * s2;
            let big_phi = x0 * g1 + (f / m) * g2;
            let q = k * big_phi / m;
            let phi = 1.0 + q;
            let y = big_phi * ln_1p_over(q);
            let x1 = (x0 * s0 + (f / m) * g1) / phi;
            let dx = p0 * g1 / (m * phi);
            let x2 = if MOM {
                // ∫x² from the Riccati identity K∫x² = F t - B y - m Δx with the k-free parts
                // cancelled analytically: it uses G1, G3 and Phi, not the end point.
                let g3 = t * t * t * s3;
                let terms = [
                    x0 * x0 * g1,
                    -(f / m) * (f / m) * g3,
                    (b / m) * big_phi * big_phi * l2(q),
                    p0 * g1 * big_phi / (m * phi),
                ];
                self.best_moment2(t, y, dx, self.dx_cond(), Some(terms), true)
            } else {
                0.0
            };
            return Glide { x1, y, dx, x2 };
        }
        if disc > 0.0 {
            let kappa = disc.sqrt();
            let xp = 2.0 * f / (b + kappa);
            let d = kappa * tm;
            let l1 = k * xp * tm; // lambda1 t
            let l2t = -0.5 * (b + kappa) * tm; // lambda2 t
            let around_attractor =
                (xp > 0.0 && l1 > LAMBDA_BIG) || (xp < 0.0 && x0 <= 0.0 && l1 < -LAMBDA_BIG);
            if !around_attractor {
                let phi1_md = expm1_over(-d);
                let ex1 = libm::exp(l1);
                let e12 = ex1 * phi1_md; // e[l1, l2] = (e^l1 - e^l2)/d
                let g1 = t * e12;
                let g1p = libm::exp(l2t) + l1 * e12;
                let g2 = t * t * dd2(l1, l2t, d);
                let big_phi = x0 * g1 + (f / m) * g2;
                let q = k * big_phi / m;
                if q >= -0.5 {
                    let phi = 1.0 + q;
                    let y = big_phi * ln_1p_over(q);
                    let x1 = (x0 * g1p + (f / m) * g1) / phi;
                    let dx = p0 * g1 / (m * phi);
                    let x2 = if MOM {
                        self.best_moment2(t, y, dx, self.dx_cond(), None, true)
                    } else {
                        0.0
                    };
                    return Glide { x1, y, dx, x2 };
                }
            }
            let a = self.attractor(t, kappa, xp);
            let x2 = if MOM {
                let cond = (x0.abs() + xp.abs()) / a.e0.abs();
                self.best_moment2(t, a.y, a.dx, cond, None, true)
            } else {
                0.0
            };
            return Glide {
                x1: a.x1,
                y: a.y,
                dx: a.dx,
                x2,
            };
        }
        // Complex roots or a double root (F < 0, K > 0): decelerating towards a level.
        let omega = (-disc).sqrt();
        let theta = 0.5 * omega * tm;
        let hs = 0.5 * sigma;
        let eh = libm::exp(hs);
        let (sn, cs) = (libm::sin(theta), libm::cos(theta));
        let sinc = if theta == 0.0 { 1.0 } else { sn / theta };
        let g1 = t * eh * sinc;
        let g1p = eh * (cs + hs * sinc);
        let rate_prod = -(k / m) * (f / m); // lambda1 lambda2 = |lambda|² > 0
        let g2 = (1.0 - eh * (cs - hs * sinc)) / rate_prod;
        let big_phi = x0 * g1 + (f / m) * g2;
        let q = k * big_phi / m;
        let (x1, y, dx) = if q >= -0.5 {
            let phi = 1.0 + q;
            (
                (x0 * g1p + (f / m) * g1) / phi,
                big_phi * ln_1p_over(q),
                p0 * g1 / (m * phi),
            )
        } else {
            // phi = e^{hs} (cos theta + (2 K x0 + B) t/(2m) sinc theta): its logarithm directly
            // keeps the relative precision that 1 + q has lost, and the factor e^{hs}, which
            // underflows under strong damping, cancels from x analytically.
            let bracket = cs + a0 * tm * sinc;
            (
                (x0 * (cs + hs * sinc) + (f / m) * t * sinc) / bracket,
                (m / k) * (hs + libm::log(bracket)),
                p0 * t * sinc / (m * bracket),
            )
        };
        let x2 = if MOM {
            self.best_moment2(t, y, dx, self.dx_cond(), None, false)
        } else {
            0.0
        };
        Glide { x1, y, dx, x2 }
    }

    /// The relative condition of `p0 = F - B x0 - K x0²` (the only cancellation in
    /// `dx = p0 G1/(m phi)`).
    #[inline]
    fn dx_cond(&self) -> f64 {
        let mag = self.f.abs() + (self.b * self.x0).abs() + self.k * self.x0 * self.x0;
        if mag == 0.0 { 1.0 } else { mag / self.p0.abs() }
    }

    /// The solution around the attractor `x+` (real roots, `kappa > 0`):
    /// `x = x+ + e0 X/(X + A Y)`, `∫x = x+ t + (m/K) ln(X + A Y)`, with `X = e^{-d}`, `Y = 1 - X`,
    /// `e0 = x0 - x+`, `A = K (x0 - x-)/kappa >= 1/2` (so `X + A Y` has positive terms).
    #[inline]
    fn attractor(&self, t: f64, kappa: f64, xp: f64) -> Attractor {
        let Quad { m, k, x0, a0, .. } = *self;
        let d = kappa * (t / m);
        let yy = -libm::expm1(-d);
        let xx = libm::exp(-d);
        let e0 = x0 - xp;
        let a = (a0 + 0.5 * kappa) / kappa;
        let den = xx + a * yy;
        let qe = (k * e0 / kappa) * yy;
        // (m/K) ln(1 + qe), written so that K = 0 needs no special case.
        let e1 = if qe >= -0.5 {
            (m * e0 * yy / kappa) * ln_1p_over(qe)
        } else {
            (m / k) * libm::log(den)
        };
        Attractor {
            x1: xp + e0 * xx / den,
            dx: -e0 * a * yy / den,
            y: xp * t + e1,
            e0,
            yy,
            den,
            qe,
            e1,
        }
    }

    /// `∫x² dt` over `[0, t]` given `y = ∫x` and the change `dx` (relative condition `dx_cond`):
    /// of the exact forms available (the short-segment series form `S`, the form around the
    /// attractor for real roots, and the Riccati identity `K ∫x² = F t - B y - m dx`), the one
    /// whose terms cancel least. Each is exact; which one is accurate depends on whether drag,
    /// the linear term or the constant force dominates, so the choice is made on the numbers,
    /// not on a guess of the regime.
    #[allow(clippy::too_many_arguments)]
    fn best_moment2(
        &self,
        t: f64,
        y: f64,
        dx: f64,
        dx_cond: f64,
        s_terms: Option<[f64; 4]>,
        real_ok: bool,
    ) -> f64 {
        let Quad {
            m, f, b, k, disc, ..
        } = *self;
        let mut best = (f64::INFINITY, 0.0);
        // `extra`: the magnitude whose rounding a term carries beyond its own (`dx` inherits the
        // cancellation in `p0`, or in `x0 - x+`).
        let mut consider = |terms: &[f64], extra: f64, scale: f64| {
            let sum: f64 = terms.iter().sum();
            let mag: f64 = terms.iter().map(|z| z.abs()).sum::<f64>() + extra;
            let cond = if mag == 0.0 { 1.0 } else { mag / sum.abs() };
            if cond < best.0 {
                best = (cond, sum * scale);
            }
        };
        if let Some(terms) = s_terms {
            consider(&terms, 0.0, 1.0);
        }
        if k > 0.0 {
            consider(&[f * t, -b * y, -m * dx], m * dx.abs() * dx_cond, 1.0 / k);
        }
        if real_ok && disc > 0.0 {
            let kappa = disc.sqrt();
            let xp = 2.0 * f / (b + kappa);
            let a = self.attractor(t, kappa, xp);
            // ∫e² = e0² (m/kappa) (Y/(X + A Y) + Y² h(qe)), e = x - x+.
            let e2 = a.e0 * a.e0 * (m / kappa) * (a.yy / a.den + a.yy * a.yy * h_fn(a.qe, a.den));
            consider(&[xp * xp * t, 2.0 * xp * a.e1, e2], 0.0, 1.0);
        }
        if best.0.is_finite() || best.1.is_finite() {
            best.1.max(0.0)
        } else {
            0.0
        }
    }

    /// Time to reach `xl` (ahead of `x0` in the direction of motion, before the attractor), with
    /// `al = K xl + B/2` formed by the caller: closed form, `+inf` when rounding says the level is
    /// not reached.
    ///
    /// Real roots: `t = (m/kappa) ln(1 + kappa G)`, `G = (x0 - xl)/((xl - x+) K (x0 - x-))`.
    /// Otherwise `t = (2m/omega) atan(omega Q)`, `Q = 2K (x0 - xl)/(4 a0 al + omega²)`: the
    /// difference of the two arctangents of the textbook solution, combined into one without
    /// cancellation (all terms of the denominator are positive). Both tend to the double-root and
    /// `K = 0` limits continuously.
    fn time_to(&self, xl: f64, al: f64) -> f64 {
        let Quad {
            m,
            f,
            b,
            k,
            x0,
            a0,
            disc,
            ..
        } = *self;
        let dx = x0 - xl;
        let t = if disc > 0.0 {
            let kappa = disc.sqrt();
            let xp = 2.0 * f / (b + kappa);
            let g = dx / ((xl - xp) * (a0 + 0.5 * kappa));
            let kg = kappa * g;
            if kg > 1.0 {
                (m / kappa) * libm::log1p(kg)
            } else {
                m * g * ln_1p_over(kg)
            }
        } else if k == 0.0 {
            // B = 0 too: constant force.
            m * dx / -f
        } else {
            let q = 2.0 * k * dx / (4.0 * a0 * al - disc);
            2.0 * m * q * atan_over((-disc).sqrt() * q)
        };
        if t >= 0.0 { t } else { f64::INFINITY }
    }
}

/// The pieces of [`Quad::attractor`] that `∫x²` reuses.
struct Attractor {
    x1: f64,
    dx: f64,
    y: f64,
    e0: f64,
    yy: f64,
    den: f64,
    qe: f64,
    e1: f64,
}

/// `1/n!` for the power series.
const INV_FACT: [f64; 32] = {
    let mut a = [1.0_f64; 32];
    let mut i = 1;
    while i < 32 {
        a[i] = a[i - 1] / i as f64;
        i += 1;
    }
    a
};

/// `[e[x1, x2] (= G1'), e[0, x1, x2], e[0, 0, x1, x2], e[0, 0, 0, x1, x2]]` scaled as
/// `[Σ h_j/j!, Σ h_j/(j+1)!, Σ h_j/(j+2)!, Σ h_j/(j+3)!]`, where `h_j` are the complete symmetric
/// polynomials of the two rates times `t` (`h_j = sigma h_{j-1} - pi h_{j-2}`), valid for
/// `rho = |sigma| + sqrt|pi| <= 1` (both roots at most 1 in modulus): then `|h_j| <= (j+1)`,
/// so 22 terms bound the truncation below 1e-19; no term is large, so nothing cancels badly
/// (the sums are at least `e^{-1}` of their leading term).
#[inline]
fn series(sigma: f64, pi: f64, rho: f64) -> [f64; 4] {
    let mut s = [0.0_f64; 4];
    let (mut h_prev, mut h) = (0.0_f64, 1.0_f64);
    let mut rj = 1.0_f64;
    let mut j = 0;
    while j < 28 {
        s[0] += h * INV_FACT[j];
        s[1] += h * INV_FACT[j + 1];
        s[2] += h * INV_FACT[j + 2];
        s[3] += h * INV_FACT[j + 3];
        rj *= rho;
        // The next term is at most (j + 2) rho^(j+1)/(j+1)!.
        if (j + 2) as f64 * rj * INV_FACT[j + 1] < 1e-19 {
            break;
        }
        let h_next = sigma * h - pi * h_prev;
        h_prev = h;
        h = h_next;
        j += 1;
    }
    s
}

/// `e[0, x1, x2]`, the second divided difference of `exp`, for real `x1 >= x2`, `d = x1 - x2`,
/// outside the series' range. With `x1 >= 0 >= x2` (then `d > 0.7`) the plain difference of
/// `phi1(x) = (e^x - 1)/x` keeps at least a quarter of the digits; with both negative the pivot
/// is chosen so that the subtracted terms differ by at least a factor 1.25.
#[inline]
fn dd2(x1: f64, x2: f64, d: f64) -> f64 {
    if x1 >= 0.0 || d >= -0.5 * x2 {
        (expm1_over(x1) - expm1_over(x2)) / d
    } else {
        // (e[0, x2] - e[x1, x2]) / (0 - x1), with e[x1, x2] = e^x1 (1 - e^-d)/d.
        (expm1_over(x2) - libm::exp(x1) * expm1_over(-d)) / -x1
    }
}

/// `(q - ln(1 + q))/q²` for `q > -1`, with its limit 1/2 at 0 (series for `|q| < 1/4`, where the
/// direct form would lose up to 3 bits per halving).
#[inline]
fn l2(q: f64) -> f64 {
    if q.abs() < 0.25 {
        // Σ (-1)^n q^n/(n + 2), 30 terms: truncation below 0.25^30.
        let mut acc = 0.0_f64;
        let mut n = 30;
        while n > 0 {
            n -= 1;
            let c = 1.0 / (n + 2) as f64;
            acc = c - q * acc;
        }
        acc
    } else {
        (q - libm::log1p(q)) / (q * q)
    }
}

/// `(q/(1 + q) - ln(1 + q))/q²` for `q > -1`, `den = 1 + q` formed by the caller, limit -1/2 at 0
/// (series for `|q| < 1/4`).
#[inline]
fn h_fn(q: f64, den: f64) -> f64 {
    if q.abs() < 0.25 {
        // Σ (-1)^(n+1) (n+1)/(n+2) q^n.
        let mut acc = 0.0_f64;
        let mut n = 32;
        while n > 0 {
            n -= 1;
            let c = -((n + 1) as f64) / (n + 2) as f64;
            acc = c - q * acc;
        }
        acc
    } else {
        let lq = if q >= -0.5 {
            libm::log1p(q)
        } else {
            libm::log(den)
        };
        (q / den - lq) / (q * q)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::test_support::*;
    use crate::model::*;

    // -----------------------------------------------------------------------------------------
    // Issue #15: the linear road-load term, the rotating mass and wind.
    // -----------------------------------------------------------------------------------------

    /// An independent reference: adaptive Dormand–Prince 5(4) on the equation of motion written
    /// out from the problem statement (std's `sin`/`cos`, nothing from the module under test but
    /// the structs), the stop located by bisection on the step length, the standstill rule
    /// applied there, and the energy flows integrated alongside as the integrals of their powers.
    mod reference {
        use super::super::{Inputs, Params};

        /// `[traction, brake, roll, linear, aero, potential]`, J.
        pub type Flows = [f64; 6];

        pub struct Reference {
            me: f64,
            f1: f64,
            k: f64,
            w: f64,
            d: f64,
            resist: f64,
            ft: f64,
            brake: f64,
            roll: f64,
            slope: f64,
        }

        impl Reference {
            pub fn new(p: &Params, u: &Inputs) -> Reference {
                let mg = p.m * p.g;
                let slope = mg * u.theta.sin();
                let roll = p.cr * mg * u.theta.cos().max(0.0);
                let brake = u.f_brake.max(0.0);
                Reference {
                    me: p.m + p.m_rot,
                    f1: p.f1,
                    k: 0.5 * p.rho_a * p.c_d * p.a_f,
                    w: u.v_wind,
                    d: u.f_traction - slope,
                    resist: brake + roll,
                    ft: u.f_traction,
                    brake,
                    roll,
                    slope,
                }
            }

            /// The ODE while moving in direction `sigma`: `[x, v, flows...]'`.
            fn rhs(&self, sigma: f64, y: &[f64; 8]) -> [f64; 8] {
                let v = y[1];
                let air = v + self.w;
                let aero = self.k * air * air.abs();
                let a = (self.d - sigma * self.resist - self.f1 * v - aero) / self.me;
                [
                    v,
                    a,
                    self.ft * v,
                    self.brake * sigma * v,
                    self.roll * sigma * v,
                    self.f1 * v * v,
                    aero * v,
                    self.slope * v,
                ]
            }

            fn rk(&self, sigma: f64, y: &[f64; 8], h: f64) -> ([f64; 8], f64) {
                const A: [[f64; 6]; 6] = [
                    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
                    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
                    [
                        19372.0 / 6561.0,
                        -25360.0 / 2187.0,
                        64448.0 / 6561.0,
                        -212.0 / 729.0,
                        0.0,
                        0.0,
                    ],
                    [
                        9017.0 / 3168.0,
                        -355.0 / 33.0,
                        46732.0 / 5247.0,
                        49.0 / 176.0,
                        -5103.0 / 18656.0,
                        0.0,
                    ],
                    [
                        35.0 / 384.0,
                        0.0,
                        500.0 / 1113.0,
                        125.0 / 192.0,
                        -2187.0 / 6784.0,
                        11.0 / 84.0,
                    ],
                ];
                const B4: [f64; 7] = [
                    5179.0 / 57600.0,
                    0.0,
                    7571.0 / 16695.0,
                    393.0 / 640.0,
                    -92097.0 / 339200.0,
                    187.0 / 2100.0,
                    1.0 / 40.0,
                ];
                let mut k = [[0.0; 8]; 7];
                k[0] = self.rhs(sigma, y);
                for s in 1..7 {
                    let mut yi = *y;
                    for (j, kj) in k.iter().enumerate().take(s) {
                        for i in 0..8 {
                            yi[i] += h * A[s - 1][j] * kj[i];
                        }
                    }
                    k[s] = self.rhs(sigma, &yi);
                }
                let mut y5 = *y;
                let (mut ex, mut ev) = (0.0, 0.0);
                for i in 0..8 {
                    let mut inc5 = 0.0;
                    let mut inc4 = 0.0;
                    for s in 0..7 {
                        let b5 = if s < 6 { A[5][s] } else { 0.0 };
                        inc5 += b5 * k[s][i];
                        inc4 += B4[s] * k[s][i];
                    }
                    y5[i] += h * inc5;
                    if i == 0 {
                        ex = h * (inc5 - inc4);
                    }
                    if i == 1 {
                        ev = h * (inc5 - inc4);
                    }
                }
                let tol = 1e-13;
                let err = (ex.abs() / (tol * (1.0 + y5[0].abs())))
                    .max(ev.abs() / (tol * (1e-3 + y5[1].abs())));
                (y5, err)
            }

            /// State and flows at each of `times` (increasing, from 0), starting from `(x, v)`
            /// with the flows `e`.
            pub fn run(&self, x: f64, v: f64, e: Flows, times: &[f64]) -> Vec<(f64, f64, Flows)> {
                let mut y = [x, v, e[0], e[1], e[2], e[3], e[4], e[5]];
                let mut sigma = if v == 0.0 { 0.0 } else { v.signum() };
                let mut t = 0.0_f64;
                let mut h_try = 1e-3_f64;
                let mut out = Vec::new();
                let mut iterations = 0_u64;
                for &target in times {
                    while t < target {
                        iterations += 1;
                        assert!(iterations < 50_000_000, "reference stuck at t = {t}");
                        if sigma == 0.0 {
                            let ds = self.d - self.k * self.w * self.w.abs();
                            if ds.abs() <= self.resist {
                                t = target;
                                break;
                            }
                            sigma = ds.signum();
                            h_try = h_try.min(1e-6);
                        }
                        let h = h_try.min(target - t);
                        let (yn, err) = self.rk(sigma, &y, h);
                        if err <= 1.0 {
                            if sigma * yn[1] < 0.0 {
                                // The stop inside this step: bisect on the step length.
                                let (mut lo, mut hi) = (0.0, h);
                                for _ in 0..200 {
                                    let mid = 0.5 * (lo + hi);
                                    if mid <= lo || mid >= hi {
                                        break;
                                    }
                                    if sigma * self.rk(sigma, &y, mid).0[1] > 0.0 {
                                        lo = mid;
                                    } else {
                                        hi = mid;
                                    }
                                }
                                y = self.rk(sigma, &y, lo).0;
                                y[1] = 0.0;
                                t += lo;
                                sigma = 0.0;
                            } else if (y[1] + self.w) * (yn[1] + self.w) < 0.0 {
                                // The air speed changes sign: k q|q| is only once
                                // differentiable there, so end the step at the sign change
                                // (bisection) and restart from it at full order.
                                let (mut lo, mut hi) = (0.0, h);
                                let s0 = (y[1] + self.w).signum();
                                for _ in 0..200 {
                                    let mid = 0.5 * (lo + hi);
                                    if mid <= lo || mid >= hi {
                                        break;
                                    }
                                    if s0 * (self.rk(sigma, &y, mid).0[1] + self.w) > 0.0 {
                                        lo = mid;
                                    } else {
                                        hi = mid;
                                    }
                                }
                                y = self.rk(sigma, &y, hi).0;
                                t += hi;
                                h_try = h_try.min(1e-6);
                                continue;
                            } else {
                                y = yn;
                                t = if h == target - t { target } else { t + h };
                            }
                            h_try = h * (0.9 * err.max(1e-10).powf(-0.2)).min(4.0);
                        } else {
                            h_try = h * (0.9 * err.powf(-0.2)).max(0.1);
                        }
                    }
                    out.push((y[0], y[1], [y[2], y[3], y[4], y[5], y[6], y[7]]));
                }
                out
            }
        }
    }

    use reference::Reference;

    /// A drive: piecewise-constant inputs, each held for a multiple of 10 s.
    type Drive = Vec<(Inputs, f64)>;

    /// Worst errors of one drive at step `h` against the reference, at every multiple of
    /// `max(h, 1 s)`: `(v, x, energy, balance)`. `v` and `x` relative to the reference value,
    /// floored at 1e-3 of the largest magnitude of the run (so a stop does not divide by zero);
    /// energies relative to the sum of the flows' magnitudes; balance per step, relative to the
    /// step's flows beyond the rounding of the kinetic energy itself.
    fn drive_errors(p: &Params, drive: &Drive, v0: f64, h: f64) -> (f64, f64, f64, f64) {
        let dt_out = h.max(1.0);
        let (mut xr, mut vr, mut er) = (0.0, v0, [0.0; 6]);
        let mut refs = Vec::new();
        for (u, dur) in drive {
            let n = (dur / dt_out).round() as usize;
            let times: Vec<f64> = (1..=n).map(|i| i as f64 * dt_out).collect();
            let r = Reference::new(p, u).run(xr, vr, er, &times);
            (xr, vr, er) = *r.last().unwrap();
            refs.extend(r);
        }
        let vmax = refs.iter().map(|r| r.1.abs()).fold(v0.abs(), f64::max);
        let xmax = refs.iter().map(|r| r.0.abs()).fold(0.0, f64::max);
        let (mut s, mut e) = (State { x: 0.0, v: v0 }, Energy::default());
        let (mut ev, mut ex, mut ee, mut eb) = (0.0_f64, 0.0_f64, 0.0_f64, 0.0_f64);
        let mut k = 0;
        for (u, dur) in drive {
            let per_out = (dt_out / h).round() as usize;
            let n_out = (dur / dt_out).round() as usize;
            for _ in 0..n_out {
                for _ in 0..per_out {
                    let (s1, de) = advance_with_energy(p, u, s, h);
                    assert_eq!(s1, advance(p, u, s, h));
                    eb = eb.max(step_balance(p.inertial_mass(), s, s1, &de));
                    e += de;
                    s = s1;
                }
                let (x_r, v_r, e_r) = refs[k];
                k += 1;
                ev = ev.max((s.v - v_r).abs() / v_r.abs().max(1e-3 * vmax).max(1e-300));
                ex = ex.max((s.x - x_r).abs() / x_r.abs().max(1e-3 * xmax).max(1e-300));
                let scale: f64 = e_r.iter().map(|z| z.abs()).sum();
                let got = flows(&e);
                for i in 0..6 {
                    ee = ee.max((got[i] - e_r[i]).abs() / scale.max(1e-300));
                }
            }
        }
        (ev, ex, ee, eb)
    }

    /// The scenarios of issue #15 as drives: (name, params, drive, v0).
    fn windy_scenarios() -> Vec<(&'static str, Params, Drive, f64)> {
        let p = Params::default();
        let f1 = Params { f1: 15.0, ..p };
        let rot = Params {
            m_rot: 80.0,
            f1: 8.0,
            ..p
        };
        let lin_only = Params {
            c_d: 0.0,
            f1: 40.0,
            ..p
        };
        let strong_f1 = Params { f1: 400.0, ..p };
        vec![
            (
                "headwind, F1, m_rot: accelerate",
                rot,
                vec![(windy(2000.0, 0.0, 0.0, 8.0), 60.0)],
                0.0,
            ),
            (
                "tailwind faster than the car, overtaken",
                f1,
                vec![(windy(1500.0, 0.0, 0.0, -10.0), 60.0)],
                0.0,
            ),
            (
                "coast in a tailwind: sign change, stop, held by the wind's push < roll",
                f1,
                vec![(windy(0.0, 0.0, 0.0, -12.0), 200.0)],
                30.0,
            ),
            (
                "brake to a stop into a headwind, held",
                rot,
                vec![(windy(0.0, 3000.0, 0.0, 10.0), 30.0)],
                25.0,
            ),
            (
                "held at rest under wind",
                f1,
                vec![
                    (windy(0.0, 0.0, 0.0, 15.0), 20.0),
                    (windy(0.0, 0.0, 0.0, -15.0), 20.0),
                ],
                0.0,
            ),
            (
                "breakaway by a strong tailwind",
                f1,
                vec![(windy(0.0, 0.0, 0.0, -30.0), 100.0)],
                0.0,
            ),
            (
                "roll back on a hill into the wind's back",
                rot,
                vec![(windy(0.0, 0.0, 0.1, 10.0), 60.0)],
                0.0,
            ),
            (
                "climb, stop, roll back, tailwind on the way up",
                f1,
                vec![(windy(0.0, 0.0, 0.08, -6.0), 60.0)],
                15.0,
            ),
            (
                "downhill with a tailwind, above terminal",
                rot,
                vec![(windy(0.0, 0.0, -0.1, -20.0), 120.0)],
                60.0,
            ),
            (
                "reverse, stop, drive, headwind",
                f1,
                vec![(windy(1500.0, 0.0, 0.0, 7.0), 40.0)],
                -20.0,
            ),
            (
                "linear term only (no drag)",
                lin_only,
                vec![
                    (windy(900.0, 0.0, 0.02, 5.0), 60.0),
                    (windy(0.0, 500.0, 0.0, 5.0), 40.0),
                ],
                3.0,
            ),
            (
                "strong linear term, drive then brake",
                strong_f1,
                vec![
                    (windy(2500.0, 0.0, 0.0, -3.0), 40.0),
                    (windy(0.0, 1000.0, 0.0, -3.0), 20.0),
                ],
                0.0,
            ),
            (
                "gusty drive",
                rot,
                vec![
                    (windy(1200.0, 0.0, 0.0, 12.0), 20.0),
                    (windy(300.0, 0.0, 0.03, -25.0), 30.0),
                    (windy(0.0, 2000.0, 0.0, -25.0), 20.0),
                    (windy(0.0, 0.0, -0.05, 4.0), 30.0),
                ],
                10.0,
            ),
        ]
    }

    #[test]
    #[ignore]
    fn dev_reference_accuracy() {
        // fast-path scenarios through the RK harness: the model is exact to ~1e-15 there
        let mut w = [0.0_f64; 4];
        for (_, p, u, v0) in scenarios() {
            for h in [1e-3, 1.0] {
                let (ev, ex, ee, eb) = drive_errors(&p, &vec![(u, 100.0)], v0, h);
                for (a, b) in w.iter_mut().zip([ev, ex, ee, eb]) {
                    *a = a.max(b);
                }
            }
        }
        eprintln!(
            "RK harness on the fast path: v {:.1e} x {:.1e} e {:.1e}",
            w[0], w[1], w[2]
        );
        // model self-consistency on the windy scenarios: h = 1e-3 vs h = 10 s
        let (mut sv, mut sx) = (0.0_f64, 0.0_f64);
        for (name, p, drive, v0) in windy_scenarios() {
            let run = |h: f64| {
                let mut s = at(v0);
                let mut out = vec![];
                for (u, dur) in &drive {
                    let n10 = (dur / 10.0).round() as usize;
                    for _ in 0..n10 {
                        for _ in 0..(10.0 / h).round() as usize {
                            s = advance(&p, u, s, h);
                        }
                        out.push(s);
                    }
                }
                out
            };
            let (a, b) = (run(1e-3), run(10.0));
            let vmax = a.iter().map(|s| s.v.abs()).fold(v0.abs(), f64::max);
            let xmax = a.iter().map(|s| s.x.abs()).fold(0.0, f64::max);
            for (x, y) in a.iter().zip(&b) {
                let ev = (x.v - y.v).abs() / y.v.abs().max(1e-3 * vmax);
                let ex = (x.x - y.x).abs() / y.x.abs().max(1e-3 * xmax);
                if ev > 1e-11 || ex > 1e-11 {
                    eprintln!("{name}: {x:?} vs {y:?}");
                }
                sv = sv.max(ev);
                sx = sx.max(ex);
            }
        }
        eprintln!("windy: 1 ms steps vs 10 s steps: v {sv:.1e} x {sx:.1e}");
    }

    #[test]
    fn windy_scenarios_match_the_reference_at_every_step_size() {
        let mut worst = [0.0_f64; 4];
        for (name, p, drive, v0) in windy_scenarios() {
            for h in [1e-3, 1e-2, 0.1, 1.0, 10.0] {
                let (ev, ex, ee, eb) = drive_errors(&p, &drive, v0, h);
                assert!(
                    ev < 1e-8 && ex < 1e-8 && ee < 1e-8 && eb < 1e-9,
                    "{name}, h = {h}: v {ev:e} x {ex:e} energy {ee:e} balance {eb:e}"
                );
                for (w, e) in worst.iter_mut().zip([ev, ex, ee, eb]) {
                    *w = w.max(e);
                }
            }
        }
        eprintln!(
            "windy scenarios vs RK45, h 1 ms..10 s: worst rel err v {:.1e}, x {:.1e}, \
             energy {:.1e}, balance/step {:.1e}",
            worst[0], worst[1], worst[2], worst[3]
        );
    }

    #[test]
    fn random_windy_drives_match_the_reference() {
        let mut rng = Rng(0xD1B5_4A32_D192_ED03);
        let mut worst = [0.0_f64; 4];
        let mut by_h = [[0.0_f64; 3]; 5];
        for _ in 0..16 {
            let p = Params {
                m: 800.0 + 2500.0 * rng.next(),
                cr: 0.02 * rng.next(),
                c_d: rng.zero_or(0.15, |r| 0.2 + 0.5 * r.next()),
                m_rot: rng.zero_or(0.3, |r| 150.0 * r.next()),
                f1: rng.zero_or(0.2, |r| 60.0 * r.next()),
                ..Params::default()
            };
            let mut drive = Vec::new();
            for _ in 0..5 {
                let u = windy(
                    rng.some(0.6, 3000.0),
                    rng.some(0.3, 6000.0),
                    0.24 * (rng.next() - 0.5),
                    40.0 * (rng.next() - 0.5),
                );
                drive.push((u, 10.0 * (1.0 + (3.0 * rng.next()).floor())));
            }
            let v0 = rng.zero_or(0.3, |r| 60.0 * (r.next() - 0.4));
            for (ih, h) in [1e-3, 1e-2, 0.1, 1.0, 10.0].into_iter().enumerate() {
                let (ev, ex, ee, eb) = drive_errors(&p, &drive, v0, h);
                for (w, e) in by_h[ih].iter_mut().zip([ev, ex, ee]) {
                    *w = w.max(e);
                }
                assert!(
                    ev < 1e-8 && ex < 1e-8 && ee < 1e-8 && eb < 1e-9,
                    "{p:?} {drive:?} v0 {v0}, h = {h}: v {ev:e} x {ex:e} energy {ee:e} \
                     balance {eb:e}"
                );
                for (w, e) in worst.iter_mut().zip([ev, ex, ee, eb]) {
                    *w = w.max(e);
                }
            }
        }
        eprintln!(
            "random windy drives vs RK45: worst rel err v {:.1e}, x {:.1e}, energy {:.1e}, \
             balance/step {:.1e}",
            worst[0], worst[1], worst[2], worst[3]
        );
        for (h, w) in [1e-3, 1e-2, 0.1, 1.0, 10.0].iter().zip(&by_h) {
            eprintln!(
                "  h = {h:>5}: v {:.1e}, x {:.1e}, energy {:.1e}",
                w[0], w[1], w[2]
            );
        }
    }

    /// The general path against the paper's model's path where both apply (no `F1`, no wind):
    /// two independent sets of formulas for the same solution.
    #[test]
    fn general_path_agrees_with_the_fast_path() {
        let mut rng = Rng(77);
        let (mut ev, mut ex, mut ee) = (0.0_f64, 0.0_f64, 0.0_f64);
        for _ in 0..100_000 {
            let p = Params {
                m: 300.0 + 5000.0 * rng.next(),
                cr: 0.03 * rng.next(),
                c_d: rng.zero_or(0.1, |r| r.next()),
                m_rot: rng.zero_or(0.5, |r| 200.0 * r.next()),
                ..Params::default()
            };
            let u = Inputs::still_air(
                rng.some(0.5, 5000.0),
                rng.some(0.3, 8000.0),
                rng.zero_or(0.3, |r| 0.6 * (r.next() - 0.5)),
            );
            let s0 = State {
                x: 0.0,
                v: rng.zero_or(0.2, |r| 120.0 * (r.next() - 0.5)),
            };
            let h = 10f64.powf(-4.0 + 6.0 * rng.next());
            let (a, ea) = step_fast::<true>(&p, &u, s0, h, p.inertial_mass());
            let (b, eb) = step_general::<true>(&p, &u, s0, h);
            let vs = a.v.abs().max(s0.v.abs()).max(1e-300);
            ev = ev.max((a.v - b.v).abs() / vs);
            ex = ex.max((a.x - b.x).abs() / a.x.abs().max(1e-300));
            let scale = ea.traction.abs() + ea.brake + ea.roll + ea.aero + ea.potential.abs();
            for (x, y) in flows(&ea).iter().zip(flows(&eb).iter()) {
                let d = (x - y).abs() / scale.max(1e-300);
                if d > 1e-11 {
                    eprintln!("{p:?} {u:?} {s0:?} {h}: {ea:?} vs {eb:?}");
                }
                ee = ee.max(d);
            }
        }
        eprintln!("general vs fast path: worst rel diff v {ev:.1e}, x {ex:.1e}, energy {ee:.1e}");
        assert!(
            ev < 1e-12 && ex < 1e-12 && ee < 1e-11,
            "v {ev:e} x {ex:e} e {ee:e}"
        );
    }

    #[test]
    fn one_step_may_cross_stop_and_restart() {
        // Uphill with a tailwind slower than the car: the air speed changes sign, the car stops
        // and rolls back (three segments in one step). Then uphill into a headwind: the car
        // stops, rolls back with the wind at its back and outruns it (three again).
        let p = Params {
            f1: 10.0,
            ..Params::default()
        };
        let cases = [
            (windy(0.0, 0.0, 0.12, -8.0), 20.0, 30.0),
            (windy(0.0, 0.0, 0.15, 6.0), 10.0, 40.0),
        ];
        for (u, v0, h) in cases {
            let one = advance(&p, &u, at(v0), h);
            let r = Reference::new(&p, &u).run(0.0, v0, [0.0; 6], &[h])[0];
            assert!(one.v * v0 < 0.0, "reversed within the step: {one:?}");
            assert!(
                rel(one.v, r.1) < 1e-10 && rel(one.x, r.0) < 1e-10,
                "{one:?} vs {r:?}"
            );
        }
    }

    #[test]
    fn wind_holds_or_breaks_away_by_static_friction() {
        let p = Params::default();
        let k = p.drag_k();
        let roll = p.cr * p.m * p.g;
        let w_edge = (roll / k).sqrt();
        let s0 = State { x: 5.0, v: 0.0 };
        // Just below the breakaway wind speed the car stays put, for any step.
        for w in [0.999 * w_edge, -0.999 * w_edge] {
            for h in [1e-9, 1e-3, 1.0, 1e5] {
                assert_eq!(advance(&p, &windy(0.0, 0.0, 0.0, w), s0, h), s0);
                let (s, e) = advance_with_energy(&p, &windy(0.0, 0.0, 0.0, w), s0, h);
                assert_eq!((s, e), (s0, Energy::default()));
            }
            let f = forces(&p, &windy(0.0, 0.0, 0.0, w), 0.0);
            assert_eq!(f.a, 0.0);
            assert!(
                (f.f_aero + f.f_roll + f.f_brake).abs() <= 1e-12 * roll,
                "{f:?}"
            );
            assert_eq!(f.f_brake, 0.0);
        }
        // Just above it, the wind pushes the car downwind.
        for w in [1.001 * w_edge, -1.001 * w_edge] {
            let s = advance(&p, &windy(0.0, 0.0, 0.0, w), s0, 1.0);
            assert!(s.v * w < 0.0 && (s.x - s0.x) * w < 0.0, "{w}: {s:?}");
        }
    }

    #[test]
    fn tiny_windy_steps_keep_relative_accuracy() {
        let p = Params::with_m_rot_and_f1(50.0, 20.0);
        let (k, me) = (p.drag_k(), p.m + p.m_rot);
        let roll = p.cr * p.m * p.g;
        let mut worst = 0.0_f64;
        for w in [-12.0, 9.0] {
            for h in [1e-12, 1e-10, 1e-8] {
                // From rest: v = a h (1 - c h/2), x = a h²/2 (1 - c h/3), the wind's force in a,
                // c = (F1 + 2 k |w|)/m_e the slope of the resistance at u = 0.
                let a = (2000.0 - roll - k * w * f64::abs(w)) / me;
                let c = (p.f1 + 2.0 * k * w.abs()) / me;
                let s = advance(&p, &windy(2000.0, 0.0, 0.0, w), at(0.0), h);
                worst = worst
                    .max(rel(s.v, a * h * (1.0 - 0.5 * c * h)))
                    .max(rel(s.x, 0.5 * a * h * h * (1.0 - c * h / 3.0)));
                // Crawling at 1 mm/s: x to second order.
                let v0 = 1e-3;
                let air = v0 + w;
                let a = -(3000.0 + roll + p.f1 * v0 + k * air * air.abs()) / me;
                let s = advance(&p, &windy(0.0, 3000.0, 0.0, w), at(v0), h);
                let e = rel(s.x, v0 * h + 0.5 * a * h * h);
                if e > 1e-13 {
                    eprintln!(
                        "crawl w {w} h {h:e}: x {:e} vs {:e}",
                        s.x,
                        v0 * h + 0.5 * a * h * h
                    );
                }
                worst = worst.max(e);
            }
        }
        eprintln!("tiny windy steps: worst rel err {worst:.1e}");
        assert!(worst < 1e-13, "{worst:e}");
    }

    /// Random inputs over a wide envelope with `F1`, `m_rot` and wind: everything finite,
    /// braking never reverses the car, held cars stay put.
    #[test]
    fn random_windy_extremes_stay_finite() {
        random_extremes(4242, true);
    }

    mod windy_composition {
        use super::*;
        use proptest::prelude::*;

        proptest! {
            #[test]
            fn windy_advance_composes(
                p in params(true),
                u in inputs(true),
                v0 in prop_oneof![Just(0.0), -60.0..60.0f64],
                h1 in step(),
                h2 in step(),
            ) {
                composes(&p, &u, v0, h1, h2, 1e-10, 1e-3)?;
            }
        }
    }

    /// Rough cost per step of the general path, release build: `cargo test --release --lib
    /// model::wind::tests::cost_windy -- --ignored --nocapture`.
    #[test]
    #[ignore]
    fn cost_windy() {
        let p = Params::with_m_rot_and_f1(60.0, 10.0);
        let cases = [
            ("cruise, headwind", windy(400.0, 0.0, 0.0, 5.0), 25.0),
            ("cruise, tailwind", windy(400.0, 0.0, 0.0, -5.0), 25.0),
            ("brake+stop", windy(0.0, 7000.0, 0.0, 3.0), 0.05),
            ("hill", windy(1000.0, 0.0, 0.05, 2.0), 10.0),
            ("held", windy(0.0, 1000.0, 0.0, 5.0), 0.0),
        ];
        time_steps(&p, &cases, 2_000_000);
    }
}
