// A plot's data as CSV: what was drawn, so that a user can re-plot it with their own tools.
#include <cmath>
#include <cstdio>
#include <string>

#include "ratchet/render/plot.h"

namespace ratchet::render {

namespace {
std::string field(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos && (s.empty() || (s.front() != ' ' && s.back() != ' ')))
    return s;
  std::string q = "\"";
  for (char ch : s) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
  return q + "\"";
}
std::string number(double v) {
  if (std::isnan(v)) return "";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}
const char* scale_name(Scale s) {
  return s == Scale::kLog ? "log" : "linear";
}
std::string one_line(std::string s) {
  for (char& ch : s)
    if (ch == '\n' || ch == '\r') ch = ' ';
  return s;
}
}  // namespace

std::string Plot::csv() const {
  std::string out;
  if (!title.empty()) out += "# " + one_line(title) + "\n";
  out += "# x: " + one_line(x.label) + " (" + scale_name(x.scale) + " axis)\n";
  out += "# y: " + one_line(y.label) + " (" + scale_name(y.scale) + " axis)\n";
  out +=
      "# one row per point of each series; reference lines last (label: horizontal, vertical, through or "
      "ray: from\n"
      "# the first point on)\n";
  out += "series," + field(x.label.empty() ? "x" : x.label) + "," + field(y.label.empty() ? "y" : y.label) +
         ",label\n";
  for (std::size_t k = 0; k < series.size(); ++k) {
    const Series& s = series[k];
    const std::string name = field(s.name.empty() ? "series " + std::to_string(k + 1) : s.name);
    const std::size_t n = std::min(s.x.size(), s.y.size());
    for (std::size_t i = 0; i < n; ++i)
      out += name + "," + number(s.x[i]) + "," + number(s.y[i]) + "," +
             (i < s.labels.size() ? field(s.labels[i]) : "") + "\n";
  }
  for (std::size_t k = 0; k < ref_lines.size(); ++k) {
    const RefLine& r = ref_lines[k];
    const std::string name = field("reference: " + (r.name.empty() ? std::to_string(k + 1) : r.name));
    switch (r.kind) {
      case RefLine::Kind::kHorizontal:
        out += name + ",," + number(r.y0) + ",horizontal\n";
        break;
      case RefLine::Kind::kVertical:
        out += name + "," + number(r.x0) + ",,vertical\n";
        break;
      case RefLine::Kind::kThrough:
        // A ray starts at its first point (x0, y0) and goes on through the second.
        out += name + "," + number(r.x0) + "," + number(r.y0) + (r.ray ? ",ray\n" : ",through\n");
        out += name + "," + number(r.x1) + "," + number(r.y1) + (r.ray ? ",ray\n" : ",through\n");
        break;
    }
  }
  return out;
}

void write_plot_csv(const std::filesystem::path& path, const Plot& plot) {
  const std::string text = plot.csv();
  write_file_atomic(path, std::vector<std::uint8_t>(text.begin(), text.end()));
}

void write_plot(const std::filesystem::path& png_path, Canvas& canvas, const Plot& plot,
                const PngOptions& png) {
  write_png(png_path, plot.render(canvas), png);
  std::filesystem::path csv = png_path;
  csv.replace_extension(".csv");
  write_plot_csv(csv, plot);
}

}  // namespace ratchet::render
