//! The drive-cycle reader and its statistics.
//!
//! The statistics are checked against `cycles/README.md`, to the digits it prints; every figure
//! asserted here is also looked up in the README's text, so a typo in this file cannot pass.

use std::path::PathBuf;

use drive_cycles::{Cycle, CycleError, Problem, Reading, SpeedUnit, TableProblem};

fn manifest(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// A file of the repository (the shipped cycles are at its top level, `cycles/`).
fn repo(rel: &str) -> PathBuf {
    manifest("../..").join(rel)
}

fn readme() -> String {
    std::fs::read_to_string(repo("cycles/README.md")).unwrap()
}

/// `x` rounds to `printed` at the number of decimals `printed` shows, and `printed` is in the
/// README.
fn assert_printed(what: &str, x: f64, printed: &str, readme: &str) {
    assert!(
        readme.contains(printed),
        "{what}: {printed} is not in cycles/README.md"
    );
    let decimals = printed.split('.').nth(1).map_or(0, str::len);
    let p: f64 = printed.parse().unwrap();
    let half_ulp = 0.5 * 10f64.powi(-(decimals as i32));
    assert!(
        (x - p).abs() <= half_ulp * (1.0 + 1e-9),
        "{what}: {x} does not round to {printed}"
    );
}

struct Row {
    name: &'static str,
    duration_s: &'static str,
    distance_km: &'static str,
    max_kmh: &'static str,
    mean_kmh: &'static str,
    stops: usize,
    samples: usize,
}

/// The README's "Statistics that any correct reading of these files reproduces" table.
const README_TABLE: [Row; 3] = [
    Row {
        name: "udds",
        duration_s: "1369",
        distance_km: "11.9902",
        max_kmh: "91.25",
        mean_kmh: "31.53",
        stops: 17,
        samples: 1370,
    },
    Row {
        name: "hwfet",
        duration_s: "765",
        distance_km: "16.5065",
        max_kmh: "96.40",
        mean_kmh: "77.68",
        stops: 1,
        samples: 766,
    },
    Row {
        name: "wltc_class2",
        duration_s: "1800",
        distance_km: "22.6491",
        max_kmh: "123.10",
        mean_kmh: "45.30",
        stops: 8,
        samples: 1801,
    },
];

#[test]
fn the_three_cycles_reproduce_the_readme_table() {
    let readme = readme();
    for row in &README_TABLE {
        let c = Cycle::builtin(row.name).unwrap();
        let s = c.stats();
        let what = |q: &str| format!("{} {q}", row.name);
        assert_eq!(s.samples, row.samples, "{}", what("rows"));
        assert_printed(&what("duration"), s.duration_s, row.duration_s, &readme);
        assert_printed(&what("distance"), s.distance_km(), row.distance_km, &readme);
        assert_printed(&what("max speed"), s.max_speed_kmh(), row.max_kmh, &readme);
        assert_printed(
            &what("mean speed"),
            s.mean_speed_kmh(),
            row.mean_kmh,
            &readme,
        );
        assert_eq!(s.stops, row.stops, "{}", what("stops"));
    }
    assert!(readme.contains("| stops (transitions v > 0 to v = 0) | 17 | 1 | 8 |"));
}

#[test]
fn the_embedded_cycles_are_the_files_in_cycles() {
    for name in ["udds", "hwfet", "wltc_class2"] {
        let from_file = Cycle::from_csv_path(repo(&format!("cycles/{name}.csv"))).unwrap();
        let builtin = Cycle::builtin(name).unwrap();
        assert_eq!(from_file, builtin, "{name}");
        assert_eq!(builtin.name(), name);
    }
}

#[test]
fn the_published_figures_in_miles_are_borne_out() {
    // README "published" column: 7.45 mi / 10.26 mi, 56.7 / 59.9 mph, 19.6 / 48.3 mph.
    let readme = readme();
    const MILE_M: f64 = 1609.344;
    for (name, miles, max_mph, mean_mph) in [
        ("udds", "7.45", "56.7", "19.6"),
        ("hwfet", "10.26", "59.9", "48.3"),
    ] {
        let s = Cycle::builtin(name).unwrap().stats();
        assert_printed(name, s.distance_m / MILE_M, miles, &readme);
        assert_printed(name, s.max_speed_mps / 0.44704, max_mph, &readme);
        assert_printed(name, s.mean_speed_mps / 0.44704, mean_mph, &readme);
    }
    // WLTC: 81536.9 km/h·s ÷ 3600, the sum of the phase checksums.
    let s = Cycle::builtin("wltc_class2").unwrap().stats();
    assert_printed("wltc km/h·s", s.distance_m * 3.6, "81536.9", &readme);
    let checksum: f64 = s.phases.iter().map(|p| p.checksum_kmh).sum();
    assert_printed("wltc checksum", checksum, "81536.9", &readme);
}

#[test]
fn wltc_phases_reproduce_the_readme() {
    let readme = readme();
    let s = Cycle::builtin("wltc_class2").unwrap().stats();
    // (name, [start, end] s, distance km, max km/h, checksum), from the README.
    let expected = [
        ("low", 0.0, 589.0, "3.1006", "51.4", "11162.2"),
        ("medium", 589.0, 1022.0, "4.7373", "74.7", "17054.3"),
        ("high", 1022.0, 1477.0, "6.7918", "85.2", "24450.6"),
        ("extra_high", 1477.0, 1800.0, "8.0194", "123.1", "28869.8"),
    ];
    assert_eq!(s.phases.len(), 4);
    for (p, (name, start, end, km, vmax, checksum)) in s.phases.iter().zip(expected) {
        assert_eq!(p.name(), name);
        assert!(readme.contains(&format!("[{start},{end}]")), "{name} span");
        assert_eq!(
            (p.start_s, p.end_s, p.stats.duration_s),
            (start, end, end - start)
        );
        assert_printed(name, p.distance_km(), km, &readme);
        assert_printed(name, p.max_speed_kmh(), vmax, &readme);
        assert_printed(name, p.checksum_kmh, checksum, &readme);
    }
    let total: f64 = s.phases.iter().map(|p| p.stats.distance_m).sum();
    assert!((total - s.distance_m).abs() < 1e-6);
    assert_eq!(s.phase("high").unwrap().name(), "high");
}

#[test]
fn moving_time_idle_time_and_accelerations_are_consistent() {
    for c in Cycle::builtins() {
        let s = c.stats();
        let (t, v) = (c.time_s(), c.speed_mps());
        // Independent: idle = time spent in intervals that are zero at both ends.
        let idle: f64 = (1..t.len())
            .filter(|&i| v[i - 1] == 0.0 && v[i] == 0.0)
            .map(|i| t[i] - t[i - 1])
            .sum();
        assert_eq!(s.idle_time_s, idle, "{}", c.name());
        assert_eq!(s.moving_time_s + s.idle_time_s, s.duration_s);
        assert!(s.mean_moving_speed_mps > s.mean_speed_mps);
        let slopes = (1..t.len()).map(|i| (v[i] - v[i - 1]) / (t[i] - t[i - 1]));
        let amax = slopes.clone().fold(f64::MIN, f64::max);
        let amin = slopes.fold(f64::MAX, f64::min);
        assert_eq!(s.max_accel_mps2, amax);
        assert_eq!(s.max_decel_mps2, -amin);
        // 1 Hz schedules: the steepest EPA step is 3.3 mph/s; WLTC class 2: 3.5 km/h/s and −4 km/h/s.
        assert!(s.max_accel_mps2 < 1.5 && s.max_decel_mps2 < 1.5);
    }
    let w = Cycle::builtin("wltc_class2").unwrap().stats();
    assert!(
        (w.max_accel_mps2 - 3.5 / 3.6).abs() < 1e-12,
        "{}",
        w.max_accel_mps2 * 3.6
    );
    assert!(
        (w.max_decel_mps2 - 4.0 / 3.6).abs() < 1e-12,
        "{}",
        w.max_decel_mps2 * 3.6
    );
}

#[test]
fn epa_cycles_read_the_same_from_mph_alone() {
    for name in ["udds", "hwfet"] {
        let text = std::fs::read_to_string(repo(&format!("cycles/{name}.csv"))).unwrap();
        let mph_only: String = text
            .lines()
            .map(|l| {
                let f: Vec<&str> = l.split(',').collect();
                format!("{},{}\n", f[0], f[2])
            })
            .collect();
        let a = Cycle::from_csv_str(name, &mph_only).unwrap();
        let b = Cycle::builtin(name).unwrap();
        assert_eq!(a.source_unit(), SpeedUnit::Mph);
        assert_eq!(b.source_unit(), SpeedUnit::Kmh);
        for (x, y) in a.speed_mps().iter().zip(b.speed_mps()) {
            // kmh is mph × 1.609344 printed to 7 decimals: at most 5e-8 km/h apart.
            assert!((x - y).abs() * 3.6 <= 5.1e-8, "{name}: {x} vs {y}");
        }
        let (sa, sb) = (a.stats(), b.stats());
        assert!((sa.distance_m - sb.distance_m).abs() < 1e-3);
        assert_eq!(sa.stops, sb.stops);
    }
}

#[test]
fn speed_column_preference_is_kmh_then_mps_then_mph() {
    let c = Cycle::from_csv_str(
        "p",
        "time_s,speed_mph,speed_mps,speed_kmh\n0,0,0,0\n1,1,0.44704,1.609344\n",
    )
    .unwrap();
    assert_eq!(c.source_unit(), SpeedUnit::Kmh);
    assert_eq!(c.speed_mps()[1], 1.609344 / 3.6);
    let c = Cycle::from_csv_path(manifest("tests/data/crlf_bom.csv")).unwrap();
    assert_eq!(c.source_unit(), SpeedUnit::Mps);
    assert_eq!(c.name(), "crlf_bom");
    assert_eq!(c.time_s(), &[0.0, 1.0, 2.0]);
    assert_eq!(c.speed_mps(), &[0.0, 0.89408, 0.0]);
}

#[test]
fn phase_of_an_interval_is_that_of_its_end_sample() {
    let c = Cycle::from_csv_str(
        "ph",
        "time_s,speed_mps,phase\n0,0,a\n1,2,a\n2,0,a\n3,4,b\n4,0,b\n5,0,a\n",
    )
    .unwrap();
    let s = c.stats();
    let spans: Vec<_> = s
        .phases
        .iter()
        .map(|p| {
            (
                p.name(),
                p.start_s,
                p.end_s,
                p.stats.distance_m,
                p.stats.max_speed_mps,
            )
        })
        .collect();
    assert_eq!(
        spans,
        [
            ("a", 0.0, 2.0, 2.0, 2.0),
            ("b", 2.0, 4.0, 4.0, 4.0),
            ("a", 4.0, 5.0, 0.0, 0.0)
        ]
    );
    assert_eq!(s.stops, 2);
}

// ---------------------------------------------------------------- malformed files

/// The problem of a text given to `from_csv_str` as `cycles/x.csv`, which must be refused with
/// the full message `says`.
fn refused(text: &str, says: &str) -> Problem {
    match Cycle::from_csv_str("cycles/x.csv", text) {
        Ok(c) => panic!("accepted: {c:?}"),
        Err(e) => {
            assert_eq!(e.to_string(), says, "{text:?}");
            e.problem().cloned().expect("a parse problem")
        }
    }
}

/// [`refused`], and the problem must be `problem`.
fn refused_with(text: &str, says: &str, problem: Problem) {
    assert_eq!(refused(text, says), problem, "{text:?}");
}

#[test]
fn non_numeric_speed_names_file_line_and_value() {
    let e = Cycle::from_csv_path(manifest("tests/data/bad_speed.csv")).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.ends_with("tests/data/bad_speed.csv:17: speed_kmh is \"abc\", not a number"),
        "{msg}"
    );
    assert_eq!(e.line(), Some(17));
    let p = refused(
        "time_s,speed_kmh\n0,0\n1,abc\n",
        "cycles/x.csv:3: speed_kmh is \"abc\", not a number",
    );
    assert!(matches!(
        p,
        Problem::Table(TableProblem::NotANumber { column, .. }) if column == "speed_kmh"
    ));
}

