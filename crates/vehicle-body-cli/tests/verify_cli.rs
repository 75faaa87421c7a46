//! `vehicle-body verify` end to end: exit status, terminal table, and the files it writes.
mod common;

use std::path::Path;
use std::process::Output;

use common::{cli, text};

fn verify(out: &Path, args: &[&str]) -> Output {
    let (fmu, out) = (common::fmu().to_str().unwrap(), out.to_str().unwrap());
    cli([&["verify", "--fmu", fmu, "--out", out][..], args].concat())
}

fn summary(out: &Path) -> serde_json::Value {
    let s = std::fs::read_to_string(out.join("summary.json")).expect("summary.json");
    serde_json::from_str(&s).expect("valid JSON")
}

#[test]
fn all_cycles_pass_by_default_with_one_finding_on_udds() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = verify(&out, &[]);
    let (stdout, stderr) = (text(&o.stdout), text(&o.stderr));
    // UDDS needs 2501.3 N against a 2500 N limit: a finding, while the closed loop stays on
    // the schedule, so every verdict passes.
    assert_eq!(o.status.code(), Some(0), "{stdout}\n{stderr}");
    for needle in [
        "Table 2",
        "udds              2501.3     455    2501.3     2300   +201.3",
        "Closed loop",
        "udds         pass",
        "limit_exceeded: demand peak traction 2501.3 N exceeds the 2500.0 N limit by 1.3 N \
         (0.05 %) at t = 455 s",
        "hwfet        pass",
        "wltc_class2  pass",
        // The test FMU carries the host's binary only: the warning says what installs win64.
        "platforms: linux64 (no win64: Simulink on Windows cannot load it)",
        "summary.json",
        " kB",
    ] {
        assert!(stdout.contains(needle), "missing {needle:?} in\n{stdout}");
    }
    assert_eq!(
        stderr
            .matches("warning: the FMU carries no win64 binary")
            .count(),
        1,
        "once: {stderr}"
    );
    assert!(
        stderr.contains("package --platform linux64,win64"),
        "{stderr}"
    );
    assert!(
        !stdout.contains("warning: the FMU carries no win64"),
        "not twice: {stdout}"
    );
    let s = summary(&out);
    assert_eq!(s["schema_version"], 1);
    assert_eq!(s["pass"], true);
    assert_eq!(s["fmu"]["platforms"], serde_json::json!(["linux64"]));
    assert_eq!(s["fmu"]["sha256"].as_str().unwrap().len(), 64);
    assert_eq!(s["parameters"]["Cr"], 0.013);
    let cycles = s["cycles"].as_object().unwrap();
    let keys: Vec<&String> = cycles.keys().collect();
    assert_eq!(keys, ["hwfet", "udds", "wltc_class2"]);
    for (key, c) in cycles {
        for path in [
            "/demand/peak_traction_N",
            "/demand/peak_traction_sample_N",
            "/demand/peak_brake_N",
            "/demand/peak_brake_sample_N",
            "/demand/peak_power_W",
            "/demand/peak_power_sample_W",
            "/closed_loop/j2951/rmsse_mps",
            "/closed_loop/max_error_kmh",
            "/closed_loop/epa/violations",
            "/closed_loop/peak_traction_N",
            "/closed_loop/peak_brake_N",
            "/stats/distance_km",
            "/stats/rpa_mps2",
            "/verdict",
            "/findings",
            "/reasons",
        ] {
            assert!(c.pointer(path).is_some(), "{key}: no {path}");
        }
        assert_eq!(c["verdict"], "pass", "{key}");
        assert_eq!(c["reasons"], serde_json::json!([]), "{key}");
        assert_eq!(c["closed_loop"]["epa"]["violations"], serde_json::json!([]));
        for ext in ["csv", "png"] {
            let f = out.join(format!("{key}.{ext}"));
            assert!(
                std::fs::metadata(&f).unwrap().len() > 1000,
                "{}",
                f.display()
            );
        }
    }
    assert_eq!(s["cycles"]["hwfet"]["findings"], serde_json::json!([]));
    let phases = |c: &str| -> Vec<String> {
        s["cycles"][c]["stats"]["phases"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| p["name"].as_str().unwrap().to_string())
            .collect()
    };
    assert_eq!(
        phases("wltc_class2"),
        ["low", "medium", "high", "extra_high"]
    );
    assert_eq!(phases("udds"), ["bag_1", "bag_2"]);
    // Energy from the FMU's E_* outputs: the car ends at rest, so the balance closes.
    let e = &s["cycles"]["udds"]["energy"];
    let kj = |k: &str| e[k].as_f64().unwrap();
    let balance =
        kj("traction_kJ") - kj("brake_kJ") - kj("aero_kJ") - kj("roll_kJ") - kj("slope_kJ");
    assert!(balance.abs() < 1e-6 * kj("traction_kJ"), "{e}");
    assert!((kj("regen_share") - kj("brake_kJ") / kj("traction_kJ")).abs() < 1e-12);
    assert_eq!(
        s["cycles"]["wltc_class2"]["findings"],
        serde_json::json!([])
    );
    let f = &s["cycles"]["udds"]["findings"];
    assert_eq!(f.as_array().unwrap().len(), 1, "{f}");
    let f = &f[0];
    assert_eq!(f["kind"], "limit_exceeded");
    assert_eq!(f["limit"], "traction");
    assert_eq!(f["t_s"], 455.0);
    let by = f["by_N"].as_f64().unwrap();
    assert!((by - 1.256).abs() < 1e-3, "{by}");
    assert!(f.get("by_W").is_none());
    let binding = f["binding_s"].as_f64().unwrap();
    assert!(binding > 0.0 && binding < 1.0, "{binding}");
    let peak = s["cycles"]["udds"]["demand"]["peak_traction_N"]
        .as_f64()
        .unwrap();
    assert!((peak - 2501.3).abs() < 0.05, "{peak}");
    // The files.
    let png = std::fs::read(out.join("udds.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let csv = std::fs::read_to_string(out.join("hwfet.csv")).unwrap();
    let mut lines = csv.lines();
    assert!(lines.next().unwrap().starts_with(
        "time_s,v_cycle_mps,v_mps,a_mps2,F_traction_applied_N,F_brake_applied_N,F_aero_N,\
         F_roll_N,F_slope_N,P_traction_W"
    ));
    assert_eq!(
        csv.lines().count(),
        1 + 766,
        "by default one row per cycle sample (HWFET: 0 to 765 s)"
    );
    assert!(csv.lines().nth(2).unwrap().starts_with("1,"), "at t = 1 s");
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    for needle in [
        "Table 2",
        "![udds speed and force](udds.png)",
        "Cr = 0.31 (Table 1) is impossible",
        "22.65 km",
        "Table 2 fits no single Cr",
        "EPA",
        "J2951",
        "limit_exceeded",
        "1 finding in all",
        "carries binaries for linux64",
        "Simulink on Windows cannot load it",
    ] {
        assert!(md.contains(needle), "report.md lacks {needle:?}");
    }
}

#[test]
fn strict_fails_on_the_udds_demand_peak() {
    let dir = tempfile::tempdir().unwrap();
    let o = verify(
        dir.path(),
        &[
            "--strict", "--cycle", "udds", "--cycle", "hwfet", "--step", "0.1",
        ],
    );
    let stdout = text(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "{stdout}");
    assert!(
        stdout.contains("udds         FAIL: --strict: demand peak traction 2501.3 N"),
        "{stdout}"
    );
    assert!(stdout.contains("hwfet        pass"), "{stdout}");
    let s = summary(dir.path());
    assert_eq!(s["strict"], true);
    assert_eq!(s["pass"], false);
    assert_eq!(s["cycles"]["udds"]["verdict"], "fail");
    assert_eq!(s["cycles"]["udds"]["findings"][0]["kind"], "limit_exceeded");
    assert_eq!(s["cycles"]["hwfet"]["verdict"], "pass");
}

#[test]
fn one_passing_cycle_exits_zero() {
    let dir = tempfile::tempdir().unwrap();
    let o = verify(dir.path(), &["--cycle", "hwfet", "--step", "0.1"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let s = summary(dir.path());
    assert_eq!(s["cycles"].as_object().unwrap().len(), 1);
    assert_eq!(s["cycles"]["hwfet"]["closed_loop"]["step_s"], 0.1);
}

#[test]
fn the_csv_step_chooses_the_rows() {
    let dir = tempfile::tempdir().unwrap();
    let rows = |args: &[&str]| {
        let mut all = vec!["--cycle", "hwfet", "--step", "0.1"];
        all.extend_from_slice(args);
        let o = verify(dir.path(), &all);
        assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
        let csv = std::fs::read_to_string(dir.path().join("hwfet.csv")).unwrap();
        csv.lines().count() - 1
    };
    assert_eq!(rows(&[]), 766);
    assert_eq!(
        rows(&["--csv-step", "all"]),
        7651,
        "every 0.1 s step and the end"
    );
    assert_eq!(rows(&["--csv-step", "0.5"]), 1531);
    assert_eq!(rows(&["--csv-step", "samples"]), 766);
    let o = verify(dir.path(), &["--csv-step", "-1"]);
    assert_eq!(o.status.code(), Some(2), "a usage error");
}

#[test]
fn a_cycle_file_is_keyed_by_its_stem() {
    let dir = tempfile::tempdir().unwrap();
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/verify_short.csv");
    let o = verify(dir.path(), &["--cycle", file.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let s = summary(dir.path());
    assert_eq!(s["cycles"]["verify_short"]["verdict"], "pass");
    assert!(dir.path().join("verify_short.png").exists());
}

#[test]
fn the_printed_cr_fails_because_the_car_cannot_drive() {
    let dir = tempfile::tempdir().unwrap();
    let o = verify(
        dir.path(),
        &["--set", "Cr=0.31", "--cycle", "hwfet", "--step", "0.1"],
    );
    assert_eq!(o.status.code(), Some(1));
    let s = summary(dir.path());
    assert_eq!(s["cycles"]["hwfet"]["verdict"], "fail");
    assert_eq!(s["parameters"]["Cr"], 0.31);
    assert_eq!(s["set"]["Cr"], 0.31);
    let reasons = s["cycles"]["hwfet"]["reasons"].to_string();
    assert!(reasons.contains("cannot drive"), "{reasons}");
    assert!(reasons.contains("4635 N"), "{reasons}");
    assert!(reasons.contains("EPA tolerance violation"), "{reasons}");
    assert!(text(&o.stdout).contains("cannot drive"));
    assert!(text(&o.stdout).contains("parameters: Cr = 0.31"));
}

#[test]
fn a_malformed_cycle_file_names_file_and_line_and_exits_2() {
    let dir = tempfile::tempdir().unwrap();
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/verify_malformed.csv");
    let o = verify(dir.path(), &["--cycle", file.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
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
fn bad_options_get_clear_errors_and_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let run = |args: &[&str]| {
        let o = verify(dir.path(), args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        text(&o.stderr)
    };
    assert!(run(&["--cycle", "ftp75"]).contains("--cycle \"ftp75\": no such built-in cycle"));
    assert!(run(&["--set", "Crr=1"]).contains("no variable named \"Crr\""));
    assert!(run(&["--set", "m=heavy"]).contains("\"heavy\" is not a valid Real value for m"));
    let e = run(&["--set", "m=-5"]);
    assert!(e.contains("the FMU refused"), "{e}");
    assert!(run(&["--step", "0"]).contains("--step 0: the communication step must be"));
    assert!(run(&["--no-such-flag"]).contains("unexpected argument"));
    let missing = dir.path().join("missing.fmu");
    let (missing, out) = (missing.to_str().unwrap(), dir.path().to_str().unwrap());
    let o = cli(["verify", "--cycle", "hwfet", "--fmu", missing, "--out", out]);
    assert_eq!(o.status.code(), Some(2), "an FMU that cannot be loaded");
}

#[test]
fn help_states_the_exit_status() {
    let o = cli(["verify", "--help"]);
    let help = text(&o.stdout);
    assert!(help.contains("Exit status: 0 every verdict passes; 1 a verdict fails; 2 bad input"));
    assert!(help.contains("--strict"));
}

fn repo(rel: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
}

/// EPA's UDDS as EPA publishes it (a title line, `Test Time, secs<TAB>Target, mph`; written
/// from cycles/udds.csv's speed_mph column) gives the built-in UDDS's results, Table 2's row
/// and its bags included: every figure of summary.json equal to 1e-9 relative, and the same
/// printed table but for the name.
#[test]
fn epa_text_schedule_gives_the_builtin_udds_results() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let epa = repo("crates/drive-cycles/tests/data/uddscol.txt");
    let o = verify(&a, &["--cycle", epa.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let stdout = text(&o.stdout);
    assert!(
        stdout.contains(
            "note: uddscol: read under its title line \"EPA Urban Dynamometer Driving \
             Schedule\", speeds in mph"
        ),
        "{stdout}"
    );
    let u = verify(&b, &["--cycle", "udds"]);
    assert_eq!(u.status.code(), Some(0));
    let (sa, sb) = (summary(&a), summary(&b));
    let (ca, cb) = (&sa["cycles"]["uddscol"], &sb["cycles"]["udds"]);
    fn close(a: &serde_json::Value, b: &serde_json::Value, path: &str) {
        match (a, b) {
            (serde_json::Value::Number(x), serde_json::Value::Number(y)) => {
                let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
                assert!(
                    (x - y).abs() <= 1e-9 * x.abs().max(y.abs()).max(1e-3),
                    "{path}: {x} vs {y}"
                );
            }
            (serde_json::Value::Object(x), serde_json::Value::Object(y)) => {
                for (k, v) in x {
                    if k == "runtime_s" || k == "files" || k == "name" {
                        continue;
                    }
                    close(v, &y[k], &format!("{path}/{k}"));
                }
            }
            (serde_json::Value::Array(x), serde_json::Value::Array(y)) => {
                assert_eq!(x.len(), y.len(), "{path}");
                for (i, (v, w)) in x.iter().zip(y).enumerate() {
                    close(v, w, &format!("{path}/{i}"));
                }
            }
            (x, y) => assert_eq!(x, y, "{path}"),
        }
    }
    close(ca, cb, "");
    assert_eq!(ca["paper_table2"]["cycle"], "udds");
    assert_eq!(ca["stats"]["phases"].as_array().unwrap().len(), 2);
}

/// A file named udds.csv that holds HWFET is compared with HWFET's row of Table 2 (matched by
/// content), not with UDDS's.
#[test]
fn a_file_named_udds_is_matched_by_content() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("udds.csv");
    std::fs::copy(repo("cycles/hwfet.csv"), &file).unwrap();
    let out = dir.path().join("out");
    let o = verify(&out, &["--cycle", file.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let s = summary(&out);
    assert_eq!(s["cycles"]["udds"]["paper_table2"]["cycle"], "hwfet");
    assert!(s["cycles"]["udds"]["stats"]["phases"].is_null(), "no bags");
    // A graded cycle is not the paper's level road: no row.
    let hill = dir.path().join("hill");
    let o = verify(
        &hill,
        &["--cycle", repo("cycles/hwfet_hill.csv").to_str().unwrap()],
    );
    assert_eq!(o.status.code(), Some(0));
    assert!(summary(&hill)["cycles"]["hwfet_hill"]["paper_table2"].is_null());
}

/// A constant theta on a graded cycle adds to the road's slope: on hwfet_hill with theta =
/// 0.05 the demand is the same as on the hill file with 0.05 added to every segment, and not
/// the run without it.
#[test]
fn theta_adds_to_a_graded_cycles_grade() {
    let dir = tempfile::tempdir().unwrap();
    let hill = repo("cycles/hwfet_hill.csv");
    let hill = hill.to_str().unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let o = verify(&a, &["--cycle", hill, "--set", "theta=0.05"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(
        text(&o.stdout)
            .contains("note: hwfet_hill: theta = 0.05 rad adds to the cycle's own grade"),
        "{}",
        text(&o.stdout)
    );
    verify(&b, &["--cycle", hill]);
    let (sa, sb) = (summary(&a), summary(&b));
    let peak =
        |s: &serde_json::Value, k: &str| s["cycles"]["hwfet_hill"]["demand"][k].as_f64().unwrap();
    // The steepest climb is 0.05 rad steeper.
    let (ta, tb) = (
        peak(&sa, "road_theta_max_rad"),
        peak(&sb, "road_theta_max_rad"),
    );
    assert!((ta - tb - 0.05).abs() < 1e-12, "{ta} vs {tb}");
    assert!(peak(&sa, "peak_traction_N") > peak(&sb, "peak_traction_N") + 500.0);
    // The closed loop climbs it too: more traction energy.
    let e = |s: &serde_json::Value| {
        s["cycles"]["hwfet_hill"]["energy"]["slope_kJ"]
            .as_f64()
            .unwrap()
    };
    assert!(e(&sa) > e(&sb) + 1000.0, "{} vs {}", e(&sa), e(&sb));
    // A tilt to vertical is refused, naming the cycle.
    let o = verify(
        &dir.path().join("c"),
        &["--cycle", hill, "--set", "theta=1.55"],
    );
    common::assert_exit_saying(&o, 2, "on hwfet_hill, which carries its own grade");
}

/// A clipped value says so once, with the value used; --csv-step below the step is refused at
/// once; a cycle that starts moving starts the car there, and says so.
#[test]
fn clipped_values_csv_step_and_a_moving_start_are_said() {
    let dir = tempfile::tempdir().unwrap();
    let o = verify(
        &dir.path().join("a"),
        &["--cycle", "hwfet", "--set", "theta=2"],
    );
    let stdout = text(&o.stdout);
    let note = "note: theta = 2 is outside the FMU's range: clipped to 1.5707963267948966 (the value used)";
    assert_eq!(stdout.matches(note).count(), 1, "{stdout}");
    assert!(
        stdout.contains("theta = 1.5707963267948966 (given 2.0, clipped)"),
        "{stdout}"
    );
    let o = verify(
        &dir.path().join("b"),
        &["--cycle", "hwfet", "--csv-step", "0.001"],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr)
            .starts_with("error: --csv-step 0.001: finer than the communication step 0.01 s"),
        "{}",
        text(&o.stderr)
    );
    let file = dir.path().join("moving.csv");
    std::fs::write(&file, "time_s,speed_kmh\n0,36\n10,72\n20,72\n30,0\n").unwrap();
    let out = dir.path().join("m");
    let o = verify(&out, &["--cycle", file.to_str().unwrap()]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}\n{}",
        text(&o.stdout),
        text(&o.stderr)
    );
    assert!(
        text(&o.stdout).contains(
            "note: moving: the cycle starts moving at 36 km/h, so the car starts there: v0 = 10 m/s"
        ),
        "{}",
        text(&o.stdout)
    );
    let s = summary(&out);
    assert_eq!(
        s["cycles"]["moving"]["closed_loop"]["epa"]["violations"]
            .as_array()
            .map_or(0, Vec::len),
        0
    );
    assert!(
        s["cycles"]["moving"]["closed_loop"]["max_error_kmh"]
            .as_f64()
            .unwrap()
            < 0.5
    );
}

/// Another FMU than VehicleBody (the test bench's Driver.fmu, when `package` wrote it) is named
/// as such, not "no variable named m_rot"; an unknown cycle gets the closest built-in name.
#[test]
fn another_fmu_and_a_misspelt_cycle_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let o = verify(dir.path(), &["--cycle", "uds"]);
    common::assert_exit_saying(&o, 2, "did you mean \"udds\"?");
    let o = verify(dir.path(), &["--set", "Cd=0.3"]);
    assert!(
        text(&o.stderr).contains("did you mean \"C_d\"?"),
        "{}",
        text(&o.stderr)
    );
    let driver = repo("fmus/Driver.fmu");
    if !driver.exists() {
        eprintln!(
            "skipped the Driver.fmu case: {} not packaged",
            driver.display()
        );
        return;
    }
    let (driver, out) = (driver.to_str().unwrap(), dir.path().to_str().unwrap());
    let o = cli(["verify", "--fmu", driver, "--cycle", "udds", "--out", out]);
    common::assert_exit_saying(&o, 2, "this is not a VehicleBody FMU (model \"Driver\")");
}

/// On a climb the traction cannot take, the driver holds the car with the brake (it stands at
/// 0 instead of rolling back); where even the brake cannot hold it, the verdict says so.
#[test]
fn the_driver_holds_the_car_and_the_verdict_says_when_it_cannot() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("a");
    let o = verify(&out, &["--cycle", "hwfet", "--set", "theta=0.29"]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    let s = summary(&out);
    let cl = &s["cycles"]["hwfet"]["closed_loop"];
    assert!(
        cl["distance_m"].as_f64().unwrap().abs() < 1.0,
        "held, not rolled back: {cl}"
    );
    let reasons = s["cycles"]["hwfet"]["reasons"].to_string();
    assert!(
        !reasons.contains("cannot hold"),
        "4.3 kN of slope, 7.5 kN of brake: {reasons}"
    );
    let out = dir.path().join("b");
    let o = verify(&out, &["--cycle", "hwfet", "--set", "theta=0.7"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o.stdout).contains("cannot hold: on its steepest grade the slope's pull"),
        "{}",
        text(&o.stdout)
    );
}
