// Seeds of the pt target: the well-formed .pt files of the reader's tests (every dtype, views,
// nested dicts, a Lightning-style checkpoint, DDP prefixes, pickle protocols 2-5), written by
// Debian's torch through tests/compiler/frontend/pt/write_pt_files.py.
#include <string>

#include "fuzz/seeds/seeds.h"

NEUROTILE_FUZZ_SEEDS(pt) {
  fuzz::run_seed_command("/usr/bin/python3 " + fuzz::source_dir() +
                         "/tests/compiler/frontend/pt/write_pt_files.py --seeds " + folder);
}
