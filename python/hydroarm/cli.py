"""The ``hydroarm`` command line: ``info``, ``simulate``, ``derive``, ``export``, ``view``,
``sweep``, ``size``, ``identify``.

Each subcommand lives in ``hydroarm/commands/<name>.py`` with two functions,
``add_arguments(parser)`` and ``run(args) -> int``. Errors a user can fix (a bad model file,
bad options) print one line to stderr and exit with status 2, never a traceback.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import signal
import sys
import threading
import warnings

COMMANDS = {
    "info": "print a model's joints, masses, volumes, weight and buoyancy",
    "simulate": "simulate the arm tracking a reference in air and in water; write CSV, plots, summary",
    "derive": "derive the closed-form dynamics D'(q), H(q, qd), G(q), T(q, qd) and export them",
    "export": "write the model as its model file (TOML), a URDF with UUV Simulator's plugin block, or MJCF for MuJoCo",
    "view": "write a self-contained HTML page drawing the arm: frames, wet geometry, centres of mass and buoyancy",
    "sweep": "run a design study: a grid or samples of variants on Dask, one Parquet row per run (resumable)",
    "size": "size each joint's drive from a sweep: torque-speed points, percentiles, the motors that fit",
    "identify": "fit the arm's inertial and hydrodynamic parameters to a log of motion and torque",
}


class UsageError(Exception):
    """A user error with a one-line message (exit status 2)."""


def _parser() -> argparse.ArgumentParser:
    from hydroarm import __version__

    p = argparse.ArgumentParser(prog="hydroarm", description="Dynamics and simulation of underwater manipulators.")
    p.add_argument("--version", action="version", version=f"hydroarm {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name, help_text in COMMANDS.items():
        sp = sub.add_parser(name, help=help_text, description=help_text)
        try:
            module = importlib.import_module(f"hydroarm.commands.{name}")
        except ModuleNotFoundError as e:
            if e.name != f"hydroarm.commands.{name}":
                raise
            continue
        module.add_arguments(sp)
        sp.set_defaults(_module=module)
    return p


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    # a model file's warning already says FILE:LINE: FIELD: what; no Python source location
    print(f"hydroarm: warning: {message}", file=sys.stderr)


@contextlib.contextmanager
def terminate_as_interrupt():
    """For the duration of the block, SIGTERM raises ``KeyboardInterrupt`` as Ctrl-C does, so
    that a terminated command unwinds the same way (its staged or temporary files removed, no
    output left half-written, exit status 130); the previous handler is restored afterwards.
    Only the main thread can handle signals: elsewhere the block runs unchanged."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def interrupt(signum, frame):
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous if previous is not None else signal.SIG_DFL)


def main(argv: list[str] | None = None) -> int:
    from . import ModelError, SimulationError

    parser = _parser()
    args = parser.parse_args(argv)
    module = getattr(args, "_module", None)
    if module is None:
        print(f"hydroarm: the '{args.command}' command is not available in this build", file=sys.stderr)
        return 2
    try:
        with warnings.catch_warnings(), terminate_as_interrupt():
            warnings.simplefilter("default")
            warnings.showwarning = _show_warning
            return int(module.run(args) or 0)
    except (ModelError, UsageError) as e:
        print(f"hydroarm: error: {e}", file=sys.stderr)
        return 2
    except SimulationError as e:
        print(f"hydroarm: simulation failed: {e}", file=sys.stderr)
        return 1
    except ValueError as e:
        print(f"hydroarm: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("hydroarm: interrupted", file=sys.stderr)
        return 130
    except OSError as e:
        # a file that could not be read or written (a full disk, a folder gone): one line; the
        # outputs are written all or nothing, so nothing half-written is left
        where = f"{e.filename}: " if e.filename else ""
        print(f"hydroarm: error: {where}{e.strerror or e}", file=sys.stderr)
        return 2
    except BaseException as e:
        # a panic in the engine (pyo3's PanicException) is a bug, never the user's input
        if type(e).__name__ != "PanicException":
            raise
        print(f"hydroarm: internal error (please report it): {e}", file=sys.stderr)
        return 70


if __name__ == "__main__":
    # run as ``python -m hydroarm.cli``: use the package's copy of this module, whose
    # UsageError is the one the commands raise (this one is ``__main__``'s)
    from hydroarm.cli import main as _main

    sys.exit(_main())
