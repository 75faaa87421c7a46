//! Statistics of a cycle and of its phases, exact for the cycle's linear interpolant.
//!
//! The figures are kept in SI units in memory (the Rust field names say so: `distance_m`,
//! `max_speed_mps`) and serialized in the units they are published in, each JSON name carrying
//! its unit (`distance_km`, `max_speed_kmh`, ...), so a report never converts and a reader never
//! guesses.

use serde::{Serialize, Serializer};

use crate::Cycle;

/// The EPA's two UDDS "bags" (40 CFR 86.137: the FTP's cold-transient bag is UDDS 0–505 s, its
/// stabilized bag UDDS 505–1369 s). `cycles/udds.csv` has no phase column (the regulation's file
/// has none), so a UDDS cycle gets these phases from here: `(label, end of the phase in s)`.
pub const UDDS_BAGS: [(&str, f64); 2] = [("bag_1", 505.0), ("bag_2", 1369.0)];

/// Statistics of a cycle's (or a phase's) linear interpolant.
///
/// Definitions (all exact for the interpolant):
/// - `duration_s`: last time − first time.
/// - `distance_m`: the interpolant's integral, i.e. the trapezoid rule on the samples.
/// - `max_speed_mps`: the largest sample (the interpolant's maximum is at a sample).
/// - `mean_speed_mps`: distance / duration.
/// - `moving_time_s`: the time during which the interpolant is > 0, i.e. the total length of the
///   intervals that do not have zero speed at both ends (an interval leaving or reaching a stop is
///   moving everywhere inside it). `idle_time_s` = duration − moving time: standing still;
///   `idle_share_pct` = 100 × idle time / duration.
/// - `mean_moving_speed_mps`: distance / moving time (0 if the cycle never moves).
/// - `stops`: samples at 0 whose predecessor is > 0 (transitions v > 0 → v = 0), a stop at the
///   end included (that is how the EPA counts UDDS's 17 stops).
/// - `max_accel_mps2`, `max_decel_mps2`: the largest and the most negative interval slope
///   (deceleration as a magnitude ≥ 0); 0 if there is none.
/// - `rpa_mps2`: relative positive acceleration, `∫ v a⁺ dt / distance` (the definition of the
///   WLTP and RDE regulations). On an interval of constant slope `a > 0` the integral is
///   `a ∫ v dt = (v1² − v0²) / 2`, so RPA is the sum of the positive kinetic energy increments
///   per unit mass over the distance: exact, no sampling of `a`. 0 if the distance is 0.
/// - `phases`: see [`PhaseStats`]; empty if the cycle has no phases (and for a phase itself).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CycleStats {
    /// The cycle's name (a phase's label for the figures of a phase).
    pub name: String,
    /// Number of samples.
    pub samples: usize,
    /// s.
    pub duration_s: f64,
    /// m (serialized as `distance_km`).
    #[serde(rename = "distance_km", serialize_with = "as_km")]
    pub distance_m: f64,
    /// m/s (serialized as `max_speed_kmh`).
    #[serde(rename = "max_speed_kmh", serialize_with = "as_kmh")]
    pub max_speed_mps: f64,
    /// Time of the first sample at the maximum speed, s.
    pub max_speed_t_s: f64,
    /// Distance / duration, m/s (serialized as `mean_speed_kmh`).
    #[serde(rename = "mean_speed_kmh", serialize_with = "as_kmh")]
    pub mean_speed_mps: f64,
    /// Time with speed > 0, s.
    pub moving_time_s: f64,
    /// Time standing still, s.
    pub idle_time_s: f64,
    /// Idle time / duration, % (0 for a zero-length phase).
    pub idle_share_pct: f64,
    /// Distance / moving time, m/s (serialized as `mean_moving_speed_kmh`).
    #[serde(rename = "mean_moving_speed_kmh", serialize_with = "as_kmh")]
    pub mean_moving_speed_mps: f64,
    /// Transitions v > 0 → v = 0.
    pub stops: usize,
    /// Largest interval slope, m/s².
    pub max_accel_mps2: f64,
    /// Magnitude of the most negative interval slope, m/s² (≥ 0).
    pub max_decel_mps2: f64,
    /// Relative positive acceleration `∫ v a⁺ dt / distance`, m/s².
    pub rpa_mps2: f64,
    /// Per-phase figures, in time order (not serialized when empty).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub phases: Vec<PhaseStats>,
}

/// Figures of one phase: a maximal run of consecutive samples with the same label.
///
/// An interval belongs to the phase of its **end** sample, so a phase spans from the sample before
/// its first labelled sample to its last labelled sample. For WLTC, whose sample 589 is the last
/// `low` one, this gives the GTR's phases [0, 589], [589, 1022], [1022, 1477], [1477, 1800] s.
/// (A first sample whose label differs from the second's forms a phase of zero duration.) A label
/// that recurs after another phase gives a second entry with the same name. The statistics of a
/// phase are those of the cycle cut to `[start_s, end_s]`, by the same definitions.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PhaseStats {
    /// The phase's figures; `stats.name` is its label.
    #[serde(flatten)]
    pub stats: CycleStats,
    /// s.
    pub start_s: f64,
    /// s.
    pub end_s: f64,
    /// Sum of the speeds, in km/h, of the samples labelled with this phase: the GTR 15
    /// Table A1/13 checksum of a 1 Hz cycle.
    pub checksum_kmh: f64,
}

fn as_km<S: Serializer>(m: &f64, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_f64(m / 1000.0)
}

fn as_kmh<S: Serializer>(mps: &f64, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_f64(mps * 3.6)
}

