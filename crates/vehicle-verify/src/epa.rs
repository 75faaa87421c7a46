//! The EPA speed tolerance of a driven trace against its schedule.
//!
//! 40 CFR 86.115-78(c): at each time `t` the driven speed must lie within
//!
//! ```text
//! [ min of the schedule over [t − 1 s, t + 1 s] − 2 mph ,  max of the schedule over [t − 1 s, t + 1 s] + 2 mph ]
//! ```
//!
//! The schedule is read as its linear interpolant ([`Cycle::speed_at`]), whose extremes over a
//! window are at the window's ends or at samples inside it, so the band is exact. The window is
//! clipped to the cycle (the schedule holds its end values outside it, which changes nothing).
//!
//! The regulation lets excursions shorter than 2 s pass "on any occasion" (gear changes); this
//! check is **strict**: every excursion counts as a violation, however short. The driven trace is
//! checked at its samples (the communication points); each sample stands for the time cell around
//! it (half-way to its neighbours), so a violation's duration is the sum of its samples' cells.

use serde::Serialize;

use drive_cycles::Cycle;

/// 2 mph in m/s (the mile per hour is exactly 0.44704 m/s).
pub const TWO_MPH_MPS: f64 = 2.0 * 0.44704;

/// The tolerance: speed and time half-widths.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Tolerance {
    /// Speed tolerance, m/s (2 mph).
    pub speed_mps: f64,
    /// Time window half-width, s (1 s).
    pub time_s: f64,
}

impl Default for Tolerance {
    fn default() -> Self {
        Tolerance {
            speed_mps: TWO_MPH_MPS,
            time_s: 1.0,
        }
    }
}

/// One excursion: a maximal run of consecutive samples outside the band.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Violation {
    /// First violating sample, s.
    pub start_s: f64,
    /// Last violating sample, s.
    pub end_s: f64,
    /// Total time of its samples' cells, s.
    pub duration_s: f64,
    /// Largest distance outside the band, m/s (positive).
    pub worst_mps: f64,
    /// When, s.
    pub worst_t_s: f64,
    /// True if the worst point was above the band (too fast), false if below.
    pub above: bool,
}

/// The result of the check.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct EpaResult {
    /// The excursions, in time order.
    pub violations: Vec<Violation>,
    /// Their total duration, s.
    pub total_time_s: f64,
    /// Samples outside the band.
    pub samples_outside: usize,
    /// Samples checked.
    pub samples: usize,
    /// Smallest margin to the band over all samples, m/s (negative when outside).
    pub min_margin_mps: f64,
    /// When, s.
    pub min_margin_t_s: f64,
}

/// The schedule's band `(low, high)` at `t`, m/s.
pub fn band(cycle: &Cycle, t: f64, tol: Tolerance) -> (f64, f64) {
    Window::new(cycle).band(t, tol)
}

/// Min and max of the schedule's interpolant over `[a, b]` clipped to the cycle.
pub fn window_extremes(cycle: &Cycle, a: f64, b: f64) -> (f64, f64) {
    Window::new(cycle).extremes(a, b)
}

/// Where in the cycle the last window was: for windows that move forward in time (a trace's
/// samples), each lookup walks on from there instead of searching the whole schedule, and the
/// extremes of the samples inside the window are kept until a sample enters or leaves it. The
/// results are those of a fresh search, bit for bit, wherever the window is: min and max do not
/// depend on the order they are taken in, as no value is NaN (the window is clipped to the
/// cycle, whose speeds are finite) or `-0.0` (the cycle's zeros are `+0.0`, and so are the
/// interpolant's).
#[derive(Clone, Copy, Debug)]
pub struct Window<'c> {
    cycle: &'c Cycle,
    /// [`Cycle::speed_at_near`]'s hints for the window's two ends.
    a: usize,
    b: usize,
    /// The samples inside the window are `first..end`: the first after its start, the first
    /// at or after its end.
    first: usize,
    end: usize,
    /// Their min and max (`+inf`, `-inf` when there are none).
    lo: f64,
    hi: f64,
}

impl<'c> Window<'c> {
    /// A window on `cycle`, with no lookup yet.
    pub fn new(cycle: &'c Cycle) -> Self {
        Window {
            cycle,
            a: 0,
            b: 0,
            first: 0,
            end: 0,
            lo: f64::INFINITY,
            hi: f64::NEG_INFINITY,
        }
    }

