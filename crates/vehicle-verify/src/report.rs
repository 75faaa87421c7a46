//! The renderings of a computed [`Outcome`]: the terminal table, and in the output directory per
//! cycle a CSV time series and a PNG, `report.md` and `summary.json` (the outcome serialized).
//!
//! Nothing here computes a figure: every number printed is a field of the outcome, so the
//! terminal, the report and `summary.json` cannot disagree.

use std::fmt::Write as _;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use drive_cycles::CycleStats;

pub use crate::numbers::{sig, tidy_numbers};
use crate::rating::rows_for;
use crate::{CsvStep, CycleResult, Energy, Outcome, VerifyError, Written, fmt_t, plot};

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> VerifyError + '_ {
    move |source| VerifyError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// `x` to `d` decimals, without a sign on a value that rounds to zero (no `-0.000`); beyond
/// 1e9 in [`sig`]'s scientific form (not 300 digits), and `-` for NaN (undefined: a car that
/// does not move).
fn fixed(x: f64, d: usize) -> String {
    if x.is_nan() {
        return "-".into();
    }
    if x.abs() >= 1e9 {
        return sig(x);
    }
    let s = format!("{x:.d$}");
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_string()
    } else {
        s
    }
}

/// A small non-negative error: 4 decimals, or 2 significant digits below 0.001 (`3.1e-5`).
fn small(x: f64) -> String {
    if x.is_nan() || x == 0.0 || x.abs() >= 1e-3 {
        fixed(x, 4)
    } else {
        format!("{x:.1e}")
    }
}

/// The paper's Table 2 traction and brake for `r`'s cycle and our differences to them, as
/// table cells (`-` for a cycle the paper does not have).
fn paper_columns(r: &CycleResult) -> (String, String, String, String) {
    match &r.paper_table2 {
        Some(p) => (
            format!("{:.0}", p.row.max_traction_n),
            signed(p.traction_diff_n),
            format!("{:.0}", p.row.max_brake_n),
            signed(p.brake_diff_n),
        ),
        None => ("-".into(), "-".into(), "-".into(), "-".into()),
    }
}

fn signed(x: f64) -> String {
    let s = fixed(x, 1);
    if x > 0.0 && !s.starts_with('+') && s.chars().any(|c| c.is_ascii_digit() && c != '0') {
        format!("+{s}")
    } else {
        s
    }
}

/// A ratio as a percentage to one decimal, `-` where it is undefined (NaN: the car did not move).
fn pct(x: f64) -> String {
    if x.is_finite() {
        fixed(100.0 * x, 1)
    } else {
        "-".into()
    }
}

/// A value to `d` decimals, `-` where it is undefined.
fn num(x: f64, d: usize) -> String {
    if x.is_finite() {
        fixed(x, d)
    } else {
        "-".into()
    }
}

/// The rows of the statistics table for `r`: the whole cycle, then each phase
/// (`udds/bag_1`), with the phase's span.
fn stats_rows(r: &CycleResult) -> Vec<(String, &CycleStats)> {
    let mut rows = vec![(r.key.clone(), &r.stats)];
    for p in &r.stats.phases {
        rows.push((
            format!(
                "  {} {}–{} s",
                p.stats.name,
                fmt_t(p.start_s),
                fmt_t(p.end_s)
            ),
            &p.stats,
        ));
    }
    rows
}

/// The statistics columns' headers, and one row's cells, shared by the terminal and report.md.
const STATS_HEADERS: [&str; 10] = [
    "duration s",
    "distance km",
    "mean km/h",
    "moving mean km/h",
    "max km/h",
    "max accel m/s²",
    "max decel m/s²",
    "stops",
    "idle %",
    "RPA m/s²",
];

fn stats_cells(c: &CycleStats) -> [String; 10] {
    [
        fmt_t(c.duration_s),
        fixed(c.distance_km(), 3),
        fixed(c.mean_speed_kmh(), 1),
        fixed(c.mean_moving_speed_kmh(), 1),
        fixed(c.max_speed_kmh(), 1),
        fixed(c.max_accel_mps2, 2),
        fixed(c.max_decel_mps2, 2),
        c.stops.to_string(),
        fixed(c.idle_share_pct, 1),
        fixed(c.rpa_mps2, 3),
    ]
}

/// The energy columns' headers, and one row's cells (`None`: an FMU without the `E_*` outputs).
const ENERGY_HEADERS: [&str; 14] = [
    "traction kJ",
    "Wh/km",
    "brake kJ",
    "Wh/km",
    "regen %",
    "aero kJ",
    "aero %",
    "roll kJ",
    "roll %",
    "slope kJ",
    "slope %",
    "F1 kJ",
    "F1 %",
    "kinetic kJ",
];

fn energy_cells(e: &Energy) -> [String; 14] {
    [
        fixed(e.traction_kJ, 1),
        num(e.traction_Wh_per_km, 1),
        fixed(e.brake_kJ, 1),
        num(e.brake_Wh_per_km, 1),
        pct(e.regen_share),
        fixed(e.aero_kJ, 1),
        pct(e.aero_share),
        fixed(e.roll_kJ, 1),
        pct(e.roll_share),
        fixed(e.slope_kJ, 1),
        pct(e.slope_share),
        fixed(e.linear_kJ, 1),
        pct(e.linear_share),
        fixed(e.kinetic_kJ, 3),
    ]
}

