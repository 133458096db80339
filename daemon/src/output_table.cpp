// SPDX-License-Identifier: Apache-2.0
#include "relia/daemon/output_table.hpp"

#include "table_reader.hpp"

#include <array>

namespace relia::daemon {
namespace {

// What every OSC output reads: `enabled`, host, port and every.
Status read_target(TableReader& reader, outputs::OscTarget& target, bool& enabled)
{
    if (Status s = reader.boolean("enabled", enabled); !s) return s;
    if (Status s = reader.string("host", target.host); !s) return s;
    if (target.host.empty() || target.host.size() > 253 ||
        target.host.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789-.:") !=
            std::string::npos)
        return reader.error_at(reader.table().get("host")->source(), "host",
                               "must be a host name or an IP address (got \"" + target.host + "\")");
    if (Status s = reader.number("port", target.port, 1, 65535); !s) return s;
    return reader.number("every", target.every, 1, 1000, " frames");
}

Status read_vmc(TableReader& reader, std::vector<OutputSettings>& out)
{
    outputs::VmcConfig config;
    bool enabled = false;
    if (Status s = read_target(reader, config.target, enabled); !s) return s;
    if (Status s = reader.finish(); !s) return s;
    if (enabled) out.emplace_back(std::move(config));
    return Ok{};
}

Status read_vrchat(TableReader& reader, std::vector<OutputSettings>& out)
{
    outputs::VrchatConfig config;
    bool enabled = false;
    if (Status s = read_target(reader, config.target, enabled); !s) return s;
    if (const toml::node* node = reader.find("trackers")) {
        const toml::array* array = node->as_array();
        std::string listed;
        for (std::string_view n : outputs::kVrchatTrackerNames) listed += (listed.empty() ? "" : ", ") + std::string(n);
        if (!array)
            return reader.error_at(node->source(), "trackers", "must be a list of tracker names (" + listed + ")");
        config.trackers = 0;
        for (const toml::node& item : *array) {
            const std::optional<std::string> name = item.value<std::string>();
            int slot = -1;
            for (int i = 0; name && i < static_cast<int>(outputs::kVrchatTrackerNames.size()); ++i)
                if (outputs::kVrchatTrackerNames[i] == *name) slot = i;
            if (slot < 0)
                return reader.error_at(item.source(), "trackers",
                                       "names an unknown tracker (the trackers are " + listed + ")");
            config.trackers |= 1u << slot;
        }
    }
    if (Status s = reader.boolean("head_position", config.head_position); !s) return s;
    if (Status s = reader.boolean("head_yaw", config.head_yaw); !s) return s;
    if (Status s = reader.finish(); !s) return s;
    if (enabled) out.emplace_back(std::move(config));
    return Ok{};
}

Status read_solarxr(TableReader& reader, std::vector<OutputSettings>& out)
{
    bool enabled = false;
    std::string dir;
    if (Status s = reader.boolean("enabled", enabled); !s) return s;
    if (Status s = reader.string("socket_dir", dir); !s) return s;
    if (Status s = reader.finish(); !s) return s;
    if (enabled) out.emplace_back(outputs::SolarxrConfig{dir});
    return Ok{};
}

template <class Output>
Result<std::shared_ptr<outputs::FrameOutput>> opened(Result<std::unique_ptr<Output>> output)
{
    if (!output) return output.error();
    return std::shared_ptr<outputs::FrameOutput>(std::move(*output));
}

Result<std::shared_ptr<outputs::FrameOutput>> open_vmc(const OutputSettings& settings, const OutputContext& context)
{
    return opened(outputs::VmcOutput::open(std::get<outputs::VmcConfig>(settings), context.height));
}

Result<std::shared_ptr<outputs::FrameOutput>> open_vrchat(const OutputSettings& settings, const OutputContext&)
{
    return opened(outputs::VrchatOutput::open(std::get<outputs::VrchatConfig>(settings)));
}

Result<std::shared_ptr<outputs::FrameOutput>> open_solarxr(const OutputSettings& settings, const OutputContext& context)
{
    return opened(
        outputs::SolarxrServer::open(std::get<outputs::SolarxrConfig>(settings), context.height, context.runtime));
}

struct OutputKind {
    std::string_view name;  // [outputs.<name>]
    Status (*read)(TableReader& reader, std::vector<OutputSettings>& out);
    Result<std::shared_ptr<outputs::FrameOutput>> (*open)(const OutputSettings& settings, const OutputContext& context);
};

// In OutputSettings' order: row i opens alternative i.
constexpr std::array<OutputKind, std::variant_size_v<OutputSettings>> kOutputKinds = {{
    {"vmc", read_vmc, open_vmc},
    {"vrchat", read_vrchat, open_vrchat},
    {"solarxr", read_solarxr, open_solarxr},
}};

}  // namespace

Status read_outputs(TableReader& outputs_table, std::vector<OutputSettings>& out)
{
    for (const OutputKind& kind : kOutputKinds) {
        Status status = Ok{};
        const std::string name(kind.name);
        const toml::table* table = outputs_table.subtable(name, status);
        if (!status) return status;
        if (!table) continue;
        TableReader reader(*table, outputs_table.file(), outputs_table.qualified(name));
        if (Status s = kind.read(reader, out); !s) return s;
    }
    return outputs_table.finish();
}

Result<std::shared_ptr<outputs::FrameOutput>> open_output(const OutputSettings& settings, const OutputContext& context)
{
    return kOutputKinds[settings.index()].open(settings, context);
}

std::string output_names()
{
    std::string names;
    for (const OutputKind& kind : kOutputKinds) names += (names.empty() ? "" : ", ") + std::string(kind.name);
    return names;
}

}  // namespace relia::daemon
