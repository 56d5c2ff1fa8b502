//! The vocabulary every configuration check speaks: which field is wrong and why
//! ([`Error`], [`Problem`]), and the two checks the others are built from. A leaf module, so
//! that each component (camera, UAV, map, …) validates its own settings without importing the
//! whole configuration.

/// Why a configuration value is impossible.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Problem {
    /// NaN or infinite.
    NotFinite,
    /// Must be > 0.
    MustBePositive,
    /// Must be ≥ 0.
    MustNotBeNegative,
    /// Must be ≤ 0.
    MustNotBePositive,
    /// Must be ≥ the named field.
    MustNotBeBelow(&'static str),
    /// Must be > the named field.
    MustExceed(&'static str),
    /// Must lie in the stated range.
    OutOfRange(&'static str),
    /// Values must strictly increase.
    NotIncreasing,
    /// Must be a whole multiple of the named field.
    NotAMultipleOf(&'static str),
}

/// A rejected configuration value: which field, and what is wrong with it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Error {
    /// The field's path in the scenario file, e.g. `uav.limits.speed_min_m_s`.
    pub field: &'static str,
    /// What is wrong.
    pub problem: Problem,
}

impl core::fmt::Display for Error {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "config field `{}` ", self.field)?;
        match self.problem {
            Problem::NotFinite => f.write_str("must be a finite number"),
            Problem::MustBePositive => f.write_str("must be greater than 0"),
            Problem::MustNotBeNegative => f.write_str("must not be negative"),
            Problem::MustNotBePositive => f.write_str("must not be positive"),
            Problem::MustNotBeBelow(other) => write!(f, "must not be below `{other}`"),
            Problem::MustExceed(other) => write!(f, "must be greater than `{other}`"),
            Problem::OutOfRange(range) => write!(f, "must lie in {range}"),
            Problem::NotIncreasing => f.write_str("must strictly increase"),
            Problem::NotAMultipleOf(other) => write!(f, "must be a whole multiple of `{other}`"),
        }
    }
}

impl core::error::Error for Error {}

/// `Err` naming `field` when `value` is NaN or infinite.
///
/// # Errors
/// [`Problem::NotFinite`].
pub fn finite(field: &'static str, value: f32) -> Result<(), Error> {
    require(field, value.is_finite(), Problem::NotFinite)
}

/// `Err(problem)` naming `field` unless `ok`.
///
/// # Errors
/// `problem`, when `ok` is false.
pub fn require(field: &'static str, ok: bool, problem: Problem) -> Result<(), Error> {
    if ok { Ok(()) } else { Err(Error { field, problem }) }
}
