"""The viewer layout, built in code: the 3-D scene beside the plots, ready to read when opened.

Each plot holds the same quantity of every run, so the engines can be compared line by line.
"""

from __future__ import annotations

from collections.abc import Sequence

import rerun.blueprint as rrb

#: The plots, in display order: (title, entity paths under ``/<run>/``).
PLOTS = (
    ("N / W", ("plots/N_over_W", "plots/events/**")),
    ("f / W (isolator force)", ("plots/f_over_W/**",)),
    ("V / (m_s g) (column shear)", ("plots/V_over_msg/**",)),
    ("ub_x [m]", ("plots/ub/x",)),
    ("ub_y [m]", ("plots/ub/y",)),
    ("phase: 0 stick, 1 slip, 2 flight", ("plots/phase",)),
)


#: Direction from the 3-D view's target to its eye: from the front right, 20 degrees up.
_EYE_DIRECTION = (0.55, -0.80, 0.30)


def build_blueprint(run_names: Sequence[str], *, R: float = 1.0) -> rrb.Blueprint:
    """The default blueprint for a recording written by :mod:`viz.recording`.

    Parameters
    ----------
    run_names : sequence of str
        The run tree names (``/<name>/...``) in the recording.
    R : float
        Dish radius [m]. Frames the 3-D view: the eye looks at the middle of the storey from
        2 + 1.5 R metres away, so the view does not zoom out to fit a long force arrow at an
        impact (N can reach many times W).

    Returns
    -------
    rerun.blueprint.Blueprint
        A 3-D view (with the legend text in a second tab) on the left, a 2-column grid of time
        series plots and the phase state timeline on the right.
    """
    runs = list(run_names)
    target = (0.0, 0.0, 0.45)
    d = 2.0 + 1.5 * R
    norm = sum(c * c for c in _EYE_DIRECTION) ** 0.5
    eye = tuple(t + d * c / norm for t, c in zip(target, _EYE_DIRECTION))
    scene = rrb.Spatial3DView(
        name="3-D (ground frame)", origin="/",
        contents=["/dish/**", *[f"/{r}/world/**" for r in runs]],
        eye_controls=rrb.EyeControls3D(position=eye, look_target=target, eye_up=(0, 0, 1)),
    )
    about = rrb.TextDocumentView(name="about", origin="/about")
    plots = [
        rrb.TimeSeriesView(name=title, origin="/",
                           contents=[f"/{r}/{c}" for r in runs for c in paths])
        for title, paths in PLOTS
    ]
    states = rrb.StateTimelineView(name="phase", origin="/",
                                   contents=[f"/{r}/phase" for r in runs])
    events = rrb.TextLogView(name="events", origin="/", contents=[f"/{r}/events" for r in runs])
    right = rrb.Vertical(
        rrb.Grid(*plots, grid_columns=2),
        rrb.Tabs(states, events),
        row_shares=[5, 1],
    )
    return rrb.Blueprint(
        rrb.Horizontal(rrb.Tabs(scene, about), right, column_shares=[1, 1]),
        collapse_panels=True,
    )
