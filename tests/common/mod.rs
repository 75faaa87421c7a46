//! Shared by the integration tests: the FMU packaged from the library that this very test build
//! compiled (so `cargo test` alone tests the current code, no separate packaging step).
#![allow(dead_code)]

use fmu_package::{FmuSource, Platform};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use vehicle_sweep::spec::SplitMix64;

/// The platform of the test build.
pub fn platform() -> Platform {
    Platform::host().expect("a platform FMUs can carry")
}

/// The VehicleBody package of this checkout (the root of the workspace).
pub fn source() -> FmuSource {
    fmu_package::registry::VEHICLE_BODY.source(env!("CARGO_MANIFEST_DIR"))
}

/// The cdylib cargo built for this test run: next to the test executable (in `deps/`) or one
/// level up.
pub fn library() -> PathBuf {
    let exe = std::env::current_exe().expect("current_exe");
    let deps = exe
        .parent()
        .expect("test executable has a parent directory");
    let name = platform().cargo_file_name(&source().lib_name);
    for dir in [deps, deps.parent().unwrap_or(deps)] {
        let lib = dir.join(&name);
        if lib.exists() {
            return lib;
        }
    }
    panic!("{name} not found next to {}", exe.display());
}

/// `VehicleBody.fmu` packaged once per test binary from [`library`].
pub fn fmu() -> &'static Path {
    static FMU: OnceLock<PathBuf> = OnceLock::new();
    FMU.get_or_init(|| {
        let exe = std::env::current_exe().unwrap();
        let stem = exe.file_stem().unwrap().to_string_lossy().into_owned();
        let dir = exe.parent().unwrap().join("test-fmus");
        let out = dir.join(format!("{stem}.fmu"));
        source()
            .write_fmu(&out, &[(platform(), library())])
            .expect("package the FMU");
        out
    })
}

/// The FMI 3.0 archive of the same [`library`], packaged once per test binary.
pub fn fmu3() -> &'static Path {
    static FMU: OnceLock<PathBuf> = OnceLock::new();
    FMU.get_or_init(|| {
        let exe = std::env::current_exe().unwrap();
        let stem = exe.file_stem().unwrap().to_string_lossy().into_owned();
        let out = exe
            .parent()
            .unwrap()
            .join("test-fmus")
            .join("fmi3")
            .join(format!("{stem}.fmu"));
        source()
            .write_fmu3(&out, &[(platform(), library())])
            .expect("package the FMI 3 archive");
        out
    })
}

/// A fresh instance `name` of `fmu`, initialized (from time 0, no stop time) with the Real start
/// values `sets`.
pub fn initialized(
    fmu: &fmi2_loader::Fmu,
    name: &str,
    sets: &[(&str, f64)],
) -> fmi2_loader::Instance {
    let mut inst = fmu.instantiate(name, false).expect("instantiate");
    inst.setup_experiment(None, 0.0, None).unwrap();
    inst.enter_initialization_mode().unwrap();
    for (name, value) in sets {
        inst.set_real_by_name(name, *value).unwrap();
    }
    inst.exit_initialization_mode().unwrap();
    inst
}

/// A force trace (UDDS's demand, ...) holds each (traction, brake) pair for 1 s: [`SUBSTEPS`]
/// steps of [`H`].
pub const SUBSTEPS: usize = 10;
pub const H: f64 = 0.1;

/// Steps `inst` from time `t` over `forces`, each pair set through the Reals `inputs` and held
/// for [`SUBSTEPS`] steps of [`H`] (`t` accumulated step by step); returns the bits of the Reals
/// `outs` after every step.
pub fn step_forces(
    inst: &mut fmi2_loader::Instance,
    inputs: [u32; 2],
    outs: &[u32],
    forces: &[(f64, f64)],
    mut t: f64,
) -> Vec<u64> {
    let mut out = Vec::with_capacity(forces.len() * SUBSTEPS * outs.len());
    for &(traction, brake) in forces {
        inst.set_real(&inputs, &[traction, brake]).unwrap();
        for _ in 0..SUBSTEPS {
            inst.do_step(t, H, true).unwrap();
            t += H;
            out.extend(inst.get_real(outs).unwrap().iter().map(|x| x.to_bits()));
        }
    }
    out
}

/// The tests' reproducible random cases: the sweep's SplitMix64 (the one generator of the tree),
/// with the draws the tests take from it.
pub struct Rng(SplitMix64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(SplitMix64(seed))
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0.next_u64()
    }
    /// Uniform on `[0, 1)`.
    pub fn uniform(&mut self) -> f64 {
        self.0.uniform()
    }
    pub fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.uniform()
    }
    pub fn log_uniform(&mut self, a: f64, b: f64) -> f64 {
        (a.ln() + (b.ln() - a.ln()) * self.uniform()).exp()
    }
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
    pub fn chance(&mut self, p: f64) -> bool {
        self.uniform() < p
    }
    /// With probability `p` uniform in `[0, max)`, else 0: inputs that are often exactly off.
    pub fn or_zero(&mut self, p: f64, max: f64) -> f64 {
        if self.chance(p) {
            self.range(0.0, max)
        } else {
            0.0
        }
    }
}
