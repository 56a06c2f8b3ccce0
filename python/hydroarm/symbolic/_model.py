"""The model file read exactly: every decimal a ``sympy.Rational``, every angle in degrees an
exact multiple of ``pi``, the kept parameters ``sympy.Symbol``s.

This mirrors the engine's loader (``crates/hydroarm/src/io/mod.rs``) and model
(``crates/hydroarm/src/model.rs``) field for field: the same defaults, the same D-H splits
``pre . J(q + offset) . post``, the same kinematic tree (each ``[[link]]`` hangs from its
``parent``; a ``fixed`` link is merged into its parent's body through its placement, and what
hangs from it hangs from that body with the placement composed), the same named frames, the
same per-body inertias, weights and buoyancies. The file has already been validated by the
engine (the ``Arm`` exists), so nothing is re-checked here but what only the symbolic layer
needs (which fields can be kept as symbols).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field, replace

import math

import sympy as sp

_ZERO3 = (0, 0, 0)


def rot_x(a) -> sp.Matrix:
    c, s = _cos_sin(a)
    return sp.Matrix([[1, 0, 0], [0, c, -s], [0, s, c]])


def rot_y(a) -> sp.Matrix:
    c, s = _cos_sin(a)
    return sp.Matrix([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rot_z(a) -> sp.Matrix:
    c, s = _cos_sin(a)
    return sp.Matrix([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def skew(x) -> sp.Matrix:
    return sp.Matrix([[0, -x[2], x[1]], [x[2], 0, -x[0]], [-x[1], x[0], 0]])


@dataclass
class Pose:
    """``x_parent = R x_child + p`` (as the engine's ``spatial::Pose``)."""

    r: sp.Matrix = field(default_factory=lambda: sp.eye(3))
    p: sp.Matrix = field(default_factory=lambda: sp.zeros(3, 1))

    def then(self, other: "Pose") -> "Pose":
        return Pose(self.r * other.r, self.p + self.r * other.p)

    def apply(self, x: sp.Matrix) -> sp.Matrix:
        """A point of the child frame in the parent frame."""
        return self.r * x + self.p

    @staticmethod
    def rot(r: sp.Matrix) -> "Pose":
        return Pose(r, sp.zeros(3, 1))

    @staticmethod
    def trans(x, y, z) -> "Pose":
        return Pose(sp.eye(3), sp.Matrix([x, y, z]))


@dataclass
class Joint:
    name: str
    kind: str  # "revolute", "continuous" (revolute without limits) or "prismatic"
    pre: Pose
    axis: sp.Matrix
    offset: sp.Expr
    post: Pose

    @property
    def revolute(self) -> bool:
        return self.kind != "prismatic"


@dataclass
class Cylinder:
    start: sp.Matrix
    end: sp.Matrix
    diameter: sp.Expr
    cd: sp.Expr
    ca: sp.Expr
    cf: sp.Expr
    #: ``|end - start|^2``, from the file's ends (a placement does not change it, and keeps
    #: it rational where the rotated ends are not)
    length2: sp.Expr = None

    def __post_init__(self):
        if self.length2 is None:
            d = self.d
            self.length2 = (d.T * d)[0]

    @property
    def d(self) -> sp.Matrix:
        return self.end - self.start

    def placed(self, x: Pose) -> "Cylinder":
        """The same cylinder in the parent frame of ``x``."""
        return replace(self, start=x.apply(self.start).applyfunc(sp.expand), end=x.apply(self.end).applyfunc(sp.expand))

    @property
    def length(self) -> sp.Expr:
        return sp.sqrt(self.length2)

    @property
    def volume(self) -> sp.Expr:
        return sp.pi * self.diameter**2 * self.length / 4


@dataclass
class Link:
    """One ``[[link]]`` table, in its own frame."""

    name: str
    mass: sp.Expr
    com: sp.Matrix
    inertia: sp.Matrix
    cylinders: list
    volume: sp.Expr
    first_moment_volume: sp.Matrix  # V * cob


@dataclass
class Payload:
    mass: sp.Expr
    com: sp.Matrix
    inertia: sp.Matrix
    volume: sp.Expr
    cob: sp.Matrix

    @property
    def first_moment_volume(self) -> sp.Matrix:
        return self.volume * self.cob


@dataclass
class Body:
    """What one joint moves: its link and the fixed links merged into it (``parts``, each
    ``(placement in the body frame, Link)``, the body's own link first, at the identity), and
    all their cylinders in the body frame, in that order."""

    name: str
    parts: list
    cylinders: list

    def merge(self, x: Pose, link: Link) -> None:
        self.parts.append((x, link))
        self.cylinders += [c.placed(x) for c in link.cylinders]


@dataclass
class ExactArm:
    """An arm as exact SymPy data: a tree of bodies, numbered so that ``parents[i] < i``."""

    name: str
    joints: list  # one per body: the joint that moves it, its placement in the parent body
    parents: list  # the parent body of each body, -1 for the base
    bodies: list
    frames: dict  # every named frame (bodies, fixed links, "tool", [[frame]]s, "base"): (body, Pose in it), body -1 the base
    payload_frame: str
    payload: Payload | None
    gravity: sp.Matrix
    density: sp.Expr | None  # None: dry
    current: sp.Matrix
    kept: dict  # path -> Symbol
    notes: list

    @property
    def tool(self) -> Pose:
        """The tool frame, in the frame of its body."""
        return self.frames["tool"][1]

    def support(self, i: int) -> list:
        """The bodies from the base to body ``i`` (whose joints move it), ``i`` last."""
        out = []
        while i >= 0:
            out.append(i)
            i = self.parents[i]
        return out[::-1]


def rigid_inertia(m, c: sp.Matrix, ic: sp.Matrix) -> sp.Matrix:
    """``[Ic + m [c]x [c]x^T, m [c]x; m [c]x^T, m 1]`` about the frame origin."""
    cx = skew(c)
    out = sp.zeros(6, 6)
    out[:3, :3] = ic + m * cx * cx.T
    out[:3, 3:] = m * cx
    out[3:, :3] = m * cx.T
    out[3:, 3:] = m * sp.eye(3)
    return out


def cylinder_added_mass(cyl: Cylinder, rho) -> sp.Matrix:
    """Strip-theory added mass of a cylinder about the body origin (``hydro/mod.rs``):
    ``M_A = m_a int_0^L [[X^T P X, X P], [P X^T... ]] ds`` with ``x(s) = x0 + s e``, written
    with ``u = s / L`` so that only ``L`` itself (not ``1/L``) appears:
    ``M_A = m_a L [[X0'P X0 + (X0'P Xd + Xd'P X0)/2 + Xd'P Xd/3, (X0 + Xd/2) P], [.., P]]``,
    ``Xd = [d]x``, ``P = 1 - d d^T / L^2``, ``m_a = rho Ca pi D^2 / 4``."""
    d = cyl.d
    p = sp.eye(3) - d * d.T / cyl.length2
    x0, xd = skew(cyl.start), skew(d)
    cross = x0.T * p * xd
    top_left = x0.T * p * x0 + (cross + cross.T) / 2 + xd.T * p * xd / 3
    top_right = (x0 + xd / 2) * p
    m = sp.zeros(6, 6)
    m[:3, :3] = top_left
    m[:3, 3:] = top_right
    m[3:, :3] = top_right.T
    m[3:, 3:] = p
    ma = rho * cyl.ca * sp.pi * cyl.diameter**2 / 4
    return (ma * cyl.length) * m


class _Numbers:
    """Turns the file's numbers into exact values, or into symbols for the kept paths."""

    KEEPABLE = re.compile(
        r"^(model\.gravity(\[[1-3]\])?"
        r"|fluid\.(density|current\[[1-3]\])"
        r"|link\[\d+\]\.(mass|a|d|com\[[1-3]\]|inertia\[[1-3]\]\[[1-3]\]|volume|cob\[[1-3]\]"
        r"|cylinders\[\d+\]\.(diameter|cd|ca|cf))"
        r"|(tool|frame\[\d+\])\.(a|d)"
        r"|payload\.(mass|volume|com\[[1-3]\]|cob\[[1-3]\]|inertia\[[1-3]\]\[[1-3]\]))$"
    )

    def __init__(self, keep):
        self.symbols: dict[str, sp.Symbol] = {}
        self.used: set[str] = set()
        if keep is None:
            keep = {}
        elif isinstance(keep, str):
            keep = {keep: None}
        elif not isinstance(keep, dict):
            keep = {k: None for k in keep}
        self.shortcuts: dict[str, sp.Symbol] = {}
        for path, name in keep.items():
            if path in ("cd", "ca", "cf"):
                self.shortcuts[path] = sp.Symbol(name or {"cd": "C_d", "ca": "C_a", "cf": "C_f"}[path], positive=True)
                continue
            canon = self._canon(path)
            if not self.KEEPABLE.match(canon):
                raise ValueError(
                    f"keep: cannot keep {path!r} as a symbol (keepable: masses, D-H lengths a and d, com, "
                    "inertia, volume, cob, cylinder diameter/cd/ca/cf, fluid density and current, gravity, "
                    "payload fields, or 'cd'/'ca'/'cf' for every cylinder; angles and cylinder ends enter "
                    "through sines and square roots)"
                )
            self.symbols[canon] = sp.Symbol(name or self._default_name(canon), real=True)
            # an inertia tensor is symmetric: [i][j] and [j][i] are one parameter
            m = re.match(r"^(.*\.inertia)\[(\d)\]\[(\d)\]$", canon)
            if m and m.group(2) != m.group(3):
                self.symbols[f"{m.group(1)}[{m.group(3)}][{m.group(2)}]"] = self.symbols[canon]

    @staticmethod
    def _canon(path: str) -> str:
        return path.replace(" ", "")

    @staticmethod
    def _default_name(path: str) -> str:
        m = re.match(r"^link\[(\d+)\]\.(mass|a|d|volume)$", path)
        if m:
            return {"mass": "m", "a": "a", "d": "d", "volume": "V"}[m.group(2)] + "_" + m.group(1)
        m = re.match(r"^link\[(\d+)\]\.cylinders\[(\d+)\]\.(diameter|cd|ca|cf)$", path)
        if m:
            base = {"diameter": "D", "cd": "C_d", "ca": "C_a", "cf": "C_f"}[m.group(3)]
            return f"{base}_{m.group(1)}{m.group(2)}" if m.group(2) != "1" else f"{base}_{m.group(1)}"
        simple = {"fluid.density": "rho", "model.gravity": "g", "payload.mass": "m_p", "tool.a": "a_t", "tool.d": "d_t"}
        if path in simple:
            return simple[path]
        return re.sub(r"[^A-Za-z0-9]+", "_", path).strip("_")

    def __call__(self, path: str, value):
        if path in self.symbols:
            self.used.add(path)
            return self.symbols[path]
        if isinstance(value, float):
            return sp.Rational(repr(value))
        return sp.sympify(value)

    def coefficient(self, path: str, which: str, value):
        if which in self.shortcuts:
            self.used.add(which)
            return self.shortcuts[which]
        return self(path, value)

    def vec(self, path: str, values, default=_ZERO3) -> sp.Matrix:
        values = default if values is None else values
        return sp.Matrix([self(f"{path}[{k + 1}]", v) for k, v in enumerate(values)])

    def mat(self, path: str, values) -> sp.Matrix:
        return sp.Matrix([[self(f"{path}[{r + 1}][{c + 1}]", v) for c, v in enumerate(row)] for r, row in enumerate(values)])

    def check_all_used(self, available: set[str]) -> None:
        for path in list(self.symbols) + list(self.shortcuts):
            if path not in self.used and path not in available:
                raise ValueError(f"keep: {path!r} is not a number in this model")


#: An angle in radians this close to a multiple of π/12 is taken as that multiple (URDF files
#: write π/2 as 1.57075 or 1.5708, π as 3.1415): exact trigonometry keeps the closed form
#: small. Farther from one, a constant angle's sine and cosine are numbers.
SNAP_RAD = 1e-4


def _snap(x, path: str, num: "_Numbers"):
    """A constant angle in radians: exactly a multiple of π/12 if within ``SNAP_RAD`` of one
    (said in the notes), else kept as given (its sine and cosine are then numbers)."""
    if not isinstance(x, (sp.Rational, int)) or x == 0:
        return x
    k = sp.Integer(round(float(x) / (math.pi / 12)))
    exact = k * sp.pi / 12
    gap = abs(float(x) - float(exact))
    if gap == 0:
        return exact
    if gap > SNAP_RAD:
        return _NumericAngle(x)
    num.notes.append(f"{path} = {float(x)!r} rad is taken as {sp.sstr(exact)} (within {gap:.1e} rad; snapped within {SNAP_RAD:g})")
    return exact


class _NumericAngle:
    """A constant angle whose sine and cosine are numbers (rationals of the floats), not
    symbolic ``sin(31415/20000)``: the rotations below take it; where it adds to a joint
    variable it is its exact value (``plain``)."""

    def __init__(self, value):
        self.value = value

    def plain(self):
        return self.value


def _plain(a):
    return a.plain() if isinstance(a, _NumericAngle) else a


def _cos_sin(a):
    if isinstance(a, _NumericAngle):
        v = float(a.value)
        return sp.Rational(math.cos(v)), sp.Rational(math.sin(v))
    return sp.cos(a), sp.sin(a)


def _angle(entry: dict, key: str, path: str, num: "_Numbers"):
    if key in entry:
        return _snap(entry[key], f"{path}.{key}", num)
    if f"{key}_deg" in entry:
        return entry[f"{key}_deg"] * sp.pi / 180
    return sp.Integer(0)


def _general_rotation(entry: dict, path: str, num: "_Numbers") -> sp.Matrix:
    if "rpy" in entry:
        r, p, y = (_snap(x, f"{path}.rpy[{k}]", num) for k, x in enumerate(entry["rpy"]))
    elif "rpy_deg" in entry:
        r, p, y = (x * sp.pi / 180 for x in entry["rpy_deg"])
    else:
        r = p = y = 0
    return rot_z(y) * rot_y(p) * rot_x(r)


def _dh_row(convention: str, kind: str, a, alpha, d, theta):
    """``(pre, axis, offset, post)`` of ``Joint::mdh`` / ``Joint::dh`` (``kind``: "revolute"
    or "prismatic", the way the joint moves)."""
    z = sp.Matrix([0, 0, 1])
    if convention == "mdh":
        base = Pose.rot(rot_x(alpha)).then(Pose.trans(a, 0, 0))
        if kind == "revolute":
            return base, z, theta, Pose.trans(0, 0, d)
        return base.then(Pose.rot(rot_z(theta))), z, d, Pose()
    tail = Pose.trans(a, 0, 0).then(Pose.rot(rot_x(alpha)))
    if kind == "revolute":
        return Pose(), z, theta, Pose.trans(0, 0, d).then(tail)
    return Pose.rot(rot_z(theta)), z, d, tail


def _placement(convention: str, path: str, entry: dict, num: "_Numbers") -> Pose:
    """A fixed placement (a fixed link, the tool, a ``[[frame]]``): the D-H row at ``q = 0``
    (``theta`` its angle), or ``origin``/``rpy``."""
    if convention in ("mdh", "dh"):
        a, d = num(f"{path}.a", entry.get("a", 0)), num(f"{path}.d", entry.get("d", 0))
        pre, _, offset, post = _dh_row(convention, "revolute", a, _angle(entry, "alpha", path, num), d, _angle(entry, "theta", path, num))
        return pre.then(Pose.rot(rot_z(offset))).then(post)
    return Pose(_general_rotation(entry, path, num), sp.Matrix(entry.get("origin", [0, 0, 0])))


def _joint(convention: str, path: str, entry: dict, num: "_Numbers", name: str, kind: str) -> Joint:
    motion = "prismatic" if kind == "prismatic" else "revolute"
    if convention in ("mdh", "dh"):
        a = num(f"{path}.a", entry.get("a", 0))
        d = num(f"{path}.d", entry.get("d", 0))
        pre, axis, offset, post = _dh_row(convention, motion, a, _angle(entry, "alpha", path, num), d, _angle(entry, "theta", path, num))
        offset = _plain(offset)
    else:
        pre = Pose(_general_rotation(entry, path, num), sp.Matrix(entry.get("origin", [0, 0, 0])))
        axis = sp.Matrix(entry.get("axis", [0, 0, 1]))
        axis = axis / sp.sqrt((axis.T * axis)[0])
        offset, post = sp.Integer(0), Pose()
    return Joint(name, kind, pre, axis, offset, post)


def _link(i: int, entry: dict, num: "_Numbers", notes: list) -> Link:
    """The ``i``-th ``[[link]]`` in its own frame (a fixed link may leave out mass and inertia)."""
    pre_key = f"link[{i}]"
    if entry.get("lumped"):
        raise ValueError(
            f"{pre_key}.lumped: lumped wet bodies (Fossen's coefficients) are not in the symbolic layer yet; "
            f"derive the arm without them, or use the numeric engine"
        )
    cyls = []
    for k, c in enumerate(entry.get("cylinders", []), start=1):
        cp = f"{pre_key}.cylinders[{k}]"
        cd = c.get("cd", sp.Rational("1.2"))
        if isinstance(cd, str):
            # Cd(Re, L/D) from DNV's tables has no closed form: keep it as a symbol
            sym = num.symbols.get(f"{cp}.cd") or num.shortcuts.get("cd") or sp.Symbol(f"C_d_{i}{k}", positive=True)
            num.symbols.setdefault(f"{cp}.cd", sym)
            notes.append(f"{cp}.cd = \"dnv\" (Cd from the Reynolds number) is kept as the symbol {sym}")
            cd_value = sym
            num.used.add(f"{cp}.cd")
        else:
            cd_value = num.coefficient(f"{cp}.cd", "cd", cd)
        cyls.append(
            Cylinder(
                start=sp.Matrix(c["from"]),
                end=sp.Matrix(c["to"]),
                diameter=num(f"{cp}.diameter", c["diameter"]),
                cd=cd_value,
                ca=num.coefficient(f"{cp}.ca", "ca", c.get("ca", 1)),
                cf=num.coefficient(f"{cp}.cf", "cf", c.get("cf", 0)),
            )
        )
    com = num.vec(f"{pre_key}.com", entry.get("com"))
    vol_cyl = sum((c.volume for c in cyls), sp.Integer(0))
    moment_cyl = sum((c.volume * (c.start + c.end) / 2 for c in cyls), sp.zeros(3, 1))
    if "volume" in entry:
        volume = num(f"{pre_key}.volume", entry["volume"])
    else:
        volume = vol_cyl
    if "cob" in entry:
        cob = num.vec(f"{pre_key}.cob", entry["cob"])
        first = volume * cob
    elif "volume" in entry:
        first = volume * (moment_cyl / vol_cyl if cyls else com)
    else:
        first = moment_cyl
    return Link(
        name=entry.get("name", f"link{i}"),
        mass=num(f"{pre_key}.mass", entry.get("mass", 0)),
        com=com,
        inertia=num.mat(f"{pre_key}.inertia", entry.get("inertia", [[0] * 3] * 3)),
        cylinders=cyls,
        volume=volume,
        first_moment_volume=first.applyfunc(sp.radsimp),
    )


def exact_arm(arm, keep=None) -> ExactArm:
    """Read ``arm.source`` exactly; fluid from ``arm.fluid``, payload from ``arm.payload()``."""
    text = arm.source
    if text is None:
        raise ValueError("this arm has no model-file text (arm.source is None)")
    from .._toml import loads

    doc = loads(text, arm.file, parse_float=sp.Rational)
    num = _Numbers(keep)
    notes: list[str] = []
    num.notes = notes
    model = doc["model"]
    convention = model.get("convention", "mdh")
    g = model.get("gravity", sp.Rational("9.81"))
    if isinstance(g, list):
        gravity = num.vec("model.gravity", g)
    else:
        gravity = sp.Matrix([0, 0, -num("model.gravity", g)])

    # frames[name] = (body, placement in the body frame); a fixed link's frame is placed in
    # its parent's body, and what hangs from it hangs from that body: X = X_parent . X_L
    frames: dict = {"base": (-1, Pose())}
    joints, parents, bodies = [], [], []
    last = "base"
    for i, entry in enumerate(doc["link"], start=1):
        pre_key = f"link[{i}]"
        kind = entry.get("joint", "revolute")
        name = entry.get("name", f"link{i}")
        body, at = frames[entry.get("parent", last)]
        link = _link(i, entry, num, notes)
        if kind == "fixed":
            x = at.then(_placement(convention, pre_key, entry, num))
            frames[name] = (body, x)
            if body >= 0:  # on the base it moves nothing
                bodies[body].merge(x, link)
        else:
            joint = _joint(convention, pre_key, entry, num, entry.get("joint_name", entry.get("name", f"joint{i}")), kind)
            joint.pre = at.then(joint.pre)
            frames[name] = (len(bodies), Pose())
            joints.append(joint)
            parents.append(body)
            bodies.append(Body(name, [], []))
            bodies[-1].merge(Pose(), link)
        last = name

    t = doc.get("tool")
    body, at = frames[(t or {}).get("parent", last)]
    frames["tool"] = (body, at.then(_placement(convention, "tool", t, num)) if t is not None else at)
    for k, f in enumerate(doc.get("frame", []), start=1):
        body, at = frames[f.get("parent", last)]
        frames[f["name"]] = (body, at.then(_placement(convention, f"frame[{k}]", f, num)))

    p = arm.payload()
    payload = None
    if p is not None:
        pcom = num.vec("payload.com", p["com"])
        payload = Payload(
            mass=num("payload.mass", p["mass"]),
            com=pcom,
            inertia=num.mat("payload.inertia", p["inertia"]),
            volume=num("payload.volume", p["volume"]),
            cob=num.vec("payload.cob", p["cob"]),
        )
    payload_frame = (p or {}).get("frame") or doc.get("payload", {}).get("frame", "tool")

    fluid = arm.fluid
    density, current = None, sp.zeros(3, 1)
    if fluid is not None:
        density = num("fluid.density", fluid.density)
        current = num.vec("fluid.current", fluid.current)
    num.check_all_used(set())
    kept = {path: sym for path, sym in num.symbols.items() if path in num.used}
    kept.update({path: sym for path, sym in num.shortcuts.items() if path in num.used})
    return ExactArm(
        name=model.get("name", "arm"),
        joints=joints,
        parents=parents,
        bodies=bodies,
        frames=frames,
        payload_frame=payload_frame,
        payload=payload,
        gravity=gravity,
        density=density,
        current=current,
        kept=kept,
        notes=notes,
    )
