// saccade-calib head: the telephoto's and the PTU's place in the head from chessboards
// (docs/calibration.md, "Head calibration").
#pragma once

#include <string>

namespace saccade::calib_tool {

struct HeadArgs {
  std::string config;  // saccaded's configuration: devices and the starting head.*
  std::string board = "5x4", output, out_dir;
  double square = 0;
  int max_boards = 12;        // boards looked for in the wide image
  int pattern = 3;            // PTU poses per board: pattern x pattern around its centre
  double step_pan_deg = 1.2;  // pattern spacing
  double step_tilt_deg = 0.6;
  double settle_s = 1.0;  // wait after each arrival (the ringing)
  bool fix_tele_fov = false;
  bool json = false;
};

// Exit codes: 0 done, 65 too few boards or views, 69 a device failed, 73 cannot write, 78 bad
// configuration.
int runHead(const HeadArgs& args);

}  // namespace saccade::calib_tool
