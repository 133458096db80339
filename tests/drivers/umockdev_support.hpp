// SPDX-License-Identifier: Apache-2.0
// A umockdev testbed for the driver tests, and the skip rule: these tests
// exit 77 (skipped) unless run under umockdev-wrapper.
#pragma once

#include "relia/drivers/device_driver.hpp"

#include <umockdev.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

namespace relia::test {

class Testbed {
public:
    Testbed() : testbed_(umockdev_testbed_new()) {}
    ~Testbed() { g_object_unref(testbed_); }
    Testbed(const Testbed&) = delete;
    Testbed& operator=(const Testbed&) = delete;

    // Devices in umockdev-record's text format.
    bool add(const std::string& text)
    {
        GError* error = nullptr;
        const bool ok = umockdev_testbed_add_from_string(testbed_, text.c_str(), &error);
        if (!ok) std::fprintf(stderr, "umockdev: %s\n", error->message);
        if (error) g_error_free(error);
        for (std::size_t at = text.find("P: "); at != std::string::npos; at = text.find("\nP: ", at + 1)) {
            const std::size_t start = text.find("/", at);
            added_.push_back(text.substr(start, text.find('\n', start) - start));
        }
        return ok;
    }
    bool load_ioctl(const std::string& node, const std::string& file)
    {
        GError* error = nullptr;
        const bool ok = umockdev_testbed_load_ioctl(testbed_, node.c_str(), file.c_str(), &error);
        if (!ok) std::fprintf(stderr, "umockdev: %s\n", error->message);
        if (error) g_error_free(error);
        return ok;
    }
    void attach(const std::string& node, UMockdevIoctlBase* handler)
    {
        GError* error = nullptr;
        umockdev_testbed_attach_ioctl(testbed_, node.c_str(), handler, &error);
        if (error) g_error_free(error);
    }
    void detach(const std::string& node)
    {
        GError* error = nullptr;
        umockdev_testbed_detach_ioctl(testbed_, node.c_str(), &error);
        if (error) g_error_free(error);
    }
    // The far end of an emulated node: what is written there, the driver reads.
    int device_fd(const std::string& node) { return umockdev_testbed_get_dev_fd(testbed_, node.c_str()); }
    // Every device added, children first.
    void remove_all()
    {
        for (auto path = added_.rbegin(); path != added_.rend(); ++path)
            umockdev_testbed_remove_device(testbed_, ("/sys" + *path).c_str());
        added_.clear();
    }

private:
    UMockdevTestbed* testbed_;
    std::vector<std::string> added_;  // sysfs paths, in the order added
};

inline bool poll_frame(TrackerSource& source, TrackerFrame& frame,
                       std::chrono::milliseconds limit = std::chrono::milliseconds(2000))
{
    const auto give_up = std::chrono::steady_clock::now() + limit;
    while (std::chrono::steady_clock::now() < give_up)
        if (source.poll(frame, std::chrono::milliseconds(10)) == PollResult::Frame) return true;
    return false;
}

inline int run_under_umockdev(int argc, char** argv)
{
    const char* preload = std::getenv("LD_PRELOAD");
    if (!preload || !std::strstr(preload, "libumockdev-preload")) {
        std::fprintf(stderr, "not under umockdev-wrapper: skipped (run `umockdev-wrapper %s`)\n", argv[0]);
        return 77;
    }
    ::testing::InitGoogleTest(&argc, argv);
    return RUN_ALL_TESTS();
}

}  // namespace relia::test
