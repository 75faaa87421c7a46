//! The callbacks an importer hands to `fmi2Instantiate`: the logger, which collects the FMU's
//! messages into a thread-safe sink, and the memory functions.
//!
//! # The variadic logger, and why a non-variadic Rust function is sound here
//!
//! `fmi2CallbackLogger` is `void (*)(env, instanceName, status, category, message, ...)`: C
//! variadic, and `message` is a printf format. Stable Rust cannot define a variadic function,
//! so `log_message` is an ordinary `extern "C"` function of the five fixed parameters, and
//! `logger_callback` casts it to the variadic pointer type. This is the one place where that
//! happens.
//!
//! A C caller invokes it as a variadic function. On every ABI this loader supports (the platform
//! folders it knows, see [`platform_folder`](super::fmu::platform_folder)) that is compatible
//! with a callee of the fixed parameters only:
//! - x86-64 System V (linux64, darwin64 on Intel): variadic and non-variadic calls put the
//!   fixed integer/pointer arguments in the same registers (rdi, rsi, edx, rcx, r8); the extra
//!   `al` = number of vector registers is read only by a variadic callee's prologue; the caller
//!   pops the stack. A callee that declares only the fixed parameters reads exactly them.
//! - Win64 (win64): the fixed arguments go in rcx, rdx, r8, r9 and the fifth on the stack above
//!   the 32-byte shadow space, exactly as for a non-variadic call (the variadic difference,
//!   duplicating floating-point values into integer registers, concerns only floats, and there
//!   are none among the fixed arguments); caller clean-up.
//! - AArch64 (AAPCS64 and Apple's variant): fixed arguments are passed in x0..x4 in both cases
//!   (Apple passes only the *variadic* ones on the stack).
//!
//! What is lost: the varargs themselves. The message is collected as the raw format string,
//! with `%%` un-escaped to `%`. Well-behaved exporters (ours included) format the text
//! themselves, pass no varargs and escape `%` as `%%`, so for them nothing is lost; an FMU that
//! does pass varargs shows its conversion specifiers (`%d`, `%s`, ...) literally.
//!
//! The `status` parameter is declared as `c_int` rather than `fmi2Status`: an FMU that passes
//! an out-of-range status must not create an invalid Rust enum value (undefined behaviour); it
//! is mapped with [`fmi2Status::from_raw`]. `fmi2Status` is a C enum, an `int` on these ABIs.

use std::collections::VecDeque;
use std::ffi::{CStr, c_char, c_void};
use std::fmt;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, OnceLock};

use fmi2_sys::{
    fmi2CallbackFunctions, fmi2CallbackLogger, fmi2ComponentEnvironment, fmi2Status, fmi2String,
};

/// One message the FMU passed to the logger.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LogMessage {
    pub instance_name: String,
    pub status: fmi2Status,
    pub category: String,
    /// The format string with `%%` un-escaped to `%` (varargs are not expanded); from an
    /// FMI 3.0 FMU the plain text it passed.
    pub message: String,
    /// Logged by an FMI 3.0 instance: the status is printed with FMI 3.0's name (`fmi3Error`),
    /// and the instance name is the one the loader instantiated it with (FMI 3.0's logger gets
    /// none).
    pub fmi3: bool,
}

/// The name of `status` (`fmi2Error`), or FMI 3.0's (`fmi3Error`) when `fmi3`.
pub(crate) fn status_name(status: fmi2Status, fmi3: bool) -> String {
    let name = status.name();
    match name.strip_prefix("fmi2") {
        Some(rest) if fmi3 => format!("fmi3{rest}"),
        _ => name.to_owned(),
    }
}

impl fmt::Display for LogMessage {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "[{}] [{}] {}: {}",
            status_name(self.status, self.fmi3),
            self.category,
            self.instance_name,
            self.message
        )
    }
}

/// How many messages a sink keeps; older ones are dropped (and counted) so a long run with
/// logging on cannot grow without bound.
pub const LOG_CAPACITY: usize = 10_000;

#[derive(Default)]
struct Sink {
    messages: VecDeque<LogMessage>,
    /// Sequence number of `messages[0]`: messages are numbered from 0 in arrival order.
    first_seq: u64,
}

