// SPDX-License-Identifier: Apache-2.0
// `relia watch --view`: the body drawn in the terminal, from the front and
// from the side, with braille characters (2 x 4 dots a character cell).
#pragma once

#include "relia/relia_client.h"

#include <string>
#include <vector>

namespace relia::cli {

// Rows of text: the front view (x across, looking at the body from +z) and
// the side view (z across) next to each other, each `cells_wide` characters
// for 1.6 m, `cells_high` rows for 2 m from the floor, centred on the pelvis.
std::vector<std::string> skeleton_view(const relia_frame& frame, int cells_wide = 16, int cells_high = 12);

}  // namespace relia::cli
