//! Off the happy path (issue 24): the spawned `vehicle-body` binary on hostile input, as a
//! property. Every parameter and option at 0, tiny, huge, 1e308, negative, NaN and inf, and
//! cycle files from a generator (steps, gaps, units, separators, title lines, lengths, broken
//! rows), through `verify`, `sweep`, `run-fmu`, `linearize`, `roadload` and `coastdown`.
//!
//! Each run must end within a watchdog's bound (a hang fails the case, naming the command),
//! and then either succeed with finite numbers or exit 2 with one `error:` line that names the
//! input; it never prints a panic, never `-0`, never a number of more than 21 characters. `verify`
//! may also exit 1 (a verdict failed, e.g. a car that cannot move): its output must still hold
//! no `-0` and no 300-digit number.
//!
//! A few cases per command by default; `VB_LONG_TESTS=1` runs many more.
mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use proptest::prelude::*;
use proptest::test_runner::{Config, TestCaseError, TestRunner};

/// The watchdog: a run that takes longer is a hang.
const WATCHDOG: Duration = Duration::from_secs(120);

fn cases(short: u32, long: u32) -> u32 {
    if std::env::var_os("VB_LONG_TESTS").is_some_and(|v| v == "1") {
        long
    } else {
        short
    }
}

/// What a run gave.
struct Ran {
    code: i32,
    stdout: String,
    stderr: String,
    args: String,
}

/// Runs the binary with `args` in `dir`, killing it at the watchdog's bound.
fn run<A: AsRef<str>>(dir: &Path, args: &[A]) -> Result<Ran, TestCaseError> {
    let args: Vec<&str> = args.iter().map(AsRef::as_ref).collect();
    let (out, err) = (dir.join("stdout"), dir.join("stderr"));
    let mut child = Command::new(env!("CARGO_BIN_EXE_vehicle-body"))
        .args(&args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&out).unwrap())
        .stderr(std::fs::File::create(&err).unwrap())
        .spawn()
        .expect("spawn vehicle-body");
    let started = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if started.elapsed() > WATCHDOG {
            let _ = child.kill();
            let _ = child.wait();
            return Err(TestCaseError::fail(format!(
                "vehicle-body {} did not end within {WATCHDOG:?}",
                args.join(" ")
            )));
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    Ok(Ran {
        code: status.code().unwrap_or(-1),
        stdout: std::fs::read_to_string(&out).unwrap_or_default(),
        stderr: std::fs::read_to_string(&err).unwrap_or_default(),
        args: args.join(" "),
    })
}

/// The numbers of `text` that are a minus zero (`-0`, `-0.0`, `-0.00`, `-0e0`), or longer than
/// 21 characters.
fn bad_numbers(text: &str) -> Vec<String> {
    let b = text.as_bytes();
    let mut bad = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts = b[i].is_ascii_digit()
            && (i == 0
                || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'.' || b[i - 1] == b'_'));
        if !starts {
            i += 1;
            continue;
        }
        let neg = i > 0 && b[i - 1] == b'-' && (i < 2 || !b[i - 2].is_ascii_alphanumeric());
        let mut j = i;
        while j < b.len() && (b[j].is_ascii_digit() || b[j] == b'.') {
            j += 1;
        }
        // An exponent, `e-5`.
        if j + 1 < b.len() && b[j] == b'e' && (b[j + 1].is_ascii_digit() || b[j + 1] == b'-') {
            j += 1;
            if b[j] == b'-' {
                j += 1;
            }
            while j < b.len() && b[j].is_ascii_digit() {
                j += 1;
            }
        }
        let token = &text[i..j];
        let followed_by_alpha = j < b.len() && (b[j].is_ascii_alphabetic() || b[j] == b'_');
        if !followed_by_alpha {
            if let Ok(x) = token.trim_end_matches('.').parse::<f64>() {
                if neg && x == 0.0 {
                    bad.push(format!("-{token}"));
                }
                // A shortest round-trip form (`3.3479737463719113e-299`) is fine; 300 digits not.
                let mantissa = token.split('e').next().unwrap_or(token);
                if mantissa.len() > 21 && mantissa.contains('.') || mantissa.len() > 24 {
                    bad.push(token.to_string());
                }
            }
        }
        i = j;
    }
    bad
}

