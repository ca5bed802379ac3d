#include "session_args.hpp"

#include "nbv/detect/tag_family.hpp"
#include "nbv/io/detector_noise_file.hpp"

namespace nbv::python {
namespace {

template <class T>
void take(py::dict* kw, const char* key, T* value) {
  if (!kw->contains(key)) return;
  const py::object v = (*kw)[key];
  PyDict_DelItemString(kw->ptr(), key);
  try {
    *value = v.cast<T>();
  } catch (const py::cast_error&) {
    throw py::type_error(std::string("keyword ") + key + ": wrong type (" +
                         std::string(py::str(py::type::of(v))) + ")");
  }
}

template <class T>
void take(py::dict* kw, const char* key, std::optional<T>* value) {
  if (!kw->contains(key)) return;
  if ((*kw)[key].is_none()) {
    PyDict_DelItemString(kw->ptr(), key);
    *value = std::nullopt;
    return;
  }
  T v{};
  take(kw, key, &v);
  *value = v;
}

void takePath(py::dict* kw, const char* key, std::string* value) {
  if (!kw->contains(key)) return;
  const py::object v = (*kw)[key];
  PyDict_DelItemString(kw->ptr(), key);
  *value = v.is_none() ? std::string()
                       : std::string(py::str(py::module_::import("os").attr("fspath")(v)));
}

}  // namespace

SessionKeywords takeSessionKeywords(py::dict* kw) {
  SessionKeywords k;
  take(kw, "method", &k.method);
  take(kw, "fusion", &k.fusion);
  take(kw, "pixels", &k.pixels);
  takePath(kw, "noise", &k.noise);
  take(kw, "cell_margin_px", &k.cell_margin_px);
  take(kw, "step_mm", &k.step_mm);
  take(kw, "sigma_px", &k.sigma_px);
  take(kw, "rho", &k.rho);
  take(kw, "flow", &k.flow);
  take(kw, "prediction", &k.prediction);
  take(kw, "decimate", &k.decimate);
  take(kw, "detector_threads", &k.detector_threads);
  take(kw, "dump_frames", &k.dump_frames);
  take(kw, "full_frame", &k.full_frame);
  take(kw, "no_fit_edges", &k.no_fit_edges);
  take(kw, "family", &k.family);
  take(kw, "border_bits", &k.border_bits);
  return k;
}

void refuseUnknown(const py::dict& kwargs, const char* function) {
  for (const auto& item : kwargs)
    throw py::type_error(std::string(function) + "() got an unexpected keyword argument '" +
                         std::string(py::str(item.first)) + "'");
}

SessionOptions sessionOptions(const SessionKeywords& k, const std::string& command,
                              const std::string& out) {
  SessionOptions s;
  std::string why;
  // The ranges of the app's options (CLI11 checks there).
  auto range = [](double v, double lo, double hi, bool lo_open, const char* name) {
    finite(v, name);
    if (v < lo || v > hi || (lo_open && v == lo))
      throwValueError(std::string(name) + ": must be in " + (lo_open ? "(" : "[") +
                      std::to_string(lo) + ", " + std::to_string(hi) + "], got " +
                      std::to_string(v));
  };
  range(k.cell_margin_px, 0.0, kMaxNoisePx, false, "cell_margin_px");
  range(k.step_mm, 0.0, 1000.0, true, "step_mm");
  range(k.sigma_px, 0.0, kMaxNoisePx, true, "sigma_px");
  range(k.decimate, 1.0, kMaxDecimate, false, "decimate");
  if (k.rho) range(*k.rho, 0.0, 1.0, false, "rho");
  if (k.detector_threads < 1 || k.detector_threads > 64)
    throwValueError("detector_threads: must be in [1, 64], got " +
                    std::to_string(k.detector_threads));
  const auto m = parseMethod(k.method);
  if (!m)
    throwValueError("method: unknown '" + k.method +
                    "' (known: supremum, centroid, circle, straight, oracle)");
  s.method = *m;
  const auto f = parseFusion(k.fusion);
  if (!f) throwValueError("fusion: unknown '" + k.fusion + "' (known: kalman, cells, subpixel)");
  s.fusion = *f;
  const auto px = parsePixels(k.pixels);
  if (!px) throwValueError("pixels: unknown '" + k.pixels + "' (known: integer, subpixel)");
  s.pixels = *px;
  if (!checkFusionPixels(*f, *px, &why))
    throwValueError("fusion " + k.fusion + " with pixels " + k.pixels + ": " + why +
                    " (give pixels='subpixel')");
  // As the app's builtInNoise: renders with the edge fit get DetectorNoise{}, others the
  // library's edges' model (replay reads recorded images).
  const bool rendered = command != "replay";
  s.detector_noise = rendered && !k.no_fit_edges ? DetectorNoise{} : DetectorNoise::libraryEdges();
  s.detector_noise_source = !rendered         ? "built-in (recorded images)"
                            : !k.no_fit_edges ? "built-in"
                                              : "built-in (library edges)";
  if (!k.noise.empty()) {
    if (*px != Pixels::Subpixel)
      throwValueError("noise " + k.noise +
                      ": used only by the subpixel fusion (give pixels='subpixel')");
    const auto model = loadDetectorNoise(k.noise, &why);
    if (!model) throwValueError("noise " + why);
    s.detector_noise = *model;
    s.detector_noise_source = k.noise;
  }
  s.cells.margin_px = k.cell_margin_px;
  if (!s.cells.isValid(&why)) throwValueError(why);
  s.noise = PixelNoise{k.sigma_px, k.sigma_px};
  s.planner.step_m = k.step_mm * 1e-3;
  s.planner.baseline_step_m = s.planner.step_m;
  s.planner.flow.rho = k.rho ? *k.rho : defaultRho(*f);
  const auto fm = parseFlowMode(k.flow);
  if (!fm) throwValueError("flow: unknown '" + k.flow + "' (known: constant, paper)");
  const auto pr = parsePrediction(k.prediction);
  if (!pr) throwValueError("prediction: unknown '" + k.prediction + "' (known: fusion, paper)");
  s.planner.flow_mode = *fm;
  s.planner.prediction = *pr;
  s.detector.threads = k.detector_threads;
  s.detector.decimate = k.decimate;
  s.detector.fit_edges = !k.no_fit_edges;
  resolveTags(k, &s.detector.family, &s.detector.border_bits);
  s.tracker.enabled = !k.full_frame;
  if (!checkDumpEvery(k.dump_frames, &why)) throwValueError("dump_frames: " + why);
  s.dump_every = k.dump_frames;
  s.out_dir = out;
  return s;
}

void resolveTags(const SessionKeywords& k, std::string* family, int* border_bits) {
  const std::string f = k.family ? *k.family : *family;
  const int b = k.border_bits ? *k.border_bits : *border_bits;
  std::string why;
  if (!checkTagBorder(f, b, &why)) {
    const std::string which = k.family && k.border_bits ? "family, border_bits"
                              : k.family                ? "family"
                              : k.border_bits           ? "border_bits"
                                                        : "the tags' family and border";
    throwValueError(which + ": " + why);
  }
  *family = f;
  *border_bits = b;
}

SessionOptions sceneSession(const Scene& scene, SessionOptions s) {
  s.rig = scene.rig;
  s.truth.clear();
  std::vector<int> ids;
  for (const SceneTag& t : scene.tags) {
    s.truth[t.id] = t.position;
    ids.push_back(t.id);
  }
  s.known_ids = ids;
  return s;
}

}  // namespace nbv::python
