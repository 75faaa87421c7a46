//! The loader against a third-party-style FMU written in C (`tests/fixtures/bouncing_counter`),
//! compiled here with the system C compiler and zipped into a `.fmu`.
//!
//! The expected values come from the C model's documented behaviour: with g = 2, h0 = 1,
//! e = 0.5 and steps of 0.25 the ball's flight and bounces are exact binary fractions
//! (h(t) = 1 - t^2 until the bounce at t = 1, then v = 1 up, apex 0.25 at t = 1.5, ...).
#![cfg(all(target_os = "linux", target_arch = "x86_64"))]

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use fmi2_loader::run::{RunError, RunOptions, run_fmu};
use fmi2_loader::{
    Assignment, CallbackEnvironment, Causality, Error, Fmu, Initial, LoadError,
    ModelDescriptionError, SetError, StepOutcome, Value, Variability, VariableType,
};
use fmi2_schema::{DependencyKind, SimpleTypeKind};
use fmi2_sys::{fmi2Status, fmi2StatusKind, fmi2Type};
use timeseries_csv::{ParseError, Problem, TableError};

const FIXTURE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/fixtures/bouncing_counter"
);
const GUID: &str = "{5d1c0b7e-2f43-4a9e-9b61-bc0a11e7c3d2}";

/// Compiles the fixture (once per variant and test process) into the target's temp dir.
fn build_library(variant: &'static str, defines: &[&str]) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("loader_fixture")
        .join(variant);
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("BouncingCounter.so");
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".to_owned());
    let output = Command::new(&cc)
        .args([
            "-shared",
            "-fPIC",
            "-O1",
            "-Wall",
            "-Wextra",
            "-fvisibility=hidden",
        ])
        .args(defines)
        .arg("-o")
        .arg(&out)
        .arg(Path::new(FIXTURE).join("bouncing_counter.c"))
        .arg("-lm")
        .output()
        .unwrap_or_else(|e| panic!("cannot run the C compiler `{cc}`: {e}"));
    assert!(
        output.status.success(),
        "compiling the fixture failed:\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    out
}

fn library() -> &'static Path {
    static LIB: OnceLock<PathBuf> = OnceLock::new();
    LIB.get_or_init(|| build_library("full", &[]))
}

/// The library with only the functions every Co-Simulation FMU needs (19 of the 34).
fn library_required_only() -> &'static Path {
    static LIB: OnceLock<PathBuf> = OnceLock::new();
    LIB.get_or_init(|| build_library("required_only", &["-DREQUIRED_ONLY"]))
}

/// As [`library_required_only`], and without `fmi2Reset`, which every FMU must export.
fn library_without_reset() -> &'static Path {
    static LIB: OnceLock<PathBuf> = OnceLock::new();
    LIB.get_or_init(|| build_library("no_reset", &["-DREQUIRED_ONLY", "-DOMIT_RESET"]))
}

/// The fixture's model description with the capability flags of an FMU that has no FMU state
/// functions (FMI Library's BouncingBall2 declares the same).
fn model_description_without_state() -> String {
    model_description_xml()
        .replace(
            "canGetAndSetFMUstate=\"true\"",
            "canGetAndSetFMUstate=\"false\"",
        )
        .replace(
            "canSerializeFMUstate=\"true\"",
            "canSerializeFMUstate=\"false\"",
        )
}

/// The symbols a shared library exports, by `nm -D` (binutils, next to the C compiler).
fn exported_fmi2_functions(lib: &Path) -> Vec<String> {
    let out = Command::new("nm")
        .args(["-D", "--defined-only"])
        .arg(lib)
        .output()
        .expect("run nm");
    assert!(out.status.success());
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter_map(|l| l.split_whitespace().last())
        .filter(|s| s.starts_with("fmi2"))
        .map(str::to_owned)
        .collect()
}

/// The ball's height and speed: `h` and `v`, value references 1 and 2.
fn h_and_v(inst: &mut fmi2_loader::Instance) -> Vec<f64> {
    inst.get_real(&[1, 2]).unwrap()
}

fn model_description_xml() -> String {
    std::fs::read_to_string(Path::new(FIXTURE).join("modelDescription.xml")).unwrap()
}

/// The entries of a correct FMU.
fn entries(lib: &Path) -> Vec<(String, Vec<u8>)> {
    vec![
        (
            "modelDescription.xml".into(),
            model_description_xml().into_bytes(),
        ),
        (
            "binaries/linux64/BouncingCounter.so".into(),
            std::fs::read(lib).unwrap(),
        ),
        ("resources/label.txt".into(), b"ball\n".to_vec()),
        (
            "sources/bouncing_counter.c".into(),
            std::fs::read(Path::new(FIXTURE).join("bouncing_counter.c")).unwrap(),
        ),
    ]
}

fn zip_fmu(dir: &Path, name: &str, entries: &[(String, Vec<u8>)]) -> PathBuf {
    let path = dir.join(name);
    let mut zip = zip::ZipWriter::new(std::fs::File::create(&path).unwrap());
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    for (name, bytes) in entries {
        zip.start_file(name.as_str(), options).unwrap();
        zip.write_all(bytes).unwrap();
    }
    zip.finish().unwrap();
    path
}

/// A temp dir holding a correct `BouncingCounter.fmu`.
fn fixture_fmu() -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let fmu = zip_fmu(dir.path(), "BouncingCounter.fmu", &entries(library()));
    (dir, fmu)
}

fn open() -> (tempfile::TempDir, Fmu) {
    let (dir, path) = fixture_fmu();
    (dir, Fmu::open(path).unwrap())
}

/// An instance with g = 2, e = 0.5, initialized at t = 0.
fn initialized(fmu: &Fmu, logging_on: bool) -> fmi2_loader::Instance {
    let mut inst = fmu.instantiate("ball1", logging_on).unwrap();
    inst.set_real_by_name("g", 2.0).unwrap();
    inst.set_real_by_name("e", 0.5).unwrap();
    inst.setup_experiment(None, 0.0, Some(10.0)).unwrap();
    inst.enter_initialization_mode().unwrap();
    inst.exit_initialization_mode().unwrap();
    inst
}

