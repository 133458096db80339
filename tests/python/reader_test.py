# SPDX-License-Identifier: Apache-2.0
"""The Python reader against a real reliad: frames intact and in order at 90 Hz, kill -9 seen within a
second, a restart followed, hostile segments refused, and the same frame read by Python and by C alike.

    RELIAD=build/daemon/reliad DUMP_FRAME=build/tests/dump_frame PYTHONPATH=build/python \\
        python3 tests/python/reader_test.py [--without-numpy]
"""
import ctypes
import math
import os
import shutil
import struct
import subprocess
import sys
import tempfile
import time
import unittest

if "--with-numpy" in sys.argv:  # numpy's arrays where numpy is installed
    sys.argv.remove("--with-numpy")
if "--without-numpy" in sys.argv:  # the tuple path, whatever is installed
    sys.argv.remove("--without-numpy")
    sys.modules["numpy"] = None
import relia  # noqa: E402
from reliad_process import Daemon  # noqa: E402

RELIAD = os.environ["RELIAD"]
DUMP_FRAME = os.environ["DUMP_FRAME"]


def as_lists(array):
    return [list(row) for row in array]


class ReaderAgainstReliad(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.name = "relia-python-test-%d" % os.getpid()
        cls.daemon = Daemon(RELIAD, cls.name)
        cls.reader = relia.Reader(cls.name)
        cls.daemon.start(cls.reader)

    @classmethod
    def tearDownClass(cls):
        cls.reader.close()
        cls.daemon.close()

    def test_1_frames_are_whole_and_in_order_at_90_hz(self):
        numbers = []
        started = time.monotonic()
        for frame in self.reader.frames(timeout=2):
            numbers.append(frame.frame_number)
            self.assertEqual(len(frame.positions), 22)
            self.assertEqual(len(frame.positions[0]), 3)
            self.assertEqual(len(frame.local_rotations[0]), 4)
            for row in list(frame.positions) + list(frame.global_rotations):
                self.assertTrue(all(math.isfinite(v) for v in row), frame.frame_number)
            for q in frame.global_rotations:
                self.assertAlmostEqual(sum(v * v for v in q), 1.0, places=3)
            self.assertEqual(frame.validity_mask & 0b111, 0b111)
            self.assertFalse(frame.predicted)
            self.assertEqual(frame.calibration.state, "none")
            if time.monotonic() - started > 1.5:
                break
        self.assertEqual(numbers, sorted(set(numbers)), "a frame came twice or out of order")
        missing = numbers[-1] - numbers[0] + 1 - len(numbers)
        self.assertLessEqual(missing, 2, "frames skipped by a reader that keeps up")
        self.assertGreater(len(numbers), 90, "not 90 Hz")  # 1.5 s at 90 Hz is 135

    def test_2_the_python_and_c_readers_agree_on_every_field(self):
        dumped = subprocess.run([DUMP_FRAME, self.name], check=True, capture_output=True, text=True).stdout
        fields = {}
        for line in dumped.splitlines():
            key, _, value = line.partition(" ")
            fields[key] = value
        frame = self.reader.read_number(int(fields["frame_number"]))
        self.assertIsNotNone(frame, "the C reader's frame left the ring before Python read it")

        def f32(value):  # C printed each float with the 9 digits that make it that float again
            return struct.unpack("f", struct.pack("f", float(value)))[0]

        def floats(key):
            return [f32(v) for v in fields[key].split()]

        def flat(array):
            return [f32(v) for row in array for v in row]

        self.assertEqual(frame.flags, int(fields["flags"]))
        flags = int(fields["flags"])
        self.assertEqual(frame.planted_feet, (bool(flags & 4), bool(flags & 8)))  # RELIA_FRAME_*_FOOT_PLANTED
        # The shipped model has the contact head (RELIA_FRAME_CONTACT_PROBABILITY, ABI 1.6).
        self.assertTrue(flags & 16)
        left, right = (int(v) for v in fields["contact_probability"].split())
        self.assertEqual(frame.contact_probability, (left / 65535, right / 65535))
        self.assertTrue(all(0.0 <= p <= 1.0 for p in frame.contact_probability))
        self.assertEqual(frame.sample_time_ns, int(fields["sample_time_ns"]))
        self.assertEqual(frame.tick_time_ns, int(fields["tick_time_ns"]))
        self.assertEqual(frame.publish_time_ns, int(fields["publish_time_ns"]))
        self.assertEqual(frame.validity_mask, int(fields["validity_mask"]))
        self.assertEqual(frame.epoch, int(fields["epoch"]))
        self.assertEqual([f32(frame.confidence)], floats("confidence"))
        self.assertEqual(flat(frame.trackers), floats("trackers"))
        self.assertEqual(flat(frame.local_rotations), floats("local_rotations"))
        self.assertEqual(flat(frame.positions), floats("positions"))
        self.assertEqual([f32(v) for v in frame.root_translation], floats("root_translation"))
        state, _, message = fields["calibration"].partition(" ")
        self.assertEqual(frame.calibration.state, relia.CALIBRATION_STATES[int(state)])
        self.assertEqual(frame.calibration.message, message)
        # The global rotations chain the local ones down the SMPL tree: the head's from the root's.
        self.assertEqual(as_lists(frame.global_rotations)[0], as_lists(frame.local_rotations)[0])

    def test_3_kill_nine_is_seen_within_a_second_and_a_restart_followed(self):
        first = self.reader.read()
        self.daemon.kill()
        killed = time.monotonic()
        with self.assertRaises(relia.DaemonDead):
            while time.monotonic() - killed < 1.0:
                self.reader.read()
                time.sleep(0.005)
        self.assertLess(time.monotonic() - killed, 1.0)
        # The frames() iterator says so too, rather than waiting for ever.
        with self.assertRaises((relia.DaemonDead, relia.NotFound)):
            next(self.reader.frames(timeout=5))
        self.daemon.start(self.reader)
        frame = self.reader.read()
        self.assertNotEqual(frame.epoch, first.epoch)
        self.assertGreaterEqual(self.reader.attaches, 2)


class HostileSegments(unittest.TestCase):
    """Segments no reliad wrote, placed where a reader looks, as the C client's tests make them."""

    def setUp(self):
        self.folder = tempfile.mkdtemp(prefix="relia-hostile-")
        os.environ["XDG_RUNTIME_DIR"] = self.folder
        os.mkdir(os.path.join(self.folder, relia.USER_SUBDIR), 0o700)
        self.name = "relia-hostile-%d" % os.getpid()
        self.path = os.path.join(self.folder, relia.USER_SUBDIR, self.name)

    def tearDown(self):
        shutil.rmtree(self.folder, ignore_errors=True)

    def segment(self, mode=0o600, spoil=None, size=None):
        header = relia._Header()
        header.magic, header.abi_major, header.abi_minor = relia.MAGIC, 1, 4
        header.header_size, header.frame_size = relia._HEADER_SIZE, relia._FRAME_SIZE
        header.slot_size, header.slot_count = relia._SLOT_SIZE, 4
        header.joint_count, header.tracker_count, header.frame_rate = 22, 4, 60.0
        if spoil:
            spoil(header)
        data = bytearray(relia._HEADER_SIZE + 4 * relia._SLOT_SIZE if size is None else size)
        raw = bytes(header)[:len(data)]
        data[:len(raw)] = raw
        with open(self.path, "wb") as out:
            out.write(data)
        os.chmod(self.path, mode)

    def refused(self, error):
        if relia.SYSTEM_DIR and os.path.exists(os.path.join(relia.SYSTEM_DIR, self.name)):
            self.skipTest("a segment of that name in the system folder")
        with self.assertRaises(error):
            relia.Reader(self.name).read()

    def test_a_segment_others_may_write_is_refused(self):
        self.segment(mode=0o622)
        self.refused(relia.Incompatible)

    def test_a_link_is_refused(self):
        self.segment()
        os.rename(self.path, self.path + ".real")
        os.symlink(self.path + ".real", self.path)
        self.refused(relia.Incompatible)

    def test_sizes_that_do_not_fit_are_refused(self):
        self.segment(spoil=lambda h: setattr(h, "slot_count", 1 << 30))
        self.refused(relia.Incompatible)
        self.segment(spoil=lambda h: setattr(h, "abi_major", 2))
        self.refused(relia.Incompatible)
        self.segment(spoil=lambda h: setattr(h, "frame_rate", float("nan")))
        self.refused(relia.Incompatible)

    def test_a_segment_no_live_daemon_holds_is_dead(self):
        self.segment()  # a good layout, but no lock: left by a daemon that died
        self.refused(relia.DaemonDead)

    def test_a_short_file_or_a_fifo_does_not_hang_or_crash(self):
        self.segment(size=100)
        self.refused(relia.NotFound)
        os.unlink(self.path)
        os.mkfifo(self.path, 0o600)
        started = time.monotonic()
        self.refused(relia.Incompatible)
        self.assertLess(time.monotonic() - started, 1.0)

    def test_another_users_segment_is_not_believed(self):
        if os.geteuid() != 0:
            self.skipTest("needs root to give a segment to another user")
        self.segment()
        os.chown(self.path, 12345, 12345)
        self.refused(relia.Untrusted)


class Layout(unittest.TestCase):
    def test_the_frame_slot_and_header_are_the_c_headers(self):
        dumped = subprocess.run([DUMP_FRAME, "--layout"], check=True, capture_output=True, text=True).stdout
        sizes = {key: int(value) for key, value in (line.split() for line in dumped.splitlines())}
        self.assertEqual(ctypes.sizeof(relia._Frame), sizes["frame"])
        self.assertEqual(relia._SLOT_SIZE, sizes["slot"])
        self.assertEqual(relia._HEADER_SIZE, sizes["header"])
        self.assertEqual(relia._CALIBRATION_AT, sizes["calibration"])


if __name__ == "__main__":
    unittest.main(verbosity=2)
