// Itti-Koch saliency: see docs/model.md ("Saliency") for the equations and the choices made here.
#include "saliency/saliency.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace saccade::saliency {

namespace {

constexpr int kTopLevel = 8;    // nine scales, 0..8
constexpr int kFirstLevel = 2;  // the finest level any centre-surround pair reads (c = 2)
constexpr int kLevels = kTopLevel - kFirstLevel + 1;

cv::Size halve(cv::Size s) { return {std::max(1, (s.width + 1) / 2), std::max(1, (s.height + 1) / 2)}; }

cv::Size levelSize(cv::Size input, int level) {
  cv::Size s = input;
  for (int l = 0; l < level; ++l) s = halve(s);
  return s;
}

// 1-D kernels whose outer products build the four Gabor filters (see model.md): the Gaussian g,
// the zero-mean cosine-Gaussian c and the sine-Gaussian s along one axis. For 0 and 90 degrees the
// filter is c (x) g; for 45 and 135 degrees cos(a +- b) = cos a cos b -+ sin a sin b gives
// c (x) c -+ s (x) s, so every orientation costs two 1-D passes per term.
struct GaborKernels {
  cv::Mat g, c, s, c_diag, s_diag;
};

GaborKernels makeGabor(const SaliencyParams& p) {
  const int n = std::max(3, p.gabor_size | 1);
  const int r = n / 2;
  GaborKernels k;
  k.g.create(n, 1, CV_32F);
  k.c.create(n, 1, CV_32F);
  k.s.create(n, 1, CV_32F);
  k.c_diag.create(n, 1, CV_32F);
  k.s_diag.create(n, 1, CV_32F);
  const double omega = 2.0 * CV_PI / p.gabor_wavelength;
  const double omega_diag = omega / std::sqrt(2.0);  // the carrier's projection on each axis at 45 deg
  auto fill = [&](cv::Mat& m, double w, bool cosine) {
    double mean = 0.0;
    for (int i = -r; i <= r; ++i) {
      const double env = std::exp(-(i * i) / (2.0 * p.gabor_sigma * p.gabor_sigma));
      const double v = env * (w == 0.0 ? 1.0 : cosine ? std::cos(w * i) : std::sin(w * i));
      m.at<float>(i + r) = static_cast<float>(v);
      mean += v;
    }
    return mean / n;
  };
  const double gsum = fill(k.g, 0.0, true) * n;
  k.g /= gsum;  // the Gaussian along the bar keeps the response in intensity units
  auto zeroMean = [&](cv::Mat& m, double w) {
    const double mean = fill(m, w, true);
    // Remove the DC only where the envelope lives, so that a flat image gives exactly zero.
    cv::Mat env = k.g * gsum;
    const double envsum = cv::sum(env)[0];
    m -= env * (mean * n / envsum);
  };
  zeroMean(k.c, omega);
  zeroMean(k.c_diag, omega_diag);
  fill(k.s, omega, false);
  fill(k.s_diag, omega_diag, false);
  return k;
}

// Mirror an index into [0, n) (OpenCV's BORDER_REFLECT: the edge pixel repeats).
inline int reflect(int i, int n) {
  if (n == 1) return 0;
  while (i < 0 || i >= n) i = i < 0 ? -i - 1 : 2 * n - i - 1;
  return i;
}

// Four horizontal passes at once over the same padded row (the four 1-D kernels share the row's
// loads): out[j](x, y) = sum_i k_j[i] src(x + i - r, y), reflected borders. The inner loops have no
// branches and vectorise. All kernels have the same length.
void filterRows4(const cv::Mat& src, const std::array<const cv::Mat*, 4>& kernels, std::array<cv::Mat*, 4> out,
                 std::vector<float>& row) {
  const int w = src.cols, n = kernels[0]->rows, r = n / 2;
  row.resize(static_cast<std::size_t>(w + 2 * r));
  for (int y = 0; y < src.rows; ++y) {
    const float* s = src.ptr<float>(y);
    for (int x = -r; x < w + r; ++x) row[static_cast<std::size_t>(x + r)] = s[reflect(x, w)];
    const float* pr = row.data();
    for (int j = 0; j < 4; ++j) {
      const float* kv = kernels[static_cast<std::size_t>(j)]->ptr<float>();
      float* __restrict d = out[static_cast<std::size_t>(j)]->ptr<float>(y);
      for (int x = 0; x < w; ++x) d[x] = kv[0] * pr[x];
      for (int i = 1; i < n; ++i) {
        const float ki = kv[i];
        const float* __restrict pi = pr + i;
        for (int x = 0; x < w; ++x) d[x] += ki * pi[x];
      }
    }
  }
}

// dst(x, y) = sum_i k_i src(x, y + i - r): one vertical pass, reflected borders.
void filterCols(const cv::Mat& src, const cv::Mat& kernel, cv::Mat& dst) {
  const int w = src.cols, h = src.rows, n = kernel.rows, r = n / 2;
  const float* kv = kernel.ptr<float>();
  for (int y = 0; y < h; ++y) {
    float* __restrict d = dst.ptr<float>(y);
    const float* __restrict s0 = src.ptr<float>(reflect(y - r, h));
    for (int x = 0; x < w; ++x) d[x] = kv[0] * s0[x];
    for (int i = 1; i < n; ++i) {
      const float ki = kv[i];
      const float* __restrict si = src.ptr<float>(reflect(y + i - r, h));
      for (int x = 0; x < w; ++x) d[x] += ki * si[x];
    }
  }
}

// Pyramids, index 0 is level 2. Seven features: I, RG, BY, O0, O45, O90, O135.
using Pyramids = std::array<std::array<cv::Mat, kLevels>, kNumFeatures>;
// Gabor intermediates, one set per level so that no buffer changes size between frames.
using GaborTemps = std::array<std::array<cv::Mat, 6>, kLevels>;

// Intensity and colour opponency at level 2 (Itti et al. 1998): I = (r+g+b)/3; r, g, b
// normalised by I where I exceeds a tenth of its maximum; broadly tuned R, G, B, Y.
void colourOpponency(const cv::Mat& level2_bgr, cv::Mat& I, cv::Mat& RG, cv::Mat& BY) {
  const cv::Size l2 = level2_bgr.size();
  I.create(l2, CV_32F);
  RG.create(l2, CV_32F);
  BY.create(l2, CV_32F);
  float imax = 0.f;
  for (int y = 0; y < l2.height; ++y) {
    const auto* p = level2_bgr.ptr<cv::Vec3b>(y);
    float* pi = I.ptr<float>(y);
    for (int x = 0; x < l2.width; ++x) {
      pi[x] = (static_cast<float>(p[x][0]) + p[x][1] + p[x][2]) * (1.f / 3.f);
      imax = std::max(imax, pi[x]);
    }
  }
  const float ithresh = std::max(imax * 0.1f, 1.f);
  for (int y = 0; y < l2.height; ++y) {
    const auto* p = level2_bgr.ptr<cv::Vec3b>(y);
    const float* pi = I.ptr<float>(y);
    float* prg = RG.ptr<float>(y);
    float* pby = BY.ptr<float>(y);
    for (int x = 0; x < l2.width; ++x) {
      if (pi[x] < ithresh) {
        prg[x] = 0.f;
        pby[x] = 0.f;
        continue;
      }
      // Scaled to intensity units (x 255 / 3I) so that RG and BY span roughly 0..255 like I.
      const float k = 85.f / pi[x];
      const float b = p[x][0] * k, g = p[x][1] * k, r = p[x][2] * k;
      const float R = std::max(0.f, r - 0.5f * (g + b));
      const float G = std::max(0.f, g - 0.5f * (r + b));
      const float B = std::max(0.f, b - 0.5f * (r + g));
      const float Y = std::max(0.f, 0.5f * (r + g) - 0.5f * std::abs(r - g) - b);
      prg[x] = R - G;
      pby[x] = B - Y;
    }
  }
}

// Gaussian pyramids of I, RG, BY, levels 2..8.
void gaussianPyramids(Pyramids& pyr) {
  for (int f = 0; f < 3; ++f) {
    for (int l = 1; l < kLevels; ++l) {
      const cv::Size sz = halve(pyr[f][l - 1].size());
      cv::pyrDown(pyr[f][l - 1], pyr[f][l], sz, cv::BORDER_REFLECT);
    }
  }
}

// Orientation pyramids: the magnitude of the even Gabor response on each intensity level,
// as four horizontal and four vertical 1-D passes (see makeGabor()).
void orientationPyramids(Pyramids& pyr, GaborTemps& gtmp, const GaborKernels& k, std::vector<float>& row) {
  for (int l = 0; l < kLevels; ++l) {
    const cv::Mat& src = pyr[0][l];
    const cv::Size sz = src.size();
    auto& t = gtmp[static_cast<std::size_t>(l)];
    for (auto& m : t) m.create(sz, CV_32F);
    for (int f = 3; f < 7; ++f) pyr[f][l].create(sz, CV_32F);
    filterRows4(src, {&k.g, &k.c, &k.c_diag, &k.s_diag}, {&t[0], &t[1], &t[2], &t[3]}, row);
    // O_theta prefers bars and edges at theta from the horizontal: for 0 degrees the carrier
    // runs along y (g along x, c along y), for 90 degrees along x.
    filterCols(t[0], k.c, pyr[3][l]);
    filterCols(t[1], k.g, pyr[5][l]);
    filterCols(t[2], k.c_diag, t[4]);
    filterCols(t[3], k.s_diag, t[5]);
    const int n = sz.area();
    const float* a = t[4].ptr<float>();
    const float* b = t[5].ptr<float>();
    float* p0 = pyr[3][l].ptr<float>();
    float* p45 = pyr[4][l].ptr<float>();
    float* p90 = pyr[5][l].ptr<float>();
    float* p135 = pyr[6][l].ptr<float>();
    for (int i = 0; i < n; ++i) {
      p0[i] = std::abs(p0[i]);
      p90[i] = std::abs(p90[i]);
      // Image y grows downwards: a bar rising to the right (45 degrees) lies along x + y = const,
      // so its carrier is cos(w'(x + y)) = c(x)c(y) - s(x)s(y); 135 degrees takes the plus sign.
      p45[i] = std::abs(a[i] - b[i]);
      p135[i] = std::abs(a[i] + b[i]);
    }
  }
}

}  // namespace

