//! Per-frame buffers of long trials, backed by transparent huge pages where the system
//! offers them.
//!
//! The passes of the pipeline stream through buffers of tens of MiB (100,000 frames of
//! 3×4 matrices are 9.6 MB a series). With 4 KiB pages, each pass takes a TLB miss every
//! 4 KiB of every stream, and the hardware prefetchers stop at each page boundary. On
//! Linux, [`FrameBuffer::resize_frames`] asks for transparent huge pages (2 MiB,
//! `madvise(MADV_HUGEPAGE)`) on the new part of a large allocation before it is first
//! written; with `/sys/kernel/mm/transparent_hugepage/enabled` at `madvise` or `always`
//! the kernel then backs it with huge pages when it can. The advice changes neither the
//! contents nor the meaning of the memory, only how it is mapped; elsewhere, or when the
//! system declines, the buffers are ordinary.

/// Allocations from this size on are advised (smaller ones would hold no whole huge page).
const HUGE_MIN_BYTES: usize = 4 << 20;

/// The size and alignment of a transparent huge page on x86-64 and aarch64 (4 KiB base
/// pages).
const HUGE_PAGE: usize = 2 << 20;

/// A growable per-frame buffer.
pub(crate) trait FrameBuffer<T> {
    /// `Vec::resize(n, value)`, the new capacity (when it grows to [`HUGE_MIN_BYTES`] or
    /// more) first advised for huge pages (module docs).
    fn resize_frames(&mut self, n: usize, value: T);
}

impl<T: Clone> FrameBuffer<T> for Vec<T> {
    #[inline]
    fn resize_frames(&mut self, n: usize, value: T) {
        if n > self.capacity() {
            self.reserve_exact(n - self.len());
            let spare = self.spare_capacity_mut();
            if std::mem::size_of_val(spare) >= HUGE_MIN_BYTES {
                advise_huge(spare.as_ptr() as usize, std::mem::size_of_val(spare));
            }
        }
        self.resize(n, value);
    }
}

/// The whole huge pages inside `[start, start + len)`, if any.
fn huge_pages_within(start: usize, len: usize) -> Option<(usize, usize)> {
    let first = start.checked_next_multiple_of(HUGE_PAGE)?;
    let end = (start + len) / HUGE_PAGE * HUGE_PAGE;
    (end > first).then_some((first, end - first))
}

/// `madvise(MADV_HUGEPAGE)` on the whole huge pages of the `len` bytes at `start`, memory
/// of an allocation this process owns and has not written yet. Best effort: a refusal
/// (an older kernel, THP disabled) leaves the memory as it was, so the result is ignored.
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
    fn the_advised_range_is_the_whole_huge_pages_inside() {
        assert_eq!(
            huge_pages_within(HUGE_PAGE + 16, 3 * HUGE_PAGE),
            Some((2 * HUGE_PAGE, 2 * HUGE_PAGE))
        );
        assert_eq!(
            huge_pages_within(2 * HUGE_PAGE, HUGE_PAGE),
            Some((2 * HUGE_PAGE, HUGE_PAGE))
        );
        assert_eq!(huge_pages_within(16, HUGE_PAGE), None);
        assert_eq!(huge_pages_within(usize::MAX - 8, 4), None);
    }

    #[test]
    fn resize_frames_is_resize() {
        // large enough to be advised, then grown, shrunk and grown again in place
        let n = HUGE_MIN_BYTES / 8 + 1000;
        let mut v: Vec<f64> = vec![1.0; 10];
        v.resize_frames(n, 2.0);
        assert_eq!(v.len(), n);
        assert!(v[..10].iter().all(|&x| x == 1.0) && v[10..].iter().all(|&x| x == 2.0));
        v.resize_frames(5, 3.0);
        assert_eq!(v, vec![1.0; 5]);
        v.resize_frames(n + 1, 4.0);
        assert_eq!(v.len(), n + 1);
        assert!(v[..5].iter().all(|&x| x == 1.0) && v[5..].iter().all(|&x| x == 4.0));
        #[cfg(target_os = "linux")]
        {
            // the kernel may or may not grant huge pages; the advice must leave the
            // values intact either way
            let mut w: Vec<u8> = Vec::new();
            w.resize_frames(3 * HUGE_PAGE + 123, 7);
            assert!(w.iter().all(|&x| x == 7));
        }
    }
}
