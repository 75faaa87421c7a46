//! The linearized plant for controller design: the state-space model of the vehicle body at a
//! steady operating point, from the exact Jacobian of the physics ([`model::forces_jacobian`]).
//!
//! States `(x, v)`, inputs `(F_traction, F_brake, theta)`, outputs `(v, x, a)`:
//!
//! ```text
//! d/dt [x; v] = A [x; v] + B [F_t; F_b; theta],    [v; x; a] = C [x; v] + D [F_t; F_b; theta]
//! ```
//!
//! At a speed `V > 0`, traction to speed is first order: `G(s) = K / (tau s + 1)` with
//! `K = 1 / (rho_a C_d A_f V)` and `tau = m / (rho_a C_d A_f V)`. At `V = 0` the model is not
//! differentiable (static friction is a dead zone, and `v|v|` has no second derivative there), so
//! there is no linear model to give.

use nalgebra::{Matrix2, Matrix2x3, Matrix3x2};
use serde::Serialize;
use vehicle_physics::{self as model, Inputs, Params};

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum LinearizeError {
    #[error(
        "at V = 0 the model is not differentiable: brake and rolling resistance act as static \
         friction (a dead zone around standstill) and drag goes as v|v|; linearize at a speed V > 0"
    )]
    Standstill,
    #[error(
        "V = {0} m/s: linearize at a forward speed V > 0 (rolling backwards is not a trim point)"
    )]
    Reverse(f64),
    #[error("{0} must be finite")]
    NotFinite(&'static str),
    #[error("theta = {0} rad: the slope must lie strictly within +-pi/2")]
    Slope(f64),
    #[error(transparent)]
    Params(#[from] model::ParamError),
}

/// The steady operating point: constant speed `v` on slope `theta`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct OperatingPoint {
    pub v_mps: f64,
    pub theta_rad: f64,
    /// Trim traction: what holds the speed (0 when the slope needs braking instead).
    pub f_traction_n: f64,
    /// Trim brake: only downhill, where gravity exceeds rolling resistance and drag.
    pub f_brake_n: f64,
}

/// The linear model at an operating point.
#[derive(Clone, Debug, PartialEq)]
pub struct Linearization {
    pub point: OperatingPoint,
    pub a: Matrix2<f64>,
    pub b: Matrix2x3<f64>,
    pub c: Matrix3x2<f64>,
    pub d: Matrix3x3,
    /// Steady-state gain from traction force to speed, m/s per N.
    pub gain_mps_per_n: f64,
    /// Time constant of traction to speed, s.
    pub time_constant_s: f64,
}

/// The 3 x 3 feedthrough matrix D (outputs v, x, a; inputs F_traction, F_brake, theta).
pub type Matrix3x3 = nalgebra::Matrix3<f64>;

/// Trim at speed `v` on slope `theta`: traction (or, downhill, brake) that holds the speed.
pub fn operating_point(p: &Params, v: f64, theta: f64) -> OperatingPoint {
    let need = model::RoadLoad::new(p, theta).at(v);
    OperatingPoint {
        v_mps: v,
        theta_rad: theta,
        f_traction_n: need.max(0.0),
        f_brake_n: (-need).max(0.0),
    }
}

/// The state-space model at constant speed `v > 0` on slope `theta`.
pub fn linearize(p: &Params, v: f64, theta: f64) -> Result<Linearization, LinearizeError> {
    p.check()?;
    if !v.is_finite() {
        return Err(LinearizeError::NotFinite("V"));
    }
    if !theta.is_finite() {
        return Err(LinearizeError::NotFinite("theta"));
    }
    if theta.abs() >= std::f64::consts::FRAC_PI_2 {
        return Err(LinearizeError::Slope(theta));
    }
    if v == 0.0 {
        return Err(LinearizeError::Standstill);
    }
    if v < 0.0 {
        return Err(LinearizeError::Reverse(v));
    }
    let point = operating_point(p, v, theta);
    let u = Inputs {
        f_traction: point.f_traction_n,
        f_brake: point.f_brake_n,
        theta,
        v_wind: 0.0,
    };
    let j = model::forces_jacobian(p, &u, v).expect("the model is smooth while moving");
    let a = Matrix2::new(0.0, 1.0, 0.0, j.da_dv);
    let b = Matrix2x3::new(0.0, 0.0, 0.0, j.a[0], j.a[1], j.a[2]);
    // Outputs (v, x, a): v and x are the states, a = dv/dt.
    let c = Matrix3x2::new(0.0, 1.0, 1.0, 0.0, 0.0, j.da_dv);
    let d = Matrix3x3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, j.a[0], j.a[1], j.a[2]);
    // G(s) = b / (s - a22) with b = 1/m and a22 = -2kV/m = -(rho C_d A_f V)/m.
    let time_constant_s = -1.0 / j.da_dv;
    let gain_mps_per_n = j.a[0] * time_constant_s;
    Ok(Linearization {
        point,
        a,
        b,
        c,
        d,
        gain_mps_per_n,
        time_constant_s,
    })
}

