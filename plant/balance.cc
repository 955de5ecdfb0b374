#include "plant/balance.h"

#include <algorithm>
#include <cmath>

namespace robian {
namespace {

double cross(const GroundPoint& o, const GroundPoint& a, const GroundPoint& b) {
  return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
}

double distance_to_segment(const GroundPoint& p, const GroundPoint& a, const GroundPoint& b) {
  const double dx = b[0] - a[0], dz = b[1] - a[1];
  const double length2 = dx * dx + dz * dz;
  double s = length2 > 0 ? ((p[0] - a[0]) * dx + (p[1] - a[1]) * dz) / length2 : 0.0;
  s = std::clamp(s, 0.0, 1.0);
  return std::hypot(p[0] - (a[0] + s * dx), p[1] - (a[1] + s * dz));
}

}  // namespace

SupportPolygon convex_hull(const GroundPoint* points, int n) {
  SupportPolygon out;
  std::array<GroundPoint, SupportPolygon::kMax> p{};
  n = std::clamp(n, 0, SupportPolygon::kMax);
  std::copy(points, points + n, p.begin());
  std::sort(p.begin(), p.begin() + n);
  n = static_cast<int>(std::unique(p.begin(), p.begin() + n) - p.begin());
  if (n <= 2) {
    std::copy(p.begin(), p.begin() + n, out.vertex.begin());
    out.size = n;
    return out;
  }
  std::array<GroundPoint, 2 * SupportPolygon::kMax> h{};
  int k = 0;
  for (int i = 0; i < n; ++i) {  // lower chain
    while (k >= 2 && cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  for (int i = n - 2, lower = k + 1; i >= 0; --i) {  // upper chain
    while (k >= lower && cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  out.size = k - 1;  // the last point is the first
  std::copy(h.begin(), h.begin() + out.size, out.vertex.begin());
  return out;
}

double margin_inside(const SupportPolygon& polygon, const GroundPoint& p) {
  const int n = polygon.size;
  if (n == 0) return -std::numeric_limits<double>::infinity();
  if (n == 1) return -std::hypot(p[0] - polygon.vertex[0][0], p[1] - polygon.vertex[0][1]);
  double nearest = std::numeric_limits<double>::infinity();
  bool inside = n >= 3;
  for (int i = 0; i < n; ++i) {
    const GroundPoint& a = polygon.vertex[i];
    const GroundPoint& b = polygon.vertex[(i + 1) % n];
    nearest = std::min(nearest, distance_to_segment(p, a, b));
    if (cross(a, b, p) < 0) inside = false;  // counter-clockwise: the inside is left of each edge
  }
  return inside ? nearest : -nearest;
}

}  // namespace robian
