#include "nbv/render/image_model.hpp"

#include <algorithm>
#include <cmath>

namespace nbv {
namespace {

/// The normalized Gaussian of sigma on -radius .. radius.
std::vector<float> gaussianKernel(double sigma, int radius) {
  std::vector<float> k(2 * radius + 1);
  double sum = 0;
  for (int i = -radius; i <= radius; ++i) sum += std::exp(-0.5 * i * i / (sigma * sigma));
  for (int i = -radius; i <= radius; ++i)
    k[i + radius] = static_cast<float>(std::exp(-0.5 * i * i / (sigma * sigma)) / sum);
  return k;
}

/// One pixel's sampling of the render through the distortion (see WarpTable).
WarpEntry warpEntry(const ImageModel& m, int W, int H, int x, int y) {
  const double inv_f = 1.0 / m.focal_px;
  const double dx = (x + 0.5 - m.cx) * inv_f, dy = (y + 0.5 - m.cy) * inv_f;
  const double s = 1.0 + m.k1 * (dx * dx + dy * dy);
  // The render's continuous position seen at (x, y), in pixel-centre coordinates.
  const double su = m.cx + (x + 0.5 - m.cx) * s - 0.5, sv = m.cy + (y + 0.5 - m.cy) * s - 0.5;
  // Weights in 1/256: round first, so that a weight of 256 moves to the next pixel.
  const double qu = std::round(su * 256.0) / 256.0, qv = std::round(sv * 256.0) / 256.0;
  const double fu = std::floor(qu), fv = std::floor(qv);
  const int x0 = static_cast<int>(fu), y0 = static_cast<int>(fv);
  const int xc = std::clamp(x0, 0, W - 1), yc = std::clamp(y0, 0, H - 1);
  WarpEntry e;
  e.du = static_cast<std::int8_t>(std::clamp(xc - x, -127, 127));
  e.dv = static_cast<std::int8_t>(std::clamp(yc - y, -127, 127));
  // A neighbour outside the image: weight 0, the border pixel stands for it.
  if (x0 >= 0 && x0 + 1 <= W - 1) e.au = static_cast<std::uint8_t>(std::lround((qu - fu) * 256.0));
  if (y0 >= 0 && y0 + 1 <= H - 1) e.av = static_cast<std::uint8_t>(std::lround((qv - fv) * 256.0));
  return e;
}

/// The render at pixel (x, y)'s sampling e: bilinear in 1/256, exact in integers.
inline float sample(const std::uint8_t* base, std::ptrdiff_t step, int x, int y, WarpEntry e) {
  const std::uint8_t* p = base + (y + e.dv) * step + (x + e.du);
  const std::ptrdiff_t right = e.au ? 1 : 0, down = e.av ? step : 0;
  const int au = e.au, av = e.av;
  const int top = (256 - au) * p[0] + au * p[right];
  const int bot = (256 - au) * p[down] + au * p[down + right];
  return static_cast<float>((256 - av) * top + av * bot) * (1.0f / 65536.0f);
}

/// At least n elements (never shrinks: the memory stays for the next frame).
void grow(std::vector<float>* v, std::size_t n) {
  if (v->size() < n) v->resize(n);
}

int blurRadius(double sigma) {
  return sigma > 0.0 ? static_cast<int>(std::ceil(3.0 * sigma)) : 0;
}

/// One output rectangle: warp (when k1 != 0) on r grown by the blur radius, separable blur with
/// edge replication at the image's borders, then exposure, noise and rounding. Every pixel is the
/// same sequence of float operations whatever rectangle holds it.
void applyRect(const ImageModel& m, std::uint64_t frame, const cv::Mat& render, const cv::Rect& r,
               cv::Mat* out) {
  const int W = render.cols, H = render.rows;
  const int R = blurRadius(m.sensor.defocus_sigma_px);
  // Columns and rows of the warp: r grown by R (clipped); the horizontal pass reads R more
  // columns on each side, replicated at the image's border.
  const int gx0 = std::max(0, r.x - R), gx1 = std::min(W, r.x + r.width + R);
  const int gy0 = std::max(0, r.y - R), gy1 = std::min(H, r.y + r.height + R);
  const int gw = gx1 - gx0;
  // warped: (gy1 - gy0) rows of R + (r.x - gx0)... stored with R pad columns on each side of
  // the grown columns, so the horizontal pass needs no clamp.
  const int pad_left = R - (r.x - gx0), pad_right = R - (gx1 - (r.x + r.width));
  const int pw = pad_left + gw + pad_right;  // = r.width + 2 R
  // Scratch kept per thread: fresh large buffers cost page faults every frame (measured 3 ms per
  // 1024x768 buffer here, more than the arithmetic).
  thread_local std::vector<float> warped, horizontal, blurred;
  grow(&warped, static_cast<std::size_t>(gy1 - gy0) * pw);
  const WarpTable* table =
      m.warp && m.warp->width == W && m.warp->height == H ? m.warp.get() : nullptr;
  const std::uint8_t* base = render.ptr<std::uint8_t>(0);
  const auto step = static_cast<std::ptrdiff_t>(render.step[0]);
  for (int y = gy0; y < gy1; ++y) {
    float* dst = warped.data() + static_cast<std::size_t>(y - gy0) * pw + pad_left;
    if (m.k1 == 0.0) {
      const std::uint8_t* row = render.ptr<std::uint8_t>(y);
      for (int x = gx0; x < gx1; ++x) dst[x - gx0] = row[x];
    } else if (table) {
      const WarpEntry* __restrict row = table->entries.data() + static_cast<std::size_t>(y) * W;
      for (int x = gx0; x < gx1; ++x) dst[x - gx0] = sample(base, step, x, y, row[x]);
    } else {
      for (int x = gx0; x < gx1; ++x)
        dst[x - gx0] = sample(base, step, x, y, warpEntry(m, W, H, x, y));
    }
    for (int i = 1; i <= pad_left; ++i) dst[-i] = dst[0];  // the image's left border
    for (int i = 0; i < pad_right; ++i) dst[gw + i] = dst[gw - 1];
  }
  // Blur: the rows gy0..gy1 over r's columns, then r's rows (rows beyond the image replicated).
  grow(&blurred, static_cast<std::size_t>(r.width) * r.height);
  if (R == 0) {
    for (int y = 0; y < r.height; ++y)
      std::copy_n(warped.data() + static_cast<std::size_t>(r.y - gy0 + y) * pw, r.width,
                  blurred.data() + static_cast<std::size_t>(y) * r.width);
  } else {
    const std::vector<float> k = gaussianKernel(m.sensor.defocus_sigma_px, R);
    grow(&horizontal, static_cast<std::size_t>(gy1 - gy0) * r.width);
    for (int y = 0; y < gy1 - gy0; ++y) {
      const float* __restrict src = warped.data() + static_cast<std::size_t>(y) * pw;
      float* __restrict dst = horizontal.data() + static_cast<std::size_t>(y) * r.width;
      for (int x = 0; x < r.width; ++x) dst[x] = k[0] * src[x];
      for (int i = 1; i <= 2 * R; ++i) {
        const float ki = k[i];
        for (int x = 0; x < r.width; ++x) dst[x] += ki * src[x + i];
      }
    }
    for (int y = r.y; y < r.y + r.height; ++y) {
      float* __restrict dst = blurred.data() + static_cast<std::size_t>(y - r.y) * r.width;
      for (int i = -R; i <= R; ++i) {
        const int ys = std::clamp(y + i, 0, H - 1);
        const float* __restrict src =
            horizontal.data() + static_cast<std::size_t>(ys - gy0) * r.width;
        const float ki = k[i + R];
        if (i == -R)
          for (int x = 0; x < r.width; ++x) dst[x] = ki * src[x];
        else
          for (int x = 0; x < r.width; ++x) dst[x] += ki * src[x];
      }
    }
  }
  // Exposure, shot and read noise, 8 bits (round half up: the values are clipped at 0 first).
  const auto g = static_cast<float>(m.sensor.exposure_gain);
  const auto shot = static_cast<float>(m.sensor.shot_noise_dn2_per_dn);
  const auto read2 = static_cast<float>(m.sensor.read_noise_sd_dn * m.sensor.read_noise_sd_dn);
  const bool noisy = shot > 0.0f || read2 > 0.0f;
  const float* quantiles = normalQuantiles();
  const int width = r.width;
  thread_local std::vector<float> noise;
  grow(&noise, static_cast<std::size_t>(r.width));
  float* __restrict n = noise.data();
  if (!noisy) std::fill_n(n, r.width, 0.0f);
  for (int y = r.y; y < r.y + r.height; ++y) {
    const float* __restrict src = blurred.data() + static_cast<std::size_t>(y - r.y) * r.width;
    std::uint8_t* __restrict dst = out->ptr<std::uint8_t>(y) + r.x;
    if (noisy) {
      // The noise of the row's pixels: sd sqrt(shot v + read^2) times pixelNormal(key, X), one
      // hash per group of four.
      const std::uint64_t key = noiseRowKey(m.seed, frame, m.eye, y);
      const int X0 = r.x, X1 = r.x + r.width;
      for (int gx = X0 >> 2; 4 * gx < X1; ++gx) {
        const std::uint64_t h = pixelHash(key, gx);
        for (int lane = 0; lane < 4; ++lane) {
          const int X = 4 * gx + lane;
          if (X < X0 || X >= X1) continue;
          float v = g * src[X - X0];
          v = v > 0.0f ? v : 0.0f;
          n[X - X0] = std::sqrt(shot * v + read2) * quantiles[(h >> (16 * lane)) & 0xFFFF];
        }
      }
    }
    // Exposure, noise, 8 bits, rounding half up and clipping in integers (g src >= 0: the render
    // and the blur's weights are): a loop the compiler vectorizes.
    for (int x = 0; x < width; ++x) {
      const int i = static_cast<int>(g * src[x] + n[x] + 0.5f);
      dst[x] = static_cast<std::uint8_t>(std::min(std::max(i, 0), 255));
    }
  }
}

}  // namespace

bool ImageModel::isIdentity() const {
  return sensor.exposure_gain == 1.0 && sensor.shot_noise_dn2_per_dn == 0.0 &&
         sensor.read_noise_sd_dn == 0.0 && sensor.defocus_sigma_px == 0.0 && k1 == 0.0;
}

void ImageModel::prepare(int width, int height) {
  warp.reset();
  if (k1 == 0.0) return;
  auto t = std::make_shared<WarpTable>();
  t->width = width;
  t->height = height;
  const std::size_t n = static_cast<std::size_t>(width) * height;
  t->entries.resize(n);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      t->entries[static_cast<std::size_t>(y) * width + x] = warpEntry(*this, width, height, x, y);
  warp = std::move(t);
}

int ImageModel::margin(int width, int height) const {
  StereoRig rig;
  rig.image_width = width;
  rig.image_height = height;
  rig.focal_px = focal_px;
  rig.cx = cx;
  rig.cy = cy;
  // |s - 1| |u - c| is largest at the farthest corner; the sampling point moves at most that far.
  const double shift = std::abs(cornerDisplacementPx(rig, k1));
  return blurRadius(sensor.defocus_sigma_px) + static_cast<int>(std::ceil(shift)) + 2;
}

ImageModel imageModelOf(const World& world, const WorldRealization& r, Eye eye) {
  ImageModel m;
  m.sensor = world.sensor;
  m.k1 = r.rig.k1;
  m.focal_px = r.truth.focal_px;
  m.cx = r.truth.cx;
  m.cy = r.truth.cy;
  m.seed = r.noise_seed;
  m.eye = eye == Eye::Left ? 0 : 1;
  m.prepare(r.truth.image_width, r.truth.image_height);
  return m;
}

void applyImageModel(const ImageModel& model, std::uint64_t frame, const cv::Mat& render,
                     const std::vector<cv::Rect>& rois, cv::Mat* out) {
  out->create(render.size(), CV_8UC1);
  const cv::Rect image(0, 0, render.cols, render.rows);
  if (rois.empty()) {
    applyRect(model, frame, render, image, out);
    return;
  }
  out->setTo(0);
  for (const cv::Rect& roi : rois) {
    const cv::Rect c = roi & image;
    if (!c.empty()) applyRect(model, frame, render, c, out);
  }
}

}  // namespace nbv
