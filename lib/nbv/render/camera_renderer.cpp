#include "nbv/render/camera_renderer.hpp"

#include "nbv/detect/tag_family.hpp"

#include <GL/gl.h>
#include <GL/glext.h>
#include <GL/osmesa.h>

#include <array>
#include <cstdint>
#include <cstdlib>
#include <future>
#include <mutex>
#include <opencv2/imgproc.hpp>
#include <random>
#include <vector>

namespace nbv {

std::optional<cv::Point2d> projectTagCentre(const StereoRig& rig, const Pose2& rig_pose,
                                            const Vec2& p_G, Eye eye) {
  const Vec2 p_cam = rig_pose.toCamera(p_G);
  if (!(p_cam.y() > 0.0)) return std::nullopt;
  const StereoColumns c = project(rig, p_cam);
  return cv::Point2d(eye == Eye::Left ? c.u_left : c.u_right, rig.cy);
}

namespace {

// OSMesa context creation and destruction touch process-wide state of Mesa: serialize them.
std::mutex& contextMutex() {
  static std::mutex m;
  return m;
}

/// A mip chain built on the CPU (box filter, cv::INTER_AREA) so that nothing depends on
/// glGenerateMipmap being exported: level k has size max(1, floor(n / 2^k)).
std::vector<cv::Mat> mipChain(const cv::Mat& base) {
  std::vector<cv::Mat> levels{base};
  while (levels.back().cols > 1 || levels.back().rows > 1) {
    const cv::Mat& prev = levels.back();
    cv::Mat next;
    cv::resize(prev, next, cv::Size(std::max(1, prev.cols / 2), std::max(1, prev.rows / 2)), 0, 0,
               cv::INTER_AREA);
    levels.push_back(next);
  }
  return levels;
}

/// min_filter: GL_LINEAR_MIPMAP_LINEAR (trilinear) for the tags, whose edges the detector fits;
/// GL_LINEAR_MIPMAP_NEAREST for the ground, measured ~1 ms per 1024x768 image cheaper on
/// llvmpipe and still free of minification aliasing (a mip level per pixel quad).
GLuint uploadTexture(const cv::Mat& base, bool repeat, GLint min_filter) {
  GLuint tex = 0;
  glGenTextures(1, &tex);
  glBindTexture(GL_TEXTURE_2D, tex);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  const std::vector<cv::Mat> levels = mipChain(base);
  for (std::size_t k = 0; k < levels.size(); ++k) {
    const cv::Mat lvl = levels[k].isContinuous() ? levels[k] : levels[k].clone();
    glTexImage2D(GL_TEXTURE_2D, static_cast<GLint>(k), GL_LUMINANCE, lvl.cols, lvl.rows, 0,
                 GL_LUMINANCE, GL_UNSIGNED_BYTE, lvl.data);
  }
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, static_cast<GLint>(levels.size() - 1));
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, min_filter);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  const GLint wrap = repeat ? GL_REPEAT : GL_CLAMP_TO_EDGE;
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, wrap);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, wrap);
  return tex;
}

/// Procedural ground texture, periodic so that it tiles: two octaves of uniform noise from a
/// 64-bit Mersenne twister seeded with ground_seed (raw engine output, so it is the same on every
/// standard library), blurred with wrap-around borders, mapped to gray levels 60..200.
cv::Mat groundTexture(int seed, int n = 256) {
  std::mt19937_64 gen(static_cast<std::uint64_t>(seed));
  cv::Mat acc = cv::Mat::zeros(n, n, CV_32F);
  const double sigmas[] = {12.0, 3.0};
  const float weights[] = {0.7f, 0.3f};
  for (int o = 0; o < 2; ++o) {
    cv::Mat noise(n, n, CV_32F);
    for (int i = 0; i < n * n; ++i)
      noise.at<float>(i) = static_cast<float>(static_cast<double>(gen() >> 11) * 0x1.0p-53);
    cv::Mat big, blurred;
    const int pad = static_cast<int>(4 * sigmas[o]) + 1;
    cv::copyMakeBorder(noise, big, pad, pad, pad, pad, cv::BORDER_WRAP);
    cv::GaussianBlur(big, blurred, cv::Size(0, 0), sigmas[o]);
    cv::Mat core = blurred(cv::Rect(pad, pad, n, n));
    cv::normalize(core, core, 0.0, 1.0, cv::NORM_MINMAX);
    acc += weights[o] * core;
  }
  cv::Mat out;
  acc.convertTo(out, CV_8U, 140.0, 60.0);
  return out;
}