/// What the energy table means, in a sentence (terminal and report.md).
const ENERGY_NOTE: &str = "the work of each force on the car over the cycle, from the FMU's \
E_traction, E_brake, E_aero, E_roll, E_slope and E_F1 (the road-load term F1 v) at its end; \
Wh/km per km driven; the % columns are shares of the traction work: where it went. The braking energy (regen %) is what a \
regenerative brake could recover at the wheels; what is left is kinetic energy at the end";

/// `cells` right-aligned under `headers`' widths (`first` is the left column, `w0` wide).
fn aligned(first: &str, w0: usize, headers: &[&str], cells: &[String]) -> String {
    let mut line = format!("{first:<w0$}");
    for (h, c) in headers.iter().zip(cells) {
        let width = h.chars().count().max(8);
        let _ = write!(line, " {c:>width$}");
    }
    line
}

/// `headers` right-aligned over their own columns, as [`aligned`] sets the cells under them.
fn aligned_header(first: &str, w0: usize, headers: &[&str]) -> String {
    let cells: Vec<String> = headers.iter().map(|h| h.to_string()).collect();
    aligned(first, w0, headers, &cells)
}

/// A markdown table row; an empty cell is written `| |`.
fn md_row(first: &str, cells: &[String]) -> String {
    let mut row = format!("| {first} |");
    for c in cells {
        if c.is_empty() {
            row.push_str(" |");
        } else {
            let _ = write!(row, " {c} |");
        }
    }
    row
}

/// A markdown table's header and rule.
fn md_header(first: &str, headers: &[&str]) -> String {
    format!(
        "| {first} | {} |\n|---|{}",
        headers.join(" | "),
        "---|".repeat(headers.len())
    )
}

/// Where a column of a per-cycle table stands in report.md.
#[derive(Clone, Copy)]
enum Md {
    /// A column with this header.
    Column(&'static str),
    /// A time, written into the previous cell as `value (t s)`.
    At,
}

/// One column of a table that the terminal and report.md both show from the same cells.
#[derive(Clone, Copy)]
struct Column {
    /// On the terminal: the header lines, the width (0: unpadded), the gap before the column;
    /// `None`: report.md only.
    term: Option<(&'static [&'static str], usize, &'static str)>,
    md: Md,
}

impl Column {
    const fn both(head: &'static [&'static str], width: usize, gap: &'static str, md: Md) -> Self {
        Column {
            term: Some((head, width, gap)),
            md,
        }
    }

    const fn md_only(header: &'static str) -> Self {
        Column {
            term: None,
            md: Md::Column(header),
        }
    }

    const fn md_at() -> Self {
        Column {
            term: None,
            md: Md::At,
        }
    }
}

/// A table's rows: the left column's label and one cell per column (empty: nothing).
type Rows = Vec<(String, Vec<String>)>;

/// The terminal's rendering: the header lines under `first`'s labels (`w0` wide), then each row,
/// right-aligned; trailing empty cells are left out.
fn term_table(s: &mut String, first: &[&str], w0: usize, columns: &[Column], rows: &Rows) {
    let line = |s: &mut String, label: &str, cell: &dyn Fn(usize) -> String| {
        let mut l = format!("{label:<w0$}");
        let last = (0..columns.len())
            .rev()
            .find(|&i| columns[i].term.is_some() && !cell(i).is_empty());
        for (i, c) in columns.iter().enumerate() {
            if let (Some((_, width, gap)), true) = (c.term, Some(i) <= last) {
                let _ = write!(l, "{gap}{:>width$}", cell(i));
            }
        }
        let _ = writeln!(s, "{l}");
    };
    for (k, label) in first.iter().enumerate() {
        line(s, label, &|i| {
            columns[i]
                .term
                .map_or_else(String::new, |(head, _, _)| head[k].to_string())
        });
    }
    for (label, cells) in rows {
        line(s, label, &|i| cells[i].clone());
    }
}

/// report.md's rendering of the same table: a time joins the cell before it.
fn md_table(w: &mut String, first: &str, columns: &[Column], rows: &Rows) {
    let headers: Vec<&str> = columns
        .iter()
        .filter_map(|c| match c.md {
            Md::Column(h) => Some(h),
            Md::At => None,
        })
        .collect();
    let _ = writeln!(w, "{}", md_header(first, &headers));
    for (label, cells) in rows {
        let mut out: Vec<String> = Vec::new();
        for (c, cell) in columns.iter().zip(cells) {
            match c.md {
                Md::Column(_) => out.push(cell.clone()),
                Md::At => {
                    if let (Some(prev), false) = (out.last_mut(), cell.is_empty()) {
                        let _ = write!(prev, " ({cell} s)");
                    }
                }
            }
        }
        let _ = writeln!(w, "{}", md_row(label, &out));
    }
}

