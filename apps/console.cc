#include "apps/console.h"

#include <signal.h>
#include <unistd.h>

namespace hair4d::apps {
namespace {

volatile sig_atomic_t g_interrupted = 0;

void OnInterrupt(int) {
  g_interrupted = 1;
  const char text[] = "\nhair4d: stopping after this frame (Ctrl-C again to kill)\n";
  const ssize_t ignored = write(STDERR_FILENO, text, sizeof(text) - 1);
  (void)ignored;
}

// The value as --help shows it: numbers and words as they are, nothing for null.
std::string DefaultText(const nlohmann::json& value) {
  if (value.is_null()) return "";
  if (value.is_string()) return value.get<std::string>();
  return value.dump();
}

}  // namespace

void BindOptionTable(CLI::App* app, const std::shared_ptr<OptionTable>& table) {
  for (const OptionTable::Entry& entry : table->entries()) {
    if (entry.is_flag) {
      app->add_flag_callback(entry.FlagName(), entry.set_flag, entry.help);
    } else {
      app->add_option_function<std::string>(entry.FlagName(), entry.set, entry.help)
          ->type_name(entry.value_name)
          ->default_str(DefaultText(entry.get()));
    }
  }
  for (const OptionTable::Deprecated& d : table->deprecated()) {
    app->add_option_function<std::string>(
           d.old_flag,
           [d](const std::string& text) {
             Warn(d.old_flag + " is deprecated and goes in the next release; use " + d.replacement);
             d.set(text);
           },
           "")
        ->group("");  // not in --help
  }
}

ConsoleReporter::ConsoleReporter(std::string label, bool quiet)
    : label_(std::move(label)), quiet_(quiet) {
  struct sigaction action {};
  action.sa_handler = OnInterrupt;
  action.sa_flags = SA_RESETHAND;  // the second Ctrl-C gets the default: the process ends
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
}

ConsoleReporter::~ConsoleReporter() { signal(SIGINT, SIG_DFL); }

RunCallbacks ConsoleReporter::Callbacks() {
  RunCallbacks callbacks;
  callbacks.progress = [this](int done, int total, int frame) {
    if (!progress_) progress_ = std::make_unique<Progress>(label_, total, quiet_);
    progress_->Update(done, "frame " + std::to_string(frame));
  };
  callbacks.stop = [] { return g_interrupted != 0; };
  callbacks.info = [this](const std::string& text) {
    if (!quiet_) Info(text);
  };
  callbacks.warn = [](const std::string& text) { Warn(text); };
  return callbacks;
}

void ConsoleReporter::Finish() {
  if (progress_) progress_->Finish();
}

bool ConsoleReporter::interrupted() const { return g_interrupted != 0; }

}  // namespace hair4d::apps
