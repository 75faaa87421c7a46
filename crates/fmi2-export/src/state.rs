//! The state of a component ([`ComponentState`]: its [`Phase`] in the state machine, time and
//! values) and its serialized form: a versioned, length- and checksum-protected byte format.
//!
//! ```text
//! offset  size  field
//! 0       8     magic "FMI2CORE"
//! 8       4     format version (u32 LE)
//! 12      4     GUID length g (u32 LE)
//! 16      g     GUID of the model description (a state of another FMU is refused)
//! 16+g    8     payload length p (u64 LE)
//! 24+g    p     payload: phase u8 (Phase::to_u8), time f64, start time f64, stop defined u8, stop f64,
//!               dirty u8, n_real u32, reals f64 x n_real, n_integer u32, integers i32 x n,
//!               n_boolean u32, booleans u8 x n, n_string u32, strings (length u32, UTF-8) x n,
//!               n_discrete u32, the model's discrete states i32 x n (since format 3)
//! 24+g+p  8     FNV-1a 64 checksum of all bytes before it (u64 LE)
//! ```
//! All numbers little-endian; reals bit-exact.

use crate::model::{DiscreteState, Values};
use crate::table::ModelInfo;

/// The states of the FMI 2.0 state machines: Co-Simulation (standard, section 4.2.4) and Model
/// Exchange (section 3.2.3, its event and continuous-time modes). Each a bit, so that a set of
/// states is a mask.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u16)]
pub enum Phase {
    Instantiated = 1,
    InitializationMode = 2,
    StepComplete = 4,
    StepInProgress = 8,
    StepFailed = 16,
    StepCanceled = 32,
    Terminated = 64,
    Error = 128,
    /// Model Exchange: event mode (after initialization, and at each event).
    EventMode = 256,
    /// Model Exchange: continuous-time mode (the host integrates).
    ContinuousTimeMode = 512,
}

impl Phase {
    const ALL: [Phase; 10] = [
        Phase::Instantiated,
        Phase::InitializationMode,
        Phase::StepComplete,
        Phase::StepInProgress,
        Phase::StepFailed,
        Phase::StepCanceled,
        Phase::Terminated,
        Phase::Error,
        Phase::EventMode,
        Phase::ContinuousTimeMode,
    ];

    /// The phase's byte in a serialized state: its bit for the Co-Simulation phases (the
    /// layout of format 2), 3 and 5 (no single bit) for the two Model Exchange modes.
    pub fn to_u8(self) -> u8 {
        match self {
            Phase::EventMode => 3,
            Phase::ContinuousTimeMode => 5,
            p => p as u16 as u8,
        }
    }

    /// The phase of [`Phase::to_u8`]'s byte.
    pub fn from_u8(b: u8) -> Option<Phase> {
        Phase::ALL.into_iter().find(|p| p.to_u8() == b)
    }

    pub fn name(self) -> &'static str {
        match self {
            Phase::Instantiated => "instantiated",
            Phase::InitializationMode => "initialization mode",
            Phase::StepComplete => "step complete",
            Phase::StepInProgress => "step in progress",
            Phase::StepFailed => "step failed",
            Phase::StepCanceled => "step canceled",
            Phase::Terminated => "terminated",
            Phase::Error => "error",
            Phase::EventMode => "event mode",
            Phase::ContinuousTimeMode => "continuous-time mode",
        }
    }
}

/// The part of a component that an FMU state saves and restores, and fmi2Reset starts afresh.
#[derive(Clone, Debug, PartialEq)]
pub struct ComponentState {
    pub phase: Phase,
    pub time: f64,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    /// Outputs must be recomputed before they are read (an input changed).
    pub dirty: bool,
    pub values: Values,
}

