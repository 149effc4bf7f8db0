// Geometry of a path's polyline: the segments between consecutive waypoints.
#pragma once

#include <vector>

#include "ddrive/core/config.h"

namespace ddrive {

// Where a point lies against the segment from `a` to `b`.
struct SegmentProjection {
  double along = 0.0;     // [m] from a, clamped to [0, |b - a|]
  double lateral = 0.0;   // [m], signed: positive left of the direction a -> b
  double distance = 0.0;  // [m] to the closest point of the segment
  double length = 0.0;    // [m], |b - a|
};

// The projection of (x, y) onto the segment a -> b (a point when a == b).
SegmentProjection project_onto_segment(const Waypoint& a, const Waypoint& b, double x, double y);

// The distance [m] from (x, y) to the polyline near waypoint `index`: the closer of the
// segments into and out of it.
double distance_near_waypoint(const std::vector<Waypoint>& waypoints, int index, double x,
                              double y);

}  // namespace ddrive
