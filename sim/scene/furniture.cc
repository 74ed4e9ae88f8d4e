#include "sim/scene/furniture.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace sage::sim {
namespace {

// Collects parts given as local min/max corners (bounding-box frame, origin at its centre).
class PartBuilder {
 public:
  explicit PartBuilder(const OrientedBox& bounds) : b_(bounds), e_(bounds.half_extents) {}
  // Local coordinates measured from the box's min corner (0..W, 0..D, 0..H).
  void add(double x0, double y0, double z0, double x1, double y1, double z1) {
    const Eigen::Vector3d lo = Eigen::Vector3d(x0, y0, z0) - e_;
    const Eigen::Vector3d hi = Eigen::Vector3d(x1, y1, z1) - e_;
    if ((hi - lo).minCoeff() <= 1e-6) return;
    OrientedBox p;
    p.R_world_box = b_.R_world_box;
    p.center = b_.center + b_.R_world_box * (0.5 * (lo + hi));
    p.half_extents = 0.5 * (hi - lo);
    parts_.push_back(p);
  }
  std::vector<OrientedBox> take() { return std::move(parts_); }

 private:
  OrientedBox b_;
  Eigen::Vector3d e_;
  std::vector<OrientedBox> parts_;
};

void legs(PartBuilder& pb, double w, double d, double z1, double leg, double inset) {
  pb.add(inset, inset, 0, inset + leg, inset + leg, z1);
  pb.add(w - inset - leg, inset, 0, w - inset, inset + leg, z1);
  pb.add(inset, d - inset - leg, 0, inset + leg, d - inset, z1);
  pb.add(w - inset - leg, d - inset - leg, 0, w - inset, d - inset, z1);
}

}  // namespace

FurnitureTemplate template_for_category(std::string_view c) {
  if (c == "DiningTable" || c == "CoffeeTable") return FurnitureTemplate::kTable;
  if (c == "Desk") return FurnitureTemplate::kDesk;
  if (c == "Chair" || c == "Stool") return FurnitureTemplate::kChair;
  if (c == "ArmChair") return FurnitureTemplate::kArmChair;
  if (c == "Sofa") return FurnitureTemplate::kSofa;
  if (c == "Bed") return FurnitureTemplate::kBed;
  if (c == "Shelf") return FurnitureTemplate::kShelf;
  if (c == "Bookcase") return FurnitureTemplate::kBookcase;
  if (c == "Toilet") return FurnitureTemplate::kToilet;
  if (c == "Plant") return FurnitureTemplate::kPlant;
  if (c == "Lamp") return FurnitureTemplate::kLamp;
  if (c == "TV") return FurnitureTemplate::kTv;
  if (c == "Sink") return FurnitureTemplate::kSink;
  return FurnitureTemplate::kSolid;
}

bool is_front_symmetric(FurnitureTemplate t) {
  return t == FurnitureTemplate::kSolid || t == FurnitureTemplate::kTable ||
         t == FurnitureTemplate::kShelf || t == FurnitureTemplate::kPlant ||
         t == FurnitureTemplate::kLamp;
}

