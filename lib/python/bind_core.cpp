// nbv::core from Python: poses, the rig, triangulation and its covariance (eq. 1, 7), the
// fusions (kalman eq. 3-6, cells, subpixel) and the planners (eq. 8-19).
#include <sstream>

#include "convert.hpp"
#include "nbv/filter/cell_fusion.hpp"
#include "nbv/filter/fusion.hpp"
#include "nbv/filter/subpixel_fusion.hpp"
#include "nbv/filter/target_estimate.hpp"
#include "nbv/planning/nbv.hpp"
#include "nbv/planning/planner.hpp"
#include "nbv/stereo/detector_noise.hpp"
#include "nbv/stereo/stereo_rig.hpp"

namespace nbv::python {
namespace {

using namespace pybind11::literals;

void checkRig(const StereoRig& rig) {
  std::string why;
  if (!rig.isValid(&why)) throwValueError("rig: " + why);
}

void checkPixelNoise(const PixelNoise& n) {
  if (!(n.sigma_left > 0.0) || !(n.sigma_right > 0.0) || !std::isfinite(n.sigma_left) ||
      !std::isfinite(n.sigma_right)) {
    std::ostringstream os;
    os << "the pixel noise sigmas must be positive and finite, got " << n.sigma_left << ", "
       << n.sigma_right;
    throwValueError(os.str());
  }
}

void checkDetectorNoise(const DetectorNoise& n) {
  std::string why;
  if (!n.isValid(&why)) throwValueError("detector noise: " + why);
}

/// The most a column may be from the image and still be a measurement (it keeps floor(u) and the
/// cells' arithmetic far inside double and int range).
constexpr double kMaxColumnPx = 1e9;

double column(double u, const char* name) {
  finite(u, name);
  if (std::abs(u) > kMaxColumnPx) {
    std::ostringstream os;
    os << name << " " << u << " px is beyond +-" << kMaxColumnPx << " px";
    throwValueError(os.str());
  }
  return u;
}

void checkObservation(const Observation& o) {
  finite(o.pose.r.x(), "observation pose x");
  finite(o.pose.r.y(), "observation pose y");
  finite(o.pose.theta, "observation pose theta");
  column(o.m.u_left, "u_left");
  column(o.m.u_right, "u_right");
  column(o.m.x_left, "x_left");
  column(o.m.x_right, "x_right");
  const double* parts[] = {o.m.p_cam.data(), o.m.x_G.data(), o.m.U_G.data()};
  const int sizes[] = {2, 2, 4};
  for (int k = 0; k < 3; ++k)
    for (int i = 0; i < sizes[k]; ++i) finite(parts[k][i], "the observation's measurement");
}

StereoMeasurement measure(const StereoRig& rig, const PixelNoise& noise, const Pose2& pose,
                          double u_left, double u_right) {
  checkRig(rig);
  checkPixelNoise(noise);
  std::string why;
  const auto m =
      measureColumns(rig, noise, pose, column(u_left, "u_left"), column(u_right, "u_right"), &why);
  if (!m) throwValueError(why);
  return *m;
}

std::vector<TargetEstimate> checkedEstimates(const std::vector<TargetEstimate>& e) {
  if (e.empty()) throwValueError("the planner needs at least one estimate, got none");
  for (const TargetEstimate& t : e) {
    for (int i = 0; i < 2; ++i) finite(t.mean[i], "an estimate's mean");
    for (int i = 0; i < 4; ++i) finite(t.cov.data()[i], "an estimate's covariance");
    if (!(t.cov(0, 0) > 0.0) || !(t.cov(1, 1) > 0.0) ||
        !(t.cov(0, 0) * t.cov(1, 1) - t.cov(0, 1) * t.cov(1, 0) > 0.0))
      throwValueError("an estimate's covariance must be positive definite");
  }
  return e;
}

std::vector<TargetEstimate> estimateList(const FusionMap& f) {
  std::vector<TargetEstimate> list;
  for (const auto& [id, e] : f.estimates()) list.push_back(e);
  return list;
}

template <class E>
void bindParse(py::class_<E>& cls, std::optional<E> (*parse)(const std::string&),
               const char* what) {
  cls.def(py::init([parse, what](const std::string& name) {
            const auto v = parse(name);
            if (!v) throwValueError(std::string("unknown ") + what + " '" + name + "'");
            return *v;
          }),
          "name"_a);
  py::implicitly_convertible<py::str, E>();
}

/// An enum argument given as the enum or its name ("kalman"); ValueError naming an unknown one.
template <class E>
E enumArg(const py::object& o, std::optional<E> (*parse)(const std::string&), const char* what) {
  if (py::isinstance<py::str>(o)) {
    const std::string name = o.cast<std::string>();
    const auto v = parse(name);
    if (!v) throwValueError(std::string("unknown ") + what + " '" + name + "'");
    return *v;
  }
  try {
    return o.cast<E>();
  } catch (const py::cast_error&) {
    throwValueError(std::string(what) + " must be a name or nbv." + what + " value");
  }
}

/// nbv::toString(E) as the module's toString (the C++ name): "kalman", "centroid", ...
template <class E>
void strEnum(py::module_& m, py::enum_<E>& e) {
  (void)e;
  m.def(
      "toString", [](E v) { return std::string(toString(v)); }, "value"_a);
}

}  // namespace

void bindCore(py::module_& m) {
  m.attr("kPi") = kPi;
  m.def(
      "wrapAngle", [](double a) { return wrapAngle(finite(a, "a")); }, "a"_a,
      "Normalizes an angle to (-pi, pi].");
  m.def(
      "rotationCtoG", [](double t) { return rotationCtoG(finite(t, "theta")); }, "theta"_a,
      "R(theta) = [[sin, cos], [-cos, sin]]: camera frame to global frame.");

  py::class_<Pose2>(m, "Pose2",
                    "Camera pose: position r (m, global frame) and heading theta (rad).")
      .def(py::init([](double x, double y, double theta) {
             Pose2 p;
             p.r = Vec2(finite(x, "x"), finite(y, "y"));
             p.theta = wrapAngle(finite(theta, "theta"));
             return p;
           }),
           "x"_a = 0.0, "y"_a = 0.0, "theta"_a = 0.0)
      .def_property(
          "r", [](const Pose2& p) { return p.r; },
          [](Pose2& p, const py::object& r) { p.r = toVec2(r, "r"); })
      .def_property(
          "x", [](const Pose2& p) { return p.r.x(); },
          [](Pose2& p, double v) { p.r.x() = finite(v, "x"); })
      .def_property(
          "y", [](const Pose2& p) { return p.r.y(); },
          [](Pose2& p, double v) { p.r.y() = finite(v, "y"); })
      .def_property(
          "theta", [](const Pose2& p) { return p.theta; },
          [](Pose2& p, double v) { p.theta = wrapAngle(finite(v, "theta")); })
      .def("R_CtoG", &Pose2::R_CtoG)
      .def(
          "toGlobal",
          [](const Pose2& p, const py::object& v) { return p.toGlobal(toVec2(v, "p_cam")); },
          "p_cam"_a, "Eq. (2): R p_cam + r.")
      .def(
          "toCamera",
          [](const Pose2& p, const py::object& v) { return p.toCamera(toVec2(v, "x_global")); },
          "x_global"_a)
      .def("__iter__",
           [](const Pose2& p) { return py::iter(py::make_tuple(p.r.x(), p.r.y(), p.theta)); })
      .def("__eq__",
           [](const Pose2& a, const Pose2& b) { return a.r == b.r && a.theta == b.theta; })
      .def("__repr__", [](const Pose2& p) {
        std::ostringstream os;
        os.precision(17);
        os << "Pose2(" << p.r.x() << ", " << p.r.y() << ", " << p.theta << ")";
        return os.str();
      });

  py::enum_<Eye> eye(m, "Eye");
  eye.value("Left", Eye::Left).value("Right", Eye::Right);
  strEnum(m, eye);

  py::class_<StereoRig>(m, "StereoRig",
                        "Rectified rig (the paper's defaults: 1024x768, 70 deg, b = 5 cm).")
      .def(py::init([](int w, int h, std::optional<double> f, std::optional<double> cx,
                       std::optional<double> cy, double b) {
             StereoRig r;
             r.image_width = w;
             r.image_height = h;
             r.focal_px = f ? *f : r.focal_px;
             r.cx = cx ? *cx : 0.5 * w;
             r.cy = cy ? *cy : 0.5 * h;
             r.baseline_m = b;
             return r;
           }),
           "image_width"_a = 1024, "image_height"_a = 768, "focal_px"_a = py::none(),
           "cx"_a = py::none(), "cy"_a = py::none(), "baseline_m"_a = 0.05)
      .def_readwrite("image_width", &StereoRig::image_width)
      .def_readwrite("image_height", &StereoRig::image_height)
      .def_readwrite("focal_px", &StereoRig::focal_px)
      .def_readwrite("cx", &StereoRig::cx)
      .def_readwrite("cy", &StereoRig::cy)
      .def_readwrite("baseline_m", &StereoRig::baseline_m)
      .def("alpha", &StereoRig::alpha)
      .def("fovApexDepth", &StereoRig::fovApexDepth)
      .def("isValid", [](const StereoRig& r) { return r.isValid(); })
      .def(
          "check",
          [](const StereoRig& r, bool plausible) {
            std::string why;
            if (!(plausible ? checkPlausibleRig(r, &why) : r.isValid(&why)))
              throwValueError("rig: " + why);
          },
          "plausible"_a = false,
          "Raises ValueError with nbv's message unless isValid (plausible: checkPlausibleRig).")
      .def("__repr__", [](const StereoRig& r) {
        std::ostringstream os;
        os.precision(17);
        os << "StereoRig(image_width=" << r.image_width << ", image_height=" << r.image_height
           << ", focal_px=" << r.focal_px << ", cx=" << r.cx << ", cy=" << r.cy
           << ", baseline_m=" << r.baseline_m << ")";
        return os.str();
      });

  py::class_<PixelNoise>(m, "PixelNoise", "Pixel noise of eq. (7): Q = diag(sigma_L^2, sigma_R^2).")
      .def(py::init([](double l, std::optional<double> r) {
             PixelNoise n{l, r ? *r : l};
             checkPixelNoise(n);
             return n;
           }),
           "sigma_left"_a = 0.25, "sigma_right"_a = py::none())
      .def_readwrite("sigma_left", &PixelNoise::sigma_left)
      .def_readwrite("sigma_right", &PixelNoise::sigma_right)
      .def("Q", &PixelNoise::Q);

  m.def(
      "quantize", [](double u) { return quantize(column(u, "u")); }, "u"_a,
      "floor(u) + 0.5: the centre of the pixel holding column u.");
  py::class_<StereoColumns>(m, "StereoColumns")
      .def_readonly("u_left", &StereoColumns::u_left)
      .def_readonly("u_right", &StereoColumns::u_right)
      .def("__iter__",
           [](const StereoColumns& c) { return py::iter(py::make_tuple(c.u_left, c.u_right)); });
  m.def(
      "project",
      [](const StereoRig& rig, const py::object& p) {
        checkRig(rig);
        const Vec2 pc = toVec2(p, "p_cam");
        if (!(pc.y() > 0.0)) throwValueError("p_cam must be in front of the rig (z > 0)");
        return project(rig, pc);
      },
      "rig"_a, "p_cam"_a, "Continuous columns u_L, u_R of a camera-frame point (x, z).");
  m.def(
      "inCommonView",
      [](const StereoRig& rig, const py::object& p, double margin) {
        checkRig(rig);
        return inCommonView(rig, toVec2(p, "p_cam"), finite(margin, "margin_px"));
      },
      "rig"_a, "p_cam"_a, "margin_px"_a = 0.0);
  m.def(
      "triangulate",
      [](const StereoRig& rig, double xl, double xr) {
        checkRig(rig);
        Mat2 J;
        std::string why;
        const auto p = triangulate(rig, column(xl, "x_left"), column(xr, "x_right"), &J, &why);
        if (!p) throwValueError(why);
        return py::make_tuple(*p, J);
      },
      "rig"_a, "x_left"_a, "x_right"_a,
      "Eq. (1): (p, J), p = [b (x_L + x_R) / 2d, b f / d] and J = dp/d(x_L, x_R); ValueError for "
      "d <= 0.");
  m.def(
      "cameraCovariance",
      [](const py::object& J, const PixelNoise& noise) {
        checkPixelNoise(noise);
        return cameraCovariance(toMat2(J, "J_p_x"), noise);
      },
      "J_p_x"_a, "noise"_a = PixelNoise{}, "Eq. (7) in the camera frame: J Q J^T.");
  m.def(
      "covarianceAt",
      [](const StereoRig& rig, const PixelNoise& noise, const py::object& p) {
        checkRig(rig);
        checkPixelNoise(noise);
        const Vec2 pc = toVec2(p, "p_cam");
        if (!(pc.y() > 0.0)) throwValueError("p_cam must be in front of the rig (z > 0)");
        return covarianceAt(rig, noise, pc);
      },
      "rig"_a, "noise"_a, "p_cam"_a);

  py::class_<StereoMeasurement>(m, "StereoMeasurement",
                                "One triangulated target: columns, eq. (1), eq. (2), eq. (7).")
      .def(py::init<>())
      .def_readwrite("u_left", &StereoMeasurement::u_left)
      .def_readwrite("u_right", &StereoMeasurement::u_right)
      .def_readwrite("x_left", &StereoMeasurement::x_left)
      .def_readwrite("x_right", &StereoMeasurement::x_right)
      .def_property(
          "p_cam", [](const StereoMeasurement& s) { return s.p_cam; },
          [](StereoMeasurement& s, const py::object& v) { s.p_cam = toVec2(v, "p_cam"); })
      .def_property(
          "x_G", [](const StereoMeasurement& s) { return s.x_G; },
          [](StereoMeasurement& s, const py::object& v) { s.x_G = toVec2(v, "x_G"); })
      .def_property(
          "U_G", [](const StereoMeasurement& s) { return s.U_G; },
          [](StereoMeasurement& s, const py::object& v) { s.U_G = toMat2(v, "U_G"); });
  m.def(
      "measureColumns",
      [](const StereoRig& rig, const PixelNoise& noise, const py::object& pose, double ul,
         double ur) { return measure(rig, noise, toPose(pose, "pose"), ul, ur); },
      "rig"_a, "noise"_a, "pose"_a, "u_left"_a, "u_right"_a,
      "Quantizes the columns, triangulates (eq. 1) and propagates eq. (7) to the global frame "
      "(eq. 2); ValueError for a disparity <= 0.");

  // --- the fusions -----------------------------------------------------------------------------
  py::class_<TargetEstimate>(m, "TargetEstimate", "A fused estimate: mean (m), cov (m^2), updates.")
      .def(py::init([](const py::object& mean, const py::object& cov, int updates) {
             TargetEstimate e;
             e.mean = toVec2(mean, "mean");
             e.cov = toMat2(cov, "cov");
             e.updates = updates;
             return e;
           }),
           "mean"_a, "cov"_a, "updates"_a = 1)
      .def_property(
          "mean", [](const TargetEstimate& e) { return e.mean; },
          [](TargetEstimate& e, const py::object& v) { e.mean = toVec2(v, "mean"); })
      .def_property(
          "cov", [](const TargetEstimate& e) { return e.cov; },
          [](TargetEstimate& e, const py::object& v) { e.cov = toMat2(v, "cov"); })
      .def_readwrite("updates", &TargetEstimate::updates)
      .def("__repr__", [](const TargetEstimate& e) {
        std::ostringstream os;
        os.precision(17);
        os << "TargetEstimate(mean=[" << e.mean.x() << ", " << e.mean.y() << "], cov=[["
           << e.cov(0, 0) << ", " << e.cov(0, 1) << "], [" << e.cov(1, 0) << ", " << e.cov(1, 1)
           << "]], updates=" << e.updates << ")";
        return os.str();
      });
  m.def(
      "fuse",
      [](const TargetEstimate& prior, const py::object& z, const py::object& U) {
        return fuse(prior, toVec2(z, "z"), toMat2(U, "U_meas"));
      },
      "prior"_a, "z"_a, "U_meas"_a, "Eq. (3)-(6).");
  m.def(
      "fusedCovariance",
      [](const py::object& a, const py::object& b) {
        return fusedCovariance(toMat2(a, "U_prior"), toMat2(b, "U_meas"));
      },
      "U_prior"_a, "U_meas"_a);
  m.def(
      "nees",
      [](const py::object& e, const py::object& P) {
        return nees(toVec2(e, "error"), toMat2(P, "P"));
      },
      "error"_a, "P"_a);
  m.attr("kNeesBound") = kNeesBound;
  m.attr("kNees95") = kNees95;

  py::enum_<Fusion> fusion_enum(m, "Fusion");
  fusion_enum.value("Kalman", Fusion::Kalman)
      .value("Cells", Fusion::Cells)
      .value("Subpixel", Fusion::Subpixel);
  strEnum(m, fusion_enum);
  bindParse(fusion_enum, &parseFusion, "fusion");

  py::class_<TargetSet>(m, "TargetSet", "A set-membership fusion's set (global frame).")
      .def_property_readonly(
          "polygon",
          [](const TargetSet& s) {
            Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor> p(
                static_cast<Eigen::Index>(s.polygon.size()), 2);
            for (std::size_t i = 0; i < s.polygon.size(); ++i)
              p.row(static_cast<Eigen::Index>(i)) = s.polygon[i].transpose();
            return p;
          },
          "(N, 2) counter-clockwise vertices")
      .def_readonly("area_m2", &TargetSet::area_m2)
      .def_readonly("empty_recoveries", &TargetSet::empty_recoveries)
      .def_readonly("far_bounded", &TargetSet::far_bounded)
      .def_readonly("margin_px", &TargetSet::margin_px)
      .def(
          "contains",
          [](const TargetSet& s, const py::object& x, double tol) {
            return s.contains(toVec2(x, "x"), finite(tol, "tol"));
          },
          "x"_a, "tol"_a = 1e-10);

  py::class_<CellOptions>(m, "CellOptions")
      .def(py::init([](double margin, double range) {
             CellOptions o;
             o.margin_px = margin;
             o.max_range_m = range;
             return o;
           }),
           "margin_px"_a = 0.0, "max_range_m"_a = 50.0)
      .def_readwrite("margin_px", &CellOptions::margin_px)
      .def_readwrite("max_range_m", &CellOptions::max_range_m)
      .def_readwrite("max_vertices", &CellOptions::max_vertices)
      .def_readwrite("history", &CellOptions::history)
      .def_readwrite("recovery_widen_px", &CellOptions::recovery_widen_px)
      .def("isValid", [](const CellOptions& o) { return o.isValid(); });

  py::class_<EyeNoise>(m, "EyeNoise")
      .def(py::init<>())
      .def_readwrite("mean_px", &EyeNoise::mean_px)
      .def_readwrite("sigma_ar_px", &EyeNoise::sigma_ar_px)
      .def_readwrite("phi", &EyeNoise::phi)
      .def_readwrite("sigma_white_px", &EyeNoise::sigma_white_px);
  py::class_<DetectorNoise>(m, "DetectorNoise",
                            "The detector noise model (N1)-(N2) of the subpixel fusion.")
      .def(py::init<>())
      .def_readwrite("left", &DetectorNoise::left)
      .def_readwrite("right", &DetectorNoise::right)
      .def_readwrite("sigma_bias_px", &DetectorNoise::sigma_bias_px)
      .def_readwrite("phi_bias", &DetectorNoise::phi_bias)
      .def_readwrite("step_image_px", &DetectorNoise::step_image_px)
      .def_readwrite("clock_half_size_m", &DetectorNoise::clock_half_size_m)
      .def_static(
          "white", [](double s) { return DetectorNoise::white(finite(s, "sigma_px")); },
          "sigma_px"_a)
      .def_static("libraryEdges", &DetectorNoise::libraryEdges)
      .def("isValid", [](const DetectorNoise& n) { return n.isValid(); });

  py::enum_<BiasHandling>(m, "BiasHandling")
      .value("Estimate", BiasHandling::Estimate)
      .value("Consider", BiasHandling::Consider);
  py::class_<SubpixelOptions>(m, "SubpixelOptions")
      .def(py::init<>())
      .def_readwrite("bias", &SubpixelOptions::bias)
      .def_readwrite("max_iterations", &SubpixelOptions::max_iterations)
      .def_readwrite("convergence_m", &SubpixelOptions::convergence_m);

  py::class_<Observation>(m, "Observation",
                          "One stereo observation of one target: pose, measurement, frame.")
      .def(py::init([](const py::object& pose, const StereoMeasurement& s, int frame) {
             return Observation{toPose(pose, "pose"), s, frame};
           }),
           "pose"_a, "m"_a, "frame"_a = -1)
      .def_readwrite("pose", &Observation::pose)
      .def_readwrite("m", &Observation::m)
      .def_readwrite("frame", &Observation::frame);

  py::class_<FusionMap>(m, "FusionMap", "Per-target estimates of one fusion, keyed by target id.")
      .def("kind", &FusionMap::kind)
      .def(
          "update",
          [](FusionMap& f, int id, const Observation& o) {
            checkObservation(o);
            return f.update(id, o);
          },
          "id"_a, "obs"_a, "Fuses one observation of target id; returns its estimate after it.")
      .def("rejected", &FusionMap::rejected)
      .def("lastRejection", &FusionMap::lastRejection)
      .def(
          "find",
          [](const FusionMap& f, int id) -> std::optional<TargetEstimate> {
            const TargetEstimate* e = f.find(id);
            return e ? std::optional<TargetEstimate>(*e) : std::nullopt;
          },
          "id"_a)
      .def("estimates", &FusionMap::estimates, "{id: TargetEstimate}")
      .def(
          "estimate",
          [](const FusionMap& f, int id) -> Vec2 {
            const TargetEstimate* e = f.find(id);
            if (!e) throw py::key_error("no estimate of target " + std::to_string(id));
            return e->mean;
          },
          "id"_a, "The estimate's mean (KeyError for an unknown id).")
      .def(
          "covariance",
          [](const FusionMap& f, int id) -> Mat2 {
            const TargetEstimate* e = f.find(id);
            if (!e) throw py::key_error("no estimate of target " + std::to_string(id));
            return e->cov;
          },
          "id"_a, "The estimate's covariance (KeyError for an unknown id).")
      .def("estimateList", &estimateList, "The estimates in id order (what the planner takes).")
      .def("ids",
           [](const FusionMap& f) {
             std::vector<int> ids;
             for (const auto& [id, e] : f.estimates()) ids.push_back(id);
             return ids;
           })
      .def("empty", &FusionMap::empty)
      .def("size", &FusionMap::size)
      .def("__len__", &FusionMap::size)
      .def("setOf", &FusionMap::setOf, "id"_a,
           "The set of target id (cells), None for the other fusions or an unknown id.")
      .def(
          "predictCovariance",
          [](const FusionMap& f, int id, const py::object& pose) {
            return f.predictCovariance(id, toPose(pose, "pose"));
          },
          "id"_a, "pose"_a);

  py::class_<KalmanFusion, FusionMap>(m, "KalmanFusion", "The paper's filter, eq. (3)-(6).")
      .def(py::init([](const StereoRig& rig, const PixelNoise& noise) {
             checkRig(rig);
             checkPixelNoise(noise);
             return std::make_unique<KalmanFusion>(rig, noise);
           }),
           "rig"_a = StereoRig{}, "noise"_a = PixelNoise{});
  py::class_<CellFusion, FusionMap>(m, "CellFusion", "The quantization-cell intersection.")
      .def(py::init([](const StereoRig& rig, const CellOptions& o) {
             checkRig(rig);
             std::string why;
             if (!o.isValid(&why)) throwValueError(why);
             return std::make_unique<CellFusion>(rig, o);
           }),
           "rig"_a = StereoRig{}, "options"_a = CellOptions{});
  py::class_<SubpixelFusionMap, FusionMap>(m, "SubpixelFusionMap",
                                           "The sub-pixel fusion of the continuous columns.")
      .def(py::init([](const StereoRig& rig, const DetectorNoise& noise, const SubpixelOptions& o) {
             checkRig(rig);
             checkDetectorNoise(noise);
             std::string why;
             if (!o.isValid(&why)) throwValueError(why);
             return std::make_unique<SubpixelFusionMap>(rig, noise, o);
           }),
           "rig"_a = StereoRig{}, "noise"_a = DetectorNoise{}, "options"_a = SubpixelOptions{});
  m.def(
      "makeFusion",
      [](const py::object& kind, const StereoRig& rig, const CellOptions& cells,
         const DetectorNoise& noise, const PixelNoise& pixel) {
        const Fusion f = enumArg<Fusion>(kind, &parseFusion, "fusion");
        checkRig(rig);
        checkPixelNoise(pixel);
        checkDetectorNoise(noise);
        std::string why;
        if (!cells.isValid(&why)) throwValueError(why);
        return makeFusion(f, rig, cells, noise, pixel);
      },
      "fusion"_a, "rig"_a = StereoRig{}, "cells"_a = CellOptions{}, "noise"_a = DetectorNoise{},
      "pixel"_a = PixelNoise{});

  // --- the planners ----------------------------------------------------------------------------
  py::enum_<Objective> objective(m, "Objective");
  objective.value("Supremum", Objective::Supremum).value("Centroid", Objective::Centroid);
  strEnum(m, objective);
  bindParse(objective, &parseObjective, "objective");
  py::enum_<Method> method(m, "Method");
  method.value("Supremum", Method::Supremum)
      .value("Centroid", Method::Centroid)
      .value("Circle", Method::Circle)
      .value("Straight", Method::Straight)
      .value("Oracle", Method::Oracle);
  strEnum(m, method);
  bindParse(method, &parseMethod, "method");
  py::enum_<Prediction> prediction(m, "Prediction");
  prediction.value("Fusion", Prediction::Fusion).value("Paper", Prediction::Paper);
  strEnum(m, prediction);
  bindParse(prediction, &parsePrediction, "prediction");
  py::enum_<FlowMode> flow(m, "FlowMode");
  flow.value("Paper", FlowMode::Paper).value("ConstantSpeed", FlowMode::ConstantSpeed);
  strEnum(m, flow);
  bindParse(flow, &parseFlowMode, "flow mode");
  m.def("parseMethod", [](const std::string& s) {
    const auto v = parseMethod(s);
    if (!v) throwValueError("unknown method '" + s + "'");
    return *v;
  });
  m.def("parseFusion", [](const std::string& s) {
    const auto v = parseFusion(s);
    if (!v) throwValueError("unknown fusion '" + s + "'");
    return *v;
  });
  m.def("defaultRho", &defaultRho, "fusion"_a);
  m.attr("kPaperRho") = kPaperRho;

  py::class_<FlowOptions>(m, "FlowOptions", "Eq. (14) integration.")
      .def(py::init<>())
      .def_readwrite("rho", &FlowOptions::rho)
      .def_readwrite("max_travel_m", &FlowOptions::max_travel_m)
      .def_readwrite("dt", &FlowOptions::dt)
      .def_readwrite("max_substeps", &FlowOptions::max_substeps)
      .def_readwrite("realized_m", &FlowOptions::realized_m);
  py::class_<PlannerOptions>(m, "PlannerOptions")
      .def(py::init<>())
      .def_readwrite("rig", &PlannerOptions::rig)
      .def_readwrite("noise", &PlannerOptions::noise)
      .def_readwrite("prediction", &PlannerOptions::prediction)
      .def_readwrite("flow_mode", &PlannerOptions::flow_mode)
      .def_readwrite("flow_margin_px", &PlannerOptions::flow_margin_px)
      .def_readwrite("lookahead_steps", &PlannerOptions::lookahead_steps)
      .def_readwrite("trim", &PlannerOptions::trim)
      .def_readwrite("step_m", &PlannerOptions::step_m)
      .def_readwrite("flow", &PlannerOptions::flow)
      .def_readwrite("baseline_step_m", &PlannerOptions::baseline_step_m)
      .def_readwrite("oracle_objective", &PlannerOptions::oracle_objective)
      .def_readwrite("oracle_rings", &PlannerOptions::oracle_rings)
      .def_readwrite("oracle_directions", &PlannerOptions::oracle_directions)
      .def_readwrite("oracle_headings", &PlannerOptions::oracle_headings)
      .def_readwrite("oracle_margin_px", &PlannerOptions::oracle_margin_px)
      .def("isValid", [](const PlannerOptions& o) { return o.isValid(); });
  py::class_<PlanResult>(m, "PlanResult", "What a planner decided at one observation.")
      .def_readonly("pose", &PlanResult::pose, "the pose to observe from next (the flow's)")
      .def_readonly("p_nbv", &PlanResult::p_nbv, "the next best view p_o,k+1 (camera frame)")
      .def_readonly("predicted_trace", &PlanResult::predicted_trace)
      .def_readonly("travel_m", &PlanResult::travel_m)
      .def_readonly("min_g", &PlanResult::min_g);
  py::class_<Planner>(m, "Planner")
      .def(
          "plan",
          [](Planner& p, const py::object& pose, const std::vector<TargetEstimate>& estimates,
             const FusionMap* fusion) {
            if (fusion && fusion->size() != estimates.size())
              throwValueError("estimates must be the fusion's, one per id (" +
                              std::to_string(fusion->size()) + "), got " +
                              std::to_string(estimates.size()));
            return p.plan(toPose(pose, "pose"), checkedEstimates(estimates), fusion);
          },
          "pose"_a, "estimates"_a, "fusion"_a = nullptr,
          "Decides the next pose from the current one and the estimates (non-empty); `fusion`, "
          "when given, made them (estimates[k] of its k-th id) and predicts the views.")
      .def(
          "plan",
          [](Planner& p, const py::object& pose, const FusionMap& fusion) {
            return p.plan(toPose(pose, "pose"), checkedEstimates(estimateList(fusion)), &fusion);
          },
          "pose"_a, "fusion"_a, "The same with the fusion's estimates in id order.");
  m.def(
      "makePlanner",
      [](const py::object& kind, const PlannerOptions& o) {
        const Method method_ = enumArg<Method>(kind, &parseMethod, "method");
        std::string why;
        if (!o.isValid(&why)) throwValueError(why);
        checkRig(o.rig);
        checkPixelNoise(o.noise);
        return makePlanner(method_, o);
      },
      "method"_a, "options"_a = PlannerOptions{});
  m.def(
      "fusedTrace",
      [](const StereoRig& rig, const PixelNoise& noise, const py::object& prior,
         const py::object& R, const py::object& p) {
        checkRig(rig);
        checkPixelNoise(noise);
        const Vec2 pc = toVec2(p, "p_cam");
        if (!(pc.y() > 0.0)) throwValueError("p_cam must be in front of the rig (z > 0)");
        Vec2 grad;
        const double h =
            fusedTrace(rig, noise, toMat2(prior, "prior_G"), toMat2(R, "R_CtoG"), pc, &grad);
        return py::make_tuple(h, grad);
      },
      "rig"_a, "noise"_a, "prior_G"_a, "R_CtoG"_a, "p_cam"_a, "Eq. (8) and its gradient eq. (10).");
  m.def(
      "nextBestView",
      [](const StereoRig& rig, const PixelNoise& noise, const py::object& prior,
         const py::object& R, const py::object& p, double step) {
        checkRig(rig);
        checkPixelNoise(noise);
        const Vec2 pc = toVec2(p, "p_cam");
        if (!(pc.y() > 0.0)) throwValueError("p_cam must be in front of the rig (z > 0)");
        if (!(finite(step, "max_step") > 0.0)) throwValueError("max_step must be positive");
        return nextBestView(rig, noise, toMat2(prior, "prior_G"), toMat2(R, "R_CtoG"), pc, step);
      },
      "rig"_a, "noise"_a, "prior_G"_a, "R_CtoG"_a, "p_cam"_a, "max_step"_a = 1e-4, "Eq. (9).");
}

}  // namespace nbv::python
