"""Entry point of the ``sloshlab`` command.

Each subcommand lives in a module ``sloshlab/cli/cmd_<name>.py`` that defines
``register(subparsers)``. Registration only builds the argument parser; the command's
function imports the library (and any optional extra) when it runs, so ``sloshlab
--help`` stays fast and works without extras.
"""

from __future__ import annotations

import argparse
import atexit
import contextlib
import importlib
import logging
import os
import pkgutil
import re
import sys
import threading
import traceback
from collections.abc import Sequence

import sloshlab
from sloshlab.errors import SloshlabError

__all__ = ["build_parser", "join_negative_values", "main"]

#: A value that starts like a negative number: ``-0.5,0.2``, ``-.5``, ``-1e-3``, ``-90 0 0``.
_NEGATIVE_VALUE = re.compile(r"^-\.?\d")


def _value_options(parser: argparse.ArgumentParser) -> set[str]:
    """Option strings of ``parser`` that take exactly one value."""
    out: set[str] = set()
    for action in parser._actions:
        if action.option_strings and action.nargs is None:
            out.update(action.option_strings)
    return out


def _subparsers(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    return {}


def join_negative_values(
    parser: argparse.ArgumentParser, argv: Sequence[str]
) -> list[str]:
    """Write ``--opt -0.5,0.2,...`` as ``--opt=-0.5,0.2,...`` so that argparse takes it.

    argparse reads a token that starts with ``-`` as an option unless it matches its
    negative-number pattern (``-1``, ``-.5``; no commas), and only while the parser has
    no option that looks like a negative number. So ``--q0 "-0.5,0.2,-1.6,0,-1.4,0.3"``
    fails with "expected one argument" although ``--q0=-0.5,...`` works. This joins such a
    token to the option before it, when that option (of the top-level parser or of the
    subcommand in use, nested ones such as ``trajectory move`` included) takes exactly one
    value. Nothing after ``--`` is touched.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The parser of :func:`build_parser`.
    argv : sequence of str
        The arguments, without the program name.

    Returns
    -------
    list of str
    """
    subs = _subparsers(parser)
    takes_value = _value_options(parser)
    out: list[str] = []
    rest = False
    for tok in argv:
        if rest or tok == "--":
            rest = True
            out.append(tok)
            continue
        prev = out[-1] if out else ""
        if _NEGATIVE_VALUE.match(tok) and prev in takes_value:
            out[-1] = f"{prev}={tok}"
            continue
        if (
            tok in subs and prev not in takes_value
        ):  # a (sub)subcommand: its own options
            current = subs[tok]
            subs = _subparsers(current)
            takes_value = _value_options(current)
        out.append(tok)
    return out


def _silence_broken_pipe() -> int:
    """End quietly on a closed stdout (the Python docs' "Note on SIGPIPE" recipe).

    The reader of our stdout went away (``sloshlab predict ... | head``): point stdout
    at devnull so the interpreter's final flush does not raise again, and exit quietly.
    """
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())
    return 141  # 128 + SIGPIPE, what a shell reports for a process killed by SIGPIPE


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

    Run as the process' own command line (``argv`` None: the console script, ``python
    -m sloshlab``), a command that started a ROS 1 node ends the process here, see
    :func:`_end_ros1_process`; called with ``argv`` (tests, scripts) it always returns.
    """
    code = _main(argv)
    if argv is None:
        _end_ros1_process(code)
    return code


def _end_ros1_process(code: int) -> None:
    """End a process that runs a rospy node now, without the interpreter's teardown.

    Issue 14 asks a long-running command to exit within 2 s of SIGINT/SIGTERM/SIGHUP.
    The command's own stop (arm decelerated to rest, log closed, summary printed) takes
    0.1-0.3 s; after it, rospy's ``atexit`` shutdown idles 0.6 s (see
    :func:`sloshlab.execution.ros1.shutdown_node`) and the teardown of an interpreter
    with rospy, numpy and the rest loaded took 0.3 s idle and up to 1.3 s at load 10 (a
    2.01 s stop in ``tests/execution/test_stops.py``). So, once the command has
    returned: the node unregisters from the master, the ``atexit`` handlers run (logging
    flushes and closes its handlers), stdout and stderr are flushed, and ``os._exit``
    ends the process with ``code``. What is skipped is only the freeing of objects.

    Nothing is done (the normal exit follows) when no rospy node was started, or when a
    thread that is not a daemon is still running: a normal exit would wait for it.
    """
    rospy = sys.modules.get("rospy")
    if rospy is None or not rospy.core.is_initialized():
        return
    main_thread = threading.main_thread()
    if any(
        t is not main_thread and not t.daemon and t.is_alive()
        for t in threading.enumerate()
    ):
        return
    from sloshlab.execution.ros1 import shutdown_node

    shutdown_node()
    atexit._run_exitfuncs()  # what the interpreter would run, logging.shutdown included
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(OSError, ValueError):
            stream.flush()
    os._exit(code)


def _main(argv: Sequence[str] | None) -> int:
    # the library reports through logging (warnings and above by default)
    logging.basicConfig(level=logging.WARNING, format="%(name)s: %(message)s")
    parser = build_parser()
    raw = list(sys.argv[1:] if argv is None else argv)
    # ROS arguments (from:=to, __ns:=/ns, --ros-args -r ... --) are for the transports
    from sloshlab.execution import names

    try:
        ros_args, raw = names.split_ros_args(raw)
    except SloshlabError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    names.configure(ros_args)
    args = parser.parse_args(join_negative_values(parser, raw))
    if getattr(args, "func", None) is None:
        parser.print_help()
        return 2
    from sloshlab._signals import StopRequest, exit_status, stop_signals

    # SIGINT/SIGTERM/SIGHUP stop every command, even when inherited as ignored (a
    # background job of a script, nohup, CI); long-running commands install their own
    # handlers inside this block to bring the arm to rest first.
    stop = StopRequest()
    try:
        with stop_signals() as stop:
            code = int(args.func(args) or 0)
        sys.stdout.flush()
    except BrokenPipeError:
        return _silence_broken_pipe()
    except SloshlabError as err:
        if args.debug:
            traceback.print_exc()
        try:
            sys.stdout.flush()
        except BrokenPipeError:
            return _silence_broken_pipe()
        print(f"error: {err}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"interrupted ({stop.name or 'SIGINT'})", file=sys.stderr)
        return exit_status(stop)
    return code


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
