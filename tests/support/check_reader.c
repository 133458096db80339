/* SPDX-License-Identifier: Apache-2.0 */
/* A consumer written in C against relia_client.h, for the multi-process
 * tests: reads frames for a while and checks each one.
 *
 *   check_reader NAME SECONDS
 *
 * Checks: every frame's checksum holds (no torn frame), frame numbers never
 * go back, no value is NaN, read_at_or_before agrees with the frame times.
 * Prints "frames F reads R gaps G" and exits 0 when all held and F > 0. */
#include "relia/relia_client.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

static int finite_frame(const relia_frame* f)
{
    const float* values = &f->local_rotations[0][0];
    size_t count = sizeof f->local_rotations / sizeof(float) + sizeof f->positions / sizeof(float);
    for (size_t i = 0; i < count; ++i)
        if (!isfinite(values[i])) return 0;
    return isfinite(f->root_translation[0]) && isfinite(f->root_translation[1]) && isfinite(f->root_translation[2]);
}

int main(int argc, char** argv)
{
    if (argc != 3) {
        fprintf(stderr, "usage: check_reader NAME SECONDS\n");
        return 2;
    }
    relia_client client;
    relia_open(&client, argv[1]);
    const int64_t end = relia_now_ns() + (int64_t)(atof(argv[2]) * 1e9);
    uint64_t last = 0, frames = 0, reads = 0, gaps = 0;
    int bad = 0;
    relia_frame frame, earlier;
    while (relia_now_ns() < end && !bad) {
        int state = relia_read_latest(&client, &frame);
        if (state != RELIA_OK) {
            const struct timespec pause = {0, 1000000}; /* not up yet, or restarting */
            nanosleep(&pause, NULL);
            continue;
        }
        ++reads;
        if (relia_frame_checksum(&frame) != frame.checksum) {
            fprintf(stderr, "torn frame %llu\n", (unsigned long long)frame.frame_number);
            bad = 1;
        } else if (frame.frame_number < last) {
            fprintf(stderr, "frame %llu after %llu\n", (unsigned long long)frame.frame_number,
                    (unsigned long long)last);
            bad = 1;
        } else if (!finite_frame(&frame)) {
            fprintf(stderr, "frame %llu holds NaN\n", (unsigned long long)frame.frame_number);
            bad = 1;
        } else if (frame.frame_number > last) {
            if (last && frame.frame_number != last + 1) ++gaps;
            last = frame.frame_number;
            ++frames;
            /* The frame just before this one in time, looked up by time. */
            if (relia_read_at_or_before(&client, frame.sample_time_ns - 1, &earlier) == RELIA_OK &&
                (earlier.sample_time_ns >= frame.sample_time_ns ||
                 relia_frame_checksum(&earlier) != earlier.checksum)) {
                fprintf(stderr, "read_at_or_before gave frame %llu at %lld for before %lld\n",
                        (unsigned long long)earlier.frame_number, (long long)earlier.sample_time_ns,
                        (long long)frame.sample_time_ns);
                bad = 1;
            }
        }
    }
    relia_close(&client);
    printf("frames %llu reads %llu gaps %llu\n", (unsigned long long)frames, (unsigned long long)reads,
           (unsigned long long)gaps);
    return bad || frames == 0;
}
