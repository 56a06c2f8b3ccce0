//! The arm: an immutable [`Model`], built once from links, joints and frames.
//!
//! The model is a kinematic tree (Featherstone's `model.parent`): bodies are numbered `0..n`
//! in code, body `i` is moved by joint `i`, and its parent `parents[i]` is an earlier body
//! (`parents[i] < i`) or the base (`None`); a body may have several children. The docs and
//! the model file count links from 1, as robotics texts do.
//!
//! A [fixed](JointKind::Fixed) joint is merged when the model is built ([`Model::tree`]):
//! the welded link's mass, inertia, volume and cylinders are carried into its parent with
//! their placement, its frame stays available by name ([`Model::frame`]), and links and
//! frames that hang from it hang from its parent with the placement composed. No algorithm
//! sees a fixed joint.
//!
//! The model knows no algorithm: the per-state workspace is [`crate::algo::Data`].

use crate::algo::aba::LeafInertia;
use crate::error::{Error, Result};
use crate::hydro::{cylinder_added_mass, Cylinder, DragPack, Fluid, Lumped, LumpedDamping};
use crate::joint::{Joint, JointKind};
use crate::spatial::{rigid_inertia, skew, Mat3, Mat6, Pose, RigidInertia, Sym6, Vec3};

/// A link's mass properties and wet geometry, in its own body frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Link {
    /// Link name.
    pub name: String,
    /// Mass, kg.
    pub mass: f64,
    /// Centre of mass, m, body frame.
    pub com: Vec3,
    /// Inertia tensor about the centre of mass, kg m², body axes.
    pub inertia: Mat3,
    /// Wet geometry for strip theory (may be empty: a dry link).
    pub cylinders: Vec<Cylinder>,
    /// Lumped wet bodies: Fossen's added mass and damping about points of the link.
    pub lumped: Vec<Lumped>,
    /// Displaced volume, m³ (the cylinders' unless the model file overrides it).
    pub volume: f64,
    /// Centre of buoyancy, m, body frame.
    pub cob: Vec3,
}

impl Link {
    /// A dry link with no wet geometry.
    pub fn dry(name: &str, mass: f64, com: Vec3, inertia: Mat3) -> Self {
        Link { name: name.into(), mass, com, inertia, cylinders: vec![], lumped: vec![], volume: 0.0, cob: com }
    }

    /// A massless, dry link: a frame only.
    pub fn massless(name: &str) -> Self {
        Link::dry(name, 0.0, Vec3::zeros(), Mat3::zeros())
    }

    /// Set the wet geometry; volume and centre of buoyancy become the cylinders'.
    pub fn with_cylinders(mut self, cylinders: Vec<Cylinder>) -> Self {
        let (v, cob) = cylinders_volume(&cylinders);
        self.volume = v;
        self.cob = if v > 0.0 { cob } else { self.com };
        self.cylinders = cylinders;
        self
    }

    /// The same link described in its parent's frame, where it sits at `x`.
    pub fn placed(&self, x: &Pose) -> Link {
        let r = x.rotation();
        Link {
            name: self.name.clone(),
            mass: self.mass,
            com: x.point(&self.com),
            inertia: r * self.inertia * r.transpose(),
            cylinders: self
                .cylinders
                .iter()
                .map(|c| Cylinder::new(x.point(&c.from), x.point(&c.to), c.diameter, c.cd, c.ca, c.cf))
                .collect(),
            lumped: self.lumped.iter().map(|l| l.placed(x)).collect(),
            volume: self.volume,
            cob: x.point(&self.cob),
        }
    }

    /// Weld `other` (given in this link's frame) to this link: masses and volumes add, the
    /// centres of mass and buoyancy are the weighted means, the inertia about the new centre
    /// of mass follows the parallel-axis theorem, the cylinders and lumped bodies are kept
    /// side by side.
    pub fn merge(&mut self, other: &Link) {
        let m = self.mass + other.mass;
        let com = if m > 0.0 { (self.mass * self.com + other.mass * other.com) / m } else { self.com };
        // I_c = Σ I_k + m_k [c_k - c]×[c_k - c]×ᵀ
        let shift = |mk: f64, ck: &Vec3| {
            let d = skew(&(ck - com));
            mk * d * d.transpose()
        };
        self.inertia = self.inertia + shift(self.mass, &self.com) + other.inertia + shift(other.mass, &other.com);
        let v = self.volume + other.volume;
        self.cob = if v > 0.0 { (self.volume * self.cob + other.volume * other.cob) / v } else { com };
        self.volume = v;
        self.mass = m;
        self.com = com;
        self.cylinders.extend(other.cylinders.iter().copied());
        self.lumped.extend(other.lumped.iter().cloned());
    }
}

