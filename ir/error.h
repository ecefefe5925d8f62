// The one exception type of neurotile: a message a user can act on.
#pragma once

#include <stdexcept>
#include <string>

namespace ir {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

}  // namespace ir
