//! Articulated-body algorithm on a tree: forward dynamics `q̈ = FD(q, q̇, τ)`, with the added
//! mass inside the articulated inertias (so the solve is implicit in the acceleration, never
//! lagged).

use super::floating::{from_free_flyer, place_base, split_base};
use super::coeffs::{BodyCoeffs, Coeffs};
use super::forces::{body_force_t, vehicle_force_t, Terms};
use super::rnea::{check_fext, check_q};
use super::{check_len, Data};
use crate::error::Result;
use crate::joint::{placement_at, placements_t, InertiaPoly, Joint, Xf};
use crate::model::Model;
use crate::simd::Real;
use crate::spatial::{fma, Pose, Sym3, Sym6, Vec3, Vec6, S6, V3};

/// The articulated-body algorithm over any [`Real`]: `data.qdd` from `(q, q̇, τ)`, with
/// `fext(i)` the external wrench on body `i`. Fills `data.xf, v, g, current, vr, drag, c,
/// yaba, pa, u, d_inv, uu, a, qdd`.
///
/// `placed`: `data.xf` holds `q`'s placements already ([`placements_t`] has run at this `q`,
/// one state: a simulation's tick places the joints once for its station keeping and its
/// sample); a batch places each joint in its turn either way.
///
/// `armature[i]`, when given, is an inertia acting on `q̈_i` alone — an actuator's reflected
/// rotor inertia `G² J_m` — added to the diagonal of the joint-space inertia, `(D' + diag(armature)) q̈`;
/// in the recursion it adds to `D_i` (Featherstone 2008, §7.3 and §9.6).
#[inline(always)]
#[allow(clippy::too_many_arguments, clippy::needless_range_loop)]
pub(crate) fn aba_t<T: Real, C: Coeffs<T>>(
    coeffs: &C,
    data: &mut Data<T>,
    q: &[T],
    qd: &[T],
    tau: &[T],
    fext: impl Fn(usize) -> Option<S6<T>>,
    armature: Option<&[f64]>,
    placed: bool,
) {
    let model = coeffs.model();
    let n = model.dof();
    // on a floating base the vehicle is λ of the roots: its state is in `data` (set by the
    // checked entry points), its acceleration is solved for, first in q̈
    let floating = model.vehicle.is_some();
    let off = if floating { 6 } else { 0 };
    // one state: the drag of all bodies at once, after the first pass (as in RNEA)
    let drag_after = T::LANES == 1 && model.fluid.is_some();
    let terms = Terms { drag: !drag_after, ..Terms::ALL };
    let current = coeffs.current();
    let (g0, u0) = if floating { (data.base_g, data.base_u) } else { (coeffs.gravity(), current.unwrap_or_else(V3::zero)) };
    let v0 = data.base_v;
    let (mut v, mut g, mut u) = (v0, g0, u0);
    // X_i = X_J(q_i), every joint's
    if !placed {
        placements_t(&model.joints, q, &mut data.xf);
    }
    // the vehicle: I^A_0 = I_0 ;  p^A_0 = p_0(v_0) - f_thrust  (it needs no placement: here it
    // runs while the placements' sines and cosines are still in flight)
    let (mut ia0, mut pa0) = match &model.vehicle {
        Some(vehicle) => {
            let ui = if current.is_some() { Some(&u0) } else { None };
            let p0 = vehicle_force_t(model, &vehicle.body, &v0, ui, &g0, Terms::ALL, None) - data.base_f;
            (Sym6::splat_c(&vehicle.body.inertia_sym), p0)
        }
        None => (Sym6::zero(), S6::zero()),
    };
    for i in 0..n {
        let joint = &model.joints[i];
        // v_i = X_i v_λ(i) + S_i q̇_i ;  c_i = v_i ×m S_i q̇_i ;  I^A_i = I_i ;  p^A_i = p_i(v_i)
        let x = placement_at(joint, q[i], &mut data.xf, i);
        let (vp, gp, up) = match model.parents[i] {
            Some(p) if p + 1 == i => (v, g, u),
            Some(p) => (data.v[p], data.g[p], data.current[p]),
            None => (v0, g0, u0),
        };
        v = if model.parents[i].is_none() && !floating {
            joint.motion_t(qd[i])
        } else {
            joint.to_child_t(&x, &vp) + joint.motion_t(qd[i])
        };
        g = joint.rot_to_child_t(&x, &gp);
        if current.is_some() {
            u = joint.rot_to_child_t(&x, &up);
        }
        let ui = if current.is_some() { Some(&u) } else { None };
        data.c[i] = joint.cross_motion_t(&v, qd[i]);
        data.yaba[i] = coeffs.body(i).inertia_sym();
        data.pa[i] = body_force_t(coeffs, i, &v, ui, &g, fext(i), terms, None);
        if drag_after {
            data.vr[i] = S6::new(v.w, v.v - u);
        }
        data.v[i] = v;
        data.g[i] = g;
        data.current[i] = u;
    }
    if drag_after {
        // p^A_i -= f_drag,i(v_r,i): every cylinder of the arm at once, in SIMD lanes
        coeffs.drag_stage(&data.vr, &mut data.drag);
        for (p, d) in data.pa.iter_mut().zip(&data.drag) {
            *p -= *d;
        }
    }
    for i in (0..n).rev() {
        // U_i = I^A_i S_i ;  D_i = S_iᵀ U_i + armature_i ;  u_i = τ_i - S_iᵀ p^A_i
        // (1 / D_i kept: the last pass multiplies by it, with no division in its chain)
        let joint = &model.joints[i];
        let ui = joint.inertia_times_s_t(&data.yaba[i]);
        let inv_d = T::splat(1.0) / (joint.project_t(&ui) + T::splat(armature.map_or(0.0, |a| a[i])));
        let uu = tau[off + i] - joint.project_t(&data.pa[i]);
        data.u[i] = ui;
        data.d_inv[i] = inv_d;
        data.uu[i] = uu;
        let parent = model.parents[i];
        if parent.is_some() || floating {
            // I^a = I^A_i - U_i U_iᵀ / D_i ;  p^a = p^A_i + I^a c_i + U_i u_i / D_i
            let ia = data.yaba[i].sub_outer(&ui, inv_d);
            let pa = data.pa[i] + ia.mul(&data.c[i]) + ui.scale(uu * inv_d);
            // I^A_λ(i) += X_iᵀ I^a X_i ;  p^A_λ(i) += X_iᵀ p^a   (a root's into the vehicle's;
            // a leaf's first term by its polynomial in the angle)
            let iap = match coeffs.leaf(i) {
                Some(leaf) => {
                    let (c, s) = leaf.cos_sin(&data.xf[i]);
                    leaf.to_parent(c, s, inv_d)
                }
                None => joint.inertia_to_parent_t(&data.xf[i], &ia),
            };
            let pap = joint.to_parent_t(&data.xf[i], &pa);
            match parent {
                Some(p) => {
                    data.yaba[p] = data.yaba[p].add(&iap);
                    data.pa[p] += pap;
                }
                None => {
                    ia0 = ia0.add(&iap);
                    pa0 += pap;
                }
            }
        }
    }
    // a_0 = -(I^A_0)⁻¹ p^A_0  (zero for a still base)
    let a0 = if floating { -solve_sym6(&ia0, &pa0) } else { S6::zero() };
    let mut a = a0;
    for i in 0..n {
        // a' = X_i a_λ(i) + c_i ;  q̈_i = (u_i - U_iᵀ a') / D_i ;  a_i = a' + S_i q̈_i
        let joint = &model.joints[i];
        let ap = match model.parents[i] {
            None if !floating => data.c[i],
            None => joint.to_child_t(&data.xf[i], &a0) + data.c[i],
            Some(p) if p + 1 == i => joint.to_child_t(&data.xf[i], &a) + data.c[i],
            Some(p) => joint.to_child_t(&data.xf[i], &data.a[p]) + data.c[i],
        };
        let qddi = (data.uu[i] - data.u[i].dot(&ap)) * data.d_inv[i];
        a = ap + joint.motion_t(qddi);
        data.qdd[off + i] = qddi;
        data.a[i] = a;
    }
    if floating {
        data.base_a = a0;
        let t = &mut data.qdd[..6];
        t[..3].copy_from_slice(&a0.v.0);
        t[3..].copy_from_slice(&a0.w.0);
    }
}

