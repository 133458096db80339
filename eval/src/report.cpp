// SPDX-License-Identifier: Apache-2.0
#include "relia/eval/report.hpp"

#include "relia/core/file_io.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <span>

namespace relia::eval {
namespace {

constexpr const char* kColors[] = {"#1b7837", "#c51b7d", "#2166ac", "#e08214", "#762a83", "#4d4d4d"};

std::string fixed(double v, int decimals = 2)
{
    if (std::isnan(v)) return "-";
    char text[32];
    std::snprintf(text, sizeof text, "%.*f", decimals, v);
    return text;
}

std::string escape(const std::string& s)
{
    std::string out;
    for (char c : s) {
        if (c == '&')
            out += "&amp;";
        else if (c == '<')
            out += "&lt;";
        else if (c == '>')
            out += "&gt;";
        else
            out += c;
    }
    return out;
}

Status write_text(const std::filesystem::path& file, const std::string& text)
{
    return write_file_atomically(file, std::as_bytes(std::span(text.data(), text.size())));
}

// Scenario indices of a group, in order.
std::vector<std::size_t> group(const EvaluationTable& t, const std::string& name)
{
    std::vector<std::size_t> out;
    for (std::size_t s = 0; s < t.scenarios.size(); ++s)
        if (t.scenarios[s].group == name) out.push_back(s);
    return out;
}

std::string plot_against(const EvaluationTable& t, const std::string& group_name, const std::string& title,
                         const std::string& x_label)
{
    const std::vector<std::size_t> standard = group(t, "standard"), members = group(t, group_name);
    std::vector<double> x;
    if (!standard.empty()) x.push_back(0);
    for (std::size_t s : members) x.push_back(t.scenarios[s].parameter);
    std::vector<Series> series;
    for (std::size_t m = 0; m < t.models.size(); ++m) {
        Series line{t.models[m], {}};
        if (!standard.empty()) line.y.push_back(t.results[m][standard[0]].totals.mpjpe_cm());
        for (std::size_t s : members) line.y.push_back(t.results[m][s].totals.mpjpe_cm());
        series.push_back(line);
    }
    return line_plot_svg(title, x_label, "MPJPE (cm)", x, series);
}

std::string skeletons_svg(const SkeletonStrip& strip)
{
    const double cell = 150, label_width = 120, top = 40;
    const double width = label_width + cell * static_cast<double>(strip.frames.size());
    const double height = top + cell * 1.4 * static_cast<double>(strip.rows.size()) + 10;
    std::string svg = "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + fixed(width, 0) + "\" height=\"" +
                      fixed(height, 0) + "\" font-family=\"sans-serif\" font-size=\"12\">\n";
    svg += "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
    svg += "<text x=\"6\" y=\"16\" font-size=\"14\">" + escape(strip.recording + ", " + strip.scenario) +
           " (side-on view; shaded: every tracker lost)</text>\n";
    // Shared view: turned so the ground truth's body faces +z at the first frame, seen from its side.
    const eval::JointPositions& reference = strip.poses[0][0];
    const Eigen::Vector3f across = reference[16] - reference[17];  // left shoulder minus right
    const float yaw = std::atan2(across.z(), across.x());
    const Eigen::Matrix3f turn = Eigen::AngleAxisf(yaw, Eigen::Vector3f::UnitY()).toRotationMatrix();
    for (std::size_t f = 0; f < strip.frames.size(); ++f) {
        const double x0 = label_width + cell * static_cast<double>(f);
        if (strip.lost[f])
            svg += "<rect x=\"" + fixed(x0, 1) + "\" y=\"" + fixed(top - 16, 1) + "\" width=\"" + fixed(cell, 1) +
                   "\" height=\"" + fixed(height - top + 6, 1) + "\" fill=\"#fde0dd\"/>\n";
        svg += "<text x=\"" + fixed(x0 + 8, 1) + "\" y=\"" + fixed(top - 4, 1) + "\">" + escape(strip.labels[f]) +
               "</text>\n";
    }
    for (std::size_t r = 0; r < strip.rows.size(); ++r) {
        const double y0 = top + cell * 1.4 * static_cast<double>(r);
        svg += "<text x=\"6\" y=\"" + fixed(y0 + cell * 0.7, 1) + "\" fill=\"" +
               (r == 0 ? std::string("#000") : kColors[(r - 1) % 6]) + "\">" + escape(strip.rows[r]) + "</text>\n";
        for (std::size_t f = 0; f < strip.frames.size(); ++f) {
            const double x0 = label_width + cell * static_cast<double>(f);
            const eval::JointPositions& pose = strip.poses[r][f];
            const Eigen::Vector3f pelvis = turn * strip.poses[0][f][0];  // every row under the truth's pelvis
            const auto point = [&](int j) {
                const Eigen::Vector3f p = turn * pose[j] - pelvis;
                // Side view: forward (+z) to the right, up to the top; 1 m = 0.55 cells.
                return std::pair<double, double>{x0 + cell / 2 + p.z() * cell * 0.55,
                                                 y0 + cell * 0.75 - p.y() * cell * 0.55};
            };
            const std::string color = r == 0 ? "#000" : kColors[(r - 1) % 6];
            for (int j = 1; j < kJointCount; ++j) {
                const auto [ax, ay] = point(kParents[j]);
                const auto [bx, by] = point(j);
                svg += "<line x1=\"" + fixed(ax, 1) + "\" y1=\"" + fixed(ay, 1) + "\" x2=\"" + fixed(bx, 1) +
                       "\" y2=\"" + fixed(by, 1) + "\" stroke=\"" + color + "\" stroke-width=\"2\"/>\n";
            }
            const auto [hx, hy] = point(15);
            svg += "<circle cx=\"" + fixed(hx, 1) + "\" cy=\"" + fixed(hy, 1) + "\" r=\"5\" fill=\"none\" stroke=\"" +
                   color + "\"/>\n";
        }
    }
    return svg + "</svg>\n";
}

}  // namespace

std::string line_plot_svg(const std::string& title, const std::string& x_label, const std::string& y_label,
                          const std::vector<double>& x, const std::vector<Series>& series)
{
    const double width = 640, height = 400, left = 60, right = 170, top = 36, bottom = 50;
    const double plot_w = width - left - right, plot_h = height - top - bottom;
    double x_min = x.empty() ? 0 : *std::min_element(x.begin(), x.end());
    double x_max = x.empty() ? 1 : *std::max_element(x.begin(), x.end());
    if (x_max <= x_min) x_max = x_min + 1;
    double y_max = 0;
    for (const Series& s : series)
        for (double v : s.y)
            if (std::isfinite(v)) y_max = std::max(y_max, v);
    // A round top: 1, 2 or 5 times a power of ten, ticks at a fifth of it.
    const double magnitude = std::pow(10.0, std::floor(std::log10(std::max(y_max, 1e-9))));
    double y_top = magnitude;
    for (double f : {1.0, 2.0, 5.0, 10.0})
        if (f * magnitude >= y_max) {
            y_top = f * magnitude;
            break;
        }
    const auto px = [&](double v) { return left + (v - x_min) / (x_max - x_min) * plot_w; };
    const auto py = [&](double v) { return top + plot_h - v / y_top * plot_h; };
    std::string svg = "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + fixed(width, 0) + "\" height=\"" +
                      fixed(height, 0) + "\" font-family=\"sans-serif\" font-size=\"12\">\n";
    svg += "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
    svg += "<text x=\"" + fixed(left, 0) + "\" y=\"20\" font-size=\"14\">" + escape(title) + "</text>\n";
    for (int i = 0; i <= 5; ++i) {
        const double v = y_top * i / 5.0, y = py(v);
        svg += "<line x1=\"" + fixed(left, 1) + "\" y1=\"" + fixed(y, 1) + "\" x2=\"" + fixed(left + plot_w, 1) +
               "\" y2=\"" + fixed(y, 1) + "\" stroke=\"#ddd\"/>\n";
        svg += "<text x=\"" + fixed(left - 6, 1) + "\" y=\"" + fixed(y + 4, 1) + "\" text-anchor=\"end\">" +
               fixed(v, y_top < 5 ? 1 : 0) + "</text>\n";
    }
    // Many points (the 60 frames after a loss): a label every 10.
    const bool sparse_labels = x.size() > 12;
    for (double v : x)
        if (!sparse_labels || v == x.front() || std::fmod(v, 10.0) == 0.0)
            svg += "<text x=\"" + fixed(px(v), 1) + "\" y=\"" + fixed(top + plot_h + 16, 1) +
                   "\" text-anchor=\"middle\">" + fixed(v, v == std::floor(v) ? 0 : 1) + "</text>\n";
    svg += "<line x1=\"" + fixed(left, 1) + "\" y1=\"" + fixed(top + plot_h, 1) + "\" x2=\"" + fixed(left + plot_w, 1) +
           "\" y2=\"" + fixed(top + plot_h, 1) + "\" stroke=\"#000\"/>\n";
    svg += "<text x=\"" + fixed(left + plot_w / 2, 1) + "\" y=\"" + fixed(height - 12, 1) +
           "\" text-anchor=\"middle\">" + escape(x_label) + "</text>\n";
    svg += "<text transform=\"translate(16 " + fixed(top + plot_h / 2, 1) + ") rotate(-90)\" text-anchor=\"middle\">" +
           escape(y_label) + "</text>\n";
    for (std::size_t s = 0; s < series.size(); ++s) {
        const std::string color = kColors[s % 6];
        std::string path;
        for (std::size_t i = 0; i < x.size() && i < series[s].y.size(); ++i) {
            if (!std::isfinite(series[s].y[i])) continue;
            path += (path.empty() ? "M" : " L") + fixed(px(x[i]), 1) + " " + fixed(py(series[s].y[i]), 1);
            if (x.size() <= 12)
                svg += "<circle cx=\"" + fixed(px(x[i]), 1) + "\" cy=\"" + fixed(py(series[s].y[i]), 1) +
                       "\" r=\"3\" fill=\"" + color + "\"/>\n";
        }
        svg += "<path d=\"" + path + "\" fill=\"none\" stroke=\"" + color + "\" stroke-width=\"2\"/>\n";
        const double ly = top + 10 + 18 * static_cast<double>(s);
        svg += "<line x1=\"" + fixed(left + plot_w + 12, 1) + "\" y1=\"" + fixed(ly, 1) + "\" x2=\"" +
               fixed(left + plot_w + 32, 1) + "\" y2=\"" + fixed(ly, 1) + "\" stroke=\"" + color +
               "\" stroke-width=\"2\"/>\n";
        svg += "<text x=\"" + fixed(left + plot_w + 38, 1) + "\" y=\"" + fixed(ly + 4, 1) + "\">" +
               escape(series[s].name) + "</text>\n";
    }
    return svg + "</svg>\n";
}

std::string format_table(const EvaluationTable& t)
{
    std::string out;
    char line[512];
    for (std::size_t m = 0; m < t.models.size(); ++m) {
        std::snprintf(line, sizeof line, "\n%s\n%-22s %8s %8s %9s %7s %7s %7s %7s %9s\n", t.models[m].c_str(),
                      "scenario", "MPJRE", "MPJPE", "MPJVE", "Jitter", "H-PE", "U-PE", "L-PE", "rec.jerk");
        out += line;
        for (std::size_t s = 0; s < t.scenarios.size(); ++s) {
            const ScenarioResult& r = t.results[m][s];
            std::snprintf(line, sizeof line, "%-22s %8.2f %8.2f %9.2f %7.2f %7.2f %7.2f %7.2f %9s\n",
                          t.scenarios[s].name.c_str(), r.totals.mpjre_deg(), r.totals.mpjpe_cm(), r.totals.mpjve_cm_s(),
                          r.totals.jitter(), r.totals.hand_cm(), r.totals.upper_body_cm(), r.totals.lower_body_cm(),
                          r.recoveries ? fixed(r.recovery_peak_jerk(), 0).c_str() : "-");
            out += line;
        }
        std::snprintf(line, sizeof line, "%-22s", "with trackers valid");
        out += line;
        out += " head, left wrist, right wrist: position cm / orientation deg (" + t.scenarios[0].name + "): ";
        const ScenarioResult& standard = t.results[m][0];
        for (TrackerRole role : kHeadAndHandRoles)
            out += fixed(standard.tracked_position_cm(role)) + " / " + fixed(standard.tracked_rotation_deg(role), 1) +
                   (role == TrackerRole::RightHand ? "\n" : ", ");
        std::snprintf(line, sizeof line,
                      "%-22s below floor %% (truth) %5.1f (%4.1f)  depth cm %5.2f  skating cm/s (truth) %5.1f (%4.1f)  "
                      "sliding while planted cm/s (truth) %5.1f (%4.1f)  contact F1 %4.2f  floating %% %5.1f\n",
                      "feet (standard)", 100.0 * standard.ground.below_floor_share(),
                      100.0 * standard.ground.truth_below_floor_share(), standard.ground.below_floor_depth_cm(),
                      standard.ground.skating_cm_s(), standard.ground.truth_skating_cm_s(),
                      standard.ground.planted_sliding_cm_s(), standard.ground.truth_planted_sliding_cm_s(),
                      standard.ground.contact_f1(), 100.0 * standard.ground.floating_share());
        out += line;
    }
    if (t.held_out) {
        std::snprintf(line, sizeof line, "\nheld out (%s) against %s: MPJPE cm\n%-22s", t.held_out->data.c_str(),
                      t.data.c_str(), "scenario");
        out += line;
        for (const std::string& name : t.models) out += " | " + name + ": in / held out / ratio";
        out += "\n";
        for (std::size_t s = 0; s < t.scenarios.size(); ++s) {
            std::snprintf(line, sizeof line, "%-22s", t.scenarios[s].name.c_str());
            out += line;
            for (std::size_t m = 0; m < t.models.size(); ++m) {
                const double in = t.results[m][s].totals.mpjpe_cm(), held = t.held_out->results[m][s].totals.mpjpe_cm();
                out += " | " + fixed(in) + " / " + fixed(held) + " / " + fixed(held / in) + "x";
            }
            out += "\n";
        }
    }
    if (t.published)
        for (std::size_t k = 0; k < t.published->rates.size(); ++k) {
            std::snprintf(line, sizeof line,
                          "\nwhat reliad publishes (%s, every seed): stepped at 60 Hz, published at %.0f Hz\n%-22s %9s "
                          "%9s %9s %9s %9s %9s %7s %8s %6s\n",
                          t.published->model.c_str(), t.published->rates[k], "scenario", "MPJPE net", "MPJPE 60",
                          "MPJPE out", "Jitter 60", "Jitter out", "truth's", "ratio", "trk cm", "held");
            out += line;
            for (std::size_t s = 0; s < t.scenarios.size(); ++s) {
                const PublishedResult& r = t.published->results[k][s];
                std::snprintf(line, sizeof line, "%-22s %9.2f %9.2f %9.2f %9.2f %9.2f %9.2f %6.2fx %8.2f %6ld\n",
                              t.scenarios[s].name.c_str(), r.model.mpjpe_cm(), r.stepped.mpjpe_cm(),
                              r.published.mpjpe_cm(), r.stepped.jitter(), r.published.jitter(),
                              r.published.truth_jitter(), r.published.jitter() / r.published.truth_jitter(),
                              r.tracked_error_cm(), r.held);
                out += line;
            }
        }
    return out;
}

Status write_report(const EvaluationTable& t, const SkeletonStrip& strip, const std::filesystem::path& dir)
{
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) return Error{dir.string() + ": cannot create the report folder: " + ec.message()};