#[test]
fn model_description_is_parsed_completely() {
    let (_dir, fmu) = open();
    let md = fmu.model_description();
    assert_eq!(md.fmi_version, "2.0");
    assert_eq!(md.model_name, "BouncingCounter");
    assert_eq!(md.guid, GUID);
    assert_eq!(md.version.as_deref(), Some("1.2.3"));
    assert_eq!(md.number_of_event_indicators, Some(0));
    let cs = md.co_simulation.as_ref().unwrap();
    assert_eq!(cs.model_identifier, "BouncingCounter");
    assert!(cs.can_handle_variable_communication_step_size);
    assert!(cs.can_get_and_set_fmu_state && cs.can_serialize_fmu_state);
    assert!(!cs.can_interpolate_inputs && !cs.can_run_asynchronuously);
    assert!(!cs.provides_directional_derivative && !cs.can_be_instantiated_only_once_per_process);
    assert_eq!(cs.max_output_derivative_order, 0);
    assert_eq!(cs.source_files, ["bouncing_counter.c"]);
    assert!(md.model_exchange.is_none());

    assert_eq!(md.unit_definitions.len(), 4);
    let m = &md.unit_definitions[0];
    assert_eq!(m.name, "m");
    assert_eq!(m.base_unit.as_ref().unwrap().m, 1);
    assert_eq!(m.base_unit.as_ref().unwrap().factor, 1.0);
    assert_eq!(m.display_units[0].name, "cm");
    assert_eq!(m.display_units[0].factor, 100.0);
    let ms2 = md
        .unit_definitions
        .iter()
        .find(|u| u.name == "m/s2")
        .unwrap();
    assert_eq!(
        (
            ms2.base_unit.as_ref().unwrap().m,
            ms2.base_unit.as_ref().unwrap().s
        ),
        (1, -2)
    );

    let height = md.type_definition("Height").unwrap();
    assert!(
        matches!(&height.kind, SimpleTypeKind::Real { unit: Some(u), min: Some(0.0), .. } if u == "m")
    );
    assert_eq!(
        md.log_categories
            .iter()
            .map(|c| c.name.as_str())
            .collect::<Vec<_>>(),
        ["logEvents", "logStatusError"]
    );
    let de = md.default_experiment.unwrap();
    assert_eq!(
        (de.start_time, de.stop_time, de.step_size, de.tolerance),
        (Some(0.0), Some(2.0), Some(0.25), None)
    );

    assert_eq!(md.model_variables.len(), 17);
    let g = md.variable("g").unwrap();
    assert_eq!(g.value_reference, 3);
    assert_eq!(g.variable_type(), VariableType::Real);
    assert_eq!(
        (g.causality, g.variability, g.initial),
        (
            Causality::Parameter,
            Variability::Fixed,
            Some(Initial::Exact)
        )
    );
    assert_eq!(g.start(), Some(Value::Real(9.81)));
    assert_eq!(g.min(), Some(Value::Real(1e-6)));
    assert_eq!(g.unit(), Some("m/s2"));
    assert_eq!(g.description.as_deref(), Some("gravity"));
    let e = md.variable("e").unwrap();
    assert_eq!(
        (e.min(), e.max()),
        (Some(Value::Real(0.0)), Some(Value::Real(1.0)))
    );
    let h = md.variable("h").unwrap();
    assert_eq!(h.declared_type(), Some("Height"));
    assert_eq!(h.unit(), None);
    assert_eq!(
        md.unit_of(h),
        Some("m"),
        "unit inherited from the declared type"
    );
    assert_eq!(h.effective_initial(), Some(Initial::Calculated));
    let u = md.variable("u").unwrap();
    assert_eq!(
        (u.causality, u.effective_initial()),
        (Causality::Input, None)
    );
    assert_eq!(md.variable("inc").unwrap().start(), Some(Value::Integer(1)));
    assert_eq!(
        md.variable("frozen").unwrap().start(),
        Some(Value::Boolean(false))
    );
    assert_eq!(
        md.variable("label").unwrap().start(),
        Some(Value::String("ball".into()))
    );
    assert_eq!(
        md.variable("falling").unwrap().description.as_deref(),
        Some("v < 0")
    );
    assert_eq!(
        md.variable("time").unwrap().causality,
        Causality::Independent
    );

    let outputs = &md.model_structure.outputs;
    assert_eq!(outputs.len(), 8);
    assert_eq!(md.unknown_variable(&outputs[0]).name, "h");
    assert_eq!(outputs[0].dependencies, Some(vec![]));
    assert_eq!(md.unknown_variable(&outputs[3]).name, "doubled");
    assert_eq!(outputs[3].dependencies, Some(vec![7]));
    assert_eq!(
        outputs[3].dependencies_kind,
        Some(vec![DependencyKind::Dependent])
    );
    assert_eq!(
        outputs[7].dependencies, None,
        "absent: depends on everything"
    );
    assert!(md.model_structure.derivatives.is_empty());
    assert_eq!(
        md.model_structure.initial_unknowns[0].dependencies,
        Some(vec![6])
    );
    let output_names: Vec<_> = md
        .variables_with_causality(Causality::Output)
        .map(|v| v.name.as_str())
        .collect();
    assert_eq!(
        output_names,
        [
            "h", "v", "integral", "doubled", "bounces", "total", "falling", "status"
        ]
    );

    assert_eq!(fmu.get_version(), "2.0");
    assert_eq!(fmu.get_types_platform(), "default");
    assert!(
        fmu.binary_path()
            .ends_with("binaries/linux64/BouncingCounter.so")
    );
}

#[test]
fn simulates_the_exact_bouncing_ball() {
    let (_dir, fmu) = open();
    let mut inst = initialized(&fmu, false);
    assert_eq!(inst.get_real_by_name("h").unwrap(), 1.0);
    assert!(!inst.get_boolean_by_name("falling").unwrap());
    assert_eq!(
        inst.get_string_by_name("status").unwrap(),
        "ball: 0 bounces"
    );
    inst.set_real_by_name("u", 3.0).unwrap();
    inst.set_integer_by_name("inc", 2).unwrap();

    // (t, h, v) at the end of each step of 0.25.
    let expected = [
        (0.25, 0.9375, -0.5),
        (0.5, 0.75, -1.0),
        (0.75, 0.4375, -1.5),
        (1.0, 0.0, 1.0), // bounce: -2 * -0.5
        (1.25, 0.1875, 0.5),
        (1.5, 0.25, 0.0),
        (1.75, 0.1875, -0.5),
        (2.0, 0.0, 0.5), // second bounce
    ];
    let mut t = 0.0;
    for (k, &(te, he, ve)) in expected.iter().enumerate() {
        assert_eq!(inst.do_step(t, 0.25, true).unwrap(), StepOutcome::Completed);
        t += 0.25;
        assert_eq!(t, te);
        let hv = h_and_v(&mut inst);
        assert_eq!((hv[0], hv[1]), (he, ve), "at t = {t}");
        assert_eq!(inst.get_real_by_name("time").unwrap(), t);
        assert_eq!(inst.get_real_by_name("integral").unwrap(), 3.0 * t);
        assert_eq!(
            inst.get_integer_by_name("total").unwrap(),
            2 * (k as i32 + 1)
        );
        assert_eq!(inst.get_boolean_by_name("falling").unwrap(), ve < 0.0);
    }
    assert_eq!(inst.get_integer(&[10, 11, 12]).unwrap(), [2, 2, 16]);
    assert_eq!(
        inst.get_string(&[30, 31]).unwrap(),
        ["ball", "ball: 2 bounces"]
    );
    assert_eq!(inst.get_real_by_name("doubled").unwrap(), 6.0);
    assert_eq!(inst.get_value("bounces").unwrap(), Value::Integer(2));
    inst.set_value("frozen", &Value::Boolean(true)).unwrap();
    assert_eq!(inst.get_boolean(&[21]).unwrap(), [true]);
    assert_eq!(
        inst.do_step(2.0, 0.5, true).unwrap(),
        StepOutcome::Completed
    );
    assert_eq!(h_and_v(&mut inst), [0.0, 0.5], "frozen ball does not move");
    inst.terminate().unwrap();
    assert!(
        inst.log().is_empty(),
        "logging off, no errors: {:?}",
        inst.log()
    );
}

#[test]
fn logger_unescapes_percent_and_collects_events() {
    let (_dir, fmu) = open();
    let mut inst = fmu.instantiate("logged", true).unwrap();
    inst.set_debug_logging(true, &["logEvents"]).unwrap();
    inst.set_real(&[3, 4], &[2.0, 0.5]).unwrap();
    inst.enter_initialization_mode().unwrap();
    inst.exit_initialization_mode().unwrap();
    let log = inst.take_log();
    assert_eq!(log.len(), 1, "{log:?}");
    assert_eq!(
        log[0].message,
        "initialized: restitution keeps 50% of the speed"
    );
    assert_eq!(log[0].category, "logEvents");
    assert_eq!(log[0].instance_name, "logged");
    assert_eq!(log[0].status, fmi2Status::fmi2OK);
    for k in 0..4 {
        inst.do_step(f64::from(k) * 0.25, 0.25, true).unwrap();
    }
    let log = inst.log();
    assert_eq!(log.len(), 1);
    assert_eq!(log[0].message, "bounce 1 at t = 1");
    assert!(inst.take_log().len() == 1 && inst.log().is_empty());
    inst.set_debug_logging(false, &[]).unwrap();
    inst.do_step(1.0, 1.0, true).unwrap();
    assert!(inst.log().is_empty(), "logging switched off");
    // An unknown category is refused by the FMU, with its reason.
    let err = inst.set_debug_logging(true, &["logNothing"]).unwrap_err();
    assert!(
        err.log()
            .iter()
            .any(|m| m.message.contains("unknown category logNothing")),
        "{err}"
    );
}

