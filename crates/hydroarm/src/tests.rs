//! Identities of the engine, on random arms (dry, wet, with a current) and on analytic cases.

use nalgebra::{DMatrix, DVector};

use crate::hydro::{Cylinder, DragCoefficient, Fluid, Lumped};
use crate::io::load_builtin;
use crate::algo::Data;
use crate::joint::{Joint, JointKind};
use crate::model::{Link, Model, Payload};
use crate::spatial::{Mat3, Pose, Vec3, Vec6};
use crate::{
    base_wrench, bias, drag, forward_dynamics, forward_kinematics, gravity, inverse_dynamics, jacobian, mass_matrix,
    rnea, torque_terms, Terms,
};

/// A small deterministic generator, so the tests need no dependency.
pub(crate) struct Lcg(pub(crate) u64);

impl Lcg {
    /// Uniform in [-1, 1).
    pub(crate) fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64) / ((1u64 << 53) as f64) * 2.0 - 1.0
    }
    pub(crate) fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * 0.5 * (self.next() + 1.0)
    }
    pub(crate) fn vec3(&mut self, s: f64) -> Vec3 {
        Vec3::new(self.next() * s, self.next() * s, self.next() * s)
    }
    pub(crate) fn vec(&mut self, n: usize, s: f64) -> Vec<f64> {
        (0..n).map(|_| self.next() * s).collect()
    }
    /// A valid inertia tensor: random principal moments obeying the triangle inequality,
    /// turned by a random rotation.
    pub(crate) fn inertia(&mut self) -> Mat3 {
        let (a, b) = (self.uniform(0.01, 0.1), self.uniform(0.01, 0.1));
        let c = self.uniform((a - b).abs() + 0.001, a + b);
        let r = Pose::rot_axis(&self.vec3(1.0).normalize(), self.uniform(0.0, 3.0)).rotation();
        r * Mat3::from_diagonal(&Vec3::new(a, b, c)) * r.transpose()
    }
}

/// A random arm of `n` joints; wet (with cylinders and a current) if `wet`.
fn random_arm(rng: &mut Lcg, n: usize, wet: bool) -> Model {
    let mut joints = vec![];
    let mut links = vec![];
    for i in 0..n {
        let kind = if rng.next() > 0.6 { JointKind::Prismatic } else { JointKind::Revolute };
        let (a, alpha, d, theta) = (rng.uniform(0.0, 0.4), rng.uniform(-3.0, 3.0), rng.uniform(-0.2, 0.3), rng.next());
        let name = format!("j{i}");
        joints.push(if rng.next() > 0.0 {
            Joint::mdh(&name, kind, a, alpha, d, theta)
        } else {
            Joint::dh(&name, kind, a, alpha, d, theta)
        });
        let com = rng.vec3(0.2);
        let mut link = Link::dry(&name, rng.uniform(0.2, 3.0), com, rng.inertia());
        if wet {
            let from = rng.vec3(0.1);
            let to = from + rng.vec3(0.3) + Vec3::new(0.05, 0.0, 0.0);
            let cd = if rng.next() > 0.5 { DragCoefficient::Dnv } else { DragCoefficient::Fixed(rng.uniform(0.5, 1.5)) };
            let cyl = Cylinder::new(from, to, rng.uniform(0.03, 0.12), cd, rng.uniform(0.5, 1.2), rng.uniform(0.0, 0.01));
            link = link.with_cylinders(vec![cyl]);
            if rng.next() > -0.3 {
                link.lumped.push(random_lumped(rng, 1.0));
            }
        }
        links.push(link);
    }
    let payload = (rng.next() > 0.0).then(|| Payload {
        mass: rng.uniform(0.1, 2.0),
        com: rng.vec3(0.05),
        inertia: rng.inertia() * 0.1,
        volume: rng.uniform(0.0, 1e-3),
        cob: rng.vec3(0.05),
    });
    let fluid = wet.then(|| Fluid { current: rng.vec3(0.5), ..Fluid::seawater() });
    let tool = Joint::mdh("tool", JointKind::Revolute, 0.05, 0.3, 0.1, 0.0).placement(0.0);
    Model::new("random", joints, links, tool, payload, Vec3::new(0.0, 0.0, -9.81), fluid).unwrap()
}

/// A lumped wet body: a random symmetric positive definite added mass, full linear and
/// per-axis quadratic damping, at a random point in random axes; `scale` scales the added
/// mass and the linear damping's factor (1 for a link, tens for a hull).
pub(crate) fn random_lumped(rng: &mut Lcg, scale: f64) -> Lumped {
    let a = crate::spatial::Mat6::from_fn(|_, _| rng.next() * 0.3 * scale);
    let d = crate::spatial::Mat6::from_fn(|_, _| rng.next() * 0.5 * scale);
    Lumped {
        placement: Pose::new(&Pose::rot_axis(&rng.vec3(1.0).normalize(), rng.uniform(0.0, 3.0)).rotation(), &rng.vec3(0.2)),
        added_mass: a * a.transpose() + crate::spatial::Mat6::identity() * 0.05 * scale,
        linear: d * d.transpose(),
        quadratic: std::array::from_fn(|_| rng.uniform(0.0, 20.0)),
        cross: vec![],
    }
}

fn close(a: &[f64], b: &[f64], tol: f64) -> bool {
    let scale = b.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tol * scale)
}

