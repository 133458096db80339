/* SPDX-License-Identifier: Apache-2.0 OR MIT */
/* Relia shared-memory output: the layout reliad publishes and a header-only
 * reader for consumers, usable from C (C99 and later) and C++ with GCC or
 * Clang. No library to link: `pkg-config --cflags relia-client`.
 *
 *   relia_client client;
 *   relia_open(&client, NULL);            // "relia": /run/relia/relia
 *   relia_frame frame;
 *   if (relia_read_latest(&client, &frame) == RELIA_OK) { ... }
 *   relia_close(&client);
 *
 * One writer (reliad), any number of read-only readers. The segment is a
 * header followed by a ring of frame slots, each guarded by its own sequence
 * lock: readers never block the writer and never return a torn frame. The
 * reader re-attaches by itself when the daemon restarts (the epoch changes)
 * and reports RELIA_DEAD within a tick of the daemon dying (it holds a lock
 * on the segment while it lives) or hanging (the heartbeat goes stale).
 *
 * Conventions: right-handed, +y up, metres, floor at y = 0; quaternions are
 * (x, y, z, w); times are CLOCK_MONOTONIC nanoseconds. */
#ifndef RELIA_CLIENT_H
#define RELIA_CLIENT_H

/* POSIX (open, mmap, clock_gettime, fcntl locks) in strict ISO C modes too;
 * include this header first, or define _POSIX_C_SOURCE yourself. */
#if !defined(_POSIX_C_SOURCE) && !defined(_GNU_SOURCE) && !defined(_DEFAULT_SOURCE)
#define _POSIX_C_SOURCE 200809L
#endif

#include <errno.h>
#include <fcntl.h>
#include <pwd.h>
#include <signal.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

/* The heartbeat, frame numbers and slot sequences are 64-bit values shared
 * between processes: only on 64-bit targets are their atomic loads lock-free
 * (a lock-based 64-bit atomic on a 32-bit target does not work across
 * processes), so a 32-bit build is refused rather than allowed to tear. */
#if defined(__SIZEOF_POINTER__) && __SIZEOF_POINTER__ < 8
#error "relia_client.h needs a 64-bit target: its 64-bit atomics are not cross-process safe on 32-bit ones"
#endif

