"""A self-contained HTML page that draws an arm at a configuration: ``hydroarm view``.

:func:`page` returns the page: every named frame as a small RGB triad, each link's wet
geometry (its strip-theory cylinders, and its lumped bodies as ellipsoid glyphs), the
centres of mass and of buoyancy, and the links as segments from each body's frame to its
children's. Everything is computed here in the base frame (on a floating base in the
world, the vehicle at its pose with its own body drawn on the base); the page's own script
(``page.html`` beside this file, inline, no external files) only projects and paints it on
a 2D canvas (orthographic; drag to rotate, wheel to zoom). ``docs/view.md`` says how to
read it.

The ``<body>`` reports what the page holds (``data-bodies``, ``data-frames``,
``data-cylinders``, ``data-lumped``, ``data-com``, ``data-cob``); once the first picture
is painted the script sets ``data-drawn="true"``, ``data-drawn-*`` with the counts it drew
and ``window.hydroarmDrawn = true``.

:func:`animation` is the same page for a run (``hydroarm simulate --html``): a sequence of
scenes, each computed here like :func:`scene` (its configuration-free part, :func:`_static`,
once; the posed part, :func:`_posed`, per picture), with play/pause, a time slider, a speed
selector and a run selector, beside trusted extra HTML (the torque plots, inline SVG from
:func:`inline_svg`). The controls show only when there is more than one picture.
"""

from __future__ import annotations

import html
import json
import math
import re
from importlib import resources

import numpy as np

__all__ = ["animation", "inline_svg", "page", "scene"]


def _configuration(arm, q) -> np.ndarray:
    """``q`` checked, as ``arm.nq`` values (on a floating base ``arm.dof`` joint values alone
    put the vehicle at the world origin, level); None: the neutral configuration."""
    from .._state import full_q, neutral_q

    if q is None:
        return neutral_q(arm)
    q = full_q(arm, q)
    if not np.all(np.isfinite(q)):
        raise ValueError("q: every joint value must be finite")
    return q


def _point(T: np.ndarray, p) -> list[float]:
    return [float(x) for x in T[:3, :3] @ np.asarray(p, dtype=float) + T[:3, 3]]


def _lumped_axes(lump: dict, volume: float) -> list[float]:
    """Semi-axes (m) of the glyph of a lumped body: an ellipsoid of ``volume``, its axis
    along each of its own x, y, z inversely proportional to its quadratic drag along that
    axis (drag goes with the area across it), else to its added mass, else a sphere; the
    longest axis at most 4 times the shortest (a glyph, not a shape)."""
    drag = np.abs(np.asarray(lump["quadratic_damping"], dtype=float)[:3])
    added = np.abs(np.diag(np.asarray(lump["added_mass"], dtype=float))[:3])
    weights = drag if np.all(drag > 0) else added if np.all(added > 0) else np.ones(3)
    logs = -np.log(weights)
    logs = np.clip(logs - np.mean(logs), -math.log(2), math.log(2))
    ratios = np.exp(logs - np.mean(logs))  # product 1: the volume is kept
    radius = (3 * volume / (4 * math.pi)) ** (1 / 3)
    return [float(radius * r) for r in ratios]


def _payload_frame(arm) -> str:
    from .._toml import document

    source = document(arm)
    frame = source.get("payload", {}).get("frame", "tool")
    return frame if frame in arm.frame_names else "tool"


def _static(arm) -> dict:
    """The part of a scene that does not depend on the configuration, computed once: the
    named frames, the links' wet geometry and centres in their own frames, the payload,
    the glyphs' volumes and semi-axes, up."""
    names = arm.link_names
    frames = [{"name": f["name"], "body": int(f["body"])} for f in arm.frames()]
    rho = arm.fluid.density if arm.fluid is not None else 1000.0
    links = []
    for link in arm.links():
        links.append(_wet_link(link, rho))
    vehicle = None
    if arm.floating:
        # the vehicle: its own body with the links welded to it (drawn on the base, body -1)
        from ..export import vehicle_body

        body = vehicle_body(arm)
        name = arm.vehicle()["name"]
        vehicle = _wet_link({"name": name, "mass": body["mass"], "com": body["com"].tolist(), "volume": body["volume"],
                             "cob": body["cob"].tolist(), "cylinders": body["cylinders"], "lumped": body["lumped_bodies"]}, rho)
    payload = arm.payload()
    g = np.asarray(arm.gravity_vector, dtype=float)
    up = (-g / np.linalg.norm(g)).tolist() if np.linalg.norm(g) > 0 else [0.0, 0.0, 1.0]
    return {
        "names": names,
        "frames": frames,
        "links": links,
        "vehicle": vehicle,
        "payload": payload,
        "payload_frame": _payload_frame(arm) if payload is not None else None,
        "up": up,
        "units": [_UNITS.get(kind, "rad") for kind in arm.joint_types],
    }