#[test]
fn forward_dynamics_inverts_inverse_dynamics() {
    let mut rng = Lcg(1);
    for n in 1..=12 {
        for wet in [false, true] {
            let arm = random_arm(&mut rng, n, wet);
            let mut data = Data::new(&arm);
            let (q, qd, qdd) = (rng.vec(n, 2.0), rng.vec(n, 1.5), rng.vec(n, 3.0));
            let tau = inverse_dynamics(&arm, &mut data, &q, &qd, &qdd).unwrap().to_vec();
            let back = forward_dynamics(&arm, &mut data, &q, &qd, &tau, None).unwrap();
            assert!(close(back, &qdd, 1e-9), "n={n} wet={wet}: {back:?} vs {qdd:?}");
        }
    }
}

#[test]
fn mass_matrix_columns_are_unit_acceleration_torques() {
    let mut rng = Lcg(2);
    for n in [1, 3, 7] {
        for wet in [false, true] {
            let arm = random_arm(&mut rng, n, wet);
            let mut data = Data::new(&arm);
            let (q, qd) = (rng.vec(n, 2.0), rng.vec(n, 1.0));
            let m = mass_matrix(&arm, &mut data, &q).unwrap().clone();
            // symmetric positive definite
            assert!((&m - m.transpose()).abs().max() < 1e-12 * m.abs().max());
            assert!(m.clone().cholesky().is_some(), "mass matrix not positive definite");
            let h = rnea(&arm, &mut data, &q, &qd, &vec![0.0; n], None, Terms::ALL).unwrap().to_vec();
            for j in 0..n {
                let mut e = vec![0.0; n];
                e[j] = 1.0;
                let col: Vec<f64> = rnea(&arm, &mut data, &q, &qd, &e, None, Terms::ALL)
                    .unwrap()
                    .iter()
                    .zip(&h)
                    .map(|(t, b)| t - b)
                    .collect();
                let mj: Vec<f64> = m.column(j).iter().copied().collect();
                assert!(close(&col, &mj, 1e-10), "column {j}: {col:?} vs {mj:?}");
            }
        }
    }
}

#[test]
fn inverse_dynamics_is_the_sum_of_its_parts() {
    let mut rng = Lcg(3);
    for wet in [false, true] {
        let n = 5;
        let arm = random_arm(&mut rng, n, wet);
        let mut data = Data::new(&arm);
        let (q, qd, qdd) = (rng.vec(n, 2.0), rng.vec(n, 1.0), rng.vec(n, 2.0));
        let tau = inverse_dynamics(&arm, &mut data, &q, &qd, &qdd).unwrap().to_vec();
        // the closed form D q̈ + H + G + T
        let m = mass_matrix(&arm, &mut data, &q).unwrap().clone();
        let h = DVector::from_vec(bias(&arm, &mut data, &q, &qd).unwrap().to_vec());
        let g = DVector::from_vec(gravity(&arm, &mut data, &q).unwrap().to_vec());
        let t = DVector::from_vec(drag(&arm, &mut data, &q, &qd).unwrap().to_vec());
        let closed = &m * DVector::from_vec(qdd.clone()) + h + g + t;
        assert!(close(closed.as_slice(), &tau, 1e-11));
        // the named parts
        let parts = torque_terms(&arm, &mut data, &q, &qd, &qdd).unwrap();
        let sum: Vec<f64> = (0..n).map(|i| parts.parts.iter().map(|p| p[i]).sum()).collect();
        assert!(close(&sum, &tau, 1e-12));
        if !wet {
            assert!(parts.parts[3].iter().chain(&parts.parts[4]).chain(&parts.parts[5]).all(|x| *x == 0.0));
        }
    }
}

/// Total energy: rigid and added kinetic energy, and the potential of weight minus buoyancy.
fn energy(arm: &Model, data: &mut Data, q: &[f64], qd: &[f64]) -> f64 {
    let m = mass_matrix(arm, data, q).unwrap().clone();
    let v = DVector::from_vec(qd.to_vec());
    let kinetic = 0.5 * v.dot(&(&m * &v));
    forward_kinematics(arm, data, q).unwrap();
    let potential: f64 = (0..arm.dof())
        .map(|i| {
            let (mn, h) = arm.bodies[i].net;
            let o = data.o[i];
            // U = -g · (m x_com) in the base frame, with net mass and first moment
            -arm.gravity.dot(&(mn * o.origin() + o.rotation() * h))
        })
        .sum();
    kinetic + potential
}

/// One RK4 step of the arm under zero torque.
fn rk4(arm: &Model, data: &mut Data, q: &mut [f64], qd: &mut [f64], dt: f64) {
    let n = q.len();
    let zero = vec![0.0; n];
    let mut f = |q: &[f64], qd: &[f64]| forward_dynamics(arm, data, q, qd, &zero, None).unwrap().to_vec();
    let add = |x: &[f64], k: &[f64], h: f64| -> Vec<f64> { x.iter().zip(k).map(|(a, b)| a + h * b).collect() };
    let (q0, v0) = (q.to_vec(), qd.to_vec());
    let a1 = f(&q0, &v0);
    let (q2, v2) = (add(&q0, &v0, dt / 2.0), add(&v0, &a1, dt / 2.0));
    let a2 = f(&q2, &v2);
    let (q3, v3) = (add(&q0, &v2, dt / 2.0), add(&v0, &a2, dt / 2.0));
    let a3 = f(&q3, &v3);
    let (q4, v4) = (add(&q0, &v3, dt), add(&v0, &a3, dt));
    let a4 = f(&q4, &v4);
    for i in 0..n {
        q[i] = q0[i] + dt / 6.0 * (v0[i] + 2.0 * v2[i] + 2.0 * v3[i] + v4[i]);
        qd[i] = v0[i] + dt / 6.0 * (a1[i] + 2.0 * a2[i] + 2.0 * a3[i] + a4[i]);
    }
}

