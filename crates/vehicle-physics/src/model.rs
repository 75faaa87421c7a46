//! The vehicle body of the paper (Eq. 1 to 4, Table 1) as pure physics.
//!
//! Nothing here knows about FMI: the exported C API and the verification both call
//! [`advance`] and [`forces`].
//!
//! ```text
//! m dv/dt = F_traction - F_brake - m g sin(theta) - Cr m g cos(theta) - 1/2 rho_a C_d A_f v|v|
//! ```
//!
//! Inputs are held constant over a step, and the step is integrated exactly in closed form.
//!
//! # The solution used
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
//! a Riccati equation with a closed-form solution. With `beta = k/m`, `gamma = sqrt(|f| k)/m`,
//! `w = sqrt(|f|/k)`, `r = u0/w` and `tau = gamma t`:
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
//!
//! The transcendental functions come from the pure-Rust `libm` crate, not the platform's C
//! library, so the FMU's binaries for every platform give bit-identical results (glibc and
//! MinGW's msvcrt differ in the last bits of `expm1`, `atan`, `log1p`).

use crate::road_load::RoadLoad;

/// The vehicle's parameters (Table 1 of the paper), SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params {
    /// Mass, kg.
    pub m: f64,
    /// Gravitational acceleration, m/s².
    pub g: f64,
    /// Rolling resistance coefficient, 1. The paper prints 0.31, which cannot move the car
    /// (F_roll = 4.6 kN > 2.5 kN peak traction); 0.013 is a normal tyre value.
    pub cr: f64,
    /// Air density, kg/m³.
    pub rho_a: f64,
    /// Frontal area, m².
    pub a_f: f64,
    /// Drag coefficient, 1.
    pub c_d: f64,
}

impl Default for Params {
    /// Table 1 of the paper, with `Cr = 0.013` instead of the printed 0.31.
    fn default() -> Self {
        Params {
            m: 1524.0,
            g: 9.81,
            cr: 0.013,
            rho_a: 1.202,
            a_f: 2.26,
            c_d: 0.31,
        }
    }
}

impl Params {
    /// The parameters' names as Table 1 writes them, which the FMU's variables carry too, in the
    /// order of [`Params::to_array`]. This is the one table from a name to a field: the FMU
    /// binding, verify's parameter read-back and `linearize --set` all go through it.
    pub const NAMES: [&'static str; 6] = ["m", "g", "Cr", "rho_a", "A_f", "C_d"];

    /// The fields in the order of [`Params::NAMES`].
    pub fn to_array(&self) -> [f64; 6] {
        [self.m, self.g, self.cr, self.rho_a, self.a_f, self.c_d]
    }

    /// The parameters from values in the order of [`Params::NAMES`].
    pub fn from_array([m, g, cr, rho_a, a_f, c_d]: [f64; 6]) -> Params {
        Params {
            m,
            g,
            cr,
            rho_a,
            a_f,
            c_d,
        }
    }

    /// The field called `name` (one of [`Params::NAMES`]).
    pub fn get_mut(&mut self, name: &str) -> Option<&mut f64> {
        let i = Params::NAMES.iter().position(|n| *n == name)?;
        let fields = [
            &mut self.m,
            &mut self.g,
            &mut self.cr,
            &mut self.rho_a,
            &mut self.a_f,
            &mut self.c_d,
        ];
        fields.into_iter().nth(i)
    }
}

/// A parameter that [`Params::check`] refuses: which one, its value, and what it must satisfy.
///
/// It carries the name and value so that the FMU can log a message the user can act on
/// ("C_d = -0.3: must be >= 0 and finite") instead of a bare error status.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamError {
    /// The parameter's name as in the model description (`m`, `g`, `Cr`, `rho_a`, `A_f`, `C_d`),
    /// or a derived quantity (`m*g`, `Cr*m*g`, `drag_k`) when each factor is fine but the product
    /// overflows.
    pub name: &'static str,
    /// The refused value.
    pub value: f64,
    /// The condition it violates, in words.
    pub requirement: &'static str,
}

impl std::fmt::Display for ParamError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "parameter {} = {}: must be {}",
            self.name, self.value, self.requirement
        )
    }
}

impl std::error::Error for ParamError {}

impl Params {
    /// The drag constant `k = 1/2 rho_a C_d A_f` (kg/m) of Eq. 4, `F_aero = k v²`.
    ///
    /// One product instead of three factors: it is all the dynamics needs, and `C_d = 0` or
    /// `rho_a = 0` both simply give `k = 0` (no drag, linear motion).
    #[inline]
    pub fn drag_k(&self) -> f64 {
        0.5 * self.rho_a * self.c_d * self.a_f
    }

    /// Refuses parameters for which the model is not physical or the arithmetic could overflow:
    /// `m > 0`, `g, Cr, rho_a, A_f, C_d >= 0`, all finite, and the derived `m g`, `Cr m g` and
    /// `k` finite.
    ///
    /// [`advance`] and [`forces`] never panic whatever they are given, but their results only mean
    /// something for parameters that pass this check; the FMU checks once, when parameters are
    /// set, so that the hot path does not.
    pub fn check(&self) -> Result<(), ParamError> {
        const NONNEG: &str = ">= 0 and finite";
        let positive = |name, value: f64| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(ParamError {
                    name,
                    value,
                    requirement: "> 0 and finite",
                })
            }
        };
        let nonneg = |name, value: f64| {
            if value.is_finite() && value >= 0.0 {
                Ok(())
            } else {
                Err(ParamError {
                    name,
                    value,
                    requirement: NONNEG,
                })
            }
        };
        positive("m", self.m)?;
        nonneg("g", self.g)?;
        nonneg("Cr", self.cr)?;
        nonneg("rho_a", self.rho_a)?;
        nonneg("A_f", self.a_f)?;
        nonneg("C_d", self.c_d)?;
        nonneg("m*g", self.m * self.g)?;
        nonneg("Cr*m*g", self.cr * self.m * self.g)?;
        nonneg("drag_k", self.drag_k())
    }
}

