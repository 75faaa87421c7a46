//! `vehicle-body roadload` and `coastdown`: hand-worked conversions, and a coastdown the FMU
//! itself produces (F_traction = 0 from 120 km/h, gear in neutral) fitted back to its
//! parameters to 0.1 %.
mod common;

use std::path::{Path, PathBuf};
use std::process::Output;

use common::cli;

fn json(o: &Output) -> serde_json::Value {
    common::assert_ok(o);
    serde_json::from_slice(&o.stdout).unwrap()
}

fn num(j: &serde_json::Value, key: &str) -> f64 {
    j[key].as_f64().unwrap_or_else(|| panic!("no {key} in {j}"))
}

/// The FMU coasting from 120 km/h (F_traction = 0, 0.1 s steps) for `stop` s, its parameters
/// the defaults but for `sets`: run-fmu's CSV in `dir`.
fn coast(dir: &Path, stop: &str, sets: &[&str]) -> PathBuf {
    let run = dir.join("run.csv");
    let fmu = common::fmu().to_str().unwrap();
    let mut args = vec!["run-fmu", fmu, "--stop", stop, "--step", "0.1"];
    for set in ["v0=33.333333333333336"].iter().chain(sets) {
        args.extend(["--set", set]);
    }
    args.extend(["--out", run.to_str().unwrap()]);
    common::assert_ok(&cli(&args));
    run
}

/// A = Cr m g = 0.013 * 1524 * 9.81 = 194.35572 N; B = F1; C = 1/2 * 1.202 * 0.31 * 2.26 =
/// 0.4210606 N/(m/s)²; in EPA units with 1 lbf = 4.4482216152605 N and 1 mph = 0.44704 m/s.
#[test]
fn roadload_of_the_papers_car_by_hand() {
    let j = json(&cli(["roadload", "--set", "F1=8", "--json"]));
    assert!((num(&j, "A_N") - 194.35572).abs() < 1e-9);
    assert_eq!(num(&j, "B_N_per_mps"), 8.0);
    assert!((num(&j, "C_N_per_mps2") - 0.4210606).abs() < 1e-12);
    assert!((num(&j, "A_lbf") - 194.35572 / 4.4482216152605).abs() < 1e-9);
    assert!((num(&j, "B_lbf_per_mph") - 8.0 * 0.44704 / 4.4482216152605).abs() < 1e-12);
    // And back: A, B, C for m = 1524 kg give Cr, F1, C_d A_f.
    let back = json(&cli([
        "roadload",
        "--a",
        "194.35572",
        "--b",
        "8",
        "--c",
        "0.4210606",
        "--json",
    ]));
    assert!((num(&back, "Cr") - 0.013).abs() < 1e-12);
    assert!((num(&back, "F1") - 8.0).abs() < 1e-12);
    assert!((num(&back, "CdA_m2") - 0.31 * 2.26).abs() < 1e-12);
    // A misspelt parameter is refused by the one --set parser, naming the right one.
    let bad = cli(["roadload", "--set", "m_rott=3"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("did you mean \"m_rot\""));
}

#[test]
fn coastdown_of_the_fmu_recovers_its_parameters() {
    let dir = tempfile::tempdir().unwrap();
    // The FMU's defaults but for a rotating mass and a linear term.
    let (m, f1, cr) = (1524.0, 6.0, 0.013);
    let run = coast(dir.path(), "120", &["m_rot=45", "F1=6"]);
    // The run's time and speed as a coastdown file (time_s, speed_mps), while still rolling.
    let text = std::fs::read_to_string(&run).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let (ti, vi) = (
        header.iter().position(|c| *c == "time").unwrap(),
        header.iter().position(|c| *c == "v").unwrap(),
    );
    let mut coast = String::from("time_s,speed_mps\n");
    for l in lines {
        let f: Vec<&str> = l.split(',').collect();
        if f[vi].parse::<f64>().unwrap() > 1.0 {
            coast += &format!("{},{}\n", f[ti], f[vi]);
        }
    }
    let file = dir.path().join("coast.csv");
    std::fs::write(&file, coast).unwrap();
    let j = json(&cli([
        "coastdown",
        file.to_str().unwrap(),
        "--set",
        "m_rot=45",
        "--json",
    ]));
    let rel = |got: f64, want: f64| ((got - want) / want).abs();
    let (a, b, c) = (cr * m * 9.81, f1, 0.5 * 1.202 * 0.31 * 2.26);
    for (key, got, want) in [
        ("A_N", num(&j, "A_N"), a),
        ("B_N_per_mps", num(&j, "B_N_per_mps"), b),
        ("C_N_per_mps2", num(&j, "C_N_per_mps2"), c),
        ("Cr", num(&j, "Cr"), cr),
        ("CdA_m2", num(&j, "CdA_m2"), 0.31 * 2.26),
    ] {
        assert!(rel(got, want) < 1e-3, "{key}: {got} vs {want}");
    }
}

/// run-fmu's own output (`time`, `v` and every other output) is a coastdown file as it is; the
/// default car (F1 = 0) fits a B that scatters around 0, negative or not, and is accepted.
#[test]
fn coastdown_takes_run_fmu_output_and_a_negative_b() {
    let dir = tempfile::tempdir().unwrap();
    let run = coast(dir.path(), "100", &[]);
    let j = json(&cli(["coastdown", run.to_str().unwrap(), "--json"]));
    let b = num(&j, "B_N_per_mps");
    assert!(b.abs() < 0.05, "B = {b}");
    assert!((num(&j, "Cr") - 0.013).abs() < 1e-4);
    // A published negative B: converted, with a word on F1's range.
    let o = cli([
        "roadload", "--a", "30", "--b", "-0.25", "--c", "0.02", "--units", "epa",
    ]);
    common::assert_ok(&o);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains("note: B < 0: F1 = -2.48759"), "{stderr}");
    assert!(
        stderr.contains("below the FMU's range (F1 >= 0)"),
        "{stderr}"
    );
    let j = json(&cli([
        "roadload", "--a", "30", "--b", "-0.25", "--c", "0.02", "--json",
    ]));
    assert_eq!(num(&j, "F1"), -0.25);
}
