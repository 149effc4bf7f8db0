// System identification of a differential-drive robot's wheels, and the excitation that
// drives it, independent of any transport.
//
// The model, per wheel (left, right), of a command n [counts] sent at time t:
//   target  u(t) = (n - L_f) / s_f   for n >  L_f      (forward)
//               = (n + L_r) / s_r   for n < -L_r      (reverse)
//               = 0                 otherwise         (the deadband stalls)
//   lag     d omega / dt = (u(t - d) - omega) / tau
// with the slope s [counts per rad/s] and deadband L [counts] of each direction, the wheel's
// time constant tau [s], and one dead time d [s] for the robot (the link and the driver
// together). The wheels rest before the first command. A measured speed is the mean of omega
// over its interval, as an encoder's angle difference over the time between two readings is.
//
// The fit (output error): for a fixed (d, tau) the simulated interval means are linear in
// theta = (1/s_f, L_f/s_f, 1/s_r, L_r/s_r), so theta is a linear least-squares fit of the
// simulated against the measured speeds. tau is searched per wheel, on a grid in log tau
// narrowed by halving; d on a grid over [0, max_latency] narrowed the same way to sub-step
// resolution, each point with the wheels' best tau. Which command levels stall depends on L:
// the levels are classified by the fitted deadbands and the fit repeated until the
// classification holds.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "ddrive/core/config.h"
#include "ddrive/core/motor_map.h"

namespace ddrive {

// A command as it left for the robot: at time t [s] on the record's clock.
struct IdentificationCommand {
  double t = 0.0;  // [s]
  int left = 0;    // [counts], in [-255, 255]
  int right = 0;   // [counts]
};

// Each wheel's mean speed over (t_begin, t_end] [s] on the record's clock.
struct SpeedSample {
  double t_begin = 0.0;  // [s]
  double t_end = 0.0;    // [s]
  double left = 0.0;     // [rad/s]
  double right = 0.0;    // [rad/s]
};

// An encoder reading: the counts since any fixed origin, at the robot's time t [s].
struct TickSample {
  double t = 0.0;  // [s]
  std::int64_t left = 0;
  std::int64_t right = 0;
};

// The mean speeds between consecutive readings: (ticks[k] - ticks[k-1]) 2 pi / ticks_per_rev
// over t[k] - t[k-1]. Readings not later than the one before are skipped.
// @throws std::invalid_argument if ticks_per_revolution <= 0.
std::vector<SpeedSample> speeds_from_ticks(const std::vector<TickSample>& ticks,
                                           int ticks_per_revolution);

// Commands and measured speeds on one clock; the commands in time order.
struct IdentificationRecord {
  std::vector<IdentificationCommand> commands;
  std::vector<SpeedSample> speeds;
};

struct IdentificationOptions {
  double max_latency = 0.4;         // [s], the dead time's grid spans [0, max_latency]
  double latency_step = 0.02;       // [s], the grid's spacing before narrowing
  double min_lag = 1e-4;            // [s], the time constant's grid spans [min_lag, max_lag]
  double max_lag = 1.0;             // [s]
  int lag_points = 16;              // log-spaced points of that grid before narrowing
  double latency_tolerance = 1e-4;  // [s], the dead time's final spacing
  double lag_tolerance = 1e-4;      // the time constant's final spacing, relative
  double moving_speed = 0.5;        // [rad/s], a measured speed above this counts as turning
  double min_r2 = 0.9;              // below this the fit is reported as failed
  double min_duration = 4.0;        // [s] of speed samples
  int min_changes = 6;              // command changes the lag and the dead time need
  // The excitation's amplitude, when known: the messages then name it.
  std::optional<double> amplitude;
};

struct IdentifiedDirection {
  double slope = 0.0;     // [counts per rad/s]
  double deadband = 0.0;  // L [counts]
  int levels = 0;         // distinct command magnitudes above the deadband in the record
  int samples = 0;        // speed samples during which such a command was in force
};

struct IdentifiedWheel {
  double time_constant = 0.0;  // [s]
  IdentifiedDirection forward;
  IdentifiedDirection reverse;
  double r2 = 0.0;    // of the simulated against the measured speed
  double rmse = 0.0;  // [rad/s]
};

struct IdentificationResult {
  bool ok = false;  // the data sufficed and the fit explains it (r2 >= min_r2)
  IdentifiedWheel left;
  IdentifiedWheel right;
  double latency = 0.0;  // [s], the dead time d
  double r2 = 0.0;       // both wheels together
  double rmse = 0.0;     // [rad/s]
  // What is missing from the data, or wrong with the fit, each saying what to change.
  std::vector<std::string> messages;
  // The fitted model's interval means at the record's samples (for plots).
  std::vector<SpeedSample> simulated;

  // The motor map: slope and deadband per wheel and direction.
  MotorModel motor_model() const;
  // A plant block with the fitted lags and dead time, everything else at its default.
  PlantConfig plant() const;
};

// The simulated interval means of the model with `wheels` and `latency` at the record's
// samples.
std::vector<SpeedSample> simulate_wheels(const IdentificationRecord& record,
                                         const MotorModel& motor,
                                         const std::array<double, 2>& time_constants,
                                         double latency);

// Fits the model to the record. Never throws for bad data: a record that cannot support the
// fit gives ok = false and the messages that say why.
IdentificationResult identify(const IdentificationRecord& record,
                              const IdentificationOptions& options = {});

enum class ExcitationSignal { kPrbs, kSteps, kChirp };

// "prbs", "steps", "chirp".
std::string_view excitation_signal_name(ExcitationSignal signal);
std::optional<ExcitationSignal> parse_excitation_signal(std::string_view name);

struct ExcitationOptions {
  ExcitationSignal signal = ExcitationSignal::kPrbs;
  double duration = 20.0;  // [s]
  // The largest command as a share of the motor map's range above the deadband:
  // |n| <= L + amplitude (255 - L), per wheel and direction of the prior map.
  double amplitude = 0.6;
  std::uint64_t seed = 1;
};

inline constexpr double kMaxExcitationDuration = 120.0;  // [s]

// @throws ConfigError with the pointer "/duration" (not in (0, 120]), "/amplitude" (not in
// (0, 1]) or "/seed" (above 2^53).
void validate(const ExcitationOptions& options);

// The commands for each step of dt, both wheels at once: straight and turning in place,
// forward and reverse, each motion followed by its mirror so that the robot stays near its
// start. Levels are spread over [0.25, 1] x amplitude of the range above the prior map's
// deadband, so that slope and deadband separate; prbs holds them for random multiples of
// 0.15 s, steps for 1 s with a stop between, chirp sweeps a sine from 0.2 to 3 Hz.
// Deterministic in the seed.
// @throws ConfigError as validate() does, or for dt outside (0, 1].
std::vector<std::array<int, 2>> make_excitation(const ExcitationOptions& options,
                                                const MotorModel& prior, double dt);

// The record of driving `commands` (one pair per step of config.dt, sent at the step's start)
// on the simulated plant of `config`: its constraints' motor map times the plant's gains is
// the truth, whether or not the constraints are enabled; no plant block means the
// constrained plant. Speeds are the plant's measured ones over each step.
// @throws ConfigError for a config validate() rejects.
IdentificationRecord drive_simulated(const RunConfig& config,
                                     const std::vector<std::array<int, 2>>& commands);

}  // namespace ddrive