    std::string md = "# Relia evaluation\n\n";
    md += "Produced by `" + t.command + "` in " + fixed(t.seconds, 0) + " s: " + std::to_string(t.recordings) +
          " recordings, " + std::to_string(t.frames) + " frames (" +
          fixed(static_cast<double>(t.frames) / 60.0 / 60.0, 1) +
          " min at 60 Hz) per scenario and seed. Every model streams frame by frame through the replay driver with "
          "loss injection, as in the daemon. Instantaneous rows average 5 seeds.\n\n";
    if (!t.skipped.empty()) {
        md += "**" + std::to_string(t.skipped.size()) + " file(s) could not be read and are left out:**\n\n";
        for (const std::string& why : t.skipped) md += "- " + why + "\n";
        md += "\n";
    }
    if (const ScenarioResult* r = t.refusal_result(); r && r->refusals.total()) {
        md += "**The input stage refused " + std::to_string(r->refusals.total()) + " tracker samples (" +
              r->refusals.describe() + ") in " + std::to_string(r->refused_recordings.size()) + " recording(s), " +
              t.scenarios[0].name + " scenario; the distance limit was " +
              (t.max_tracker_distance > 0 ? fixed(t.max_tracker_distance, 1) + " m" : std::string("off")) +
              ". Refused samples count as lost trackers, so these recordings' figures are not the model's alone "
              "(for long runs across a large hall: `--max-tracker-distance 0`):**\n\n";
        for (const std::string& line : r->refused_recordings) md += "- " + line + "\n";
        md += "\n";
    }
    md +=
        "MPJRE: degrees, geodesic (the angle of R_pred^-1 R_true) over the 22 local rotations. MPJPE, hand (H-PE), "
        "upper-body (U-PE) and lower-body (L-PE, pelvis included) position errors: cm. MPJVE: cm/s. Jitter: mean "
        "jerk, 100 m/s^3 (ground truth: " +
        fixed(t.results.empty() ? 0 : t.results[0][0].totals.truth_jitter()) +
        "). Recovery jerk: the largest joint jerk from 2 frames before to 10 after a tracker returns from 10 or more "
        "lost frames, m/s^3, mean over returns (what users see as snapping).\n\n";
    md += "## MPJPE (cm) by scenario\n\n| scenario |";
    for (const std::string& m : t.models) md += " " + m + " |";
    md += "\n|---|";
    for (std::size_t m = 0; m < t.models.size(); ++m) md += "---|";
    md += "\n";
    for (std::size_t s = 0; s < t.scenarios.size(); ++s) {
        md += "| " + t.scenarios[s].name + " |";
        double best = INFINITY;
        for (std::size_t m = 0; m < t.models.size(); ++m) best = std::min(best, t.results[m][s].totals.mpjpe_cm());
        for (std::size_t m = 0; m < t.models.size(); ++m) {
            const double v = t.results[m][s].totals.mpjpe_cm();
            md += v == best ? " **" + fixed(v) + "** |" : " " + fixed(v) + " |";
        }
        md += "\n";
    }
    md += "\n![MPJPE versus p](mpjpe-vs-p.svg) ![MPJPE versus M](mpjpe-vs-m.svg)\n\n";
    md +=
        "## Every metric\n\n| model | scenario | MPJRE | MPJPE | MPJVE | Jitter | H-PE | U-PE | L-PE | recovery jerk "
        "|\n"
        "|---|---|---|---|---|---|---|---|---|---|\n";
    for (std::size_t m = 0; m < t.models.size(); ++m)
        for (std::size_t s = 0; s < t.scenarios.size(); ++s) {
            const ScenarioResult& r = t.results[m][s];
            md += "| " + t.models[m] + " | " + t.scenarios[s].name + " | " + fixed(r.totals.mpjre_deg()) + " | " +
                  fixed(r.totals.mpjpe_cm()) + " | " + fixed(r.totals.mpjve_cm_s()) + " | " + fixed(r.totals.jitter()) +
                  " | " + fixed(r.totals.hand_cm()) + " | " + fixed(r.totals.upper_body_cm()) + " | " +
                  fixed(r.totals.lower_body_cm()) + " | " +
                  (r.recoveries
                       ? fixed(r.recovery_peak_jerk(), 0) + " (truth " + fixed(r.truth_recovery_peak_jerk(), 0) + ")"
                       : std::string("-")) +
                  " |\n";
        }

