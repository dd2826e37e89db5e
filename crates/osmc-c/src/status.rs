//! What a call returns to C: a status code, and the message of the last failure on the
//! calling thread. Every exported function runs its body through [`guard`], so an error
//! becomes a code plus a message and a panic never unwinds into the caller's frames (that
//! would be undefined behaviour across `extern "C"`).

use osmc_core::OsmcError;
use std::cell::RefCell;
use std::ffi::{CStr, CString, c_char, c_int};
use std::panic::{AssertUnwindSafe, catch_unwind};

/// The outcome of a call. `OSMC_STATUS_OK` is 0; every other value comes with a message
/// (`osmc_last_error_message`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OsmcStatus {
    /// Success.
    Ok = 0,
    /// A null pointer where a value is needed, a string that is not UTF-8, a value out of
    /// its range, an unknown task axis, parameters that do not parse or fit the controller.
    InvalidArgument = 1,
    /// An array of the wrong length; the message has the expected and the given length.
    DimensionMismatch = 2,
    /// A NaN or infinite number; the message names the array and the index.
    NonFinite = 3,
    /// A name that is not one of the known ones (controller, coordinates); the message
    /// lists the known names.
    UnknownName = 4,
    /// A file that cannot be read, or whose content (URDF, weights) is malformed; the
    /// message names the file.
    File = 5,
    /// A matrix that must be inverted is singular or not positive definite at this state.
    Numerical = 6,
    /// A trained model made for another robot or task than the one it is used with.
    ModelMismatch = 7,
    /// A panic inside the library, caught at the boundary: a bug. A controller that
    /// panicked refuses further steps with this code.
    Panic = 8,
    /// Any other failure (the message says what).
    Other = 9,
}

impl OsmcStatus {
    /// The code of a core error: its variant decides, the message carries the numbers.
    pub fn of(err: &OsmcError) -> Self {
        match err {
            OsmcError::DimensionMismatch { .. } => OsmcStatus::DimensionMismatch,
            OsmcError::NonFinite { .. } => OsmcStatus::NonFinite,
            OsmcError::UnknownName { .. } => OsmcStatus::UnknownName,
            OsmcError::Io { .. } | OsmcError::Urdf { .. } | OsmcError::Weights { .. } => {
                OsmcStatus::File
            }
            OsmcError::Singular { .. }
            | OsmcError::NotPositiveDefinite { .. }
            | OsmcError::NotConverged { .. } => OsmcStatus::Numerical,
            OsmcError::ModelMismatch { .. } => OsmcStatus::ModelMismatch,
            OsmcError::InvalidParameter { .. }
            | OsmcError::DofOutOfRange { .. }
            | OsmcError::InvalidTask { .. }
            | OsmcError::Missing { .. } => OsmcStatus::InvalidArgument,
            // `OsmcError` is non-exhaustive; sampling and interruption never reach this API.
            _ => OsmcStatus::Other,
        }
    }

    /// The constant's name as the header spells it.
    pub fn name(self) -> &'static CStr {
        match self {
            OsmcStatus::Ok => c"OSMC_STATUS_OK",
            OsmcStatus::InvalidArgument => c"OSMC_STATUS_INVALID_ARGUMENT",
            OsmcStatus::DimensionMismatch => c"OSMC_STATUS_DIMENSION_MISMATCH",
            OsmcStatus::NonFinite => c"OSMC_STATUS_NON_FINITE",
            OsmcStatus::UnknownName => c"OSMC_STATUS_UNKNOWN_NAME",
            OsmcStatus::File => c"OSMC_STATUS_FILE",
            OsmcStatus::Numerical => c"OSMC_STATUS_NUMERICAL",
            OsmcStatus::ModelMismatch => c"OSMC_STATUS_MODEL_MISMATCH",
            OsmcStatus::Panic => c"OSMC_STATUS_PANIC",
            OsmcStatus::Other => c"OSMC_STATUS_OTHER",
        }
    }
}