def _wet_link(link: dict, rho: float) -> dict:
    """A link's drawing in its own frame: its cylinders, its lumped bodies' glyphs, its centres."""
    free = float(link["volume"])
    cylinders = []
    for c in link["cylinders"]:
        a, b = np.asarray(c["from"], dtype=float), np.asarray(c["to"], dtype=float)
        r = 0.5 * float(c["diameter"])
        cylinders.append((a, b, r))
        free -= math.pi * r * r * float(np.linalg.norm(b - a))
    lumps = link["lumped"]
    weights = [float(np.trace(np.asarray(m["added_mass"])[:3, :3])) for m in lumps]
    total = sum(weights)
    lumped = []
    for m, w in zip(lumps, weights):
        share = w / total if total > 0 else 1.0 / len(lumps)
        volume = max(free, 0.0) * share
        if volume <= 1e-12:
            volume = 2.0 * w / 3.0 / rho  # a sphere's added mass is half the water it displaces
        axes = _lumped_axes(m, volume) if volume > 1e-12 else None
        lumped.append((np.asarray(m["placement"], dtype=float), axes))
    return {
        "name": link["name"], "cylinders": cylinders, "lumped": lumped,
        "com": link["com"] if link["mass"] > 0 else None,
        "cob": link["cob"] if link["volume"] > 0 else None,
    }


_UNITS = {"prismatic": "m"}


def _posed(arm, static: dict, q: np.ndarray) -> dict:
    """The scene at ``q`` (checked): :func:`scene`'s dict, from :func:`_static`'s part."""
    from .._state import base_pose

    names = static["names"]
    pose = {f["name"]: np.asarray(arm.frame_pose(q, f["name"])) for f in static["frames"]}
    for name in names:
        if name not in pose:
            pose[name] = np.asarray(arm.frame_pose(q, name))
    base = base_pose(arm, q)  # the vehicle's pose in the world on a floating base, else the identity
    origin = lambda body: [float(x) for x in (base if body < 0 else pose[names[body]])[:3, 3]]  # noqa: E731

    out_frames = [
        {
            "name": f["name"],
            "body": f["body"],
            "on": "base" if f["body"] < 0 else names[f["body"]],
            "o": [float(x) for x in pose[f["name"]][:3, 3]],
            "axes": [[float(x) for x in pose[f["name"]][:3, k]] for k in range(3)],
        }
        for f in static["frames"]
    ]
    segments = []
    for i, parent in enumerate(arm.parents):
        segments.append({"kind": "link", "a": origin(parent), "b": origin(i), "name": f"{names[i]} on {'the base' if parent < 0 else names[parent]}"})
    for f in out_frames:
        own = f["body"] >= 0 and names[f["body"]] == f["name"]
        if not own and float(np.linalg.norm(np.subtract(f["o"], origin(f["body"])))) > 1e-9:
            segments.append({"kind": "fixed", "a": origin(f["body"]), "b": f["o"], "name": f["name"]})

    cylinders, lumped, com, cob = [], [], [], []
    drawn = list(enumerate(static["links"]))
    if static.get("vehicle") is not None:
        drawn.append((-1, static["vehicle"]))
    for i, link in drawn:
        T = base if i < 0 else pose[names[i]]
        for a, b, r in link["cylinders"]:
            cylinders.append({"body": i, "name": link["name"], "a": _point(T, a), "b": _point(T, b), "r": r})
        for placement, axes in link["lumped"]:
            P = T @ placement
            entry = {"body": i, "name": link["name"], "c": [float(x) for x in P[:3, 3]]}
            if axes is not None:
                entry["axes"] = [[float(x) * axes[k] for x in P[:3, k]] for k in range(3)]
            else:
                entry["marker"] = True
            lumped.append(entry)
        if link["com"] is not None:
            com.append({"name": f"com of {link['name']}", "p": _point(T, link["com"])})
        if link["cob"] is not None:
            cob.append({"name": f"cob of {link['name']}", "p": _point(T, link["cob"])})
    payload = static["payload"]
    if payload is not None:
        T = np.asarray(arm.frame_pose(q, static["payload_frame"]))
        if payload["mass"] > 0:
            com.append({"name": "com of the payload", "p": _point(T, payload["com"])})
        if payload["volume"] > 0:
            cob.append({"name": "cob of the payload", "p": _point(T, payload["cob"])})

    return {
        "name": arm.name,
        "file": arm.file,
        "q": [float(x) for x in q],
        "caption": _caption(arm, static["units"], q),
        "bodies": len(names),
        "up": static["up"],
        "frames": out_frames,
        "segments": segments,
        "cylinders": cylinders,
        "lumped": lumped,
        "com": com,
        "cob": cob,
    }


