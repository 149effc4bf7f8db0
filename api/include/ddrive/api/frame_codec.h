// Frames and run metrics as JSON and CSV, with the same field names everywhere.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "ddrive/core/controller.h"
#include "ddrive/core/feasibility.h"

namespace ddrive::api {

// The frame's field names in order: the CSV header and the JSON keys.
std::span<const std::string_view> frame_fields();

// Appends one frame as a compact JSON object (no allocation beyond `out`'s growth). The
// gain is "k": [[k11, k12, k13], [k21, k22, k23]]; "x_true", "y_true", "theta_true" follow
// when the frame has a true pose, then "mpc_iterations" and "mpc_fallback" under the MPC law,
// and "mpc_path": [[x, y], ...] (to 0.1 mm) when the step's plan has a path.
void append_frame_json(std::string& out, const Frame& frame);
nlohmann::json frame_to_json(const Frame& frame);

// Reads back a frame that append_frame_json() wrote (any key order, any whitespace; keys it
// does not know are skipped): every field of the frame must be there, "x_true", "y_true" and
// "theta_true" together or not at all, "mpc_iterations" and "mpc_fallback" likewise, and
// "mpc_path" (at most Frame::Mpc::kMaxPathPoints points) only with them. Returns
// nothing for anything else. Allocates nothing: a stored run's frames are read at about the speed
// they were written.
std::optional<Frame> decode_frame_json(std::string_view text) noexcept;

// CSV: a header line, then one line per frame (the gain as k11..k23 columns, then
// x_true, y_true, theta_true for a run on the realistic plant: `with_true_pose`, then
// mpc_iterations, mpc_fallback under the MPC law: `with_mpc`, then x_twin, y_twin,
// theta_twin, twin_error with the robot's twin: `with_twin`).
std::string csv_header(bool with_true_pose = false, bool with_mpc = false, bool with_twin = false);
void append_frame_csv(std::string& out, const Frame& frame);

nlohmann::json metrics_to_json(const RunMetrics& metrics);
// Appends the object metrics_to_json() makes, as compact JSON without building it (the
// recording writes a run's metrics with every batch of its frames): the same keys in the same
// order (nlohmann's, sorted), numbers as append_frame_json writes them, a non-finite one as
// null (as nlohmann dumps it).
void append_metrics_json(std::string& out, const RunMetrics& metrics);

// {"feasible","peak_ratio","worst_t","worst_wheel":"left"|"right","worst_demand","worst_limit",
//  "infeasible_fraction","uniform_time_scale","scaled_peak_ratio"}
nlohmann::json feasibility_to_json(const Feasibility& feasibility);

}  // namespace ddrive::api
