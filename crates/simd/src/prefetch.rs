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

    /// Asks the cache for the lines of frames `first..first + count` (every 64 bytes from
    /// the first one's address), when all of them exist; nothing otherwise.
    #[inline(always)]
    pub fn frames(&self, first: usize, count: usize) {
        #[cfg(target_arch = "x86_64")]
        if first.saturating_add(count) <= self.frames {
            // inside the series: `first · frame_bytes` is at most its size
            let p = self.base.wrapping_add(first * self.frame_bytes);
            let bytes = count * self.frame_bytes;
            let mut at = 0;
            while at < bytes {
                let line = p.wrapping_add(at).cast::<i8>();
                // SAFETY: `_mm_prefetch` (SSE, part of every x86-64 processor) is a hint
                // that reads nothing into the program and cannot fault, whatever the address;
                // `line` lies inside the series besides.
                #[allow(unsafe_code)]
                unsafe {
                    std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(line);
                }
                at += 64;
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        let _ = (first, count);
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
    fn prefetches_anywhere_are_accepted() {
        // a hint only: any frame index, in or past a series of any length, is accepted
        let empty: [[f64; 3]; 0] = [];
        Prefetch::series(&empty, 0, 4);
        let s = vec![[0.5f64; 9]; 70];
        let p = Prefetch::of(&s);
        for first in [0, 3, 62, 66, 67, 70, usize::MAX - 1, usize::MAX] {
            p.frames(first, 4);
            p.frames(first, 1);
        }
        assert!(s.iter().all(|x| *x == [0.5; 9]));
    }
}
