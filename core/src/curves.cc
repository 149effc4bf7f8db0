#include "ddrive/core/curves.h"

#include <array>
#include <cmath>

#include "ddrive/core/angle.h"

namespace ddrive {
namespace {

constexpr std::array<CurveInfo, 8> kCatalog{{
    {Curve::kConstant, "1", "constant: with both axes constant, a point to reach"},
    {Curve::kLinear, "t", "straight line at constant speed"},
    {Curve::kQuadratic, "t^2", "accelerating line"},
    {Curve::kSqrt, "sqrt(t)", "decelerating line"},
    {Curve::kSin, "sin", "sine wave"},
    {Curve::kCos, "cos", "cosine wave"},
    {Curve::kTriangle, "triangle",
     "triangle wave of period 2 pi: back and forth at constant speed"},
    {Curve::kExpDecay, "exp(-t)", "exponential approach to zero"},
}};

// Triangle wave with the period, phase and range of sin: 0 at t = 0, +1 at pi/2, -1 at 3pi/2.
double triangle(double t) {
  const double phase = std::remainder(t - 0.5 * kPi, 2.0 * kPi);  // in [-pi, pi]; 0 at the peak
  return 1.0 - 2.0 * std::abs(phase) / kPi;
}

}  // namespace

std::span<const CurveInfo> curve_catalog() { return kCatalog; }

std::optional<Curve> curve_from_name(std::string_view name) {
  for (const CurveInfo& info : kCatalog) {
    if (info.name == name) return info.curve;
  }
  return std::nullopt;
}

std::string_view curve_name(Curve curve) {
  for (const CurveInfo& info : kCatalog) {
    if (info.curve == curve) return info.name;
  }
  return "?";
}

double evaluate(const CurveSpec& spec, double t) {
  const double s = spec.frequency * t;
  double value = 0.0;
  switch (spec.curve) {
    case Curve::kConstant:
      value = 1.0;
      break;
    case Curve::kLinear:
      value = s;
      break;
    case Curve::kQuadratic:
      value = s * s;
      break;
    case Curve::kSqrt:
      value = std::sqrt(std::max(0.0, s));
      break;
    case Curve::kSin:
      value = std::sin(s);
      break;
    case Curve::kCos:
      value = std::cos(s);
      break;
    case Curve::kTriangle:
      value = triangle(s);
      break;
    case Curve::kExpDecay:
      value = std::exp(-s);
      break;
  }
  return spec.amplitude * value;
}

}  // namespace ddrive
