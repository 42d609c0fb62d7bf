#pragma once
// Status and Result<T>: how every stage of hv reports failure without exceptions.
// A Status is a small value (code + message). Thread-safety: immutable after
// construction, so const use from many threads is safe.

#include <optional>
#include <string>
#include <utility>

namespace hv {

enum class StatusCode {
  kOk,
  kNotFound,
  kCorruption,
  kIOError,
  kInvalidArgument,
  kBusy,
  kOutOfMemory
};

class [[nodiscard]] Status {
 public:
  Status() = default;
  static Status ok() { return Status(); }
  static Status not_found(std::string msg) { return Status(StatusCode::kNotFound, std::move(msg)); }
  static Status corruption(std::string msg) {
    return Status(StatusCode::kCorruption, std::move(msg));
  }
  static Status io_error(std::string msg) { return Status(StatusCode::kIOError, std::move(msg)); }
  static Status invalid_argument(std::string msg) {
    return Status(StatusCode::kInvalidArgument, std::move(msg));
  }
  static Status busy(std::string msg) { return Status(StatusCode::kBusy, std::move(msg)); }
  // The machine refused an allocation (std::bad_alloc) while doing `what`.
  static Status out_of_memory(const std::string& what) {
    return Status(StatusCode::kOutOfMemory,
                  what +
                      ": out of memory: the machine refused an allocation "
                      "(free memory, or lower --mem or --threads)");
  }

  bool is_ok() const { return code_ == StatusCode::kOk; }
  explicit operator bool() const { return is_ok(); }
  StatusCode code() const { return code_; }
  const std::string& message() const { return msg_; }
  bool is_not_found() const { return code_ == StatusCode::kNotFound; }
  bool is_corruption() const { return code_ == StatusCode::kCorruption; }
  bool is_io_error() const { return code_ == StatusCode::kIOError; }
  bool is_invalid_argument() const { return code_ == StatusCode::kInvalidArgument; }
  bool is_busy() const { return code_ == StatusCode::kBusy; }
  bool is_out_of_memory() const { return code_ == StatusCode::kOutOfMemory; }

  // Returns a copy whose message is "context: message" (keeps the code).
  Status with_context(const std::string& context) const {
    if (is_ok()) return *this;
    return Status(code_, context + ": " + msg_);
  }
  // The same status with `note` appended to its message (what was kept, what to do next).
  Status with_note(const std::string& note) const {
    if (is_ok()) return *this;
    return Status(code_, msg_ + " (" + note + ")");
  }
  std::string to_string() const;
  // Says that dropping this status is deliberate: a best-effort clean-up (a temporary file, a
  // close on an error path) whose failure changes nothing the caller promises.
  void ignore_error() const {}

 private:
  Status(StatusCode code, std::string msg) : code_(code), msg_(std::move(msg)) {}
  StatusCode code_ = StatusCode::kOk;
  std::string msg_;
};

// A value or the Status saying why there is none.
template <class T>
class [[nodiscard]] Result {
 public:
  Result(T value) : value_(std::move(value)) {}          // NOLINT(google-explicit-constructor)
  Result(Status status) : status_(std::move(status)) {}  // NOLINT(google-explicit-constructor)
  bool is_ok() const { return value_.has_value(); }
  explicit operator bool() const { return is_ok(); }
  const Status& status() const { return status_; }
  T& value() & { return *value_; }
  const T& value() const& { return *value_; }
  T&& value() && { return std::move(*value_); }
  T* operator->() { return &*value_; }
  const T* operator->() const { return &*value_; }
  T& operator*() { return *value_; }

 private:
  std::optional<T> value_;
  Status status_;
};

}  // namespace hv

#define HV_RETURN_IF_ERROR(expr)      \
  do {                                \
    ::hv::Status _hv_s = (expr);      \
    if (!_hv_s.is_ok()) return _hv_s; \
  } while (0)
