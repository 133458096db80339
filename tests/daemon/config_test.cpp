// SPDX-License-Identifier: Apache-2.0
#include "relia/daemon/config.hpp"

#include "relia/core/file_io.hpp"
#include "relia/daemon/calibration_file.hpp"
#include "relia/model/weights.hpp"

#include <gtest/gtest.h>

#include <sys/stat.h>

#include <fstream>

namespace relia::daemon {
namespace {

std::string error_of(const std::string& text)
{
    const Result<DaemonConfig> config = parse_config(text, "test.toml");
    EXPECT_FALSE(config.ok()) << "accepted:\n" << text;
    return config.ok() ? std::string() : config.error().message;
}

constexpr const char* kMinimal = R"(
[sources.replay]
driver = "replay"
[roles.head]
source = "replay"
)";

TEST(Config, ExampleFileIsTheBuiltInDefault)
{
    const Result<DaemonConfig> file = load_config(RELIA_EXAMPLE_CONFIG);
    ASSERT_TRUE(file.ok()) << file.error().message;
    const DaemonConfig defaults = default_config();
    EXPECT_EQ(file->frame_rate, defaults.frame_rate);
    EXPECT_EQ(file->published_rate(), defaults.published_rate());
    EXPECT_EQ(file->weight_precision, defaults.weight_precision);
    EXPECT_FLOAT_EQ(file->height, 1.63f);
    EXPECT_EQ(file->grounding, defaults.grounding);
    EXPECT_EQ(file->floor_height, defaults.floor_height);
    EXPECT_EQ(file->output.name, defaults.output.name);
    EXPECT_EQ(file->output.mode, 0640u);
    EXPECT_EQ(file->output.slots, defaults.output.slots);
    ASSERT_EQ(file->sources.size(), 1u);
    EXPECT_EQ(file->sources[0].replay()->file, defaults.sources[0].replay()->file);
    EXPECT_EQ(file->configured_mask(), defaults.configured_mask());
    EXPECT_EQ(file->configured_mask(), 0b0111u);
    EXPECT_EQ(file->log_level, LogLevel::Info);
    // The defaults have no outputs besides the shared memory, so the example
    // starts under the system service too (which has no XDG_RUNTIME_DIR).
    EXPECT_TRUE(file->outputs.empty());
    EXPECT_EQ(defaults.outputs.size(), 0u);
}

TEST(Config, ReadsEveryKey)
{
    const Result<DaemonConfig> config = parse_config(R"(
log_level = "debug"
frame_rate = 90
output_rate = 120
height = 1.80
grounding = false
floor_height = -0.4
model = "/opt/m.rlw"
weight_precision = "fp16"
max_tracker_distance = 5
[output]
name = "body-2"
mode = "0640"
group = "video"
slots = 8
[realtime]
enabled = false
priority = 40
lock_memory = false
[sources.rec]
driver = "replay"
file = "/tmp/x.rrec"
loop = false
loss = "prolonged:40"
seed = 9
[roles.pelvis]
source = "rec"
sensor = "pelvis"
offset_position = [0.0, 0.1, 0.0]
offset_rotation = [90, 0, 0]
)",
                                                     "test.toml");
    ASSERT_TRUE(config.ok()) << config.error().message;
    EXPECT_EQ(config->log_level, LogLevel::Debug);
    EXPECT_EQ(config->frame_rate, 90.0);
    EXPECT_EQ(config->published_rate(), 120.0);
    EXPECT_FLOAT_EQ(config->height, 1.8f);
    EXPECT_FALSE(config->grounding);
    EXPECT_FLOAT_EQ(config->floor_height, -0.4f);
    EXPECT_EQ(config->model, "/opt/m.rlw");
    EXPECT_EQ(config->weight_precision, model::WeightPrecision::Float16);
    EXPECT_FLOAT_EQ(config->max_tracker_distance, 5.0f);
    EXPECT_EQ(config->output.name, "body-2");
    EXPECT_EQ(config->output.mode, 0640u);
    EXPECT_EQ(config->output.group, "video");
    EXPECT_EQ(config->output.slots, 8u);
    EXPECT_FALSE(config->realtime.enabled);
    EXPECT_EQ(config->realtime.priority, 40);
    EXPECT_FALSE(config->realtime.lock_memory);
    ASSERT_EQ(config->sources.size(), 1u);
    const ReplaySettings* replay = config->sources[0].replay();
    ASSERT_NE(replay, nullptr);
    EXPECT_EQ(replay->file, "/tmp/x.rrec");
    EXPECT_FALSE(replay->loop);
    EXPECT_EQ(replay->loss, "prolonged:40");
    EXPECT_EQ(replay->seed, 9u);
    EXPECT_EQ(config->configured_mask(), 0b1000u);
    const RoleBinding& pelvis = *config->roles[3];
    EXPECT_EQ(pelvis.source, 0);
    EXPECT_EQ(pelvis.sensor, TrackerRole::Pelvis);
    EXPECT_TRUE(pelvis.offset.position.isApprox(Eigen::Vector3f(0, 0.1f, 0)));
    // 90 degrees about x takes +y to +z.
    EXPECT_TRUE((pelvis.offset.orientation * Eigen::Vector3f::UnitY()).isApprox(Eigen::Vector3f::UnitZ(), 1e-5f));
}

