//! The vehicle body of the paper (Eq. 1 to 4, Table 1) as pure physics, with the road-load
//! extensions of issue #15 (a linear road-load term, the inertia of the rotating parts, wind).
//!
//! Nothing here knows about FMI: the exported C API and the verification both call
//! [`advance`] and [`forces`].
//!
//! ```text
//! (m + m_rot) dv/dt = F_t - F_b - m g sin(theta) - Cr m g cos(theta) - F1 v - k (v + w)|v + w|
//! ```
//!
//! with `k = 1/2 rho_a C_d A_f` and `w` the wind speed (headwind positive). With `m_rot = 0`,
//! `F1 = 0` and `w = 0` this is the paper's Eq. 1 to 4, computed by exactly the code that computed
//! it before the extension (the "fast path"), so those results are bit for bit what they were.
//!
//! Inputs are held constant over a step, and the step is integrated exactly in closed form.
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
//!
//! The transcendental functions come from the pure-Rust `libm` crate, not the platform's C
//! library, so the FMU's binaries for every platform give bit-identical results (glibc and
//! MinGW's msvcrt differ in the last bits of `expm1`, `atan`, `log1p`).

use crate::road_load::RoadLoad;

/// The vehicle's parameters (Table 1 of the paper, and the road-load extensions), SI units.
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
    /// Equivalent mass of the rotating parts (wheels, drivetrain), kg, >= 0. Inertia only: the
    /// weight, rolling resistance and slope force still use `m`.
    pub m_rot: f64,
    /// The road-load term linear in speed, N/(m/s), >= 0: the `B` of `A + B v + C v²`. A viscous
    /// force `-F1 v`, zero at standstill, so it never adds to static friction.
    pub f1: f64,
}

impl Default for Params {
    /// Table 1 of the paper, with `Cr = 0.013` instead of the printed 0.31, and no rotating mass
    /// or linear term (the paper's model).
    fn default() -> Self {
        Params {
            m: 1524.0,
            g: 9.81,
            cr: 0.013,
            rho_a: 1.202,
            a_f: 2.26,
            c_d: 0.31,
            m_rot: 0.0,
            f1: 0.0,
        }
    }
}

impl Params {
    /// The parameters' names as Table 1 writes them (and the road-load extensions `m_rot`, `F1`),
    /// which the FMU's variables carry too, in the order of [`Params::to_array`]. This is the one
    /// table from a name to a field: the FMU binding, verify's parameter read-back and every
    /// `--set` (linearize, roadload) go through it.
    pub const NAMES: [&'static str; 8] = ["m", "g", "Cr", "rho_a", "A_f", "C_d", "m_rot", "F1"];

    /// The fields in the order of [`Params::NAMES`].
    pub fn to_array(&self) -> [f64; 8] {
        [
            self.m, self.g, self.cr, self.rho_a, self.a_f, self.c_d, self.m_rot, self.f1,
        ]
    }

    /// The parameters from values in the order of [`Params::NAMES`].
    pub fn from_array([m, g, cr, rho_a, a_f, c_d, m_rot, f1]: [f64; 8]) -> Params {
        Params {
            m,
            g,
            cr,
            rho_a,
            a_f,
            c_d,
            m_rot,
            f1,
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
            &mut self.m_rot,
            &mut self.f1,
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
    /// The parameter's name as in the model description (`m`, `g`, `Cr`, `rho_a`, `A_f`, `C_d`,
    /// `m_rot`, `F1`), or a derived quantity (`m*g`, `Cr*m*g`, `drag_k`, `m+m_rot`) when each
    /// factor is fine but the product or sum overflows.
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

    /// The inertial mass `m + m_rot`, kg: what multiplies the acceleration.
    ///
    /// Exactly `m` (not `m + 0.0`) when `m_rot = 0`, so the paper's model keeps its bits.
    #[inline]
    pub fn inertial_mass(&self) -> f64 {
        if self.m_rot == 0.0 {
            self.m
        } else {
            self.m + self.m_rot
        }
    }

    /// Refuses parameters for which the model is not physical or the arithmetic could overflow:
    /// `m > 0`, `g, Cr, rho_a, A_f, C_d, m_rot, F1 >= 0`, all finite, and the derived `m g`,
    /// `Cr m g`, `k` and `m + m_rot` finite.
    ///
    /// [`advance`] and [`forces`] never panic whatever they are given, but their results only mean
    /// something for parameters that pass this check; the FMU checks once, when parameters are
    /// set, so that the hot path does not.
    pub fn check(&self) -> Result<(), ParamError> {
        const NONNEG: &str = ">= 0 and finite";
        let positive = positive;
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
        nonneg("m_rot", self.m_rot)?;
        nonneg("F1", self.f1)?;
        nonneg("m*g", self.m * self.g)?;
        nonneg("Cr*m*g", self.cr * self.m * self.g)?;
        nonneg("drag_k", self.drag_k())?;
        positive("m+m_rot", self.m + self.m_rot)
    }
}

impl Params {
    /// The rule for the mass `m` alone (> 0 and finite), which [`Params::check`] applies too:
    /// for a binding that refuses a bad mass as soon as it is set.
    pub fn check_mass(m: f64) -> Result<(), ParamError> {
        positive("m", m)
    }
}

/// `value` > 0 and finite, else the error naming `name`.
fn positive(name: &'static str, value: f64) -> Result<(), ParamError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ParamError {
            name,
            value,
            requirement: "> 0 and finite",
        })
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
    /// Wind speed, m/s, headwind positive (blowing against `+x`): aero acts on the air speed
    /// `v + v_wind`. Finite; the caller validates it.
    pub v_wind: f64,
}

impl Inputs {
    /// The paper's inputs: traction, brake and slope, in still air (`v_wind = 0`).
    pub fn still_air(f_traction: f64, f_brake: f64, theta: f64) -> Inputs {
        Inputs {
            f_traction,
            f_brake,
            theta,
            v_wind: 0.0,
        }
    }
}

/// The state: position and speed.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct State {
    /// Distance travelled (signed), m.
    pub x: f64,
    /// Speed (signed: negative when rolling back), m/s.
    pub v: f64,
}

