"""Drive sizing from a sweep: ``ha.size(sweep_dir, motors)`` reads a sweep's rows (and its
time series, if it kept them), takes each joint's requirements at a percentile across the
runs — peak and RMS torque, peak speed, peak mechanical power, energy per run — and checks
every candidate of a motor table (CSV) against them at the joint: peak torque
``(T_peak - friction) · G · η``, continuous torque ``(T_cont - friction) · G · η`` against
the RMS torque, speed ``ω_max / G``. It answers, per joint, which motor and gear fit, the
smallest first, with the margin.

    import hydroarm as ha
    s = ha.size("out/sweep", "examples/motors.csv", percentile=95)
    s.choice["elbow"]                    # the motor, its gear, its margin and what binds it
    s.percentiles                        # per joint and metric: p50 ... max across the runs
    s.write("out/sweep/sizing")          # sizing.json, candidates.csv, percentiles.csv, plots

The motors CSV (``docs/sweeps.md#the-motors-csv``) has one row per motor and gear:
``name, torque_constant, resistance, continuous_torque, peak_torque, max_speed (or
max_speed_rpm), gear_ratio, efficiency`` and optionally ``friction``; motor-side values, SI.
Its errors name the file, the line and the column.

Electrical energy per run, for each candidate: with the sweep's series, the integral of the
electrical power ``τ_m ω_m + (τ_m / K_t)² R`` (no regeneration: negative power is not counted
back), where ``ω_m = G q̇`` and ``τ_m = τ / (G η)`` when the joint drives the load,
``τ η / G`` when the load drives it, plus the friction ``sign(q̇)``; without series, an upper
estimate from the summaries (``energy / η`` + the RMS torque's copper loss over the run + the
friction at the peak speed over the whole run).
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

#: The percentiles reported for every metric (100 is the largest run's).
PERCENTILES = (50.0, 90.0, 95.0, 99.0, 100.0)
#: The metrics whose percentiles are reported, per joint (the sweep's ``<metric>.<joint>``).
METRICS = ("tau_peak", "tau_rms", "speed_peak", "power_peak", "energy")

#: The motor table's columns: name → (unit, required). ``max_speed`` may be given as
#: ``max_speed_rpm`` instead.
MOTOR_COLUMNS = {
    "name": ("", True),
    "torque_constant": ("N m/A", True),
    "resistance": ("ohm", True),
    "continuous_torque": ("N m, motor side", True),
    "peak_torque": ("N m, motor side", True),
    "max_speed": ("rad/s, motor side (or max_speed_rpm, rpm)", True),
    "gear_ratio": ("motor turns per joint turn", True),
    "efficiency": ("of the gear, 0-1", True),
    "friction": ("N m, motor side (Coulomb: seals, bearings)", False),
}


class MotorTableError(ValueError):
    """A motors CSV that cannot be used: ``FILE:LINE: COLUMN: fault``."""


@dataclasses.dataclass(frozen=True)
class Motor:
    """One candidate drive: a motor and its gear. Motor-side values in SI units."""

    name: str
    torque_constant: float
    resistance: float
    continuous_torque: float
    peak_torque: float
    max_speed: float
    gear_ratio: float
    efficiency: float
    friction: float = 0.0
    line: int = 0

    @property
    def label(self) -> str:
        return f"{self.name} x{self.gear_ratio:g}"

    @property
    def joint_peak(self) -> float:
        """The peak torque at the joint, N m: ``(T_peak - friction) G η``."""
        return max(self.peak_torque - self.friction, 0.0) * self.gear_ratio * self.efficiency

    @property
    def joint_continuous(self) -> float:
        """The continuous torque at the joint, N m: ``(T_cont - friction) G η``."""
        return max(self.continuous_torque - self.friction, 0.0) * self.gear_ratio * self.efficiency

    @property
    def joint_speed(self) -> float:
        """The speed limit at the joint, rad/s: ``ω_max / G``."""
        return self.max_speed / self.gear_ratio


def read_motors(path: str | os.PathLike) -> list[Motor]:
    """Read a motors CSV (header row, then one row per motor and gear; extra columns are
    ignored). Raises :class:`MotorTableError` naming the file, the line and the column."""
    from ._files import read_text

    path = Path(path)
    text = read_text(path, MotorTableError, "; save the CSV as UTF-8")
    lines = [(n, r) for n, r in enumerate(csv.reader(text.splitlines()), start=1) if r and any(c.strip() for c in r)
             and not r[0].lstrip().startswith("#")]
    if not lines:
        raise MotorTableError(f"{path}: empty file (expected a header: {', '.join(MOTOR_COLUMNS)})")
    hline, header = lines[0]
    header = [h.strip() for h in header]
    for k, h in enumerate(header):
        if h and h in header[:k]:
            raise MotorTableError(f"{path}:{hline}: {h}: the column is given twice")
    speed_col = "max_speed" if "max_speed" in header else "max_speed_rpm" if "max_speed_rpm" in header else None
    if "max_speed" in header and "max_speed_rpm" in header:
        raise MotorTableError(f"{path}:{hline}: max_speed_rpm: give max_speed (rad/s) or max_speed_rpm (rpm), not both")
    for col, (unit, required) in MOTOR_COLUMNS.items():
        if required and col not in header and not (col == "max_speed" and speed_col):
            raise MotorTableError(f"{path}:{hline}: {col}: missing column ({unit}; columns: {', '.join(MOTOR_COLUMNS)})")
    motors: list[Motor] = []
    seen: dict[tuple, int] = {}
    for n, row in lines[1:]:
        if len(row) > len(header) and any(c.strip() for c in row[len(header):]):
            raise MotorTableError(f"{path}:{n}: {len(row)} cells, but the header has {len(header)} columns")
        cell = {h: (row[k].strip() if k < len(row) else "") for k, h in enumerate(header)}
        name = cell["name"]
        if not name:
            raise MotorTableError(f"{path}:{n}: name: empty")

        def number(col, *, positive=False, nonnegative=False, at_most=None, default=None):
            raw = cell.get(col, "")
            if raw == "" and default is not None:
                return default
            if raw == "":
                raise MotorTableError(f"{path}:{n}: {col}: empty (a number, {MOTOR_COLUMNS.get(col, ('rpm',))[0]})")
            try:
                x = float(raw)
            except ValueError:
                raise MotorTableError(f"{path}:{n}: {col}: not a number: {raw!r}") from None
            if not math.isfinite(x):
                raise MotorTableError(f"{path}:{n}: {col}: not a finite number: {raw!r}")
            if positive and not x > 0:
                raise MotorTableError(f"{path}:{n}: {col}: must be positive, got {raw}")
            if nonnegative and x < 0:
                raise MotorTableError(f"{path}:{n}: {col}: must not be negative, got {raw}")
            if at_most is not None and x > at_most:
                raise MotorTableError(f"{path}:{n}: {col}: must be at most {at_most:g}, got {raw}")
            return x

        kt = number("torque_constant", positive=True)
        r = number("resistance", nonnegative=True)
        tc = number("continuous_torque", positive=True)
        tp = number("peak_torque", positive=True)
        if tp < tc:
            raise MotorTableError(f"{path}:{n}: peak_torque: {tp:g} is below the continuous torque {tc:g}")
        w = number(speed_col, positive=True)
        if speed_col == "max_speed_rpm":
            w *= math.pi / 30.0
        g = number("gear_ratio", positive=True)
        eta = number("efficiency", positive=True, at_most=1.0)
        fr = number("friction", nonnegative=True, default=0.0) if "friction" in header else 0.0
        if fr >= tc:
            raise MotorTableError(f"{path}:{n}: friction: {fr:g} N m takes all of the continuous torque {tc:g} N m")
        key = (name, g)
        if key in seen:
            raise MotorTableError(f"{path}:{n}: name: {name!r} with gear ratio {g:g} is already at line {seen[key]}")
        seen[key] = n
        motors.append(Motor(name, kt, r, tc, tp, w, g, eta, fr, n))
    if not motors:
        raise MotorTableError(f"{path}: no motors (a header and no rows)")
    return motors


def electrical_energy(t: np.ndarray, tau: np.ndarray, qd: np.ndarray, motor: Motor) -> float:
    """Electrical energy (J) a drive draws over one joint's series ``tau``, ``qd`` at ``t``:
    ``∫ max(τ_m ω_m + (τ_m/K_t)² R, 0) dt``, with ``ω_m = G q̇``, ``τ_m = τ/(G η)`` while the
    drive does work on the load and ``τ η / G`` while the load back-drives it, plus the
    friction ``sign(q̇)``. No regeneration."""
    g, eta = motor.gear_ratio, motor.efficiency
    tm = np.where(tau * qd >= 0, tau / (g * eta), tau * eta / g) + motor.friction * np.sign(qd)
    p = tm * (g * qd) + (tm / motor.torque_constant) ** 2 * motor.resistance
    return float(np.trapezoid(np.clip(p, 0.0, None), t))


def electrical_energy_estimate(energy: np.ndarray, tau_rms: np.ndarray, speed_peak: np.ndarray, duration: float,
                               motor: Motor) -> np.ndarray:
    """An upper estimate of :func:`electrical_energy` from a run's summary (to the sampling
    of the run): the positive work through the gear, ``energy / η``, plus the copper loss of
    the RMS motor torque bounded as ``R T ((τ_rms / (G η) + friction) / K_t)²``, plus the
    friction's work at the peak speed over the whole run, ``friction G speed_peak T``."""
    g, eta = motor.gear_ratio, motor.efficiency
    current = (np.asarray(tau_rms) / (g * eta) + motor.friction) / motor.torque_constant
    return np.asarray(energy) / eta + motor.resistance * duration * current**2 + motor.friction * g * np.asarray(speed_peak) * duration


