"""An arm written out: its model file (TOML), a URDF with UUV Simulator's plugin block, or an
MJCF model for MuJoCo (``hydroarm export``, ``arm.to_toml()``, ``arm.to_urdf()``,
``arm.to_mjcf()``; ``docs/export.md`` says what each format carries).

Everything is taken from the arm as the engine built it (``Arm.links()``, ``joints()``,
``frames()``, ``payload()``): one body per moving link, the fixed links already merged, so
an export is the model hydroarm computes with, not a copy of its file. Two things the Arm
does not expose are read from its model file (``arm.source``): the links welded to the base
(their weight and buoyancy load ``base_wrench``) and the frame the payload is held at.

Body ``i`` sits in its parent at ``pre · J(q + offset) · post`` (``Arm.joints()``):

- URDF: a joint's child frame is the frame right after ``J(q)``, so ``post`` is folded into
  the joint (origin ``pre · J(offset) · post``, axis ``postᵀ axis``) wherever that is exact
  (prismatic joints; revolute ones whose ``post`` moves along the axis, as a modified D-H
  row's ``Tz(d)``); otherwise (a standard D-H row with ``a != 0``) the URDF link is the
  joint's frame, everything on the body is written in it through ``post``, and hydroarm's
  link frame is a fixed frame ``NAME_frame``;
- MJCF: a body's frame is hydroarm's link frame exactly, at ``pre · J(offset) · post``,
  with the joint's axis through ``post⁻¹``'s origin (``<joint pos>``).
"""

from __future__ import annotations

import math
import os
import warnings
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from .urdf._convert import UUV_AXES, axis_rotation, rot, rpy_of, toml_key, toml_value

FORMATS = ("toml", "urdf", "mjcf")

#: The cylinder coefficients a model file gives when a cylinder omits them (docs/model-file.md),
#: which is what the URDF importer's collision cylinders get.
CYLINDER_DEFAULTS = {"cd": 1.2, "ca": 1.0, "cf": 0.0}
#: The kinematic viscosity a URDF's UUV block comes back with (no preset: model-file.md).
IMPORT_VISCOSITY = 1.19e-6
#: The radius of gyration given to a base whose only mass is a point (its inertia enters nothing).
BASE_GYRATION = 1e-3
#: The gravity a URDF comes back with (a URDF has none; the model file's default).
IMPORT_GRAVITY = np.array([0.0, 0.0, -9.81])
#: urdfdom needs a ``<limit>`` on revolute and prismatic joints; hydroarm has no position
#: limits, so they are written this wide.
UNLIMITED = 1e16
#: Below this a transform's entry is taken as zero (a rotation entry, a translation in m).
TINY = 1e-12


class ExportError(ValueError):
    """An arm that cannot be written in the format asked for (one line)."""


# ----------------------------------------------------------------------------- geometry


def _h(R=None, p=None) -> np.ndarray:
    T = np.eye(4)
    if R is not None:
        T[:3, :3] = R
    if p is not None:
        T[:3, 3] = p
    return T


def _inv(T: np.ndarray) -> np.ndarray:
    R, p = T[:3, :3], T[:3, 3]
    return _h(R.T, -R.T @ p)


def _point(T: np.ndarray, p) -> np.ndarray:
    return T[:3, :3] @ np.asarray(p, float) + T[:3, 3]


