"""``hydroarm info MODEL``: a readable report of a model.

The joints with their rows as the model file gives them (D-H ``a, alpha, d, theta`` or the
general ``origin, rpy, axis``), each link's mass, volume, weight, buoyancy and net load
(weight minus buoyancy, N, positive downward along gravity), its added mass against its
rigid mass, then the tool frame, the payload and the totals; on a floating base the vehicle
(its mass, volume, net buoyancy alone and with the arm, added mass diagonal in Fossen's order
and its thrusters' table). Numbers come from the core
(``Arm.links()``, ``Arm.payload()``, ``Arm.tool``); the rows are read from the model file's
text for display only. Nothing is written but stdout; warnings about the model go to stderr.
"""

from __future__ import annotations

from ._model import add_model_arguments, load_model

import math
import sys

import numpy as np


def add_arguments(parser) -> None:
    add_model_arguments(parser)


def _num(x: float, digits: int = 4) -> str:
    """A number in at most ``digits`` significant digits, without a trailing '-0'."""
    if x == 0 or abs(x) < 1e-15:
        return "0"
    return f"{x:.{digits}g}"


def _vec(v) -> str:
    return "[" + ", ".join(_num(float(x)) for x in v) + "]"


def _table(header: list[str], rows: list[list[str]], right: set[int] | None = None) -> str:
    """A plain text table; columns in ``right`` are right-aligned (numbers)."""
    right = set(range(1, len(header))) if right is None else right
    widths = [max(len(r[c]) for r in [header, *rows]) for c in range(len(header))]

    def line(cells):
        return "  ".join(cell.rjust(w) if c in right else cell.ljust(w) for c, (cell, w) in enumerate(zip(cells, widths))).rstrip()

    return "\n".join([line(header), "  ".join("-" * w for w in widths), *(line(r) for r in rows)])


def _angle_deg(table: dict, key: str) -> float:
    """An angle of a row in degrees, from ``key`` (rad) or ``key_deg``."""
    if f"{key}_deg" in table:
        return float(table[f"{key}_deg"])
    return math.degrees(float(table.get(key, 0.0)))


def _rows(arm, source: dict) -> str:
    """Every link's joint with its placement row, as the file gives them, in file order: the
    body number of a moving joint (fixed ones are merged and have none) and the link it
    hangs from."""
    convention = source.get("model", {}).get("convention", "mdh")
    entries, body = [], 0
    for k, row in enumerate(source.get("link", []), start=1):
        kind = row.get("joint", "revolute")
        name = row.get("name", f"link{k}")
        parent = row.get("parent", entries[-1][1] if entries else "base")
        body += kind != "fixed"
        entries.append(("–" if kind == "fixed" else str(body), name, kind, parent, row))
    # joints named apart from their links (a URDF's): show both names
    named = any("joint_name" in row for *_, row in entries)
    if named:
        entries = [(n, f"{row.get('joint_name', name)} → {name}", kind, parent, row) for n, name, kind, parent, row in entries]
    if convention == "general":
        header = ["#", "joint → link" if named else "joint", "type", "on", "origin (m)", "rpy (deg)", "axis"]
        rows = []
        for number, name, kind, parent, row in entries:
            rpy = row["rpy_deg"] if "rpy_deg" in row else [math.degrees(x) for x in row.get("rpy", [0.0, 0.0, 0.0])]
            axis = "–" if kind == "fixed" else _vec(row.get("axis", [0.0, 0.0, 1.0]))
            rows.append([number, name, kind, parent, _vec(row.get("origin", [0.0] * 3)), _vec(rpy), axis])
        return _table(header, rows, right=set())
    sub = "i-1" if convention == "mdh" else "i"
    header = ["#", "joint → link" if named else "joint", "type", "on", f"a_{sub} (m)", f"alpha_{sub} (deg)", "d_i (m)", "theta_i (deg)", "variable"]
    rows = []
    for number, name, kind, parent, row in entries:
        variable = {"fixed": "–", "prismatic": "d_i + q"}.get(kind, "theta_i + q")
        rows.append(
            [number, name, kind, parent, _num(float(row.get("a", 0.0))), _num(_angle_deg(row, "alpha")),
             _num(float(row.get("d", 0.0))), _num(_angle_deg(row, "theta")), variable]
        )
    return _table(header, rows, right={4, 5, 6, 7})


def _added_ratios(link: dict) -> tuple[float, float]:
    """Largest added-to-rigid ratios of a link: translational (largest eigenvalue of the
    linear block of M_A over the mass) and rotational (largest generalised eigenvalue of the
    angular blocks, both about the link origin)."""
    added = np.asarray(link["added_mass"])
    rigid = np.asarray(link["rigid_inertia"])
    linear = float(np.linalg.eigvalsh(added[3:, 3:]).max()) / link["mass"]
    angular = float(np.linalg.eigvals(np.linalg.solve(rigid[:3, :3], added[:3, :3])).real.max())
    return linear, angular