/// Texels per tag bit: the bitmap (10 x 10 for tag36h11) becomes 640 x 640 texels.
constexpr int kTexelsPerBit = 64;

// Projection. Eye coordinates (x_e right, y_e up, -z_e forward), depth Z = -z_e:
//   u = f x_e / Z + cx,  v = cy - f y_e / Z  (v down, pixel i covers [i, i+1)).
// GL window coordinates put pixel i's centre at i + 0.5 with x_w = (x_ndc + 1) W / 2 and
// y_w = (y_ndc + 1) H / 2 measured from the bottom, so u = x_w and v = H - y_w:
//   x_clip = (2f/W) x_e + (1 - 2cx/W) z_e,  y_clip = (2f/H) y_e + (2cy/H - 1) z_e,
//   w_clip = -z_e; z_clip is the usual perspective depth between near and far.
// Column-major, as glLoadMatrixd takes it.
std::array<double, 16> projectionMatrix(const StereoRig& rig, double W, double H) {
  const double f = rig.focal_px;
  const double n = 0.01, fa = 200.0;
  return {2 * f / W,
          0,
          0,
          0,  // column 0
          0,
          2 * f / H,
          0,
          0,  // column 1
          1 - 2 * rig.cx / W,
          2 * rig.cy / H - 1,
          -(fa + n) / (fa - n),
          -1,
          0,
          0,
          -2 * fa * n / (fa - n),
          0};
}

// View: eye position r + R (+-b/2, 0) at height h; axes in world (x east, y north, z up):
//   x_e = camera x = (sin th, -cos th, 0), y_e = up, z_e = -(cos th, sin th, 0).
// Column-major; eye_G receives the eye's ground position.
std::array<double, 16> viewMatrix(const StereoRig& rig, const Pose2& rig_pose, Eye eye, double h,
                                  Vec2* eye_G) {
  const double th = rig_pose.theta, s = std::sin(th), c = std::cos(th);
  *eye_G = rig_pose.toGlobal(Vec2(eyeOffset(rig, eye), 0.0));
  const double ex = eye_G->x(), ey = eye_G->y(), ez = h;
  const double xr[3] = {s, -c, 0}, yu[3] = {0, 0, 1}, zb[3] = {-c, -s, 0};
  auto dot = [&](const double* a) { return a[0] * ex + a[1] * ey + a[2] * ez; };
  return {xr[0], yu[0], zb[0], 0, xr[1],    yu[1],    zb[1],    0,
          xr[2], yu[2], zb[2], 0, -dot(xr), -dot(yu), -dot(zb), 1};
}

// An eye turned by pitch about its x axis and yaw about its y axis: eye coordinates
// p' = Rx Ry p with, for a point at depth Z = -z_e,
//   Ry: x' = cos(yaw) x - sin(yaw) z_e   (u grows by about f yaw),
//   Rx: y' = cos(pitch) y + sin(pitch) z_e (v grows by about f pitch).
std::array<double, 16> rotateEye(const std::array<double, 16>& V, double pitch, double yaw) {
  const double cp = std::cos(pitch), sp = std::sin(pitch), cy = std::cos(yaw), sy = std::sin(yaw);
  const double Ry[3][3] = {{cy, 0, -sy}, {0, 1, 0}, {sy, 0, cy}};
  const double Rx[3][3] = {{1, 0, 0}, {0, cp, sp}, {0, -sp, cp}};
  double R[3][3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      R[i][j] = 0;
      for (int k = 0; k < 3; ++k) R[i][j] += Rx[i][k] * Ry[k][j];
    }
  std::array<double, 16> out = V;  // column-major: element (row i, column j) at 4 j + i
  for (int j = 0; j < 4; ++j)
    for (int i = 0; i < 3; ++i) {
      double v = 0;
      for (int k = 0; k < 3; ++k) v += R[i][k] * V[4 * j + k];
      out[4 * j + i] = v;
    }
  return out;
}

