//! Sub-slices that their caller's bookkeeping keeps in range.
//!
//! The crate takes a computed range with `get`, never by indexing (which panics when out of
//! range), so every such read has to say what happens when the range is out. Where the
//! caller's own invariant keeps it inside the buffer (a length that grows only by successful
//! pushes, a ring range of the very points it slices, a count clamped to the capacity), `get`
//! cannot miss: these functions say so at the call site, with the reason. A debug build
//! (every test and fuzz run) asserts it; a release build, were the invariant ever broken,
//! reads an empty slice rather than panic in flight.

/// `part`, which the caller's invariant `why` guarantees is there.
#[track_caller]
#[inline]
pub(crate) fn slice<'a, T>(part: Option<&'a [T]>, why: &str) -> &'a [T] {
    debug_assert!(part.is_some(), "range out of its buffer, although {why}");
    part.unwrap_or(&[])
}

/// [`slice`] for a mutable sub-slice.
#[track_caller]
#[inline]
pub(crate) fn slice_mut<'a, T>(part: Option<&'a mut [T]>, why: &str) -> &'a mut [T] {
    debug_assert!(part.is_some(), "range out of its buffer, although {why}");
    part.unwrap_or(&mut [])
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_range_inside_is_the_sub_slice() {
        let buf = [1, 2, 3, 4];
        assert_eq!(super::slice(buf.get(1..3), "1..3 lies inside 4"), &[2, 3]);
    }

    #[test]
    #[cfg(debug_assertions)]
    #[should_panic(expected = "range out of its buffer, although")]
    fn a_broken_invariant_fails_a_debug_build() {
        let buf = [1, 2, 3];
        let _ = super::slice(buf.get(2..5), "this one does not hold");
    }
}