/// Total volume and centroid of a set of cylinders.
pub fn cylinders_volume(cylinders: &[Cylinder]) -> (f64, Vec3) {
    let v: f64 = cylinders.iter().map(Cylinder::volume).sum();
    let moment: Vec3 = cylinders.iter().map(|c| c.volume() * c.centre()).sum();
    (v, if v > 0.0 { moment / v } else { Vec3::zeros() })
}

/// A payload held at a named frame (the tool's by default): its weight follows world gravity.
#[derive(Clone, Debug, PartialEq)]
pub struct Payload {
    /// Mass, kg.
    pub mass: f64,
    /// Centre of mass, m, in its frame.
    pub com: Vec3,
    /// Inertia about its centre of mass, kg m², in its frame's axes.
    pub inertia: Mat3,
    /// Displaced volume, m³ (0: no buoyancy).
    pub volume: f64,
    /// Centre of buoyancy, m, in its frame.
    pub cob: Vec3,
}

/// A named frame fixed on a body (or on the base): a body's own frame, a merged fixed link's,
/// the tool, a sensor.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// Name, unique among the model's frames.
    pub name: String,
    /// The body it is fixed on (`None`: the base).
    pub body: Option<usize>,
    /// Its placement in that body's frame.
    pub placement: Pose,
}

/// One link as described, before fixed joints are merged: its joint (any kind, placed in
/// the parent's frame), its mass properties and wet geometry, and its parent.
#[derive(Clone, Debug, PartialEq)]
pub struct LinkSpec {
    /// The joint that places this link in its parent.
    pub joint: Joint,
    /// The link's mass properties and wet geometry, in its own frame.
    pub link: Link,
    /// The index of the parent among the specs (an earlier one), or `None` for the base.
    pub parent: Option<usize>,
}

/// A named frame as described: placed in the frame of a link spec (or the base).
#[derive(Clone, Debug, PartialEq)]
pub struct FrameSpec {
    /// Name.
    pub name: String,
    /// The index of the link spec it is fixed on, or `None` for the base.
    pub parent: Option<usize>,
    /// Its placement in that link's frame.
    pub placement: Pose,
}

/// What a body contributes, precomputed from the links, payload and fluid.
#[derive(Clone, Debug, PartialEq)]
pub struct BodyDynamics {
    /// Rigid spatial inertia of the link about the body origin.
    pub rigid: Mat6,
    /// Rigid spatial inertia of the payload (nonzero on the payload's body only).
    pub payload: Mat6,
    /// Added-mass matrix `M_A` (zero in vacuum): the cylinders' and the lumped bodies'.
    pub added: Mat6,
    /// The lumped bodies' damping (none in vacuum).
    pub damping: Vec<LumpedDamping>,
    /// The link's rigid inertia in compact form.
    pub link_rigid: RigidInertia,
    /// The payload's rigid inertia in compact form.
    pub payload_rigid: RigidInertia,
    /// `link + payload` in compact form, for the recursions' products with a dry body.
    pub rigid_body: RigidInertia,
    /// Whether the body has added mass (a wet link).
    pub wet: bool,
    /// `rigid + payload + added`: the inertia the recursions use.
    pub inertia: Mat6,
    /// The same as a symmetric block inertia.
    pub inertia_sym: Sym6<f64>,
    /// Link weight as mass and first moment `(m, m c)`.
    pub weight: (f64, Vec3),
    /// Payload weight `(m, m c)` in body coordinates.
    pub payload_weight: (f64, Vec3),
    /// Displaced fluid of the link `(ρ V, ρ V b)` (zero in vacuum).
    pub buoyancy: (f64, Vec3),
    /// Displaced fluid of the payload.
    pub payload_buoyancy: (f64, Vec3),
    /// Net `(m - ρV, m c - ρ V b)` of link and payload: the static load, gravity minus buoyancy.
    pub net: (f64, Vec3),
}

