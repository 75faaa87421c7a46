//! The closed loop's rating, row by row as the loop runs: tracking error, the EPA tolerance
//! ([`epa::Checker`]), SAE J2951 ([`j2951::Resampler`]), the peaks, the limits binding, and the
//! plot's envelopes ([`Envelope`]).
//!
//! A [`Rater`] is a [`Recorder`]: `verify` hands it to [`driver::run`](crate::driver::run)
//! instead of a whole [`Trace`], and it keeps only the rows something will read later (the
//! CSV's, those around the demand peak, the first of each binding stretch; [`Keep`]). A
//! cycle then keeps its CSV's rows and 10 s of rows around the peak instead of one row per
//! step: about 2,400 rows (300 kB) for UDDS at 10 ms instead of 17.5 MB, 11,400 at 1 ms instead
//! of 175 MB. [`rate_trace`] rates a whole trace the same way, so both give the same rating
//! bit for bit.

use drive_cycles::Cycle;
use vehicle_physics::Params;

use crate::driver::{Binding, Command, PlantOutputs, Recorder, Trace, grid_len, grid_time};
use crate::envelope::{COLUMNS, Envelope};
use crate::{BindingEpisode, BindingSummary, ClosedLoop, CsvStep, epa, j2951, road_load};

/// The half-width of the window around the demand peak that [`crate::PeakContext`] describes, s.
pub const PEAK_WINDOW_S: f64 = 5.0;

/// Which rows a [`Rater`] keeps, beside rating them all ([`Keep::none`] by default).
#[derive(Clone, Debug, Default)]
pub struct Keep {
    /// Every row (for `--csv-step all`, or a caller that wants the whole trace).
    pub every_row: bool,
    /// Rows by index, increasing (the CSV's).
    pub rows: Vec<usize>,
    /// Rows within [`PEAK_WINDOW_S`] of this time.
    pub around_s: Option<f64>,
    /// The first row of each stretch in which a limit binds (the plot marks them).
    pub binding_starts: bool,
}

impl Keep {
    /// The rows `verify`'s renderings read from a closed loop over `cycle` at `step`: the CSV's
    /// at `csv_step` (every row for [`CsvStep::All`]), those within [`PEAK_WINDOW_S`] of the
    /// demand peak at `peak_s`, and the first of each binding stretch.
    pub fn for_renderings(cycle: &Cycle, step: f64, csv_step: CsvStep, peak_s: f64) -> Keep {
        if csv_step == CsvStep::All {
            return Keep::all();
        }
        let (start, end) = (cycle.start_s(), cycle.end_s());
        let n = grid_len(start, end, step);
        Keep {
            every_row: false,
            rows: rows_for(cycle, csv_step, n + 1, |k| {
                grid_time(start, end, step, n, k)
            }),
            around_s: Some(peak_s),
            binding_starts: true,
        }
    }

    /// Every row.
    pub fn all() -> Keep {
        Keep {
            every_row: true,
            ..Keep::none()
        }
    }

    /// No row: the rating alone.
    pub fn none() -> Keep {
        Keep {
            every_row: false,
            rows: Vec::new(),
            around_s: None,
            binding_starts: false,
        }
    }
}

/// The first index of the times `t(i)`, `i < len` (increasing), at or after each target
/// (increasing), without repeats.
fn first_at_or_after(
    len: usize,
    t: impl Fn(usize) -> f64,
    targets: impl IntoIterator<Item = f64>,
) -> Vec<usize> {
    let mut out: Vec<usize> = Vec::new();
    let mut i = 0;
    for target in targets {
        // A communication point within 1e-9 s of a target is on it (grid times are k·h sums).
        while i < len && t(i) < target - 1e-9 {
            i += 1;
        }
        if i == len {
            break;
        }
        if out.last() != Some(&i) {
            out.push(i);
        }
    }
    out
}

/// The rows of a trace over `cycle` of `len` rows at times `t(i)` that the CSV holds for
/// `step`: [`csv_rows`](crate::report::csv_rows), also for a closed loop's grid before it runs. On a trace that keeps
/// some of the rows, among them these, it picks the same rows.
pub fn rows_for(cycle: &Cycle, step: CsvStep, len: usize, t: impl Fn(usize) -> f64) -> Vec<usize> {
    let (start, end) = (cycle.start_s(), cycle.end_s());
    match step {
        CsvStep::All => (0..len).collect(),
        CsvStep::Samples => first_at_or_after(len, t, cycle.time_s().iter().copied()),
        CsvStep::Every(h) => {
            let n = ((end - start) / h + 1e-9).floor() as usize;
            first_at_or_after(
                len,
                t,
                (0..=n)
                    .map(|k| start + k as f64 * h)
                    .chain(std::iter::once(end)),
            )
        }
    }
}

/// The plot's series of the closed loop, reduced to [`COLUMNS`] columns as the rows come.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PlotSeries {
    /// `(t, v)`, km/h.
    pub v_fmu_kmh: Vec<(f64, f64)>,
    /// `(t, v − v_cycle)`, km/h.
    pub error_kmh: Vec<(f64, f64)>,
    /// `(t, F_traction_applied − F_brake_applied)`, N.
    pub applied_n: Vec<(f64, f64)>,
    /// The least and the largest finite applied force, and 0.
    pub applied_range_n: (f64, f64),
}

