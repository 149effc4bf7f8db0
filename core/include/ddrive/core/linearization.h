// Linearization of the discrete unicycle along the reference (report §3).
#pragma once

#include "ddrive/core/types.h"

namespace ddrive {

struct Linearization {
  StateMatrix a;  // A[k] = dH/dq at the reference, 3x3
  InputMatrix b;  // B[k] = dH/du at the reference, 3x2
};

// A[k] = [[1, 0, -V_d sin(theta_d) dt],      B[k] = [[cos(theta_d) dt, 0 ],
//         [0, 1,  V_d cos(theta_d) dt],              [sin(theta_d) dt, 0 ],
//         [0, 0,  1                  ]]              [0,               dt]]
// `v_d` [m/s] may be negative (driving backwards); `theta_d` [rad]; `dt` [s].
Linearization linearize(double v_d, double theta_d, double dt);

}  // namespace ddrive
