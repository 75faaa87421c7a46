//! A minimal driver for the closed-loop benchmark: feedforward from the cycle's force demand
//! plus a proportional term on the speed error.
//!
//! Stand-in until the project's own driver is used; it only has to follow the cycle well
//! enough that the plant sees a realistic mix of accelerating, cruising, braking and stops.

use vehicle_body::cycles::Cycle;
use vehicle_body::model::Params;

/// Feedforward `m a_ref + Cr m g + k v_ref²` (the paper's demand, Eq. 1 rearranged, at the
/// reference over the coming step) plus `kp (v_ref - v)`; positive is traction, negative brake.
/// At standstill with the reference at zero it holds the car with `hold_brake`.
pub struct Driver {
    m: f64,
    roll: f64,
    k: f64,
    /// Proportional gain, N per m/s.
    pub kp: f64,
    /// Brake force while the reference is standing still, N.
    pub hold_brake: f64,
    /// Index of the cycle interval the last lookup was in (time only moves forward).
    cursor: usize,
}

impl Driver {
    pub fn new(p: &Params) -> Driver {
        Driver {
            m: p.m,
            roll: p.cr * p.m * p.g,
            k: p.drag_k(),
            // A 1 s time constant on the speed error: m / 1 s.
            kp: p.m,
            hold_brake: 500.0,
            cursor: 1,
        }
    }

    /// Back to the start of a cycle.
    pub fn restart(&mut self) {
        self.cursor = 1;
    }

    /// The cycle's linear interpolant at `t`, looked up from the last position (amortised O(1)
    /// for increasing `t`, unlike a binary search per call).
    #[inline]
    pub fn reference_speed(&mut self, cycle: &Cycle, t: f64) -> f64 {
        let (ts, vs) = (cycle.time_s(), cycle.speed_mps());
        let last = ts.len() - 1;
        if t <= ts[0] {
            return vs[0];
        }
        if t >= ts[last] {
            return vs[last];
        }
        if ts[self.cursor - 1] > t {
            self.cursor = 1;
        }
        while ts[self.cursor] <= t {
            self.cursor += 1;
        }
        let j = self.cursor;
        let (t0, t1, v0, v1) = (ts[j - 1], ts[j], vs[j - 1], vs[j]);
        v0 + (v1 - v0) * ((t - t0) / (t1 - t0))
    }

    /// `(F_traction, F_brake)` for the step from `t` by `h` at measured speed `v`.
    #[inline]
    pub fn command(&mut self, cycle: &Cycle, t: f64, h: f64, v: f64) -> (f64, f64) {
        let v_now = self.reference_speed(cycle, t);
        let v_next = self.reference_speed(cycle, t + h);
        if v_now == 0.0 && v_next == 0.0 && v.abs() < 0.05 {
            return (0.0, self.hold_brake);
        }
        let a_ref = (v_next - v_now) / h;
        let v_mid = 0.5 * (v_now + v_next);
        let f = self.m * a_ref + self.roll + self.k * v_mid * v_mid + self.kp * (v_next - v);
        if f >= 0.0 { (f, 0.0) } else { (0.0, -f) }
    }
}
