//! The body as a hybrid system for a host's integrator (FMI Model Exchange): the right-hand side
//! `(dx/dt, dv/dt)` in a discrete [`Mode`], the event indicator that locates a stop or a
//! breakaway, and the event update. No FMI here: the binding maps these onto the standard.
//!
//! The modes carry what the closed-form step ([`crate::advance`]) decides inside a step:
//!
//! - [`Mode::Forward`], [`Mode::Backward`]: moving, brake and rolling resistance against the
//!   direction of the mode. The acceleration is that of [`crate::forces`] at the same speed; it is
//!   continued smoothly through `v = 0` (the direction does not flip with the sign of `v`), so the
//!   solver sees no discontinuity before the stop event it locates with the indicator `v` (or
//!   `-v`).
//! - [`Mode::Held`]: at standstill, static friction holds the car: `dx/dt = dv/dt = 0`. The
//!   indicator `R - |D_s|` (brake plus rolling resistance minus the driving force at rest) turns
//!   negative when the driving force breaks the car away.
//!
//! [`event_update`] is the event iteration's step: at a stop (`v` reached 0 against the mode's
//! direction) the car is held if static friction can hold it, or rolls back (the net force at
//! rest points the other way); held, it breaks away in the direction of `D_s` once
//! `|D_s| > R`. It settles in one update: applied to its own result it changes nothing.

use crate::model::{
    Energy, Forces, ForcesJacobian, Inputs, Params, State, forces, forces_jacobian, moving_forces,
    moving_forces_jacobian, standstill_balance,
};

/// The discrete state of the hybrid body.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Moving forward (`v >= 0`), or about to: brake and rolling resistance act along `-x`.
    Forward,
    /// Rolling back (`v <= 0`): brake and rolling resistance act along `+x`.
    Backward,
    /// At standstill, held by static friction.
    Held,
}

impl Mode {
    /// The direction of motion, +1 or -1; 0 when held.
    fn sign(self) -> f64 {
        match self {
            Mode::Forward => 1.0,
            Mode::Backward => -1.0,
            Mode::Held => 0.0,
        }
    }

    /// The mode of a car at speed `v` with the inputs `u`: the direction of `v` while moving; at
    /// standstill held, or moving off in the direction of the driving force when it exceeds
    /// static friction (the branches of [`forces`] at `v = 0`).
    pub fn at(p: &Params, u: &Inputs, v: f64) -> Mode {
        if v > 0.0 {
            Mode::Forward
        } else if v < 0.0 {
            Mode::Backward
        } else {
            at_rest(p, u)
        }
    }
}

/// At standstill: held while `|D_s| <= R`, else moving off in the direction of `D_s`.
fn at_rest(p: &Params, u: &Inputs) -> Mode {
    let (ds, resist) = standstill_balance(p, u);
    if ds.abs() <= resist {
        Mode::Held
    } else if ds > 0.0 {
        Mode::Forward
    } else {
        Mode::Backward
    }
}

/// The forces in `mode` at speed `v`. Moving, those of [`forces`] with brake and rolling
/// resistance against the mode's direction (identical to [`forces`] whenever `v` has that
/// direction); held, those of [`forces`] at rest with the acceleration 0 (until the event
/// update lets the car break away).
pub fn forces_in_mode(p: &Params, u: &Inputs, mode: Mode, v: f64) -> Forces {
    match mode {
        Mode::Held => Forces {
            a: 0.0,
            ..forces(p, u, 0.0)
        },
        Mode::Forward | Mode::Backward => moving_forces(p, u, v, mode.sign()),
    }
}

/// The right-hand side `(dx/dt, dv/dt)` in `mode` at state `s`.
pub fn derivatives(p: &Params, u: &Inputs, mode: Mode, s: State) -> (f64, f64) {
    match mode {
        Mode::Held => (0.0, 0.0),
        _ => (s.v, forces_in_mode(p, u, mode, s.v).a),
    }
}

/// The rates of the energy flows in `mode` at speed `v` ([`Energy::rates`] of the mode's
/// forces, the brake and rolling resistance in the mode's direction): the derivatives of the
/// energy states under Model Exchange. Held: none (the car does not move).
pub fn powers(p: &Params, u: &Inputs, mode: Mode, v: f64) -> Energy {
    match mode {
        Mode::Held => Energy::default(),
        _ => Energy::rates(&forces_in_mode(p, u, mode, v), u.f_traction, v),
    }
}

