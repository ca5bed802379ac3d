// Files of `nbv simulate`: the per-trial raw results (so that slices of a study run on many
// machines merge into exactly what one run writes), the aggregated curves and summary, and the
// paper's figures (Fig. 3, 4, 5).
#pragma once

#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "nbv/study/point_study.hpp"
#include "nbv/viz/plot.hpp"

namespace nbv {

/// Writes every output of a study to `dir` (created if missing):
///   error_vs_distance.csv  method,fusion,distance_m,mean_error_m,trials (1 mm grid)
///   summary.json           "fusions": per fusion and method: error at 2.5/5/10/15 cm, final
///                          error, distance, time, and per checkpoint (0.01, 0.05, 0.15 m, end)
///                          mean NEES, fraction with NEES > 7.38, fraction of sets containing
///                          the truth; "methods": the first fusion's entries without the
///                          checkpoints (as before fusions existed); the parameters and the seed
///   estimates.csv          every target's estimate at every checkpoint (all trials)
///   trajectories.csv       trial,method,fusion,k,x,y,theta of the first trial (when in the run)
///   snapshots.csv          the first trial's estimates every snapshot_every observations
///   snapshot_sets.csv      the first trial's sets (set fusions) at the same observations
///   trials/*.csv           the raw per-trial results that `merge` reads
///   fig3_trajectories.png, fig4_error_vs_distance.png (dashed: fusions after the first; log
///                          error axis, as far as any trial reached; below it the share of
///                          the trials each point averages: fig4Series),
///   fig5_ellipses.png (first fusion), fig5_<fusion>.png (the others, with their sets)
/// `results` are sorted by trial. On failure false, *why naming the file.
/// stopped_early (an interrupted run: `results` hold fewer trials than asked) is recorded in
/// summary.json; options.trials must then be results.size().
bool writeStudy(const std::string& dir, const StudyOptions& options,
                const std::vector<TrialResult>& results, double wall_seconds, std::string* why,
                bool stopped_early = false);

/// writeStudy one trial at a time, for a study that streams its trials (simulate: memory
/// independent of --trials): open() creates `dir` and the per-trial files (trials/*.csv,
/// estimates.csv, trajectories.csv, snapshots.csv, snapshot_sets.csv, under temporary names),
/// add() writes a trial's rows (trials in order) and adds it to the curves, keeping only trial 0
/// (the figures' details), finish() commits them and writes study.json, the curves, summary.json
/// and the figures. The files are byte for byte writeStudy's for the same trials.
class StudyWriter {
 public:
  StudyWriter(std::string dir, const StudyOptions& options);
  ~StudyWriter();
  StudyWriter(const StudyWriter&) = delete;
  StudyWriter& operator=(const StudyWriter&) = delete;
  /// False with *why naming the folder or file that cannot be written.
  bool open(std::string* why);
  /// False once a write failed (finish() then says which).
  bool add(const TrialResult& trial);
  /// `options` as the files record them (trials: the number added, when stopped early); false
  /// with *why naming the file at fault.
  bool finish(const StudyOptions& options, double wall_seconds, bool stopped_early,
              std::string* why);
  /// The curves of the trials added so far.
  std::vector<MethodCurve> curves() const;

 private:
  struct RawFiles;
  std::string dir_;
  StudyOptions options_;
  CurveAccumulator curves_;
  std::unique_ptr<RawFiles> files_;
  std::unique_ptr<TrialResult> first_;
  std::string error_;
};

/// Fig. 4's curves (one per fusion and method, dashed for fusions after the first) against
/// distance up to 15 cm, as far as any trial reached: the mean error over the trials that got
/// there, or (trials_panel) the percentage of the `trials_run` trials it averages, drawn below
/// the errors so that a step where a trial drops out can be told from a change of the error.
std::vector<viz::Series> fig4Series(const std::vector<MethodCurve>& curves,
                                    const StudyOptions& options, std::size_t trials_run,
                                    bool trials_panel);

/// The colour of a method in the studies' figures (the same in the point and rendered studies).
cv::Scalar methodColor(Method m);

/// Reads the raw results of study runs (slices), checks they belong to one study (same
/// parameters and seed, no trial twice, no trial missing between the first and the last) and writes
/// the outputs one run of all their trials would have written. On failure false, *why naming the
/// folder or file at fault.
bool mergeStudies(const std::vector<std::string>& dirs, const std::string& out_dir,
                  std::string* why);

/// The hint of mergeStudies' message for a folder without trials/study.json (the app adds which
/// of its options writes such a folder).
inline constexpr char kNotAStudyFolder[] = "not the output folder of a study?";

/// p[key] of a study's JSON file as an int: a JSON integer, or a number of integral value, within
/// int's range. Throws std::runtime_error naming the key otherwise (nlohmann's own conversion
/// of 1e300 or 2^40 to int is undefined or wraps).
int jsonInt(const nlohmann::json& p, const char* key);
/// p[key] as a double: a JSON number; throws std::runtime_error naming the key otherwise (a
/// boolean would convert silently).
double jsonNumber(const nlohmann::json& p, const char* key);

/// A study's JSON file (a slice's parameters, timing.json), parsed: false with *why naming the
/// file when it is not a regular file, is larger than max_bytes ("too large for <what>") or is
/// not JSON.
bool readStudyJson(const std::string& path, std::uintmax_t max_bytes, const std::string& what,
                   nlohmann::json* out, std::string* why);

}  // namespace nbv
