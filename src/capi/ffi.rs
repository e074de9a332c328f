//! Every raw-pointer operation of the C API lives here: creating, checking and freeing
//! handles, reading C strings and caller arrays, writing out-params, calling the caller's
//! progress callback, and the panic boundary.
//!
//! Handle safety: each handle is a heap [`Handle`] whose first field is a per-type tag, and
//! every live handle's address is kept in a registry together with that tag. A pointer is
//! dereferenced only after the registry confirms it is a live handle of the expected type,
//! so NULL, freed (double free, use after free) and wrong-type pointers are reported as
//! statuses instead of being dereferenced. (A freed address that the allocator reuses for
//! a new handle of the same type cannot be told apart; that is the caller's bug.)

use super::status::dracostem_status;
use crate::Error;
use std::collections::BTreeMap;
use std::ffi::{CStr, CString, c_char, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::{Mutex, MutexGuard};

/// Tag written into a handle when it is freed.
const FREED_TAG: u64 = 0xDEAD_F8EE_DEAD_F8EE;

/// Addresses of the live handles and their type tags.
static LIVE_HANDLES: Mutex<BTreeMap<usize, u64>> = Mutex::new(BTreeMap::new());

fn live_handles() -> MutexGuard<'static, BTreeMap<usize, u64>> {
    LIVE_HANDLES.lock().unwrap_or_else(|p| p.into_inner())
}

/// Binds an opaque C type to the Rust value its handle owns.
pub(crate) trait HandleType {
    /// The value owned by the handle.
    type Inner;
    /// A per-type tag stored at the start of the handle.
    const TAG: u64;
    /// The C type name, for messages.
    const NAME: &'static str;
}

/// The heap block behind every C handle. `repr(C)` keeps the tag first.
#[repr(C)]
pub(crate) struct Handle<T> {
    tag: u64,
    last_error: Mutex<CString>,
    /// The owned value.
    pub value: T,
}

impl<T> Handle<T> {
    /// The last error message; the pointer stays valid until the next failing call on this
    /// handle or until it is freed.
    pub fn last_error_ptr(&self) -> *const c_char {
        self.last_error
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .as_ptr()
    }
}

/// Converts `message` to a C string, replacing interior NUL bytes.
pub(crate) fn to_cstring(message: &str) -> CString {
    CString::new(message.replace('\0', "\\0")).unwrap_or_default()
}

/// A failed call: its status and the message stored in the call's handles.
#[derive(Debug)]
pub(crate) struct Failure {
    /// The status returned to C.
    pub status: dracostem_status,
    /// The message with context.
    pub message: String,
}

impl Failure {
    /// A failure with `status` and `message`.
    pub fn new(status: dracostem_status, message: impl Into<String>) -> Self {
        Failure {
            status,
            message: message.into(),
        }
    }

    /// An invalid-argument failure.
    pub fn invalid(message: impl Into<String>) -> Self {
        Failure::new(dracostem_status::InvalidArgument, message)
    }
}

impl From<Error> for Failure {
    fn from(e: Error) -> Self {
        Failure::new(dracostem_status::from(e.kind), e.message)
    }
}

/// Result of the body of an exported function.
pub(crate) type CallResult<T> = std::result::Result<T, Failure>;

/// The handles a call reports its error to (its subject and its options).
#[derive(Default)]
pub(crate) struct ErrorSinks<'a> {
    sinks: Vec<&'a Mutex<CString>>,
}