def _vehicle(arm, g: float, rho: float, links: np.ndarray, payload: dict | None) -> list[str]:
    """The vehicle of a floating base: its body (the ``[vehicle]`` table's and the links
    welded to it, ``Arm.vehicle()``), its weight and buoyancy alone and with the arm, its added
    mass diagonal (Fossen's order) and its thrusters."""
    v = arm.vehicle()
    weight, buoyancy = v["mass"] * g, rho * v["volume"] * g
    out = [f"Vehicle {v['name']!r} (the floating base; its frame: com, cob and thrusters in it; the links welded to it included)"]
    out.append(f"  mass {_num(v['mass'])} kg, com {_vec(v['com'])} m, volume {_num(v['volume'])} m³, cob {_vec(v['cob'])} m")

    def net(w: float, b: float) -> str:
        lift = b - w
        word = "buoyant" if lift > 0 else "heavy" if lift < 0 else "neutral"
        return f"net buoyancy {_num(lift)} N ({word})"

    out.append(f"  weight {_num(weight)} N, buoyancy {_num(buoyancy)} N: {net(weight, buoyancy)}")
    mass, volume = v["mass"] + links[0], v["volume"] + links[1]
    if payload is not None:
        mass, volume = mass + payload["mass"], volume + payload["volume"]
    whole = "with the arm and the payload" if payload is not None else "with the arm"
    out.append(f"  {whole}: mass {_num(mass)} kg, volume {_num(volume)} m³, weight {_num(mass * g)} N, "
               f"buoyancy {_num(rho * volume * g)} N: {net(mass * g, rho * volume * g)}")
    added = np.diag(np.asarray(v["added_mass"], dtype=float))
    if np.any(added):
        out.append(f"  added mass diagonal (Fossen's order u v w p q r, about the vehicle origin): "
                   f"{_vec(added[:3])} kg, {_vec(added[3:])} kg m² (the 6x6 M_A is in the mass matrix)")
    else:
        out.append("  added mass: none" + (" (dry)" if arm.fluid is None else ""))
    thrusters = v["thrusters"]
    if not thrusters:
        out.append("  thrusters: none (a demanded wrench is applied as it is)")
        return out
    rows = [[t["name"], _vec(t["at"]), _vec(t["direction"]), _num(t["min"]), _num(t["max"]), _num(t["time_constant"])]
            for t in thrusters]
    out += ["", f"Thrusters ({len(thrusters)}, vehicle frame)",
            _table(["thruster", "at (m)", "direction", "min (N)", "max (N)", "time constant (s)"], rows, right={3, 4, 5})]
    return out