    // Anchoring: the joints the trackers measure, while they are valid.
    md +=
        "\n## Head and wrists while their trackers are valid\n\nPosition error (cm) and orientation error (degrees, "
        "world) of the joints the trackers measure, over the frames their tracker is valid.\n\n"
        "| model | scenario | head cm | head deg | left wrist cm | left wrist deg | right wrist cm | right wrist deg "
        "|\n|---|---|---|---|---|---|---|---|\n";
    for (std::size_t m = 0; m < t.models.size(); ++m)
        for (std::size_t s = 0; s < t.scenarios.size(); ++s) {
            const ScenarioResult& r = t.results[m][s];
            md += "| " + t.models[m] + " | " + t.scenarios[s].name + " |";
            for (TrackerRole role : kHeadAndHandRoles)
                md += " " + fixed(r.tracked_position_cm(role)) + " | " + fixed(r.tracked_rotation_deg(role), 1) + " |";
            md += "\n";
        }

    md +=
        "\n## The feet and the floor\n\nThe floor is y = 0. A foot (SMPL's foot joint, the ball of the foot) is "
        "in contact while it is under " +
        fixed(100.0 * GroundTotals::kContactHeight, 0) + " cm above the floor and moves slower than " +
        fixed(GroundTotals::kContactSpeed, 2) +
        " m/s, for the body and the truth alike. Below the floor: the share of frames in which an ankle or foot "
        "joint is more than " +
        fixed(100.0 * GroundTotals::kPenetrationDepth, 0) +
        " cm under it (the truth's own beside it), and the mean depth of the deepest. Skating: the horizontal "
        "speed of the body's foot while the truth's is in contact (the truth's own speed then beside it). "
        "Sliding while planted: the horizontal speed of the body's foot while that foot is itself in contact by "
        "the same rule, the slide a user sees (the truth's by the same rule is its skating). "
        "Floating: the share of the truth's contacts in which the body's foot is above the contact height.\n\n"
        "| model | scenario | below floor % | truth's % | depth cm | skating cm/s | truth's cm/s | "
        "sliding while planted cm/s | contact F1 | floating % |\n|---|---|---|---|---|---|---|---|---|---|\n";
    const auto ground_rows = [&](const std::vector<std::vector<ScenarioResult>>& results, const std::string& prefix) {
        for (std::size_t m = 0; m < t.models.size(); ++m)
            for (std::size_t s = 0; s < t.scenarios.size(); ++s) {
                const GroundTotals& g = results[m][s].ground;
                md += "| " + prefix + t.models[m] + " | " + t.scenarios[s].name + " | " +
                      fixed(100.0 * g.below_floor_share(), 1) + " | " + fixed(100.0 * g.truth_below_floor_share(), 1) +
                      " | " + fixed(g.below_floor_depth_cm()) + " | " + fixed(g.skating_cm_s(), 1) + " | " +
                      fixed(g.truth_skating_cm_s(), 1) + " | " + fixed(g.planted_sliding_cm_s(), 1) + " | " +
                      fixed(g.contact_f1()) + " | " + fixed(100.0 * g.floating_share(), 1) + " |\n";
            }
    };
    ground_rows(t.results, "");
    if (t.held_out) ground_rows(t.held_out->results, "held out: ");

