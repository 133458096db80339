// SPDX-License-Identifier: Apache-2.0
#include "relia/train/trainer.hpp"

#include "relia/core/file_io.hpp"
#include "relia/core/random.hpp"
#include "relia/core/rotations.hpp"
#include "relia/eval/metrics.hpp"
#include "relia/model/animator.hpp"
#include "relia/model/features.hpp"
#include "relia/model/weights.hpp"
#include "relia/replay/loss.hpp"
#include "relia/replay/recording.hpp"
#include "relia/train/initial_weights.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <random>
#include <span>
#include <sstream>

namespace relia::train {
namespace fs = std::filesystem;
namespace {

constexpr double kLossWeights[5] = {0.02, 1.0, 1.0, 1.0, 0.5};  // ori, rot, SMPL pos, decoded pos, velocity

struct Batch {
    SequenceInput features;         // every frame, for the network
    SequenceInput input;            // the predicted frames' canonical frames (features unused)
    torch::Tensor truth_sixd;       // [B, L, 22, 6] local 6D, root in the canonical frame
    torch::Tensor truth_canonical;  // [B, L, 22, 3]
    torch::Tensor truth_world;      // [B, L, 22, 3]
    torch::Tensor scale;            // [B, 1, 1]: each sequence's body size against the mean shape
};

// Sequences of `length` frames, each augmented as drawn; the truth (and the
// canonical frames) are of the last length - context, the ones the network
// predicts. Forward kinematics runs here, per sequence, on the augmented pose.
// The network is fed through the dropout bridge where it runs behind one: the windowed baseline does not.
bool fed_through_bridge(const TrainOptions& o) { return o.dropout_bridge && !o.windowed; }

// `o` gives the batch size, the loss simulation and the augmentation; `length`
// is the frames per sequence, the network's `context` and the predicted ones.
Batch make_batch(const std::vector<const Clip*>& clips, const std::vector<double>& cumulative, const TrainOptions& o,
                 int length, int context, int trackers, std::mt19937_64& rng)
{
    const int batch = o.batch;
    const double p = o.instantaneous_p, p_max = o.instantaneous_p_max;
    const int features = model::feature_count(trackers);
    std::vector<float> f(static_cast<std::size_t>(batch) * length * features), rot(batch * length * 9),
        origin(batch * length * 3), sixd(batch * length * 22 * 6), canonical(batch * length * 22 * 3),
        world(batch * length * 22 * 3), scales(batch);
    std::vector<LocalPose> resampled(length);
    GlobalPose g;
    // The same input path as reliad and the evaluation: the body is the
    // augmented size already, so the stage's height is the mean shape's.
    const model::InputStage stage;
    model::TrackerInput in;
    model::PlacedTrackers placed;
    for (int b = 0; b < batch; ++b) {
        const double u = uniform01(rng) * cumulative.back();
        const std::size_t c = std::upper_bound(cumulative.begin(), cumulative.end(), u) - cumulative.begin();
        const Clip& clip = *clips[std::min(c, clips.size() - 1)];
        const SequenceAugmentation a = SequenceAugmentation::draw(o.augmentation, rng);
        const int needed = source_frames_for(length, a.speed);
        const std::size_t start = static_cast<std::size_t>(uniform01(rng) * (clip.frames.size() - needed + 1));
        change_speed(std::span(clip.frames).subspan(start, needed), a.speed, resampled);
        const Skeleton skeleton(a.scale);
        scales[b] = a.scale;
        const double sequence_p = p_max > p ? p + (p_max - p) * uniform01(rng) : p;
        std::vector<std::uint8_t> lost = replay::training_loss(length, sequence_p, rng, o.loss_returns);
        // A session's network starts at its first head pose (model/features.hpp): so does a sequence.
        lost[0] &= static_cast<std::uint8_t>(~role_bit(TrackerRole::Head));
        TrainingFeed feed(trackers, fed_through_bridge(o));
        for (int t = 0; t < length; ++t) {
            const std::size_t i = static_cast<std::size_t>(b) * length + t;
            const LocalPose local = a.apply(resampled[t]);
            skeleton.forward(local, g);
            std::array<TrackerSample, kTrackerRoleCount> samples{};
            for (int r = 0; r < trackers; ++r)
                samples[r] = {a.tracker(r, g.joint(kTrackerJoint[r])), (lost[t] & role_bit(r)) ? 0u : kTrackerValid};
            stage.apply(samples, in, placed);
            model::CanonicalFrame frame;
            feed.push(in, f.data() + i * features, frame);
            const Eigen::Matrix3f rc = frame.rotation();
            Eigen::Map<Eigen::Matrix<float, 3, 3, Eigen::RowMajor>>(rot.data() + i * 9) = rc;
            Eigen::Map<Eigen::Vector3f>(origin.data() + i * 3) = frame.origin;
            for (int j = 0; j < kJointCount; ++j) {
                Eigen::Matrix3f r = local.rotations[j].toRotationMatrix();
                if (j == 0) r = rc.transpose() * g.rotations[0].toRotationMatrix();
                Eigen::Map<Vec6<float>>(sixd.data() + (i * 22 + j) * 6) = relia::sixd_from_matrix(r);
                Eigen::Map<Eigen::Vector3f>(canonical.data() + (i * 22 + j) * 3) =
                    rc.transpose() * (g.positions[j] - frame.origin);
                Eigen::Map<Eigen::Vector3f>(world.data() + (i * 22 + j) * 3) = g.positions[j];
            }
        }
    }
    const auto tensor = [](std::vector<float>& v, std::vector<std::int64_t> shape) {
        return torch::from_blob(v.data(), shape, torch::kFloat32).clone();
    };
    const int predicted = length - context;
    const auto last = [&](torch::Tensor t) { return t.narrow(1, context, predicted).contiguous(); };
    const torch::Tensor rotation = tensor(rot, {batch, length, 3, 3}),
                        frame_origin = tensor(origin, {batch, length, 3});
    return {{tensor(f, {batch, length, features}), rotation, frame_origin},
            {torch::Tensor(), last(rotation), last(frame_origin)},
            last(tensor(sixd, {batch, length, 22, 6})),
            last(tensor(canonical, {batch, length, 22, 3})),
            last(tensor(world, {batch, length, 22, 3})),
            tensor(scales, {batch, 1, 1})};
}

// Joint positions from local rotations [B, L, 22, 3, 3] with the root at `root` [B, L, 3], the
// mean shape's bone offsets scaled by each sequence's `scale` [B, 1, 1].
torch::Tensor forward_kinematics(const torch::Tensor& rotations, const torch::Tensor& root,
                                 const torch::Tensor& offsets, const torch::Tensor& scale)
{
    std::vector<torch::Tensor> global(kJointCount), position(kJointCount);
    global[0] = rotations.select(2, 0);
    position[0] = root;
    for (int j = 1; j < kJointCount; ++j) {
        const int parent = kParents[j];
        global[j] = torch::matmul(global[parent], rotations.select(2, j));
        position[j] = position[parent] + scale * torch::matmul(global[parent], offsets[j]);
    }
    return torch::stack(position, 2);
}

constexpr std::string_view kContactHeadWord = "contact-head";  // config.txt: the run's network has one

std::string config_line(const model::NetworkConfig& c, bool contact_head)
{
    return c.name + " " + std::to_string(c.trackers) + " " + std::to_string(c.width) + " " + std::to_string(c.layers) +
           " " + std::to_string(c.heads) + " " + std::to_string(c.ffn_width) +
           (contact_head ? " " + std::string(kContactHeadWord) : "");
}

std::string config_line(const WindowedConfig& c)
{
    return "window " + std::to_string(c.trackers) + " " + std::to_string(c.window) + " " + std::to_string(c.width) +
           " " + std::to_string(c.layers) + " " + std::to_string(c.heads) + " " + std::to_string(c.ffn_width);
}

// What the trainer trains: either network, seen the same way.
class Trainable {
public:
    virtual ~Trainable() = default;
    virtual SequenceOutput forward(const SequenceInput& input) const = 0;
    virtual std::vector<torch::Tensor>& parameters() = 0;
    // Frames of features before the first predicted one.
    virtual int context() const = 0;
    virtual int trackers() const = 0;
    virtual std::string config_line() const = 0;
    // Whether parameters()[i] is part of the body network (not the contact head).
    virtual bool is_body_parameter(std::size_t i) const = 0;
    // A snapshot that steps frames, for validation.
    virtual std::unique_ptr<model::FrameModel> frame_model() const = 0;
};

class ReliaTrainable final : public Trainable {
public:
    ReliaTrainable(const model::NetworkConfig& config, bool contact_head) : net_(config, contact_head) {}
    SequenceOutput forward(const SequenceInput& input) const override { return net_.forward(input); }
    std::vector<torch::Tensor>& parameters() override { return net_.parameters(); }
    int context() const override { return 0; }
    int trackers() const override { return static_cast<int>(net_.config().trackers); }
    std::string config_line() const override { return train::config_line(net_.config(), net_.has_contact_head()); }
    bool is_body_parameter(std::size_t i) const override { return !net_.is_contact_parameter(i); }
    std::unique_ptr<model::FrameModel> frame_model() const override
    {
        return std::make_unique<model::Animator>(net_.to_weights());
    }

private:
    TorchNetwork net_;
};

class WindowedTrainable final : public Trainable {
public:
    explicit WindowedTrainable(const WindowedConfig& config) : net_(config) {}
    SequenceOutput forward(const SequenceInput& input) const override { return net_.forward(input); }
    std::vector<torch::Tensor>& parameters() override { return net_.parameters(); }
    int context() const override { return static_cast<int>(net_.config().window) - 1; }
    int trackers() const override { return static_cast<int>(net_.config().trackers); }
    std::string config_line() const override { return train::config_line(net_.config()); }
    bool is_body_parameter(std::size_t) const override { return true; }
    std::unique_ptr<model::FrameModel> frame_model() const override
    {
        WindowedNetwork copy(net_.config());
        torch::NoGradGuard no_grad;
        for (std::size_t i = 0; i < copy.parameters().size(); ++i) copy.parameters()[i].copy_(net_.parameters()[i]);
        return std::make_unique<WindowedAnimator>(std::move(copy));
    }

private:
    WindowedNetwork net_;
};

// Sequences [from, from + count) of a batch: one rank's share of the global batch.
Batch slice(const Batch& b, std::int64_t from, std::int64_t count)
{
    // (A batch's input carries no features: an empty tensor stays empty.)
    const auto part = [&](const torch::Tensor& t) { return t.numel() == 0 ? t : t.narrow(0, from, count); };
    return {{part(b.features.features), part(b.features.rotation), part(b.features.origin)},
            {part(b.input.features), part(b.input.rotation), part(b.input.origin)},
            part(b.truth_sixd),
            part(b.truth_canonical),
            part(b.truth_world),
            part(b.scale)};
}

torch::Tensor per_frame_change(const torch::Tensor& p)
{
    return p.narrow(1, 1, p.size(1) - 1) - p.narrow(1, 0, p.size(1) - 1);
}

const torch::Tensor& foot_joints()
{
    static const torch::Tensor feet = torch::tensor({joints::kLeftFoot, joints::kRightFoot}, torch::kLong);
    return feet;
}

// Each foot's contact in frames 1..L-1 of the truth [B, L, 22, 3] (world),
// by eval::GroundTotals' rule: under kContactHeight, slower than
// kContactSpeed. [B, L - 1, 2], 1 where it stands.
torch::Tensor truth_contact(const torch::Tensor& truth_world)
{
    using eval::GroundTotals;
    const torch::Tensor truth_feet = truth_world.index_select(2, foot_joints());
    const double contact_step = GroundTotals::kContactSpeed / replay::kModelFrameRate;  // m per frame
    return (truth_feet.narrow(1, 1, truth_feet.size(1) - 1).select(-1, 1) < GroundTotals::kContactHeight)
        .logical_and(per_frame_change(truth_feet).norm(2, -1) < contact_step)
        .to(torch::kFloat32);
}

// The feet and the floor: the depth of the ankle and foot joints under y = 0,
// and the step of each foot joint in the frames where the truth's is in contact.
torch::Tensor floor_loss(const torch::Tensor& world, const torch::Tensor& truth_world)
{
    const torch::Tensor floor_joints =
        torch::tensor({joints::kLeftAnkle, joints::kRightAnkle, joints::kLeftFoot, joints::kRightFoot}, torch::kLong);
    const torch::Tensor below = torch::relu(-world.index_select(2, floor_joints).select(-1, 1)).mean();
    const torch::Tensor contact = truth_contact(truth_world);
    const torch::Tensor sliding = (per_frame_change(world.index_select(2, foot_joints())).norm(2, -1) * contact).sum() /
                                  contact.sum().clamp_min(1.0);
    return below + sliding;
}

LossTerms compute_losses(const Trainable& net, const Batch& batch, const torch::Tensor& offsets, const TrainOptions& o,
                         torch::Tensor& total)
{
    const SequenceOutput out = net.forward(batch.features);
    const torch::Tensor sixd = sixd_from_matrix(out.rotations);
    const torch::Tensor orientation = torch::l1_loss(sixd.select(2, 0), batch.truth_sixd.select(2, 0));
    const torch::Tensor rotation = torch::l1_loss(sixd, batch.truth_sixd);
    // SMPL positions: forward kinematics of the predicted rotations from the true pelvis.
    const torch::Tensor fk =
        forward_kinematics(out.rotations, batch.truth_canonical.select(2, 0), offsets, batch.scale);
    const torch::Tensor fk_position = torch::l1_loss(fk, batch.truth_canonical);
    const torch::Tensor decoded_position = torch::l1_loss(out.positions, batch.truth_canonical);
    const torch::Tensor fk_world =
        torch::matmul(fk.unsqueeze(-2), batch.input.rotation.transpose(-1, -2).unsqueeze(2)).squeeze(-2) +
        batch.input.origin.unsqueeze(2);
    const torch::Tensor predicted_velocity = per_frame_change(fk_world),
                        true_velocity = per_frame_change(batch.truth_world);
    const torch::Tensor velocity = torch::l1_loss(predicted_velocity, true_velocity);
    total = kLossWeights[0] * orientation + kLossWeights[1] * rotation + kLossWeights[2] * fk_position +
            kLossWeights[3] * decoded_position + kLossWeights[4] * velocity;
    // Logged always, so that runs with and without its weight compare.
    const torch::Tensor acceleration =
        torch::l1_loss(per_frame_change(predicted_velocity), per_frame_change(true_velocity));
    if (o.acceleration_weight > 0) total = total + o.acceleration_weight * acceleration;
    if (o.floor_weight > 0) total = total + o.floor_weight * floor_loss(fk_world, batch.truth_world);
    double contact = 0.0;
    if (out.contact.defined()) {
        // Frame 0 of a sequence has no step before it to label.
        const torch::Tensor loss = torch::binary_cross_entropy_with_logits(
            out.contact.narrow(1, 1, out.contact.size(1) - 1), truth_contact(batch.truth_world));
        total = total + o.contact_weight * loss;
        contact = loss.item<double>();
    }
    return {orientation.item<double>(),
            rotation.item<double>(),
            fk_position.item<double>(),
            decoded_position.item<double>(),
            velocity.item<double>(),
            acceleration.item<double>(),
            contact,
            total.item<double>()};
}

std::string read_first_line(const fs::path& file)
{
    std::ifstream in(file);
    std::string line;
    std::getline(in, line);
    return line;
}

std::string read_config_text(const fs::path& run_dir) { return read_first_line(run_dir / "config.txt"); }

// What the network is fed, which a resumed run must keep (kept in recipe.txt;
// runs from before it have none, and resume as they are).
std::string recipe_line(const TrainOptions& o)
{
    std::string line = std::string("prolonged treatment ") + (o.loss_returns ? "with returns" : "second half lost") +
                       ", dropout bridge " + (fed_through_bridge(o) ? "on" : "off");
    // Only when asked for, so that the runs from before resume as they did.
    if (o.acceleration_weight > 0) line += ", acceleration loss " + std::to_string(o.acceleration_weight);
    if (o.floor_weight > 0) line += ", floor loss " + std::to_string(o.floor_weight);
    if (o.contact_weight > 0) line += ", contact loss " + std::to_string(o.contact_weight);
    if (o.freeze_body) line += ", body frozen";
    return line;
}

Result<model::NetworkConfig> read_config(const fs::path& run_dir)
{
    std::istringstream in(read_config_text(run_dir));
    model::NetworkConfig c;
    if (!(in >> c.name >> c.trackers >> c.width >> c.layers >> c.heads >> c.ffn_width) || c.name == "window")
        return Error{(run_dir / "config.txt").string() +
                     ": missing or unreadable; is this a ReliaAvatar training run folder?"};
    return c;
}

bool has_contact_head(const fs::path& run_dir)
{
    return read_config_text(run_dir).ends_with(" " + std::string(kContactHeadWord));
}

Result<WindowedConfig> read_windowed_config(const fs::path& run_dir)
{
    std::istringstream in(read_config_text(run_dir));
    WindowedConfig c;
    if (!(in >> c.name >> c.trackers >> c.window >> c.width >> c.layers >> c.heads >> c.ffn_width) ||
        c.name != "window")
        return Error{(run_dir / "config.txt").string() +
                     ": missing or unreadable; is this a windowed baseline run folder?"};
    return c;
}

// libtorch reports every failure by throwing c10::Error; at this module's
// boundary that becomes an Error naming the file.
template <class Operation>
Status torch_call(const fs::path& file, std::string_view what, Operation&& operation)
{
    try {
        operation();
        return Ok{};
    } catch (const std::exception& e) {
        const std::string message = e.what();
        return Error{file.string() + ": cannot " + std::string(what) + ": " + message.substr(0, message.find('\n'))};
    }
}

// Restores a checkpoint's tensors into `parameters`.
Status load_parameters(const fs::path& file, std::vector<torch::Tensor>& parameters)
{
    std::error_code error;
    if (!fs::is_regular_file(file, error)) return Error{file.string() + ": no checkpoint yet"};
    std::vector<torch::Tensor> loaded;
    if (Status s = torch_call(file, "read the checkpoint", [&] { torch::load(loaded, file.string()); }); !s) return s;
    if (loaded.size() != parameters.size())
        return Error{file.string() + ": holds " + std::to_string(loaded.size()) + " tensors, the config has " +
                     std::to_string(parameters.size())};
    torch::NoGradGuard no_grad;
    for (std::size_t i = 0; i < loaded.size(); ++i) {
        if (!loaded[i].sizes().equals(parameters[i].sizes()))
            return Error{file.string() + ": tensor " + std::to_string(i) + " has another shape than the config's"};
        parameters[i].copy_(loaded[i]);
    }
    return Ok{};
}

// Serialises with torch::save, then writes through a temporary file and rename.
template <class T>
Status save_atomically(const T& value, const fs::path& file)
{
    std::ostringstream out;
    if (Status s = torch_call(file, "serialise the checkpoint", [&] { torch::save(value, out); }); !s) return s;
    const std::string bytes = out.str();
    return write_file_atomically(file, std::as_bytes(std::span(bytes.data(), bytes.size())));
}

Status write_text_atomically(const fs::path& file, const std::string& text)
{
    return write_file_atomically(file, std::as_bytes(std::span(text.data(), text.size())));
}

// A run folder's checkpoint: the parameters, the optimizer's state, and the
// iteration they belong to (written last, so a run killed mid-save resumes
// from the previous complete iteration count).
struct Checkpoint {
    explicit Checkpoint(const fs::path& run_dir)
        : parameters(run_dir / "parameters.pt"),
          optimizer(run_dir / "optimizer.pt"),
          iteration(run_dir / "iteration.txt")
    {
    }

