//! Identities of the floating base: random trees on a free vehicle, dry and wet, with a
//! current and lumped hull coefficients.

use nalgebra::DVector;

use crate::algo::floating::base_pose;
use crate::algo::Data;
use crate::hydro::{Cylinder, DragCoefficient, Fluid};
use crate::tests::{random_lumped, Lcg};
use crate::joint::{Joint, JointKind};
use crate::model::{Link, LinkSpec, Model, Payload, Thruster};
use crate::spatial::{Mat3, Mat6, Pose, Vec3, V3};
use crate::{base_wrench, forward_dynamics, forward_kinematics, inverse_dynamics, jacobian, mass_matrix, rnea, torque_terms, Terms};

impl Lcg {
    /// A random configuration of a floating model: a random position and unit quaternion,
    /// then the joints.
    pub(crate) fn q(&mut self, model: &Model) -> Vec<f64> {
        let mut q = self.vec3(2.0).as_slice().to_vec();
        let quat = DVector::from_vec(self.vec(4, 1.0)).normalize();
        q.extend(quat.iter());
        q.extend(self.vec(model.dof(), 2.0));
        q
    }
}

/// A random tree of `n` joints on a vehicle (a tree: each link hangs from a random earlier
/// one or the base), wet with cylinders, lumped bodies and a current if `wet`.
pub(crate) fn random_vehicle(seed: u64, n: usize, wet: bool) -> Model {
    let mut rng = Lcg(seed);
    let mut specs = vec![];
    for i in 0..n {
        let kind = if rng.next() > 0.6 { JointKind::Prismatic } else { JointKind::Revolute };
        let pre = Pose::new(&Pose::rot_axis(&rng.vec3(1.0).normalize(), rng.uniform(0.0, 3.0)).rotation(), &rng.vec3(0.3));
        let joint = Joint::general(&format!("j{i}"), kind, pre, rng.vec3(1.0).normalize(), rng.next(), Pose::identity());
        let mut link = Link::dry(&format!("l{i}"), rng.uniform(0.2, 3.0), rng.vec3(0.2), rng.inertia());
        if wet {
            let from = rng.vec3(0.1);
            let to = from + rng.vec3(0.3) + Vec3::new(0.05, 0.0, 0.0);
            let cyl = Cylinder::new(from, to, rng.uniform(0.03, 0.12), DragCoefficient::Fixed(rng.uniform(0.5, 1.5)), rng.uniform(0.5, 1.2), 0.005);
            link = link.with_cylinders(vec![cyl]);
            if rng.next() > 0.0 {
                link.lumped.push(random_lumped(&mut rng, 1.0));
            }
        }
        let parent = if i == 0 || rng.next() > 0.3 { (i > 0).then(|| (rng.uniform(0.0, i as f64) as usize).min(i - 1)) } else { None };
        specs.push(LinkSpec { joint, link, parent });
    }
    let payload = Some(Payload { mass: 0.5, com: rng.vec3(0.05), inertia: rng.inertia() * 0.1, volume: 2e-4, cob: rng.vec3(0.05) });
    let fluid = wet.then(|| Fluid { current: rng.vec3(0.5), ..Fluid::seawater() });
    let arm = Model::tree("random", specs, vec![], payload.map(|p| (p, "tool".to_string())), Vec3::new(0.0, 0.0, -9.81), fluid).unwrap();
    let mut hull = Link::dry("hull", rng.uniform(5.0, 20.0), rng.vec3(0.05), rng.inertia() * 10.0);
    hull.volume = hull.mass / 1000.0;
    hull.cob = rng.vec3(0.05);
    if wet {
        hull.lumped.push(random_lumped(&mut rng, 20.0));
    }
    let thrusters = vec![Thruster {
        name: "t".into(),
        position: Vec3::new(0.2, 0.1, 0.0),
        direction: Vec3::x(),
        min: -10.0,
        max: 10.0,
        time_constant: 0.0,
    }];
    arm.on_vehicle("vehicle", Some(hull), thrusters).unwrap()
}

fn close(a: &[f64], b: &[f64], tol: f64) -> bool {
    let scale = b.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tol * scale) && a.len() == b.len()
}

