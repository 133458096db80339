// SPDX-License-Identifier: Apache-2.0
#include "skeleton_view.hpp"

#include "relia/core/skeleton.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

namespace relia::cli {
namespace {

constexpr float kViewWidthM = 1.6f;
constexpr float kViewHeightM = 2.0f;

// A dot canvas of braille cells: dot (x, y) within a cell is one of eight bits.
class BrailleCanvas {
public:
    BrailleCanvas(int cells_wide, int cells_high)
        : wide_(cells_wide),
          high_(cells_high),
          cells_(static_cast<std::size_t>(cells_wide * cells_high), 0)
    {
    }
    int dots_wide() const { return 2 * wide_; }
    int dots_high() const { return 4 * high_; }

    void dot(int x, int y)
    {
        if (x < 0 || y < 0 || x >= dots_wide() || y >= dots_high()) return;
        static constexpr std::uint8_t kBit[4][2] = {{0x01, 0x08}, {0x02, 0x10}, {0x04, 0x20}, {0x40, 0x80}};
        cells_[static_cast<std::size_t>((y / 4) * wide_ + x / 2)] |= kBit[y % 4][x % 2];
    }
    void line(int x0, int y0, int x1, int y1)
    {
        const int steps = std::max({std::abs(x1 - x0), std::abs(y1 - y0), 1});
        for (int i = 0; i <= steps; ++i) dot(x0 + (x1 - x0) * i / steps, y0 + (y1 - y0) * i / steps);
    }
    // Row `r` as UTF-8: U+2800 plus the dot bits, a blank cell a space.
    std::string row(int r) const
    {
        std::string out;
        for (int c = 0; c < wide_; ++c) {
            const std::uint8_t bits = cells_[static_cast<std::size_t>(r * wide_ + c)];
            if (!bits) {
                out += ' ';
                continue;
            }
            const unsigned code = 0x2800u + bits;
            out += static_cast<char>(0xE0 | (code >> 12));
            out += static_cast<char>(0x80 | ((code >> 6) & 0x3F));
            out += static_cast<char>(0x80 | (code & 0x3F));
        }
        return out;
    }

private:
    int wide_, high_;
    std::vector<std::uint8_t> cells_;
};

// Every bone of the frame, projected by `across` (metres from the pelvis)
// and the height above the floor.
template <class Across>
void draw(BrailleCanvas& canvas, const relia_frame& f, Across across)
{
    const auto to_dot = [&](int j) {
        const float x = across(j) / kViewWidthM + 0.5f;
        const float y = 1.0f - f.positions[j][1] / kViewHeightM;
        return std::array<int, 2>{static_cast<int>(std::lround(x * (canvas.dots_wide() - 1))),
                                  static_cast<int>(std::lround(y * (canvas.dots_high() - 1)))};
    };
    for (int j = 1; j < kJointCount; ++j) {
        const auto a = to_dot(kParents[j]), b = to_dot(j);
        canvas.line(a[0], a[1], b[0], b[1]);
    }
}

}  // namespace

std::vector<std::string> skeleton_view(const relia_frame& frame, int cells_wide, int cells_high)
{
    BrailleCanvas front(cells_wide, cells_high), side(cells_wide, cells_high);
    const float* pelvis = frame.positions[joints::kPelvis];
    // Seen from in front of the room (+z): the room's +x is on the right.
    draw(front, frame, [&](int j) { return frame.positions[j][0] - pelvis[0]; });
    // Seen from the room's +x: its -z (forward for a body facing -z) on the right.
    draw(side, frame, [&](int j) { return pelvis[2] - frame.positions[j][2]; });
    std::vector<std::string> rows;
    const std::string label = "front" + std::string(static_cast<std::size_t>(cells_wide - 5), ' ') + " | side";
    rows.push_back(label);
    for (int r = 0; r < cells_high; ++r) rows.push_back(front.row(r) + " | " + side.row(r));
    return rows;
}

}  // namespace relia::cli
