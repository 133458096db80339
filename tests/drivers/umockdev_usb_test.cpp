// SPDX-License-Identifier: Apache-2.0
// The real libusb code path against an emulated Polhemus Liberty Latus:
// umockdev provides sysfs, udev and the usbfs node, and replays the bulk
// transfers of tests/fixtures/latus-stream.ioctl (the start commands must
// match byte for byte; the IN transfers carry the records). Must run under
// umockdev-wrapper (CTest does so); exits 77 (skipped) otherwise.
#include "umockdev_support.hpp"

#include "relia/drivers/devices.hpp"
#include "relia/drivers/usb/latus.hpp"
#include "relia/drivers/usb/libusb_link.hpp"

#include <gtest/gtest.h>

namespace relia::drivers {
namespace {

using namespace std::chrono_literals;

// Device descriptor (0f44:ff20), one configuration with interface 0 and the
// bulk endpoints 0x04 OUT and 0x88 IN.
constexpr const char* kLatusSysfs = R"(P: /devices/pci0000:00/0000:00:14.0/usb1/1-3
N: bus/usb/001/004
E: SUBSYSTEM=usb
E: DEVTYPE=usb_device
E: DEVNAME=/dev/bus/usb/001/004
E: BUSNUM=001
E: DEVNUM=004
A: busnum=1
A: devnum=4
A: speed=12
A: bConfigurationValue=1
A: idVendor=0f44
A: idProduct=ff20
A: product=Liberty Latus
H: descriptors=1201000200000040440F20FF0001010203010902200001010080320904000002FF0000000705040240000007058802400000
)";

class LatusUnderUmockdev : public ::testing::Test {
protected:
    void SetUp() override
    {
        ASSERT_TRUE(testbed_.add(kLatusSysfs));
        ASSERT_TRUE(testbed_.load_ioctl("/dev/bus/usb/001/004", RELIA_FIXTURES "/latus-stream.ioctl"));
    }
    test::Testbed testbed_;
};

TEST_F(LatusUnderUmockdev, EnumeratesAndOpens)
{
    const std::vector<usb::UsbDevice> found = usb::enumerate(latus::kVendorId, latus::kProductId);
    ASSERT_EQ(found.size(), 1u);
    EXPECT_EQ(found[0].port, "1-3");
    EXPECT_EQ(found[0].node, "/dev/bus/usb/001/004");
    const std::vector<PresentDevice> present = find_present_devices();
    ASSERT_EQ(present.size(), 1u);
    EXPECT_EQ(present[0].kind, DeviceKind::Latus);
    EXPECT_TRUE(present[0].usable) << present[0].problem;
}

TEST_F(LatusUnderUmockdev, RecordedBulkStreamBecomesFrames)
{
    DeviceOptions options;
    options.kind = DeviceKind::Latus;
    options.where = "1-3";
    options.placement.sensor_of_role = {1, 2, 3, -1};
    Result<std::unique_ptr<DeviceDriver>> driver = make_device_driver("latus", options);
    ASSERT_TRUE(driver);
    TrackerFrame frame;
    std::vector<std::uint8_t> masks;
    std::vector<TrackerFrame> frames;
    while (test::poll_frame(**driver, frame, 500ms) && frames.size() < 40) {
        // The start commands matched the recording, or no IN transfer would replay.
        frames.push_back(frame);
        masks.push_back(frame.validity_mask());
    }
    ASSERT_EQ(frames.size(), 40u) << (*driver)->status().message;
    for (std::size_t f = 0; f < frames.size(); ++f) {
        const bool weak = f >= 10 && f <= 14;
        const bool damaged = f == 30;    // station 3's record: skipped, so frame 30 lacks it...
        const bool after_gap = f == 31;  // ...and frame 31 follows a gap in its frame count
        std::uint8_t expected = 0b111;
        if (weak) expected &= ~0b010;
        if (damaged || after_gap) expected &= ~0b100;
        EXPECT_EQ(masks[f], expected) << "frame " << f;
    }
    // Frame 0, station 1: (11, 0, -21) inches in Polhemus axes -> (-y, -z, x) metres.
    EXPECT_NEAR(frames[0][TrackerRole::Head].pose.position.x(), 0.0f, 1e-4f);
    EXPECT_NEAR(frames[0][TrackerRole::Head].pose.position.y(), 21 * 0.0254f, 1e-4f);
    EXPECT_NEAR(frames[0][TrackerRole::Head].pose.position.z(), 11 * 0.0254f, 1e-4f);
    EXPECT_EQ((*driver)->status().state, DeviceState::Connected);
}

}  // namespace
}  // namespace relia::drivers

int main(int argc, char** argv) { return relia::test::run_under_umockdev(argc, argv); }
