#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0 OR MIT
"""Records every frame reliad publishes for SECONDS into an .npz of arrays (needs numpy).

    python3 record_npz.py OUT.npz [SECONDS] [NAME]

The file holds positions (N x 22 x 3, metres), local_rotations and global_rotations (N x 22 x 4,
x y z w), trackers (N x 4 x 7: position, then orientation), validity_mask, flags, frame_number and
sample_time_ns (CLOCK_MONOTONIC) per frame, and joint_names and parents for the skeleton.
"""
import sys
import time

import numpy

import relia

out = sys.argv[1]
seconds = float(sys.argv[2]) if len(sys.argv) > 2 else 10.0
reader = relia.Reader(sys.argv[3] if len(sys.argv) > 3 else "relia")
frames = []
end = time.monotonic() + seconds
for frame in reader.frames(timeout=5):
    frames.append(frame)
    if time.monotonic() > end:
        break
fields = ("positions", "local_rotations", "global_rotations", "trackers")
scalars = ("validity_mask", "flags", "frame_number", "sample_time_ns")
numpy.savez(out, **{f: numpy.stack([getattr(x, f) for x in frames]) for f in fields},
            **{s: numpy.array([getattr(x, s) for x in frames]) for s in scalars},
            joint_names=numpy.array(relia.JOINT_NAMES), parents=numpy.array(relia.PARENTS))
print("%d frames (%.1f s) to %s" % (len(frames), seconds, out))