#[test]
fn fmi_errors_carry_the_fmus_log() {
    let (_dir, fmu) = open();
    let mut inst = fmu.instantiate("errors", false).unwrap();
    let Error::Fmi(e) = inst.do_step(0.0, 0.1, true).unwrap_err() else {
        panic!()
    };
    assert_eq!(e.function, "fmi2DoStep");
    assert_eq!(e.status, fmi2Status::fmi2Error);
    assert_eq!(e.log.len(), 1);
    assert_eq!(
        e.log[0].message,
        "fmi2DoStep: not allowed in state Instantiated"
    );
    assert_eq!(e.log[0].status, fmi2Status::fmi2Error);
    assert_eq!(e.log[0].category, "logStatusError");
    let text = e.to_string();
    assert!(text.starts_with("fmi2DoStep returned fmi2Error"), "{text}");
    assert!(text.contains("not allowed in state Instantiated"), "{text}");

    // The FMU escapes '%' in its error text; only this call's messages are attached.
    let err = inst.set_real_by_name("e", 2.0).unwrap_err();
    assert_eq!(err.log().len(), 1);
    assert_eq!(
        err.log()[0].message,
        "fmi2SetReal: e = 2 is not in [0, 1] (0% to 100%)"
    );
    let err = inst.get_real(&[99]).unwrap_err();
    assert!(matches!(&err, Error::Fmi(e) if e.function == "fmi2GetReal"));
    inst.enter_initialization_mode().unwrap();
    let err = inst.get_real(&[99]).unwrap_err();
    assert_eq!(
        err.log()[0].message,
        "fmi2GetReal: unknown value reference 99"
    );
    let err = inst.set_string(&[31], &["x"]).unwrap_err();
    assert!(err.to_string().contains("unknown or not settable"), "{err}");
    assert_eq!(inst.log().len(), 5, "the instance keeps the whole log");
}

#[test]
fn name_lookup_checks_the_type() {
    let (_dir, fmu) = open();
    let mut inst = initialized(&fmu, false);
    match inst.get_string_by_name("h").unwrap_err() {
        Error::TypeMismatch {
            name,
            expected,
            actual,
        } => {
            assert_eq!(
                (name.as_str(), expected, actual),
                ("h", VariableType::String, VariableType::Real)
            );
        }
        e => panic!("{e}"),
    }
    let e = inst.set_boolean_by_name("bounces", true).unwrap_err();
    assert_eq!(
        e.to_string(),
        "variable \"bounces\" is of type Integer, not Boolean"
    );
    assert!(matches!(inst.get_real_by_name("nope"), Err(Error::UnknownVariable(n)) if n == "nope"));
    assert!(matches!(
        inst.set_value("label", &Value::Real(1.0)),
        Err(Error::TypeMismatch { .. })
    ));
    assert!(matches!(
        inst.set_real(&[1, 2], &[1.0]),
        Err(Error::LengthMismatch {
            references: 2,
            values: 1,
            ..
        })
    ));
    assert!(matches!(
        inst.set_string(&[30], &["a\0b"]),
        Err(Error::Nul(_))
    ));
    assert_eq!(
        inst.value_reference("status", VariableType::String)
            .unwrap(),
        31
    );
}

#[test]
fn fmu_state_get_set_serialize() {
    let (_dir, fmu) = open();
    let mut inst = initialized(&fmu, false);
    inst.set_string_by_name("label", "late").unwrap_err(); // fixed parameter after init
    for k in 0..3 {
        inst.do_step(f64::from(k) * 0.25, 0.25, true).unwrap();
    }
    let state = inst.get_fmu_state().unwrap();
    let bytes = inst.serialize_fmu_state(&state).unwrap();
    assert_eq!(&bytes[..8], b"BNCE0001");
    for k in 3..6 {
        inst.do_step(f64::from(k) * 0.25, 0.25, false).unwrap();
    }
    assert_eq!(inst.get_real(&[0, 1]).unwrap(), [1.5, 0.25]);
    inst.set_fmu_state(&state).unwrap();
    assert_eq!(inst.get_real(&[0, 1, 2]).unwrap(), [0.75, 0.4375, -1.5]);
    inst.do_step(0.75, 0.25, false).unwrap();
    assert_eq!(inst.get_integer_by_name("bounces").unwrap(), 1);

    let mut restored = inst.deserialize_fmu_state(&bytes).unwrap();
    inst.set_fmu_state(&restored).unwrap();
    assert_eq!(inst.get_real_by_name("time").unwrap(), 0.75);
    assert_eq!(inst.get_integer_by_name("bounces").unwrap(), 0);
    inst.do_step(0.75, 0.5, false).unwrap();
    inst.update_fmu_state(&mut restored).unwrap();
    inst.do_step(1.25, 0.25, false).unwrap();
    inst.set_fmu_state(&restored).unwrap();
    assert_eq!(inst.get_real(&[0, 1, 2]).unwrap(), [1.25, 0.1875, 0.5]);

    let err = inst.deserialize_fmu_state(b"garbage").unwrap_err();
    assert!(
        err.to_string()
            .contains("not a serialized BouncingCounter state"),
        "{err}"
    );

    // A state of another instance is refused by the loader, not passed to the FMU.
    let mut other = initialized(&fmu, false);
    assert!(matches!(
        other.set_fmu_state(&state),
        Err(Error::ForeignState)
    ));
    drop(other);

    // States may outlive their instance; the instance is freed after the last state.
    drop(inst);
    drop(restored);
    drop(state);
}

#[test]
fn reset_returns_to_start_values() {
    let (_dir, fmu) = open();
    let mut inst = initialized(&fmu, false);
    inst.do_step(0.0, 1.0, true).unwrap();
    assert_eq!(inst.get_integer_by_name("bounces").unwrap(), 1);
    inst.terminate().unwrap();
    inst.reset().unwrap();
    assert!(inst.get_real(&[1]).is_err(), "Instantiated: no get");
    inst.setup_experiment(Some(1e-6), 0.0, None).unwrap();
    inst.enter_initialization_mode().unwrap();
    inst.exit_initialization_mode().unwrap();
    assert_eq!(
        inst.get_real(&[3, 4]).unwrap(),
        [9.81, 0.7],
        "start values again"
    );
    assert_eq!(inst.get_integer_by_name("bounces").unwrap(), 0);
}

