//! The FMUs this workspace builds, in one table: which cargo package each one is, where its
//! files are, which FMI versions it is archived as. `package`, `verify`, the test bench and the
//! tests take an FMU from here ([`Registered::source`]), so a new FMU is a new row.
//!
//! Every FMU is built for every row of [`PLATFORMS`](crate::PLATFORMS) that the machine can
//! build ([`buildable_platforms`](crate::buildable_platforms)); the platforms are not a property
//! of an FMU here.

use std::path::{Path, PathBuf};

use crate::{FmiVersion, FmuSource, PackageError, Platform};

/// One FMU of the workspace.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Registered {
    /// Its model identifier, the archive's file name (`VehicleBody` → `VehicleBody.fmu`).
    pub name: &'static str,
    /// The cargo package whose cdylib it carries.
    pub package: &'static str,
    /// The package's directory, relative to the workspace root.
    pub dir: &'static str,
    /// Where its `resources/` come from, relative to the workspace root, when not the
    /// package's own `resources/` ([`FmuSource::with_resources`]).
    pub resources: Option<&'static str>,
    /// The archives written for it: FMI 2.0 at `fmus/<name>.fmu`, FMI 3.0 at
    /// `fmus/fmi3/<name>.fmu` (the same binaries; [`FmuSource::write_fmu3`]).
    pub fmi_versions: &'static [FmiVersion],
}

/// The vehicle body of the paper: FMI 2.0 and 3.0, Co-Simulation and Model Exchange.
pub const VEHICLE_BODY: Registered = Registered {
    name: "VehicleBody",
    package: "vehicle-body",
    dir: ".",
    resources: None,
    fmi_versions: &[FmiVersion::Fmi2, FmiVersion::Fmi3],
};

/// The drive-cycle source of the test bench; it ships the workspace's `cycles/` (the one copy
/// of the cycle data) as its resources.
pub const DRIVE_CYCLE: Registered = Registered {
    name: "DriveCycle",
    package: "drive-cycle-fmu",
    dir: "crates/drive-cycle-fmu",
    resources: Some("cycles"),
    fmi_versions: &[FmiVersion::Fmi2],
};

/// The closed-loop driver of the test bench.
pub const DRIVER: Registered = Registered {
    name: "Driver",
    package: "driver-fmu",
    dir: "crates/driver-fmu",
    resources: None,
    fmi_versions: &[FmiVersion::Fmi2],
};

/// Every FMU of the workspace, in the order `package` writes them.
pub const FMUS: [Registered; 3] = [VEHICLE_BODY, DRIVE_CYCLE, DRIVER];

/// The FMU named `name` (its model identifier, any case), if the workspace has one.
pub fn find(name: &str) -> Option<Registered> {
    FMUS.into_iter().find(|f| f.name.eq_ignore_ascii_case(name))
}

impl Registered {
    /// The FMU's sources in the workspace at `workspace`.
    pub fn source(&self, workspace: impl Into<PathBuf>) -> FmuSource {
        let src = FmuSource::new(workspace, self.dir, self.package);
        match self.resources {
            Some(dir) => src.with_resources(dir),
            None => src,
        }
    }

    /// Where its archive of `version` goes in `dir` (the workspace's `fmus/` by convention):
    /// `<name>.fmu` for FMI 2.0, `fmi3/<name>.fmu` for FMI 3.0.
    pub fn archive_path(&self, dir: &Path, version: FmiVersion) -> PathBuf {
        let file = format!("{}.fmu", self.name);
        match version {
            FmiVersion::Fmi2 => dir.join(file),
            FmiVersion::Fmi3 => dir.join("fmi3").join(file),
        }
    }
}

/// An archive [`package_all`] wrote.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Archive {
    /// The FMU.
    pub fmu: Registered,
    /// Its FMI version.
    pub version: FmiVersion,
    /// The file.
    pub path: PathBuf,
}

/// Builds every FMU of [`FMUS`] for `platforms` once and writes each of its archives
/// ([`Registered::fmi_versions`]) into `dir`, in the order of [`FMUS`], FMI 2.0 before 3.0.
pub fn package_all(
    workspace: &Path,
    dir: &Path,
    platforms: &[Platform],
) -> Result<Vec<Archive>, PackageError> {
    crate::check_buildable(platforms)?;
    let mut written = Vec::new();
    for fmu in FMUS {
        let src = fmu.source(workspace);
        let mut binaries = Vec::new();
        for &p in platforms {
            binaries.push((p, src.build_library(p)?));
        }
        for &version in fmu.fmi_versions {
            let path = fmu.archive_path(dir, version);
            match version {
                FmiVersion::Fmi2 => src.write_fmu(&path, &binaries)?,
                FmiVersion::Fmi3 => src.write_fmu3(&path, &binaries)?,
            }
            written.push(Archive { fmu, version, path });
        }
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The table agrees with the workspace: each row's package is in its directory and its
    /// model description names the row's model identifier, for both interfaces it declares.
    #[test]
    fn every_row_is_a_package_of_the_workspace_with_its_model_identifier() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        for fmu in FMUS {
            let src = fmu.source(&root);
            let manifest = std::fs::read_to_string(src.dir.join("Cargo.toml")).unwrap();
            assert!(
                manifest.contains(&format!("name = \"{}\"", fmu.package)),
                "{}: {} is not the package in {}",
                fmu.name,
                fmu.package,
                fmu.dir
            );
            let (_, md) = src.model_description().unwrap();
            let cs = md.co_simulation.iter().map(|i| i.model_identifier.as_str());
            let me = md
                .model_exchange
                .iter()
                .map(|i| i.model_identifier.as_str());
            let ids: Vec<&str> = cs.chain(me).collect();
            assert!(
                !ids.is_empty() && ids.iter().all(|id| *id == fmu.name),
                "{}: {ids:?}",
                fmu.name
            );
            assert!(
                src.resources_dir.is_dir() || fmu.resources.is_none(),
                "{}",
                fmu.name
            );
            assert_eq!(find(&fmu.name.to_lowercase()), Some(fmu));
        }
        assert_eq!(find("Nothing"), None);
        assert_eq!(
            VEHICLE_BODY.archive_path(Path::new("fmus"), FmiVersion::Fmi3),
            Path::new("fmus/fmi3/VehicleBody.fmu")
        );
    }
}
