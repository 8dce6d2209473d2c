#pragma once
// The CLI's subcommands. main.cpp parses arguments (CLI11) and calls these; each returns the exit
// code (0 ok, 1 failure) and throws isc3::Error for failures with a one-line message.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/config.hpp"

namespace isc3::cli {

struct Global {
  std::string config_path;  // --config FILE (empty: defaults)
  bool progress = false;    // --progress: show progress even when stdout is not a terminal
  Config load_config() const;
};

struct DataGenerateArgs {
  std::string out_dir;
  std::optional<int64_t> samples;  // total (train + test); default from [data]
  std::optional<uint64_t> seed;
  std::optional<std::string> kind;  // text | shapes | gestures | mixed
  bool paper_size = false;          // 700 000 train / 120 000 test
  double test_fraction = -1;        // <0: from [data]
};
int data_generate(const Global& g, const DataGenerateArgs& a);
int data_stats(const Global& g, const std::vector<std::string>& files, bool json);

int config_defaults();
int config_check(const Global& g);

struct DemoArgs {
  std::string out_dir = "out/demo";
  std::optional<uint64_t> seed;
  bool quick = false;  // smaller data, for CI smoke runs
};
int demo(const Global& g, const DemoArgs& a);

}  // namespace isc3::cli
