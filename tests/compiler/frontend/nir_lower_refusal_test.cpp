// The graph-structure refusals of docs/nir.md "What is refused", each with the words of its
// message.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "nir_test_graphs.h"

namespace {

using namespace nirtest;

void lower(const nir::File& f, double dt = 1e-3) { frontend::lower_nir(f, options(dt, 2)); }

TEST(NirLowerRefusal, AnUnknownTypeIsNamed) {
  error_of([] { lower(chain({2}, {node("x", "Dropout")}, {2})); },
           {"NIR node 'x' (Dropout)", "does not lower NIR nodes of type 'Dropout'"});
}

TEST(NirLowerRefusal, AnEdgeToAMissingNodeIsRefused) {
  error_of([] {
    lower(file({input("in", {2}), output("out", {2})}, {{"in", "ghost"}, {"in", "out"}}));
  }, {"NIR edge 'in' -> 'ghost'", "no node named 'ghost'"});
}

TEST(NirLowerRefusal, AnOutputFedByNothingIsRefused) {
  error_of([] {
    lower(file({input("in", {2}), node("s", "Scale", {{"scale", scalar(2)}}), output("out", {2}),
                output("lonely", {2})},
               {{"in", "s"}, {"s", "out"}}));
  }, {"NIR node 'lonely' (Output)", "nothing feeds this Output"});
}

TEST(NirLowerRefusal, ANodeNoInputReachesIsRefused) {
  error_of([] {
    lower(file({input("in", {2}), node("s", "Scale", {{"scale", scalar(2)}}),
                node("island", "Scale", {{"scale", scalar(3)}}), output("out", {2})},
               {{"in", "s"}, {"s", "out"}, {"island", "out"}}));
  }, {"NIR node 'island' (Scale)", "no Input reaches it"});
}

TEST(NirLowerRefusal, ACycleThatIsNotTheRecurrentPatternIsNamed) {
  error_of([] {
    lower(file({input("in", {2}), node("a", "Scale", {{"scale", scalar(2)}}),
                node("b", "Scale", {{"scale", scalar(3)}}), output("out", {2})},
               {{"in", "a"}, {"a", "b"}, {"b", "a"}, {"b", "out"}}));
  }, {"cycle 'a' -> 'b' -> 'a'", "not the recurrent pattern"});
}

TEST(NirLowerRefusal, AnEdgeWhoseShapesDisagreeNamesBothEnds) {
  error_of([] {
    lower(chain({3}, {node("fc", "Linear", {{"weight", tensor({2, 2}, {1, 0, 0, 1})}})}, {2}));
  }, {"NIR edge 'in' -> 'fc'", "the source gives shape [3]", "Linear 'fc' takes [2]"});
  error_of([] {
    lower(file({input("a", {2}), input("b", {3}), node("s", "Scale", {{"scale", scalar(1)}}),
                output("out", {2})},
               {{"a", "s"}, {"b", "s"}, {"s", "out"}}));
  }, {"edges into 's' (Scale) disagree in shape", "'a' gives [2]", "'b' gives [3]"});
}

}  // namespace

// A conv2d's padding and dilation lower into one dense kernel: values beyond any network's are
// refused before anything is allocated (the nir fuzz target's padding of 1.1e16 asked for 2^60
// bytes), and so is a kernel that would pass the reader's per-tensor limit.
nir::Node conv_with(std::vector<std::pair<std::string, nir::Param>> extra) {
  std::vector<std::pair<std::string, nir::Param>> params{
      {"weight", tensor({1, 1, 3, 3}, std::vector<double>(9, 0.5))}};
  for (auto& p : extra) params.push_back(std::move(p));
  return node("conv", "Conv2d", std::move(params));
}

TEST(NirLowerRefusal, AConvPaddingBeyondTwoToThe31IsRefusedNamingIt) {
  error_of([] { lower(chain({1, 8, 8}, {conv_with({{"padding", vec({1.1e16, 1})}})}, {1, 8, 8})); },
           {"NIR node 'conv' (Conv2d)", "parameter 'padding' holds 1.1e+16",
            "a whole number within +-2147483647"});
  error_of([] { lower(chain({1, 8, 8}, {conv_with({{"dilation", vec({1, -3e9})}})}, {1, 8, 8})); },
           {"parameter 'dilation' holds -3e+09"});
}

TEST(NirLowerRefusal, AConvWhoseDilatedKernelPassesTheTensorLimitIsRefused) {
  error_of([] {
    lower(chain({1, 8, 8},
                {conv_with({{"padding", vec({20000, 20000})}, {"dilation", vec({20000, 20000})}})},
                {1, 8, 8}));
  }, {"its kernel, dilated and padded as one conv2d weight, would be a tensor of shape "
      "[1, 1, 40001, 40001]",
      "limit of 134217728 elements"});
}

// A pooling kernel is made from its parameters alone: one wider than its padded input is refused
// before it is made (the nir fuzz target's SumPool2d of kernel 3 302 246 x 2 on an input of 4 x 4
// asked for 211 MB first). Here the kernel would also pass the per-tensor limit, so the words
// show which check came first.
TEST(NirLowerRefusal, APoolKernelWiderThanItsPaddedInputIsRefusedBeforeItIsMade) {
  for (const char* type : {"SumPool2d", "AvgPool2d"})
    error_of([type] {
      lower(chain({4, 4, 4}, {node("pool", type, {{"kernel_size", vec({1e9, 2})}})}, {4, 1, 2}));
    }, {"NIR node 'pool' (" + std::string(type) + ")",
        "its kernel (1000000000 wide with dilation) is larger than its input axis of 4 padded by "
        "0 + 0"});
}