/// The forces of Eq. 1 to 4 (and the linear road-load term) at one instant, for the FMU's outputs.
///
/// Sign convention: every force is signed as it acts on the car along its forward axis (`+x`),
/// so that `(m + m_rot) a = F_traction + f_aero + f_linear + f_roll + f_slope + f_brake` while the
/// car moves. A resistive force is therefore negative when the car moves forward and positive
/// when it rolls back; `f_slope` is negative uphill whatever the motion; `f_aero` is positive when
/// a tailwind faster than the car pushes it.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Forces {
    /// Acceleration `dv/dt`, m/s². Zero while static friction holds the car.
    pub a: f64,
    /// Aerodynamic force `-k (v + v_wind)|v + v_wind|`, N (Eq. 4 on the air speed). At standstill
    /// the wind's force on the parked car.
    pub f_aero: f64,
    /// Rolling resistance, N (Eq. 3): `-sgn(v) Cr m g cos(theta)` while moving; at standstill the
    /// share of the holding force it provides.
    pub f_roll: f64,
    /// Slope force `-m g sin(theta)`, N (Eq. 2).
    pub f_slope: f64,
    /// Brake force, N: `-sgn(v) F_b` while moving; at standstill the share of the holding force
    /// it provides (zero when rolling resistance alone holds the car).
    pub f_brake: f64,
    /// Linear road-load force `-F1 v`, N (zero at standstill).
    pub f_linear: f64,
}

/// The energy flows over one step, J, each the closed-form integral of its power.
///
/// They balance by the work-energy theorem: `traction - brake - roll - linear - aero - potential`
/// equals the kinetic energy change `1/2 (m + m_rot) (v1² - v0²)` (see [`Energy::net`]), and an
/// FMU can report where the energy went.
///
/// Without `F1` and wind none of them is computed as the residual of the others (the aero loss is
/// a closed form in the distance alone), so the balance is a real check of the solution. With
/// `F1` or wind, `linear` is the closed-form integral of `F1 v²` (whichever of three exact forms
/// cancels least, see `Quad::best_moment2`), and `aero` is given by the work-energy theorem over
/// each segment from the other closed forms: the constant forces' work, `linear`, and the
/// kinetic energy change from the closed-form speed change `P(x0) G1/(m phi)`, a formula other than
/// the one for the end speed. The balance then checks those two against each other, and the
/// tests check every flow against an independent numerical integration of its power.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Energy {
    /// Traction work `∫ F_t v dt` (signed: negative if the car rolls back against traction).
    pub traction: f64,
    /// Brake loss `∫ F_b |v| dt`, >= 0 (nothing is lost while the brake holds the car still).
    pub brake: f64,
    /// Rolling loss `∫ Cr m g cos(theta) |v| dt`, >= 0.
    pub roll: f64,
    /// Aerodynamic work taken from the car, `∫ k (v + w)|v + w| v dt`: `∫ k |v|³ dt >= 0` without
    /// wind; negative while a tailwind faster than the car pushes it.
    pub aero: f64,
    /// Potential energy change `m g sin(theta) Δx` (positive when climbing).
    pub potential: f64,
    /// Loss to the linear road-load term, `∫ F1 v² dt`, >= 0.
    pub linear: f64,
}

impl Energy {
    /// The power of each flow, W, at speed `v` under the forces `f` (of [`forces`], or of a
    /// Model Exchange mode) and the traction `f_traction`: the rates whose integrals over a step
    /// are the flows [`advance_with_energy`] computes in closed form, with its signs. Traction
    /// `F_t v`; every other flow is the power the force takes from the car, `-f v`: the brake
    /// `F_b |v|` and rolling resistance `Cr m g cos(theta) |v|` (while the car moves in the
    /// direction of `v`; in a Model Exchange mode continued through `v = 0`, the mode's
    /// direction), aero `k (v + w)|v + w| v`, the linear term `F1 v²`, the potential energy
    /// `m g sin(theta) v`. `0.0 - x`: no -0.0 at standstill.
    #[inline(always)]
    pub fn rates(f: &Forces, f_traction: f64, v: f64) -> Energy {
        Energy {
            traction: f_traction * v,
            brake: 0.0 - f.f_brake * v,
            roll: 0.0 - f.f_roll * v,
            aero: 0.0 - f.f_aero * v,
            potential: 0.0 - f.f_slope * v,
            linear: 0.0 - f.f_linear * v,
        }
    }

