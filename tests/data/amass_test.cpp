// SPDX-License-Identifier: Apache-2.0
#include "relia/data/amass.hpp"
#include "relia/data/npz.hpp"

#include "relia/core/rotations.hpp"

#include <cstring>
#include <filesystem>
#include <fstream>
#include <gtest/gtest.h>
#include <limits>
#include <numbers>
#include <span>
#include <zip.h>

using namespace relia;
using namespace relia::replay;
using namespace relia::data;

namespace {

// A .npy file: magic, version 1.0, a padded header dict, then the data.
template <class T>
std::string npy(const std::string& descr, const std::string& shape, const std::vector<T>& values)
{
    std::string header = "{'descr': '" + descr + "', 'fortran_order': False, 'shape': " + shape + ", }";
    while ((10 + header.size() + 1) % 64 != 0) header += ' ';
    header += '\n';
    std::string out("\x93NUMPY\x01\x00", 8);
    out += static_cast<char>(header.size() & 0xff);
    out += static_cast<char>(header.size() >> 8);
    out += header;
    out.append(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(T));
    return out;
}

// Writes an .npz with the given members, each stored or deflated.
void write_npz(const std::filesystem::path& path, const std::vector<std::pair<std::string, std::string>>& members,
               bool deflate)
{
    int err = 0;
    zip_t* z = zip_open(path.c_str(), ZIP_CREATE | ZIP_TRUNCATE, &err);
    ASSERT_NE(z, nullptr);
    for (const auto& [name, bytes] : members) {
        zip_source_t* src = zip_source_buffer(z, bytes.data(), bytes.size(), 0);
        const zip_int64_t index = zip_file_add(z, name.c_str(), src, ZIP_FL_OVERWRITE);
        ASSERT_GE(index, 0);
        zip_set_file_compression(z, index, deflate ? ZIP_CM_DEFLATE : ZIP_CM_STORE, 0);
    }
    ASSERT_EQ(zip_close(z), 0);
}

// Two frames in AMASS layout at 120 Hz: the body stands (root turned +90
// degrees about x, as AMASS's z-up world needs), the left elbow bends.
template <class T>
std::vector<std::pair<std::string, std::string>> amass_members(const std::string& descr, int frames = 2)
{
    std::vector<T> poses(frames * 156, T(0)), trans;
    for (int f = 0; f < frames; ++f) {
        poses[f * 156 + 0] = T(std::numbers::pi / 2);      // root: +90 degrees about x
        poses[f * 156 + 3 * 18 + 1] = T(-0.5 - 0.01 * f);  // left elbow about y
        trans.insert(trans.end(), {T(1.0), T(2.0 + 0.01 * f), T(0.9)});
    }
    const std::vector<double> rate{120.0};
    const std::vector<T> betas(16, T(0));
    const std::vector<char32_t> gender{U'n', U'e', U'u', U't', U'r', U'a', U'l'};
    const std::string n = std::to_string(frames);
    return {{"poses.npy", npy(descr, "(" + n + ", 156)", poses)},
            {"trans.npy", npy(descr, "(" + n + ", 3)", trans)},
            {"mocap_framerate.npy", npy("<f8", "()", rate)},
            {"betas.npy", npy(descr, "(16,)", betas)},
            {"gender.npy", npy("<U7", "()", gender)}};
}

std::filesystem::path temp(const std::string& name) { return std::filesystem::path(::testing::TempDir()) / name; }

}  // namespace

TEST(Npy, ParsesShapesAndDtypes)
{
    const std::vector<float> v{1.5f, -2.0f, 3.0f, 4.0f, 5.0f, 6.0f};
    const std::string bytes = npy("<f4", "(2, 3)", v);
    auto a = parse_npy(std::as_bytes(std::span(bytes)), "a.npy");
    ASSERT_TRUE(a) << a.error().message;
    EXPECT_EQ(a->shape, (std::vector<std::size_t>{2, 3}));
    EXPECT_EQ(a->values[1], -2.0);
    const std::vector<double> one{7.0};
    const std::string scalar = npy("<f8", "()", one);
    auto s = parse_npy(std::as_bytes(std::span(scalar)), "s.npy");
    ASSERT_TRUE(s);
    EXPECT_TRUE(s->shape.empty());
    EXPECT_EQ(s->values, std::vector<double>{7.0});
}

