// Chessboard targets: the board's geometry and finding its inner corners in an image.
// Pure functions; reentrant.
#pragma once

#include <optional>
#include <vector>

#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>

namespace saccade::calib {

struct BoardSpec {
  cv::Size inner{9, 6};  // inner corners per row and per column
  double square = 1.0;   // side of one square, in the unit the extrinsics come out in (metres)
};

// The inner corners in the board's frame (z = 0), row by row, as the detectors order them.
std::vector<cv::Point3f> boardPoints(const BoardSpec& board);

enum class Detector {
  Classic,  // cv::findChessboardCorners (adaptive threshold, normalised) + cornerSubPix 11x11
  Sector,   // cv::findChessboardCornersSB (accurate mode), Classic when it finds nothing
};

// All inner corners of the board in a grey or BGR image, or nothing when the board is not (fully)
// visible.
std::optional<std::vector<cv::Point2f>> findBoard(const cv::Mat& image, const BoardSpec& board,
                                                  Detector detector = Detector::Sector);

// Makes the right view's corner order agree with the left's: a detector may start a symmetric-
// looking board at the opposite corner. Reverses right when its first-to-last corner direction
// points against left's.
void alignCornerOrder(const std::vector<cv::Point2f>& left, std::vector<cv::Point2f>& right);

}  // namespace saccade::calib
