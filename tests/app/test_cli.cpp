// The command line's contract: usage errors exit 2 with one line naming the option, value or
// command, then the usage; runtime errors exit 1; an existing non-empty --out is refused unless
// --force; progress lines are plain lines when stderr is not a terminal, none with --quiet.
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "app/cli_fixture.hpp"

using nbv::testing::CommandResult;
using nbv::testing::readText;
using nbv::testing::runNbv;
using nbv::testing::TempDir;
namespace fs = std::filesystem;

namespace {

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::string::size_type start = 0;
  for (auto nl = text.find('\n'); nl != std::string::npos; nl = text.find('\n', start)) {
    out.push_back(text.substr(start, nl - start));
    start = nl + 1;
  }
  if (start < text.size()) out.push_back(text.substr(start));
  return out;
}

/// Checks the shape of a usage error: exit 2, "<command>: error: ...<names>..." on the first line,
/// then "Usage: <command> ..." and a pointer to --help.
void expectUsageError(const CommandResult& r, const std::string& command,
                      const std::vector<std::string>& names, const std::string& args) {
  EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.err;
  const auto l = lines(r.err);
  ASSERT_GE(l.size(), 3u) << args << "\n" << r.err;
  EXPECT_EQ(l[0].rfind(command + ": error: ", 0), 0u) << args << "\n" << r.err;
  for (const std::string& n : names)
    EXPECT_NE(l[0].find(n), std::string::npos) << args << ": '" << n << "' not named in\n" << r.err;
  EXPECT_EQ(l[1].rfind("Usage: " + command, 0), 0u) << args << "\n" << r.err;
  EXPECT_NE(l[2].find(command + " --help"), std::string::npos) << args << "\n" << r.err;
  EXPECT_TRUE(r.out.empty()) << args << ": " << r.out;
}

}  // namespace

TEST(Cli, UsageErrorsExit2NamingWhatWasWrong) {
  TempDir tmp;
  struct Case {
    std::string args, command;
    std::vector<std::string> names;
  };
  const std::vector<Case> cases{
      {"frobnicate", "nbv", {"unknown command 'frobnicate'", "run", "replay"}},
      {"", "nbv", {"a command is required", "simulate"}},
      {"--frob", "nbv", {"unknown option '--frob'"}},
      {"run --frob", "nbv run", {"unknown option '--frob'"}},
      {"run extra", "nbv run", {"unexpected argument 'extra'"}},
      {"run --steps abc", "nbv run", {"--steps", "abc"}},
      {"run --steps", "nbv run", {"--steps"}},
      {"run --steps 0", "nbv run", {"--steps", "0"}},
      {"run --method nope", "nbv run", {"--method", "nope"}},
      {"run --threads 2", "nbv run", {"unknown option '--threads'"}},  // now --detector-threads
      {"replay", "nbv replay", {"SEQ"}},
      {"replay --detector-threads x " + tmp.path().string(),
       "nbv replay",
       {"--detector-threads", "x"}},
      {"simulate --trials x", "nbv simulate", {"--trials", "x"}},
      {"simulate --methods supremum,nope", "nbv simulate", {"--methods", "nope"}},
      {"scene --random --targets 0", "nbv scene", {"--targets", "0"}},
      {"render --scene", "nbv render", {"--scene"}},
      {"calibrate --left", "nbv calibrate", {"--left"}},
      {"render-board --views 0 --out " + tmp / "b", "nbv render-board", {"--views", "0"}},
  };
  for (const Case& c : cases) expectUsageError(runNbv(c.args, tmp), c.command, c.names, c.args);
}

TEST(Cli, RuntimeErrorsExit1NamingTheFile) {
  TempDir tmp;
  const std::string missing = tmp / "no-such-scene.yaml";
  auto r = runNbv("run --steps 2 --scene " + missing + " --out " + tmp / "o", tmp);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find(missing), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("Usage:"), std::string::npos) << "no usage for a runtime error\n" << r.err;
  r = runNbv("scene --scene " + missing, tmp);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find(missing), std::string::npos) << r.err;
}

