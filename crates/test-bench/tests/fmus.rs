//! The generic FMI 2.0 checks over all three FMUs of the bench (VehicleBody, DriveCycle,
//! Driver), through our loader, on FMUs packaged from the cdylibs of this very build:
//!
//! - the state-changing functions in every reachable state follow the standard's table
//!   (FMI 2.0.4, section 4.2.4), and a refused call returns fmi2Error, changes nothing (the
//!   serialized FMU state is byte-identical) and the instance goes on;
//! - impossible values (NaN, out of [min, max], outputs, unknown references, wrong
//!   communication points, bad steps) are refused the same way;
//! - FMU states round-trip and resume bit-exactly.
//!
//! `conformance.rs` beside this file is the full FMI 2.0 conformance suite over the three FMUs;
//! `tests/conformance.rs` of the root package goes deeper on VehicleBody's physics through the
//! C API.

mod common;

use common::{each, fmus, snapshot};
use fmi2_loader::{Causality, Fmu, Instance, Value, Variability, VariableType};
use fmi2_sys::fmi2StatusKind;

/// `(value reference, start)` of the Real inputs.
fn real_inputs(inst: &Instance) -> Vec<(u32, f64)> {
    inst.model_description()
        .model_variables
        .iter()
        .filter(|v| v.causality == Causality::Input && v.variable_type() == VariableType::Real)
        .map(|v| match v.start() {
            Some(Value::Real(x)) => (v.value_reference, x),
            other => panic!("{}: start {other:?}", v.name),
        })
        .collect()
}

