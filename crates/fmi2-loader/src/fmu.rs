//! Opening an FMU: unzip, parse `modelDescription.xml`, load the platform's shared library and
//! resolve its functions.

use std::ffi::{CStr, c_char};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize};

use super::error::{Error, LoadError};
use super::functions::{Declared, Fmi2Functions, Fmi2MeFunctions};
use super::instance::Instance;
use super::library::Library;
use fmi2_schema::{ModelDescription, ModelDescriptionError};
use fmi2_sys::fmi2Type;

/// The platforms the loader runs on (where the standard has folders for them and the logger's
/// ABI argument, see [`logger`](super::logger), has been made): the target's OS and
/// architecture (as `std::env::consts` names them), its FMI 2.0 platform folder and its FMI 3.0
/// platform tuple, the folders under `binaries/`.
const PLATFORMS: [(&str, &str, &str, &str); 5] = [
    ("linux", "x86_64", "linux64", "x86_64-linux"),
    ("windows", "x86_64", "win64", "x86_64-windows"),
    // FMI 2.0 names no folder for 64-bit ARM Linux; the FMI 3 platform tuple, as our packager
    // writes it.
    ("linux", "aarch64", "aarch64-linux", "aarch64-linux"),
    // FMI 2.0's darwin64 serves both architectures.
    ("macos", "x86_64", "darwin64", "x86_64-darwin"),
    ("macos", "aarch64", "darwin64", "aarch64-darwin"),
];

/// The row of [`PLATFORMS`] for the platform this crate is built for.
fn this_platform() -> Option<&'static (&'static str, &'static str, &'static str, &'static str)> {
    PLATFORMS
        .iter()
        .find(|(os, arch, ..)| *os == std::env::consts::OS && *arch == std::env::consts::ARCH)
}

/// The FMI 2.0 platform folder under `binaries/` for the platform this crate is built for, or
/// `None` where the standard has none or the logger's ABI argument (see
/// [`logger`](super::logger)) has not been made.
pub fn platform_folder() -> Option<&'static str> {
    this_platform().map(|&(_, _, folder, _)| folder)
}

/// The FMI 3.0 platform tuple (the folder under `binaries/`) for the platform this crate is
/// built for, or `None` where the loader's ABI argument has not been made (as for
/// [`platform_folder`]).
pub fn fmi3_platform_tuple() -> Option<&'static str> {
    this_platform().map(|&(_, _, _, tuple)| tuple)
}

/// The file name of the shared library of `model_identifier` on this platform.
pub fn library_file_name(model_identifier: &str) -> String {
    let ext = if cfg!(windows) {
        "dll"
    } else if cfg!(target_os = "macos") {
        "dylib"
    } else {
        "so"
    };
    format!("{model_identifier}.{ext}")
}

/// An opened FMU: its model description and loaded binary.
///
/// Loading an FMU runs native code (the library's initialisers, then its FMI functions). This
/// API is safe in the sense that it upholds the FMI 2.0 contract on the importer's side; it
/// cannot protect against an FMU that itself breaks the standard or has memory errors.
pub struct Fmu {
    pub(crate) lib: Arc<Library>,
    pub(crate) md: Arc<ModelDescription>,
    root: PathBuf,
    binary: PathBuf,
}

impl std::fmt::Debug for Fmu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        debug_fmu(f, "Fmu", &self.md, &self.root)
            .field("binary", &self.binary)
            .finish()
    }
}

impl Fmu {
    /// Opens a `.fmu` archive: extracts it into a temporary directory (removed when the `Fmu`
    /// and all its instances are dropped), parses `modelDescription.xml` and loads
    /// `binaries/<platform>/<modelIdentifier>.<so|dll|dylib>` of the Co-Simulation interface, or
    /// of Model Exchange when the FMU has no Co-Simulation (then only
    /// [`Fmu::instantiate_model_exchange`] works; Co-Simulation's `fmi2DoStep` is not required).
    pub fn open(path: impl AsRef<Path>) -> Result<Fmu, LoadError> {
        open_archive(path.as_ref(), ModelDescription::from_xml, Fmu::load_parsed)
    }

    /// Opens an already extracted FMU directory (not removed on drop).
    pub fn from_directory(dir: impl AsRef<Path>) -> Result<Fmu, LoadError> {
        let dir = dir.as_ref();
        let root = std::path::absolute(dir).map_err(|source| LoadError::Io {
            path: dir.to_owned(),
            source,
        })?;
        let extracted = Extracted { root, guard: None };
        load_extracted(dir, extracted, ModelDescription::from_xml, Fmu::load_parsed)
    }

