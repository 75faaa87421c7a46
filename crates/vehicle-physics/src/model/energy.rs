//! The energy flows of a step, each the closed-form integral of its power.

use super::closed_form::{expm1_over, one_minus_expm1_over};
use super::forces::{Forces, Setup};
use super::wind::Seg;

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
    /// The power of each flow, W, at speed `v` under the forces `f` (of [`forces`](crate::forces), or of a
    /// Model Exchange mode) and the traction `f_traction`: the rates whose integrals over a step
    /// are the flows [`advance_with_energy`](crate::advance_with_energy) computes in closed form, with its signs. Traction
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

impl Energy {
    /// Books one motion segment: distance `y` in direction `sigma` with net force `f` along the
    /// motion, from speed `u0`. Brake, roll, traction and slope forces are constant over it, so
    /// their work is force times distance; only drag needs [`aero_loss`].
    #[allow(clippy::too_many_arguments)]
    #[inline]
    pub(super) fn add_segment(
        &mut self,
        c: &Setup,
        f_t: f64,
        m: f64,
        sigma: f64,
        f: f64,
        u0: f64,
        y: f64,
    ) {
        self.traction += f_t * sigma * y;
        self.brake += c.brake * y;
        self.roll += c.roll * y;
        self.potential += c.slope * sigma * y;
        self.aero += aero_loss(m, c.k, f, u0, y);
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

impl Energy {
    /// Books one general segment in direction `sigma`: the constant forces' work is force times
    /// distance; the linear loss and the aero work come with the segment.
    #[inline]
    pub(super) fn add_general(&mut self, c: &Setup, f_t: f64, sigma: f64, sg: &Seg) {
        let y = sg.y;
        self.traction += f_t * sigma * y;
        self.brake += c.brake * y;
        self.roll += c.roll * y;
        self.potential += c.slope * sigma * y;
        self.linear += sg.e_linear;
        self.aero += sg.e_aero;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::test_support::*;
    use crate::model::*;

    /// A random drive of 50 000 steps from rest per parameter set, all drawn from one sequence
    /// seeded with `seed`: piecewise constant inputs (and, if `wind`, a head- or tailwind) and
    /// step sizes, stops, hills, reversals. The worst balance error of a step, and that of a
    /// whole run (each run's asserted below 1e-9).
    fn random_drives_balance(seed: u64, ps: &[Params], wind: bool) -> (f64, f64) {
        let mut rng = Rng(seed);
        let (mut worst_step, mut worst_run) = (0.0_f64, 0.0_f64);
        for p in ps {
            let me = p.inertial_mass();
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
            worst_run = worst_run.max(err);
        }
        (worst_step, worst_run)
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
        // A random drive with drag and one without: piecewise constant inputs and step sizes,
        // stops, hills, reversals.
        let no_drag = Params {
            c_d: 0.0,
            ..Params::default()
        };
        let (step, run) =
            random_drives_balance(0x9E37_79B9_7F4A_7C15, &[Params::default(), no_drag], false);
        worst_step = worst_step.max(step);
        worst_run = worst_run.max(run);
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
    fn windy_energy_balances_over_long_runs() {
        let (worst_step, worst_run) = random_drives_balance(
            0x5EED,
            &[
                Params::with_m_rot_and_f1(60.0, 25.0),
                Params {
                    f1: 25.0,
                    c_d: 0.0,
                    ..Params::default()
                },
                Params {
                    m_rot: 100.0,
                    ..Params::default()
                },
            ],
            true,
        );
        eprintln!("windy energy balance: per step {worst_step:.1e}, per run {worst_run:.1e}");
        assert!(worst_step < 1e-12, "{worst_step:e}");
    }
}
