// SPDX-License-Identifier: Apache-2.0
// A child process for tests: spawned with arguments and extra environment,
// killed (SIGKILL) and reaped on destruction unless waited for.
#pragma once

#include <chrono>
#include <csignal>
#include <fcntl.h>
#include <optional>
#include <spawn.h>
#include <string>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>
#include <vector>

extern char** environ;

namespace relia::test {

class ChildProcess {
public:
    // stdout and stderr go to `log_file` when given.
    ChildProcess(std::vector<std::string> argv, std::vector<std::string> extra_env = {},
                 const std::string& log_file = {})
    {
        std::vector<char*> args;
        for (std::string& a : argv) args.push_back(a.data());
        args.push_back(nullptr);
        std::vector<std::string> env_storage;
        for (char** e = environ; *e; ++e) env_storage.emplace_back(*e);
        for (std::string& e : extra_env) env_storage.push_back(e);
        std::vector<char*> env;
        for (std::string& e : env_storage) env.push_back(e.data());
        env.push_back(nullptr);
        posix_spawn_file_actions_t actions;
        posix_spawn_file_actions_init(&actions);
        if (!log_file.empty()) {
            posix_spawn_file_actions_addopen(&actions, 1, log_file.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
            posix_spawn_file_actions_adddup2(&actions, 1, 2);
        }
        if (posix_spawn(&pid_, args[0], &actions, nullptr, args.data(), env.data()) != 0) pid_ = -1;
        posix_spawn_file_actions_destroy(&actions);
    }
    ~ChildProcess()
    {
        if (pid_ > 0) {
            kill(pid_, SIGKILL);
            waitpid(pid_, nullptr, 0);
        }
    }
    ChildProcess(const ChildProcess&) = delete;
    ChildProcess& operator=(const ChildProcess&) = delete;

    pid_t pid() const { return pid_; }
    bool started() const { return pid_ > 0; }
    void signal(int number) const { kill(pid_, number); }

    // The exit status (or 128 + signal), or nothing if still running after `timeout`.
    std::optional<int> wait(std::chrono::milliseconds timeout)
    {
        const auto give_up = std::chrono::steady_clock::now() + timeout;
        for (;;) {
            int status = 0;
            const pid_t done = waitpid(pid_, &status, WNOHANG);
            if (done == pid_) {
                pid_ = -1;
                return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
            }
            if (std::chrono::steady_clock::now() >= give_up) return std::nullopt;
            std::this_thread::sleep_for(std::chrono::milliseconds(2));
        }
    }

private:
    pid_t pid_ = -1;
};

}  // namespace relia::test
