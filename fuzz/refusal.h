// What a fuzz target does with an input the reader refused: nothing, unless
// NEUROTILE_FUZZ_REFUSALS=1 is set, when the message is printed (to see, on replay, why each
// seed or regression input was refused or that it was accepted).
#pragma once

#include <exception>

namespace fuzz {

void note_refusal(const std::exception& refusal);
// Prints "accepted" under NEUROTILE_FUZZ_REFUSALS=1.
void note_accepted();

}  // namespace fuzz
