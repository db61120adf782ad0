//! Pointers from C, checked: input structs are read and output structs written unaligned (any
//! address works), context memory is checked for NULL, length and alignment, and a context is
//! recognised by the magic number its `*_init` wrote at offset 0.

use crate::status::NqStatus;
use core::ffi::c_void;
use core::mem::{align_of, size_of};

/// Read a `T` the caller passed by pointer (NULL refused, any alignment accepted).
///
/// # Safety
/// A non-NULL `p` must point to `size_of::<T>()` readable bytes. Every `T` read here is plain
/// data (numbers and arrays of numbers), valid for any bit pattern.
#[inline]
pub(crate) unsafe fn read_in<T: Copy>(p: *const T) -> Result<T, NqStatus> {
    if p.is_null() {
        return Err(NqStatus::NullPointer);
    }
    Ok(p.read_unaligned())
}

/// Write a `T` into the caller's memory (NULL refused, any alignment accepted).
///
/// # Safety
/// A non-NULL `p` must point to `size_of::<T>()` writable bytes.
#[inline]
pub(crate) unsafe fn write_out<T>(p: *mut T, v: T) -> Result<(), NqStatus> {
    if p.is_null() {
        return Err(NqStatus::NullPointer);
    }
    p.write_unaligned(v);
    Ok(())
}

/// Like [`write_out`] for an optional output: NULL means "not wanted".
///
/// # Safety
/// As [`write_out`].
#[inline]
pub(crate) unsafe fn write_opt<T>(p: *mut T, v: T) {
    if !p.is_null() {
        p.write_unaligned(v);
    }
}

/// A context type: its first field is a `u64` magic number (`#[repr(C)]`), written last by a
/// successful init and cleared when an init on the same memory fails.
pub(crate) trait Context {
    /// The magic number of this context type.
    const MAGIC: u64;
}

/// True when `p` is a multiple of `align` (a power of two, as every Rust alignment is).
pub(crate) fn is_aligned(p: *const c_void, align: usize) -> bool {
    (p as usize) & (align - 1) == 0
}

/// Check caller memory for a context of type `T`: not NULL, at least `size_of::<T>()` bytes,
/// aligned to `align_of::<T>()`.
pub(crate) fn check_memory<T>(mem: *mut c_void, len: usize) -> Result<*mut T, NqStatus> {
    if mem.is_null() {
        return Err(NqStatus::NullPointer);
    }
    if len < size_of::<T>() {
        return Err(NqStatus::BufferTooSmall);
    }
    if !is_aligned(mem, align_of::<T>()) {
        return Err(NqStatus::Misaligned);
    }
    Ok(mem.cast())
}

/// Mark checked memory as holding no context (after a failed init), so a stale context in it
/// cannot be stepped by mistake.
///
/// # Safety
/// `mem` passed [`check_memory`] for `T`.
pub(crate) unsafe fn invalidate<T: Context>(mem: *mut T) {
    mem.cast::<u64>().write(0);
}

/// The context behind `ctx`: not NULL, aligned, and carrying `T`'s magic number.
///
/// # Safety
/// A non-NULL, aligned `ctx` must point to at least 8 readable bytes; if they hold `T`'s magic,
/// to a `T` written by its init (the caller's promise: the memory given to a successful init).
pub(crate) unsafe fn context<'a, T: Context>(ctx: *mut c_void) -> Result<&'a mut T, NqStatus> {
    if ctx.is_null() {
        return Err(NqStatus::NullPointer);
    }
    if !is_aligned(ctx, align_of::<T>()) {
        return Err(NqStatus::Misaligned);
    }
    if ctx.cast::<u64>().read() != T::MAGIC {
        return Err(NqStatus::NotInitialised);
    }
    Ok(&mut *ctx.cast::<T>())
}

/// Copy `text` into a caller's `char` buffer of `len` bytes, NUL-terminated. A longer text is
/// truncated and reported as [`NqStatus::BufferTooSmall`] (the buffer still holds the prefix).
///
/// # Safety
/// A non-NULL `buf` must point to `len` writable bytes.
#[cfg(feature = "sim")]
pub(crate) unsafe fn copy_text(
    text: &[u8],
    buf: *mut core::ffi::c_char,
    len: usize,
) -> Result<(), NqStatus> {
    if buf.is_null() {
        return Err(NqStatus::NullPointer);
    }
    if len == 0 {
        return Err(NqStatus::BufferTooSmall);
    }
    let n = text.len().min(len - 1);
    core::ptr::copy_nonoverlapping(text.as_ptr(), buf.cast::<u8>(), n);
    buf.add(n).write(0);
    if n < text.len() {
        return Err(NqStatus::BufferTooSmall);
    }
    Ok(())
}

/// A NUL-terminated key from C as `&str` (NULL: `NULL_POINTER`; not UTF-8: `INVALID_CONFIG`).
///
/// # Safety
/// `p` must be NULL or a NUL-terminated string that outlives the returned `&str`.
pub(crate) unsafe fn read_key<'a>(p: *const core::ffi::c_char) -> Result<&'a str, NqStatus> {
    if p.is_null() {
        return Err(NqStatus::NullPointer);
    }
    core::ffi::CStr::from_ptr(p)
        .to_str()
        .map_err(|_| NqStatus::InvalidConfig)
}