#[test]
fn floating_sizes_follow_the_free_flyer_convention() {
    let m = random_vehicle(1, 4, false);
    assert_eq!((m.dof(), m.nq(), m.nv()), (4, 11, 10));
    let mut data = Data::new(&m);
    let mut rng = Lcg(9);
    let q = rng.q(&m);
    let z = vec![0.0; m.nv()];
    assert_eq!(inverse_dynamics(&m, &mut data, &q, &z, &z).unwrap().len(), 10);
    // a quaternion that is not a unit is refused, naming it
    let mut bad = q.clone();
    bad[6] += 0.1;
    let e = inverse_dynamics(&m, &mut data, &bad, &z, &z).unwrap_err().to_string();
    assert!(e.contains("quaternion"), "{e}");
    assert!(inverse_dynamics(&m, &mut data, &q[..10], &z, &z).is_err());
}

#[test]
fn the_base_gravity_of_poses_is_the_gravity_rneas() {
    // the station keeping's feedforward (one pass of poses) against G(q)'s first six entries
    let mut models: Vec<Model> = [1, 3, 8, 12].iter().flat_map(|&n| [random_vehicle(40 + n, n as usize, false), random_vehicle(50 + n, n as usize, true)]).collect();
    models.extend(["bluerov2_alpha5", "rexrov_oberon7"].map(|name| crate::io::load_builtin(name).unwrap()));
    for m in &models {
        let mut data = Data::new(m);
        let mut rng = Lcg(7);
        for _ in 0..5 {
            let q = rng.q(m);
            let g0 = V3::from(base_pose(&q).rotation().transpose() * m.gravity);
            crate::joint::placements_t(&m.joints, &q[7..], &mut data.xf);
            let got = crate::algo::kinematics::base_gravity(m, &data.xf, &mut data.net, &g0);
            let want = crate::gravity(m, &mut data, &q).unwrap();
            assert!(close(&got, &want[..6], 1e-12), "{}: {got:?} vs {:?}", m.name, &want[..6]);
        }
    }
}

#[test]
fn floating_forward_dynamics_inverts_inverse_dynamics() {
    for n in [1, 2, 5, 8, 12] {
        for wet in [false, true] {
            let m = random_vehicle(10 + n as u64, n, wet);
            let mut rng = Lcg(100 + n as u64);
            let mut data = Data::new(&m);
            let (q, v, a) = (rng.q(&m), rng.vec(m.nv(), 1.5), rng.vec(m.nv(), 3.0));
            let tau = inverse_dynamics(&m, &mut data, &q, &v, &a).unwrap().to_vec();
            let back = forward_dynamics(&m, &mut data, &q, &v, &tau, None).unwrap();
            assert!(close(back, &a, 1e-9), "n={n} wet={wet}: {back:?} vs {a:?}");
        }
    }
}

#[test]
fn floating_mass_matrix_columns_are_unit_acceleration_forces() {
    for (n, wet) in [(3, false), (6, true), (9, true)] {
        let m = random_vehicle(20 + n as u64, n, wet);
        let mut rng = Lcg(7);
        let mut data = Data::new(&m);
        let (q, v) = (rng.q(&m), rng.vec(m.nv(), 1.0));
        let nv = m.nv();
        let mm = mass_matrix(&m, &mut data, &q).unwrap();
        let z = vec![0.0; nv];
        // τ(q, v, e_k) - τ(q, v, 0) = M e_k: the velocity terms cancel (drag and the current too)
        let h = rnea(&m, &mut data, &q, &v, &z, None, Terms::ALL).unwrap().to_vec();
        for k in 0..nv {
            let mut e = z.clone();
            e[k] = 1.0;
            let t = rnea(&m, &mut data, &q, &v, &e, None, Terms::ALL).unwrap();
            let col: Vec<f64> = t.iter().zip(&h).map(|(a, b)| a - b).collect();
            assert!(close(&col, mm.column(k).as_slice(), 1e-9), "n={n} column {k}");
        }
        assert!((&mm - mm.transpose()).norm() < 1e-12 * mm.norm());
        assert!(mm.clone().cholesky().is_some(), "M must be positive definite");
    }
}

#[test]
fn floating_breakdown_sums_to_the_inverse_dynamics() {
    let m = random_vehicle(31, 6, true);
    let mut rng = Lcg(3);
    let mut data = Data::new(&m);
    let (q, v, a) = (rng.q(&m), rng.vec(m.nv(), 1.0), rng.vec(m.nv(), 2.0));
    let tau = inverse_dynamics(&m, &mut data, &q, &v, &a).unwrap().to_vec();
    let parts = torque_terms(&m, &mut data, &q, &v, &a).unwrap();
    let sum: Vec<f64> = (0..m.nv()).map(|i| parts.parts.iter().map(|p| p[i]).sum()).collect();
    assert!(close(&sum, &tau, 1e-11), "{sum:?} vs {tau:?}");
    // and the breakdown the simulation takes, a sample per lane
    crate::tests::check_breakdown_rows(&m, &mut rng, 7, |rng| rng.q(&m));
    let alpha = crate::io::load_builtin("bluerov2_alpha5").unwrap();
    crate::tests::check_breakdown_rows(&alpha, &mut rng, 6, |rng| rng.q(&alpha));
}

