// render::Plot: 2D plots on a Canvas for the paper's figures — axes with 1-2-5 ticks, linear and
// log scales, TrueType labels, legends, line / scatter / marker series, reference lines and point
// labels. Every plot can be written as the CSV it was drawn from.
//
// [SECTION] index
//   ticks       nice_step, linear_ticks, log_ticks, format_tick: pure functions
//   Axis        label, scale, fixed or fitted ends
//   Series      a line, a scatter or a marker series, with optional point labels
//   RefLine     horizontal, vertical, or through two points (a power law on log–log axes)
//   Plot        the figure: layout(), draw(), render(), csv()
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "ratchet/render/canvas.h"
#include "ratchet/render/png.h"

namespace ratchet::render {

enum class Scale { kLinear, kLog };

// [SECTION] ticks
struct Tick {
  double value = 0.0;
  std::string label;  ///< empty for a minor tick
  bool major = true;
};

/// The 1-2-5 step (1, 2 or 5 × 10^k) that divides `span` into about `target` intervals.
double nice_step(double span, int target);
/// Ticks at the multiples of nice_step(hi − lo, target) within [lo, hi], all labelled; the step is
/// at least `min_step` (1 for an axis of counts, so that it never shows 0.5 of a cycle).
std::vector<Tick> linear_ticks(double lo, double hi, int target = 6, double min_step = 0.0);
/// Ticks for a log axis over [lo, hi] (data units, both > 0): labelled decades, every k-th decade
/// when there are many, with 2 and 5 labelled when there are few, unlabelled minor ticks at 2…9
/// when they fit; within one decade without enough of those, the linear ticks.
std::vector<Tick> log_ticks(double lo, double hi, int target = 6);
/// How tick labels write numbers: fixed ("0.25"), exponent ("2.5e-5"), or chosen per value.
enum class TickFormat { kAuto, kFixed, kExponent };
/// The format for the labels of one axis whose largest |tick| is `max_abs`: exponent form when
/// fixed would need more than three leading zeros or six digits (max_abs < 1e-3 or ≥ 1e5), so all
/// labels of an axis look alike.
TickFormat axis_format(double max_abs);
/// A tick label that strtod reads back as the tick: as many decimals (or significant digits) as
/// `step` needs ("0.25", "-1.5", "100", "2.5e-5", "1e6"); never "-0". kAuto: exponent form for
/// |value| outside [1e-4, 1e5).
std::string format_tick(double value, double step, TickFormat format = TickFormat::kAuto);

// [SECTION] axes, series, reference lines
struct Axis {
  std::string label;
  Scale scale = Scale::kLinear;
  std::optional<double> min, max;  ///< fixed ends (data units); fitted to the data when absent
  /// Fitted ends leave this fraction of the data span free on each side (of the span in decades
  /// on a log axis).
  double margin = 0.05;
  /// Linear ticks no closer than this (data units): 1 for a count such as the cycle number N.
  double min_step = 0.0;
};

enum class Marker { kCircle, kSquare, kTriangle, kDiamond, kCross, kPlus };
/// How a line series is stroked, so that lines stay apart without their colours (in grey, or for a
/// reader who does not tell the colours apart). The pattern runs on along the whole line, through
/// its points; its lengths are multiples of the line's width.
enum class Dash { kSolid, kDashed, kDotted, kDashDot };

struct Series {
  enum class Kind { kLine, kScatter, kMarkers };
  Kind kind = Kind::kLine;
  std::string name;  ///< legend entry; empty = not in the legend
  std::vector<double> x, y;
  /// Text beside each point (empty, or one per point; empty strings skip a point).
  std::vector<std::string> labels;
  std::optional<Color> color;  ///< default: the theme's series colours, by series index
  /// Sizes are in px of a 1000 px wide plot and scale with the plot.
  double width = 2.0;  ///< line width; marker outline width
  double size = 9.0;   ///< marker diameter (scatter dots: half of it)
  Marker marker = Marker::kCircle;
  Dash dash = Dash::kSolid;  ///< a line's stroke (the legend's sample shows it too)
  /// A line: also a marker (`marker`, `size`) at each of its points, in its colour. One series, so
  /// the CSV holds each point once.
  bool points = false;
};

struct RefLine {
  enum class Kind { kHorizontal, kVertical, kThrough };
  Kind kind = Kind::kHorizontal;
  /// kHorizontal: y = y0; kVertical: x = x0; kThrough: the straight line (in axis space, so a power
  /// law on log–log axes) through (x0, y0) and (x1, y1), drawn across the whole axes box.
  double x0 = 0.0, y0 = 0.0, x1 = 0.0, y1 = 0.0;
  std::string name;            ///< legend entry; empty = not in the legend
  std::optional<Color> color;  ///< default: the theme's muted colour
  bool dashed = true;
  double width = 1.5;
  /// kThrough: only the half-line from (x0, y0) on through (x1, y1), e.g. a Coulomb cone, which has
  /// no meaning behind its apex.
  bool ray = false;
};

enum class LegendPos { kAuto, kTopLeft, kTopRight, kBottomLeft, kBottomRight, kNone };

/// An axis's extent, in data units.
struct AxisRange {
  double lo = 0.0, hi = 1.0;
  Scale scale = Scale::kLinear;
  /// Data → axis space (log10 on a log axis); NaN for what the axis cannot show.
  double to_axis(double v) const;
};

/// A point label as it is drawn: its text beside its point, on the first side where it covers no
/// label placed before it and stays inside the axes box (upper right, lower right, upper left,
/// lower left); a label with no such side is not drawn (the plot's CSV still has it).
struct PlacedLabel {
  std::string text;
  PixelPos anchor;    ///< the corner of `box` nearest the point
  Align h, v;         ///< how the text hangs from `anchor`
  PixelRect box;      ///< the text's extent
  double size = 0.0;  ///< text height (unit: px)
};

/// Where everything of a plot goes in pixels.
struct PlotLayout {
  PixelRect area;  ///< the whole plot
  PixelRect box;   ///< the axes box: data are drawn (and clipped) inside it
  AxisRange x, y;
  View view;  ///< axis space → pixels (the plot's only data→screen transform)
  std::vector<Tick> x_ticks, y_ticks;
  double text_size = 16.0;          ///< axis-label text height (unit: px)
  double unit = 1.0;                ///< px per "px of a 1000 px wide plot"
  std::vector<PlacedLabel> labels;  ///< the point labels drawn, in series and point order
  /// The pixel of a data point; nullopt when the axes cannot show it (NaN, ≤ 0 on a log axis).
  std::optional<PixelPos> to_pixel(double x, double y) const;
};

/// Fits an axis to values (all of them, with the axis's margin), unless its ends are fixed.
AxisRange fit_axis(const Axis& axis, const std::vector<double>& values);

class Plot {
 public:
  std::string title;
  Axis x, y;
  LegendPos legend = LegendPos::kAuto;
  std::vector<Series> series;
  std::vector<RefLine> ref_lines;

