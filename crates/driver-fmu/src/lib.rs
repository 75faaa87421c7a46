//! `Driver.fmu`: the drive-cycle driver of [`vehicle_driver`] as an FMI 2.0 Co-Simulation FMU,
//! the driver of the test bench `fmus/VehicleTestBench.ssp` (DriveCycle → Driver → VehicleBody,
//! with the body's speed fed back).
//!
//! This crate is the binding of the variable table to [`vehicle_driver::Driver`]: the same
//! [`Driver::command`] that `verify`'s closed loop calls, not a copy. The FMU is a sampled-data
//! controller: `fmi2DoStep(t, h)` samples `v_ref`, `a_ref` and `v` (held at their values at `t`),
//! computes the command for the schedule from `v_ref` to `v_ref + a_ref h` and puts it on the
//! outputs at `t + h`. Its outputs therefore do not depend on its inputs at the same instant
//! (no direct feedthrough, no algebraic loop with the body), and under Jacobi stepping the body
//! applies over `[t + h, t + 2h]` the command computed from the values at `t`: the one-step delay
//! `validation/test_bench.py` bounds. Before the first step the outputs are 0.
//!
//! The integrator is the FMU's `integral` variable, so FMU states save and restore it with the
//! rest; the driver is rebuilt from the variables each step.
#![deny(unsafe_op_in_unsafe_fn)]

use fmi2_export::glue::{Environment, Model, ModelError, Step, Values};
use fmi2_export::table::{ModelInfo, Start, VarSpec, VariableType};
use vehicle_driver::{Binding, Driver as DriverLaw, DriverConfig};
use vehicle_physics::{Limits, Params};

fmi2_export::include_interface!();

pub use generated::{MODEL_INFO, real, vars, vr};

/// The Driver FMU.
pub struct Driver;

/// The driver the parameters describe, with the integrator of the variables. The parameters are
/// destructured in full: one the XML gains is a compile error here until the driver takes it.
fn driver(values: &Values) -> DriverLaw {
    let vars::Parameters {
        kp,
        ki,
        m,
        g,
        cr,
        rho_a,
        a_f,
        c_d,
        theta,
        f_traction_max,
        f_brake_max,
        p_traction_max,
        m_rot,
        f1,
    } = vars::Parameters::load(values);
    let params = Params::from_array([m, g, cr, rho_a, a_f, c_d, m_rot, f1]);
    let limits = Limits {
        f_traction_max,
        f_brake_max,
        p_traction_max,
    };
    let mut d = DriverLaw::new(DriverConfig { kp, ki }, params, theta, limits);
    d.set_integral(vars::Locals::load(values).integral);
    d
}

/// The command before the first step: none.
const NO_COMMAND: vars::Outputs = vars::Outputs {
    f_traction: 0.0,
    f_brake: 0.0,
    f_request: 0.0,
};

impl Model for Driver {
    const INFO: &'static ModelInfo = &MODEL_INFO;

    fn instantiate(_: &Environment<'_>) -> Result<Self, ModelError> {
        Ok(Driver)
    }

    fn check_real(var: &VarSpec, value: f64) -> Result<(), ModelError> {
        if var.ty == VariableType::Real && var.slot == real::M {
            Params::check_mass(value)?;
        }
        Ok(())
    }

    fn check_parameters(values: &Values) -> Result<(), ModelError> {
        Ok(driver(values).params.check()?)
    }

    fn initialize(&mut self, values: &mut Values) -> Result<(), ModelError> {
        NO_COMMAND.store(values);
        vars::Locals { integral: 0.0 }.store(values);
        Ok(())
    }

    /// The outputs are the command of the last step: nothing depends on the inputs now.
    fn update_outputs(&mut self, _values: &mut Values) {}

    fn do_step(&mut self, values: &mut Values, step: Step<'_>) -> Result<(), ModelError> {
        let Step { t, h, events } = step;
        let mut d = driver(values);
        let vars::Inputs {
            v_ref: v0,
            a_ref: a,
            v,
        } = vars::Inputs::load(values);
        // The schedule is a speed >= 0: a rounding below 0 at the end of a stop is 0.
        let v1 = (v0 + a * h).max(0.0);
        let cmd = d.command(v0, v1, h, v);
        let out = vars::Outputs {
            f_traction: cmd.f_traction,
            f_brake: cmd.f_brake,
            f_request: cmd.f_request,
        };
        let local = vars::Locals {
            integral: d.integral(),
        };
        if !out
            .reals()
            .iter()
            .chain(&local.reals())
            .all(|y| y.is_finite())
        {
            return Err(format!(
                // `{:?}`: 1e300, not its 301 digits.
                "a step from {t:?} by {h:?} with v_ref = {v0:?}, a_ref = {a:?}, v = {v:?} would \
                 give F_traction = {:?}, F_brake = {:?}, F_request = {:?}, integral = {:?}: the \
                 inputs exceed the range of the arithmetic; nothing was changed",
                out.f_traction, out.f_brake, out.f_request, local.integral
            )
            .into());
        }
        if let Some(log) = events {
            if cmd.binding != Binding::None {
                log(format!(
                    "step from t = {t} by {h}: the {} limit cut the request of {} N",
                    cmd.binding.name(),
                    cmd.f_request
                ));
            }
        }
        out.store(values);
        local.store(values);
        Ok(())
    }
}

