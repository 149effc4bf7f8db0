// ddrive-sim: runs the shared config against a simulated robot, compares controllers on a
// scenario suite, or prints one LQR gain.
//
//   ddrive-sim run CONFIG.json [--csv FILE] [--mcap FILE]
//                                             frames to CSV and MCAP, a JSON summary on stdout
//   ddrive-sim check CONFIG.json              the reference's wheel demands against the limits
//   ddrive-sim compare [SUITE.json] [--markdown] [--csv FILE] [--print-suite]
//                                             the scorecard (the standard suite by default)
//   ddrive-sim tune TUNE.json [--markdown] [--progress]
//                                             tunes a variant on the scorecard (tune.h)
//   ddrive-sim gain --v V --theta TH --dt DT --q 1,1,1 --r 1,1
//   ddrive-sim identify RUN.csv | --plant CONFIG.json [--signal S --duration D --amplitude A
//                       --seed N]        the identified wheels as JSON
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>

#include "ddrive/api/config_json.h"
#include "ddrive/api/frame_codec.h"
#include "ddrive/api/identification_json.h"
#include "ddrive/api/json_input.h"
#include "ddrive/api/problem.h"
#include "ddrive/api/run_mcap.h"
#include "ddrive/api/scorecard.h"
#include "ddrive/api/tune.h"
#include "ddrive/core/lqr.h"
#include "ddrive/core/simulation.h"

namespace {

using nlohmann::json;

std::vector<double> parse_list(const std::string& text, const std::string& name) {
  std::vector<double> values;
  std::stringstream stream(text);
  std::string item;
  while (std::getline(stream, item, ',')) {
    std::size_t used = 0;
    double value = 0.0;
    try {
      value = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != item.size() || item.empty()) {
      throw ddrive::ConfigError(name, "'" + item + "' is not a number");
    }
    values.push_back(value);
  }
  return values;
}

// The JSON document in `path`, or nothing after saying why on stderr.
std::optional<json> read_json(const std::string& path) {
  std::ifstream input(path);
  if (!input) {
    std::cerr << "ddrive-sim: cannot read " << path << "\n";
    return std::nullopt;
  }
  try {
    return json::parse(input);
  } catch (const json::parse_error& error) {
    std::cerr << "ddrive-sim: " << path << " is not JSON: " << error.what() << "\n";
    return std::nullopt;
  }
}

bool write_file(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  if (!out) std::cerr << "ddrive-sim: cannot write " << path << "\n";
  return static_cast<bool>(out);
}

// The run's files go out a chunk at a time: no copy of the whole run in memory.
constexpr std::size_t kWriteChunk = 64 * 1024;  // [bytes]

// The frames as CSV rows through one reused buffer: no allocation per row. Nothing without a
// path.
class CsvOutput {
 public:
  // Opens the file and starts the rows with the header; false after saying why.
  bool open(const std::string& path, const ddrive::RunConfig& config) {
    if (path.empty()) return true;
    path_ = path;
    file_.open(path, std::ios::binary);
    if (!file_) {
      std::cerr << "ddrive-sim: cannot write " << path << "\n";
      return false;
    }
    rows_.reserve(kWriteChunk + 4096);
    rows_ += ddrive::api::csv_header(config.plant.has_value(),
                                     config.control.law == ddrive::ControlLaw::kMpc);
    return true;
  }

  void add(const ddrive::Frame& frame) {
    if (!file_.is_open()) return;
    ddrive::api::append_frame_csv(rows_, frame);
    if (rows_.size() >= kWriteChunk) write_rows();
  }

  // Writes the rows left and closes the file; false after saying why.
  bool close() {
    if (!file_.is_open()) return true;
    write_rows();
    file_.close();
    if (!file_) {
      std::cerr << "ddrive-sim: cannot write " << path_ << "\n";
      return false;
    }
    return true;
  }

 private:
  void write_rows() {
    file_.write(rows_.data(), static_cast<std::streamsize>(rows_.size()));
    rows_.clear();
  }

