// The coverage map of the complete search (core/search/coverage.h): what the telephoto has seen in
// world directions, across base rotations, and tiles that leave no target straddling two frames.
#include <cmath>

#include <gtest/gtest.h>

#include "search/coverage.h"
#include "search/params.h"

using namespace saccade;
using namespace saccade::search;

namespace {

const geometry::StereoRig kRig{};
const geometry::PanTiltKinematics kKin{};

CoverageMap fresh(CoverageParams p = {}) { return CoverageMap(p, kRig, kKin); }

// Tiles that overlap by half the field, so that a target of half the field lies wholly inside one.
CoverageParams halfField() {
  CoverageParams p;
  p.target_fraction = 0.5;
  p.ptu_accuracy_deg = 0;
  return p;
}

// Fixates every tile of a view.
void coverView(CoverageMap& m, double heading) {
  for (const auto& t : m.tiles(heading)) m.markFixation(m.aim(t.head_dir, 3.0), heading, 3.0);
}

// Whether a vertical plate of w x h metres facing the robot, centred at head direction (az, el) and
// distance d, lies wholly inside the telephoto frame at pose pt.
bool wholeInFrame(const geometry::PanTilt& pt, double az, double el, double w, double h, double d) {
  const Eigen::Vector3d c = geometry::directionFromAzEl(az, el) * d;
  const Eigen::Vector3d right = geometry::directionFromAzEl(az + 90, 0);
  const Eigen::Vector3d up = c.normalized().cross(right).normalized() * -1.0;
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector3d p = c + right * ((k & 1) ? w / 2 : -w / 2) + up * ((k & 2) ? h / 2 : -h / 2);
    const auto px = kKin.projectToTelephoto(pt, p);
    if (!px || px->x() < 0 || px->y() < 0 || px->x() > kKin.telephoto.width - 1 ||
        px->y() > kKin.telephoto.height - 1) {
      return false;
    }
  }
  return true;
}

}  // namespace

TEST(CoverageMap, AFreshMapNeedsEveryTile) {
  CoverageMap m = fresh(halfField());
  const auto tiles = m.tiles(0);
  EXPECT_GT(tiles.size(), 200u);
  EXPECT_EQ(fresh().needed(0).size(), fresh().tiles(0).size());
  EXPECT_EQ(m.needed(0).size(), tiles.size());
  EXPECT_DOUBLE_EQ(m.coveredShare(0), 0.0);
  for (const auto& t : tiles) EXPECT_DOUBLE_EQ(t.uncovered, 1.0);
}

TEST(CoverageMap, CoveringAViewLeavesTheOthersOpenAcrossRotations) {
  CoverageMap m = fresh();
  coverView(m, 90);
  EXPECT_GE(m.coveredShare(90), 0.97);
  EXPECT_TRUE(m.needed(90).empty());
  // The same tiles seen from heading 0 lie in world azimuth 45..135: view 0 is untouched, and
  // view 180 too; the world direction az 90 is covered, az 0 and 180 are not.
  EXPECT_LE(m.coveredShare(0), 0.05);
  EXPECT_LE(m.coveredShare(180), 0.05);
  EXPECT_TRUE(m.covered({90, 0}));
  EXPECT_FALSE(m.covered({0, 0}));
  EXPECT_FALSE(m.covered({180, 0}));
  // A heading half-way between: half of its field was seen.
  EXPECT_NEAR(m.coveredShare(45), 0.5, 0.08);
  m.clear();
  EXPECT_DOUBLE_EQ(m.coveredShare(90), 0.0);
}

TEST(CoverageMap, OneFixationCoversItsShrunkFrameOnly) {
  CoverageMap m = fresh(halfField());
  m.markFixation(m.aim({0, 0}, 3.0), 0, 3.0);
  // Target centres up to a quarter field (3 x 2.25 deg) off the axis were seen whole; beyond, not.
  EXPECT_TRUE(m.covered({0, 0}));
  EXPECT_TRUE(m.covered({2.5, 1.8}));
  EXPECT_FALSE(m.covered({4.0, 0}));
  EXPECT_FALSE(m.covered({0, 3.2}));
  EXPECT_NEAR(m.uncoveredShare({0, 0}, 0), 0.0, 0.05);
  EXPECT_NEAR(m.uncoveredShare({6, 0}, 0), 1.0, 1e-9);
}

