//! `vehicle-body run-fmu` end to end: what it records, and one line with the reason and exit
//! status 2 for each kind of FMU it cannot run.
mod common;

use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::Output;

use common::text;

fn run_fmu(args: &[&str]) -> Output {
    common::cli([&["run-fmu"][..], args].concat())
}

/// The entries of an FMU archive.
fn entries_of(fmu: &Path) -> Vec<(String, Vec<u8>)> {
    let file = std::fs::File::open(fmu).unwrap();
    let mut zip = zip::ZipArchive::new(file).unwrap();
    (0..zip.len())
        .map(|i| {
            let mut f = zip.by_index(i).unwrap();
            let mut bytes = Vec::new();
            f.read_to_end(&mut bytes).unwrap();
            (f.name().unwrap().into_owned(), bytes)
        })
        .collect()
}

/// A zip of `entries` at `dir/name`.
fn write_entries(dir: &Path, name: &str, entries: &[(String, Vec<u8>)]) -> PathBuf {
    let path = dir.join(name);
    let mut zip = zip::ZipWriter::new(std::fs::File::create(&path).unwrap());
    for (name, bytes) in entries {
        zip.start_file(name.as_str(), zip::write::SimpleFileOptions::default())
            .unwrap();
        zip.write_all(bytes).unwrap();
    }
    zip.finish().unwrap();
    path
}

/// Replaces `from` by `to` in the model description.
fn edit_xml(from: &'static str, to: &'static str) -> impl FnOnce(&mut Vec<(String, Vec<u8>)>) {
    move |e| {
        let md = e
            .iter_mut()
            .find(|(n, _)| n == "modelDescription.xml")
            .unwrap();
        let xml = String::from_utf8(md.1.clone()).unwrap();
        assert!(xml.contains(from), "{from}");
        md.1 = xml.replace(from, to).into_bytes();
    }
}

/// Runs the FMU and returns its one-line error, checking exit status 2 and that nothing else
/// (no backtrace, no CSV) was printed.
fn refused(fmu: &Path) -> String {
    let o = run_fmu(&[fmu.to_str().unwrap(), "--stop", "0.1"]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(o.stdout.is_empty(), "{}", text(&o.stdout));
    assert_eq!(err.lines().count(), 1, "one line: {err}");
    assert!(err.starts_with("error: "), "{err}");
    assert!(
        !err.contains("panicked") && !err.contains("backtrace"),
        "{err}"
    );
    err
}

#[test]
fn not_a_zip() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("text.fmu");
    std::fs::write(&path, "this is not an FMU").unwrap();
    let err = refused(&path);
    assert!(
        err.contains("text.fmu is not a valid FMU (zip) archive"),
        "{err}"
    );
}

/// A copy of the archive `fmu` with its entries changed by `edit`, run: its one-line error
/// ([`refused`]).
fn refused_when(fmu: &Path, name: &str, edit: impl FnOnce(&mut Vec<(String, Vec<u8>)>)) -> String {
    let dir = tempfile::tempdir().unwrap();
    let mut e = entries_of(fmu);
    edit(&mut e);
    refused(&write_entries(dir.path(), name, &e))
}

type Edit = Box<dyn FnOnce(&mut Vec<(String, Vec<u8>)>)>;

