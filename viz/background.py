"""Log a run to rerun from a second process, started before the run.

Importing rerun-sdk (with the pyarrow and pandas it pulls in) takes about 0.5 s, several times
the reference solver's 40 s solve. ``fps-mj simulate --rrd`` therefore starts this logger
process first: it imports rerun on the other core while the parent imports its engine and
solves, then receives the result through a pipe and writes the ``.rrd`` (atomically, through
:func:`viz.recording.save_single`). What the user waits for is then the logging itself, not
the import. Errors come back as one line.
"""

from __future__ import annotations

import pickle
import subprocess
import sys

_WORKER = r"""
import pickle, sys
try:
    import rerun  # noqa: F401  the slow import, overlapped with the parent's run
    import pandas  # noqa: F401  pyarrow imports it on its first conversion anyway
except ImportError:
    pass
from viz import recording
payload = sys.stdin.buffer.read()
if not payload:
    sys.exit(0)  # the parent had nothing to log
result, structure = pickle.loads(payload)
try:
    recording.save_single(result, structure, sys.argv[1])
except Exception as exc:  # one line back to the parent
    print(f"{type(exc).__name__}: {exc}".splitlines()[0], file=sys.stderr)
    sys.exit(2)
"""


class BackgroundRecorder:
    """A logger process for one ``.rrd`` file.

    Parameters
    ----------
    path : str or os.PathLike
        The ``.rrd`` file to write.
    """

    def __init__(self, path) -> None:
        self.path = str(path)
        self._proc = subprocess.Popen([sys.executable, "-c", _WORKER, self.path],
                                      stdin=subprocess.PIPE, stdout=subprocess.DEVNULL,
                                      stderr=subprocess.PIPE)

    def save(self, result, structure) -> None:
        """Send the run to the logger and wait until the file is written.

        Raises
        ------
        ValueError
            If logging failed; the message names the file and the cause.
        """
        _, err = self._proc.communicate(pickle.dumps((result, structure)))
        if self._proc.returncode != 0:
            lines = err.decode(errors="replace").strip().splitlines()
            cause = lines[-1] if lines else f"exit code {self._proc.returncode}"
            raise ValueError(f"--rrd {self.path}: logging failed: {cause}")

    def cancel(self) -> None:
        """Stop the logger without writing anything."""
        if self._proc.poll() is None:
            self._proc.communicate(b"")
