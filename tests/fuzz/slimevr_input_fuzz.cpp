// SPDX-License-Identifier: Apache-2.0
// Fuzz target: what a runtime writes to the SolarXR server's SlimeVRInput
// socket (framed SlimeVR bridge protobuf messages), cut into two reads.
// No crash; a refusal says why; a sample called valid has a finite
// position and a unit quaternion.
#include "fuzz_check.hpp"

#include "relia/drivers/runtime_devices.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    using namespace relia;
    auto devices = std::make_shared<drivers::RuntimeDevices>();
    drivers::RuntimeSource::DeviceOfRole device_of_role{};
    device_of_role[0] = TrackerRole::Head;
    device_of_role[1] = TrackerRole::LeftHand;
    device_of_role[2] = TrackerRole::RightHand;
    drivers::RuntimeSource source(devices, device_of_role, "fuzz");
    {
        drivers::RuntimeDevices::Feed feed(*devices);
        std::string error;
        const std::size_t cut = size ? data[0] % (size + 1) : 0;
        const std::span<const std::uint8_t> bytes(data, size);
        if (!feed.consume(bytes.first(cut), error) || !feed.consume(bytes.subspan(cut), error)) {
            fuzz::check(!error.empty());
            return 0;
        }
        TrackerFrame frame;
        if (source.poll(frame, std::chrono::nanoseconds(0)) == PollResult::Frame)
            for (const TrackerSample& sample : frame.trackers)
                if (sample.valid())
                    fuzz::check(sample.pose.position.allFinite() && is_unit_quaternion(sample.pose.orientation));
    }
    return 0;
}
