// Subcommands of the relia tool; each registers itself on the CLI11 app.
#pragma once

#include <CLI/CLI.hpp>

namespace relia::cli {

void add_convert_commands(CLI::App& app);  // convert amass|bvh, dataset build
void add_replay_command(CLI::App& app);    // replay
void add_train_commands(CLI::App& app);    // train, export (built with libtorch)
void add_watch_command(CLI::App& app);     // watch
void add_eval_command(CLI::App& app);      // eval
void add_device_commands(CLI::App& app);   // devices, record-device, play-device

}  // namespace relia::cli
