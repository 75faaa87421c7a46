//! The renderings print the outcome's figures and compute none: the energy at the wheels and
//! the cycle statistics in the terminal table and in report.md, read from the [`Outcome`].
//! `Energy::from_outputs` (the one place the ratios are computed) is checked on hand-made sums.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use vehicle_verify::report::{markdown, terminal};
use vehicle_verify::{Energy, Options, Outcome, compute};

/// The VehicleBody FMU, packaged into this test build's temporary directory (never `fmus/`).
fn fmu() -> &'static Path {
    static FMU: OnceLock<PathBuf> = OnceLock::new();
    FMU.get_or_init(|| {
        let src = vehicle_verify::vehicle_body_source().expect("the workspace");
        let host = fmu_package::Platform::host().expect("a platform FMUs can carry");
        let lib = src.build_library(host).expect("build the FMU's library");
        let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("render/VehicleBody.fmu");
        src.write_fmu(&out, &[(host, lib)])
            .expect("package the FMU");
        out
    })
}

fn outcome(cycles: &[&str], sets: &[(&str, &str)]) -> Outcome {
    let opts = Options {
        cycles: cycles.iter().map(|c| c.to_string()).collect(),
        sets: sets
            .iter()
            .map(|(n, v)| (n.to_string(), v.to_string()))
            .collect(),
        step: 0.1,
        fmu: Some(fmu().to_path_buf()),
        ..Options::default()
    };
    compute(&opts, &mut std::io::sink()).expect("verify computes")
}

/// The first line of `text` after `section` that starts with `start` (after leading spaces
/// and `| `).
fn line<'a>(text: &'a str, section: &str, start: &str) -> &'a str {
    let from = text
        .find(section)
        .unwrap_or_else(|| panic!("no {section:?} in\n{text}"));
    text[from..]
        .lines()
        .find(|l| l.trim_start_matches([' ', '|']).starts_with(start))
        .unwrap_or_else(|| panic!("no line starting {start:?} in\n{text}"))
}

/// The cells of a terminal or markdown row after its first.
fn cells(row: &str) -> Vec<String> {
    let parts: Vec<&str> = if row.contains('|') {
        row.split('|')
            .map(str::trim)
            .filter(|c| !c.is_empty())
            .collect()
    } else {
        row.split_whitespace().collect()
    };
    parts[1..].iter().map(|s| s.to_string()).collect()
}

/// The outcome's energy figures in the table's column order, in the units printed (% for
/// the shares).
fn energy_values(e: &Energy) -> [f64; 11] {
    [
        e.traction_kJ,
        e.traction_Wh_per_km,
        e.brake_kJ,
        e.brake_Wh_per_km,
        100.0 * e.regen_share,
        e.aero_kJ,
        100.0 * e.aero_share,
        e.roll_kJ,
        100.0 * e.roll_share,
        e.slope_kJ,
        100.0 * e.slope_share,
    ]
}

/// Each cell is its value to the one decimal printed.
fn assert_cells_are(row: &[String], values: &[f64], context: &str) {
    for (k, (cell, x)) in row.iter().zip(values).enumerate() {
        let printed: f64 = cell
            .parse()
            .unwrap_or_else(|_| panic!("{context}: cell {k} {cell:?} is not a number"));
        assert!(
            (printed - x).abs() <= 0.05 + 1e-9,
            "{context}: cell {k} {cell} for {x}"
        );
    }
}

const E: &str = "Energy at the wheels";
const S: &str = "Cycle statistics";

#[test]
fn energy_and_statistics_are_printed_from_the_outcome() {
    let mut o = outcome(&["udds", "wltc_class2"], &[]);
    let e = o.cycles[0].energy.expect("the FMU has E_* outputs");
    let (term, md) = (terminal(&o, &[]), markdown(&o));
    for text in [&term, &md] {
        let row = cells(line(text, E, "udds "));
        assert_cells_are(&row[..11], &energy_values(&e), text);
        assert!(text.contains("Energy at the wheels"));
        assert!(text.contains("regenerative brake could recover"));
    }
    // Statistics, per cycle and per phase.
    let st = &o.cycles[1].stats;
    for text in [&term, &md] {
        for p in &st.phases {
            let row = cells(line(text, S, &format!("{} ", p.stats.name)));
            assert!(
                row.contains(&format!("{:.3}", p.stats.distance_km())),
                "{}: {row:?}",
                p.stats.name
            );
            assert!(row.contains(&p.stats.stops.to_string()));
        }
    }
    for name in [
        "low ",
        "medium ",
        "high ",
        "extra_high ",
        "bag_1 ",
        "bag_2 ",
    ] {
        line(&term, S, name);
    }
    // Rendered, not recomputed: a changed outcome prints the changed figures.
    let mut fake = e;
    fake.traction_kJ = 1234.5;
    fake.regen_share = 0.4321;
    fake.aero_share = f64::NAN;
    o.cycles[0].energy = Some(fake);
    o.cycles[1].stats.phases[0].stats.distance_m = 9876.5;
    for text in [terminal(&o, &[]), markdown(&o)] {
        let row = cells(line(&text, E, "udds "));
        assert_eq!(row[0], "1234.5");
        assert_eq!(row[4], "43.2");
        assert_eq!(row[6], "-", "an undefined share prints as -");
        assert!(cells(line(&text, S, "low ")).contains(&"9.877".to_string()));
    }
    o.cycles[0].energy = None;
    assert!(terminal(&o, &[]).contains("(the FMU has no E_* outputs)"));
}

