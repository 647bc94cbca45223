//! Raw C arguments to safe references, with the checks the standard leaves to the FMU: NULL
//! pointers (allowed only for empty arrays), alignment, and lengths that cannot be real.

use super::failure::Failure;
use std::ffi::{c_char, CStr};

fn check<T>(ptr: *const T, n: usize, what: &str) -> Result<(), Failure> {
    if ptr.is_null() {
        return Err(Failure::error(format!(
            "{what} is NULL (with {n} elements)"
        )));
    }
    if (ptr as usize) % std::mem::align_of::<T>() != 0 {
        return Err(Failure::error(format!("{what} is not aligned")));
    }
    if n.checked_mul(std::mem::size_of::<T>().max(1))
        .is_none_or(|bytes| bytes > isize::MAX as usize)
    {
        return Err(Failure::error(format!("{what} cannot hold {n} elements")));
    }
    Ok(())
}

/// An input array of `n` elements; NULL is fine when `n == 0`.
///
/// # Safety
/// When not NULL, `ptr` must point to `n` readable elements that outlive `'a`.
pub unsafe fn slice<'a, T>(ptr: *const T, n: usize, what: &str) -> Result<&'a [T], Failure> {
    if n == 0 {
        return Ok(&[]);
    }
    check(ptr, n, what)?;
    // SAFETY: non-NULL, aligned, and the caller promises n readable elements.
    Ok(unsafe { std::slice::from_raw_parts(ptr, n) })
}

/// An output array of `n` elements; NULL is fine when `n == 0`.
///
/// # Safety
/// When not NULL, `ptr` must point to `n` writable elements that outlive `'a`, not aliased.
pub unsafe fn slice_mut<'a, T>(ptr: *mut T, n: usize, what: &str) -> Result<&'a mut [T], Failure> {
    if n == 0 {
        return Ok(&mut []);
    }
    check(ptr, n, what)?;
    // SAFETY: as for `slice`, and the caller promises exclusive access.
    Ok(unsafe { std::slice::from_raw_parts_mut(ptr, n) })
}

/// A single output value.
///
/// # Safety
/// When not NULL, `ptr` must point to a writable `T`.
pub unsafe fn out<'a, T>(ptr: *mut T, what: &str) -> Result<&'a mut T, Failure> {
    check(ptr, 1, what)?;
    // SAFETY: non-NULL and aligned; the caller promises it is writable.
    Ok(unsafe { &mut *ptr })
}

/// A C string argument.
///
/// # Safety
/// When not NULL, `ptr` must point to a NUL-terminated string that outlives `'a`.
pub unsafe fn c_str<'a>(ptr: *const c_char, what: &str) -> Result<&'a CStr, Failure> {
    if ptr.is_null() {
        return Err(Failure::error(format!("{what} is NULL")));
    }
    // SAFETY: the caller promises a NUL-terminated string.
    Ok(unsafe { CStr::from_ptr(ptr) })
}

/// A C string as UTF-8.
///
/// # Safety
/// As for [`c_str`].
pub unsafe fn utf8<'a>(ptr: *const c_char, what: &str) -> Result<&'a str, Failure> {
    // SAFETY: forwarded.
    let s = unsafe { c_str(ptr, what)? };
    s.to_str()
        .map_err(|_| Failure::error(format!("{what} is not UTF-8")))
}
