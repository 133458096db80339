// SPDX-License-Identifier: Apache-2.0
// The easing of the corrections' fades (anchoring, transition blend,
// grounding): 0 to 1 with no kick at either end.
#pragma once

namespace relia::model {

inline float smoothstep(float x) { return x * x * (3.0f - 2.0f * x); }

}  // namespace relia::model
