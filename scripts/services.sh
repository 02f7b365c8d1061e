# shellcheck shell=bash
# Services for the test suite, sourced by scripts/test.sh: a real ROS 1 master (roscore)
# on loopback. Defines start_services / stop_services. Loopback only: ROS_IP and
# ROS_HOSTNAME are 127.0.0.1 and rosmaster binds 127.0.0.1.
#
# SLOSHLAB_ROS_PORT picks the master port (default 11311; use another per parallel CI job).

_sloshlab_roscore_pid=""
_sloshlab_ros_home=""

start_services() {
    local port="${SLOSHLAB_ROS_PORT:-11311}"
    # Another master (another test run on this machine) already on that port would mix
    # its topics with ours: take a free loopback port instead.
    if [ -z "${SLOSHLAB_ROS_PORT:-}" ] && (exec 3<>"/dev/tcp/127.0.0.1/${port}") 2>/dev/null; then
        port="$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')"
        echo "services: port 11311 is in use; starting this run's roscore on ${port}"
    fi
    if ! command -v roscore >/dev/null 2>&1; then
        echo "services: roscore not found; install the ROS 1 packages in scripts/apt-packages.txt" >&2
        echo "services: (as root: scripts/setup.sh). ROS tests will fail." >&2
        return 0
    fi
    export ROS_MASTER_URI="http://127.0.0.1:${port}"
    export ROS_IP=127.0.0.1
    export ROS_HOSTNAME=127.0.0.1
    _sloshlab_ros_home="$(mktemp -d "${TMPDIR:-/tmp}/sloshlab-roshome.XXXXXX")"
    export ROS_HOME="$_sloshlab_ros_home"
    export ROS_LOG_DIR="$_sloshlab_ros_home/log"
    # Debian's ROS 1 lives in /usr; a Noetic install would bring /opt/ros/noetic/setup.bash.
    if [ -f /opt/ros/noetic/setup.bash ]; then
        # shellcheck source=/dev/null
        source /opt/ros/noetic/setup.bash
    fi
    # the catkin package of this repository (roslaunch finds sloshlab_ros through it)
    local here
    here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
    # (Debian keeps the ROS 1 packages in /usr/share, Noetic in /opt/ros/noetic/share)
    local share="${ROS_PACKAGE_PATH:-}"
    [ -z "$share" ] && [ -d /usr/share/roslaunch ] && share=/usr/share
    export ROS_PACKAGE_PATH="$here/ros${share:+:$share}"
    # Cyclone DDS: loopback only, unicast discovery
    export CYCLONEDDS_URI="file://$here/ros/config/cyclonedds-loopback.xml"
    roscore -p "$port" >"$_sloshlab_ros_home/roscore.log" 2>&1 &
    _sloshlab_roscore_pid=$!
    local i
    for i in $(seq 1 100); do   # at most 20 s
        if rostopic list >/dev/null 2>&1; then
            echo "services: roscore ready on $ROS_MASTER_URI (pid $_sloshlab_roscore_pid)"
            return 0
        fi
        if ! kill -0 "$_sloshlab_roscore_pid" 2>/dev/null; then
            echo "services: roscore exited; log:" >&2
            cat "$_sloshlab_ros_home/roscore.log" >&2
            _sloshlab_roscore_pid=""
            return 0
        fi
        sleep 0.2
    done
    echo "services: roscore did not answer within 20 s" >&2
}

stop_services() {
    if [ -n "$_sloshlab_roscore_pid" ]; then
        # roscore's children (rosmaster, rosout) by their parent id, to wait for them too
        local children pid i
        children="$(pgrep -P "$_sloshlab_roscore_pid" 2>/dev/null || true)"
        kill -INT "$_sloshlab_roscore_pid" 2>/dev/null || true
        for pid in "$_sloshlab_roscore_pid" $children; do
            for i in $(seq 1 50); do
                kill -0 "$pid" 2>/dev/null || break
                sleep 0.1
            done
            kill -KILL "$pid" 2>/dev/null || true
        done
        wait "$_sloshlab_roscore_pid" 2>/dev/null || true
        _sloshlab_roscore_pid=""
    fi
    if [ -n "$_sloshlab_ros_home" ]; then
        rm -rf "$_sloshlab_ros_home"
        _sloshlab_ros_home=""
    fi
}
