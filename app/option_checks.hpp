// The checks and ranges of nbv's options (CLI11 validators), shared by every command.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "nbv/geometry/pose2.hpp"

namespace nbv::app {

/// CLI11 checks shared by the commands. A failed check is a usage error (exit 2) whose message
/// names the option as the user wrote it ("--decimate: must be in [1, 8], got 500"); the range
/// is shown by --help.
/// A path option must not be empty (`--out ''` is refused rather than taken as "not given").
extern const CLI::Validator kNonEmptyPath;
/// A number in [lo, hi] (lo_open: in (lo, hi]); --help shows "in [lo, hi]".
CLI::Validator inRange(double lo, double hi, bool lo_open = false);
/// An integer in [lo, hi], compared exactly (up to the largest std::uint64_t, for seeds); --help
/// shows "in [lo, hi]". Every numeric option has one of these two ranges
/// (tests/app/test_option_ranges.cpp checks it).
CLI::Validator inIntRange(long long lo, unsigned long long hi);
/// A pose option's text "x,y,theta" (metres, metres, radians; heading CCW from east) within the
/// bounds of poses.csv; false with *why naming `option` and the text.
bool parsePoseOption(const std::string& option, const std::string& text, Pose2* pose,
                     std::string* why);
/// The largest std::uint64_t: the range of a seed.
constexpr unsigned long long kMaxSeed = ~0ULL;
/// Upper bounds of counts that have no physical limit but must stay sane: trials, scenes, frames.
constexpr int kMaxCount = 1000000;
/// Largest first trial / first scene of a slice (kMaxCount more still fit in an int).
constexpr int kMaxFirstIndex = 1000000000;
/// Largest --threads of simulate and study (0: all cores).
constexpr int kMaxWorkerThreads = 256;
/// Largest field-of-view barrier weight rho (the paper's is 1e-5, the defaults 1e-6 and 1e-5).
constexpr double kMaxRho = 1.0;
/// Largest tag or board square size and tag spacing, metres.
constexpr double kMaxBoardLengthM = 10.0;
/// Largest --cols / --rows of a calibration board.
constexpr int kMaxBoardSide = 100;
/// Largest --first-id of a board (the largest AprilTag family, tagStandard52h13, has 48714 ids).
constexpr int kMaxTagId = 100000;
/// Largest --targets of nbv scene --random and nbv study.
constexpr int kMaxSceneTargets = 1000;
/// Largest --detector-threads / --threads of the AprilTag worker pool.
constexpr int kMaxDetectorThreads = 64;
/// Longest value of any option or argument (bytes): PATH_MAX, the longest path Linux takes.
constexpr std::size_t kMaxValueBytes = 4096;
/// Largest --step-mm of run, replay and simulate (the scene may allow less: see checkStepInScene).
constexpr double kMaxStepMm = 1000.0;

}  // namespace nbv::app
