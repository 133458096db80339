// SPDX-License-Identifier: Apache-2.0
// reliad as a real process: readers in other processes, kill -9 and restart,
// the notify protocol on a socket this test listens on, configuration errors.
#include "child_process.hpp"
#include "fake_publisher.hpp"
#include "monado_driver.hpp"
#include "osc_receiver.hpp"
#include "random_weights.hpp"
#include "relia/daemon/calibration_file.hpp"
#include "relia/drivers/runtime_devices.hpp"
#include "relia/model/calibration.hpp"
#include "relia/model/grounding.hpp"
#include "relia/model/kernels.hpp"
#include "relia/model/weights.hpp"
#include "relia/relia_client.h"
#include "solarxr_runtime.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <numbers>
#include <optional>
#include <poll.h>
#include <sstream>
#include <sys/mman.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <thread>

namespace relia::daemon {
namespace {

using namespace std::chrono_literals;
using test::ChildProcess;

class DaemonProcess : public ::testing::Test {
protected:
    void SetUp() override
    {
        const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
        name_ = "relia-proc-" + std::to_string(getpid()) + "-" +
                std::to_string(std::hash<std::string>{}(info->name()) % 100000);
        dir_ = std::filesystem::temp_directory_path() / name_;
        std::filesystem::remove_all(dir_);
        std::filesystem::create_directories(dir_);
    }
    void TearDown() override
    {
        std::filesystem::remove_all(dir_);
        unlink(relia::test::segment_path(name_).c_str());  // what a killed daemon leaves behind
    }

    std::string write_config(double rate, int slots, const std::string& loss = "none", const std::string& extra = "")
    {
        std::ostringstream text;
        text << "frame_rate = " << rate << "\nlog_level = \"debug\"\n"
             << extra << "[output]\nname = \"" << name_ << "\"\nslots = " << slots << "\n[realtime]\nenabled = false\n"
             << "[sources.replay]\ndriver = \"replay\"\nloss = \"" << loss << "\"\n"
             << "[roles.head]\nsource = \"replay\"\n[roles.left_hand]\nsource = \"replay\"\n"
             << "[roles.right_hand]\nsource = \"replay\"\n";
        write_file(config_path(), text.str());
        return config_path();
    }
    static void write_file(const std::filesystem::path& path, const std::string& text) { std::ofstream(path) << text; }
    std::string config_path() const { return (dir_ / "reliad.toml").string(); }
    std::string log_path() const { return (dir_ / "reliad.log").string(); }
    std::string log_text() const
    {
        std::ifstream in(log_path());
        return std::string(std::istreambuf_iterator<char>(in), {});
    }
    // How often `text` stands in the log.
    std::size_t log_count(const std::string& text) const
    {
        const std::string log = log_text();
        std::size_t count = 0;
        for (std::size_t at = log.find(text); at != std::string::npos; at = log.find(text, at + 1)) ++count;
        return count;
    }
    // reliad on the replay configuration with the SolarXR output on (its
    // sockets in dir_), publishing (`client` attached, `frame` its first), and
    // `runtime` connected to it after the driver's handshake. Null when it
    // did not come up.
    std::unique_ptr<ChildProcess> serve_solarxr(relia_client& client, relia_frame& frame,
                                                std::optional<relia::testing::solarxr::Runtime>& runtime)
    {
        std::ifstream in(write_config(60, 64));
        std::string text(std::istreambuf_iterator<char>(in), {});
        text += "[outputs.solarxr]\nenabled = true\nsocket_dir = \"" + dir_.string() + "\"\n";
        write_file(config_path(), text);
        auto daemon = std::make_unique<ChildProcess>(std::vector<std::string>{RELIAD_PATH, "--config", config_path()},
                                                     std::vector<std::string>{}, log_path());
        if (!attach_and_wait(client, frame)) return nullptr;
        setenv("XDG_RUNTIME_DIR", dir_.c_str(), 1);
        runtime.emplace();
        return relia::testing::solarxr::handshake(*runtime) ? std::move(daemon) : nullptr;
    }

    // reliad on the runtime's headset and controllers (the solarxr source
    // and output, its sockets in dir_; `top` keys first), once it listens on
    // SlimeVRInput; XDG_RUNTIME_DIR points the runtime's stand-ins there.
    std::unique_ptr<ChildProcess> start_on_runtime_devices(const std::string& top = "")
    {
        std::ostringstream config;
        config << top << "log_level = \"debug\"\n[output]\nname = \"" << name_ << "\"\n[realtime]\nenabled = false\n"
               << "[outputs.solarxr]\nenabled = true\nsocket_dir = \"" << dir_.string() << "\"\n"
               << "[sources.runtime]\ndriver = \"solarxr\"\n"
               << "[roles.head]\nsource = \"runtime\"\n[roles.left_hand]\nsource = \"runtime\"\n"
               << "[roles.right_hand]\nsource = \"runtime\"\n";
        write_file(config_path(), config.str());
        auto daemon = std::make_unique<ChildProcess>(std::vector<std::string>{RELIAD_PATH, "--config", config_path()},
                                                     std::vector<std::string>{}, log_path());
        setenv("XDG_RUNTIME_DIR", dir_.c_str(), 1);
        const auto until = std::chrono::steady_clock::now() + 5s;
        while (!std::filesystem::exists(dir_ / "SlimeVRInput") && std::chrono::steady_clock::now() < until)
            std::this_thread::sleep_for(5ms);
        return daemon;
    }
    // The feeder's announcement of a headset and two controllers (ids 0, 1, 2).
    static void announce_headset_and_controllers(relia::testing::solarxr::Runtime& feeder)
    {
        using relia::testing::solarxr::FeederStream;
        const FeederStream stream;
        feeder.send_bytes(stream.tracker_added(0, FeederStream::kHmd, "HMD", "WiVRn HMD"));
        feeder.send_bytes(stream.tracker_added(1, FeederStream::kLeftController, "L", "Left"));
        feeder.send_bytes(stream.tracker_added(2, FeederStream::kRightController, "R", "Right"));
    }

    // Reads until a frame arrives (true) or `timeout` passes.
    static bool wait_for_frame(relia_client& client, relia_frame& frame, std::chrono::milliseconds timeout)
    {
        const auto until = std::chrono::steady_clock::now() + timeout;
        while (std::chrono::steady_clock::now() < until) {
            if (relia_read_latest(&client, &frame) == RELIA_OK) return true;
            std::this_thread::sleep_for(1ms);
        }
        return false;
    }

    // Opens the daemon's segment and waits for its first frame (5 s for each).
    bool attach_and_wait(relia_client& client, relia_frame& frame) const
    {
        const auto until = std::chrono::steady_clock::now() + 5s;
        while (relia_open(&client, name_.c_str()) != RELIA_OK && std::chrono::steady_clock::now() < until)
            std::this_thread::sleep_for(5ms);
        return wait_for_frame(client, frame, 5s);
    }