/// The callbacks passed to `fmi2Instantiate` together with the log sink they write to.
///
/// `componentEnvironment` points to this value itself, so it lives in an `Arc` (stable address,
/// shared ownership without the uniqueness assertions of `Box`) and must outlive the FMU
/// instance: an [`Instance`](super::Instance) holds it until after `fmi2FreeInstance` returned
/// (the FMU may log during that call, and may keep the pointer to the callback struct).
///
/// It is `Send + Sync`: the sink is behind a `Mutex`, so an FMU may call the logger from any
/// thread, even one of its own, concurrently with the importer reading the log.
pub struct CallbackEnvironment {
    callbacks: fmi2CallbackFunctions,
    sink: Mutex<Sink>,
    /// Messages ever received (`first_seq + messages.len()` of the sink), readable without the
    /// lock: the loader asks for it before every call into the FMU, and most calls log nothing.
    received: AtomicU64,
    /// The instance name an FMI 3.0 instance was instantiated with (its logger gets none).
    fmi3_name: OnceLock<String>,
}

// SAFETY: `callbacks` holds function pointers and a pointer to `self`; neither is mutated
// after construction, and everything mutable is behind the mutex.
unsafe impl Send for CallbackEnvironment {}
// SAFETY: see `Send`; shared access only reads `callbacks` or locks `sink`.
unsafe impl Sync for CallbackEnvironment {}

impl CallbackEnvironment {
    /// A new environment with an empty log, the collecting logger, and the loader's
    /// `calloc`/`free` functions; `stepFinished` is NULL (no asynchronous `fmi2DoStep`).
    pub fn new() -> Arc<CallbackEnvironment> {
        Arc::new_cyclic(|weak| CallbackEnvironment {
            callbacks: fmi2CallbackFunctions {
                logger: logger_callback(),
                allocateMemory: Some(allocate_memory),
                freeMemory: Some(free_memory),
                stepFinished: None,
                // The address the Arc's value will have; valid once `new_cyclic` returns.
                componentEnvironment: weak.as_ptr() as *mut c_void,
            },
            sink: Mutex::new(Sink::default()),
            received: AtomicU64::new(0),
            fmi3_name: OnceLock::new(),
        })
    }

    /// The instance name that messages from an FMI 3.0 instance carry (set once, before
    /// instantiating; later calls are ignored).
    pub fn set_fmi3_instance_name(&self, name: &str) {
        let _ = self.fmi3_name.set(name.to_owned());
    }

    /// The pointer to pass as `functions` to `fmi2Instantiate`; valid while `self` lives.
    pub fn callbacks(&self) -> *const fmi2CallbackFunctions {
        &self.callbacks
    }

    /// The `componentEnvironment` the FMU passes back to the logger.
    pub fn environment_pointer(&self) -> fmi2ComponentEnvironment {
        self.callbacks.componentEnvironment
    }

    fn sink(&self) -> MutexGuard<'_, Sink> {
        // A panic while holding the lock cannot leave the sink inconsistent (push/pop only).
        self.sink.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn push(&self, message: LogMessage) {
        let mut s = self.sink();
        if s.messages.len() == LOG_CAPACITY {
            s.messages.pop_front();
            s.first_seq += 1;
        }
        s.messages.push_back(message);
        self.received.fetch_add(1, Ordering::Release);
    }

    /// The sequence number the next message will get (use with [`Self::messages_since`]).
    pub fn next_seq(&self) -> u64 {
        self.received.load(Ordering::Acquire)
    }

    /// Messages with sequence number `>= seq` still in the sink.
    pub fn messages_since(&self, seq: u64) -> Vec<LogMessage> {
        let s = self.sink();
        let skip = seq.saturating_sub(s.first_seq).min(s.messages.len() as u64) as usize;
        s.messages.iter().skip(skip).cloned().collect()
    }

    /// All messages in the sink.
    pub fn messages(&self) -> Vec<LogMessage> {
        self.sink().messages.iter().cloned().collect()
    }

