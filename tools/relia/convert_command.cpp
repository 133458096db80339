// SPDX-License-Identifier: Apache-2.0
#include "commands.hpp"

#include "relia/core/file_io.hpp"
#include "relia/data/amass.hpp"
#include "relia/data/bvh_describe.hpp"
#include "relia/data/dataset.hpp"
#include "relia/data/retarget.hpp"
#include "relia/eval/placement.hpp"
#include "relia/replay/recording.hpp"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <optional>
#include <unistd.h>

namespace relia::cli {
namespace fs = std::filesystem;
namespace rp = relia::replay;

namespace {

// The files to convert: `input` itself, or every file with `extension` below it.
std::vector<fs::path> inputs(const fs::path& input, const std::string& extension)
{
    if (!fs::is_directory(input)) return {input};
    std::vector<fs::path> files;
    for (const auto& e : fs::recursive_directory_iterator(input))
        if (e.is_regular_file() && e.path().extension() == extension) files.push_back(e.path());
    std::sort(files.begin(), files.end());
    if (files.empty()) fail(input.string() + ": no " + extension + " files in this folder");
    return files;
}

// Where the recording converted from `file` goes: `output` itself for a single
// file, otherwise the same relative path below the output folder.
fs::path output_for(const fs::path& file, const fs::path& input, const fs::path& output)
{
    if (!fs::is_directory(input)) return output;
    fs::path out = output / fs::relative(file, input);
    fs::create_directories(out.parent_path());
    return out.replace_extension(".rrec");
}

struct ConvertOptions {
    fs::path input, output, joint_map;
    std::string rig;
    double rate = rp::kModelFrameRate;
    bool quiet = false;
    bool describe = false;
    int frame = 0;
};

// A folder conversion goes on past a bad file and ends with this summary.
class ConversionSummary {
public:
    void converted(const fs::path& file, bool suspicious)
    {
        ++converted_;
        if (suspicious) suspicious_.push_back(file.string());
    }
    void failed(const std::string& why)
    {
        std::fprintf(stderr, "relia: %s\n", why.c_str());
        failed_.push_back(why);
    }
    // Prints the summary for a folder; exits non-zero if any file failed.
    void finish_folder(bool folder) const
    {
        if (folder) {
            std::printf("\nsummary: %d converted, %zu failed, %zu to look at (retargeting checks or warnings)\n",
                        converted_, failed_.size(), suspicious_.size());
            for (const std::string& why : failed_) std::printf("  failed: %s\n", why.c_str());
            for (const std::string& file : suspicious_) std::printf("  look at: %s\n", file.c_str());
        }
        if (!failed_.empty()) finish(1);
    }

private:
    int converted_ = 0;
    std::vector<std::string> failed_, suspicious_;
};

// Writes `rec` to `out`; false (and the reason in the summary) when it cannot.
bool write(const rp::Recording& rec, const fs::path& out, ConversionSummary& summary)
{
    if (fs::is_directory(out)) {
        summary.failed(out.string() + ": is a folder; -o names the output file for a single input");
        return false;
    }
    if (auto written = rp::write_recording(rec, out); !written) {
        summary.failed(written.error().message);
        return false;
    }
    return true;
}

void convert_amass(const ConvertOptions& o)
{
    ConversionSummary summary;
    for (const fs::path& file : inputs(o.input, ".npz")) {
        auto rec = data::import_amass(file, o.rate);
        if (!rec) {
            summary.failed(rec.error().message);
            continue;
        }
        const fs::path out = output_for(file, o.input, o.output);
        if (!write(*rec, out, summary)) continue;
        summary.converted(file, false);
        std::printf("%s -> %s: %zu frames at %g Hz (%.1f s)\n", file.c_str(), out.c_str(), rec->frames.size(),
                    rec->frame_rate, rec->duration_s());
    }
    summary.finish_folder(fs::is_directory(o.input));
}

// The joint map the options name: a file, a built-in rig, or Bandai's.
data::JointMap load_joint_map(const ConvertOptions& o)
{
    if (!o.joint_map.empty() && !o.rig.empty()) fail("--joint-map and --rig name two maps; pass one");
    std::string text;
    std::string name;
    if (!o.joint_map.empty()) {
        auto bytes = relia::read_file(o.joint_map);
        if (!bytes) fail(bytes.error().message);
        text.assign(reinterpret_cast<const char*>(bytes->data()), bytes->size());
        name = o.joint_map.string();
    } else {
        const std::string rig = o.rig.empty() ? "bandai" : o.rig;
        const auto builtin = data::builtin_joint_map_text(rig);
        if (!builtin)
            fail("--rig " + rig + ": no such built-in map (" + std::string(data::builtin_rig_names()) +
                 "); for another skeleton write a map and pass --joint-map FILE (docs/joint-maps.md)");
        text = *builtin;
        name = "built-in " + rig + " joint map";
    }
    auto map = data::parse_joint_map(text, name);
    if (!map) fail(map.error().message);
    return std::move(map).value();
}

// Why a map may not fit this file, for the error: which map it was, and what to do.
std::string map_hint(const ConvertOptions& o)
{
    if (!o.joint_map.empty()) return "";
    const std::string rig = o.rig.empty() ? "bandai" : o.rig;
    return " (the built-in " + rig + " map" +
           (o.rig.empty() ? " is for the Bandai Namco skeleton and is the default" : "") +
           "; for other skeletons pass --rig NAME (" + std::string(data::builtin_rig_names()) +
           ") or --joint-map FILE, and see `relia convert bvh --describe FILE` and docs/joint-maps.md)";
}

void describe_bvh_file(const ConvertOptions& o)
{
    if (fs::is_directory(o.input)) fail("--describe takes one BVH file, not a folder");
    auto motion = data::read_bvh(o.input);
    if (!motion) fail(motion.error().message);
    std::optional<data::JointMap> map;
    if (!o.joint_map.empty() || !o.rig.empty()) map = load_joint_map(o);
    auto text = data::describe_bvh(*motion, o.frame, map ? &*map : nullptr);
    if (!text) fail(o.input.string() + ": " + text.error().message);
    std::fputs(text->c_str(), stdout);
}

void convert_bvh(const ConvertOptions& o)
{
    if (o.describe) return describe_bvh_file(o);
    if (o.output.empty()) fail("convert bvh: -o,--output is required (unless --describe)");
    const data::JointMap map = load_joint_map(o);
    ConversionSummary summary;
    for (const fs::path& file : inputs(o.input, ".bvh")) {
        auto motion = data::read_bvh(file);
        if (!motion) {
            summary.failed(motion.error().message);
            continue;
        }
        auto result = data::retarget(std::move(*motion), map, o.rate);
        if (!result) {
            summary.failed(file.string() + ": " + result.error().message + map_hint(o));
            continue;
        }
        result->recording.provenance = "BVH " + file.filename().string();
        result->recording.licence = "as the source BVH file";
        const fs::path out = output_for(file, o.input, o.output);
        if (!write(result->recording, out, summary)) continue;
        const data::RetargetReport& report = result->report;
        summary.converted(file, report.suspicious());
        std::printf("%s -> %s: %zu frames at %g Hz (%.1f s); mean bone error %.2f deg, %d of %zu checks failed\n",
                    file.c_str(), out.c_str(), result->recording.frames.size(), result->recording.frame_rate,
                    result->recording.duration_s(), report.mean_bone_error_deg(), report.failed_checks(),
                    report.checks.size());
        if (!o.quiet)
            std::fputs(data::format_report(report).c_str(), stdout);
        else
            for (const std::string& w : report.warnings) std::printf("  warning: %s\n", w.c_str());
    }
    summary.finish_folder(fs::is_directory(o.input));
}

// A progress bar redrawn in place on a terminal; elsewhere (logs, CI) a line
// every 10 %.
class ProgressBar {
public:
    void update(std::size_t done, std::size_t total)
    {
        constexpr int kWidth = 40;
        const int percent = static_cast<int>(100 * done / total);
        const bool tty = isatty(STDERR_FILENO);
        if (percent == last_percent_ || (!tty && percent / 10 == last_percent_ / 10 && done != total)) return;
        last_percent_ = percent;
        const int filled = kWidth * percent / 100;
        const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
        std::fprintf(stderr, "%s[%.*s%*s] %zu/%zu files, %.1f s%s", tty ? "\r" : "", filled,
                     "########################################", kWidth - filled, "", done, total, elapsed,
                     tty && done != total ? "" : "\n");
    }

private:
    std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
    int last_percent_ = -1;
};

}  // namespace

void add_convert_commands(CLI::App& app)
{
    auto options = std::make_shared<ConvertOptions>();
    CLI::App* convert = app.add_subcommand("convert", "convert motion files into Relia recordings (.rrec)");
    convert->require_subcommand(1);

    CLI::App* amass = convert->add_subcommand("amass", "AMASS .npz file or folder (z-up) -> recording(s) at 60 Hz");
    CLI::App* bvh =
        convert->add_subcommand("bvh", "BVH file or folder -> SMPL-22 recording(s), with the retargeting error");
    for (CLI::App* sub : {amass, bvh}) {
        sub->add_option("input", options->input, "file or folder")->required()->check(CLI::ExistingPath);
        CLI::Option* output =
            sub->add_option("-o,--output", options->output, "output file (or folder, for a folder input)");
        if (sub == amass) output->required();
        sub->add_option("--rate", options->rate, "output frame rate, Hz")
            ->capture_default_str()
            ->check(CLI::Range(replay::kMinFrameRate, replay::kMaxFrameRate));
    }
    bvh->add_option("--joint-map", options->joint_map, "joint map file (docs/joint-maps.md)")->check(CLI::ExistingFile);
    bvh->add_option("--rig", options->rig,
                    "built-in joint map: " + std::string(data::builtin_rig_names()) + " (default: bandai)");
    bvh->add_flag("--describe", options->describe,
                  "print the hierarchy and each joint's axes in body directions (for writing a map), convert nothing");
    bvh->add_option("--frame", options->frame, "the frame --describe reads (the actor standing, arms hanging)")
        ->capture_default_str();
    bvh->add_flag("-q,--quiet", options->quiet, "print one line per file, not the per-bone table");
    amass->callback([options] { convert_amass(*options); });
    bvh->callback([options] { convert_bvh(*options); });

    auto dataset = std::make_shared<data::DatasetOptions>();
    auto bandai = std::make_shared<fs::path>();
    CLI::App* dataset_cmd = app.add_subcommand("dataset", "build training and test sets");
    CLI::App* build = dataset_cmd->add_subcommand("build", "Bandai Namco archive -> DIR/train and DIR/test recordings");
    dataset_cmd->require_subcommand(1);
    build->add_option("--bandai", *bandai, "bandai-namco-motion.tar.xz")->required()->check(CLI::ExistingFile);
    build->add_option("-o,--output", dataset->output, "output folder")->required();
    build->add_option("--split", dataset->split, "test split (default: bandai-test-split.txt beside the archive)");
    build->add_option("--cache", dataset->cache, "where to unpack the archive (default: OUTPUT/cache)");
    build->add_option("-j,--threads", dataset->threads, "conversion threads")->capture_default_str();
    build->callback([dataset, bandai] {
        data::DatasetOptions o = *dataset;
        o.archive = *bandai;
        if (o.split.empty()) o.split = bandai->parent_path() / "bandai-test-split.txt";
        if (o.cache.empty()) o.cache = o.output / "cache";
        const auto start = std::chrono::steady_clock::now();
        auto bar = std::make_shared<ProgressBar>();
        o.progress = [bar](std::size_t done, std::size_t total) { bar->update(done, total); };
        std::fprintf(stderr, "archive %s, unpacked in %s (kept; later runs reuse it)\n", o.archive.c_str(),
                     o.cache.c_str());
        auto summary = data::build_bandai_dataset(o);
        if (!summary) fail(summary.error().message);
        const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        std::printf("train: %zu files, %zu frames (%.1f min at %g Hz)\n", summary->train_files, summary->train_frames,
                    summary->train_frames / o.frame_rate / 60.0, o.frame_rate);
        std::printf("test:  %zu files, %zu frames (%.1f min)\n", summary->test_files, summary->test_frames,
                    summary->test_frames / o.frame_rate / 60.0);
        std::printf("retargeting: mean bone-direction error %.2f deg; %zu files fail a check or warn\n",
                    summary->mean_bone_error_deg, summary->suspicious_files.size());
        for (const data::CheckSummary& c : summary->checks)
            std::printf("  %-42s median %5.1f, worst %5.1f (limit %.0f), %d files fail\n", c.what.c_str(), c.median,
                        c.worst, c.limit, c.files_failed);
        std::printf("done in %.1f s -> %s\n", seconds, o.output.c_str());
    });

    // The stance the calibration turns trackers onto, measured on a set's subjects.
    auto stance_dir = std::make_shared<fs::path>();
    CLI::App* stance = dataset_cmd->add_subcommand(
        "stance", "how a folder's subjects stand with the arms down: the joints the calibration aims for");
    stance->add_option("folder", *stance_dir, "a folder of .rrec recordings (a training set)")
        ->required()
        ->check(CLI::ExistingDirectory);
    stance->callback([stance_dir] {
        std::vector<replay::Recording> recordings;
        std::vector<std::string> names;
        for (const fs::path& file : replay::recording_files(*stance_dir)) {
            auto recording = replay::read_recording(file);
            if (!recording) fail(recording.error().message);
            recordings.push_back(std::move(*recording));
            names.push_back(file.filename().string());
        }
        const std::vector<eval::TestRecording> set = eval::prepare_recordings(std::move(recordings), std::move(names));
        const eval::StandingStance measured = eval::measure_standing_stance(set);
        std::printf(
            "%ld still frames with the arms down; each joint from SMPL's upright head and T-pose arms "
            "turned down (palms in, thumbs forward), as w, x, y, z:\n",
            measured.frames);
        for (int r = 0; r < 3 && measured.frames; ++r) {
            const Eigen::Quaternionf& q = measured.mean[r];
            std::printf("  %-10s %.4f %.4f %.4f %.4f  (%.1f deg; spread %.1f deg)\n",
                        std::string(kTrackerRoleNames[r]).c_str(), q.w(), q.x(), q.y(), q.z(),
                        Eigen::AngleAxisf(q).angle() * 180.0 / 3.14159265358979, measured.spread_deg[r]);
        }
        // The calibration's second pose: how much of a head's turn is the neck's.
        const eval::NeckShares shares = eval::measure_neck_shares(set);
        std::printf("the neck's share of the head's turn over %ld recordings (10th, 50th, 90th percentile):\n",
                    shares.recordings);
        for (const auto& [what, spread] : {std::pair{"turn left-right", shares.turn}, {"nod", shares.nod}})
            std::printf("  %-16s %.3f %.3f %.3f\n", what, spread.p10, spread.median, spread.p90);
    });
}

}  // namespace relia::cli
