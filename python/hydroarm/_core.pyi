"""Type stubs of the compiled engine (``hydroarm._core``), re-exported by ``hydroarm``.

Conventions used throughout (``docs/notation.md``):

- SI units: m, kg, s, N, N·m; angles in radians.
- ``n`` is the number of joints. A state argument is ``(n,)`` for one state or ``(N, n)`` for
  a batch of ``N`` states; the result then has a leading ``N`` too. Batches run in parallel
  with the GIL released.
- Spatial vectors are ``[angular; linear]``. "Base frame" is the frame the arm is mounted in
  (gravity and current are given in it).
- Arguments must be real numbers (int or float arrays, lists); any other dtype, a wrong
  shape or a non-finite value raises ``ValueError`` naming the argument.
"""

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

TERM_NAMES: list[str]
"""Names of the parts of :meth:`Arm.torque_terms`, in order."""
INERTIAL_PARAMETER_NAMES: list[str]
"""A body's ten inertial parameters, in the order of :meth:`Arm.regressor`'s columns and
:meth:`Arm.inertial_parameters`: ``mass, mx, my, mz, ixx, ixy, iyy, ixz, iyz, izz``."""

BREAKDOWN_NAMES: list[str]
"""Names of the parts of a simulation's torque breakdown: :data:`TERM_NAMES`, then the drives'
reflected rotor inertia and friction."""

class ModelError(ValueError):
    """A model file or model that cannot be used: the message names the file, the line, the
    field and the fault."""

class ModelWarning(UserWarning):
    """A suspicious but usable value in a model file (a centre of mass far outside its link,
    a coefficient out of its physical range, a density in the wrong units), issued once per
    load as ``FILE:LINE: FIELD: what``; :attr:`Arm.warnings` keeps the same lines."""

class SimulationError(RuntimeError):
    """A simulation that could not go on (for example a state that stopped being finite):
    the message names the time and the joint."""

class Fluid:
    """A fluid at rest or in a uniform, steady current.

    ``density`` in kg/m³, ``kinematic_viscosity`` in m²/s (used where a drag coefficient
    follows the Reynolds number), ``current`` in m/s in the base frame. The defaults are sea
    water at 15 °C with no current.
    """

    def __init__(
        self,
        density: float = 1025.0,
        kinematic_viscosity: float = 1.19e-6,
        current: ArrayLike | None = None,
    ) -> None: ...
    @staticmethod
    def seawater() -> Fluid:
        """Sea water at 15 °C: 1025 kg/m³, 1.19e-6 m²/s, no current."""
    @staticmethod
    def freshwater() -> Fluid:
        """Fresh water at 20 °C: 998.2 kg/m³, 1.004e-6 m²/s, no current."""
    @property
    def density(self) -> float:
        """kg/m³."""
    @property
    def kinematic_viscosity(self) -> float:
        """m²/s."""
    @property
    def current(self) -> tuple[float, float, float]:
        """m/s, base frame."""
    def with_current(self, current: ArrayLike) -> Fluid:
        """A copy with another current (m/s, base frame): any sequence of three numbers."""