impl ComponentState {
    /// The state of a freshly instantiated model: start values (of its variables `info` and of
    /// its `discrete` states), phase Instantiated, time 0.
    pub fn fresh(info: &ModelInfo, discrete: &[DiscreteState]) -> ComponentState {
        ComponentState {
            phase: Phase::Instantiated,
            time: 0.0,
            start_time: 0.0,
            stop_time: None,
            dirty: true,
            values: Values {
                real: info.real_starts(),
                integer: info.integer_starts(),
                boolean: info.boolean_starts(),
                string: info.string_starts(),
                discrete: discrete.iter().map(|d| d.start).collect(),
            },
        }
    }
}

const MAGIC: &[u8; 8] = b"FMI2CORE";
/// Bump when the layout changes; older states are then refused with a clear message. Format 3
/// added the model's discrete states (format 2 had none, so a Model Exchange state of format 2
/// would come back in a mode recomputed from its speed: refused rather than misread).
pub const FORMAT_VERSION: u32 = 3;

/// The checksum of the serialized format: FNV-1a 64 of `data`.
pub fn fnv1a(data: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in data {
        h ^= *b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

fn payload_len(core: &ComponentState) -> usize {
    let v = &core.values;
    1 + 8
        + 8
        + 1
        + 8
        + 1
        + 4
        + 8 * v.real.len()
        + 4
        + 4 * v.integer.len()
        + 4
        + v.boolean.len()
        + 4
        + v.string.iter().map(|s| 4 + s.len()).sum::<usize>()
        + 4
        + 4 * v.discrete.len()
}

/// The number of bytes [`serialize`] writes for `core` of the model `info`.
pub fn serialized_len(info: &ModelInfo, core: &ComponentState) -> usize {
    8 + 4 + 4 + info.guid.len() + 8 + payload_len(core) + 8
}

/// `core` as bytes.
pub fn serialize(info: &ModelInfo, core: &ComponentState) -> Vec<u8> {
    let mut out = Vec::with_capacity(serialized_len(info, core));
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&(info.guid.len() as u32).to_le_bytes());
    out.extend_from_slice(info.guid.as_bytes());
    out.extend_from_slice(&(payload_len(core) as u64).to_le_bytes());
    out.push(core.phase.to_u8());
    out.extend_from_slice(&core.time.to_le_bytes());
    out.extend_from_slice(&core.start_time.to_le_bytes());
    out.push(core.stop_time.is_some() as u8);
    out.extend_from_slice(&core.stop_time.unwrap_or(0.0).to_le_bytes());
    out.push(core.dirty as u8);
    out.extend_from_slice(&(core.values.real.len() as u32).to_le_bytes());
    for r in &core.values.real {
        out.extend_from_slice(&r.to_le_bytes());
    }
    out.extend_from_slice(&(core.values.integer.len() as u32).to_le_bytes());
    for i in &core.values.integer {
        out.extend_from_slice(&i.to_le_bytes());
    }
    out.extend_from_slice(&(core.values.boolean.len() as u32).to_le_bytes());
    out.extend(core.values.boolean.iter().map(|b| *b as u8));
    out.extend_from_slice(&(core.values.string.len() as u32).to_le_bytes());
    for s in &core.values.string {
        out.extend_from_slice(&(s.len() as u32).to_le_bytes());
        out.extend_from_slice(s.as_bytes());
    }
    out.extend_from_slice(&(core.values.discrete.len() as u32).to_le_bytes());
    for d in &core.values.discrete {
        out.extend_from_slice(&d.to_le_bytes());
    }
    let sum = fnv1a(&out);
    out.extend_from_slice(&sum.to_le_bytes());
    debug_assert_eq!(out.len(), serialized_len(info, core));
    out
}

/// Why bytes are not a serialized state of this FMU.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum StateError {
    /// Fewer bytes than the field `what` needs.
    Truncated {
        len: usize,
        what: &'static str,
        missing: usize,
    },
    /// Not the magic number: not a serialized FMU state of this glue.
    BadMagic,
    /// Another format version.
    Version { found: u32 },
    /// A state of another FMU (its GUID).
    OtherFmu {
        guid: String,
        expected: &'static str,
    },
    /// The total length is not what the header announces (`None`: more than can exist).
    LengthMismatch { len: usize, announced: Option<u64> },
    /// The checksum does not match.
    Checksum,
    /// A phase byte that is no phase.
    BadPhase(u8),
    /// A flag byte that is neither 0 nor 1.
    BadFlag { what: &'static str, byte: u8 },
    /// Another number of values of a type than the model has.
    Count {
        ty: &'static str,
        found: usize,
        expected: usize,
    },
    /// A String value that is not UTF-8 without NUL.
    BadString,
    /// A discrete state's value that is not one of its codes.
    BadDiscrete {
        name: &'static str,
        value: i32,
        count: i32,
    },
    /// The payload's fields do not fill its announced length.
    PayloadMismatch,
}

impl std::fmt::Display for StateError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        use StateError::*;
        match self {
            Truncated { len, what, missing } => write!(
                f,
                "serialized state is truncated: {len} bytes, {what} needs {missing} more"
            ),
            BadMagic => {
                f.write_str("these bytes are not a serialized FMU state of this FMU (bad magic)")
            }
            Version { found } => write!(
                f,
                "serialized state has format version {found}; this FMU reads version \
                 {FORMAT_VERSION}"
            ),
            OtherFmu { guid, expected } => {
                write!(
                    f,
                    "serialized state belongs to FMU {guid:?}, not {expected}"
                )
            }
            LengthMismatch { len, announced } => {
                write!(
                    f,
                    "serialized state is {len} bytes, but its header announces "
                )?;
                match announced {
                    Some(n) => write!(f, "{n}"),
                    None => f.write_str("more than can exist"),
                }
            }
            Checksum => f.write_str("serialized state is corrupt (checksum mismatch)"),
            BadPhase(p) => write!(f, "serialized state is corrupt: phase {p}"),
            BadFlag { what, byte } => write!(
                f,
                "serialized state is corrupt: {what} is {byte}, not 0 or 1"
            ),
            Count {
                ty,
                found,
                expected,
            } => write!(
                f,
                "serialized state has {found} {ty} values; this FMU has {expected}"
            ),
            BadString => {
                f.write_str("serialized state is corrupt: a String value is not UTF-8 without NUL")
            }
            BadDiscrete { name, value, count } => write!(
                f,
                "serialized state is corrupt: the discrete state {name} is {value}, not one of \
                 0 to {}",
                count - 1
            ),
            PayloadMismatch => f.write_str(
                "serialized state is corrupt: payload length does not match its content",
            ),
        }
    }
}

