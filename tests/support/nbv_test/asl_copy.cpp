#include "nbv_test/asl_copy.hpp"

#include <filesystem>
#include <memory>

#include "nbv/io/csv.hpp"
#include "nbv/io/sequence.hpp"

namespace nbv::test {
namespace {
namespace fs = std::filesystem;

std::string joinPath(const std::string& dir, const std::string& rel) {
  return (fs::path(dir) / rel).string();
}

bool copyFile(const std::string& from, const std::string& to, std::string* why) {
  std::error_code ec;
  fs::copy_file(from, to, fs::copy_options::overwrite_existing, ec);
  if (ec) {
    if (why) *why = "cannot copy " + from + " to " + to + ": " + ec.message();
    return false;
  }
  return true;
}

}  // namespace

bool writeAslCopy(const std::string& seq_dir, const std::string& asl_dir, std::string* why,
                  const AslCopyOptions& options) {
  auto seq = SequenceReader::open(seq_dir, "", why);
  if (!seq) return false;
  if (seq->layout() != SequenceLayout::Design) {
    if (why) *why = seq_dir + ": not a nbv-layout sequence (left/ right/)";
    return false;
  }
  std::error_code ec;
  for (const char* cam : {"cam0", "cam1"}) {
    fs::create_directories(fs::path(asl_dir) / "mav0" / cam / "data", ec);
    if (ec) {
      if (why) *why = asl_dir + ": cannot create mav0/" + cam + "/data: " + ec.message();
      return false;
    }
  }
  auto cam0 = csv::Writer::create(joinPath(asl_dir, "mav0/cam0/data.csv"), false, why);
  if (!cam0) return false;
  auto cam1 = csv::Writer::create(joinPath(asl_dir, "mav0/cam1/data.csv"), false, why);
  if (!cam1) return false;
  std::unique_ptr<csv::Writer> poses;
  if (seq->hasPoses()) {
    poses = csv::Writer::create(joinPath(asl_dir, "poses.csv"), false, why);
    if (!poses) return false;
    poses->row({"frame", "x", "y", "theta"});
  }
  cam0->row({"#timestamp [ns]", "filename"});
  cam1->row({"#timestamp [ns]", "filename"});
  std::int64_t k = 0;
  for (const auto& e : seq->entries()) {
    const std::int64_t t = options.start_ns + k * options.period_ns;
    const std::string name = std::to_string(t) + ".png";
    if (!e.left.empty()) {
      if (!copyFile(joinPath(seq_dir, e.left), joinPath(asl_dir, "mav0/cam0/data/" + name), why))
        return false;
      cam0->field(t).field(name).endRow();
    }
    if (!e.right.empty()) {
      if (!copyFile(joinPath(seq_dir, e.right), joinPath(asl_dir, "mav0/cam1/data/" + name), why))
        return false;
      cam1->field(t).field(name).endRow();
    }
    if (poses) {
      if (const auto pose = seq->poseOf(e.index))
        poses->field(k).field(pose->r.x()).field(pose->r.y()).field(pose->theta).endRow();
    }
    ++k;
  }
  if (!cam0->flush(why) || !cam1->flush(why) || (poses && !poses->flush(why))) return false;
  if (!copyFile(joinPath(seq_dir, "rig.yaml"), joinPath(asl_dir, "rig.yaml"), why)) return false;
  if (seq->targets() &&
      !copyFile(joinPath(seq_dir, "targets.csv"), joinPath(asl_dir, "targets.csv"), why))
    return false;
  std::error_code ec_noise;
  if (fs::exists(joinPath(seq_dir, "noise.yaml"), ec_noise) &&
      !copyFile(joinPath(seq_dir, "noise.yaml"), joinPath(asl_dir, "noise.yaml"), why))
    return false;
  return true;
}

}  // namespace nbv::test
