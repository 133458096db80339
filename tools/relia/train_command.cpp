#include "commands.hpp"

#include "relia/replay/recording.hpp"
#include "relia/train/trainer.hpp"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>

namespace relia::cli {
namespace fs = std::filesystem;

namespace {

std::vector<train::Clip> load_clips(const fs::path& dir)
{
    const std::vector<fs::path> files = replay::recording_files(dir);
    if (files.empty()) fail(dir.string() + ": no .rrec recordings (build them with `relia dataset build`)");
    std::vector<train::Clip> clips;
    for (const fs::path& f : files) {
        auto rec = replay::read_recording(f);
        if (!rec) fail(rec.error().message);
        if (std::abs(rec->frame_rate - replay::kModelFrameRate) > 1e-9)
            *rec = replay::resample(*rec, replay::kModelFrameRate);
        clips.push_back({f.filename().string(), std::move(rec->frames)});
    }
    return clips;
}

}  // namespace

void add_train_commands(CLI::App& app)
{
    auto o = std::make_shared<train::TrainOptions>();
    auto config = std::make_shared<std::string>("default");
    auto data = std::make_shared<fs::path>();
    CLI::App* cmd = app.add_subcommand("train", "train the animator network on recordings (libtorch, CPU)");
    cmd->add_option("--config", *config,
                    "network config: paper, default or tiny; or window, the windowed AvatarPoser-style baseline")
        ->capture_default_str();
    cmd->add_option("--data", *data, "folder of training recordings (e.g. DIR/train of `relia dataset build`)")
        ->required()
        ->check(CLI::ExistingDirectory);
    cmd->add_option("-o,--output", o->run_dir, "run folder: checkpoints, log.tsv; an existing run resumes")->required();
    cmd->add_option("--iterations", o->iterations, "total iterations")->capture_default_str();
    cmd->add_option("--batch", o->batch, "sequences per iteration")->capture_default_str();
    cmd->add_option("--length", o->length, "frames per sequence (L)")->capture_default_str();
    cmd->add_option("--lr", o->learning_rate, "initial learning rate")->capture_default_str();
    cmd->add_option("--halve-every", o->halve_every, "halve the learning rate every N iterations (0: iterations/6)");
    cmd->add_option("--validate-every", o->validate_every, "validation MPJPE every N iterations")
        ->capture_default_str();
    cmd->add_option("--seed", o->seed, "seed")->capture_default_str();
    cmd->add_option("--loss-p", o->instantaneous_p, "instantaneous-loss probability of the loss simulation")
        ->capture_default_str();
    cmd->add_option("--loss-p-max", o->instantaneous_p_max,
                    "draw each sequence's probability uniformly from [--loss-p, this] (0: always --loss-p)");
    cmd->callback([o, config, data] {
        std::size_t weights = 0;
        if (*config == "window") {
            o->windowed = train::WindowedConfig{};
            for (const model::TensorSpec& spec : train::windowed_layout(*o->windowed)) weights += spec.size();
        } else {
            const model::NetworkConfig* c = model::find_config(*config);
            if (!c) fail("unknown config \"" + *config + "\" (paper, default, tiny or window)");
            o->config = *c;
            for (const model::TensorSpec& spec : model::weight_layout(*c)) weights += spec.size();
        }
        o->log = [](const std::string& line) {
            std::printf("%s\n", line.c_str());
            std::fflush(stdout);
        };
        const auto clips = load_clips(*data);
        std::printf("training config %s (%zu weights) on %zu recordings from %s\n", config->c_str(), weights,
                    clips.size(), data->c_str());
        auto result = train::train(clips, *o);
        if (!result) fail(result.error().message);
        std::printf("done: %d iterations in %.0f s, final loss %.4f, validation MPJPE %.2f cm\n",
                    result->iterations_done, result->seconds, result->last.total, result->validation_mpjpe_cm);
    });

    auto run = std::make_shared<fs::path>();
    auto out = std::make_shared<fs::path>();
    CLI::App* exp = app.add_subcommand(
        "export",
        "write a training run's latest checkpoint as a weights file (.rlw; the windowed baseline: a torch archive)");
    exp->add_option("run", *run, "run folder")->required()->check(CLI::ExistingDirectory);
    exp->add_option("-o,--output", *out, "weights file")->required();
    exp->callback([run, out] {
        if (train::is_windowed_run(*run)) {
            auto network = train::load_windowed_run(*run);
            if (!network) fail(network.error().message);
            if (auto written = network->save(*out); !written) fail(written.error().message);
            std::printf("%s -> %s (windowed baseline, %zu tensors)\n", run->c_str(), out->c_str(),
                        network->parameters().size());
            return;
        }
        auto weights = train::load_run(*run);
        if (!weights) fail(weights.error().message);
        if (auto written = model::write_weights(*weights, *out); !written) fail(written.error().message);
        std::printf("%s -> %s (config %s, %zu tensors)\n", run->c_str(), out->c_str(), weights->config.name.c_str(),
                    weights->tensors.size());
    });
}

}  // namespace relia::cli
