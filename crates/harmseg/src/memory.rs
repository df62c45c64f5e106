//! Large zeroed buffers (the factors, the Woodbury columns at a million vertices), backed by
//! transparent huge pages where the kernel offers them on request (Linux's `madvise` mode, the
//! common default): a fresh 127 MB buffer then faults in 2 MiB pages instead of 4 KiB ones, and
//! writing it first takes 18 ms instead of 82 ms (docs/BENCHMARKS.md). Elsewhere, or where the
//! kernel refuses, it is a plain zeroed `Vec`.
//!
//! Scratch that every stroke needs again comes from [`pooled`]: a buffer dropped goes back to a
//! process-wide pool (at most [`POOL_BYTES`] kept) and the next call zeroes it instead of
//! faulting in fresh pages, which the kernel does not always back with huge ones.

use std::collections::TryReserveError;
use std::sync::Mutex;

/// Buffers from this many bytes ask for huge pages (a few of them at least).
const HUGE_FROM: usize = 8 << 20;

/// A zeroed `Vec<f64>` of `len`, its memory reserved fallibly (an `Err` where the allocator
/// refuses) and advised for huge pages before it is first written.
pub(crate) fn zeroed(len: usize) -> Result<Vec<f64>, TryReserveError> {
    let mut v = reserved(len)?;
    v.resize(len, 0.0);
    Ok(v)
}

/// An empty `Vec<f64>` with room for `len`, reserved fallibly and advised for huge pages, its
/// pages not yet touched: for a writer that fills it on several threads (the factor,
/// `field::factor::factorize_into`), so that they fault its pages in at once rather than one
/// thread zeroing all of it first (609 MB at 885k vertices took 1.0-1.6 s on this project's
/// 2-core VM, where fresh memory faults in slowly).
pub(crate) fn reserved(len: usize) -> Result<Vec<f64>, TryReserveError> {
    let mut v: Vec<f64> = Vec::new();
    v.try_reserve_exact(len)?;
    advise_huge(v.as_mut_ptr() as usize, len * std::mem::size_of::<f64>());
    Ok(v)
}

/// Large buffers handed back are kept for the next [`pooled`] while they total at most this:
/// a later stroke at 885k vertices takes about 190 MB of scratch (the Woodbury columns and the
/// backward solve's rows), which, faulted in afresh, took 9 ms with huge pages and 89 ms without
/// for its largest buffer alone; zeroing a kept one takes 6 ms (docs/BENCHMARKS.md).
const POOL_BYTES: usize = 384 << 20;

/// Kept buffers, at most `limit` bytes in all.
pub(crate) struct Pool {
    kept: Mutex<Vec<Vec<f64>>>,
    limit: usize,
}

static POOL: Pool = Pool::new(POOL_BYTES);

/// A zeroed buffer from a [`Pool`]; dropped, it goes back to the pool if it is large and fits.
pub(crate) struct Pooled<'a> {
    v: Vec<f64>,
    pool: &'a Pool,
}

impl std::ops::Deref for Pooled<'_> {
    type Target = [f64];
    fn deref(&self) -> &[f64] {
        &self.v
    }
}

impl std::ops::DerefMut for Pooled<'_> {
    fn deref_mut(&mut self) -> &mut [f64] {
        &mut self.v
    }
}

impl Drop for Pooled<'_> {
    fn drop(&mut self) {
        let v = std::mem::take(&mut self.v);
        let bytes = |v: &Vec<f64>| v.capacity() * std::mem::size_of::<f64>();
        if bytes(&v) < HUGE_FROM {
            return;
        }
        let mut kept = self.pool.kept.lock().unwrap_or_else(|e| e.into_inner());
        if kept.iter().map(bytes).sum::<usize>() + bytes(&v) <= self.pool.limit {
            kept.push(v);
        }
    }
}

impl Pool {
    pub(crate) const fn new(limit: usize) -> Pool {
        Pool { kept: Mutex::new(Vec::new()), limit }
    }

    /// [`zeroed`], or the smallest kept buffer that is large enough, zeroed again (a memset
    /// instead of fresh pages). Buffers below [`HUGE_FROM`] bytes are always fresh.
    pub(crate) fn take(&self, len: usize) -> Result<Pooled<'_>, TryReserveError> {
        self.take_with(len, true)
    }

    /// [`Pool::take`] without zeroing a kept buffer: its values are what its last user left
    /// (only a tail past them is zeroed), for scratch that is written before it is read.
    pub(crate) fn take_scratch(&self, len: usize) -> Result<Pooled<'_>, TryReserveError> {
        self.take_with(len, false)
    }

    /// Takes buffers of `lens` at once (each a buffer of its own, its pages faulted in by the
    /// zeroing) and hands them back, so that later takes find them kept (those that fit).
    pub(crate) fn warm(&self, lens: &[usize]) {
        let held: Vec<_> = lens.iter().map(|&len| self.take(len)).collect();
        drop(held);
    }

    fn take_with(&self, len: usize, zero: bool) -> Result<Pooled<'_>, TryReserveError> {
        if len * std::mem::size_of::<f64>() >= HUGE_FROM {
            let mut kept = self.kept.lock().unwrap_or_else(|e| e.into_inner());
            let best = (0..kept.len()).filter(|&i| kept[i].capacity() >= len).min_by_key(|&i| kept[i].capacity());
            if let Some(i) = best {
                let mut v = kept.swap_remove(i);
                drop(kept);
                if zero {
                    v.clear();
                } else {
                    v.truncate(len);
                }
                v.resize(len, 0.0);
                return Ok(Pooled { v, pool: self });
            }
        }
        zeroed(len).map(|v| Pooled { v, pool: self })
    }
}

