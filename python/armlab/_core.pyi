"""Type stubs of ``armlab._core``, the compiled core (crates/armlab-py).

The documentation of each ``Model`` method is its docstring in the compiled module (see
``help(armlab._core.Model.rnea)``). Joint-value arguments accept any array-like of shape ``(n,)``
or ``(N, n)``; results are float64 arrays (``(N, ...)`` for a batch) or, for the energies of one
state, floats.
"""

from typing import Any, final

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "Canvas",
    "Model",
    "evaluate_reference",
    "ik_analytic",
    "ik_analytic_batch",
    "ik_analytic_position",
    "ik_family",
    "ik_numeric",
    "ik_numeric_batch",
    "ocp_closed_loop",
    "ocp_solve",
    "simulate",
    "simulate_batch",
    "path_torque_coefficients",
    "time_optimal_path",
    "__version__",
]
__version__: str

_F64 = NDArray[np.float64]

# A frozen class that cannot be subclassed.
@final
class Model:
    """A validated serial-chain model (`armlab._core.Model`)."""

    def __new__(
        cls,
        joint_types: list[str],
        pre: ArrayLike,
        post: ArrayLike,
        offsets: list[float],
        limits: ArrayLike,
        velocity_limits: list[float],
        effort_limits: list[float],
        masses: list[float],
        coms: ArrayLike,
        inertias: ArrayLike,
        tool: ArrayLike,
        gravity: tuple[float, float, float] | list[float],
        *,
        viscous: list[float] | None = None,
        coulomb: list[float] | None = None,
        coulomb_velocity: list[float] | None = None,
        stribeck: list[float] | None = None,
        stribeck_velocity: list[float] | None = None,
        rotor_inertia: list[float] | None = None,
        gear_ratio: list[float] | None = None,
        parents: list[int] | None = None,
        frame_names: tuple[str, list[str], str] | None = None,
        frames: list[tuple[str, int, _F64]] | None = None,
        mimic: list[tuple[int, int, float, float]] | None = None,
        tool_joint: int | None = None,
        accept_inertia: bool = False,
    ) -> Model: ...
    @property
    def n(self) -> int: ...
    @property
    def nb(self) -> int: ...
    @property
    def is_chain(self) -> bool: ...
    @property
    def frame_names(self) -> list[str]: ...
    @property
    def frame_joints(self) -> list[int]: ...
    @property
    def parents(self) -> list[int]: ...
    @property
    def coupling(self) -> tuple[_F64, _F64]: ...
    def fk(
        self, q: ArrayLike, frame: str | int | None = None, *, out: _F64 | None = None
    ) -> _F64: ...
    def fk_all(self, q: ArrayLike, *, out: _F64 | None = None) -> _F64: ...
    def jacobian(
        self,
        q: ArrayLike,
        frame: str | int | None = None,
        axes: str = "base",
        *,
        out: _F64 | None = None,
    ) -> _F64: ...
    def jacobian_dot_qd(
        self, q: ArrayLike, qd: ArrayLike, frame: str | int | None = None, axes: str = "base"
    ) -> _F64: ...
    def rnea(
        self,
        q: ArrayLike,
        qd: ArrayLike,
        qdd: ArrayLike,
        f_tool: ArrayLike | None = None,
        *,
        friction: bool = True,
        out: _F64 | None = None,
    ) -> _F64: ...
    def forward_dynamics(
        self,
        q: ArrayLike,
        qd: ArrayLike,
        tau: ArrayLike,
        f_tool: ArrayLike | None = None,
        *,
        out: _F64 | None = None,
    ) -> _F64: ...
    def forward_dynamics_crba(
        self,
        q: ArrayLike,
        qd: ArrayLike,
        tau: ArrayLike,
        f_tool: ArrayLike | None = None,
        *,
        out: _F64 | None = None,
    ) -> _F64: ...
    def mass_matrix(self, q: ArrayLike, *, out: _F64 | None = None) -> _F64: ...
    def inverse_mass_matrix(self, q: ArrayLike, *, out: _F64 | None = None) -> _F64: ...
    def coriolis(self, q: ArrayLike, qd: ArrayLike, *, out: _F64 | None = None) -> _F64: ...
    def gravity(self, q: ArrayLike, *, out: _F64 | None = None) -> _F64: ...
    def bias(self, q: ArrayLike, qd: ArrayLike, *, out: _F64 | None = None) -> _F64: ...
    def kinetic_energy(
        self, q: ArrayLike, qd: ArrayLike, *, out: _F64 | None = None
    ) -> float | _F64: ...
    def potential_energy(self, q: ArrayLike, *, out: _F64 | None = None) -> float | _F64: ...
    def rnea_derivatives(
        self,
        q: ArrayLike,
        qd: ArrayLike,
        qdd: ArrayLike,
        *,
        friction: bool = True,
        out: tuple[_F64, _F64] | None = None,
    ) -> tuple[_F64, _F64]: ...
    def aba_derivatives(
        self,
        q: ArrayLike,
        qd: ArrayLike,
        tau: ArrayLike,
        *,
        out: tuple[_F64, _F64, _F64] | None = None,
    ) -> tuple[_F64, _F64, _F64]: ...
    def gravity_derivative(self, q: ArrayLike, *, out: _F64 | None = None) -> _F64: ...
    def jacobian_derivative(
        self,
        q: ArrayLike,
        frame: str | int | None = None,
        axes: str = "base",
        *,
        out: _F64 | None = None,
    ) -> _F64: ...

