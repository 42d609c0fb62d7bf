#include "store/base/status.h"

namespace hv {

std::string Status::to_string() const {
  switch (code_) {
    case StatusCode::kOk:
      return "OK";
    case StatusCode::kNotFound:
      return "not found: " + msg_;
    case StatusCode::kCorruption:
      return "corruption: " + msg_;
    case StatusCode::kIOError:
      return "I/O error: " + msg_;
    case StatusCode::kInvalidArgument:
      return "invalid argument: " + msg_;
    case StatusCode::kBusy:
      return "busy: " + msg_;
    case StatusCode::kOutOfMemory:
      return msg_;  // it says so itself
  }
  return msg_;
}

}  // namespace hv