    /// Loads the binary of the FMU extracted at `root`, whose FMI 2.0 model description is
    /// `md`.
    pub(crate) fn load_parsed(dir: Extracted, md: ModelDescription) -> Result<Fmu, LoadError> {
        let Extracted { root, guard } = dir;
        let identifier = binary_identifier(&md)?;
        let folder = platform_folder().ok_or(LoadError::UnsupportedPlatform {
            os: std::env::consts::OS,
            arch: std::env::consts::ARCH,
        })?;
        // SAFETY: loading runs the library's initialisers: trusting the FMU's native code is
        // inherent in importing an FMU (see the type's documentation).
        let (binary, lib) = unsafe { load_binary(&root, folder, identifier) }?;
        // SAFETY: an FMI 2.0 binary exports these names with the standard's signatures.
        let declared = Declared {
            cs: md.co_simulation.as_ref(),
            me: md
                .model_exchange
                .as_ref()
                .filter(|me| me.model_identifier == identifier),
        };
        let (functions, absent) = unsafe { Fmi2Functions::resolve(&lib, &binary, &declared) }?;
        let me = match &md.model_exchange {
            // SAFETY: as above, for the Model Exchange functions.
            Some(me) if me.model_identifier == identifier => {
                Some(unsafe { Fmi2MeFunctions::resolve(&lib, &binary) }?)
            }
            _ => None,
        };
        Ok(Fmu {
            lib: Arc::new(Library {
                functions,
                me,
                absent,
                fatal: AtomicBool::new(false),
                live_instances: AtomicUsize::new(0),
                lib: Some(lib),
                _dir: guard,
            }),
            md: Arc::new(md),
            root,
            binary,
        })
    }

    pub fn model_description(&self) -> &ModelDescription {
        &self.md
    }

    /// The directory the FMU was extracted to.
    pub fn directory(&self) -> &Path {
        &self.root
    }

    /// The loaded shared library's path.
    pub fn binary_path(&self) -> &Path {
        &self.binary
    }

    /// The `file:` URI of the `resources` directory, as passed to `fmi2Instantiate`.
    pub fn resource_uri(&self) -> String {
        file_uri(&self.root.join("resources"))
    }

    /// Whether the FMU's library exports `function` (e.g. `"fmi2GetFMUstate"`). The functions
    /// every FMU needs and those its capability flags promise always are (else it would not have
    /// loaded); another one that is absent gives [`Error::NotProvided`] when called.
    pub fn provides(&self, function: &str) -> bool {
        self.lib.provides(function)
    }

    /// The resolved FMI functions, for conformance tests that call any function in any state
    /// with raw arguments. The reference borrows the `Fmu`, which keeps the library loaded;
    /// a copied-out pointer must not be called after the `Fmu` and its instances are dropped.
    pub fn functions(&self) -> &Fmi2Functions {
        &self.lib.functions
    }

    /// `fmi2GetVersion()`; `""` if it returns NULL.
    pub fn get_version(&self) -> String {
        // SAFETY: takes no arguments and returns NULL or a static NUL-terminated string.
        unsafe { static_c_string((self.lib.functions.fmi2GetVersion)()) }
    }

    /// `fmi2GetTypesPlatform()`; `""` if it returns NULL.
    pub fn get_types_platform(&self) -> String {
        // SAFETY: as for `get_version`.
        unsafe { static_c_string((self.lib.functions.fmi2GetTypesPlatform)()) }
    }

    /// A Co-Simulation instance, not visible (batch mode).
    pub fn instantiate(&self, instance_name: &str, logging_on: bool) -> Result<Instance, Error> {
        self.instantiate_with(instance_name, false, logging_on)
    }

    /// A Co-Simulation instance with the `visible` flag.
    pub fn instantiate_with(
        &self,
        instance_name: &str,
        visible: bool,
        logging_on: bool,
    ) -> Result<Instance, Error> {
        if self.md.co_simulation.is_none() {
            return Err(LoadError::NotCoSimulation.into());
        }
        self.new_instance(
            instance_name,
            fmi2Type::fmi2CoSimulation,
            visible,
            logging_on,
        )
    }

    /// Whether the FMU can be instantiated for Model Exchange: its model description has
    /// `<ModelExchange>` with the Co-Simulation interface's model identifier (the binary this
    /// loader loaded), and the library exports the 10 Model Exchange functions.
    pub fn provides_model_exchange(&self) -> bool {
        self.lib.me.is_some()
    }

