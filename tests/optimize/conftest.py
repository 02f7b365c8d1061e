"""Shared helpers of the ``tests/optimize`` tests."""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from sloshlab.cli.main import main

#: A Smart SiX configuration the small test paths start from [rad].
Q_START = np.array([1.9191434, -0.329823, -2.0862852, 0.0, -1.7564623, 1.8224493])


def run_optimize(args: Sequence[str], out: Path) -> tuple[int, dict[str, Any]]:
    """Run ``sloshlab optimize ARGS -o OUT``; return the exit status and the summary.

    The summary is ``{}`` when the run wrote none (an error exit).
    """
    code = main(["optimize", *args, "-o", str(out)])
    f = out / "summary.json"
    summary: dict[str, Any] = json.loads(f.read_text()) if f.is_file() else {}
    return code, summary
