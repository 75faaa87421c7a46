//! `run-fmu` on the FMI 3.0 archive (issue #23, Deliver 4): the loader's run of an FMI 3.0
//! Co-Simulation FMU through the same layers as FMI 2.0 (archive, library, model description,
//! run loop, `--set`, log), compared with the FMI 2.0 run of the same binary.

mod common;

use fmi2_loader::run::{Record, RunOptions, run_fmu};
use fmi2_loader::{Assignment, Fmu3};

/// The stop, breakaway and roll-back of the importer tests, as `--set` start values and an
/// input table with a jump at 3 s.
fn options(fmu: &std::path::Path, input: &std::path::Path) -> RunOptions {
    RunOptions {
        start_time: None,
        stop_time: Some(6.0),
        step_size: Some(0.125),
        start_values: vec![Assignment::new("v0", "3"), Assignment::new("theta", "0.1")],
        input_csv: Some(input.to_owned()),
        output_csv: None,
        record: Record::All,
        logging_on: true,
        ..RunOptions::new(fmu)
    }
}

fn input_table(dir: &std::path::Path) -> std::path::PathBuf {
    let path = dir.join("in.csv");
    std::fs::write(
        &path,
        "time,F_traction,F_brake\n0,0,0\n3,0,6000\n4.5,2500,0\n",
    )
    .unwrap();
    path
}

/// The same archive contents (one library) give the same CSV under FMI 2.0 and FMI 3.0, bit for
/// bit: the recorded values are the same binary's, whatever the interface. FMI 3.0 declares two
/// more variables (`time`, the independent one, and the local `eventIndicator1`); everything
/// else is compared column by column.
#[test]
fn the_fmi3_run_gives_the_fmi2_runs_csv() {
    let dir = tempfile::tempdir().unwrap();
    let input = input_table(dir.path());
    let r2 = run_fmu(&options(common::fmu(), &input)).expect("FMI 2 run");
    let r3 = run_fmu(&options(common::fmu3(), &input)).expect("FMI 3 run");
    assert_eq!(r3.time, r2.time);
    assert_eq!(r3.steps, 48);
    let extra: Vec<&String> = r3
        .recorded
        .iter()
        .filter(|n| !r2.recorded.contains(n))
        .collect();
    assert_eq!(extra, ["eventIndicator1"], "{:?}", r3.recorded);
    for name in &r2.recorded {
        let a = r2.series(name).unwrap();
        let b = r3
            .series(name)
            .unwrap_or_else(|| panic!("FMI 3 records {name}"));
        assert_eq!(a, b, "{name}");
    }
    // The default record (the outputs) gives the same CSV text.
    let outputs = |fmu| RunOptions {
        record: Record::Outputs,
        logging_on: false,
        ..options(fmu, &input)
    };
    let c2 = run_fmu(&outputs(common::fmu())).unwrap().to_csv();
    let c3 = run_fmu(&outputs(common::fmu3())).unwrap().to_csv();
    assert_eq!(c2, c3);
    // The run is not trivial: the car rolled back, stopped under the brake and drove off.
    let v = r3.real_series("v").unwrap();
    assert!(v.iter().any(|&v| v < -0.1) && v.iter().any(|&v| v > 0.1));
    assert!(v.contains(&0.0));
    // Its log came through FMI 3.0's logger, with FMI 3.0's names.
    assert!(
        r3.log
            .iter()
            .any(|m| m.fmi3 && m.message.starts_with("fmi3DoStep"))
    );
}

/// An FMI 3.0 FMU's messages name FMI 3.0's functions and statuses, also inside the text (the
/// glue's FMI 2.0 texts used to leak `fmi2Reset` and `fmi2ExitInitializationMode`).
#[test]
fn fmi3_messages_name_no_fmi2_function() {
    let dir = tempfile::tempdir().unwrap();
    let input = input_table(dir.path());
    // A brake below its minimum: clipped, with a warning that says until when.
    let clipped = RunOptions {
        start_values: vec![Assignment::new("F_brake", "-5")],
        input_csv: None,
        ..options(common::fmu3(), &input)
    };
    let report = run_fmu(&clipped).expect("a clipped input is a warning");
    let warning = report
        .log
        .iter()
        .find(|m| m.message.contains("clipped to 0"))
        .expect("the clip warning");
    assert!(
        warning.to_string().starts_with("[fmi3Warning]"),
        "{warning}"
    );
    for m in &report.log {
        assert!(!m.to_string().contains("fmi2"), "{m}");
    }
    // A refusal: a fixed parameter after initialization, in the FMU's words.
    let fmu = Fmu3::open(common::fmu3()).unwrap();
    let mut inst = fmu.instantiate("refusal", true).unwrap();
    inst.enter_initialization_mode(None, 0.0, None).unwrap();
    inst.exit_initialization_mode().unwrap();
    let vr = inst
        .value_reference("m", fmi2_loader::VariableType::Real)
        .unwrap();
    let err = inst.set_float64(&[vr], &[1000.0]).unwrap_err().to_string();
    assert!(
        err.starts_with("fmi3SetFloat64 returned fmi3Error"),
        "{err}"
    );
    assert!(err.contains("fixed parameter"), "{err}");
    assert!(!err.contains("fmi2"), "{err}");
}

/// An FMI 3.0 archive without `<CoSimulation>` is refused at once, saying so.
#[test]
fn an_fmi3_archive_without_co_simulation_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("me-only.fmu");
    {
        let mut src = zip::ZipArchive::new(std::fs::File::open(common::fmu3()).unwrap()).unwrap();
        let mut out = zip::ZipWriter::new(std::fs::File::create(&path).unwrap());
        for i in 0..src.len() {
            let mut f = src.by_index(i).unwrap();
            let name = f.name().unwrap().into_owned();
            let mut bytes = Vec::new();
            std::io::Read::read_to_end(&mut f, &mut bytes).unwrap();
            if name == "modelDescription.xml" {
                let xml = String::from_utf8(bytes).unwrap();
                let start = xml.find("<CoSimulation").unwrap();
                let end = start + xml[start..].find("/>").unwrap() + 2;
                bytes = format!("{}{}", &xml[..start], &xml[end..]).into_bytes();
            }
            out.start_file(name, zip::write::SimpleFileOptions::default())
                .unwrap();
            std::io::Write::write_all(&mut out, &bytes).unwrap();
        }
        out.finish().unwrap();
    }
    let err = run_fmu(&RunOptions::new(&path)).unwrap_err().to_string();
    assert_eq!(
        err,
        "the FMU does not implement FMI 3.0 Co-Simulation (no <CoSimulation> element); this \
         importer runs FMI 3.0 Co-Simulation only"
    );
}
