//! The forces at one instant and their exact Jacobian.

use super::params::{Inputs, Params};
use crate::road_load::RoadLoad;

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

/// The force constants of one step, shared by [`forces`] and [`advance`] so both read the inputs
/// the same way.
pub(super) struct Setup {
    /// Driving force `D = F_t - m g sin(theta)`, N, signed along `+x`.
    pub(super) d: f64,
    /// Gravity's pull down the road, `m g sin(theta)`, N: positive uphill, where it acts along `-x`.
    pub(super) slope: f64,
    /// Rolling resistance magnitude `Cr m g max(cos(theta), 0)`, N, >= 0.
    pub(super) roll: f64,
    /// Brake magnitude, N, >= 0.
    pub(super) brake: f64,
    /// `R = brake + roll`, the force that opposes motion or holds the car.
    pub(super) resist: f64,
    /// Drag constant `k`, kg/m.
    pub(super) k: f64,
}

impl Setup {
    #[inline]
    pub(super) fn new(p: &Params, u: &Inputs) -> Setup {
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
pub(super) fn paper_model(p: &Params, u: &Inputs) -> bool {
    ((p.m_rot.to_bits() | p.f1.to_bits() | u.v_wind.to_bits()) << 1) == 0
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
    if paper_model(p, u) {
        // The paper's model, exactly as it always was computed (bit for bit).
        return if v == 0.0 {
            at_rest(&c, c.d, 0.0, p.m)
        } else {
            moving(p, u, &c, v, v.signum())
        };
    }
    let me = p.inertial_mass();
    let w = u.v_wind;
    if v == 0.0 {
        let f_aero = -c.k * w * w.abs();
        at_rest(&c, c.d + f_aero, f_aero, me)
    } else {
        moving(p, u, &c, v, v.signum())
    }
}

/// The forces at standstill with the driving force `ds` (traction, slope and the wind's force
/// `f_aero` on the parked car) and the inertia `me`: held (`|ds| <= R`), with the static
/// friction actually needed, rolling resistance first; or starting in the direction of `ds`
/// (see [`forces`]).
#[inline(always)]
fn at_rest(c: &Setup, ds: f64, f_aero: f64, me: f64) -> Forces {
    let f_slope = -c.slope;
    if ds.abs() <= c.resist {
        // min/max rather than clamp: no panic even for unchecked (negative) parameters.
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::test_support::*;
    use crate::model::*;

    /// The exact Jacobian of `forces` at `(u, v)` against central finite differences, in the
    /// first `columns` inputs (`F_traction`, `F_brake`, `theta`, `v_wind`) and, moving, in `v`.
    fn check_against_finite_differences(p: &Params, u: Inputs, v: f64, columns: usize) {
        let j = forces_jacobian(p, &u, v).expect("differentiable here");
        // Where the car moves at the wind's speed (v + w = 0) the second derivative of
        // k q|q| jumps: the central difference is off by k h there.
        let kink = |h: f64| {
            if v != 0.0 && v + u.v_wind == 0.0 {
                p.drag_k() * h
            } else {
                0.0
            }
        };
        for col in 0..columns {
            let h = [1e-3, 1e-3, 1e-7, 1e-6][col];
            let (mut up, mut dn) = (u, u);
            match col {
                0 => (up.f_traction, dn.f_traction) = (u.f_traction + h, u.f_traction - h),
                1 => (up.f_brake, dn.f_brake) = (u.f_brake + h, u.f_brake - h),
                2 => (up.theta, dn.theta) = (u.theta + h, u.theta - h),
                _ => (up.v_wind, dn.v_wind) = (u.v_wind + h, u.v_wind - h),
            }
            let (fu, fd) = (forces(p, &up, v), forces(p, &dn, v));
            for (name, got, hi, lo) in [
                ("a", j.a[col], fu.a, fd.a),
                ("f_aero", j.f_aero[col], fu.f_aero, fd.f_aero),
                ("f_roll", j.f_roll[col], fu.f_roll, fd.f_roll),
                ("f_slope", j.f_slope[col], fu.f_slope, fd.f_slope),
                ("f_brake", j.f_brake[col], fu.f_brake, fd.f_brake),
                ("f_linear", j.f_linear[col], fu.f_linear, fd.f_linear),
            ] {
                let fd = (hi - lo) / (2.0 * h);
                assert!(
                    (got - fd).abs() <= 1e-6 * fd.abs().max(1e-3) + kink(h),
                    "{name} column {col} at {u:?}, v = {v}: {got} vs FD {fd}"
                );
            }
        }
        if v != 0.0 {
            let h = 1e-6 * v.abs();
            let fd = (forces(p, &u, v + h).a - forces(p, &u, v - h).a) / (2.0 * h);
            assert!(
                (j.da_dv - fd).abs() <= 1e-6 * fd.abs() + kink(h) / p.inertial_mass(),
                "da/dv {} vs {fd}",
                j.da_dv
            );
        }
    }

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
            check_against_finite_differences(&p, u, v, 3);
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

    /// Central finite differences of `forces` against `forces_jacobian` with `F1`, `m_rot` and
    /// wind, all four input columns, moving (head- and tailwind, also at `v + w = 0`) and held.
    #[test]
    fn windy_forces_jacobian_matches_finite_differences() {
        let p = Params::with_m_rot_and_f1(70.0, 12.0);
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
            check_against_finite_differences(&p, u, v, 4);
        }
    }

    #[test]
    fn windy_forces_follow_the_sign_conventions() {
        let p = Params::with_m_rot_and_f1(50.0, 10.0);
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
}
