//! Arrays that come from the master through the C ABI, as slices (both FMI versions).

/// A slice of `n` elements at `ptr` (empty for `n == 0`, whatever `ptr` is).
///
/// # Safety
/// For `n > 0`, `ptr` is non-NULL, aligned and points to `n` initialized elements that stay
/// valid and unmodified for `'a`.
pub unsafe fn slice<'a, T>(ptr: *const T, n: usize) -> &'a [T] {
    if n == 0 {
        &[]
    } else {
        // SAFETY: guaranteed by the caller.
        unsafe { std::slice::from_raw_parts(ptr, n) }
    }
}

/// A mutable slice of `n` elements at `ptr` (empty for `n == 0`).
///
/// # Safety
/// For `n > 0`, `ptr` is non-NULL, aligned and points to `n` elements writable for `'a`
/// and not otherwise accessed meanwhile.
pub unsafe fn slice_mut<'a, T>(ptr: *mut T, n: usize) -> &'a mut [T] {
    if n == 0 {
        &mut []
    } else {
        // SAFETY: guaranteed by the caller.
        unsafe { std::slice::from_raw_parts_mut(ptr, n) }
    }
}
