//! Cross-check with an independent importer: the rust-fmi `fmi` crate (0.8) loads the packaged
//! FMU, runs the same UDDS force trace as our loader and must give bit-identical outputs; FMU
//! states serialized by one importer resume in the other; `fmi-schema` (whose structs refuse
//! unknown attributes and elements) parses our modelDescription.xml and reports the same
//! variables and capabilities as our loader.
//!
//! Needs libclang at build time (rust-fmi's `fmi-sys` runs bindgen): `--features rust-fmi`.
#![cfg(feature = "rust-fmi")]
mod common;

use std::io::{Read, Write};
use std::str::FromStr;

use drive_cycles::Cycle;
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::fmi2::{Fmi2Error, schema};
use fmi::traits::FmiImport;
use fmi2_loader::{self as loader, Fmu, VariableKind};
use vehicle_physics::Params;
use vehicle_verify::demand;

use common::{H, SUBSTEPS};

/// The UDDS force demand per 1 s interval (the demand of the sample ending it), flat road.
fn udds_forces() -> Vec<(f64, f64)> {
    let cycle = Cycle::builtin("udds").unwrap();
    demand::series(&cycle, &Params::default(), 0.0)[1..]
        .iter()
        .map(|s| (s.f_traction_n, s.f_brake_n))
        .collect()
}

const MASS: f64 = 1450.0;

fn names_to_vrs(md: &loader::ModelDescription, names: &[&str]) -> Vec<u32> {
    names
        .iter()
        .map(|n| md.variable(n).unwrap().value_reference)
        .collect()
}

/// The Real outputs, in model-description order.
fn output_names(md: &loader::ModelDescription) -> Vec<String> {
    md.model_variables
        .iter()
        .filter(|v| {
            v.causality == loader::Causality::Output && matches!(v.kind, VariableKind::Real(_))
        })
        .map(|v| v.name.clone())
        .collect()
}

/// The names of `items`, as `name` reads them.
fn names<'a, T>(items: &'a [T], name: impl Fn(&'a T) -> &'a str) -> Vec<&'a str> {
    items.iter().map(name).collect()
}

/// How many Real outputs the packaged FMU has (the trace's row width), from its own XML.
fn n_outputs() -> usize {
    output_names(Fmu::open(common::fmu()).unwrap().model_description()).len()
}

/// Our loader's value references of the Real outputs and of the inputs `F_traction`, `F_brake`.
fn our_vrs(md: &loader::ModelDescription) -> (Vec<u32>, [u32; 2]) {
    let outs = names_to_vrs(
        md,
        &output_names(md)
            .iter()
            .map(|s| s.as_str())
            .collect::<Vec<_>>(),
    );
    let inputs = names_to_vrs(md, &["F_traction", "F_brake"]);
    (outs, inputs.try_into().unwrap())
}

/// An instance through our loader initialized with mass [`MASS`].
fn our_instance(fmu: &Fmu, name: &str) -> loader::Instance {
    common::initialized(fmu, name, &[("m", MASS)])
}

/// The trace through our loader: bits of every Real output after every step.
fn run_ours(fmu: &Fmu, forces: &[(f64, f64)]) -> Vec<u64> {
    let (outs, inputs) = our_vrs(fmu.model_description());
    let mut inst = our_instance(fmu, "ours");
    common::step_forces(&mut inst, inputs, &outs, forces, 0.0)
}

/// A rust-fmi instance initialized with mass [`MASS`], and the value references it uses (from
/// rust-fmi's own parse of the model description).
fn rust_fmi_instance(import: &Fmi2Import, name: &str) -> (InstanceCS, Vec<u32>, [u32; 2]) {
    let md = import.model_description();
    let vr = |n: &str| md.model_variable_by_name(n).unwrap().value_reference;
    let outs: Vec<u32> = md
        .model_variables
        .variables
        .iter()
        .filter(|v| {
            v.causality == schema::Causality::Output
                && matches!(v.elem, schema::ScalarVariableElement::Real(_))
        })
        .map(|v| v.value_reference)
        .collect();
    let mut inst = import.instantiate_cs(name, false, false).unwrap();
    Common::setup_experiment(&mut inst, None, 0.0, None).unwrap();
    Common::enter_initialization_mode(&mut inst).unwrap();
    inst.set_real(&[vr("m")], &[MASS]).unwrap();
    Common::exit_initialization_mode(&mut inst).unwrap();
    (inst, outs, [vr("F_traction"), vr("F_brake")])
}

