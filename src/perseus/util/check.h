// Error policy (DESIGN §3): a broken precondition or a bad input throws an exception whose
// message says what was expected and what was found; the library never exits.
//
//   PERSEUS_CHECK(cond, "camera.yaml: field 'image_width' must be given");
//   PERSEUS_CHECK_GT(fx, 0.0, "{}: camera_matrix fx", path);   // "...: expected fx > 0, found -3"
//   PERSEUS_THROW_INPUT("{}: line {}: expected 8 columns, found {}", path, line, n);
#pragma once

#include <cstdlib>
#include <stdexcept>
#include <string>

#include <fmt/format.h>
#include <fmt/ostream.h>

namespace perseus {

// Base of all PERSEUS exceptions.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(what) {}
};

// A bad input: a file, a field, an option given by the user.
class InputError : public Error {
 public:
  explicit InputError(const std::string& what) : Error(what) {}
};

// A broken precondition of a function: a programming error in the caller.
class PreconditionError : public Error {
 public:
  explicit PreconditionError(const std::string& what) : Error(what) {}
};

namespace internal {

template <typename... Args>
std::string FormatContext(fmt::format_string<Args...> f, Args&&... args) {
  return fmt::format(f, std::forward<Args>(args)...);
}
inline std::string FormatContext() { return {}; }

// Whether an operand's source text is its value: a number ("1", "0.0") or a text that prints
// as itself.
inline bool IsLiteralOperand(const char* text, const std::string& value) {
  char* end = nullptr;
  std::strtod(text, &end);
  return value == text || (end != text && *end == '\0');
}

template <typename A, typename B>
[[noreturn]] void ThrowComparison(const std::string& context, const char* a_text, const char* op,
                                  const char* b_text, const A& a, const B& b) {
  std::string msg = context.empty() ? std::string() : context + ": ";
  msg += fmt::format("expected {} {} {}, found ", a_text, op, b_text);
  // A literal operand ("1" in `every >= 1`) says its value already; only expressions are shown.
  const std::string a_value = fmt::format("{}", a), b_value = fmt::format("{}", b);
  const bool a_literal = IsLiteralOperand(a_text, a_value);
  const bool b_literal = IsLiteralOperand(b_text, b_value);
  const bool both_literal = a_literal && b_literal;
  const bool show_a = both_literal || !a_literal, show_b = both_literal || !b_literal;
  if (show_a) msg += fmt::format("{} = {}", a_text, a_value);
  if (show_a && show_b) msg += " and ";
  if (show_b) msg += fmt::format("{} = {}", b_text, b_value);
  throw InputError(msg);
}

}  // namespace internal
}  // namespace perseus

#define PERSEUS_THROW_INPUT(...) \
  throw ::perseus::InputError(::perseus::internal::FormatContext(__VA_ARGS__))

#define PERSEUS_CHECK(cond, ...)                                                             \
  do {                                                                                       \
    if (!(cond)) {                                                                           \
      std::string perseus_ctx_ = ::perseus::internal::FormatContext(__VA_ARGS__);            \
      throw ::perseus::InputError(perseus_ctx_.empty() ? std::string("check failed: " #cond) \
                                                       : perseus_ctx_);                      \
    }                                                                                        \
  } while (false)

// Precondition checks (programming errors of a caller, not bad user input).
#define PERSEUS_REQUIRE(cond, ...)                                                         \
  do {                                                                                     \
    if (!(cond)) {                                                                         \
      throw ::perseus::PreconditionError(std::string(__func__) +                           \
                                         ": precondition " #cond " failed. " +             \
                                         ::perseus::internal::FormatContext(__VA_ARGS__)); \
    }                                                                                      \
  } while (false)

#define PERSEUS_CHECK_OP_(a, op, b, ...)                                                        \
  do {                                                                                          \
    const auto& perseus_a_ = (a);                                                               \
    const auto& perseus_b_ = (b);                                                               \
    if (!(perseus_a_ op perseus_b_)) {                                                          \
      ::perseus::internal::ThrowComparison(::perseus::internal::FormatContext(__VA_ARGS__), #a, \
                                           #op, #b, perseus_a_, perseus_b_);                    \
    }                                                                                           \
  } while (false)

#define PERSEUS_CHECK_EQ(a, b, ...) PERSEUS_CHECK_OP_(a, ==, b, __VA_ARGS__)
#define PERSEUS_CHECK_NE(a, b, ...) PERSEUS_CHECK_OP_(a, !=, b, __VA_ARGS__)
#define PERSEUS_CHECK_GT(a, b, ...) PERSEUS_CHECK_OP_(a, >, b, __VA_ARGS__)
#define PERSEUS_CHECK_GE(a, b, ...) PERSEUS_CHECK_OP_(a, >=, b, __VA_ARGS__)
#define PERSEUS_CHECK_LT(a, b, ...) PERSEUS_CHECK_OP_(a, <, b, __VA_ARGS__)
#define PERSEUS_CHECK_LE(a, b, ...) PERSEUS_CHECK_OP_(a, <=, b, __VA_ARGS__)
