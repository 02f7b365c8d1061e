"""Benchmark: end-to-end sloshing measurement of a 1080p60 pair vs pure decoding.

Generates a synthetic two-camera 1920x1080 pair at 60 fps with audio (H.264 + AAC,
written by PyAV) in a temporary folder, then, in this one process:

1. pure decoding of both files (PyAV, frame threads, every frame decoded, nothing else);
2. ``measure_experiment`` on the folder (audio sync, marker poses, segmentation of every
   frame of both videos, plane fit).

Wall time and process CPU time are both reported: on a shared machine the wall-time ratio
swings with the other load, the CPU-time ratio measures the work added to decoding. The
main thread's CPU time is reported too: FFmpeg decodes in its own frame threads, so the
main thread's time above pure decoding's is the measurement's own work, and it swings
far less with the machine's load than the decoder threads' time does.

Targets (issue 5): >= 100 frames/s end to end per stream, and end-to-end time
<= 1.25 x the pure-decode time. Run: ``python benchmarks/vision.py [--duration 8]``.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from fractions import Fraction
from pathlib import Path


def _decode_only(path: Path) -> int:
    import av

    from sloshlab.vision.video import DECODER_THREAD_TYPE

    n = 0
    with av.open(str(path)) as c:
        vs = c.streams.video[0]
        vs.thread_type = DECODER_THREAD_TYPE  # as the pipeline's iter_frames sets it
        for _ in c.decode(vs):
            n += 1
    return n


def _decoder_threads(path: Path) -> str:
    """The decoder's thread type and count (FFmpeg's choice) once decoding runs."""
    import av

    from sloshlab.vision.video import DECODER_THREAD_TYPE

    with av.open(str(path)) as c:
        vs = c.streams.video[0]
        vs.thread_type = DECODER_THREAD_TYPE
        for k, _ in enumerate(c.decode(vs)):
            if k == 2:
                break
        ctx = vs.codec_context
        return f"{ctx.thread_type.name} x {ctx.thread_count}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--duration", type=float, default=8.0, help="video length [s]")
    ap.add_argument(
        "--keep",
        type=Path,
        default=None,
        help="write the pair here instead (a folder that holds one from an earlier "
        "run with the same --duration is reused, not rendered again)",
    )
    ap.add_argument(
        "--repeat", type=int, default=2, help="repetitions (best is reported)"
    )
    ap.add_argument(
        "--method",
        action="append",
        choices=("plane", "model", "thesis"),
        default=None,
        help="measurement method(s) to time (repeatable; default plane and model)",
    )
    args = ap.parse_args()
    methods = args.method or ["plane", "model"]

    from sloshlab.vision.measure import measure_experiment
    from sloshlab.vision.synthetic import default_rig, write_synthetic_experiment

    with tempfile.TemporaryDirectory() as tmp:
        d = args.keep or Path(tmp)
        t0 = time.perf_counter()
        if not (args.keep and (d / "setup.yaml").is_file()):
            write_synthetic_experiment(
                d,
                rig=default_rig(1920, 1080),
                duration=args.duration,
                fps=Fraction(60),
                offset=0.3217,
                supersampling=1,
                crf=14,
            )
        t_gen = time.perf_counter() - t0
        size_mb = sum((d / f).stat().st_size for f in ("left.mp4", "right.mp4")) / 1e6
        mbps = size_mb * 8 / 2 / args.duration
        print(
            f"generated 2 x {args.duration:.0f} s 1920x1080@60 in {t_gen:.1f} s "
            f"({mbps:.0f} Mbit/s per stream)"
        )
        best_dec = cpu_dec = main_dec = float("inf")
        best_e2e = dict.fromkeys(methods, float("inf"))
        cpu_e2e = dict.fromkeys(methods, float("inf"))
        main_e2e = dict.fromkeys(methods, float("inf"))
        n = 0
        last = {}
        above: dict[str, list[float]] = {m: [] for m in methods}
        load0 = os.getloadavg()[0]
        for _ in range(args.repeat):
            t0, c0, m0 = time.perf_counter(), time.process_time(), time.thread_time()
            n = _decode_only(d / "left.mp4") + _decode_only(d / "right.mp4")
            best_dec = min(best_dec, time.perf_counter() - t0)
            cpu_dec = min(cpu_dec, time.process_time() - c0)
            main_once = time.thread_time() - m0
            main_dec = min(main_dec, main_once)
            for method in methods:
                t0, c0, m0 = (
                    time.perf_counter(),
                    time.process_time(),
                    time.thread_time(),
                )
                # the first renderer writes linear values and a plane surface
                last[method] = measure_experiment(
                    d, method=method, shape="plane", transfer="linear"
                )
                best_e2e[method] = min(best_e2e[method], time.perf_counter() - t0)
                cpu_e2e[method] = min(cpu_e2e[method], time.process_time() - c0)
                main_e2e[method] = min(main_e2e[method], time.thread_time() - m0)
                above[method].append(time.thread_time() - m0 - main_once)
        print(f"frames: {n} ({n // 2} per stream); best of {args.repeat} runs")
        print(
            "decoder threads (thread_type x thread_count, the same in pure decoding "
            f"and in the pipeline): {_decoder_threads(d / 'left.mp4')}; "
            f"load average {load0:.1f} at the start, {os.getloadavg()[0]:.1f} at the end"
        )
        print(
            f"pure decode : wall {best_dec:6.2f} s = {n / best_dec:6.1f} frames/s, "
            f"CPU {cpu_dec:6.2f} s (main thread {main_dec:5.2f} s)"
        )
        for method in methods:
            w, c, m = best_e2e[method], cpu_e2e[method], last[method]
            print(
                f"end to end ({method}): wall {w:6.2f} s = {n / w:6.1f} frames/s, "
                f"CPU {c:6.2f} s; ratio e2e/decode: wall {w / best_dec:.2f}, CPU "
                f"{c / cpu_dec:.2f} (target <= 1.25, >= 100 frames/s over both "
                "streams, processed one after the other)"
            )
            print(
                f"  main thread CPU {main_e2e[method]:5.2f} s: "
                f"{main_e2e[method] - main_dec:5.2f} s above pure decode's (each run: "
                f"{', '.join(f'{x:.2f}' for x in above[method])} s)"
            )
            print(
                f"  measured {m.t.size} samples, max eta {m.peak_eta() * 1e3:.2f} mm "
                f"(unflagged frames), outliers {m.outliers}"
            )


if __name__ == "__main__":
    main()
