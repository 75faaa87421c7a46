//! SAE J2951 drive-quality ratings of a driven trace against its target (the schedule).
//!
//! SAE J2951 (*Drive Quality Evaluation for Chassis Dynamometer Testing*) is not free to read;
//! the definitions below are those of the standard as implemented in the US EPA's ALPHA vehicle
//! model (`REVS_SAEJ2951.m`) and summarised in public guides to the standard. Subscript `t` is the
//! target (schedule), `d` the driven trace.
//!
//! 1. **Sampling.** Both traces at 10 Hz (`Δt = 0.1 s`), linearly interpolated
//!    ([`resample`]).
//! 2. **Filter.** Each speed trace passes twice through a centred 5-point moving average; in each
//!    pass the first two and last two samples are set to 0 (drive cycles stand still there).
//! 3. **Truncation.** Filtered speeds `≤ 0.03 m/s` are set to 0, each trace by its own speed.
//!    (ALPHA zeroes the target where the *driven* speed is low, which looks like a slip; here each
//!    trace is truncated on its own.)
//! 4. **Acceleration** `a_i = (v_{i+1} − v_{i−1}) / (2 Δt)` (0 at the ends); **distance**
//!    increments `d_i = v_i Δt`, distance `D = Σ d_i`.
//! 5. **Road load** `F_RL(v) = A + B v + C v²` and **inertia force** `F_I = M a`. Here the road
//!    load is the model's own, `A = Cr m g cos θ + m g sin θ`, `B = 0`, `C = ½ ρ_a C_d A_f`, and
//!    the inertia mass is the model's mass `M = m` (J2951 uses the equivalent test weight plus
//!    1.5 % for rotating parts; the model has no rotating inertia).
//!
//! The ratings (all in %, positive when the driven trace does more than the target):
//!
//! - **IWR**, inertial work rating: `IW = Σ_{F_I,i ≥ 0} F_I,i d_i` (positive inertial work only),
//!   `IWR = (IW_d − IW_t) / IW_t`.
//! - **ER**, energy rating, from the cycle energy `CE = Σ max(F_RL,i + F_I,i, 0) d_i` (positive
//!   tractive work only): `ER = (CE_d − CE_t) / CE_t`.
//! - **DR**, distance rating: `DR = (D_d − D_t) / D_t`.
//! - **EER**, energy economy rating: `EER = 1 − (1 + DR) / (1 + ER)`, the relative excess of
//!   tractive energy per distance.
//! - **ASCR**, absolute speed change rating: `ASC = Σ |a_i| Δt`, `ASCR = (ASC_d − ASC_t) / ASC_t`.
//! - **RMSSE**, root mean squared speed error: `√(Σ (v_d,i − v_t,i)² / N)` over all filtered
//!   samples (J2951 states it in mph; here m/s, km/h and mph).
//!
//! A rating whose denominator is 0 (a target that never moves) is NaN.

use serde::Serialize;

/// J2951's sample period, s.
pub const DT_S: f64 = 0.1;
/// Filtered speeds at or below this are set to 0, m/s.
pub const TRUNCATE_MPS: f64 = 0.03;

/// The road load of the ratings, `F_RL = A + B v + C v²` (the physics' one definition).
pub use vehicle_physics::RoadLoadCoefficients as RoadLoad;

/// The ratings and the sums they come from.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Ratings {
    /// Inertial work rating, %.
    pub iwr_pct: f64,
    /// Absolute speed change rating, %.
    pub ascr_pct: f64,
    /// Energy economy rating, %.
    pub eer_pct: f64,
    /// Energy rating, %.
    pub er_pct: f64,
    /// Distance rating, %.
    pub dr_pct: f64,
    /// Root mean squared speed error, m/s.
    pub rmsse_mps: f64,
    /// Target inertial work, J.
    pub iw_target_j: f64,
    /// Driven inertial work, J.
    pub iw_driven_j: f64,
    /// Target cycle energy, J.
    pub ce_target_j: f64,
    /// Driven cycle energy, J.
    pub ce_driven_j: f64,
    /// Target distance, m.
    pub d_target_m: f64,
    /// Driven distance, m.
    pub d_driven_m: f64,
    /// Target absolute speed change, m/s.
    pub asc_target_mps: f64,
    /// Driven absolute speed change, m/s.
    pub asc_driven_mps: f64,
    /// Samples (10 Hz).
    pub samples: usize,
}