/// Each broken archive, FMI 2.0 or 3.0, is refused saying why.
#[test]
fn broken_archives_are_refused_saying_why() {
    let cases: [(&Path, &str, Edit, &str); 6] = [
        (
            common::fmu(),
            "nomd.fmu",
            Box::new(|e| e.retain(|(n, _)| n != "modelDescription.xml")),
            "nomd.fmu is not an FMU: it has no modelDescription.xml at its top level",
        ),
        (
            common::fmu(),
            "fmi4.fmu",
            Box::new(edit_xml("fmiVersion=\"2.0\"", "fmiVersion=\"4.0\"")),
            "unsupported fmiVersion \"4.0\": this importer reads FMI 2.0 and FMI 3.0",
        ),
        // An FMI 2.0 model description that claims FMI 3.0 is read as FMI 3.0, and refused for
        // what FMI 3.0 does not have.
        (
            common::fmu(),
            "fmi3.fmu",
            Box::new(edit_xml("fmiVersion=\"2.0\"", "fmiVersion=\"3.0\"")),
            "invalid modelDescription.xml",
        ),
        // The FMU declares <ModelExchange> too: without its <CoSimulation> it is an ME-only FMU.
        (
            common::fmu(),
            "me.fmu",
            Box::new(edit_xml("<CoSimulation", "<CoSimulationX")),
            "does not implement FMI 2.0 Co-Simulation (no <CoSimulation> element)",
        ),
        // The FMI 3.0 archive without <CoSimulation> (Model Exchange only) is refused, saying so.
        (
            common::fmu3(),
            "me3.fmu",
            Box::new(edit_xml("<CoSimulation", "<CoSimulationX")),
            "does not implement FMI 3.0 Co-Simulation (no <CoSimulation> element)",
        ),
        (
            common::fmu(),
            "nobin.fmu",
            Box::new(|e| e.retain(|(n, _)| !n.starts_with("binaries/linux64/"))),
            "the FMU has no binary for this platform: binaries/linux64/VehicleBody.so is missing",
        ),
    ];
    for (fmu, name, edit, says) in cases {
        let err = refused_when(fmu, name, edit);
        assert!(err.contains(says), "{name}: {err}");
    }
}

/// A wrong instantiationToken in the FMI 3.0 archive: refused by the FMU at instantiation, in
/// FMI 3.0's words (its message used to say FMI 2.0's "fmuGUID").
#[test]
fn fmi3_wrong_instantiation_token() {
    let err = refused_when(
        common::fmu3(),
        "token3.fmu",
        edit_xml(
            "instantiationToken=\"{8c4e810f-3df3-4a00-8276-176fa3c9f001}\"",
            "instantiationToken=\"{00000000-0000-0000-0000-000000000000}\"",
        ),
    );
    assert!(
        err.contains("fmi3InstantiateCoSimulation returned NULL"),
        "{err}"
    );
    assert!(err.contains("[fmi3Error]"), "{err}");
    assert!(
        err.contains("instantiationToken {00000000-0000-0000-0000-000000000000}"),
        "{err}"
    );
    assert!(!err.contains("fmi2") && !err.contains("GUID"), "{err}");
}

#[test]
fn wrong_guid() {
    let err = refused_when(
        common::fmu(),
        "guid.fmu",
        edit_xml(
            "guid=\"{8c4e810f-3df3-4a00-8276-176fa3c9f001}\"",
            "guid=\"{00000000-0000-0000-0000-000000000000}\"",
        ),
    );
    assert!(err.contains("fmi2Instantiate returned NULL"), "{err}");
    assert!(err.to_lowercase().contains("guid"), "{err}");
    assert!(
        err.contains("{00000000-0000-0000-0000-000000000000}"),
        "{err}"
    );
}

/// The FMI 3.0 archive runs with the same command and options, and gives the FMI 2.0
/// archive's CSV (one binary, two interfaces).
#[test]
fn runs_the_fmi3_archive_like_the_fmi2_one() {
    let args = [
        "--stop",
        "4",
        "--step",
        "0.25",
        "--set",
        "v0=12",
        "--set",
        "F_brake=3000",
    ];
    let run = |fmu: &Path| {
        let mut all = vec![fmu.to_str().unwrap()];
        all.extend(args);
        let o = run_fmu(&all);
        assert!(o.status.success(), "{}", text(&o.stderr));
        (text(&o.stdout), text(&o.stderr))
    };
    let (csv2, err2) = run(common::fmu());
    let (csv3, err3) = run(common::fmu3());
    assert_eq!(csv3, csv2);
    assert_eq!(csv3.lines().count(), 1 + 17);
    assert_eq!(err3, err2);
    assert_eq!(err3.trim(), "VehicleBody: 16 steps of 0.25 s from 0 to 4");
}

