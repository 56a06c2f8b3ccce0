"""Controlled simulation: :func:`simulate` runs a reference, a controller and the arm as the
plant entirely in the Rust core (no Python per step) and returns a :class:`SimulationResult`.

A run is described by the same fields as the model file's ``[simulation]`` table
(``docs/simulation.md``): pass them as keyword arguments, as a ``spec`` dict, or not at all
(the model file's own table is used). Units are SI, angles radians, torques N m at the joint.

    import hydroarm as ha
    arm = ha.load("lin2010")
    run = ha.simulate(arm)                                    # the model file's experiment
    run = ha.simulate(arm, reference=ha.simulation.Sine([0.5, 0.3, 0.5], 0.25),
                      controller=ha.simulation.PDFeedforward(model="dry"),
                      duration=5.0, dt=1e-3)
    run.tau, run.q - run.q_ref, run.terms["added_mass"]
"""

from __future__ import annotations

import copy
import csv
import dataclasses
import functools
import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from . import _core
from ._files import atomic_write

#: Names of the torque breakdown: the arm's parts, then the drives' rotor inertia and friction.
BREAKDOWN_NAMES: tuple[str, ...] = tuple(_core.BREAKDOWN_NAMES)

PerJoint = float | Sequence[float]


def _vec(x):
    return None if x is None else (float(x) if np.isscalar(x) else [float(v) for v in np.ravel(x)])


def _clean(d: dict) -> dict:
    return {k: v for k, v in d.items() if v is not None}


@dataclasses.dataclass
class Sine:
    """Per joint ``offset + amplitude sin(2π frequency t + phase)``; each field a number (all
    joints) or one per joint. Amplitude and offset in rad, frequency in Hz, phase in rad."""

    amplitude: PerJoint
    frequency: PerJoint
    phase: PerJoint | None = None
    offset: PerJoint | None = None

    def spec(self) -> dict:
        return _clean({"kind": "sine", "amplitude": _vec(self.amplitude), "frequency": _vec(self.frequency),
                       "phase": _vec(self.phase), "offset": _vec(self.offset)})


@dataclasses.dataclass
class Sines:
    """Sums of sines: ``terms[i]`` is a list of ``(amplitude, frequency, phase)`` for joint ``i``."""

    terms: Sequence[Sequence[tuple[float, float, float]]]
    offset: PerJoint | None = None

    def spec(self) -> dict:
        terms = [[{"amplitude": float(a), "frequency": float(f), "phase": float(p)} for a, f, p in ts] for ts in self.terms]
        return _clean({"kind": "sines", "terms": terms, "offset": _vec(self.offset)})


@dataclasses.dataclass
class Quintic:
    """A quintic move from ``start`` to ``goal`` (rad) during ``[t_start, t_start + move_time]``
    (s), at rest at both ends, held outside."""

    start: PerJoint
    goal: PerJoint
    move_time: float
    t_start: float = 0.0

    def spec(self) -> dict:
        return {"kind": "quintic", "start": _vec(self.start), "goal": _vec(self.goal),
                "move_time": float(self.move_time), "t_start": float(self.t_start)}