#[test]
fn non_numeric_and_non_finite_time() {
    refused(
        "time_s,speed_kmh\n0,0\n1s,3\n",
        "cycles/x.csv:3: time_s is \"1s\", not a number",
    );
    let p = refused(
        "time_s,speed_kmh\n0,0\ninf,3\n",
        "cycles/x.csv:3: time_s is \"inf\", not a finite number",
    );
    assert!(matches!(
        p,
        Problem::Table(TableProblem::NotFinite { column, .. }) if column == "time_s"
    ));
    refused(
        "time_s,speed_mps\n0,0\n1,NaN\n",
        "cycles/x.csv:3: speed_mps is \"NaN\", not a finite number",
    );
}

#[test]
fn missing_values() {
    refused_with(
        "time_s,speed_kmh\n0,0\n1,\n",
        "cycles/x.csv:3: speed_kmh is missing (empty field)",
        Problem::Table(TableProblem::Missing {
            column: "speed_kmh".into(),
        }),
    );
    refused(
        "time_s,speed_kmh\n0,0\n ,1\n",
        "cycles/x.csv:3: time_s is missing (empty field)",
    );
    refused(
        "time_s,speed_kmh,phase\n0,0,low\n1,1,\n",
        "cycles/x.csv:3: phase is missing (empty field)",
    );
}

