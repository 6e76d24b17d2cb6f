// forcecap: full-body motion capture from two balance boards and a hand tracker.
#include <algorithm>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "app/commands.h"
#include "recon/learn/training.h"



namespace {
void print_help() {
  std::printf("usage: forcecap <command> [options]   (forcecap <command> --help for details)\n\n");
  auto all = forcecap::app::commands();
  std::sort(all.begin(), all.end(), [](const auto& a, const auto& b) {
    return std::string(a.name) < std::string(b.name);
  });
  for (const auto& c : all) std::printf("  %-12s %s\n", c.name, c.summary);
}
}  // namespace

int main(int argc, char** argv) {
  forcecap::pin_eigen_blocking();  // the same sums whatever the processor's caches (recon/learn/training.h)
  if (argc < 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h") {
    print_help();
    return argc < 2 ? 2 : 0;
  }
  const std::string name = argv[1];
  for (const auto& c : forcecap::app::commands()) {
    if (name == c.name) {
      try {
        return c.run(std::vector<std::string>(argv + 2, argv + argc));
      } catch (const std::exception& e) {
        std::fprintf(stderr, "forcecap %s: error: %s\n", name.c_str(), e.what());
        return 1;
      }
    }
  }
  std::fprintf(stderr, "forcecap: unknown command '%s'\n", name.c_str());
  print_help();
  return 2;
}
