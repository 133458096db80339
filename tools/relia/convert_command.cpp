#include "commands.hpp"

#include "relia/core/file_io.hpp"
#include "relia/data/amass.hpp"
#include "relia/data/dataset.hpp"
#include "relia/data/retarget.hpp"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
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
    double rate = rp::kModelFrameRate;
    bool quiet = false;
};

void convert_amass(const ConvertOptions& o)
{
    for (const fs::path& file : inputs(o.input, ".npz")) {
        auto rec = data::import_amass(file, o.rate);
        if (!rec) fail(rec.error().message);
        const fs::path out = output_for(file, o.input, o.output);
        if (auto written = rp::write_recording(*rec, out); !written) fail(written.error().message);
        std::printf("%s -> %s: %zu frames at %g Hz (%.1f s)\n", file.c_str(), out.c_str(), rec->frames.size(),
                    rec->frame_rate, rec->duration_s());
    }
}

void convert_bvh(const ConvertOptions& o)
{
    std::string map_text(data::bandai_joint_map_text());
    std::string map_name = "built-in Bandai joint map";
    if (!o.joint_map.empty()) {
        auto bytes = relia::read_file(o.joint_map);
        if (!bytes) fail(bytes.error().message);
        map_text.assign(reinterpret_cast<const char*>(bytes->data()), bytes->size());
        map_name = o.joint_map.string();
    }
    auto map = data::parse_joint_map(map_text, map_name);
    if (!map) fail(map.error().message);
    for (const fs::path& file : inputs(o.input, ".bvh")) {
        auto motion = data::read_bvh(file);
        if (!motion) fail(motion.error().message);
        auto result = data::retarget(*motion, *map, o.rate);
        if (!result) fail(file.string() + ": " + result.error().message);
        result->recording.provenance = "BVH " + file.filename().string();
        result->recording.licence = "as the source BVH file";
        const fs::path out = output_for(file, o.input, o.output);
        if (auto written = rp::write_recording(result->recording, out); !written) fail(written.error().message);
        std::printf(
            "%s -> %s: %zu frames at %g Hz (%.1f s); mean bone error %.2f deg, worst tracker orientation %.2f deg\n",
            file.c_str(), out.c_str(), result->recording.frames.size(), result->recording.frame_rate,
            result->recording.duration_s(), result->report.mean_bone_error_deg(),
            result->report.max_orientation_error_deg());
        if (!o.quiet) std::fputs(data::format_report(result->report).c_str(), stdout);
    }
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
        sub->add_option("-o,--output", options->output, "output file (or folder, for a folder input)")->required();
        sub->add_option("--rate", options->rate, "output frame rate, Hz")
            ->capture_default_str()
            ->check(CLI::Range(replay::kMinFrameRate, replay::kMaxFrameRate));
    }
    bvh->add_option("--joint-map", options->joint_map, "joint map file (default: the built-in Bandai Namco map)")
        ->check(CLI::ExistingFile);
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
        std::printf("retargeting: mean bone-direction error %.2f deg, worst head/hand orientation error %.2f deg\n",
                    summary->mean_bone_error_deg, summary->max_orientation_error_deg);
        std::printf("done in %.1f s -> %s\n", seconds, o.output.c_str());
    });
}

}  // namespace relia::cli
