//! The few operations of a real number that the maths shared by the trainer (f64, at
//! calibration) and the estimator (f32, at run time) needs: one implementation of that maths
//! for both, so that what the trainer calibrates is what the estimator computes.

use core::ops::{Add, Div, Mul, Sub};

/// A real number: `f32` or `f64`.
pub trait Real:
    Copy
    + PartialOrd
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
{
    /// 0.
    const ZERO: Self;
    /// 1.
    const ONE: Self;
    /// A count, exactly.
    fn from_count(n: u16) -> Self;
}

impl Real for f32 {
    const ZERO: f32 = 0.0;
    const ONE: f32 = 1.0;
    #[inline(always)]
    fn from_count(n: u16) -> f32 {
        f32::from(n)
    }
}

impl Real for f64 {
    const ZERO: f64 = 0.0;
    const ONE: f64 = 1.0;
    #[inline(always)]
    fn from_count(n: u16) -> f64 {
        f64::from(n)
    }
}