#[test]
fn discard_and_status_functions() {
    let (_dir, fmu) = open();
    let mut inst = fmu.instantiate("status", false).unwrap();
    inst.set_real_by_name("g", 2.0).unwrap();
    inst.set_real_by_name("e", 0.5).unwrap();
    inst.set_integer_by_name("max_bounces", 1).unwrap();
    inst.enter_initialization_mode().unwrap();
    inst.exit_initialization_mode().unwrap();
    assert!(
        !inst
            .get_boolean_status(fmi2StatusKind::fmi2Terminated)
            .unwrap()
    );
    assert_eq!(
        inst.do_step(0.0, 0.75, true).unwrap(),
        StepOutcome::Completed
    );
    // The contact at t = 1 lies inside the step [0.75, 1.5]: discard there.
    assert_eq!(
        inst.do_step(0.75, 0.75, true).unwrap(),
        StepOutcome::Discarded
    );
    assert_eq!(
        inst.get_real_status(fmi2StatusKind::fmi2LastSuccessfulTime)
            .unwrap(),
        1.0
    );
    assert!(
        inst.get_boolean_status(fmi2StatusKind::fmi2Terminated)
            .unwrap()
    );
    assert_eq!(inst.get_real(&[0, 1]).unwrap(), [1.0, 0.0]);
    assert_eq!(
        inst.do_step(1.0, 0.5, true).unwrap(),
        StepOutcome::Discarded
    );

    let Error::Fmi(e) = inst
        .get_status(fmi2StatusKind::fmi2DoStepStatus)
        .unwrap_err()
    else {
        panic!()
    };
    assert_eq!(
        (e.function, e.status),
        ("fmi2GetStatus", fmi2Status::fmi2Discard)
    );
    assert!(
        inst.get_integer_status(fmi2StatusKind::fmi2DoStepStatus)
            .is_err()
    );
    assert_eq!(
        inst.get_string_status(fmi2StatusKind::fmi2PendingStatus)
            .unwrap(),
        "no step pending"
    );
    let e = inst.cancel_step().unwrap_err();
    assert!(
        e.to_string().contains("canRunAsynchronuously is false"),
        "{e}"
    );
    assert!(inst.get_directional_derivative(&[1], &[6], &[1.0]).is_err());
    assert!(inst.set_real_input_derivatives(&[6], &[1], &[0.0]).is_err());
    assert!(inst.get_real_output_derivatives(&[1], &[1]).is_err());
    inst.terminate().unwrap();
}

#[test]
fn raw_access_for_conformance_tests() {
    let (_dir, fmu) = open();
    let f = fmu.functions();
    let guid = std::ffi::CString::new(GUID).unwrap();
    let uri = std::ffi::CString::new(fmu.resource_uri()).unwrap();
    // SAFETY (all raw calls below): the fixture checks its arguments; the pointers we pass are
    // NULL or valid for the call.
    unsafe {
        assert_eq!(
            (f.fmi2DoStep)(std::ptr::null_mut(), 0.0, 0.1, 1),
            fmi2Status::fmi2Error
        );
        assert_eq!(
            (f.fmi2Terminate)(std::ptr::null_mut()),
            fmi2Status::fmi2Error
        );
        // No callbacks: the FMU cannot even log, and must refuse.
        let c = (f.fmi2Instantiate)(
            c"x".as_ptr(),
            fmi2Type::fmi2CoSimulation,
            guid.as_ptr(),
            uri.as_ptr(),
            std::ptr::null(),
            0,
            0,
        );
        assert!(c.is_null());
    }
    // A wrong GUID through the loader's own callbacks: NULL, and the reason in the log.
    let env = CallbackEnvironment::new();
    // SAFETY: `env` outlives the call and the (failed) instance.
    let c = unsafe {
        (f.fmi2Instantiate)(
            c"raw".as_ptr(),
            fmi2Type::fmi2CoSimulation,
            c"{wrong}".as_ptr(),
            uri.as_ptr(),
            env.callbacks(),
            0,
            1,
        )
    };
    assert!(c.is_null());
    let log = env.messages();
    assert_eq!(
        log[0].message,
        format!("fmi2Instantiate: wrong GUID {{wrong}}, expected {GUID}")
    );
    assert_eq!(log[0].instance_name, "raw");
    // SAFETY: as above.
    let c = unsafe {
        (f.fmi2Instantiate)(
            c"me".as_ptr(),
            fmi2Type::fmi2ModelExchange,
            guid.as_ptr(),
            uri.as_ptr(),
            env.callbacks(),
            0,
            1,
        )
    };
    assert!(c.is_null());
    assert!(env.messages()[1].message.contains("only Co-Simulation"));
    // A raw, correct instance, freed by hand.
    // SAFETY: as above; the instance is freed once, before `env` is dropped.
    unsafe {
        let c = (f.fmi2Instantiate)(
            c"ok".as_ptr(),
            fmi2Type::fmi2CoSimulation,
            guid.as_ptr(),
            uri.as_ptr(),
            env.callbacks(),
            0,
            0,
        );
        assert!(!c.is_null());
        assert_eq!((f.fmi2EnterInitializationMode)(c), fmi2Status::fmi2OK);
        (f.fmi2FreeInstance)(c);
    }

    // Raw calls on a managed instance, e.g. a NULL value array.
    let mut inst = initialized(&fmu, false);
    let status = inst.with_raw(|f, c| {
        let vr = [1u32];
        // SAFETY: the fixture checks for the NULL array.
        unsafe { (f.fmi2GetReal)(c, vr.as_ptr(), 1, std::ptr::null_mut()) }
    });
    assert_eq!(status, fmi2Status::fmi2Error);
    assert_eq!(inst.log()[0].message, "fmi2GetReal: NULL array");
}

#[test]
fn an_fmu_with_only_the_required_functions_loads_and_runs() {
    let lib = library_required_only();
    let exported = exported_fmi2_functions(lib);
    assert_eq!(exported.len(), 19, "{exported:?}");
    assert_eq!(exported_fmi2_functions(library()).len(), 34);
    // What the library leaves out is what the loader counts as optional.
    let optional: Vec<&str> = fmi2_loader::Fmi2Functions::NAMES
        .iter()
        .copied()
        .filter(|n| !exported.iter().any(|e| e == n))
        .collect();
    for name in &optional {
        assert!(
            fmi2_loader::Fmi2Functions::requirement(name).is_some(),
            "{name} is required"
        );
    }
    let dir = tempfile::tempdir().unwrap();
    let mut e = entries(lib);
    e[0].1 = model_description_without_state().into_bytes();
    let path = zip_fmu(dir.path(), "Required.fmu", &e);
    let fmu = Fmu::open(&path).unwrap();
    for name in fmi2_loader::Fmi2Functions::NAMES {
        assert_eq!(fmu.provides(name), !optional.contains(name), "{name}");
    }

    // It simulates as the full library does.
    let mut inst = initialized(&fmu, false);
    for k in 0..4 {
        assert_eq!(
            inst.do_step(f64::from(k) * 0.25, 0.25, true).unwrap(),
            StepOutcome::Completed
        );
    }
    assert_eq!(h_and_v(&mut inst), [0.0, 1.0], "the bounce at t = 1");
    inst.reset().unwrap();

    // Each optional function answers "not provided", without calling into the FMU.
    let not_provided = |e: Error, function: &str| {
        assert!(
            matches!(&e, Error::NotProvided { function: f } if *f == function),
            "{e}"
        );
        assert!(e.to_string().contains("is not provided by this FMU"), "{e}");
    };
    not_provided(inst.get_fmu_state().unwrap_err(), "fmi2GetFMUstate");
    not_provided(
        inst.deserialize_fmu_state(b"BNCE0001").unwrap_err(),
        "fmi2DeSerializeFMUstate",
    );
    not_provided(inst.cancel_step().unwrap_err(), "fmi2CancelStep");
    not_provided(
        inst.get_real_status(fmi2StatusKind::fmi2LastSuccessfulTime)
            .unwrap_err(),
        "fmi2GetRealStatus",
    );
    not_provided(
        inst.get_string_status(fmi2StatusKind::fmi2PendingStatus)
            .unwrap_err(),
        "fmi2GetStringStatus",
    );
    not_provided(
        inst.get_directional_derivative(&[1], &[3], &[1.0])
            .unwrap_err(),
        "fmi2GetDirectionalDerivative",
    );
    // The raw table holds a placeholder that refuses without touching its arguments.
    let status = inst.with_raw(|f, c| {
        // SAFETY: the placeholder reads no argument.
        unsafe { (f.fmi2GetFMUstate)(c, std::ptr::null_mut()) }
    });
    assert_eq!(status, fmi2Status::fmi2Error);
    assert!(
        inst.log().is_empty(),
        "nothing reached the FMU: {:?}",
        inst.log()
    );

    // run-fmu, with an early end that it cannot ask the time of: the run ends where the
    // discarded step began.
    let mut opts = RunOptions::new(&path);
    opts.stop_time = Some(1.0);
    opts.step_size = Some(0.3);
    opts.start_values = vec![
        Assignment::new("g", "2"),
        Assignment::new("h0", "0.25"),
        Assignment::new("max_bounces", "1"),
    ];
    let report = run_fmu(&opts).unwrap();
    assert_eq!(report.steps, 1);
    assert_eq!(report.terminated_early, Some(0.3));
}

