// Errors for bad input: every reader reports which file, what is wrong and where, in one line.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

namespace gimbal {

// Thrown by readers for input they cannot use; what() is
// "FILE: what is wrong (at offset N)" or "(at line N)" or without a location.
class LoadError : public std::runtime_error {
 public:
  LoadError(const std::string& file, const std::string& problem)
      : std::runtime_error(file + ": " + problem) {}
  static LoadError AtOffset(const std::string& file, const std::string& problem, uint64_t offset) {
    return LoadError(file, problem + " (at offset " + std::to_string(offset) + ")");
  }
  static LoadError AtLine(const std::string& file, const std::string& problem, uint64_t line) {
    return LoadError(file, problem + " (at line " + std::to_string(line) + ")");
  }
};

}  // namespace gimbal
