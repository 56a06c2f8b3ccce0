"""Random serial arms for tests and benchmarks, as model files (TOML text), plus the same arm
built independently of hydroarm for the peers (Pinocchio, MuJoCo).

An :class:`ArmSpec` holds what a v1 model file says: the D-H row of each joint, each link's
mass, centre of mass and inertia (link frame, SI), optional cylinders, the tool row, an
optional payload, gravity and an optional fluid. ``spec.to_toml()`` writes it as a model file
for ``ha.loads``; ``ArmSpec.from_toml`` reads one back (so ``arm.source`` of a built-in model
can be rebuilt for a peer). :func:`random_arm` draws one.

The D-H rows are turned into homogeneous transforms here, from the formulas themselves, not
from hydroarm (so a peer built from them checks the convention too):

- ``"mdh"`` (Craig, modified): ``T(i-1,i) = Rx(alpha) Tx(a) Rz(theta + q) Tz(d)``;
- ``"dh"`` (standard): ``T(i-1,i) = Rz(theta + q) Tz(d) Tx(a) Rx(alpha)``;
- a prismatic joint moves ``d + q`` instead of ``theta + q``;
- ``"general"``: ``T(i-1,i) = Trans(origin) Rz(yaw) Ry(pitch) Rx(roll) J(q)``, with ``J`` a
  rotation by ``q`` about the unit ``axis`` or a translation by ``q`` along it.

Each row is split as ``T(q) = pre @ J(q) @ post`` with ``J`` the joint's own motion
(``Rz(q)``/``Tz(q)`` for a D-H row), the form a peer's joint (a fixed placement, then motion
about or along an axis of its frame) needs.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field

import numpy as np

CONVENTIONS = ("mdh", "dh", "general")
Z = np.array([0.0, 0.0, 1.0])


def rot_x(a: float) -> np.ndarray:
    """Homogeneous rotation about x by ``a`` rad."""
    c, s = np.cos(a), np.sin(a)
    t = np.eye(4)
    t[1:3, 1:3] = [[c, -s], [s, c]]
    return t


def rot_z(a: float) -> np.ndarray:
    """Homogeneous rotation about z by ``a`` rad."""
    c, s = np.cos(a), np.sin(a)
    t = np.eye(4)
    t[0:2, 0:2] = [[c, -s], [s, c]]
    return t


def trans_x(a: float) -> np.ndarray:
    """Homogeneous translation along x by ``a`` m."""
    t = np.eye(4)
    t[0, 3] = a
    return t


def trans_z(d: float) -> np.ndarray:
    """Homogeneous translation along z by ``d`` m."""
    t = np.eye(4)
    t[2, 3] = d
    return t


def rot_y(a: float) -> np.ndarray:
    """Homogeneous rotation about y by ``a`` rad."""
    c, s = np.cos(a), np.sin(a)
    t = np.eye(4)
    t[0, 0], t[0, 2], t[2, 0], t[2, 2] = c, s, -s, c
    return t


def joint_motion(kind: str, q: float, axis: np.ndarray = Z) -> np.ndarray:
    """The joint's own motion: a rotation by ``q`` rad about the unit ``axis`` (revolute,
    Rodrigues: ``1 + sin q K + (1 - cos q) K²``) or a translation by ``q`` m along it."""
    t = np.eye(4)
    if kind == "revolute":
        k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
        t[:3, :3] += np.sin(q) * k + (1.0 - np.cos(q)) * k @ k
    else:
        t[:3, 3] = q * axis
    return t


@dataclass
class Row:
    """One D-H row: ``a`` (m), ``alpha`` (rad), ``d`` (m), ``theta`` (rad)."""

    a: float = 0.0
    alpha: float = 0.0
    d: float = 0.0
    theta: float = 0.0

    def split(self, convention: str, kind: str) -> tuple[np.ndarray, np.ndarray]:
        """``(pre, post)`` with ``T(q) = pre @ joint_motion(kind, q) @ post``."""
        if convention == "mdh":
            # Rx(alpha) Tx(a) Rz(theta) [Rz(q)] Tz(d)  or  Rx(alpha) Tx(a) Rz(theta) Tz(d) [Tz(q)]
            pre = rot_x(self.alpha) @ trans_x(self.a) @ rot_z(self.theta)
            if kind == "revolute":
                return pre, trans_z(self.d)
            return pre @ trans_z(self.d), np.eye(4)
        if convention == "dh":
            # Rz(theta) [Rz(q)] Tz(d) Tx(a) Rx(alpha)  or  Rz(theta) Tz(d) [Tz(q)] Tx(a) Rx(alpha)
            tail = trans_x(self.a) @ rot_x(self.alpha)
            if kind == "revolute":
                return rot_z(self.theta), trans_z(self.d) @ tail
            return rot_z(self.theta) @ trans_z(self.d), tail
        raise ValueError(f"unknown convention {convention!r}")

    def transform(self, convention: str, kind: str, q: float) -> np.ndarray:
        """The row's homogeneous transform at joint position ``q``."""
        pre, post = self.split(convention, kind)
        return pre @ joint_motion(kind, q) @ post

    @property
    def axis(self) -> np.ndarray:
        """The joint axis in the frame after ``pre``: z."""
        return Z