/// Steps `inst` over `forces` from interval `from` on; bits of every output after every step.
fn run_rust_fmi(
    inst: &mut InstanceCS,
    outs: &[u32],
    inputs: [u32; 2],
    forces: &[(f64, f64)],
    from: usize,
) -> Vec<u64> {
    let mut out = Vec::new();
    let mut values = vec![0.0; outs.len()];
    // The same float accumulation as the loader run, so the communication points are equal.
    let mut t = 0.0;
    for _ in 0..from * SUBSTEPS {
        t += H;
    }
    for &(traction, brake) in &forces[from..] {
        inst.set_real(&inputs, &[traction, brake]).unwrap();
        for _ in 0..SUBSTEPS {
            inst.do_step(t, H, true).unwrap();
            t += H;
            inst.get_real(outs, &mut values).unwrap();
            out.extend(values.iter().map(|x| x.to_bits()));
        }
    }
    out
}

#[test]
fn rust_fmi_runs_the_udds_trace_bit_identical_to_our_loader() {
    let forces = udds_forces();
    let ours = run_ours(&Fmu::open(common::fmu()).unwrap(), &forces);

    let import: Fmi2Import = fmi::import::from_path(common::fmu()).expect("rust-fmi imports");
    let (mut inst, outs, inputs) = rust_fmi_instance(&import, "rust-fmi");
    assert_eq!(Common::get_version(&inst), "2.0");
    assert_eq!(Common::get_types_platform(&inst), "default");
    let n = n_outputs();
    assert_eq!(outs.len(), n);
    let theirs = run_rust_fmi(&mut inst, &outs, inputs, &forces, 0);
    assert_eq!(theirs.len(), forces.len() * SUBSTEPS * n);
    assert!(
        ours == theirs,
        "rust-fmi and our loader disagree on the UDDS trace"
    );
    // The car really drove the cycle (about 12 km).
    let x_end = f64::from_bits(theirs[theirs.len() - n + 1]);
    assert!(
        (10_000.0..14_000.0).contains(&x_end),
        "x at the end: {x_end}"
    );
    // rust-fmi sees the documented refusals as errors too.
    let t_end = inst.last_successful_time().unwrap();
    assert!(matches!(
        inst.do_step(t_end, 0.0, true),
        Err(Fmi2Error::Error)
    ));
    assert!(matches!(
        inst.do_step(t_end + 1.0, 1.0, true),
        Err(Fmi2Error::Error)
    ));
    assert!(!inst.terminated().unwrap());
    Common::terminate(&mut inst).unwrap();
    Common::reset(&mut inst).unwrap();
}

