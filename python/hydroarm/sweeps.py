"""Design studies at scale: ``ha.sweep(spec, out)`` runs a grid or samples of variants of one
arm on Dask's ``distributed``, in chunks that each call :func:`hydroarm.simulate_batch`, and
writes one Parquet row per run (its parameters and its summary per joint) into ``out``.

    import hydroarm as ha
    df = ha.sweep("examples/sweep-lin2010.toml", "out/sweep")   # a pandas DataFrame
    df["tau_peak.elbow"].quantile(0.95)
    ha.read_sweep("out/sweep")                                  # the same, read back

The spec is a TOML file (``docs/sweeps.md``): ``[sweep]`` (the model, its fluid, the chunk
size, whether to keep the time series), ``[run]`` (the run settings, shaped like a model
file's ``[simulation]`` table, laid over the model's own), ``[[parameter]]`` tables (grids:
``values`` or ``start``/``stop``/``num``; samples: ``distribution`` = ``uniform``, ``normal``
or ``lognormal``, with bounds) and ``[sampling]`` (``method`` = ``random`` or ``lhs``,
``samples``, ``seed``). Its errors name the file, the line and the field.

The folder: ``sweep.json`` (the manifest: the spec's hash, the runs, the chunk size, the
version, whether the sweep is complete), ``chunk-00000.parquet``, ... (each written
atomically), and with ``series = true`` ``series/chunk-00000.parquet``, ... (one row per run
and sample). A sweep started again on its folder computes only the chunks that are missing;
a folder of another spec, Parquet files without a manifest or a corrupt chunk are refused.

This module is ``hydroarm.sweeps``; ``ha.sweep`` is its :func:`sweep` (a module named like the
function would shadow it in the package once imported).
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import hashlib
import itertools
import json
import math
import os
import re
import sys
import time
import tomllib
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

#: The manifest's ``format`` and this layout's version.
FORMAT = "hydroarm-sweep"
VERSION = 1
MANIFEST = "sweep.json"

#: The parameters a sweep knows by name (an arm's coefficient — ``cd``, ``ca``, ``cf``,
#: ``<link>.cd``, ``<link>.cylinder<k>.cd``, ``<link>.mass``, ``<link>.volume`` — goes to
#: :func:`hydroarm.parameters.with_parameters`), with their unit.
PARAMETERS = {
    "cd": "drag coefficient of every cylinder",
    "ca": "added-mass coefficient of every cylinder",
    "cf": "skin-friction coefficient of every cylinder",
    "payload.mass": "kg",
    "current.speed": "m/s, in the base x-y plane",
    "current.direction": "deg, from +x towards +y in the base frame",
    "current.x": "m/s, base frame",
    "current.y": "m/s, base frame",
    "current.z": "m/s, base frame",
    "fluid.density": "kg/m^3",
    "reference.amplitude_scale": "times the reference's amplitudes (about its offset or start)",
    "reference.frequency_scale": "times the reference's frequencies (a move's time divided by it)",
    "controller.bandwidth": "Hz, the default gains' bandwidth",
    "controller.damping": "the default gains' damping ratio",
}
_LOWER = {"payload.mass": (0.0, True), "current.speed": (0.0, True), "fluid.density": (0.0, False),
          "reference.amplitude_scale": (0.0, True), "reference.frequency_scale": (0.0, False),
          "controller.bandwidth": (0.0, False), "controller.damping": (0.0, False),
          "cd": (0.0, True), "ca": (0.0, True), "cf": (0.0, True)}

SWEEP_KEYS = ("model", "fluid", "chunk_size", "series", "retries")
SAMPLING_KEYS = ("method", "samples", "seed")
PARAMETER_KEYS = ("name", "values", "start", "stop", "num", "distribution", "low", "high", "mean", "std", "median", "sigma")
DISTRIBUTIONS = {"uniform": ("low", "high"), "normal": ("mean", "std"), "lognormal": ("median", "sigma")}
RUN_KEYS = ("duration", "dt", "integrator", "rtol", "atol", "initial_q", "initial_qd", "record_terms", "reference",
            "controller", "actuator", "vehicle")
#: The series a sweep keeps with ``series = true``, per joint (``<field>.<joint>``).
SERIES_FIELDS = ("q", "qd", "qdd", "tau", "q_ref")


class SpecError(ValueError):
    """A sweep spec that cannot be used: ``FILE:LINE: FIELD: fault``."""


class SweepFolderError(ValueError):
    """An output folder that is not this sweep's: refused, left as it is."""


# --------------------------------------------------------------------------------------------
# the spec


class _Lines:
    """The line of each table header and each key in a TOML text: ``("sweep", "model")``,
    ``("parameter", 2, "num")`` (the tables of an array counted from 0)."""

    def __init__(self, text: str):
        self.lines: dict[tuple, int] = {}
        arrays: dict[tuple, int] = {}
        table: tuple = ()
        for n, line in enumerate(text.splitlines(), start=1):
            s = line.strip()
            m = re.match(r"^(\[\[?)\s*([^\]]+?)\s*\]\]?", s)
            if m:
                path = tuple(k.strip().strip('"').strip("'") for k in m.group(2).split("."))
                if m.group(1) == "[[":
                    k = arrays.get(path, 0)
                    arrays[path] = k + 1
                    self.lines.setdefault(path, n)
                    path = (*path, k)
                elif len(path) > 1 and path[:1] in arrays:
                    # [parameter.sub] after [[parameter]]: a subtable of the last one
                    path = (path[0], arrays[path[:1]] - 1, *path[1:])
                table = path
                self.lines.setdefault(table, n)
                continue
            m = re.match(r'\s*("(?:[^"\\]|\\.)*"|[A-Za-z0-9_.-]+)\s*=', line)
            if m:
                key = tuple(k.strip('"') for k in m.group(1).split(".")) if not m.group(1).startswith('"') else (m.group(1).strip('"'),)
                self.lines.setdefault((*table, *key), n)

    def of(self, *path) -> int | None:
        path = tuple(path)
        while path:
            if path in self.lines:
                return self.lines[path]
            path = path[:-1]
        return None


@dataclasses.dataclass
class Parameter:
    """One ``[[parameter]]``: a grid (``values``) or a sampled one (``distribution``)."""

    name: str
    index: int  # its place among the [[parameter]] tables, from 0
    values: np.ndarray | None = None
    distribution: str | None = None
    args: dict = dataclasses.field(default_factory=dict)
    low: float | None = None
    high: float | None = None
    key: str = "values"  # the key that gave the grid: values, or start (start/stop/num)

    @property
    def sampled(self) -> bool:
        return self.distribution is not None

    def describe(self) -> dict:
        if not self.sampled:
            return {"name": self.name, "values": [float(v) for v in self.values]}
        return {"name": self.name, "distribution": self.distribution, **self.args,
                **({"low": self.low} if self.low is not None else {}), **({"high": self.high} if self.high is not None else {})}


