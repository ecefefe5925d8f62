// The parameter refusals of docs/nir.md "What is refused" (neurons, delays, and the parameter
// checks every node shares), each with the words of its message.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "nir_test_graphs.h"

namespace {

using namespace nirtest;

nir::Node lif(double tau = 0.01, double r = 1.0) {
  return node("lif", "LIF", {{"tau", vec({tau, tau})}, {"r", vec({r, r})},
                             {"v_leak", vec({0, 0})}, {"v_threshold", vec({1, 1})}});
}

void lower(const nir::File& f, double dt = 1e-3) { frontend::lower_nir(f, options(dt, 2)); }

TEST(NirLowerParamRefusal, AMissingParameterIsNamed) {
  error_of([] { lower(chain({2}, {node("lif", "LIF", {{"tau", scalar(0.01)}})}, {2})); },
           {"NIR node 'lif' (LIF)", "parameter 'r' is missing"});
}

TEST(NirLowerParamRefusal, NanAndInfinityAreRefused) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  error_of([&] { lower(chain({2}, {lif(nan)}, {2})); },
           {"NIR node 'lif' (LIF)", "parameter 'tau'", "non-finite"});
  error_of([&] {
    lower(chain({2}, {node("fc", "Linear", {{"weight", tensor({2, 2}, {1, INFINITY, 0, 1})}})},
                {2}));
  }, {"NIR node 'fc' (Linear)", "parameter 'weight'", "non-finite", "element 1"});
}

TEST(NirLowerParamRefusal, ParameterShapesThatDisagreeAreRefused) {
  error_of([] {
    lower(chain({2}, {node("lif", "LIF", {{"tau", vec({0.01, 0.01, 0.01})}, {"r", scalar(1)},
                                          {"v_leak", scalar(0)}, {"v_threshold", scalar(1)}})},
                {2}));
  }, {"NIR node 'lif' (LIF)", "parameter 'tau' has shape [3]", "[2] neurons"});
  error_of([] {
    lower(chain({3}, {node("fc", "Affine", {{"weight", tensor({2, 3}, {1, 2, 3, 4, 5, 6})},
                                            {"bias", vec({1, 2, 3})}})},
                {2}));
  }, {"NIR node 'fc' (Affine)", "parameter 'bias' has shape [3]", "one bias per output"});
}

TEST(NirLowerParamRefusal, ANonPositiveTimeConstantIsRefused) {
  error_of([] { lower(chain({2}, {lif(0.0)}, {2})); },
           {"NIR node 'lif' (LIF)", "parameter 'tau' holds 0", "must be > 0"});
}

TEST(NirLowerParamRefusal, DtAboveTauNamesTheLargestDtAllowed) {
  error_of([] { lower(chain({2}, {lif(0.0005)}, {2}), 1e-3); },
           {"NIR node 'lif' (LIF)", "dt/tau = 2 > 1", "unstable",
            "the largest dt allowed is 0.0005 s", "--dt 0.0005"});
}

TEST(NirLowerParamRefusal, ANonPositiveGainIsRefused) {
  error_of([] { lower(chain({2}, {lif(0.01, -1.0)}, {2})); },
           {"NIR node 'lif' (LIF)", "parameter 'r' holds -1", "gain > 0"});
  error_of([] {
    lower(chain({2}, {node("c", "CubaLIF", {{"tau_mem", scalar(0.01)}, {"tau_syn", scalar(0.01)},
                                            {"r", scalar(1)}, {"v_leak", scalar(0)},
                                            {"w_in", scalar(0)}, {"v_threshold", scalar(1)}})},
                {2}));
  }, {"NIR node 'c' (CubaLIF)", "parameter 'w_in' holds 0", "gain > 0"});
}

TEST(NirLowerParamRefusal, ADelayThatIsNoWholeNumberOfStepsIsRefused) {
  error_of([] { lower(chain({2}, {node("d", "Delay", {{"delay", scalar(0.0025)}})}, {2})); },
           {"NIR node 'd' (Delay)", "2.5 steps", "not a whole number"});
}

TEST(NirLowerParamRefusal, NeuronsWithoutDtAskForIt) {
  error_of([] {
    frontend::NirLowerOptions o;
    frontend::lower_nir(chain({2}, {lif()}, {2}), o);
  }, {"NIR node 'lif' (LIF)", "pass --dt"});
}

}  // namespace

// A file of a few KiB can declare 2^27 neurons; a parameter that does not fit them is refused
// before any tensor of every neuron is made (the nir fuzz target's IF of [4, 4, 8 355 844] with
// an `r` of [4, 4, 4] made 5 GB first; fuzz/regressions/nir/neuron_parameter_misfit_2e27.nir,
// which the fuzz step replays under its 128 MiB allocation limit). So the shape of every
// parameter is refused before the value of any: a gain r <= 0 is found only in the tensor of
// every neuron.
TEST(NirLowerParamRefusal, EveryParameterShapeIsCheckedBeforeAnyTensorOfEveryNeuronIsMade) {
  error_of([] {
    lower(chain({4, 4, 8355844},
                {node("if1", "IF", {{"r", tensor({4, 4, 4}, std::vector<double>(64, 1.0))},
                                    {"v_threshold", scalar(1)}})},
                {4, 4, 8355844}));
  }, {"NIR node 'if1' (IF)", "parameter 'r' has shape [4, 4, 4]", "[4, 4, 8355844] neurons"});
  error_of([] {
    lower(chain({2}, {node("if1", "IF", {{"r", scalar(-1)}, {"v_threshold", vec({1, 1, 1})}})},
                {2}));
  }, {"NIR node 'if1' (IF)", "parameter 'v_threshold' has shape [3]", "[2] neurons"});
}