impl Ratings {
    /// RMSSE in km/h.
    pub fn rmsse_kmh(&self) -> f64 {
        self.rmsse_mps * 3.6
    }

    /// RMSSE in mph, J2951's unit.
    pub fn rmsse_mph(&self) -> f64 {
        self.rmsse_mps / 0.44704
    }
}

/// `f` sampled every `dt` from `t0` to `t1` (the last sample at or before `t1`).
pub fn sample(t0: f64, t1: f64, dt: f64, mut f: impl FnMut(f64) -> f64) -> Vec<f64> {
    (0..samples(t0, t1, dt))
        .map(|i| f(sample_time(t0, dt, i)))
        .collect()
}

/// How many samples [`sample`] takes from `t0` to `t1` at `dt`.
fn samples(t0: f64, t1: f64, dt: f64) -> usize {
    ((t1 - t0) / dt + 1e-9).floor() as usize + 1
}

/// The time of [`sample`]'s `i`-th sample.
#[inline]
fn sample_time(t0: f64, dt: f64, i: usize) -> f64 {
    t0 + i as f64 * dt
}

/// The piecewise-linear interpolant of `(t, v)` sampled every `dt` from `t[0]` to the end
/// (held beyond the ends). `t` strictly increasing. [`Resampler`] over its points.
pub fn resample(t: &[f64], v: &[f64], dt: f64) -> Vec<f64> {
    assert!(!t.is_empty() && t.len() == v.len());
    let mut r = Resampler::new(t[0], t[t.len() - 1], dt);
    for (&t, &v) in t.iter().zip(v) {
        r.push(t, v);
    }
    r.finish()
}

/// [`resample`] of a trace that comes one point at a time, from `t0` to `t1` (its first and
/// last times, known in advance as a closed loop's are): each sample time is interpolated as
/// soon as a point after it has arrived.
#[derive(Clone, Debug)]
pub struct Resampler {
    t0: f64,
    dt: f64,
    /// Sample times: `t0 + i dt` for `i < n`, as [`sample`] takes them.
    n: usize,
    out: Vec<f64>,
    /// The last point pushed.
    last: Option<(f64, f64)>,
}

impl Resampler {
    /// Room for every sample of `[t0, t1]` at `dt`.
    pub fn new(t0: f64, t1: f64, dt: f64) -> Self {
        let n = samples(t0, t1, dt);
        Resampler {
            t0,
            dt,
            n,
            out: Vec::with_capacity(n),
            last: None,
        }
    }

    /// The next point (times strictly increasing, the first at `t0`).
    #[inline]
    pub fn push(&mut self, t: f64, v: f64) {
        if let Some((ta, va)) = self.last {
            // The sample times before `t` lie on `[ta, t)`: after `ta` interpolated, at or
            // before it (only the first, at `t0`) held.
            while self.out.len() < self.n {
                let x = sample_time(self.t0, self.dt, self.out.len());
                if x >= t {
                    break;
                }
                self.out.push(if x <= ta {
                    va
                } else {
                    va + (v - va) * ((x - ta) / (t - ta))
                });
            }
        }
        self.last = Some((t, v));
    }

    /// The samples, once every point is in: the last point held to the end.
    pub fn finish(mut self) -> Vec<f64> {
        if let Some((_, v)) = self.last {
            self.out.resize(self.n, v);
        }
        self.out
    }
}

/// One pass of J2951's centred 5-point moving average (ends set to 0).
fn smooth(v: &[f64]) -> Vec<f64> {
    let n = v.len();
    let mut out = vec![0.0; n];
    for i in 2..n.saturating_sub(2) {
        out[i] = (v[i - 2] + v[i - 1] + v[i] + v[i + 1] + v[i + 2]) / 5.0;
    }
    out
}

/// Filtered, truncated speeds (steps 2 and 3 of the [module documentation](self)).
pub fn filter(v: &[f64]) -> Vec<f64> {
    let mut f = smooth(&smooth(v));
    for x in &mut f {
        if *x <= TRUNCATE_MPS {
            *x = 0.0;
        }
    }
    f
}

