//! The FMU file `verify` uses: packaged when missing or stale.
//!
//! [`ensure_fresh`] asks cargo for the release library ([`package::build_library`], a no-op when
//! the library is fresh), then repackages when the FMU is missing or older than the library or
//! `modelDescription/modelDescription.xml`. If cargo cannot be run at all (a machine with the
//! binary but no toolchain) it falls back on the existing FMU and says so; a failed build is an
//! error, never silently ignored.

use std::path::Path;
use std::time::SystemTime;

use crate::package::{self, PackageError};

/// How the FMU was obtained.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Packaging {
    /// `--fmu`: used as given.
    Given,
    /// Packaged now; why.
    Packaged(String),
    /// Already newer than the library and the XML.
    UpToDate,
    /// Cargo could not be run; the existing FMU is used and may be stale.
    CargoUnavailable(String),
}

impl Packaging {
    /// One line for the terminal and the report.
    pub fn describe(&self) -> String {
        match self {
            Packaging::Given => "given with --fmu, used as is".into(),
            Packaging::Packaged(why) => format!("packaged now: {why}"),
            Packaging::UpToDate => "up to date with the library and modelDescription.xml".into(),
            Packaging::CargoUnavailable(e) => {
                format!("cargo is unavailable ({e}); using the existing FMU, which may be stale")
            }
        }
    }
}

fn mtime(p: &Path) -> Option<SystemTime> {
    std::fs::metadata(p).and_then(|m| m.modified()).ok()
}

/// The platforms whose binaries the FMU at `fmu` carries (none if it cannot be read).
fn carried_platforms(fmu: &Path) -> Vec<package::Platform> {
    let Ok(file) = std::fs::File::open(fmu) else {
        return Vec::new();
    };
    let Ok(zip) = zip::ZipArchive::new(file) else {
        return Vec::new();
    };
    let names: Vec<String> = zip
        .file_names()
        .filter_map(|n| n.ok().map(|n| n.into_owned()))
        .collect();
    package::PLATFORMS
        .into_iter()
        .filter(|p| {
            names
                .iter()
                .any(|n| n.starts_with(&format!("binaries/{}/", p.folder)))
        })
        .collect()
}

/// Why `fmu` needs packaging from `lib` and `xml`, or `None` if it is fresh.
pub fn stale_reason(fmu: &Path, lib: &Path, xml: &Path) -> Option<String> {
    let Some(f) = mtime(fmu) else {
        return Some(format!("{} did not exist", fmu.display()));
    };
    for (what, p) in [("the library", lib), ("modelDescription.xml", xml)] {
        if mtime(p).is_some_and(|m| m > f) {
            return Some(format!("{what} {} is newer than the FMU", p.display()));
        }
    }
    None
}

/// Makes sure `fmu` is packaged from the current release library (see the
/// [module documentation](self)).
pub fn ensure_fresh(fmu: &Path) -> Result<Packaging, PackageError> {
    let platform = package::LINUX64;
    let lib = match package::build_library(platform) {
        Ok(lib) => lib,
        Err(e @ PackageError::Cargo { .. }) if fmu.exists() => {
            return Ok(Packaging::CargoUnavailable(e.to_string()));
        }
        Err(e) => return Err(e),
    };
    let xml = package::manifest_dir()
        .join("modelDescription")
        .join("modelDescription.xml");
    match stale_reason(fmu, &lib, &xml) {
        None => Ok(Packaging::UpToDate),
        Some(why) => {
            // Keep the FMU's other platforms: rebuild those it carried (win64 after `package`),
            // so that verifying never strips a binary from it.
            let mut binaries = vec![(platform, lib)];
            for other in carried_platforms(fmu) {
                if other != platform && package::check_buildable(&[other]).is_ok() {
                    binaries.push((other, package::build_library(other)?));
                }
            }
            package::write_fmu(fmu, &binaries)?;
            Ok(Packaging::Packaged(why))
        }
    }
}
