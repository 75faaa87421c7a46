//! `VehicleBody.fmu` as a [`Plant`], through our loader, and the `--set` parameters.

use fmi2_loader::{Assignment, Causality, Error, Fmu, Instance, Value, VariableType};
use fmi2_sys::fmi2ValueReference;
use vehicle_physics::Limits;
use vehicle_physics::Params;

use super::VerifyError;
use super::driver::{Plant, PlantOutputs};

/// The inputs the driver owns; `--set` may not touch them.
const DRIVEN_INPUTS: [&str; 2] = ["F_traction", "F_brake"];

/// Parameters (and the slope input) as the FMU holds them after `--set`, read back from it after
/// initialization, so that the demand model and the driver use exactly the FMU's values.
#[derive(Clone, Debug, PartialEq)]
pub struct Resolved {
    /// `--set` values, parsed and accepted by the FMU, in the order given.
    pub sets: Vec<(String, Value)>,
    /// m, g, Cr, rho_a, A_f, C_d.
    pub params: Params,
    /// F_traction_max, F_brake_max, P_traction_max.
    pub limits: Limits,
    /// theta (rad), a constant road slope.
    pub theta: f64,
    /// Every parameter and `theta` as read back: (name, value).
    pub values: Vec<(String, Value)>,
    /// The `--set` values the FMU clipped into their range (an input such as `theta` beyond
    /// ±π/2): the value given and the value used.
    pub clipped: Vec<Clipped>,
}

/// A `--set` value the FMU clipped into the variable's range.
#[derive(Clone, Debug, PartialEq)]
pub struct Clipped {
    /// The variable.
    pub name: String,
    /// The value given.
    pub given: f64,
    /// The value the FMU holds, and the run uses.
    pub used: f64,
}

impl std::fmt::Display for Clipped {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} = {} is outside the FMU's range: clipped to {} (the value used)",
            self.name, self.given, self.used
        )
    }
}

/// The speed a cycle starts at, when it starts moving and `sets` do not give `v0`: the run
/// starts the car at the cycle's speed (a car at rest could not be within the EPA tolerance
/// at t = 0). `None` for a cycle that starts at rest, or when `v0` is set, or for an FMU
/// without `v0`.
pub fn v0_from_cycle(
    md: &fmi2_loader::ModelDescription,
    sets: &[(String, Value)],
    cycle: &drive_cycles::Cycle,
) -> Option<f64> {
    let v = cycle.speed_mps()[0];
    (v > 0.0 && md.variable("v0").is_some() && !sets.iter().any(|(n, _)| n == "v0")).then_some(v)
}

/// `sets` for a run of `cycle`: with `v0` from the cycle when it starts moving
/// ([`v0_from_cycle`]).
pub fn sets_for_cycle(
    md: &fmi2_loader::ModelDescription,
    sets: &[(String, Value)],
    cycle: &drive_cycles::Cycle,
) -> Vec<(String, Value)> {
    let mut out = sets.to_vec();
    if let Some(v) = v0_from_cycle(md, sets, cycle) {
        out.push(("v0".into(), Value::Real(v)));
    }
    out
}

/// Parses `--set` pairs with the one `--set` parser ([`Assignment::resolve`]: the variable must
/// exist, else "did you mean", and the text must parse as its type); verify also requires a
/// parameter or the `theta` input (a constant slope).
pub fn parse_sets(
    fmu: &Fmu,
    sets: &[(String, String)],
) -> Result<Vec<(String, Value)>, VerifyError> {
    let md = fmu.model_description();
    let mut out = Vec::with_capacity(sets.len());
    for (name, text) in sets {
        let (var, value) = Assignment::new(name, text).resolve(md)?;
        if DRIVEN_INPUTS.contains(&name.as_str()) {
            return Err(VerifyError::NotSettable {
                name: name.clone(),
                why: "it is the closed loop's input, commanded by the driver every step".into(),
            });
        }
        match var.causality {
            Causality::Parameter | Causality::Input => {}
            c => {
                return Err(VerifyError::NotSettable {
                    name: name.clone(),
                    why: format!("its causality is {c:?}, not a parameter"),
                });
            }
        }
        out.push((name.clone(), value));
    }
    Ok(out)
}

/// A fresh, initialized instance with `sets` applied (parameters before initialization, the
/// slope input during it), experiment `[start, stop]`.
pub fn instantiate(
    fmu: &Fmu,
    name: &str,
    sets: &[(String, Value)],
    start: f64,
    stop: f64,
) -> Result<Instance, Error> {
    let mut inst = fmu.instantiate(name, false)?;
    initialize(&mut inst, sets, start, stop)?;
    Ok(inst)
}

/// Initializes an instantiated (or just reset, `fmi2Reset`) instance with `sets` applied:
/// parameters before initialization, the slope input during it; experiment `[start, stop]`.
/// A sweep reuses one instance per worker this way instead of instantiating per run.
pub fn initialize(
    inst: &mut Instance,
    sets: &[(String, Value)],
    start: f64,
    stop: f64,
) -> Result<(), Error> {
    let md = inst.model_description();
    let is_input: Vec<bool> = sets
        .iter()
        .map(|(n, _)| {
            md.variable(n)
                .is_some_and(|v| v.causality == Causality::Input)
        })
        .collect();
    for ((n, v), _) in sets.iter().zip(&is_input).filter(|(_, i)| !**i) {
        inst.set_value(n, v)?;
    }
    inst.setup_experiment(None, start, Some(stop))?;
    inst.enter_initialization_mode()?;
    for ((n, v), _) in sets.iter().zip(&is_input).filter(|(_, i)| **i) {
        inst.set_value(n, v)?;
    }
    inst.exit_initialization_mode()
}

