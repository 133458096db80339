#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""What reading reliad's stream costs in Python: a real reliad publishing at 90 Hz, read with
Reader.frames() for SECONDS; prints the reader's CPU time per second of stream (a share of one core)
and per frame. A bench, not a test: figures go to docs/measured.md, never into a threshold.

    RELIAD=build/daemon/reliad PYTHONPATH=build/python python3 tests/bench/python_reader_bench.py \\
        [SECONDS] [--without-numpy]
"""
import os
import shutil
import subprocess
import sys
import tempfile
import time

if "--without-numpy" in sys.argv:
    sys.argv.remove("--without-numpy")
    sys.modules["numpy"] = None
import relia  # noqa: E402

seconds = float(sys.argv[1]) if len(sys.argv) > 1 else 20.0
folder = tempfile.mkdtemp(prefix="relia-python-bench-")
os.chmod(folder, 0o700)
os.environ["XDG_RUNTIME_DIR"] = folder
name = "relia-python-bench-%d" % os.getpid()
config = os.path.join(folder, "reliad.toml")
with open(config, "w") as out:
    out.write('output_rate = 90\n[output]\nname = "%s"\n[realtime]\nenabled = false\n[sources.replay]\n'
              'driver = "replay"\n[roles.head]\nsource = "replay"\n[roles.left_hand]\nsource = "replay"\n'
              '[roles.right_hand]\nsource = "replay"\n' % name)
daemon = subprocess.Popen([os.environ["RELIAD"], "--config", config], stderr=subprocess.DEVNULL)
try:
    reader = relia.Reader(name)
    for _ in range(1000):  # up to 10 s for the first frame
        try:
            if reader.read() is not None:
                break
        except (relia.NotFound, relia.DaemonDead):
            pass
        time.sleep(0.01)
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
    daemon.kill()
    daemon.wait()
    shutil.rmtree(folder, ignore_errors=True)
    try:
        os.unlink(os.path.join(relia.SYSTEM_DIR, name))
    except OSError:
        pass