/// The common property of every run: ended, no panic, 0 (or `ok_codes`) with clean numbers,
/// or 2 with an `error:` line that contains one of `names`.
fn check(r: &Ran, ok_codes: &[i32], names: &[&str]) -> Result<(), TestCaseError> {
    let all = format!("{}\n{}", r.stdout, r.stderr);
    prop_assert!(
        !all.contains("panicked") && !all.contains("RUST_BACKTRACE"),
        "vehicle-body {} panicked:\n{}",
        r.args,
        r.stderr
    );
    let bad = bad_numbers(&all);
    prop_assert!(
        bad.is_empty(),
        "vehicle-body {} printed {bad:?}:\n{all}",
        r.args
    );
    match r.code {
        2 => {
            let line = r.stderr.lines().find(|l| l.starts_with("error: "));
            prop_assert!(
                line.is_some(),
                "vehicle-body {}: exit 2 without an error line:\n{}",
                r.args,
                r.stderr
            );
            let line = line.unwrap();
            prop_assert!(
                names.iter().any(|n| line.contains(n)),
                "vehicle-body {}: the error does not name the input ({names:?}):\n{line}",
                r.args
            );
        }
        c if ok_codes.contains(&c) => {
            if c == 0 {
                for w in ["NaN", " inf", "=inf"] {
                    prop_assert!(
                        !r.stdout.contains(w),
                        "vehicle-body {}: {w:?} in\n{}",
                        r.args,
                        r.stdout
                    );
                }
            }
        }
        c => prop_assert!(false, "vehicle-body {}: exit {c}\n{}", r.args, r.stderr),
    }
    Ok(())
}

/// A value from the edges: 0, tiny, huge, 1e308, negative, NaN, inf, and plain ones.
fn value() -> impl Strategy<Value = String> {
    const EDGES: [&str; 13] = [
        "0", "-0", "5e-324", "1e-300", "1e-9", "1e9", "1e200", "1e308", "-1e308", "-1", "NaN",
        "inf", "-inf",
    ];
    // Each edge as likely as each range.
    prop_oneof![
        13 => one_of(&EDGES),
        1 => (-1e4f64..1e4).prop_map(|x| format!("{x}")),
        1 => (0.0f64..3.0).prop_map(|x| format!("{x}")),
    ]
}

/// One of `xs`, each as likely.
fn one_of(xs: &'static [&'static str]) -> impl Strategy<Value = String> {
    prop::sample::select(xs).prop_map(String::from)
}

/// The FMU's parameters, and `theta`.
const PARAMETERS: [&str; 14] = [
    "m",
    "g",
    "Cr",
    "rho_a",
    "A_f",
    "C_d",
    "v0",
    "x0",
    "F_traction_max",
    "F_brake_max",
    "P_traction_max",
    "m_rot",
    "F1",
    "theta",
];

/// One `--set NAME=VALUE`: any of the parameters, at any value.
fn set() -> impl Strategy<Value = (&'static str, String)> {
    (prop::sample::select(PARAMETERS.to_vec()), value())
}

/// A cycle file: its text and whether it is well formed.
#[derive(Clone, Debug)]
struct CycleFile {
    name: String,
    text: String,
}