@dataclasses.dataclass
class Spec:
    """A sweep, resolved: the arm, the run settings, the parameters and the table of runs.

    ``table`` is ``(runs, parameters)``, float64, in the order of ``columns``; run ``k`` is
    row ``k``. ``simulation`` is the ``[simulation]``-shaped dict every run starts from."""

    file: str
    model: str
    arm: Any
    fluid: dict | None
    simulation: dict
    parameters: list[Parameter]
    table: np.ndarray
    method: str | None
    samples: int | None
    seed: int | None
    chunk_size: int
    series: bool
    retries: int
    text: str | None = None

    @property
    def columns(self) -> list[str]:
        return [p.name for p in self.parameters]

    @property
    def runs(self) -> int:
        return int(self.table.shape[0])

    @property
    def chunks(self) -> int:
        return max(1, math.ceil(self.runs / self.chunk_size))

    def chunk_runs(self, c: int) -> range:
        return range(c * self.chunk_size, min(self.runs, (c + 1) * self.chunk_size))

    @functools.cached_property
    def model_text(self) -> str:
        return self.arm.to_toml()

    @functools.cached_property
    def hash(self) -> str:
        """SHA-256 of what decides the results: the model, the fluid, the run settings, the
        table of runs, the chunk size and whether series are kept."""
        h = hashlib.sha256()
        head = {"format": FORMAT, "version": VERSION, "model": self.model_text, "fluid": self.fluid,
                "simulation": self.simulation, "columns": self.columns, "chunk_size": self.chunk_size,
                "series": self.series}
        h.update(json.dumps(head, sort_keys=True).encode())
        h.update(np.ascontiguousarray(self.table, dtype="<f8").tobytes())
        return h.hexdigest()

    def variants(self, runs: Sequence[int] | range | None = None) -> list[dict]:
        """The :func:`hydroarm.simulate_batch` variants of these runs (all by default), to be
        run with ``spec=self.simulation`` on ``self.arm``."""
        runs = range(self.runs) if runs is None else runs
        return [_variant(self.arm, self.columns, self.table[k], self.simulation) for k in runs]

    def describe(self) -> dict:
        return {"file": self.file, "model": self.model, "fluid": self.fluid, "simulation": self.simulation,
                "parameters": [p.describe() for p in self.parameters],
                "sampling": None if self.method is None else {"method": self.method, "samples": self.samples, "seed": self.seed},
                "chunk_size": self.chunk_size, "series": self.series}


class _Where:
    """Words errors as ``FILE:LINE: FIELD: fault``."""

    def __init__(self, file: str, text: str | None):
        self.file = file
        self.lines = _Lines(text) if text is not None else None

    def __call__(self, path: tuple, fault: str) -> SpecError:
        field = ""
        for p in path:
            if isinstance(p, int):
                field += f"[{p + 1}]"
            else:
                field += ("." if field else "") + str(p)
        line = self.lines.of(*path) if self.lines else None
        at = f"{self.file}:{line}" if line else self.file
        return SpecError(f"{at}: {field}: {fault}")


def load_spec(spec: str | os.PathLike | dict | Spec) -> Spec:
    """Read and check a sweep spec: a TOML file's path, or the same as a dict. Raises
    :class:`SpecError` (a ``ValueError``) naming the file, the line and the field."""
    if isinstance(spec, Spec):
        return spec
    if isinstance(spec, dict):
        return _resolve(spec, "<spec>", None, Path.cwd())
    if not isinstance(spec, (str, os.PathLike)):
        raise TypeError(f"sweep: the spec is a path to a TOML file or a dict, not {type(spec).__name__}")
    from ._files import read_text

    path = Path(spec)
    text = read_text(path, SpecError)
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        m = re.search(r"\(at line (\d+), column (\d+)\)", str(e))
        where = f"{path}:{m.group(1)}" if m else str(path)
        raise SpecError(f"{where}: not valid TOML: {re.sub(r' [(]at line.*[)]', '', str(e))}") from None
    return _resolve(doc, str(path), text, path.parent)


def _number(where, path, x, *, integer=False, positive=False, nonnegative=False) -> float:
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        raise where(path, f"expected {'a whole number' if integer else 'a number'}, got {_shown(x)}")
    if integer and not isinstance(x, int):
        raise where(path, f"expected a whole number, got {x!r}")
    if not math.isfinite(x):
        raise where(path, f"expected a finite number, got {x!r}")
    if positive and not x > 0:
        raise where(path, f"must be positive, got {x!r}")
    if nonnegative and x < 0:
        raise where(path, f"must not be negative, got {x!r}")
    return x


def _shown(x) -> str:
    if isinstance(x, str):
        return f"the string {x!r}"
    if isinstance(x, dict):
        return "a table"
    if isinstance(x, list):
        return "an array"
    return repr(x)


def _table(where, path, x) -> dict:
    if not isinstance(x, dict):
        raise where(path, f"expected a table, got {_shown(x)}")
    return x


def _fluid_of(where, value):
    """The sweep's fluid: None (air), or a dict ``density, kinematic_viscosity, current``."""
    import hydroarm as ha

    path = ("sweep", "fluid")
    if isinstance(value, str):
        presets = {"air": None, "seawater": ha.SEAWATER, "freshwater": ha.FRESHWATER}
        if value not in presets:
            raise where(path, f"unknown fluid {value!r} (air, seawater, freshwater, or a table: density, kinematic_viscosity, current)")
        f = presets[value]
        return None if f is None else {"density": f.density, "kinematic_viscosity": f.kinematic_viscosity, "current": list(f.current)}
    t = _table(where, path, value)
    for k in t:
        if k not in ("density", "kinematic_viscosity", "current"):
            raise where((*path, k), "unknown key (density, kinematic_viscosity, current)")
    out = {"density": _number(where, (*path, "density"), t.get("density", ha.SEAWATER.density), positive=True),
           "kinematic_viscosity": _number(where, (*path, "kinematic_viscosity"), t.get("kinematic_viscosity", ha.SEAWATER.kinematic_viscosity), positive=True)}
    current = t.get("current", [0.0, 0.0, 0.0])
    if not isinstance(current, list) or len(current) != 3:
        raise where((*path, "current"), f"expected three numbers (m/s, base frame), got {_shown(current)}")
    out["current"] = [float(_number(where, (*path, "current"), c)) for c in current]
    return out


def _fluid(d: dict | None):
    import hydroarm as ha

    return None if d is None else ha.Fluid(density=d["density"], kinematic_viscosity=d["kinematic_viscosity"], current=d["current"])


