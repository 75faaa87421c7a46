//! `DriveCycle.fmu`: the shipped drive cycles as an FMI 2.0 Co-Simulation FMU, the source of the
//! test bench `fmus/VehicleTestBench.ssp`.
//!
//! The FMU carries the workspace's `cycles/` (the one copy of the data, packed by
//! `fmu_package::registry::DRIVE_CYCLE`) in its `resources/` and reads the chosen cycle from there
//! with the [`drive_cycles`] reader at initialization, so the cycle it plays is the file a user
//! can open, and the same reading `verify` makes of it.
//!
//! Outputs at every communication point `t`: `v_ref` = the linear interpolant
//! ([`Cycle::speed_at_near`], bit for bit what `verify` reads), `a_ref` = the slope of the
//! interval that starts at or before `t` ([`Cycle::slope_at_near`]), `done` = `t` at or past the
//! end, `theta_ref` = 0 (no shipped cycle carries grade). A communication point within
//! [`SNAP_S`] of a sample time is read at that sample time: importers add the step up in
//! floating point (fmpy: `time += h`), and 100 steps of 0.01 s make 0.9999999999999999 s, where
//! `a_ref` would otherwise still be the slope of the interval that is ending.
#![deny(unsafe_op_in_unsafe_fn)]

use std::path::PathBuf;

use drive_cycles::{BUILTIN_NAMES, Cycle};
use fmi2_export::glue::{Environment, Model, ModelError, Step, Values};
use fmi2_export::table::{ModelInfo, Start};

fmi2_export::include_interface!();

pub use generated::{MODEL_INFO, boolean, integer, real, vars, vr};

/// A communication point this close to a sample time (s) is read at the sample time: far below
/// any step an importer uses (the cycles are sampled at 1 s), far above the drift of a time
/// summed from steps (`t += 0.01` drifts by 1.5e-9 s over the 180 000 steps of WLTC).
pub const SNAP_S: f64 = 1e-6;

/// The file in `resources/` of cycle code `code` (1-based, the order of [`BUILTIN_NAMES`]).
pub fn cycle_file(code: i32) -> Option<String> {
    let i = usize::try_from(code).ok()?.checked_sub(1)?;
    BUILTIN_NAMES.get(i).map(|n| format!("{n}.csv"))
}

/// The DriveCycle FMU's per-instance data: where its resources are, the cycle loaded, and the
/// interval cursors of the lookups (so that each costs O(1) along a run).
pub struct DriveCycle {
    resources: PathBuf,
    loaded: Option<(i32, Cycle)>,
    speed_hint: usize,
    slope_hint: usize,
}

impl DriveCycle {
    /// Loads cycle `code` unless it is the one loaded.
    fn load(&mut self, code: i32) -> Result<&Cycle, ModelError> {
        if self.loaded.as_ref().is_none_or(|(c, _)| *c != code) {
            let file = cycle_file(code).ok_or_else(|| {
                format!("cycle = {code}: not 1 (UDDS), 2 (HWFET) or 3 (WLTC class 2)")
            })?;
            let cycle = Cycle::from_csv_path(self.resources.join(&file))?;
            self.loaded = Some((code, cycle));
            self.speed_hint = 0;
            self.slope_hint = 0;
        }
        Ok(&self.loaded.as_ref().expect("just loaded").1)
    }

    /// Writes the outputs at time `t` from the loaded cycle.
    fn write_outputs(&mut self, values: &mut Values, t: f64) {
        let Some((_, c)) = &self.loaded else {
            return;
        };
        let t = snap(c, t);
        vars::Outputs {
            v_ref: c.speed_at_near(t, &mut self.speed_hint),
            a_ref: c.slope_at_near(t, &mut self.slope_hint),
            theta_ref: 0.0,
            done: t >= c.end_s(),
        }
        .store(values);
        vars::CalculatedParameters { t_end: c.end_s() }.store(values);
    }
}