    if (t.held_out) {
        md += "\n## Held out: " + t.held_out->data + " against " + t.data + "\n\n" +
              std::to_string(t.held_out->recordings) + " held-out recordings, " +
              fixed(static_cast<double>(t.held_out->frames) / 3600.0, 1) +
              " min at 60 Hz. Ratio: held-out MPJPE over in-distribution MPJPE.\n\n| model | scenario | MPJPE | "
              "held-out MPJPE | ratio | MPJRE | held-out MPJRE | ratio |\n|---|---|---|---|---|---|---|---|\n";
        for (std::size_t m = 0; m < t.models.size(); ++m)
            for (std::size_t s = 0; s < t.scenarios.size(); ++s) {
                const ErrorTotals &in = t.results[m][s].totals, &held = t.held_out->results[m][s].totals;
                md += "| " + t.models[m] + " | " + t.scenarios[s].name + " | " + fixed(in.mpjpe_cm()) + " | " +
                      fixed(held.mpjpe_cm()) + " | " + fixed(held.mpjpe_cm() / in.mpjpe_cm()) + "x | " +
                      fixed(in.mpjre_deg()) + " | " + fixed(held.mpjre_deg()) + " | " +
                      fixed(held.mpjre_deg() / in.mpjre_deg()) + "x |\n";
            }
    }

