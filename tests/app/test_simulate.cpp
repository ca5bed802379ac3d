// End-to-end tests of `nbv simulate`.
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "app/cli_fixture.hpp"

using nbv::testing::isPng;
using nbv::testing::readJson;
using nbv::testing::readText;
using nbv::testing::runNbv;
using nbv::testing::TempDir;

TEST(Simulate, WritesEveryOutput) {
  TempDir tmp;
  const auto r = runNbv("simulate --trials 2 --iterations 800 --seed 3 --out " + tmp / "s", tmp);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string curve = readText(tmp / "s/error_vs_distance.csv");
  EXPECT_EQ(curve.rfind("method,fusion,distance_m,mean_error_m,trials\n", 0), 0u);
  for (const char* m : {"supremum,", "centroid,", "circle,", "straight,"})
    for (const char* f : {"kalman,", "cells,"})
      EXPECT_NE(curve.find(std::string("\n") + m + f), std::string::npos) << m << f;
  EXPECT_EQ(readText(tmp / "s/trajectories.csv").rfind("trial,method,fusion,k,x,y,theta\n", 0), 0u);
  for (const char* f : {"fig3_trajectories.png", "fig4_error_vs_distance.png", "fig5_ellipses.png",
                        "fig5_cells.png"})
    EXPECT_TRUE(isPng(tmp / (std::string("s/") + f))) << f;
  const auto j = readJson(tmp / "s/summary.json");
  EXPECT_EQ(j["parameters"]["seed"], 3);
  EXPECT_EQ(j["parameters"]["iterations"], 800);
  for (const char* m : {"supremum", "centroid", "circle", "straight"}) {
    ASSERT_TRUE(j["methods"].contains(m)) << m;
    for (const char* k : {"2.5cm", "5cm", "10cm", "15cm"})
      EXPECT_TRUE(j["methods"][m]["mean_error_m_at"].contains(k));
    EXPECT_GT(j["methods"][m]["distance_m"].get<double>(), 0.0);
    EXPECT_LE(j["methods"][m]["max_step_m"].get<double>(), 1e-4 * (1 + 1e-9));
  }
  EXPECT_NE(r.err.find("trials"), std::string::npos) << "a progress line on stderr";
  // Per fusion and method the consistency at every checkpoint; the cells hold the truth.
  for (const char* f : {"kalman", "cells"})
    for (const char* m : {"supremum", "centroid", "circle", "straight"}) {
      const auto& c = j["fusions"][f][m]["consistency"];
      for (const char* k : {"0.01", "0.05", "end"}) {
        ASSERT_TRUE(c.contains(k)) << f << " " << m << " " << k;
        // Every target of both trials at the end; a trial that stalls may miss a distance.
        if (std::string(k) == "end")
          EXPECT_EQ(c[k]["targets"], 8) << f << " " << m;
        else
          EXPECT_GE(c[k]["targets"].get<int>(), 4) << f << " " << m << " " << k;
        EXPECT_TRUE(c[k]["mean_nees"].is_number()) << f << " " << m << " " << k;
        if (std::string(f) == "cells") {
          EXPECT_EQ(c[k]["frac_contains_truth"], 1.0) << m << " " << k;
          EXPECT_GT(c[k]["mean_area_m2"].get<double>(), 0.0);
        } else {
          EXPECT_TRUE(c[k]["frac_contains_truth"].is_null());
        }
      }
    }
  // estimates.csv: one row per trial, method, fusion, checkpoint reached and target.
  const std::string est = readText(tmp / "s/estimates.csv");
  EXPECT_EQ(est.rfind("trial,method,fusion,checkpoint,distance_m,target,true_x,true_y,est_x,est_y,"
                      "cov_xx,cov_xy,cov_yy,area_m2,contains_truth\n",
                      0),
            0u);
  EXPECT_NE(est.find(",supremum,cells,end,"), std::string::npos);
  EXPECT_NE(est.find(",supremum,kalman,0.01,"), std::string::npos);
  EXPECT_EQ(est.find(",cells,end,", 0) == std::string::npos, false);
}

TEST(Simulate, OneFusionAndItsNameChecked) {
  TempDir tmp;
  auto r = runNbv("simulate --trials 1 --iterations 100 --fusion kalman --out " + tmp / "k", tmp);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = readJson(tmp / "k/summary.json");
  EXPECT_FALSE(j["fusions"].contains("cells"));
  EXPECT_TRUE(j["fusions"].contains("kalman"));
  EXPECT_EQ(readText(tmp / "k/estimates.csv").find(",cells,"), std::string::npos);
  r = runNbv("simulate --trials 1 --iterations 10 --fusions kalman,particles --out " + tmp / "x",
             tmp);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("particles"), std::string::npos) << r.err;
}

