#include "hal/head_model.h"

#include <utility>

namespace saccade::hal {

namespace {

class ComposedHead final : public HeadModel {
 public:
  ComposedHead(HeadGeometry g, WorldFacts f) : g_(std::move(g)), f_(std::move(f)) {}
  geometry::StereoRig rig(cv::Size wide) const override { return g_.rig(wide); }
  geometry::PanTiltKinematics kinematics(cv::Size wide) const override { return g_.kinematics(wide); }
  const sim::World* truth() const override { return f_.truth; }
  const SceneTask* task() const override { return f_.task ? &*f_.task : nullptr; }

 private:
  HeadGeometry g_;
  WorldFacts f_;
};

}  // namespace

std::unique_ptr<HeadModel> makeHeadModel(HeadGeometry geometry, WorldFacts facts) {
  return std::make_unique<ComposedHead>(std::move(geometry), std::move(facts));
}

}  // namespace saccade::hal
