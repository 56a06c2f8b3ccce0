"""The command line run in-process, for the tests: ``run_cli(capsys, *args)`` gives the exit
status and what it printed."""

from __future__ import annotations

from hydroarm.cli import main


def run_cli(capsys, *args):
    """``(status, stdout, stderr)`` of ``hydroarm ARGS``."""
    try:
        rc = main(list(args))
    except SystemExit as e:
        rc = e.code
    out, err = capsys.readouterr()
    return rc, out, err
