//! The binary's allocator: the system's, except that a failed allocation
//! ends the process the way every other failure does — one `error:` line on
//! stderr, exit status 2, temporary outputs deleted — instead of Rust's
//! default abort with a backtrace (SIGABRT, status 134). Stable Rust has no
//! hook for allocation failure, so the allocator itself reports it. Nothing
//! here allocates: the message is formatted on the stack and written with
//! `write(2)`, and the process ends with `_exit(2)`.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicBool, Ordering};

/// [`System`], with the exit on failure described in the module docs.
pub struct Alloc;

// SAFETY: every call is forwarded to `System` unchanged; only a null result
// is acted on, and then the process ends without returning.
unsafe impl GlobalAlloc for Alloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: the caller's contract for `alloc` is passed on as is.
        checked(unsafe { System.alloc(layout) }, layout.size())
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        // SAFETY: as for `alloc`.
        checked(unsafe { System.alloc_zeroed(layout) }, layout.size())
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: as for `alloc`.
        checked(unsafe { System.realloc(ptr, layout, new_size) }, new_size)
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: as for `alloc`.
        unsafe { System.dealloc(ptr, layout) }
    }
}

fn checked(p: *mut u8, size: usize) -> *mut u8 {
    if p.is_null() {
        out_of_memory(size);
    }
    p
}

/// Set once a failure is being reported: deleting the temporaries may need
/// memory too, and a second failure must not recurse.
static FAILING: AtomicBool = AtomicBool::new(false);

fn out_of_memory(size: usize) -> ! {
    if !FAILING.swap(true, Ordering::SeqCst) {
        let mut buf = [0u8; 256];
        let mut n = 0;
        for part in [
            b"error: out of memory: a request for ".as_slice(),
            digits(size, &mut [0u8; 20]),
            b" bytes failed; refine fewer levels, write a .npy with --memory-budget BYTES, or free memory\n",
        ] {
            let take = part.len().min(buf.len() - n);
            buf[n..n + take].copy_from_slice(&part[..take]);
            n += take;
        }
        write_stderr(&buf[..n]);
        let _ = subdiv::io::remove_temporaries_now();
    }
    exit_now()
}

/// `v` in decimal, in `buf`.
fn digits(mut v: usize, buf: &mut [u8; 20]) -> &[u8] {
    let mut i = buf.len();
    loop {
        i -= 1;
        buf[i] = b'0' + (v % 10) as u8;
        v /= 10;
        if v == 0 {
            return &buf[i..];
        }
    }
}

#[cfg(unix)]
fn write_stderr(b: &[u8]) {
    // SAFETY: `b` is a valid buffer of `b.len()` bytes; fd 2 may be closed,
    // and then the call fails harmlessly.
    let _ = unsafe { libc::write(2, b.as_ptr().cast(), b.len()) };
}

#[cfg(unix)]
fn exit_now() -> ! {
    // SAFETY: `_exit` ends the process at once; nothing is run after it.
    unsafe { libc::_exit(2) }
}

#[cfg(not(unix))]
fn write_stderr(b: &[u8]) {
    use std::io::Write;
    let _ = std::io::stderr().write_all(b);
}

#[cfg(not(unix))]
fn exit_now() -> ! {
    std::process::exit(2)
}

#[cfg(test)]
mod tests {
    #[test]
    fn digits_are_decimal() {
        assert_eq!(super::digits(0, &mut [0; 20]), b"0");
        assert_eq!(super::digits(1200000000, &mut [0; 20]), b"1200000000");
        assert_eq!(
            super::digits(usize::MAX, &mut [0; 20]),
            usize::MAX.to_string().as_bytes()
        );
    }
}
