// SPDX-License-Identifier: Apache-2.0
#include "relia/drivers/link.hpp"

namespace relia::drivers {

Status Link::set_feature(std::span<const std::uint8_t>) { return Error{describe() + ": has no HID feature reports"}; }

Result<std::size_t> Link::get_feature(std::span<std::uint8_t>)
{
    return Error{describe() + ": has no HID feature reports"};
}

}  // namespace relia::drivers