TEST(Cli, HelpAndVersionExit0) {
  TempDir tmp;
  for (const char* args : {"--help", "run --help", "replay --help", "--version"}) {
    const auto r = runNbv(args, tmp);
    EXPECT_EQ(r.exit_code, 0) << args << "\n" << r.err;
    EXPECT_FALSE(r.out.empty()) << args;
  }
  const auto r = runNbv("run --help", tmp);
  for (const char* opt : {"--detector-threads", "--force", "--quiet", "--out"})
    EXPECT_NE(r.out.find(opt), std::string::npos) << opt;
}

// Rerunning into an existing --out is refused; with --force nbv's own earlier outputs are removed
// first (no stale frames beside the new summary) and other files are left alone.
TEST(Cli, ExistingOutRefusedUnlessForce) {
  TempDir tmp;
  const std::string out = tmp / "o";
  auto r = runNbv("run --steps 3 --dump-frames 1 --quiet --out " + out, tmp);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_TRUE(fs::exists(out + "/frames/000002.png"));
  std::ofstream(out + "/notes.txt") << "mine\n";

  r = runNbv("run --steps 2 --quiet --out " + out, tmp);
  expectUsageError(r, "nbv run", {"--out", out, "--force"}, "run into a non-empty --out");
  EXPECT_TRUE(fs::exists(out + "/frames/000002.png")) << "a refused run changes nothing";

  r = runNbv("run --steps 2 --dump-frames 1 --quiet --force --out " + out, tmp);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(out + "/frames/000001.png"));
  EXPECT_FALSE(fs::exists(out + "/frames/000002.png")) << "the old run's frame is gone";
  EXPECT_EQ(readText(out + "/notes.txt"), "mine\n") << "a file nbv does not write is kept";
  EXPECT_NE(readText(out + "/summary.json").find("\"frames\": 2"), std::string::npos);

  // An empty existing folder is fine without --force; simulate refuses like run.
  fs::create_directories(tmp / "empty");
  r = runNbv("simulate --trials 1 --iterations 20 --quiet --out " + tmp / "empty", tmp);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = runNbv("simulate --trials 1 --iterations 20 --quiet --out " + tmp / "empty", tmp);
  expectUsageError(r, "nbv simulate", {"--out", tmp / "empty"}, "simulate into a non-empty --out");
  r = runNbv("simulate --trials 1 --iterations 20 --quiet --force --out " + tmp / "empty", tmp);
  EXPECT_EQ(r.exit_code, 0) << r.err;
}

// stderr is a file here: the progress is plain lines (no \r redraws); --quiet prints none.
TEST(Cli, ProgressIsPlainLinesInLogsAndOffWithQuiet) {
  TempDir tmp;
  auto r = runNbv("run --steps 4 --out " + tmp / "a", tmp);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err.find('\r'), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("nbv run: frame 4/4"), std::string::npos) << "the last state\n" << r.err;
  r = runNbv("run --steps 4 --quiet --out " + tmp / "b", tmp);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err.find("frame 4/4"), std::string::npos) << r.err;
  EXPECT_EQ(r.out, tmp / "b" + "\n") << "stdout still names the output folder";
  r = runNbv("simulate --trials 2 --iterations 20 --out " + tmp / "s", tmp);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err.find('\r'), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("2/2 trials"), std::string::npos) << r.err;
  r = runNbv("simulate --trials 2 --iterations 20 --quiet --out " + tmp / "q", tmp);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err.find("trials,"), std::string::npos) << r.err;
}

// On a terminal (a pseudo-terminal from script(1)) the line is redrawn in place with \r.
TEST(Cli, ProgressRedrawsOnATerminal) {
  TempDir tmp;
  if (std::system("command -v script >/dev/null 2>&1") != 0) GTEST_SKIP() << "no script(1)";
  const std::string log = tmp / "tty.txt";
  const std::string cmd = "script -qec \"'" + std::string(NBV_BINARY) + "' run --steps 4 --out '" +
                          tmp / "t" + "'\" '" + log + "' >/dev/null 2>&1 </dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << readText(log);
  const std::string text = readText(log);
  EXPECT_NE(text.find("\rnbv run: frame"), std::string::npos) << text;
}
