"""The tool (TCP) transform, kept separate from the arm (thesis §3.2.1, eq. 3.1)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from numpy.typing import NDArray

from sloshlab._validation import check_transforms
from sloshlab.errors import ConfigError
from sloshlab.frames import invert_transforms, rot_x, rot_y, rot_z, transform_from

__all__ = ["Tool", "tool_matrix"]


@dataclass(frozen=True, slots=True)
class Tool:
    """A rigid tool mounted on the flange.

    Attributes
    ----------
    flange2tcp : ndarray, shape (4, 4)
        Pose of the tool centre point (TCP) in the flange frame (DH frame 6) [m]; maps
        TCP coordinates to flange coordinates, so ``tcp2base = flange2base @ flange2tcp``.
    """

    flange2tcp: NDArray[np.float64]

    def __post_init__(self) -> None:
        T = check_transforms(self.flange2tcp, name="tool transform")
        if T.shape != (4, 4):
            msg = f"tool transform must have shape (4, 4), got {T.shape}"
            raise ConfigError(msg)
        T = T.copy()
        T.setflags(write=False)
        object.__setattr__(self, "flange2tcp", T)

    @classmethod
    def from_offset(
        cls, offset: npt.ArrayLike, rpy: npt.ArrayLike = (0.0, 0.0, 0.0)
    ) -> Tool:
        """Tool from a translation [m] and roll-pitch-yaw angles [rad] in the flange frame.

        The rotation is ``Rz(yaw) @ Ry(pitch) @ Rx(roll)``. The lab's container tool is
        ``Tool.from_offset((0, 0, 0.08))``: 80 mm along the flange z axis (the thesis'
        tool offset ``p_t`` of eq. 3.1).
        """
        p = np.asarray(offset, dtype=np.float64)
        ang = np.asarray(rpy, dtype=np.float64)
        if (
            p.shape != (3,)
            or ang.shape != (3,)
            or not (np.isfinite(p).all() and np.isfinite(ang).all())
        ):
            msg = f"tool offset and rpy must be 3 finite numbers each, got {offset!r} and {rpy!r}"
            raise ConfigError(msg)
        R = rot_z(ang[2]) @ rot_y(ang[1]) @ rot_x(ang[0])
        return cls(transform_from(R, p))

    @property
    def tcp2flange(self) -> NDArray[np.float64]:
        """Inverse of :attr:`flange2tcp`."""
        return invert_transforms(self.flange2tcp)


def tool_matrix(tool: Tool | npt.ArrayLike | None) -> NDArray[np.float64] | None:
    """Return the ``flange2tcp`` matrix of a :class:`Tool`, a (4, 4) array, or None."""
    if tool is None:
        return None
    if isinstance(tool, Tool):
        return tool.flange2tcp
    return Tool(np.asarray(tool, dtype=np.float64)).flange2tcp
