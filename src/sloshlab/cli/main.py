"""Entry point of the ``sloshlab`` command.

Each subcommand lives in a module ``sloshlab/cli/cmd_<name>.py`` that defines
``register(subparsers)``. Registration only builds the argument parser; the command's
function imports the library (and any optional extra) when it runs, so ``sloshlab
--help`` stays fast and works without extras.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys
import traceback
from collections.abc import Sequence

import sloshlab
from sloshlab.errors import SloshlabError

__all__ = ["build_parser", "main"]


def build_parser() -> argparse.ArgumentParser:
    """Build the top-level parser with every discovered subcommand."""
    parser = argparse.ArgumentParser(
        prog="sloshlab",
        description=(
            "Robotic sloshing experiments: plan container motions, solve them on a Comau "
            "arm, predict sloshing, execute, measure from video and compare."
        ),
    )
    parser.add_argument(
        "--version", action="version", version=f"sloshlab {sloshlab.__version__}"
    )
    parser.add_argument(
        "--debug", action="store_true", help="show tracebacks on errors"
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    import sloshlab.cli as cli_pkg

    names = sorted(
        m.name
        for m in pkgutil.iter_modules(cli_pkg.__path__)
        if m.name.startswith("cmd_")
    )
    for name in names:
        module = importlib.import_module(f"sloshlab.cli.{name}")
        module.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``sloshlab`` command line and return its exit code.

    Exit codes: 0 success, 1 a sloshlab error (message on stderr), 2 usage error, and a
    command may return 3 for "ran, but the check failed" (documented per command).
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "func", None) is None:
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except SloshlabError as err:
        if args.debug:
            traceback.print_exc()
        print(f"error: {err}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