#[test]
fn negative_speed() {
    let p = refused(
        "time_s,speed_mph\n0,0\n1,2\n2,-0.5\n",
        "cycles/x.csv:4: speed_mph is -0.5, a negative speed",
    );
    assert!(matches!(p, Problem::NegativeSpeed { .. }));
    // -0 is zero, not negative.
    let c = Cycle::from_csv_str("z", "time_s,speed_kmh\n0,-0\n1,0\n").unwrap();
    assert!(c.speed_mps()[0].is_sign_positive());
}

#[test]
fn time_must_strictly_increase() {
    let e = Cycle::from_csv_path(manifest("tests/data/not_increasing.csv")).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.ends_with(
            "tests/data/not_increasing.csv:5: time_s is 2, not after the previous sample's 2 (time must strictly increase)"
        ),
        "{msg}"
    );
    refused_with(
        "time_s,speed_kmh\n0,0\n2,1\n1.5,0\n",
        "cycles/x.csv:4: time_s is 1.5, not after the previous sample's 2 (time must strictly increase)",
        Problem::TimeNotIncreasing {
            value: 1.5,
            previous: 2.0,
        },
    );
}

#[test]
fn ragged_rows() {
    refused_with(
        "time_s,speed_kmh,speed_mph\n0,0,0\n1,1.609344\n",
        "cycles/x.csv:3: 2 fields, but the header has 3 columns",
        Problem::Table(TableProblem::Ragged {
            expected: 3,
            got: 2,
        }),
    );
    refused(
        "time_s,speed_kmh\n0,0\n1,1,\n",
        "cycles/x.csv:3: 3 fields, but the header has 2 columns",
    );
    // A wrong field count is reported as such, even if a field is also bad.
    refused(
        "time_s,speed_kmh\n0,0\nabc\n",
        "cycles/x.csv:3: 1 field, but the header has 2 columns",
    );
}

