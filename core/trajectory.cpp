#include "core/trajectory.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <complex>
#include <cstdio>
#include <cstring>
#include <memory>
#include <numbers>

#include "core/error.hpp"
#include "core/fsutil.hpp"

namespace isc3 {
namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> split_commas(std::string_view line) {
  std::vector<std::string_view> cells;
  size_t start = 0;
  for (;;) {
    const size_t comma = line.find(',', start);
    cells.push_back(trim(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return cells;
}

// Quote a cell for an error message, shortened so that a garbage line gives a one-line message.
std::string quoted(std::string_view s) {
  constexpr size_t kMax = 40;
  std::string out = "'";
  out += s.size() > kMax ? std::string(s.substr(0, kMax)) + "..." : std::string(s);
  return out + "'";
}

enum class CellParse { ok, not_a_number, not_finite };

CellParse parse_cell(std::string_view cell, double& out) {
  if (!cell.empty() && cell.front() == '+') cell.remove_prefix(1);
  if (cell.empty()) return CellParse::not_a_number;
  const auto [end, ec] = std::from_chars(cell.data(), cell.data() + cell.size(), out);
  if (ec == std::errc::result_out_of_range) return CellParse::not_finite;
  if (ec != std::errc() || end != cell.data() + cell.size()) return CellParse::not_a_number;
  return std::isfinite(out) ? CellParse::ok : CellParse::not_finite;
}

// Line-by-line CSV state machine, shared by the in-memory and the streaming reader.
class CsvParser {
 public:
  explicit CsvParser(std::string_view source) : source_(source) {}

  [[noreturn]] void fail(size_t line_no, const std::string& what) const {
    throw Error(std::string(source_) + ":" + std::to_string(line_no) + ": " + what);
  }

  void line(std::string_view raw, size_t line_no) {
    if (raw.size() > kMaxCsvLineBytes)
      fail(line_no, "line longer than " + std::to_string(kMaxCsvLineBytes) + " bytes (not a t,x,y,z recording?)");
    if (line_no == 1 && raw.size() >= 3 && std::memcmp(raw.data(), "\xEF\xBB\xBF", 3) == 0) raw.remove_prefix(3);
    const std::string_view s = trim(raw);
    if (s.empty() || s.front() == '#') return;  // blank lines and comments carry no samples
    if (columns_ == 0) return header(s, line_no);
    const auto cells = split_commas(s);
    if (cells.size() < columns_)
      fail(line_no, "too few columns: " + std::to_string(cells.size()) + " (expected " + std::to_string(columns_) +
                        " as in the header)");
    if (cells.size() > columns_)
      fail(line_no, "too many columns: " + std::to_string(cells.size()) + " (expected " +
                        std::to_string(columns_) + " as in the header)");
    static constexpr const char* kNames[4] = {"t", "x", "y", "z"};
    double v[4];
    for (int c = 0; c < 4; ++c) {
      switch (parse_cell(cells[c], v[c])) {
        case CellParse::ok: break;
        case CellParse::not_a_number:
          fail(line_no, std::string("column ") + kNames[c] + ": not a number: " + quoted(cells[c]));
        case CellParse::not_finite:
          fail(line_no, std::string("column ") + kNames[c] + ": not a finite number: " + quoted(cells[c]));
      }
    }
    if (!traj_.empty() && !(v[0] > traj_.t_s.back())) {
      char buf[160];
      std::snprintf(buf, sizeof buf, "time %.9g s does not increase (previous sample: %.9g s at line %zu)", v[0],
                    traj_.t_s.back(), last_line_);
      fail(line_no, buf);
    }
    traj_.push(v[0], {v[1], v[2], v[3]});
    last_line_ = line_no;
  }

  Trajectory finish(size_t lines) {
    if (columns_ == 0) fail(std::max<size_t>(lines, 1), "empty file (expected a header line t,x,y,z)");
    if (traj_.empty()) fail(lines + 1, "no samples after the header");
    return std::move(traj_);
  }

 private:
  void header(std::string_view s, size_t line_no) {
    const auto names = split_commas(s);
    double probe;
    if (parse_cell(names[0], probe) == CellParse::ok)
      fail(line_no, "missing header: the first line is data " + quoted(s) + " (expected the header t,x,y,z)");
    static constexpr const char* kWant[4] = {"t", "x", "y", "z"};
    bool ok = names.size() >= 4;
    for (int c = 0; ok && c < 4; ++c) {
      std::string lower(names[c]);
      for (char& ch : lower) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
      ok = lower == kWant[c];
    }
    if (!ok) fail(line_no, "wrong header " + quoted(s) + " (expected t,x,y,z: s and Touch mm)");
    columns_ = names.size();
  }

  std::string_view source_;
  size_t columns_ = 0;  // 0 until the header is read
  size_t last_line_ = 0;
  Trajectory traj_;
};

void fft_in_place(std::vector<std::complex<double>>& a) {
  const size_t n = a.size();
  for (size_t i = 1, j = 0; i < n; ++i) {
    size_t bit = n >> 1;
    for (; j & bit; bit >>= 1) j ^= bit;
    j ^= bit;
    if (i < j) std::swap(a[i], a[j]);
  }
  for (size_t len = 2; len <= n; len <<= 1) {
    const double ang = -2 * std::numbers::pi / static_cast<double>(len);
    const std::complex<double> wl(std::cos(ang), std::sin(ang));
    for (size_t i = 0; i < n; i += len) {
      std::complex<double> w(1);
      for (size_t k = 0; k < len / 2; ++k) {
        const auto u = a[i + k], v = a[i + k + len / 2] * w;
        a[i + k] = u + v;
        a[i + k + len / 2] = u - v;
        w *= wl;
      }
    }
  }
}

double percentile_sorted(const std::vector<double>& sorted, double pct) {
  if (sorted.empty()) return 0;
  const double pos = pct / 100.0 * static_cast<double>(sorted.size() - 1);
  const size_t i = static_cast<size_t>(pos);
  if (i + 1 >= sorted.size()) return sorted.back();
  const double f = pos - static_cast<double>(i);
  return sorted[i] * (1 - f) + sorted[i + 1] * f;
}

double median_rate_hz(const Trajectory& tr) {
  if (tr.size() < 2) return 0;
  std::vector<double> dt(tr.size() - 1);
  for (size_t i = 1; i < tr.size(); ++i) dt[i - 1] = tr.t_s[i] - tr.t_s[i - 1];
  std::vector<double> sorted = dt;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2), sorted.end());
  const double median_dt = sorted[sorted.size() / 2];
  // On a steady clock the mean over the whole file is exact where single steps carry the CSV's
  // microsecond rounding.
  for (double d : dt)
    if (std::abs(d - median_dt) > 0.01 * median_dt) return 1.0 / median_dt;
  return static_cast<double>(tr.size() - 1) / (tr.t_s.back() - tr.t_s.front());
}

// A trajectory on a uniform grid (resampled to its median rate when the times jitter by > 0.1 %).
Trajectory uniform_copy(const Trajectory& tr, double rate_hz) {
  for (size_t i = 1; i < tr.size(); ++i) {
    if (std::abs((tr.t_s[i] - tr.t_s[i - 1]) * rate_hz - 1.0) > 1e-3) return resample(tr, rate_hz);
  }
  return tr;
}

// Summed-over-axes PSD of a (uniform) trajectory.
Psd axes_psd(const Trajectory& tr, double rate_hz) {
  Psd sum;
  std::vector<double> x(tr.size());
  for (int a = 0; a < 3; ++a) {
    for (size_t i = 0; i < tr.size(); ++i) x[i] = tr.pos_mm[i][a];
    Psd p = welch_psd(x, rate_hz);
    if (a == 0) sum = std::move(p);
    else
      for (size_t k = 0; k < sum.power.size(); ++k) sum.power[k] += p.power[k];
  }
  return sum;
}

}  // namespace

Trajectory parse_trajectory_csv(std::string_view text, std::string_view source) {
  CsvParser parser(source);
  size_t line_no = 0, start = 0;
  while (start < text.size()) {
    size_t nl = text.find('\n', start);
    if (nl == std::string_view::npos) nl = text.size();
    parser.line(text.substr(start, nl - start), ++line_no);
    start = nl + 1;
  }
  return parser.finish(line_no);
}

namespace {
// The CSV lines of an open file; throws IoError for read failures, Error for bad content.
Trajectory read_csv_lines(std::FILE* f, const std::string& path) {
  CsvParser parser(path);
  std::string line;  // never longer than kMaxCsvLineBytes + 1: the parser rejects it right then
  size_t line_no = 0;
  char buf[1 << 16];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) {
    for (size_t i = 0; i < n;) {
      const void* nlp = std::memchr(buf + i, '\n', n - i);
      const size_t end = nlp ? static_cast<size_t>(static_cast<const char*>(nlp) - buf) : n;
      line.append(buf + i, std::min(end - i, kMaxCsvLineBytes + 1 - std::min(line.size(), kMaxCsvLineBytes + 1)));
      if (line.size() > kMaxCsvLineBytes) parser.line(line, line_no + 1);  // throws: bounded memory
      if (!nlp) break;
      parser.line(line, ++line_no);
      line.clear();
      i = end + 1;
    }
  }
  if (std::ferror(f)) throw IoError(path + ": read failed (" + std::strerror(errno) + ")");
  if (!line.empty()) parser.line(line, ++line_no);
  return parser.finish(line_no);
}
}  // namespace