@dataclass
class Placement:
    """A general placement (convention ``"general"``): ``origin`` (m), ``rpy`` (roll, pitch,
    yaw, rad; ``Rz(yaw) Ry(pitch) Rx(roll)``) and the unit joint ``axis`` after them."""

    origin: np.ndarray
    rpy: np.ndarray
    axis: np.ndarray = field(default_factory=lambda: Z.copy())

    def split(self, convention: str, kind: str) -> tuple[np.ndarray, np.ndarray]:
        """``(pre, post)``: the fixed placement, then nothing after the motion."""
        pre = np.eye(4)
        pre[:3, 3] = self.origin
        return pre @ rot_z(self.rpy[2]) @ rot_y(self.rpy[1]) @ rot_x(self.rpy[0]), np.eye(4)

    def transform(self, convention: str, kind: str, q: float) -> np.ndarray:
        """The placement then the joint's motion at ``q``."""
        pre, post = self.split(convention, kind)
        return pre @ joint_motion(kind, q, self.axis) @ post


@dataclass
class Cylinder:
    """A wet cylinder of a link: ends in the link frame (m), diameter (m), the transverse drag
    coefficient (a number or ``"dnv"``), added-mass coefficient and axial skin friction."""

    start: np.ndarray
    end: np.ndarray
    diameter: float
    cd: float | str = 1.2
    ca: float = 1.0
    cf: float = 0.0


@dataclass
class LinkSpec:
    """A joint's row and the link it moves: mass (kg), com (m) and inertia about the com
    (kg m²), both in the link frame; cylinders; displaced volume (m³) and centre of buoyancy
    (m, link frame) where the file overrides the cylinders'."""

    name: str
    joint: str
    row: Row | Placement
    mass: float
    com: np.ndarray
    inertia: np.ndarray
    cylinders: list[Cylinder] = field(default_factory=list)
    volume: float | None = None
    cob: np.ndarray | None = None


@dataclass
class PayloadSpec:
    """A mass (kg) held at the tool frame: com (m) and inertia about it (kg m²), tool frame;
    displaced volume (m³) and centre of buoyancy (m, tool frame; default the com)."""

    mass: float
    com: np.ndarray = field(default_factory=lambda: np.zeros(3))
    inertia: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))
    volume: float = 0.0
    cob: np.ndarray | None = None