// Ground plane z = 0, 60 m square around the eye at (ex, ey), texture period 2 m.
void drawGround(GLuint texture, double ex, double ey) {
  glDisable(GL_CULL_FACE);
  glBindTexture(GL_TEXTURE_2D, texture);
  const double half = 30.0, period = 2.0;
  const double gx0 = ex - half, gx1 = ex + half, gy0 = ey - half, gy1 = ey + half;
  glBegin(GL_QUADS);
  glTexCoord2d(gx0 / period, gy0 / period);
  glVertex3d(gx0, gy0, 0);
  glTexCoord2d(gx1 / period, gy0 / period);
  glVertex3d(gx1, gy0, 0);
  glTexCoord2d(gx1 / period, gy1 / period);
  glVertex3d(gx1, gy1, 0);
  glTexCoord2d(gx0 / period, gy1 / period);
  glVertex3d(gx0, gy1, 0);
  glEnd();
}

// A tag: a vertical square centred at height h. Seen from the front (outward normal
// n = (cos yaw, sin yaw)), the bitmap's columns run to the viewer's right,
// right = (-sin yaw, cos yaw, 0), and its rows run down. Front faces are counter-clockwise;
// the back face is a plain gray square 1 mm behind, so a tag seen from behind shows no code.
void drawTag(const SceneTag& t, GLuint texture, double h) {
  const double hs = 0.5 * t.size_m;
  const double rx = -std::sin(t.yaw) * hs, ry = std::cos(t.yaw) * hs;
  const double px = t.position.x(), py = t.position.y();
  glEnable(GL_TEXTURE_2D);
  glBindTexture(GL_TEXTURE_2D, texture);
  glBegin(GL_QUADS);
  glTexCoord2d(0, 0);
  glVertex3d(px - rx, py - ry, h + hs);  // top left
  glTexCoord2d(0, 1);
  glVertex3d(px - rx, py - ry, h - hs);  // bottom left
  glTexCoord2d(1, 1);
  glVertex3d(px + rx, py + ry, h - hs);  // bottom right
  glTexCoord2d(1, 0);
  glVertex3d(px + rx, py + ry, h + hs);  // top right
  glEnd();
  glDisable(GL_TEXTURE_2D);
  const double bx = px - 0.001 * std::cos(t.yaw), by = py - 0.001 * std::sin(t.yaw);
  glColor3d(0.4, 0.4, 0.4);
  glBegin(GL_QUADS);  // reversed order: counter-clockwise seen from behind
  glVertex3d(bx + rx, by + ry, h + hs);
  glVertex3d(bx + rx, by + ry, h - hs);
  glVertex3d(bx - rx, by - ry, h - hs);
  glVertex3d(bx - rx, by - ry, h + hs);
  glEnd();
  glColor3d(1, 1, 1);
}

/// The framebuffer-object entry points (OpenGL 3.0), looked up with OSMesaGetProcAddress.
struct FboApi {
  PFNGLGENFRAMEBUFFERSPROC genFramebuffers = nullptr;
  PFNGLBINDFRAMEBUFFERPROC bindFramebuffer = nullptr;
  PFNGLGENRENDERBUFFERSPROC genRenderbuffers = nullptr;
  PFNGLBINDRENDERBUFFERPROC bindRenderbuffer = nullptr;
  PFNGLRENDERBUFFERSTORAGEPROC renderbufferStorage = nullptr;
  PFNGLFRAMEBUFFERRENDERBUFFERPROC framebufferRenderbuffer = nullptr;
  PFNGLCHECKFRAMEBUFFERSTATUSPROC checkFramebufferStatus = nullptr;

  bool load() {
    auto get = [](const char* name) { return OSMesaGetProcAddress(name); };
    genFramebuffers = reinterpret_cast<PFNGLGENFRAMEBUFFERSPROC>(get("glGenFramebuffers"));
    bindFramebuffer = reinterpret_cast<PFNGLBINDFRAMEBUFFERPROC>(get("glBindFramebuffer"));
    genRenderbuffers = reinterpret_cast<PFNGLGENRENDERBUFFERSPROC>(get("glGenRenderbuffers"));
    bindRenderbuffer = reinterpret_cast<PFNGLBINDRENDERBUFFERPROC>(get("glBindRenderbuffer"));
    renderbufferStorage =
        reinterpret_cast<PFNGLRENDERBUFFERSTORAGEPROC>(get("glRenderbufferStorage"));
    framebufferRenderbuffer =
        reinterpret_cast<PFNGLFRAMEBUFFERRENDERBUFFERPROC>(get("glFramebufferRenderbuffer"));
    checkFramebufferStatus =
        reinterpret_cast<PFNGLCHECKFRAMEBUFFERSTATUSPROC>(get("glCheckFramebufferStatus"));
    return genFramebuffers && bindFramebuffer && genRenderbuffers && bindRenderbuffer &&
           renderbufferStorage && framebufferRenderbuffer && checkFramebufferStatus;
  }
};

}  // namespace