impl<'a> ErrorSinks<'a> {
    /// Reports errors of this call to `handle` too, and returns its value.
    pub fn subject<T>(&mut self, handle: &'a Handle<T>) -> &'a T {
        self.sinks.push(&handle.last_error);
        &handle.value
    }

    /// Reports errors of this call to `handle` too, and returns its value mutably.
    pub fn subject_mut<T>(&mut self, handle: &'a mut Handle<T>) -> &'a mut T {
        self.sinks.push(&handle.last_error);
        &mut handle.value
    }

    /// Like [`ErrorSinks::subject`] for an optional handle.
    pub fn optional<T>(&mut self, handle: Option<&'a Handle<T>>) -> Option<&'a T> {
        handle.map(|h| self.subject(h))
    }

    fn store(&self, message: &str) {
        for sink in &self.sinks {
            *sink.lock().unwrap_or_else(|p| p.into_inner()) = to_cstring(message);
        }
    }
}

/// The panic boundary of every exported function: runs `body`, turns an error into its
/// status (storing the message in the call's error sinks) and a panic into
/// [`dracostem_status::Panic`].
pub(crate) fn call<'a, F>(function: &str, body: F) -> dracostem_status
where
    F: FnOnce(&mut ErrorSinks<'a>) -> CallResult<()>,
{
    let mut sinks = ErrorSinks::default();
    let outcome = catch_unwind(AssertUnwindSafe(|| body(&mut sinks)));
    match outcome {
        Ok(Ok(())) => dracostem_status::Ok,
        Ok(Err(failure)) => {
            sinks.store(&format!("{function}: {}", failure.message));
            failure.status
        }
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".to_string());
            sinks.store(&format!("{function}: internal error (panic): {what}"));
            dracostem_status::Panic
        }
    }
}

/// Runs `body` behind the panic boundary for functions that return a value instead of a
/// status; returns `fallback` on panic.
pub(crate) fn call_or<T, F: FnOnce() -> T>(fallback: T, body: F) -> T {
    catch_unwind(AssertUnwindSafe(body)).unwrap_or(fallback)
}

/// Moves `value` into a new handle and registers it.
pub(crate) fn new_handle<H: HandleType>(value: H::Inner) -> *mut H {
    let boxed = Box::new(Handle {
        tag: H::TAG,
        last_error: Mutex::new(CString::default()),
        value,
    });
    let raw = Box::into_raw(boxed);
    live_handles().insert(raw as usize, H::TAG);
    raw.cast::<H>()
}

fn check_live<H: HandleType>(ptr: *const H, what: &str) -> CallResult<()> {
    if ptr.is_null() {
        return Err(Failure::new(
            dracostem_status::NullArgument,
            format!("argument `{what}` is NULL"),
        ));
    }
    match live_handles().get(&(ptr as usize)) {
        Some(&tag) if tag == H::TAG => Ok(()),
        Some(_) => Err(Failure::new(
            dracostem_status::InvalidHandle,
            format!(
                "argument `{what}` is a handle of another type, not a {}",
                H::NAME
            ),
        )),
        None => Err(Failure::new(
            dracostem_status::InvalidHandle,
            format!(
                "argument `{what}` is not a live {} (freed, or never created by dracostem)",
                H::NAME
            ),
        )),
    }
}

/// Borrows the handle behind `ptr` after checking it is a live handle of type `H`.
pub(crate) fn handle_ref<'a, H: HandleType>(
    ptr: *const H,
    what: &str,
) -> CallResult<&'a Handle<H::Inner>> {
    check_live(ptr, what)?;
    // SAFETY: the registry says `ptr` came from `new_handle::<H>` and is not freed yet.
    let handle = unsafe { &*ptr.cast::<Handle<H::Inner>>() };
    debug_assert_eq!(handle.tag, H::TAG);
    Ok(handle)
}

/// Mutably borrows the handle behind `ptr` after checking it (the caller must not use the
/// same handle from two threads at once, as documented in the header).
pub(crate) fn handle_mut<'a, H: HandleType>(
    ptr: *mut H,
    what: &str,
) -> CallResult<&'a mut Handle<H::Inner>> {
    check_live(ptr, what)?;
    // SAFETY: as in `handle_ref`; exclusive use is the caller's documented obligation.
    let handle = unsafe { &mut *ptr.cast::<Handle<H::Inner>>() };
    Ok(handle)
}

/// Like [`handle_ref`] but NULL is allowed (optional handles such as options).
pub(crate) fn optional_handle<'a, H: HandleType>(
    ptr: *const H,
    what: &str,
) -> CallResult<Option<&'a Handle<H::Inner>>> {
    if ptr.is_null() {
        Ok(None)
    } else {
        handle_ref(ptr, what).map(Some)
    }
}

