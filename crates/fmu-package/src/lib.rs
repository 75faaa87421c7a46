//! Packaging an FMU: its cdylib built with cargo for each platform, its `modelDescription.xml`,
//! its `resources/` and a documentation page, zipped as the FMI 2.0 standard lays out an `.fmu`
//! (section 2.3), and the FMI 3.0 archive of the same binaries ([`FmuSource::write_fmu3`]), its
//! model description generated from the FMI 2.0 one. It knows no model: a [`FmuSource`] names the cargo package and where its files
//! are, all found at run time (no path is fixed at build time).
//!
//! - [`FmuSource`]: one FMU of a workspace; [`FmuSource::build_library`], [`FmuSource::write_fmu`],
//!   [`FmuSource::package`].
//! - [`ensure_fresh`]: repackage an FMU when it is missing or older than its library or XML,
//!   rebuilding every platform it carried.
//! - [`Platform`]s, and what building each one needs ([`missing_tools`], [`buildable_platforms`]).
//!
//! The archive is reproducible: entries in a fixed order, a fixed timestamp, deflate.

use fmi2_schema::{Causality, ModelDescription, Value};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::SystemTime;

/// A platform folder of an FMU and how libraries are named there and by cargo. One row of
/// [`PLATFORMS`] per platform: a new platform is a new row (and its tools in [`missing_tools`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Platform {
    /// The FMI 2.0 platform folder under `binaries/`.
    pub folder: &'static str,
    /// The FMI 3.0 platform tuple, its folder under `binaries/` in the FMI 3 archive.
    pub fmi3_folder: &'static str,
    /// The Rust target triple that builds it.
    pub target: &'static str,
    /// What cargo puts before a cdylib's name (`lib` on Linux).
    pub cargo_prefix: &'static str,
    /// The file extension, in cargo's output and in the FMU (`<modelIdentifier>.<ext>`).
    pub extension: &'static str,
}

pub const LINUX64: Platform = Platform {
    folder: "linux64",
    fmi3_folder: "x86_64-linux",
    target: "x86_64-unknown-linux-gnu",
    cargo_prefix: "lib",
    extension: "so",
};

pub const WIN64: Platform = Platform {
    folder: "win64",
    fmi3_folder: "x86_64-windows",
    target: "x86_64-pc-windows-gnu",
    cargo_prefix: "",
    extension: "dll",
};

/// Linux on 64-bit ARM, cross-compiled with Debian's `gcc-aarch64-linux-gnu`. FMI 2.0 names no
/// folder for it (its folders are linux64, win64, darwin64 and the 32-bit ones); the FMI 2
/// archive uses the FMI 3 platform tuple, which our loader looks for on such a machine. fmpy on
/// aarch64 looks for `linux64` in an FMI 2 archive: there, take the FMI 3 archive.
pub const AARCH64_LINUX: Platform = Platform {
    folder: "aarch64-linux",
    fmi3_folder: "aarch64-linux",
    target: "aarch64-unknown-linux-gnu",
    cargo_prefix: "lib",
    extension: "so",
};

/// Every platform this crate knows how to build, in packaging order.
pub const PLATFORMS: [Platform; 3] = [LINUX64, WIN64, AARCH64_LINUX];

/// The MinGW-w64 linker that `.cargo/config.toml` names for `x86_64-pc-windows-gnu` (and
/// rustc's own default for that target); `CARGO_TARGET_X86_64_PC_WINDOWS_GNU_LINKER` overrides.
pub const MINGW_LINKER: &str = "x86_64-w64-mingw32-gcc";

/// The cross linker that `.cargo/config.toml` names for `aarch64-unknown-linux-gnu`;
/// `CARGO_TARGET_AARCH64_UNKNOWN_LINUX_GNU_LINKER` overrides.
pub const AARCH64_LINKER: &str = "aarch64-linux-gnu-gcc";

/// The linker a cross platform needs: the variable that overrides it, its default name, what
/// it is and how to install it. `None` for a platform rustc links with the host's tools.
fn cross_linker(
    platform: Platform,
) -> Option<(&'static str, &'static str, &'static str, &'static str)> {
    if platform == WIN64 {
        Some((
            "CARGO_TARGET_X86_64_PC_WINDOWS_GNU_LINKER",
            MINGW_LINKER,
            "the MinGW-w64 linker",
            "apt-get install gcc-mingw-w64-x86-64",
        ))
    } else if platform == AARCH64_LINUX {
        Some((
            "CARGO_TARGET_AARCH64_UNKNOWN_LINUX_GNU_LINKER",
            AARCH64_LINKER,
            "the AArch64 cross linker",
            "apt-get install gcc-aarch64-linux-gnu libc6-dev-arm64-cross",
        ))
    } else {
        None
    }
}

