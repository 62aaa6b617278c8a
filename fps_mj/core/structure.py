"""One source of truth for the physical parameters of the single-storey FPS system.

The same :class:`Structure` feeds the MuJoCo model builder (:mod:`fps_mj.engines.mujoco`) and the
independent reference solver (:mod:`reference_solver`). Neither engine copies the other's
constants. This module is pure Python/numpy and imports nothing of MuJoCo.

Notation follows docs/physics.md §1 (Almazán, de la Llera & Inaudi 1998, Fig. 2a):

- superstructure mass ``m_s``, base mass ``m_b = alpha * m_s``, weight ``W = (m_s + m_b) g``;
- column stiffness ``k = m_s w0**2`` with ``w0 = 2 pi / T0``, damping ``c = 2 xi w0 m_s``,
  vertical ``k_z = beta**2 k``, ``c_z = beta c``;
- spherical dish of radius ``R`` (the paper's R0), Coulomb friction ``mu``;
- the physical gap model of §3: normal stiffness ``kv`` and restitution ``e``.

``T0 = 0`` is the paper's rigid superstructure (T0 = 0, beta = inf): the superstructure moves with
the base and the system has one mass ``m_s + m_b``.
"""

from __future__ import annotations

import dataclasses
import math

from .errors import InputError
from .params import check_number, describe, param

#: Standard gravity [m/s^2]. Records in g are converted with this value (docs/physics.md: g = 9.81).
G = 9.81

#: Default static deflection of the gap element under W [m]: ``kv = W / GAP_STATIC_DEFLECTION``.
#: 0.1 mm gives a contact frequency sqrt(g/0.1 mm) = 313 rad/s (50 Hz), far above the structure's
#: vertical modes (beta * w0 = 88 rad/s at the paper's T0 = 0.5 s, beta = 7), as for a real bearing.
GAP_STATIC_DEFLECTION = 1.0e-4


class ParameterError(InputError):
    """A non-physical parameter. The message names the argument and its value."""


def _check_positive(name: str, value: float, *, allow_zero: bool = False) -> None:
    check_number(name, value, low=0.0, low_open=not allow_zero, error=ParameterError)


@dataclasses.dataclass(frozen=True)
class Bearing:
    """One FPS bearing as the engines see it. SI units.

    Parameters
    ----------
    R : float
        Radius of the spherical dish, the pendulum length [m].
    mu : float
        Coulomb friction coefficient [-].
    e : float
        Coefficient of restitution of an impact on the bearing [-].
    kv : float
        Normal stiffness of the gap element [N/m].
    W : float
        Static load of the bearing under gravity [N].
    """

    R: float
    mu: float
    e: float
    kv: float
    W: float