TEST(Simulate, SlicesMergedEqualTheSingleRun) {
  TempDir tmp;
  const std::string common = "simulate --iterations 400 --seed 7 ";
  ASSERT_EQ(runNbv(common + "--trials 4 --threads 2 --out " + tmp / "whole", tmp).exit_code, 0);
  ASSERT_EQ(runNbv(common + "--trials 3 --out " + tmp / "a", tmp).exit_code, 0);
  ASSERT_EQ(
      runNbv(common + "--first-trial 3 --trials 1 --threads 1 --out " + tmp / "b", tmp).exit_code,
      0);
  const auto m =
      runNbv("simulate --merge " + tmp / "b" + " " + tmp / "a" + " --out " + tmp / "merged", tmp);
  ASSERT_EQ(m.exit_code, 0) << m.err;
  for (const char* f :
       {"error_vs_distance.csv", "trajectories.csv", "snapshots.csv", "snapshot_sets.csv",
        "estimates.csv", "trials/errors.csv", "trials/targets.csv"})
    EXPECT_EQ(readText(tmp / (std::string("whole/") + f)),
              readText(tmp / (std::string("merged/") + f)))
        << f;
  const auto a = readJson(tmp / "whole/summary.json"), b = readJson(tmp / "merged/summary.json");
  for (const auto& [method, v] : a["methods"].items()) {
    EXPECT_EQ(v["mean_error_m_at"], b["methods"][method]["mean_error_m_at"]) << method;
    EXPECT_EQ(v["final_error_m"], b["methods"][method]["final_error_m"]) << method;
    EXPECT_EQ(v["distance_m"], b["methods"][method]["distance_m"]) << method;
  }
  for (const char* f : {"kalman", "cells"})
    for (const auto& [method, v] : a["fusions"][f].items())
      EXPECT_EQ(v["consistency"], b["fusions"][f][method]["consistency"]) << f << " " << method;
  EXPECT_EQ(b["trials_run"], 4);
}

TEST(Simulate, MergeRejectsOverlappingOrForeignSlices) {
  TempDir tmp;
  ASSERT_EQ(runNbv("simulate --trials 1 --iterations 50 --out " + tmp / "a", tmp).exit_code, 0);
  ASSERT_EQ(
      runNbv("simulate --trials 1 --iterations 50 --seed 9 --out " + tmp / "b", tmp).exit_code, 0);
  auto r = runNbv("simulate --merge " + tmp / "a" + " " + tmp / "a" + " --out " + tmp / "m", tmp);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("trial 0"), std::string::npos) << r.err;
  r = runNbv("simulate --merge " + tmp / "a" + " " + tmp / "b" + " --out " + tmp / "m", tmp);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("parameters differ"), std::string::npos) << r.err;
  r = runNbv("simulate --merge " + tmp / "nothing-here" + " --out " + tmp / "m", tmp);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("nothing-here"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--merge takes the --out folders"), std::string::npos) << r.err;
}

TEST(Simulate, BadOptionsExitNonZeroWithAClearMessage) {
  TempDir tmp;
  struct Case {
    std::string args, expect;
  } cases[] = {
      {"--trials -1", "--trials"},
      {"--iterations 0", "--iterations"},
      {"--methods supremum,bogus", "bogus"},
      {"--step-mm -0.1", "step"},
      {"--sigma-px 0", "sigma"},
      {"--no-such-option", "no-such-option"},
      {"--trials abc", "abc"},
  };
  for (const Case& c : cases) {
    const auto r = runNbv("simulate " + c.args + " --out " + tmp / "x", tmp);
    EXPECT_NE(r.exit_code, 0) << c.args;
    EXPECT_NE(r.err.find(c.expect), std::string::npos) << c.args << ": " << r.err;
  }
  // An output folder that cannot be created: under a regular file.
  std::ofstream(tmp / "file") << "x";
  const auto r = runNbv("simulate --trials 1 --iterations 10 --out " + tmp / "file/sub", tmp);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("file/sub"), std::string::npos) << r.err;
}

// --world (lib/doc/world.md): a world with errors is recorded in the parameters (error_world)
// and each trial's draw in trials/world.csv; the ideal world writes neither; slices of a world
// merge to the single run's draws; an unknown world is a usage error naming --world.
TEST(Simulate, WorldRecordedAndMerged) {
  TempDir tmp;
  const std::string common = " --iterations 300 --methods circle --fusions kalman --quiet";
  auto r = runNbv("simulate --trials 2 --world realistic --out " + tmp / "w" + common, tmp);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = readJson(tmp / "w/summary.json");
  EXPECT_EQ(j["parameters"]["error_world"]["name"], "realistic");
  // A header and a row per trial, each with its own draw of the true rig.
  std::istringstream draws(readText(tmp / "w/trials/world.csv"));
  std::string header, row0, row1, more;
  std::getline(draws, header);
  std::getline(draws, row0);
  std::getline(draws, row1);
  EXPECT_EQ(header.rfind("trial,true_baseline_m,", 0), 0u) << header;
  EXPECT_EQ(row0.rfind("0,", 0), 0u);
  EXPECT_EQ(row1.rfind("1,", 0), 0u);
  EXPECT_NE(row0.substr(row0.find(',')), row1.substr(row1.find(',')));
  EXPECT_FALSE(std::getline(draws, more)) << "one row per trial";
  r = runNbv("simulate --trials 1 --world realistic --out " + tmp / "a" + common, tmp);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = runNbv("simulate --trials 1 --first-trial 1 --world realistic --out " + tmp / "b" + common,
             tmp);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = runNbv("simulate --merge " + tmp / "a" + " " + tmp / "b" + " --out " + tmp / "m", tmp);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(readText(tmp / "m/trials/world.csv"), readText(tmp / "w/trials/world.csv"));
  r = runNbv("simulate --trials 1 --first-trial 1 --out " + tmp / "i" + common, tmp);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_FALSE(readJson(tmp / "i/summary.json")["parameters"].contains("error_world"));
  EXPECT_FALSE(std::ifstream(tmp / "i/trials/world.csv").good());
  r = runNbv("simulate --merge " + tmp / "a" + " " + tmp / "i" + " --out " + tmp / "x", tmp);
  EXPECT_NE(r.exit_code, 0) << "slices of different worlds do not merge";
  r = runNbv("simulate --trials 1 --world nowhere --out " + tmp / "n" + common, tmp);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--world"), std::string::npos) << r.err;
}
