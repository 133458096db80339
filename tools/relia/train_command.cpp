// SPDX-License-Identifier: Apache-2.0
#include "commands.hpp"

#include "relia/replay/recording.hpp"
#include "relia/train/trainer.hpp"

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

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

// The distributed flags: as given, else torchrun's environment variables.
struct RankFlags {
    int world_size = 0, rank = -1, processes = 0;
    std::string master;
    int timeout_s = 60;
};

// This command's own arguments (after the program), less --processes N.
std::vector<std::string> own_arguments_without_processes()
{
    std::ifstream in("/proc/self/cmdline", std::ios::binary);
    std::vector<std::string> args;
    for (std::string a; std::getline(in, a, '\0');) args.push_back(a);
    std::vector<std::string> out;
    for (std::size_t i = 1; i < args.size(); ++i) {
        if (args[i] == "--processes") {
            ++i;
            continue;
        }
        if (args[i].starts_with("--processes=")) continue;
        out.push_back(args[i]);
    }
    return out;
}

// `relia train --processes N`: this same command N times, as ranks 0..N-1 on
// this machine over loopback; the first to fail stops the others.
int launch_ranks(const RankFlags& flags, const std::vector<std::string>& args)
{
    // A free port for the store: bound, read, released (rank 0 binds it again at once).
    const int probe = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t length = sizeof address;
    bind(probe, reinterpret_cast<sockaddr*>(&address), sizeof address);
    getsockname(probe, reinterpret_cast<sockaddr*>(&address), &length);
    const int port = ntohs(address.sin_port);
    close(probe);
    std::vector<pid_t> ranks;
    for (int r = 0; r < flags.processes; ++r) {
        std::vector<std::string> argv{"/proc/self/exe"};
        for (const std::string& a : args) argv.push_back(a);
        for (const std::string& a :
             {std::string("--world-size"), std::to_string(flags.processes), std::string("--rank"), std::to_string(r),
              std::string("--master"), "127.0.0.1:" + std::to_string(port)})
            argv.push_back(a);
        std::vector<char*> c_argv;
        for (std::string& a : argv) c_argv.push_back(a.data());
        c_argv.push_back(nullptr);
        const pid_t pid = fork();
        if (pid == 0) {
            if (r > 0) std::freopen("/dev/null", "w", stdout);  // rank 0 reports
            execv("/proc/self/exe", c_argv.data());
            _exit(127);
        }
        ranks.push_back(pid);
    }
    int failure = 0;
    for (std::size_t left = ranks.size(); left > 0; --left) {
        int status = 0;
        const pid_t done = wait(&status);
        const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        if (code != 0 && failure == 0) {
            failure = code;
            for (pid_t pid : ranks)
                if (pid != done) kill(pid, SIGTERM);
        }
    }
    return failure;
}

}  // namespace

void add_train_commands(CLI::App& app)
{
    auto o = std::make_shared<train::TrainOptions>();
    auto flags = std::make_shared<RankFlags>();
    auto config = std::make_shared<std::string>("default");
    auto data = std::make_shared<fs::path>();
    auto augment = std::make_shared<std::string>("none");
    auto init = std::make_shared<fs::path>();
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
    cmd->add_option("--max-grad-norm", o->max_grad_norm,
                    "clip the gradients to this total norm each iteration, against blow-ups over long sequences (0: "
                    "no clipping)");
    cmd->add_option("--validate-every", o->validate_every, "validation MPJPE every N iterations")
        ->capture_default_str();
    cmd->add_option("--seed", o->seed, "seed")->capture_default_str();
    cmd->add_option("--loss-p", o->instantaneous_p, "instantaneous-loss probability of the loss simulation")
        ->capture_default_str();
    cmd->add_option("--loss-p-max", o->instantaneous_p_max,
                    "draw each sequence's probability uniformly from [--loss-p, this] (0: always --loss-p)");
    cmd->add_flag("--loss-returns", o->loss_returns,
                  "the prolonged treatment loses trackers for spans of 10 to min(60, L/2) frames (all, both hands or "
                  "one) and gives them back between, instead of losing all for the second half");
    cmd->add_flag("!--no-bridge", o->dropout_bridge,
                  "feed lost trackers to the network as lost, without the dropout bridge the animator runs (how the "
                  "shipped model's stages 1-5 were trained)");
    cmd->add_option("--acceleration-loss", o->acceleration_weight,
                    "weight of a loss on the joints' acceleration against the truth's, against a jerky body (0: none)")
        ->check(CLI::NonNegativeNumber);
    cmd->add_option("--floor-loss", o->floor_weight,
                    "weight of a loss on the feet: under the floor, or moving while the truth's stands (0: none)")
        ->check(CLI::NonNegativeNumber);
    cmd->add_option("--contact-loss", o->contact_weight,
                    "weight of the contact head's loss: each foot's contact against the truth's (0: no contact head)")
        ->check(CLI::NonNegativeNumber);
    cmd->add_flag("--freeze-body", o->freeze_body,
                  "train the contact head alone; the body network keeps --init's weights (needs --contact-loss)");
    cmd->add_option("--augment", *augment,
                    "augmentations drawn per sequence: none, all, or a comma-separated list of " +
                        std::string(train::Augmentation::kNames))
        ->capture_default_str();
    cmd->add_option("--init", *init, "a new run starts from these weights (.rlw of the same config), to fine-tune")
        ->check(CLI::ExistingFile);
    cmd->add_option("--world-size", flags->world_size, "ranks of a data-parallel run (default: $WORLD_SIZE, or 1)");
    cmd->add_option("--rank", flags->rank, "this process's rank, 0 to world size - 1 (default: $RANK)");
    cmd->add_option(
        "--master", flags->master,
        "HOST:PORT of rank 0, where the ranks meet (default: $MASTER_ADDR:$MASTER_PORT, or 127.0.0.1:29500)");
    cmd->add_option("--rank-timeout", flags->timeout_s, "seconds to wait for every rank to join, and for any exchange")
        ->capture_default_str();
    cmd->add_option("--processes", flags->processes, "run N ranks on this machine (one command, loopback)");
    cmd->callback([o, config, data, flags, augment, init] {
        if (flags->processes > 1) finish(launch_ranks(*flags, own_arguments_without_processes()));
        train::DistributedOptions distributed;
        if (Status s = train::options_from_environment(distributed); !s) fail(s.error().message);
        if (!flags->master.empty())
            if (Status s = train::parse_master(flags->master, distributed); !s) fail(s.error().message);
        if (flags->world_size > 0) distributed.world_size = flags->world_size;
        if (flags->rank >= 0) distributed.rank = flags->rank;
        distributed.timeout = std::chrono::seconds(flags->timeout_s);
        if (distributed.world_size > 1) o->distributed = distributed;
        Result<train::Augmentation> augmentation = train::Augmentation::parse(*augment);
        if (!augmentation) fail("--augment: " + augmentation.error().message);
        o->augmentation = *augmentation;
        if (!init->empty()) o->initial_weights = *init;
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
        std::printf("training config %s (%zu weights) on %zu recordings from %s, augmentation %s\n", config->c_str(),
                    weights, clips.size(), data->c_str(), o->augmentation.to_string().c_str());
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