def _values(joint_names, units, q) -> str:
    return ", ".join(f"{name} = {x:.4g} {unit}" for name, unit, x in zip(joint_names, units, q))


def _caption(arm, units, q) -> str:
    """``q = (joint = value unit, ...)``; on a floating base the vehicle's pose first."""
    joints = f"q = ({_values(arm.joint_names, units, q[arm.nq - arm.dof:])})"
    if not arm.floating:
        return joints
    p = ", ".join(f"{x:.4g}" for x in q[:3])
    quat = ", ".join(f"{x:.4g}" for x in q[3:7])
    return f"{arm.vehicle()['name']} at ({p}) m, quaternion (x, y, z, w) ({quat}); {joints}"


def scene(arm, q=None) -> dict:
    """What :func:`page` draws, in the base frame (m): ``frames`` (name, body, origin and
    unit axes), ``segments`` (``link`` from a body's frame to a child's, ``fixed`` from a
    body's frame to another frame on it), ``cylinders`` (ends and radius), ``lumped``
    (centre and semi-axes as vectors; ``marker`` when it has no volume to show), ``com``
    and ``cob`` (label and point), ``up`` (against gravity) and the ``caption``."""
    return _posed(arm, _static(arm), _configuration(arm, q))


def _script_json(data) -> str:
    """JSON safe inside a ``<script>`` element (no ``</script>``, no ``<!--``)."""
    text = json.dumps(data, separators=(",", ":"), allow_nan=False)
    return text.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")


def _render(arm, data: dict, attrs: dict, title: str, caption: str, extra_html: str = "") -> str:
    counts = {
        "bodies": data["bodies"],
        "frames": len(data["frames"]),
        "cylinders": len(data["cylinders"]),
        "lumped": len(data["lumped"]),
        "com": len(data["com"]),
        "cob": len(data["cob"]),
        **attrs,
    }
    body = f'data-model="{html.escape(arm.name)}" ' + " ".join(f'data-{k}="{html.escape(str(v))}"' for k, v in counts.items())
    template = resources.files(__name__).joinpath("page.html").read_text(encoding="utf-8")
    if arm.floating:
        # a vehicle's page is drawn in the world (the vehicle at its pose), not its base frame
        template = template.replace("of the base frame", "of the world frame")
    replacements = {
        "{{TITLE}}": html.escape(title),
        "{{BODY_ATTRS}}": body,
        "{{NAME}}": html.escape(arm.name),
        "{{FILE}}": html.escape(arm.file),
        "{{CAPTION}}": html.escape(caption),
        "{{DATA}}": _script_json(data),
        "{{EXTRA}}": f'<aside id="extra">\n{extra_html}\n</aside>' if extra_html else "",
    }
    # one pass, so that a name holding "{{...}}" is never itself replaced
    return re.sub(r"\{\{[A-Z_]+\}\}", lambda m: replacements.get(m.group(0), m.group(0)), template)