TEST(Config, APelvisRolePicksTheShippedPelvisModelUnlessAModelIsNamed)
{
    DaemonConfig config = default_config();
    ASSERT_FALSE(config.roles[static_cast<int>(TrackerRole::Pelvis)]);
    EXPECT_EQ(config.model_file(), model::default_weights_path());
    config.roles[static_cast<int>(TrackerRole::Pelvis)] = RoleBinding{0, TrackerRole::Pelvis, -1, {}};
    EXPECT_EQ(config.model_file(), model::default_pelvis_weights_path());
    const Result<model::Weights> shipped = model::read_weights(config.model_file());
    ASSERT_TRUE(shipped) << shipped.error().message;
    EXPECT_EQ(shipped->config.trackers, 4u);
    config.model = "/opt/m.rlw";
    EXPECT_EQ(config.model_file(), "/opt/m.rlw");
}

TEST(Config, UnknownKeysNameTheKeyAndLine)
{
    EXPECT_EQ(
        error_of("hieght = 1.7\n" + std::string(kMinimal)),
        "test.toml:1: unknown key 'hieght' (known here: log_level, frame_rate, output_rate, height, grounding, "
        "floor_height, calibration_file, model, weight_precision, max_tracker_distance, output, outputs, realtime, "
        "sources, roles)");
    EXPECT_NE(
        error_of(std::string(kMinimal) + "[output]\nnmae = \"x\"\n").find("test.toml:7: unknown key 'output.nmae'"),
        std::string::npos);
    EXPECT_NE(error_of(std::string(kMinimal) + "[roles.lefthand]\nsource = \"replay\"\n")
                  .find("test.toml:6: unknown key 'roles.lefthand'"),
              std::string::npos);
    EXPECT_NE(error_of(std::string(kMinimal) + "offset = [1, 2, 3]\n").find("unknown key 'roles.head.offset'"),
              std::string::npos);
}

