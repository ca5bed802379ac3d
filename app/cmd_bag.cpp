// nbv bag: ROS 1 bags from nbv's data: a recorded sequence (nbv run --record, EuRoC/ASL) as a bag
// of images and CameraInfo, or a run's / replay's tag positions (observations.csv) as
// PoseWithCovarianceStamped.
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "commands.hpp"
#include "nbv/io/bag_export.hpp"
#include "nbv/io/rosbag_sequence.hpp"
#include "nbv/io/sequence.hpp"

namespace nbv::app {
namespace {
namespace fs = std::filesystem;

struct BagArgs {
  std::string sequence, rig, observations, out;
  bool force = false;
};

int runBag(const BagArgs& a) {
  if (!rosbagSupported())
    return fail("bag", std::string("this nbv was built without ROS 1 bag support: install "
                                   "Debian's ") +
                           kRosbagPackages + " and build nbv again");
  if (a.sequence.empty() == a.observations.empty())
    return fail("bag", "give a sequence SEQ or --observations FILE (one of them)", 2);
  std::error_code ec;
  if (fs::exists(a.out, ec) && !a.force)
    return fail("bag", "--out " + a.out + ": the file exists (--force replaces it)", 2);
  std::string why;
  if (!a.observations.empty()) {
    int poses = 0;
    if (!writeTagsBag(a.observations, a.out, &poses, &why)) return fail("bag", why);
    std::fprintf(stderr, "nbv bag: %d tag positions with covariance -> %s\n", poses, a.out.c_str());
    std::cout << a.out << "\n";
    return 0;
  }
  if (looksLikeRosBag(a.sequence)) return fail("bag", a.sequence + ": already a bag", 2);
  auto reader = SequenceReader::open(a.sequence, a.rig, &why);
  if (!reader) return fail("bag", nameRigOptions(why));
  int frames = 0, skipped = 0;
  if (!writeSequenceBag(*reader, a.out, &frames, &skipped, &why)) return fail("bag", why);
  // The truth and the noise model of nbv's layout beside the bag (RUN.targets.csv,
  // RUN.noise.yaml), where replay and detector-noise look for them.
  for (const auto& [name, suffix] :
       {std::pair<std::string, std::string>{"targets.csv", ".targets.csv"},
        {"noise.yaml", ".noise.yaml"}})
    if (fs::is_directory(a.sequence, ec) && fs::exists(fs::path(a.sequence) / name, ec)) {
      fs::copy_file(fs::path(a.sequence) / name, bagCompanion(a.out, suffix),
                    fs::copy_options::overwrite_existing, ec);
      if (ec)
        return fail("bag", bagCompanion(a.out, suffix) + ": cannot write (" + ec.message() + ")");
    }
  std::fprintf(stderr, "nbv bag: %d frames (%d skipped) -> %s\n", frames, skipped, a.out.c_str());
  std::cout << a.out << "\n";
  return frames > 0 ? 0 : fail("bag", a.sequence + ": no usable frame");
}

}  // namespace

void addBagCommand(CLI::App& app, int* exit_code) {
  auto a = std::make_shared<BagArgs>();
  auto* sub = app.add_subcommand(
      "bag",
      "Write a ROS 1 bag: a recorded sequence (images + CameraInfo) or, with --observations, the "
      "tags' positions with covariance (PoseWithCovarianceStamped)");
  sub->add_option("SEQ", a->sequence, "Sequence folder (nbv's own or EuRoC/ASL layout)");
  sub->add_option("--rig", a->rig, "Rig of the sequence, any format nbv rig reads");
  sub->add_option("--observations", a->observations,
                  "observations.csv of nbv run or replay: its tag positions as a bag")
      ->check(kNonEmptyPath);
  sub->add_option("--out", a->out, "The bag to write")->required()->check(kNonEmptyPath);
  sub->add_flag("--force", a->force, "Replace --out if it exists");
  sub->callback([a, exit_code] { *exit_code = runBag(*a); });
}

}  // namespace nbv::app
