//! Packaging: `modelDescription.xml`, the binaries and a short documentation page zipped into
//! an `.fmu` laid out as the FMI 2.0 standard says (section 2.3).
//!
//! The archive is reproducible: entries in a fixed order, a fixed timestamp, deflate.

use crate::fmi2::table::{Causality, Start, VarType};
use crate::vehicle::{MODEL_DESCRIPTION_XML, MODEL_INFO};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

/// A platform folder of an FMU and how its library is named there and by cargo.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Platform {
    /// The FMI platform folder under `binaries/`.
    pub folder: &'static str,
    /// The Rust target triple that builds it.
    pub target: &'static str,
    /// The file name cargo gives the cdylib.
    pub cargo_name: &'static str,
    /// The file extension in the FMU (`<modelIdentifier>.<ext>`).
    pub extension: &'static str,
}

pub const LINUX64: Platform = Platform {
    folder: "linux64",
    target: "x86_64-unknown-linux-gnu",
    cargo_name: "libvehicle_body.so",
    extension: "so",
};

pub const WIN64: Platform = Platform {
    folder: "win64",
    target: "x86_64-pc-windows-gnu",
    cargo_name: "vehicle_body.dll",
    extension: "dll",
};

/// Every platform this crate knows how to build, in packaging order.
pub const PLATFORMS: [Platform; 2] = [LINUX64, WIN64];

/// The MinGW-w64 linker that `.cargo/config.toml` names for `x86_64-pc-windows-gnu` (and
/// rustc's own default for that target); `CARGO_TARGET_X86_64_PC_WINDOWS_GNU_LINKER` overrides.
pub const MINGW_LINKER: &str = "x86_64-w64-mingw32-gcc";

impl Platform {
    /// The platform of the running program, if it is one an FMU of ours can carry.
    pub fn host() -> Option<Platform> {
        if cfg!(all(target_os = "linux", target_arch = "x86_64")) {
            Some(LINUX64)
        } else if cfg!(all(windows, target_arch = "x86_64", target_env = "gnu")) {
            Some(WIN64)
        } else {
            None
        }
    }

