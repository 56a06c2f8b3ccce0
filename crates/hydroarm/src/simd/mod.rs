//! The recursions' scalar type: one `f64`, or several states at once in SIMD lanes.
//!
//! The batch kernels evaluate [`LANES`](Real::LANES) states side by side: every quantity of
//! the recursion is a lane vector (structure of arrays), and every operation acts on all
//! lanes. The same generic code runs on plain `f64` for one state, so there is one recursion.
//!
//! The lane types are plain arrays with element-wise operations marked `#[inline(always)]`,
//! each written out lane by lane (never a loop over the lanes: thousands of those in every
//! inlined kernel cost LLVM four minutes of loop passes per build):
//! compiled inside a function with `#[target_feature(enable = "avx2,fma")]` or `"avx512f"`
//! (chosen at run time, [`dispatch`], by [`crate::algo::batch`]), LLVM turns each into one vector instruction.
//! Branches become masks: [`Real::select`] picks per lane, and a kernel that has two ways of
//! computing something computes the ones that some lane needs ([`Real::any`]).

pub mod math;
pub mod dispatch;

use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

/// A real number, or a vector of them evaluated lane by lane.
pub trait Real:
    Copy
    + Send
    + Sync
    + 'static
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
{
    /// Per-lane truth values.
    type Mask: Copy;
    /// Number of lanes.
    const LANES: usize;
    /// Every lane `x`.
    fn splat(x: f64) -> Self;
    /// Lane `k`.
    fn lane(self, k: usize) -> f64;
    /// From a function of the lane index.
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self;
    /// `self * b + c`: fused (one rounding) in the 4- and 8-lane types, which are compiled
    /// with FMA; two roundings in `f64` and `F64x2`, whose code may run without it.
    fn mul_add(self, b: Self, c: Self) -> Self;
    /// Square root.
    fn sqrt(self) -> Self;
    /// Absolute value.
    fn abs(self) -> Self;
    /// Larger of the two (`other` where `self` is NaN).
    fn max(self, other: Self) -> Self;
    /// Sine and cosine (to about 1 ulp; any finite argument), by [`math::sin_cos`].
    fn sin_cos(self) -> (Self, Self);
    /// Natural logarithm of a positive argument (to about 1 ulp).
    fn ln(self) -> Self;
    /// `self >= other`, lane by lane.
    fn ge(self, other: Self) -> Self::Mask;
    /// `self <= other`, lane by lane.
    fn le(self, other: Self) -> Self::Mask;
    /// Both masks.
    fn and(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    /// Either mask.
    fn or(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    /// The complement.
    fn not(a: Self::Mask) -> Self::Mask;
    /// `a` where `m`, else `b`.
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;
    /// Whether any lane of `m` is set.
    fn any(m: Self::Mask) -> bool;
    /// Whether every lane of `m` is set.
    fn all(m: Self::Mask) -> bool;
    /// Zero.
    #[inline(always)]
    fn zero() -> Self {
        Self::splat(0.0)
    }
    /// `self * c` for a constant of the model.
    #[inline(always)]
    fn scale(self, c: f64) -> Self {
        self * Self::splat(c)
    }
}

impl Real for f64 {
    type Mask = bool;
    const LANES: usize = 1;
    #[inline(always)]
    fn splat(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn lane(self, _k: usize) -> f64 {
        self
    }
    #[inline(always)]
    fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
        f(0)
    }
    #[inline(always)]
    fn mul_add(self, b: Self, c: Self) -> Self {
        self * b + c
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        f64::max(self, other)
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        // the lanes' branch-free fdlibm kernels, one lane: inlined, a few dozen instructions
        // where libm's `sincos` call costs several hundred (to about 1 ulp either way)
        let (s, c) = math::sin_cos([self]);
        (s[0], c[0])
    }
    #[inline(always)]
    fn ln(self) -> Self {
        f64::ln(self)
    }
    #[inline(always)]
    fn ge(self, other: Self) -> bool {
        self >= other
    }
    #[inline(always)]
    fn le(self, other: Self) -> bool {
        self <= other
    }
    #[inline(always)]
    fn and(a: bool, b: bool) -> bool {
        a && b
    }
    #[inline(always)]
    fn or(a: bool, b: bool) -> bool {
        a || b
    }
    #[inline(always)]
    fn not(a: bool) -> bool {
        !a
    }
    #[inline(always)]
    fn select(m: bool, a: Self, b: Self) -> Self {
        if m {
            a
        } else {
            b
        }
    }
    #[inline(always)]
    fn any(m: bool) -> bool {
        m
    }
    #[inline(always)]
    fn all(m: bool) -> bool {
        m
    }
}

/// A lane mask: all bits set in a lane that is true.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Mask<const W: usize>(pub [u64; W]);

/// `self` op `b` lane by lane, written out for each lane index `$k` (straight-line code:
/// a loop `for k in 0..W` per operation would leave LLVM thousands of loops to rotate and
/// unroll in every inlined kernel, minutes of compile time, for the same instructions).
/// (`math::each` does the same for code generic over `W`, by a `match` on it; used here,
/// for every lane operation of every kernel, it brought the crate's build from 56 s back
/// to 3 min 45 s.)
macro_rules! lanewise {
    ([$($k:literal)*], $a:expr, |$x:ident| $e:expr) => {{
        let a = $a.0;
        Self([$({
            let $x = a[$k];
            $e
        }),*])
    }};
    ([$($k:literal)*], $a:expr, $b:expr, |$x:ident, $y:ident| $e:expr) => {{
        let (a, b) = ($a.0, $b.0);
        Self([$({
            let ($x, $y) = (a[$k], b[$k]);
            $e
        }),*])
    }};
}

/// A comparison lane by lane, as a mask.
macro_rules! lanemask {
    ([$($k:literal)*], $a:expr, $b:expr, |$x:ident, $y:ident| $e:expr) => {{
        let (a, b) = ($a.0, $b.0);
        Mask([$({
            let ($x, $y) = (a[$k], b[$k]);
            if $e { !0 } else { 0 }
        }),*])
    }};
}

macro_rules! lanes_type {
    ($name:ident, $w:literal, [$($k:literal)*], $align:literal, $fused:literal) => {
        #[doc = concat!($w, " `f64` lanes.")]
        #[derive(Clone, Copy, Debug, PartialEq)]
        #[repr(C, align($align))]
        pub struct $name(pub [f64; $w]);

        impl Add for $name {
            type Output = Self;
            #[inline(always)]
            fn add(self, b: Self) -> Self {
                lanewise!([$($k)*], self, b, |x, y| x + y)
            }
        }
        impl Sub for $name {
            type Output = Self;
            #[inline(always)]
            fn sub(self, b: Self) -> Self {
                lanewise!([$($k)*], self, b, |x, y| x - y)
            }
        }
        impl Mul for $name {
            type Output = Self;
            #[inline(always)]
            fn mul(self, b: Self) -> Self {
                lanewise!([$($k)*], self, b, |x, y| x * y)
            }
        }
        impl Div for $name {
            type Output = Self;
            #[inline(always)]
            fn div(self, b: Self) -> Self {
                lanewise!([$($k)*], self, b, |x, y| x / y)
            }
        }
        impl Neg for $name {
            type Output = Self;
            #[inline(always)]
            fn neg(self) -> Self {
                lanewise!([$($k)*], self, |x| -x)
            }
        }
        impl AddAssign for $name {
            #[inline(always)]
            fn add_assign(&mut self, b: Self) {
                *self = *self + b;
            }
        }
        impl SubAssign for $name {
            #[inline(always)]
            fn sub_assign(&mut self, b: Self) {
                *self = *self - b;
            }
        }
        impl MulAssign for $name {
            #[inline(always)]
            fn mul_assign(&mut self, b: Self) {
                *self = *self * b;
            }
        }

        impl Real for $name {
            type Mask = Mask<$w>;
            const LANES: usize = $w;
            #[inline(always)]
            fn splat(x: f64) -> Self {
                $name([x; $w])
            }
            #[inline(always)]
            fn lane(self, k: usize) -> f64 {
                self.0[k]
            }
            #[inline(always)]
            fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
                // not `std::array::from_fn`, which is not inlined into target-feature code
                $name([$(f($k)),*])
            }
            #[inline(always)]
            fn mul_add(self, b: Self, c: Self) -> Self {
                let (a, b, c) = (self.0, b.0, c.0);
                $name([$(if $fused { a[$k].mul_add(b[$k], c[$k]) } else { a[$k] * b[$k] + c[$k] }),*])
            }
            #[inline(always)]
            fn sqrt(self) -> Self {
                lanewise!([$($k)*], self, |x| x.sqrt())
            }
            #[inline(always)]
            fn abs(self) -> Self {
                lanewise!([$($k)*], self, |x| x.abs())
            }
            #[inline(always)]
            fn max(self, b: Self) -> Self {
                // `x >= y ? x : y` per lane is one `vmaxpd`; NaN in `self` gives `b`
                lanewise!([$($k)*], self, b, |x, y| if x >= y { x } else { y })
            }
            #[inline(always)]
            fn sin_cos(self) -> (Self, Self) {
                let (s, c) = math::sin_cos(self.0);
                ($name(s), $name(c))
            }
            #[inline(always)]
            fn ln(self) -> Self {
                $name(math::ln(self.0))
            }
            #[inline(always)]
            fn ge(self, b: Self) -> Mask<$w> {
                lanemask!([$($k)*], self, b, |x, y| x >= y)
            }
            #[inline(always)]
            fn le(self, b: Self) -> Mask<$w> {
                lanemask!([$($k)*], self, b, |x, y| x <= y)
            }
            #[inline(always)]
            fn and(a: Mask<$w>, b: Mask<$w>) -> Mask<$w> {
                Mask([$(a.0[$k] & b.0[$k]),*])
            }
            #[inline(always)]
            fn or(a: Mask<$w>, b: Mask<$w>) -> Mask<$w> {
                Mask([$(a.0[$k] | b.0[$k]),*])
            }
            #[inline(always)]
            fn not(a: Mask<$w>) -> Mask<$w> {
                Mask([$(!a.0[$k]),*])
            }
            #[inline(always)]
            fn select(m: Mask<$w>, a: Self, b: Self) -> Self {
                $name([$(f64::from_bits((a.0[$k].to_bits() & m.0[$k]) | (b.0[$k].to_bits() & !m.0[$k]))),*])
            }
            #[inline(always)]
            fn any(m: Mask<$w>) -> bool {
                ($(m.0[$k])|*) != 0
            }
            #[inline(always)]
            fn all(m: Mask<$w>) -> bool {
                ($(m.0[$k])&*) == !0
            }
        }
    };
}

lanes_type!(F64x2, 2, [0 1], 16, false);
lanes_type!(F64x4, 4, [0 1 2 3], 32, true);
lanes_type!(F64x8, 8, [0 1 2 3 4 5 6 7], 64, true);

/// Two lane vectors side by side, operated on together: `2 × T::LANES` lanes. A kernel run on
/// a pair (two cylinders' drag, say) issues each operation for both halves back to back, so
/// that two independent chains of slow operations (square roots, divisions) overlap.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pair<T>(pub T, pub T);

macro_rules! pair_op {
    ($tr:ident, $f:ident, $tra:ident, $fa:ident, $op:tt) => {
        impl<T: Real> std::ops::$tr for Pair<T> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, b: Self) -> Self {
                Pair(self.0 $op b.0, self.1 $op b.1)
            }
        }
        impl<T: Real> std::ops::$tra for Pair<T> {
            #[inline(always)]
            fn $fa(&mut self, b: Self) {
                *self = *self $op b;
            }
        }
    };
}
pair_op!(Add, add, AddAssign, add_assign, +);
pair_op!(Sub, sub, SubAssign, sub_assign, -);
pair_op!(Mul, mul, MulAssign, mul_assign, *);

