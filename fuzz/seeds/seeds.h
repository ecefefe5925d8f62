// The seed writers of fuzz_make_seeds: each fuzz/seeds/<name>_seeds.cpp registers one with
// NEUROTILE_FUZZ_SEEDS(name) { ... } writing the starting inputs of target <name> into `folder`.
#pragma once

#include <functional>
#include <map>
#include <string>

namespace fuzz {

using SeedWriter = std::function<void(const std::string& folder)>;

// Every registered writer, by target name.
std::map<std::string, SeedWriter>& seed_writers();

// Writes `bytes` to folder/name (helper for the writers).
void write_seed(const std::string& folder, const std::string& name, const std::string& bytes);

struct SeedRegistration {
  SeedRegistration(const std::string& name, SeedWriter writer) {
    seed_writers().emplace(name, std::move(writer));
  }
};

}  // namespace fuzz

#define NEUROTILE_FUZZ_SEEDS(name)                                                  \
  static void write_##name##_seeds(const std::string& folder);                      \
  static const ::fuzz::SeedRegistration name##_seed_registration(#name,             \
                                                                 write_##name##_seeds); \
  static void write_##name##_seeds(const std::string& folder)
