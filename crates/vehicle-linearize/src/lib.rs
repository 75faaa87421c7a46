//! The linearized plant for controller design: the state-space model of the vehicle body at a
//! steady operating point, from the exact Jacobian of the physics ([`model::forces_jacobian`]).
//!
//! States `(x, v)`, inputs `(F_traction, F_brake, theta, v_wind)`, outputs `(v, x, a)`:
//!
//! ```text
//! d/dt [x; v] = A [x; v] + B [F_t; F_b; theta; w],    [v; x; a] = C [x; v] + D [F_t; F_b; theta; w]
//! ```
//!
//! At a speed `V > 0` in a wind `w` (headwind positive), traction to speed is first order:
//! `G(s) = K / (tau s + 1)` with `K = 1 / (F1 + rho_a C_d A_f |V + w|)` and
//! `tau = (m + m_rot) / (F1 + rho_a C_d A_f |V + w|)`; the paper's model (`F1 = m_rot = w = 0`)
//! gives `K = 1 / (rho_a C_d A_f V)`, `tau = m / (rho_a C_d A_f V)`. At `V = 0` the model is not
//! differentiable (static friction is a dead zone, and `v|v|` has no second derivative there), so
//! there is no linear model to give.

use nalgebra::{Matrix2, Matrix2x4, Matrix3x2, Matrix3x4};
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

/// The steady operating point: constant speed `v` on slope `theta` in a wind `v_wind`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct OperatingPoint {
    pub v_mps: f64,
    pub theta_rad: f64,
    /// Wind speed, m/s, headwind positive.
    pub v_wind_mps: f64,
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
    pub b: Matrix2x4<f64>,
    pub c: Matrix3x2<f64>,
    pub d: Matrix3x4<f64>,
    /// Steady-state gain from traction force to speed, m/s per N.
    pub gain_mps_per_n: f64,
    /// Time constant of traction to speed, s.
    pub time_constant_s: f64,
}

/// The inputs, in the order of the columns of B and D.
pub const INPUTS: [&str; 4] = ["F_traction", "F_brake", "theta", "v_wind"];

/// Trim at speed `v` on slope `theta` in still air: traction (or, downhill, brake) that holds
/// the speed.
pub fn operating_point(p: &Params, v: f64, theta: f64) -> OperatingPoint {
    operating_point_in_wind(p, v, theta, 0.0)
}

/// Trim at speed `v` on slope `theta` in a wind `v_wind` (headwind positive), from the one road
/// load ([`model::RoadLoad`]: rolling, slope, `F1 v` and drag on the air speed).
pub fn operating_point_in_wind(p: &Params, v: f64, theta: f64, v_wind: f64) -> OperatingPoint {
    let need = model::RoadLoad::new(p, theta).with_wind(v_wind).at(v);
    OperatingPoint {
        v_mps: v,
        theta_rad: theta,
        v_wind_mps: v_wind,
        f_traction_n: need.max(0.0),
        f_brake_n: (-need).max(0.0),
    }
}

/// The state-space model at constant speed `v > 0` on slope `theta` in still air.
pub fn linearize(p: &Params, v: f64, theta: f64) -> Result<Linearization, LinearizeError> {
    linearize_in_wind(p, v, theta, 0.0)
}

/// The state-space model at constant speed `v > 0` on slope `theta` in a wind `v_wind`
/// (headwind positive): `F1`, `m_rot` and the wind enter through the exact Jacobian.
pub fn linearize_in_wind(
    p: &Params,
    v: f64,
    theta: f64,
    v_wind: f64,
) -> Result<Linearization, LinearizeError> {
    p.check()?;
    if !v_wind.is_finite() {
        return Err(LinearizeError::NotFinite("v_wind"));
    }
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
    let point = operating_point_in_wind(p, v, theta, v_wind);
    let u = Inputs {
        f_traction: point.f_traction_n,
        f_brake: point.f_brake_n,
        theta,
        v_wind,
    };
    let j = model::forces_jacobian(p, &u, v).expect("the model is smooth while moving");
    let a = Matrix2::new(0.0, 1.0, 0.0, j.da_dv);
    let b = Matrix2x4::new(0.0, 0.0, 0.0, 0.0, j.a[0], j.a[1], j.a[2], j.a[3]);
    // Outputs (v, x, a): v and x are the states, a = dv/dt.
    let c = Matrix3x2::new(0.0, 1.0, 1.0, 0.0, 0.0, j.da_dv);
    let d = Matrix3x4::new(
        0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, j.a[0], j.a[1], j.a[2], j.a[3],
    );
    // G(s) = b / (s - a22) with b = 1/(m + m_rot) and a22 = -(F1 + 2k|V + w|)/(m + m_rot).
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
        "inputs": INPUTS,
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
        "operating point: v = {} m/s ({:.2} km/h), theta = {} rad, v_wind = {} m/s, trim F_traction = {:.3} N, F_brake = {:.3} N\n\
         states x = (x, v), inputs u = (F_traction, F_brake, theta, v_wind), outputs y = (v, x, a)\n",
        p.v_mps,
        p.v_mps * 3.6,
        p.theta_rad,
        p.v_wind_mps,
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
        "F_traction -> v: G(s) = K / (tau s + 1), K = {:.6e} m/s per N, tau = {:.3} s (= (m + m_rot) / (F1 + rho_a C_d A_f |V + v_wind|))\n",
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

    /// With F1, m_rot and a headwind: K = 1 / (F1 + rho C_d A_f |V + w|), tau = (m + m_rot) K,
    /// and the wind column of B is -rho C_d A_f |V + w| / (m + m_rot), written out by hand.
    #[test]
    fn f1_m_rot_and_wind_enter_the_time_constant_and_the_wind_column() {
        let p = Params::with_m_rot_and_f1(60.0, 12.0);
        let (v, w) = (20.0, 5.0);
        let l = linearize_in_wind(&p, v, 0.0, w).unwrap();
        let c = p.rho_a * p.c_d * p.a_f * (v + w);
        let me = p.m + 60.0;
        assert!((l.gain_mps_per_n - 1.0 / (12.0 + c)).abs() <= 1e-15);
        assert!((l.time_constant_s - me / (12.0 + c)).abs() <= 1e-12 * l.time_constant_s);
        assert!((l.b[(1, 3)] + c / me).abs() <= 1e-15);
        assert_eq!(l.b[(1, 3)], l.d[(2, 3)]);
        assert_eq!(l.b[(1, 0)], 1.0 / me);
        // The trim holds the speed against the wind: rolling + F1 V + k (V + w)².
        let k = 0.5 * p.rho_a * p.c_d * p.a_f;
        let need = p.cr * p.m * p.g + 12.0 * v + k * (v + w) * (v + w);
        assert!((l.point.f_traction_n - need).abs() <= 1e-9 * need);
        // A tailwind faster than the car: the air speed's magnitude sets the damping.
        let l = linearize_in_wind(&p, 3.0, 0.0, -10.0).unwrap();
        let c = p.rho_a * p.c_d * p.a_f * 7.0;
        assert!((l.gain_mps_per_n - 1.0 / (12.0 + c)).abs() <= 1e-15);
        assert!(l.b[(1, 3)] < 0.0);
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