  std::string path_;
  std::ofstream file_;
  std::string rows_;
};

// The run as an MCAP file (run_mcap.h). Nothing without a path.
class McapOutput {
 public:
  // Opens the file and starts the recording; false after saying why.
  bool open(const std::string& path, const ddrive::RunConfig& config) {
    if (path.empty()) return true;
    path_ = path;
    file_.open(path, std::ios::binary);
    if (!file_) {
      std::cerr << "ddrive-sim: cannot write " << path << "\n";
      return false;
    }
    mcap_.emplace(config, ddrive::api::dump(ddrive::api::encode_config(config)),
                  ddrive::api::mcap::KeyValues{{"source", "ddrive-sim"}});
    return true;
  }

  void add(const ddrive::Frame& frame) {
    if (!mcap_) return;
    mcap_->add(frame);
    if (mcap_->pending_bytes() >= kWriteChunk) write_taken();
  }

  // Records how the run ended, writes the rest and closes the file; false after saying why.
  bool finish(const ddrive::RunMetrics& metrics) {
    if (!mcap_) return true;
    const bool faulted = metrics.stop_reason == ddrive::StopReason::kFault;
    mcap_->finish(
        {faulted ? "faulted" : "finished", metrics.stop_reason,
         faulted ? std::optional<std::string>("a non-finite pose or command") : std::nullopt});
    write_taken();
    file_.close();
    if (!file_) {
      std::cerr << "ddrive-sim: cannot write " << path_ << "\n";
      return false;
    }
    return true;
  }

 private:
  void write_taken() {
    const std::string bytes = mcap_->take_bytes();
    file_.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  }

