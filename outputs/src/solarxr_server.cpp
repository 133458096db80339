// SPDX-License-Identifier: Apache-2.0
#include "relia/outputs/solarxr_server.hpp"

#include "relia/core/clock.hpp"
#include "relia/core/latest_value.hpp"
#include "relia/core/log.hpp"
#include "relia/core/unique_fd.hpp"
#include "solarxr_protocol.hpp"

#include <poll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <vector>

namespace relia::outputs {

using drivers::RuntimeDevices;
namespace {

constexpr const char* kRpcSocket = "SlimeVRRpc";
constexpr const char* kInputSocket = "SlimeVRInput";
// Clients connected at once on each socket (one runtime per headset session;
// more is a leak or a flood). Each socket has its own, so neither can fill the other's.
constexpr std::size_t kMaxClientsPerSocket = 4;
// A client that has said nothing the server understands this long after
// connecting (no handshake on SlimeVRRpc, no message on SlimeVRInput) is not a runtime: drop it.
constexpr std::int64_t kHandshakeDeadlineNs = 5'000'000'000;
// A client that has not taken this much queued output is not reading: drop it.
constexpr std::size_t kMaxPendingBytes = 1 << 20;
// Nor is one whose output has waited this long (a runtime takes each frame as
// it comes): its place goes to whoever connects next.
constexpr std::int64_t kStallDeadlineNs = 2'000'000'000;
// Bytes read from one client per pass: a fast writer cannot hold the thread
// (and the frames it streams) while the socket stays full.
constexpr std::size_t kReadBudgetBytes = 64 * 1024;
// Connection lines at most this often per socket; the rest are counted into the next.
constexpr std::int64_t kConnectionLogIntervalNs = 1'000'000'000;

Result<sockaddr_un> address_of(const std::filesystem::path& path)
{
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    if (path.native().size() >= sizeof address.sun_path)
        return Error{path.string() + ": too long for a socket path (" + std::to_string(sizeof address.sun_path - 1) +
                     " bytes at most)"};
    std::memcpy(address.sun_path, path.c_str(), path.native().size());
    return address;
}

// Where the socket for `path` is bound before it is renamed into place (below).
std::filesystem::path staging_path(const std::filesystem::path& path)
{
    std::filesystem::path staging = path;
    staging.replace_filename("." + path.filename().string() + "." + std::to_string(getpid()));
    return staging;
}

// A listening socket at `path`: a stale socket file (nobody answers) is
// replaced; a live one (SlimeVR Server, another reliad) or any other file is
// an error. It is bound under a private name, given its mode, and only then
// renamed into place, so that the name never stands for a socket others may open.
Result<UniqueFd> listen_at(const std::filesystem::path& path)
{
    Result<sockaddr_un> address = address_of(path);
    if (!address) return address.error();
    struct stat st {};
    if (lstat(path.c_str(), &st) == 0) {
        if (!S_ISSOCK(st.st_mode))
            return Error{path.string() + ": exists and is not a socket; remove it or set outputs.solarxr.socket_dir"};
        UniqueFd probe(socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0));
        if (probe && connect(probe.get(), reinterpret_cast<const sockaddr*>(&*address), sizeof *address) == 0)
            return Error{path.string() +
                         ": another SolarXR server (SlimeVR Server?) is listening there; stop it first"};
        unlink(path.c_str());  // stale: left by a server that died
    }
    const std::filesystem::path staging = staging_path(path);
    Result<sockaddr_un> staging_address = address_of(staging);
    if (!staging_address) return staging_address.error();
    unlink(staging.c_str());  // left by a reliad of this pid that died mid-way
    UniqueFd fd(socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0));
    if (!fd) return Error{std::string("solarxr: socket: ") + std::strerror(errno)};
    if (bind(fd.get(), reinterpret_cast<const sockaddr*>(&*staging_address), sizeof *staging_address) != 0)
        return Error{path.string() + ": cannot bind: " + std::strerror(errno)};
    // The runtime runs as this user.
    if (chmod(staging.c_str(), 0600) != 0 || listen(fd.get(), 4) != 0 || rename(staging.c_str(), path.c_str()) != 0) {
        const std::string why = std::strerror(errno);
        unlink(staging.c_str());
        return Error{path.string() + ": cannot listen: " + why};
    }
    return fd;
}

