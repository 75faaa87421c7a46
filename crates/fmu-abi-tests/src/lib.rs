//! What the tests in `tests/` share: the tests of the VehicleBody library through its C ABI, in a
//! crate of their own so that what Wine, qemu and Miri build for them is the FMU's own crates
//! and the loader, not the dependencies of the root package's native-only integration tests.
//!
//! - `tests/glue.rs`: the generic glue through VehicleBody's exported FMI 2 functions,
//!   in-process (also under Miri, `scripts/miri`);
//! - `tests/model_exchange.rs`: FMI 2 Model Exchange, in-process (also under Miri);
//! - `tests/fmi3_abi.rs`: the FMI 3 functions, in-process;
//! - `tests/win64_fmu.rs`: the library through the loader, and the bit-identity scenario that
//!   `scripts/win64-test` and `scripts/aarch64-test` compare across platforms.
#![deny(unsafe_op_in_unsafe_fn)]

use std::ffi::c_char;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use fmi2_export::types::*;
use vehicle_body::fmi2_exports::{fmi2SerializeFMUstate, fmi2SerializedFMUstateSize};

/// The serialized bytes of the FMU state `s` of the instance `c` of VehicleBody, through
/// `fmi2SerializedFMUstateSize` and `fmi2SerializeFMUstate`.
///
/// # Safety
/// As for those two functions: `c` is an instance of this process's VehicleBody (or NULL) and
/// `s` one of its FMU states.
pub unsafe fn serialize(c: fmi2Component, s: fmi2FMUstate) -> Vec<u8> {
    let mut n = 0;
    unsafe {
        assert_eq!(fmi2SerializedFMUstateSize(c, s, &mut n), fmi2Status::fmi2OK);
        let mut buf = vec![0u8; n];
        assert_eq!(
            fmi2SerializeFMUstate(c, s, buf.as_mut_ptr() as *mut c_char, n),
            fmi2Status::fmi2OK
        );
        buf
    }
}

/// `VehicleBody.fmu` for this machine's platform, packaged once per test binary from the
/// release library of the workspace (built by cargo if it is stale, as `package` does), beside
/// the test program.
pub fn fmu() -> &'static Path {
    static FMU: OnceLock<PathBuf> = OnceLock::new();
    FMU.get_or_init(|| {
        let workspace = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let src = fmu_package::registry::VEHICLE_BODY.source(workspace);
        let host = fmu_package::Platform::host().expect("a platform FMUs can carry");
        let exe = std::env::current_exe().expect("current_exe");
        let stem = exe
            .file_stem()
            .unwrap_or_default()
            .to_string_lossy()
            .into_owned();
        let out = exe
            .parent()
            .expect("the test program has a directory")
            .join("test-fmus")
            .join(format!("{stem}.fmu"));
        src.package(&out, &[host]).expect("package the FMU");
        out
    })
}