    if (t.published)
        for (std::size_t k = 0; k < t.published->rates.size(); ++k) {
            const std::string rate = fixed(t.published->rates[k], 0);
            md +=
                "\n## What reliad publishes, at " + rate + " Hz\n\n" + t.published->model +
                " through the whole step chain reliad runs (model/body_stream.hpp, docs/animator.md): stepped at 60 "
                "Hz on the same inputs, a body held only when a joint jumps faster than a person can with nothing "
                "the trackers did to explain it, each output tick predicted to its own time and settled onto each "
                "new step, the head and hands following the newest samples. The trackers report at " +
                rate + " Hz (the recording resampled), and the ticks are scored against the truth resampled to " +
                rate +
                " Hz at the tick's time; every seed of the scenario, the model's own body on the same seeds beside "
                "it. Jitter in 100 m/s^3; \"to sample\": the head and wrists at each tick against the newest valid "
                "sample, mean cm and the share within " +
                fixed(PublishedResult::kOnSampleCm) +
                " cm.\n\n| scenario | MPJPE of the model | MPJPE stepped | MPJPE published | jitter stepped | "
                "jitter published | truth's jitter at " +
                rate +
                " Hz | ratio | to sample, cm | within | held steps |\n|---|---|---|---|---|---|---|---|---|---|---|\n";
            for (std::size_t s = 0; s < t.scenarios.size(); ++s) {
                const PublishedResult& r = t.published->results[k][s];
                md += "| " + t.scenarios[s].name + " | " + fixed(r.model.mpjpe_cm()) + " | " +
                      fixed(r.stepped.mpjpe_cm()) + " | " + fixed(r.published.mpjpe_cm()) + " | " +
                      fixed(r.stepped.jitter()) + " | " + fixed(r.published.jitter()) + " | " +
                      fixed(r.published.truth_jitter()) + " | " +
                      fixed(r.published.jitter() / r.published.truth_jitter()) + "x | " + fixed(r.tracked_error_cm()) +
                      " | " + fixed(100.0 * r.tracked_on_sample_share(), 1) + " % | " + std::to_string(r.held) + " |\n";
            }
        }

