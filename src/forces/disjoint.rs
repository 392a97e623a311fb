//! A mutable slice that threads share, each reading and writing only its own elements: what the
//! bond solve's islands need (each island moves its own particles and holds its own
//! constraints, [`super::sweep_islands`]), which `&mut` slices cannot express across threads
//! without copying every island out and back.
//!
//! The safety contract sits on [`Disjoint::get`]: no element is reached by two threads at once.
//! The element is reached through the raw pointer only, so no `&mut` to the whole slice exists
//! while the threads run.

use std::marker::PhantomData;

/// A slice borrowed mutably for `'a`, whose elements are handed out one at a time.
pub(super) struct Disjoint<'a, T> {
    ptr: *mut T,
    len: usize,
    _borrow: PhantomData<&'a mut [T]>,
}

// SAFETY: the slice is borrowed mutably for 'a, so only holders of this view reach it; sending or
// sharing the view is sending `&mut T`s, sound for `T: Send` under `get`'s contract.
unsafe impl<T: Send> Send for Disjoint<'_, T> {}
unsafe impl<T: Send> Sync for Disjoint<'_, T> {}

impl<'a, T> Disjoint<'a, T> {
    pub(super) fn new(slice: &'a mut [T]) -> Self {
        Disjoint { ptr: slice.as_mut_ptr(), len: slice.len(), _borrow: PhantomData }
    }

    pub(super) fn len(&self) -> usize {
        self.len
    }

    /// Element `k` (bounds-checked).
    ///
    /// # Safety
    /// While the returned reference lives, no other reference to element `k` is used, on this
    /// thread or another: callers partition the elements between threads.
    #[allow(clippy::mut_from_ref)]
    pub(super) unsafe fn get(&self, k: usize) -> &mut T {
        assert!(k < self.len, "index {k} beyond {}", self.len);
        // SAFETY: in bounds (checked), the slice outlives 'a and the caller keeps k to itself.
        unsafe { &mut *self.ptr.add(k) }
    }
}

impl<T> Clone for Disjoint<'_, T> {
    fn clone(&self) -> Self {
        Disjoint { ptr: self.ptr, len: self.len, _borrow: PhantomData }
    }
}

#[cfg(test)]
mod tests {
    use super::Disjoint;
    use rayon::prelude::*;

    #[test]
    fn threads_write_their_own_elements() {
        let mut values: Vec<u64> = (0..1000).collect();
        let view = Disjoint::new(&mut values);
        (0..10usize).into_par_iter().for_each(|part| {
            for k in (part..view.len()).step_by(10) {
                // SAFETY: part k % 10 owns element k.
                *unsafe { view.get(k) } *= 3;
            }
        });
        assert!(values.iter().enumerate().all(|(k, &v)| v == 3 * k as u64));
    }
}
