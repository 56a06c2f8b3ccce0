"""hydroarm: dynamics and simulation of underwater manipulators.

Load an arm, put it in water, ask for its torques::

    import hydroarm as ha
    arm = ha.load("lin2010")                 # the seed arm, in sea water
    dry = arm.with_fluid(None)               # the same arm in air
    tau = arm.inverse_dynamics(q, qd, qdd)   # (n,) or (N, n)

Units are SI, angles radians; frames and sign conventions are in ``docs/notation.md``.
"""

from ._core import (
    INERTIAL_PARAMETER_NAMES,
    TERM_NAMES,
    Arm,
    Fluid,
    ModelError,
    ModelWarning,
    SimulationError,
    builtin_models,
    builtin_source,
    loads,
)
from . import _core, _toml

from .simulation import (
    BREAKDOWN_NAMES,
    PID,
    Actuator,
    ComputedTorque,
    PDFeedforward,
    Quintic,
    SimulationResult,
    Sine,
    Sines,
    Waypoints,
    simulate,
    simulate_batch,
)

__version__ = "0.1.0"


def load(model, *, package_paths=None, hydro=None, args=None, root=None, floating_base=None) -> Arm:
    """Load an arm: a built-in name (``"lin2010"``), a model file (``.toml``), or a URDF or
    xacro file (``.urdf``, ``.xacro``, ``.urdf.xacro``). A path may be a ``str`` or any
    ``os.PathLike``.

    For URDF and xacro only: ``package_paths`` (``{"NAME": DIR}`` or ``["NAME=DIR"]``)
    resolves ``$(find NAME)``; ``hydro`` is the hydro sidecar with the wet properties
    (default: ``NAME.hydro.toml`` beside the file); ``args`` are xacro arguments; ``root``
    is the link to take as the base, its subtree only (an arm off its vehicle);
    ``floating_base=True`` makes the root link a vehicle free in the world (Pinocchio's
    free-flyer ``q`` and ``v``, ``docs/vehicle.md``). See ``docs/urdf.md``.

    A model file floats when it has a ``[vehicle]`` table; ``floating_base`` then need not be
    given (``False`` is refused: the file says otherwise).
    """
    import os

    from . import urdf

    if isinstance(model, os.PathLike):
        model = os.fspath(model)
    if not isinstance(model, str):
        raise TypeError(f"load() takes a model name or a path, not {type(model).__name__}")
    if urdf.is_urdf(model):
        return urdf.load(model, package_paths=package_paths, hydro=hydro, args=args, root=root,
                         floating_base=bool(floating_base))
    for given, what in ((package_paths, "package_paths"), (hydro, "hydro"), (args, "args"), (root, "root")):
        if given is not None:
            raise ValueError(f"load(): {what}= applies to URDF and xacro files only, not to {model!r}")
    arm = _core.load(model)
    if floating_base is not None and bool(floating_base) != arm.floating:
        has = "has" if arm.floating else "has no"
        raise ValueError(f"load(): floating_base={floating_base!r}, but {model!r} {has} [vehicle] table (a model file says "
                         f"whether its base floats)")
    return arm


def _to_toml(self) -> str:
    """The arm's model file (TOML text): ``source``, or for an arm loaded from a URDF the
    model file the importer made of it. See ``docs/export.md``."""
    from .export import to_toml

    return to_toml(self)


def _to_urdf(self) -> str:
    """The arm as a URDF (text) with UUV Simulator's plugin block; what a URDF cannot hold
    is in ``hydroarm.export.urdf_sidecar(arm)``. See ``docs/export.md``."""
    from .export import to_urdf

    return to_urdf(self)


def _to_mjcf(self) -> str:
    """The arm as an MJCF model for MuJoCo (text). See ``docs/export.md``."""
    from .export import to_mjcf

    return to_mjcf(self)


# the exporters are Python, attached to the compiled class (imported on first use)
def _arm_from_model_file(text: str, file: str) -> Arm:
    """An arm rebuilt from its model file (what a pickled arm holds)."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ModelWarning)  # said when it was first loaded
        return loads(text, file)


def _reduce(self):
    # an arm pickles (and copies) as its model file: Dask, multiprocessing's spawn and
    # copy.deepcopy rebuild it from that, an arm with the same dynamics
    return (_arm_from_model_file, (self.to_toml(), self.file))


Arm.to_toml, Arm.to_urdf, Arm.to_mjcf = _to_toml, _to_urdf, _to_mjcf
Arm.__reduce__ = _reduce
Arm.__copy__ = lambda self: self  # an arm is immutable: a copy is itself
Arm.__deepcopy__ = lambda self, memo: _arm_from_model_file(self.to_toml(), self.file)
for _f, _name in ((_to_toml, "to_toml"), (_to_urdf, "to_urdf"), (_to_mjcf, "to_mjcf")):
    _f.__name__ = _name
    _f.__qualname__ = f"Arm.{_name}"
del _f, _name


#: Sea water at 15 °C (1025 kg/m³, 1.19e-6 m²/s).
SEAWATER = Fluid.seawater()
#: Fresh water at 20 °C (998.2 kg/m³, 1.004e-6 m²/s).
FRESHWATER = Fluid.freshwater()

__all__ = [
    "Actuator",
    "Arm",
    "BREAKDOWN_NAMES",
    "ComputedTorque",
    "PDFeedforward",
    "PID",
    "Quintic",
    "SimulationResult",
    "Sine",
    "Sines",
    "Waypoints",
    "simulate",
    "simulate_batch",
    "Fluid",
    "ModelError",
    "ModelWarning",
    "SimulationError",
    "SEAWATER",
    "FRESHWATER",
    "TERM_NAMES",
    "INERTIAL_PARAMETER_NAMES",
    "identify",
    "design_excitation",
    "with_parameters",
    "builtin_models",
    "builtin_source",
    "load",
    "loads",
    "symbolic",
    "sweep",
    "read_sweep",
    "size",
]


def __getattr__(name):
    # SymPy is heavy: import the symbolic layer on first use of ``ha.symbolic``.
    if name == "symbolic":
        import importlib

        return importlib.import_module(".symbolic", __name__)
    if name in ("identify", "design_excitation"):
        from . import identification

        return getattr(identification, name)
    if name == "with_parameters":
        from .parameters import with_parameters

        return with_parameters
    # Dask, pandas and pyarrow (the ``study`` extras) on first use of a study's names
    if name == "sweep":
        from .sweeps import sweep

        return sweep
    if name == "read_sweep":
        from .sweeps import read

        return read
    if name == "size":
        from .sizing import size

        return size
    raise AttributeError(f"module 'hydroarm' has no attribute {name!r}")