std::string toString(SaliencyError e) {
  switch (e) {
    case SaliencyError::Empty:
      return "saliency: input image is empty";
    case SaliencyError::WrongType:
      return "saliency: input must be 8-bit 3-channel BGR (CV_8UC3)";
    case SaliencyError::TooSmall:
      return "saliency: input is smaller than " + std::to_string(kMinInputWidth) + "x" +
             std::to_string(kMinInputHeight);
  }
  return "saliency: unknown error";
}

struct SaliencyEngine::Scratch {
  GaborKernels gabor;
  cv::Size input_size;
  cv::Mat level1_bgr, level2_bgr;
  Pyramids pyr;  // index 0 is level 2
  GaborTemps gtmp;
  std::vector<float> row;
  // One pair per centre level, so that no buffer changes size (and is reallocated) in the loop.
  std::array<cv::Mat, 3> up, diff;
};

SaliencyEngine::SaliencyEngine(SaliencyParams params) : params_(params), scratch_(new Scratch) {
  params_.output_level = std::clamp(params_.output_level, kFirstLevel, kTopLevel);
  scratch_->gabor = makeGabor(params_);
}

SaliencyEngine::~SaliencyEngine() { delete scratch_; }

Result<SaliencyMaps, SaliencyError> SaliencyEngine::compute(const cv::Mat& bgr, const Weights& weights) {
  SaliencyMaps maps;
  SaliencyError err{};
  if (!compute(bgr, weights, maps, &err)) return Result<SaliencyMaps, SaliencyError>::failure(err);
  return maps;
}

