#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""What reading reliad's stream costs in Python: a real reliad publishing at 90 Hz, read with
Reader.frames() for SECONDS; prints the reader's CPU time per second of stream (a share of one core)
and per frame. A bench, not a test: figures go to docs/measured.md, never into a threshold.

    RELIAD=build/daemon/reliad PYTHONPATH=build/python python3 tests/bench/python_reader_bench.py \\
        [SECONDS] [--without-numpy]
"""
import os
import sys
import time

if "--without-numpy" in sys.argv:
    sys.argv.remove("--without-numpy")
    sys.modules["numpy"] = None
import relia  # noqa: E402

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "python"))
from reliad_process import Daemon  # noqa: E402

seconds = float(sys.argv[1]) if len(sys.argv) > 1 else 20.0
name = "relia-python-bench-%d" % os.getpid()
daemon = Daemon(os.environ["RELIAD"], name)
try:
    reader = relia.Reader(name)
    daemon.start(reader)
    frames = 0
    cpu, wall = time.process_time(), time.monotonic()
    for frame in reader.frames(timeout=2):
        frames += 1
        if time.monotonic() - wall >= seconds:
            break
    cpu, wall = time.process_time() - cpu, time.monotonic() - wall
    print("python reader (%s): %d frames in %.1f s (%.1f Hz): %.1f ms CPU a second = %.2f %% of a core, "
          "%.0f us a frame" % ("numpy" if relia._numpy is not None else "tuples", frames, wall, frames / wall,
                               1e3 * cpu / wall, 100 * cpu / wall, 1e6 * cpu / max(frames, 1)))
finally:
    daemon.close()