Trajectory read_trajectory_csv(const std::string& path) {
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> f(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!f) throw IoError(path + ": cannot open (" + std::strerror(errno) + ")");
  try {
    return read_csv_lines(f.get(), path);
  } catch (const IoError&) {
    throw;
  } catch (const Error& e) {
    throw IoError(e.what());  // a corrupt file
  }
}

std::string format_trajectory_csv(const Trajectory& traj) {
  std::string out;
  out.reserve(16 + traj.size() * 44);
  out += "t,x,y,z\n";
  // std::to_chars is exact (correctly rounded, like printf's %.6f / %.4f) and locale-free, and
  // about 5x faster than snprintf. + 0.0 turns -0.0 into 0.0, so equal values print equal bytes.
  char buf[4 * 330];  // a finite double in fixed notation needs at most 309 digits + sign + decimals
  for (size_t i = 0; i < traj.size(); ++i) {
    const auto& p = traj.pos_mm[i];
    char* w = buf;
    char* const end = buf + sizeof buf;
    w = std::to_chars(w, end, traj.t_s[i] + 0.0, std::chars_format::fixed, 6).ptr;
    for (int a = 0; a < 3; ++a) {
      *w++ = ',';
      w = std::to_chars(w, end, p[a] + 0.0, std::chars_format::fixed, 4).ptr;
    }
    *w++ = '\n';
    out.append(buf, static_cast<size_t>(w - buf));
  }
  return out;
}

