//! Status codes, their static texts, the thread-local last-error message, the version, and the
//! panic boundary shared by every export.

use std::cell::RefCell;
use std::ffi::c_char;
use std::panic::{catch_unwind, AssertUnwindSafe};

use crate::Error;

/// Result of every fallible call: `MAGPILE_OK` (0) or one of the `MAGPILE_*` codes. Codes are
/// only ever appended, never renumbered.
pub type magpile_status = i32;

/// Success.
pub const MAGPILE_OK: i32 = 0;
/// A required pointer argument (handle, output, buffer with non-zero capacity) was NULL.
pub const MAGPILE_NULL_POINTER: i32 = 1;
/// A value is NaN, infinite, out of range or inconsistent (the message names it).
pub const MAGPILE_INVALID_ARGUMENT: i32 = 2;
/// A particle would lie inside a wall, overlap the bottom, or lie outside the domain
/// (`MAGPILE_DOMAIN_DIAMETERS`).
pub const MAGPILE_OUTSIDE_BOX: i32 = 3;
/// A particle would overlap a particle already there.
pub const MAGPILE_OVERLAP: i32 = 4;
/// The simulation went numerically unstable; it refuses further steps.
pub const MAGPILE_UNSTABLE: i32 = 5;
/// An earlier call panicked inside this simulation; it refuses further steps.
pub const MAGPILE_POISONED: i32 = 6;
/// The caller's buffer is smaller than the needed length (which was written); nothing else was
/// written.
pub const MAGPILE_BUFFER_TOO_SMALL: i32 = 7;
/// An internal error (a Rust panic) was caught at the boundary. Please report it.
pub const MAGPILE_PANIC: i32 = 8;
/// No particle with the given id is in the system.
pub const MAGPILE_NOT_FOUND: i32 = 9;
/// Not enough data for the measurement (no surface yet, too few avalanches or samples, or
/// the analysis was not enabled); the message says which.
pub const MAGPILE_NO_DATA: i32 = 10;

/// Major version of this header (must agree with `magpile_version_number()` at run time).
pub const MAGPILE_VERSION_MAJOR: u32 = 0;
/// Minor version of this header.
pub const MAGPILE_VERSION_MINOR: u32 = 3;
/// Patch version of this header.
pub const MAGPILE_VERSION_PATCH: u32 = 0;
/// `MAJOR * 10000 + MINOR * 100 + PATCH` of this header.
pub const MAGPILE_VERSION_NUMBER: u32 = 300;

/// Errors of the FFI layer: the engine's plus the ABI's own.
pub(crate) enum FfiError {
    Engine(Error),
    Null(&'static str),
    BufferTooSmall { needed: usize, capacity: usize },
    NotFound(u64),
    Invalid(String),
    NoData(String),
}

impl From<Error> for FfiError {
    fn from(e: Error) -> Self {
        FfiError::Engine(e)
    }
}

impl FfiError {
    fn code(&self) -> magpile_status {
        match self {
            FfiError::Engine(e) => match e {
                Error::InvalidArgument(_) => MAGPILE_INVALID_ARGUMENT,
                Error::OutsideBox(_) => MAGPILE_OUTSIDE_BOX,
                Error::Overlap(_) => MAGPILE_OVERLAP,
                Error::Unstable(_) => MAGPILE_UNSTABLE,
                Error::Poisoned => MAGPILE_POISONED,
            },
            FfiError::Null(_) => MAGPILE_NULL_POINTER,
            FfiError::BufferTooSmall { .. } => MAGPILE_BUFFER_TOO_SMALL,
            FfiError::NotFound(_) => MAGPILE_NOT_FOUND,
            FfiError::Invalid(_) => MAGPILE_INVALID_ARGUMENT,
            FfiError::NoData(_) => MAGPILE_NO_DATA,
        }
    }

    fn message(&self) -> String {
        match self {
            FfiError::Engine(e) => e.to_string(),
            FfiError::Null(what) => format!("null pointer: {what} must not be NULL"),
            FfiError::BufferTooSmall { needed, capacity } => {
                format!("buffer too small: {needed} elements needed, capacity {capacity}")
            }
            FfiError::NotFound(id) => format!("no particle with id {id} is in the system"),
            FfiError::Invalid(m) => format!("invalid argument: {m}"),
            FfiError::NoData(m) => format!("not enough data: {m}"),
        }
    }
}

pub(crate) type FfiResult = Result<(), FfiError>;

thread_local! {
    static LAST_ERROR: RefCell<String> = const { RefCell::new(String::new()) };
}

fn set_last_error(message: String) {
    LAST_ERROR.with(|m| *m.borrow_mut() = message);
}

/// Runs `f` inside the panic boundary and turns its outcome into a status. `on_panic` runs
/// after a caught panic (used to poison the simulation).
pub(crate) fn guard(f: impl FnOnce() -> FfiResult, on_panic: impl FnOnce()) -> magpile_status {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(())) => MAGPILE_OK,
        Ok(Err(e)) => {
            set_last_error(e.message());
            e.code()
        }
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            // Poisoning must not itself unwind across the boundary.
            let _ = catch_unwind(AssertUnwindSafe(on_panic));
            set_last_error(format!("internal error (panic): {what}"));
            MAGPILE_PANIC
        }
    }
}

