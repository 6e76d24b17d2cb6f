// The subcommands' argument parsing: one table of options per command, one loop for all of them,
// so that every command treats help, missing values, bad numbers and unknown options alike.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace forcecap::app {

// One option of a subcommand.
struct CliOption {
  std::vector<std::string> names;  // its spellings, e.g. {"-o", "--out"}
  // What its value is, for "--out needs a directory"; empty for a flag, which takes no value.
  std::string needs;
  // Takes the value (empty for a flag); returns an error message, or "" when the value is fine.
  std::function<std::string(const std::string& value)> apply;
};

// An apply that stores the value in *to (a std::string, a std::filesystem::path, ...).
template <class T>
std::function<std::string(const std::string&)> store_to(T* to) {
  return [to](const std::string& v) {
    *to = T(v);
    return std::string();
  };
}
// An apply for a flag: sets *to to true.
inline std::function<std::string(const std::string&)> set_flag(bool* to, bool value = true) {
  return [to, value](const std::string&) {
    *to = value;
    return std::string();
  };
}

// Parses a subcommand's arguments in order: -h / --help prints the usage and ends with exit code
// 0; a listed option calls its apply with the next argument as its value; a missing value, an
// error from apply or an unlisted argument starting with '-' prints "forcecap <command>: <why>"
// to stderr and ends with exit code 2; every other argument goes to *positional. Returns the exit
// code when parsing ended the command, std::nullopt when the command should go on.
std::optional<int> parse_cli(const std::string& command, const std::vector<std::string>& args,
                             const std::vector<CliOption>& options, const std::function<void()>& print_usage,
                             std::vector<std::string>* positional);

// Value parsers for an option's apply: the whole value must be a finite number (an integer for
// the long and int forms), else "<option>: not a number: <value>" ("not an integer").
std::string parse_number(const std::string& option, const std::string& value, double* out);
std::string parse_number(const std::string& option, const std::string& value, long* out);
std::string parse_number(const std::string& option, const std::string& value, int* out);

// An apply that parses the value as a number into *to (parse_number's rules) and, when `ok` is
// given, checks it: ok(value) false gives "<option> must be <requirement>".
template <class T>
std::function<std::string(const std::string&)> store_number(const std::string& option, T* to,
                                                             bool (*ok)(T) = nullptr,
                                                             const std::string& requirement = "") {
  return [option, to, ok, requirement](const std::string& v) {
    std::string why = parse_number(option, v, to);
    if (why.empty() && ok != nullptr && !ok(*to)) why = option + " must be " + requirement;
    return why;
  };
}

}  // namespace forcecap::app