void write_trajectory_csv(const std::string& path, const Trajectory& traj) {
  write_file_atomic(path, format_trajectory_csv(traj));
}

Trajectory at_rate(Trajectory in, double rate_hz) {
  if (in.size() < 2) return in;
  const double rate = double(in.size() - 1) / in.duration_s();
  return std::abs(rate - rate_hz) > 1e-3 * rate_hz ? resample(in, rate_hz) : in;
}

Trajectory read_trajectory_at_rate(const std::string& path, double rate_hz) {
  Trajectory t = at_rate(read_trajectory_csv(path), rate_hz);
  if (t.size() < 2) throw Error(path + ": trajectory has fewer than 2 samples");
  return t;
}

Trajectory resample(const Trajectory& in, double rate_hz) {
  if (!(rate_hz > 0) || !std::isfinite(rate_hz)) throw Error("resample: rate must be > 0 Hz, got " + std::to_string(rate_hz));
  if (in.size() < 2) return in;
  const size_t n = in.size();
  const double t0 = in.t_s.front(), span = in.t_s.back() - t0;
  // At most a day of samples at 120 Hz (about 330 MB): a file whose times span years (e.g. a typo
  // "06016667" for "0.016667", found by fuzzing) is an error, not an allocation of all memory.
  constexpr double kMaxResampledSamples = 1.0e7;
  if (!(span * rate_hz < kMaxResampledSamples))
    throw Error("resample: the trajectory spans " + std::to_string(span) + " s, " + std::to_string(span * rate_hz) +
                " samples at " + std::to_string(rate_hz) + " Hz; more than the " +
                std::to_string(int64_t(kMaxResampledSamples)) + " allowed (are the times in seconds?)");
  const auto count = static_cast<size_t>(std::floor(span * rate_hz + 1e-9)) + 1;
  Trajectory out;
  out.reserve(count);
  size_t seg = 0;  // t_s[seg] <= t < t_s[seg + 1]
  for (size_t k = 0; k < count; ++k) {
    const double t = std::min(t0 + static_cast<double>(k) / rate_hz, in.t_s.back());
    while (seg + 2 < n && in.t_s[seg + 1] <= t) ++seg;
    // Four consecutive nodes around the interval (three or two near short inputs).
    const size_t width = std::min<size_t>(4, n);
    size_t first = seg >= 1 ? seg - 1 : 0;
    if (first + width > n) first = n - width;
    Vec3d p{0, 0, 0};
    for (size_t a = first; a < first + width; ++a) {
      double w = 1;
      for (size_t b = first; b < first + width; ++b)
        if (b != a) w *= (t - in.t_s[b]) / (in.t_s[a] - in.t_s[b]);
      for (int d = 0; d < 3; ++d) p[d] += w * in.pos_mm[a][d];
    }
    out.push(t0 + static_cast<double>(k) / rate_hz, p);
  }
  return out;
}