@dataclasses.dataclass
class Waypoints:
    """Joint positions ``q`` (K, n) at times ``t`` (K,), strictly increasing, through a
    cubic spline (C², zero velocity and acceleration at the first and last waypoint, held
    outside)."""

    t: Sequence[float]
    q: Sequence[Sequence[float]]

    def spec(self) -> dict:
        return {"kind": "waypoints", "t": _vec(self.t), "q": np.asarray(self.q, dtype=float).tolist()}

    @classmethod
    def from_csv(cls, path: str | os.PathLike, joint_names: Sequence[str]) -> Waypoints:
        """Read a CSV file with a header: a column ``t`` (s) and one column per joint, named
        as the joints (or ``q1``, ``q2``, ...). Raises ``ValueError`` with one line naming the
        file and the fault: a missing column, a bad number, times that do not increase."""
        path = Path(path)
        try:
            raw = path.read_bytes()
        except OSError as e:
            raise ValueError(f"{path}: cannot read ({e.strerror})") from None
        try:
            # UTF-8, with or without the byte-order mark a spreadsheet writes
            text = raw.decode("utf-8-sig")
        except UnicodeDecodeError as e:
            raise ValueError(f"{path}: not UTF-8 text (byte {e.start}); save the CSV as UTF-8") from None
        rows = [r for r in csv.reader(text.splitlines()) if r and any(c.strip() for c in r)]
        if not rows:
            raise ValueError(f"{path}: empty file (expected a header: t, {', '.join(joint_names)})")
        header = [c.strip() for c in rows[0]]
        cols = []
        for k, name in enumerate(["t", *joint_names]):
            alias = "t" if k == 0 else f"q{k}"
            if name in header:
                cols.append(header.index(name))
            elif alias in header:
                cols.append(header.index(alias))
            else:
                raise ValueError(f"{path}: missing column '{name}' (header: {', '.join(header)})")
        data = []
        for line, r in enumerate(rows[1:], start=2):
            try:
                data.append([float(r[c]) for c in cols])
            except (ValueError, IndexError):
                raise ValueError(f"{path}:{line}: expected {len(cols)} numbers in columns {', '.join(header[c] for c in cols)}") from None
        if len(data) < 2:
            raise ValueError(f"{path}: need at least 2 waypoints, got {len(data)}")
        a = np.array(data)
        if not np.all(np.isfinite(a)):
            line = int(np.argwhere(~np.isfinite(a))[0, 0]) + 2
            raise ValueError(f"{path}:{line}: not a finite number")
        bad = np.flatnonzero(np.diff(a[:, 0]) <= 0)
        if bad.size:
            k = int(bad[0]) + 1
            raise ValueError(f"{path}:{k + 2}: time must increase strictly (t = {a[k, 0]:g} after {a[k - 1, 0]:g})")
        return cls(a[:, 0], a[:, 1:])


@dataclasses.dataclass
class _Controller:
    kp: PerJoint | None = None
    kd: PerJoint | None = None
    model: str = "wet"
    rate: float | None = None
    bandwidth: float | None = None
    damping: float | None = None
    kind: str = dataclasses.field(default="", init=False)

    def spec(self) -> dict:
        return _clean({"kind": self.kind, "model": self.model, "kp": _vec(self.kp), "kd": _vec(self.kd),
                       "rate": self.rate, "bandwidth": self.bandwidth, "damping": self.damping})


@dataclasses.dataclass
class PDFeedforward(_Controller):
    """``τ = ID_model(q_r, q̇_r, q̈_r) + Kp e + Kd ė`` (the seed's controller). ``model``:
    ``"none"``, ``"dry"`` or ``"wet"``. Gains in N m/rad and N m s/rad; left out, each
    joint's loop is critically damped at ``bandwidth`` Hz (default 5) on its inertia.
    ``rate`` in Hz (default ``1/dt``)."""

    def __post_init__(self):
        self.kind = "pd_feedforward"


@dataclasses.dataclass
class ComputedTorque(_Controller):
    """``τ = ID_model(q, q̇, q̈_r + Kp e + Kd ė)``; gains in 1/s² and 1/s."""

    def __post_init__(self):
        self.kind = "computed_torque"


@dataclasses.dataclass
class PID(_Controller):
    """``τ = Kp e + Ki ∫e + Kd ė + G_model(q)`` (weight and buoyancy compensated)."""

    ki: PerJoint | None = None

    def __post_init__(self):
        self.kind = "pid"

    def spec(self) -> dict:
        return _clean({**super().spec(), "ki": _vec(self.ki)})


@dataclasses.dataclass
class Actuator:
    """The drives, at the joint side; each field a number (all joints) or one per joint:
    gear ratio, rotor inertia (kg m², motor side; the joint feels ``G² J_m``), viscous
    (N m s/rad) and Coulomb (N m) friction, the Coulomb smoothing velocity (rad/s), torque
    limit (N m) and speed limit (rad/s)."""

    gear_ratio: PerJoint | None = None
    rotor_inertia: PerJoint | None = None
    viscous: PerJoint | None = None
    coulomb: PerJoint | None = None
    coulomb_velocity: PerJoint | None = None
    torque_limit: PerJoint | None = None
    speed_limit: PerJoint | None = None

    def spec(self) -> dict:
        return _clean({f.name: _vec(getattr(self, f.name)) for f in dataclasses.fields(self)})


