#pragma once

/// @file
/// Procedurally varied objects for the grasp dataset: boxes, cylinders, bottles, mugs and bowls
/// of random proportions, so a learned evaluator sees more than the catalogue's eight shapes.
/// Same conventions as the catalogue (twin/object_model.h): object frame at the centre of the
/// bottom face, z up, so each stands upright on a table at z = 0; concave shapes (mug, bowl) are
/// compounds of convex parts. Every dimension is drawn within a range that keeps the object
/// graspable by the Franka Hand's 80 mm stroke somewhere (listed with each kind below).

#include <cstdint>
#include <string>
#include <string_view>

#include "twin/object_model.h"

namespace vfas::twin {

/// The procedural families.
enum class ProceduralKind {
  /// A box: one side 2.5–7.0 cm (fits the stroke), another 3–16 cm, height 4–22 cm.
  kBox = 0,
  /// A cylinder: Ø 3–7.2 cm, height 4–24 cm.
  kCylinder = 1,
  /// A bottle: body Ø 4.4–7.2 cm and 8–18 cm tall, a tapered shoulder 1.5–4.5 cm tall, a neck
  /// Ø 2–3.2 cm and 1.5–4 cm tall, a cap a little wider than the neck, 1–2.5 cm tall.
  kBottle = 2,
  /// A mug: an open cup Ø 6–10 cm, 6–12 cm tall, walls 3–6 mm thick (16 wall boxes on a base
  /// disc), and a rectangular loop handle whose opening is 1.5–3 cm deep and half to two thirds
  /// of the height.
  kMug = 3,
  /// A bowl: rim Ø 10–18 cm, 3.5–7 cm deep, a flat base of 40–60 % of the rim's diameter, walls
  /// 3–6 mm thick (16 tilted plates).
  kBowl = 4,
};
inline constexpr int kNumProceduralKinds = 5;

/// "box", "cylinder", "bottle", "mug", "bowl".
std::string_view to_string(ProceduralKind kind);

/// An object of `kind` whose proportions, mass (from a density of 250–700 kg/m³ over the solid
/// volume, clamped to [0.05, 0.8] kg), friction (0.5–0.9) and colour are drawn from `seed`:
/// the same (kind, seed) always gives the same model. `name` becomes model.name.
ObjectModel MakeProceduralObject(ProceduralKind kind, std::uint64_t seed, std::string name);

/// The i-th object of the standard procedural series: kind i mod 5 (box, cylinder, bottle, mug,
/// bowl, box, ...), seed derived from (`seed`, i), named "proc_<kind>_<i>" with i zero-padded to
/// three digits (e.g. "proc_mug_003"). @pre index >= 0
ObjectModel MakeProceduralSeriesObject(int index, std::uint64_t seed);

}  // namespace vfas::twin
