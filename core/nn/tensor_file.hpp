#pragma once
// The one model file format of isc3: a versioned list of named 2-D tensors with a checksum.
// Networks, optimiser states and whole agents (several networks under name prefixes) all use it.
//
// Layout, version 1 (all integers little-endian):
//   offset 0   8 bytes  magic "ISC3TNSR"
//          8   u32      format version (1)
//         12   u32      reserved, 0
//         16   u64      total file size in bytes, trailer included (tells truncation from corruption)
//         24   u32      tensor count
//         28   u32      length K of the description (<= 4096)
//         32   K bytes  description, UTF-8 (e.g. "mlp 6-64-128-128-64-1 relu identity")
//   then per tensor:
//              u32      name length N (1..1024), then N bytes of name
//              u8       element size: 4 (float32) or 8 (float64)
//              u32 rows, u32 cols, then rows*cols elements, column-major
//   trailer    u64      FNV-1a 64 of every byte before it
// The reader checks, in this order, size, magic, version, declared size, checksum, then every record
// against the bytes that remain, so a bad file gives a message naming the file, the byte offset and the
// tensor, and nothing is allocated from a size read in the file beyond the file's own length.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace isc3::nn {

inline constexpr uint32_t kTensorFileVersion = 1;
inline constexpr uint32_t kTensorFileMaxName = 1024;
inline constexpr uint32_t kTensorFileMaxDescription = 4096;

class TensorFileWriter {
 public:
  explicit TensorFileWriter(std::string description = {}) : description_(std::move(description)) {}
  void add(std::string_view name, const float* data, int rows, int cols);
  void add(std::string_view name, const double* data, int rows, int cols);
  std::string bytes() const;                   // the whole file image
  void write(const std::string& path) const;   // atomically (temp file, fsync, rename)

 private:
  struct Entry {
    std::string name;
    int elem_size, rows, cols;
    std::string data;
  };
  void add_raw(std::string_view name, const void* data, int elem_size, int rows, int cols);
  std::string description_;
  std::vector<Entry> entries_;
};

class TensorFileReader {
 public:
  // Reads and verifies a whole file; throws isc3::Error (what and where) on any defect.
  explicit TensorFileReader(const std::string& path);
  // How many files this process has read so far (all threads): lets tests check that a model file
  // is loaded once however many environments use it.
  static int64_t files_read();
  // Verifies an in-memory image; `origin` names it in messages.
  TensorFileReader(std::string bytes, std::string origin);

  const std::string& description() const { return description_; }
  const std::string& origin() const { return origin_; }
  bool has(std::string_view name) const;
  std::vector<std::string> names() const;
  // Copies a tensor into out (rows*cols elements, column-major), converting float<->double if
  // needed. Throws if the tensor is missing or its shape differs, naming both shapes.
  void read(std::string_view name, int rows, int cols, float* out) const;
  void read(std::string_view name, int rows, int cols, double* out) const;

 private:
  struct Entry {
    std::string name;
    int elem_size, rows, cols;
    size_t data_offset;  // into bytes_
    size_t record_offset;
  };
  void parse();
  const Entry& find(std::string_view name, int rows, int cols) const;
  std::string bytes_;
  std::string origin_;
  std::string description_;
  std::vector<Entry> entries_;
};

}  // namespace isc3::nn
