//! The VehicleBody FMU: the longitudinal vehicle body of the paper "Simple model verification of
//! Proton Perdana longitudinal dynamic using standard drive cycles" (Eq. 1 to 4, Table 1) as an
//! exact FMI 2.0 Co-Simulation FMU, and as a Model Exchange FMU from the same binary (the
//! hybrid model of [`vehicle_physics::hybrid`]: states x, v and the six energies, one event
//! indicator).
//!
//! This crate is the binding of the variable table to the physics: the one place that knows both
//! the FMU's variables and the vehicle model. The generic glue ([`fmi2_export`]) calls it through
//! [`Model`]; the physics ([`vehicle_physics`]) never sees FMI. The shared library links these
//! two and nothing else.
#![deny(unsafe_op_in_unsafe_fn)]

use fmi2_export::model::{
    Derivatives, DiscreteState, Environment, EventUpdate, Model, ModelError, Step, Values,
};
use fmi2_export::table::{MeInfo, ModelInfo, Start, VarSpec, VariableType};
use vehicle_physics::hybrid::{self, Mode};
use vehicle_physics::{self as model, Energy, Forces, Inputs, Limits, Params, State};

fmi2_export::include_interface!();

pub use generated::{MODEL_EXCHANGE, MODEL_INFO, boolean, real, vars, vr};

/// The VehicleBody FMU. It keeps no per-instance data: the discrete state of Model Exchange,
/// the [`Mode`] of the hybrid model, is a discrete state of the glue's values
/// ([`Model::DISCRETE_STATES`], [`mode`]), so every FMU state saves it and restoring one puts
/// it back as it was, also between a zero crossing and its event (when the speed is a rounding
/// past 0 and the mode is still that of the motion before). Co-Simulation's closed-form steps
/// decide the mode inside each step and do not use it.
pub struct VehicleBody;

/// The index of the mode in [`Values::discrete`].
const MODE: usize = 0;

/// The mode's codes in [`Values::discrete`]: its index in this list.
const MODES: [Mode; 3] = [Mode::Forward, Mode::Backward, Mode::Held];

/// The hybrid model's mode, as [`Values::discrete`] holds it (the glue refuses a restored code
/// outside `0..3`).
fn mode(values: &Values) -> Mode {
    MODES[values.discrete[MODE] as usize]
}

fn set_mode(values: &mut Values, mode: Mode) {
    values.discrete[MODE] = MODES
        .iter()
        .position(|m| *m == mode)
        .expect("every mode is in MODES") as i32;
}

/// What the physics computes on: every input and parameter of the XML, from the typed views.
#[derive(Clone, Copy, Debug)]
struct Setting {
    p: Params,
    /// The inputs as set, before the optional clipping ([`Setting::applied`]).
    u: Inputs,
    limits: Limits,
    clip: bool,
    v0: f64,
    x0: f64,
}

/// The setting of `values`. The views are destructured in full: an input or parameter the XML
/// gains is a compile error here until the binding takes it. Inlined, with the constant slots
/// of the views, so that after [`sized`] no bounds check is left.
#[inline(always)]
fn setting(values: &Values) -> Setting {
    let vars::Parameters {
        m,
        g,
        cr,
        rho_a,
        a_f,
        c_d,
        v0,
        x0,
        f_traction_max,
        f_brake_max,
        p_traction_max,
        clip_to_limits,
        m_rot,
        f1,
    } = vars::Parameters::load(values);
    let vars::Inputs {
        f_traction,
        f_brake,
        theta,
        v_wind,
    } = vars::Inputs::load(values);
    Setting {
        p: Params::from_array([m, g, cr, rho_a, a_f, c_d, m_rot, f1]),
        u: Inputs {
            f_traction,
            f_brake,
            theta,
            v_wind,
        },
        limits: Limits {
            f_traction_max,
            f_brake_max,
            p_traction_max,
        },
        clip: clip_to_limits,
        v0,
        x0,
    }
}

