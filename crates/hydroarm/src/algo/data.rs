//! The per-thread workspace: everything the algorithms compute, one slot per quantity.

use crate::joint::Xf;
use crate::model::Model;
use crate::simd::Real;
use crate::spatial::{Pose, Sym6, S6, V3};

/// Per-thread workspace of the algorithms, over their scalar type (`f64` for one state, SIMD
/// lanes for a batch: a state per lane). Every quantity has one slot; each field says who
/// fills it, its frame and its shape (`n` the number of bodies). Body coordinates throughout
/// unless the field says otherwise; spatial vectors `[angular; linear]`.
#[derive(Clone, Debug)]
pub struct Data<T: Real = f64> {
    /// `X_i(q_i)`: body `i` in its parent, as its joint carries it (rnea, crba, aba,
    /// kinematics); `n`.
    pub(crate) xf: Vec<Xf<T>>,
    /// `⁰X_i`: body `i`'s pose in the base frame (kinematics); `n`.
    pub o: Vec<Pose<T>>,
    /// Spatial velocity `v_i` (rnea, aba, terms); `n`.
    pub v: Vec<S6<T>>,
    /// Spatial acceleration `a_i` (rnea, aba); `n`. (In a vacuum batch, where nothing reads
    /// it, rnea lets gravity ride in it as the fictitious base acceleration `[0; -g]`.)
    pub a: Vec<S6<T>>,
    /// Spatial force: in rnea's forward pass the force body `i` needs, then the force
    /// transmitted from its parent through joint `i` (rnea); `n`.
    pub f: Vec<S6<T>>,
    /// Gravitational acceleration in body `i`'s axes (rnea, aba, terms); `n`.
    pub g: Vec<V3<T>>,
    /// The fluid's velocity (the current) in body `i`'s axes; zero without a current (rnea,
    /// aba, terms); `n`.
    pub current: Vec<V3<T>>,
    /// Velocity relative to the fluid, `v_i - [0; current_i]` (rnea, aba, terms); `n`.
    pub vr: Vec<S6<T>>,
    /// Strip-theory drag wrench the fluid puts on body `i`, about its origin (rnea, aba,
    /// terms); `n`.
    pub drag: Vec<S6<T>>,
    /// Featherstone's velocity-product acceleration `c_i = v_i ×m S_i q̇_i` (aba); `n`.
    pub c: Vec<S6<T>>,
    /// Composite inertia `I^c_i` of the subtree at body `i`, added mass included (crba); `n`.
    pub ycrb: Vec<Sym6<T>>,
    /// Articulated inertia `I^A_i`, added mass included (aba); `n`.
    pub yaba: Vec<Sym6<T>>,
    /// Articulated bias force `p^A_i` (aba); `n`.
    pub pa: Vec<S6<T>>,
    /// `U_i = I^A_i S_i` (aba); `n`.
    pub u: Vec<S6<T>>,
    /// `1 / D_i`, `D_i = S_iᵀ U_i` (aba); `n`.
    pub d_inv: Vec<T>,
    /// `u_i = τ_i - S_iᵀ p^A_i` (aba); `n`.
    pub uu: Vec<T>,
    /// The acceleration due to `q̈` alone, `a^q_i`, and to the velocities alone, `a^v_i`
    /// (`a = a^q + a^v`) (terms); `n` each.
    pub aq: Vec<S6<T>>,
    /// See [`aq`](Self::aq).
    pub av: Vec<S6<T>>,
    /// Each body's force split by physical origin, in the order of
    /// [`TERM_NAMES`](super::TERM_NAMES), then transmitted to the parent (terms); `n × 7`.
    pub(crate) parts: Vec<[S6<T>; 7]>,
    /// The net (weight less buoyancy) mass and first moment of the subtree at body `i`, in
    /// its axes (the station keeping's `base_gravity`); `n`.
    pub(crate) net: Vec<(T, V3<T>)>,
    /// Generalised forces (rnea): on a floating base the wrench on the vehicle `[force;
    /// moment]` (base frame, about its origin), then the joint torques; `nv`.
    pub tau: Vec<T>,
    /// Generalised accelerations (aba): on a floating base the vehicle's `[v̇; ω̇]` (body
    /// frame), then the joints'; `nv`.
    pub qdd: Vec<T>,
    /// Mass matrix, added mass included, row-major (crba); `nv × nv` (`D'(q)` for a fixed
    /// base).
    pub m: Vec<T>,
    /// The inertial regressor `Y`, row-major (regressor); `n × 10 n`.
    pub y: Vec<T>,
    /// A floating base's velocity `v_0`, body coordinates, `[ω; v]` (set from the state by
    /// the checked entry points; zero for a fixed base).
    pub base_v: S6<T>,
    /// A floating base's acceleration `a_0` (rnea: given; aba: computed).
    pub base_a: S6<T>,
    /// Gravity in the base's axes (a floating base: `Rᵀ g`).
    pub base_g: V3<T>,
    /// The current in the base's axes (a floating base: `Rᵀ u_c`).
    pub base_u: V3<T>,
    /// The external wrench on a floating base (thrust), `[moment; force]`, body coordinates
    /// (aba).
    pub base_f: S6<T>,
    /// The base's pose in the world (a floating base; the identity for a fixed one).
    pub base_pose: Pose<T>,
    /// The force the base applies to the arm (through the joints of its children, and to the
    /// links welded to it), base frame, about the base origin (rnea).
    pub f_base: S6<T>,
}

