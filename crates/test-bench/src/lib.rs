//! The paper's test bench (its Fig. 8) as connected FMUs: `DriveCycle.fmu` → `Driver.fmu` →
//! `VehicleBody.fmu`, with the body's speed fed back to the driver, in the SSP 1.0 archive
//! `fmus/VehicleTestBench.ssp` that co-simulation engines (fmpy's `fmpy.ssp`, libcosim) run.
//!
//! The archive:
//!
//! ```text
//! SystemStructure.ssd          the system: components, connectors, connections, step size
//! resources/DriveCycle.fmu     cycle   (parameter `cycle`: 1 UDDS, 2 HWFET, 3 WLTC class 2)
//! resources/Driver.fmu         driver
//! resources/VehicleBody.fmu    body
//! resources/cycle.ssv, driver.ssv, body.ssv   the default parameters of each component
//! ```
//!
//! Connector types and the default parameter values are read from each FMU's own
//! `modelDescription.xml` (its start values), so the SSD restates nothing the FMUs define. The
//! driver and the body are bound to the same vehicle: both `.ssv` files carry the body's XML
//! values, which equal the driver's (a test says so).
//!
//! Generic packaging (building a cdylib, zipping an FMU) is [`fmu_package`]'s; this crate only
//! says which FMUs make the bench and writes the SSP ([`ssd`]).

pub mod ssd;

use std::path::{Path, PathBuf};

use fmi2_schema::{Causality, ModelDescription, Value};
use fmu_package::registry::{self, Archive};
use fmu_package::{ArchiveError, ArchiveWriter, FmiVersion, FmuSource, PackageError, Platform};
use thiserror::Error;

use ssd::{Component, Connection, Connector, Kind, System};

/// The communication step the archive declares, s (the step `verify` uses).
pub const STEP_S: f64 = 0.01;
/// The archive's file name in `fmus/`.
pub const SSP_FILE: &str = "VehicleTestBench.ssp";

/// Why the bench could not be written.
#[derive(Debug, Error)]
pub enum BenchError {
    #[error(transparent)]
    Package(#[from] PackageError),
    #[error(
        "{fmu}: the bench connects or binds `{variable}`, which its modelDescription.xml does not declare"
    )]
    NoSuchVariable { fmu: String, variable: String },
    #[error("{fmu}: `{variable}` has no start value to bind as the default")]
    NoStart { fmu: String, variable: String },
    #[error(
        "{fmu}: `{variable}` is an Enumeration or String; libcosim and fmpy cannot bind or connect it"
    )]
    UnsupportedType { fmu: String, variable: String },
    #[error("cannot write {path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("cannot write {}: {}", .0.path.display(), .0.cause)]
    Archive(#[from] ArchiveError),
}

/// One FMU of the bench: where it is built from, its instance name, which of its variables get
/// a connector and which parameters the default `.ssv` binds.
#[derive(Clone, Debug)]
pub struct Member {
    /// Instance name in the SSD.
    pub instance: &'static str,
    pub source: FmuSource,
    /// Variables declared as connectors (every input among them must be connected: fmpy
    /// requires it). Only what the bench wires and its users watch: fmpy reads every declared
    /// output with one call per step, which is most of its cost.
    pub connectors: &'static [&'static str],
    /// Parameters bound in `resources/<instance>.ssv`, with their XML start values.
    pub bound: &'static [&'static str],
}

/// The vehicle's parameters, which the driver's feedforward assumes and the body simulates: the
/// physics' names, which both FMUs declare.
const VEHICLE: [&str; 8] = vehicle_physics::Params::NAMES;
/// The measured limits, which the driver obeys and the body reports.
const LIMITS: [&str; 3] = ["F_traction_max", "F_brake_max", "P_traction_max"];

