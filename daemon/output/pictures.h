// Pictures for an operator (issue 16): the wide image with the object map's bands, the candidates
// and the fixations drawn over it; the telephoto frame with its verified outline; a raw map
// (saliency, object map) upscaled to the wide image with a colour legend. Pure functions of their
// arguments (OpenCV imgproc and the core types only): thread-safe, no I/O.
#pragma once

#include <array>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "attention/object_map.h"
#include "attention/params.h"
#include "search/search.h"

namespace saccade::daemon::pictures {

// The colour (BGR) band i of the object map is drawn in; bands past the palette reuse it.
cv::Scalar bandColour(int band);

// What a fixation's mark says: target, not a target, or a target already found (duplicate).
enum class Verdict { Target, NotTarget, Duplicate };
Verdict verdictOf(const search::Fixation& f);
const char* toString(Verdict v);
cv::Scalar verdictColour(Verdict v);

// The wide image (CV_8UC3 or CV_8UC1) at its own size, BGR, with:
// - each band of object_map (0..255, CV_32F, any size: upscaled nearest to the image) that
//   `bands` defines, as a translucent colour (bandColour) with its outline, and a band legend in
//   the top-left corner;
// - each candidate's box (input coordinates, i.e. the wide image's pixels), in its band's colour;
// - each fixation at its wide_px: a ring in its verdict's colour with its number and verdict.
// An empty object_map draws no bands. The result has the wide image's size; a pixel outside every
// band, box, mark and the legend keeps its colour.
cv::Mat wideOverlay(const cv::Mat& wide, const cv::Mat& object_map, const std::vector<attention::Band>& bands,
                    const std::vector<attention::Candidate>& candidates,
                    const std::vector<search::Fixation>& fixations);

// The telephoto frame (CV_8UC3 or CV_8UC1) at its own size, BGR, with the fixation's verified
// outline (quad, telephoto pixels) when it is a target or a duplicate, and a caption line
// "fixation N: <verdict> (I inliers)".
cv::Mat telephotoOutline(const cv::Mat& tele, const search::Fixation& f);

// A raw map (CV_32F or CV_8U, one channel, any size) upscaled (nearest) to `size` in a colour
// map (VIRIDIS), with a legend inside its right edge: a colour bar from the map's maximum (top)
// to its minimum (bottom), both values printed, and the title in the top-left corner.
cv::Mat mapPicture(const cv::Mat& map, cv::Size size, const std::string& title);

// Where mapPicture() draws its colour bar in a picture of `size` (for tests and callers that
// want to sample it): x range [x0, x1), y from the maximum's row (top) to the minimum's (bottom).
struct LegendBar {
  int x0 = 0, x1 = 0, top = 0, bottom = 0;
};
LegendBar legendBar(cv::Size size);

// The fixations of `view` (index into the request's views) among all of a search's.
std::vector<search::Fixation> fixationsOfView(const std::vector<search::Fixation>& all, int view);

// The candidates the object map's bands hold (inhibition of return not applied: every band's
// strongest regions, as the object map offered them when the view began), in input coordinates.
std::vector<attention::Candidate> candidatesOf(const cv::Mat& object_map, cv::Size input_size,
                                               const attention::AttentionParams& params);

// The snapshot's pictures, by file name, for the machine's current view (machine may be null;
// view, the last left wide image, and tele, the last telephoto frame, may be empty):
// saliency.png and object_map.png (mapPicture at the wide image's size, or 640 x 480 without
// one), wide_left.png and wide_overlay.png (wideOverlay), telephoto.png (tele) and
// telephoto_outline.png (the last fixation's outline over fixation_tele, the frame its verdict
// came from; over tele where that is empty).
std::vector<std::pair<std::string, cv::Mat>> snapshotPictures(const search::SearchMachine* machine,
                                                              const attention::AttentionParams& params,
                                                              const cv::Mat& view, const cv::Mat& tele,
                                                              const cv::Mat& fixation_tele = {});

}  // namespace saccade::daemon::pictures
