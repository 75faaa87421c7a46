//! The parameters, the inputs and the state.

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

/// A fixture for the tests of the extended model, here and (feature `test-support`) in the
/// crates built on the physics.
#[cfg(any(test, feature = "test-support"))]
impl Params {
    /// Table 1 (the [`Default`]) with a rotating mass `m_rot` and the linear term `f1`.
    pub fn with_m_rot_and_f1(m_rot: f64, f1: f64) -> Params {
        Params {
            m_rot,
            f1,
            ..Params::default()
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
    /// [`advance`](crate::advance) and [`forces`](crate::forces) never panic whatever they are given, but their results only mean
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
mod tests {
    use super::*;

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
}