/// `t`, or the sample time within [`SNAP_S`] of it.
fn snap(c: &Cycle, t: f64) -> f64 {
    let ts = c.time_s();
    let j = ts.partition_point(|&x| x < t);
    [j.checked_sub(1), Some(j)]
        .into_iter()
        .flatten()
        .filter_map(|i| ts.get(i))
        .find(|&&s| (s - t).abs() <= SNAP_S)
        .copied()
        .unwrap_or(t)
}

/// The time the outputs are at: the start of the schedule before the first step. (The glue
/// gives a model no start time at initialization; the schedule's time is the simulation time,
/// and every run of the bench starts at 0.)
const INITIAL_T: f64 = 0.0;

impl Model for DriveCycle {
    const INFO: &'static ModelInfo = &MODEL_INFO;

    fn instantiate(env: &Environment<'_>) -> Result<Self, ModelError> {
        let resources = env.resource_dir.clone().ok_or_else(|| {
            format!(
                "the cycles are read from the FMU's resources/, but fmuResourceLocation is {}",
                env.resource_location
                    .map_or("missing".to_string(), |l| format!(
                        "{l:?}, not a local file: URI"
                    ))
            )
        })?;
        Ok(DriveCycle {
            resources,
            loaded: None,
            speed_hint: 0,
            slope_hint: 0,
        })
    }

    fn initialize(&mut self, values: &mut Values) -> Result<(), ModelError> {
        let vars::Parameters { cycle } = vars::Parameters::load(values);
        self.load(cycle)?;
        self.write_outputs(values, INITIAL_T);
        Ok(())
    }

    fn update_outputs(&mut self, _values: &mut Values) {
        // No inputs: nothing changes between steps.
    }

    fn do_step(&mut self, values: &mut Values, step: Step<'_>) -> Result<(), ModelError> {
        let Step { t, h, events } = step;
        let was_done = values.boolean[boolean::DONE];
        self.write_outputs(values, t + h);
        if let Some(log) = events {
            if !was_done && values.boolean[boolean::DONE] {
                log(format!(
                    "step from t = {t} by {h}: the cycle ended at {} s",
                    values.real[real::T_END]
                ));
            }
        }
        Ok(())
    }

    fn restored(&mut self, values: &Values, initialized: bool) -> Result<(), ModelError> {
        if initialized {
            self.load(vars::Parameters::load(values).cycle)?;
        }
        Ok(())
    }
}

// The 34 `extern "C"` functions, also callable in-process as `drive_cycle_fmu::fmi2_exports::*`.
fmi2_export::export_fmi2!(DriveCycle);

/// The start value of `cycle` as declared in the XML.
pub fn default_cycle() -> Option<i32> {
    match MODEL_INFO.by_name("cycle")?.start? {
        Start::Integer(x) => Some(x),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cycle_codes_are_the_builtin_order_and_the_xml_names_them() {
        assert_eq!(cycle_file(1).as_deref(), Some("udds.csv"));
        assert_eq!(cycle_file(2).as_deref(), Some("hwfet.csv"));
        assert_eq!(cycle_file(3).as_deref(), Some("wltc_class2.csv"));
        assert_eq!(cycle_file(0), None);
        assert_eq!(cycle_file(4), None);
        assert!(MODEL_DESCRIPTION_XML.contains("1 = UDDS, 2 = HWFET, 3 = WLTC class 2"));
        assert_eq!(default_cycle(), Some(1));
    }

    #[test]
    fn snapping_reads_summed_times_at_the_sample() {
        let c = Cycle::builtin("udds").unwrap();
        let t: f64 = (0..100).map(|_| 0.01).sum();
        assert_ne!(t, 1.0);
        assert_eq!(snap(&c, t), 1.0);
        assert_eq!(snap(&c, 0.5), 0.5);
        assert_eq!(snap(&c, 1369.0 + 1e-12), 1369.0);
    }
}