/// The demand table's columns: the peaks, the samples, the paper's Table 2 beside them.
const DEMAND_COLUMNS: [Column; 13] = [
    Column::both(&["traction N"], 11, " ", Md::Column("peak traction N (t)")),
    Column::both(&["at t s"], 7, " ", Md::At),
    Column::both(&["sampled"], 9, " ", Md::Column("sampled")),
    Column::both(&["Table 2"], 8, " ", Md::Column("Table 2")),
    Column::both(&["diff"], 8, " ", Md::Column("difference")),
    Column::both(&["brake N"], 9, "   ", Md::Column("peak brake N (t)")),
    Column::both(&["at t s"], 7, " ", Md::At),
    Column::both(&["sampled"], 9, " ", Md::Column("sampled")),
    Column::both(&["Table 2"], 8, " ", Md::Column("Table 2")),
    Column::both(&["diff"], 8, " ", Md::Column("difference")),
    Column::both(&["power kW"], 9, "   ", Md::Column("peak power kW (t)")),
    Column::both(&["at t s"], 7, " ", Md::At),
    Column::md_only("sampled"),
];

/// The demand table's rows: per cycle, then the limits.
fn demand_rows(o: &Outcome) -> Rows {
    let mut rows: Rows = o
        .cycles
        .iter()
        .map(|r| {
            let d = &r.demand;
            let (pt, dt, pb, db) = paper_columns(r);
            let cells = vec![
                fixed(d.peak_traction_n, 1),
                fmt_t(d.peak_traction_t_s),
                fixed(d.peak_traction_sample_n, 1),
                pt,
                dt,
                fixed(d.peak_brake_n, 1),
                fmt_t(d.peak_brake_t_s),
                fixed(d.peak_brake_sample_n, 1),
                pb,
                db,
                fixed(d.peak_power_w / 1e3, 2),
                fmt_t(d.peak_power_t_s),
                fixed(d.peak_power_sample_w / 1e3, 2),
            ];
            (r.key.clone(), cells)
        })
        .collect();
    let l = o.limits;
    let mut limit = vec![String::new(); DEMAND_COLUMNS.len()];
    limit[0] = fixed(l.f_traction_max, 1);
    limit[5] = fixed(l.f_brake_max, 1);
    limit[10] = fixed(l.p_traction_max / 1e3, 2);
    rows.push(("limit".into(), limit));
    rows
}

/// The closed loop's table columns: tracking, EPA, J2951, the peaks, the limits binding.
const CLOSED_LOOP_COLUMNS: [Column; 15] = [
    Column::both(&["RMS err", "km/h"], 8, " ", Md::Column("RMS error km/h")),
    Column::both(
        &["max err", "km/h"],
        8,
        " ",
        Md::Column("max error km/h (t)"),
    ),
    Column::both(&["at t s", ""], 8, " ", Md::At),
    Column::both(&["EPA", "viol."], 5, " ", Md::Column("EPA violations")),
    Column::both(
        &["EPA", "time s"],
        7,
        " ",
        Md::Column("EPA violation time s"),
    ),
    Column::md_only("min EPA margin km/h"),
    Column::both(&["IWR", "%"], 7, "  ", Md::Column("IWR %")),
    Column::both(&["ASCR", "%"], 7, " ", Md::Column("ASCR %")),
    Column::both(&["EER", "%"], 7, " ", Md::Column("EER %")),
    Column::both(&["RMSSE", "km/h"], 7, " ", Md::Column("RMSSE km/h")),
    Column::both(
        &["traction", "peak N"],
        8,
        "  ",
        Md::Column("peak traction N (t)"),
    ),
    Column::md_at(),
    Column::both(&["brake", "peak N"], 8, " ", Md::Column("peak brake N (t)")),
    Column::md_at(),
    Column::both(
        &["limit binding, s", "traction / power / brake"],
        0,
        "  ",
        Md::Column("binding s: traction / power / brake"),
    ),
];

/// The closed loop's table rows, per cycle.
fn closed_loop_rows(o: &Outcome) -> Rows {
    o.cycles
        .iter()
        .map(|r| {
            let c = &r.closed_loop;
            let j = &c.j2951;
            let cells = vec![
                small(c.rms_error_kmh),
                small(c.max_error_kmh),
                fmt_t(c.max_error_t_s),
                c.epa.violations.len().to_string(),
                fixed(c.epa.total_time_s, 2),
                fixed(c.epa.min_margin_mps * 3.6, 2),
                fixed(j.iwr_pct, 3),
                fixed(j.ascr_pct, 3),
                fixed(j.eer_pct, 3),
                small(j.rmsse_kmh()),
                fixed(c.peak_traction_n, 1),
                fmt_t(c.peak_traction_t_s),
                fixed(c.peak_brake_n, 1),
                fmt_t(c.peak_brake_t_s),
                binding_line(r),
            ];
            (r.key.clone(), cells)
        })
        .collect()
}

