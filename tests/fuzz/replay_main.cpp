// Replays the committed inputs of one fuzz target (its seed corpus and every input that once
// crashed it, regressions/<target>/) through LLVMFuzzerTestOneInput, without libFuzzer: a crash,
// a sanitizer report or a trap fails the test. Built once per target (see CMakeLists.txt).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {

namespace fs = std::filesystem;

std::vector<fs::path> inputs(const char* dir) {
  std::vector<fs::path> out;
  if (!fs::is_directory(dir)) return out;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.is_regular_file() && e.path().filename().string()[0] != '.') out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

void replay(const std::vector<fs::path>& files) {
  for (const auto& f : files) {
    SCOPED_TRACE(f.string());
    std::ifstream in(f, std::ios::binary);
    ASSERT_TRUE(in) << "cannot read " << f;
    const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_EQ(LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()), 0);
  }
}

TEST(FuzzReplay, SeedCorpus) {
  const auto files = inputs(SACCADE_FUZZ_CORPUS);
  ASSERT_FALSE(files.empty()) << "no seed corpus in " << SACCADE_FUZZ_CORPUS;
  replay(files);
}

TEST(FuzzReplay, Regressions) {
  const auto files = inputs(SACCADE_FUZZ_REGRESSIONS);
  if (files.empty()) GTEST_SKIP() << "no regression inputs in " << SACCADE_FUZZ_REGRESSIONS;
  replay(files);
}

}  // namespace

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
