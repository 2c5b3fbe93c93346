// Recoverable errors are exceptions carrying a readable message (where + what).
#pragma once
#include <stdexcept>
#include <string>

namespace dkvins {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Bad configuration: message names file, key and the expected type/value.
class ConfigError : public Error {
 public:
  using Error::Error;
};

// Bad input data: message names the file and, where known, the line.
class DataError : public Error {
 public:
  using Error::Error;
};

}  // namespace dkvins
