"""Log :class:`fps_mj.core.results.SimulationResult` objects to a rerun recording.

One recording can hold several runs (the reference solver and MuJoCo, or two reference cases),
each under its own entity tree, so that they can be compared in one viewer::

    /dish                          the spherical sliding surface (static Mesh3D), shared
    /about                         what is drawn and at what scale (static TextDocument)
    /<run>/world/slider            the slider, at the base position q = ub (Points3D)
    /<run>/world/base              the base slab, drawn just above the slider (Boxes3D)
    /<run>/world/superstructure    the superstructure, at q + u + a storey offset (Boxes3D)
    /<run>/world/column            the column from base to superstructure (LineStrips3D)
    /<run>/world/trail             the slider's path traced so far (LineStrips3D, growing)
    /<run>/world/forces/normal     the contact normal force N n on the base (Arrows3D)
    /<run>/world/forces/friction   the friction force F_mu on the base (Arrows3D)
    /<run>/plots/N_over_W          N / W
    /<run>/plots/f_over_W/{x,y}    f / W, the isolator's restoring force
    /<run>/plots/V_over_msg/{x,y}  V / (m_s g), the base shear of the columns
    /<run>/plots/ub/{x,y}          ub_x, ub_y [m]
    /<run>/plots/phase             phase code 0 stick, 1 slip, 2 flight (Scalars)
    /<run>/phase                   the phase by name, at each change (StateChange)
    /<run>/plots/events/{liftoff,impact}   markers at N / W on the N / W plot (SeriesPoints)
    /<run>/events                  the events as text (TextLog)

Every time-varying entity is on the ``time`` timeline (a duration, stored by rerun as int64
nanoseconds: the logged time of sample i is ``round(t[i] * 1e9)`` ns). Scalars are stored as
float64 exactly as computed here (``N / W`` and so on). Positions and vectors are stored by
rerun as float32. Whole series go out at once with ``send_columns``.

The 3-D scene is drawn in the ground frame (the frame the results are written in: the dish does
not move). The storey offset of the superstructure and the thickness of the slabs are for display
only; they are not part of the model.

A recording is for looking: ``.rrd`` has no compatibility guarantee across rerun releases. The
numbers belong in ``timeseries.csv`` / ``summary.json``.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import rerun as rr

from fps_mj.core.results import PHASE_LABELS, Phase, SimulationResult
from fps_mj.core.structure import G, Structure

#: rerun application id of every recording written by fps-mj.
APPLICATION_ID = "fps_mj"
#: Name of the timeline every time-varying entity is logged on (a duration [s]).
TIMELINE = "time"

#: Arrow length per unit of force for the normal force [m / W]: N = W draws 0.3 m.
NORMAL_ARROW_SCALE = 0.3
#: Arrow length per unit of force for friction [m / W]: mu W = 0.07 W draws 0.21 m. Ten times the
#: normal scale, because friction is a few per cent of W and would be invisible at 0.3 m / W.
FRICTION_ARROW_SCALE = 3.0
#: Height of the superstructure above the base in the 3-D view [m]. Display only.
STOREY_HEIGHT = 1.0
#: Height of the base slab's centre above the slider in the 3-D view [m]. Display only.
BASE_OFFSET = 0.06
#: Half sizes of the base and superstructure slabs in the 3-D view [m]. Display only.
BASE_HALF_SIZE = (0.15, 0.15, 0.03)
SUPERSTRUCTURE_HALF_SIZE = (0.2, 0.2, 0.05)
#: Radius of the slider sphere in the 3-D view [m]. Display only.
SLIDER_RADIUS = 0.03

#: Resolution of the dish mesh: rings in the radial direction and segments around.
DISH_RINGS = 24
DISH_SEGMENTS = 64

#: The trail is re-logged at most this many times, each a polyline of at most
#: ``TRAIL_MAX_VERTICES`` samples of the path so far plus the current position (bounded size:
#: at most about 800 x 400 x 12 bytes ~ 4 MB whatever the duration).
TRAIL_MAX_UPDATES = 800
TRAIL_MAX_VERTICES = 400

#: Colours of the runs, in the order they are logged (RGB).
RUN_COLORS = ((31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189))
_PHASE_COLORS = {Phase.STICK: (120, 120, 120), Phase.SLIP: (31, 160, 90),
                 Phase.FLIGHT: (220, 40, 40)}

#: Event kinds shown as markers on the N / W plot, and their marker shapes.
MARKED_EVENTS = {"liftoff": "up", "impact": "down"}


class VizError(ValueError):
    """Bad input to the viewer code; the message names the argument and its value."""


# --------------------------------------------------------------------------------------------
# Dish geometry
# --------------------------------------------------------------------------------------------
def dish_vertex_count(*, rings: int = DISH_RINGS, segments: int = DISH_SEGMENTS) -> int:
    """Number of vertices of :func:`dish_mesh`: one centre vertex plus ``rings * segments``."""
    return 1 + rings * segments


def dish_triangle_count(*, rings: int = DISH_RINGS, segments: int = DISH_SEGMENTS) -> int:
    """Number of triangles of :func:`dish_mesh`: a fan of ``segments`` around the centre, then two
    per quad of each further ring: ``segments * (2 * rings - 1)``."""
    return segments * (2 * rings - 1)


def dish_mesh(R: float, plan_radius: float, *, rings: int = DISH_RINGS,
              segments: int = DISH_SEGMENTS) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Triangle mesh of the spherical cap the slider moves on (docs/physics.md §1).

    The surface is ``z = R - sqrt(R^2 - x^2 - y^2)`` (centre of curvature ``C0 = (0, 0, R)``,
    lowest point at the origin), sampled on a polar grid: a centre vertex, then ``rings`` rings at
    radii ``plan_radius * k / rings`` (k = 1 .. rings) of ``segments`` vertices each.

    Parameters
    ----------
    R : float
        Dish radius [m] (the pendulum length).
    plan_radius : float
        Radius of the dish in plan [m], 0 < plan_radius < R.
    rings, segments : int
        Grid resolution, rings >= 1, segments >= 3.

    Returns
    -------
    vertices : (dish_vertex_count() x 3) float array [m]
    triangles : (dish_triangle_count() x 3) uint32 array of vertex indices, counter-clockwise
        seen from above (the normals point up, into the bearing).
    normals : (dish_vertex_count() x 3) float array, the unit inward normals (C0 - p) / R.
    """
    _check_dish(R, plan_radius, rings, segments)
    k = np.arange(1, rings + 1)
    r = plan_radius * k / rings  # (rings,)
    phi = 2 * np.pi * np.arange(segments) / segments  # (segments,)
    rr_, pp = np.meshgrid(r, phi, indexing="ij")  # (rings x segments)
    x = (rr_ * np.cos(pp)).ravel()
    y = (rr_ * np.sin(pp)).ravel()
    z = R - np.sqrt(R**2 - x**2 - y**2)
    vertices = np.vstack([np.zeros((1, 3)), np.column_stack([x, y, z])])
    normals = (np.array([0.0, 0.0, R]) - vertices) / R

    def vid(ring: np.ndarray, seg: np.ndarray) -> np.ndarray:  # ring 0 is the first ring
        return 1 + ring * segments + seg % segments

    s = np.arange(segments)
    fan = np.column_stack([np.zeros(segments, dtype=int), vid(0, s), vid(0, s + 1)])
    quads = []
    for ring in range(rings - 1):
        a, b = vid(ring, s), vid(ring, s + 1)
        c, d = vid(ring + 1, s), vid(ring + 1, s + 1)
        quads.append(np.column_stack([a, c, d]))
        quads.append(np.column_stack([a, d, b]))
    triangles = np.vstack([fan, *quads]).astype(np.uint32)
    return vertices, triangles, normals


