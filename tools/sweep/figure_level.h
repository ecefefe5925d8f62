// Which compile stage a profile figure's change first reaches (docs/design-space.md, "What
// points share"): the points of a sweep that differ only in figures of a later stage share the
// stages before it.
#pragma once

#include "runtime/hardware_profile_fields.h"

namespace sweep {

enum class FigureLevel {
  quantize,   // membrane_bits: the fixed-point graph
  partition,  // read by the partition (compiler/mapping/partition.cpp, fold_work.cpp, traffic.cpp)
  mapping,    // read by the design rules, the core map's checks or kept in the binary only
  simulate,   // read by the simulator's timing or energy models alone
};
FigureLevel figure_level(const runtime::ProfileField& field);
const char* figure_level_name(FigureLevel level);

}  // namespace sweep