/// Every code, in the order of their values (private: cbindgen would export it).
const STATUSES: [OsmcStatus; 10] = [
    OsmcStatus::Ok,
    OsmcStatus::InvalidArgument,
    OsmcStatus::DimensionMismatch,
    OsmcStatus::NonFinite,
    OsmcStatus::UnknownName,
    OsmcStatus::File,
    OsmcStatus::Numerical,
    OsmcStatus::ModelMismatch,
    OsmcStatus::Panic,
    OsmcStatus::Other,
];

/// A failure on its way to C: the code and the message.
#[derive(Debug, Clone, PartialEq)]
pub struct Failure {
    /// The code returned.
    pub status: OsmcStatus,
    /// The message `osmc_last_error_message` returns.
    pub message: String,
}

impl Failure {
    /// A failure of the caller's arguments, found by this crate before the core was called.
    pub fn invalid(message: impl Into<String>) -> Self {
        Failure {
            status: OsmcStatus::InvalidArgument,
            message: message.into(),
        }
    }

    /// An array of the wrong length.
    pub fn dimension(what: &str, expected: usize, got: usize) -> Self {
        Failure {
            status: OsmcStatus::DimensionMismatch,
            message: format!("{what}: expected {expected}, got {got}"),
        }
    }
}

impl From<OsmcError> for Failure {
    fn from(err: OsmcError) -> Self {
        Failure {
            status: OsmcStatus::of(&err),
            message: err.to_string(),
        }
    }
}

/// What the exported functions' bodies return.
pub type CResult<T = ()> = Result<T, Failure>;

thread_local! {
    // Set only by a failing call (the success path touches nothing here, so a step neither
    // allocates nor locks); read by `osmc_last_error_message`.
    static LAST_ERROR: RefCell<Option<CString>> = const { RefCell::new(None) };
}

fn remember(message: &str) {
    // An interior NUL (from a file name, say) would end the C string early: shown as U+2400.
    let text = CString::new(message.replace('\0', "\u{2400}")).unwrap_or_default();
    let _ = LAST_ERROR.try_with(|slot| *slot.borrow_mut() = Some(text));
}

/// Runs the body of an exported function: its result as a status, the message of a failure
/// kept for [`osmc_last_error_message`], and a panic caught and reported as
/// [`OsmcStatus::Panic`] with its message.
pub fn guard(body: impl FnOnce() -> CResult) -> OsmcStatus {
    match catch_unwind(AssertUnwindSafe(body)) {
        Ok(Ok(())) => OsmcStatus::Ok,
        Ok(Err(failure)) => {
            remember(&failure.message);
            failure.status
        }
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| (*s).to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "a panic without a message".into());
            remember(&format!(
                "internal error (panic caught at the C boundary): {what}"
            ));
            OsmcStatus::Panic
        }
    }
}

/// The message of the last failed call on this thread (`""` if none failed yet).
///
/// The string belongs to the library: do not free it. It stays valid until the next failing
/// call on the same thread (a successful call leaves it as it is), so copy it if you keep it.
/// Never NULL.
#[unsafe(no_mangle)]
pub extern "C" fn osmc_last_error_message() -> *const c_char {
    static EMPTY: &[u8] = b"\0";
    LAST_ERROR
        .try_with(|slot| match &*slot.borrow() {
            // The CString's buffer lives in the thread-local until the next failure replaces it.
            Some(text) => text.as_ptr(),
            None => EMPTY.as_ptr().cast(),
        })
        .unwrap_or(EMPTY.as_ptr().cast())
}

/// The name of a status code (`"OSMC_STATUS_FILE"`, …) as a static string; a value that is
/// no code gives `"OSMC_STATUS_UNKNOWN"`. Never NULL. (It takes an `int` so that any value
/// a C caller holds is safe to pass.)
#[unsafe(no_mangle)]
pub extern "C" fn osmc_status_name(status: c_int) -> *const c_char {
    STATUSES
        .iter()
        .find(|s| **s as c_int == status)
        .map_or(c"OSMC_STATUS_UNKNOWN", |s| s.name())
        .as_ptr()
}
