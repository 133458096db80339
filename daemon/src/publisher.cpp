#include "relia/daemon/publisher.hpp"

#include "relia/drivers/tracker_source.hpp"

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <fcntl.h>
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
pid_t lock_holder(int fd)
{
    struct flock lock {};
    lock.l_type = F_WRLCK;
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

// Opens the segment exclusively, owner-only, replacing one that no live daemon holds.
Result<int> create_segment(const std::string& path)
{
    for (int attempt = 0; attempt < 2; ++attempt) {
        const int fd = shm_open(path.c_str(), O_RDWR | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
        if (fd >= 0) return fd;
        if (errno != EEXIST) return Error{"cannot create /dev/shm" + path + ": " + errno_text()};
        const int old = shm_open(path.c_str(), O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC, 0);
        if (old >= 0) {
            // A daemon starting at the same moment locks its segment right
            // after creating it: give it that moment before calling it stale.
            pid_t holder = 0;
            for (int look = 0; look < kStartingDaemonLooks && holder == 0; ++look) {
                holder = lock_holder(old);
                if (holder == 0) usleep(10'000);
            }
            close(old);
            if (holder != 0)
                return Error{"/dev/shm" + path + " is published by a running reliad" +
                             (holder > 0 ? " (pid " + std::to_string(holder) + ")" : std::string()) +
                             ": stop it, or set output.name to another name"};
        }
        // Left behind by a daemon that died: readers still mapping it see it
        // dead (no lock) and re-attach to the new one by name.
        if (shm_unlink(path.c_str()) != 0 && errno != ENOENT) {
            struct stat info {};
            const std::string owner = stat(("/dev/shm" + path).c_str(), &info) == 0
                                          ? " (owned by uid " + std::to_string(info.st_uid) + ")"
                                          : std::string();
            return Error{"cannot remove /dev/shm" + path + owner + ": " + errno_text() +
                         "; another user may be squatting the name: remove it as root, or set output.name"};
        }
    }
    return Error{"cannot create /dev/shm" + path + ": another process keeps creating it"};
}

}  // namespace

Result<Publisher> Publisher::create(const OutputConfig& output, double frame_rate, std::uint32_t configured_mask)
{
    const std::string path = "/" + output.name;
    Result<int> fd = create_segment(path);
    if (!fd) return fd.error();
    // From here on the publisher owns the fd and unlinks the segment on error.
    const std::size_t header_size = sizeof(relia_header);
    const std::size_t size = header_size + sizeof(relia_slot) * output.slots;
    Publisher publisher(*fd, nullptr, size, path);

    struct flock lock {};
    lock.l_type = F_WRLCK;
    lock.l_whence = SEEK_SET;
    if (fcntl(*fd, F_OFD_SETLK, &lock) != 0) return Error{"cannot lock /dev/shm" + path + ": " + errno_text()};
    // Created owner-only; the group is set before the mode opens it to that
    // group, so the creator's primary group never gets a window to open it.
    if (!output.group.empty()) {
        Result<gid_t> gid = group_id(output.group);
        if (!gid) return gid.error();
        if (fchown(*fd, static_cast<uid_t>(-1), *gid) != 0)
            return Error{"cannot give /dev/shm" + path + " to group '" + output.group + "': " + errno_text() +
                         " (run as root or as a member of the group)"};
    }
    // shm_open's mode passes through the umask; set it exactly.
    if (fchmod(*fd, output.mode) != 0) return Error{"cannot set the mode of /dev/shm" + path + ": " + errno_text()};
    if (ftruncate(*fd, static_cast<off_t>(size)) != 0)
        return Error{"cannot size /dev/shm" + path + " to " + std::to_string(size) + " bytes: " + errno_text()};
    void* map = mmap(nullptr, size, PROT_READ | PROT_WRITE, MAP_SHARED, *fd, 0);
    if (map == MAP_FAILED) return Error{"cannot map /dev/shm" + path + ": " + errno_text()};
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
    if (fstat(fd_, &mine) == 0 && stat(("/dev/shm" + path_).c_str(), &named) == 0 && mine.st_ino == named.st_ino &&
        mine.st_dev == named.st_dev)
        shm_unlink(path_.c_str());
    if (map_) munmap(map_, size_);
    close(fd_);
}

relia_slot& Publisher::slot(std::uint64_t frame_number)
{
    char* base = static_cast<char*>(map_) + sizeof(relia_header);
    return *reinterpret_cast<relia_slot*>(base + (frame_number % slot_count_) * sizeof(relia_slot));
}

void Publisher::publish(relia_frame& frame)
{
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

void Publisher::set_configured_mask(std::uint32_t mask)
{
    std::atomic_ref(header_->configured_mask).store(mask, std::memory_order_relaxed);
}

}  // namespace relia::daemon

namespace relia::daemon {

static_assert(RELIA_SOURCE_CONNECTED == static_cast<int>(drivers::DeviceState::Connected) &&
              RELIA_SOURCE_LOST == static_cast<int>(drivers::DeviceState::Lost) &&
              RELIA_SOURCE_ERROR == static_cast<int>(drivers::DeviceState::Error) &&
              RELIA_SOURCE_FINISHED == static_cast<int>(drivers::DeviceState::Finished));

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

void Publisher::set_source_status(std::uint32_t index, std::string_view name, const drivers::DeviceStatus& status)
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

}  // namespace relia::daemon
