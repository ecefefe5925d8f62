#include "tools/profile_variant.h"

namespace tools {

nlohmann::json& profile_entry(nlohmann::json& root, const runtime::ProfileField& field) {
  return field.energy ? root["energy"][field.name] : root[field.name];
}

std::string varied_profile_json(const std::string& profile_json,
                                const runtime::HardwareProfile& varied, const std::string& name) {
  nlohmann::json root = nlohmann::json::parse(profile_json);
  root["name"] = name;
  runtime::for_each_profile_field(varied, [&](const runtime::ProfileField& f, const auto& member) {
    profile_entry(root, f)["value"] = member;
  });
  return root.dump(2);
}

}  // namespace tools
