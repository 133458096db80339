#include "relia/daemon/solarxr_server.hpp"

#include "relia/core/unique_fd.hpp"
#include "relia/daemon/log.hpp"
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

namespace relia::daemon {
namespace {

constexpr const char* kRpcSocket = "SlimeVRRpc";
constexpr const char* kInputSocket = "SlimeVRInput";
// Runtimes connected at once (one per headset session; more is a leak).
constexpr std::size_t kMaxClients = 8;
// A client that has not taken this much queued output is not reading: drop it.
constexpr std::size_t kMaxPendingBytes = 1 << 20;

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

// A listening socket at `path`: a stale socket file (nobody answers) is
// replaced; a live one (SlimeVR Server, another reliad) or any other file is an error.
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
    UniqueFd fd(socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0));
    if (!fd) return Error{std::string("solarxr: socket: ") + std::strerror(errno)};
    if (bind(fd.get(), reinterpret_cast<const sockaddr*>(&*address), sizeof *address) != 0)
        return Error{path.string() + ": cannot bind: " + std::strerror(errno)};
    chmod(path.c_str(), 0600);  // the runtime runs as this user
    if (listen(fd.get(), 4) != 0) return Error{path.string() + ": cannot listen: " + std::strerror(errno)};
    return fd;
}

struct Client {
    UniqueFd fd;
    bool rpc = true;                             // false: a SlimeVRInput feeder
    std::unique_ptr<RuntimeDevices::Feed> feed;  // its poses, for a solarxr source; null: drained
    bool greeted = false;                        // its first bundle was answered: it gets every frame from now on
    std::vector<std::uint8_t> in;                // a message being reassembled
    std::vector<std::uint8_t> out;               // bytes the socket has not taken yet
};

}  // namespace

struct SolarxrServer::Impl {
    std::filesystem::path rpc_path, input_path;
    ino_t rpc_inode = 0, input_inode = 0;
    UniqueFd rpc_listener, input_listener, wake;
    solarxr::BodyMapper mapper;
    std::shared_ptr<RuntimeDevices> runtime;
    LatestValue<relia_frame> latest;
    relia_frame frame{};
    std::vector<Client> clients;
    std::atomic<bool> stop{false};
    std::atomic<std::uint64_t> updates{0}, skipped{0}, dropped{0};
    std::atomic<std::uint32_t> connected{0};
    std::thread thread;

    // Until the first tick, the rest pose at the origin: a runtime may connect before it.
    explicit Impl(float height) : mapper(height)
    {
        const Skeleton rest;
        for (int j = 0; j < kJointCount; ++j) {
            frame.local_rotations[j][3] = 1.0f;
            for (int k = 0; k < 3; ++k) frame.positions[j][k] = rest.rest_joints()[j][k];
        }
    }

    std::vector<std::uint8_t> update_bytes()
    {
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
        return client.out.size() <= kMaxPendingBytes;
    }

    // Reads what the client sent; false when it must be dropped (closed, or a bad message).
    bool receive(Client& client)
    {
        std::uint8_t buffer[4096];
        while (true) {
            const ssize_t n = recv(client.fd.get(), buffer, sizeof buffer, MSG_DONTWAIT);
            if (n == 0) return false;
            if (n < 0) return errno == EAGAIN || errno == EWOULDBLOCK;
            if (!client.rpc) {
                std::string error;
                if (client.feed && !client.feed->consume(std::span(buffer, static_cast<std::size_t>(n)), error)) {
                    log_warning("solarxr: the runtime sent " + error + "; dropped that connection");
                    return false;
                }
                continue;  // without a solarxr source: drained
            }
            client.in.insert(client.in.end(), buffer, buffer + n);
            if (!handle_messages(client)) return false;
        }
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

    void accept_from(int listener, bool rpc)
    {
        while (true) {
            UniqueFd fd(accept4(listener, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC));
            if (!fd) return;
            if (clients.size() >= kMaxClients) {
                log_warning("solarxr: " + std::to_string(kMaxClients) + " clients already; refused another");
                continue;
            }
            log_info(std::string("solarxr: a runtime connected on ") + (rpc ? kRpcSocket : kInputSocket));
            std::unique_ptr<RuntimeDevices::Feed> feed;
            if (!rpc && runtime) feed = std::make_unique<RuntimeDevices::Feed>(*runtime);
            clients.push_back(Client{std::move(fd), rpc, std::move(feed), false, {}, {}});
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
            std::erase_if(clients, [](const Client& c) { return !c.fd; });
            if (fds[1].revents & POLLIN) accept_from(rpc_listener.get(), true);
            if (fds[2].revents & POLLIN) accept_from(input_listener.get(), false);
            std::uint32_t runtimes = 0;
            for (const Client& c : clients) runtimes += c.rpc ? 1 : 0;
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

Result<std::unique_ptr<SolarxrServer>> SolarxrServer::open(const SolarxrConfig& config, float height,
                                                           std::shared_ptr<RuntimeDevices> runtime)
{
    std::filesystem::path dir = config.socket_dir;
    if (dir.empty()) {
        const char* runtime_dir = std::getenv("XDG_RUNTIME_DIR");
        if (!runtime_dir || !*runtime_dir)
            return Error{
                "outputs.solarxr: XDG_RUNTIME_DIR is not set, so the runtime's socket folder is unknown: run "
                "reliad as the user who runs Monado/WiVRn, or set outputs.solarxr.socket_dir"};
        dir = runtime_dir;
    }
    auto impl = std::make_unique<Impl>(height);
    impl->runtime = std::move(runtime);
    impl->rpc_path = dir / kRpcSocket;
    impl->input_path = dir / kInputSocket;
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

void SolarxrServer::offer(const relia_frame& frame)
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

}  // namespace relia::daemon