impl Setting {
    /// The forces that act on the car at speed `v` for the inputs set, after the optional
    /// clipping to the measured limits, and whether an input exceeds a limit.
    #[inline(always)]
    fn applied(&self, v: f64) -> (Inputs, bool) {
        let (ft, fb) = (self.u.f_traction, self.u.f_brake);
        let exceeded = self.limits.exceeded(ft, fb, v);
        let (ft, fb) = if self.clip {
            self.limits.clip(ft, fb, v)
        } else {
            (ft, fb)
        };
        (
            Inputs {
                f_traction: ft,
                f_brake: fb,
                ..self.u
            },
            exceeded,
        )
    }
}

/// The value arrays have the table's sizes (the glue makes them so). Said once up front, it lets
/// the compiler drop the bounds check of every constant slot index after it.
#[inline(always)]
fn sized(values: &Values) {
    assert!(
        values.real.len() == MODEL_INFO.n_real
            && values.boolean.len() == MODEL_INFO.n_boolean
            && values.discrete.len() == 1
    );
}

/// The mode of a car at the state and inputs of `values`.
fn mode_at(values: &Values) -> Mode {
    let set = setting(values);
    let v = values.real[real::V];
    let (u, _) = set.applied(v);
    Mode::at(&set.p, &u, v)
}

fn state(values: &Values) -> State {
    State {
        x: values.real[real::X],
        v: values.real[real::V],
    }
}

/// The states of the XML: the car's `s` and the energy account `e` (the work of each force since
/// initialization). The physics books exactly the quantities the outputs are defined as
/// (traction work signed; brake, aero and rolling work as what they take from the car; the
/// potential energy change), so this is a renaming only. The linear road-load term's loss is
/// its own output, `E_F1`, not part of `E_roll`.
#[inline(always)]
fn states(s: State, e: &Energy) -> vars::States {
    vars::States {
        v: s.v,
        x: s.x,
        e_traction: e.traction,
        e_brake: e.brake,
        e_aero: e.aero,
        e_roll: e.roll,
        e_slope: e.potential,
        e_f1: e.linear,
    }
}

/// The energy account the states hold, as the physics names it (the inverse of [`states`]).
#[inline(always)]
fn energy(s: &vars::States) -> Energy {
    Energy {
        traction: s.e_traction,
        brake: s.e_brake,
        aero: s.e_aero,
        roll: s.e_roll,
        potential: s.e_slope,
        linear: s.e_f1,
    }
}

/// The outputs other than the states at speed `v` with the applied inputs `u` (of
/// [`Setting::applied`], whose flag is `exceeded`). The physics signs forces along +x; the
/// outputs are the resistive forces of Eq. 2 to 4, positive when they oppose forward motion
/// (F_slope positive uphill).
pub fn outputs(p: &Params, u: &Inputs, v: f64, exceeded: bool) -> vars::Outputs {
    let f = model::forces(p, u, v);
    outputs_of(&f, &Energy::rates(&f, u.f_traction, v), u, exceeded)
}

/// [`outputs`] from the forces `f` on the car (of [`model::forces`], or of the Model Exchange
/// mode) and the powers `rates` of the energy flows (the derivatives of the energies under
/// Model Exchange). A struct literal: an output the XML gains is a compile error here until its
/// computation is written.
#[inline(always)]
fn outputs_of(f: &Forces, rates: &Energy, u: &Inputs, exceeded: bool) -> vars::Outputs {
    vars::Outputs {
        a: f.a,
        f_aero: 0.0 - f.f_aero, // 0.0 - x: no -0.0 at standstill
        f_roll: 0.0 - f.f_roll,
        f_slope: 0.0 - f.f_slope,
        f_traction_applied: u.f_traction,
        f_brake_applied: u.f_brake,
        p_traction: rates.traction,
        limit_exceeded: exceeded,
        p_brake: rates.brake,
        p_aero: rates.aero,
        p_roll: rates.roll,
        p_slope: rates.potential,
        p_f1: rates.linear,
        f_resist: 0.0 - (f.f_aero + f.f_roll + f.f_slope + f.f_linear),
    }
}

