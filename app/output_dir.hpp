// The commands' output folders: new names, --force (removing nbv's own files only), writability,
// outputs that would hold their inputs.
#pragma once

#include <string>
#include <vector>

namespace nbv::app {

/// True (with *why naming `option`) when an input folder or file is `out` or lies inside it:
/// writing (and --force cleaning) there would destroy the input.
bool outputHoldsInput(const std::string& option, const std::string& out,
                      const std::vector<std::string>& inputs, std::string* why);
/// A new folder name under out/ (out/<prefix>-YYYYmmdd-HHMMSS), not yet existing.
std::string newOutputDir(const std::string& prefix);
/// Creates dir if needed and checks it can be written; false with *why naming it otherwise.
bool ensureWritableDir(const std::string& dir, std::string* why);

/// The files a command writes into its output folder, as paths relative to it with shell
/// wildcards ("frames/[0-9]*.png"): what --force removes, and nothing else.
extern const std::vector<std::string> kSessionOutputs;  ///< run and replay --out
extern const std::vector<std::string> kRecordOutputs;   ///< run --record
extern const std::vector<std::string> kStudyOutputs;    ///< simulate --out
extern const std::vector<std::string> kRenderBoardOutputs;
extern const std::vector<std::string> kRenderOutputs;
/// Prepares the output folder given by `option`: refuses an existing non-empty folder (returns 2,
/// *why naming it) unless force, which first removes the files matching nbv_outputs there (and
/// then-empty folders of them); then creates it and checks it can be written (1 with *why when
/// not). 0 when ready.
int prepareOutputDir(const std::string& option, const std::string& dir, bool force,
                     const std::vector<std::string>& nbv_outputs, std::string* why);

}  // namespace nbv::app