impl<T: Real> Div for Pair<T> {
    type Output = Self;
    #[inline(always)]
    fn div(self, b: Self) -> Self {
        Pair(self.0 / b.0, self.1 / b.1)
    }
}

impl<T: Real> Neg for Pair<T> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Pair(-self.0, -self.1)
    }
}

impl<T: Real> Real for Pair<T> {
    type Mask = (T::Mask, T::Mask);
    const LANES: usize = 2 * T::LANES;
    #[inline(always)]
    fn splat(x: f64) -> Self {
        Pair(T::splat(x), T::splat(x))
    }
    #[inline(always)]
    fn lane(self, k: usize) -> f64 {
        if k < T::LANES {
            self.0.lane(k)
        } else {
            self.1.lane(k - T::LANES)
        }
    }
    #[inline(always)]
    fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
        let a = T::from_fn(&mut f);
        Pair(a, T::from_fn(|k| f(k + T::LANES)))
    }
    #[inline(always)]
    fn mul_add(self, b: Self, c: Self) -> Self {
        Pair(self.0.mul_add(b.0, c.0), self.1.mul_add(b.1, c.1))
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        Pair(self.0.sqrt(), self.1.sqrt())
    }
    #[inline(always)]
    fn abs(self) -> Self {
        Pair(self.0.abs(), self.1.abs())
    }
    #[inline(always)]
    fn max(self, b: Self) -> Self {
        Pair(self.0.max(b.0), self.1.max(b.1))
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        let ((s0, c0), (s1, c1)) = (self.0.sin_cos(), self.1.sin_cos());
        (Pair(s0, s1), Pair(c0, c1))
    }
    #[inline(always)]
    fn ln(self) -> Self {
        Pair(self.0.ln(), self.1.ln())
    }
    #[inline(always)]
    fn ge(self, b: Self) -> Self::Mask {
        (self.0.ge(b.0), self.1.ge(b.1))
    }
    #[inline(always)]
    fn le(self, b: Self) -> Self::Mask {
        (self.0.le(b.0), self.1.le(b.1))
    }
    #[inline(always)]
    fn and(a: Self::Mask, b: Self::Mask) -> Self::Mask {
        (T::and(a.0, b.0), T::and(a.1, b.1))
    }
    #[inline(always)]
    fn or(a: Self::Mask, b: Self::Mask) -> Self::Mask {
        (T::or(a.0, b.0), T::or(a.1, b.1))
    }
    #[inline(always)]
    fn not(a: Self::Mask) -> Self::Mask {
        (T::not(a.0), T::not(a.1))
    }
    #[inline(always)]
    fn select(m: Self::Mask, a: Self, b: Self) -> Self {
        Pair(T::select(m.0, a.0, b.0), T::select(m.1, a.1, b.1))
    }
    #[inline(always)]
    fn any(m: Self::Mask) -> bool {
        T::any(m.0) || T::any(m.1)
    }
    #[inline(always)]
    fn all(m: Self::Mask) -> bool {
        T::all(m.0) && T::all(m.1)
    }
}
