// The ci thresholds against their ledger (scenarios/ci/thresholds.ledger): every `thresholds:`
// value of scenarios/ci/*.yaml, read by the scenario parser the regression test uses, equals its
// ledger line, and every ledger line belongs to a threshold. A yaml value above its line was
// loosened; below, tightened without the ledger. That the ledger itself only goes down is
// scripts/check_thresholds.py's check, on the git history.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <utility>

#include <gtest/gtest.h>

#include "sim/scenario.h"

namespace forcecap {
namespace {

namespace fs = std::filesystem;

using Key = std::pair<std::string, std::string>;  // scenario, metric

struct Ledger {
  std::string baseline;
  std::map<Key, double> values;
};

Ledger read_ledger(const fs::path& file) {
  std::ifstream in(file);
  EXPECT_TRUE(in) << file;
  Ledger ledger;
  std::string raw;
  for (int number = 1; std::getline(in, raw); ++number) {
    const std::string line = raw.substr(0, raw.find('#'));
    std::istringstream words(line);
    std::string first, second, third, extra;
    if (!(words >> first)) continue;
    if (first == "baseline") {
      EXPECT_TRUE(words >> ledger.baseline) << file << ":" << number;
      continue;
    }
    const bool three = static_cast<bool>(words >> second >> third) && !(words >> extra);
    EXPECT_TRUE(three) << file << ":" << number << ": expected 'scenario metric value': " << raw;
    if (!three) continue;
    std::size_t used = 0;
    double value = 0;
    try {
      value = std::stod(third, &used);
    } catch (const std::exception&) {
    }
    EXPECT_EQ(used, third.size()) << file << ":" << number << ": not a number: " << third;
    EXPECT_TRUE(ledger.values.emplace(Key{first, second}, value).second)
        << file << ":" << number << ": listed twice";
  }
  return ledger;
}

TEST(ThresholdLedger, CiThresholdsEqualTheLedger) {
  const fs::path root = FORCECAP_SOURCE_DATA_DIR;
  const fs::path file = root / "scenarios" / "ci" / "thresholds.ledger";
  const Ledger ledger = read_ledger(file);
  EXPECT_EQ(ledger.baseline.size(), 40u) << file << ": the baseline is a full commit id";
  std::map<Key, double> unmatched = ledger.values;
  int thresholds = 0;
  for (const fs::path& yaml : list_suite(root / "scenarios" / "ci")) {
    const Scenario s = load_scenario(yaml);
    EXPECT_FALSE(s.thresholds.empty()) << yaml << ": no thresholds";
    for (const auto& [metric, value] : s.thresholds) {
      ++thresholds;
      const auto it = ledger.values.find({s.name, metric});
      if (it == ledger.values.end()) {
        ADD_FAILURE() << yaml << ": threshold " << metric << " " << value << " has no line in "
                      << file << " (add '" << s.name << " " << metric << " " << value << "')";
        continue;
      }
      unmatched.erase(it->first);
      EXPECT_FALSE(value > it->second)
          << yaml << ": " << metric << " " << value << " is above its ledger value " << it->second
          << ": a ci threshold only goes down (a change that makes a ci score worse is fixed, or "
             "the test changed: see the ledger's header)";
      EXPECT_FALSE(value < it->second)
          << yaml << ": " << metric << " " << value << " is below its ledger value " << it->second
          << ": write the tightened value into " << file << " as well";
    }
  }
  for (const auto& [key, value] : unmatched)
    ADD_FAILURE() << file << ": " << key.first << " " << key.second << " " << value
                  << " matches no threshold of scenarios/ci/" << key.first << ".yaml";
  EXPECT_EQ(static_cast<std::size_t>(thresholds), ledger.values.size());
  std::printf("%d ci thresholds, each equal to its ledger line\n", thresholds);
}

}  // namespace
}  // namespace forcecap
