//! Lane-wise `sin_cos` and `ln` on `[f64; W]`, written so that LLVM vectorises them.
//!
//! Everything on the hot path is arithmetic, comparisons turned into bit masks and integer
//! operations on the `u64` bits of the lanes: no calls into `std`'s `sin`/`cos`/`ln`, no
//! branches, no float↔int `as` casts (packed 64-bit conversions need AVX-512DQ). Inside a
//! function compiled with `avx2,fma` or `avx512f` each step becomes one vector instruction
//! on all lanes. (No `mul_add`: without the `fma` feature that is a library call, and plain
//! products and sums give the same results on every target.)
//!
//! The algorithms are fdlibm's (Sun Microsystems, 1993, freely redistributable):
//! `sin_cos` reduces by π/2 with the three-part Cody–Waite constants of `e_rem_pio2.c` and
//! evaluates the `k_sin.c` / `k_cos.c` polynomials on [-π/4, π/4]; `ln` is `e_log.c`. Both
//! are within about 1 ulp of the correctly rounded result (the tests compare with `std`).
//!
//! Lanes outside the fast path (|x| > 1e5 or non-finite for `sin_cos`; anything but a
//! positive normal number for `ln`) are detected with one mask test and recomputed by
//! `std` in a cold scalar loop, so every argument gets `std`'s answer there.

// fdlibm's constants as printed in its sources (the tests check their bits)
#![allow(clippy::excessive_precision, clippy::approx_constant)]
// plain index loops over the lanes are the form LLVM vectorises
#![allow(clippy::needless_range_loop)]

/// `1.5 · 2^52`: `y + MAGIC` rounds `y` (|y| < 2^51) to an integer held in the low bits.
const MAGIC: f64 = 6755399441055744.0;
/// `2^52`, the value of the bits `0x4330000000000000`.
const TWO52: f64 = 4503599627370496.0;

/// Arguments up to this size take the vector path of [`sin_cos`].
const SIN_COS_MAX: f64 = 1e5;

// e_rem_pio2.c: 2/π, and π/2 in three 33-bit parts with the tails after each (the first
// two tails are only checked in the tests: the reduction uses all three parts).
const INVPIO2: f64 = 6.36619772367581382433e-01; // 0x3FE45F30, 0x6DC9C883
const PIO2_1: f64 = 1.57079632673412561417e+00; // 0x3FF921FB, 0x54400000
#[cfg(test)]
const PIO2_1T: f64 = 6.07710050650619224932e-11; // 0x3DD0B461, 0x1A626331
const PIO2_2: f64 = 6.07710050630396597660e-11; // 0x3DD0B461, 0x1A600000
#[cfg(test)]
const PIO2_2T: f64 = 2.02226624879595063154e-21; // 0x3BA3198A, 0x2E037073
const PIO2_3: f64 = 2.02226624871116645580e-21; // 0x3BA3198A, 0x2E000000
const PIO2_3T: f64 = 8.47842766036889956997e-32; // 0x397B839A, 0x252049C1

// k_sin.c
const S1: f64 = -1.66666666666666324348e-01; // 0xBFC55555, 0x55555549
const S2: f64 = 8.33333333332248946124e-03; // 0x3F811111, 0x1110F8A6
const S3: f64 = -1.98412698298579493134e-04; // 0xBF2A01A0, 0x19C161D5
const S4: f64 = 2.75573137070700676789e-06; // 0x3EC71DE3, 0x57B1FE7D
const S5: f64 = -2.50507602534068634195e-08; // 0xBE5AE5E6, 0x8A2B9CEB
const S6: f64 = 1.58969099521155010221e-10; // 0x3DE5D93A, 0x5ACFD57C

// k_cos.c
const C1: f64 = 4.16666666666666019037e-02; // 0x3FA55555, 0x5555554C
const C2: f64 = -1.38888888888741095749e-03; // 0xBF56C16C, 0x16C15177
const C3: f64 = 2.48015872894767294178e-05; // 0x3EFA01A0, 0x19CB1590
const C4: f64 = -2.75573143513906633035e-07; // 0xBE927E4F, 0x809C52AD
const C5: f64 = 2.08757232129817482790e-09; // 0x3E21EE9E, 0xBDB4B1C4
const C6: f64 = -1.13596475577881948265e-11; // 0xBDA8FAE9, 0xBE8838D4

