//! Cross-check of the FMI 3.0 archive with an independent importer's view of the standard:
//! rust-fmi 0.8 (feature `fmi3`). Its `fmi-sys` binds `fmi3Functions.h` with bindgen, so loading
//! the archive's binary through `Fmi3Binding` checks our hand-written `fmi3-sys` ABI against
//! the official header (all 75 symbols resolved, the same signatures); the UDDS force trace run
//! through it with fmi3DoStep must be bit-identical to our FMI 2 loader on the FMI 2 archive of
//! the same library. Its `fmi-schema` (which refuses unknown attributes and elements) parses
//! the generated FMI 3 model description.
//!
//! rust-fmi's own `Fmi3Import` cannot be used: fmi-schema 0.8 declares no `unit` (nor
//! `quantity`, `displayUnit`, `nominal`) on `<Float64>`, which the FMI 3.0 schema defines and
//! `fmpy validate` accepts, and refuses our model description for it (`UnknownField { name:
//! "FmiFloat64", field: "unit" }`); the schema check therefore parses it without the units.
//!
//! Needs libclang at build time (rust-fmi's `fmi-sys` runs bindgen): `--features rust-fmi`.
#![cfg(feature = "rust-fmi")]
mod common;

use std::ffi::CString;
use std::io::Read;
use std::ptr::{null, null_mut};

use drive_cycles::Cycle;
use fmi::fmi3::binding::{self, Fmi3Binding};
use fmi::fmi3::schema::Fmi3ModelDescription;
use fmi2_loader::{self as loader, Fmu, VariableKind};
use vehicle_physics::Params;
use vehicle_verify::demand;

const SUBSTEPS: usize = 10;
const H: f64 = 0.1;
const MASS: f64 = 1450.0;

/// The Real outputs of the FMI 2 model description, in its order.
fn outputs(md: &loader::ModelDescription) -> Vec<(String, u32)> {
    md.model_variables
        .iter()
        .filter(|v| {
            v.causality == loader::Causality::Output && matches!(v.kind, VariableKind::Real(_))
        })
        .map(|v| (v.name.clone(), v.value_reference))
        .collect()
}

/// The file `name` of the FMI 3 archive.
fn entry(name: &str) -> Vec<u8> {
    let mut zip = zip::ZipArchive::new(std::fs::File::open(common::fmu3()).unwrap()).unwrap();
    let mut bytes = Vec::new();
    zip.by_name(name).unwrap().read_to_end(&mut bytes).unwrap();
    bytes
}

/// `xml` without ` unit="..."` attributes (see the module documentation).
fn without_units(xml: &str) -> String {
    let mut out = String::with_capacity(xml.len());
    let mut rest = xml;
    while let Some(i) = rest.find(" unit=\"") {
        out.push_str(&rest[..i]);
        let after = &rest[i + 7..];
        rest = &after[after.find('"').unwrap() + 1..];
    }
    out.push_str(rest);
    out
}

#[test]
fn fmi_schema_parses_the_generated_model_description_with_the_same_variables() {
    let xml = String::from_utf8(entry("modelDescription.xml")).unwrap();
    let md3: Fmi3ModelDescription = fmi::schema::deserialize(&xml)
        .or_else(|_| fmi::schema::deserialize(&without_units(&xml)))
        .expect("fmi-schema parses the FMI 3 model description");
    let fmu = Fmu::open(common::fmu()).unwrap();
    let md2 = fmu.model_description();
    assert_eq!(md3.fmi_version, "3.0");
    assert_eq!(md3.instantiation_token, md2.guid);
    let vars3: Vec<(String, u32)> = md3
        .model_variables
        .iter_abstract()
        .map(|v| (v.name().to_string(), v.value_reference()))
        .collect();
    let vars2: Vec<(String, u32)> = md2
        .model_variables
        .iter()
        .map(|v| (v.name.clone(), v.value_reference))
        .collect();
    // FMI 3's independent variable first, then the event indicator it lists as a variable
    // (FMI 2 only counts it), then the FMI 2 variables in their order.
    assert_eq!(vars3[0].0, "time");
    assert_eq!(vars3[1].0, fmi3_export::event_indicator_name(0));
    assert_eq!(vars3[2..], vars2[..]);
    let cs = md3.co_simulation.as_ref().expect("<CoSimulation>");
    assert_eq!(cs.model_identifier, "VehicleBody");
    let me = md3.model_exchange.as_ref().expect("<ModelExchange>");
    assert_eq!(me.model_identifier, "VehicleBody");
}

unsafe extern "C" fn no_log(
    _env: binding::fmi3InstanceEnvironment,
    _status: binding::fmi3Status,
    _category: binding::fmi3String,
    _message: binding::fmi3String,
) {
}

