//! Road-load coefficients `F = A + B v + C v²`, the form coastdown tests and the EPA's test-car
//! lists publish, and their relation to the vehicle's parameters.
//!
//! - [`from_params`]: the parameters' coefficients (the physics' own [`RoadLoad::coefficients`],
//!   level road, still air: `A = Cr m g`, `B = F1`, `C = 1/2 rho_a C_d A_f`).
//! - [`to_params`]: back from published coefficients to `Cr`, `F1` and `C_d A_f`, given `m`, `g`
//!   and `rho_a`.
//! - [`Epa`]: the same coefficients in the EPA's lbf, lbf/mph, lbf/mph².
//! - [`fit_coastdown`]: A, B, C by least squares from a coastdown run (time and speed, neutral).

use drive_cycles::Cycle;
use vehicle_physics::{Params, RoadLoad, RoadLoadCoefficients};

/// One pound-force, N (exact: 0.45359237 kg × 9.80665 m/s²).
pub const LBF_N: f64 = 4.448_221_615_260_5;
/// One international mile per hour, m/s (exact).
pub const MPH_MPS: f64 = 0.447_04;

/// Why a conversion or a fit was refused.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum RoadLoadError {
    /// A quantity that must be finite and positive (or >= 0) is not.
    #[error("{name} = {value}: must be {requirement}")]
    Invalid {
        /// The quantity's name (`m`, `g`, `rho_a`, `A`, `B`, `C`, `m_rot`).
        name: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        requirement: &'static str,
    },
    /// Too few moving samples for three coefficients.
    #[error(
        "coastdown {name}: {moving} samples with the car moving on both sides; need at least 4"
    )]
    TooFewSamples {
        /// The run's name.
        name: String,
        /// Usable samples.
        moving: usize,
    },
    /// The speeds do not span enough range to separate A, B and C.
    #[error(
        "coastdown {name}: the least-squares problem is singular (the speeds must span a range; \
         a coastdown from 115 to 15 km/h, as SAE J2263 runs it, does)"
    )]
    Singular {
        /// The run's name.
        name: String,
    },
}

fn check(name: &'static str, value: f64, positive: bool) -> Result<(), RoadLoadError> {
    let ok = value.is_finite() && if positive { value > 0.0 } else { value >= 0.0 };
    if ok {
        Ok(())
    } else {
        Err(RoadLoadError::Invalid {
            name,
            value,
            requirement: if positive {
                "> 0 and finite"
            } else {
                ">= 0 and finite"
            },
        })
    }
}

/// The coefficients of the vehicle `p` on a level road in still air.
pub fn from_params(p: &Params) -> RoadLoadCoefficients {
    RoadLoad::new(p, 0.0).coefficients()
}

/// The vehicle parameters that published coefficients stand for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Recovered {
    /// Rolling resistance coefficient `A / (m g)`, 1.
    pub cr: f64,
    /// The linear term `B`, N/(m/s) (negative for a negative `B`: then not a value the FMU's
    /// `F1`, which is >= 0, can take; see [`Recovered::f1_note`]).
    pub f1: f64,
    /// Drag area `C_d A_f = 2 C / rho_a`, m².
    pub cd_af_m2: f64,
}

impl Recovered {
    /// What to say about a negative `F1`: the FMU's `F1` is >= 0.
    pub fn f1_note(&self) -> Option<String> {
        (self.f1 < 0.0).then(|| {
            format!(
                "B < 0: F1 = {} N/(m/s) is below the FMU's range (F1 >= 0), so the FMU cannot \
                 take it; a small negative B is the fit's scatter around 0 (use F1 = 0), a \
                 larger one a road load the model's terms do not have",
                self.f1
            )
        })
    }
}

