// System identification: the fit against plants whose truth is known, the excitation's
// shape, and the data-sufficiency messages.
#include "ddrive/core/identification.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "ddrive/core/angle.h"
#include "ddrive/core/model.h"

namespace ddrive {
namespace {

// A realistic plant with the given truth; the motor map is the constraints' one.
struct Truth {
  MotorModel motor;
  std::array<double, 2> lag{0.1, 0.1};  // [s]
  double latency = 0.0;                 // [s]
  std::array<double, 2> gain{1.0, 1.0};
  double noise = 0.0;  // [rad/s]
  int ticks = 0;
  std::uint64_t seed = 1;
};

RunConfig truth_config(const Truth& truth) {
  RunConfig config;
  config.constraints.motor = truth.motor;
  PlantConfig plant;
  plant.motor_lag = truth.lag;
  plant.latency = truth.latency;
  plant.motor_gain = truth.gain;
  plant.wheel_speed_noise = truth.noise;
  plant.encoder_ticks = truth.ticks;
  plant.seed = truth.seed;
  config.plant = plant;
  return config;
}

// The slope the fit should find: the plant's speed is gain (n - L) / slope.
double effective_slope(const Truth& truth, int wheel, bool forward) {
  const WheelMotor& motor = wheel == 0 ? truth.motor.left : truth.motor.right;
  return (forward ? motor.forward.slope : motor.reverse.slope) /
         truth.gain[static_cast<std::size_t>(wheel)];
}

double deadband(const Truth& truth, int wheel, bool forward) {
  const WheelMotor& motor = wheel == 0 ? truth.motor.left : truth.motor.right;
  return forward ? motor.forward.deadband : motor.reverse.deadband;
}

const IdentifiedDirection& fitted(const IdentificationResult& result, int wheel, bool forward) {
  const IdentifiedWheel& w = wheel == 0 ? result.left : result.right;
  return forward ? w.forward : w.reverse;
}

IdentificationResult identify_truth(const Truth& truth, ExcitationOptions excitation = {},
                                    IdentificationOptions options = {}) {
  const RunConfig config = truth_config(truth);
  const auto commands = make_excitation(excitation, MotorModel{}, config.dt);
  options.amplitude = excitation.amplitude;
  return identify(drive_simulated(config, commands), options);
}

// Every wheel and direction different, none of the report's numbers.
Truth asymmetric_truth() {
  Truth truth;
  truth.motor.left = WheelMotor{{12.0, 95.0}, {14.5, 110.0}};
  truth.motor.right = WheelMotor{{10.5, 80.0}, {15.0, 120.0}};
  truth.lag = {0.12, 0.07};
  truth.latency = 0.083;  // 1.66 steps of 0.05 s
  return truth;
}

struct Errors {
  double lag = 0.0;       // relative, the worse wheel
  double latency = 0.0;   // [s]
  double slope = 0.0;     // relative, the worst wheel and direction
  double deadband = 0.0;  // [counts]
};

Errors errors(const Truth& truth, const IdentificationResult& result) {
  Errors e;
  e.latency = std::abs(result.latency - truth.latency);
  for (int wheel = 0; wheel < 2; ++wheel) {
    const double lag = truth.lag[static_cast<std::size_t>(wheel)];
    const double fitted_lag = wheel == 0 ? result.left.time_constant : result.right.time_constant;
    e.lag = std::max(e.lag, std::abs(fitted_lag - lag) / lag);
    for (bool forward : {true, false}) {
      const IdentifiedDirection& d = fitted(result, wheel, forward);
      const double slope = effective_slope(truth, wheel, forward);
      e.slope = std::max(e.slope, std::abs(d.slope - slope) / slope);
      e.deadband = std::max(e.deadband, std::abs(d.deadband - deadband(truth, wheel, forward)));
    }
  }
  return e;
}

TEST(Identification, NoiseFreeDataFromAKnownLagAndDeadTimeIsFittedTo1e6) {
  // Exact wheel angles, no noise: the model is the plant, so the fit recovers it to the
  // search's tolerance, here 1e-7 s and 1e-7 relative.
  IdentificationOptions options;
  options.latency_tolerance = 1e-7;
  options.lag_tolerance = 1e-7;
  for (const ExcitationSignal signal :
       {ExcitationSignal::kPrbs, ExcitationSignal::kSteps, ExcitationSignal::kChirp}) {
    const Truth truth = asymmetric_truth();
    ExcitationOptions excitation;
    excitation.signal = signal;
    const IdentificationResult result = identify_truth(truth, excitation, options);
    SCOPED_TRACE(std::string(excitation_signal_name(signal)));
    EXPECT_TRUE(result.ok) << (result.messages.empty() ? "" : result.messages.front());
    EXPECT_NEAR(result.latency, truth.latency, 1e-6);
    EXPECT_NEAR(result.left.time_constant, truth.lag[0], 1e-6);
    EXPECT_NEAR(result.right.time_constant, truth.lag[1], 1e-6);
    for (int wheel = 0; wheel < 2; ++wheel) {
      for (bool forward : {true, false}) {
        const IdentifiedDirection& d = fitted(result, wheel, forward);
        EXPECT_NEAR(d.slope, effective_slope(truth, wheel, forward), 1e-6);
        EXPECT_NEAR(d.deadband, deadband(truth, wheel, forward), 1e-6);
        EXPECT_GE(d.levels, 2);
      }
    }
    EXPECT_GT(result.r2, 1.0 - 1e-9);
    EXPECT_LT(result.rmse, 1e-5);
    EXPECT_TRUE(result.messages.empty());
  }
}

TEST(Identification, WholeStepLatencyAndNoLagAreFoundToo) {
  // The ends of the ranges: a latency of exactly two steps, and the constrained plant
  // without lag (the fit then reaches the smallest time constant it searches).
  Truth truth = asymmetric_truth();
  truth.latency = 0.1;
  const IdentificationResult result = identify_truth(truth);
  EXPECT_NEAR(result.latency, 0.1, 1e-4);  // the default tolerance
  EXPECT_NEAR(result.left.time_constant, truth.lag[0], 1e-4 * truth.lag[0]);

  RunConfig constrained;
  constrained.constraints.motor = truth.motor;
  const auto commands = make_excitation({}, MotorModel{}, constrained.dt);
  const IdentificationResult instant = identify(drive_simulated(constrained, commands));
  EXPECT_NEAR(instant.latency, 0.0, 1e-3);
  EXPECT_LT(instant.left.time_constant, 1e-3);
  EXPECT_NEAR(instant.left.forward.slope, truth.motor.left.forward.slope, 0.01);
  EXPECT_NEAR(instant.right.reverse.deadband, truth.motor.right.reverse.deadband, 0.1);
}

TEST(Identification, ErrorsGrowWithTheNoiseButStayWithinTheGoalAtTheRobotsNoise) {
  // 1440-tick encoders throughout (one tick over a step is 0.087 rad/s); the wheel-speed
  // noise from none to three times the realistic plant's 0.03 rad/s, five seeds each.
  const double noises[] = {0.0, 0.01, 0.03, 0.1};
  // The bounds: the goal (10 % lag, 10 ms, 2 % slope, 3 counts) at 0.03 rad/s and below;
  // twice it at 0.1 rad/s.
  const double scale[] = {1.0, 1.0, 1.0, 2.0};
  std::vector<double> mean_latency_error;
  for (std::size_t level = 0; level < std::size(noises); ++level) {
    double sum = 0.0;
    for (std::uint64_t seed = 1; seed <= 5; ++seed) {
      Truth truth = asymmetric_truth();
      truth.ticks = 1440;
      truth.noise = noises[level];
      truth.seed = seed;
      ExcitationOptions excitation;
      excitation.seed = seed;
      const IdentificationResult result = identify_truth(truth, excitation);
      const Errors e = errors(truth, result);
      SCOPED_TRACE("noise " + std::to_string(noises[level]) + " seed " + std::to_string(seed));
      EXPECT_TRUE(result.ok);
      EXPECT_LT(e.lag, 0.10 * scale[level]);
      EXPECT_LT(e.latency, 0.010 * scale[level]);
      EXPECT_LT(e.slope, 0.02 * scale[level]);
      EXPECT_LT(e.deadband, 3.0 * scale[level]);
      sum += e.latency;
    }
    mean_latency_error.push_back(sum / 5.0);
  }
  // More noise, a worse dead time on average: the fit feels the noise and nothing else.
  EXPECT_LT(mean_latency_error.front(), mean_latency_error.back());
}

TEST(Identification, FindsFortyEightOfFiftyHiddenRealisticPlants) {
  // The simulated goal: lag 0.03-0.3 s per wheel, latency 0-0.2 s (drawn from a continuum,
  // so not whole steps), gains 0.85-1.15, deadband 60-140 and slope 9-17 per wheel and
  // direction, 0.03 rad/s noise and 1440-tick encoders; one 20 s prbs identification at the
  // default amplitude from the report's map as the prior.
  std::mt19937_64 random(2026);
  std::uniform_real_distribution<double> lag(0.03, 0.3);
  std::uniform_real_distribution<double> latency(0.0, 0.2);
  std::uniform_real_distribution<double> gain(0.85, 1.15);
  std::uniform_real_distribution<double> band(60.0, 140.0);
  std::uniform_real_distribution<double> slope(9.0, 17.0);
  int within = 0;
  Errors worst;
  for (int plant = 0; plant < 50; ++plant) {
    Truth truth;
    for (WheelMotor* wheel : {&truth.motor.left, &truth.motor.right}) {
      for (MotorDirection* direction : {&wheel->forward, &wheel->reverse}) {
        direction->deadband = band(random);
        direction->slope = slope(random);
      }
    }
    truth.lag = {lag(random), lag(random)};
    truth.latency = latency(random);
    truth.gain = {gain(random), gain(random)};
    truth.noise = 0.03;
    truth.ticks = 1440;
    truth.seed = static_cast<std::uint64_t>(plant + 1);
    ExcitationOptions excitation;
    excitation.seed = static_cast<std::uint64_t>(plant + 1);
    const IdentificationResult result = identify_truth(truth, excitation);
    const Errors e = errors(truth, result);
    const bool good =
        result.ok && e.lag <= 0.10 && e.latency <= 0.010 && e.slope <= 0.02 && e.deadband <= 3.0;
    if (good) ++within;
    worst.lag = std::max(worst.lag, e.lag);
    worst.latency = std::max(worst.latency, e.latency);
    worst.slope = std::max(worst.slope, e.slope);
    worst.deadband = std::max(worst.deadband, e.deadband);
    if (!good) {
      std::printf(
          "plant %d outside the goal: lag %.3f latency %.4f s slope %.4f deadband %.2f %s\n", plant,
          e.lag, e.latency, e.slope, e.deadband,
          result.messages.empty() ? "" : result.messages[0].c_str());
    }
  }
  std::printf(
      "%d of 50 within the goal; worst of 50: lag %.2f %%, latency %.2f ms, slope %.2f %%, "
      "deadband %.2f counts\n",
      within, 100.0 * worst.lag, 1e3 * worst.latency, 100.0 * worst.slope, worst.deadband);
  EXPECT_GE(within, 48);
}

TEST(Identification, ALowAmplitudeIsNamedAsBelowTheWheelsDeadband) {
  // Amplitude 0.1 from the report's map: commands up to 100 + 0.1 x 155 = 115.5 counts. The
  // left wheel's deadband is 140 both ways, so it never turns; the right wheel's 60 lets it.
  Truth truth = asymmetric_truth();
  truth.motor.left = WheelMotor{{13.0, 140.0}, {13.0, 140.0}};
  truth.motor.right = WheelMotor{{13.0, 60.0}, {13.0, 60.0}};
  ExcitationOptions excitation;
  excitation.amplitude = 0.1;
  int largest = 0;  // the largest forward command of the left wheel, at most 116
  for (const std::array<int, 2>& n : make_excitation(excitation, MotorModel{}, 0.05)) {
    largest = std::max(largest, n[0]);
  }
  EXPECT_LE(largest, 116);
  const IdentificationResult result = identify_truth(truth, excitation);
  EXPECT_FALSE(result.ok);
  ASSERT_EQ(result.messages.size(), 2u);
  EXPECT_EQ(result.messages[0],
            "amplitude 0.1 is below the deadband of the left wheel (forward: it never turned at "
            "up to " +
                std::to_string(largest) + " counts): raise the amplitude");
  EXPECT_NE(result.messages[1].find("reverse"), std::string::npos);
}

TEST(Identification, NoReverseMotionIsNamed) {
  const Truth truth = asymmetric_truth();
  const RunConfig config = truth_config(truth);
  std::vector<std::array<int, 2>> commands = make_excitation({}, MotorModel{}, config.dt);
  for (std::array<int, 2>& pair : commands) {
    for (int& n : pair) n = std::max(n, 0);  // forward only
  }
  const IdentificationResult result = identify(drive_simulated(config, commands));
  EXPECT_FALSE(result.ok);
  ASSERT_EQ(result.messages.size(), 2u);
  EXPECT_EQ(result.messages[0],
            "no reverse motion above the deadband: the left wheel was never commanded reverse");
  EXPECT_EQ(result.messages[1],
            "no reverse motion above the deadband: the right wheel was never commanded reverse");
  // What the data holds is still fitted.
  EXPECT_NEAR(result.left.forward.slope, truth.motor.left.forward.slope, 1e-3);
}

TEST(Identification, ShortOrConstantRecordsAndOneLevelAreNamed) {
  const Truth truth = asymmetric_truth();
  const RunConfig config = truth_config(truth);
  const std::vector<std::array<int, 2>> full = make_excitation({}, MotorModel{}, config.dt);
  const std::vector<std::array<int, 2>> short_run(full.begin(), full.begin() + 40);  // 2 s
  const IdentificationResult brief = identify(drive_simulated(config, short_run));
  EXPECT_FALSE(brief.ok);
  ASSERT_EQ(brief.messages.size(), 1u);
  EXPECT_EQ(brief.messages[0],
            "the record holds 40 wheel-speed samples over 2 s: record at least 4 s");

  const std::vector<std::array<int, 2>> constant(400, {150, 150});
  const IdentificationResult held = identify(drive_simulated(config, constant));
  EXPECT_FALSE(held.ok);
  ASSERT_EQ(held.messages.size(), 1u);
  EXPECT_EQ(held.messages[0],
            "the commands change 1 times: the time constant and the dead time need at least 6 "
            "steps (use the signal prbs or steps)");

  // One level each way: +-180, switching every second.
  std::vector<std::array<int, 2>> one_level;
  for (int k = 0; k < 400; ++k)
    one_level.push_back((k / 20) % 2 ? std::array{-180, -180} : std::array{180, 180});
  const IdentificationResult single = identify(drive_simulated(config, one_level));
  EXPECT_FALSE(single.ok);
  ASSERT_FALSE(single.messages.empty());
  EXPECT_EQ(single.messages[0],
            "the left wheel's forward commands hold 1 level above the deadband: slope and "
            "deadband need at least 2 (raise the amplitude)");
}

TEST(Identification, TheResultIsAPlantBlockAndAMotorMap) {
  const Truth truth = asymmetric_truth();
  const IdentificationResult result = identify_truth(truth);
  const PlantConfig plant = result.plant();
  EXPECT_DOUBLE_EQ(plant.motor_lag[0], result.left.time_constant);
  EXPECT_DOUBLE_EQ(plant.motor_lag[1], result.right.time_constant);
  EXPECT_DOUBLE_EQ(plant.latency, result.latency);
  RunConfig config;
  config.plant = plant;
  config.constraints.motor = result.motor_model();
  EXPECT_NO_THROW(validate(config));
  // The simulated speeds are the model's: re-simulating the record with the fitted numbers
  // gives them again.
  const RunConfig truth_run = truth_config(truth);
  const IdentificationRecord record =
      drive_simulated(truth_run, make_excitation({}, MotorModel{}, truth_run.dt));
  const std::vector<SpeedSample> again =
      simulate_wheels(record, result.motor_model(), plant.motor_lag, plant.latency);
  ASSERT_EQ(again.size(), result.simulated.size());
  for (std::size_t k = 0; k < again.size(); k += 37) {
    EXPECT_NEAR(again[k].left, result.simulated[k].left, 1e-6);
    EXPECT_NEAR(again[k].right, record.speeds[k].right, 1e-5);
  }
}

TEST(Identification, SpeedsFromTicksAreMeansOverTheReadings) {
  // 1440 ticks per revolution: 360 ticks = pi/2 rad, over 0.5 s = pi rad/s.
  const std::vector<TickSample> ticks{
      {1.0, 0, 0}, {1.5, 360, -720}, {1.5, 999, 999}, {2.5, 360, 0}};
  const std::vector<SpeedSample> speeds = speeds_from_ticks(ticks, 1440);
  ASSERT_EQ(speeds.size(), 2u);  // the repeated time is skipped
  EXPECT_DOUBLE_EQ(speeds[0].left, kPi);
  EXPECT_DOUBLE_EQ(speeds[0].right, -2.0 * kPi);
  EXPECT_DOUBLE_EQ(speeds[1].t_begin, 1.5);
  EXPECT_DOUBLE_EQ(speeds[1].left, 0.0);
  EXPECT_DOUBLE_EQ(speeds[1].right, kPi);  // 720 ticks over 1 s
  EXPECT_THROW(speeds_from_ticks(ticks, 0), std::invalid_argument);
}

TEST(Excitation, DrivesBothWaysStraightAndTurningWithinTheAmplitudeAndStaysNear) {
  MotorModel prior;  // the report's: L = 100, so amplitude 0.6 reaches 100 + 0.6 x 155 = 193
  for (const ExcitationSignal signal :
       {ExcitationSignal::kPrbs, ExcitationSignal::kSteps, ExcitationSignal::kChirp}) {
    SCOPED_TRACE(std::string(excitation_signal_name(signal)));
    ExcitationOptions options;
    options.signal = signal;
    const auto commands = make_excitation(options, prior, 0.05);
    ASSERT_EQ(commands.size(), 400u);  // 20 s of 0.05 s
    bool straight_ahead = false, straight_back = false, turn_left = false, turn_right = false;
    for (const std::array<int, 2>& n : commands) {
      for (int counts : n) {
        EXPECT_LE(std::abs(counts), 193);
        if (counts != 0) {
          EXPECT_GT(std::abs(counts), 100);  // never inside the prior deadband
        }
      }
      straight_ahead |= n[0] > 0 && n[1] > 0;
      straight_back |= n[0] < 0 && n[1] < 0;
      turn_left |= n[0] < 0 && n[1] > 0;
      turn_right |= n[0] > 0 && n[1] < 0;
    }
    EXPECT_TRUE(straight_ahead && straight_back && turn_left && turn_right);
    // On the constrained plant of the prior map the robot ends near its start: each motion
    // is undone by its mirror. 193 counts drive 7.1 rad/s = 0.23 m/s, 4.6 m in 20 s.
    RunConfig config;
    const IdentificationRecord record = drive_simulated(config, commands);
    Pose pose;
    for (const SpeedSample& s : record.speeds) {
      pose = integrate_odometry(pose, s.left * config.dt, s.right * config.dt, config.robot);
    }
    EXPECT_LT(std::hypot(pose.x, pose.y), 0.5);
  }
  // Deterministic in the seed, and the seed matters.
  ExcitationOptions a;
  ExcitationOptions b;
  b.seed = 2;
  EXPECT_EQ(make_excitation(a, prior, 0.05), make_excitation(a, prior, 0.05));
  EXPECT_NE(make_excitation(a, prior, 0.05), make_excitation(b, prior, 0.05));
}

TEST(Excitation, BadOptionsAreRefusedWithTheirPointer) {
  const auto refused = [](ExcitationOptions options) -> std::string {
    try {
      validate(options);
    } catch (const ConfigError& error) {
      return error.pointer();
    }
    return "(accepted)";
  };
  ExcitationOptions options;
  EXPECT_EQ(refused(options), "(accepted)");
  options.duration = 0.0;
  EXPECT_EQ(refused(options), "/duration");
  options.duration = 120.5;
  EXPECT_EQ(refused(options), "/duration");
  options.duration = 120.0;
  EXPECT_EQ(refused(options), "(accepted)");
  options.amplitude = 0.0;
  EXPECT_EQ(refused(options), "/amplitude");
  options.amplitude = 1.01;
  EXPECT_EQ(refused(options), "/amplitude");
  options.amplitude = 1.0;
  options.seed = (std::uint64_t{1} << 53) + 1;
  EXPECT_EQ(refused(options), "/seed");
  EXPECT_EQ(parse_excitation_signal("chirp"), ExcitationSignal::kChirp);
  EXPECT_FALSE(parse_excitation_signal("sine").has_value());
}

}  // namespace
}  // namespace ddrive
