//! Shared by the integration tests: the FMU packaged from the library that this very test build
//! compiled (so `cargo test` alone tests the current code, no separate packaging step).
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use vehicle_body::package;

/// The platform of the test build.
pub fn platform() -> package::Platform {
    if cfg!(windows) {
        package::WIN64
    } else {
        package::LINUX64
    }
}

/// The cdylib cargo built for this test run: next to the test executable (in `deps/`) or one
/// level up.
pub fn library() -> PathBuf {
    let exe = std::env::current_exe().expect("current_exe");
    let deps = exe
        .parent()
        .expect("test executable has a parent directory");
    let name = platform().cargo_name;
    for dir in [deps, deps.parent().unwrap_or(deps)] {
        let lib = dir.join(name);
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
        package::write_fmu(&out, &[(platform(), library())]).expect("package the FMU");
        out
    })
}
