#include "core/nn/tensor_file.hpp"

#include <atomic>
#include <bit>
#include <cstring>
#include <limits>

#include "core/error.hpp"
#include "core/fsutil.hpp"
#include "core/rng.hpp"

namespace isc3::nn {

static_assert(std::endian::native == std::endian::little, "the tensor file format is little-endian");

namespace {
constexpr char kMagic[8] = {'I', 'S', 'C', '3', 'T', 'N', 'S', 'R'};
constexpr size_t kHeaderBytes = 32;
constexpr size_t kTrailerBytes = 8;
constexpr size_t kMinRecordBytes = 4 + 1 + 1 + 4 + 4;  // name length, 1-byte name, size, rows, cols
// Files larger than this are refused before reading: models here are a few MB.
constexpr size_t kMaxFileBytes = size_t(1) << 31;

template <typename T>
void put(std::string& out, T v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  out.append(b, sizeof(T));
}

uint64_t checksum(std::string_view bytes) { return hash_name(bytes); }
}  // namespace

void TensorFileWriter::add_raw(std::string_view name, const void* data, int elem_size, int rows,
                               int cols) {
  if (name.empty() || name.size() > kTensorFileMaxName)
    throw Error("tensor file: tensor name '" + std::string(name) + "' must have 1.." +
                std::to_string(kTensorFileMaxName) + " bytes");
  if (rows < 0 || cols < 0) throw Error("tensor file: tensor '" + std::string(name) + "' has a negative shape");
  for (const auto& e : entries_)
    if (e.name == name) throw Error("tensor file: tensor '" + std::string(name) + "' added twice");
  Entry e{std::string(name), elem_size, rows, cols, {}};
  e.data.assign(static_cast<const char*>(data), size_t(rows) * size_t(cols) * size_t(elem_size));
  entries_.push_back(std::move(e));
}

void TensorFileWriter::add(std::string_view name, const float* data, int rows, int cols) {
  add_raw(name, data, 4, rows, cols);
}
void TensorFileWriter::add(std::string_view name, const double* data, int rows, int cols) {
  add_raw(name, data, 8, rows, cols);
}

std::string TensorFileWriter::bytes() const {
  if (description_.size() > kTensorFileMaxDescription)
    throw Error("tensor file: description longer than " + std::to_string(kTensorFileMaxDescription) + " bytes");
  std::string out;
  size_t total = kHeaderBytes + description_.size() + kTrailerBytes;
  for (const auto& e : entries_) total += 4 + e.name.size() + 1 + 8 + e.data.size();
  out.reserve(total);
  out.append(kMagic, 8);
  put<uint32_t>(out, kTensorFileVersion);
  put<uint32_t>(out, 0);
  put<uint64_t>(out, total);
  put<uint32_t>(out, static_cast<uint32_t>(entries_.size()));
  put<uint32_t>(out, static_cast<uint32_t>(description_.size()));
  out += description_;
  for (const auto& e : entries_) {
    put<uint32_t>(out, static_cast<uint32_t>(e.name.size()));
    out += e.name;
    put<uint8_t>(out, static_cast<uint8_t>(e.elem_size));
    put<uint32_t>(out, static_cast<uint32_t>(e.rows));
    put<uint32_t>(out, static_cast<uint32_t>(e.cols));
    out += e.data;
  }
  put<uint64_t>(out, checksum(out));
  return out;
}

void TensorFileWriter::write(const std::string& path) const { write_file_atomic(path, bytes()); }

namespace {
std::atomic<int64_t> g_files_read{0};
}  // namespace

TensorFileReader::TensorFileReader(const std::string& path)
    : bytes_(read_file(path, kMaxFileBytes)), origin_(path) {
  g_files_read.fetch_add(1, std::memory_order_relaxed);
  parse();
}

int64_t TensorFileReader::files_read() { return g_files_read.load(std::memory_order_relaxed); }

TensorFileReader::TensorFileReader(std::string bytes, std::string origin)
    : bytes_(std::move(bytes)), origin_(std::move(origin)) {
  parse();
}

void TensorFileReader::parse() {
  const size_t n = bytes_.size();
  auto fail = [&](size_t at, const std::string& what) -> void {
    throw IoError(origin_ + ": byte " + std::to_string(at) + ": " + what);  // a corrupt file
  };
  auto get32 = [&](size_t at) {
    uint32_t v;
    std::memcpy(&v, bytes_.data() + at, 4);
    return v;
  };
  auto get64 = [&](size_t at) {
    uint64_t v;
    std::memcpy(&v, bytes_.data() + at, 8);
    return v;
  };
  if (n < 8 || std::memcmp(bytes_.data(), kMagic, 8) != 0) {
    if (n < 8 && std::memcmp(bytes_.data(), kMagic, n) == 0)
      fail(n, "truncated: the file ends inside the magic number (" + std::to_string(n) + " bytes)");
    fail(0, "not an isc3 tensor file (magic number is not \"ISC3TNSR\")");
  }
  if (n < kHeaderBytes + kTrailerBytes)
    fail(n, "truncated: " + std::to_string(n) + " bytes, shorter than the " +
                std::to_string(kHeaderBytes + kTrailerBytes) + "-byte header and trailer");
  const uint32_t version = get32(8);
  if (version != kTensorFileVersion)
    fail(8, "format version " + std::to_string(version) + ", this build reads version " +
                std::to_string(kTensorFileVersion));
  const uint64_t declared = get64(16);
  if (declared > n)
    fail(n, "truncated: the header declares " + std::to_string(declared) + " bytes, the file has " +
                std::to_string(n));
  if (declared < n)
    fail(declared, "corrupt: " + std::to_string(n - declared) + " bytes after the declared end (" +
                       std::to_string(declared) + " bytes)");
  const uint64_t stored_sum = get64(n - kTrailerBytes);
  const uint64_t actual_sum = checksum(std::string_view(bytes_.data(), n - kTrailerBytes));
  if (stored_sum != actual_sum)
    fail(n - kTrailerBytes, "corrupt: checksum mismatch (the content was altered after writing)");

  const size_t end = n - kTrailerBytes;  // records must end exactly here
  const uint32_t count = get32(24);
  const uint32_t desc_len = get32(28);
  if (desc_len > kTensorFileMaxDescription || kHeaderBytes + desc_len > end)
    fail(28, "corrupt: description length " + std::to_string(desc_len) + " is out of range");
  description_.assign(bytes_.data() + kHeaderBytes, desc_len);
  size_t at = kHeaderBytes + desc_len;
  if (count > (end - at) / kMinRecordBytes)
    fail(24, "corrupt: " + std::to_string(count) + " tensors cannot fit in " + std::to_string(end - at) +
                 " bytes");
  entries_.reserve(count);
  for (uint32_t k = 0; k < count; ++k) {
    const size_t record = at;
    const std::string which = "tensor " + std::to_string(k);
    if (end - at < 4) fail(at, "truncated: " + which + " has no name length");
    const uint32_t name_len = get32(at);
    at += 4;
    if (name_len == 0 || name_len > kTensorFileMaxName || name_len > end - at)
      fail(record, "corrupt: " + which + " has name length " + std::to_string(name_len));
    std::string name(bytes_.data() + at, name_len);
    at += name_len;
    const std::string where = which + " '" + name + "'";
    if (end - at < 9) fail(at, "truncated: " + where + " has no shape");
    const auto elem = static_cast<uint8_t>(bytes_[at]);
    const uint32_t rows = get32(at + 1), cols = get32(at + 5);
    if (elem != 4 && elem != 8)
      fail(at, "corrupt: " + where + " has element size " + std::to_string(elem) + " (expected 4 or 8)");
    if (rows > uint32_t(std::numeric_limits<int>::max()) || cols > uint32_t(std::numeric_limits<int>::max()))
      fail(at + 1, "corrupt: " + where + " has shape " + std::to_string(rows) + "x" + std::to_string(cols));
    at += 9;
    // rows * cols * elem can exceed 2^64 (each factor < 2^31, elem 8): divide instead of multiplying,
    // or a wrapped product (e.g. 1073807362 x 2147352580 x 8 = 64 mod 2^64) would pass the check.
    const uint64_t room = end - at;
    if (rows != 0 && uint64_t(cols) > room / elem / rows)
      fail(at, "truncated or corrupt: " + where + " (" + std::to_string(rows) + "x" + std::to_string(cols) +
                   ") needs more than the " + std::to_string(room) + " bytes that remain");
    const uint64_t data_bytes = uint64_t(rows) * uint64_t(cols) * elem;  // <= room, so no overflow
    if (data_bytes > end - at)
      fail(at, "truncated or corrupt: " + where + " (" + std::to_string(rows) + "x" + std::to_string(cols) +
                   ") needs " + std::to_string(data_bytes) + " bytes, " + std::to_string(end - at) + " remain");
    for (const auto& e : entries_)
      if (e.name == name) fail(record, "corrupt: " + where + " appears twice");
    entries_.push_back(Entry{std::move(name), elem, int(rows), int(cols), at, record});
    at += data_bytes;
  }
  if (at != end) fail(at, "corrupt: " + std::to_string(end - at) + " unexplained bytes after the last tensor");
}

bool TensorFileReader::has(std::string_view name) const {
  for (const auto& e : entries_)
    if (e.name == name) return true;
  return false;
}

std::vector<std::string> TensorFileReader::names() const {
  std::vector<std::string> out;
  for (const auto& e : entries_) out.push_back(e.name);
  return out;
}

const TensorFileReader::Entry& TensorFileReader::find(std::string_view name, int rows, int cols) const {
  for (const auto& e : entries_) {
    if (e.name != name) continue;
    if (e.rows != rows || e.cols != cols)
      throw Error(origin_ + ": byte " + std::to_string(e.record_offset) + ": tensor '" + e.name + "' is " +
                  std::to_string(e.rows) + "x" + std::to_string(e.cols) + " in the file, expected " +
                  std::to_string(rows) + "x" + std::to_string(cols) + " (file holds: " + description_ + ")");
    return e;
  }
  throw Error(origin_ + ": no tensor '" + std::string(name) + "' (file holds: " + description_ + ")");
}

namespace {
template <typename Out>
void convert(const char* src, int elem_size, size_t count, Out* out) {
  if (elem_size == int(sizeof(Out))) {
    std::memcpy(out, src, count * sizeof(Out));
  } else if (elem_size == 4) {
    for (size_t i = 0; i < count; ++i) {
      float v;
      std::memcpy(&v, src + 4 * i, 4);
      out[i] = static_cast<Out>(v);
    }
  } else {
    for (size_t i = 0; i < count; ++i) {
      double v;
      std::memcpy(&v, src + 8 * i, 8);
      out[i] = static_cast<Out>(v);
    }
  }
}
}  // namespace

void TensorFileReader::read(std::string_view name, int rows, int cols, float* out) const {
  const Entry& e = find(name, rows, cols);
  convert(bytes_.data() + e.data_offset, e.elem_size, size_t(rows) * size_t(cols), out);
}
void TensorFileReader::read(std::string_view name, int rows, int cols, double* out) const {
  const Entry& e = find(name, rows, cols);
  convert(bytes_.data() + e.data_offset, e.elem_size, size_t(rows) * size_t(cols), out);
}

}  // namespace isc3::nn