fn all_reals(inst: &Instance) -> Vec<u32> {
    inst.model_description()
        .model_variables
        .iter()
        .filter(|v| v.variable_type() == VariableType::Real)
        .map(|v| v.value_reference)
        .collect()
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Reach {
    Instantiated,
    Init,
    StepComplete,
    Terminated,
}

const REACHABLE: [Reach; 4] = [
    Reach::Instantiated,
    Reach::Init,
    Reach::StepComplete,
    Reach::Terminated,
];

fn drive(fmu: &Fmu, s: Reach) -> Instance {
    let mut inst = fmu.instantiate("generic", false).expect("instantiate");
    if s == Reach::Instantiated {
        return inst;
    }
    inst.setup_experiment(None, 0.0, None).unwrap();
    inst.enter_initialization_mode().unwrap();
    if s == Reach::Init {
        let r = all_reals(&inst);
        inst.get_real(&r).unwrap(); // fill the output cache: equal snapshots mean "unchanged"
        return inst;
    }
    inst.exit_initialization_mode().unwrap();
    inst.do_step(0.0, 0.5, true).unwrap();
    if s == Reach::StepComplete {
        let r = all_reals(&inst);
        inst.get_real(&r).unwrap();
        return inst;
    }
    inst.terminate().unwrap();
    inst
}

/// The state after a successful `function` from `s`.
fn transition(function: &str, s: Reach) -> Reach {
    match function {
        "fmi2EnterInitializationMode" => Reach::Init,
        "fmi2ExitInitializationMode" => Reach::StepComplete,
        "fmi2Terminate" => Reach::Terminated,
        _ => s,
    }
}

/// The rest of a normal life from state `s`: every call succeeds.
fn go_on(inst: &mut Instance, s: Reach, context: &str) {
    let fail = |what: &str, e: fmi2_loader::Error| -> ! { panic!("{context}: {what}: {e}") };
    let mut s = s;
    if s == Reach::Terminated {
        inst.reset().unwrap_or_else(|e| fail("reset", e));
        s = Reach::Instantiated;
    }
    if s == Reach::Instantiated {
        inst.setup_experiment(None, 0.0, None)
            .unwrap_or_else(|e| fail("setup", e));
        inst.enter_initialization_mode()
            .unwrap_or_else(|e| fail("enter", e));
        s = Reach::Init;
    }
    if s == Reach::Init {
        inst.exit_initialization_mode()
            .unwrap_or_else(|e| fail("exit", e));
    }
    let t = inst
        .get_real_status(fmi2StatusKind::fmi2LastSuccessfulTime)
        .unwrap_or_else(|e| fail("time", e));
    inst.do_step(t, 0.25, true)
        .unwrap_or_else(|e| panic!("{context}: cannot go on: {e}"));
    let r = all_reals(inst);
    let out = inst.get_real(&r).unwrap();
    assert!(out.iter().all(|x| x.is_finite()), "{context}: {out:?}");
}

type Call = fn(&mut Instance, Reach) -> bool;

/// `(function, states where the standard allows it, the call; true if it succeeded)`.
const TABLE: [(&str, &[Reach], Call); 7] = [
    ("fmi2SetupExperiment", &[Reach::Instantiated], |i, _| {
        i.setup_experiment(None, 0.0, None).is_ok()
    }),
    (
        "fmi2EnterInitializationMode",
        &[Reach::Instantiated],
        |i, _| i.enter_initialization_mode().is_ok(),
    ),
    ("fmi2ExitInitializationMode", &[Reach::Init], |i, _| {
        i.exit_initialization_mode().is_ok()
    }),
    ("fmi2DoStep", &[Reach::StepComplete], |i, _| {
        i.do_step(0.5, 0.1, true).is_ok()
    }),
    ("fmi2Terminate", &[Reach::StepComplete], |i, _| {
        i.terminate().is_ok()
    }),
    (
        "fmi2GetReal",
        &[Reach::Init, Reach::StepComplete, Reach::Terminated],
        |i, _| {
            let r = all_reals(i);
            i.get_real(&r).is_ok()
        },
    ),
    (
        "fmi2SetReal",
        &[Reach::Instantiated, Reach::Init, Reach::StepComplete],
        |i, _| {
            let (v, x): (Vec<u32>, Vec<f64>) = real_inputs(i).into_iter().unzip();
            i.set_real(&v, &x).is_ok()
        },
    ),
];

#[test]
fn state_changing_functions_follow_the_standard_table_in_every_state() {
    each(|name, fmu| {
        for s in REACHABLE {
            for (function, allowed, call) in TABLE {
                let context = format!("{name}: {function} in {s:?}");
                let mut inst = drive(fmu, s);
                let before = snapshot(&mut inst);
                let ok = call(&mut inst, s);
                assert_eq!(ok, allowed.contains(&s), "{context}");
                if !ok {
                    assert_eq!(
                        snapshot(&mut inst),
                        before,
                        "{context}: refused, yet changed"
                    );
                    assert!(
                        inst.log().iter().any(|m| m.category == "logStatusError"),
                        "{context}: refused without a logged reason"
                    );
                }
                let after = if ok { transition(function, s) } else { s };
                go_on(&mut inst, after, &context);
            }
        }
    });
}

#[test]
fn impossible_values_are_refused_and_change_nothing() {
    each(|name, fmu| {
        let mut inst = drive(fmu, Reach::StepComplete);
        let md = inst.model_description().clone();
        let mut refused = 0;
        let mut check = |inst: &mut Instance, what: String, f: &dyn Fn(&mut Instance) -> bool| {
            let before = snapshot(inst);
            assert!(!f(inst), "{name}: {what} was accepted");
            assert_eq!(
                snapshot(inst),
                before,
                "{name}: {what} changed the instance"
            );
            refused += 1;
        };
        for v in &md.model_variables {
            let vr = v.value_reference;
            match (v.variable_type(), v.causality) {
                (VariableType::Real, Causality::Input) => {
                    for bad in [f64::NAN, f64::INFINITY] {
                        check(&mut inst, format!("{} = {bad}", v.name), &|i| {
                            i.set_real(&[vr], &[bad]).is_ok()
                        });
                    }
                }
                (VariableType::Real, Causality::Output) => {
                    check(&mut inst, format!("setting output {}", v.name), &|i| {
                        i.set_real(&[vr], &[1.0]).is_ok()
                    });
                }
                (_, Causality::Parameter) if v.variability == Variability::Fixed => {
                    check(
                        &mut inst,
                        format!("fixed {} after init", v.name),
                        &|i| match v.variable_type() {
                            VariableType::Real => i.set_real(&[vr], &[1.0]).is_ok(),
                            VariableType::Integer => i.set_integer(&[vr], &[1]).is_ok(),
                            _ => i.set_boolean(&[vr], &[true]).is_ok(),
                        },
                    );
                }
                _ => {}
            }
        }
        check(&mut inst, "an unknown value reference".into(), &|i| {
            i.get_real(&[99_999]).is_ok()
        });
        for (t, h) in [(0.7, 0.1), (0.5, 0.0), (0.5, -0.1), (0.5, f64::NAN)] {
            check(&mut inst, format!("fmi2DoStep({t}, {h})"), &|i| {
                i.do_step(t, h, true).is_ok()
            });
        }
        assert!(refused >= 6, "{name}: {refused} refusals checked");
        go_on(&mut inst, Reach::StepComplete, name);
    });
}

/// The glue logs in these categories; each model description must declare them.
#[test]
fn the_glues_log_categories_are_declared() {
    use fmi2_export::glue;
    each(|name, fmu| {
        let md = fmu.model_description();
        for cat in [
            glue::LOG_STATUS_ERROR,
            glue::LOG_STATUS_WARNING,
            glue::LOG_STATUS_FATAL,
            glue::LOG_EVENTS,
            glue::LOG_CALLS,
        ] {
            assert!(
                md.log_categories.iter().any(|c| c.name == cat),
                "{name}: category {cat} is not declared"
            );
        }
    });
}

#[test]
fn integer_parameters_out_of_range_are_refused_before_initialization() {
    each(|name, fmu| {
        let mut inst = fmu.instantiate("ints", false).unwrap();
        let md = inst.model_description().clone();
        for v in md
            .model_variables
            .iter()
            .filter(|v| v.variable_type() == VariableType::Integer)
        {
            let (Some(Value::Integer(lo)), Some(Value::Integer(hi))) = (v.min(), v.max()) else {
                continue;
            };
            for bad in [lo - 1, hi + 1] {
                let before = snapshot(&mut inst);
                assert!(
                    inst.set_integer(&[v.value_reference], &[bad]).is_err(),
                    "{name}: {} = {bad} accepted",
                    v.name
                );
                assert_eq!(snapshot(&mut inst), before);
            }
        }
    });
}

#[test]
fn fmu_states_round_trip_and_resume_bit_exactly() {
    each(|name, fmu| {
        let mut inst = drive(fmu, Reach::StepComplete);
        let inputs = real_inputs(&inst);
        let reals = all_reals(&inst);
        // Inputs that make every FMU do something (forces, speeds).
        let (v, _): (Vec<u32>, Vec<f64>) = inputs.iter().copied().unzip();
        let x: Vec<f64> = (0..v.len()).map(|k| 0.5 + 0.1 * k as f64).collect();
        inst.set_real(&v, &x).unwrap();
        let saved = inst.get_fmu_state().unwrap();
        let bytes = inst.serialize_fmu_state(&saved).unwrap();
        let run = |inst: &mut Instance| -> Vec<u64> {
            let mut out = Vec::new();
            for k in 0..20 {
                inst.do_step(0.5 + k as f64 * 0.05, 0.05, true).unwrap();
                out.extend(inst.get_real(&reals).unwrap().iter().map(|x| x.to_bits()));
            }
            out
        };
        let first = run(&mut inst);
        inst.set_fmu_state(&saved).unwrap();
        assert_eq!(run(&mut inst), first, "{name}: after fmi2SetFMUstate");
        let restored = inst.deserialize_fmu_state(&bytes).unwrap();
        inst.set_fmu_state(&restored).unwrap();
        assert_eq!(run(&mut inst), first, "{name}: after (de)serialization");
    });
}

/// The DriveCycle FMU plays the cycle as `drive_cycles` reads it, bit for bit, at communication
/// points that are sample times and between them, for every cycle code.
#[test]
fn drive_cycle_outputs_are_the_cycle_exactly() {
    let (_, path) = &fmus()[0];
    let fmu = Fmu::open(path).unwrap();
    for (code, name) in drive_cycles::BUILTIN_NAMES.iter().enumerate() {
        let cycle = drive_cycles::Cycle::builtin(name).unwrap();
        let mut inst = fmu.instantiate("cycle", false).unwrap();
        inst.setup_experiment(None, 0.0, None).unwrap();
        inst.set_integer_by_name("cycle", code as i32 + 1).unwrap();
        inst.enter_initialization_mode().unwrap();
        inst.exit_initialization_mode().unwrap();
        assert_eq!(inst.get_real_by_name("t_end").unwrap(), cycle.end_s());
        let (mut t, h) = (0.0, 0.25);
        let (mut h1, mut h2) = (0, 0);
        while t < cycle.end_s() {
            inst.do_step(t, h, true).unwrap();
            t += h;
            let v = inst.get_real_by_name("v_ref").unwrap();
            let a = inst.get_real_by_name("a_ref").unwrap();
            assert_eq!(v, cycle.speed_at_near(t, &mut h1), "{name} v_ref at {t}");
            assert_eq!(a, cycle.slope_at_near(t, &mut h2), "{name} a_ref at {t}");
            assert_eq!(inst.get_real_by_name("theta_ref").unwrap(), 0.0);
            assert_eq!(
                inst.get_boolean_by_name("done").unwrap(),
                t >= cycle.end_s()
            );
        }
    }
}
