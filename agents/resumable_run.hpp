#pragma once
// A training run that checkpoints and resumes (SFE, SFR and RL training). One checkpoint file per
// run, an isc3 tensor file written atomically (a temporary renamed into place, so a kill at any
// moment leaves the previous checkpoint or the new one, never a torn file). It carries the run's
// fingerprint: the settings that shape the result, by name; a checkpoint of a run with other
// settings is refused, naming each setting that differs. What does not fit a rewrite at every
// checkpoint can live in an append-only side file that `fill` appends to before the checkpoint is
// renamed into place and that the checkpoint records the length and checksum of (the RL replay
// log, agents/replay_buffer.hpp).
//
//   ResumableRun run(path, "isc3 sfe checkpoint", {{"seed", 1}, {"batch", 256}});
//   if (auto in = run.open(resume)) { net.params().load_from(*in, "net."); get_rng(*in, "data_rng", rng); }
//   run.write([&](nn::TensorFileWriter& out) { net.params().save_into(out, "net."); put_rng(out, "data_rng", rng); });
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "core/nn/tensor_file.hpp"
#include "core/rng.hpp"

namespace isc3 {

class ResumableRun {
 public:
  using Fingerprint = std::vector<std::pair<std::string, double>>;
  ResumableRun(std::string path, std::string kind, Fingerprint fingerprint);
  const std::string& path() const { return path_; }

  // The checkpoint to resume from, or null when `resume` is off or there is none. Throws isc3::Error
  // naming the file when it is another kind of file or its fingerprint differs from this run's.
  std::unique_ptr<nn::TensorFileReader> open(bool resume) const;
  // Writes the checkpoint: the fingerprint, then what `fill` adds; atomic.
  void write(const std::function<void(nn::TensorFileWriter&)>& fill) const;
  // Deletes the checkpoint (a finished run that needs it no more); no error if it is absent.
  void remove() const;

 private:
  std::string path_, kind_;
  Fingerprint fingerprint_;
};

// Plain values and RNG states in checkpoints (RNG states exactly, see Rng::halves).
void put_values(nn::TensorFileWriter& out, const std::string& name, const std::vector<double>& values);
std::vector<double> get_values(const nn::TensorFileReader& in, const std::string& name, int count);
void put_rng(nn::TensorFileWriter& out, const std::string& name, const Rng& rng);
void get_rng(const nn::TensorFileReader& in, const std::string& name, Rng& rng);

}  // namespace isc3
