// SPDX-License-Identifier: Apache-2.0
// The evaluation's results for people: a text table for the terminal, and a
// report folder (report.md with SVG figures drawn here, no plotting program).
#pragma once

#include "relia/core/result.hpp"
#include "relia/eval/evaluation.hpp"

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace relia::eval {

struct EvaluationTable {
    std::vector<Scenario> scenarios;
    std::vector<std::string> models;
    std::vector<std::vector<ScenarioResult>> results;  // [model][scenario], seeds merged
    std::size_t recordings = 0;
    long frames = 0;  // per scenario and seed
    double seconds = 0;
    std::string command;                                      // what produced it, for the report
    std::vector<std::string> skipped;                         // files left out, each "FILE: why"
    std::string data;                                         // the test set's folder
    float max_tracker_distance = kDefaultMaxTrackerDistance;  // the input stage's limit, metres; 0: none

    // What the input stage refused on the first model's first scenario (the
    // standard one unless others were chosen), where every sample is streamed.
    const ScenarioResult* refusal_result() const
    {
        return results.empty() || results[0].empty() ? nullptr : &results[0][0];
    }

    // The same models and scenarios on recordings kept out of training (a
    // cross-dataset check), when asked for.
    struct HeldOut {
        std::string data;
        std::size_t recordings = 0;
        long frames = 0;
        std::vector<std::vector<ScenarioResult>> results;  // [model][scenario]
    };
    std::optional<HeldOut> held_out;

    // What reliad publishes: the first model's step chain at an output rate,
    // per scenario (its first seed), when asked for.
    struct Published {
        std::string model;
        std::vector<double> rates;                          // output rates, Hz
        std::vector<std::vector<PublishedResult>> results;  // [rate][scenario], every seed of it
    };
    std::optional<Published> published;
};

// Ground truth and each model's body at chosen frames of one recording under
// one loss, for the skeleton drawings.
struct SkeletonStrip {
    std::string recording, scenario;
    std::vector<int> frames;                               // recording frame indices
    std::vector<std::string> labels;                       // per frame, e.g. "lost +20"
    std::vector<bool> lost;                                // per frame: every tracker lost
    std::vector<std::string> rows;                         // "ground truth", then the models
    std::vector<std::vector<eval::JointPositions>> poses;  // [row][frame]
};

// Columns: scenario, then MPJRE, MPJPE, MPJVE and Jitter for each model.
std::string format_table(const EvaluationTable& table);

// report.md and mpjpe-vs-p.svg, mpjpe-vs-m.svg, error-after-loss.svg, skeletons.svg.
Status write_report(const EvaluationTable& table, const SkeletonStrip& strip, const std::filesystem::path& dir);

// SVG line plot: one line per series over shared x values (NaN: no point).
struct Series {
    std::string name;
    std::vector<double> y;
};
std::string line_plot_svg(const std::string& title, const std::string& x_label, const std::string& y_label,
                          const std::vector<double>& x, const std::vector<Series>& series);

}  // namespace relia::eval