/// Frees the handle behind `ptr`: NULL is a no-op; a freed or wrong-type pointer is
/// reported and left alone.
pub(crate) fn free_handle<H: HandleType>(ptr: *mut H) -> dracostem_status {
    call_or(dracostem_status::Panic, || {
        if ptr.is_null() {
            return dracostem_status::Ok;
        }
        {
            let mut live = live_handles();
            match live.get(&(ptr as usize)) {
                Some(&tag) if tag == H::TAG => {
                    live.remove(&(ptr as usize));
                }
                _ => return dracostem_status::InvalidHandle,
            }
        }
        // SAFETY: the registry held `ptr` as a live `H` handle and we just removed it, so
        // no other free can reach it.
        let mut boxed = unsafe { Box::from_raw(ptr.cast::<Handle<H::Inner>>()) };
        boxed.tag = FREED_TAG;
        drop(boxed);
        dracostem_status::Ok
    })
}

/// Reads the NUL-terminated UTF-8 string `ptr` (argument `what`).
pub(crate) fn c_str<'a>(ptr: *const c_char, what: &str) -> CallResult<&'a str> {
    if ptr.is_null() {
        return Err(Failure::new(
            dracostem_status::NullArgument,
            format!("argument `{what}` is NULL"),
        ));
    }
    // SAFETY: the caller passes a NUL-terminated string, as documented.
    let bytes = unsafe { CStr::from_ptr(ptr) };
    bytes
        .to_str()
        .map_err(|_| Failure::invalid(format!("argument `{what}` is not valid UTF-8")))
}

/// Borrows the caller's array `ptr[0..len]` (argument `what`). NULL is allowed when `len`
/// is 0.
pub(crate) fn c_slice<'a, T>(ptr: *const T, len: usize, what: &str) -> CallResult<&'a [T]> {
    if len == 0 {
        return Ok(&[]);
    }
    if ptr.is_null() {
        return Err(Failure::new(
            dracostem_status::NullArgument,
            format!("argument `{what}` is NULL but its length is {len}"),
        ));
    }
    if !ptr.is_aligned() {
        return Err(Failure::invalid(format!(
            "argument `{what}` is not aligned for its element type"
        )));
    }
    let bytes = len.checked_mul(std::mem::size_of::<T>());
    if bytes.is_none_or(|b| b > isize::MAX as usize) {
        return Err(Failure::new(
            dracostem_status::TooLarge,
            format!("argument `{what}`: {len} elements overflow the address space"),
        ));
    }
    // SAFETY: the caller passes `len` readable elements, as documented.
    Ok(unsafe { std::slice::from_raw_parts(ptr, len) })
}

/// A checked out-param: verified non-NULL before the work, written only on success.
pub(crate) struct Out<T> {
    ptr: *mut T,
}

impl<T> Out<T> {
    /// Checks that out-param `what` is not NULL.
    pub fn new(ptr: *mut T, what: &str) -> CallResult<Self> {
        if ptr.is_null() {
            Err(Failure::new(
                dracostem_status::NullArgument,
                format!("out-param `{what}` is NULL"),
            ))
        } else {
            Ok(Out { ptr })
        }
    }

    /// Writes the result.
    pub fn write(self, value: T) {
        // SAFETY: non-NULL checked in `new`; the caller passes writable storage.
        unsafe { self.ptr.write(value) }
    }
}

/// Writes a borrowed view: the start of `data` to `*ptr` and `items` (the number of
/// elements, each `data.len() / items` values wide) to `*count`.
pub(crate) fn view<T>(
    data: &[T],
    items: usize,
    ptr: *mut *const T,
    count: *mut usize,
) -> CallResult<()> {
    let ptr = Out::new(ptr, "data")?;
    let count = Out::new(count, "count")?;
    ptr.write(data.as_ptr());
    count.write(items);
    Ok(())
}

/// An optional out-param (NULL means "not wanted").
#[allow(dead_code)] // used by the tissue queries
pub(crate) fn write_optional<T>(ptr: *mut T, value: T) {
    if !ptr.is_null() {
        // SAFETY: non-NULL; the caller passes writable storage.
        unsafe { ptr.write(value) }
    }
}

