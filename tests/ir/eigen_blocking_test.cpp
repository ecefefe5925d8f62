#include <gtest/gtest.h>

#include "ir/kernels/eigen_maps.h"

namespace {

// The inner-dimension blocking of every product is planned for a 48 KiB L1 whatever the CPU
// reports, so float sums are blocked alike on every x86-64.
TEST(EigenBlocking, ProductsArePlannedForA48KiBL1OnEveryCpu) {
  EXPECT_TRUE(ir::kernels::kEigenBlockingPinned);
  EXPECT_EQ(Eigen::l1CacheSize(), 48 * 1024);
}

}  // namespace