def report(arm) -> str:
    """The text of ``hydroarm info`` for ``arm``."""
    from hydroarm._toml import document

    source = document(arm)
    g = float(np.linalg.norm(arm.gravity_vector))
    rho = arm.fluid.density if arm.fluid is not None else 0.0
    convention = source.get("model", {}).get("convention", "mdh")
    out = [f"model {arm.name!r} ({arm.file}): {arm.dof} joints, convention {convention!r}"]
    frame = "world frame" if arm.floating else "base frame"
    if arm.floating:
        out.append(f"floating base: the vehicle {arm.vehicle()['name']!r} is free in the world "
                   f"(q: position, quaternion x y z w, {arm.dof} joints: nq {arm.nq}; v: twist, joint rates: nv {arm.nv})")
    out.append(f"gravity {_vec(arm.gravity_vector)} m/s², {frame} (|g| = {_num(g)})")
    mount = np.asarray(arm.mount)
    if not np.allclose(mount, np.eye(4), atol=0):
        from hydroarm.urdf._convert import rpy_of

        rpy = [math.degrees(a) for a in rpy_of(mount[:3, :3])]
        out.append(f"base mounted in the world at {_vec(mount[:3, 3])} m, rpy {_vec(rpy)} deg "
                   f"(gravity and current given in the world, shown here in the base frame)")
    if arm.fluid is None:
        out.append("fluid: none (dry: no buoyancy, added mass or drag)")
    else:
        f = arm.fluid
        out.append(
            f"fluid: density {_num(f.density)} kg/m³, kinematic viscosity {_num(f.kinematic_viscosity)} m²/s, "
            f"current {_vec(f.current)} m/s ({frame})"
        )

    out += ["", "Joints", _rows(arm, source)]

    links = arm.links()
    header = ["#", "link", "mass (kg)", "com (m)", "volume (m³)", "cob (m)", "weight (N)", "buoyancy (N)", "net (N)",
              "M_A/m", "M_A/I"]
    rows, totals = [], np.zeros(4)
    for i, link in enumerate(links, start=1):
        weight, buoyancy = link["mass"] * g, rho * link["volume"] * g
        linear, angular = _added_ratios(link)
        totals += [link["mass"], link["volume"], weight, buoyancy]
        rows.append([str(i), link["name"], _num(link["mass"]), _vec(link["com"]), _num(link["volume"]), _vec(link["cob"]),
                     _num(weight), _num(buoyancy), _num(weight - buoyancy), _num(linear, 3), _num(angular, 3)])
    rows.append(["", "links", _num(totals[0]), "", _num(totals[1]), "", _num(totals[2]), _num(totals[3]),
                 _num(totals[2] - totals[3]), "", ""])
    payload = arm.payload()
    if payload is not None:
        pw, pb = payload["mass"] * g, rho * payload["volume"] * g
        rows.append(["", "payload", _num(payload["mass"]), _vec(payload["com"]), _num(payload["volume"]), _vec(payload["cob"]),
                     _num(pw), _num(pb), _num(pw - pb), "", ""])
        rows.append(["", "total", _num(totals[0] + payload["mass"]), "", _num(totals[1] + payload["volume"]), "",
                     _num(totals[2] + pw), _num(totals[3] + pb), _num(totals[2] + pw - totals[3] - pb), "", ""])
    out += ["", "Links (com, cob in the link frame; net = weight - buoyancy, along gravity)",
            _table(header, rows, right={2, 4, 6, 7, 8, 9, 10})]
    out.append("M_A/m: largest translational added mass over the link's mass; M_A/I: largest rotational "
               "added inertia over the link's, about its origin")

    frames = arm.frames()
    names = arm.link_names
    parents = arm.parents
    on = lambda b: "the base" if b < 0 else f"link {b + 1} {names[b]!r}"  # noqa: E731
    if parents != list(range(-1, arm.dof - 1)) or len(frames) > arm.dof + 1:
        out += ["", "Tree (bodies, fixed links merged into their parents)"]
        for i, p in enumerate(parents):
            out.append(f"  {i + 1} {names[i]!r} on {on(p)}")
        extra = [f for f in frames[arm.dof:] if f["name"] != "tool"]
        if extra:
            out.append("  frames: " + ", ".join(f"{f['name']!r} on {on(f['body'])}" for f in extra))

    tool_frame = next(f for f in frames if f["name"] == "tool")
    tool = np.asarray(arm.tool)
    out += ["", f"Tool frame (in the frame of {on(tool_frame['body'])})"]
    row = source.get("tool")
    if row is not None and convention != "general":
        out.append(f"  row: a {_num(float(row.get('a', 0.0)))} m, alpha {_num(_angle_deg(row, 'alpha'))} deg, "
                   f"d {_num(float(row.get('d', 0.0)))} m, theta {_num(_angle_deg(row, 'theta'))} deg")
    out.append(f"  origin {_vec(tool[:3, 3])} m")
    for r in range(3):
        out.append(("  rotation " if r == 0 else "           ") + _vec(tool[r, :3]))

    if arm.floating:
        out += ["", *_vehicle(arm, g, rho, totals, payload)]

    held = source.get("payload", {}).get("frame", "tool")
    out += ["", "Payload (at the tool frame)" if held == "tool" else f"Payload (at the {held!r} frame)"]
    if payload is None:
        out.append("  none")
    else:
        out.append(f"  mass {_num(payload['mass'])} kg, com {_vec(payload['com'])} m, volume {_num(payload['volume'])} m³, "
                   f"cob {_vec(payload['cob'])} m ({'tool' if held == 'tool' else repr(held)} frame)")
        inertia = np.asarray(payload["inertia"])
        if np.any(inertia):
            out.append(f"  inertia about its com, {'tool' if held == 'tool' else repr(held)} axes: rows {', '.join(_vec(r) for r in inertia)} kg m²")
        else:
            out.append("  a point mass (no inertia about its com)")
    sim = source.get("simulation")
    if sim is not None:
        reference = sim.get("reference", {}).get("kind", "none")
        controller = sim.get("controller", {})
        out += ["", "Simulation defaults (hydroarm simulate)"]
        out.append(f"  duration {_num(sim.get('duration', 10.0))} s, dt {_num(sim.get('dt', 1e-3))} s, "
                   f"integrator {sim.get('integrator', 'rk4')!r}, reference {reference!r}, controller "
                   f"{controller.get('kind', 'pd_feedforward')!r} with the {controller.get('model', 'wet')!r} model")
    from hydroarm import _core

    out += ["", f"Batches run states side by side in {_core.lane_kind()} on this CPU (the fastest width "
            "measured; HYDROARM_LANES=1|2|4|8|8avx2 overrides)"]
    if arm.warnings:
        out += ["", f"{len(arm.warnings)} warning(s) about this model, listed on stderr"]
    return "\n".join(out)


def run(args) -> int:
    import hydroarm as ha

    arm = load_model(args)
    print(report(arm), file=sys.stdout)
    return 0