    /// Removes and returns all messages.
    pub fn take_messages(&self) -> Vec<LogMessage> {
        let mut s = self.sink();
        let n = s.messages.len() as u64;
        s.first_seq += n;
        s.messages.drain(..).collect()
    }
}

/// The logger as the variadic pointer type of the FMI headers; see the module documentation
/// for why this cast is sound on the supported ABIs.
fn logger_callback() -> fmi2CallbackLogger {
    fmi2_sys::variadic_logger(log_message)
}

/// Copies a C string the FMU passed; NULL becomes empty, invalid UTF-8 is replaced.
///
/// # Safety
/// `s` is NULL or points to a NUL-terminated string valid for the duration of the call.
unsafe fn c_string(s: *const c_char) -> String {
    if s.is_null() {
        return String::new();
    }
    // SAFETY: non-NULL and NUL-terminated by the caller's contract.
    unsafe { CStr::from_ptr(s) }.to_string_lossy().into_owned()
}

/// Un-escapes `%%` to `%`; every other character (including lone `%`) is kept.
pub fn unescape_percent(format: &str) -> String {
    let mut out = String::with_capacity(format.len());
    let mut chars = format.chars().peekable();
    while let Some(c) = chars.next() {
        out.push(c);
        if c == '%' && chars.peek() == Some(&'%') {
            chars.next();
        }
    }
    out
}

/// The logger the FMU calls (as a variadic function; module doc).
///
/// # Safety
/// `env` is the `componentEnvironment` of a live [`CallbackEnvironment`] (or NULL, then the
/// message is dropped); the strings are NULL or NUL-terminated. This is what a conforming FMU
/// passes.
unsafe extern "C" fn log_message(
    env: fmi2ComponentEnvironment,
    instance_name: fmi2String,
    status: fmi2Status,
    category: fmi2String,
    message: fmi2String,
) {
    // A panic must not unwind into C (it would abort the process); drop the message instead.
    let _ = std::panic::catch_unwind(|| {
        if env.is_null() {
            return;
        }
        // SAFETY: `env` is the environment pointer we handed out, and the instance keeps the
        // environment alive until after fmi2FreeInstance; only shared access is used.
        let env = unsafe { &*(env as *const CallbackEnvironment) };
        // SAFETY: the FMU passes NULL or NUL-terminated strings valid during the call.
        let (instance_name, category, format) = unsafe {
            (
                c_string(instance_name),
                c_string(category),
                c_string(message),
            )
        };
        env.push(LogMessage {
            instance_name,
            status: status.normalized(),
            category,
            message: unescape_percent(&format),
            fmi3: false,
        });
    });
}

/// The FMI 3.0 logger (`fmi3LogMessageCallback`): not variadic, and the message is plain text.
/// The instance environment is the same [`CallbackEnvironment`] pointer as FMI 2.0's
/// `componentEnvironment`; the instance name is the one set with
/// [`CallbackEnvironment::set_fmi3_instance_name`]. The status is read as a C `int`, as in
/// [`log_message`].
///
/// # Safety
/// As for [`log_message`].
pub(crate) unsafe extern "C" fn log_message_fmi3(
    env: *mut c_void,
    status: fmi3_sys::fmi3Status,
    category: *const c_char,
    message: *const c_char,
) {
    let _ = std::panic::catch_unwind(|| {
        if env.is_null() {
            return;
        }
        // SAFETY: as in `log_message`.
        let env = unsafe { &*(env as *const CallbackEnvironment) };
        // SAFETY: the FMU passes NULL or NUL-terminated strings valid during the call.
        let (category, message) = unsafe { (c_string(category), c_string(message)) };
        env.push(LogMessage {
            instance_name: env.fmi3_name.get().cloned().unwrap_or_default(),
            status: fmi2Status::from_raw(fmi3_sys::fmi3Status::from_raw(status.0).0),
            category,
            message,
            fmi3: true,
        });
    });
}

// Memory callbacks: calloc/free semantics on top of the Rust allocator. Each block has a
// 16-byte header holding its total size, so `free_memory` can rebuild the layout.
const HEADER: usize = 16;

