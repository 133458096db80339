// SPDX-License-Identifier: Apache-2.0
// The shared-memory output: one writer, any number of read-only readers.
// The layout is relia/relia_client.h, which consumers include as well.
#pragma once

#include "relia/core/result.hpp"
#include "relia/core/tracker_source.hpp"
#include "relia/daemon/config.hpp"
#include "relia/model/body_stream.hpp"
#include "relia/relia_client.h"

#include <cstdint>
#include <filesystem>
#include <string>

namespace relia::daemon {

// The folder this process publishes its segment in (relia_client.h's lookup
// order): RELIA_SYSTEM_DIR for root and the service user, whose folder it is;
// $XDG_RUNTIME_DIR/relia for anyone else. Made when missing (and `create`);
// an error when it is not this user's alone, or there is none.
Result<std::filesystem::path> segment_folder(bool create = true);

// What Publisher::create needs of this machine, checked without creating
// anything: the group exists, and there is a folder to publish in.
Status check_output(const OutputConfig& output);

class Publisher {
public:
    // Creates <segment_folder()>/<name> with exactly `output.mode` and
    // `output.group`, holding a write lock on it for as long as the publisher
    // lives (readers see a dead daemon by the lock). A segment left by a
    // crashed daemon, or any file there that is not this user's, is replaced;
    // one that a live daemon holds is an error.
    static Result<Publisher> create(const OutputConfig& output, double frame_rate, std::uint32_t configured_mask);

    Publisher(Publisher&& other) noexcept;
    Publisher& operator=(Publisher&&) = delete;
    Publisher(const Publisher&) = delete;
    ~Publisher();  // removes the segment: readers see the daemon gone

    // Packs the body into the ABI's frame (the one place that does), numbers
    // and checksums it and writes it into the next slot under its sequence
    // lock; updates the newest-frame index. Allocates nothing, never waits.
    void publish(const model::BodyFrame& body);
    void heartbeat(std::int64_t now_ns);
    void add_overrun();
    // One more sample of `role` refused for `cause` (not None), in the header (ABI 1.3).
    void add_refusal(int role, Refusal cause);
    void set_configured_mask(std::uint32_t mask);
    // Source `index` (below RELIA_MAX_SOURCES) is in `status`; one writer per
    // index. Names and messages are cut to fit. Sources from `count` on are dropped.
    void set_source_status(std::uint32_t index, std::string_view name, const DeviceStatus& status);
    void set_source_count(std::uint32_t count);
    // The outputs besides the segment (ABI 1.2), for `relia watch` and consumers.
    void set_output_status(std::uint32_t index, std::string_view name, bool connected, std::string_view message);
    void set_output_count(std::uint32_t count);
    // The calibration (ABI 1.4): a RELIA_CALIBRATION_* state and what it
    // measured or why it was refused; written by one thread (the supervisor).
    void set_calibration_status(std::uint32_t state, std::string_view message);

    const std::string& path() const { return path_; }
    std::uint64_t epoch() const { return header_->epoch; }
    std::uint64_t frames_published() const { return next_frame_ - 1; }

private:
    Publisher(int fd, void* map, std::size_t size, std::string path);
    relia_slot& slot(std::uint64_t frame_number);

    int fd_ = -1;
    void* map_ = nullptr;
    std::size_t size_ = 0;
    std::string path_;  // the segment's file
    relia_header* header_ = nullptr;
    // The ring's size, kept here: never read back from the shared memory,
    // which a group member with write access could change under us.
    std::uint32_t slot_count_ = 0;
    std::uint64_t next_frame_ = 1;
    relia_frame packed_{};
};

// The ABI's frame of `body` (its frame number and checksum left as they are).
void pack(const model::BodyFrame& body, relia_frame& frame);

}  // namespace relia::daemon