// At most one line a second for a kind of event, with the count of those not logged.
class RateLimitedLog {
public:
    void operator()(LogLevel level, const std::string& message)
    {
        const std::int64_t now = monotonic_now_ns();
        if (last_ns_ != 0 && now - last_ns_ < kConnectionLogIntervalNs) {
            ++suppressed_;
            return;
        }
        log(level, suppressed_ ? message + " (and " + std::to_string(suppressed_) + " more like it since the last line)"
                               : message);
        last_ns_ = now;
        suppressed_ = 0;
    }

private:
    std::int64_t last_ns_ = 0;
    std::uint64_t suppressed_ = 0;
};

struct Client {
    UniqueFd fd;
    bool rpc = true;                             // false: a SlimeVRInput feeder
    std::unique_ptr<RuntimeDevices::Feed> feed;  // its poses, for a solarxr source; null: drained
    // SlimeVRRpc: its first bundle was answered, and it gets every frame from
    // now on; SlimeVRInput: its first whole, valid message arrived (any byte,
    // when drained). Either way, a runtime and not an idle connection.
    bool greeted = false;
    std::int64_t connected_ns = 0;      // CLOCK_MONOTONIC, for the handshake deadline
    std::vector<std::uint8_t> in;       // a message being reassembled
    std::vector<std::uint8_t> out;      // bytes the socket has not taken yet
    std::int64_t pending_since_ns = 0;  // since when `out` has waited; 0: empty

    bool stalled_for(std::int64_t now_ns, std::int64_t at_least_ns) const
    {
        return pending_since_ns != 0 && now_ns - pending_since_ns >= at_least_ns;
    }
};

}  // namespace

struct SolarxrServer::Impl {
    std::filesystem::path rpc_path, input_path;
    ino_t rpc_inode = 0, input_inode = 0;
    UniqueFd rpc_listener, input_listener, wake;
    solarxr::BodyMapper mapper;
    std::shared_ptr<RuntimeDevices> runtime;
    LatestValue<model::BodyFrame> latest;
    model::BodyFrame frame;
    std::vector<Client> clients;
    std::atomic<bool> stop{false};
    std::atomic<std::uint64_t> updates{0}, skipped{0}, dropped{0};
    std::atomic<std::uint32_t> connected{0};
    std::atomic<float> height;  // the body's; a reload may change it
    float mapped_height;        // the mapper's, on the server's thread
    RateLimitedLog rpc_log, input_log, refused_log, deadline_log;
    std::thread thread;

    // Until the first tick, the rest pose at the origin: a runtime may connect before it.
    explicit Impl(float height_m) : mapper(height_m), height(height_m), mapped_height(height_m)
    {
        const Skeleton rest;
        frame.body.local_rotations.fill(Eigen::Quaternionf::Identity());
        frame.body.global_rotations.fill(Eigen::Quaternionf::Identity());
        for (int j = 0; j < kJointCount; ++j) frame.body.positions[j] = rest.rest_joints()[j];
    }

    std::vector<std::uint8_t> update_bytes()
    {
        if (const float wanted = height.load(std::memory_order_relaxed); wanted != mapped_height) {
            mapper = solarxr::BodyMapper(wanted);
            mapped_height = wanted;
        }
        solarxr::Body body;
        mapper.map(frame, body);
        return solarxr::encode_update(body);
    }

    // Queues `bytes` for `client`; false when the client must be dropped.
    bool queue(Client& client, const std::vector<std::uint8_t>& bytes)
    {
        client.out.insert(client.out.end(), bytes.begin(), bytes.end());
        return flush(client);
    }