/// The three members, in the order of the signal flow.
pub fn members(workspace: &Path) -> [Member; 3] {
    const DRIVER_BOUND: [&str; 14] = [
        "Kp", "Ki", VEHICLE[0], VEHICLE[1], VEHICLE[2], VEHICLE[3], VEHICLE[4], VEHICLE[5],
        VEHICLE[6], VEHICLE[7], "theta", LIMITS[0], LIMITS[1], LIMITS[2],
    ];
    const BODY_BOUND: [&str; 11] = [
        VEHICLE[0], VEHICLE[1], VEHICLE[2], VEHICLE[3], VEHICLE[4], VEHICLE[5], VEHICLE[6],
        VEHICLE[7], LIMITS[0], LIMITS[1], LIMITS[2],
    ];
    [
        Member {
            instance: "cycle",
            source: registry::DRIVE_CYCLE.source(workspace),
            connectors: &["v_ref", "a_ref", "theta_ref", "done"],
            bound: &["cycle"],
        },
        Member {
            instance: "driver",
            source: registry::DRIVER.source(workspace),
            connectors: &["v_ref", "a_ref", "v", "F_traction", "F_brake"],
            bound: &DRIVER_BOUND,
        },
        Member {
            instance: "body",
            source: registry::VEHICLE_BODY.source(workspace),
            connectors: &["F_traction", "F_brake", "theta", "v", "x"],
            bound: &BODY_BOUND,
        },
    ]
}

/// `(from instance, output, to instance, input)`: cycle → driver → body → driver, and the
/// cycle's grade to the body's slope input.
pub const CONNECTIONS: [(&str, &str, &str, &str); 6] = [
    ("cycle", "v_ref", "driver", "v_ref"),
    ("cycle", "a_ref", "driver", "a_ref"),
    ("driver", "F_traction", "body", "F_traction"),
    ("driver", "F_brake", "body", "F_brake"),
    ("body", "v", "driver", "v"),
    ("cycle", "theta_ref", "body", "theta"),
];

/// The SSC type element of a variable that may be connected or bound.
fn ssc_type(md: &ModelDescription, fmu: &str, name: &str) -> Result<&'static str, BenchError> {
    let v = md
        .variable(name)
        .ok_or_else(|| BenchError::NoSuchVariable {
            fmu: fmu.into(),
            variable: name.into(),
        })?;
    match v.variable_type().name() {
        t @ ("Real" | "Integer" | "Boolean") => Ok(t),
        _ => Err(BenchError::UnsupportedType {
            fmu: fmu.into(),
            variable: name.into(),
        }),
    }
}

/// The FMU file name of a member (`<modelIdentifier>.fmu`).
fn fmu_file(md: &ModelDescription) -> String {
    format!(
        "{}.fmu",
        md.co_simulation_identifier().unwrap_or(&md.model_name)
    )
}

/// The system and the `.ssv` files (`(archive path, text)`) of the bench described by the
/// members' model descriptions; the run stops at `stop_time` (the default cycle's end).
pub fn system(
    members: &[(Member, ModelDescription)],
    stop_time: f64,
) -> Result<(System, Vec<(String, String)>), BenchError> {
    let mut components = Vec::new();
    let mut ssv = Vec::new();
    for (m, md) in members {
        let fmu = fmu_file(md);
        let mut connectors = Vec::new();
        for &name in m.connectors {
            let ty = ssc_type(md, &fmu, name)?;
            let kind = match md.variable(name).map(|v| v.causality) {
                Some(Causality::Input) => Kind::Input,
                Some(Causality::Parameter) => Kind::Parameter,
                _ => Kind::Output,
            };
            connectors.push(Connector {
                name: name.into(),
                kind,
                ty,
            });
        }
        let mut params = Vec::new();
        for &name in m.bound {
            ssc_type(md, &fmu, name)?;
            let start =
                md.variable(name)
                    .and_then(|v| v.start())
                    .ok_or_else(|| BenchError::NoStart {
                        fmu: fmu.clone(),
                        variable: name.into(),
                    })?;
            params.push((name.to_string(), start));
        }
        let binding = (!params.is_empty()).then(|| {
            let path = format!("resources/{}.ssv", m.instance);
            ssv.push((
                path.clone(),
                ssd::ssv_xml(&format!("{}_defaults", m.instance), &params),
            ));
            path
        });
        components.push(Component {
            name: m.instance.into(),
            source: format!("resources/{fmu}"),
            connectors,
            parameter_binding: binding,
        });
    }
    let connections = CONNECTIONS
        .iter()
        .map(|(a, x, b, y)| Connection {
            start: (a.to_string(), x.to_string()),
            end: (b.to_string(), y.to_string()),
        })
        .collect();
    let sys = System {
        name: "VehicleTestBench".into(),
        description: "The paper's test bench (Fig. 8): a drive cycle, a feedforward + PI \
                      driver and the VehicleBody, the body's speed fed back to the driver"
            .into(),
        components,
        connections,
        start_time: 0.0,
        stop_time,
        step_size: STEP_S,
    };
    Ok((sys, ssv))
}