// The 34 `extern "C"` functions, also callable in-process as `driver_fmu::fmi2_exports::*`.
fmi2_export::export_fmi2!(Driver);

/// The start value of a Real variable as declared in the XML.
pub fn real_start(name: &str) -> Option<f64> {
    match MODEL_INFO.by_name(name)?.start? {
        Start::Real(x) => Some(x),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn xml_start_values_are_the_driver_and_physics_defaults() {
        let p = Params::default();
        let l = Limits::default();
        let c = DriverConfig::for_mass(p.m);
        for (name, value) in [
            ("Kp", c.kp),
            ("Ki", c.ki),
            ("m", p.m),
            ("g", p.g),
            ("Cr", p.cr),
            ("rho_a", p.rho_a),
            ("A_f", p.a_f),
            ("C_d", p.c_d),
            ("m_rot", p.m_rot),
            ("F1", p.f1),
            ("theta", 0.0),
            ("F_traction_max", l.f_traction_max),
            ("F_brake_max", l.f_brake_max),
            ("P_traction_max", l.p_traction_max),
        ] {
            assert_eq!(real_start(name), Some(value), "start value of {name}");
        }
    }

    fn values() -> Values {
        let mut v =
            fmi2_export::state::ComponentState::fresh(&MODEL_INFO, Driver::DISCRETE_STATES).values;
        Driver.initialize(&mut v).unwrap();
        v
    }

    /// A step of the FMU is one `Driver::command` of the driver crate with `v1 = v_ref + a_ref h`,
    /// bit for bit, the integrator carried in the variables from step to step.
    #[test]
    fn steps_are_the_driver_crates_commands() {
        let mut vals = values();
        let p = Params::default();
        let mut law = DriverLaw::new(DriverConfig::for_mass(p.m), p, 0.0, Limits::default());
        let h = 0.01;
        for (k, (v_ref, a_ref, v)) in [(0.0, 1.2, 0.0), (0.012, 1.2, 0.01), (20.0, -0.5, 21.0)]
            .into_iter()
            .enumerate()
        {
            vals.real[real::V_REF] = v_ref;
            vals.real[real::A_REF] = a_ref;
            vals.real[real::V] = v;
            let step = Step {
                t: k as f64 * h,
                h,
                events: None,
            };
            Driver.do_step(&mut vals, step).unwrap();
            let cmd = law.command(v_ref, v_ref + a_ref * h, h, v);
            assert_eq!(vals.real[real::F_TRACTION], cmd.f_traction);
            assert_eq!(vals.real[real::F_BRAKE], cmd.f_brake);
            assert_eq!(vals.real[real::F_REQUEST], cmd.f_request);
            assert_eq!(vals.real[real::INTEGRAL], law.integral());
        }
        assert!(law.integral() != 0.0, "the integrator moved");
    }

    /// Every vehicle parameter set on the FMU reaches the feedforward, m_rot and F1 too (the
    /// FMU had only six of the eight, so its feedforward ignored two the body simulates).
    #[test]
    fn the_feedforward_takes_every_vehicle_parameter() {
        let mut vals = values();
        let p = Params {
            m: 1800.0,
            cr: 0.02,
            m_rot: 60.0,
            f1: 25.0,
            ..Params::default()
        };
        for (name, x) in Params::NAMES.iter().zip(p.to_array()) {
            vals.real[MODEL_INFO.by_name(name).expect("a variable").slot] = x;
        }
        assert_eq!(driver(&vals).params, p);
    }

    #[test]
    fn before_the_first_step_the_command_is_zero() {
        let vals = values();
        assert_eq!(vars::Outputs::load(&vals), NO_COMMAND);
        assert_eq!(vars::Locals::load(&vals).integral, 0.0);
    }

    #[test]
    fn a_bad_mass_is_refused() {
        let mut vals = values();
        vals.real[real::M] = -1.0;
        assert!(Driver::check_parameters(&vals).is_err());
        let m = MODEL_INFO.by_name("m").unwrap();
        assert!(Driver::check_real(m, 0.0).is_err());
    }
}
