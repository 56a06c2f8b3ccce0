"""The arm's parameters by name: read them, change them, and get the arm back as a model file.

Every parameter is a value of the arm's model file (``arm.to_toml()``), named from its link
(the model file's name, fixed links too) and counted from 1 where a link has several:

=============================================  ===========================================
``<link>.mass``                                 kg
``<link>.com.x`` (``.y``, ``.z``)                m, link frame
``<link>.inertia.xx`` (``xy xz yy yz zz``)      kg m², about the centre of mass
``<link>.volume``                               m³ (overrides the cylinders')
``<link>.cob.x`` (``.y``, ``.z``)               m, link frame
``<link>.cylinder<k>.cd`` (``.ca``, ``.cf``)    one cylinder's coefficients
``<link>.cd`` (``.ca``, ``.cf``)                every cylinder of the link
``cd`` (``ca``, ``cf``)                         every cylinder of the arm
``<link>.lumped<k>.added_mass.<axis>``          a lumped body's diagonal, axes ``u v w p q r``
``<link>.lumped<k>.linear_damping.<axis>``      (and ``quadratic_damping``)
``payload.mass`` (``.volume``)                  kg (m³)
``<joint>.viscous`` (``.coulomb``,              the joint's drive, ``[simulation.actuator]``
``.rotor_inertia``)
=============================================  ===========================================

:func:`with_parameters` is how a study (``hydroarm sweep``) or an identification writes its
values into an arm. Nothing in a model file is evaluated: a name is looked up, never run.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping

import numpy as np

AXES = "uvwpqr"
_XYZ = "xyz"
_INERTIA = {"xx": (0, 0), "xy": (0, 1), "xz": (0, 2), "yy": (1, 1), "yz": (1, 2), "zz": (2, 2)}
COEFFICIENTS = ("cd", "ca", "cf")
LUMPED = ("added_mass", "linear_damping", "quadratic_damping")
DRIVE = ("viscous", "coulomb", "rotor_inertia")


class ParameterError(ValueError):
    """A parameter name or value that the arm does not have or cannot take."""


# ----------------------------------------------------------------------------- the document


def document(arm) -> dict:
    """The arm's model file as a TOML document (a dict), with the arm's fluid and payload."""
    from .export import to_toml

    from ._toml import loads

    return loads(to_toml(arm), arm.file)


def arm_from_document(arm, doc: dict, *, quiet: bool = False):
    """The arm a document describes (read as ``arm``'s file: its name in messages)."""
    from . import _core
    from .export import dump_toml

    text = dump_toml(doc)
    if quiet:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return _core.loads(text, arm.file)
    return _core.loads(text, arm.file)


def link_entries(doc: dict) -> dict[str, dict]:
    """The model file's ``[[link]]`` tables by link name (the default ``link{i}`` too)."""
    return {entry.get("name", f"link{i + 1}"): entry for i, entry in enumerate(doc.get("link", []))}


def own_volume(entry: dict) -> tuple[float, np.ndarray]:
    """A link table's own displaced volume and centre of buoyancy, as the model file gives
    them (its ``volume`` and ``cob``, else its cylinders', else its centre of mass)."""
    cyl_v, moment = 0.0, np.zeros(3)
    for c in entry.get("cylinders", []):
        a, b = np.array(c["from"], float), np.array(c["to"], float)
        v = math.pi * float(c["diameter"]) ** 2 / 4 * float(np.linalg.norm(b - a))
        cyl_v += v
        moment += v * (a + b) / 2
    volume = float(entry.get("volume", cyl_v))
    if "cob" in entry:
        cob = np.array(entry["cob"], float)
    elif cyl_v > 0:
        cob = moment / cyl_v
    else:
        cob = np.array(entry.get("com", [0.0, 0.0, 0.0]), float)
    return volume, cob


def pin_derived(entry: dict) -> None:
    """Write out what a link table leaves to defaults that follow other values — its centre
    of buoyancy (the cylinders' centroid or the com) and its lumped bodies' points (the centre
    of buoyancy) — so that changing its com, volume or cob changes only that."""
    if "cob" not in entry:
        entry["cob"] = own_volume(entry)[1].tolist()
    for body in entry.get("lumped", []):
        body.setdefault("at", list(entry["cob"]))


def _matrix(entry: dict, key: str) -> np.ndarray:
    m = entry.get(key)
    if m is None:
        return np.zeros((3, 3))
    return np.array(m, float)


# ----------------------------------------------------------------------------- setters


def _fail(arm, name: str, why: str):
    raise ParameterError(f"{arm.file}: parameter {name!r}: {why}")


def _set_in(arm, doc: dict, name: str, value: float) -> None:
    """Write one named value into the document."""
    if not isinstance(value, (int, float, np.floating, np.integer)) or isinstance(value, bool):
        _fail(arm, name, f"expected a number, got {type(value).__name__}")
    value = float(value)
    if not math.isfinite(value):
        _fail(arm, name, f"{value} is not finite")
    links = link_entries(doc)
    parts = name.split(".")
    # every cylinder of the arm
    if name in COEFFICIENTS:
        cylinders = [c for e in links.values() for c in e.get("cylinders", [])]
        if not cylinders:
            _fail(arm, name, "the arm has no cylinders")
        for c in cylinders:
            c[name] = value
        return
    if parts[0] == "payload" and len(parts) == 2:
        if "payload" not in doc:
            _fail(arm, name, "the arm has no payload")
        if parts[1] not in ("mass", "volume"):
            _fail(arm, name, "a payload takes 'mass' or 'volume'")
        doc["payload"][parts[1]] = value
        return
    # a joint's drive, then a link (a name may hold dots: take the longest that is one)
    joints = _joint_names(doc)
    if parts[-1] in DRIVE and ".".join(parts[:-1]) in joints:
        _set_drive(doc, joints, ".".join(parts[:-1]), parts[-1], value)
        return
    for k in range(len(parts) - 1, 0, -1):
        link = ".".join(parts[:k])
        if link in links:
            _set_link(arm, doc, links[link], link, parts[k:], name, value)
            return
    _fail(arm, name, f"no such parameter (links: {', '.join(links) or 'none'})")


def _joint_names(doc: dict) -> list[str]:
    """The moving joints' names, in model-file order (a joint is named after its link unless
    it has a ``joint_name``)."""
    out = []
    for i, e in enumerate(doc.get("link", [])):
        if e.get("joint", "revolute") != "fixed":
            out.append(e.get("joint_name", e.get("name", f"link{i + 1}")))
    return out


def _set_drive(doc: dict, joints: list[str], joint: str, key: str, value: float) -> None:
    act = doc.setdefault("simulation", {}).setdefault("actuator", {})
    default = 1.0 if key == "gear_ratio" else 0.0
    old = act.get(key, default)
    values = list(old) if isinstance(old, list) else [float(old)] * len(joints)
    values[joints.index(joint)] = value
    act[key] = values


def _set_link(arm, doc: dict, entry: dict, link: str, rest: list[str], name: str, value: float) -> None:
    key = rest[0]
    if rest == ["mass"] or rest == ["volume"]:
        # the centre of buoyancy and the lumped bodies stay where they were
        pin_derived(entry)
        entry[key] = value
        return
    if key in ("com", "cob") and len(rest) == 2 and rest[1] in _XYZ:
        pin_derived(entry)
        if key == "cob":
            entry.setdefault("volume", own_volume(entry)[0])
        p = list(entry.get(key, [0.0, 0.0, 0.0]))
        p[_XYZ.index(rest[1])] = value
        entry[key] = p
        return
    if key == "inertia" and len(rest) == 2 and rest[1] in _INERTIA:
        i, j = _INERTIA[rest[1]]
        m = _matrix(entry, "inertia")
        m[i, j] = m[j, i] = value
        entry["inertia"] = m.tolist()
        return
    if key in COEFFICIENTS and len(rest) == 1:
        cylinders = entry.get("cylinders", [])
        if not cylinders:
            _fail(arm, name, f"link {link!r} has no cylinders")
        for c in cylinders:
            c[key] = value
        return
    if key.startswith("cylinder") and len(rest) == 2 and rest[1] in COEFFICIENTS:
        c = _nth(arm, name, entry.get("cylinders", []), key[len("cylinder"):], f"link {link!r}", "cylinder")
        c[rest[1]] = value
        return
    if key.startswith("lumped") and len(rest) == 3 and rest[1] in LUMPED and rest[2] in AXES:
        body = _nth(arm, name, entry.get("lumped", []), key[len("lumped"):], f"link {link!r}", "lumped body")
        axis = AXES.index(rest[2])
        old = body.get(rest[1])
        if old is None:
            old = [0.0] * 6
        if rest[1] == "quadratic_damping" or not isinstance(old[0], list):
            d = [float(x) for x in old]
            d[axis] = value
            body[rest[1]] = d
        else:
            m = [list(map(float, r)) for r in old]
            m[axis][axis] = value
            body[rest[1]] = m
        return
    _fail(arm, name, f"link {link!r} has no parameter {'.'.join(rest)!r}")


def _nth(arm, name: str, items: list, k: str, owner: str, what: str) -> dict:
    if not k.isdigit() or not 1 <= int(k) <= len(items):
        _fail(arm, name, f"{owner} has {len(items)} {what}{'s' if len(items) != 1 else ''} (counted from 1)")
    return items[int(k) - 1]


def with_parameters(arm, values: Mapping[str, float], *, quiet: bool = False):
    """A copy of ``arm`` with the named parameters (module docs) set to ``values``: the arm
    read again from its model file so changed, which checks the values as any model file's
    (a ``ModelError`` names the field). ``quiet`` silences the model file's warnings (values
    outside the usual ranges). Raises :class:`ParameterError` for a name the arm lacks."""
    if not isinstance(values, Mapping):
        raise TypeError(f"with_parameters: values must be a mapping of names to numbers, not {type(values).__name__}")
    doc = document(arm)
    for name, value in values.items():
        if not isinstance(name, str):
            raise ParameterError(f"{arm.file}: parameter names are strings, got {name!r}")
        _set_in(arm, doc, name, value)
    return arm_from_document(arm, doc, quiet=quiet)


def get_parameter(arm, name: str) -> float | None:
    """The value of a named parameter of ``arm`` (``None`` where it has none: a Reynolds
    rule ``cd = "dnv"``, or cylinders that differ for a shared name)."""
    doc = document(arm)
    links = link_entries(doc)
    parts = name.split(".")
    if name in COEFFICIENTS:
        vals = {_coefficient(c, name) for e in links.values() for c in e.get("cylinders", [])}
        return vals.pop() if len(vals) == 1 else None
    if parts[0] == "payload" and len(parts) == 2 and "payload" in doc:
        return float(doc["payload"].get(parts[1], 0.0))
    joints = _joint_names(doc)
    if parts[-1] in DRIVE and ".".join(parts[:-1]) in joints:
        old = doc.get("simulation", {}).get("actuator", {}).get(parts[-1], 0.0)
        return float(old[joints.index(".".join(parts[:-1]))] if isinstance(old, list) else old)
    for k in range(len(parts) - 1, 0, -1):
        link = ".".join(parts[:k])
        if link in links:
            return _get_link(arm, links[link], link, parts[k:], name)
    _fail(arm, name, "no such parameter")


def _coefficient(c: dict, key: str):
    default = {"cd": 1.2, "ca": 1.0, "cf": 0.0}[key]
    v = c.get(key, default)
    return None if isinstance(v, str) else float(v)


def _get_link(arm, entry: dict, link: str, rest: list[str], name: str):
    key = rest[0]
    if rest == ["mass"]:
        return float(entry.get("mass", 0.0))
    if rest == ["volume"]:
        return own_volume(entry)[0]
    if key in ("com", "cob") and len(rest) == 2 and rest[1] in _XYZ:
        p = np.array(entry.get("com", [0, 0, 0]), float) if key == "com" else own_volume(entry)[1]
        return float(p[_XYZ.index(rest[1])])
    if key == "inertia" and len(rest) == 2 and rest[1] in _INERTIA:
        return float(_matrix(entry, "inertia")[_INERTIA[rest[1]]])
    if key in COEFFICIENTS and len(rest) == 1:
        vals = {_coefficient(c, key) for c in entry.get("cylinders", [])}
        return vals.pop() if len(vals) == 1 else None
    if key.startswith("cylinder") and len(rest) == 2 and rest[1] in COEFFICIENTS:
        return _coefficient(_nth(arm, name, entry.get("cylinders", []), key[len("cylinder"):], f"link {link!r}", "cylinder"), rest[1])
    if key.startswith("lumped") and len(rest) == 3 and rest[1] in LUMPED and rest[2] in AXES:
        body = _nth(arm, name, entry.get("lumped", []), key[len("lumped"):], f"link {link!r}", "lumped body")
        old = body.get(rest[1])
        if old is None:
            return 0.0
        axis = AXES.index(rest[2])
        return float(old[axis][axis] if isinstance(old[0], list) else old[axis])
    _fail(arm, name, f"link {link!r} has no parameter {'.'.join(rest)!r}")


__all__ = ["ParameterError", "with_parameters", "get_parameter", "document", "arm_from_document", "link_entries", "own_volume",
           "pin_derived"]
