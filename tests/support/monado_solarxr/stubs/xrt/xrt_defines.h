// The two xrt types Monado's SolarXR parser (protocol.c) uses, laid out as
// Monado's src/xrt/include/xrt/xrt_defines.h lays them out (protocol.c
// asserts the offsets). A stub written for Relia's tests, not Monado's file.
#pragma once

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

struct xrt_quat {
    float x, y, z, w;
};

struct xrt_vec3 {
    float x, y, z;
};
