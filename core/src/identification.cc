// Output-error identification of the wheels' motor map, lag and dead time: nested grid
// searches over the dead time and each wheel's time constant, with a linear least-squares
// fit of the motor map at every point (see identification.h).
#include "ddrive/core/identification.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <random>
#include <sstream>
#include <stdexcept>

#include "ddrive/core/angle.h"
#include "ddrive/core/plant.h"

namespace ddrive {
namespace {

constexpr int kWheels = 2;
constexpr const char* kWheelNames[kWheels] = {"left", "right"};
constexpr int kColumns = 4;  // theta = (1/s_f, L_f/s_f, 1/s_r, L_r/s_r)
using Row = Eigen::Matrix<double, 1, kColumns>;
using Theta = Eigen::Matrix<double, kColumns, 1>;
using Regressors = Eigen::Matrix<double, Eigen::Dynamic, kColumns>;
constexpr double kInfinity = std::numeric_limits<double>::infinity();

std::string format(double value, int precision = 3) {
  std::ostringstream out;
  out.precision(precision);
  out << value;
  return out.str();
}

// The record on a clock that starts at its first event, the commands' changes only, and the
// samples' interval ends as indices into one sorted list of probe times.
struct Prepared {
  std::vector<double> command_t;                  // [s]
  std::vector<std::array<int, 2>> command_n;      // [counts]
  std::vector<double> probe_t;                    // [s]
  std::vector<std::array<std::size_t, 2>> span;   // a sample's (begin, end) probe
  std::vector<double> width;                      // [s], t_end - t_begin
  std::array<Eigen::VectorXd, kWheels> measured;  // [rad/s]
  std::vector<std::size_t> kept;                  // index of each kept sample in the record
};

Prepared prepare(const IdentificationRecord& record) {
  Prepared prepared;
  double origin = kInfinity;
  for (const IdentificationCommand& command : record.commands) {
    if (std::isfinite(command.t)) origin = std::min(origin, command.t);
  }
  for (const SpeedSample& sample : record.speeds) {
    if (std::isfinite(sample.t_begin)) origin = std::min(origin, sample.t_begin);
  }
  if (!std::isfinite(origin)) return prepared;

  std::vector<IdentificationCommand> commands;
  for (const IdentificationCommand& command : record.commands) {
    if (std::isfinite(command.t)) commands.push_back(command);
  }
  std::stable_sort(
      commands.begin(), commands.end(),
      [](const IdentificationCommand& a, const IdentificationCommand& b) { return a.t < b.t; });
  std::array<int, 2> last{0, 0};
  for (const IdentificationCommand& command : commands) {
    const std::array<int, 2> n{std::clamp(command.left, -kMaxCommand, kMaxCommand),
                               std::clamp(command.right, -kMaxCommand, kMaxCommand)};
    if (n == last) continue;
    prepared.command_t.push_back(command.t - origin);
    prepared.command_n.push_back(n);
    last = n;
  }

  std::vector<double> times;
  std::vector<std::size_t> usable;
  for (std::size_t k = 0; k < record.speeds.size(); ++k) {
    const SpeedSample& sample = record.speeds[k];
    if (!std::isfinite(sample.t_begin) || !std::isfinite(sample.t_end) ||
        !std::isfinite(sample.left) || !std::isfinite(sample.right) ||
        !(sample.t_end > sample.t_begin)) {
      continue;
    }
    usable.push_back(k);
    times.push_back(sample.t_begin - origin);
    times.push_back(sample.t_end - origin);
  }
  std::sort(times.begin(), times.end());
  times.erase(std::unique(times.begin(), times.end()), times.end());
  prepared.probe_t = times;
  const auto probe = [&](double t) {
    return static_cast<std::size_t>(std::lower_bound(times.begin(), times.end(), t) -
                                    times.begin());
  };
  for (int wheel = 0; wheel < kWheels; ++wheel) {
    prepared.measured[static_cast<std::size_t>(wheel)].resize(
        static_cast<Eigen::Index>(usable.size()));
  }
  for (std::size_t i = 0; i < usable.size(); ++i) {
    const SpeedSample& sample = record.speeds[usable[i]];
    prepared.span.push_back({probe(sample.t_begin - origin), probe(sample.t_end - origin)});
    prepared.width.push_back(times[prepared.span.back()[1]] - times[prepared.span.back()[0]]);
    prepared.measured[0](static_cast<Eigen::Index>(i)) = sample.left;
    prepared.measured[1](static_cast<Eigen::Index>(i)) = sample.right;
    prepared.kept.push_back(usable[i]);
  }
  return prepared;
}

// The regressors of one command for one wheel: u = row . theta.
Row regressor(int n, double stall_forward, double stall_reverse) {
  Row row = Row::Zero();
  const double counts = static_cast<double>(n);
  if (counts > stall_forward) {
    row << counts, -1.0, 0.0, 0.0;  // u = n / s_f - L_f / s_f
  } else if (counts < -stall_reverse) {
    row << 0.0, 0.0, counts, 1.0;  // u = n / s_r + L_r / s_r
  }
  return row;
}

// One wheel's data and the lag simulation of its regressors.
class WheelFit {
 public:
  WheelFit(const Prepared& data, int wheel) : data_(data), wheel_(wheel) {
    const auto samples = static_cast<Eigen::Index>(data.span.size());
    x_.resize(samples, kColumns);
    angles_.resize(static_cast<Eigen::Index>(data.probe_t.size()), kColumns);
    classify(0.0, 0.0);
  }