/// The members' default parameters: `(instance, parameter, value)` as the `.ssv` files bind
/// them.
pub fn default_bindings(members: &[(Member, ModelDescription)]) -> Vec<(String, String, Value)> {
    let mut out = Vec::new();
    for (m, md) in members {
        for &name in m.bound {
            if let Some(v) = md.variable(name).and_then(|v| v.start()) {
                out.push((m.instance.to_string(), name.to_string(), v));
            }
        }
    }
    out
}

/// Writes the SSP archive at `out`: the SSD, the `.ssv` files, and the FMUs `fmus`
/// (`(file name, path)`) under `resources/`.
pub fn write_ssp(
    out: &Path,
    sys: &System,
    ssv: &[(String, String)],
    fmus: &[(String, PathBuf)],
) -> Result<(), BenchError> {
    let mut zip = ArchiveWriter::create(out, "ssp.partial")?;
    let options = zip.options;
    zip.add("SystemStructure.ssd", options, ssd::ssd_xml(sys).as_bytes())?;
    for (path, text) in ssv {
        zip.add(path, options, text.as_bytes())?;
    }
    for (name, path) in fmus {
        let bytes = std::fs::read(path).map_err(|source| BenchError::Io {
            path: path.clone(),
            source,
        })?;
        // Already compressed: stored as is.
        let stored = options.compression_method(zip::CompressionMethod::Stored);
        zip.add(format!("resources/{name}"), stored, &bytes)?;
    }
    Ok(zip.finish()?)
}

/// What [`package`] wrote.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Written {
    /// Every archive of the workspace's FMUs ([`registry::package_all`]): the FMI 2.0 ones the
    /// bench is made of, and VehicleBody's FMI 3.0 one.
    pub archives: Vec<Archive>,
    /// The SSP archive.
    pub ssp: PathBuf,
}

/// Builds and writes every FMU of the [`registry`] (for `platforms`) into `dir` and the SSP
/// archive [`SSP_FILE`] of the bench's three beside them. The archive's default cycle is the
/// DriveCycle FMU's start value of `cycle`, and its stop time that cycle's end.
pub fn package(
    workspace: &Path,
    dir: &Path,
    platforms: &[Platform],
) -> Result<Written, BenchError> {
    let archives = registry::package_all(workspace, dir, platforms)?;
    let mut described = Vec::new();
    let mut fmus = Vec::new();
    for m in members(workspace) {
        let (_, md) = m.source.model_description()?;
        let path = archives
            .iter()
            .find(|a| a.version == FmiVersion::Fmi2 && a.fmu.source(workspace) == m.source)
            .map(|a| a.path.clone())
            .expect("every member of the bench is an FMU of the registry");
        fmus.push((fmu_file(&md), path));
        described.push((m, md));
    }
    let stop = default_cycle_end(&described);
    let (sys, ssv) = system(&described, stop)?;
    let ssp = dir.join(SSP_FILE);
    write_ssp(&ssp, &sys, &ssv, &fmus)?;
    Ok(Written { archives, ssp })
}

/// The end time of the cycle the DriveCycle FMU selects by default (`cycle` = k selects
/// [`drive_cycles::BUILTIN_NAMES`]`[k - 1]`).
fn default_cycle_end(members: &[(Member, ModelDescription)]) -> f64 {
    let code = members
        .iter()
        .find(|(m, _)| m.instance == "cycle")
        .and_then(|(_, md)| md.variable("cycle")?.start())
        .and_then(|v| v.as_f64())
        .unwrap_or(1.0) as usize;
    drive_cycles::BUILTIN_NAMES
        .get(code.saturating_sub(1))
        .and_then(|n| drive_cycles::Cycle::builtin(n).ok())
        .map(|c| c.end_s())
        .unwrap_or(1.0)
}