impl Platform {
    /// The platform of the running program, if it is one an FMU of ours can carry.
    pub fn host() -> Option<Platform> {
        if cfg!(all(target_os = "linux", target_arch = "x86_64")) {
            Some(LINUX64)
        } else if cfg!(all(windows, target_arch = "x86_64", target_env = "gnu")) {
            Some(WIN64)
        } else if cfg!(all(target_os = "linux", target_arch = "aarch64")) {
            Some(AARCH64_LINUX)
        } else {
            None
        }
    }

    /// Whether this is the platform cargo builds for without `--target`.
    pub fn is_host(self) -> bool {
        Platform::host() == Some(self)
    }

    /// The file name cargo gives the cdylib of the library crate `lib_name` (`vehicle_body`).
    pub fn cargo_file_name(self, lib_name: &str) -> String {
        format!("{}{lib_name}.{}", self.cargo_prefix, self.extension)
    }

    /// The path of the binary inside the FMU for `model_identifier`.
    pub fn fmu_entry(self, model_identifier: &str) -> String {
        self.entry(FmiVersion::Fmi2, model_identifier)
    }

    /// The path of the binary inside the FMU of FMI version `version` for `model_identifier`.
    pub fn entry(self, version: FmiVersion, model_identifier: &str) -> String {
        let folder = match version {
            FmiVersion::Fmi2 => self.folder,
            FmiVersion::Fmi3 => self.fmi3_folder,
        };
        format!("binaries/{folder}/{model_identifier}.{}", self.extension)
    }
}

/// The FMI version of an archive: the same binary serves both (it exports `fmi2*` and `fmi3*`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FmiVersion {
    Fmi2,
    Fmi3,
}

impl FmiVersion {
    /// As the documentation page names the interface.
    pub fn label(self) -> &'static str {
        match self {
            FmiVersion::Fmi2 => "FMI 2.0 Co-Simulation",
            FmiVersion::Fmi3 => "FMI 3.0 Co-Simulation",
        }
    }
}

/// One thing a platform's build needs that this machine lacks, and how to get it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Missing {
    /// What is missing, e.g. "the Rust target x86_64-pc-windows-gnu".
    pub what: String,
    /// The command that installs it.
    pub fix: String,
}

impl std::fmt::Display for Missing {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} (install: {})", self.what, self.fix)
    }
}

/// The tools building `platform` needs that are not there; empty when it can be built.
///
/// Checked before cargo runs, so that a missing cross toolchain is named plainly instead of
/// surfacing as a linker or `can't find crate for std` error deep in cargo's output.
pub fn missing_tools(platform: Platform) -> Vec<Missing> {
    if platform.is_host() {
        return Vec::new();
    }
    let mut missing = Vec::new();
    if !rust_target_installed(platform.target) {
        missing.push(Missing {
            what: format!("the Rust target {}", platform.target),
            fix: format!("rustup target add {}", platform.target),
        });
    }
    if let Some((var, default, what, fix)) = cross_linker(platform) {
        let linker = std::env::var(var).unwrap_or_else(|_| default.into());
        if find_program(&linker).is_none() {
            missing.push(Missing {
                what: format!("{what} {linker}"),
                fix: fix.into(),
            });
        }
    }
    missing
}

/// Whether rustc has the standard library for `target` (`rustup target add` installs it).
fn rust_target_installed(target: &str) -> bool {
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    let out = Command::new(rustc)
        .args(["--print", "target-libdir", "--target", target])
        .output();
    let Ok(out) = out else { return false };
    if !out.status.success() {
        return false;
    }
    let dir = PathBuf::from(String::from_utf8_lossy(&out.stdout).trim());
    std::fs::read_dir(dir)
        .map(|entries| {
            entries.flatten().any(|e| {
                let name = e.file_name();
                let name = name.to_string_lossy();
                name.starts_with("libstd-") && name.ends_with(".rlib")
            })
        })
        .unwrap_or(false)
}

