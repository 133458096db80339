// SPDX-License-Identifier: Apache-2.0
// liblo helpers for the OSC encoders: a bundle that owns its messages, and
// the vectors and quaternions as float arguments.
#pragma once

#include "relia/model/body_stream.hpp"

#include <lo/lo.h>

#include <Eigen/Geometry>

namespace relia::outputs {

// One protocol's encoding of a body; runs on the sender's thread.
class OscEncoder {
public:
    virtual ~OscEncoder() = default;
    // Sends `frame` (finite) to `address`; false when the network refused it.
    virtual bool send(const model::BodyFrame& frame, lo_address address) = 0;
};

struct OscBundle {
    lo_bundle bundle = lo_bundle_new(LO_TT_IMMEDIATE);
    OscBundle() = default;
    OscBundle(const OscBundle&) = delete;
    OscBundle& operator=(const OscBundle&) = delete;
    ~OscBundle() { lo_bundle_free_recursive(bundle); }

    lo_message add(const char* address)
    {
        lo_message m = lo_message_new();
        lo_bundle_add_message(bundle, address, m);
        return m;
    }
    bool send(lo_address address) const { return lo_send_bundle(address, bundle) >= 0; }
};

inline void add_floats(lo_message m, const Eigen::Vector3f& v)
{
    for (int k = 0; k < 3; ++k) lo_message_add_float(m, v[k]);
}

inline void add_quaternion(lo_message m, const Eigen::Quaternionf& q)
{
    for (float c : {q.x(), q.y(), q.z(), q.w()}) lo_message_add_float(m, c);
}

}  // namespace relia::outputs
