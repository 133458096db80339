// SPDX-License-Identifier: Apache-2.0
// Reads one TOML table of reliad's configuration (config.cpp, and the
// output table's rows): every lookup records the key as known, so that
// finish() can reject the keys nobody asked for; errors name the file, the
// line and the key.
#pragma once

#include "relia/core/result.hpp"

#include <toml++/toml.h>

#include <Eigen/Core>
#include <cmath>
#include <initializer_list>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace relia::daemon {

// The TOML document `text`, or the error at its line.
inline Result<toml::table> parse_toml(std::string_view text, const std::string& file_name)
{
    try {
        return toml::parse(text, file_name);
    } catch (const toml::parse_error& error) {
        return Error{file_name + ":" + std::to_string(error.source().begin.line) + ": " +
                     std::string(error.description())};
    }
}

// Reads one table: every lookup records the key as known, so that finish()
// can reject the keys nobody asked for.
class TableReader {
public:
    TableReader(const toml::table& table, std::string file, std::string path)
        : table_(table),
          file_(std::move(file)),
          path_(std::move(path))
    {
    }

    Error error_at(const toml::source_region& where, const std::string& key, const std::string& what) const
    {
        return Error{file_ + ":" + std::to_string(where.begin.line) + ": '" + qualified(key) + "' " + what};
    }
    std::string qualified(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }

    const toml::node* find(const std::string& key)
    {
        known_.push_back(key);
        return table_.get(key);
    }

    template <class T>
    Status number(const std::string& key, T& out, double low, double high, const char* unit = "")
    {
        const toml::node* node = find(key);
        if (!node) return Ok{};
        const std::optional<double> value = node->is_number() ? node->value<double>() : std::nullopt;
        if (!value || !std::isfinite(*value) || *value < low || *value > high)
            return error_at(node->source(), key,
                            "must be a number from " + format(low) + " to " + format(high) + unit + " (got " +
                                describe(*node) + ")");
        if constexpr (std::is_integral_v<T>) {
            if (!node->is_integer())
                return error_at(node->source(), key, "must be a whole number (got " + describe(*node) + ")");
        }
        out = static_cast<T>(*value);
        return Ok{};
    }

    Status boolean(const std::string& key, bool& out)
    {
        const toml::node* node = find(key);
        if (!node) return Ok{};
        if (!node->is_boolean())
            return error_at(node->source(), key, "must be true or false (got " + describe(*node) + ")");
        out = *node->value<bool>();
        return Ok{};
    }

    Status string(const std::string& key, std::string& out)
    {
        const toml::node* node = find(key);
        if (!node) return Ok{};
        if (!node->is_string()) return error_at(node->source(), key, "must be a string (got " + describe(*node) + ")");
        out = *node->value<std::string>();
        return Ok{};
    }

    // One of `choices`; its index.
    Status choice(const std::string& key, std::initializer_list<std::string_view> choices, int& out)
    {
        std::string text;
        if (Status s = string(key, text); !s) return s;
        if (!table_.get(key)) return Ok{};
        int index = 0;
        std::string listed;
        for (std::string_view c : choices) {
            if (c == text) {
                out = index;
                return Ok{};
            }
            listed += (index++ ? ", " : "") + std::string(c);
        }
        return error_at(table_.get(key)->source(), key, "must be one of " + listed + " (got \"" + text + "\")");
    }

    // A 3-vector of numbers.
    Status vector3(const std::string& key, Eigen::Vector3f& out, double limit)
    {
        const toml::node* node = find(key);
        if (!node) return Ok{};
        const toml::array* array = node->as_array();
        bool good = array && array->size() == 3;
        for (std::size_t i = 0; good && i < 3; ++i) {
            const std::optional<double> v = (*array)[i].is_number() ? (*array)[i].value<double>() : std::nullopt;
            good = v && std::isfinite(*v) && std::abs(*v) <= limit;
            if (good) out[static_cast<int>(i)] = static_cast<float>(*v);
        }
        if (!good)
            return error_at(node->source(), key,
                            "must be three numbers within +-" + format(limit) + " (got " + describe(*node) + ")");
        return Ok{};
    }

    const toml::table* subtable(const std::string& key, Status& status)
    {
        const toml::node* node = find(key);
        if (!node) return nullptr;
        if (!node->is_table()) status = error_at(node->source(), key, "must be a table ([" + qualified(key) + "])");
        return node->as_table();
    }

    // Every key not asked for is an error.
    Status finish() const
    {
        for (auto&& [key, node] : table_) {
            const std::string name(key.str());
            bool known = false;
            for (const std::string& k : known_) known = known || k == name;
            if (!known) {
                std::string listed;
                for (const std::string& k : known_) listed += (listed.empty() ? "" : ", ") + k;
                return Error{file_ + ":" + std::to_string(key.source().begin.line) + ": unknown key '" +
                             qualified(name) + "'" + (listed.empty() ? "" : " (known here: " + listed + ")")};
            }
        }
        return Ok{};
    }

    const std::string& file() const { return file_; }
    const std::string& path() const { return path_; }
    const toml::table& table() const { return table_; }

private:
    static std::string format(double v)
    {
        std::string s = std::to_string(v);
        s.erase(s.find_last_not_of('0') + 1);
        if (!s.empty() && s.back() == '.') s.pop_back();
        return s;
    }
    static std::string describe(const toml::node& node)
    {
        std::ostringstream out;
        node.visit([&](auto&& n) { out << n; });
        return out.str();
    }

    const toml::table& table_;
    std::string file_, path_;
    std::vector<std::string> known_;
};

}  // namespace relia::daemon
