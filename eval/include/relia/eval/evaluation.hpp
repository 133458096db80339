// SPDX-License-Identifier: Apache-2.0
// The benchmark of the ReliaAvatar paper (section 4.3) on our recordings:
// every model streams frame by frame through the replay driver with loss
// injection, exactly as the daemon feeds it, and is scored on the same metrics.
#pragma once

#include "relia/eval/metrics.hpp"
#include "relia/model/frame_model.hpp"
#include "relia/model/tracker_input.hpp"
#include "relia/replay/loss.hpp"
#include "relia/replay/recording.hpp"

#include <array>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace relia::eval {

using replay::kModelFrameRate;
using replay::LossSpec;
using replay::Recording;

// How the trackers sit on the user (eval/placement.hpp): as the input stage
// says; worn with a fixed offset per recording and the height wrong; or so,
// then calibrated on the user standing still first.
enum class Placement : std::uint8_t { Perfect, Miscalibrated, Calibrated };

struct Scenario {
    std::string name;      // e.g. "instantaneous p=0.5"
    std::string group;     // "standard", "instantaneous", "prolonged", "hand gaps", "miscalibrated"
    double parameter = 0;  // p or M; 0 for standard
    LossSpec loss;
    std::vector<std::uint64_t> seeds;  // results are averaged over these
    Placement placement = Placement::Perfect;
};

// standard; instantaneous p = 0.1, 0.5, 0.9 with 5 seeds each; prolonged
// M = 20, 40, 60 of every 80; hand gaps; miscalibrated trackers, as they
// are and calibrated, with 3 seeds (each recording its own offsets per seed).
std::vector<Scenario> paper_scenarios();

// MPJPE at the k-th frame after every tracker vanished, k = 1..kAfterLossFrames.
inline constexpr int kAfterLossFrames = 60;
inline constexpr std::array<int, 7> kAfterLossReported = {1, 3, 7, 10, 20, 30, 40};

struct ScenarioResult {
    ErrorTotals totals{kModelFrameRate};
    GroundTotals ground{kModelFrameRate};  // the feet and the floor
    std::array<double, kAfterLossFrames> after_loss_sum{};
    std::array<long, kAfterLossFrames> after_loss_count{};
    // Around each moment a tracker comes back after 10 or more lost frames:
    // the largest joint jerk in the frames from 2 before to 10 after (m/s^3).
    double recovery_peak_jerk_sum = 0, truth_recovery_peak_jerk_sum = 0;
    long recoveries = 0;
    // The joints the trackers measure (head, left wrist, right wrist), over
    // the frames their tracker is valid: position (cm) and orientation (deg,
    // geodesic, world) error.
    static constexpr int kTrackedJoints = static_cast<int>(kHeadAndHandRoles.size());
    std::array<double, kTrackedJoints> tracked_position_sum{}, tracked_rotation_sum{};
    std::array<long, kTrackedJoints> tracked_frames{};
    // Samples the input stage refused (too far, not finite, not a rotation),
    // and "NAME: what" for each recording that had any.
    RefusalCounts refusals;
    std::vector<std::string> refused_recordings;
    // Placement::Calibrated: calibrations run, and those refused (the
    // recording then evaluated uncalibrated), each "NAME: why".
    long calibrations = 0;
    std::vector<std::string> calibrations_refused;

    double after_loss_cm(int k) const;  // NaN when no loss lasted k frames
    double recovery_peak_jerk() const { return recoveries ? recovery_peak_jerk_sum / recoveries : 0.0; }
    double truth_recovery_peak_jerk() const { return recoveries ? truth_recovery_peak_jerk_sum / recoveries : 0.0; }
    // NaN when the tracker was never valid.
    double tracked_position_cm(TrackerRole role) const;
    double tracked_rotation_deg(TrackerRole role) const;
    void merge(const ScenarioResult& other);
};

using ModelFactory = std::function<std::unique_ptr<model::FrameModel>()>;

struct EvaluatedModel {
    std::string name;
    ModelFactory make;
};

