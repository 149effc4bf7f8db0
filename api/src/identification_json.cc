#include "ddrive/api/identification_json.h"

#include <charconv>
#include <cmath>
#include <vector>

#include "ddrive/api/config_json.h"
#include "ddrive/api/json_fields.h"

namespace ddrive::api {
namespace {

using nlohmann::json;

json direction_to_json(const IdentifiedDirection& direction) {
  return json{{"slope", direction.slope},
              {"deadband", direction.deadband},
              {"levels", direction.levels},
              {"samples", direction.samples}};
}

json wheel_to_json(const IdentifiedWheel& wheel) {
  return json{{"time_constant", wheel.time_constant},
              {"forward", direction_to_json(wheel.forward)},
              {"reverse", direction_to_json(wheel.reverse)},
              {"r2", wheel.r2},
              {"rmse", wheel.rmse}};
}

// NaN and infinities have no JSON form; a failed fit may leave them.
json number(double value) { return std::isfinite(value) ? json(value) : json(nullptr); }

constexpr std::pair<std::string_view, ExcitationSignal> kSignals[] = {
    {"prbs", ExcitationSignal::kPrbs},
    {"steps", ExcitationSignal::kSteps},
    {"chirp", ExcitationSignal::kChirp},
};

}  // namespace

json identification_to_json(const IdentificationResult& result,
                            const std::optional<std::string>& robot, std::int64_t created) {
  json document{
      {"robot", robot ? json(*robot) : json(nullptr)},
      {"created", created},
      {"ok", result.ok},
      {"wheels", {{"left", wheel_to_json(result.left)}, {"right", wheel_to_json(result.right)}}},
      {"latency", result.latency},
      {"fit", {{"r2", number(result.r2)}, {"rmse", number(result.rmse)}}},
      {"messages", result.messages}};
  if (result.ok) {
    RunConfig config;
    config.plant = result.plant();
    config.constraints.motor = result.motor_model();
    const json encoded = encode_config(config);
    document["plant"] = encoded["plant"];
    document["motor"] = encoded["constraints"]["motor"];
  } else {
    document["plant"] = nullptr;
    document["motor"] = nullptr;
  }
  return document;
}

PlantConfig identified_plant(const json& document) {
  json config = json::object();
  if (document.is_object() && document.contains("plant")) config["plant"] = document["plant"];
  const RunConfig decoded = decode_config(config);
  if (!decoded.plant) throw ConfigError("/plant", "the identification holds no plant");
  return *decoded.plant;
}

MotorModel identified_motor(const json& document) {
  json config = json::object();
  if (document.is_object() && document.contains("motor")) {
    config["constraints"] = {{"motor", document["motor"]}};
  }
  return decode_config(config).constraints.motor;
}

ExcitationOptions decode_excitation_options(const json& document) {
  ExcitationOptions options;
  if (document.is_null()) return options;
  const JsonFields fields(document, "", {"duration", "signal", "amplitude", "seed"});
  fields.number("duration", options.duration);
  fields.choice("signal", options.signal, Names<ExcitationSignal>(kSignals));
  fields.number("amplitude", options.amplitude);
  fields.integer("seed", options.seed, 0.0, static_cast<double>(ConfigLimits::kMaxSeed));
  validate(options);
  return options;
}

json excitation_options_to_json(const ExcitationOptions& options) {
  return json{{"duration", options.duration},
              {"signal", excitation_signal_name(options.signal)},
              {"amplitude", options.amplitude},
              {"seed", options.seed}};
}

IdentificationRecord record_from_csv(std::string_view csv) {
  const auto split = [](std::string_view line) {
    std::vector<std::string_view> cells;
    std::size_t start = 0;
    while (true) {
      const std::size_t comma = line.find(',', start);
      cells.push_back(
          line.substr(start, comma == std::string_view::npos ? line.npos : comma - start));
      if (comma == std::string_view::npos) break;
      start = comma + 1;
    }
    return cells;
  };
  std::size_t at = 0;
  const auto next_line = [&](std::string_view* line) {
    if (at >= csv.size()) return false;
    std::size_t end = csv.find('\n', at);
    if (end == std::string_view::npos) end = csv.size();
    *line = csv.substr(at, end - at);
    if (!line->empty() && line->back() == '\r') line->remove_suffix(1);
    at = end + 1;
    return true;
  };
  std::string_view header;
  if (!next_line(&header)) throw ConfigError("/csv", "is empty: a run's frames need a header");
  const std::vector<std::string_view> names = split(header);
  const char* const needed[] = {"t", "cmd_left", "cmd_right", "measured_left", "measured_right"};
  std::size_t column[5] = {};
  for (std::size_t c = 0; c < 5; ++c) {
    std::size_t found = names.size();
    for (std::size_t i = 0; i < names.size(); ++i) {
      if (names[i] == needed[c]) found = i;
    }
    if (found == names.size()) {
      throw ConfigError("/csv", std::string("has no column ") + needed[c]);
    }
    column[c] = found;
  }
  IdentificationRecord record;
  std::string_view line;
  double previous_t = std::nan("");
  for (int number = 2; next_line(&line); ++number) {
    if (line.empty()) continue;
    const std::vector<std::string_view> cells = split(line);
    double value[5] = {};
    for (std::size_t c = 0; c < 5; ++c) {
      const std::string_view cell = column[c] < cells.size() ? cells[column[c]] : "";
      const auto parsed = std::from_chars(cell.data(), cell.data() + cell.size(), value[c]);
      if (cell.empty() || parsed.ec != std::errc() || parsed.ptr != cell.data() + cell.size() ||
          !std::isfinite(value[c])) {
        throw ConfigError("/csv", "line " + std::to_string(number) + ": " + needed[c] + " '" +
                                      std::string(cell) + "' is not a number");
      }
    }
    const double t = value[0];
    record.commands.push_back(
        {t, static_cast<int>(std::lround(value[1])), static_cast<int>(std::lround(value[2]))});
    if (std::isfinite(previous_t) && t > previous_t) {
      record.speeds.push_back({previous_t, t, value[3], value[4]});
    }
    previous_t = t;
  }
  return record;
}

}  // namespace ddrive::api