// The image is drawn into a framebuffer object (GL_RGBA8 colour, 24-bit depth), not into OSMesa's
// own buffer: OSMesa copies its whole buffer to the caller's on every glFinish and release, so
// that one is kept at 4x4 and never drawn into, and only the pixels asked for are read back
// (the red channel is the intensity: the scene is gray). The format is that of OSMesa's RGBA
// buffer and the rows are drawn the same way up (see draw()), so the pixels are bit for bit those
// the renderer gave when it drew into OSMesa's buffer (drawn the other way up, 56 pixels of the
// default start pair, two 1024x768 images, differed by 1 to 6 levels, enough to move a detected
// centre by 0.03 px).
struct CameraRenderer::Impl {
  OSMesaContext ctx = nullptr;
  std::vector<std::uint8_t> buffer = std::vector<std::uint8_t>(4 * 4 * 4);  // OSMesa's, unused
  int width = 0, height = 0;
  FboApi fbo_api;
  GLuint fbo = 0, color_rb = 0, depth_rb = 0;
  GLuint ground_tex = 0;
  std::vector<GLuint> tag_tex;  // parallel to scene.tags
  cv::Mat rgba;                 // glReadPixels' pixels

  ~Impl() {
    std::lock_guard<std::mutex> lock(contextMutex());
    if (ctx) {
      // Textures and buffers die with the context.
      OSMesaDestroyContext(ctx);
    }
  }
  bool makeCurrent() {
    if (OSMesaMakeCurrent(ctx, buffer.data(), GL_UNSIGNED_BYTE, 4, 4) != GL_TRUE) return false;
    if (fbo) fbo_api.bindFramebuffer(GL_FRAMEBUFFER, fbo);
    return true;
  }
  /// The framebuffer object of the image's size; false when it is incomplete.
  bool createFramebuffer() {
    const FboApi& f = fbo_api;
    f.genRenderbuffers(1, &color_rb);
    f.bindRenderbuffer(GL_RENDERBUFFER, color_rb);
    f.renderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, width, height);
    f.genRenderbuffers(1, &depth_rb);
    f.bindRenderbuffer(GL_RENDERBUFFER, depth_rb);
    f.renderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, width, height);
    f.genFramebuffers(1, &fbo);
    f.bindFramebuffer(GL_FRAMEBUFFER, fbo);
    f.framebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, color_rb);
    f.framebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth_rb);
    glDrawBuffer(GL_COLOR_ATTACHMENT0);
    glReadBuffer(GL_COLOR_ATTACHMENT0);
    return f.checkFramebufferStatus(GL_FRAMEBUFFER) == GL_FRAMEBUFFER_COMPLETE;
  }
  /// Reads the image rectangle r into dst (CV_8UC1 of r's size, a view into a larger image is
  /// fine). The framebuffer holds the image upside down in GL's terms (see draw()), so GL's row r.y
  /// is the image's row r.y. Read as RGBA (a plain copy in Mesa) and split here: asking Mesa for
  /// GL_RED alone took its slower converting path (whole 1024x768 render 6.8 instead of 5.2 ms
  /// CPU, bench_render_detect).
  void read(const cv::Rect& r, cv::Mat dst) {
    rgba.create(r.height, r.width, CV_8UC4);
    glPixelStorei(GL_PACK_ALIGNMENT, 4);
    glPixelStorei(GL_PACK_ROW_LENGTH, 0);
    glReadPixels(r.x, r.y, r.width, r.height, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data);
    cv::extractChannel(rgba, dst, 0);
  }
  /// Unbinds the context from the calling thread. A context must never be current on two threads
  /// at once: without this, the thread that created a renderer kept it current while another
  /// thread rendered with it (seen as a blank first frame of the right eye in `nbv run`).
  static void release() { OSMesaMakeCurrent(nullptr, nullptr, 0, 0, 0); }
};

CameraRenderer::CameraRenderer(std::unique_ptr<Impl> impl, const Scene& scene)
    : impl_(std::move(impl)), scene_(scene) {}

CameraRenderer::~CameraRenderer() = default;

