// Hershey .jhf format: per glyph, 5 columns of id, 3 columns of vertex count (the first "vertex" is
// the left/right extent), then pairs of characters, each coordinate = character - 'R'; " R" lifts the pen.
// Long glyphs may continue on the next line. Cap height in the Roman simplex font is 21 units (y -12..9).
#include "render/stroke_font.hpp"

#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <sstream>

#include "core/error.hpp"
#include "core/fsutil.hpp"

namespace isc3 {

namespace {
constexpr float kCapHeightUnits = 21.0f;
constexpr float kBaselineUnits = 9.0f;  // y of the baseline in font units
}  // namespace

StrokeFont StrokeFont::load(const std::string& path) {
  if (!std::filesystem::is_regular_file(path))
    throw Error("stroke font not found: " + path + " (install Debian's hershey-fonts-data, or set ISC3_HERSHEY_FONT)");
  const std::string text = read_file(path, 1 << 22);
  std::istringstream in(text);
  std::string line, pending;
  int line_no = 0, pending_line = 0;
  StrokeFont font;
  auto parse = [&](const std::string& g, int at_line) {
    auto where = [&] { return path + ":" + std::to_string(at_line); };
    if (g.size() < 10) throw Error(where() + ": glyph record too short");
    const int count = std::atoi(g.substr(5, 3).c_str());
    if (count < 1 || g.size() < 8 + 2 * static_cast<size_t>(count)) throw Error(where() + ": bad vertex count");
    Glyph glyph;
    glyph.left = g[8] - 'R';
    glyph.right = g[9] - 'R';
    std::vector<Eigen::Vector2f> stroke;
    for (int k = 1; k < count; ++k) {
      const char cx = g[8 + 2 * k], cy = g[9 + 2 * k];
      if (cx == ' ' && cy == 'R') {
        if (stroke.size() > 1) glyph.strokes.push_back(stroke);
        stroke.clear();
        continue;
      }
      stroke.emplace_back(static_cast<float>(cx - 'R'), static_cast<float>(cy - 'R'));
    }
    if (stroke.size() > 1) glyph.strokes.push_back(stroke);
    font.glyphs_.push_back(std::move(glyph));
  };
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    // A record is complete when it holds 8 + 2 * count characters; otherwise it continues.
    if (pending.empty()) {
      pending = line;
      pending_line = line_no;
    } else {
      pending += line;
    }
    const int count = pending.size() >= 8 ? std::atoi(pending.substr(5, 3).c_str()) : 0;
    if (pending.size() >= 8 + 2 * static_cast<size_t>(count)) {
      parse(pending, pending_line);
      pending.clear();
    }
  }
  if (!pending.empty()) parse(pending, pending_line);
  if (font.glyphs_.size() < 95) throw Error(path + ": expected 95 glyphs (ASCII 32..126), found " + std::to_string(font.glyphs_.size()));
  return font;
}

std::string StrokeFont::default_path() {
  if (const char* env = std::getenv("ISC3_HERSHEY_FONT"); env && *env) return env;
  return "/usr/share/hershey-fonts/futural.jhf";
}

const StrokeFont& StrokeFont::default_font() {
  static std::once_flag once;
  static StrokeFont font;
  static std::string error;
  std::call_once(once, [] {
    try {
      font = load(default_path());
    } catch (const Error& e) {
      error = e.what();
    }
  });
  if (!error.empty()) throw Error(error);
  return font;
}

void StrokeFont::layout(const std::string& text, const Eigen::Vector2f& origin_px, float cap_height_px,
                        std::vector<Eigen::Vector2f>& segments) const {
  const float scale = cap_height_px / kCapHeightUnits;
  float pen_x = origin_px.x();
  for (unsigned char c : text) {
    const size_t index = (c >= 32 && c <= 126) ? c - 32 : '?' - 32;
    const Glyph& g = glyphs_[index];
    const float left = pen_x - static_cast<float>(g.left) * scale;
    for (const auto& stroke : g.strokes) {
      for (size_t k = 0; k + 1 < stroke.size(); ++k) {
        for (const auto& p : {stroke[k], stroke[k + 1]})
          segments.emplace_back(left + p.x() * scale, origin_px.y() + (p.y() - kBaselineUnits) * scale);
      }
    }
    pen_x += static_cast<float>(g.right - g.left) * scale;
  }
}

float StrokeFont::advance_px(const std::string& text, float cap_height_px) const {
  const float scale = cap_height_px / kCapHeightUnits;
  float width = 0;
  for (unsigned char c : text) {
    const size_t index = (c >= 32 && c <= 126) ? c - 32 : '?' - 32;
    width += static_cast<float>(glyphs_[index].right - glyphs_[index].left) * scale;
  }
  return width;
}

}  // namespace isc3