/// What a leaf body (one without children) sends its parent in the backward pass, known
/// once the model is: its articulated inertia is its own, `I^A = I` (rigid, payload and added
/// mass), constant in its axes, and with `U = I S` its
///
/// ```text
/// X(x)ᵀ (I - U Uᵀ / D) X(x) = P_I(x) - P_U(x) / D
/// ```
///
/// two [`InertiaPoly`]s in the joint's angle (`P_U` of `U Uᵀ`); `D = Sᵀ U + armature` stays
/// the call's, its armature given with the state.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct LeafInertia {
    inertia: InertiaPoly,
    outer: InertiaPoly,
    /// [`Joint::angle_forms`]: the angle's cosine and sine from a placement held as a pose.
    forms: [Vec3; 3],
}

impl LeafInertia {
    /// For a body of `inertia` (`I^A`) on `joint`: `None` unless the joint turns.
    pub(crate) fn new(joint: &Joint, inertia: &Sym6<f64>) -> Option<LeafInertia> {
        let u = joint.inertia_times_s_t(inertia);
        let outer = Sym6::zero().sub_outer(&u, -1.0);
        let forms = joint.angle_forms()?;
        Some(LeafInertia { inertia: joint.inertia_poly(inertia)?, outer: joint.inertia_poly(&outer)?, forms })
    }

