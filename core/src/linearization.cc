#include "ddrive/core/linearization.h"

#include <cmath>

namespace ddrive {

Linearization linearize(double v_d, double theta_d, double dt) {
  const double c = std::cos(theta_d);
  const double s = std::sin(theta_d);
  Linearization lin;
  // A = dH/dq: only theta enters the position update, through V_d (cos, sin)(theta_d) dt.
  lin.a << 1.0, 0.0, -v_d * s * dt,  //
      0.0, 1.0, v_d * c * dt,        //
      0.0, 0.0, 1.0;
  // B = dH/du: V moves along the heading, omega turns it.
  lin.b << c * dt, 0.0,  //
      s * dt, 0.0,       //
      0.0, dt;
  return lin;
}

}  // namespace ddrive
