//! The closed loop the paper lacks: the driver of `vehicle-driver` makes a plant follow a drive
//! cycle, through a zero-order hold at the communication step `h`.
//!
//! The paper's Fig. 8 runs the model backwards (the cycle's acceleration in, the force out), so
//! nothing in it ever *tracks* the cycle. [`run`] closes the loop: at each communication point it
//! gives the driver ([`Driver`], feedforward + PI within the limits) the cycle's speeds at `t`
//! and `t + h` and the plant's speed, sets the command, and steps the plant.
//!
//! The loop is generic over a [`Plant`]: the FMU through the loader
//! ([`super::fmu_plant::FmuPlant`]) or the physics directly ([`ModelPlant`]), so it can be tested
//! without an FMU. It hands each row to a [`Recorder`]: a pre-allocated [`Trace`] keeps them all,
//! `verify`'s [`crate::rating::Rater`] rates them as they come; the loop does not allocate.
//!
//! On a cycle with a grade column the loop sets, before each step, the slope of the road at the
//! car's own position (`x`, the distance it has driven) into the plant and the driver's
//! feedforward.

use serde::Serialize;

pub use vehicle_driver::{Binding, Command, Driver, DriverConfig};

use drive_cycles::Cycle;
use vehicle_physics::{self as model, Inputs, Params, State};

