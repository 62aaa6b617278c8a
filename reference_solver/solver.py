"""Public entry point of the reference solver: :func:`simulate`.

Builds the parameter and state arrays of :mod:`reference_solver.equations` from a
:class:`fps_mj.core.structure.Structure` and a :class:`fps_mj.core.ground_motion.GroundMotion`,
runs the compiled event-driven integrator, and packs a
:class:`fps_mj.core.results.SimulationResult`.
Imports nothing of MuJoCo.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from fps_mj.core.results import SimulationResult, Status, capacity_message, compute_peaks
from fps_mj.core.runspec import OUTPUT_DT
from fps_mj.core.structure import G, ParameterError, Structure

from . import kernel_cache

kernel_cache.purge_stale()  # before the kernels' first call loads numba's cache

from . import equations as eq  # noqa: E402
from . import integrator as itg  # noqa: E402
from .settings import CASES, ReferenceSettings  # noqa: E402

if tuple(eq.CASE_CODES) != CASES:  # pragma: no cover - a programming error
    raise RuntimeError("the kernel's case codes and the settings' case names differ")


def _params(structure: Structure, case: int, settings: ReferenceSettings) -> np.ndarray:
    p = np.zeros(eq.NP)
    p[eq.P_SSLAVE] = (settings.velocity_slip_direction_speed if structure.velocity_law
                      else settings.slip_direction_speed)
    p[eq.P_CASE] = case
    p[eq.P_RIGID] = 1.0 if structure.rigid else 0.0
    p[eq.P_MS] = structure.m_s
    p[eq.P_MB] = structure.m_b
    if not structure.rigid:
        p[eq.P_K] = structure.k
        p[eq.P_C] = structure.c
        p[eq.P_KZ] = structure.kz
        p[eq.P_CZ] = structure.cz
        # static compression of the columns under the superstructure's weight
        p[eq.P_UZ0] = -structure.m_s * G / structure.kz if case >= eq.CASE_IV else 0.0
    # stick and breakaway use the static coefficient (mu, or mu_slow: docs/physics.md §8)
    p[eq.P_MU] = structure.mu_static
    if structure.velocity_law:
        p[eq.P_FRIC] = 1.0
        p[eq.P_MUS] = structure.mu_slow
        p[eq.P_MUF] = structure.mu_fast
        p[eq.P_RATE] = structure.rate
        p[eq.P_PDROP] = structure.pressure_drop
        p[eq.P_PALPHA] = structure.pressure_alpha / structure.contact_area_eff
    # displacement capacity and restrainer ring (docs/physics.md §9)
    p[eq.P_UCAP] = structure.capacity_eff
    p[eq.P_RIM] = 1.0 if structure.rim == "impact" else 0.0
    p[eq.P_KR] = structure.rim_stiffness_eff
    p[eq.P_CR] = structure.rim_damping
    p[eq.P_RIMON] = 0.0
    p[eq.P_R] = structure.R
    p[eq.P_KV] = structure.kv_eff
    p[eq.P_CV] = structure.cv
    p[eq.P_G] = G
    p[eq.P_W] = structure.W
    return p


def _initial_state(structure: Structure, case: int, ub0: float, par: np.ndarray) -> np.ndarray:
    """At rest at plan position (ub0, 0), in static equilibrium vertically."""
    y = np.zeros(eq.NY)
    R = structure.R
    y[eq.Y_XB] = ub0
    zb = 0.0
    nz = 1.0
    if case >= eq.CASE_III:
        zb, _, _, _, nz = eq.sphere_geometry(ub0, 0.0, R)
    if case == eq.CASE_PHYSICAL:
        # gap pre-compression under the normal component of the weight
        y[eq.Y_DL] = structure.W * nz / structure.kv_eff
        zb = R - (R + y[eq.Y_DL]) * nz
    if not structure.rigid:
        y[eq.Y_XS] = ub0
        if case >= eq.CASE_IV:
            y[eq.Y_ZS] = zb + par[eq.P_UZ0]
    return y


def _check_inputs(structure, motion, case, ub0, output_dt):
    if case not in eq.CASE_CODES:
        raise ParameterError(f"case must be one of {', '.join(CASES)}, got {case!r}")
    if not isinstance(structure, Structure):
        raise ParameterError(f"structure must be a Structure, got {type(structure).__name__}")
    if not (isinstance(output_dt, (int, float)) and output_dt > 0 and math.isfinite(output_dt)):
        raise ParameterError(f"output_dt must be > 0 [s], got {output_dt!r}")
    if not math.isfinite(ub0) or abs(ub0) >= 0.9 * structure.R:
        raise ParameterError(f"ub0 must be finite and well inside the dish (|ub0| < 0.9 R = "
                             f"{0.9 * structure.R:g} m), got {ub0!r}", argument="ub0",
                             value=ub0)
    if abs(ub0) >= structure.capacity_eff:
        raise ParameterError(f"ub0 ({ub0!r} m) is beyond the displacement capacity u_cap = "
                             f"{structure.capacity_eff:g} m", argument="ub0", value=ub0)
    accel = np.asarray(motion.accel, dtype=float)
    if accel.ndim != 2 or accel.shape[1] != 3 or accel.shape[0] < 2:
        raise ParameterError(f"motion.accel must be (n x 3) with n >= 2, got {accel.shape}")
    if not np.all(np.isfinite(accel)):
        raise ParameterError("motion.accel holds NaN or inf samples")
    if not motion.dt > 0:
        raise ParameterError(f"motion.dt must be > 0 [s], got {motion.dt!r}")
    return accel


def simulate(structure: Structure, motion, *, case: str = "IV", ub0: float = 0.0,
             output_dt: float = OUTPUT_DT, settings: ReferenceSettings | None = None
             ) -> SimulationResult:
    """Simulate the single-storey FPS system of docs/physics.md §1 under a ground motion.

    Parameters
    ----------
    structure : Structure
        Physical parameters (SI).
    motion : fps_mj.core.ground_motion.GroundMotion
        Ground acceleration, ``accel`` (n x 3) [m/s^2] sampled at ``dt`` [s]. The simulation
        runs over the record, t in [0, (n - 1) dt]; the input is linear between samples.
    case : {"I", "II", "III", "IV", "physical"}
        Model case of the paper's Table I, or the physical gap model (§3). In cases I and II
        the vertical component enters only through N (case II); case I ignores it.
    ub0 : float
        Initial isolator displacement along x [m]; the system starts at rest.
    output_dt : float
        Interval of the output samples [s]. Peaks are taken over every internal step.
    settings : ReferenceSettings, optional

    Returns
    -------
    SimulationResult
        With ``status`` FAILED and a message if the integration failed; never NaN silently.
    """
    return simulate_with_states(structure, motion, case=case, ub0=ub0, output_dt=output_dt,
                                settings=settings)[0]


def simulate_with_states(structure: Structure, motion, *, case: str = "IV", ub0: float = 0.0,
                         output_dt: float = OUTPUT_DT, settings: ReferenceSettings | None = None):
    """As :func:`simulate`, and also the raw solver states for white-box checks.

    Returns
    -------
    result : SimulationResult
    states : dict
        ``y`` (n x NY) state vectors and ``phase`` (n,) at the output times, ``par`` the
        parameter array, ``accel`` (m x 3) and ``dt`` the input as the solver saw it.
    """
    settings = settings or ReferenceSettings()
    accel = _check_inputs(structure, motion, case, ub0, output_dt)
    code = eq.CASE_CODES[case]
    par = _params(structure, code, settings)
    y0 = _initial_state(structure, code, ub0, par)
    dt_rec = float(motion.dt)
    t_end = (accel.shape[0] - 1) * dt_rec
    n_out = int(math.floor(t_end / output_dt + 1e-9)) + 1
    t_out = np.arange(n_out) * output_dt

    # absolute tolerances: rtol times the scale of each state component
    L = 0.01 * structure.R  # [m]
    scales = np.full(eq.NY, L)
    scales[[eq.Y_V1, eq.Y_DLD, eq.Y_VSX, eq.Y_VSY, eq.Y_VSZ]] = L  # [m/s] over ~1 s
    scales[eq.Y_V2] = 1.0  # [rad]
    scales[eq.Y_DL] = structure.W / structure.kv_eff * 0.1
    scales[eq.Y_DLD] = scales[eq.Y_DL] * 10
    scales[eq.Y_EIN:] = structure.W * L
    atol = settings.rtol * scales

    dy = np.zeros(eq.NY)
    d = np.zeros(eq.ND)
    phase0 = itg._contact_phase(0.0, y0, par, accel, dt_rec, dy, d)
    align = bool(np.any(accel != 0.0))

    wall0 = time.perf_counter()
    (status, t_reached, Y, D, P, peaks, ev_t, ev_kind, ev_state, counters) = itg.integrate(
        par, accel, dt_rec, t_end, y0, phase0, t_out, settings.rtol, atol, settings.h_max,
        settings.max_steps, settings.max_events, align)
    wall = time.perf_counter() - wall0

    warnings: list[str] = []
    if peaks[itg.PK_NNEG_T] >= 0:
        warnings.append(
            f"N < 0 from t = {peaks[itg.PK_NNEG_T]:.4f} s: the bearing would lift off, which "
            f"case {case} cannot represent (its contact is bilateral); use case 'physical'")
    ok = status == itg.OK and Y.shape[0] == n_out
    message = itg.STATUS_MESSAGES[status]
    if status == itg.ERR_CAPACITY:
        message = capacity_message(structure.capacity_eff, t_reached,
                                   math.hypot(ev_state[-1, 0], ev_state[-1, 1]))
    elif status != itg.OK:
        message = f"reference solver failed at t = {t_reached:.6g} s: {message}"

    ub = D[:, [eq.D_QX, eq.D_QY, eq.D_QZ]]
    energy = _energy(structure, code, par, accel, dt_rec, y0, phase0, Y, P, t_out, ok)
    peaks_d = compute_peaks(
        ub_h_norm_max=peaks[itg.PK_UB], ubx_max=peaks[itg.PK_UBX], V_max=peaks[itg.PK_V],
        f_max=peaks[itg.PK_F], N_max=peaks[itg.PK_NMAX], N_min=peaks[itg.PK_NMIN],
        uplift_s=peaks[itg.PK_UPLIFT], structure=structure,
        rim_force_max=peaks[itg.PK_RIMF], rim_s=peaks[itg.PK_RIMT])
    if not ok:
        peaks_d = {k: float("nan") for k in peaks_d}
    params = {**structure.as_dict(), "case": case, "ub0": ub0, "output_dt": output_dt,
              "record_dt": dt_rec, "duration": t_end,
              **{f"solver_{k}": v for k, v in dataclasses.asdict(settings).items()},
              "solver_steps": int(counters[0]), "solver_rejected": int(counters[1]),
              "solver": "Dormand-Prince 5(4), event-located stick/slip/flight"}
    events = [{"t": float(t), "kind": itg.EVENT_NAMES[k], "ub_x": float(es[0]),
               "ub_y": float(es[1]), "gap_rate": float(es[2]), "N_after": float(es[3])}
              for t, k, es in zip(ev_t, ev_kind, ev_state)]
    result = SimulationResult(
        t=t_out[: Y.shape[0]], ub=ub, vb=D[:, [eq.D_QDX, eq.D_QDY, eq.D_QDZ]],
        u=D[:, [eq.D_UX, eq.D_UY, eq.D_UZ]], N=D[:, eq.D_N].copy(),
        f=D[:, [eq.D_FX, eq.D_FY]], f_mu=D[:, [eq.D_FMX, eq.D_FMY, eq.D_FMZ]],
        f_pend=D[:, [eq.D_FPX, eq.D_FPY]], V=D[:, [eq.D_VX, eq.D_VY]], phase=P.copy(),
        peaks=peaks_d, energy=energy, status=Status.SUCCESS if ok else Status.FAILED,
        message=message, engine="reference", case=case, params=params, warnings=warnings,
        wall_s=wall, events=events,
    )
    return result, {"y": Y, "phase": P, "par": par, "accel": accel, "dt": dt_rec}


def _energy(structure, code, par, accel, dt_rec, y0, phase0, Y, P, t_out, ok) -> dict:
    """Energy terms at the end of the run [J] (docs/physics.md §7)."""
    if not ok or Y.shape[0] == 0:
        return {k: float("nan") for k in ("input", "kinetic", "potential", "friction",
                                          "viscous", "impact", "residual",
                                          "relative_residual")}
    dy = np.zeros(eq.NY)
    d_start = np.zeros(eq.ND)
    d_end = np.zeros(eq.ND)
    par0 = par.copy()
    par0[eq.P_RIMON] = 0.0  # the run starts off the restrainer ring
    eq.evaluate(0.0, y0, phase0, par0, accel, dt_rec, dy, d_start)
    y1 = Y[-1]
    eq.evaluate(float(t_out[Y.shape[0] - 1]), y1, int(P[-1]), par, accel, dt_rec, dy, d_end)
    e_in = y1[eq.Y_EIN]
    kin = d_end[eq.D_EKIN] - d_start[eq.D_EKIN]
    pot = d_end[eq.D_EPOT] - d_start[eq.D_EPOT]
    fric = y1[eq.Y_EFRIC]
    visc = y1[eq.Y_EVISC]
    gap = y1[eq.Y_EGAP]
    residual = e_in - (kin + pot + fric + visc + gap)
    scale = max(abs(e_in), fric + visc + gap, 1e-300)
    return {"input": e_in, "kinetic": kin, "potential": pot, "friction": fric,
            "viscous": visc, "impact": gap, "residual": residual,
            "relative_residual": residual / scale}
