//! The figures behind the report's notes on the paper: where its Table 1, Table 2 and prose
//! cannot be reproduced, computed once into the result (the report only prints them).

use serde::Serialize;

use crate::demand::{self, PaperRow};
use drive_cycles::{Cycle, CycleStats};
use vehicle_physics::{Limits, Params};

/// The rolling-resistance coefficient Table 1 prints.
pub const PRINTED_CR: f64 = 0.31;

/// Table 2's rounding, ±N: its values are given to 100 N.
pub const TABLE2_ROUNDING_N: f64 = 50.0;

/// The Cr that makes one Table 2 row's peaks come out, the other parameters as used.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Table2Fit {
    /// Our cycle name.
    pub cycle: String,
    /// The row.
    pub row: PaperRow,
    /// Our exact peak traction with Cr = 0, N.
    #[serde(rename = "peak_traction_cr0_N")]
    pub peak_traction_cr0_n: f64,
    /// The Cr for which our peak traction is Table 2's.
    pub cr_traction: f64,
    /// Our exact peak brake with Cr = 0, N.
    #[serde(rename = "peak_brake_cr0_N")]
    pub peak_brake_cr0_n: f64,
    /// The Cr for which our peak brake is Table 2's.
    pub cr_brake: f64,
    /// Half-width of the Cr interval that Table 2's rounding allows.
    pub cr_band: f64,
}

/// Whether one Cr fits every Table 2 entry within the rounding.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Table2Overlap {
    /// The largest lower end of the entries' Cr intervals.
    pub cr_low: f64,
    /// The entry it comes from (`udds traction`).
    pub low_from: String,
    /// The smallest upper end.
    pub cr_high: f64,
    /// The entry it comes from.
    pub high_from: String,
    /// `cr_low <= cr_high`.
    pub fits: bool,
}

/// The figures of the report's section on the paper.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PaperNotes {
    /// Table 1's Cr.
    pub printed_cr: f64,
    /// The rolling resistance it gives, N.
    #[serde(rename = "printed_cr_rolling_resistance_N")]
    pub printed_cr_roll_n: f64,
    /// UDDS's exact peak traction with it, N.
    #[serde(rename = "printed_cr_udds_peak_traction_N")]
    pub printed_cr_udds_peak_n: f64,
    /// `m g cos θ`, N: the force one unit of Cr adds to every moving interval.
    #[serde(rename = "mg_cos_theta_N")]
    pub mg_n: f64,
    /// One fit per Table 2 row.
    pub table2: Vec<Table2Fit>,
    /// Whether one Cr fits them all.
    pub table2_overlap: Table2Overlap,
    /// UDDS with the parameters used.
    pub udds: DemandAtLimit,
    /// HWFET's statistics.
    pub hwfet: CycleStats,
    /// Share of HWFET's time at 10–20 m/s.
    pub hwfet_share_10_20_mps: f64,
    /// Share above 20 m/s.
    pub hwfet_share_above_20_mps: f64,
    /// WLTC class 2's statistics.
    pub wltc: CycleStats,
    /// Its medium phase's top speed, km/h (`None` if the data had no phases).
    pub wltc_medium_max_kmh: Option<f64>,
    /// Peak wheel power over mass, W/kg (GTR 15's class criterion uses rated power).
    pub power_to_mass_w_per_kg: f64,
}

/// UDDS's demand against the traction limit.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DemandAtLimit {
    /// Cr used.
    pub cr: f64,
    /// Exact demand peaks.
    pub demand: demand::DemandSummary,
    /// The traction limit, N.
    #[serde(rename = "traction_limit_N")]
    pub traction_limit_n: f64,
    /// Its statistics.
    pub stats: CycleStats,
}

/// Share of the interpolant's time with `lo ≤ v ≤ hi` (m/s), sampled at 10 Hz.
fn time_share(cycle: &Cycle, lo: f64, hi: f64) -> f64 {
    let n = ((cycle.end_s() - cycle.start_s()) * 10.0) as usize;
    let inside = (0..n)
        .filter(|&i| {
            let v = cycle.speed_at(cycle.start_s() + (i as f64 + 0.5) * 0.1);
            v >= lo && v <= hi
        })
        .count();
    inside as f64 / n as f64
}

/// Computes the notes for the vehicle `p` on slope `theta` with `limits`.
pub fn notes(p: &Params, theta: f64, limits: &Limits) -> PaperNotes {
    let builtin = |n: &str| Cycle::builtin(n).expect("built in");
    let (udds, hwfet, wltc) = (builtin("udds"), builtin("hwfet"), builtin("wltc_class2"));
    let printed = Params {
        cr: PRINTED_CR,
        ..*p
    };
    let mg = p.m * p.g * theta.cos();
    let band = TABLE2_ROUNDING_N / mg;
    let cr0 = Params { cr: 0.0, ..*p };
    let mut table2 = Vec::new();
    let mut o = Table2Overlap {
        cr_low: f64::NEG_INFINITY,
        low_from: String::new(),
        cr_high: f64::INFINITY,
        high_from: String::new(),
        fits: false,
    };
    for c in [&udds, &hwfet, &wltc] {
        let row = *demand::paper_table2(c.name()).expect("a paper cycle");
        // Every moving interval's force holds the same Cr m g cos θ, so peak traction is
        // peak(Cr = 0) + Cr m g cos θ and peak brake peak(Cr = 0) − Cr m g cos θ (while > 0).
        let s0 = demand::summarize(c, &cr0, theta);
        let cr_traction = (row.max_traction_n - s0.peak_traction_n) / mg;
        let cr_brake = (s0.peak_brake_n - row.max_brake_n) / mg;
        for (x, what) in [(cr_traction, "traction"), (cr_brake, "brake")] {
            if x - band > o.cr_low {
                o.cr_low = x - band;
                o.low_from = format!("{} {what}", c.name());
            }
            if x + band < o.cr_high {
                o.cr_high = x + band;
                o.high_from = format!("{} {what}", c.name());
            }
        }
        table2.push(Table2Fit {
            cycle: c.name().to_string(),
            row,
            peak_traction_cr0_n: s0.peak_traction_n,
            cr_traction,
            peak_brake_cr0_n: s0.peak_brake_n,
            cr_brake,
            cr_band: band,
        });
    }
    o.fits = o.cr_low <= o.cr_high;
    let wltc_stats = wltc.stats();
    PaperNotes {
        printed_cr: PRINTED_CR,
        printed_cr_roll_n: PRINTED_CR * p.m * p.g * theta.cos(),
        printed_cr_udds_peak_n: demand::summarize(&udds, &printed, theta).peak_traction_n,
        mg_n: mg,
        table2,
        table2_overlap: o,
        udds: DemandAtLimit {
            cr: p.cr,
            demand: demand::summarize(&udds, p, theta),
            traction_limit_n: limits.f_traction_max,
            stats: udds.stats(),
        },
        hwfet: hwfet.stats(),
        hwfet_share_10_20_mps: time_share(&hwfet, 10.0, 20.0),
        hwfet_share_above_20_mps: time_share(&hwfet, 20.0 + 1e-9, f64::INFINITY),
        wltc_medium_max_kmh: wltc_stats.phase("medium").map(|ph| ph.max_speed_kmh()),
        wltc: wltc_stats,
        power_to_mass_w_per_kg: limits.p_traction_max / p.m,
    }
}