/// `program` as found on `PATH` (or as given, when it is a path).
fn find_program(program: &str) -> Option<PathBuf> {
    let p = Path::new(program);
    if p.components().count() > 1 {
        return p.is_file().then(|| p.to_path_buf());
    }
    let exe_names: Vec<String> = if cfg!(windows) {
        vec![format!("{program}.exe"), program.to_string()]
    } else {
        vec![program.to_string()]
    };
    std::env::split_paths(&std::env::var_os("PATH")?)
        .flat_map(|dir| exe_names.iter().map(move |n| dir.join(n)))
        .find(|c| c.is_file())
}

/// Refuses, naming every missing tool of every platform, unless all of `platforms` can be
/// built. Call it before building any of them, so that `--platform all` fails at once.
pub fn check_buildable(platforms: &[Platform]) -> Result<(), PackageError> {
    let missing: Vec<(Platform, Vec<Missing>)> = platforms
        .iter()
        .map(|&p| (p, missing_tools(p)))
        .filter(|(_, m)| !m.is_empty())
        .collect();
    if missing.is_empty() {
        return Ok(());
    }
    let mut why = missing
        .iter()
        .map(|(p, m)| {
            format!(
                "{} cannot be built here: missing {}",
                p.folder,
                describe_missing(m)
            )
        })
        .collect::<Vec<_>>()
        .join("; ");
    let others: Vec<&str> = PLATFORMS
        .iter()
        .filter(|p| missing_tools(**p).is_empty())
        .map(|p| p.folder)
        .collect();
    if let [only] = others.as_slice() {
        why.push_str(&format!("; to package without it: --platform {only}"));
    }
    Err(PackageError::Toolchain(why))
}

/// The missing tools as one phrase: `a (install: x)`, `a (…) and b (…)`, `a (…), b (…) and c (…)`.
pub fn describe_missing(items: &[Missing]) -> String {
    let items: Vec<String> = items.iter().map(|m| m.to_string()).collect();
    match items.split_last() {
        None => String::new(),
        Some((last, [])) => last.clone(),
        Some((last, rest)) => format!("{} and {last}", rest.join(", ")),
    }
}

/// The platforms that can be built here, and for each one that cannot, why not. For a default
/// that packages every platform it can and says which it left out.
pub fn buildable_platforms() -> (Vec<Platform>, Vec<(Platform, Vec<Missing>)>) {
    let mut yes = Vec::new();
    let mut no = Vec::new();
    for p in PLATFORMS {
        let m = missing_tools(p);
        if m.is_empty() {
            yes.push(p);
        } else {
            no.push((p, m));
        }
    }
    (yes, no)
}

#[derive(Debug, thiserror::Error)]
pub enum PackageError {
    #[error("{0}")]
    Toolchain(String),
    #[error("cannot run cargo to build the {platform} library: {source}")]
    Cargo {
        platform: &'static str,
        source: std::io::Error,
    },
    #[error("building the {platform} library failed ({status}); see the cargo output above")]
    Build {
        platform: &'static str,
        status: std::process::ExitStatus,
    },
    #[error("cannot find the cargo workspace: {0}")]
    Workspace(String),
    #[error("the library {0} does not exist")]
    MissingLibrary(PathBuf),
    #[error("{path}: {source}")]
    ModelDescription {
        path: PathBuf,
        source: Box<fmi2_schema::ModelDescriptionError>,
    },
    #[error("{path} declares no <CoSimulation> (no modelIdentifier to name the binary)")]
    NoCoSimulation { path: PathBuf },
    #[error("{path}: no FMI 3.0 model description: {source}")]
    Fmi3Xml {
        path: PathBuf,
        source: fmi3_export::model_description::Fmi3XmlError,
    },
    #[error("reading {path}: {source}")]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("writing {path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("writing {path}: {source}")]
    Zip {
        path: PathBuf,
        source: zip::result::ZipError,
    },
}

/// The root of the cargo workspace the current directory is in, as `cargo locate-project
/// --workspace` says. Asked at run time, so that a binary built in one place packages the
/// checkout it is run in.
pub fn workspace_root() -> Result<PathBuf, PackageError> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(&cargo)
        .args(["locate-project", "--workspace", "--message-format", "plain"])
        .output()
        .map_err(|e| PackageError::Workspace(format!("cannot run {cargo}: {e}")))?;
    if !out.status.success() {
        return Err(PackageError::Workspace(format!(
            "{} (run this from the repository's checkout)",
            String::from_utf8_lossy(&out.stderr).trim()
        )));
    }
    let manifest = PathBuf::from(String::from_utf8_lossy(&out.stdout).trim());
    manifest
        .parent()
        .map(Path::to_path_buf)
        .ok_or_else(|| PackageError::Workspace(format!("odd manifest path {}", manifest.display())))
}

