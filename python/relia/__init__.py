# SPDX-License-Identifier: Apache-2.0 OR MIT
"""Read reliad's full-body stream from shared memory, in Python.

    import relia
    reader = relia.Reader()              # "relia": /run/relia/relia, else $XDG_RUNTIME_DIR/relia/relia
    frame = reader.read()                # the newest frame, or None before the first
    print(frame.positions[relia.HEAD])   # metres, right-handed, +y up, floor at y = 0
    for frame in reader.frames():        # every new frame, waiting without spinning
        ...

The same reader as the C header daemon/include/relia/relia_client.h (ABI 1.x,
docs/daemon.md, "The shared-memory output"), in pure Python over mmap: it
finds the segment where reliad publishes it, trusts nothing in it (only a
regular file of root, this user or the relia service user that no group or
other may write, whose layout fits its size), never returns a torn frame
(each slot's sequence lock, and the frame's own FNV-1a checksum, which also
holds on CPUs that reorder loads), and notices a dead daemon (its lock gone)
or a hung one (its heartbeat stale) and then follows a restarted one.
Arrays are numpy float32 arrays when numpy is installed, tuples otherwise.
"""

import ctypes
import errno
import fcntl
import mmap
import os
import pwd
import stat
import struct
import time

__all__ = [
    "Reader", "Frame", "Calibration", "ReliaError", "NotFound", "DaemonDead", "PermissionDenied",
    "Incompatible", "Untrusted", "JOINT_NAMES", "PARENTS", "TRACKER_NAMES", "HEAD", "LEFT_FOOT",
    "RIGHT_FOOT", "LEFT_WRIST", "RIGHT_WRIST", "PELVIS",
]

try:  # optional: arrays instead of tuples
    import numpy as _numpy
except ImportError:  # pragma: no cover - depends on the machine
    _numpy = None

MAGIC = 0x314D5341494C4552  # "RELIASM1" as little-endian bytes
ABI_MAJOR = 1
JOINT_COUNT = 22
TRACKER_COUNT = 4
DEFAULT_NAME = "relia"
SYSTEM_DIR = "/run/relia"
USER_SUBDIR = "relia"
SERVICE_USER = "relia"
READ_RETRIES = 16
FRAME_PREDICTED = 1
FRAME_HELD = 2
FRAME_LEFT_FOOT_PLANTED = 4  # ABI 1.5
FRAME_RIGHT_FOOT_PLANTED = 8
FRAME_CONTACT_PROBABILITY = 16  # ABI 1.6
CONTACT_PROBABILITY_ONE = 65535

JOINT_NAMES = (
    "pelvis", "left_hip", "right_hip", "spine1", "left_knee", "right_knee", "spine2", "left_ankle",
    "right_ankle", "spine3", "left_foot", "right_foot", "neck", "left_collar", "right_collar", "head",
    "left_shoulder", "right_shoulder", "left_elbow", "right_elbow", "left_wrist", "right_wrist")
PARENTS = (-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19)
PELVIS, LEFT_FOOT, RIGHT_FOOT, HEAD, LEFT_WRIST, RIGHT_WRIST = 0, 10, 11, 15, 20, 21
TRACKER_NAMES = ("head", "left_hand", "right_hand", "pelvis")
CALIBRATION_STATES = ("none", "capturing", "applied", "refused")


class ReliaError(Exception):
    """Base of the reader's errors; the message says what to do."""


class NotFound(ReliaError):
    """No reliad publishes under this name (yet): start it, or retry later."""


class DaemonDead(ReliaError):
    """The publisher died or hung; the next read looks for a new one."""


class PermissionDenied(ReliaError):
    """The segment exists but this user may not read it: join the relia group."""


class Incompatible(ReliaError):
    """Another ABI major, a layout that does not fit, or not a plain segment others cannot write."""


class Untrusted(ReliaError):
    """The segment belongs to a user other than root, this one or relia: someone may be forging it."""


# The C layout (ctypes lays structures out as the C compiler does).
class _Pose(ctypes.Structure):
    _fields_ = [("position", ctypes.c_float * 3), ("orientation", ctypes.c_float * 4)]