/// Per-trace sums: (inertial work, cycle energy, distance, absolute speed change).
fn sums(v: &[f64], dt: f64, road: RoadLoad, mass: f64) -> (f64, f64, f64, f64) {
    let n = v.len();
    let (mut iw, mut ce, mut d, mut asc) = (0.0, 0.0, 0.0, 0.0);
    for i in 0..n {
        let a = if i >= 1 && i + 1 < n {
            (v[i + 1] - v[i - 1]) / (2.0 * dt)
        } else {
            0.0
        };
        let di = v[i] * dt;
        let fi = mass * a;
        if fi >= 0.0 {
            iw += fi * di;
        }
        ce += (road.at(v[i]) + fi).max(0.0) * di;
        d += di;
        asc += a.abs() * dt;
    }
    (iw, ce, d, asc)
}

/// The ratings of `driven` against `target`, both sampled at [`DT_S`] on the same grid.
pub fn rate(target: &[f64], driven: &[f64], road: RoadLoad, mass: f64) -> Ratings {
    assert_eq!(target.len(), driven.len(), "both traces on one grid");
    let (vt, vd) = (filter(target), filter(driven));
    let (iw_t, ce_t, d_t, asc_t) = sums(&vt, DT_S, road, mass);
    let (iw_d, ce_d, d_d, asc_d) = sums(&vd, DT_S, road, mass);
    let rel = |d: f64, t: f64| if t != 0.0 { (d - t) / t } else { f64::NAN };
    let (er, dr) = (rel(ce_d, ce_t), rel(d_d, d_t));
    let n = vt.len();
    let sq: f64 = vt.iter().zip(&vd).map(|(t, d)| (d - t) * (d - t)).sum();
    Ratings {
        iwr_pct: 100.0 * rel(iw_d, iw_t),
        ascr_pct: 100.0 * rel(asc_d, asc_t),
        eer_pct: 100.0 * (1.0 - (1.0 + dr) / (1.0 + er)),
        er_pct: 100.0 * er,
        dr_pct: 100.0 * dr,
        rmsse_mps: if n > 0 {
            (sq / n as f64).sqrt()
        } else {
            f64::NAN
        },
        iw_target_j: iw_t,
        iw_driven_j: iw_d,
        ce_target_j: ce_t,
        ce_driven_j: ce_d,
        d_target_m: d_t,
        d_driven_m: d_d,
        asc_target_mps: asc_t,
        asc_driven_mps: asc_d,
        samples: n,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// [`resample`] by its definition: for each sample time, a search for the segment.
    fn naive_resample(t: &[f64], v: &[f64], dt: f64) -> Vec<f64> {
        sample(t[0], t[t.len() - 1], dt, |x| {
            let j = t.partition_point(|&s| s <= x).max(1) - 1;
            if j + 1 >= t.len() || x <= t[j] {
                v[j]
            } else {
                v[j] + (v[j + 1] - v[j]) * ((x - t[j]) / (t[j + 1] - t[j]))
            }
        })
    }

    /// The streaming resampler gives the definition's samples bit for bit: at communication
    /// steps finer and coarser than the sample step, on it and off it, and for one point.
    #[test]
    fn resampling_as_the_points_come_is_the_definition() {
        for (h, n) in [
            (0.01, 5000),
            (0.1, 700),
            (0.07, 900),
            (0.3, 200),
            (2.5, 30),
            (1.0, 1),
        ] {
            let t: Vec<f64> = (0..n).map(|k| 3.0 + k as f64 * h).collect();
            let v: Vec<f64> = t.iter().map(|x| (x * 0.37).sin() * 20.0 + 20.0).collect();
            let got = resample(&t, &v, DT_S);
            let want = naive_resample(&t, &v, DT_S);
            assert_eq!(got.len(), want.len(), "h = {h}");
            for (i, (a, b)) in got.iter().zip(&want).enumerate() {
                assert_eq!(a.to_bits(), b.to_bits(), "h = {h}, sample {i}");
            }
        }
    }
}