#[test]
fn energy_is_conserved_in_vacuum() {
    let mut rng = Lcg(4);
    let arm = random_arm(&mut rng, 4, false);
    let mut data = Data::new(&arm);
    let (mut q, mut qd) = (rng.vec(4, 1.0), rng.vec(4, 1.0));
    let e0 = energy(&arm, &mut data, &q, &qd);
    let scale = e0.abs().max(1.0);
    for _ in 0..2000 {
        rk4(&arm, &mut data, &mut q, &mut qd, 5e-4);
    }
    let e1 = energy(&arm, &mut data, &q, &qd);
    assert!((e1 - e0).abs() < 1e-8 * scale, "energy {e0} -> {e1}");
}

#[test]
fn energy_never_rises_in_still_water_and_added_mass_energy_is_conserved_without_drag() {
    let mut rng = Lcg(5);
    let wet = random_arm(&mut rng, 3, true);
    let still = wet.with_fluid(Some(Fluid::seawater()));
    let mut data = Data::new(&still);
    let (mut q, mut qd) = (rng.vec(3, 1.0), rng.vec(3, 2.0));
    let mut e = energy(&still, &mut data, &q, &qd);
    for _ in 0..1000 {
        rk4(&still, &mut data, &mut q, &mut qd, 1e-3);
        let e1 = energy(&still, &mut data, &q, &qd);
        assert!(e1 <= e + 1e-10 * e.abs().max(1.0), "energy rose: {e} -> {e1}");
        e = e1;
    }
    // with every drag coefficient zero, rigid + added kinetic energy + potential is conserved:
    // the added-mass velocity terms (Kirchhoff) do no work
    let mut inviscid = still.clone();
    for l in inviscid.links.iter_mut() {
        for c in l.cylinders.iter_mut() {
            c.cd = DragCoefficient::Fixed(0.0);
            c.cf = 0.0;
        }
        // the lumped bodies keep their added mass, lose their damping
        for b in l.lumped.iter_mut() {
            b.linear = crate::spatial::Mat6::zeros();
            b.quadratic = [0.0; 6];
        }
    }
    assert!(inviscid.links.iter().any(|l| !l.lumped.is_empty()), "the arm should have a lumped body");
    // a model is read-only once built: rebuild what is derived from the changed links
    let inviscid = inviscid.with_fluid(inviscid.fluid);
    let mut data = Data::new(&inviscid);
    let (mut q, mut qd) = (rng.vec(3, 1.0), rng.vec(3, 2.0));
    let e0 = energy(&inviscid, &mut data, &q, &qd);
    for _ in 0..2000 {
        rk4(&inviscid, &mut data, &mut q, &mut qd, 5e-4);
    }
    let e1 = energy(&inviscid, &mut data, &q, &qd);
    assert!((e1 - e0).abs() < 1e-8 * e0.abs().max(1.0), "energy {e0} -> {e1}");
}

#[test]
fn drag_power_is_never_positive() {
    let mut rng = Lcg(6);
    for _ in 0..200 {
        let arm = random_arm(&mut rng, 4, true).with_fluid(Some(Fluid::seawater()));
        let mut data = Data::new(&arm);
        let (q, qd) = (rng.vec(4, 3.0), rng.vec(4, 3.0));
        let t = drag(&arm, &mut data, &q, &qd).unwrap();
        // T is the torque that overcomes drag: the drag itself does power -q̇·T ≤ 0
        let p: f64 = t.iter().zip(&qd).map(|(a, b)| a * b).sum();
        assert!(p >= -1e-12, "drag power {}", -p);
    }
}

/// One link turning about z (the joint axis) with a cylinder along x from the pivot.
fn single_link(rho: f64, cd: f64, ca: f64, d: f64, l: f64, current: Vec3) -> Model {
    let cyl = Cylinder::new(Vec3::zeros(), Vec3::new(l, 0.0, 0.0), d, DragCoefficient::Fixed(cd), ca, 0.0);
    let link = Link::dry("link", 1.0, Vec3::new(l / 2.0, 0.0, 0.0), Mat3::from_diagonal(&Vec3::new(1e-3, 0.02, 0.02)))
        .with_cylinders(vec![cyl]);
    let joint = Joint::mdh("j", JointKind::Revolute, 0.0, 0.0, 0.0, 0.0);
    let fluid = Fluid { density: rho, kinematic_viscosity: 1e-6, current };
    Model::new("one", vec![joint], vec![link], Pose::identity(), None, Vec3::new(0.0, 0.0, -9.81), Some(fluid)).unwrap()
}

