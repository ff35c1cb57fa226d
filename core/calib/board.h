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

// findBoard for large images (a telephoto frame): looks at a copy scaled down to about
// work_width pixels across, then refines the corners at full resolution (cornerSubPix with a
// window of a quarter of the corner spacing). Images no wider than work_width go to findBoard.
std::optional<std::vector<cv::Point2f>> findBoardLarge(const cv::Mat& image, const BoardSpec& board,
                                                       int work_width = 640);

// True when the corners form a plausible grid: no two neighbours (along a row or a column) closer
// than a third of the median neighbour distance. A detector's refinement on squares smaller than
// its window can pull corners onto each other; such a result is useless for calibration.
bool regularGrid(const std::vector<cv::Point2f>& corners, const BoardSpec& board);

// Makes the right view's corner order agree with the left's: a detector may start a symmetric-
// looking board at the opposite corner. Reverses right when its first-to-last corner direction
// points against left's.
void alignCornerOrder(const std::vector<cv::Point2f>& left, std::vector<cv::Point2f>& right);

// Puts corners into the board's own order (boardPoints(): the square between corners 0, 1,
// inner.width and inner.width + 1 is black, as BoardRenderer and saccade-calib board draw it),
// reversing them when the detector started at the opposite corner and flipping the rows when it
// listed them bottom to top. Needs inner.width +
// inner.height odd (9x6, 6x5: the board is not symmetric under a half turn). False when the
// squares' colours do not tell (too dark, too small).
bool orientToBoard(const cv::Mat& image, const BoardSpec& board, std::vector<cv::Point2f>& corners);

// The printable board: inner.width x inner.height inner corners, square_px pixels a square, one
// white square of margin. CV_8UC1.
cv::Mat drawBoard(const BoardSpec& board, int square_px);

}  // namespace saccade::calib
