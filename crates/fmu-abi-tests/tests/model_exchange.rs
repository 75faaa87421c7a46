//! Model Exchange through the VehicleBody's exported `extern "C"` functions, in-process with a
//! NULL logger (as tests/glue.rs; these run under Miri too): the ME state machine with every
//! Model Exchange function in every state it can be called in, the arguments it refuses, the
//! right-hand side and the event iteration against the physics, FMU states, and the Jacobian.
//!
//! The expected masks are written here from the standard's table (FMI 2.0, section 3.2.3), not
//! taken from the glue.
use fmi2_export::model::Model;
use fmi2_export::state::{self, Phase};
use fmi2_export::types::*;
use fmu_abi_tests::serialize;
use std::ptr::{null, null_mut};
use vehicle_body::fmi2_exports::*;
use vehicle_body::{MODEL_INFO, VehicleBody, vr};
use vehicle_physics::hybrid::{self, Mode};
use vehicle_physics::{Inputs, Params, State};

const OK: fmi2Status = fmi2Status::fmi2OK;
/// A speed just past the stop along the forward mode: the solver's overshoot.
const PAST_STOP: f64 = -1e-9;
const ERROR: fmi2Status = fmi2Status::fmi2Error;

/// The inputs, in the order of the XML.
const INPUT_VRS: [u32; 4] = vehicle_body::vars::Inputs::REAL_VRS;

/// The continuous states: x, v and the six energies E_*.
const NX: usize = 8;

fn instantiate(fmu_type: i32) -> fmi2Component {
    let g = std::ffi::CString::new(MODEL_INFO.guid).unwrap();
    let cb = fmi2CallbackFunctions::default();
    let c = unsafe { fmi2Instantiate(c"me".as_ptr(), fmu_type, g.as_ptr(), null(), &cb, 0, 0) };
    assert!(!c.is_null());
    c
}

/// The phase the instance is in, read back through its serialized FMU state.
fn phase(c: fmi2Component) -> Phase {
    unsafe {
        let mut s = null_mut();
        assert_eq!(fmi2GetFMUstate(c, &mut s), OK);
        let bytes = serialize(c, s);
        assert_eq!(fmi2FreeFMUstate(c, &mut s), OK);
        state::deserialize(&MODEL_INFO, VehicleBody::DISCRETE_STATES, &bytes)
            .unwrap()
            .phase
    }
}

/// The ME states an instance passes through, in order.
const ME_STATES: [Phase; 5] = [
    Phase::Instantiated,
    Phase::InitializationMode,
    Phase::EventMode,
    Phase::ContinuousTimeMode,
    Phase::Terminated,
];

/// A Model Exchange instance in `target`: from 20 m/s with 3000 N of brake.
fn me_in(target: Phase) -> fmi2Component {
    let c = instantiate(0);
    let k = ME_STATES.iter().position(|p| *p == target).unwrap();
    unsafe {
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), OK);
        assert_eq!(
            fmi2SetReal(
                c,
                [vr::V0, vr::F_BRAKE].as_ptr(),
                2,
                [20.0, 3000.0].as_ptr()
            ),
            OK
        );
        if k >= 1 {
            assert_eq!(fmi2EnterInitializationMode(c), OK);
        }
        if k >= 2 {
            assert_eq!(fmi2ExitInitializationMode(c), OK);
        }
        if k >= 3 {
            let mut info = fmi2EventInfo::default();
            assert_eq!(fmi2NewDiscreteStates(c, &mut info), OK);
            assert_eq!(info.newDiscreteStatesNeeded, fmi2False);
            assert_eq!(fmi2EnterContinuousTimeMode(c), OK);
        }
        if k >= 4 {
            assert_eq!(fmi2Terminate(c), OK);
        }
    }
    assert_eq!(phase(c), target);
    c
}

/// One call of a Model Exchange (or related) function with valid arguments.
type Call = fn(fmi2Component) -> fmi2Status;