#[test]
fn single_cylinder_about_its_end_matches_the_strip_integrals() {
    // the seed paper (docs/seed-paper.md): τ_drag = ½ ρ Cd D ω|ω| L⁴/4, added inertia (π/4) ρ Ca D² L³/3
    let (rho, cd, ca, d, l) = (1025.0, 1.2, 1.0, 0.09, 0.24);
    let arm = single_link(rho, cd, ca, d, l, Vec3::zeros());
    let dry = arm.with_fluid(None);
    let mut data = Data::new(&arm);
    let m_wet = mass_matrix(&arm, &mut data, &[0.4]).unwrap()[(0, 0)];
    let m_dry = mass_matrix(&dry, &mut data, &[0.4]).unwrap()[(0, 0)];
    let added = std::f64::consts::PI / 4.0 * rho * ca * d * d * l.powi(3) / 3.0;
    assert!((m_wet - m_dry - added).abs() < 1e-14, "{} vs {added}", m_wet - m_dry);
    for w in [-2.5, -0.1, 0.8, 4.0] {
        let t = drag(&arm, &mut data, &[0.4], &[w]).unwrap()[0];
        let want = 0.5 * rho * cd * d * w * f64::abs(w) * l.powi(4) / 4.0;
        assert!((t - want).abs() < 1e-12 * want.abs(), "{t} vs {want}");
    }
    // turning about a vertical axis, the drag adds nothing but τ_drag; added mass only Ca
    let tau = inverse_dynamics(&arm, &mut data, &[0.0], &[1.0], &[2.0]).unwrap()[0];
    let want = m_wet * 2.0 + 0.5 * rho * cd * d * l.powi(4) / 4.0;
    assert!((tau - want).abs() < 1e-12 * want);
}

#[test]
fn link_held_still_in_a_current_feels_the_analytic_drag() {
    // link along x at q = 0, current U along y: drag per length ½ρCdD U², moment about the pivot
    // ∫ s ½ρCdD U² ds = ½ρCdD U² L²/2; the joint must resist it: τ = -½ρCdD U² L²/2
    let (rho, cd, d, l, u) = (998.0, 1.1, 0.05, 0.4, 0.7);
    let arm = single_link(rho, cd, 1.0, d, l, Vec3::new(0.0, u, 0.0));
    let mut data = Data::new(&arm);
    let t = drag(&arm, &mut data, &[0.0], &[0.0]).unwrap()[0];
    let want = -0.5 * rho * cd * d * u * u * l * l / 2.0;
    assert!((t - want).abs() < 1e-12 * want.abs(), "{t} vs {want}");
    // a current along the link exerts no normal drag
    let along = single_link(rho, cd, 1.0, d, l, Vec3::new(u, 0.0, 0.0));
    assert!(drag(&along, &mut data, &[0.0], &[0.0]).unwrap()[0].abs() < 1e-15);
}

#[test]
fn a_neutrally_buoyant_link_needs_no_holding_torque() {
    let mut rng = Lcg(7);
    let rho = 1025.0;
    let cyl = Cylinder::new(Vec3::new(0.0, 0.0, 0.0), Vec3::new(0.3, 0.05, -0.02), 0.08, DragCoefficient::Fixed(1.2), 1.0, 0.0);
    let mass = rho * cyl.volume();
    let link = Link::dry("l", mass, cyl.centre(), Mat3::from_diagonal(&Vec3::new(1e-3, 2e-2, 2e-2))).with_cylinders(vec![cyl]);
    let joints = vec![
        Joint::mdh("a", JointKind::Revolute, 0.0, 1.2, 0.0, 0.0),
        Joint::mdh("b", JointKind::Revolute, 0.2, -0.7, 0.1, 0.3),
    ];
    let arm = Model::new(
        "neutral",
        joints,
        vec![link.clone(), link],
        Pose::identity(),
        None,
        Vec3::new(0.0, 0.0, -9.81),
        Some(Fluid { density: rho, ..Fluid::seawater() }),
    )
    .unwrap();
    let mut data = Data::new(&arm);
    for _ in 0..50 {
        let q = rng.vec(2, 3.0);
        let g = gravity(&arm, &mut data, &q).unwrap();
        assert!(g.iter().all(|t| t.abs() < 1e-12), "{g:?}");
        // and the same arm in air needs a holding torque
        let mut dry = Data::new(&arm);
        let gd = gravity(&arm.with_fluid(None), &mut dry, &q).unwrap().to_vec();
        assert!(gd.iter().any(|t| t.abs() > 1e-3));
    }
}

#[test]
fn jacobian_matches_finite_differences_of_the_tool_pose() {
    let mut rng = Lcg(8);
    let arm = random_arm(&mut rng, 6, false);
    let mut data = Data::new(&arm);
    let q = rng.vec(6, 2.0);
    let j = jacobian(&arm, &mut data, &q).unwrap();
    let h = 1e-6;
    for k in 0..6 {
        let (mut qp, mut qm) = (q.clone(), q.clone());
        qp[k] += h;
        qm[k] -= h;
        let tp = forward_kinematics(&arm, &mut data, &qp).unwrap();
        let tm = forward_kinematics(&arm, &mut data, &qm).unwrap();
        let dp = (tp.origin() - tm.origin()) / (2.0 * h);
        // ω× = Ṙ Rᵀ
        let t0 = forward_kinematics(&arm, &mut data, &q).unwrap();
        let w = (tp.rotation() - tm.rotation()) / (2.0 * h) * t0.rotation().transpose();
        let wv = Vec3::new(w[(2, 1)], w[(0, 2)], w[(1, 0)]);
        for r in 0..3 {
            assert!((j[(r, k)] - wv[r]).abs() < 1e-7, "ω column {k}");
            assert!((j[(r + 3, k)] - dp[r]).abs() < 1e-7, "v column {k}");
        }
    }
}

