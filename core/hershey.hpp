#pragma once
// Hershey stroke fonts in the `.jhf` format of Debian's hershey-fonts-data (/usr/share/hershey-fonts).
//
// A record: columns 1-5 the glyph number, 6-8 the vertex count N (the left/right margin pair
// included), then N pairs of characters, each coordinate being the character minus 'R'. The pair
// " R" lifts the pen. Long records may wrap onto following lines. Coordinates are font units with
// y pointing down; capitals span y = -12 .. 9 (baseline at 9). In the ASCII fonts the i-th record is
// the character 32 + i. Strokes keep the font's order: the order in which a person draws them.
#include <array>
#include <string>
#include <string_view>
#include <vector>

namespace isc3 {

struct HersheyGlyph {
  int left = 0, right = 0;                              // margins: advance width = right - left
  std::vector<std::vector<std::array<int, 2>>> strokes;  // pen-down polylines, font units, y down
  int advance() const { return right - left; }
};

struct HersheyFont {
  std::string name;                  // file stem, e.g. "futural"
  std::vector<HersheyGlyph> glyphs;  // record order; glyphs[c - 32] is ASCII c
  // The glyph of a printable ASCII character, or nullptr if the font has none.
  const HersheyGlyph* glyph(char c) const;
};

// Parse `.jhf` text; `source` names the file in errors ("file:line: what").
HersheyFont parse_hershey_jhf(std::string_view text, std::string_view source, std::string name = "");
HersheyFont load_hershey_font(const std::string& path);
// $ISC3_HERSHEY_DIR if set, else /usr/share/hershey-fonts (Debian package hershey-fonts-data).
std::string hershey_fonts_dir();
// A font by name ("futural", "scripts", ...) from hershey_fonts_dir(), parsed once and cached
// (thread-safe). Throws isc3::Error naming the path and the package when the file is missing.
const HersheyFont& hershey_font(const std::string& name);

}  // namespace isc3
