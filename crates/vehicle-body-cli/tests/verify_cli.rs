//! `vehicle-body verify` end to end: exit status, terminal table, and the files it writes.
mod common;

use std::path::Path;
use std::process::{Command, Output};

fn verify(out: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_vehicle-body"))
        .arg("verify")
        .arg("--fmu")
        .arg(common::fmu())
        .arg("--out")
        .arg(out)
        .args(args)
        .output()
        .expect("run vehicle-body")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn summary(out: &Path) -> serde_json::Value {
    let s = std::fs::read_to_string(out.join("summary.json")).expect("summary.json");
    serde_json::from_str(&s).expect("valid JSON")
}

#[test]
fn all_cycles_write_everything_and_fail_on_the_udds_demand() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = verify(&out, &[]);
    let (stdout, stderr) = (text(&o.stdout), text(&o.stderr));
    // UDDS needs 2501.3 N against a 2500 N limit: the verdict fails, honestly.
    assert_eq!(o.status.code(), Some(1), "{stdout}\n{stderr}");
    for needle in [
        "Table 2",
        "udds              2501.3     455     2300   +201.3",
        "Closed loop",
        "udds         FAIL: demand: peak traction 2501 N exceeds the 2500 N limit at t = 455 s",
        "hwfet        pass",
        "wltc_class2  pass",
    ] {
        assert!(stdout.contains(needle), "missing {needle:?} in\n{stdout}");
    }
    let s = summary(&out);
    let keys: Vec<&String> = s.as_object().unwrap().keys().collect();
    assert_eq!(keys, ["hwfet", "udds", "wltc_class2"]);
    for (key, c) in s.as_object().unwrap() {
        for path in [
            "/demand/peak_traction_N",
            "/demand/peak_brake_N",
            "/demand/peak_power_W",
            "/closed_loop/rmsse_kmh",
            "/closed_loop/max_error_kmh",
            "/closed_loop/epa_violations",
            "/closed_loop/peak_traction_N",
            "/closed_loop/peak_brake_N",
            "/verdict",
            "/reasons",
        ] {
            assert!(c.pointer(path).is_some(), "{key}: no {path}");
        }
        assert_eq!(c["closed_loop"]["epa_violations"], 0, "{key}");
        for ext in ["csv", "png"] {
            let f = out.join(format!("{key}.{ext}"));
            assert!(
                std::fs::metadata(&f).unwrap().len() > 1000,
                "{}",
                f.display()
            );
        }
    }
    assert_eq!(s["udds"]["verdict"], "fail");
    assert_eq!(s["hwfet"]["verdict"], "pass");
    assert_eq!(s["wltc_class2"]["verdict"], "pass");
    let peak = s["udds"]["demand"]["peak_traction_N"].as_f64().unwrap();
    assert!((peak - 2501.3).abs() < 0.05, "{peak}");
    assert!(
        s["udds"]["reasons"][0]
            .as_str()
            .unwrap()
            .contains("by 1.3 N")
    );
    // The files.
    let png = std::fs::read(out.join("udds.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let csv = std::fs::read_to_string(out.join("hwfet.csv")).unwrap();
    let mut lines = csv.lines();
    assert!(lines.next().unwrap().starts_with(
        "time_s,v_cycle_mps,v_mps,a_mps2,F_traction_N,F_brake_N,F_aero_N,F_roll_N,F_slope_N,P_traction_W"
    ));
    assert_eq!(
        csv.lines().count(),
        1 + 76_501,
        "one row per 0.01 s step and the end"
    );
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    for needle in [
        "Table 2",
        "![udds speed and force](udds.png)",
        "Cr = 0.31 (Table 1) is impossible",
        "22.65 km",
        "Table 2 fits no single Cr",
        "EPA",
        "J2951",
    ] {
        assert!(md.contains(needle), "report.md lacks {needle:?}");
    }
}

#[test]
fn one_passing_cycle_exits_zero() {
    let dir = tempfile::tempdir().unwrap();
    let o = verify(dir.path(), &["--cycle", "hwfet", "--step", "0.1"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let s = summary(dir.path());
    assert_eq!(s.as_object().unwrap().len(), 1);
    assert_eq!(s["hwfet"]["closed_loop"]["step_s"], 0.1);
}

#[test]
fn a_cycle_file_is_keyed_by_its_stem() {
    let dir = tempfile::tempdir().unwrap();
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/verify_short.csv");
    let o = verify(dir.path(), &["--cycle", file.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let s = summary(dir.path());
    assert_eq!(s["verify_short"]["verdict"], "pass");
    assert!(dir.path().join("verify_short.png").exists());
}

#[test]
fn the_printed_cr_fails_with_the_reason() {
    let dir = tempfile::tempdir().unwrap();
    let o = verify(
        dir.path(),
        &["--set", "Cr=0.31", "--cycle", "hwfet", "--step", "0.1"],
    );
    assert_eq!(o.status.code(), Some(1));
    let s = summary(dir.path());
    assert_eq!(s["hwfet"]["verdict"], "fail");
    assert_eq!(s["hwfet"]["parameters"]["Cr"], 0.31);
    let reasons = s["hwfet"]["reasons"].to_string();
    assert!(reasons.contains("rolling resistance alone"), "{reasons}");
    assert!(reasons.contains("4635 N"), "{reasons}");
    assert!(reasons.contains("EPA tolerance violation"), "{reasons}");
    assert!(text(&o.stdout).contains("rolling resistance alone"));
}

#[test]
fn a_malformed_cycle_file_names_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/verify_malformed.csv");
    let o = verify(dir.path(), &["--cycle", file.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    let err = text(&o.stderr);
    assert!(
        err.contains(&format!(
            "{}:4: speed_kmh is \"abc\", not a number",
            file.display()
        )),
        "{err}"
    );
    assert!(!dir.path().join("summary.json").exists(), "nothing is run");
}

#[test]
fn bad_options_get_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let run = |args: &[&str]| {
        let o = verify(dir.path(), args);
        assert_eq!(o.status.code(), Some(1), "{args:?}");
        text(&o.stderr)
    };
    assert!(run(&["--cycle", "ftp75"]).contains("--cycle \"ftp75\": no such built-in cycle"));
    assert!(run(&["--set", "Crr=1"]).contains("no variable named \"Crr\""));
    assert!(run(&["--set", "m=heavy"]).contains("\"heavy\" is not a valid Real value for m"));
    let e = run(&["--set", "m=-5"]);
    assert!(e.contains("the FMU refused"), "{e}");
    assert!(run(&["--step", "0"]).contains("--step 0: the communication step must be"));
}
