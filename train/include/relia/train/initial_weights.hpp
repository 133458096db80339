// SPDX-License-Identifier: Apache-2.0
// The weights a new training run starts from (`relia train --init`): a model
// of the run's own config, or a 3-tracker model grown into its 4-tracker
// (pelvis) twin so the pelvis model starts as the head-and-hands one.
#pragma once

#include "relia/core/result.hpp"
#include "relia/model/network_config.hpp"
#include "relia/model/weights.hpp"

namespace relia::train {

// `weights` as the first weights of a run of `target`:
// - the same config: unchanged;
// - `target` is `weights`' network with one more tracker (3 -> 4, every other
//   size equal): every tensor copied; the new tracker's sparse-FC blocks and
//   bias start as the head's (the same four feature groups), and its columns
//   of the upsampling layer start at zero, so the grown network computes
//   exactly what the 3-tracker one did until training teaches it the pelvis.
// Any other pair is an error naming both configs.
Result<model::Weights> initial_weights_for(const model::Weights& weights, const model::NetworkConfig& target);

}  // namespace relia::train