  // Commands of magnitude <= the stall thresholds [counts] stall; true if that changed which
  // commands do.
  bool classify(double stall_forward, double stall_reverse) {
    std::vector<Row> rows;
    rows.reserve(data_.command_n.size());
    for (const std::array<int, 2>& n : data_.command_n) {
      rows.push_back(regressor(n[static_cast<std::size_t>(wheel_)], stall_forward, stall_reverse));
    }
    bool changed = rows.size() != rows_.size();
    for (std::size_t j = 0; !changed && j < rows.size(); ++j) changed = rows[j] != rows_[j];
    rows_ = std::move(rows);
    stall_ = {stall_forward, stall_reverse};
    return changed;
  }

  // The sum of squared output errors at (latency, tau) with the best theta for them.
  double cost(double latency, double tau) {
    simulate(latency, tau);
    return solve_normal(nullptr);
  }

  // theta by a pivoting QR (the accurate solve, for the result), its cost in `ssr`.
  Theta solve(double latency, double tau, double* ssr) {
    simulate(latency, tau);
    Theta theta = Theta::Zero();
    std::vector<Eigen::Index> active = active_columns();
    if (active.empty()) {
      if (ssr) *ssr = measured().squaredNorm();
      return theta;
    }
    Eigen::MatrixXd a(x_.rows(), static_cast<Eigen::Index>(active.size()));
    for (std::size_t c = 0; c < active.size(); ++c) {
      a.col(static_cast<Eigen::Index>(c)) = x_.col(active[c]);
    }
    const Eigen::VectorXd solution = a.colPivHouseholderQr().solve(measured());
    for (std::size_t c = 0; c < active.size(); ++c) {
      theta(active[c]) = solution(static_cast<Eigen::Index>(c));
    }
    if (ssr) *ssr = (x_ * theta - measured()).squaredNorm();
    return theta;
  }

  // The simulated interval means for `theta` at the last simulated (latency, tau).
  Eigen::VectorXd predicted(const Theta& theta) const { return x_ * theta; }
  const Eigen::VectorXd& measured() const {
    return data_.measured[static_cast<std::size_t>(wheel_)];
  }
  const Regressors& regressors() const { return x_; }

 private:
  std::vector<Eigen::Index> active_columns() const {
    std::vector<Eigen::Index> active;
    for (Eigen::Index c = 0; c < kColumns; ++c) {
      if (x_.col(c).cwiseAbs().maxCoeff() > 0.0) active.push_back(c);
    }
    return active;
  }

  // The regressors' interval means: each regressor's piecewise-constant signal, delayed by
  // the latency, through the lag, integrated exactly over the pieces between events:
  //   omega(h) = u + (omega(0) - u) exp(-h / tau)
  //   angle(h) = angle(0) + u h + (omega(0) - u) tau (1 - exp(-h / tau)).
  void simulate(double latency, double tau) {
    const std::vector<double>& probes = data_.probe_t;
    const std::size_t commands = data_.command_t.size();
    Row omega = Row::Zero();
    Row angle = Row::Zero();
    Row u = Row::Zero();
    double t = probes.empty() ? 0.0 : probes.front();
    if (commands > 0) t = std::min(t, data_.command_t.front() + latency);
    std::size_t j = 0;
    for (std::size_t p = 0; p < probes.size();) {
      const double next_command = j < commands ? data_.command_t[j] + latency : kInfinity;
      const double next = std::min(next_command, probes[p]);
      const double h = next - t;
      if (h > 0.0) {
        const double decay = tau > 0.0 ? std::exp(-h / tau) : 0.0;
        const Row gap = omega - u;
        angle += u * h + gap * (tau * (1.0 - decay));
        omega = u + gap * decay;
        t = next;
      }
      if (next_command <= probes[p]) {
        u = rows_[j++];
      } else {
        angles_.row(static_cast<Eigen::Index>(p++)) = angle;
      }
    }
    for (std::size_t k = 0; k < data_.span.size(); ++k) {
      const auto row = static_cast<Eigen::Index>(k);
      x_.row(row) = (angles_.row(static_cast<Eigen::Index>(data_.span[k][1])) -
                     angles_.row(static_cast<Eigen::Index>(data_.span[k][0]))) /
                    data_.width[k];
    }
  }