// e_log.c
const LN2_HI: f64 = 6.93147180369123816490e-01; // 0x3FE62E42, 0xFEE00000
const LN2_LO: f64 = 1.90821492927058770002e-10; // 0x3DEA39EF, 0x35793C76
const LG1: f64 = 6.666666666666735130e-01; // 0x3FE55555, 0x55555593
const LG2: f64 = 3.999999999940941908e-01; // 0x3FD99999, 0x9997FA04
const LG3: f64 = 2.857142874366239149e-01; // 0x3FD24924, 0x94229359
const LG4: f64 = 2.222219843214978396e-01; // 0x3FCC71C5, 0x1D8E78AF
const LG5: f64 = 1.818357216161805012e-01; // 0x3FC74664, 0x96CB03DE
const LG6: f64 = 1.531383769920937332e-01; // 0x3FC39A09, 0xD078C69F
const LG7: f64 = 1.479819860511658591e-01; // 0x3FC2F112, 0xDF3E5244

// Lane vectors for the algorithms below: every operation is one arithmetic, compare or bit
// operation per lane, written out lane by lane ([`each`]), which LLVM turns into one vector
// instruction (a whole algorithm in one loop body is too big to unroll at W = 8, and then
// stays scalar). Operator order is the scalar one, so results are the same for every W.

/// `[f(0), f(1), …, f(W - 1)]`, written out for the lane counts the lane types have (1, 2,
/// 4, 8): `W` is a constant, so one arm remains, straight-line code. (A loop per operation
/// would leave LLVM thousands of loops to rotate and unroll in every kernel that inlines
/// these, minutes of compile time, for the same instructions.)
#[inline(always)]
fn each<T: Copy + Default, const W: usize>(mut f: impl FnMut(usize) -> T) -> [T; W] {
    let mut o = [T::default(); W];
    macro_rules! set {
        ($($k:literal)*) => {{ $(o[$k] = f($k);)* }};
    }
    match W {
        1 => set!(0),
        2 => set!(0 1),
        4 => set!(0 1 2 3),
        8 => set!(0 1 2 3 4 5 6 7),
        _ => {
            for (k, x) in o.iter_mut().enumerate() {
                *x = f(k);
            }
        }
    }
    o
}

/// `W` doubles.
#[derive(Clone, Copy)]
struct F<const W: usize>([f64; W]);

/// `W` 64-bit words: bit patterns of doubles, small integers, or masks (all ones = true).
#[derive(Clone, Copy)]
struct U<const W: usize>([u64; W]);

impl<const W: usize> F<W> {
    #[inline(always)]
    fn splat(x: f64) -> Self {
        F([x; W])
    }
    #[inline(always)]
    fn map(self, f: impl Fn(f64) -> f64) -> Self {
        F(each(|k| f(self.0[k])))
    }
    #[inline(always)]
    fn zip(self, b: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        F(each(|k| f(self.0[k], b.0[k])))
    }
    #[inline(always)]
    fn cmp(self, b: Self, f: impl Fn(f64, f64) -> bool) -> U<W> {
        U(each(|k| if f(self.0[k], b.0[k]) { !0 } else { 0 }))
    }
    #[inline(always)]
    fn abs(self) -> Self {
        self.map(f64::abs)
    }
    /// Mask of `self <= b` (false for NaN).
    #[inline(always)]
    fn le(self, b: f64) -> U<W> {
        self.cmp(F::splat(b), |x, y| x <= y)
    }
    /// Mask of `self >= b` (false for NaN).
    #[inline(always)]
    fn ge(self, b: f64) -> U<W> {
        self.cmp(F::splat(b), |x, y| x >= y)
    }
    #[inline(always)]
    fn to_bits(self) -> U<W> {
        U(each(|k| self.0[k].to_bits()))
    }
}