def _as_spec(x: Any, what: str) -> dict | None:
    if x is None or isinstance(x, dict):
        return x
    if isinstance(x, str):
        return {"kind": x}
    if hasattr(x, "spec"):
        return x.spec()
    raise ValueError(f"{what}: expected a dict, a name or a hydroarm.simulation object, got {type(x).__name__}")


def model_spec(arm) -> dict:
    """The ``[simulation]`` table of the arm's model file (``{}`` if it has none): a fresh
    copy, the caller's to change."""
    if not arm.source:
        return {}
    return copy.deepcopy(_simulation_table(arm.source, arm.file))


@functools.lru_cache(maxsize=32)
def _simulation_table(source: str, file: str | None) -> dict:
    """The ``[simulation]`` table of a model file's text, parsed once per text (the whole
    file's parse costs about a third of a millisecond, a tenth of a short run)."""
    from ._toml import loads

    return loads(source, file).get("simulation", {})


#: The vehicle's series in a CSV: field → its columns' axis names (``vehicle.pose.qw``).
VEHICLE_COLUMNS = {
    "pose": ("x", "y", "z", "qx", "qy", "qz", "qw"),
    "velocity": ("u", "v", "w", "p", "q", "r"),
    "error": ("x", "y", "z", "roll", "pitch", "yaw"),
    "demand": ("X", "Y", "Z", "K", "M", "N"),
    "delivered": ("X", "Y", "Z", "K", "M", "N"),
}