/// The arm, read-only once built.
#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    /// Model name.
    pub name: String,
    /// Joints, one per body (moving joints only: fixed ones are merged).
    pub joints: Vec<Joint>,
    /// Links, one per body, with the links welded to them merged in.
    pub links: Vec<Link>,
    /// `parents[i]`: body `i`'s parent, an earlier body, or `None` for the base.
    pub parents: Vec<Option<usize>>,
    /// Named frames: each body's own (its link's name), the merged fixed links', the tool
    /// and the others the description gives.
    pub frames: Vec<Frame>,
    /// The tool frame: an index into `frames`.
    pub tool: usize,
    /// Payload, held at `frames[payload_frame]`.
    pub payload: Option<Payload>,
    /// The payload's frame: an index into `frames` (the tool's unless the description says).
    pub payload_frame: usize,
    /// The links welded to the base, merged (massless if there are none): they do not move,
    /// so they load only the base (`base_wrench`).
    pub base: Link,
    /// Gravitational acceleration, m/s², base frame (e.g. `[0, 0, -9.81]`).
    pub gravity: Vec3,
    /// The surrounding fluid; `None` for vacuum (or air, whose effects are neglected).
    pub fluid: Option<Fluid>,
    /// Per-body dynamics derived from the above.
    pub bodies: Vec<BodyDynamics>,
    /// Net weight minus buoyancy `(m, h)` of the base's welded links and of a payload held
    /// there, base frame (derived).
    pub base_net: (f64, Vec3),
    /// The cylinders packed for one state's drag in SIMD lanes (derived).
    pub(crate) drag_pack: DragPack,
    /// Whether every body's parent is the one before it (a serial chain).
    pub(crate) chain: bool,
    /// Each body's [`LeafInertia`] where it has no children and its joint turns (derived).
    pub(crate) leaves: Vec<Option<LeafInertia>>,
    /// Where the base frame is in the world (the model file's `[base]`; identity by default).
    /// Everything else is in the base frame: the gravity and the current given in the world
    /// were turned into it when the file was read.
    pub mount: Pose,
    /// The vehicle, when the base floats (`None`: the base is held still).
    pub vehicle: Option<Vehicle>,
    /// Warnings found while building (suspicious but usable values).
    pub warnings: Vec<String>,
}

/// A thruster fixed on the vehicle: it pushes along `direction` at `position` (base frame)
/// with a thrust between `min` and `max`.
#[derive(Clone, Debug, PartialEq)]
pub struct Thruster {
    /// Name.
    pub name: String,
    /// Where it pushes, base frame, m.
    pub position: Vec3,
    /// Unit direction of positive thrust, base frame.
    pub direction: Vec3,
    /// Least thrust, N (negative: it reverses).
    pub min: f64,
    /// Greatest thrust, N.
    pub max: f64,
    /// Time constant of the first-order lag from the commanded to the delivered thrust, s
    /// (0: instantaneous).
    pub time_constant: f64,
}

impl Thruster {
    /// The wrench `[moment; force]` about the base origin of a unit thrust.
    pub fn unit_wrench(&self) -> crate::spatial::Vec6 {
        let m = self.position.cross(&self.direction);
        crate::spatial::Vec6::new(m[0], m[1], m[2], self.direction[0], self.direction[1], self.direction[2])
    }

    /// Check the values: `(field, fault)`.
    fn check(&self) -> std::result::Result<(), (&'static str, String)> {
        if !self.position.iter().all(|x| x.is_finite()) {
            return Err(("at", "must be finite".into()));
        }
        let n = self.direction.norm();
        if !(n.is_finite() && (n - 1.0).abs() < 1e-9) {
            return Err(("direction", format!("must be a unit vector, got norm {n}")));
        }
        if !(self.max.is_finite() && self.max > 0.0) {
            return Err(("max", format!("must be positive and finite, got {}", self.max)));
        }
        if !(self.min.is_finite() && self.min <= 0.0) {
            return Err(("min", format!("must be finite and not positive (a thruster that cannot stop), got {}", self.min)));
        }
        if !(self.time_constant.is_finite() && self.time_constant >= 0.0) {
            return Err(("time_constant", format!("must be finite and non-negative, got {}", self.time_constant)));
        }
        Ok(())
    }
}

/// The vehicle a floating base is: its body and its thrusters.
#[derive(Clone, Debug, PartialEq)]
pub struct Vehicle {
    /// Name (the base link's).
    pub name: String,
    /// Its dynamics (rigid inertia, added mass, damping, weight and buoyancy), derived from
    /// [`Model::base`] and the fluid.
    pub body: BodyDynamics,
    /// Its thrusters (may be empty).
    pub thrusters: Vec<Thruster>,
}