bool SaliencyEngine::compute(const cv::Mat& bgr, const Weights& weights, SaliencyMaps& out, SaliencyError* err) {
  auto fail = [&](SaliencyError e) {
    if (err) *err = e;
    return false;
  };
  if (bgr.empty()) return fail(SaliencyError::Empty);
  if (bgr.type() != CV_8UC3) return fail(SaliencyError::WrongType);
  if (bgr.cols < kMinInputWidth || bgr.rows < kMinInputHeight) return fail(SaliencyError::TooSmall);

  Scratch& s = *scratch_;
  s.input_size = bgr.size();
  const cv::Size l2 = levelSize(bgr.size(), kFirstLevel);
  // Levels 0 and 1 feed no centre-surround pair: two 2x2 area reductions stand in for the two
  // Gaussian reductions there (model.md, "Pyramid"); OpenCV's 2x area path is SIMD, a direct 4x
  // area resize is three times slower.
  cv::resize(bgr, s.level1_bgr, levelSize(bgr.size(), 1), 0, 0, cv::INTER_AREA);
  cv::resize(s.level1_bgr, s.level2_bgr, l2, 0, 0, cv::INTER_AREA);

  // Intensity and colour opponency at level 2, their Gaussian pyramids (levels 2..8), and the
  // orientation pyramids from the intensity levels.
  colourOpponency(s.level2_bgr, s.pyr[0][0], s.pyr[1][0], s.pyr[2][0]);
  gaussianPyramids(s.pyr);
  orientationPyramids(s.pyr, s.gtmp, s.gabor, s.row);

  // Centre-surround differences at the centre level, brought to the output level, then N(.).
  const int ol = params_.output_level;
  const cv::Size osize = levelSize(bgr.size(), ol);
  out.input_size = bgr.size();
  out.output_level = ol;
  for (int f = 0; f < kNumFeatures; ++f) {
    for (int ks = 0; ks < kScalesPerFeature; ++ks) {
      const int c = centreLevel(ks) - kFirstLevel;
      const int sl = surroundLevel(ks) - kFirstLevel;
      const cv::Mat& centre = s.pyr[f][c];
      cv::Mat& up = s.up[static_cast<std::size_t>(c)];
      cv::Mat& diff = s.diff[static_cast<std::size_t>(c)];
      cv::resize(s.pyr[f][sl], up, centre.size(), 0, 0, cv::INTER_LINEAR);
      cv::Mat& fm = out.feature[static_cast<std::size_t>(f * kScalesPerFeature + ks)];
      cv::absdiff(centre, up, diff);
      if (diff.size() == osize) {
        diff.copyTo(fm);
      } else {
        cv::resize(diff, fm, osize, 0, 0, centre.cols > osize.width ? cv::INTER_AREA : cv::INTER_LINEAR);
      }
      normalise(fm);
    }
  }
  out.joint_orientation = params_.joint_orientation;
  recombine(out, weights);
  return true;
}

