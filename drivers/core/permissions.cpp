// SPDX-License-Identifier: Apache-2.0
#include "relia/drivers/permissions.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace relia::drivers {

std::string describe_open_failure(const std::string& node)
{
    if (::access(node.c_str(), R_OK | W_OK) == 0) return "the device refused to open (is it busy or resetting?)";
    if (errno == EACCES || errno == EPERM)
        return "permission denied. Install Relia's udev rules (70-relia.rules: `sudo cmake --install build` puts them "
               "in place, then `sudo udevadm control --reload && sudo udevadm trigger`), add yourself to the relia "
               "group or log in at the seat, and replug the device";
    return std::strerror(errno);
}

}  // namespace relia::drivers