impl Model {
    /// A serial arm: body `i` hangs from body `i - 1`, the tool frame is placed in the last
    /// body at `tool`, the payload (if any) is held there. The model-file loader checks more
    /// and says where.
    pub fn new(
        name: &str,
        joints: Vec<Joint>,
        links: Vec<Link>,
        tool: Pose,
        payload: Option<Payload>,
        gravity: Vec3,
        fluid: Option<Fluid>,
    ) -> Result<Model> {
        if joints.len() != links.len() {
            return Err(Error::model("link", format!("{} joints but {} links", joints.len(), links.len())));
        }
        let n = joints.len();
        let specs = joints
            .into_iter()
            .zip(links)
            .enumerate()
            .map(|(i, (joint, link))| LinkSpec { joint, link, parent: i.checked_sub(1) })
            .collect();
        let tool = FrameSpec { name: "tool".into(), parent: n.checked_sub(1), placement: tool };
        Model::tree(name, specs, vec![tool], payload.map(|p| (p, "tool".to_string())), gravity, fluid)
    }

    /// A kinematic tree from its links as described (fixed joints among them, merged here)
    /// and named frames (one of which must be, or is made, `"tool"`: on the last link, at
    /// its origin, when none is given). The payload is held at the frame it names. Checks
    /// what the algorithms rely on: parents before children, unique frame names (links may
    /// share a name here; the model file refuses it), positive masses on moving links, a known payload frame. (Every link
    /// may be fixed: a vehicle alone, once [`on_vehicle`](Self::on_vehicle) makes the base float;
    /// the model file refuses it on a fixed base.)
    pub fn tree(
        name: &str,
        specs: Vec<LinkSpec>,
        mut frame_specs: Vec<FrameSpec>,
        payload: Option<(Payload, String)>,
        gravity: Vec3,
        fluid: Option<Fluid>,
    ) -> Result<Model> {
        // where each spec ended up: (body or base, its frame's placement there)
        let mut at: Vec<(Option<usize>, Pose)> = Vec::with_capacity(specs.len());
        let (mut joints, mut links, mut parents): (Vec<Joint>, Vec<Link>, Vec<Option<usize>>) = (vec![], vec![], vec![]);
        let mut base = Link::massless("base");
        let mut welded = vec![];
        for (k, spec) in specs.iter().enumerate() {
            let field = |f: &str| format!("link[{}].{f}", k + 1);
            let (pb, pt) = match spec.parent {
                None => (None, Pose::identity()),
                Some(p) if p < k => at[p],
                Some(_) => return Err(Error::model(field("parent"), "must name a link that comes before this one")),
            };
            if spec.joint.kind == JointKind::Fixed {
                // welded: its frame is its parent's at pt · X_J, its mass goes there too
                let x = pt.then(&spec.joint.pre.then(&spec.joint.post));
                let placed = spec.link.placed(&x);
                match pb {
                    Some(b) => links[b].merge(&placed),
                    None => base.merge(&placed),
                }
                welded.push(Frame { name: spec.link.name.clone(), body: pb, placement: x });
                at.push((pb, x));
            } else {
                if !(spec.link.mass > 0.0 && spec.link.mass.is_finite()) {
                    return Err(Error::model(field("mass"), format!("must be positive, got {}", spec.link.mass)));
                }
                at.push((Some(joints.len()), Pose::identity()));
                joints.push(spec.joint.placed_after(&pt));
                links.push(spec.link.clone());
                parents.push(pb);
            }
        }
        let mut frames: Vec<Frame> = links
            .iter()
            .enumerate()
            .map(|(i, l)| Frame { name: l.name.clone(), body: Some(i), placement: Pose::identity() })
            .collect();
        frames.extend(welded);
        if !frame_specs.iter().any(|f| f.name == "tool") {
            frame_specs.insert(0, FrameSpec { name: "tool".into(), parent: specs.len().checked_sub(1), placement: Pose::identity() });
        }
        for (k, f) in frame_specs.iter().enumerate() {
            let field = if f.name == "tool" { "tool".to_string() } else { format!("frame[{}]", k + 1) };
            if frames.iter().any(|o| o.name == f.name) {
                return Err(Error::model(format!("{field}.name"), format!("{:?} is already the name of a link or frame", f.name)));
            }
            let (body, t) = match f.parent {
                None => (None, Pose::identity()),
                Some(p) if p < specs.len() => at[p],
                Some(_) => return Err(Error::model(format!("{field}.parent"), "no such link")),
            };
            frames.push(Frame { name: f.name.clone(), body, placement: t.then(&f.placement) });
        }
        let tool = frames.iter().position(|f| f.name == "tool").expect("a tool frame was added");
        let (payload, payload_frame) = match payload {
            None => (None, tool),
            Some((p, frame)) => match frames.iter().position(|f| f.name == frame) {
                Some(k) => (Some(p), k),
                None => return Err(Error::model("payload.frame", format!("no frame is called {frame:?}"))),
            },
        };
        let chain = parents.iter().enumerate().all(|(i, p)| *p == i.checked_sub(1));
        let mut m = Model {
            name: name.into(),
            joints,
            links,
            parents,
            frames,
            tool,
            payload,
            payload_frame,
            base,
            gravity,
            fluid,
            bodies: vec![],
            base_net: (0.0, Vec3::zeros()),
            drag_pack: DragPack::default(),
            chain,
            leaves: vec![],
            mount: Pose::identity(),
            vehicle: None,
            warnings: vec![],
        };
        m.derive();
        Ok(m)
    }

