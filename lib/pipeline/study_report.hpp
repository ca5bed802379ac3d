// Files of `nbv simulate`: the per-trial raw results (so that slices of a study run on many
// machines merge into exactly what one run writes), the aggregated curves and summary, and the
// paper's figures (Fig. 3, 4, 5).
#pragma once

#include <string>
#include <vector>

#include "sim/study.hpp"

namespace nbv {

/// Writes every output of a study to `dir` (created if missing):
///   error_vs_distance.csv  method,distance_m,mean_error_m,trials (1 mm grid)
///   summary.json           per method: error at 2.5/5/10/15 cm, final error, distance, time;
///                          the parameters and the seed
///   trajectories.csv       trial,method,k,x,y,theta of the first trial (when it is in the run)
///   snapshots.csv          the first trial's estimates every snapshot_every observations
///   trials/*.csv           the raw per-trial results that `merge` reads
///   fig3_trajectories.png, fig4_error_vs_distance.png, fig5_ellipses.png
/// `results` are sorted by trial. On failure false, *why naming the file.
/// stopped_early (an interrupted run: `results` hold fewer trials than asked) is recorded in
/// summary.json; options.trials must then be results.size().
bool writeStudy(const std::string& dir, const StudyOptions& options,
                const std::vector<TrialResult>& results, double wall_seconds, std::string* why,
                bool stopped_early = false);

/// Reads the raw results of study runs (slices), checks they belong to one study (same
/// parameters and seed, no trial twice) and writes the outputs one run of all their trials would
/// have written. On failure false, *why naming the folder or file at fault.
bool mergeStudies(const std::vector<std::string>& dirs, const std::string& out_dir,
                  std::string* why);

}  // namespace nbv
