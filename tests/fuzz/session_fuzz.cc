// Fuzzes the session stream parsers and the session.json parser. The first byte picks the parser,
// the rest is the file text. Any input may be rejected with SessionError and nothing else may
// escape; whatever is accepted must be accepted by the writer too (no exception at all) and write
// back to text that reads back to the same text.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "recon/contract/session.h"

namespace {

using namespace forcecap;

const std::vector<std::string>& qpos_names() {
  static const std::vector<std::string> names = {"root_x", "q_a"};
  return names;
}

// Text -> samples -> text must be a fixed point after one pass.
template <typename Parse, typename Format>
void check_csv(const std::string& text, Parse&& parse, Format&& format) {
  std::vector<SessionWarning> warnings;
  decltype(parse(text, &warnings)) samples;
  try {
    samples = parse(text, &warnings);
  } catch (const SessionError&) {
    // rejected with file, line and reason: the expected outcome for malformed input
    return;
  }
  const std::string once = format(samples);
  std::vector<SessionWarning> again_warnings;
  const std::string twice = format(parse(once, &again_warnings));
  if (once != twice || !again_warnings.empty()) std::abort();
}

void run(std::uint8_t which, const std::string& text) {
  const std::string f = "fuzz.csv";
  const auto& q = qpos_names();
  switch (which % 7) {
    case 0:
      check_csv(text, [&](const std::string& t, auto* w) { return parse_boards_csv(t, f, w); },
                [&](const auto& s) { return format_boards_csv(s, f); });
      break;
    case 1:
      check_csv(text, [&](const std::string& t, auto* w) { return parse_hands_csv(t, f, w); },
                [&](const auto& s) { return format_hands_csv(s, f); });
      break;
    case 2:
      check_csv(text, [&](const std::string& t, auto* w) { return parse_imu_csv(t, f, w); },
                [&](const auto& s) { return format_imu_csv(s, f); });
      break;
    case 3:
      check_csv(text, [&](const std::string& t, auto* w) { return parse_skeleton_csv(t, f, w); },
                [&](const auto& s) { return format_skeleton_csv(s, f); });
      break;
    case 4:
      check_csv(text, [&](const std::string& t, auto* w) { return parse_truth_csv(t, f, q, w); },
                [&](const auto& s) { return format_truth_csv(s, q, f); });
      break;
    case 5:
      check_csv(text, [&](const std::string& t, auto* w) { return parse_poses_csv(t, f, q, w); },
                [&](const auto& s) { return format_poses_csv(s, q, f); });
      break;
    default: {
      SessionMeta meta;
      try {
        meta = parse_session_json(text, "session.json");
      } catch (const SessionError&) {
        return;
      }
      const std::string once = format_session_json(meta);
      const std::string twice = format_session_json(parse_session_json(once, "session.json"));
      if (once != twice) std::abort();
      break;
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::string text(reinterpret_cast<const char*>(data) + 1, size - 1);
  run(data[0], text);
  return 0;
}