  // The normal equations (X^T X) theta = X^T y, columns without data held at zero; fast
  // enough for every grid point, with the residual taken explicitly.
  double solve_normal(Theta* out) const {
    Eigen::Matrix<double, kColumns, kColumns> normal = x_.transpose() * x_;
    Theta right = x_.transpose() * measured();
    for (Eigen::Index c = 0; c < kColumns; ++c) {
      if (normal(c, c) > 0.0) continue;
      normal.row(c).setZero();
      normal.col(c).setZero();
      normal(c, c) = 1.0;
      right(c) = 0.0;
    }
    const Theta theta = normal.ldlt().solve(right);
    if (out) *out = theta;
    return (x_ * theta - measured()).squaredNorm();
  }

  const Prepared& data_;
  int wheel_;
  std::vector<Row> rows_;
  std::array<double, 2> stall_{0.0, 0.0};
  Regressors x_;
  Regressors angles_;
};

// A 1-D search over [low, high]: start at `center` with spacing `step`; each round evaluates
// center +- step / 2 and moves to the best of the three, halving the step, until it is below
// `tolerance`; then the vertex of the parabola through the last three points, if better.
// For a unimodal cost the minimum stays within +-step of the center.
template <typename Cost>
double narrow(Cost&& cost, double center, double step, double tolerance, double low, double high,
              double* best_cost) {
  double f_center = *best_cost;
  while (step > tolerance) {
    step *= 0.5;
    const double left = std::max(low, center - step);
    const double right = std::min(high, center + step);
    const double f_left = left < center ? cost(left) : kInfinity;
    const double f_right = right > center ? cost(right) : kInfinity;
    const bool last = step <= tolerance;
    if (last && left < center && right > center && std::isfinite(f_left) &&
        std::isfinite(f_right)) {
      // The parabola through (c - h, f_l), (c, f_c), (c + h, f_r):
      //   vertex = c + h (f_l - f_r) / (2 (f_l - 2 f_c + f_r)).
      const double curvature = f_left - 2.0 * f_center + f_right;
      if (curvature > 0.0 && right - center == center - left) {
        const double vertex = center + step * (f_left - f_right) / (2.0 * curvature);
        if (vertex > left && vertex < right && vertex != center) {
          const double f_vertex = cost(vertex);
          if (f_vertex < std::min({f_left, f_center, f_right})) {
            *best_cost = f_vertex;
            return vertex;
          }
        }
      }
    }
    if (f_left < f_center && f_left <= f_right) {
      center = left;
      f_center = f_left;
    } else if (f_right < f_center) {
      center = right;
      f_center = f_right;
    }
  }
  *best_cost = f_center;
  return center;
}

class Fitter {
 public:
  Fitter(const Prepared& data, const IdentificationOptions& options)
      : options_(options), wheels_{WheelFit(data, 0), WheelFit(data, 1)} {
    low_ = std::log(options.min_lag);
    high_ = std::log(options.max_lag);
    grid_step_ = (high_ - low_) / std::max(1, options.lag_points - 1);
  }

  WheelFit& wheel(int i) { return wheels_[static_cast<std::size_t>(i)]; }

  // The best tau of one wheel at `latency`: from `tau` (0: the coarse grid first), narrowed
  // in log tau to `tolerance`.
  double best_lag(int i, double latency, double* tau, double tolerance) {
    WheelFit& fit = wheel(i);
    const auto cost = [&](double log_tau) { return fit.cost(latency, std::exp(log_tau)); };
    double center = 0.0;
    double step = grid_step_;
    double f_center = kInfinity;
    if (*tau <= 0.0) {
      for (int k = 0; k < options_.lag_points; ++k) {
        const double log_tau = low_ + grid_step_ * k;
        const double f = cost(log_tau);
        if (f < f_center) {
          f_center = f;
          center = log_tau;
        }
      }
    } else {
      center = std::clamp(std::log(*tau), low_, high_);
      f_center = cost(center);
      step = 0.2;  // 20 % about the neighbouring latency's tau
    }
    center = narrow(cost, center, step, tolerance, low_, high_, &f_center);
    *tau = std::exp(center);
    return f_center;
  }

  // The whole cost at `latency`, both wheels at their best tau, warm-started from `tau`.
  double cost(double latency, std::array<double, 2>* tau, double tolerance) {
    double total = 0.0;
    for (int i = 0; i < kWheels; ++i) {
      total += best_lag(i, latency, &(*tau)[static_cast<std::size_t>(i)], tolerance);
    }
    return total;
  }