#[test]
fn unknown_columns_say_what_exists_and_what_is_accepted() {
    let p = refused(
        "time_s,speed_kmhh\n0,0\n1,1\n",
        "cycles/x.csv:1: unknown column \"speed_kmhh\" (did you mean \"speed_kmh\"?) (columns \
         found: time_s, speed_kmhh; accepted: time, time_s, speed_kmh, speed_mps, speed_mph, phase, grade_pct, grade, \
         elevation_m)",
    );
    assert!(matches!(
        p,
        Problem::Table(TableProblem::UnknownColumns { .. })
    ));
    refused(
        "x,y,phase\n0,0,a\n",
        "cycles/x.csv:1: unknown columns \"x\", \"y\" (columns found: x, y, phase; \
         accepted: time, time_s, speed_kmh, speed_mps, speed_mph, phase, grade_pct, grade, \
         elevation_m)",
    );
    // A quantity without its unit is named, with what to write.
    let p = refused(
        "time_s,v\n0,0\n1,1\n",
        "cycles/x.csv:1: column \"v\" gives no unit: write it in the name (speed_kmh, \
         speed_mph, speed_mps), or in the header as `v [km/h]`",
    );
    assert!(matches!(p, Problem::NoUnit { .. }));
    refused(
        "time_s,speed (ft/s)\n0,0\n1,1\n",
        "cycles/x.csv:1: column \"speed (ft/s)\": unit \"ft/s\" is not one of km/h, mph, m/s",
    );
}