def default_plan_radius(R: float, results: Sequence[SimulationResult] = ()) -> float:
    """A dish plan radius that holds the motion: 1.25 x the largest horizontal excursion of any
    run, at least 0.3 R (so a run that barely moves still shows the curvature), at most 0.95 R.
    [m]"""
    peak = 0.0
    for res in results:
        if len(res.t):
            h = np.hypot(res.ub[:, 0], res.ub[:, 1])
            h = h[np.isfinite(h)]
            if h.size:
                peak = max(peak, float(h.max()))
    return float(min(0.95 * R, max(0.3 * R, 1.25 * peak)))


def _check_dish(R, plan_radius, rings, segments) -> None:
    if not (isinstance(R, (int, float)) and math.isfinite(R) and R > 0):
        raise VizError(f"R must be a finite number > 0 [m], got {R!r}")
    if not (isinstance(plan_radius, (int, float)) and 0 < plan_radius < R):
        raise VizError(f"plan_radius must be in (0, R = {R!r}) [m], got {plan_radius!r}")
    if not (isinstance(rings, int) and rings >= 1):
        raise VizError(f"rings must be an int >= 1, got {rings!r}")
    if not (isinstance(segments, int) and segments >= 3):
        raise VizError(f"segments must be an int >= 3, got {segments!r}")