// A recording with its ground truth computed once.
struct TestRecording {
    std::string name;
    Recording recording;            // at kModelFrameRate
    std::vector<GlobalPose> truth;  // per frame
};
std::vector<TestRecording> prepare_recordings(std::vector<Recording> recordings, std::vector<std::string> names);

// One model over every recording under one scenario and seed, on `threads`
// threads (each with its own model from the factory), through `stage` (reliad's
// input stage on its defaults unless given: the distance limit among them).
ScenarioResult evaluate(const ModelFactory& make, const std::vector<TestRecording>& recordings, const LossSpec& loss,
                        std::uint64_t seed, int threads, const model::InputStage& stage = model::InputStage(),
                        Placement placement = Placement::Perfect);

// What the replay driver delivers for `recording` under `loss`, through the
// model's input stage (the same one reliad's loop runs), and the recording
// frame each input shows; the pelvis tracker too when `with_pelvis`. The
// samples the stage refused are counted into `refusals` when given. With
// `mounts`, each tracker is worn with its mount (joint = device x mount).
std::vector<model::TrackerInput> stream_inputs(const TestRecording& recording, const LossSpec& loss, std::uint64_t seed,
                                               bool with_pelvis, const model::InputStage& stage,
                                               std::vector<std::size_t>& shown, RefusalCounts* refusals = nullptr,
                                               const std::array<RigidPose, kTrackerRoleCount>* mounts = nullptr);

// What reliad publishes, not only what the network steps: the model's whole
// step chain (model/body_stream.hpp: the speed hold, the prediction to the
// output rate, the trackers followed at each tick), stepped at the model rate
// on the same inputs, its body taken at every output tick and scored against
// the truth resampled to the output rate (replay::resample) at the tick's own
// time. The trackers report at the output rate too (the recording resampled
// to it, through the same placement and input stage); a tracker the loss took
// at a step stays lost until the next step.
struct PublishedResult {
    // A tracked joint counts as on its newest sample within this distance.
    static constexpr double kOnSampleCm = 0.5;

    double output_rate = 90.0;
    ErrorTotals model{kModelFrameRate};    // the model's own body at each step, for comparison
    ErrorTotals stepped{kModelFrameRate};  // the stream's body at each step (the speed hold applied)
    ErrorTotals published{output_rate};    // at each output tick
    long held = 0, implausible = 0;        // steps held, and of those too fast to be a person
    // The head and wrists at each tick against the newest valid sample's joint.
    double tracked_error_sum_cm = 0;
    long tracked_samples = 0, tracked_on_sample = 0;  // of those, within kOnSampleCm
    double tracked_error_cm() const { return tracked_samples ? tracked_error_sum_cm / tracked_samples : 0.0; }
    double tracked_on_sample_share() const
    {
        return tracked_samples ? static_cast<double>(tracked_on_sample) / tracked_samples : 0.0;
    }
    void merge(const PublishedResult& other);
};
PublishedResult evaluate_published(const ModelFactory& make, const std::vector<TestRecording>& recordings,
                                   const LossSpec& loss, std::uint64_t seed, double output_rate, int threads,
                                   const model::InputStage& stage = model::InputStage(),
                                   Placement placement = Placement::Perfect);

// How far one model's published poses stray from another's on the same
// inputs: every joint of every frame, world positions (mm) and world
// orientations (degrees). For a reduced-precision animator against float.
struct PoseDifference {
    double max_position_mm = 0, max_rotation_deg = 0;
    double position_sum_mm = 0, rotation_sum_deg = 0;
    long joints = 0;  // joint-frames compared
    double mean_position_mm() const { return joints ? position_sum_mm / joints : 0.0; }
    double mean_rotation_deg() const { return joints ? rotation_sum_deg / joints : 0.0; }
    void merge(const PoseDifference& other);
};
PoseDifference compare_models(const ModelFactory& reference, const ModelFactory& candidate,
                              const std::vector<TestRecording>& recordings, const LossSpec& loss, std::uint64_t seed,
                              int threads);

// The poses a model gives for one recording under one loss (for drawings).
std::vector<model::BodyPose> stream_poses(model::FrameModel& model, const TestRecording& recording,
                                          const LossSpec& loss, std::uint64_t seed);

}  // namespace relia::eval
