/// @file result.hpp
/// @brief Error reporting of the C++ API: every fallible function returns a
///        `Result<T>` (a value or an `Error`) or a `Status`; none throws.
///
/// The only exceptions that can escape the library are `std::bad_alloc` and
/// `BadResultAccess`, which `Result::value()` throws when called on an error
/// (a programming error of the caller; test with `ok()` first).
#pragma once

// imucal/imucal.hpp and the public headers that return a Result include this header before
// any C++17 code: a C++14 build gets this one clear message first instead of errors from
// <variant> and <optional>. MSVC keeps __cplusplus at 199711L unless /Zc:__cplusplus;
// _MSVC_LANG holds the standard in use there. CMake consumers of imucal::imucal get C++17
// from its compile feature cxx_std_17 and never see this.
#if (defined(_MSVC_LANG) && _MSVC_LANG < 201703L) || (!defined(_MSVC_LANG) && __cplusplus < 201703L)
#error "libimucal needs C++17 or later (-std=c++17, /std:c++17; CMake: link imucal::imucal)"
#endif

#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <variant>

namespace imucal {

/// What went wrong, coarsely. Numbered explicitly, only ever appended to
/// (the C API mirrors these numbers).
enum class ErrorCode : int {
  ok = 0,
  invalid_argument = 1,  ///< an argument is out of its domain (NaN, empty, wrong size)
  io = 2,                ///< a file could not be opened, read, written or renamed
  parse = 3,             ///< a file's content is malformed (line/column in the message)
  degenerate = 4,        ///< data do not determine the result (poses not distinct, too few)
  not_converged = 5,     ///< an iterative solver stopped before converging
  out_of_range = 6,      ///< an index or identifier is unknown
  unsupported = 7,       ///< a valid request this build or version cannot serve
};

/// Short static name of an error code ("invalid argument", ...).
const char* to_string(ErrorCode code) noexcept;

/// An error: a code and a message that names what is wrong and where.
struct Error {
  ErrorCode code = ErrorCode::invalid_argument;  ///< what went wrong, coarsely
  std::string message;                           ///< what is wrong and where
};

/// Thrown by `Result::value()` when the result holds an error.
class BadResultAccess : public std::logic_error {
 public:
  /// @param e the error the result held
  explicit BadResultAccess(const Error& e)
      : std::logic_error("imucal: value() on an error result: " + e.message) {}
};

/// A value of type T or an Error.
template <typename T>
class [[nodiscard]] Result {
 public:
  /// A result holding a value. @param value the value
  Result(T value) : v_(std::move(value)) {}  // NOLINT: implicit by design
  /// A result holding an error. @param error the error
  Result(Error error) : v_(std::move(error)) {}  // NOLINT: implicit by design

  /// @return true when the result holds a value
  bool ok() const noexcept { return v_.index() == 0; }
  /// @return ok()
  explicit operator bool() const noexcept { return ok(); }

  /// The value; throws BadResultAccess on an error. @return the value
  const T& value() const& {
    if (!ok()) throw BadResultAccess(std::get<1>(v_));
    return std::get<0>(v_);
  }
  /// The value; throws BadResultAccess on an error. @return the value
  T& value() & {
    if (!ok()) throw BadResultAccess(std::get<1>(v_));
    return std::get<0>(v_);
  }
  /// The value, moved out; throws BadResultAccess on an error. @return the value
  T&& value() && {
    if (!ok()) throw BadResultAccess(std::get<1>(v_));
    return std::get<0>(std::move(v_));
  }
  const T& operator*() const& { return value(); }   ///< value()
  T& operator*() & { return value(); }              ///< value()
  const T* operator->() const { return &value(); }  ///< &value()
  T* operator->() { return &value(); }              ///< &value()

  /// The error; only meaningful when `!ok()`.
  const Error& error() const {
    static const Error none{ErrorCode::ok, ""};
    return ok() ? none : std::get<1>(v_);
  }

 private:
  std::variant<T, Error> v_;
};

/// Success or an Error, for functions that return nothing.
class [[nodiscard]] Status {
 public:
  /// A success (holds nothing: one null pointer, cheap to return from hot paths).
  Status() noexcept = default;
  /// A failure (an Error with code ok makes a success). @param error the error
  Status(Error error)  // NOLINT: implicit by design
      : error_(error.code == ErrorCode::ok ? nullptr : new Error(std::move(error))) {}
  /// Copies the error. @param other the status copied
  Status(const Status& other) : error_(other.error_ ? new Error(*other.error_) : nullptr) {}
  /// Copies the error. @param other the status copied @return *this
  Status& operator=(const Status& other) {
    if (this != &other) error_.reset(other.error_ ? new Error(*other.error_) : nullptr);
    return *this;
  }
  /// Moves. @param other the status moved from (a success afterwards)
  Status(Status&& other) noexcept = default;
  /// Moves. @param other the status moved from (a success afterwards) @return *this
  Status& operator=(Status&& other) noexcept = default;
  ~Status() = default;
  /// @return a success
  static Status success() noexcept { return Status(); }

  /// @return true on success
  bool ok() const noexcept { return error_ == nullptr; }
  /// @return ok()
  explicit operator bool() const noexcept { return ok(); }
  /// @return the error (code ok and an empty message on success)
  const Error& error() const noexcept {
    static const Error none{ErrorCode::ok, ""};
    return error_ ? *error_ : none;
  }

 private:
  std::unique_ptr<Error> error_;
};

/// Builds an Error; shorthand used throughout the library.
inline Error make_error(ErrorCode code, std::string message) {
  return Error{code, std::move(message)};
}

}  // namespace imucal