TEST(Npy, RejectsBigEndianFortranAndTruncatedData)
{
    const std::vector<double> v{1, 2, 3};
    const std::string big_endian = npy(">f8", "(3,)", v);
    EXPECT_FALSE(parse_npy(std::as_bytes(std::span(big_endian)), "be.npy"));
    std::string fortran = npy("<f8", "(3,)", v);
    fortran.replace(fortran.find("False"), 5, "True ");
    EXPECT_FALSE(parse_npy(std::as_bytes(std::span(fortran)), "f.npy"));
    const std::string full = npy("<f8", "(3,)", v);
    const auto cut = parse_npy(std::as_bytes(std::span(full)).first(full.size() - 4), "cut.npy");
    ASSERT_FALSE(cut);
    EXPECT_NE(cut.error().message.find("cut.npy: at byte offset"), std::string::npos) << cut.error().message;
    EXPECT_NE(cut.error().message.find("truncated"), std::string::npos);
}

class AmassImport : public ::testing::TestWithParam<std::tuple<bool, bool>> {};

TEST_P(AmassImport, ConvertsZUpToTheProjectFrameAndResamplesTo60Hz)
{
    const auto [deflate, doubles] = GetParam();
    const auto path =
        temp(std::string("amass-") + (deflate ? "deflated" : "stored") + (doubles ? "-f8" : "-f4") + ".npz");
    write_npz(path, doubles ? amass_members<double>("<f8", 5) : amass_members<float>("<f4", 5), deflate);
    auto rec = import_amass(path);
    ASSERT_TRUE(rec) << rec.error().message;
    EXPECT_EQ(rec->frame_rate, 60.0);
    ASSERT_EQ(rec->frames.size(), 3u);  // 5 frames at 120 Hz span 1/30 s: 3 frames at 60 Hz
    const LocalPose& pose = rec->frames[1];
    // The AMASS root (+90 about x) in the y-up world is the identity: the body stands upright.
    EXPECT_LT(rotation_angle_between(pose.rotations[0], Eigen::Quaternionf::Identity()), 1e-5f);
    // Pelvis = trans + J0 in z-up, then (x, y, z) -> (x, z, -y). Frame 1 at 60 Hz is source frame 2.
    const Eigen::Vector3f zup(1.0f - 0.001795f, 2.02f - 0.223333f, 0.9f + 0.028219f);
    EXPECT_TRUE(pose.root_position.isApprox(Eigen::Vector3f(zup.x(), zup.z(), -zup.y()), 1e-4f))
        << pose.root_position.transpose();
    // Local joint rotations are frame-independent and pass through (filtered).
    const Eigen::Quaternionf elbow(Eigen::AngleAxisf(-0.52f, Eigen::Vector3f::UnitY()));
    EXPECT_LT(rotation_angle_between(pose.rotations[18], elbow), 1e-3f);
    EXPECT_NE(rec->provenance.find(path.filename().string()), std::string::npos);
}

INSTANTIATE_TEST_SUITE_P(StoredDeflatedF4F8, AmassImport, ::testing::Combine(::testing::Bool(), ::testing::Bool()));

TEST(AmassImportErrors, NameTheFileAndTheField)
{
    const auto missing = temp("no-trans.npz");
    auto members = amass_members<double>("<f8");
    members.erase(members.begin() + 1);
    write_npz(missing, members, false);
    auto r = import_amass(missing);
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("no-trans.npz"), std::string::npos);
    EXPECT_NE(r.error().message.find("trans"), std::string::npos);

    const auto nan = temp("nan.npz");
    members = amass_members<double>("<f8");
    std::vector<double> poses(2 * 156, 0.0);
    poses[156 + 3 * 5] = std::numeric_limits<double>::quiet_NaN();
    members[0] = {"poses.npy", npy("<f8", "(2, 156)", poses)};
    write_npz(nan, members, true);
    r = import_amass(nan);
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("frame 1, joint right_knee: NaN"), std::string::npos) << r.error().message;

    std::ofstream(temp("not-a-zip.npz")) << "hello";
    r = import_amass(temp("not-a-zip.npz"));
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("not-a-zip.npz: cannot open as .npz"), std::string::npos) << r.error().message;
}

// A crafted shape whose element count overflows 64 bits to match the data
// size must be refused before anything is indexed or allocated from it.
TEST(Npy, RefusesAShapeWhoseProductOverflows)
{
    // 2^62 x 4 x 8 bytes wraps to 0 bytes in 64 bits; the data is empty.
    const std::string huge = npy<double>("<f8", "(4611686018427387904, 4)", {});
    const auto overflow = parse_npy(std::as_bytes(std::span(huge)), "poses.npy");
    ASSERT_FALSE(overflow);
    EXPECT_NE(overflow.error().message.find("shape (4611686018427387904, 4) needs more bytes than"), std::string::npos)
        << overflow.error().message;
    // (2^61, 8) of doubles wraps to 0 bytes too, with 16 bytes of data present.
    const std::string wrapping = npy<double>("<f8", "(2305843009213693952, 8)", {1.0, 2.0});
    const auto wrap = parse_npy(std::as_bytes(std::span(wrapping)), "poses.npy");
    EXPECT_FALSE(wrap);
}