void normalise(cv::Mat& map) {
  CV_Assert(map.type() == CV_32F && map.isContinuous());
  float* p = map.ptr<float>();
  const int w = map.cols, h = map.rows, n = w * h;
  float mn = p[0], mx = p[0];
  for (int i = 1; i < n; ++i) {
    mn = std::min(mn, p[i]);
    mx = std::max(mx, p[i]);
  }
  const float range = mx - mn;
  if (!(range > 1e-6f * std::max(1.f, std::abs(mx)))) {  // flat (or NaN): carries no information
    std::fill(p, p + n, 0.f);
    return;
  }
  // Local maxima, found on the raw values: at least every 8-neighbour (a 3x3 dilation built from
  // running row maxima, which vectorises), and above 5% of the range so that noise in flat
  // regions does not count. The global maximum is taken out once (Itti's "other" maxima).
  thread_local std::vector<float> rowmax;
  rowmax.resize(static_cast<std::size_t>(3 * w));
  auto rowMax = [&](int y, float* dst) {
    const float* r = p + y * w;
    if (w == 1) {
      dst[0] = r[0];
      return;
    }
    dst[0] = std::max(r[0], r[1]);
    for (int x = 1; x < w - 1; ++x) dst[x] = std::max(std::max(r[x - 1], r[x]), r[x + 1]);
    dst[w - 1] = std::max(r[w - 2], r[w - 1]);
  };
  const float floor = mn + 0.05f * range;
  double sum = 0.0;
  int count = 0;
  float* prev = rowmax.data();
  float* cur = prev + w;
  float* next = cur + w;
  rowMax(0, cur);
  for (int y = 0; y < h; ++y) {
    if (y + 1 < h) rowMax(y + 1, next);
    const float* r = p + y * w;
    const float* up = y > 0 ? prev : cur;
    const float* dn = y + 1 < h ? next : cur;
    for (int x = 0; x < w; ++x) {
      const float v = r[x];
      const float dil = std::max(std::max(up[x], cur[x]), dn[x]);
      if (v >= dil && v > floor) {
        sum += v;
        ++count;
      }
    }
    std::swap(prev, cur);
    std::swap(cur, next);
  }
  // In normalised units: m = (mean of the other maxima - mn) / range.
  double mean_others = 0.0;
  if (count > 1) mean_others = ((sum - mx) / (count - 1) - mn) / range;
  const double f = (1.0 - mean_others) * (1.0 - mean_others);
  const auto scale = static_cast<float>(f / range);
  for (int i = 0; i < n; ++i) p[i] = (p[i] - mn) * scale;
}