def _quat(R: np.ndarray) -> list[float]:
    """The unit quaternion ``[w, x, y, z]`` of a rotation matrix (Shepperd's method)."""
    t = np.trace(R)
    k = int(np.argmax([t, R[0, 0], R[1, 1], R[2, 2]]))
    if k == 0:
        s = 2.0 * math.sqrt(1.0 + t)
        q = [0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s]
    elif k == 1:
        s = 2.0 * math.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2])
        q = [(R[2, 1] - R[1, 2]) / s, 0.25 * s, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s]
    elif k == 2:
        s = 2.0 * math.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2])
        q = [(R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s, 0.25 * s, (R[1, 2] + R[2, 1]) / s]
    else:
        s = 2.0 * math.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1])
        q = [(R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, 0.25 * s]
    if q[0] < 0:
        q = [-x for x in q]
    return q


def _skew(p) -> np.ndarray:
    x, y, z = p
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def _motion_fossen(T: np.ndarray) -> np.ndarray:
    """The motion transform, Fossen's order ``[v; ω]``, from a frame to a frame placed in it
    at ``T``: ``v' = Rᵀ (v + ω × p)``, ``ω' = Rᵀ ω``."""
    R, p = T[:3, :3], T[:3, 3]
    X = np.zeros((6, 6))
    X[:3, :3] = R.T
    X[:3, 3:] = -R.T @ _skew(p)
    X[3:, 3:] = R.T
    return X


def _merge(parts) -> tuple[float, np.ndarray, np.ndarray]:
    """Mass, centre of mass and inertia about it of rigid parts ``(m, c, I_c)`` given in one
    frame (parallel axes)."""
    parts = [(float(m), np.asarray(c, float), np.asarray(i, float)) for m, c, i in parts if m > 0]
    if not parts:
        return 0.0, np.zeros(3), np.zeros((3, 3))
    if len(parts) == 1:
        return parts[0]
    mass = sum(m for m, _, _ in parts)
    com = sum(m * c for m, c, _ in parts) / mass
    inertia = np.zeros((3, 3))
    for m, c, i in parts:
        d = c - com
        inertia += i + m * (d @ d * np.eye(3) - np.outer(d, d))
    return mass, com, 0.5 * (inertia + inertia.T)


def _merge_volume(parts) -> tuple[float, np.ndarray]:
    parts = [(float(v), np.asarray(b, float)) for v, b in parts if v > 0]
    if not parts:
        return 0.0, np.zeros(3)
    if len(parts) == 1:
        return parts[0]
    volume = sum(v for v, _ in parts)
    return volume, sum(v * b for v, b in parts) / volume


# ----------------------------------------------------------------------------- the arm


class _Body:
    """A moving body as the exports need it: its joint, its link's properties, and what rides
    on it (frames, the payload)."""

    def __init__(self, index, link, joint, parent):
        self.index, self.parent = index, parent
        self.name, self.joint_name, self.type = link["name"], joint["name"], joint["type"]
        self.pre, self.post = np.array(joint["pre"], float), np.array(joint["post"], float)
        self.axis, self.offset = np.array(joint["axis"], float), float(joint["offset"])
        self.mass, self.com, self.inertia = float(link["mass"]), np.array(link["com"], float), np.array(link["inertia"], float)
        self.volume, self.cob = float(link["volume"]), np.array(link["cob"], float)
        self.cylinders = link["cylinders"]
        self.lumped = link["lumped"]
        self.frames: list[tuple[str, np.ndarray]] = []

    def joint_offset(self) -> np.ndarray:
        """``J(offset)``."""
        if self.type == "prismatic":
            return _h(p=self.offset * self.axis)
        return _h(axis_rotation(self.axis, self.offset)) if self.offset != 0.0 else np.eye(4)

    def foldable(self) -> bool:
        """Whether ``J(q) · post = post · J'(q)`` with ``J'`` about ``postᵀ axis`` through the
        link origin: always for a slide; for a turn, when ``post`` moves along the axis."""
        if self.type == "prismatic":
            return True
        t = self.post[:3, 3]
        off_axis = t - (t @ self.axis) * self.axis
        return float(np.linalg.norm(off_axis)) <= TINY * max(1.0, float(np.linalg.norm(t)))


class _Model:
    """The arm read once: bodies, base load, frames on the base, payload."""

    def __init__(self, arm):
        self.arm = arm
        self.name = arm.name
        self.doc = _source_doc(arm)
        links, joints = arm.links(), arm.joints()
        self.bodies = [_Body(i, l, j, p) for i, (l, j, p) in enumerate(zip(links, joints, arm.parents))]
        self.base_frames: list[tuple[str, np.ndarray]] = []
        for f in arm.frames():
            if f["body"] >= 0 and f["name"] == self.bodies[f["body"]].name:
                continue  # a body's own frame
            where = self.base_frames if f["body"] < 0 else self.bodies[f["body"]].frames
            where.append((f["name"], np.array(f["placement"], float)))
        self.frame_names = [f["name"] for f in arm.frames()]
        self.fluid = arm.fluid
        self.gravity = np.array(arm.gravity_vector, float)
        self.base = _base_load(arm, self.doc)
        # a floating base: the vehicle (name, thrusters), its body the base load
        self.floating = bool(arm.floating)
        self.vehicle = arm.vehicle() if self.floating else None
        if self.floating and (self.base is None or self.base["mass"] <= 0):
            raise ExportError(f"{arm.file}: the vehicle's body cannot be read: the arm has no model file (arm.source is None)")
        self.payload = None  # (body index or -1, mass, com, inertia, volume, cob), in that body's frame
        p = arm.payload()
        if p is not None:
            frame = (self.doc or {}).get("payload", {}).get("frame", "tool")
            f = next(f for f in arm.frames() if f["name"] == frame)
            X = np.array(f["placement"], float)
            R = X[:3, :3]
            self.payload = (
                f["body"], float(p["mass"]), _point(X, p["com"]), R @ np.array(p["inertia"], float) @ R.T,
                float(p["volume"]), _point(X, p["cob"]),
            )

    def rigid(self, body: int) -> tuple[float, np.ndarray, np.ndarray]:
        """Mass, com and inertia of a body (-1: the base load) with the payload it carries, in
        its link frame."""
        if body < 0:
            parts = [] if self.base is None else [(self.base["mass"], self.base["com"], self.base["inertia"])]
        else:
            b = self.bodies[body]
            parts = [(b.mass, b.com, b.inertia)]
        if self.payload is not None and self.payload[0] == body:
            parts.append(self.payload[1:4])
        return _merge(parts)

    def base_rigid(self) -> tuple[float, np.ndarray, np.ndarray, str | None]:
        """:meth:`rigid` of the base, with an inertia where it has none: a point-mass payload
        held on the base is its only mass, and a massive link needs an inertia in a URDF and in
        MuJoCo. The base does not move, so its inertia enters nothing; the note says so."""
        mass, com, inertia = self.rigid(-1)
        if mass > 0 and not np.any(inertia):
            inertia = mass * BASE_GYRATION**2 * np.eye(3)
            if self.floating:
                return mass, com, inertia, (
                    f"the vehicle's mass is a point (no inertia about its centre of mass); it is written with that of "
                    f"{BASE_GYRATION:g} m of gyration radius, which a URDF and MuJoCo need: its dynamics differ by that much"
                )
            return mass, com, inertia, (
                f"the base's mass is a point (the payload held on it); its inertia, which enters nothing "
                f"(the base does not move), is written as that of {BASE_GYRATION:g} m of gyration radius"
            )
        return mass, com, inertia, None

    def base_lumped(self) -> list[dict]:
        """The lumped bodies of the base (the vehicle's, on a floating base; a fixed base's load
        nothing), in the base frame."""
        if not self.floating or self.base is None:
            return []
        return self.base["lumped_bodies"]

    def displaced(self, body: int) -> tuple[float, np.ndarray]:
        """Volume and centre of buoyancy of a body (-1: the base) with its payload's."""
        if body < 0:
            parts = [] if self.base is None else [(self.base["volume"], self.base["cob"])]
        else:
            parts = [(self.bodies[body].volume, self.bodies[body].cob)]
        if self.payload is not None and self.payload[0] == body:
            parts.append(self.payload[4:6])
        return _merge_volume(parts)

    def cylinders(self, body: int) -> list[dict]:
        if body < 0:
            return [] if self.base is None else self.base["cylinders"]
        return self.bodies[body].cylinders

    def on_last_branch(self, body: int) -> bool:
        """Whether every body after ``body`` hangs below it (-1: the base), so that a frame on
        it, written last, is the last link a depth-first reader reaches."""
        order = self.dfs_order()
        for b in (self.bodies[i] for i in order[order.index(body) + 1 if body >= 0 else 0:]):
            a = b.parent
            while a > body:
                a = self.bodies[a].parent
            if a != body:
                return False
        return True

    def depth_first(self) -> bool:
        """Whether body order is a depth-first order of the tree (children in body order),
        the order a URDF importer and MuJoCo number the joints in."""
        return self.dfs_order() == list(range(len(self.bodies)))

    def dfs_order(self) -> list[int]:
        """The bodies depth-first, children in body order."""
        order, stack = [], [i for i, b in enumerate(self.bodies) if b.parent < 0][::-1]
        children = {}
        for b in self.bodies:
            children.setdefault(b.parent, []).append(b.index)
        while stack:
            i = stack.pop()
            order.append(i)
            stack.extend(reversed(children.get(i, [])))
        return order


def _source_doc(arm) -> dict | None:
    if arm.source is None:
        return None
    from ._toml import document

    return document(arm)


PROBE = "__hydroarm_export_base__"
#: The name the probe gives a floating model's ``[vehicle]`` table, made a link welded to it.
PROBE_VEHICLE = "__hydroarm_export_vehicle__"
#: The probe body's own mass: so small that adding it to the base load's changes no digit.
PROBE_MASS = 1e-200
#: The keys of a ``[vehicle]`` table that are a link's (``docs/vehicle.md``): the vehicle's
#: own body, which the probe welds to the base as a link.
VEHICLE_BODY_KEYS = ("mass", "com", "inertia", "volume", "cob", "cylinders", "lumped")


def _base_load(arm, doc: dict | None) -> dict | None:
    """The links welded to the base, merged (mass, com, inertia, volume, cob, cylinders, lumped
    bodies, in the base frame), or None when there are none or the arm has no model file. On a
    floating base this is the vehicle's whole body: its ``[vehicle]`` table's own mass and wet
    properties with the links welded to it.

    The Arm does not expose them; they are read by loading the model file once more with a
    probe body at the base (a revolute joint at the base origin, of negligible mass) that they
    hang from instead: the engine merges them into the probe, whose link is then theirs. The
    probe model is a fixed-base one: a ``[vehicle]`` table becomes a link welded to the probe
    with the vehicle's own body (its keys are a link's), its thrusters dropped."""
    if doc is None:
        return None
    from . import _core

    doc = {k: v for k, v in doc.items() if k not in ("simulation", "payload", "vehicle")}
    links = [dict(link) for link in doc.get("link", [])]
    previous = "base"
    on_base = False
    for k, link in enumerate(links, start=1):
        link.setdefault("name", f"link{k}")  # the default names, before the probe shifts them
        parent = link.get("parent", previous)
        if parent == "base":
            link["parent"] = PROBE
            on_base |= link.get("joint", "revolute") == "fixed"
        previous = link["name"]
    vehicle = (_source_doc(arm) or {}).get("vehicle") if arm.floating else None
    if vehicle is not None:
        body = {k: v for k, v in vehicle.items() if k in VEHICLE_BODY_KEYS}
        if body:
            # first, so that the links after it keep their default parents
            links.insert(0, {"name": PROBE_VEHICLE, "parent": PROBE, "joint": "fixed", **body})
            on_base = True
    if not on_base:
        return None
    probe = {"name": PROBE, "parent": "base", "mass": PROBE_MASS, "inertia": (PROBE_MASS * np.eye(3)).tolist()}
    doc["link"] = [probe, *links]
    for key in ("frame",):
        doc[key] = [dict(f, parent=PROBE) if f.get("parent") == "base" else f for f in doc.get(key, [])]
    if doc.get("tool", {}).get("parent") == "base":
        doc["tool"] = dict(doc["tool"], parent=PROBE)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            probe_arm = _core.loads(dump_toml(doc), f"{arm.file} (base probe)")
        except _core.ModelError as e:
            raise ExportError(f"{arm.file}: cannot read the links welded to the base: {e}") from None
    link = probe_arm.links()[0]
    mass = float(link["mass"]) - PROBE_MASS
    if mass <= 1e-150:
        mass = 0.0
    return {
        "mass": mass,
        "com": np.array(link["com"], float),
        "inertia": np.array(link["inertia"], float) if mass > 0 else np.zeros((3, 3)),
        "volume": float(link["volume"]),
        "cob": np.array(link["cob"], float),
        "cylinders": link["cylinders"],
        "lumped": bool(link["lumped"]),
        "lumped_bodies": link["lumped"],
    }


def vehicle_body(arm) -> dict | None:
    """The body of a floating arm's vehicle (its ``[vehicle]`` table's own and the links
    welded to it, merged, in the vehicle frame about its origin): ``mass``, ``com``,
    ``inertia`` (about the com, kg m²), ``volume``, ``cob``, ``cylinders`` and
    ``lumped_bodies`` (as ``Arm.links()`` gives a link's); None for a fixed base. Raises
    :class:`ExportError` for a floating arm without a model file (``arm.source``)."""
    if not arm.floating:
        return None
    base = _base_load(arm, _source_doc(arm))
    if base is None:
        raise ExportError(f"{arm.file}: the vehicle's body cannot be read: the arm has no model file (arm.source is None)")
    return base


# ----------------------------------------------------------------------------- TOML


def dump_toml(doc: dict) -> str:
    """A parsed model file (a dict of :mod:`hydroarm._toml`) written back as TOML."""
    lines: list[str] = []

    def table(path: list[str], t: dict, header: str | None) -> None:
        if header is not None:
            lines.append("")
            lines.append(header)
        subs = []
        for k, v in t.items():
            if isinstance(v, dict):
                subs.append((k, v))
            else:
                lines.append(f"{toml_key(k)} = {toml_value(v)}")
        for k, v in subs:
            table([*path, k], v, "[" + ".".join(toml_key(p) for p in [*path, k]) + "]")

    top = {k: v for k, v in doc.items() if not isinstance(v, (dict, list)) or (isinstance(v, list) and not (v and isinstance(v[0], dict)))}
    for k, v in top.items():
        lines.append(f"{toml_key(k)} = {toml_value(v)}")
    for k, v in doc.items():
        if k in top:
            continue
        if isinstance(v, dict):
            table([k], v, f"[{toml_key(k)}]")
        else:
            for item in v:
                table([k], item, f"[[{toml_key(k)}]]")
    return "\n".join(lines).lstrip("\n") + "\n"


def _toml_document(arm) -> dict:
    from ._toml import document

    return document(arm)


def _same_fluid(a, b) -> bool:
    if a is None or b is None:
        return a is None and b is None
    return (a.density, a.kinematic_viscosity, tuple(a.current)) == (b.density, b.kinematic_viscosity, tuple(b.current))


def to_toml(arm) -> str:
    """The arm's model file: ``arm.source`` (for an arm loaded from a URDF, the model file
    the importer generated). A copy made with ``with_fluid`` or ``without_payload`` gets its
    file rewritten with that fluid (or none) and without the payload (comments dropped).
    Raises :class:`ExportError` for an arm that has no model file."""
    from . import _core

    if arm.source is None:
        raise ExportError(f"{arm.file}: the arm has no model file to write (arm.source is None)")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        original = _core.loads(arm.source, arm.file)
    fluid_same = _same_fluid(arm.fluid, original.fluid)
    payload_same = (arm.payload() is None) == (original.payload() is None)
    if fluid_same and payload_same:
        return arm.source
    doc = _toml_document(arm)
    changed = []
    if not fluid_same:
        if arm.fluid is None:
            doc.pop("fluid", None)
            changed.append("no [fluid] (dry)")
        else:
            f = arm.fluid
            fluid = {"density": f.density, "kinematic_viscosity": f.kinematic_viscosity, "current": list(f.current)}
            rest = {k: v for k, v in doc.items() if k != "fluid"}
            doc = {"model": rest.pop("model"), "fluid": fluid, **rest}
            changed.append("its [fluid]")
    if not payload_same:
        doc.pop("payload", None)
        changed.append("no [payload]")
    head = f"# {_one_line(arm.file)}, rewritten by hydroarm export for the arm as given: {', '.join(changed)} (the file's comments are not kept)\n"
    return head + dump_toml(doc)


# ----------------------------------------------------------------------------- URDF


def _vec(v) -> str:
    return " ".join(repr(float(x) + 0.0) for x in np.asarray(v, float).ravel())  # + 0.0: no "-0.0"


def _unique(name: str, used: set[str]) -> str:
    out, k = name, 1
    while out in used:
        out = f"{name}_{k}"
        k += 1
    used.add(out)
    return out


def _origin_xml(T: np.ndarray) -> str:
    xyz, rpy = T[:3, 3], rpy_of(T[:3, :3])
    return f'<origin xyz="{_vec(xyz)}" rpy="{_vec(rpy)}"/>'


def _cylinder_pose(c: dict, T: np.ndarray) -> tuple[np.ndarray, list[float], float, float]:
    """A cylinder (``from``, ``to``, in a body frame) as a URDF collision in the frame ``T``
    places that body frame in: centre, rpy (its z along the axis), radius, length."""
    a, b = _point(T, c["from"]), _point(T, c["to"])
    d = b - a
    length = float(np.linalg.norm(d))
    u = d / length
    pitch, yaw = math.atan2(math.hypot(u[0], u[1]), u[2]), math.atan2(u[1], u[0])
    return 0.5 * (a + b), [0.0, pitch, yaw], 0.5 * float(c["diameter"]), length


def _cylinders_give(cylinders: list[dict], volume: float, cob) -> bool:
    """Whether the cylinders alone give this volume and centre of buoyancy (to roundoff), as
    they do on import without a ``volume``."""
    if not cylinders:
        return False
    parts = []
    for c in cylinders:
        a, b = np.asarray(c["from"], float), np.asarray(c["to"], float)
        parts.append((math.pi * float(c["diameter"]) ** 2 / 4.0 * float(np.linalg.norm(b - a)), 0.5 * (a + b)))
    v, centre = _merge_volume(parts)
    scale = max(1.0, float(np.abs(centre).max()))
    return abs(v - volume) <= 1e-12 * volume and float(np.abs(centre - np.asarray(cob)).max()) <= 1e-12 * scale


def _is_default(c: dict) -> bool:
    return all(c[k] == v for k, v in CYLINDER_DEFAULTS.items())


def _signed_permutation(R: np.ndarray) -> list[int] | None:
    """For a rotation that only permutes and flips axes, ``j`` of each column ``k``
    (``R[j, k] = ±1``), else None."""
    out = []
    for k in range(3):
        big = [j for j in range(3) if abs(R[j, k]) > TINY]
        if len(big) != 1 or abs(abs(R[big[0], k]) - 1.0) > TINY:
            return None
        out.append(big[0])
    return out


class _Fossen:
    """The lumped bodies of one URDF link as one UUV ``fossen`` block about the link origin in
    UUV's axes (link axes with y and z flipped), and what of them that block cannot hold."""

    def __init__(self, lumped: list[dict], C: np.ndarray, link: str):
        U = _h(rot(UUV_AXES))
        self.added, self.linear, self.quadratic = np.zeros((6, 6)), np.zeros((6, 6)), np.zeros(6)
        self.lost: list[str] = []
        for k, body in enumerate(lumped, start=1):
            T = _inv(U) @ C @ np.array(body["placement"], float)  # the lumped frame in UUV's
            X = _motion_fossen(T)
            M, D, Q = (np.array(body[key], float) for key in ("added_mass", "linear_damping", "quadratic_damping"))
            self.added += X.T @ M @ X
            self.linear += X.T @ D @ X
            if body.get("quadratic_cross"):
                self.lost.append(
                    f"lumped body {k} of link {link!r}: its quadratic terms between axes (quadratic_cross) have no "
                    f"place in UUV's block, so the block leaves them out"
                )
            if not np.any(Q):
                continue
            perm = _signed_permutation(T[:3, :3])
            at_origin = float(np.linalg.norm(T[:3, 3])) <= TINY
            if perm is None or not (at_origin or not np.any(Q[:3])):
                why = ("axes that are not the link's up to sign and order" if perm is None
                       else f"the point {_vec(_point(C, np.array(body['placement'], float)[:3, 3]))}, off the link origin")
                self.lost.append(
                    f"lumped body {k} of link {link!r}: its quadratic damping ({_vec(Q)}) is about {why}; "
                    f"it does not carry over exactly to UUV's frame at the link origin, so the block leaves it out"
                )
                continue
            for i in range(3):
                self.quadratic[perm[i]] += Q[i]
                self.quadratic[3 + perm[i]] += Q[3 + i]
        self.added = 0.5 * (self.added + self.added.T)
        if np.any(np.diag(self.linear) < 0):
            self.lost.append(
                f"link {link!r}: its linear damping about the link origin has a negative diagonal entry, "
                f"which UUV's block cannot take; it is not written here"
            )
            self.linear = np.zeros((6, 6))

    @property
    def empty(self) -> bool:
        return not (np.any(self.added) or np.any(self.linear) or np.any(self.quadratic))

    def xml(self, pad: str) -> list[str]:
        def six(m):
            return _vec(np.diag(m)) if np.array_equal(m, np.diag(np.diag(m))) else _vec(m)

        out = [f"{pad}<hydrodynamic_model>", f"{pad}  <type>fossen</type>"]
        if np.any(self.added):
            out.append(f"{pad}  <added_mass>{six(self.added)}</added_mass>")
        if np.any(self.linear):
            out.append(f"{pad}  <linear_damping>{six(0.0 - self.linear)}</linear_damping>")
        if np.any(self.quadratic):
            out.append(f"{pad}  <quadratic_damping>{_vec(0.0 - self.quadratic)}</quadratic_damping>")
        out.append(f"{pad}</hydrodynamic_model>")
        return out


def _lumped_toml(lumped: list[dict], C: np.ndarray) -> list[dict]:
    """Lumped bodies as a model file's ``lumped = [...]``, in the frame ``C`` places the body's in."""
    out = []
    for body in lumped:
        T = C @ np.array(body["placement"], float)
        entry = {"at": [float(x) + 0.0 for x in T[:3, 3]], "rpy": [float(x) + 0.0 for x in rpy_of(T[:3, :3])]}
        for key in ("added_mass", "linear_damping"):
            m = np.array(body[key], float)
            if np.any(m):
                entry[key] = [list(map(float, r)) for r in m]
        if np.any(body["quadratic_damping"]) or len(entry) == 2:
            entry["quadratic_damping"] = list(map(float, body["quadratic_damping"]))
        if body.get("quadratic_cross"):  # in the lumped frame's own axes: kept as they are
            entry["quadratic_cross"] = [{"i": i, "j": j, "k": k, "c": float(c), "abs": bool(a)}
                                        for i, j, k, c, a in body["quadratic_cross"]]
        out.append(entry)
    return out


def _cylinders_toml(cylinders: list[dict], C: np.ndarray) -> list[dict]:
    return [
        {"from": list(map(float, _point(C, c["from"]))), "to": list(map(float, _point(C, c["to"]))),
         "diameter": float(c["diameter"]), "cd": c["cd"], "ca": float(c["ca"]), "cf": float(c["cf"])}
        for c in cylinders
    ]


def urdf_files(arm) -> tuple[str, str | None]:
    """The URDF of the arm and, where the URDF alone cannot carry everything, the hydro
    sidecar (``NAME.hydro.toml`` beside ``NAME.urdf``) that gives the rest; None when the
    URDF is complete. ``ha.load`` of the pair gives the same arm (``docs/export.md``)."""
    m = _Model(arm)
    wet = m.fluid is not None
    used: set[str] = set(m.frame_names)
    joint_used: set[str] = set(arm.joint_names)
    if m.floating:
        # the vehicle's own link, named after it (a name the importer keeps as it is)
        name = m.vehicle["name"]
        root = _unique(name if name not in ("base", "tool") else f"{name}_vehicle", used | {"base_link", "tool_link"})
        used.add(root)
    elif "base_link" in used:
        root = _unique("hydroarm_base", used)
    else:
        root = "base"  # the importer reads it back as the fixed link "base_link"
    tool = "tool" if "tool_link" not in used else _unique("tool_frame", used)

    # each body's URDF link: its name, and C, hydroarm's link frame in the URDF link's
    C = {-1: np.eye(4)}
    extra_frames: dict[int, str] = {}
    for b in m.bodies:
        C[b.index] = np.eye(4) if b.foldable() else b.post
        if not b.foldable():
            extra_frames[b.index] = _unique(f"{b.name}_frame", used)
    link_name = {-1: root, **{b.index: b.name for b in m.bodies}}

    notes: list[str] = []
    if not np.array_equal(m.gravity, IMPORT_GRAVITY):
        notes.append(
            f"gravity: the arm's is ({_vec(m.gravity)}) m/s2 in the base frame; a URDF has no gravity, "
            f"and a URDF reader (hydroarm's too) takes 9.81 along -z"
        )
    if m.base_rigid()[3]:
        notes.append(m.base_rigid()[3])
    tool_body = next((f["body"] for f in arm.frames() if f["name"] == "tool"), None)
    if tool_body is not None and not m.on_last_branch(tool_body):
        notes.append(
            f"the tool frame is the link {tool!r}; a URDF reader (hydroarm's too) takes the frame of the "
            f"last link it reads as the tool, which here is another one"
        )
    if not m.depth_first():
        notes.append(
            "the arm's body order is not depth-first: a URDF reader numbers the joints depth-first, "
            "so the same joints come back in another order (compare by joint name)"
        )
    links_xml: list[str] = []
    frame_joints: list[str] = []
    body_joints: list[str] = []
    tool_joint: list[str] = []
    uuv: list[str] = []
    side_links: dict[str, dict] = {}

    def inertial_xml(body: int) -> list[str]:
        mass, com, inertia = m.rigid(body) if body >= 0 else m.base_rigid()[:3]
        if mass <= 0:
            return []
        R = C[body][:3, :3]
        com, inertia = _point(C[body], com), R @ inertia @ R.T
        i = 0.5 * (inertia + inertia.T)
        return [
            "    <inertial>",
            f'      <origin xyz="{_vec(com)}" rpy="0.0 0.0 0.0"/>',
            f'      <mass value="{float(mass)!r}"/>',
            '      <inertia ixx="{!r}" ixy="{!r}" ixz="{!r}" iyy="{!r}" iyz="{!r}" izz="{!r}"/>'.format(
                *(float(x) for x in (i[0, 0], i[0, 1], i[0, 2], i[1, 1], i[1, 2], i[2, 2]))),
            "    </inertial>",
        ]

    def collision_xml(body: int) -> list[str]:
        out = []
        for c in m.cylinders(body):
            centre, rpy, radius, length = _cylinder_pose(c, C[body])
            out += [
                "    <collision>",
                f'      <origin xyz="{_vec(centre)}" rpy="{_vec(rpy)}"/>',
                f'      <geometry><cylinder radius="{radius!r}" length="{length!r}"/></geometry>',
                "    </collision>",
            ]
        return out

    def wet_of(body: int) -> None:
        """The UUV block of a URDF link, and its sidecar entry where the URDF cannot hold it."""
        name = link_name[body]
        volume, cob = m.displaced(body)
        cob = _point(C[body], cob)
        cylinders = m.cylinders(body)
        lumped = m.base_lumped() if body < 0 else m.bodies[body].lumped
        fossen = _Fossen(lumped, C[body], name) if lumped else None
        side: dict = {}
        # the importer keeps collision cylinders only where no hydrodynamic_model is read (the
        # base's load nothing, unless it floats)
        if (body >= 0 or m.floating) and cylinders and (fossen is not None or not all(map(_is_default, cylinders))):
            side["cylinders"] = _cylinders_toml(cylinders, C[body])
        if fossen is not None and (fossen.lost or "cylinders" in side):
            side["lumped"] = _lumped_toml(lumped, C[body])
            if cylinders:
                side["cylinders"] = _cylinders_toml(cylinders, C[body])
        if not wet and volume > 0 and not _cylinders_give(cylinders, volume, m.displaced(body)[1]):
            side["volume"], side["cob"] = volume, list(map(float, cob))
        if side:
            side_links[name] = side
        if fossen is not None:
            for line in fossen.lost:
                notes.append(f"{line} (the hydro sidecar holds it exactly)")
        if not wet:
            return
        block = []
        if volume > 0:
            block += [f"      <volume>{volume!r}</volume>", f"      <center_of_buoyancy>{_vec(cob)}</center_of_buoyancy>"]
        if fossen is not None and not fossen.empty:
            block += fossen.xml("      ")
            if cylinders:
                notes.append(
                    f"link {name!r}: a URDF reader takes its hydrodynamic_model and not its collision cylinders' "
                    f"strip theory (the hydro sidecar holds both)"
                )
        if block:
            uuv.extend([f"    <link name={quoteattr(name)}>", *block, "    </link>"])

    def fixed(child: str, parent: str, T: np.ndarray, into: list[str]) -> None:
        links_xml.append(f"  <link name={quoteattr(child)}/>")
        jname = _unique(f"{child}_joint", joint_used)
        into += [
            f'  <joint name={quoteattr(jname)} type="fixed">',
            f"    <parent link={quoteattr(parent)}/>",
            f"    <child link={quoteattr(child)}/>",
            f"    {_origin_xml(T)}",
            "  </joint>",
        ]

    # the base: the links welded to it (weight, buoyancy) and the frames on it
    inside = [*inertial_xml(-1), *collision_xml(-1)]
    links_xml += [f"  <link name={quoteattr(root)}>", *inside, "  </link>"] if inside else [f"  <link name={quoteattr(root)}/>"]
    wet_of(-1)
    if m.base is not None and m.base["lumped"] and not m.floating:
        notes.append("the lumped bodies of the links welded to the base are left out: the base does not move, so they load nothing")

    def frames_of(body: int, frames) -> None:
        for name, X in frames:
            if name == "tool":
                fixed(tool, link_name[body], C[body] @ X, tool_joint)
            else:
                fixed(name, link_name[body], C[body] @ X, frame_joints)

    frames_of(-1, m.base_frames)
    for b in m.bodies:
        frames_of(b.index, b.frames)
        if b.index in extra_frames:
            fixed(extra_frames[b.index], b.name, b.post, frame_joints)
    for b in m.bodies:
        parent = link_name[b.parent]
        if b.foldable():
            T, axis = C[b.parent] @ b.pre @ b.joint_offset() @ b.post, b.post[:3, :3].T @ b.axis
        else:
            T, axis = C[b.parent] @ b.pre @ b.joint_offset(), b.axis
        body_joints += [
            f"  <joint name={quoteattr(b.joint_name)} type={quoteattr(b.type)}>",
            f"    <parent link={quoteattr(parent)}/>",
            f"    <child link={quoteattr(b.name)}/>",
            f"    {_origin_xml(T)}",
            f'    <axis xyz="{_vec(axis)}"/>',
        ]
        if b.type != "continuous":
            body_joints.append(f'    <limit lower="{-UNLIMITED!r}" upper="{UNLIMITED!r}" effort="{UNLIMITED!r}" velocity="{UNLIMITED!r}"/>')
        body_joints.append("  </joint>")
        links_xml += [f"  <link name={quoteattr(b.name)}>", *inertial_xml(b.index), *collision_xml(b.index), "  </link>"]
        wet_of(b.index)

    side_vehicle = None
    if m.floating:
        # the vehicle: its name and thrusters (its body is the root link's, above)
        side_vehicle = {"name": m.vehicle["name"], "thruster": [
            {"name": t["name"], "at": [float(x) + 0.0 for x in t["at"]], "direction": [float(x) + 0.0 for x in t["direction"]],
             "max": float(t["max"]), "min": float(t["min"]), "time_constant": float(t["time_constant"])}
            for t in m.vehicle["thrusters"]]}
        notes.insert(0, (
            f"the root link {root!r} is the vehicle {m.vehicle['name']!r}, which floats: read this URDF with "
            f"ha.load(path, floating_base=True); the vehicle's name and its {len(m.vehicle['thrusters'])} thruster(s) "
            f"are in the hydro sidecar's [vehicle]"
        ))
    side_fluid = None
    if wet and (m.fluid.kinematic_viscosity != IMPORT_VISCOSITY or any(m.fluid.current)):
        f = m.fluid
        side_fluid = {"density": f.density, "kinematic_viscosity": f.kinematic_viscosity, "current": list(map(float, f.current))}

    head = [
        '<?xml version="1.0"?>',
        f"<!-- {_comment(arm.file + ': exported by hydroarm (docs/export.md). Joints in body order: ' + ', '.join(arm.joint_names) + '.')} -->",
        f"<!-- {_comment(f'Joint limits: hydroarm has none; urdfdom needs a <limit> on revolute and prismatic joints, so they are +-{UNLIMITED:g}.')} -->",
    ]
    if m.payload is not None:
        where = repr(link_name[m.payload[0]])
        text = f"The payload ({m.payload[1]!r} kg, {m.payload[4]!r} m3) is merged into the inertial and volume of link {where} (a URDF has no payload)."
        head.append(f"<!-- {_comment(text)} -->")
    if side_links or side_fluid or side_vehicle:
        head.append(f"<!-- {_comment('What a URDF cannot hold (cylinder coefficients, lumped bodies UUV axes cannot take, the fluid beyond its density, the volumes of a dry arm, the name and thrusters of a floating vehicle) is in the hydro sidecar NAME.hydro.toml beside NAME.urdf.')} -->")
    for note in notes:
        head.append(f"<!-- {_comment(note)} -->")
    body = [f"<robot name={quoteattr(arm.name)}>", *links_xml, *frame_joints, *body_joints, *tool_joint]
    if wet:
        body += [
            "  <gazebo>",
            '    <plugin name="uuv_plugin" filename="libuuv_underwater_object_ros_plugin.so">',
            f"      <fluid_density>{float(m.fluid.density)!r}</fluid_density>",
            *("  " + line for line in uuv),
            "    </plugin>",
            "  </gazebo>",
        ]
    body.append("</robot>")
    urdf_text = "\n".join(head + body) + "\n"

    sidecar = None
    if side_links or side_fluid or side_vehicle:
        doc: dict = {}
        if side_fluid:
            doc["fluid"] = side_fluid
        if side_vehicle:
            doc["vehicle"] = {"name": side_vehicle["name"]}
        lines = [f"# The hydro sidecar of the URDF hydroarm exported from {_one_line(arm.file)}: what the URDF cannot hold (docs/export.md)."]
        text = dump_toml(doc) if doc else ""
        for thruster in (side_vehicle or {}).get("thruster", []):
            text += "\n[[vehicle.thruster]]\n" + "".join(f"{toml_key(k)} = {toml_value(v)}\n" for k, v in thruster.items())
        for name, entry in side_links.items():
            text += f"\n[link.{toml_key(name)}]\n" + "".join(f"{toml_key(k)} = {toml_value(v)}\n" for k, v in entry.items())
        sidecar = "\n".join(lines) + "\n" + text
    return urdf_text, sidecar


def _one_line(text: str) -> str:
    """Text on one line, without control characters (for a comment)."""
    return "".join("?" if ord(ch) < 0x20 or 0x7F <= ord(ch) < 0xA0 else ch for ch in str(text))


def _comment(text: str) -> str:
    """Text safe inside an XML comment: one line, no ``--``."""
    text = _one_line(text)
    while "--" in text:
        text = text.replace("--", "- -")
    return text.rstrip("-")


def to_urdf(arm) -> str:
    """The arm as a URDF (text): one ``<link>`` per body with its ``<inertial>`` and its
    cylinders as ``<collision>``, the base as the root link ``base``, the named frames as
    massless fixed links, and UUV Simulator's plugin block (fluid density, each link's volume
    and centre of buoyancy, lumped bodies as ``fossen`` models). What a URDF cannot hold is
    in :func:`urdf_sidecar`."""
    return urdf_files(arm)[0]


def urdf_sidecar(arm) -> str | None:
    """The hydro sidecar that goes beside :func:`to_urdf`'s file (``NAME.hydro.toml`` for
    ``NAME.urdf``), or None when the URDF holds everything."""
    return urdf_files(arm)[1]


def sidecar_path(urdf_path: str | os.PathLike) -> Path:
    """Where the URDF importer looks for the sidecar of ``urdf_path``."""
    p = Path(urdf_path)
    name = p.name
    for suffix in (".urdf.xacro", ".xacro", ".urdf"):
        if name.endswith(suffix):
            name = name[: -len(suffix)]
            break
    return p.with_name(f"{name}.hydro.toml")


# ----------------------------------------------------------------------------- MJCF


MJCF_FLUID_NOTE = (
    "Water: <option> carries the fluid's density, its dynamic viscosity (density x kinematic "
    "viscosity, Pa s) and the current as MuJoCo's wind, and each cylinder is a geom with "
    "fluidshape=ellipsoid, so MuJoCo applies its own ellipsoid fluid model to it (blunt, slender "
    "and angular drag, Kutta and Magnus lift, Stokes resistance, the velocity terms of an "
    "ellipsoid's added mass, default fluidcoef). That is not hydroarm's water: MuJoCo's fluid "
    "forces are passive forces of position and velocity only (qfrc_passive), per geom, for the "
    "ellipsoid equivalent to each cylinder; hydroarm integrates strip-theory drag (cd, cf) along "
    "each cylinder relative to the current and puts the added mass (ca, and the lumped bodies' "
    "Fossen 6x6) into the mass matrix and the Coriolis terms, which MuJoCo's mj_fullM and "
    "qfrc_bias never see. Not carried at all: buoyancy (MuJoCo has none; each body's volume and "
    "centre of buoyancy are in a comment), the lumped bodies' added mass and damping, cd, ca, cf. "
    "A body without cylinders has a tiny geom with fluidcoef 0 so that MuJoCo's inertia-box model "
    "gives it no drag that hydroarm does not have. The dry dynamics (mass matrix, Coriolis, "
    "gravity) are hydroarm's exactly; joints have no armature, damping or limits."
)


MJCF_VEHICLE_NOTE = (
    "The vehicle floats: its body has a free joint. MuJoCo's free joint: qpos = [position (world), "
    "quaternion w x y z], qvel = [linear velocity of the body origin in the WORLD frame, angular "
    "velocity in the BODY frame], qfrc = [force in the world frame, moment about the body origin in "
    "the body frame]. hydroarm's floating base (Pinocchio's free flyer): q = [position, quaternion "
    "x y z w, joints], v = [linear velocity in the body frame, angular velocity in the body frame, "
    "joint rates], the vehicle's tau = [force; moment], body frame. So qvel[0:3] = R v[0:3], "
    "qacc[0:3] = R (a[0:3] + w x v[0:3]), tau[0:3] = R^T qfrc[0:3], the rest alike. Its thrusters "
    "are general actuators on sites at their positions, gear = the unit force along their direction "
    "in the vehicle frame, ctrl = the thrust in N within [min, max], a first-order lag (filterexact, "
    "dynprm = the time constant) where they have one; the arm's joints have no actuators."
)
#: Said once on a wet floating export: MuJoCo's added mass is not Fossen's.
MJCF_ADDED_MASS_NOTE = (
    "The added mass in MuJoCo's fluid model (the ellipsoid model's virtual mass and inertia terms, "
    "as forces of the velocity) is not the vehicle's Fossen added mass: the vehicle's 6x6 M_A, its "
    "linear and quadratic damping and its buoyancy are hydroarm's alone and are not in this model "
    "(hydroarm puts M_A into the mass matrix and the articulated inertia)."
)


def to_mjcf(arm) -> str:
    """The arm as an MJCF model for MuJoCo (text): nested ``<body>`` elements at hydroarm's
    link frames, ``<inertial>`` with the full inertia (the payload merged into the body it
    rides on), hinge and slide joints, cylinders as contact-free massless geoms, the named
    frames as sites, gravity, and MuJoCo's fluid where it maps (see the comment it carries).

    A floating arm's vehicle is the root body, named after the vehicle, with a
    ``<freejoint/>``, its whole body's inertial (the ``[vehicle]`` table's and the links
    welded to it), its cylinders under MuJoCo's fluid model, and its thrusters as ``<general>``
    actuators on sites (:data:`MJCF_VEHICLE_NOTE`)."""
    m = _Model(arm)
    wet = m.fluid is not None
    floating = m.floating
    used_bodies = {"world", "base"}
    if floating:
        # the vehicle's body, named after it where no link has that name
        vehicle_body_name = _unique(m.vehicle["name"], {"world", "base", *(b.name for b in m.bodies)})
        used_bodies.add(vehicle_body_name)
        body_name = {-1: vehicle_body_name}
    else:
        body_name = {-1: "base"}
    for b in m.bodies:
        body_name[b.index] = b.name if b.name not in used_bodies else _unique(f"{b.name}_body", used_bodies)
        used_bodies.add(body_name[b.index])
    children: dict[int, list[_Body]] = {}
    for b in m.bodies:
        children.setdefault(b.parent, []).append(b)
    moves = lambda body: body >= 0 or floating  # noqa: E731

    def geoms(body: int, pad: str) -> list[str]:
        out = []
        for c in m.cylinders(body):
            fluid = ' fluidshape="ellipsoid"' if wet and moves(body) else ""
            out.append(
                f'{pad}<geom type="cylinder" fromto="{_vec([*c["from"], *c["to"]])}" size="{0.5 * float(c["diameter"])!r}" '
                f'contype="0" conaffinity="0" density="0" mass="0"{fluid}/>'
            )
        if wet and moves(body) and not m.cylinders(body):
            out.append(f'{pad}<geom type="sphere" size="1e-09" contype="0" conaffinity="0" density="0" mass="0" '
                       f'fluidshape="ellipsoid" fluidcoef="0 0 0 0 0" group="5"/>')
        return out

    used_sites = set(m.frame_names)

    def sites(frames, pad: str) -> list[str]:
        return [f'{pad}<site name={quoteattr(name)} pos="{_vec(X[:3, 3])}" quat="{_vec(_quat(X[:3, :3]))}"/>' for name, X in frames]

    thrusters = []  # (actuator name, site name, thruster)
    if floating:
        used_actuators: set[str] = set()
        for t in m.vehicle["thrusters"]:
            site = t["name"] if t["name"] not in used_sites else _unique(f"{t['name']}_thrust", used_sites)
            used_sites.add(site)
            thrusters.append((_unique(t["name"], used_actuators), site, t))

    def inertial(body: int, pad: str) -> list[str]:
        mass, com, i = m.rigid(body) if body >= 0 else m.base_rigid()[:3]
        if mass <= 0:
            return []
        full = [i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2]]
        return [f'{pad}<inertial pos="{_vec(com)}" mass="{mass!r}" fullinertia="{_vec(full)}"/>']

    def wet_comment(body: int, pad: str) -> list[str]:
        if not wet:
            return []
        volume, cob = m.displaced(body)
        parts = []
        if volume > 0:
            parts.append(f"buoyancy not applied: volume {volume!r} m3, centre of buoyancy {_vec(cob)}")
        lumped = m.bodies[body].lumped if body >= 0 else m.base_lumped()
        if lumped:
            parts.append(f"{len(lumped)} lumped body(ies) (Fossen added mass and damping) not carried")
        return [f"{pad}<!-- {_comment('; '.join(parts))} -->"] if parts else []

    def body_xml(b: _Body, depth: int) -> list[str]:
        pad = "  " * depth
        X = b.pre @ b.joint_offset() @ b.post
        R = b.post[:3, :3]
        axis, pos = R.T @ b.axis, -R.T @ b.post[:3, 3]
        kind = "slide" if b.type == "prismatic" else "hinge"
        out = [
            f'{pad}<body name={quoteattr(body_name[b.index])} pos="{_vec(X[:3, 3])}" quat="{_vec(_quat(X[:3, :3]))}">',
            *inertial(b.index, pad + "  "),
            f'{pad}  <joint name={quoteattr(b.joint_name)} type="{kind}" axis="{_vec(axis)}" pos="{_vec(pos)}" '
            f'armature="0" damping="0" limited="false"/>',
            *wet_comment(b.index, pad + "  "),
            *geoms(b.index, pad + "  "),
            *sites(b.frames, pad + "  "),
        ]
        for child in children.get(b.index, []):
            out += body_xml(child, depth + 1)
        out.append(f"{pad}</body>")
        return out

    option = f'gravity="{_vec(m.gravity)}"'
    if wet:
        f = m.fluid
        option += f' density="{float(f.density)!r}" viscosity="{float(f.density * f.kinematic_viscosity)!r}" wind="{_vec(f.current)}"'
    lines = [
        f"<mujoco model={quoteattr(arm.name)}>",
        f"  <!-- {_comment(arm.file + ': exported by hydroarm (docs/export.md). Joints in body order: ' + ', '.join(arm.joint_names) + '.')} -->",
    ]
    if not m.depth_first():
        lines.append(f"  <!-- {_comment('The body order is not depth-first: MuJoCo numbers these joints depth-first, in another order than hydroarm (compare by joint name).')} -->")
    if m.base_rigid()[3]:
        lines.append(f"  <!-- {_comment(m.base_rigid()[3])} -->")
    if floating:
        lines.append(f"  <!-- {_comment(MJCF_VEHICLE_NOTE)} -->")
    if wet:
        lines.append(f"  <!-- {_comment(MJCF_FLUID_NOTE)} -->")
        if floating:
            # MuJoCo's fluid model has an added mass of its own (velocity forces of each
            # geom's ellipsoid); it is not the vehicle's Fossen M_A, which is not carried
            lines.append(f"  <!-- {_comment(MJCF_ADDED_MASS_NOTE)} -->")
    root = [f"    <body name={quoteattr(body_name[-1])}>"]
    if floating:
        used_joints = set(arm.joint_names)
        root.append(f"      <freejoint name={quoteattr(_unique(m.vehicle['name'], used_joints))}/>")
    lines += [
        '  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>',
        f"  <option {option}/>",
        "  <worldbody>",
        *root,
        *inertial(-1, "      "),
        *wet_comment(-1, "      "),
        *geoms(-1, "      "),
        *sites(m.base_frames, "      "),
        *(f'      <site name={quoteattr(site)} pos="{_vec(t["at"])}"/>' for _, site, t in thrusters),
    ]
    for b in children.get(-1, []):
        lines += body_xml(b, 3)
    lines += ["    </body>", "  </worldbody>"]
    if thrusters:
        lines.append("  <actuator>")
        for name, site, t in thrusters:
            lag = float(t["time_constant"])
            dynamics = f' dyntype="filterexact" dynprm="{lag!r}"' if lag > 0 else ""
            lines.append(
                f'    <general name={quoteattr(name)} site={quoteattr(site)} gear="{_vec([*t["direction"], 0.0, 0.0, 0.0])}" '
                f'ctrllimited="true" ctrlrange="{float(t["min"])!r} {float(t["max"])!r}"{dynamics}/>'
            )
        lines.append("  </actuator>")
    lines.append("</mujoco>")
    return "\n".join(lines) + "\n"


def export(arm, fmt: str) -> str:
    """The arm in format ``fmt`` (``"toml"``, ``"urdf"`` or ``"mjcf"``)."""
    if fmt == "toml":
        return to_toml(arm)
    if fmt == "urdf":
        return to_urdf(arm)
    if fmt == "mjcf":
        return to_mjcf(arm)
    raise ValueError(f"unknown export format {fmt!r} (expected {', '.join(FORMATS)})")


__all__ = ["to_toml", "to_urdf", "urdf_sidecar", "urdf_files", "to_mjcf", "export", "sidecar_path", "ExportError", "FORMATS"]
