// libFuzzer: request bodies through the bounded parser and the config decoder, then a short
// run of the control loop on the config. Every input must end in a config or in one of the
// documented errors, never in a crash or a hang; every accepted config's loop must emit only
// finite commands within +-255 counts, whatever its plant.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "ddrive/api/config_json.h"
#include "ddrive/api/json_input.h"
#include "ddrive/api/problem.h"
#include "ddrive/core/simulation.h"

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

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const nlohmann::json document = ddrive::api::parse_json(text);
    ddrive::RunConfig config = ddrive::api::decode_config(document);
    // The round trip must hold for every accepted config.
    const ddrive::RunConfig again = ddrive::api::decode_config(ddrive::api::encode_config(config));
    if (again.dt != config.dt || again.duration != config.duration ||
        again.plant.has_value() != config.plant.has_value()) {
      __builtin_trap();
    }
    (void)ddrive::api::patch_config(config, document);

    // The control loop, at most 200 steps of it: it never throws (noexcept) and never sends a
    // non-finite or out-of-range command.
    config.duration = std::min(config.duration, 200.0 * config.dt);
    ddrive::Simulation simulation(config);
    while (const std::optional<ddrive::Frame> frame = simulation.step()) {
      if (!finite(*frame) || std::abs(frame->cmd_left) > 255 || std::abs(frame->cmd_right) > 255) {
        __builtin_trap();
      }
    }
  } catch (const ddrive::api::ApiError&) {
  } catch (const ddrive::ConfigError&) {
  }
  return 0;
}