/// Inputs, held constant over a step.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Inputs {
    /// Traction force at the wheels, N, >= 0.
    pub f_traction: f64,
    /// Brake force magnitude, N, >= 0. Opposes motion; static friction at standstill.
    pub f_brake: f64,
    /// Road slope angle, rad, positive uphill.
    pub theta: f64,
}

/// The state: position and speed.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct State {
    /// Distance travelled (signed), m.
    pub x: f64,
    /// Speed (signed: negative when rolling back), m/s.
    pub v: f64,
}

/// The forces of Eq. 1 to 4 at one instant, for the FMU's outputs.
///
/// Sign convention: every force is signed as it acts on the car along its forward axis (`+x`),
/// so that `m a = F_traction + f_aero + f_roll + f_slope + f_brake` while the car moves. A
/// resistive force is therefore negative when the car moves forward and positive when it rolls
/// back; `f_slope` is negative uphill whatever the motion.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Forces {
    /// Acceleration `dv/dt`, m/s². Zero while static friction holds the car.
    pub a: f64,
    /// Aerodynamic drag `-k v|v|`, N (Eq. 4).
    pub f_aero: f64,
    /// Rolling resistance, N (Eq. 3): `-sgn(v) Cr m g cos(theta)` while moving; at standstill the
    /// share of the holding force it provides.
    pub f_roll: f64,
    /// Slope force `-m g sin(theta)`, N (Eq. 2).
    pub f_slope: f64,
    /// Brake force, N: `-sgn(v) F_b` while moving; at standstill the share of the holding force
    /// it provides (zero when rolling resistance alone holds the car).
    pub f_brake: f64,
}

/// The energy flows over one step, J, each the closed-form integral of its power.
///
/// They balance by the work-energy theorem: `traction - brake - roll - aero - potential` equals
/// the kinetic energy change `1/2 m (v1² - v0²)` (see [`Energy::net`]). None of them is computed
/// as the residual of the others, so the balance is a real check of the solution, and an FMU can
/// report where the energy went.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Energy {
    /// Traction work `∫ F_t v dt` (signed: negative if the car rolls back against traction).
    pub traction: f64,
    /// Brake loss `∫ F_b |v| dt`, >= 0 (nothing is lost while the brake holds the car still).
    pub brake: f64,
    /// Rolling loss `∫ Cr m g cos(theta) |v| dt`, >= 0.
    pub roll: f64,
    /// Aerodynamic loss `∫ k |v|³ dt`, >= 0.
    pub aero: f64,
    /// Potential energy change `m g sin(theta) Δx` (positive when climbing).
    pub potential: f64,
}

impl Energy {
    /// `traction - brake - roll - aero - potential`: by the work-energy theorem this is the
    /// kinetic energy change over the step(s), which makes it the check that the terms add up.
    pub fn net(&self) -> f64 {
        self.traction - self.brake - self.roll - self.aero - self.potential
    }
}

impl core::ops::AddAssign for Energy {
    /// Accumulates the flows of consecutive steps (all terms are additive over time).
    fn add_assign(&mut self, o: Energy) {
        self.traction += o.traction;
        self.brake += o.brake;
        self.roll += o.roll;
        self.aero += o.aero;
        self.potential += o.potential;
    }
}

/// The force constants of one step, shared by [`forces`] and [`advance`] so both read the inputs
/// the same way.
struct Setup {
    /// Driving force `D = F_t - m g sin(theta)`, N, signed along `+x`.
    d: f64,
    /// Gravity's pull down the road, `m g sin(theta)`, N: positive uphill, where it acts along `-x`.
    slope: f64,
    /// Rolling resistance magnitude `Cr m g max(cos(theta), 0)`, N, >= 0.
    roll: f64,
    /// Brake magnitude, N, >= 0.
    brake: f64,
    /// `R = brake + roll`, the force that opposes motion or holds the car.
    resist: f64,
    /// Drag constant `k`, kg/m.
    k: f64,
}

impl Setup {
    #[inline]
    fn new(p: &Params, u: &Inputs) -> Setup {
        let rl = RoadLoad::new(p, u.theta);
        // Inputs are validated by the caller; clamping keeps a negative brake from turning into
        // a propulsive force (which would break "braking never reverses").
        let brake = u.f_brake.max(0.0);
        Setup {
            d: u.f_traction - rl.slope_n,
            slope: rl.slope_n,
            roll: rl.roll_n,
            brake,
            resist: brake + rl.roll_n,
            k: rl.drag_k,
        }
    }
}