    bool exists() const
    {
        std::error_code error;
        return fs::is_regular_file(parameters, error) && fs::is_regular_file(iteration, error);
    }

    Result<int> restore(std::vector<torch::Tensor>& values, torch::optim::Adam& adam) const
    {
        if (Status s = load_parameters(parameters, values); !s) return s.error();
        if (Status s =
                torch_call(optimizer, "read the optimizer state", [&] { torch::load(adam, optimizer.string()); });
            !s)
            return s.error();
        int done = -1;
        if (!(std::ifstream(iteration) >> done) || done < 0) return Error{iteration.string() + ": no iteration count"};
        return done;
    }

    Status save(const std::vector<torch::Tensor>& values, const torch::optim::Adam& adam, int done) const
    {
        std::vector<torch::Tensor> detached;
        for (const torch::Tensor& p : values) detached.push_back(p.detach());
        if (Status s = save_atomically(detached, parameters); !s) return s;
        if (Status s = save_atomically(adam, optimizer); !s) return s;
        return write_text_atomically(iteration, std::to_string(done) + "\n");
    }

    fs::path parameters, optimizer, iteration;
};

struct ClipSplit {
    std::vector<const Clip*> training;
    std::vector<const Clip*> validation;
};

// Every validation_share-th clip is held out for validation (up to
// validation_clips of them); the rest train.
ClipSplit split_clips(const std::vector<Clip>& clips, const TrainOptions& o)
{
    ClipSplit split;
    const auto share = static_cast<std::size_t>(std::max(o.validation_share, 0));
    for (std::size_t i = 0; i < clips.size(); ++i) {
        if (share > 0 && i % share == share - 1) {
            if (static_cast<int>(split.validation.size()) < o.validation_clips) split.validation.push_back(&clips[i]);
            continue;
        }
        split.training.push_back(&clips[i]);
    }
    return split;
}

// Mean loss terms over the iterations since the last progress line.
struct LossWindow {
    std::array<double, LossTerms::kCount> sum{};
    int count = 0;