/// An FMU state serialized through one importer resumes bit-identically in the other.
#[test]
fn fmu_states_cross_between_the_importers() {
    let forces = udds_forces();
    let half = forces.len() / 2;
    let fmu = Fmu::open(common::fmu()).unwrap();
    let ours = run_ours(&fmu, &forces);
    let tail = &ours[half * SUBSTEPS * n_outputs()..];
    let import: Fmi2Import = fmi::import::from_path(common::fmu()).unwrap();

    // rust-fmi runs the first half and serializes; our loader resumes.
    let (mut a, outs, inputs) = rust_fmi_instance(&import, "first-half");
    let _ = run_rust_fmi(&mut a, &outs, inputs, &forces[..half], 0);
    let s = a.get_fmu_state().unwrap();
    let bytes = a.serialize_fmu_state(&s).unwrap();
    let mut b = fmu.instantiate("second-half", false).unwrap();
    let restored = b.deserialize_fmu_state(&bytes).unwrap();
    b.set_fmu_state(&restored).unwrap();
    let (out_vrs, in_vrs) = our_vrs(fmu.model_description());
    let t = b
        .get_real_status(fmi2_sys::fmi2StatusKind::fmi2LastSuccessfulTime)
        .unwrap();
    let resumed = common::step_forces(&mut b, in_vrs, &out_vrs, &forces[half..], t);
    assert!(resumed == tail, "our loader resuming rust-fmi's state");

    // Our loader serializes at half time; rust-fmi resumes in a fresh instance.
    let mut c = our_instance(&fmu, "ours-half");
    let mut t = 0.0;
    for &(traction, brake) in &forces[..half] {
        c.set_real(&in_vrs, &[traction, brake]).unwrap();
        for _ in 0..SUBSTEPS {
            c.do_step(t, H, true).unwrap();
            t += H;
        }
    }
    let ours_state = c.get_fmu_state().unwrap();
    let ours_bytes = c.serialize_fmu_state(&ours_state).unwrap();
    assert_eq!(
        ours_bytes, bytes,
        "both importers drove the FMU to the same state"
    );
    let mut d = import.instantiate_cs("resume", false, false).unwrap();
    let ds = d.deserialize_fmu_state(&ours_bytes).unwrap();
    fmi::traits::FmiStatus::ok(d.set_fmu_state(&ds)).expect("rust-fmi sets the state");
    let theirs = run_rust_fmi(&mut d, &outs, inputs, &forces, half);
    assert!(theirs == tail, "rust-fmi resuming our loader's state");
}

/// rust-fmi passes the GUID of the XML it read: with another GUID the FMU refuses.
#[test]
fn rust_fmi_sees_a_wrong_guid_refused() {
    let mut zip = zip::ZipArchive::new(std::fs::File::open(common::fmu()).unwrap()).unwrap();
    let mut out = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let opts = zip::write::SimpleFileOptions::default();
    for i in 0..zip.len() {
        let mut entry = zip.by_index(i).unwrap();
        let name = entry.name().unwrap().into_owned();
        if entry.is_dir() {
            out.add_directory(name, opts).unwrap();
            continue;
        }
        let mut data = Vec::new();
        entry.read_to_end(&mut data).unwrap();
        if name == "modelDescription.xml" {
            let xml = String::from_utf8(data).unwrap();
            let guid = schema::Fmi2ModelDescription::from_str(&xml).unwrap().guid;
            data = xml
                .replace(&guid, "{11111111-2222-3333-4444-555555555555}")
                .into_bytes();
        }
        out.start_file(name, opts).unwrap();
        out.write_all(&data).unwrap();
    }
    let bytes = out.finish().unwrap().into_inner();
    let import: Fmi2Import = fmi::import::new(std::io::Cursor::new(bytes)).unwrap();
    assert!(matches!(
        import.instantiate_cs("wrong", false, false),
        Err(fmi::Error::Instantiation)
    ));
}

fn causality(c: loader::Causality) -> schema::Causality {
    match c {
        loader::Causality::Parameter => schema::Causality::Parameter,
        loader::Causality::CalculatedParameter => schema::Causality::CalculatedParameter,
        loader::Causality::Input => schema::Causality::Input,
        loader::Causality::Output => schema::Causality::Output,
        loader::Causality::Local => schema::Causality::Local,
        loader::Causality::Independent => schema::Causality::Independent,
    }
}

fn variability(v: loader::Variability) -> schema::Variability {
    match v {
        loader::Variability::Constant => schema::Variability::Constant,
        loader::Variability::Fixed => schema::Variability::Fixed,
        loader::Variability::Tunable => schema::Variability::Tunable,
        loader::Variability::Discrete => schema::Variability::Discrete,
        loader::Variability::Continuous => schema::Variability::Continuous,
    }
}

fn initial(i: loader::Initial) -> schema::Initial {
    match i {
        loader::Initial::Exact => schema::Initial::Exact,
        loader::Initial::Approx => schema::Initial::Approx,
        loader::Initial::Calculated => schema::Initial::Calculated,
    }
}