impl<const W: usize> U<W> {
    #[inline(always)]
    fn splat(x: u64) -> Self {
        U([x; W])
    }
    #[inline(always)]
    fn zip(self, b: Self, f: impl Fn(u64, u64) -> u64) -> Self {
        U(each(|k| f(self.0[k], b.0[k])))
    }
    #[inline(always)]
    fn as_f64(self) -> F<W> {
        F(each(|k| f64::from_bits(self.0[k])))
    }
    /// All ones where the word is non-zero.
    #[inline(always)]
    fn nonzero(self) -> Self {
        U(each(|k| if self.0[k] != 0 { !0 } else { 0 }))
    }
    /// `a` where the mask is set, else `b`.
    #[inline(always)]
    fn select(self, a: F<W>, b: F<W>) -> F<W> {
        ((a.to_bits() & self) | (b.to_bits() & !self)).as_f64()
    }
    /// Whether any word is non-zero.
    #[inline(always)]
    fn any(self) -> bool {
        // straight-line for the lane types' counts, as in [`each`]
        let m = self.0;
        let acc = match W {
            1 => m[0],
            2 => m[0] | m[1],
            4 => (m[0] | m[1]) | (m[2] | m[3]),
            8 => ((m[0] | m[1]) | (m[2] | m[3])) | ((m[4] | m[5]) | (m[6] | m[7])),
            _ => m.iter().fold(0, |acc, x| acc | x),
        };
        acc != 0
    }
}

macro_rules! ops {
    ($t:ident, $s:ty, $($tr:ident $f:ident $e:expr;)*) => {$(
        impl<const W: usize> std::ops::$tr for $t<W> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, b: Self) -> Self {
                self.zip(b, $e)
            }
        }
        impl<const W: usize> std::ops::$tr<$s> for $t<W> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, b: $s) -> Self {
                self.zip($t::splat(b), $e)
            }
        }
        impl<const W: usize> std::ops::$tr<$t<W>> for $s {
            type Output = $t<W>;
            #[inline(always)]
            fn $f(self, b: $t<W>) -> $t<W> {
                $t::splat(self).zip(b, $e)
            }
        }
    )*};
}

ops!(F, f64,
    Add add |x, y| x + y;
    Sub sub |x, y| x - y;
    Mul mul |x, y| x * y;
    Div div |x, y| x / y;
);
ops!(U, u64,
    Add add |x, y| x.wrapping_add(y);
    BitAnd bitand |x, y| x & y;
    BitOr bitor |x, y| x | y;
    BitXor bitxor |x, y| x ^ y;
);

impl<const W: usize> std::ops::Not for U<W> {
    type Output = Self;
    #[inline(always)]
    fn not(self) -> Self {
        self ^ !0u64
    }
}
impl<const W: usize> std::ops::Shl<u32> for U<W> {
    type Output = Self;
    #[inline(always)]
    fn shl(self, n: u32) -> Self {
        self.zip(U::splat(0), |x, _| x << n)
    }
}
impl<const W: usize> std::ops::Shr<u32> for U<W> {
    type Output = Self;
    #[inline(always)]
    fn shr(self, n: u32) -> Self {
        self.zip(U::splat(0), |x, _| x >> n)
    }
}

/// Sine and cosine of each lane.
///
/// |x| ≤ 1e5: reduced by π/2 (fdlibm's three-part Cody–Waite, good to well beyond the
/// worst case in that range) and fdlibm's kernels, to about 1 ulp. Larger or non-finite
/// lanes: `std` (NaN for NaN and ±∞).
#[inline(always)]
pub fn sin_cos<const W: usize>(x: [f64; W]) -> ([f64; W], [f64; W]) {
    let xv = F(x);
    // NaN fails the comparison too
    let slow = !xv.abs().le(SIN_COS_MAX);

    // n = round(x·2/π) with its integer in the low bits of `t`
    let t = xv * INVPIO2 + MAGIC;
    let n = t.to_bits();
    let fnn = t - MAGIC;

    // x - n·π/2 as y0 + y1, π/2 taken to 152 bits in e_rem_pio2.c's parts (its "medium"
    // case with all three rounds, valid far beyond 1e5). x - n·pio2_1 is exact (Sterbenz),
    // each n·pio2_i is exact (33-bit parts, |n| < 2^17), and the error of each later
    // subtraction is recovered exactly and carried in the tail.
    let r1 = xv - fnn * PIO2_1;
    let p2 = fnn * PIO2_2;
    let r2 = r1 - p2;
    let e2 = (r1 - r2) - p2;
    let p3 = fnn * PIO2_3;
    let r3 = r2 - p3;
    let e3 = (r2 - r3) - p3;
    // written as a subtraction so that x = -0 keeps its sign
    let w = fnn * PIO2_3T - (e2 + e3);
    let y0 = r3 - w;
    let y1 = (r3 - y0) - w;

    // __kernel_sin(y0, y1, 1)
    let z = y0 * y0;
    let v = z * y0;
    let rs = S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)));
    let sin_r = y0 - ((z * (0.5 * y1 - v * rs) - y1) - v * S1);

    // __kernel_cos(y0, y1), in FreeBSD's form without branches
    let zz = z * z;
    let rc = z * (C1 + z * (C2 + z * C3)) + zz * zz * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let wc = 1.0 - hz;
    let cos_r = wc + (((1.0 - wc) - hz) + (z * rc - y0 * y1));

    // quadrant n mod 4: (sin, cos) = (S, C), (C, -S), (-S, -C), (-C, S)
    let swap = (n & 1).nonzero();
    let sin_sign = (n & 2) << 62;
    let cos_sign = ((n + 1) & 2) << 62;
    let mut s = (swap.select(cos_r, sin_r).to_bits() ^ sin_sign).as_f64().0;
    let mut c = (swap.select(sin_r, cos_r).to_bits() ^ cos_sign).as_f64().0;
    if slow.any() {
        sin_cos_slow(&x, &mut s, &mut c);
    }
    (s, c)
}

