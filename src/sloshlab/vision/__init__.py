"""Vision: measure the sloshing height from two camera videos.

Modules (OpenCV, PyAV and PyYAML are imported only when a function needs them):

* :mod:`~sloshlab.vision.cameras` -- intrinsics (pinhole/fisheye), OpenCV YAML files,
  ChArUco/chessboard calibration, ArUco marker poses (re-exports
  :mod:`~sloshlab.vision.intrinsics`, :mod:`~sloshlab.vision.marker`,
  :mod:`~sloshlab.vision.calibration`).
* :mod:`~sloshlab.vision.video` -- streaming frame and audio access (PyAV).
* :mod:`~sloshlab.vision.sync` -- audio cross-correlation synchronisation.
* :mod:`~sloshlab.vision.segment` -- lighting-normalised HSV segmentation.
* :mod:`~sloshlab.vision.surface` -- wall back-projection + plane fit, thesis triangulation.
* :mod:`~sloshlab.vision.measure` -- the experiment-folder pipeline behind
  ``sloshlab measure`` (with :mod:`~sloshlab.vision.experiment`, the ``setup.yaml``
  reader, and :mod:`~sloshlab.vision.measurement`, the result and its CSV).
* :mod:`~sloshlab.vision.quality` -- per-sample uncertainty and outlier tests (first-mode
  bound between frames).
* :mod:`~sloshlab.vision.stereo` -- DLT triangulation as the lab's MATLAB does it, the
  lab's pixel tracks and calibration, pose recovery.
* :mod:`~sloshlab.vision.debug` -- per-frame overlays and a contact sheet
  (``sloshlab measure --debug``).
* :mod:`~sloshlab.vision.synthetic` -- the synthetic two-camera renderer used by the tests.
* :mod:`~sloshlab.vision.synthetic2` -- a second, independent generator (ray-cast Bessel
  free surface, Beer-Lambert dye, its own lighting and lens, motion blur, H.264 bitrate).
"""

from __future__ import annotations

import importlib
from typing import Any

__all__ = [
    "CameraIntrinsics",
    "Measurement",
    "measure_experiment",
    "read_intrinsics",
    "sync_videos",
    "write_intrinsics",
]

_LAZY = {
    "CameraIntrinsics": "sloshlab.vision.cameras",
    "read_intrinsics": "sloshlab.vision.cameras",
    "write_intrinsics": "sloshlab.vision.cameras",
    "Measurement": "sloshlab.vision.measure",
    "measure_experiment": "sloshlab.vision.measure",
    "sync_videos": "sloshlab.vision.sync",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    msg = f"module 'sloshlab.vision' has no attribute {name!r}"
    raise AttributeError(msg)
