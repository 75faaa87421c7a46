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

// TEMPORARY placeholder so the FMI glue compiles while the exact integrator is written on the
// `wip-physics` branch; replaced by that branch (not committed to main).
pub struct Forces {
    pub a: f64,
    pub f_aero: f64,
    pub f_roll: f64,
    pub f_slope: f64,
    pub f_brake: f64,
}
impl Params {
    pub fn drag_k(&self) -> f64 {
        0.5 * self.rho_a * self.c_d * self.a_f
    }
    pub fn check(&self) -> Result<(), String> {
        if self.m > 0.0 {
            Ok(())
        } else {
            Err("m must be > 0".into())
        }
    }
}
pub fn forces(p: &Params, u: &Inputs, v: f64) -> Forces {
    let f_aero = p.drag_k() * v * v.abs();
    let f_roll = p.cr * p.m * p.g * u.theta.cos() * v.signum();
    let f_slope = p.m * p.g * u.theta.sin();
    let f_brake = u.f_brake * v.signum();
    Forces {
        a: (u.f_traction - f_brake - f_slope - f_roll - f_aero) / p.m,
        f_aero,
        f_roll,
        f_slope,
        f_brake,
    }
}
pub fn advance(p: &Params, u: &Inputs, s: State, h: f64) -> State {
    let a = forces(p, u, s.v).a;
    State {
        x: s.x + s.v * h,
        v: s.v + a * h,
    }
}
