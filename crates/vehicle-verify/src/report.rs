//! The outputs of `verify`: the terminal table, and in the output directory per cycle a CSV time
//! series and a PNG, `report.md` and `summary.json`.

use std::fmt::Write as _;
use std::io::{BufWriter, Write};
use std::path::Path;
use std::time::Instant;

use crate::demand;
use drive_cycles::Cycle;
use vehicle_physics::Params;

use super::driver::{Binding, DriverConfig};
use super::{CycleResult, Outcome, VerifyError, plot, summary_json};

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> VerifyError + '_ {
    move |source| VerifyError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// `x` to `d` decimals, without a sign on a value that rounds to zero (no `-0.000`).
fn fixed(x: f64, d: usize) -> String {
    let s = format!("{x:.d$}");
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_string()
    } else {
        s
    }
}

/// A small non-negative error: 4 decimals, or 2 significant digits below 0.001 (`3.1e-5`).
fn small(x: f64) -> String {
    if x == 0.0 || x.is_nan() || x.abs() >= 1e-3 {
        format!("{x:.4}")
    } else {
        format!("{x:.1e}")
    }
}

/// `+201.3` / `-12.0`.
/// The paper's Table 2 traction and brake for `r`'s cycle and our differences to them, as
/// table cells (`-` for a cycle the paper does not have).
fn paper_columns(r: &CycleResult) -> (String, String, String, String) {
    let d = &r.demand;
    match r.paper {
        Some(p) => (
            format!("{:.0}", p.max_traction_n),
            signed(d.peak_traction_n - p.max_traction_n),
            format!("{:.0}", p.max_brake_n),
            signed(d.peak_brake_n - p.max_brake_n),
        ),
        None => ("-".into(), "-".into(), "-".into(), "-".into()),
    }
}

fn signed(x: f64) -> String {
    format!("{x:+.1}")
}

/// Seconds with the decimals they need (`455`, `12.34`).
fn fmt_t(t: f64) -> String {
    if (t - t.round()).abs() < 1e-6 {
        format!("{t:.0}")
    } else {
        format!("{t:.2}")
    }
}

/// The CSV header of the per-cycle time series.
pub const CSV_HEADER: &str = "time_s,v_cycle_mps,v_mps,a_mps2,F_traction_N,F_brake_N,F_aero_N,\
F_roll_N,F_slope_N,P_traction_W,F_request_N,F_feedforward_N,binding";

/// Writes `r`'s closed-loop trace as CSV: one row per communication point; the forces are those
/// applied over the step that starts there (the FMU's outputs after the driver set its inputs).
pub fn write_csv(r: &CycleResult, path: &Path) -> Result<(), VerifyError> {
    let file = std::fs::File::create(path).map_err(io_err(path))?;
    let mut w = BufWriter::with_capacity(1 << 20, file);
    let tr = &r.trace;
    let mut write = || -> std::io::Result<()> {
        writeln!(w, "{CSV_HEADER}")?;
        for i in 0..tr.len() {
            let (o, c) = (&tr.out[i], &tr.cmd[i]);
            writeln!(
                w,
                "{},{},{},{},{},{},{},{},{},{},{},{},{}",
                tr.t[i],
                tr.v_cycle[i],
                o.v,
                o.a,
                o.f_traction,
                o.f_brake,
                o.f_aero,
                o.f_roll,
                o.f_slope,
                o.p_traction,
                c.f_request,
                c.f_feedforward,
                c.binding.name()
            )?;
        }
        w.flush()
    };
    write().map_err(io_err(path))
}

/// Writes every output of `o` into `o.out`, fills `o.written` and the runtimes.
pub fn write_all(o: &mut Outcome, started: Instant) -> Result<(), VerifyError> {
    let dir = o.out.clone();
    std::fs::create_dir_all(&dir).map_err(io_err(&dir))?;
    let (ft, fb) = (
        o.resolved.limits.f_traction_max,
        o.resolved.limits.f_brake_max,
    );
    let mut written = Vec::new();
    for r in &o.cycles {
        let csv = dir.join(format!("{}.csv", r.key));
        write_csv(r, &csv)?;
        written.push(csv);
        let png = dir.join(format!("{}.png", r.key));
        plot::draw(r, ft, fb, &png)?;
        written.push(png);
    }
    // The runtime reported is up to here; writing the two text files takes microseconds.
    o.runtime_s = started.elapsed().as_secs_f64();
    let md = dir.join("report.md");
    std::fs::write(&md, markdown(o)).map_err(io_err(&md))?;
    written.push(md);
    let json = dir.join("summary.json");
    let mut text = serde_json::to_string_pretty(&summary_json(o)).expect("JSON of plain data");
    text.push('\n');
    std::fs::write(&json, text).map_err(io_err(&json))?;
    written.push(json);
    o.written = written;
    Ok(())
}