# Inverse kinematics (armlab.model's robot.ik, robot.ik_numeric, robot.ik_position).

def ik_family(model: Model) -> tuple[dict[str, Any] | None, str]: ...
def ik_analytic(
    model: Model,
    target: _F64,
    tol_position: float,
    tol_orientation: float,
    names: list[str],
) -> dict[str, Any]: ...
def ik_analytic_position(
    model: Model,
    position: tuple[float, float, float] | list[float],
    fix: str,
    value: float,
    tol_position: float,
    names: list[str],
) -> dict[str, Any]: ...
def ik_analytic_batch(
    model: Model,
    target: _F64,
    tol_position: float,
    tol_orientation: float,
    slots: int,
) -> tuple[
    _F64,
    NDArray[np.bool_],
    _F64,
    _F64,
    NDArray[np.uint32],
    NDArray[np.uint8],
    _F64 | None,
]: ...
def ik_numeric(
    model: Model,
    target: _F64,
    task: str,
    weights: tuple[float, float, float, float, float, float] | list[float] | None,
    q0: list[float] | None,
    seed: int,
    attempts: int,
    max_iter: int,
    tol_position: float,
    tol_orientation: float,
    damping: str,
    lam: float | None,
    all_solutions: bool,
    joint_limits: bool,
    names: list[str],
    frame: str | int | None = None,
) -> dict[str, Any]: ...
def ik_numeric_batch(
    model: Model,
    target: _F64,
    task: str,
    weights: tuple[float, float, float, float, float, float] | list[float] | None,
    q0: list[float],
    seed: int,
    attempts: int,
    max_iter: int,
    tol_position: float,
    tol_orientation: float,
    damping: str,
    lam: float | None,
    all_solutions: bool,
    joint_limits: bool,
    frame: str | int | None = None,
) -> tuple[_F64, NDArray[np.bool_], _F64, _F64, NDArray[np.uint32], NDArray[np.uint32]]: ...

# Simulation (armlab.sim).

def simulate(
    model: Model,
    controller_spec: dict[str, Any],
    reference_spec: dict[str, Any],
    q0: ArrayLike,
    qd0: ArrayLike,
    opts: dict[str, Any],
) -> dict[str, Any]: ...
def simulate_batch(
    model: Model, jobs: list[tuple[Any, ...]], opts: dict[str, Any]
) -> list[dict[str, Any] | BaseException]: ...
def evaluate_reference(
    spec: dict[str, Any], times: list[float], n: int
) -> tuple[_F64, _F64, _F64]: ...
def time_optimal_path(
    model: Model,
    s: list[float],
    q: _F64,
    qs: _F64,
    qss: _F64,
    velocity: _F64 | None = None,
    acceleration: _F64 | None = None,
    torque: _F64 | None = None,
    discretization: str = "interpolation",
    sd_start: float = 0.0,
    sd_end: float = 0.0,
) -> dict[str, Any]: ...
def path_torque_coefficients(
    model: Model, q: _F64, qs: _F64, qss: _F64
) -> tuple[_F64, _F64, _F64]: ...
def ocp_solve(
    model: Model,
    horizon: int,
    dt: float,
    x0: list[float],
    x_ref: list[float],
    x_goal: list[float],
    u_ref: list[float],
    w_u: list[float],
    w_x: list[float],
    w_f: list[float],
    u_lb: list[float],
    u_ub: list[float],
    xs: list[float] | None = None,
    us: list[float] | None = None,
    max_iter: int = 100,
    th_stop: float = 1e-9,
    reg_init: float = 1e-9,
    reg_min: float = 1e-9,
) -> dict[str, Any]: ...
def ocp_closed_loop(
    model: Model,
    dt: float,
    xs: list[float],
    us: list[float],
    gains: list[float],
    u_lb: list[float],
    u_ub: list[float],
    x0: list[float],
) -> tuple[_F64, _F64]: ...

_RGBA = tuple[float, float, float, float]
_Clip = tuple[float, float, float, float] | None

@final
class Canvas:
    """An RGBA raster picture: anti-aliased lines, polygons and text in one font (pixels)."""

    def __new__(cls, width: int, height: int, font: bytes) -> Canvas: ...
    @property
    def width(self) -> int: ...
    @property
    def height(self) -> int: ...
    def fill_rect(
        self, x0: float, y0: float, x1: float, y1: float, rgba: _RGBA, clip: _Clip = None
    ) -> None: ...
    def polyline(
        self,
        xy: ArrayLike,
        rgba: _RGBA,
        width: float,
        dash: tuple[float, float] | None = None,
        cap: str = "butt",
        clip: _Clip = None,
    ) -> None: ...
    def segments(
        self,
        xy: ArrayLike,
        rgba: _RGBA | ArrayLike,
        width: float,
        cap: str = "butt",
        clip: _Clip = None,
    ) -> None: ...
    def polygons(
        self,
        xy: ArrayLike,
        rgba: _RGBA | ArrayLike,
        edge_width: float = 0.0,
        edge_rgba: _RGBA | ArrayLike | None = None,
        clip: _Clip = None,
    ) -> None: ...
    def text(
        self,
        s: str,
        x: float,
        y: float,
        size: float,
        rgba: _RGBA,
        ha: float = 0.0,
        va: str = "baseline",
        rotation: float = 0.0,
        clip: _Clip = None,
    ) -> None: ...
    def text_extent(self, s: str, size: float) -> tuple[float, float, float]: ...
    def png(self, path: str) -> None: ...
    def pixels(self) -> NDArray[np.uint8]: ...