#[test]
fn missing_required_functions_are_named_with_their_reason() {
    let dir = tempfile::tempdir().unwrap();
    // The library lacks fmi2Reset, and the model description promises the FMU state functions.
    let path = zip_fmu(dir.path(), "NoReset.fmu", &entries(library_without_reset()));
    let err = Fmu::open(&path).unwrap_err();
    let LoadError::MissingSymbols { symbols, flags, .. } = &err else {
        panic!("{err}")
    };
    assert_eq!(
        symbols,
        &[
            "fmi2Reset",
            "fmi2GetFMUstate",
            "fmi2SetFMUstate",
            "fmi2FreeFMUstate",
            "fmi2SerializedFMUstateSize",
            "fmi2SerializeFMUstate",
            "fmi2DeSerializeFMUstate"
        ]
    );
    assert_eq!(flags[0], None);
    assert_eq!(flags[1], Some("canGetAndSetFMUstate"));
    assert_eq!(flags[6], Some("canSerializeFMUstate"));
    let msg = err.to_string();
    assert!(
        msg.contains("fmi2Reset (which every Co-Simulation FMU must export)"),
        "{msg}"
    );
    assert!(
        msg.contains(
            "fmi2GetFMUstate (which canGetAndSetFMUstate=\"true\" in modelDescription.xml requires)"
        ),
        "{msg}"
    );
}

#[test]
fn broken_fmus_give_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let lib = library();

    // No binary for this platform.
    let mut e = entries(lib);
    e.retain(|(n, _)| !n.starts_with("binaries/"));
    e.push(("binaries/win64/BouncingCounter.dll".into(), b"MZ".to_vec()));
    let err = Fmu::open(zip_fmu(dir.path(), "nobin.fmu", &e)).unwrap_err();
    assert!(
        matches!(&err, LoadError::MissingBinary { expected, found } if expected.ends_with("binaries/linux64/BouncingCounter.so") && found == &["win64"]),
        "{err}"
    );
    assert_eq!(
        err.to_string(),
        "the FMU has no binary for this platform: binaries/linux64/BouncingCounter.so is missing \
         (binaries it has: win64)"
    );

    // A binary that is not a shared library.
    let mut e = entries(lib);
    e[1].1 = b"not an ELF file".to_vec();
    let err = Fmu::open(zip_fmu(dir.path(), "badso.fmu", &e)).unwrap_err();
    assert!(matches!(err, LoadError::Library { .. }), "{err}");

    // Not a zip archive; a missing file.
    let bad = dir.path().join("bad.fmu");
    std::fs::write(&bad, b"this is not a zip archive").unwrap();
    let err = Fmu::open(&bad).unwrap_err();
    assert!(matches!(err, LoadError::Zip { .. }), "{err}");
    assert!(
        err.to_string().contains("is not a valid FMU (zip) archive"),
        "{err}"
    );
    assert!(matches!(
        Fmu::open(dir.path().join("none.fmu")),
        Err(LoadError::Io { .. })
    ));

    // No modelDescription.xml.
    let mut e = entries(lib);
    e.remove(0);
    let nomd = zip_fmu(dir.path(), "nomd.fmu", &e);
    let err = Fmu::open(&nomd).unwrap_err();
    assert!(
        matches!(&err, LoadError::MissingModelDescription(p) if p == &nomd),
        "{err}"
    );
    assert!(
        err.to_string()
            .ends_with("nomd.fmu is not an FMU: it has no modelDescription.xml at its top level"),
        "{err}"
    );

    let with_md = |name: &str, xml: String| {
        let mut e = entries(lib);
        e[0].1 = xml.into_bytes();
        Fmu::open(zip_fmu(dir.path(), name, &e)).unwrap_err()
    };
    let md = model_description_xml();
    let err = with_md("trunc.fmu", md[..md.len() / 2].to_owned());
    assert!(
        matches!(
            err,
            LoadError::ModelDescription(ModelDescriptionError::Xml(_))
        ),
        "{err}"
    );
    let err = with_md("start.fmu", md.replace("start=\"9.81\"", "start=\"nine\""));
    assert_eq!(
        err.to_string(),
        "invalid modelDescription.xml: ScalarVariable \"g\": attribute start=\"nine\" is not a number"
    );
    // Each an FMU, the edit of its model description, and (part of) the error it makes.
    for (name, from, to, message) in [
        (
            "v1.fmu",
            "fmiVersion=\"2.0\"",
            "fmiVersion=\"1.0\"",
            "unsupported fmiVersion \"1.0\"",
        ),
        (
            "twotypes.fmu",
            "<Real unit=\"m/s\"/>",
            "<Real unit=\"m/s\"/><Integer/>",
            "ScalarVariable \"v\" must have exactly one type element",
        ),
        (
            "noguid.fmu",
            "guid=",
            "gooid=",
            "fmiModelDescription lacks the required attribute guid",
        ),
        (
            "index.fmu",
            "<Unknown index=\"17\"/>",
            "<Unknown index=\"18\"/>",
            "index 18 is not in 1..=17",
        ),
    ] {
        let err = with_md(name, md.replace(from, to));
        assert!(err.to_string().contains(message), "{name}: {err}");
    }
    let err = with_md(
        "me.fmu",
        md.replace(
            "<CoSimulation",
            "<ModelExchange modelIdentifier=\"BouncingCounter\"/><CoSimulationX",
        )
        .replace("</CoSimulation>", "</CoSimulationX>"),
    );
    // Model Exchange only: loaded as such, so this Co-Simulation library lacks its functions.
    assert!(
        matches!(&err, LoadError::MissingSymbols { symbols, .. } if symbols.len() == 10),
        "{err}"
    );
}

#[test]
fn failed_instantiation_carries_the_log() {
    let dir = tempfile::tempdir().unwrap();
    let mut e = entries(library());
    e.retain(|(n, _)| !n.starts_with("resources/"));
    let fmu = Fmu::open(zip_fmu(dir.path(), "nores.fmu", &e)).unwrap();
    let err = fmu.instantiate("nores", false).unwrap_err();
    let Error::InstantiateFailed { instance_name, log } = &err else {
        panic!("{err}")
    };
    assert_eq!(instance_name, "nores");
    assert!(
        log[0].message.contains("cannot open resource file"),
        "{log:?}"
    );
    assert!(err.to_string().contains("label.txt"), "{err}");
}