  std::string path_;
  std::ofstream file_;
  std::optional<ddrive::api::RunMcap> mcap_;
};

int run(const std::string& config_path, const std::string& csv_path, const std::string& mcap_path) {
  const std::optional<json> read = read_json(config_path);
  if (!read) return 2;
  ddrive::RunConfig config;
  try {
    config = ddrive::api::decode_config(*read);
  } catch (const ddrive::ConfigError& error) {
    std::cerr << "ddrive-sim: invalid config: " << error.what() << "\n";
    return 2;
  }
  CsvOutput csv;
  McapOutput mcap;
  if (!csv.open(csv_path, config) || !mcap.open(mcap_path, config)) return 2;
  ddrive::Simulation simulation(config);
  while (std::optional<ddrive::Frame> frame = simulation.step()) {
    mcap.add(*frame);
    csv.add(*frame);
  }
  if (!csv.close() || !mcap.finish(simulation.metrics())) return 2;
  json summary = ddrive::api::metrics_to_json(simulation.metrics());
  summary["feasibility"] = ddrive::api::feasibility_to_json(ddrive::check_feasibility(config));
  std::cout << summary.dump(2) << "\n";
  return simulation.stop_reason() == ddrive::StopReason::kFault ? 3 : 0;
}

// The wheel speeds the config's reference asks for against the motor map's limits.
int check(const std::string& config_path) {
  const std::optional<json> document = read_json(config_path);
  if (!document) return 2;
  try {
    const ddrive::RunConfig config = ddrive::api::decode_config(*document);
    const ddrive::Feasibility feasibility = ddrive::check_feasibility(config);
    std::cout << ddrive::api::feasibility_to_json(feasibility).dump(2) << "\n";
    return feasibility.feasible ? 0 : 1;
  } catch (const ddrive::ConfigError& error) {
    std::cerr << "ddrive-sim: invalid config: " << error.what() << "\n";
    return 2;
  }
}

int compare(const std::string& suite_path, bool markdown, const std::string& csv_path,
            bool print_suite) {
  if (print_suite) {
    std::cout << ddrive::api::standard_suite().dump(2) << "\n";
    return 0;
  }
  std::optional<json> document = ddrive::api::standard_suite();
  if (!suite_path.empty()) document = read_json(suite_path);
  if (!document) return 2;
  ddrive::api::Suite suite;
  try {
    suite = ddrive::api::decode_suite(*document);
  } catch (const ddrive::api::ApiError& error) {
    std::cerr << "ddrive-sim: invalid suite: " << error.what() << "\n";
    return 2;
  } catch (const ddrive::ConfigError& error) {
    std::cerr << "ddrive-sim: invalid suite: " << error.what() << "\n";
    return 2;
  }
  const ddrive::api::Scorecard card = ddrive::api::run_suite(suite);
  if (!csv_path.empty() && !write_file(csv_path, ddrive::api::scorecard_csv(suite, card))) return 2;
  if (markdown) {
    std::cout << ddrive::api::scorecard_markdown(suite, card);
  } else {
    std::cout << ddrive::api::scorecard_to_json(suite, card).dump(2) << "\n";
  }
  return 0;
}

// The tuner's answer as JSON, or with --markdown the base against the tuned variant as a
// scorecard; --progress prints each evaluation to stderr.
int tune(const std::string& tune_path, bool markdown, bool progress) {
  const std::optional<json> document = read_json(tune_path);
  if (!document) return 2;
  ddrive::api::TuneSpec spec;
  try {
    spec = ddrive::api::decode_tune(*document);
  } catch (const ddrive::api::ApiError& error) {
    std::cerr << "ddrive-sim: invalid tune: " << error.what() << "\n";
    return 2;
  } catch (const ddrive::ConfigError& error) {
    std::cerr << "ddrive-sim: invalid tune: " << error.what() << "\n";
    return 2;
  }
  const json answer = ddrive::api::run_tune(spec, [progress](const ddrive::api::TraceEntry& entry) {
    if (progress) std::cerr << ddrive::api::trace_entry_to_json(entry).dump() << "\n";
  });
  if (!markdown) {
    std::cout << answer.dump(2) << "\n";
    return 0;
  }
  json suite = (*document)["suite"];
  suite["variants"] =
      json::array({{{"name", "base"}, {"patch", spec.base}},
                   {{"name", "tuned"}, {"patch", answer["best"]["variant_patch"]}}});
  const ddrive::api::Suite both = ddrive::api::decode_suite(suite);
  std::cout << "objective: base " << answer["base"]["objective"].dump() << ", tuned "
            << answer["best"]["objective"].dump() << " after " << answer["evaluations"].dump()
            << " evaluations in " << answer["seconds"].get<double>()
            << " s (stopped: " << answer["stopped"].get<std::string>() << ")\n";
  if (answer["validation"].contains("best")) {
    std::cout << "validation seeds " << answer["validation"]["seeds"].dump() << ": base "
              << answer["validation"]["base"]["objective"].dump() << ", tuned "
              << answer["validation"]["best"]["objective"].dump() << "\n";
  }
  std::cout << "patch: " << answer["best"]["patch"].dump() << "\n\n";
  std::cout << ddrive::api::scorecard_markdown(both, ddrive::api::run_suite(both));
  return 0;
}

int gain(double v, double theta, double dt, const std::string& q_text, const std::string& r_text) {
  try {
    const std::vector<double> q = parse_list(q_text, "--q");
    const std::vector<double> r = parse_list(r_text, "--r");
    if (q.size() != 3) throw ddrive::ConfigError("--q", "needs 3 comma-separated weights");
    if (r.size() != 2) throw ddrive::ConfigError("--r", "needs 2 comma-separated costs");
    const ddrive::LqrSolver solver(
        ddrive::StateMatrix(ddrive::State(q[0], q[1], q[2]).asDiagonal()),
        ddrive::InputWeight(ddrive::Input(r[0], r[1]).asDiagonal()), dt);
    const ddrive::LqrSolution solution = solver.solve(v, theta);
    json k = json::array();
    for (int i = 0; i < 2; ++i) k.push_back({solution.k(i, 0), solution.k(i, 1), solution.k(i, 2)});
    json p = json::array();
    for (int i = 0; i < 3; ++i) p.push_back({solution.p(i, 0), solution.p(i, 1), solution.p(i, 2)});
    json eigenvalues = json::array();
    for (const std::complex<double>& value : solution.eigenvalues) {
      eigenvalues.push_back({{"re", value.real()}, {"im", value.imag()}});
    }
    const json out{{"K", k},
                   {"P", p},
                   {"eigenvalues", eigenvalues},
                   {"spectral_radius", solution.spectral_radius},
                   {"converged", solution.converged},
                   {"iterations", solution.iterations},
                   {"residual", solution.residual}};
    std::cout << out.dump(2) << "\n";
    return solution.converged ? 0 : 3;
  } catch (const std::invalid_argument& error) {
    std::cerr << "ddrive-sim gain: " << error.what() << "\n";
    return 2;
  }
}

// Identifies a recorded run's frames, or the config's simulated plant driven by the
// excitation: its constraints' motor map times the plant's gains, lags and dead time are the
// truth, which is printed beside the fit; the excitation starts from the report's map.
int identify(const std::string& csv_path, const std::string& plant_path,
             ddrive::ExcitationOptions excitation, const std::string& signal) {
  using Clock = std::chrono::system_clock;
  const auto created =
      std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now().time_since_epoch())
          .count();
  try {
    if (const auto parsed = ddrive::parse_excitation_signal(signal)) {
      excitation.signal = *parsed;
    } else {
      throw ddrive::ConfigError("--signal", "must be prbs, steps or chirp, got " + signal);
    }
    ddrive::IdentificationOptions options;
    ddrive::IdentificationRecord record;
    std::optional<ddrive::RunConfig> truth;
    if (!plant_path.empty()) {
      const std::optional<json> document = read_json(plant_path);
      if (!document) return 2;
      truth = ddrive::api::decode_config(*document);
      ddrive::validate(excitation);
      options.amplitude = excitation.amplitude;
      record = ddrive::drive_simulated(
          *truth, ddrive::make_excitation(excitation, ddrive::MotorModel{}, truth->dt));
    } else {
      std::ifstream input(csv_path, std::ios::binary);
      if (!input) {
        std::cerr << "ddrive-sim: cannot read " << csv_path << "\n";
        return 2;
      }
      std::stringstream text;
      text << input.rdbuf();
      record = ddrive::api::record_from_csv(text.str());
    }
    const ddrive::IdentificationResult result = ddrive::identify(record, options);
    json out = ddrive::api::identification_to_json(result, std::nullopt, created);
    if (truth) {
      const ddrive::PlantConfig plant = truth->plant.value_or(ddrive::PlantConfig{});
      const auto wheel = [&](const ddrive::WheelMotor& motor, std::size_t i) {
        const auto direction = [&](const ddrive::MotorDirection& d) {
          return json{{"slope", d.slope / plant.motor_gain[i]}, {"deadband", d.deadband}};
        };
        return json{{"time_constant", plant.motor_lag[i]},
                    {"forward", direction(motor.forward)},
                    {"reverse", direction(motor.reverse)}};
      };
      out["truth"] = {{"wheels",
                       {{"left", wheel(truth->constraints.motor.left, 0)},
                        {"right", wheel(truth->constraints.motor.right, 1)}}},
                      {"latency", plant.latency}};
      out["excitation"] = ddrive::api::excitation_options_to_json(excitation);
    }
    std::cout << out.dump(2) << "\n";
    return result.ok ? 0 : 1;
  } catch (const ddrive::ConfigError& error) {
    std::cerr << "ddrive-sim identify: " << error.what() << "\n";
    return 2;
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"ddrive-sim: LQR tracking of a differential-drive robot, simulated"};
  app.require_subcommand(1);