    std::string name_;
    std::filesystem::path dir_;
};

TEST_F(DaemonProcess, SeveralReaderProcessesSeeEveryFrameIntactAndInOrder)
{
    // 500 Hz into a 4-slot ring: the writer laps slow readers all the time.
    ChildProcess daemon({RELIAD_PATH, "--config", write_config(500, 4)}, {}, log_path());
    ASSERT_TRUE(daemon.started());
    std::vector<std::unique_ptr<ChildProcess>> readers;
    std::vector<std::string> outputs;
    for (int i = 0; i < 3; ++i) {
        outputs.push_back((dir_ / ("reader" + std::to_string(i) + ".txt")).string());
        readers.push_back(std::make_unique<ChildProcess>(std::vector<std::string>{CHECK_READER_PATH, name_, "3"},
                                                         std::vector<std::string>{}, outputs.back()));
    }
    for (int i = 0; i < 3; ++i) {
        const std::optional<int> code = readers[i]->wait(20s);
        std::ifstream in(outputs[i]);
        const std::string report(std::istreambuf_iterator<char>(in), {});
        ASSERT_TRUE(code.has_value()) << "reader " << i << " hung";
        EXPECT_EQ(*code, 0) << "reader " << i << ": " << report << "\ndaemon:\n" << log_text();
        unsigned long long frames = 0, reads = 0;
        ASSERT_EQ(std::sscanf(report.c_str(), "frames %llu reads %llu", &frames, &reads), 2) << report;
        EXPECT_GT(frames, 300u) << report;  // 3 s at 500 Hz is 1500; the machine is shared
        EXPECT_GE(reads, frames);
    }
    daemon.signal(SIGTERM);
    EXPECT_EQ(daemon.wait(5s), std::optional<int>(0)) << log_text();
}

TEST_F(DaemonProcess, TheFeetStandOnTheConfiguredFloor)
{
    // The bundled recording's floor is at 0; this one is 25 cm higher, so
    // every published foot joint stands on it, with the knees bent.
    constexpr float kFloor = 0.25f;
    ChildProcess daemon({RELIAD_PATH, "--config", write_config(60, 64, "none", "floor_height = 0.25\n")}, {},
                        log_path());
    relia_client client;
    relia_frame frame;
    ASSERT_TRUE(attach_and_wait(client, frame)) << log_text();
    int frames = 0;
    std::uint64_t last = 0;
    const auto until = std::chrono::steady_clock::now() + 2s;
    while (std::chrono::steady_clock::now() < until) {
        if (relia_read_latest(&client, &frame) != RELIA_OK || frame.frame_number == last) {
            std::this_thread::sleep_for(2ms);
            continue;
        }
        last = frame.frame_number;
        ++frames;
        for (int j : {joints::kLeftAnkle, joints::kRightAnkle, joints::kLeftFoot, joints::kRightFoot})
            ASSERT_GE(frame.positions[j][1], kFloor + model::Grounding::kToeClearance - 1e-3f)
                << kJointNames[j] << " in frame " << frame.frame_number;
    }
    EXPECT_GT(frames, 30);
    relia_close(&client);
    daemon.signal(SIGTERM);
    EXPECT_EQ(daemon.wait(5s), std::optional<int>(0)) << log_text();
}

TEST_F(DaemonProcess, AReaderNoticesKillNineAndFollowsTheRestartedDaemon)
{
    const std::string config = write_config(60, 64);
    auto daemon = std::make_unique<ChildProcess>(std::vector<std::string>{RELIAD_PATH, "--config", config},
                                                 std::vector<std::string>{}, log_path());
    relia_client client;
    relia_open(&client, name_.c_str());
    relia_frame frame;
    ASSERT_TRUE(wait_for_frame(client, frame, 10s)) << log_text();
    const std::uint64_t first_epoch = client.epoch;

    daemon->signal(SIGKILL);
    const std::int64_t killed = relia_now_ns();
    int state = RELIA_OK;
    while (state == RELIA_OK && relia_now_ns() - killed < 2'000'000'000) {
        state = relia_read_latest(&client, &frame);
        std::this_thread::sleep_for(500us);
    }
    const double noticed_ms = static_cast<double>(relia_now_ns() - killed) / 1e6;
    std::printf("noticed kill -9 after %.1f ms\n", noticed_ms);
    EXPECT_EQ(state, RELIA_DEAD);
    EXPECT_LT(noticed_ms, 100.0) << "the issue's requirement: notice a dead daemon within 100 ms";
    daemon.reset();  // reaped

    // The dead daemon's segment is still there; the new one replaces it.
    ChildProcess restarted({RELIAD_PATH, "--config", config}, {}, log_path());
    ASSERT_TRUE(wait_for_frame(client, frame, 10s)) << log_text();
    EXPECT_NE(client.epoch, first_epoch);
    EXPECT_EQ(client.attaches, 2u);
    EXPECT_EQ(client.header->publisher_pid, restarted.pid());
    relia_close(&client);
}

// A datagram socket standing in for systemd's notify socket.
class NotifySocket {
public:
    explicit NotifySocket(const std::filesystem::path& path) : path_(path)
    {
        fd_ = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
        sockaddr_un address{};
        address.sun_family = AF_UNIX;
        std::strncpy(address.sun_path, path.c_str(), sizeof address.sun_path - 1);
        bind(fd_, reinterpret_cast<sockaddr*>(&address), sizeof address);
        const timeval timeout{0, 100'000};
        setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
    }
    ~NotifySocket() { close(fd_); }

    // Messages until one contains `wanted`; all of them, in order.
    std::vector<std::string> until(const std::string& wanted, std::chrono::seconds timeout)
    {
        std::vector<std::string> messages;
        const auto give_up = std::chrono::steady_clock::now() + timeout;
        char buffer[4096];
        while (std::chrono::steady_clock::now() < give_up) {
            const ssize_t n = recv(fd_, buffer, sizeof buffer, 0);
            if (n <= 0) continue;
            messages.emplace_back(buffer, static_cast<std::size_t>(n));
            if (messages.back().find(wanted) != std::string::npos) return messages;
        }
        ADD_FAILURE() << "no notify message with " << wanted;
        return messages;
    }

    // Messages with the time each arrived, until one contains `wanted`.
    std::vector<std::pair<std::chrono::steady_clock::time_point, std::string>> timed_until(const std::string& wanted,
                                                                                           std::chrono::seconds timeout)
    {
        std::vector<std::pair<std::chrono::steady_clock::time_point, std::string>> messages;
        const auto give_up = std::chrono::steady_clock::now() + timeout;
        char buffer[4096];
        while (std::chrono::steady_clock::now() < give_up) {
            const ssize_t n = recv(fd_, buffer, sizeof buffer, 0);
            if (n <= 0) continue;
            messages.emplace_back(std::chrono::steady_clock::now(), std::string(buffer, static_cast<std::size_t>(n)));
            if (messages.back().second.find(wanted) != std::string::npos) return messages;
        }
        ADD_FAILURE() << "no notify message with " << wanted;
        return messages;
    }

private:
    std::filesystem::path path_;
    int fd_ = -1;
};

// A reload that loads a large model (the paper-size network, 72 MB) keeps
// the systemd watchdog fed the whole time: the old configuration is still
// ticking while the new one loads on another thread.
TEST_F(DaemonProcess, TheWatchdogIsFedWhileALargeModelLoads)
{
    const std::filesystem::path paper = dir_ / "paper.rlw";
    ASSERT_TRUE(model::write_weights(testing::random_weights(*model::find_config("paper"), 2, 0.02f), paper));
    NotifySocket notify(dir_ / "notify.sock");
    const std::string config = write_config(60, 64);
    constexpr auto kWatchdog = std::chrono::milliseconds(100);
    ChildProcess daemon({RELIAD_PATH, "--config", config},
                        {"NOTIFY_SOCKET=" + (dir_ / "notify.sock").string(), "WATCHDOG_USEC=100000"}, log_path());
    ASSERT_FALSE(notify.until("READY=1", 10s).empty()) << log_text();

    write_config(60, 64, "none", "model = \"" + paper.string() + "\"\n");
    daemon.signal(SIGHUP);
    const auto messages = notify.timed_until("READY=1", 60s);
    ASSERT_FALSE(messages.empty());
    const auto started = messages.front().first;  // RELOADING=1
    const auto ready = messages.back().first;
    auto last_fed = started;
    std::chrono::steady_clock::duration longest{};
    for (const auto& [when, text] : messages)
        if (text.find("WATCHDOG=1") != std::string::npos) {
            longest = std::max(longest, when - last_fed);
            last_fed = when;
        }
    longest = std::max(longest, ready - last_fed);
    EXPECT_GT(ready - started, kWatchdog) << "the load was too quick to test anything";
    EXPECT_LT(longest, kWatchdog) << "the watchdog went unfed for "
                                  << std::chrono::duration_cast<std::chrono::milliseconds>(longest).count() << " ms";
    EXPECT_NE(log_text().find("reloaded the configuration"), std::string::npos) << log_text();
}

TEST_F(DaemonProcess, SpeaksTheNotifyProtocolAndReloadsOnSighup)
{
    NotifySocket notify(dir_ / "notify.sock");
    const std::string config = write_config(60, 64);
    ChildProcess daemon({RELIAD_PATH, "--config", config},
                        {"NOTIFY_SOCKET=" + (dir_ / "notify.sock").string(), "WATCHDOG_USEC=200000"}, log_path());
    const std::vector<std::string> startup = notify.until("READY=1", 10s);
    ASSERT_FALSE(startup.empty()) << log_text();
    EXPECT_NE(startup.back().find("MAINPID=" + std::to_string(daemon.pid())), std::string::npos) << startup.back();
    EXPECT_NE(startup.back().find("STATUS=60 Hz to " + relia::test::segment_path(name_)), std::string::npos)
        << startup.back();
    // The log says which kernels the animator runs on (relia/model/kernels.hpp).
    const std::string kernels =
        " (kernels: " + std::string(relia::model::kernel_path_name(relia::model::best_kernel_path())) +
        ", fp32 weights)";
    EXPECT_NE(log_text().find(kernels), std::string::npos) << log_text();
    EXPECT_FALSE(notify.until("WATCHDOG=1", 2s).empty());

    relia_client client;
    relia_open(&client, name_.c_str());
    relia_frame frame;
    ASSERT_TRUE(wait_for_frame(client, frame, 5s));
    const std::uint64_t epoch = client.epoch;

    // A broken file: the old configuration keeps running.
    write_file(config_path(), "frame_rate = 60\n[output]\nname = \"" + name_ + "\"\nbogus = 1\n");
    daemon.signal(SIGHUP);
    std::vector<std::string> reload = notify.until("READY=1", 5s);
    ASSERT_GE(reload.size(), 2u);
    EXPECT_NE(reload[reload.size() - 2].find("RELOADING=1"), std::string::npos);
    std::this_thread::sleep_for(300ms);
    EXPECT_NE(log_text().find("<3>reload failed, keeping the running configuration: " + config_path() +
                              ":4: unknown key 'output.bogus'"),
              std::string::npos)
        << log_text();
    const std::uint64_t before = frame.frame_number;
    ASSERT_TRUE(wait_for_frame(client, frame, 1s));
    EXPECT_GT(frame.frame_number, before) << "still publishing";

    // A good new configuration: applied without dropping the output.
    write_config(60, 64, "prolonged:40");
    daemon.signal(SIGHUP);
    reload = notify.until("READY=1", 5s);
    ASSERT_FALSE(reload.empty());
    std::this_thread::sleep_for(200ms);
    ASSERT_TRUE(wait_for_frame(client, frame, 1s));
    EXPECT_EQ(client.epoch, epoch);
    EXPECT_EQ(client.attaches, 1u) << "readers never noticed the reload";
    EXPECT_NE(log_text().find("<6>reloaded the configuration"), std::string::npos) << log_text();

    daemon.signal(SIGTERM);
    EXPECT_FALSE(notify.until("STOPPING=1", 5s).empty());
    EXPECT_EQ(daemon.wait(5s), std::optional<int>(0)) << log_text();
    EXPECT_FALSE(std::filesystem::exists(relia::test::segment_path(name_))) << "a clean stop removes the output";
    relia_close(&client);
}

// A model path that is a directory or a FIFO, given on SIGHUP: logged, the
// running configuration kept, the daemon alive and publishing; at start, a
// clear error and exit 1 (no abort, no hang).
TEST_F(DaemonProcess, ABadModelPathIsLoggedAndTheRunningConfigurationKept)
{
    const std::string config = write_config(60, 64);
    ChildProcess daemon({RELIAD_PATH, "--config", config}, {}, log_path());
    relia_client client;
    relia_open(&client, name_.c_str());
    relia_frame frame;
    ASSERT_TRUE(wait_for_frame(client, frame, 10s)) << log_text();

    const std::filesystem::path fifo = dir_ / "model.fifo";
    ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
    for (const std::filesystem::path& bad : {dir_, fifo}) {
        write_config(60, 64, "none", "model = \"" + bad.string() + "\"\n");
        daemon.signal(SIGHUP);
        const auto until = std::chrono::steady_clock::now() + 5s;
        while (log_text().find("reload failed, keeping the running configuration: " + bad.string()) ==
                   std::string::npos &&
               std::chrono::steady_clock::now() < until)
            std::this_thread::sleep_for(20ms);
        EXPECT_NE(log_text().find("reload failed, keeping the running configuration: " + bad.string() + ": is "),
                  std::string::npos)
            << log_text();
        const std::uint64_t before = frame.frame_number;
        std::this_thread::sleep_for(100ms);
        ASSERT_TRUE(wait_for_frame(client, frame, 1s)) << log_text();
        EXPECT_GT(frame.frame_number, before) << "still publishing after " << bad;
    }
    daemon.signal(SIGTERM);
    EXPECT_EQ(daemon.wait(5s), std::optional<int>(0)) << log_text();
    relia_close(&client);

    // At start: exit 1 with the reason.
    const std::string start_log = (dir_ / "start.log").string();
    ChildProcess start({RELIAD_PATH, "--config", config}, {}, start_log);
    EXPECT_EQ(start.wait(10s), std::optional<int>(1));
    std::ifstream in(start_log);
    const std::string text(std::istreambuf_iterator<char>(in), {});
    EXPECT_NE(text.find(fifo.string() + ": is not a regular file"), std::string::npos) << text;
}

// Reloads are seamless for readers: the heartbeat goes on while the new
// configuration starts, even when its source delivers nothing (a CAN bus
// with no trackers), so no reader ever sees RELIA_DEAD.
TEST_F(DaemonProcess, ReadersNeverSeeADeadDaemonAcrossReloads)
{
    const auto write = [&](int base_id) {
        std::ostringstream text;
        text << "[output]\nname = \"" << name_ << "\"\n[realtime]\nenabled = false\n"
             << "[sources.bus]\ndriver = \"can\"\ninterface = \"relia-none0\"\nbase_id = " << base_id << "\n"
             << "[roles.head]\nsource = \"bus\"\nsensor = 0\n";
        write_file(config_path(), text.str());
    };
    write(0x300);
    ChildProcess daemon({RELIAD_PATH, "--config", config_path()}, {}, log_path());
    relia_client client;
    relia_open(&client, name_.c_str());
    relia_frame frame;
    ASSERT_TRUE(wait_for_frame(client, frame, 10s)) << log_text();

    std::atomic<bool> done{false};
    std::atomic<long> dead{0}, reads{0};
    std::thread reader([&] {
        relia_client mine;
        relia_open(&mine, name_.c_str());
        relia_frame latest;
        while (!done) {
            dead += relia_read_latest(&mine, &latest) == RELIA_DEAD;
            ++reads;
            std::this_thread::sleep_for(200us);
        }
        relia_close(&mine);
    });
    for (int reload = 0; reload < 3; ++reload) {
        write(0x300 + 2 * 16 * (reload + 1));
        daemon.signal(SIGHUP);
        std::this_thread::sleep_for(900ms);
    }
    done = true;
    reader.join();
    EXPECT_GT(reads.load(), 1000);
    EXPECT_EQ(dead.load(), 0) << "reads that found the daemon dead during a reload\n" << log_text();
    const std::string log = log_text();
    EXPECT_NE(log.find("reloaded the configuration"), std::string::npos) << log;
    relia_close(&client);
}

// stderr on a pipe nobody reads (a closed journal, `reliad | head`): writing
// the log must not kill the daemon with SIGPIPE.
TEST_F(DaemonProcess, SurvivesAClosedStderr)
{
    const std::string config = write_config(60, 64);
    int pipe_ends[2];
    ASSERT_EQ(pipe(pipe_ends), 0);
    const pid_t pid = fork();
    if (pid == 0) {
        dup2(pipe_ends[1], 1);
        dup2(pipe_ends[1], 2);
        close(pipe_ends[0]);
        execl(RELIAD_PATH, RELIAD_PATH, "--config", config.c_str(), static_cast<char*>(nullptr));
        _exit(127);
    }
    close(pipe_ends[0]);  // nobody will ever read what reliad logs
    close(pipe_ends[1]);
    relia_client client;
    relia_open(&client, name_.c_str());
    relia_frame frame;
    EXPECT_TRUE(wait_for_frame(client, frame, 10s));
    std::this_thread::sleep_for(500ms);
    int status = 0;
    EXPECT_EQ(waitpid(pid, &status, WNOHANG), 0)
        << "reliad ended, signal " << (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
    const std::uint64_t before = frame.frame_number;
    EXPECT_TRUE(wait_for_frame(client, frame, 1s));
    EXPECT_GT(frame.frame_number, before);
    kill(pid, SIGTERM);
    waitpid(pid, &status, 0);
    relia_close(&client);
}

TEST_F(DaemonProcess, WatchShowsTheLiveStream)
{
    ChildProcess daemon({RELIAD_PATH, "--config", write_config(60, 64)}, {}, log_path());
    const std::string output = (dir_ / "watch.txt").string();
    ChildProcess watch({RELIA_PATH, "watch", "--name", name_, "--frames", "30"}, {}, output);
    EXPECT_EQ(watch.wait(20s), std::optional<int>(0));
    std::ifstream in(output);
    const std::string text(std::istreambuf_iterator<char>(in), {});
    EXPECT_NE(text.find("reliad pid " + std::to_string(daemon.pid())), std::string::npos) << text;
    EXPECT_NE(text.find("trackers:  head ok  left_hand ok  right_hand ok  pelvis -"), std::string::npos) << text;
    EXPECT_NE(text.find("left_wrist"), std::string::npos) << text;
    EXPECT_NE(text.find("source replay     connected replay: "), std::string::npos) << text;
}

// A hardware driver in the real daemon: the Hydra driver playing a recorded
// session (tests/fixtures/hydra-session.rdev, 0.5 s) feeds both hands.
TEST_F(DaemonProcess, AHardwareSourceFeedsTheHandsAndGoesLostAtItsEnd)
{
    write_config(60, 64);
    std::ofstream(config_path(), std::ios::app)
        << "[sources.hydra]\ndriver = \"hydra\"\nrecording = \"" << RELIA_FIXTURES "/hydra-session.rdev\"\n"
        << "base_position = [0.0, 0.8, 0.3]\n";
    // The hands move from the replay to the Hydra: rewrite their roles.
    std::string text;
    {
        std::ifstream in(config_path());
        text.assign(std::istreambuf_iterator<char>(in), {});
    }
    for (const char* role : {"left_hand", "right_hand"}) {
        const std::string from = std::string("[roles.") + role + "]\nsource = \"replay\"\n";
        text.replace(text.find(from), from.size(), "");
    }
    text += "[roles.left_hand]\nsource = \"hydra\"\nsensor = 0\n[roles.right_hand]\nsource = \"hydra\"\nsensor = 1\n";
    write_file(config_path(), text);

    ChildProcess daemon({RELIAD_PATH, "--config", config_path()}, {}, log_path());
    relia_client client{};
    const auto until = std::chrono::steady_clock::now() + 10s;
    while (relia_open(&client, name_.c_str()) != RELIA_OK && std::chrono::steady_clock::now() < until)
        std::this_thread::sleep_for(10ms);
    int with_hands = 0, hands_lost_after = 0, frames = 0, head_missed = 0;
    relia_frame frame{};
    std::uint64_t last = 0;
    while (std::chrono::steady_clock::now() < until && hands_lost_after < 30) {
        if (!wait_for_frame(client, frame, 1s) || frame.frame_number == last) continue;
        last = frame.frame_number;
        ++frames;
        const bool hands = (frame.validity_mask & 0b110) == 0b110;
        if (hands) {
            ++with_hands;
            EXPECT_GT(frame.trackers[1].position[1], 0.9f);  // 0.3 m above a base at 0.8 m
        } else if (with_hands > 0) {
            ++hands_lost_after;
        }
        // The head stays on the replay (once both sources have delivered).
        if (frames > 10 && !(frame.validity_mask & 1u)) ++head_missed;
    }
    // The replay and the loop both run at 60 Hz on their own clocks; a head
    // sample stays good for its window, so a tick that comes a moment before
    // the next sample never loses the head.
    EXPECT_EQ(head_missed, 0) << "of " << frames << " frames";
    relia_source_status hydra{};
    ASSERT_EQ(relia_read_source(&client, 0, &hydra), RELIA_OK);  // sources in table order: hydra, replay
    EXPECT_STREQ(hydra.name, "hydra");
    EXPECT_EQ(hydra.state, RELIA_SOURCE_FINISHED);
    EXPECT_STREQ(hydra.message, "the recorded session ended");
    relia_source_status none{};
    EXPECT_EQ(relia_read_source(&client, 2, &none), RELIA_NO_FRAME);
    relia_close(&client);
    EXPECT_GT(with_hands, 15);  // 0.5 s at 60 Hz, less start-up
    EXPECT_EQ(hands_lost_after, 30);
    EXPECT_FALSE(daemon.wait(10ms).has_value()) << "the daemon keeps running";
    const std::string log = log_text();
    EXPECT_NE(log.find("hydra: connected: Razer Hydra at recording hydra-session.rdev: streaming"), std::string::npos)
        << log;
    EXPECT_NE(log.find("hydra: finished: the recorded session ended"), std::string::npos) << log;
}

TEST_F(DaemonProcess, BadConfigurationStopsWithTheDocumentedError)
{
    write_file(config_path(), "[output]\nname = \"x\"\nmode = \"0777\"\n");
    ChildProcess check({RELIAD_PATH, "--config", config_path()}, {}, log_path());
    EXPECT_EQ(check.wait(10s), std::optional<int>(1));
    EXPECT_NE(
        log_text().find("<3>configuration: " + config_path() + ":3: 'output.mode' must let only the daemon write"),
        std::string::npos)
        << log_text();

    ChildProcess example({RELIAD_PATH, "--check", "--config", RELIA_EXAMPLE_CONFIG}, {}, log_path());
    EXPECT_EQ(example.wait(10s), std::optional<int>(0)) << log_text();
    EXPECT_NE(log_text().find("configuration is valid"), std::string::npos);
}

// reliad as configured by a user: the body goes out over VMC and VRChat OSC
// to real receivers while it is published, and a reload removes an output.
// `--check` says what the environment cannot give, as the system service
// would meet it (no XDG_RUNTIME_DIR): the example starts there; SolarXR
// without a socket folder, a missing group or a socket path too long for
// AF_UNIX are each named.
TEST_F(DaemonProcess, CheckSaysWhatTheEnvironmentCannotGive)
{
    constexpr const char* kMinimalConfig = "[sources.replay]\ndriver = \"replay\"\n[roles.head]\nsource = \"replay\"\n";
    const auto check = [&](const std::string& config_text) {
        write_file(config_path(), config_text);
        std::filesystem::remove(log_path());
        ChildProcess checking(
            {"/usr/bin/env", "-u", "XDG_RUNTIME_DIR", RELIAD_PATH, "--check", "--config", config_path()}, {},
            log_path());
        return checking.wait(10s);
    };
    std::ifstream in(RELIA_EXAMPLE_CONFIG);
    const std::string example(std::istreambuf_iterator<char>(in), {});
    EXPECT_EQ(check(example), std::optional<int>(0)) << log_text();
    EXPECT_NE(log_text().find("configuration is valid"), std::string::npos) << log_text();

    std::string solarxr = example;
    solarxr.replace(solarxr.find("[outputs.solarxr]\nenabled = false"), 33, "[outputs.solarxr]\nenabled = true");
    EXPECT_EQ(check(solarxr), std::optional<int>(1));
    EXPECT_NE(log_text().find("valid, but cannot start here"), std::string::npos) << log_text();
    EXPECT_NE(log_text().find("XDG_RUNTIME_DIR is not set"), std::string::npos) << log_text();

    EXPECT_EQ(check(std::string(kMinimalConfig) + "[output]\ngroup = \"no-such-group-relia\"\n"),
              std::optional<int>(1));
    EXPECT_NE(log_text().find("output.group 'no-such-group-relia': no such group"), std::string::npos) << log_text();

    const std::string deep = "/tmp/" + std::string(120, 'd');
    EXPECT_EQ(check(std::string(kMinimalConfig) + "[outputs.solarxr]\nenabled = true\nsocket_dir = \"" + deep + "\"\n"),
              std::optional<int>(1));
    EXPECT_NE(log_text().find("too long for a socket path"), std::string::npos) << log_text();
    // A folder that is not there: refused here, not by a failed bind at start-up.
    EXPECT_EQ(check(std::string(kMinimalConfig) + "[outputs.solarxr]\nenabled = true\nsocket_dir = \"" +
                    (dir_ / "none").string() + "\"\n"),
              std::optional<int>(1));
    EXPECT_NE(log_text().find((dir_ / "none").string() + " does not exist"), std::string::npos) << log_text();
}

TEST_F(DaemonProcess, SendsTheBodyOverOscAndAReloadRemovesAnOutput)
{
    relia::testing::OscReceiver vmc, vrchat;
    std::ifstream in(write_config(60, 64));
    const std::string base(std::istreambuf_iterator<char>(in), {});
    const auto outputs = [&](bool with_vrchat) {
        std::string text = base;
        text += "[outputs.vmc]\nenabled = true\nport = " + std::to_string(vmc.port()) + "\n";
        if (with_vrchat) text += "[outputs.vrchat]\nenabled = true\nport = " + std::to_string(vrchat.port()) + "\n";
        return text;
    };
    const std::string config_text = outputs(true);
    write_file(config_path(), config_text);
    ChildProcess daemon({RELIAD_PATH, "--config", config_path()}, {}, log_path());
    relia_client client;
    relia_frame frame;
    ASSERT_TRUE(attach_and_wait(client, frame)) << log_text();

    // The hips VMC sends are a published frame's pelvis, z flipped.
    std::vector<std::array<float, 3>> roots;
    for (int i = 0;
         i < 500 && (vmc.count("/VMC/Ext/Bone/Pos Hips") < 30 || vrchat.count("/tracking/trackers/1/position") < 30);
         ++i) {
        vmc.wait_for("/VMC/Ext/Bone/Pos Hips", vmc.count("/VMC/Ext/Bone/Pos Hips") + 1, 2ms);
        vrchat.wait_for("/tracking/trackers/1/position", vrchat.count("/tracking/trackers/1/position") + 1, 2ms);
        if (relia_read_latest(&client, &frame) == RELIA_OK)
            roots.push_back({frame.root_translation[0], frame.root_translation[1], frame.root_translation[2]});
    }
    ASSERT_GE(vmc.count("/VMC/Ext/Bone/Pos Hips"), 30u) << log_text();
    ASSERT_GE(vrchat.count("/tracking/trackers/1/position"), 30u) << log_text();
    const auto& hips = vmc.floats("/VMC/Ext/Bone/Pos Hips");
    bool matched = false;
    for (const auto& r : roots) matched = matched || (r[0] == hips[0] && r[1] == hips[1] && -r[2] == hips[2]);
    EXPECT_TRUE(matched) << "hips " << hips[0] << " " << hips[1] << " " << hips[2];

    // Each output's state is in the segment (ABI 1.2) for consumers and relia watch.
    const auto output_named = [&](const std::string& name) -> std::optional<relia_source_status> {
        relia_source_status status;
        for (std::uint32_t i = 0; relia_read_output(&client, i, &status) == RELIA_OK; ++i)
            if (status.name == name) return status;
        return std::nullopt;
    };
    const auto outputs_seen = std::chrono::steady_clock::now() + 2s;
    while (!output_named("vrchat") && std::chrono::steady_clock::now() < outputs_seen)
        std::this_thread::sleep_for(10ms);
    ASSERT_TRUE(output_named("vmc"));
    ASSERT_TRUE(output_named("vrchat"));
    EXPECT_EQ(output_named("vmc")->state, RELIA_SOURCE_CONNECTED);
    EXPECT_NE(std::string(output_named("vmc")->message).find(" sent, "), std::string::npos)
        << output_named("vmc")->message;
    const std::string watch_log = (dir_ / "watch.txt").string();
    ChildProcess watch({RELIA_PATH, "watch", "--name", name_, "--frames", "5"}, {}, watch_log);
    ASSERT_EQ(watch.wait(10s), std::optional<int>(0));
    std::ifstream watched(watch_log);
    const std::string screen(std::istreambuf_iterator<char>(watched), {});
    EXPECT_NE(screen.find("output vmc       sending"), std::string::npos) << screen;
    EXPECT_NE(screen.find("output vrchat    sending   vrchat to 127.0.0.1:"), std::string::npos) << screen;

    // Reload without the VRChat output: it stops, VMC goes on.
    write_file(config_path(), outputs(false));
    kill(daemon.pid(), SIGHUP);
    const auto reloaded = std::chrono::steady_clock::now() + 5s;
    while (log_text().find("reloaded") == std::string::npos && std::chrono::steady_clock::now() < reloaded)
        std::this_thread::sleep_for(10ms);
    ASSERT_NE(log_text().find("reloaded"), std::string::npos) << log_text();
    vrchat.wait_for("/tracking/trackers/1/position", 1000000, 200ms);  // drain what was in flight
    const std::size_t before = vrchat.count("/tracking/trackers/1/position");
    const std::size_t vmc_before = vmc.count("/VMC/Ext/Bone/Pos Hips");
    EXPECT_TRUE(vmc.wait_for("/VMC/Ext/Bone/Pos Hips", vmc_before + 20));
    EXPECT_EQ(vrchat.count("/tracking/trackers/1/position"), before);
    const auto dropped = std::chrono::steady_clock::now() + 2s;
    while (output_named("vrchat") && std::chrono::steady_clock::now() < dropped) std::this_thread::sleep_for(10ms);
    EXPECT_FALSE(output_named("vrchat"));
    EXPECT_TRUE(output_named("vmc"));
    relia_close(&client);
}

// reliad serving an OpenXR runtime's solarxr driver: the handshake, then a
// stream whose hips are a published frame's pelvis.
TEST_F(DaemonProcess, ServesAnOpenXrRuntimeOverSolarxr)
{
    // The driver's handshake, then what it reads: one DataFeedUpdate (and the
    // settings), then a stream whose hips are published frames' pelvis.
    namespace sx = relia::testing::solarxr;
    relia_client client;
    relia_frame frame;
    std::optional<sx::Runtime> runtime;
    const auto daemon = serve_solarxr(client, frame, runtime);
    ASSERT_TRUE(daemon) << log_text();
    std::vector<std::array<float, 3>> pelvis;
    std::optional<Eigen::Vector3f> hips;
    for (int received = 0; received < 30; ++received) {
        auto message = runtime->receive();
        ASSERT_TRUE(message) << log_text();
        while (relia_read_latest(&client, &frame) == RELIA_OK &&
               (pelvis.empty() || pelvis.back()[0] != frame.positions[0][0]))
            pelvis.push_back({frame.positions[0][0], frame.positions[0][1], frame.positions[0][2]});
        if (const auto* update = sx::update_of(sx::verified(*message)))
            hips = sx::vec(sx::bone(update, sx::BodyPart::HIP)->head_position_g());
    }
    ASSERT_TRUE(hips);
    bool matched = false;
    for (const auto& p : pelvis) matched = matched || Eigen::Vector3f(p[0], p[1], p[2]) == *hips;
    EXPECT_TRUE(matched) << hips->transpose();
    EXPECT_NE(log_text().find("solarxr: a client connected on SlimeVRRpc"), std::string::npos) << log_text();
    relia_close(&client);
}

// A reload with the SolarXR output on keeps the running server: the runtime
// (which connects once a session) stays connected and streaming, and the
// server never takes its own socket for SlimeVR Server's.
TEST_F(DaemonProcess, AReloadKeepsTheSolarxrServerAndItsRuntime)
{
    namespace sx = relia::testing::solarxr;
    relia_client client;
    relia_frame frame;
    std::optional<sx::Runtime> runtime;
    const auto daemon = serve_solarxr(client, frame, runtime);
    ASSERT_TRUE(daemon) << log_text();
    for (std::size_t reload = 0; reload < 2; ++reload) {
        daemon->signal(SIGHUP);
        const auto until = std::chrono::steady_clock::now() + 5s;
        while (log_count("<6>reloaded the configuration") == reload && log_count("reload failed") == 0 &&
               std::chrono::steady_clock::now() < until)
            std::this_thread::sleep_for(10ms);
    }
    const std::string log = log_text();
    EXPECT_EQ(log.find("reload failed"), std::string::npos) << log;
    EXPECT_NE(log.find("<6>reloaded the configuration"), std::string::npos) << log;
    // The same connection goes on receiving the body after both reloads.
    int updates = 0;
    for (int received = 0; received < 30 && updates < 20; ++received)  // the handshake's settings may be queued first
        if (const auto message = runtime->receive(); message && sx::update_of(sx::verified(*message))) ++updates;
    EXPECT_EQ(updates, 20) << log_text();
    // One connection in all (no probe of its own socket), and it is the runtime.
    EXPECT_EQ(log_count("a client connected on SlimeVRRpc"), 1u) << log;
    relia_close(&client);
}

// A Monado/WiVRn user with no other hardware and no offsets configured: the
// runtime's headset and controllers come in on SlimeVRInput as the driver's
// feeder writes them (OpenXR view and grip poses), the body goes back out on
// SlimeVRRpc and is read with the driver's own parser (Monado's protocol.c).
// The user stands facing -z, turns to face +x, turns round, then faces -z
// again and raises the hands.
TEST_F(DaemonProcess, TheRuntimesHeadsetAndControllersDriveTheBodyItGetsBack)
{
    namespace sx = relia::testing::solarxr;
    namespace monado = relia::testing::monado;
    const auto daemon = start_on_runtime_devices();
    // The runtime session starts: the body socket first (the driver's own checks of the reply), then the feeder.
    sx::Runtime runtime;
    ASSERT_TRUE(runtime.connected()) << log_text();
    runtime.send_bytes(sx::kHandshake);
    const auto first = runtime.receive();
    ASSERT_TRUE(first && monado::accepted_as_handshake_reply(*first)) << log_text();
    sx::Runtime feeder("SlimeVRInput");
    ASSERT_TRUE(feeder.connected());
    announce_headset_and_controllers(feeder);
    const sx::FeederStream stream;

    struct Stance {
        const char* name;
        float yaw;          // of the headset's view, about +y: 0 looks along -z (OpenXR's forward)
        bool hands_raised;  // else hanging at the sides
    };
    constexpr float kPi = std::numbers::pi_v<float>;
    const Eigen::Vector3f feet(0.2f, 0.0f, -0.5f);  // where the user stands
    // OpenXR's poses of a 1.63 m user: the eyes 1.52 m up; the controllers held palms in, thumbs forward
    // (the grip pose's identity, facing -z), the wrists at the hips or straight up (the arms turned
    // half a turn: thumbs back); each grip 8 cm down the hand from its wrist and 2.5 cm to the palm side.
    const auto poses = [&](const Stance& stance, std::array<relia::RigidPose, 3>& out) {
        const Eigen::Quaternionf heading(Eigen::AngleAxisf(stance.yaw, Eigen::Vector3f::UnitY()));
        const Eigen::Vector3f forward = heading * Eigen::Vector3f(0, 0, -1), right = heading * Eigen::Vector3f::UnitX();
        out[0] = {feet + Eigen::Vector3f(0, 1.52f, 0), heading};
        const Eigen::Quaternionf arm_turn(Eigen::AngleAxisf(stance.hands_raised ? kPi : 0.0f, right));
        const Eigen::Vector3f along_arm(0, stance.hands_raised ? 1.0f : -1.0f, 0);
        for (int hand = 1; hand <= 2; ++hand) {
            const Eigen::Vector3f outward = hand == 1 ? -right : right, inward = -outward;
            const Eigen::Vector3f wrist =
                feet + Eigen::Vector3f(0, stance.hands_raised ? 1.85f : 0.9f, 0) + 0.2f * outward - 0.03f * forward;
            out[hand] = {wrist + 0.08f * along_arm + 0.025f * inward, arm_turn * heading};
        }
    };
    relia_client client;
    relia_frame frame{};
    std::array<relia::RigidPose, 3> from, to;
    poses({"", 0.0f, false}, from);
    for (const Stance& stance : {Stance{"facing -z", 0.0f, false}, Stance{"facing +x", -kPi / 2, false},
                                 Stance{"turned round", -kPi, false}, Stance{"hands raised", -2 * kPi, true}}) {
        SCOPED_TRACE(stance.name);
        poses(stance, to);
        std::optional<monado::BoneTable> body;
        std::uint32_t validity = 0;
        // Half a second to turn (or raise the hands), a second to settle, then what comes back.
        for (int tick = 0; tick < 90 || (!body && tick < 300); ++tick) {
            const float t = std::min(1.0f, tick / 30.0f);
            for (int device = 0; device < 3; ++device) {
                const relia::RigidPose pose{from[device].position + t * (to[device].position - from[device].position),
                                            from[device].orientation.slerp(t, to[device].orientation)};
                feeder.send_bytes(stream.position(device, pose.orientation, pose.position));
            }
            std::this_thread::sleep_for(16ms);
            if (relia_open(&client, name_.c_str()) == RELIA_OK && relia_read_latest(&client, &frame) == RELIA_OK)
                validity = frame.validity_mask;
            // Everything the server streamed so far: the newest bones the driver would hold.
            for (pollfd ready{runtime.fd(), POLLIN, 0}; poll(&ready, 1, 0) > 0;)
                if (const auto message = runtime.receive()) {
                    if (auto bones = monado::bones_of(*message); bones && tick >= 60) body = bones;
                } else {
                    break;
                }
        }
        from = to;
        EXPECT_EQ(validity, 0b111u) << log_text();
        ASSERT_TRUE(body) << log_text();
        const auto& hip = (*body)[SOLARXR_BODY_PART_HIP];
        const auto& head = (*body)[SOLARXR_BODY_PART_HEAD];
        ASSERT_TRUE(hip && head);
        // The hips face where the headset looks (SolarXR's identity faces -z, as OpenXR's view does).
        const Eigen::Vector3f hip_forward = hip->rotation * Eigen::Vector3f(0, 0, -1);
        const Eigen::Vector3f view_forward = to[0].orientation * Eigen::Vector3f(0, 0, -1);
        const float yaw_off = std::atan2(hip_forward.cross(view_forward).y(), hip_forward.dot(view_forward));
        EXPECT_LT(std::abs(yaw_off) * 180.0f / kPi, 10.0f) << "hips turned " << yaw_off * 180.0f / kPi << " degrees";
        // HEAD starts at the headset (the runtime's view pose), the wrists where the converted grip poses put them.
        EXPECT_LT((head->head_position - to[0].position).norm(), 0.01f) << head->head_position.transpose();
        std::printf("%s: hips %.1f degrees from the headset's yaw, HEAD %.2f cm off the view pose\n", stance.name,
                    yaw_off * 180.0f / kPi, (head->head_position - to[0].position).norm() * 100.0f);
        for (auto [part, device] : {std::pair{SOLARXR_BODY_PART_LEFT_HAND, 1}, {SOLARXR_BODY_PART_RIGHT_HAND, 2}}) {
            const auto& hand = (*body)[part];
            ASSERT_TRUE(hand);
            const relia::RigidPose wrist = drivers::openxr_pose_to_joint(static_cast<TrackerRole>(device), to[device]);
            std::printf("  wrist %d %.2f cm off its controller's\n", device,
                        (hand->head_position - wrist.position).norm() * 100.0f);
            EXPECT_LT((hand->head_position - wrist.position).norm(), 0.01f)
                << "hand " << device << " at " << hand->head_position.transpose() << ", its controller's wrist at "
                << wrist.position.transpose();
        }
    }
    relia_close(&client);
}

// The calibration a user does in seconds, end to end: a 1.85 m user on the
// runtime's headset and controllers, the controllers held 20 degrees askew,
// each device 4 cm off where the runtime's built-in estimates put its joint
// and no height configured, stands still and then does the second pose as
// `relia calibrate` asks. It takes under 10 s with the reload, measures the
// height, finds each offset within 1 cm, puts the joints where the body has
// them, is kept in its file over a reload, and a capture of a user who moves
// is refused with the reason, the calibration before it kept.
TEST_F(DaemonProcess, ACalibrationTakesSecondsAndIsKeptAndABadOneIsRefused)
{
    namespace sx = relia::testing::solarxr;
    const std::filesystem::path calibration_file = dir_ / "state" / "calibration.toml";
    const auto daemon = start_on_runtime_devices("calibration_file = \"" + calibration_file.string() + "\"\n");
    sx::Runtime runtime;
    ASSERT_TRUE(sx::handshake(runtime)) << log_text();
    sx::Runtime feeder("SlimeVRInput");
    ASSERT_TRUE(feeder.connected());
    announce_headset_and_controllers(feeder);
    const sx::FeederStream stream;

    // The user standing as asked, facing +x, the wrists where a 1.85 m body hangs them and turned as people
    // stand (model::standing_joints), each controller held 20 degrees off that.
    constexpr float kHeight = 1.85f, kPi = std::numbers::pi_v<float>;
    const float yaw = kPi / 2;  // SMPL's +z turned to face +x
    const Skeleton skeleton = Skeleton::for_height(kHeight);
    LocalPose pose = LocalPose::rest(Eigen::Vector3f(0.5f, skeleton.rest_pelvis_height(), -0.2f));
    pose.rotations[joints::kPelvis] = Eigen::AngleAxisf(yaw, Eigen::Vector3f::UnitY());
    pose.rotations[joints::kLeftShoulder] = Eigen::AngleAxisf(-kPi / 2, Eigen::Vector3f::UnitZ());
    pose.rotations[joints::kRightShoulder] = Eigen::AngleAxisf(kPi / 2, Eigen::Vector3f::UnitZ());
    const GlobalPose body = skeleton.forward(pose);
    const auto standing = model::standing_joints(yaw);
    const Eigen::Quaternionf askew(Eigen::AngleAxisf(20.0f * kPi / 180.0f, Eigen::Vector3f(1, 1, 0).normalized()));
    // Where each joint is from the runtime's estimate of it (openxr_pose_to_joint), in the estimate's frame.
    const std::array<Eigen::Vector3f, 3> off_estimate{Eigen::Vector3f(0.0f, -0.03f, 0.028f),
                                                      Eigen::Vector3f(0.03f, 0.02f, -0.02f),
                                                      Eigen::Vector3f(-0.025f, 0.03f, 0.01f)};
    // What the runtime reports (the view pose, the grip poses) for joint r turned by `swing` about itself.
    // The head turns partly in the neck (`neck_swing`), as the training set's subjects do, so its joint moves.
    const auto device = [&](int r, const Eigen::Quaternionf& swing, const Eigen::Quaternionf& neck_swing) {
        const auto role = static_cast<TrackerRole>(r);
        const Eigen::Quaternionf joint = swing * (r == 0 ? standing[0] : standing[r] * askew);
        const Eigen::Vector3f& neck = body.positions[joints::kNeck];
        const Eigen::Vector3f at = r == 0 ? Eigen::Vector3f(neck + neck_swing * (body.positions[joints::kHead] - neck))
                                          : body.positions[kTrackerJoint[r]];
        const RigidPose estimate{at - joint * off_estimate[r], joint};
        // openxr_pose_to_joint: joint = device x a fixed turn, and a fixed offset in the joint's frame.
        const Eigen::Quaternionf fixed_turn = drivers::openxr_pose_to_joint(role, {}).orientation;
        const Eigen::Quaternionf orientation = (estimate.orientation * fixed_turn.conjugate()).normalized();
        const RigidPose offset = drivers::openxr_pose_to_joint(role, {Eigen::Vector3f::Zero(), orientation});
        return RigidPose{estimate.position - offset.position, orientation};
    };
    std::atomic<bool> moving{false}, done{false};
    std::thread feeding([&] {
        // The user does what reliad asks: the second pose once its prompt is up.
        relia_client asking;
        bool open = false;
        for (int tick = 0; !done; ++tick) {
            open = open || relia_open(&asking, name_.c_str()) == RELIA_OK;
            relia_source_status asked{};
            const bool second_pose = open && relia_read_calibration(&asking, &asked) == RELIA_OK &&
                                     asked.state == RELIA_CALIBRATION_CAPTURING &&
                                     std::strstr(asked.message, "now look left") != nullptr;
            const float t = tick * 0.016f;
            for (int r = 0; r < 3; ++r) {
                // Looking around; rolling the wrists about the forearms and bending them.
                const Eigen::Vector3f first =
                    r == 0 ? Eigen::Vector3f::UnitY()
                           : Eigen::Vector3f(body.positions[kTrackerJoint[r]] -
                                             body.positions[r == 1 ? joints::kLeftElbow : joints::kRightElbow])
                                 .normalized();
                // (The body faces +x: its left is -z.)
                const float around = second_pose ? 0.5f * std::sin(5.0f * t) : 0.0f;
                const float nod = second_pose ? 0.35f * std::sin(8.0f * t) : 0.0f;
                const Eigen::Quaternionf swing(Eigen::AngleAxisf(around, first) *
                                               Eigen::AngleAxisf(nod, Eigen::Vector3f::UnitZ()));
                const Eigen::Quaternionf neck_swing(Eigen::AngleAxisf(0.4f * around, first) *
                                                    Eigen::AngleAxisf(0.5f * nod, Eigen::Vector3f::UnitZ()));
                const RigidPose at = device(r, swing, neck_swing);
                Eigen::Vector3f position = at.position;
                // A hand's and a head's own tremor, 2 mm.
                position +=
                    0.002f * Eigen::Vector3f(std::sin(1.7f * tick + r), std::cos(2.3f * tick), std::sin(3.1f * tick));
                if (moving && r > 0) position.y() += 0.15f * std::sin(tick * 0.2f);  // swinging the arms
                feeder.send_bytes(stream.position(r, at.orientation, position));
            }
            std::this_thread::sleep_for(16ms);
        }
        if (open) relia_close(&asking);
    });
    // Drain the body stream, as a runtime does.
    std::thread draining([&] {
        while (!done) runtime.receive();
    });
    // However the test ends, the threads stop first.
    struct Joiner {
        std::atomic<bool>& done;
        std::thread &a, &b;
        ~Joiner()
        {
            done = true;
            a.join();
            b.join();
        }
    } joiner{done, feeding, draining};
    const auto calibrate = [&](const std::string& output) {
        ChildProcess tool({RELIA_PATH, "calibrate", "--name", name_, "--delay", "0"}, {}, output);
        return tool.wait(30s);
    };
    const auto contents = [](const std::filesystem::path& file) {
        std::ifstream in(file);
        return std::string(std::istreambuf_iterator<char>(in), {});
    };
    std::this_thread::sleep_for(500ms);

    const std::string first = (dir_ / "calibrate-1.txt").string();
    const auto started = std::chrono::steady_clock::now();
    EXPECT_EQ(calibrate(first), std::optional<int>(0)) << contents(first) << log_text();
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    EXPECT_LT(seconds, 10.0) << "both poses and the reload";
    EXPECT_NE(contents(first).find("now look left, right, up and down"), std::string::npos) << contents(first);
    EXPECT_NE(contents(first).find("calibrated: height 1.8"), std::string::npos) << contents(first);
    ASSERT_TRUE(std::filesystem::exists(calibration_file));
    const std::string saved = contents(calibration_file);
    // Each device's offset from the runtime's estimate found within 1 cm, and kept in the file.
    const Result<std::optional<model::Calibration>> kept = daemon::load_calibration(calibration_file);
    ASSERT_TRUE(kept && *kept) << saved;
    EXPECT_EQ((*kept)->offset_mask, kHeadAndHands) << saved;
    std::printf("  calibrated in %.1f s; each offset found within %.2f, %.2f, %.2f cm\n", seconds,
                ((*kept)->offsets[0] - off_estimate[0]).norm() * 100.0f,
                ((*kept)->offsets[1] - off_estimate[1]).norm() * 100.0f,
                ((*kept)->offsets[2] - off_estimate[2]).norm() * 100.0f);
    for (int r = 0; r < 3; ++r)
        EXPECT_LT(((*kept)->offsets[r] - off_estimate[r]).norm(), 0.01f)
            << kTrackerRoleNames[r] << " found at " << (*kept)->offsets[r].transpose() << "\n"
            << saved;
    // What the model sees now: each tracker's joint as the body has it: within 1 cm, and (within the
    // trackers' 20 degrees) to 3 degrees.
    relia_client client;
    relia_frame frame{};
    std::this_thread::sleep_for(500ms);
    ASSERT_EQ(relia_open(&client, name_.c_str()), RELIA_OK);
    ASSERT_EQ(relia_read_latest(&client, &frame), RELIA_OK);
    for (int r = 0; r < 3; ++r) {
        const float* q = frame.trackers[r].orientation;
        const Eigen::Quaternionf seen(q[3], q[0], q[1], q[2]);
        EXPECT_LT(seen.angularDistance(standing[r]) * 180.0f / kPi, 3.0f) << kTrackerRoleNames[r];
        const Eigen::Vector3f at(frame.trackers[r].position[0], frame.trackers[r].position[1],
                                 frame.trackers[r].position[2]);
        EXPECT_LT((at - body.positions[kTrackerJoint[r]]).norm(), 0.01f) << kTrackerRoleNames[r];
    }
    relia_source_status status;
    ASSERT_EQ(relia_read_calibration(&client, &status), RELIA_OK);
    EXPECT_EQ(status.state, RELIA_CALIBRATION_APPLIED) << status.message;
    EXPECT_NE(std::string(status.message).find("(standing and second pose)"), std::string::npos) << status.message;

    // Kept over a reload.
    daemon->signal(SIGHUP);
    const auto reloaded = std::chrono::steady_clock::now() + 5s;
    while (log_count("reloaded the configuration") < 2 && std::chrono::steady_clock::now() < reloaded)
        std::this_thread::sleep_for(10ms);
    std::this_thread::sleep_for(100ms);
    ASSERT_EQ(relia_read_calibration(&client, &status), RELIA_OK);
    EXPECT_EQ(status.state, RELIA_CALIBRATION_APPLIED) << status.message;
    EXPECT_NE(std::string(status.message).find("height 1.8"), std::string::npos) << status.message;

    // A user who moves: refused, with the reason; the calibration before it kept.
    moving = true;
    const std::string second = (dir_ / "calibrate-2.txt").string();
    EXPECT_EQ(calibrate(second), std::optional<int>(1)) << contents(second);
    EXPECT_NE(contents(second).find("refused: you moved"), std::string::npos) << contents(second);
    EXPECT_EQ(contents(calibration_file), saved);
    ASSERT_EQ(relia_read_calibration(&client, &status), RELIA_OK);
    EXPECT_EQ(status.state, RELIA_CALIBRATION_REFUSED);

    // A reload during the capture is not its outcome: the tool used to print
    // the previous calibration and exit 0 while reliad refused the capture.
    const std::string third = (dir_ / "calibrate-3.txt").string();
    {
        ChildProcess tool({RELIA_PATH, "calibrate", "--name", name_, "--delay", "0"}, {}, third);
        std::this_thread::sleep_for(1500ms);
        daemon->signal(SIGHUP);
        EXPECT_EQ(tool.wait(30s), std::optional<int>(1)) << contents(third);
    }
    EXPECT_NE(contents(third).find("refused: you moved"), std::string::npos) << contents(third);

    // A configuration broken during the capture: nothing saved, and the tool says why.
    moving = false;
    const std::string good_config = contents(config_path());
    const std::string fourth = (dir_ / "calibrate-4.txt").string();
    {
        ChildProcess tool({RELIA_PATH, "calibrate", "--name", name_, "--delay", "0"}, {}, fourth);
        std::this_thread::sleep_for(1000ms);
        write_file(config_path(), "frame_rate = \"fast\"\n");
        EXPECT_EQ(tool.wait(30s), std::optional<int>(1)) << contents(fourth);
    }
    write_file(config_path(), good_config);
    EXPECT_NE(contents(fourth).find("refused: not saved: the configuration is not valid now"), std::string::npos)
        << contents(fourth);
    EXPECT_EQ(contents(calibration_file), saved);
    relia_close(&client);
}

// The example configuration with its three outputs turned on serves them all
// at once from the replay demo (the names and ports changed to the test's).
TEST_F(DaemonProcess, TheExampleConfigurationServesAllThreeOutputsAtOnce)
{
    namespace sx = relia::testing::solarxr;
    relia::testing::OscReceiver vmc, vrchat;
    std::ifstream in(RELIA_EXAMPLE_CONFIG);
    std::string text(std::istreambuf_iterator<char>(in), {});
    const auto replace = [&](const std::string& from, const std::string& to) {
        const auto at = text.find(from);
        ASSERT_NE(at, std::string::npos) << from;
        text.replace(at, from.size(), to);
    };
    replace("name = \"relia\"", "name = \"" + name_ + "\"");
    replace("port = 39539", "port = " + std::to_string(vmc.port()));
    replace("port = 9000", "port = " + std::to_string(vrchat.port()));
    replace("socket_dir = \"\"", "socket_dir = \"" + dir_.string() + "\"");
    for (const char* output : {"[outputs.vmc]", "[outputs.vrchat]", "[outputs.solarxr]"})
        replace(std::string(output) + "\nenabled = false", std::string(output) + "\nenabled = true");
    replace("[realtime]\nenabled = true", "[realtime]\nenabled = false");
    write_file(config_path(), text);
    ChildProcess daemon({RELIAD_PATH, "--config", config_path()}, {}, log_path());
    EXPECT_TRUE(vmc.wait_for("/VMC/Ext/Bone/Pos Hips", 10, 10s)) << log_text();
    EXPECT_TRUE(vrchat.wait_for("/tracking/trackers/1/position", 10, 10s)) << log_text();
    setenv("XDG_RUNTIME_DIR", dir_.c_str(), 1);
    sx::Runtime runtime;
    EXPECT_TRUE(sx::handshake(runtime)) << log_text();
}

}  // namespace
}  // namespace relia::daemon