    /// Whether this is the platform cargo builds for without `--target`.
    pub fn is_host(self) -> bool {
        Platform::host() == Some(self)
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
    if platform == WIN64 {
        let linker = std::env::var("CARGO_TARGET_X86_64_PC_WINDOWS_GNU_LINKER")
            .unwrap_or_else(|_| MINGW_LINKER.into());
        if find_program(&linker).is_none() {
            missing.push(Missing {
                what: format!("the MinGW-w64 linker {linker}"),
                fix: "apt-get install gcc-mingw-w64-x86-64".into(),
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
    #[error("the library {0} does not exist")]
    MissingLibrary(PathBuf),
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

/// The crate's own directory (where `Cargo.toml` is).
pub fn manifest_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The default output: `fmus/VehicleBody.fmu` in the crate.
pub fn default_fmu_path() -> PathBuf {
    manifest_dir()
        .join("fmus")
        .join(format!("{}.fmu", MODEL_INFO.model_identifier))
}

/// Builds the cdylib for `platform` in release mode with cargo and returns its path.
///
/// win64 is built as the cdylib alone (`cargo rustc --crate-type cdylib`). Built together with
/// the rlib, every public function of the crate keeps external linkage, and GNU ld does not
/// drop unused functions from a PE image (each one's unwind entry in `.pdata` refers to it), so
/// the DLL would carry the whole crate, loader, verification and CLI included: 5.7 MB instead
/// of 1.35 MB. The ELF linker drops them, so linux64 keeps the plain `cargo build`, which
/// `cargo test` reuses.
pub fn build_library(platform: Platform) -> Result<PathBuf, PackageError> {
    check_buildable(&[platform])?;
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let host = platform.is_host();
    let mut cmd = Command::new(cargo);
    cmd.current_dir(manifest_dir());
    if platform == WIN64 {
        cmd.args(["rustc", "--release", "--lib", "--crate-type", "cdylib"]);
    } else {
        cmd.args(["build", "--release", "--lib"]);
    }
    if !host {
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
    let target_dir = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| manifest_dir().join("target"));
    let dir = if host {
        target_dir.join("release")
    } else {
        target_dir.join(platform.target).join("release")
    };
    let lib = dir.join(platform.cargo_name);
    if lib.exists() {
        Ok(lib)
    } else {
        Err(PackageError::MissingLibrary(lib))
    }
}

/// Writes the FMU at `out` with one binary per `(platform, library path)`.
pub fn write_fmu(out: &Path, binaries: &[(Platform, PathBuf)]) -> Result<(), PackageError> {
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
    zip.write_all(MODEL_DESCRIPTION_XML.as_bytes())
        .map_err(io)?;
    for (platform, lib) in binaries {
        let bytes = std::fs::read(lib).map_err(|source| PackageError::Io {
            path: lib.clone(),
            source,
        })?;
        let name = format!(
            "binaries/{}/{}.{}",
            platform.folder, MODEL_INFO.model_identifier, platform.extension
        );
        zip.start_file(name, options.unix_permissions(0o755))
            .map_err(zerr)?;
        zip.write_all(&bytes).map_err(io)?;
    }
    zip.start_file("documentation/index.html", options)
        .map_err(zerr)?;
    zip.write_all(documentation_html().as_bytes()).map_err(io)?;
    zip.finish().map_err(zerr)?;
    std::fs::rename(&tmp, out).map_err(io)?;
    Ok(())
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// `documentation/index.html`: what the FMU is, and its variables, from the variable table.
pub fn documentation_html() -> String {
    let mut rows = String::new();
    for v in MODEL_INFO.variables {
        let start = match v.start {
            Some(Start::Real(x)) => format!("{x}"),
            Some(Start::Boolean(b)) => format!("{b}"),
            None => String::new(),
        };
        let ty = match v.ty {
            VarType::Real => v.unit.unwrap_or("1"),
            other => other.name(),
        };
        rows.push_str(&format!(
            "<tr><td><code>{}</code></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
            html_escape(v.name),
            v.value_reference,
            v.causality.name(),
            v.variability.name(),
            html_escape(ty),
            start
        ));
    }
    let inputs = MODEL_INFO
        .variables
        .iter()
        .filter(|v| v.causality == Causality::Input)
        .map(|v| v.name)
        .collect::<Vec<_>>()
        .join(", ");
    format!(
        r#"<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>VehicleBody FMU</title>
<style>body{{font-family:sans-serif;max-width:60em;margin:2em auto}}td,th{{padding:0 .6em;text-align:left}}</style>
</head><body>
<h1>VehicleBody</h1>
<p>The longitudinal body dynamics of a Proton Perdana, from the paper <em>Simple model verification of
Proton Perdana longitudinal dynamic using standard drive cycles</em> (Eq. 1 to 4, Table 1), as an FMI 2.0
Co-Simulation FMU. Inputs ({inputs}) are held constant over a communication step and the motion is
integrated exactly, in closed form, at any step size:</p>
<pre>m dv/dt = F_traction - F_brake - m g sin(theta) - Cr m g cos(theta) - 1/2 rho_a C_d A_f v|v|</pre>
<p>Brake and rolling resistance oppose motion and act as static friction at standstill; braking never
reverses the car; on a slope with too little brake the car rolls back.</p>
<p><strong>Cr defaults to 0.013.</strong> The paper prints Cr = 0.31, which gives a rolling resistance of
4.6 kN, more than the car's measured 2.5 kN peak traction: the car could not move.</p>
<p>Measured limits (parameters): traction 2500 N, braking 7460 N, wheel power 92.5 kW. The output
<code>limit_exceeded</code> says when an input exceeds them; <code>clip_to_limits</code> clips the
applied forces to them.</p>
<h2>Variables</h2>
<table><tr><th>name</th><th>value reference</th><th>causality</th><th>variability</th><th>unit / type</th><th>start</th></tr>
{rows}</table>
<p>GUID <code>{guid}</code>.</p>
</body></html>
"#,
        guid = MODEL_INFO.guid
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_host_platform_needs_nothing() {
        if let Some(host) = Platform::host() {
            assert!(host.is_host());
            assert_eq!(missing_tools(host), Vec::new());
            assert!(check_buildable(&[host]).is_ok());
        }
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