/// fmi-schema parses the model description (the source file and the packaged copy alike) and
/// reports the same variables, capabilities, categories, experiment and structure as our
/// loader's parser, and what the README documents.
#[test]
fn fmi_schema_parses_our_model_description() {
    let source = vehicle_body::MODEL_DESCRIPTION_XML;
    let theirs = schema::Fmi2ModelDescription::from_str(source).expect("fmi-schema parses it");
    let import: Fmi2Import = fmi::import::from_path(common::fmu()).unwrap();
    let packaged = import.model_description();
    let ours = loader::ModelDescription::from_xml(source).unwrap();

    assert_eq!(theirs.fmi_version, "2.0");
    assert_eq!(theirs.model_name, "VehicleBody");
    assert_eq!(theirs.guid, ours.guid);
    assert_eq!(packaged.guid, ours.guid);
    assert_eq!(theirs.variable_naming_convention.as_deref(), Some("flat"));
    // Model Exchange beside Co-Simulation, one binary: one event indicator.
    assert_eq!(theirs.number_of_event_indicators, Some(1));
    let me = theirs.model_exchange.as_ref().expect("<ModelExchange>");
    assert_eq!(me.model_identifier, "VehicleBody");
    assert_eq!(
        ours.model_exchange
            .as_ref()
            .map(|m| m.model_identifier.as_str()),
        Some("VehicleBody")
    );

    let cs = theirs.co_simulation.as_ref().expect("<CoSimulation>");
    let o = ours.co_simulation.as_ref().unwrap();
    assert_eq!(cs.model_identifier, "VehicleBody");
    assert_eq!(cs.model_identifier, o.model_identifier);
    let flags = [
        (
            "needsExecutionTool",
            cs.needs_execution_tool,
            o.needs_execution_tool,
            false,
        ),
        (
            "canHandleVariableCommunicationStepSize",
            cs.can_handle_variable_communication_step_size,
            o.can_handle_variable_communication_step_size,
            true,
        ),
        (
            "canInterpolateInputs",
            cs.can_interpolate_inputs,
            o.can_interpolate_inputs,
            false,
        ),
        (
            "canRunAsynchronuously",
            cs.can_run_asynchronuously,
            o.can_run_asynchronuously,
            false,
        ),
        (
            "canBeInstantiatedOnlyOncePerProcess",
            cs.can_be_instantiated_only_once_per_process,
            o.can_be_instantiated_only_once_per_process,
            false,
        ),
        (
            "canNotUseMemoryManagementFunctions",
            cs.can_not_use_memory_management_functions,
            o.can_not_use_memory_management_functions,
            true,
        ),
        (
            "canGetAndSetFMUstate",
            cs.can_get_and_set_fmu_state,
            o.can_get_and_set_fmu_state,
            true,
        ),
        (
            "canSerializeFMUstate",
            cs.can_serialize_fmu_state,
            o.can_serialize_fmu_state,
            true,
        ),
        (
            "providesDirectionalDerivative",
            cs.provides_directional_derivative,
            o.provides_directional_derivative,
            true,
        ),
    ];
    for (name, theirs_flag, ours_flag, documented) in flags {
        assert_eq!(theirs_flag, Some(documented), "{name} (fmi-schema)");
        assert_eq!(ours_flag, documented, "{name} (our loader)");
    }
    assert_eq!(cs.max_output_derivative_order, Some(0));

    let cats = names(&theirs.log_categories.as_ref().unwrap().categories, |c| {
        c.name.as_str()
    });
    assert_eq!(
        cats,
        [
            "logEvents",
            "logStatusWarning",
            "logStatusError",
            "logStatusFatal",
            "logCalls"
        ]
    );
    assert_eq!(cats, names(&ours.log_categories, |c| c.name.as_str()));
    let de = theirs.default_experiment.as_ref().unwrap();
    assert_eq!(
        (de.start_time, de.stop_time, de.step_size),
        (Some(0.0), Some(60.0), Some(0.01))
    );
    assert_eq!(
        names(&theirs.unit_definitions.as_ref().unwrap().units, |u| {
            u.name.as_str()
        }),
        names(&ours.unit_definitions, |u| u.name.as_str())
    );

    // Variables: same names, value references, causality, variability, initial, type, start.
    let vars = &theirs.model_variables.variables;
    assert_eq!(vars.len(), vehicle_body::MODEL_INFO.variables.len());
    assert_eq!(vars.len(), ours.model_variables.len());
    for (t, o) in vars.iter().zip(&ours.model_variables) {
        assert_eq!(t.name, o.name);
        assert_eq!(t.value_reference, o.value_reference, "{}", o.name);
        assert_eq!(t.causality, causality(o.causality), "{}", o.name);
        assert_eq!(
            t.variability.unwrap_or_default(),
            variability(o.variability),
            "{}",
            o.name
        );
        assert_eq!(t.initial, o.initial.map(initial), "{}", o.name);
        match (&t.elem, &o.kind) {
            (schema::ScalarVariableElement::Real(r), VariableKind::Real(a)) => {
                assert_eq!(
                    r.start.map(f64::to_bits),
                    a.start.map(f64::to_bits),
                    "{}",
                    o.name
                )
            }
            (schema::ScalarVariableElement::Boolean(b), VariableKind::Boolean(a)) => {
                assert_eq!(b.start, a.start, "{}", o.name)
            }
            (t, o) => panic!("type mismatch: {t:?} vs {o:?}"),
        }
    }
    let counts =
        fmi::schema::variable_counts::VariableCounts::model_counts(&theirs.model_variables);
    // The same counts from our own parser of the same XML.
    let count = |f: &dyn Fn(&loader::ScalarVariable) -> bool| {
        ours.model_variables.iter().filter(|v| f(v)).count()
    };
    let by_causality = |c: loader::Causality| count(&|v| v.causality == c);
    assert_eq!(
        (counts.num_inputs, counts.num_parameters, counts.num_outputs),
        (
            by_causality(loader::Causality::Input),
            by_causality(loader::Causality::Parameter),
            by_causality(loader::Causality::Output)
        )
    );
    assert_eq!(
        (counts.num_real_vars, counts.num_bool_vars),
        (
            count(&|v| matches!(v.kind, VariableKind::Real(_))),
            count(&|v| matches!(v.kind, VariableKind::Boolean(_)))
        )
    );
    assert_eq!(
        (
            counts.num_integer_vars,
            counts.num_string_vars,
            counts.num_enum_vars
        ),
        (0, 0, 0)
    );

    // Model structure: same outputs and initial unknowns with the same dependencies.
    let deps = |u: &fmi2_schema::Unknown| -> (u32, Vec<u32>) {
        (
            u.index as u32,
            u.dependencies
                .clone()
                .unwrap_or_default()
                .into_iter()
                .map(|d| d as u32)
                .collect(),
        )
    };
    let theirs_deps = |l: &[schema::Fmi2VariableDependency]| -> Vec<(u32, Vec<u32>)> {
        l.iter()
            .map(|u| (u.index, u.dependencies.clone()))
            .collect()
    };
    let ours_deps = |l: &[fmi2_schema::Unknown]| l.iter().map(deps).collect::<Vec<_>>();
    let ms = &theirs.model_structure;
    assert_eq!(
        theirs_deps(&ms.outputs.unknowns),
        ours_deps(&ours.model_structure.outputs)
    );
    assert_eq!(
        ms.outputs.unknowns.len(),
        by_causality(loader::Causality::Output)
    );
    // The derivatives of the continuous states (x, v and the six energies), as our parser
    // reads them: each the variable whose `derivative` names a state.
    assert_eq!(
        ms.derivatives
            .unknowns
            .iter()
            .map(|u| u.index as usize)
            .collect::<Vec<_>>(),
        ours.model_structure
            .derivatives
            .iter()
            .map(|u| u.index)
            .collect::<Vec<_>>()
    );
    assert_eq!(ms.derivatives.unknowns.len(), 8);
    assert_eq!(
        theirs_deps(&ms.derivatives.unknowns),
        ours_deps(&ours.model_structure.derivatives)
    );
    assert_eq!(
        theirs_deps(&ms.initial_unknowns.unknowns),
        ours_deps(&ours.model_structure.initial_unknowns)
    );
    // Every output is listed under <Outputs>, by its 1-based index.
    for (i, v) in vars.iter().enumerate() {
        let listed = ms
            .outputs
            .unknowns
            .iter()
            .any(|u| u.index as usize == i + 1);
        assert_eq!(
            listed,
            v.causality == schema::Causality::Output,
            "{}",
            v.name
        );
    }
}
