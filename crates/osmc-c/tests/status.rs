//! Status codes and the last message: a panic inside a call becomes `OSMC_STATUS_PANIC`
//! with its message, an error its code and message, a success leaves the message alone, and
//! every code has its header name.

use osmc_c::status::{Failure, guard};
use osmc_c::{OsmcStatus, osmc_last_error_message, osmc_status_name};
use osmc_core::OsmcError;
use std::ffi::{CStr, c_int};

fn last() -> String {
    // SAFETY: osmc_last_error_message returns a NUL-terminated string that stays valid
    // until the next failing call on this thread; it is copied at once.
    unsafe { CStr::from_ptr(osmc_last_error_message()) }
        .to_string_lossy()
        .into_owned()
}

#[test]
fn a_panic_becomes_a_code_and_a_message() {
    let s = guard(|| panic!("index 9 out of range"));
    assert_eq!(s, OsmcStatus::Panic);
    assert!(last().contains("index 9 out of range"), "{}", last());
    let s = guard(|| {
        Err(Failure::from(OsmcError::DimensionMismatch {
            what: "q".into(),
            expected: "7".into(),
            got: "6".into(),
        }))
    });
    assert_eq!(s, OsmcStatus::DimensionMismatch);
    assert_eq!(last(), "q: expected 7, got 6");
    // Success keeps the last message.
    assert_eq!(guard(|| Ok(())), OsmcStatus::Ok);
    assert_eq!(last(), "q: expected 7, got 6");
}

#[test]
fn every_status_has_its_header_name() {
    let header = include_str!("../include/osmc.h");
    for k in 0..10 {
        // SAFETY: osmc_status_name returns a static NUL-terminated string.
        let name = unsafe { CStr::from_ptr(osmc_status_name(k as c_int)) };
        let name = name.to_str().expect("ASCII");
        assert!(
            header.contains(&format!("{name} = {k},")),
            "{name} = {k} is not in the header"
        );
    }
    // SAFETY: as above.
    let c = unsafe { CStr::from_ptr(osmc_status_name(-3)) };
    assert_eq!(c, c"OSMC_STATUS_UNKNOWN");
    assert_eq!(OsmcStatus::File.name(), c"OSMC_STATUS_FILE");
}