TEST(Config, BadValuesNameTheKeyLineAndValue)
{
    EXPECT_EQ(error_of(std::string("height = 17\n") + kMinimal),
              "test.toml:1: 'height' must be a number from 0.5 to 2.5 m (got 17)");
    EXPECT_EQ(error_of(std::string("frame_rate = \"fast\"\n") + kMinimal),
              "test.toml:1: 'frame_rate' must be a number from 1 to 1000 Hz (got 'fast')");
    EXPECT_EQ(error_of(std::string("log_level = \"loud\"\n") + kMinimal),
              "test.toml:1: 'log_level' must be one of error, warning, info, debug (got \"loud\")");
    EXPECT_EQ(error_of(std::string(kMinimal) + "[output]\nmode = \"0666\"\n"),
              "test.toml:7: 'output.mode' must let only the daemon write: no group or other w (got \"0666\")");
    // A group member who may write could forge poses or redirect the daemon's writes.
    EXPECT_EQ(error_of(std::string(kMinimal) + "[output]\nmode = \"0660\"\n"),
              "test.toml:7: 'output.mode' must let only the daemon write: no group or other w (got \"0660\")");
    // Octal digits only: no spaces, signs or other text that strtoul would take.
    for (const char* mode : {" 0640", "+0640", "-0640", "0640 ", "06400"})
        EXPECT_EQ(
            error_of(std::string(kMinimal) + "[output]\nmode = \"" + mode + "\"\n"),
            std::string("test.toml:7: 'output.mode' must be an octal mode such as \"0640\" (got \"") + mode + "\")")
            << mode;
    EXPECT_EQ(error_of(std::string(kMinimal) + "[output]\nslots = 2.5\n"),
              "test.toml:7: 'output.slots' must be a number from 4 to 4096 (got 2.5)");
    for (const char* dots : {".", ".."})
        EXPECT_EQ(error_of(std::string(kMinimal) + "[output]\nname = \"" + dots + "\"\n"),
                  std::string("test.toml:7: 'output.name' must be 1-59 letters, digits, '-', '_' or '.', and not . or "
                              "..") +
                      " (got \"" + dots + "\")");
    EXPECT_EQ(
        error_of(std::string(kMinimal) + "[output]\nname = \"../etc\"\n"),
        "test.toml:7: 'output.name' must be 1-59 letters, digits, '-', '_' or '.', and not . or .. (got \"../etc\")");
    EXPECT_EQ(error_of(std::string(kMinimal) + "[realtime]\nenabled = 1\n"),
              "test.toml:7: 'realtime.enabled' must be true or false (got 1)");
    EXPECT_NE(error_of(std::string(kMinimal) + "offset_position = [0, 0]\n")
                  .find("test.toml:6: 'roles.head.offset_position' must be three numbers"),
              std::string::npos);
    EXPECT_NE(
        error_of("[sources.replay]\ndriver = \"replay\"\nloss = \"sometimes\"\n[roles.head]\nsource = \"replay\"\n")
            .find("test.toml:3: 'sources.replay.loss' "),
        std::string::npos);
    EXPECT_EQ(error_of("[sources.kinect]\ndriver = \"kinect\"\n[roles.head]\nsource = \"kinect\"\n"),
              "test.toml:2: 'sources.kinect.driver' must be one of replay, hydra, wintracker, latus, can, solarxr "
              "(got \"kinect\")");
    // The runtime's devices come through the SolarXR server, and there is no pelvis among them.
    EXPECT_EQ(error_of("[sources.runtime]\ndriver = \"solarxr\"\n[roles.head]\nsource = \"runtime\"\n"),
              "test.toml: [sources.runtime] reads the runtime's headset and controllers through the SolarXR "
              "server: add [outputs.solarxr] with enabled = true");
    EXPECT_EQ(error_of("[outputs.solarxr]\nenabled = true\n[sources.runtime]\ndriver = \"solarxr\"\n"
                       "[roles.pelvis]\nsource = \"runtime\"\n"),
              "test.toml: [roles.pelvis] 'sensor' is head, left_hand or right_hand for a solarxr source (the "
              "runtime reports a headset and two controllers)");
}