@dataclass
class ArmSpec:
    """Everything a v1 model file says about a serial arm."""

    name: str
    convention: str
    links: list[LinkSpec]
    tool: Row | Placement = field(default_factory=Row)
    payload: PayloadSpec | None = None
    gravity: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, -9.81]))
    fluid: dict | None = None

    @property
    def dof(self) -> int:
        return len(self.links)

    def kinds(self) -> list[str]:
        return [link.joint for link in self.links]

    def splits(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """``(pre_i, post_i)`` of every joint, base to tip."""
        return [link.row.split(self.convention, link.joint) for link in self.links]

    def axes(self) -> list[np.ndarray]:
        """Each joint's unit axis in the frame after its ``pre`` placement."""
        return [link.row.axis for link in self.links]

    def tool_transform(self) -> np.ndarray:
        """The tool frame in the last link frame (the tool row at ``q = 0``)."""
        return self.tool.transform(self.convention, "revolute", 0.0)

    def frames(self, q: np.ndarray) -> np.ndarray:
        """Poses ``(n + 1, 4, 4)`` in the base frame of every link frame, then the tool."""
        out, t = [], np.eye(4)
        for link, qi in zip(self.links, q):
            t = t @ link.row.transform(self.convention, link.joint, qi)
            out.append(t)
        out.append(t @ self.tool_transform())
        return np.array(out)

    def to_toml(self) -> str:
        """The arm as a v1 model file. Floats are written with ``repr`` (exact round trip)."""
        f = _toml_float
        lines = [
            "[model]",
            f'name = "{self.name}"',
            f'convention = "{self.convention}"',
            f"gravity = {_toml_vec(self.gravity)}",
            "",
        ]
        if self.fluid is not None:
            lines += ["[fluid]"] + [f"{k} = {_toml_value(v)}" for k, v in self.fluid.items()] + [""]
        for link in self.links:
            lines += ["[[link]]", f'name = "{link.name}"', f'joint = "{link.joint}"']
            lines += _toml_placement(link.row, joint=True)
            lines += [
                f"mass = {f(link.mass)}",
                f"com = {_toml_vec(link.com)}",
                f"inertia = {_toml_mat(link.inertia)}",
            ]
            if link.cylinders:
                cyls = ", ".join(
                    f"{{ from = {_toml_vec(c.start)}, to = {_toml_vec(c.end)}, diameter = {f(c.diameter)}, "
                    f"cd = {_toml_value(c.cd)}, ca = {f(c.ca)}" + (f", cf = {f(c.cf)}" if c.cf else "") + " }"
                    for c in link.cylinders
                )
                lines += [f"cylinders = [{cyls}]"]
            if link.volume is not None:
                lines += [f"volume = {f(link.volume)}"]
            if link.cob is not None:
                lines += [f"cob = {_toml_vec(link.cob)}"]
            lines += [""]
        lines += ["[tool]"] + _toml_placement(self.tool, joint=False) + [""]
        if self.payload is not None:
            p = self.payload
            lines += ["[payload]", f"mass = {f(p.mass)}", f"com = {_toml_vec(p.com)}"]
            if np.any(p.inertia):
                lines += [f"inertia = {_toml_mat(p.inertia)}"]
            if p.volume:
                lines += [f"volume = {f(p.volume)}"]
            if p.cob is not None:
                lines += [f"cob = {_toml_vec(p.cob)}"]
            lines += [""]
        return "\n".join(lines)

    @classmethod
    def from_toml(cls, text: str) -> "ArmSpec":
        """Read a v1 model file: everything but the ``[simulation]`` table; the ``[fluid]``
        table is kept as given."""
        doc = tomllib.loads(text)
        model = doc["model"]
        convention = model.get("convention", "mdh")
        g = model.get("gravity", 9.81)
        gravity = np.array([0.0, 0.0, -g]) if np.ndim(g) == 0 else np.array(g, dtype=float)
        place = _placement if convention == "general" else _row
        links = []
        for k, entry in enumerate(doc["link"]):
            cylinders = [
                Cylinder(
                    np.array(c["from"], float),
                    np.array(c["to"], float),
                    c["diameter"],
                    c.get("cd", 1.2),
                    c.get("ca", 1.0),
                    c.get("cf", 0.0),
                )
                for c in entry.get("cylinders", [])
            ]
            links.append(
                LinkSpec(
                    name=entry.get("name", f"link{k + 1}"),
                    joint=entry.get("joint", "revolute"),
                    row=place(entry),
                    mass=entry["mass"],
                    com=np.array(entry.get("com", [0.0, 0.0, 0.0]), float),
                    inertia=np.array(entry["inertia"], float),
                    cylinders=cylinders,
                    volume=entry.get("volume"),
                    cob=np.array(entry["cob"], float) if "cob" in entry else None,
                )
            )
        payload = None
        if "payload" in doc:
            p = doc["payload"]
            payload = PayloadSpec(
                mass=p["mass"],
                com=np.array(p.get("com", [0.0, 0.0, 0.0]), float),
                inertia=np.array(p.get("inertia", np.zeros((3, 3))), float),
                volume=p.get("volume", 0.0),
                cob=np.array(p["cob"], float) if "cob" in p else None,
            )
        return cls(
            name=model["name"],
            convention=convention,
            links=links,
            tool=place(doc.get("tool", {})),
            payload=payload,
            gravity=gravity,
            fluid=doc.get("fluid"),
        )


def _row(entry: dict) -> Row:
    def ang(key: str) -> float:
        return entry[key] if key in entry else np.radians(entry.get(f"{key}_deg", 0.0))

    return Row(a=entry.get("a", 0.0), alpha=ang("alpha"), d=entry.get("d", 0.0), theta=ang("theta"))


def _placement(entry: dict) -> Placement:
    rpy = entry["rpy"] if "rpy" in entry else np.radians(entry.get("rpy_deg", [0.0, 0.0, 0.0]))
    axis = np.array(entry.get("axis", Z), float)
    return Placement(np.array(entry.get("origin", [0.0, 0.0, 0.0]), float), np.array(rpy, float), axis / np.linalg.norm(axis))


def _toml_placement(row: Row | Placement, joint: bool) -> list[str]:
    """The keys of a D-H row or a general placement (with its axis, for a joint)."""
    if isinstance(row, Placement):
        keys = [f"origin = {_toml_vec(row.origin)}", f"rpy = {_toml_vec(row.rpy)}"]
        return keys + ([f"axis = {_toml_vec(row.axis)}"] if joint else [])
    return [f"a = {_toml_float(row.a)}", f"alpha = {_toml_float(row.alpha)}", f"d = {_toml_float(row.d)}", f"theta = {_toml_float(row.theta)}"]


def _toml_float(x: float) -> str:
    return repr(float(x))


def _toml_vec(v) -> str:
    return "[" + ", ".join(_toml_float(x) for x in np.asarray(v, float)) + "]"


def _toml_value(v) -> str:
    """A string, a number or an array of numbers as TOML."""
    if isinstance(v, str):
        return f'"{v}"'
    return _toml_vec(v) if np.ndim(v) else _toml_float(v)


def _toml_mat(m) -> str:
    return "[" + ", ".join(_toml_vec(r) for r in np.asarray(m, float)) + "]"


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    """A uniformly random rotation matrix (QR of a Gaussian matrix, signs fixed, det +1)."""
    qm, r = np.linalg.qr(rng.standard_normal((3, 3)))
    qm = qm * np.sign(np.diag(r))
    if np.linalg.det(qm) < 0:
        qm[:, 0] = -qm[:, 0]
    return qm


def random_inertia(rng: np.random.Generator, mass: float, size: float) -> np.ndarray:
    """A valid inertia tensor about the centre of mass (kg m²) of a body of ``mass`` kg and
    about ``size`` m across: principal moments ``(Syy + Szz, Sxx + Szz, Sxx + Syy)`` from
    positive second moments ``S`` (so positive and obeying the triangle inequality), turned
    by a random rotation."""
    s = mass * size**2 * rng.uniform(0.005, 0.08, 3)
    moments = np.array([s[1] + s[2], s[0] + s[2], s[0] + s[1]])
    r = random_rotation(rng)
    i = r @ np.diag(moments) @ r.T
    return 0.5 * (i + i.T)


def random_arm(
    rng: np.random.Generator,
    n: int,
    convention: str | None = None,
    prismatic: float = 0.3,
    payload: bool | None = None,
    cylinders: bool = False,
    fluid: dict | None = None,
    gravity: np.ndarray | None = None,
) -> ArmSpec:
    """A random ``n``-joint arm.

    ``convention``: ``"mdh"``, ``"dh"``, ``"general"`` (random origins, roll-pitch-yaw and
    unit axes) or ``None`` (drawn). ``prismatic``: the chance of each
    joint being prismatic. ``payload``: add one (``True``), not (``False``), or draw. With
    ``cylinders`` each link gets a cylinder centred on its centre of mass and maybe a second
    one, sized for a link density of 1200..6000 kg/m³ (the model file's plausibility
    warnings stay silent); ``fluid`` is written as the ``[fluid]`` table (``None``: a dry
    arm). ``gravity``: base frame, m/s² (default: a
    random direction, magnitude 9.81).
    """
    convention = convention or CONVENTIONS[rng.integers(len(CONVENTIONS))]

    def placement(joint: bool) -> Row | Placement:
        if convention == "general":
            axis = rng.standard_normal(3) if joint else Z
            return Placement(rng.uniform(-0.3, 0.3, 3), rng.uniform(-np.pi, np.pi, 3), axis / np.linalg.norm(axis))
        if joint:
            return Row(rng.uniform(-0.4, 0.4), rng.uniform(-np.pi, np.pi), rng.uniform(-0.3, 0.3), rng.uniform(-np.pi, np.pi))
        return Row(rng.uniform(-0.1, 0.1), rng.uniform(-np.pi, np.pi), rng.uniform(0.0, 0.2), rng.uniform(-np.pi, np.pi))

    links = []
    for k in range(n):
        row = placement(joint=True)
        mass = rng.uniform(0.2, 3.0)
        size = rng.uniform(0.05, 0.4)
        link = LinkSpec(
            name=f"link{k + 1}",
            joint="prismatic" if rng.uniform() < prismatic else "revolute",
            row=row,
            mass=mass,
            com=rng.uniform(-0.2, 0.2, 3),
            inertia=random_inertia(rng, mass, size),
        )
        if cylinders:
            # the first cylinder runs through the centre of mass (its midpoint), as a real
            # link's housing does; a second one, if any, points anywhere from near the origin;
            # one diameter for both, from a link density of 1200..6000 kg/m³
            start = rng.uniform(-0.05, 0.05, 3)
            ends = [(start, 2.0 * link.com - start)]
            if rng.integers(2):
                second = rng.uniform(-0.05, 0.05, 3)
                ends.append((second, second + rng.uniform(-0.2, 0.2, 3)))
            length = sum(np.linalg.norm(b - a) for a, b in ends)
            volume = mass / rng.uniform(1200.0, 6000.0)
            diameter = float(np.clip(np.sqrt(4.0 * volume / (np.pi * length)), 0.01, 0.3))
            for a, b in ends:
                link.cylinders.append(Cylinder(a, b, diameter, rng.uniform(0.8, 1.5), rng.uniform(0.5, 1.0)))
        links.append(link)
    tool = placement(joint=False)
    if payload is None:
        payload = bool(rng.integers(2))
    pay = None
    if payload:
        pm = rng.uniform(0.1, 5.0)
        pay = PayloadSpec(mass=pm, com=rng.uniform(-0.05, 0.05, 3), inertia=random_inertia(rng, pm, 0.1))
    if gravity is None:
        u = rng.standard_normal(3)
        gravity = 9.81 * u / np.linalg.norm(u)
    return ArmSpec(
        name=f"random{n}",
        convention=convention,
        links=links,
        tool=tool,
        payload=pay,
        gravity=np.asarray(gravity, float),
        fluid=fluid,
    )


def random_state(rng: np.random.Generator, spec: ArmSpec) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(q, qd, qdd)``: angles in (-pi, pi) rad, slides in (-0.3, 0.3) m, rates and
    accelerations standard normal (rad/s, m/s; rad/s², m/s²)."""
    span = np.array([np.pi if k == "revolute" else 0.3 for k in spec.kinds()])
    return rng.uniform(-1, 1, spec.dof) * span, rng.standard_normal(spec.dof), rng.standard_normal(spec.dof)


def pinocchio_model(spec: ArmSpec):
    """The dry arm as a Pinocchio model, built from the D-H rows (never from hydroarm).

    Joint ``i`` is ``JointModelRZ``/``JointModelPZ`` (``...Unaligned`` for another axis) placed
    by ``post_{i-1} @ pre_i`` in the
    previous joint's frame; link ``i``'s inertia is appended at ``post_i`` (the link frame);
    an operational frame ``link{i}`` marks each link frame and ``tool`` the tool frame; the
    payload is a body appended to the last joint at the tool frame. Gravity is the arm's.
    Returns ``(model, frame_ids)`` with the ids of the ``n`` link frames and the tool.
    """
    import pinocchio as pin

    model = pin.Model()
    model.gravity = pin.Motion(np.asarray(spec.gravity, float), np.zeros(3))
    parent, post_prev, frame_ids = 0, np.eye(4), []
    for k, (link, (pre, post), axis) in enumerate(zip(spec.links, spec.splits(), spec.axes())):
        if np.array_equal(axis, Z):
            jm = pin.JointModelRZ() if link.joint == "revolute" else pin.JointModelPZ()
        elif link.joint == "revolute":
            jm = pin.JointModelRevoluteUnaligned(axis)
        else:
            jm = pin.JointModelPrismaticUnaligned(axis)
        jid = model.addJoint(parent, jm, pin.SE3(post_prev @ pre), f"joint{k + 1}")
        model.appendBodyToJoint(jid, pin.Inertia(link.mass, link.com, link.inertia), pin.SE3(post))
        frame_ids.append(model.addFrame(pin.Frame(f"link{k + 1}", jid, pin.SE3(post), pin.FrameType.OP_FRAME)))
        parent, post_prev = jid, post
    tool = post_prev @ spec.tool_transform()
    frame_ids.append(model.addFrame(pin.Frame("tool", parent, pin.SE3(tool), pin.FrameType.OP_FRAME)))
    if spec.payload is not None:
        p = spec.payload
        model.appendBodyToJoint(parent, pin.Inertia(p.mass, p.com, p.inertia), pin.SE3(tool))
    return model, frame_ids


def mujoco_xml(spec: ArmSpec) -> str:
    """The dry arm as an MJCF model for MuJoCo, built from the D-H rows (never from hydroarm).

    Body ``i`` is the frame after joint ``i``'s fixed placement, as in
    :func:`pinocchio_model`: it sits at ``post_{i-1} @ pre_i`` in its parent and turns about
    (hinge) or slides along (slide) the joint's axis. Its inertial is link ``i``'s moved through
    ``post_i``; the payload is merged into the last body's inertial (parallel axes), since a
    point payload has no inertia of its own for a body of its own. A site ``tool`` marks the
    tool frame. No geoms, damping, armature or limits: only the rigid-body dynamics.
    """
    import mujoco

    def pose_attrs(t: np.ndarray) -> str:
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, np.ascontiguousarray(t[:3, :3]).ravel())
        return f'pos="{_xml_vec(t[:3, 3])}" quat="{_xml_vec(quat)}"'

    def inertial(t: np.ndarray, parts: list[tuple[float, np.ndarray, np.ndarray]]) -> str:
        # parts (m, c, Ic) in a frame placed by t: total mass, centre and inertia about it
        # (Ic_total = sum R Ic Rᵀ + m (|d|² 1 - d dᵀ), d = c - c_total), in the body frame
        r, p = t[:3, :3], t[:3, 3]
        mass = sum(m for m, _, _ in parts)
        centres = [r @ c + p for _, c, _ in parts]
        com = sum(m * c for (m, _, _), c in zip(parts, centres)) / mass
        total = np.zeros((3, 3))
        for (m, _, ic), c in zip(parts, centres):
            d = c - com
            total += r @ ic @ r.T + m * (d @ d * np.eye(3) - np.outer(d, d))
        full = [total[0, 0], total[1, 1], total[2, 2], total[0, 1], total[0, 2], total[1, 2]]
        return f'<inertial pos="{_xml_vec(com)}" mass="{float(mass)!r}" fullinertia="{_xml_vec(full)}"/>'

    g = _xml_vec(spec.gravity)
    lines = ["<mujoco>", '  <compiler angle="radian" autolimits="true"/>', f'  <option gravity="{g}"/>', "  <worldbody>"]
    post_prev, depth = np.eye(4), 2
    splits = spec.splits()
    for k, (link, (pre, post), axis) in enumerate(zip(spec.links, splits, spec.axes())):
        pad = "  " * depth
        kind = "hinge" if link.joint == "revolute" else "slide"
        lines.append(f'{pad}<body name="link{k + 1}" {pose_attrs(post_prev @ pre)}>')
        lines.append(f'{pad}  <joint name="joint{k + 1}" type="{kind}" axis="{_xml_vec(axis)}"/>')
        parts = [(link.mass, link.com, link.inertia)]
        if k == spec.dof - 1:
            tool = post @ spec.tool_transform()
            if spec.payload is not None:
                # the payload in the link frame: centre tool @ com, inertia turned by the tool axes
                rt = spec.tool_transform()
                p = spec.payload
                parts.append((p.mass, rt[:3, :3] @ p.com + rt[:3, 3], rt[:3, :3] @ p.inertia @ rt[:3, :3].T))
            lines.append(f'{pad}  <site name="tool" {pose_attrs(tool)}/>')
        lines.append(f"{pad}  {inertial(post, parts)}")
        post_prev, depth = post, depth + 1
    for d in range(depth - 1, 1, -1):
        lines.append("  " * d + "</body>")
    lines += ["  </worldbody>", "</mujoco>"]
    return "\n".join(lines)


def _xml_vec(v) -> str:
    return " ".join(repr(float(x)) for x in np.asarray(v, float))
