// The Python module `nbv`: the checks at its boundary (convert.hpp) and the module itself.
#include <cmath>
#include <cstring>
#include <filesystem>
#include <sstream>

#include "convert.hpp"
#include "nbv/detect/apriltag_detector.hpp"

namespace nbv::python {

void throwValueError(const std::string& message) {
  throw py::value_error(message);
}

void throwOSError(const std::string& message) {
  PyErr_SetString(PyExc_OSError, message.c_str());
  throw py::error_already_set();
}

void throwRuntimeError(const std::string& message) {
  throw std::runtime_error(message);
}

double finite(double v, const char* name) {
  if (!std::isfinite(v)) {
    std::ostringstream os;
    os << name << " must be finite, got " << v;
    throwValueError(os.str());
  }
  return v;
}

namespace {

std::string shapeOf(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i)
    s += (i ? ", " : "") + std::to_string(a.shape(i)) + (a.ndim() == 1 ? "," : "");
  return s + ")";
}

/// A float64 array from an array-like of real numbers (bool, int, uint, float dtypes).
py::array_t<double, py::array::c_style | py::array::forcecast> realArray(const py::handle& o,
                                                                         const char* name) {
  if (o.is_none()) throwValueError(std::string(name) + " must be an array of numbers, got None");
  py::array a;
  try {
    a = py::array::ensure(o);
  } catch (const py::error_already_set&) {
  }
  if (!a) throwValueError(std::string(name) + " must be an array of numbers");
  const char kind = a.dtype().kind();
  if (kind != 'b' && kind != 'i' && kind != 'u' && kind != 'f')
    throwValueError(std::string(name) + " must hold real numbers, got dtype " +
                    std::string(py::str(a.dtype())));
  return py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(a);
}

void checkFinite(const double* v, py::ssize_t n, const char* name) {
  for (py::ssize_t i = 0; i < n; ++i)
    if (!std::isfinite(v[i])) {
      std::ostringstream os;
      os << name << " must be finite, got " << v[i] << " at index " << i;
      throwValueError(os.str());
    }
}

}  // namespace

Vec2 toVec2(const py::handle& o, const char* name) {
  const auto a = realArray(o, name);
  if (a.size() != 2 || a.ndim() > 2 || (a.ndim() == 2 && a.shape(0) != 2 && a.shape(1) != 2))
    throwValueError(std::string(name) + " must have 2 entries (shape (2,)), got shape " +
                    shapeOf(a));
  checkFinite(a.data(), 2, name);
  return Vec2(a.data()[0], a.data()[1]);
}

Mat2 toMat2(const py::handle& o, const char* name) {
  const auto a = realArray(o, name);
  if (a.ndim() != 2 || a.shape(0) != 2 || a.shape(1) != 2)
    throwValueError(std::string(name) + " must have shape (2, 2), got shape " + shapeOf(a));
  checkFinite(a.data(), 4, name);
  Mat2 M;
  M << a.data()[0], a.data()[1], a.data()[2], a.data()[3];
  return M;
}

std::vector<Vec2> toPoints(const py::handle& o, const char* name, bool allow_empty) {
  const auto a = realArray(o, name);
  const bool empty = a.size() == 0;
  if (!(empty && allow_empty) && (a.ndim() != 2 || a.shape(1) != 2))
    throwValueError(std::string(name) + " must have shape (N, 2), got shape " + shapeOf(a));
  if (empty && !allow_empty) throwValueError(std::string(name) + " must not be empty");
  checkFinite(a.data(), a.size(), name);
  std::vector<Vec2> points;
  for (py::ssize_t i = 0; i + 1 < a.size(); i += 2)
    points.emplace_back(a.data()[i], a.data()[i + 1]);
  return points;
}

Pose2 toPose(const py::handle& o, const char* name) {
  if (py::isinstance<Pose2>(o)) return o.cast<Pose2>();
  const auto a = realArray(o, name);
  if (a.ndim() != 1 || a.size() != 3)
    throwValueError(std::string(name) +
                    " must be a Pose2 or (x, y, theta) (3 numbers), got shape " + shapeOf(a));
  checkFinite(a.data(), 3, name);
  Pose2 p;
  p.r = Vec2(a.data()[0], a.data()[1]);
  p.theta = wrapAngle(a.data()[2]);
  return p;
}