/// Back from `A`, `B`, `C` (SI) to `Cr`, `F1` and `C_d A_f` for a car of mass `m` under gravity
/// `g` in air of density `rho_a`. The coefficients are forces, so the rotating mass does not
/// enter (it only matters to a coastdown's deceleration, see [`fit_coastdown`]).
pub fn to_params(
    co: &RoadLoadCoefficients,
    m: f64,
    g: f64,
    rho_a: f64,
) -> Result<Recovered, RoadLoadError> {
    check("m", m, true)?;
    check("g", g, true)?;
    check("rho_a", rho_a, true)?;
    check("A", co.a_n, false)?;
    // B may be negative: published EPA coefficients have such, and a fit of a clean coastdown
    // of a car with F1 = 0 scatters around 0. Only a finite number is required.
    if !co.b_n_per_mps.is_finite() {
        return Err(RoadLoadError::Invalid {
            name: "B",
            value: co.b_n_per_mps,
            requirement: "finite",
        });
    }
    check("C", co.c_n_per_mps2, false)?;
    let r = Recovered {
        cr: co.a_n / (m * g),
        f1: co.b_n_per_mps,
        cd_af_m2: 2.0 * co.c_n_per_mps2 / rho_a,
    };
    // Finite inputs can still give a figure beyond f64 (C = 1e308: C_d A_f = 2 C / rho_a).
    for (name, value) in [
        ("Cr = A / (m g)", r.cr),
        ("C_d A_f = 2 C / rho_a", r.cd_af_m2),
    ] {
        if !value.is_finite() {
            return Err(RoadLoadError::Invalid {
                name: if name.starts_with("Cr") { "A" } else { "C" },
                value: if name.starts_with("Cr") {
                    co.a_n
                } else {
                    co.c_n_per_mps2
                },
                requirement: if name.starts_with("Cr") {
                    "small enough that Cr = A / (m g) is finite"
                } else {
                    "small enough that C_d A_f = 2 C / rho_a is finite"
                },
            });
        }
    }
    Ok(r)
}

/// Road-load coefficients in the EPA's units (the test-car list's "Target Coef A/B/C").
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Epa {
    /// A, lbf.
    pub a_lbf: f64,
    /// B, lbf/mph.
    pub b_lbf_per_mph: f64,
    /// C, lbf/mph².
    pub c_lbf_per_mph2: f64,
}

impl Epa {
    /// SI to EPA units.
    pub fn from_si(co: &RoadLoadCoefficients) -> Epa {
        Epa {
            a_lbf: co.a_n / LBF_N,
            b_lbf_per_mph: co.b_n_per_mps * MPH_MPS / LBF_N,
            c_lbf_per_mph2: co.c_n_per_mps2 * MPH_MPS * MPH_MPS / LBF_N,
        }
    }

    /// EPA units to SI.
    pub fn to_si(&self) -> RoadLoadCoefficients {
        RoadLoadCoefficients {
            a_n: self.a_lbf * LBF_N,
            b_n_per_mps: self.b_lbf_per_mph * LBF_N / MPH_MPS,
            c_n_per_mps2: self.c_lbf_per_mph2 * LBF_N / (MPH_MPS * MPH_MPS),
        }
    }
}

/// The least-squares fit of `F = A + B v + C v²` to a coastdown run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CoastdownFit {
    /// The coefficients, SI.
    pub coefficients: RoadLoadCoefficients,
    /// Samples used.
    pub samples: usize,
    /// Root-mean-square residual of the force, N.
    pub rms_residual_n: f64,
}

/// Fits `A`, `B`, `C` to a coastdown run `run` (time and speed, the car in neutral, level road,
/// still air) of a car of mass `m` with rotating parts of equivalent mass `m_rot`.
///
/// The method of SAE J2263 and 40 CFR 1066.310(b): the road load at each sample is the effective
/// mass times the deceleration, `F_i = -(m + m_rot) dv/dt (t_i)`, and `A`, `B`, `C` minimize
/// `Σ (F_i - A - B v_i - C v_i²)²`. The deceleration is the second-order central difference on
/// the (possibly uneven) sample times; a sample is used only when it and both neighbours are
/// moving, so the stop at the end of a run does not enter. The regression is solved by a QR
/// factorization (modified Gram-Schmidt) of the column-scaled design matrix: the normal equations
/// would square the condition number of `[1, v, v²]`.
pub fn fit_coastdown(run: &Cycle, m: f64, m_rot: f64) -> Result<CoastdownFit, RoadLoadError> {
    check("m", m, true)?;
    check("m_rot", m_rot, false)?;
    let me = m + m_rot;
    let (t, v) = (run.time_s(), run.speed_mps());
    let mut rows: Vec<([f64; 3], f64)> = Vec::with_capacity(t.len());
    for i in 1..t.len().saturating_sub(1) {
        if v[i - 1] <= 0.0 || v[i] <= 0.0 || v[i + 1] <= 0.0 {
            continue;
        }
        let (h0, h1) = (t[i] - t[i - 1], t[i + 1] - t[i]);
        let (s0, s1) = ((v[i] - v[i - 1]) / h0, (v[i + 1] - v[i]) / h1);
        let a = (s0 * h1 + s1 * h0) / (h0 + h1);
        rows.push(([1.0, v[i], v[i] * v[i]], -me * a));
    }
    if rows.len() < 4 {
        return Err(RoadLoadError::TooFewSamples {
            name: run.name().to_string(),
            moving: rows.len(),
        });
    }
    let singular = || RoadLoadError::Singular {
        name: run.name().to_string(),
    };
    let x = least_squares(&rows).ok_or_else(singular)?;
    let co = RoadLoadCoefficients {
        a_n: x[0],
        b_n_per_mps: x[1],
        c_n_per_mps2: x[2],
    };
    let ss: f64 = rows
        .iter()
        .map(|(r, f)| {
            let e = f - co.at(r[1]);
            e * e
        })
        .sum();
    Ok(CoastdownFit {
        coefficients: co,
        samples: rows.len(),
        rms_residual_n: (ss / rows.len() as f64).sqrt(),
    })
}