/// The three envelopes of [`PlotSeries`], as they are built.
#[derive(Clone, Debug)]
struct PlotBuilder {
    v: Envelope,
    error: Envelope,
    applied: Envelope,
    range: (f64, f64),
}

impl PlotBuilder {
    fn new(rows: usize, t0: f64, t1: f64) -> Self {
        let e = || Envelope::new(rows, t0, t1, COLUMNS);
        PlotBuilder {
            v: e(),
            error: e(),
            applied: e(),
            range: (0.0, 0.0),
        }
    }

    #[inline]
    fn push(&mut self, t: f64, v_cycle: f64, o: &PlantOutputs) {
        // The three envelopes share their columns.
        let b = self.v.column_of(t);
        self.v.push_in(b, t, o.v * 3.6);
        self.error.push_in(b, t, (o.v - v_cycle) * 3.6);
        let f = o.f_traction_applied - o.f_brake_applied;
        self.applied.push_in(b, t, f);
        if f.is_finite() {
            self.range = (self.range.0.min(f), self.range.1.max(f));
        }
    }

    fn finish(self) -> PlotSeries {
        PlotSeries {
            v_fmu_kmh: self.v.finish(),
            error_kmh: self.error.finish(),
            applied_n: self.applied.finish(),
            applied_range_n: self.range,
        }
    }
}

/// [`BindingSummary`] built row by row: a row's command applies over the step to the next row,
/// so each is settled when the next arrives (the last row's applies to no step).
#[derive(Clone, Debug, Default)]
struct Binder {
    s: BindingSummary,
    open: Option<BindingEpisode>,
    pending: Option<(Command, f64)>,
}

impl Binder {
    #[inline]
    fn push(&mut self, cmd: &Command, t: f64) {
        if let Some((c, t0)) = self.pending.replace((*cmd, t)) {
            if c.binding != Binding::None || self.open.is_some() {
                self.settle(&c, t0, t);
            }
            // else: nothing binds and no episode ends; the common row adds nothing.
        }
    }

    fn settle(&mut self, c: &Command, t0: f64, t1: f64) {
        let s = &mut self.s;
        let dt = t1 - t0;
        let excess = match c.binding {
            Binding::None => 0.0,
            Binding::Traction | Binding::Power => c.f_request - c.f_traction,
            Binding::Brake => -c.f_request - c.f_brake,
        };
        match c.binding {
            Binding::None => {}
            Binding::Traction => s.traction_s += dt,
            Binding::Power => s.power_s += dt,
            Binding::Brake => s.brake_s += dt,
        }
        match (&mut self.open, c.binding) {
            (Some(e), b) if e.limit == b => {
                e.end_s = t1;
                e.max_excess_n = e.max_excess_n.max(excess);
            }
            (_, b) => {
                if let Some(e) = self.open.take() {
                    s.episodes.push(e);
                }
                if b != Binding::None {
                    self.open = Some(BindingEpisode {
                        limit: b,
                        start_s: t0,
                        end_s: t1,
                        max_excess_n: excess,
                    });
                }
            }
        }
    }

    fn finish(mut self) -> BindingSummary {
        self.s.episodes.extend(self.open.take());
        self.s
    }
}

/// Binding times and episodes from a trace's commands (the last row applies to no step).
pub fn binding_summary(tr: &Trace) -> BindingSummary {
    let mut b = Binder::default();
    for (c, &t) in tr.cmd.iter().zip(&tr.t) {
        b.push(c, t);
    }
    b.finish()
}

/// Rates a closed loop's rows as they come (see the [module documentation](self)).
#[derive(Clone, Debug)]
pub struct Rater<'c> {
    cycle: &'c Cycle,
    step: f64,
    params: Params,
    theta: f64,
    keep: Keep,
    /// The next of `keep.rows` to come.
    next_kept: usize,
    kept: Trace,
    /// Whether to build the plot's series; they are built from [`Recorder::start`] on.
    want_plot: bool,
    plot: Option<PlotBuilder>,
    rows: usize,
    sq: f64,
    max_e: (f64, f64),
    peaks: [(f64, f64); 3],
    x: (f64, f64),
    last_binding: Binding,
    epa: epa::Checker<'c>,
    driven: j2951::Resampler,
    binder: Binder,
}

impl<'c> Rater<'c> {
    /// A rating of a closed loop over `cycle` at step `step` with the demand model's `params`
    /// and `theta` (for J2951's road load); `plot`: build the plot's envelopes too.
    pub fn new(
        cycle: &'c Cycle,
        step: f64,
        params: &Params,
        theta: f64,
        keep: Keep,
        plot: bool,
    ) -> Self {
        let (t0, t1) = (cycle.start_s(), cycle.end_s());
        Rater {
            cycle,
            step,
            params: *params,
            theta,
            keep,
            next_kept: 0,
            kept: Trace::default(),
            want_plot: plot,
            plot: None,
            rows: 0,
            sq: 0.0,
            max_e: (0.0, f64::NAN),
            peaks: [(0.0, f64::NAN); 3],
            x: (f64::NAN, f64::NAN),
            last_binding: Binding::None,
            epa: epa::Checker::new(cycle, epa::Tolerance::default()),
            driven: j2951::Resampler::new(t0, t1, j2951::DT_S),
            binder: Binder::default(),
        }
    }

