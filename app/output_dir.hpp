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
/// Removes the files matching nbv_outputs under dir (and then-empty folders of them); 0, or 1
/// with *why naming a file that cannot be removed.
int removeNbvOutputs(const std::string& dir, const std::vector<std::string>& nbv_outputs,
                     std::string* why);

/// An output folder written atomically: open() (after every input was validated) refuses an
/// existing non-empty folder without --force (2), takes an exclusive lock on it (a sibling lock
/// file `.<name>.nbv-lock`, flock: a second writer is refused, 1, naming the holder's pid) and
/// creates a unique temporary sibling `.<name>.tmp-XXXXXX` where the command writes (path()).
/// commit() moves the result into place: a rename when the folder is new or empty, otherwise
/// nbv's earlier outputs there are removed (nbv_outputs only, never other files) and the new
/// files moved in. Without commit() (an error, a refusal) the destructor removes the temporary:
/// the previous output stays as it was. Symbolic links are never followed for the lock file or
/// the temporary.
class OutputFolder {
 public:
  OutputFolder() = default;
  ~OutputFolder();
  OutputFolder(const OutputFolder&) = delete;
  OutputFolder& operator=(const OutputFolder&) = delete;

  /// 0 when ready; 2 (non-empty without force, an empty name) or 1 (cannot create, locked by
  /// another process) with *why naming `option` and the folder.
  int open(const std::string& option, const std::string& dir, bool force,
           const std::vector<std::string>& nbv_outputs, std::string* why);
  /// The temporary folder the command writes into.
  const std::string& path() const { return tmp_; }
  /// Moves the temporary into place. False with *why when a file cannot be moved.
  bool commit(std::string* why);
  /// Removes the temporary and releases the lock (also done by the destructor).
  void discard();
  /// `message` with the temporary's path replaced by the folder's (for errors of the writing).
  std::string named(std::string message) const;

 private:
  void unlock();
  std::string given_, dir_, tmp_, lock_path_;
  std::vector<std::string> outputs_;
  int lock_fd_ = -1;
};

/// Prepares the output folder given by `option`: refuses an existing non-empty folder (returns 2,
/// *why naming it) unless force, which first removes the files matching nbv_outputs there (and
/// then-empty folders of them); then creates it and checks it can be written (1 with *why when
/// not). 0 when ready.
int prepareOutputDir(const std::string& option, const std::string& dir, bool force,
                     const std::vector<std::string>& nbv_outputs, std::string* why);

}  // namespace nbv::app
