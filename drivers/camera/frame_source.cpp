#include "camera/frame_source.h"

namespace saccade::camera {

const char* toString(GrabResult r) {
  switch (r) {
    case GrabResult::Ok: return "ok";
    case GrabResult::Timeout: return "timeout";
    case GrabResult::Disconnected: return "disconnected";
    case GrabResult::Stopped: return "stopped";
    case GrabResult::Failed: return "failed";
  }
  return "?";
}

}  // namespace saccade::camera
