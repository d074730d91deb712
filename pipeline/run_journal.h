// run.json (track.json for `hair4d track`): the report of a command that
// processes frames, and what lets a killed run resume.
//
//   { "command": "reconstruct", "version": "...", "options": {...},
//     "frames": { "12": { "seconds": {...}, ... }, ... },
//     "seconds_total": { "<stage>": s, ... }, "peak_memory_bytes": n,
//     "warnings": [ ... ] }
//
// A frame is recorded only after all its outputs were written (atomically), so a
// frame in "frames" whose output files exist is finished and is not redone. The
// journal is rewritten atomically after every frame: a kill loses at most the
// frame in progress. Resuming with different options is refused, since the
// outputs would mix two configurations.
#pragma once

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace hair4d {

class RunJournal {
 public:
  // Opens (or starts) OUT/run.json for `command` with `options`. Creates OUT,
  // checks it is writable, removes temporary leftovers of a killed run. Throws
  // OptionsError when an existing run.json was made with other options.
  RunJournal(const std::filesystem::path& out_dir, const std::string& command,
             const nlohmann::json& options, const std::string& file_name = "run.json");

  // True when `frame` is recorded and every file of `outputs` exists.
  bool IsFinished(int frame, const std::vector<std::filesystem::path>& outputs) const;

  // Records a finished frame (figures and per-stage seconds under "seconds") and
  // rewrites run.json.
  void RecordFrame(int frame, const nlohmann::json& figures);
  void AddWarning(const std::string& text);
  // Rewrites run.json (also done by RecordFrame).
  void Save();

  const std::filesystem::path& path() const { return path_; }
  int recorded_frames() const { return static_cast<int>(root_["frames"].size()); }
  const nlohmann::json& root() const { return root_; }

 private:
  std::filesystem::path path_;
  nlohmann::json root_;
};

}  // namespace hair4d