/// EPA's text schedules as published: a title line, then `Test Time, secs<TAB>Target, mph`,
/// tab-separated (here UDDS, written from cycles/udds.csv's speed_mph column, CRLF).
#[test]
fn epa_text_schedule_reads_as_the_builtin() {
    let epa = Cycle::from_csv_path(manifest("tests/data/uddscol.txt")).unwrap();
    let udds = Cycle::builtin("udds").unwrap();
    assert_eq!(epa.name(), "uddscol");
    assert_eq!(epa.title(), Some("EPA Urban Dynamometer Driving Schedule"));
    assert_eq!(epa.source_unit(), SpeedUnit::Mph);
    assert_eq!(epa.time_s(), udds.time_s());
    assert!(epa.same_schedule(&udds));
    assert!(!epa.same_schedule(&Cycle::builtin("hwfet").unwrap()));
    let worst = epa
        .speed_mps()
        .iter()
        .zip(udds.speed_mps())
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-13, "{worst}");
    assert_eq!(epa.stats().stops, udds.stats().stops);
    // UDDS's bags by content, not by name: EPA's file has them, a "udds" holding HWFET not.
    assert_eq!(epa.stats().phases.len(), 2);
    let hwfet_text = std::fs::read_to_string(repo("cycles/hwfet.csv")).unwrap();
    let fake = Cycle::from_csv_str("udds", &hwfet_text).unwrap();
    assert!(fake.stats().phases.is_empty());
    // In km/h, and a data row after the title that is wrong: the file's own line.
    let kmh = "EPA Highway Fuel Economy Test\nTest Time, secs\tTarget, km/h\n0\t0\n1\t3.6\n";
    let c = Cycle::from_csv_str("h", kmh).unwrap();
    assert_eq!(c.speed_mps(), [0.0, 1.0]);
    refused(
        "Title\nTest Time, secs\tTarget, mph\n0\t0\n1\tx\n",
        "cycles/x.csv:4: Target, mph is \"x\", not a number",
    );
    // A title over a header that is not one: both said.
    let p = refused(
        "Some schedule\nTest Time, secs\tTarget\n0\t0\n",
        "cycles/x.csv:2: column \"Target\" gives no unit: write it in the name (speed_kmh, \
         speed_mph, speed_mps), or in the header as `Target [km/h]` (line 1, \"Some \
         schedule\", was taken as a title line)",
    );
    assert!(matches!(p, Problem::AfterTitle { .. }));
}

