// The estimation options of `nbv run` / `nbv study` as Python keyword arguments, turned into the
// library's SessionOptions exactly as the app's SessionArgs::apply does (app/arg_groups.cpp), so
// that nbv.run(...) and `nbv run ...` given the same values compute the same.
#pragma once

#include <optional>
#include <string>

#include "convert.hpp"
#include "nbv/pipeline/session.hpp"
#include "nbv/scene/scene.hpp"

namespace nbv::python {

/// The keyword names, with the app's defaults (their option: --method, --fusion, --pixels,
/// --noise, --cell-margin-px, --step-mm, --sigma-px, --rho, --flow, --prediction, --decimate,
/// --detector-threads, --full-frame, --no-fit-edges, --family, --border-bits, --dump-frames).
struct SessionKeywords {
  std::string method = "centroid", fusion = "subpixel", pixels = "subpixel";
  std::string noise;  ///< a noise file ("" = built-in)
  double cell_margin_px = kDetectedCellMarginPx, step_mm = 0.1, sigma_px = 0.25;
  std::optional<double> rho;  ///< none: the fusion's default
  std::string flow = "paper", prediction = "paper";
  double decimate = 1.0;
  int detector_threads = 1, dump_frames = 0;
  bool full_frame = false, no_fit_edges = false;
  std::optional<std::string> family;
  std::optional<int> border_bits;
};

/// Takes the keywords above out of *kwargs (removing them); the others are left.
SessionKeywords takeSessionKeywords(py::dict* kwargs);
/// TypeError naming the first keyword left in kwargs (an unknown one).
void refuseUnknown(const py::dict& kwargs, const char* function);

/// SessionArgs::apply(command) with these values: ValueError with the app's message (in terms of
/// the keyword names) when a value is refused. out_dir is `out`.
SessionOptions sessionOptions(const SessionKeywords& k, const std::string& command,
                              const std::string& out);

/// The family and border of the tags: the keywords' when given, else the scene's (run: the
/// renderer draws them, the detector decodes), checked together.
void resolveTags(const SessionKeywords& k, std::string* family, int* border_bits);

/// `nbv run`'s session for a scene: the rig, the truth and the known ids from the scene (as
/// runClosedLoop gives its session), the scene's family and border unless given.
SessionOptions sceneSession(const Scene& scene, SessionOptions s);

}  // namespace nbv::python
