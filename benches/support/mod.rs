//! What the benchmark (`benches/vehicle.rs`) runs, shared by its criterion and callgrind modes:
//! the packaged FMU, the plants a closed loop can drive, the driver, and the comparison
//! integrators.

#[cfg(target_os = "linux")]
pub mod cpu_time;
pub mod driver;
pub mod integrators;

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use vehicle_body::cycles::Cycle;
use vehicle_body::loader::{Fmu, Instance, VariableType};
use vehicle_body::model::{self, Inputs, Params, State};
use vehicle_body::package;

pub use driver::Driver;

/// The platform of this build.
pub fn platform() -> package::Platform {
    if cfg!(windows) {
        package::WIN64
    } else {
        package::LINUX64
    }
}

/// The cdylib cargo built for this bench run (release profile): next to the bench executable
/// (in `deps/`) or one level up.
pub fn library() -> PathBuf {
    let exe = std::env::current_exe().expect("current_exe");
    let deps = exe
        .parent()
        .expect("bench executable has a parent directory");
    let name = platform().cargo_name;
    for dir in [deps, deps.parent().unwrap_or(deps)] {
        let lib = dir.join(name);
        if lib.exists() {
            return lib;
        }
    }
    panic!("{name} not found next to {}", exe.display());
}

/// Where the packaging benchmark and [`fmu`] write their FMUs.
pub fn out_dir() -> PathBuf {
    std::env::current_exe()
        .expect("current_exe")
        .parent()
        .expect("bench executable has a parent directory")
        .join("bench-fmus")
}

/// `VehicleBody.fmu`, packaged once per run from [`library`] with `vehicle_body::package`.
pub fn fmu() -> &'static Path {
    static FMU: OnceLock<PathBuf> = OnceLock::new();
    FMU.get_or_init(|| {
        let out = out_dir().join("VehicleBody.fmu");
        package::write_fmu(&out, &[(platform(), library())]).expect("package the FMU");
        out
    })
}

/// The three inputs, in this order, and the three outputs read back each step.
pub const INPUTS: [&str; 3] = ["F_traction", "F_brake", "theta"];
pub const OUTPUTS: [&str; 3] = ["v", "x", "a"];

/// Something a closed loop can drive: three inputs in, `v, x, a` out, one communication step.
pub trait Plant {
    /// Back to `t = 0`, at rest at `x = 0`.
    fn restart(&mut self);
    /// One communication step from `t` by `h` with the inputs held; returns `[v, x, a]`.
    fn step(&mut self, t: f64, h: f64, u: [f64; 3]) -> [f64; 3];
}

/// The packaged FMU through our loader: `fmi2SetReal`, `fmi2DoStep`, `fmi2GetReal`.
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
        let inst = Self::instance(&fmu);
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

    /// A fresh instance, initialized, at `t = 0`, logging off (as a batch master runs it).
    fn instance(fmu: &Fmu) -> Instance {
        let mut inst = fmu.instantiate("bench", false).expect("instantiate");
        inst.setup_experiment(None, 0.0, None).unwrap();
        inst.enter_initialization_mode().unwrap();
        inst.exit_initialization_mode().unwrap();
        inst
    }

    /// Starts from speed `v0` (a fixed parameter, so set in initialization mode).
    pub fn restart_at(&mut self, v0: f64) {
        let mut inst = self.fmu.instantiate("bench", false).expect("instantiate");
        inst.setup_experiment(None, 0.0, None).unwrap();
        inst.enter_initialization_mode().unwrap();
        inst.set_real_by_name("v0", v0).unwrap();
        inst.exit_initialization_mode().unwrap();
        self.inst = inst;
    }
}

impl Plant for LoaderPlant {
    fn restart(&mut self) {
        self.inst = Self::instance(&self.fmu);
    }

    #[inline]
    fn step(&mut self, t: f64, h: f64, u: [f64; 3]) -> [f64; 3] {
        self.inst.set_real(&self.vr_in, &u).expect("fmi2SetReal");
        self.inst.do_step(t, h, true).expect("fmi2DoStep");
        let mut out = [0.0; 3];
        self.inst
            .get_real_into(&self.vr_out, &mut out)
            .expect("fmi2GetReal");
        out
    }
}

/// The physics called directly, no FMI at all: the floor of any closed loop.
pub struct ModelPlant {
    pub p: Params,
    pub s: State,
}

impl ModelPlant {
    pub fn new() -> ModelPlant {
        ModelPlant {
            p: Params::default(),
            s: State::default(),
        }
    }
}

impl Plant for ModelPlant {
    fn restart(&mut self) {
        self.s = State::default();
    }

    #[inline]
    fn step(&mut self, _t: f64, h: f64, u: [f64; 3]) -> [f64; 3] {
        let inputs = Inputs {
            f_traction: u[0],
            f_brake: u[1],
            theta: u[2],
        };
        self.s = model::advance(&self.p, &inputs, self.s, h);
        [self.s.v, self.s.x, 0.0]
    }
}

/// What a closed-loop run reports, so that the benchmark checks it did real work.
#[derive(Clone, Copy, Debug, Default)]
pub struct LoopResult {
    pub steps: usize,
    /// Largest `|v - v_ref|` at the communication points, m/s.
    pub max_speed_error: f64,
    /// Distance at the end, m.
    pub distance: f64,
}

/// The number of communication steps of `h` that cover `cycle`.
pub fn steps_of(cycle: &Cycle, h: f64) -> usize {
    ((cycle.end_s() - cycle.start_s()) / h).round() as usize
}

/// Drives `plant` through `cycle` at communication step `h` with `driver`. With `trace`, also
/// records the inputs and the state before each step (for the physics-only replay).
pub fn closed_loop<P: Plant>(
    plant: &mut P,
    driver: &mut Driver,
    cycle: &Cycle,
    h: f64,
    mut trace: Option<&mut Vec<(Inputs, State)>>,
) -> LoopResult {
    plant.restart();
    driver.restart();
    let n = steps_of(cycle, h);
    let t0 = cycle.start_s();
    let (mut v, mut x) = (0.0, 0.0);
    let mut max_err = 0.0_f64;
    for i in 0..n {
        // t from the step count, not by accumulation: the FMU checks t against its own clock
        // to a relative 1e-9, which both satisfy.
        let t = t0 + i as f64 * h;
        let (f_t, f_b) = driver.command(cycle, t, h, v);
        let u = [f_t, f_b, 0.0];
        if let Some(tr) = trace.as_deref_mut() {
            tr.push((
                Inputs {
                    f_traction: f_t,
                    f_brake: f_b,
                    theta: 0.0,
                },
                State { x, v },
            ));
        }
        let out = plant.step(t, h, u);
        v = out[0];
        x = out[1];
        max_err = max_err.max((v - driver.reference_speed(cycle, t + h)).abs());
    }
    LoopResult {
        steps: n,
        max_speed_error: max_err,
        distance: x,
    }
}
