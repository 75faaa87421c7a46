//! Packaging an FMU: its cdylib built with cargo for each platform, its `modelDescription.xml`,
//! its `resources/` and a documentation page, zipped as the FMI 2.0 standard lays out an `.fmu`
//! (section 2.3), and the FMI 3.0 archive of the same binaries ([`FmuSource::write_fmu3`]), its
//! model description generated from the FMI 2.0 one. It knows no model: a [`FmuSource`] names the cargo package and where its files
//! are, all found at run time (no path is fixed at build time).
//!
//! - [`FmuSource`]: one FMU of a workspace; [`FmuSource::build_library`], [`FmuSource::write_fmu`],
//!   [`FmuSource::package`].
//! - [`registry`]: the FMUs of this workspace, one row each, and [`registry::package_all`].
//! - [`ensure_fresh`]: repackage an FMU when it is missing or older than its library or XML,
//!   rebuilding every platform it carried.
//! - [`Platform`]s, and what building each one needs ([`missing_tools`], [`buildable_platforms`]).
//! - macOS ([`DARWIN_X86_64`], [`DARWIN_AARCH64`]) is linked here without Apple's SDK: rustc's
//!   `rust-lld` against the `libSystem.tbd` stub that zig ships, exporting only the FMI functions
//!   the model description implies ([`exported_functions`]); FMI 2's `darwin64` is one universal
//!   file of both, joined with `llvm-lipo`.
//!
//! The archive is reproducible: entries in a fixed order, a fixed timestamp, deflate.

pub mod registry;

use fmi2_schema::{Causality, ModelDescription, Value};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::SystemTime;

/// A platform folder of an FMU and how libraries are named there and by cargo. One row of
/// [`PLATFORMS`] per platform: a new platform is a new row (and its tools in [`missing_tools`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Platform {
    /// The name `package --platform` takes, and messages use: one name may cover several rows
    /// (`darwin`: x86-64 and arm64, one universal file in FMI 2).
    pub name: &'static str,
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
    name: "linux64",
    folder: "linux64",
    fmi3_folder: "x86_64-linux",
    target: "x86_64-unknown-linux-gnu",
    cargo_prefix: "lib",
    extension: "so",
};

pub const WIN64: Platform = Platform {
    name: "win64",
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
    name: "aarch64-linux",
    folder: "aarch64-linux",
    fmi3_folder: "aarch64-linux",
    target: "aarch64-unknown-linux-gnu",
    cargo_prefix: "lib",
    extension: "so",
};

/// macOS on x86-64 (Intel Macs), cross-linked here with rustc's `rust-lld` and no Apple SDK
/// ([`FmuSource::build_library`] says how). FMI 3 carries it in `binaries/x86_64-darwin`; FMI 2's
/// `binaries/darwin64` is one universal file of this and [`DARWIN_AARCH64`].
pub const DARWIN_X86_64: Platform = Platform {
    name: "darwin",
    folder: "darwin64",
    fmi3_folder: "x86_64-darwin",
    target: "x86_64-apple-darwin",
    cargo_prefix: "lib",
    extension: "dylib",
};

/// macOS on arm64 (Apple silicon), as [`DARWIN_X86_64`]; FMI 3's `binaries/aarch64-darwin`.
pub const DARWIN_AARCH64: Platform = Platform {
    name: "darwin",
    folder: "darwin64",
    fmi3_folder: "aarch64-darwin",
    target: "aarch64-apple-darwin",
    cargo_prefix: "lib",
    extension: "dylib",
};

/// Every platform this crate knows how to build, in packaging order.
pub const PLATFORMS: [Platform; 5] = [LINUX64, WIN64, AARCH64_LINUX, DARWIN_X86_64, DARWIN_AARCH64];

/// The rows of [`PLATFORMS`] that `name` (a [`Platform::name`]) covers.
pub fn platforms_named(name: &str) -> Vec<Platform> {
    PLATFORMS.into_iter().filter(|p| p.name == name).collect()
}

/// The oldest macOS the x86-64 binary runs on: its `MACOSX_DEPLOYMENT_TARGET`, rustc's own
/// minimum for `x86_64-apple-darwin`.
pub const MACOS_MIN_X86_64: &str = "10.12";

/// The oldest macOS the arm64 binary runs on: its `MACOSX_DEPLOYMENT_TARGET`, the first macOS
/// on Apple silicon (rustc's minimum for `aarch64-apple-darwin`).
pub const MACOS_MIN_AARCH64: &str = "11.0";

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

    /// The oldest macOS version the binary runs on, for a macOS platform.
    pub fn macos_min(self) -> Option<&'static str> {
        if self == DARWIN_X86_64 {
            Some(MACOS_MIN_X86_64)
        } else if self == DARWIN_AARCH64 {
            Some(MACOS_MIN_AARCH64)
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
        let folder = self.folder_in(version);
        format!("binaries/{folder}/{model_identifier}.{}", self.extension)
    }

    /// Its folder under `binaries/` in an archive of FMI version `version`.
    pub fn folder_in(self, version: FmiVersion) -> &'static str {
        match version {
            FmiVersion::Fmi2 => self.folder,
            FmiVersion::Fmi3 => self.fmi3_folder,
        }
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
    if platform.macos_min().is_some() {
        missing.extend(darwin_missing());
    }
    missing
}