    bool flush(Client& client)
    {
        while (!client.out.empty()) {
            const ssize_t n = send(client.fd.get(), client.out.data(), client.out.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
            if (n < 0) {
                if (errno == EAGAIN || errno == EWOULDBLOCK) break;
                return false;
            }
            client.out.erase(client.out.begin(), client.out.begin() + n);
        }
        if (client.out.empty())
            client.pending_since_ns = 0;
        else if (client.pending_since_ns == 0)
            client.pending_since_ns = monotonic_now_ns();
        return client.out.size() <= kMaxPendingBytes;
    }

    // Reads what the client sent, at most kReadBudgetBytes (the rest waits for
    // the next pass); false when it must be dropped (closed, or a bad message).
    bool receive(Client& client)
    {
        std::uint8_t buffer[4096];
        for (std::size_t read_bytes = 0; read_bytes < kReadBudgetBytes;) {
            const ssize_t n = recv(client.fd.get(), buffer, sizeof buffer, MSG_DONTWAIT);
            if (n == 0) return false;
            if (n < 0) return errno == EAGAIN || errno == EWOULDBLOCK;
            read_bytes += static_cast<std::size_t>(n);
            if (!client.rpc) {
                std::string error;
                if (client.feed && !client.feed->consume(std::span(buffer, static_cast<std::size_t>(n)), error)) {
                    log_warning("solarxr: the runtime sent " + error + "; dropped that connection");
                    return false;
                }
                // Without a solarxr source the stream is drained, unread.
                client.greeted = !client.feed || client.feed->heard_message();
                continue;
            }
            client.in.insert(client.in.end(), buffer, buffer + n);
            if (!handle_messages(client)) return false;
        }
        return true;
    }

    bool handle_messages(Client& client)
    {
        while (client.in.size() >= solarxr::kLengthBytes) {
            std::uint32_t length = 0;
            for (std::size_t k = 0; k < solarxr::kLengthBytes; ++k) length |= std::uint32_t(client.in[k]) << (8 * k);
            if (length < solarxr::kLengthBytes || length - solarxr::kLengthBytes > solarxr::kMaxBodyBytes) {
                log_warning("solarxr: a client sent a message length of " + std::to_string(length) +
                            " (4 to 1 MiB + 4 is valid); dropped it");
                return false;
            }
            if (client.in.size() < length) return true;  // the rest is still on its way
            const std::span<const std::uint8_t> body(client.in.data() + solarxr::kLengthBytes,
                                                     length - solarxr::kLengthBytes);
            Result<solarxr::Requests> requests = solarxr::parse_bundle(body);
            if (!requests) {
                log_warning("solarxr: a client sent " + std::to_string(length) + " bytes that are " +
                            requests.error().message + "; dropped it");
                return false;
            }
            client.in.erase(client.in.begin(), client.in.begin() + length);
            // The handshake needs a DataFeedUpdate first, then the settings.
            if (requests->poll || requests->start || !client.greeted) {
                updates.fetch_add(1, std::memory_order_relaxed);  // counted before the client can see it
                if (!queue(client, update_bytes())) return false;
            }
            if (requests->settings && !queue(client, solarxr::encode_settings_response())) return false;
            client.greeted = true;
        }
        return true;
    }

    // Makes room on a full socket for a newcomer: the oldest client that has
    // not greeted goes, else the one whose output has waited longest (a driver
    // connects once, so it must not be the one refused).
    bool make_room(bool rpc)
    {
        std::size_t on_socket = 0;
        Client* oldest_idle = nullptr;
        Client* most_stalled = nullptr;
        for (Client& c : clients) {
            if (!c.fd || c.rpc != rpc) continue;
            ++on_socket;
            if (!c.greeted && (!oldest_idle || c.connected_ns < oldest_idle->connected_ns)) oldest_idle = &c;
            if (c.pending_since_ns != 0 && (!most_stalled || c.pending_since_ns < most_stalled->pending_since_ns))
                most_stalled = &c;
        }
        if (on_socket < kMaxClientsPerSocket) return true;
        Client* evicted = oldest_idle ? oldest_idle : most_stalled;
        if (!evicted) return false;
        evicted->fd.reset();
        dropped.fetch_add(1, std::memory_order_relaxed);
        return true;
    }

    void accept_from(int listener, bool rpc)
    {
        const char* socket_name = rpc ? kRpcSocket : kInputSocket;
        while (true) {
            UniqueFd fd(accept4(listener, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC));
            if (!fd) return;
            if (!make_room(rpc)) {
                refused_log(LogLevel::Warning, "solarxr: " + std::to_string(kMaxClientsPerSocket) +
                                                   " runtimes already on " + socket_name + "; refused another");
                continue;
            }
            (rpc ? rpc_log : input_log)(LogLevel::Info, std::string("solarxr: a client connected on ") + socket_name);
            std::unique_ptr<RuntimeDevices::Feed> feed;
            if (!rpc && runtime) feed = std::make_unique<RuntimeDevices::Feed>(*runtime);
            clients.push_back(Client{std::move(fd), rpc, std::move(feed), false, monotonic_now_ns(), {}, {}, 0});
        }
    }

    // Drops the clients that never greeted within the deadline, and those
    // that stopped reading what they are sent.
    void enforce_deadlines()
    {
        const std::int64_t now = monotonic_now_ns();
        for (Client& c : clients) {
            if (!c.fd) continue;
            const char* socket_name = c.rpc ? kRpcSocket : kInputSocket;
            if (!c.greeted && now - c.connected_ns >= kHandshakeDeadlineNs) {
                deadline_log(LogLevel::Warning, std::string("solarxr: a client on ") + socket_name +
                                                    " said nothing within 5 s; dropped it");
            } else if (c.stalled_for(now, kStallDeadlineNs)) {
                deadline_log(LogLevel::Warning, std::string("solarxr: a client on ") + socket_name +
                                                    " took nothing it was sent for 2 s; dropped it");
            } else {
                continue;
            }
            c.fd.reset();
            dropped.fetch_add(1, std::memory_order_relaxed);
        }
    }

    void stream_frame()
    {
        std::vector<std::uint8_t> bytes;
        for (Client& client : clients) {
            if (!client.rpc || !client.greeted) continue;
            if (!client.out.empty()) {  // it has not taken the last one: never queue behind it
                skipped.fetch_add(1, std::memory_order_relaxed);
                continue;
            }
            if (bytes.empty()) bytes = update_bytes();
            updates.fetch_add(1, std::memory_order_relaxed);
            if (!queue(client, bytes)) client.fd.reset();
        }
    }

    void run()
    {
        std::vector<pollfd> fds;
        while (!stop.load()) {
            fds.clear();
            fds.push_back({wake.get(), POLLIN, 0});
            fds.push_back({rpc_listener.get(), POLLIN, 0});
            fds.push_back({input_listener.get(), POLLIN, 0});
            for (const Client& c : clients)
                fds.push_back({c.fd.get(), static_cast<short>(POLLIN | (c.out.empty() ? 0 : POLLOUT)), 0});
            if (poll(fds.data(), fds.size(), 500) < 0 && errno != EINTR) break;
            if (fds[0].revents & POLLIN) {
                std::uint64_t count;
                if (read(wake.get(), &count, sizeof count) < 0) {}
                if (latest.take(frame)) stream_frame();
            }
            for (std::size_t i = 0; i < clients.size(); ++i) {
                const short events = fds[3 + i].revents;
                Client& client = clients[i];
                if (!client.fd) continue;
                bool keep = true;
                if (events & (POLLIN | POLLHUP | POLLERR)) keep = receive(client);
                if (keep && (events & POLLOUT)) keep = flush(client);
                if (!keep) {
                    dropped.fetch_add(1, std::memory_order_relaxed);
                    client.fd.reset();
                }
            }
            enforce_deadlines();
            std::erase_if(clients, [](const Client& c) { return !c.fd; });
            if (fds[1].revents & POLLIN) accept_from(rpc_listener.get(), true);
            if (fds[2].revents & POLLIN) accept_from(input_listener.get(), false);
            std::erase_if(clients, [](const Client& c) { return !c.fd; });
            // Runtimes: the clients that did the driver's handshake, not every connection.
            std::uint32_t runtimes = 0;
            for (const Client& c : clients) runtimes += c.rpc && c.greeted ? 1 : 0;
            connected.store(runtimes, std::memory_order_relaxed);
        }
    }
};

namespace {

// Removes a socket file only while it is still the one this server bound.
void unlink_if_ours(const std::filesystem::path& path, ino_t inode)
{
    struct stat st {};
    if (inode && lstat(path.c_str(), &st) == 0 && st.st_ino == inode) unlink(path.c_str());
}

ino_t inode_of(const std::filesystem::path& path)
{
    struct stat st {};
    return lstat(path.c_str(), &st) == 0 ? st.st_ino : 0;
}

}  // namespace

Result<std::filesystem::path> solarxr_socket_dir(const SolarxrConfig& config)
{
    std::filesystem::path dir = config.socket_dir;
    if (dir.empty()) {
        const char* runtime_dir = std::getenv("XDG_RUNTIME_DIR");
        if (!runtime_dir || !*runtime_dir)
            return Error{
                "outputs.solarxr: XDG_RUNTIME_DIR is not set, so the runtime's socket folder is unknown: run "
                "reliad as the user who runs Monado/WiVRn (the user service, systemctl --user), or set "
                "outputs.solarxr.socket_dir"};
        dir = runtime_dir;
    }
    // One spelling of a folder, so that a reload compares like with like ("/run/user/1000/" is "/run/user/1000").
    dir = dir.lexically_normal();
    if (!dir.has_filename() && dir.has_relative_path()) dir = dir.parent_path();
    for (const char* name : {kRpcSocket, kInputSocket})
        if (Result<sockaddr_un> address = address_of(staging_path(dir / name)); !address)
            return Error{"outputs.solarxr: " + address.error().message + "; set outputs.solarxr.socket_dir shorter"};
    std::error_code error;
    if (!std::filesystem::is_directory(dir, error))
        return Error{"outputs.solarxr: the socket folder " + dir.string() +
                     " does not exist (or is not a folder): create it, or set outputs.solarxr.socket_dir to one"};
    return dir;
}

Result<std::unique_ptr<SolarxrServer>> SolarxrServer::open(const SolarxrConfig& config, float height,
                                                           std::shared_ptr<RuntimeDevices> runtime)
{
    Result<std::filesystem::path> dir = solarxr_socket_dir(config);
    if (!dir) return dir.error();
    auto impl = std::make_unique<Impl>(height);
    impl->runtime = std::move(runtime);
    impl->rpc_path = *dir / kRpcSocket;
    impl->input_path = *dir / kInputSocket;
    Result<UniqueFd> rpc = listen_at(impl->rpc_path);
    if (!rpc) return rpc.error();
    impl->rpc_listener = std::move(*rpc);
    impl->rpc_inode = inode_of(impl->rpc_path);
    Result<UniqueFd> input = listen_at(impl->input_path);
    if (!input) {
        unlink_if_ours(impl->rpc_path, impl->rpc_inode);
        return input.error();
    }
    impl->input_listener = std::move(*input);
    impl->input_inode = inode_of(impl->input_path);
    impl->wake = UniqueFd(eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK));
    if (!impl->wake) return Error{std::string("solarxr: eventfd: ") + std::strerror(errno)};
    log_info("solarxr: serving OpenXR runtimes on " + impl->rpc_path.string());
    return std::unique_ptr<SolarxrServer>(new SolarxrServer(std::move(impl)));
}

