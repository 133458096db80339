// SPDX-License-Identifier: Apache-2.0
#include "commands.hpp"

#include <iostream>

namespace relia::cli {

void finish(int status) { throw CLI::RuntimeError(status); }

void fail(const std::string& message, std::string_view who)
{
    std::cerr << who << ": " << message << "\n";
    finish(1);
}

}  // namespace relia::cli

int main(int argc, char** argv)
{
    CLI::App app{
        "relia: full-body tracking from sparse trackers (convert, dataset, replay, eval, watch, calibrate, devices)"};
    app.require_subcommand(1);
    relia::cli::add_convert_commands(app);
    relia::cli::add_replay_command(app);
    relia::cli::add_watch_command(app);
    relia::cli::add_calibrate_command(app);
    relia::cli::add_eval_command(app);
    relia::cli::add_device_commands(app);
#ifdef RELIA_HAVE_TORCH
    relia::cli::add_train_commands(app);
#endif
    CLI11_PARSE(app, argc, argv);
    return 0;
}