/// Applies `sets` to a probe instance (so the FMU validates them: a value it refuses is an error
/// carrying its log message) and reads back the values the demand model needs.
pub fn resolve(fmu: &Fmu, sets: &[(String, String)]) -> Result<Resolved, VerifyError> {
    let sets = parse_sets(fmu, sets)?;
    let mut inst = instantiate(fmu, "verify-parameters", &sets, 0.0, 1.0)?;
    let mut get = |n: &str| inst.get_real_by_name(n);
    let mut params = [0.0; Params::NAMES.len()];
    for (slot, name) in params.iter_mut().zip(Params::NAMES) {
        *slot = get(name)?;
    }
    let params = Params::from_array(params);
    let limits = Limits {
        f_traction_max: get("F_traction_max")?,
        f_brake_max: get("F_brake_max")?,
        p_traction_max: get("P_traction_max")?,
    };
    let theta = get("theta")?;
    let names: Vec<String> = fmu
        .model_description()
        .model_variables
        .iter()
        .filter(|v| v.causality == Causality::Parameter || v.name == "theta")
        .map(|v| v.name.clone())
        .collect();
    let mut values = Vec::with_capacity(names.len());
    for n in names {
        let value = inst.get_value(&n)?;
        values.push((n, value));
    }
    inst.terminate()?;
    let clipped = sets
        .iter()
        .filter_map(|(n, v)| {
            let given = v.as_f64()?;
            let (_, used) = values.iter().find(|(m, _)| m == n)?;
            let used = used.as_f64()?;
            (used.to_bits() != given.to_bits() && !(used == 0.0 && given == 0.0)).then(|| Clipped {
                name: n.clone(),
                given,
                used,
            })
        })
        .collect();
    Ok(Resolved {
        sets,
        params,
        limits,
        theta,
        values,
        clipped,
    })
}

/// An initialized instance of the FMU driven as a [`Plant`]: two `fmi2SetReal`/`fmi2GetReal`
/// calls and one `fmi2DoStep` per step, into fixed buffers (no allocation).
pub struct FmuPlant {
    inst: Instance,
    input_vrs: [fmi2ValueReference; 2],
    v_vr: fmi2ValueReference,
    /// `x` and `theta`, for a road graded along the route.
    x_vr: fmi2ValueReference,
    theta_vr: fmi2ValueReference,
    output_vrs: [fmi2ValueReference; 9],
    buf: [f64; 9],
}

impl FmuPlant {
    /// Wraps an initialized instance of an FMU with VehicleBody's variables.
    pub fn new(inst: Instance) -> Result<FmuPlant, Error> {
        let vr = |n: &str| inst.value_reference(n, VariableType::Real);
        let mut output_vrs = [0; 9];
        for (slot, n) in output_vrs.iter_mut().zip(PlantOutputs::NAMES) {
            *slot = vr(n)?;
        }
        Ok(FmuPlant {
            input_vrs: [vr("F_traction")?, vr("F_brake")?],
            v_vr: vr("v")?,
            x_vr: vr("x")?,
            theta_vr: vr("theta")?,
            output_vrs,
            buf: [0.0; 9],
            inst,
        })
    }

    /// The instance, e.g. to terminate it.
    pub fn instance(&mut self) -> &mut Instance {
        &mut self.inst
    }

    /// The value of the one Real `vr`.
    fn real(&mut self, vr: fmi2ValueReference) -> Result<f64, Error> {
        let mut value = [0.0];
        self.inst.get_real_into(&[vr], &mut value)?;
        Ok(value[0])
    }
}

impl Plant for FmuPlant {
    type Error = Error;

    fn speed(&mut self) -> Result<f64, Error> {
        self.real(self.v_vr)
    }

    fn set_inputs(&mut self, f_traction: f64, f_brake: f64) -> Result<(), Error> {
        self.inst.set_real(&self.input_vrs, &[f_traction, f_brake])
    }

    fn position(&mut self) -> Result<f64, Error> {
        self.real(self.x_vr)
    }

    fn set_slope(&mut self, theta: f64) -> Result<(), Error> {
        self.inst.set_real(&[self.theta_vr], &[theta])
    }

    fn outputs(&mut self) -> Result<PlantOutputs, Error> {
        self.inst.get_real_into(&self.output_vrs, &mut self.buf)?;
        Ok(PlantOutputs::from_array(self.buf))
    }

    fn step(&mut self, t: f64, h: f64) -> Result<(), Error> {
        match self.inst.do_step(t, h, true)? {
            fmi2_loader::StepOutcome::Completed => Ok(()),
            other => Err(Error::Fmi(fmi2_loader::FmiError {
                function: "fmi2DoStep",
                status: match other {
                    fmi2_loader::StepOutcome::Discarded => fmi2_sys::fmi2Status::fmi2Discard,
                    _ => fmi2_sys::fmi2Status::fmi2Pending,
                },
                log: self.inst.take_log(),
            })),
        }
    }
}