TEST(AmassImportErrors, RefusesAnEmptyMotionAndAnAbsurdFrameRate)
{
    const auto empty = temp("empty.npz");
    write_npz(empty, amass_members<double>("<f8", 0), false);
    auto r = import_amass(empty);
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("empty.npz: field poses: no frames"), std::string::npos) << r.error().message;

    for (const double rate : {1e-12, 5e-324, 1e9}) {
        const auto odd = temp("rate.npz");
        auto members = amass_members<double>("<f8");
        members[2] = {"mocap_framerate.npy", npy("<f8", "()", std::vector<double>{rate})};
        write_npz(odd, members, false);
        r = import_amass(odd);
        ASSERT_FALSE(r) << rate;
        EXPECT_NE(r.error().message.find("field mocap_framerate: expected a rate from 1 to 1000 Hz"), std::string::npos)
            << r.error().message;
    }
}

TEST(AmassFloat16, ReadsHalfPrecisionArrays)
{
    // float16 is how some exports save space; it used to read as "arrays missing".
    const auto half = temp("half.npz");
    std::vector<std::uint16_t> poses(2 * 156, 0), trans;
    // 0x3E48 is pi/2 in half precision (1.5703); 0xB800 is -0.5.
    for (int f = 0; f < 2; ++f) {
        poses[f * 156] = 0x3E48;
        poses[f * 156 + 3 * 18 + 1] = 0xB800;
        trans.insert(trans.end(), {0x3C00, 0x4000, 0x3B33});  // 1.0, 2.0, 0.9
    }
    auto members = amass_members<double>("<f8");
    members[0] = {"poses.npy", npy("<f2", "(2, 156)", poses)};
    members[1] = {"trans.npy", npy("<f2", "(2, 3)", trans)};
    write_npz(half, members, true);
    auto r = import_amass(half, 120.0);
    ASSERT_TRUE(r) << r.error().message;
    ASSERT_EQ(r->frames.size(), 2u);
    EXPECT_NEAR(r->frames[0].root_position.x(), 1.0 - 0.001795, 1e-3);
    EXPECT_NEAR(r->frames[0].rotations[18].norm(), 1.0f, 1e-5f);
}

TEST(AmassImportErrors, MessagesSayWhatIsWrongWithAField)
{
    // 60 values a frame (20 joints): the shape, not "2 dimensions".
    const auto narrow = temp("narrow.npz");
    auto members = amass_members<double>("<f8");
    members[0] = {"poses.npy", npy("<f8", "(2, 60)", std::vector<double>(120, 0.0))};
    write_npz(narrow, members, false);
    auto r = import_amass(narrow);
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("field poses: expected shape (N, >= 66) (22 joints x axis-angle), got (2, 60)"),
              std::string::npos)
        << r.error().message;

    // A dtype relia cannot read: the field is named with the reason, not "missing".
    const auto complex = temp("complex.npz");
    members = amass_members<double>("<f8");
    members[1] = {"trans.npy", npy("<c8", "(2, 3)", std::vector<double>(6, 0.0))};
    write_npz(complex, members, false);
    r = import_amass(complex);
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("field trans cannot be read:"), std::string::npos) << r.error().message;
    EXPECT_NE(r.error().message.find("dtype '<c8' is not a numeric dtype relia reads"), std::string::npos)
        << r.error().message;
}

// A member whose zip headers claim 1.9 GB (compressed 1.88 GB, so within
// deflate's ratio) in a 1 kB archive: refused before anything is allocated
// for it (found by fuzz_npz, which ran out of memory on it).
TEST(AmassImportErrors, AMemberClaimingMoreThanTheArchiveHoldsIsRefused)
{
    const auto path = temp("claims.npz");
    write_npz(path, amass_members<double>("<f8"), false);
    std::string bytes;
    {
        std::ifstream in(path, std::ios::binary);
        bytes.assign(std::istreambuf_iterator<char>(in), {});
    }
    // The first member's sizes, in its local header and its central directory entry.
    const auto patch = [&](std::size_t at) {
        const std::uint32_t compressed = 1879048281u, size = 1936028527u;
        std::memcpy(&bytes[at], &compressed, 4);
        std::memcpy(&bytes[at + 4], &size, 4);
    };
    patch(bytes.find(std::string("PK\x03\x04", 4)) + 18);
    patch(bytes.find(std::string("PK\x01\x02", 4)) + 20);
    std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
    const auto r = import_amass(path);
    ASSERT_FALSE(r);
    EXPECT_NE(
        r.error().message.find("claims.npz:poses.npy: member claims 1879048281 compressed bytes in an archive of"),
        std::string::npos)
        << r.error().message;
}