    /// The rating, the rows kept, and the plot's series (if asked for).
    pub fn finish(self) -> (ClosedLoop, Trace, Option<PlotSeries>) {
        let n = self.rows;
        let cycle = self.cycle;
        // Forward in time: speed_at_near walks (its value is speed_at's, bit for bit).
        let mut hint = 0;
        let target = j2951::sample(cycle.start_s(), cycle.end_s(), j2951::DT_S, |t| {
            cycle.speed_at_near(t, &mut hint)
        });
        let j = j2951::rate(
            &target,
            &self.driven.finish(),
            road_load(&self.params, self.theta),
            self.params.m,
        );
        let [traction, brake, power] = self.peaks;
        let cl = ClosedLoop {
            step_s: self.step,
            steps: n.saturating_sub(1),
            rms_error_kmh: (self.sq / n as f64).sqrt() * 3.6,
            max_error_kmh: self.max_e.0 * 3.6,
            max_error_t_s: self.max_e.1,
            epa: self.epa.finish(),
            j2951: j,
            peak_traction_n: traction.0,
            peak_traction_t_s: traction.1,
            peak_brake_n: brake.0,
            peak_brake_t_s: brake.1,
            peak_power_w: power.0,
            peak_power_t_s: power.1,
            binding: self.binder.finish(),
            distance_m: self.x.1 - self.x.0,
            cycle_distance_m: cycle.stats().distance_m,
            runtime_s: 0.0,
            energy: None,
        };
        (cl, self.kept, self.plot.map(PlotBuilder::finish))
    }

    /// Whether row `k`, at `t` with `binding`, is one to keep.
    #[inline]
    fn keeps(&mut self, k: usize, t: f64, binding: Binding) -> bool {
        let keep = &self.keep;
        let mut yes = keep.every_row
            || keep
                .around_s
                .is_some_and(|c| (t - c).abs() <= PEAK_WINDOW_S)
            || (keep.binding_starts && binding != Binding::None && binding != self.last_binding);
        if keep.rows.get(self.next_kept) == Some(&k) {
            self.next_kept += 1;
            yes = true;
        }
        yes
    }
}

impl Recorder for Rater<'_> {
    fn start(&mut self, rows: usize) {
        if self.want_plot {
            let (t0, t1) = (self.cycle.start_s(), self.cycle.end_s());
            self.plot = Some(PlotBuilder::new(rows, t0, t1));
        }
        let kept = if self.keep.every_row {
            rows
        } else {
            // The CSV's rows, the window around the peak, and room for some binding stretches.
            let window = self.keep.around_s.map_or(0, |_| {
                (2.0 * PEAK_WINDOW_S / self.step).min(rows as f64) as usize + 2
            });
            self.keep.rows.len() + window + 64
        };
        self.kept.reset(kept.min(rows));
    }

    #[inline]
    fn record(&mut self, t: f64, v_cycle: f64, out: PlantOutputs, cmd: Command) {
        let k = self.rows;
        self.rows += 1;
        if k == 0 {
            self.max_e.1 = t;
            self.peaks = [(0.0, t); 3];
            self.x.0 = out.x;
        }
        self.x.1 = out.x;
        let e = out.v - v_cycle;
        self.sq += e * e;
        if e.abs() > self.max_e.0 || e.is_nan() {
            self.max_e = (e.abs(), t);
        }
        for (peak, f) in
            self.peaks
                .iter_mut()
                .zip([out.f_traction_applied, out.f_brake_applied, out.p_traction])
        {
            if f > peak.0 {
                *peak = (f, t);
            }
        }
        self.epa.push(t, out.v);
        self.driven.push(t, out.v);
        self.binder.push(&cmd, t);
        if let Some(p) = &mut self.plot {
            p.push(t, v_cycle, &out);
        }
        if self.keeps(k, t, cmd.binding) {
            self.kept.push(t, v_cycle, out, cmd);
        }
        self.last_binding = cmd.binding;
    }
}

/// Rates a whole closed-loop trace (tracking, EPA, J2951, peaks, binding): a [`Rater`] over its
/// rows, keeping none. The trace runs from the cycle's start to its end, as [`driver::run`]'s
/// do (J2951 compares the two over the cycle's span).
///
/// [`driver::run`]: crate::driver::run
pub fn rate_trace(cycle: &Cycle, tr: &Trace, step: f64, params: &Params, theta: f64) -> ClosedLoop {
    let mut r = Rater::new(cycle, step, params, theta, Keep::none(), false);
    r.start(tr.len());
    for (((&t, &vc), &o), &c) in tr.t.iter().zip(&tr.v_cycle).zip(&tr.out).zip(&tr.cmd) {
        r.record(t, vc, o, c);
    }
    r.finish().0
}
