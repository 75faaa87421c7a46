//! `vehicle-body sweep` end to end: rows in spec order whatever the threads, verdicts, and the
//! errors for a bad spec.
mod common;

use std::path::Path;
use std::process::Output;

use common::{cli, text};

fn sweep(spec: &Path, out: &Path, threads: &str) -> Output {
    let (spec, out) = (spec.to_str().unwrap(), out.to_str().unwrap());
    let fmu = common::fmu().to_str().unwrap();
    cli([
        "sweep",
        spec,
        "--fmu",
        fmu,
        "--out",
        out,
        "--threads",
        threads,
    ])
}

/// A spec on the first 120 s of UDDS in `dir`.
fn write_spec(dir: &Path, parameters: &str, seeds: Option<&str>) -> std::path::PathBuf {
    let udds = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cycles/udds.csv"),
    )
    .unwrap();
    let short: Vec<&str> = udds.lines().take(122).collect();
    std::fs::write(dir.join("udds120.csv"), short.join("\n") + "\n").unwrap();
    let seeds = seeds
        .map(|s| format!(", \"seeds\": {s}"))
        .unwrap_or_default();
    let spec = dir.join("spec.json");
    std::fs::write(
        &spec,
        format!(
            r#"{{"step_s": 0.1, "cycles": ["udds120.csv", "hwfet"], "parameters": {parameters}{seeds}}}"#
        ),
    )
    .unwrap();
    spec
}

