// The operator's pictures (daemon/output/pictures.h): sizes, overlays where the bands, candidates and
// fixations are, plain pixels elsewhere, the outline on the telephoto frame, the maps' legend.
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "output/pictures.h"

namespace saccade::daemon::pictures {
namespace {

const cv::Vec3b kPlain(90, 100, 110);

cv::Mat plainWide() { return cv::Mat(240, 320, CV_8UC3, cv::Scalar(kPlain[0], kPlain[1], kPlain[2])); }

// 40 x 30 object map (8 input pixels per map pixel): a band-1 block and a band-2 block.
cv::Mat objectMap() {
  cv::Mat om = cv::Mat::zeros(30, 40, CV_32F);
  om(cv::Rect(10, 10, 4, 4)).setTo(255);
  om(cv::Rect(28, 6, 4, 4)).setTo(170);
  return om;
}

search::Fixation fixationAt(int number, cv::Point2d px, bool target, bool duplicate = false) {
  search::Fixation f;
  f.number = number;
  f.wide_px = px;
  f.is_target = target;
  f.duplicate = duplicate;
  f.inliers = target ? 40 : 2;
  return f;
}

int diff(const cv::Vec3b& a, const cv::Vec3b& b) {
  return std::abs(a[0] - b[0]) + std::abs(a[1] - b[1]) + std::abs(a[2] - b[2]);
}

TEST(PicturesTest, WideOverlayDrawsBandsCandidatesAndFixationsWhereTheyAre) {
  const cv::Mat wide = plainWide();
  const cv::Mat om = objectMap();
  attention::AttentionParams params;  // bands [200,255] [150,200) [100,150) [50,100)
  const auto cands = candidatesOf(om, wide.size(), params);
  ASSERT_EQ(cands.size(), 2u);
  EXPECT_EQ(cands[0].band, 0);
  EXPECT_EQ(cands[1].band, 1);
  // Fixation 1 on the band-1 block (map 10..13 -> input 80..111), 2 on the band-2 block.
  const std::vector<search::Fixation> fix{fixationAt(1, {96, 96}, true), fixationAt(2, {240, 64}, false)};
  const cv::Mat out = wideOverlay(wide, om, params.bands, cands, fix);
  ASSERT_EQ(out.size(), wide.size());
  ASSERT_EQ(out.type(), CV_8UC3);
  // At the fixations' rings (radius >= 6 px) and centres the picture is not the plain image.
  for (const auto& f : fix) {
    const cv::Point p(static_cast<int>(f.wide_px.x), static_cast<int>(f.wide_px.y));
    EXPECT_GT(diff(out.at<cv::Vec3b>(p), kPlain), 30) << "centre of fixation " << f.number;
    bool ring = false;
    for (int r = 6; r <= 10; ++r) ring = ring || diff(out.at<cv::Vec3b>(p + cv::Point(r, 0)), kPlain) > 60;
    EXPECT_TRUE(ring) << "ring of fixation " << f.number;
  }
  // The target's ring is green, the other's white.
  bool green = false;
  for (int r = 6; r <= 10; ++r) {
    const cv::Vec3b v = out.at<cv::Vec3b>(96, 96 + r);
    green = green || (v[1] > 150 && v[0] < 80 && v[2] < 80);
  }
  EXPECT_TRUE(green);
  // Inside the band-1 block, away from the mark: tinted towards band 1's colour (red).
  const cv::Vec3b in1 = out.at<cv::Vec3b>(108, 84);
  EXPECT_GT(in1[2], kPlain[2] + 30) << in1;
  // The band-2 block is tinted too (orange: more red, less blue).
  const cv::Vec3b in2 = out.at<cv::Vec3b>(76, 228);
  EXPECT_GT(diff(in2, kPlain), 30) << in2;
  // The candidate box's edge is drawn in its band's colour.
  const cv::Rect box = cv::Rect(cands[1].bbox_input);
  EXPECT_GT(diff(out.at<cv::Vec3b>(box.y + box.height / 2, box.x), kPlain), 30);
  // Far from everything (outside bands, boxes, marks and the legend) the image is unchanged.
  EXPECT_EQ(out.at<cv::Vec3b>(220, 300), kPlain);
  EXPECT_EQ(out.at<cv::Vec3b>(200, 40), kPlain);
  // The band legend in the top-left corner shows band 1's swatch.
  EXPECT_GT(diff(out.at<cv::Vec3b>(8, 8), kPlain), 60);
  // The input is untouched; a grey image works too.
  EXPECT_EQ(wide.at<cv::Vec3b>(96, 96), kPlain);
  cv::Mat grey;
  cv::cvtColor(wide, grey, cv::COLOR_BGR2GRAY);
  EXPECT_EQ(wideOverlay(grey, om, params.bands, cands, fix).type(), CV_8UC3);
  // Without a map: the marks only.
  const cv::Mat marks = wideOverlay(wide, cv::Mat(), params.bands, {}, fix);
  EXPECT_EQ(marks.at<cv::Vec3b>(108, 84), kPlain);
  EXPECT_GT(diff(marks.at<cv::Vec3b>(96, 96), kPlain), 30);
  EXPECT_TRUE(wideOverlay(cv::Mat(), om, params.bands, cands, fix).empty());
}

TEST(PicturesTest, TelephotoOutlineIsTheVerdictsQuad) {
  const cv::Mat tele(480, 640, CV_8UC3, cv::Scalar(kPlain[0], kPlain[1], kPlain[2]));
  search::Fixation f = fixationAt(3, {0, 0}, true);
  f.quad = {cv::Point2f(200, 150), cv::Point2f(440, 150), cv::Point2f(440, 330), cv::Point2f(200, 330)};
  const cv::Mat out = telephotoOutline(tele, f);
  ASSERT_EQ(out.size(), tele.size());
  const cv::Vec3b edge = out.at<cv::Vec3b>(150, 320);
  EXPECT_GT(edge[1], 150) << edge;  // green: a target
  EXPECT_LT(edge[2], 80) << edge;
  EXPECT_GT(diff(out.at<cv::Vec3b>(240, 440), kPlain), 60);
  EXPECT_EQ(out.at<cv::Vec3b>(240, 320), kPlain);  // inside the outline: the frame itself
  EXPECT_EQ(out.at<cv::Vec3b>(470, 630), kPlain);
  // A duplicate is outlined in its own colour; a candidate that was not the target has no outline.
  f.duplicate = true;
  EXPECT_NE(telephotoOutline(tele, f).at<cv::Vec3b>(150, 320), edge);
  f.is_target = false;
  EXPECT_EQ(telephotoOutline(tele, f).at<cv::Vec3b>(150, 320), kPlain);
  // The caption is there (top-left) for every verdict.
  const cv::Mat cap = telephotoOutline(tele, f)(cv::Rect(0, 0, 320, 40));
  cv::Mat d;
  cv::absdiff(cap, tele(cv::Rect(0, 0, 320, 40)), d);
  EXPECT_GT(cv::countNonZero(d.reshape(1)), 50);
}

TEST(PicturesTest, MapPictureIsUpscaledWithALegendOfItsRange) {
  // A 40 x 30 ramp from 0 to 3 along x.
  cv::Mat map(30, 40, CV_32F);
  for (int y = 0; y < map.rows; ++y)
    for (int x = 0; x < map.cols; ++x) map.at<float>(y, x) = 3.0f * static_cast<float>(x) / (map.cols - 1);
  const cv::Size size(640, 480);
  const cv::Mat out = mapPicture(map, size, "saliency");
  ASSERT_EQ(out.size(), size);
  ASSERT_EQ(out.type(), CV_8UC3);
  auto colourOf = [](int v) {
    cv::Mat one(1, 1, CV_8U, cv::Scalar(v)), c;
    cv::applyColorMap(one, c, cv::COLORMAP_VIRIDIS);
    return c.at<cv::Vec3b>(0, 0);
  };
  // Nearest upscaling: map pixel (0, y) covers input columns 0..15, all at the minimum's colour.
  EXPECT_EQ(out.at<cv::Vec3b>(300, 2), colourOf(0));
  EXPECT_EQ(out.at<cv::Vec3b>(300, 15), colourOf(0));
  EXPECT_EQ(out.at<cv::Vec3b>(300, 16), out.at<cv::Vec3b>(300, 31));
  // The colour bar: the maximum's colour at its top, the minimum's at its bottom.
  const LegendBar b = legendBar(size);
  ASSERT_GT(b.x1, b.x0);
  ASSERT_GT(b.bottom, b.top);
  EXPECT_EQ(out.at<cv::Vec3b>(b.top, (b.x0 + b.x1) / 2), colourOf(255));
  EXPECT_EQ(out.at<cv::Vec3b>(b.bottom, (b.x0 + b.x1) / 2), colourOf(0));
  EXPECT_NE(colourOf(0), colourOf(255));
  // The values are written beside the bar (text left of it, on the map).
  cv::Mat plain;
  cv::Mat grey;
  cv::Mat scaled;
  map.convertTo(grey, CV_8U, 255.0 / 3.0);
  cv::resize(grey, scaled, size, 0, 0, cv::INTER_NEAREST);
  cv::applyColorMap(scaled, plain, cv::COLORMAP_VIRIDIS);
  cv::Mat d;
  cv::absdiff(out(cv::Rect(b.x0 - 80, b.top, 70, 30)), plain(cv::Rect(b.x0 - 80, b.top, 70, 30)), d);
  EXPECT_GT(cv::countNonZero(d.reshape(1)), 20) << "the maximum's value";
  // A flat map, an 8-bit map and an empty one.
  EXPECT_EQ(mapPicture(cv::Mat(30, 40, CV_32F, cv::Scalar(2)), size, "flat").size(), size);
  EXPECT_EQ(mapPicture(cv::Mat(30, 40, CV_8U, cv::Scalar(7)), size, "u8").size(), size);
  EXPECT_TRUE(mapPicture(cv::Mat(), size, "none").empty());
}

TEST(PicturesTest, SnapshotWithoutASearchHasTheFramesOnly) {
  const cv::Mat wide = plainWide();
  const cv::Mat tele(480, 640, CV_8UC3, cv::Scalar(1, 2, 3));
  const auto pics = snapshotPictures(nullptr, {}, wide, tele);
  ASSERT_EQ(pics.size(), 2u);
  EXPECT_EQ(pics[0].first, "wide_left.png");
  EXPECT_EQ(pics[1].first, "telephoto.png");
  EXPECT_TRUE(snapshotPictures(nullptr, {}, cv::Mat(), cv::Mat()).empty());
  // The fixations of one view.
  std::vector<search::Fixation> all{fixationAt(1, {1, 1}, false), fixationAt(2, {1, 1}, true)};
  all[1].view = 2;
  const auto v2 = fixationsOfView(all, 2);
  ASSERT_EQ(v2.size(), 1u);
  EXPECT_EQ(v2[0].number, 2);
  EXPECT_EQ(std::string(toString(verdictOf(all[0]))), "not");
  all[1].duplicate = true;
  EXPECT_EQ(std::string(toString(verdictOf(all[1]))), "duplicate");
}

}  // namespace
}  // namespace saccade::daemon::pictures
