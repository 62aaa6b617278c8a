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


def build_blueprint(run_names: Sequence[str]) -> rrb.Blueprint:
    """The default blueprint for a recording written by :mod:`viz.recording`.

    Parameters
    ----------
    run_names : sequence of str
        The run tree names (``/<name>/...``) in the recording.

    Returns
    -------
    rerun.blueprint.Blueprint
        A 3-D view (with the legend text in a second tab) on the left, a 2-column grid of time
        series plots and the phase state timeline on the right.
    """
    runs = list(run_names)
    scene = rrb.Spatial3DView(
        name="3-D (ground frame)", origin="/",
        contents=["/dish/**", *[f"/{r}/world/**" for r in runs]],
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