impl<T: Real> Data<T> {
    /// A workspace sized for `model`.
    pub fn new(model: &Model) -> Self {
        let mut d = Data::sized(model.dof(), model.dof());
        let nv = model.nv();
        d.tau = vec![T::zero(); nv];
        d.qdd = vec![T::zero(); nv];
        d.m = vec![T::zero(); nv * nv];
        d
    }

    /// A workspace for [`rnea_t`](super::rnea::rnea_t) alone (a batch's): the slots it fills
    /// sized for `model`, the others empty.
    pub(crate) fn for_rnea(model: &Model) -> Self {
        Data::sized(model.dof(), 0)
    }

    /// RNEA's slots for `n` bodies, every other slot for `m`.
    fn sized(n: usize, m: usize) -> Self {
        let s6 = |k: usize| vec![S6::zero(); k];
        Data {
            xf: vec![Xf::Rz(T::zero(), T::zero()); n],
            o: vec![Pose { r: crate::spatial::M3([[T::zero(); 3]; 3]), p: V3::zero() }; m],
            v: s6(n),
            a: s6(n),
            f: s6(n),
            g: vec![V3::zero(); n],
            current: vec![V3::zero(); n],
            vr: s6(n),
            drag: s6(n),
            c: s6(m),
            ycrb: vec![Sym6::zero(); m],
            yaba: vec![Sym6::zero(); m],
            pa: s6(m),
            u: s6(m),
            d_inv: vec![T::zero(); m],
            uu: vec![T::zero(); m],
            aq: s6(m),
            av: s6(m),
            parts: vec![[S6::zero(); 7]; m],
            net: vec![(T::zero(), V3::zero()); m],
            tau: vec![T::zero(); n],
            qdd: vec![T::zero(); m],
            m: vec![T::zero(); m * m],
            y: vec![],
            f_base: S6::zero(),
            base_v: S6::zero(),
            base_a: S6::zero(),
            base_g: V3::zero(),
            base_u: V3::zero(),
            base_f: S6::zero(),
            base_pose: Pose {
                r: crate::spatial::M3(std::array::from_fn(|j| std::array::from_fn(|i| if i == j { T::splat(1.0) } else { T::zero() }))),
                p: V3::zero(),
            },
        }
    }
}

impl Data<f64> {
    /// Body `i` in its parent at the `q` the last algorithm ran at.
    pub fn placement(&self, model: &Model, i: usize) -> Pose<f64> {
        model.joints[i].pose_t(&self.xf[i])
    }
}