/// The partial derivatives of the right-hand side and of the outputs in a mode: of its forces
/// ([`forces_in_mode`]) and of the rates of the energy flows ([`powers`]), with respect to the
/// inputs `(F_traction, F_brake, theta, v_wind)` and the speed `v`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModeJacobian {
    /// The forces' rows with respect to the inputs, and `da/dv`.
    pub forces: ForcesJacobian,
    /// `d f_aero / dv` and `d f_linear / dv` (the other forces do not depend on the speed).
    pub df_aero_dv: f64,
    pub df_linear_dv: f64,
    /// The rates' partial derivatives: `rates[k]` with respect to `F_traction`, `F_brake`,
    /// `theta`, `v_wind` (k = 0 to 3) and `v` (k = 4), each as an [`Energy`] of rates.
    pub rates: [Energy; 5],
}

/// The exact [`ModeJacobian`] in `mode` at speed `v`, in the interior of the mode: moving,
/// wherever the expression of the mode's direction holds (it is smooth in `v` and the inputs,
/// also through `v = 0`); held, `None` on the edge of static friction (where
/// [`forces_jacobian`] is not differentiable at rest), and every rate and `da/dv` 0.
pub fn jacobian(p: &Params, u: &Inputs, mode: Mode, v: f64) -> Option<ModeJacobian> {
    match mode {
        Mode::Held => {
            let forces = forces_jacobian(p, u, 0.0)?;
            Some(ModeJacobian {
                // forces_in_mode: those of forces at rest with the acceleration 0.
                forces: ForcesJacobian {
                    a: [0.0; 4],
                    da_dv: 0.0,
                    ..forces
                },
                df_aero_dv: 0.0,
                df_linear_dv: 0.0,
                rates: [Energy::default(); 5],
            })
        }
        Mode::Forward | Mode::Backward => {
            let j = moving_forces_jacobian(p, u, v, mode.sign());
            let f = forces_in_mode(p, u, mode, v);
            // f_aero = -k (v + w)|v + w|: its v derivative is its wind derivative.
            let df_aero_dv = j.f_aero[3];
            let df_linear_dv = -p.f1;
            // Energy::rates: traction F_t v, the others -f v.
            let mut rates = [Energy::default(); 5];
            for (k, r) in rates.iter_mut().enumerate().take(4) {
                *r = Energy {
                    traction: if k == 0 { v } else { 0.0 },
                    brake: -v * j.f_brake[k],
                    roll: -v * j.f_roll[k],
                    aero: -v * j.f_aero[k],
                    potential: -v * j.f_slope[k],
                    linear: -v * j.f_linear[k],
                };
            }
            rates[4] = Energy {
                traction: u.f_traction,
                brake: -f.f_brake,
                roll: -f.f_roll,
                aero: -f.f_aero - v * df_aero_dv,
                potential: -f.f_slope,
                linear: -f.f_linear - v * df_linear_dv,
            };
            Some(ModeJacobian {
                forces: j,
                df_aero_dv,
                df_linear_dv,
                rates,
            })
        }
    }
}

/// The value the event indicator takes where it would be exactly 0: at the start of a mode
/// (the speed is exactly 0 after a stop, a breakaway or an initialization at rest) or for a car
/// held exactly on the edge of static friction. Positive: the side of the mode the car is in.
pub const INDICATOR_AT_ZERO: f64 = 1e-12;

/// The event indicator in `mode`: its sign changes at the event the mode waits for. Moving, the
/// speed along the mode's direction (the stop at `v = 0`); held, `R - |D_s|` (breakaway when
/// negative). Where that is exactly 0 it is [`INDICATOR_AT_ZERO`] instead.
///
/// An indicator of exactly 0 at the start of a mode is no sign an importer can compare with.
/// FMIL's checker looks for `z * z_prev < 0` with `z_prev` taken at the last event, so it would
/// never see the stop that follows a start at rest (the car braked backwards); importers that
/// follow the standard's domains (`z > 0` / `z <= 0`) would see a spurious event at the first
/// step. So the indicator is positive wherever the car is in its mode, negative past the mode's
/// event, and the domains are those of the mode itself: no speed or force band is added.
pub fn event_indicator(p: &Params, u: &Inputs, mode: Mode, s: State) -> f64 {
    let z = match mode {
        Mode::Held => {
            let (ds, resist) = standstill_balance(p, u);
            resist - ds.abs()
        }
        _ => mode.sign() * s.v,
    };
    if z == 0.0 { INDICATOR_AT_ZERO } else { z }
}

