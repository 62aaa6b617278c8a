"""Numerical settings and model cases of the reference solver (no numba, cheap to import)."""

from __future__ import annotations

import dataclasses
import math

from fps_mj.core.params import param
from fps_mj.core.structure import ParameterError

#: Model cases of the paper's Table I, and its physical gap model (uplift and impact).
CASES = ("I", "II", "III", "IV", "physical")
#: Models of a frame on several bearings: everything (exact), or the multi-storey case I.
FRAME_MODELS = ("exact", "approximate")


@dataclasses.dataclass(frozen=True)
class ReferenceSettings:
    """Numerical settings of the reference solver.

    Parameters
    ----------
    rtol : float
        Relative tolerance of the Dormand-Prince error control [-]. The default 1e-8 is
        converged: tightening it 10x changes the peaks by far less than 0.1 %
        (tests/test_reference_consistency.py).
    h_max : float
        Largest step [s]. Steps never cross a record sample either.
    max_steps : int
        Step budget; exceeding it fails the run.
    slip_direction_speed : float
        Slip speed [m/s] below which the 2-D slip direction is taken on its slow manifold
        (the direction of the tangential drive), where its relaxation is too stiff to follow
        explicitly (see :func:`reference_solver.equations.slip_direction`).
    velocity_slip_direction_speed : float
        The same slip speed [m/s] under the velocity friction law (docs/physics.md §8). Between
        mu_slow N and mu_fast N the base creeps at small speeds for long stretches, where the
        direction's relaxation |F_t| / (m s) is stiff (2900 1/s at 1 mm/s for the default
        structure); 1e-4 m/s changes the Corralitos xyz peaks by at most 2e-9 against 1e-6 and
        takes 36 % fewer steps (tests/test_friction_velocity.py, benchmarks/friction_study.py).
    max_events : int
        Event budget (stick-slip changes, liftoffs, impacts); exceeding it fails the run.
    """

    rtol: float = param(1e-8, "-", "relative tolerance of the Dormand-Prince error control")
    h_max: float = param(0.01, "s", "largest step")
    slip_direction_speed: float = param(
        1e-6, "m/s", "slip speed below which the 2-D slip direction is taken on its slow "
        "manifold")
    velocity_slip_direction_speed: float = param(
        1e-4, "m/s", "the same under the velocity friction law (slow creep)")
    max_steps: int = param(5_000_000, "-", "step budget")
    max_events: int = param(200_000, "-", "event budget")

    def __post_init__(self) -> None:
        if not (0 < self.rtol < 1e-2):
            raise ParameterError(f"rtol must be in (0, 1e-2), got {self.rtol!r}",
                                 argument="rtol", value=self.rtol)
        if not self.h_max > 0:
            raise ParameterError(f"h_max must be > 0 [s], got {self.h_max!r}",
                                 argument="h_max", value=self.h_max)
        for name in ("max_steps", "max_events"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ParameterError(f"{name} must be an int >= 1, got {v!r}", argument=name,
                                     value=v)
        if not self.velocity_slip_direction_speed > 0:
            raise ParameterError(f"velocity_slip_direction_speed must be > 0 [m/s], got "
                                 f"{self.velocity_slip_direction_speed!r}",
                                 argument="velocity_slip_direction_speed",
                                 value=self.velocity_slip_direction_speed)
        if not self.slip_direction_speed > 0:
            raise ParameterError(f"slip_direction_speed must be > 0 [m/s], got "
                                 f"{self.slip_direction_speed!r}",
                                 argument="slip_direction_speed",
                                 value=self.slip_direction_speed)


@dataclasses.dataclass(frozen=True)
class FrameSettings:
    """Numerical settings of the frame reference solver.

    Parameters
    ----------
    rtol : float
        Relative tolerance of the Dormand-Prince error control [-]. The default 1e-6 is
        converged: 1e-7 changes peak N and column shear by < 1e-5 relative on Corralitos.
    f_cut : float or None
        Highest frequency [Hz] of the retained modes of the superstructure on held bearings;
        None (default) keeps them all: the reduction is then an exact change of coordinates
        of the full frame model.
    residual_vectors : bool
        Add the static responses to the x and z inertial loads to the retained modes.
    h_max : float
        Largest step [s]; steps never cross a record sample either.
    mass : {"consistent", "lumped"}
        Element mass formulation (paper: consistent).
    max_steps, max_events : int
        Budgets; exceeding one fails the run.
    """

    rtol: float = param(1e-6, "-", "relative tolerance of the Dormand-Prince error control")
    f_cut: float | None = param(None, "Hz", "highest retained mode of the superstructure "
                                "(default: every mode)")
    residual_vectors: bool = param(True, "-", "add the static responses to the x and z "
                                   "inertial loads to the retained modes")
    h_max: float = param(0.01, "s", "largest step")
    mass: str = param("consistent", "", "element mass formulation",
                      choices=("consistent", "lumped"))
    max_steps: int = param(5_000_000, "-", "step budget")
    max_events: int = param(200_000, "-", "event budget")

    def __post_init__(self):
        if not (isinstance(self.rtol, float) and 0 < self.rtol < 1e-2):
            raise ParameterError(f"rtol must be in (0, 1e-2), got {self.rtol!r}", argument="rtol",
                             value=self.rtol)
        if self.f_cut is not None and not (self.f_cut > 0 and math.isfinite(self.f_cut)):
            raise ParameterError(f"f_cut must be > 0 [Hz] or None, got {self.f_cut!r}",
                             argument="f_cut", value=self.f_cut)
        if not self.h_max > 0:
            raise ParameterError(f"h_max must be > 0 [s], got {self.h_max!r}", argument="h_max",
                             value=self.h_max)
        if self.mass not in ("consistent", "lumped"):
            raise ParameterError(f"mass must be 'consistent' or 'lumped', got {self.mass!r}",
                             argument="mass", value=self.mass)