/// What linking a macOS library needs beyond its Rust target: a Unix shell (the linker wrapper
/// is a script), rustc's `rust-lld`, zig's `libSystem.tbd` and, for FMI 2's universal file,
/// `llvm-lipo`.
fn darwin_missing() -> Vec<Missing> {
    let mut missing = Vec::new();
    if !cfg!(unix) {
        missing.push(Missing {
            what: "a Linux or macOS machine to link on (the linker wrapper is a shell script)"
                .into(),
            fix: "package darwin on Linux".into(),
        });
    }
    if rust_lld().is_none() {
        missing.push(Missing {
            what: "rustc's rust-lld".into(),
            fix: "rustup update (rust-lld ships with rustc)".into(),
        });
    }
    if libsystem_tbd().is_none() {
        missing.push(Missing {
            what: "macOS's libSystem.tbd as zig ships it".into(),
            fix: "pip install ziglang".into(),
        });
    }
    if llvm_lipo().is_none() {
        missing.push(Missing {
            what: "llvm-lipo".into(),
            fix: "apt-get install llvm".into(),
        });
    }
    missing
}

/// rustc's own `rust-lld` (`<sysroot>/lib/rustlib/<host>/bin`), which links macOS libraries
/// here: unlike zig's linker, it honours rustc's exported-symbols list, `-install_name` and the
/// deployment target. rustc puts its directory on the linker's `PATH`.
fn rust_lld() -> Option<PathBuf> {
    static FOUND: std::sync::OnceLock<Option<PathBuf>> = std::sync::OnceLock::new();
    FOUND
        .get_or_init(|| {
            let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
            let out = Command::new(rustc)
                .args(["--print", "sysroot", "--print", "host-tuple"])
                .output()
                .ok()?;
            let text = String::from_utf8_lossy(&out.stdout).into_owned();
            let mut lines = text.lines();
            let (sysroot, host) = (lines.next()?.trim(), lines.next()?.trim());
            let lld = Path::new(sysroot)
                .join("lib/rustlib")
                .join(host)
                .join("bin/rust-lld");
            (out.status.success() && lld.is_file()).then_some(lld)
        })
        .clone()
}

/// The text stub of macOS's C library (`/usr/lib/libSystem.B.dylib`) that a macOS library
/// links against: `DARWIN_LIBSYSTEM_TBD` when set, else `lib/libc/darwin/libSystem.tbd` of zig
/// (`zig env`, or pip's `python3 -m ziglang env`), which ships the one from Apple's SDK.
pub fn libsystem_tbd() -> Option<PathBuf> {
    static FOUND: std::sync::OnceLock<Option<PathBuf>> = std::sync::OnceLock::new();
    FOUND
        .get_or_init(|| {
            if let Some(p) = std::env::var_os("DARWIN_LIBSYSTEM_TBD") {
                let p = PathBuf::from(p);
                return p.is_file().then_some(p);
            }
            let python = std::env::var("PYTHON").unwrap_or_else(|_| "python3".into());
            let zigs: [(&str, &[&str]); 2] =
                [("zig", &["env"]), (&python, &["-m", "ziglang", "env"])];
            zigs.iter().find_map(|(program, args)| {
                let out = Command::new(program).args(*args).output().ok()?;
                let lib_dir = zig_lib_dir(&String::from_utf8_lossy(&out.stdout))?;
                let tbd = lib_dir.join("libc/darwin/libSystem.tbd");
                (out.status.success() && tbd.is_file()).then_some(tbd)
            })
        })
        .clone()
}

/// `lib_dir` of `zig env`'s output: JSON (`"lib_dir": "..."`) before zig 0.15, ZON
/// (`.lib_dir = "..."`) since.
fn zig_lib_dir(env: &str) -> Option<PathBuf> {
    let after = &env[env.find("lib_dir")? + "lib_dir".len()..];
    let after = after.trim_start_matches('"').trim_start();
    let after = after
        .strip_prefix([':', '='])?
        .trim_start()
        .strip_prefix('"')?;
    Some(PathBuf::from(&after[..after.find('"')?]))
}