#[test]
fn base_wrench_at_rest_is_the_net_weight() {
    let mut rng = Lcg(9);
    let arm = random_arm(&mut rng, 4, true);
    let mut data = Data::new(&arm);
    let q = rng.vec(4, 2.0);
    let z = [0.0; 4];
    // a still arm in a current is also pushed by drag; take the current away
    let arm = arm.with_fluid(Some(Fluid::seawater()));
    let w = base_wrench(&arm, &mut data, &q, &z, &z).unwrap();
    forward_kinematics(&arm, &mut data, &q).unwrap();
    let (mut force, mut moment) = (Vec3::zeros(), Vec3::zeros());
    for i in 0..arm.dof() {
        let (m, h) = arm.bodies[i].net;
        let o = data.o[i];
        force += m * arm.gravity;
        moment += (m * o.origin() + o.rotation() * h).cross(&arm.gravity);
    }
    let want = Vec6::new(moment[0], moment[1], moment[2], force[0], force[1], force[2]);
    assert!((w - want).norm() < 1e-10 * want.norm(), "{w:?} vs {want:?}");
}

#[test]
fn heavy_added_mass_simulates_stably_at_one_millisecond() {
    // a light, thick link: added inertia ten times the rigid one
    let (rho, d, l) = (1025.0, 0.1, 0.5);
    let cyl = Cylinder::new(Vec3::zeros(), Vec3::new(l, 0.0, 0.0), d, DragCoefficient::Fixed(1.2), 1.0, 0.0);
    let added = std::f64::consts::PI / 4.0 * rho * d * d * l.powi(3) / 3.0;
    let mass = 0.1 * added / (l * l / 3.0);
    let link = Link::dry("light", mass, Vec3::new(l / 2.0, 0.0, 0.0), Mat3::from_diagonal(&Vec3::new(1e-6, mass * l * l / 12.0, mass * l * l / 12.0)))
        .with_cylinders(vec![cyl]);
    let arm = Model::new(
        "light",
        vec![Joint::mdh("j", JointKind::Revolute, 0.0, 0.0, 0.0, 0.0)],
        vec![link],
        Pose::identity(),
        None,
        Vec3::new(0.0, 0.0, -9.81),
        Some(Fluid::seawater()),
    )
    .unwrap();
    let mut data = Data::new(&arm);
    let m = mass_matrix(&arm, &mut data, &[0.0]).unwrap()[(0, 0)];
    let rigid = mass_matrix(&arm.with_fluid(None), &mut data, &[0.0]).unwrap()[(0, 0)];
    assert!((m - rigid) / rigid > 9.9, "added/rigid = {}", (m - rigid) / rigid);
    let (mut q, mut qd) = (vec![0.0], vec![5.0]);
    let mut last = f64::INFINITY;
    for _ in 0..5000 {
        rk4(&arm, &mut data, &mut q, &mut qd, 1e-3);
        assert!(qd[0].is_finite() && qd[0].abs() <= last + 1e-12, "speed grew: {} -> {}", last, qd[0]);
        last = qd[0].abs();
    }
    assert!(qd[0] > 0.0 && qd[0] < 5.0);
}

#[test]
fn seed_arm_reproduces_the_consistent_printed_terms() {
    // the seed paper's D (docs/seed-paper.md), dry and without the payload (the paper's D has no payload inertia):
    // D12 = 0.0319 cos t2, D13 = -0.0004 cos t2, D22 = 0.08328, D33 = 0.0004, and the
    // cos 2t2 part of D11 is -0.0413. The printed constant and sin t2 parts of D11 are not
    // consistent with the parameters (docs/paper-reproduction.md).
    let arm = load_builtin("lin2010").unwrap().with_fluid(None).with_payload(None);
    let mut data = Data::new(&arm);
    let k = 64;
    let mut c2 = 0.0;
    for s in 0..k {
        let t2 = 2.0 * std::f64::consts::PI * s as f64 / k as f64;
        let q = [0.3, t2, -0.8];
        let m: DMatrix<f64> = mass_matrix(&arm, &mut data, &q).unwrap().clone();
        assert!((m[(0, 1)] - 0.0319 * t2.cos()).abs() < 5e-5);
        assert!((m[(0, 2)] + 0.0004 * t2.cos()).abs() < 5e-6);
        assert!((m[(1, 1)] - 0.08328).abs() < 5e-6);
        assert!((m[(2, 2)] - 0.0004).abs() < 5e-7);
        assert!(m[(1, 2)].abs() < 1e-12);
        c2 += 2.0 * m[(0, 0)] * (2.0 * t2).cos() / k as f64;
    }
    assert!((c2 + 0.0413).abs() < 5e-5, "cos 2t2 part of D11: {c2}");
}

