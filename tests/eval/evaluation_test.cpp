// SPDX-License-Identifier: Apache-2.0
// The evaluation: its metrics against hand-computed cases, the scenarios'
// masks against the paper, an oracle scoring zero, and the report.
#include "relia/eval/evaluation.hpp"
#include "relia/eval/metrics.hpp"
#include "relia/eval/placement.hpp"
#include "relia/eval/reference_models.hpp"
#include "relia/eval/report.hpp"
#include "relia/model/animator.hpp"
#include "relia/model/calibration.hpp"
#include "relia/model/frame_model.hpp"
#include "relia/model/weights.hpp"
#include "relia/replay/recording.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <numbers>
#include <unistd.h>

namespace relia::eval {
namespace {

using replay::LossInjector;
using replay::LossSpec;

TEST(Metrics, HandComputedCases)
{
    JointPositions truth{}, shifted{};
    for (int j = 0; j < kJointCount; ++j) {
        truth[j] = Eigen::Vector3f(0.1f * j, 1.0f, 0.0f);
        shifted[j] = truth[j] + Eigen::Vector3f(0.03f, 0.0f, 0.04f);  // 5 cm off
    }
    EXPECT_NEAR(mpjpe_cm(shifted, truth), 5.0, 1e-4);
    JointRotations identity, turned;
    identity.fill(Eigen::Quaternionf::Identity());
    turned = identity;
    turned[3] =
        Eigen::Quaternionf(Eigen::AngleAxisf(22.0f * std::numbers::pi_v<float> / 180.0f, Eigen::Vector3f::UnitX()));
    EXPECT_NEAR(mpjre_deg(turned, identity), 1.0, 1e-4);  // 22 degrees on one of 22 joints
    // Velocity: truth still, prediction moving 1 mm per frame at 60 Hz = 6 cm/s.
    JointPositions moved = truth;
    for (auto& p : moved) p.x() += 0.001f;
    EXPECT_NEAR(mpjve_cm_s(moved, truth, truth, truth, 60.0), 6.0, 1e-3);
    ErrorTotals totals(60.0);
    totals.add(truth, identity, truth, identity);
    totals.add(moved, turned, truth, identity);
    EXPECT_NEAR(totals.mpjpe_cm(), 0.05, 1e-4);
    EXPECT_NEAR(totals.mpjre_deg(), 0.5, 1e-4);
    EXPECT_NEAR(totals.mpjve_cm_s(), 6.0, 1e-3);
}

TEST(Metrics, BodyPartErrorsAndJitterByHand)
{
    JointPositions truth{}, predicted{};
    for (int j = 0; j < kJointCount; ++j) truth[j] = predicted[j] = Eigen::Vector3f(0.1f * j, 1.0f, 0.0f);
    predicted[20].y() += 0.10f;  // left wrist 10 cm off: hands 5 cm, upper body 10/13 cm, lower 0
    EXPECT_NEAR(eval::position_error_cm(predicted, truth, eval::kHandJoints), 5.0, 1e-4);
    EXPECT_NEAR(eval::position_error_cm(predicted, truth, eval::kUpperBodyJoints), 10.0 / 13.0, 1e-4);
    EXPECT_NEAR(eval::position_error_cm(predicted, truth, eval::kLowerBodyJoints), 0.0, 1e-9);
    EXPECT_EQ(eval::kUpperBodyJoints.size() + eval::kLowerBodyJoints.size(), 22u);

    // x(t) = j t^3 / 6 has jerk j everywhere: frames at 60 Hz, j = 120 m/s^3.
    eval::ErrorTotals totals(60.0);
    eval::JointRotations identity;
    identity.fill(Eigen::Quaternionf::Identity());
    std::array<JointPositions, 4> frames{};
    for (int f = 0; f < 4; ++f) {
        const double t = f / 60.0;
        for (int j = 0; j < kJointCount; ++j)
            frames[f][j] = Eigen::Vector3f(static_cast<float>(120.0 * t * t * t / 6.0), 1.0f, 0.0f);
        totals.add(frames[f], identity, truth, identity);
    }
    const eval::Jerk jerk = eval::jerk({&frames[0], &frames[1], &frames[2], &frames[3]}, 60.0);
    EXPECT_NEAR(jerk.mean, 120.0, 0.5);
    EXPECT_NEAR(jerk.peak, 120.0, 0.5);
    EXPECT_NEAR(totals.jitter(), 1.2, 0.005) << "in 100 m/s^3";
    EXPECT_NEAR(totals.truth_jitter(), 0.0, 1e-9);
}

// The feet and the floor, worked by hand: a truth standing with both feet
// planted, and a body whose left foot sinks 3 cm and slides 60 cm/s, at 60 Hz.
TEST(Metrics, FeetBelowTheFloorSkatingAndContactsByHand)
{
    JointPositions truth{};
    for (int j = 0; j < kJointCount; ++j) truth[j] = Eigen::Vector3f(0.0f, 1.0f, 0.0f);
    truth[joints::kLeftAnkle] = {0.1f, 0.08f, 0.0f};
    truth[joints::kRightAnkle] = {-0.1f, 0.08f, 0.0f};
    truth[joints::kLeftFoot] = {0.1f, 0.03f, 0.1f};
    truth[joints::kRightFoot] = {-0.1f, 0.03f, 0.1f};
    GroundTotals ground(60.0);
    JointPositions body = truth;
    body[joints::kLeftFoot].y() = -0.03f;  // 3 cm under the floor
    for (int f = 0; f < 11; ++f) {
        ground.add(body, truth);
        body[joints::kLeftFoot].x() += 0.01f;  // 1 cm a frame: 60 cm/s, too fast for a contact
    }
    EXPECT_EQ(ground.frames(), 11);
    EXPECT_NEAR(ground.below_floor_share(), 1.0, 1e-12);
    EXPECT_NEAR(ground.truth_below_floor_share(), 0.0, 1e-12);
    EXPECT_NEAR(ground.below_floor_depth_cm(), 3.0, 1e-4);
    // 10 frames with a previous one, two feet each: 20 true contacts; the
    // body's left foot skates 60 cm/s in 10 of them, its right stands still.
    EXPECT_NEAR(ground.skating_cm_s(), 30.0, 1e-3);
    EXPECT_NEAR(ground.truth_skating_cm_s(), 0.0, 1e-9);
    // The body's contacts: its right foot's 10; F1 = 2 * 10 / (20 + 10).
    EXPECT_NEAR(ground.contact_f1(), 2.0 / 3.0, 1e-12);
    EXPECT_NEAR(ground.floating_share(), 0.0, 1e-12);

    GroundTotals lifted(60.0);
    JointPositions floating = truth;
    floating[joints::kRightFoot].y() = 0.2f;  // held in the air while the truth stands on it
    for (int f = 0; f < 3; ++f) lifted.add(floating, truth);
    EXPECT_NEAR(lifted.floating_share(), 0.5, 1e-12);  // one foot of two
    EXPECT_NEAR(lifted.contact_f1(), 2.0 * 2 / (4 + 2), 1e-12);
    GroundTotals merged(60.0);
    merged.merge(ground);
    merged.merge(lifted);
    EXPECT_EQ(merged.frames(), 14);

    // Sliding while planted: a foot slow enough to count as standing (20 cm/s)
    // that still slides. The body's 20 contacts: the left slides 20 cm/s in 10,
    // the right stands; the foot that skated at 60 cm/s above was no contact of the body's.
    GroundTotals sliding(60.0);
    JointPositions slow = truth;
    for (int f = 0; f < 11; ++f) {
        sliding.add(slow, truth);
        slow[joints::kLeftFoot].x() += 0.2f / 60.0f;
    }
    EXPECT_NEAR(sliding.planted_sliding_cm_s(), 10.0, 1e-3);
    EXPECT_NEAR(sliding.truth_planted_sliding_cm_s(), 0.0, 1e-9);
    EXPECT_NEAR(ground.planted_sliding_cm_s(), 0.0, 1e-9);  // its one standing foot stood still
}

TEST(Scenarios, AreThePapersWithTheirMasks)
{
    const std::vector<Scenario> scenarios = paper_scenarios();
    ASSERT_EQ(scenarios.size(), 10u);
    EXPECT_EQ(scenarios[0].loss.kind, LossSpec::Kind::None);
    for (int i = 1; i <= 3; ++i) {
        EXPECT_EQ(scenarios[i].loss.kind, LossSpec::Kind::Instantaneous);
        EXPECT_EQ(scenarios[i].seeds.size(), 5u);
    }
    EXPECT_DOUBLE_EQ(scenarios[2].loss.probability, 0.5);
    // Prolonged M: all trackers lost in frames 80 - M .. 79 of every 80.
    for (int i = 4; i <= 6; ++i) {
        const int m = 20 * (i - 3);
        LossInjector injector(scenarios[i].loss, 1);
        for (int f = 0; f < 400; ++f)
            ASSERT_EQ(injector.next_lost_mask(), f % 80 >= 80 - m ? 0x0F : 0x00) << "M=" << m << " frame " << f;
    }
    EXPECT_EQ(scenarios[7].loss.kind, LossSpec::Kind::HandGaps);
    for (int i = 0; i < 8; ++i) EXPECT_EQ(scenarios[i].placement, Placement::Perfect);
    EXPECT_EQ(scenarios[8].placement, Placement::Miscalibrated);
    EXPECT_EQ(scenarios[9].placement, Placement::Calibrated);
    EXPECT_EQ(scenarios[8].loss.kind, LossSpec::Kind::None);
}

// Two short recordings cut from the bundled sample.
std::vector<TestRecording> tiny_set()
{
    Recording sample = *replay::read_recording(replay::default_recording_path());
    std::vector<Recording> parts(2, sample);
    parts[0].frames.assign(sample.frames.begin(), sample.frames.begin() + 240);
    parts[1].frames.assign(sample.frames.begin() + 1000, sample.frames.begin() + 1200);
    return prepare_recordings(std::move(parts), {"first", "second"});
}

// Knows the truth: steps through the recordings in order, one per reset().
class Oracle final : public model::FrameModel {
public:
    explicit Oracle(const std::vector<TestRecording>& set) : set_(set) {}
    const model::BodyPose& step(const model::TrackerInput&) override
    {
        const TestRecording& r = set_[recording_];
        pose_.positions = r.truth[frame_].positions;
        pose_.global_rotations = r.truth[frame_].rotations;
        pose_.local_rotations = r.recording.frames[frame_].rotations;
        pose_.root_translation = r.recording.frames[frame_].root_position;
        ++frame_;
        return pose_;
    }
    void reset() override
    {
        recording_ = (recording_ + 1) % set_.size();
        frame_ = 0;
    }

private:
    const std::vector<TestRecording>& set_;
    std::size_t recording_ = static_cast<std::size_t>(-1), frame_ = 0;
    model::BodyPose pose_ = model::BodyPose::rest();
};

// Trackers worn askew on a user whose height is configured wrong: the
// shipped model is worse for it, and the calibration (on the same user
// standing still and then in the second pose, as reliad runs it) takes back
// most of the loss. The offsets are within the bounds drawn, and the user is accepted.
TEST(Evaluation, MiscalibratedTrackersAreWorseAndTheCalibrationTakesMostBack)
{
    for (std::uint64_t seed = 1; seed <= 50; ++seed) {
        const Miscalibration m = draw_miscalibration(seed);
        EXPECT_GE(m.height_factor, 0.9f);
        EXPECT_LE(m.height_factor, 1.1f);
        for (const RigidPose& mount : m.mounts) {
            EXPECT_GE(mount.position.norm(), 0.0099f);
            EXPECT_LE(mount.position.norm(), 0.0501f);
            const float degrees = mount.orientation.angularDistance(Eigen::Quaternionf::Identity()) * 57.2958f;
            EXPECT_GE(degrees, 9.99f);
            EXPECT_LE(degrees, 20.01f);
        }
    }
    // The captures carry a pelvis tracker too, so a 4-tracker model is calibrated, not refused.
    const Miscalibration fifth = draw_miscalibration(5);
    const Result<model::Calibration> four = model::calibrate(
        standing_capture(0.3f, fifth.mounts, 5), pivot_capture(0.3f, fifth.mounts, 5), model::InputCalibration(), {});
    ASSERT_TRUE(four) << four.error().message;
    EXPECT_EQ(four->measured_mask, kAllRoles);
    EXPECT_EQ(four->offset_mask, kAllRoles);
    // The second pose finds the hands' and the pelvis's offsets within millimetres; the head's
    // within what a person's own share of the turn in the neck, off the training set's median, moves its joint.
    constexpr int kUsers = 50;
    std::array<double, kTrackerRoleCount> mean_error_cm{};
    for (std::uint64_t seed = 1; seed <= kUsers; ++seed) {
        const Miscalibration m = draw_miscalibration(seed);
        const Result<model::PivotOffsets> found =
            model::measure_pivot_offsets(pivot_capture(0.01f * seed, m.mounts, seed), model::InputCalibration(),
                                         {0.01f * seed, Skeleton::kMeanShapeHeight});
        ASSERT_TRUE(found) << seed << ": " << found.error().message;
        for (int r = 0; r < kTrackerRoleCount; ++r) {
            const float error = (found->offsets[r] - m.mounts[r].position).norm();
            EXPECT_LT(error, r == 0 ? 0.04f : 0.006f) << "seed " << seed << ", " << kTrackerRoleNames[r];
            mean_error_cm[static_cast<std::size_t>(r)] += error * 100.0 / kUsers;
        }
    }
    std::printf(
        "second pose: each offset found within, on average, %.2f (head), %.2f, %.2f (hands), %.2f cm (pelvis)\n",
        mean_error_cm[0], mean_error_cm[1], mean_error_cm[2], mean_error_cm[3]);
    const std::vector<TestRecording> set = tiny_set();
    const ModelFactory shipped = [] {
        return std::make_unique<model::Animator>(*model::Animator::load(model::default_weights_path()));
    };
    const double placed = evaluate(shipped, set, {}, 1, 2).totals.mpjpe_cm();
    const ScenarioResult wrong = evaluate(shipped, set, {}, 1, 2, model::InputStage(), Placement::Miscalibrated);
    const ScenarioResult calibrated = evaluate(shipped, set, {}, 1, 2, model::InputStage(), Placement::Calibrated);
    EXPECT_EQ(wrong.calibrations, 0);
    EXPECT_EQ(calibrated.calibrations, 2);
    EXPECT_TRUE(calibrated.calibrations_refused.empty()) << calibrated.calibrations_refused[0];
    EXPECT_GT(wrong.totals.mpjpe_cm(), placed + 1.0);
    EXPECT_LT(calibrated.totals.mpjpe_cm() - placed, 0.7 * (wrong.totals.mpjpe_cm() - placed));
    std::printf("MPJPE placed %.2f cm, miscalibrated %.2f, calibrated %.2f\n", placed, wrong.totals.mpjpe_cm(),
                calibrated.totals.mpjpe_cm());
}

TEST(Evaluation, AnOracleScoresZeroEverywhere)
{
    const std::vector<TestRecording> set = tiny_set();
    for (const Scenario& scenario : paper_scenarios()) {
        const ScenarioResult r = evaluate([&] { return std::make_unique<Oracle>(set); }, set, scenario.loss, 1, 1);
        EXPECT_EQ(r.totals.frames(), 440) << scenario.name;
        EXPECT_NEAR(r.totals.mpjpe_cm(), 0.0, 1e-9) << scenario.name;
        EXPECT_NEAR(r.totals.mpjre_deg(), 0.0, 1e-2) << scenario.name;  // float quaternions: acos near 1
        EXPECT_NEAR(r.totals.mpjve_cm_s(), 0.0, 1e-9) << scenario.name;
        EXPECT_NEAR(r.totals.hand_cm() + r.totals.upper_body_cm() + r.totals.lower_body_cm(), 0.0, 1e-9);
        EXPECT_DOUBLE_EQ(r.totals.jitter(), r.totals.truth_jitter());
        EXPECT_DOUBLE_EQ(r.recovery_peak_jerk(), r.truth_recovery_peak_jerk());
        if (scenario.group == "prolonged") {
            EXPECT_NEAR(r.after_loss_cm(1), 0.0, 1e-9);
            EXPECT_NEAR(r.after_loss_cm(static_cast<int>(scenario.parameter)), 0.0, 1e-9);
            EXPECT_TRUE(std::isnan(r.after_loss_cm(static_cast<int>(scenario.parameter) + 1))) << "no longer loss";
            EXPECT_GT(r.recoveries, 0);
        }
    }
}

// What reliad publishes, for a model that knows the truth: at the model's
// rate every tick is a step and scores zero; at 90 Hz two ticks in three
// fall between steps and are predicted, which costs a little, never much.
TEST(Evaluation, ThePublishedStreamOfAnOracleScoresItsPredictionOnly)
{
    const std::vector<TestRecording> set = tiny_set();
    const auto oracle = [&] { return std::make_unique<Oracle>(set); };
    const PublishedResult same_rate = evaluate_published(oracle, set, {}, 1, kModelFrameRate, 1);
    EXPECT_EQ(same_rate.stepped.frames(), 440);
    EXPECT_EQ(same_rate.published.frames(), 440);
    EXPECT_NEAR(same_rate.model.mpjpe_cm(), 0.0, 1e-9);
    EXPECT_NEAR(same_rate.stepped.mpjpe_cm(), 0.0, 1e-9);
    EXPECT_NEAR(same_rate.published.mpjpe_cm(), 0.0, 1e-4);
    EXPECT_EQ(same_rate.held, 0);

    const PublishedResult headset = evaluate_published(oracle, set, {}, 1, 90.0, 1);
    EXPECT_EQ(headset.stepped.frames(), 440);
    // Each recording's ticks up to its last step: 3 ticks every 2 steps.
    EXPECT_NEAR(static_cast<double>(headset.published.frames()), 1.5 * 440, 4.0);
    EXPECT_NEAR(headset.stepped.mpjpe_cm(), 0.0, 1e-9);
    EXPECT_GT(headset.published.mpjpe_cm(), 0.01);  // extrapolated ticks are not the truth
    EXPECT_LT(headset.published.mpjpe_cm(), 1.0);   // but within a step's motion of it
    EXPECT_EQ(headset.held, 0);
}

TEST(Evaluation, TheReferencesAreWorseThanTheOracleAndThreadsDoNotChangeResults)
{
    const std::vector<TestRecording> set = tiny_set();
    const LossSpec loss{LossSpec::Kind::Prolonged, 0, 40, 80};
    const auto rest = [] { return std::make_unique<eval::RestPoseFollowingHead>(); };
    const ScenarioResult one = evaluate(rest, set, loss, 3, 1), two = evaluate(rest, set, loss, 3, 2);
    EXPECT_GT(one.totals.mpjpe_cm(), 5.0);
    EXPECT_DOUBLE_EQ(one.totals.mpjpe_cm(), two.totals.mpjpe_cm());
    EXPECT_DOUBLE_EQ(one.after_loss_cm(20), two.after_loss_cm(20));
}

TEST(Report, RendersFromATinyRun)
{
    const std::vector<TestRecording> set = tiny_set();
    EvaluationTable table;
    table.scenarios = paper_scenarios();
    table.recordings = set.size();
    table.frames = 440;
    table.command = "test";
    const std::vector<EvaluatedModel> models = {
        {"oracle", [&] { return std::make_unique<Oracle>(set); }},
        {"rest pose + head", [] { return std::make_unique<eval::RestPoseFollowingHead>(); }}};
    for (const EvaluatedModel& m : models) {
        table.models.push_back(m.name);
        table.results.emplace_back();
        for (const Scenario& s : table.scenarios) table.results.back().push_back(evaluate(m.make, set, s.loss, 1, 1));
    }
    SkeletonStrip strip;
    strip.recording = "first";
    strip.scenario = "prolonged M=40";
    strip.rows = {"ground truth", "rest pose + head"};
    eval::RestPoseFollowingHead rest;
    const std::vector<model::BodyPose> poses = stream_poses(rest, set[0], {LossSpec::Kind::Prolonged, 0, 40, 80}, 1);
    strip.poses.resize(2);
    for (int f : {30, 50, 90}) {
        strip.frames.push_back(f);
        strip.labels.push_back("frame " + std::to_string(f));
        strip.lost.push_back(f % 80 >= 40);
        strip.poses[0].push_back(set[0].truth[static_cast<std::size_t>(f)].positions);
        strip.poses[1].push_back(poses[static_cast<std::size_t>(f)].positions);
    }
    const std::filesystem::path dir =
        std::filesystem::temp_directory_path() / ("relia-report-" + std::to_string(getpid()));
    ASSERT_TRUE(write_report(table, strip, dir).ok());
    const auto read = [&](const char* name) {
        std::ifstream in(dir / name);
        return std::string(std::istreambuf_iterator<char>(in), {});
    };
    const std::string md = read("report.md");
    EXPECT_NE(md.find("| prolonged M=60 | **0.00** |"), std::string::npos) << md;
    EXPECT_NE(md.find("![skeletons](skeletons.svg)"), std::string::npos);
    for (const char* svg : {"mpjpe-vs-p.svg", "mpjpe-vs-m.svg", "error-after-loss.svg"}) {
        const std::string text = read(svg);
        EXPECT_EQ(text.rfind("<svg", 0), 0u) << svg;
        EXPECT_NE(text.find("<path d=\"M"), std::string::npos) << svg;
        EXPECT_NE(text.find("rest pose + head"), std::string::npos) << svg;
    }
    EXPECT_NE(read("skeletons.svg").find("<line"), std::string::npos);
    EXPECT_NE(format_table(table).find("prolonged M=40"), std::string::npos);
    std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace relia::eval

namespace relia::eval {
namespace {

// The last `frames` frames' MPJPE of `model` on `recording` (standard scenario).
double final_mpjpe_cm(model::FrameModel& model, const TestRecording& recording, std::size_t frames)
{
    const std::vector<model::BodyPose> poses = stream_poses(model, recording, {}, 1);
    double sum = 0;
    for (std::size_t i = poses.size() - frames; i < poses.size(); ++i)
        sum += mpjpe_cm(poses[i].positions, recording.truth[i].positions);
    return sum / static_cast<double>(frames);
}

// A run across a large hall: the bundled recording drifting 1.2 m/s to the
// side, 24 m from where it began after 20 s. With the default limit the body
// follows all the way, as in place; past a limit the samples are refused,
// counted by role and cause, and the recording is named for the report.
TEST(Evaluation, ALongRunIsFollowedAllTheWayAndRefusalsAreCounted)
{
    replay::Recording in_place = *replay::read_recording(replay::default_recording_path());
    in_place.frames.resize(1200);
    replay::Recording run = in_place;
    for (std::size_t i = 0; i < run.frames.size(); ++i)
        run.frames[i].root_position.x() += 0.02f * static_cast<float>(i);
    const std::vector<TestRecording> set = prepare_recordings({in_place, run}, {"in place", "long run"});
    const ModelFactory shipped = [] {
        return std::make_unique<model::Animator>(*model::Animator::load(model::default_weights_path()));
    };
    const ScenarioResult placed = evaluate(shipped, {set[0]}, {}, 1, 1);
    const ScenarioResult running = evaluate(shipped, {set[1]}, {}, 1, 1);
    EXPECT_EQ(running.refusals.total(), 0u);
    EXPECT_TRUE(running.refused_recordings.empty());
    EXPECT_LT(running.totals.mpjpe_cm(), 1.5 * placed.totals.mpjpe_cm() + 1.0)
        << "in place " << placed.totals.mpjpe_cm();
    // Its last second, 23 m out, as close as the same second in place (a body
    // left behind where a limit was crossed would be metres off).
    auto animator = shipped();
    const double in_place_last = final_mpjpe_cm(*animator, set[0], 60);
    const double run_last = final_mpjpe_cm(*animator, set[1], 60);
    EXPECT_LT(run_last, 1.5 * in_place_last + 2.0) << "in place " << in_place_last;
    std::printf("MPJPE in place %.2f cm, the run %.2f cm; last second %.2f and %.2f cm\n", placed.totals.mpjpe_cm(),
                running.totals.mpjpe_cm(), in_place_last, run_last);

    // The former 10 m limit: the run's samples are refused once past it.
    model::InputCalibration ten_metres;
    ten_metres.limit_all({Eigen::Vector3f::Zero(), 10.0f});
    const ScenarioResult limited = evaluate(shipped, set, {}, 1, 2, model::InputStage(ten_metres));
    const int too_far = static_cast<int>(Refusal::TooFar) - 1;
    EXPECT_GT(limited.refusals.counts[0][too_far], 500u);
    EXPECT_EQ(
        limited.refusals.counts[0][too_far] + limited.refusals.counts[1][too_far] + limited.refusals.counts[2][too_far],
        limited.refusals.total())
        << "every refusal is for distance";
    ASSERT_EQ(limited.refused_recordings.size(), 1u);
    EXPECT_EQ(limited.refused_recordings[0].rfind("long run: head ", 0), 0u) << limited.refused_recordings[0];
    EXPECT_GT(limited.totals.mpjpe_cm(), 3.0 * placed.totals.mpjpe_cm()) << "the refusals cost nothing?";

    // The report names the recording and the cause.
    EvaluationTable table;
    table.scenarios = {paper_scenarios()[0]};
    table.models = {"relia"};
    table.results = {{limited}};
    table.max_tracker_distance = 10.0f;
    const std::filesystem::path dir =
        std::filesystem::temp_directory_path() / ("relia-refusal-report-" + std::to_string(getpid()));
    ASSERT_TRUE(write_report(table, {}, dir));
    std::ifstream in(dir / "report.md");
    const std::string report(std::istreambuf_iterator<char>(in), {});
    EXPECT_NE(report.find("The input stage refused"), std::string::npos);
    EXPECT_NE(report.find("- long run: head "), std::string::npos) << report.substr(0, 2000);
    EXPECT_NE(report.find("the distance limit was 10.0 m"), std::string::npos);
    std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace relia::eval