@dataclasses.dataclass
class SimulationResult:
    """A run, sampled at ``t`` (N,) s. ``q, qd, qdd`` (N, n) rad, rad/s, rad/s²; ``tau`` (N, n)
    N m: the drive torques (held, limited); ``q_ref, qd_ref, qdd_ref`` (N, n) the reference;
    ``terms``: name → (N, n), the breakdown of ``tau`` (:data:`BREAKDOWN_NAMES`; empty if
    not recorded); ``gains``: the gains used; ``period``: the controller's, s."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    q_ref: np.ndarray
    qd_ref: np.ndarray
    qdd_ref: np.ndarray
    terms: dict[str, np.ndarray]
    joint_names: list[str]
    gains: dict[str, np.ndarray] = dataclasses.field(default_factory=dict)
    period: float = float("nan")
    steps: int = 0
    rejected: int = 0
    #: each joint's type (``"revolute"``, ``"continuous"``, ``"prismatic"``), where known:
    #: a prismatic joint's ``tau`` is a force, N, and its ``q`` a length, m
    joint_types: list[str] | None = None
    #: on a floating model, the vehicle's series: ``mode`` (``"held"``, ``"station_keeping"``,
    #: ``"feedforward"``), ``pose`` (N, 7) ``[p; quaternion x y z w]`` in the world,
    #: ``velocity`` (N, 6) body-frame ``[v; ω]``, ``error`` (N, 6) the pose error in the
    #: vehicle frame, ``demand`` and ``delivered`` (N, 6) the wrench ``[force; moment]``
    #: asked of and given by the thrusters (held: the wrench that holds the vehicle),
    #: ``thrust`` (N, m) N, ``thruster_names``; ``None`` on a fixed base
    vehicle: dict | None = None
    #: the vehicle controller's gains (``kp``, ``kd``, ``ki``: six each, vehicle frame)
    vehicle_gains: dict | None = None

    @property
    def error(self) -> np.ndarray:
        """Tracking error ``q_ref - q`` (N, n), rad."""
        return self.q_ref - self.q

    def summary(self) -> dict[str, dict[str, float]]:
        """Per joint: peak and RMS torque (N m), peak and RMS tracking error (rad)."""
        out = {}
        for i, name in enumerate(self.joint_names):
            tau, e = self.tau[:, i], self.error[:, i]
            out[name] = {
                "tau_peak": float(np.abs(tau).max()),
                "tau_rms": float(np.sqrt(np.mean(tau**2))),
                "error_peak": float(np.abs(e).max()),
                "error_rms": float(np.sqrt(np.mean(e**2))),
            }
        return out

    def _columns(self) -> list[tuple[str, np.ndarray]]:
        cols = [("t", self.t)]
        for field in ("q", "qd", "qdd", "tau", "q_ref", "qd_ref", "qdd_ref"):
            a = getattr(self, field)
            cols += [(f"{field}.{j}", a[:, i]) for i, j in enumerate(self.joint_names)]
        for term, a in self.terms.items():
            cols += [(f"term.{term}.{j}", a[:, i]) for i, j in enumerate(self.joint_names)]
        if self.vehicle is not None:
            for field, axes in VEHICLE_COLUMNS.items():
                a = self.vehicle[field]
                cols += [(f"vehicle.{field}.{x}", a[:, k]) for k, x in enumerate(axes)]
            for k, name in enumerate(self.vehicle["thruster_names"]):
                cols.append((f"thrust.{name}", self.vehicle["thrust"][:, k]))
        return cols

    def to_csv(self, path: str | os.PathLike) -> None:
        """Write the time series as CSV (atomically): ``t``, then ``<field>.<joint>`` for
        q, qd, qdd, tau, q_ref, qd_ref, qdd_ref, then ``term.<name>.<joint>``, and on a
        floating model ``vehicle.<field>.<axis>`` (:data:`VEHICLE_COLUMNS`) and
        ``thrust.<thruster>``; full precision."""
        cols = self._columns()
        table = np.column_stack([c for _, c in cols])
        with atomic_write(path, "w", newline="", encoding="utf-8") as f:
            # (csv quotes a name with a comma or a quote in it)
            csv.writer(f, lineterminator="\n").writerow([n for n, _ in cols])
            np.savetxt(f, table, delimiter=",", fmt="%.17g")

    @classmethod
    def from_csv(cls, path: str | os.PathLike) -> SimulationResult:
        """Read a file written by :meth:`to_csv`."""
        path = Path(path)
        with open(path, newline="", encoding="utf-8-sig") as f:
            header = next(csv.reader([f.readline()]), [])
        data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
        if data.shape[1] != len(header) or header[0] != "t":
            raise ValueError(f"{path}: not a hydroarm simulation CSV (header and rows disagree)")
        joints = [h.split(".", 1)[1] for h in header if h.startswith("q.")]
        col = {h: data[:, k] for k, h in enumerate(header)}

        def block(prefix):
            missing = [f"{prefix}.{j}" for j in joints if f"{prefix}.{j}" not in col]
            if missing:
                raise ValueError(f"{path}: missing column '{missing[0]}'")
            return np.column_stack([col[f"{prefix}.{j}"] for j in joints])

        terms = {}
        for h in header:
            if h.startswith("term."):
                # term.<part>.<joint>: the part is a known name (a joint's name may hold dots)
                name = next((n for n in BREAKDOWN_NAMES if h.startswith(f"term.{n}.")), h[5:].rsplit(".", 1)[0])
                if name not in terms:
                    terms[name] = block(f"term.{name}")
        fields = {f: block(f) for f in ("q", "qd", "qdd", "tau", "q_ref", "qd_ref", "qdd_ref")}
        vehicle = None
        if "vehicle.pose.x" in col:
            vehicle = {"mode": None}
            for field, axes in VEHICLE_COLUMNS.items():
                missing = [x for x in axes if f"vehicle.{field}.{x}" not in col]
                if missing:
                    raise ValueError(f"{path}: missing column 'vehicle.{field}.{missing[0]}'")
                vehicle[field] = np.column_stack([col[f"vehicle.{field}.{x}"] for x in axes])
            names = [h[len("thrust."):] for h in header if h.startswith("thrust.")]
            vehicle["thruster_names"] = names
            vehicle["thrust"] = np.column_stack([col[f"thrust.{n}"] for n in names]) if names else np.zeros((len(col["t"]), 0))
        return cls(t=col["t"], terms=terms, joint_names=joints, vehicle=vehicle, **fields)


def simulate(
    arm,
    reference: Any = None,
    controller: Any = None,
    duration: float | None = None,
    dt: float | None = None,
    *,
    actuator: Any = None,
    integrator: str | None = None,
    rtol: float | None = None,
    atol: float | None = None,
    initial_q: Sequence[float] | None = None,
    initial_qd: Sequence[float] | None = None,
    record_terms: bool | None = None,
    vehicle: dict | str | None = None,
    spec: dict | None = None,
    progress: Callable[[float], None] | None = None,
) -> SimulationResult:
    """Simulate ``arm`` (the plant, in its own fluid) tracking ``reference`` under ``controller``.

    ``reference``: :class:`Sine`, :class:`Sines`, :class:`Quintic`, :class:`Waypoints` or a
    dict like ``[simulation.reference]``. ``controller``: :class:`PDFeedforward`,
    :class:`ComputedTorque`, :class:`PID`, a dict, or a kind name. ``duration`` and ``dt``
    in s (``dt`` is the sample interval and RK4 step). ``actuator``: :class:`Actuator` or a
    dict. ``integrator``: ``"rk4"`` or ``"dopri5"`` (with ``rtol``, ``atol``). The run
    starts on the reference unless ``initial_q``/``initial_qd`` are given.

    What is not given comes from ``spec`` (a ``[simulation]``-shaped dict), else from the
    arm's model file's ``[simulation]`` table, else the defaults of ``docs/simulation.md``.
    ``progress(fraction)`` is called about a hundred times during the run.

    Raises ``ValueError`` for bad inputs (naming the field) and ``hydroarm.SimulationError``
    if the state stops being finite (naming the time and the joint).
    """
    base = _spec(arm, spec, reference=reference, controller=controller, actuator=actuator, duration=duration, dt=dt,
                 integrator=integrator, rtol=rtol, atol=atol, initial_q=initial_q, initial_qd=initial_qd,
                 record_terms=record_terms, vehicle=vehicle)
    r = _core.simulate(arm, base, progress)
    return _result(arm, r)


def _result(arm, r: dict) -> SimulationResult:
    """A run's dict from the core as a :class:`SimulationResult`."""
    return SimulationResult(
        t=r["t"], q=r["q"], qd=r["qd"], qdd=r["qdd"], tau=r["tau"], q_ref=r["q_ref"], qd_ref=r["qd_ref"],
        qdd_ref=r["qdd_ref"], terms=dict(r["terms"]), joint_names=list(arm.joint_names), gains=dict(r["gains"]),
        period=float(r["period"]), steps=int(r["steps"]), rejected=int(r["rejected"]),
        joint_types=list(arm.joint_types), vehicle=dict(r["vehicle"]) if "vehicle" in r else None,
        vehicle_gains=dict(r["vehicle_gains"]) if "vehicle_gains" in r else None,
    )


