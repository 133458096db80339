// SPDX-License-Identifier: Apache-2.0
// The reference models the animator is measured against: what a daemon
// without a robust model would do, and the rest pose hung from the head.
#pragma once

#include "relia/model/frame_model.hpp"

#include <cstdint>
#include <memory>

namespace relia::eval {

// "Hold the last pose": `inner` while every one of the `trackers` is valid;
// the last such pose, frozen, whenever any is lost (what a daemon without a
// robust model would do).
class HoldLastPose final : public model::FrameModel {
public:
    HoldLastPose(std::unique_ptr<model::FrameModel> inner, int trackers);
    const model::BodyPose& step(const model::TrackerInput& input) override;
    void reset() override;
    bool uses_pelvis() const override { return inner_->uses_pelvis(); }

private:
    std::unique_ptr<model::FrameModel> inner_;
    std::uint8_t all_valid_;
    model::BodyPose pose_;
};

// "Rest pose following the head": the mean-shape rest pose hung from the
// head tracker and turned to its heading; it stays where the head was last seen.
class RestPoseFollowingHead final : public model::FrameModel {
public:
    RestPoseFollowingHead() : rest_(model::BodyPose::rest()) { reset(); }
    const model::BodyPose& step(const model::TrackerInput& input) override;
    void reset() override;

private:
    model::BodyPose rest_, pose_;
};

}  // namespace relia::eval
