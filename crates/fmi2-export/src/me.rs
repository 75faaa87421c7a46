//! The FMI 2.0 Model Exchange functions (standard, chapter 3), generic over a [`Model`] whose
//! `ME` names its continuous states and derivatives. The same [`Component`] as Co-Simulation,
//! in the Model Exchange phases: after fmi2ExitInitializationMode an instance of
//! `fmi2ModelExchange` is in event mode; fmi2EnterContinuousTimeMode and fmi2EnterEventMode
//! switch between the two modes; fmi2Terminate, fmi2Reset, the FMU states and the error
//! handling are the glue's ([`crate::glue`]). The masks are in [`allowed`].
//!
//! The model is asked for what only it knows: the event indicators and the event update; the
//! derivatives are Real variables it keeps up to date like its outputs
//! ([`Model::me_update_outputs`]).

use crate::glue::{Component, Error, Model, Phase, allowed, with_instance};
use crate::table::MeInfo;
use fmi2_sys::*;

/// The Model Exchange description of an ME instance; any other is refused.
fn me_of<M: Model>(inst: &Component<M>) -> Result<&'static MeInfo, Error> {
    match M::ME {
        Some(me) if inst.model_exchange => Ok(me),
        _ => Err(Error::NotModelExchange),
    }
}

/// `n` must be `expected`, and the array non-null when `n > 0`.
fn check_len<T>(p: *const T, n: usize, expected: usize, what: &'static str) -> Result<(), Error> {
    if n != expected {
        return Err(Error::WrongLength { what, n, expected });
    }
    if n > 0 && p.is_null() {
        return Err(Error::NullArray { what, n });
    }
    Ok(())
}

/// `fmi2EnterEventMode`.
///
/// # Safety
/// As [`with_instance`].
pub unsafe fn enter_event_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, "fmi2EnterEventMode", allowed::ENTER_EVENT_MODE, |inst| {
            me_of(inst)?;
            inst.core.phase = Phase::EventMode;
            Ok(fmi2Status::fmi2OK)
        })
    }
}

