// SPDX-License-Identifier: Apache-2.0
#include "relia/daemon/publisher.hpp"

#include "relia/core/file_io.hpp"
#include "relia/core/tracker_source.hpp"

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <grp.h>
#include <sys/mman.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <unistd.h>
#include <vector>

namespace relia::daemon {
namespace {

std::string errno_text() { return std::strerror(errno); }

// The process holding a write lock on the segment, or 0 when none does.
// Asked as a read lock, only a write lock conflicts: a reader's read lock
// (which anyone who can read the segment may take) never counts.
pid_t lock_holder(int fd)
{
    struct flock lock {};
    lock.l_type = F_RDLCK;
    lock.l_whence = SEEK_SET;
    if (fcntl(fd, F_GETLK, &lock) != 0 || lock.l_type == F_UNLCK) return 0;
    return lock.l_pid > 0 ? lock.l_pid : -1;  // -1: an OFD lock, holder unknown
}

Result<gid_t> group_id(const std::string& name)
{
    std::vector<char> buffer(16384);
    group entry{};
    group* found = nullptr;
    if (getgrnam_r(name.c_str(), &entry, buffer.data(), buffer.size(), &found) != 0 || !found)
        return Error{
            "output.group '" + name +
            "': no such group (install systemd/relia.sysusers with systemd-sysusers, or set output.group = \"\")"};
    return found->gr_gid;
}

constexpr int kStartingDaemonLooks = 10;  // 10 x 10 ms

constexpr std::string_view kSegmentFolderRemedy = "remove it, or let the service's RuntimeDirectory=relia make it";

// Opens the segment exclusively, owner-only, replacing one that no live daemon holds.
Result<int> create_segment(const std::filesystem::path& path)
{
    for (int attempt = 0; attempt < 2; ++attempt) {
        const int fd = open(path.c_str(), O_RDWR | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0600);
        if (fd >= 0) return fd;
        if (errno != EEXIST) return Error{"cannot create " + path.string() + ": " + errno_text()};
        const int old = open(path.c_str(), O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC);
        struct stat st {};
        // Only a segment of this user's can be a running reliad's: anything
        // else in its folder (which only this user may write in) is removed.
        if (old >= 0 && fstat(old, &st) == 0 && S_ISREG(st.st_mode) && st.st_uid == geteuid()) {
            // A daemon starting at the same moment locks its segment right
            // after creating it: give it that moment before calling it stale.
            pid_t holder = 0;
            for (int look = 0; look < kStartingDaemonLooks && holder == 0; ++look) {
                holder = lock_holder(old);
                if (holder == 0) usleep(10'000);
            }
            close(old);
            if (holder != 0)
                return Error{path.string() + " is published by a running reliad" +
                             (holder > 0 ? " (pid " + std::to_string(holder) + ")" : std::string()) +
                             ": stop it, or set output.name to another name"};
        } else if (old >= 0) {
            close(old);
        }
        // Left behind by a daemon that died: readers still mapping it see it
        // dead (no lock) and re-attach to the new one by name.
        if (unlink(path.c_str()) != 0 && errno != ENOENT)
            return Error{"cannot remove " + path.string() + ": " + errno_text()};
    }
    return Error{"cannot create " + path.string() + ": another process keeps creating it"};
}

}  // namespace

Result<std::filesystem::path> segment_folder(bool create)
{
    // Root and the service user (whose RuntimeDirectory it is) publish in the system's folder.
    struct stat st {};
    if (geteuid() == 0 || (lstat(RELIA_SYSTEM_DIR, &st) == 0 && st.st_uid == geteuid())) {
        if (Status s = check_own_folder(RELIA_SYSTEM_DIR, 0755, create, kSegmentFolderRemedy); !s) return s.error();
        return std::filesystem::path(RELIA_SYSTEM_DIR);
    }
    const char* runtime_dir = std::getenv("XDG_RUNTIME_DIR");
    if (!runtime_dir || runtime_dir[0] != '/')
        return Error{std::string("no folder to publish the output in: ") + RELIA_SYSTEM_DIR +
                     " is not this user's and XDG_RUNTIME_DIR is not set; run reliad as the relia service, or in "
                     "a desktop session (the user service)"};
    const std::filesystem::path dir = std::filesystem::path(runtime_dir) / RELIA_USER_SUBDIR;
    if (Status s = check_own_folder(dir, 0700, create, kSegmentFolderRemedy); !s) return s.error();
    return dir;
}

Status check_output(const OutputConfig& output)
{
    if (!output.group.empty())
        if (Result<gid_t> gid = group_id(output.group); !gid) return gid.error();
    if (Result<std::filesystem::path> folder = segment_folder(false); !folder) return folder.error();
    return Ok{};
}

Result<Publisher> Publisher::create(const OutputConfig& output, double frame_rate, std::uint32_t configured_mask)
{
    Result<std::filesystem::path> folder = segment_folder();
    if (!folder) return folder.error();
    const std::string path = (*folder / output.name).string();
    Result<int> fd = create_segment(path);
    if (!fd) return fd.error();
    // From here on the publisher owns the fd and unlinks the segment on error.
    const std::size_t header_size = sizeof(relia_header);
    const std::size_t size = header_size + sizeof(relia_slot) * output.slots;
    Publisher publisher(*fd, nullptr, size, path);

    struct flock lock {};
    lock.l_type = F_WRLCK;
    lock.l_whence = SEEK_SET;
    if (fcntl(*fd, F_OFD_SETLK, &lock) != 0) return Error{"cannot lock " + path + ": " + errno_text()};
    // Created owner-only; the group is set before the mode opens it to that
    // group, so the creator's primary group never gets a window to open it.
    if (!output.group.empty()) {
        Result<gid_t> gid = group_id(output.group);
        if (!gid) return gid.error();
        if (fchown(*fd, static_cast<uid_t>(-1), *gid) != 0)
            return Error{"cannot give " + path + " to group '" + output.group + "': " + errno_text() +
                         " (run as root or as a member of the group)"};
    }
    // open's mode passes through the umask; set it exactly.
    if (fchmod(*fd, output.mode) != 0) return Error{"cannot set the mode of " + path + ": " + errno_text()};
    if (ftruncate(*fd, static_cast<off_t>(size)) != 0)
        return Error{"cannot size " + path + " to " + std::to_string(size) + " bytes: " + errno_text()};
    void* map = mmap(nullptr, size, PROT_READ | PROT_WRITE, MAP_SHARED, *fd, 0);
    if (map == MAP_FAILED) return Error{"cannot map " + path + ": " + errno_text()};
    publisher.map_ = map;
    publisher.header_ = static_cast<relia_header*>(map);
    publisher.slot_count_ = output.slots;

    relia_header& h = *publisher.header_;
    h.abi_major = RELIA_ABI_MAJOR;
    h.abi_minor = RELIA_ABI_MINOR;
    h.header_size = static_cast<std::uint32_t>(header_size);
    h.frame_size = sizeof(relia_frame);
    h.slot_size = sizeof(relia_slot);
    h.slot_count = output.slots;
    h.joint_count = RELIA_JOINT_COUNT;
    h.tracker_count = RELIA_TRACKER_COUNT;
    h.frame_rate = static_cast<float>(frame_rate);
    h.coordinate_convention = RELIA_COORDINATES_Y_UP_RIGHT_HANDED_METRES;
    h.clock_id = CLOCK_MONOTONIC;
    h.publisher_pid = getpid();
    h.configured_mask = configured_mask;
    if (getrandom(&h.epoch, sizeof h.epoch, 0) != sizeof h.epoch)
        return Error{"cannot draw a random epoch: " + errno_text()};
    h.heartbeat_ns = monotonic_now_ns();
    std::atomic_ref(h.magic).store(RELIA_MAGIC, std::memory_order_release);  // ready
    return publisher;
}

Publisher::Publisher(int fd, void* map, std::size_t size, std::string path)
    : fd_(fd),
      map_(map),
      size_(size),
      path_(std::move(path)),
      header_(static_cast<relia_header*>(map))
{
}

Publisher::Publisher(Publisher&& other) noexcept
    : fd_(std::exchange(other.fd_, -1)),
      map_(std::exchange(other.map_, nullptr)),
      size_(other.size_),
      path_(std::move(other.path_)),
      header_(std::exchange(other.header_, nullptr)),
      slot_count_(other.slot_count_),
      next_frame_(other.next_frame_)
{
}

Publisher::~Publisher()
{
    if (fd_ < 0) return;
    // Before the lock goes, so no one replaces it meanwhile; and only if the
    // name still is this segment (not one a newer daemon made after ours was removed).
    struct stat mine {
    }, named{};
    if (fstat(fd_, &mine) == 0 && stat(path_.c_str(), &named) == 0 && mine.st_ino == named.st_ino &&
        mine.st_dev == named.st_dev)
        unlink(path_.c_str());
    if (map_) munmap(map_, size_);
    close(fd_);
}

relia_slot& Publisher::slot(std::uint64_t frame_number)
{
    char* base = static_cast<char*>(map_) + sizeof(relia_header);
    return *reinterpret_cast<relia_slot*>(base + (frame_number % slot_count_) * sizeof(relia_slot));
}

namespace {

void store(const Eigen::Quaternionf& q, float (&out)[4])
{
    out[0] = q.x();
    out[1] = q.y();
    out[2] = q.z();
    out[3] = q.w();
}

void store(const Eigen::Vector3f& v, float (&out)[3])
{
    out[0] = v.x();
    out[1] = v.y();
    out[2] = v.z();
}

}  // namespace

void pack(const model::BodyFrame& body, relia_frame& frame)
{
    frame.flags = (body.body.predicted ? RELIA_FRAME_PREDICTED : 0u) | (body.held ? RELIA_FRAME_HELD : 0u) |
                  (body.body.planted_feet & model::kLeftFootPlanted ? RELIA_FRAME_LEFT_FOOT_PLANTED : 0u) |
                  (body.body.planted_feet & model::kRightFootPlanted ? RELIA_FRAME_RIGHT_FOOT_PLANTED : 0u) |
                  (body.body.contact_learned ? RELIA_FRAME_CONTACT_PROBABILITY : 0u);
    for (int foot : {RELIA_LEFT_FOOT, RELIA_RIGHT_FOOT})
        frame.contact_probability[foot] =
            body.body.contact_learned
                ? static_cast<std::uint16_t>(std::lround(std::clamp(body.body.contact_probability[foot], 0.0f, 1.0f) *
                                                         static_cast<float>(RELIA_CONTACT_PROBABILITY_ONE)))
                : 0;
    frame.tick_time_ns = body.time_ns;
    frame.sample_time_ns = body.sample_time_ns;
    frame.publish_time_ns = body.publish_time_ns;
    frame.validity_mask = body.validity_mask;
    frame.confidence = body.confidence;
    for (int r = 0; r < kTrackerRoleCount; ++r) {
        store(body.trackers[r].position, frame.trackers[r].position);
        store(body.trackers[r].orientation, frame.trackers[r].orientation);
    }
    for (int j = 0; j < kJointCount; ++j) {
        store(body.body.local_rotations[j], frame.local_rotations[j]);
        store(body.body.positions[j], frame.positions[j]);
    }
    store(body.body.root_translation, frame.root_translation);
}

void Publisher::publish(const model::BodyFrame& body)
{
    relia_frame& frame = packed_;
    pack(body, frame);
    frame.frame_number = next_frame_;
    frame.checksum = relia_frame_checksum(&frame);
    relia_slot& target = slot(next_frame_);
    std::atomic_ref sequence(target.sequence);
    const std::uint64_t s = sequence.load(std::memory_order_relaxed);
    sequence.store(s + 1, std::memory_order_relaxed);  // odd: being written
    std::atomic_thread_fence(std::memory_order_release);
    std::memcpy(&target.frame, &frame, sizeof frame);
    sequence.store(s + 2, std::memory_order_release);
    std::atomic_ref(header_->latest_frame).store(next_frame_, std::memory_order_release);
    ++next_frame_;
}

void Publisher::heartbeat(std::int64_t now_ns)
{
    std::atomic_ref(header_->heartbeat_ns).store(now_ns, std::memory_order_release);
}

void Publisher::add_overrun() { std::atomic_ref(header_->overruns).fetch_add(1, std::memory_order_relaxed); }

static_assert(static_cast<int>(Refusal::NotFinite) - 1 == RELIA_REFUSED_NOT_FINITE &&
              static_cast<int>(Refusal::TooFar) - 1 == RELIA_REFUSED_TOO_FAR &&
              static_cast<int>(Refusal::NotARotation) - 1 == RELIA_REFUSED_NOT_A_ROTATION &&
              kRefusalCauses == RELIA_REFUSAL_CAUSES);

void Publisher::add_refusal(int role, Refusal cause)
{
    if (cause == Refusal::None) return;
    std::atomic_ref(header_->refused[role][static_cast<int>(cause) - 1]).fetch_add(1, std::memory_order_relaxed);
}

void Publisher::set_configured_mask(std::uint32_t mask)
{
    std::atomic_ref(header_->configured_mask).store(mask, std::memory_order_relaxed);
}

}  // namespace relia::daemon

namespace relia::daemon {

static_assert(RELIA_SOURCE_CONNECTED == static_cast<int>(DeviceState::Connected) &&
              RELIA_SOURCE_LOST == static_cast<int>(DeviceState::Lost) &&
              RELIA_SOURCE_ERROR == static_cast<int>(DeviceState::Error) &&
              RELIA_SOURCE_FINISHED == static_cast<int>(DeviceState::Finished));

namespace {

// Writes one status entry under its sequence (odd while being written).
void write_status(relia_source_status& target, std::string_view name, std::uint32_t state, std::string_view message)
{
    std::atomic_ref sequence(target.sequence);
    const std::uint32_t s = sequence.load(std::memory_order_relaxed);
    sequence.store(s + 1, std::memory_order_relaxed);
    std::atomic_thread_fence(std::memory_order_release);
    target.state = state;
    std::memset(target.name, 0, sizeof target.name);
    std::memset(target.message, 0, sizeof target.message);
    std::memcpy(target.name, name.data(), std::min(name.size(), sizeof target.name - 1));
    std::memcpy(target.message, message.data(), std::min(message.size(), sizeof target.message - 1));
    sequence.store(s + 2, std::memory_order_release);
}

}  // namespace

void Publisher::set_source_status(std::uint32_t index, std::string_view name, const DeviceStatus& status)
{
    if (index >= RELIA_MAX_SOURCES) return;
    write_status(header_->sources[index], name, static_cast<std::uint32_t>(status.state), status.message);
}

void Publisher::set_source_count(std::uint32_t count)
{
    std::atomic_ref(header_->source_count)
        .store(std::min<std::uint32_t>(count, RELIA_MAX_SOURCES), std::memory_order_release);
}

void Publisher::set_output_status(std::uint32_t index, std::string_view name, bool connected, std::string_view message)
{
    if (index >= RELIA_MAX_OUTPUTS) return;
    write_status(header_->outputs[index], name, connected ? RELIA_SOURCE_CONNECTED : RELIA_SOURCE_LOST, message);
}

void Publisher::set_output_count(std::uint32_t count)
{
    std::atomic_ref(header_->output_count)
        .store(std::min<std::uint32_t>(count, RELIA_MAX_OUTPUTS), std::memory_order_release);
}

void Publisher::set_calibration_status(std::uint32_t state, std::string_view message)
{
    write_status(header_->calibration, "calibration", state, message);
}

}  // namespace relia::daemon
