#pragma once

/// @file
/// ThrowsWithMessage, the tests' one check that a call throws a given exception type whose
/// message names what is wrong (a field, a value, a path):
///
///     EXPECT_TRUE(ThrowsWithMessage<std::invalid_argument>([&] { GeometricEvaluator e(config); },
///                                                          {"cap_cos_max"}));
///
/// An assertion result, so that a failure points at the call site and says what happened: no
/// exception, an exception of another type (with its message), or which parts the message lacks
/// (with the whole message). Under EXPECT_TRUE a failure lets the test go on; ASSERT_TRUE stops
/// it. Header-only, test-only.

#include <cstdlib>
#include <exception>
#include <initializer_list>
#include <memory>
#include <string>
#include <string_view>
#include <typeinfo>
#include <utility>
#include <vector>

#if __has_include(<cxxabi.h>)
#include <cxxabi.h>
#endif

#include <gtest/gtest.h>

namespace vfas::test {

namespace expect_throw_detail {

/// The readable name of a type ("std::invalid_argument"), where the ABI can demangle it.
inline std::string TypeName(const std::type_info& type) {
#if __has_include(<cxxabi.h>)
  int status = 0;
  const std::unique_ptr<char, void (*)(void*)> name(
      abi::__cxa_demangle(type.name(), nullptr, nullptr, &status), std::free);
  if (status == 0 && name) return name.get();
#endif
  return type.name();
}

template <typename Exception, typename Callable, typename Parts>
::testing::AssertionResult Check(Callable&& call, const Parts& parts) {
  const std::string expected = TypeName(typeid(Exception));
  try {
    std::forward<Callable>(call)();
  } catch (const Exception& e) {
    const std::string_view message = e.what();
    std::string missing;
    for (const auto& part : parts) {
      const std::string_view p(part);
      if (message.find(p) == std::string_view::npos) {
        missing += (missing.empty() ? "\"" : ", \"") + std::string(p) + "\"";
      }
    }
    if (missing.empty()) return ::testing::AssertionSuccess();
    const std::string thrown = TypeName(typeid(e));
    return ::testing::AssertionFailure() << "threw " << thrown << (thrown == expected ? "" : " (a " + expected + ")")
                                         << " without " << missing << " in its message: " << message;
  } catch (const std::exception& e) {
    return ::testing::AssertionFailure() << "expected " << expected << ", threw " << TypeName(typeid(e))
                                         << ": " << e.what();
  } catch (...) {
    return ::testing::AssertionFailure() << "expected " << expected
                                         << ", threw something that is not a std::exception";
  }
  return ::testing::AssertionFailure() << "expected " << expected << ", threw nothing";
}

}  // namespace expect_throw_detail

/// Success when `call()` throws `Exception` (or a type derived from it) whose what() contains
/// every string of `parts`; otherwise a failure that says what `call()` did instead.
template <typename Exception, typename Callable>
::testing::AssertionResult ThrowsWithMessage(Callable&& call, std::initializer_list<std::string_view> parts) {
  return expect_throw_detail::Check<Exception>(std::forward<Callable>(call), parts);
}

/// The same, for parts known only at run time (a list of names the message must all hold).
template <typename Exception, typename Callable>
::testing::AssertionResult ThrowsWithMessage(Callable&& call, const std::vector<std::string>& parts) {
  return expect_throw_detail::Check<Exception>(std::forward<Callable>(call), parts);
}

}  // namespace vfas::test