impl std::error::Error for StateError {}

struct Reader<'a> {
    data: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize, what: &'static str) -> Result<&'a [u8], StateError> {
        let end = self.pos.checked_add(n).filter(|e| *e <= self.data.len());
        let Some(end) = end else {
            return Err(StateError::Truncated {
                len: self.data.len(),
                what,
                missing: self.pos.saturating_add(n).saturating_sub(self.data.len()),
            });
        };
        let s = &self.data[self.pos..end];
        self.pos = end;
        Ok(s)
    }
    fn u8(&mut self, what: &'static str) -> Result<u8, StateError> {
        Ok(self.take(1, what)?[0])
    }
    fn u32(&mut self, what: &'static str) -> Result<u32, StateError> {
        Ok(u32::from_le_bytes(self.take(4, what)?.try_into().unwrap()))
    }
    fn u64(&mut self, what: &'static str) -> Result<u64, StateError> {
        Ok(u64::from_le_bytes(self.take(8, what)?.try_into().unwrap()))
    }
    fn f64(&mut self, what: &'static str) -> Result<f64, StateError> {
        Ok(f64::from_bits(self.u64(what)?))
    }
    /// The number of values of type `ty`, which must be the model's `expected`.
    fn count(&mut self, ty: &'static str, expected: usize) -> Result<usize, StateError> {
        let found = self.u32("a number of values")? as usize;
        if found != expected {
            return Err(StateError::Count {
                ty,
                found,
                expected,
            });
        }
        Ok(found)
    }
    /// The values of type `ty`, as many as the model's `expected` ([`Reader::count`]), each
    /// read by `value`.
    fn values<T>(
        &mut self,
        ty: &'static str,
        expected: usize,
        mut value: impl FnMut(&mut Self) -> Result<T, StateError>,
    ) -> Result<Vec<T>, StateError> {
        let n = self.count(ty, expected)?;
        let mut out = Vec::with_capacity(n);
        for _ in 0..n {
            out.push(value(self)?);
        }
        Ok(out)
    }
    fn flag(&mut self, what: &'static str) -> Result<bool, StateError> {
        match self.u8(what)? {
            0 => Ok(false),
            1 => Ok(true),
            byte => Err(StateError::BadFlag { what, byte }),
        }
    }
}