namespace {
// dst = sum_i w_i * maps[first + i], i in [0, count)
void weightedSum(const SaliencyMaps& maps, int first_fm, int count, const Weights& w, cv::Mat& dst) {
  const cv::Size sz = maps.feature[static_cast<std::size_t>(first_fm)].size();
  dst.create(sz, CV_32F);
  dst.setTo(0);
  float* d = dst.ptr<float>();
  const int n = sz.area();
  for (int m = first_fm; m < first_fm + count; ++m) {
    const auto wi = static_cast<float>(w[fmIndex(m)]);
    if (wi == 0.f) continue;
    const float* s = maps.feature[static_cast<std::size_t>(m)].ptr<float>();
    for (int i = 0; i < n; ++i) d[i] += wi * s[i];
  }
}
}  // namespace

void recombine(SaliencyMaps& maps, const Weights& weights) {
  constexpr int K = kScalesPerFeature;
  // CM-I = N(sum_k w N(I_k)); CM-C = N(sum_k w N(RG_k) + w N(BY_k));
  // CM-O = N(sum_theta N(sum_k w N(O_theta,k))): Itti's orientation CM, with the FM weights inside;
  // with joint_orientation CM-O = N(sum_theta,k w N(O_theta,k)).
  cv::Mat& cmi = maps.conspicuity[0];
  cv::Mat& cmc = maps.conspicuity[1];
  cv::Mat& cmo = maps.conspicuity[2];
  weightedSum(maps, 0, K, weights, cmi);
  normalise(cmi);
  weightedSum(maps, K, 2 * K, weights, cmc);
  normalise(cmc);
  const cv::Size sz = cmi.size();
  const int n = sz.area();
  cmo.create(sz, CV_32F);
  cmo.setTo(0);
  if (maps.joint_orientation) {
    weightedSum(maps, 3 * K, 4 * K, weights, cmo);
  } else {
    thread_local cv::Mat orient;
    for (int t = 0; t < 4; ++t) {
      weightedSum(maps, (3 + t) * K, K, weights, orient);
      normalise(orient);
      const float* s = orient.ptr<float>();
      float* d = cmo.ptr<float>();
      for (int i = 0; i < n; ++i) d[i] += s[i];
    }
  }
  normalise(cmo);
  // Eq. (1): S = (w_CM-I CM-I + w_CM-C CM-C + w_CM-O CM-O) / 3.
  maps.saliency.create(sz, CV_32F);
  float* out = maps.saliency.ptr<float>();
  const auto wi = static_cast<float>(weights.cm(Channel::Intensity) / 3.0);
  const auto wc = static_cast<float>(weights.cm(Channel::Colour) / 3.0);
  const auto wo = static_cast<float>(weights.cm(Channel::Orientation) / 3.0);
  const float* pi = cmi.ptr<float>();
  const float* pc = cmc.ptr<float>();
  const float* po = cmo.ptr<float>();
  for (int i = 0; i < n; ++i) out[i] = wi * pi[i] + wc * pc[i] + wo * po[i];
  maps.weights = weights;
}

}  // namespace saccade::saliency