#[test]
fn sizes_and_values_are_checked_at_the_boundary() {
    let arm = load_builtin("lin2010").unwrap();
    let mut data = Data::new(&arm);
    let e = inverse_dynamics(&arm, &mut data, &[0.0; 2], &[0.0; 3], &[0.0; 3]).unwrap_err();
    assert_eq!(e.to_string(), "q: expected shape (3,), got (2,)");
    let e = forward_dynamics(&arm, &mut data, &[0.0; 3], &[0.0; 3], &[0.0, f64::NAN, 0.0], None).unwrap_err();
    assert_eq!(e.to_string(), "tau: entry 1 is not finite (NaN)");
    let e = forward_dynamics(&arm, &mut data, &[0.0; 3], &[0.0; 3], &[0.0; 3], Some(&[Vec6::zeros()])).unwrap_err();
    assert_eq!(e.to_string(), "fext: expected shape (3, 6), got (1, 6)");
}

#[test]
fn external_wrenches_enter_as_forces_on_the_bodies() {
    // τ(f_ext) = τ(0) - Jᵀ f at the tool, for a force applied at the tool frame's origin
    let mut rng = Lcg(10);
    let arm = random_arm(&mut rng, 5, false);
    let mut data = Data::new(&arm);
    let (q, qd, qdd) = (rng.vec(5, 1.0), rng.vec(5, 1.0), rng.vec(5, 1.0));
    let tau0 = inverse_dynamics(&arm, &mut data, &q, &qd, &qdd).unwrap().to_vec();
    let j = jacobian(&arm, &mut data, &q).unwrap();
    let f_world = Vec3::new(1.0, -2.0, 0.5);
    // the same force on the last body, in its coordinates, about its origin
    let o = data.o[4];
    let p_tool_body = arm.frames[arm.tool].placement.origin();
    let f_body = o.rotation().transpose() * f_world;
    let mut fext = vec![Vec6::zeros(); 5];
    let n = p_tool_body.cross(&f_body);
    fext[4] = Vec6::new(n[0], n[1], n[2], f_body[0], f_body[1], f_body[2]);
    let tau = rnea(&arm, &mut data, &q, &qd, &qdd, Some(&fext), Terms::ALL).unwrap().to_vec();
    for k in 0..5 {
        let jt_f: f64 = (0..3).map(|r| j[(r + 3, k)] * f_world[r]).sum();
        assert!((tau[k] - (tau0[k] - jt_f)).abs() < 1e-12, "joint {k}");
    }
}

#[test]
fn lane_batches_match_one_state_at_a_time() {
    use crate::algo::batch::rnea_batch;
    use crate::simd::dispatch::Width;
    let mut rng = Lcg(2024);
    let seed = load_builtin("lin2010").unwrap();
    let mut arms = vec![seed.clone(), seed.with_fluid(None)];
    for n in 1..=7 {
        arms.push(random_arm(&mut rng, n, n % 2 == 0));
        arms.push(random_arm(&mut rng, n, n % 2 == 1));
    }
    // still water too: a current changes which terms the recursion takes
    arms.push(random_arm(&mut rng, 4, true).with_fluid(Some(Fluid::freshwater())));
    let subsets = [
        Terms::ALL,
        Terms { inertia: false, velocity: false, gravity: true, drag: false },
        Terms { inertia: true, velocity: true, gravity: false, drag: true },
    ];
    for arm in &arms {
        let n = arm.dof();
        let rows = 37; // not a multiple of any width: the last group is padded
        let mut q = rng.vec(rows * n, 4.0);
        q[n] = 1e6; // far outside the lane sin_cos's fast range
        let (qd, qdd) = (rng.vec(rows * n, 2.0), rng.vec(rows * n, 3.0));
        let mut data = Data::new(arm);
        for terms in subsets {
            let want: Vec<f64> = (0..rows)
                .flat_map(|k| {
                    let s = k * n..(k + 1) * n;
                    rnea(arm, &mut data, &q[s.clone()], &qd[s.clone()], &qdd[s], None, terms).unwrap().to_vec()
                })
                .collect();
            for width in Width::supported() {
                let mut got = vec![0.0; rows * n];
                rnea_batch(arm, &q, &qd, &qdd, terms, &mut got, Some(width)).unwrap();
                for k in 0..rows {
                    let s = k * n..(k + 1) * n;
                    assert!(
                        close(&got[s.clone()], &want[s.clone()], 1e-12),
                        "{width:?} row {k} of a {n}-joint arm, {terms:?}: {:?} vs {:?}",
                        &got[s.clone()],
                        &want[s]
                    );
                }
            }
        }
    }
}

#[test]
fn lane_batches_check_their_inputs() {
    use crate::algo::batch::rnea_batch;
    let arm = load_builtin("lin2010").unwrap();
    let mut q = vec![0.1; 12];
    let z = vec![0.0; 12];
    let mut out = vec![0.0; 12];
    q[7] = f64::NAN;
    let e = rnea_batch(&arm, &q, &z, &z, Terms::ALL, &mut out, None).unwrap_err().to_string();
    assert!(e.contains("q[2]") && e.contains("entry 1"), "{e}");
    let e = rnea_batch(&arm, &z, &z[..11], &z, Terms::ALL, &mut out, None).unwrap_err().to_string();
    assert!(e.contains("qd"), "{e}");
}