/// Whether [`sin_cos`] takes the vector path for `x` (false for NaN).
#[inline(always)]
fn fast_sin_cos(x: f64) -> bool {
    x.abs() <= SIN_COS_MAX
}

/// Lanes of [`sin_cos`] off the fast path, one at a time through `std`.
#[cold]
#[inline(never)]
fn sin_cos_slow<const W: usize>(x: &[f64; W], s: &mut [f64; W], c: &mut [f64; W]) {
    for k in 0..W {
        if !fast_sin_cos(x[k]) {
            (s[k], c[k]) = x[k].sin_cos();
        }
    }
}

/// Natural logarithm of each lane.
///
/// Positive normal lanes: fdlibm's `e_log.c` without its branches, to about 1 ulp. Any other
/// lane (0, subnormal, negative, ∞, NaN): `std`, so -∞ for ±0 and NaN for negatives.
#[inline(always)]
pub fn ln<const W: usize>(x: [f64; W]) -> [f64; W] {
    let xv = F(x);
    let slow = !(xv.ge(f64::MIN_POSITIVE) & xv.le(f64::MAX));

    // x = 2^k · m with m in [√2/2, √2): the mantissa bits get exponent 0, or -1 (and k + 1)
    // when they are at least those of √2 (fdlibm's carry of 0x95f64 into the exponent)
    let u = xv.to_bits();
    let frac = u & 0x000f_ffff_ffff_ffff;
    let half = (frac + 0x0009_5f64_0000_0000) & 0x0010_0000_0000_0000;
    let m = (frac | (half ^ 0x3ff0_0000_0000_0000)).as_f64();
    // biased exponent (+1 where m was halved) to a double: it is small and non-negative
    let e = (u >> 52) + (half >> 52);
    let dk = ((e | 0x4330_0000_0000_0000).as_f64() - TWO52) - 1023.0;

    // log(1 + f) = f - hfsq + s·(hfsq + R), s = f/(2 + f), R the Lg polynomial in s²: e_log.c's
    // general formula for every lane (its special cases for small |f| only save time)
    let f = m - 1.0;
    let hfsq = 0.5 * f * f;
    let s = f / (2.0 + f);
    let z = s * s;
    let w = z * z;
    // e_log.c's two halves in Estrin's order (w² alongside the inner pairs): three products
    // and sums after w instead of four, on the longest chain of the drag kernel
    let w2 = w * w;
    let t1 = w * LG2 + w2 * (LG4 + w * LG6);
    let t2 = z * ((LG1 + w * LG3) + w2 * (LG5 + w * LG7));
    let r = t2 + t1;
    let mut out = (dk * LN2_HI - ((hfsq - (s * (hfsq + r) + dk * LN2_LO)) - f)).0;
    if slow.any() {
        ln_slow(&x, &mut out);
    }
    out
}

/// Whether [`ln`] takes the vector path for `x`: positive, normal and finite.
#[inline(always)]
fn fast_ln(x: f64) -> bool {
    (f64::MIN_POSITIVE..=f64::MAX).contains(&x)
}

