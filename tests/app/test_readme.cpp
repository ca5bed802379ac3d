// The README's commands keep working as written: every `build/bin/nbv ...` line of a ```sh block
// of README.md and lib/doc/*.md names a subcommand that exists and only options that subcommand's
// --help lists (a full run of each would take minutes), every `bash .ci/<script>` exists, and the
// quick ones (`nbv scene`, `nbv render`) run for real, with data/ and out/ mapped to the source's
// data folder and a scratch folder.
// GCC 12 warns of a maybe-uninitialized std::function inside <regex>'s own code when built with
// -fsanitize=address,undefined -O2 (a known false positive of libstdc++'s NFA): not ours. (clang
// has no such warning, and would warn of the unknown group.)
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <gtest/gtest.h>

#include <cctype>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>

#include "cli_fixture.hpp"

namespace nbv::testing {
namespace {
namespace fs = std::filesystem;

const fs::path kSource = fs::path(NBV_DATA_DIR).parent_path();

struct ShellLine {
  std::string file;
  int line = 0;
  std::string text;  // continuation lines joined, the comment removed
};

// The command lines of the ```sh blocks of a Markdown file.
std::vector<ShellLine> shellLines(const fs::path& md) {
  std::ifstream in(md);
  std::vector<ShellLine> out;
  std::string raw;
  bool in_block = false;
  int no = 0;
  ShellLine pending;
  while (std::getline(in, raw)) {
    ++no;
    const std::string t = raw.substr(std::min(raw.find_first_not_of(' '), raw.size()));
    if (t.rfind("```", 0) == 0) {
      in_block = !in_block && t == "```sh";
      continue;
    }
    if (!in_block) continue;
    // A comment: '#' at the start or after a blank, outside quotes.
    std::string code;
    char quote = 0;
    for (std::size_t i = 0; i < t.size(); ++i) {
      if (quote) {
        if (t[i] == quote) quote = 0;
      } else if (t[i] == '\'' || t[i] == '"') {
        quote = t[i];
      } else if (t[i] == '#' && (i == 0 || t[i - 1] == ' ')) {
        break;
      }
      code += t[i];
    }
    while (!code.empty() && code.back() == ' ') code.pop_back();
    if (pending.text.empty()) pending = ShellLine{md.filename().string(), no, ""};
    const bool continued = !code.empty() && code.back() == '\\';
    if (continued) code.pop_back();
    pending.text += code;
    if (!continued) {
      if (!pending.text.empty()) out.push_back(pending);
      pending = ShellLine{};
    }
  }
  return out;
}

std::vector<fs::path> documents() {
  std::vector<fs::path> docs{kSource / "README.md"};
  for (const auto& e : fs::directory_iterator(kSource / "lib" / "doc"))
    if (e.path().extension() == ".md") docs.push_back(e.path());
  return docs;
}

// The simple commands of a line: split at "&&".
std::vector<std::string> commands(const std::string& line) {
  std::vector<std::string> out;
  std::size_t at = 0;
  while (true) {
    const std::size_t e = line.find("&&", at);
    out.push_back(line.substr(at, e == std::string::npos ? std::string::npos : e - at));
    if (e == std::string::npos) return out;
    at = e + 2;
  }
}

TEST(Readme, EveryNbvCommandOfTheDocsNamesASubcommandAndOptionsItHas) {
  TempDir dir;
  std::map<std::string, std::string> help;  // subcommand -> its --help
  int checked = 0, scripts = 0;
  for (const fs::path& doc : documents()) {
    for (const ShellLine& l : shellLines(doc)) {
      for (const std::string& c : commands(l.text)) {
        auto words = test::splitWords(c);
        while (!words.empty() && words[0].find('=') != std::string::npos)  // VAR=value command
          words.erase(words.begin());
        const std::string where = l.file + ":" + std::to_string(l.line) + ": " + c;
        if (words.size() >= 2 && words[0] == "bash" && words[1].rfind(".ci/", 0) == 0) {
          EXPECT_TRUE(fs::is_regular_file(kSource / words[1])) << where;
          ++scripts;
        }
        if (words.empty() || words[0] != "build/bin/nbv") continue;
        ASSERT_GE(words.size(), 2u) << where;
        const std::string& sub = words[1];
        if (!help.count(sub)) {
          const auto r = runNbv(std::vector<std::string>{sub, "--help"}, dir.path());
          ASSERT_EQ(r.exit_code, 0) << where << "\n" << r.err;
          help[sub] = r.out;
        }
        for (std::size_t i = 2; i < words.size(); ++i) {
          const std::string& w = words[i];
          if (w.rfind("--", 0) != 0 || w.find('$') != std::string::npos) continue;
          const std::string option = w.substr(0, w.find('='));
          const std::regex listed("(^|[^-A-Za-z0-9_])" + option + "([^-A-Za-z0-9_]|$)");
          EXPECT_TRUE(std::regex_search(help[sub], listed))
              << where << "\n  " << option << " is not an option of nbv " << sub;
        }
        ++checked;
      }
    }
  }
  // The README's set-up and its three jobs, the manual's examples.
  EXPECT_GE(scripts, 2);
  EXPECT_GE(checked, 20);
  for (const char* sub : {"run", "simulate", "replay", "rig", "calibrate", "render-board", "render",
                          "scene", "detector-noise"})
    EXPECT_TRUE(help.count(sub)) << "no example of nbv " << sub;
}

// GitHub's anchor of a heading: lower case, blanks to '-', other punctuation (and non-ASCII
// bytes such as an em dash) dropped.
std::string anchorOf(const std::string& heading) {
  std::string a;
  for (char c : heading) {
    const unsigned char u = static_cast<unsigned char>(c);
    if (std::isalnum(u) || c == '-' || c == '_')
      a += static_cast<char>(std::tolower(u));
    else if (c == ' ')
      a += '-';
  }
  return a;
}

TEST(Readme, LinksOfTheDocsPointAtFilesAndHeadingsThatExist) {
  // Documents other changes add (linked from the README ahead of their merge).
  const std::set<std::string> pending = {"controller.md", "real-images.md", "performance.md",
                                         "robustness.md", "rendered-study.md"};
  const std::regex link(R"(\]\(([^)#\s]*)(#[^)\s]*)?\))");
  int links = 0;
  for (const fs::path& doc : documents()) {
    std::ifstream in(doc);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    for (auto it = std::sregex_iterator(text.begin(), text.end(), link);
         it != std::sregex_iterator(); ++it) {
      const std::string target = (*it)[1], anchor = (*it)[2];
      if (target.find("://") != std::string::npos) continue;
      const fs::path file = target.empty() ? doc : doc.parent_path() / target;
      const std::string where = doc.filename().string() + ": " + it->str();
      ++links;
      if (!fs::exists(file)) {
        EXPECT_TRUE(pending.count(file.filename().string())) << where << ": no such file";
        continue;
      }
      if (anchor.empty()) continue;
      std::ifstream target_in(file);
      std::set<std::string> anchors;
      for (std::string l; std::getline(target_in, l);)
        if (l.rfind('#', 0) == 0) anchors.insert(anchorOf(l.substr(l.find(' ') + 1)));
      EXPECT_TRUE(anchors.count(anchor.substr(1))) << where << ": no such heading";
    }
  }
  EXPECT_GE(links, 20);
}

TEST(Readme, QuickCommandsOfTheDocsRunAsWritten) {
  TempDir dir;
  int ran = 0;
  for (const fs::path& doc : documents()) {
    for (const ShellLine& l : shellLines(doc)) {
      auto words = test::splitWords(l.text);
      if (words.size() < 2 || words[0] != "build/bin/nbv" ||
          (words[1] != "scene" && words[1] != "render"))
        continue;
      std::vector<std::string> args(words.begin() + 1, words.end());
      for (std::string& a : args) {
        if (a.rfind("data/", 0) == 0) a = (kSource / a).string();
        if (a.rfind("out/", 0) == 0) a = (dir.path() / a).string();
      }
      const auto r = runNbv(args, dir.path());
      EXPECT_EQ(r.exit_code, 0) << l.file << ":" << l.line << ": " << l.text << "\n" << r.err;
      ++ran;
    }
  }
  EXPECT_GE(ran, 2);
}

}  // namespace
}  // namespace nbv::testing