    void add(const LossTerms& t)
    {
        const auto values = t.values();
        for (std::size_t i = 0; i < values.size(); ++i) sum[i] += values[i];
        ++count;
    }
    LossTerms take()
    {
        for (double& v : sum) v /= count;
        const LossTerms mean = LossTerms::from(sum);
        *this = {};
        return mean;
    }
};

constexpr std::string_view kLogHeader =
    "iteration\torientation\trotation\tfk_position\tdecoded_position\tvelocity\tacceleration\tcontact\ttotal\t"
    "val_mpjpe_cm\n";

std::string progress_line(int done, int iterations, const LossTerms& mean, double lr, double rate,
                          const double* validation)
{
    char line[320];
    std::snprintf(line, sizeof line,
                  "iter %d/%d  loss %.4f (ori %.4f rot %.4f smpl-pos %.4f dec-pos %.4f vel %.4f acc %.5f contact "
                  "%.4f)  lr %.2g  %.2f it/s  ETA %.0f min%s",
                  done, iterations, mean.total, mean.orientation, mean.rotation, mean.fk_position,
                  mean.decoded_position, mean.velocity, mean.acceleration, mean.contact, lr, rate,
                  (iterations - done) / rate / 60.0,
                  validation ? ("  val MPJPE " + std::to_string(*validation).substr(0, 5) + " cm").c_str() : "");
    return line;
}

void append_history(std::ofstream& history, int done, const LossTerms& mean, const double* validation)
{
    history << done << '\t' << mean.orientation << '\t' << mean.rotation << '\t' << mean.fk_position << '\t'
            << mean.decoded_position << '\t' << mean.velocity << '\t' << mean.acceleration << '\t' << mean.contact
            << '\t' << mean.total << '\t' << (validation ? std::to_string(*validation) : "") << '\n';
    history.flush();
}

}  // namespace

double streaming_mpjpe_cm(model::FrameModel& animator, const std::vector<const Clip*>& clips)
{
    const Skeleton skeleton;
    eval::ErrorTotals totals(60.0);
    GlobalPose truth;
    const int trackers = animator.uses_pelvis() ? kTrackerRoleCount : static_cast<int>(kHeadAndHandRoles.size());
    const model::InputStage stage;
    model::TrackerInput in;
    model::PlacedTrackers placed;
    for (const Clip* clip : clips) {
        animator.reset();
        totals.restart_sequence();
        for (const LocalPose& frame : clip->frames) {
            skeleton.forward(frame, truth);
            std::array<TrackerSample, kTrackerRoleCount> samples{};
            for (int r = 0; r < trackers; ++r) samples[r] = {truth.joint(kTrackerJoint[r]), kTrackerValid};
            stage.apply(samples, in, placed);
            const model::BodyPose& pose = animator.step(in);
            totals.add(pose.positions, pose.local_rotations, truth.positions, frame.rotations);
        }
    }
    return totals.mpjpe_cm();
}

Result<model::Weights> load_run(const fs::path& run_dir)
{
    auto config = read_config(run_dir);
    if (!config) return config.error();
    TorchNetwork net(*config, has_contact_head(run_dir));
    if (Status s = load_parameters(run_dir / "parameters.pt", net.parameters()); !s) return s.error();
    return net.to_weights();
}

Result<WindowedNetwork> load_windowed_run(const fs::path& run_dir)
{
    auto config = read_windowed_config(run_dir);
    if (!config) return config.error();
    WindowedNetwork net(*config);
    if (Status s = load_parameters(run_dir / "parameters.pt", net.parameters()); !s) return s.error();
    return net;
}

bool is_windowed_run(const fs::path& run_dir) { return read_windowed_config(run_dir).ok(); }

Result<TrainResult> train(const std::vector<Clip>& clips, const TrainOptions& o)
{
    const auto log = [&](const std::string& line) {
        if (o.log) o.log(line);
    };
    torch::set_num_threads(1);
    torch::manual_seed(static_cast<std::uint64_t>(o.seed));
    std::error_code ec;
    fs::create_directories(o.run_dir, ec);
    if (ec) return Error{o.run_dir.string() + ": cannot create the run folder: " + ec.message()};

    ClipSplit split = split_clips(clips, o);
    std::vector<const Clip*>& training = split.training;
    std::unique_ptr<Trainable> net;
    if (o.windowed)
        net = std::make_unique<WindowedTrainable>(*o.windowed);
    else
        net = std::make_unique<ReliaTrainable>(o.config, o.contact_weight > 0);
    if (o.freeze_body && o.contact_weight <= 0)
        return Error{"--freeze-body trains the contact head alone: give it --contact-loss"};
    const int frames = net->context() + o.length;                                     // per sequence
    const int source_frames = source_frames_for(frames, o.augmentation.max_speed());  // at the fastest
    std::erase_if(training, [&](const Clip* c) { return static_cast<int>(c->frames.size()) < source_frames; });
    if (training.empty())
        return Error{"no training clip has the " + std::to_string(source_frames) + " frames a sequence needs"};
    std::vector<double> cumulative;
    double sum = 0;
    for (const Clip* c : training) cumulative.push_back(sum += static_cast<double>(c->frames.size() - frames + 1));

    // Data-parallel: join the other ranks first (bounded by the timeout).
    std::unique_ptr<ProcessGroup> group;
    std::int64_t share = o.batch;
    if (o.distributed && o.distributed->world_size > 1) {
        if (o.batch % o.distributed->world_size != 0)
            return Error{"--batch " + std::to_string(o.batch) + " must divide evenly over " +
                         std::to_string(o.distributed->world_size) + " ranks"};
        Result<std::unique_ptr<ProcessGroup>> joined = ProcessGroup::join(*o.distributed);
        if (!joined) return joined.error();
        group = std::move(*joined);
        share = o.batch / o.distributed->world_size;
    }
    const bool lead = !group || group->rank() == 0;  // logs, validates, checkpoints
    if (o.freeze_body) {
        // No gradient reaches the body: the pass through it builds no graph and Adam leaves it be.
        for (std::size_t i = 0; i < net->parameters().size(); ++i)
            if (net->is_body_parameter(i)) net->parameters()[i].set_requires_grad(false);
    }
    torch::optim::Adam optimizer(net->parameters(), torch::optim::AdamOptions(o.learning_rate));
    int start = 0;
    const Checkpoint checkpoint(o.run_dir);
    if (checkpoint.exists()) {
        if (read_config_text(o.run_dir) != net->config_line())
            return Error{o.run_dir.string() + ": holds a run of another config; use a new folder"};
        if (const std::string recorded = read_first_line(o.run_dir / "recipe.txt");
            !recorded.empty() && recorded != recipe_line(o))
            return Error{(o.run_dir / "recipe.txt").string() + ": this run was trained with " + recorded + ", not " +
                         recipe_line(o) +
                         "; resume it with the same --loss-returns, --no-bridge, --acceleration-loss, --floor-loss, "
                         "--contact-loss and --freeze-body, "
                         "or use a new "
                         "folder"};
        Result<int> restored = checkpoint.restore(net->parameters(), optimizer);
        if (!restored) return restored.error();
        start = *restored;
        log("resuming " + o.run_dir.string() + " at iteration " + std::to_string(start));
    } else {
        if (o.initial_weights) {
            if (o.windowed) return Error{"--init takes ReliaAvatar weights; the windowed baseline starts afresh"};
            Result<model::Weights> file = model::read_weights(*o.initial_weights);
            if (!file) return file.error();
            Result<model::Weights> weights = initial_weights_for(*file, o.config);
            if (!weights) return Error{o.initial_weights->string() + ": " + weights.error().message};
            TorchNetwork initial(*weights, o.contact_weight > 0);  // a new head where the file has none
            torch::NoGradGuard no_grad;
            for (std::size_t i = 0; i < net->parameters().size(); ++i)
                net->parameters()[i].copy_(initial.parameters()[i]);
            log("starting from " + o.initial_weights->string());
        }
        for (const auto& [file, text] :
             {std::pair<const char*, std::string>{"config.txt", net->config_line()}, {"recipe.txt", recipe_line(o)}})
            if (Status s = lead ? write_text_atomically(o.run_dir / file, text + "\n") : Status(Ok{}); !s)
                return s.error();
    }
    if (group) {
        // The same network, data and resume point everywhere, and rank 0's weights to start from.
        std::string data = std::to_string(training.size());
        for (const Clip* c : training) data += " " + std::to_string(c->frames.size());
        for (const auto& [what, text] :
             {std::pair<std::string, std::string>{"config", net->config_line()},
              {"loss simulation", recipe_line(o)},
              {"training data", data},
              {"resume point (copy rank 0's run folder to every machine)", std::to_string(start)}})
            if (Status s = group->agree(what, text); !s) return s.error();
        if (Status s = group->broadcast(net->parameters()); !s) return s.error();
        log(std::to_string(group->world_size()) + " ranks joined; each trains " + std::to_string(share) + " of the " +
            std::to_string(o.batch) + " sequences of an iteration");
    }

    const Skeleton skeleton;
    torch::Tensor offsets = torch::zeros({kJointCount, 3});
    for (int j = 0; j < kJointCount; ++j)
        for (int k = 0; k < 3; ++k) offsets[j][k] = skeleton.bone_offset(j)[k];

    const int halve_every = o.halve_every > 0 ? o.halve_every : std::max(1, o.iterations / 6);
    const fs::path history_file = o.run_dir / "log.tsv";
    std::ofstream history;
    if (lead) {
        history.open(history_file, std::ios::app);
        if (!history) return Error{history_file.string() + ": cannot open for writing"};
        if (start == 0) history << kLogHeader;
    }
    TrainResult result;
    result.iterations_done = start;
    LossWindow window;
    const auto begin = std::chrono::steady_clock::now();
    for (int it = start; it < o.iterations; ++it) {
        const double lr = o.learning_rate * std::pow(0.5, it / halve_every);
        for (auto& group : optimizer.param_groups()) static_cast<torch::optim::AdamOptions&>(group.options()).lr(lr);
        std::mt19937_64 rng(o.seed * 1000003ull + static_cast<std::uint64_t>(it));  // resumable: fixed by the iteration
        // Every rank draws the same global batch and trains its slice of it.
        const Batch global = make_batch(training, cumulative, o, frames, net->context(), net->trackers(), rng);
        const Batch batch = group ? slice(global, group->rank() * share, share) : global;
        torch::Tensor total;
        optimizer.zero_grad();
        LossTerms terms = compute_losses(*net, batch, offsets, o, total);
        total.backward();
        if (group) {
            if (Status s = group->average_gradients(net->parameters()); !s) return s.error();
            std::array<double, LossTerms::kCount> mine = terms.values();
            std::vector<double> values(mine.begin(), mine.end());
            if (Status s = group->average(values); !s) return s.error();
            std::copy(values.begin(), values.end(), mine.begin());
            terms = LossTerms::from(mine);
        }
        window.add(terms);
        // After averaging, so that every rank clips the same gradients alike.
        if (o.max_grad_norm > 0.0) torch::nn::utils::clip_grad_norm_(net->parameters(), o.max_grad_norm);
        if (o.on_gradients) o.on_gradients(it, net->parameters());
        optimizer.step();

        const int done = it + 1;
        const bool validate =
            lead && !split.validation.empty() && (done % o.validate_every == 0 || done == o.iterations);
        if (validate) result.validation_mpjpe_cm = streaming_mpjpe_cm(*net->frame_model(), split.validation);
        if (done % o.log_every == 0 || validate || done == o.iterations) {
            const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
            const LossTerms mean = window.take();
            const double* validation = validate ? &result.validation_mpjpe_cm : nullptr;
            if (lead) {
                log(progress_line(done, o.iterations, mean, lr, (done - start) / seconds, validation));
                append_history(history, done, mean, validation);
            }
            if (result.iterations_done < start + o.log_every) result.first = mean;
            result.last = mean;
        }
        if (lead && (done % o.checkpoint_every == 0 || done == o.iterations))
            if (Status s = checkpoint.save(net->parameters(), optimizer, done); !s) return s.error();
        result.iterations_done = done;
    }
    result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
    return result;
}

}  // namespace relia::train