def _resolve(doc: dict, file: str, text: str | None, folder: Path) -> Spec:
    import hydroarm as ha
    from . import simulation as sim

    where = _Where(file, text)
    for key in doc:
        if key not in ("sweep", "run", "sampling", "parameter"):
            raise where((key,), "unknown table (sweep, run, sampling, parameter)")
    s = _table(where, ("sweep",), doc.get("sweep", {}))
    for key in s:
        if key not in SWEEP_KEYS:
            raise where(("sweep", key), f"unknown key ({', '.join(SWEEP_KEYS)})")
    if "model" not in s:
        raise where(("sweep",), "missing key 'model' (a built-in name such as \"lin2010\", or a model file's path)")
    model = s["model"]
    if not isinstance(model, str) or not model:
        raise where(("sweep", "model"), f"expected a built-in name or a path, got {_shown(model)}")
    name = model
    if model not in ha.builtin_models():
        p = Path(model)
        p = p if p.is_absolute() else folder / p
        if not p.is_file():
            raise where(("sweep", "model"), f"no built-in model of that name and no file {p} "
                        f"(built-in: {', '.join(ha.builtin_models())})")
        name = str(p)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ha.ModelWarning)
        arm = ha.load(name)
    if arm.floating:
        raise where(("sweep", "model"), f"{model!r} floats (a vehicle): sweeps take fixed-base arms for now")
    fluid = _fluid_of(where, s["fluid"]) if "fluid" in s else (
        None if arm.fluid is None else {"density": arm.fluid.density, "kinematic_viscosity": arm.fluid.kinematic_viscosity,
                                        "current": list(arm.fluid.current)})
    own = sim.model_spec(arm)  # the model file's [simulation] table
    arm = arm.with_fluid(_fluid(fluid))
    chunk_size = int(_number(where, ("sweep", "chunk_size"), s.get("chunk_size", 16), integer=True, positive=True))
    retries = int(_number(where, ("sweep", "retries"), s.get("retries", 2), integer=True, nonnegative=True))
    series = s.get("series", False)
    if not isinstance(series, bool):
        raise where(("sweep", "series"), f"expected true or false, got {_shown(series)}")

    # the run settings: [run] laid over the model's [simulation] (a table key by key, a reference whole)
    run = _table(where, ("run",), doc.get("run", {}))
    for key in run:
        if key not in RUN_KEYS:
            raise where(("run", key), f"unknown key ({', '.join(RUN_KEYS)})")
    simulation = dict(own)
    simulation.pop("vehicle", None)
    for key, value in run.items():
        if key in ("controller", "actuator") and isinstance(value, dict) and isinstance(simulation.get(key), dict):
            simulation[key] = {**simulation[key], **value}
        else:
            simulation[key] = value
    ctl = simulation.get("controller")
    if "dt" in run and isinstance(ctl, dict) and "rate" not in run.get("controller", {}) and "rate" in ctl:
        # a new step: the controller follows it (as `hydroarm simulate --dt`)
        simulation["controller"] = {k: v for k, v in ctl.items() if k != "rate"}
    if isinstance(simulation.get("controller"), dict) and "bandwidth" in run.get("controller", {}):
        simulation["controller"] = {k: v for k, v in simulation["controller"].items()
                                    if k not in ("kp", "kd", "ki") or k in run["controller"]}
    if "reference" not in simulation:
        raise where(("run",), f"no reference: the model {model!r} has no [simulation.reference]; give [run.reference]")
    simulation.setdefault("record_terms", False)  # a sweep keeps no breakdown: faster runs
    if simulation.get("integrator", "rk4") == "rk4":
        simulation.pop("rtol", None)
        simulation.pop("atol", None)

    params = _parameters(where, doc.get("parameter", []), arm, simulation, fluid)
    grid = [p for p in params if not p.sampled]
    sampled = [p for p in params if p.sampled]
    sampling = _table(where, ("sampling",), doc.get("sampling", {}))
    for key in sampling:
        if key not in SAMPLING_KEYS:
            raise where(("sampling", key), f"unknown key ({', '.join(SAMPLING_KEYS)})")
    method = samples = seed = None
    if sampled:
        method = sampling.get("method", "lhs")
        if method not in ("random", "lhs"):
            raise where(("sampling", "method"), f"unknown method {method!r} (random, lhs: Latin hypercube)")
        if "samples" not in sampling:
            raise where(("sampling",), f"missing key 'samples': how many draws of the sampled parameters ({', '.join(p.name for p in sampled)})")
        samples = int(_number(where, ("sampling", "samples"), sampling["samples"], integer=True, positive=True))
        seed = int(_number(where, ("sampling", "seed"), sampling.get("seed", 0), integer=True, nonnegative=True))
    elif sampling:
        raise where(("sampling",), "no [[parameter]] has a distribution: there is nothing to sample")
    draws = _draw(sampled, method, samples, seed) if sampled else np.zeros((1, 0))
    points = list(itertools.product(*[p.values for p in grid])) or [()]
    table = np.empty((len(points) * draws.shape[0], len(params)))
    gi = [params.index(p) for p in grid]
    si = [params.index(p) for p in sampled]
    for g, point in enumerate(points):
        rows = slice(g * draws.shape[0], (g + 1) * draws.shape[0])
        for j, v in zip(gi, point):
            table[rows, j] = v
        for k, j in enumerate(si):
            table[rows, j] = draws[:, k]
    for j, p in enumerate(params):
        _check_range(where, p, table[:, j], arm)
    spec = Spec(file=file, model=model, arm=arm, fluid=fluid, simulation=simulation, parameters=params, table=table,
                method=method, samples=samples, seed=seed, chunk_size=chunk_size, series=series, retries=retries, text=text)
    # the first run, through the core: a bad run setting is told against the spec, not by a worker
    try:
        sim.simulate_batch(arm, spec.variants([0]), spec=simulation)
    except ha.SimulationError:
        pass  # a run that fails is recorded as failed, not refused
    except ValueError as e:
        msg = re.sub(r"^run 0: ", "", str(e))
        field = re.match(r"([a-z_]+(?:\.[a-z_]+)*)", msg)
        if field and field.group(1).split(".")[0] in RUN_KEYS:
            path = ("run", *field.group(1).split("."))
            msg = msg[len(field.group(1)):].lstrip(": ") if msg[len(field.group(1)):].startswith(":") else msg
        else:
            path = ("run",)
        raise where(path, msg) from None
    return spec


