// libFuzzer harness: rig files (loadRigFile).
#include "fuzz_util.hpp"
#include "nbv/io/rig_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string why;
  const auto rig = nbv::loadRigFile(nbv::fuzz::inputFile(data, size, "rig.yaml"), &why);
  if (!rig && why.find("rig.yaml") == std::string::npos) std::abort();  // message names the file
  if (rig && !rig->rig.isValid()) std::abort();
  return 0;
}
