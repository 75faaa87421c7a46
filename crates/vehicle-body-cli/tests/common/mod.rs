//! The VehicleBody FMU for the CLI's tests: the workspace's release library (built by cargo if
//! it is stale, as `verify` itself does) packaged into this test build's temporary directory, so
//! that the tests never touch `fmus/`.
#![allow(dead_code)]

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

/// The packaged FMU, once per test binary.
pub fn fmu() -> &'static Path {
    static FMU: OnceLock<PathBuf> = OnceLock::new();
    FMU.get_or_init(|| package("VehicleBody.fmu", fmu_package::FmuSource::write_fmu))
}

/// The FMI 3.0 archive of the same library, once per test binary.
pub fn fmu3() -> &'static Path {
    static FMU: OnceLock<PathBuf> = OnceLock::new();
    FMU.get_or_init(|| package("fmi3/VehicleBody.fmu", fmu_package::FmuSource::write_fmu3))
}

/// The release library packaged by `write` at `name` in this test build's directory.
fn package<E: std::fmt::Debug>(
    name: &str,
    write: impl FnOnce(
        &fmu_package::FmuSource,
        &Path,
        &[(fmu_package::Platform, PathBuf)],
    ) -> Result<(), E>,
) -> PathBuf {
    let workspace = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let src = fmu_package::registry::VEHICLE_BODY.source(workspace);
    let host = fmu_package::Platform::host().expect("a platform FMUs can carry");
    let lib = src.build_library(host).expect("build the FMU's library");
    let out = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("cli-tests")
        .join(name);
    write(&src, &out, &[(host, lib)]).expect("package the FMU");
    out
}

/// Runs the `vehicle-body` binary with `args` to its end.
pub fn cli<S: AsRef<OsStr>>(args: impl IntoIterator<Item = S>) -> Output {
    Command::new(env!("CARGO_BIN_EXE_vehicle-body"))
        .args(args)
        .output()
        .expect("run vehicle-body")
}

/// A process's output as text.
pub fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// `o` exited with status 0 (else the failure shows its stderr).
pub fn assert_ok(o: &Output) {
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
}

/// `o` exited with `code` and its stderr says `what`.
pub fn assert_exit_saying(o: &Output, code: i32, what: &str) {
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(code), "{err}");
    assert!(err.contains(what), "{err}");
}
