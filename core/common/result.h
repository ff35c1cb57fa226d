// A minimal expected<T, E> for the runtime path: GCC 12 has no std::expected. Errors are values;
// exceptions stop at the configuration loaders.
#pragma once

#include <utility>

namespace saccade {

// A failure on its way into a Result whose value type it need not name (common/error.h's fail()).
template <typename E>
struct Failure {
  E error;
};

template <typename T, typename E>
class Result {
 public:
  Result(T value) : ok_(true), value_(std::move(value)) {}          // NOLINT(google-explicit-constructor)
  Result(Failure<E> f) : ok_(false), error_(std::move(f.error)) {}  // NOLINT(google-explicit-constructor)
  static Result failure(E e) {
    Result r;
    r.ok_ = false;
    r.error_ = std::move(e);
    return r;
  }
  explicit operator bool() const { return ok_; }
  bool ok() const { return ok_; }
  T& value() & { return value_; }
  const T& value() const& { return value_; }
  T&& value() && { return std::move(value_); }
  T* operator->() { return &value_; }
  const T* operator->() const { return &value_; }
  const E& error() const { return error_; }

 private:
  Result() = default;
  bool ok_ = false;
  T value_{};
  E error_{};
};

}  // namespace saccade
