#include "twin/procedural_objects.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <numbers>
#include <random>
#include <stdexcept>
#include <vector>

#include "twin/convex_polytope.h"
#include "twin/sim_world.h"

namespace vfas::twin {
namespace {

using Eigen::Isometry3d;
using Eigen::Matrix3d;
using Eigen::Vector3d;

constexpr double kPi = std::numbers::pi;
constexpr int kRingParts = 16;      // boxes around a thin round wall (as the catalogue's mug and bowl)
constexpr int kRoundSegments = 32;  // facets of a tapered round solid

/// Uniform draws from one generator.
class Draw {
 public:
  explicit Draw(std::uint64_t seed) : rng_(seed) {}
  double operator()(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng_); }
  Rgba Color() {
    // saturated but not garish: each channel in [0.1, 0.95]
    return {static_cast<float>((*this)(0.1, 0.95)), static_cast<float>((*this)(0.1, 0.95)),
            static_cast<float>((*this)(0.1, 0.95)), 1.0f};
  }

 private:
  std::mt19937_64 rng_;
};

Isometry3d At(double x_m, double y_m, double z_m) { return Isometry3d(Eigen::Translation3d(x_m, y_m, z_m)); }

Isometry3d At(const Matrix3d& R, const Vector3d& p_m) {
  Isometry3d T = Isometry3d::Identity();
  T.linear() = R;
  T.translation() = p_m;
  return T;
}

Matrix3d RotZ(double a) { return Eigen::AngleAxisd(a, Vector3d::UnitZ()).toRotationMatrix(); }
Matrix3d RotY(double a) { return Eigen::AngleAxisd(a, Vector3d::UnitY()).toRotationMatrix(); }

Shape VerticalCylinder(double radius_m, double z0_m, double z1_m, Rgba color) {
  return Shape::Cylinder(radius_m, z1_m - z0_m, At(0.0, 0.0, 0.5 * (z0_m + z1_m)), color);
}

/// The convex solid between two horizontal circles (a truncated cone), as a mesh part.
Shape Frustum(double r0_m, double z0_m, double r1_m, double z1_m, Rgba color) {
  std::vector<Vector3d> points;
  for (const auto& [r, z] : {std::pair{r0_m, z0_m}, std::pair{r1_m, z1_m}}) {
    for (int i = 0; i < kRoundSegments; ++i) {
      const double a = 2.0 * kPi * i / kRoundSegments;
      points.emplace_back(r * std::cos(a), r * std::sin(a), z);
    }
  }
  auto mesh = std::make_shared<const TriangleMesh>(MakeConvexHull(points).mesh);
  return Shape::Mesh(std::move(mesh), Isometry3d::Identity(), color);
}

/// A model whose visual and collision parts are the same; mass from a density over the parts'
/// volume.
ObjectModel Solid(std::string name, std::vector<Shape> parts, Draw& draw) {
  ObjectModel model;
  model.name = std::move(name);
  double volume = 0.0;
  for (const Shape& part : parts) volume += ShapeVolume(part);
  model.mass_kg = std::clamp(volume * draw(250.0, 700.0), 0.05, 0.8);
  model.friction = draw(0.5, 0.9);
  model.visual = parts;
  model.collision = std::move(parts);
  return model;
}

ObjectModel MakeBox(Draw& d, std::string name) {
  const Vector3d half(0.5 * d(0.025, 0.070), 0.5 * d(0.03, 0.16), 0.5 * d(0.04, 0.22));
  return Solid(std::move(name), {Shape::Box(half, At(0.0, 0.0, half.z()), d.Color())}, d);
}

ObjectModel MakeCylinder(Draw& d, std::string name) {
  const double r = 0.5 * d(0.03, 0.072), h = d(0.04, 0.24);
  return Solid(std::move(name), {VerticalCylinder(r, 0.0, h, d.Color())}, d);
}

ObjectModel MakeBottle(Draw& d, std::string name) {
  const double r_body = 0.5 * d(0.044, 0.072), h_body = d(0.08, 0.18);
  const double h_shoulder = d(0.015, 0.045);
  const double r_neck = 0.5 * d(0.02, 0.032), h_neck = d(0.015, 0.04);
  const double r_cap = r_neck + d(0.001, 0.004), h_cap = d(0.01, 0.025);
  const Rgba body = d.Color(), cap = d.Color();
  const double z1 = h_body, z2 = z1 + h_shoulder, z3 = z2 + h_neck, z4 = z3 + h_cap;
  return Solid(std::move(name),
               {VerticalCylinder(r_body, 0.0, z1, body), Frustum(r_body, z1, r_neck, z2, body),
                VerticalCylinder(r_neck, z2, z3, body), VerticalCylinder(r_cap, z3, z4, cap)},
               d);
}

/// `kRingParts` boxes of thickness `wall_m` whose outer faces are tangent to `outer_radius_m`,
/// from z0_m to z1_m, neighbours meeting at their outer corners.
void AddWallRing(double outer_radius_m, double wall_m, double z0_m, double z1_m, Rgba color,
                 std::vector<Shape>* parts) {
  const double half_width = outer_radius_m * std::tan(kPi / kRingParts);
  for (int k = 0; k < kRingParts; ++k) {
    const Matrix3d R = RotZ(2.0 * kPi * k / kRingParts);
    parts->push_back(Shape::Box(Vector3d(0.5 * wall_m, half_width, 0.5 * (z1_m - z0_m)),
                                At(R, R * Vector3d(outer_radius_m - 0.5 * wall_m, 0.0, 0.5 * (z0_m + z1_m))),
                                color));
  }
}

ObjectModel MakeMug(Draw& d, std::string name) {
  const double r = 0.5 * d(0.06, 0.10), h = d(0.06, 0.12), wall = d(0.003, 0.006);
  const double base = 0.006;
  const Rgba color = d.Color();
  std::vector<Shape> parts;
  parts.push_back(VerticalCylinder(r - 0.5 * wall, 0.0, base, color));
  // the wall stands on the base disc, so only the disc touches the table
  AddWallRing(r, wall, 0.5 * base, h, color, &parts);
  // handle on +x: two horizontal bars from inside the wall and a vertical bar joining them,
  // around an opening `reach` deep and `span` tall
  const double reach = d(0.015, 0.03), span = d(0.5, 0.67) * h;
  const double bar = d(0.005, 0.008), bar_width = d(0.010, 0.016);
  const double z_mid = std::clamp(0.5 * h + d(-0.05, 0.05) * h, base + 0.5 * span + bar,
                                  h - 0.5 * span - bar);
  const double z_low = z_mid - 0.5 * span - 0.5 * bar, z_high = z_mid + 0.5 * span + 0.5 * bar;
  const double x_in = r - 0.5 * wall, x_out = r + reach + bar;
  for (const double z : {z_low, z_high}) {
    parts.push_back(Shape::Box(Vector3d(0.5 * (x_out - x_in), 0.5 * bar_width, 0.5 * bar),
                               At(0.5 * (x_in + x_out), 0.0, z), color));
  }
  parts.push_back(Shape::Box(Vector3d(0.5 * bar, 0.5 * bar_width, 0.5 * (z_high - z_low + bar)),
                             At(x_out - 0.5 * bar, 0.0, 0.5 * (z_low + z_high)), color));
  return Solid(std::move(name), std::move(parts), d);
}

ObjectModel MakeBowl(Draw& d, std::string name) {
  const double r_top = 0.5 * d(0.10, 0.18), h = d(0.035, 0.07), wall = d(0.003, 0.006);
  const double r_base = d(0.4, 0.6) * r_top, base = 0.005;
  const Rgba color = d.Color();
  std::vector<Shape> parts;
  parts.push_back(VerticalCylinder(r_base, 0.0, base, color));
  // plates lean out from the base's edge to the rim: plate frame x through the thickness
  // (outwards), z up its slope; its outer face runs from (r_base, 0.5 base) to (r_top, h)
  const double tilt = std::atan2(r_top - r_base, h - 0.5 * base);
  const double slope = std::hypot(r_top - r_base, h - 0.5 * base);
  const Eigen::Vector2d outer_mid(0.5 * (r_base + r_top), 0.5 * (0.5 * base + h));  // (radius, z)
  const Eigen::Vector2d inwards(-std::cos(tilt), std::sin(tilt));
  const Eigen::Vector2d centre = outer_mid + 0.5 * wall * inwards;
  const double half_width = r_top * std::tan(kPi / kRingParts);  // rim corners meet
  for (int k = 0; k < kRingParts; ++k) {
    const Matrix3d R = RotZ(2.0 * kPi * k / kRingParts);
    parts.push_back(Shape::Box(Vector3d(0.5 * wall, half_width, 0.5 * slope),
                               At(R * RotY(tilt), R * Vector3d(centre.x(), 0.0, centre.y())), color));
  }
  return Solid(std::move(name), std::move(parts), d);
}

std::uint64_t SplitMix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

}  // namespace

