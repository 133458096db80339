// SPDX-License-Identifier: Apache-2.0
// relia eval: the paper's benchmark on a folder of test recordings, for the
// given model beside the windowed baseline and two trivial references.
#include "commands.hpp"

#include "relia/eval/evaluation.hpp"
#include "relia/eval/reference_models.hpp"
#include "relia/eval/report.hpp"
#include "relia/model/animator.hpp"
#include "relia/model/procedural_body.hpp"
#include "relia/model/weights.hpp"
#ifdef RELIA_HAVE_TORCH
#include "relia/train/windowed_network.hpp"
#endif

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>

namespace relia::cli {
namespace fs = std::filesystem;
namespace {

[[noreturn]] void fail_eval(const std::string& message) { fail(message, "relia eval"); }

struct EvalOptions {
    std::string model = "default";
    fs::path data, report, baseline, held_out;
    std::string models = "relia,window,hold,rest";
    std::string scenarios = "all";
    int threads = 2;
    int every = 1;  // every Nth recording (a quick look)
    std::string weights = "fp32";
    bool compare_weights = false;
    float max_tracker_distance = kDefaultMaxTrackerDistance;
    std::string output_rates = "90";  // Hz, a list: what reliad publishes for a 90 Hz headset; 0: not evaluated
    std::string command;
};

// The readable recordings of `dir`; each unreadable one is reported and left
// out (`skipped`), so one bad file does not cost the whole run.
std::vector<eval::TestRecording> load_test_set(const fs::path& dir, int every, std::vector<std::string>& skipped)
{
    const std::vector<fs::path> files = replay::recording_files(dir);
    if (files.empty()) fail_eval(dir.string() + ": no .rrec recordings (build them with `relia dataset build`)");
    std::vector<replay::Recording> recordings;
    std::vector<std::string> names;
    for (std::size_t i = 0; i < files.size(); i += static_cast<std::size_t>(std::max(every, 1))) {
        auto rec = replay::read_recording(files[i]);
        if (!rec) {
            std::fprintf(stderr, "relia eval: skipping %s\n", rec.error().message.c_str());
            skipped.push_back(rec.error().message);
            continue;
        }
        recordings.push_back(std::move(*rec));
        names.push_back(files[i].stem().string());
    }
    if (recordings.empty())
        fail_eval(dir.string() + ": none of its " + std::to_string(files.size()) +
                  " recordings could be read (see above)");
    return eval::prepare_recordings(std::move(recordings), std::move(names));
}

std::vector<std::string> split_list(const std::string& list)
{
    std::vector<std::string> out;
    std::size_t from = 0;
    while (from <= list.size()) {
        const std::size_t comma = std::min(list.find(',', from), list.size());
        if (comma > from) out.push_back(list.substr(from, comma - from));
        from = comma + 1;
    }
    return out;
}

// --output-rate's list ("72,90,120,144"); "0" alone: none.
std::vector<double> output_rates(const std::string& list)
{
    std::vector<double> rates;
    for (const std::string& item : split_list(list)) {
        char* end = nullptr;
        const double rate = std::strtod(item.c_str(), &end);
        if (end == item.c_str() || *end != '\0' || !(rate >= 0.0 && rate <= 1000.0))
            fail_eval("--output-rate: \"" + item + "\" is not a rate in Hz (0 to 1000, e.g. 72,90,120,144)");
        if (rate > 0) rates.push_back(rate);
    }
    return rates;
}

// The paper's scenarios of the groups asked for ("hand-gaps" for "hand gaps").
std::vector<eval::Scenario> chosen_scenarios(const std::string& list)
{
    std::vector<eval::Scenario> all = eval::paper_scenarios();
    if (list == "all") return all;
    std::vector<eval::Scenario> out;
    for (std::string name : split_list(list)) {
        std::replace(name.begin(), name.end(), '-', ' ');
        const std::size_t before = out.size();
        for (const eval::Scenario& s : all)
            if (s.group == name) out.push_back(s);
        if (out.size() == before)
            fail_eval("--scenarios: unknown group \"" + name +
                      "\" (standard, instantaneous, prolonged, hand-gaps, miscalibrated)");
    }
    return out;
}

// The skeleton drawings: the second loss of a prolonged M = 40 scenario in a
// walking take (or the first long enough).
eval::SkeletonStrip make_strip(const std::vector<eval::EvaluatedModel>& models,
                               const std::vector<eval::TestRecording>& recordings)
{
    eval::SkeletonStrip strip;
    const eval::TestRecording* chosen = nullptr;
    for (const auto& r : recordings)
        if (r.truth.size() >= 180 &&
            (!chosen || (r.name.find("walk") != std::string::npos && chosen->name.find("walk") == std::string::npos)))
            chosen = &r;
    if (!chosen) return strip;
    const replay::LossSpec loss{replay::LossSpec::Kind::Prolonged, 0, 40, 80};
    strip.recording = chosen->name;
    strip.scenario = "prolonged M=40: frames 120-159 lost";
    const std::pair<int, const char*> columns[] = {{116, "before"},   {120, "lost +1"},  {130, "lost +11"},
                                                   {140, "lost +21"}, {150, "lost +31"}, {159, "lost +40"},
                                                   {164, "back +5"},  {175, "back +16"}};
    for (const auto& [frame, label] : columns) {
        strip.frames.push_back(frame);
        strip.labels.push_back(label);
        strip.lost.push_back(frame >= 120 && frame < 160);
    }
    strip.rows.push_back("ground truth");
    strip.poses.emplace_back();
    for (int f : strip.frames) strip.poses.back().push_back(chosen->truth[static_cast<std::size_t>(f)].positions);
    for (const eval::EvaluatedModel& m : models) {
        std::unique_ptr<model::FrameModel> instance = m.make();
        const std::vector<model::BodyPose> poses = eval::stream_poses(*instance, *chosen, loss, 1);
        strip.rows.push_back(m.name);
        strip.poses.emplace_back();
        for (int f : strip.frames) strip.poses.back().push_back(poses[static_cast<std::size_t>(f)].positions);
    }
    return strip;
}

// --compare-weights: the published body with half-precision weights against
// float weights, the same inputs, every chosen scenario (its first seed).
int compare_weights(const EvalOptions& o, const std::shared_ptr<model::Weights>& weights)
{
    constexpr double kMaxPositionMm = 1.0, kMaxRotationDeg = 0.1;  // within these, fp16 may be used
    const model::KernelChoice half{model::best_kernel_path(), model::WeightPrecision::Float16};
    if (half.effective_weights() != model::WeightPrecision::Float16)
        fail_eval("--compare-weights: this CPU's kernels (" + half.describe() + ") have no half-precision weights");
    std::vector<std::string> skipped;
    const std::vector<eval::TestRecording> recordings = load_test_set(o.data, o.every, skipped);
    long frames = 0;
    for (const auto& r : recordings) frames += static_cast<long>(r.truth.size());
    std::printf("%s with %s against float weights: %zu recordings, %ld frames, every joint\n", o.model.c_str(),
                half.describe().c_str(), recordings.size(), frames);
    std::printf("%-22s %14s %14s %14s %14s\n", "scenario", "max mm", "mean mm", "max deg", "mean deg");
    const auto float_model = [weights] { return std::make_unique<model::Animator>(*weights); };
    const auto half_model = [weights, half] { return std::make_unique<model::Animator>(*weights, half); };
    bool holds = true;
    for (const eval::Scenario& s : chosen_scenarios(o.scenarios)) {
        const eval::PoseDifference d =
            eval::compare_models(float_model, half_model, recordings, s.loss, s.seeds.front(), o.threads);
        std::printf("%-22s %14.4f %14.4f %14.4f %14.4f\n", s.name.c_str(), d.max_position_mm, d.mean_position_mm(),
                    d.max_rotation_deg, d.mean_rotation_deg());
        holds = holds && d.max_position_mm <= kMaxPositionMm && d.max_rotation_deg <= kMaxRotationDeg;
    }
    std::printf("%s: every joint within %.1f mm and %.1f degrees of float weights\n", holds ? "holds" : "does not hold",
                kMaxPositionMm, kMaxRotationDeg);
    return skipped.empty() ? 0 : 1;
}

int run_eval(const EvalOptions& o)
{
    const fs::path model_file = o.model == "default" ? model::default_weights_path() : fs::path(o.model);
    auto weights = model::read_weights(model_file);
    if (!weights) fail_eval(weights.error().message);
    const auto shared_weights = std::make_shared<model::Weights>(std::move(*weights));
    const int trackers = static_cast<int>(shared_weights->config.trackers);
    const model::KernelChoice kernels{model::best_kernel_path(), o.weights == "fp16" ? model::WeightPrecision::Float16
                                                                                     : model::WeightPrecision::Float32};
    if (o.compare_weights) return compare_weights(o, shared_weights);

    const std::vector<std::string> wanted = split_list(o.models);
    const auto want = [&](const char* name) { return std::find(wanted.begin(), wanted.end(), name) != wanted.end(); };
    for (const std::string& name : wanted)
        if (name != "relia" && name != "thresholds" && name != "ungrounded" && name != "bare" && name != "ik" &&
            name != "window" && name != "hold" && name != "rest")
            fail_eval("--models: unknown model \"" + name +
                      "\" (relia, thresholds, ungrounded, bare, ik, window, hold, rest)");
    if (want("thresholds") && !shared_weights->has_contact_head())
        fail_eval("--models thresholds: " + model_file.string() +
                  " has no contact head, so its grounding already plants by thresholds (evaluate \"relia\")");
    std::vector<eval::EvaluatedModel> models;
    if (want("relia"))
        models.push_back({"Relia (" + model_file.stem().string() + ")", [shared_weights, kernels] {
                              return std::make_unique<model::Animator>(*shared_weights, kernels);
                          }});
    if (want("thresholds"))
        models.push_back(
            {"Relia (" + model_file.stem().string() + "), contact by thresholds", [shared_weights, kernels] {
                 auto animator = std::make_unique<model::Animator>(*shared_weights, kernels);
                 animator->set_learned_contact(false);
                 return animator;
             }});
    if (want("ungrounded"))
        models.push_back({"Relia (" + model_file.stem().string() + "), no grounding", [shared_weights, kernels] {
                              auto animator = std::make_unique<model::Animator>(*shared_weights, kernels);
                              animator->set_grounding(false);
                              return animator;
                          }});
    if (want("bare"))
        models.push_back({"Relia (" + model_file.stem().string() + "), network alone", [shared_weights, kernels] {
                              auto animator = std::make_unique<model::Animator>(*shared_weights, kernels);
                              animator->set_corrections(false);
                              return animator;
                          }});
    if (want("ik"))
        models.push_back({"procedural IK (VRIK-style)", [] { return std::make_unique<model::ProceduralBody>(); }});
#ifdef RELIA_HAVE_TORCH
    torch::set_num_threads(1);
    const fs::path baseline_file =
        o.baseline.empty() ? model::default_weights_path().parent_path() / "window-baseline.pt" : o.baseline;
    if (!want("window")) {
    } else if (fs::exists(baseline_file)) {
        auto network = train::WindowedNetwork::load(baseline_file);
        if (!network) fail_eval(network.error().message);
        auto shared_network = std::make_shared<train::WindowedNetwork>(std::move(*network));
        models.push_back({"windowed baseline",
                          [shared_network] { return std::make_unique<train::WindowedAnimator>(*shared_network); }});
    } else {
        std::printf("no windowed baseline at %s: evaluating without it\n", baseline_file.c_str());
    }
#else
    if (!o.baseline.empty()) fail_eval("this relia was built without libtorch: it cannot run the windowed baseline");
#endif
    if (want("hold"))
        models.push_back({"hold last pose", [shared_weights, trackers, kernels] {
                              return std::make_unique<eval::HoldLastPose>(
                                  std::make_unique<model::Animator>(*shared_weights, kernels), trackers);
                          }});
    if (want("rest"))
        models.push_back({"rest pose + head", [] { return std::make_unique<eval::RestPoseFollowingHead>(); }});
    if (models.empty()) fail_eval("--models: no model to evaluate");

    const auto begin = std::chrono::steady_clock::now();
    eval::EvaluationTable table;
    table.max_tracker_distance = o.max_tracker_distance;
    model::InputCalibration calibration;  // reliad's input stage, with the limit asked for
    calibration.limit_all({Eigen::Vector3f::Zero(), o.max_tracker_distance});
    const model::InputStage stage(calibration);
    const std::vector<eval::TestRecording> recordings = load_test_set(o.data, o.every, table.skipped);
    table.scenarios = chosen_scenarios(o.scenarios);
    table.recordings = recordings.size();
    table.command = o.command;
    table.data = o.data.string();
    for (const auto& r : recordings) table.frames += static_cast<long>(r.truth.size());
    std::printf("%zu recordings, %ld frames (%.1f min at 60 Hz); %zu models x %zu scenarios\n", recordings.size(),
                table.frames, static_cast<double>(table.frames) / 3600.0, models.size(), table.scenarios.size());
    for (const eval::EvaluatedModel& m : models) {
        table.models.push_back(m.name);
        table.results.emplace_back();
        for (const eval::Scenario& s : table.scenarios) {
            eval::ScenarioResult merged;
            for (std::uint64_t seed : s.seeds)
                merged.merge(eval::evaluate(m.make, recordings, s.loss, seed, o.threads, stage, s.placement));
            table.results.back().push_back(merged);
            const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
            std::printf("  %-20s %-22s MPJPE %6.2f cm  MPJRE %6.2f deg  (%.0f s)\n", m.name.c_str(), s.name.c_str(),
                        merged.totals.mpjpe_cm(), merged.totals.mpjre_deg(), elapsed);
            if (merged.calibrations)
                std::printf("    calibrations: %ld, refused %zu%s%s\n", merged.calibrations,
                            merged.calibrations_refused.size(), merged.calibrations_refused.empty() ? "" : ", e.g. ",
                            merged.calibrations_refused.empty() ? "" : merged.calibrations_refused[0].c_str());
            std::fflush(stdout);
        }
    }
    if (!o.held_out.empty()) {
        const std::vector<eval::TestRecording> held = load_test_set(o.held_out, o.every, table.skipped);
        eval::EvaluationTable::HeldOut& h = table.held_out.emplace();
        h.data = o.held_out.string();
        h.recordings = held.size();
        for (const auto& r : held) h.frames += static_cast<long>(r.truth.size());
        std::printf("held out: %zu recordings, %ld frames (%.1f min at 60 Hz)\n", held.size(), h.frames,
                    static_cast<double>(h.frames) / 3600.0);
        for (const eval::EvaluatedModel& m : models) {
            h.results.emplace_back();
            for (const eval::Scenario& s : table.scenarios) {
                eval::ScenarioResult merged;
                for (std::uint64_t seed : s.seeds)
                    merged.merge(eval::evaluate(m.make, held, s.loss, seed, o.threads, stage, s.placement));
                h.results.back().push_back(merged);
                const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
                std::printf("  held out: %-20s %-22s MPJPE %6.2f cm  MPJRE %6.2f deg  (%.0f s)\n", m.name.c_str(),
                            s.name.c_str(), merged.totals.mpjpe_cm(), merged.totals.mpjre_deg(), elapsed);
                std::fflush(stdout);
            }
        }
    }
    if (const std::vector<double> rates = output_rates(o.output_rates); !rates.empty()) {
        eval::EvaluationTable::Published& p = table.published.emplace();
        p.model = models[0].name;
        p.rates = rates;
        for (double rate : rates) {
            std::vector<eval::PublishedResult>& at_rate = p.results.emplace_back();
            for (const eval::Scenario& s : table.scenarios) {
                eval::PublishedResult merged{rate};
                for (std::uint64_t seed : s.seeds)
                    merged.merge(eval::evaluate_published(models[0].make, recordings, s.loss, seed, rate, o.threads,
                                                          stage, s.placement));
                at_rate.push_back(merged);
                const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
                std::printf("  published at %.0f Hz: %-22s MPJPE %6.2f cm  (%.0f s)\n", rate, s.name.c_str(),
                            merged.published.mpjpe_cm(), elapsed);
                std::fflush(stdout);
            }
        }
    }
    table.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
    std::printf("%s\nevaluated in %.0f s\n", eval::format_table(table).c_str(), table.seconds);
    if (!o.report.empty()) {
        if (Status s = eval::write_report(table, make_strip(models, recordings), o.report); !s)
            fail_eval(s.error().message);
        std::printf("report: %s\n", (o.report / "report.md").c_str());
    }
    if (const eval::ScenarioResult* r = table.refusal_result(); r && r->refusals.total()) {
        std::fflush(stdout);
        std::fprintf(stderr,
                     "relia eval: WARNING: the input stage refused %llu tracker samples (%s) in %zu recording(s); "
                     "they count as lost trackers:\n",
                     static_cast<unsigned long long>(r->refusals.total()), r->refusals.describe().c_str(),
                     r->refused_recordings.size());
        for (const std::string& line : r->refused_recordings) std::fprintf(stderr, "  %s\n", line.c_str());
        std::fprintf(stderr, "  (long runs across a large hall: --max-tracker-distance 0 turns the limit off)\n");
    }
    if (!table.skipped.empty()) {
        std::fflush(stdout);
        std::fprintf(stderr, "relia eval: skipped %zu unreadable file(s); the figures leave them out\n",
                     table.skipped.size());
        return 1;
    }
    return 0;
}

}  // namespace

void add_eval_command(CLI::App& app)
{
    auto o = std::make_shared<EvalOptions>();
    CLI::App* cmd = app.add_subcommand("eval",
                                       "the paper's benchmark: standard, instantaneous, prolonged and hand-gap "
                                       "loss, against a windowed baseline and trivial references");
    cmd->add_option("model", o->model, "weights file (.rlw), or \"default\" for the shipped model")
        ->capture_default_str();
    cmd->add_option("--data", o->data, "folder of test recordings (DIR/test of `relia dataset build`)")
        ->required()
        ->check(CLI::ExistingDirectory);
    cmd->add_option("--report", o->report, "write report.md and SVG figures into this folder");
    cmd->add_option("--baseline", o->baseline, "windowed baseline (default: the shipped window-baseline.pt)");
    cmd->add_option("--threads", o->threads, "threads")->capture_default_str();
    cmd->add_option("--weights", o->weights, "the animator's weight precision: fp32, or fp16 (half the bytes)")
        ->check(CLI::IsMember({"fp32", "fp16"}))
        ->capture_default_str();
    cmd->add_flag("--compare-weights", o->compare_weights,
                  "instead of the benchmark: how far half-precision weights move the published body from float "
                  "weights (max and mean, every joint and frame)");
    cmd->add_option("--every", o->every, "only every Nth recording, for a quick look")->capture_default_str();
    cmd->add_option("--held-out", o->held_out,
                    "also evaluate on this folder of recordings kept out of training, and report the ratio")
        ->check(CLI::ExistingDirectory);
    cmd->add_option("--models", o->models,
                    "which to evaluate: relia, thresholds (the grounding plants by the network's feet, not its "
                    "contact head), ungrounded (without the grounding of the feet), bare (the network alone, no "
                    "correction), ik (procedural), window, hold, rest")
        ->capture_default_str();
    cmd->add_option("--scenarios", o->scenarios,
                    "all, or a list of standard, instantaneous, prolonged, hand-gaps, miscalibrated")
        ->capture_default_str();
    cmd->add_option("--max-tracker-distance", o->max_tracker_distance,
                    "metres from the recording's origin beyond which a tracker sample is refused, as reliad "
                    "refuses it; 0: no limit (long runs across a large hall)")
        ->check(CLI::Range(0.0f, 1000.0f))
        ->capture_default_str();
    cmd->add_option("--output-rate", o->output_rates,
                    "also evaluate what reliad publishes at these output rates (Hz, a list such as 72,90,120,144): "
                    "the first model's whole step chain, every seed, against the truth resampled to each; 0: skip")
        ->capture_default_str();
    cmd->callback([o] {
        o->command = "relia eval " + o->model + " --data " + o->data.string() +
                     (o->held_out.empty() ? "" : " --held-out " + o->held_out.string()) +
                     (o->models != "relia,window,hold,rest" ? " --models " + o->models : "") +
                     (o->scenarios != "all" ? " --scenarios " + o->scenarios : "") +
                     (o->every > 1 ? " --every " + std::to_string(o->every) : "") +
                     (o->max_tracker_distance != kDefaultMaxTrackerDistance
                          ? " --max-tracker-distance " + std::to_string(o->max_tracker_distance)
                          : "") +
                     (o->output_rates != "90" ? " --output-rate " + o->output_rates : "") +
                     (o->report.empty() ? "" : " --report " + o->report.string());
        if (const int code = run_eval(*o)) throw CLI::RuntimeError(code);
    });
}

}  // namespace relia::cli
