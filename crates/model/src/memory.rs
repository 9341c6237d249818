//! Output series of long trials, backed by transparent huge pages where the system offers
//! them (the same advice as `kid3d-invdyn`'s per-frame buffers).
//!
//! Building 100,000 frames writes some 100 MB of fresh memory per side (`Q`, markers,
//! joint centres). With 4 KiB pages every 4 KiB written first takes a page fault: measured,
//! these faults and the unmapping took 45 % of the build. On Linux, [`with_frames`] asks
//! for transparent huge pages (2 MiB, `madvise(MADV_HUGEPAGE)`) on a large allocation
//! before it is first written; with `/sys/kernel/mm/transparent_hugepage/enabled` at
//! `madvise` or `always` the kernel then backs it with huge pages when it can. The advice
//! changes neither the contents nor the meaning of the memory, only how it is mapped.

/// Allocations from this size on are advised.
const HUGE_MIN_BYTES: usize = 4 << 20;

/// The size and alignment of a transparent huge page on x86-64 and aarch64.
const HUGE_PAGE: usize = 2 << 20;

/// An empty `Vec` with capacity `n`, its memory advised for huge pages when large.
pub(crate) fn with_frames<T>(n: usize) -> Vec<T> {
    let mut v: Vec<T> = Vec::with_capacity(n);
    let spare = v.spare_capacity_mut();
    let bytes = std::mem::size_of_val(spare);
    if bytes >= HUGE_MIN_BYTES {
        advise_huge(spare.as_ptr() as usize, bytes);
    }
    v
}

/// `n` copies of `value`, as [`with_frames`].
pub(crate) fn filled<T: Clone>(n: usize, value: T) -> Vec<T> {
    let mut v = with_frames(n);
    v.resize(n, value);
    v
}

/// The whole huge pages inside `[start, start + len)`, if any.
fn huge_pages_within(start: usize, len: usize) -> Option<(usize, usize)> {
    let first = start.checked_next_multiple_of(HUGE_PAGE)?;
    let end = (start + len) / HUGE_PAGE * HUGE_PAGE;
    (end > first).then_some((first, end - first))
}

/// `madvise(MADV_HUGEPAGE)` on the whole huge pages of the `len` bytes at `start`, memory
/// of an allocation this process owns and has not written yet. Best effort: a refusal
/// leaves the memory as it was, so the result is ignored.
#[cfg(target_os = "linux")]
fn advise_huge(start: usize, len: usize) {
    if let Some((first, len)) = huge_pages_within(start, len) {
        // SAFETY: `[first, first + len)` lies inside a live allocation of this process
        // (the spare capacity of a `Vec`) and is page-aligned; `MADV_HUGEPAGE` is advice
        // on how that memory is mapped, it changes no byte of it and invalidates no
        // pointer, so it cannot affect the memory safety of any Rust code.
        #[allow(unsafe_code)]
        let _ = unsafe { libc::madvise(first as *mut libc::c_void, len, libc::MADV_HUGEPAGE) };
    }
}

/// No transparent huge pages to ask for outside Linux.
#[cfg(not(target_os = "linux"))]
fn advise_huge(_start: usize, _len: usize) {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn advised_buffers_hold_what_is_written() {
        assert_eq!(
            huge_pages_within(HUGE_PAGE + 16, 3 * HUGE_PAGE),
            Some((2 * HUGE_PAGE, 2 * HUGE_PAGE))
        );
        assert_eq!(huge_pages_within(16, HUGE_PAGE), None);
        let v = filled(3 * HUGE_PAGE + 5, 7u8);
        assert!(v.len() == 3 * HUGE_PAGE + 5 && v.iter().all(|&x| x == 7));
        let w: Vec<f64> = with_frames(10);
        assert!(w.is_empty() && w.capacity() >= 10);
    }
}