class _Frame(ctypes.Structure):
    _fields_ = [
        ("checksum", ctypes.c_uint32), ("flags", ctypes.c_uint32), ("frame_number", ctypes.c_uint64),
        ("sample_time_ns", ctypes.c_int64), ("tick_time_ns", ctypes.c_int64), ("publish_time_ns", ctypes.c_int64),
        ("validity_mask", ctypes.c_uint32), ("confidence", ctypes.c_float), ("trackers", _Pose * TRACKER_COUNT),
        ("local_rotations", (ctypes.c_float * 4) * JOINT_COUNT), ("positions", (ctypes.c_float * 3) * JOINT_COUNT),
        ("root_translation", ctypes.c_float * 3), ("contact_probability_", ctypes.c_uint16 * 2),
    ]


class _Status(ctypes.Structure):
    _fields_ = [("sequence", ctypes.c_uint32), ("state", ctypes.c_uint32), ("name", ctypes.c_char * 32),
                ("message", ctypes.c_char * 248)]


class _Header(ctypes.Structure):
    _fields_ = [
        ("magic", ctypes.c_uint64), ("abi_major", ctypes.c_uint16), ("abi_minor", ctypes.c_uint16),
        ("header_size", ctypes.c_uint32), ("frame_size", ctypes.c_uint32), ("slot_size", ctypes.c_uint32),
        ("slot_count", ctypes.c_uint32), ("joint_count", ctypes.c_uint32), ("tracker_count", ctypes.c_uint32),
        ("frame_rate", ctypes.c_float), ("coordinate_convention", ctypes.c_uint32), ("clock_id", ctypes.c_int32),
        ("publisher_pid", ctypes.c_int32), ("configured_mask", ctypes.c_uint32), ("epoch", ctypes.c_uint64),
        ("heartbeat_ns", ctypes.c_int64), ("latest_frame", ctypes.c_uint64), ("overruns", ctypes.c_uint64),
        ("source_count", ctypes.c_uint32), ("reserved_", ctypes.c_uint32), ("sources", _Status * 8),
        ("output_count", ctypes.c_uint32), ("reserved2_", ctypes.c_uint32), ("outputs", _Status * 8),
        ("refused", (ctypes.c_uint64 * 3) * TRACKER_COUNT), ("calibration", _Status),
    ]


