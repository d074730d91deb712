#include "pipeline/option_table.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdlib>

#include "core/util/error.h"

namespace hair4d {
namespace {

std::string Dashed(std::string name) {
  std::replace(name.begin(), name.end(), '_', '-');
  return name;
}

// Whole-string number parsing: "4", "0.06", "1e-3"; no trailing characters.
bool ParseDouble(const std::string& text, double* value) {
  if (text.empty()) return false;
  char* end = nullptr;
  *value = std::strtod(text.c_str(), &end);
  return end == text.c_str() + text.size() && std::isfinite(*value);
}

bool ParseInt(const std::string& text, int* value) {
  if (text.empty()) return false;
  char* end = nullptr;
  const long v = std::strtol(text.c_str(), &end, 10);
  if (end != text.c_str() + text.size() || v < -1000000000L || v > 1000000000L) return false;
  *value = static_cast<int>(v);
  return true;
}

}  // namespace

void ThrowBadValue(const std::string& flag, const std::string& text, const std::string& what) {
  throw OptionsError(flag, "'" + text + "' is not " + what);
}

std::string OptionTable::Entry::FlagName() const {
  return (negated ? "--no-" : "--") + Dashed(name);
}

OptionTable::Entry& OptionTable::Add(Entry entry) {
  entries_.push_back(std::move(entry));
  return entries_.back();
}

void OptionTable::Flag(const std::string& name, bool* field, const std::string& help) {
  Entry e;
  e.name = name;
  e.help = help;
  e.is_flag = true;
  e.set_flag = [field] { *field = true; };
  e.get = [field] { return nlohmann::json(*field); };
  Add(std::move(e));
}

void OptionTable::NegatedFlag(const std::string& name, bool* field, const std::string& help) {
  Entry e;
  e.name = name;
  e.help = help;
  e.is_flag = true;
  e.negated = true;
  e.set_flag = [field] { *field = false; };
  e.get = [field] { return nlohmann::json(*field); };
  Add(std::move(e));
}

void OptionTable::Int(const std::string& name, int* field, const std::string& field_path,
                      const std::string& help) {
  Entry e;
  e.name = name;
  e.help = help;
  e.field = field_path;
  e.value_name = "N";
  const std::string flag = "--" + Dashed(name);
  e.set = [flag, field](const std::string& text) {
    if (!ParseInt(text, field)) ThrowBadValue(flag, text, "an integer");
  };
  e.get = [field] { return nlohmann::json(*field); };
  Add(std::move(e));
}

void OptionTable::Double(const std::string& name, double* field, const std::string& field_path,
                         const std::string& help) {
  Entry e;
  e.name = name;
  e.help = help;
  e.field = field_path;
  e.value_name = "X";
  const std::string flag = "--" + Dashed(name);
  e.set = [flag, field](const std::string& text) {
    if (!ParseDouble(text, field)) ThrowBadValue(flag, text, "a number");
  };
  e.get = [field] { return nlohmann::json(*field); };
  Add(std::move(e));
}

void OptionTable::String(const std::string& name, std::string* field, const std::string& help) {
  Entry e;
  e.name = name;
  e.help = help;
  e.value_name = "TEXT";
  e.set = [field](const std::string& text) { *field = text; };
  e.get = [field] { return nlohmann::json(*field); };
  Add(std::move(e));
}

void OptionTable::Custom(Entry entry) { Add(std::move(entry)); }

void OptionTable::Alias(const std::string& old_flag, const std::string& name) {
  for (const Entry& e : entries_) {
    if (e.name == name) {
      deprecated_.push_back({old_flag, e.FlagName(), e.set});
      return;
    }
  }
  assert(false && "Alias of an unknown option");
}

nlohmann::json OptionTable::ToJson() const {
  nlohmann::json out = nlohmann::json::object();
  for (const Entry& e : entries_) out[e.name] = e.get();
  return out;
}

void OptionTable::Validate(const std::function<void()>& validate) const {
  try {
    validate();
  } catch (const OptionsError& error) {
    for (const Entry& e : entries_) {
      if (!e.field.empty() && e.field == error.subject()) {
        throw OptionsError(e.FlagName(), error.reason());
      }
    }
    throw;
  }
}

}  // namespace hair4d
