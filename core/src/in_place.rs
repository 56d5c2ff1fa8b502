//! Large values built in caller-provided storage.
//!
//! A tracker is about 180 KiB. Returned by value it passes through the stack, more than a
//! flight board's whole stack, so each large type ([`Tracker`](crate::tracker::Tracker),
//! [`Map`](crate::map::Map), [`Predictor`](crate::predict::Predictor)) has a `new_in` that
//! writes it into a `&mut MaybeUninit<Self>` (a `static`, say) field by field, and a `new`
//! that is `new_in` on a local slot.

use core::mem::MaybeUninit;

/// `init` run on a local slot, and the value it built returned.
///
/// `init` must be one of this crate's `new_in`, which initialise every field of the slot
/// before they return `Ok`.
#[allow(unsafe_code)]
pub(crate) fn by_value<T, E>(init: impl FnOnce(&mut MaybeUninit<T>) -> Result<&mut T, E>) -> Result<T, E> {
    let mut slot = MaybeUninit::uninit();
    init(&mut slot)?;
    // SAFETY: `init` returned `Ok`, so it initialised the slot (the contract above).
    Ok(unsafe { slot.assume_init() })
}

/// The storage of one field of a struct being built in place, for that field's own `new_in`.
///
/// # Safety
/// `field` must be valid for writes and aligned for `T`, as a field pointer of a
/// `&mut MaybeUninit` struct made with `&raw mut` is, and nothing else may use it while the
/// returned reference lives.
#[allow(unsafe_code)]
pub(crate) unsafe fn slot_of<'a, T>(field: *mut T) -> &'a mut MaybeUninit<T> {
    // SAFETY: `MaybeUninit<T>` has `T`'s layout; the caller vouches for the pointer.
    unsafe { &mut *field.cast::<MaybeUninit<T>>() }
}
