#pragma once
// A stroke font for overlay text: Hershey "futural" glyphs (Debian's hershey-fonts-data,
// /usr/share/hershey-fonts/futural.jhf, or $ISC3_HERSHEY_FONT). Text becomes line segments in pixels.
#include <string>
#include <vector>

#include <Eigen/Core>

namespace isc3 {

class StrokeFont {
 public:
  // Reads a .jhf file (ASCII 32..126 in order). Throws isc3::Error naming the file and line.
  static StrokeFont load(const std::string& path);
  // The default font file; throws naming the path and the Debian package if it is missing.
  static const StrokeFont& default_font();
  static std::string default_path();

  // Segments (pairs of points, pixels, y down) for one line of text whose cap height is cap_height_px
  // and whose baseline-left starts at origin_px. Characters outside 32..126 draw as '?'.
  void layout(const std::string& text, const Eigen::Vector2f& origin_px, float cap_height_px,
              std::vector<Eigen::Vector2f>& segments) const;
  float advance_px(const std::string& text, float cap_height_px) const;

 private:
  struct Glyph {
    int left = 0, right = 0;                            // horizontal extent (font units)
    std::vector<std::vector<Eigen::Vector2f>> strokes;  // polylines (font units, y down)
  };
  std::vector<Glyph> glyphs_;  // index = character - 32
};

}  // namespace isc3