@dataclasses.dataclass
class Sizing:
    """The answer for one sweep and one motor table; see :func:`size`."""

    sweep: str
    joint_names: list[str]
    percentile: float
    margin: float
    runs: int
    failed: int
    #: joint → metric → the requirement (the metric's percentile across the runs)
    requirements: dict[str, dict[str, float]]
    #: rows: joint, metric, p50, p90, p95, p99, p100 (and the asked percentile)
    percentiles: Any
    #: rows: joint, motor, gear_ratio, the limits at the joint, margins, fits, electrical energy
    candidates: Any
    #: joint → the chosen candidate's row (a dict), or None when none fits
    choice: dict[str, dict | None]
    #: "series" (from the time series) or "summaries" (an upper estimate)
    electrical: str
    motors: list[Motor]
    #: the sweep's rows (a DataFrame), for plots
    rows: Any = None
    #: joint → (speeds, torques) of the torque-speed points drawn (|q̇|, |τ|)
    points: dict | None = None
    #: what ``baseline`` gave (another sweep sized on the same motors): its Sizing
    baseline: Sizing | None = None

    def comparison(self) -> dict[str, dict]:
        """Per joint, this sweep's requirements over the baseline's (``ratio``), each choice,
        and the joint whose requirement the change raises most (``"most"``)."""
        if self.baseline is None:
            return {}
        out: dict[str, dict] = {}
        for j in self.joint_names:
            mine, theirs = self.requirements[j], self.baseline.requirements[j]
            out[j] = {
                "ratio": {m: (mine[m] / theirs[m] if theirs[m] > 0 else None) for m in METRICS},
                "choice": _label(self.choice[j]),
                "baseline_choice": _label(self.baseline.choice[j]),
            }
        return out

    def to_dict(self) -> dict:
        d = {
            "sweep": self.sweep,
            "percentile": self.percentile,
            "margin_required": self.margin,
            "runs": self.runs,
            "failed_runs": self.failed,
            "electrical_energy": ("from the time series" if self.electrical == "series" else
                                  "upper estimate from the summaries (the sweep kept no series): energy/efficiency + "
                                  "copper loss of the RMS torque and the friction + friction at the peak speed, over the run"),
            "units": {"tau_peak": "N m", "tau_rms": "N m", "speed_peak": "rad/s", "power_peak": "W", "energy": "J",
                      "electrical_energy": "J", "margin": "limit / requirement - 1"},
            "joints": {},
        }
        for j in self.joint_names:
            cands = self.candidates[self.candidates["joint"] == j]
            d["joints"][j] = {
                "requirement": self.requirements[j],
                "choice": self.choice[j],
                "candidates": [_plain(r) for r in cands.to_dict("records")],
            }
        if self.baseline is not None:
            d["baseline"] = {"sweep": self.baseline.sweep, "requirements": self.baseline.requirements,
                             "choice": self.baseline.choice, "comparison": self.comparison()}
        return d

    def write(self, folder: str | os.PathLike, *, plots: bool = True) -> list[str]:
        """Write ``sizing.json``, ``candidates.csv``, ``percentiles.csv`` and (``plots``) the
        torque-speed figure (PNG and SVG) into ``folder``, all at once (a failure leaves the
        folder as it was). Returns the names written."""
        from ._files import atomic_write, staged_output

        with staged_output(folder) as stage:
            with atomic_write(stage / "sizing.json", encoding="utf-8") as f:
                json.dump(_plain(self.to_dict()), f, indent=2)
                f.write("\n")
            with atomic_write(stage / "candidates.csv", newline="", encoding="utf-8") as f:
                self.candidates.to_csv(f, index=False, float_format="%.6g", lineterminator="\n")
            with atomic_write(stage / "percentiles.csv", newline="", encoding="utf-8") as f:
                self.percentiles.to_csv(f, index=False, float_format="%.6g", lineterminator="\n")
            written = ["sizing.json", "candidates.csv", "percentiles.csv"]
            if plots:
                from . import plots as pl

                fig = torque_speed_figure(self)
                written += [p.name for p in pl.save(fig, stage / "torque_speed")]
        return written