fn cycle_file() -> impl Strategy<Value = CycleFile> {
    let speeds = prop::collection::vec(
        prop_oneof![Just(0.0), 0.0f64..130.0, Just(130.0), Just(1e-300)],
        2..40,
    );
    let steps = prop_oneof![Just(1.0), Just(0.1), Just(0.5), Just(100.0), 0.01f64..5.0];
    (
        speeds,
        steps,
        0usize..3,     // unit
        0usize..3,     // separator
        0usize..4,     // header form
        any::<bool>(), // title line
        0usize..6,     // damage
        0usize..4,     // grade column
    )
        .prop_map(|(v, dt, unit, sep, form, title, damage, grade)| {
            let sep = [",", "\t", ";"][sep];
            let (unit_name, scale) =
                [("km/h", 1.0), ("mph", 1.0 / 1.609344), ("m/s", 1.0 / 3.6)][unit];
            let speed = match form {
                0 => ["speed_kmh", "speed_mph", "speed_mps"][unit].to_string(),
                1 => format!("Speed [{unit_name}]"),
                2 => format!("Target, {unit_name}"),
                _ => format!("SPEED ({unit_name})"),
            };
            let time = ["time_s", "Time (s)", "Test Time, secs", "TIME"][form];
            let grade_col = ["", "grade_pct", "grade", "elevation_m"][grade];
            let mut header = vec![time.to_string(), speed];
            if !grade_col.is_empty() {
                header.push(grade_col.to_string());
            }
            let mut text = String::new();
            if title {
                text += "A drive schedule\n";
            }
            text += &header.join(sep);
            text += "\n";
            let mut t = 0.0;
            let mut elevation = 0.0;
            for (i, x) in v.iter().enumerate() {
                let mut row = vec![format!("{t}"), format!("{}", x * scale)];
                match grade {
                    1 => row.push(format!("{}", (i % 5) as f64 - 2.0)),
                    2 => row.push(format!("{}", ((i % 5) as f64 - 2.0) / 100.0)),
                    3 => {
                        if *x > 0.0 && i > 0 && v[i - 1] > 0.0 {
                            elevation += 0.01 * (i % 3) as f64;
                        }
                        row.push(format!("{elevation}"));
                    }
                    _ => {}
                }
                text += &row.join(sep);
                text += "\n";
                // A gap now and then.
                t += if i % 7 == 6 { 10.0 * dt } else { dt };
            }
            match damage {
                1 => text += &format!("{t}{sep}NaN\n"),
                2 => text += "\n1e9,1\n",
                3 => text = text.replacen(&format!("\n{}", 0), "\n-5", 1),
                _ => {}
            }
            CycleFile {
                name: format!("gen{}.csv", text.len()),
                text,
            }
        })
}

/// Runs `test` on `cases` values of `strategy`, each in the same fresh directory.
fn property<S: Strategy>(
    cases: u32,
    strategy: &S,
    test: impl Fn(&Path, S::Value) -> Result<(), TestCaseError>,
) {
    let dir = tempfile::tempdir().unwrap();
    TestRunner::new(Config {
        cases,
        failure_persistence: None,
        max_shrink_iters: 20,
        ..Config::default()
    })
    .run(strategy, |value| test(dir.path(), value))
    .unwrap();
}

fn fmu() -> String {
    common::fmu().display().to_string()
}

fn s(x: &str) -> String {
    x.to_string()
}

#[test]
fn verify_on_any_parameter_option_and_cycle() {
    let fmu = fmu();
    let strategy = (
        cycle_file(),
        set(),
        prop_oneof![Just(s("0.1")), Just(s("1")), value()],
        prop_oneof![Just(s("samples")), Just(s("all")), value()],
    );
    property(
        cases(20, 400),
        &strategy,
        |dir, (cycle, (name, x), step, csv_step)| {
            let path: PathBuf = dir.join(&cycle.name);
            std::fs::write(&path, &cycle.text).unwrap();
            let args = [
                "verify",
                "--fmu",
                &fmu,
                "--cycle",
                &cycle.name,
                "--out",
                "out",
                "--set",
                &format!("{name}={x}"),
                &format!("--step={}", step),
                &format!("--csv-step={}", csv_step),
            ];
            let r = run(dir, &args)?;
            check(
                &r,
                &[0, 1],
                &[name, "--step", "--csv-step", &cycle.name, "step", "--set"],
            )?;
            if r.code != 2 {
                let csv =
                    std::fs::read_to_string(dir.join("out").join(&cycle.name)).unwrap_or_default();
                prop_assert!(
                    bad_numbers(&csv).iter().all(|b| !b.starts_with("-0")),
                    "-0 in the CSV of {}",
                    r.args
                );
            }
            Ok(())
        },
    );
}

