//! The road load and the measured limits: each written once, here.
//!
//! The FMU's step ([`crate::model`]), the paper's force demand, the driver's feedforward, the
//! linearization's trim point and the J2951 ratings all call [`RoadLoad`]; the FMU's limit flag
//! and clipping and the driver's saturation call [`Limits`].

use crate::model::Params;

/// The resistance the road and the air put up against the car on slope `theta`, split as the
/// dynamics needs it: the slope force is signed, rolling resistance acts as friction, the linear
/// term `F1 v` is viscous, drag goes with the square of the air speed.
///
/// The wind is a field ([`RoadLoad::with_wind`], still air from [`RoadLoad::new`]) rather than an
/// argument of [`RoadLoad::at`], because the callers (the demand, the feedforward, the trim
/// point) hold one road load for a whole run and ask it for many speeds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RoadLoad {
    /// Gravity's pull down the road, `m g sin(theta)`, N: positive uphill, where it acts along `-x`.
    pub slope_n: f64,
    /// Rolling resistance magnitude `Cr m g max(cos(theta), 0)`, N, >= 0. The normal force cannot
    /// pull: beyond `|theta| = pi/2` the car has left the road and rolling resistance is zero
    /// rather than negative.
    pub roll_n: f64,
    /// The linear road-load term `F1`, N/(m/s), >= 0: `F_linear = F1 v`, zero at standstill.
    pub linear_n_per_mps: f64,
    /// Drag constant `k = 1/2 rho_a C_d A_f`, kg/m: `F_aero = k (v + v_wind)|v + v_wind|`.
    pub drag_k: f64,
    /// The wind speed, m/s, headwind positive: the air speed is `v + v_wind`.
    pub v_wind: f64,
}

impl RoadLoad {
    /// The road load of the vehicle `p` on slope `theta` (rad, positive uphill), in still air.
    #[inline]
    pub fn new(p: &Params, theta: f64) -> RoadLoad {
        // theta = 0 is the common case; skip the trigonometry for it.
        let (sin, cos) = if theta == 0.0 {
            (0.0, 1.0)
        } else {
            (libm::sin(theta), libm::cos(theta))
        };
        let mg = p.m * p.g;
        RoadLoad {
            slope_n: mg * sin,
            roll_n: p.cr * mg * cos.max(0.0),
            linear_n_per_mps: p.f1,
            drag_k: p.drag_k(),
            v_wind: 0.0,
        }
    }

    /// The same road load in a wind of `v_wind` m/s (headwind positive).
    #[inline]
    pub fn with_wind(self, v_wind: f64) -> RoadLoad {
        RoadLoad { v_wind, ..self }
    }

    /// The drag along `-x` of a car moving at `v`, N: `k (v + v_wind)|v + v_wind|`. Negative when a
    /// tailwind faster than the car pushes it.
    #[inline]
    pub fn aero(&self, v: f64) -> f64 {
        let q = v + self.v_wind;
        self.drag_k * q * q.abs()
    }

    /// The force that holds a car moving forward at `v >= 0` at constant speed, N:
    /// `Cr m g cos(theta) + m g sin(theta) + F1 v + k (v + v_wind)|v + v_wind|`.
    ///
    /// In still air and without `F1` this is `roll + slope + k v²` to the bit (`+ 0.0` and
    /// `v|v| = v v` for `v >= 0` are exact).
    #[inline]
    pub fn at(&self, v: f64) -> f64 {
        self.roll_n + self.slope_n + self.linear_n_per_mps * v + self.aero(v)
    }

    /// The same force averaged over a speed ramp from `v0` to `v1` (both >= 0) traversed at
    /// constant acceleration: the mean of `v` is `(v0 + v1) / 2`, and that of `q|q|` for the air
    /// speed `q = v + v_wind` is `(q0² + q0 q1 + q1²) / 3` (signed) while `q` keeps its sign, and
    /// `(q1²|q1| - q0²|q0|) / (3 (q1 - q0))` (the antiderivative `q²|q|/3`) when a tailwind makes
    /// it change sign on the ramp (no cancellation there: `q1 - q0` is `|q1| + |q0|`).
    #[inline]
    pub fn mean_over_ramp(&self, v0: f64, v1: f64) -> f64 {
        let (q0, q1) = (v0 + self.v_wind, v1 + self.v_wind);
        // The mean of q|q| is num / den; `k num / den` in this order keeps the still-air bits.
        let (num, den) = if q0 >= 0.0 && q1 >= 0.0 {
            (q0 * q0 + q0 * q1 + q1 * q1, 3.0)
        } else if q0 <= 0.0 && q1 <= 0.0 {
            (-(q0 * q0 + q0 * q1 + q1 * q1), 3.0)
        } else {
            (q1 * q1 * q1.abs() - q0 * q0 * q0.abs(), 3.0 * (q1 - q0))
        };
        self.roll_n
            + self.slope_n
            + self.linear_n_per_mps * (0.5 * (v0 + v1))
            + self.drag_k * num / den
    }