def _label(row: dict | None) -> str | None:
    return None if row is None else f"{row['motor']} x{row['gear_ratio']:g}"


def _plain(x):
    """JSON-ready: numpy scalars as Python numbers, non-finite as None."""
    if isinstance(x, dict):
        return {k: _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    if isinstance(x, (np.bool_, bool)):
        return bool(x)
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        return float(x) if math.isfinite(x) else None
    return x


def size(sweep: str | os.PathLike, motors: str | os.PathLike | Sequence[Motor], *, percentile: float = 100.0,
         margin: float = 0.0, baseline: str | os.PathLike | None = None) -> Sizing:
    """Size each joint's drive from the sweep in folder ``sweep`` (complete) with the
    candidates of ``motors`` (a CSV path, or :class:`Motor` s).

    A joint's requirements are each metric's ``percentile`` across the sweep's runs (100: the
    largest run's); failed runs are left out. A candidate fits when each of its margins —
    ``limit / requirement - 1`` for the peak torque, the continuous torque against the RMS
    torque, and the speed — is at least ``margin``. The choice is the fitting candidate with
    the smallest motor (continuous torque at the motor), and for that motor the gear with the
    largest margin. ``baseline``: another sweep folder (a dry run of the same study) sized the
    same way, for :meth:`Sizing.comparison`."""
    from .sweeps import require_study_extras

    require_study_extras("hydroarm size")
    import pandas as pd

    from .sweeps import read

    if not (0.0 <= float(percentile) <= 100.0):
        raise ValueError(f"size: percentile must be within 0-100, got {percentile:g}")
    if not (math.isfinite(margin) and margin > -1.0):
        raise ValueError(f"size: margin must be above -1 (a fraction: 0.2 for 20 %), got {margin:g}")
    cands = read_motors(motors) if isinstance(motors, (str, os.PathLike)) else list(motors)
    if not cands:
        raise ValueError("size: no motors")
    df = read(sweep)
    m = df.attrs["sweep"]
    joints = list(m["joint_names"])
    ok = df["error"].isna().to_numpy() if "error" in df else np.ones(len(df), bool)
    rows = df[ok].reset_index(drop=True)
    if rows.empty:
        raise ValueError(f"{sweep}: every run of the sweep failed: nothing to size on")
    levels = sorted(set(PERCENTILES) | {float(percentile)})
    prow = []
    req: dict[str, dict[str, float]] = {}
    for j in joints:
        req[j] = {}
        for metric in METRICS:
            x = rows[f"{metric}.{j}"].to_numpy()
            p = np.percentile(x, levels)
            prow.append({"joint": j, "metric": metric, **{_pname(q): float(v) for q, v in zip(levels, p)}})
            req[j][metric] = float(np.percentile(x, percentile))
    percentiles = pd.DataFrame(prow)

    series_dir = Path(sweep) / "series"
    use_series = bool(m.get("series"))
    if use_series and not series_dir.is_dir():
        raise ValueError(f"{sweep}: the sweep kept time series (sweep.json), but series/ is missing")
    duration = float(m.get("duration", 10.0))
    elec = {}  # (joint index, candidate index) -> energy per kept run
    points: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    if use_series:
        elec, points = _from_series(Path(sweep), m, joints, cands, set(rows["run"].tolist()))
        order = rows["run"].to_numpy()
        elec = {k: v[order] for k, v in elec.items()}
    else:
        for jj, j in enumerate(joints):
            points[j] = (rows[f"speed_peak.{j}"].to_numpy(), rows[f"tau_peak.{j}"].to_numpy())
            for ci, c in enumerate(cands):
                elec[jj, ci] = electrical_energy_estimate(rows[f"energy.{j}"].to_numpy(), rows[f"tau_rms.{j}"].to_numpy(),
                                                          rows[f"speed_peak.{j}"].to_numpy(), duration, c)
    crow = []
    choice: dict[str, dict | None] = {}
    for jj, j in enumerate(joints):
        r = req[j]
        mine = []
        for ci, c in enumerate(cands):
            margins = {"peak": _margin(c.joint_peak, r["tau_peak"]), "continuous": _margin(c.joint_continuous, r["tau_rms"]),
                       "speed": _margin(c.joint_speed, r["speed_peak"])}
            binding = min(margins, key=margins.get)
            e = elec[jj, ci]
            row = {"joint": j, "motor": c.name, "gear_ratio": c.gear_ratio, "peak_limit": c.joint_peak,
                   "continuous_limit": c.joint_continuous, "speed_limit": c.joint_speed,
                   "margin_peak": margins["peak"], "margin_continuous": margins["continuous"], "margin_speed": margins["speed"],
                   "margin": margins[binding], "binding": binding, "fits": bool(margins[binding] >= margin),
                   "electrical_energy": float(np.percentile(e, percentile)), "electrical_energy_p50": float(np.percentile(e, 50)),
                   "_size": c.continuous_torque, "_order": ci}
            mine.append(row)
        fitting = [x for x in mine if x["fits"]]
        if fitting:
            best = min(fitting, key=lambda x: (x["_size"], -x["margin"], x["_order"]))
            choice[j] = {k: v for k, v in best.items() if not k.startswith("_")}
        else:
            choice[j] = None
        crow += mine
    candidates = pd.DataFrame(crow).drop(columns=["_size", "_order"])
    base = None
    if baseline is not None:
        base = size(baseline, cands, percentile=percentile, margin=margin)
        if base.joint_names != joints:
            raise ValueError(f"size: the baseline {baseline} has joints {', '.join(base.joint_names)}, not {', '.join(joints)}")
    return Sizing(sweep=str(sweep), joint_names=joints, percentile=float(percentile), margin=float(margin), runs=len(df),
                  failed=int((~ok).sum()), requirements=req, percentiles=percentiles, candidates=candidates, choice=choice,
                  electrical="series" if use_series else "summaries", motors=cands, rows=rows, points=points, baseline=base)


def _pname(q: float) -> str:
    return f"p{q:g}".replace(".", "_")


def _margin(limit: float, need: float) -> float:
    return math.inf if need <= 0 else limit / need - 1.0


def _from_series(folder: Path, m: dict, joints: list[str], cands: list[Motor], keep: set[int]):
    """Electrical energy per run for each joint and candidate, and the torque-speed points
    (at most 20 000 per joint, drawn evenly), from the sweep's series, chunk by chunk."""
    import pyarrow.parquet as pq

    from .sweeps import chunk_name

    runs = int(m["runs"])
    elec = {(jj, ci): np.full(runs, np.nan) for jj in range(len(joints)) for ci in range(len(cands))}
    pts = {j: ([], []) for j in joints}
    total = 0
    files = [folder / "series" / chunk_name(c) for c in range(int(m["chunks"]))]
    for path in files:
        try:
            t = pq.read_table(path).to_pandas()
        except Exception as e:  # noqa: BLE001
            raise ValueError(f"{path}: unreadable Parquet ({type(e).__name__}); run the sweep again to recompute it") from None
        total += len(t)
        for run, g in t.groupby("run", sort=True):
            if int(run) not in keep:
                continue
            time = g["t"].to_numpy()
            for jj, j in enumerate(joints):
                tau, qd = g[f"tau.{j}"].to_numpy(), g[f"qd.{j}"].to_numpy()
                for ci, c in enumerate(cands):
                    elec[jj, ci][int(run)] = electrical_energy(time, tau, qd, c)
    stride = max(1, total // 20000)
    for path in files:
        t = pq.read_table(path, columns=["run"] + [f"{f}.{j}" for f in ("qd", "tau") for j in joints]).to_pandas()
        t = t[t["run"].isin(keep)].iloc[::stride]
        for j in joints:
            pts[j][0].append(np.abs(t[f"qd.{j}"].to_numpy()))
            pts[j][1].append(np.abs(t[f"tau.{j}"].to_numpy()))
    points = {j: (np.concatenate(a), np.concatenate(b)) for j, (a, b) in pts.items()}
    return elec, points


def torque_speed_figure(s: Sizing):
    """One panel per joint: the sweep's torque-speed points (``|q̇|``, ``|τ|`` at the joint;
    each run's peak torque at its peak speed when no series were kept), the requirement
    (peak and RMS torque, speed), and every candidate's limits at the joint — peak torque to
    the speed limit (dashed), continuous torque (solid) — the chosen one heavier. The legend
    gives each one's limits; the axes follow the requirement (limits far above it run off
    the top)."""
    from . import plots as pl

    fig, axes = pl._figure(len(s.joint_names), height=2.3)
    for ax, j in zip(axes, s.joint_names):
        w, tq = s.points[j]
        r = s.requirements[j]
        label = "every sample of every run" if s.electrical == "series" else "each run's peak torque at its peak speed"
        ax.scatter(w, tq, s=4, color=pl.AIR, alpha=0.5, linewidths=0, label=label, rasterized=True)
        ax.plot([0, r["speed_peak"], r["speed_peak"]], [r["tau_peak"], r["tau_peak"], 0], color="black", linewidth=0.8,
                label=f"requirement, p{s.percentile:g}: {r['tau_peak']:.3g} N m, {r['speed_peak']:.3g} rad/s")
        ax.axhline(r["tau_rms"], color="black", linestyle=":", linewidth=0.9, label=f"RMS torque, p{s.percentile:g}: {r['tau_rms']:.3g} N m")
        chosen = s.choice[j]
        top, right = 1.3 * max(r["tau_peak"], r["tau_rms"], 1e-12), 1.6 * max(r["speed_peak"], 1e-12)
        rows = s.candidates[s.candidates["joint"] == j].to_dict("records")
        for k, row in enumerate(rows):
            is_chosen = chosen is not None and (row["motor"], row["gear_ratio"]) == (chosen["motor"], chosen["gear_ratio"])
            colour, lw = pl.PALETTE[k % len(pl.PALETTE)], 2.0 if is_chosen else 0.8
            ax.plot([0, row["speed_limit"], row["speed_limit"]], [row["peak_limit"], row["peak_limit"], 0], color=colour,
                    linestyle="--", linewidth=lw)
            ax.plot([0, row["speed_limit"]], [row["continuous_limit"], row["continuous_limit"]], color=colour, linewidth=lw,
                    label=f"{row['motor']} x{row['gear_ratio']:g}{' (chosen)' if is_chosen else '' if row['fits'] else ' (does not fit)'}: "
                          f"{row['peak_limit']:.3g} / {row['continuous_limit']:.3g} N m, {row['speed_limit']:.3g} rad/s")
            if is_chosen and row["continuous_limit"] < 4 * top:
                top = max(top, 1.1 * row["continuous_limit"])
        ax.set_xlim(0, right)
        ax.set_ylim(0, top)
        ax.set_ylabel("|torque| (N m)")
        ax.set_title(f"{j}: " + (f"{_label(chosen)}, margin {100 * chosen['margin']:.0f} % ({chosen['binding']})"
                                 if chosen else "no candidate fits"), loc="left")
        ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=6, frameon=False)
    axes[-1].set_xlabel("|speed| at the joint (rad/s)")
    for ax in axes:
        ax.tick_params(labelbottom=True)
    return pl._style(fig)


__all__ = ["METRICS", "MOTOR_COLUMNS", "Motor", "MotorTableError", "PERCENTILES", "Sizing", "electrical_energy",
           "electrical_energy_estimate", "read_motors", "size", "torque_speed_figure"]
