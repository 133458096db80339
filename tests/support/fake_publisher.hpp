// SPDX-License-Identifier: Apache-2.0
// A process that publishes a hand-made shared-memory segment and holds its
// lock, as a live reliad does: for tests of readers against publishers that
// lie or die.
#pragma once

#include "relia/daemon/publisher.hpp"
#include "relia/relia_client.h"

#include <sys/mman.h>
#include <sys/stat.h>
#include <sys/wait.h>

#include <csignal>
#include <cstring>
#include <functional>
#include <string>

namespace relia::test {

// Where a segment named `name` lives for this process (what reliad would use).
inline std::string segment_path(const std::string& name) { return (*relia::daemon::segment_folder() / name).string(); }

inline constexpr std::size_t kSlots = 4;
inline constexpr std::size_t kSegmentSize = sizeof(relia_header) + kSlots * sizeof(relia_slot);

// A well-formed segment header, as reliad writes it; tests then spoil it.
inline relia_header good_header()
{
    relia_header h{};
    h.magic = RELIA_MAGIC;
    h.abi_major = RELIA_ABI_MAJOR;
    h.abi_minor = RELIA_ABI_MINOR;
    h.header_size = sizeof(relia_header);
    h.frame_size = sizeof(relia_frame);
    h.slot_size = sizeof(relia_slot);
    h.slot_count = kSlots;
    h.joint_count = RELIA_JOINT_COUNT;
    h.tracker_count = RELIA_TRACKER_COUNT;
    h.frame_rate = 60.0f;
    h.clock_id = CLOCK_MONOTONIC;
    h.epoch = 42;
    return h;
}

// Publishes until destroyed or die(); `spoil` edits the mapped segment first.
class FakePublisher {
public:
    FakePublisher(const std::string& name, const std::function<void(unsigned char*)>& spoil,
                  std::size_t size = kSegmentSize, mode_t mode = 0600)
        : path_(segment_path(name))
    {
        int ready[2];
        if (pipe(ready) != 0) return;
        pid_ = fork();
        if (pid_ == 0) {
            unlink(path_.c_str());
            const int fd = open(path_.c_str(), O_RDWR | O_CREAT | O_EXCL, mode);
            if (fd < 0 || ftruncate(fd, static_cast<off_t>(kSegmentSize)) != 0) _exit(1);
            fchmod(fd, mode);
            auto* map =
                static_cast<unsigned char*>(mmap(nullptr, kSegmentSize, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0));
            relia_header header = good_header();
            header.heartbeat_ns = relia_now_ns();
            std::memcpy(map, &header, sizeof header);
            spoil(map);
            if (size != kSegmentSize && ftruncate(fd, static_cast<off_t>(size)) != 0) _exit(1);
            struct flock lock {};
            lock.l_type = F_WRLCK;
            lock.l_whence = SEEK_SET;
            if (fcntl(fd, F_SETLK, &lock) != 0) _exit(1);
            for (;;) {  // a live publisher's heartbeat
                if (size >= sizeof(relia_header))
                    __atomic_store_n(&reinterpret_cast<relia_header*>(map)->heartbeat_ns, relia_now_ns(),
                                     __ATOMIC_RELEASE);
                if (ready[1] >= 0) {
                    const char byte = 1;
                    if (write(ready[1], &byte, 1) != 1) _exit(1);
                    close(ready[1]);
                    ready[1] = -1;
                }
                usleep(5000);
            }
        }
        close(ready[1]);
        char byte = 0;
        started_ = read(ready[0], &byte, 1) == 1;
        close(ready[0]);
    }
    ~FakePublisher()
    {
        die();
        unlink(path_.c_str());
    }
    // As kill -9 of a daemon: the lock goes, the segment stays.
    void die()
    {
        if (pid_ > 0) {
            kill(pid_, SIGKILL);
            waitpid(pid_, nullptr, 0);
        }
        pid_ = -1;
    }
    bool started() const { return started_; }

private:
    std::string path_;
    pid_t pid_ = -1;
    bool started_ = false;
};

inline relia_header* header_of(unsigned char* map) { return reinterpret_cast<relia_header*>(map); }

// A segment holding one good frame (number 1) as the latest.
inline void publish_one_frame(unsigned char* map)
{
    relia_header* h = header_of(map);
    auto* slot = reinterpret_cast<relia_slot*>(map + h->header_size + (1 % h->slot_count) * h->slot_size);
    std::memset(slot, 0, sizeof *slot);
    slot->frame.frame_number = 1;
    for (auto& q : slot->frame.local_rotations) q[3] = 1.0f;
    slot->frame.checksum = relia_frame_checksum(&slot->frame);
    slot->sequence = 2;
    h->latest_frame = 1;
}

}  // namespace relia::test