/// `llvm-lipo`, which joins the two macOS slices into FMI 2's universal file: `LLVM_LIPO` when
/// set, else on `PATH`, else Debian's `/usr/lib/llvm-<N>/bin` (its `llvm` package puts only
/// some tools on `PATH`), the newest first.
pub fn llvm_lipo() -> Option<PathBuf> {
    if let Ok(p) = std::env::var("LLVM_LIPO") {
        return find_program(&p);
    }
    find_program("llvm-lipo").or_else(|| {
        let mut dirs: Vec<PathBuf> = std::fs::read_dir("/usr/lib")
            .ok()?
            .flatten()
            .filter(|e| e.file_name().to_string_lossy().starts_with("llvm-"))
            .map(|e| e.path().join("bin/llvm-lipo"))
            .filter(|p| p.is_file())
            .collect();
        // llvm-9 < llvm-14 < llvm-19: by the number, not the text.
        dirs.sort_by_key(|p| {
            let dir = p.ancestors().nth(2).and_then(Path::file_name);
            let n = dir.and_then(|d| {
                d.to_string_lossy()
                    .strip_prefix("llvm-")?
                    .parse::<u32>()
                    .ok()
            });
            n.unwrap_or(0)
        });
        dirs.pop()
    })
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
    let missing = by_name(
        platforms
            .iter()
            .map(|&p| (p, missing_tools(p)))
            .filter(|(_, m)| !m.is_empty()),
    );
    if missing.is_empty() {
        return Ok(());
    }
    let mut why = missing
        .iter()
        .map(|(name, m)| {
            format!(
                "{name} cannot be built here: missing {}",
                describe_missing(m)
            )
        })
        .collect::<Vec<_>>()
        .join("; ");
    let (others, _) = buildable_platforms();
    let mut names: Vec<&str> = others.iter().map(|p| p.name).collect();
    names.dedup();
    if let [only] = names.as_slice() {
        why.push_str(&format!("; to package without it: --platform {only}"));
    }
    Err(PackageError::Toolchain(why))
}