#[test]
fn records_the_outputs_by_default_any_variables_on_request() {
    let fmu = common::fmu().to_str().unwrap();
    let header = |extra: &[&str]| {
        let mut args = vec![fmu, "--stop", "0.02", "--step", "0.01"];
        args.extend(extra);
        let o = run_fmu(&args);
        assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
        let out = text(&o.stdout);
        let lines: Vec<String> = out.lines().map(str::to_owned).collect();
        assert_eq!(lines.len(), 4, "header and t = 0, 0.01, 0.02: {out}");
        lines
    };
    let outputs = header(&[]);
    // Every output of the model description, in its order.
    let md = fmi2_loader::ModelDescription::from_xml(include_str!(
        "../../../modelDescription/modelDescription.xml"
    ))
    .unwrap();
    let names: Vec<&str> = md
        .model_variables
        .iter()
        .filter(|v| v.causality == fmi2_loader::Causality::Output)
        .map(|v| v.name.as_str())
        .collect();
    assert_eq!(outputs[0], format!("time,{}", names.join(",")));
    assert!(outputs[0].starts_with(
        "time,v,x,a,F_aero,F_roll,F_slope,F_traction_applied,F_brake_applied,P_traction,\
         limit_exceeded,E_traction,E_brake,E_aero,E_roll,E_slope"
    ));
    let picked = header(&["--record", "Cr,theta,v,clip_to_limits", "--set", "Cr=0.02"]);
    assert_eq!(picked[0], "time,Cr,theta,v,clip_to_limits");
    assert_eq!(picked[3], "0.02,0.02,0.0,0.0,0");
    let all = header(&["--record", "all"]);
    assert!(
        all[0].starts_with("time,F_traction,F_brake,theta,m,g,Cr,"),
        "{}",
        all[0]
    );
    let xml = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../modelDescription/modelDescription.xml"),
    )
    .unwrap();
    let n_variables = xml.matches("<ScalarVariable").count();
    assert_eq!(all[0].split(',').count(), 1 + n_variables);

    let o = run_fmu(&[fmu, "--record", "V"]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(
        text(&o.stderr).trim(),
        "error: --record V: the FMU has no variable named \"V\"; did you mean \"v\"?"
    );
    // Two as near: both, in the model description's order (v0 is a parameter before v).
    let o = run_fmu(&[fmu, "--record", "vv"]);
    assert_eq!(
        text(&o.stderr).trim(),
        "error: --record vv: the FMU has no variable named \"vv\"; did you mean \"v0\" or \"v\"?"
    );
    let help = text(&run_fmu(&["--help"]).stdout);
    assert!(help.contains("Default: the outputs"), "{help}");
}

#[test]
fn an_unknown_set_name_gets_did_you_mean() {
    let o = run_fmu(&[common::fmu().to_str().unwrap(), "--set", "cr=0.02"]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(
        text(&o.stderr).trim(),
        "error: --set cr: the FMU has no variable named \"cr\"; did you mean \"Cr\"?"
    );
}

#[test]
fn a_step_too_small_to_run_is_refused_at_once() {
    let fmu = common::fmu();
    let fmu = fmu.to_str().unwrap();
    // 1.2e325 steps: refused before instantiation, not run until the memory is gone.
    let o = run_fmu(&[fmu, "--step", "5e-324"]);
    assert_eq!(o.status.code(), Some(2));
    let e = text(&o.stderr);
    assert!(
        e.contains("step size 4.94066e-324 from 0 to 60 makes more steps than the 10000000")
            && e.contains("give a larger --step or an earlier --stop"),
        "{e}"
    );
    // One step more than the bound, also refused; the bound itself runs (not tried: 10^7 rows).
    let o = run_fmu(&[fmu, "--stop", "1", "--step", "9.9999999e-8"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    // Few steps, but each below the resolution of the time: t + step == t.
    let o = run_fmu(&[
        fmu,
        "--start",
        "1e10",
        "--stop",
        "10000000000.0001",
        "--step",
        "1e-7",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let e = text(&o.stderr);
    assert!(
        e.contains("step size 0.0000001 is below the resolution of the time 10000000000"),
        "{e}"
    );
}
