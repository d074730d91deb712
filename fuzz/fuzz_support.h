// Shared helpers of the fuzz targets (fuzz/README in docs/FUZZING.md): a scratch
// folder per process and a plain (not atomic, not synced) file write, so that an
// execution costs microseconds, not an fsync.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>

namespace hair4d::fuzz {

// A folder created on first use below the system temporary folder and removed at
// exit: <tmp>/hair4d-fuzz-<pid>-<name>.
const std::filesystem::path& ScratchDir(const std::string& name);

// Writes `size` bytes to `path`; aborts if it cannot (the harness is broken then).
void WriteBytes(const std::filesystem::path& path, const uint8_t* data, size_t size);
void WriteBytes(const std::filesystem::path& path, const std::string& bytes);

// Aborts with `what` on stderr: a property of a fuzz target does not hold.
[[noreturn]] void Fail(const std::string& what);

}  // namespace hair4d::fuzz

// The libFuzzer entry point each target defines.
extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);