#[test]
fn dh_steps_equal_the_general_placement() {
    // a D-H row's elementary steps (motion, force, gravity and inertia transforms) against the
    // same joint's placement as a pose; half the rows with the special values that the
    // inertia's transform takes shortcuts for (a twist of a multiple of 90° given in degrees,
    // a zero twist, a zero `a` or `d`)
    use crate::spatial::{Sym6, S6, V3};
    let mut rng = Lcg(77);
    for k in 0..200 {
        let (mut a, mut alpha, mut d, theta) = (rng.uniform(-0.4, 0.4), rng.uniform(-3.0, 3.0), rng.uniform(-0.3, 0.3), rng.next());
        if k % 4 >= 2 {
            alpha = [0.0f64, 90.0, -90.0, 180.0, 270.0][(k / 4) % 5].to_radians();
            if (k / 4) % 3 == 0 {
                a = 0.0;
            }
            if (k / 4) % 2 == 0 {
                d = 0.0;
            }
        }
        let joint = if k % 2 == 0 {
            Joint::mdh("j", JointKind::Revolute, a, alpha, d, theta)
        } else {
            Joint::dh("j", JointKind::Revolute, a, alpha, d, theta)
        };
        let q = rng.uniform(-4.0, 4.0);
        let x = joint.xf_t(q);
        let pose = joint.pose_t(&x);
        let (pm, jm) = (pose.to_matrix(), joint.placement(q).to_matrix());
        assert!((0..16).all(|k| (pm[k / 4][k % 4] - jm[k / 4][k % 4]).abs() < 1e-14));
        let m = S6::from(Vec6::from_fn(|_, _| rng.next()));
        let close6 = |p: &S6<f64>, q: &S6<f64>| (Vec6::from(*p) - Vec6::from(*q)).norm() < 1e-13;
        assert!(close6(&joint.to_child_t(&x, &m), &pose.motion_to_child(&m)));
        assert!(close6(&joint.to_parent_t(&x, &m), &pose.force_to_parent(&m)));
        let g = V3::from(rng.vec3(1.0));
        assert!((Vec3::from(joint.rot_to_child_t(&x, &g)) - Vec3::from(pose.r.tr_mul(&g))).norm() < 1e-14);
        let b = nalgebra::Matrix6::<f64>::from_fn(|_, _| rng.next());
        let inertia = Sym6::<f64>::splat(&(b * b.transpose()));
        let (steps, general) = (joint.inertia_to_parent_t(&x, &inertia).lane(0), inertia.to_parent(&pose).lane(0));
        assert!((steps - general).norm() < 1e-12 * general.norm(), "{steps} vs {general}");
    }
    // a quarter twist is exact: cos(90° in radians) = 6e-17 is taken as 0
    let r = Joint::mdh("j", JointKind::Revolute, 0.1, 90f64.to_radians(), 0.2, 0.0).placement(0.0).rotation();
    assert_eq!(r, nalgebra::Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0));
}

/// Each row of the lanes' breakdown ([`torque_terms_rows`]) against one state's, on `rows`
/// random states of `arm`.
pub(crate) fn check_breakdown_rows(arm: &Model, rng: &mut Lcg, rows: usize, q: impl Fn(&mut Lcg) -> Vec<f64>) {
    use crate::algo::terms::{torque_terms_rows, Given, TermsOut, TermsWork};
    let nv = arm.nv();
    let states: Vec<[Vec<f64>; 3]> = (0..rows).map(|_| [q(rng), rng.vec(nv, 1.5), rng.vec(nv, 3.0)]).collect();
    let flat = |j: usize| states.iter().flat_map(|s| s[j].clone()).collect::<Vec<f64>>();
    let (q, qd, qdd) = (flat(0), flat(1), flat(2));
    // the plant's workspace as a simulation's leaves it at each sample (the ABA at its
    // (q, q̇), under any torque): the body drag and a floating base's state, for the
    // breakdown to take instead of computing them
    let n = arm.dof();
    let plants: Vec<Data> = states
        .iter()
        .map(|[q, qd, _]| {
            let mut data = Data::new(arm);
            crate::algo::aba::forward_dynamics(arm, &mut data, q, qd, &vec![0.3; nv], None).unwrap();
            data
        })
        .collect();
    let plant_drag: Vec<f64> = plants.iter().flat_map(|d| d.drag[..n].iter().flat_map(|d| d.to_array())).collect();
    let plant_base: Vec<f64> =
        plants.iter().flat_map(|d| d.base_g.0.into_iter().chain(d.base_u.0).chain(d.base_v.to_array())).collect();
    let given = Given {
        drag: arm.fluid.is_some().then_some(&plant_drag[..]),
        base: arm.floating().then_some(&plant_base[..]),
    };
    let mut data = Data::new(arm);
    let want: Vec<_> = states.iter().map(|[q, qd, qdd]| torque_terms(arm, &mut data, q, qd, qdd).unwrap()).collect();
    for (lanes, with_plant) in [("the CPU's", false), ("the CPU's", true), ("two", false), ("two", true)] {
        let mut work = if lanes == "two" { TermsWork::two_lanes(arm) } else { TermsWork::new(arm) };
        let lanes = format!("{lanes} lanes{}", if with_plant { ", the plant's drag and base given" } else { "" });
        let given = if with_plant { given } else { Given::default() };
        // whole rows
        let mut out = vec![f64::NAN; rows * 7 * nv];
        torque_terms_rows(arm, &mut work, &q, &qd, &qdd, &given, TermsOut::Rows(&mut out));
        for (r, want) in want.iter().enumerate() {
            for (k, part) in want.parts.iter().enumerate() {
                let got = &out[(r * 7 + k) * nv..(r * 7 + k + 1) * nv];
                assert!(close(got, part, 1e-12), "{lanes}, row {r}, part {k}: {got:?} vs {part:?}");
            }
        }
        // the joints' entries appended to each part's series, after what they held
        let mut series: Vec<Vec<f64>> = (0..7).map(|k| vec![k as f64]).collect();
        torque_terms_rows(arm, &mut work, &q, &qd, &qdd, &given, TermsOut::Joints(&mut series));
        for (k, series) in series.iter().enumerate() {
            assert_eq!((series.len(), series[0]), (1 + rows * n, k as f64), "{lanes}, part {k}");
            for (r, got) in series[1..].chunks(n).enumerate() {
                let part = &want[r].parts[k][nv - n..];
                assert!(close(got, part, 1e-12), "{lanes}, row {r}, part {k}'s joints: {got:?} vs {part:?}");
            }
        }
        // a run's breakdown (sample by sample, in lane order, flushed at each full block and
        // at the end), the same states taken `repeat` times to cross a block's end
        let repeat = 40usize.div_ceil(rows);
        let mut run = crate::sim::Breakdown::with_work(arm, work);
        let mut terms = vec![Vec::new(); 9];
        for _ in 0..repeat {
            for (r, [q, qd, qdd]) in states.iter().enumerate() {
                run.push(arm, q, qd, qdd, with_plant.then_some(&plants[r]), &mut terms);
            }
        }
        run.flush(arm, &mut terms);
        for (k, series) in terms[..7].iter().enumerate() {
            assert_eq!(series.len(), repeat * rows * n, "{lanes} lanes, part {k}");
            for (s, got) in series.chunks(n).enumerate() {
                let part = &want[s % rows].parts[k][nv - n..];
                assert!(close(got, part, 1e-12), "{lanes} lanes, the run's sample {s}, part {k}: {got:?} vs {part:?}");
            }
        }
    }
}

