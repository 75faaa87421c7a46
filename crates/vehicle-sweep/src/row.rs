//! One CSV row per run, and the CSV writer.
//!
//! Numbers are written in Rust's shortest round-trip form, so a reader gets back the exact
//! `f64`; an absent value (no energy outputs in the FMU) is an empty field.

use std::io::{self, Write};

use serde::Serialize;
use vehicle_verify::demand::LimitKind;

/// A run's verdict is verify's (one rule, written once in `vehicle_verify::verdict::judge`).
pub use vehicle_verify::verdict::Verdict;

/// What one run gives.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Row {
    /// Index in spec order, from 0.
    pub run: usize,
    /// The cycle's name.
    pub cycle: String,
    /// The seed of the random parameters, if any.
    pub seed: Option<u64>,
    /// The spec's parameters, in spec order.
    pub values: Vec<f64>,
    /// Pass or fail.
    pub verdict: Verdict,
    /// Demand peaks above their limits (findings, not failures).
    pub findings: Vec<LimitKind>,
    /// Exact demand peaks: traction N, brake N, traction power W.
    pub demand_peak: [f64; 3],
    /// Limit minus demand peak, same order and units (negative: over the limit).
    pub margin: [f64; 3],
    /// EPA tolerance violations of the closed loop.
    pub epa_violations: usize,
    /// Their total time, s.
    pub epa_violation_time_s: f64,
    /// Smallest margin to the EPA band, km/h (negative: outside).
    pub epa_min_margin_kmh: f64,
    /// RMS speed error, km/h.
    pub rms_error_kmh: f64,
    /// Largest speed error, km/h.
    pub max_error_kmh: f64,
    /// Largest applied traction N, brake N, traction power W in the closed loop.
    pub applied_peak: [f64; 3],
    /// Time with the traction force, power and brake limits binding, s.
    pub binding_s: [f64; 3],
    /// Distance the FMU drove, m.
    pub distance_m: f64,
    /// `E_traction` and `E_brake` at the cycle's end over the cycle's distance, Wh/km; `None`
    /// when the FMU has no such outputs.
    pub energy_wh_per_km: Option<[f64; 2]>,
}

/// The name of a limit in the `findings` column.
pub fn limit_name(k: LimitKind) -> &'static str {
    match k {
        LimitKind::Traction => "traction",
        LimitKind::Brake => "brake",
        LimitKind::Power => "power",
    }
}

/// The columns after `run,cycle,seed,<parameters>`.
pub const COLUMNS: [&str; 22] = [
    "verdict",
    "findings",
    "demand_peak_traction_N",
    "demand_peak_brake_N",
    "demand_peak_power_W",
    "margin_traction_N",
    "margin_brake_N",
    "margin_power_W",
    "epa_violations",
    "epa_violation_time_s",
    "epa_min_margin_kmh",
    "rms_error_kmh",
    "max_error_kmh",
    "applied_peak_traction_N",
    "applied_peak_brake_N",
    "applied_peak_power_W",
    "binding_traction_s",
    "binding_power_s",
    "binding_brake_s",
    "distance_m",
    "traction_Wh_per_km",
    "brake_Wh_per_km",
];

/// The header line for the spec's parameter names.
pub fn header(parameters: &[String]) -> String {
    let mut h = vec!["run", "cycle", "seed"];
    h.extend(parameters.iter().map(String::as_str));
    h.extend(COLUMNS);
    h.join(",")
}

/// Writes one row (CSV-escaped cycle name), newline-terminated.
pub fn write_row<W: Write>(w: &mut W, r: &Row) -> io::Result<()> {
    write!(w, "{},{},", r.run, csv_field(&r.cycle))?;
    if let Some(s) = r.seed {
        write!(w, "{s}")?;
    }
    for v in &r.values {
        write!(w, ",{v}")?;
    }
    let findings: Vec<&str> = r.findings.iter().map(|&k| limit_name(k)).collect();
    write!(w, ",{},{}", r.verdict.name(), findings.join(";"))?;
    for x in r.demand_peak.iter().chain(&r.margin) {
        write!(w, ",{x}")?;
    }
    write!(
        w,
        ",{},{},{},{},{}",
        r.epa_violations,
        r.epa_violation_time_s,
        r.epa_min_margin_kmh,
        r.rms_error_kmh,
        r.max_error_kmh
    )?;
    for x in r.applied_peak.iter().chain(&r.binding_s) {
        write!(w, ",{x}")?;
    }
    write!(w, ",{}", r.distance_m)?;
    match r.energy_wh_per_km {
        Some([t, b]) => writeln!(w, ",{t},{b}"),
        None => writeln!(w, ",,"),
    }
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_row_has_as_many_fields_as_the_header() {
        let r = Row {
            run: 3,
            cycle: "my, cycle".into(),
            seed: None,
            values: vec![1524.0, 0.013],
            verdict: Verdict::Pass,
            findings: vec![LimitKind::Traction, LimitKind::Power],
            demand_peak: [2501.5, 3000.0, 50_000.0],
            margin: [-1.5, 4460.0, 42_500.0],
            epa_violations: 0,
            epa_violation_time_s: 0.0,
            epa_min_margin_kmh: 2.5,
            rms_error_kmh: 0.1,
            max_error_kmh: 0.4,
            applied_peak: [2500.0, 2900.0, 49_000.0],
            binding_s: [0.5, 0.0, 0.0],
            distance_m: 12_000.0,
            energy_wh_per_km: None,
        };
        let h = header(&["m".into(), "Cr".into()]);
        let mut out = Vec::new();
        write_row(&mut out, &r).unwrap();
        let line = String::from_utf8(out).unwrap();
        assert!(line.starts_with("3,\"my, cycle\",,1524,0.013,pass,traction;power,2501.5,"));
        let fields = line
            .trim_end()
            .replace("\"my, cycle\"", "x")
            .split(',')
            .count();
        assert_eq!(fields, h.split(',').count());
        assert!(line.ends_with(",12000,,\n"), "{line}");
    }
}