void resample_trajectory_file(const std::string& in_path, const std::string& out_path, double rate_hz) {
  const Trajectory in = read_trajectory_csv(in_path);
  write_trajectory_csv(out_path, resample(in, rate_hz));
}

double Psd::band_power(double lo_hz, double hi_hz) const {
  double sum = 0;
  for (size_t k = 0; k < power.size(); ++k) {
    const double f = static_cast<double>(k) * df_hz;
    if (f >= lo_hz && f <= hi_hz) sum += power[k] * df_hz;
  }
  return sum;
}

double Psd::peak_hz(double lo_hz, double hi_hz) const {
  double best = -1, at = 0;
  for (size_t k = 0; k < power.size(); ++k) {
    const double f = static_cast<double>(k) * df_hz;
    if (f >= lo_hz && f <= hi_hz && power[k] > best) best = power[k], at = f;
  }
  return at;
}

Psd welch_psd(const std::vector<double>& x, double fs_hz, size_t segment) {
  Psd psd;
  size_t seg = 1;
  while (seg * 2 <= std::min(segment, x.size())) seg *= 2;
  if (seg < 8) return psd;
  psd.df_hz = fs_hz / static_cast<double>(seg);
  psd.power.assign(seg / 2 + 1, 0.0);
  std::vector<double> window(seg);
  double w2 = 0;
  for (size_t i = 0; i < seg; ++i) {
    window[i] = 0.5 - 0.5 * std::cos(2 * std::numbers::pi * static_cast<double>(i) / static_cast<double>(seg));
    w2 += window[i] * window[i];
  }
  std::vector<std::complex<double>> buf(seg);
  size_t segments = 0;
  const size_t hop = seg / 2;
  // Centred index for the least-squares line of each segment.
  const double mid = 0.5 * static_cast<double>(seg - 1);
  double sxx = 0;
  for (size_t i = 0; i < seg; ++i) sxx += (static_cast<double>(i) - mid) * (static_cast<double>(i) - mid);
  for (size_t start = 0; start + seg <= x.size(); start += hop, ++segments) {
    double mean = 0, sxy = 0;
    for (size_t i = 0; i < seg; ++i) mean += x[start + i];
    mean /= static_cast<double>(seg);
    for (size_t i = 0; i < seg; ++i) sxy += (static_cast<double>(i) - mid) * (x[start + i] - mean);
    const double slope = sxy / sxx;
    for (size_t i = 0; i < seg; ++i)
      buf[i] = window[i] * (x[start + i] - mean - slope * (static_cast<double>(i) - mid));
    fft_in_place(buf);
    for (size_t k = 0; k <= seg / 2; ++k) {
      const double scale = (k == 0 || k == seg / 2) ? 1.0 : 2.0;
      psd.power[k] += scale * std::norm(buf[k]) / (fs_hz * w2);
    }
  }
  for (double& p : psd.power) p /= static_cast<double>(segments);
  return psd;
}

