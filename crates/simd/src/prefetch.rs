//! Software prefetch: asking the cache for the lines of frames a kernel will read soon.

/// Where the frames of a series are, to ask the cache for some of them ([`Prefetch::frames`])
/// while the series itself is borrowed elsewhere (e.g. mutably, by the loop that will read
/// them). A hint: it changes no value and cannot fault.
#[derive(Clone, Copy, Debug)]
pub struct Prefetch {
    base: *const u8,
    frames: usize,
    frame_bytes: usize,
}

impl Prefetch {
    /// The frames of `s`.
    #[inline(always)]
    pub fn of<T>(s: &[T]) -> Self {
        Self {
            base: s.as_ptr().cast(),
            frames: s.len(),
            frame_bytes: std::mem::size_of::<T>(),
        }
    }

    /// The bytes, counted from the start of the series, that [`Prefetch::frames`] asks the
    /// cache for: those of frames `first..first + count` when all of them exist (none past
    /// the end, nor for a range overflowing `usize`).
    #[inline(always)]
    fn span(&self, first: usize, count: usize) -> Option<std::ops::Range<usize>> {
        // inside the series: `(first + count) · frame_bytes` is at most its size
        (first.saturating_add(count) <= self.frames)
            .then(|| first * self.frame_bytes..(first + count) * self.frame_bytes)
    }

    /// Asks the cache for the lines of frames `first..first + count` (every 64 bytes from
    /// the first one's address), when all of them exist; nothing otherwise.
    #[inline(always)]
    pub fn frames(&self, first: usize, count: usize) {
        #[cfg(target_arch = "x86_64")]
        if let Some(span) = self.span(first, count) {
            for at in span.step_by(64) {
                let line = self.base.wrapping_add(at).cast::<i8>();
                // SAFETY: `_mm_prefetch` (SSE, part of every x86-64 processor) is a hint
                // that reads nothing into the program and cannot fault, whatever the address;
                // `line` lies inside the series besides.
                #[allow(unsafe_code)]
                unsafe {
                    std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(line);
                }
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        let _ = (first, count);
    }

    /// Asks the cache for the lines of frame `r` (nothing past the end):
    /// [`Prefetch::frames`]`(r, 1)`, with one comparison.
    #[inline(always)]
    pub fn frame(&self, r: usize) {
        #[cfg(target_arch = "x86_64")]
        if r < self.frames {
            let mut at = 0;
            while at < self.frame_bytes {
                let line = self
                    .base
                    .wrapping_add(r * self.frame_bytes + at)
                    .cast::<i8>();
                // SAFETY: as in `frames`: a hint that cannot fault; `line` lies inside frame
                // `r` of the series
                #[allow(unsafe_code)]
                unsafe {
                    std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(line);
                }
                at += 64;
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        let _ = r;
    }

    /// [`Prefetch::of`]`(s).frames(first, count)`.
    #[inline(always)]
    pub fn series<T>(s: &[T], first: usize, count: usize) {
        Self::of(s).frames(first, count);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prefetches_ask_for_exactly_the_frames_inside_the_series() {
        // the bytes asked for are those of the frames asked, when all are in the series, and
        // none otherwise (past the end, or a range overflowing usize)
        for frame_bytes in [8, 24, 72, 96] {
            for frames in [0, 1, 3, 4, 5, 69, 70] {
                let p = Prefetch {
                    base: std::ptr::null(),
                    frames,
                    frame_bytes,
                };
                for first in [0, 1, 3, 62, 65, 66, 67, 70, usize::MAX - 3, usize::MAX] {
                    for count in [1, 4] {
                        let span = p.span(first, count);
                        if first < frames && frames - first >= count {
                            let want = first * frame_bytes..(first + count) * frame_bytes;
                            assert_eq!(span, Some(want), "{frames} {first} {count}");
                            assert!(span.unwrap().end <= frames * frame_bytes);
                        } else {
                            assert_eq!(span, None, "{frames} {first} {count}");
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn prefetches_anywhere_are_accepted() {
        // a hint only: any frame index, in or past a series of any length, is accepted
        let empty: [[f64; 3]; 0] = [];
        Prefetch::series(&empty, 0, 4);
        let s = vec![[0.5f64; 9]; 70];
        let p = Prefetch::of(&s);
        for first in [0, 3, 62, 66, 67, 70, usize::MAX - 1, usize::MAX] {
            p.frames(first, 4);
            p.frames(first, 1);
            p.frame(first);
        }
        assert!(s.iter().all(|x| *x == [0.5; 9]));
    }
}