def _parameters(where, tables, arm, simulation, fluid) -> list[Parameter]:
    if not isinstance(tables, list) or not all(isinstance(t, dict) for t in tables):
        raise where(("parameter",), "expected [[parameter]] tables")
    out: list[Parameter] = []
    seen: dict[str, int] = {}
    for k, t in enumerate(tables):
        at = ("parameter", k)
        for key in t:
            if key not in PARAMETER_KEYS:
                raise where((*at, key), f"unknown key ({', '.join(PARAMETER_KEYS)})")
        name = t.get("name")
        if not isinstance(name, str) or not name:
            raise where(at, "missing key 'name' (cd, ca, payload.mass, current.speed, ...: docs/sweeps.md)")
        if name in seen:
            raise where((*at, "name"), f"{name!r} is already parameter[{seen[name] + 1}]")
        seen[name] = k
        p = Parameter(name=name, index=k)
        kinds = [x for x in ("values", "start", "distribution") if x in t]
        if len(kinds) != 1:
            raise where(at, "give one of: values = [...], start/stop/num (a grid), or a distribution (samples)")
        if "values" in t:
            for x in ("stop", "num", "low", "high", "mean", "std", "median", "sigma"):
                if x in t:
                    raise where((*at, x), "not with 'values' (a grid of the values given)")
            v = t["values"]
            if not isinstance(v, list) or not v:
                raise where((*at, "values"), f"expected a non-empty array of numbers, got {_shown(v)}")
            p.values = np.array([float(_number(where, (*at, "values"), x)) for x in v])
        elif "start" in t:
            for x in ("stop", "num"):
                if x not in t:
                    raise where(at, f"missing key {x!r} (a grid: start, stop, num)")
            for x in ("low", "high", "mean", "std", "median", "sigma"):
                if x in t:
                    raise where((*at, x), "not with a grid (start, stop, num)")
            a = float(_number(where, (*at, "start"), t["start"]))
            b = float(_number(where, (*at, "stop"), t["stop"]))
            n = int(_number(where, (*at, "num"), t["num"], integer=True, positive=True))
            p.values = np.linspace(a, b, n)
            p.key = "start" if a <= b else "stop"
        else:
            d = t["distribution"]
            if d not in DISTRIBUTIONS:
                raise where((*at, "distribution"), f"unknown distribution {d!r} (uniform, normal, lognormal)")
            p.distribution = d
            needed = DISTRIBUTIONS[d]
            for x in ("mean", "std", "median", "sigma"):
                if x in t and x not in needed:
                    raise where((*at, x), f"not a parameter of the {d} distribution ({', '.join(needed)}; bounds low, high)")
            if d == "uniform":
                for x in ("low", "high"):
                    if x not in t:
                        raise where(at, f"missing key {x!r} (a uniform distribution: low, high)")
            else:
                for x in needed:
                    if x not in t:
                        raise where(at, f"missing key {x!r} (a {d} distribution: {', '.join(needed)}; bounds low, high)")
                    p.args[x] = float(_number(where, (*at, x), t[x], positive=x in ("std", "sigma", "median")))
            for x in ("low", "high"):
                if x in t:
                    setattr(p, x, float(_number(where, (*at, x), t[x])))
            if p.low is not None and p.high is not None and not p.low < p.high:
                raise where((*at, "high"), f"must be above low ({p.low:g}), got {p.high:g}")
            if d == "lognormal" and p.high is not None and p.high <= 0:
                raise where((*at, "high"), f"a lognormal value is positive: high must be too, got {p.high:g}")
        _check_name(where, p, arm, simulation, fluid, seen)
        out.append(p)
    names = set(seen)
    if names & {"current.speed", "current.direction"} and names & {"current.x", "current.y", "current.z"}:
        k = min(seen[n] for n in names & {"current.x", "current.y", "current.z"})
        raise where(("parameter", k, "name"), "the current is given either by speed and direction or by x, y, z, not both")
    return out


#: A joint's drive parameters (``<joint>.viscous``, ...): the runs' ``actuator``, per joint.
DRIVE = ("viscous", "coulomb", "rotor_inertia", "gear_ratio")


def _is_drive_parameter(name: str) -> bool:
    return "." in name and name.rsplit(".", 1)[1] in DRIVE


def _is_arm_parameter(name: str) -> bool:
    """A name for :func:`hydroarm.parameters.with_parameters` (the arm's model file)."""
    if name in ("cd", "ca", "cf"):
        return True
    return ("." in name and name.split(".", 1)[0] not in ("payload", "current", "fluid", "reference", "controller")
            and not _is_drive_parameter(name))


def _check_name(where, p, arm, simulation, fluid, seen) -> None:
    at = ("parameter", p.index, "name")
    name = p.name
    if name.startswith(("current.", "fluid.")) and fluid is None:
        raise where(at, f"{name}: the arm is dry (sweep.fluid = \"air\"): there is no water to change")
    if name.startswith("reference.") and name not in PARAMETERS:
        raise where(at, f"unknown reference parameter {name!r} (reference.amplitude_scale, reference.frequency_scale)")
    if name.startswith("controller.") and name not in PARAMETERS:
        raise where(at, f"unknown controller parameter {name!r} (controller.bandwidth, controller.damping)")
    if name.startswith(("current.", "fluid.")) and name not in PARAMETERS:
        raise where(at, f"unknown parameter {name!r} (current.speed, current.direction, current.x, current.y, current.z, fluid.density)")
    if name.startswith("reference."):
        kind = simulation["reference"].get("kind") if isinstance(simulation["reference"], dict) else None
        if kind not in ("sine", "sines", "quintic", "waypoints"):
            raise where(at, f"{name}: the run's reference has no kind this can scale ({kind!r})")
    if _is_drive_parameter(name):
        joint = name.rsplit(".", 1)[0]
        if joint not in arm.joint_names:
            raise where(at, f"{name}: no joint {joint!r} (joints: {', '.join(arm.joint_names)})")
        return
    if name.startswith("payload.") and name != "payload.mass":
        return  # payload.volume and the like: the arm's model file (with_parameters)
    if not _is_arm_parameter(name) and name not in PARAMETERS:
        raise where(at, f"unknown parameter {name!r} ({', '.join(PARAMETERS)}, or <link>.cd, <link>.cylinder<k>.cd, "
                        f"<link>.mass, <link>.volume, <joint>.viscous, <joint>.coulomb, <joint>.rotor_inertia, <joint>.gear_ratio)")


def _check_range(where, p: Parameter, values: np.ndarray, arm) -> None:
    at = ("parameter", p.index)
    lo, hi = float(values.min()), float(values.max())
    if p.name in _LOWER:
        bound, inclusive = _LOWER[p.name]
        if lo < bound or (lo == bound and not inclusive):
            key = "low" if p.sampled else p.key
            what = "sampled values go" if p.sampled else "values go"
            raise where((*at, key), f"{p.name}: {what} down to {lo:g}; it must be {'at least' if inclusive else 'above'} "
                        f"{bound:g}" + (" (give low = ...)" if p.sampled else ""))
    if _is_drive_parameter(p.name):
        if lo < 0 or (p.name.endswith(".gear_ratio") and lo <= 0):
            raise where((*at, "low" if p.sampled else p.key), f"{p.name}: values go down to {lo:g}; it must be "
                        f"{'positive' if p.name.endswith('.gear_ratio') else 'at least 0'}")
        return
    if _is_arm_parameter(p.name) or p.name.startswith("payload."):
        positive = values[values > 0] if p.name == "payload.mass" else values
        if p.name == "payload.mass" and arm.payload() is None:
            raise where((*at, "name"), f"payload.mass: the model has no [payload] to change")
        for v in sorted({float(positive.min()), float(positive.max())} if positive.size else set()):
            try:
                _with_parameters(arm, {p.name: v})
            except ImportError as e:
                raise where((*at, "name"), f"{p.name}: needs hydroarm.parameters.with_parameters ({e})") from None
            except (ValueError, KeyError) as e:
                # (the rewritten model file's own place means nothing to the spec's reader)
                fault = re.sub(rf"^{re.escape(arm.file)}(:\d+)?: ", "", str(e))
                raise where((*at, "name"), f"{p.name} = {v:g}: {fault}") from None


def _with_parameters(arm, values: dict):
    from .parameters import with_parameters

    return with_parameters(arm, values, quiet=True)


def _draw(params: list[Parameter], method: str, samples: int, seed: int) -> np.ndarray:
    """``(samples, len(params))`` draws: uniform numbers in (0, 1) — independent (random) or
    one in each of ``samples`` equal strata per parameter, the strata shuffled (Latin
    hypercube) — through each distribution's inverse CDF, within its bounds."""
    rng = np.random.default_rng(seed)
    d = len(params)
    if method == "random":
        u = rng.random((samples, d))
    else:
        u = np.empty((samples, d))
        for j in range(d):
            u[:, j] = (rng.permutation(samples) + rng.random(samples)) / samples
    u = np.clip(u, 1e-12, 1.0 - 1e-12)
    out = np.empty_like(u)
    for j, p in enumerate(params):
        out[:, j] = _inverse_cdf(p, u[:, j])
    return out


