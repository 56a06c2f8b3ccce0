"""Identification: fit the arm's inertial, hydrodynamic and drive parameters to a log of
measured motion and torque (``docs/identification.md``).

The joint torques are linear in most of the uncertain parameters of an underwater arm:

* each body's ten inertial parameters ``π_i = (m, m c, I_O)`` (:meth:`Arm.regressor`);
* its buoyancy, ``(V, V b)`` per link (``<link>.volume``, ``<link>.vx`` ``.vy`` ``.vz``);
* the cylinders' added-mass and drag coefficients ``Ca``, ``Cd``, ``Cf`` (given the measured
  motion, drag is ``Cd`` times a known function of it) and the lumped bodies' diagonal added
  mass and damping;
* the drives' viscous and Coulomb friction and rotor inertia.

So ``τ = τ₀(q, q̇, q̈) + A(q, q̇, q̈) θ`` with ``A``'s columns computed exactly by the engine,
and θ is fitted by weighted linear least squares on the identifiable combinations (the base
parameters, found by QR with column pivoting); the physically consistent fit is a nonlinear
least-squares problem (SciPy) on a log-Cholesky parametrisation of each body's
pseudo-inertia. :func:`design_excitation` designs a Fourier-series trajectory that makes
``A`` well conditioned.
"""

from __future__ import annotations

import csv
import dataclasses
import math
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .parameters import (
    AXES,
    COEFFICIENTS,
    ParameterError,
    arm_from_document,
    document,
    get_parameter,
    link_entries,
    own_volume,
    pin_derived,
)

#: The parameter groups ``identify`` takes by name (besides single parameter names).
GROUPS = ("inertial", "buoyancy", "added_mass", "drag", "friction", "rotor")

_INERTIAL_UNITS = ("kg", "kg m", "kg m", "kg m", "kg m²", "kg m²", "kg m²", "kg m²", "kg m²", "kg m²")


class IdentificationError(ValueError):
    """A log or a request the identification cannot use (one line: file, field, fault)."""


# ----------------------------------------------------------------------------- the log


@dataclasses.dataclass
class Log:
    """Measured motion and torque, sampled at ``t`` (N,) s: ``q`` (N, n) rad (m), optionally
    ``qd`` (rad/s) and ``qdd`` (rad/s²), and ``tau`` (N, n) N m (N) at the joints."""

    t: np.ndarray
    q: np.ndarray
    tau: np.ndarray
    qd: np.ndarray | None = None
    qdd: np.ndarray | None = None
    source: str = "<log>"

    @classmethod
    def from_csv(cls, path: str | os.PathLike, joint_names: Sequence[str], *, torque_constants=None) -> Log:
        """Read a log: a header row, then numbers. Columns ``t``, ``q.<joint>``, and either
        ``tau.<joint>`` or ``current.<joint>`` (A, with ``torque_constants``: N m/A at the
        joint, the motor's constant times the gear ratio and efficiency); ``qd.<joint>`` and
        ``qdd.<joint>`` are used where all are there. Other columns are ignored, so a
        ``hydroarm simulate`` CSV is a log."""
        from ._files import read_text

        path = Path(path)
        text = read_text(path, IdentificationError)
        rows = list(csv.reader(text.splitlines()))
        if not rows or not any(c.strip() for c in rows[0]):
            raise IdentificationError(f"{path}: the log is empty (expected a header row: t, q.<joint>, tau.<joint>)")
        header = [h.strip() for h in rows[0]]
        index = {h: k for k, h in enumerate(header)}
        if "t" not in index:
            raise IdentificationError(f"{path}:1: no column 't' (time, s)")
        missing = [f"q.{j}" for j in joint_names if f"q.{j}" not in index]
        if missing:
            raise IdentificationError(f"{path}:1: no column {missing[0]!r} (columns q.<joint> for {', '.join(joint_names)})")
        data = []
        for line, r in enumerate(rows[1:], start=2):
            if not r or not any(c.strip() for c in r):
                continue
            if len(r) != len(header):
                raise IdentificationError(f"{path}:{line}: {len(r)} values for {len(header)} columns")
            try:
                data.append([float(c) for c in r])
            except ValueError:
                bad = next(k for k, c in enumerate(r) if not _is_number(c))
                raise IdentificationError(f"{path}:{line}: column {header[bad]!r}: {r[bad].strip()!r} is not a number") from None
        if len(data) < 10:
            raise IdentificationError(f"{path}: {len(data)} samples; a log needs at least 10")
        a = np.array(data)
        bad = np.argwhere(~np.isfinite(a))
        if bad.size:
            i, k = bad[0]
            raise IdentificationError(f"{path}:{i + 2}: column {header[k]!r}: {a[i, k]} is not finite")

        def block(prefix, required=True):
            names = [f"{prefix}.{j}" for j in joint_names]
            missing = [n for n in names if n not in index]
            if missing:
                if required:
                    raise IdentificationError(f"{path}:1: no column {missing[0]!r} (columns {prefix}.<joint> for {', '.join(joint_names)})")
                return None
            return np.column_stack([a[:, index[n]] for n in names])

        q = block("q")
        tau = block("tau", required=False)
        if tau is None:
            current = block("current", required=False)
            if current is None:
                raise IdentificationError(f"{path}:1: no columns tau.<joint> (N m) or current.<joint> (A) for {', '.join(joint_names)}")
            if torque_constants is None:
                raise IdentificationError(f"{path}: the log gives motor currents: give the torque constants (N m/A at each joint)")
            kt = np.broadcast_to(np.asarray(torque_constants, float), (len(joint_names),))
            tau = current * kt
        return cls(t=a[:, index["t"]], q=q, tau=tau, qd=block("qd", False), qdd=block("qdd", False), source=str(path))

    @classmethod
    def of(cls, log, joint_names: Sequence[str], torque_constants=None) -> Log:
        """A :class:`Log` from a log, a :class:`~hydroarm.SimulationResult`, a dict with
        ``t, q, tau`` (and ``qd``, ``qdd``) or a CSV path (``torque_constants`` for a CSV of
        currents)."""
        if isinstance(log, Log):
            return log
        if isinstance(log, (str, os.PathLike)):
            return cls.from_csv(log, joint_names, torque_constants=torque_constants)
        get = log.get if isinstance(log, dict) else lambda k, d=None: getattr(log, k, d)
        try:
            t, q, tau = get("t"), get("q"), get("tau")
        except Exception:  # pragma: no cover - a foreign object
            t = q = tau = None
        if t is None or q is None or tau is None:
            raise IdentificationError("identify: the log needs t, q and tau (a dict, a SimulationResult or a CSV file)")
        opt = lambda k: None if get(k) is None else np.asarray(get(k), float)  # noqa: E731
        return cls(t=np.asarray(t, float), q=np.asarray(q, float), tau=np.asarray(tau, float), qd=opt("qd"), qdd=opt("qdd"))

    def check(self, n: int) -> None:
        N = self.t.shape[0] if self.t.ndim == 1 else -1
        if N < 10:
            raise IdentificationError(f"{self.source}: t must be (N,) with N ≥ 10 samples, got shape {self.t.shape}")
        for name in ("q", "tau", "qd", "qdd"):
            x = getattr(self, name)
            if x is None:
                continue
            if x.shape != (N, n):
                raise IdentificationError(f"{self.source}: {name} must be ({N}, {n}), got {x.shape}")
            if not np.all(np.isfinite(x)):
                raise IdentificationError(f"{self.source}: {name} has values that are not finite")
        dt = np.diff(self.t)
        if np.any(dt <= 0):
            k = int(np.argmax(dt <= 0))
            raise IdentificationError(f"{self.source}: t must increase (sample {k + 1} at {self.t[k + 1]} s)")