    /// Number of joints (the arm's degrees of freedom; a floating base's six are not counted).
    #[inline]
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// Number of velocity coordinates: the joints', and on a floating base six more before
    /// them (the vehicle's body-frame linear and angular velocity, Pinocchio's free-flyer
    /// order).
    #[inline]
    pub fn nv(&self) -> usize {
        self.dof() + if self.vehicle.is_some() { 6 } else { 0 }
    }

    /// Number of position coordinates: the joints', and on a floating base seven more before
    /// them (the vehicle's position in the world and its unit quaternion `x y z w`).
    #[inline]
    pub fn nq(&self) -> usize {
        self.joints.iter().map(|j| j.kind.nq()).sum::<usize>() + if self.vehicle.is_some() { 7 } else { 0 }
    }

    /// Whether the base floats (a vehicle): `nq = 7 + dof`, `nv = 6 + dof`.
    #[inline]
    pub fn floating(&self) -> bool {
        self.vehicle.is_some()
    }

    /// The same arm on a floating base: the base's welded links (and `extra`, in the base
    /// frame) become the vehicle's rigid body, its lumped bodies and cylinders its
    /// hydrodynamics, and `thrusters` act on it. Gravity and the current are then in the world
    /// frame, the base's pose being part of the state; a model mounted by `[base]` is refused.
    pub fn on_vehicle(mut self, name: &str, extra: Option<Link>, thrusters: Vec<Thruster>) -> Result<Model> {
        if self.mount != Pose::identity() {
            return Err(Error::model(
                "vehicle",
                "a floating base has no fixed mounting: leave out [base] (the vehicle's pose in the world is its state q[0:7])",
            ));
        }
        if let Some(l) = extra {
            self.base.merge(&l);
        }
        self.base.name = name.to_string();
        if !(self.base.mass > 0.0 && self.base.mass.is_finite()) {
            return Err(Error::model("vehicle.mass", format!("a vehicle needs a positive mass, got {}", self.base.mass)));
        }
        for (k, t) in thrusters.iter().enumerate() {
            t.check().map_err(|e| Error::model(format!("vehicle.thruster[{}].{}", k + 1, e.0), e.1))?;
        }
        self.vehicle = Some(Vehicle { name: name.to_string(), body: body_dynamics(&self.base, None, 0.0), thrusters });
        self.derive();
        Ok(self)
    }

    /// The same arm with its vehicle held still at the world's origin (a fixed base): the
    /// vehicle's mass and buoyancy become the static load of the base (`base_net`), gravity
    /// and the current stay the world's. A fixed-base model comes back as it is.
    pub fn held_still(&self) -> Model {
        let mut m = self.clone();
        m.vehicle = None;
        m.derive();
        m
    }

    /// The index of the frame called `name`, or an error that names the nearest ones.
    pub fn frame(&self, name: &str) -> Result<usize> {
        self.frames.iter().position(|f| f.name == name).ok_or_else(|| {
            let names: Vec<&str> = self.frames.iter().map(|f| f.name.as_str()).collect();
            Error::value("frame", format!("no frame is called {name:?} (frames: {})", names.join(", ")))
        })
    }