/// Declares [`PlantOutputs`] from one list, each field with the FMU output it is: the struct,
/// [`PlantOutputs::NAMES`] and [`PlantOutputs::from_array`] in the same order by construction.
macro_rules! plant_outputs {
    ($($(#[doc = $doc:literal])* $field:ident: $name:literal,)*) => {
        /// What a plant reports at a communication point, with the inputs last set. Forces as the
        /// FMU outputs them: the resistive forces of Eq. 2 to 4 are positive when they oppose
        /// forward motion.
        #[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
        pub struct PlantOutputs {
            $($(#[doc = $doc])* pub $field: f64,)*
        }

        impl PlantOutputs {
            /// The FMU output each field is, in field order: what a plant reads at every step.
            pub const NAMES: [&'static str; 9] = [$($name),*];

            /// The outputs from values in the order of [`PlantOutputs::NAMES`].
            pub fn from_array([$($field),*]: [f64; 9]) -> PlantOutputs {
                PlantOutputs { $($field),* }
            }
        }
    };
}

plant_outputs! {
    /// Speed, m/s.
    v: "v",
    /// Position, m.
    x: "x",
    /// Acceleration with the current inputs, m/s².
    a: "a",
    /// Aerodynamic drag, N.
    f_aero: "F_aero",
    /// Rolling resistance, N.
    f_roll: "F_roll",
    /// Slope force, N.
    f_slope: "F_slope",
    /// Traction force applied (the FMU's `F_traction_applied`: the input after any clipping), N.
    f_traction_applied: "F_traction_applied",
    /// Brake force applied (magnitude, `F_brake_applied`), N.
    f_brake_applied: "F_brake_applied",
    /// Traction power `F_traction · v`, W.
    p_traction: "P_traction",
}

/// A longitudinal vehicle the driver can drive: forces in, motion out, inputs held over a step.
pub trait Plant {
    /// Why a call failed.
    type Error;
    /// The current speed, m/s.
    fn speed(&mut self) -> Result<f64, Self::Error>;
    /// Sets the traction and brake forces (N, both ≥ 0) to hold from now on.
    fn set_inputs(&mut self, f_traction: f64, f_brake: f64) -> Result<(), Self::Error>;
    /// The current position, m (for a road graded along the route).
    fn position(&mut self) -> Result<f64, Self::Error>;
    /// Sets the road slope (rad) to hold from now on.
    fn set_slope(&mut self, theta: f64) -> Result<(), Self::Error>;
    /// The outputs now, with the inputs last set.
    fn outputs(&mut self) -> Result<PlantOutputs, Self::Error>;
    /// Advances from `t` by `h` with the inputs held.
    fn step(&mut self, t: f64, h: f64) -> Result<(), Self::Error>;
}

/// The physics of [`vehicle_physics`] as a [`Plant`], without FMI: [`model::advance`] per step.
#[derive(Clone, Debug)]
pub struct ModelPlant {
    /// The vehicle.
    pub params: Params,
    /// Road slope, rad.
    pub theta: f64,
    /// Position and speed.
    pub state: State,
    inputs: Inputs,
}

impl ModelPlant {
    /// A car at rest at `x = 0` on a road of slope `theta`.
    pub fn new(params: Params, theta: f64) -> ModelPlant {
        ModelPlant {
            params,
            theta,
            state: State::default(),
            inputs: Inputs {
                theta,
                ..Inputs::default()
            },
        }
    }
}

impl Plant for ModelPlant {
    type Error = std::convert::Infallible;

    fn speed(&mut self) -> Result<f64, Self::Error> {
        Ok(self.state.v)
    }

    fn set_inputs(&mut self, f_traction: f64, f_brake: f64) -> Result<(), Self::Error> {
        self.inputs.f_traction = f_traction;
        self.inputs.f_brake = f_brake;
        Ok(())
    }

    fn position(&mut self) -> Result<f64, Self::Error> {
        Ok(self.state.x)
    }

    fn set_slope(&mut self, theta: f64) -> Result<(), Self::Error> {
        self.theta = theta;
        self.inputs.theta = theta;
        Ok(())
    }

    fn outputs(&mut self) -> Result<PlantOutputs, Self::Error> {
        let v = self.state.v;
        let f = model::forces(&self.params, &self.inputs, v);
        Ok(PlantOutputs {
            v,
            x: self.state.x,
            a: f.a,
            f_aero: 0.0 - f.f_aero,
            f_roll: 0.0 - f.f_roll,
            f_slope: 0.0 - f.f_slope,
            f_traction_applied: self.inputs.f_traction,
            f_brake_applied: self.inputs.f_brake,
            p_traction: self.inputs.f_traction * v,
        })
    }

    fn step(&mut self, _t: f64, h: f64) -> Result<(), Self::Error> {
        self.state = model::advance(&self.params, &self.inputs, self.state, h);
        Ok(())
    }
}

/// The closed loop's record, one entry per communication point, in pre-allocated columns.
///
/// Row `k` is the state at `t_k` together with the command the driver applied over
/// `[t_k, t_k+1]` (the plant's outputs read after setting it); the last row, at the cycle's
/// end, keeps the last command.
#[derive(Clone, Debug, Default)]
pub struct Trace {
    /// Time, s.
    pub t: Vec<f64>,
    /// Cycle speed, m/s.
    pub v_cycle: Vec<f64>,
    /// The plant's outputs.
    pub out: Vec<PlantOutputs>,
    /// The driver's command.
    pub cmd: Vec<Command>,
}

impl Trace {
    /// Clears and makes room for `n` rows.
    pub fn reset(&mut self, n: usize) {
        self.t.clear();
        self.v_cycle.clear();
        self.out.clear();
        self.cmd.clear();
        self.t.reserve(n);
        self.v_cycle.reserve(n);
        self.out.reserve(n);
        self.cmd.reserve(n);
        prefault(&mut self.t);
        prefault(&mut self.v_cycle);
        prefault(&mut self.out);
        prefault(&mut self.cmd);
    }

    /// Rows.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// No rows.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Appends a row.
    #[inline]
    pub fn push(&mut self, t: f64, v_cycle: f64, out: PlantOutputs, cmd: Command) {
        self.t.push(t);
        self.v_cycle.push(v_cycle);
        self.out.push(out);
        self.cmd.push(cmd);
    }
}

/// Maps the pages of `v`'s spare capacity now, in one system call, where the loop's first writes
/// would take a page fault per page: a fresh trace of UDDS at 10 ms is 17 MB, about 4,300 pages,
/// and a page fault is several microseconds in a virtual machine. Only a hint: buffers under
/// 1 MB, other systems and kernels before 5.14 (which refuse the advice) go without.
fn prefault<T>(v: &mut Vec<T>) {
    #[cfg(target_os = "linux")]
    {
        let spare = v.spare_capacity_mut();
        let (start, len) = (spare.as_mut_ptr() as usize, std::mem::size_of_val(spare));
        if len < 1 << 20 {
            return;
        }
        // SAFETY: sysconf has no preconditions.
        let page = match unsafe { libc::sysconf(libc::_SC_PAGESIZE) } {
            p if p > 0 => p as usize,
            _ => return,
        };
        let (a, b) = (start.div_ceil(page) * page, (start + len) / page * page);
        if b > a {
            // SAFETY: [a, b) lies inside the vector's own allocation; MADV_POPULATE_WRITE only
            // maps its pages as a write would, and changes no byte of it. A refusal (EINVAL on
            // older kernels) is ignored: the pages are then mapped as they are first written.
            unsafe { libc::madvise(a as *mut libc::c_void, b - a, libc::MADV_POPULATE_WRITE) };
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = v;
}

/// The communication grid over a cycle: `t_k = start + k h` for `k < n` and `t_n = end` (the last
/// step shortened to end on the cycle's end; a remainder below `1e-9 h` is dropped).
pub fn grid_len(start: f64, end: f64, h: f64) -> usize {
    (((end - start) / h) - 1e-9).ceil().max(1.0) as usize
}

/// `t_k` of [`grid_len`]'s grid.
#[inline]
pub fn grid_time(start: f64, end: f64, h: f64, n: usize, k: usize) -> f64 {
    if k >= n { end } else { start + k as f64 * h }
}

/// Where the closed loop's rows go, one per communication point in time order: a [`Trace`]
/// keeps them all; [`crate::rating::Rater`] rates them as they come and keeps a few.
pub trait Recorder {
    /// Before the first row: `rows` rows will follow.
    fn start(&mut self, rows: usize);
    /// One row, as [`Trace`] describes its rows.
    fn record(&mut self, t: f64, v_cycle: f64, out: PlantOutputs, cmd: Command);
}

impl Recorder for Trace {
    /// Clears the trace and makes room for every row.
    fn start(&mut self, rows: usize) {
        self.reset(rows);
    }

    #[inline]
    fn record(&mut self, t: f64, v_cycle: f64, out: PlantOutputs, cmd: Command) {
        self.push(t, v_cycle, out, cmd);
    }
}

/// Drives `plant` over `cycle` with `driver` at communication step `h`, giving each row to
/// `rec` (a [`Trace`] is cleared first). The plant must start at the cycle's start time. No
/// allocation of its own; a trace gets room for [`grid_len`]` + 1` rows up front.
pub fn run<P: Plant, R: Recorder>(
    plant: &mut P,
    driver: &mut Driver,
    cycle: &Cycle,
    h: f64,
    rec: &mut R,
) -> Result<(), P::Error> {
    let (start, end) = (cycle.start_s(), cycle.end_s());
    let n = grid_len(start, end, h);
    rec.start(n + 1);
    // The command of the last step, which the last row keeps.
    let mut last = Command::default();
    // Where in the cycle the lookups are (Cycle::speed_at_near).
    let mut hint = 0;
    // The last lookup, at the previous step's end: the cycle's speed at `t` when that end is `t`
    // bit for bit (it is unless `t + dt` rounds away from the next grid point).
    let mut carried = (f64::NAN, 0.0);
    // Each step's end is the next step's start, computed once.
    let mut next = grid_time(start, end, h, n, 0);
    for k in 0..n {
        let t = next;
        next = grid_time(start, end, h, n, k + 1);
        let dt = next - t;
        let v = plant.speed()?;
        if let Some(road) = cycle.road() {
            // The road where the car is, not where the schedule is: a car that falls behind
            // meets the hill where it really is. Plant and feedforward see the same slope.
            let theta = road.theta_at(plant.position()?);
            plant.set_slope(theta)?;
            driver.set_theta(theta);
        }
        let v0 = if carried.0.to_bits() == t.to_bits() {
            carried.1
        } else {
            cycle.speed_at_near(t, &mut hint)
        };
        let v1 = cycle.speed_at_near(t + dt, &mut hint);
        carried = (t + dt, v1);
        let cmd = driver.command(v0, v1, dt, v);
        plant.set_inputs(cmd.f_traction, cmd.f_brake)?;
        let out = plant.outputs()?;
        // The cycle's speed at `t` is the driver's `v0` (speed_at_near's value is speed_at's).
        rec.record(t, v0, out, cmd);
        last = cmd;
        plant.step(t, dt)?;
    }
    let out = plant.outputs()?;
    rec.record(end, cycle.speed_at(end), out, last);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use vehicle_physics::Limits;

    /// The closed loop on the model, the car starting at the cycle's first speed.
    fn drive(cycle: &Cycle, params: Params, limits: Limits, h: f64) -> Trace {
        let mut plant = ModelPlant::new(params, 0.0);
        plant.state.v = cycle.speed_mps()[0];
        let mut driver = Driver::new(DriverConfig::for_mass(params.m), params, 0.0, limits);
        let mut trace = Trace::default();
        run(&mut plant, &mut driver, cycle, h, &mut trace).unwrap();
        trace
    }

    fn max_error(tr: &Trace) -> f64 {
        tr.out
            .iter()
            .zip(&tr.v_cycle)
            .map(|(o, vc)| (o.v - vc).abs())
            .fold(0.0, f64::max)
    }

    /// On a graded cycle the loop feeds the slope at the car's own position: every row's slope
    /// force is `m g sin(theta_at(x))` of the car's x, and a car too weak to keep up meets the
    /// hill later than the schedule does.
    #[test]
    fn graded_road_follows_the_cars_own_position() {
        // 20 m/s for 100 s (2 km): flat, then a 6 % climb from 600 m to 1400 m, then flat.
        let text = "time_s,speed_mps,grade_pct\n0,20,0\n30,20,6\n70,20,0\n100,20,0\n";
        let cycle = Cycle::from_csv_str("hill", text).unwrap();
        let road = cycle.road().unwrap().clone();
        let p = Params::default();
        let weak = Limits {
            f_traction_max: 900.0,
            ..Limits::default()
        };
        let tr = drive(&cycle, p, weak, 0.5);
        let mut behind = 0;
        for (k, o) in tr.out.iter().enumerate().take(tr.len() - 1) {
            let theta = road.theta_at(o.x);
            let slope = vehicle_physics::RoadLoad::new(&p, theta).slope_n;
            assert_eq!(o.f_slope, 0.0 + slope, "row {k}: the slope at the car's x");
            let x_schedule = 20.0 * tr.t[k];
            if road.theta_at(x_schedule) != theta {
                behind += 1;
            }
        }
        assert!(
            behind > 5,
            "the weak car must meet the hill after the schedule: {behind}"
        );
        assert!(
            tr.out.iter().any(|o| o.f_slope > 800.0),
            "it climbs the hill"
        );
    }

    #[test]
    fn grid_ends_on_the_cycle_end() {
        assert_eq!(grid_len(0.0, 10.0, 0.01), 1000);
        assert_eq!(grid_len(0.0, 10.0, 3.0), 4);
        assert_eq!(grid_time(0.0, 10.0, 3.0, 4, 3), 9.0);
        assert_eq!(grid_time(0.0, 10.0, 3.0, 4, 4), 10.0);
        assert_eq!(grid_len(0.0, 1.0, 5.0), 1);
    }

    #[test]
    fn the_trace_has_the_cycle_speed_at_every_point() {
        // The loop carries its lookups from one step to the next: the trace still holds
        // speed_at(t) bit for bit, at steps that do and do not divide the cycle.
        let c = Cycle::builtin("udds").unwrap();
        for h in [0.01, 0.07, 0.1, 0.3, 1.0] {
            let tr = drive(&c, Params::default(), Limits::default(), h);
            for (t, v) in tr.t.iter().zip(&tr.v_cycle) {
                assert_eq!(v.to_bits(), c.speed_at(*t).to_bits(), "h = {h}, t = {t}");
            }
        }
    }

    #[test]
    fn tracks_a_trapezoid_on_the_model_within_a_hair() {
        let c = Cycle::from_points(
            "trap",
            &[
                (0.0, 0.0),
                (2.0, 0.0),
                (14.0, 15.0),
                (30.0, 15.0),
                (40.0, 0.0),
                (45.0, 0.0),
            ],
        );
        for h in [0.01, 0.1, 1.0] {
            let tr = drive(&c, Params::default(), Limits::default(), h);
            assert_eq!(tr.len(), grid_len(0.0, 45.0, h) + 1);
            let e = max_error(&tr);
            assert!(e < 0.02, "h = {h}: max error {e} m/s");
            assert!(tr.cmd.iter().all(|c| c.binding == Binding::None));
            assert_eq!(tr.out.last().unwrap().v, 0.0, "stops at the end");
        }
    }

    #[test]
    fn limits_bind_and_anti_windup_avoids_overshoot() {
        // 0 → 30 m/s in 5 s needs ~9 kN: the 2500 N traction limit binds for a long time.
        let c = Cycle::from_points(
            "hard",
            &[(0.0, 0.0), (5.0, 30.0), (60.0, 30.0), (80.0, 0.0)],
        );
        // A 40 kW power limit binds above 16 m/s (40 kW / 2500 N).
        let limits = Limits {
            p_traction_max: 40_000.0,
            ..Limits::default()
        };
        let tr = drive(&c, Params::default(), limits, 0.05);
        let binding = |b| tr.cmd.iter().filter(|c| c.binding == b).count();
        assert!(binding(Binding::Traction) > 100);
        assert!(binding(Binding::Power) > 100);
        assert!(tr.out.iter().all(|o| o.f_traction_applied <= 2500.0 + 1e-9));
        assert!(
            tr.out
                .iter()
                .zip(&tr.cmd)
                .all(|(o, c)| c.binding != Binding::Power
                    || o.p_traction <= 40_000.0 * (1.0 + 1e-12))
        );
        // With windup the integrator would have grown to several kN while behind; with
        // conditional integration the car settles on 30 m/s without a large overshoot.
        let vmax = tr.out.iter().map(|o| o.v).fold(0.0, f64::max);
        assert!(vmax < 30.0 + 0.3, "overshoot to {vmax} m/s");
        let i = tr.t.iter().position(|&t| t >= 55.0).unwrap();
        assert!((tr.out[i].v - 30.0).abs() < 0.05, "{}", tr.out[i].v);
    }

    #[test]
    fn brake_limit_binds() {
        // 30 → 0 m/s in 1 s needs ~46 kN of braking; the brake limit is 7460 N.
        let c = Cycle::from_points(
            "stop",
            &[(0.0, 30.0), (40.0, 30.0), (41.0, 0.0), (60.0, 0.0)],
        );
        let tr = drive(&c, Params::default(), Limits::default(), 0.01);
        assert!(tr.cmd.iter().any(|c| c.binding == Binding::Brake));
        assert!(tr.out.iter().all(|o| o.f_brake_applied <= 7460.0));
        assert_eq!(tr.out.last().unwrap().v, 0.0);
        assert!(tr.out.iter().all(|o| o.v >= 0.0), "braking never reverses");
    }

    #[test]
    fn cannot_move_with_the_printed_cr() {
        let c = Cycle::builtin("hwfet").unwrap();
        let p = Params {
            cr: 0.31,
            ..Params::default()
        };
        let tr = drive(&c, p, Limits::default(), 0.1);
        assert!(
            tr.out.iter().all(|o| o.v == 0.0),
            "4.6 kN of rolling resistance holds it"
        );
        assert!(
            tr.cmd
                .iter()
                .filter(|c| c.binding == Binding::Traction)
                .count()
                > 7000
        );
    }
}