    /// The cosine and sine of the joint's angle at the placement `x`: a D-H row carries
    /// them, a pose gives them back by [`Joint::angle_forms`] (two dot products after a 3×3
    /// product, where carrying them in every placement would copy more of every recursion's).
    #[inline(always)]
    pub(crate) fn cos_sin<T: Real>(&self, x: &Xf<T>) -> (T, T) {
        match x {
            Xf::Rz(c, s) => (*c, *s),
            Xf::Pose(p) => {
                let [a, b, m] = &self.forms;
                let rm = p.r.mul(&V3::splat(m));
                (rm.dot(&V3::splat(a)), rm.dot(&V3::splat(b)))
            }
        }
    }

    /// `X(x)ᵀ I^a X(x)` at the angle of cosine `c` and sine `s`, `inv_d = 1 / D`.
    #[inline(always)]
    pub(crate) fn to_parent<T: Real>(&self, c: T, s: T, inv_d: T) -> Sym6<T> {
        let b = InertiaPoly::basis(c, s);
        let mut x = [T::zero(); 21];
        for (j, x) in x.iter_mut().enumerate() {
            *x = fma(-inv_d, self.outer.entry(j, &b), self.inertia.entry(j, &b));
        }
        Sym6::from_flat(&x)
    }
}

/// `I⁻¹ b` for a symmetric positive definite spatial inertia `I = [A B; Bᵀ C]` (an
/// articulated inertia) by its 3×3 blocks and the Schur complement `S = C - Bᵀ A⁻¹ B`:
///
/// ```text
/// y = A⁻¹ b_w ;  x_v = S⁻¹ (b_v - Bᵀ y) ;  x_w = y - A⁻¹ B x_v
/// ```
///
/// over any [`Real`], the two 3×3 inverses by their adjugates. Two divisions in its chain,
/// where a 6×6 `L D Lᵀ` has six pivots in series (the base's solve is on the floating ABA's
/// path from the backward pass to the forward one).
#[inline(always)]
pub(crate) fn solve_sym6<T: Real>(i: &Sym6<T>, b: &S6<T>) -> S6<T> {
    let ai = inv_sym3(&i.a);
    let bm = &i.b;
    let w = ai.full().matmul(bm);
    let y = ai.mul(&b.w);
    // S = C - Bᵀ W, symmetric: its lower triangle
    let btw = bm.transpose().matmul(&w);
    let [c00, c10, c20, c11, c21, c22] = i.c.0;
    let s = Sym3([c00 - btw.0[0][0], c10 - btw.0[0][1], c20 - btw.0[0][2], c11 - btw.0[1][1], c21 - btw.0[1][2], c22 - btw.0[2][2]]);
    let xv = inv_sym3(&s).mul(&(b.v - bm.tr_mul(&y)));
    S6 { w: y - w.mul(&xv), v: xv }
}

