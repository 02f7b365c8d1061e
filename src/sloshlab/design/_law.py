"""What the laws without FIR stages share (the attributes the report reads)."""

from __future__ import annotations

__all__ = ["NoFilterLaw"]


class NoFilterLaw:
    """Mixin of the time laws that have no exponential filter and no FIR speed steps."""

    __slots__ = ()

    @property
    def filter_omega(self) -> None:
        """No exponential filter."""
        return None

    @property
    def filter_zeta(self) -> float:
        """No exponential filter."""
        return 0.0

    @property
    def steps(self) -> None:
        """No FIR speed steps."""
        return None