def _is_number(s: str) -> bool:
    try:
        float(s)
        return True
    except ValueError:
        return False


# ----------------------------------------------------------------------------- derivatives


def content_frequency(t: np.ndarray, q: np.ndarray, share: float = 0.999) -> float:
    """The frequency, Hz, below which ``share`` of the motion's (detrended) energy lies: the
    motion's bandwidth, from which the differentiating filter's cutoff is set."""
    fs = 1.0 / float(np.mean(np.diff(t)))
    x = q - q.mean(axis=0)
    x = x - np.outer(np.linspace(-0.5, 0.5, len(t)), x[-1] - x[0])
    p = (np.abs(np.fft.rfft(x, axis=0)) ** 2).sum(axis=1)
    f = np.fft.rfftfreq(len(t), 1.0 / fs)
    c = np.cumsum(p)
    if c[-1] <= 0:
        return f[1] if len(f) > 1 else fs / 4
    return float(f[min(int(np.searchsorted(c, share * c[-1])), len(f) - 1)])


def differentiate(t: np.ndarray, q: np.ndarray, tau: np.ndarray, cutoff: float | None = None, order: int = 4,
                  filter_torque: bool = False):
    """The documented differentiating filter: a zero-phase Butterworth low-pass of ``order``
    (SciPy's ``sosfiltfilt``: no delay) at ``cutoff`` Hz applied to the positions, then
    velocities and accelerations by central differences of the filtered positions, and both
    ends trimmed by ``2/cutoff`` s (the filter's transient). ``cutoff`` defaults to five
    times the motion's bandwidth (:func:`content_frequency`), at most a quarter of the
    sampling rate.

    The torques are left as measured: their noise stays white, so that the rows are
    independent and the standard errors hold, and the torque's own fast content (the kink
    of quadratic drag at rest, gravity's harmonics) is what the model predicts from the
    smooth motion. With ``filter_torque`` they pass the same filter (Gautier's parallel
    filtering) and the rows are decimated to about ``4 cutoff`` per second, for logs whose
    torque carries disturbances faster than the motion (the model's own fast content is
    then cut too: raise the cutoff).

    Returns ``(index, q, qd, qdd, tau, cutoff)``: the kept samples' indices and the series."""
    from scipy import signal

    dt = np.diff(t)
    if np.max(np.abs(dt - dt.mean())) > 1e-6 * dt.mean() + 1e-12:
        raise IdentificationError("the log's samples are not evenly spaced: give qd and qdd, or resample it")
    fs = 1.0 / dt.mean()
    if cutoff is None:
        cutoff = min(5.0 * content_frequency(t, q), fs / 4)
    if not (0 < cutoff < fs / 2):
        raise IdentificationError(f"cutoff {cutoff:g} Hz must lie between 0 and half the sampling rate ({fs / 2:g} Hz)")
    sos = signal.butter(order, cutoff, fs=fs, output="sos")
    qf = signal.sosfiltfilt(sos, q, axis=0)
    tf = signal.sosfiltfilt(sos, tau, axis=0) if filter_torque else tau
    qd = np.gradient(qf, dt.mean(), axis=0)
    qdd = np.gradient(qd, dt.mean(), axis=0)
    trim = int(math.ceil(2.0 / cutoff * fs))
    step = max(1, int(fs // (4 * cutoff))) if filter_torque else 1
    index = np.arange(trim, len(t) - trim, step)
    if len(index) < 10:
        raise IdentificationError(f"the log is too short for a {cutoff:g} Hz filter: {len(t) / fs:g} s leaves {len(index)} samples")
    return index, qf[index], qd[index], qdd[index], tf[index], cutoff


# ----------------------------------------------------------------------------- the linear model


@dataclasses.dataclass
class Parameter:
    """One fitted parameter: its name, unit, group and value in the arm it starts from."""

    name: str
    unit: str
    group: str
    prior: float | None


class LinearModel:
    """``τ = τ₀(q, q̇, q̈) + A(q, q̇, q̈) θ`` for the chosen parameters of ``arm``: the columns
    of ``A`` exactly (the inertial regressor, the analytic drive terms, and for the fluid's
    parameters the difference of two arms that differ in that parameter alone — the torque
    is affine in each), built once and evaluated at any states."""

    def __init__(self, arm, parameters: Sequence[str]):
        if arm.floating:
            raise IdentificationError(f"{arm.file}: identification is for an arm on a fixed base (arm.held_still())")
        self.arm = arm
        self.n = arm.dof
        self.doc = document(arm)
        self.joints = list(arm.joint_names)
        self.params: list[Parameter] = []
        self._inertial: list[tuple[int, int]] = []  # (parameter index, regressor column)
        self._drive: list[tuple[int, int, str]] = []  # (parameter index, joint, kind)
        self._model: list[tuple[int, float, float, dict]] = []  # (index, base, step, setting)
        self._resolve(parameters)
        act = self.doc.get("simulation", {}).get("actuator", {})
        per = lambda key, d: np.broadcast_to(np.asarray(act.get(key, d), float), (self.n,)).copy()  # noqa: E731
        self.gear, self.rotor = per("gear_ratio", 1.0), per("rotor_inertia", 0.0)
        self.viscous, self.coulomb, self.vc = per("viscous", 0.0), per("coulomb", 0.0), per("coulomb_velocity", 0.05)
        # the base arm (every fluid parameter at its base value) and one arm per parameter
        base_doc = document(arm)
        for _, base, _, setting in self._model:
            _apply(base_doc, setting, base)
        self.base_arm = arm_from_document(arm, base_doc, quiet=True)
        self.arms = []
        for _, base, step, setting in self._model:
            d = document(self.base_arm)
            _apply(d, setting, base + step)
            self.arms.append(arm_from_document(arm, d, quiet=True))
        self.base_values = np.array([b for _, b, _, _ in self._model])

    # -- which parameters
    def _resolve(self, names: Sequence[str]) -> None:
        if isinstance(names, str):
            names = [names]
        if not names:
            raise IdentificationError("identify: give the parameters to fit (groups: " + ", ".join(GROUPS) + ")")
        seen = set()
        for name in names:
            if not isinstance(name, str):
                raise IdentificationError(f"identify: parameter names are strings, got {name!r}")
            for p in self._expand(name):
                if p[0] not in seen:
                    seen.add(p[0])
                    self._add(*p)

    def _expand(self, name: str):
        arm, links = self.arm, link_entries(self.doc)
        bodies = [link["name"] for link in arm.links()]
        if name == "inertial":
            return [(f"{b}.{p}", "inertial", (i, k)) for i, b in enumerate(bodies) for k, p in enumerate(_core_names())]
        if name == "buoyancy":
            return [x for b in bodies for x in self._buoyancy(b)]
        if name == "added_mass":
            return self._coefficients("ca", links) + self._lumped(("added_mass",), links)
        if name == "drag":
            return self._coefficients("cd", links) + self._lumped(("linear_damping", "quadratic_damping"), links)
        if name in ("friction", "rotor"):
            kinds = ("viscous", "coulomb") if name == "friction" else ("rotor_inertia",)
            return [(f"{j}.{k}", "drive", (i, k)) for i, j in enumerate(self.joints) for k in kinds]
        # a single name
        parts = name.split(".")
        for i, b in enumerate(bodies):
            if name.startswith(b + ".") and parts[-1] in _core_names() and name == f"{b}.{parts[-1]}":
                return [(name, "inertial", (i, _core_names().index(parts[-1])))]
            if name.startswith(b + ".") and name[len(b) + 1:] in ("volume", "vx", "vy", "vz"):
                return [x for x in self._buoyancy(b) if x[0] == name]
        for i, j in enumerate(self.joints):
            for k in ("viscous", "coulomb", "rotor_inertia"):
                if name == f"{j}.{k}":
                    return [(name, "drive", (i, k))]
        try:
            value = get_parameter(arm, name)
        except ParameterError as e:
            raise IdentificationError(f"identify: {e}") from None
        last = parts[-1]
        if last in COEFFICIENTS or parts[-2:-1] and parts[-2] in ("added_mass", "linear_damping", "quadratic_damping"):
            group = "added_mass" if last == "ca" or "added_mass" in parts else "drag"
            base, step = (0.0, 1.0) if last in COEFFICIENTS else (value or 0.0, 1.0)
            return [(name, group, {"set": name, "base": base, "step": step, "prior": value})]
        raise IdentificationError(f"identify: {name!r} is not a parameter identify fits (groups: {', '.join(GROUPS)}; "
                                  "or a body's inertial parameter, volume, a coefficient, a drive's friction)")

    def _coefficients(self, key: str, links: dict) -> list:
        out = []
        for link, e in links.items():
            for k, _ in enumerate(e.get("cylinders", []), start=1):
                name = f"{link}.cylinder{k}.{key}"
                out.append((name, "added_mass" if key == "ca" else "drag",
                            {"set": name, "base": 0.0, "step": 1.0, "prior": get_parameter(self.arm, name)}))
        return out

    def _lumped(self, kinds: tuple[str, ...], links: dict) -> list:
        out = []
        for link, e in links.items():
            for k, body in enumerate(e.get("lumped", []), start=1):
                for kind in kinds:
                    for axis in AXES:
                        name = f"{link}.lumped{k}.{kind}.{axis}"
                        prior = get_parameter(self.arm, name)
                        if kind not in body and not prior:
                            continue
                        out.append((name, "added_mass" if kind == "added_mass" else "drag",
                                    {"set": name, "base": prior, "step": 1.0, "prior": prior}))
        return out

    def _buoyancy(self, body: str) -> list:
        links = link_entries(self.doc)
        if body not in links:
            return []
        v0, b0 = own_volume(links[body])
        vb = max(v0, 1e-3)
        out = [(f"{body}.volume", "buoyancy", {"buoyancy": body, "axis": None, "base": vb, "step": 1.0, "prior": v0, "b0": b0})]
        for k, x in enumerate("xyz"):
            out.append((f"{body}.v{x}", "buoyancy",
                        {"buoyancy": body, "axis": k, "base": vb * b0[k], "step": 1e-3, "prior": v0 * b0[k], "vb": vb, "b0": b0}))
        return out

    def _add(self, name: str, group: str, what) -> None:
        k = len(self.params)
        if group == "inertial":
            i, c = what
            pi = self.arm.inertial_parameters()
            self.params.append(Parameter(name, _INERTIAL_UNITS[c], group, float(pi[i, c])))
            self._inertial.append((k, 10 * i + c))
        elif group == "drive":
            j, kind = what
            unit = {"viscous": "N m s/rad", "coulomb": "N m", "rotor_inertia": "kg m²"}[kind]
            self.params.append(Parameter(name, unit, "friction" if kind != "rotor_inertia" else "rotor", None))
            self._drive.append((k, j, kind))
        else:
            last = name.rsplit(".", 1)[-1]
            unit = {"volume": "m³", "vx": "m⁴", "vy": "m⁴", "vz": "m⁴"}[last] if group == "buoyancy" else _coef_unit(name)
            self.params.append(Parameter(name, unit, group, what["prior"]))
            self._model.append((k, what["base"], what["step"], what))

    def fill_drive_priors(self) -> None:
        for k, j, kind in self._drive:
            self.params[k].prior = float({"viscous": self.viscous, "coulomb": self.coulomb, "rotor_inertia": self.rotor}[kind][j])

    # -- the columns
    def columns(self, q, qd, qdd) -> tuple[np.ndarray, np.ndarray]:
        """``(A, τ₀)`` at the states: ``A`` (N, n, P), ``τ₀`` (N, n)."""
        q, qd, qdd = (np.atleast_2d(np.asarray(x, float)) for x in (q, qd, qdd))
        N, n, P = q.shape[0], self.n, len(self.params)
        A = np.zeros((N, n, P))
        tau_base = self.base_arm.inverse_dynamics(q, qd, qdd).reshape(N, n)
        tau0 = tau_base.copy()
        for (k, base, step, _), a in zip(self._model, self.arms):
            A[:, :, k] = (a.inverse_dynamics(q, qd, qdd).reshape(N, n) - tau_base) / step
            tau0 -= base * A[:, :, k]
        if self._inertial:
            Y = self.arm.regressor(q, qd, qdd).reshape(N, n, 10 * n)
            pi = self.arm.inertial_parameters().ravel()
            cols = [c for _, c in self._inertial]
            A[:, :, [k for k, _ in self._inertial]] = Y[:, :, cols]
            tau0 -= Y[:, :, cols] @ pi[cols]
        # the drives: G² J_m q̈ + b q̇ + τ_c tanh(q̇ / v_c), the fitted ones as columns
        terms = {"rotor_inertia": self.gear**2 * qdd, "viscous": qd, "coulomb": np.tanh(qd / self.vc)}
        fitted = set()
        for k, j, kind in self._drive:
            A[:, j, k] = terms[kind][:, j]
            fitted.add((j, kind))
        for kind, coef in (("rotor_inertia", self.rotor), ("viscous", self.viscous), ("coulomb", self.coulomb)):
            for j in range(n):
                if (j, kind) not in fitted:
                    tau0[:, j] += coef[j] * terms[kind][:, j]
        return A, tau0

    def arm_with(self, theta: np.ndarray):
        """The arm with the parameters at ``theta``, as a model file reads it (raises
        :class:`IdentificationError` where the values are not physical)."""
        doc = document(self.arm)
        links = link_entries(doc)
        bodies = [link["name"] for link in self.arm.links()]
        pi0 = self.arm.inertial_parameters()
        delta = np.zeros_like(pi0)
        for k, c in self._inertial:
            delta[c // 10, c % 10] = theta[k] - pi0[c // 10, c % 10]
        for i, b in enumerate(bodies):
            if np.any(delta[i]):
                _add_inertial(links[b], delta[i], b)
        buoy: dict[str, dict] = {}
        for (k, _, _, setting) in self._model:
            if "buoyancy" in setting:
                buoy.setdefault(setting["buoyancy"], {})[setting["axis"]] = theta[k]
            else:
                _apply(doc, setting, theta[k])
        for body, vals in buoy.items():
            pin_derived(links[body])
            v0, b0 = own_volume(links[body])
            v = vals.get(None, v0)
            moment = np.array([vals.get(k, v0 * b0[k]) for k in range(3)])
            if v <= 0:
                raise IdentificationError(f"the fitted volume of {body!r} is {v:g} m³: not physical")
            links[body]["volume"] = float(v)
            links[body]["cob"] = (moment / v).tolist()
        act = doc.setdefault("simulation", {}).setdefault("actuator", {})
        for kind in ("viscous", "coulomb", "rotor_inertia"):
            vals = {j: theta[k] for k, j, kd in self._drive if kd == kind}
            if vals:
                base = {"viscous": self.viscous, "coulomb": self.coulomb, "rotor_inertia": self.rotor}[kind].copy()
                for j, v in vals.items():
                    base[j] = v
                act[kind] = [float(x) for x in base]
        from . import ModelError

        try:
            return arm_from_document(self.arm, doc, quiet=True)
        except ModelError as e:
            raise IdentificationError(f"the fitted parameters do not make a physical arm: {e}") from None


def _core_names() -> list[str]:
    from . import _core

    return list(_core.INERTIAL_PARAMETER_NAMES)


def _coef_unit(name: str) -> str:
    if name.endswith((".cd", ".ca", ".cf")) or name in COEFFICIENTS:
        return "—"
    kind, axis = name.split(".")[-2:]
    rot = AXES.index(axis) >= 3
    return {"added_mass": ("kg", "kg m²"), "linear_damping": ("N s/m", "N m s/rad"),
            "quadratic_damping": ("kg/m", "kg m²")}[kind][rot]


def _apply(doc: dict, setting: dict, value: float) -> None:
    """Write a fluid parameter into a document (a buoyancy parameter moves the volume or its
    first moment with the other held)."""
    from .parameters import _set_in

    if "buoyancy" not in setting:
        _set_in(_NoArm, doc, setting["set"], value)
        return
    entry = link_entries(doc)[setting["buoyancy"]]
    pin_derived(entry)
    v0, b0 = own_volume(entry)
    if setting["axis"] is None:
        moment = v0 * b0 if v0 > 0 else setting["base"] * setting["b0"]
        entry["volume"] = float(value)
        entry["cob"] = (moment / value).tolist()
    else:
        v = v0 if v0 > 0 else setting["vb"]
        b = b0.copy()
        b[setting["axis"]] = value / v
        entry["volume"], entry["cob"] = float(v), b.tolist()


class _NoArm:
    file = "<model>"


def _barycentric(mass: float, com, inertia) -> np.ndarray:
    c = np.asarray(com, float)
    io = np.asarray(inertia, float) + mass * (c @ c * np.eye(3) - np.outer(c, c))
    return np.array([mass, *(mass * c), io[0, 0], io[0, 1], io[1, 1], io[0, 2], io[1, 2], io[2, 2]])


def _physical(pi: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    m, h = pi[0], pi[1:4]
    io = np.array([[pi[4], pi[5], pi[7]], [pi[5], pi[6], pi[8]], [pi[7], pi[8], pi[9]]])
    c = h / m if m > 0 else np.zeros(3)
    ic = io - m * (c @ c * np.eye(3) - np.outer(c, c))
    return m, c, ic


def _add_inertial(entry: dict, delta: np.ndarray, name: str) -> None:
    """Add ``delta`` (barycentric, link frame) to a link table's mass, com and inertia."""
    m0 = float(entry.get("mass", 0.0))
    pi = _barycentric(m0, entry.get("com", [0, 0, 0]), entry.get("inertia", np.zeros((3, 3)))) + delta
    m, c, ic = _physical(pi)
    if not m > 0:
        raise IdentificationError(f"the fitted mass of {name!r} is {m:g} kg: not physical (fit with physical=True)")
    ev = np.linalg.eigvalsh(ic)
    if ev[0] <= 0 or ev[2] > ev[0] + ev[1] + 1e-12 * ev[2]:
        raise IdentificationError(f"the fitted inertia of {name!r} is not physical (principal moments {ev[0]:.4g}, {ev[1]:.4g}, "
                                  f"{ev[2]:.4g} kg m²; fit with physical=True)")
    pin_derived(entry)  # buoyancy and the lumped bodies stay where they were
    entry["mass"], entry["com"], entry["inertia"] = float(m), c.tolist(), ic.tolist()


# ----------------------------------------------------------------------------- base parameters


def base_columns(A: np.ndarray, tol: float = 1e-8) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The identifiable combinations of ``A``'s columns (rows × P): QR with column pivoting of
    the column-normalised matrix. Returns ``(independent, dependent, K)``: the independent
    columns' indices (in pivot order), the dependent ones', and ``K`` such that
    ``A[:, dependent] = A[:, independent] @ K``, so the base parameters are
    ``β = θ_independent + K θ_dependent``."""
    from scipy import linalg

    norms = np.linalg.norm(A, axis=0)
    scale = np.where(norms > 0, norms, 1.0)
    _, R, piv = linalg.qr(A / scale, mode="economic", pivoting=True)
    d = np.abs(np.diag(R))
    r = int(np.sum(d > tol * d[0])) if d.size and d[0] > 0 else 0
    ind, dep = piv[:r], piv[r:]
    K = linalg.solve_triangular(R[:r, :r], R[:r, r:]) if r else np.zeros((0, len(dep)))
    K = K * scale[dep][None, :] / scale[ind][:, None]
    return ind, dep, K


# ----------------------------------------------------------------------------- the fit


@dataclasses.dataclass
class BaseParameter:
    """An identifiable combination: ``expression`` (a parameter's name, or
    ``name + k·other + ...``), its fitted ``value``, standard error and the prior's value."""

    expression: str
    value: float
    std_error: float
    prior: float | None
    unit: str

    @property
    def interval(self) -> tuple[float, float]:
        """The 95 % confidence interval (±1.96 standard errors)."""
        return self.value - 1.96 * self.std_error, self.value + 1.96 * self.std_error


@dataclasses.dataclass
class Identification:
    """What :func:`identify` found. ``parameters`` the fitted parameters (:class:`Parameter`,
    prior values), ``values`` their values as the fitted arm has them (the dependent ones at
    their priors unless ``physical``), ``base`` the identifiable combinations with standard
    errors, ``unidentifiable`` the parameters the log says nothing about, ``condition`` the
    condition number of the (weighted, column-normalised) base regressor, ``sigma`` each
    joint's residual standard deviation, ``arm`` the fitted arm (``None`` where the values
    are not physical: ``unphysical`` says why), ``t, measured, predicted`` (N, n) the rows
    fitted."""

    parameters: list[Parameter]
    values: np.ndarray
    base: list[BaseParameter]
    unidentifiable: list[str]
    condition: float
    sigma: np.ndarray
    t: np.ndarray
    measured: np.ndarray
    predicted: np.ndarray
    joint_names: list[str]
    arm: object
    cutoff: float | None
    physical: bool
    #: why the fitted values make no arm (a negative mass, an inertia that breaks the
    #: triangle inequality: fit with ``physical=True``), ``None`` when ``arm`` is the fit
    unphysical: str | None = None

    @property
    def residuals(self) -> np.ndarray:
        """Measured minus predicted torque (N, n)."""
        return self.measured - self.predicted

    def value(self, name: str) -> float:
        """A fitted parameter's value by name."""
        for p, v in zip(self.parameters, self.values):
            if p.name == name:
                return float(v)
        raise KeyError(name)

    def to_toml(self) -> str:
        """The fitted arm's model file."""
        from .export import to_toml

        if self.arm is None:
            raise IdentificationError(self.unphysical)
        head = "# identified by hydroarm identify from the arm's model file: " + ", ".join(p.name for p in self.parameters[:6])
        head += (" ..." if len(self.parameters) > 6 else "") + "\n"
        return head + to_toml(self.arm)


def identify(arm, log, parameters: Sequence[str] = ("inertial",), *, physical: bool = False, cutoff: float | None = None,
             derivatives: str = "auto", filter_torque: bool = False, torque_constants=None, weighted: bool = True,
             tol: float = 1e-8) -> Identification:
    """Fit ``parameters`` of ``arm`` to a log of its motion and torque.

    ``log``: a :class:`Log`, a CSV path (``t``, ``q.<joint>``, ``tau.<joint>`` or
    ``current.<joint>`` with ``torque_constants``; ``qd.<joint>``, ``qdd.<joint>``
    optional), a :class:`~hydroarm.SimulationResult` or a dict. ``parameters``: groups
    (:data:`GROUPS`: ``"inertial"`` every body's ten, ``"buoyancy"`` each link's volume and
    its first moment, ``"added_mass"`` the cylinders' ``ca`` and lumped diagonals,
    ``"drag"`` the cylinders' ``cd`` and lumped damping, ``"friction"`` each drive's viscous
    and Coulomb friction, ``"rotor"`` its rotor inertia) or single names (``"cd"`` one
    coefficient shared by every cylinder, ``"forearm.cylinder1.ca"``, ``"elbow.viscous"``,
    ``"shoulder.mass"``; :mod:`hydroarm.parameters`).

    ``derivatives``: ``"log"`` uses the log's ``qd``/``qdd``, ``"filter"`` estimates them
    (:func:`differentiate`, at ``cutoff`` Hz; ``filter_torque`` filters the torque too),
    ``"auto"`` the log's where it has them.
    ``weighted``: the rows of each joint weighted by the inverse of its residual deviation
    from an ordinary fit (Gautier). ``physical``: refit, by nonlinear least squares, within
    physically consistent inertias (positive masses, the triangle inequality) and
    non-negative coefficients, the unidentifiable directions held near the prior."""
    n = arm.dof
    model = LinearModel(arm, parameters)
    model.fill_drive_priors()
    log = Log.of(log, arm.joint_names, torque_constants)
    log.check(n)
    if derivatives not in ("auto", "log", "filter"):
        raise IdentificationError(f"identify: derivatives must be 'auto', 'log' or 'filter', not {derivatives!r}")
    have = log.qd is not None and log.qdd is not None
    if derivatives == "log" and not have:
        raise IdentificationError(f"{log.source}: the log has no qd and qdd columns (use derivatives='filter')")
    if derivatives == "filter" or not have:
        index, q, qd, qdd, tau, cutoff = differentiate(log.t, log.q, log.tau, cutoff, filter_torque=filter_torque)
        t = log.t[index]
    else:
        t, q, qd, qdd, tau, cutoff = log.t, log.q, log.qd, log.qdd, log.tau, None
    A, tau0 = model.columns(q, qd, qdd)
    N, P = q.shape[0], len(model.params)
    y = (tau - tau0).reshape(N * n)
    Af = A.reshape(N * n, P)
    zero = np.linalg.norm(Af, axis=0) == 0
    ind, dep, K = base_columns(Af[:, ~zero], tol) if (~zero).any() else (np.array([], int), np.array([], int), np.zeros((0, 0)))
    live = np.flatnonzero(~zero)
    ind, dep = live[ind], live[dep]
    # ordinary, then weighted least squares on the base columns
    W = np.ones(N * n)
    beta, sigma = _lstsq(Af[:, ind], y, W, N, n)
    if weighted:
        W = np.tile(1.0 / np.maximum(sigma, 1e-300), N)
        beta, sigma = _lstsq(Af[:, ind], y, W, N, n)
    Ab = Af[:, ind] * W[:, None]
    norms = np.linalg.norm(Ab, axis=0)
    norms = np.where(norms > 0, norms, 1.0)
    U, s, Vt = np.linalg.svd(Ab / norms, full_matrices=False)
    condition = float(s[0] / s[-1]) if s.size and s[-1] > 0 else math.inf
    resid = (y - Af[:, ind] @ beta) * W
    dof = max(N * n - len(ind), 1)
    s2 = float(resid @ resid) / dof  # ≈ 1 when the weights are right
    # cov(β) = s² (AᵀWA)⁻¹, from the SVD of the column-normalised matrix
    Vs = Vt.T / s
    cov = s2 * (Vs @ Vs.T) / np.outer(norms, norms)
    se = np.sqrt(np.maximum(np.diag(cov), 0))
    prior = np.array([np.nan if p.prior is None else p.prior for p in model.params])
    # the full parameter vector: the dependent ones at their priors, the rest from β
    theta = np.where(np.isnan(prior), 0.0, prior)
    theta[ind] = beta - (K @ theta[dep] if dep.size else 0.0)
    base = []
    for r, k in enumerate(ind):
        terms = [model.params[k].name] + [f"{K[r, c]:+.6g}·{model.params[d].name}" for c, d in enumerate(dep) if abs(K[r, c]) > 1e-9]
        expr = " ".join([terms[0]] + [t.replace("+", "+ ", 1) if t[0] == "+" else t.replace("-", "- ", 1) for t in terms[1:]])
        pr = prior[k] + (K[r] @ prior[dep] if dep.size else 0.0)
        base.append(BaseParameter(expr, float(beta[r]), float(se[r]), None if np.isnan(pr) else float(pr), model.params[k].unit))
    if physical:
        theta = _physical_fit(model, Af, y, W, theta, prior, ind)
    try:
        fitted, unphysical = model.arm_with(theta), None
    except IdentificationError as e:
        fitted, unphysical = None, str(e)
    predicted = (tau0.reshape(N * n) + Af @ theta).reshape(N, n)
    return Identification(
        parameters=model.params, values=theta, base=base, unidentifiable=[model.params[k].name for k in np.flatnonzero(zero)],
        condition=condition, sigma=sigma, t=t, measured=tau, predicted=predicted, joint_names=list(arm.joint_names),
        arm=fitted, cutoff=cutoff, physical=physical, unphysical=unphysical,
    )


def _lstsq(A, y, W, N, n):
    # on column-normalised rows: the columns' units differ by orders of magnitude
    Aw = A * W[:, None]
    norms = np.linalg.norm(Aw, axis=0)
    norms = np.where(norms > 0, norms, 1.0)
    beta = np.linalg.lstsq(Aw / norms, y * W, rcond=None)[0] / norms
    r = (y - A @ beta).reshape(N, n)
    sigma = np.sqrt(np.sum(r**2, axis=0) / max(N - A.shape[1] / n, 1))
    return beta, sigma


def _physical_fit(model: LinearModel, A, y, W, theta0, prior, ind) -> np.ndarray:
    """Nonlinear least squares within physical parameters: each fitted body's ten inertial
    parameters from the log-Cholesky factor of its pseudo-inertia (Rucker and Wensing 2022),
    the coefficients and frictions non-negative; a small pull towards the prior fixes the
    directions the log cannot see."""
    from scipy.optimize import least_squares

    P = len(model.params)
    bodies: dict[int, dict[int, int]] = {}
    for k, c in model._inertial:
        bodies.setdefault(c // 10, {})[c % 10] = k
    # the consistency is the link's own: the body's parameters less what rides on it (the
    # payload, the links welded to it), which the fit leaves as they are
    pi0 = model.arm.inertial_parameters()
    links = link_entries(model.doc)
    names = [link["name"] for link in model.arm.links()]
    extra = np.array([pi0[i] - _barycentric(float(links[b].get("mass", 0.0)), links[b].get("com", [0, 0, 0]),
                                            links[b].get("inertia", np.zeros((3, 3)))) for i, b in enumerate(names)])
    full = {i: len(cols) == 10 for i, cols in bodies.items()}
    chol_bodies = [i for i in bodies if full[i]]
    free = [k for k in range(P) if not any(k in bodies[i].values() for i in chol_bodies)]
    x0 = [np.concatenate([_log_cholesky(_start(theta0, bodies[i], pi0[i], extra[i])) for i in chol_bodies])] if chol_bodies else []
    x0 = np.concatenate(x0 + [theta0[free]]) if x0 or free else np.zeros(0)
    lo = np.full(x0.shape, -np.inf)
    nonneg = [j for j, k in enumerate(free) if model.params[k].group in ("added_mass", "drag", "friction", "rotor")
              and not model.params[k].name.endswith((".vx", ".vy", ".vz"))]
    lo[10 * len(chol_bodies) + np.array(nonneg, int)] = 0.0
    x0 = np.maximum(x0, lo)
    scale = np.where(np.isnan(prior), 1.0, np.maximum(np.abs(prior), 1e-3))
    ref = np.where(np.isnan(prior), theta0, prior)
    lam = 1e-10 * float(np.sum((A * W[:, None]) ** 2)) / max(P, 1)

    def unpack(x):
        th = np.empty(P)
        for b, i in enumerate(chol_bodies):
            pi = _from_log_cholesky(x[10 * b:10 * b + 10]) + extra[i]
            for c, k in bodies[i].items():
                th[k] = pi[c]
        th[free] = x[10 * len(chol_bodies):]
        return th

    # ‖W (A θ - y)‖² = ‖R θ - Qᵀ W y‖² + const (thin QR of W A): a P-row problem
    Q, R = np.linalg.qr(A * W[:, None])
    z = Q.T @ (y * W)

    def residual(x):
        th = unpack(x)
        return np.concatenate([R @ th - z, math.sqrt(lam) * (th - ref) / scale])

    sol = least_squares(residual, x0, method="lm", x_scale="jac", max_nfev=100 * (len(x0) + 1))
    if np.any(sol.x < lo):
        # a coefficient went negative: again, held at zero or above
        sol = least_squares(residual, np.maximum(sol.x, lo), bounds=(lo, np.full(x0.shape, np.inf)), x_scale="jac",
                            max_nfev=100 * (len(x0) + 1))
    return unpack(sol.x)


def _start(theta, cols: dict[int, int], pi0, extra) -> np.ndarray:
    """A physical starting point for a link's own parameters: the LS values where they are
    physical, else the prior's."""
    pi = pi0.copy()
    for c, k in cols.items():
        pi[c] = theta[k]
    pi, prior = pi - extra, pi0 - extra
    m, c, ic = _physical(pi)
    ev = np.linalg.eigvalsh(ic) if m > 0 else np.array([-1.0])
    return pi if m > 0 and ev[0] > 0 and ev[-1] < ev[0] + ev[1] else prior


def _pseudo(pi: np.ndarray) -> np.ndarray:
    """The 4×4 pseudo-inertia ``J = [[Σ, h], [hᵀ, m]]``, ``Σ = ½ tr(I_O) 1 - I_O``."""
    m, h = pi[0], pi[1:4]
    io = np.array([[pi[4], pi[5], pi[7]], [pi[5], pi[6], pi[8]], [pi[7], pi[8], pi[9]]])
    J = np.zeros((4, 4))
    J[:3, :3] = 0.5 * np.trace(io) * np.eye(3) - io
    J[:3, 3] = J[3, :3] = h
    J[3, 3] = m
    return J


def _log_cholesky(pi: np.ndarray) -> np.ndarray:
    """``(α, d₁, d₂, d₃, s₁₂, s₂₃, s₁₃, t₁, t₂, t₃)`` of ``J = UᵀU``, ``U`` upper triangular
    with ``U₄₄ = e^α``."""
    J = _pseudo(pi)
    # J = U Uᵀ with U upper triangular: flip, Cholesky, flip back
    F = np.eye(4)[::-1]
    L = np.linalg.cholesky(F @ J @ F + 1e-15 * np.eye(4))
    U = F @ L @ F
    a = math.log(U[3, 3])
    Un = U / U[3, 3]
    return np.array([a, math.log(Un[0, 0]), math.log(Un[1, 1]), math.log(Un[2, 2]), Un[0, 1], Un[1, 2], Un[0, 2], Un[0, 3], Un[1, 3], Un[2, 3]])


def _from_log_cholesky(x: np.ndarray) -> np.ndarray:
    a, d1, d2, d3, s12, s23, s13, t1, t2, t3 = x
    U = math.exp(a) * np.array([[math.exp(d1), s12, s13, t1], [0, math.exp(d2), s23, t2], [0, 0, math.exp(d3), t3], [0, 0, 0, 1]])
    J = U @ U.T
    S, h, m = J[:3, :3], J[:3, 3], J[3, 3]
    io = np.trace(S) * np.eye(3) - S
    return np.array([m, *h, io[0, 0], io[0, 1], io[1, 1], io[0, 2], io[1, 2], io[2, 2]])


# ----------------------------------------------------------------------------- excitation


@dataclasses.dataclass
class Excitation:
    """A designed exciting trajectory: per joint the finite Fourier series
    ``q_j(t) = q0_j + Σ_l (a_jl/(l ω_f)) sin(l ω_f t) - (b_jl/(l ω_f)) cos(l ω_f t)``
    (Swevers et al. 1997), periodic in ``1/base_frequency`` s; ``condition`` the condition
    number it gives the base regressor (column-normalised), ``seed_condition`` that of the
    arm's own reference for comparison (``None`` if it has none)."""

    base_frequency: float
    offset: np.ndarray
    a: np.ndarray
    b: np.ndarray
    condition: float
    seed_condition: float | None

    def reference(self):
        """The trajectory as a :class:`~hydroarm.Sines` reference for ``ha.simulate``."""
        from .simulation import Sines

        terms, offset = [], []
        w = 2 * math.pi * self.base_frequency
        for j in range(len(self.offset)):
            ts, const = [], self.offset[j]
            for l in range(self.a.shape[1]):
                lw = (l + 1) * w
                # (a/lw) sin x - (b/lw) cos x = R sin(x + φ), R = √(a²+b²)/lw, φ = atan2(-b, a)
                R = math.hypot(self.a[j, l], self.b[j, l]) / lw
                ts.append((R, (l + 1) * self.base_frequency, math.atan2(-self.b[j, l], self.a[j, l])))
            terms.append(ts)
            offset.append(const)
        return Sines(terms=terms, offset=offset)

    def states(self, t: np.ndarray):
        """``q, qd, qdd`` (len(t), n) along the trajectory."""
        return _fourier(self.offset, self.a, self.b, self.base_frequency, t)


def _fourier(q0, a, b, f, t):
    w = 2 * math.pi * f
    L = a.shape[1]
    lw = w * np.arange(1, L + 1)
    s, c = np.sin(np.outer(t, lw)), np.cos(np.outer(t, lw))
    q = q0[None, :] + s @ (a / lw).T - c @ (b / lw).T
    qd = c @ a.T + s @ b.T
    qdd = -s @ (a * lw).T + c @ (b * lw).T
    return q, qd, qdd


def design_excitation(arm, parameters: Sequence[str] = ("inertial",), *, base_frequency: float = 0.1, harmonics: int = 5,
                      samples: int = 100, q_min=None, q_max=None, qd_max=None, qdd_max=None, seed: int = 0,
                      iterations: int = 60, starts: int = 3) -> Excitation:
    """Design an exciting trajectory for ``parameters``: a finite Fourier series per joint of
    ``harmonics`` harmonics of ``base_frequency`` Hz, within ``q_min``/``q_max`` (rad; default
    ±π/2 about 0, or about the arm's reference offset), ``qd_max`` (rad/s, default 1) and
    ``qdd_max`` (rad/s², default 3), that minimises the condition number of the base
    regressor over ``samples`` points of one period (SLSQP from ``starts`` random starts
    drawn with ``seed``)."""
    from scipy.optimize import minimize

    n = arm.dof
    model = LinearModel(arm, parameters)
    per = lambda x, d: np.broadcast_to(np.asarray(d if x is None else x, float), (n,)).copy()  # noqa: E731
    seed_ref = _seed_reference(arm)
    center = np.zeros(n) if seed_ref is None else np.asarray(seed_ref[1], float)
    qlo, qhi = per(q_min, center - math.pi / 2), per(q_max, center + math.pi / 2)
    vmax, amax = per(qd_max, 1.0), per(qdd_max, 3.0)
    T = 1.0 / base_frequency
    t = np.linspace(0, T, samples, endpoint=False)
    # which columns are identifiable at all: from random states
    rng = np.random.default_rng(seed)
    qs = rng.uniform(qlo, qhi, (4 * len(model.params) + 20, n))
    A, _ = model.columns(qs, rng.uniform(-vmax, vmax, qs.shape), rng.uniform(-amax, amax, qs.shape))
    Af = A.reshape(-1, A.shape[-1])
    live = np.flatnonzero(np.linalg.norm(Af, axis=0) > 0)
    ind, _, _ = base_columns(Af[:, live])
    cols = live[ind]

    def cond_of(q, qd, qdd):
        A, _ = model.columns(q, qd, qdd)
        M = A.reshape(-1, A.shape[-1])[:, cols]
        nrm = np.linalg.norm(M, axis=0)
        s = np.linalg.svd(M / np.where(nrm > 0, nrm, 1), compute_uv=False)
        return float(s[0] / s[-1]) if s[-1] > 0 else 1e16

    L = harmonics
    q0 = (qlo + qhi) / 2

    def unpack(x):
        return x[: n * L].reshape(n, L), x[n * L:].reshape(n, L)

    def objective(x):
        a, b = unpack(x)
        return math.log(cond_of(*_fourier(q0, a, b, base_frequency, t)))

    def limits(x):
        a, b = unpack(x)
        q, qd, qdd = _fourier(q0, a, b, base_frequency, t)
        return np.concatenate([(q - qlo).ravel(), (qhi - q).ravel(), (vmax - np.abs(qd)).ravel(), (amax - np.abs(qdd)).ravel()])

    best = None
    for _ in range(starts):
        x0 = rng.normal(0, 1, 2 * n * L) * np.repeat(np.minimum(vmax, amax / (2 * math.pi * base_frequency * L)) / (2 * L), L * 2)
        x0 *= 0.5
        res = minimize(objective, x0, method="SLSQP", constraints=[{"type": "ineq", "fun": limits}],
                       options={"maxiter": iterations, "ftol": 1e-4})
        x = res.x if np.all(limits(res.x) >= -1e-6) else x0
        val = objective(x)
        if np.all(limits(x) >= -1e-6) and (best is None or val < best[0]):
            best = (val, x)
    if best is None:
        raise IdentificationError("design_excitation: no trajectory within the limits was found (widen them or lower the base frequency)")
    a, b = unpack(best[1])
    # the limits held at the design's samples; between them, on a fine grid, scale the
    # motion down to meet them exactly
    fine = np.linspace(0, T, 40 * L * 8, endpoint=False)
    q, qd, qdd = _fourier(q0, a, b, base_frequency, fine)
    over = max(1.0, float(np.max(np.abs(qd) / vmax)), float(np.max(np.abs(qdd) / amax)),
               float(np.max((q - q0) / (qhi - q0))), float(np.max((q - q0) / (qlo - q0))))
    a, b = a / over, b / over
    cond = cond_of(*_fourier(q0, a, b, base_frequency, t))
    seed_cond = None
    if seed_ref is not None:
        ts = np.linspace(0, seed_ref[0], samples, endpoint=False)
        seed_cond = cond_of(*seed_ref[2](ts))
    return Excitation(base_frequency=base_frequency, offset=q0, a=a, b=b, condition=cond, seed_condition=seed_cond)


def _seed_reference(arm):
    """The arm's own sine reference (its model file's), as ``(period, offset, states(t))``,
    or ``None``."""
    from ._toml import document

    ref = document(arm).get("simulation", {}).get("reference")
    if not ref or ref.get("kind") != "sine":
        return None
    n = arm.dof
    per = lambda k, d: np.broadcast_to(np.asarray(ref.get(k, d), float), (n,))  # noqa: E731
    A, f, ph, off = per("amplitude", 0), per("frequency", 0), per("phase", 0), per("offset", 0)
    period = 1.0 / float(np.min(f[f > 0])) if np.any(f > 0) else 1.0

    def states(t):
        x = 2 * math.pi * np.outer(t, f) + ph
        w = 2 * math.pi * f
        return off + A * np.sin(x), A * w * np.cos(x), -A * w**2 * np.sin(x)

    return period, off, states


__all__ = ["GROUPS", "Log", "LinearModel", "Identification", "BaseParameter", "Excitation", "IdentificationError",
           "identify", "design_excitation", "differentiate", "base_columns"]
