// The session of `nbv run` and `nbv replay` from Python: detect each eye (with its window
// tracker), then associate, fuse, log and plan one frame; what a Python loop over render, detect,
// fuse and plan drives (tests/python/bench_loop.py).
#include <nlohmann/json.hpp>

#include "convert.hpp"
#include "nbv/detect/tag_tracker.hpp"
#include "nbv/pipeline/closed_loop.hpp"
#include "nbv/pipeline/session.hpp"
#include "session_args.hpp"

namespace nbv::python {
namespace {

using namespace pybind11::literals;

nlohmann::json toJson(const py::object& o) {
  if (o.is_none()) return nlohmann::json::object();
  const std::string text = py::str(py::module_::import("json").attr("dumps")(o));
  return nlohmann::json::parse(text);
}

/// An image of the session's rig size.
cv::Mat sessionImage(const StereoRig& rig, const py::object& o, const char* name,
                     py::object* keep) {
  cv::Mat m = toImage(o, name, keep);
  if (m.cols != rig.image_width || m.rows != rig.image_height)
    throwValueError(std::string(name) + " must be the rig's size " +
                    std::to_string(rig.image_width) + "x" + std::to_string(rig.image_height) +
                    ", got " + std::to_string(m.cols) + "x" + std::to_string(m.rows));
  return m;
}

/// The Session with the rig it was made for (its images are checked against it).
struct PySession {
  std::unique_ptr<Session> session;
  StereoRig rig;
};

}  // namespace

void bindSession(py::module_& m) {
  py::enum_<Pixels> pixels(m, "Pixels");
  pixels.value("Integer", Pixels::Integer).value("Subpixel", Pixels::Subpixel);
  m.def(
      "toString", [](Pixels p) { return std::string(toString(p)); }, "value"_a);
  m.attr("kDetectedCellMarginPx") = kDetectedCellMarginPx;

  py::class_<TrackerOptions>(m, "TrackerOptions")
      .def(py::init<>())
      .def_readwrite("enabled", &TrackerOptions::enabled)
      .def_readwrite("full_every", &TrackerOptions::full_every)
      .def_readwrite("grow", &TrackerOptions::grow)
      .def_readwrite("margin_px", &TrackerOptions::margin_px);

  py::class_<SessionOptions>(m, "SessionOptions",
                             "The options of a session (nbv.sessionOptions builds `nbv run`'s).")
      .def(py::init<>())
      .def_readwrite("rig", &SessionOptions::rig)
      .def_readwrite("noise", &SessionOptions::noise)
      .def_readwrite("detector", &SessionOptions::detector)
      .def_readwrite("method", &SessionOptions::method)
      .def_readwrite("fusion", &SessionOptions::fusion)
      .def_readwrite("pixels", &SessionOptions::pixels)
      .def_readwrite("detector_noise", &SessionOptions::detector_noise)
      .def_readwrite("detector_noise_source", &SessionOptions::detector_noise_source)
      .def_readwrite("cells", &SessionOptions::cells)
      .def_readwrite("planner", &SessionOptions::planner)
      .def_readwrite("known_ids", &SessionOptions::known_ids)
      .def_readwrite("truth", &SessionOptions::truth)
      .def_readwrite("out_dir", &SessionOptions::out_dir)
      .def_readwrite("dump_every", &SessionOptions::dump_every)
      .def_readwrite("recommend_columns", &SessionOptions::recommend_columns)
      .def_readwrite("tracker", &SessionOptions::tracker)
      .def("isValid", [](const SessionOptions& o) { return o.isValid(nullptr); });

  m.def(
      "sessionOptions",
      [](const Scene& scene, const py::object& out, py::kwargs kwargs) {
        py::dict kw(kwargs);
        const SessionKeywords k = takeSessionKeywords(&kw);
        refuseUnknown(kw, "sessionOptions");
        const std::string dir = py::str(py::module_::import("os").attr("fspath")(out));
        SessionOptions s = sessionOptions(k, "run", dir);
        Scene sc = scene;
        resolveTags(k, &sc.family, &sc.border_bits);
        s.detector.family = sc.family;
        s.detector.border_bits = sc.border_bits;
        return sceneSession(sc, s);
      },
      "scene"_a, "out"_a,
      "The SessionOptions `nbv run --scene ... --out OUT` gives its session: the keywords of "
      "nbv.run (method, fusion, pixels, noise, ...), the scene's rig, truth, ids and tags.");

  py::class_<StageTimes>(m, "StageTimes", "Wall time per stage, seconds.")
      .def_readwrite("render", &StageTimes::render)
      .def_readwrite("detect", &StageTimes::detect)
      .def_readwrite("estimate", &StageTimes::estimate)
      .def_readwrite("plan", &StageTimes::plan)
      .def_readwrite("frame_io", &StageTimes::frame_io);
  py::class_<FrameReport>(m, "FrameReport")
      .def_readonly("result", &FrameReport::result)
      .def_readonly("planned", &FrameReport::planned)
      .def_readonly("plan", &FrameReport::plan);

  py::class_<TagTracker>(m, "TagTracker", "One eye's detection around the previous frame's tags.")
      .def(
          "nextWindows",
          [](const TagTracker& t, int w, int h) {
            std::vector<std::array<int, 4>> out;
            for (const cv::Rect& r : t.nextWindows(cv::Size(w, h)))
              out.push_back({r.x, r.y, r.width, r.height});
            return out;
          },
          "width"_a, "height"_a,
          "The windows [(x, y, w, h)] the next detection reads; [] when it reads the whole image.")
      .def(
          "detectInWindows",
          [](TagTracker& t, const py::object& image) -> std::optional<std::vector<TagDetection>> {
            py::object keep;
            const cv::Mat img = toImage(image, "image", &keep);
            py::gil_scoped_release release;
            return t.detectInWindows(img);
          },
          "image"_a, "None when a window lost its tag (then detectFull on the whole image).")
      .def(
          "detectFull",
          [](TagTracker& t, const py::object& image) {
            py::object keep;
            const cv::Mat img = toImage(image, "image", &keep);
            py::gil_scoped_release release;
            return t.detectFull(img);
          },
          "image"_a)
      .def(
          "detect",
          [](TagTracker& t, const py::object& image) {
            py::object keep;
            const cv::Mat img = toImage(image, "image", &keep);
            py::gil_scoped_release release;
            return t.detect(img);
          },
          "image"_a)
      .def("fullDetections", &TagTracker::fullDetections)
      .def("windowDetections", &TagTracker::windowDetections);

  py::class_<PySession>(m, "Session",
                        "One localization session (nbv run / replay): detect, then processFrame.")
      .def(py::init([](const SessionOptions& o) {
             std::string why;
             if (!o.isValid(&why)) throwValueError(why);
             checkDetectorThreads(o.detector);
             if (!checkFrameSize(o.rig, o.detector, &why)) throwValueError(why);
             auto s = Session::create(o, &why);
             if (!s) throwOSError(why);
             return PySession{std::move(s), o.rig};
           }),
           "options"_a, "Creates out_dir, observations.csv and trajectory.csv.")
      .def(
          "detectEye",
          [](PySession& s, Eye eye, const py::object& image) {
            py::object keep;
            const cv::Mat img = sessionImage(s.rig, image, "image", &keep);
            py::gil_scoped_release release;
            return s.session->detectEye(eye, img);
          },
          "eye"_a, "image"_a)
      .def(
          "detectPair",
          [](PySession& s, const py::object& left, const py::object& right) {
            py::object kl, kr;
            const cv::Mat l = sessionImage(s.rig, left, "left", &kl);
            const cv::Mat r = sessionImage(s.rig, right, "right", &kr);
            std::vector<TagDetection> dl, dr;
            {
              py::gil_scoped_release release;
              s.session->detectPair(l, r, &dl, &dr);
            }
            return py::make_tuple(dl, dr);
          },
          "left"_a, "right"_a, "(left detections, right detections), the right on a thread.")
      .def(
          "processFrame",
          [](PySession& s, int frame, const py::object& pose, const py::object& left,
             const py::object& right, const std::vector<TagDetection>& dl,
             const std::vector<TagDetection>& dr) {
            if (frame < 0) throwValueError("frame must be >= 0, got " + std::to_string(frame));
            py::object kl, kr;
            const cv::Mat l = sessionImage(s.rig, left, "left", &kl);
            const cv::Mat r = sessionImage(s.rig, right, "right", &kr);
            const Pose2 p = toPose(pose, "pose");
            for (const auto* list : {&dl, &dr})
              for (const TagDetection& d : *list) {
                finite(d.centre.x, "a detection's centre");
                finite(d.centre.y, "a detection's centre");
              }
            FrameReport rep;
            std::string why;
            bool ok;
            {
              py::gil_scoped_release release;
              ok = s.session->processFrame(frame, p, l, r, dl, dr, &rep, &why);
            }
            if (!ok) throwOSError(why);
            return rep;
          },
          "frame"_a, "pose"_a, "left"_a, "right"_a, "detections_left"_a, "detections_right"_a,
          "Associates, fuses, logs and plans one frame observed from pose; report.plan.pose is "
          "the next pose.")
      .def(
          "finish",
          [](PySession& s, const py::object& extra) {
            std::string why;
            if (!s.session->finish(toJson(extra), &why)) throwOSError(why);
          },
          "extra"_a = py::none(), "Writes summary.json (with the dict `extra` merged in).")
      .def("estimates", [](const PySession& s) { return s.session->estimates(); })
      .def("estimateList", [](const PySession& s) { return s.session->estimateList(); })
      .def(
          "fusion",
          [](const PySession& s, std::optional<Fusion> f) -> const FusionMap* {
            if (!f) return &s.session->fusion();
            return s.session->fusion(*f);
          },
          "kind"_a = py::none(), py::return_value_policy::reference_internal,
          "The driving fusion, or the one of that kind (None when not computed).")
      .def_property_readonly(
          "times", [](PySession& s) { return &s.session->times(); },
          py::return_value_policy::reference_internal)
      .def("frames", [](const PySession& s) { return s.session->frames(); })
      .def("distance", [](const PySession& s) { return s.session->distance(); })
      .def("meanError", [](const PySession& s) { return s.session->meanError(); })
      .def("worstTrace", [](const PySession& s) { return s.session->worstTrace(); })
      .def("meanTrace", [](const PySession& s) { return s.session->meanTrace(); })
      .def("minFovConstraint", [](const PySession& s) { return s.session->minFovConstraint(); })
      .def("rejections", [](const PySession& s) { return s.session->rejections(); })
      .def("rejectionsWithFusion",
           [](const PySession& s) { return s.session->rejectionsWithFusion(); })
      .def(
          "tracker", [](PySession& s, Eye eye) { return &s.session->tracker(eye); }, "eye"_a,
          py::return_value_policy::reference_internal)
      .def("fullDetections", [](const PySession& s) { return s.session->fullDetections(); })
      .def("windowDetections", [](const PySession& s) { return s.session->windowDetections(); });
}

}  // namespace nbv::python
