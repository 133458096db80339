// SPDX-License-Identifier: Apache-2.0
// relia devices: the supported trackers that are plugged in, and whether
// reliad could open them. relia record-device: saves what a device sends, so
// a bug report can be replayed. relia play-device: plays such a recording
// through the driver and shows the tracker frames it gives.
#include "commands.hpp"

#include "relia/drivers/device_recording.hpp"
#include "relia/drivers/devices.hpp"

#include <csignal>
#include <cstdio>
#include <iostream>

namespace relia::cli {
namespace drv = relia::drivers;

namespace {

volatile std::sig_atomic_t interrupted = 0;

int list_devices()
{
    const std::vector<drv::PresentDevice> present = drv::find_present_devices();
    std::printf("Supported devices:\n");
    for (drv::DeviceKind kind : drv::kDeviceKinds)
        std::printf("  %-11s %s\n", std::string(drv::device_kind_name(kind)).c_str(),
                    std::string(drv::device_description(kind)).c_str());
    if (present.empty()) {
        std::printf("\nNone is connected (no Hydra, WintrackerIII or Latus on USB, no CAN interface).\n");
        return 0;
    }
    std::printf("\nConnected:\n");
    for (const drv::PresentDevice& d : present) {
        std::printf("  %-11s %-22s %-20s %s\n", std::string(drv::device_kind_name(d.kind)).c_str(), d.where.c_str(),
                    d.product.c_str(), d.usable ? "ready" : "NOT USABLE");
        if (!d.usable) std::printf("      %s\n", d.problem.c_str());
    }
    std::printf(
        "\nUse one in /etc/relia/reliad.toml: [sources.NAME] driver = \"KIND\", device = \"WHERE\" "
        "(see reliad.example.toml).\n");
    return 0;
}

struct DeviceCommandOptions {
    std::string kind;
    std::string where;
    std::uint32_t base_id = 0x300;
    std::string file;
    double seconds = 10;
    bool fast = false;
};

Result<drv::DeviceOptions> device_options(const DeviceCommandOptions& o)
{
    const std::optional<drv::DeviceKind> kind = drv::device_kind_named(o.kind);
    if (!kind) return Error{"unknown device \"" + o.kind + "\" (hydra, wintracker, latus, can)"};
    drv::DeviceOptions options;
    options.kind = *kind;
    options.where = o.where;
    options.can_base_id = o.base_id;
    options.placement.sensor_of_role = drv::default_sensors(*kind);
    return options;
}

// Polls until `seconds` pass, the source ends, or Ctrl-C; returns the frames
// and counts frames per role with a valid tracker.
std::uint64_t run_source(TrackerSource& source, double seconds, std::array<std::uint64_t, 4>& valid, bool show)
{
    std::signal(SIGINT, [](int) { interrupted = 1; });
    const std::int64_t end = monotonic_now_ns() + static_cast<std::int64_t>(seconds * 1e9);
    std::uint64_t frames = 0;
    DeviceState last_state = source.status().state;
    std::fprintf(stderr, "%s: %s\n", std::string(source.name()).c_str(), source.status().message.c_str());
    TrackerFrame frame;
    while (!interrupted && monotonic_now_ns() < end) {
        const PollResult result = source.poll(frame, std::chrono::milliseconds(50));
        const DeviceStatus status = source.status();
        if (status.state != last_state)
            std::fprintf(stderr, "%s: %s: %s\n", std::string(source.name()).c_str(),
                         std::string(device_state_name(status.state)).c_str(), status.message.c_str());
        last_state = status.state;
        if (result == PollResult::Finished) break;
        if (result != PollResult::Frame) continue;
        ++frames;
        for (int r = 0; r < kTrackerRoleCount; ++r) valid[r] += frame.trackers[r].valid();
        if (show && frames % 30 == 1) {
            std::printf("%7llu", static_cast<unsigned long long>(frames));
            for (int r = 0; r < kTrackerRoleCount; ++r) {
                const TrackerSample& s = frame.trackers[r];
                if (s.valid())
                    std::printf("  %s (%6.3f %6.3f %6.3f)", std::string(kTrackerRoleNames[r]).c_str(),
                                s.pose.position.x(), s.pose.position.y(), s.pose.position.z());
            }
            std::printf("\n");
        }
    }
    return frames;
}

void print_valid(std::uint64_t frames, const std::array<std::uint64_t, 4>& valid, const drv::DeviceOptions& options)
{
    std::printf("# %llu frames; valid:", static_cast<unsigned long long>(frames));
    for (int r = 0; r < kTrackerRoleCount; ++r)
        if (options.placement.sensor_of_role[r] >= 0)
            std::printf(" %s (sensor %d) %.1f%%", std::string(kTrackerRoleNames[r]).c_str(),
                        options.placement.sensor_of_role[r], frames ? 100.0 * valid[r] / frames : 0.0);
    std::printf("\n");
}

int record_device(const DeviceCommandOptions& o)
{
    Result<drv::DeviceOptions> options = device_options(o);
    if (!options) {
        std::cerr << "relia: " << options.error().message << "\n";
        return 1;
    }
    const bool can = options->kind == drv::DeviceKind::Can;
    if (can && options->where.empty()) options->where = "can0";
    Result<drv::DeviceRecordingWriter> writer =
        drv::DeviceRecordingWriter::create(o.file, o.kind, can ? options->where : "");
    if (!writer) {
        std::cerr << "relia: " << writer.error().message << "\n";
        return 1;
    }
    Result<std::unique_ptr<drv::DeviceDriver>> driver = drv::make_device_driver(o.kind, *options);
    if (!driver) {
        std::cerr << "relia: " << driver.error().message << "\n";
        return 1;
    }
    (*driver)->set_tap([&](std::span<const std::uint8_t> message, std::int64_t t) { writer->add(message, t); });
    std::array<std::uint64_t, 4> valid{};
    const std::uint64_t frames = run_source(**driver, o.seconds, valid, false);
    const std::string diagnostics =
        std::string((*driver)->protocol().device_name()) + ": " + (*driver)->protocol().diagnostics();
    driver->reset();  // the device is back in its own mode before the file is closed
    if (Status s = writer->close(); !s) {
        std::cerr << "relia: " << s.error().message << "\n";
        return 1;
    }
    std::printf("# recorded %zu messages from the %s to %s\n", writer->count(), o.kind.c_str(), o.file.c_str());
    print_valid(frames, valid, *options);
    std::printf("# %s\n", diagnostics.c_str());
    std::printf(
        "# play it back: relia play-device %s; or in reliad: [sources.%s] driver = \"%s\", recording = \"%s\"\n",
        o.file.c_str(), o.kind.c_str(), o.kind.c_str(), o.file.c_str());
    return writer->count() > 0 ? 0 : 1;
}

int play_device(const DeviceCommandOptions& o)
{
    Result<drv::DeviceRecording> recording = drv::read_device_recording(o.file);
    if (!recording) {
        std::cerr << "relia: " << recording.error().message << "\n";
        return 1;
    }
    DeviceCommandOptions with_kind = o;
    with_kind.kind = recording->device;
    Result<drv::DeviceOptions> options = device_options(with_kind);
    if (!options) {
        std::cerr << "relia: " << o.file << ": " << options.error().message << "\n";
        return 1;
    }
    options->recording = o.file;
    options->recording_paced = !o.fast;
    std::printf("# %s: %zu messages from a %s\n", o.file.c_str(), recording->messages.size(),
                recording->device.c_str());
    Result<std::unique_ptr<drv::DeviceDriver>> driver = drv::make_device_driver(recording->device, *options);
    if (!driver) {
        std::cerr << "relia: " << driver.error().message << "\n";
        return 1;
    }
    std::array<std::uint64_t, 4> valid{};
    const std::uint64_t frames = run_source(**driver, 1e9, valid, true);
    print_valid(frames, valid, *options);
    std::printf("# %s: %s\n", std::string((*driver)->protocol().device_name()).c_str(),
                (*driver)->protocol().diagnostics().c_str());
    return 0;
}

}  // namespace

void add_device_commands(CLI::App& app)
{
    app.add_subcommand("devices", "list the supported trackers that are connected, and whether they can be opened")
        ->callback([] { finish(list_devices()); });

    auto o = std::make_shared<DeviceCommandOptions>();
    CLI::App* record =
        app.add_subcommand("record-device", "save what a tracking device sends, for bug reports and tests");
    record->add_option("device", o->kind, "hydra, wintracker, latus or can")->required();
    record->add_option("-o,--output", o->file, "the recording to write")->required();
    record->add_option("--where", o->where, "which one: hidraw node, USB port (1-4), CAN interface (default can0)");
    record->add_option("--base-id", o->base_id, "CAN: the first frame id of the trackers (default 0x300)");
    record->add_option("--seconds", o->seconds, "how long to record (default 10; Ctrl-C stops early)");
    record->callback([o] { finish(record_device(*o)); });

    auto p = std::make_shared<DeviceCommandOptions>();
    CLI::App* play =
        app.add_subcommand("play-device", "play a device recording through its driver and show the trackers");
    play->add_option("recording", p->file, "a file from relia record-device (or a candump -l log)")->required();
    play->add_option("--base-id", p->base_id, "CAN: the first frame id of the trackers (default 0x300)");
    play->add_flag("--fast", p->fast, "as fast as possible instead of at the recorded pace");
    play->callback([p] { finish(play_device(*p)); });
}

}  // namespace relia::cli
