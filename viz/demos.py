"""Teaching demos: ready recordings of the behaviours an FPS bearing is known for.

Each demo is a scenario (structure, ground motion, initial displacement) and the runs to log:
the reference solver and, when it can be imported, the MuJoCo engine, in one recording.
``fps-mj demo NAME`` runs one; :data:`DEMOS` lists them with the text shown in the viewer's
``about`` tab (and in viz/README.md).
"""

from __future__ import annotations

import dataclasses
import importlib.util

from fps_mj import engines as _engines
from fps_mj.core.params import info
from fps_mj.core.results import SimulationResult
from fps_mj.core.runspec import MotionSpec, RunSpec
from fps_mj.core.structure import Structure

#: Sample interval of every demo's output [s] (the run's default).
OUTPUT_DT = info(RunSpec, "output_dt").default


@dataclasses.dataclass(frozen=True)
class Demo:
    """One teaching demo.

    Attributes
    ----------
    name : str
        The ``fps-mj demo`` argument.
    title : str
    explanation : str
        Two or three sentences: what the demo shows and what to look for.
    structure : dict
        Keyword arguments of :class:`fps_mj.core.structure.Structure` (SI units).
    record : str
        ``--record`` of the ground motion (``free``, ``pulse``, a built-in record).
    record_options : dict
        Keyword arguments of :func:`fps_mj.core.ground_motion.load_record` (``components``,
        ``duration`` [s], ``pulse_axis``, ``pulse_amp_g`` [g], ``pulse_period`` [s], ...).
    ub0 : float
        Initial isolator displacement along x [m].
    reference_case : str
        Model case of the reference solver (``IV`` or ``physical``).
    """

    name: str
    title: str
    explanation: str
    structure: dict
    record: str
    record_options: dict
    ub0: float = 0.0
    reference_case: str = "IV"

    def make_structure(self) -> Structure:
        return Structure(**self.structure)

    def motion_spec(self) -> MotionSpec:
        opts = dict(self.record_options)
        if "pulse_amp_g" in opts:
            opts["pulse_amp"] = opts.pop("pulse_amp_g")
        return MotionSpec(record=self.record, **opts)

    def make_motion(self):
        return self.motion_spec().load()

    def run_spec(self, engine: str) -> RunSpec:
        """The demo's run on ``engine`` (the reference in ``reference_case``)."""
        return RunSpec(structure=self.make_structure(), motion=self.motion_spec(),
                       engine=engine, case=self.reference_case if engine == "reference"
                       else None, ub0=self.ub0, output_dt=OUTPUT_DT)

    @property
    def notes(self) -> str:
        """Markdown for the recording's ``about`` tab."""
        return f"# Demo: {self.title}\n\n{self.explanation}\n\n{MUJOCO_NOTE}\n"


#: Said with every demo: what the MuJoCo run shows differently, and why.
MUJOCO_NOTE = (
    "In the MuJoCo run the soft contact creeps while the bearing is nominally stuck (tens of "
    "micrometres before a breakaway, a fraction of a mm/s after the free vibration stops), and "
    "the engine reports that creep as slip: compare the positions, not only the phase labels."
)


DEMOS: dict[str, Demo] = {d.name: d for d in (
    Demo(
        name="free",
        title="free vibration of the pendulum",
        explanation=(
            "The base is released from rest at ub_x = 0.2 m with no ground motion (mu = 0.02) "
            "and swings in the dish like a pendulum of length R. Look at ub_x: each half cycle "
            "lasts about pi sqrt(R/g) = 1.0 s whatever the amplitude, and friction takes about "
            "2 mu R = 0.04 m off each swing (a straight-line decay, not the exponential of "
            "viscous damping); the slider stops for an instant at each reversal (phase 0) and "
            "sticks for good once it is back within mu R = 0.02 m of the centre."
        ),
        structure=dict(mu=0.02),
        record="free", record_options=dict(duration=8.0), ub0=0.2,
    ),
    Demo(
        name="stick-slip",
        title="stick-slip under a pulse",
        explanation=(
            "One full-sine cycle of ground acceleration, 0.25 g over 1 s along x. While the "
            "demand stays below the friction limit the bearing sticks (phase 0) and the building "
            "rides the ground as a fixed-base structure; once the isolator force f/W reaches "
            "about mu = 0.07 it breaks away and slides (phase 1). Look at f/W: flat at +-mu "
            "plus the pendulum's ub/R while sliding, and how the slider sticks again at each "
            "velocity reversal, and at the end stays off centre (the residual displacement)."
        ),
        structure=dict(),
        record="pulse",
        record_options=dict(pulse_axis="x", pulse_amp_g=0.25, pulse_period=1.0, duration=8.0),
    ),
    Demo(
        name="orbit",
        title="bidirectional orbit under Corralitos (Loma Prieta 1989)",
        explanation=(
            "The two horizontal components of the Corralitos record act together, so the slider "
            "traces an orbit in plan instead of a line. Look at the trail from above and at f/W: "
            "friction opposes the velocity, not each axis separately, so the friction limit is "
            "a circle of radius mu W and the x and y forces share it; this is why a "
            "unidirectional analysis misjudges the peak displacement."
        ),
        structure=dict(),
        record="corralitos", record_options=dict(components="xy", duration=20.0),
    ),
    Demo(
        name="uplift",
        title="uplift and impact under a strong vertical pulse",
        explanation=(
            "A full-sine vertical ground acceleration of 1.5 g over 0.6 s, with the gap model of "
            "the physical case (the reference solver's 'physical' case and MuJoCo's contact). "
            "When the ground drops faster than g the bearing unloads: N/W falls to zero, the "
            "phase becomes flight (2) and the slider leaves the dish by a few centimetres. Look "
            "for the liftoff and impact markers on N/W, the spike of N at each impact, many "
            "times W, and the bounces that follow (restitution e = 0.9) before it settles."
        ),
        structure=dict(),
        record="pulse",
        record_options=dict(pulse_axis="z", pulse_amp_g=1.5, pulse_period=0.6, duration=3.0),
        reference_case="physical",
    ),
)}


def mujoco_available() -> bool:
    """True when the ``mujoco`` package (which the MuJoCo engine needs) is installed."""
    return importlib.util.find_spec("mujoco") is not None


def default_engines() -> tuple[str, ...]:
    """The reference solver, and MuJoCo when it can be imported."""
    return ("reference", "mujoco") if mujoco_available() else ("reference",)


def run_demo(demo: Demo, *, engines: tuple[str, ...] | None = None
             ) -> list[tuple[str, SimulationResult]]:
    """Simulate a demo with each engine.

    Parameters
    ----------
    demo : Demo
    engines : tuple of {"reference", "mujoco"}, optional
        Engines to run. Default: the reference solver, and MuJoCo when it can be imported.

    Returns
    -------
    list of (run name, SimulationResult)
        Named ``reference`` and ``mujoco``.
    """
    if engines is None:
        engines = default_engines()
    motion = demo.make_motion()
    return [(engine, _engines.simulate(demo.run_spec(engine), motion)) for engine in engines]