/// `fmi2NewDiscreteStates`: one event update of the model; all or nothing.
///
/// # Safety
/// As [`with_instance`]; `info` must be NULL or writable.
pub unsafe fn new_discrete_states<M: Model>(
    c: fmi2Component,
    info: *mut fmi2EventInfo,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(
            c,
            "fmi2NewDiscreteStates",
            allowed::NEW_DISCRETE_STATES,
            |inst| {
                me_of(inst)?;
                if info.is_null() {
                    return Err(Error::NullArgument {
                        what: "fmi2EventInfo".into(),
                    });
                }
                inst.refresh_outputs()?;
                let mut values = inst.core.values.clone();
                let update = inst
                    .model
                    .me_event_update(&mut values, inst.core.time)
                    .map_err(Error::Model)?;
                inst.core.values = values;
                inst.core.dirty = true;
                let flag = |b: bool| if b { fmi2True } else { fmi2False };
                *info = fmi2EventInfo {
                    newDiscreteStatesNeeded: flag(update.again),
                    terminateSimulation: flag(update.terminate),
                    nominalsOfContinuousStatesChanged: fmi2False,
                    valuesOfContinuousStatesChanged: flag(update.states_changed),
                    nextEventTimeDefined: flag(update.next_time_event.is_some()),
                    nextEventTime: update.next_time_event.unwrap_or(0.0),
                };
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

/// `fmi2EnterContinuousTimeMode`.
///
/// # Safety
/// As [`with_instance`].
pub unsafe fn enter_continuous_time_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe {
        with_instance::<M>(
            c,
            "fmi2EnterContinuousTimeMode",
            allowed::ENTER_CONTINUOUS_TIME_MODE,
            |inst| {
                me_of(inst)?;
                inst.core.phase = Phase::ContinuousTimeMode;
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

/// `fmi2CompletedIntegratorStep`: the model has no step events, so never asks for event mode.
///
/// # Safety
/// As [`with_instance`]; the two flags must be NULL or writable.
pub unsafe fn completed_integrator_step<M: Model>(
    c: fmi2Component,
    _no_set_fmu_state_prior: fmi2Boolean,
    enter_event_mode: *mut fmi2Boolean,
    terminate_simulation: *mut fmi2Boolean,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(
            c,
            "fmi2CompletedIntegratorStep",
            allowed::COMPLETED_INTEGRATOR_STEP,
            |inst| {
                me_of(inst)?;
                if enter_event_mode.is_null() || terminate_simulation.is_null() {
                    return Err(Error::NullArgument {
                        what: "enterEventMode or terminateSimulation".into(),
                    });
                }
                *enter_event_mode = fmi2False;
                *terminate_simulation = fmi2False;
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

/// `fmi2SetTime`.
///
/// # Safety
/// As [`with_instance`].
pub unsafe fn set_time<M: Model>(c: fmi2Component, time: fmi2Real) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, "fmi2SetTime", allowed::SET_TIME, |inst| {
            me_of(inst)?;
            if !time.is_finite() {
                return Err(Error::NotFinite {
                    name: "time",
                    value: time,
                });
            }
            inst.core.time = time;
            inst.core.dirty = true;
            Ok(fmi2Status::fmi2OK)
        })
    }
}

/// `fmi2SetContinuousStates`: all finite, or nothing is set.
///
/// # Safety
/// As [`with_instance`]; `x` must hold `nx` values when non-null.
pub unsafe fn set_continuous_states<M: Model>(
    c: fmi2Component,
    x: *const fmi2Real,
    nx: usize,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(
            c,
            "fmi2SetContinuousStates",
            allowed::SET_CONTINUOUS_STATES,
            |inst| {
                let me = me_of(inst)?;
                check_len(x, nx, me.states.len(), "nx")?;
                let x = if nx == 0 {
                    &[][..]
                } else {
                    std::slice::from_raw_parts(x, nx)
                };
                if let Some(v) = x.iter().find(|v| !v.is_finite()) {
                    return Err(Error::NotFinite {
                        name: "a continuous state",
                        value: *v,
                    });
                }
                for (slot, v) in me.states.iter().zip(x) {
                    inst.core.values.real[*slot] = *v;
                }
                inst.core.dirty = true;
                Ok(fmi2Status::fmi2OK)
            },
        )
    }
}

/// What a Model Exchange getter reads: the values the outputs are computed from (states,
/// derivatives, event indicators), or what the model fixes (the nominals), which needs no
/// computation and may be read before initialization, or values declared as variables (FMI 3's
/// event indicators), which any instance of a Model Exchange model may read where a get may.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Reads {
    Computed,
    Fixed,
    Variables,
}

/// The four getters of Model Exchange: `n` values into `out`, after the outputs are brought up
/// to date when they are read.
///
/// # Safety
/// As [`with_instance`]; `out` must hold `n` writable values when non-null.
#[allow(clippy::too_many_arguments)]
unsafe fn get_me_array<M: Model>(
    c: fmi2Component,
    function: &'static str,
    reads: Reads,
    out: *mut fmi2Real,
    n: usize,
    expected: impl Fn(&MeInfo) -> usize,
    what: &'static str,
    fill: impl FnOnce(&Component<M>, &MeInfo, &mut [f64]) -> Result<(), Error>,
) -> fmi2Status {
    let mask = match reads {
        Reads::Computed => allowed::GET_ME,
        Reads::Fixed => allowed::GET_NOMINALS,
        Reads::Variables => allowed::GET,
    };
    unsafe {
        with_instance::<M>(c, function, mask, |inst| {
            let me = match reads {
                Reads::Variables => M::ME.ok_or(Error::NotModelExchange)?,
                _ => me_of(inst)?,
            };
            check_len(out, n, expected(me), what)?;
            if reads != Reads::Fixed {
                inst.refresh_outputs()?;
            }
            let mut buf = vec![0.0; n];
            fill(inst, me, &mut buf)?;
            if n > 0 {
                std::ptr::copy_nonoverlapping(buf.as_ptr(), out, n);
            }
            Ok(fmi2Status::fmi2OK)
        })
    }
}

/// `fmi2GetDerivatives`.
///
/// # Safety
/// As [`get_me_array`].
pub unsafe fn get_derivatives<M: Model>(
    c: fmi2Component,
    dx: *mut fmi2Real,
    nx: usize,
) -> fmi2Status {
    unsafe { get_slots::<M>(c, "fmi2GetDerivatives", dx, nx, |me| me.derivatives) }
}

/// [`get_me_array`] of the Real variables in the slots `pick` chooses (states, derivatives).
///
/// # Safety
/// As [`get_me_array`].
unsafe fn get_slots<M: Model>(
    c: fmi2Component,
    function: &'static str,
    out: *mut fmi2Real,
    nx: usize,
    pick: fn(&MeInfo) -> &'static [usize],
) -> fmi2Status {
    unsafe {
        get_me_array::<M>(
            c,
            function,
            Reads::Computed,
            out,
            nx,
            |me| pick(me).len(),
            "nx",
            |inst, me, out| {
                for (o, slot) in out.iter_mut().zip(pick(me)) {
                    *o = inst.core.values.real[*slot];
                }
                Ok(())
            },
        )
    }
}

/// `fmi2GetEventIndicators`.
///
/// # Safety
/// As [`get_me_array`].
pub unsafe fn get_event_indicators<M: Model>(
    c: fmi2Component,
    z: *mut fmi2Real,
    ni: usize,
) -> fmi2Status {
    unsafe { get_indicators::<M>(c, "fmi2GetEventIndicators", Reads::Computed, z, ni) }
}

/// The event indicators as variables (FMI 3 declares them so): where a get is allowed, of a
/// Model Exchange instance as [`get_event_indicators`] gives them, of a Co-Simulation instance
/// as [`Model::cs_event_indicators`] derives them. For a model without Model Exchange, refused.
///
/// # Safety
/// As [`get_me_array`].
pub unsafe fn get_event_indicator_variables<M: Model>(
    c: fmi2Component,
    z: *mut fmi2Real,
    ni: usize,
) -> fmi2Status {
    unsafe { get_indicators::<M>(c, "fmi2GetReal", Reads::Variables, z, ni) }
}

/// [`get_me_array`] of the event indicators: a Model Exchange instance's
/// ([`Model::me_event_indicators`]), or a Co-Simulation instance's
/// ([`Model::cs_event_indicators`]; `Reads::Computed` admits none).
///
/// # Safety
/// As [`get_me_array`].
unsafe fn get_indicators<M: Model>(
    c: fmi2Component,
    function: &'static str,
    reads: Reads,
    z: *mut fmi2Real,
    ni: usize,
) -> fmi2Status {
    unsafe {
        get_me_array::<M>(
            c,
            function,
            reads,
            z,
            ni,
            |me| me.n_event_indicators,
            "ni",
            |inst, _, out| {
                if inst.model_exchange {
                    inst.model.me_event_indicators(&inst.core.values, out)
                } else {
                    inst.model.cs_event_indicators(&inst.core.values, out)
                }
                .map_err(Error::Model)
            },
        )
    }
}

/// `fmi2GetContinuousStates`.
///
/// # Safety
/// As [`get_me_array`].
pub unsafe fn get_continuous_states<M: Model>(
    c: fmi2Component,
    x: *mut fmi2Real,
    nx: usize,
) -> fmi2Status {
    unsafe { get_slots::<M>(c, "fmi2GetContinuousStates", x, nx, |me| me.states) }
}

/// `fmi2GetNominalsOfContinuousStates`: 1 for every state (the model declares no nominal).
///
/// # Safety
/// As [`get_me_array`].
pub unsafe fn get_nominals_of_continuous_states<M: Model>(
    c: fmi2Component,
    x_nominal: *mut fmi2Real,
    nx: usize,
) -> fmi2Status {
    unsafe {
        get_me_array::<M>(
            c,
            "fmi2GetNominalsOfContinuousStates",
            Reads::Fixed,
            x_nominal,
            nx,
            |me| me.states.len(),
            "nx",
            |_, _, out| {
                out.fill(1.0);
                Ok(())
            },
        )
    }
}
