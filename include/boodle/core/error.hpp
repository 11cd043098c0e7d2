#pragma once
/// Errors for expected failures (bad files, bad parameters) and the Expected<T> that carries them.
/// Bugs assert; everything a user can cause returns an Error with enough context to fix it.

#include <cassert>
#include <string>
#include <utility>
#include <variant>

namespace boodle {

enum class ErrorCode {
  kInvalidArgument,  ///< a parameter is out of range or malformed
  kNotFound,         ///< a file, series, state or key does not exist
  kIo,               ///< the OS refused a read or write
  kFormat,           ///< a file is corrupt, truncated or not what it claims
  kUnsupported,      ///< valid input that Boodle does not handle (e.g. a 2D image)
  kConflict,         ///< the request clashes with stored state (e.g. a duplicate index)
  kInternal,         ///< a failure inside a dependency that we could not classify
  kCancelled,        ///< the caller asked a long operation to stop (Progress::stop_requested)
};

/// One user-facing error: where (a path, path:line or JSON pointer), what is wrong, and what was
/// expected. `message()` renders them as one line.
struct Error {
  ErrorCode code = ErrorCode::kInternal;
  std::string where;
  std::string what;
  std::string expected;

  [[nodiscard]] std::string message() const {
    std::string m;
    if (!where.empty()) m += where + ": ";
    m += what;
    if (!expected.empty()) m += " (expected " + expected + ")";
    return m;
  }
};

inline Error make_error(ErrorCode code, std::string where, std::string what,
                        std::string expected = {}) {
  return Error{code, std::move(where), std::move(what), std::move(expected)};
}

/// A value or an Error. A C++20 stand-in for std::expected (C++23).
template <class T>
class [[nodiscard]] Expected {
 public:
  Expected(T value) : state_(std::in_place_index<0>, std::move(value)) {}  // NOLINT: implicit
  Expected(Error error) : state_(std::in_place_index<1>, std::move(error)) {}  // NOLINT: implicit

  [[nodiscard]] bool has_value() const { return state_.index() == 0; }
  explicit operator bool() const { return has_value(); }

  T& value() & {
    assert(has_value());
    return std::get<0>(state_);
  }
  const T& value() const& {
    assert(has_value());
    return std::get<0>(state_);
  }
  T&& value() && {
    assert(has_value());
    return std::get<0>(std::move(state_));
  }
  [[nodiscard]] const Error& error() const {
    assert(!has_value());
    return std::get<1>(state_);
  }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }
  T&& operator*() && { return std::move(*this).value(); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }

 private:
  std::variant<T, Error> state_;
};

template <>
class [[nodiscard]] Expected<void> {
 public:
  Expected() = default;
  Expected(Error error) : error_(std::move(error)), ok_(false) {}  // NOLINT: implicit
  [[nodiscard]] bool has_value() const { return ok_; }
  explicit operator bool() const { return ok_; }
  [[nodiscard]] const Error& error() const {
    assert(!ok_);
    return error_;
  }

 private:
  Error error_;
  bool ok_ = true;
};

/// Shorthand for a success of Expected<void>.
inline Expected<void> ok() { return {}; }

}  // namespace boodle