fn calls() -> Vec<(&'static str, Call, &'static [Phase])> {
    use Phase::*;
    const GETS: &[Phase] = &[
        InitializationMode,
        EventMode,
        ContinuousTimeMode,
        Terminated,
    ];
    // FMI 2.0's table (3.2.3) allows the nominals before initialization too.
    const NOMINALS: &[Phase] = &[
        Instantiated,
        InitializationMode,
        EventMode,
        ContinuousTimeMode,
        Terminated,
    ];
    vec![
        (
            "fmi2EnterEventMode",
            |c| unsafe { fmi2EnterEventMode(c) },
            &[EventMode, ContinuousTimeMode],
        ),
        (
            "fmi2NewDiscreteStates",
            |c| unsafe { fmi2NewDiscreteStates(c, &mut fmi2EventInfo::default()) },
            &[EventMode],
        ),
        (
            "fmi2EnterContinuousTimeMode",
            |c| unsafe { fmi2EnterContinuousTimeMode(c) },
            &[EventMode],
        ),
        (
            "fmi2CompletedIntegratorStep",
            |c| unsafe {
                let (mut e, mut t) = (-1, -1);
                let s = fmi2CompletedIntegratorStep(c, 1, &mut e, &mut t);
                if s == OK {
                    assert_eq!((e, t), (fmi2False, fmi2False));
                }
                s
            },
            &[ContinuousTimeMode],
        ),
        (
            "fmi2SetTime",
            |c| unsafe { fmi2SetTime(c, 0.5) },
            &[EventMode, ContinuousTimeMode],
        ),
        (
            "fmi2SetContinuousStates",
            |c| unsafe {
                let mut x = [0.0; NX];
                x[..2].copy_from_slice(&[1.0, 19.0]);
                fmi2SetContinuousStates(c, x.as_ptr(), NX)
            },
            &[ContinuousTimeMode],
        ),
        (
            "fmi2GetDerivatives",
            |c| unsafe { fmi2GetDerivatives(c, [0.0; NX].as_mut_ptr(), NX) },
            GETS,
        ),
        (
            "fmi2GetEventIndicators",
            |c| unsafe { fmi2GetEventIndicators(c, [0.0; 1].as_mut_ptr(), 1) },
            GETS,
        ),
        (
            "fmi2GetContinuousStates",
            |c| unsafe { fmi2GetContinuousStates(c, [0.0; NX].as_mut_ptr(), NX) },
            GETS,
        ),
        (
            "fmi2GetNominalsOfContinuousStates",
            |c| unsafe { fmi2GetNominalsOfContinuousStates(c, [0.0; NX].as_mut_ptr(), NX) },
            NOMINALS,
        ),
        // The common functions where Model Exchange differs from Co-Simulation.
        (
            "fmi2Terminate",
            |c| unsafe { fmi2Terminate(c) },
            &[EventMode, ContinuousTimeMode],
        ),
        (
            "fmi2GetReal",
            |c| unsafe { fmi2GetReal(c, [vr::V].as_ptr(), 1, [0.0].as_mut_ptr()) },
            GETS,
        ),
        (
            "fmi2SetReal (continuous input)",
            |c| unsafe { fmi2SetReal(c, [vr::THETA].as_ptr(), 1, [0.01].as_ptr()) },
            &[
                Instantiated,
                InitializationMode,
                EventMode,
                ContinuousTimeMode,
            ],
        ),
        (
            "fmi2SetReal (tunable parameter)",
            |c| unsafe { fmi2SetReal(c, [vr::F_TRACTION_MAX].as_ptr(), 1, [2400.0].as_ptr()) },
            &[Instantiated, InitializationMode, EventMode],
        ),
        (
            "fmi2SetReal (fixed parameter)",
            |c| unsafe { fmi2SetReal(c, [vr::CR].as_ptr(), 1, [0.02].as_ptr()) },
            &[Instantiated, InitializationMode],
        ),
        ("fmi2DoStep", |c| unsafe { fmi2DoStep(c, 0.0, 0.1, 0) }, &[]),
        (
            "fmi2EnterInitializationMode",
            |c| unsafe { fmi2EnterInitializationMode(c) },
            &[Instantiated],
        ),
        (
            "fmi2ExitInitializationMode",
            |c| unsafe { fmi2ExitInitializationMode(c) },
            &[InitializationMode],
        ),
    ]
}

/// The phase a successful call leaves the instance in.
fn after(name: &str, before: Phase) -> Phase {
    match name {
        "fmi2EnterEventMode" => Phase::EventMode,
        "fmi2EnterContinuousTimeMode" => Phase::ContinuousTimeMode,
        "fmi2Terminate" => Phase::Terminated,
        "fmi2EnterInitializationMode" => Phase::InitializationMode,
        "fmi2ExitInitializationMode" => Phase::EventMode,
        _ => before,
    }
}