fn rows<R: nalgebra::Dim, C: nalgebra::Dim, S: nalgebra::RawStorage<f64, R, C>>(
    m: &nalgebra::Matrix<f64, R, C, S>,
) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
        .collect()
}

/// The JSON form: `{"A": [[...]], "B": ..., "C": ..., "D": ..., ...}`, rows first.
pub fn to_json(l: &Linearization) -> serde_json::Value {
    serde_json::json!({
        "operating_point": l.point,
        "states": ["x", "v"],
        "inputs": ["F_traction", "F_brake", "theta"],
        "outputs": ["v", "x", "a"],
        "A": rows(&l.a),
        "B": rows(&l.b),
        "C": rows(&l.c),
        "D": rows(&l.d),
        "transfer_function": {
            "from": "F_traction",
            "to": "v",
            "form": "K / (tau s + 1)",
            "gain_mps_per_N": l.gain_mps_per_n,
            "time_constant_s": l.time_constant_s,
        },
    })
}

/// A readable report of the linearization.
pub fn to_text(l: &Linearization) -> String {
    let p = &l.point;
    let mut s = format!(
        "operating point: v = {} m/s ({:.2} km/h), theta = {} rad, trim F_traction = {:.3} N, F_brake = {:.3} N\n\
         states x = (x, v), inputs u = (F_traction, F_brake, theta), outputs y = (v, x, a)\n",
        p.v_mps,
        p.v_mps * 3.6,
        p.theta_rad,
        p.f_traction_n,
        p.f_brake_n
    );
    for (name, m) in [
        ("A", rows(&l.a)),
        ("B", rows(&l.b)),
        ("C", rows(&l.c)),
        ("D", rows(&l.d)),
    ] {
        s.push_str(&format!("{name} =\n"));
        for r in m {
            let cells: Vec<String> = r.iter().map(|x| format!("{x:>14.6e}")).collect();
            s.push_str(&format!("  [{}]\n", cells.join(" ")));
        }
    }
    s.push_str(&format!(
        "F_traction -> v: G(s) = K / (tau s + 1), K = {:.6e} m/s per N, tau = {:.3} s (= m / (rho_a C_d A_f V))\n",
        l.gain_mps_per_n, l.time_constant_s
    ));
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_constant_is_m_over_rho_cd_af_v() {
        let p = Params::default();
        let l = linearize(&p, 20.0, 0.0).unwrap();
        let tau = p.m / (p.rho_a * p.c_d * p.a_f * 20.0);
        assert!((l.time_constant_s - tau).abs() <= 1e-12 * tau);
        assert!((l.gain_mps_per_n - 1.0 / (p.rho_a * p.c_d * p.a_f * 20.0)).abs() < 1e-15);
        assert_eq!(l.b[(1, 0)], 1.0 / p.m);
        assert_eq!(l.b[(1, 1)], -1.0 / p.m);
    }

    #[test]
    fn standstill_and_reverse_are_refused() {
        let p = Params::default();
        assert_eq!(linearize(&p, 0.0, 0.0), Err(LinearizeError::Standstill));
        assert_eq!(linearize(&p, -1.0, 0.0), Err(LinearizeError::Reverse(-1.0)));
    }

    #[test]
    fn downhill_trim_brakes() {
        let p = Params::default();
        let op = operating_point(&p, 5.0, -0.2);
        assert_eq!(op.f_traction_n, 0.0);
        assert!(op.f_brake_n > 0.0);
    }
}