    /// A Model Exchange instance (`fmi2ModelExchange`), not visible. Its numbers of continuous
    /// states and event indicators are those of the model description (the `<Derivatives>` of
    /// `<ModelStructure>` and `numberOfEventIndicators`).
    pub fn instantiate_model_exchange(
        &self,
        instance_name: &str,
        logging_on: bool,
    ) -> Result<Instance, Error> {
        if self.lib.me.is_none() {
            return Err(Error::NoModelExchange(match &self.md.model_exchange {
                None => "the FMU does not implement Model Exchange (no <ModelExchange> element)",
                Some(_) => {
                    "the FMU's Model Exchange interface has another model identifier than its \
                     Co-Simulation interface (a second binary), which this loader does not load"
                }
            }));
        }
        self.new_instance(
            instance_name,
            fmi2Type::fmi2ModelExchange,
            false,
            logging_on,
        )
    }

    /// An instance of the interface `fmu_type` (which the caller checked the FMU has), with the
    /// resources of this FMU.
    fn new_instance(
        &self,
        instance_name: &str,
        fmu_type: fmi2Type,
        visible: bool,
        logging_on: bool,
    ) -> Result<Instance, Error> {
        Instance::new(
            self.lib.clone(),
            self.md.clone(),
            &self.resource_uri(),
            instance_name,
            fmu_type,
            visible,
            logging_on,
        )
    }
}

/// The start of the `Debug` of an opened FMU (`name` its type): its model name and directory.
pub(crate) fn debug_fmu<'a, 'b>(
    f: &'a mut std::fmt::Formatter<'b>,
    name: &str,
    md: &ModelDescription,
    root: &Path,
) -> std::fmt::DebugStruct<'a, 'b> {
    let mut d = f.debug_struct(name);
    d.field("model_name", &md.model_name).field("root", &root);
    d
}

/// The model identifier of the one binary the loader loads: that of Co-Simulation, else that
/// of Model Exchange.
fn binary_identifier(md: &ModelDescription) -> Result<&str, LoadError> {
    md.co_simulation_identifier()
        .or(md
            .model_exchange
            .as_ref()
            .map(|m| m.model_identifier.as_str()))
        .ok_or(LoadError::NotCoSimulation)
}

/// # Safety
/// `s` is NULL or a NUL-terminated string valid during the call.
unsafe fn static_c_string(s: *const c_char) -> String {
    if s.is_null() {
        String::new()
    } else {
        // SAFETY: by the caller's contract.
        unsafe { CStr::from_ptr(s) }.to_string_lossy().into_owned()
    }
}

/// An FMU's extracted directory: its `root`, and the guard that removes it when dropped (`None`
/// for a directory the caller gave, which is kept).
pub(crate) struct Extracted {
    pub(crate) root: PathBuf,
    pub(crate) guard: Option<tempfile::TempDir>,
}

/// Extracts the `.fmu` archive at `path` into a temporary directory (removed when what `load`
/// returns is dropped) and loads it as [`load_extracted`] does.
pub(crate) fn open_archive<T>(
    path: &Path,
    parse: impl FnOnce(&str) -> Result<ModelDescription, ModelDescriptionError>,
    load: impl FnOnce(Extracted, ModelDescription) -> Result<T, LoadError>,
) -> Result<T, LoadError> {
    load_extracted(path, extract(path)?, parse, load)
}

/// Loads the FMU extracted to `dir`: its model description by `parse`, then its binary by
/// `load`; `origin` (the archive or directory given) names it in errors.
pub(crate) fn load_extracted<T>(
    origin: &Path,
    dir: Extracted,
    parse: impl FnOnce(&str) -> Result<ModelDescription, ModelDescriptionError>,
    load: impl FnOnce(Extracted, ModelDescription) -> Result<T, LoadError>,
) -> Result<T, LoadError> {
    let text = read_model_description(origin, &dir.root)?;
    let md = parse(&text)?;
    load(dir, md)
}

/// Loads the shared library `binaries/<folder>/<identifier>.<so|dll|dylib>` under `root`
/// ([`binary_path`], [`open_library`]): its path and the library.
///
/// # Safety
/// Runs the library's initialisation code.
pub(crate) unsafe fn load_binary(
    root: &Path,
    folder: &str,
    identifier: &str,
) -> Result<(PathBuf, libloading::Library), LoadError> {
    let binary = binary_path(root, folder, identifier)?;
    // SAFETY: by the caller's contract.
    match unsafe { open_library(&binary) } {
        Ok(lib) => Ok((binary, lib)),
        Err(source) => Err(LoadError::Library {
            path: binary,
            source,
        }),
    }
}

