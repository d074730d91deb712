// The message of the exception of type E that `f` throws, for tests that check error
// messages: "(other exception) ..." or "(no exception)" otherwise.
#pragma once

#include <exception>
#include <functional>
#include <string>

namespace hair4d::testing {

template <typename E>
std::string Thrown(const std::function<void()>& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("(other exception) ") + e.what();
  }
  return "(no exception)";
}

}  // namespace hair4d::testing