/// One FMU of a workspace: the cargo package whose cdylib it carries, and where its files are.
///
/// The package directory holds `modelDescription/modelDescription.xml` and, optionally,
/// `resources/` (copied into the FMU's `resources/`; [`FmuSource::with_resources`] takes them
/// from elsewhere).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FmuSource {
    /// The workspace root: where cargo runs and `target/` is (unless `CARGO_TARGET_DIR`).
    pub workspace: PathBuf,
    /// The cargo package name (`vehicle-body`).
    pub package: String,
    /// Its library crate name (`vehicle_body`), which names the cdylib.
    pub lib_name: String,
    /// The package's directory.
    pub dir: PathBuf,
    /// The folder whose files go into the FMU's `resources/` (default: the package's
    /// `resources/`).
    pub resources_dir: PathBuf,
}

impl FmuSource {
    /// The package `package` in directory `dir` (relative to `workspace`); the library name is
    /// the package name with `-` as `_`, as cargo makes it.
    pub fn new(workspace: impl Into<PathBuf>, dir: impl AsRef<Path>, package: &str) -> FmuSource {
        let workspace = workspace.into();
        let dir = workspace.join(dir);
        FmuSource {
            resources_dir: dir.join("resources"),
            dir,
            workspace,
            package: package.into(),
            lib_name: package.replace('-', "_"),
        }
    }

    /// The same source with its FMU resources taken from `dir` (relative to the workspace): an
    /// FMU that ships data kept elsewhere in the workspace (DriveCycle.fmu ships `cycles/`)
    /// packs the one copy instead of a second one committed beside the crate.
    pub fn with_resources(mut self, dir: impl AsRef<Path>) -> FmuSource {
        self.resources_dir = self.workspace.join(dir);
        self
    }

    /// `modelDescription/modelDescription.xml` of the package.
    pub fn model_description_path(&self) -> PathBuf {
        self.dir
            .join("modelDescription")
            .join("modelDescription.xml")
    }

    /// The model description's text and its parse.
    pub fn model_description(&self) -> Result<(String, ModelDescription), PackageError> {
        let path = self.model_description_path();
        let xml = std::fs::read_to_string(&path).map_err(|source| PackageError::Read {
            path: path.clone(),
            source,
        })?;
        let md =
            ModelDescription::from_xml(&xml).map_err(|source| PackageError::ModelDescription {
                path,
                source: Box::new(source),
            })?;
        Ok((xml, md))
    }

    /// `fmus/<modelIdentifier>.fmu` in the workspace: where `package` writes by default.
    pub fn default_fmu_path(&self) -> Result<PathBuf, PackageError> {
        let (_, md) = self.model_description()?;
        Ok(self
            .workspace
            .join("fmus")
            .join(format!("{}.fmu", model_identifier(&md, self)?)))
    }

    /// Where cargo puts the release cdylib for `platform`.
    pub fn library_path(&self, platform: Platform) -> PathBuf {
        let target_dir = std::env::var_os("CARGO_TARGET_DIR")
            .map(PathBuf::from)
            .unwrap_or_else(|| self.workspace.join("target"));
        let dir = if platform.is_host() {
            target_dir.join("release")
        } else {
            target_dir.join(platform.target).join("release")
        };
        dir.join(platform.cargo_file_name(&self.lib_name))
    }