    /// [`band`], from this cursor.
    #[inline]
    pub fn band(&mut self, t: f64, tol: Tolerance) -> (f64, f64) {
        let (lo, hi) = self.extremes(t - tol.time_s, t + tol.time_s);
        (lo - tol.speed_mps, hi + tol.speed_mps)
    }

    /// A band inside [`Window::band`]'s, from the samples strictly inside the window alone
    /// (their min and max, without the interpolant at the window's ends): `(+inf, -inf)`, empty,
    /// when no sample is inside. It walks the window as `band` does, without its two
    /// interpolations and their divisions; a speed inside it by some margin is inside the band
    /// by at least that margin, so [`check`] needs the exact band only for the other samples.
    #[inline(always)]
    fn inner_band(&mut self, t: f64, tol: Tolerance) -> (f64, f64) {
        let (a, b) = self.clip(t - tol.time_s, t + tol.time_s);
        let (lo, hi) = self.samples_within(a, b);
        (lo - tol.speed_mps, hi + tol.speed_mps)
    }

    /// [`window_extremes`], from this cursor.
    #[inline(always)]
    pub fn extremes(&mut self, a: f64, b: f64) -> (f64, f64) {
        let (a, b) = self.clip(a, b);
        let (slo, shi) = self.samples_within(a, b);
        let (va, vb) = (
            self.cycle.speed_at_near(a, &mut self.a),
            self.cycle.speed_at_near(b, &mut self.b),
        );
        let (lo, hi) = if va < vb { (va, vb) } else { (vb, va) };
        (lesser(lo, slo), greater(hi, shi))
    }

    /// `[a, b]` clipped to the cycle.
    #[inline(always)]
    fn clip(&self, a: f64, b: f64) -> (f64, f64) {
        let a = a.max(self.cycle.start_s());
        (a, b.min(self.cycle.end_s()).max(a))
    }

    /// Min and max of the samples strictly inside `(a, b)` (`+inf`, `-inf` when there are
    /// none), kept until a sample enters or leaves the window.
    #[inline(always)]
    fn samples_within(&mut self, a: f64, b: f64) -> (f64, f64) {
        let (ts, vs) = (self.cycle.time_s(), self.cycle.speed_mps());
        // The first sample after `a` (`partition_point(x <= a)`) and the first at or after `b`
        // (`partition_point(x < b)`, not before the first): walk on from the last ones while
        // the window moves forward, search when it went back.
        let mut i = self.first;
        if i == 0 || ts[i - 1] <= a {
            while i < ts.len() && ts[i] <= a {
                i += 1;
            }
        } else {
            i = ts.partition_point(|&x| x <= a);
        }
        let mut e = self.end.max(i);
        if e == i || ts[e - 1] < b {
            while e < ts.len() && ts[e] < b {
                e += 1;
            }
        } else {
            e = i + ts[i..].partition_point(|&x| x < b);
        }
        if (i, e) != (self.first, self.end) {
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for &v in &vs[i..e] {
                lo = lo.min(v);
                hi = hi.max(v);
            }
            (self.first, self.end, self.lo, self.hi) = (i, e, lo, hi);
        }
        (self.lo, self.hi)
    }
}

/// `x.min(y)` for values that are neither NaN nor `-0.0` (the window's, see [`Window`]): one
/// compare, without `f64::min`'s NaN handling.
#[inline(always)]
fn lesser(x: f64, y: f64) -> f64 {
    if y < x { y } else { x }
}

/// `x.max(y)`, as [`lesser`].
#[inline(always)]
fn greater(x: f64, y: f64) -> f64 {
    if y > x { y } else { x }
}

/// Checks the driven trace `(t, v)` (strictly increasing times) against `cycle`: [`Checker`]
/// over its samples.
pub fn check(cycle: &Cycle, t: &[f64], v: &[f64], tol: Tolerance) -> EpaResult {
    assert_eq!(t.len(), v.len(), "one speed per time");
    let mut c = Checker::new(cycle, tol);
    for (&t, &v) in t.iter().zip(v) {
        c.push(t, v);
    }
    c.finish()
}