/// Instantaneous forces and acceleration at speed `v` with inputs `u`, for the FMU's outputs.
///
/// Signs as documented on [`Forces`]: along `+x`, as they act on the car. While moving,
/// `a = (F_t + f_aero + f_roll + f_slope + f_brake) / m`. At standstill (`v == 0`):
///
/// - held (`|D| <= R`): `a = 0`, and `f_roll + f_brake = -D` is the static friction actually
///   needed to hold the car, rolling resistance first (up to `Cr m g cos(theta)`), the brake for
///   the rest, so that a parked car on a level road shows no brake force;
/// - not held: the car starts in the direction of `D`, with the full kinetic brake and rolling
///   forces against that direction, and `a = sgn(D) (|D| - R) / m`.
pub fn forces(p: &Params, u: &Inputs, v: f64) -> Forces {
    let c = Setup::new(p, u);
    let f_slope = -c.slope;
    if v == 0.0 {
        if c.d.abs() <= c.resist {
            // min/max rather than clamp: no panic even for unchecked (negative) parameters.
            let by_roll = c.d.max(-c.roll).min(c.roll);
            Forces {
                a: 0.0,
                f_aero: 0.0,
                f_roll: -by_roll,
                f_slope,
                f_brake: -(c.d - by_roll),
            }
        } else {
            let sg = c.d.signum();
            Forces {
                a: sg * (c.d.abs() - c.resist) / p.m,
                f_aero: 0.0,
                f_roll: -sg * c.roll,
                f_slope,
                f_brake: -sg * c.brake,
            }
        }
    } else {
        let sg = v.signum();
        let f_aero = -c.k * v * v.abs();
        Forces {
            a: (c.d - sg * c.resist + f_aero) / p.m,
            f_aero,
            f_roll: -sg * c.roll,
            f_slope,
            f_brake: -sg * c.brake,
        }
    }
}

/// Partial derivatives of [`forces`] with respect to the inputs `(F_traction, F_brake, theta)`,
/// each field one row `[d/dF_t, d/dF_b, d/dtheta]`, and of the acceleration with respect to
/// the speed (`da_dv`).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ForcesJacobian {
    pub a: [f64; 3],
    pub f_aero: [f64; 3],
    pub f_roll: [f64; 3],
    pub f_slope: [f64; 3],
    pub f_brake: [f64; 3],
    /// `da/dv`, 1/s: `-2 k |v| / m` while moving, 0 while held.
    pub da_dv: f64,
}

/// The exact Jacobian of [`forces`] at `(u, v)`, branch by branch, or `None` where `forces` is
/// not differentiable: at standstill on the edge of static friction (`|D| = R`, the car just
/// held or just breaking away) or where the holding force passes from rolling resistance to the
/// brake (`|D| = Cr m g cos(theta)`). Away from standstill the model is smooth in the inputs
/// (for `|theta| < pi/2`); `da/dv` at `v = 0` while moving off is taken as its limit, 0.
pub fn forces_jacobian(p: &Params, u: &Inputs, v: f64) -> Option<ForcesJacobian> {
    let c = Setup::new(p, u);
    let (sin, cos) = (libm::sin(u.theta), libm::cos(u.theta));
    let mg = p.m * p.g;
    // d/d(F_t, F_b, theta) of the driving force D, the slope force, rolling resistance, R.
    let d_slope = [0.0, 0.0, mg * cos];
    let d_roll = if cos > 0.0 {
        [0.0, 0.0, -p.cr * mg * sin]
    } else {
        [0.0; 3]
    };
    let d_d = [1.0, 0.0, -d_slope[2]];
    let d_brake = [0.0, 1.0, 0.0];
    let d_resist = [0.0, 1.0, d_roll[2]];
    let lin = |a: f64, x: [f64; 3], b: f64, y: [f64; 3]| {
        [
            a * x[0] + b * y[0],
            a * x[1] + b * y[1],
            a * x[2] + b * y[2],
        ]
    };
    let f_slope = lin(-1.0, d_slope, 0.0, d_slope);
    let moving = |sg: f64, da_dv: f64| ForcesJacobian {
        a: lin(1.0 / p.m, d_d, -sg / p.m, d_resist),
        f_aero: [0.0; 3],
        f_roll: lin(-sg, d_roll, 0.0, d_roll),
        f_slope,
        f_brake: lin(-sg, d_brake, 0.0, d_brake),
        da_dv,
    };
    if v != 0.0 {
        return Some(moving(v.signum(), -2.0 * c.k * v.abs() / p.m));
    }
    if c.d.abs() > c.resist {
        return Some(moving(c.d.signum(), 0.0));
    }
    if c.d.abs() == c.resist || c.d.abs() == c.roll {
        return None;
    }
    // Held: rolling resistance supplies the hold up to its kinetic value, the brake the rest.
    let d_by_roll = if c.d.abs() < c.roll {
        d_d
    } else {
        lin(c.d.signum(), d_roll, 0.0, d_roll)
    };
    Some(ForcesJacobian {
        a: [0.0; 3],
        f_aero: [0.0; 3],
        f_roll: lin(-1.0, d_by_roll, 0.0, d_by_roll),
        f_slope,
        f_brake: lin(-1.0, d_d, 1.0, d_by_roll),
        da_dv: 0.0,
    })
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
    step::<false>(p, u, s, h).0
}

/// [`advance`], plus the energy flows of the step, each in closed form.
///
/// A separate function so that plain stepping does not pay for the extra transcendental
/// functions; both share one implementation, so the states they return are identical.
pub fn advance_with_energy(p: &Params, u: &Inputs, s: State, h: f64) -> (State, Energy) {
    step::<true>(p, u, s, h)
}