#[test]
fn resource_uri_is_percent_encoded() {
    // An extracted FMU in a directory whose name needs encoding; the C model decodes the URI
    // and must find resources/label.txt.
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path().join("odd name 100% #1");
    for (name, bytes) in entries(library()) {
        let p = root.join(name);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, bytes).unwrap();
    }
    std::fs::write(root.join("resources/label.txt"), "from disk").unwrap();
    let fmu = Fmu::from_directory(&root).unwrap();
    assert!(
        fmu.resource_uri()
            .ends_with("/odd%20name%20100%25%20%231/resources"),
        "{}",
        fmu.resource_uri()
    );
    let mut inst = fmu.instantiate("uri", false).unwrap();
    inst.enter_initialization_mode().unwrap();
    assert_eq!(inst.get_string_by_name("label").unwrap(), "from disk");
    drop(inst);
    drop(fmu);
    assert!(
        root.exists(),
        "from_directory does not delete the directory"
    );
}

#[test]
fn temporary_directory_outlives_instances_then_goes() {
    let (_dir, fmu) = open();
    let extracted = fmu.directory().to_owned();
    assert!(extracted.join("modelDescription.xml").is_file());
    let inst = fmu.instantiate("keep", false).unwrap();
    drop(fmu);
    assert!(
        extracted.exists(),
        "an instance keeps the library and directory"
    );
    drop(inst);
    assert!(!extracted.exists(), "removed with the last user");
}

#[test]
fn instances_run_on_other_threads() {
    let (_dir, fmu) = open();
    let handles: Vec<_> = (0..2)
        .map(|i| {
            let mut inst = initialized(&fmu, false);
            std::thread::spawn(move || {
                for k in 0..8 {
                    inst.do_step(f64::from(k) * 0.25, 0.25, true).unwrap();
                }
                (i, h_and_v(&mut inst))
            })
        })
        .collect();
    for h in handles {
        let (_, hv) = h.join().unwrap();
        assert_eq!(hv, [0.0, 0.5]);
    }
    fn assert_send_sync<T: Send + Sync>() {}
    assert_send_sync::<fmi2_loader::Instance>();
    assert_send_sync::<fmi2_loader::FmuState>();
    assert_send_sync::<Fmu>();
}

#[test]
fn run_with_input_csv_and_start_values() {
    let (dir, fmu_path) = fixture_fmu();
    let input = dir.path().join("input.csv");
    std::fs::write(
        &input,
        "time,u,inc,frozen\n0,1,1,false\n0.5,2,0,false\n1.5,0,2,true\n1.75,0,2,false\n",
    )
    .unwrap();
    let output = dir.path().join("out.csv");
    let mut opts = RunOptions::new(&fmu_path);
    opts.start_values = vec![
        Assignment::new("g", "2"),
        Assignment::new("e", "0.5"),
        Assignment::new("label", "pong"),
    ];
    opts.input_csv = Some(input);
    opts.output_csv = Some(output.clone());
    opts.logging_on = true;
    let report = run_fmu(&opts).unwrap();

    // Defaults from DefaultExperiment.
    assert_eq!(
        (report.start_time, report.stop_time, report.step_size),
        (0.0, 2.0, 0.25)
    );
    assert_eq!(report.steps, 8);
    assert_eq!(report.terminated_early, None);
    assert_eq!(
        report.time,
        (0..=8).map(|k| f64::from(k) * 0.25).collect::<Vec<_>>()
    );
    assert_eq!(
        report.recorded,
        [
            "h", "v", "integral", "doubled", "bounces", "total", "falling", "status"
        ]
    );
    for (name, expected) in [
        // The ball: as in `simulates_the_exact_bouncing_ball`, but frozen during [1.5, 1.75].
        (
            "h",
            [1.0, 0.9375, 0.75, 0.4375, 0.0, 0.1875, 0.25, 0.25, 0.1875],
        ),
        ("v", [0.0, -0.5, -1.0, -1.5, 1.0, 0.5, 0.0, 0.0, -0.5]),
        // u held: 1 on [0, 0.5), 2 on [0.5, 1.5), 0 after.
        ("integral", [0.0, 0.25, 0.5, 1.0, 1.5, 2.0, 2.5, 2.5, 2.5]),
        // doubled = 2u of the input applied at the start of the step that ended there.
        ("doubled", [2.0, 2.0, 2.0, 4.0, 4.0, 4.0, 4.0, 0.0, 0.0]),
        // inc: 1, 1, then 0 for four steps, then 2, 2.
        ("total", [0.0, 1.0, 2.0, 2.0, 2.0, 2.0, 2.0, 4.0, 6.0]),
        ("bounces", [0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0]),
    ] {
        assert_eq!(report.real_series(name).unwrap(), expected, "{name}");
    }
    let falling: Vec<_> = report
        .series("falling")
        .unwrap()
        .into_iter()
        .cloned()
        .collect();
    assert_eq!(falling[8], Value::Boolean(true));
    assert_eq!(falling[4], Value::Boolean(false));
    let status = report.series("status").unwrap();
    assert_eq!(status[0], &Value::String("pong: 0 bounces".into()));
    assert_eq!(status[8], &Value::String("pong: 1 bounces".into()));
    assert!(
        report
            .log
            .iter()
            .any(|m| m.message == "initialized: restitution keeps 50% of the speed")
    );
    assert!(report.log.iter().any(|m| m.message == "bounce 1 at t = 1"));

    let csv = std::fs::read_to_string(&output).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 10);
    assert_eq!(
        lines[0],
        "time,h,v,integral,doubled,bounces,total,falling,status"
    );
    // Strings are quoted only where CSV needs it.
    assert_eq!(lines[1], "0.0,1.0,0.0,0.0,2.0,0,0,0,pong: 0 bounces");
    assert_eq!(lines[9], "2.0,0.1875,-0.5,2.5,0.0,1,6,1,pong: 1 bounces");
}

#[test]
fn run_with_explicit_times_and_early_termination() {
    let (_dir, fmu_path) = fixture_fmu();
    let mut opts = RunOptions::new(&fmu_path);
    opts.stop_time = Some(1.0);
    opts.step_size = Some(0.3);
    opts.start_values = vec![Assignment::new("g", "2"), Assignment::new("h0", "0.25")];
    // h0 = 0.25, g = 2: contact at t = 0.5; last step shortened to 0.1 (variable step size).
    let report = run_fmu(&opts).unwrap();
    assert_eq!(report.steps, 4);
    assert!(
        (report.time[3] - 0.9).abs() < 1e-12 && report.time[4] == 1.0,
        "{:?}",
        report.time
    );

    opts.start_values.push(Assignment::new("max_bounces", "1"));
    let report = run_fmu(&opts).unwrap();
    assert_eq!(
        report.steps, 1,
        "the step [0.3, 0.6] is discarded at the contact"
    );
    let t_end = report.terminated_early.unwrap();
    assert!((t_end - 0.5).abs() < 1e-12, "{t_end}");
    assert_eq!(report.time.len(), 3);
    assert_eq!(report.real_series("bounces").unwrap().last(), Some(&1.0));
}

