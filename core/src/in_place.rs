//! Writing into uninitialised memory, for building a world where it will live
//! ([`crate::World::new_in_place`]) without a world-sized value on the stack.

/// Writes `v` into every element of the array at `a`.
///
/// # Safety
/// `a` must be valid for writes of a `[T; M]` and aligned for `T` (it may be uninitialised).
#[allow(unsafe_code)]
#[inline]
pub(crate) unsafe fn fill<T: Copy, const M: usize>(a: *mut [T; M], v: T) {
    let first = a.cast::<T>();
    for k in 0..M {
        // SAFETY: an array `[T; M]` is M consecutive, aligned `T`s, valid for writes by the
        // caller's contract, and k < M keeps `first.add(k)` inside it; `write` does not read or
        // drop the old (uninitialised) value.
        unsafe { first.add(k).write(v) };
    }
}