    /// `traction - brake - roll - linear - aero - potential`: by the work-energy theorem this is
    /// the kinetic energy change over the step(s), which makes it the check that the terms add up.
    pub fn net(&self) -> f64 {
        self.traction - self.brake - self.roll - self.linear - self.aero - self.potential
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
        self.linear += o.linear;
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

/// Whether this is the paper's model: `m_rot`, `F1` and `v_wind` all zero. Then [`advance`] and
/// [`forces`] run the code that computed it before the extension, unchanged and with `m` itself
/// as the inertia, so its results are bit for bit what they were.
///
/// Written on the bit patterns with the sign bits shifted out: exactly `m_rot == 0.0 && F1 ==
/// 0.0 && v_wind == 0.0` (either zero counts, NaN does not), in one branch instead of six, so that
/// the paper's model pays three loads and one branch for the extension.
#[inline(always)]
fn paper_model(p: &Params, u: &Inputs) -> bool {
    ((p.m_rot.to_bits() | p.f1.to_bits() | u.v_wind.to_bits()) << 1) == 0
}

/// Whether the step can take the paper's model's code path with the inertia `m + m_rot`: no
/// linear term and no wind (the rotating mass only changes the inertia, which that path takes as
/// a number).
#[inline(always)]
fn fast_path(p: &Params, u: &Inputs) -> bool {
    ((p.f1.to_bits() | u.v_wind.to_bits()) << 1) == 0
}

/// Instantaneous forces and acceleration at speed `v` with inputs `u`, for the FMU's outputs.
///
/// Signs as documented on [`Forces`]: along `+x`, as they act on the car. While moving,
/// `a = (F_t + f_aero + f_linear + f_roll + f_slope + f_brake) / (m + m_rot)`. At standstill
/// (`v == 0`) the wind's force `f_aero = -k w|w|` acts on the car, and with `D_s = D + f_aero`:
///
/// - held (`|D_s| <= R`): `a = 0`, and `f_roll + f_brake = -D_s` is the static friction actually
///   needed to hold the car, rolling resistance first (up to `Cr m g cos(theta)`), the brake for
///   the rest, so that a parked car on a level road shows no brake force;
/// - not held: the car starts in the direction of `D_s`, with the full kinetic brake and rolling
///   forces against that direction, and `a = sgn(D_s) (|D_s| - R) / (m + m_rot)`.
pub fn forces(p: &Params, u: &Inputs, v: f64) -> Forces {
    let c = Setup::new(p, u);
    let f_slope = -c.slope;
    if paper_model(p, u) {
        // The paper's model, exactly as it always was computed (bit for bit).
        return if v == 0.0 {
            if c.d.abs() <= c.resist {
                // min/max rather than clamp: no panic even for unchecked (negative) parameters.
                let by_roll = c.d.max(-c.roll).min(c.roll);
                Forces {
                    a: 0.0,
                    f_aero: 0.0,
                    f_roll: -by_roll,
                    f_slope,
                    f_brake: -(c.d - by_roll),
                    f_linear: 0.0,
                }
            } else {
                let sg = c.d.signum();
                Forces {
                    a: sg * (c.d.abs() - c.resist) / p.m,
                    f_aero: 0.0,
                    f_roll: -sg * c.roll,
                    f_slope,
                    f_brake: -sg * c.brake,
                    f_linear: 0.0,
                }
            }
        } else {
            moving(p, u, &c, v, v.signum())
        };
    }
    let me = p.inertial_mass();
    let w = u.v_wind;
    if v == 0.0 {
        let f_aero = -c.k * w * w.abs();
        let ds = c.d + f_aero;
        if ds.abs() <= c.resist {
            let by_roll = ds.max(-c.roll).min(c.roll);
            Forces {
                a: 0.0,
                f_aero,
                f_roll: -by_roll,
                f_slope,
                f_brake: -(ds - by_roll),
                f_linear: 0.0,
            }
        } else {
            let sg = ds.signum();
            Forces {
                a: sg * (ds.abs() - c.resist) / me,
                f_aero,
                f_roll: -sg * c.roll,
                f_slope,
                f_brake: -sg * c.brake,
                f_linear: 0.0,
            }
        }
    } else {
        moving(p, u, &c, v, v.signum())
    }
}

/// The forces on the car moving in direction `sg` (+1 forward, -1 backward) at speed `v`: brake
/// and rolling resistance against `sg`. [`forces`] takes `sg = sgn(v)`; Model Exchange
/// ([`crate::hybrid`]) takes the direction of its mode, which continues the same expression
/// smoothly through `v = 0` until the stop event. The paper's model is computed exactly as it
/// always was (bit for bit).
#[inline(always)]
fn moving(p: &Params, u: &Inputs, c: &Setup, v: f64, sg: f64) -> Forces {
    let f_slope = -c.slope;
    if paper_model(p, u) {
        let f_aero = -c.k * v * v.abs();
        return Forces {
            a: (c.d - sg * c.resist + f_aero) / p.m,
            f_aero,
            f_roll: -sg * c.roll,
            f_slope,
            f_brake: -sg * c.brake,
            f_linear: 0.0,
        };
    }
    let air = v + u.v_wind;
    let f_aero = -c.k * air * air.abs();
    let f_linear = -p.f1 * v;
    Forces {
        a: (c.d - sg * c.resist + f_aero + f_linear) / p.inertial_mass(),
        f_aero,
        f_roll: -sg * c.roll,
        f_slope,
        f_brake: -sg * c.brake,
        f_linear,
    }
}

/// [`moving`] for Model Exchange: the forces while the mode says the car moves in direction
/// `sg`, whatever the sign of `v` (the solver may step just past a stop before it locates it).
pub(crate) fn moving_forces(p: &Params, u: &Inputs, v: f64, sg: f64) -> Forces {
    moving(p, u, &Setup::new(p, u), v, sg)
}

/// At standstill: the driving force `D_s` (traction, slope and the wind's force on the parked
/// car) and `R`, brake plus rolling resistance, the static friction that can hold the car. The
/// car is held while `|D_s| <= R`, as in [`forces`].
pub(crate) fn standstill_balance(p: &Params, u: &Inputs) -> (f64, f64) {
    let c = Setup::new(p, u);
    let w = u.v_wind;
    (c.d + -c.k * w * w.abs(), c.resist)
}

/// Partial derivatives of [`forces`] with respect to the inputs
/// `(F_traction, F_brake, theta, v_wind)`, each field one row
/// `[d/dF_t, d/dF_b, d/dtheta, d/dv_wind]`, and of the acceleration with respect to the speed
/// (`da_dv`).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ForcesJacobian {
    pub a: [f64; 4],
    pub f_aero: [f64; 4],
    pub f_roll: [f64; 4],
    pub f_slope: [f64; 4],
    pub f_brake: [f64; 4],
    /// `f_linear = -F1 v` depends on no input: always zero, kept so every force has its row.
    pub f_linear: [f64; 4],
    /// `da/dv`, 1/s: `-(F1 + 2 k |v + w|) / (m + m_rot)` while moving, 0 while held.
    pub da_dv: f64,
}

/// The exact Jacobian of [`forces`] at `(u, v)`, branch by branch, or `None` where `forces` is
/// not differentiable: at standstill on the edge of static friction (`|D_s| = R`, the car just
/// held or just breaking away) or where the holding force passes from rolling resistance to the
/// brake (`|D_s| = Cr m g cos(theta)`). Away from standstill the model is smooth in the inputs
/// (for `|theta| < pi/2`; the aero force `-k q|q|` is continuously differentiable through
/// `q = v + w = 0`); `da/dv` at `v = 0` while moving off is taken as its limit in the direction of
/// motion, `-(F1 + 2 k |w|) / (m + m_rot)`.
pub fn forces_jacobian(p: &Params, u: &Inputs, v: f64) -> Option<ForcesJacobian> {
    let d = InputDerivatives::new(p, u);
    let c = &d.setup;
    let w = u.v_wind;
    if v != 0.0 {
        let air = v + w;
        return Some(d.moving(v.signum(), air, -(p.f1 + 2.0 * c.k * air.abs()) / d.me));
    }
    let ds = c.d - c.k * w * w.abs();
    if ds.abs() > c.resist {
        let da_dv = -(p.f1 + 2.0 * c.k * w.abs()) / d.me;
        // The limit is 0 without F1 and wind; return +0 as the paper's model always did.
        return Some(d.moving(ds.signum(), w, if da_dv == 0.0 { 0.0 } else { da_dv }));
    }
    if ds.abs() == c.resist || ds.abs() == c.roll {
        return None;
    }
    // Held: rolling resistance supplies the hold up to its kinetic value, the brake the rest.
    let d_ds = [d.d_d[0], d.d_d[1], d.d_d[2], -2.0 * c.k * w.abs()];
    let d_by_roll = if ds.abs() < c.roll {
        d_ds
    } else {
        lin(ds.signum(), d.d_roll, 0.0, d.d_roll)
    };
    Some(ForcesJacobian {
        a: [0.0; 4],
        f_aero: [0.0, 0.0, 0.0, d_ds[3]],
        f_roll: lin(-1.0, d_by_roll, 0.0, d_by_roll),
        f_slope: d.f_slope,
        f_brake: lin(-1.0, d_ds, 1.0, d_by_roll),
        f_linear: [0.0; 4],
        da_dv: 0.0,
    })
}

/// The Jacobian of [`moving_forces`]: the forces on the car moving in direction `sg` at speed
/// `v`, whatever the sign of `v` (Model Exchange's modes continue through `v = 0`); equal to
/// [`forces_jacobian`] wherever `v` has the direction `sg`.
pub(crate) fn moving_forces_jacobian(p: &Params, u: &Inputs, v: f64, sg: f64) -> ForcesJacobian {
    let d = InputDerivatives::new(p, u);
    let air = v + u.v_wind;
    d.moving(sg, air, -(p.f1 + 2.0 * d.setup.k * air.abs()) / d.me)
}

/// `a x + b y`, element by element.
fn lin(a: f64, x: [f64; 4], b: f64, y: [f64; 4]) -> [f64; 4] {
    [
        a * x[0] + b * y[0],
        a * x[1] + b * y[1],
        a * x[2] + b * y[2],
        a * x[3] + b * y[3],
    ]
}

/// d/d(F_t, F_b, theta, w) of the force constants of a step ([`Setup`]), shared by the
/// Jacobians.
struct InputDerivatives {
    setup: Setup,
    /// The inertia `m + m_rot`.
    me: f64,
    /// Of the driving force D.
    d_d: [f64; 4],
    /// Of the rolling resistance magnitude.
    d_roll: [f64; 4],
    /// Of the brake magnitude.
    d_brake: [f64; 4],
    /// Of `R = brake + roll`.
    d_resist: [f64; 4],
    /// Of the slope force `-m g sin(theta)`.
    f_slope: [f64; 4],
}

impl InputDerivatives {
    fn new(p: &Params, u: &Inputs) -> InputDerivatives {
        let (sin, cos) = (libm::sin(u.theta), libm::cos(u.theta));
        let mg = p.m * p.g;
        // d/d(F_t, F_b, theta, w) of the driving force D, the slope force, rolling resistance, R.
        let d_slope = [0.0, 0.0, mg * cos, 0.0];
        let d_roll = if cos > 0.0 {
            [0.0, 0.0, -p.cr * mg * sin, 0.0]
        } else {
            [0.0; 4]
        };
        InputDerivatives {
            setup: Setup::new(p, u),
            me: p.inertial_mass(),
            d_d: [1.0, 0.0, -d_slope[2], 0.0],
            d_roll,
            d_brake: [0.0, 1.0, 0.0, 0.0],
            d_resist: [0.0, 1.0, d_roll[2], 0.0],
            f_slope: lin(-1.0, d_slope, 0.0, d_slope),
        }
    }

