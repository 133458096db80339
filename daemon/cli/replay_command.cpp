#include "commands.hpp"

#include "relia/replay/replay_source.hpp"

#include <cstdio>
#include <cstdlib>
#include <iostream>

namespace relia::cli {
namespace rp = relia::replay;
namespace drv = relia::drivers;

namespace {

struct ReplayCommandOptions {
    std::string file;
    std::string loss = "none";
    std::uint64_t seed = 1;
    bool fast = false;
    bool loop = false;
    bool summary = false;
    bool pelvis = false;
    unsigned every = 6;
    double rate = rp::kModelFrameRate;
};

void print_frame(const drv::TrackerFrame& frame, std::int64_t start_ns, int roles)
{
    std::printf("%7llu %8.3f s", static_cast<unsigned long long>(frame.sequence),
                (frame.timestamp_ns - start_ns) * 1e-9);
    for (int r = 0; r < roles; ++r) {
        const drv::TrackerSample& s = frame.trackers[r];
        const std::string_view role = model::kTrackerRoleNames[r];
        if (s.valid())
            std::printf("  %.*s (%6.3f %6.3f %6.3f)", static_cast<int>(role.size()), role.data(), s.pose.position.x(),
                        s.pose.position.y(), s.pose.position.z());
        else
            std::printf("  %.*s %-23s", static_cast<int>(role.size()), role.data(), "   -- lost --");
    }
    std::printf("\n");
    std::fflush(stdout);
}

int run_replay(const ReplayCommandOptions& o)
{
    auto loss = rp::parse_loss_spec(o.loss);
    if (!loss) {
        std::cerr << "relia: " << loss.error().message << "\n";
        return 2;
    }
    auto recording = rp::read_recording(o.file);
    if (!recording) {
        std::cerr << "relia: " << recording.error().message << "\n";
        return 1;
    }
    std::printf("# %s: %zu frames at %g Hz (%.1f s), %s\n# licence: %s\n", recording->provenance.c_str(),
                recording->frames.size(), recording->frame_rate, recording->duration_s(), o.file.c_str(),
                recording->licence.c_str());
    if (std::abs(recording->frame_rate - o.rate) > 1e-9) *recording = rp::resample(*recording, o.rate);
    rp::ReplayOptions options;
    options.pacing = o.fast ? rp::Pacing::AsFastAsPossible : rp::Pacing::RealTime;
    options.loop = o.loop;
    options.loss = *loss;
    options.seed = o.seed;
    options.with_pelvis = o.pelvis;
    rp::ReplaySource source(std::move(*recording), options);
    std::printf("# replay at %g Hz, %s, loss: %s (seed %llu); positions in metres, y up\n", o.rate,
                o.fast ? "as fast as possible" : "real time", rp::describe(*loss).c_str(),
                static_cast<unsigned long long>(o.seed));

    const int roles = o.pelvis ? model::kTrackerRoleCount : model::kTrackerRoleCount - 1;
    std::uint64_t frames = 0;
    std::uint64_t lost[model::kTrackerRoleCount] = {};
    std::int64_t start_ns = 0;
    drv::TrackerFrame frame;
    for (;;) {
        const drv::PollResult result = source.poll(frame, std::chrono::seconds(1));
        if (result == drv::PollResult::Finished) break;
        if (result != drv::PollResult::Frame) continue;
        if (frames == 0) start_ns = frame.timestamp_ns;
        ++frames;
        for (int r = 0; r < roles; ++r) lost[r] += !frame.trackers[r].valid();
        if (!o.summary && frame.sequence % o.every == 0) print_frame(frame, start_ns, roles);
    }
    std::printf("# %llu frames replayed; lost:", static_cast<unsigned long long>(frames));
    for (int r = 0; r < roles; ++r)
        std::printf(" %s %.1f%%", std::string(model::kTrackerRoleNames[r]).c_str(),
                    frames ? 100.0 * lost[r] / frames : 0.0);
    std::printf("\n");
    return 0;
}

}  // namespace

void add_replay_command(CLI::App& app)
{
    auto o = std::make_shared<ReplayCommandOptions>();
    CLI::App* cmd = app.add_subcommand("replay", "play a recording as tracker input and print the tracker stream");
    cmd->add_option("file", o->file, "recording (.rrec)")->required()->check(CLI::ExistingFile);
    cmd->add_option("--loss", o->loss, "none, instantaneous:P, prolonged:M[/PERIOD] or hand-gaps")->capture_default_str();
    cmd->add_option("--seed", o->seed, "seed of the loss injection")->capture_default_str();
    cmd->add_flag("--fast", o->fast, "as fast as possible instead of real time");
    cmd->add_flag("--loop", o->loop, "start again at the end (until interrupted)");
    cmd->add_flag("--summary", o->summary, "print only the summary");
    cmd->add_flag("--pelvis", o->pelvis, "4-tracker setup: add the pelvis tracker");
    cmd->add_option("--every", o->every, "print every Nth frame")->capture_default_str()->check(CLI::PositiveNumber);
    cmd->add_option("--rate", o->rate, "tracker rate, Hz (the recording is resampled)")->capture_default_str();
    cmd->callback([o] {
        if (const int rc = run_replay(*o); rc != 0) std::exit(rc);
    });
}

}  // namespace relia::cli
