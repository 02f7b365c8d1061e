"""A dry run of a joint trajectory on the simulated robot, before the real one.

:func:`dry_run` is the library side of ``sloshlab simulate-robot``: it runs the
trajectory (:func:`~sloshlab.simulation.simulate_joint_trajectory`), checks it against
the robot's limits as a test motion (:func:`~sloshlab.robots.check_joint_trajectory`),
writes the optional outputs (MCAP log, preview video, HTML viewer) and judges the run:
it fails on a collision or when the largest joint tracking error exceeds ``max_error``.
The CLI only parses the flags, converts degrees to radians and prints the report.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt
from numpy.typing import NDArray

from sloshlab.errors import ConfigError

if TYPE_CHECKING:
    from sloshlab.robots import JointCheckReport, RobotModel, Tool
    from sloshlab.simulation.simulate import Mode, SimulationRun

__all__ = ["DryRun", "dry_run"]


@dataclass(frozen=True)
class DryRun:
    """Result of :func:`dry_run`.

    Attributes
    ----------
    run : SimulationRun
        The simulated execution (commanded and achieved joints, container pose,
        tracking error, contacts).
    check : JointCheckReport
        The limit check of the commanded trajectory as a test motion (thesis §3.2.2).
    max_error : float or None
        The tracking-error bound [rad] the run was judged against (None: not judged).
    written : dict of str to Path
        The outputs written, by kind (``"mcap"``, ``"video"``, ``"html"``).
    video_frames : int
        Frames written to the preview video (0 without one).
    """

    run: SimulationRun
    check: JointCheckReport
    max_error: float | None = None
    written: dict[str, Path] = field(default_factory=dict)
    video_frames: int = 0

    @property
    def error_exceeded(self) -> bool:
        """Whether the largest joint tracking error exceeds :attr:`max_error`."""
        return (
            self.max_error is not None
            and self.run.tracking.max_joint_error > self.max_error
        )

    @property
    def failed(self) -> bool:
        """A collision, or a tracking error above :attr:`max_error`."""
        return self.run.collided or self.error_exceeded


def dry_run(
    robot: RobotModel | str,
    t: npt.ArrayLike,
    q: npt.ArrayLike,
    *,
    mode: Mode = "actuated",
    tool: Tool | npt.ArrayLike | None = None,
    max_error: float | None = None,
    mcap: str | Path | None = None,
    video: str | Path | None = None,
    overview: bool = False,
    fps: float = 15.0,
    width: int = 640,
    height: int = 360,
    html: str | Path | None = None,
    title: str | None = None,
) -> DryRun:
    """Run a joint trajectory on the simulated arm, check it and write its outputs.

    Parameters
    ----------
    robot : RobotModel or str
        The arm or its name (``"smartsix"``, ``"racer5"``).
    t : array-like, shape (n,)
        Strictly increasing sample times [s].
    q : array-like, shape (n, 6)
        Commanded joints [rad], controller convention.
    mode : {"actuated", "kinematic"}, optional
        See :func:`~sloshlab.simulation.simulate_joint_trajectory`.
    tool : Tool or array-like, shape (4, 4), optional
        ``flange2tcp``; default the robot's container TCP.
    max_error : float, optional
        Fail when the largest joint tracking error exceeds this [rad] (>= 0).
    mcap : str or Path, optional
        MCAP log to write (commanded, measured joints, container pose).
    video : str or Path, optional
        Preview MP4 of the two support cameras side by side (H.264, ``fps``).
    overview : bool, optional
        Add the overview camera (the whole arm) to the video.
    fps : float, optional
        Video frame rate [1/s].
    width, height : int, optional
        Size of each camera view in the video [px].
    html : str or Path, optional
        Self-contained HTML viewer to write.
    title : str, optional
        Title of the HTML viewer.

    Returns
    -------
    DryRun

    Raises
    ------
    ConfigError
        ``max_error`` negative or not finite; see also
        :func:`~sloshlab.simulation.simulate_joint_trajectory` (shape, limit, frame
        size errors).
    """
    from sloshlab.robots import check_joint_trajectory
    from sloshlab.simulation.simulate import simulate_joint_trajectory

    if max_error is not None and not (math.isfinite(max_error) and max_error >= 0):
        msg = f"max_error must be a finite angle >= 0 [rad], got {max_error!r}"
        raise ConfigError(msg)
    on_frame = None
    preview = None
    cameras: tuple[str, ...] | None = None
    if video is not None:
        from sloshlab.simulation.video import PreviewVideo

        preview = PreviewVideo(video, fps=fps)
        cameras = ("camera_left", "camera_right") + (("overview",) if overview else ())

        def on_frame(_t: float, views: dict[str, NDArray[np.uint8]]) -> None:
            preview.add(views)

    try:
        run = simulate_joint_trajectory(
            robot,
            t,
            q,
            mode=mode,
            tool=tool,
            on_frame=on_frame,
            fps=fps,
            width=width,
            height=height,
            cameras=cameras,
        )
    finally:
        if preview is not None:
            preview.close()
    check = check_joint_trajectory(run.robot, t, q, role="test")
    written: dict[str, Path] = {}
    if mcap is not None:
        from sloshlab.simulation.record import write_run_mcap

        written["mcap"] = Path(write_run_mcap(run, mcap))
    if video is not None:
        written["video"] = Path(video)
    if html is not None:
        from sloshlab.simulation.description import build_description
        from sloshlab.simulation.viewer import write_html_viewer

        info = (
            f"max joint error {math.degrees(run.tracking.max_joint_error):.4f} deg"
            if mode == "actuated"
            else "kinematic playback"
        )
        written["html"] = Path(
            write_html_viewer(
                build_description(robot, tool=tool),
                run.t,
                run.q,
                html,
                title=title,
                info=info,
            )
        )
    n_frames = preview.n_frames if preview is not None else 0
    return DryRun(run, check, max_error, written, n_frames)
