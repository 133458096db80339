// SPDX-License-Identifier: Apache-2.0
// What Monado's solarxr driver makes of a SolarXR server's messages, read
// with the driver's own parser (monado_solarxr/protocol.c) the way its code
// walks them (solarxr_device.c): the handshake's checks in
// solarxr_device_create_xdevs, the bone table of solarxr_network_thread.
#pragma once

#include "protocol.h"

#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

namespace relia::testing::monado {

struct Bone {
    Eigen::Vector3f head_position;  // head_position_g
    Eigen::Quaternionf rotation;    // rotation_g
    float length = 0.0f;
};

// The driver's bone table after one message, by SolarXR BodyPart; a part the
// message did not carry is empty, as the driver then reports it untracked.
struct BoneTable {
    std::array<std::optional<Bone>, SOLARXR_BODY_PART_MAX_ENUM> bones;
    const std::optional<Bone>& operator[](solarxr_body_part part) const { return bones[part]; }
};

// The checks create_xdevs makes of the first reply: a bundle whose data feed
// is exactly one DataFeedUpdate.
inline bool accepted_as_handshake_reply(const std::vector<std::uint8_t>& body)
{
    solarxr_message_bundle bundle;
    if (!read_solarxr_message_bundle(&bundle, body.data(), body.size(),
                                     reinterpret_cast<const solarxr_message_bundle_t*>(body.data())))
        return false;
    if (bundle.data_feed_msgs.length != 1) return false;
    solarxr_data_feed_message_header header;
    return read_solarxr_data_feed_message_header(&header, body.data(), body.size(), &bundle.data_feed_msgs.data[0]) &&
           header.message_type == SOLARXR_DATA_FEED_MESSAGE_DATA_FEED_UPDATE;
}

// The network thread's reading of one message: the bones of its (first) data
// feed update; nullopt when it carries none, which leaves the driver's table as it was.
inline std::optional<BoneTable> bones_of(const std::vector<std::uint8_t>& body)
{
    solarxr_message_bundle bundle;
    if (!read_solarxr_message_bundle(&bundle, body.data(), body.size(),
                                     reinterpret_cast<const solarxr_message_bundle_t*>(body.data())))
        return std::nullopt;
    std::optional<BoneTable> table;
    for (std::uint32_t i = 0; i < bundle.data_feed_msgs.length; ++i) {
        solarxr_data_feed_message_header header;
        // The driver reads the first message each time round (data[0]), as here.
        if (!read_solarxr_data_feed_message_header(&header, body.data(), body.size(), &bundle.data_feed_msgs.data[0]))
            continue;
        if (header.message_type != SOLARXR_DATA_FEED_MESSAGE_DATA_FEED_UPDATE) continue;
        const auto& bones = header.message.data_feed_update.bones;
        if (bones.length == 0) continue;
        table.emplace();
        for (std::uint32_t b = 0; b < bones.length; ++b) {
            solarxr_bone bone;
            if (!read_solarxr_bone(&bone, body.data(), body.size(), &bones.data[b])) continue;
            if (bone.body_part >= SOLARXR_BODY_PART_MAX_ENUM) continue;
            const xrt_quat& q = bone.rotation_g;
            const xrt_vec3& p = bone.head_position_g;
            table->bones[bone.body_part] = Bone{{p.x, p.y, p.z}, {q.w, q.x, q.y, q.z}, bone.bone_length};
        }
    }
    return table;
}

}  // namespace relia::testing::monado
