#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0 OR MIT
"""Prints where reliad puts the head and feet, ten times a second, until Ctrl-C.

    python3 print_head_and_feet.py [NAME]        (PYTHONPATH=build/python from a build tree)
"""
import sys
import time

import relia

reader = relia.Reader(sys.argv[1] if len(sys.argv) > 1 else "relia")
while True:
    try:
        frame = reader.read()
    except (relia.NotFound, relia.DaemonDead) as why:
        print("waiting:", why)
        time.sleep(1)
        continue
    if frame is not None:
        head, left, right = (frame.positions[j] for j in (relia.HEAD, relia.LEFT_FOOT, relia.RIGHT_FOOT))
        print("head %5.2f %5.2f %5.2f  feet %5.2f %5.2f / %5.2f %5.2f  (m, y up)%s" % (
            *head, left[0], left[2], right[0], right[2], "  predicted" if frame.predicted else ""))
    time.sleep(0.1)