/// Every function of the table in every state of the ME state machine, each on a fresh instance:
/// allowed where the standard allows it (and the next state is the standard's), refused with
/// fmi2Error elsewhere, the state unchanged.
#[test]
fn every_me_function_in_every_state() {
    let mut refused = 0;
    for (name, call, allowed) in calls() {
        for p in ME_STATES {
            let c = me_in(p);
            let got = call(c);
            if allowed.contains(&p) {
                assert_eq!(got, OK, "{name} in {}", p.name());
                assert_eq!(phase(c), after(name, p), "{name} in {}", p.name());
            } else {
                assert_eq!(got, ERROR, "{name} in {}", p.name());
                assert_eq!(phase(c), p, "{name} in {}: the state changed", p.name());
                refused += 1;
            }
            // fmi2Reset brings it back from anywhere.
            unsafe {
                assert_eq!(fmi2Reset(c), OK);
                assert_eq!(phase(c), Phase::Instantiated);
                fmi2FreeInstance(c);
            }
        }
    }
    // 18 functions in 5 states: 42 allowed by the table, 48 refused.
    assert_eq!(refused, 48);
}

/// A Co-Simulation instance refuses every Model Exchange function, in every state it enters.
#[test]
fn co_simulation_refuses_model_exchange_functions() {
    let states = [
        Phase::Instantiated,
        Phase::InitializationMode,
        Phase::StepComplete,
        Phase::Terminated,
    ];
    for (k, p) in states.into_iter().enumerate() {
        for (name, call, _) in calls().into_iter().take(10) {
            let c = instantiate(1);
            unsafe {
                if k >= 1 {
                    assert_eq!(fmi2EnterInitializationMode(c), OK);
                }
                if k >= 2 {
                    assert_eq!(fmi2ExitInitializationMode(c), OK);
                }
                if k >= 3 {
                    assert_eq!(fmi2Terminate(c), OK);
                }
            }
            assert_eq!(call(c), ERROR, "{name} in {}", p.name());
            assert_eq!(phase(c), p);
            unsafe { fmi2FreeInstance(c) };
        }
    }
}