def page(arm, q=None) -> str:
    """The self-contained HTML page drawing ``arm`` at ``q`` (default zeros; radians for
    revolute joints, metres for prismatic ones). Raises ``ValueError`` for a ``q`` of the
    wrong length or with a non-finite value."""
    s = scene(arm, q)
    return _render(arm, s, {}, f"{arm.name}: hydroarm view", f"at {s['caption']}")


#: At most this many pictures per second of simulated time, and this many in all.
FRAMES_PER_SECOND = 25
MAX_FRAMES = 600


def _frame_indices(t: np.ndarray) -> np.ndarray:
    """The samples shown: evenly spread in time, at most :data:`FRAMES_PER_SECOND` per
    simulated second and :data:`MAX_FRAMES` in all, the first and last always kept."""
    span = float(t[-1] - t[0])
    n = min(len(t), MAX_FRAMES, int(math.floor(span * FRAMES_PER_SECOND + 1e-9)) + 1)
    if n <= 1:
        return np.array([0])
    targets = np.linspace(t[0], t[-1], n)
    right = np.clip(np.searchsorted(t, targets), 1, len(t) - 1)
    nearest = np.where(np.abs(t[right - 1] - targets) <= np.abs(t[right] - targets), right - 1, right)
    return np.unique(nearest)


def _round(values, digits: int) -> list[float]:
    return [round(float(v), digits) + 0.0 for v in values]  # + 0.0: no "-0.0"


def _coordinates(s: dict) -> list[float]:
    """Every point and vector of a scene, flat, in the order the page's ``apply`` reads them:
    frames (origin, x, y, z axes), segments (a, b), cylinders (a, b), lumped bodies (centre,
    then the semi-axes where it has them), centres of mass, centres of buoyancy; to 1e-5 m."""
    out = []
    for f in s["frames"]:
        out += f["o"] + f["axes"][0] + f["axes"][1] + f["axes"][2]
    for g in s["segments"]:
        out += g["a"] + g["b"]
    for c in s["cylinders"]:
        out += c["a"] + c["b"]
    for m in s["lumped"]:
        out += m["c"]
        if "axes" in m:
            out += m["axes"][0] + m["axes"][1] + m["axes"][2]
    for m in s["com"] + s["cob"]:
        out += m["p"]
    return _round(out, 5)


def animation(arm, t, q_series, extra_html: str = "", title: str | None = None) -> str:
    """The :func:`page` of a run: the arm moving through ``q_series`` at the times ``t``
    (N,) s, with play/pause, a time slider and a speed selector, playing at real time.

    ``q_series`` is an (N, nq) array (on a floating base also (N, dof), the joints alone: the
    vehicle held at its neutral pose), or a mapping label → such an array for several runs
    of the same times (the air and the water run): the page then has a selector between
    them. The run is subsampled to at most 25 pictures per simulated second and 600 in all
    (:func:`_frame_indices`), each computed here in the base frame as :func:`scene` gives it.
    ``extra_html`` (trusted HTML: the torque plots as inline SVG, :func:`inline_svg`) goes
    beside the drawing. The ``<body>`` also reports ``data-frames-animated`` (the pictures)
    and ``data-runs``; the script sets ``data-playing``, ``data-time`` (s),
    ``data-frame`` and ``data-run`` as it goes."""
    from .._state import neutral_q

    t = np.asarray(t, dtype=float).reshape(-1)
    if t.size == 0 or not np.all(np.isfinite(t)) or np.any(np.diff(t) < 0):
        raise ValueError("t: expected finite times in increasing order")
    runs = dict(q_series) if hasattr(q_series, "items") else {"": q_series}
    if not runs:
        raise ValueError("q_series: no run given")
    series = {}
    for label, q in runs.items():
        q = np.asarray(q, dtype=float)
        if q.ndim == 1 and arm.nq == 1:
            q = q.reshape(-1, 1)
        if arm.floating and q.shape == (t.size, arm.dof):
            # the joints alone: the vehicle at its neutral pose (held still at the origin)
            q = np.column_stack([np.tile(neutral_q(arm)[:7], (t.size, 1)), q])
        if q.shape != (t.size, arm.nq):
            raise ValueError(f"q_series{f'[{label!r}]' if label else ''}: expected shape ({t.size}, {arm.nq}), got {q.shape}")
        if not np.all(np.isfinite(q)):
            raise ValueError("q_series: every joint value must be finite")
        series[str(label)] = q
    keep = _frame_indices(t)
    static = _static(arm)
    first, anim_runs = None, []
    for label, q in series.items():
        coordinates = []
        for k in keep:
            s = _posed(arm, static, q[k])
            first = first or s
            coordinates.append(_coordinates(s))
        # the joints' values for the caption (on a floating base the vehicle's pose is drawn)
        joints = q[:, arm.nq - arm.dof:]
        anim_runs.append({"label": label, "q": [_round(joints[k], 6) for k in keep], "x": coordinates})
    times = _round(t[keep], 6)
    data = dict(first)
    data["animation"] = {"t": times, "joints": list(arm.joint_names), "units": static["units"], "runs": anim_runs}
    label = anim_runs[0]["label"]
    caption = f"{'in ' + label + ' ' if label else ''}at t = {times[0]:.3f} s: {first['caption']}"
    attrs = {
        "frames-animated": len(keep),
        "runs": len(anim_runs),
        "duration": f"{times[-1] - times[0]:g}",
        "time": f"{times[0]:g}",
        "playing": "false",
    }
    return _render(arm, data, attrs, title or f"{arm.name}: hydroarm simulate", caption, extra_html)


