"""Helpers of the execution tests: a roscore on loopback and sloshlab subprocesses."""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]


def topic_args(ns: str, *, alarms: bool = False) -> list[str]:
    """Topic flags of ``driver`` / ``stream`` / the servers under the namespace ``ns``.

    ``--command-topic <ns>/joint_command --state-topic <ns>/joint_states``, and with
    ``alarms`` also ``--alarm-topic <ns>/alarms``.
    """
    args = [
        "--command-topic",
        f"{ns}/joint_command",
        "--state-topic",
        f"{ns}/joint_states",
    ]
    return args + ["--alarm-topic", f"{ns}/alarms"] if alarms else args


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _master_answers(uri: str, timeout: float = 0.5) -> bool:
    import xmlrpc.client

    old = socket.getdefaulttimeout()
    socket.setdefaulttimeout(timeout)
    try:
        xmlrpc.client.ServerProxy(uri).getPid("/probe")
    except OSError:
        return False
    else:
        return True
    finally:
        socket.setdefaulttimeout(old)


class RosCore:
    """A roscore process on 127.0.0.1 (started by a test; stopped at teardown)."""

    def __init__(self, port: int, home: Path) -> None:
        self.port = port
        self.uri = f"http://127.0.0.1:{port}"
        home.mkdir(parents=True, exist_ok=True)
        env = dict(
            os.environ,
            ROS_MASTER_URI=self.uri,
            ROS_IP="127.0.0.1",
            ROS_HOSTNAME="127.0.0.1",
            ROS_HOME=str(home),
            ROS_LOG_DIR=str(home / "log"),
        )
        self.proc = subprocess.Popen(
            ["roscore", "-p", str(port)],
            env=env,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            start_new_session=True,
        )
        end = time.monotonic() + 20
        while not _master_answers(self.uri):
            if time.monotonic() > end or self.proc.poll() is not None:
                self.stop()
                msg = f"roscore on port {port} did not start"
                raise RuntimeError(msg)
            time.sleep(0.1)
        # roslaunch puts rosmaster and rosout in process groups of their own: note them
        self.children = self._children()

    def _children(self) -> list[int]:
        out = subprocess.run(
            ["pgrep", "-P", str(self.proc.pid)], capture_output=True, text=True
        )
        return [int(x) for x in out.stdout.split()]

    def _kill_children(self) -> None:
        for pid in self.children:
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)
        end = time.monotonic() + 5
        for pid in self.children:
            while time.monotonic() < end:
                try:
                    os.kill(pid, 0)
                except ProcessLookupError:
                    break
                time.sleep(0.02)

    def kill(self) -> None:
        """Crash the master: SIGKILL to roscore, rosmaster and rosout."""
        self.children = sorted(set(self.children) | set(self._children()))
        self._kill_children()
        with contextlib.suppress(ProcessLookupError):
            os.killpg(self.proc.pid, signal.SIGKILL)
        self.proc.wait(5)

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.children = sorted(set(self.children) | set(self._children()))
            # roscore and its children (rosmaster, rosout) share a new session
            os.killpg(self.proc.pid, signal.SIGINT)
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait(5)
        self._kill_children()  # children that outlive roscore


def _ignore_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)


class Procs:
    """Start sloshlab subprocesses and make sure none is left behind."""

    def __init__(self, env: dict[str, str]) -> None:
        self.env = env
        self.procs: list[subprocess.Popen] = []

    def start(
        self, *args: str, env: dict[str, str] | None = None, ignore_sigint: bool = True
    ) -> subprocess.Popen:
        """Start ``python -m sloshlab ARGS`` in a session of its own.

        ``ignore_sigint`` (default) starts it with SIGINT ignored, as a background job of
        a non-interactive shell, nohup or a CI runner would: every command must still
        stop on SIGINT, SIGTERM and SIGHUP.
        """
        p = subprocess.Popen(
            [sys.executable, "-m", "sloshlab", *args],
            env=env or self.env,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            start_new_session=True,
            preexec_fn=_ignore_sigint if ignore_sigint else None,
        )
        self.procs.append(p)
        return p

    def run(self, *args: str, timeout: float = 60, env: dict[str, str] | None = None):
        p = self.start(*args, env=env)
        try:
            out, _ = p.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.stop(p)
            raise
        return p.returncode, out

    @staticmethod
    def stop(p: subprocess.Popen, sig: int = signal.SIGINT) -> str:
        if p.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(p.pid, sig)
            try:
                p.wait(10)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait(5)
        out = p.stdout.read() if p.stdout and not p.stdout.closed else ""
        return out or ""

    def close(self) -> None:
        for p in self.procs:
            self.stop(p)
            if p.stdout:
                p.stdout.close()


def assert_on_path(q_cmd, t, q):
    """Each command lies on the piecewise-linear path through ``q`` at a non-decreasing time."""
    # per command, the path time that best matches it, searched forward from the last one
    s_prev = 0
    for row in q_cmd:
        d = np.abs(q[s_prev : s_prev + 8] - row).max(axis=1)  # a sample (on time) ...
        j = int(np.argmin(d))
        if d[j] < 1e-12:
            s_prev += j
            continue
        # ... or between two consecutive samples (after a catch-up)
        ok = False
        for i in range(s_prev, min(s_prev + 8, q.shape[0] - 1)):
            seg = q[i + 1] - q[i]
            den = float(seg @ seg)
            f = float((row - q[i]) @ seg / den) if den > 0 else 0.0
            if -1e-9 <= f <= 1 + 1e-9 and np.abs(q[i] + f * seg - row).max() < 1e-9:
                s_prev, ok = i, True
                break
        assert ok, f"command {row} is not on the path near sample {s_prev}"