/// Loads the library so that its own undefined symbols are resolved at once (a clear error
/// now, not a crash later) and, on Windows, its dependencies are searched in its folder.
///
/// # Safety
/// Runs the library's initialisation code.
unsafe fn open_library(path: &Path) -> Result<libloading::Library, libloading::Error> {
    #[cfg(unix)]
    {
        use libloading::os::unix::{Library, RTLD_LOCAL, RTLD_NOW};
        // SAFETY: by the caller's contract.
        unsafe { Library::open(Some(path.as_os_str()), RTLD_NOW | RTLD_LOCAL) }.map(Into::into)
    }
    #[cfg(windows)]
    {
        use libloading::os::windows::{LOAD_WITH_ALTERED_SEARCH_PATH, Library};
        // SAFETY: by the caller's contract.
        unsafe { Library::load_with_flags(path.as_os_str(), LOAD_WITH_ALTERED_SEARCH_PATH) }
            .map(Into::into)
    }
    #[cfg(not(any(unix, windows)))]
    {
        // SAFETY: by the caller's contract.
        unsafe { libloading::Library::new(path.as_os_str()) }
    }
}

/// Extracts the `.fmu` archive at `path` into a new temporary directory (removed when the
/// returned guard is dropped).
pub(crate) fn extract(path: &Path) -> Result<Extracted, LoadError> {
    let io = |source| LoadError::Io {
        path: path.to_owned(),
        source,
    };
    let file = std::fs::File::open(path).map_err(io)?;
    let mut archive =
        zip::ZipArchive::new(std::io::BufReader::new(file)).map_err(|source| LoadError::Zip {
            path: path.to_owned(),
            source,
        })?;
    let dir = tempfile::Builder::new()
        .prefix("fmu-")
        .tempdir()
        .map_err(io)?;
    archive
        .extract(dir.path())
        .map_err(|source| LoadError::Zip {
            path: path.to_owned(),
            source,
        })?;
    Ok(Extracted {
        root: dir.path().to_owned(),
        guard: Some(dir),
    })
}

/// The text of `modelDescription.xml` of the FMU extracted at `root` (a leading BOM removed);
/// `origin` (the archive or directory given) names the FMU in errors.
pub(crate) fn read_model_description(origin: &Path, root: &Path) -> Result<String, LoadError> {
    let md_path = root.join("modelDescription.xml");
    let bytes = match std::fs::read(&md_path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(LoadError::MissingModelDescription(origin.to_owned()));
        }
        Err(source) => {
            return Err(LoadError::Io {
                path: md_path,
                source,
            });
        }
    };
    let text = String::from_utf8(bytes).map_err(|_| LoadError::NotUtf8)?;
    Ok(text.trim_start_matches('\u{feff}').to_owned())
}

/// `binaries/<folder>/<identifier>.<so|dll|dylib>` under `root` if it is a file, else
/// [`LoadError::MissingBinary`] with the platform folders the FMU has.
fn binary_path(root: &Path, folder: &str, identifier: &str) -> Result<PathBuf, LoadError> {
    let relative = Path::new("binaries")
        .join(folder)
        .join(library_file_name(identifier));
    let binary = root.join(&relative);
    if binary.is_file() {
        return Ok(binary);
    }
    let mut found: Vec<String> = std::fs::read_dir(root.join("binaries"))
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    found.sort();
    Err(LoadError::MissingBinary {
        expected: relative,
        found,
    })
}

/// An absolute path as a `file:///` URI (RFC 8089), percent-encoding everything but
/// unreserved characters and the path separators.
pub fn file_uri(path: &Path) -> String {
    let absolute = std::path::absolute(path).unwrap_or_else(|_| path.to_owned());
    let mut text = absolute.to_string_lossy().replace('\\', "/");
    if !text.starts_with('/') {
        text.insert(0, '/'); // Windows: C:/x -> /C:/x
    }
    let mut uri = String::from("file://");
    for b in text.bytes() {
        match b {
            b'A'..=b'Z' | b'a'..=b'z' | b'0'..=b'9' | b'-' | b'.' | b'_' | b'~' | b'/' => {
                uri.push(b as char)
            }
            b':' if cfg!(windows) => uri.push(':'),
            _ => uri.push_str(&format!("%{b:02X}")),
        }
    }
    uri
}

#[cfg(all(test, unix))]
mod tests {
    use super::*;

    #[test]
    fn file_uri_encodes() {
        assert_eq!(
            file_uri(Path::new("/tmp/a b/r%s")),
            "file:///tmp/a%20b/r%25s"
        );
    }
}
