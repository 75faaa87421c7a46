//! The VehicleBody FMU for the CLI's tests: the workspace's release library (built by cargo if
//! it is stale, as `verify` itself does) packaged into this test build's temporary directory, so
//! that the tests never touch `fmus/`.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Output;
use std::sync::OnceLock;

/// The packaged FMU, once per test binary.
pub fn fmu() -> &'static Path {
    static FMU: OnceLock<PathBuf> = OnceLock::new();
    FMU.get_or_init(|| {
        let workspace = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let src = fmu_package::registry::VEHICLE_BODY.source(workspace);
        let host = fmu_package::Platform::host().expect("a platform FMUs can carry");
        let lib = src.build_library(host).expect("build the FMU's library");
        let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli-tests/VehicleBody.fmu");
        src.write_fmu(&out, &[(host, lib)])
            .expect("package the FMU");
        out
    })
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