/// The event update: the mode and state after an event at state `s` in `mode`.
///
/// - Moving, when the speed reached 0 or crossed it against the mode's direction (the solver
///   locates the stop to its tolerance, on either side): the speed is set to exactly 0 and the
///   car is held, or rolls the other way when the net force at rest points there.
/// - Held: the car breaks away in the direction of `D_s` when `|D_s| > R`, from `v = 0`.
/// - Otherwise nothing changes. The result is a fixed point: updating it again changes nothing.
pub fn event_update(p: &Params, u: &Inputs, mode: Mode, s: State) -> (Mode, State) {
    match mode {
        Mode::Held => (at_rest(p, u), State { x: s.x, v: 0.0 }),
        // At rest the mode is that of a car at rest: held, rolling the other way, or (just
        // after a breakaway, or when the inputs jumped at the event) on in the same direction.
        _ if mode.sign() * s.v <= 0.0 => (at_rest(p, u), State { x: s.x, v: 0.0 }),
        _ => (mode, s),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::advance;
    use crate::model::test_support::windy;

    fn cases() -> Vec<(Params, Inputs)> {
        let paper = Params::default();
        let ext = Params::with_m_rot_and_f1(40.0, 3.5);
        let mut out = Vec::new();
        for p in [paper, ext] {
            for u in [
                Inputs::still_air(2000.0, 0.0, 0.0),
                Inputs::still_air(0.0, 1500.0, 0.0),
                Inputs::still_air(0.0, 0.0, 0.08),
                Inputs::still_air(300.0, 100.0, -0.05),
                Inputs::still_air(0.0, 3000.0, 0.1),
                windy(500.0, 0.0, 0.02, 6.0),
                windy(0.0, 0.0, 0.0, -12.0),
            ] {
                out.push((p, u));
            }
        }
        out
    }

    /// Moving in the direction of its speed, the right-hand side is the acceleration of
    /// `forces`, bit for bit, and dx/dt is the speed.
    #[test]
    fn rhs_is_the_acceleration_of_forces() {
        for (p, u) in cases() {
            for v in [-30.0, -1.0, -1e-9, 1e-300, 0.5, 12.0, 45.0] {
                let mode = Mode::at(&p, &u, v);
                let s = State { x: 7.0, v };
                let (dx, dv) = derivatives(&p, &u, mode, s);
                assert_eq!(dx, v);
                assert_eq!(dv.to_bits(), forces(&p, &u, v).a.to_bits(), "{u:?} v = {v}");
                assert_eq!(forces_in_mode(&p, &u, mode, v), forces(&p, &u, v));
            }
            // At rest: held gives 0 as forces does; moving off gives forces' acceleration to
            // rounding (D_s - R summed in another order).
            let mode = Mode::at(&p, &u, 0.0);
            let (_, dv) = derivatives(&p, &u, mode, State::default());
            let a = forces(&p, &u, 0.0).a;
            assert!((dv - a).abs() <= 1e-15 * a.abs(), "{u:?}: {dv} vs {a}");
            assert_eq!(mode == Mode::Held, a == 0.0, "{u:?}");
        }
    }

    /// The powers in a mode are the rates of Co-Simulation's closed-form energy flows: along
    /// the exact trajectory of a step without a stop, Simpson's rule over `powers` gives
    /// [`crate::advance_with_energy`]'s flows, every one, to 1e-9 of the largest. Held: none.
    #[test]
    fn powers_are_the_rates_of_the_closed_form_energy_flows() {
        let mut checked = 0;
        for (p, u) in cases() {
            for v0 in [-20.0, -3.0, 4.0, 25.0] {
                let s0 = State { x: 1.0, v: v0 };
                let h = 1.5;
                let (end, flows) = crate::advance_with_energy(&p, &u, s0, h);
                if end.v.signum() != v0.signum() || end.v == 0.0 {
                    continue; // a stop inside: another mode after it
                }
                let mode = Mode::at(&p, &u, v0);
                let n = 2000;
                let dt = h / n as f64;
                let rate = |k: usize| {
                    let v = crate::advance(&p, &u, s0, k as f64 * dt).v;
                    energy_terms(&powers(&p, &u, mode, v))
                };
                let mut sum = [0.0; 6];
                for k in 0..=n {
                    let w = if k == 0 || k == n {
                        1.0
                    } else if k % 2 == 1 {
                        4.0
                    } else {
                        2.0
                    };
                    for (acc, r) in sum.iter_mut().zip(rate(k)) {
                        *acc += w * r * dt / 3.0;
                    }
                }
                let exact = energy_terms(&flows);
                let scale = exact.iter().fold(0.0_f64, |m, e| m.max(e.abs()));
                for (q, e) in sum.iter().zip(exact) {
                    assert!(
                        (q - e).abs() <= 1e-9 * scale,
                        "{u:?} v0 = {v0}: {sum:?} vs {exact:?}"
                    );
                }
                checked += 1;
            }
            assert_eq!(
                energy_terms(&powers(&p, &u, Mode::Held, 0.0)),
                [0.0; 6],
                "held: no power"
            );
        }
        assert!(checked > 20, "{checked}");
    }

    /// Everything [`jacobian`] differentiates: the mode's acceleration, forces and rates.
    fn in_mode(p: &Params, u: &Inputs, mode: Mode, v: f64) -> [f64; 12] {
        let f = forces_in_mode(p, u, mode, v);
        let r = energy_terms(&powers(p, u, mode, v));
        [
            f.a, f.f_aero, f.f_roll, f.f_slope, f.f_brake, f.f_linear, r[0], r[1], r[2], r[3],
            r[4], r[5],
        ]
    }

    /// [`jacobian`]'s columns in the order of [`in_mode`].
    fn columns(j: &ModeJacobian) -> [[f64; 12]; 5] {
        let f = &j.forces;
        std::array::from_fn(|k| {
            let r = energy_terms(&j.rates[k]);
            let force = |row: [f64; 4], dv: f64| if k < 4 { row[k] } else { dv };
            [
                force(f.a, f.da_dv),
                force(f.f_aero, j.df_aero_dv),
                force(f.f_roll, 0.0),
                force(f.f_slope, 0.0),
                force(f.f_brake, 0.0),
                force(f.f_linear, j.df_linear_dv),
                r[0],
                r[1],
                r[2],
                r[3],
                r[4],
                r[5],
            ]
        })
    }

    /// The Jacobian in each mode against central finite differences of the mode's forces and
    /// rates, with respect to every input and the speed: forward and backward at speeds of
    /// their direction and just past a stop (v = -1e-3 forward: the mode continues through 0),
    /// and held where static friction holds the car.
    #[test]
    fn the_jacobian_in_each_mode_is_the_finite_differences() {
        let mut checked = [0; 3];
        for (p, u) in cases() {
            let mut at = vec![
                (Mode::Forward, 12.0),
                (Mode::Forward, -1e-3),
                (Mode::Backward, -7.0),
                (Mode::Backward, 2e-3),
            ];
            if Mode::at(&p, &u, 0.0) == Mode::Held {
                at.push((Mode::Held, 0.0));
            }
            for (mode, v) in at {
                let j = jacobian(&p, &u, mode, v).expect("interior of the mode");
                let cols = columns(&j);
                for (k, col) in cols.iter().enumerate() {
                    let x0 = [u.f_traction, u.f_brake, u.theta, u.v_wind, v][k];
                    // The aero force -k q|q| is C1, not C2, at air speed q = v + w = 0 (a case
                    // below): a central difference in w or v is off by k h there, so small steps.
                    let kink = (v + u.v_wind).abs() < 1e-3;
                    let h = match k {
                        3 | 4 if kink => 1e-8,
                        2 | 3 => 1e-6,
                        _ => 1e-4 * x0.abs().max(1.0),
                    };
                    let at_x = |x: f64| {
                        let mut w = u;
                        let mut s = v;
                        match k {
                            0 => w.f_traction = x,
                            1 => w.f_brake = x,
                            2 => w.theta = x,
                            3 => w.v_wind = x,
                            _ => s = x,
                        }
                        in_mode(&p, &w, mode, s)
                    };
                    // The brake is a magnitude (clipped at 0): one-sided at 0, where the
                    // forces are linear in it.
                    let (lo_x, span) = if k == 1 && x0 < h {
                        (x0, h)
                    } else {
                        (x0 - h, 2.0 * h)
                    };
                    let (hi, lo) = (at_x(lo_x + span), at_x(lo_x));
                    for i in 0..12 {
                        let fd = (hi[i] - lo[i]) / span;
                        let scale = hi[i].abs().max(lo[i].abs()).max(1.0);
                        assert!(
                            (fd - col[i]).abs() <= 1e-6 * col[i].abs().max(1.0) + 1e-14 * scale / h,
                            "{mode:?} v = {v} {u:?} column {k} row {i}: {} vs {fd}",
                            col[i]
                        );
                    }
                }
                checked[mode as usize] += 1;
            }
        }
        assert!(checked.iter().all(|n| *n >= 4), "{checked:?}");
    }

    fn energy_terms(e: &Energy) -> [f64; 6] {
        [e.traction, e.brake, e.aero, e.roll, e.potential, e.linear]
    }

    /// Continued past the stop (the solver's overshoot), the acceleration keeps the mode's
    /// direction: it is continuous through v = 0, and it differs from `forces` there.
    #[test]
    fn rhs_is_continuous_through_a_stop() {
        let p = Params::default();
        let u = Inputs::still_air(0.0, 1500.0, 0.0);
        let a = |v: f64| derivatives(&p, &u, Mode::Forward, State { x: 0.0, v }).1;
        assert!((a(1e-9) - a(-1e-9)).abs() < 1e-12);
        // forces() flips the brake with the sign of v: 2 (brake + roll) / m apart.
        let jump = forces(&p, &u, 1e-9).a - forces(&p, &u, -1e-9).a;
        assert!(jump < -1.0, "{jump}");
    }

    #[test]
    fn a_stop_while_braking_is_held() {
        let p = Params::default();
        let u = Inputs::still_air(0.0, 1500.0, 0.0);
        let s = State { x: 40.0, v: 3.0 };
        assert!(event_indicator(&p, &u, Mode::Forward, s) > 0.0);
        // Not yet stopped: nothing changes.
        assert_eq!(event_update(&p, &u, Mode::Forward, s), (Mode::Forward, s));
        // Overshoot, and a stop located from above: both held at v = 0.
        for v in [-1e-10, 0.0] {
            let (m, s1) = event_update(&p, &u, Mode::Forward, State { x: 40.0, v });
            assert_eq!((m, s1), (Mode::Held, State { x: 40.0, v: 0.0 }));
            assert!(event_indicator(&p, &u, m, s1) > 0.0);
            assert_eq!(derivatives(&p, &u, m, s1), (0.0, 0.0));
            // Settled: a second update changes nothing.
            assert_eq!(event_update(&p, &u, m, s1), (m, s1));
        }
        // Backward, the same.
        let (m, s1) = event_update(&p, &u, Mode::Backward, State { x: 1.0, v: 1e-12 });
        assert_eq!((m, s1.v), (Mode::Held, 0.0));
    }

    #[test]
    fn a_stop_uphill_without_brake_rolls_back() {
        let p = Params::default();
        let u = Inputs::still_air(0.0, 0.0, 0.08);
        let (m, s1) = event_update(&p, &u, Mode::Forward, State { x: 3.0, v: -1e-11 });
        assert_eq!((m, s1), (Mode::Backward, State { x: 3.0, v: 0.0 }));
        let (_, dv) = derivatives(&p, &u, m, s1);
        assert!(dv < 0.0);
        assert_eq!(event_update(&p, &u, m, s1), (m, s1));
        // The closed form does the same: from rest it rolls back.
        assert!(advance(&p, &u, s1, 1.0).v < 0.0);
    }

    /// Every mode starts with a positive indicator, also at exactly v = 0 and on the exact
    /// balance of static friction, and its event makes it negative: an importer that compares
    /// signs with the indicator at the last event (FMIL's checker) or at the start sees each
    /// event, and one that follows the domains z > 0 / z <= 0 sees no spurious one.
    #[test]
    fn every_mode_starts_with_a_positive_indicator() {
        let p = Params::default();
        let rest = State { x: 3.0, v: 0.0 };
        let (_, resist) = standstill_balance(&p, &Inputs::still_air(0.0, 0.0, 0.0));
        let cases = [
            // Breakaway forward, roll-back, held by the brake, on the exact balance.
            (Inputs::still_air(2000.0, 0.0, 0.0), Mode::Forward),
            (Inputs::still_air(0.0, 0.0, 0.2), Mode::Backward),
            (Inputs::still_air(0.0, 3000.0, 0.1), Mode::Held),
            (Inputs::still_air(resist, 0.0, 0.0), Mode::Held),
        ];
        for (u, want) in cases {
            let (m, s) = event_update(&p, &u, Mode::Held, rest);
            assert_eq!(m, want, "{u:?}");
            let z = event_indicator(&p, &u, m, s);
            assert!(z > 0.0, "{m:?} at rest: z = {z}");
        }
        // Moving, past the mode's event the indicator is negative.
        let brake = Inputs::still_air(0.0, 3000.0, 0.0);
        assert!(event_indicator(&p, &brake, Mode::Forward, State { x: 0.0, v: -1e-12 }) < 0.0);
        assert!(event_indicator(&p, &brake, Mode::Backward, State { x: 0.0, v: 1e-12 }) < 0.0);
    }

    #[test]
    fn breakaway_from_held_when_the_driving_force_exceeds_static_friction() {
        let p = Params::default();
        let s = State { x: 5.0, v: 0.0 };
        let (_, resist) = standstill_balance(&p, &Inputs::still_air(0.0, 400.0, 0.0));
        // Just below and just above brake + rolling resistance.
        let hold = Inputs::still_air(resist * (1.0 - 1e-9), 400.0, 0.0);
        let go = Inputs::still_air(resist * (1.0 + 1e-9), 400.0, 0.0);
        assert!(event_indicator(&p, &hold, Mode::Held, s) > 0.0);
        assert!(event_indicator(&p, &go, Mode::Held, s) < 0.0);
        assert_eq!(event_update(&p, &hold, Mode::Held, s), (Mode::Held, s));
        assert_eq!(event_update(&p, &go, Mode::Held, s), (Mode::Forward, s));
        let (_, dv) = derivatives(&p, &go, Mode::Forward, s);
        assert!(dv > 0.0);
        // Downhill with the brake released: away backward... and forward downhill.
        let down = Inputs::still_air(0.0, 0.0, -0.1);
        assert_eq!(event_update(&p, &down, Mode::Held, s).0, Mode::Forward);
        let up = Inputs::still_air(0.0, 10.0, 0.1);
        assert_eq!(event_update(&p, &up, Mode::Held, s).0, Mode::Backward);
        // A tailwind pushing the parked car.
        let wind = windy(0.0, 0.0, 0.0, -40.0);
        assert_eq!(event_update(&p, &wind, Mode::Held, s).0, Mode::Forward);
    }

    /// An explicit Euler integration of the hybrid system with located events follows the
    /// closed form through a braking stop and a roll-back, to the integration error.
    #[test]
    fn integrated_hybrid_system_follows_the_closed_form() {
        let p = Params::default();
        // Braking to a stop on an uphill slope strong enough to roll back once released.
        let u = Inputs::still_air(0.0, 300.0, 0.06);
        let h = 1e-4;
        let (mut s, mut mode) = (State { x: 0.0, v: 8.0 }, Mode::Forward);
        let mut t = 0.0;
        let mut stop_t = None;
        while t < 20.0 - 1e-12 {
            // Second-order (Heun) step, events located by linear interpolation of v.
            let (dx0, dv0) = derivatives(&p, &u, mode, s);
            let mid = State {
                x: s.x + h * dx0,
                v: s.v + h * dv0,
            };
            let (dx1, dv1) = derivatives(&p, &u, mode, mid);
            let next = State {
                x: s.x + h / 2.0 * (dx0 + dx1),
                v: s.v + h / 2.0 * (dv0 + dv1),
            };
            let z0 = event_indicator(&p, &u, mode, s);
            let z1 = event_indicator(&p, &u, mode, next);
            if z0 > 0.0 && z1 <= 0.0 && stop_t.is_none() {
                stop_t = Some(t + h * z0 / (z0 - z1));
            }
            s = next;
            t += h;
            if z1 <= 0.0 {
                (mode, s) = event_update(&p, &u, mode, s);
            }
        }
        let exact = advance(&p, &u, State { x: 0.0, v: 8.0 }, 20.0);
        assert_eq!(mode, Mode::Backward);
        assert!((s.v - exact.v).abs() < 1e-3, "{s:?} vs {exact:?}");
        assert!((s.x - exact.x).abs() < 1e-2, "{s:?} vs {exact:?}");
        // The stop: where the closed form reaches 0 (dv/dt constant before it, no drag term
        // is small: compare with the closed form's speed just before and after).
        let t_stop = stop_t.unwrap();
        let before = advance(&p, &u, State { x: 0.0, v: 8.0 }, t_stop - 1e-3);
        let after = advance(&p, &u, State { x: 0.0, v: 8.0 }, t_stop + 1e-3);
        assert!(before.v > 0.0 && after.v <= 0.0, "{before:?} {after:?}");
    }
}