#[test]
fn rows_come_in_spec_order_with_the_same_values_on_one_and_two_threads() {
    let dir = tempfile::tempdir().unwrap();
    let spec = write_spec(
        dir.path(),
        r#"{"Cr": [0.013, 0.31], "m": {"linspace": [1400, 1700, 3]}, "A_f": {"normal": [2.26, 0.05]}}"#,
        Some(r#"{"first": 10, "count": 2}"#),
    );
    let (one, two) = (dir.path().join("one.csv"), dir.path().join("two.csv"));
    for (out, threads) in [(&one, "1"), (&two, "2")] {
        let o = sweep(&spec, out, threads);
        assert!(o.status.success(), "{}", text(&o.stderr));
        let err = text(&o.stderr);
        assert!(err.contains("sweep: 24 runs") && err.contains(&format!("on {threads} thread")));
    }
    let (a, b) = (
        std::fs::read_to_string(&one).unwrap(),
        std::fs::read_to_string(&two).unwrap(),
    );
    assert_eq!(a, b, "the same rows, in the same order");
    let lines: Vec<&str> = a.lines().collect();
    assert!(lines[0].starts_with("run,cycle,seed,A_f,Cr,m,verdict,findings,"));
    assert_eq!(lines.len(), 1 + 2 * 3 * 2 * 2);
    for (i, l) in lines[1..].iter().enumerate() {
        let f: Vec<&str> = l.split(',').collect();
        assert_eq!(f[0], i.to_string(), "spec order");
        assert_eq!(f[1], ["udds120", "hwfet"][i % 2], "cycles innermost");
        assert_eq!(f[2], ["10", "11"][i / 2 % 2], "then seeds");
        let cr: f64 = f[4].parse().unwrap();
        assert_eq!(cr, if i < 12 { 0.013 } else { 0.31 }, "Cr outermost");
        // Cr = 0.31 (the paper's misprint) holds the car still: outside the EPA band.
        assert_eq!(f[6], if cr > 0.1 { "fail" } else { "pass" }, "{l}");
        let a_f: f64 = f[3].parse().unwrap();
        assert!((a_f - 2.26).abs() < 0.3, "{a_f}");
    }
    // Seed 10 draws the same A_f at every grid point (common random numbers).
    let a_f = |i: usize| lines[1 + i].split(',').nth(3).unwrap().to_string();
    assert_eq!(a_f(0), a_f(4));
    assert_ne!(a_f(0), a_f(2));
}

#[test]
fn an_unknown_parameter_gets_a_did_you_mean() {
    let dir = tempfile::tempdir().unwrap();
    let spec = write_spec(dir.path(), r#"{"Cd": [0.3]}"#, None);
    let o = sweep(&spec, &dir.path().join("x.csv"), "1");
    assert!(!o.status.success());
    let err = text(&o.stderr);
    assert!(
        err.contains("parameter Cd: the FMU has no such parameter; did you mean \"C_d\"?"),
        "{err}"
    );
}

#[test]
fn a_value_the_fmu_refuses_stops_the_sweep_before_it_starts() {
    let dir = tempfile::tempdir().unwrap();
    let spec = write_spec(dir.path(), r#"{"m": [1500, -1]}"#, None);
    let out = dir.path().join("x.csv");
    let o = sweep(&spec, &out, "2");
    assert!(!o.status.success());
    let err = text(&o.stderr);
    assert!(err.contains("vehicle m=-1:"), "{err}");
    assert!(!out.exists(), "no rows written for a spec that cannot run");
}

/// `--runs` shares put together are the whole sweep's file byte for byte (what the Dask sweep
/// does); `--plan` says how many runs and which cycles; a share outside the sweep is refused.
#[test]
fn shares_of_the_runs_make_the_whole_file() {
    let dir = tempfile::tempdir().unwrap();
    let spec = write_spec(dir.path(), r#"{"m": [1400, 1700], "theta": 0.01}"#, None);
    let fmu = common::fmu().to_str().unwrap();
    let s = spec.to_str().unwrap();
    let whole = dir.path().join("whole.csv");
    assert!(sweep(&spec, &whole, "2").status.success());
    let o = cli(["sweep", s, "--fmu", fmu, "--plan"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let plan: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(plan["runs"], 4);
    assert_eq!(plan["cycles"][1], "hwfet");
    assert!(plan["cycles"][0].as_str().unwrap().ends_with("udds120.csv"));
    let mut joined = String::new();
    for (i, r) in ["0..1", "1..3", "3..3", "3..4"].iter().enumerate() {
        let out = dir.path().join(format!("part{i}.csv"));
        let o = cli([
            "sweep",
            s,
            "--fmu",
            fmu,
            "--runs",
            r,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", text(&o.stderr));
        let t = std::fs::read_to_string(&out).unwrap();
        let (header, rows) = t.split_once('\n').unwrap();
        if i == 0 {
            joined += header;
            joined += "\n";
        }
        joined += rows;
    }
    assert_eq!(joined, std::fs::read_to_string(&whole).unwrap());
    let o = cli(["sweep", s, "--fmu", fmu, "--runs", "2..9"]);
    common::assert_exit_saying(&o, 2, "--runs 2..9: the spec has runs 0..4");
}

/// A constant theta on a graded cycle adds to its grade in the sweep as in verify; an unknown
/// cycle is named as the spec wrote it, with the closest built-in name.
#[test]
fn theta_on_a_graded_cycle_and_an_unknown_cycle() {
    let dir = tempfile::tempdir().unwrap();
    let hill = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cycles/hwfet_hill.csv");
    let spec = dir.path().join("spec.json");
    let run = |theta: &str| {
        std::fs::write(
            &spec,
            format!(
                r#"{{"cycles": ["{}"], "parameters": {{"theta": {theta}}}}}"#,
                hill.display()
            ),
        )
        .unwrap();
        let out = dir.path().join(format!("t{theta}.csv"));
        let o = sweep(&spec, &out, "1");
        assert!(o.status.success(), "{}", text(&o.stderr));
        (std::fs::read_to_string(&out).unwrap(), text(&o.stderr))
    };
    let (flat, _) = run("0");
    let (tilted, err) = run("0.02");
    assert!(
        err.contains("note: hwfet_hill: a constant theta adds to the cycle's own grade"),
        "{err}"
    );
    let peak = |t: &str| -> f64 {
        t.lines()
            .nth(1)
            .unwrap()
            .split(',')
            .nth(6)
            .unwrap()
            .parse()
            .unwrap()
    };
    assert!(
        peak(&tilted) > peak(&flat) + 250.0,
        "{} vs {}",
        peak(&tilted),
        peak(&flat)
    );
    std::fs::write(&spec, r#"{"cycles": ["uds"]}"#).unwrap();
    let o = sweep(&spec, &dir.path().join("x.csv"), "1");
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains(
            "cycles: \"uds\" is no built-in cycle (udds, hwfet, wltc_class2, all) and no file"
        ),
        "{}",
        text(&o.stderr)
    );
    assert!(text(&o.stderr).contains("did you mean \"udds\"?"));
}
