#include "core/hershey.hpp"

#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>

#include "core/error.hpp"
#include "core/fsutil.hpp"

namespace isc3 {

const HersheyGlyph* HersheyFont::glyph(char c) const {
  const int i = static_cast<unsigned char>(c) - 32;
  return i >= 0 && i < static_cast<int>(glyphs.size()) ? &glyphs[static_cast<size_t>(i)] : nullptr;
}

HersheyFont parse_hershey_jhf(std::string_view text, std::string_view source, std::string name) {
  HersheyFont font;
  font.name = std::move(name);
  // Split into lines first (CR/LF tolerant); a record may continue on the following lines.
  std::vector<std::string_view> lines;
  for (size_t start = 0; start < text.size();) {
    size_t nl = text.find('\n', start);
    if (nl == std::string_view::npos) nl = text.size();
    std::string_view l = text.substr(start, nl - start);
    if (!l.empty() && l.back() == '\r') l.remove_suffix(1);
    lines.push_back(l);
    start = nl + 1;
  }
  auto fail = [&](size_t line_index, const std::string& what) -> void {
    throw Error(std::string(source) + ":" + std::to_string(line_index + 1) + ": " + what);
  };
  for (size_t li = 0; li < lines.size();) {
    if (lines[li].find_first_not_of(' ') == std::string_view::npos) {  // blank line
      ++li;
      continue;
    }
    const size_t record_line = li;
    if (lines[li].size() < 10) fail(li, "record too short for a glyph number, count and margins");
    int count = 0;
    bool digits = false;
    for (char ch : lines[li].substr(5, 3)) {
      if (ch == ' ' && !digits) continue;
      if (ch < '0' || ch > '9') fail(li, "vertex count is not a number: '" + std::string(lines[li].substr(5, 3)) + "'");
      count = count * 10 + (ch - '0');
      digits = true;
    }
    if (!digits || count < 1) fail(li, "vertex count must be >= 1 (it includes the margin pair)");
    std::string pairs(lines[li].substr(8));
    ++li;
    // Classic files wrap long records: append continuation lines until every pair is there.
    while (pairs.size() < 2 * static_cast<size_t>(count) && li < lines.size()) pairs += lines[li++];
    if (pairs.size() < 2 * static_cast<size_t>(count))
      fail(record_line, "record ends after " + std::to_string(pairs.size() / 2) + " of " + std::to_string(count) +
                            " vertex pairs");
    if (pairs.size() > 2 * static_cast<size_t>(count))
      fail(record_line, "record has " + std::to_string(pairs.size() / 2) + " vertex pairs, the count says " +
                            std::to_string(count));
    HersheyGlyph g;
    auto coord = [&](char ch) {
      if (ch < ' ' || ch > '~') fail(record_line, "coordinate character outside printable ASCII");
      return ch - 'R';
    };
    g.left = coord(pairs[0]);
    g.right = coord(pairs[1]);
    std::vector<std::array<int, 2>> stroke;
    for (int v = 1; v < count; ++v) {
      const char a = pairs[2 * static_cast<size_t>(v)], b = pairs[2 * static_cast<size_t>(v) + 1];
      if (a == ' ' && b == 'R') {  // pen up
        if (!stroke.empty()) g.strokes.push_back(std::move(stroke));
        stroke.clear();
        continue;
      }
      stroke.push_back({coord(a), coord(b)});
    }
    if (!stroke.empty()) g.strokes.push_back(std::move(stroke));
    font.glyphs.push_back(std::move(g));
  }
  if (font.glyphs.empty()) throw Error(std::string(source) + ": no glyphs (empty or not a .jhf file)");
  return font;
}

HersheyFont load_hershey_font(const std::string& path) {
  if (!std::filesystem::exists(path))
    throw Error(path + ": Hershey font not found (install the Debian package hershey-fonts-data, or set "
                       "ISC3_HERSHEY_DIR)");
  return parse_hershey_jhf(read_file(path, size_t(1) << 24), path, std::filesystem::path(path).stem().string());
}

std::string hershey_fonts_dir() {
  if (const char* e = std::getenv("ISC3_HERSHEY_DIR"); e && *e) return e;
  return "/usr/share/hershey-fonts";
}

const HersheyFont& hershey_font(const std::string& name) {
  static std::mutex mutex;
  static std::map<std::string, std::unique_ptr<HersheyFont>> cache;
  const std::string path = hershey_fonts_dir() + "/" + name + ".jhf";
  std::lock_guard lock(mutex);
  auto& slot = cache[path];
  if (!slot) slot = std::make_unique<HersheyFont>(load_hershey_font(path));
  return *slot;
}

}  // namespace isc3