#[test]
fn a_vehicle_held_still_feels_the_fixed_base_arm_wrench() {
    // the joints' torques and the arm's wrench on the vehicle, with the vehicle at rest at the
    // origin, are the fixed-base model's; the vehicle's own entry adds its net weight
    for wet in [false, true] {
        // (in still water: a hull held in a current would feel its drag too)
        let m = random_vehicle(41, 5, wet);
        let m = m.with_fluid(m.fluid.map(|f| Fluid { current: Vec3::zeros(), ..f }));
        let mut fixed = m.clone();
        fixed.vehicle = None;
        fixed.base = Link::massless("base");
        let fixed = fixed.with_fluid(fixed.fluid);
        let mut rng = Lcg(5);
        let n = m.dof();
        let (qj, qd, qdd) = (rng.vec(n, 1.0), rng.vec(n, 1.0), rng.vec(n, 1.0));
        let mut q = vec![0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0];
        q.extend(&qj);
        let pad = |x: &[f64]| [vec![0.0; 6], x.to_vec()].concat();
        let mut data = Data::new(&m);
        let tau = inverse_dynamics(&m, &mut data, &q, &pad(&qd), &pad(&qdd)).unwrap().to_vec();
        let mut fdata = Data::new(&fixed);
        let want = inverse_dynamics(&fixed, &mut fdata, &qj, &qd, &qdd).unwrap().to_vec();
        assert!(close(&tau[6..], &want, 1e-12), "wet={wet}");
        let w = base_wrench(&fixed, &mut fdata, &qj, &qd, &qdd).unwrap();
        // the vehicle's own load at rest: its weight minus buoyancy, held: -[h × g; m g]
        let v = &m.vehicle.as_ref().unwrap().body;
        let (mn, h) = v.net;
        let g = m.gravity;
        let own_force = -mn * g;
        let own_moment = -h.cross(&g);
        for k in 0..3 {
            // τ_0 = own + (what the base gives the arm) = own - (the arm's wrench on the base)
            assert!((tau[k] - (own_force[k] - w[3 + k])).abs() < 1e-9 * (1.0 + w.norm()), "force {k}, wet={wet}");
            assert!((tau[3 + k] - (own_moment[k] - w[k])).abs() < 1e-9 * (1.0 + w.norm()), "moment {k}, wet={wet}");
        }
        let wf = base_wrench(&m, &mut data, &q, &pad(&qd), &pad(&qdd)).unwrap();
        assert!((wf - w).norm() < 1e-9 * (1.0 + w.norm()), "the arm's wrench on a floating vehicle at rest");
    }
}

#[test]
fn floating_jacobian_matches_finite_differences() {
    let m = random_vehicle(51, 5, false);
    let mut rng = Lcg(11);
    let mut data = Data::new(&m);
    let q = rng.q(&m);
    let jac = jacobian(&m, &mut data, &q).unwrap();
    let v = rng.vec(m.nv(), 1.0);
    let twist = &jac * DVector::from_vec(v.clone());
    // move along v for ±h: the base by its body twist (first order), the joints by their rates
    let h = 1e-6;
    let step = |s: f64| {
        let mut qs = q.clone();
        let x = base_pose(&q);
        let r = x.rotation();
        let dp = r * Vec3::new(v[0], v[1], v[2]) * (s * h);
        let w = Vec3::new(v[3], v[4], v[5]) * (s * h);
        let rn = r * Pose::rot_axis(&w.normalize(), w.norm()).rotation();
        let quat = nalgebra::UnitQuaternion::from_matrix(&rn);
        qs[0] += dp[0];
        qs[1] += dp[1];
        qs[2] += dp[2];
        qs[3..7].copy_from_slice(&[quat.i, quat.j, quat.k, quat.w]);
        for i in 0..m.dof() {
            qs[7 + i] += s * h * v[6 + i];
        }
        forward_kinematics(&m, &mut Data::new(&m), &qs).unwrap()
    };
    let (tp, tm) = (step(1.0), step(-1.0));
    let dp = (tp.origin() - tm.origin()) / (2.0 * h);
    let dr = (tp.rotation() - tm.rotation()) / (2.0 * h) * forward_kinematics(&m, &mut data, &q).unwrap().rotation().transpose();
    let w = Vec3::new(dr[(2, 1)], dr[(0, 2)], dr[(1, 0)]);
    for k in 0..3 {
        assert!((twist[k] - w[k]).abs() < 1e-6, "ω {k}: {} vs {}", twist[k], w[k]);
        assert!((twist[3 + k] - dp[k]).abs() < 1e-6, "v {k}: {} vs {}", twist[3 + k], dp[k]);
    }
}