  std::string config_path;
  std::string csv_path;
  CLI::App* run_command = app.add_subcommand("run", "run a config, print the summary as JSON");
  run_command->add_option("config", config_path, "config file (JSON)")->required();
  run_command->add_option("--csv", csv_path, "write the frames to this CSV file");
  std::string mcap_path;
  run_command->add_option("--mcap", mcap_path,
                          "write the run to this MCAP file (for Foxglove and the MCAP tools)");

  std::string check_path;
  CLI::App* check_command = app.add_subcommand(
      "check", "print the reference's wheel demands against the limits; exit 1 if infeasible");
  check_command->add_option("config", check_path, "config file (JSON)")->required();

  std::string suite_path;
  bool markdown = false;
  std::string scores_csv;
  bool print_suite = false;
  CLI::App* compare_command = app.add_subcommand(
      "compare", "run a scenario suite x variants x seeds, print the scorecard as JSON");
  compare_command->add_option("suite", suite_path, "suite file (JSON); the standard suite if none");
  compare_command->add_flag("--markdown", markdown, "print the tables as Markdown instead");
  compare_command->add_option("--csv", scores_csv, "write one row per run to this CSV file");
  compare_command->add_flag("--print-suite", print_suite, "print the standard suite and exit");

  std::string tune_path;
  bool tune_markdown = false;
  bool tune_progress = false;
  CLI::App* tune_command = app.add_subcommand(
      "tune", "tune a variant's parameters on a suite, print the answer as JSON");
  tune_command->add_option("tune", tune_path, "tune document (JSON)")->required();
  tune_command->add_flag("--markdown", tune_markdown,
                         "print the base against the tuned variant as Markdown instead");
  tune_command->add_flag("--progress", tune_progress, "print each evaluation to stderr");