#[test]
fn the_udds_trace_through_rust_fmis_fmi3_binding_is_bit_identical_to_our_fmi2_loader() {
    let cycle = Cycle::builtin("udds").unwrap();
    let forces: Vec<(f64, f64)> = demand::series(&cycle, &Params::default(), 0.0)[1..]
        .iter()
        .map(|s| (s.f_traction_n, s.f_brake_n))
        .collect();
    let fmu = Fmu::open(common::fmu()).unwrap();
    let md2 = fmu.model_description();
    let out_vrs: Vec<u32> = outputs(md2).iter().map(|(_, r)| *r).collect();
    let vr = |n: &str| md2.variable(n).unwrap().value_reference;
    let (ft, fb, m) = (vr("F_traction"), vr("F_brake"), vr("m"));

    // Ours, FMI 2.
    let mut ours = Vec::new();
    let mut inst = fmu.instantiate("ours", false).unwrap();
    inst.setup_experiment(None, 0.0, None).unwrap();
    inst.enter_initialization_mode().unwrap();
    inst.set_real(&[m], &[MASS]).unwrap();
    inst.exit_initialization_mode().unwrap();
    let mut t = 0.0;
    for &(traction, brake) in &forces {
        inst.set_real(&[ft, fb], &[traction, brake]).unwrap();
        for _ in 0..SUBSTEPS {
            inst.do_step(t, H, true).unwrap();
            t += H;
            ours.extend(inst.get_real(&out_vrs).unwrap().iter().map(|x| x.to_bits()));
        }
    }

    // rust-fmi's binding of the archive's x86_64-linux (or x86_64-windows) binary.
    let dir = tempfile::tempdir().unwrap();
    let entry_name = common::platform().entry(fmu_package::FmiVersion::Fmi3, "VehicleBody");
    let lib = dir.path().join(entry_name.rsplit('/').next().unwrap());
    std::fs::write(&lib, entry(&entry_name)).unwrap();
    let b = unsafe { Fmi3Binding::new(&lib) }.expect("rust-fmi binds the FMI 3 library");
    let token = CString::new(md2.guid.as_str()).unwrap();
    let ok = binding::fmi3Status_fmi3OK;
    let mut theirs = Vec::new();
    unsafe {
        let version = std::ffi::CStr::from_ptr(b.fmi3GetVersion());
        assert_eq!(version.to_str(), Ok("3.0"));
        let i = b.fmi3InstantiateCoSimulation(
            c"rust-fmi3".as_ptr(),
            token.as_ptr(),
            c"/tmp/".as_ptr(),
            false,
            false,
            false,
            false,
            null(),
            0,
            null_mut(),
            Some(no_log),
            None,
        );
        assert!(!i.is_null());
        assert_eq!(
            b.fmi3EnterInitializationMode(i, false, 0.0, 0.0, false, 0.0),
            ok
        );
        assert_eq!(b.fmi3SetFloat64(i, &m, 1, &MASS, 1), ok);
        assert_eq!(b.fmi3ExitInitializationMode(i), ok);
        let mut values = vec![0.0; out_vrs.len()];
        let mut t = 0.0;
        for &(traction, brake) in &forces {
            assert_eq!(
                b.fmi3SetFloat64(i, [ft, fb].as_ptr(), 2, [traction, brake].as_ptr(), 2),
                ok
            );
            for _ in 0..SUBSTEPS {
                let (mut event, mut terminate, mut early, mut last) = (true, true, true, 0.0);
                let s = b.fmi3DoStep(
                    i,
                    t,
                    H,
                    true,
                    &mut event,
                    &mut terminate,
                    &mut early,
                    &mut last,
                );
                assert_eq!(s, ok);
                assert!(!event && !terminate && !early);
                t += H;
                assert_eq!(last.to_bits(), t.to_bits());
                let n = out_vrs.len();
                assert_eq!(
                    b.fmi3GetFloat64(i, out_vrs.as_ptr(), n, values.as_mut_ptr(), n),
                    ok
                );
                theirs.extend(values.iter().map(|x| x.to_bits()));
            }
        }
        // A refusal is an error through this binding too (Event Mode: not provided).
        assert_eq!(b.fmi3EnterEventMode(i), binding::fmi3Status_fmi3Error);
        assert_eq!(b.fmi3Terminate(i), ok);
        b.fmi3FreeInstance(i);
    }
    assert_eq!(theirs.len(), forces.len() * SUBSTEPS * out_vrs.len());
    assert!(
        ours == theirs,
        "rust-fmi's FMI 3 run and our FMI 2 run disagree"
    );
    // The car drove the cycle (about 12 km).
    let x_end = f64::from_bits(theirs[theirs.len() - out_vrs.len() + 1]);
    assert!(
        (10_000.0..14_000.0).contains(&x_end),
        "x at the end: {x_end}"
    );
}
