"""sloshlab: a framework for robotic liquid-handling (sloshing) experiments.

Plan a container motion, solve it on an industrial arm, predict the liquid's sloshing
with mechanical models, execute the motion on a robot or in simulation, measure the
liquid peak from two cameras and compare models with measurements.

``import sloshlab`` imports only numpy-level code; optional extras (OpenCV, MuJoCo,
ROS, matplotlib) are imported by the functions that need them.
"""

from sloshlab.errors import SloshlabError

__version__ = "0.1.0"

__all__ = ["SloshlabError", "__version__"]