class Arm:
    """An arm, read-only: a kinematic tree of bodies (a serial chain, or branches such as
    a gripper's jaws), fixed links merged into their parents. Get one with :func:`load` or
    :func:`loads`; every method computes from the state it is given and leaves the arm
    unchanged."""

    @property
    def dof(self) -> int:
        """Number of moving joints ``n``."""
    @property
    def nq(self) -> int:
        """Number of position coordinates: ``n``, or ``7 + n`` on a floating base."""
    @property
    def nv(self) -> int:
        """Number of velocity coordinates (the length of ``qd``, ``qdd`` and ``tau``): ``n``,
        or ``6 + n`` on a floating base."""
    @property
    def floating(self) -> bool:
        """Whether the base floats (a vehicle, ``[vehicle]``): ``q`` starts with its position in
        the world and unit quaternion ``x y z w``, ``v`` with its body-frame ``[v; ω]``."""
    def held_still(self) -> Arm:
        """The arm with its vehicle held still at the origin (a fixed base)."""
    def vehicle(self) -> dict | None:
        """The vehicle of a floating base (name, mass, com, volume, cob, added_mass in Fossen's
        order, thrusters), or ``None``."""
    @property
    def link_names(self) -> list[str]:
        """The moving bodies' link names, body order (fixed links are merged: see
        :attr:`frame_names`)."""
    @property
    def parents(self) -> list[int]:
        """Each body's parent body, ``-1`` for the base (``parents[i] < i``)."""
    @property
    def frame_names(self) -> list[str]:
        """Every named frame: each body's own (its link's name), the merged fixed links',
        ``"tool"`` and the model file's ``[[frame]]`` tables."""
    def frames(self) -> list[dict[str, Any]]:
        """Per frame: ``name``, ``body`` (the body it is fixed on, ``-1`` for the base) and
        ``placement`` (4×4, in that body's frame)."""
    def frame_pose(self, q: ArrayLike, frame: str) -> NDArray[np.float64]:
        """The named frame in the base frame, ``(4, 4)`` (or ``(N, 4, 4)``)."""
    @property
    def name(self) -> str:
        """Model name."""
    @property
    def joint_names(self) -> list[str]:
        """Moving joints' names, body order (a joint has its link's name)."""
    @property
    def joint_types(self) -> list[str]:
        """``"revolute"``, ``"continuous"`` (q in rad) or ``"prismatic"`` (q in m), body order."""
    @property
    def fluid(self) -> Fluid | None:
        """The fluid the arm is in; None for vacuum or air (whose forces are neglected)."""
    @property
    def gravity_vector(self) -> tuple[float, float, float]:
        """Gravitational acceleration, m/s², base frame."""
    @property
    def source(self) -> str | None:
        """The model file's TOML text."""
    @property
    def file(self) -> str:
        """The model file: a path, ``<builtin NAME>`` or the name given to :func:`loads`."""
    @property
    def warnings(self) -> list[str]:
        """Suspicious but usable values found at load (each names its field)."""
    @property
    def tool(self) -> list[list[float]]:
        """The tool frame in the frame of the body it is fixed on, 4×4 homogeneous transform."""
    def links(self) -> list[dict[str, Any]]:
        """Per link: ``name``, ``mass`` (kg), ``com`` (m, link frame), ``inertia`` (kg m²,
        about the centre of mass, link axes), ``volume`` (m³), ``cob`` (m, link frame),
        ``cylinders`` (``from``, ``to``, ``diameter``, ``cd``, ``ca``, ``cf``), ``lumped``
        (``placement`` 4×4 in the link frame; ``added_mass``, ``linear_damping`` 6×6 and
        ``quadratic_damping`` (6), Fossen's order ``[u, v, w, p, q, r]``), and the 6×6
        ``rigid_inertia`` and ``added_mass`` about the link origin, ``[angular; linear]``
        (the cylinders' and lumped bodies' added mass together)."""
    @property
    def mount(self) -> list[list[float]]:
        """Where the base frame is in the world, 4×4 (the model file's ``[base]``; identity by
        default). Every other pose and vector of the arm is in the base frame."""
    def to_toml(self) -> str:
        """The arm's model file (TOML text); see ``docs/export.md``."""
    def to_urdf(self) -> str:
        """The arm as a URDF with UUV Simulator's plugin block; see ``docs/export.md``."""
    def to_mjcf(self) -> str:
        """The arm as an MJCF model for MuJoCo; see ``docs/export.md``."""
    def joints(self) -> list[dict[str, Any]]:
        """Per joint: ``name``, ``type``, ``pre`` and ``post`` (4×4), ``axis`` (unit, in the
        frame after ``pre``), ``offset`` and ``S`` (motion subspace, link frame). Link ``i``
        sits in its parent at ``pre · J(q + offset) · post``."""
    def payload(self) -> dict[str, Any] | None:
        """The payload at its frame (the tool's unless ``[payload] frame`` names another):
        ``mass``, ``com``, ``inertia``, ``volume``, ``cob`` (in that frame), or None."""
    def with_fluid(self, fluid: Fluid | None) -> Arm:
        """A copy of the arm in ``fluid``, or in vacuum/air with ``None``."""
    def without_payload(self) -> Arm:
        """A copy of the arm without its payload."""
    def inverse_dynamics(
        self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, fext: ArrayLike | None = None
    ) -> NDArray[np.float64]:
        """Joint torques (N·m) or forces (N), ``tau = D'(q) qdd + H(q, qd) + G(q) + T(q, qd)``:
        rigid links, payload, buoyancy, added mass and drag, relative to the current.
        ``fext`` are external wrenches ``[moment; force]`` on each link, link frame, about
        the link origin: ``(n, 6)`` (or ``(N, n, 6)`` for a batch)."""
    def mass_matrix(self, q: ArrayLike) -> NDArray[np.float64]:
        """The joint-space mass matrix ``D'(q)`` with the added mass, ``(n, n)`` (or
        ``(N, n, n)``); symmetric positive definite."""
    def regressor(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> NDArray[np.float64]:
        """The inertial regressor ``Y(q, qd, qdd)``, ``(n, 10 n)`` (or ``(N, n, 10 n)``): ten
        columns per body in the order of ``INERTIAL_PARAMETER_NAMES``, so that
        ``Y @ arm.inertial_parameters().ravel()`` is the torque the arm needs in vacuum (the
        fluid's forces are not in it). A fixed base only."""
    def inertial_parameters(self) -> NDArray[np.float64]:
        """Each body's ten inertial parameters, link and payload together, ``(n, 10)``:
        mass (kg), first moment ``m c`` (kg m) and inertia about the body origin (kg m²),
        body coordinates, in the order of ``INERTIAL_PARAMETER_NAMES``."""
    def forward_dynamics(
        self, q: ArrayLike, qd: ArrayLike, tau: ArrayLike, fext: ArrayLike | None = None
    ) -> NDArray[np.float64]:
        """Joint accelerations under ``tau`` (articulated-body algorithm, added mass inside
        the articulated inertias)."""
    def gravity(self, q: ArrayLike) -> NDArray[np.float64]:
        """``G(q)``: torques that hold the arm still against weight and buoyancy, payload
        included."""
    def bias(self, q: ArrayLike, qd: ArrayLike) -> NDArray[np.float64]:
        """``H(q, qd)``: Coriolis and centrifugal torques of the rigid links and the added
        mass (in a current, the added-mass terms in the relative velocity remain at
        ``qd = 0``). No weight, no drag."""
    def drag(self, q: ArrayLike, qd: ArrayLike) -> NDArray[np.float64]:
        """``T(q, qd)``: torques that overcome strip-theory drag (zero in vacuum)."""
    def base_wrench(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> NDArray[np.float64]:
        """The wrench ``[moment; force]`` (N·m, N) the arm applies to the vehicle it is
        mounted on, base frame, about the base origin: ``(6,)`` or ``(N, 6)``. On a floating
        base the links welded to it are the vehicle's, and the states are ``nq``/``nv``."""
    def forward_kinematics(self, q: ArrayLike) -> NDArray[np.float64]:
        """Poses of every link frame, then the tool frame, in the base frame: 4×4
        homogeneous transforms, ``(n + 1, 4, 4)`` (or ``(N, n + 1, 4, 4)``)."""
    def tool_pose(self, q: ArrayLike) -> NDArray[np.float64]:
        """The tool frame in the base frame, ``(4, 4)`` (or ``(N, 4, 4)``)."""
    def jacobian(self, q: ArrayLike, frame: str | None = None) -> NDArray[np.float64]:
        """Geometric Jacobian of a named frame (the tool's by default, or with None), base frame, rows
        ``[ω; v]`` (angular velocity, velocity of the frame's origin): ``(6, n)`` (or
        ``(N, 6, n)``); columns of joints that do not move the frame are zero."""
    def torque_terms(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> dict[str, NDArray[np.float64]]:
        """The torques by origin, summing to :meth:`inverse_dynamics`: ``rigid_inertia``
        (``M(q) qdd`` of the links), ``rigid_coriolis``, ``gravity`` (the links' weight),
        ``buoyancy`` (the links'), ``added_mass`` (all its terms), ``drag`` and ``payload``
        (its inertia, weight and buoyancy). Each ``(n,)`` or ``(N, n)``."""

def load(model: str) -> Arm:
    """Load a built-in model by name (``"lin2010"``) or a ``.toml`` model file by path.
    Raises :class:`ModelError` naming the file, line, field and fault; issues a
    :class:`ModelWarning` (``warnings.warn``) for each suspicious value."""

def loads(text: str, name: str = "<string>") -> Arm:
    """Load a model from TOML text; ``name`` labels it in error messages and warnings."""

def lane_width() -> int:
    """States a batch runs side by side in SIMD lanes on this CPU: ``HYDROARM_LANES``, or the
    fastest width measured at the first call (8 with AVX-512 or in two AVX2 vectors, 4 with
    AVX2, 2, or 1)."""

def lane_kind() -> str:
    """``lane_width`` in words, with the instructions, e.g. ``"8 lanes (AVX-512)"``."""

def builtin_models() -> list[str]:
    """Names of the built-in models."""

def builtin_source(name: str) -> str:
    """The TOML text of a built-in model."""

def parse_toml(text: str, name: str) -> dict[str, Any]:
    """A model file's text as a TOML document, by the model loader's own parser (TOML 1.1);
    errors are ``ModelError`` naming ``name``, the line and the field (``hydroarm._toml``)."""

def simulate_batch(arms: list[Arm], specs: list[dict[str, Any]], summary: bool = True) -> Any:
    """Many runs in parallel: ``arms[k]`` under ``specs[k]``. With ``summary``, a dict of
    ``SUMMARY_NAMES`` → ``(runs, n)`` arrays; else a list of ``simulate``'s dicts."""

SUMMARY_NAMES: list[str]

def simulate(arm: Arm, spec: dict[str, Any], progress: Any = None) -> dict[str, Any]:
    """The rollout in the engine, as ``spec`` (a dict shaped like the model file's
    ``[simulation]`` table, ``docs/simulation.md``) says. Returns ``t`` (N,) in s; ``q, qd,
    qdd, tau, q_ref, qd_ref, qdd_ref`` (N, n); ``terms`` (name → (N, n), see
    :data:`BREAKDOWN_NAMES`); ``steps``, ``rejected``, ``gains`` and ``period`` (s).
    ``progress(fraction)`` is called about a hundred times. Use :func:`hydroarm.simulate`,
    which builds ``spec`` and wraps the result."""