/// The CSV header of the per-cycle time series.
pub const CSV_HEADER: &str = "time_s,v_cycle_mps,v_mps,a_mps2,F_traction_applied_N,\
F_brake_applied_N,F_aero_N,F_roll_N,F_slope_N,P_traction_W,F_request_N,F_feedforward_N,binding";

/// The trace rows the CSV holds for `step` (see [`CsvStep`]). `r`'s trace keeps the rows of the
/// CSV step [`crate::verify_cycle`] was given; another step finds only the kept rows near its own.
pub fn csv_rows(r: &CycleResult, step: CsvStep) -> Vec<usize> {
    rows_for(&r.cycle, step, r.trace.len(), |i| r.trace.t[i])
}

/// A number for a CSV: every digit it needs to read back exactly, as Rust's `{}` writes it
/// (`2`, `0.1`, `2305.64428`) between 1e-7 and 1e16, in the shortest exponent form beyond
/// (`1e-300`, `1e308`, not 300 digits), and `0` for both zeros (never `-0`).
pub fn csv_real(x: f64) -> String {
    if x == 0.0 {
        "0".into()
    } else if x.is_finite() && (1e-7..1e16).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:?}")
    }
}

/// Writes `r`'s closed-loop trace as CSV, the rows [`csv_rows`] picks; the forces are those
/// applied over the step that starts at the row's time (the FMU's outputs after the driver set
/// its inputs).
pub fn write_csv(r: &CycleResult, step: CsvStep, path: &Path) -> Result<(), VerifyError> {
    let file = std::fs::File::create(path).map_err(io_err(path))?;
    let mut w = BufWriter::with_capacity(1 << 20, file);
    let tr = &r.trace;
    let mut write = || -> std::io::Result<()> {
        writeln!(w, "{CSV_HEADER}")?;
        for i in csv_rows(r, step) {
            let (o, c) = (&tr.out[i], &tr.cmd[i]);
            let x = csv_real;
            writeln!(
                w,
                "{},{},{},{},{},{},{},{},{},{},{},{},{}",
                x(tr.t[i]),
                x(tr.v_cycle[i]),
                x(o.v),
                x(o.a),
                x(o.f_traction_applied),
                x(o.f_brake_applied),
                x(o.f_aero),
                x(o.f_roll),
                x(o.f_slope),
                x(o.p_traction),
                x(c.f_request),
                x(c.f_feedforward),
                c.binding.name()
            )?;
        }
        w.flush()
    };
    write().map_err(io_err(path))
}

/// `summary.json`'s text: the outcome serialized.
pub fn summary_json(o: &Outcome) -> String {
    let mut text = serde_json::to_string_pretty(o).expect("the outcome serializes");
    text.push('\n');
    text
}

fn write_file(path: &Path, text: &str) -> Result<(), VerifyError> {
    std::fs::write(path, text).map_err(io_err(path))
}

/// Writes every rendering of `o` into `o.out`; returns the files written, with their sizes.
pub fn write_all(o: &Outcome) -> Result<Written, VerifyError> {
    let dir = &o.out;
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let (ft, fb) = (o.limits.f_traction_max, o.limits.f_brake_max);
    let mut written: Vec<PathBuf> = Vec::new();
    for r in &o.cycles {
        let csv = dir.join(&r.files.csv);
        write_csv(r, o.csv_step, &csv)?;
        written.push(csv);
        let png = dir.join(&r.files.png);
        plot::draw(r, ft, fb, &png)?;
        written.push(png);
    }
    let md = dir.join("report.md");
    write_file(&md, &markdown(o))?;
    written.push(md);
    let json = dir.join("summary.json");
    write_file(&json, &summary_json(o))?;
    written.push(json);
    Ok(written
        .into_iter()
        .map(|p| {
            let bytes = std::fs::metadata(&p).map_or(0, |m| m.len());
            (p, bytes)
        })
        .collect())
}

/// A size in bytes as people read it (`812 B`, `45.1 kB`, `3.20 MB`).
pub fn human_size(bytes: u64) -> String {
    let b = bytes as f64;
    if b < 1e3 {
        format!("{bytes} B")
    } else if b < 1e6 {
        format!("{:.1} kB", b / 1e3)
    } else {
        format!("{:.2} MB", b / 1e6)
    }
}