#[test]
fn run_reports_bad_options_clearly() {
    let (dir, fmu_path) = fixture_fmu();
    let run = |set: Vec<(&str, &str)>, csv: Option<&str>| {
        let mut opts = RunOptions::new(&fmu_path);
        opts.start_values = set
            .into_iter()
            .map(|(a, b)| Assignment::new(a, b))
            .collect();
        if let Some(text) = csv {
            let p = dir.path().join("in.csv");
            std::fs::write(&p, text).unwrap();
            opts.input_csv = Some(p);
        }
        run_fmu(&opts).unwrap_err()
    };
    let e = run(vec![("gravity", "2")], None);
    assert!(
        matches!(&e, RunError::Set(SetError::UnknownVariable { name, suggestions }) if name == "gravity" && suggestions.is_empty()),
        "{e}"
    );
    let e = run(vec![("G", "2")], None);
    assert_eq!(
        e.to_string(),
        "--set G: the FMU has no variable named \"G\"; did you mean \"g\"?"
    );
    let e = run(vec![("g", "fast")], None);
    assert_eq!(
        e.to_string(),
        "--set g=fast: \"fast\" is not a valid Real value for g"
    );
    // A value that is not one of its variable's type.
    for (name, value, ty) in [
        ("max_bounces", "1.5", VariableType::Integer),
        ("frozen", "maybe", VariableType::Boolean),
    ] {
        let e = run(vec![(name, value)], None);
        assert!(
            matches!(&e, RunError::Set(SetError::InvalidValue { expected, .. }) if *expected == ty),
            "{e}"
        );
    }
    // The FMU's own refusal comes with its log line.
    let e = run(vec![("g", "-1")], None);
    assert!(e.to_string().contains("g = -1 must be positive"), "{e}");

    let e = run(vec![], Some("time,h\n0,1\n"));
    assert!(
        matches!(&e, RunError::NotAnInput { column, causality: Causality::Output, .. } if column == "h"),
        "{e}"
    );
    assert!(e.to_string().contains("\"h\" is not an input"), "{e}");
    // An unknown column: the accepted names, and the closest.
    let e = run(vec![], Some("time,U\n0,1\n"));
    let RunError::Table(TableError::Parse(ParseError {
        line: 1,
        problem: Problem::UnknownColumns {
            unknown, accepted, ..
        },
        ..
    })) = &e
    else {
        panic!("{e}")
    };
    assert_eq!(
        unknown,
        &[(
            "U".to_string(),
            timeseries_csv::Suggestions(vec!["u".into()])
        )]
    );
    assert_eq!(accepted, &["time", "time_s", "u", "inc", "frozen"]);
    assert!(
        e.to_string()
            .contains("in.csv:1: unknown column \"U\" (did you mean \"u\"?)"),
        "{e}"
    );
    // Each malformed table, and its error, which names the file and the line.
    for (csv, message) in [
        (
            "t,u\n0,1\n",
            "in.csv:1: no time column: expected time or time_s",
        ),
        (
            "time,u\n0,1\n1,x\n",
            "in.csv:3: \"x\" is not a valid Real value for \"u\"",
        ),
        (
            "time_s,u\n0,1\nlater,2\n",
            "in.csv:3: time_s is \"later\", not a number",
        ),
        (
            "time,u\n1,1\n0,1\n",
            "in.csv:3: time 0 is before the previous row's 1",
        ),
        (
            "time,u\n0,1\n\n1,2\n",
            "in.csv:3: blank line between data rows",
        ),
    ] {
        let e = run(vec![], Some(csv));
        assert!(e.to_string().contains(message), "{e}");
    }
}

#[test]
fn instantiated_only_once_per_process_is_enforced() {
    let dir = tempfile::tempdir().unwrap();
    let mut e = entries(library());
    e[0].1 = model_description_xml()
        .replace(
            "canSerializeFMUstate=\"true\"",
            "canSerializeFMUstate=\"true\" canBeInstantiatedOnlyOncePerProcess=\"true\"",
        )
        .into_bytes();
    let fmu = Fmu::open(zip_fmu(dir.path(), "once.fmu", &e)).unwrap();
    let first = fmu.instantiate("first", false).unwrap();
    assert!(matches!(
        fmu.instantiate("second", false),
        Err(Error::AlreadyInstantiated)
    ));
    drop(first);
    fmu.instantiate("third", false).unwrap();
}

// --- Model Exchange ----------------------------------------------------------------------------

/// The library with the 10 Model Exchange functions (`-DMODEL_EXCHANGE`).
fn library_model_exchange() -> &'static Path {
    static LIB: OnceLock<PathBuf> = OnceLock::new();
    LIB.get_or_init(|| build_library("model_exchange", &["-DMODEL_EXCHANGE"]))
}

/// The fixture's model description with `<ModelExchange>`, one event indicator and the states
/// (h, v): v is der(h), and a new local `der_v` (vr 9) is der(v).
fn model_description_model_exchange() -> String {
    let xml = model_description_xml()
        .replace(
            "numberOfEventIndicators=\"0\">",
            "numberOfEventIndicators=\"1\">\n  <ModelExchange modelIdentifier=\"BouncingCounter\" \
             canGetAndSetFMUstate=\"true\" canSerializeFMUstate=\"true\"/>",
        )
        .replace(
            "<Real unit=\"m/s\"/>\n    </ScalarVariable>",
            "<Real unit=\"m/s\" derivative=\"2\"/>\n    </ScalarVariable>",
        )
        .replace(
            "  </ModelVariables>",
            "    <!-- 18 --><ScalarVariable name=\"der_v\" valueReference=\"9\" causality=\"local\" \
             variability=\"continuous\" initial=\"calculated\"><Real unit=\"m/s2\" \
             derivative=\"3\"/></ScalarVariable>\n  </ModelVariables>",
        )
        .replace(
            "    <InitialUnknowns>",
            "    <Derivatives>\n      <Unknown index=\"3\" dependencies=\"\"/>\n      <Unknown \
             index=\"18\" dependencies=\"\"/>\n    </Derivatives>\n    <InitialUnknowns>",
        );
    assert!(xml.contains("derivative=\"2\"") && xml.contains("<Derivatives>"));
    xml
}

/// A temp dir with `BouncingCounterME.fmu`: the Model Exchange description and `lib`.
fn model_exchange_fmu(lib: &Path) -> (tempfile::TempDir, Fmu) {
    let dir = tempfile::tempdir().unwrap();
    let mut e = entries(lib);
    e[0].1 = model_description_model_exchange().into_bytes();
    let path = zip_fmu(dir.path(), "BouncingCounterME.fmu", &e);
    let fmu = Fmu::open(path).unwrap();
    (dir, fmu)
}

#[test]
fn model_exchange_runs_the_event_iteration_and_reports_the_flags() {
    let (_dir, fmu) = model_exchange_fmu(library_model_exchange());
    assert!(fmu.provides_model_exchange());
    let mut inst = fmu.instantiate_model_exchange("ball", false).unwrap();
    assert_eq!(inst.fmu_type(), fmi2Type::fmi2ModelExchange);
    assert_eq!(
        (
            inst.number_of_continuous_states(),
            inst.number_of_event_indicators()
        ),
        (2, 1)
    );
    // PyFMI's first call, in Instantiated.
    assert_eq!(
        inst.get_nominals_of_continuous_states().unwrap(),
        [1.0, 1.0]
    );
    inst.set_real_by_name("g", 2.0).unwrap();
    inst.set_real_by_name("e", 0.5).unwrap();
    inst.setup_experiment(None, 0.0, Some(10.0)).unwrap();
    inst.set_time(0.0).unwrap();
    inst.enter_initialization_mode().unwrap();
    inst.exit_initialization_mode().unwrap();
    let info = inst.new_discrete_states().unwrap();
    assert_eq!(
        info,
        fmi2_loader::EventInfo {
            next_event_time: Some(10.0),
            ..Default::default()
        }
    );
    inst.enter_continuous_time_mode().unwrap();
    assert_eq!(inst.get_continuous_states().unwrap(), [1.0, 0.0]);
    assert_eq!(inst.get_derivatives().unwrap(), [0.0, -2.0]);
    assert_eq!(inst.get_event_indicators().unwrap(), [1.0]);

    // The exact contact at t = 1: h = 0, v = -2.
    inst.set_time(1.0).unwrap();
    inst.set_continuous_states(&[0.0, -2.0]).unwrap();
    assert_eq!(inst.get_derivatives().unwrap(), [-2.0, -2.0]);
    assert_eq!(
        inst.completed_integrator_step(true).unwrap(),
        fmi2_loader::StepEvent::default()
    );
    assert_eq!(inst.get_event_indicators().unwrap(), [0.0]);
    inst.enter_event_mode().unwrap();
    let info = inst.new_discrete_states().unwrap();
    assert!(info.values_of_continuous_states_changed, "{info:?}");
    assert!(!info.new_discrete_states_needed && !info.terminate_simulation);
    assert_eq!(inst.get_continuous_states().unwrap(), [0.0, 1.0]);
    assert_eq!(inst.get_integer_by_name("bounces").unwrap(), 1);
    // The iteration settles: a second update changes nothing.
    assert!(
        !inst
            .new_discrete_states()
            .unwrap()
            .values_of_continuous_states_changed
    );
    inst.enter_continuous_time_mode().unwrap();

    // A step event on demand (inc < 0), and termination at max_bounces.
    inst.set_integer_by_name("inc", -1).unwrap();
    let step = inst.completed_integrator_step(true).unwrap();
    assert!(
        step.enter_event_mode && !step.terminate_simulation,
        "{step:?}"
    );
    inst.enter_event_mode().unwrap();
    inst.set_integer_by_name("max_bounces", 1).unwrap_err(); // fixed: refused after init
    inst.enter_continuous_time_mode().unwrap();
    inst.terminate().unwrap();
}