_FRAME_SIZE = ctypes.sizeof(_Frame)
_SLOT_SIZE = 64 * ((8 + _FRAME_SIZE + 63) // 64)  # relia_slot: a sequence, the frame, 64-byte aligned
_HEADER_SIZE = 64 * ((ctypes.sizeof(_Header) + 63) // 64)
_CALIBRATION_AT = _Header.calibration.offset
_U64 = struct.Struct("<Q")
_I64 = struct.Struct("<q")
# struct flock on 64-bit Linux: l_type, l_whence (short), l_start, l_len (off_t), l_pid (pid_t).
_FLOCK = struct.Struct("hhxxxxqqi4x")


def _header_size_for(minor):
    """The header a publisher of ABI 1.minor writes at least (older ones are still read)."""
    if minor >= 4:
        return ctypes.sizeof(_Header)
    return {3: _CALIBRATION_AT, 2: _Header.refused.offset}.get(minor, _Header.output_count.offset)


def _checksum(frame_bytes):
    """FNV-1a over the frame after its checksum field, as relia_frame_checksum()."""
    value = 2166136261
    for byte in frame_bytes[4:]:
        value = ((value ^ byte) * 16777619) & 0xFFFFFFFF
    return value


def _multiply(a, b):
    """Quaternion product a * b, each (x, y, z, w)."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz)


def _array(rows):
    return _numpy.array(rows, dtype=_numpy.float32) if _numpy is not None else tuple(tuple(r) for r in rows)


class Calibration:
    """The calibration in use: state "none", "capturing", "applied" or "refused", and what it says."""

    __slots__ = ("state", "message")

    def __init__(self, state, message):
        self.state, self.message = state, message

    def __repr__(self):
        return "Calibration(%r, %r)" % (self.state, self.message)


class Frame:
    """One published body: SMPL-22 joints in the world frame of docs/conventions.md."""

    __slots__ = ("frame_number", "flags", "sample_time_ns", "tick_time_ns", "publish_time_ns", "validity_mask",
                 "confidence", "trackers", "positions", "root_translation", "local_rotations", "global_rotations",
                 "calibration", "epoch", "contact_probability")

    def __init__(self, raw, calibration, epoch):
        self.frame_number = raw.frame_number
        self.flags = raw.flags
        self.sample_time_ns = raw.sample_time_ns
        self.tick_time_ns = raw.tick_time_ns
        self.publish_time_ns = raw.publish_time_ns
        self.validity_mask = raw.validity_mask
        self.confidence = raw.confidence
        self.trackers = _array([tuple(t.position) + tuple(t.orientation) for t in raw.trackers])  # 4 x 7
        self.positions = _array([tuple(p) for p in raw.positions])  # 22 x 3
        self.root_translation = tuple(raw.root_translation)
        # (left, right): each foot's probability of standing, 0..1, from the model's contact head
        # (ABI 1.6); None from a model without one or an older reliad.
        self.contact_probability = (tuple(v / CONTACT_PROBABILITY_ONE for v in raw.contact_probability_)
                                    if raw.flags & FRAME_CONTACT_PROBABILITY else None)
        local = [tuple(q) for q in raw.local_rotations]
        world = [local[0]]  # joint 0's local rotation is global
        for joint in range(1, JOINT_COUNT):
            world.append(_multiply(world[PARENTS[joint]], local[joint]))
        self.local_rotations = _array(local)  # 22 x 4, (x, y, z, w), relative to the parent
        self.global_rotations = _array(world)  # 22 x 4, in the world
        self.calibration = calibration
        self.epoch = epoch

    @property
    def predicted(self):
        """No tracker was measured: the body is the model's prediction alone."""
        return bool(self.flags & FRAME_PREDICTED)

    @property
    def held(self):
        """The model's output was unusable; the previous body is repeated."""
        return bool(self.flags & FRAME_HELD)

    @property
    def planted_feet(self):
        """(left, right): whether each foot stands on the floor (ABI 1.5; False from an older reliad)."""
        return bool(self.flags & FRAME_LEFT_FOOT_PLANTED), bool(self.flags & FRAME_RIGHT_FOOT_PLANTED)

    def valid(self, tracker):
        """Whether tracker `tracker` (0 head, 1 left hand, 2 right hand, 3 pelvis) was measured."""
        return bool(self.validity_mask >> tracker & 1)


class _Segment:
    """One attached segment: its file, its mapping and its layout, read once and kept."""

    def __init__(self, fd, size, header):
        self.fd = fd
        self.size = size
        self.map = mmap.mmap(fd, size, mmap.MAP_SHARED, mmap.PROT_READ)
        self.header_size = header.header_size
        self.slot_size = header.slot_size
        self.slot_count = header.slot_count
        self.epoch = header.epoch
        self.abi_minor = header.abi_minor
        period_ns = int(1e9 / header.frame_rate)
        self.stale_after_ns = max(6 * period_ns, 50_000_000)  # hung: no tick for six periods, 50 ms at least
        self.period_s = period_ns / 1e9

    def close(self):
        self.map.close()
        os.close(self.fd)

    def u64(self, offset):
        return _U64.unpack_from(self.map, offset)[0]

    def alive(self):
        """The daemon holds a write lock while it lives; asked as a read lock, only that conflicts."""
        try:
            answer = fcntl.fcntl(self.fd, fcntl.F_GETLK, _FLOCK.pack(fcntl.F_RDLCK, os.SEEK_SET, 0, 0, 0))
        except OSError:
            return False
        return _FLOCK.unpack(answer)[0] != fcntl.F_UNLCK


class Reader:
    """Reads the segment reliad publishes as `name`; usable before reliad is up."""

    def __init__(self, name=DEFAULT_NAME):
        if not name or "/" in name or len(name) >= 64:
            raise ValueError("a segment name is 1-63 characters without '/' (got %r)" % (name,))
        self.name = name
        self.attaches = 0
        self._segment = None
        try:
            self._service_uid = pwd.getpwnam(SERVICE_USER).pw_uid
        except KeyError:
            self._service_uid = None

    def __enter__(self):
        return self

    def __exit__(self, *exception):
        self.close()

    def close(self):
        if self._segment:
            self._segment.close()
            self._segment = None

    def _paths(self):
        yield os.path.join(SYSTEM_DIR, self.name)
        runtime_dir = os.environ.get("XDG_RUNTIME_DIR", "")
        if runtime_dir.startswith("/"):
            yield os.path.join(runtime_dir, USER_SUBDIR, self.name)

    def _attach(self):
        fd = -1
        for path in self._paths():
            try:
                # O_NONBLOCK: a FIFO planted under the name must not hang the open.
                fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK | os.O_CLOEXEC)
                break
            except OSError as error:
                if error.errno == errno.EACCES:
                    raise PermissionDenied("%s: not allowed to read it: join the relia group "
                                           "(sudo adduser $USER relia), then log in again" % path) from None
                if error.errno == errno.ELOOP:
                    raise Incompatible("%s is a link, not reliad's segment" % path) from None
                if error.errno not in (errno.ENOENT, errno.ENOTDIR):
                    raise NotFound("%s: %s" % (path, error.strerror)) from None
        if fd < 0:
            raise NotFound("no reliad publishes '%s': start it (relia watch says why it is not there)" % self.name)
        try:
            self._segment = self._validated(fd, path)
        except BaseException:
            os.close(fd)
            raise
        self.attaches += 1

    def _validated(self, fd, path):
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode) or info.st_mode & (stat.S_IWGRP | stat.S_IWOTH):
            raise Incompatible("%s is not a segment only its owner may write" % path)
        if info.st_uid not in (0, os.geteuid(), self._service_uid):
            raise Untrusted("%s belongs to uid %d, not root, you or %s: another user may be forging it"
                            % (path, info.st_uid, SERVICE_USER))
        if info.st_size < ctypes.sizeof(_Header):
            raise NotFound("%s is being created" % path)
        with mmap.mmap(fd, ctypes.sizeof(_Header), mmap.MAP_SHARED, mmap.PROT_READ) as view:
            header = _Header.from_buffer_copy(view)
        if header.magic != MAGIC:
            raise NotFound("%s is not ready yet" % path)
        fits = (header.abi_major == ABI_MAJOR and header.frame_size >= _FRAME_SIZE and
                header.slot_size >= 8 + _FRAME_SIZE and header.slot_count > 0 and
                header.header_size >= _header_size_for(header.abi_minor) and
                header.joint_count == JOINT_COUNT and header.tracker_count == TRACKER_COUNT and
                1.0 <= header.frame_rate <= 1000.0 and
                header.header_size + header.slot_size * header.slot_count <= info.st_size)
        if not fits:
            raise Incompatible("%s: ABI %d.%d with a layout this reader does not know or that does not fit "
                               "its %d bytes" % (path, header.abi_major, header.abi_minor, info.st_size))
        segment = _Segment(fd, info.st_size, header)  # owns fd from here: the caller closes it on an error
        if not segment.alive():
            segment.map.close()
            raise DaemonDead("%s was left by a reliad that is not running" % path)
        return segment

    def _check(self):
        """The attached segment, its publisher alive and ticking; attaches (again) when needed."""
        if self._segment is None:
            self._attach()
        segment = self._segment
        heartbeat = _I64.unpack_from(segment.map, _Header.heartbeat_ns.offset)[0]
        started = segment.u64(_Header.latest_frame.offset) != 0
        try:
            shrunk = os.fstat(segment.fd).st_size < segment.size  # a shorter file would fault on the next copy
        except OSError:
            shrunk = True
        if shrunk or not segment.alive():
            self.close()
            raise DaemonDead("reliad stopped publishing '%s'; the next read looks for a new one" % self.name)
        # Hung but holding its lock: stay attached, it may resume, or die and release the lock.
        if started and time.clock_gettime_ns(time.CLOCK_MONOTONIC) - heartbeat > segment.stale_after_ns:
            raise DaemonDead("reliad publishing '%s' has not ticked for %.0f ms: it hangs"
                             % (self.name, (time.clock_gettime_ns(time.CLOCK_MONOTONIC) - heartbeat) / 1e6))
        return segment

    def _status(self, segment, offset):
        """A consistent copy of a status entry (its own sequence lock), or None while it stays mid-write."""
        for _ in range(READ_RETRIES):
            before = struct.unpack_from("<I", segment.map, offset)[0]
            if before & 1:
                continue
            status = _Status.from_buffer_copy(segment.map, offset)
            if struct.unpack_from("<I", segment.map, offset)[0] == before:
                return status
        return None

    def calibration(self):
        """The calibration's state and message (a reliad older than ABI 1.4: None)."""
        return self._calibration(self._check())

    def _calibration(self, segment):
        if segment.abi_minor < 4 or segment.header_size < ctypes.sizeof(_Header):
            return None
        status = self._status(segment, _CALIBRATION_AT)
        if status is None:
            return None
        state = CALIBRATION_STATES[status.state] if status.state < len(CALIBRATION_STATES) else "unknown"
        return Calibration(state, status.message.decode("utf-8", "replace"))

    def _copy(self, segment, number):
        """Frame `number` from its slot if the slot holds it, whole and unchanged while copied; else None."""
        offset = segment.header_size + (number % segment.slot_count) * segment.slot_size
        before = segment.u64(offset)
        if before & 1:
            return None
        data = segment.map[offset + 8:offset + 8 + _FRAME_SIZE]
        if segment.u64(offset) != before:
            return None
        raw = _Frame.from_buffer_copy(data)
        if raw.frame_number != number or raw.checksum != _checksum(data):
            return None
        return raw

    def read(self):
        """The newest complete frame; None before the first. Raises DaemonDead, NotFound, ..."""
        segment = self._check()
        for _ in range(READ_RETRIES):
            latest = segment.u64(_Header.latest_frame.offset)
            if latest == 0:
                return None
            raw = self._copy(segment, latest)
            if raw is not None:
                return Frame(raw, self._calibration(segment), segment.epoch)
            # The writer lapped the copy: take the newer frame.
        return None

    def read_number(self, number):
        """Frame `number` while it is still in the ring; None once overwritten (or not yet written)."""
        segment = self._check()
        raw = self._copy(segment, number)
        return Frame(raw, self._calibration(segment), segment.epoch) if raw is not None else None

    def frames(self, timeout=None):
        """Every new frame in order (those a slow consumer let the ring overwrite are skipped), waiting a
        third of a period between looks. Raises DaemonDead within a second of the daemon dying, or
        TimeoutError after `timeout` seconds without a frame."""
        newest = self.read()
        last = newest.frame_number if newest is not None else 0
        epoch = newest.epoch if newest is not None else None
        waited_since = time.monotonic()
        while True:
            segment = self._check()
            if segment.epoch != epoch:  # a restarted reliad: its numbers start again
                epoch, last = segment.epoch, max(segment.u64(_Header.latest_frame.offset), 1) - 1
            latest = segment.u64(_Header.latest_frame.offset)
            if latest > last:
                first = max(last + 1, latest - segment.slot_count + 2)  # the slot after the newest may be mid-write
                for number in range(first, latest + 1):
                    raw = self._copy(segment, number)
                    if raw is not None:
                        yield Frame(raw, self._calibration(segment), segment.epoch)
                last = latest
                waited_since = time.monotonic()
                continue
            if timeout is not None and time.monotonic() - waited_since > timeout:
                raise TimeoutError("no frame from '%s' for %.1f s" % (self.name, timeout))
            time.sleep(segment.period_s / 3)