fn sets_line(o: &Outcome) -> String {
    let cr = match o.parameters.get("Cr") {
        Some(super::ParamValue::Real(cr)) => format!("Cr = {cr}"),
        _ => "Cr unknown".into(),
    };
    if o.resolved.sets.is_empty() {
        format!("the FMU's defaults ({cr}, see the README)")
    } else {
        o.resolved
            .sets
            .iter()
            .map(
                |(n, v)| match o.resolved.clipped.iter().find(|c| &c.name == n) {
                    Some(c) => format!("{n} = {} (given {v}, clipped)", c.used),
                    None => format!("{n} = {v}"),
                },
            )
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// The FMU's platforms, and the win64 warning when it lacks it.
fn platforms_line(o: &Outcome) -> String {
    let p = if o.fmu.platforms.is_empty() {
        "none".to_string()
    } else {
        o.fmu.platforms.join(", ")
    };
    // The win64 warning goes to stderr, once, from the command (which lets a Linux-only user
    // turn it off); here the line says only that win64 is missing.
    match &o.fmu.warning {
        None => format!("platforms: {p}"),
        Some(_) => format!("platforms: {p} (no win64: Simulink on Windows cannot load it)"),
    }
}

/// One finding in a sentence (its message), with what it means for `r`'s verdict.
fn finding_line(o: &Outcome, r: &CycleResult, f: &super::verdict::Finding) -> String {
    let meaning = if o.strict {
        "a failure under --strict"
    } else if r.pass() {
        "a finding, not a failure: the closed loop stayed inside the EPA tolerance"
    } else {
        "a finding, not a failure by itself"
    };
    format!("{}: {} ({meaning})", f.kind.name(), f.message)
}

fn binding_line(r: &CycleResult) -> String {
    let b = &r.closed_loop.binding;
    format!(
        "{} / {} / {}",
        fixed(b.traction_s, 2),
        fixed(b.power_s, 2),
        fixed(b.brake_s, 2)
    )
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
    if !p.min_epa_margin_kmh.is_finite() {
        // A step longer than the window: no communication point near the peak.
        return format!(
            "at the demand's traction peak (t = {} s) the closed loop has no communication point \
             within ±5 s (step {} s)",
            fmt_t(p.t_s),
            sig(r.closed_loop.step_s)
        );
    }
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

/// The table printed on the terminal, ending with the files `written` ([`write_all`]).
pub fn terminal(o: &Outcome, written: &[(PathBuf, u64)]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "FMU {} ({}), sha256 {}",
        o.fmu.path.display(),
        o.fmu.packaging,
        o.fmu.sha256
    );
    let _ = writeln!(s, "{}", platforms_line(o));
    let _ = writeln!(s, "parameters: {}", sets_line(o));
    for n in &o.notes {
        let _ = writeln!(s, "note: {n}");
    }
    let _ = writeln!(
        s,
        "\nDemand: the force the cycle needs (paper's Fig. 8 method), exact over the cycle's interpolant \
         and at its samples (backward difference), vs the paper's Table 2"
    );
    term_table(&mut s, &["cycle"], 12, &DEMAND_COLUMNS, &demand_rows(o));
    let _ = writeln!(
        s,
        "\nClosed loop: feedforward + PI driver through the FMU, communication step {} s",
        o.step_s
    );
    term_table(
        &mut s,
        &["cycle", ""],
        12,
        &CLOSED_LOOP_COLUMNS,
        &closed_loop_rows(o),
    );
    let _ = writeln!(s, "\nEnergy at the wheels: {ENERGY_NOTE}");
    let w0 = 12;
    let _ = writeln!(s, "{}", aligned_header("cycle", w0, &ENERGY_HEADERS));
    for r in &o.cycles {
        let _ = match &r.energy {
            Some(e) => writeln!(
                s,
                "{}",
                aligned(&r.key, w0, &ENERGY_HEADERS, &energy_cells(e))
            ),
            None => writeln!(s, "{:<w0$} (the FMU has no E_* outputs)", r.key),
        };
    }
    let _ = writeln!(
        s,
        "\nCycle statistics, per cycle and per phase (the schedule's linear interpolant)"
    );
    let w0 = 24;
    let _ = writeln!(s, "{}", aligned_header("cycle / phase", w0, &STATS_HEADERS));
    for r in &o.cycles {
        for (label, c) in stats_rows(r) {
            let _ = writeln!(
                s,
                "{}",
                aligned(&label, w0, &STATS_HEADERS, &stats_cells(c))
            );
        }
    }
    let _ = writeln!(
        s,
        "\nVerdicts (fail: the closed loop leaves the EPA tolerance, ±2 mph within ±1 s, or the car \
         cannot drive; {})",
        if o.strict {
            "--strict: a demand peak over a limit fails too"
        } else {
            "a demand peak over a limit is a finding"
        }
    );
    for r in &o.cycles {
        if r.pass() {
            let _ = writeln!(s, "{:<12} pass", r.key);
        } else {
            let _ = writeln!(s, "{:<12} FAIL: {}", r.key, r.reasons().join("; "));
        }
        for f in r.findings() {
            let _ = writeln!(s, "{:<12}   {}", "", finding_line(o, r, f));
        }
        if !r.findings().is_empty() {
            let _ = writeln!(s, "{:<12}   {}", "", peak_sentence(r));
        }
    }
    let _ = writeln!(
        s,
        "\n{} cycle{} computed in {:.2} s (closed loops {:.2} s); wrote to {}:",
        o.cycles.len(),
        if o.cycles.len() == 1 { "" } else { "s" },
        o.runtime_s,
        o.closed_loop_runtime_s,
        o.out.display()
    );
    for (path, bytes) in written {
        let name = path.file_name().map_or_else(
            || path.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        );
        let _ = writeln!(s, "  {name:<20} {:>10}", human_size(*bytes));
    }
    tidy_numbers(&s)
}

/// `x` as a Cr cell: negative values fit no real tyre.
fn cr_cell(cr: f64) -> String {
    if cr < 0.0 {
        format!("{cr:.4}, negative: none")
    } else {
        format!("{cr:.4}")
    }
}

/// One line per graded cycle under the demand table: its steepest descent and climb, and the
/// resistances of the climb that the demand's peaks carry (summary.json's `road_theta_*`).
fn road_extremes(w: &mut String, o: &Outcome) {
    let graded: Vec<_> = o
        .cycles
        .iter()
        .filter_map(|r| {
            let d = &r.demand;
            Some((r, d.road_theta_min_rad?, d.road_theta_max_rad?))
        })
        .collect();
    if graded.is_empty() {
        return;
    }
    let _ = writeln!(w);
    let pct = |theta: f64| 100.0 * theta.tan();
    for (r, lo, hi) in graded {
        let _ = writeln!(
            w,
            "- **{}** runs on a graded road: its steepest descent is {:.2} % (θ = {:.4} rad), its \
             steepest climb {:.2} % (θ = {:.4} rad), where rolling resistance is {:.1} N and the \
             slope force {:.1} N.",
            r.key,
            pct(lo),
            lo,
            pct(hi),
            hi,
            r.demand.f_roll_n,
            r.demand.f_slope_n
        );
    }
}

/// `report.md`.
pub fn markdown(o: &Outcome) -> String {
    let mut s = String::new();
    let l = o.limits;
    let w = &mut s;
    let _ = writeln!(w, "# VehicleBody: drive-cycle verification\n");
    let _ = writeln!(
        w,
        "Produced by `vehicle-body verify` with the FMU `{}` ({}), communication step {} s, \
         parameters: {}. The computation took {:.2} s, of which the closed loops {:.2} s.\n",
        o.fmu.path.display(),
        o.fmu.packaging,
        o.step_s,
        sets_line(o),
        o.runtime_s,
        o.closed_loop_runtime_s
    );
    let _ = writeln!(
        w,
        "The FMU's SHA-256 is `{}`; it carries binaries for {}.\n",
        o.fmu.sha256,
        if o.fmu.platforms.is_empty() {
            "no platform".to_string()
        } else {
            o.fmu.platforms.join(", ")
        }
    );
    if let Some(warn) = &o.fmu.warning {
        let _ = writeln!(w, "> **Warning:** {warn}.\n");
    }
    for n in &o.notes {
        let _ = writeln!(w, "> **Note:** {n}.\n");
    }
    let _ = writeln!(
        w,
        "Parameters as the FMU holds them (read back after `--set`):\n"
    );
    let _ = writeln!(w, "| parameter | value |\n|---|---|");
    for (n, v) in &o.resolved.values {
        let _ = writeln!(w, "| `{n}` | {v} |");
    }
    let findings: usize = o.cycles.iter().map(|r| r.findings().len()).sum();
    let _ = writeln!(w, "\n## Verdicts\n");
    let _ = writeln!(
        w,
        "The question is the chassis dynamometer's: can this car drive the cycle? A cycle fails if \
         the FMU, driven in closed loop, leaves the EPA speed tolerance (±2 mph within ±1 s) at any \
         communication point, or if the car cannot drive at all. A demand peak above a measured \
         limit (traction {:.0} N, brake {:.0} N, power {:.1} kW; no tolerance added) is a \
         **finding**: where, by how much, and how long the limit bound in closed loop. {}\n",
        l.f_traction_max,
        l.f_brake_max,
        l.p_traction_max / 1e3,
        if o.strict {
            "This run used `--strict`: every such finding is a failure too (the paper's open-loop reading)."
        } else {
            "With `--strict` every such finding is a failure too (the paper's open-loop reading)."
        }
    );
    let _ = writeln!(
        w,
        "| cycle | verdict | reasons | findings |\n|---|---|---|---|"
    );
    for r in &o.cycles {
        let cell = |v: Vec<String>| {
            if v.is_empty() {
                "-".to_string()
            } else {
                v.join("<br>")
            }
        };
        let _ = writeln!(
            w,
            "| {} | **{}** | {} | {} |",
            r.key,
            r.judgement.verdict.name(),
            cell(r.reasons().to_vec()),
            cell(
                r.findings()
                    .iter()
                    .map(|f| format!("`{}`: {}", f.kind.name(), f.message))
                    .collect()
            )
        );
    }
    let _ = writeln!(
        w,
        "\n{findings} finding{} in all.",
        if findings == 1 { "" } else { "s" }
    );

    let _ = writeln!(w, "\n## Demand beside the paper's Table 2\n");
    let _ = writeln!(
        w,
        "The paper's method (its Fig. 8): the cycle's speed is differentiated and Eq. 1 solved for \
         the force, `F = m a + Cr m g cos θ + m g sin θ + ½ ρ_a C_d A_f v²`; positive is traction, \
         negative braking. Here the cycle is read as its linear interpolant and the peaks are \
         exact over it (both one-sided limits at every sample, see \
         `crates/vehicle-verify/src/demand.rs`); \"sampled\" is the paper's reading at the 1 Hz \
         samples with a backward difference (what a Simulink Derivative block on the table \
         outputs), never above the exact one.\n"
    );
    md_table(w, "cycle", &DEMAND_COLUMNS, &demand_rows(o));
    road_extremes(w, o);

    let _ = writeln!(w, "\n## Closed loop through the FMU\n");
    let cfg = o.driver;
    let _ = writeln!(
        w,
        "The paper never drives the model forward. Here a driver (`crates/vehicle-driver`) drives \
         the FMU through our loader at a {} s communication step: feedforward from the demand \
         model over the coming step plus PI on the speed error (Kp = {:.0} N/(m/s), Ki = {:.0} \
         N/m, conditional-integration anti-windup), traction limited to min(F_traction_max, \
         P_traction_max / v), braking to F_brake_max.\n",
        o.step_s, cfg.kp, cfg.ki
    );
    md_table(w, "cycle", &CLOSED_LOOP_COLUMNS, &closed_loop_rows(o));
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
        .any(|r| !r.closed_loop.binding.episodes.is_empty());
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
         is not used). **SAE J2951** (`crates/vehicle-verify/src/j2951.rs`; the definitions of the standard as implemented in the US EPA's ALPHA model, since the standard itself is not public): both traces at 10 Hz, filtered twice \
         by a 5-point moving average, speeds ≤ 0.03 m/s set to 0; road load A = Cr m g cos θ + m g \
         sin θ = {:.1} N, B = 0, C = ½ ρ_a C_d A_f = {:.4} N/(m/s)², inertia mass m = {:.0} kg. \
         IWR = relative excess of positive inertial work Σ max(m a, 0)·v Δt; ASCR = relative \
         excess of Σ|a| Δt; EER = 1 − (1 + DR)/(1 + ER), with ER the relative excess of the \
         positive tractive energy Σ max(F_RL + m a, 0)·v Δt and DR that of the distance; RMSSE = \
         RMS of the speed difference.",
        o.road_load.a_n, o.road_load.c_n_per_mps2, o.resolved.params.m
    );

    let _ = writeln!(w, "\n## Energy at the wheels\n");
    let _ = writeln!(w, "Energy at the wheels: {ENERGY_NOTE}.\n");
    let _ = writeln!(w, "{}", md_header("cycle", &ENERGY_HEADERS));
    for r in &o.cycles {
        let _ = match &r.energy {
            Some(e) => writeln!(w, "{}", md_row(&r.key, &energy_cells(e))),
            None => writeln!(
                w,
                "{}",
                md_row(&r.key, &["the FMU has no E_* outputs".to_string()])
            ),
        };
    }

    let _ = writeln!(w, "\n## Cycle statistics\n");
    let _ = writeln!(
        w,
        "Per cycle and per phase (WLTC's Low, Medium, High and Extra High; UDDS's two bags), over \
         the schedule's linear interpolant. RPA is the relative positive acceleration, \
         Σ max(a, 0)·v Δt over the distance.\n"
    );
    let _ = writeln!(w, "{}", md_header("cycle / phase", &STATS_HEADERS));
    for r in &o.cycles {
        for (label, c) in stats_rows(r) {
            let _ = writeln!(w, "{}", md_row(label.trim(), &stats_cells(c)));
        }
    }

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
            "### {}\n\n![{} speed and force]({})\n\nData: [{}]({})\n",
            r.key, r.key, r.files.png, r.files.csv, r.files.csv
        );
    }

    let _ = writeln!(w, "## Where the paper cannot be reproduced, and why\n");
    paper_notes(w, o);
    tidy_numbers(&s)
}

