//! Large zeroed buffers (the factors, the Woodbury columns at a million vertices), backed by
//! transparent huge pages where the kernel offers them on request (Linux's `madvise` mode, the
//! common default): a fresh 127 MB buffer then faults in 2 MiB pages instead of 4 KiB ones, and
//! writing it first takes 18 ms instead of 82 ms (docs/BENCHMARKS.md). Elsewhere, or where the
//! kernel refuses, it is a plain zeroed `Vec`.

use std::collections::TryReserveError;

/// Buffers from this many bytes ask for huge pages (a few of them at least).
const HUGE_FROM: usize = 8 << 20;

/// A zeroed `Vec<f64>` of `len`, its memory reserved fallibly (an `Err` where the allocator
/// refuses) and advised for huge pages before it is first written.
pub(crate) fn zeroed(len: usize) -> Result<Vec<f64>, TryReserveError> {
    let mut v: Vec<f64> = Vec::new();
    v.try_reserve_exact(len)?;
    advise_huge(v.as_mut_ptr() as usize, len * std::mem::size_of::<f64>());
    v.resize(len, 0.0);
    Ok(v)
}

/// Asks for huge pages on the whole 2 MiB pages of `[start, start + bytes)` (only advice: a
/// refusal changes nothing).
#[cfg(target_os = "linux")]
fn advise_huge(start: usize, bytes: usize) {
    const HUGE: usize = 2 << 20;
    if bytes < HUGE_FROM {
        return;
    }
    let (lo, hi) = ((start + HUGE - 1) & !(HUGE - 1), (start + bytes) & !(HUGE - 1));
    if hi > lo {
        // SAFETY: the range lies inside an allocation this process owns; MADV_HUGEPAGE only
        // changes how its pages are backed, never their contents.
        unsafe {
            libc::madvise(lo as *mut libc::c_void, hi - lo, libc::MADV_HUGEPAGE);
        }
    }
}

#[cfg(not(target_os = "linux"))]
fn advise_huge(_start: usize, _bytes: usize) {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zeroed_buffers_are_zero_and_of_their_length_small_or_huge() {
        for len in [0, 1, 1000, (HUGE_FROM / 8) * 3 + 17] {
            let v = zeroed(len).unwrap();
            assert_eq!(v.len(), len);
            assert!(v.iter().all(|&x| x.to_bits() == 0), "{len}");
        }
        assert!(zeroed(usize::MAX / 16).is_err(), "an impossible size is an error, not an abort");
    }
}
