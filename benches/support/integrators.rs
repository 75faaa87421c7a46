//! Fixed-step explicit Euler and classical RK4 of the same ODE the FMU integrates exactly,
//! written the way a plant model usually is: the right-hand side of Eq. 1 with the brake and
//! rolling resistance opposing the motion (`sgn(v)`), and nothing that knows about stops.
//!
//! ```text
//! m dv/dt = F_t - sgn(v) (F_b + Cr m g cos θ) - m g sin θ - k v|v|,   dx/dt = v
//! ```
//!
//! The scenario (`SCENARIO`): from rest, 2000 N of traction for 20 s, then 4000 N of brake for
//! 20 s. The car stops at about 28 s and the brake holds it. Neither integrator can stop: Euler
//! steps through `v = 0`, the sign flips, the brake pushes the car back, and the speed chatters
//! around zero with an amplitude of about `(F_b / m) h`; RK4's stages straddle zero and it
//! settles into a creep forward of the same order, brake fully on.

use vehicle_physics::{self as model, Inputs, Params, State};

/// A step of the integrated ODE.
pub type Stepper = fn(&Params, &Inputs, State, f64) -> State;

/// Length of each phase of the scenario, s.
pub const PHASE_S: f64 = 20.0;

/// The scenario's inputs in step `i` of size `h`: traction for the first [`PHASE_S`], then brake.
#[inline]
pub fn scenario_inputs(i: usize, h: f64) -> Inputs {
    let switch = (PHASE_S / h).round() as usize;
    if i < switch {
        Inputs {
            f_traction: 2000.0,
            f_brake: 0.0,
            theta: 0.0,
            v_wind: 0.0,
        }
    } else {
        Inputs {
            f_traction: 0.0,
            f_brake: 4000.0,
            theta: 0.0,
            v_wind: 0.0,
        }
    }
}

/// `sgn` with `sgn(0) = 0`: at rest the opposing forces are not applied (the usual naive model).
#[inline]
fn sgn0(v: f64) -> f64 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// `dv/dt` of the ODE above.
#[inline]
pub fn accel(p: &Params, u: &Inputs, v: f64) -> f64 {
    let (sin, cos) = u.theta.sin_cos();
    let mg = p.m * p.g;
    let resist = u.f_brake + p.cr * mg * cos;
    (u.f_traction - sgn0(v) * resist - mg * sin - p.drag_k() * v * v.abs()) / p.m
}

/// One explicit Euler step.
#[inline]
pub fn euler(p: &Params, u: &Inputs, s: State, h: f64) -> State {
    State {
        x: s.x + h * s.v,
        v: s.v + h * accel(p, u, s.v),
    }
}

/// One classical fourth-order Runge-Kutta step.
#[inline]
pub fn rk4(p: &Params, u: &Inputs, s: State, h: f64) -> State {
    let k1 = accel(p, u, s.v);
    let v2 = s.v + 0.5 * h * k1;
    let k2 = accel(p, u, v2);
    let v3 = s.v + 0.5 * h * k2;
    let k3 = accel(p, u, v3);
    let v4 = s.v + h * k3;
    let k4 = accel(p, u, v4);
    State {
        x: s.x + h / 6.0 * (s.v + 2.0 * v2 + 2.0 * v3 + v4),
        v: s.v + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4),
    }
}

/// The FMU's exact step.
#[inline]
pub fn exact(p: &Params, u: &Inputs, s: State, h: f64) -> State {
    model::advance(p, u, s, h)
}

pub const METHODS: [(&str, Stepper); 3] = [("exact", exact), ("rk4", rk4), ("euler", euler)];
pub const STEPS: [f64; 3] = [0.01, 0.1, 1.0];

/// Runs the whole scenario (2 x [`PHASE_S`]) with steps of `h`; returns the final state.
#[inline]
pub fn run(step: Stepper, p: &Params, h: f64) -> State {
    let n = (2.0 * PHASE_S / h).round() as usize;
    let mut s = State::default();
    for i in 0..n {
        s = step(p, &scenario_inputs(i, h), s, h);
    }
    s
}

/// The reference: the exact step with 1 ms sub-steps, so that the `exact` rows measure the
/// closed form's step independence instead of comparing it with itself.
const REF_H: f64 = 1e-3;

#[inline]
fn reference(p: &Params, u: &Inputs, mut s: State, h: f64) -> State {
    let sub = (h / REF_H).round() as usize;
    for _ in 0..sub {
        s = exact(p, u, s, REF_H);
    }
    s
}

/// Errors of one method at one step size against the reference at the same points.
#[derive(Clone, Copy, Debug)]
pub struct Accuracy {
    /// `|v - v_ref|` at the end of the traction phase, m/s. From rest: the right-hand side
    /// jumps at `v = 0` (the opposing forces switch on), which costs RK4 its order.
    pub v_err_accel: f64,
    /// The same, starting the traction phase at 10 m/s instead: a smooth right-hand side, where
    /// RK4 shows its fourth order.
    pub v_err_smooth: f64,
    /// Largest `|v - v_ref|` over the whole run, m/s.
    pub v_err_max: f64,
    /// `|x - x_ref|` at the end, m.
    pub x_err_end: f64,
    /// Lowest speed reached, m/s (negative: the brake drove the car backwards).
    pub v_min: f64,
    /// `|v|` at the end (exactly 0 for the real car, held by the brake), m/s.
    pub v_end: f64,
}

pub fn accuracy(step: Stepper, p: &Params, h: f64) -> Accuracy {
    let n = (2.0 * PHASE_S / h).round() as usize;
    let switch = (PHASE_S / h).round() as usize;
    let (mut s, mut e) = (State::default(), State::default());
    let mut acc = Accuracy {
        v_err_accel: 0.0,
        v_err_smooth: 0.0,
        v_err_max: 0.0,
        x_err_end: 0.0,
        v_min: 0.0,
        v_end: 0.0,
    };
    for i in 0..n {
        let u = scenario_inputs(i, h);
        s = step(p, &u, s, h);
        e = reference(p, &u, e, h);
        acc.v_err_max = acc.v_err_max.max((s.v - e.v).abs());
        acc.v_min = acc.v_min.min(s.v);
        if i + 1 == switch {
            acc.v_err_accel = (s.v - e.v).abs();
        }
    }
    acc.x_err_end = (s.x - e.x).abs();
    acc.v_end = s.v.abs();
    let start = State { x: 0.0, v: 10.0 };
    let (mut s, mut e) = (start, start);
    for i in 0..switch {
        let u = scenario_inputs(i, h);
        s = step(p, &u, s, h);
        e = reference(p, &u, e, h);
    }
    acc.v_err_smooth = (s.v - e.v).abs();
    acc
}