/// Lanes of [`ln`] off the fast path, one at a time through `std`.
#[cold]
#[inline(never)]
fn ln_slow<const W: usize>(x: &[f64; W], out: &mut [f64; W]) {
    for k in 0..W {
        if !fast_ln(x[k]) {
            out[k] = x[k].ln();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic pseudo-random numbers (Knuth's MMIX LCG, top 53 bits).
    struct Lcg(u64);
    impl Lcg {
        fn unit(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
        fn uniform(&mut self, a: f64, b: f64) -> f64 {
            a + (b - a) * self.unit()
        }
        /// |x| log-uniform in [lo, hi], random sign.
        fn log_uniform(&mut self, lo: f64, hi: f64, signed: bool) -> f64 {
            let m = (lo.ln() + (hi.ln() - lo.ln()) * self.unit()).exp();
            if signed && self.unit() < 0.5 {
                -m
            } else {
                m
            }
        }
    }

    fn up(x: f64, n: i64) -> f64 {
        // n ulps towards +∞ (x > 0)
        f64::from_bits((x.to_bits() as i64 + n) as u64)
    }

    /// Position of `x` on the ordered line of doubles (±0 the same).
    fn ord(x: f64) -> i128 {
        let b = x.to_bits() as i64;
        if b < 0 {
            i64::MIN as i128 - b as i128
        } else {
            b as i128
        }
    }

    /// Distance in ulps; 0 for two NaNs, huge for one.
    fn ulps(a: f64, b: f64) -> u64 {
        match (a.is_nan(), b.is_nan()) {
            (true, true) => 0,
            (false, false) => (ord(a) - ord(b)).unsigned_abs() as u64,
            _ => u64::MAX,
        }
    }

    fn same(a: f64, b: f64) -> bool {
        a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
    }

    /// Runs `xs` through `f` W at a time (the last chunk padded), returns the lane results.
    fn lanes<const W: usize, T: Copy>(xs: &[f64], f: impl Fn([f64; W]) -> [T; W]) -> Vec<T> {
        let mut out = Vec::with_capacity(xs.len() + W);
        for chunk in xs.chunks(W) {
            let mut a = [0.5; W];
            a[..chunk.len()].copy_from_slice(chunk);
            out.extend_from_slice(&f(a)[..chunk.len()]);
        }
        out
    }

    /// Shuffles deterministically, so fast and slow lanes share vectors.
    fn shuffle(xs: &mut [f64], rng: &mut Lcg) {
        for i in (1..xs.len()).rev() {
            let j = (rng.unit() * (i + 1) as f64) as usize;
            xs.swap(i, j.min(i));
        }
    }

    fn sin_cos_points() -> Vec<f64> {
        let mut rng = Lcg(0x5eed_0001);
        let mut xs = vec![
            0.0,
            -0.0,
            f64::from_bits(1),
            -f64::from_bits(1),
            1e-310,
            -1e-310,
            f64::MIN_POSITIVE,
            1e-300,
            -1e-300,
            1e-20,
            -1e-20,
            7.450580596923828e-9, // 2^-27
            1e-8,
            -1e-8,
            1e-4,
            0.5,
            1.0,
            -1.0,
            2.0,
            3.0,
            1e5,
            -1e5,
            99999.99999999999,
            // fallback lanes
            up(1e5, 1),
            -up(1e5, 1),
            1e6,
            1e8,
            -1e8,
            1e15,
            1e22,
            1e300,
            -1e300,
            f64::MAX,
            -f64::MAX,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            -f64::NAN,
        ];
        // multiples of π/4 and π/2, a few ulps and small offsets either side
        for j in -800i64..=800 {
            let a = j as f64 * std::f64::consts::FRAC_PI_4;
            for d in [-1e-6, -1e-12, 1e-12, 1e-6] {
                xs.push(a + d);
            }
            if a != 0.0 {
                for n in -3..=3 {
                    xs.push(up(a.abs(), n).copysign(a));
                }
            }
        }
        // every multiple of π/2 up to 1e5 (the cancellation cases of the reduction)
        let mut n = 1.0;
        while n * std::f64::consts::FRAC_PI_2 <= 1e5 {
            let a = n * std::f64::consts::FRAC_PI_2;
            for d in -2..=2 {
                let x = up(a, d);
                if x <= 1e5 {
                    xs.push(x);
                    xs.push(-x);
                }
            }
            n += 1.0;
        }
        for _ in 0..100_000 {
            xs.push(rng.uniform(-10.0, 10.0));
            xs.push(rng.uniform(-1e5, 1e5));
            xs.push(rng.log_uniform(1e-300, 1e5, true));
        }
        for _ in 0..2000 {
            xs.push(rng.log_uniform(1e5, 1e300, true));
        }
        shuffle(&mut xs, &mut rng);
        xs
    }

    fn check_sin_cos<const W: usize>(xs: &[f64]) -> (u64, f64) {
        let got = lanes::<W, (f64, f64)>(xs, |a| {
            let (s, c) = sin_cos(a);
            std::array::from_fn(|k| (s[k], c[k]))
        });
        let (mut max_ulps, mut max_abs) = (0u64, 0.0f64);
        for (&x, &(s, c)) in xs.iter().zip(&got) {
            let (es, ec) = x.sin_cos();
            if !fast_sin_cos(x) {
                assert!(
                    same(s, es) && same(c, ec),
                    "W={W} x={x:e}: ({s:e}, {c:e}) vs std ({es:e}, {ec:e})"
                );
                continue;
            }
            for (name, v, e) in [("sin", s, es), ("cos", c, ec)] {
                let u = ulps(v, e);
                let abs = (v - e).abs();
                // near a zero of the function the reference's own rounding is far below
                // the accuracy the argument can carry: allow 3e-16 absolute there
                assert!(
                    u <= 2 || (e.abs() < 1e-3 && abs <= 3e-16),
                    "W={W} {name}({x:e}) = {v:e}, std {e:e}: {u} ulps, {abs:e} absolute"
                );
                max_ulps = max_ulps.max(u);
                max_abs = max_abs.max(abs);
            }
            if x == 0.0 {
                assert_eq!(s.to_bits(), x.to_bits(), "sin of signed zero");
                assert_eq!(c, 1.0);
            }
        }
        (max_ulps, max_abs)
    }

    #[test]
    fn sin_cos_matches_std() {
        let xs = sin_cos_points();
        let r1 = check_sin_cos::<1>(&xs);
        let r2 = check_sin_cos::<2>(&xs);
        let r4 = check_sin_cos::<4>(&xs);
        let r8 = check_sin_cos::<8>(&xs);
        assert!(r1 == r2 && r2 == r4 && r4 == r8, "lane count changes the results");
        println!(
            "sin_cos over {} points: max {} ulps, max {:e} absolute",
            xs.len(),
            r1.0,
            r1.1
        );
        assert!(r1.1 <= 2.5e-16);
    }

    fn ln_points() -> Vec<f64> {
        let mut rng = Lcg(0x5eed_0002);
        let mut xs = vec![
            0.0,
            -0.0,
            -1.0,
            -1e-300,
            -f64::MIN_POSITIVE,
            f64::from_bits(1),
            1e-320,
            1e-310,
            up(f64::MIN_POSITIVE, -1), // largest subnormal
            f64::MIN_POSITIVE,
            up(f64::MIN_POSITIVE, 1),
            f64::MAX,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            -f64::NAN,
            1.0,
            1.0 + 1e-15,
            1.0 - 1e-15,
            1.0 + 1e-10,
            1.0 - 1e-10,
            1.0 + 1e-5,
            1.0 - 1e-5,
            std::f64::consts::E,
            10.0,
        ];
        // exact powers of two
        for e in -1022..=1023 {
            xs.push(2f64.powi(e));
        }
        // next to 1, and around √2 and √2/2 (where the mantissa is halved), at many scales
        for n in 1..=64 {
            xs.push(up(1.0, n));
            xs.push(up(1.0, -n));
        }
        for e in [-1000, -100, -3, -1, 0, 1, 2, 10, 100, 1000] {
            let scale = 2f64.powi(e);
            for base in [std::f64::consts::SQRT_2, std::f64::consts::FRAC_1_SQRT_2] {
                for n in -64..=64 {
                    xs.push(up(base, n * 1_000_000_000) * scale);
                    xs.push(up(base, n) * scale);
                }
            }
        }
        for _ in 0..200_000 {
            xs.push(rng.log_uniform(1e-300, 1e300, false));
            xs.push(rng.uniform(0.5, 2.0));
        }
        for _ in 0..1000 {
            xs.push(rng.log_uniform(5e-324, 2e-308, false)); // subnormal: fallback
            xs.push(-rng.log_uniform(1e-300, 1e300, false));
        }
        shuffle(&mut xs, &mut rng);
        xs
    }

    fn check_ln<const W: usize>(xs: &[f64]) -> u64 {
        let got = lanes::<W, f64>(xs, ln);
        let mut max_ulps = 0;
        for (&x, &v) in xs.iter().zip(&got) {
            let e = x.ln();
            if !fast_ln(x) {
                assert!(same(v, e), "W={W} ln({x:e}) = {v:e}, std {e:e}");
                continue;
            }
            let u = ulps(v, e);
            assert!(u <= 2, "W={W} ln({x:e}) = {v:e}, std {e:e}: {u} ulps");
            max_ulps = max_ulps.max(u);
            if x == 1.0 {
                assert_eq!(v.to_bits(), 0);
            }
        }
        max_ulps
    }

    #[test]
    fn ln_matches_std() {
        let xs = ln_points();
        let r = [
            check_ln::<1>(&xs),
            check_ln::<2>(&xs),
            check_ln::<4>(&xs),
            check_ln::<8>(&xs),
        ];
        assert!(r.iter().all(|&u| u == r[0]), "lane count changes the results");
        println!("ln over {} points: max {} ulps", xs.len(), r[0]);
        assert!(ln(std::array::from_fn::<f64, 4, _>(|_| 0.0))
            .iter()
            .all(|&v| v == f64::NEG_INFINITY));
        assert!(ln([-2.0; 8]).iter().all(|v| v.is_nan()));
    }

    #[test]
    fn constants_are_fdlibms() {
        // the hex words of e_rem_pio2.c, k_sin.c, k_cos.c and e_log.c
        let words: [(f64, u64); 25] = [
            (INVPIO2, 0x3FE45F30_6DC9C883),
            (PIO2_1, 0x3FF921FB_54400000),
            (PIO2_1T, 0x3DD0B461_1A626331),
            (PIO2_2, 0x3DD0B461_1A600000),
            (PIO2_2T, 0x3BA3198A_2E037073),
            (PIO2_3, 0x3BA3198A_2E000000),
            (PIO2_3T, 0x397B839A_252049C1),
            (S1, 0xBFC55555_55555549),
            (S2, 0x3F811111_1110F8A6),
            (S3, 0xBF2A01A0_19C161D5),
            (S4, 0x3EC71DE3_57B1FE7D),
            (S5, 0xBE5AE5E6_8A2B9CEB),
            (S6, 0x3DE5D93A_5ACFD57C),
            (C1, 0x3FA55555_5555554C),
            (C2, 0xBF56C16C_16C15177),
            (C3, 0x3EFA01A0_19CB1590),
            (C4, 0xBE927E4F_809C52AD),
            (C5, 0x3E21EE9E_BDB4B1C4),
            (C6, 0xBDA8FAE9_BE8838D4),
            (LN2_HI, 0x3FE62E42_FEE00000),
            (LN2_LO, 0x3DEA39EF_35793C76),
            (LG1, 0x3FE55555_55555593),
            (LG2, 0x3FD99999_9997FA04),
            (LG3, 0x3FD24924_94229359),
            (LG7, 0x3FC2F112_DF3E5244),
        ];
        for (v, w) in words {
            assert_eq!(v.to_bits(), w, "{v:e}");
        }
        assert_eq!(LG4.to_bits(), 0x3FCC71C5_1D8E78AF);
        assert_eq!(LG5.to_bits(), 0x3FC74664_96CB03DE);
        assert_eq!(LG6.to_bits(), 0x3FC39A09_D078C69F);
        // the parts of π/2 and their tails fit together
        assert_eq!(PIO2_1 + PIO2_1T, std::f64::consts::FRAC_PI_2);
        assert_eq!(PIO2_2 + PIO2_2T, PIO2_1T);
        assert_eq!(PIO2_3 + PIO2_3T, PIO2_2T);
        assert_eq!(LN2_HI + LN2_LO, std::f64::consts::LN_2);
        // the bit tricks
        assert_eq!((2.6f64 + MAGIC).to_bits() & 0xff, 3);
        assert_eq!((-2.6f64 + MAGIC).to_bits() & 3, (-3i64 as u64) & 3);
        assert_eq!(f64::from_bits(0x4330_0000_0000_0000 | 2046) - TWO52, 2046.0);
    }
}