def inline_svg(fig, id_prefix: str, cursor: bool = False) -> str:
    """``fig`` as SVG text to inline in an HTML page: rendered by matplotlib
    (``fig.savefig(..., format="svg")``), without the XML prolog, the DOCTYPE, the
    namespace declarations (HTML does not need them) and the metadata, so that it names no
    http(s) address; every ``id`` and reference to one prefixed with ``id_prefix`` so that
    several figures in one page do not share ids; path coordinates to 0.01 pt.

    With ``cursor``, each axes gets a time cursor that :func:`animation`'s page moves with
    the picture shown: two vertical lines, hidden, at the ends of its x range (ids ending
    ``cursor-<axes>-a`` and ``-b``; the ranges in the ``<svg>``'s ``data-cursor-xlims``),
    drawn for this rendering only — the x limits are kept and the lines removed after, so
    the figure saves as before. The figure is left open."""
    import io

    added, xlims, autoscale = [], [], [ax.get_autoscalex_on() for ax in fig.axes]
    if cursor:
        for k, ax in enumerate(fig.axes):
            lo, hi = ax.get_xlim()
            ax.set_xlim(lo, hi)  # the lines must not move the limits
            xlims.append([float(lo), float(hi)])
            for side, x in (("a", lo), ("b", hi)):
                added.append(ax.axvline(x, color="#d62728", linewidth=1.0, alpha=0.0, gid=f"cursor-{k}-{side}", zorder=5))
    try:
        buffer = io.StringIO()
        fig.savefig(buffer, format="svg", bbox_inches="tight", metadata={"Creator": None, "Date": None, "Format": None, "Type": None})
    finally:
        for line in added:
            line.remove()
        for ax, auto in zip(fig.axes, autoscale):
            ax.set_autoscalex_on(auto)
    text = buffer.getvalue()
    text = text[text.index("<svg"):]
    head_end = text.index(">")
    head = re.sub(r'\s+xmlns(:\w+)?="[^"]*"', "", text[:head_end])
    if xlims:
        head += f' data-cursor-xlims="{html.escape(json.dumps(xlims))}"'
    text = head + text[head_end:]
    text = re.sub(r'\bid="([^"]+)"', lambda m: f'id="{id_prefix}-{m.group(1)}"', text)
    text = re.sub(r'\bhref="#([^"]+)"', lambda m: f'href="#{id_prefix}-{m.group(1)}"', text)
    text = re.sub(r"url\(#([^)]+)\)", lambda m: f"url(#{id_prefix}-{m.group(1)})", text)
    # paths to 0.01 pt and on one line: a third smaller, the same to the eye
    text = re.sub(r'\bd="([^"]*)"', lambda m: 'd="' + " ".join(re.sub(r"(\d\.\d\d)\d+", r"\1", m.group(1)).split()) + '"', text)
    return text.strip()