TEST(CoverageMap, AStraddlingTargetLiesWhollyInsideOneTile) {
  // Plates of half the telephoto field across (6 x 4.5 degrees: 0.31 x 0.24 m at 3 m), anywhere in
  // the central part of the view, on a 0.7-degree grid that puts many of them across tile borders:
  // each lies wholly inside the frame of at least one tile of the view.
  const CoverageMap m = fresh(halfField());
  const auto tiles = m.tiles(0);
  const double d = 3.0;
  const double w = 2 * d * std::tan(0.5 * kKin.telephoto.horizontalFovDeg() * 0.5 * M_PI / 180) * 0.9;
  const double h = 2 * d * std::tan(0.5 * kKin.telephoto.verticalFovDeg() * 0.5 * M_PI / 180) * 0.9;
  int tried = 0, straddling = 0;
  for (double az = -30; az <= 30; az += 0.7) {
    for (double el = -25; el <= 25; el += 0.7) {
      bool inside = false;
      int partly = 0;
      for (const auto& t : tiles) {
        const geometry::PanTilt pt = m.aim(t.head_dir, d);
        if (wholeInFrame(pt, az, el, w, h, d)) inside = true;
        if (std::abs(t.head_dir.azimuth_deg - az) < 9 && std::abs(t.head_dir.elevation_deg - el) < 7) ++partly;
      }
      ++tried;
      straddling += partly > 1;
      EXPECT_TRUE(inside) << "target at az " << az << " el " << el << " lies wholly in no tile";
    }
  }
  EXPECT_GT(tried, 5000);
  EXPECT_GT(straddling, tried / 2);
}

TEST(CoverageMap, AbuttingTilesLeaveNoDirectionUnseenDespiteThePtusAimingError) {
  // The default tiles: the telephoto field less twice the PTU's aiming error apart. Every
  // direction of the central view lies inside some tile's frame even when the PTU misses the
  // tile's pose by its accuracy in pan and tilt, either way; and there are at most a quarter
  // more tiles than the fewest frames that could cover the wide field.
  const CoverageParams p;
  const CoverageMap m = fresh(p);
  const auto tiles = m.tiles(0);
  const double minimum = kRig.intrinsics.horizontalFovDeg() * kRig.intrinsics.verticalFovDeg() /
                         (kKin.telephoto.horizontalFovDeg() * kKin.telephoto.verticalFovDeg());
  EXPECT_LE(static_cast<double>(tiles.size()), 1.25 * minimum) << tiles.size() << " tiles, minimum " << minimum;
  const double d = 3.0, a = p.ptu_accuracy_deg;
  int tried = 0;
  for (double az = -36; az <= 36; az += 0.9) {
    for (double el = -28; el <= 28; el += 0.9) {
      const Eigen::Vector3d pt_head = geometry::directionFromAzEl(az, el) * d;
      bool seen = false;
      for (const auto& t : tiles) {
        const geometry::PanTilt aim = m.aim(t.head_dir, d);
        bool always = true;
        for (int k = 0; k < 4 && always; ++k) {
          const geometry::PanTilt off{aim.pan_deg + ((k & 1) ? a : -a), aim.tilt_deg + ((k & 2) ? a : -a)};
          const auto px = kKin.projectToTelephoto(off, pt_head);
          always = px && px->x() >= 0 && px->y() >= 0 && px->x() <= kKin.telephoto.width - 1 &&
                   px->y() <= kKin.telephoto.height - 1;
        }
        if (always) {
          seen = true;
          break;
        }
      }
      ++tried;
      EXPECT_TRUE(seen) << "direction az " << az << " el " << el << " falls between the tiles";
    }
  }
  EXPECT_GT(tried, 4000);
}

TEST(CoverageMap, TheOldTenPercentOverlapMissesStraddlingTargets) {
  // What the test above guards against: B0T0K0's old tiles (12 x 9 degrees overlapping by 10 %,
  // 9 x 9 over the view) leave a target of half the field between two tiles seen whole by none.
  const double d = 3.0;
  const double w = 2 * d * std::tan(3.0 * M_PI / 180), h = 2 * d * std::tan(2.25 * M_PI / 180);
  int missed = 0;
  for (double az = -30; az <= 30; az += 0.7) {
    bool inside = false;
    for (int col = 0; col < 9 && !inside; ++col) {
      const double tile_az = -39 + col * 78.0 / 8;
      inside = wholeInFrame(kKin.clamp(kKin.inverseDirection(geometry::directionFromAzEl(tile_az, 0))), az, 0, w, h, d);
    }
    missed += !inside;
  }
  EXPECT_GT(missed, 10);
}

TEST(CoverageParams, ValidationNamesTheField) {
  CoverageParams p;
  EXPECT_TRUE(p.validate().ok());
  p.target_fraction = 0.95;
  ASSERT_FALSE(p.validate().ok());
  EXPECT_NE(p.validate().error().message.find("coverage.target_fraction"), std::string::npos);
  // Within the search's parameters it is named by its key.
  SearchParams s;
  s.coverage = p;
  ASSERT_FALSE(s.validate().ok());
  EXPECT_NE(s.validate().error().message.find("search.coverage.target_fraction"), std::string::npos);
  p = CoverageParams{};
  p.cell_deg = 0;
  EXPECT_NE(p.validate().error().message.find("cell_deg"), std::string::npos);
}
