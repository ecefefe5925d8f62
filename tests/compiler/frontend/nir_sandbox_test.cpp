// The NIR reader's child process (compiler/frontend/nir_sandbox.h): the File's byte stream round
// trip on the corpus, the refusal of a truncated or garbled stream, and what the parent makes of a
// child that crashes, loops, runs out of memory, throws or answers more than a pipe holds.
#include "compiler/frontend/nir_sandbox.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "compiler/frontend/nir_file.h"
#include "ir/error.h"
#include "tests/test_paths.h"
#include "tests/testing.h"

namespace {

namespace fs = std::filesystem;
using frontend::nir::decode_file;
using frontend::nir::encode_file;
using frontend::nir::File;
using frontend::nir::read_in_child;
using testing_helpers::message_of;

std::vector<std::string> corpus_files(const std::string& dir) {
  std::vector<std::string> files;
  for (const auto& entry : fs::directory_iterator(dir))
    if (entry.path().extension() == ".nir") files.push_back(entry.path().string());
  return files;
}

TEST(NirSandboxTest, EveryCorpusFileReadInTheChildIsTheFileReadInProcess) {
  REQUIRE_NIR_CORPUS(dir);
  int read = 0;
  for (const std::string& path : corpus_files(dir)) {
    const std::string in_process = message_of([&] { frontend::nir::read_nir_in_process(path); });
    const std::string in_child = message_of([&] { frontend::nir::read_nir(path); });
    EXPECT_EQ(in_child, in_process) << path;
    if (in_process != "(no ir::Error thrown)") continue;
    const File a = frontend::nir::read_nir_in_process(path), b = frontend::nir::read_nir(path);
    EXPECT_EQ(b.path, path);
    EXPECT_EQ(encode_file(b), encode_file(a)) << path;  // every field, values bit for bit
    ++read;
  }
  EXPECT_GT(read, 20);
}

TEST(NirSandboxTest, TheStreamOfEveryCorpusFileDecodesToTheSameFile) {
  REQUIRE_NIR_CORPUS(dir);
  for (const std::string& path : corpus_files(dir)) {
    File file;
    if (message_of([&] { file = frontend::nir::read_nir_in_process(path); }) != "(no ir::Error thrown)")
      continue;
    const std::string bytes = encode_file(file);
    const File back = decode_file(bytes, "copy.nir");
    EXPECT_EQ(back.path, "copy.nir");
    EXPECT_EQ(back.version, file.version);
    EXPECT_EQ(back.graph.nodes.size(), file.graph.nodes.size());
    EXPECT_EQ(back.graph.edges, file.graph.edges);
    EXPECT_EQ(encode_file(back), bytes) << path;
  }
}

TEST(NirSandboxTest, EveryTruncationOfAStreamIsRefusedNamingTheFile) {
  REQUIRE_NIR_CORPUS(dir);
  const File file = frontend::nir::read_nir_in_process(dir + "/fc_lif_net.nir");
  const std::string bytes = encode_file(file);
  ASSERT_GT(bytes.size(), 100u);
  for (size_t n = 0; n < bytes.size(); ++n)
    EXPECT_CONTAINS(message_of([&] { decode_file(std::string_view(bytes).substr(0, n), "net.nir"); }),
                    "cannot read NIR file 'net.nir': the reader's child process sent a damaged answer");
  EXPECT_CONTAINS(message_of([&] { decode_file(bytes + "x", "net.nir"); }), "1 bytes after the File");
}

// A small File built here, so that its stream's layout is known.
File small_file() {
  File f;
  f.version = "0.1";
  f.graph.type = "NIRGraph";
  frontend::nir::Param p;
  p.tensor = ir::make_tensor({2}, 1.5, ir::DType::f64);
  f.graph.params.emplace("w", p);
  return f;
}

TEST(ChildReaderStreamTest, GarbledCountsDtypesAndFlagsAreRefused) {
  const std::string bytes = encode_file(small_file());
  // version (8 + 3), name (8 + 0), type (8 + 8), param count (8), key (8 + 1), text flag (1), dtype
  const size_t count_at = 8 + 3 + 8 + 8 + 8, flag_at = count_at + 8 + 8 + 1, dtype_at = flag_at + 1;
  std::string huge_count = bytes;
  huge_count.replace(count_at, 8, std::string(8, '\xff'));
  EXPECT_CONTAINS(message_of([&] { decode_file(huge_count, "n.nir"); }), "damaged answer");
  std::string bad_flag = bytes;
  bad_flag[flag_at] = '\x07';
  EXPECT_CONTAINS(message_of([&] { decode_file(bad_flag, "n.nir"); }), "a text flag of 7");
  std::string bad_dtype = bytes;
  bad_dtype[dtype_at] = '\x42';
  EXPECT_CONTAINS(message_of([&] { decode_file(bad_dtype, "n.nir"); }), "dtype 66");
  std::string huge_values = bytes;
  huge_values.replace(dtype_at + 1 + 8 + 8, 8, std::string(8, '\x7f'));
  EXPECT_CONTAINS(message_of([&] { decode_file(huge_values, "n.nir"); }), "values at byte");
  EXPECT_EQ(encode_file(decode_file(bytes, "n.nir")), bytes);
}

TEST(ChildReaderStreamTest, NodesNestedBeyondTheReadersLimitAreRefused) {
  File f = small_file();
  frontend::nir::Node* deepest = &f.graph;
  for (int depth = 1; depth <= frontend::nir::kMaxNesting + 1; ++depth) {
    deepest->nodes.emplace_back();
    deepest = &deepest->nodes.back();
  }
  EXPECT_CONTAINS(message_of([&] { decode_file(encode_file(f), "deep.nir"); }), "nested deeper than");
  f.graph.nodes.front().nodes.clear();
  EXPECT_NO_THROW(decode_file(encode_file(f), "deep.nir"));
}

constexpr uint64_t kNoLimit = 0;

TEST(ChildReaderTest, ReturnsTheChildsFileWithThePathSet) {
  const File f = read_in_child("a.nir", [] { return small_file(); }, 10, kNoLimit);
  EXPECT_EQ(f.path, "a.nir");
  EXPECT_EQ(encode_file(f), encode_file(small_file()));
}

TEST(ChildReaderTest, AnAnswerLargerThanThePipeBufferArrivesWhole) {
  File big = small_file();
  big.graph.params["w"].tensor = ir::make_tensor({1 << 20}, 0.25, ir::DType::f32);  // 8 MiB
  const File f = read_in_child("big.nir", [&] { return big; }, 60, kNoLimit);
  EXPECT_EQ(encode_file(f), encode_file(big));
}

TEST(ChildReaderTest, TheChildsErrorIsRethrownWithItsMessage) {
  EXPECT_EQ(message_of([] {
              read_in_child("e.nir", []() -> File { throw ir::Error("cannot read NIR file 'e.nir': bad"); },
                            10, kNoLimit);
            }),
            "cannot read NIR file 'e.nir': bad");
}

TEST(ChildReaderTest, ACrashOfTheChildIsAnErrorNamingTheSignalAndTheFix) {
  const std::string m = message_of([] {
    read_in_child("c.nir", []() -> File { std::abort(); }, 10, kNoLimit);
  });
  EXPECT_CONTAINS(m, "cannot read NIR file 'c.nir': the HDF5 library crashed (SIGABRT) reading it");
  EXPECT_CONTAINS(m, "export it again (nir.write)");
}

TEST(ChildReaderTest, AChildThatNeverFinishesIsStoppedAtTheTimeLimit) {
  const std::string m = message_of([] {
    read_in_child("l.nir", []() -> File {
      volatile unsigned spin = 0;
      for (;;) spin = spin + 1;
    }, 1, kNoLimit);
  });
  EXPECT_CONTAINS(m, "cannot read NIR file 'l.nir': the HDF5 library did not finish within 1 s");
}

TEST(ChildReaderTest, AChildThatExitsWithoutAnAnswerIsAnError) {
  EXPECT_CONTAINS(message_of([] { read_in_child("x.nir", []() -> File { _exit(7); }, 10, kNoLimit); }),
                  "stopped the reader process (exit status 7)");
}

TEST(ChildReaderTest, NothingTheChildPrintsReachesStderr) {
  ::testing::internal::CaptureStderr();
  message_of([] {
    read_in_child("p.nir", []() -> File {
      std::fputs("HDF5-DIAG: noise\n", stderr);
      std::abort();
    }, 10, kNoLimit);
  });
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
}

#if !defined(__SANITIZE_ADDRESS__)
TEST(ChildReaderTest, AnAllocationBeyondTheMemoryLimitIsAnErrorNamingTheLimit) {
  const std::string m = message_of([] {
    read_in_child("m.nir", []() -> File {
      std::vector<char> huge(std::size_t{8} << 30);
      huge[12345] = 1;
      return small_file();
    }, 10, uint64_t{1} << 30);
  });
  EXPECT_CONTAINS(m, "cannot read NIR file 'm.nir': reading it ran out of the reader's 1.0 GiB memory limit");
}
#endif

TEST(ChildReaderTest, TheMemoryLimitGrowsWithTheFile) {
  EXPECT_EQ(frontend::nir::child_memory_limit(0), uint64_t{4} << 30);
  EXPECT_EQ(frontend::nir::child_memory_limit(1 << 20), (uint64_t{4} << 30) + (uint64_t{16} << 20));
}

}  // namespace