#ifdef __cplusplus
extern "C" {
#endif

#define RELIA_MAGIC 0x314d5341494c4552ull /* "RELIASM1" as little-endian bytes */
#define RELIA_ABI_MAJOR 1                 /* bumped when an existing field changes */
/* RELIA_ABI_MINOR is bumped when fields are appended or meanings added (1.1: source status, 1.2: outputs,
 * 1.3: refusals, 1.4: calibration, 1.5: the planted feet in relia_frame.flags, 1.6: each foot's learned
 * contact probability in what was relia_frame.reserved). */
#define RELIA_ABI_MINOR 6
#define RELIA_JOINT_COUNT 22
#define RELIA_TRACKER_COUNT 4 /* head, left hand, right hand, pelvis */
#define RELIA_DEFAULT_NAME "relia"
/* Where segments live: folders in which only their owner can create files,
 * so that no other user can squat a segment's name. The system service (and
 * root) publish in RELIA_SYSTEM_DIR (the unit's RuntimeDirectory), a reliad
 * of a desktop user in $XDG_RUNTIME_DIR/RELIA_USER_SUBDIR; readers look in
 * that order, by name alone. */
#define RELIA_SYSTEM_DIR "/run/relia"
#define RELIA_USER_SUBDIR "relia"
#define RELIA_SEGMENT_FOLDERS 2
#define RELIA_COORDINATES_Y_UP_RIGHT_HANDED_METRES 1u

/* Why the input stage refused a tracker sample (relia_header.refused). */
#define RELIA_REFUSED_NOT_FINITE 0
#define RELIA_REFUSED_TOO_FAR 1 /* farther from its play space's centre than max_tracker_distance */
#define RELIA_REFUSED_NOT_A_ROTATION 2
#define RELIA_REFUSAL_CAUSES 3

#define RELIA_MAX_SOURCES 8
#define RELIA_MAX_OUTPUTS 8 /* VMC, VRChat, SolarXR... */

/* relia_source_status.state */
#define RELIA_SOURCE_CONNECTED 0u /* delivering samples */
#define RELIA_SOURCE_LOST 1u      /* not delivering now: unplugged, starting, out of range; see message */
#define RELIA_SOURCE_ERROR 2u     /* cannot deliver (e.g. no permission); message says what to do */
#define RELIA_SOURCE_FINISHED 3u  /* a recording reached its end */

/* relia_header.calibration.state (ABI 1.4): the stand-still calibration
 * (`relia calibrate`; docs/daemon.md, "Calibration"). */
#define RELIA_CALIBRATION_NONE 0u      /* none: the configuration's height and offsets */
#define RELIA_CALIBRATION_CAPTURING 1u /* standing still, then the second pose: the message says what to do */
#define RELIA_CALIBRATION_APPLIED 2u   /* in use; the message says what it measured, from which poses */
#define RELIA_CALIBRATION_REFUSED 3u   /* the last capture was refused (the message says why); the one before stays */
/* Starts a calibration: sigqueue() it to publisher_pid with sival_int the
 * user's height in millimetres (the floor is then measured), or 0 (the
 * height is measured over the configured floor). */
#define RELIA_CALIBRATE_SIGNAL SIGUSR1

/* relia_frame.flags */
#define RELIA_FRAME_PREDICTED 1u /* no tracker measured: the model's prediction alone */
#define RELIA_FRAME_HELD 2u      /* the model's output was unusable; the previous body is repeated */
/* ABI 1.5: the foot stands on the floor (the grounding's contact: low and slow, with hysteresis; see
 * docs/animator.md), so an app may place a footstep; never set by an older publisher. */
#define RELIA_FRAME_LEFT_FOOT_PLANTED 4u
#define RELIA_FRAME_RIGHT_FOOT_PLANTED 8u
/* ABI 1.6: relia_frame.contact_probability holds each foot's contact probability, from the model's
 * contact head (a model without one, or an older publisher, leaves the flag clear and the field 0). */
#define RELIA_FRAME_CONTACT_PROBABILITY 16u
/* relia_frame.contact_probability[foot] / RELIA_CONTACT_PROBABILITY_ONE is the probability, 0..1. */
#define RELIA_CONTACT_PROBABILITY_ONE 65535u
#define RELIA_LEFT_FOOT 0
#define RELIA_RIGHT_FOOT 1

/* Return values. */
#define RELIA_OK 0
#define RELIA_NO_FRAME 1   /* attached and alive, but no frame (yet, or none that old) */
#define RELIA_NOT_FOUND 2  /* no daemon is publishing under this name (yet); retry later */
#define RELIA_DEAD 3       /* the publisher died or hung; the next call looks for a new one */
#define RELIA_PERMISSION 4 /* the segment exists but this user may not read it (group relia) */
#define RELIA_INCOMPATIBLE \
    5 /* another ABI major version, sizes this header does not know or that do not
                              * fit the segment, not a shared-memory file, or one others may write */

#define RELIA_UNTRUSTED \
    6 /* the segment belongs to a user other than root, this one or RELIA_SERVICE_USER:
                              * another local user may be forging it */

/* The user the packaged service runs as (systemd/relia.sysusers). */
#define RELIA_SERVICE_USER "relia"

/* How often a read retries a slot the writer keeps lapping, or a source
 * status that stays mid-write, before it gives up with RELIA_NO_FRAME. */
#define RELIA_READ_RETRIES 16

typedef struct relia_pose {
    float position[3];    /* metres, world */
    float orientation[4]; /* unit quaternion x, y, z, w */
} relia_pose;

typedef struct relia_frame {
    uint32_t checksum;                           /* FNV-1a of the bytes after this field: relia_frame_checksum() */
    uint32_t flags;                              /* RELIA_FRAME_* */
    uint64_t frame_number;                       /* 1, 2, ... within an epoch; consecutive unless ticks overran */
    int64_t sample_time_ns;                      /* oldest valid tracker sample used; tick_time_ns when none */
    int64_t tick_time_ns;                        /* the tick's scheduled time (the loop's fixed-rate grid) */
    int64_t publish_time_ns;                     /* when the frame was written */
    uint32_t validity_mask;                      /* bit r: tracker of role r was valid (head, left, right, pelvis) */
    float confidence;                            /* valid trackers / configured trackers, 0..1 */
    relia_pose trackers[RELIA_TRACKER_COUNT];    /* what the model saw (offsets applied); zero when invalid */
    float local_rotations[RELIA_JOINT_COUNT][4]; /* SMPL-22, relative to the parent; joint 0 global */
    float positions[RELIA_JOINT_COUNT][3];       /* world joint positions */
    float root_translation[3];                   /* world position of the pelvis joint */
    uint16_t contact_probability[2];             /* ABI 1.6, with RELIA_FRAME_CONTACT_PROBABILITY: left, right */
} relia_frame;

typedef struct relia_slot {
    uint64_t sequence; /* odd while being written */
    relia_frame frame;
} __attribute__((aligned(64))) relia_slot;

typedef struct relia_source_status {
    uint32_t sequence; /* odd while being written: read with relia_read_source() */
    uint32_t state;    /* RELIA_SOURCE_* */
    char name[32];     /* the [sources.NAME] table, NUL-terminated */
    char message[248]; /* for people: what is going on and what to do, NUL-terminated */
} relia_source_status;

typedef struct relia_header {
    uint64_t magic; /* RELIA_MAGIC, stored last when the segment is ready */
    uint16_t abi_major, abi_minor;
    uint32_t header_size; /* offset of the first slot */
    uint32_t frame_size;  /* sizeof(relia_frame) of the publisher */
    uint32_t slot_size;
    uint32_t slot_count;
    uint32_t joint_count;
    uint32_t tracker_count;
    float frame_rate;               /* Hz */
    uint32_t coordinate_convention; /* RELIA_COORDINATES_* */
    int32_t clock_id;               /* CLOCK_MONOTONIC */
    int32_t publisher_pid;
    uint32_t configured_mask; /* trackers the configuration feeds */
    uint64_t epoch;           /* random, new on every daemon start */
    /* Updated every tick, atomically: */
    int64_t heartbeat_ns;  /* CLOCK_MONOTONIC of the last tick, even with every tracker lost */
    uint64_t latest_frame; /* frame_number of the newest complete frame; 0 before the first */
    uint64_t overruns;     /* ticks that missed their deadline by a period or more */
    /* ABI 1.1: the state of every tracker source, updated when it changes. */
    uint32_t source_count;
    uint32_t reserved_;
    relia_source_status sources[RELIA_MAX_SOURCES];
    /* ABI 1.2: the state of every output besides this segment (VMC, VRChat,
     * SolarXR), in the same form: state RELIA_SOURCE_CONNECTED while it has
     * somewhere to send, RELIA_SOURCE_LOST while it waits for a receiver;
     * the message says where it sends and how many frames went or were skipped. */
    uint32_t output_count;
    uint32_t reserved2_;
    relia_source_status outputs[RELIA_MAX_OUTPUTS];
    /* ABI 1.3: tracker samples the input stage refused since the daemon
     * started, per role and RELIA_REFUSED_* cause, counted atomically. */
    uint64_t refused[RELIA_TRACKER_COUNT][RELIA_REFUSAL_CAUSES];
    /* ABI 1.4: the calibration, name "calibration", state RELIA_CALIBRATION_*. */
    relia_source_status calibration;
} __attribute__((aligned(64))) relia_header;

typedef struct relia_client {
    char name[64];
    int fd; /* -1 while detached */
    const relia_header* header;
    size_t size;
    /* The ring's layout, validated against the segment's size once at attach
     * and kept: sizes are never re-read from shared memory. */
    uint32_t header_size, slot_size, slot_count;
    uid_t service_uid; /* RELIA_SERVICE_USER's, when has_service_uid */
    int has_service_uid;
    uint64_t epoch;         /* of the attached publisher */
    uint64_t attaches;      /* how many times it attached: > 1 after a daemon restart */
    int64_t stale_after_ns; /* heartbeat age that counts as hung */
} relia_client;

/* FNV-1a over the frame after its checksum field. */
static inline uint32_t relia_frame_checksum(const relia_frame* frame)
{
    const unsigned char* p = (const unsigned char*)frame + sizeof(frame->checksum);
    const unsigned char* end = (const unsigned char*)frame + sizeof(*frame);
    uint32_t hash = 2166136261u;
    for (; p != end; ++p) hash = (hash ^ *p) * 16777619u;
    return hash;
}

static inline int64_t relia_now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

static inline void relia_detach_(relia_client* c)
{
    if (c->header) munmap((void*)c->header, c->size);
    if (c->fd >= 0) close(c->fd);
    c->header = NULL;
    c->fd = -1;
    c->size = 0;
}

/* The daemon holds a write lock on the segment for as long as it runs. */
static inline int relia_publisher_alive_(int fd)
{
    struct flock lock;
    memset(&lock, 0, sizeof lock);
    /* Asked as a read lock, only a write lock conflicts: the daemon's, which
     * only a writer can hold, and never another reader's read lock. */
    lock.l_type = F_RDLCK;
    lock.l_whence = SEEK_SET;
    if (fcntl(fd, F_GETLK, &lock) != 0) return 0; /* sees the daemon's OFD lock too */
    return lock.l_type != F_UNLCK;
}

/* The header a publisher of ABI 1.`minor` writes at least: 1.1 and 1.2
 * publishers (without the outputs table, without the refusals) are still read. */
static inline size_t relia_header_size_(uint16_t minor)
{
    return minor >= 4   ? sizeof(relia_header)
           : minor == 3 ? offsetof(relia_header, calibration)
           : minor == 2 ? offsetof(relia_header, refused)
                        : offsetof(relia_header, output_count);
}

/* RELIA_OK when the header describes a ring that fits `size` bytes. */
static inline int relia_valid_layout_(const relia_header* h, size_t size)
{
    if (h->abi_major != RELIA_ABI_MAJOR || h->frame_size < sizeof(relia_frame) || h->slot_size < sizeof(relia_slot) ||
        h->slot_count == 0 || h->header_size < relia_header_size_(h->abi_minor) ||
        h->joint_count != RELIA_JOINT_COUNT || h->tracker_count != RELIA_TRACKER_COUNT ||
        !(h->frame_rate >= 1.0f && h->frame_rate <= 1000.0f) ||
        (uint64_t)h->header_size + (uint64_t)h->slot_size * h->slot_count > (uint64_t)size)
        return RELIA_INCOMPATIBLE;
    return RELIA_OK;
}

/* Whose segments a reader believes: root's, its own (a reliad started by
 * hand), and the service user's (looked up once, in relia_open). Such an
 * owner truncating the segment between a read's size check and its copy
 * makes the reader take SIGBUS: not caught here (a signal handler is the host
 * program's to choose), and no more than that owner could do by writing
 * poses into it (docs/daemon.md, "The shared-memory output"). */
static inline int relia_trusted_owner_(const relia_client* c, uid_t owner)
{
    return owner == 0 || owner == geteuid() || (c->has_service_uid && owner == c->service_uid);
}

/* The path of segment `name` in folder `folder` of the lookup order (0: the
 * system's, 1: this user's); 0 when that folder is unknown (no
 * XDG_RUNTIME_DIR) or the path does not fit in `size`. */
static inline int relia_segment_path(int folder, const char* name, char* out, size_t size)
{
    int n = -1;
    if (folder == 0) {
        n = snprintf(out, size, "%s/%s", RELIA_SYSTEM_DIR, name);
    } else if (folder == 1) {
        const char* runtime_dir = getenv("XDG_RUNTIME_DIR");
        if (runtime_dir && runtime_dir[0] == '/')
            n = snprintf(out, size, "%s/%s/%s", runtime_dir, RELIA_USER_SUBDIR, name);
    }
    return n > 0 && (size_t)n < size;
}

static inline int relia_attach_(relia_client* c)
{
    char path[4096];
    int fd = -1;
    for (int folder = 0; folder < RELIA_SEGMENT_FOLDERS && fd < 0; ++folder) {
        if (!relia_segment_path(folder, c->name, path, sizeof path)) continue;
        /* O_NONBLOCK: a FIFO planted under the name must not hang the open. */
        fd = open(path, O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC);
        if (fd < 0 && errno != ENOENT && errno != ENOTDIR)
            return errno == EACCES ? RELIA_PERMISSION : errno == ELOOP ? RELIA_INCOMPATIBLE : RELIA_NOT_FOUND;
    }
    if (fd < 0) return RELIA_NOT_FOUND;
    struct stat st;
    if (fstat(fd, &st) != 0 || !S_ISREG(st.st_mode) || (st.st_mode & (S_IWGRP | S_IWOTH))) {
        close(fd);
        return RELIA_INCOMPATIBLE; /* not a segment, or one others could forge */
    }
    if (!relia_trusted_owner_(c, st.st_uid)) {
        close(fd);
        return RELIA_UNTRUSTED;
    }
    if ((size_t)st.st_size < sizeof(relia_header)) {
        close(fd);
        return RELIA_NOT_FOUND; /* being created */
    }
    void* map = mmap(NULL, (size_t)st.st_size, PROT_READ, MAP_SHARED, fd, 0);
    if (map == MAP_FAILED) {
        close(fd);
        return RELIA_NOT_FOUND;
    }
    const relia_header* h = (const relia_header*)map;
    int result = RELIA_OK;
    if (__atomic_load_n(&h->magic, __ATOMIC_ACQUIRE) != RELIA_MAGIC) {
        result = RELIA_NOT_FOUND; /* not initialised yet */
    } else if (relia_valid_layout_(h, (size_t)st.st_size) != RELIA_OK) {
        result = RELIA_INCOMPATIBLE;
    } else if (!relia_publisher_alive_(fd)) {
        result = RELIA_DEAD; /* left behind by a crashed daemon */
    }
    if (result != RELIA_OK) {
        munmap(map, (size_t)st.st_size);
        close(fd);
        return result;
    }
    c->fd = fd;
    c->header = h;
    c->size = (size_t)st.st_size;
    c->header_size = h->header_size;
    c->slot_size = h->slot_size;
    c->slot_count = h->slot_count;
    c->epoch = h->epoch;
    c->attaches += 1;
    /* Hung: no tick for six periods, and never less than 50 ms. */
    int64_t period = (int64_t)(1e9 / h->frame_rate);
    c->stale_after_ns = 6 * period > 50000000 ? 6 * period : 50000000;
    return RELIA_OK;
}

/* Attached to a live, ticking publisher? Attaches (again) when needed; a
 * fresh attach passes the same heartbeat test as every read. */
static inline int relia_check(relia_client* c)
{
    if (!c->header) {
        int attached = relia_attach_(c);
        if (attached != RELIA_OK) return attached;
    }
    int64_t heartbeat = __atomic_load_n(&c->header->heartbeat_ns, __ATOMIC_ACQUIRE);
    /* Before its first frame a starting daemon is judged by its lock alone. */
    int started = __atomic_load_n(&c->header->latest_frame, __ATOMIC_ACQUIRE) != 0;
    struct stat st;
    /* A segment cut shorter than mapped would fault (SIGBUS) on the next copy. */
    int shrunk = fstat(c->fd, &st) != 0 || (size_t)st.st_size < c->size;
    if (shrunk || !relia_publisher_alive_(c->fd)) {
        relia_detach_(c); /* gone: the next call looks for a new one */
        return RELIA_DEAD;
    }
    /* Hung but holding its lock: stay attached, it may resume (SIGCONT), or
     * die and release the lock, and then the call above detaches. */
    if (started && relia_now_ns() - heartbeat > c->stale_after_ns) return RELIA_DEAD;
    return RELIA_OK;
}

/* `name` NULL means RELIA_DEFAULT_NAME. The client is usable whatever this
 * returns (the result of the first attach); release it with relia_close(). */
static inline int relia_open(relia_client* c, const char* name)
{
    memset(c, 0, sizeof *c);
    c->fd = -1;
    strncpy(c->name, name ? name : RELIA_DEFAULT_NAME, sizeof c->name - 1);
    struct passwd entry, *found = NULL;
    char buffer[1024];
    if (getpwnam_r(RELIA_SERVICE_USER, &entry, buffer, sizeof buffer, &found) == 0 && found) {
        c->service_uid = found->pw_uid;
        c->has_service_uid = 1;
    }
    return relia_attach_(c);
}

static inline void relia_close(relia_client* c) { relia_detach_(c); }

static inline const relia_slot* relia_slot_(const relia_client* c, uint64_t frame_number)
{
    const char* base = (const char*)c->header + c->header_size;
    return (const relia_slot*)(base + (frame_number % c->slot_count) * c->slot_size);
}

/* Copies the slot's frame if it holds `frame_number` and was not being
 * written meanwhile. 1 on success. */
static inline int relia_copy_slot_(const relia_slot* slot, uint64_t frame_number, relia_frame* out)
{
    uint64_t before = __atomic_load_n(&slot->sequence, __ATOMIC_ACQUIRE);
    if (before & 1u) return 0;
    memcpy(out, (const void*)&slot->frame, sizeof *out);
    __atomic_thread_fence(__ATOMIC_ACQUIRE);
    uint64_t after = __atomic_load_n(&slot->sequence, __ATOMIC_RELAXED);
    return before == after && out->frame_number == frame_number;
}

/* The newest complete frame. */
static inline int relia_read_latest(relia_client* c, relia_frame* out)
{
    int state = relia_check(c);
    if (state != RELIA_OK) return state;
    for (int attempt = 0; attempt < RELIA_READ_RETRIES; ++attempt) {
        uint64_t latest = __atomic_load_n(&c->header->latest_frame, __ATOMIC_ACQUIRE);
        if (latest == 0) return RELIA_NO_FRAME;
        if (relia_copy_slot_(relia_slot_(c, latest), latest, out)) return RELIA_OK;
        /* The writer lapped us while copying: take the newer frame. */
    }
    return RELIA_NO_FRAME; /* a writer that laps every read, or a `latest` no slot holds */
}

/* The newest frame whose sample_time_ns is at or before `sample_time_ns`,
 * among the frames still in the ring (slot_count of them). */
static inline int relia_read_at_or_before(relia_client* c, int64_t sample_time_ns, relia_frame* out)
{
    int state = relia_check(c);
    if (state != RELIA_OK) return state;
    for (int attempt = 0; attempt < RELIA_READ_RETRIES; ++attempt) {
        uint64_t latest = __atomic_load_n(&c->header->latest_frame, __ATOMIC_ACQUIRE);
        uint64_t span = c->slot_count - 1u; /* the slot after the newest may be mid-write */
        uint64_t oldest = latest > span ? latest - span + 1u : 1u;
        uint64_t n = latest;
        for (; n >= oldest && n > 0; --n) {
            if (!relia_copy_slot_(relia_slot_(c, n), n, out)) break; /* lapped: rescan from the new newest */
            if (out->sample_time_ns <= sample_time_ns) return RELIA_OK;
        }
        if (n < oldest || n == 0) return RELIA_NO_FRAME;
    }
    return RELIA_NO_FRAME;
}

/* A consistent copy of a status entry, or RELIA_NO_FRAME while it stays mid-write. */
static inline int relia_copy_status_(const relia_source_status* s, relia_source_status* out)
{
    for (int attempt = 0; attempt < RELIA_READ_RETRIES; ++attempt) {
        uint32_t before = __atomic_load_n(&s->sequence, __ATOMIC_ACQUIRE);
        if (before & 1u) continue;
        memcpy(out, (const void*)s, sizeof *out);
        __atomic_thread_fence(__ATOMIC_ACQUIRE);
        if (__atomic_load_n(&s->sequence, __ATOMIC_RELAXED) != before) continue;
        out->name[sizeof out->name - 1] = '\0';
        out->message[sizeof out->message - 1] = '\0';
        return RELIA_OK;
    }
    return RELIA_NO_FRAME; /* stayed mid-write: ask again later */
}

/* The state of tracker source `index` (0 .. header->source_count - 1).
 * RELIA_NO_FRAME when there is no such source or the publisher is ABI 1.0. */
static inline int relia_read_source(relia_client* c, uint32_t index, relia_source_status* out)
{
    int state = relia_check(c);
    if (state != RELIA_OK) return state;
    if (c->header->abi_minor < 1 || index >= c->header->source_count || index >= RELIA_MAX_SOURCES)
        return RELIA_NO_FRAME;
    return relia_copy_status_(&c->header->sources[index], out);
}

/* The state of output `index` (0 .. header->output_count - 1): its name
 * ("vmc", "vrchat", "solarxr"), state and message. RELIA_NO_FRAME when there
 * is no such output or the publisher is older than ABI 1.2. */
static inline int relia_read_output(relia_client* c, uint32_t index, relia_source_status* out)
{
    int state = relia_check(c);
    if (state != RELIA_OK) return state;
    if (c->header->abi_minor < 2 || c->header_size < offsetof(relia_header, refused) ||
        index >= c->header->output_count || index >= RELIA_MAX_OUTPUTS)
        return RELIA_NO_FRAME;
    return relia_copy_status_(&c->header->outputs[index], out);
}

/* The calibration's state and what it measured, or why it was refused (ABI
 * 1.4; RELIA_NO_FRAME from an older publisher). */
static inline int relia_read_calibration(relia_client* c, relia_source_status* out)
{
    int state = relia_check(c);
    if (state != RELIA_OK) return state;
    if (c->header->abi_minor < 4 || c->header_size < sizeof(relia_header)) return RELIA_NO_FRAME;
    return relia_copy_status_(&c->header->calibration, out);
}

/* The samples refused so far, per role and RELIA_REFUSED_* cause (ABI 1.3;
 * RELIA_NO_FRAME from an older publisher). */
static inline int relia_read_refusals(relia_client* c, uint64_t out[RELIA_TRACKER_COUNT][RELIA_REFUSAL_CAUSES])
{
    int state = relia_check(c);
    if (state != RELIA_OK) return state;
    if (c->header->abi_minor < 3 || c->header_size < offsetof(relia_header, calibration)) return RELIA_NO_FRAME;
    for (int r = 0; r < RELIA_TRACKER_COUNT; ++r)
        for (int k = 0; k < RELIA_REFUSAL_CAUSES; ++k)
            out[r][k] = __atomic_load_n(&c->header->refused[r][k], __ATOMIC_RELAXED);
    return RELIA_OK;
}

#ifdef __cplusplus
}
#endif

#endif /* RELIA_CLIENT_H */
