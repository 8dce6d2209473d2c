#include "agents/resumable_run.hpp"

#include <cstdio>
#include <filesystem>

#include "core/error.hpp"

namespace isc3 {

namespace {
std::string number(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.10g", v);
  return b;
}
}  // namespace

ResumableRun::ResumableRun(std::string path, std::string kind, Fingerprint fingerprint)
    : path_(std::move(path)), kind_(std::move(kind)), fingerprint_(std::move(fingerprint)) {}

std::unique_ptr<nn::TensorFileReader> ResumableRun::open(bool resume) const {
  if (!resume || !std::filesystem::exists(path_)) return nullptr;
  auto in = std::make_unique<nn::TensorFileReader>(path_);
  if (in->description() != kind_)
    throw Error(path_ + ": \"" + in->description() + "\", expected \"" + kind_ +
                "\" (another kind of run, or a checkpoint format this version does not resume: delete it or use "
                "another output)");
  const std::vector<double> theirs = get_values(*in, "fingerprint", int(fingerprint_.size()));
  std::string diff;
  for (size_t i = 0; i < fingerprint_.size(); ++i)
    if (theirs[i] != fingerprint_[i].second)
      diff += (diff.empty() ? "" : ", ") + fingerprint_[i].first + " " + number(theirs[i]) + " (this run: " +
              number(fingerprint_[i].second) + ")";
  if (!diff.empty())
    throw Error(path_ + ": checkpoint of a run with other settings: " + diff +
                "; delete it, use another output or the same settings");
  return in;
}

void ResumableRun::write(const std::function<void(nn::TensorFileWriter&)>& fill) const {
  nn::TensorFileWriter out(kind_);
  std::vector<double> values;
  for (const auto& f : fingerprint_) values.push_back(f.second);
  put_values(out, "fingerprint", values);
  fill(out);
  out.write(path_);
}

void ResumableRun::remove() const {
  std::error_code ec;
  std::filesystem::remove(path_, ec);
}

void put_values(nn::TensorFileWriter& out, const std::string& name, const std::vector<double>& values) {
  out.add(name, values.data(), int(values.size()), 1);
}

std::vector<double> get_values(const nn::TensorFileReader& in, const std::string& name, int count) {
  std::vector<double> v(static_cast<size_t>(count));
  in.read(name, count, 1, v.data());
  return v;
}

void put_rng(nn::TensorFileWriter& out, const std::string& name, const Rng& rng) {
  const Rng::Halves h = rng.halves();
  out.add(name, h.data(), int(h.size()), 1);
}

void get_rng(const nn::TensorFileReader& in, const std::string& name, Rng& rng) {
  Rng::Halves h{};
  in.read(name, int(h.size()), 1, h.data());
  rng.set_halves(h);
}

}  // namespace isc3
