// SPDX-License-Identifier: Apache-2.0
// The real hidapi (hidraw) code path against emulated devices: umockdev
// provides sysfs, udev and the /dev/hidraw nodes; this test answers the
// hidraw ioctls (report descriptor, feature reports) and writes input
// reports into the node. Must run under umockdev-wrapper (CTest does so);
// exits 77 (skipped) otherwise.
#include "umockdev_support.hpp"

#include "report_builders.hpp"

#include "relia/drivers/devices.hpp"
#include "relia/drivers/hid/hidapi_link.hpp"
#include "relia/drivers/hid/hydra.hpp"

#include <linux/hidraw.h>
#include <sys/ioctl.h>

#include <algorithm>

#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <mutex>
#include <thread>

namespace relia::drivers {
namespace {

using namespace std::chrono_literals;

// The sysfs tree of a Razer Hydra (tests/fixtures/hydra.umockdev): a USB
// device with two HID interfaces, each with its hidraw node (interface 0
// data, interface 1 commands). The n-th time it is plugged in, it is USB
// device 1-n with nodes hidraw(2n-2) and hidraw(2n-1), as the kernel would
// number them.
std::string hydra_node(int plug, int interface) { return "hidraw" + std::to_string(2 * (plug - 1) + interface); }

std::string replace_all(std::string text, const std::string& from, const std::string& to)
{
    for (std::size_t at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size()))
        text.replace(at, from.size(), to);
    return text;
}

std::string hydra_sysfs(int plug)
{
    std::ifstream file(RELIA_FIXTURES "/hydra.umockdev");
    std::string text((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
    if (plug == 1) return text;
    const std::string n = std::to_string(plug);
    text = replace_all(text, "/1-1", "/1-" + n);
    text = replace_all(text, "1-1:", "1-" + n + ":");
    text = replace_all(text, "001/002", "001/00" + std::to_string(plug + 1));
    text = replace_all(text, "0300.000", "0300.00" + n);
    text = replace_all(text, "hidraw1", hydra_node(plug, 1));
    return replace_all(text, "hidraw0", hydra_node(plug, 0));
}

// What the emulated Hydra was told through feature reports.
struct FeatureLog {
    std::mutex mutex;
    std::vector<std::pair<std::string, std::vector<std::uint8_t>>> set;  // node, report
    int gets = 0;
};

gboolean answer_hidraw_ioctl(UMockdevIoctlBase*, UMockdevIoctlClient* client, gpointer user)
{
    auto* log = static_cast<FeatureLog*>(user);
    const unsigned long request = umockdev_ioctl_client_get_request(client);
    UMockdevIoctlData* arg = umockdev_ioctl_client_get_arg(client);
    GError* error = nullptr;
    if (request == HIDIOCGRDESCSIZE) {
        UMockdevIoctlData* size = umockdev_ioctl_data_resolve(arg, 0, sizeof(int), &error);
        *reinterpret_cast<int*>(size->data) = 2;
        umockdev_ioctl_client_complete(client, 0, 0);
        return TRUE;
    }
    if (request == HIDIOCGRDESC) {
        UMockdevIoctlData* desc = umockdev_ioctl_data_resolve(arg, 0, sizeof(hidraw_report_descriptor), &error);
        auto* d = reinterpret_cast<hidraw_report_descriptor*>(desc->data);
        d->size = 2;
        d->value[0] = 0x06;  // usage page (vendor)
        d->value[1] = 0x00;
        umockdev_ioctl_client_complete(client, 0, 0);
        return TRUE;
    }
    if (_IOC_TYPE(request) == 'H' && (_IOC_NR(request) == 0x06 || _IOC_NR(request) == 0x07)) {
        const std::size_t length = _IOC_SIZE(request);
        UMockdevIoctlData* report = umockdev_ioctl_data_resolve(arg, 0, length, &error);
        std::lock_guard lock(log->mutex);
        if (_IOC_NR(request) == 0x06) {
            log->set.emplace_back(umockdev_ioctl_client_get_devnode(client),
                                  std::vector<std::uint8_t>(report->data, report->data + length));
        } else {
            ++log->gets;
            std::fill(report->data + 1, report->data + length, 0);
        }
        umockdev_ioctl_client_complete(client, static_cast<glong>(length), 0);
        return TRUE;
    }
    return FALSE;
}

class HydraUnderUmockdev : public ::testing::Test {
protected:
    void SetUp() override
    {
        handler_ = umockdev_ioctl_base_new();
        g_signal_connect(handler_, "handle-ioctl", G_CALLBACK(answer_hidraw_ioctl), &features_);
        plug();
    }
    void TearDown() override
    {
        unplug();
        g_object_unref(handler_);
    }

    std::string node(int interface) const { return "/dev/" + hydra_node(plugs_, interface); }
    void plug()
    {
        ++plugs_;
        ASSERT_TRUE(testbed_.add(hydra_sysfs(plugs_)));
        for (int i = 0; i < 2; ++i) testbed_.attach(node(i), handler_);
        data_fd_ = testbed_.device_fd(node(0));
        ASSERT_GE(data_fd_, 0);
    }
    void unplug()
    {
        if (data_fd_ < 0) return;
        for (int i = 0; i < 2; ++i) testbed_.detach(node(i));
        testbed_.remove_all();
        ::close(data_fd_);  // the driver's reads fail, as on an unplug
        data_fd_ = -1;
    }
    void send_report(std::uint8_t sequence, int fd = -1)
    {
        const std::vector<std::uint8_t> report =
            test::hydra_report(sequence, {100, 0, -250, 1, 0, 0, 0}, {-100, 0, -250, 1, 0, 0, 0});
        ASSERT_EQ(::write(fd < 0 ? data_fd_ : fd, report.data(), report.size()), static_cast<ssize_t>(report.size()));
    }
    std::vector<std::vector<std::uint8_t>> features_on(const std::string& node)
    {
        std::lock_guard lock(features_.mutex);
        std::vector<std::vector<std::uint8_t>> out;
        for (const auto& [n, report] : features_.set)
            if (n == node) out.push_back(report);
        return out;
    }

    test::Testbed testbed_;
    UMockdevIoctlBase* handler_ = nullptr;
    FeatureLog features_;
    int data_fd_ = -1;
    int plugs_ = 0;
};

TEST_F(HydraUnderUmockdev, EnumeratesBothInterfaces)
{
    const std::vector<hid::HidDevice> found = hid::enumerate(hydra::kVendorId, hydra::kProductId);
    ASSERT_EQ(found.size(), 2u);
    EXPECT_EQ(found[0].product, "Razer Hydra");
    std::vector<int> interfaces{found[0].interface_number, found[1].interface_number};
    std::sort(interfaces.begin(), interfaces.end());
    EXPECT_EQ(interfaces, (std::vector<int>{0, 1}));
    const std::vector<PresentDevice> present = find_present_devices();
    ASSERT_EQ(present.size(), 1u);  // one Hydra, listed by its data interface
    EXPECT_EQ(present[0].kind, DeviceKind::Hydra);
    EXPECT_EQ(present[0].where, "/dev/hidraw0");
    EXPECT_TRUE(present[0].usable) << present[0].problem;
}

TEST_F(HydraUnderUmockdev, ModeSwitchStreamUnplugAndReconnect)
{
    DeviceOptions options;
    options.kind = DeviceKind::Hydra;
    options.placement.sensor_of_role = {-1, 0, 1, -1};
    options.timings.retry_interval = 50ms;
    {
        Result<std::unique_ptr<DeviceDriver>> driver = make_device_driver("hydra", options);
        ASSERT_TRUE(driver);
        TrackerFrame frame;
        EXPECT_EQ((*driver)->poll(frame, 20ms), PollResult::Timeout);
        ASSERT_EQ((*driver)->phase(), DeviceDriver::Phase::Starting) << (*driver)->status().message;
        // Motion mode went to the command interface as a 91-byte feature report.
        const auto commands = features_on("/dev/hidraw1");
        ASSERT_EQ(commands.size(), 1u);
        const auto motion = hydra::mode_report(true);
        EXPECT_EQ(commands[0], std::vector<std::uint8_t>(motion.begin(), motion.end()));
        EXPECT_TRUE(features_on("/dev/hidraw0").empty());

        // A stream of input reports becomes tracker frames.
        int frames = 0;
        for (std::uint8_t s = 1; s <= 20; ++s) {
            send_report(s);
            if (test::poll_frame(**driver, frame) && frame.validity_mask() == 0b110) ++frames;
        }
        EXPECT_EQ(frames, 20);
        EXPECT_NEAR(frame[TrackerRole::LeftHand].pose.position.x(), 0.1f, 1e-4f);
        EXPECT_NEAR(frame[TrackerRole::LeftHand].pose.position.y(), 0.25f, 1e-4f);
        EXPECT_EQ((*driver)->status().state, DeviceState::Connected);

        // Unplugged mid-stream: trackers lost at once, the driver keeps looking.
        unplug();
        ASSERT_TRUE(test::poll_frame(**driver, frame));
        EXPECT_EQ(frame.validity_mask(), 0u);
        EXPECT_EQ((*driver)->status().state, DeviceState::Lost);
        EXPECT_NE((*driver)->status().message.find("unplugged"), std::string::npos) << (*driver)->status().message;
        EXPECT_FALSE(test::poll_frame(**driver, frame, 200ms));
        EXPECT_NE((*driver)->status().message.find("not connected"), std::string::npos) << (*driver)->status().message;

        // Plugged back in: reopened, motion mode again, streaming again.
        plug();
        bool streaming = false;
        for (std::uint8_t s = 100; s < 200 && !streaming; ++s) {
            send_report(s);
            streaming = test::poll_frame(**driver, frame, 100ms) && frame.validity_mask() == 0b110;
        }
        EXPECT_TRUE(streaming) << (*driver)->status().message;
        EXPECT_EQ(features_on(node(1)).size(), 1u);  // on the new node
    }
    // Closing the driver puts the Hydra back into gamepad mode.
    const auto commands = features_on(node(1));
    ASSERT_EQ(commands.size(), 2u);
    EXPECT_EQ(commands[1][89], 0x05);
}

TEST_F(HydraUnderUmockdev, InterfacesNumberedTheOtherWayRoundAreSwapped)
{
    DeviceOptions options;
    options.kind = DeviceKind::Hydra;
    options.placement.sensor_of_role = {-1, 0, 1, -1};
    Result<std::unique_ptr<DeviceDriver>> driver = make_device_driver("hydra", options);
    ASSERT_TRUE(driver);
    TrackerFrame frame;
    EXPECT_EQ((*driver)->poll(frame, 20ms), PollResult::Timeout);
    const int command_fd = testbed_.device_fd(node(1));
    ASSERT_GE(command_fd, 0);
    bool streaming = false;
    for (std::uint8_t s = 1; s < 50 && !streaming; ++s) {
        send_report(s, command_fd);  // input reports on interface 1
        streaming = test::poll_frame(**driver, frame, 100ms) && frame.validity_mask() == 0b110;
    }
    EXPECT_TRUE(streaming) << (*driver)->status().message;
    EXPECT_NE((*driver)->status().message.find(node(1)), std::string::npos) << (*driver)->status().message;
    driver->reset();
    // Gamepad mode went to interface 0, the command interface after the swap.
    const auto commands = features_on(node(0));
    ASSERT_EQ(commands.size(), 1u);
    EXPECT_EQ(commands[0][89], 0x05);
}

// The single-interface path: WintrackerIII commands as output reports,
// records per sensor into frames.
TEST(WintrackerUnderUmockdev, CommandsGoOutAndRecordsComeIn)
{
    test::Testbed testbed;
    std::ifstream file(RELIA_FIXTURES "/wintracker.umockdev");
    ASSERT_TRUE(testbed.add(std::string((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>())));
    UMockdevIoctlBase* handler = umockdev_ioctl_base_new();
    FeatureLog unused;
    g_signal_connect(handler, "handle-ioctl", G_CALLBACK(answer_hidraw_ioctl), &unused);
    testbed.attach("/dev/hidraw5", handler);
    const int fd = testbed.device_fd("/dev/hidraw5");
    ASSERT_GE(fd, 0);

    DeviceOptions options;
    options.kind = DeviceKind::Wintracker;
    options.placement.sensor_of_role = {0, 1, 2, -1};
    {
        Result<std::unique_ptr<DeviceDriver>> driver = make_device_driver("wintracker", options);
        ASSERT_TRUE(driver);
        TrackerFrame frame;
        EXPECT_EQ((*driver)->poll(frame, 20ms), PollResult::Timeout);
        // Both commands arrived as output reports: report number 0, then the ASCII.
        std::string written(12, '\0');
        ASSERT_EQ(::read(fd, written.data(), written.size()), 12);
        EXPECT_EQ(written, std::string("\0SA111\n\0SHU\n", 12));
        int frames = 0;
        for (int round = 0; round < 10; ++round) {
            for (int sensor = 0; sensor < 3; ++sensor) {
                const auto report = test::wintracker_report(sensor, 1000 * sensor, 0, -5000);
                ASSERT_EQ(::write(fd, report.data(), report.size()), static_cast<ssize_t>(report.size()));
            }
            if (test::poll_frame(**driver, frame) && frame.validity_mask() == 0b111) ++frames;
        }
        EXPECT_EQ(frames, 10);
        // Sensor 1: (0.1, 0, -0.5) m in Polhemus axes -> (0, 0.5, 0.1).
        EXPECT_NEAR(frame[TrackerRole::LeftHand].pose.position.y(), 0.5f, 1e-4f);
        EXPECT_NEAR(frame[TrackerRole::LeftHand].pose.position.z(), 0.1f, 1e-4f);
    }
    testbed.detach("/dev/hidraw5");
    g_object_unref(handler);
}

}  // namespace
}  // namespace relia::drivers

int main(int argc, char** argv) { return relia::test::run_under_umockdev(argc, argv); }
