// The scorecard's figure table and its writers: JSON, Markdown and CSV, each reading the
// figures from the one table.
#include <charconv>
#include <cmath>

#include "ddrive/api/scorecard.h"

namespace ddrive::api {
namespace {

using nlohmann::json;

void assign(double& field, std::optional<double> value) { field = value.value_or(0.0); }
void assign(std::optional<double>& field, std::optional<double> value) { field = value; }

// Readers of a row's metric, a row's own field and a summary's field, by member.
template <auto Field>
std::optional<double> run_metric(const ScoreRow& row) {
  return row.metrics.*Field;
}
template <auto Field>
std::optional<double> row_field(const ScoreRow& row) {
  return row.*Field;
}
template <auto Field>
std::optional<double> summary_field(const ScoreSummary& summary) {
  return summary.*Field;
}
template <auto Field>
void set_summary_field(ScoreSummary& summary, std::optional<double> value) {
  assign(summary.*Field, value);
}

std::optional<double> waypoint_share_of(const ScoreRow& row) {
  if (row.metrics.waypoint_count <= 0) return std::nullopt;
  return static_cast<double>(row.metrics.waypoints_reached) / row.metrics.waypoint_count;
}

// The figures: name, label, unit as shown, higher is better, display scale, decimals, the row's
// value, the summary's value and its setter, whether each row carries it.
const Figure kFigures[] = {
    {"rms_error", "RMS error", "mm", false, 1e3, 1, run_metric<&RunMetrics::rms_error>,
     summary_field<&ScoreSummary::rms_error>, set_summary_field<&ScoreSummary::rms_error>, true},
    {"mean_error_after_2s", "mean error after 2 s", "mm", false, 1e3, 1,
     run_metric<&RunMetrics::mean_error_after_2s>,
     summary_field<&ScoreSummary::mean_error_after_2s>,
     set_summary_field<&ScoreSummary::mean_error_after_2s>, true},
    {"max_error", "max error", "mm", false, 1e3, 1, run_metric<&RunMetrics::max_error>,
     summary_field<&ScoreSummary::max_error>, set_summary_field<&ScoreSummary::max_error>, true},
    {"final_error", "final error", "mm", false, 1e3, 1, run_metric<&RunMetrics::final_error>,
     summary_field<&ScoreSummary::final_error>, set_summary_field<&ScoreSummary::final_error>,
     true},
    {"path_deviation_rms", "path RMS", "mm", false, 1e3, 1,
     run_metric<&RunMetrics::path_deviation_rms>, summary_field<&ScoreSummary::path_deviation_rms>,
     set_summary_field<&ScoreSummary::path_deviation_rms>, true},
    {"saturated_fraction", "saturated", "%", false, 1e2, 1,
     run_metric<&RunMetrics::saturated_fraction>, summary_field<&ScoreSummary::saturated_fraction>,
     set_summary_field<&ScoreSummary::saturated_fraction>, true},
    {"effort", "effort", "", false, 1.0, 3, run_metric<&RunMetrics::effort>,
     summary_field<&ScoreSummary::effort>, set_summary_field<&ScoreSummary::effort>, true},
    {"smoothness", "smoothness", "rad/s^2", false, 1.0, 2, run_metric<&RunMetrics::smoothness>,
     summary_field<&ScoreSummary::smoothness>, set_summary_field<&ScoreSummary::smoothness>, true},
    {"time_to_finish", "time to finish", "s", false, 1.0, 2,
     run_metric<&RunMetrics::time_to_finish>, summary_field<&ScoreSummary::time_to_finish>,
     set_summary_field<&ScoreSummary::time_to_finish>, true},
    {"waypoint_share", "waypoints", "%", true, 1e2, 1, waypoint_share_of,
     summary_field<&ScoreSummary::waypoint_share>, set_summary_field<&ScoreSummary::waypoint_share>,
     false},
    {"compute_us_mean", "compute mean", "us", false, 1.0, 2, row_field<&ScoreRow::compute_us_mean>,
     summary_field<&ScoreSummary::compute_us_mean>,
     set_summary_field<&ScoreSummary::compute_us_mean>, true},
    {"compute_us_p99", "compute p99", "us", false, 1.0, 2, row_field<&ScoreRow::compute_us_p99>,
     summary_field<&ScoreSummary::compute_us_p99>, set_summary_field<&ScoreSummary::compute_us_p99>,
     true},
};

// The variant best on each figure (the first of equals), or none when no variant has it.
std::vector<std::optional<std::size_t>> best_per_figure(const Scorecard& card) {
  std::vector<std::optional<std::size_t>> best;
  for (const Figure& figure : kFigures) {
    std::optional<std::size_t> pick;
    std::optional<double> value;
    for (std::size_t i = 0; i < card.summary.size(); ++i) {
      const std::optional<double> v = figure.of_summary(card.summary[i]);
      if (!v) continue;
      if (!value || (figure.higher_is_better ? *v > *value : *v < *value)) {
        value = v;
        pick = i;
      }
    }
    best.push_back(pick);
  }
  return best;
}

json optional_number(const std::optional<double>& value) {
  return value ? json(*value) : json(nullptr);
}

std::string fixed(double value, int decimals) {
  char buffer[64];
  const auto result =
      std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::fixed, decimals);
  return std::string(buffer, result.ptr);
}

// A CSV field: quoted when it holds a comma, a quote or a line break.
std::string csv_field(const std::string& text) {
  if (text.find_first_of(",\"\n\r") == std::string::npos) return text;
  std::string out = "\"";
  for (char c : text) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

// A figure as a table shows it: scaled, to its decimals, "-" when there is none.
std::string shown(const Figure& figure, const std::optional<double>& value) {
  return value ? fixed(figure.display_scale * *value, figure.decimals) : std::string("-");
}

std::string column_title(const Figure& figure) {
  std::string title(figure.label);
  if (!figure.unit.empty()) title.append(" [").append(figure.unit).append("]");
  return title;
}

}  // namespace

std::span<const Figure> scorecard_figures() { return kFigures; }

const Figure* find_figure(std::string_view name) {
  for (const Figure& figure : kFigures) {
    if (figure.name == name) return &figure;
  }
  return nullptr;
}

std::optional<double> summary_figure(const ScoreSummary& summary, std::string_view name) {
  const Figure* figure = find_figure(name);
  return figure ? figure->of_summary(summary) : std::nullopt;
}

const std::vector<std::pair<std::string, bool>>& summary_figures() {
  static const std::vector<std::pair<std::string, bool>> names = [] {
    std::vector<std::pair<std::string, bool>> out;
    for (const Figure& figure : kFigures)
      out.emplace_back(std::string(figure.name), figure.higher_is_better);
    return out;
  }();
  return names;
}

json figures_to_json() {
  json figures = json::array();
  for (const Figure& figure : kFigures) {
    figures.push_back({{"name", figure.name},
                       {"label", figure.label},
                       {"unit", figure.unit},
                       {"higher_is_better", figure.higher_is_better},
                       {"display_scale", figure.display_scale},
                       {"decimals", figure.decimals},
                       {"per_run", figure.per_run}});
  }
  return json{{"figures", std::move(figures)}};
}

json scorecard_to_json(const Suite& suite, const Scorecard& card) {
  json rows = json::array();
  for (const ScoreRow& row : card.rows) {
    const RunMetrics& m = row.metrics;
    json out = {
        {"scenario", suite.scenarios[row.scenario].name},
        {"variant", suite.variants[row.variant].name},
        {"seed", row.seed},
        {"weight", row.weight},
        {"waypoints_reached", m.waypoints_reached},
        {"waypoint_count", m.waypoint_count},
        {"stop_reason", std::string(stop_reason_name(m.stop_reason))},
        {"steps", m.steps},
    };
    for (const Figure& figure : kFigures) {
      if (figure.per_run) out[std::string(figure.name)] = optional_number(figure.of_row(row));
    }
    rows.push_back(std::move(out));
  }
  json summary = json::array();
  for (const ScoreSummary& s : card.summary) {
    json out = {
        {"variant", suite.variants[s.variant].name}, {"rows", s.rows}, {"finished", s.finished}};
    for (const Figure& figure : kFigures) {
      out[std::string(figure.name)] = optional_number(figure.of_summary(s));
    }
    summary.push_back(std::move(out));
  }
  json best = json::object();
  const std::vector<std::optional<std::size_t>> picks = best_per_figure(card);
  for (std::size_t f = 0; f < std::size(kFigures); ++f) {
    best[std::string(kFigures[f].name)] =
        picks[f] ? json(suite.variants[card.summary[*picks[f]].variant].name) : json(nullptr);
  }
  return json{
      {"rows", std::move(rows)}, {"summary", std::move(summary)}, {"best", std::move(best)}};
}

std::string scorecard_markdown(const Suite& suite, const Scorecard& card) {
  const std::vector<std::optional<std::size_t>> picks = best_per_figure(card);
  std::string out = "| variant |";
  std::string summary_rule = "|---|";
  for (const Figure& figure : kFigures) {
    out.append(" ").append(column_title(figure)).append(" |");
    summary_rule.append("---|");
  }
  out.append("\n").append(summary_rule).append("\n");
  for (std::size_t i = 0; i < card.summary.size(); ++i) {
    const ScoreSummary& s = card.summary[i];
    out.append("| ").append(suite.variants[s.variant].name);
    for (std::size_t f = 0; f < std::size(kFigures); ++f) {
      // In bold when this variant is the best on the figure.
      const bool best = picks[f] == i;
      out.append(" | ").append(best ? "**" : "");
      out.append(shown(kFigures[f], kFigures[f].of_summary(s))).append(best ? "**" : "");
    }
    out.append(" |\n");
  }
  // Per scenario, over the seeds: the tracking error, the saturation, the waypoints.
  out.append("\n| scenario |");
  std::string rule = "|---|";
  for (const SuiteVariant& variant : suite.variants) {
    out.append(" ").append(variant.name).append(" |");
    rule.append("---|");
  }
  out.append("\n").append(rule).append("\n");
  for (std::size_t i = 0; i < suite.scenarios.size(); ++i) {
    out.append("| ").append(suite.scenarios[i].name).append(" |");
    for (std::size_t j = 0; j < suite.variants.size(); ++j) {
      double error = 0.0, saturated = 0.0, reached = 0.0, rows = 0.0;
      int count = 0;
      for (const ScoreRow& row : card.rows) {
        if (row.scenario != i || row.variant != j) continue;
        error +=
            row.weight * row.metrics.path_deviation_rms.value_or(row.metrics.mean_error_after_2s);
        saturated += row.weight * row.metrics.saturated_fraction;
        reached += row.weight * row.metrics.waypoints_reached;
        count = row.metrics.waypoint_count;
        rows += row.weight;
      }
      if (rows == 0.0) {
        out.append(" - |");
        continue;
      }
      out.append(" ").append(fixed(1e3 * error / rows, 1)).append(" mm");
      if (saturated > 0.0)
        out.append(", ").append(fixed(1e2 * saturated / rows, 0)).append(" % sat.");
      if (count > 0) {
        const bool whole = reached / rows == std::floor(reached / rows);
        out.append(", ").append(fixed(reached / rows, whole ? 0 : 1)).append("/");
        out.append(std::to_string(count));
      }
      out.append(" |");
    }
    out.append("\n");
  }
  return out;
}

std::string scorecard_csv(const Suite& suite, const Scorecard& card) {
  std::string out = "scenario,variant,seed,weight";
  for (const Figure& figure : kFigures) {
    if (figure.per_run) out.append(",").append(figure.name);
  }
  out.append(",waypoints_reached,waypoint_count,stop_reason,steps\n");
  const auto number = [&](double value) {
    char buffer[32];
    const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
    out.append(buffer, result.ptr);
  };
  for (const ScoreRow& row : card.rows) {
    const RunMetrics& m = row.metrics;
    out += csv_field(suite.scenarios[row.scenario].name) + ',';
    out += csv_field(suite.variants[row.variant].name) + ',';
    out += std::to_string(row.seed) + ',';
    number(row.weight);
    for (const Figure& figure : kFigures) {
      if (!figure.per_run) continue;
      out += ',';
      if (const std::optional<double> value = figure.of_row(row)) number(*value);
    }
    out += ',' + std::to_string(m.waypoints_reached) + ',' + std::to_string(m.waypoint_count) + ',';
    out += std::string(stop_reason_name(m.stop_reason)) + ',' + std::to_string(m.steps) + '\n';
  }
  return out;
}

}  // namespace ddrive::api