    /// The road load as the coefficients of `F = A + B v + C v²` that coastdown tests and the
    /// EPA's test-car lists publish: `A = Cr m g cos(theta) + m g sin(theta)`, `B = F1`, `C = k`.
    ///
    /// Still air whatever [`RoadLoad::v_wind`] is: published coefficients are still-air values
    /// (SAE J2263 corrects the coastdown for the wind), and with a tailwind the load is no
    /// quadratic in `v` anyway.
    pub fn coefficients(&self) -> RoadLoadCoefficients {
        RoadLoadCoefficients {
            a_n: self.roll_n + self.slope_n,
            b_n_per_mps: self.linear_n_per_mps,
            c_n_per_mps2: self.drag_k,
        }
    }
}

/// `F_RL = A + B v + C v²`, the road-load form of coastdown tests and SAE J2951.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct RoadLoadCoefficients {
    /// A, N.
    pub a_n: f64,
    /// B, N/(m/s).
    pub b_n_per_mps: f64,
    /// C, N/(m/s)².
    pub c_n_per_mps2: f64,
}

impl RoadLoadCoefficients {
    /// The road load at `v`, N.
    pub fn at(&self, v: f64) -> f64 {
        self.a_n + self.b_n_per_mps * v + self.c_n_per_mps2 * v * v
    }
}

/// The measured limits (paper, Section 2.1): what the car's drivetrain and brakes can deliver.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Limits {
    /// Peak traction force, N: 2500 N on the chassis dynamometer (Fig. 4).
    pub f_traction_max: f64,
    /// Peak brake force, N: 5850 N front + 1610 N rear = 7460 N on the brake tester (Fig. 6).
    pub f_brake_max: f64,
    /// Peak wheel power, W: 124.3 hp on the dynamometer, taken as 92.5 kW.
    pub p_traction_max: f64,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            f_traction_max: 2500.0,
            f_brake_max: 7460.0,
            p_traction_max: 92_500.0,
        }
    }
}

impl Limits {
    /// The traction force the power limit allows at speed `v`, N: `P_max / |v|`, unbounded at
    /// standstill. Traction power is `F |v|` whichever way the car moves.
    #[inline]
    pub fn power_cap(&self, v: f64) -> f64 {
        if v != 0.0 {
            self.p_traction_max / v.abs()
        } else {
            f64::INFINITY
        }
    }

    /// Whether a traction `f_traction` and brake `f_brake` at speed `v` exceed a limit.
    #[inline]
    pub fn exceeded(&self, f_traction: f64, f_brake: f64, v: f64) -> bool {
        f_traction > self.f_traction_max
            || f_brake > self.f_brake_max
            || f_traction * v.abs() > self.p_traction_max
    }

