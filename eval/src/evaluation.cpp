// SPDX-License-Identifier: Apache-2.0
#include "relia/eval/evaluation.hpp"

#include "relia/core/rotations.hpp"
#include "relia/eval/placement.hpp"
#include "relia/model/body_stream.hpp"
#include "relia/model/calibration.hpp"
#include "relia/replay/replay_source.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <thread>

namespace relia::eval {

using replay::Pacing;
using replay::ReplayOptions;
using replay::ReplaySource;

namespace {

// Every recording has its own loss stream from the seed, whoever runs it.
std::uint64_t recording_seed(std::uint64_t seed, std::size_t recording) { return seed * 1000003ull + recording; }

// `work(partial, first, stride)` on `threads` threads, each over recordings
// first, first + stride, ... into its own partial result; the partials merged.
template <typename Result, typename Work>
Result split_over_threads(std::size_t recordings, int threads, const Work& work)
{
    threads = std::max(1, std::min<int>(threads, static_cast<int>(recordings)));
    std::vector<Result> partial(static_cast<std::size_t>(threads));
    std::vector<std::thread> workers;
    for (int t = 0; t < threads; ++t)
        workers.emplace_back(
            [&, t] { work(partial[static_cast<std::size_t>(t)], static_cast<std::size_t>(t), threads); });
    for (std::thread& w : workers) w.join();
    Result result;
    for (const Result& p : partial) result.merge(p);
    return result;
}

// How recording `index`'s trackers sit under `placement`: the input stage
// to stream them through, and the mounts they are worn with (none: as the
// stage says). Calibrated: the calibration on the user standing still and in
// the second pose first, counted into `result`.
struct Placed {
    model::InputStage stage;
    std::optional<std::array<RigidPose, kTrackerRoleCount>> mounts;
};
Placed place(const TestRecording& recording, std::uint64_t seed, Placement placement, bool with_pelvis,
             const model::InputStage& stage, ScenarioResult* result)
{
    if (placement == Placement::Perfect) return {stage, std::nullopt};
    constexpr std::uint64_t kPlacementStream = 0x9e3779b97f4a7c15ull;  // not the loss stream of the same seed
    const Miscalibration wrong = draw_miscalibration(seed ^ kPlacementStream);
    model::InputCalibration configured = stage.calibration();
    configured.height *= wrong.height_factor;
    if (!with_pelvis) configured.configured_mask &= kHeadAndHands;
    if (placement == Placement::Calibrated) {
        const float facing = static_cast<float>((seed % 360) * kRadiansPerDegree);  // any way the user faces
        const Result<model::Calibration> calibration = model::calibrate(
            standing_capture(facing, wrong.mounts, seed), pivot_capture(facing, wrong.mounts, seed), configured, {});
        if (result) ++result->calibrations;
        if (calibration)
            calibration->apply_to(configured);
        else if (result)
            result->calibrations_refused.push_back(recording.name + ": " + calibration.error().message);
    }
    return {model::InputStage(configured), wrong.mounts};
}

constexpr int kRecoveryAfterLost = 10;  // frames lost before a return counts as a recovery
constexpr int kRecoveryBefore = 2, kRecoveryAfter = 10;

// One recording through one model, added to `result`.
void evaluate_recording(model::FrameModel& model, const TestRecording& recording, const LossSpec& loss,
                        std::uint64_t seed, const model::InputStage& stage, Placement placement, ScenarioResult& result)
{
    std::vector<std::size_t> shown;  // recording frame of each replayed frame
    RefusalCounts refused;
    const Placed placed = place(recording, seed, placement, model.uses_pelvis(), stage, &result);
    const std::vector<model::TrackerInput> inputs =
        stream_inputs(recording, loss, seed, model.uses_pelvis(), placed.stage, shown, &refused,
                      placed.mounts ? &*placed.mounts : nullptr);
    if (refused.total()) {
        result.refusals.merge(refused);
        result.refused_recordings.push_back(recording.name + ": " + refused.describe());
    }
    std::vector<model::BodyPose> poses;
    model.run(inputs, poses);
    // The model's body size back to the world, as reliad publishes it (1 unless the height is configured wrong).
    if (const float scale = placed.stage.calibration().scale(); scale != 1.0f)
        for (model::BodyPose& pose : poses)
            for (Eigen::Vector3f& p : pose.positions) p *= scale;
    result.totals.restart_sequence();
    result.ground.restart_sequence();
    const std::size_t frames = recording.recording.frames.size();
    std::vector<double> peak(frames, 0.0), truth_peak(frames, 0.0);
    std::vector<std::size_t> recoveries;
    std::array<int, kTrackerRoleCount> lost_for{};
    int all_lost_for = 0;
    for (std::size_t n = 0; n < inputs.size(); ++n) {
        const std::size_t i = shown[n];
        const model::TrackerInput& input = inputs[n];
        const model::BodyPose& pose = poses[n];
        const GlobalPose& truth = recording.truth[i];
        result.totals.add(pose.positions, pose.local_rotations, truth.positions,
                          recording.recording.frames[i].rotations);
        result.ground.add(pose.positions, truth.positions);
        peak[i] = result.totals.last_peak_jerk();
        truth_peak[i] = result.totals.last_truth_peak_jerk();

        for (int r = 0; r < ScenarioResult::kTrackedJoints; ++r) {
            if (!input.valid(r)) continue;
            const int joint = kTrackerJoint[r];
            result.tracked_position_sum[r] += 100.0 * (pose.positions[joint] - truth.positions[joint]).norm();
            result.tracked_rotation_sum[r] +=
                kDegreesPerRadian * pose.global_rotations[joint].angularDistance(truth.rotations[joint]);
            ++result.tracked_frames[r];
        }

        const bool all_lost = (input.valid_mask & kHeadAndHands) == 0;
        all_lost_for = all_lost ? all_lost_for + 1 : 0;
        if (all_lost && all_lost_for <= kAfterLossFrames) {
            result.after_loss_sum[all_lost_for - 1] += eval::mpjpe_cm(pose.positions, truth.positions);
            ++result.after_loss_count[all_lost_for - 1];
        }
        bool recovered = false;
        for (TrackerRole role : kHeadAndHandRoles) {
            const int r = static_cast<int>(role);
            if (input.valid(r)) {
                recovered = recovered || lost_for[r] >= kRecoveryAfterLost;
                lost_for[r] = 0;
            } else {
                ++lost_for[r];
            }
        }
        if (recovered) recoveries.push_back(i);
    }
    for (std::size_t at : recoveries) {
        const std::size_t from = at >= kRecoveryBefore ? at - kRecoveryBefore : 0;
        const std::size_t to = std::min(frames, at + kRecoveryAfter + 1);
        double mine = 0, theirs = 0;
        for (std::size_t i = from; i < to; ++i) {
            mine = std::max(mine, peak[i]);
            theirs = std::max(theirs, truth_peak[i]);
        }
        result.recovery_peak_jerk_sum += mine;
        result.truth_recovery_peak_jerk_sum += theirs;
        ++result.recoveries;
    }
}

}  // namespace

std::vector<model::TrackerInput> stream_inputs(const TestRecording& recording, const LossSpec& loss, std::uint64_t seed,
                                               bool with_pelvis, const model::InputStage& stage,
                                               std::vector<std::size_t>& shown, RefusalCounts* refusals,
                                               const std::array<RigidPose, kTrackerRoleCount>* mounts)
{
    ReplayOptions options;
    options.with_pelvis = with_pelvis;
    options.pacing = Pacing::AsFastAsPossible;
    options.loss = loss;
    options.seed = seed;
    ReplaySource source(recording.recording, options);
    std::vector<model::TrackerInput> inputs;
    TrackerFrame frame;
    while (source.poll(frame, std::chrono::nanoseconds(0)) == PollResult::Frame) {
        if (mounts)
            for (int r = 0; r < kTrackerRoleCount; ++r)
                frame.trackers[r].pose = worn(frame.trackers[r].pose, (*mounts)[r]);
        inputs.push_back(stage.apply(frame, refusals));
        shown.push_back(source.recording_frame(frame.sequence));
    }
    return inputs;
}

std::vector<Scenario> paper_scenarios()
{
    std::vector<Scenario> scenarios;
    scenarios.push_back({"standard", "standard", 0, {}, {1}});
    for (double p : {0.1, 0.5, 0.9}) {
        LossSpec loss{LossSpec::Kind::Instantaneous, p, 0, 80};
        char name[48];
        std::snprintf(name, sizeof name, "instantaneous p=%.1f", p);
        scenarios.push_back({name, "instantaneous", p, loss, {1, 2, 3, 4, 5}});
    }
    for (int m : {20, 40, 60}) {
        LossSpec loss{LossSpec::Kind::Prolonged, 0, m, 80};
        scenarios.push_back({"prolonged M=" + std::to_string(m), "prolonged", static_cast<double>(m), loss, {1}});
    }
    scenarios.push_back({"hand gaps", "hand gaps", 0, {LossSpec::Kind::HandGaps, 0, 0, 80}, {1}});
    scenarios.push_back({"miscalibrated", "miscalibrated", 0, {}, {1, 2, 3}, Placement::Miscalibrated});
    scenarios.push_back({"miscalibrated, calibrated", "miscalibrated", 0, {}, {1, 2, 3}, Placement::Calibrated});
    return scenarios;
}

double ScenarioResult::after_loss_cm(int k) const
{
    if (k < 1 || k > kAfterLossFrames || after_loss_count[k - 1] == 0) return std::numeric_limits<double>::quiet_NaN();
    return after_loss_sum[k - 1] / static_cast<double>(after_loss_count[k - 1]);
}

double ScenarioResult::tracked_position_cm(TrackerRole role) const
{
    const auto r = static_cast<std::size_t>(role);
    return tracked_frames[r] ? tracked_position_sum[r] / static_cast<double>(tracked_frames[r])
                             : std::numeric_limits<double>::quiet_NaN();
}

double ScenarioResult::tracked_rotation_deg(TrackerRole role) const
{
    const auto r = static_cast<std::size_t>(role);
    return tracked_frames[r] ? tracked_rotation_sum[r] / static_cast<double>(tracked_frames[r])
                             : std::numeric_limits<double>::quiet_NaN();
}

void ScenarioResult::merge(const ScenarioResult& other)
{
    for (int r = 0; r < kTrackedJoints; ++r) {
        tracked_position_sum[r] += other.tracked_position_sum[r];
        tracked_rotation_sum[r] += other.tracked_rotation_sum[r];
        tracked_frames[r] += other.tracked_frames[r];
    }
    totals.merge(other.totals);
    ground.merge(other.ground);
    for (int k = 0; k < kAfterLossFrames; ++k) {
        after_loss_sum[k] += other.after_loss_sum[k];
        after_loss_count[k] += other.after_loss_count[k];
    }
    recovery_peak_jerk_sum += other.recovery_peak_jerk_sum;
    truth_recovery_peak_jerk_sum += other.truth_recovery_peak_jerk_sum;
    recoveries += other.recoveries;
    refusals.merge(other.refusals);
    refused_recordings.insert(refused_recordings.end(), other.refused_recordings.begin(),
                              other.refused_recordings.end());
    calibrations += other.calibrations;
    calibrations_refused.insert(calibrations_refused.end(), other.calibrations_refused.begin(),
                                other.calibrations_refused.end());
}

std::vector<TestRecording> prepare_recordings(std::vector<Recording> recordings, std::vector<std::string> names)
{
    std::vector<TestRecording> out;
    const Skeleton skeleton;
    for (std::size_t i = 0; i < recordings.size(); ++i) {
        TestRecording& t = out.emplace_back();
        t.name = i < names.size() ? names[i] : std::to_string(i);
        t.recording = std::abs(recordings[i].frame_rate - kModelFrameRate) > 1e-9
                          ? resample(recordings[i], kModelFrameRate)
                          : std::move(recordings[i]);
        for (const LocalPose& pose : t.recording.frames) t.truth.push_back(skeleton.forward(pose));
    }
    return out;
}

ScenarioResult evaluate(const ModelFactory& make, const std::vector<TestRecording>& recordings, const LossSpec& loss,
                        std::uint64_t seed, int threads, const model::InputStage& stage, Placement placement)
{
    ScenarioResult result = split_over_threads<ScenarioResult>(
        recordings.size(), threads, [&](ScenarioResult& partial, std::size_t first, int stride) {
            std::unique_ptr<model::FrameModel> model = make();
            for (std::size_t i = first; i < recordings.size(); i += static_cast<std::size_t>(stride))
                evaluate_recording(*model, recordings[i], loss, recording_seed(seed, i), stage, placement, partial);
        });
    // In recording order, whichever thread ran each.
    std::sort(result.refused_recordings.begin(), result.refused_recordings.end());
    return result;
}

void PublishedResult::merge(const PublishedResult& other)
{
    output_rate = other.output_rate;
    model.merge(other.model);
    stepped.merge(other.stepped);
    published.merge(other.published);
    held += other.held;
    implausible += other.implausible;
    tracked_error_sum_cm += other.tracked_error_sum_cm;
    tracked_samples += other.tracked_samples;
    tracked_on_sample += other.tracked_on_sample;
}

namespace {

// One recording through the step chain: steps at the model's rate on the
// loop's deadlines, output ticks at `output_rate`, as TickLoop::run orders
// them (a step due at the same time as a tick comes first).
void evaluate_published_recording(model::FrameModel& model, const TestRecording& recording, const LossSpec& loss,
                                  std::uint64_t seed, const model::InputStage& stage, Placement placement,
                                  PublishedResult& result)
{
    std::vector<std::size_t> shown;
    const Placed placed = place(recording, seed, placement, model.uses_pelvis(), stage, nullptr);
    const std::vector<model::TrackerInput> inputs =
        stream_inputs(recording, loss, seed, model.uses_pelvis(), placed.stage, shown, nullptr,
                      placed.mounts ? &*placed.mounts : nullptr);
    TestRecording resampled;
    resampled.recording = resample(recording.recording, result.output_rate);
    std::vector<std::size_t> tick_shown;
    const std::vector<model::TrackerInput> tick_inputs =
        stream_inputs(resampled, LossSpec{}, seed, model.uses_pelvis(), placed.stage, tick_shown, nullptr,
                      placed.mounts ? &*placed.mounts : nullptr);
    const std::size_t ticks = std::min(resampled.recording.frames.size(), tick_inputs.size());
    const float scale = placed.stage.calibration().scale();
    const Skeleton skeleton;
    const double step_period = 1e9 / kModelFrameRate, output_period = 1e9 / result.output_rate;
    model::BodyStream stream(model, scale, std::llround(step_period), std::llround(output_period));
    model::BodyFrame frame;
    model::TrackerInput newest;
    GlobalPose truth;
    result.model.restart_sequence();
    result.stepped.restart_sequence();
    result.published.restart_sequence();
    std::size_t step = 0, tick = 0;
    while (step < inputs.size()) {
        const std::int64_t step_at = std::llround(static_cast<double>(step) * step_period);
        const std::int64_t tick_at = std::llround(static_cast<double>(tick) * output_period);
        if (step_at <= tick_at) {
            const model::StepOutcome outcome = stream.step(inputs[step], step_at);
            result.held += outcome.held;
            result.implausible += outcome.implausible;
            const std::size_t i = shown[step];
            std::array<Eigen::Vector3f, kJointCount> model_positions = outcome.model_body->positions;
            for (Eigen::Vector3f& p : model_positions) p *= scale;
            result.model.add(model_positions, outcome.model_body->local_rotations, recording.truth[i].positions,
                             recording.recording.frames[i].rotations);
            result.stepped.add(stream.stepped().positions, stream.stepped().local_rotations,
                               recording.truth[i].positions, recording.recording.frames[i].rotations);
            ++step;
        }
        if (tick_at <= step_at && tick < ticks) {
            newest = tick_inputs[tick];
            newest.valid_mask &= inputs[step - 1].valid_mask;
            stream.body_at(tick_at, frame, &newest);
            skeleton.forward(resampled.recording.frames[tick], truth);
            result.published.add(frame.body.positions, frame.body.local_rotations, truth.positions,
                                 resampled.recording.frames[tick].rotations);
            for (TrackerRole role : kHeadAndHandRoles) {
                const int r = static_cast<int>(role);
                if (!newest.valid(r)) continue;
                const double cm =
                    100.0 * (frame.body.positions[kTrackerJoint[r]] - scale * newest.poses[r].position).norm();
                result.tracked_error_sum_cm += cm;
                ++result.tracked_samples;
                result.tracked_on_sample += cm <= PublishedResult::kOnSampleCm;
            }
            ++tick;
        }
    }
}

}  // namespace

PublishedResult evaluate_published(const ModelFactory& make, const std::vector<TestRecording>& recordings,
                                   const LossSpec& loss, std::uint64_t seed, double output_rate, int threads,
                                   const model::InputStage& stage, Placement placement)
{
    PublishedResult result = split_over_threads<PublishedResult>(
        recordings.size(), threads, [&](PublishedResult& partial, std::size_t first, int stride) {
            partial = PublishedResult{output_rate};
            std::unique_ptr<model::FrameModel> model = make();
            for (std::size_t i = first; i < recordings.size(); i += static_cast<std::size_t>(stride))
                evaluate_published_recording(*model, recordings[i], loss, recording_seed(seed, i), stage, placement,
                                             partial);
        });
    return result;
}

void PoseDifference::merge(const PoseDifference& other)
{
    max_position_mm = std::max(max_position_mm, other.max_position_mm);
    max_rotation_deg = std::max(max_rotation_deg, other.max_rotation_deg);
    position_sum_mm += other.position_sum_mm;
    rotation_sum_deg += other.rotation_sum_deg;
    joints += other.joints;
}

PoseDifference compare_models(const ModelFactory& reference, const ModelFactory& candidate,
                              const std::vector<TestRecording>& recordings, const LossSpec& loss, std::uint64_t seed,
                              int threads)
{
    return split_over_threads<PoseDifference>(
        recordings.size(), threads, [&](PoseDifference& d, std::size_t first, int stride) {
            std::unique_ptr<model::FrameModel> a = reference(), b = candidate();
            for (std::size_t i = first; i < recordings.size(); i += static_cast<std::size_t>(stride)) {
                const std::vector<model::BodyPose> ours =
                    stream_poses(*a, recordings[i], loss, recording_seed(seed, i));
                const std::vector<model::BodyPose> theirs =
                    stream_poses(*b, recordings[i], loss, recording_seed(seed, i));
                for (std::size_t f = 0; f < ours.size(); ++f)
                    for (int j = 0; j < kJointCount; ++j) {
                        const double mm = 1000.0 * (ours[f].positions[j] - theirs[f].positions[j]).norm();
                        const double deg = kDegreesPerRadian *
                                           ours[f].global_rotations[j].angularDistance(theirs[f].global_rotations[j]);
                        d.max_position_mm = std::max(d.max_position_mm, mm);
                        d.max_rotation_deg = std::max(d.max_rotation_deg, deg);
                        d.position_sum_mm += mm;
                        d.rotation_sum_deg += deg;
                        ++d.joints;
                    }
            }
        });
}

std::vector<model::BodyPose> stream_poses(model::FrameModel& model, const TestRecording& recording,
                                          const LossSpec& loss, std::uint64_t seed)
{
    std::vector<std::size_t> shown;
    const std::vector<model::TrackerInput> inputs =
        stream_inputs(recording, loss, seed, model.uses_pelvis(), model::InputStage{}, shown);
    std::vector<model::BodyPose> poses;
    model.run(inputs, poses);
    return poses;
}

}  // namespace relia::eval
