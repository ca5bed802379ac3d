// nbv video: an existing dump of annotated frames (run/replay --dump-frames) as one video file.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "commands.hpp"
#include "nbv/viz/video.hpp"

namespace nbv::app {
namespace {
namespace fs = std::filesystem;

struct VideoArgs {
  std::string frames_dir;
  std::string out;
  double fps = 30.0;
  bool force = false, quiet = false;
};

int runVideo(const VideoArgs& a) {
  std::string why;
  std::error_code ec;
  if (fs::exists(a.out, ec) && !a.force)
    return fail("video", "--out " + a.out + ": the file exists (--force replaces it)", 2);
  if (!fs::is_directory(a.frames_dir, ec))
    return fail("video", a.frames_dir + ": not a folder of frames");
  std::vector<std::string> images;
  for (const auto& e : fs::directory_iterator(a.frames_dir, ec))
    if (e.is_regular_file() && e.path().extension() == ".png") images.push_back(e.path().string());
  if (ec) return fail("video", a.frames_dir + ": cannot list the folder (" + ec.message() + ")");
  if (images.empty()) return fail("video", a.frames_dir + ": no .png frame in the folder");
  // An --out in FRAMES_DIR (one of the frames, by a slip of tab completion) would be replaced.
  {
    const fs::path frames = fs::weakly_canonical(fs::absolute(a.frames_dir, ec), ec);
    const fs::path out = fs::weakly_canonical(fs::absolute(a.out, ec), ec);
    const auto rel = out.lexically_relative(frames);
    if (!rel.empty() && *rel.begin() != "..")
      return fail("video",
                  "--out " + a.out + ": lies in FRAMES_DIR " + a.frames_dir +
                      " (it would replace or join the frames); write the video elsewhere",
                  2);
  }
  std::sort(images.begin(), images.end());  // NNNNNN.png: the frame order
  const fs::path parent = fs::path(a.out).parent_path();
  if (!parent.empty() && !fs::create_directories(parent, ec) && ec)
    return fail("video", a.out + ": cannot create its folder (" + ec.message() + ")");
  ProgressLine progress(a.quiet);
  InterruptGuard interrupt;  // a signal leaves the previous --out as it was (exit 130)
  const int n = viz::writeVideo(
      images, a.out, a.fps, &why,
      [&progress](int done, int total) {
        progress.update("nbv video: " + std::to_string(done) + "/" + std::to_string(total) +
                        " frames");
      },
      &interrupt.flag());
  progress.finish();
  if (n == -2) {
    std::cerr << "nbv video: " << why << "\n";
    return kExitInterrupted;
  }
  if (n < 0) return fail("video", why);
  std::cerr << "nbv video: " << n << " frames at " << a.fps << " fps\n";
  std::cout << a.out << "\n";
  return 0;
}

}  // namespace

void addVideoCommand(CLI::App& app, int* exit_code) {
  auto a = std::make_shared<VideoArgs>();
  auto* sub = app.add_subcommand(
      "video", "Encode a folder of annotated frames (--dump-frames) as one video (MPEG-4)");
  sub->add_option("FRAMES_DIR", a->frames_dir, "Folder of NNNNNN.png frames, in name order")
      ->required();
  sub->add_option("--out", a->out, "Video file to write (FILE.mp4)")
      ->required()
      ->check(kNonEmptyPath);
  sub->add_option("--fps", a->fps, "Frame rate [frames/s]")
      ->capture_default_str()
      ->check(inRange(0.0, 1000.0, true));
  sub->add_flag("--force", a->force, "Replace an existing --out file");
  sub->add_flag("--quiet", a->quiet, "No progress line");
  sub->callback([a, exit_code] { *exit_code = runVideo(*a); });
}

}  // namespace nbv::app