std::vector<double> speeds_mm_s(const Trajectory& tr) {
  const size_t n = tr.size();
  std::vector<double> v(n, 0.0);
  if (n < 2) return v;
  auto speed = [&](size_t a, size_t b) {
    const auto& p = tr.pos_mm[a];
    const auto& q = tr.pos_mm[b];
    const double d = std::sqrt((q[0] - p[0]) * (q[0] - p[0]) + (q[1] - p[1]) * (q[1] - p[1]) + (q[2] - p[2]) * (q[2] - p[2]));
    return d / (tr.t_s[b] - tr.t_s[a]);
  };
  v[0] = speed(0, 1);
  v[n - 1] = speed(n - 2, n - 1);
  for (size_t i = 1; i + 1 < n; ++i) v[i] = speed(i - 1, i + 1);
  return v;
}

TrajectoryStats trajectory_stats(const Trajectory& tr, double lo_hz, double hi_hz) {
  return pooled_stats({tr}, lo_hz, hi_hz);
}

TrajectoryStats pooled_stats(const std::vector<Trajectory>& trajs, double lo_hz, double hi_hz) {
  TrajectoryStats st;
  st.tremor_lo_hz = lo_hz;
  st.tremor_hi_hz = hi_hz;
  std::vector<double> speeds;
  Psd psd_sum;
  double psd_weight = 0, rate_weighted = 0;
  bool first_point = true;
  for (const Trajectory& tr : trajs) {
    if (tr.empty()) continue;
    st.samples += static_cast<int64_t>(tr.size());
    st.duration_s += tr.duration_s();
    const double rate = median_rate_hz(tr);
    rate_weighted += rate * static_cast<double>(tr.size());
    for (size_t i = 0; i < tr.size(); ++i) {
      const auto& p = tr.pos_mm[i];
      for (int a = 0; a < 3; ++a) {
        st.bbox_lo_mm[a] = first_point ? p[a] : std::min(st.bbox_lo_mm[a], p[a]);
        st.bbox_hi_mm[a] = first_point ? p[a] : std::max(st.bbox_hi_mm[a], p[a]);
      }
      first_point = false;
      if (i > 0) {
        const auto& q = tr.pos_mm[i - 1];
        st.path_length_mm += std::sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) + (p[2] - q[2]) * (p[2] - q[2]));
      }
    }
    if (tr.size() >= 3) {
      const auto v = speeds_mm_s(tr);
      speeds.insert(speeds.end(), v.begin(), v.end());
    }
    if (rate > 0 && tr.size() >= 8) {
      const Psd p = axes_psd(uniform_copy(tr, rate), rate);
      if (p.power.empty()) continue;
      const double w = static_cast<double>(tr.size());
      st.tremor_band_power_mm2 += w * p.band_power(lo_hz, hi_hz);
      if (psd_sum.power.empty()) {
        psd_sum.df_hz = p.df_hz;
        psd_sum.power.assign(p.power.size(), 0.0);
      }
      // Spectra at another resolution do not add bin by bin: they count in the power, not the peak.
      if (p.power.size() == psd_sum.power.size() && std::abs(p.df_hz - psd_sum.df_hz) < 1e-9 * p.df_hz)
        for (size_t k = 0; k < p.power.size(); ++k) psd_sum.power[k] += w * p.power[k];
      psd_weight += w;
    }
  }
  if (st.samples > 0) st.rate_hz = rate_weighted / static_cast<double>(st.samples);
  if (!speeds.empty()) {
    std::sort(speeds.begin(), speeds.end());
    for (size_t i = 0; i < kSpeedPercentiles.size(); ++i) st.speed_pct_mm_s[i] = percentile_sorted(speeds, kSpeedPercentiles[i]);
    st.speed_max_mm_s = speeds.back();
  }
  if (psd_weight > 0) {
    st.tremor_band_power_mm2 /= psd_weight;
    st.tremor_band_rms_mm = std::sqrt(st.tremor_band_power_mm2);
    st.tremor_peak_hz = psd_sum.peak_hz(lo_hz, hi_hz);
  }
  return st;
}

}  // namespace isc3