impl Model for VehicleBody {
    const INFO: &'static ModelInfo = &MODEL_INFO;

    /// The hybrid model's mode; held until initialization sets it.
    const DISCRETE_STATES: &'static [DiscreteState] = &[DiscreteState {
        name: "mode (0 forward, 1 backward, 2 held)",
        start: 2,
        count: 3,
    }];

    fn instantiate(_: &Environment<'_>) -> Result<Self, ModelError> {
        Ok(VehicleBody)
    }

    fn check_real(var: &VarSpec, value: f64) -> Result<(), ModelError> {
        // The slot first: it rules out every input with one compare.
        if var.slot == real::M && var.ty == VariableType::Real {
            Params::check_mass(value)?;
        }
        Ok(())
    }

    fn check_parameters(values: &Values) -> Result<(), ModelError> {
        Ok(setting(values).p.check()?)
    }

    fn initialize(&mut self, values: &mut Values) -> Result<(), ModelError> {
        let set = setting(values);
        // "Since initialization": every (re-)initialization starts the energy account afresh.
        let start = State {
            x: set.x0,
            v: set.v0,
        };
        states(start, &Energy::default()).store(values);
        // The discrete state of Model Exchange: the mode of a car at v0 with the inputs set.
        let m = mode_at(values);
        set_mode(values, m);
        self.update_outputs(values);
        Ok(())
    }

    fn update_outputs(&mut self, values: &mut Values) {
        sized(values);
        let set = setting(values);
        let v = values.real[real::V];
        let (u, exceeded) = set.applied(v);
        outputs(&set.p, &u, v, exceeded).store(values);
    }

    const ME: Option<&'static MeInfo> = MODEL_EXCHANGE;

    /// The outputs in the mode: the derivative `a` is the hybrid model's right-hand side, the
    /// powers P_* the derivatives of the energies E_*.
    fn me_update_outputs(&mut self, values: &mut Values) {
        sized(values);
        let set = setting(values);
        let v = values.real[real::V];
        let (u, exceeded) = set.applied(v);
        let m = mode(values);
        let f = hybrid::forces_in_mode(&set.p, &u, m, v);
        let rates = hybrid::powers(&set.p, &u, m, v);
        outputs_of(&f, &rates, &u, exceeded).store(values);
    }

    fn me_event_indicators(&self, values: &Values, z: &mut [f64]) -> Result<(), ModelError> {
        let set = setting(values);
        let (u, _) = set.applied(values.real[real::V]);
        z[0] = hybrid::event_indicator(&set.p, &u, mode(values), state(values));
        Ok(())
    }

    /// Co-Simulation keeps no mode: the indicator of the mode the car is in at its state and
    /// inputs (moving: its speed; at rest: held, or breaking away).
    fn cs_event_indicators(&self, values: &Values, z: &mut [f64]) -> Result<(), ModelError> {
        let set = setting(values);
        let (u, _) = set.applied(values.real[real::V]);
        z[0] = hybrid::event_indicator(&set.p, &u, mode_at(values), state(values));
        Ok(())
    }

    fn me_event_update(&mut self, values: &mut Values, _t: f64) -> Result<EventUpdate, ModelError> {
        let set = setting(values);
        let before = state(values);
        let (u, _) = set.applied(before.v);
        let (m, after) = hybrid::event_update(&set.p, &u, mode(values), before);
        set_mode(values, m);
        values.real[real::X] = after.x;
        values.real[real::V] = after.v;
        self.me_update_outputs(values);
        Ok(EventUpdate {
            // The update is a fixed point of itself: one settles it.
            again: false,
            states_changed: (after.x.to_bits(), after.v.to_bits())
                != (before.x.to_bits(), before.v.to_bits()),
            ..EventUpdate::default()
        })
    }

    fn do_step(&mut self, values: &mut Values, step: Step<'_>) -> Result<(), ModelError> {
        let Step { t, h, events } = step;
        sized(values);
        let set = setting(values);
        let was = vars::States::load(values);
        let before = State { x: was.x, v: was.v };
        let (u, exceeded) = set.applied(before.v);
        // The energy flows come from the same closed-form step as the state (advance returns
        // the identical state without them), each exact over the step whatever its size.
        let (after, flows) = model::advance_with_energy(&set.p, &u, before, h);
        if let Some(log) = events {
            if exceeded {
                log(format!(
                    "t = {t}: inputs beyond the measured limits (F_traction = {} N, F_brake = {} N, \
                     power = {} W; limits {} N, {} N, {} W)",
                    set.u.f_traction,
                    set.u.f_brake,
                    set.u.f_traction * before.v.abs(),
                    set.limits.f_traction_max,
                    set.limits.f_brake_max,
                    set.limits.p_traction_max,
                ));
            }
            if before.v != 0.0 && after.v == 0.0 {
                log(format!("step from t = {t} by {h}: the car came to a stop"));
            } else if before.v.signum() != after.v.signum() {
                log(format!(
                    "step from t = {t} by {h}: speed went from {} to {} m/s",
                    before.v, after.v
                ));
            }
        }
        // All or nothing: the new state and outputs are computed before anything is written, and
        // inputs beyond the range of f64 arithmetic (F = 1e308 N overflows v to infinity) are
        // refused instead of letting a non-finite value out of the step.
        let (u_after, exceeded_after) = set.applied(after.v);
        let out = outputs(&set.p, &u_after, after.v, exceeded_after);
        let mut account = energy(&was);
        account += flows;
        let next = states(after, &account);
        if !(next.reals().iter().all(|y| y.is_finite())
            && out.reals().iter().all(|y| y.is_finite()))
        {
            return Err(format!(
                "a step from {t} by {h} would give x = {}, v = {} m/s, outputs {:?} and \
                 energies {:?} J: the inputs exceed the range of the arithmetic; nothing \
                 was changed",
                after.x,
                after.v,
                out.reals(),
                &next.reals()[2..]
            )
            .into());
        }
        next.store(values);
        out.store(values);
        Ok(())
    }

    /// `dv_unknown = J dv_known`: every output with respect to the inputs, and under Model
    /// Exchange (where the glue passes the continuous states as knowns too) with respect to the
    /// states: the derivatives (a, the powers) and the outputs that depend on v, exact in the
    /// interior of the mode ([`hybrid::jacobian`]); each state with respect to itself 1.
    fn directional_derivative(
        &self,
        values: &Values,
        d: Derivatives<'_>,
    ) -> Result<(), ModelError> {
        let Derivatives {
            model_exchange,
            unknown,
            known,
            dv_known,
            dv_unknown,
        } = d;
        let rows = output_jacobian(values, model_exchange)?;
        // Every output that is not a state has its row: one the XML gains without one here is
        // refused, not given a derivative of 0.
        if let Some(u) = unknown
            .iter()
            .find(|u| rows(**u).is_none() && !vars::States::REAL_SLOTS.contains(u))
        {
            let name = MODEL_INFO.real_at(*u).map_or("?", |v| v.name);
            return Err(format!("the binding has no derivative of {name}").into());
        }
        for (u, du) in unknown.iter().zip(dv_unknown.iter_mut()) {
            let row = rows(*u);
            *du = known
                .iter()
                .zip(dv_known)
                .map(|(k, dk)| {
                    let d = match (row, *k) {
                        // A state (or the states' own outputs) with respect to a state.
                        _ if k == u => 1.0,
                        (Some(r), real::V) => r[V_COLUMN],
                        (
                            Some(r),
                            real::F_TRACTION | real::F_BRAKE | real::THETA | real::V_WIND,
                        ) => r[input_column(*k)],
                        // x, v and the energies: of no input and no other state at this instant;
                        // no output depends on x or the energies.
                        _ => 0.0,
                    };
                    d * dk
                })
                .sum();
        }
        Ok(())
    }
}