@dataclasses.dataclass(frozen=True)
class Structure:
    """Single-storey structure on one FPS bearing (paper Fig. 2a). SI units.

    A structure is described to the engines by its physical parameters and its
    :attr:`bearings`; this one has one bearing. Every field's unit and help text is in its
    metadata (:func:`fps_mj.core.params.describe`), from which the command line and sweeps are
    built.

    Parameters
    ----------
    T0 : float
        Fixed-base lateral period of the superstructure [s]. 0 means rigid (T0 = 0, beta = inf).
    xi : float
        Damping ratio of the superstructure [-].
    beta : float
        Ratio of vertical to lateral column frequency [-] (k_z = beta^2 k).
    alpha : float
        Base-to-superstructure mass ratio m_b / m_s [-].
    mu : float
        Coulomb friction coefficient of the sliding surface [-].
    R : float
        Radius of the spherical dish, the pendulum length [m].
    m_s : float
        Superstructure mass [kg]. Results normalised by W do not depend on it.
    kv : float or None
        Normal stiffness of the physical gap element [N/m]. None: W / GAP_STATIC_DEFLECTION.
    e : float
        Coefficient of restitution of the gap element's impact [-], 0 < e <= 1.
    """

    T0: float = param(0.5, "s", "fixed-base period of the superstructure; 0 = rigid",
                      symbol="T0")
    xi: float = param(0.05, "-", "structural damping ratio", symbol="ξ")
    beta: float = param(7.0, "-", "vertical/lateral column frequency ratio", symbol="β")
    alpha: float = param(0.2, "-", "base/superstructure mass ratio m_b/m_s", symbol="α")
    mu: float = param(0.07, "-", "friction coefficient", symbol="μ")
    R: float = param(1.0, "m", "dish radius (pendulum length)", symbol="R")
    m_s: float = param(1.0e5, "kg", "superstructure mass", symbol="m_s")
    kv: float | None = param(None, "N/m", "gap-element normal stiffness (default W / 0.1 mm)",
                             symbol="k_v")
    e: float = param(0.9, "-", "restitution of the gap model", symbol="e")

    def __post_init__(self) -> None:
        _check_positive("T0", self.T0, allow_zero=True)
        _check_positive("xi", self.xi, allow_zero=True)
        _check_positive("beta", self.beta)
        _check_positive("alpha", self.alpha, allow_zero=True)
        _check_positive("mu", self.mu, allow_zero=True)
        _check_positive("R", self.R)
        _check_positive("m_s", self.m_s)
        if self.kv is not None:
            _check_positive("kv", self.kv)
        _check_positive("e", self.e)
        if self.e > 1:
            raise ParameterError(f"e must be in (0, 1], got {self.e!r}", argument="e",
                                 value=self.e)
        if self.xi >= 1:
            raise ParameterError(f"xi must be < 1 (underdamped columns), got {self.xi!r}",
                                 argument="xi", value=self.xi)

    @property
    def bearings(self) -> tuple[Bearing, ...]:
        """The structure's bearings: one, carrying the whole weight."""
        return (Bearing(R=self.R, mu=self.mu, e=self.e, kv=self.kv_eff, W=self.W),)

    def describe(self) -> str:
        """One line with every parameter and its unit, for report headers."""
        return ", ".join(f"{p.symbol} = {_fmt(getattr(self, p.name), p)}"
                         for p in describe(type(self)) if getattr(self, p.name) is not None)

    # --- derived quantities (docs/physics.md §1) -------------------------------------------------
    @property
    def rigid(self) -> bool:
        """True for the rigid superstructure (T0 = 0)."""
        return self.T0 == 0

    @property
    def m_b(self) -> float:
        """Base mass [kg]."""
        return self.alpha * self.m_s

    @property
    def m_total(self) -> float:
        """Total mass above the bearing [kg]."""
        return self.m_s + self.m_b

    @property
    def W(self) -> float:
        """Weight carried by the bearing [N]."""
        return self.m_total * G

    @property
    def omega0(self) -> float:
        """Fixed-base circular frequency 2 pi / T0 [rad/s] (inf when rigid)."""
        return math.inf if self.rigid else 2 * math.pi / self.T0

    @property
    def k(self) -> float:
        """Lateral column stiffness [N/m]."""
        return self.m_s * self.omega0**2

    @property
    def c(self) -> float:
        """Lateral column damping [N s/m]."""
        return 2 * self.xi * self.omega0 * self.m_s

    @property
    def kz(self) -> float:
        """Vertical column stiffness beta^2 k [N/m]."""
        return self.beta**2 * self.k

    @property
    def cz(self) -> float:
        """Vertical column damping beta c [N s/m]."""
        return self.beta * self.c

    @property
    def kv_eff(self) -> float:
        """Gap-element normal stiffness actually used [N/m]."""
        return self.kv if self.kv is not None else self.W / GAP_STATIC_DEFLECTION

    @property
    def gap_damping_ratio(self) -> float:
        """Damping ratio zeta of the gap element that gives restitution e (docs/physics.md §3).

        ``e = exp(-zeta pi / sqrt(1 - zeta^2))`` inverted: ``zeta = -ln e / sqrt(pi^2 + ln^2 e)``.
        """
        le = math.log(self.e)
        return -le / math.sqrt(math.pi**2 + le**2)

    @property
    def cv(self) -> float:
        """Gap-element dashpot [N s/m]: ``2 zeta sqrt(kv m)`` with m = m_s + m_b, the mass that
        the bearing carries (the effective mass of the impact of the whole structure)."""
        return 2 * self.gap_damping_ratio * math.sqrt(self.kv_eff * self.m_total)

    @property
    def isolated_period(self) -> float:
        """Pendulum period 2 pi sqrt(R/g) [s]."""
        return 2 * math.pi * math.sqrt(self.R / G)

    def as_dict(self) -> dict:
        """Every physical parameter, given and derived, for summary.json."""
        d = dataclasses.asdict(self)
        d["kv"] = self.kv_eff
        d.update(
            m_b=self.m_b, W=self.W, k=self.k if not self.rigid else None,
            c=self.c if not self.rigid else None,
            kz=self.kz if not self.rigid else None, cz=self.cz if not self.rigid else None,
            cv=self.cv, g=G,
        )
        return d


def _fmt(value, p) -> str:
    text = f"{value:g}" if isinstance(value, float) else str(value)
    return f"{text} {p.unit}" if p.unit not in ("", "-") else text
