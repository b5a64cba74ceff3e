// Error types shared by every module.
//
// A broken precondition or bad input is an exception whose message a user can act on: it names
// the file (and line or field where there is one), what was found and what was expected.
// Numerical failures are returned as statuses by the algorithms themselves, not thrown.
#pragma once

#include <stdexcept>
#include <string>

namespace facecap {

// Bad input: a file that cannot be read or parsed, an argument out of range, a mismatch between
// files. The message is complete on its own (e.g. "muscles.json: muscles[3].rf: must be > rs").
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace facecap