    /// Builds the cdylib for `platform` in release mode with cargo and returns its path.
    ///
    /// Only this package is built (`-p`), so its library links its own dependencies and no
    /// other crate of the workspace. win64 is built as the cdylib alone (`cargo rustc
    /// --crate-type cdylib`): built together with the rlib, every public function keeps
    /// external linkage, and GNU ld does not drop unused functions from a PE image (each one's
    /// unwind entry in `.pdata` refers to it). The ELF linker drops them, so linux64 keeps the
    /// plain `cargo build`, which `cargo test` reuses.
    pub fn build_library(&self, platform: Platform) -> Result<PathBuf, PackageError> {
        check_buildable(&[platform])?;
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
        let mut cmd = Command::new(cargo);
        cmd.current_dir(&self.workspace);
        if platform == WIN64 {
            cmd.args(["rustc", "--release", "--lib", "--crate-type", "cdylib"]);
        } else {
            cmd.args(["build", "--release", "--lib"]);
        }
        cmd.args(["-p", &self.package]);
        if !platform.is_host() {
            cmd.args(["--target", platform.target]);
        }
        let status = cmd.status().map_err(|source| PackageError::Cargo {
            platform: platform.folder,
            source,
        })?;
        if !status.success() {
            return Err(PackageError::Build {
                platform: platform.folder,
                status,
            });
        }
        let lib = self.library_path(platform);
        if lib.exists() {
            Ok(lib)
        } else {
            Err(PackageError::MissingLibrary(lib))
        }
    }

    /// Builds every one of `platforms` and writes the FMU at `out`.
    pub fn package(&self, out: &Path, platforms: &[Platform]) -> Result<(), PackageError> {
        check_buildable(platforms)?;
        let mut binaries = Vec::new();
        for &p in platforms {
            binaries.push((p, self.build_library(p)?));
        }
        self.write_fmu(out, &binaries)
    }

    /// Writes the FMU at `out` with one binary per `(platform, library path)`.
    pub fn write_fmu(
        &self,
        out: &Path,
        binaries: &[(Platform, PathBuf)],
    ) -> Result<(), PackageError> {
        let (xml, md) = self.model_description()?;
        self.write_archive(out, FmiVersion::Fmi2, &xml, &md, binaries)
    }

    /// Writes the FMI 3.0 archive of the same binaries at `out` (by convention
    /// `fmus/fmi3/<modelIdentifier>.fmu`): its model description generated from the FMI 2.0
    /// one ([`fmi3_export::model_description::from_fmi2`]), each binary in its FMI 3 platform
    /// folder, the same resources. The binaries must export the `fmi3*` functions.
    pub fn write_fmu3(
        &self,
        out: &Path,
        binaries: &[(Platform, PathBuf)],
    ) -> Result<(), PackageError> {
        let (_, md) = self.model_description()?;
        let xml = fmi3_export::model_description::from_fmi2(&md).map_err(|source| {
            PackageError::Fmi3Xml {
                path: self.model_description_path(),
                source,
            }
        })?;
        self.write_archive(out, FmiVersion::Fmi3, &xml, &md, binaries)
    }

    fn write_archive(
        &self,
        out: &Path,
        version: FmiVersion,
        xml: &str,
        md: &ModelDescription,
        binaries: &[(Platform, PathBuf)],
    ) -> Result<(), PackageError> {
        let id = model_identifier(md, self)?;
        let io = |source| PackageError::Io {
            path: out.to_path_buf(),
            source,
        };
        let zerr = |source| PackageError::Zip {
            path: out.to_path_buf(),
            source,
        };
        if let Some(dir) = out.parent() {
            std::fs::create_dir_all(dir).map_err(io)?;
        }
        // Write next to the target and rename, so a reader never sees a half-written FMU.
        let tmp = out.with_extension("fmu.partial");
        let file = std::fs::File::create(&tmp).map_err(io)?;
        let mut zip = zip::ZipWriter::new(file);
        let options = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated)
            .last_modified_time(zip::DateTime::default())
            .unix_permissions(0o644);
        zip.start_file("modelDescription.xml", options)
            .map_err(zerr)?;
        zip.write_all(xml.as_bytes()).map_err(io)?;
        for (platform, lib) in binaries {
            let bytes = std::fs::read(lib).map_err(|source| PackageError::Read {
                path: lib.clone(),
                source,
            })?;
            zip.start_file(platform.entry(version, id), options.unix_permissions(0o755))
                .map_err(zerr)?;
            zip.write_all(&bytes).map_err(io)?;
        }
        for (name, path) in self.resources()? {
            let bytes =
                std::fs::read(&path).map_err(|source| PackageError::Read { path, source })?;
            zip.start_file(format!("resources/{name}"), options)
                .map_err(zerr)?;
            zip.write_all(&bytes).map_err(io)?;
        }
        zip.start_file("documentation/index.html", options)
            .map_err(zerr)?;
        zip.write_all(documentation_page(md, version).as_bytes())
            .map_err(io)?;
        zip.finish().map_err(zerr)?;
        std::fs::rename(&tmp, out).map_err(io)?;
        Ok(())
    }

    /// The files of [`FmuSource::resources_dir`] (not recursive), sorted by name.
    fn resources(&self) -> Result<Vec<(String, PathBuf)>, PackageError> {
        let dir = self.resources_dir.clone();
        let Ok(entries) = std::fs::read_dir(&dir) else {
            return Ok(Vec::new());
        };
        let mut files = Vec::new();
        for e in entries {
            let e = e.map_err(|source| PackageError::Read {
                path: dir.clone(),
                source,
            })?;
            if e.path().is_file() {
                files.push((e.file_name().to_string_lossy().into_owned(), e.path()));
            }
        }
        files.sort();
        Ok(files)
    }
}