    // Error after loss (paper Table 10), from the longest prolonged scenario.
    const std::vector<std::size_t> prolonged = group(t, "prolonged");
    std::vector<double> k_values;
    for (int k = 1; k <= kAfterLossFrames; ++k) k_values.push_back(k);
    std::vector<Series> after;
    if (!prolonged.empty()) {
        const std::size_t s = prolonged.back();
        md +=
            "\n## MPJPE (cm) at the k-th frame after every tracker vanished (" + t.scenarios[s].name + ")\n\n| model |";
        for (int k : kAfterLossReported) md += " " + std::to_string(k) + " |";
        md += "\n|---|";
        for (std::size_t i = 0; i < kAfterLossReported.size(); ++i) md += "---|";
        md += "\n";
        for (std::size_t m = 0; m < t.models.size(); ++m) {
            md += "| " + t.models[m] + " |";
            for (int k : kAfterLossReported) md += " " + fixed(t.results[m][s].after_loss_cm(k)) + " |";
            md += "\n";
            Series line{t.models[m], {}};
            for (int k = 1; k <= kAfterLossFrames; ++k) line.y.push_back(t.results[m][s].after_loss_cm(k));
            after.push_back(line);
        }
        md += "\n![error after loss](error-after-loss.svg)\n";
    }
    md += "\n## Through a prolonged loss\n\n![skeletons](skeletons.svg)\n";

    const std::pair<std::string, std::string> files[] = {
        {"report.md", md},
        {"mpjpe-vs-p.svg",
         plot_against(t, "instantaneous", "MPJPE under instantaneous loss", "p (each tracker lost per frame)")},
        {"mpjpe-vs-m.svg", plot_against(t, "prolonged", "MPJPE under prolonged loss", "M (frames lost of every 80)")},
        {"error-after-loss.svg", line_plot_svg("MPJPE k frames after every tracker vanished", "k (frames, 60 Hz)",
                                               "MPJPE (cm)", k_values, after)},
        {"skeletons.svg",
         strip.rows.empty() ? std::string("<svg xmlns=\"http://www.w3.org/2000/svg\"/>\n") : skeletons_svg(strip)},
    };
    for (const auto& [name, text] : files)
        if (Status s = write_text(dir / name, text); !s) return s;
    return Ok{};
}

}  // namespace relia::eval