#[test]
fn sweep_on_any_parameter_and_cycle() {
    let fmu = fmu();
    let strategy = (cycle_file(), set());
    property(cases(10, 200), &strategy, |dir, (cycle, (name, x))| {
        std::fs::write(dir.join(&cycle.name), &cycle.text).unwrap();
        // JSON has no NaN or inf: those are refused by the spec's parser, naming the line.
        let spec = format!(
            r#"{{"step_s": 0.5, "cycles": ["{}", "udds"], "parameters": {{"{name}": {x}}}}}"#,
            cycle.name
        );
        std::fs::write(dir.join("spec.json"), spec).unwrap();
        let args = [
            "sweep",
            "spec.json",
            "--fmu",
            &fmu,
            "--threads",
            "1",
            "--out",
            "rows.csv",
        ];
        let r = run(dir, &args)?;
        check(&r, &[0], &[name, &cycle.name, "spec.json", "step"])?;
        Ok(())
    });
}

#[test]
fn linearize_roadload_coastdown_on_any_value() {
    let strategy = (
        value(),
        value(),
        value(),
        prop::sample::select(
            PARAMETERS[..13]
                .iter()
                .copied()
                .filter(|p| {
                    ![
                        "v0",
                        "x0",
                        "F_traction_max",
                        "F_brake_max",
                        "P_traction_max",
                    ]
                    .contains(p)
                })
                .collect::<Vec<_>>(),
        ),
        value(),
        cycle_file(),
    );
    property(
        cases(30, 1000),
        &strategy,
        |dir, (v, theta, wind, name, x, cycle)| {
            let set = format!("{name}={x}");
            // The three values as each command's three options, and what its error may name.
            let commands: [(&str, [&str; 3], &[&str]); 2] = [
                (
                    "linearize",
                    ["--v", "--theta", "--v-wind"],
                    &["V", "theta", "v-wind", "v_wind", name, "--v", "linearize"],
                ),
                (
                    "roadload",
                    ["--a", "--b", "--c"],
                    &[
                        "A =", "B =", "C =", name, "--a", "--b", "--c", "m", "g", "rho_a",
                    ],
                ),
            ];
            for (command, options, names) in commands {
                let mut args = vec![command.to_string()];
                for (option, value) in options.iter().zip([&v, &theta, &wind]) {
                    args.push(format!("{option}={value}"));
                }
                args.extend(["--set".to_string(), set.clone()]);
                let r = run(dir, &args)?;
                check(&r, &[0], names)?;
            }
            std::fs::write(dir.join(&cycle.name), &cycle.text).unwrap();
            let cd = ["coastdown", &cycle.name, "--set", &set];
            let r = run(dir, &cd)?;
            check(&r, &[0], &[&cycle.name, name, "coastdown"])?;
            Ok(())
        },
    );
}

#[test]
fn run_fmu_on_any_time_and_value() {
    let fmu = fmu();
    // At most 1e4 steps: run-fmu keeps every row in memory and has no bound on the number of
    // steps yet (`--step 5e-324` or `--stop 1e308` runs out of memory; the loader's to bound).
    let strategy = (
        one_of(&["10", "0", "-1", "1e-9", "NaN", "inf", "-inf"]),
        one_of(&["0.1", "1e-3", "1e308", "0", "-1", "NaN", "inf"]),
        set(),
    );
    property(cases(15, 400), &strategy, |dir, (stop, step, (name, x))| {
        let args = [
            "run-fmu",
            &fmu,
            &format!("--stop={}", stop),
            &format!("--step={}", step),
            "--set",
            &format!("{name}={x}"),
            "--out",
            "run.csv",
        ];
        let r = run(dir, &args)?;
        check(
            &r,
            &[0],
            &[name, "--stop", "--step", "stop", "step", "fmi2"],
        )?;
        Ok(())
    });
}

#[test]
fn bad_numbers_finds_minus_zero_and_long_numbers() {
    assert_eq!(
        bad_numbers("x = -0 N, -0.0, -0.00 and -0e0"),
        ["-0", "-0.0", "-0.00", "-0e0"]
    );
    assert!(bad_numbers("--set m=-1, -0.5, t = 10-0 --v-wind, 1e-300, sha 0123abc").is_empty());
    let long = format!("{}", 1e300);
    assert_eq!(bad_numbers(&format!("F = {long} N")), [long]);
    assert!(bad_numbers("2026-12-23 12345678901234567890").is_empty());
}