/// The inverse of a symmetric positive definite 3×3 matrix, by its adjugate over its
/// determinant.
#[inline(always)]
fn inv_sym3<T: Real>(m: &Sym3<T>) -> Sym3<T> {
    let [a, b, c, d, e, f] = m.0;
    // m = [a b c; b d e; c e f]: the cofactors, then det = a c00 + b c10 + c c20
    let (c00, c10, c20) = (d * f - e * e, c * e - b * f, b * e - c * d);
    let (c11, c21, c22) = (a * f - c * c, b * c - a * e, a * d - b * b);
    let k = T::splat(1.0) / (a * c00 + b * c10 + c * c20);
    Sym3([c00 * k, c10 * k, c20 * k, c11 * k, c21 * k, c22 * k])
}

/// ABA without size checks, for one state; `armature` as in [`aba_t`]. Fills `data` as
/// [`aba_t`] says.
pub(crate) fn aba_unchecked(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    fext: Option<&[Vec6]>,
    armature: Option<&[f64]>,
) {
    // (a floating base's state and thrust go into `data`; `tau` keeps its base entries, which
    // the recursion skips)
    let (q, qd, _) = split_base(model, data, q, Some(qd), None);
    if model.floating() {
        data.base_f = from_free_flyer(&tau[..6]);
    }
    aba_split(model, data, q, qd, tau, fext, armature, false);
}

/// [`aba_unchecked`] on a floating model whose base pose and velocity are given (a
/// simulation's chart and state): `base_v` the base's six entries of `v`, `q` and `qd` the
/// joints' entries, `tau` whole (`nv`); `placed` as in [`aba_t`] (the joints placed by
/// [`place_joints`] at this `q`).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn aba_floating_at(
    model: &Model,
    data: &mut Data,
    base: Pose,
    base_v: &[f64; 6],
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    armature: Option<&[f64]>,
    placed: bool,
) {
    place_base(model, data, base, Some(base_v), None);
    data.base_f = from_free_flyer(&tau[..6]);
    aba_split(model, data, q, qd, tau, None, armature, placed);
}

crate::simd::dispatch::one_state_tiers! {
    /// Every joint's placement at the joints' positions `q` into `data.xf`, at the tier the
    /// one-state ABA runs (so that an ABA told `placed` finds the same bits it would compute).
    fn place_joints = place_plain | place_avx2 | place_avx512(model: &Model, data: &mut Data, q: &[f64]) {
        placements_t(&model.joints, q, &mut data.xf);
    }
}

crate::simd::dispatch::one_state_tiers! {
    /// The recursion for one state, once the base's state is in `data`: `q` and `qd` the
    /// joints' entries; [`aba_t`] at the CPU's tier.
    fn aba_split = aba_plain | aba_avx2 | aba_avx512(model: &Model, data: &mut Data, q: &[f64], qd: &[f64], tau: &[f64], fext: Option<&[Vec6]>, armature: Option<&[f64]>, placed: bool) {
        let fext = |i: usize| fext.map(|fe| S6::from(&fe[i]));
        aba_t(model, data, q, qd, tau, fext, armature, placed);
    }
}