std::vector<OrientedBox> make_parts(FurnitureTemplate t, const OrientedBox& bounds) {
  const double w = 2.0 * bounds.half_extents.x();
  const double d = 2.0 * bounds.half_extents.y();
  const double h = 2.0 * bounds.half_extents.z();
  PartBuilder pb(bounds);
  switch (t) {
    case FurnitureTemplate::kSolid:
      return {bounds};
    case FurnitureTemplate::kTable: {
      const double top = std::clamp(0.06 * h, 0.02, 0.05);
      const double leg = std::clamp(0.06 * std::min(w, d), 0.03, 0.07);
      pb.add(0, 0, h - top, w, d, h);
      legs(pb, w, d, h - top, leg, std::min(0.04, 0.1 * std::min(w, d)));
      break;
    }
    case FurnitureTemplate::kDesk: {
      const double top = std::clamp(0.05 * h, 0.02, 0.04);
      const double ped = std::min(0.4, 0.3 * w);
      pb.add(0, 0, h - top, w, d, h);
      pb.add(0, 0, 0, ped, d, h - top);  // drawer pedestal on the left
      const double leg = 0.05;
      pb.add(w - leg - 0.02, 0.02, 0, w - 0.02, 0.02 + leg, h - top);
      pb.add(w - leg - 0.02, d - 0.02 - leg, 0, w - 0.02, d - 0.02, h - top);
      break;
    }
    case FurnitureTemplate::kChair: {
      const double seat_z = std::min(0.5 * h, 0.48);
      const double seat_t = std::min(0.05, 0.1 * seat_z);
      const double back_t = std::min(0.06, 0.15 * d);
      const double leg = std::clamp(0.08 * w, 0.025, 0.05);
      pb.add(0, back_t, seat_z - seat_t, w, d, seat_z);  // seat
      pb.add(0, 0, seat_z - seat_t, w, back_t, h);       // backrest (incl. rear rail)
      pb.add(0, 0, 0, leg, leg, seat_z - seat_t);        // back legs under the backrest
      pb.add(w - leg, 0, 0, w, leg, seat_z - seat_t);
      pb.add(0, d - leg, 0, leg, d, seat_z - seat_t);  // front legs
      pb.add(w - leg, d - leg, 0, w, d, seat_z - seat_t);
      break;
    }
    case FurnitureTemplate::kArmChair:
    case FurnitureTemplate::kSofa: {
      const bool sofa = t == FurnitureTemplate::kSofa;
      const double arm = std::min(sofa ? 0.18 : 0.15, 0.2 * w);
      const double back = std::min(0.22, 0.3 * d);
      const double base = 0.48 * h;
      const double arm_h = (sofa ? 0.68 : 0.72) * h;
      pb.add(0, 0, 0, w, back, h);        // backrest
      pb.add(0, back, 0, arm, d, arm_h);  // arms
      pb.add(w - arm, back, 0, w, d, arm_h);
      pb.add(arm, back, 0, w - arm, d, base);  // seat base
      break;
    }
    case FurnitureTemplate::kBed: {
      const double head = std::min(0.08, 0.05 * d);
      const double mattress = std::min(0.55, 0.6 * h);
      pb.add(0, 0, 0, w, head, h);         // headboard at -y
      pb.add(0, head, 0, w, d, mattress);  // frame + mattress
      break;
    }
    case FurnitureTemplate::kShelf:
    case FurnitureTemplate::kBookcase: {
      const double side = std::min(0.03, 0.05 * w);
      const double board = 0.025;
      const double back = t == FurnitureTemplate::kBookcase ? 0.015 : 0.0;
      pb.add(0, 0, 0, side, d, h);
      pb.add(w - side, 0, 0, w, d, h);
      if (back > 0) pb.add(side, 0, 0, w - side, back, h);
      const int n = std::max(3, static_cast<int>(std::lround(h / 0.4)) + 1);
      for (int i = 0; i < n; ++i) {
        const double z0 = (h - board) * i / (n - 1);
        pb.add(side, back, z0, w - side, d, z0 + board);
      }
      break;
    }
    case FurnitureTemplate::kToilet: {
      const double tank_d = 0.3 * d;
      pb.add(0, 0, 0, w, tank_d, h);                              // tank at the back
      pb.add(0.1 * w, tank_d, 0, 0.9 * w, d, std::min(h, 0.42));  // bowl
      break;
    }
    case FurnitureTemplate::kPlant: {
      const double pot_h = 0.35 * h;
      pb.add(0.2 * w, 0.2 * d, 0, 0.8 * w, 0.8 * d, pot_h);
      pb.add(0, 0, pot_h, w, d, h);
      break;
    }
    case FurnitureTemplate::kLamp: {
      const double base_t = std::min(0.03, 0.05 * h);
      const double shade = 0.2 * h;
      const double pole = std::min(0.04, 0.2 * std::min(w, d));
      pb.add(0.25 * w, 0.25 * d, 0, 0.75 * w, 0.75 * d, base_t);
      pb.add(0.5 * (w - pole), 0.5 * (d - pole), base_t, 0.5 * (w + pole), 0.5 * (d + pole),
             h - shade);
      pb.add(0, 0, h - shade, w, d, h);
      break;
    }
    case FurnitureTemplate::kTv: {
      const double foot_h = 0.12 * h;
      const double screen_t = std::min(0.06, d);
      pb.add(0.35 * w, 0, 0, 0.65 * w, d, foot_h);
      pb.add(0, 0.5 * (d - screen_t), foot_h, w, 0.5 * (d + screen_t), h);
      break;
    }
    case FurnitureTemplate::kSink: {
      const double rim = std::min(0.15, 0.2 * h);
      pb.add(0.05 * w, 0, 0, 0.95 * w, 0.9 * d, h - rim);  // vanity cabinet
      pb.add(0, 0, h - rim, w, d, h);                      // basin
      break;
    }
  }
  auto parts = pb.take();
  if (parts.empty()) parts.push_back(bounds);
  return parts;
}

}  // namespace sage::sim
