#!/usr/bin/env bash
# ROS set-up after the Debian packages (called by scripts/setup.sh; safe to run again):
#  1. make Debian's ROS 1 Python modules (/usr/lib/python3/dist-packages) importable from the
#     virtual environment with a .pth file that appends that path *after* the venv's own
#     site-packages (sloshlab also falls back to it at run time);
#  2. generate the ROS 1 Python classes of the vendored control_msgs and sloshlab_msgs
#     definitions with genpy (into ~/.cache/sloshlab/ros1_msgs/<hash>; sloshlab would
#     otherwise do it at first use).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="${VENV:-$here/.venv}"
DEBIAN_PY=/usr/lib/python3/dist-packages
if [ ! -d "$DEBIAN_PY/rospy" ]; then
    echo "setup-ros: Debian's python3-rospy is not installed; skipping (ROS tests will fail)" >&2
    exit 0
fi
if [ ! -x "$VENV/bin/python" ]; then
    # scripts/setup.sh creates the venv after this script; it runs us again next time
    echo "setup-ros: no virtual environment at $VENV yet; sloshlab finds ROS 1 at run time"
    exit 0
fi
sp="$("$VENV/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')"
if [ ! -f "$sp/zz_debian_ros.pth" ]; then
    echo "$DEBIAN_PY" > "$sp/zz_debian_ros.pth"
    echo "setup-ros: added $DEBIAN_PY to $VENV (after its own packages)"
fi
if "$VENV/bin/python" -c 'import sloshlab' 2>/dev/null; then
    out="$("$VENV/bin/python" -m sloshlab.execution.ros1_msgs)"
    echo "setup-ros: ROS 1 messages ready in $out"
fi