/// The column of an input slot in the Jacobian rows of [`output_jacobian`].
fn input_column(slot: usize) -> usize {
    match slot {
        real::F_TRACTION => 0,
        real::F_BRAKE => 1,
        real::THETA => 2,
        real::V_WIND => 3,
        _ => unreachable!("the glue passes input and state slots only"),
    }
}

/// The column of the speed v in the rows of [`output_jacobian`].
const V_COLUMN: usize = 4;

/// `d(output)/d(F_traction, F_brake, theta, v_wind, v)` of every output that is computed (not a
/// state) at the current state and inputs, exact, through the clipping to the limits, in the
/// Model Exchange mode (an instance of Co-Simulation: in the mode of the speed's sign, whose
/// forces are [`model::forces`]'); `None` for the states v, x and the energies; an error where
/// the model is not differentiable.
fn output_jacobian(
    values: &Values,
    model_exchange: bool,
) -> Result<impl Fn(usize) -> Option<[f64; 5]>, String> {
    let set = setting(values);
    let p = set.p;
    let v = values.real[real::V];
    let (u, _) = set.applied(v);
    // Co-Simulation keeps no mode: its outputs are those of the speed's sign.
    let mode = if model_exchange {
        mode(values)
    } else {
        Mode::at(&p, &u, v)
    };
    let j = hybrid::jacobian(&p, &u, mode, v).ok_or_else(|| {
        format!(
            "the model is not differentiable here: at standstill the inputs (F_traction = {} N, \
             F_brake = {} N, theta = {}, v_wind = {} m/s) are on the edge of static friction",
            u.f_traction, u.f_brake, u.theta, u.v_wind
        )
    })?;
    // d(applied)/d(input): 1, or 0 while clipped to a limit; undefined exactly at the limit.
    let clip = set.clip;
    let pass = |name: &str, input: f64, limit: f64| -> Result<f64, String> {
        if !clip || input < limit {
            Ok(1.0)
        } else if input > limit {
            Ok(0.0)
        } else {
            Err(format!(
                "{name} = {input} N is exactly at its limit with clip_to_limits: not differentiable"
            ))
        }
    };
    let power_limit = if v != 0.0 {
        set.limits.p_traction_max / v.abs()
    } else {
        f64::INFINITY
    };
    let dft = pass(
        "F_traction",
        set.u.f_traction,
        set.limits.f_traction_max.min(power_limit),
    )?;
    let dfb = pass("F_brake", set.u.f_brake, set.limits.f_brake_max)?;
    // While the power limit clips the traction, the applied traction P_max / |v| moves with v.
    let power_clipped =
        clip && set.u.f_traction > power_limit && power_limit < set.limits.f_traction_max;
    let dft_dv = if power_clipped {
        -set.limits.p_traction_max * v.signum() / (v * v)
    } else {
        0.0
    };
    // A row with respect to the applied inputs and v, `sign` times, through the clipping: the
    // traction column times dft, the brake's times dfb, and v's total derivative (the applied
    // traction moves with v while the power limit clips it).
    let chain = move |row: [f64; 4], dv: f64, sign: f64| {
        [
            sign * row[0] * dft,
            sign * row[1] * dfb,
            sign * row[2],
            sign * row[3],
            sign * (dv + row[0] * dft_dv),
        ]
    };
    let f = j.forces;
    let rate = move |pick: fn(&Energy) -> f64| {
        let c = j.rates.map(|e| pick(&e));
        chain([c[0], c[1], c[2], c[3]], c[4], 1.0)
    };
    Ok(move |slot: usize| match slot {
        real::A => Some(chain(f.a, f.da_dv, 1.0)),
        real::F_AERO => Some(chain(f.f_aero, j.df_aero_dv, -1.0)),
        real::F_ROLL => Some(chain(f.f_roll, 0.0, -1.0)),
        real::F_SLOPE => Some(chain(f.f_slope, 0.0, -1.0)),
        real::F_TRACTION_APPLIED => Some(chain([1.0, 0.0, 0.0, 0.0], 0.0, 1.0)),
        real::F_BRAKE_APPLIED => Some(chain([0.0, 1.0, 0.0, 0.0], 0.0, 1.0)),
        real::P_TRACTION => Some(rate(|e| e.traction)),
        real::P_BRAKE => Some(rate(|e| e.brake)),
        real::P_AERO => Some(rate(|e| e.aero)),
        real::P_ROLL => Some(rate(|e| e.roll)),
        real::P_SLOPE => Some(rate(|e| e.potential)),
        real::P_F1 => Some(rate(|e| e.linear)),
        real::F_RESIST => {
            let rows = [f.f_aero, f.f_roll, f.f_slope, f.f_linear];
            let row = std::array::from_fn(|k| rows.iter().map(|r| r[k]).sum());
            Some(chain(row, j.df_aero_dv + j.df_linear_dv, -1.0))
        }
        // v and x are states, and the energies integrals of the past steps: they do not
        // depend on the inputs at the same instant (`directional_derivative` refuses any other
        // slot).
        _ => None,
    })
}

