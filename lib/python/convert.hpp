// The boundary of the Python module: every value that comes from Python is checked here (shape,
// dtype, finiteness, emptiness) before it reaches the library, which asserts or assumes valid
// input; nbv's failures (`why`) become Python exceptions with nbv's messages.
#pragma once

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "nbv/geometry/pose2.hpp"

namespace nbv::python {

namespace py = pybind11;

/// ValueError (a value nbv refuses), OSError (a file or folder), RuntimeError (a computation that
/// failed), each with nbv's message.
[[noreturn]] void throwValueError(const std::string& message);
[[noreturn]] void throwOSError(const std::string& message);
[[noreturn]] void throwRuntimeError(const std::string& message);

/// v itself when finite; ValueError "<name> must be finite, got nan" otherwise.
double finite(double v, const char* name);

/// A 2-vector from any array-like of 2 real numbers (list, tuple, ndarray of any real dtype),
/// every entry finite; ValueError naming `name`, the shape or the value otherwise.
Vec2 toVec2(const py::handle& o, const char* name);
/// A 2x2 matrix from any array-like of shape (2, 2), every entry finite.
Mat2 toMat2(const py::handle& o, const char* name);
/// An (N, 2) array of finite points (N may be 0 when allow_empty).
std::vector<Vec2> toPoints(const py::handle& o, const char* name, bool allow_empty = true);

/// A pose from a Pose2 or any array-like (x, y, theta), finite; theta is wrapped to (-pi, pi].
Pose2 toPose(const py::handle& o, const char* name);

/// An 8-bit image from a numpy array: dtype uint8, shape (H, W) or (H, W, C) with C in 1, 3, 4,
/// both sides >= 1. *keep holds a C-contiguous array the returned cv::Mat points into (no copy
/// when the input already is one); it must outlive the cv::Mat.
cv::Mat toImage(const py::handle& o, const char* name, py::object* keep);
/// A copy of an 8-bit image (CV_8UC1 -> (H, W), CV_8UC3 -> (H, W, 3)) as a numpy array.
py::array imageToArray(const cv::Mat& image);

/// The most AprilTag worker threads per eye (the app's --detector-threads range).
constexpr int kMaxDetectorThreads = 64;
/// ValueError unless options.threads is in [1, kMaxDetectorThreads].
template <class Options>
void checkDetectorThreads(const Options& options) {
  if (options.threads < 1 || options.threads > kMaxDetectorThreads)
    throwValueError("the detector's threads must be in [1, " + std::to_string(kMaxDetectorThreads) +
                    "], got " + std::to_string(options.threads));
}

/// Module sections (one source file each).
void bindCore(py::module_& m);     // geometry, rig, triangulation, fusions, planner
void bindVision(py::module_& m);   // rig files, scenes, detector, renderer, pair detection
void bindSession(py::module_& m);  // the session of run/replay, its trackers
void bindRuns(py::module_& m);     // run, study, simulate

}  // namespace nbv::python
