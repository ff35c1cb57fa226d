// Pictures for an operator: drawing only.
#include "output/pictures.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <opencv2/imgproc.hpp>

namespace saccade::daemon::pictures {

namespace {

// Text with a dark outline, legible on any background.
void label(cv::Mat& img, const std::string& text, cv::Point at, double scale, const cv::Scalar& colour) {
  const int thick = std::max(1, static_cast<int>(std::lround(scale * 1.5)));
  cv::putText(img, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(0, 0, 0), thick + 2, cv::LINE_AA);
  cv::putText(img, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, colour, thick, cv::LINE_AA);
}

cv::Mat toBgr(const cv::Mat& img) {
  cv::Mat out;
  if (img.channels() == 1)
    cv::cvtColor(img, out, cv::COLOR_GRAY2BGR);
  else if (img.channels() == 4)
    cv::cvtColor(img, out, cv::COLOR_BGRA2BGR);
  else
    out = img.clone();
  if (out.depth() != CV_8U) out.convertTo(out, CV_8U);
  return out;
}

// Text size grows with the picture (a 1280-pixel telephoto frame gets larger text than a 320
// one) but stays readable on small ones.
double textScale(cv::Size s) { return std::clamp(std::min(s.width, s.height) / 960.0, 0.35, 1.5); }

std::string fmtValue(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.3g", v);
  return buf;
}

// The mask of a band on the 0..255 object map (Band::contains, pixel by pixel).
cv::Mat bandMask(const cv::Mat& om, const attention::Band& b) {
  cv::Mat lo, hi;
  cv::compare(om, b.tmin, lo, cv::CMP_GE);
  if (b.tmax >= 255.0)
    cv::compare(om, 255.0, hi, cv::CMP_LE);
  else
    cv::compare(om, b.tmax, hi, cv::CMP_LT);
  return lo & hi;
}

}  // namespace

cv::Scalar bandColour(int band) {
  // Warm to cool as the bands go down: red, orange, yellow, cyan, blue, magenta.
  static const cv::Scalar kPalette[] = {{40, 40, 255}, {0, 150, 255}, {0, 230, 255},
                                        {230, 220, 0}, {255, 90, 0},  {220, 0, 220}};
  constexpr int n = static_cast<int>(sizeof(kPalette) / sizeof(kPalette[0]));
  return kPalette[((band % n) + n) % n];
}

Verdict verdictOf(const search::Fixation& f) {
  if (!f.is_target) return Verdict::NotTarget;
  return f.duplicate ? Verdict::Duplicate : Verdict::Target;
}

const char* toString(Verdict v) {
  switch (v) {
    case Verdict::Target:
      return "target";
    case Verdict::Duplicate:
      return "duplicate";
    case Verdict::NotTarget:
      break;
  }
  return "not";
}

cv::Scalar verdictColour(Verdict v) {
  switch (v) {
    case Verdict::Target:
      return {0, 230, 0};
    case Verdict::Duplicate:
      return {255, 255, 0};
    case Verdict::NotTarget:
      break;
  }
  return {255, 255, 255};
}

cv::Mat wideOverlay(const cv::Mat& wide, const cv::Mat& object_map, const std::vector<attention::Band>& bands,
                    const std::vector<attention::Candidate>& candidates,
                    const std::vector<search::Fixation>& fixations) {
  if (wide.empty()) return {};
  cv::Mat out = toBgr(wide);
  const cv::Size size = out.size();
  const double ts = textScale(size);
  if (!object_map.empty() && !bands.empty()) {
    cv::Mat om;
    object_map.convertTo(om, CV_32F);
    cv::resize(om, om, size, 0, 0, cv::INTER_NEAREST);
    for (std::size_t i = 0; i < bands.size(); ++i) {
      const cv::Mat mask = bandMask(om, bands[i]);
      if (cv::countNonZero(mask) == 0) continue;
      const cv::Scalar c = bandColour(static_cast<int>(i));
      cv::Mat tinted;
      // The top band strongest; the lower bands, which cover more of the room, lighter.
      const double alpha = std::max(0.15, 0.5 - 0.1 * static_cast<double>(i));
      cv::addWeighted(out, 1.0 - alpha, cv::Mat(size, CV_8UC3, c), alpha, 0, tinted);
      tinted.copyTo(out, mask);
      std::vector<std::vector<cv::Point>> contours;
      cv::findContours(mask.clone(), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
      cv::drawContours(out, contours, -1, c, 1, cv::LINE_8);
    }
    // The band legend: a swatch and [Tmin, Tmax) per band, top left.
    const int line_h = std::max(12, static_cast<int>(std::lround(22 * ts)));
    for (std::size_t i = 0; i < bands.size(); ++i) {
      const int y = 4 + static_cast<int>(i) * line_h;
      cv::rectangle(out, cv::Rect(4, y, line_h - 4, line_h - 4), bandColour(static_cast<int>(i)), cv::FILLED);
      label(out,
            "band " + std::to_string(i + 1) + " [" + fmtValue(bands[i].tmin) + ", " + fmtValue(bands[i].tmax) +
                (bands[i].tmax >= 255.0 ? "]" : ")"),
            cv::Point(line_h + 4, y + line_h - 6), 0.8 * ts, cv::Scalar(255, 255, 255));
    }
  }
  for (const auto& c : candidates) {
    const cv::Rect box = cv::Rect(c.bbox_input) & cv::Rect(cv::Point(0, 0), size);
    if (box.area() <= 0) continue;
    cv::rectangle(out, box, bandColour(c.band), 2, cv::LINE_8);
  }
  const int ring = std::max(8, static_cast<int>(std::lround(20 * ts)));
  for (const auto& f : fixations) {
    const Verdict v = verdictOf(f);
    const cv::Point p(static_cast<int>(std::lround(f.wide_px.x)), static_cast<int>(std::lround(f.wide_px.y)));
    if (!cv::Rect(cv::Point(0, 0), size).contains(p)) continue;
    const cv::Scalar colour = verdictColour(v);
    cv::circle(out, p, ring + 1, cv::Scalar(0, 0, 0), 3, cv::LINE_AA);
    cv::circle(out, p, ring, colour, 2, cv::LINE_AA);
    cv::drawMarker(out, p, colour, cv::MARKER_CROSS, ring, 1, cv::LINE_8);
    label(out, std::to_string(f.number) + " " + toString(v), p + cv::Point(ring + 3, -ring / 2), 1.1 * ts, colour);
  }
  return out;
}

cv::Mat telephotoOutline(const cv::Mat& tele, const search::Fixation& f) {
  if (tele.empty()) return {};
  cv::Mat out = toBgr(tele);
  const double ts = textScale(out.size());
  const Verdict v = verdictOf(f);
  const int thick = std::max(2, static_cast<int>(std::lround(4 * ts)));
  if (v != Verdict::NotTarget) {
    std::vector<cv::Point> poly;
    for (const auto& q : f.quad)
      poly.emplace_back(static_cast<int>(std::lround(q.x)), static_cast<int>(std::lround(q.y)));
    const std::vector<std::vector<cv::Point>> polys{poly};
    cv::polylines(out, polys, true, cv::Scalar(0, 0, 0), thick + 2, cv::LINE_AA);
    cv::polylines(out, polys, true, verdictColour(v), thick, cv::LINE_AA);
  }
  const std::string caption = "fixation " + std::to_string(f.number) + ": " + toString(v) + " (" +
                              std::to_string(f.inliers) + " inliers, view " + std::to_string(f.view + 1) + ")";
  label(out, caption, cv::Point(8, 8 + static_cast<int>(std::lround(30 * ts))), ts, verdictColour(v));
  return out;
}

LegendBar legendBar(cv::Size size) {
  LegendBar b;
  const int w = std::max(6, size.width / 32);
  b.x1 = size.width - std::max(4, size.width / 12);
  b.x0 = b.x1 - w;
  b.top = std::max(2, size.height / 10);
  b.bottom = size.height - 1 - std::max(2, size.height / 10);
  return b;
}

cv::Mat mapPicture(const cv::Mat& map, cv::Size size, const std::string& title) {
  if (map.empty() || size.area() <= 0) return {};
  cv::Mat m;
  map.convertTo(m, CV_32F);
  if (m.channels() != 1) cv::cvtColor(m, m, cv::COLOR_BGR2GRAY);
  double lo = 0, hi = 0;
  cv::patchNaNs(m, 0);
  cv::minMaxLoc(m, &lo, &hi);
  cv::Mat grey;
  const double span = hi - lo;
  m.convertTo(grey, CV_8U, span > 0 ? 255.0 / span : 0.0, span > 0 ? -lo * 255.0 / span : 0.0);
  cv::resize(grey, grey, size, 0, 0, cv::INTER_NEAREST);
  cv::Mat out;
  cv::applyColorMap(grey, out, cv::COLORMAP_VIRIDIS);
  // The colour bar: row r shows the colour of the value it stands for, max at the top.
  const LegendBar b = legendBar(size);
  const double ts = textScale(size);
  const int pad = 3;
  cv::Rect backing(b.x0 - pad, b.top - pad, b.x1 - b.x0 + 2 * pad, b.bottom - b.top + 1 + 2 * pad);
  backing &= cv::Rect(cv::Point(0, 0), size);
  out(backing).setTo(cv::Scalar(0, 0, 0));
  cv::Mat ramp(b.bottom - b.top + 1, 1, CV_8U);
  for (int r = 0; r < ramp.rows; ++r)
    ramp.at<unsigned char>(r) =
        static_cast<unsigned char>(std::lround(255.0 * (ramp.rows - 1 - r) / std::max(1, ramp.rows - 1)));
  cv::Mat ramp_colour;
  cv::applyColorMap(ramp, ramp_colour, cv::COLORMAP_VIRIDIS);
  cv::Mat wide_ramp;
  cv::repeat(ramp_colour, 1, b.x1 - b.x0, wide_ramp);
  wide_ramp.copyTo(out(cv::Rect(b.x0, b.top, b.x1 - b.x0, ramp.rows)));
  // The values, right-aligned against the bar's left side.
  auto valueAt = [&](double v, int baseline) {
    const std::string t = fmtValue(v);
    int base = 0;
    const cv::Size ts_px = cv::getTextSize(t, cv::FONT_HERSHEY_SIMPLEX, 0.8 * ts, 1, &base);
    label(out, t, cv::Point(std::max(0, b.x0 - pad - 4 - ts_px.width), baseline), 0.8 * ts, cv::Scalar(255, 255, 255));
  };
  valueAt(hi, b.top + static_cast<int>(std::lround(12 * ts)));
  valueAt(lo, b.bottom);
  label(out, title, cv::Point(6, 6 + static_cast<int>(std::lround(22 * ts))), 0.9 * ts, cv::Scalar(255, 255, 255));
  return out;
}

std::vector<search::Fixation> fixationsOfView(const std::vector<search::Fixation>& all, int view) {
  std::vector<search::Fixation> out;
  std::copy_if(all.begin(), all.end(), std::back_inserter(out), [&](const auto& f) { return f.view == view; });
  return out;
}

std::vector<attention::Candidate> candidatesOf(const cv::Mat& object_map, cv::Size input_size,
                                               const attention::AttentionParams& params) {
  if (object_map.empty() || !params.validate()) return {};
  attention::ObjectMap om(params);
  cv::Mat m;
  object_map.convertTo(m, CV_32F);
  om.setSaliency(m, input_size);  // already 0..255 with its maximum at 255: scaled as it is
  return om.allCandidates();
}

std::vector<std::pair<std::string, cv::Mat>> snapshotPictures(const search::SearchMachine* machine,
                                                              const attention::AttentionParams& params,
                                                              const cv::Mat& view, const cv::Mat& tele,
                                                              const cv::Mat& fixation_tele) {
  std::vector<std::pair<std::string, cv::Mat>> images;
  const cv::Size size = view.empty() ? cv::Size(640, 480) : view.size();
  cv::Mat om;
  if (machine) {
    if (auto maps = machine->maps(); maps && !maps->saliency.empty())
      images.emplace_back("saliency.png", mapPicture(maps->saliency, size,
                                                     "saliency (view " + std::to_string(machine->view() + 1) + ")"));
    om = machine->objectMap();
    if (!om.empty()) images.emplace_back("object_map.png", mapPicture(om, size, "object map (0..255)"));
  }
  if (!view.empty()) {
    images.emplace_back("wide_left.png", view);
    if (machine) {
      const auto cands = candidatesOf(om, view.size(), params);
      images.emplace_back("wide_overlay.png", wideOverlay(view, om, params.bands, cands,
                                                          fixationsOfView(machine->fixations(), machine->view())));
    }
  }
  if (!tele.empty()) images.emplace_back("telephoto.png", tele);
  const cv::Mat& verified = fixation_tele.empty() ? tele : fixation_tele;
  if (!verified.empty() && machine && !machine->fixations().empty())
    images.emplace_back("telephoto_outline.png", telephotoOutline(verified, machine->fixations().back()));
  return images;
}

}  // namespace saccade::daemon::pictures
