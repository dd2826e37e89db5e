//! C arguments as Rust values: strings, arrays, handles and out-pointers, each checked for
//! NULL (and strings for UTF-8) with a message naming the argument. These are the only
//! places that turn raw pointers into references; the exported functions' contracts (in the
//! header) say what the caller guarantees for a non-null pointer.

use crate::status::{CResult, Failure};
use std::ffi::{CStr, c_char};

/// The UTF-8 text of a NUL-terminated string.
///
/// # Safety
/// `ptr` is NULL or points to a NUL-terminated string that stays valid and unchanged
/// while the returned borrow lives.
pub unsafe fn text<'a>(ptr: *const c_char, what: &str) -> CResult<&'a str> {
    if ptr.is_null() {
        return Err(Failure::invalid(format!(
            "{what}: NULL where a string is needed"
        )));
    }
    // SAFETY: non-null, and the caller guarantees a NUL-terminated string outliving 'a.
    let c = unsafe { CStr::from_ptr(ptr) };
    c.to_str()
        .map_err(|e| Failure::invalid(format!("{what}: not UTF-8 ({e})")))
}

/// [`text`], with NULL meaning "not given".
///
/// # Safety
/// As for [`text`].
pub unsafe fn optional_text<'a>(ptr: *const c_char, what: &str) -> CResult<Option<&'a str>> {
    if ptr.is_null() {
        return Ok(None);
    }
    // SAFETY: the caller's guarantee, passed on.
    unsafe { text(ptr, what) }.map(Some)
}

/// `len` numbers at `ptr` (NULL is accepted for an empty array only).
///
/// # Safety
/// `ptr` is NULL or points to `len` initialised `f64` that stay valid and are not written
/// while the returned borrow lives.
pub unsafe fn numbers<'a>(ptr: *const f64, len: usize, what: &str) -> CResult<&'a [f64]> {
    if ptr.is_null() {
        return match len {
            0 => Ok(&[]),
            _ => Err(Failure::invalid(format!(
                "{what}: NULL with a length of {len}"
            ))),
        };
    }
    // SAFETY: non-null, and the caller guarantees `len` readable, initialised f64 for 'a.
    Ok(unsafe { std::slice::from_raw_parts(ptr, len) })
}

/// `len` writable numbers at `ptr`.
///
/// # Safety
/// `ptr` is NULL or points to `len` writable `f64` that nothing else reads or writes while
/// the returned borrow lives.
pub unsafe fn numbers_out<'a>(ptr: *mut f64, len: usize, what: &str) -> CResult<&'a mut [f64]> {
    if ptr.is_null() {
        return Err(Failure::invalid(format!(
            "{what}: NULL where an output array is needed"
        )));
    }
    // SAFETY: non-null, and the caller guarantees `len` writable f64, exclusively ours for 'a.
    Ok(unsafe { std::slice::from_raw_parts_mut(ptr, len) })
}

/// `len` integers at `ptr` (NULL is accepted for an empty array only).
///
/// # Safety
/// As for [`numbers`], for `i64`.
pub unsafe fn integers<'a>(ptr: *const i64, len: usize, what: &str) -> CResult<&'a [i64]> {
    if ptr.is_null() {
        return match len {
            0 => Ok(&[]),
            _ => Err(Failure::invalid(format!(
                "{what}: NULL with a length of {len}"
            ))),
        };
    }
    // SAFETY: non-null, and the caller guarantees `len` readable, initialised i64 for 'a.
    Ok(unsafe { std::slice::from_raw_parts(ptr, len) })
}

/// The object behind a handle.
///
/// # Safety
/// `ptr` is NULL or a handle this library created and has not freed, not used mutably
/// elsewhere while the returned borrow lives.
pub unsafe fn handle<'a, T>(ptr: *const T, what: &str) -> CResult<&'a T> {
    // SAFETY: the caller guarantees a live handle of this type (or NULL, refused here).
    unsafe { ptr.as_ref() }.ok_or_else(|| Failure::invalid(format!("{what}: NULL handle")))
}

/// The object behind a handle, for a call that changes it.
///
/// # Safety
/// `ptr` is NULL or a handle this library created and has not freed, used by no other
/// call (on any thread) while the returned borrow lives.
pub unsafe fn handle_mut<'a, T>(ptr: *mut T, what: &str) -> CResult<&'a mut T> {
    // SAFETY: the caller guarantees a live handle of this type used by this call alone.
    unsafe { ptr.as_mut() }.ok_or_else(|| Failure::invalid(format!("{what}: NULL handle")))
}

/// Checks an out-pointer for a new handle before any work is done.
pub fn check_out<T>(out: *mut *mut T, what: &str) -> CResult<()> {
    match out.is_null() {
        true => Err(Failure::invalid(format!(
            "{what}: NULL where the new handle is to be stored"
        ))),
        false => Ok(()),
    }
}

/// Hands a new object to C: boxed, its pointer stored in `*out`.
///
/// # Safety
/// `out` was accepted by [`check_out`] and points to writable storage for one pointer.
pub unsafe fn give<T>(out: *mut *mut T, value: T) {
    // SAFETY: `out` is non-null (check_out) and writable (the caller's guarantee).
    unsafe { out.write(Box::into_raw(Box::new(value))) }
}

/// Takes back and drops an object handed out by [`give`]; NULL does nothing.
///
/// # Safety
/// `ptr` is NULL or a pointer [`give`] stored, not freed before and not used afterwards.
pub unsafe fn take_back<T>(ptr: *mut T) {
    if !ptr.is_null() {
        // SAFETY: it came from Box::into_raw in `give` and is freed this once.
        let value = unsafe { Box::from_raw(ptr) };
        // A free returns nothing to report a panic through; none unwinds into C.
        let _ = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| drop(value)));
    }
}
