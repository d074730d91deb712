// The main() of the measurement harnesses in tests/bench: runs `harness` and prints an
// exception as "error: <what>" with exit code 1, as the hair4d commands do.
#pragma once

#include <exception>
#include <iostream>

namespace hair4d {

inline int RunHarness(int (*harness)(int, char**), int argc, char** argv) {
  try {
    return harness(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace hair4d