  double v = 0.3;
  double theta = 0.0;
  double dt = 0.05;
  std::string q_text = "1,1,1";
  std::string r_text = "1,1";
  CLI::App* gain_command = app.add_subcommand("gain", "print K, P and the closed-loop eigenvalues");
  gain_command->add_option("--v", v, "V_d [m/s]; --v=-0.5 for a negative value");
  gain_command->add_option("--theta", theta, "theta_d [rad]");
  gain_command->add_option("--dt", dt, "control period [s]");
  gain_command->add_option("--q", q_text, "diagonal of Q, comma-separated");
  gain_command->add_option("--r", r_text, "diagonal of R, comma-separated");

  std::string identify_csv;
  std::string identify_plant;
  std::string signal = "prbs";
  ddrive::ExcitationOptions excitation;
  CLI::App* identify_command = app.add_subcommand(
      "identify", "fit the wheels' motor map, lag and dead time; print them as JSON");
  identify_command->add_option("run", identify_csv, "a run's frames (CSV, as run --csv writes)");
  identify_command->add_option("--plant", identify_plant,
                               "drive the excitation on this config's simulated plant instead");
  identify_command->add_option("--signal", signal, "prbs, steps or chirp (with --plant)");
  identify_command->add_option("--duration", excitation.duration, "[s] (with --plant)");
  identify_command->add_option("--amplitude", excitation.amplitude,
                               "share of the range above the deadband (with --plant)");
  identify_command->add_option("--seed", excitation.seed, "the excitation's seed (with --plant)");

  CLI11_PARSE(app, argc, argv);
  if (identify_command->parsed()) {
    if (identify_csv.empty() == identify_plant.empty()) {
      std::cerr << "ddrive-sim identify: give a run's CSV or --plant CONFIG.json\n";
      return 2;
    }
    return identify(identify_csv, identify_plant, excitation, signal);
  }
  if (run_command->parsed()) return run(config_path, csv_path, mcap_path);
  if (check_command->parsed()) return check(check_path);
  if (compare_command->parsed()) return compare(suite_path, markdown, scores_csv, print_suite);
  if (tune_command->parsed()) return tune(tune_path, tune_markdown, tune_progress);
  return gain(v, theta, dt, q_text, r_text);
}
