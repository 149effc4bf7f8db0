// libFuzzer: request bodies through the bounded parser and the config decoder, then a short
// run of the control loop on the config. Every input must end in a config or in one of the
// documented errors, never in a crash or a hang; every accepted config's loop must emit only
// finite commands within +-255 counts, whatever its plant. "plant": {"robot": "lab-3"} resolves
// to an identified plant block (any other robot is refused at /plant/robot), and a config's
// twin runs beside the loop on the frames' commands and poses.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "ddrive/api/config_json.h"
#include "ddrive/api/json_input.h"
#include "ddrive/api/problem.h"
#include "ddrive/core/simulation.h"
#include "ddrive/core/twin.h"

namespace {

bool finite(const ddrive::Frame& frame) {
  const double values[] = {frame.x,
                           frame.y,
                           frame.theta,
                           frame.error,
                           frame.v,
                           frame.omega,
                           frame.omega_left,
                           frame.omega_right,
                           frame.x_ref,
                           frame.y_ref,
                           frame.theta_ref,
                           frame.spectral_radius,
                           frame.measured_left,
                           frame.measured_right};
  for (double value : values) {
    if (!std::isfinite(value)) return false;
  }
  return frame.k.allFinite() && (!frame.true_pose || (std::isfinite(frame.true_pose->x) &&
                                                      std::isfinite(frame.true_pose->y) &&
                                                      std::isfinite(frame.true_pose->theta)));
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  // An identified plant block as the identification writes it.
  ddrive::api::set_plant_resolver([](std::string_view robot) -> std::optional<nlohmann::json> {
    if (robot != "lab-3") return std::nullopt;
    return nlohmann::json::parse(
        R"({"motor_lag": [0.21, 0.18], "latency": 0.12, "encoder_ticks": 0,
            "motor_gain": [1.0, 1.0], "wheel_radius_scale": [0.98, 1.0],
            "wheel_speed_noise": 0.0, "pose_source": "odometry", "pose_noise": [0.0, 0.0],
            "seed": 1})");
  });
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const nlohmann::json document = ddrive::api::parse_json(text);
    ddrive::RunConfig config = ddrive::api::decode_config(document);
    // The round trip must hold for every accepted config.
    const ddrive::RunConfig again = ddrive::api::decode_config(ddrive::api::encode_config(config));
    if (again.dt != config.dt || again.duration != config.duration ||
        again.plant.has_value() != config.plant.has_value() ||
        again.twin.has_value() != config.twin.has_value() ||
        (config.twin && again.twin->window != config.twin->window)) {
      __builtin_trap();
    }
    (void)ddrive::api::patch_config(config, document);

    // The control loop, at most 200 steps of it: it never throws (noexcept) and never sends a
    // non-finite or out-of-range command.
    config.duration = std::min(config.duration, 200.0 * config.dt);
    ddrive::Simulation simulation(config);
    std::optional<ddrive::Twin> twin;
    if (config.twin)
      twin.emplace(ddrive::Twin::plant_config(config, std::nullopt), config.twin->window);
    while (const std::optional<ddrive::Frame> frame = simulation.step()) {
      if (!finite(*frame) || std::abs(frame->cmd_left) > 255 || std::abs(frame->cmd_right) > 255) {
        __builtin_trap();
      }
      if (twin) {
        // Fed finite poses and commands, the twin says a finite pose and a distance >= 0.
        const ddrive::Frame::Twin seen =
            twin->observe(ddrive::Pose{frame->x, frame->y, frame->theta});
        if (!std::isfinite(seen.pose.x) || !std::isfinite(seen.pose.y) || !(seen.error >= 0.0)) {
          __builtin_trap();
        }
        twin->apply(*frame);
      }
    }
  } catch (const ddrive::api::ApiError&) {
  } catch (const ddrive::ConfigError&) {
  }
  return 0;
}