def _inverse_cdf(p: Parameter, u: np.ndarray) -> np.ndarray:
    from statistics import NormalDist

    if p.distribution == "uniform":
        return p.low + u * (p.high - p.low)
    if p.distribution == "normal":
        loc, scale = p.args["mean"], p.args["std"]
    else:
        loc, scale = math.log(p.args["median"]), p.args["sigma"]
    z = NormalDist()

    def std(x):  # a bound in the standard normal's coordinate
        if x is None:
            return None
        if p.distribution == "lognormal":
            return -math.inf if x <= 0 else (math.log(x) - loc) / scale
        return (x - loc) / scale

    a = std(p.low)
    b = std(p.high)
    fa = 0.0 if a is None or a == -math.inf else z.cdf(a)
    fb = 1.0 if b is None else z.cdf(b)
    x = np.array([z.inv_cdf(min(max(fa + v * (fb - fa), 1e-300), 1 - 1e-16)) for v in u])
    x = loc + scale * x
    if p.distribution == "lognormal":
        x = np.exp(x)
    if p.low is not None:
        x = np.maximum(x, p.low)
    if p.high is not None:
        x = np.minimum(x, p.high)
    return x


# --------------------------------------------------------------------------------------------
# one run's variant


def _scaled_reference(ref: dict, amplitude: float, frequency: float) -> dict:
    ref = json.loads(json.dumps(ref))
    kind = ref.get("kind")

    def times(x, s):
        return [v * s for v in x] if isinstance(x, list) else x * s

    if kind == "sine":
        ref["amplitude"] = times(ref["amplitude"], amplitude)
        ref["frequency"] = times(ref["frequency"], frequency)
    elif kind == "sines":
        ref["terms"] = [[{**term, "amplitude": term["amplitude"] * amplitude, "frequency": term["frequency"] * frequency}
                         for term in joint] for joint in ref["terms"]]
    elif kind == "quintic":
        start, goal = ref["start"], ref["goal"]
        if isinstance(start, list) or isinstance(goal, list):
            n = len(start) if isinstance(start, list) else len(goal)
            start = start if isinstance(start, list) else [start] * n
            goal = goal if isinstance(goal, list) else [goal] * n
            ref["goal"] = [s + amplitude * (g - s) for s, g in zip(start, goal)]
        else:
            ref["goal"] = start + amplitude * (goal - start)
        ref["move_time"] = ref["move_time"] / frequency
        ref["t_start"] = ref.get("t_start", 0.0) / frequency
    elif kind == "waypoints":
        q0 = ref["q"][0]
        ref["q"] = [[a + amplitude * (b - a) for a, b in zip(q0, row)] for row in ref["q"]]
        ref["t"] = [t / frequency for t in ref["t"]]
    return ref


def _variant(arm, columns: Sequence[str], values, simulation: dict) -> dict:
    """The :func:`hydroarm.simulate_batch` variant of one run: the arm's changes (through
    ``with_parameters``), its fluid, its reference and its controller."""
    import hydroarm as ha

    values = {c: float(v) for c, v in zip(columns, values)}
    v: dict = {}
    coefficients = {c: x for c, x in values.items() if _is_arm_parameter(c) or c.startswith("payload.")}
    if coefficients.get("payload.mass") == 0.0:
        # no mass: the arm without its payload (the model file takes only a positive mass)
        del coefficients["payload.mass"]
        v["payload"] = None
    if coefficients:
        v["arm"] = _with_parameters(arm, coefficients)
    drives = {c: x for c, x in values.items() if _is_drive_parameter(c)}
    if drives:
        act = dict(simulation.get("actuator", {}))
        n = len(arm.joint_names)
        for c, x in drives.items():
            joint, key = c.rsplit(".", 1)
            old = act.get(key, {"gear_ratio": 1.0, "coulomb_velocity": 0.05}.get(key, 0.0))
            old = list(old) if isinstance(old, list) else [old] * n
            old[arm.joint_names.index(joint)] = x
            act[key] = old
        v["actuator"] = act
    current_keys = {c for c in values if c.startswith("current.")}
    if current_keys or "fluid.density" in values:
        f = arm.fluid
        current = list(f.current)
        if current_keys & {"current.speed", "current.direction"}:
            speed = values.get("current.speed", math.hypot(current[0], current[1]))
            heading = values.get("current.direction", math.degrees(math.atan2(current[1], current[0])))
            a = math.radians(heading)
            current = [speed * math.cos(a), speed * math.sin(a), current[2]]
        for k, axis in enumerate("xyz"):
            if f"current.{axis}" in values:
                current[k] = values[f"current.{axis}"]
        if "fluid.density" in values:
            v["fluid"] = ha.Fluid(density=values["fluid.density"], kinematic_viscosity=f.kinematic_viscosity, current=current)
        else:
            v["current"] = current
    a, fr = values.get("reference.amplitude_scale", 1.0), values.get("reference.frequency_scale", 1.0)
    if a != 1.0 or fr != 1.0:
        v["reference"] = _scaled_reference(simulation["reference"], a, fr)
    if "controller.bandwidth" in values or "controller.damping" in values:
        ctl = simulation.get("controller", {})
        ctl = dict(ctl) if isinstance(ctl, dict) else {"kind": ctl}
        for k in ("kp", "kd", "ki"):
            ctl.pop(k, None)
        for k in ("bandwidth", "damping"):
            if f"controller.{k}" in values:
                ctl[k] = values[f"controller.{k}"]
        v["controller"] = ctl
    return v


# --------------------------------------------------------------------------------------------
# a chunk: the task a worker runs

_ARMS: dict[str, Any] = {}


def _base_arm(model_text: str, file: str, fluid: dict | None):
    """The sweep's arm in this process, rebuilt once from its model file's text."""
    import warnings

    import hydroarm as ha

    key = hashlib.sha256(json.dumps([model_text, fluid], sort_keys=True).encode()).hexdigest()
    if key not in _ARMS:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ha.ModelWarning)
            _ARMS.clear()
            _ARMS[key] = ha.loads(model_text, file).with_fluid(_fluid(fluid))
    return _ARMS[key]


def summaries_from_series(run) -> dict[str, np.ndarray]:
    """A run's summary (:data:`hydroarm.simulation.SUMMARY_NAMES`, each ``(n,)``) from its
    series, as the core computes it (``docs/simulation.md``)."""
    p = run.tau * run.qd
    e = run.q_ref - run.q
    return {
        "tau_peak": np.abs(run.tau).max(0),
        "tau_rms": np.sqrt((run.tau**2).mean(0)),
        "speed_peak": np.abs(run.qd).max(0),
        "power_peak": np.abs(p).max(0),
        "energy": np.trapezoid(np.clip(p, 0, None), run.t, axis=0),
        "error_peak": np.abs(e).max(0),
        "error_rms": np.sqrt((e**2).mean(0)),
    }


