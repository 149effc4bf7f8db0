// Auto-tuning on the scorecard: the config values (LQR weights, margins, ...) that minimize a
// weighted sum of scorecard figures under constraints, over a suite's scenarios and seeds.
//
//   {"suite": {"scenarios": [...], "seeds": [1, 2]},          as for compare, without variants
//    "base": {...a merge patch...},                             the variant tuned and judged
//    against "parameters": [{"pointer": ["/lqr/q/0", "/lqr/q/1"], "range": [0.1, 100], "scale":
//    "log"}], "objective": {"figures": {"mean_error_after_2s": 1, "path_deviation_rms": 1},
//                  "constraints": {"saturated_fraction": {"max": 0.02},
//                                  "smoothness": {"max_ratio": 1.5}}},
//    "budget": {"evaluations": 300, "seconds": 120}, "seed": 1,
//    "search": {"global": "crs2", "local": "bobyqa", "global_share": 0.7},
//    "validation_seeds": [3, 4],
//    "robust": {"motor_gain": 0.1, "latency_steps": 1}}
//
// The search runs on the unit box: a parameter's value is lo + u (hi - lo) on a linear scale
// and lo (hi / lo)^u on a log scale, u in [0, 1]. A candidate is scored by the scorecard's
// runner on every scenario x seed (x perturbed plant with `robust`); the constraints enter as
// an exact penalty:
//
//   score = J + M sum_c max(0, g_c / limit_c - 1),   M = 10 max(|J_base|, 1e-9)
//
// where J is the weighted sum of the summary's figures (the worst plant's), g_c the constraint's
// figure (the worst plant's) and limit_c its `max` or `max_ratio` x the base's figure. A
// candidate the config validation refuses scores J_base + 10 M and is infeasible.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "ddrive/api/scorecard.h"