#[test]
fn model_exchange_terminates_when_the_fmu_says_so() {
    let (_dir, fmu) = model_exchange_fmu(library_model_exchange());
    let mut inst = fmu.instantiate_model_exchange("ball", false).unwrap();
    inst.set_integer_by_name("max_bounces", 1).unwrap();
    inst.setup_experiment(None, 0.0, None).unwrap();
    inst.enter_initialization_mode().unwrap();
    inst.exit_initialization_mode().unwrap();
    assert_eq!(
        inst.new_discrete_states().unwrap().next_event_time,
        None,
        "no stop time, no time event"
    );
    inst.enter_continuous_time_mode().unwrap();
    inst.set_continuous_states(&[-0.25, -1.0]).unwrap();
    inst.enter_event_mode().unwrap();
    let info = inst.new_discrete_states().unwrap();
    assert!(info.terminate_simulation && info.values_of_continuous_states_changed);
    assert_eq!(inst.get_continuous_states().unwrap(), [0.0, 0.7]);
    assert!(
        inst.completed_integrator_step(false)
            .unwrap()
            .terminate_simulation
    );
}

#[test]
fn model_exchange_errors_are_clear() {
    // Lengths are checked before the call; the FMU's own refusals carry its log.
    let (_dir, fmu) = model_exchange_fmu(library_model_exchange());
    let mut inst = fmu.instantiate_model_exchange("ball", true).unwrap();
    let err = inst.set_continuous_states(&[1.0]).unwrap_err();
    assert!(
        matches!(
            err,
            Error::LengthMismatch {
                function: "fmi2SetContinuousStates",
                references: 2,
                values: 1
            }
        ),
        "{err}"
    );
    let err = inst.get_derivatives().unwrap_err();
    let Error::Fmi(e) = &err else { panic!("{err}") };
    assert_eq!(
        (e.function, e.status),
        ("fmi2GetDerivatives", fmi2Status::fmi2Error)
    );
    assert!(
        err.to_string()
            .contains("fmi2GetDerivatives: not allowed in state Instantiated"),
        "{err}"
    );

    // A Co-Simulation instance of the same FMU has no Model Exchange functions.
    let mut cs = fmu.instantiate("cs", false).unwrap();
    assert_eq!(cs.fmu_type(), fmi2Type::fmi2CoSimulation);
    let err = cs.enter_event_mode().unwrap_err();
    assert!(
        matches!(
            err,
            Error::NotModelExchange {
                function: "fmi2EnterEventMode"
            }
        ),
        "{err}"
    );

    // An FMU without <ModelExchange> cannot be instantiated for it.
    let (_dir2, cs_only) = open();
    assert!(!cs_only.provides_model_exchange());
    let err = cs_only.instantiate_model_exchange("x", false).unwrap_err();
    assert!(matches!(err, Error::NoModelExchange(_)), "{err}");
    assert!(err.to_string().contains("no <ModelExchange>"), "{err}");

    // <ModelExchange> promises the 10 functions: a library without them is refused at load,
    // naming them all.
    let dir = tempfile::tempdir().unwrap();
    let mut e = entries(library());
    e[0].1 = model_description_model_exchange().into_bytes();
    let path = zip_fmu(dir.path(), "NoMe.fmu", &e);
    let err = Fmu::open(&path).unwrap_err();
    let LoadError::MissingSymbols { symbols, flags, .. } = &err else {
        panic!("{err}")
    };
    assert_eq!(symbols, &fmi2_sys::ME_FUNCTION_NAMES);
    assert!(flags.iter().all(|f| *f == Some("<ModelExchange>")));
    assert!(
        err.to_string()
            .contains("fmi2SetTime (which <ModelExchange> in modelDescription.xml requires)"),
        "{err}"
    );
}

#[test]
fn a_model_exchange_only_fmu_loads_without_fmi2_do_step() {
    static LIB: OnceLock<PathBuf> = OnceLock::new();
    let lib = LIB.get_or_init(|| build_library("me_only", &["-DMODEL_EXCHANGE", "-DOMIT_DO_STEP"]));
    assert!(!exported_fmi2_functions(lib).contains(&"fmi2DoStep".to_owned()));
    let xml = model_description_model_exchange();
    let (start, end) = (
        xml.find("  <CoSimulation").unwrap(),
        xml.find("</CoSimulation>").unwrap() + "</CoSimulation>".len(),
    );
    let xml = format!("{}{}", &xml[..start], &xml[end..]);
    let dir = tempfile::tempdir().unwrap();
    let mut e = entries(lib);
    e[0].1 = xml.into_bytes();
    let fmu = Fmu::open(zip_fmu(dir.path(), "MeOnly.fmu", &e)).unwrap();
    assert!(fmu.model_description().co_simulation.is_none());
    assert!(fmu.provides_model_exchange());
    assert!(!fmu.provides("fmi2DoStep"));
    // The state functions are required by <ModelExchange>'s flags alone.
    assert!(fmu.provides("fmi2GetFMUstate"));
    let err = fmu.instantiate("cs", false).unwrap_err();
    assert!(
        matches!(err, Error::Load(LoadError::NotCoSimulation)),
        "{err}"
    );
    let mut inst = fmu.instantiate_model_exchange("me", false).unwrap();
    inst.setup_experiment(None, 0.0, None).unwrap();
    inst.enter_initialization_mode().unwrap();
    inst.exit_initialization_mode().unwrap();
    inst.new_discrete_states().unwrap();
    inst.enter_continuous_time_mode().unwrap();
    assert_eq!(inst.get_continuous_states().unwrap(), [1.0, 0.0]);
    let state = inst.get_fmu_state().unwrap();
    inst.set_continuous_states(&[0.5, -1.0]).unwrap();
    inst.set_fmu_state(&state).unwrap();
    assert_eq!(inst.get_continuous_states().unwrap(), [1.0, 0.0]);
    drop(state);
    // Its library lacking a Model Exchange function is refused, as with both interfaces.
    let mut e = entries(library_without_reset());
    e[0].1 = model_description_model_exchange().into_bytes();
    let path = zip_fmu(dir.path(), "Broken.fmu", &e);
    assert!(matches!(
        Fmu::open(&path).unwrap_err(),
        LoadError::MissingSymbols { .. }
    ));
}
