"""Figures of a simulation, for papers and design reviews: each joint's torque in air against
water (the seed's figures 6–8), the torque broken down by origin, and the tracking error.

Every function returns a matplotlib ``Figure``; :func:`save` writes it as PNG (300 dpi) and
SVG through :func:`hydroarm._files.atomic_savefig`. Matplotlib's non-interactive ``Agg``
backend is used when no backend was chosen.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from ._files import atomic_savefig

# Okabe & Ito's colour-blind-safe palette (and a brown for the ninth series)
PALETTE = ["#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#8C6D31", "#F0E442", "#000000"]
AIR, WATER = "#999999", "#0072B2"
#: One colour per breakdown part, the same in every figure.
PART_COLOURS = {
    "rigid_inertia": "#0072B2",
    "rigid_coriolis": "#56B4E9",
    "gravity": "#E69F00",
    "buoyancy": "#009E73",
    "added_mass": "#CC79A7",
    "drag": "#D55E00",
    "payload": "#8C6D31",
    "rotor_inertia": "#F0E442",
    "friction": "#000000",
}

STYLE = {
    "font.size": 9,
    "axes.titlesize": 9,
    "axes.labelsize": 9,
    "legend.fontsize": 8,
    "xtick.labelsize": 8,
    "ytick.labelsize": 8,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "axes.grid": True,
    "grid.color": "#dddddd",
    "grid.linewidth": 0.5,
    "lines.linewidth": 1.2,
    "savefig.bbox": "tight",
    "svg.fonttype": "none",
}

#: Legend labels of the breakdown parts.
PART_LABELS = {
    "rigid_inertia": "rigid inertia $M\\ddot q$",
    "rigid_coriolis": "rigid Coriolis/centrifugal",
    "gravity": "weight",
    "buoyancy": "buoyancy",
    "added_mass": "added mass",
    "drag": "drag",
    "payload": "payload",
    "rotor_inertia": "rotor inertia $G^2 J_m \\ddot q$",
    "friction": "drive friction",
}


def _plt():
    import matplotlib

    if "matplotlib.pyplot" not in __import__("sys").modules:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _figure(rows: int, height: float = 1.9, width: float = 6.5):
    plt = _plt()
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(rows, 1, figsize=(width, 0.6 + height * rows), sharex=True, squeeze=False)
    return fig, axes[:, 0]


def _style(fig):
    # rc_context only lasts while it is open: apply what matters to the finished axes
    for ax in fig.axes:
        ax.grid(True, color=STYLE["grid.color"], linewidth=STYLE["grid.linewidth"])
        ax.spines["top"].set_visible(False)
        ax.spines["right"].set_visible(False)
        ax.tick_params(labelsize=STYLE["xtick.labelsize"])
        ax.xaxis.label.set_size(STYLE["axes.labelsize"])
        ax.yaxis.label.set_size(STYLE["axes.labelsize"])
        ax.title.set_size(STYLE["axes.titlesize"])
    fig.align_ylabels()
    fig.tight_layout()
    return fig


def _every(t: np.ndarray, max_points: int = 2000) -> slice:
    """A stride that keeps at most about ``max_points`` samples of a series for drawing (the
    CSV keeps them all; a 1 kHz run has far more points than a figure can show)."""
    return slice(None, None, max(1, int(np.ceil(len(t) / max_points))))


def _title(name: str, i: int) -> str:
    return f"{name.replace('_', ' ').capitalize()} (joint {i + 1})"


def _effort_label(run, i: int) -> str:
    """The y label of joint ``i``'s drive effort: a torque, or a prismatic joint's force."""
    types = getattr(run, "joint_types", None)
    return "force (N)" if types is not None and types[i] == "prismatic" else "torque (N m)"


def torque_air_vs_water(air, water=None, joints: Sequence[int] | None = None, water_label: str = "sea water"):
    """Each joint's drive torque (N m) over time, in air (grey, dashed) and in water (blue;
    left out when ``water`` is None): one panel per joint, the seed's figures 6–8 side by side."""
    joints = list(range(len(air.joint_names))) if joints is None else list(joints)
    fig, axes = _figure(len(joints))
    a = _every(air.t)
    for ax, i in zip(axes, joints):
        ax.plot(air.t[a], air.tau[a, i], color=AIR, linestyle="--", label="air")
        if water is not None:
            w = _every(water.t)
            ax.plot(water.t[w], water.tau[w, i], color=WATER, label=water_label)
        ax.set_ylabel(_effort_label(air, i))
        ax.set_title(_title(air.joint_names[i], i), loc="left")
    axes[0].legend(loc="lower right", bbox_to_anchor=(1.0, 1.0), ncol=2, frameon=False)
    axes[-1].set_xlabel("time (s)")
    return _style(fig)


