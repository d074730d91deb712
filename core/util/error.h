// Errors that reach the user. Bad input, bad files and bad options throw one of
// these; the message carries the path (or option) and the reason, and main()
// prints it as "error: <what>: <reason>". Programmer bugs use assert instead.
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

namespace hair4d {

// Base of the hierarchy. `what()` is "<subject>: <reason>".
class Error : public std::runtime_error {
 public:
  Error(const std::string& subject, const std::string& reason)
      : std::runtime_error(subject + ": " + reason), subject_(subject), reason_(reason) {}

  const std::string& subject() const { return subject_; }
  const std::string& reason() const { return reason_; }

 private:
  std::string subject_;
  std::string reason_;
};

// A file or folder that cannot be read or written (missing, permissions, disk full).
class IoError : public Error {
 public:
  using Error::Error;
};

// A file that exists but whose content is wrong (malformed JSON, bad field, corrupt image).
class FormatError : public Error {
 public:
  using Error::Error;
};

// An option or Options field out of its valid range.
class OptionsError : public Error {
 public:
  using Error::Error;
};

// Inputs that do not agree with each other (frame counts, image sizes, camera names).
class MismatchError : public Error {
 public:
  using Error::Error;
};

// Options validation: throws OptionsError("<options>.<field>", "value <value> violates rule:
// <rule>") unless `ok`; the Options structs' Validate() use it.
inline void RequireOption(bool ok, const std::string& options, const std::string& field,
                          double value, const std::string& rule) {
  if (ok) return;
  std::ostringstream value_text;
  value_text << value;
  throw OptionsError(options + "." + field,
                     "value " + value_text.str() + " violates rule: " + rule);
}

}  // namespace hair4d
