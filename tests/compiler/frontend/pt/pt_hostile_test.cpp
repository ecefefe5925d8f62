// The .pt reader on hostile and damaged files (write_pt_files.py): each is refused by name, and
// nothing in it runs (the payloads would create a file beside them).
#include <gtest/gtest.h>

#include <filesystem>

#include "compiler/frontend/checkpoint.h"
#include "tests/compiler/frontend/pt/pt_files.h"
#include "tests/testing.h"

namespace {

using testing_helpers::message_of;

std::string refusal(const std::string& dir, const std::string& name) {
  return message_of([&] { frontend::read_checkpoint(dir + "/" + name); });
}

TEST(PtHostile, GlobalOsSystemIsRefusedWhereItIsLoadedAndNothingRuns) {
  REQUIRE_PT_FILES(dir);
  const std::string message = refusal(dir, "global_os_system.pt");
  EXPECT_CONTAINS(message, "cannot read PyTorch checkpoint '" + dir + "/global_os_system.pt'");
  EXPECT_CONTAINS(message, "entry 'global_os_system/data.pkl', byte ");
  EXPECT_CONTAINS(message, "GLOBAL 'os.system' while building 'hook'");
  EXPECT_CONTAINS(message, "torch.save(model.state_dict(), path)");
  EXPECT_FALSE(std::filesystem::exists(dir + "/ran_os_system"));
}

TEST(PtHostile, BuiltinsEvalIsRefusedAndNothingRuns) {
  REQUIRE_PT_FILES(dir);
  EXPECT_CONTAINS(refusal(dir, "builtins_eval.pt"), "GLOBAL 'builtins.eval' while building 'hook'");
  EXPECT_FALSE(std::filesystem::exists(dir + "/ran_eval"));
}

TEST(PtHostile, PosixSystemThroughStackGlobalIsRefusedAndNothingRuns) {
  REQUIRE_PT_FILES(dir);
  EXPECT_CONTAINS(refusal(dir, "posix_system_stack_global.pt"),
                  "STACK_GLOBAL 'posix.system' while building 'hook'");
  EXPECT_FALSE(std::filesystem::exists(dir + "/ran_stack_global"));
}

TEST(PtHostile, AllowingAGlobalMakesItInertNeverCalled) {
  REQUIRE_PT_FILES(dir);
  frontend::CheckpointOptions options;
  options.inert_globals = {"posix.system"};
  const frontend::Checkpoint c =
      frontend::read_pt(dir + "/posix_system_stack_global.pt", options);
  EXPECT_EQ(c.tensors.at("w").data, (std::vector<double>{1, 1}));
  ASSERT_EQ(c.skipped.size(), 1u);
  EXPECT_EQ(c.skipped[0].key, "hook");
  EXPECT_EQ(c.skipped[0].what, "posix.system record (inert, never called)");
  EXPECT_FALSE(std::filesystem::exists(dir + "/ran_stack_global"));
}

TEST(PtHostile, AHugeMemoIndexIsRefusedBeforeAnythingIsAllocatedForIt) {
  REQUIRE_PT_FILES(dir);
  const std::string message = refusal(dir, "huge_memo.pt");
  EXPECT_CONTAINS(message, "byte 3: LONG_BINPUT memo index 4294967295 is beyond the reader's limit");
}

TEST(PtHostile, AStackDeeperThanTheLimitIsRefused) {
  REQUIRE_PT_FILES(dir);
  EXPECT_CONTAINS(refusal(dir, "deep_stack.pt"),
                  "EMPTY_LIST would make the stack deeper than 131072 values");
}

TEST(PtHostile, AListThatContainsItselfIsRefusedByTheNestingBound) {
  REQUIRE_PT_FILES(dir);
  EXPECT_CONTAINS(refusal(dir, "self_containing_list.pt"), "nest deeper than 64 levels at 'w.0.0");
}

TEST(PtHostile, ATruncatedZipIsRefusedAsDamaged) {
  REQUIRE_PT_FILES(dir);
  const std::string message = refusal(dir, "truncated.pt");
  EXPECT_CONTAINS(message, "truncated.pt': it is not a readable zip archive (libzip: ");
  EXPECT_CONTAINS(message, "damaged or truncated");
}

TEST(PtHostile, AZipBombIsRefusedBeforeItIsInflated) {
  REQUIRE_PT_FILES(dir);
  const std::string message = refusal(dir, "zip_bomb.pt");
  EXPECT_CONTAINS(message, "entry 'bomb/data.pkl': it declares 67108864 bytes inflated from ");
  EXPECT_CONTAINS(message, "beyond the reader's limit of 100 times");
}

TEST(PtHostile, AStorageShorterThanItsTensorIsRefused) {
  REQUIRE_PT_FILES(dir);
  const std::string message = refusal(dir, "short_storage.pt");
  EXPECT_CONTAINS(message, "entry 'archive/data/0': tensor 'w': its storage declares 6 "
                           "elements of f32 (4 bytes each), but the entry holds 12 bytes");
}

TEST(PtHostile, AViewOutsideItsStorageIsRefused) {
  REQUIRE_PT_FILES(dir);
  EXPECT_CONTAINS(refusal(dir, "view_outside_storage.pt"),
                  "tensor 'w' (size [3], stride [1], offset 2) reaches element 4 of a storage of 4");
}

TEST(PtHostile, ABigEndianCheckpointIsRefusedNamingTheFix) {
  REQUIRE_PT_FILES(dir);
  const std::string message = refusal(dir, "big_endian.pt");
  EXPECT_CONTAINS(message, "entry 'archive/byteorder': the checkpoint was saved on a big-endian");
  EXPECT_CONTAINS(message, "little-endian");
}

}  // namespace
