// SPDX-License-Identifier: Apache-2.0
// Fuzz target: device recording files (relia record-device, candump -l).
#include "fuzz_check.hpp"

#include "relia/drivers/device_recording.hpp"

#include <linux/can.h>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    using namespace relia;
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    const Result<drivers::DeviceRecording> recording = drivers::parse_device_recording(text, "fuzz");
    if (fuzz::refused(recording, "fuzz")) return 0;
    fuzz::check(!recording->device.empty());
    for (std::size_t i = 1; i < recording->messages.size(); ++i)
        fuzz::check(recording->messages[i].time_us >= recording->messages[i - 1].time_us);
    return 0;
}
