// Files, images and the front end from Python: rig files (every format `nbv rig` reads), scenes,
// the AprilTag detector and stereo association, the OSMesa renderer and `nbv detect`'s pair
// detection.
#include <filesystem>
#include <sstream>

#include "convert.hpp"
#include "nbv/detect/apriltag_detector.hpp"
#include "nbv/detect/stereo_association.hpp"
#include "nbv/io/detector_noise_file.hpp"
#include "nbv/io/foreign_rig.hpp"
#include "nbv/io/rig_file.hpp"
#include "nbv/io/scene_file.hpp"
#include "nbv/pipeline/pair_detection.hpp"
#include "nbv/render/camera_renderer.hpp"
#include "nbv/scene/scene_layout.hpp"

namespace nbv::python {
namespace {

using namespace pybind11::literals;
namespace fs = std::filesystem;

/// A reader's failure: FileNotFoundError when a file of `spec` (a path, or "A,B") is missing,
/// ValueError (the content) otherwise; nbv's message either way.
[[noreturn]] void readFailure(const std::string& spec, const std::string& why) {
  std::stringstream ss(spec);
  std::string part;
  while (std::getline(ss, part, ',')) {
    std::error_code ec;
    if (!part.empty() && !fs::exists(part, ec)) {
      PyErr_SetString(PyExc_FileNotFoundError, why.c_str());
      throw py::error_already_set();
    }
  }
  throwValueError(why);
}

std::string pathOf(const py::object& p) {
  return py::str(py::module_::import("os").attr("fspath")(p));
}

Vec2 pointOf(const cv::Point2d& p) {
  return Vec2(p.x, p.y);
}

void checkDetection(const TagDetection& d) {
  finite(d.centre.x, "a detection's centre");
  finite(d.centre.y, "a detection's centre");
  for (const auto& c : d.corners) {
    finite(c.x, "a detection's corner");
    finite(c.y, "a detection's corner");
  }
  finite(d.decision_margin, "a detection's decision_margin");
}

void checkRigValid(const StereoRig& rig) {
  std::string why;
  if (!rig.isValid(&why)) throwValueError("rig: " + why);
}

void checkNoise(const PixelNoise& n) {
  if (!(n.sigma_left > 0.0) || !(n.sigma_right > 0.0) || !std::isfinite(n.sigma_left) ||
      !std::isfinite(n.sigma_right))
    throwValueError("the pixel noise sigmas must be positive and finite");
}

void checkScene(const Scene& scene) {
  checkRigValid(scene.rig);
  finite(scene.camera_height_m, "camera_height_m");
  finite(scene.background_gray, "background_gray");
  for (const SceneTag& t : scene.tags) {
    finite(t.position.x(), "a tag's position");
    finite(t.position.y(), "a tag's position");
    finite(t.yaw, "a tag's yaw");
    if (!(finite(t.size_m, "a tag's size_m") > 0.0))
      throwValueError("tag " + std::to_string(t.id) + ": size_m must be positive");
  }
}

/// Both images of a pair: uint8, the same shape.
void checkPair(const cv::Mat& l, const cv::Mat& r) {
  if (l.size() != r.size() || l.channels() != r.channels())
    throwValueError("left and right must have the same shape, got " + std::to_string(l.cols) + "x" +
                    std::to_string(l.rows) + "x" + std::to_string(l.channels()) + " and " +
                    std::to_string(r.cols) + "x" + std::to_string(r.rows) + "x" +
                    std::to_string(r.channels()));
}

std::vector<cv::Rect> toWindows(const std::vector<std::array<int, 4>>& w) {
  std::vector<cv::Rect> out;
  for (const auto& r : w) out.emplace_back(r[0], r[1], r[2], r[3]);
  return out;
}

/// Renders with draw(image, why) into a new array, or into `out` (checked: uint8, C-contiguous,
/// writable, the rig's size) without a copy; RuntimeError with the renderer's message.
template <class Draw>
py::array renderInto(const CameraRenderer& r, const py::object& out, const Draw& draw) {
  const StereoRig& rig = r.scene().rig;
  std::string why;
  bool ok = false;
  if (out.is_none()) {
    cv::Mat img;
    {
      py::gil_scoped_release release;
      ok = draw(&img, &why);
    }
    if (!ok) throwRuntimeError(why);
    return imageToArray(img);
  }
  if (!py::isinstance<py::array_t<std::uint8_t>>(out))
    throwValueError("out must be a numpy array of dtype uint8");
  auto a = py::reinterpret_borrow<py::array_t<std::uint8_t>>(out);
  if (a.ndim() != 2 || a.shape(0) != rig.image_height || a.shape(1) != rig.image_width ||
      !(a.flags() & py::array::c_style) || !a.writeable())
    throwValueError("out must be a writable C-contiguous uint8 array of shape (" +
                    std::to_string(rig.image_height) + ", " + std::to_string(rig.image_width) +
                    ")");
  cv::Mat img(rig.image_height, rig.image_width, CV_8UC1, a.mutable_data());
  const std::uint8_t* data = img.data;
  {
    py::gil_scoped_release release;
    ok = draw(&img, &why);
  }
  if (!ok) throwRuntimeError(why);
  if (img.data != data) throwRuntimeError("internal: the renderer reallocated the image");
  return std::move(a);
}

}  // namespace

void bindVision(py::module_& m) {
  // --- rig files -------------------------------------------------------------------------------
  py::class_<RigFile>(m, "RigFile",
                      "A rig as read from a file: the rectified rig and what else it held.")
      .def(py::init([](const StereoRig& rig) {
             RigFile f;
             f.rig = rig;
             return f;
           }),
           "rig"_a = StereoRig{})
      .def_readwrite("rig", &RigFile::rig)
      .def_readwrite("rms_px", &RigFile::rms_px)
      .def_property_readonly("hasModel", [](const RigFile& f) { return f.model.has_value(); })
      .def_property_readonly("canRectify",
                             [](const RigFile& f) { return f.model && f.model->canRectify(); })
      .def_property_readonly("distortion", [](const RigFile& f) -> std::optional<std::string> {
        if (!f.model) return std::nullopt;
        return std::string(distortionModelName(f.model->distortion));
      });
  py::class_<RigReadInfo>(m, "RigReadInfo")
      .def_readonly("format", &RigReadInfo::format)
      .def_readonly("files", &RigReadInfo::files)
      .def_readonly("input_focal_px", &RigReadInfo::input_focal_px)
      .def_readonly("rotation_deg", &RigReadInfo::rotation_deg)
      .def_readonly("warnings", &RigReadInfo::warnings);
  m.def(
      "loadRigFile",
      [](const py::object& path) {
        const std::string p = pathOf(path);
        std::string why;
        auto rf = loadRigFile(p, &why);
        if (!rf) readFailure(p, why);
        return *rf;
      },
      "path"_a,
      "Reads a rig: nbv's rig file or any format `nbv rig` reads (a file, a pair 'A,B' or a "
      "folder). FileNotFoundError / ValueError with nbv's message.");
  m.def(
      "readRig",
      [](const py::object& spec, double units, double square,
         std::optional<std::array<int, 2>> size) {
        const std::string p = pathOf(spec);
        RigReadOptions o;
        o.baseline_units_m = finite(units, "baseline_units_m");
        o.square_m = finite(square, "square_m");
        if (o.baseline_units_m < 0.0 || o.square_m < 0.0)
          throwValueError("baseline_units_m and square_m must be >= 0 (0: not given)");
        if (size) {
          if ((*size)[0] < 1 || (*size)[1] < 1 || (*size)[0] > kMaxImageSide ||
              (*size)[1] > kMaxImageSide)
            throwValueError("image_size must be (width, height) in 1.." +
                            std::to_string(kMaxImageSide) + " px");
          const cv::Size s((*size)[0], (*size)[1]);
          o.image_size = [s]() -> std::optional<cv::Size> { return s; };
        }
        RigReadInfo info;
        std::string why;
        auto rf = readRig(p, o, &info, &why);
        if (!rf) readFailure(p, why);
        return py::make_tuple(*rf, info);
      },
      "spec"_a, "baseline_units_m"_a = 0.0, "square_m"_a = 0.0, "image_size"_a = py::none(),
      "`nbv rig`'s reader: (RigFile, RigReadInfo) for another tool's calibration (a file, a pair "
      "'A,B' or a folder); image_size (width, height) for stereo_calib files, which have none.");
  m.def(
      "saveRigFile",
      [](const py::object& path, const RigFile& rf) {
        std::string why;
        if (!saveRigFile(pathOf(path), rf, &why)) throwOSError(why);
      },
      "path"_a, "rig"_a);
  m.def("supportedRigFormats", &supportedRigFormats);

  // --- scenes ----------------------------------------------------------------------------------
  py::class_<SceneTag>(m, "SceneTag", "One AprilTag target.")
      .def(py::init([](int id, const py::object& pos, double size, std::optional<double> yaw) {
             SceneTag t;
             t.id = id;
             t.position = toVec2(pos, "position");
             t.size_m = finite(size, "size_m");
             t.yaw = yaw ? finite(*yaw, "yaw") : 0.0;
             return t;
           }),
           "id"_a, "position"_a, "size_m"_a = 0.2, "yaw"_a = py::none())
      .def_readwrite("id", &SceneTag::id)
      .def_property(
          "position", [](const SceneTag& t) { return t.position; },
          [](SceneTag& t, const py::object& v) { t.position = toVec2(v, "position"); })
      .def_readwrite("size_m", &SceneTag::size_m)
      .def_readwrite("yaw", &SceneTag::yaw);
  py::class_<Scene>(m, "Scene", "AprilTags on a textured ground, the start pose and the rig.")
      .def(py::init<>())
      .def_readwrite("name", &Scene::name)
      .def_readwrite("family", &Scene::family)
      .def_readwrite("border_bits", &Scene::border_bits)
      .def_readwrite("tags", &Scene::tags)
      .def_readwrite("start", &Scene::start)
      .def_readwrite("rig", &Scene::rig)
      .def_readwrite("camera_height_m", &Scene::camera_height_m)
      .def_readwrite("ground_seed", &Scene::ground_seed)
      .def_readwrite("background_gray", &Scene::background_gray)
      .def(
          "truth",
          [](const Scene& s) {
            std::map<int, Vec2> t;
            for (const SceneTag& tag : s.tags) t[tag.id] = tag.position;
            return t;
          },
          "{id: position}");
  m.def(
      "loadScene",
      [](const py::object& path) {
        const std::string p = pathOf(path);
        std::string why;
        auto s = loadScene(p, &why);
        if (!s) readFailure(p, why);
        return *s;
      },
      "path"_a);
  m.def(
      "saveScene",
      [](const py::object& path, const Scene& s) {
        std::string why;
        if (!saveScene(pathOf(path), s, &why)) throwOSError(why);
      },
      "path"_a, "scene"_a);
  m.def("paperBaseScene", &paperBaseScene);
  m.def(
      "randomScene",
      [](int n, std::uint64_t seed, double size, double radius, std::optional<Scene> base) {
        RandomSceneOptions o;
        o.n_targets = n;
        o.seed = seed;
        o.tag_size_m = finite(size, "tag_size_m");
        o.radius_m = finite(radius, "radius_m");
        if (n < 1 || n > 1000) throwValueError("n_targets must be in [1, 1000]");
        if (!(o.tag_size_m > 0.0) || !(o.radius_m > 0.0))
          throwValueError("tag_size_m and radius_m must be positive");
        std::string why;
        const Scene b = base ? *base : paperBaseScene();
        checkScene(b);
        std::optional<Scene> s;
        {
          py::gil_scoped_release release;
          s = randomScene(o, b, &why);
        }
        if (!s) throwValueError(why);
        return *s;
      },
      "n_targets"_a = 4, "seed"_a = 1, "tag_size_m"_a = 0.2, "radius_m"_a = 1.0,
      "base"_a = py::none(), "The layout `nbv scene --random --seed N` draws.");

  // --- the detector ----------------------------------------------------------------------------
  py::class_<DetectorOptions>(m, "DetectorOptions")
      .def(py::init<>())
      .def_readwrite("family", &DetectorOptions::family)
      .def_readwrite("border_bits", &DetectorOptions::border_bits)
      .def_readwrite("decimate", &DetectorOptions::decimate)
      .def_readwrite("threads", &DetectorOptions::threads)
      .def_readwrite("refine_edges", &DetectorOptions::refine_edges)
      .def_readwrite("fit_edges", &DetectorOptions::fit_edges)
      .def_readwrite("sharpening", &DetectorOptions::sharpening)
      .def_readwrite("blur_sigma", &DetectorOptions::blur_sigma)
      .def_readwrite("max_hamming", &DetectorOptions::max_hamming)
      .def_readwrite("min_decision_margin", &DetectorOptions::min_decision_margin)
      .def_readwrite("min_border_px", &DetectorOptions::min_border_px)
      .def("isValid", [](const DetectorOptions& o) { return o.isValid(); });

  py::class_<TagDetection>(
      m, "TagDetection",
      "One detected tag: centre (u, v), corners (4, 2), pixel i covers [i, i+1).")
      .def(py::init([](int id, const py::object& centre, const py::object& corners, double margin,
                       int hamming) {
             TagDetection d;
             d.id = id;
             const Vec2 c = toVec2(centre, "centre");
             d.centre = {c.x(), c.y()};
             if (corners.is_none()) {
               d.corners.fill(d.centre);
             } else {
               const auto pts = toPoints(corners, "corners", false);
               if (pts.size() != 4) throwValueError("corners must have shape (4, 2)");
               for (int i = 0; i < 4; ++i) d.corners[i] = {pts[i].x(), pts[i].y()};
             }
             d.decision_margin = finite(margin, "decision_margin");
             d.hamming = hamming;
             return d;
           }),
           "id"_a, "centre"_a, "corners"_a = py::none(), "decision_margin"_a = 100.0,
           "hamming"_a = 0)
      .def_readonly("id", &TagDetection::id)
      .def_property_readonly("centre", [](const TagDetection& d) { return pointOf(d.centre); })
      .def_property_readonly("corners",
                             [](const TagDetection& d) {
                               Eigen::Matrix<double, 4, 2, Eigen::RowMajor> c;
                               for (int i = 0; i < 4; ++i)
                                 c.row(i) << d.corners[i].x, d.corners[i].y;
                               return c;
                             })
      .def_readonly("decision_margin", &TagDetection::decision_margin)
      .def_readonly("hamming", &TagDetection::hamming);

  m.def(
      "checkDetectableSize",
      [](int w, int h, double decimate) {
        std::string why;
        if (!checkDetectableSize(w, h, finite(decimate, "decimate"), &why)) throwValueError(why);
      },
      "width"_a, "height"_a, "decimate"_a = 1.0);
  py::class_<AprilTagDetector>(m, "AprilTagDetector", "The AprilTag 3 library, wrapped once.")
      .def(py::init([](const DetectorOptions& o) {
             checkDetectorThreads(o);
             std::string why;
             auto d = AprilTagDetector::create(o, &why);
             if (!d) throwValueError(why);
             return d;
           }),
           "options"_a = DetectorOptions{})
      .def(
          "detect",
          [](const AprilTagDetector& d, const py::object& image) {
            py::object keep;
            const cv::Mat img = toImage(image, "image", &keep);
            std::string why;
            if (!checkDetectableSize(img.cols, img.rows, d.options().decimate, &why))
              throwValueError(why);
            py::gil_scoped_release release;
            return d.detect(img);
          },
          "image"_a, "Detects tags in an 8-bit image (grey, or BGR / BGRA converted to grey).")
      .def("options", &AprilTagDetector::options);

  py::enum_<RejectReason> reason(m, "RejectReason");
  reason.value("OneImageOnly", RejectReason::OneImageOnly)
      .value("NonPositiveDisparity", RejectReason::NonPositiveDisparity)
      .value("DuplicateId", RejectReason::DuplicateId)
      .value("UnknownId", RejectReason::UnknownId)
      .value("LowMargin", RejectReason::LowMargin)
      .value("AtImageBorder", RejectReason::AtImageBorder)
      .value("OverlapsTag", RejectReason::OverlapsTag);
  m.def(
      "toString", [](RejectReason r) { return std::string(toString(r)); }, "value"_a);
  py::class_<TagMeasurement>(m, "TagMeasurement", "A tag seen in both eyes, triangulated.")
      .def_readonly("id", &TagMeasurement::id)
      .def_readonly("left", &TagMeasurement::left)
      .def_readonly("right", &TagMeasurement::right)
      .def_readonly("m", &TagMeasurement::m);
  py::class_<Rejection>(m, "Rejection", "A tag that gave no measurement, and why.")
      .def_readonly("id", &Rejection::id)
      .def_readonly("reason", &Rejection::reason)
      .def_property_readonly("reason_name",
                             [](const Rejection& r) { return std::string(toString(r.reason)); })
      .def_readonly("detail", &Rejection::detail);
  py::class_<StereoFrameResult>(m, "StereoFrameResult")
      .def_readonly("measurements", &StereoFrameResult::measurements)
      .def_readonly("rejections", &StereoFrameResult::rejections);
  m.def(
      "associate",
      [](const std::vector<TagDetection>& l, const std::vector<TagDetection>& r,
         const StereoRig& rig, const PixelNoise& noise, const py::object& pose,
         std::optional<std::vector<int>> known, double min_margin, double min_border) {
        checkRigValid(rig);
        checkNoise(noise);
        for (const auto& d : l) checkDetection(d);
        for (const auto& d : r) checkDetection(d);
        return associate(l, r, rig, noise, toPose(pose, "pose"), known ? &*known : nullptr,
                         finite(min_margin, "min_decision_margin"),
                         finite(min_border, "min_border_px"));
      },
      "left"_a, "right"_a, "rig"_a, "noise"_a = PixelNoise{}, "pose"_a = Pose2{},
      "known_ids"_a = py::none(), "min_decision_margin"_a = 30.0, "min_border_px"_a = 0.0,
      "Associates detections by id: one measurement (eq. 1, 2, 7) or one rejection per id.");
  m.def(
      "measureStereoPair",
      [](const AprilTagDetector& d, const py::object& left, const py::object& right,
         const StereoRig& rig, const PixelNoise& noise, const py::object& pose,
         std::optional<std::vector<int>> known) {
        checkRigValid(rig);
        checkNoise(noise);
        py::object kl, kr;
        const cv::Mat l = toImage(left, "left", &kl), r = toImage(right, "right", &kr);
        checkPair(l, r);
        std::string why;
        if (!checkDetectableSize(l.cols, l.rows, d.options().decimate, &why)) throwValueError(why);
        const Pose2 p = toPose(pose, "pose");
        py::gil_scoped_release release;
        return measureStereoPair(d, l, r, rig, noise, p, known ? &*known : nullptr);
      },
      "detector"_a, "left"_a, "right"_a, "rig"_a, "noise"_a = PixelNoise{}, "pose"_a = Pose2{},
      "known_ids"_a = py::none());

  py::class_<PairDetectionOptions>(m, "PairDetectionOptions",
                                   "`nbv detect`'s options (its defaults: the subpixel fusion with "
                                   "the built-in model of recorded images).")
      .def(py::init([] {
        PairDetectionOptions o;
        o.detector_noise = DetectorNoise::libraryEdges();  // nbv detect's built-in model
        return o;
      }))
      .def_readwrite("detector", &PairDetectionOptions::detector)
      .def_readwrite("noise", &PairDetectionOptions::noise)
      .def_readwrite("cell_margin_px", &PairDetectionOptions::cell_margin_px)
      .def_readwrite("detector_noise", &PairDetectionOptions::detector_noise)
      .def_readwrite("known_ids", &PairDetectionOptions::known_ids);
  py::class_<PairTag>(m, "PairTag")
      .def_readonly("measurement", &PairTag::measurement)
      .def_readonly("fused", &PairTag::fused, "{Fusion: TargetEstimate} in the rig frame");
  py::class_<PairDetection>(m, "PairDetection", "`nbv detect` on one pair.")
      .def_readonly("rig", &PairDetection::rig)
      .def_readonly("rectified", &PairDetection::rectified)
      .def_readonly("conversion", &PairDetection::conversion)
      .def_property_readonly("left", [](const PairDetection& p) { return imageToArray(p.left); })
      .def_property_readonly("right", [](const PairDetection& p) { return imageToArray(p.right); })
      .def_readonly("detections_left", &PairDetection::detections_left)
      .def_readonly("detections_right", &PairDetection::detections_right)
      .def_readonly("result", &PairDetection::result)
      .def_readonly("tags", &PairDetection::tags)
      .def_property_readonly("rejections",
                             [](const PairDetection& p) { return p.result.rejections; });
  m.def("rigFramePose", &rigFramePose);
  m.def(
      "detectStereoPair",
      [](const py::object& left, const py::object& right, const py::object& rig,
         std::optional<PairDetectionOptions> options) {
        PairDetectionOptions o;
        if (options) {
          o = *options;
        } else {
          o.detector_noise = DetectorNoise::libraryEdges();  // nbv detect's built-in model
        }
        RigFile rf;
        if (py::isinstance<RigFile>(rig))
          rf = rig.cast<RigFile>();
        else if (py::isinstance<StereoRig>(rig))
          rf.rig = rig.cast<StereoRig>();
        else
          throwValueError("rig must be a RigFile or a StereoRig");
        checkNoise(o.noise);
        py::object kl, kr;
        const cv::Mat l = toImage(left, "left", &kl), r = toImage(right, "right", &kr);
        checkPair(l, r);
        std::string why;
        std::optional<PairDetection> p;
        {
          py::gil_scoped_release release;
          p = detectStereoPair(l, r, rf, o, &why);
        }
        if (!p) throwValueError(why);
        return std::move(*p);
      },
      "left"_a, "right"_a, "rig"_a, "options"_a = py::none(),
      "`nbv detect LEFT RIGHT --rig`: rectified when the rig holds the full model, detected, "
      "associated, triangulated, each fusion after the one observation.");
  m.def(
      "readDetectionImage",
      [](const py::object& path) {
        const std::string p = pathOf(path);
        std::string why;
        const auto img = readDetectionImage(p, &why);
        if (!img) readFailure(p, why);
        return imageToArray(*img);
      },
      "path"_a);

  // --- the renderer ----------------------------------------------------------------------------
  m.def(
      "projectTagCentre",
      [](const StereoRig& rig, const py::object& pose, const py::object& p,
         Eye eye) -> std::optional<Vec2> {
        checkRigValid(rig);
        const auto c = projectTagCentre(rig, toPose(pose, "rig_pose"), toVec2(p, "p_G"), eye);
        if (!c) return std::nullopt;
        return pointOf(*c);
      },
      "rig"_a, "rig_pose"_a, "p_G"_a, "eye"_a);
  py::class_<CameraRenderer>(m, "CameraRenderer", "One eye of the scene's rig (OSMesa).")
      .def(py::init([](const Scene& s) {
             checkScene(s);
             std::string why;
             auto r = CameraRenderer::create(s, &why);
             if (!r) throwValueError(why);
             return r;
           }),
           "scene"_a)
      .def(
          "render",
          [](CameraRenderer& r, const py::object& pose, Eye eye, const py::object& out) {
            const Pose2 p = toPose(pose, "rig_pose");
            return renderInto(
                r, out, [&](cv::Mat* img, std::string* why) { return r.render(p, eye, img, why); });
          },
          "rig_pose"_a, "eye"_a, "out"_a = py::none(),
          "The eye's image (H, W) uint8; into `out` (a writable C-contiguous uint8 array of that "
          "shape, reused from frame to frame as nbv run reuses its buffer) when given.")
      .def(
          "renderWindows",
          [](CameraRenderer& r, const py::object& pose, Eye eye,
             const std::vector<std::array<int, 4>>& windows, const py::object& out) {
            const Pose2 p = toPose(pose, "rig_pose");
            const auto w = toWindows(windows);
            return renderInto(r, out, [&](cv::Mat* img, std::string* why) {
              return r.renderWindows(p, eye, w, img, why);
            });
          },
          "rig_pose"_a, "eye"_a, "windows"_a, "out"_a = py::none(),
          "Only the pixels inside windows [(x, y, w, h), ...], bit for bit those of render(); "
          "every other pixel 0.")
      .def("scene", &CameraRenderer::scene);
  py::class_<StereoRenderer>(m, "StereoRenderer", "Both eyes (two OSMesa contexts).")
      .def(py::init([](const Scene& s, std::optional<bool> parallel) {
             checkScene(s);
             std::string why;
             auto r = StereoRenderer::create(s, parallel ? *parallel : defaultParallelEyes(), &why);
             if (!r) throwValueError(why);
             return r;
           }),
           "scene"_a, "parallel"_a = py::none())
      .def(
          "render",
          [](StereoRenderer& r, const py::object& pose) {
            const Pose2 p = toPose(pose, "rig_pose");
            cv::Mat l, rr;
            std::string why;
            bool ok;
            {
              py::gil_scoped_release release;
              ok = r.render(p, &l, &rr, &why);
            }
            if (!ok) throwRuntimeError(why);
            return py::make_tuple(imageToArray(l), imageToArray(rr));
          },
          "rig_pose"_a, "(left, right): uint8 arrays of the rig's size, row 0 at the top.")
      .def("scene", &StereoRenderer::scene);
  m.def(
      "render",
      [](const Scene& s, const py::object& pose) {
        checkScene(s);
        const Pose2 p = pose.is_none() ? s.start : toPose(pose, "pose");
        std::string why;
        cv::Mat l, r;
        bool ok = false;
        {
          py::gil_scoped_release release;
          auto renderer = StereoRenderer::create(s, defaultParallelEyes(), &why);
          ok = renderer && renderer->render(p, &l, &r, &why);
        }
        if (!ok) throwValueError(why);
        return py::make_tuple(imageToArray(l), imageToArray(r));
      },
      "scene"_a, "pose"_a = py::none(),
      "`nbv render`: one stereo pair of the scene from pose (default: its start).");

  m.def(
      "loadDetectorNoise",
      [](const py::object& path) {
        const std::string p = pathOf(path);
        std::string why;
        auto n = loadDetectorNoise(p, &why);
        if (!n) readFailure(p, why);
        return *n;
      },
      "path"_a, "A noise file of `nbv detector-noise`.");
}

}  // namespace nbv::python