fn model_identifier<'a>(
    md: &'a ModelDescription,
    src: &FmuSource,
) -> Result<&'a str, PackageError> {
    md.co_simulation
        .as_ref()
        .map(|cs| cs.model_identifier.as_str())
        .ok_or_else(|| PackageError::NoCoSimulation {
            path: src.model_description_path(),
        })
}

/// How an FMU was obtained by [`ensure_fresh`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Packaging {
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
pub fn carried_platforms(fmu: &Path) -> Vec<Platform> {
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
    PLATFORMS
        .into_iter()
        .filter(|p| {
            names.iter().any(|n| {
                [p.folder, p.fmi3_folder]
                    .iter()
                    .any(|f| n.starts_with(&format!("binaries/{f}/")))
            })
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

/// Makes sure `fmu` is packaged from the current release library of `src`: asks cargo for the
/// library (a no-op when it is fresh), then repackages when the FMU is missing or older than
/// the library or the XML, rebuilding every platform the FMU carried so that no binary is
/// dropped. If cargo cannot be run at all (a machine with the binary but no toolchain), the
/// existing FMU is used and the result says so; a failed build is an error.
pub fn ensure_fresh(src: &FmuSource, fmu: &Path) -> Result<Packaging, PackageError> {
    let Some(host) = Platform::host() else {
        return Err(PackageError::Toolchain(
            "this machine is neither linux64 nor win64: no FMU binary can be built here".into(),
        ));
    };
    let lib = match src.build_library(host) {
        Ok(lib) => lib,
        Err(e @ PackageError::Cargo { .. }) if fmu.exists() => {
            return Ok(Packaging::CargoUnavailable(e.to_string()));
        }
        Err(e) => return Err(e),
    };
    match stale_reason(fmu, &lib, &src.model_description_path()) {
        None => Ok(Packaging::UpToDate),
        Some(why) => {
            let mut binaries = vec![(host, lib)];
            for other in carried_platforms(fmu) {
                if other != host && check_buildable(&[other]).is_ok() {
                    binaries.push((other, src.build_library(other)?));
                }
            }
            src.write_fmu(fmu, &binaries)?;
            Ok(Packaging::Packaged(why))
        }
    }
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// `documentation/index.html`: what the FMU is (the model description's `description`) and a
/// table of its variables with their descriptions, all from the XML.
pub fn documentation_html(md: &ModelDescription) -> String {
    documentation_page(md, FmiVersion::Fmi2)
}

/// [`documentation_html`] for the archive of FMI version `version`.
pub fn documentation_page(md: &ModelDescription, version: FmiVersion) -> String {
    let mut rows = String::new();
    for v in &md.model_variables {
        let start = match v.start() {
            Some(Value::Real(x)) => format!("{x}"),
            Some(other) => other.to_string(),
            None => String::new(),
        };
        let ty = md
            .unit_of(v)
            .map(str::to_string)
            .unwrap_or_else(|| v.variable_type().name().to_string());
        rows.push_str(&format!(
            "<tr><td><code>{}</code></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
            html_escape(&v.name),
            v.value_reference,
            v.causality,
            v.variability,
            html_escape(&ty),
            html_escape(&start),
            html_escape(v.description.as_deref().unwrap_or("")),
        ));
    }
    let inputs = md
        .model_variables
        .iter()
        .filter(|v| v.causality == Causality::Input)
        .map(|v| v.name.as_str())
        .collect::<Vec<_>>()
        .join(", ");
    let name = html_escape(&md.model_name);
    format!(
        r#"<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{name} FMU</title>
<style>body{{font-family:sans-serif;max-width:60em;margin:2em auto}}td,th{{padding:0 .6em;text-align:left;vertical-align:top}}</style>
</head><body>
<h1>{name}</h1>
<p>{description}</p>
<p>{label}. Inputs: {inputs}.</p>
<h2>Variables</h2>
<table><tr><th>name</th><th>value reference</th><th>causality</th><th>variability</th><th>unit / type</th><th>start</th><th>description</th></tr>
{rows}</table>
<p>GUID <code>{guid}</code>.</p>
</body></html>
"#,
        description = html_escape(md.description.as_deref().unwrap_or("")),
        inputs = if inputs.is_empty() {
            "none".into()
        } else {
            inputs
        },
        guid = html_escape(&md.guid),
        label = version.label(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_host_platform_needs_nothing() {
        // Independent of `Platform::host`: the platform of this very test binary.
        let host = if cfg!(all(target_os = "linux", target_arch = "x86_64")) {
            LINUX64
        } else if cfg!(all(windows, target_arch = "x86_64")) {
            WIN64
        } else {
            return;
        };
        assert_eq!(Platform::host(), Some(host));
        assert_eq!(missing_tools(host), Vec::new());
        assert!(check_buildable(&[host]).is_ok());
    }

    #[test]
    fn library_names_follow_cargo_and_the_fmi_layout() {
        assert_eq!(
            LINUX64.cargo_file_name("vehicle_body"),
            "libvehicle_body.so"
        );
        assert_eq!(WIN64.cargo_file_name("vehicle_body"), "vehicle_body.dll");
        assert_eq!(
            LINUX64.fmu_entry("VehicleBody"),
            "binaries/linux64/VehicleBody.so"
        );
        assert_eq!(
            WIN64.fmu_entry("VehicleBody"),
            "binaries/win64/VehicleBody.dll"
        );
        assert_eq!(
            LINUX64.entry(FmiVersion::Fmi3, "VehicleBody"),
            "binaries/x86_64-linux/VehicleBody.so"
        );
        assert_eq!(
            WIN64.entry(FmiVersion::Fmi3, "VehicleBody"),
            "binaries/x86_64-windows/VehicleBody.dll"
        );
    }

    #[test]
    fn the_workspace_is_found_at_run_time() {
        let root = workspace_root().expect("tests run inside the workspace");
        assert!(root.join("Cargo.toml").is_file());
        assert!(root.join("crates/fmu-package").is_dir());
        let src = FmuSource::new(&root, ".", "vehicle-body");
        assert_eq!(src.lib_name, "vehicle_body");
        assert_eq!(
            src.default_fmu_path().unwrap(),
            root.join("fmus/VehicleBody.fmu")
        );
    }

    #[test]
    fn a_stale_fmu_is_named_with_the_newer_file() {
        let dir = tempfile::tempdir().unwrap();
        let (fmu, lib, xml) = (
            dir.path().join("a.fmu"),
            dir.path().join("l"),
            dir.path().join("x"),
        );
        assert!(
            stale_reason(&fmu, &lib, &xml)
                .unwrap()
                .contains("did not exist")
        );
        std::fs::write(&lib, b"").unwrap();
        std::fs::write(&xml, b"").unwrap();
        std::thread::sleep(std::time::Duration::from_millis(20));
        std::fs::write(&fmu, b"").unwrap();
        assert_eq!(stale_reason(&fmu, &lib, &xml), None);
        std::thread::sleep(std::time::Duration::from_millis(20));
        std::fs::write(&xml, b"x").unwrap();
        assert!(
            stale_reason(&fmu, &lib, &xml)
                .unwrap()
                .contains("modelDescription.xml")
        );
    }

    #[test]
    fn missing_tools_are_named_with_their_fix() {
        let m = |w: &str| Missing {
            what: w.into(),
            fix: format!("get {w}"),
        };
        assert_eq!(describe_missing(&[m("a")]), "a (install: get a)");
        assert_eq!(
            describe_missing(&[m("a"), m("b"), m("c")]),
            "a (install: get a), b (install: get b) and c (install: get c)"
        );
    }

    #[test]
    fn a_missing_program_is_not_found() {
        assert!(find_program("no-such-program-vehicle-body").is_none());
        assert!(find_program("/no/such/dir/x86_64-w64-mingw32-gcc").is_none());
    }
}
