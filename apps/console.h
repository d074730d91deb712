// What the command line adds to a pipeline run: its option table bound to CLI11, and
// the console side of RunCallbacks (a progress line on stderr, warnings, and Ctrl-C,
// which stops after the frame in progress so the run resumes later; a second Ctrl-C kills).
#pragma once

#include <CLI/CLI.hpp>
#include <memory>
#include <string>

#include "core/util/progress.h"
#include "pipeline/option_table.h"
#include "pipeline/sequence_runner.h"

namespace hair4d::apps {

// Adds every entry of `table` to `app` (flags without a value, options with one; the
// help shows each field's default). `table`'s fields must outlive the parse.
void BindOptionTable(CLI::App* app, const std::shared_ptr<OptionTable>& table);

class ConsoleReporter {
 public:
  // `label` names the work on the progress line ("reconstruct", "run").
  ConsoleReporter(std::string label, bool quiet);
  ~ConsoleReporter();
  RunCallbacks Callbacks();
  // Ends the progress line.
  void Finish();
  bool interrupted() const;

 private:
  std::string label_;
  bool quiet_;
  std::unique_ptr<Progress> progress_;
};

}  // namespace hair4d::apps