SolarxrServer::SolarxrServer(std::unique_ptr<Impl> impl) : impl_(std::move(impl))
{
    impl_->thread = std::thread([this] { impl_->run(); });
}

SolarxrServer::~SolarxrServer()
{
    impl_->stop.store(true);
    const std::uint64_t one = 1;
    if (write(impl_->wake.get(), &one, sizeof one) < 0) {}
    if (impl_->thread.joinable()) impl_->thread.join();
    unlink_if_ours(impl_->rpc_path, impl_->rpc_inode);
    unlink_if_ours(impl_->input_path, impl_->input_inode);
}

void SolarxrServer::offer(const model::BodyFrame& frame)
{
    impl_->latest.publish(frame);
    const std::uint64_t one = 1;
    if (write(impl_->wake.get(), &one, sizeof one) < 0) {}  // a full counter already means "wake up"
}

SolarxrServer::Counts SolarxrServer::counts() const
{
    return {impl_->updates.load(std::memory_order_relaxed), impl_->skipped.load(std::memory_order_relaxed),
            impl_->dropped.load(std::memory_order_relaxed), impl_->connected.load(std::memory_order_relaxed)};
}

std::string SolarxrServer::describe() const
{
    const Counts c = counts();
    return "solarxr on " + impl_->rpc_path.string() + ": " + std::to_string(c.clients) + " runtime(s), " +
           std::to_string(c.updates) + " updates, " + std::to_string(c.skipped) + " skipped, " +
           std::to_string(c.dropped) + " dropped";
}

const std::filesystem::path& SolarxrServer::rpc_path() const { return impl_->rpc_path; }

void SolarxrServer::set_height(float height) { impl_->height.store(height, std::memory_order_relaxed); }

}  // namespace relia::outputs