namespace ddrive::api {

enum class ParameterScale { kLinear, kLog };

// One searched dimension: every pointer takes the same value ("tied").
struct TuneParameter {
  std::vector<std::string> pointers;  // JSON pointers to numbers of the config document
  double lo = 0.0;
  double hi = 1.0;
  ParameterScale scale = ParameterScale::kLinear;
  bool integer = false;  // the config's field is a whole number: values are rounded
};

// The parameter's value at u in [0, 1] (u is clamped), and back.
double parameter_value(const TuneParameter& parameter, double unit);
double parameter_unit(const TuneParameter& parameter, double value);

struct TuneConstraint {
  std::string figure;               // a summary figure (summary_figure_names())
  std::optional<double> max;        // g <= max
  std::optional<double> max_ratio;  // g <= max_ratio x the base's g
};

struct TuneBudget {
  std::size_t evaluations = 300;  // candidates scored, the base not counted
  double seconds = 120.0;         // [s] of wall time; the evaluation under way finishes
};

enum class GlobalSearch { kCrs2, kEsch, kDirectL, kRandom, kNone };
enum class LocalSearch { kBobyqa, kCobyla, kNone };

struct SearchOptions {
  TuneBudget budget;
  std::uint64_t seed = 1;
  GlobalSearch global = GlobalSearch::kCrs2;
  LocalSearch local = LocalSearch::kBobyqa;
  double global_share = 0.7;  // of the evaluations, for the global stage
};

// Each candidate is also run on plants with both motor gains x (1 -+ motor_gain) and with
// latency_steps more steps of latency; the worst plant counts. Scenarios on the report's
// plants (no "plant") are run unperturbed.
struct RobustOptions {
  double motor_gain = 0.1;
  int latency_steps = 1;
};

struct TuneSpec {
  Suite suite;          // the scenarios and search seeds; its one variant is the base
  nlohmann::json base;  // the base's merge patch
  std::vector<TuneParameter> parameters;
  std::vector<std::pair<std::string, double>> objective;  // figure, weight
  std::vector<TuneConstraint> constraints;
  SearchOptions search;
  std::vector<std::uint64_t> validation_seeds;
  std::optional<RobustOptions> robust;
  nlohmann::json patch_template;  // the merge patch the parameters are written into
};

struct TuneLimits {
  SuiteLimits suite;  // over the search's runs (scenarios x plants x seeds), per evaluation
  std::size_t max_evaluations = 5000;
  double max_seconds = 900.0;  // [s]
};

// Decodes and checks a tune document: the suite with the base, every parameter against every
// scenario's config, the objective's figures, the budget, the seeds and the robust plants.
// Absent members take the defaults (tune.h's header comment; parameters: the diagonals of
// lqr.q with x and y tied in [0.1, 100] and of lqr.r in [0.1, 10], lqr.integral.q tied in
// [0.1, 30] when the base integrates, all log, and trajectory.time_scaling.margin in
// [0.6, 0.95] when the base scales time).
// @throws ApiError 422 naming the field by JSON pointer into the document: an inverted or
//         empty range, a pointer that names no number of a scenario's config (or an array the
//         scenarios do not share), a log scale over a range reaching 0, a budget of 0, an
//         unknown figure, an objective with no figure, a validation seed the search uses.
// @throws ApiError 413 when the suite, the budget or the seconds are above `limits`.
TuneSpec decode_tune(const nlohmann::json& document, const TuneLimits& limits = {});

// One scored candidate.
struct Evaluation {
  double objective = 0.0;  // J, the weighted sum of figures (the worst plant's)
  double violation = 0.0;  // sum of the relative constraint excesses; 0 when feasible
  bool refused = false;    // the config validation refused it
  double score = 0.0;      // what the search minimizes (the penalty in the header comment)
  bool feasible() const { return !refused && violation == 0.0; }
};

struct TraceEntry {
  std::size_t evaluation = 0;  // 1, 2, ...
  std::string stage;           // "global", "local"
  std::vector<double> values;  // per parameter, in its own units
  Evaluation result;
  double best_score = 0.0;  // the best so far: the lowest feasible score, else the lowest
  double started = 0.0;     // [s] after the search began
};

struct SearchResult {
  std::vector<TraceEntry> trace;
  std::optional<std::size_t> best;  // index into trace
  std::string stopped;              // "evaluations", "seconds", "converged", "cancelled"
  double seconds = 0.0;             // [s]
};

using Evaluate = std::function<Evaluation(const std::vector<double>& values)>;

// Minimizes `evaluate` over the parameters' box from `start` (values in the parameters'
// units): the global stage on global_share of the evaluations (NLopt's CRS2 with local
// mutation, ESCH or DIRECT-L, seeded with nlopt::srand(seed); or uniform random points from
// a mt19937_64 seeded with `seed`), then a local polish (BOBYQA or COBYLA) from the best point
// on what is left. Deterministic per seed while the seconds do not run out. `on_step` is
// called after each evaluation; a true `cancel` stops before the next one.
// @throws std::invalid_argument when there are no parameters.
SearchResult search(const std::vector<TuneParameter>& parameters, const std::vector<double>& start,
                    const Evaluate& evaluate, const SearchOptions& options,
                    const std::function<void(const TraceEntry&)>& on_step = {},
                    const std::atomic<bool>* cancel = nullptr);

// Runs the tune: the base, the search, then the best and the base on the validation seeds.
// `on_step` as for search(). Never throws for a spec decode_tune() returned.
//   {"parameters": [...], "best": {"patch", "variant_patch", "values", "objective",
//    "feasible", "rows", "summary"}, "base": {"values", "objective", "rows", "summary"},
//    "trace": [{"evaluation", "stage", "values", "objective", "score", "feasible", "best"}],
//    "validation": {"seeds", "best": {"objective", "rows", "summary"}, "base": {...}},
//    "evaluations", "seconds", "stopped"}
nlohmann::json run_tune(const TuneSpec& spec,
                        const std::function<void(const TraceEntry&)>& on_step = {},
                        const std::atomic<bool>* cancel = nullptr);

// A trace entry as the answer and the job's progress carry it.
nlohmann::json trace_entry_to_json(const TraceEntry& entry);

}  // namespace ddrive::api