#[test]
fn floating_energy_is_conserved_in_vacuum_and_in_inviscid_water() {
    // E = ½ vᵀ M v + U, U = -g · Σ (net first moments in the world); integrated by RK4 on the
    // manifold (the base's rotation through its exponential)
    for wet in [false, true] {
        let mut m = random_vehicle(61, 3, wet);
        if wet {
            // inviscid: keep the added mass, drop every damping and drag
            for l in m.links.iter_mut() {
                for c in l.cylinders.iter_mut() {
                    c.cd = DragCoefficient::Fixed(0.0);
                    c.cf = 0.0;
                }
                for b in l.lumped.iter_mut() {
                    b.linear = Mat6::zeros();
                    b.quadratic = [0.0; 6];
                }
            }
            for b in m.base.lumped.iter_mut() {
                b.linear = Mat6::zeros();
                b.quadratic = [0.0; 6];
            }
            m = m.with_fluid(m.fluid.map(|f| Fluid { current: Vec3::zeros(), ..f }));
        }
        let mut data = Data::new(&m);
        let mut rng = Lcg(8);
        let mut q = rng.q(&m);
        let mut v = rng.vec(m.nv(), 0.5);
        let e0 = energy(&m, &mut data, &q, &v);
        for _ in 0..1000 {
            rk4_manifold(&m, &mut data, &mut q, &mut v, 1e-3);
        }
        let e1 = energy(&m, &mut data, &q, &v);
        assert!((e1 - e0).abs() < 1e-8 * e0.abs().max(1.0), "wet={wet}: energy {e0} -> {e1}");
    }
}

/// ½ vᵀ M v + the potential of weight minus buoyancy, the vehicle's included.
fn energy(m: &Model, data: &mut Data, q: &[f64], v: &[f64]) -> f64 {
    let mm = mass_matrix(m, data, q).unwrap();
    let vv = DVector::from_vec(v.to_vec());
    let kinetic = 0.5 * vv.dot(&(&mm * &vv));
    forward_kinematics(m, data, q).unwrap();
    let g = m.gravity;
    let x = base_pose(q);
    let (mb, hb) = m.vehicle.as_ref().unwrap().body.net;
    let mut u = -g.dot(&(mb * x.origin() + x.rotation() * hb));
    for i in 0..m.dof() {
        let (mn, h) = m.bodies[i].net;
        let o = data.o[i];
        u -= g.dot(&(mn * o.origin() + o.rotation() * h));
    }
    kinetic + u
}

/// `q ⊕ δ`: the base moved by `δ[0..6]` (its body-frame `[v; ω] dt`, rotation and translation
/// taken separately, the position in the world along `R δ_v`), the joints by the rest.
fn retract(q0: &[f64], dx: &[f64], x0: &Pose) -> Vec<f64> {
    let r0 = x0.rotation();
    let mut q = q0.to_vec();
    // p = p0 + R0 J-corrected step: for the test's order the chart is (p in the world, θ)
    let dp = Vec3::new(dx[0], dx[1], dx[2]);
    let th = Vec3::new(dx[3], dx[4], dx[5]);
    let r = if th.norm() > 0.0 { r0 * Pose::rot_axis(&th.normalize(), th.norm()).rotation() } else { r0 };
    let quat = nalgebra::UnitQuaternion::from_matrix(&r);
    for k in 0..3 {
        q[k] = q0[k] + dp[k];
    }
    q[3..7].copy_from_slice(&[quat.i, quat.j, quat.k, quat.w]);
    for i in 7..q.len() {
        q[i] = q0[i] + dx[i - 1];
    }
    q
}

