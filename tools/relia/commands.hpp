// SPDX-License-Identifier: Apache-2.0
// Subcommands of the relia tool; each registers itself on the CLI11 app.
#pragma once

#include <CLI/CLI.hpp>

#include <string>
#include <string_view>

namespace relia::cli {

// The one way a command ends: its exit status travels back through CLI11 to
// main() (as CLI::RuntimeError, which CLI11 returns without printing), so
// every destructor on the way runs; no command calls std::exit.
[[noreturn]] void finish(int status);
// "WHO: MESSAGE" on stderr, then finish(1).
[[noreturn]] void fail(const std::string& message, std::string_view who = "relia");

void add_convert_commands(CLI::App& app);   // convert amass|bvh, dataset build
void add_replay_command(CLI::App& app);     // replay
void add_train_commands(CLI::App& app);     // train, export (built with libtorch)
void add_watch_command(CLI::App& app);      // watch
void add_calibrate_command(CLI::App& app);  // calibrate
void add_eval_command(CLI::App& app);       // eval
void add_device_commands(CLI::App& app);    // devices, record-device, play-device

}  // namespace relia::cli