fn paper_notes(w: &mut String, o: &Outcome) {
    let n = &o.paper;
    let l = o.limits;
    let _ = writeln!(
        w,
        "1. **Cr = {} (Table 1) is impossible.** With m = {:.0} kg it gives a rolling \
         resistance of {:.0} N, more than the measured peak traction of {:.0} N: the car could not \
         move off, let alone follow a cycle (with it the UDDS demand peaks at {:.0} N, and the \
         closed loop stands still: run `verify --set Cr={}`). {} is the drag coefficient's \
         value, probably copied into the wrong row. The FMU defaults to Cr = 0.013; this run used \
         Cr = {}.",
        n.printed_cr,
        o.resolved.params.m,
        n.printed_cr_roll_n,
        l.f_traction_max,
        n.printed_cr_udds_peak_n,
        n.printed_cr,
        n.printed_cr,
        o.resolved.params.cr
    );
    let _ = writeln!(
        w,
        "2. **Table 2 fits no single Cr.** Every moving interval's force contains the same \
         Cr m g cos θ = Cr × {:.0} N, so peak traction grows and peak brake shrinks by exactly \
         that: each Table 2 entry fixes one Cr (the other parameters as used here). Allowing for \
         Table 2's rounding to 100 N (±{:.0} N) turns each into an interval:\n",
        n.mg_n,
        crate::paper::TABLE2_ROUNDING_N
    );
    let _ = writeln!(
        w,
        "   | cycle | peak traction at Cr = 0 | Cr for Table 2's traction (±{r:.0} N) | peak brake at Cr = 0 | Cr for Table 2's brake (±{r:.0} N) |\n   |---|---|---|---|---|",
        r = crate::paper::TABLE2_ROUNDING_N
    );
    for f in &n.table2 {
        let _ = writeln!(
            w,
            "   | {} | {:.1} N | {} ({:.4} to {:.4}) | {:.1} N | {} ({:.4} to {:.4}) |",
            f.cycle,
            f.peak_traction_cr0_n,
            cr_cell(f.cr_traction),
            f.cr_traction - f.cr_band,
            f.cr_traction + f.cr_band,
            f.peak_brake_cr0_n,
            cr_cell(f.cr_brake),
            f.cr_brake - f.cr_band,
            f.cr_brake + f.cr_band
        );
    }
    let ov = &n.table2_overlap;
    let verdict = if ov.fits {
        format!(
            "With rounding, Cr between {:.4} and {:.4} fits every entry.",
            ov.cr_low, ov.cr_high
        )
    } else {
        format!(
            "The intervals do not overlap ({} needs Cr ≥ {:.4}, {} Cr ≤ {:.4}), so no single Cr \
             reproduces Table 2, even with its rounding.",
            ov.low_from, ov.cr_low, ov.high_from, ov.cr_high
        )
    };
    let _ = writeln!(
        w,
        "\n   {verdict} Table 2's values look read off the plots (the prose says \"approximately \
         +2400 N\" for HWFET, the table 2500 N)."
    );
    let u = &n.udds;
    let d = &u.demand;
    let over = d.peak_traction_n - u.traction_limit_n;
    let sampled = if d.peak_traction_sample_n == d.peak_traction_n {
        format!(
            "the same {:.1} N: the peak is at the end of an accelerating second, where the \
             backward difference sees it too",
            d.peak_traction_sample_n
        )
    } else {
        format!(
            "{:.1} N at t = {} s",
            d.peak_traction_sample_n,
            fmt_t(d.peak_traction_sample_t_s)
        )
    };
    let standing = if over > 0.0 {
        format!(
            "It is over the {:.0} N limit by {:.1} N ({:.2} %), a finding and not a failure: the \
             verdicts above say how long the closed loop rode the limit and that it stayed on the \
             schedule.",
            u.traction_limit_n,
            over,
            100.0 * over / u.traction_limit_n
        )
    } else {
        format!(
            "It stays {:.1} N below the {:.0} N limit.",
            -over, u.traction_limit_n
        )
    };
    let _ = writeln!(
        w,
        "3. **UDDS traction near the limit.** With Cr = {} the exact demand peak is {:.1} N at \
         t = {} s. Sampled at the cycle's 1 Hz samples with a backward difference (what a \
         Simulink Derivative block on a 1 Hz table outputs) it is {sampled}. {standing} The \
         paper's UDDS figures match the data: {:.2} km, {:.0} s, {:.1} km/h mean, {} stops.",
        u.cr,
        d.peak_traction_n,
        fmt_t(d.peak_traction_t_s),
        u.stats.distance_km(),
        u.stats.duration_s,
        u.stats.mean_speed_kmh(),
        u.stats.stops
    );
    let h = &n.hwfet;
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
        100.0 * n.hwfet_share_10_20_mps,
        100.0 * n.hwfet_share_above_20_mps
    );
    let ws = &n.wltc;
    let _ = writeln!(
        w,
        "5. **WLTC class 2 prose vs data.** The paper says 23.26 km over 30 minutes at 57.1 km/h \
         mean, with speeds \"up to 20 m/s\". The Class 2 cycle of GTR 15 is {:.2} km over {:.0} s \
         at {:.1} km/h mean, with a top speed of {:.1} km/h ({:.1} m/s) in its extra-high phase; \
         only its low and medium phases stay near 20 m/s (medium phase top {}). 23.26 km \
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
        n.wltc_medium_max_kmh
            .map_or("unknown: the data has no phases".into(), |v| format!(
                "{v:.1} km/h"
            )),
        l.p_traction_max / 1e3,
        o.resolved.params.m,
        n.power_to_mass_w_per_kg
    );
    let _ = writeln!(
        w,
        "6. **Limits as stated.** The measured brake limit is 5850 + 1610 = 7460 N, which the \
         paper later rounds to −7500 N, and its conclusion writes \"± 2500 N for traction\". This \
         verification uses the FMU's limit parameters: {:.0} N traction, {:.0} N brake and \
         {:.1} kW wheel power (the paper's 124.3 hp).",
        l.f_traction_max,
        l.f_brake_max,
        l.p_traction_max / 1e3
    );
    let _ = writeln!(
        w,
        "7. **No closed loop in the paper.** Its Fig. 8 computes the force from the cycle (an \
         inverse model), so its \"plant response in tracking\" tracks nothing: the speed curve in \
         Figs. 9 to 11 is the cycle itself. The closed loop above is what shows that the forward \
         model, within the limits, does follow the cycles."
    );
}