TEST(Config, HardwareSourcesAndTheirSensors)
{
    const Result<DaemonConfig> config = parse_config(R"(
[sources.hydra]
driver = "hydra"
device = "/dev/hidraw3"
base_position = [0.0, 0.8, 0.4]
base_rotation = [0.0, 180.0, 0.0]
[sources.bus]
driver = "can"
interface = "can1"
base_id = 0x400
[roles.left_hand]
source = "hydra"
sensor = 0
[roles.right_hand]
source = "hydra"
sensor = 1
[roles.head]
source = "bus"
sensor = 5
)",
                                                     "test.toml");
    ASSERT_TRUE(config.ok()) << config.error().message;
    ASSERT_EQ(config->sources.size(), 2u);
    const int hydra_index = config->sources[0].name == "hydra" ? 0 : 1;
    const drivers::DeviceOptions& hydra = *config->sources[hydra_index].device();
    EXPECT_EQ(hydra.kind, drivers::DeviceKind::Hydra);
    EXPECT_EQ(hydra.where, "/dev/hidraw3");
    EXPECT_FLOAT_EQ(hydra.placement.base.position.y(), 0.8f);
    EXPECT_NEAR((hydra.placement.base.orientation * Eigen::Vector3f::UnitZ()).z(), -1.0f, 1e-5f);
    const drivers::DeviceOptions& bus = *config->sources[1 - hydra_index].device();
    EXPECT_EQ(bus.kind, drivers::DeviceKind::Can);
    EXPECT_EQ(bus.where, "can1");
    EXPECT_EQ(bus.can_base_id, 0x400u);
    EXPECT_EQ(config->roles[1]->device_sensor, 0);
    EXPECT_EQ(config->roles[2]->device_sensor, 1);
    EXPECT_EQ(config->roles[0]->device_sensor, 5);
    EXPECT_EQ(config->roles[0]->source, 1 - hydra_index);
}

TEST(Config, HardwareSourceErrorsSayWhatFits)
{
    const std::string hydra = "[sources.hydra]\ndriver = \"hydra\"\n";
    EXPECT_EQ(
        error_of(hydra + "[roles.head]\nsource = \"hydra\"\nsensor = 2\n"),
        "test.toml:5: 'roles.head.sensor' must be a sensor number of the Razer Hydra (USB HID 1532:0300), 0 to 1");
    EXPECT_EQ(
        error_of(hydra + "[roles.head]\nsource = \"hydra\"\nsensor = \"head\"\n"),
        "test.toml:5: 'roles.head.sensor' must be a sensor number of the Razer Hydra (USB HID 1532:0300), 0 to 1");
    EXPECT_EQ(error_of(hydra + "[roles.head]\nsource = \"hydra\"\n"),
              "test.toml: [roles.head] needs 'sensor': it must be a sensor number of the Razer Hydra (USB HID "
              "1532:0300), 0 to 1");
    EXPECT_EQ(error_of(hydra + "loop = true\n[roles.head]\nsource = \"hydra\"\nsensor = 0\n"),
              "test.toml:3: unknown key 'sources.hydra.loop' (known here: driver, max_sample_age_ms, "
              "max_tracker_distance, play_space_centre, device, base_position, base_rotation, recording)");
    EXPECT_EQ(error_of(hydra + "recording = \"/nonexistent.rdev\"\n[roles.head]\nsource = \"hydra\"\nsensor = 0\n"),
              "test.toml:3: 'sources.hydra.recording' names a file that does not exist (got \"/nonexistent.rdev\")");
    EXPECT_EQ(error_of("[sources.c]\ndriver = \"can\"\nbase_id = 4000\n[roles.head]\nsource = \"c\"\nsensor = 0\n"),
              "test.toml:3: 'sources.c.base_id' must be a number from 0 to 2016 (got 4000)");
    EXPECT_EQ(error_of("[sources.l]\ndriver = \"latus\"\n[roles.head]\nsource = \"l\"\nsensor = 0\n"),
              "test.toml:5: 'roles.head.sensor' must be a sensor number of the Polhemus Liberty Latus (USB "
              "0f44:ff20), 1 to 15");
}