    /// Moving in direction `sg` with air speed `air`: the aero force depends on the wind only.
    fn moving(&self, sg: f64, air: f64, da_dv: f64) -> ForcesJacobian {
        let me = self.me;
        let d_aero = -2.0 * self.setup.k * air.abs();
        let mut a = lin(1.0 / me, self.d_d, -sg / me, self.d_resist);
        a[3] = d_aero / me;
        ForcesJacobian {
            a,
            f_aero: [0.0, 0.0, 0.0, d_aero],
            f_roll: lin(-sg, self.d_roll, 0.0, self.d_roll),
            f_slope: self.f_slope,
            f_brake: lin(-sg, self.d_brake, 0.0, self.d_brake),
            f_linear: [0.0; 4],
            da_dv,
        }
    }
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
fn step_fast<const ENERGY: bool>(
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

// ---------------------------------------------------------------------------------------------
// The general path: the linear road-load term F1 and wind (issue #15).
// ---------------------------------------------------------------------------------------------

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
struct Seg {
    u: f64,
    y: f64,
    t: f64,
    event: Event,
    e_linear: f64,
    e_aero: f64,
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
fn step_general<const ENERGY: bool>(p: &Params, u: &Inputs, s: State, h: f64) -> (State, Energy) {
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

impl Energy {
    /// Books one general segment in direction `sigma`: the constant forces' work is force times
    /// distance; the linear loss and the aero work come with the segment.
    #[inline]
    fn add_general(&mut self, c: &Setup, f_t: f64, sigma: f64, sg: &Seg) {
        let y = sg.y;
        self.traction += f_t * sigma * y;
        self.brake += c.brake * y;
        self.roll += c.roll * y;
        self.potential += c.slope * sigma * y;
        self.linear += sg.e_linear;
        self.aero += sg.e_aero;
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
mod params_names_tests {
    use super::Params;

    #[test]
    fn names_fields_and_arrays_agree() {
        let p = Params::from_array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]);
        assert_eq!(
            (p.m, p.g, p.cr, p.rho_a, p.a_f, p.c_d, p.m_rot, p.f1),
            (1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0)
        );
        assert_eq!(p.to_array(), [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]);
        let mut q = p;
        for (k, name) in Params::NAMES.iter().enumerate() {
            *q.get_mut(name).unwrap() = -(k as f64);
        }
        assert_eq!(
            q.to_array(),
            [0.0, -1.0, -2.0, -3.0, -4.0, -5.0, -6.0, -7.0]
        );
        assert_eq!(q.get_mut("cr"), None, "names are case-sensitive, as in FMI");
    }
}

#[cfg(test)]
pub(crate) mod tests {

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
                    v_wind: 0.0,
                },
                20.0,
            ),
            (
                Inputs {
                    f_traction: 300.0,
                    f_brake: 500.0,
                    theta: 0.05,
                    v_wind: 0.0,
                },
                3.0,
            ),
            (
                Inputs {
                    f_traction: 0.0,
                    f_brake: 200.0,
                    theta: -0.1,
                    v_wind: 0.0,
                },
                -2.0,
            ),
            (
                Inputs {
                    f_traction: 100.0,
                    f_brake: 0.0,
                    theta: 0.0,
                    v_wind: 0.0,
                },
                0.0,
            ), // held by roll
            (
                Inputs {
                    f_traction: 0.0,
                    f_brake: 3000.0,
                    theta: 0.1,
                    v_wind: 0.0,
                },
                0.0,
            ), // held by brake
            (
                Inputs {
                    f_traction: 4000.0,
                    f_brake: 100.0,
                    theta: 0.02,
                    v_wind: 0.0,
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
            v_wind: 0.0,
        };
        assert_eq!(forces_jacobian(&p, &edge, 0.0), None);
        let handover = Inputs {
            f_traction: roll,
            f_brake: 100.0,
            theta: 0.0,
            v_wind: 0.0,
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
        let u = Inputs::still_air(2000.0, 0.0, 0.0);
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

    /// The scenarios shared by the step-size and energy tests: (name, params, inputs, v0).
    fn scenarios() -> Vec<(&'static str, Params, Inputs, f64)> {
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

        /// Uniform in [0, `scale`) with probability `p`, else exactly 0 (an input that is off).
        fn some(&mut self, p: f64, scale: f64) -> f64 {
            if self.next() < p {
                scale * self.next()
            } else {
                0.0
            }
        }

        /// Exactly 0 with probability `p_zero`, else `draw(self)` (standstill, still air...).
        fn zero_or(&mut self, p_zero: f64, draw: impl FnOnce(&mut Rng) -> f64) -> f64 {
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
    fn step_balance(m: f64, s0: State, s1: State, e: &Energy) -> f64 {
        let dke = 0.5 * m * (s1.v - s0.v) * (s1.v + s0.v);
        let vmax = s0.v.abs().max(s1.v.abs());
        let scale =
            e.traction.abs() + e.brake + e.roll + e.linear + e.aero.abs() + e.potential.abs();
        let floor = 2.0 * m * vmax * vmax * f64::EPSILON;
        let excess = ((e.net() - dke).abs() - floor).max(0.0);
        if excess == 0.0 { 0.0 } else { excess / scale }
    }

    /// A random drive of 50 000 steps from rest: piecewise constant inputs (and, if `wind`, a
    /// head- or tailwind) and step sizes, stops, hills, reversals. The worst balance error of a
    /// step, and that of the whole run (asserted below 1e-9).
    fn random_drive_balance(p: &Params, rng: &mut Rng, wind: bool) -> (f64, f64) {
        let me = p.inertial_mass();
        let mut worst_step = 0.0_f64;
        let mut s = at(0.0);
        let mut total = Energy::default();
        for _ in 0..50_000 {
            let mut u = Inputs::still_air(
                rng.some(0.5, 2500.0),
                rng.some(0.3, 7460.0),
                0.2 * (rng.next() - 0.5),
            );
            if wind {
                u.v_wind = rng.zero_or(0.3, |r| 50.0 * (r.next() - 0.5));
            }
            let h = 10f64.powf(-3.0 + 4.0 * rng.next());
            let (s1, e) = advance_with_energy(p, &u, s, h);
            worst_step = worst_step.max(step_balance(me, s, s1, &e));
            total += e;
            s = s1;
        }
        let dke = 0.5 * me * s.v * s.v;
        let scale = total.traction.abs()
            + total.brake
            + total.roll
            + total.linear
            + total.aero.abs()
            + total.potential.abs();
        let err = (total.net() - dke).abs() / scale;
        assert!(err < 1e-9, "random drive, {p:?}: {total:?}, dKE {dke}");
        (worst_step, err)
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
            let (step, run) = random_drive_balance(&p, &mut rng, false);
            worst_step = worst_step.max(step);
            worst_run = worst_run.max(run);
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
            let (_, e) =
                advance_with_energy(&p, &Inputs::still_air(2000.0, 0.0, 0.0), at(0.0), t_end);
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
        let (_, e) = advance_with_energy(&p, &Inputs::still_air(0.0, 3000.0, 0.0), at(v0), t_end);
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

    #[test]
    fn forces_follow_the_sign_conventions() {
        let p = Params::default();
        let k = p.drag_k();
        let mg = p.m * p.g;
        let theta: f64 = 0.05;
        let u = Inputs::still_air(1000.0, 2000.0, theta);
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
        let h = forces(&p, &Inputs::still_air(0.0, 2000.0, theta), 0.0);
        assert_eq!(h.a, 0.0);
        assert!(rel(h.f_roll, p.cr * mg * theta.cos()) < 1e-15);
        assert!(rel(h.f_roll + h.f_brake, mg * theta.sin()) < 1e-15);
        assert!(h.f_brake > 0.0 && h.f_brake < 2000.0);
        // Parked on the flat: no force at all.
        let z = forces(&p, &Inputs::still_air(0.0, 5000.0, 0.0), 0.0);
        assert_eq!(z, Forces::default());
        // Not held: starts downhill against the full brake and roll.
        let g = forces(&p, &Inputs::still_air(0.0, 100.0, theta), 0.0);
        assert!(g.a < 0.0 && g.f_brake == 100.0 && g.f_roll > 0.0);
        // `a` is the derivative of `advance` (central difference).
        for (v, uu) in [
            (20.0, u),
            (-20.0, u),
            (0.0, Inputs::still_air(0.0, 100.0, theta)),
        ] {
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
                    v_wind: 0.0,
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
        random_extremes(12345, false);
    }

    /// 200 000 random cases over a wide envelope (with `extended`, also `F1`, `m_rot` and wind):
    /// everything finite, `advance` is `advance_with_energy`'s state, the losses are >= 0,
    /// braking never reverses the car, held cars stay put.
    fn random_extremes(seed: u64, extended: bool) {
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

    /// Rough cost per step, release build: `cargo test --release --lib model::tests::cost --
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

    /// The cost of `advance` and `advance_with_energy` per step, `n` steps per case, printed.
    fn time_steps(p: &Params, cases: &[(&str, Inputs, f64)], n: usize) {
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

    // -----------------------------------------------------------------------------------------
    // Issue #15: the linear road-load term, the rotating mass and wind.
    // -----------------------------------------------------------------------------------------

    /// Inputs with wind (also for the hybrid model's tests).
    pub(crate) fn windy(f_traction: f64, f_brake: f64, theta: f64, v_wind: f64) -> Inputs {
        Inputs {
            f_traction,
            f_brake,
            theta,
            v_wind,
        }
    }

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

    use reference::{Flows, Reference};

    fn flows(e: &Energy) -> Flows {
        [e.traction, e.brake, e.roll, e.linear, e.aero, e.potential]
    }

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
        let p = Params {
            f1: 20.0,
            m_rot: 50.0,
            ..Params::default()
        };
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

    #[test]
    fn windy_energy_balances_over_long_runs() {
        let mut rng = Rng(0x5EED);
        let (mut worst_step, mut worst_run) = (0.0_f64, 0.0_f64);
        for p in [
            Params {
                f1: 25.0,
                m_rot: 60.0,
                ..Params::default()
            },
            Params {
                f1: 25.0,
                c_d: 0.0,
                ..Params::default()
            },
            Params {
                m_rot: 100.0,
                ..Params::default()
            },
        ] {
            let (step, run) = random_drive_balance(&p, &mut rng, true);
            worst_step = worst_step.max(step);
            worst_run = worst_run.max(run);
        }
        eprintln!("windy energy balance: per step {worst_step:.1e}, per run {worst_run:.1e}");
        assert!(worst_step < 1e-12, "{worst_step:e}");
    }

    /// Central finite differences of `forces` against `forces_jacobian` with `F1`, `m_rot` and
    /// wind, all four input columns, moving (head- and tailwind, also at `v + w = 0`) and held.
    #[test]
    fn windy_forces_jacobian_matches_finite_differences() {
        let p = Params {
            f1: 12.0,
            m_rot: 70.0,
            ..Params::default()
        };
        let cases = [
            (windy(800.0, 50.0, 0.0, 6.0), 20.0),
            (windy(300.0, 500.0, 0.05, -9.0), 3.0),
            (windy(0.0, 200.0, -0.1, 4.0), -2.0),
            (windy(100.0, 10.0, 0.0, -4.0), 4.0),    // v + w = 0
            (windy(100.0, 0.0, 0.0, 5.0), 0.0),      // held by roll
            (windy(0.0, 3000.0, 0.1, -10.0), 0.0),   // held by brake
            (windy(4000.0, 100.0, 0.02, 10.0), 0.0), // moving off into a headwind
            (windy(0.0, 10.0, 0.0, -35.0), 0.0),     // blown away
        ];
        for (u, v) in cases {
            let j = forces_jacobian(&p, &u, v).expect("differentiable here");
            for col in 0..4 {
                let h = [1e-3, 1e-3, 1e-7, 1e-6][col];
                let (mut up, mut dn) = (u, u);
                match col {
                    0 => (up.f_traction, dn.f_traction) = (u.f_traction + h, u.f_traction - h),
                    1 => (up.f_brake, dn.f_brake) = (u.f_brake + h, u.f_brake - h),
                    2 => (up.theta, dn.theta) = (u.theta + h, u.theta - h),
                    _ => (up.v_wind, dn.v_wind) = (u.v_wind + h, u.v_wind - h),
                }
                let (fu, fd) = (forces(&p, &up, v), forces(&p, &dn, v));
                for (name, got, hi, lo) in [
                    ("a", j.a[col], fu.a, fd.a),
                    ("f_aero", j.f_aero[col], fu.f_aero, fd.f_aero),
                    ("f_roll", j.f_roll[col], fu.f_roll, fd.f_roll),
                    ("f_slope", j.f_slope[col], fu.f_slope, fd.f_slope),
                    ("f_brake", j.f_brake[col], fu.f_brake, fd.f_brake),
                    ("f_linear", j.f_linear[col], fu.f_linear, fd.f_linear),
                ] {
                    let fd = (hi - lo) / (2.0 * h);
                    // At v + w = 0 the second derivative of k q|q| jumps: the central
                    // difference is off by k h there.
                    let kink = if v + u.v_wind == 0.0 {
                        p.drag_k() * h
                    } else {
                        0.0
                    };
                    assert!(
                        (got - fd).abs() <= 1e-6 * fd.abs().max(1e-3) + kink,
                        "{name} column {col} at {u:?}, v = {v}: {got} vs FD {fd}"
                    );
                }
            }
            if v != 0.0 {
                let h = 1e-6 * v.abs();
                let fd = (forces(&p, &u, v + h).a - forces(&p, &u, v - h).a) / (2.0 * h);
                let kink = if v + u.v_wind == 0.0 {
                    p.drag_k() * h / p.inertial_mass()
                } else {
                    0.0
                };
                assert!(
                    (j.da_dv - fd).abs() <= 1e-6 * fd.abs() + kink,
                    "da/dv {} vs {fd}",
                    j.da_dv
                );
            }
        }
    }

    #[test]
    fn windy_forces_follow_the_sign_conventions() {
        let p = Params {
            f1: 10.0,
            m_rot: 50.0,
            ..Params::default()
        };
        let k = p.drag_k();
        let me = p.m + p.m_rot;
        // Forward into a headwind: aero and the linear term push back.
        let f = forces(&p, &windy(1000.0, 0.0, 0.0, 5.0), 20.0);
        assert!(rel(f.f_aero, -k * 625.0) < 1e-15);
        assert_eq!(f.f_linear, -200.0);
        let sum = 1000.0 + f.f_aero + f.f_linear + f.f_roll + f.f_slope + f.f_brake;
        assert!(rel(f.a, sum / me) < 1e-14);
        // A tailwind faster than the car pushes it.
        let t = forces(&p, &windy(0.0, 0.0, 0.0, -30.0), 10.0);
        assert!(rel(t.f_aero, k * 400.0) < 1e-15);
        // Parked: the wind's force is reported and held by rolling resistance.
        let h = forces(&p, &windy(0.0, 0.0, 0.0, 8.0), 0.0);
        assert_eq!(h.a, 0.0);
        assert!(rel(h.f_aero, -k * 64.0) < 1e-15);
        assert_eq!(h.f_aero + h.f_roll + h.f_brake, 0.0);
        assert_eq!(h.f_brake, 0.0);
        // `a` is the derivative of `advance`.
        for (v, u) in [
            (20.0, windy(1000.0, 0.0, 0.03, 5.0)),
            (-3.0, windy(0.0, 100.0, 0.0, -8.0)),
            (5.0, windy(0.0, 0.0, 0.0, -5.0)),
        ] {
            let dt = 1e-5;
            let fd = (advance(&p, &u, at(v), dt).v - v) / dt;
            assert!(
                rel(fd, forces(&p, &u, v).a) < 1e-4,
                "{fd} vs {:?}",
                forces(&p, &u, v)
            );
        }
    }

    #[test]
    fn check_names_the_new_parameters() {
        let base = Params::default();
        for (p, name) in [
            (
                Params {
                    m_rot: -1.0,
                    ..base
                },
                "m_rot",
            ),
            (
                Params {
                    m_rot: f64::INFINITY,
                    ..base
                },
                "m_rot",
            ),
            (Params { f1: -0.1, ..base }, "F1"),
            (
                Params {
                    f1: f64::NAN,
                    ..base
                },
                "F1",
            ),
            (
                Params {
                    m: 1.5e308,
                    m_rot: 1e308,
                    g: 0.0,
                    ..base
                },
                "m+m_rot",
            ),
        ] {
            assert_eq!(p.check().unwrap_err().name, name);
        }
        assert_eq!(
            Params {
                m_rot: 100.0,
                f1: 30.0,
                ..base
            }
            .check(),
            Ok(())
        );
        assert_eq!(base.inertial_mass().to_bits(), base.m.to_bits());
    }

    mod windy_composition {
        use super::*;
        use proptest::prelude::*;

        fn params() -> impl Strategy<Value = Params> {
            (
                300.0..5000.0f64,
                prop_oneof![Just(0.0), 0.0..0.05f64],
                prop_oneof![Just(0.0), 0.1..1.0f64],
                prop_oneof![Just(0.0), 0.0..300.0f64],
                prop_oneof![Just(0.0), 0.0..100.0f64],
            )
                .prop_map(|(m, cr, c_d, m_rot, f1)| Params {
                    m,
                    cr,
                    c_d,
                    m_rot,
                    f1,
                    ..Params::default()
                })
        }

        fn inputs() -> impl Strategy<Value = Inputs> {
            (
                prop_oneof![Just(0.0), 0.0..5000.0f64],
                prop_oneof![Just(0.0), 0.0..8000.0f64],
                prop_oneof![Just(0.0), -0.4..0.4f64],
                prop_oneof![Just(0.0), -40.0..40.0f64],
            )
                .prop_map(|(f_traction, f_brake, theta, v_wind)| Inputs {
                    f_traction,
                    f_brake,
                    theta,
                    v_wind,
                })
        }

        proptest! {
            #[test]
            fn windy_advance_composes(
                p in params(),
                u in inputs(),
                v0 in prop_oneof![Just(0.0), -60.0..60.0f64],
                h1 in (-6.0..3.0f64).prop_map(|e| 10f64.powf(e)),
                h2 in (-6.0..3.0f64).prop_map(|e| 10f64.powf(e)),
            ) {
                let s0 = State { x: 0.0, v: v0 };
                let (whole, e_whole) = advance_with_energy(&p, &u, s0, h1 + h2);
                let (mid, e1) = advance_with_energy(&p, &u, s0, h1);
                let (parts, e2) = advance_with_energy(&p, &u, mid, h2);
                let v_scale = whole.v.abs().max(mid.v.abs()).max(v0.abs()).max(u.v_wind.abs());
                let x_scale = whole.x.abs().max(mid.x.abs());
                prop_assert!((whole.v - parts.v).abs() <= 1e-11 * v_scale,
                    "v: {whole:?} vs {parts:?} (mid {mid:?})");
                prop_assert!((whole.x - parts.x).abs() <= 1e-11 * x_scale,
                    "x: {whole:?} vs {parts:?} (mid {mid:?})");
                let mut sum = e1;
                sum += e2;
                let e_scale = e_whole.traction.abs() + e_whole.brake + e_whole.roll
                    + e_whole.linear + e_whole.aero.abs() + e_whole.potential.abs()
                    + 0.5 * p.inertial_mass() * v_scale * v_scale * 1e-3;
                for (a, b) in flows(&e_whole).iter().zip(flows(&sum).iter()) {
                    prop_assert!((a - b).abs() <= 1e-10 * e_scale, "{e_whole:?} vs {sum:?}");
                }
            }
        }
    }

    /// Rough cost per step of the general path, release build: `cargo test --release --lib
    /// model::tests::cost_windy -- --ignored --nocapture`.
    #[test]
    #[ignore]
    fn cost_windy() {
        let p = Params {
            f1: 10.0,
            m_rot: 60.0,
            ..Params::default()
        };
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
