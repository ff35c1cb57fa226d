// The coverage map; see coverage.h and docs/model.md ("Complete search").
#include "search/coverage.h"

#include <algorithm>
#include <cmath>

#include "common/angles.h"

namespace saccade::search {

namespace {
constexpr double kDeg = M_PI / 180.0;
}  // namespace

Status CoverageParams::validate() const {
  const std::string prefix = "coverage";
  auto bad = [&](const char* field, const std::string& why) { return prefix + "." + field + ": " + why; };
  if (!(cell_deg >= 0.1 && cell_deg <= 5)) return invalidArgument(bad("cell_deg", "must be in [0.1, 5] degrees"));
  if (!(target_fraction >= 0 && target_fraction <= 0.8))
    return invalidArgument(bad("target_fraction", "must be in [0, 0.8]"));
  if (!(min_new >= 0.01 && min_new <= 1)) return invalidArgument(bad("min_new", "must be in [0.01, 1]"));
  if (!(ptu_accuracy_deg >= 0 && ptu_accuracy_deg <= 5))
    return invalidArgument(bad("ptu_accuracy_deg", "must be in [0, 5] degrees"));
  if (verify_attempts < 1 || verify_attempts > 100)
    return invalidArgument(bad("verify_attempts", "must be in [1, 100]"));
  return Ok{};
}

CoverageMap::CoverageMap(CoverageParams params, geometry::StereoRig rig, geometry::PanTiltKinematics kinematics)
    : params_(params), rig_(std::move(rig)), kin_(std::move(kinematics)) {
  rows_ = static_cast<int>(std::ceil(180.0 / params_.cell_deg));
  const int cols = static_cast<int>(std::ceil(360.0 / params_.cell_deg));
  covered_.assign(static_cast<std::size_t>(rows_) * static_cast<std::size_t>(cols), 0);
}

void CoverageMap::clear() { std::fill(covered_.begin(), covered_.end(), 0); }

int CoverageMap::cellIndex(double az_deg, double el_deg) const {
  const int c = std::min(cols() - 1, static_cast<int>(wrap360(az_deg) / params_.cell_deg));
  const int r = std::clamp(static_cast<int>(std::floor((el_deg + 90.0) / params_.cell_deg)), 0, rows_ - 1);
  return r * cols() + c;
}

bool CoverageMap::covered(const geometry::AzEl& world_dir) const {
  return covered_[static_cast<std::size_t>(cellIndex(world_dir.azimuth_deg, world_dir.elevation_deg))] != 0;
}

void CoverageMap::markFixation(const geometry::PanTilt& pt, double heading_deg, double distance_m) {
  const geometry::Intrinsics& t = kin_.telephoto;
  const double f = params_.target_fraction;
  // A cell counts when its centre is within half a cell of the shrunk frame: a cell stands for
  // the directions around its centre (and a tile's box, sampled at its cells, then counts whole).
  const double mx = std::tan(params_.cell_deg / 2 * kDeg) * t.fx, my = std::tan(params_.cell_deg / 2 * kDeg) * t.fy;
  const double x0 = f * t.width / 2.0 - 0.5 - mx, x1 = t.width - 0.5 - f * t.width / 2.0 + mx;
  const double y0 = f * t.height / 2.0 - 0.5 - my, y1 = t.height - 0.5 - f * t.height / 2.0 + my;
  const geometry::AzEl axis = geometry::worldDirectionOfTelephotoPixel(kin_, pt, {t.cx, t.cy}, heading_deg);
  const double half_v = t.verticalFovDeg() / 2.0 + 2 * params_.cell_deg;
  const double half_h = t.horizontalFovDeg() / 2.0 + 2 * params_.cell_deg;
  const double el_lo = std::max(-90.0, axis.elevation_deg - half_v - half_h);
  const double el_hi = std::min(90.0, axis.elevation_deg + half_v + half_h);
  const double cos_max = std::max(0.05, std::min(std::cos(el_lo * kDeg), std::cos(el_hi * kDeg)));
  const double az_half = std::min(180.0, (half_h + half_v) / cos_max);
  const double c = params_.cell_deg;
  for (double el = std::floor(el_lo / c) * c + c / 2; el <= el_hi; el += c) {
    for (double az = std::floor((axis.azimuth_deg - az_half) / c) * c + c / 2; az <= axis.azimuth_deg + az_half;
         az += c) {
      const Eigen::Vector3d p_world = geometry::directionFromAzEl(az, el) * distance_m;
      const auto px = kin_.projectToTelephoto(pt, geometry::worldToHead(p_world, heading_deg));
      if (!px || px->x() < x0 || px->x() > x1 || px->y() < y0 || px->y() > y1) continue;
      covered_[static_cast<std::size_t>(cellIndex(az, el))] = 1;
    }
  }
}

double CoverageMap::uncoveredShare(const geometry::AzEl& head_dir, double heading_deg) const {
  const double f = params_.target_fraction;
  const double half_az = kin_.telephoto.horizontalFovDeg() * (1.0 - f) / 2.0;
  const double half_el = kin_.telephoto.verticalFovDeg() * (1.0 - f) / 2.0;
  const double c = params_.cell_deg;
  int total = 0, open = 0;
  for (double del = -half_el + c / 2; del < half_el; del += c) {
    for (double daz = -half_az + c / 2; daz < half_az; daz += c) {
      // The tile's box in its head frame, turned into the world by the heading.
      const Eigen::Vector3d d_head =
          geometry::directionFromAzEl(head_dir.azimuth_deg + daz, head_dir.elevation_deg + del);
      const geometry::AzEl w = geometry::azElFromDirection(geometry::headToWorld(d_head, heading_deg));
      ++total;
      if (!covered(w)) ++open;
    }
  }
  return total > 0 ? static_cast<double>(open) / total : 0.0;
}

geometry::PanTilt CoverageMap::aim(const geometry::AzEl& head_dir, double distance_m) const {
  const Eigen::Vector3d d = geometry::directionFromAzEl(head_dir.azimuth_deg, head_dir.elevation_deg);
  if (auto ik = kin_.inverse(d * distance_m)) return kin_.clamp(*ik);
  return kin_.clamp(kin_.inverseDirection(d));
}

std::vector<Tile> CoverageMap::tiles(double heading_deg) const {
  std::vector<Tile> out;
  const double f = params_.target_fraction;
  const double wh = rig_.intrinsics.horizontalFovDeg(), wv = rig_.intrinsics.verticalFovDeg();
  // Neighbouring frames overlap by twice the aiming error, so that none leaves a gap.
  const double overlap = 2 * params_.ptu_accuracy_deg;
  const double sx = std::max(0.5, kin_.telephoto.horizontalFovDeg() * (1.0 - f) - overlap);
  const double sy = std::max(0.5, kin_.telephoto.verticalFovDeg() * (1.0 - f) - overlap);
  // Evenly spread, at most one step apart, so that the shrunk frames tile the wide field.
  const int cols = std::max(1, static_cast<int>(std::ceil(wh / sx - 1e-9)));
  const int rows = std::max(1, static_cast<int>(std::ceil(wv / sy - 1e-9)));
  const double step_x = wh / cols, step_y = wv / rows;
  const geometry::Pose left_inv = rig_.left_in_head.inverse();
  auto inWide = [&](double az, double el) {
    const auto px = rig_.intrinsics.project(left_inv * (geometry::directionFromAzEl(az, el) * 100.0));
    return px && px->x() >= -0.5 && px->y() >= -0.5 && px->x() <= rig_.intrinsics.width - 0.5 &&
           px->y() <= rig_.intrinsics.height - 0.5;
  };
  int index = 0;
  for (int r = 0; r < rows; ++r) {
    const double el = wv / 2 - step_y * (r + 0.5);
    for (int col = 0; col < cols; ++col, ++index) {
      const double az = -wh / 2 + step_x * (col + 0.5);
      // The wide image is a rectangle in pixels, not in azimuth and elevation: a tile counts when
      // any corner of its box or its centre is in the image.
      bool in = inWide(az, el);
      for (int k = 0; k < 4 && !in; ++k)
        in = inWide(az + ((k & 1) ? 0.5 : -0.5) * step_x, el + ((k & 2) ? 0.5 : -0.5) * step_y);
      if (!in) continue;
      const geometry::PanTilt pt = kin_.clamp(kin_.inverseDirection(geometry::directionFromAzEl(az, el)));
      const geometry::PanTilt want = kin_.inverseDirection(geometry::directionFromAzEl(az, el));
      if (std::abs(pt.pan_deg - want.pan_deg) > step_x / 2 || std::abs(pt.tilt_deg - want.tilt_deg) > step_y / 2)
        continue;
      Tile t;
      t.head_dir = {az, el};
      t.uncovered = uncoveredShare(t.head_dir, heading_deg);
      t.index = index;
      out.push_back(t);
    }
  }
  return out;
}

std::vector<Tile> CoverageMap::needed(double heading_deg) const {
  std::vector<Tile> all = tiles(heading_deg);
  std::erase_if(all, [&](const Tile& t) { return t.uncovered < params_.min_new; });
  return all;
}

double CoverageMap::coveredShare(double heading_deg) const {
  const std::vector<Tile> all = tiles(heading_deg);
  if (all.empty()) return 1.0;
  double open = 0;
  for (const auto& t : all) open += t.uncovered;
  return 1.0 - open / static_cast<double>(all.size());
}

}  // namespace saccade::search