#[test]
fn tab_and_semicolon_separators_units_in_the_header_any_case() {
    let want = Cycle::from_csv_str("a", "time_s,speed_kmh\n0,0\n1,36\n2,18\n").unwrap();
    for text in [
        "time_s\tspeed_kmh\n0\t0\n1\t36\n2\t18\n",
        "time_s;speed_kmh\n0;0\n1;36\n2;18\n",
        "time_s;speed_kmh\n0;0\n1;36,0\n2;18\n",
        "Time [s],Speed [km/h]\n0,0\n1,36\n2,18\n",
        "TIME_S,SPEED_KMH\n0,0\n1,36\n2,18\n",
        "Time (s);Speed (kph)\n0;0\n1;36\n2;18\n",
        "time,speed (m/s)\n0,0\n1,10\n2,5\n",
        "Time_S,Speed (mph)\n0,0\n1,22.369362920544\n2,11.184681460272\n",
    ] {
        let c = Cycle::from_csv_str("a", text).unwrap_or_else(|e| panic!("{text:?}: {e}"));
        assert_eq!(c.time_s(), want.time_s(), "{text:?}");
        for (a, b) in c.speed_mps().iter().zip(want.speed_mps()) {
            assert!((a - b).abs() < 1e-12, "{text:?}: {a} vs {b}");
        }
    }
    let graded =
        Cycle::from_csv_str("g", "Time (s);Speed (m/s);Grade (%)\n0;0;1\n1;1;1\n").unwrap();
    assert_eq!(graded.road().unwrap().theta_rad()[0], 0.01f64.atan());
    let e = Cycle::from_csv_str(
        "e",
        "time_s\tspeed_mps\tElevation [m]\n0\t1\t0\n1\t1\t0.5\n",
    );
    assert!(e.unwrap().road().is_some());
    // Another separator: said, with what to do.
    let p = refused(
        "time_s speed_kmh\n0 0\n1 1\n",
        "cycles/x.csv:1: the header is one field, \"time_s speed_kmh\": its columns seem to be \
         separated by spaces; the reader takes commas, tabs or semicolons: replace the separator",
    );
    assert!(matches!(p, Problem::Separator { .. }));
}