# --------------------------------------------------------------------------------------------
# Recordings
# --------------------------------------------------------------------------------------------
def new_recording(*, recording_name: str | None = None) -> rr.RecordingStream:
    """A fresh recording stream with no sink yet (attach one with ``.save``, ``.spawn``...)."""
    rec = rr.RecordingStream(APPLICATION_ID)
    if recording_name:
        rec.send_recording_name(recording_name)
    return rec


def log_scene(rec: rr.RecordingStream, structure: Structure, *, plan_radius: float,
              notes: str = "") -> None:
    """Log what never changes: the axes convention, the dish mesh and the legend text.

    Parameters
    ----------
    rec : rerun.RecordingStream
    structure : fps_mj.core.structure.Structure
        Gives the dish radius R [m].
    plan_radius : float
        Radius of the dish in plan [m].
    notes : str
        Extra markdown for the ``/about`` text (a demo's explanation).
    """
    vertices, triangles, normals = dish_mesh(structure.R, plan_radius)
    rec.log("/", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    rec.log("/dish", rr.Mesh3D(vertex_positions=vertices, triangle_indices=triangles,
                               vertex_normals=normals, albedo_factor=(170, 185, 205, 255)),
            static=True)
    # The rim, so that the dish's edge reads from any angle.
    phi = np.linspace(0, 2 * np.pi, DISH_SEGMENTS + 1)
    rim_z = structure.R - math.sqrt(structure.R**2 - plan_radius**2)
    rim = np.column_stack([plan_radius * np.cos(phi), plan_radius * np.sin(phi),
                           np.full_like(phi, rim_z)])
    rec.log("/dish/rim", rr.LineStrips3D([rim], colors=[(90, 100, 120)], radii=[0.004]),
            static=True)
    rec.log("/about", rr.TextDocument(_about_text(structure, plan_radius, notes),
                                      media_type=rr.MediaType.MARKDOWN), static=True)


def _about_text(structure: Structure, plan_radius: float, notes: str) -> str:
    text = (
        "## What is drawn\n\n"
        f"- **Dish**: spherical cap of radius R = {structure.R:g} m (pendulum period "
        f"{structure.isolated_period:.2f} s), drawn to a plan radius of {plan_radius:.2f} m.\n"
        "- **Slider** (sphere): at the base position q = ub, relative to the ground; the trail is "
        "its path so far.\n"
        f"- **Base** (thin slab) just above the slider; **superstructure** (slab) at q + u + "
        f"{STOREY_HEIGHT:g} m up. The storey height and slab sizes are for display only; u is "
        "drawn at true scale.\n"
        f"- **Arrows** at the slider: normal force N n at {NORMAL_ARROW_SCALE:g} m per W, "
        f"friction F_mu at {FRICTION_ARROW_SCALE:g} m per W (ten times larger, to be readable).\n"
        "- **Plots**: N/W, f/W (isolator force), V/(m_s g) (column shear), ub_x, ub_y, phase "
        "(0 stick, 1 slip, 2 flight). Triangles on N/W mark liftoff (up) and impact (down).\n"
        "- Everything is in the ground frame, z up, SI units.\n"
    )
    if notes:
        text = notes.rstrip() + "\n\n" + text
    return text


def log_run(rec: rr.RecordingStream, result: SimulationResult, structure: Structure, *,
            name: str, color: Sequence[int] = RUN_COLORS[0]) -> None:
    """Log one run's time histories under ``/<name>/``.

    Parameters
    ----------
    rec : rerun.RecordingStream
    result : fps_mj.core.results.SimulationResult
    structure : fps_mj.core.structure.Structure
        Gives W [N], m_s [kg] and R [m] for the normalisations and the normal direction.
    name : str
        Root of this run's entity tree, e.g. ``"reference"`` or ``"mujoco"``.
    color : (3,) ints
        RGB colour of this run's bodies and plot lines.
    """
    _check_name(name)
    color = tuple(int(c) for c in color[:3])
    lighter = tuple(int(c + (255 - c) * 0.45) for c in color)
    n = len(result.t)
    root = f"/{name}"
    label = _run_label(result)
    msg = f"{label}: status {result.status.value}"
    if result.message and result.message != result.status.value:
        msg += f": {result.message}"
    rec.log(f"{root}/events", rr.TextLog(msg, level="INFO" if result.success else "ERROR"),
            static=True)
    if n == 0:
        return

    W, msg_ = structure.W, structure.m_s * G
    t = np.asarray(result.t, dtype=float)
    time = _time_column(t)
    q = np.asarray(result.ub, dtype=float)  # (n x 3) base position, ground frame
    u = np.asarray(result.u, dtype=float)   # (n x 3) column deformation r - q

    # --- 3-D bodies -----------------------------------------------------------------------
    w = f"{root}/world"
    rec.log(f"{w}/slider", rr.Points3D.from_fields(radii=[SLIDER_RADIUS], colors=[color]),
            static=True)
    rec.send_columns(f"{w}/slider", indexes=[time], columns=rr.Points3D.columns(positions=q))
    base = q + np.array([0.0, 0.0, BASE_OFFSET])
    rec.log(f"{w}/base", rr.Boxes3D.from_fields(half_sizes=[BASE_HALF_SIZE], colors=[lighter],
                                                fill_mode="solid"), static=True)
    rec.send_columns(f"{w}/base", indexes=[time], columns=rr.Boxes3D.columns(centers=base))
    top = q + u + np.array([0.0, 0.0, STOREY_HEIGHT])
    rec.log(f"{w}/superstructure",
            rr.Boxes3D.from_fields(half_sizes=[SUPERSTRUCTURE_HALF_SIZE], colors=[color],
                                   fill_mode="solid"), static=True)
    rec.send_columns(f"{w}/superstructure", indexes=[time],
                     columns=rr.Boxes3D.columns(centers=top))
    column = np.stack([base + [0, 0, BASE_HALF_SIZE[2]],
                       top - [0, 0, SUPERSTRUCTURE_HALF_SIZE[2]]], axis=1)  # (n x 2 x 3)
    rec.log(f"{w}/column", rr.LineStrips3D.from_fields(colors=[color], radii=[0.008]),
            static=True)
    rec.send_columns(f"{w}/column", indexes=[time], columns=rr.LineStrips3D.columns(
        strips=_strips_array(column.reshape(-1, 3), np.arange(0, 2 * n + 1, 2))))
    t_trail, strips = _growing_trail(t, q)
    rec.log(f"{w}/trail", rr.LineStrips3D.from_fields(colors=[color], radii=[0.004]),
            static=True)
    rec.send_columns(f"{w}/trail", indexes=[_time_column(t_trail)],
                     columns=rr.LineStrips3D.columns(strips=strips))

    # --- contact forces on the base ---------------------------------------------------------
    normal = _inward_normal(q, structure.R)
    N = np.asarray(result.N, dtype=float)
    rec.log(f"{w}/forces/normal", rr.Arrows3D.from_fields(colors=[(40, 40, 200)], radii=[0.006]),
            static=True)
    rec.send_columns(f"{w}/forces/normal", indexes=[time], columns=rr.Arrows3D.columns(
        origins=q, vectors=normal * (N / W * NORMAL_ARROW_SCALE)[:, None]))
    f_mu = np.asarray(result.f_mu, dtype=float)
    rec.log(f"{w}/forces/friction",
            rr.Arrows3D.from_fields(colors=[(200, 40, 40)], radii=[0.006]), static=True)
    rec.send_columns(f"{w}/forces/friction", indexes=[time], columns=rr.Arrows3D.columns(
        origins=q, vectors=f_mu / W * FRICTION_ARROW_SCALE))

    # --- plots --------------------------------------------------------------------------------
    p = f"{root}/plots"
    _scalars(rec, f"{p}/N_over_W", time, N / W, name=f"{label} N/W", color=color)
    f = np.asarray(result.f, dtype=float)
    V = np.asarray(result.V, dtype=float)
    for j, axis in enumerate("xy"):
        shade = color if axis == "x" else lighter
        _scalars(rec, f"{p}/f_over_W/{axis}", time, f[:, j] / W, name=f"{label} f_{axis}/W",
                 color=shade)
        _scalars(rec, f"{p}/V_over_msg/{axis}", time, V[:, j] / msg_,
                 name=f"{label} V_{axis}/(m_s g)", color=shade)
        _scalars(rec, f"{p}/ub/{axis}", time, q[:, j], name=f"{label} ub_{axis} [m]", color=color)
    phase = np.asarray(result.phase, dtype=int)
    _scalars(rec, f"{p}/phase", time, phase.astype(float),
             name=f"{label} phase (0 stick, 1 slip, 2 flight)", color=color)
    _log_phase_states(rec, f"{root}/phase", t, phase)
    _log_events(rec, root, result, t, N / W, color=color)


def _run_label(result: SimulationResult) -> str:
    if result.engine == "reference":
        return f"reference {result.case}"
    return str(result.engine)


def _check_name(name: str) -> None:
    if not isinstance(name, str) or not name or not all(c.isalnum() or c in "_-" for c in name):
        raise VizError(f"name must be a non-empty entity name of letters, digits, '_' or '-', "
                       f"got {name!r}")


def _time_column(t: np.ndarray) -> rr.TimeColumn:
    # Rounded to the nearest ns (rerun itself truncates float seconds * 1e9).
    ns = np.round(np.asarray(t, dtype=float) * 1e9).astype(np.int64)
    return rr.TimeColumn(TIMELINE, duration=ns.astype("timedelta64[ns]"))


def _scalars(rec, path, time, values, *, name, color) -> None:
    rec.log(path, rr.SeriesLines(names=[name], colors=[color], widths=[1.5]), static=True)
    rec.send_columns(path, indexes=[time], columns=rr.Scalars.columns(scalars=values))


def _inward_normal(q: np.ndarray, R: float) -> np.ndarray:
    """(n x 3) unit normals (C0 - q) / |C0 - q| of the sphere through q, C0 = (0, 0, R)."""
    d = np.array([0.0, 0.0, R]) - q
    norm = np.linalg.norm(d, axis=1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(norm > 0, d / norm, np.array([0.0, 0.0, 1.0]))


def _growing_trail(t: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, object]:
    """The path traced so far as a polyline, re-logged at up to TRAIL_MAX_UPDATES times.

    Row k holds the samples ``vert[vert < upd[k]]`` of the path, then the current position
    ``p[upd[k]]``. Built as one arrow array (vectorised), not one numpy array per row.
    """
    n = len(t)
    upd = np.unique(np.linspace(0, n - 1, min(n, TRAIL_MAX_UPDATES)).round().astype(np.int64))
    vert = np.unique(np.linspace(0, n - 1, min(n, TRAIL_MAX_VERTICES)).round().astype(np.int64))
    counts = np.searchsorted(vert, upd) + 1  # earlier vertices, plus the current position
    offsets = np.concatenate([[0], np.cumsum(counts)]).astype(np.int32)
    j = np.arange(offsets[-1]) - np.repeat(offsets[:-1], counts)  # position within the row
    last = j == np.repeat(counts - 1, counts)
    idx = np.where(last, np.repeat(upd, counts), vert[np.minimum(j, len(vert) - 1)])
    return t[upd], _strips_array(p[idx], offsets)


def _strips_array(points: np.ndarray, offsets: np.ndarray):
    """Line strips as one arrow array of rerun's LineStrip3D type: strip k is
    ``points[offsets[k]:offsets[k + 1]]`` ((m x 3) points, (k + 1,) offsets). Vectorised:
    rerun's own conversion loops over the strips in Python."""
    import pyarrow as pa

    strip_type = rr.components.LineStrip3DBatch([np.zeros((2, 3))]).as_arrow_array().type
    flat = pa.array(np.ascontiguousarray(points, dtype=np.float32).ravel())
    vertices = pa.FixedSizeListArray.from_arrays(flat, type=strip_type.value_type)
    return pa.ListArray.from_arrays(pa.array(np.asarray(offsets, dtype=np.int32)), vertices,
                                    type=strip_type)


def _log_phase_states(rec, path, t, phase) -> None:
    """The phase by name at each change (and at the first sample), for a state timeline."""
    if not len(phase):
        return
    change = np.flatnonzero(np.r_[True, phase[1:] != phase[:-1]])
    rec.log(path, rr.StateConfiguration(
        values=list(PHASE_LABELS), labels=list(PHASE_LABELS),
        colors=[_PHASE_COLORS[p] for p in Phase]), static=True)
    labels = [PHASE_LABELS[int(c)] if 0 <= int(c) < len(PHASE_LABELS) else ""
              for c in phase[change]]
    rec.send_columns(path, indexes=[_time_column(t[change])],
                     columns=rr.StateChange.columns(state=labels))


def flight_events(result: SimulationResult) -> list[dict]:
    """Liftoff and impact events of a run: its located ``events`` of those kinds if it reports
    any, else the phase changes into FLIGHT (liftoff) and out of it (impact) at output samples.

    Returns a list of ``{"t": [s], "kind": "liftoff" | "impact"}`` in time order.
    """
    located = [e for e in result.events if e.get("kind") in MARKED_EVENTS]
    if located:
        return sorted(located, key=lambda e: e["t"])
    phase = np.asarray(result.phase, dtype=int)
    t = np.asarray(result.t, dtype=float)
    out = []
    for i in np.flatnonzero(phase[1:] != phase[:-1]) + 1:
        if phase[i] == Phase.FLIGHT:
            out.append({"t": float(t[i]), "kind": "liftoff"})
        elif phase[i - 1] == Phase.FLIGHT:
            out.append({"t": float(t[i]), "kind": "impact"})
    return out


def _log_events(rec, root, result, t, n_over_w, *, color) -> None:
    events = flight_events(result)
    for kind, marker in MARKED_EVENTS.items():
        te = np.array([e["t"] for e in events if e["kind"] == kind], dtype=float)
        if not te.size:
            continue
        path = f"{root}/plots/events/{kind}"
        rec.log(path, rr.SeriesPoints(names=[f"{_run_label(result)} {kind}"], markers=[marker],
                                      colors=[color], marker_sizes=[6.0]), static=True)
        rec.send_columns(path, indexes=[_time_column(te)],
                         columns=rr.Scalars.columns(scalars=np.interp(te, t, n_over_w)))
        rec.send_columns(f"{root}/events", indexes=[_time_column(te)],
                         columns=rr.TextLog.columns(text=[f"{kind} at t = {x:.4f} s" for x in te]))


# --------------------------------------------------------------------------------------------
# Whole recordings
# --------------------------------------------------------------------------------------------
def log_runs(rec: rr.RecordingStream, runs: Sequence[tuple[str, SimulationResult]],
             structure: Structure, *, plan_radius: float | None = None, notes: str = "") -> None:
    """Log the scene and every ``(name, result)`` run into ``rec``, with RUN_COLORS in order."""
    if not runs:
        raise VizError("runs must hold at least one (name, result) pair, got none")
    names = [n for n, _ in runs]
    if len(set(names)) != len(names):
        raise VizError(f"run names must be distinct, got {names!r}")
    if plan_radius is None:
        plan_radius = default_plan_radius(structure.R, [r for _, r in runs])
    log_scene(rec, structure, plan_radius=plan_radius, notes=notes)
    for k, (name, result) in enumerate(runs):
        log_run(rec, result, structure, name=name, color=RUN_COLORS[k % len(RUN_COLORS)])


def run_name(result: SimulationResult) -> str:
    """The default entity-tree name of a run: its engine (``reference`` or ``mujoco``)."""
    return "".join(c if c.isalnum() or c in "_-" else "_" for c in str(result.engine)) or "run"


def save_runs(runs: Sequence[tuple[str, SimulationResult]], structure: Structure,
              path: str | os.PathLike, *, plan_radius: float | None = None, notes: str = "",
              recording_name: str | None = None) -> None:
    """Write the runs to the ``.rrd`` file ``path``, with the blueprint. Needs no display.

    The file is written atomically (to a temporary file in the same folder, then renamed), as
    the other outputs are: it is complete when this returns, and an interrupted call leaves no
    half-written ``path``.
    """
    from .blueprint import build_blueprint

    path = Path(path)
    if path.suffix != ".rrd":
        raise VizError(f"path must end in .rrd, got {str(path)!r}")
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    rec = new_recording(recording_name=recording_name)
    rec.save(tmp, default_blueprint=build_blueprint([n for n, _ in runs], R=structure.R))
    try:
        log_runs(rec, runs, structure, plan_radius=plan_radius, notes=notes)
        rec.flush()
        rec.disconnect()  # closes the file sink: the footer is written
        os.replace(tmp, path)
    except BaseException:
        rec.disconnect()
        tmp.unlink(missing_ok=True)
        raise


def save_single(result: SimulationResult, structure: Structure, path: str | os.PathLike) -> None:
    """Write one run to the ``.rrd`` file ``path`` (``fps-mj simulate ... --rrd FILE.rrd``).

    The run's tree is named after its engine: ``/reference/...`` or ``/mujoco/...``.
    """
    save_runs([(run_name(result), result)], structure, path,
              recording_name=f"fps-mj simulate: {_run_label(result)}")
