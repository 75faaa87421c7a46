//! The road load and the measured limits: each written once, here.
//!
//! The FMU's step ([`crate::model`]), the paper's force demand, the driver's feedforward, the
//! linearization's trim point and the J2951 ratings all call [`RoadLoad`]; the FMU's limit flag
//! and clipping and the driver's saturation call [`Limits`].

use crate::model::Params;

/// The resistance the road and the air put up against the car on slope `theta`, split as the
/// dynamics needs it: the slope force is signed, rolling resistance acts as friction, drag goes
/// with the square of the speed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RoadLoad {
    /// Gravity's pull down the road, `m g sin(theta)`, N: positive uphill, where it acts along `-x`.
    pub slope_n: f64,
    /// Rolling resistance magnitude `Cr m g max(cos(theta), 0)`, N, >= 0. The normal force cannot
    /// pull: beyond `|theta| = pi/2` the car has left the road and rolling resistance is zero
    /// rather than negative.
    pub roll_n: f64,
    /// Drag constant `k = 1/2 rho_a C_d A_f`, kg/m: `F_aero = k v|v|`.
    pub drag_k: f64,
}

impl RoadLoad {
    /// The road load of the vehicle `p` on slope `theta` (rad, positive uphill).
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
            drag_k: p.drag_k(),
        }
    }

    /// The force that holds a car moving forward at `v >= 0` at constant speed, N:
    /// `Cr m g cos(theta) + m g sin(theta) + k v²`.
    #[inline]
    pub fn at(&self, v: f64) -> f64 {
        self.roll_n + self.slope_n + self.drag_k * v * v
    }

    /// The same force averaged over a speed ramp from `v0` to `v1` (both >= 0) traversed at
    /// constant acceleration: the mean of `v²` over the ramp is `(v0² + v0 v1 + v1²) / 3`.
    #[inline]
    pub fn mean_over_ramp(&self, v0: f64, v1: f64) -> f64 {
        self.roll_n + self.slope_n + self.drag_k * (v0 * v0 + v0 * v1 + v1 * v1) / 3.0
    }

    /// The road load as the coefficients of `F = A + B v + C v²` that coastdown tests and the
    /// EPA's test-car lists publish.
    pub fn coefficients(&self) -> RoadLoadCoefficients {
        RoadLoadCoefficients {
            a_n: self.roll_n + self.slope_n,
            b_n_per_mps: 0.0,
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