/// The missing tools of platform rows, one entry per [`Platform::name`] (the two macOS rows
/// share theirs), each tool once, in the order of `rows`.
fn by_name(
    rows: impl IntoIterator<Item = (Platform, Vec<Missing>)>,
) -> Vec<(&'static str, Vec<Missing>)> {
    let mut out: Vec<(&'static str, Vec<Missing>)> = Vec::new();
    for (p, missing) in rows {
        let i = match out.iter().position(|(n, _)| *n == p.name) {
            Some(i) => i,
            None => {
                out.push((p.name, Vec::new()));
                out.len() - 1
            }
        };
        for m in missing {
            if !out[i].1.contains(&m) {
                out[i].1.push(m);
            }
        }
    }
    out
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

/// The platforms that can be built here, and for each platform name that cannot, why not (one
/// entry for both macOS rows). For a default that packages every platform it can and says which
/// it left out. A name is left out whole: `darwin` needs both of its rows.
pub fn buildable_platforms() -> (Vec<Platform>, Vec<(&'static str, Vec<Missing>)>) {
    let rows: Vec<(Platform, Vec<Missing>)> = PLATFORMS
        .into_iter()
        .map(|p| (p, missing_tools(p)))
        .collect();
    let no = by_name(rows.iter().filter(|(_, m)| !m.is_empty()).cloned());
    let yes = rows
        .into_iter()
        .filter(|(p, _)| !no.iter().any(|(n, _)| *n == p.name))
        .map(|(p, _)| p)
        .collect();
    (yes, no)
}

/// The number of FMI 2.0 functions common to Co-Simulation and Model Exchange: the first ones
/// of `fmi2_sys::FUNCTION_NAMES` (`fmi2GetTypesPlatform` to `fmi2GetDirectionalDerivative`);
/// the rest are Co-Simulation's.
const FMI2_COMMON: usize = 25;

/// The C functions a library for the model description `md` exports: the FMI 2.0 ones of the
/// interfaces it declares (the common ones, Co-Simulation's with `<CoSimulation>`, Model
/// Exchange's with `<ModelExchange>`) and the 75 of FMI 3.0, for the FMI 3 archive made from the
/// same XML ([`FmuSource::write_fmu3`]). A macOS library exports those of them it defines and
/// nothing else (a library without FMI 3 functions is in no FMI 3 archive); `scripts/darwin-test`
/// checks the result against the archives' own XML.
pub fn exported_functions(md: &ModelDescription) -> Vec<&'static str> {
    let names = &fmi2_sys::FUNCTION_NAMES;
    let mut out = Vec::new();
    if md.co_simulation.is_some() || md.model_exchange.is_some() {
        out.extend_from_slice(&names[..FMI2_COMMON]);
    }
    if md.co_simulation.is_some() {
        out.extend_from_slice(&names[FMI2_COMMON..]);
    }
    if md.model_exchange.is_some() {
        out.extend_from_slice(&fmi2_sys::ME_FUNCTION_NAMES);
    }
    out.extend_from_slice(&fmi3_export::types::FUNCTION_NAMES);
    out
}

/// The linker rustc runs for a macOS library ([`FmuSource::build_library`]): `rust-lld` (which
/// rustc puts on the linker's `PATH`) with rustc's arguments, except that of rustc's
/// exported-symbols list (every `#[no_mangle]` function of the library) it exports only the
/// names also in the list given as `--fmu-exports=FILE`. ld64 and lld refuse both an
/// exported and an unexported list, and a listed name the library does not define, so the
/// narrowing is an intersection, done here.
pub const DARWIN_LD: &str = r#"#!/bin/sh
# Written by crates/fmu-package: rustc's linker for a macOS FMU library (see DARWIN_LD there).
set -eu
ours=
theirs=
prev=
for a do
  shift
  if [ "$prev" = -exported_symbols_list ]; then
    theirs=$a
    prev=
    continue
  fi
  case $a in
    -exported_symbols_list) prev=$a; continue ;;
    --fmu-exports=*) ours=${a#--fmu-exports=}; continue ;;
  esac
  set -- "$@" "$a"
done
if [ -z "$ours" ] || [ -z "$theirs" ]; then
  echo "fmu-ld: expected rustc's -exported_symbols_list and --fmu-exports=FILE" >&2
  exit 2
fi
if ! grep -Fx -f "$ours" "$theirs" >"$theirs.fmu"; then
  echo "fmu-ld: the library defines none of the functions in $ours" >&2
  exit 2
fi
exec rust-lld "$@" -exported_symbols_list "$theirs.fmu"
"#;

/// The files [`FmuSource::build_library`] links a macOS library with.
struct DarwinLink {
    /// The stand-in SDK: `SDKROOT` (rustc passes it to the linker as `-syslibroot`).
    sdk: PathBuf,
    /// [`DARWIN_LD`], executable.
    wrapper: PathBuf,
    /// [`exported_functions`], one Mach-O symbol a line.
    exports: PathBuf,
}

/// Apple's `libSystem.tbd` as zig ships it, made readable by LLVM's text-stub reader, which
/// rejects the whole file ("malformed file") for the architecture variants it does not know
/// (`arm64e.x1-macos`): every `targets: [ ... ]` list keeps the targets whose architecture has
/// no dot. (LLVM takes the `arm64e` entries for `arm64`, as Apple's linker does.)
pub fn tbd_for_lld(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(at) = rest.find("targets:") {
        let (head, tail) = rest.split_at(at);
        out.push_str(head);
        let list = tail.find('[').and_then(|open| {
            let close = open + tail[open..].find(']')?;
            tail["targets:".len()..open]
                .trim()
                .is_empty()
                .then_some((open, close))
        });
        let Some((open, close)) = list else {
            out.push_str("targets:");
            rest = &tail["targets:".len()..];
            continue;
        };
        let kept: Vec<&str> = tail[open + 1..close]
            .split(',')
            .map(str::trim)
            .filter(|t| !t.is_empty() && !t.split('-').next().unwrap_or(t).contains('.'))
            .collect();
        out.push_str(&tail[..open]);
        out.push_str(&format!("[ {} ]", kept.join(", ")));
        rest = &tail[close + 1..];
    }
    out.push_str(rest);
    out
}

/// FNV-1a 64: names files after their content.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(*b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// Writes `bytes` at `path` unless it holds them already; `executable`: mode 0755 on Unix.
fn write_if_changed(path: &Path, bytes: &[u8], executable: bool) -> Result<(), PackageError> {
    let io = |source| PackageError::Io {
        path: path.to_path_buf(),
        source,
    };
    if std::fs::read(path).ok().as_deref() != Some(bytes) {
        std::fs::write(path, bytes).map_err(io)?;
    }
    #[cfg(unix)]
    if executable {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o755)).map_err(io)?;
    }
    #[cfg(not(unix))]
    let _ = executable;
    Ok(())
}

/// Joins macOS slices into one universal file at `out` with `llvm-lipo -create`.
pub fn lipo_create(slices: &[&Path], out: &Path) -> Result<(), PackageError> {
    let lipo = llvm_lipo().ok_or_else(|| {
        PackageError::Toolchain("no llvm-lipo (install: apt-get install llvm)".into())
    })?;
    if let Some(dir) = out.parent() {
        std::fs::create_dir_all(dir).map_err(|source| PackageError::Io {
            path: dir.to_path_buf(),
            source,
        })?;
    }
    let output = Command::new(&lipo)
        .arg("-create")
        .args(slices)
        .arg("-output")
        .arg(out)
        .output()
        .map_err(|e| PackageError::Lipo(format!("cannot run {}: {e}", lipo.display())))?;
    if !output.status.success() {
        return Err(PackageError::Lipo(format!(
            "{} -create failed ({}): {}",
            lipo.display(),
            output.status,
            String::from_utf8_lossy(&output.stderr).trim()
        )));
    }
    Ok(())
}

