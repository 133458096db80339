// SPDX-License-Identifier: Apache-2.0
// Why a device node could not be opened, said so that a person can fix it.
#pragma once

#include <string>

namespace relia::drivers {

// For a node that just failed to open: "permission denied: ..." with the udev
// rules to install, or the system's reason.
std::string describe_open_failure(const std::string& node);

}  // namespace relia::drivers