def torque_breakdown(run, joints: Sequence[int] | None = None, min_share: float = 0.005):
    """The drive torque of each joint split by origin, stacked: positive parts upwards from
    zero, negative ones downwards, their sum (the torque) as a black line. Parts whose peak is
    below ``min_share`` of the joint's peak torque are left out of the plot (not the sum)."""
    if not run.terms:
        raise ValueError("this run has no torque breakdown (record_terms was off)")
    joints = list(range(len(run.joint_names))) if joints is None else list(joints)
    fig, axes = _figure(len(joints))
    names = list(run.terms)
    colours = {n: PART_COLOURS.get(n, PALETTE[k % len(PALETTE)]) for k, n in enumerate(names)}
    shown = set()
    k = _every(run.t)
    t = run.t[k]
    for ax, i in zip(axes, joints):
        peak = max(np.abs(run.tau[:, i]).max(), 1e-300)
        up, down = np.zeros_like(t), np.zeros_like(t)
        for n in names:
            part = run.terms[n][k, i]
            if np.abs(part).max() < min_share * peak:
                continue
            pos, neg = np.clip(part, 0, None), np.clip(part, None, 0)
            ax.fill_between(t, up, up + pos, color=colours[n], linewidth=0, alpha=0.85,
                            label=PART_LABELS.get(n, n) if n not in shown else None)
            ax.fill_between(t, down, down + neg, color=colours[n], linewidth=0, alpha=0.85)
            up, down = up + pos, down + neg
            shown.add(n)
        ax.plot(t, run.tau[k, i], color="black", linewidth=1.0, label="total" if i == joints[0] else None)
        ax.set_ylabel(_effort_label(run, i))
        ax.set_title(_title(run.joint_names[i], i), loc="left")
    axes[-1].set_xlabel("time (s)")
    _style(fig)
    fig.legend(loc="lower center", ncol=4, frameon=False, bbox_to_anchor=(0.5, 1.0))
    return fig


def tracking_error(runs: Mapping[str, object], joints: Sequence[int] | None = None):
    """Tracking error ``q_ref - q`` of each joint over time, one line per run (label → result),
    in the unit that fits (rad, mrad or µrad)."""
    first = next(iter(runs.values()))
    joints = list(range(len(first.joint_names))) if joints is None else list(joints)
    peak = max(np.abs(r.error).max() for r in runs.values())
    scale, unit = (1.0, "rad") if peak >= 0.1 else (1e3, "mrad") if peak >= 1e-4 else (1e6, "µrad")
    fig, axes = _figure(len(joints), height=1.5)
    colours = {"air": AIR}
    for ax, i in zip(axes, joints):
        for k, (label, r) in enumerate(runs.items()):
            c = colours.get(label, PALETTE[k % len(PALETTE)])
            s = _every(r.t)
            ax.plot(r.t[s], scale * r.error[s, i], color=c, label=label, linestyle="--" if label == "air" else "-")
        ax.set_ylabel(f"error ({unit})")
        ax.set_title(_title(first.joint_names[i], i), loc="left")
    axes[0].legend(loc="lower right", bbox_to_anchor=(1.0, 1.0), ncol=len(runs), frameon=False)
    axes[-1].set_xlabel("time (s)")
    return _style(fig)


#: Colours and labels of the vehicle modes, the same in every figure.
MODE_COLOURS = {"held": AIR, "station_keeping": "#0072B2", "feedforward": "#D55E00"}
MODE_LABELS = {"held": "vehicle held", "station_keeping": "station keeping", "feedforward": "station keeping + arm feedforward"}


def _scaled(peak: float, units: Sequence[tuple[float, str]]) -> tuple[float, str]:
    """The first ``(scale, unit)`` at which ``peak`` reads at least 1 (the last otherwise)."""
    for scale, unit in units:
        if peak * scale >= 1.0:
            return scale, unit
    return units[-1]


def _legend_above(fig, ax):
    """One legend for the figure, above its panels, from ``ax``'s lines."""
    handles, labels = ax.get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=len(labels), frameon=False, bbox_to_anchor=(0.5, 1.0))
    return fig


def vehicle_motion(runs: Mapping[str, object]):
    """How far the arm pushes its vehicle: the vehicle's position error (x, y, z in its frame)
    and attitude error (roll, pitch, yaw) over time, one line per mode (``held`` is left out:
    it does not move), in the units that fit (mm or µm; deg or mdeg)."""
    free = {m: r for m, r in runs.items() if m != "held"}
    if not free:
        raise ValueError("no run with a free vehicle")
    ep = max(np.abs(r.vehicle["error"][:, :3]).max() for r in free.values())
    ea = max(np.abs(r.vehicle["error"][:, 3:]).max() for r in free.values())
    ps, pu = _scaled(ep, [(1e3, "mm"), (1e6, "µm")])
    as_, au = _scaled(np.degrees(ea), [(1.0, "deg"), (1e3, "mdeg")])
    fig, axes = _figure(6, height=1.1)
    names = ["surge x", "sway y", "heave z", "roll", "pitch", "yaw"]
    for k, ax in enumerate(axes):
        for m, r in free.items():
            e = r.vehicle["error"][:, k]
            y = ps * e if k < 3 else as_ * np.degrees(e)
            s = _every(r.t)
            ax.plot(r.t[s], y[s], color=MODE_COLOURS.get(m, PALETTE[k]), label=MODE_LABELS.get(m, m))
        ax.set_ylabel(f"({pu})" if k < 3 else f"({au})")
        ax.set_title(f"Vehicle {names[k]} error", loc="left")
    axes[-1].set_xlabel("time (s)")
    return _legend_above(_style(fig), axes[0])