/// A zeroed buffer of `len` from the process's pool ([`Pool::take`]): scratch that every call
/// needs again.
pub(crate) fn pooled(len: usize) -> Result<Pooled<'static>, TryReserveError> {
    POOL.take(len)
}

/// Puts buffers of `lens` in the process's pool ([`Pool::warm`]).
pub(crate) fn warm(lens: &[usize]) {
    POOL.warm(lens);
}

/// [`pooled`] not zeroed again ([`Pool::take_scratch`]): for scratch its user writes before
/// reading (the 57 MB copy of `field::kernels::backward_many_split` at 885k vertices, which
/// would otherwise be zeroed for every stroke).
pub(crate) fn pooled_scratch(len: usize) -> Result<Pooled<'static>, TryReserveError> {
    POOL.take_scratch(len)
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

    #[test]
    fn a_pooled_buffer_is_reused_zeroed_and_the_pool_keeps_its_limit() {
        let len = HUGE_FROM / 8 + 5;
        let pool = Pool::new(2 * len * 8);
        let mut a = pool.take(len).unwrap();
        let ptr = a.as_ptr();
        a.iter_mut().for_each(|x| *x = 1.5);
        drop(a);
        // Smaller than the kept one: the same memory, zeroed, of the asked length.
        let b = pool.take(len - 3).unwrap();
        assert_eq!((b.as_ptr(), b.len()), (ptr, len - 3));
        assert!(b.iter().all(|&x| x.to_bits() == 0));
        // Taken while `b` holds the kept one: fresh memory.
        let c = pool.take(len).unwrap();
        assert!(c.as_ptr() != ptr && c.iter().all(|&x| x.to_bits() == 0));
        // Larger than anything kept: fresh.
        drop(b);
        let d = pool.take(2 * len).unwrap();
        assert!(d.as_ptr() != ptr && d.len() == 2 * len);
        // Back come `c` (room left) and `d` (none left: freed).
        drop((c, d));
        let kept: Vec<usize> = pool.kept.lock().unwrap().iter().map(|v| v.capacity()).collect();
        assert_eq!(kept.len(), 2, "the pool kept {kept:?}");
        assert!(kept.iter().sum::<usize>() * 8 <= pool.limit);
        // Small buffers are never kept.
        drop(pool.take(10).unwrap());
        assert_eq!(pool.kept.lock().unwrap().len(), 2);
    }

    #[test]
    fn warming_the_pool_for_a_one_ring_stroke_leaves_its_buffers_there() {
        // 8 constrained columns and a root's 2 (n x 10), the backward solve's rows and their copy
        // (n x 8 each).
        let n = 150_001;
        let lens = crate::field::OneRingSolver::stroke_scratch(n);
        assert_eq!(lens, [n * 10, n * 8, n * 8]);
        let pool = Pool::new(POOL_BYTES);
        pool.warm(&lens);
        let mut kept: Vec<usize> = pool.kept.lock().unwrap().iter().map(|v| v.capacity()).collect();
        kept.sort_unstable();
        assert_eq!(kept, [n * 8, n * 8, n * 10], "the pool keeps {kept:?}");
        // A stroke takes them without fresh memory.
        let ptrs: Vec<*const f64> = pool.kept.lock().unwrap().iter().map(|v| v.as_ptr()).collect();
        let taken: Vec<Pooled> = lens.iter().map(|&len| pool.take(len).unwrap()).collect();
        assert!(taken.iter().all(|b| ptrs.contains(&b.as_ptr())), "a stroke's buffer is fresh memory");
    }

    #[test]
    fn a_scratch_buffer_is_reused_as_its_last_user_left_it_past_which_it_is_zero() {
        let len = HUGE_FROM / 8 + 5;
        let pool = Pool::new(2 * len * 8);
        let mut a = pool.take(len).unwrap();
        let ptr = a.as_ptr();
        a.iter_mut().enumerate().for_each(|(i, x)| *x = i as f64);
        drop(a);
        // Shorter: the same memory and values.
        let b = pool.take_scratch(len - 3).unwrap();
        assert_eq!((b.as_ptr(), b.len()), (ptr, len - 3));
        assert!(b.iter().enumerate().all(|(i, &x)| x == i as f64));
        drop(b);
        // Longer than what its last user left: those values, then zeros.
        let c = pool.take_scratch(len).unwrap();
        assert_eq!((c.as_ptr(), c.len()), (ptr, len));
        assert!(c[..len - 3].iter().enumerate().all(|(i, &x)| x == i as f64));
        assert!(c[len - 3..].iter().all(|&x| x.to_bits() == 0));
        drop(c);
        // `take` still zeroes it.
        let d = pool.take(len).unwrap();
        assert!(d.as_ptr() == ptr && d.iter().all(|&x| x.to_bits() == 0));
    }
}