/// The chart's rates at `ξ = (δp, θ, δq)`: `δṗ = R v`, `θ̇ = J_r(θ)⁻¹ ω`, `δq̇ = q̇`.
fn chart_rates(q: &[f64], v: &[f64], th: &Vec3) -> Vec<f64> {
    let r = base_pose(q).rotation();
    let dp = r * Vec3::new(v[0], v[1], v[2]);
    let w = Vec3::new(v[3], v[4], v[5]);
    let t = th.norm();
    let k = crate::spatial::skew(th);
    let jinv = if t < 1e-8 {
        Mat3::identity() + 0.5 * k
    } else {
        Mat3::identity() + 0.5 * k + (1.0 / (t * t) - (1.0 + t.cos()) / (2.0 * t * t.sin())) * k * k
    };
    let dth = jinv * w;
    let mut out = vec![dp[0], dp[1], dp[2], dth[0], dth[1], dth[2]];
    out.extend_from_slice(&v[6..]);
    out
}

/// One RK4 step in the chart centred at `q` (Munthe-Kaas): exact on the manifold, the
/// quaternion a unit by construction.
fn rk4_manifold(m: &Model, data: &mut Data, q: &mut Vec<f64>, v: &mut Vec<f64>, h: f64) {
    let x0 = base_pose(q);
    let nv = m.nv();
    let zero = vec![0.0; nv];
    let q0 = q.clone();
    let v0 = v.clone();
    let mut f = |xi: &[f64], vv: &[f64]| -> (Vec<f64>, Vec<f64>) {
        let qs = retract(&q0, xi, &x0);
        let acc = forward_dynamics(m, data, &qs, vv, &zero, None).unwrap().to_vec();
        (chart_rates(&qs, vv, &Vec3::new(xi[3], xi[4], xi[5])), acc)
    };
    let add = |x: &[f64], k: &[f64], s: f64| -> Vec<f64> { x.iter().zip(k).map(|(a, b)| a + s * b).collect() };
    let xi0 = vec![0.0; nv];
    let (k1x, k1v) = f(&xi0, &v0);
    let (k2x, k2v) = f(&add(&xi0, &k1x, h / 2.0), &add(&v0, &k1v, h / 2.0));
    let (k3x, k3v) = f(&add(&xi0, &k2x, h / 2.0), &add(&v0, &k2v, h / 2.0));
    let (k4x, k4v) = f(&add(&xi0, &k3x, h), &add(&v0, &k3v, h));
    let xi: Vec<f64> = (0..nv).map(|i| h / 6.0 * (k1x[i] + 2.0 * k2x[i] + 2.0 * k3x[i] + k4x[i])).collect();
    *v = (0..nv).map(|i| v0[i] + h / 6.0 * (k1v[i] + 2.0 * k2v[i] + 2.0 * k3v[i] + k4v[i])).collect();
    *q = retract(&q0, &xi, &x0);
}

#[test]
fn the_breakdown_batch_checks_each_row_and_equals_the_one_state_calls() {
    use crate::algo::batch::torque_terms_batch;
    let m = crate::io::load_builtin("bluerov2_alpha5").unwrap();
    let (nq, nv) = (m.nq(), m.nv());
    let mut rng = Lcg(12);
    let rows = 9;
    let q: Vec<f64> = (0..rows).flat_map(|_| rng.q(&m)).collect();
    let (qd, qdd) = (rng.vec(rows * nv, 1.0), rng.vec(rows * nv, 2.0));
    let mut out = vec![0.0; rows * 7 * nv];
    torque_terms_batch(&m, &q, &qd, &qdd, &mut out).unwrap();
    let mut data = Data::new(&m);
    for r in 0..rows {
        let s = r * nv..(r + 1) * nv;
        let want = torque_terms(&m, &mut data, &q[r * nq..(r + 1) * nq], &qd[s.clone()], &qdd[s]).unwrap();
        for (k, part) in want.parts.iter().enumerate() {
            assert!(close(&out[(r * 7 + k) * nv..(r * 7 + k + 1) * nv], part, 1e-12), "row {r}, part {k}");
        }
    }
    // a row whose quaternion is not a unit one is named
    let mut bad = q.clone();
    bad[5 * nq + 6] = 2.0;
    let e = torque_terms_batch(&m, &bad, &qd, &qdd, &mut out).unwrap_err().to_string();
    assert!(e.contains("q[5]") && e.contains("quaternion"), "{e}");
    // sizes
    let e = torque_terms_batch(&m, &q, &qd[..nv * 8], &qdd, &mut out).unwrap_err().to_string();
    assert!(e.contains("qd"), "{e}");
}
