// SPDX-License-Identifier: Apache-2.0
// What `relia watch` shows of one frame: the publisher, the frame's rate and
// latency, the trackers, a few joints, every source's state and every output's.
#pragma once

#include "relia/relia_client.h"

#include <string>

namespace relia::cli {

// The screen for `frame`, read from `client` (attached when this is called).
// Safe when reading the sources finds the daemon gone and detaches the client.
std::string watch_screen(relia_client& client, const relia_frame& frame, double rate, double latency_ms);

}  // namespace relia::cli