// The 44 `extern "C"` functions (34 Co-Simulation and common, 10 Model Exchange), also callable in-process as `vehicle_body::fmi2_exports::*`.
fmi2_export::export_fmi2!(VehicleBody);

// The 75 `extern "C"` functions of FMI 3.0 (Co-Simulation; the rest refused), in the same
// library: `vehicle_body::fmi3_exports::*`. The FMI 3 archive carries this same binary.
fmi3_export::export_fmi3!(VehicleBody);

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

    /// build.rs reads the Model Exchange interface from the XML: the continuous states are the
    /// typed view `States` (x, v and the energies, in the order of ModelStructure/Derivatives),
    /// x has derivative v, v has a, each energy `E_k` the power `P_k`; one event indicator.
    #[test]
    fn model_exchange_table_is_the_xml() {
        let me = MODEL_EXCHANGE.expect("the XML declares <ModelExchange>");
        let mut states = me.states.to_vec();
        states.sort_unstable();
        assert_eq!(states, vars::States::REAL_SLOTS);
        let name = |slot| MODEL_INFO.real_at(slot).expect("a Real slot").name;
        for (s, d) in me.states.iter().zip(me.derivatives) {
            let want = match name(*s) {
                "x" => "v".to_string(),
                "v" => "a".to_string(),
                e => e.replacen("E_", "P_", 1),
            };
            assert_eq!(name(*d), want, "the derivative of {}", name(*s));
        }
        assert_eq!(me.states.len(), 8);
        assert_eq!(me.n_event_indicators, 1);
    }

    /// The physics' parameters are the variables of their names ([`Params::NAMES`], the names
    /// the test bench's parameter set sets on the body and the driver alike), with the
    /// physics' defaults as start values.
    #[test]
    fn xml_start_values_are_the_physics_defaults() {
        let p = Params::default();
        for (name, value) in Params::NAMES.into_iter().zip(p.to_array()) {
            assert_eq!(real_start(name), Some(value), "start value of {name}");
        }
        let mut values =
            fmi2_export::state::ComponentState::fresh(&MODEL_INFO, VehicleBody::DISCRETE_STATES)
                .values;
        let distinct = std::array::from_fn(|k| 10.0 + k as f64);
        for (name, x) in Params::NAMES.into_iter().zip(distinct) {
            values.real[MODEL_INFO.by_name(name).expect("a variable").slot] = x;
        }
        assert_eq!(setting(&values).p.to_array(), distinct);
    }
}
