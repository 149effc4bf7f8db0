#include "ddrive/core/polyline.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace ddrive {

SegmentProjection project_onto_segment(const Waypoint& a, const Waypoint& b, double x, double y) {
  SegmentProjection out;
  const double dx = b.x - a.x;
  const double dy = b.y - a.y;
  out.length = std::hypot(dx, dy);
  const double px = x - a.x;
  const double py = y - a.y;
  if (out.length == 0.0) {
    out.distance = std::hypot(px, py);
    return out;
  }
  // Along and across the unit direction u = (dx, dy) / length.
  const double along = (px * dx + py * dy) / out.length;
  out.lateral = (dx * py - dy * px) / out.length;
  out.along = std::clamp(along, 0.0, out.length);
  const double cx = a.x + dx * out.along / out.length;
  const double cy = a.y + dy * out.along / out.length;
  out.distance = std::hypot(x - cx, y - cy);
  return out;
}

double distance_near_waypoint(const std::vector<Waypoint>& waypoints, int index, double x,
                              double y) {
  const int count = static_cast<int>(waypoints.size());
  if (count == 0) return 0.0;
  index = std::clamp(index, 0, count - 1);
  const Waypoint& here = waypoints[static_cast<std::size_t>(index)];
  if (count == 1) return std::hypot(x - here.x, y - here.y);
  double best = std::numeric_limits<double>::infinity();
  if (index > 0) {
    best =
        project_onto_segment(waypoints[static_cast<std::size_t>(index - 1)], here, x, y).distance;
  }
  if (index + 1 < count) {
    best = std::min(
        best,
        project_onto_segment(here, waypoints[static_cast<std::size_t>(index + 1)], x, y).distance);
  }
  return best;
}

}  // namespace ddrive
