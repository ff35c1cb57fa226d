// What the telephoto camera has seen, in world directions, across base rotations (issue 14: a
// search must not end with targets left while part of the room was never inside a telephoto
// frame). Pure value type; thread-compatible.
//
// A cell of the map is a world direction (azimuth, elevation on a regular grid). It is covered
// when a target centred there, up to target_fraction of the telephoto field across in each axis,
// lay wholly inside some fixation's telephoto frame: the frame shrunk by half that size on every
// side. Tiles of a view are telephoto fixations on a grid whose step is the telephoto field less
// that size, so that the tiles' shrunk frames together cover every direction of the wide field:
// any target up to target_fraction of the field lies wholly inside one tile, and one up to the
// whole field has at least (1 + target_fraction) / 2 of its extent in each axis inside one tile.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "geometry/camera.h"
#include "geometry/pan_tilt.h"
#include "search/params.h"

namespace saccade::search {

// One telephoto fixation of the coverage pass, in the head frame of its view.
struct Tile {
  geometry::AzEl head_dir;  // where the telephoto optical axis points (head frame)
  double uncovered = 1;     // share of its cells not yet covered
  double prior = 0;         // the search's ordering score (higher first)
  int index = 0;            // raster index in the view (row-major, from the top left)
};

class CoverageMap {
 public:
  CoverageMap(CoverageParams params, geometry::StereoRig rig, geometry::PanTiltKinematics kinematics);

  void clear();
  // Marks the directions a fixation at pose pt (robot heading) saw whole, for objects at
  // distance_m (the parallax of the telephoto's offset).
  void markFixation(const geometry::PanTilt& pt, double heading_deg, double distance_m);

  // Every tile of a view (the wide field at that heading, within the PTU's reach), raster order,
  // with its uncovered share now. needed() is the subset still worth a fixation.
  std::vector<Tile> tiles(double heading_deg) const;
  std::vector<Tile> needed(double heading_deg) const;
  // Share of the view's tile cells that are covered (0..1).
  double coveredShare(double heading_deg) const;
  // Uncovered share of the cells a tile at head direction d covers, at a heading.
  double uncoveredShare(const geometry::AzEl& head_dir, double heading_deg) const;

  // Pan/tilt that centre the telephoto on the point at distance_m along a head direction, despite
  // the camera's offset from the PTU axes (clamped to the limits).
  geometry::PanTilt aim(const geometry::AzEl& head_dir, double distance_m = 3.0) const;
  const CoverageParams& params() const { return params_; }
  bool covered(const geometry::AzEl& world_dir) const;

 private:
  int cols() const { return static_cast<int>(covered_.size() / static_cast<std::size_t>(rows_)); }
  int cellIndex(double az_deg, double el_deg) const;

  CoverageParams params_;
  geometry::StereoRig rig_;
  geometry::PanTiltKinematics kin_;
  int rows_ = 0;
  std::vector<unsigned char> covered_;  // rows_ x cols, row-major from elevation -90
};

}  // namespace saccade::search
