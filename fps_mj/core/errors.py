"""The one error base class of fps-mj for bad input.

Every error that a user's input can cause (a non-physical parameter, a malformed record, a
bad sweep spec) is an :class:`InputError`. It carries the offending argument, in the
library's own names (``components``, not ``--components``), or the file and line, and the
value. The command line maps the argument to its flag and prints one line; anything that is
not an :class:`InputError` is a bug and keeps its traceback.
"""

from __future__ import annotations

_UNSET = object()


class InputError(ValueError):
    """Bad input. The message names the argument or the file, and the value.

    Parameters
    ----------
    message : str
        The whole message, starting with the argument's library name or the file.
    argument : str, optional
        Library name of the offending argument (a dataclass field or keyword), if any.
    value : object, optional
        The offending value.
    path : str, optional
        The offending file or folder.
    line : int, optional
        1-based line in ``path``.
    """

    def __init__(self, message: str, *, argument: str | None = None, value=_UNSET,
                 path: str | None = None, line: int | None = None):
        super().__init__(message)
        self.argument = argument
        self.value = None if value is _UNSET else value
        self.has_value = value is not _UNSET
        self.path = None if path is None else str(path)
        self.line = line

    @property
    def message(self) -> str:
        return str(self.args[0]) if self.args else ""
