"""The ``tailload`` command line: the dispatcher.

Every sub-command lives in a module of this package that provides ``COMMAND`` (its name), ``HELP``
(one line), ``add_arguments(parser)`` and ``main(args) -> int``; this module only
dispatches. Bad input of any kind ends with one line ``tailload: error: ...`` on
stderr and exit status 2, never a traceback, never a partial output file.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence
from types import ModuleType

__all__ = ["main_cli", "build_parser"]

#: Modules that provide sub-commands, in the order ``--help`` lists them.
COMMAND_MODULES: tuple[str, ...] = (
    "tailload.cli.run",
    "tailload.cli.sweep",
    "tailload.cli.plot",
    "tailload.cli.reproduce",
    "tailload.cli.animate",
    "tailload.cli.actuation",
    "tailload.cli.simulate",
    "tailload.cli.optimize",
    "tailload.cli.robot",
    "tailload.cli.compile",
)


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"tailload: error: {message}\n")


def _command_name(module: str) -> str:
    """The sub-command a module of :data:`COMMAND_MODULES` provides (its last name)."""
    return module.rsplit(".", 1)[1]


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The argument parser with every sub-command.

    Parameters
    ----------
    command : str, optional
        The sub-command about to run: only its module is imported (the others, whose
        imports can take a second, are listed by name only; enough to run one command).
        Default: every module, for the full ``--help``.
    """
    from tailload import __version__

    parser = _Parser(
        prog="tailload",
        description="Loading a continuum robotic tail exerts on the robot carrying it "
        "(Rone & Ben-Tzvi, IDETC 2014).",
    )
    parser.add_argument("--version", action="version", version=f"tailload {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    names = [_command_name(name) for name in COMMAND_MODULES]
    for name, module_name in zip(names, COMMAND_MODULES):
        if command in names and name != command:
            sub.add_parser(name)  # not about to run: its name only
            continue
        module: ModuleType = importlib.import_module(module_name)
        p = sub.add_parser(module.COMMAND, help=module.HELP, description=module.HELP)
        module.add_arguments(p)
        p.set_defaults(_module=module)
    return parser


def main_cli(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``tailload`` console script."""
    arguments = list(sys.argv[1:] if argv is None else argv)
    # the command is the first argument unless it is an option (--help, --version)
    parser = build_parser(arguments[0] if arguments and not arguments[0].startswith("-") else None)
    if not arguments:  # no command: show what there is to run
        sys.stderr.write(parser.format_help())
        print(
            "tailload: error: give a command (tailload COMMAND --help for its options)",
            file=sys.stderr,
        )
        return 2
    args = parser.parse_args(arguments)
    # the command runs in a process of its own (the console script, python -m): it may
    # keep unneeded libraries out of the process (see results.files.without_dask)
    args._own_process = argv is None
    status = _run(args)
    if args._own_process and (
        getattr(args._module, "QUICK_EXIT", False) or getattr(args, "_interrupted", False)
    ):
        # an interrupted command has cleaned up and said so: a teardown interrupted again
        # (the signal can land inside a half-done import of numba's) must not turn its
        # exit status into death by the signal
        _quick_exit(status)
    return status


def _quick_exit(status: int) -> None:
    """End this process now, with ``status``, without tearing its modules down.

    For commands that declare ``QUICK_EXIT = True``: by the time they return, every output
    is written, synced and closed, every worker and pool stopped and every lock released;
    what is left is the interpreter's own teardown, which with numba's compiled code and
    xarray loaded takes 0.3-0.5 s. Standard output and error are flushed first.
    """
    import os

    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):  # closed or broken: nothing more can be shown
            pass
    os._exit(status)


def _run(args: argparse.Namespace) -> int:
    """The command's status; bad input and the like as one line on stderr."""
    try:
        return int(args._module.main(args))
    except ValueError as exc:  # includes CaseError: bad input, named
        print(f"tailload: error: {exc}", file=sys.stderr)
        return 2
    except MemoryError:
        print(
            "tailload: error: out of memory: the run is too large for this machine "
            "(fewer samples, arc lengths or cases)",
            file=sys.stderr,
        )
        return 1
    except RuntimeError as exc:
        from tailload.actuated.rod import ConvergenceError

        if not isinstance(exc, ConvergenceError):
            raise
        print(f"tailload: error: {exc}", file=sys.stderr)
        return 1
    except OSError as exc:  # unwritable output and the like
        name = f" {exc.filename}" if exc.filename else ""
        print(f"tailload: error:{name} {exc.strerror or exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt as exc:  # Ctrl-C (130), or SIGTERM raised as Terminated (143)
        args._interrupted = True
        print(f"tailload: {str(exc) or 'interrupted'}", file=sys.stderr)
        return int(getattr(exc, "exit_status", 130))
