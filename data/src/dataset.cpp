// SPDX-License-Identifier: Apache-2.0
#include "relia/data/dataset.hpp"

#include "relia/core/file_io.hpp"
#include "relia/data/retarget.hpp"

#include <algorithm>
#include <atomic>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <spawn.h>
#include <sys/wait.h>
#include <thread>

extern char** environ;

namespace relia::data {

using replay::kModelFrameRate;
using replay::Recording;
using replay::write_recording;
namespace fs = std::filesystem;

namespace {

constexpr const char* kCompleteMarker = ".relia-unpacked";
constexpr const char* kPartialMarker = ".relia-unpacking";  // marks the work folder while tar runs
constexpr const char* kBandaiLicence =
    "CC BY-NC 4.0; Bandai Namco Research Motion dataset, (c) Bandai Namco Research Inc.";

Status run_tar(const fs::path& archive, const fs::path& into)
{
    const std::string a = archive.string(), d = into.string();
    const char* argv[] = {"tar", "-xJf", a.c_str(), "-C", d.c_str(), nullptr};
    pid_t pid = 0;
    if (posix_spawnp(&pid, "tar", nullptr, nullptr, const_cast<char* const*>(argv), environ) != 0)
        return Error{"cannot run tar to unpack " + a + " (install tar and xz-utils)"};
    int status = 0;
    waitpid(pid, &status, 0);
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
        return Error{"tar failed to unpack " + a + " into " + d + " (is xz-utils installed, is there disk space?)"};
    return Ok{};
}

}  // namespace

Status unpack_archive(const fs::path& archive, const fs::path& cache)
{
    std::error_code ec;
    if (fs::exists(cache / kCompleteMarker, ec)) return Ok{};
    if (!fs::is_regular_file(archive, ec)) return Error{archive.string() + ": no such archive"};
    // Only ever delete what this tool made and marked: a --cache typo must
    // not cost anyone a folder.
    const auto refuse_foreign = [&](const fs::path& dir, std::string_view marker) -> Status {
        if (!fs::exists(dir, ec) || fs::exists(dir / marker, ec) ||
            (fs::is_directory(dir, ec) && fs::is_empty(dir, ec)))
            return Ok{};
        return Error{dir.string() + ": exists and was not made by relia dataset build; name another --cache folder"};
    };
    const fs::path partial = cache.string() + ".partial";
    if (Status s = refuse_foreign(cache, kCompleteMarker); !s) return s;
    if (Status s = refuse_foreign(partial, kPartialMarker); !s) return s;
    fs::remove_all(partial, ec);
    fs::create_directories(partial, ec);
    if (ec) return Error{partial.string() + ": cannot create the cache folder: " + ec.message()};
    std::ofstream(partial / kPartialMarker) << archive.string() << "\n";
    if (auto status = run_tar(archive, partial); !status) return status;
    fs::rename(partial / kPartialMarker, partial / kCompleteMarker, ec);
    fs::remove(cache, ec);  // an empty folder the user named
    fs::create_directories(cache.parent_path(), ec);
    fs::rename(partial, cache, ec);
    if (ec) return Error{cache.string() + ": cannot move the unpacked archive into place: " + ec.message()};
    return Ok{};
}

Result<DatasetSummary> build_bandai_dataset(const DatasetOptions& options)
{
    if (auto status = unpack_archive(options.archive, options.cache); !status) return status.error();
    auto map = parse_joint_map(bandai_joint_map_text(), "built-in Bandai joint map");
    if (!map) return map.error();

    std::set<std::string> test_set;
    {
        std::ifstream split(options.split);
        if (!split) return Error{options.split.string() + ": cannot open the test split"};
        for (std::string line; std::getline(split, line);)
            if (!line.empty() && line[0] != '#') test_set.insert(line);
    }

    std::vector<fs::path> files;
    for (const auto& entry : fs::recursive_directory_iterator(options.cache))
        if (entry.is_regular_file() && entry.path().extension() == ".bvh") files.push_back(entry.path());
    std::sort(files.begin(), files.end());
    if (files.empty()) return Error{options.cache.string() + ": no .bvh files in the unpacked archive"};

    std::size_t matched = 0;
    for (const fs::path& f : files) matched += test_set.count(fs::relative(f, options.cache).string());
    if (matched != test_set.size())
        return Error{options.split.string() + ": " + std::to_string(test_set.size() - matched) +
                     " test files are not in the archive; is it the right archive and split?"};

    std::error_code ec;
    for (const char* part : {"train", "test"}) {
        fs::create_directories(options.output / part, ec);
        if (ec) return Error{(options.output / part).string() + ": cannot create: " + ec.message()};
    }

    struct FileResult {
        bool test = false;
        std::size_t frames = 0;
        double bone_error = 0.0;
        std::vector<RetargetReport::Check> checks;
        bool suspicious = false;
    };
    std::vector<FileResult> results(files.size());
    std::atomic<std::size_t> next{0}, done{0};
    std::mutex mutex;
    std::optional<Error> failure;
    const auto worker = [&] {
        for (std::size_t i = next++; i < files.size(); i = next++) {
            {
                std::lock_guard lock(mutex);
                if (failure) return;
            }
            const std::string relative = fs::relative(files[i], options.cache).string();
            FileResult& r = results[i];
            r.test = test_set.count(relative) != 0;
            auto motion = read_bvh(files[i]);
            auto converted =
                motion ? retarget(std::move(*motion), *map, options.frame_rate) : Result<Retargeted>(motion.error());
            Status written = converted ? Status(Ok{}) : Status(Error{relative + ": " + converted.error().message});
            if (converted) {
                converted->recording.provenance = "Bandai Namco Research Motion dataset: " + relative;
                converted->recording.licence = kBandaiLicence;
                r.frames = converted->recording.frames.size();
                r.bone_error = converted->report.mean_bone_error_deg();
                r.checks = converted->report.checks;
                r.suspicious = converted->report.suspicious();
                const fs::path out =
                    options.output / (r.test ? "test" : "train") / files[i].filename().replace_extension(".rrec");
                written = write_recording(converted->recording, out);
            }
            std::lock_guard lock(mutex);
            if (!written && !failure) failure = written.error();
            if (options.progress) options.progress(++done, files.size());
        }
    };
    std::vector<std::jthread> pool;
    for (unsigned t = 0; t < std::max(1u, options.threads); ++t) pool.emplace_back(worker);
    pool.clear();  // joins
    if (failure) return *failure;

    DatasetSummary summary;
    for (const FileResult& r : results) {
        (r.test ? summary.test_files : summary.train_files) += 1;
        (r.test ? summary.test_frames : summary.train_frames) += r.frames;
        summary.mean_bone_error_deg += r.bone_error / results.size();
    }
    // Each check over the files that measured it (checks come in a fixed order per map).
    std::map<std::string, std::pair<CheckSummary, std::vector<double>>> checks;
    std::vector<std::string> order;
    for (const FileResult& r : results)
        for (const RetargetReport::Check& c : r.checks) {
            if (c.frames == 0) continue;
            auto [it, added] = checks.try_emplace(c.what);
            if (added) order.push_back(c.what);
            CheckSummary& s = it->second.first;
            s.what = c.what;
            s.limit = c.limit;
            s.worst = std::max(s.worst, c.value);
            s.files_failed += c.failed() ? 1 : 0;
            it->second.second.push_back(c.value);
        }
    for (const std::string& what : order) {
        auto& [s, medians] = checks[what];
        std::nth_element(medians.begin(), medians.begin() + medians.size() / 2, medians.end());
        s.median = medians[medians.size() / 2];
        summary.checks.push_back(s);
    }
    for (std::size_t i = 0; i < files.size(); ++i)
        if (results[i].suspicious) summary.suspicious_files.push_back(fs::relative(files[i], options.cache).string());
    return summary;
}

}  // namespace relia::data