/// Writes `v` through `out`, or fails on NULL.
///
/// # Safety
/// `out` must be NULL or valid for a write of `T`.
pub(crate) unsafe fn write_out<T>(out: *mut T, name: &'static str, v: T) -> FfiResult {
    if out.is_null() {
        return Err(FfiError::Null(name));
    }
    // SAFETY: non-null and valid per the caller's contract.
    unsafe { out.write(v) };
    Ok(())
}

/// The bulk-query convention: always writes `len` to `*needed`; copies `fill`'s output only
/// when it fits; NULL buffer with capacity 0 is a size query.
///
/// # Safety
/// `buf` must be NULL or valid for `capacity` writes of `T`; `needed` NULL or valid.
pub(crate) unsafe fn write_buffer<T: Copy>(
    buf: *mut T,
    capacity: usize,
    needed: *mut usize,
    len: usize,
    fill: impl FnOnce(&mut [T]),
) -> FfiResult {
    // SAFETY: forwarded contract.
    unsafe { write_out(needed, "needed", len)? };
    if buf.is_null() {
        if capacity == 0 {
            return Ok(());
        }
        return Err(FfiError::Null("buffer (with non-zero capacity)"));
    }
    if capacity < len {
        return Err(FfiError::BufferTooSmall {
            needed: len,
            capacity,
        });
    }
    // SAFETY: buf is valid for `capacity >= len` elements per the caller's contract.
    let out = unsafe { std::slice::from_raw_parts_mut(buf, len) };
    fill(out);
    Ok(())
}

/// Largest `struct_size` accepted (bytes): a bound on what the library reads and writes, far
/// above any struct it will ever have.
pub(crate) const MAX_STRUCT_SIZE: usize = 1 << 16;

/// Checks a caller's struct size: at least the `uint64_t struct_size` field, a multiple of 8
/// (every struct of the ABI is a sequence of 8-byte fields and pairs of 4-byte ones, so such a
/// size never cuts a field in two) and at most [`MAX_STRUCT_SIZE`].
pub(crate) fn check_struct_size(name: &str, size: u64) -> Result<usize, FfiError> {
    if size < 8 || !size.is_multiple_of(8) || size > MAX_STRUCT_SIZE as u64 {
        return Err(FfiError::Invalid(format!(
            "{name}: struct_size (or size) {size} is not sizeof({name}) of any header: pass \
             sizeof({name}) (a multiple of 8, at least 8, at most {MAX_STRUCT_SIZE})"
        )));
    }
    Ok(size as usize)
}

/// Reads a caller's struct whose first field is `uint64_t struct_size`, of that many bytes,
/// as the ABI rule says: the bytes the caller has (up to this library's size) over `defaults`,
/// so a struct from an older, shorter header gets the defaults for the fields it lacks; a
/// longer struct (a newer header) is accepted only if its bytes beyond this library's size are
/// all zero (fields this library does not know, left unset). Nothing past `struct_size` is
/// read.
///
/// # Safety
/// `p` must be non-NULL and valid for reads of its own `struct_size` bytes; `T` must be a
/// `repr(C)` struct of integers and floats without padding whose first field is a `u64`.
pub(crate) unsafe fn read_sized<T: Copy>(
    p: *const T,
    name: &str,
    defaults: T,
) -> Result<T, FfiError> {
    // SAFETY: every struct of the ABI starts with its 8-byte size.
    let declared = unsafe { p.cast::<u64>().read_unaligned() };
    let size = check_struct_size(name, declared)?;
    let ours = std::mem::size_of::<T>();
    let mut out = defaults;
    // SAFETY: the caller's struct holds `size` bytes; `out` holds `ours`; T accepts any bits.
    unsafe {
        std::ptr::copy_nonoverlapping(
            p.cast::<u8>(),
            (&mut out as *mut T).cast::<u8>(),
            size.min(ours),
        );
    }
    if size > ours {
        // SAFETY: as above, the caller's struct holds `size` bytes.
        let tail = unsafe { std::slice::from_raw_parts(p.cast::<u8>().add(ours), size - ours) };
        if let Some(k) = tail.iter().position(|&b| b != 0) {
            return Err(FfiError::Invalid(format!(
                "{name}.struct_size is {size}, this library knows its first {ours} bytes: the \
                 bytes beyond them (fields of a newer header) must be zero, byte {} is not; use \
                 a library as new as the header",
                ours + k
            )));
        }
    }
    // The caller's own size is kept: it is what `struct_size` said.
    Ok(out)
}

