//! The three FMUs of the bench (VehicleBody, DriveCycle, Driver), packaged once per test
//! binary from the cdylibs of this very build, for the generic FMI 2.0 tests.
#![allow(dead_code)]

use std::path::PathBuf;
use std::sync::OnceLock;

use fmi2_loader::{Fmu, Instance};
use fmu_package::{FmuSource, Platform};

fn platform() -> Platform {
    Platform::host().expect("a platform FMUs can carry")
}

fn workspace() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// `(instance name, .fmu path)` of the three FMUs, packaged once per test binary from the
/// cdylibs next to the test executable.
pub fn fmus() -> &'static [(String, PathBuf)] {
    static FMUS: OnceLock<Vec<(String, PathBuf)>> = OnceLock::new();
    FMUS.get_or_init(|| {
        let exe = std::env::current_exe().unwrap();
        let deps = exe.parent().unwrap();
        let dir = deps.join(format!(
            "test-fmus-{}",
            exe.file_stem().unwrap().to_string_lossy()
        ));
        test_bench::members(&workspace())
            .into_iter()
            .map(|m| {
                let src: FmuSource = m.source;
                let name = platform().cargo_file_name(&src.lib_name);
                let lib = [deps, deps.parent().unwrap()]
                    .iter()
                    .map(|d| d.join(&name))
                    .find(|p| p.exists())
                    .unwrap_or_else(|| panic!("{name} not built next to {}", exe.display()));
                let out = dir.join(format!("{}.fmu", m.instance));
                src.write_fmu(&out, &[(platform(), lib)]).expect("package");
                (m.instance.to_string(), out)
            })
            .collect()
    })
}

/// Runs `f` on each of the three FMUs, opened through the loader.
pub fn each(mut f: impl FnMut(&str, &Fmu)) {
    for (name, path) in fmus() {
        let fmu = Fmu::open(path).unwrap_or_else(|e| panic!("{name}: {e}"));
        f(name, &fmu);
    }
}

/// The instance's serialized FMU state: two equal snapshots mean nothing observable changed.
pub fn snapshot(inst: &mut Instance) -> Vec<u8> {
    let s = inst.get_fmu_state().expect("fmi2GetFMUstate");
    inst.serialize_fmu_state(&s).expect("serialize")
}