  // The coarse grid over the latency, each point with the wheels' coarse best tau.
  void coarse(double* latency, std::array<double, 2>* tau) {
    double best = kInfinity;
    const int points =
        std::max(1, static_cast<int>(std::floor(options_.max_latency / options_.latency_step))) + 1;
    for (int k = 0; k < points; ++k) {
      const double d = std::min(options_.max_latency, options_.latency_step * k);
      std::array<double, 2> candidate{0.0, 0.0};
      const double f = cost(d, &candidate, 0.05);
      if (f < best) {
        best = f;
        *latency = d;
        *tau = candidate;
      }
    }
  }

  // The latency narrowed from the coarse grid to its tolerance, tau to its own; each
  // candidate's tau search starts from the best point's.
  void fine(double* latency, std::array<double, 2>* tau) {
    std::array<double, 2> best_tau = *tau;
    double best = cost(*latency, &best_tau, options_.lag_tolerance);
    double f_center = best;
    double best_latency = *latency;
    const auto latency_cost = [&](double d) {
      std::array<double, 2> candidate = best_tau;
      const double f = cost(d, &candidate, options_.lag_tolerance);
      if (f < best) {
        best = f;
        best_tau = candidate;
        best_latency = d;
      }
      return f;
    };
    narrow(latency_cost, *latency, options_.latency_step, options_.latency_tolerance, 0.0,
           options_.max_latency, &f_center);
    *latency = best_latency;
    *tau = best_tau;
  }