/// Writes `value` into a caller's struct of `size` bytes: the first `min(size, ours)` bytes
/// of `value`, zeros beyond this library's size (fields of a newer header: unset), and, if
/// `with_size_field`, `size` into the first 8 bytes (`struct_size`).
///
/// # Safety
/// `p` NULL or valid for `size` bytes of writes; `T` as in [`read_sized`].
pub(crate) unsafe fn write_sized<T: Copy>(
    p: *mut T,
    size: usize,
    name: &'static str,
    value: T,
    with_size_field: bool,
) -> FfiResult {
    if p.is_null() {
        return Err(FfiError::Null(name));
    }
    let size = check_struct_size(name, size as u64)?;
    let ours = std::mem::size_of::<T>();
    // SAFETY: `p` is valid for `size` bytes; `value` holds `ours`.
    unsafe {
        std::ptr::copy_nonoverlapping(
            (&value as *const T).cast::<u8>(),
            p.cast::<u8>(),
            size.min(ours),
        );
        if size > ours {
            std::ptr::write_bytes(p.cast::<u8>().add(ours), 0, size - ours);
        }
        if with_size_field {
            p.cast::<u64>().write_unaligned(size as u64);
        }
    }
    Ok(())
}

/// Static English text of a status code (never NULL; unknown codes get a generic text).
#[unsafe(no_mangle)]
pub extern "C" fn magpile_status_string(status: magpile_status) -> *const c_char {
    let s: &'static [u8] = match status {
        MAGPILE_OK => b"ok\0",
        MAGPILE_NULL_POINTER => b"null pointer\0",
        MAGPILE_INVALID_ARGUMENT => b"invalid argument\0",
        MAGPILE_OUTSIDE_BOX => b"particle outside the box\0",
        MAGPILE_OVERLAP => b"particles overlap\0",
        MAGPILE_UNSTABLE => b"numerically unstable\0",
        MAGPILE_POISONED => b"simulation poisoned by an earlier internal error\0",
        MAGPILE_BUFFER_TOO_SMALL => b"buffer too small\0",
        MAGPILE_PANIC => b"internal error (panic)\0",
        MAGPILE_NOT_FOUND => b"not found\0",
        MAGPILE_NO_DATA => b"not enough data\0",
        _ => b"unknown status code\0",
    };
    s.as_ptr().cast()
}

/// Copies the message of the last failed call on this thread into `buf` (at most
/// `capacity - 1` bytes of UTF-8, always NUL-terminated when `capacity > 0`) and returns the
/// message's full length in bytes (without the NUL), so a caller can size a buffer with
/// `magpile_last_error(NULL, 0)`. Empty if nothing failed yet. Works even when create failed.
///
/// # Safety
/// `buf` must be NULL or valid for `capacity` bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn magpile_last_error(buf: *mut c_char, capacity: usize) -> usize {
    catch_unwind(|| {
        LAST_ERROR.with(|m| {
            let m = m.borrow();
            let bytes = m.as_bytes();
            if !buf.is_null() && capacity > 0 {
                // Cut at a character boundary so the copy stays valid UTF-8.
                let mut n = bytes.len().min(capacity - 1);
                while n > 0 && !m.is_char_boundary(n) {
                    n -= 1;
                }
                // SAFETY: buf is valid for capacity > n bytes.
                unsafe {
                    std::ptr::copy_nonoverlapping(bytes.as_ptr(), buf.cast::<u8>(), n);
                    buf.add(n).write(0);
                }
            }
            bytes.len()
        })
    })
    .unwrap_or(0)
}

/// Version of the library as `"MAJOR.MINOR.PATCH"` (static, never NULL).
#[unsafe(no_mangle)]
pub extern "C" fn magpile_version() -> *const c_char {
    concat!(env!("CARGO_PKG_VERSION"), "\0").as_ptr().cast()
}

/// Version of the library as `MAJOR * 10000 + MINOR * 100 + PATCH`; compare with
/// `MAGPILE_VERSION_NUMBER` to check that header and library agree.
#[unsafe(no_mangle)]
pub extern "C" fn magpile_version_number() -> u32 {
    let v = |s: &str| s.parse::<u32>().unwrap_or(0);
    v(env!("CARGO_PKG_VERSION_MAJOR")) * 10_000
        + v(env!("CARGO_PKG_VERSION_MINOR")) * 100
        + v(env!("CARGO_PKG_VERSION_PATCH"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_version_macros_agree_with_cargo() {
        assert_eq!(magpile_version_number(), MAGPILE_VERSION_NUMBER);
        assert_eq!(
            MAGPILE_VERSION_NUMBER,
            MAGPILE_VERSION_MAJOR * 10_000 + MAGPILE_VERSION_MINOR * 100 + MAGPILE_VERSION_PATCH
        );
    }

    #[test]
    fn panics_become_a_status_and_a_message() {
        let mut poisoned = false;
        let s = guard(|| panic!("boom"), || poisoned = true);
        assert_eq!(s, MAGPILE_PANIC);
        assert!(poisoned);
        let mut buf = [0 as c_char; 64];
        let n = unsafe { magpile_last_error(buf.as_mut_ptr(), buf.len()) };
        let msg = unsafe { std::ffi::CStr::from_ptr(buf.as_ptr()) };
        assert_eq!(n, msg.to_bytes().len());
        assert!(msg.to_str().unwrap().contains("boom"));
    }
}