/// Bytes back into a state of the model `info` with the discrete states `discrete`, or why they
/// are not one.
pub fn deserialize(
    info: &ModelInfo,
    discrete: &[DiscreteState],
    data: &[u8],
) -> Result<ComponentState, StateError> {
    let mut r = Reader { data, pos: 0 };
    if r.take(8, "the magic number")? != MAGIC {
        return Err(StateError::BadMagic);
    }
    let version = r.u32("the format version")?;
    if version != FORMAT_VERSION {
        return Err(StateError::Version { found: version });
    }
    let glen = r.u32("the GUID length")? as usize;
    let guid = r.take(glen, "the GUID")?;
    if guid != info.guid.as_bytes() {
        return Err(StateError::OtherFmu {
            guid: String::from_utf8_lossy(guid).into_owned(),
            expected: info.guid,
        });
    }
    let plen = r.u64("the payload length")?;
    let expected_total = (r.pos as u64)
        .checked_add(plen)
        .and_then(|n| n.checked_add(8));
    if expected_total != Some(data.len() as u64) {
        return Err(StateError::LengthMismatch {
            len: data.len(),
            announced: expected_total,
        });
    }
    let body_end = data.len() - 8;
    let sum = u64::from_le_bytes(data[body_end..].try_into().unwrap());
    if fnv1a(&data[..body_end]) != sum {
        return Err(StateError::Checksum);
    }
    let phase_byte = r.u8("the phase")?;
    let phase = Phase::from_u8(phase_byte).ok_or(StateError::BadPhase(phase_byte))?;
    let time = r.f64("the time")?;
    let start_time = r.f64("the start time")?;
    let stop_defined = r.flag("the stop-time flag")?;
    let stop = r.f64("the stop time")?;
    let dirty = r.flag("the dirty flag")?;
    let real = r.values("Real", info.n_real, |r| r.f64("a Real value"))?;
    let integer = r.values("Integer", info.n_integer, |r| {
        Ok(r.u32("an Integer value")? as i32)
    })?;
    let boolean = r.values("Boolean", info.n_boolean, |r| r.flag("a Boolean value"))?;
    let string = r.values("String", info.n_string, |r| {
        let len = r.u32("a String length")? as usize;
        let bytes = r.take(len, "a String value")?;
        let text = std::str::from_utf8(bytes)
            .ok()
            .filter(|t| !t.contains('\0'))
            .ok_or(StateError::BadString)?;
        Ok(text.to_string())
    })?;
    r.count("discrete", discrete.len())?;
    let mut codes = Vec::with_capacity(discrete.len());
    for d in discrete {
        let value = r.u32("a discrete state")? as i32;
        if !(0..d.count).contains(&value) {
            return Err(StateError::BadDiscrete {
                name: d.name,
                value,
                count: d.count,
            });
        }
        codes.push(value);
    }
    if r.pos != body_end {
        return Err(StateError::PayloadMismatch);
    }
    Ok(ComponentState {
        phase,
        time,
        start_time,
        stop_time: stop_defined.then_some(stop),
        dirty,
        values: Values {
            real,
            integer,
            boolean,
            string,
            discrete: codes,
        },
    })
}
