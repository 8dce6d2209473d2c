#include "core/synth_operator.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>

#include "core/error.hpp"
#include "core/hershey.hpp"
#include "core/rng.hpp"

namespace isc3 {
namespace {

constexpr double kPi = std::numbers::pi;

// Small vector algebra on Vec3d (Touch mm).
Vec3d operator+(const Vec3d& a, const Vec3d& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
Vec3d operator-(const Vec3d& a, const Vec3d& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec3d operator*(double s, const Vec3d& a) { return {s * a[0], s * a[1], s * a[2]}; }
double dot(const Vec3d& a, const Vec3d& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Vec3d cross(const Vec3d& a, const Vec3d& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double norm(const Vec3d& a) { return std::sqrt(dot(a, a)); }
Vec3d lerp(const Vec3d& a, const Vec3d& b, double f) { return a + f * (b - a); }

// Minimum-jerk position profile on [0, 1] (Flash & Hogan 1985): zero speed and acceleration at the ends.
double min_jerk(double x) {
  if (x <= 0) return 0;
  if (x >= 1) return 1;
  return x * x * x * (10 + x * (-15 + 6 * x));
}

// Model constants (docs/data.md explains each).
constexpr double kSubmovementMin_s = 0.1;     // shortest submovement
constexpr double kSubmovementMaxLo_s = 0.3;   // the longest allowed submovement is drawn from
constexpr double kSubmovementMaxHi_s = 0.5;   //   [0.3, 0.5] s per path piece
constexpr double kCornerTurn_rad = 65.0 * kPi / 180.0;  // sharper turns end a submovement at rest
constexpr double kPowerLawRadius_mm = 25.0;   // kappa_0 = 1/25 mm: below this curvature speed saturates
constexpr double kMaxCurvature_per_mm = 2.0;  // radius >= 0.5 mm when weighting time
constexpr double kDenseSpacing_mm = 0.25;     // path resolution for curvature and lookup
constexpr double kDriftMaxAmplitude_mm = 20.0;
constexpr double kMaxPiece_s = 6.0;           // isochrony: a long smooth path takes at most ~6 s

struct Page {
  Vec3d origin;   // top-left corner
  Vec3d u, v, n;  // right, down the page, out of the page (the pen lifts along n)
  double width_mm = 0, height_mm = 0;
  Vec3d at(double a_mm, double b_mm, double lift_mm = 0) const { return origin + a_mm * u + b_mm * v + lift_mm * n; }
};

// A polyline followed in time by n overlapping minimum-jerk submovements of duration D, evenly
// spaced in curvature-weighted arc length ell = int ((kappa + kappa_0) / kappa_0)^(1/3) ds.
class TimedPiece {
 public:
  // max_total_s: isochrony (bigger movements are made faster): a long piece speeds up to last at most
  // this long, but never beyond speed_cap_mm_s on its straight parts.
  TimedPiece(std::vector<Vec3d> pts, double mean_speed_mm_s, double max_sub_s, double overlap,
             double max_total_s = 1e300, double speed_cap_mm_s = 1e300) {
    dense_ = resample_dense(pts);
    const size_t m = dense_.size();
    s_.assign(m, 0.0);
    for (size_t i = 1; i < m; ++i) s_[i] = s_[i - 1] + norm(dense_[i] - dense_[i - 1]);
    // Curvature from a ~2 mm chord (Menger), then a moving average over about +-2 mm.
    const size_t k = std::max<size_t>(1, static_cast<size_t>(std::lround(1.0 / kDenseSpacing_mm)));
    std::vector<double> kappa(m, 0.0);
    for (size_t i = 0; i < m; ++i) {
      if (i < k || i + k >= m) continue;
      const Vec3d a = dense_[i - k], b = dense_[i], c = dense_[i + k];
      const double ab = norm(b - a), bc = norm(c - b), ca = norm(a - c);
      if (ab * bc * ca > 1e-12) kappa[i] = 2 * norm(cross(b - a, c - a)) / (ab * bc * ca);
    }
    std::vector<double> smooth(m, 0.0);
    const size_t win = 2 * k;
    for (size_t i = 0; i < m; ++i) {
      const size_t lo = i >= win ? i - win : 0, hi = std::min(m - 1, i + win);
      double sum = 0;
      for (size_t j = lo; j <= hi; ++j) sum += kappa[j];
      smooth[i] = std::min(kMaxCurvature_per_mm, sum / static_cast<double>(hi - lo + 1));
    }
    const double kappa0 = 1.0 / kPowerLawRadius_mm;
    ell_.assign(m, 0.0);
    for (size_t i = 1; i < m; ++i) {
      const double kap = 0.5 * (smooth[i] + smooth[i - 1]);
      ell_[i] = ell_[i - 1] + std::cbrt((kap + kappa0) / kappa0) * (s_[i] - s_[i - 1]);
    }
    ell_total_ = ell_.back();
    // Time budget: the mean speed holds on straight parts (kappa << kappa_0); curves take longer,
    // so the power law acts across pieces too (a small circle is drawn slower than a large one).
    double total_s = ell_total_ / mean_speed_mm_s;
    if (total_s > max_total_s) total_s = std::max(max_total_s, ell_total_ / std::max(speed_cap_mm_s, mean_speed_mm_s));
    // The fewest submovements that keep each one <= max_sub_s: T = ((n - 1)(1 - overlap) + 1) D.
    auto sub_duration = [&](int n) { return total_s / ((n - 1) * (1 - overlap) + 1); };
    count_ = std::max(1, static_cast<int>(std::ceil((total_s / max_sub_s - 1) / (1 - overlap) + 1 - 1e-9)));
    while (count_ > 1 && sub_duration(count_ - 1) <= max_sub_s) --count_;
    while (sub_duration(count_) > max_sub_s) ++count_;
    duration_sub_s_ = std::max(kSubmovementMin_s, sub_duration(count_));
    spacing_s_ = (1 - overlap) * duration_sub_s_;
    total_s_ = (count_ - 1) * spacing_s_ + duration_sub_s_;
  }

  double duration_s() const { return total_s_; }
  int count() const { return count_; }
  double submovement_s() const { return duration_sub_s_; }
  double spacing_s() const { return spacing_s_; }
  double length_mm() const { return s_.back(); }
  const Vec3d& start() const { return dense_.front(); }
  const Vec3d& end() const { return dense_.back(); }

  Vec3d at(double tau_s) const {
    const double step = ell_total_ / count_;
    double ell = 0;
    for (int j = 0; j < count_; ++j) {
      const double x = (tau_s - j * spacing_s_) / duration_sub_s_;
      if (x <= 0) break;
      ell += step * min_jerk(x);
    }
    ell = std::clamp(ell, 0.0, ell_total_);
    const size_t i = static_cast<size_t>(std::upper_bound(ell_.begin(), ell_.end(), ell) - ell_.begin());
    if (i == 0) return dense_.front();
    if (i >= ell_.size()) return dense_.back();
    const double f = (ell - ell_[i - 1]) / (ell_[i] - ell_[i - 1]);
    return lerp(dense_[i - 1], dense_[i], f);
  }

 private:
  static std::vector<Vec3d> resample_dense(const std::vector<Vec3d>& pts) {
    std::vector<Vec3d> out{pts.front()};
    for (size_t i = 1; i < pts.size(); ++i) {
      const double len = norm(pts[i] - pts[i - 1]);
      const int steps = std::max(1, static_cast<int>(std::ceil(len / kDenseSpacing_mm)));
      for (int s = 1; s <= steps; ++s) out.push_back(lerp(pts[i - 1], pts[i], static_cast<double>(s) / steps));
    }
    return out;
  }

  std::vector<Vec3d> dense_;
  std::vector<double> s_, ell_;
  double ell_total_ = 0;
  int count_ = 1;
  double duration_sub_s_ = 0, spacing_s_ = 0, total_s_ = 0;
};

// Chaikin corner cutting for an open polyline; the end points stay.
std::vector<Vec3d> chaikin(const std::vector<Vec3d>& p, int iterations) {
  std::vector<Vec3d> cur = p;
  for (int it = 0; it < iterations && cur.size() > 2; ++it) {
    std::vector<Vec3d> next{cur.front()};
    for (size_t i = 0; i + 1 < cur.size(); ++i) {
      if (i > 0) next.push_back(lerp(cur[i], cur[i + 1], 0.25));
      if (i + 2 < cur.size()) next.push_back(lerp(cur[i], cur[i + 1], 0.75));
    }
    next.push_back(cur.back());
    cur = std::move(next);
  }
  return cur;
}

// Words the operator writes (common English words, a pangram's words, digits come separately).
constexpr const char* kWords[] = {
    "the", "quick", "brown", "fox", "jumps", "over", "lazy", "dog", "robot", "hand", "arm", "pen", "touch",
    "signal", "noise", "send", "wait", "move", "left", "right", "up", "down", "slow", "fast", "line", "circle",
    "write", "draw", "word", "letter", "paper", "table", "water", "light", "sound", "time", "space", "place",
    "house", "world", "people", "number", "little", "great", "small", "large", "point", "round", "every", "never",
    "always", "again", "under", "after", "before", "between", "through", "about", "where", "there", "these",
    "those", "which", "would", "could", "should", "first", "second", "third", "last", "next", "open", "close",
    "begin", "end", "start", "stop", "hello", "yes", "no", "maybe", "today", "night", "morning", "river",
    "mountain", "garden", "window", "door", "green", "blue", "red", "yellow", "black", "white", "semantic",
    "channel", "control", "error", "gain", "model", "learn", "train", "test", "data", "value", "sample",
    "remote", "operator", "panda", "haptic", "motion", "speed", "path", "frame", "state", "action", "reward",
    "policy", "agent", "zero", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten",
    "jazz", "quiz", "box", "king", "vexed", "whisk", "jolly", "gym", "fjord", "nymph", "waltz", "sphinx",
};

struct FontChoice {
  const char* name;
  double weight;
};
// Single-stroke fonts only: a hand writes one line per stroke (duplex/triplex fonts draw outlines).
constexpr FontChoice kFonts[] = {{"futural", 0.3}, {"rowmans", 0.25}, {"scripts", 0.25}, {"cursive", 0.2}};

class Planner {
 public:
  Planner(const Config& cfg, int64_t samples, Rng& rng)
      : cfg_(cfg), rng_(rng), target_(samples), dt_s_(cfg.dt()) {
    planned_.reserve(static_cast<size_t>(samples));
    lo_ = cfg.spaces.touch_lo_mm;
    hi_ = cfg.spaces.touch_hi_mm;
  }

  bool full() const { return static_cast<int64_t>(planned_.size()) >= target_; }
  void set_margin(double m) { margin_mm_ = m; }
  Trajectory take_planned() { return std::move(planned_); }
  std::vector<Submovement> take_submovements() { return std::move(subs_); }

  void run(OperatorKind kind) {
    while (!full()) {
      OperatorKind block = kind;
      if (kind == OperatorKind::mixed) {
        const double r = rng_.uniform();
        block = r < 0.4 ? OperatorKind::text : r < 0.75 ? OperatorKind::shapes : OperatorKind::gestures;
      }
      // A block of one activity lasts 8-25 s; pure kinds simply chain blocks.
      const int64_t until = static_cast<int64_t>(planned_.size()) +
                            static_cast<int64_t>(rng_.uniform(8.0, 25.0) / dt_s_);
      const int64_t before = size();
      switch (block) {
        case OperatorKind::text: text_block(until); break;
        case OperatorKind::shapes: shapes_block(until); break;
        default: gestures_block(until); break;
      }
      if (size() == before) hold(0.5);  // a block that found nothing to do must not stall the loop
    }
    planned_.t_s.resize(static_cast<size_t>(target_));
    planned_.pos_mm.resize(static_cast<size_t>(target_));
  }

 private:
  int64_t size() const { return static_cast<int64_t>(planned_.size()); }

  // The speed of one movement piece on its straight parts: uniform in [speed_lo, speed_hi] per piece.
  // A piece lasts length / speed, so over time the speeds are log-uniform: slow and fast movement
  // are equally common on a ratio scale (time-weighted median 63 mm/s at 20-200).
  double mean_speed() { return rng_.uniform(cfg_.op.speed_lo_mm_s, cfg_.op.speed_hi_mm_s); }

  // Emit the samples of [t_end, t_end + duration) from pos(tau).
  void emit(double duration_s, const std::function<Vec3d(double)>& pos) {
    const double t_start = t_end_s_;
    t_end_s_ += duration_s;
    for (;;) {
      const double t = static_cast<double>(planned_.size()) * dt_s_;
      if (t >= t_end_s_ || full()) break;
      planned_.push(t, pos(t - t_start));
    }
  }

  void hold(double duration_s) {
    const Vec3d p = cur_;
    emit(duration_s, [p](double) { return p; });
  }

  // Follow a polyline from cur_ (the first point is moved onto cur_ when it is close).
  void move_along(std::vector<Vec3d> pts, bool pen_down) {
    if (!started_) {
      cur_ = pts.front();
      started_ = true;
      hold(rng_.uniform(0.2, 0.6));  // the recording starts with the pen resting
    }
    // Drop repeated points; a path that does not move is nothing to draw.
    std::vector<Vec3d> p{pts.front()};
    for (size_t i = 1; i < pts.size(); ++i)
      if (norm(pts[i] - p.back()) > 1e-6) p.push_back(pts[i]);
    if (p.size() < 2) return;
    // Split at sharp corners: each piece starts and ends at rest.
    std::vector<std::vector<Vec3d>> pieces{{p[0]}};
    for (size_t i = 1; i < p.size(); ++i) {
      pieces.back().push_back(p[i]);
      if (i + 1 < p.size()) {
        const Vec3d a = p[i] - p[i - 1], b = p[i + 1] - p[i];
        const double c = dot(a, b) / (norm(a) * norm(b));
        if (std::acos(std::clamp(c, -1.0, 1.0)) > kCornerTurn_rad) pieces.push_back({p[i]});
      }
    }
    for (auto& piece : pieces) {
      if (full()) return;
      const TimedPiece timed(chaikin(piece, 3), mean_speed(), rng_.uniform(kSubmovementMaxLo_s, kSubmovementMaxHi_s),
                             rng_.uniform(0.2, 0.4), kMaxPiece_s, cfg_.op.speed_hi_mm_s);
      for (int j = 0; j < timed.count(); ++j)
        subs_.push_back({t_end_s_ + j * timed.spacing_s(), timed.submovement_s(), pen_down});
      emit(timed.duration_s(), [&timed](double tau) { return timed.at(tau); });
      cur_ = timed.end();
    }
  }

  // Pen-up move to `target`: an arc lifted by lift_mm along `normal`.
  void pen_up_to(const Vec3d& target, const Vec3d& normal, double lift_mm) {
    if (!started_) {
      cur_ = target;
      started_ = true;
      hold(rng_.uniform(0.2, 0.6));
      return;
    }
    const Vec3d from = cur_;
    const double dist = norm(target - from);
    if (dist < 1e-6 && lift_mm <= 0) return;
    const int steps = std::max(16, static_cast<int>(dist / 2.0));
    std::vector<Vec3d> pts;
    for (int i = 0; i <= steps; ++i) {
      const double u = static_cast<double>(i) / steps;
      pts.push_back(lerp(from, target, u) + lift_mm * std::sin(kPi * u) * normal);
    }
    move_along(std::move(pts), false);
    cur_ = target;
  }

  void maybe_pause() {
    if (rng_.bernoulli(cfg_.op.pause_prob)) hold(rng_.uniform(0.15, 0.8));
  }

  // A page (virtual paper) of about want_w x want_h mm somewhere in the box, tilted between a
  // whiteboard (vertical, facing the operator) and a table top (horizontal).
  Page make_page(double want_w, double want_h, double lift_max_mm) {
    const double tilt = rng_.uniform(0.0, kPi / 2), yaw = rng_.uniform(-0.15, 0.15);
    const Vec3d x{1, 0, 0}, y{0, 1, 0}, z{0, 0, 1};
    const Vec3d v0 = std::cos(tilt) * (-1.0 * y) + std::sin(tilt) * z;
    const Vec3d n = std::cos(tilt) * z + std::sin(tilt) * y;
    Page pg;
    pg.u = std::cos(yaw) * x + std::sin(yaw) * v0;
    pg.v = -std::sin(yaw) * x + std::cos(yaw) * v0;
    pg.n = n;
    double w = want_w, h = want_h;
    for (int attempt = 0; attempt < 40; ++attempt, w *= 0.9, h *= 0.9) {
      Vec3d half{}, c{};
      bool fits = true;
      for (int a = 0; a < 3; ++a) {
        half[a] = std::abs(pg.u[a]) * w / 2 + std::abs(pg.v[a]) * h / 2 + std::abs(pg.n[a]) * lift_max_mm;
        fits = fits && hi_[a] - lo_[a] > 2 * (half[a] + margin_mm_);
      }
      if (!fits) continue;
      for (int a = 0; a < 3; ++a) c[a] = rng_.uniform(lo_[a] + half[a] + margin_mm_, hi_[a] - half[a] - margin_mm_);
      pg.width_mm = w;
      pg.height_mm = h;
      pg.origin = c - (w / 2) * pg.u - (h / 2) * pg.v;
      return pg;
    }
    throw Error("synthetic operator: the Touch box is too small for a page with a " + std::to_string(margin_mm_) +
                " mm margin (spaces.touch_lo_mm/hi_mm, operator.drift_mm_s)");
  }

  std::string random_word() {
    const size_t nw = sizeof kWords / sizeof kWords[0];
    const double r = rng_.uniform();
    if (r < 0.06) {  // a number
      std::string num;
      const int digits = 1 + static_cast<int>(rng_.below(4));
      for (int i = 0; i < digits; ++i) num += static_cast<char>('0' + rng_.below(10));
      return num;
    }
    std::string w = kWords[rng_.below(nw)];
    if (r < 0.2) w[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(w[0])));
    const double p = rng_.uniform();
    if (p < 0.06) w += '.';
    else if (p < 0.1) w += ',';
    return w;
  }

  void text_block(int64_t until) {
    double total = 0;
    for (const auto& f : kFonts) total += f.weight;
    double r = rng_.uniform(0.0, total);
    const char* font_name = kFonts[0].name;
    for (const auto& f : kFonts) {
      if (r < f.weight) { font_name = f.name; break; }
      r -= f.weight;
    }
    const HersheyFont& font = hershey_font(font_name);
    const double lift_max = 6;
    const Page pg = make_page(rng_.uniform(140, 260), rng_.uniform(70, 160), 20);
    // Hershey capitals span 21 units (y = -12 .. 9); a line is 32 units with descenders.
    double cap_mm = rng_.uniform(12, 30);
    cap_mm = std::min(cap_mm, pg.height_mm * 21.0 / 34.0);
    const double unit = cap_mm / 21.0, line_pitch = 32 * unit, slant = rng_.uniform(-0.1, 0.3);
    double line_top = 0, x = 0;
    pen_up_to(pg.at(0, 12 * unit), pg.n, rng_.uniform(8, 20));
    while (!full() && size() < until) {
      const std::string word = random_word();
      double width = 0;
      for (char ch : word)
        if (const HersheyGlyph* g = font.glyph(ch)) width += g->advance() * unit;
      if (x > 0 && x + width > pg.width_mm) {  // next line
        x = 0;
        line_top += line_pitch;
      }
      if (line_top + line_pitch > pg.height_mm) return;  // page full: the next block takes a new page
      for (char ch : word) {
        const HersheyGlyph* g = font.glyph(ch);
        if (!g) continue;
        const double scale = unit * rng_.uniform(0.96, 1.04), wobble = rng_.uniform(-0.5, 0.5);
        for (const auto& stroke : g->strokes) {
          if (full()) return;
          std::vector<Vec3d> pts;
          for (const auto& [gx, gy] : stroke) {
            const double b = line_top + wobble + (gy + 12) * scale;  // down the page
            const double above_baseline = (9 - gy) * scale;
            const double a = x + (gx - g->left) * scale + slant * above_baseline;
            pts.push_back(pg.at(a, b));
          }
          if (pts.size() < 2) continue;
          pen_up_to(pts.front(), pg.n, rng_.uniform(1.5, lift_max));
          move_along(std::move(pts), true);
        }
        x += g->advance() * unit;
        maybe_pause();  // between letters, not inside one
      }
      if (const HersheyGlyph* space = font.glyph(' ')) x += space->advance() * unit;
    }
  }

  // A closed or open shape in page coordinates (a, b in mm), centred at c, fitting radius r.
  std::vector<std::array<double, 2>> shape_path(double r) {
    std::vector<std::array<double, 2>> ab;
    const double rot = rng_.uniform(0.0, 2 * kPi), dir = rng_.bernoulli(0.5) ? 1.0 : -1.0;
    auto rotate = [&](double a, double b) {
      return std::array<double, 2>{a * std::cos(rot) - b * std::sin(rot), a * std::sin(rot) + b * std::cos(rot)};
    };
    const int type = static_cast<int>(rng_.below(5));
    if (type == 0) {  // circle or ellipse, 1-2 loops
      const double loops = rng_.uniform(1.0, 2.0), aspect = rng_.uniform(0.8, 1.0);
      const int steps = static_cast<int>(loops * 120);
      for (int i = 0; i <= steps; ++i) {
        const double th = dir * 2 * kPi * loops * i / steps;
        ab.push_back(rotate(r * std::cos(th), aspect * r * std::sin(th)));
      }
    } else if (type == 1) {  // Archimedean spiral, outward or inward
      const double turns = rng_.uniform(2.0, 4.0), r0 = rng_.uniform(0.05, 0.2) * r;
      const bool inward = rng_.bernoulli(0.5);
      const int steps = static_cast<int>(turns * 120);
      for (int i = 0; i <= steps; ++i) {
        const double f = static_cast<double>(inward ? steps - i : i) / steps;
        const double th = dir * 2 * kPi * turns * f, rr = r0 + (r - r0) * f;
        ab.push_back(rotate(rr * std::cos(th), rr * std::sin(th)));
      }
    } else if (type == 2) {  // regular polygon, 3-8 sides, closed
      const int sides = 3 + static_cast<int>(rng_.below(6));
      for (int i = 0; i <= sides; ++i) {
        const double th = dir * 2 * kPi * i / sides;
        ab.push_back(rotate(r * std::cos(th), r * std::sin(th)));
      }
    } else if (type == 3) {  // five-pointed star drawn in one line
      for (int i = 0; i <= 5; ++i) {
        const double th = dir * 4 * kPi * i / 5;
        ab.push_back(rotate(r * std::cos(th), r * std::sin(th)));
      }
    } else {  // figure eight (lemniscate of Gerono), 1-2 times round
      const double loops = rng_.bernoulli(0.5) ? 1.0 : 2.0;
      const int steps = static_cast<int>(loops * 160);
      for (int i = 0; i <= steps; ++i) {
        const double th = dir * 2 * kPi * loops * i / steps;
        ab.push_back(rotate(r * std::sin(th), 0.6 * r * std::sin(th) * std::cos(th)));
      }
    }
    return ab;
  }

  void shapes_block(int64_t until) {
    const Page pg = make_page(rng_.uniform(120, 250), rng_.uniform(90, 180), 20);
    pen_up_to(pg.at(pg.width_mm / 2, pg.height_mm / 2), pg.n, rng_.uniform(8, 20));
    while (!full() && size() < until) {
      const double r = rng_.uniform(8.0, std::min(50.0, 0.5 * std::min(pg.width_mm, pg.height_mm)));
      const double ca = rng_.uniform(r, pg.width_mm - r), cb = rng_.uniform(r, pg.height_mm - r);
      std::vector<Vec3d> pts;
      for (const auto& [a, b] : shape_path(r)) pts.push_back(pg.at(ca + a, cb + b));
      pen_up_to(pts.front(), pg.n, rng_.uniform(3, 10));
      move_along(std::move(pts), true);
      maybe_pause();
    }
  }

  bool inside_inner(const std::vector<Vec3d>& pts) const {
    for (const auto& p : pts)
      for (int a = 0; a < 3; ++a)
        if (p[a] < lo_[a] + margin_mm_ || p[a] > hi_[a] - margin_mm_) return false;
    return true;
  }

  Vec3d random_inner_point() {
    Vec3d p;
    for (int a = 0; a < 3; ++a) p[a] = rng_.uniform(lo_[a] + margin_mm_, hi_[a] - margin_mm_);
    return p;
  }

  Vec3d random_unit() {
    for (;;) {
      const Vec3d v{rng_.normal(), rng_.normal(), rng_.normal()};
      const double l = norm(v);
      if (l > 1e-6) return (1.0 / l) * v;
    }
  }

  std::vector<Vec3d> gesture_path() {
    if (!started_) {
      cur_ = random_inner_point();
      started_ = true;
      hold(rng_.uniform(0.2, 0.6));
    }
    const int type = static_cast<int>(rng_.below(3));
    std::vector<Vec3d> pts;
    if (type == 0) {  // reach along a gently curved path (quadratic Bezier)
      Vec3d target = random_inner_point();
      const Vec3d d = target - cur_;
      const double len = norm(d);
      if (len > 150) target = cur_ + (150 / len) * d;  // a reach is at most 15 cm
      const Vec3d ctrl = lerp(cur_, target, 0.5) + rng_.uniform(0.0, 0.3) * norm(target - cur_) * random_unit();
      for (int i = 0; i <= 40; ++i) {
        const double u = i / 40.0;
        pts.push_back((1 - u) * (1 - u) * cur_ + 2 * u * (1 - u) * ctrl + u * u * target);
      }
    } else if (type == 1) {  // a loop or short helix about a random axis, starting at cur_
      const Vec3d axis = random_unit();
      Vec3d e1 = cross(axis, random_unit());
      e1 = (1.0 / std::max(1e-9, norm(e1))) * e1;
      const Vec3d e2 = cross(axis, e1);
      const double r = rng_.uniform(10, 40), turns = rng_.uniform(0.7, 2.0), pitch = rng_.uniform(0.0, 25.0);
      const Vec3d centre = cur_ - r * e1;
      const int steps = static_cast<int>(turns * 90);
      for (int i = 0; i <= steps; ++i) {
        const double th = 2 * kPi * turns * i / steps;
        pts.push_back(centre + r * std::cos(th) * e1 + r * std::sin(th) * e2 + (pitch * th / (2 * kPi)) * axis);
      }
    } else {  // a wave: a wiggle across a line of 40-120 mm
      const Vec3d dir = random_unit(), side = cross(dir, random_unit());
      const double side_len = norm(side);
      const Vec3d s = (1.0 / std::max(1e-9, side_len)) * side;
      const double len = rng_.uniform(40, 120), amp = rng_.uniform(5, 20), cycles = rng_.uniform(1.0, 3.0);
      for (int i = 0; i <= 120; ++i) {
        const double u = i / 120.0;
        pts.push_back(cur_ + (u * len) * dir + (amp * std::sin(2 * kPi * cycles * u)) * s);
      }
    }
    return pts;
  }

  void gestures_block(int64_t until) {
    while (!full() && size() < until) {
      std::vector<Vec3d> pts;
      for (int attempt = 0; attempt < 20; ++attempt) {
        pts = gesture_path();
        if (inside_inner(pts)) break;
        pts.clear();
      }
      if (pts.empty()) {  // no curved gesture fits from here: a straight reach towards the middle
        Vec3d mid;
        for (int a = 0; a < 3; ++a) mid[a] = 0.5 * (lo_[a] + hi_[a]);
        pts = {cur_, lerp(cur_, mid, 0.5)};
      }
      const int64_t before = size();
      move_along(std::move(pts), false);
      if (size() == before) hold(0.2);  // nowhere to go from here (at the centre already): rest
      maybe_pause();
    }
  }

  const Config& cfg_;
  Rng& rng_;
  int64_t target_;
  double dt_s_;
  Vec3d lo_{}, hi_{};
  double margin_mm_ = 10;
  Trajectory planned_;
  std::vector<Submovement> subs_;
  double t_end_s_ = 0;
  Vec3d cur_{0, 0, 0};
  bool started_ = false;
};

// Narrow-band tremor: white noise through two cascaded band-pass biquads (RBJ cookbook) at f0, with
// a slow amplitude modulation, scaled to the exact RMS per axis.
std::vector<Vec3d> make_tremor(Rng& rng, size_t n, double fs_hz, double f0_hz, double bandwidth_hz, double rms_mm) {
  std::vector<Vec3d> out(n, Vec3d{0, 0, 0});
  if (n == 0 || rms_mm <= 0) return out;
  const double w0 = 2 * kPi * f0_hz / fs_hz, q = f0_hz / bandwidth_hz, alpha = std::sin(w0) / (2 * q);
  const double a0 = 1 + alpha, b0 = alpha / a0, b2 = -alpha / a0, a1 = -2 * std::cos(w0) / a0, a2 = (1 - alpha) / a0;
  const size_t warmup = static_cast<size_t>(2 * fs_hz);
  for (int axis = 0; axis < 3; ++axis) {
    const double fm = rng.uniform(0.1, 0.4), phase = rng.uniform(0.0, 2 * kPi);
    // Direct form I: stage 1 maps x -> y, stage 2 maps y -> z; b1 = 0 for this band-pass.
    double x1 = 0, x2 = 0, y1 = 0, y2 = 0, z1 = 0, z2 = 0;
    double sum2 = 0;
    std::vector<double> sig(n);
    for (size_t i = 0; i < n + warmup; ++i) {
      const double x = rng.normal();
      const double y = b0 * x + b2 * x2 - a1 * y1 - a2 * y2;
      const double z = b0 * y + b2 * y2 - a1 * z1 - a2 * z2;  // y2 = the stage-2 input two steps back
      x2 = x1, x1 = x, y2 = y1, y1 = y, z2 = z1, z1 = z;
      if (i >= warmup) {
        const size_t k = i - warmup;
        const double mod = 1 + 0.3 * std::sin(2 * kPi * fm * static_cast<double>(k) / fs_hz + phase);
        sig[k] = z * mod;
        sum2 += sig[k] * sig[k];
      }
    }
    const double scale = sum2 > 0 ? rms_mm / std::sqrt(sum2 / static_cast<double>(n)) : 0.0;
    for (size_t k = 0; k < n; ++k) out[k][axis] = sig[k] * scale;
  }
  return out;
}

struct Drift {
  std::array<std::array<double, 3>, 3> amp_mm{}, freq_hz{}, phase{};  // [axis][component]
  double bound_mm() const {
    double b = 0;
    for (const auto& a : amp_mm) b = std::max(b, a[0] + a[1] + a[2]);
    return b;
  }
  Vec3d at(double t) const {
    Vec3d d{0, 0, 0};
    for (int a = 0; a < 3; ++a)
      for (int k = 0; k < 3; ++k) d[a] += amp_mm[a][k] * std::sin(2 * kPi * freq_hz[a][k] * t + phase[a][k]);
    return d;
  }
};

// Slow drift: three sinusoids per axis at 0.02-0.2 Hz with equal shares of the RMS speed drift_mm_s.
Drift make_drift(Rng& rng, double speed_rms_mm_s) {
  Drift d;
  for (int a = 0; a < 3; ++a) {
    double sum = 0;
    for (int k = 0; k < 3; ++k) {
      d.freq_hz[a][k] = rng.uniform(0.02, 0.2);
      d.phase[a][k] = rng.uniform(0.0, 2 * kPi);
      d.amp_mm[a][k] = speed_rms_mm_s * std::sqrt(2.0 / 3.0) / (2 * kPi * d.freq_hz[a][k]);
      sum += d.amp_mm[a][k];
    }
    if (sum > kDriftMaxAmplitude_mm)
      for (int k = 0; k < 3; ++k) d.amp_mm[a][k] *= kDriftMaxAmplitude_mm / sum;
  }
  return d;
}

}  // namespace

OperatorKind parse_operator_kind(std::string_view name) {
  if (name == "text") return OperatorKind::text;
  if (name == "shapes") return OperatorKind::shapes;
  if (name == "gestures") return OperatorKind::gestures;
  if (name == "mixed") return OperatorKind::mixed;
  throw Error("operator kind '" + std::string(name) + "' unknown (expected text, shapes, gestures or mixed)");
}

const char* operator_kind_name(OperatorKind kind) {
  switch (kind) {
    case OperatorKind::text: return "text";
    case OperatorKind::shapes: return "shapes";
    case OperatorKind::gestures: return "gestures";
    default: return "mixed";
  }
}

Trajectory draw_path(const std::vector<Vec3d>& pts, double mean_speed_mm_s, double dt_s, double max_submovement_s,
                     double overlap) {
  if (pts.size() < 2) throw Error("draw_path: needs at least 2 points, got " + std::to_string(pts.size()));
  if (!(mean_speed_mm_s > 0) || !(dt_s > 0) || !(max_submovement_s >= kSubmovementMin_s) || !(overlap >= 0 && overlap < 1))
    throw Error("draw_path: needs speed > 0, dt > 0, max submovement >= 0.1 s and overlap in [0, 1)");
  const TimedPiece timed(chaikin(pts, 3), mean_speed_mm_s, max_submovement_s, overlap);
  Trajectory out;
  for (int64_t k = 0;; ++k) {
    const double t = static_cast<double>(k) * dt_s;
    out.push(t, timed.at(t));
    if (t >= timed.duration_s()) break;
  }
  return out;
}

SynthTrajectory synthesize_trajectory(const Config& cfg, OperatorKind kind, int64_t samples, uint64_t seed,
                                      uint64_t index) {
  if (samples < 1) throw Error("synthetic operator: samples must be >= 1, got " + std::to_string(samples));
  const auto& op = cfg.op;
  const double fs = cfg.time.slot_hz;
  if (!(op.tremor_lo_hz < op.tremor_hi_hz) || op.tremor_hi_hz >= fs / 2)
    throw Error("synthetic operator: the tremor band [operator.tremor_lo_hz, tremor_hi_hz] must be increasing and "
                "below half of time.slot_hz");
  Rng rng = Rng::stream(seed, "operator", index);
  SynthTrajectory out;
  // Per-trajectory tremor and drift first, so that the planner's draws do not shift them.
  const double band = op.tremor_hi_hz - op.tremor_lo_hz;
  const double bandwidth = std::min(2.0, band / 2);
  out.tremor_hz = rng.uniform(op.tremor_lo_hz + bandwidth / 2, op.tremor_hi_hz - bandwidth / 2);
  out.tremor_rms_mm = op.tremor_rms_mm * std::exp2(rng.uniform(-1.0, 1.0));  // 0.05-0.2 mm at the default 0.1
  const Drift drift = make_drift(rng, op.drift_mm_s);

  const double margin_mm = 3 + drift.bound_mm() + 5 * out.tremor_rms_mm;
  for (int a = 0; a < 3; ++a) {
    // Room for a 20 mm movement inside the margins on every axis; anything less is not a workspace.
    const double room = cfg.spaces.touch_hi_mm[a] - cfg.spaces.touch_lo_mm[a] - 2 * margin_mm;
    if (room < 20)
      throw Error("synthetic operator: the Touch box (spaces.touch_lo_mm/touch_hi_mm) is " +
                  std::to_string(cfg.spaces.touch_hi_mm[a] - cfg.spaces.touch_lo_mm[a]) + " mm wide on axis " +
                  std::string(1, "xyz"[a]) + "; it needs >= 20 mm plus 2 x " + std::to_string(margin_mm) +
                  " mm of margin for drift and tremor (operator.drift_mm_s, operator.tremor_rms_mm)");
  }
  Planner planner(cfg, samples, rng);
  planner.set_margin(margin_mm);
  planner.run(kind);
  out.planned = planner.take_planned();
  out.submovements = planner.take_submovements();
  out.tremor_mm = make_tremor(rng, out.planned.size(), fs, out.tremor_hz, bandwidth, out.tremor_rms_mm);

  const auto& lo = cfg.spaces.touch_lo_mm;
  const auto& hi = cfg.spaces.touch_hi_mm;
  out.recorded.reserve(out.planned.size());
  for (size_t i = 0; i < out.planned.size(); ++i) {
    const double t = out.planned.t_s[i];
    Vec3d p = out.planned.pos_mm[i] + drift.at(t) + out.tremor_mm[i];
    bool clamped = false;
    for (int a = 0; a < 3; ++a) {
      const double c = std::clamp(p[a], lo[a], hi[a]);
      clamped = clamped || c != p[a];
      p[a] = c;
    }
    out.clamped_samples += clamped;
    out.recorded.push(t, p);
  }
  return out;
}

}  // namespace isc3