def run_chunk(task: dict) -> dict:
    """Run one chunk (the task each worker gets): ``task`` holds the model's text, the fluid,
    the run settings, the parameter columns, the chunk's rows and its first run's number.
    Returns ``run`` (the runs' numbers), the summary as ``<metric>`` → ``(runs, n)``,
    ``error`` (per run: ``None`` or why it failed) and, with series, ``series`` (columns)."""
    import hydroarm as ha
    from . import simulation as sim

    arm = _base_arm(task["model_text"], task["file"], task["fluid"])
    rows = np.asarray(task["rows"], dtype=float).reshape(len(task["runs"]), -1)
    runs = list(task["runs"])
    variants = []
    for k, row in zip(runs, rows):
        try:
            variants.append(_variant(arm, task["columns"], row, task["simulation"]))
        except ValueError as e:
            raise ValueError(f"run {k}: {e}") from None
    n = arm.dof
    summary = {name: np.full((len(runs), n), np.nan) for name in sim.SUMMARY_NAMES}
    errors: list[str | None] = [None] * len(runs)
    series_runs: list[tuple[int, Any]] = []

    def batch(idx):
        vs = [variants[i] for i in idx]
        if task["series"]:
            results = sim.simulate_batch(arm, vs, summary=False, spec=task["simulation"])
            for i, r in zip(idx, results):
                for name, x in summaries_from_series(r).items():
                    summary[name][i] = x
                series_runs.append((i, r))
        else:
            s = sim.simulate_batch(arm, vs, spec=task["simulation"])
            for name in sim.SUMMARY_NAMES:
                summary[name][idx] = s[name]

    try:
        try:
            batch(list(range(len(runs))))
        except ha.SimulationError:
            # one run failed: run them one by one, recording which
            series_runs.clear()
            for i in range(len(runs)):
                try:
                    batch([i])
                except ha.SimulationError as e:
                    errors[i] = re.sub(r"^run \d+: ", "", str(e))
    except ValueError as e:
        m = re.match(r"^run (\d+): (.*)", str(e), re.S)
        raise ValueError(f"run {runs[int(m.group(1))]}: {m.group(2)}" if m else str(e)) from None
    out = {"run": np.asarray(runs, dtype=np.int64), "summary": summary, "error": errors, "joint_names": list(arm.joint_names)}
    if task["series"]:
        series_runs.sort(key=lambda x: x[0])
        cols: dict[str, list] = {"run": [], "t": []}
        for f in SERIES_FIELDS:
            for j in arm.joint_names:
                cols[f"{f}.{j}"] = []
        for i, r in series_runs:
            cols["run"].append(np.full(len(r.t), runs[i], dtype=np.int64))
            cols["t"].append(r.t)
            for f in SERIES_FIELDS:
                a = getattr(r, f)
                for jj, j in enumerate(arm.joint_names):
                    cols[f"{f}.{j}"].append(a[:, jj])
        out["series"] = {k: (np.concatenate(v) if v else np.zeros(0, dtype=np.int64 if k == "run" else float)) for k, v in cols.items()}
    return out


# --------------------------------------------------------------------------------------------
# the folder


def chunk_name(c: int) -> str:
    return f"chunk-{c:05d}.parquet"


def _manifest(spec: Spec, complete: bool, started: float) -> dict:
    import hydroarm as ha

    return {
        "format": FORMAT,
        "version": VERSION,
        "hydroarm": ha.__version__,
        "hash": spec.hash,
        "complete": complete,
        "runs": spec.runs,
        "chunk_size": spec.chunk_size,
        "chunks": spec.chunks,
        "series": spec.series,
        "model": spec.arm.name,
        "joint_names": list(spec.arm.joint_names),
        "joint_types": list(spec.arm.joint_types),
        "parameters": spec.columns,
        "metrics": list(ha.simulation.SUMMARY_NAMES),
        "duration": float(spec.simulation.get("duration", 10.0)),
        "dt": float(spec.simulation.get("dt", 1e-3)),
        "units": {"tau_peak": "N m", "tau_rms": "N m", "speed_peak": "rad/s", "power_peak": "W", "energy": "J",
                  "error_peak": "rad", "error_rms": "rad", **{c: PARAMETERS.get(c, "") for c in spec.columns}},
        "started": time.strftime("%Y-%m-%dT%H:%M:%S%z", time.localtime(started)),
        **({"finished": time.strftime("%Y-%m-%dT%H:%M:%S%z")} if complete else {}),
        "spec": spec.describe(),
    }


