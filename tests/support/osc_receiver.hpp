// SPDX-License-Identifier: Apache-2.0
// A real OSC receiver for the output tests: a liblo server on a free
// loopback UDP port that records every message it decodes.
#pragma once

#include <lo/lo.h>

#include <chrono>
#include <map>
#include <string>
#include <vector>

namespace relia::testing {

// Every message the server receives, by address (and, for VMC bones, by name).
class OscReceiver {
public:
    OscReceiver()
    {
        server_ = lo_server_new_with_proto(nullptr, LO_UDP, nullptr);
        lo_server_add_method(server_, nullptr, nullptr, &OscReceiver::handle, this);
    }
    ~OscReceiver() { lo_server_free(server_); }
    int port() const { return lo_server_get_port(server_); }

    // Receives until `key` has arrived `count` times (or `patience` passed).
    bool wait_for(const std::string& key, std::size_t count = 1,
                  std::chrono::milliseconds patience = std::chrono::milliseconds(3000))
    {
        const auto give_up = std::chrono::steady_clock::now() + patience;
        while (messages_[key].size() < count && std::chrono::steady_clock::now() < give_up)
            lo_server_recv_noblock(server_, 50);
        return messages_[key].size() >= count;
    }
    // The floats of the latest message under `key`.
    const std::vector<float>& floats(const std::string& key) { return messages_[key].back(); }
    std::size_t count(const std::string& key) { return messages_[key].size(); }
    const std::string& types(const std::string& key) { return types_[key]; }

private:
    static int handle(const char* path, const char* types, lo_arg** argv, int argc, lo_message, void* self)
    {
        auto& r = *static_cast<OscReceiver*>(self);
        std::string key = path;
        std::vector<float> values;
        for (int i = 0; i < argc; ++i) {
            if (types[i] == 's') key += std::string(" ") + &argv[i]->s;
            if (types[i] == 'f') values.push_back(argv[i]->f);
            if (types[i] == 'i') values.push_back(static_cast<float>(argv[i]->i));
        }
        r.messages_[key].push_back(values);
        r.types_[key] = types;
        return 0;
    }

    lo_server server_ = nullptr;
    std::map<std::string, std::vector<std::vector<float>>> messages_;
    std::map<std::string, std::string> types_;
};

}  // namespace relia::testing