TEST(Config, RolesMustNameASource)
{
    EXPECT_EQ(error_of("[sources.replay]\ndriver = \"replay\"\n[roles.head]\nsource = \"hmd\"\n"),
              "test.toml:4: 'roles.head.source' must name a [sources.NAME] table (have: replay), got \"hmd\"");
    EXPECT_EQ(error_of("[sources.replay]\ndriver = \"replay\"\n[roles.head]\nsensor = \"head\"\n"),
              "test.toml: [roles.head] needs 'source': it must name a [sources.NAME] table (have: replay)");
    EXPECT_EQ(error_of("[sources.replay]\ndriver = \"replay\"\n"),
              "test.toml: no tracker role is fed: add a [roles.head] table (and others) naming a source");
    EXPECT_EQ(error_of("[sources.replay]\ndriver = \"replay\"\n[roles.head]\nsource = \"replay\"\nsensor = \"hat\"\n"),
              "test.toml:5: 'roles.head.sensor' must be one of head, left_hand, right_hand, pelvis for a replay "
              "source (got \"hat\")");
}

TEST(Config, SyntaxErrorsNameTheLine)
{
    const std::string message = error_of("height = 1.7\n[output\nname = \"x\"\n");
    EXPECT_EQ(message.rfind("test.toml:2: ", 0), 0u) << message;
}

TEST(Config, MissingFileSaysSo)
{
    const Result<DaemonConfig> config = load_config("/nonexistent/reliad.toml");
    ASSERT_FALSE(config.ok());
    EXPECT_NE(config.error().message.find("/nonexistent/reliad.toml"), std::string::npos);
}

}  // namespace
}  // namespace relia::daemon

namespace relia::daemon {
namespace {

// The distance limit is measured from each source's play-space centre, with
// the source's own limit where it sets one (0: none), the top-level one otherwise.
TEST(Config, TheDistanceLimitIsPerSourceFromItsPlaySpaceCentre)
{
    const Result<DaemonConfig> config = parse_config(R"(
max_tracker_distance = 40
[sources.arena]
driver = "replay"
play_space_centre = [30.0, 0.0, -5.0]
max_tracker_distance = 20
[sources.hands]
driver = "replay"
[sources.free]
driver = "replay"
max_tracker_distance = 0
[roles.head]
source = "arena"
[roles.left_hand]
source = "hands"
[roles.right_hand]
source = "free"
)",
                                                     "test.toml");
    ASSERT_TRUE(config.ok()) << config.error().message;
    const model::InputCalibration calibration = config->input_calibration();
    EXPECT_TRUE(calibration.limits[0].centre.isApprox(Eigen::Vector3f(30.0f, 0.0f, -5.0f)));
    EXPECT_EQ(calibration.limits[0].max_distance, 20.0f);
    EXPECT_EQ(calibration.limits[1].max_distance, 40.0f);
    EXPECT_EQ(calibration.limits[2].max_distance, 0.0f);
    EXPECT_EQ(default_config().input_calibration().limits[0].max_distance, kDefaultMaxTrackerDistance);

    // 45 m from the room's origin but 15 m from the arena's centre: good; 25 m from it: too far.
    const model::InputStage stage(calibration);
    std::array<TrackerSample, kTrackerRoleCount> samples{};
    for (auto& s : samples) s.flags = kTrackerValid;
    samples[0].pose.position = Eigen::Vector3f(45.0f, 1.6f, -5.0f);
    samples[1].pose.position = Eigen::Vector3f(39.0f, 1.0f, 0.0f);
    samples[2].pose.position = Eigen::Vector3f(900.0f, 1.0f, 0.0f);  // no limit for this source
    model::TrackerInput input;
    model::PlacedTrackers placed;
    stage.apply(samples, input, placed);
    EXPECT_EQ(input.valid_mask, 0b111u);
    samples[0].pose.position = Eigen::Vector3f(55.0f, 1.6f, -5.0f);
    samples[1].pose.position = Eigen::Vector3f(41.0f, 1.0f, 0.0f);
    samples[2].pose.orientation.coeffs() << 0, 0, 0, 0;
    stage.apply(samples, input, placed);
    EXPECT_EQ(input.valid_mask, 0u);
    EXPECT_EQ(placed.refusals[0], Refusal::TooFar);
    EXPECT_EQ(placed.refusals[1], Refusal::TooFar);
    EXPECT_EQ(placed.refusals[2], Refusal::NotARotation);
}

}  // namespace
}  // namespace relia::daemon