def _spec(arm, spec: dict | None, *, reference=None, controller=None, actuator=None, duration=None, dt=None,
          integrator=None, rtol=None, atol=None, initial_q=None, initial_qd=None, record_terms=None,
          vehicle=None) -> dict:
    """The ``[simulation]``-shaped dict of a run: ``spec`` (else the arm's model file's
    table) with the arguments given laid over it."""
    base = dict(model_spec(arm) if spec is None else spec)
    over = {
        "reference": _as_spec(reference, "reference"),
        "controller": _as_spec(controller, "controller"),
        "actuator": _as_spec(actuator, "actuator"),
        "duration": None if duration is None else float(duration),
        "dt": None if dt is None else float(dt),
        "integrator": integrator,
        "rtol": rtol,
        "atol": atol,
        "initial_q": _vec(initial_q),
        "initial_qd": _vec(initial_qd),
        "record_terms": record_terms,
        "vehicle": {"mode": vehicle} if isinstance(vehicle, str) else vehicle,
    }
    if isinstance(controller, str) and isinstance(base.get("controller"), dict):
        # a kind name alone keeps the table's other controller settings that still apply
        kept = {k: v for k, v in base["controller"].items() if k in ("model", "rate", "bandwidth", "damping")}
        over["controller"] = {**kept, "kind": controller}
    base.update({k: v for k, v in over.items() if v is not None})
    if base.get("integrator", "rk4") == "rk4":
        base.pop("rtol", None)
        base.pop("atol", None)
    return base