/// The least-squares solution of `Σ (y_i - r_i · x)²` over the rows `(r_i, y_i)`, or `None` when
/// the columns are (numerically) dependent. Columns are scaled to unit norm, then factored
/// `Q R` by modified Gram-Schmidt, and `R x = Q^T y` solved by back substitution.
// Index loops: the factorization reads as its textbook formulas, with two columns per update.
#[allow(clippy::needless_range_loop)]
fn least_squares(rows: &[([f64; 3], f64)]) -> Option<[f64; 3]> {
    let n = rows.len();
    let mut cols: Vec<Vec<f64>> = (0..3)
        .map(|j| rows.iter().map(|r| r.0[j]).collect())
        .collect();
    let mut y: Vec<f64> = rows.iter().map(|r| r.1).collect();
    let norm = |c: &[f64]| c.iter().map(|x| x * x).sum::<f64>().sqrt();
    let mut scale = [0.0; 3];
    for (j, c) in cols.iter_mut().enumerate() {
        scale[j] = norm(c);
        if scale[j] == 0.0 || !scale[j].is_finite() {
            return None;
        }
        c.iter_mut().for_each(|x| *x /= scale[j]);
    }
    let mut r = [[0.0; 3]; 3];
    for j in 0..3 {
        for i in 0..j {
            let d: f64 = (0..n).map(|k| cols[i][k] * cols[j][k]).sum();
            r[i][j] = d;
            for k in 0..n {
                cols[j][k] -= d * cols[i][k];
            }
        }
        r[j][j] = norm(&cols[j]);
        // A column whose part independent of the others is below 1e-10 of its norm is dependent.
        if r[j][j] < 1e-10 {
            return None;
        }
        let rjj = r[j][j];
        cols[j].iter_mut().for_each(|x| *x /= rjj);
    }
    let mut qty = [0.0; 3];
    for j in 0..3 {
        let d: f64 = (0..n).map(|k| cols[j][k] * y[k]).sum();
        qty[j] = d;
        for k in 0..n {
            y[k] -= d * cols[j][k];
        }
    }
    let mut x = [0.0; 3];
    for j in (0..3).rev() {
        let s: f64 = (j + 1..3).map(|i| r[j][i] * x[i]).sum();
        x[j] = (qty[j] - s) / r[j][j];
    }
    Some([x[0] / scale[0], x[1] / scale[1], x[2] / scale[2]])
}

#[cfg(test)]
mod tests {
    use super::*;
    use vehicle_physics::{Inputs, State, advance};

    #[test]
    fn the_papers_car_by_hand() {
        // Table 1 with Cr = 0.013: A = 0.013 * 1524 * 9.81 = 194.35572 N = 43.692904 lbf;
        // C = 0.5 * 1.202 * 0.31 * 2.26 = 0.4210606 kg/m = 0.018916943 lbf/mph².
        let co = from_params(&Params::default());
        assert!((co.a_n - 194.355_72).abs() < 1e-9);
        assert_eq!(co.b_n_per_mps, 0.0);
        assert!((co.c_n_per_mps2 - 0.421_060_6).abs() < 1e-12);
        let epa = Epa::from_si(&co);
        assert!((epa.a_lbf - 43.692_904).abs() < 1e-6, "{}", epa.a_lbf);
        assert!(
            (epa.c_lbf_per_mph2 - 0.018_916_943).abs() < 1e-9,
            "{}",
            epa.c_lbf_per_mph2
        );
    }

