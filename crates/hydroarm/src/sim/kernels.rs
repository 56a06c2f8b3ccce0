//! The two dynamics calls of a simulation loop — the plant's forward dynamics (ABA) and the
//! controller's inverse dynamics (RNEA) — for one state of one model ([`Kernels::SCALAR`]) or
//! for a state and a model per SIMD lane ([`LaneKernels`]), each lane width compiled once with
//! its target features (the recursion inlined into it). The loops around them ([`super::simulate`]'s, [`super::lanes`]') are
//! generic over [`Real`] and light; only these calls need the vector instructions.

use crate::algo::aba::{aba_t, aba_unchecked};
use crate::algo::coeffs::LaneCoeffs;
use crate::algo::forces::Terms;
use crate::algo::rnea::{rnea_t, rnea_unchecked};
use crate::algo::Data;
use crate::model::Model;
use crate::simd::{F64x2, Real};
#[cfg(target_arch = "x86_64")]
use crate::simd::{F64x4, F64x8};

/// `q̈ = ABA(q, q̇, τ)` with the rotor inertias `armature` on the diagonal, into `data.qdd`.
type AbaKernel<T, C> = unsafe fn(&C, &mut Data<T>, &[T], &[T], &[T], Option<&[f64]>);
/// `τ = RNEA(q, q̇, q̈)` of `terms`, into `data.tau`.
type RneaKernel<T, C> = unsafe fn(&C, &mut Data<T>, &[T], &[T], &[T], Terms);

/// A simulation's dynamics calls at one lane width, over the coefficients `C` of one model
/// (one state) or of a model per lane ([`LaneCoeffs`]). One exists only for code this CPU
/// runs: the scalar and 2-lane ones anywhere, the wider ones made by an `unsafe` constructor
/// whose caller has checked the CPU's features.
pub(crate) struct Kernels<T: Real, C = Model> {
    aba: AbaKernel<T, C>,
    rnea: RneaKernel<T, C>,
}

/// The kernels of a lane group: a model per lane.
pub(crate) type LaneKernels<T> = Kernels<T, LaneCoeffs<T>>;

impl<T: Real, C> Clone for Kernels<T, C> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<T: Real, C> Copy for Kernels<T, C> {}

impl<T: Real, C> Kernels<T, C> {
    /// The plant's forward dynamics (see [`AbaKernel`]).
    #[inline(always)]
    pub fn aba(&self, coeffs: &C, data: &mut Data<T>, q: &[T], qd: &[T], tau: &[T], armature: Option<&[f64]>) {
        // SAFETY: a `Kernels` holds only kernels this CPU runs (its constructors).
        unsafe { (self.aba)(coeffs, data, q, qd, tau, armature) }
    }

    /// The controller's inverse dynamics (see [`RneaKernel`]).
    #[inline(always)]
    pub fn rnea(&self, coeffs: &C, data: &mut Data<T>, q: &[T], qd: &[T], qdd: &[T], terms: Terms) {
        // SAFETY: as above.
        unsafe { (self.rnea)(coeffs, data, q, qd, qdd, terms) }
    }
}

impl Kernels<f64> {
    /// One state: the checked entry points' own paths (AVX2 where the CPU has it, a
    /// floating base's state split off).
    pub const SCALAR: Kernels<f64> = Kernels { aba: aba_scalar, rnea: rnea_scalar };
}

fn aba_scalar(m: &Model, d: &mut Data, q: &[f64], qd: &[f64], tau: &[f64], armature: Option<&[f64]>) {
    aba_unchecked(m, d, q, qd, tau, None, armature)
}

fn rnea_scalar(m: &Model, d: &mut Data, q: &[f64], qd: &[f64], qdd: &[f64], terms: Terms) {
    rnea_unchecked(m, d, q, qd, qdd, None, terms)
}

impl LaneKernels<F64x2> {
    /// Two lanes (SSE2, which every x86-64 CPU runs; plain arrays elsewhere).
    pub const W2: LaneKernels<F64x2> = Kernels { aba: aba_w2, rnea: rnea_w2 };
}

type Lanes2 = LaneCoeffs<F64x2>;

fn aba_w2(c: &Lanes2, d: &mut Data<F64x2>, q: &[F64x2], qd: &[F64x2], tau: &[F64x2], armature: Option<&[f64]>) {
    aba_t(c, d, q, qd, tau, |_| None, armature, false)
}

fn rnea_w2(c: &Lanes2, d: &mut Data<F64x2>, q: &[F64x2], qd: &[F64x2], qdd: &[F64x2], terms: Terms) {
    rnea_t::<F64x2, true, Lanes2>(c, d, q, qd, qdd, |_| None, terms)
}

/// The two kernels of one lane type compiled with `features`: `aba` and `rnea` functions
/// (each `unsafe`: the CPU must run the features).
macro_rules! lane_kernels {
    ($aba:ident, $rnea:ident, $t:ty, $features:literal) => {
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = $features)]
        unsafe fn $aba(c: &LaneCoeffs<$t>, d: &mut Data<$t>, q: &[$t], qd: &[$t], tau: &[$t], armature: Option<&[f64]>) {
            aba_t(c, d, q, qd, tau, |_| None, armature, false)
        }

        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = $features)]
        unsafe fn $rnea(c: &LaneCoeffs<$t>, d: &mut Data<$t>, q: &[$t], qd: &[$t], qdd: &[$t], terms: Terms) {
            rnea_t::<$t, true, LaneCoeffs<$t>>(c, d, q, qd, qdd, |_| None, terms)
        }
    };
}

lane_kernels!(aba_w4, rnea_w4, F64x4, "avx2,fma");
lane_kernels!(aba_w8_avx2, rnea_w8_avx2, F64x8, "avx2,fma");
lane_kernels!(aba_w8, rnea_w8, F64x8, "avx512f,avx2,fma");

#[cfg(target_arch = "x86_64")]
impl LaneKernels<F64x4> {
    /// Four lanes, AVX2 and FMA.
    ///
    /// # Safety
    /// The CPU must run AVX2 and FMA.
    pub unsafe fn w4() -> LaneKernels<F64x4> {
        Kernels { aba: aba_w4, rnea: rnea_w4 }
    }
}

#[cfg(target_arch = "x86_64")]
impl LaneKernels<F64x8> {
    /// Eight lanes, AVX-512F (with AVX2 and FMA).
    ///
    /// # Safety
    /// The CPU must run AVX-512F, AVX2 and FMA.
    pub unsafe fn w8() -> LaneKernels<F64x8> {
        Kernels { aba: aba_w8, rnea: rnea_w8 }
    }

    /// Eight lanes in two AVX2 vectors each ([`crate::simd::dispatch::Width::W8Avx2`]).
    ///
    /// # Safety
    /// The CPU must run AVX2 and FMA.
    pub unsafe fn w8_avx2() -> LaneKernels<F64x8> {
        Kernels { aba: aba_w8_avx2, rnea: rnea_w8_avx2 }
    }
}
