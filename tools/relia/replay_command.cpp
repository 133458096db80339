// SPDX-License-Identifier: Apache-2.0
#include "commands.hpp"

#include "relia/eval/metrics.hpp"
#include "relia/model/animator.hpp"
#include "relia/model/body_stream.hpp"
#include "relia/model/tracker_input.hpp"
#include "relia/replay/replay_source.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <optional>

namespace relia::cli {
namespace fs = std::filesystem;
namespace rp = relia::replay;

namespace {

struct ReplayCommandOptions {
    std::string input;
    std::string loss = "none";
    std::uint64_t seed = 1;
    bool fast = false;
    bool loop = false;
    bool summary = false;
    bool pelvis = false;
    unsigned every = 6;
    double rate = rp::kModelFrameRate;
    bool animate = false;
    std::string model;                                        // empty: the shipped default
    float max_tracker_distance = kDefaultMaxTrackerDistance;  // metres from the recording's origin; 0: none
};

void print_trackers(const TrackerFrame& frame, std::int64_t start_ns, int roles)
{
    std::printf("%7llu %8.3f s", static_cast<unsigned long long>(frame.sequence),
                (frame.timestamp_ns - start_ns) * 1e-9);
    for (int r = 0; r < roles; ++r) {
        const TrackerSample& s = frame.trackers[r];
        const std::string_view role = kTrackerRoleNames[r];
        if (s.valid())
            std::printf("  %.*s (%6.3f %6.3f %6.3f)", static_cast<int>(role.size()), role.data(), s.pose.position.x(),
                        s.pose.position.y(), s.pose.position.z());
        else
            std::printf("  %.*s %-23s", static_cast<int>(role.size()), role.data(), "   -- lost --");
    }
}

void print_body(const model::BodyPose& pose, double mpjpe_cm)
{
    const Eigen::Vector3f& pelvis = pose.positions[0];
    std::printf("  | body%s pelvis (%6.3f %6.3f %6.3f) ankles y %5.3f %5.3f  MPJPE %5.1f cm",
                pose.predicted ? " (predicted)" : "", pelvis.x(), pelvis.y(), pelvis.z(), pose.positions[7].y(),
                pose.positions[8].y(), mpjpe_cm);
}

void print_errors(const char* label, const eval::ErrorTotals& totals)
{
    std::printf("# %s: %ld frames, MPJPE %.2f cm, MPJRE %.2f deg (geodesic), MPJVE %.2f cm/s\n", label, totals.frames(),
                totals.mpjpe_cm(), totals.mpjre_deg(), totals.mpjve_cm_s());
}

// Plays one recording; with an animator, adds its error against the recording to `totals`.
void play(const fs::path& file, const ReplayCommandOptions& o, const rp::LossSpec& loss, model::Animator* animator,
          eval::ErrorTotals& totals, bool print_stream)
{
    auto recording = rp::read_recording(file);
    if (!recording) fail(recording.error().message);
    std::printf("# %s: %zu frames at %g Hz (%.1f s), %s\n# licence: %s\n", recording->provenance.c_str(),
                recording->frames.size(), recording->frame_rate, recording->duration_s(), file.c_str(),
                recording->licence.c_str());
    if (std::abs(recording->frame_rate - o.rate) > 1e-9) *recording = rp::resample(*recording, o.rate);
    rp::ReplayOptions options{o.fast ? rp::Pacing::AsFastAsPossible : rp::Pacing::RealTime, o.loop, loss, o.seed,
                              o.pelvis};
    rp::ReplaySource source(std::move(*recording), options);
    const Skeleton skeleton;
    GlobalPose truth;
    eval::ErrorTotals file_totals(o.rate);
    model::InputCalibration calibration;  // reliad's input stage, with the limit asked for
    calibration.limit_all({Eigen::Vector3f::Zero(), o.max_tracker_distance});
    const model::InputStage stage(calibration);
    // reliad's step chain (model/body_stream.hpp), stepped and shown on every frame.
    const std::int64_t period_ns = std::llround(1e9 / o.rate);
    std::optional<model::BodyStream> stream;
    if (animator) stream.emplace(*animator, calibration.scale(), period_ns, period_ns);
    model::BodyFrame body;

    const int roles = o.pelvis ? kTrackerRoleCount : kTrackerRoleCount - 1;
    std::uint64_t frames = 0;
    std::uint64_t lost[kTrackerRoleCount] = {};
    std::int64_t start_ns = 0;
    TrackerFrame frame;
    RefusalCounts refused;
    totals.restart_sequence();
    for (;;) {
        const PollResult result = source.poll(frame, std::chrono::seconds(1));
        if (result == PollResult::Finished) break;
        if (result != PollResult::Frame) continue;
        if (frames == 0) start_ns = frame.timestamp_ns;
        ++frames;
        for (int r = 0; r < roles; ++r) lost[r] += !frame.trackers[r].valid();
        const bool show = print_stream && frame.sequence % o.every == 0;
        if (show) print_trackers(frame, start_ns, roles);
        if (stream) {
            stream->step(stage.apply(frame, &refused), frame.timestamp_ns);
            stream->body_at(frame.timestamp_ns, body);
            const model::BodyPose& pose = body.body;
            const LocalPose& expected = source.recording().frames[source.recording_frame(frame.sequence)];
            skeleton.forward(expected, truth);
            totals.add(pose.positions, pose.local_rotations, truth.positions, expected.rotations);
            file_totals.add(pose.positions, pose.local_rotations, truth.positions, expected.rotations);
            if (show) print_body(pose, eval::mpjpe_cm(pose.positions, truth.positions));
        }
        if (show) {
            std::printf("\n");
            std::fflush(stdout);
        }
    }
    std::printf("# %llu frames replayed; lost:", static_cast<unsigned long long>(frames));
    for (int r = 0; r < roles; ++r)
        std::printf(" %s %.1f%%", std::string(kTrackerRoleNames[r]).c_str(), frames ? 100.0 * lost[r] / frames : 0.0);
    std::printf("\n");
    if (refused.total())
        std::printf(
            "# WARNING: the input stage refused %llu samples (%s); they count as lost trackers%s\n",
            static_cast<unsigned long long>(refused.total()), refused.describe().c_str(),
            refused.counts[0][static_cast<int>(Refusal::TooFar) - 1] ? " (--max-tracker-distance 0: no limit)" : "");
    if (stream) print_errors("body error", file_totals);
}

int run_replay(const ReplayCommandOptions& o)
{
    auto loss = rp::parse_loss_spec(o.loss);
    if (!loss) {
        std::cerr << "relia: " << loss.error().message << "\n";
        return 2;
    }
    std::vector<fs::path> files;
    if (fs::is_directory(o.input)) {
        files = replay::recording_files(o.input);
        if (files.empty()) {
            std::cerr << "relia: " << o.input << ": no .rrec recordings in this folder\n";
            return 1;
        }
    } else {
        files.push_back(o.input);
    }
    std::optional<model::Animator> animator;
    if (o.animate) {
        const fs::path path = o.model.empty() ? model::default_weights_path() : fs::path(o.model);
        auto loaded = model::Animator::load(path);
        if (!loaded) {
            std::cerr << "relia: " << loaded.error().message << "\n";
            return 1;
        }
        animator.emplace(std::move(*loaded));
        std::printf("# animating with %s (config %s); error against the recording's own body\n", path.c_str(),
                    animator->config().name.c_str());
    }
    std::printf("# replay at %g Hz, %s, loss: %s (seed %llu); positions in metres, y up\n", o.rate,
                o.fast ? "as fast as possible" : "real time", rp::describe(*loss).c_str(),
                static_cast<unsigned long long>(o.seed));
    eval::ErrorTotals totals(o.rate);
    for (const fs::path& file : files)
        play(file, o, *loss, animator ? &*animator : nullptr, totals, !o.summary && files.size() == 1);
    if (animator && files.size() > 1)
        print_errors(("all " + std::to_string(files.size()) + " recordings").c_str(), totals);
    return 0;
}

}  // namespace

void add_replay_command(CLI::App& app)
{
    auto o = std::make_shared<ReplayCommandOptions>();
    CLI::App* cmd =
        app.add_subcommand("replay", "play recordings as tracker input; print the tracker stream (and the body)");
    cmd->add_option("input", o->input, "recording (.rrec) or a folder of them (played one after another)")
        ->required()
        ->check(CLI::ExistingPath);
    cmd->add_option("--loss", o->loss, "none, instantaneous:P, prolonged:M[/PERIOD] or hand-gaps")
        ->capture_default_str();
    cmd->add_option("--seed", o->seed, "seed of the loss injection")->capture_default_str();
    cmd->add_flag("--fast", o->fast, "as fast as possible instead of real time");
    cmd->add_flag("--loop", o->loop, "start again at the end (until interrupted)");
    cmd->add_flag("--summary", o->summary, "print only the summary");
    cmd->add_flag("--pelvis", o->pelvis, "4-tracker setup: add the pelvis tracker");
    cmd->add_option("--every", o->every, "print every Nth frame")->capture_default_str()->check(CLI::PositiveNumber);
    cmd->add_option("--rate", o->rate, "tracker rate, Hz (the recording is resampled)")
        ->capture_default_str()
        ->check(CLI::Range(rp::kMinFrameRate, rp::kMaxFrameRate));
    cmd->add_flag("--animate", o->animate, "run the animator on the stream and print the body and its error");
    cmd->add_option("--model", o->model, "weights file for --animate (default: the shipped model)");
    cmd->add_option("--max-tracker-distance", o->max_tracker_distance,
                    "with --animate: metres from the recording's origin beyond which a sample is refused, as "
                    "reliad refuses it; 0: no limit")
        ->check(CLI::Range(0.0f, 1000.0f))
        ->capture_default_str();
    cmd->callback([o] { finish(run_replay(*o)); });
}

}  // namespace relia::cli
