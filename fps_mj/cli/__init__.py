"""The ``fps-mj`` command line: the only argparse code of the project."""

from .main import CLIError, build_parser, main

__all__ = ["CLIError", "build_parser", "main"]