#: The per-run figures :func:`simulate_batch` returns with ``summary=True``.
SUMMARY_NAMES: tuple[str, ...] = tuple(_core.SUMMARY_NAMES)

#: The keys of a variant that change the arm rather than the run.
_ARM_KEYS = ("arm", "fluid", "current", "payload")


def simulate_batch(arm, variants: Sequence[dict], *, summary: bool = True, spec: dict | None = None, **common):
    """Run many variants of one study at once, in parallel over the cores (the GIL released,
    no Python per run).

    Each variant is a dict of ``simulate``'s keyword arguments (``reference``, ``controller``,
    ``duration``, ``dt``, ``actuator``, ``integrator``, ``initial_q``, ``vehicle``, ...) laid
    over ``common`` (the same, for every run) and the arm's ``[simulation]`` table (or
    ``spec``), and of keys that change the arm: ``arm`` (another :class:`~hydroarm.Arm`),
    ``fluid`` (a :class:`~hydroarm.Fluid`, or ``None`` for air), ``current`` (three numbers,
    m/s, in the arm's fluid) and ``payload`` (``None``: without it).

    With ``summary`` (the default) only each run's figures come back, so that memory does not
    grow with the runs: a dict of :data:`SUMMARY_NAMES` → ``(runs, n)`` arrays — peak and RMS
    torque (N m), peak speed (rad/s), peak mechanical power (W), positive mechanical work (J),
    peak and RMS tracking error (rad) — plus ``joint_names``. Without it, a list of
    :class:`SimulationResult`, as ``simulate`` returns. A bad variant or a failed run raises,
    naming it (``run 3: ...``, counted from 0).
    """
    arms, specs = [], []
    for k, variant in enumerate(variants):
        if not isinstance(variant, dict):
            raise TypeError(f"simulate_batch: variant {k} is a {type(variant).__name__}, not a dict")
        v = dict(variant)
        a = v.pop("arm", arm)
        if "fluid" in v:
            a = a.with_fluid(v.pop("fluid"))
        if "current" in v:
            current = v.pop("current")
            if a.fluid is None:
                raise ValueError(f"run {k}: current: the arm is dry (give a fluid)")
            a = a.with_fluid(a.fluid.with_current(current))
        if "payload" in v:
            if v.pop("payload") is not None:
                raise ValueError(f"run {k}: payload: only None (without the payload) is taken")
            a = a.without_payload()
        kw = {**common, **v}
        unknown = sorted(set(kw) - set(_SPEC_KEYS))
        if unknown:
            raise ValueError(f"run {k}: unknown key {unknown[0]!r} (keys: {', '.join(_SPEC_KEYS + _ARM_KEYS)})")
        arms.append(a)
        specs.append(_spec(a, spec, **kw))
    out = _core.simulate_batch(arms, specs, summary)
    if summary:
        return {**{name: out[name] for name in SUMMARY_NAMES}, "joint_names": list(arm.joint_names)}
    return [_result(a, r) for a, r in zip(arms, out)]


_SPEC_KEYS = ("reference", "controller", "actuator", "duration", "dt", "integrator", "rtol", "atol", "initial_q",
              "initial_qd", "record_terms", "vehicle")


__all__ = [
    "BREAKDOWN_NAMES", "VEHICLE_COLUMNS", "Actuator", "ComputedTorque", "PDFeedforward", "PID", "Quintic", "SimulationResult",
    "Sine", "Sines", "Waypoints", "model_spec", "simulate", "simulate_batch", "SUMMARY_NAMES",
]