/// Forward dynamics: the joint accelerations `q̈ = D'(q)⁻¹ (τ - H - G - T + Jᵀ f_ext)`, by
/// the articulated-body algorithm. Fills `data.qdd`.
pub fn forward_dynamics<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    fext: Option<&[Vec6]>,
) -> Result<&'d [f64]> {
    check_q(model, q)?;
    check_len("qd", qd, model.nv())?;
    check_len("tau", tau, model.nv())?;
    check_fext(fext, model.dof())?;
    aba_unchecked(model, data, q, qd, tau, fext, None);
    Ok(&data.qdd)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spatial::Mat6;
    use crate::tests::Lcg;

    #[test]
    fn a_leaf_polynomial_is_the_transform_of_its_articulated_inertia() {
        // X(x)ᵀ (I - U Uᵀ/D) X(x) by the polynomial against the transform at any angle: D-H
        // rows, URDF joints about any axis, a general joint with a turned post, a prismatic
        // joint (none); with and without armature
        use crate::joint::JointKind;
        use crate::spatial::{Pose, Vec3};
        let mut rng = Lcg(7);
        let mut joints: Vec<(Joint, Sym6<f64>)> = vec![];
        for name in ["lin2010", "alpha5", "bluerov2_alpha5", "rexrov_oberon7", "oberon7"] {
            let m = crate::io::load_builtin(name).unwrap();
            joints.extend(m.joints.iter().cloned().zip(m.bodies.iter().map(|b| b.inertia_sym)));
        }
        let turned = |u: Vec3, a: f64, p: Vec3| Pose::rot_axis(&u.normalize(), a).then(&Pose::translation(p));
        let pre = turned(Vec3::new(1.0, 2.0, -0.5), 0.7, Vec3::new(0.3, -0.2, 0.9));
        let post = turned(Vec3::new(-0.4, 0.1, 1.0), -1.1, Vec3::new(0.05, 0.1, -0.2));
        let general = Joint::general("j", JointKind::Revolute, pre, Vec3::new(0.2, -1.0, 0.4), 0.3, post);
        let random = Sym6::from_mat6(&crate::spatial::rigid_inertia(2.5, &rng.vec3(0.2), &rng.inertia()));
        joints.push((general.clone(), random));
        assert!(LeafInertia::new(&Joint::general("p", JointKind::Prismatic, pre, Vec3::z(), 0.0, post), &random).is_none());
        for (joint, inertia) in &joints {
            let leaf = LeafInertia::new(joint, inertia).expect("a turning joint");
            let u = joint.inertia_times_s_t(inertia);
            for k in 0..8 {
                let q = rng.uniform(-7.0, 7.0);
                let armature = if k % 2 == 0 { 0.0 } else { rng.uniform(0.0, 0.5) };
                let inv_d = 1.0 / (joint.project_t(&u) + armature);
                let x = joint.xf_t(q);
                let want = joint.inertia_to_parent_t(&x, &inertia.sub_outer(&u, inv_d)).to_flat();
                let (c, s) = leaf.cos_sin(&x);
                let x0 = q + joint.offset;
                assert!((c - x0.cos()).abs() < 1e-14 && (s - x0.sin()).abs() < 1e-14, "{}: the angle back at q = {q}", joint.name);
                let got = leaf.to_parent(c, s, inv_d).to_flat();
                let scale = want.iter().fold(0.0_f64, |a, w| a.max(w.abs()));
                for (g, w) in got.iter().zip(&want) {
                    assert!((g - w).abs() <= 1e-14 * scale, "{}: {g} against {w} at q = {q}", joint.name);
                }
            }
        }
        // the models keep one for each leaf and for no other body
        for name in ["lin2010", "rexrov_oberon7"] {
            let m = crate::io::load_builtin(name).unwrap();
            for (i, leaf) in m.leaves.iter().enumerate() {
                assert_eq!(leaf.is_some(), !m.parents.contains(&Some(i)), "{name}, body {i}");
            }
        }
    }

    #[test]
    #[cfg(target_arch = "x86_64")]
    fn each_one_state_tier_agrees_with_the_baseline() {
        // FD, ID, the mass matrix and the breakdown at each tier the CPU runs against the
        // baseline build (no FMA): equal to rounding (the
        // tiers contract products and sums into FMAs where LLVM finds them, and the two
        // encodings do not find the same ones)
        use crate::algo::crba::{crba_avx2, crba_avx512, crba_plain};
        use crate::algo::rnea::{rnea_avx2, rnea_avx512, rnea_plain};
        use crate::algo::terms::{terms_avx2, terms_avx512, terms_plain};
        use crate::algo::forces::Terms;
        use crate::simd::dispatch::OneState;
        let mut rng = Lcg(18);
        for name in ["bluerov2_alpha5", "rexrov_oberon7", "alpha5", "lin2010"] {
            let m = crate::io::load_builtin(name).unwrap();
            let mut data = Data::new(&m);
            let armature: Vec<f64> = (0..m.dof()).map(|i| 0.01 * (i + 1) as f64).collect();
            for _ in 0..20 {
                let (q, qd, x) = (rng.q(&m), rng.vec(m.nv(), 1.5), rng.vec(m.nv(), 20.0));
                let mut each = |tier: OneState| {
                    let (qj, qdj, _) = split_base(&m, &mut data, &q, Some(&qd), None);
                    if m.floating() {
                        data.base_f = from_free_flyer(&x[..6]);
                    }
                    match tier {
                        // SAFETY: the CPU runs the tier (asked below)
                        OneState::Avx512 => unsafe { aba_avx512(&m, &mut data, qj, qdj, &x, None, Some(&armature), false) },
                        OneState::Avx2 => unsafe { aba_avx2(&m, &mut data, qj, qdj, &x, None, Some(&armature), false) },
                        OneState::Base => aba_plain(&m, &mut data, qj, qdj, &x, None, Some(&armature), false),
                    }
                    let (qj, qdj, qddj) = split_base(&m, &mut data, &q, Some(&qd), Some(&x));
                    match tier {
                        // SAFETY: as above
                        OneState::Avx512 => unsafe { rnea_avx512(&m, &mut data, qj, qdj, qddj, None, Terms::ALL) },
                        OneState::Avx2 => unsafe { rnea_avx2(&m, &mut data, qj, qdj, qddj, None, Terms::ALL) },
                        OneState::Base => rnea_plain(&m, &mut data, qj, qdj, qddj, None, Terms::ALL),
                    }
                    let (qj, _, _) = split_base(&m, &mut data, &q, None, None);
                    match tier {
                        // SAFETY: as above
                        OneState::Avx512 => unsafe { crba_avx512(&m, &mut data, qj) },
                        OneState::Avx2 => unsafe { crba_avx2(&m, &mut data, qj) },
                        OneState::Base => crba_plain(&m, &mut data, qj),
                    }
                    let mut parts = vec![0.0; 7 * m.nv()];
                    match tier {
                        // SAFETY: as above
                        OneState::Avx512 => unsafe { terms_avx512(&m, &mut data, &q, &qd, &x, &mut parts) },
                        OneState::Avx2 => unsafe { terms_avx2(&m, &mut data, &q, &qd, &x, &mut parts) },
                        OneState::Base => terms_plain(&m, &mut data, &q, &qd, &x, &mut parts),
                    }
                    (data.qdd.clone(), data.tau.clone(), data.m.clone(), parts)
                };
                let base = each(OneState::Base);
                let close = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| (x - y).abs() <= 1e-11 * (1.0 + y.abs()));
                for tier in [OneState::Avx2, OneState::Avx512].into_iter().filter(|t| t.runs()) {
                    let got = each(tier);
                    let each = [(&got.0, &base.0), (&got.1, &base.1), (&got.2, &base.2), (&got.3, &base.3)];
                    for (k, (a, b)) in each.into_iter().enumerate() {
                        assert!(close(a, b), "{name} {tier:?}, result {k} (FD, ID, CRBA, breakdown): {a:?} vs {b:?}");
                    }
                }
            }
        }
    }

    #[test]
    fn the_block_solve_is_the_dense_one() {
        // random articulated-like inertias: a rigid body's (mass m, centre c, inertia J) and
        // an added part, over masses and sizes a vehicle and its arm span
        let mut rng = Lcg(11);
        for k in 0..200 {
            let m = rng.uniform(0.1, 50.0);
            let c = rng.vec3(0.5);
            let l = Mat6::from_fn(|_, _| rng.next()) * (0.1 + k as f64 * 0.05);
            let j = crate::spatial::Mat3::from_fn(|_, _| rng.next()) * 0.3;
            let mut i = crate::spatial::rigid_inertia(m, &c, &(j * j.transpose() + crate::spatial::Mat3::identity() * 1e-3));
            i += l * l.transpose();
            let b = Vec6::from_fn(|_, _| rng.next() * 10.0);
            let want = i.cholesky().unwrap().solve(&b);
            let got = Vec6::from(solve_sym6(&Sym6::<f64>::splat(&i), &S6::from(&b)));
            let cond = i.symmetric_eigenvalues().max() / i.symmetric_eigenvalues().min();
            assert!((got - want).norm() < 1e-15 * cond * want.norm(), "{k}: {got} vs {want} (condition {cond:.1e})");
        }
    }
}
