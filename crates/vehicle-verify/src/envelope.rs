//! The min/max envelope of a long series per plot column, built as the points come: the
//! closed loop's rating ([`crate::rating`]) reduces its series with it, and [`crate::plot`]
//! draws the result. Reducing a series keeps every peak visible and is no drawing.

/// Plot columns the long traces are reduced to.
pub const COLUMNS: usize = 1400;

/// The min/max envelope of `(x, y)` (x increasing) in `buckets` equal columns over `[x0, x1]`:
/// per column its first point, its minimum and maximum (in time order) and its last point.
/// [`Envelope`] over the points.
pub fn envelope(xs: &[f64], ys: &[f64], x0: f64, x1: f64, buckets: usize) -> Vec<(f64, f64)> {
    let mut e = Envelope::new(xs.len(), x0, x1, buckets);
    for (&x, &y) in xs.iter().zip(ys) {
        e.push(x, y);
    }
    e.finish()
}

/// A point `(x, y)` with its index in the series.
type Indexed = (usize, f64, f64);

/// [`envelope`] of a series that comes one point at a time, `len` points in all (known in
/// advance, as a closed loop's are): a series of at most `4 buckets` points is kept whole.
#[derive(Clone, Debug)]
pub struct Envelope {
    x0: f64,
    width: f64,
    buckets: usize,
    whole: bool,
    out: Vec<(f64, f64)>,
    /// The points pushed so far.
    i: usize,
    /// The open column: its number and its first, lowest, highest and last points.
    column: Option<(usize, [Indexed; 4])>,
}

impl Envelope {
    /// An envelope of `len` points over `[x0, x1]` in `buckets` columns.
    pub fn new(len: usize, x0: f64, x1: f64, buckets: usize) -> Self {
        let whole = len <= 4 * buckets || x1 <= x0;
        Envelope {
            x0,
            width: (x1 - x0) / buckets as f64,
            buckets,
            whole,
            out: Vec::with_capacity(if whole { len } else { 4 * buckets + 4 }),
            i: 0,
            column: None,
        }
    }

    /// The next point (x increasing).
    #[inline]
    pub fn push(&mut self, x: f64, y: f64) {
        let b = self.column_of(x);
        self.push_in(b, x, y);
    }

    /// The column `x` falls in (0 when the series is kept whole). Envelopes over the same
    /// `[x0, x1]` and columns share it.
    #[inline]
    pub fn column_of(&self, x: f64) -> usize {
        if self.whole {
            0
        } else {
            (((x - self.x0) / self.width) as usize).min(self.buckets - 1)
        }
    }

    /// [`Envelope::push`] with the point's column, from [`Envelope::column_of`].
    #[inline]
    pub fn push_in(&mut self, b: usize, x: f64, y: f64) {
        let i = self.i;
        self.i += 1;
        if self.whole {
            self.out.push((x, y));
            return;
        }
        match &mut self.column {
            Some((open, [_, lo, hi, last])) if *open == b => {
                if y < lo.2 {
                    *lo = (i, x, y);
                }
                if y > hi.2 {
                    *hi = (i, x, y);
                }
                *last = (i, x, y);
            }
            _ => {
                self.close();
                self.column = Some((b, [(i, x, y); 4]));
            }
        }
    }

    /// The points of the envelope, once every point is in.
    pub fn finish(mut self) -> Vec<(f64, f64)> {
        self.close();
        self.out
    }

    /// Writes the open column's points in time order, each once.
    fn close(&mut self) {
        if let Some((_, mut points)) = self.column.take() {
            points.sort_unstable_by_key(|p| p.0);
            let mut prev = usize::MAX;
            for (j, x, y) in points {
                if j != prev {
                    self.out.push((x, y));
                    prev = j;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// [`envelope`] as it was written for a whole series: per column a scan for its first,
    /// lowest, highest and last point.
    fn naive_envelope(xs: &[f64], ys: &[f64], x0: f64, x1: f64, buckets: usize) -> Vec<(f64, f64)> {
        if xs.len() <= 4 * buckets || x1 <= x0 {
            return xs.iter().copied().zip(ys.iter().copied()).collect();
        }
        let width = (x1 - x0) / buckets as f64;
        let mut out = Vec::with_capacity(4 * buckets + 4);
        let mut i = 0;
        while i < xs.len() {
            let b = (((xs[i] - x0) / width) as usize).min(buckets - 1);
            let start = i;
            let (mut lo, mut hi) = (i, i);
            while i < xs.len() && (((xs[i] - x0) / width) as usize).min(buckets - 1) == b {
                if ys[i] < ys[lo] {
                    lo = i;
                }
                if ys[i] > ys[hi] {
                    hi = i;
                }
                i += 1;
            }
            let last = i - 1;
            let mut idx = [start, lo, hi, last];
            idx.sort_unstable();
            let mut prev = usize::MAX;
            for j in idx {
                if j != prev {
                    out.push((xs[j], ys[j]));
                    prev = j;
                }
            }
        }
        out
    }

    /// The streaming envelope gives the whole-series scan's points, with repeated extremes, a
    /// NaN, points before and after the span, and a series short enough to keep whole.
    #[test]
    fn the_envelope_as_the_points_come_is_the_scan() {
        for (n, buckets) in [(10_000, 100), (1_000, 300), (57, 10), (3_001, 700)] {
            let xs: Vec<f64> = (0..n).map(|i| -1.0 + i as f64 * 0.013).collect();
            let mut ys: Vec<f64> = xs.iter().map(|x| (x * 3.1).sin().round()).collect();
            ys[n / 3] = f64::NAN;
            let (x0, x1) = (0.0, xs[n - 1] - 1.0);
            let got = envelope(&xs, &ys, x0, x1, buckets);
            let want = naive_envelope(&xs, &ys, x0, x1, buckets);
            assert_eq!(
                format!("{got:?}"),
                format!("{want:?}"),
                "{n} points, {buckets} columns"
            );
        }
    }

    #[test]
    fn envelope_keeps_the_extremes() {
        let xs: Vec<f64> = (0..10_000).map(|i| i as f64 * 0.01).collect();
        let mut ys = vec![0.0; xs.len()];
        ys[5_000] = 9.0;
        ys[7_001] = -3.0;
        let e = envelope(&xs, &ys, 0.0, 100.0, 100);
        assert!(e.len() <= 400);
        assert!(e.contains(&(50.0, 9.0)));
        assert!(e.iter().any(|&(_, y)| y == -3.0));
        assert!(e.windows(2).all(|w| w[0].0 < w[1].0));
    }
}