/// The step: at most one motion segment up to a stop, the standstill rule, and one more motion
/// segment (see the module documentation for why there can be no more). `ENERGY` is a
/// compile-time switch so that [`advance`] contains no energy code.
#[inline(always)]
fn step<const ENERGY: bool>(p: &Params, u: &Inputs, s: State, h: f64) -> (State, Energy) {
    let mut e = Energy::default();
    if h.is_nan() || h <= 0.0 {
        return (s, e);
    }
    let c = Setup::new(p, u);
    let m = p.m;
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

impl Energy {
    /// Books one motion segment: distance `y` in direction `sigma` with net force `f` along the
    /// motion, from speed `u0`. Brake, roll, traction and slope forces are constant over it, so
    /// their work is force times distance; only drag needs [`aero_loss`].
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn add_segment(&mut self, c: &Setup, f_t: f64, m: f64, sigma: f64, f: f64, u0: f64, y: f64) {
        self.traction += f_t * sigma * y;
        self.brake += c.brake * y;
        self.roll += c.roll * y;
        self.potential += c.slope * sigma * y;
        self.aero += aero_loss(m, c.k, f, u0, y);
    }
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

/// Aerodynamic loss `∫ k u³ dt` of a segment that covers distance `y` from speed `u0` with net
/// force `f` along the motion.
///
/// Since `∫ k u³ dt = ∫ k u² dy` and in terms of distance the motion is linear in `u²`,
/// `u²(y) = w² + (u0² - w²) e^{-2 beta y}` (`w² = f/k`, either sign), the integral is
///
/// ```text
/// E_aero = y (k u0² phi1(-2 beta y) + f psi(-2 beta y)),
/// phi1(x) = (e^x - 1)/x,  psi(x) = 1 - phi1(x),
/// ```
///
/// a closed form in the distance alone: it does not use the end speed, so the energy balance
/// `f y - E_aero = 1/2 m (u² - u0²)` checks the speed formula against the distance formula. It
/// has no `1/k` or `1/f`, so drag-free (`k = 0`: zero) and force-free (`f = 0`) segments need
/// no special case.
#[inline]
fn aero_loss(m: f64, k: f64, f: f64, u0: f64, y: f64) -> f64 {
    if k == 0.0 || y == 0.0 {
        return 0.0;
    }
    let x = -2.0 * (k / m) * y;
    (y * (k * u0 * u0 * expm1_over(x) + f * one_minus_expm1_over(x))).max(0.0)
}

/// `ln(1 + q) / q` for `q >= 0`, with its limit 1 at `q = 0`.
#[inline]
fn ln_1p_over(q: f64) -> f64 {
    if q == 0.0 { 1.0 } else { libm::log1p(q) / q }
}

/// `atan(q) / q` for `q >= 0`, with its limit 1 at `q = 0`.
#[inline]
fn atan_over(q: f64) -> f64 {
    if q == 0.0 { 1.0 } else { libm::atan(q) / q }
}

/// `(e^x - 1) / x` with its limit 1 at `x = 0`.
#[inline]
fn expm1_over(x: f64) -> f64 {
    if x == 0.0 { 1.0 } else { libm::expm1(x) / x }
}

/// `1 - (e^x - 1)/x` for `x <= 0`, accurate near 0 where it is about `-x/2` and the direct
/// formula would cancel: a Taylor polynomial for `|x| <= 1/4` (truncation below 1e-18
/// relative), the direct formula beyond (at most 3 bits lost).
#[inline]
fn one_minus_expm1_over(x: f64) -> f64 {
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
mod params_names_tests {
    use super::Params;

    #[test]
    fn names_fields_and_arrays_agree() {
        let p = Params::from_array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        assert_eq!(
            (p.m, p.g, p.cr, p.rho_a, p.a_f, p.c_d),
            (1.0, 2.0, 3.0, 4.0, 5.0, 6.0)
        );
        assert_eq!(p.to_array(), [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        let mut q = p;
        for (k, name) in Params::NAMES.iter().enumerate() {
            *q.get_mut(name).unwrap() = -(k as f64);
        }
        assert_eq!(q.to_array(), [0.0, -1.0, -2.0, -3.0, -4.0, -5.0]);
        assert_eq!(q.get_mut("cr"), None, "names are case-sensitive, as in FMI");
    }
}

#[cfg(test)]
mod tests {

    //! Every expected value here is written out independently of the implementation (plain
    //! `tanh`, `cosh`, `atan`, ... of the textbook solutions), never by calling the module's
    //! helpers.
    use super::*;

    /// Central finite differences of `forces` against `forces_jacobian`, moving and held.
    #[test]
    fn forces_jacobian_matches_finite_differences() {
        let p = Params::default();
        let cases = [
            (
                Inputs {
                    f_traction: 800.0,
                    f_brake: 50.0,
                    theta: 0.0,
                },
                20.0,
            ),
            (
                Inputs {
                    f_traction: 300.0,
                    f_brake: 500.0,
                    theta: 0.05,
                },
                3.0,
            ),
            (
                Inputs {
                    f_traction: 0.0,
                    f_brake: 200.0,
                    theta: -0.1,
                },
                -2.0,
            ),
            (
                Inputs {
                    f_traction: 100.0,
                    f_brake: 0.0,
                    theta: 0.0,
                },
                0.0,
            ), // held by roll
            (
                Inputs {
                    f_traction: 0.0,
                    f_brake: 3000.0,
                    theta: 0.1,
                },
                0.0,
            ), // held by brake
            (
                Inputs {
                    f_traction: 4000.0,
                    f_brake: 100.0,
                    theta: 0.02,
                },
                0.0,
            ), // moving off
        ];
        for (u, v) in cases {
            let j = forces_jacobian(&p, &u, v).expect("differentiable here");
            let steps = [1e-3, 1e-3, 1e-7];
            for (col, h) in steps.into_iter().enumerate() {
                let mut up = u;
                let mut dn = u;
                match col {
                    0 => {
                        up.f_traction += h;
                        dn.f_traction -= h;
                    }
                    1 => {
                        up.f_brake += h;
                        dn.f_brake -= h;
                    }
                    _ => {
                        up.theta += h;
                        dn.theta -= h;
                    }
                }
                let (fu, fd) = (forces(&p, &up, v), forces(&p, &dn, v));
                for (name, got, hi, lo) in [
                    ("a", j.a[col], fu.a, fd.a),
                    ("f_aero", j.f_aero[col], fu.f_aero, fd.f_aero),
                    ("f_roll", j.f_roll[col], fu.f_roll, fd.f_roll),
                    ("f_slope", j.f_slope[col], fu.f_slope, fd.f_slope),
                    ("f_brake", j.f_brake[col], fu.f_brake, fd.f_brake),
                ] {
                    let fd = (hi - lo) / (2.0 * h);
                    assert!(
                        (got - fd).abs() <= 1e-6 * fd.abs().max(1e-3),
                        "{name} column {col} at {u:?}, v = {v}: {got} vs FD {fd}"
                    );
                }
            }
            if v != 0.0 {
                let h = 1e-6 * v.abs();
                let fd = (forces(&p, &u, v + h).a - forces(&p, &u, v - h).a) / (2.0 * h);
                assert!(
                    (j.da_dv - fd).abs() <= 1e-6 * fd.abs(),
                    "da/dv {} vs {fd}",
                    j.da_dv
                );
            }
        }
    }

    #[test]
    fn forces_jacobian_refuses_the_edge_of_static_friction() {
        let p = Params::default();
        let roll = p.cr * p.m * p.g;
        let edge = Inputs {
            f_traction: roll + 100.0,
            f_brake: 100.0,
            theta: 0.0,
        };
        assert_eq!(forces_jacobian(&p, &edge, 0.0), None);
        let handover = Inputs {
            f_traction: roll,
            f_brake: 100.0,
            theta: 0.0,
        };
        assert_eq!(forces_jacobian(&p, &handover, 0.0), None);
    }
    use std::f64::consts::{FRAC_PI_2, LN_2};

    /// Relative difference, with `b` the reference; exact zeros compare as 0.
    fn rel(a: f64, b: f64) -> f64 {
        if a == b {
            0.0
        } else {
            (a - b).abs() / b.abs().max(a.abs())
        }
    }

    fn inputs(f_traction: f64, f_brake: f64, theta: f64) -> Inputs {
        Inputs {
            f_traction,
            f_brake,
            theta,
        }
    }

    fn at(v: f64) -> State {
        State { x: 0.0, v }
    }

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

    /// Runs `n` steps of `h`.
    fn steps(p: &Params, u: &Inputs, mut s: State, h: f64, n: usize) -> State {
        for _ in 0..n {
            s = advance(p, u, s, h);
        }
        s
    }

    #[test]
    fn accelerates_from_rest_toward_terminal_speed() {
        let p = Params::default();
        let u = inputs(2000.0, 0.0, 0.0);
        let f = 2000.0 - p.cr * p.m * p.g;
        let (alpha, beta) = (f / p.m, p.drag_k() / p.m);
        let v_t = (f / p.drag_k()).sqrt();
        let (mut ev, mut ex) = (0.0_f64, 0.0_f64);
        for t in [
            1e-12, 1e-9, 1e-6, 1e-3, 0.1, 1.0, 10.0, 60.0, 300.0, 1e3, 1e4, 1e6,
        ] {
            let tau = t * (alpha * beta).sqrt();
            let s = advance(&p, &u, at(0.0), t);
            ev = ev.max(rel(s.v, v_t * tau.tanh()));
            ex = ex.max(rel(s.x, ln_cosh(tau) / beta));
        }
        eprintln!("accelerate from rest: worst rel err v {ev:.1e}, x {ex:.1e}");
        assert!(ev < 1e-14 && ex < 1e-14, "v {ev:e} x {ex:e}");
        // At 1e6 s it is at the terminal speed, to the last bit or so.
        assert!(rel(advance(&p, &u, at(0.0), 1e6).v, v_t) < 1e-15);
    }

    #[test]
    fn coasts_down_on_drag_alone() {
        let p = Params {
            cr: 0.0,
            ..Params::default()
        };
        let u = inputs(0.0, 0.0, 0.0);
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
            let u = inputs(0.0, f_b, theta);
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
            inputs(0.0, 1.000001 * (pull - roll), theta),
            inputs(0.0, 1.000001 * (pull + roll), -theta),
            inputs(500.0, 7460.0, theta),
            inputs(0.0, 0.0, 0.5 * p.cr), // rolling resistance alone holds on a gentle slope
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
        let u = inputs(0.0, 500.0, theta);
        let f = p.m * p.g * theta.sin() - 500.0 - p.cr * p.m * p.g * theta.cos();
        let (alpha, beta) = (f / p.m, p.drag_k() / p.m);
        let v_t = (alpha / beta).sqrt();
        let (mut ev, mut ex) = (0.0_f64, 0.0_f64);
        for t in [1e-9, 0.5, 5.0, 50.0, 500.0] {
            let tau = t * (alpha * beta).sqrt();
            let s = advance(&p, &u, at(0.0), t);
            assert!(s.v < 0.0);
            ev = ev.max(rel(s.v, -v_t * tau.tanh()));
            ex = ex.max(rel(s.x, -ln_cosh(tau) / beta));
        }
        eprintln!("roll back from rest: worst rel err v {ev:.1e}, x {ex:.1e}");
        assert!(ev < 1e-14 && ex < 1e-14, "v {ev:e} x {ex:e}");
    }

    #[test]
    fn climbs_stops_and_rolls_back() {
        let p = Params::default();
        let theta: f64 = 0.15;
        let u = inputs(0.0, 0.0, theta);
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

    /// The scenarios shared by the step-size and energy tests: (name, params, inputs, v0).
    fn scenarios() -> Vec<(&'static str, Params, Inputs, f64)> {
        let p = Params::default();
        let no_drag = Params { c_d: 0.0, ..p };
        vec![
            ("accelerate from rest", p, inputs(2000.0, 0.0, 0.0), 0.0),
            ("coast at speed", p, inputs(0.0, 0.0, 0.0), 40.0),
            ("brake to a stop, hold", p, inputs(0.0, 3000.0, 0.0), 30.0),
            ("climb, stop, roll back", p, inputs(0.0, 0.0, 0.15), 15.0),
            ("downhill above terminal", p, inputs(0.0, 0.0, -0.1), 60.0),
            ("reverse, stop, drive", p, inputs(1500.0, 0.0, 0.0), -20.0),
            (
                "no drag, brake uphill",
                no_drag,
                inputs(0.0, 800.0, 0.05),
                25.0,
            ),
        ]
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

    /// A deterministic pseudo-random sequence (xorshift64*), uniform in [0, 1).
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// Energy balance error of one step, relative to the energy flows, beyond the rounding of
    /// the kinetic energy itself: `v` is stored to 1/2 ulp, so `1/2 m (v1² - v0²)` cannot be
    /// known better than about `m v² eps` however exact the flows are.
    fn step_balance(m: f64, s0: State, s1: State, e: &Energy) -> f64 {
        let dke = 0.5 * m * (s1.v - s0.v) * (s1.v + s0.v);
        let vmax = s0.v.abs().max(s1.v.abs());
        let scale = e.traction.abs() + e.brake + e.roll + e.aero + e.potential.abs();
        let floor = 2.0 * m * vmax * vmax * f64::EPSILON;
        let excess = ((e.net() - dke).abs() - floor).max(0.0);
        if excess == 0.0 { 0.0 } else { excess / scale }
    }

    #[test]
    fn energy_balances_over_long_runs() {
        let mut worst_step = 0.0_f64;
        let mut worst_run = 0.0_f64;
        // The fixed scenarios, 1000 s in 1 s steps.
        for (name, p, u, v0) in scenarios() {
            let mut s = at(v0);
            let mut total = Energy::default();
            for _ in 0..1000 {
                let (s1, e) = advance_with_energy(&p, &u, s, 1.0);
                worst_step = worst_step.max(step_balance(p.m, s, s1, &e));
                total += e;
                s = s1;
            }
            let dke = 0.5 * p.m * (s.v * s.v - v0 * v0);
            let scale = total.traction.abs()
                + total.brake
                + total.roll
                + total.aero
                + total.potential.abs();
            let err = (total.net() - dke).abs() / scale;
            assert!(err < 1e-9, "{name}: {total:?}, dKE {dke}");
            worst_run = worst_run.max(err);
        }
        // A random drive: piecewise constant inputs and step sizes, stops, hills, reversals.
        let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
        for p in [
            Params::default(),
            Params {
                c_d: 0.0,
                ..Params::default()
            },
        ] {
            let mut s = at(0.0);
            let mut total = Energy::default();
            for _ in 0..50_000 {
                let u = inputs(
                    if rng.next() < 0.5 {
                        2500.0 * rng.next()
                    } else {
                        0.0
                    },
                    if rng.next() < 0.3 {
                        7460.0 * rng.next()
                    } else {
                        0.0
                    },
                    0.2 * (rng.next() - 0.5),
                );
                let h = 10f64.powf(-3.0 + 4.0 * rng.next());
                let (s1, e) = advance_with_energy(&p, &u, s, h);
                worst_step = worst_step.max(step_balance(p.m, s, s1, &e));
                total += e;
                s = s1;
            }
            let dke = 0.5 * p.m * s.v * s.v;
            let scale = total.traction.abs()
                + total.brake
                + total.roll
                + total.aero
                + total.potential.abs();
            let err = (total.net() - dke).abs() / scale;
            assert!(err < 1e-9, "random drive: {total:?}, dKE {dke}");
            worst_run = worst_run.max(err);
        }
        eprintln!(
            "energy balance: worst rel err per step {worst_step:.1e}, per run {worst_run:.1e}"
        );
        assert!(worst_step < 1e-12, "{worst_step:e}");
    }

    #[test]
    fn aero_loss_matches_quadrature() {
        // Accelerating from rest: k ∫ v³ dt with v = v_T tanh(gamma t), by composite Simpson.
        let p = Params::default();
        let k = p.drag_k();
        let f = 2000.0 - p.cr * p.m * p.g;
        let v_t = (f / k).sqrt();
        let gamma = (f * k).sqrt() / p.m;
        let mut worst = 0.0_f64;
        for t_end in [1e-3, 1.0, 30.0, 300.0] {
            let n = 20_000;
            let dt = t_end / n as f64;
            let v3 = |t: f64| (v_t * (gamma * t).tanh()).powi(3);
            let mut sum = v3(0.0) + v3(t_end);
            for i in 1..n {
                sum += v3(i as f64 * dt) * if i % 2 == 1 { 4.0 } else { 2.0 };
            }
            let quad = k * sum * dt / 3.0;
            let (_, e) = advance_with_energy(&p, &inputs(2000.0, 0.0, 0.0), at(0.0), t_end);
            worst = worst.max(rel(e.aero, quad));
        }
        // Coasting from speed with a brake: v = w tan(atan(v0/w) - gamma t).
        let fm = 3000.0 + p.cr * p.m * p.g;
        let (w, gamma) = ((fm / k).sqrt(), (fm * k).sqrt() / p.m);
        let (v0, t_end) = (30.0, 5.0);
        let n = 20_000;
        let dt = t_end / n as f64;
        let v3 = |t: f64| (w * ((v0 / w).atan() - gamma * t).tan()).powi(3);
        let mut sum = v3(0.0) + v3(t_end);
        for i in 1..n {
            sum += v3(i as f64 * dt) * if i % 2 == 1 { 4.0 } else { 2.0 };
        }
        let (_, e) = advance_with_energy(&p, &inputs(0.0, 3000.0, 0.0), at(v0), t_end);
        worst = worst.max(rel(e.aero, k * sum * dt / 3.0));
        eprintln!("aero loss vs Simpson: worst rel err {worst:.1e}");
        assert!(worst < 1e-12, "{worst:e}");
    }

    #[test]
    fn tiny_steps_keep_relative_accuracy() {
        let p = Params::default();
        let k = p.drag_k();
        let mut worst = 0.0_f64;
        for h in [1e-12, 1e-10, 1e-8] {
            // From rest: x = a h²/2 (next term relative ~ (gamma h)² < 1e-19).
            let a = (2000.0 - p.cr * p.m * p.g) / p.m;
            let s = advance(&p, &inputs(2000.0, 0.0, 0.0), at(0.0), h);
            worst = worst.max(rel(s.v, a * h)).max(rel(s.x, 0.5 * a * h * h));
            // Braking from a crawl: x to second order; v - v0 to the resolution of v itself.
            let v0 = 1e-3;
            let a = -(3000.0 + p.cr * p.m * p.g + k * v0 * v0) / p.m;
            let s = advance(&p, &inputs(0.0, 3000.0, 0.0), at(v0), h);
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
                        let u = inputs(f_t, f_b, theta);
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

    #[test]
    fn forces_follow_the_sign_conventions() {
        let p = Params::default();
        let k = p.drag_k();
        let mg = p.m * p.g;
        let theta: f64 = 0.05;
        let u = inputs(1000.0, 2000.0, theta);
        // Forward, uphill: every resistive force points backwards.
        let f = forces(&p, &u, 20.0);
        assert_eq!(f.f_aero, -k * 400.0);
        assert_eq!(f.f_slope, -mg * theta.sin());
        assert!(rel(f.f_roll, -p.cr * mg * theta.cos()) < 1e-15);
        assert_eq!(f.f_brake, -2000.0);
        let sum = 1000.0 + f.f_aero + f.f_roll + f.f_slope + f.f_brake;
        assert!(rel(f.a, sum / p.m) < 1e-14);
        // Backwards: aero, roll and brake now point forwards; the slope still pulls back.
        let b = forces(&p, &u, -20.0);
        assert!(b.f_aero > 0.0 && b.f_roll > 0.0 && b.f_brake == 2000.0);
        assert_eq!(b.f_slope, f.f_slope);
        // Held on the hill: a = 0, rolling resistance first, the brake supplies the rest.
        let h = forces(&p, &inputs(0.0, 2000.0, theta), 0.0);
        assert_eq!(h.a, 0.0);
        assert!(rel(h.f_roll, p.cr * mg * theta.cos()) < 1e-15);
        assert!(rel(h.f_roll + h.f_brake, mg * theta.sin()) < 1e-15);
        assert!(h.f_brake > 0.0 && h.f_brake < 2000.0);
        // Parked on the flat: no force at all.
        let z = forces(&p, &inputs(0.0, 5000.0, 0.0), 0.0);
        assert_eq!(z, Forces::default());
        // Not held: starts downhill against the full brake and roll.
        let g = forces(&p, &inputs(0.0, 100.0, theta), 0.0);
        assert!(g.a < 0.0 && g.f_brake == 100.0 && g.f_roll > 0.0);
        // `a` is the derivative of `advance` (central difference).
        for (v, uu) in [(20.0, u), (-20.0, u), (0.0, inputs(0.0, 100.0, theta))] {
            let dt = 1e-5;
            let a_fd = if v == 0.0 {
                2.0 * advance(&p, &uu, at(v), dt).v / dt - forces(&p, &uu, 0.0).a
            } else {
                (advance(&p, &uu, at(v), dt).v - advance(&p, &uu, at(v), -dt).v) / dt
            };
            let a = forces(&p, &uu, v).a;
            if v == 0.0 {
                assert!(rel(a_fd, a) < 1e-6, "{a_fd} vs {a}");
            } else {
                let back = advance(&p, &uu, at(v), dt).v - v;
                assert!(rel(back / dt, a) < 1e-4, "{} vs {a}", back / dt);
            }
        }
    }

    #[test]
    fn check_names_the_bad_parameter() {
        assert_eq!(Params::default().check(), Ok(()));
        let base = Params::default();
        let cases: [(Params, &str); 9] = [
            (Params { m: 0.0, ..base }, "m"),
            (Params { m: -1.0, ..base }, "m"),
            (
                Params {
                    m: f64::NAN,
                    ..base
                },
                "m",
            ),
            (Params { g: -9.81, ..base }, "g"),
            (Params { cr: -0.1, ..base }, "Cr"),
            (
                Params {
                    rho_a: f64::INFINITY,
                    ..base
                },
                "rho_a",
            ),
            (
                Params {
                    a_f: f64::NAN,
                    ..base
                },
                "A_f",
            ),
            (Params { c_d: -0.3, ..base }, "C_d"),
            (
                Params {
                    m: 1e300,
                    g: 1e300,
                    ..base
                },
                "m*g",
            ),
        ];
        for (p, name) in cases {
            let e = p.check().unwrap_err();
            assert_eq!(e.name, name);
            assert!(
                e.to_string().starts_with(&format!("parameter {name} = ")),
                "{e}"
            );
        }
        let zero_drag = Params {
            c_d: 0.0,
            rho_a: 0.0,
            cr: 0.0,
            g: 0.0,
            ..base
        };
        assert_eq!(zero_drag.check(), Ok(()));
    }

    mod composition {
        use super::*;
        use proptest::prelude::*;

        fn params() -> impl Strategy<Value = Params> {
            (
                300.0..5000.0f64,
                prop_oneof![Just(0.0), 0.0..0.05f64],
                prop_oneof![Just(0.0), 0.1..1.0f64],
            )
                .prop_map(|(m, cr, c_d)| Params {
                    m,
                    cr,
                    c_d,
                    ..Params::default()
                })
        }

        fn inputs() -> impl Strategy<Value = Inputs> {
            (
                prop_oneof![Just(0.0), 0.0..5000.0f64],
                prop_oneof![Just(0.0), 0.0..8000.0f64],
                prop_oneof![Just(0.0), -0.4..0.4f64],
            )
                .prop_map(|(f_traction, f_brake, theta)| Inputs {
                    f_traction,
                    f_brake,
                    theta,
                })
        }

        /// Log-uniform step sizes from 1 µs to 1000 s.
        fn step() -> impl Strategy<Value = f64> {
            (-6.0..3.0f64).prop_map(|e| 10f64.powf(e))
        }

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
                let p = Params { m, g: 9.81, cr: 0.0, rho_a: 2.0 * k, a_f: 1.0, c_d: 1.0 };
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
                                 f_brake: if drive { 0.0 } else { f }, theta: 0.0 };
                let s = advance(&p, &u, State { x: 0.0, v: v0 }, t);
                prop_assert!(rel(s.v, v) < 1e-13, "v {} vs {v}", s.v);
                prop_assert!(rel(s.x, x) < 1e-13, "x {} vs {x}", s.x);
            }
        }

        proptest! {
            #[test]
            fn advance_composes(
                p in params(),
                u in inputs(),
                v0 in prop_oneof![Just(0.0), -60.0..60.0f64],
                h1 in step(),
                h2 in step(),
            ) {
                let s0 = State { x: 0.0, v: v0 };
                let (whole, e_whole) = advance_with_energy(&p, &u, s0, h1 + h2);
                let (mid, e1) = advance_with_energy(&p, &u, s0, h1);
                let (parts, e2) = advance_with_energy(&p, &u, mid, h2);
                let v_scale = whole.v.abs().max(mid.v.abs()).max(v0.abs());
                let x_scale = whole.x.abs().max(mid.x.abs());
                prop_assert!((whole.v - parts.v).abs() <= 1e-11 * v_scale,
                    "v: {whole:?} vs {parts:?} (mid {mid:?})");
                prop_assert!((whole.x - parts.x).abs() <= 1e-11 * x_scale,
                    "x: {whole:?} vs {parts:?} (mid {mid:?})");
                let mut sum = e1;
                sum += e2;
                let e_scale = e_whole.traction.abs() + e_whole.brake + e_whole.roll
                    + e_whole.aero + e_whole.potential.abs();
                for (a, b) in [
                    (e_whole.traction, sum.traction),
                    (e_whole.brake, sum.brake),
                    (e_whole.roll, sum.roll),
                    (e_whole.aero, sum.aero),
                    (e_whole.potential, sum.potential),
                ] {
                    prop_assert!((a - b).abs() <= 1e-11 * e_scale, "{e_whole:?} vs {sum:?}");
                }
            }
        }
    }

    /// Random inputs over a generous engineering envelope (log-uniform magnitudes, any slope):
    /// everything stays finite, braking never reverses the car, and held cars stay put.
    #[test]
    fn random_extremes_stay_finite() {
        let mut rng = Rng(12345);
        let mut lg = |lo: f64, hi: f64, p_zero: f64| -> f64 {
            if rng.next() < p_zero {
                0.0
            } else {
                10f64.powf(lo + (hi - lo) * rng.next())
            }
        };
        for _ in 0..200_000 {
            let p = Params {
                m: lg(-2.0, 8.0, 0.0),
                g: lg(-1.0, 2.0, 0.1),
                cr: lg(-6.0, 0.3, 0.1),
                rho_a: lg(-8.0, 4.0, 0.1),
                a_f: 1.0,
                c_d: 1.0,
            };
            let theta = if lg(0.0, 1.0, 0.5) == 0.0 {
                0.0
            } else {
                20.0 * (lg(-6.0, 0.0, 0.0) - 0.5)
            };
            let u = inputs(lg(-9.0, 10.0, 0.2), lg(-9.0, 10.0, 0.3), theta);
            let sign = if lg(0.0, 1.0, 0.5) == 0.0 { -1.0 } else { 1.0 };
            let s0 = State {
                x: 0.0,
                v: sign * lg(-300.0, 10.0, 0.2),
            };
            let h = lg(-15.0, 8.0, 0.0);
            let (s, e) = advance_with_energy(&p, &u, s0, h);
            let fr = forces(&p, &u, s0.v);
            let all_finite = [s.x, s.v, e.traction, e.brake, e.roll, e.aero, e.potential]
                .iter()
                .chain(&[fr.a, fr.f_aero, fr.f_roll, fr.f_slope, fr.f_brake])
                .all(|z| z.is_finite());
            assert!(all_finite, "{p:?} {u:?} {s0:?} {h:e}: {s:?} {e:?} {fr:?}");
            let d = u.f_traction - p.m * p.g * theta.sin();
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

    /// Rough cost per step, release build: `cargo test --release --lib model::tests::cost --
    /// --ignored --nocapture`.
    #[test]
    #[ignore]
    fn cost() {
        let p = Params::default();
        let cases = [
            ("cruise", inputs(400.0, 0.0, 0.0), 25.0),
            ("brake+stop", inputs(0.0, 7000.0, 0.0), 0.05),
            ("hill", inputs(1000.0, 0.0, 0.05), 10.0),
            ("held", inputs(0.0, 1000.0, 0.0), 0.0),
        ];
        for (name, u, v0) in cases {
            let n = 5_000_000;
            let t0 = std::time::Instant::now();
            let mut acc = 0.0;
            for i in 0..n {
                let s = advance(
                    &p,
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
                    &p,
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
}