class _Folder:
    """The sweep's output folder, checked and locked: new (made, manifest written) or this
    spec's (its valid chunks kept); anything else refused."""

    def __init__(self, folder: Path, spec: Spec):
        self.folder, self.spec = folder, spec
        self.done: set[int] = set()
        self.lock = None

    def _refuse(self, fault: str) -> SweepFolderError:
        return SweepFolderError(f"{self.folder}: {fault}")

    def check(self) -> None:
        """Refuse a folder that is not this sweep's, before anything is computed or written."""
        f = self.folder
        if f.exists() and not f.is_dir():
            raise self._refuse("exists and is not a folder")
        if not f.exists():
            return
        manifest = f / MANIFEST
        entries = [p for p in f.iterdir() if not p.name.startswith(".")]
        if not manifest.exists():
            if any(p.suffix == ".parquet" for p in f.rglob("*.parquet")):
                raise self._refuse("holds Parquet files but no sweep.json: not a hydroarm sweep folder (refused, left as it is)")
            if entries:
                raise self._refuse("is not empty and holds no sweep.json: not a sweep folder (give an empty or new folder)")
            return
        try:
            m = json.loads(manifest.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
            raise self._refuse(f"sweep.json is unreadable ({e}): not a hydroarm sweep manifest (refused, left as it is)") from None
        if not isinstance(m, dict) or m.get("format") != FORMAT:
            raise self._refuse("sweep.json is not a hydroarm sweep manifest (refused, left as it is)")
        if not isinstance(m.get("version"), int) or m["version"] > VERSION:
            raise self._refuse(f"sweep.json has layout version {m.get('version')!r}; this hydroarm reads {VERSION}")
        if m.get("hash") != self.spec.hash:
            raise self._refuse(f"holds another sweep (spec hash {str(m.get('hash'))[:12]}, this spec's {self.spec.hash[:12]}): "
                               f"give another output folder, or delete this one to start again")
        import hydroarm as ha

        if m.get("hydroarm") != ha.__version__:
            raise self._refuse(f"was started by hydroarm {m.get('hydroarm')} (this is {ha.__version__}): finish it with that "
                               f"version, or start again in another folder")
        expected = {chunk_name(c) for c in range(self.spec.chunks)}
        for p in sorted(f.rglob("*.parquet")):
            rel = p.relative_to(f)
            if p.name.startswith("."):
                continue
            top = rel.parts[0]
            if not ((len(rel.parts) == 1 and rel.name in expected) or (self.spec.series and top == "series" and len(rel.parts) == 2 and rel.name in expected)):
                raise self._refuse(f"{rel}: not a chunk of this sweep (refused, left as it is)")
        for c in range(self.spec.chunks):
            main = f / chunk_name(c)
            ser = f / "series" / chunk_name(c)
            ok_series = True
            if self.spec.series and ser.exists():
                self._check_chunk(ser, c, series=True)
            elif self.spec.series:
                ok_series = False
            if main.exists():
                self._check_chunk(main, c, series=False)
                if ok_series:
                    self.done.add(c)

    def _check_chunk(self, path: Path, c: int, series: bool) -> None:
        import pyarrow.parquet as pq

        rel = path.relative_to(self.folder)
        try:
            meta = pq.read_metadata(path)
            kv = {k.decode(): v.decode() for k, v in (meta.metadata or {}).items()}
            if kv.get("hydroarm.sweep.hash") != self.spec.hash or kv.get("hydroarm.sweep.chunk") != str(c):
                raise self._refuse(f"{rel}: a chunk of another sweep (refused; delete it to have it recomputed)")
            runs = pq.read_table(path, columns=["run"]).column("run").to_numpy()
        except SweepFolderError:
            raise
        except Exception as e:  # noqa: BLE001 - any fault of the file itself
            raise self._refuse(f"{rel}: unreadable Parquet ({type(e).__name__}: {str(e).splitlines()[0] if str(e) else ''}); "
                               f"delete it to have the chunk recomputed") from None
        want = np.asarray(self.spec.chunk_runs(c))
        got = np.unique(runs) if series else runs
        if not np.array_equal(got, want):
            raise self._refuse(f"{rel}: holds runs {_span(got)}, not this chunk's {_span(want)}; delete it to have it recomputed")

    @contextlib.contextmanager
    def locked(self, started: float):
        """Make the folder, lock it against a second sweep writing into it, and write the
        manifest (``complete: false``) if it is new."""
        import fcntl

        from ._files import atomic_write

        self.folder.mkdir(parents=True, exist_ok=True)
        lock = open(self.folder / ".sweep.lock", "a")
        try:
            try:
                fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                raise self._refuse("another sweep is writing into this folder") from None
            for p in list(self.folder.glob(".chunk-*.tmp")) + list((self.folder / "series").glob(".chunk-*.tmp")):
                with contextlib.suppress(OSError):
                    p.unlink()  # a killed sweep's temporary file
            manifest = self.folder / MANIFEST
            if manifest.exists():
                try:
                    started = time.mktime(time.strptime(json.loads(manifest.read_text())["started"][:19], "%Y-%m-%dT%H:%M:%S"))
                except (KeyError, ValueError):
                    pass
            else:
                with atomic_write(manifest, encoding="utf-8") as fh:
                    json.dump(_manifest(self.spec, False, started), fh, indent=2)
                    fh.write("\n")
            self.started = started
            yield self
        finally:
            lock.close()

    def write_chunk(self, c: int, result: dict) -> None:
        """Write a chunk's files, each atomically: the series first, then the row file, whose
        presence marks the chunk done."""
        import pyarrow as pa
        import pyarrow.parquet as pq

        from ._files import atomic_write

        meta = {"hydroarm.sweep.hash": self.spec.hash, "hydroarm.sweep.chunk": str(c)}
        if self.spec.series:
            t = pa.table({k: pa.array(v) for k, v in result["series"].items()})
            t = t.replace_schema_metadata(meta)
            with atomic_write(self.folder / "series" / chunk_name(c), "wb") as fh:
                pq.write_table(t, fh, compression="zstd")
        t = chunk_table(self.spec, c, result).replace_schema_metadata(meta)
        with atomic_write(self.folder / chunk_name(c), "wb") as fh:
            pq.write_table(t, fh, compression="zstd")
        self.done.add(c)

    def finish(self) -> None:
        from ._files import atomic_write

        with atomic_write(self.folder / MANIFEST, encoding="utf-8") as fh:
            json.dump(_manifest(self.spec, True, self.started), fh, indent=2)
            fh.write("\n")


def _span(a) -> str:
    a = np.asarray(a)
    return "none" if a.size == 0 else f"{a.min()}-{a.max()} ({a.size})"


def chunk_table(spec: Spec, c: int, result: dict):
    """A chunk's rows as an Arrow table: ``run``, the parameters, ``<metric>.<joint>``, ``error``."""
    import pyarrow as pa

    from .simulation import SUMMARY_NAMES

    runs = np.asarray(spec.chunk_runs(c))
    if not np.array_equal(result["run"], runs):
        raise RuntimeError(f"chunk {c}: the worker returned runs {_span(result['run'])}, not {_span(runs)}")
    cols: dict[str, Any] = {"run": pa.array(runs, type=pa.int64())}
    for j, name in enumerate(spec.columns):
        cols[name] = pa.array(spec.table[runs, j], type=pa.float64())
    for m in SUMMARY_NAMES:
        for jj, joint in enumerate(result["joint_names"]):
            cols[f"{m}.{joint}"] = pa.array(result["summary"][m][:, jj], type=pa.float64())
    cols["error"] = pa.array(result["error"], type=pa.string())
    return pa.table(cols)


def _task(spec: Spec, c: int) -> dict:
    runs = spec.chunk_runs(c)
    return {"model_text": spec.model_text, "file": spec.arm.file, "fluid": spec.fluid, "simulation": spec.simulation,
            "columns": spec.columns, "rows": spec.table[runs.start:runs.stop].tolist(), "runs": list(runs),
            "series": spec.series}


# --------------------------------------------------------------------------------------------
# running


class _Progress:
    """``sweep: 12/40 chunks, 384/1280 runs, 0:12, about 0:30 left`` on stderr, redrawn in
    place; silent unless asked for and stderr is a terminal."""

    def __init__(self, spec: Spec, done: set[int], enabled: bool):
        self.spec, self.total = spec, spec.chunks
        self.done0 = len(done)
        self.done = len(done)
        self.runs = sum(len(spec.chunk_runs(c)) for c in done)
        self.start = time.perf_counter()
        self.enabled = enabled and sys.stderr.isatty()
        self.drawn = False

    def update(self, c: int) -> None:
        self.done += 1
        self.runs += len(self.spec.chunk_runs(c))
        if not self.enabled:
            return
        el = time.perf_counter() - self.start
        rate = (self.done - self.done0) / el if el > 0 else 0.0
        left = (self.total - self.done) / rate if rate > 0 else float("nan")
        clock = lambda s: "?" if not math.isfinite(s) else f"{int(s) // 60}:{int(s) % 60:02d}"  # noqa: E731
        width = 24
        full = int(round(width * self.done / self.total))
        sys.stderr.write(f"\rsweep [{'#' * full}{'.' * (width - full)}] {self.done}/{self.total} chunks, "
                         f"{self.runs}/{self.spec.runs} runs, {clock(el)}, about {clock(left)} left ")
        sys.stderr.flush()
        self.drawn = True

    def close(self) -> None:
        if self.drawn:
            sys.stderr.write("\n")
            sys.stderr.flush()


def _cpus() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1


@contextlib.contextmanager
def _client(scheduler: str | None, workers: int | None):
    """A Dask client: on ``scheduler`` (an address, ``tcp://HOST:PORT``), or on a
    ``LocalCluster`` of ``workers`` processes (default: one per core) on the loopback, each
    with one Dask thread and an equal share of the cores for the engine's own threads."""
    import logging

    from distributed import Client, LocalCluster

    if scheduler is not None:
        if workers is not None:
            raise ValueError("sweep: workers= is for the local cluster; a scheduler's workers are its own")
        try:
            client = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError) as e:
            raise ValueError(f"sweep: cannot reach the Dask scheduler at {scheduler}: {e}") from None
        try:
            yield client
        finally:
            client.close()
        return
    cpus = _cpus()
    n = cpus if workers is None else int(workers)
    if n < 1:
        raise ValueError(f"sweep: workers must be at least 1, got {workers}")
    threads = max(1, cpus // n)
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address="127.0.0.1:0",
                           silence_logs=logging.ERROR, env={"RAYON_NUM_THREADS": str(threads)})
    try:
        client = Client(cluster)
        try:
            yield client
        finally:
            client.close()
    finally:
        cluster.close()