/// Wrong lengths, NULL arrays, non-finite states and times: fmi2Error, nothing changes.
#[test]
fn bad_arguments_are_refused_and_change_nothing() {
    let c = me_in(Phase::ContinuousTimeMode);
    let x0 = states(c);
    assert_eq!(x0, [0.0, 20.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    unsafe {
        let mut buf = [7.0; NX + 1];
        for n in [0, 1, 2, NX - 1, NX + 1] {
            assert_eq!(fmi2GetDerivatives(c, buf.as_mut_ptr(), n), ERROR);
            assert_eq!(fmi2GetContinuousStates(c, buf.as_mut_ptr(), n), ERROR);
            assert_eq!(fmi2SetContinuousStates(c, buf.as_ptr(), n), ERROR);
            assert_eq!(
                fmi2GetNominalsOfContinuousStates(c, buf.as_mut_ptr(), n),
                ERROR
            );
        }
        assert_eq!(fmi2GetEventIndicators(c, buf.as_mut_ptr(), 2), ERROR);
        assert_eq!(buf, [7.0; NX + 1], "a refused get wrote");
        assert_eq!(fmi2GetDerivatives(c, null_mut(), NX), ERROR);
        assert_eq!(fmi2GetEventIndicators(c, null_mut(), 1), ERROR);
        assert_eq!(fmi2SetContinuousStates(c, null(), NX), ERROR);
        for (k, bad) in [(1, f64::NAN), (0, f64::INFINITY), (7, f64::NEG_INFINITY)] {
            let mut x = [1.0; NX];
            x[k] = bad;
            assert_eq!(fmi2SetContinuousStates(c, x.as_ptr(), NX), ERROR);
        }
        assert_eq!(fmi2SetTime(c, f64::NAN), ERROR);
        let (mut e, mut t) = (0, 0);
        assert_eq!(fmi2CompletedIntegratorStep(c, 0, null_mut(), &mut t), ERROR);
        assert_eq!(fmi2CompletedIntegratorStep(c, 0, &mut e, null_mut()), ERROR);
        assert_eq!(fmi2EnterEventMode(c), OK);
        assert_eq!(fmi2NewDiscreteStates(c, null_mut()), ERROR);
        // Outputs, parameters and locals are not continuous states' business.
        assert_eq!(fmi2SetReal(c, [vr::V].as_ptr(), 1, [3.0].as_ptr()), ERROR);
        assert_eq!(phase(c), Phase::EventMode);
        assert_eq!(states(c), x0);
        fmi2FreeInstance(c);
    }
}

/// All the continuous states.
fn states(c: fmi2Component) -> [f64; NX] {
    let mut x = [f64::NAN; NX];
    assert_eq!(
        unsafe { fmi2GetContinuousStates(c, x.as_mut_ptr(), NX) },
        OK
    );
    x
}

/// All the derivatives.
fn all_derivatives(c: fmi2Component) -> [f64; NX] {
    let mut dx = [f64::NAN; NX];
    assert_eq!(unsafe { fmi2GetDerivatives(c, dx.as_mut_ptr(), NX) }, OK);
    dx
}

/// The derivatives of x and v.
fn derivatives(c: fmi2Component) -> [f64; 2] {
    let dx = all_derivatives(c);
    [dx[0], dx[1]]
}

fn indicator(c: fmi2Component) -> f64 {
    let mut z = [f64::NAN];
    assert_eq!(unsafe { fmi2GetEventIndicators(c, z.as_mut_ptr(), 1) }, OK);
    z[0]
}

/// An instance in continuous-time mode, braking as [`me_in`] left it, with the parameters and
/// inputs to compute the physics with.
fn braking() -> (Params, Inputs, fmi2Component) {
    let u = Inputs::still_air(0.0, 3000.0, 0.0);
    (Params::default(), u, me_in(Phase::ContinuousTimeMode))
}

/// Sets x and v, the energies as they are.
fn set_states(c: fmi2Component, x: f64, v: f64) {
    let mut all = states(c);
    all[..2].copy_from_slice(&[x, v]);
    assert_eq!(unsafe { fmi2SetContinuousStates(c, all.as_ptr(), NX) }, OK);
}

/// The right-hand side is the physics' hybrid model, bit for bit; a stop is an event whose
/// update holds the car (the states changed, one update settles), and a released brake uphill
/// rolls it back at the next event.
#[test]
fn rhs_indicator_and_event_update_are_the_physics() {
    let (p, u, c) = braking();
    unsafe {
        for v in [20.0, 7.5, 1e-3] {
            set_states(c, 10.0, v);
            let s = State { x: 10.0, v };
            let (dx, dv) = hybrid::derivatives(&p, &u, Mode::Forward, s);
            assert_eq!(
                derivatives(c).map(f64::to_bits),
                [dx.to_bits(), dv.to_bits()]
            );
            assert_eq!(
                indicator(c),
                hybrid::event_indicator(&p, &u, Mode::Forward, s)
            );
            // The output a is the derivative.
            let mut a = 0.0;
            assert_eq!(fmi2GetReal(c, [vr::A].as_ptr(), 1, &mut a), OK);
            assert_eq!(a.to_bits(), dv.to_bits());
        }
        // Past the stop (the solver's overshoot): the brake still acts backward, the indicator
        // has changed sign.
        set_states(c, 50.0, PAST_STOP);
        assert!(derivatives(c)[1] < -1.0);
        assert!(indicator(c) < 0.0);
        assert_eq!(fmi2EnterEventMode(c), OK);
        let mut info = fmi2EventInfo::default();
        assert_eq!(fmi2NewDiscreteStates(c, &mut info), OK);
        assert_eq!(info.valuesOfContinuousStatesChanged, fmi2True);
        assert_eq!(info.newDiscreteStatesNeeded, fmi2False);
        assert_eq!(info.terminateSimulation, fmi2False);
        assert_eq!(info.nextEventTimeDefined, fmi2False);
        // Settled: a second update changes nothing.
        assert_eq!(fmi2NewDiscreteStates(c, &mut info), OK);
        assert_eq!(info.valuesOfContinuousStatesChanged, fmi2False);
        assert_eq!(fmi2EnterContinuousTimeMode(c), OK);
        assert_eq!(states(c)[..2], [50.0, 0.0]);
        assert_eq!(derivatives(c), [0.0, 0.0]);
        assert!(
            indicator(c) > 0.0,
            "held: brake plus rolling resistance to spare"
        );
        // Brake released on a 10 % slope, at an event: the car rolls back.
        assert_eq!(fmi2EnterEventMode(c), OK);
        assert_eq!(
            fmi2SetReal(c, [vr::F_BRAKE, vr::THETA].as_ptr(), 2, [0.0, 0.1].as_ptr()),
            OK
        );
        assert!(indicator(c) < 0.0);
        assert_eq!(fmi2NewDiscreteStates(c, &mut info), OK);
        assert_eq!(info.valuesOfContinuousStatesChanged, fmi2False);
        assert_eq!(fmi2EnterContinuousTimeMode(c), OK);
        let back = Inputs::still_air(0.0, 0.0, 0.1);
        let rest = State { x: 50.0, v: 0.0 };
        let (_, dv) = hybrid::derivatives(&p, &back, Mode::Backward, rest);
        assert!(dv < 0.0);
        assert_eq!(derivatives(c), [0.0, dv]);
        fmi2FreeInstance(c);
    }
}

/// The derivatives of the energy states are the physics' powers in the mode, bit for bit (the
/// brake's power continued through v = 0 in the forward mode), and none while held; the P_*
/// outputs are those derivatives; the states E_* are what the solver sets.
#[test]
fn energy_derivatives_are_the_powers_in_the_mode() {
    let (p, u, c) = braking();
    let powers = |m: Mode, v: f64| {
        let e = hybrid::powers(&p, &u, m, v);
        [e.traction, e.brake, e.aero, e.roll, e.potential, e.linear].map(f64::to_bits)
    };
    // The powers: the derivatives of the energies (the states after x and v).
    let me = vehicle_body::MODEL_EXCHANGE.unwrap();
    let p_vrs: [u32; 6] = std::array::from_fn(|k| {
        MODEL_INFO
            .real_at(me.derivatives[2 + k])
            .unwrap()
            .value_reference
    });
    unsafe {
        for v in [20.0, 0.5, -1e-9] {
            set_states(c, 10.0, v);
            let dx = all_derivatives(c);
            assert_eq!(
                dx[2..].iter().map(|d| d.to_bits()).collect::<Vec<_>>(),
                powers(Mode::Forward, v)
            );
            let mut y = [f64::NAN; 6];
            assert_eq!(fmi2GetReal(c, p_vrs.as_ptr(), 6, y.as_mut_ptr()), OK);
            assert_eq!(y.map(f64::to_bits), powers(Mode::Forward, v));
        }
        // The brake takes power while the car moves, traction none (no traction set).
        set_states(c, 10.0, 20.0);
        let dx = all_derivatives(c);
        assert!(
            dx[3] > 0.0 && dx[2] == 0.0 && dx[4] > 0.0 && dx[5] > 0.0,
            "{dx:?}"
        );
        // The energies are states: set, read back, and they do not move the other derivatives.
        let mut x = states(c);
        let before = derivatives(c);
        x[2..].copy_from_slice(&[1e5, 2e4, 3e3, 4e2, -50.0, 6.0]);
        assert_eq!(fmi2SetContinuousStates(c, x.as_ptr(), NX), OK);
        assert_eq!(states(c), x);
        assert_eq!(derivatives(c), before);
        // Stopped and held: no power at all.
        set_states(c, 10.0, 0.0);
        event_update(c);
        assert_eq!(all_derivatives(c)[2..], [0.0; 6]);
        fmi2FreeInstance(c);
    }
}

/// Event mode, one event update, back to continuous-time mode.
fn event_update(c: fmi2Component) {
    let mut info = fmi2EventInfo::default();
    unsafe {
        assert_eq!(fmi2EnterEventMode(c), OK);
        assert_eq!(fmi2NewDiscreteStates(c, &mut info), OK);
        assert_eq!(fmi2EnterContinuousTimeMode(c), OK);
    }
}

/// An FMU state saved in continuous-time mode comes back with its states and mode; the
/// (de)serialized one too.
#[test]
fn fmu_states_restore_the_continuous_states_and_the_mode() {
    let c = me_in(Phase::ContinuousTimeMode);
    unsafe {
        set_states(c, 3.0, 12.0);
        let before = derivatives(c);
        let mut s = null_mut();
        assert_eq!(fmi2GetFMUstate(c, &mut s), OK);
        // Stop the car (held), then restore the moving state.
        set_states(c, 9.0, 0.0);
        assert_eq!(fmi2EnterEventMode(c), OK);
        let mut info = fmi2EventInfo::default();
        assert_eq!(fmi2NewDiscreteStates(c, &mut info), OK);
        assert_eq!(derivatives(c), [0.0, 0.0]);
        assert_eq!(fmi2SetFMUstate(c, s), OK);
        assert_eq!(phase(c), Phase::ContinuousTimeMode);
        assert_eq!(derivatives(c), before);
        let bytes = serialize(c, s);
        let n = bytes.len();
        let other = instantiate(0);
        let mut t = null_mut();
        assert_eq!(
            fmi2DeSerializeFMUstate(other, bytes.as_ptr() as *const fmi2Byte, n, &mut t),
            OK
        );
        assert_eq!(fmi2SetFMUstate(other, t), OK);
        assert_eq!(derivatives(other), before);
        // A Co-Simulation instance refuses a state in a Model Exchange mode.
        let cs = instantiate(1);
        let mut r = null_mut();
        assert_eq!(
            fmi2DeSerializeFMUstate(cs, bytes.as_ptr() as *const fmi2Byte, n, &mut r),
            ERROR
        );
        fmi2FreeInstance(cs);
        fmi2FreeInstance(other);
        fmi2FreeInstance(c);
    }
}

/// What an ME instance shows of itself: derivatives, event indicator and states, as bits.
fn observe(c: fmi2Component) -> Vec<u64> {
    let mut all = all_derivatives(c).to_vec();
    all.push(indicator(c));
    all.extend(states(c));
    all.into_iter().map(f64::to_bits).collect()
}

/// Event mode, one event update, continuous-time mode: the update's flags and what it shows.
fn event(c: fmi2Component) -> ([i32; 2], Vec<u64>) {
    let mut info = fmi2EventInfo::default();
    unsafe {
        assert_eq!(fmi2EnterEventMode(c), OK);
        assert_eq!(fmi2NewDiscreteStates(c, &mut info), OK);
        assert_eq!(fmi2EnterContinuousTimeMode(c), OK);
    }
    (
        [
            info.valuesOfContinuousStatesChanged,
            info.newDiscreteStatesNeeded,
        ],
        observe(c),
    )
}

/// The mode is part of the FMU state: saved after the solver crossed v = 0 (braking, the speed
/// a rounding below 0, still in the forward mode) and before the event update, the state comes
/// back in the forward mode, into this instance, into another one and through its bytes, and
/// all continue identically: the same derivatives (the brake still acting backward), and at
/// the event the same stop. A mode recomputed from the speed's sign would be the backward
/// mode, with the brake pushing the car forward.
#[test]
fn the_mode_between_a_zero_crossing_and_its_event_is_saved_and_restored() {
    let (p, u, c) = braking();
    unsafe {
        assert_eq!(fmi2SetTime(c, 4.0), OK);
        set_states(c, 50.0, PAST_STOP);
        let crossed = observe(c);
        let s = State {
            x: 50.0,
            v: PAST_STOP,
        };
        let (_, dv) = hybrid::derivatives(&p, &u, Mode::Forward, s);
        assert_eq!(crossed[1], dv.to_bits(), "still the forward mode");
        assert!(dv < -1.0 && indicator(c) < 0.0);
        let (_, dv_back) = hybrid::derivatives(&p, &u, Mode::Backward, s);
        assert!(
            dv_back > 1.0,
            "the backward mode would push the car: {dv_back}"
        );
        let mut saved = null_mut();
        assert_eq!(fmi2GetFMUstate(c, &mut saved), OK);
        let bytes = serialize(c, saved);
        // Into a fresh instance, by pointer copy through the bytes.
        let other = instantiate(0);
        let mut t = null_mut();
        assert_eq!(
            fmi2DeSerializeFMUstate(
                other,
                bytes.as_ptr() as *const fmi2Byte,
                bytes.len(),
                &mut t
            ),
            OK
        );
        assert_eq!(fmi2SetFMUstate(other, t), OK);
        assert_eq!(phase(other), Phase::ContinuousTimeMode);
        assert_eq!(observe(other), crossed);
        // This instance goes on to the event (held at the stop), then back to the saved state.
        let held = event(c);
        assert_eq!(held.0, [fmi2True, fmi2False]);
        assert_eq!(derivatives(c), [0.0, 0.0]);
        assert_eq!(fmi2SetFMUstate(c, saved), OK);
        assert_eq!(observe(c), crossed);
        // Both continue identically: the event update holds both at the same place.
        assert_eq!(event(c), held);
        assert_eq!(event(other), held);
        // And a continuous-time step after it: the same.
        set_states(c, 50.0, 0.0);
        set_states(other, 50.0, 0.0);
        assert_eq!(observe(other), observe(c));
        fmi2FreeInstance(other);
        fmi2FreeInstance(c);
    }
}

/// The Jacobian of the derivatives: d(v, a)/d(x, v) and d a / d inputs from the physics'
/// forces_jacobian, through fmi2GetDirectionalDerivative with the states as knowns.
#[test]
fn directional_derivatives_of_the_derivatives() {
    let (p, u, c) = braking();
    set_states(c, 3.0, 15.0);
    let j = vehicle_physics::forces_jacobian(&p, &u, 15.0).unwrap();
    let dd = |unknown: u32, known: u32| {
        let mut d = f64::NAN;
        let s = unsafe {
            fmi2GetDirectionalDerivative(c, &unknown, 1, &known, 1, [1.0].as_ptr(), &mut d)
        };
        (s, d)
    };
    assert_eq!(dd(vr::A, vr::V), (OK, j.da_dv));
    assert_eq!(dd(vr::A, vr::X), (OK, 0.0));
    assert_eq!(dd(vr::V, vr::V), (OK, 1.0));
    assert_eq!(dd(vr::V, vr::X), (OK, 0.0));
    assert_eq!(dd(vr::X, vr::X), (OK, 1.0));
    assert_eq!(dd(vr::A, vr::F_BRAKE), (OK, j.a[1]));
    // The other outputs with respect to the states too: F_aero on the speed.
    assert_eq!(dd(vehicle_body::vr::F_AERO, vr::V), (OK, -j.f_aero[3]));
    assert_eq!(dd(vehicle_body::vr::F_AERO, vr::X), (OK, 0.0));
    // A Co-Simulation instance takes inputs only as knowns.
    let cs = instantiate(1);
    unsafe {
        assert_eq!(fmi2EnterInitializationMode(cs), OK);
        assert_eq!(fmi2ExitInitializationMode(cs), OK);
        let mut d = 0.0;
        assert_eq!(
            fmi2GetDirectionalDerivative(cs, &vr::A, 1, &vr::V, 1, [1.0].as_ptr(), &mut d),
            ERROR
        );
        fmi2FreeInstance(cs);
        fmi2FreeInstance(c);
    }
}

/// An ME instance in continuous-time mode in `mode` (from v0 with the inputs `u`, F1 and a
/// rotating mass on), its inputs set.
fn me_moving(v0: f64, u: [f64; 4]) -> fmi2Component {
    let c = instantiate(0);
    unsafe {
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), OK);
        let (m_rot, f1) = (vehicle_body::vr::M_ROT, vehicle_body::vr::F1);
        assert_eq!(
            fmi2SetReal(c, [vr::V0, m_rot, f1].as_ptr(), 3, [v0, 35.0, 4.0].as_ptr()),
            OK
        );
        assert_eq!(fmi2SetReal(c, INPUT_VRS.as_ptr(), 4, u.as_ptr()), OK);
        assert_eq!(fmi2EnterInitializationMode(c), OK);
        assert_eq!(fmi2ExitInitializationMode(c), OK);
        let mut info = fmi2EventInfo::default();
        assert_eq!(fmi2NewDiscreteStates(c, &mut info), OK);
        assert_eq!(fmi2EnterContinuousTimeMode(c), OK);
    }
    c
}

