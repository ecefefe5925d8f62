// A profile file's JSON with figures replaced: what `sensitivity --remap` recompiles with and
// what each point of `sweep` maps onto. Every other entry (units, sources, notes) stays as the
// file has it.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "runtime/hardware_profile.h"
#include "runtime/hardware_profile_fields.h"

namespace tools {

// The entry of `field` in a profile file's JSON: root[name], or root["energy"][name] for an
// energy figure; its "value" is the figure.
nlohmann::json& profile_entry(nlohmann::json& root, const runtime::ProfileField& field);

// The profile file's text with every figure's value set to `varied`'s and the name `name`.
std::string varied_profile_json(const std::string& profile_json,
                                const runtime::HardwareProfile& varied, const std::string& name);

}  // namespace tools
