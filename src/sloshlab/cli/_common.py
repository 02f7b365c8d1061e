"""Parsing helpers shared by the CLI commands (units are converted here, at the edge)."""

from __future__ import annotations

import argparse
import math

from sloshlab.errors import ConfigError

__all__ = ["add_robot_argument", "parse_vector"]


def parse_vector(text: str, n: int, *, name: str, scale: float = 1.0) -> list[float]:
    """Parse ``"a,b,c"`` (commas or spaces) into ``n`` finite floats times ``scale``."""
    parts = [p for p in text.replace(",", " ").split() if p]
    if len(parts) != n:
        msg = f"{name} needs {n} comma-separated numbers, got {len(parts)}: {text!r}"
        raise ConfigError(msg)
    try:
        values = [float(p) * scale for p in parts]
    except ValueError as err:
        msg = f"{name}: {text!r} is not a list of numbers"
        raise ConfigError(msg) from err
    if not all(math.isfinite(v) for v in values):
        msg = f"{name}: {text!r} contains a non-finite number"
        raise ConfigError(msg)
    return values


def add_robot_argument(parser: argparse.ArgumentParser) -> None:
    """Add ``--robot {smartsix,racer5}``."""
    parser.add_argument(
        "--robot",
        default="smartsix",
        choices=["smartsix", "racer5"],
        help="robot model (default: smartsix)",
    )