def require_study_extras(what: str) -> None:
    """Raise a one-line ``ValueError`` when the ``study`` extras (Dask, pyarrow, pandas) are
    not installed: the main job's install leaves them out."""
    import importlib.util

    missing = [m for m in ("dask", "distributed", "pyarrow", "pandas") if importlib.util.find_spec(m) is None]
    if missing:
        raise ValueError(f"{what} needs the study extras ({', '.join(missing)} missing): "
                         "bash scripts/setup.sh study, or pip install 'hydroarm[study]'")


def sweep(spec, out, *, scheduler: str | None = None, workers: int | None = None, progress: bool = True):
    """Run the sweep ``spec`` (a TOML file's path, a dict of the same, or a :class:`Spec`)
    into the folder ``out`` and return its rows as a pandas ``DataFrame`` (one per run:
    ``run``, the parameters, ``<metric>.<joint>`` for :data:`hydroarm.simulation.SUMMARY_NAMES`,
    ``error``: ``None``, or why the run failed).

    The chunks run on a Dask ``LocalCluster`` of ``workers`` processes on the loopback
    (default: one per core), or on the cluster whose scheduler is at ``scheduler``. A folder
    that already holds this spec's sweep is resumed: only its missing chunks are computed. A
    folder of another spec, Parquet files without a manifest, or a corrupt chunk is refused
    (``ValueError``, one line) and left as it is. ``progress``: a progress line on stderr
    when it is a terminal.
    """
    require_study_extras("hydroarm sweep")
    spec = load_spec(spec)
    folder = _Folder(Path(out), spec)
    folder.check()  # refuse a folder that is not this sweep's before anything else
    missing = [c for c in range(spec.chunks) if c not in folder.done]
    new = not (Path(out) / MANIFEST).exists()
    with contextlib.ExitStack() as stack:
        # the cluster first: a scheduler that cannot be reached leaves no folder behind
        client = stack.enter_context(_client(scheduler, workers)) if missing else None
        made = not Path(out).exists()
        try:
            with folder.locked(time.time()):
                folder.check()  # again, under the lock
                missing = [c for c in range(spec.chunks) if c not in folder.done]
                if missing:
                    _compute(spec, folder, missing, client, progress)
                folder.finish()
        except BaseException:
            if new and not folder.done:
                # nothing computed: take back the manifest (and the folder, if made here)
                for name in (MANIFEST, ".sweep.lock"):
                    with contextlib.suppress(OSError):
                        (Path(out) / name).unlink()
                if made:
                    with contextlib.suppress(OSError):
                        Path(out).rmdir()
            raise
    return read(out)


def _compute(spec: Spec, folder: _Folder, missing: list[int], client, progress) -> None:
    from distributed import as_completed

    bar = _Progress(spec, folder.done, progress)
    futures = {}
    try:
        for c in missing:
            fut = client.submit(run_chunk, _task(spec, c), key=f"hydroarm-sweep-{spec.hash[:16]}-{c:05d}",
                                retries=spec.retries, pure=False)
            futures[fut] = c
        for fut in as_completed(list(futures)):
            c = futures[fut]
            try:
                result = fut.result()
            except ValueError as e:
                raise ValueError(f"{spec.file}: {e}") from None
            except Exception as e:  # a worker that died too often, a lost scheduler
                raise RuntimeError(f"chunk {c} failed ({type(e).__name__}: {e}); the {len(folder.done)} chunks written "
                                   f"are kept: run the sweep again to compute the rest") from None
            folder.write_chunk(c, result)
            bar.update(c)
    finally:
        for fut in futures:
            fut.cancel()
        bar.close()


def read(folder: str | os.PathLike, *, allow_incomplete: bool = False):
    """A sweep folder's rows as a pandas ``DataFrame``, ordered by run; its manifest in
    ``df.attrs["sweep"]``. Refuses (``ValueError``, one line) a folder that is not a sweep, or
    one not complete (unless ``allow_incomplete``: the chunks written so far)."""
    require_study_extras("reading a sweep")
    import pandas as pd
    import pyarrow.parquet as pq

    folder = Path(folder)
    manifest = folder / MANIFEST
    if not folder.is_dir():
        raise SweepFolderError(f"{folder}: no such folder")
    try:
        m = json.loads(manifest.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise SweepFolderError(f"{folder}: no sweep.json: not a hydroarm sweep folder") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise SweepFolderError(f"{folder}: sweep.json is unreadable ({e})") from None
    if not isinstance(m, dict) or m.get("format") != FORMAT:
        raise SweepFolderError(f"{folder}: sweep.json is not a hydroarm sweep manifest")
    files = [folder / chunk_name(c) for c in range(int(m["chunks"]))]
    present = [p for p in files if p.exists()]
    if not m.get("complete") or len(present) < len(files):
        if not allow_incomplete:
            raise SweepFolderError(f"{folder}: the sweep is not complete ({len(present)} of {len(files)} chunks): run it again "
                                   f"to compute the rest")
    tables = []
    for p in present:
        try:
            tables.append(pq.read_table(p))
        except Exception as e:  # noqa: BLE001
            raise SweepFolderError(f"{p}: unreadable Parquet ({type(e).__name__}); delete it and run the sweep again") from None
    if tables:
        import pyarrow as pa

        df = pa.concat_tables(tables).to_pandas()
    else:
        df = pd.DataFrame()
    if not df.empty:
        df = df.sort_values("run", kind="stable").reset_index(drop=True)
        if not allow_incomplete and not np.array_equal(df["run"].to_numpy(), np.arange(int(m["runs"]))):
            raise SweepFolderError(f"{folder}: the chunks do not hold runs 0-{int(m['runs']) - 1} once each")
    df.attrs["sweep"] = m
    return df


def read_series(folder: str | os.PathLike, runs: Sequence[int] | None = None):
    """The time series a sweep kept (``series = true``) as a pandas ``DataFrame``: ``run``,
    ``t``, ``<field>.<joint>`` for ``q, qd, qdd, tau, q_ref``; all runs, or those in ``runs``."""
    import pyarrow.dataset as ds

    folder = Path(folder)
    d = folder / "series"
    if not d.is_dir():
        raise SweepFolderError(f"{folder}: no series/ (the sweep kept no time series: series = true in [sweep])")
    dataset = ds.dataset(sorted(str(p) for p in d.glob("chunk-*.parquet")), format="parquet")
    flt = None if runs is None else ds.field("run").isin([int(r) for r in runs])
    return dataset.to_table(filter=flt).to_pandas()


__all__ = ["FORMAT", "MANIFEST", "PARAMETERS", "Parameter", "SERIES_FIELDS", "Spec", "SpecError", "SweepFolderError",
           "chunk_name", "load_spec", "read", "read_series", "run_chunk", "summaries_from_series", "sweep"]
