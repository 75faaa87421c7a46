//! What the benchmark (`benches/vehicle.rs`) runs, shared by its criterion and callgrind modes:
//! the packaged FMU, the per-step loader plant, the project's closed loop (`verify::driver`),
//! and the comparison integrators.

#[cfg(target_os = "linux")]
pub mod cpu_time;
pub mod integrators;

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use drive_cycles::Cycle;
use fmi2_loader::{Fmu, Instance, VariableType};
use vehicle_physics::Limits;
use vehicle_physics::{Inputs, Params, State};
use vehicle_verify::driver::{self, Driver, DriverConfig, ModelPlant, Trace};
use vehicle_verify::fmu_plant::{self, FmuPlant};

// The platform and the cdylib of this build: the same lookup as the integration tests'.
#[path = "../../tests/common/mod.rs"]
pub mod test_common;
pub use test_common::{library, platform};

/// Where the packaging benchmark and [`fmu`] write their FMUs.
pub fn out_dir() -> PathBuf {
    std::env::current_exe()
        .expect("current_exe")
        .parent()
        .expect("bench executable has a parent directory")
        .join("bench-fmus")
}

/// `VehicleBody.fmu`, packaged once per run from [`library`] with `fmu_package`.
pub fn fmu() -> &'static Path {
    static FMU: OnceLock<PathBuf> = OnceLock::new();
    FMU.get_or_init(|| {
        let out = out_dir().join("VehicleBody.fmu");
        test_common::source()
            .write_fmu(&out, &[(platform(), library())])
            .expect("package the FMU");
        out
    })
}

/// The three inputs, in this order, and the three outputs read back each step.
pub const INPUTS: [&str; 3] = ["F_traction", "F_brake", "theta"];
pub const OUTPUTS: [&str; 3] = ["v", "x", "a"];

/// The packaged FMU through our loader, for the per-step benchmark: `fmi2SetReal` of the three
/// inputs, `fmi2DoStep`, `fmi2GetReal` of `v, x, a`.
pub struct LoaderPlant {
    // Field order: the instance is dropped before the FMU (which removes the extracted files).
    pub inst: Instance,
    pub vr_in: [u32; 3],
    pub vr_out: [u32; 3],
    pub fmu: Fmu,
}

impl LoaderPlant {
    pub fn new() -> LoaderPlant {
        let fmu = Fmu::open(self::fmu()).expect("open the FMU");
        let inst = fmu.instantiate("bench", false).expect("instantiate");
        let vr = |n: &str| {
            inst.value_reference(n, VariableType::Real)
                .expect("known variable")
        };
        LoaderPlant {
            vr_in: INPUTS.map(vr),
            vr_out: OUTPUTS.map(vr),
            inst,
            fmu,
        }
    }

    /// A fresh instance, initialized at `t = 0` with speed `v0`, logging off (as a batch master
    /// runs it).
    pub fn restart_at(&mut self, v0: f64) {
        let mut inst = self.fmu.instantiate("bench", false).expect("instantiate");
        inst.setup_experiment(None, 0.0, None).unwrap();
        inst.enter_initialization_mode().unwrap();
        inst.set_real_by_name("v0", v0).unwrap();
        inst.exit_initialization_mode().unwrap();
        self.inst = inst;
    }

    /// One communication step from `t` by `h` with the inputs `u`; returns `[v, x, a]`.
    #[inline]
    pub fn step(&mut self, t: f64, h: f64, u: [f64; 3]) -> [f64; 3] {
        self.inst.set_real(&self.vr_in, &u).expect("fmi2SetReal");
        self.inst.do_step(t, h, true).expect("fmi2DoStep");
        let mut out = [0.0; 3];
        self.inst
            .get_real_into(&self.vr_out, &mut out)
            .expect("fmi2GetReal");
        out
    }
}

/// The project's closed loop (`verify::driver`: feedforward + PI driver, pre-allocated trace)
/// of `cycle` at communication step `h`, through the FMU (our loader, the packaged `.so`).
/// Returns the distance driven.
pub fn closed_loop_fmu(fmu: &Fmu, cycle: &Cycle, h: f64, trace: &mut Trace) -> f64 {
    let inst = fmu_plant::instantiate(fmu, "bench", &[], cycle.start_s(), cycle.end_s())
        .expect("instantiate");
    let mut plant = FmuPlant::new(inst).expect("FmuPlant");
    driver::run(&mut plant, &mut self::driver(h), cycle, h, trace).expect("closed loop");
    trace.out.last().expect("a trace").x
}

/// The same closed loop on the physics directly ([`ModelPlant`]: `model::advance`, no FMI).
pub fn closed_loop_model(cycle: &Cycle, h: f64, trace: &mut Trace) -> f64 {
    let mut plant = ModelPlant::new(Params::default(), 0.0);
    let Ok(()) = driver::run(&mut plant, &mut self::driver(h), cycle, h, trace);
    trace.out.last().expect("a trace").x
}

/// The driver `verify` uses, for the FMU's default parameters on a level road.
fn driver(h: f64) -> Driver {
    let p = Params::default();
    Driver::new(
        DriverConfig::for_mass_and_step(p.m, h),
        p,
        0.0,
        Limits::default(),
    )
}

/// Largest `|v - v_cycle|` over a closed-loop trace, m/s.
pub fn max_speed_error(trace: &Trace) -> f64 {
    trace
        .out
        .iter()
        .zip(&trace.v_cycle)
        .map(|(o, v)| (o.v - v).abs())
        .fold(0.0, f64::max)
}

/// The inputs and states a closed-loop trace passed through, for replaying the physics alone.
pub fn replay(trace: &Trace) -> Vec<(Inputs, State)> {
    trace
        .out
        .iter()
        .zip(&trace.cmd)
        .map(|(o, c)| {
            (
                Inputs {
                    f_traction: c.f_traction,
                    f_brake: c.f_brake,
                    theta: 0.0,
                    v_wind: 0.0,
                },
                State { x: o.x, v: o.v },
            )
        })
        .collect()
}
