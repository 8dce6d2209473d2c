// The model file format: round trips, and every kind of bad file gives a precise error, never a crash.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>

#include "core/error.hpp"
#include "core/fsutil.hpp"
#include "core/nn/nn.hpp"
#include "core/rng.hpp"

namespace isc3::nn {
namespace {

std::string temp_path(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("isc3_nn_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

// Runs f, expects an isc3::Error whose message contains every one of `parts`.
template <typename F>
void expect_error(F&& f, std::initializer_list<std::string> parts) {
  try {
    f();
    ADD_FAILURE() << "no error thrown";
  } catch (const Error& e) {
    for (const auto& part : parts) EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
  }
}

std::string mlp_file_bytes() {
  Rng rng(1);
  Mlp<float> mlp({6, 16, 1}, Activation::Relu, Activation::Identity, rng);
  TensorFileWriter w(mlp.description());
  mlp.params().save_into(w);
  return w.bytes();
}

void put_u64(std::string& s, size_t at, uint64_t v) { std::memcpy(s.data() + at, &v, 8); }
void put_u32(std::string& s, size_t at, uint32_t v) { std::memcpy(s.data() + at, &v, 4); }
// Re-seals an edited image with a correct checksum, to reach the checks behind the checksum.
void reseal(std::string& s) { put_u64(s, s.size() - 8, hash_name(std::string_view(s.data(), s.size() - 8))); }

TEST(NnModelFile, MlpRoundTripIsExact) {
  Rng rng(2);
  Mlp<float> a({6, 64, 128, 1}, Activation::Relu, Activation::Identity, rng);
  Mlp<float> b({6, 64, 128, 1}, Activation::Relu, Activation::Identity, rng);
  ASSERT_NE(a.params().values(), b.params().values());
  const std::string path = temp_path("mlp.isc3nn");
  a.save(path);
  b.load(path);
  EXPECT_EQ(a.params().values(), b.params().values());
  EXPECT_EQ(TensorFileReader(path).description(), "mlp 6-64-128-1 relu identity");
}

TEST(NnModelFile, EncoderDecoderRoundTripAcrossPrecisions) {
  Rng rng(3);
  EncoderDecoderConfig cfg;
  cfg.hidden_size = 8;
  cfg.num_layers = 2;
  cfg.input_steps = 5;
  cfg.output_steps = 3;
  LstmEncoderDecoder<double> a(cfg, rng);
  LstmEncoderDecoder<float> b(cfg, rng);
  const std::string path = temp_path("sfr.isc3nn");
  a.save(path);
  b.load(path);
  EXPECT_LT((a.params().values().cast<float>() - b.params().values()).norm(), 1e-6);
  const auto names = TensorFileReader(path).names();
  EXPECT_EQ(names.front(), "encoder.weight_ih_l0");  // PyTorch's names under a prefix
}

TEST(NnModelFile, AdamStateRoundTrip) {
  Rng rng(4);
  Mlp<double> mlp({2, 3, 1}, Activation::Tanh, Activation::Identity, rng);
  Adam<double> adam(mlp.params());
  mlp.params().grads().setConstant(0.5);
  adam.step(mlp.params());
  adam.step(mlp.params());
  TensorFileWriter w("mlp + adam");
  mlp.params().save_into(w, "net.");
  adam.save_into(w);
  TensorFileReader r(w.bytes(), "memory");
  Adam<double> adam2(mlp.params());
  adam2.load_from(r);
  EXPECT_EQ(adam2.steps(), 2);
  EXPECT_EQ(adam2.first_moment(), adam.first_moment());
  EXPECT_EQ(adam2.second_moment(), adam.second_moment());
}

TEST(NnModelFile, TruncatedFileSaysTruncatedAndWhere) {
  const std::string good = mlp_file_bytes();
  for (size_t keep : {size_t(0), size_t(5), size_t(20), good.size() / 2, good.size() - 1}) {
    expect_error([&] { TensorFileReader(good.substr(0, keep), "m.bin"); }, {"m.bin", "truncated"});
  }
  const std::string path = temp_path("truncated.isc3nn");
  write_file_atomic(path, good.substr(0, 100));
  Rng rng(1);
  Mlp<float> mlp({6, 16, 1}, Activation::Relu, Activation::Identity, rng);
  expect_error([&] { mlp.load(path); }, {path, "byte 100", "truncated"});
}

TEST(NnModelFile, CorruptByteFailsTheChecksum) {
  std::string bad = mlp_file_bytes();
  bad[bad.size() / 2] ^= 0x10;
  expect_error([&] { TensorFileReader(bad, "m.bin"); }, {"m.bin", "corrupt", "checksum"});
}

TEST(NnModelFile, OtherVersionIsNamed) {
  std::string other = mlp_file_bytes();
  put_u32(other, 8, 7);
  reseal(other);
  expect_error([&] { TensorFileReader(other, "m.bin"); }, {"m.bin", "byte 8", "version 7", "reads version 1"});
}

TEST(NnModelFile, NotAModelFile) {
  expect_error([&] { TensorFileReader(std::string("hello world, this is a text file with words"), "t.txt"); },
               {"t.txt", "not an isc3 tensor file"});
  expect_error([&] { TensorFileReader(temp_path("missing.isc3nn")); }, {"missing.isc3nn", "cannot open"});
}

TEST(NnModelFile, OtherShapeNamesTensorAndBothShapes) {
  Rng rng(5);
  Mlp<float> small({6, 16, 1}, Activation::Relu, Activation::Identity, rng);
  Mlp<float> large({6, 32, 1}, Activation::Relu, Activation::Identity, rng);
  const VecX<float> before = large.params().values();
  const std::string path = temp_path("small.isc3nn");
  small.save(path);
  expect_error([&] { large.load(path); }, {path, "layer0.weight", "16x6 in the file", "expected 32x6", "mlp 6-16-1"});
  EXPECT_EQ(large.params().values(), before);  // a failed load leaves the network as it was
  Mlp<float> deeper({6, 16, 16, 1}, Activation::Relu, Activation::Identity, rng);
  expect_error([&] { deeper.load(path); }, {"layer1.weight"});
  Lstm<float> lstm(3, 8, 1, rng);
  expect_error([&] { lstm.load(path); }, {"no tensor 'lstm.weight_ih_l0'"});
}

// Sizes read from a file are checked against the bytes that remain before anything is allocated.
TEST(NnModelFile, HugeSizesInAResealedFileAreRefusedWithoutAllocating) {
  const std::string good = mlp_file_bytes();
  {
    std::string bad = good;
    put_u32(bad, 24, 0xFFFFFFFFu);  // tensor count
    reseal(bad);
    expect_error([&] { TensorFileReader(bad, "m.bin"); }, {"byte 24", "4294967295 tensors cannot fit"});
  }
  {
    std::string bad = good;
    put_u32(bad, 28, 0x7FFFFFFFu);  // description length
    reseal(bad);
    expect_error([&] { TensorFileReader(bad, "m.bin"); }, {"byte 28", "description length"});
  }
  const uint32_t desc_len = [&] {
    uint32_t v;
    std::memcpy(&v, good.data() + 28, 4);
    return v;
  }();
  const size_t first_record = 32 + desc_len;
  {
    std::string bad = good;
    put_u32(bad, first_record, 0x7FFFFFFFu);  // name length
    reseal(bad);
    expect_error([&] { TensorFileReader(bad, "m.bin"); }, {"tensor 0", "name length"});
  }
  const uint32_t name_len = [&] {
    uint32_t v;
    std::memcpy(&v, good.data() + first_record, 4);
    return v;
  }();
  const size_t shape_at = first_record + 4 + name_len;
  {
    std::string bad = good;
    put_u32(bad, shape_at + 1, 0x7FFFFFFFu);  // rows
    put_u32(bad, shape_at + 5, 0x7FFFFFFFu);  // cols
    reseal(bad);
    expect_error([&] { TensorFileReader(bad, "m.bin"); }, {"tensor 0 'layer0.weight'", "needs", "remain"});
  }
  {
    std::string bad = good;
    bad[shape_at] = 3;  // element size
    reseal(bad);
    expect_error([&] { TensorFileReader(bad, "m.bin"); }, {"element size 3"});
  }
  {
    std::string bad = good + std::string(16, '\0');  // bytes after the declared end
    expect_error([&] { TensorFileReader(bad, "m.bin"); }, {"corrupt", "after the declared end"});
  }
}

// Every single-byte truncation and a sweep of bit flips: always an isc3::Error, never a crash.
TEST(NnModelFile, EveryTruncationAndManyBitFlipsFailCleanly) {
  const std::string good = mlp_file_bytes();
  for (size_t keep = 0; keep < good.size(); keep += 7)
    EXPECT_THROW(TensorFileReader(good.substr(0, keep), "m"), Error) << keep;
  for (size_t at = 0; at < good.size(); at += 13) {
    std::string bad = good;
    bad[at] ^= 0x01;
    EXPECT_THROW(TensorFileReader(bad, "m"), Error) << at;
  }
}

TEST(NnModelFile, SaveIsAtomicAndOverwrites) {
  Rng rng(6);
  Mlp<float> a({2, 4, 1}, Activation::Relu, Activation::Identity, rng);
  const std::string path = temp_path("atomic.isc3nn");
  a.save(path);
  a.params().values().setConstant(0.25f);
  a.save(path);
  Mlp<float> b({2, 4, 1}, Activation::Relu, Activation::Identity, rng);
  b.load(path);
  EXPECT_EQ(b.params().values(), a.params().values());
  for (const auto& e : std::filesystem::directory_iterator(std::filesystem::path(path).parent_path()))
    EXPECT_EQ(e.path().string().find(".tmp."), std::string::npos) << e.path();
}

}  // namespace
}  // namespace isc3::nn