/// [`check`] of a trace that comes one sample at a time (strictly increasing times), so the
/// closed loop can be checked as it runs, without keeping its speeds. A sample is settled when
/// the next one arrives: its time cell reaches half-way to it.
#[derive(Clone, Debug)]
pub struct Checker<'c> {
    tol: Tolerance,
    window: Window<'c>,
    r: EpaResult,
    open: Option<Violation>,
    /// The sample before the pending one (the pending one itself at the start).
    prev_t: f64,
    /// The last sample pushed, settled by the next.
    pending: Option<(f64, f64)>,
}

impl<'c> Checker<'c> {
    /// A check of a trace against `cycle`, with no sample yet.
    pub fn new(cycle: &'c Cycle, tol: Tolerance) -> Self {
        Checker {
            tol,
            window: Window::new(cycle),
            r: EpaResult {
                min_margin_mps: f64::INFINITY,
                ..EpaResult::default()
            },
            open: None,
            prev_t: f64::NAN,
            pending: None,
        }
    }

    /// The next sample: time `t` (after the last one's), speed `v`.
    #[inline]
    pub fn push(&mut self, t: f64, v: f64) {
        match self.pending.replace((t, v)) {
            Some((ti, vi)) => self.settle(ti, vi, t),
            None => {
                self.prev_t = t;
                self.r.min_margin_t_s = t;
            }
        }
    }

    /// The result, once every sample is in.
    pub fn finish(mut self) -> EpaResult {
        if let Some((t, v)) = self.pending.take() {
            self.settle(t, v, t);
        }
        self.r.violations.extend(self.open.take());
        self.r
    }

    /// Rates sample `(t, v)`, whose neighbours are at `prev_t` and `next` (itself at the ends).
    #[inline]
    fn settle(&mut self, t: f64, v: f64, next: f64) {
        let (tol, r) = (self.tol, &mut self.r);
        let prev = std::mem::replace(&mut self.prev_t, t);
        r.samples += 1;
        // Most samples are well inside: the samples' band, inside the exact one, settles them.
        // Rounding is monotone, so this margin is at most the exact one: a sample it puts
        // inside, and not nearer than the smallest margin so far, changes nothing below but
        // closing an excursion. (A NaN speed fails both compares.)
        let (lo, hi) = self.window.inner_band(t, tol);
        let at_least = (v - lo).min(hi - v);
        if at_least >= 0.0 && at_least >= r.min_margin_mps {
            r.violations.extend(self.open.take());
            return;
        }
        let (lo, hi) = self.window.band(t, tol);
        let margin = (v - lo).min(hi - v);
        if margin < r.min_margin_mps || margin.is_nan() {
            r.min_margin_mps = margin;
            r.min_margin_t_s = t;
        }
        // NaN speeds are outside (`!(margin >= 0)`).
        if margin >= 0.0 {
            r.violations.extend(self.open.take());
            return;
        }
        r.samples_outside += 1;
        let w = 0.5 * (next - prev);
        r.total_time_s += w;
        let out = -margin;
        let above = v > hi;
        let viol = self.open.get_or_insert(Violation {
            start_s: t,
            end_s: t,
            duration_s: 0.0,
            worst_mps: out,
            worst_t_s: t,
            above,
        });
        viol.end_s = t;
        viol.duration_s += w;
        if out > viol.worst_mps || out.is_nan() {
            viol.worst_mps = out;
            viol.worst_t_s = t;
            viol.above = above;
        }
    }
}

