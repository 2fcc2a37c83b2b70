// Colour maps as anchor tables, interpolated linearly in sRGB (fine at this anchor density: the
// tables are samples of the published maps every 1/8 and 1/4).
#include "ratchet/render/colormap.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace ratchet::render {

namespace {
using Rgb = std::array<double, 3>;

// matplotlib's viridis (_viridis_data), entries 0, 32, 64, …, 224, 255.
constexpr std::array<Rgb, 9> kViridis{{{0.267004, 0.004874, 0.329415},
                                       {0.282623, 0.140926, 0.457517},
                                       {0.229739, 0.322361, 0.545706},
                                       {0.172719, 0.448791, 0.557885},
                                       {0.127568, 0.566949, 0.550556},
                                       {0.157851, 0.683765, 0.501686},
                                       {0.369214, 0.788888, 0.382914},
                                       {0.678489, 0.863742, 0.189503},
                                       {0.993248, 0.906157, 0.143936}}};
// Moreland (2009), "Diverging color maps for scientific visualization": cool–warm at 0, ¼, ½, ¾, 1.
constexpr std::array<Rgb, 5> kCoolWarm{{{0.230, 0.299, 0.754},
                                        {0.552, 0.690, 0.996},
                                        {0.865, 0.865, 0.865},
                                        {0.958, 0.604, 0.482},
                                        {0.706, 0.016, 0.150}}};

template <std::size_t N>
Color sample(const std::array<Rgb, N>& table, double t) {
  if (!(t > 0.0)) t = 0.0;  // NaN too
  t = std::min(t, 1.0);
  const double x = t * (N - 1);
  const std::size_t k = std::min(static_cast<std::size_t>(x), N - 2);
  const double f = x - static_cast<double>(k);
  const auto ch = [&](int c) {
    return static_cast<std::uint8_t>(std::lround(255.0 * ((1.0 - f) * table[k][c] + f * table[k + 1][c])));
  };
  return {ch(0), ch(1), ch(2)};
}
}  // namespace

Color colormap(Colormap map, double t) {
  return map == Colormap::kViridis ? sample(kViridis, t) : sample(kCoolWarm, t);
}

}  // namespace ratchet::render
