// Axis ticks (1-2-5 steps, decades) and their labels. Pure functions, tested as such.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "ratchet/render/plot.h"

namespace ratchet::render {

double nice_step(double span, int target) {
  if (!(span > 0.0) || !std::isfinite(span)) return 1.0;
  const double raw = span / std::max(target, 1);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / mag;  // in [1, 10)
  // The step whose count is nearest the target, in log terms: thresholds at √2, √10, √50.
  const double m = f < 1.4142 ? 1.0 : f < 3.1623 ? 2.0 : f < 7.0711 ? 5.0 : 10.0;
  return m * mag;
}

TickFormat axis_format(double max_abs) {
  return max_abs >= 1e5 || (max_abs > 0.0 && max_abs < 1e-3) ? TickFormat::kExponent : TickFormat::kFixed;
}

std::string format_tick(double value, double step, TickFormat format) {
  step = std::abs(step);
  if (!(step > 0.0) || !std::isfinite(step)) step = std::abs(value) > 0.0 ? std::abs(value) : 1.0;
  if (std::abs(value) < 1e-9 * step) return "0";  // also turns −0 and rounding noise into "0"
  char buf[64];
  const double a = std::abs(value);
  const bool exponent =
      format == TickFormat::kAuto ? (a >= 1e5 || a < 1e-4) : format == TickFormat::kExponent;
  if (exponent) {
    // Significant digits the step resolves (at least one).
    const int digits = std::max(0, static_cast<int>(std::floor(std::log10(a) + 1e-9)) -
                                       static_cast<int>(std::floor(std::log10(step) + 1e-9)));
    std::snprintf(buf, sizeof buf, "%.*e", std::min(digits, 15), value);
    std::string s(buf);
    // Trim the mantissa's trailing zeros and the exponent's '+' and leading zeros: 2.50e-05 → 2.5e-5.
    const std::size_t e = s.find('e');
    std::string mant = s.substr(0, e), ex = s.substr(e + 1);
    if (mant.find('.') != std::string::npos) {
      while (mant.back() == '0') mant.pop_back();
      if (mant.back() == '.') mant.pop_back();
    }
    const bool neg = ex[0] == '-';
    ex = ex.substr(ex[0] == '-' || ex[0] == '+' ? 1 : 0);
    while (ex.size() > 1 && ex[0] == '0') ex.erase(0, 1);
    return mant + "e" + (neg ? "-" : "") + ex;
  }
  const int decimals = std::clamp(-static_cast<int>(std::floor(std::log10(step) + 1e-9)), 0, 12);
  std::snprintf(buf, sizeof buf, "%.*f", decimals, value);
  return buf;
}

std::vector<Tick> linear_ticks(double lo, double hi, int target, double min_step) {
  std::vector<Tick> out;
  if (!(hi > lo) || !std::isfinite(lo) || !std::isfinite(hi)) return out;
  const double step = std::max(nice_step(hi - lo, target), std::isfinite(min_step) ? min_step : 0.0);
  const double eps = 1e-9 * step;
  // Integer multiples (k·step, not accumulated sums), so labels are exact.
  for (double k = std::ceil((lo - eps) / step); k * step <= hi + eps; k += 1.0)
    out.push_back({k * step, "", true});
  double max_abs = 0.0;
  for (const Tick& t : out) max_abs = std::max(max_abs, std::abs(t.value));
  const TickFormat format = axis_format(max_abs);
  for (Tick& t : out) t.label = format_tick(t.value, step, format);
  return out;
}

std::vector<Tick> log_ticks(double lo, double hi, int target) {
  std::vector<Tick> out;
  if (!(lo > 0.0) || !(hi > lo) || !std::isfinite(hi)) return out;
  const double a = std::log10(lo), b = std::log10(hi);
  const double eps = 1e-9;
  const int d0 = static_cast<int>(std::floor(a + eps)), d1 = static_cast<int>(std::ceil(b - eps));
  const double decades = b - a;
  const auto inside = [&](double v) { return v >= lo * (1 - 1e-9) && v <= hi * (1 + 1e-9); };
  if (decades > 2.0) {
    // Labelled decades, every k-th one when there are many.
    const int every = std::max(1, static_cast<int>(std::ceil(decades / std::max(target, 1))));
    for (int d = d0; d <= d1; ++d) {
      const double v = std::pow(10.0, d);
      if (inside(v) && d % every == 0) out.push_back({v, "", true});
      if (every == 1 && decades <= 6.0)  // minor ticks 2…9 while they are not too dense
        for (int m = 2; m <= 9; ++m)
          if (inside(m * v)) out.push_back({m * v, "", false});
    }
  } else {
    // Few decades: 1, 2, 5 labelled, the other digits as minor ticks.
    for (int d = d0; d <= d1; ++d) {
      const double v = std::pow(10.0, d);
      for (int m = 1; m <= 9; ++m) {
        const double t = m * v;
        if (!inside(t)) continue;
        const bool major = m == 1 || m == 2 || m == 5;
        out.push_back({t, "", major});
      }
    }
    const auto majors = std::count_if(out.begin(), out.end(), [](const Tick& t) { return t.major; });
    if (majors < 2) {  // a narrow range: linear ticks serve better, labelled by their step
      out.clear();
      for (const Tick& t : linear_ticks(lo, hi, target))
        if (t.value > 0.0) out.push_back(t);
      return out;
    }
  }
  std::sort(out.begin(), out.end(), [](const Tick& p, const Tick& q) { return p.value < q.value; });
  // One format for the axis: exponent form for all labels if the smallest or largest needs it.
  double lo_label = std::numeric_limits<double>::infinity(), hi_label = 0.0;
  for (const Tick& t : out)
    if (t.major) lo_label = std::min(lo_label, t.value), hi_label = std::max(hi_label, t.value);
  const TickFormat format = hi_label >= 1e5 || lo_label < 1e-3 ? TickFormat::kExponent : TickFormat::kFixed;
  for (Tick& t : out)
    if (t.major) t.label = format_tick(t.value, t.value, format);
  return out;
}

double AxisRange::to_axis(double v) const {
  if (!std::isfinite(v)) return std::numeric_limits<double>::quiet_NaN();
  if (scale == Scale::kLinear) return v;
  return v > 0.0 ? std::log10(v) : std::numeric_limits<double>::quiet_NaN();
}

AxisRange fit_axis(const Axis& axis, const std::vector<double>& values) {
  AxisRange r;
  r.scale = axis.scale;
  const bool log = axis.scale == Scale::kLog;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (double v : values) {
    const double t = r.to_axis(v);
    if (std::isfinite(t)) lo = std::min(lo, t), hi = std::max(hi, t);
  }
  if (!(hi >= lo)) lo = 0.0, hi = 1.0;  // no data: [0, 1] (or [1, 10] on a log axis)
  double span = hi - lo;
  if (span <= 0.0) {
    // One value: a unit around it (a decade on a log axis, ±10 % of the value otherwise).
    span = log ? 1.0 : (lo != 0.0 ? 0.2 * std::abs(lo) : 1.0);
    lo -= 0.5 * span, hi += 0.5 * span;
  } else {
    lo -= axis.margin * span, hi += axis.margin * span;
  }
  r.lo = log ? std::pow(10.0, lo) : lo;
  r.hi = log ? std::pow(10.0, hi) : hi;
  if (axis.min && (!log || *axis.min > 0.0)) r.lo = *axis.min;
  if (axis.max && (!log || *axis.max > 0.0)) r.hi = *axis.max;
  if (!(r.hi > r.lo)) r.hi = log ? r.lo * 10.0 : r.lo + 1.0;
  return r;
}

}  // namespace ratchet::render
