#include "app/cli.h"

#include <charconv>
#include <climits>
#include <cmath>
#include <system_error>

#include "app/commands.h"

namespace forcecap::app {

std::optional<int> parse_cli(const std::string& command, const std::vector<std::string>& args,
                             const std::vector<CliOption>& options, const std::function<void()>& print_usage,
                             std::vector<std::string>* positional) {
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "-h" || a == "--help") {
      print_usage();
      return 0;
    }
    const CliOption* match = nullptr;
    for (const CliOption& o : options)
      for (const std::string& n : o.names)
        if (n == a) match = &o;
    if (match == nullptr) {
      if (a.size() > 1 && a[0] == '-') return usage_error(command, "unknown option '" + a + "' (see --help)");
      positional->push_back(a);
      continue;
    }
    std::string value;
    if (!match->needs.empty()) {
      if (i + 1 >= args.size()) return usage_error(command, a + " needs " + match->needs);
      value = args[++i];
    }
    if (const std::string why = match->apply(value); !why.empty()) return usage_error(command, why);
  }
  return std::nullopt;
}

std::string parse_number(const std::string& option, const std::string& value, double* out) {
  double v = 0;
  const char* end = value.data() + value.size();
  const auto [ptr, ec] = std::from_chars(value.data(), end, v);
  if (value.empty() || ec != std::errc() || ptr != end || !std::isfinite(v)) {
    return option + ": not a number: " + value;
  }
  *out = v;
  return "";
}

std::string parse_number(const std::string& option, const std::string& value, long* out) {
  long v = 0;
  const char* end = value.data() + value.size();
  const auto [ptr, ec] = std::from_chars(value.data(), end, v);
  if (value.empty() || ec != std::errc() || ptr != end) return option + ": not an integer: " + value;
  *out = v;
  return "";
}

std::string parse_number(const std::string& option, const std::string& value, int* out) {
  long v = 0;
  std::string why = parse_number(option, value, &v);
  if (!why.empty()) return why;
  if (v < INT_MIN || v > INT_MAX) return option + ": out of range: " + value;
  *out = static_cast<int>(v);
  return "";
}

}  // namespace forcecap::app
