// The knobs of a command, each spelled once. An entry binds one field of an options
// struct to one name: the name (snake_case, with its unit: `ncc_window_radius_px`) is the
// run.json key, and `--` plus the name with dashes is the command-line flag. Defaults are
// the fields' own (the structs' initialisers), ranges are checked by the structs'
// Validate(): an OptionsError naming a bound field is re-thrown naming its flag.
// apps/ binds the table to CLI11; nothing here depends on the command-line library.
#pragma once

#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace hair4d {

class OptionTable {
 public:
  struct Entry {
    std::string name;  // run.json key; the flag is FlagName()
    std::string help;  // one line: meaning, unit, range
    std::string
        field;  // what Validate() names, e.g. "NccCostOptions.window_radius_px"; may be empty
    // Flags take no value: `set_flag` runs when the flag is given. `negated` flags are
    // spelled --no-<name> and switch a default-true field off.
    bool is_flag = false;
    bool negated = false;
    std::function<void()> set_flag;
    // Options take one value: `set` parses it (throws OptionsError naming the flag).
    std::function<void(const std::string&)> set;
    std::function<nlohmann::json()> get;  // the field's value as run.json writes it
    std::string value_name;               // "M", "PX", "N", ... for --help

    std::string FlagName() const;  // "--ncc-window-radius-px" or "--no-refine"
  };

  // --name sets *field to true.
  void Flag(const std::string& name, bool* field, const std::string& help);
  // --no-name sets *field (default true) to false; run.json writes `name`.
  void NegatedFlag(const std::string& name, bool* field, const std::string& help);
  // --name VALUE; `field_path` is the subject Validate() throws for this field.
  void Int(const std::string& name, int* field, const std::string& field_path,
           const std::string& help);
  void Double(const std::string& name, double* field, const std::string& field_path,
              const std::string& help);
  void String(const std::string& name, std::string* field, const std::string& help);
  // --name WORD, one of `choices` (word, value); run.json writes the word.
  template <typename E>
  void Choice(const std::string& name, E* field, std::vector<std::pair<std::string, E>> choices,
              const std::string& help);
  // An entry with its own parsing and JSON (e.g. a range "MIN:MAX", an optional value).
  void Custom(Entry entry);

  // A flag of an earlier release kept for one release: `old_flag` ("--lambda") takes a
  // value and `set` applies it to the fields; `replacement` is what to use instead. Not
  // in --help, not in run.json.
  struct Deprecated {
    std::string old_flag;
    std::string replacement;
    std::function<void(const std::string&)> set;
  };
  // `old_flag` as another spelling of the entry called `name`.
  void Alias(const std::string& old_flag, const std::string& name);
  void AddDeprecated(Deprecated deprecated) { deprecated_.push_back(std::move(deprecated)); }

  const std::vector<Entry>& entries() const { return entries_; }
  const std::vector<Deprecated>& deprecated() const { return deprecated_; }
  // Every entry's value, keyed by name.
  nlohmann::json ToJson() const;
  // Runs `validate`; an OptionsError whose subject is an entry's `field` is re-thrown as
  // OptionsError(flag, reason) so that the user sees the flag they typed.
  void Validate(const std::function<void()>& validate) const;

 private:
  Entry& Add(Entry entry);
  std::vector<Entry> entries_;
  std::vector<Deprecated> deprecated_;
};

// Throws OptionsError(flag, "'text' is not <what>").
[[noreturn]] void ThrowBadValue(const std::string& flag, const std::string& text,
                                const std::string& what);

template <typename E>
void OptionTable::Choice(const std::string& name, E* field,
                         std::vector<std::pair<std::string, E>> choices, const std::string& help) {
  Entry e;
  e.name = name;
  std::string words;
  for (const auto& [word, value] : choices) words += (words.empty() ? "" : "|") + word;
  e.help = help + " (" + words + ")";
  e.value_name = "WORD";
  const std::string flag = "--" + name;
  e.set = [flag, field, choices, words](const std::string& text) {
    for (const auto& [word, value] : choices) {
      if (word == text) {
        *field = value;
        return;
      }
    }
    ThrowBadValue(flag, text, "one of " + words);
  };
  e.get = [field, choices]() -> nlohmann::json {
    for (const auto& [word, value] : choices) {
      if (value == *field) return word;
    }
    return nullptr;
  };
  Add(std::move(e));
}

}  // namespace hair4d
