/* SPDX-License-Identifier: Apache-2.0 */
/* The C reader's view of one frame, for the Python reader's test to compare
 * field by field: waits up to 2 s for a frame of segment NAME and prints the
 * newest one, a field a line, floats with the digits that round-trip.
 *
 *   dump_frame NAME
 *   dump_frame --layout      (the sizes and offsets a reader in another language must match) */
#include "relia/relia_client.h"

#include <stdio.h>

static void floats(const char* name, const float* values, size_t count)
{
    printf("%s", name);
    for (size_t i = 0; i < count; ++i) printf(" %.9g", (double)values[i]);
    printf("\n");
}

int main(int argc, char** argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: dump_frame NAME\n");
        return 2;
    }
    if (strcmp(argv[1], "--layout") == 0) {
        printf("frame %zu\nslot %zu\nheader %zu\ncalibration %zu\n", sizeof(relia_frame), sizeof(relia_slot),
               sizeof(relia_header), offsetof(relia_header, calibration));
        return 0;
    }
    relia_client client;
    relia_open(&client, argv[1]);
    relia_frame frame;
    int state = RELIA_NO_FRAME;
    for (int tries = 0; tries < 2000 && (state = relia_read_latest(&client, &frame)) != RELIA_OK; ++tries) {
        const struct timespec pause = {0, 1000000};
        nanosleep(&pause, NULL);
    }
    if (state != RELIA_OK) {
        fprintf(stderr, "dump_frame: no frame from '%s' (state %d)\n", argv[1], state);
        return 1;
    }
    printf("frame_number %llu\nflags %u\nsample_time_ns %lld\ntick_time_ns %lld\npublish_time_ns %lld\n",
           (unsigned long long)frame.frame_number, frame.flags, (long long)frame.sample_time_ns,
           (long long)frame.tick_time_ns, (long long)frame.publish_time_ns);
    printf("validity_mask %u\nepoch %llu\n", frame.validity_mask, (unsigned long long)client.epoch);
    floats("confidence", &frame.confidence, 1);
    floats("trackers", &frame.trackers[0].position[0], RELIA_TRACKER_COUNT * (sizeof(relia_pose) / sizeof(float)));
    floats("local_rotations", &frame.local_rotations[0][0], sizeof frame.local_rotations / sizeof(float));
    floats("positions", &frame.positions[0][0], sizeof frame.positions / sizeof(float));
    floats("root_translation", frame.root_translation, 3);
    printf("contact_probability %u %u\n", frame.contact_probability[RELIA_LEFT_FOOT],
           frame.contact_probability[RELIA_RIGHT_FOOT]);
    relia_source_status calibration;
    if (relia_read_calibration(&client, &calibration) == RELIA_OK)
        printf("calibration %u %s\n", calibration.state, calibration.message);
    relia_close(&client);
    return 0;
}
