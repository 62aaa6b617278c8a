"""Named access to the MuJoCo model of a structure, for checks, demos and benchmarks.

:class:`BearingProbe` owns its model and data (never the engine's cached model), places the
slider, reads the isolator displacement and the normal force by name, and steps with the
dish moved as the engine moves it. :func:`measure_creep` is the creep check shared by the tests
and the fidelity table.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from fps_mj.core.ground_motion import GroundMotion
from fps_mj.core.structure import G, Structure

from .model import build_spec
from .observe import ModelIndex, contact_arrays
from .run import gap_model, place_at_rest, simulate, slider_gap
from .settings import MujocoSettings
from .stepping import place_dish, warning_message


class BearingProbe:
    """The MuJoCo model of ``structure`` with its own :class:`mujoco.MjData`.

    Parameters
    ----------
    structure : Structure
    settings : MujocoSettings, optional
    gravity : bool
        False compiles the model without gravity (drop tests of the contact alone).
    """

    def __init__(self, structure: Structure, settings: MujocoSettings | None = None, *,
                 gravity: bool = True):
        self.structure = structure
        self.settings = settings or MujocoSettings()
        spec = build_spec(structure, self.settings)
        if not gravity:
            spec.option.gravity = [0.0, 0.0, 0.0]
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        self.index = ModelIndex(self.model, structure.rigid, structure)

    # -- state -------------------------------------------------------------------------------
    def place_at_rest(self, ub0: float = 0.0) -> None:
        """Slider at plan position (ub0, 0) [m] on the dish, pressed in by the static
        deflection W n_z / k_v, at rest (the engine's initial state)."""
        place_at_rest(self.model, self.data, self.structure, self.index, ub0)

    def set_pivot(self, position, velocity=None) -> None:
        """Put the pivot (the base joints ``base_x/y/z``) at ``position`` (3,) [m], with
        ``velocity`` (3,) [m/s] (default at rest); the rest of the model at its reference."""
        d, idx = self.data, self.index
        d.qpos[:] = self.model.qpos0
        d.qvel[:] = 0.0
        d.qpos[idx.base_q] = position
        if velocity is not None:
            d.qvel[idx.base_v] = velocity
        place_dish(self.model, d, idx)
        mujoco.mj_forward(self.model, d)

    def isolator_displacement(self) -> np.ndarray:
        """Pivot position (3,) [m] relative to the ground (the base joints)."""
        return self.data.qpos[self.index.base_q].copy()

    def isolator_velocity(self) -> np.ndarray:
        """Pivot velocity (3,) [m/s] relative to the ground."""
        return self.data.qvel[self.index.base_v].copy()

    def touch_height(self) -> float:
        """Pivot height [m] at which the slider, at plan position (0, 0), just touches the
        dish (zero contact force)."""
        self.place_at_rest(0.0)
        return float(self.data.qpos[self.index.base_q[2]]) + (
            self.structure.W / self.structure.kv_eff)

    def slider_gap(self) -> float:
        """Smallest signed slider-dish distance at the current state [m] (< 0: pressed in)."""
        g = slider_gap(gap_model(self.model, self.index), self.data, self.index)
        mujoco.mj_forward(self.model, self.data)
        return g

    def normal_force(self) -> float:
        """Total normal contact force on the slider [N], from the named contact sensor."""
        idx = self.index
        fc, *_ = contact_arrays(self.data.sensordata[None, idx.sens], idx.sens_slot,
                                idx.sens_fields)
        return float(fc[0, :, 0].sum())

    def contact_row_mass(self) -> float:
        """Effective mass of the first contact's normal row, 1 / (J M^-1 J^T) [kg], recovered
        from MuJoCo's regularisation ``efc_R = (1 - d)/d A`` at constant impedance d."""
        dd = self.settings.impedance
        A = self.data.efc_R[0] * dd / (1 - dd)
        return float(1.0 / A)

    # -- stepping ----------------------------------------------------------------------------
    def step(self, n: int = 1) -> None:
        """``n`` steps, the dish moved before each as the engine moves it.

        Raises
        ------
        RuntimeError
            On any MuJoCo warning.
        """
        m, d, idx = self.model, self.data, self.index
        for _ in range(n):
            place_dish(m, d, idx)
            mujoco.mj_step(m, d)
        msg = warning_message(d)
        if msg:
            raise RuntimeError(msg)


def measure_creep(settings: MujocoSettings | None = None, *, mu: float | None = None,
                  duration: float = 2.0) -> float:
    """Slip speed [m/s] of a rigid structure held by friction under a lateral demand of
    0.5 mu W (ramped in over 0.2 s), fitted over the second half of ``duration`` [s]; ``mu``
    [-] defaults to the Structure's.

    A stuck Coulomb contact does not move; MuJoCo's soft friction creeps at about
    ``F_t / (impratio c_v)``. NaN if the run fails.
    """
    settings = settings or MujocoSettings()
    s = Structure(T0=0.0, mu=Structure().mu if mu is None else mu)
    dt = 0.005
    t = np.arange(int(duration / dt) + 1) * dt
    a = np.zeros((t.size, 3))
    a[:, 0] = 0.5 * s.mu * G * np.minimum(t / 0.2, 1.0)
    out_dt = settings.timestep * math.ceil(0.005 / settings.timestep - 1e-9)
    r = simulate(s, GroundMotion(dt=dt, accel=a, event="creep", station="synthetic"),
                 settings=settings, output_dt=out_dt)
    if not r.success:
        return math.nan
    late = r.t >= duration / 2
    return abs(float(np.polyfit(r.t[late], r.ub[late, 0], 1)[0]))
