// A PyTorch checkpoint's data.pkl, unpickled into a value tree (pickle_machine.h), made into a
// Checkpoint: the dict that holds the weights found (or named), its tensors materialised from
// their storages through their offsets and strides, and every other entry listed as skipped
// (docs/pt-reader.md).
#pragma once

#include "compiler/frontend/checkpoint.h"
#include "compiler/frontend/pt_zip.h"

namespace frontend {

// The checkpoint in `archive`; errors (ir::Error) name the file, the entry and the fix.
Checkpoint read_pt_archive(PtArchive& archive, const CheckpointOptions& options);

// The dicts tried, in order, when the top level holds no tensors and no --state-dict-key is given.
const std::vector<std::string>& state_dict_candidates();

}  // namespace frontend