fn sets_line(o: &Outcome) -> String {
    if o.resolved.sets.is_empty() {
        "defaults (Cr = 0.013, see the README)".into()
    } else {
        o.resolved
            .sets
            .iter()
            .map(|(n, v)| format!("{n} = {v}"))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

fn binding_line(r: &CycleResult) -> String {
    let b = &r.closed_loop.binding;
    format!("{:.2} / {:.2} / {:.2}", b.traction_s, b.power_s, b.brake_s)
}

/// What the closed loop did at the demand's traction peak, in one sentence.
pub fn peak_sentence(r: &CycleResult) -> String {
    let p = &r.at_demand_peak;
    let binding = if p.episodes.is_empty() {
        "no limit was binding".to_string()
    } else {
        p.episodes
            .iter()
            .map(|e| {
                format!(
                    "the {} limit was binding for {:.2} s (t = {}–{} s, the request up to {:.1} N beyond it)",
                    e.limit.name(),
                    e.end_s - e.start_s,
                    fmt_t(e.start_s),
                    fmt_t(e.end_s),
                    e.max_excess_n
                )
            })
            .collect::<Vec<_>>()
            .join("; ")
    };
    format!(
        "at the demand's traction peak (t = {} s) the closed loop applied up to {:.1} N (±2 s): {binding}; \
         within ±5 s the speed error stayed ≤ {} km/h and the EPA margin ≥ {:.2} km/h ({})",
        fmt_t(p.t_s),
        p.applied_traction_n,
        small(p.max_error_kmh),
        p.min_epa_margin_kmh,
        if p.min_epa_margin_kmh >= 0.0 {
            "inside the tolerance"
        } else {
            "OUTSIDE the tolerance"
        }
    )
}

/// The table printed on the terminal.
pub fn terminal(o: &Outcome) -> String {
    let mut s = String::new();
    let l = o.resolved.limits;
    let _ = writeln!(s, "FMU {} ({})", o.fmu.display(), o.packaging_line());
    let _ = writeln!(s, "parameters: {}", sets_line(o));
    let _ = writeln!(
        s,
        "\nDemand: the force the cycle needs (paper's Fig. 8 method, exact over the cycle's interpolant) vs the paper's Table 2"
    );
    let _ = writeln!(
        s,
        "{:<12} {:>11} {:>7} {:>8} {:>8}   {:>9} {:>7} {:>8} {:>8}   {:>9} {:>7}",
        "cycle",
        "traction N",
        "at t s",
        "Table 2",
        "diff",
        "brake N",
        "at t s",
        "Table 2",
        "diff",
        "power kW",
        "at t s"
    );
    for r in &o.cycles {
        let d = &r.demand;
        let (pt, dt, pb, db) = paper_columns(r);
        let _ = writeln!(
            s,
            "{:<12} {:>11.1} {:>7} {:>8} {:>8}   {:>9.1} {:>7} {:>8} {:>8}   {:>9.2} {:>7}",
            r.key,
            d.peak_traction_n,
            fmt_t(d.peak_traction_t_s),
            pt,
            dt,
            d.peak_brake_n,
            fmt_t(d.peak_brake_t_s),
            pb,
            db,
            d.peak_power_w / 1e3,
            fmt_t(d.peak_power_t_s)
        );
    }
    let _ = writeln!(
        s,
        "{:<12} {:>11.1} {:>7} {:>8} {:>8}   {:>9.1} {:>7} {:>8} {:>8}   {:>9.2}",
        "limit",
        l.f_traction_max,
        "",
        "",
        "",
        l.f_brake_max,
        "",
        "",
        "",
        l.p_traction_max / 1e3
    );
    let _ = writeln!(
        s,
        "\nClosed loop: feedforward + PI driver through the FMU, communication step {} s",
        o.step_s
    );
    let _ = writeln!(
        s,
        "{:<12} {:>8} {:>8} {:>8} {:>5} {:>7}  {:>7} {:>7} {:>7} {:>7}  {:>8} {:>8}  limit binding, s",
        "cycle",
        "RMS err",
        "max err",
        "at t s",
        "EPA",
        "EPA",
        "IWR",
        "ASCR",
        "EER",
        "RMSSE",
        "traction",
        "brake",
    );
    let _ = writeln!(
        s,
        "{:<12} {:>8} {:>8} {:>8} {:>5} {:>7}  {:>7} {:>7} {:>7} {:>7}  {:>8} {:>8}  traction / power / brake",
        "", "km/h", "km/h", "", "viol.", "time s", "%", "%", "%", "km/h", "peak N", "peak N",
    );
    for r in &o.cycles {
        let c = &r.closed_loop;
        let j = &c.j2951;
        let _ = writeln!(
            s,
            "{:<12} {:>8} {:>8} {:>8} {:>5} {:>7.2}  {:>7} {:>7} {:>7} {:>7}  {:>8.1} {:>8.1}  {}",
            r.key,
            small(c.rms_error_kmh),
            small(c.max_error_kmh),
            fmt_t(c.max_error_t_s),
            c.epa.violations.len(),
            c.epa.total_time_s,
            fixed(j.iwr_pct, 3),
            fixed(j.ascr_pct, 3),
            fixed(j.eer_pct, 3),
            small(j.rmsse_kmh()),
            c.peak_traction_n,
            c.peak_brake_n,
            binding_line(r)
        );
    }
    let _ = writeln!(
        s,
        "\nVerdicts (fail: a demand peak above its limit, or any EPA violation)"
    );
    for r in &o.cycles {
        if r.pass {
            let _ = writeln!(s, "{:<12} pass", r.key);
        } else {
            let _ = writeln!(s, "{:<12} FAIL: {}", r.key, r.reasons.join("; "));
        }
        if !r.demand_verdict.pass {
            let _ = writeln!(s, "{:<12}   {}", "", peak_sentence(r));
        }
    }
    let _ = writeln!(
        s,
        "\n{} cycle{} in {:.2} s (closed loops {:.2} s); wrote {} files to {}",
        o.cycles.len(),
        if o.cycles.len() == 1 { "" } else { "s" },
        o.runtime_s,
        o.closed_loop_runtime_s,
        o.written.len(),
        o.out.display()
    );
    s
}

/// The Cr that would make each demand peak equal Table 2's value. Every moving interval's force
/// contains the same `Cr m g cos θ`, so peak traction is `peak(Cr = 0) + Cr m g cos θ` and peak
/// brake `peak(Cr = 0) − Cr m g cos θ` (exactly, while positive).
fn cr_for_table2(cycle: &Cycle, p: &Params, theta: f64, row: &demand::PaperRow) -> (f64, f64) {
    let p0 = Params { cr: 0.0, ..*p };
    let s = demand::summarize(cycle, &p0, theta);
    let mg = p.m * p.g * theta.cos();
    (
        (row.max_traction_n - s.peak_traction_n) / mg,
        (s.peak_brake_n - row.max_brake_n) / mg,
    )
}

fn cr_cell(cr: f64) -> String {
    if cr < 0.0 {
        format!("{cr:.4}, negative: none")
    } else {
        format!("{cr:.4}")
    }
}

fn time_share(cycle: &Cycle, lo: f64, hi: f64) -> f64 {
    // Share of the interpolant's time with lo ≤ v ≤ hi (m/s), at 10 Hz.
    let n = ((cycle.end_s() - cycle.start_s()) * 10.0) as usize;
    let inside = (0..n)
        .filter(|&i| {
            let v = cycle.speed_at(cycle.start_s() + (i as f64 + 0.5) * 0.1);
            v >= lo && v <= hi
        })
        .count();
    inside as f64 / n as f64
}

/// `report.md`.
pub fn markdown(o: &Outcome) -> String {
    let mut s = String::new();
    let p = o.resolved.params;
    let l = o.resolved.limits;
    let theta = o.resolved.theta;
    let w = &mut s;
    let _ = writeln!(w, "# VehicleBody: drive-cycle verification\n");
    let _ = writeln!(
        w,
        "Produced by `vehicle-body verify` with the FMU `{}` ({}), communication step {} s, \
         parameters: {}. The whole run took {:.2} s, of which the closed loops {:.2} s.\n",
        o.fmu.display(),
        o.packaging_line(),
        o.step_s,
        sets_line(o),
        o.runtime_s,
        o.closed_loop_runtime_s
    );
    let _ = writeln!(
        w,
        "Parameters as the FMU holds them (read back after `--set`):\n"
    );
    let _ = writeln!(w, "| parameter | value |\n|---|---|");
    for (n, v) in &o.resolved.values {
        let _ = writeln!(w, "| `{n}` | {v} |");
    }
    let _ = writeln!(w, "\n## Verdicts\n");
    let _ = writeln!(
        w,
        "A cycle fails if a demand peak exceeds its measured limit (traction {:.0} N, brake {:.0} N, \
         power {:.1} kW) or if the FMU, driven in closed loop, leaves the EPA speed tolerance \
         (±2 mph within ±1 s) at any communication point. No tolerance is added to the limits.\n",
        l.f_traction_max,
        l.f_brake_max,
        l.p_traction_max / 1e3
    );
    let _ = writeln!(w, "| cycle | verdict | reasons |\n|---|---|---|");
    for r in &o.cycles {
        let _ = writeln!(
            w,
            "| {} | **{}** | {} |",
            r.key,
            if r.pass { "pass" } else { "FAIL" },
            if r.reasons.is_empty() {
                "-".to_string()
            } else {
                r.reasons.join("<br>")
            }
        );
    }

    let _ = writeln!(w, "\n## Demand beside the paper's Table 2\n");
    let _ = writeln!(
        w,
        "The paper's method (its Fig. 8): the cycle's speed is differentiated and Eq. 1 solved for \
         the force, `F = m a + Cr m g cos θ + m g sin θ + ½ ρ_a C_d A_f v²`; positive is traction, \
         negative braking. Here the cycle is read as its linear interpolant and the peaks are \
         exact over it (both one-sided limits at every sample, see `src/demand.rs`).\n"
    );
    let _ = writeln!(
        w,
        "| cycle | peak traction N (t) | Table 2 | difference | peak brake N (t) | Table 2 | difference | peak power kW (t) |\n|---|---|---|---|---|---|---|---|"
    );
    for r in &o.cycles {
        let d = &r.demand;
        let (pt, dt, pb, db) = paper_columns(r);
        let _ = writeln!(
            w,
            "| {} | {:.1} ({} s) | {} | {} | {:.1} ({} s) | {} | {} | {:.2} ({} s) |",
            r.key,
            d.peak_traction_n,
            fmt_t(d.peak_traction_t_s),
            pt,
            dt,
            d.peak_brake_n,
            fmt_t(d.peak_brake_t_s),
            pb,
            db,
            d.peak_power_w / 1e3,
            fmt_t(d.peak_power_t_s)
        );
    }
    let _ = writeln!(
        w,
        "| limit | {:.1} | | | {:.1} | | | {:.2} |",
        l.f_traction_max,
        l.f_brake_max,
        l.p_traction_max / 1e3
    );

    let _ = writeln!(w, "\n## Closed loop through the FMU\n");
    let cfg = DriverConfig::for_mass_and_step(p.m, o.step_s);
    let _ = writeln!(
        w,
        "The paper never drives the model forward. Here a driver (`src/verify/driver.rs`) drives \
         the FMU through our loader at a {} s communication step: feedforward from the demand \
         model over the coming step plus PI on the speed error (Kp = {:.0} N/(m/s), Ki = {:.0} \
         N/m, conditional-integration anti-windup), traction limited to min(F_traction_max, \
         P_traction_max / v), braking to F_brake_max.\n",
        o.step_s, cfg.kp, cfg.ki
    );
    let _ = writeln!(
        w,
        "| cycle | RMS error km/h | max error km/h (t) | EPA violations | EPA violation time s | min EPA margin km/h | IWR % | ASCR % | EER % | RMSSE km/h | peak traction N (t) | peak brake N (t) | binding s: traction / power / brake |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for r in &o.cycles {
        let c = &r.closed_loop;
        let j = &c.j2951;
        let _ = writeln!(
            w,
            "| {} | {} | {} ({} s) | {} | {:.2} | {:.2} | {} | {} | {} | {} | {:.1} ({} s) | {:.1} ({} s) | {} |",
            r.key,
            small(c.rms_error_kmh),
            small(c.max_error_kmh),
            fmt_t(c.max_error_t_s),
            c.epa.violations.len(),
            c.epa.total_time_s,
            c.epa.min_margin_mps * 3.6,
            fixed(j.iwr_pct, 3),
            fixed(j.ascr_pct, 3),
            fixed(j.eer_pct, 3),
            small(j.rmsse_kmh()),
            c.peak_traction_n,
            fmt_t(c.peak_traction_t_s),
            c.peak_brake_n,
            fmt_t(c.peak_brake_t_s),
            binding_line(r)
        );
    }
    let _ = writeln!(
        w,
        "\nThe feedforward inverts the same model the FMU integrates, so on the schedule it is the \
         exact force to the step's end and the tracking errors are at rounding level except where \
         a limit binds. The PI is there for what the feedforward does not know (a limit, a wrong \
         parameter): `tests/verify_closed_loop.rs` drives a plant 10 % heavier with 50 % more \
         rolling resistance than the driver assumes and stays inside the EPA tolerance.\n"
    );
    for r in &o.cycles {
        let c = &r.closed_loop;
        let _ = writeln!(
            w,
            "- **{}**: {}. Distance driven {:.4} km (cycle {:.4} km).",
            r.key,
            peak_sentence(r),
            c.distance_m / 1e3,
            c.cycle_distance_m / 1e3
        );
        let eps = &c.binding.episodes;
        if !eps.is_empty() {
            let shown: Vec<String> = eps
                .iter()
                .take(8)
                .map(|e| {
                    format!(
                        "{} {}–{} s",
                        e.limit.name(),
                        fmt_t(e.start_s),
                        fmt_t(e.end_s)
                    )
                })
                .collect();
            let _ = writeln!(
                w,
                "  Limit binding in {} episode{}: {}{}.",
                eps.len(),
                if eps.len() == 1 { "" } else { "s" },
                shown.join(", "),
                if eps.len() > 8 { ", …" } else { "" }
            );
        }
        if !c.epa.violations.is_empty() {
            let _ = writeln!(
                w,
                "  EPA: {} violation{}, {:.2} s in total; first {}.",
                c.epa.violations.len(),
                if c.epa.violations.len() == 1 { "" } else { "s" },
                c.epa.total_time_s,
                c.epa.violations[0].describe()
            );
        }
    }
    let any_binding = o
        .cycles
        .iter()
        .any(|r| r.trace.cmd.iter().any(|c| c.binding != Binding::None));
    if any_binding {
        let _ = writeln!(
            w,
            "\nWhere a limit binds the car falls behind the schedule for a moment and the PI makes \
             up the lost speed once the limit releases; the driver never exceeds a limit."
        );
    }
    let _ = writeln!(
        w,
        "\nDefinitions. **EPA tolerance** (40 CFR 86.115-78): the speed must lie within [min of \
         the schedule over [t−1 s, t+1 s] − 2 mph, max over the same window + 2 mph], checked at \
         every communication point, strictly (the regulation's allowance for excursions under 2 s \
         is not used). **SAE J2951** (`src/verify/j2951.rs`; the definitions of the standard as implemented in the US EPA's ALPHA model, since the standard itself is not public): both traces at 10 Hz, filtered twice \
         by a 5-point moving average, speeds ≤ 0.03 m/s set to 0; road load A = Cr m g cos θ + m g \
         sin θ = {:.1} N, B = 0, C = ½ ρ_a C_d A_f = {:.4} N/(m/s)², inertia mass m = {:.0} kg. \
         IWR = relative excess of positive inertial work Σ max(m a, 0)·v Δt; ASCR = relative \
         excess of Σ|a| Δt; EER = 1 − (1 + DR)/(1 + ER), with ER the relative excess of the \
         positive tractive energy Σ max(F_RL + m a, 0)·v Δt and DR that of the distance; RMSSE = \
         RMS of the speed difference.",
        super::road_load(&p, theta).a_n,
        p.drag_k(),
        p.m
    );

    let _ = writeln!(w, "\n## Figures\n");
    let _ = writeln!(
        w,
        "Like the paper's Figs. 9 to 11: speed (the cycle and the FMU in closed loop) over force \
         (the demand by the paper's method at the cycle's 1 Hz samples, and the force the closed \
         loop applied), with the measured limits drawn. The time series are in the CSV files.\n"
    );
    for r in &o.cycles {
        let _ = writeln!(
            w,
            "### {}\n\n![{} speed and force]({}.png)\n\nData: [{}.csv]({}.csv)\n",
            r.key, r.key, r.key, r.key, r.key
        );
    }

    let _ = writeln!(w, "## Where the paper cannot be reproduced, and why\n");
    paper_notes(w, &p, theta, l.p_traction_max);
    s
}

fn paper_notes(w: &mut String, p: &Params, theta: f64, p_max: f64) {
    let printed = Params { cr: 0.31, ..*p };
    let f_roll_printed = printed.cr * printed.m * printed.g * theta.cos();
    let udds = Cycle::builtin("udds").expect("built in");
    let hwfet = Cycle::builtin("hwfet").expect("built in");
    let wltc = Cycle::builtin("wltc_class2").expect("built in");
    let s031 = demand::summarize(&udds, &printed, theta);
    let _ = writeln!(
        w,
        "1. **Cr = 0.31 (Table 1) is impossible.** With m = {:.0} kg it gives a rolling \
         resistance of {:.0} N, more than the measured peak traction of 2500 N: the car could not \
         move off, let alone follow a cycle (with it the UDDS demand peaks at {:.0} N, and the \
         closed loop stands still: run `verify --set Cr=0.31`). 0.31 is the drag coefficient's \
         value, probably copied into the wrong row. The FMU defaults to Cr = 0.013.",
        printed.m, f_roll_printed, s031.peak_traction_n
    );
    let mg = p.m * p.g * theta.cos();
    let _ = writeln!(
        w,
        "2. **Table 2 fits no single Cr.** Every moving interval's force contains the same \
         Cr m g cos θ = Cr × {mg:.0} N, so peak traction grows and peak brake shrinks by exactly \
         that: each Table 2 entry fixes one Cr (the other parameters as used here). Allowing for \
         Table 2's rounding to 100 N (±50 N) turns each into an interval:\n"
    );
    let _ = writeln!(
        w,
        "   | cycle | peak traction at Cr = 0 | Cr for Table 2's traction (±50 N) | peak brake at Cr = 0 | Cr for Table 2's brake (±50 N) |\n   |---|---|---|---|---|"
    );
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    let (mut lo_at, mut hi_at) = (String::new(), String::new());
    for c in [&udds, &hwfet, &wltc] {
        let row = demand::paper_table2(c.name()).expect("paper cycle");
        let (ct, cb) = cr_for_table2(c, p, theta, row);
        let s0 = demand::summarize(c, &Params { cr: 0.0, ..*p }, theta);
        let band = 50.0 / mg;
        let _ = writeln!(
            w,
            "   | {} | {:.1} N | {} ({:.4} to {:.4}) | {:.1} N | {} ({:.4} to {:.4}) |",
            c.name(),
            s0.peak_traction_n,
            cr_cell(ct),
            ct - band,
            ct + band,
            s0.peak_brake_n,
            cr_cell(cb),
            cb - band,
            cb + band
        );
        for (x, what) in [(ct, "traction"), (cb, "brake")] {
            if x - band > lo {
                lo = x - band;
                lo_at = format!("{} {what}", c.name());
            }
            if x + band < hi {
                hi = x + band;
                hi_at = format!("{} {what}", c.name());
            }
        }
    }
    let verdict = if lo > hi {
        format!(
            "The intervals do not overlap ({lo_at} needs Cr ≥ {lo:.4}, {hi_at} Cr ≤ {hi:.4}), so \
             no single Cr reproduces Table 2, even with its rounding."
        )
    } else {
        format!("With rounding, Cr between {lo:.4} and {hi:.4} fits every entry.")
    };
    let _ = writeln!(
        w,
        "\n   {verdict} Table 2's values look read off the plots (the prose says \"approximately \
         +2400 N\" for HWFET, the table 2500 N); its UDDS traction, 2300 N, is what the model \
         gives with no rolling resistance at all."
    );
    let u = udds.stats();
    let series = demand::series(&udds, p, theta);
    let sampled_max = series.iter().map(|d| d.f_traction_n).fold(0.0, f64::max);
    let exact = demand::summarize(&udds, p, theta).peak_traction_n;
    let sampling = if (sampled_max - exact).abs() < 0.05 {
        format!(
            "the same {sampled_max:.1} N: the peak is at the end of an accelerating second, where \
             the backward difference sees it too"
        )
    } else {
        format!("{sampled_max:.1} N")
    };
    let _ = writeln!(
        w,
        "3. **UDDS traction at the limit.** With Cr = {:.3} the exact demand peak is {exact:.1} N \
         at t = {} s. Sampled at the cycle's 1 Hz samples with a backward difference (what a \
         Simulink Derivative block on a 1 Hz table outputs) it is {sampling}. It is over the \
         limit by a hair, and reported so; the closed loop above shows what it costs (a fraction \
         of a second on the traction limit, no visible tracking error). The paper's UDDS figures \
         match the data: {:.2} km, {:.0} s, {:.1} km/h mean, {} stops.",
        p.cr,
        fmt_t(demand::summarize(&udds, p, theta).peak_traction_t_s),
        u.distance_km(),
        u.duration_s,
        u.mean_speed_kmh(),
        u.stops
    );
    let h = hwfet.stats();
    let _ = writeln!(
        w,
        "4. **HWFET.** The paper's {:.1} km, {:.0} s, {:.1} km/h mean and 96.5 km/h top speed \
         match the data ({:.2} km/h top). Its \"constant velocity, typically between 10 m/s and \
         20 m/s\" does not: the cycle spends {:.0} % of its time at 10–20 m/s and {:.0} % above \
         20 m/s.",
        h.distance_km(),
        h.duration_s,
        h.mean_speed_kmh(),
        h.max_speed_kmh(),
        100.0 * time_share(&hwfet, 10.0, 20.0),
        100.0 * time_share(&hwfet, 20.0 + 1e-9, f64::INFINITY)
    );
    let ws = wltc.stats();
    let medium = ws.phase("medium").map_or(f64::NAN, |ph| ph.max_speed_kmh());
    let _ = writeln!(
        w,
        "5. **WLTC class 2 prose vs data.** The paper says 23.26 km over 30 minutes at 57.1 km/h \
         mean, with speeds \"up to 20 m/s\". The Class 2 cycle of GTR 15 is {:.2} km over {:.0} s \
         at {:.1} km/h mean, with a top speed of {:.1} km/h ({:.1} m/s) in its extra-high phase; \
         only its low and medium phases stay near 20 m/s (medium phase top {:.1} km/h). 23.26 km \
         is close to the length of the Class 3 cycles (about 23.3 km), and Class 3 is what the \
         car itself would be: GTR 15 puts vehicles above 34 W/kg in Class 3, and even the measured \
         wheel power over the mass, {:.1} kW / {:.0} kg = {:.0} W/kg, is far above (the paper's \
         22–34 W/kg is the Class 2 range). Its Fig. 11 and Table 2 row therefore likely show \
         another cycle or a part of one; this verification uses the regulation's Class 2 data.",
        ws.distance_km(),
        ws.duration_s,
        ws.mean_speed_kmh(),
        ws.max_speed_kmh(),
        ws.max_speed_mps,
        medium,
        p_max / 1e3,
        p.m,
        p_max / p.m
    );
    let _ = writeln!(
        w,
        "6. **Limits as stated.** The measured brake limit is 5850 + 1610 = 7460 N, which the \
         paper later rounds to −7500 N, and its conclusion writes \"± 2500 N for traction\". This \
         verification uses 2500 N, 7460 N and 124.3 hp ≈ 92.5 kW as parameters of the FMU."
    );
    let _ = writeln!(
        w,
        "7. **No closed loop in the paper.** Its Fig. 8 computes the force from the cycle (an \
         inverse model), so its \"plant response in tracking\" tracks nothing: the speed curve in \
         Figs. 9 to 11 is the cycle itself. The closed loop above is what shows that the forward \
         model, within the limits, does follow the cycles."
    );
}
