// Hostile and damaged input files, full disks: one test per finding of the robustness review
// (issue "Nothing hangs, nothing is lost"). Each reproducer must end quickly with a message that
// names the file; no exception may escape, no cast of an unchecked value may happen (the
// sanitizer build runs these too).
#include <gtest/gtest.h>
#include <sys/resource.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "io_test_util.hpp"
#include "nbv/io/atomic_file.hpp"
#include "nbv/io/csv.hpp"
#include "nbv/io/observation_log.hpp"
#include "nbv/io/rig_file.hpp"
#include "nbv/io/scene_file.hpp"
#include "nbv/io/sequence.hpp"
#include "nbv/io/yaml_reader.hpp"
#include "nbv_test/data.hpp"

namespace nbv {
namespace {
namespace fs = std::filesystem;
using test::readText;
using test::TempDir;
using test::writeText;

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

const std::string kDefaultScene = nbv::test::defaultScenePath();

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

RigFile smallRig() {
  RigFile rf;
  rf.rig.image_width = 24;
  rf.rig.image_height = 16;
  rf.rig.focal_px = 30;
  rf.rig.cx = 12;
  rf.rig.cy = 8;
  rf.rig.baseline_m = 0.05;
  return rf;
}

/// Runs f and checks it took less than 2 s (the acceptance bound for every reproducer).
template <class F>
void withinTwoSeconds(F f) {
  const auto t0 = std::chrono::steady_clock::now();
  f();
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 2.0);
}

// --- 1. YAML that hangs or crashes OpenCV 4.6's FileStorage ----------------------------------

TEST(HostileYaml, TwoDocumentFileThatHangsFileStorageFailsFastNamingFileAndLine) {
  TempDir dir;
  writeText(dir / "r.yaml", "%YAML:1.0\n---\n  - a\n---\n  - b\n");
  withinTwoSeconds([&] {
    std::string why;
    EXPECT_FALSE(loadRigFile(dir / "r.yaml", &why));
    EXPECT_TRUE(contains(why, dir / "r.yaml" + ":4: a second YAML document")) << why;
    EXPECT_FALSE(loadScene(dir / "r.yaml", &why));
    EXPECT_TRUE(contains(why, dir / "r.yaml" + ":4:")) << why;
  });
}

TEST(HostileYaml, EmptyKeyThatThrowsLengthErrorIsAnErrorNamingFileAndLine) {
  TempDir dir;
  writeText(dir / "r.yaml", "%YAML:1.0\n---\na:\n  b: 1\n  :\n");
  std::string why;
  EXPECT_FALSE(loadRigFile(dir / "r.yaml", &why));
  EXPECT_TRUE(contains(why, dir / "r.yaml" + ":5: expected 'key: value'")) << why;
  EXPECT_FALSE(loadScene(dir / "r.yaml", &why));
  EXPECT_TRUE(contains(why, dir / "r.yaml" + ":5:")) << why;
}

TEST(HostileYaml, SceneImageWidth1e20IsRefusedNotCast) {
  TempDir dir;
  writeText(dir / "s.yaml",
            replaced(readText(kDefaultScene), "image_width: 1024", "image_width: 1e20"));
  std::string why;
  EXPECT_FALSE(loadScene(dir / "s.yaml", &why));
  EXPECT_TRUE(contains(why, dir / "s.yaml" + ": rig.image_width and rig.image_height must be"))
      << why;
}

TEST(HostileYaml, SceneGroundSeed1e30IsRefusedNotCast) {
  TempDir dir;
  writeText(dir / "s.yaml",
            replaced(readText(kDefaultScene), "ground_seed: 1", "ground_seed: 1e30"));
  std::string why;
  EXPECT_FALSE(loadScene(dir / "s.yaml", &why));
  EXPECT_EQ(why, dir / "s.yaml" + ": ground_seed must be an integer in the range of int");
}

TEST(HostileYaml, SceneTagId1e20IsRefusedNotCast) {
  TempDir dir;
  writeText(dir / "s.yaml", replaced(readText(kDefaultScene), "{ id: 0,", "{ id: 1e20,"));
  std::string why;
  EXPECT_FALSE(loadScene(dir / "s.yaml", &why));
  EXPECT_EQ(why, dir / "s.yaml" + ": key 'tags[0].id' must be an integer >= 0");
}

TEST(HostileYaml, NonIntegerImageWidthIsRefusedNotRounded) {
  TempDir dir;
  writeText(dir / "s.yaml",
            replaced(readText(kDefaultScene), "image_width: 1024", "image_width: 1024.7"));
  std::string why;
  EXPECT_FALSE(loadScene(dir / "s.yaml", &why));
  EXPECT_TRUE(contains(why, "must be integers")) << why;
  writeText(dir / "r.yaml",
            "image_width: 1024.7\nimage_height: 768\nfocal_px: 700\ncx: 512\ncy: 384\n"
            "baseline_m: 0.05\n");
  EXPECT_FALSE(loadRigFile(dir / "r.yaml", &why));
  EXPECT_EQ(why, dir / "r.yaml" + ": image_width and image_height must be integers in 1..16384");
}

TEST(HostileYaml, IntegerBeyondIntIsRefusedNotWrapped) {
  TempDir dir;
  // 4294968320 = 2^32 + 1024 would read as 1024 if FileStorage narrowed it.
  writeText(dir / "r.yaml",
            "image_width: 4294968320\nimage_height: 768\nfocal_px: 700\ncx: 512\ncy: 384\n"
            "baseline_m: 0.05\n");
  std::string why;
  EXPECT_FALSE(loadRigFile(dir / "r.yaml", &why));
  EXPECT_TRUE(contains(why, "must be integers")) << why;
}

TEST(HostileYaml, HugeMatrixIsRefusedBeforeFileStorageAllocatesIt) {
  TempDir dir;
  writeText(dir / "r.yaml",
            "image_width: 64\nimage_height: 48\nfocal_px: 50\ncx: 32\ncy: 24\nbaseline_m: 0.05\n"
            "K1: !!opencv-matrix\n   rows: 100000\n   cols: 100000\n   dt: d\n   data: [ 1. ]\n");
  withinTwoSeconds([&] {
    std::string why;
    EXPECT_FALSE(loadRigFile(dir / "r.yaml", &why));
    EXPECT_TRUE(contains(why, dir / "r.yaml" + ":8: matrix data holds 1 values, rows x cols"))
        << why;
  });
}

TEST(HostileYaml, OversizedAndBinaryFilesAreRefused) {
  TempDir dir;
  writeText(dir / "big.yaml", "a: " + std::string(kMaxYamlBytes, '1') + "\n");
  std::string why;
  EXPECT_FALSE(loadRigFile(dir / "big.yaml", &why));
  EXPECT_TRUE(contains(why, dir / "big.yaml" + ": too large for a rig file (larger than 8 MiB)"))
      << why;
  writeText(dir / "bin.yaml", std::string("a: 1\n\0\x01", 7));
  EXPECT_FALSE(loadRigFile(dir / "bin.yaml", &why));
  EXPECT_TRUE(contains(why, dir / "bin.yaml")) << why;
}

TEST(HostileYaml, FilesNbvAndOpenCvWriteStillRead) {
  // Every shipped scene.
  for (const auto& e : fs::directory_iterator(std::string(NBV_DATA_DIR) + "/scenes")) {
    std::string why;
    EXPECT_TRUE(loadScene(e.path().string(), &why)) << why;
  }
  TempDir dir;
  // A rig with the full stereo model, as saveRigFile (FileStorage) writes it.
  RigFile rf = smallRig();
  StereoModel m;
  m.K1 = (cv::Mat_<double>(3, 3) << 10, 0, 3.5, 0, 10, 2.5, 0, 0, 1);
  m.K2 = m.K1.clone();
  m.D1 = cv::Mat::zeros(1, 5, CV_64F);
  m.D2 = m.D1.clone();
  m.R = cv::Mat::eye(3, 3, CV_64F);
  m.T = (cv::Mat_<double>(3, 1) << -0.05, 0, 0);
  rf.model = m;
  rf.rms_px = 0.25;
  std::string why;
  ASSERT_TRUE(saveRigFile(dir / "rig.yaml", rf, &why)) << why;
  const auto back = loadRigFile(dir / "rig.yaml", &why);
  ASSERT_TRUE(back) << why;
  ASSERT_TRUE(back->model);
  EXPECT_EQ(cv::norm(back->model->K1, m.K1, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(back->model->T, m.T, cv::NORM_INF), 0.0);
  EXPECT_EQ(back->rms_px, 0.25);
  EXPECT_EQ(back->rig.image_width, 24);
  // Hand-written YAML: comments, a BOM, CRLF, quoted strings, a block list at the key's
  // indentation, a flow list over two lines.
  const auto y = parseYaml(
      "\xEF\xBB\xBF# c\r\nname: 'my scene' # c\r\ntags:\r\n- { id: 1,\r\n"
      "    x: 2 }\r\n- {id: 2, x: -3.5e-1}\r\nv: [1, 2,\r\n 3]\r\n",
      "h.yaml", &why);
  ASSERT_TRUE(y) << why;
  std::string name;
  EXPECT_TRUE(yamlText(y->root["name"], &name));
  EXPECT_EQ(name, "my scene");
  EXPECT_EQ(y->root["tags"].size(), 2u);
  double x = 0;
  EXPECT_TRUE(yamlNumber(y->root["tags"][1]["x"], &x));
  EXPECT_EQ(x, -0.35);
  EXPECT_EQ(y->root["v"].size(), 3u);
}

// --- 2. ASL data.csv naming "." or a folder --------------------------------------------------

TEST(HostileSequence, AslDataCsvNamingDotOrAFolderIsReportedNotThrown) {
  TempDir dir;
  std::string why;
  ASSERT_TRUE(saveRigFile(dir / "rig.yaml", smallRig(), &why)) << why;
  const cv::Mat img(16, 24, CV_8UC1, cv::Scalar(100));
  for (const char* cam : {"cam0", "cam1"}) {
    fs::create_directories(dir / (std::string("mav0/") + cam + "/data"));
    cv::imwrite(dir / (std::string("mav0/") + cam + "/data/1.png"), img);
  }
  writeText(dir / "mav0/cam1/data.csv", "#timestamp [ns],filename\n1,1.png\n2,1.png\n");
  writeText(dir / "mav0/cam0/data.csv", "#timestamp [ns],filename\n1,.\n");
  EXPECT_FALSE(SequenceReader::open(dir.str(), "", &why));
  EXPECT_EQ(why, dir / "mav0/cam0/data.csv" + ":2: column 2: '.' is not a file name");
  // A name that is a folder: open() succeeds, the frame is skipped naming the image path.
  fs::create_directories(dir / "mav0/cam0/data/sub");
  writeText(dir / "mav0/cam0/data.csv", "#timestamp [ns],filename\n1,sub\n2,1.png\n");
  auto seq = SequenceReader::open(dir.str(), "", &why);
  ASSERT_TRUE(seq) << why;
  SequenceFrame f;
  EXPECT_EQ(seq->next(&f, &why), ReadStatus::Skipped);
  EXPECT_EQ(why, dir / "mav0/cam0/data/sub" + ": is a folder, not an image");
  EXPECT_EQ(seq->next(&f, &why), ReadStatus::Ok) << why;
}

// --- 6. Images, CSV details ------------------------------------------------------------------

TEST(HostileSequence, PngDeclaringAHugeSizeIsRefusedBeforeDecoding) {
  TempDir dir;
  std::vector<uchar> png;
  cv::imencode(".png", cv::Mat(6, 8, CV_8UC1, cv::Scalar(7)), png);
  // IHDR width at bytes 16..19 (big endian): 100000.
  png[16] = 0;
  png[17] = 0x01;
  png[18] = 0x86;
  png[19] = 0xA0;
  writeText(dir / "a.png", std::string(png.begin(), png.end()));
  std::string why;
  EXPECT_FALSE(readPng(dir / "a.png", &why));
  EXPECT_EQ(why,
            dir / "a.png" +
                ": PNG image of 100000x6 px; nbv reads images of 1..16384 px per side and at most "
                "16777216 px (e.g. 4096x4096)");
}

TEST(HostileSequence, SixteenBitAndColourPngsConvertToEightBitGrey) {
  std::string note;
  cv::Mat g16(4, 4, CV_16UC1, cv::Scalar(65535));
  auto g = toGray8(g16, &note);
  ASSERT_TRUE(g);
  EXPECT_EQ(g->type(), CV_8UC1);
  EXPECT_EQ(g->at<uchar>(0, 0), 255);
  EXPECT_EQ(note, "16-bit grey converted to 8-bit grey");
  auto c = toGray8(cv::Mat(4, 4, CV_16UC3, cv::Scalar(0, 0, 65535)), &note);
  ASSERT_TRUE(c);
  EXPECT_EQ(c->type(), CV_8UC1);
  EXPECT_EQ(note, "16-bit colour converted to 8-bit grey");
  const cv::Mat grey(4, 4, CV_8UC1, cv::Scalar(9));
  auto same = toGray8(grey, &note);
  ASSERT_TRUE(same);
  EXPECT_TRUE(note.empty());
  EXPECT_FALSE(toGray8(cv::Mat(4, 4, CV_32FC1), &note));
  EXPECT_TRUE(contains(note, "unsupported pixel type")) << note;
}

TEST(HostileCsv, ByteOrderMarkInPosesCsvIsAccepted) {
  TempDir dir;
  writeText(dir / "poses.csv",
            "\xEF\xBB\xBF"
            "frame,x,y,theta\n0,0.5,0.25,0.125\n");
  std::string why;
  const auto poses = readPosesCsv(dir / "poses.csv", &why);
  ASSERT_TRUE(poses) << why;
  ASSERT_EQ(poses->size(), 1u);
  EXPECT_EQ((*poses)[0].second.r.x(), 0.5);
}

TEST(HostileCsv, TruncatedLastPosesRowIsReportedAndDropped) {
  TempDir dir;
  writeText(dir / "poses.csv", "frame,x,y,theta\n0,0.5,0.25,0.125\n1,0.5,0.25,0.12");
  std::string why;
  std::vector<std::string> warnings;
  const auto poses = readPosesCsv(dir / "poses.csv", &why, &warnings);
  ASSERT_TRUE(poses) << why;
  EXPECT_EQ(poses->size(), 1u);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(warnings[0],
            dir / "poses.csv" + ":3: last row has no line end (file cut short?); dropped");
}

TEST(HostileCsv, TruncatedLastObservationRowIsReportedAndDropped) {
  TempDir dir;
  const std::string row = "0,-1.5,0,0,3,512.25,498.5,0.5,-13.5,-0.1,-0.15,1e-05,2e-07,3e-05,,\n";
  writeText(dir / "o.csv", std::string(kObservationLogHeader) + "\n" + row + row.substr(0, 30));
  std::string why;
  std::vector<std::string> warnings;
  const auto rows = readObservationLog(dir / "o.csv", &why, &warnings);
  ASSERT_TRUE(rows) << why;
  EXPECT_EQ(rows->size(), 1u);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_TRUE(contains(warnings[0], dir / "o.csv" + ":3: last row has no line end")) << warnings[0];
}

TEST(HostileCsv, CsvNamedFolderIsAnErrorNotAnException) {
  TempDir dir;
  fs::create_directories(dir / "poses.csv");
  std::string why;
  EXPECT_FALSE(readPosesCsv(dir / "poses.csv", &why));
  EXPECT_EQ(why, dir / "poses.csv" + ": is a folder, not a CSV file");
}

// --- 5. Full disk / file-size limit ----------------------------------------------------------

/// Lowers the file-size limit (RLIMIT_FSIZE) for the scope, with SIGXFSZ ignored as the app
/// does, so writes past `bytes` fail with EFBIG exactly like a full disk.
class FileSizeLimit {
 public:
  explicit FileSizeLimit(rlim_t bytes) {
    old_handler_ = std::signal(SIGXFSZ, SIG_IGN);
    getrlimit(RLIMIT_FSIZE, &old_);
    rlimit lim = old_;
    lim.rlim_cur = bytes;
    ok_ = setrlimit(RLIMIT_FSIZE, &lim) == 0;
  }
  ~FileSizeLimit() {
    setrlimit(RLIMIT_FSIZE, &old_);
    std::signal(SIGXFSZ, old_handler_);
  }
  bool ok() const { return ok_; }

 private:
  rlimit old_{};
  void (*old_handler_)(int) = SIG_DFL;
  bool ok_ = false;
};

TEST(FullDisk, AtomicWriteFailsNamingTheFileAndLeavesNothingUnderTheFinalName) {
  TempDir dir;
  std::string why;
  {
    FileSizeLimit limit(1000);
    ASSERT_TRUE(limit.ok());
    EXPECT_FALSE(writeFileAtomic(dir / "summary.json", std::string(5000, 'x'), &why));
  }
  EXPECT_EQ(why, dir / "summary.json" + ": write failed (file size limit: File too large)");
  EXPECT_FALSE(fs::exists(dir / "summary.json"));
  EXPECT_FALSE(fs::exists(partialName(dir / "summary.json")));
  // An existing file is kept as it was.
  ASSERT_TRUE(writeFileAtomic(dir / "summary.json", "old\n", &why)) << why;
  {
    FileSizeLimit limit(1000);
    EXPECT_FALSE(writeFileAtomic(dir / "summary.json", std::string(5000, 'x'), &why));
  }
  EXPECT_EQ(readText(dir / "summary.json"), "old\n");
}

TEST(FullDisk, RigAndSceneSavesFailInsteadOfLeavingEmptyFiles) {
  TempDir dir;
  std::string why;
  const auto scene = loadScene(kDefaultScene, &why);
  ASSERT_TRUE(scene) << why;
  bool rig_ok = true, scene_ok = true;
  std::string rig_why, scene_why;
  {
    FileSizeLimit limit(40);
    rig_ok = saveRigFile(dir / "rig.yaml", smallRig(), &rig_why);
    scene_ok = saveScene(dir / "scene.yaml", *scene, &scene_why);
  }
  EXPECT_FALSE(rig_ok);
  EXPECT_FALSE(scene_ok);
  EXPECT_TRUE(contains(rig_why, dir / "rig.yaml" + ": write failed")) << rig_why;
  EXPECT_TRUE(contains(scene_why, dir / "scene.yaml" + ": write failed")) << scene_why;
  EXPECT_FALSE(fs::exists(dir / "rig.yaml"));
  EXPECT_FALSE(fs::exists(dir / "scene.yaml"));
}

TEST(FullDisk, RowByRowLogStaysValidToItsLastFullRow) {
  TempDir dir;
  std::string why;
  auto w = csv::Writer::create(dir / "log.csv", false, &why);
  ASSERT_TRUE(w) << why;
  w->row({"a", "b"});
  ASSERT_TRUE(w->flush(&why)) << why;
  bool failed = false;
  {
    FileSizeLimit limit(5000);
    for (int i = 0; i < 10000 && !failed; ++i) {
      w->field(i).field(std::string(37, 'x')).endRow();
      failed = !w->flush(&why);
    }
  }
  ASSERT_TRUE(failed);
  EXPECT_EQ(why, dir / "log.csv" + ": write failed (disk full or file-size limit?)");
  const std::string text = readText(dir / "log.csv");
  ASSERT_FALSE(text.empty());
  EXPECT_EQ(text.back(), '\n');
  EXPECT_LE(text.size(), 5000u);
  // Every row is whole: header plus rows of 2 fields.
  std::string why_read;
  auto r = csv::Reader::open(dir / "log.csv", &why_read);
  ASSERT_TRUE(r) << why_read;
  csv::Row row;
  int rows = 0;
  while (r->next(&row)) {
    EXPECT_EQ(row.fields.size(), 2u) << row.line;
    ++rows;
  }
  EXPECT_TRUE(r->truncation().empty());
  EXPECT_GT(rows, 50);
}

TEST(FullDisk, AtomicTableIsOnlyRenamedWhenComplete) {
  TempDir dir;
  std::string why;
  {
    auto w = csv::Writer::createAtomic(dir / "t.csv", &why);
    ASSERT_TRUE(w) << why;
    w->row({"a"});
    EXPECT_FALSE(fs::exists(dir / "t.csv"));
    // Destroyed without commit(): nothing under either name.
  }
  EXPECT_FALSE(fs::exists(dir / "t.csv"));
  EXPECT_FALSE(fs::exists(partialName(dir / "t.csv")));
  auto w = csv::Writer::createAtomic(dir / "t.csv", &why);
  ASSERT_TRUE(w) << why;
  w->row({"a"}).field(1).endRow();
  ASSERT_TRUE(w->commit(&why)) << why;
  EXPECT_EQ(readText(dir / "t.csv"), "a\n1\n");
}

}  // namespace
}  // namespace nbv