std::string_view to_string(ProceduralKind kind) {
  switch (kind) {
    case ProceduralKind::kBox: return "box";
    case ProceduralKind::kCylinder: return "cylinder";
    case ProceduralKind::kBottle: return "bottle";
    case ProceduralKind::kMug: return "mug";
    case ProceduralKind::kBowl: return "bowl";
  }
  return "unknown";
}

ObjectModel MakeProceduralObject(ProceduralKind kind, std::uint64_t seed, std::string name) {
  Draw draw(SplitMix64(seed));
  switch (kind) {
    case ProceduralKind::kBox: return MakeBox(draw, std::move(name));
    case ProceduralKind::kCylinder: return MakeCylinder(draw, std::move(name));
    case ProceduralKind::kBottle: return MakeBottle(draw, std::move(name));
    case ProceduralKind::kMug: return MakeMug(draw, std::move(name));
    case ProceduralKind::kBowl: return MakeBowl(draw, std::move(name));
  }
  throw std::invalid_argument("MakeProceduralObject: unknown kind " + std::to_string(static_cast<int>(kind)));
}

ObjectModel MakeProceduralSeriesObject(int index, std::uint64_t seed) {
  if (index < 0) throw std::invalid_argument("MakeProceduralSeriesObject: index must be >= 0, got " + std::to_string(index));
  const auto kind = static_cast<ProceduralKind>(index % kNumProceduralKinds);
  char name[64];
  std::snprintf(name, sizeof(name), "proc_%s_%03d", std::string(to_string(kind)).c_str(), index);
  return MakeProceduralObject(kind, SplitMix64(seed) ^ SplitMix64(0x5EED0000ull + static_cast<std::uint64_t>(index)), name);
}

}  // namespace vfas::twin
