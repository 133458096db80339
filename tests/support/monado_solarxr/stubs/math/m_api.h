// The two macros protocol.c takes from Monado's headers (through its math
// API): MIN and ARRAY_SIZE, as Monado defines them. A stub written for
// Relia's tests, not Monado's file.
#pragma once

#ifndef MIN
#define MIN(a, b) ((a) < (b) ? (a) : (b))
#endif
#ifndef ARRAY_SIZE
#define ARRAY_SIZE(a) (sizeof(a) / sizeof((a)[0]))
#endif