    #[test]
    fn epa_units_by_hand() {
        // A = 100 lbf = 444.82216152605 N; B = 1 lbf/mph = 4.4482216152605 / 0.44704
        // = 9.9503884 N/(m/s); C = 0.02 lbf/mph² = 0.02 * 4.4482216152605 / 0.44704²
        // = 0.4451677 N/(m/s)².
        let epa = Epa {
            a_lbf: 100.0,
            b_lbf_per_mph: 1.0,
            c_lbf_per_mph2: 0.02,
        };
        let si = epa.to_si();
        assert!((si.a_n - 444.822_161_526_05).abs() < 1e-9);
        assert!(
            (si.b_n_per_mps - 9.950_388_366).abs() < 1e-8,
            "{}",
            si.b_n_per_mps
        );
        assert!(
            (si.c_n_per_mps2 - 0.445_167_697).abs() < 1e-8,
            "{}",
            si.c_n_per_mps2
        );
        let back = Epa::from_si(&si);
        assert!((back.a_lbf - 100.0).abs() < 1e-12);
        assert!((back.b_lbf_per_mph - 1.0).abs() < 1e-14);
        assert!((back.c_lbf_per_mph2 - 0.02).abs() < 1e-16);
    }

    #[test]
    fn back_to_parameters_by_hand() {
        // A = 200 N on 1500 kg at 9.81: Cr = 200 / 14715 = 0.01359157322; C = 0.36 at
        // rho_a 1.2: C_d A_f = 0.6 m².
        let co = RoadLoadCoefficients {
            a_n: 200.0,
            b_n_per_mps: 3.5,
            c_n_per_mps2: 0.36,
        };
        let r = to_params(&co, 1500.0, 9.81, 1.2).unwrap();
        assert!((r.cr - 0.013_591_573_224_600_7).abs() < 1e-15, "{}", r.cr);
        assert_eq!(r.f1, 3.5);
        assert!((r.cd_af_m2 - 0.6).abs() < 1e-15);
        assert!(to_params(&co, 0.0, 9.81, 1.2).is_err());
        let neg = RoadLoadCoefficients { a_n: -1.0, ..co };
        assert!(to_params(&neg, 1500.0, 9.81, 1.2).is_err());
    }

    /// A coastdown the physics itself produces: neutral (F_traction = 0) from 120 km/h, with a
    /// rotating mass and F1 set, sampled at 10 Hz until the car stops.
    #[test]
    fn the_fit_recovers_a_physics_coastdown_to_0_1_percent() {
        let p = Params::with_m_rot_and_f1(60.0, 6.0);
        let mut s = State {
            x: 0.0,
            v: 120.0 / 3.6,
        };
        let u = Inputs::default();
        let (mut t, mut v) = (vec![0.0], vec![s.v]);
        let h = 0.1;
        while s.v > 0.0 {
            s = advance(&p, &u, s, h);
            t.push(t.len() as f64 * h);
            v.push(s.v);
        }
        let run = Cycle::new("physics", t, v, None).unwrap();
        let fit = fit_coastdown(&run, p.m, p.m_rot).unwrap();
        let want = from_params(&p);
        let rel = |a: f64, b: f64| ((a - b) / b).abs();
        let co = fit.coefficients;
        assert!(rel(co.a_n, want.a_n) < 1e-3, "A {} vs {}", co.a_n, want.a_n);
        assert!(
            rel(co.b_n_per_mps, want.b_n_per_mps) < 1e-3,
            "B {} vs {}",
            co.b_n_per_mps,
            want.b_n_per_mps
        );
        assert!(
            rel(co.c_n_per_mps2, want.c_n_per_mps2) < 1e-3,
            "C {} vs {}",
            co.c_n_per_mps2,
            want.c_n_per_mps2
        );
        let back = to_params(&co, p.m, p.g, p.rho_a).unwrap();
        assert!(rel(back.cr, p.cr) < 1e-3 && rel(back.cd_af_m2, p.c_d * p.a_f) < 1e-3);
        // Without the rotating mass in the effective mass every coefficient is 60/1524 = 3.9 %
        // too small: the test can fail.
        let wrong = fit_coastdown(&run, p.m, 0.0).unwrap().coefficients;
        assert!(rel(wrong.a_n, want.a_n) > 0.03);
    }
}
