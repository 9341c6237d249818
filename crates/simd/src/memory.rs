//! Per-frame series of long trials: allocated without a zero-filling pass where the memory
//! comes fresh from the system, and backed by transparent huge pages where the system
//! offers them. The one home of this advice in kid3d (the inverse dynamics' series, the
//! model's outputs).
//!
//! Memory a process gets from the system is zero already: [`zeroed`] asks the allocator
//! for zeroed memory (`calloc`), which then skips the clearing pass (the allocator clears
//! only memory it hands out again), so a series whose every value is written later is
//! written once, not twice. [`FrameBuffer::resize_frames`] does so for a series without
//! room for its frames, and sizes one in place otherwise.
//!
//! The passes of a pipeline stream through series of tens of MiB (100,000 frames of 3×3
//! matrices are 7.2 MB a series). With 4 KiB pages, each first write of 4 KiB takes a page
//! fault, and each later pass a TLB miss every 4 KiB of every stream. On Linux, the memory
//! of a large allocation is advised for transparent huge pages (2 MiB,
//! `madvise(MADV_HUGEPAGE)`) before it is first written; with
//! `/sys/kernel/mm/transparent_hugepage/enabled` at `madvise` or `always` the kernel then
//! backs it with huge pages when it can (one fault, one TLB entry, per 2 MiB). The advice
//! changes neither the contents nor the meaning of the memory, only how it is mapped;
//! elsewhere, or when the system declines, the memory is ordinary.

use std::mem::{MaybeUninit, size_of_val};

use bytemuck::Zeroable;

/// Allocations from this size on are advised (below it an allocation holds at most one
/// whole huge page, seldom worth a fault of 2 MiB).
pub const HUGE_MIN_BYTES: usize = 4 << 20;

/// The size and alignment of a transparent huge page on x86-64 and aarch64 (4 KiB base
/// pages).
pub const HUGE_PAGE: usize = 2 << 20;

/// An empty `Vec` with room for `n` values, its memory advised for huge pages when large
/// (module docs).
pub fn with_frames<T>(n: usize) -> Vec<T> {
    let mut v: Vec<T> = Vec::with_capacity(n);
    advise_spare(&mut v);
    v
}

/// `n` copies of `value` ([`with_frames`], then filled).
pub fn filled<T: Clone>(n: usize, value: T) -> Vec<T> {
    let mut v = with_frames(n);
    v.resize(n, value);
    v
}

/// `n` zero values, from zeroed memory (`calloc`: no clearing pass over memory fresh from
/// the system), advised for huge pages when large (module docs).
///
/// ```
/// use kid3d_simd::memory::zeroed;
/// let v: Vec<[f64; 3]> = zeroed(1000);
/// assert!(v.len() == 1000 && v.iter().all(|x| *x == [0.0; 3]));
/// ```
pub fn zeroed<T: Zeroable>(n: usize) -> Vec<T> {
    let v: Vec<T> = bytemuck::allocation::zeroed_vec(n);
    let bytes = size_of_val(v.as_slice());
    if bytes >= HUGE_MIN_BYTES {
        advise_huge(v.as_ptr() as usize, bytes);
    }
    v
}

/// A per-frame series whose values are all overwritten after it is sized.
pub trait FrameBuffer {
    /// Sizes the series to `n` frames, its values to be overwritten: a series with room
    /// for `n` is truncated or extended with zeros in place (so that one reused at the same
    /// length is neither moved nor cleared); one without is replaced by [`zeroed`] (its old
    /// values are not copied).
    fn resize_frames(&mut self, n: usize);
}

impl<T: Zeroable + Clone> FrameBuffer for Vec<T> {
    #[inline]
    fn resize_frames(&mut self, n: usize) {
        if n <= self.capacity() {
            self.resize(n, T::zeroed());
        } else {
            *self = zeroed(n);
        }
    }
}

/// Advises the spare capacity of `v` for huge pages when it is large.
fn advise_spare<T>(v: &mut Vec<T>) {
    let spare: &mut [MaybeUninit<T>] = v.spare_capacity_mut();
    let bytes = size_of_val(spare);
    if bytes >= HUGE_MIN_BYTES {
        advise_huge(spare.as_ptr() as usize, bytes);
    }
}

/// The whole huge pages inside `[start, start + len)`, if any.
fn huge_pages_within(start: usize, len: usize) -> Option<(usize, usize)> {
    let first = start.checked_next_multiple_of(HUGE_PAGE)?;
    let end = start.checked_add(len)? / HUGE_PAGE * HUGE_PAGE;
    (end > first).then_some((first, end - first))
}

/// `madvise(MADV_HUGEPAGE)` on the whole huge pages of the `len` bytes at `start`, memory
/// of a live allocation of this process. Best effort: a refusal (an older kernel, THP
/// disabled) leaves the memory as it was, so the result is ignored.
#[cfg(target_os = "linux")]
fn advise_huge(start: usize, len: usize) {
    if let Some((first, len)) = huge_pages_within(start, len) {
        // SAFETY: `[first, first + len)` lies inside a live allocation of this process
        // (a `Vec`'s buffer, owned by the caller) and is page-aligned; `MADV_HUGEPAGE` is
        // advice on how that memory is mapped, it changes no byte of it and invalidates no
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
        assert_eq!(huge_pages_within(HUGE_PAGE, usize::MAX), None);
    }

    #[test]
    fn resize_frames_sizes_in_place_or_anew() {
        // large enough to be advised: made fresh, shrunk, grown in place (zeros after the
        // kept values), grown past its capacity (zeros)
        let n = HUGE_MIN_BYTES / 8 + 1000;
        let mut v: Vec<f64> = Vec::new();
        v.resize_frames(0);
        assert_eq!(v.capacity(), 0);
        v.resize_frames(n);
        assert!(v.len() == n && v.iter().all(|&x| x == 0.0));
        v.iter_mut().for_each(|x| *x = 1.0);
        v.resize_frames(5);
        assert_eq!(v, vec![1.0; 5]);
        v.resize_frames(n);
        assert!(v[..5].iter().all(|&x| x == 1.0) && v[5..].iter().all(|&x| x == 0.0));
        v.resize_frames(2 * n + 1);
        assert!(v.len() == 2 * n + 1 && v.iter().all(|&x| x == 0.0));
        // a reused series at the same length is left as it is (no clearing pass)
        let mut w: Vec<[f64; 3]> = vec![[2.0; 3]; 10];
        let at = w.as_ptr();
        w.resize_frames(10);
        assert!(w.as_ptr() == at && w.iter().all(|x| *x == [2.0; 3]));
    }

    #[test]
    fn advised_buffers_hold_what_is_written() {
        // the kernel may or may not grant huge pages; the values are intact either way
        let v = filled(3 * HUGE_PAGE + 5, 7u8);
        assert!(v.len() == 3 * HUGE_PAGE + 5 && v.iter().all(|&x| x == 7));
        let z: Vec<u8> = zeroed(3 * HUGE_PAGE + 123);
        assert!(z.iter().all(|&x| x == 0));
        let w: Vec<f64> = with_frames(10);
        assert!(w.is_empty() && w.capacity() >= 10);
    }
}