std::unique_ptr<CameraRenderer> CameraRenderer::create(const Scene& scene, std::string* why) {
  auto fail = [&](const std::string& what) -> std::unique_ptr<CameraRenderer> {
    if (why) *why = "renderer: " + what;
    return nullptr;
  };
  std::string bad;
  if (!scene.rig.isValid(&bad)) return fail("invalid rig: " + bad);
  if (!(scene.camera_height_m > 0.0)) return fail("camera_height_m must be > 0");

  // Tag bitmaps first (no GL needed): unknown family or id is a clear error.
  std::string family_why;
  const std::unique_ptr<TagFamily> fam =
      TagFamily::create(scene.family, scene.border_bits, &family_why);
  if (!fam) return fail(family_why);
  std::vector<cv::Mat> bitmaps;
  for (const SceneTag& t : scene.tags) {
    if (t.id < 0 || t.id >= fam->count())
      return fail("tag id " + std::to_string(t.id) + " is outside family " + scene.family +
                  " (0.." + std::to_string(fam->count() - 1) + ")");
    cv::Mat big;
    cv::resize(fam->bitmap(t.id), big, cv::Size(), kTexelsPerBit, kTexelsPerBit, cv::INTER_NEAREST);
    bitmaps.push_back(big);
  }

  auto impl = std::make_unique<Impl>();
  impl->width = scene.rig.image_width;
  impl->height = scene.rig.image_height;
  {
    std::lock_guard<std::mutex> lock(contextMutex());
    impl->ctx = OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, nullptr);
  }
  if (!impl->ctx) return fail("OSMesaCreateContextExt failed (no OSMesa/llvmpipe available?)");
  // Ask for the limits first, so an oversized rig gets a clear message.
  if (!impl->makeCurrent()) return fail("OSMesaMakeCurrent failed on a 4x4 buffer");
  GLint max_w = 0, max_h = 0;
  OSMesaGetIntegerv(OSMESA_MAX_WIDTH, &max_w);
  OSMesaGetIntegerv(OSMESA_MAX_HEIGHT, &max_h);
  if ((max_w > 0 && impl->width > max_w) || (max_h > 0 && impl->height > max_h))
    return fail("image size " + std::to_string(impl->width) + "x" + std::to_string(impl->height) +
                " exceeds the OSMesa limit " + std::to_string(max_w) + "x" + std::to_string(max_h));
  if (!impl->fbo_api.load()) return fail("OpenGL framebuffer objects are not available");
  GLint max_rb = 0;
  glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &max_rb);
  if (max_rb > 0 && (impl->width > max_rb || impl->height > max_rb))
    return fail("image size " + std::to_string(impl->width) + "x" + std::to_string(impl->height) +
                " exceeds the renderbuffer limit " + std::to_string(max_rb));
  if (!impl->createFramebuffer())
    return fail("cannot create a " + std::to_string(impl->width) + "x" +
                std::to_string(impl->height) + " framebuffer");
  impl->ground_tex =
      uploadTexture(groundTexture(scene.ground_seed), true, GL_LINEAR_MIPMAP_NEAREST);
  for (const cv::Mat& b : bitmaps)
    impl->tag_tex.push_back(uploadTexture(b, false, GL_LINEAR_MIPMAP_LINEAR));
  const bool uploaded = glGetError() == GL_NO_ERROR;
  Impl::release();
  if (!uploaded) return fail("OpenGL error while uploading textures");
  return std::unique_ptr<CameraRenderer>(new CameraRenderer(std::move(impl), scene));
}

void CameraRenderer::setEyeRotation(Eye eye, double pitch_rad, double yaw_rad) {
  const int i = eye == Eye::Left ? 0 : 1;
  pitch_[i] = pitch_rad;
  yaw_[i] = yaw_rad;
}

bool CameraRenderer::render(const Pose2& rig_pose, Eye eye, cv::Mat* gray, std::string* why) {
  return draw(rig_pose, eye, nullptr, gray, why);
}

bool CameraRenderer::renderWindows(const Pose2& rig_pose, Eye eye,
                                   const std::vector<cv::Rect>& windows, cv::Mat* gray,
                                   std::string* why) {
  return draw(rig_pose, eye, &windows, gray, why);
}