#[derive(Debug, thiserror::Error)]
pub enum PackageError {
    #[error("joining the macOS slices: {0}")]
    Lipo(String),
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
    #[error("writing {}: {}", .0.path.display(), .0.cause)]
    Archive(#[from] ArchiveError),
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

    /// cargo's target directory: `CARGO_TARGET_DIR`, else `target/` of the workspace.
    fn target_dir(&self) -> PathBuf {
        std::env::var_os("CARGO_TARGET_DIR")
            .map(PathBuf::from)
            .unwrap_or_else(|| self.workspace.join("target"))
    }

    /// Where [`FmuSource::write_fmu`] puts FMI 2's universal macOS file, both slices in one.
    pub fn universal_library_path(&self) -> PathBuf {
        self.target_dir()
            .join("universal-apple-darwin")
            .join("release")
            .join(DARWIN_AARCH64.cargo_file_name(&self.lib_name))
    }

    /// The target directory the FMU's libraries are built in: `fmu/` inside cargo's, a tree of
    /// its own. Built in cargo's own tree, the library shares its output file
    /// (`release/deps/lib<name>.so`: a cdylib's file name carries no hash) with the tests'
    /// build of the same package under other features, and each build made the other stale:
    /// after a `package`, the next `cargo test` rebuilt the library and relinked every test
    /// program that links it (165 s of `scripts/test`, measured on 2026-12-24).
    pub fn build_dir(&self) -> PathBuf {
        self.target_dir().join("fmu")
    }

    /// Where cargo puts the release cdylib for `platform` ([`FmuSource::build_dir`]).
    pub fn library_path(&self, platform: Platform) -> PathBuf {
        let target_dir = self.build_dir();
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
    ///
    /// macOS is the cdylib alone too, linked without Apple's SDK by rustc's `rust-lld` (flavor
    /// ld64) against zig's `libSystem.tbd`, through a small wrapper ([`DARWIN_LD`]) that narrows
    /// rustc's exported-symbols list to [`exported_functions`]; with `-install_name
    /// @rpath/<modelIdentifier>.dylib` and `MACOSX_DEPLOYMENT_TARGET` from
    /// [`Platform::macos_min`]. These flags go to the cdylib's own rustc call (`cargo rustc --`),
    /// so the dependencies are built once for all three FMUs. (zig's linker, as `cargo zigbuild`
    /// uses it, ignores `-exported_symbols_list`: its dylibs export every Rust symbol.)
    pub fn build_library(&self, platform: Platform) -> Result<PathBuf, PackageError> {
        check_buildable(&[platform])?;
        let label = if platform.macos_min().is_some() {
            platform.fmi3_folder
        } else {
            platform.folder
        };
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
        let mut cmd = Command::new(cargo);
        cmd.current_dir(&self.workspace);
        cmd.env("CARGO_TARGET_DIR", self.build_dir());
        if platform == WIN64 || platform.macos_min().is_some() {
            cmd.args(["rustc", "--release", "--lib", "--crate-type", "cdylib"]);
        } else {
            cmd.args(["build", "--release", "--lib"]);
        }
        cmd.args(["-p", &self.package]);
        if !platform.is_host() {
            cmd.args(["--target", platform.target]);
        }
        if let Some(min) = platform.macos_min() {
            let link = self.darwin_link_files()?;
            let (_, md) = self.model_description()?;
            let id = model_identifier(&md, self)?;
            cmd.arg("--");
            for flag in [
                format!("linker={}", link.wrapper.display()),
                "linker-flavor=ld64.lld".into(),
                format!("link-arg=--fmu-exports={}", link.exports.display()),
                "link-arg=-install_name".into(),
                format!("link-arg=@rpath/{id}.{}", platform.extension),
            ] {
                cmd.args(["-C", &flag]);
            }
            cmd.env("SDKROOT", &link.sdk);
            cmd.env("MACOSX_DEPLOYMENT_TARGET", min);
        }
        let status = cmd.status().map_err(|source| PackageError::Cargo {
            platform: label,
            source,
        })?;
        if !status.success() {
            return Err(PackageError::Build {
                platform: label,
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

    /// Writes what linking this FMU's macOS library needs under `<target>/darwin-link/`: the
    /// stand-in SDK (`sdk/usr/lib/libSystem.tbd`, and `libc.tbd` and `libm.tbd`, which the SDK
    /// has as links to it), the linker wrapper and the list of exports. Each file is written
    /// only when its content changed; the wrapper's and the list's names carry a hash of their
    /// content, so that cargo relinks when either changes (it tracks the flags, not the files).
    fn darwin_link_files(&self) -> Result<DarwinLink, PackageError> {
        let dir = self.target_dir().join("darwin-link");
        let lib = dir.join("sdk").join("usr").join("lib");
        let io = |path: &Path| {
            let path = path.to_path_buf();
            move |source| PackageError::Io { path, source }
        };
        std::fs::create_dir_all(&lib).map_err(io(&lib))?;
        let tbd_path = libsystem_tbd().ok_or_else(|| {
            PackageError::Toolchain("no libSystem.tbd (install: pip install ziglang)".into())
        })?;
        let tbd = std::fs::read_to_string(&tbd_path).map_err(|source| PackageError::Read {
            path: tbd_path,
            source,
        })?;
        let tbd = tbd_for_lld(&tbd);
        for name in ["libSystem.tbd", "libc.tbd", "libm.tbd"] {
            write_if_changed(&lib.join(name), tbd.as_bytes(), false)?;
        }
        let wrapper = dir.join(format!("fmu-ld-{:016x}", fnv1a(DARWIN_LD.as_bytes())));
        write_if_changed(&wrapper, DARWIN_LD.as_bytes(), true)?;
        let (_, md) = self.model_description()?;
        let mut list = String::new();
        for name in exported_functions(&md) {
            // Mach-O symbols carry C names with a leading underscore.
            list.push_str(&format!("_{name}\n"));
        }
        let exports = dir.join(format!(
            "{}-{:016x}.exports",
            model_identifier(&md, self)?,
            fnv1a(list.as_bytes())
        ));
        write_if_changed(&exports, list.as_bytes(), false)?;
        Ok(DarwinLink {
            sdk: dir.join("sdk"),
            wrapper,
            exports,
        })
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
        let mut zip = ArchiveWriter::create(out, "fmu.partial")?;
        let options = zip.options;
        zip.add("modelDescription.xml", options, xml.as_bytes())?;
        // One entry per platform folder: FMI 2's darwin64 holds both macOS slices, joined into
        // one universal file.
        let mut entries: Vec<(String, Vec<&Path>)> = Vec::new();
        for (platform, lib) in binaries {
            let entry = platform.entry(version, id);
            match entries.iter_mut().find(|(e, _)| *e == entry) {
                Some((_, libs)) => libs.push(lib),
                None => entries.push((entry, vec![lib])),
            }
        }
        for (entry, libs) in entries {
            let lib = match libs.as_slice() {
                [one] => one.to_path_buf(),
                several => {
                    let universal = self.universal_library_path();
                    lipo_create(several, &universal)?;
                    universal
                }
            };
            let bytes = std::fs::read(&lib).map_err(|source| PackageError::Read {
                path: lib.clone(),
                source,
            })?;
            zip.add(entry, options.unix_permissions(0o755), &bytes)?;
        }
        for (name, path) in self.resources()? {
            let bytes =
                std::fs::read(&path).map_err(|source| PackageError::Read { path, source })?;
            zip.add(format!("resources/{name}"), options, &bytes)?;
        }
        let page = documentation_page(md, version);
        zip.add("documentation/index.html", options, page.as_bytes())?;
        Ok(zip.finish()?)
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

/// A zip archive written next to its destination and renamed onto it by
/// [`ArchiveWriter::finish`], so that a reader never sees a half-written one.
pub struct ArchiveWriter {
    zip: zip::ZipWriter<std::fs::File>,
    tmp: PathBuf,
    out: PathBuf,
    /// The entries' usual options: deflated, dated 1980-01-01, mode 0644.
    pub options: zip::write::SimpleFileOptions,
}

/// What an [`ArchiveWriter`] could not do: a file operation or the zip's.
#[derive(Debug, thiserror::Error)]
pub enum ArchiveCause {
    #[error(transparent)]
    Io(#[from] std::io::Error),
    #[error(transparent)]
    Zip(#[from] zip::result::ZipError),
}

/// An [`ArchiveWriter`]'s failure on the archive `path`.
#[derive(Debug, thiserror::Error)]
#[error("{}: {cause}", .path.display())]
pub struct ArchiveError {
    pub path: PathBuf,
    #[source]
    pub cause: ArchiveCause,
}

impl ArchiveError {
    fn at(path: &Path, cause: impl Into<ArchiveCause>) -> ArchiveError {
        ArchiveError {
            path: path.to_path_buf(),
            cause: cause.into(),
        }
    }
}

impl ArchiveWriter {
    /// Starts the archive `out` as `out` with the extension `partial` (its folder created).
    pub fn create(out: &Path, partial: &str) -> Result<ArchiveWriter, ArchiveError> {
        let failed = |e: std::io::Error| ArchiveError::at(out, e);
        if let Some(dir) = out.parent() {
            std::fs::create_dir_all(dir).map_err(failed)?;
        }
        let tmp = out.with_extension(partial);
        let file = std::fs::File::create(&tmp).map_err(failed)?;
        Ok(ArchiveWriter {
            zip: zip::ZipWriter::new(file),
            tmp,
            out: out.to_path_buf(),
            options: zip::write::SimpleFileOptions::default()
                .compression_method(zip::CompressionMethod::Deflated)
                .last_modified_time(zip::DateTime::default())
                .unix_permissions(0o644),
        })
    }

    /// Adds the entry `name` holding `bytes`.
    pub fn add(
        &mut self,
        name: impl ToString,
        options: zip::write::SimpleFileOptions,
        bytes: &[u8],
    ) -> Result<(), ArchiveError> {
        let add = || -> Result<(), ArchiveCause> {
            self.zip.start_file(name, options)?;
            Ok(self.zip.write_all(bytes)?)
        };
        add().map_err(|e| ArchiveError::at(&self.out, e))
    }

    /// Ends the archive and renames it onto its destination.
    pub fn finish(self) -> Result<(), ArchiveError> {
        let ArchiveWriter { zip, tmp, out, .. } = self;
        let finish = || -> Result<(), ArchiveCause> {
            zip.finish()?;
            Ok(std::fs::rename(&tmp, &out)?)
        };
        finish().map_err(|e| ArchiveError::at(&out, e))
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
        assert_entries(&[
            (
                LINUX64,
                FmiVersion::Fmi3,
                "binaries/x86_64-linux/VehicleBody.so",
            ),
            (
                WIN64,
                FmiVersion::Fmi3,
                "binaries/x86_64-windows/VehicleBody.dll",
            ),
        ]);
    }

    /// Each platform's library entry in an FMU of each FMI version.
    fn assert_entries(rows: &[(Platform, FmiVersion, &str)]) {
        for (p, fmi, entry) in rows {
            assert_eq!(p.entry(*fmi, "VehicleBody"), *entry, "{}", p.name);
        }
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
    fn macos_libraries_are_one_universal_file_in_fmi2_and_two_in_fmi3() {
        assert_eq!(
            platforms_named("darwin"),
            vec![DARWIN_X86_64, DARWIN_AARCH64]
        );
        assert_eq!(
            DARWIN_AARCH64.cargo_file_name("vehicle_body"),
            "libvehicle_body.dylib"
        );
        assert_entries(&[
            (
                DARWIN_X86_64,
                FmiVersion::Fmi2,
                "binaries/darwin64/VehicleBody.dylib",
            ),
            (
                DARWIN_AARCH64,
                FmiVersion::Fmi2,
                "binaries/darwin64/VehicleBody.dylib",
            ),
            (
                DARWIN_X86_64,
                FmiVersion::Fmi3,
                "binaries/x86_64-darwin/VehicleBody.dylib",
            ),
            (
                DARWIN_AARCH64,
                FmiVersion::Fmi3,
                "binaries/aarch64-darwin/VehicleBody.dylib",
            ),
        ]);
        assert_eq!(DARWIN_X86_64.macos_min(), Some("10.12"));
        assert_eq!(DARWIN_AARCH64.macos_min(), Some("11.0"));
        assert_eq!(LINUX64.macos_min(), None);
        // Every other name is one row.
        for p in PLATFORMS.iter().filter(|p| p.name != "darwin") {
            assert_eq!(platforms_named(p.name), vec![*p]);
        }
    }

    #[test]
    fn the_exports_follow_the_interfaces_of_the_model_description() {
        // The split of FUNCTION_NAMES this relies on.
        let names = &fmi2_sys::FUNCTION_NAMES;
        assert_eq!(names[FMI2_COMMON - 1], "fmi2GetDirectionalDerivative");
        assert_eq!(names[FMI2_COMMON], "fmi2SetRealInputDerivatives");
        let root = workspace_root().unwrap();
        let md = |fmu: registry::Registered| fmu.source(&root).model_description().unwrap().1;
        let count =
            |list: &[&str], prefix: &str| list.iter().filter(|n| n.starts_with(prefix)).count();
        // VehicleBody declares Co-Simulation and Model Exchange.
        let body = exported_functions(&md(registry::VEHICLE_BODY));
        assert_eq!((count(&body, "fmi2"), count(&body, "fmi3")), (44, 75));
        // The Driver only Co-Simulation: no Model Exchange function, though its glue has them.
        let driver = exported_functions(&md(registry::DRIVER));
        assert_eq!((count(&driver, "fmi2"), count(&driver, "fmi3")), (34, 75));
        assert!(driver.contains(&"fmi2DoStep") && !driver.contains(&"fmi2SetTime"));
        let mut unique = body.clone();
        unique.sort();
        unique.dedup();
        assert_eq!(unique.len(), body.len());
    }

    #[test]
    fn the_text_stub_keeps_only_targets_llvm_knows() {
        let zig = "--- !tapi-tbd\ntargets:         [ x86_64-macos, arm64e-macos, arm64e.x1-macos,\n                   arm64e.x1-maccatalyst ]\ninstall-name:    '/usr/lib/libSystem.B.dylib'\nexports:\n  - targets:         [ arm64e.x1-macos, x86_64-macos ]\n    symbols:         [ _targets, _malloc ]\n";
        let fixed = tbd_for_lld(zig);
        assert_eq!(
            fixed,
            "--- !tapi-tbd\ntargets:         [ x86_64-macos, arm64e-macos ]\ninstall-name:    '/usr/lib/libSystem.B.dylib'\nexports:\n  - targets:         [ x86_64-macos ]\n    symbols:         [ _targets, _malloc ]\n"
        );
        // Nothing to drop: unchanged.
        assert_eq!(tbd_for_lld(&fixed), fixed);
    }

    #[test]
    fn zig_env_names_its_lib_dir_in_json_or_zon() {
        let json = "{\n \"zig_exe\": \"/z/zig\",\n \"lib_dir\": \"/z/lib\",\n \"std_dir\": \"/z/lib/std\"\n}";
        assert_eq!(zig_lib_dir(json), Some(PathBuf::from("/z/lib")));
        let zon = ".{\n    .zig_exe = \"/z/zig\",\n    .lib_dir = \"/z/lib\",\n}";
        assert_eq!(zig_lib_dir(zon), Some(PathBuf::from("/z/lib")));
        assert_eq!(zig_lib_dir("no such key"), None);
    }

    #[test]
    fn the_two_macos_rows_are_reported_as_one_platform() {
        let m = |w: &str| Missing {
            what: w.into(),
            fix: format!("get {w}"),
        };
        let grouped = by_name([
            (LINUX64, vec![m("a")]),
            (DARWIN_X86_64, vec![m("x86 target"), m("lipo")]),
            (DARWIN_AARCH64, vec![m("arm target"), m("lipo")]),
        ]);
        assert_eq!(
            grouped,
            vec![
                ("linux64", vec![m("a")]),
                ("darwin", vec![m("x86 target"), m("lipo"), m("arm target")]),
            ]
        );
    }

    /// The linker wrapper, with a stand-in `rust-lld` that records what it was given.
    #[cfg(unix)]
    #[test]
    fn the_linker_wrapper_exports_the_listed_functions_the_library_defines() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let fake = d.join("rust-lld");
        std::fs::write(
            &fake,
            "#!/bin/sh\nprintf '%s\\n' \"$@\" > \"$(dirname \"$0\")/args\"\n",
        )
        .unwrap();
        std::fs::set_permissions(&fake, std::fs::Permissions::from_mode(0o755)).unwrap();
        let wrapper = d.join("fmu-ld");
        std::fs::write(&wrapper, DARWIN_LD).unwrap();
        // rustc's list: what the library defines; ours: what the XML implies.
        std::fs::write(
            d.join("theirs"),
            "_fmi2DoStep\n_fmi2SetTime\n_fmi2GetReal\n",
        )
        .unwrap();
        std::fs::write(d.join("ours"), "_fmi2GetReal\n_fmi2DoStep\n_fmi3DoStep\n").unwrap();
        let path = format!(
            "{}:{}",
            d.display(),
            std::env::var("PATH").unwrap_or_default()
        );
        let run = |ours: &Path| {
            Command::new("sh")
                .arg(&wrapper)
                .args(["-flavor", "darwin", "a b.o", "-exported_symbols_list"])
                .arg(d.join("theirs"))
                .arg(format!("--fmu-exports={}", ours.display()))
                .args(["-o", "out.dylib"])
                .env("PATH", &path)
                .output()
                .unwrap()
        };
        let out = run(&d.join("ours"));
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let theirs_fmu = format!("{}.fmu", d.join("theirs").display());
        let args = std::fs::read_to_string(d.join("args")).unwrap();
        assert_eq!(
            args,
            format!(
                "-flavor\ndarwin\na b.o\n-o\nout.dylib\n-exported_symbols_list\n{theirs_fmu}\n"
            )
        );
        // The intersection, in rustc's order.
        assert_eq!(
            std::fs::read_to_string(&theirs_fmu).unwrap(),
            "_fmi2DoStep\n_fmi2GetReal\n"
        );
        // Nothing in common: refused, the linker not run.
        std::fs::remove_file(d.join("args")).unwrap();
        std::fs::write(d.join("none"), "_fmi3DoStep\n").unwrap();
        let out = run(&d.join("none"));
        assert_eq!(out.status.code(), Some(2));
        assert!(!d.join("args").exists());
    }

    #[test]
    fn a_missing_program_is_not_found() {
        assert!(find_program("no-such-program-vehicle-body").is_none());
        assert!(find_program("/no/such/dir/x86_64-w64-mingw32-gcc").is_none());
    }
}