impl Violation {
    /// E.g. `t = 12.0–13.5 s (1.5 s), up to 4.2 km/h below the band at t = 13.0 s`.
    pub fn describe(&self) -> String {
        format!(
            "t = {:.2}–{:.2} s ({:.2} s), up to {:.2} km/h {} the band at t = {:.2} s",
            self.start_s,
            self.end_s,
            self.duration_s,
            self.worst_mps * 3.6,
            if self.above { "above" } else { "below" },
            self.worst_t_s
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The band by its definition: the interpolant at the clipped window's ends and every
    /// sample strictly inside, found by a full scan.
    fn naive_band(cycle: &Cycle, t: f64, tol: Tolerance) -> (f64, f64) {
        let a = (t - tol.time_s).max(cycle.start_s());
        let b = (t + tol.time_s).min(cycle.end_s()).max(a);
        let (va, vb) = (cycle.speed_at(a), cycle.speed_at(b));
        let (mut lo, mut hi) = (va.min(vb), va.max(vb));
        for (&x, &v) in cycle.time_s().iter().zip(cycle.speed_mps()) {
            if a < x && x < b {
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
        (lo - tol.speed_mps, hi + tol.speed_mps)
    }

    /// [`check`] by its definition: the exact band at every sample, from a full scan.
    fn naive_check(cycle: &Cycle, t: &[f64], v: &[f64], tol: Tolerance) -> EpaResult {
        let n = t.len();
        let mut r = EpaResult {
            samples: n,
            min_margin_mps: f64::INFINITY,
            min_margin_t_s: t.first().copied().unwrap_or(0.0),
            ..EpaResult::default()
        };
        let mut open: Option<Violation> = None;
        for i in 0..n {
            let (lo, hi) = naive_band(cycle, t[i], tol);
            let margin = (v[i] - lo).min(hi - v[i]);
            if margin < r.min_margin_mps || margin.is_nan() {
                (r.min_margin_mps, r.min_margin_t_s) = (margin, t[i]);
            }
            if margin >= 0.0 {
                r.violations.extend(open.take());
                continue;
            }
            r.samples_outside += 1;
            let w = 0.5 * (t[(i + 1).min(n - 1)] - t[i.saturating_sub(1)]);
            r.total_time_s += w;
            let viol = open.get_or_insert(Violation {
                start_s: t[i],
                end_s: t[i],
                duration_s: 0.0,
                worst_mps: -margin,
                worst_t_s: t[i],
                above: v[i] > hi,
            });
            viol.end_s = t[i];
            viol.duration_s += w;
            if -margin > viol.worst_mps || margin.is_nan() {
                (viol.worst_mps, viol.worst_t_s, viol.above) = (-margin, t[i], v[i] > hi);
            }
        }
        r.violations.extend(open);
        r
    }

    /// The check, which settles most samples without the exact band, gives the definition's
    /// result bit for bit: on traces inside the band, with excursions above and below it, and
    /// with a NaN speed, at steps that do and do not divide the schedule.
    #[test]
    fn the_check_is_the_definition() {
        let tol = Tolerance::default();
        for cycle in Cycle::builtins() {
            let (start, end) = (cycle.start_s(), cycle.end_s());
            for (h, wobble, nan) in [(0.01, 0.5, false), (0.07, 1.3, false), (0.3, 2.5, true)] {
                let n = ((end - start) / h) as usize;
                let t: Vec<f64> = (0..=n).map(|k| start + k as f64 * h).collect();
                let mut v: Vec<f64> = t
                    .iter()
                    .map(|&x| cycle.speed_at(x - 0.4) + wobble * (x / 23.0).sin())
                    .collect();
                if nan {
                    v[n / 2] = f64::NAN;
                }
                let (got, want) = (check(&cycle, &t, &v, tol), naive_check(&cycle, &t, &v, tol));
                assert!(
                    !want.violations.is_empty() || wobble < 1.0,
                    "{}: the trace leaves the band",
                    cycle.name()
                );
                assert_eq!(
                    format!("{got:?}"),
                    format!("{want:?}"),
                    "{} at h = {h}",
                    cycle.name()
                );
            }
        }
    }

    /// The cursor gives a fresh search's band bit for bit, on a trace's forward walk and when
    /// the window jumps back or far ahead.
    #[test]
    fn the_cursor_is_a_fresh_search() {
        for cycle in Cycle::builtins() {
            let tol = Tolerance::default();
            let (start, end) = (cycle.start_s(), cycle.end_s());
            let mut w = Window::new(&cycle);
            let mut t = start - 2.0;
            let mut k = 0u64;
            while t < end + 2.0 {
                // Forward by 0.01 to 0.3 s (15 s per 97 samples), 5 s back every 97 samples.
                k += 1;
                t += 0.01 + 0.29 * ((k * 7919 % 100) as f64 / 100.0);
                if k % 97 == 0 {
                    t -= 5.0;
                }
                let (lo, hi) = w.band(t, tol);
                let (flo, fhi) = naive_band(&cycle, t, tol);
                assert_eq!(
                    (lo.to_bits(), hi.to_bits()),
                    (flo.to_bits(), fhi.to_bits()),
                    "{} at t = {t}",
                    cycle.name()
                );
            }
        }
    }
}