def thrust(runs: Mapping[str, object]):
    """Each thruster's thrust (N) over time, one panel per thruster, one line per free mode;
    and, for the held vehicle, the force and moment the mounting must give (what thrusters
    would), in a last panel."""
    free = {m: r for m, r in runs.items() if m != "held"}
    names = next(iter(free.values())).vehicle["thruster_names"] if free else []
    fig, axes = _figure(len(names) + 1, height=1.0)
    for ax, k in zip(axes, range(len(names))):
        for m, r in free.items():
            s = _every(r.t)
            ax.plot(r.t[s], r.vehicle["thrust"][s, k], color=MODE_COLOURS.get(m, PALETTE[k % 9]), label=MODE_LABELS.get(m, m))
        ax.set_ylabel("(N)")
        ax.set_title(f"Thrust, {names[k]}", loc="left")
    ax = axes[-1]
    for m, r in runs.items():
        s = _every(r.t)
        f = np.linalg.norm(r.vehicle["demand"][:, :3], axis=1)
        ax.plot(r.t[s], f[s], color=MODE_COLOURS.get(m, "black"), label=MODE_LABELS.get(m, m), linestyle="--" if m == "held" else "-")
    ax.set_ylabel("(N)")
    ax.set_title("Force demanded of the thrusters |F| (held: the force that holds the vehicle)", loc="left")
    axes[-1].set_xlabel("time (s)")
    return _legend_above(_style(fig), axes[-1])


def torque_by_mode(runs: Mapping[str, object], joints: Sequence[int] | None = None):
    """Each joint's drive torque over time with the vehicle held, free under station keeping,
    and with the arm's feedforward: one panel per joint, one line per mode."""
    first = next(iter(runs.values()))
    joints = list(range(len(first.joint_names))) if joints is None else list(joints)
    fig, axes = _figure(len(joints))
    for ax, i in zip(axes, joints):
        for m, r in runs.items():
            s = _every(r.t)
            ax.plot(r.t[s], r.tau[s, i], color=MODE_COLOURS.get(m, "black"), label=MODE_LABELS.get(m, m),
                    linestyle="--" if m == "held" else "-")
        ax.set_ylabel(_effort_label(first, i))
        ax.set_title(_title(first.joint_names[i], i), loc="left")
    axes[-1].set_xlabel("time (s)")
    return _legend_above(_style(fig), axes[-1])


def identified_torque(fit):
    """Each joint's measured torque (grey) against the identified model's prediction (blue)
    along the log: :func:`hydroarm.identify`'s result."""
    n = len(fit.joint_names)
    fig, axes = _figure(n)
    a = _every(fit.t)
    for i, ax in enumerate(axes):
        ax.plot(fit.t[a], fit.measured[a, i], color=AIR, linewidth=0.8, label="measured")
        ax.plot(fit.t[a], fit.predicted[a, i], color=WATER, label="identified model")
        ax.set_ylabel("torque (N m)")
        ax.set_title(_title(fit.joint_names[i], i), loc="left")
    axes[0].legend(loc="lower right", bbox_to_anchor=(1.0, 1.0), ncol=2, frameon=False)
    axes[-1].set_xlabel("time (s)")
    return _style(fig)


def identification_residuals(fit):
    """Each joint's residual (measured minus predicted torque) over time, with its ±1σ band."""
    n = len(fit.joint_names)
    fig, axes = _figure(n, height=1.5)
    a = _every(fit.t)
    r = fit.residuals
    for i, ax in enumerate(axes):
        ax.plot(fit.t[a], r[a, i], color=WATER, linewidth=0.6)
        s = float(fit.sigma[i])
        ax.axhspan(-s, s, color=AIR, alpha=0.15, linewidth=0)
        ax.set_ylabel("residual (N m)")
        ax.set_title(f"{_title(fit.joint_names[i], i)}: σ = {s:.3g} N m", loc="left")
    axes[-1].set_xlabel("time (s)")
    return _style(fig)


def save(fig, path: str | os.PathLike, formats: Sequence[str] = ("png", "svg")) -> list[Path]:
    """Write ``fig`` as ``path`` with each suffix in ``formats`` (atomically), close it, and
    return the paths written."""
    plt = _plt()
    path = Path(path)
    out = []
    for fmt in formats:
        p = path.with_suffix(f".{fmt}")
        atomic_savefig(fig, p, dpi=300 if fmt == "png" else None, bbox_inches="tight")
        out.append(p)
    plt.close(fig)
    return out
