//! The inertial-parameter regressor: the rigid-body torques are linear in each body's ten
//! inertial parameters, `τ_rigid(q, q̇, q̈) = Y(q, q̇, q̈) π` (Atkeson, An and Hollerbach 1986;
//! Khalil and Dombre's "standard parameters").
//!
//! Body `i`'s parameters `π_i` are, in Pinocchio's order ([`PARAMETER_NAMES`]), its mass `m`,
//! its first moment `h = m c` and its inertia about the body origin
//! `I_O = I_c + m [c]×ᵀ [c]×`, all in body coordinates, link and payload together (the
//! rigid part of the body's spatial inertia). `Y` has a row per joint and ten columns per
//! body. The fluid's forces (buoyancy, added mass, drag) are not in it: with a fluid,
//! `Y π = τ` of the same arm in vacuum.

use super::rnea::{check_state, rnea_unchecked};
use super::{Data, Terms};
use crate::error::{Error, Result};
use crate::model::Model;
use crate::spatial::{S6, V3};

/// The names of a body's ten inertial parameters, in the order of its columns of `Y`
/// (Pinocchio's `Inertia::toDynamicParameters`): mass (kg), first moment `m c` (kg m),
/// inertia about the body origin (kg m²).
pub const PARAMETER_NAMES: [&str; 10] = ["mass", "mx", "my", "mz", "ixx", "ixy", "iyy", "ixz", "iyz", "izz"];

/// Each body's ten inertial parameters (link and payload), in the order of
/// [`PARAMETER_NAMES`]: `π` such that `Y π` is the arm's rigid-body torque.
pub fn inertial_parameters(model: &Model) -> Vec<f64> {
    let mut out = Vec::with_capacity(10 * model.dof());
    for body in &model.bodies {
        let (l, p) = (&body.link_rigid, &body.payload_rigid);
        let (m, h, i) = (l.m + p.m, l.h + p.h, l.i + p.i);
        out.extend_from_slice(&[m, h[0], h[1], h[2], i[(0, 0)], i[(0, 1)], i[(1, 1)], i[(0, 2)], i[(1, 2)], i[(2, 2)]]);
    }
    out
}

/// One body's regressor: the ten columns `Y_i` of its wrench
/// `f_i = I_i a_i + v_i ×* I_i v_i - [h × g; m g]` in its parameters, from its spatial
/// velocity `v = [ω; v_O]`, spatial acceleration `a = [ω̇; a_O]` and gravity `g`, all in body
/// coordinates.
///
/// Expanding the spatial product with `I = [[I_O, [h]×], [[h]×ᵀ, m 1]]` (and Jacobi's
/// identity for the `h` terms):
///
/// ```text
/// n = I_O ω̇ + ω × I_O ω + h × ā            ā = a_O + ω × v_O - g
/// f = m ā + ω̇ × h + ω × (ω × h)
/// ```
fn body_columns(v: &S6, a: &S6, g: &V3) -> [S6; 10] {
    let (w, vo, wd, ao) = (v.w, v.v, a.w, a.v);
    let abar = ao + w.cross(&vo) - *g;
    let zero = V3::zero();
    let e = |k: usize| {
        let mut x = [0.0; 3];
        x[k] = 1.0;
        V3(x)
    };
    // the first moment's columns: n = e_k × ā, f = ω̇ × e_k + ω × (ω × e_k)
    let h = |k: usize| {
        let ek = e(k);
        S6::new(ek.cross(&abar), wd.cross(&ek) + w.cross(&w.cross(&ek)))
    };
    // the inertia's: n = E ω̇ + ω × (E ω) for the symmetric unit E of each entry
    let inertia = |i: usize, j: usize| {
        let unit = |x: &V3| {
            let mut y = [0.0; 3];
            y[i] += x.0[j];
            if i != j {
                y[j] += x.0[i];
            }
            V3(y)
        };
        S6::new(unit(&wd) + w.cross(&unit(&w)), zero)
    };
    [
        S6::new(zero, abar),
        h(0),
        h(1),
        h(2),
        inertia(0, 0),
        inertia(0, 1),
        inertia(1, 1),
        inertia(0, 2),
        inertia(1, 2),
        inertia(2, 2),
    ]
}

/// The regressor `Y(q, q̇, q̈)`, row-major `n × 10 n` in `data.y` (a fixed base only): with
/// [`inertial_parameters`] `π`, `Y π` is the torque the arm needs in vacuum.
pub fn regressor<'d>(model: &Model, data: &'d mut Data, q: &[f64], qd: &[f64], qdd: &[f64]) -> Result<&'d [f64]> {
    if model.floating() {
        return Err(Error::model("vehicle", "the inertial regressor is for an arm on a fixed base (hold the vehicle still first)"));
    }
    check_state(model, q, qd, qdd, None)?;
    let n = model.dof();
    // the forward pass is RNEA's: v_i, a_i (without gravity) and g_i in body coordinates
    rnea_unchecked(model, data, q, qd, qdd, None, Terms { drag: false, ..Terms::ALL });
    let cols = 10 * n;
    data.y.clear();
    data.y.resize(n * cols, 0.0);
    for i in 0..n {
        // Y[j, 10 i + k] = S_jᵀ ʲX_i* Y_i,k for every joint j on the path from body i to the base
        let mut f = body_columns(&data.v[i], &data.a[i], &data.g[i]);
        let mut j = i;
        loop {
            let joint = &model.joints[j];
            for (k, fk) in f.iter().enumerate() {
                data.y[j * cols + 10 * i + k] = joint.project_t(fk);
            }
            let Some(p) = model.parents[j] else { break };
            for fk in f.iter_mut() {
                *fk = joint.to_parent_t(&data.xf[j], fk);
            }
            j = p;
        }
    }
    Ok(&data.y)
}
