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

// A file written in chunks that says why when it cannot be opened or written.
class OutputFile {
 public:
  bool open(const std::string& path) {
    path_ = path;
    file_.open(path, std::ios::binary);
    return file_ ? true : fail();
  }
  bool is_open() const { return file_.is_open(); }
  void write(const std::string& bytes) {
    file_.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  }
  // Closes the file; false after saying why (a write that failed shows here).
  bool close() {
    file_.close();
    return file_ ? true : fail();
  }

 private:
  bool fail() const {
    std::cerr << "ddrive-sim: cannot write " << path_ << "\n";
    return false;
  }

  std::string path_;
  std::ofstream file_;
};

// The frames as CSV rows through one reused buffer: no allocation per row. Nothing without a
// path.
class CsvOutput {
 public:
  // Opens the file and starts the rows with the header; false after saying why.
  bool open(const std::string& path, const ddrive::RunConfig& config) {
    if (path.empty()) return true;
    if (!file_.open(path)) return false;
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
    return file_.close();
  }

 private:
  void write_rows() {
    file_.write(rows_);
    rows_.clear();
  }

  OutputFile file_;
  std::string rows_;
};

// The run as an MCAP file (run_mcap.h). Nothing without a path.
class McapOutput {
 public:
  // Opens the file and starts the recording; false after saying why.
  bool open(const std::string& path, const ddrive::RunConfig& config) {
    if (path.empty()) return true;
    if (!file_.open(path)) return false;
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
    return file_.close();
  }

 private:
  void write_taken() { file_.write(mcap_->take_bytes()); }

  OutputFile file_;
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

// Each subcommand's arguments, as its options fill them.
struct RunArgs {
  std::string config_path;
  std::string csv_path;
  std::string mcap_path;
};
struct CompareArgs {
  std::string suite_path;
  bool markdown = false;
  std::string csv_path;
  bool print_suite = false;
};
struct TuneArgs {
  std::string path;
  bool markdown = false;
  bool progress = false;
};
struct GainArgs {
  double v = 0.3;
  double theta = 0.0;
  double dt = 0.05;
  std::string q_text = "1,1,1";
  std::string r_text = "1,1";
};
struct IdentifyArgs {
  std::string csv_path;
  std::string plant_path;
  std::string signal = "prbs";
  ddrive::ExcitationOptions excitation;
};

CLI::App* add_run_command(CLI::App& app, RunArgs& args) {
  CLI::App* command = app.add_subcommand("run", "run a config, print the summary as JSON");
  command->add_option("config", args.config_path, "config file (JSON)")->required();
  command->add_option("--csv", args.csv_path, "write the frames to this CSV file");
  command->add_option("--mcap", args.mcap_path,
                      "write the run to this MCAP file (for Foxglove and the MCAP tools)");
  return command;
}

CLI::App* add_check_command(CLI::App& app, std::string& config_path) {
  CLI::App* command = app.add_subcommand(
      "check", "print the reference's wheel demands against the limits; exit 1 if infeasible");
  command->add_option("config", config_path, "config file (JSON)")->required();
  return command;
}

CLI::App* add_compare_command(CLI::App& app, CompareArgs& args) {
  CLI::App* command = app.add_subcommand(
      "compare", "run a scenario suite x variants x seeds, print the scorecard as JSON");
  command->add_option("suite", args.suite_path, "suite file (JSON); the standard suite if none");
  command->add_flag("--markdown", args.markdown, "print the tables as Markdown instead");
  command->add_option("--csv", args.csv_path, "write one row per run to this CSV file");
  command->add_flag("--print-suite", args.print_suite, "print the standard suite and exit");
  return command;
}

CLI::App* add_tune_command(CLI::App& app, TuneArgs& args) {
  CLI::App* command = app.add_subcommand(
      "tune", "tune a variant's parameters on a suite, print the answer as JSON");
  command->add_option("tune", args.path, "tune document (JSON)")->required();
  command->add_flag("--markdown", args.markdown,
                    "print the base against the tuned variant as Markdown instead");
  command->add_flag("--progress", args.progress, "print each evaluation to stderr");
  return command;
}

CLI::App* add_gain_command(CLI::App& app, GainArgs& args) {
  CLI::App* command = app.add_subcommand("gain", "print K, P and the closed-loop eigenvalues");
  command->add_option("--v", args.v, "V_d [m/s]; --v=-0.5 for a negative value");
  command->add_option("--theta", args.theta, "theta_d [rad]");
  command->add_option("--dt", args.dt, "control period [s]");
  command->add_option("--q", args.q_text, "diagonal of Q, comma-separated");
  command->add_option("--r", args.r_text, "diagonal of R, comma-separated");
  return command;
}

CLI::App* add_identify_command(CLI::App& app, IdentifyArgs& args) {
  CLI::App* command = app.add_subcommand(
      "identify", "fit the wheels' motor map, lag and dead time; print them as JSON");
  command->add_option("run", args.csv_path, "a run's frames (CSV, as run --csv writes)");
  command->add_option("--plant", args.plant_path,
                      "drive the excitation on this config's simulated plant instead");
  command->add_option("--signal", args.signal, "prbs, steps or chirp (with --plant)");
  command->add_option("--duration", args.excitation.duration, "[s] (with --plant)");
  command->add_option("--amplitude", args.excitation.amplitude,
                      "share of the range above the deadband (with --plant)");
  command->add_option("--seed", args.excitation.seed, "the excitation's seed (with --plant)");
  return command;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"ddrive-sim: LQR tracking of a differential-drive robot, simulated"};
  app.require_subcommand(1);
  RunArgs run_args;
  CLI::App* run_command = add_run_command(app, run_args);
  std::string check_path;
  CLI::App* check_command = add_check_command(app, check_path);
  CompareArgs compare_args;
  CLI::App* compare_command = add_compare_command(app, compare_args);
  TuneArgs tune_args;
  CLI::App* tune_command = add_tune_command(app, tune_args);
  GainArgs gain_args;
  add_gain_command(app, gain_args);
  IdentifyArgs identify_args;
  CLI::App* identify_command = add_identify_command(app, identify_args);

  CLI11_PARSE(app, argc, argv);
  if (identify_command->parsed()) {
    if (identify_args.csv_path.empty() == identify_args.plant_path.empty()) {
      std::cerr << "ddrive-sim identify: give a run's CSV or --plant CONFIG.json\n";
      return 2;
    }
    return identify(identify_args.csv_path, identify_args.plant_path, identify_args.excitation,
                    identify_args.signal);
  }
  if (run_command->parsed()) {
    return run(run_args.config_path, run_args.csv_path, run_args.mcap_path);
  }
  if (check_command->parsed()) return check(check_path);
  if (compare_command->parsed()) {
    return compare(compare_args.suite_path, compare_args.markdown, compare_args.csv_path,
                   compare_args.print_suite);
  }
  if (tune_command->parsed()) return tune(tune_args.path, tune_args.markdown, tune_args.progress);
  return gain(gain_args.v, gain_args.theta, gain_args.dt, gain_args.q_text, gain_args.r_text);
}