 private:
  const IdentificationOptions& options_;
  std::array<WheelFit, kWheels> wheels_;
  double low_ = 0.0;
  double high_ = 0.0;
  double grid_step_ = 0.0;
};

struct DirectionData {
  int commands = 0;        // commands in this direction
  int max_counts = 0;      // the largest magnitude commanded
  int moving_samples = 0;  // measured speed beyond moving_speed this way
};

// What the data holds per wheel and direction, before any fit.
using Seen = std::array<std::array<DirectionData, 2>, kWheels>;

// Why the record cannot identify the wheels (too few samples, too short, too few changes of
// the command), or nothing when it can.
std::optional<std::string> too_short(const Prepared& data, const IdentificationOptions& options) {
  const std::size_t samples = data.span.size();
  const double span = data.probe_t.empty() ? 0.0 : data.probe_t.back() - data.probe_t.front();
  if (samples < 10 || span < options.min_duration) {
    return "the record holds " + std::to_string(samples) + " wheel-speed samples over " +
           format(span) + " s: record at least " + format(options.min_duration) + " s";
  }
  if (data.command_t.size() < static_cast<std::size_t>(options.min_changes)) {
    return "the commands change " + std::to_string(data.command_t.size()) +
           " times: the time constant and the dead time need at least " +
           std::to_string(options.min_changes) + " steps (use the signal prbs or steps)";
  }
  return std::nullopt;
}

// Each wheel's and direction's commands, largest command and samples measured turning faster
// than `moving_speed` [rad/s] that way.
Seen what_data_holds(const Prepared& data, double moving_speed) {
  Seen seen{};
  for (const std::array<int, 2>& n : data.command_n) {
    for (std::size_t i = 0; i < kWheels; ++i) {
      if (n[i] == 0) continue;
      DirectionData& d = seen[i][n[i] > 0 ? 0 : 1];
      ++d.commands;
      d.max_counts = std::max(d.max_counts, std::abs(n[i]));
    }
  }
  for (std::size_t i = 0; i < kWheels; ++i) {
    const Eigen::VectorXd& y = data.measured[i];
    for (Eigen::Index k = 0; k < y.size(); ++k) {
      if (y(k) > moving_speed) ++seen[i][0].moving_samples;
      if (y(k) < -moving_speed) ++seen[i][1].moving_samples;
    }
  }
  return seen;
}

// A message for each wheel and direction never commanded or never seen turning; false if
// there is one.
bool report_unseen(const Seen& seen, const IdentificationOptions& options,
                   std::vector<std::string>& messages) {
  bool sufficient = true;
  for (std::size_t i = 0; i < kWheels; ++i) {
    for (std::size_t way = 0; way < 2; ++way) {
      const DirectionData& d = seen[i][way];
      const std::string direction = way == 0 ? "forward" : "reverse";
      const std::string wheel = kWheelNames[i];
      if (d.commands == 0) {
        messages.push_back("no " + direction + " motion above the deadband: the " + wheel +
                           " wheel was never commanded " + direction);
        sufficient = false;
      } else if (d.moving_samples == 0) {
        std::string message = "no " + direction + " motion above the deadband: the " + wheel +
                              " wheel never turned " + direction + " at up to " +
                              std::to_string(d.max_counts) + " counts";
        if (options.amplitude) {
          message = "amplitude " + format(*options.amplitude) + " is below the deadband of the " +
                    wheel + " wheel (" + direction + ": it never turned at up to " +
                    std::to_string(d.max_counts) + " counts): raise the amplitude";
        }
        messages.push_back(message);
        sufficient = false;
      }
    }
  }
  return sufficient;
}

// Classifies each wheel's levels by the deadbands fitted at (latency, tau); true if that
// changed which commands stall.
bool reclassify(Fitter& fitter, double latency, const std::array<double, 2>& tau) {
  bool changed = false;
  for (int i = 0; i < kWheels; ++i) {
    WheelFit& fit = fitter.wheel(i);
    const Theta theta = fit.solve(latency, tau[static_cast<std::size_t>(i)], nullptr);
    const auto deadband = [](double a, double b) {
      return a > 0.0 ? std::clamp(b / a, 0.0, kMaxCommand - 1.0) : 0.0;
    };
    changed = fit.classify(deadband(theta(0), theta(1)), deadband(theta(2), theta(3))) || changed;
  }
  return changed;
}

// The dead time and time constants: fit, classify the levels by the fitted deadbands, and
// again until they hold (which levels stall depends on the dead time).
void fit_timing(Fitter& fitter, double* latency, std::array<double, 2>* tau) {
  fitter.coarse(latency, tau);
  for (int again = 0; again < 10 && reclassify(fitter, *latency, *tau); ++again) {
  }
  for (int again = 0; again < 3; ++again) {
    fitter.fine(latency, tau);
    if (!reclassify(fitter, *latency, *tau)) break;
  }
}

// The model fitted `way` (0 forward, 1 reverse) of wheel `index` (theta, the regressors x):
// its slope, deadband, samples and levels into `direction`, and a message for a direction seen
// moving that the fit cannot describe; false if there is one.
bool report_direction(std::size_t index, int way, const Theta& theta, const Regressors& x,
                      const Prepared& data, const DirectionData& seen,
                      IdentifiedDirection& direction, std::vector<std::string>& messages) {
  const double a = theta(2 * way);
  const double b = theta(2 * way + 1);
  if (a > 0.0) {
    direction.slope = 1.0 / a;
    direction.deadband = b / a;
  }
  for (Eigen::Index k = 0; k < x.rows(); ++k) {
    if (x(k, 2 * way) != 0.0) ++direction.samples;
  }
  std::vector<int> levels;
  for (const std::array<int, 2>& n : data.command_n) {
    const int counts = way == 0 ? n[index] : -n[index];
    if (counts > direction.deadband) levels.push_back(counts);
  }
  std::sort(levels.begin(), levels.end());
  direction.levels = static_cast<int>(std::unique(levels.begin(), levels.end()) - levels.begin());
  const std::string name =
      std::string(kWheelNames[index]) + " wheel's " + (way == 0 ? "forward" : "reverse");
  if (seen.moving_samples == 0) return true;
  if (!(a > 0.0)) {
    messages.push_back("the " + name +
                       " speed does not rise with the command: check the wiring and "
                       "the encoder's sign");
    return false;
  }
  if (direction.levels < 2) {
    messages.push_back("the " + name + " commands hold " + std::to_string(direction.levels) +
                       " level above the deadband: slope and deadband need at least 2 "
                       "(raise the amplitude)");
    return false;
  }
  if (direction.deadband < 0.0) {
    messages.push_back("the " + name + " deadband fits below zero (" + format(direction.deadband) +
                       " counts): spread the command levels wider");
    return false;
  }
  return true;
}

// Wheel `i` at the fit (latency, tau) by the accurate solve: its figures and motor map into
// `result` (and its simulated speeds), its squared residuals and deviations added to the
// totals, and the messages for what the fit cannot describe; false if there is one.
bool report_wheel(int i, WheelFit& fit, double latency, double tau, const Prepared& data,
                  const Seen& seen, const IdentificationOptions& options,
                  IdentificationResult& result, double* total_ssr, double* total_sst) {
  const auto index = static_cast<std::size_t>(i);
  double ssr = 0.0;
  const Theta theta = fit.solve(latency, tau, &ssr);
  const Eigen::VectorXd& y = fit.measured();
  const double sst = (y.array() - y.mean()).square().sum();
  IdentifiedWheel& wheel = i == 0 ? result.left : result.right;
  wheel.time_constant = tau;
  wheel.r2 = sst > 0.0 ? 1.0 - ssr / sst : 0.0;
  wheel.rmse = std::sqrt(ssr / static_cast<double>(data.span.size()));
  *total_ssr += ssr;
  *total_sst += sst;
  bool sufficient = true;
  for (int way = 0; way < 2; ++way) {
    IdentifiedDirection& direction = way == 0 ? wheel.forward : wheel.reverse;
    if (!report_direction(index, way, theta, fit.regressors(), data,
                          seen[index][static_cast<std::size_t>(way)], direction, result.messages)) {
      sufficient = false;
    }
  }
  const Eigen::VectorXd speed = fit.predicted(theta);
  for (std::size_t k = 0; k < data.kept.size(); ++k) {
    (i == 0 ? result.simulated[data.kept[k]].left : result.simulated[data.kept[k]].right) =
        speed(static_cast<Eigen::Index>(k));
  }
  if (wheel.time_constant >= options.max_lag * (1.0 - 1e-9)) {
    result.messages.push_back("the " + std::string(kWheelNames[i]) +
                              " wheel's time constant reached the search's end (" +
                              format(options.max_lag) + " s): hold each level longer");
    sufficient = false;
  }
  return sufficient;
}

// The messages for a fit at the dead time's search end or explaining too little of the
// speeds (result.r2 below min_r2); false if there is one.
bool report_fit(IdentificationResult& result, const IdentificationOptions& options) {
  bool sufficient = true;
  if (result.latency >= options.max_latency * (1.0 - 1e-9)) {
    result.messages.push_back("the dead time reached the search's end (" +
                              format(options.max_latency) +
                              " s): is the record's clock the commands' clock?");
    sufficient = false;
  }
  if (result.r2 < options.min_r2) {
    result.messages.push_back("the model explains R^2 = " + format(result.r2) +
                              " of the wheel speeds (at least " + format(options.min_r2) +
                              " needed): the wheels slip, stall or are noisier than the "
                              "excitation; raise the amplitude");
    sufficient = false;
  }
  return sufficient;
}

// The record's samples with no simulated speed yet (NaN), for the fitted model's to fill.
std::vector<SpeedSample> blank_simulation(const IdentificationRecord& record) {
  std::vector<SpeedSample> out(record.speeds.size());
  for (std::size_t k = 0; k < record.speeds.size(); ++k) {
    out[k] = record.speeds[k];
    out[k].left = out[k].right = std::numeric_limits<double>::quiet_NaN();
  }
  return out;
}

}  // namespace

std::vector<SpeedSample> speeds_from_ticks(const std::vector<TickSample>& ticks,
                                           int ticks_per_revolution) {
  if (ticks_per_revolution <= 0) {
    throw std::invalid_argument("ticks_per_revolution must be positive");
  }
  const double radians_per_tick = 2.0 * kPi / ticks_per_revolution;
  std::vector<SpeedSample> speeds;
  const TickSample* previous = nullptr;
  for (const TickSample& sample : ticks) {
    if (!std::isfinite(sample.t)) continue;
    if (previous && sample.t > previous->t) {
      const double width = sample.t - previous->t;
      speeds.push_back(SpeedSample{
          previous->t, sample.t,
          static_cast<double>(sample.left - previous->left) * radians_per_tick / width,
          static_cast<double>(sample.right - previous->right) * radians_per_tick / width});
    }
    if (!previous || sample.t > previous->t) previous = &sample;
  }
  return speeds;
}

MotorModel IdentificationResult::motor_model() const {
  const auto direction = [](const IdentifiedDirection& d) {
    return MotorDirection{d.slope, d.deadband};
  };
  MotorModel model;
  model.left = WheelMotor{direction(left.forward), direction(left.reverse)};
  model.right = WheelMotor{direction(right.forward), direction(right.reverse)};
  return model;
}

PlantConfig IdentificationResult::plant() const {
  PlantConfig plant;
  plant.motor_lag = {left.time_constant, right.time_constant};
  plant.latency = latency;
  return plant;
}

std::vector<SpeedSample> simulate_wheels(const IdentificationRecord& record,
                                         const MotorModel& motor,
                                         const std::array<double, 2>& time_constants,
                                         double latency) {
  const Prepared data = prepare(record);
  std::vector<SpeedSample> out = blank_simulation(record);
  for (int i = 0; i < kWheels; ++i) {
    const WheelMotor& wheel_motor = i == 0 ? motor.left : motor.right;
    WheelFit fit(data, i);
    fit.classify(wheel_motor.forward.deadband, wheel_motor.reverse.deadband);
    Theta theta;
    theta << 1.0 / wheel_motor.forward.slope,
        wheel_motor.forward.deadband / wheel_motor.forward.slope, 1.0 / wheel_motor.reverse.slope,
        wheel_motor.reverse.deadband / wheel_motor.reverse.slope;
    fit.cost(latency, time_constants[static_cast<std::size_t>(i)]);
    const Eigen::VectorXd speed = fit.predicted(theta);
    for (std::size_t k = 0; k < data.kept.size(); ++k) {
      (i == 0 ? out[data.kept[k]].left : out[data.kept[k]].right) =
          speed(static_cast<Eigen::Index>(k));
    }
  }
  return out;
}

IdentificationResult identify(const IdentificationRecord& record,
                              const IdentificationOptions& options) {
  IdentificationResult result;
  const Prepared data = prepare(record);
  if (std::optional<std::string> message = too_short(data, options)) {
    result.messages.push_back(*message);
    return result;
  }
  const Seen seen = what_data_holds(data, options.moving_speed);
  bool sufficient = report_unseen(seen, options, result.messages);

  Fitter fitter(data, options);
  double latency = 0.0;
  std::array<double, 2> tau{0.0, 0.0};
  fit_timing(fitter, &latency, &tau);

  // The result at the fit, with the accurate solve.
  result.latency = latency;
  result.simulated = blank_simulation(record);
  double total_ssr = 0.0;
  double total_sst = 0.0;
  for (int i = 0; i < kWheels; ++i) {
    const bool wheel_sufficient =
        report_wheel(i, fitter.wheel(i), latency, tau[static_cast<std::size_t>(i)], data, seen,
                     options, result, &total_ssr, &total_sst);
    sufficient = wheel_sufficient && sufficient;
  }
  const std::size_t samples = data.span.size();
  result.r2 = total_sst > 0.0 ? 1.0 - total_ssr / total_sst : 0.0;
  result.rmse = std::sqrt(total_ssr / static_cast<double>(2 * samples));
  const bool fit_sufficient = report_fit(result, options);
  result.ok = sufficient && fit_sufficient;
  return result;
}

std::string_view excitation_signal_name(ExcitationSignal signal) {
  switch (signal) {
    case ExcitationSignal::kPrbs:
      return "prbs";
    case ExcitationSignal::kSteps:
      return "steps";
    case ExcitationSignal::kChirp:
      return "chirp";
  }
  return "prbs";
}

std::optional<ExcitationSignal> parse_excitation_signal(std::string_view name) {
  for (ExcitationSignal signal :
       {ExcitationSignal::kPrbs, ExcitationSignal::kSteps, ExcitationSignal::kChirp}) {
    if (excitation_signal_name(signal) == name) return signal;
  }
  return std::nullopt;
}

void validate(const ExcitationOptions& options) {
  if (!std::isfinite(options.duration) || options.duration <= 0.0 ||
      options.duration > kMaxExcitationDuration) {
    throw ConfigError("/duration", "must be in (0, " + format(kMaxExcitationDuration) +
                                       "] [s], got " + format(options.duration));
  }
  if (!std::isfinite(options.amplitude) || options.amplitude <= 0.0 || options.amplitude > 1.0) {
    throw ConfigError("/amplitude",
                      "must be in (0, 1] [share of the range above the deadband], got " +
                          format(options.amplitude));
  }
  if (options.seed > ConfigLimits::kMaxSeed) {
    throw ConfigError("/seed", "must be in [0, 2^53], got " + std::to_string(options.seed));
  }
}

namespace {

// A command of `share` of the amplitude in `sign`'s direction of one wheel of the prior map.
int level(const WheelMotor& motor, double share, double amplitude, int sign) {
  if (sign == 0 || share <= 0.0) return 0;
  const MotorDirection& direction = sign > 0 ? motor.forward : motor.reverse;
  const double deadband = std::clamp(direction.deadband, 0.0, kMaxCommand - 1.0);
  const double counts = deadband + share * amplitude * (kMaxCommand - deadband);
  const int magnitude = std::clamp(static_cast<int>(std::lround(counts)), 1, kMaxCommand);
  return sign * magnitude;
}

struct Motion {
  int left_sign = 0;
  int right_sign = 0;
  double left_share = 0.0;
  double right_share = 0.0;
  double hold = 0.0;  // [s]
};

void append(std::vector<std::array<int, 2>>& steps, const Motion& motion, const MotorModel& prior,
            double amplitude, double dt, std::size_t total) {
  const int left = level(prior.left, motion.left_share, amplitude, motion.left_sign);
  const int right = level(prior.right, motion.right_share, amplitude, motion.right_sign);
  const auto count = static_cast<std::size_t>(std::max(1L, std::lround(motion.hold / dt)));
  for (std::size_t k = 0; k < count && steps.size() < total; ++k) steps.push_back({left, right});
}

}  // namespace

std::vector<std::array<int, 2>> make_excitation(const ExcitationOptions& options,
                                                const MotorModel& prior, double dt) {
  validate(options);
  if (!std::isfinite(dt) || dt <= 0.0 || dt > ConfigLimits::kMaxDt) {
    throw ConfigError("/dt", "must be in (0, 1] [s], got " + format(dt));
  }
  const auto total = static_cast<std::size_t>(std::lround(options.duration / dt));
  std::vector<std::array<int, 2>> steps;
  steps.reserve(total);
  std::mt19937_64 random(options.seed);
  std::uniform_real_distribution<double> share(0.25, 1.0);
  const double amplitude = options.amplitude;

  switch (options.signal) {
    case ExcitationSignal::kPrbs: {
      // Random holds of 1-6 bits of 0.15 s; each motion (straight or turning in place, at
      // random levels) followed by its mirror, now and then a stop between.
      constexpr double kBit = 0.15;  // [s]
      std::uniform_int_distribution<int> bits(1, 6);
      std::uniform_int_distribution<int> kind(0, 3);
      std::bernoulli_distribution stop(0.3);
      while (steps.size() < total) {
        const int k = kind(random);
        Motion motion;
        motion.left_sign = (k == 0 || k == 2) ? 1 : -1;         // straight ahead, turn right
        motion.right_sign = (k == 0 || k == 3) ? 1 : -1;        // straight ahead, turn left
        if (k == 1) motion.left_sign = motion.right_sign = -1;  // straight back
        motion.left_share = share(random);
        motion.right_share = share(random);
        motion.hold = kBit * bits(random);
        Motion mirror = motion;
        mirror.left_sign = -motion.left_sign;
        mirror.right_sign = -motion.right_sign;
        append(steps, motion, prior, amplitude, dt, total);
        if (stop(random))
          append(steps, Motion{0, 0, 0.0, 0.0, kBit * bits(random)}, prior, amplitude, dt, total);
        append(steps, mirror, prior, amplitude, dt, total);
        if (stop(random))
          append(steps, Motion{0, 0, 0.0, 0.0, kBit * bits(random)}, prior, amplitude, dt, total);
      }
      break;
    }
    case ExcitationSignal::kSteps: {
      // Forward, back, left, right for 1 s each with 0.5 s stops, the level cycling.
      constexpr double kShares[] = {0.4, 0.7, 1.0, 0.55, 0.85, 0.25};
      constexpr int kSigns[4][2] = {{1, 1}, {-1, -1}, {-1, 1}, {1, -1}};
      for (std::size_t round = 0; steps.size() < total; ++round) {
        const double s = kShares[round % std::size(kShares)];
        for (const auto& signs : kSigns) {
          append(steps, Motion{signs[0], signs[1], s, s, 1.0}, prior, amplitude, dt, total);
          append(steps, Motion{0, 0, 0.0, 0.0, 0.5}, prior, amplitude, dt, total);
        }
      }
      break;
    }
    case ExcitationSignal::kChirp: {
      // x(t) = sin(2 pi (f0 t + (f1 - f0) t^2 / (2 T))), from f0 to f1 over T; straight in
      // the first and third quarters, turning in place in the others. Below 5 % of the
      // amplitude the wheels rest rather than sit in the deadband.
      constexpr double kF0 = 0.2;  // [Hz]
      constexpr double kF1 = 3.0;  // [Hz]
      const double duration = options.duration;
      for (std::size_t k = 0; k < total; ++k) {
        const double t = static_cast<double>(k) * dt;
        const double phase = 2.0 * kPi * (kF0 * t + (kF1 - kF0) * t * t / (2.0 * duration));
        const double x = std::sin(phase);
        const int sign = x > 0.0 ? 1 : -1;
        const bool turning = static_cast<int>(std::floor(4.0 * t / duration)) % 2 == 1;
        const double magnitude = std::abs(x) < 0.05 ? 0.0 : std::abs(x);
        steps.push_back({level(prior.left, magnitude, amplitude, turning ? -sign : sign),
                         level(prior.right, magnitude, amplitude, sign)});
      }
      break;
    }
  }
  return steps;
}

IdentificationRecord drive_simulated(const RunConfig& config,
                                     const std::vector<std::array<int, 2>>& commands) {
  RunConfig truth = config;
  truth.constraints.enabled = true;
  SimulatedPlant plant(truth);
  IdentificationRecord record;
  record.commands.reserve(commands.size());
  record.speeds.reserve(commands.size());
  Frame frame;
  for (std::size_t k = 0; k < commands.size(); ++k) {
    const double t = static_cast<double>(k) * truth.dt;
    frame.step = static_cast<long>(k);
    frame.t = t;
    frame.cmd_left = commands[k][0];
    frame.cmd_right = commands[k][1];
    record.commands.push_back({t, frame.cmd_left, frame.cmd_right});
    plant.apply(frame, truth);
    const WheelSpeeds& measured = plant.measured_wheel_speeds();
    record.speeds.push_back({t, t + truth.dt, measured.left, measured.right});
  }
  return record;
}

}  // namespace ddrive