#[test]
fn the_breakdown_in_lanes_is_each_states_breakdown() {
    // the simulation records its breakdown a block of samples at a time, a sample per lane;
    // 7 rows: a last group padded, at four lanes and at two
    let mut rng = Lcg(31);
    for (n, wet) in [(3, true), (5, false), (4, true)] {
        let arm = random_arm(&mut rng, n, wet);
        check_breakdown_rows(&arm, &mut rng, 7, |rng| rng.vec(n, 2.0));
    }
    let seed = load_builtin("lin2010").unwrap();
    check_breakdown_rows(&seed, &mut rng, 7, |rng| rng.vec(3, 2.0));
    // in a current
    let current = seed.with_fluid(seed.fluid.map(|f| crate::hydro::Fluid { current: Vec3::new(0.4, -0.2, 0.1), ..f }));
    check_breakdown_rows(&current, &mut rng, 5, |rng| rng.vec(3, 2.0));
}

#[test]
fn the_regressor_times_the_inertial_parameters_is_the_torque_in_vacuum() {
    use crate::algo::{inertial_parameters, regressor};
    let mut rng = Lcg(31);
    let mut arms: Vec<Model> = (1..=7).map(|n| random_arm(&mut rng, n, n % 2 == 0)).collect();
    // a tree (the Alpha 5's jaws) and the seed arm in water, payload included
    arms.push(load_builtin("alpha5").unwrap());
    arms.push(load_builtin("lin2010").unwrap());
    for arm in &arms {
        let (n, dry) = (arm.dof(), arm.with_fluid(None));
        let pi = inertial_parameters(arm);
        assert_eq!(pi.len(), 10 * n);
        let mut data = Data::new(arm);
        let mut dry_data = Data::new(&dry);
        for _ in 0..5 {
            let (q, qd, qdd) = (rng.vec(n, 2.0), rng.vec(n, 1.5), rng.vec(n, 3.0));
            let y = regressor(arm, &mut data, &q, &qd, &qdd).unwrap().to_vec();
            let tau: Vec<f64> = (0..n).map(|j| (0..10 * n).map(|k| y[j * 10 * n + k] * pi[k]).sum()).collect();
            let want = inverse_dynamics(&dry, &mut dry_data, &q, &qd, &qdd).unwrap();
            assert!(close(&tau, want, 1e-12), "{}: {tau:?} vs {want:?}", arm.name);
            // a body's columns vanish on the joints that do not carry it
            for i in 0..n {
                for j in 0..n {
                    let mut a = Some(i);
                    while a.is_some_and(|b| b != j) {
                        a = arm.parents[a.unwrap()];
                    }
                    if a.is_none() {
                        assert!((0..10).all(|k| y[j * 10 * n + 10 * i + k] == 0.0));
                    }
                }
            }
        }
    }
    let floating = load_builtin("bluerov2_alpha5").unwrap();
    let mut data = Data::new(&floating);
    let (q, v) = (vec![0.0; floating.nq()], vec![0.0; floating.nv()]);
    assert!(regressor(&floating, &mut data, &q, &v, &v).is_err());
}
