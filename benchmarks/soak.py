"""Soak benchmark: 500 Hz streaming over ROS 1 and DDS for a long time, with injected faults.

Not part of the test suite. For each transport (half the time each) this process streams
back-and-forth cosine moves of the Smart SiX to ``sloshlab driver`` (a second process,
the simulated C4G driver) with :class:`~sloshlab.execution.streamer.Streamer`, one move
("episode") after another, each from the state the arm is in. Every few episodes a
fault is injected at a random moment of the move:

* ``stall``: the streaming loop itself stalls 20-45 ms (``--overrun warn``: it must go
  on without a jump; a stall beyond the driver's 50 ms deadline would rightly make the
  driver brake and latch an alarm);
* ``feedback``: the driver process is frozen (SIGSTOP) for 0.3 s, so its joint states
  stop: the watchdog must bring the commands to rest; then SIGCONT;
* ``master`` (ROS 1 only): the roscore is killed and restarted: the master monitor must
  bring the commands to rest.

Reported per transport: episodes, faults by kind, commands sent and received by a
second subscriber on the command topic, **messages lost outside the injected faults**,
whether **every episode ended at rest** (last command step below one cycle of the stop
deceleration), episodes whose arm did not end within 0.01 rad of the last command,
lateness p99/max, and the RSS of this process and of the driver at start
and end (memory must stay flat).

    .venv/bin/python benchmarks/soak.py               # 30 minutes (the issue's run)
    .venv/bin/python benchmarks/soak.py --minutes 2   # a short check
    .venv/bin/python benchmarks/soak.py --realtime 50 # stream loop and driver SCHED_RR

``--realtime PRIO`` runs this process (the stream loop and every thread it starts) and
each driver under SCHED_RR at priority PRIO (``os.sched_setscheduler``; the driver through
``chrt -r``), as a real controller runs its streaming loop; it needs root or
CAP_SYS_NICE. One line per episode (transport, fault, status, lateness p50/p99/max,
commands lost) goes to stderr, so the lateness of an unexpected fault can be read back.

ROS 1 uses a private roscore on a free loopback port; DDS a loopback-only domain.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np

REPO = Path(__file__).resolve().parents[1]
#: Every driver this soak started (each in its own session): killed on the way out,
#: whatever ended the soak, so no orphan keeps streaming at 500 Hz.
_DRIVERS: list[subprocess.Popen[str]] = []
#: SCHED_RR priority of the stream loop and the drivers (0: the default scheduler).
_RT_PRIO = 0
sys.path.insert(0, str(REPO / "src"))

DT = 0.002


def _rss_kib(pid: int | str = "self") -> int:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    return -1


def _type_counts() -> dict[str, int]:
    """Live objects tracked by the garbage collector, counted by type name."""
    import gc
    from collections import Counter

    return dict(Counter(type(o).__name__ for o in gc.get_objects()))


class MemoryProbe:
    """Python-heap figures per episode, to tell a leak of ours from allocator growth.

    Between episodes (in the settle pause, so the 500 Hz loop is not slowed) it records
    the RSS, the RSS after glibc's ``malloc_trim(0)`` (free heap pages returned),
    ``sys.getallocatedblocks()`` (live blocks of Python's allocator) and the number of
    gc-tracked objects. A leak of Python objects grows the last two with the RSS; a leak
    in a C library grows the trimmed RSS; growth that the trim takes back is free memory
    the allocator kept (fragmentation), not a leak. Counts by type are kept at episode ``first`` and at the last one,
    and the types that grew most are reported.
    """

    def __init__(self, first: int = 20) -> None:
        import ctypes
        import ctypes.util

        self.first = first
        # episode, RSS [kiB], RSS after malloc_trim [kiB], allocated blocks, gc objects
        self.rows: list[tuple[int, int, int, int, int]] = []
        self.types_first: dict[str, int] = {}
        self.types_last: dict[str, int] = {}
        self._trim = ctypes.CDLL(
            ctypes.util.find_library("c") or "libc.so.6"
        ).malloc_trim

    def sample(self, episode: int) -> None:
        import gc

        gc.collect()
        types = _type_counts()
        n = sum(types.values())
        rss = _rss_kib()
        self._trim(0)  # glibc gives free heap pages back: what is left is live memory
        self.rows.append((episode, rss, _rss_kib(), sys.getallocatedblocks(), n))
        if episode == self.first:
            self.types_first = types
        self.types_last = types

    def report(self) -> dict[str, object]:
        grown = {
            k: v - self.types_first.get(k, 0)
            for k, v in self.types_last.items()
            if v - self.types_first.get(k, 0) > 0
        }
        top = sorted(grown.items(), key=lambda kv: -kv[1])[:12]
        return {
            "rows_episode_rss_trimmed_kib_blocks_objects": self.rows[
                :: max(1, len(self.rows) // 12)
            ]
            + self.rows[-1:],
            "types_grown_since_episode": self.first,
            "types_grown": top,
        }


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class RosCore:
    """A private roscore that can be killed and restarted on the same port."""

    def __init__(self, home: Path) -> None:
        self.port = _free_port()
        self.uri = f"http://127.0.0.1:{self.port}"
        self.home = home
        self.proc: subprocess.Popen[bytes] | None = None

    def start(self) -> None:
        from sloshlab.execution import ros1

        env = dict(os.environ, ROS_MASTER_URI=self.uri, ROS_HOME=str(self.home))
        self.proc = subprocess.Popen(
            ["roscore", "-p", str(self.port)],
            env=env,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            start_new_session=True,
        )
        end = time.monotonic() + 30
        while True:
            try:
                ros1.check_master(0.5)
            except Exception:
                if time.monotonic() > end:
                    raise
                time.sleep(0.1)
            else:
                return

    def kill(self) -> None:
        if self.proc is not None:
            kids = subprocess.run(
                ["pgrep", "-P", str(self.proc.pid)], capture_output=True, text=True
            ).stdout.split()
            with contextlib.suppress(ProcessLookupError):
                os.killpg(self.proc.pid, signal.SIGKILL)
            for k in kids:
                with contextlib.suppress(ProcessLookupError):
                    os.kill(int(k), signal.SIGKILL)
            self.proc.wait(5)
            self.proc = None


class Tee:
    """Sink wrapper: records every command, optionally stalls the loop once."""

    def __init__(self, sink: Any) -> None:
        self.sink = sink
        self.q: list[np.ndarray] = []
        self.stall_at: int | None = None
        self.stall_s = 0.0

    def send(
        self, q: np.ndarray, stamp: float, velocity: np.ndarray | None = None
    ) -> None:
        self.sink.send(q, stamp)
        self.q.append(np.array(q))
        if self.stall_at is not None and len(self.q) == self.stall_at:
            time.sleep(self.stall_s)

    def close(self) -> None:
        pass


def _move(
    q0: np.ndarray, q1: np.ndarray, duration: float
) -> tuple[np.ndarray, np.ndarray]:
    t = np.arange(int(round(duration / DT)) + 1) * DT
    s = 0.5 * (1 - np.cos(np.pi * t / t[-1]))
    return t, q0[None, :] + s[:, None] * (q1 - q0)[None, :]


def soak(
    backend: str,
    seconds: float,
    rng: np.random.Generator,
    env: dict[str, str],
    core: RosCore | None,
    probe: MemoryProbe | None = None,
) -> dict[str, object]:
    from sloshlab.execution.core import validate_trajectory
    from sloshlab.execution.streamer import StreamConfig, Streamer
    from sloshlab.robots import get_robot

    robot = get_robot("smartsix")
    ns = f"/soak_{backend}"
    cmd_topic, st_topic = f"{ns}/joint_command", f"{ns}/joint_states"

    def start_driver(q0: np.ndarray | None = None) -> subprocess.Popen[str]:
        extra = [] if q0 is None else ["--q0", ",".join(f"{x:.12f}" for x in q0)]
        chrt = ["chrt", "-r", str(_RT_PRIO)] if _RT_PRIO > 0 else []
        proc = subprocess.Popen(
            [
                *chrt,
                sys.executable,
                "-m",
                "sloshlab",
                "driver",
                "--backend",
                backend,
                "--command-topic",
                cmd_topic,
                "--state-topic",
                st_topic,
                "--alarm-topic",
                f"{ns}/alarms",
                *extra,
            ],
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            start_new_session=True,
        )
        _DRIVERS.append(proc)
        return proc

    drv = start_driver()
    if backend == "ros1":
        from sloshlab.execution import ros1 as tr

        tr.init_node("sloshlab_soak")
    else:
        from sloshlab.execution import dds as tr  # type: ignore[no-redef]
    received = [0]

    def endpoints() -> tuple[Any, Any, Any]:
        # (re)registered with the current master (ROS 1 nodes do not re-register with a
        # restarted roscore by themselves)
        return (
            tr.JointStateSubscriber(st_topic),
            tr.JointStatePublisher(cmd_topic, robot.joint_names),
            tr.JointStateSubscriber(
                cmd_topic, callback=lambda _s: received.__setitem__(0, received[0] + 1)
            ),
        )

    source, sink, counter = endpoints()
    source.wait_for_state(60)
    sink.wait_for_subscribers(2 if backend == "ros1" else 1, 30)
    time.sleep(0.5)
    rss0, drss0 = _rss_kib(), _rss_kib(drv.pid)
    a = np.array(robot.start_configurations["matrix2024"], dtype=float)
    b = a + np.array([0.5, 0.2, -0.2, 0.4, 0.3, 0.6])
    faults = ["stall", "feedback"] + (["master"] if core is not None else [])
    stats: dict[str, Any] = {
        "episodes": 0,
        "faults": {f: 0 for f in faults},
        "sent": 0,
        "lost_outside_faults": 0,
        "lost_in_faults": 0,
        "all_at_rest": True,
        "not_at_rest": [],
        "not_followed": [],
        "driver_restarts": 0,
        "driver_alarms": [],
        "p50_ms": [],
        "p99_ms": [],
        "max_ms": 0.0,
        "statuses": {},
    }
    end = time.monotonic() + seconds
    k_ep = 0
    while time.monotonic() < end:
        k_ep += 1
        q_now = source.wait_for_state(10).ordered(robot.joint_names)
        target = b if np.abs(q_now - a).max() < np.abs(q_now - b).max() else a
        t, q = _move(q_now, target, 2.0)
        traj = validate_trajectory(
            robot, t, q, q_current=q_now, start_tolerance=np.radians(0.5)
        )
        fault = faults[(k_ep // 2) % len(faults)] if k_ep % 2 == 0 else None
        tee = Tee(sink)
        monitor = tr.MasterMonitor() if backend == "ros1" else None
        st = Streamer(
            traj,
            tee,
            robot,
            source=source,
            config=StreamConfig(overrun="warn", watchdog_timeout=0.1),
            health=monitor.problem if monitor is not None else None,
        )
        at = float(rng.uniform(0.3, 1.5))
        timer = None
        if fault == "stall":
            tee.stall_at, tee.stall_s = int(at / DT), float(rng.uniform(0.02, 0.045))
        elif fault == "feedback":

            def freeze(pid: int = drv.pid) -> None:
                os.kill(pid, signal.SIGSTOP)
                time.sleep(0.3)
                os.kill(pid, signal.SIGCONT)

            timer = threading.Timer(at, freeze)
        elif fault == "master":
            assert core is not None
            timer = threading.Timer(at, core.kill)
        n0 = received[0]
        if timer is not None:
            timer.start()
        res = st.run()
        if timer is not None:
            timer.join()
        if fault == "master":
            assert core is not None
            core.start()
        if monitor is not None:
            monitor.close()
        time.sleep(0.6)  # stragglers; the arm settles (goal time)
        fb = source.latest()
        err = (
            np.inf
            if fb is None
            else float(np.abs(fb.ordered(robot.joint_names) - res.final_q).max())
        )
        if err > 0.01:
            stats["not_followed"].append((k_ep, fault, res.status, err))
        if fb is not None and (err > 0.01 or fault == "feedback"):
            # the driver may have latched an alarm (a 0.3 s freeze is a missed deadline):
            # restart it where the arm is, as an operator resets the C4G
            os.killpg(drv.pid, signal.SIGTERM)
            out, _ = drv.communicate(timeout=20)
            _DRIVERS.remove(drv)  # ended: keep no Popen (and its pipes) per restart
            if "alarms" in out and " 0 alarms" not in out:
                stats["driver_alarms"].append(
                    (k_ep, fault, out.strip().splitlines()[-1])
                )
            for e in (counter, source, sink):
                e.close()
            drv = start_driver(fb.ordered(robot.joint_names))
            source, sink, counter = endpoints()
            stats["driver_restarts"] = int(stats["driver_restarts"]) + 1
            t_restart = time.monotonic()
            while True:  # a state from the new driver, not the old one's last
                st_new = source.latest()
                if st_new is not None and st_new.received > t_restart + 0.2:
                    break
                if time.monotonic() > t_restart + 60:
                    msg = "the restarted driver publishes no joint state"
                    raise RuntimeError(msg)
                time.sleep(0.05)
            sink.wait_for_subscribers(2 if backend == "ros1" else 1, 30)
            time.sleep(0.5)
        lost = len(tee.q) - (received[0] - n0)
        stats["sent"] = int(stats["sent"]) + len(tee.q)
        key = "lost_in_faults" if fault else "lost_outside_faults"
        stats[key] = int(stats[key]) + max(0, lost)
        c = np.array(tee.q)
        v_last = np.abs(np.diff(c[-2:], axis=0)).max() / DT if c.shape[0] > 1 else 0.0
        a_lim = robot.acceleration_limits
        assert a_lim is not None  # the Smart SiX has them
        if v_last > 0.5 * float(np.min(a_lim)) * DT + 1e-9:
            stats["all_at_rest"] = False
            stats["not_at_rest"].append((k_ep, fault, res.status, v_last))
        stats["episodes"] = k_ep
        if fault:
            stats["faults"][fault] += 1
        sts = stats["statuses"]
        sts[f"{fault or 'none'}:{res.status}"] = (
            sts.get(f"{fault or 'none'}:{res.status}", 0) + 1
        )
        stats["p50_ms"].append(res.stats["p50"] * 1e3)
        stats["p99_ms"].append(res.stats["p99"] * 1e3)
        print(
            f"{time.strftime('%H:%M:%S')} {backend} ep {k_ep} fault={fault} "
            f"status={res.status} sent={len(tee.q)} lost={lost} err={err:.4f} rad "
            f"late p50/p99/max={res.stats['p50'] * 1e3:.2f}/"
            f"{res.stats['p99'] * 1e3:.2f}/{res.stats['max'] * 1e3:.2f} ms "
            f"rss={_rss_kib()} kiB",
            file=sys.stderr,
            flush=True,
        )
        stats["max_ms"] = max(float(stats["max_ms"]), res.stats["max"] * 1e3)
        if fault == "feedback" or fault == "master":
            time.sleep(0.5)  # let the driver's queued states drain
        if probe is not None:
            probe.sample(k_ep)
    if probe is not None:
        stats["memory_probe"] = probe.report()
    stats["rss_kib"] = {"start": rss0, "end": _rss_kib()}
    stats["driver_rss_kib"] = {
        "start": drss0,
        "end": _rss_kib(drv.pid),
        "note": "restarted after each feedback fault"
        if stats["driver_restarts"]
        else "",
    }
    for key in ("p50_ms", "p99_ms"):
        vals = list(stats[key])
        stats[key] = float(np.median(vals)) if vals else 0.0
        stats[key.replace("_ms", "_worst_ms")] = float(max(vals)) if vals else 0.0
    for e in (counter, source, sink):
        e.close()
    os.killpg(drv.pid, signal.SIGTERM)
    out, _ = drv.communicate(timeout=20)
    stats["driver_exit"] = drv.returncode
    stats["driver_summary"] = out.strip().splitlines()[-1] if out.strip() else ""
    return stats


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument(
        "--minutes", type=float, default=30.0, help="total duration (default 30)"
    )
    ap.add_argument("--backend", choices=["ros1", "dds", "both"], default="both")
    ap.add_argument("--seed", type=int, default=14)
    ap.add_argument(
        "--realtime",
        type=int,
        default=0,
        metavar="PRIO",
        help="run the stream loop and the drivers under SCHED_RR at this priority "
        "(1-99; default 0: the normal scheduler)",
    )
    ap.add_argument(
        "--memory-probe",
        action="store_true",
        help="after each episode (in its settle pause) record RSS, Python's allocated "
        "blocks and gc object counts by type; report the types that grew",
    )
    args = ap.parse_args()
    global _RT_PRIO  # noqa: PLW0603 - read by start_driver
    if args.realtime > 0:
        # before any thread starts: rospy's and cyclonedds' threads inherit the policy
        os.sched_setscheduler(0, os.SCHED_RR, os.sched_param(args.realtime))
        _RT_PRIO = args.realtime
    rng = np.random.default_rng(args.seed)
    backends = ["ros1", "dds"] if args.backend == "both" else [args.backend]
    per = args.minutes * 60.0 / len(backends)
    report: dict[str, Any] = {"minutes": args.minutes, "realtime": args.realtime}
    with tempfile.TemporaryDirectory(prefix="sloshlab-soak-") as tmp:
        env = dict(
            os.environ,
            PYTHONPATH=str(REPO / "src"),
            ROS_IP="127.0.0.1",
            ROS_HOSTNAME="127.0.0.1",
            ROS_HOME=tmp,
            ROS_DOMAIN_ID=str(os.getpid() % 100 + 100),
        )
        os.environ.update(
            {k: env[k] for k in ("ROS_IP", "ROS_HOSTNAME", "ROS_HOME", "ROS_DOMAIN_ID")}
        )
        core = None
        if "ros1" in backends:
            core = RosCore(Path(tmp))
            os.environ["ROS_MASTER_URI"] = env["ROS_MASTER_URI"] = core.uri
            core.start()
        from sloshlab._signals import stop_signals

        try:
            # SIGTERM/SIGHUP/SIGINT (even inherited ignored) raise KeyboardInterrupt here,
            # so the finally below kills every driver and the roscore
            with stop_signals():
                for be in backends:
                    report[be] = soak(
                        be,
                        per,
                        rng,
                        env,
                        core if be == "ros1" else None,
                        MemoryProbe() if args.memory_probe else None,
                    )
        finally:
            for proc in _DRIVERS:
                if proc.poll() is None:
                    with contextlib.suppress(ProcessLookupError):
                        os.killpg(proc.pid, signal.SIGKILL)
            if core is not None:
                core.kill()
    print(json.dumps(report, indent=2, default=str))
    ok = all(
        isinstance(report[be], dict)
        and report[be]["lost_outside_faults"] == 0
        and report[be]["all_at_rest"]
        and not [x for x in report[be]["not_followed"] if x[1] is None]
        for be in backends
    )
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