#[test]
fn energy_shares_follow_the_fmu_outputs() {
    // traction, brake, aero, roll, slope, linear (F1) in J over 2 km.
    let e = Energy::from_outputs([7200e3, 1800e3, 1500e3, 3000e3, 400e3, 500e3], 2000.0);
    assert_eq!(e.traction_kJ, 7200.0);
    assert_eq!(e.traction_Wh_per_km, 1000.0);
    assert_eq!(e.brake_Wh_per_km, 250.0);
    assert_eq!(e.regen_share, 0.25);
    assert_eq!(e.aero_share, 1500.0 / 7200.0);
    assert_eq!(e.roll_share, 3000.0 / 7200.0);
    assert_eq!(e.slope_share, 400.0 / 7200.0);
    assert_eq!(e.linear_kJ, 500.0);
    assert_eq!(e.linear_share, 500.0 / 7200.0);
    // The linear term is a loss of its own: without it the kinetic energy left would be 500 kJ.
    assert_eq!(e.kinetic_kJ, 0.0);
    // A car that never moved: the ratios are undefined, not infinite or zero.
    let still = Energy::from_outputs([0.0; 6], 0.0);
    for x in [
        still.traction_Wh_per_km,
        still.brake_Wh_per_km,
        still.regen_share,
        still.aero_share,
        still.roll_share,
        still.slope_share,
        still.linear_share,
    ] {
        assert!(x.is_nan());
    }
    assert_eq!(still.kinetic_kJ, 0.0);
}

#[test]
fn a_car_that_cannot_move_prints_dashes_for_its_ratios() {
    let o = outcome(&["hwfet"], &[("Cr", "0.31")]);
    let e = o.cycles[0].energy.expect("E_* outputs");
    assert!(e.regen_share.is_nan(), "{e:?}");
    let row = cells(line(&terminal(&o, &[]), E, "hwfet "));
    assert_eq!(row[1], "-");
    assert_eq!(row[4], "-");
    // And summary.json says null there, as its schema allows.
    let json: serde_json::Value =
        serde_json::from_str(&vehicle_verify::report::summary_json(&o)).unwrap();
    assert_eq!(
        json["cycles"]["hwfet"]["energy"]["regen_share"],
        serde_json::Value::Null
    );
    assert_eq!(
        json["cycles"]["hwfet"]["energy"]["aero_share"],
        serde_json::Value::Null
    );
}

/// A graded cycle's road extremes are in report.md, from the outcome (summary.json's
/// `road_theta_*`); a cycle without a grade column gets no such line.
#[test]
fn report_md_shows_a_graded_roads_extremes() {
    let hill = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cycles/hwfet_hill.csv");
    let o = outcome(&[hill.to_str().unwrap(), "udds"], &[]);
    let md = markdown(&o);
    let graded = &o.cycles[0];
    let (lo, hi) = (
        graded.demand.road_theta_min_rad.expect("a graded cycle"),
        graded.demand.road_theta_max_rad.expect("a graded cycle"),
    );
    assert!(
        lo < 0.0 && hi > 0.0,
        "the hill climbs and descends: {lo} {hi}"
    );
    let row = md
        .lines()
        .find(|l| l.starts_with(&format!("- **{}** runs on a graded road", graded.key)))
        .unwrap_or_else(|| panic!("no road line in\n{md}"));
    for figure in [
        format!("{:.2} %", 100.0 * lo.tan()),
        format!("{hi:.4} rad"),
        format!(
            "{:.1} N and the slope force {:.1} N",
            graded.demand.f_roll_n, graded.demand.f_slope_n
        ),
    ] {
        assert!(row.contains(&figure), "{figure:?} not in {row:?}");
    }
    assert_eq!(o.cycles[1].demand.road_theta_max_rad, None);
    assert_eq!(
        md.matches("runs on a graded road").count(),
        1,
        "only the graded cycle"
    );
}

/// With the linear road-load term (F1 > 0) its energy is a loss of its own: on UDDS, which ends
/// at rest, the balance leaves no kinetic energy (before E_F1 was read, F1's 4.9 MJ at F1 = 30
/// showed up as "kinetic"), and the terminal table has its column.
#[test]
fn the_linear_road_load_term_closes_the_energy_balance() {
    let o = outcome(&["udds"], &[("F1", "30")]);
    let e = o.cycles[0].energy.expect("E_* outputs");
    assert!(e.linear_kJ > 1000.0, "F1 = 30 N s/m over UDDS: {e:?}");
    assert!(
        e.kinetic_kJ.abs() < 1e-9 * e.traction_kJ,
        "the car ends at rest: {e:?}"
    );
    let flat = outcome(&["udds"], &[]).cycles[0].energy.unwrap();
    assert_eq!(flat.linear_kJ, 0.0);
    assert!(terminal(&o, &[]).contains("F1 kJ"));
}
