"""Contact-model fidelity table (issue 4, point 2): MuJoCo settings against the reference solver.

Usage::

    python benchmarks/fidelity_table.py [--quick] [--out docs/fidelity.md] [--only NAME ...]

For each setting of the MuJoCo model (dish kind and resolution, slider, time step, integrator,
solver, solref/solimp, impratio and noslip) it runs the fixed set of scenarios below, compares
each run with the reference solver (``fps_mj.studies.compare.compare_results``) and times it:

- free vibration: rigid structure, x0 = 0.2 m, R = 1 m, mu = 0.03 (vs case IV);
- the lateral impulse with the paper's Fig. 4 parameters, T0 = 0.5 s and rigid
  (``fps_mj.studies.validate`` scenarios, vs case IV);
- Corralitos x, xy and xyz at T0 = 0.3, 0.5 and 1.0 s (vs case IV);
- the vertical pulse with uplift, rigid and T0 = 0.5 s (``fps_mj.studies.validate``, vs the gap model).

It also measures, per setting, the creep of a stuck slider under 0.5 mu W and the restitution
of a 0.3 m/s drop (the contact mapping's e = 0.9). Errors are scored against the tolerances of
``fps-mj validate`` (issue 4: |ub| 2 %, V 3 %, N 3 %, NRMSE of ub 5 %; uplift time 10 %, impact
N 15 %), applied to every scenario of the set. The default settings are chosen by the rule of
issue 4: of the settings whose runs all succeed and that run Corralitos xyz (T0 = 0.5 s) at
least 50x faster than real time, the one with the smallest worst error/tolerance ratio.

``--quick`` runs a few settings on three scenarios (for iteration); the full table takes
several minutes on one core. The table is written as markdown (with the date, the machine and
the commit) to ``--out``.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import math
import platform
import subprocess
import sys
import time
from pathlib import Path

import mujoco
import numpy as np

import reference_solver
from fps_mj.core import ground_motion as gm
from fps_mj.core.structure import G, Structure
from fps_mj.engines.mujoco import engine as me
from fps_mj.studies import validate
from fps_mj.studies.compare import compare_results

#: Tolerances of issue 4 / fps-mj validate, applied to every scenario of the set.
TOL_IV = {"ub_peak": 0.02, "V_peak": 0.03, "N_max": 0.03, "ub_nrmse": 0.05}
TOL_PHYS = {"uplift_time": 0.10, "impact_N": 0.15}
#: Real-time factor the defaults must reach on Corralitos xyz (issue 3, point 10).
REAL_TIME_TARGET = 50.0
#: The benchmark scenario of issue 3 (its wall time is the best of two runs).
BENCH_CASE = "corralitos xyz, T0 0.5 s"


@dataclasses.dataclass(frozen=True)
class Case:
    name: str
    structure: Structure
    motion: object
    against: str
    ub0: float = 0.0


def cases(quick: bool) -> list[Case]:
    """The scenario set of issue 4, point 2 (a three-scenario subset with ``quick``)."""
    by_name = {s.name: s for s in validate.SCENARIOS}
    out = []
    if not quick:
        out.append(Case("free vibration", Structure(T0=0.0, mu=0.03, R=1.0),
                        gm.free(3.0, dt=0.005), "IV", ub0=0.2))
    imp = ["impulse, T0 0.5 s"] + ([] if quick else ["impulse, rigid"])
    for n in imp:
        s = by_name[n]
        out.append(Case(n, s.structure, s.motion(), s.against))
    comps = ("xyz",) if quick else ("x", "xy", "xyz")
    periods = (0.5,) if quick else (0.3, 0.5, 1.0)
    for c in comps:
        rec = gm.load_record("corralitos", components=c)
        for T0 in periods:
            out.append(Case(f"corralitos {c}, T0 {T0} s", Structure(T0=T0), rec, "IV"))
    upl = ["uplift pulse, T0 0.5 s"] + ([] if quick else ["uplift pulse, rigid"])
    for n in upl:
        s = by_name[n]
        out.append(Case(n, s.structure, s.motion(), s.against))
    return out


def settings_list(quick: bool) -> list[tuple[str, str, me.MujocoSettings]]:
    """(group, label, settings): one change at a time from the default."""
    S = me.MujocoSettings
    full = [
        ("default", "tangent dish, sphere r_s 0.2 m, 0.5 ms, Euler, Newton, d 0.01, "
                    "impratio 1e4, friction relaxation 1 step", S()),
        ("dish", "facets h 0.04 R (previous default)", S(dish="facets")),
        ("dish", "facets h 0.02 R", S(dish="facets", facet_size=0.02)),
        ("dish", "facets h 0.04 R, slider r_s 0.05 m", S(dish="facets", slider_radius=0.05)),
        ("dish", "hfield h 0.04 R, slider r_s 0.2 m", S(dish="hfield")),
        ("dish", "hfield h 0.02 m, slider r_s 0.05 m",
         S(dish="hfield", facet_size=0.02, slider_radius=0.05)),
        ("dish", "hfield h 0.01 m, slider r_s 0.05 m",
         S(dish="hfield", facet_size=0.01, slider_radius=0.05)),
        ("slider", "facets h 0.04 R, lens slider (articulated)",
         S(dish="facets", slider="lentil")),
        ("slider", "tangent dish, lens slider (articulated)", S(slider="lentil")),
        ("slider", "tangent dish, slider r_s 0.05 m", S(slider_radius=0.05)),
        ("step", "timestep 0.25 ms", S(timestep=2.5e-4)),
        ("step", "timestep 1 ms", S(timestep=1e-3)),
        ("step", "timestep 2 ms", S(timestep=2e-3)),
        ("integrator", "implicitfast", S(integrator="implicitfast")),
        ("integrator", "RK4", S(integrator="RK4")),
        ("integrator", "implicitfast, 1 ms", S(integrator="implicitfast", timestep=1e-3)),
        ("solver", "CG", S(solver="CG")),
        ("solver", "Newton, 3 iterations, tol 1e-6", S(iterations=3, tolerance=1e-6)),
        ("solref", "impedance d 0.001", S(impedance=0.001)),
        ("solref", "impedance d 0.03", S(impedance=0.03)),
        ("solref", "impedance d 0.1", S(impedance=0.1)),
        ("solref", "impedance d 0.2", S(impedance=0.2)),
        ("solref", "impedance d 0.5", S(impedance=0.5)),
        ("solref", "MuJoCo default solref (0.02, 1), solimp (0.9, 0.95, 0.001, 0.5, 2)",
         S(solref=(0.02, 1.0), solimp=(0.9, 0.95, 0.001, 0.5, 2.0))),
        ("solref", "derived solref, solimp width shaping (0.01, 0.1, 0.001, 0.5, 2)",
         S(solimp=(0.01, 0.1, 0.001, 0.5, 2.0))),
        ("friction", "friction rows share the normal's B (MuJoCo's default; previous)",
         S(friction_relaxation_steps=None)),
        ("friction", "friction relaxation over 2 steps", S(friction_relaxation_steps=2.0)),
        ("friction", "impratio 1", S(impratio=1.0)),
        ("friction", "impratio 10", S(impratio=10.0)),
        ("friction", "impratio 100", S(impratio=100.0)),
        ("friction", "impratio 10, noslip 10", S(impratio=10.0, noslip_iterations=10)),
        ("friction", "impratio 1e4, noslip 10", S(noslip_iterations=10)),
    ]
    if quick:
        keep = {"tangent dish, sphere r_s 0.2 m, 0.5 ms, Euler, Newton, d 0.01, impratio 1e4, "
                "friction relaxation 1 step",
                "facets h 0.04 R (previous default)", "timestep 1 ms", "impratio 10"}
        return [x for x in full if x[1] in keep]
    return full


# --- per-setting side measurements -----------------------------------------------------------

def measure_creep(settings: me.MujocoSettings, mu: float = 0.07, T: float = 2.0) -> float:
    """Slip speed of a rigid structure held by friction under 0.5 mu W [m/s]."""
    s = Structure(T0=0.0, mu=mu)
    dt = 0.005
    t = np.arange(int(T / dt) + 1) * dt
    a = np.zeros((t.size, 3))
    a[:, 0] = 0.5 * mu * G * np.minimum(t / 0.2, 1.0)
    out_dt = settings.timestep * math.ceil(0.005 / settings.timestep - 1e-9)
    r = me.simulate(s, gm.GroundMotion(dt=dt, accel=a, event="creep", station="synthetic"),
                    settings=settings, output_dt=out_dt)
    if not r.success:
        return math.nan
    late = r.t >= T / 2
    return abs(float(np.polyfit(r.t[late], r.ub[late, 0], 1)[0]))


def measure_restitution(settings: me.MujocoSettings, v0: float = 0.3) -> float:
    """Rebound over impact speed of the pivot in a drop without gravity at ``v0`` [-]."""
    s = Structure(T0=0.0)
    m = me.compile_model(s, settings)
    d = mujoco.MjData(m)
    idx = me._Indices(m, True)
    me._initial_state(m, d, s, idx, 0.0)
    z_touch = float(d.qpos[idx.base_q[2]]) + s.W / s.kv_eff
    spec = me.build_spec(s, settings)
    spec.option.gravity = [0.0, 0.0, 0.0]
    m = spec.compile()
    d = mujoco.MjData(m)
    iz, vz = idx.base_q[2], idx.base_v[2]
    me._initial_state(m, d, s, idx, 0.0)
    d.qpos[iz] = z_touch
    d.qvel[:] = 0.0
    d.qvel[vz] = -v0
    for _ in range(int(round(0.1 / m.opt.timestep))):
        mujoco.mj_step(m, d)
        if d.qpos[iz] > z_touch or not np.isfinite(d.qpos).all():
            break
    if sum(w.number for w in d.warning) or not d.qpos[iz] > z_touch:
        return math.nan
    return float(d.qvel[vz] / v0)


def probe_sdf_bowl(*, radius: float = 1.2, zc: float = 1.0, r_s: float = 0.2,
                   thickness: float = 0.1, pen: float = 1e-4) -> list[dict]:
    """MuJoCo's SDF ``bowl`` plugin against a sphere slider: is its contact usable?

    A shell of inner radius ``radius`` (the plugin's radius minus its half thickness) about
    C0 = (0, 0, zc), cut at the rim; a sphere of radius ``r_s`` placed with its centre at
    ``|q - C0| = zc + pen`` (``pen`` into the surface) at 8 plan positions. For each
    (sdf_initpoints, sdf_iterations): contacts found, the angle between the contact normal
    and the exact radial normal [deg], the error of the contact distance against ``-pen``
    [m], and the time of one ``mj_forward`` [s].
    """
    xml = f"""
    <mujoco>
      <extension><plugin plugin="mujoco.sdf.bowl"><instance name="bowl">
        <config key="height" value="{-math.sqrt((radius + thickness) ** 2 - 0.5 ** 2):.6f}"/>
        <config key="radius" value="{radius + thickness:.6f}"/>
        <config key="thickness" value="{thickness:.6f}"/>
      </instance></plugin></extension>
      <asset><mesh name="bowl"><plugin instance="bowl"/></mesh></asset>
      <worldbody>
        <geom type="sdf" name="dish" mesh="bowl" pos="0 0 {zc}"><plugin instance="bowl"/></geom>
        <body name="base">
          <joint type="slide" axis="1 0 0"/><joint type="slide" axis="0 1 0"/>
          <joint type="slide" axis="0 0 1"/>
          <geom type="sphere" size="{r_s}" mass="1"/>
        </body>
      </worldbody>
    </mujoco>"""
    c0 = np.array([0.0, 0.0, zc])
    out = []
    for ip, it in ((40, 10), (8, 20), (1, 50)):
        m = mujoco.MjModel.from_xml_string(xml)
        m.opt.sdf_initpoints, m.opt.sdf_iterations = ip, it
        d = mujoco.MjData(m)
        found, ang, derr = 0, [], []
        for x in np.linspace(-0.35, 0.35, 8):
            y = 0.05
            u = np.array([x, y, -math.sqrt(zc**2 - x * x - y * y)]) / zc
            d.qpos[:] = c0 + (zc + pen) * u
            mujoco.mj_forward(m, d)
            if d.ncon:
                found += 1
                c = d.contact[0]
                ang.append(math.degrees(math.acos(min(1.0, abs(float(c.frame[:3] @ u))))))
                derr.append(c.dist + pen)
        t0 = time.perf_counter()
        for _ in range(200):
            mujoco.mj_forward(m, d)
        out.append({"initpoints": ip, "iterations": it, "found": found, "of": 8,
                    "angle_deg_max": max(ang, default=math.nan),
                    "dist_err_max": max(map(abs, derr), default=math.nan),
                    "forward_s": (time.perf_counter() - t0) / 200})
    return out


# --- running the set -------------------------------------------------------------------------

def _errors(case: Case, mj, ref) -> dict:
    met = compare_results(mj, ref, case.structure)
    q = met["quantities"]
    if case.against == "IV":
        return {"ub_peak": q["ub"]["peak_error"], "V_peak": q["V"]["peak_error"],
                "N_max": q["N"]["peak_error"], "ub_nrmse": q["ub"]["nrmse"]}
    a, b = mj.peaks["uplift_s"], ref.peaks["uplift_s"]
    return {"uplift_time": (a - b) / b if b > 0 else math.inf,
            "impact_N": q["N"]["peak_error"]}


def run_setting(settings: me.MujocoSettings, case_list: list[Case], refs: dict) -> dict:
    t_start = time.perf_counter()
    rows = []
    for c in case_list:
        me.compile_model(c.structure, settings)  # compile outside the timing (cached)
        t0 = time.perf_counter()
        # output every 5 ms, or the next whole multiple of a coarser step (compare interpolates)
        out_dt = settings.timestep * math.ceil(0.005 / settings.timestep - 1e-9)
        mj = me.simulate(c.structure, c.motion, ub0=c.ub0, output_dt=out_dt, settings=settings)
        wall = time.perf_counter() - t0
        if c.name == BENCH_CASE and mj.success:  # the real-time figure: best of two runs
            t0 = time.perf_counter()
            me.simulate(c.structure, c.motion, ub0=c.ub0, output_dt=out_dt, settings=settings)
            wall = min(wall, time.perf_counter() - t0)
        row = {"case": c.name, "against": c.against, "wall_s": wall,
               "duration_s": c.motion.duration, "ok": mj.success, "message": mj.message,
               "contacts_mean": mj.params.get("mujoco_contacts_per_step_mean", math.nan),
               "nstep": mj.params.get("mujoco_nstep", 0)}
        if mj.success:
            row["errors"] = _errors(c, mj, refs[c.name])
            tol = TOL_IV if c.against == "IV" else TOL_PHYS
            row["ratio"] = max(abs(v) / tol[k] for k, v in row["errors"].items())
        rows.append(row)
    out = {"rows": rows, "creep": measure_creep(settings),
           "restitution": measure_restitution(settings)}
    out["elapsed_s"] = time.perf_counter() - t_start
    return out


def summarise(res: dict) -> dict:
    rows = res["rows"]
    ok = all(r["ok"] for r in rows)
    worst = {}
    for r in rows:
        for k, v in r.get("errors", {}).items():
            worst[k] = max(worst.get(k, 0.0), abs(v))
    bench = [r for r in rows if r["case"] == BENCH_CASE]
    rt = (bench[0]["duration_s"] / bench[0]["wall_s"]) if bench and bench[0]["ok"] else math.nan
    n_checks = sum(len(r.get("errors", {})) for r in rows)
    n_pass = sum(
        abs(v) <= (TOL_IV if r["against"] == "IV" else TOL_PHYS)[k]
        for r in rows for k, v in r.get("errors", {}).items())
    return {
        "ok": ok, "worst": worst,
        "ratio": max((r["ratio"] for r in rows if "ratio" in r), default=math.inf)
        if ok else math.inf,
        "mean_ratio": float(np.mean([r["ratio"] for r in rows if "ratio" in r]))
        if ok else math.inf,
        "wall": sum(r["wall_s"] for r in rows), "rt": rt,
        "contacts": bench[0]["contacts_mean"] if bench else math.nan,
        "n_pass": n_pass, "n_checks": n_checks,
        "failed": [f"{r['case']}: {r['message']}" for r in rows if not r["ok"]],
    }


#: Issue 3's contact requirements a default must also meet: drop restitution within 0.02 of
#: e, and creep of a stuck slider below a tenth of the stick threshold (tests/test_mujoco_engine).
E_TOL = 0.02
CREEP_MAX = 0.1 * me.MujocoSettings().stick_speed


def eligible(sm: dict, res: dict) -> bool:
    """Runs all succeed, >= 50x real time on Corralitos xyz, e and creep within issue 3's."""
    return (sm["ok"] and sm["rt"] >= REAL_TIME_TARGET
            and abs(res["restitution"] - Structure().e) <= E_TOL
            and res["creep"] < CREEP_MAX)


#: Settings whose worst and mean error/tolerance are this close to the best are tied: the worst
#: sits at the floor of the gap model against case IV (0.79, the "for scale" row), and peak N
#: of two k_v-compliant runs differ by this much from step-level timing alone.
TIE_WORST, TIE_MEAN = 0.02, 0.01


def _contact_dynamics_ratio(res: dict) -> float:
    """Worst error/tolerance on the gap-model checks (uplift time, impact N): the contact's
    own dynamics, which the k_v, e mapping controls."""
    return max((abs(v) / TOL_PHYS[k] for r in res["rows"] if r["against"] != "IV" and r["ok"]
                for k, v in r["errors"].items()), default=math.inf)


def choose_default(table):
    """Issue 4's rule: the most accurate eligible setting.

    Most accurate: the smallest worst error/tolerance over the set, then the smallest mean;
    settings within ``TIE_WORST`` and ``TIE_MEAN`` of the best on both are tied, and among
    them the one with the most accurate contact dynamics (gap-model checks) is chosen.
    """
    ok = [x for x in table if eligible(x[3], x[4])]  # (group, label, settings, summary, res)
    if not ok:
        return None
    best_w = min(x[3]["ratio"] for x in ok)
    best_m = min(x[3]["mean_ratio"] for x in ok)
    tied = [x for x in ok if x[3]["ratio"] <= best_w + TIE_WORST
            and x[3]["mean_ratio"] <= best_m + TIE_MEAN]
    return min(tied, key=lambda x: _contact_dynamics_ratio(x[4]))


# --- markdown --------------------------------------------------------------------------------

def _pct(v) -> str:
    return "—" if v is None or not math.isfinite(v) else f"{100 * v:.2f}"


def _machine() -> str:
    cpu = platform.processor() or "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import os

    return (f"{cpu}, {os.cpu_count()} logical cores (shared with other jobs; MuJoCo runs on "
            f"one thread), Python {platform.python_version()}, MuJoCo {mujoco.__version__}, "
            f"{platform.system()} {platform.release()}")


def _commit() -> str:
    try:
        root = Path(__file__).resolve().parents[1]
        h = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=root,
                           capture_output=True, text=True, check=True).stdout.strip()
        mine = ["fps_mj/mujoco_engine.py", "fps_mj/mujoco_dish.py", "fps_mj/compare.py",
                "fps_mj/validate.py", "reference_solver", "benchmarks/fidelity_table.py"]
        dirty = subprocess.run(["git", "status", "--porcelain", "--", *mine],
                               cwd=root, capture_output=True, text=True).stdout.strip()
        return h + (" (with uncommitted changes to the engine, reference or this script)"
                    if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def _engine_commit() -> str:
    """Last commit of the files the results depend on ("unknown" if any is uncommitted)."""
    files = ["fps_mj/mujoco_engine.py", "fps_mj/mujoco_dish.py", "fps_mj/compare.py",
             "fps_mj/validate.py", "fps_mj/scenario.py", "fps_mj/ground_motion.py",
             "reference_solver"]
    root = Path(__file__).resolve().parents[1]
    try:
        if subprocess.run(["git", "status", "--porcelain", "--", *files], cwd=root,
                          capture_output=True, text=True).stdout.strip():
            return "unknown"
        return subprocess.run(["git", "log", "-1", "--format=%h", "--", *files], cwd=root,
                              capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def markdown(table, case_list, chosen, *, quick: bool, total_s: float, sdf=None,
             floor=None) -> str:
    now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    L = [
        "# MuJoCo contact fidelity: settings against the reference solver",
        "",
        f"Generated by `benchmarks/fidelity_table.py{' --quick' if quick else ''}` on {now}, "
        f"commit {_commit()} (engine and reference last changed in {_engine_commit()}; the "
        f"runs were made at that engine state).  ",
        f"Machine: {_machine()}. Whole table: {total_s:.0f} s of runs.",
        "",
        "Scenarios (issue 4, point 2): " + "; ".join(c.name for c in case_list) + ". "
        "No-uplift scenarios are held against case IV, uplift ones against the physical gap "
        "model. Errors are signed peak errors (MuJoCo − reference)/reference, and the NRMSE of "
        "|ub| (RMS of the vector difference over the reference peak), in percent; the "
        "columns give the worst (largest magnitude) over the scenarios. *worst/tol* is the "
        "largest error over its `fps-mj validate` tolerance (|ub| 2 %, V 3 %, N 3 %, NRMSE "
        "5 %, uplift time 10 %, impact N 15 %): below 1 every check of the set passes. "
        "*wall* is the MuJoCo time of the whole set; *x RT* the real-time factor on "
        "Corralitos xyz, T0 0.5 s (40 s of record; best of two runs, model compiled "
        "beforehand); *c/step* the "
        "mean slider contacts per step there. *creep*: slip speed of a stuck slider under "
        "0.5 μW; *e*: restitution of a 0.3 m/s drop (target 0.9 ± 0.02).",
        "",
        "| group | setting | ok | max \\|ub\\| err % | max V err % | max N err % | "
        "max NRMSE ub % | max uplift t err % | max impact N err % | worst/tol | checks passed "
        "| wall s | x RT | c/step | creep µm/s | e |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for group, label, _s, sm, res in table:
        w = sm["worst"]
        mark = " **(chosen)**" if chosen is not None and label == chosen[1] else ""
        L.append(
            f"| {group} | {label}{mark} | {'yes' if sm['ok'] else 'FAILED'} | "
            f"{_pct(w.get('ub_peak'))} | {_pct(w.get('V_peak'))} | {_pct(w.get('N_max'))} | "
            f"{_pct(w.get('ub_nrmse'))} | {_pct(w.get('uplift_time'))} | "
            f"{_pct(w.get('impact_N'))} | "
            f"{sm['ratio']:.2f} | {sm['n_pass']}/{sm['n_checks']} | {sm['wall']:.1f} | "
            f"{sm['rt']:.0f} | {sm['contacts']:.2f} | {1e6 * res['creep']:.3g} | "
            f"{res['restitution']:.3f} |".replace("| nan |", "| — |").replace("| inf |",
                                                                             "| — |"))
    if floor:
        w = {}
        for e in floor.values():
            for k, v in (e or {}).items():
                w[k] = max(w.get(k, 0.0), abs(v))
        L.append(f"| for scale | reference gap model (k_v, e) instead of MuJoCo | — | "
                 f"{_pct(w.get('ub_peak'))} | {_pct(w.get('V_peak'))} | "
                 f"{_pct(w.get('N_max'))} | {_pct(w.get('ub_nrmse'))} | — | — | — | — | — | "
                 f"— | — | — | — |")
    failed = [(label, sm["failed"]) for _g, label, _s, sm, _r in table if sm["failed"]]
    if failed:
        L += ["", "Failed runs:", ""]
        for label, msgs in failed:
            for m in msgs:
                L.append(f"- {label} — {m}")
    L += ["", "## Per scenario", ""]
    for group, label, _s, sm, res in table:
        if not (group == "default" or (chosen is not None and label == chosen[1])
                or label.startswith("facets h 0.04 R (previous")
                or label.startswith("friction rows share")):
            continue
        L += [f"### {label}", "",
              "| scenario | vs | errors % | worst/tol | wall s | steps | c/step | "
              "gap model vs IV, % |",
              "|---|---|---|---|---|---|---|---|"]
        for r in res["rows"]:
            fl = (floor or {}).get(r["case"])
            fl = ", ".join(f"{k} {100 * v:+.2f}" for k, v in fl.items()) if fl else "—"
            if r["ok"]:
                errs = ", ".join(f"{k} {100 * v:+.2f}" for k, v in r["errors"].items())
                L.append(f"| {r['case']} | {r['against']} | {errs} | {r['ratio']:.2f} | "
                         f"{r['wall_s']:.2f} | {r['nstep']} | {r['contacts_mean']:.2f} | "
                         f"{fl} |")
            else:
                L.append(f"| {r['case']} | {r['against']} | FAILED: {r['message']} | — | "
                         f"{r['wall_s']:.2f} | — | — | {fl} |")
        L.append("")
    if sdf:
        L += ["## MuJoCo's SDF bowl (plugin `mujoco.sdf.bowl`), probed", "",
              "Sphere slider (r_s 0.2 m) pressed 0.1 mm into a bowl of inner radius 1.2 m "
              "(plugin thickness 0.1 m), at 8 plan positions out to 0.35 m; exact contact "
              "normal radial, exact distance −0.1 mm.", "",
              "| sdf_initpoints | sdf_iterations | contacts found | max normal error deg | "
              "max distance error µm | mj_forward µs |", "|---|---|---|---|---|---|"]
        for r in sdf:
            L.append(f"| {r['initpoints']} | {r['iterations']} | {r['found']}/{r['of']} | "
                     f"{r['angle_deg_max']:.3f} | {1e6 * r['dist_err_max']:.1f} | "
                     f"{1e6 * r['forward_s']:.1f} |".replace("nan", "—"))
        L += ["", "Not usable as a dish: the SDF collision (gradient descent from sampled "
              "points) misses the contact or returns normals off by about 1° (a tangential "
              "force error of about 0.017 N against μ N = 0.07 N) and distances off by tens "
              "of µm against a 100 µm static deflection, at 30–150 µs per step.", ""]
    L += ["## Choice of the defaults", ""]
    if chosen is not None:
        ok = [x for x in table if eligible(x[3], x[4])]
        bw = min(x[3]["ratio"] for x in ok)
        bm = min(x[3]["mean_ratio"] for x in ok)
        tied_text = "; ".join(
            f"{x[1]} (worst {x[3]['ratio']:.3f}, mean {x[3]['mean_ratio']:.3f}, contact "
            f"dynamics {_contact_dynamics_ratio(x[4]):.3f})" for x in ok
            if x[3]["ratio"] <= bw + TIE_WORST and x[3]["mean_ratio"] <= bm + TIE_MEAN)
    if chosen is None:
        L.append(f"No setting reached {REAL_TIME_TARGET:.0f}x real time with all runs "
                 "successful.")
    else:
        L.append(f"Rule (issue 4): of the settings whose runs all succeed, that run "
                 f"Corralitos xyz at least {REAL_TIME_TARGET:.0f}x faster than real time and "
                 f"that meet issue 3's contact checks (drop restitution within ±{E_TOL} of "
                 f"e = 0.9, creep below {1e6 * CREEP_MAX:.0f} µm/s), the one with the "
                 f"smallest worst error/tolerance, then the smallest mean error/tolerance; "
                 f"settings within {TIE_WORST} (worst) and {TIE_MEAN} (mean) of the best are "
                 f"tied (the worst sits at the gap model's own floor against case IV, the "
                 f"*for scale* row), and of those the one whose contact dynamics (uplift time "
                 f"and impact N against the gap model) are the most accurate. Tied: "
                 f"{tied_text}. Chosen: **{chosen[1]}** "
                 f"(worst/tol {chosen[3]['ratio']:.2f}, {chosen[3]['rt']:.0f}x real time).")
    L.append("")
    return "\n".join(L)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="a few settings on three scenarios")
    p.add_argument("--out", default=None, help="markdown file to write (default: print)")
    p.add_argument("--only", nargs="*", default=None,
                   help="run only the settings whose label contains one of these strings")
    p.add_argument("--cache", default=None,
                   help="pickle file of per-setting results, reused for a setting when the "
                        "commit, the scenario set and the settings are the same")
    args = p.parse_args(argv)
    import pickle

    cache = {}
    if args.cache and Path(args.cache).exists():
        cache = pickle.loads(Path(args.cache).read_bytes())
    engine = _engine_commit()

    case_list = cases(args.quick)
    refs = {}
    for c in case_list:
        refs[c.name] = reference_solver.simulate(c.structure, c.motion, case=c.against,
                                                 ub0=c.ub0, output_dt=0.005)
        if not refs[c.name].success:
            print(f"reference failed on {c.name}: {refs[c.name].message}", file=sys.stderr)
            return 2
    # the physical gap model (k_v, e) against case IV: what any contact of stiffness k_v differs
    # from the rigid constraint by, whatever its numerics (a floor for MuJoCo's errors vs IV)
    floor = {}
    for c in case_list:
        if c.against == "IV":
            g = reference_solver.simulate(c.structure, c.motion, case="physical", ub0=c.ub0,
                                          output_dt=0.005)
            floor[c.name] = _errors(c, g, refs[c.name]) if g.success else None
    me.simulate(Structure(), gm.free(0.01))  # JIT of the stepping loop, outside the timings
    table = []
    for group, label, st in settings_list(args.quick):
        if args.only and not any(o in label for o in args.only):
            continue
        t0 = time.perf_counter()
        key = (engine, args.quick, label, repr(st))
        if key in cache and engine != "unknown":
            res = cache[key]
        else:
            res = run_setting(st, case_list, refs)
            cache[key] = res
            if args.cache:
                Path(args.cache).write_bytes(pickle.dumps(cache))
        sm = summarise(res)
        table.append((group, label, st, sm, res))
        print(f"{label}: ok {sm['ok']}, worst/tol {sm['ratio']:.2f}, "
              f"{sm['n_pass']}/{sm['n_checks']} pass, x RT {sm['rt']:.0f}, "
              f"{time.perf_counter() - t0:.0f} s", file=sys.stderr, flush=True)
    chosen = choose_default(table)
    sdf = None if args.quick else probe_sdf_bowl()
    total = sum(res.get("elapsed_s", math.nan) for *_x, res in table)
    md = markdown(table, case_list, chosen, quick=args.quick, total_s=total, sdf=sdf,
                  floor=floor)
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(md)
    else:
        print(md)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