bool CameraRenderer::draw(const Pose2& rig_pose, Eye eye, const std::vector<cv::Rect>* windows,
                          cv::Mat* gray, std::string* why) {
  Impl& m = *impl_;
  // The windows inside the image; a window drawn twice (overlap) gets the same pixels again.
  std::vector<cv::Rect> clipped;
  if (windows)
    for (const cv::Rect& w : *windows) {
      const cv::Rect c = w & cv::Rect(0, 0, m.width, m.height);
      if (!c.empty()) clipped.push_back(c);
    }
  if (!m.makeCurrent()) {
    if (why) *why = "renderer: OSMesaMakeCurrent failed";
    return false;
  }
  const double h = scene_.camera_height_m;
  // The rows upside down (y_clip negated, so front faces turn clockwise): the rasterizer then sees
  // the same coordinates as when it drew into OSMesa's own buffer, which Mesa draws with row 0 at
  // the top, and gives the same pixels bit for bit; and GL's row j is the image's row j.
  std::array<double, 16> P = projectionMatrix(scene_.rig, m.width, m.height);
  for (int col = 0; col < 4; ++col) P[4 * col + 1] = -P[4 * col + 1];
  Vec2 eye_G;
  std::array<double, 16> V = viewMatrix(scene_.rig, rig_pose, eye, h, &eye_G);
  const int ei = eye == Eye::Left ? 0 : 1;
  if (pitch_[ei] != 0.0 || yaw_[ei] != 0.0) V = rotateEye(V, pitch_[ei], yaw_[ei]);

  glViewport(0, 0, m.width, m.height);
  const auto bg = static_cast<GLclampf>(scene_.background_gray);
  glClearColor(bg, bg, bg, 1.0f);
  glEnable(GL_DEPTH_TEST);
  glDisable(GL_LIGHTING);
  glMatrixMode(GL_PROJECTION);
  glLoadMatrixd(P.data());
  glMatrixMode(GL_MODELVIEW);
  glLoadMatrixd(V.data());
  glTexEnvi(GL_TEXTURE_ENV, GL_TEXTURE_ENV_MODE, GL_REPLACE);
  auto drawScene = [&] {
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    glEnable(GL_TEXTURE_2D);
    drawGround(m.ground_tex, eye_G.x(), eye_G.y());
    glEnable(GL_CULL_FACE);
    glFrontFace(GL_CW);
    glCullFace(GL_BACK);
    for (std::size_t i = 0; i < scene_.tags.size(); ++i) drawTag(scene_.tags[i], m.tag_tex[i], h);
  };
  if (!windows) {
    glDisable(GL_SCISSOR_TEST);
    drawScene();
  } else {
    // The scissor restricts clearing and rasterization to the window and changes nothing else
    // (viewport, projection, pixel centres, the 2x2 quads of the texture derivatives), so every
    // pixel inside is the full render's. The framebuffer's rows are the image's (see P).
    glEnable(GL_SCISSOR_TEST);
    for (const cv::Rect& c : clipped) {
      glScissor(c.x, c.y, c.width, c.height);
      drawScene();
    }
    glDisable(GL_SCISSOR_TEST);
  }
  gray->create(m.height, m.width, CV_8UC1);
  if (!windows) {
    m.read(cv::Rect(0, 0, m.width, m.height), *gray);
  } else {
    gray->setTo(0);
    for (const cv::Rect& c : clipped) m.read(c, (*gray)(c));
  }
  const bool rendered = glGetError() == GL_NO_ERROR;
  Impl::release();
  if (!rendered) {
    if (why) *why = "renderer: OpenGL error while rendering";
    return false;
  }
  return true;
}

std::unique_ptr<StereoRenderer> StereoRenderer::create(const Scene& scene, bool parallel,
                                                       std::string* why) {
  std::unique_ptr<StereoRenderer> out(new StereoRenderer());
  out->left_ = CameraRenderer::create(scene, why);
  if (!out->left_) return nullptr;
  out->right_ = CameraRenderer::create(scene, why);
  if (!out->right_) return nullptr;
  out->parallel_ = parallel;
  return out;
}

bool StereoRenderer::render(const Pose2& rig_pose, cv::Mat* left, cv::Mat* right,
                            std::string* why) {
  if (!parallel_) {
    return left_->render(rig_pose, Eye::Left, left, why) &&
           right_->render(rig_pose, Eye::Right, right, why);
  }
  std::string why_right;
  auto fut = std::async(std::launch::async,
                        [&] { return right_->render(rig_pose, Eye::Right, right, &why_right); });
  const bool ok_left = left_->render(rig_pose, Eye::Left, left, why);
  const bool ok_right = fut.get();
  if (ok_left && !ok_right && why) *why = why_right;
  return ok_left && ok_right;
}

bool defaultParallelEyes() {
  return false;
}

}  // namespace nbv