namespace nbv::testing {
namespace {

// The README's first command (`bash .ci/build && build/bin/nbv run`) builds what `nbv run` needs
// and nothing else: .ci/build's default targets, as make would build them in this build tree
// (make -n lists each target it visits as "Built target X"), hold the executable and no test or
// benchmark program. .ci/test builds all.
TEST(Readme, FirstCommandBuildsOnlyTheExecutable) {
  const auto lines = shellLines(kSource / "README.md");
  ASSERT_FALSE(lines.empty());
  const auto first = commands(lines.front().text);
  ASSERT_GE(first.size(), 2u) << lines.front().text;
  EXPECT_EQ(test::splitWords(first[0]), (std::vector<std::string>{"bash", ".ci/build"}));
  EXPECT_EQ(test::splitWords(first[1]).at(0), "build/bin/nbv");

  const std::string script = test::readText((kSource / ".ci" / "build").string());
  std::smatch m;
  ASSERT_TRUE(std::regex_search(script, m, std::regex(R"(BUILD_TARGETS:-([A-Za-z0-9_ ]+)\})")))
      << ".ci/build names no default BUILD_TARGETS";
  const std::string targets = m[1];
  EXPECT_NE(test::readText((kSource / ".ci" / "test").string()).find("BUILD_TARGETS=all"),
            std::string::npos)
      << ".ci/test must build every target";

  // This build tree (the executable under test lives in <build>/bin/).
  const fs::path build = fs::path(NBV_BINARY).parent_path().parent_path();
  ASSERT_TRUE(fs::exists(build / "Makefile")) << build << ": not a Makefile build tree";
  TempDir dir;
  const fs::path listing = dir.path() / "make-n.txt";
  const std::string cmd =
      "make -n -C '" + build.string() + "' " + targets + " > '" + listing.string() + "' 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::set<std::string> built;
  const std::string text = test::readText(listing.string());
  const std::regex visit(R"(Built target ([A-Za-z0-9_]+))");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), visit);
       it != std::sregex_iterator(); ++it)
    built.insert((*it)[1]);
  EXPECT_TRUE(built.count("nbv")) << "the first command must build nbv";
  EXPECT_TRUE(built.count("nbv_core"));
  for (const std::string& t : built) {
    EXPECT_NE(t.rfind("test_", 0), 0u) << "the first command builds the test program " << t;
    EXPECT_NE(t.rfind("bench_", 0), 0u) << "the first command builds the benchmark " << t;
    EXPECT_NE(t, "nbv_test_support") << "the first command builds the tests' support library";
  }
  // And the whole build does hold the tests (the check above would pass on an empty listing).
  const std::string all_cmd =
      "make -n -C '" + build.string() + "' all > '" + listing.string() + "' 2>&1";
  ASSERT_EQ(std::system(all_cmd.c_str()), 0) << all_cmd;
  EXPECT_NE(test::readText(listing.string()).find("Built target test_app"), std::string::npos);
}

}  // namespace
}  // namespace nbv::testing

namespace nbv::testing {
namespace {

// The layout of lib/doc/development.md: the loop and replay (lib/nbv/pipeline/) include nothing
// from the studies (lib/nbv/study/), which sit on top of them, and the point world (sim/)
// nothing of either.
TEST(Layout, TheLoopIncludesNothingFromTheStudies) {
  const std::regex include(R"(#include\s+[<"]nbv/([a-z_]+)/)");
  int files = 0;
  for (const auto& [folder, forbidden] : std::vector<std::pair<std::string, std::set<std::string>>>{
           {"pipeline", {"study"}},
           {"sim", {"study", "pipeline", "io", "viz", "render", "detect"}}}) {
    for (const auto& e : fs::directory_iterator(kSource / "lib" / "nbv" / folder)) {
      const std::string text = test::readText(e.path().string());
      ++files;
      for (auto it = std::sregex_iterator(text.begin(), text.end(), include);
           it != std::sregex_iterator(); ++it)
        EXPECT_EQ(forbidden.count((*it)[1]), 0u)
            << e.path().filename() << " (" << folder << "/) includes " << (*it)[0];
    }
  }
  EXPECT_GE(files, 8);
}

}  // namespace
}  // namespace nbv::testing
