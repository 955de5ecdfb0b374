// How a standing robot is balanced, as a plant that has feet reports it (Plant::balance()): the
// centres of pressure, the support polygon and the CoP's margin to its edge, the feet's contact,
// and falls. Points on the ground are (x, z) in the world frame (m). Plain data, and the polygon
// geometry it needs. Allocation-free.
#pragma once

#include <array>
#include <cstdint>
#include <limits>

namespace robian {

using GroundPoint = std::array<double, 2>;  // (x, z) on the ground plane

struct FootState {
  double normal_N = 0.0;  // the ground's vertical force on the foot
  GroundPoint cop{std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()};
  bool bearing = false;  // normal_N above the plant's contact threshold
  bool sliding = false;  // bearing, and its sole moving along the ground
};

// A convex polygon on the ground, counter-clockwise in the (x, z) plane, at most kMax vertices.
struct SupportPolygon {
  static constexpr int kMax = 8;
  std::array<GroundPoint, kMax> vertex{};
  int size = 0;
};

// The convex hull of `n` points (n <= SupportPolygon::kMax; more are ignored), counter-clockwise
// in (x, z) (Andrew's monotone chain). Collinear and repeated points are dropped.
SupportPolygon convex_hull(const GroundPoint* points, int n);
// The signed distance from p to the polygon's boundary: positive inside, negative outside; -inf
// for an empty polygon (nothing supports the robot). A polygon of one or two vertices has no
// inside: the distance is minus the distance to it.
double margin_inside(const SupportPolygon& polygon, const GroundPoint& p);

struct Balance {
  std::array<FootState, 2> feet;  // the right foot (-Z), the left (+Z)
  GroundPoint cop{std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()};
  GroundPoint com{};                                           // the whole robot's centre of mass, projected
  SupportPolygon support;                                      // the soles of the bearing feet
  double margin_m = -std::numeric_limits<double>::infinity();  // the CoP's, margin_inside(support, cop)
  double tilt_rad = 0.0;                                       // the trunk's axis from the vertical
  bool fallen = false;                                         // since the last reset or stand-up
  std::uint64_t falls = 0;                                     // since the plant was made
};

}  // namespace robian