/// Every unknown of ModelStructure's Outputs and Derivatives (the Real ones) with respect to
/// every known (the inputs and the continuous states), through fmi2GetDirectionalDerivative
/// under Model Exchange, against central finite differences through the same instance, in
/// each mode (forward, backward, held), within 1e-6 relative; and 0 exactly wherever the model
/// description declares no dependency (where it declares one, the finite difference decides).
/// Not under Miri: it parses the model description (about 45 s there, even with one known);
/// under Miri, `directional_derivatives_of_the_derivatives` above makes the same calls under
/// Model Exchange.
#[test]
#[cfg_attr(miri, ignore = "parses the XML, 45 s under Miri; see the doc comment")]
fn directional_derivatives_of_every_unknown_are_the_finite_differences_in_each_mode() {
    use fmi2_schema::model_description::{ModelDescription, VariableKind};
    let md = ModelDescription::from_xml(vehicle_body::MODEL_DESCRIPTION_XML).unwrap();
    let var = |i: usize| &md.model_variables[i - 1];
    let me = vehicle_body::MODEL_EXCHANGE.unwrap();
    let vr_of_slot = |slot: usize| MODEL_INFO.real_at(slot).unwrap().value_reference;
    let state_vrs: Vec<u32> = me.states.iter().map(|s| vr_of_slot(*s)).collect();
    let inputs = INPUT_VRS;
    // (unknown vr, declared dependencies as vrs), Real unknowns only.
    let mut unknowns: Vec<(u32, Vec<u32>)> = Vec::new();
    for u in md
        .model_structure
        .outputs
        .iter()
        .chain(&md.model_structure.derivatives)
    {
        if !matches!(var(u.index).kind, VariableKind::Real(_)) {
            continue;
        }
        let deps = u.dependencies.as_ref().expect("declared");
        let entry = (
            var(u.index).value_reference,
            deps.iter().map(|d| var(*d).value_reference).collect(),
        );
        if !unknowns.contains(&entry) {
            unknowns.push(entry);
        }
    }
    let real_outputs = md
        .model_variables
        .iter()
        .filter(|v| {
            v.causality == fmi2_schema::Causality::Output && matches!(v.kind, VariableKind::Real(_))
        })
        .count();
    assert_eq!(
        unknowns.len(),
        real_outputs,
        "every Real output (some are derivatives too)"
    );
    let get = |c: fmi2Component, vr: u32| {
        let mut y = f64::NAN;
        assert_eq!(unsafe { fmi2GetReal(c, &vr, 1, &mut y) }, OK);
        y
    };
    let cases = [
        (Mode::Forward, 14.0, [500.0, 900.0, 0.05, 3.0]),
        (Mode::Backward, -6.0, [300.0, 400.0, 0.12, -2.0]),
        (Mode::Held, 0.0, [200.0, 3000.0, 0.03, 1.0]),
    ];
    let mut compared = 0;
    for &(mode, v0, u) in &cases {
        let c = me_moving(v0, u);
        // Away from x = 0 and with energies on the clock.
        let mut x = states(c);
        x[0] = 120.0;
        x[2..].copy_from_slice(&[5e4, 1e4, 3e3, 2e3, -700.0, 60.0]);
        unsafe { assert_eq!(fmi2SetContinuousStates(c, x.as_ptr(), NX), OK) };
        if mode == Mode::Held {
            assert_eq!(derivatives(c), [0.0, 0.0], "held");
        } else {
            assert!(derivatives(c)[1] != 0.0, "moving");
        }
        let knowns: Vec<u32> = inputs.iter().chain(&state_vrs).copied().collect();
        for &k in &knowns {
            let is_state = state_vrs.contains(&k);
            let x0 = if is_state {
                states(c)[state_vrs.iter().position(|s| *s == k).unwrap()]
            } else {
                get(c, k)
            };
            let h = if k == 2 {
                1e-6
            } else {
                1e-5 * x0.abs().max(1.0)
            };
            let set = |value: f64| unsafe {
                if is_state {
                    let mut all = states(c);
                    all[state_vrs.iter().position(|s| *s == k).unwrap()] = value;
                    assert_eq!(fmi2SetContinuousStates(c, all.as_ptr(), NX), OK);
                } else {
                    assert_eq!(fmi2SetReal(c, &k, 1, &value), OK);
                }
            };
            for (unknown, deps) in &unknowns {
                let mut d = f64::NAN;
                let s = unsafe {
                    fmi2GetDirectionalDerivative(c, unknown, 1, &k, 1, [1.0].as_ptr(), &mut d)
                };
                assert_eq!(s, OK, "d{unknown}/d{k} in {mode:?}");
                set(x0 + h);
                let hi = get(c, *unknown);
                set(x0 - h);
                let lo = get(c, *unknown);
                set(x0);
                let fd = (hi - lo) / (2.0 * h);
                let scale = hi.abs().max(lo.abs()).max(1.0);
                assert!(
                    (fd - d).abs() <= 1e-6 * d.abs().max(1.0) + 1e-13 * scale / h,
                    "{mode:?}: d{unknown}/d{k} = {d}, finite difference {fd}"
                );
                if !deps.contains(&k) {
                    assert_eq!(d, 0.0, "{mode:?}: d{unknown}/d{k} not declared");
                }
                compared += 1;
            }
        }
        unsafe { fmi2FreeInstance(c) };
    }
    assert_eq!(
        compared,
        cases.len() * (inputs.len() + state_vrs.len()) * unknowns.len()
    );
}