    /// The forces clipped to the limits at speed `v`: `(min(F_t, F_t,max, P_max/|v|),
    /// min(F_b, F_b,max))`.
    #[inline]
    pub fn clip(&self, f_traction: f64, f_brake: f64, v: f64) -> (f64, f64) {
        (
            f_traction.min(self.f_traction_max).min(self.power_cap(v)),
            f_brake.min(self.f_brake_max),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flat_road_load_is_roll_plus_drag() {
        let p = Params::default();
        let rl = RoadLoad::new(&p, 0.0);
        assert_eq!(rl.slope_n, 0.0);
        assert_eq!(rl.roll_n, 0.013 * (1524.0 * 9.81));
        assert_eq!(rl.at(20.0), rl.roll_n + p.drag_k() * 400.0);
        assert_eq!(rl.coefficients().at(20.0), rl.at(20.0));
    }

    #[test]
    fn the_normal_force_never_pulls() {
        let rl = RoadLoad::new(&Params::default(), 2.0);
        assert_eq!(rl.roll_n, 0.0);
        assert!(rl.slope_n > 0.0);
    }

    #[test]
    fn the_ramp_mean_is_the_exact_mean_of_v_squared() {
        let rl = RoadLoad::new(&Params::default(), 0.03);
        // mean of v² over a linear ramp 0 -> 10: 100 / 3.
        let want = rl.roll_n + rl.slope_n + rl.drag_k * 100.0 / 3.0;
        assert!((rl.mean_over_ramp(0.0, 10.0) - want).abs() < 1e-12);
        assert_eq!(rl.mean_over_ramp(7.0, 7.0), rl.at(7.0));
    }

    #[test]
    fn f1_is_the_b_coefficient() {
        let p = Params {
            f1: 12.5,
            ..Params::default()
        };
        let rl = RoadLoad::new(&p, 0.02);
        let co = rl.coefficients();
        assert_eq!(co.b_n_per_mps, 12.5);
        for v in [0.0, 3.0, 27.0] {
            let want = co.at(v);
            assert!((rl.at(v) - want).abs() <= 1e-12 * want.abs());
        }
        // The ramp mean of F1 v is F1 times the mean speed.
        let still = RoadLoad::new(&Params::default(), 0.02);
        let d = rl.mean_over_ramp(4.0, 10.0) - still.mean_over_ramp(4.0, 10.0);
        assert!((d - 12.5 * 7.0).abs() < 1e-12);
    }

    #[test]
    fn headwind_adds_to_the_air_speed_and_tailwind_can_push() {
        let rl = RoadLoad::new(&Params::default(), 0.0);
        let k = rl.drag_k;
        let head = rl.with_wind(5.0);
        assert!((head.at(20.0) - rl.roll_n - k * 625.0).abs() < 1e-12);
        let tail = rl.with_wind(-30.0);
        // The car at 20 m/s in a 30 m/s tailwind: the air pushes it by k 10².
        assert_eq!(tail.aero(20.0), -k * 100.0);
        // Published coefficients are still air.
        assert_eq!(tail.coefficients(), rl.coefficients());
    }

    #[test]
    fn the_ramp_mean_under_wind_is_the_mean_of_q_abs_q() {
        // Midpoint-rule quadrature of k q|q| over the ramp, against the closed forms: both
        // signs of q, and the ramp on which a tailwind makes q change sign.
        let rl = RoadLoad::new(&Params::default(), 0.0);
        for (w, v0, v1) in [
            (4.0, 2.0, 15.0),
            (-25.0, 3.0, 12.0),
            (-8.0, 2.0, 20.0),
            (-8.0, 20.0, 2.0),
        ] {
            let r = rl.with_wind(w);
            let n = 200_000;
            let mean = (0..n)
                .map(|i| {
                    let v = v0 + (v1 - v0) * (i as f64 + 0.5) / n as f64;
                    r.at(v)
                })
                .sum::<f64>()
                / n as f64;
            let got = r.mean_over_ramp(v0, v1);
            assert!(
                (got - mean).abs() <= 1e-7 * got.abs().max(1.0),
                "w {w}, {v0} -> {v1}: {got} vs {mean}"
            );
        }
    }

    #[test]
    fn still_air_without_f1_is_the_old_formula_to_the_bit() {
        let rl = RoadLoad::new(&Params::default(), 0.04);
        for (v0, v1) in [(0.0, 10.0), (13.7, 2.1), (31.0, 31.0)] {
            let old = rl.roll_n + rl.slope_n + rl.drag_k * (v0 * v0 + v0 * v1 + v1 * v1) / 3.0;
            assert_eq!(rl.mean_over_ramp(v0, v1).to_bits(), old.to_bits());
            let old_at = rl.roll_n + rl.slope_n + rl.drag_k * v0 * v0;
            assert_eq!(rl.at(v0).to_bits(), old_at.to_bits());
        }
    }

    #[test]
    fn the_power_cap_binds_above_the_corner_speed() {
        let l = Limits::default();
        assert_eq!(l.power_cap(0.0), f64::INFINITY);
        assert_eq!(l.clip(3000.0, 8000.0, 10.0), (2500.0, 7460.0));
        assert_eq!(l.clip(3000.0, 0.0, 50.0), (1850.0, 0.0));
        assert_eq!(l.clip(3000.0, 0.0, -50.0), (1850.0, 0.0));
        assert!(l.exceeded(2000.0, 0.0, 50.0));
        assert!(!l.exceeded(1800.0, 7460.0, 50.0));
    }
}