cv::Mat toImage(const py::handle& o, const char* name, py::object* keep) {
  if (!py::isinstance<py::array>(o))
    throwValueError(std::string(name) + " must be a numpy array of dtype uint8");
  const auto a = py::reinterpret_borrow<py::array>(o);
  if (!a.dtype().is(py::dtype::of<std::uint8_t>()))
    throwValueError(std::string(name) + " must have dtype uint8 (8-bit grey or BGR), got " +
                    std::string(py::str(a.dtype())));
  const bool grey = a.ndim() == 2 || (a.ndim() == 3 && a.shape(2) == 1);
  if (!grey && !(a.ndim() == 3 && (a.shape(2) == 3 || a.shape(2) == 4)))
    throwValueError(std::string(name) + " must have shape (H, W) or (H, W, 3|4), got shape " +
                    shapeOf(a));
  if (a.shape(0) < 1 || a.shape(1) < 1)
    throwValueError(std::string(name) + " is empty (shape " + shapeOf(a) + ")");
  if (a.shape(0) > (1 << 16) || a.shape(1) > (1 << 16))
    throwValueError(std::string(name) + " is too large (shape " + shapeOf(a) + ")");
  auto c = py::array_t<std::uint8_t, py::array::c_style>::ensure(a);
  if (!c) throwValueError(std::string(name) + ": cannot be made contiguous");
  const int channels = a.ndim() == 3 ? static_cast<int>(a.shape(2)) : 1;
  cv::Mat m(static_cast<int>(a.shape(0)), static_cast<int>(a.shape(1)), CV_8UC(channels),
            const_cast<std::uint8_t*>(c.data()));
  *keep = std::move(c);
  return m;
}

py::array imageToArray(const cv::Mat& image) {
  if (image.empty()) return py::array_t<std::uint8_t>(std::vector<py::ssize_t>{0, 0});
  if (image.depth() != CV_8U) throwRuntimeError("internal: image is not 8-bit");
  const int ch = image.channels();
  std::vector<py::ssize_t> shape{image.rows, image.cols};
  if (ch > 1) shape.push_back(ch);
  py::array_t<std::uint8_t> out(shape);
  const std::size_t row = static_cast<std::size_t>(image.cols) * static_cast<std::size_t>(ch);
  for (int r = 0; r < image.rows; ++r)
    std::memcpy(out.mutable_data() + static_cast<std::size_t>(r) * row, image.ptr(r), row);
  return std::move(out);
}

}  // namespace nbv::python

PYBIND11_MODULE(nbv, m) {
  namespace py = pybind11;
  namespace np = nbv::python;
  m.doc() =
      "nbv: active target localization with a stereo camera (AprilTag detection, triangulation "
      "with covariance, fusion, next-best-view planning, the closed loop on OSMesa renders). "
      "Objects and functions carry the C++ names of lib/nbv/; arrays are numpy float64 "
      "(images uint8). See lib/doc/python.md.";
  m.attr("__version__") = "0.1.0";
  // pybind11 initializes its numpy API on first use, in a function-local static whose
  // initializer imports numpy: a first use on two threads at once (images returned from both
  // eyes) deadlocked on that static's guard. Done here, once, under the import's GIL.
  py::array_t<double> warm_up(std::vector<py::ssize_t>{1});
  (void)warm_up;
  // nbv's file errors from the standard library (a folder that cannot be created) are OSError.
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const std::filesystem::filesystem_error& e) {
      PyErr_SetString(PyExc_OSError, e.what());
    }
  });
  // As nbv's main does: the detector's per-call buffers stay in the heap (a process-wide glibc
  // allocator setting; lib/doc/performance.md measured -15% CPU per frame of the loop).
  nbv::keepDetectorBuffersInTheHeap();
  np::bindCore(m);
  np::bindVision(m);
  np::bindSession(m);
  np::bindRuns(m);
}