/// A recorded run (run-fmu's own output: `time`, `v` in m/s and whatever else it recorded).
#[test]
fn a_run_reads_v_and_ignores_other_columns() {
    let dir = std::env::temp_dir().join(format!("cycles-run-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("run.csv");
    std::fs::write(&path, "time,v,x,F_aero\n0,30,0,1\n1,29,29.5,1\n").unwrap();
    let c = Cycle::from_csv_path_reading(&path, Reading::Run).unwrap();
    assert_eq!(c.speed_mps(), [30.0, 29.0]);
    assert!(Cycle::from_csv_path(&path).is_err(), "a cycle has no x");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn missing_columns() {
    refused(
        "speed_kmh,phase\n0,a\n1,a\n",
        "cycles/x.csv:1: no time column: expected time or time_s (columns found: speed_kmh, phase)",
    );
    let p = refused(
        "time_s,phase\n0,a\n1,a\n",
        "cycles/x.csv:1: no speed column (columns found: time_s, phase; \
         accepted speed columns: speed_kmh, speed_mps, speed_mph)",
    );
    assert!(matches!(p, Problem::NoSpeedColumn { .. }));
    refused(
        "time_s,speed_kmh,time_s\n0,0,0\n",
        "cycles/x.csv:1: column \"time_s\" appears more than once",
    );
    // Two names for the time column are one column twice.
    refused(
        "time,speed_kmh,time_s\n0,0,0\n",
        "cycles/x.csv:1: column \"time_s\" appears more than once",
    );
}

#[test]
fn time_may_be_named_time_and_fields_may_be_quoted() {
    let a =
        Cycle::from_csv_str("a", "time,speed_kmh,phase\n0,0,\"low, urban\"\n1,3.6,low\n").unwrap();
    let b = Cycle::from_csv_str("a", "time_s,speed_mps\n0,0\n1,1\n").unwrap();
    assert_eq!(a.time_s(), b.time_s());
    assert_eq!(a.speed_mps(), b.speed_mps());
    assert_eq!(a.phase().unwrap()[0], "low, urban");
    refused(
        "time,speed_kmh\n0,0\n1,x\n",
        "cycles/x.csv:3: speed_kmh is \"x\", not a number",
    );
    refused(
        "time,speed_kmh\n0,0\nnope,1\n",
        "cycles/x.csv:3: time is \"nope\", not a number",
    );
}

#[test]
fn empty_files_and_too_few_rows() {
    for text in ["", "\n\n", "   \r\n"] {
        let p = refused(
            text,
            "cycles/x.csv:1: the file is empty; expected a header line such as `time_s,speed_kmh`",
        );
        assert_eq!(p, Problem::Table(TableProblem::Empty));
    }
    refused(
        "time_s,speed_kmh\n",
        "cycles/x.csv:1: the header is not followed by any data row",
    );
    refused(
        "time_s,speed_kmh\n0,0\n\n",
        "cycles/x.csv:2: only one sample; a cycle needs at least two",
    );
}

#[test]
fn blank_line_between_rows() {
    refused_with(
        "time_s,speed_kmh\n0,0\n\n1,0\n",
        "cycles/x.csv:3: blank line between data rows",
        Problem::Table(TableProblem::BlankLine),
    );
}

#[test]
fn contradicting_speed_columns() {
    // km/h labelled as mph: 50 "mph" next to 50 km/h.
    let p = refused(
        "time_s,speed_kmh,speed_mph\n0,0,0\n1,50,50\n",
        "cycles/x.csv:3: speed_kmh is 50 but speed_mph is 50 (= 80.467 km/h); \
         the speed columns must agree within 0.2 km/h",
    );
    assert!(matches!(p, Problem::SpeedsDisagree { .. }));
    // Independent rounding to 0.1 of both columns is accepted: 31.2 mph = 50.211 km/h.
    assert!(Cycle::from_csv_str("ok", "time_s,speed_kmh,speed_mph\n0,0,0\n1,50.2,31.2\n").is_ok());
}

#[test]
fn unreadable_file() {
    let e = Cycle::from_csv_path("tests/data/no_such_file.csv").unwrap_err();
    assert!(matches!(e, CycleError::Io(_)));
    assert!(
        e.to_string()
            .starts_with("tests/data/no_such_file.csv: cannot read: "),
        "{e}"
    );
}

/// The graded example: HWFET's schedule unchanged, with the synthetic 60 m hill of
/// cycles/hwfet_hill.md (steepest 30 * 2 pi / 4000 = 4.71 %) and the 25 m dip.
#[test]
fn graded_example_is_hwfet_over_the_documented_hill() {
    let hill = Cycle::from_csv_path(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../cycles/hwfet_hill.csv"
    ))
    .unwrap();
    let hwfet = Cycle::builtin("hwfet").unwrap();
    assert_eq!(hill.time_s(), hwfet.time_s());
    assert_eq!(hill.speed_mps(), hwfet.speed_mps());
    let road = hill.road().expect("an elevation column");
    let (lo, hi) = road.extremes();
    let steepest = (30.0 * 2.0 * std::f64::consts::PI / 4000.0_f64).asin();
    assert!((hi - steepest).abs() < 2e-4, "{hi} vs {steepest}");
    assert!((lo + steepest).abs() < 2e-4, "the hill's far side: {lo}");
    // The dip's steepest (2.6 %), between 10 and 13 km.
    let dip = (12.5 * 2.0 * std::f64::consts::PI / 3000.0_f64).asin();
    let dip_min = (10_000..13_000)
        .map(|s| road.theta_at(s as f64))
        .fold(f64::INFINITY, f64::min);
    assert!((dip_min + dip).abs() < 2e-4, "{dip_min} vs {dip}");
    assert_eq!(road.theta_at(1000.0), 0.0, "level before the hill");
    assert!(road.theta_at(4000.0) > 0.04 && road.theta_at(6000.0) < -0.04);
}
