#include "pipeline/run_journal.h"

#include "core/util/error.h"
#include "core/util/file_util.h"
#include "core/util/progress.h"
#include "core/util/timer.h"

namespace hair4d {
namespace fs = std::filesystem;
using nlohmann::json;

RunJournal::RunJournal(const fs::path& out_dir, const std::string& command, const json& options,
                       const std::string& file_name)
    : path_(out_dir / file_name) {
  EnsureWritableDirectory(out_dir);
  const int removed = RemoveTemporaryLeftovers(out_dir);
  if (removed > 0) {
    Info("resume: removed " + std::to_string(removed) + " half-written files of an earlier run");
  }
  if (fs::exists(path_)) {
    try {
      root_ = json::parse(ReadFile(path_));
    } catch (const json::parse_error&) {
      throw FormatError(path_.string(), "malformed JSON; remove it to start the run afresh");
    }
    if (!root_.is_object() || root_.value("command", "") != command) {
      throw OptionsError(path_.string(), "belongs to another command ('" +
                                             root_.value("command", std::string("?")) +
                                             "'); use another --out");
    }
    // The thread count changes how fast, not what: a run may resume on another machine.
    auto without_threads = [](json o) {
      if (o.is_object()) o.erase("threads");
      return o;
    };
    if (without_threads(root_["options"]) != without_threads(options)) {
      throw OptionsError(path_.string(),
                         "an earlier run with different options wrote this folder; use another "
                         "--out, or delete it to start afresh");
    }
    root_["options"] = options;
  } else {
    root_ = {
        {"command", command},       {"version", "hair4d 0.1.0"},       {"options", options},
        {"frames", json::object()}, {"seconds_total", json::object()}, {"warnings", json::array()}};
  }
  if (!root_["frames"].is_object()) root_["frames"] = json::object();
}

bool RunJournal::IsFinished(int frame, const std::vector<fs::path>& outputs) const {
  if (!root_["frames"].contains(std::to_string(frame))) return false;
  for (const fs::path& p : outputs) {
    if (!fs::exists(p)) return false;
  }
  return true;
}

void RunJournal::RecordFrame(int frame, const json& figures) {
  root_["frames"][std::to_string(frame)] = figures;
  if (figures.contains("seconds")) {
    for (auto it = figures["seconds"].begin(); it != figures["seconds"].end(); ++it) {
      root_["seconds_total"][it.key()] =
          root_["seconds_total"].value(it.key(), 0.0) + it->get<double>();
    }
  }
  Save();
}

void RunJournal::AddWarning(const std::string& text) { root_["warnings"].push_back(text); }

void RunJournal::Save() {
  root_["peak_memory_bytes"] =
      std::max<long>(root_.value("peak_memory_bytes", 0L), PeakResidentBytes());
  WriteFileAtomically(path_, root_.dump(2) + "\n");
}

}  // namespace hair4d