/// `allocateMemory(nobj, size)`: zeroed memory for `nobj * size` bytes, aligned to 16, or NULL
/// on overflow or exhaustion. `nobj * size == 0` returns a unique non-NULL pointer. It has no
/// preconditions, hence a safe function (it coerces to the `unsafe` pointer type).
extern "C" fn allocate_memory(nobj: usize, size: usize) -> *mut c_void {
    let Some(total) = nobj.checked_mul(size).and_then(|n| n.checked_add(HEADER)) else {
        return std::ptr::null_mut();
    };
    let Ok(layout) = std::alloc::Layout::from_size_align(total, HEADER) else {
        return std::ptr::null_mut();
    };
    // SAFETY: the layout has non-zero size (at least HEADER).
    let base = unsafe { std::alloc::alloc_zeroed(layout) };
    if base.is_null() {
        return std::ptr::null_mut();
    }
    // SAFETY: the block is at least HEADER bytes and 16-aligned, so a usize fits at its start,
    // and base + HEADER is within (or one past) the block.
    unsafe {
        (base as *mut usize).write(total);
        base.add(HEADER) as *mut c_void
    }
}

/// `freeMemory(obj)`: frees a block from [`allocate_memory`]; NULL is ignored.
///
/// # Safety
/// `obj` is NULL or was returned by `allocate_memory` and not freed yet.
unsafe extern "C" fn free_memory(obj: *mut c_void) {
    if obj.is_null() {
        return;
    }
    // SAFETY: by the contract, obj - HEADER is the start of a block we allocated, whose first
    // word is its total size, and the layout is rebuilt exactly as allocated.
    unsafe {
        let base = (obj as *mut u8).sub(HEADER);
        let total = (base as *const usize).read();
        let layout = std::alloc::Layout::from_size_align_unchecked(total, HEADER);
        std::alloc::dealloc(base, layout);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unescapes_percent() {
        assert_eq!(unescape_percent("100%% done, %%%%"), "100% done, %%");
        assert_eq!(unescape_percent("%d and % alone%"), "%d and % alone%");
    }

    #[test]
    fn logger_collects_through_environment_pointer() {
        let env = CallbackEnvironment::new();
        // SAFETY: called as the FMU would (fixed arguments only), with valid strings.
        unsafe {
            log_message(
                env.environment_pointer(),
                c"inst".as_ptr(),
                fmi2Status(3),
                c"logError".as_ptr(),
                c"50%% off".as_ptr(),
            );
            log_message(
                env.environment_pointer(),
                std::ptr::null(),
                fmi2Status(42),
                std::ptr::null(),
                std::ptr::null(),
            );
        }
        let m = env.messages();
        assert_eq!(m[0].message, "50% off");
        assert_eq!(m[0].status, fmi2Status::fmi2Error);
        assert_eq!(m[1].status, fmi2Status::fmi2Fatal);
        assert_eq!(env.messages_since(1).len(), 1);
        assert_eq!(env.take_messages().len(), 2);
        assert_eq!(env.next_seq(), 2);
    }

    #[test]
    fn sink_is_bounded() {
        let env = CallbackEnvironment::new();
        for i in 0..LOG_CAPACITY + 5 {
            env.push(LogMessage {
                instance_name: String::new(),
                status: fmi2Status::fmi2OK,
                category: String::new(),
                message: i.to_string(),
                fmi3: false,
            });
        }
        let m = env.messages();
        assert_eq!(m.len(), LOG_CAPACITY);
        assert_eq!(m[0].message, "5");
        assert_eq!(env.next_seq(), (LOG_CAPACITY + 5) as u64);
        assert_eq!(env.messages_since(0).len(), LOG_CAPACITY);
        assert_eq!(env.messages_since(LOG_CAPACITY as u64 + 3).len(), 2);
    }

    #[test]
    fn allocator_roundtrip() {
        // SAFETY: use within bounds, free once.
        unsafe {
            let p = allocate_memory(3, 8) as *mut u64;
            assert!(!p.is_null());
            assert_eq!(*p.add(2), 0);
            *p.add(2) = 7;
            free_memory(p as *mut c_void);
            let z = allocate_memory(0, 8);
            assert!(!z.is_null());
            free_memory(z);
            assert!(allocate_memory(usize::MAX, 2).is_null());
        }
    }
}
