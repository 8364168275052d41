"""Entry point of the ``irb140`` command.

Every error the library raises on purpose (:class:`irb140.errors.IRB140Error`)
becomes one line on stderr and exit code 2, without a traceback; with ``--json``
also one JSON object on stdout, ``{"status": "error", "message": ...}``.
"""

from __future__ import annotations

import argparse
import os
import sys

from irb140.blas import one_blas_thread
from irb140.cli import build_fmus, gains, plan, reproduce, robustness, simulate, ssp, sweep
from irb140.errors import IRB140Error
from irb140_orchestrator.errors import OrchestratorError

COMMANDS = (plan, simulate, sweep, robustness, gains, build_fmus, ssp, reproduce)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with one sub-parser per command module."""
    parser = argparse.ArgumentParser(
        prog="irb140",
        description="Time-optimal path-constrained motion of the ABB IRB140 (3-DOF), as FMI co-simulation units.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for module in COMMANDS:
        module.add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit code (0 success, 2 bad input)."""
    from irb140.cli import output

    parser = build_parser()
    args = parser.parse_args(argv)
    output.JSON_PRINTED = False
    output.CREATED.clear()
    try:
        for key in ("scenario", "compare"):  # a shipped scenario by name, from any folder
            value = getattr(args, key, None)
            if isinstance(value, str):
                from irb140.scenario import shipped_path

                setattr(args, key, str(shipped_path(value)))
        with one_blas_thread():  # the library's matrices are small: see irb140.blas
            return int(args.execute(args) or 0)
    except (IRB140Error, OrchestratorError) as err:
        output.remove_empty_outputs()  # a refused run leaves no folder behind
        _failure(args, "error", str(err))
        return 2
    except KeyboardInterrupt:
        output.remove_empty_outputs()
        _failure(args, "interrupted", "interrupted by the user")
        return 130
    except BrokenPipeError:
        # The reader closed the pipe (`irb140 plan ... | head`): stop quietly, as the shell's tools
        # do (128 + SIGPIPE). Python's flush at exit would fail again: stdout goes to devnull.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141


def _failure(args: argparse.Namespace, status: str, message: str) -> None:
    """One stderr line; with ``--json`` also one JSON object on stdout (what a script reads), unless
    the command printed its own before it failed."""
    print(f"irb140 {args.command}: {'error: ' if status == 'error' else ''}{message}", file=sys.stderr)
    from irb140.cli import output

    if getattr(args, "json", False) and not output.JSON_PRINTED:
        output.print_json({"status": status, "message": message})


if __name__ == "__main__":
    raise SystemExit(main())