/// Copies `data` into the caller's buffer `buffer[0..capacity]`; `needed` (if not NULL)
/// receives the element count. NULL `buffer` with capacity 0 is a size query.
#[allow(dead_code)] // used by the tissue queries
pub(crate) fn copy_to_caller<T: Copy>(
    data: &[T],
    buffer: *mut T,
    capacity: usize,
    needed: *mut usize,
    what: &str,
) -> CallResult<()> {
    if buffer.is_null() && capacity != 0 {
        return Err(Failure::new(
            dracostem_status::NullArgument,
            format!("argument `{what}` is NULL but its capacity is {capacity}"),
        ));
    }
    write_optional(needed, data.len());
    if buffer.is_null() {
        return Ok(());
    }
    if capacity < data.len() {
        return Err(Failure::new(
            dracostem_status::BufferTooSmall,
            format!(
                "buffer `{what}` holds {capacity} elements but {} are needed",
                data.len()
            ),
        ));
    }
    // SAFETY: `buffer` has room for `capacity >= data.len()` elements, as documented.
    unsafe { std::ptr::copy_nonoverlapping(data.as_ptr(), buffer, data.len()) };
    Ok(())
}

/// The C progress callback type without its NULL case (see `dracostem_progress_fn`).
pub(crate) type ProgressCallback =
    unsafe extern "C" fn(step: *const c_char, fraction: f64, userdata: *mut c_void) -> i32;

/// Calls the caller's progress `callback` with `step`, `fraction` and `userdata`; `true`
/// when it returns non-zero (continue). The caller serializes the calls.
pub(crate) fn call_progress(
    callback: ProgressCallback,
    step: &CStr,
    fraction: f64,
    userdata: *mut c_void,
) -> bool {
    // SAFETY: the caller registered a valid function (its documented obligation); `step`
    // is NUL-terminated and outlives the call; `userdata` is passed back untouched.
    unsafe { callback(step.as_ptr(), fraction, userdata) != 0 }
}

/// The last-error message of handle `ptr`, or a static message when `ptr` is not a live
/// handle of type `H`. Never NULL.
pub(crate) fn last_error<H: HandleType>(ptr: *const H) -> *const c_char {
    call_or(
        c"internal error (caught panic)".as_ptr(),
        || match handle_ref(ptr, "handle") {
            Ok(handle) => handle.last_error_ptr(),
            Err(_) if ptr.is_null() => c"NULL handle".as_ptr(),
            Err(_) => {
                c"invalid handle (freed, of another type, or not created by dracostem)".as_ptr()
            }
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Probe {
        _private: [u8; 0],
    }
    impl HandleType for Probe {
        type Inner = u32;
        const TAG: u64 = 0x5052_4f42_4531;
        const NAME: &'static str = "probe";
    }

    #[test]
    fn a_panic_becomes_the_panic_status_with_its_message() {
        let probe = new_handle::<Probe>(7);
        let status = call("probe_fn", |sinks| {
            let value = sinks.subject(handle_ref(probe, "probe")?);
            if *value == 7 {
                panic!("boom at label 7");
            }
            Ok(())
        });
        assert_eq!(status, dracostem_status::Panic);
        // SAFETY: the message pointer is a valid C string owned by the live handle.
        let message = unsafe { CStr::from_ptr(last_error(probe.cast_const())) };
        assert!(message.to_str().unwrap().contains("boom at label 7"));
        assert_eq!(free_handle(probe), dracostem_status::Ok);
        assert_eq!(free_handle(probe), dracostem_status::InvalidHandle);
    }

    #[test]
    fn copy_to_caller_size_query_and_too_small() {
        let data = [1u32, 2, 3];
        let mut needed = 0usize;
        copy_to_caller(&data, ptr_null(), 0, &mut needed, "buf").unwrap();
        assert_eq!(needed, 3);
        let mut small = [0u32; 2];
        let err = copy_to_caller(&data, small.as_mut_ptr(), 2, &mut needed, "buf").unwrap_err();
        assert_eq!(err.status, dracostem_status::BufferTooSmall);
        assert_eq!(small, [0, 0], "nothing written on failure");
        let mut big = [0u32; 4];
        copy_to_caller(&data, big.as_mut_ptr(), 4, &mut needed, "buf").unwrap();
        assert_eq!(big, [1, 2, 3, 0]);
    }

    fn ptr_null() -> *mut u32 {
        std::ptr::null_mut()
    }
}