    /// A copy of this arm in another fluid (`None`: vacuum/air).
    pub fn with_fluid(&self, fluid: Option<Fluid>) -> Model {
        let mut m = self.clone();
        m.fluid = fluid;
        m.derive();
        m
    }

    /// A copy with a different payload, held at the same frame.
    pub fn with_payload(&self, payload: Option<Payload>) -> Model {
        let mut m = self.clone();
        m.payload = payload;
        m.derive();
        m
    }

    /// Recompute what is derived from the links, payload and fluid.
    fn derive(&mut self) {
        let rho = self.fluid.map_or(0.0, |f| f.density);
        let frame = &self.frames[self.payload_frame];
        // the payload in its body's frame: (mass, com, inertia about com, ρV, cob)
        let held = self.payload.as_ref().map(|p| {
            let x = &frame.placement;
            let r = x.rotation();
            (p.mass, x.point(&p.com), r * p.inertia * r.transpose(), rho * p.volume, x.point(&p.cob))
        });
        let on = |b: Option<usize>| if frame.body == b { held } else { None };
        self.bodies = (0..self.joints.len()).map(|i| body_dynamics(&self.links[i], on(Some(i)), rho)).collect();
        // the base's welded links and a payload held there: a static load
        let mut net = (self.base.mass - rho * self.base.volume, self.base.mass * self.base.com - rho * self.base.volume * self.base.cob);
        if let Some((m, c, _, rv, b)) = on(None) {
            net = (net.0 + m - rv, net.1 + m * c - rv * b);
        }
        self.base_net = net;
        if let Some(v) = self.vehicle.as_mut() {
            // a payload held at a frame of the base rides on the vehicle
            v.body = body_dynamics(&self.base, on(None), rho);
        }
        let has_children: Vec<bool> = (0..self.joints.len()).map(|i| self.parents.contains(&Some(i))).collect();
        self.leaves = (0..self.joints.len())
            .map(|i| if has_children[i] { None } else { LeafInertia::new(&self.joints[i], &self.bodies[i].inertia_sym) })
            .collect();
        let cylinders: Vec<(usize, Cylinder)> =
            self.links.iter().enumerate().flat_map(|(i, l)| l.cylinders.iter().map(move |c| (i, *c))).collect();
        self.drag_pack = DragPack::new(&cylinders, self.fluid.as_ref());
    }
}

/// What body `i` contributes: its link, the payload if it holds it (`(m, c, I_c, ρV, b)` in
/// body coordinates), and the fluid of density `rho` it displaces and entrains.
fn body_dynamics(link: &Link, payload: Option<(f64, Vec3, Mat3, f64, Vec3)>, rho: f64) -> BodyDynamics {
    let rigid = rigid_inertia(link.mass, &link.com, &link.inertia);
    let link_rigid = RigidInertia::new(link.mass, &link.com, &link.inertia);
    let mut added = Mat6::zeros();
    let mut damping = vec![];
    if rho > 0.0 {
        for c in &link.cylinders {
            added += cylinder_added_mass(c, rho);
        }
        for l in &link.lumped {
            added += l.added_mass_body();
            damping.push(l.damping());
        }
    }
    let (mut payload_m, mut payload_rigid, mut payload_weight, mut payload_buoyancy) =
        (Mat6::zeros(), RigidInertia::default(), (0.0, Vec3::zeros()), (0.0, Vec3::zeros()));
    if let Some((m, c, i, rv, b)) = payload {
        payload_m = rigid_inertia(m, &c, &i);
        payload_rigid = RigidInertia::new(m, &c, &i);
        payload_weight = (m, m * c);
        payload_buoyancy = (rv, rv * b);
    }
    let weight = (link.mass, link.mass * link.com);
    let buoyancy = (rho * link.volume, rho * link.volume * link.cob);
    let net = (
        weight.0 + payload_weight.0 - buoyancy.0 - payload_buoyancy.0,
        weight.1 + payload_weight.1 - buoyancy.1 - payload_buoyancy.1,
    );
    let inertia = rigid + payload_m + added;
    BodyDynamics {
        rigid,
        payload: payload_m,
        added,
        damping,
        link_rigid,
        payload_rigid,
        rigid_body: if payload.is_some() { link_rigid + payload_rigid } else { link_rigid },
        wet: added != Mat6::zeros(),
        inertia,
        inertia_sym: Sym6::from_mat6(&inertia),
        weight,
        payload_weight,
        buoyancy,
        payload_buoyancy,
        net,
    }
}