impl CycleStats {
    pub(crate) fn of(c: &Cycle) -> CycleStats {
        let n = c.time_s.len();
        let mut s = CycleStats::over(c.name.clone(), &c.time_s, &c.speed_mps, 0, n - 1);
        s.phases = match (&c.phase, regulatory_labels(c)) {
            (Some(labels), _) => phases(&c.time_s, &c.speed_mps, labels),
            (None, Some(labels)) => phases(&c.time_s, &c.speed_mps, &labels),
            (None, None) => Vec::new(),
        };
        s
    }

    /// The figures of samples `first..=last` (the intervals between them).
    fn over(name: String, ts: &[f64], vs: &[f64], first: usize, last: usize) -> CycleStats {
        let duration_s = ts[last] - ts[first];
        let mut distance_m = 0.0;
        let mut moving_time_s = 0.0;
        let mut max_accel: f64 = 0.0;
        let mut min_accel: f64 = 0.0;
        let mut positive_ke = 0.0; // Σ (v1² − v0²)/2 over accelerating intervals, J/kg
        let mut stops = 0;
        let (mut max_speed_mps, mut max_speed_t_s) = (vs[first], ts[first]);
        for i in first + 1..=last {
            let dt = ts[i] - ts[i - 1];
            let (v0, v1) = (vs[i - 1], vs[i]);
            distance_m += 0.5 * (v0 + v1) * dt;
            if v0 > 0.0 || v1 > 0.0 {
                moving_time_s += dt;
            }
            let a = (v1 - v0) / dt;
            max_accel = max_accel.max(a);
            min_accel = min_accel.min(a);
            if v1 > v0 {
                positive_ke += 0.5 * (v1 - v0) * (v1 + v0);
            }
            if v0 > 0.0 && v1 == 0.0 {
                stops += 1;
            }
            if v1 > max_speed_mps {
                (max_speed_mps, max_speed_t_s) = (v1, ts[i]);
            }
        }
        let ratio = |x: f64, y: f64| if y > 0.0 { x / y } else { 0.0 };
        let idle_time_s = duration_s - moving_time_s;
        CycleStats {
            name,
            samples: last - first + 1,
            duration_s,
            distance_m,
            max_speed_mps,
            max_speed_t_s,
            mean_speed_mps: ratio(distance_m, duration_s),
            moving_time_s,
            idle_time_s,
            idle_share_pct: 100.0 * ratio(idle_time_s, duration_s),
            mean_moving_speed_mps: ratio(distance_m, moving_time_s),
            stops,
            max_accel_mps2: max_accel,
            max_decel_mps2: -min_accel,
            rpa_mps2: ratio(positive_ke, distance_m),
            phases: Vec::new(),
        }
    }

    /// Distance, km.
    pub fn distance_km(&self) -> f64 {
        self.distance_m / 1000.0
    }

    /// Maximum speed, km/h.
    pub fn max_speed_kmh(&self) -> f64 {
        self.max_speed_mps * 3.6
    }

    /// Mean speed (distance / duration), km/h.
    pub fn mean_speed_kmh(&self) -> f64 {
        self.mean_speed_mps * 3.6
    }

    /// Mean speed while moving, km/h.
    pub fn mean_moving_speed_kmh(&self) -> f64 {
        self.mean_moving_speed_mps * 3.6
    }

    /// The first phase with this label.
    pub fn phase(&self, name: &str) -> Option<&PhaseStats> {
        self.phases.iter().find(|p| p.stats.name == name)
    }
}

impl PhaseStats {
    /// The phase's label.
    pub fn name(&self) -> &str {
        &self.stats.name
    }

    /// Distance, km.
    pub fn distance_km(&self) -> f64 {
        self.stats.distance_km()
    }

    /// Maximum speed, km/h.
    pub fn max_speed_kmh(&self) -> f64 {
        self.stats.max_speed_kmh()
    }
}

/// Labels for a cycle whose file carries none but whose regulation defines phases: a cycle with
/// the UDDS's schedule (by content, whatever its name: EPA's own `uddscol.txt` too, and not a
/// file named `udds.csv` that holds another schedule) gets its two bags ([`UDDS_BAGS`]),
/// labelled like a `phase` column would (a sample at a bag's end time belongs to that bag).
fn regulatory_labels(c: &Cycle) -> Option<Vec<String>> {
    let (first, last) = (c.time_s[0], c.time_s[c.time_s.len() - 1]);
    if first != 0.0 || last != UDDS_BAGS[1].1 {
        return None;
    }
    // Parsed once per process: stats are taken for every closed loop of a sweep.
    static UDDS: std::sync::OnceLock<Cycle> = std::sync::OnceLock::new();
    let udds = UDDS
        .get_or_init(|| Cycle::builtin("udds").expect("the embedded cycles are valid (tested)"));
    if !c.same_schedule(udds) {
        return None;
    }
    Some(
        c.time_s
            .iter()
            .map(|&t| {
                let (label, _) = UDDS_BAGS
                    .iter()
                    .find(|(_, end)| t <= *end)
                    .expect("t <= the last bag's end, checked above");
                label.to_string()
            })
            .collect(),
    )
}

fn phases(ts: &[f64], vs: &[f64], labels: &[String]) -> Vec<PhaseStats> {
    let mut out = Vec::new();
    let mut first = 0; // first sample of the current run
    while first < labels.len() {
        let mut last = first;
        while last + 1 < labels.len() && labels[last + 1] == labels[first] {
            last += 1;
        }
        // Intervals ending at samples first..=last (none ends at sample 0).
        let start = first.max(1) - 1;
        out.push(PhaseStats {
            stats: CycleStats::over(labels[first].clone(), ts, vs, start, last),
            start_s: ts[start],
            end_s: ts[last],
            checksum_kmh: vs[first..=last].iter().map(|v| v * 3.6).sum(),
        });
        first = last + 1;
    }
    out
}