  Series& line(std::string name, std::vector<double> xs, std::vector<double> ys);
  Series& scatter(std::string name, std::vector<double> xs, std::vector<double> ys);
  Series& markers(std::string name, std::vector<double> xs, std::vector<double> ys,
                  Marker marker = Marker::kCircle);
  RefLine& hline(double y0, std::string name = {});
  RefLine& vline(double x0, std::string name = {});
  RefLine& through(double x0, double y0, double x1, double y1, std::string name = {});

  /// The layout in `area` of `canvas` (text is measured with the canvas's font).
  PlotLayout layout(const Canvas& canvas, const PixelRect& area) const;
  /// Draws into an open canvas frame.
  void draw(Canvas& canvas, const PixelRect& area) const;
  /// begin(), draw() over the whole canvas, end().
  Image render(Canvas& canvas) const;
  /// The data drawn, as CSV: '#' lines (title, axes), then `series,<x label>,<y label>,label`,
  /// one row per point (numbers %.17g), then the reference lines.
  std::string csv() const;
};

/// Writes plot.csv() to `path` atomically. Throws RenderError.
void write_plot_csv(const std::filesystem::path& path, const Plot& plot);
/// Renders `plot` on `canvas`, writes it to `png_path` and its CSV beside it (same name, .csv).
void write_plot(const std::filesystem::path& png_path, Canvas& canvas, const Plot& plot,
                const PngOptions& png = {});

}  // namespace ratchet::render
