// The reference at the moment a command lands (t + L), between the follower's steps ahead.
#pragma once

#include "ddrive/core/reference.h"

namespace ddrive {

// `desired` as the follower drives it: reversed (theta_d + pi, V_d < 0) when its direction of
// travel is more than pi/2 from `theta_d`, as choose_direction() decides.
DesiredState oriented_like(DesiredState desired, double theta_d) noexcept;

// (1 - w) a + w b for w in [0, 1]: position, speeds, and the angle along the shorter way.
DesiredState interpolated(const DesiredState& a, const DesiredState& b, double w) noexcept;

}  // namespace ddrive
