// The curve library for trajectory references (report §4.1 and §5.1): each axis is
// amplitude * f(frequency * t).
#pragma once

#include <optional>
#include <span>
#include <string_view>

namespace ddrive {

enum class Curve {
  kConstant,   // "1": f(t) = 1; with both axes constant the reference is a point
  kLinear,     // "t"
  kQuadratic,  // "t^2"
  kSqrt,       // "sqrt(t)"
  kSin,        // "sin"
  kCos,        // "cos"
  kTriangle,   // "triangle": unit triangle wave of period 2*pi, in phase with sin
  kExpDecay,   // "exp(-t)"
};

struct CurveInfo {
  Curve curve;
  std::string_view name;         // the config's "curve" value
  std::string_view description;  // one line for the dashboard
};

// Every curve, in the order the dashboard lists them.
std::span<const CurveInfo> curve_catalog();
std::optional<Curve> curve_from_name(std::string_view name);
std::string_view curve_name(Curve curve);

struct CurveSpec {
  Curve curve = Curve::kSin;
  double amplitude = 1.0;  // [m]
  double frequency = 1.0;  // [1/s], multiplies t; ignored by "1"
};

// amplitude * f(frequency * t), for t [s].
double evaluate(const CurveSpec& spec, double t);

}  // namespace ddrive