namespace relia::daemon {
namespace {

// The calibration file: what reliad saves is what it reads back (to the
// printed precision), it applies to the input stage over the configuration,
// and a bad one names the file, the line and the key.
TEST(CalibrationFile, SavedIsReadBackAppliedAndABadOneNamesTheKey)
{
    const std::filesystem::path dir = std::filesystem::temp_directory_path() / "relia-calibration-file-test";
    std::filesystem::remove_all(dir);
    model::Calibration calibration;
    calibration.height = 1.83f;
    calibration.floor_height = -0.25f;
    calibration.turns[0] = Eigen::AngleAxisf(3.14159265f, Eigen::Vector3f::UnitY());
    calibration.turns[1] = Eigen::AngleAxisf(0.3f, Eigen::Vector3f(1, 2, 3).normalized());
    calibration.measured_mask = kBothHands | role_bit(TrackerRole::Head);
    calibration.offsets[0] = Eigen::Vector3f(0.01f, -0.035f, 0.02f);  // from the second pose
    calibration.offsets[2] = Eigen::Vector3f(-0.04f, 0.0f, 0.015f);
    calibration.offset_mask = role_bit(TrackerRole::Head) | role_bit(TrackerRole::RightHand);
    const std::filesystem::path file = dir / "state" / "calibration.toml";
    ASSERT_TRUE(save_calibration(file, calibration));
    const Result<std::optional<model::Calibration>> read = load_calibration(file);
    ASSERT_TRUE(read && *read) << (read ? "no file" : read.error().message);
    EXPECT_NEAR((*read)->height, 1.83f, 1e-4f);
    EXPECT_NEAR((*read)->floor_height, -0.25f, 1e-4f);
    EXPECT_EQ((*read)->measured_mask, calibration.measured_mask);
    for (int r = 0; r < 3; ++r) EXPECT_LT((*read)->turns[r].angularDistance(calibration.turns[r]), 1e-3f) << r;
    EXPECT_EQ((*read)->offset_mask, calibration.offset_mask);
    for (int r = 0; r < 3; ++r) EXPECT_LT(((*read)->offsets[r] - calibration.offsets[r]).norm(), 1e-4f) << r;

    // Through the configuration: the height and floor replaced, the offsets turned.
    Result<DaemonConfig> config = parse_config("calibration_file = \"" + file.string() +
                                                   "\"\nheight = 1.6\nfloor_height = 0.1\n"
                                                   "[roles.head]\nsource = \"replay\"\n[sources.replay]\n"
                                                   "driver = \"replay\"\n",
                                               "reliad.toml");
    ASSERT_TRUE(config) << config.error().message;
    EXPECT_EQ(config->calibration_path(), file);
    ASSERT_TRUE(attach_calibration(*config));
    EXPECT_FLOAT_EQ(config->body_height(), (*read)->height);
    EXPECT_FLOAT_EQ(config->floor(), (*read)->floor_height);
    EXPECT_NEAR(config->input_calibration().height, 1.83f, 1e-4f);
    EXPECT_LT(config->input_calibration().offsets[0].orientation.angularDistance(calibration.turns[0]), 1e-3f);
    // The offset is where the joint is in the configured joint's frame (here the device's): moved, not turned.
    EXPECT_LT((config->input_calibration().offsets[0].position - calibration.offsets[0]).norm(), 1e-4f);
    EXPECT_EQ(config->input_calibration(false).offsets[0].position, Eigen::Vector3f::Zero());
    EXPECT_FLOAT_EQ(config->input_calibration(false).height, 1.6f);  // without it: the configuration's

    // A missing file is no calibration; a bad one says where and leaves it out.
    EXPECT_FALSE(*load_calibration(dir / "none.toml"));
    ASSERT_TRUE(write_file_atomically(
        file, std::as_bytes(std::span(std::string_view("height = 1.8\n[turns]\nhead = [0, 1]\n")))));
    const Result<std::optional<model::Calibration>> bad = load_calibration(file);
    ASSERT_FALSE(bad);
    EXPECT_NE(bad.error().message.find(file.string() + ":3: 'turns.head' must be three numbers"), std::string::npos)
        << bad.error().message;
    const Status attached = attach_calibration(*config);
    EXPECT_FALSE(attached);
    EXPECT_FALSE(config->calibration);
    EXPECT_NE(attached.error().message.find("running uncalibrated"), std::string::npos);
    // An offset that would move a joint farther than any tracker sits from it.
    ASSERT_TRUE(write_file_atomically(
        file, std::as_bytes(std::span(std::string_view("height = 1.8\n[offsets]\nleft_hand = [0.2, 0.2, 0.2]\n")))));
    const Result<std::optional<model::Calibration>> far = load_calibration(file);
    ASSERT_FALSE(far);
    EXPECT_NE(far.error().message.find(file.string() + ":3: 'offsets.left_hand' must move the joint 0.3 m at most"),
              std::string::npos)
        << far.error().message;
    std::filesystem::remove_all(dir);
}

// A calibration folder another user may write in lets them swap the file
// under reliad (or plant links in it): reliad refuses to save there, and says
// what to do. A file over 1 MiB is refused before it is read.
TEST(CalibrationFile, NotSavedInAFolderOthersMayWriteInNorReadWhenHuge)
{
    const std::filesystem::path dir = std::filesystem::temp_directory_path() / "relia-calibration-shared-test";
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    ASSERT_EQ(chmod(dir.c_str(), 01777), 0);  // like /tmp
    model::Calibration calibration;
    calibration.height = 1.8f;
    const Status saved = save_calibration(dir / "calibration.toml", calibration);
    ASSERT_FALSE(saved);
    EXPECT_NE(saved.error().message.find("not saving the calibration: " + dir.string() + " must be a folder of uid"),
              std::string::npos)
        << saved.error().message;
    EXPECT_NE(saved.error().message.find("chmod go-w"), std::string::npos);
    EXPECT_FALSE(std::filesystem::exists(dir / "calibration.toml"));

    ASSERT_EQ(chmod(dir.c_str(), 0755), 0);
    ASSERT_TRUE(save_calibration(dir / "calibration.toml", calibration));
    std::ofstream(dir / "calibration.toml", std::ios::app) << std::string(std::size_t{1} << 20, '#');
    const auto huge = load_calibration(dir / "calibration.toml");
    ASSERT_FALSE(huge);
    EXPECT_NE(huge.error().message.find("more than the 1 MiB"), std::string::npos) << huge.error().message;
    std::filesystem::remove_all(dir);
}

// A relative calibration_file passed --check but could never be saved: it is refused where it is read.
TEST(Config, ARelativeCalibrationFileIsRefused)
{
    const auto relative = parse_config("calibration_file = \"state/calibration.toml\"\n", "reliad.toml");
    ASSERT_FALSE(relative);
    EXPECT_EQ(relative.error().message,
              "reliad.toml:1: 'calibration_file' must be an absolute path (got \"state/calibration.toml\"); leave it "
              "out for the state folder's calibration.toml");
}

// The user service's configuration is what its unit says: the runtime's
// headset and controllers in, SolarXR out, the rest the built-in defaults.
TEST(Config, TheUserServicesConfigurationIsTheRuntimesDevicesToSolarxr)
{
    const Result<DaemonConfig> config = load_config(RELIA_USER_SERVICE_CONFIG);
    ASSERT_TRUE(config) << config.error().message;
    ASSERT_NE(config->solarxr(), nullptr);
    ASSERT_EQ(config->sources.size(), 1u);
    EXPECT_TRUE(config->sources[0].runtime());
    EXPECT_EQ(config->configured_mask(), kHeadAndHands);
    EXPECT_FALSE(config->realtime.lock_memory);
    EXPECT_EQ(config->output.name, default_config().output.name);
    EXPECT_TRUE(config->calibration_file.empty());
}

}  // namespace
}  // namespace relia::daemon
