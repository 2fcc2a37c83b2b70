// The experiment's measurements and tables (commands/experiment.h).
#include "commands/experiment.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <set>

#include "commands/commands.h"
#include "io/text.h"
#include "ratchet/sim/measure/packing.h"

namespace ratchet::app {

using namespace io::text;

const char* const kSeriesHeader =
    "# units: t in t_s; stresses in k_n (sigma1 vertical, sigma2 horizontal: applied; sigma_<wall>: "
    "measured, "
    "the grains' push over the wall length); width, height in l; gamma, eps_v dimensionless (tension "
    "positive); "
    "ke in k_n l^2 per grain: the kinetic energy of the grains and of the stress-controlled walls over the "
    "number of grains (the rest criterion's)\n"
    "step,t,stage,cycle,sigma1,sigma2,p,q,sigma_bottom,sigma_top,sigma_left,sigma_right,width,height,gamma,"
    "eps_v,"
    "phi,Z,n_s,ke\n";
const char* const kCyclesHeader =
    "# one row per cycle at its boundary, the unloaded state (sigma1 = p0) at phase 0; N = 0 is the start of "
    "cycling. gamma_N, eps_v: "
    "strain of the central set since then; dgamma = gamma_N - gamma_(N-1); n_s_mean: n_s averaged over the "
    "cycle\n"
    "# units: t in t_s; sigma1 in k_n; width, height in l; the others dimensionless\n"
    "step,N,t,sigma1,gamma,dgamma,eps_v,phi,Z,n_s,n_s_mean,width,height\n";
const char* const kCycleContactsHeader =
    "# every contact at the end of cycle N (N = 0: start of cycling). j: the other grain or the wall's side; "
    "x, y "
    "in l; fn, ft in k_n l; xi = xi_total - xi_elastic, the plastic slip (l); dxi = xi - xi at the end of "
    "cycle "
    "N-1 (empty if the contact did not exist then, or opened and closed again since: its memory started "
    "again)\n"
    "step,N,i,j,x,y,nx,ny,fn,ft,xi,dxi,sliding\n";
const char* const kTrackedHeader =
    "# tracked contacts, sampled through the cycles; t in t_s; t_over_t0: time in the cycling stage / t0; "
    "sigma1 in k_n; fn, ft in k_n l; xi_* in l; formed: 1 when the contact opened and closed again since its "
    "row before (its memory, xi, started again), else 0\n"
    "step,t,cycle,t_over_t0,i,j,sigma1,fn,ft,xi_elastic,xi_total,xi,sliding,formed\n";

const char* const kCycleGrainsHeader =
    "# every grain at the end of cycle N (N = 0: start of cycling): centroid x, y in l, angle in rad, and "
    "the "
    "displacement ux, uy (l) and rotation (rad) since the start of cycling\n"
    "step,N,i,x,y,angle,ux,uy,rotation\n";

namespace {

void put_num(std::string& out, double v) {
  out += ',';
  if (std::isfinite(v)) append17(out, v);
}

// A byte writer and reader for the saved state.
struct Bytes {
  std::vector<std::uint8_t> out;
  template <class T>
  void put(const T& v) {
    const auto* p = reinterpret_cast<const std::uint8_t*>(&v);
    out.insert(out.end(), p, p + sizeof(T));
  }
};
struct Read {
  std::span<const std::uint8_t> in;
  std::size_t at = 0;
  bool ok = true;
  template <class T>
  void get(T& v) {
    if (at + sizeof(T) > in.size()) {
      ok = false;
      return;
    }
    std::memcpy(&v, in.data() + at, sizeof(T));
    at += sizeof(T);
  }
};

}  // namespace

Experiment::Experiment(const SceneFile& file, Protocol protocol)
    : file_(&file), protocol_(std::move(protocol)) {
  const OutputDef& o = file.output;
  want_strain_ = o.series_every > 0 || o.cycles;
  want_packing_ = o.series_every > 0 || o.cycles;
  tracked_ = o.track;
}

bool Experiment::cycling() const {
  return !protocol_.done() && protocol_.stage().kind == StageKind::kCycle;
}

bool Experiment::can_checkpoint() const {
  // Samples of the selection window live in memory only; the window's first step is fine (resume
  // retakes that sample, see restore()).
  return !(cycling() && !tracked_chosen_ && !window_.empty() && window_.begin()->second.size() > 1);
}

std::int64_t Experiment::track_interval() const {
  const std::int64_t spc = protocol_.steps_per_cycle();
  return std::max<std::int64_t>(1, spc / std::max(1, file_->output.track_samples_per_cycle));
}

std::vector<Vec2> Experiment::positions(const World& world) const {
  std::vector<Vec2> p(static_cast<std::size_t>(world.grain_count()));
  for (int i = 0; i < world.grain_count(); ++i) p[static_cast<std::size_t>(i)] = world.position(i);
  return p;
}

std::vector<std::pair<std::uint64_t, double>> Experiment::xi_by_key(const World& world) const {
  std::vector<std::pair<std::uint64_t, double>> out;
  // Grain–wall contacts too (j = −1 − side): without wall friction their slip stays 0.
  world.for_each_contact(
      [&](const ContactView& c) { out.emplace_back(pair_key(c.i, c.j), c.plastic_slip()); });
  std::sort(out.begin(), out.end());
  return out;
}

void Experiment::start(const World& world, ExperimentRows& out) {
  if (cycling() && protocol_.stage_steps(world) == 0 && !has_reference_) begin_cycling(world, out);
  if (file_->output.series_every > 0 && world.step_count() % file_->output.series_every == 0)
    series_row(world, out);
}

void Experiment::contacts_ended(const std::vector<std::uint64_t>& keys) {
  // A contact whose memory started again has no slip over the cycle (ξ_N − ξ_{N−1} would be the
  // memory lost), and its next tracked sample is marked, so that its change is not taken for slip.
  if (keys.empty()) return;
  std::erase_if(xi_cycle_start_,
                [&](const auto& e) { return std::binary_search(keys.begin(), keys.end(), e.first); });
  for (const std::uint64_t key : keys) {
    if (!tracked_chosen_) {
      last_xi_.erase(key);
      reformed_.insert(key);
    } else if (std::find(tracked_.begin(), tracked_.end(),
                         std::pair(static_cast<int>(key >> 32), static_cast<int>(key & 0xffffffffu))) !=
               tracked_.end()) {
      reformed_.insert(key);
    }
  }
}

ProtocolEvents Experiment::after_step(World& world, ExperimentRows& out) {
  contacts_ended(world.take_ended_contacts());
  // Samples of the cycling stage first: they read the stage's time, before the protocol moves on.
  if (cycling() && protocol_.stage_steps(world) % track_interval() == 0) {
    sample_tracked(world, out);
    if (file_->output.cycles) {
      ns_sum_ += measure_packing(world).sliding_fraction;
      ++ns_count_;
    }
  }
  const ProtocolEvents ev = protocol_.after_step(world);
  if (ev.failed) return ev;
  if (ev.cycle_end) cycle_end(world, ev.cycles_done, out);
  if (ev.stage_done) {
    last_completed_ = protocol_.def().stages[static_cast<std::size_t>(ev.completed_stage)].name;
    if (cycling()) begin_cycling(world, out);
  }
  if (file_->output.series_every > 0 && world.step_count() % file_->output.series_every == 0)
    series_row(world, out);
  return ev;
}

void Experiment::begin_cycling(const World& world, ExperimentRows& out) {
  reformed_.clear();  // the contacts that ended before: their first samples have no row before
  has_reference_ = true;
  reference_ = positions(world);
  reference_angle_.resize(reference_.size());
  for (int i = 0; i < world.grain_count(); ++i)
    reference_angle_[static_cast<std::size_t>(i)] = world.angle(i);
  gauge_.reset();
  if (want_strain_) {
    const PackingReading pk = measure_packing(world);
    const Vec2 centre(world.wall(WallSide::kLeft).position + 0.5 * pk.width,
                      world.wall(WallSide::kBottom).position + 0.5 * pk.height);
    // The set: centroids within the radius, rattlers left out [choice]. A grain with fewer than two
    // grain–grain contacts carries no load and can drift through its pore at constant velocity
    // (nothing damps it); in the set, such a drift reads as a steady strain of the packing.
    std::vector<int> contacts(reference_.size(), 0);
    world.for_each_contact([&](const ContactView& c) {
      if (c.wall >= 0) return;
      ++contacts[static_cast<std::size_t>(c.i)], ++contacts[static_cast<std::size_t>(c.j)];
    });
    std::vector<int> ids;
    rattlers_ = 0;
    for (std::size_t i = 0; i < reference_.size(); ++i) {
      if ((reference_[i] - centre).norm() > file_->measure.strain_radius) continue;
      if (contacts[i] < file_->measure.min_contacts) {
        ++rattlers_;
        continue;
      }
      ids.push_back(static_cast<int>(i));
    }
    Result<StrainGauge> g = StrainGauge::create_from_ids(reference_, std::move(ids));
    // A scene value the packing turned out not to allow: a bad scene (exit 2), named with its key.
    if (!g)
      throw UsageError(file_->path + ": cannot measure strain at the start of cycling: " + g.error() +
                       " (measure.strain_radius = " + format("%g", file_->measure.strain_radius) +
                       ", min_contacts = " + std::to_string(file_->measure.min_contacts) + ")");
    gauge_ = std::move(g).value();
  }
  cycle_ = 0;
  last_gamma_ = 0.0;
  ns_sum_ = 0.0, ns_count_ = 0;
  tracked_ = file_->output.track;
  tracked_chosen_ = file_->output.track_auto == 0;
  window_.clear(), slip_score_.clear(), last_xi_.clear();
  xi_cycle_start_.clear();  // no dξ at N = 0
  cycle_end(world, 0, out);
  sample_tracked(world, out);
}

void Experiment::cycle_end(const World& world, int n, ExperimentRows& out) {
  cycle_ = n;
  const std::int64_t step = world.step_count();
  const std::vector<std::pair<std::uint64_t, double>> xi_now = xi_by_key(world);
  if (file_->output.cycles || want_strain_) {
    const PackingReading pk = measure_packing(world);
    const StrainReading sr = gauge_ ? gauge_->measure(positions(world)) : StrainReading{};
    const double dgamma = n == 0 ? 0.0 : sr.gamma - last_gamma_;
    if (file_->output.cycles) {
      out.cycles += std::to_string(step) + ',' + std::to_string(n);
      put_num(out.cycles, world.time());
      // The applied σ1 of this state, by its cycling stage's formula at a cycle boundary (p0 at
      // phase 0). The last cycle's end comes after the protocol has moved on to the next stage.
      const int now = protocol_.state().stage;
      const bool cycling = !protocol_.done() && protocol_.stage().kind == StageKind::kCycle;
      put_num(out.cycles,
              cycling ? protocol_.sigma1_at(protocol_.stage_time(world)) : protocol_.sigma1_in(now - 1, 0.0));
      for (const double v :
           {sr.gamma, n == 0 ? std::nan("") : dgamma, sr.volumetric, pk.phi, pk.coordination,
            pk.sliding_fraction, ns_count_ > 0 ? ns_sum_ / ns_count_ : std::nan(""), pk.width, pk.height})
        put_num(out.cycles, v);
      out.cycles += '\n';
    }
    last_gamma_ = sr.gamma;
    last_phi_ = pk.phi;
  }
  if (file_->output.cycle_contacts) {
    const std::string head = std::to_string(step) + ',' + std::to_string(n) + ',';
    world.for_each_contact([&](const ContactView& c) {
      std::string& o = out.cycle_contacts;
      o += head + std::to_string(c.i) + ',';
      o += c.wall >= 0 ? std::string(to_string(static_cast<WallSide>(c.wall))) : std::to_string(c.j);
      for (const double v :
           {c.point.x(), c.point.y(), c.normal.x(), c.normal.y(), c.fn, c.ft, c.plastic_slip()})
        put_num(o, v);
      double dxi = std::nan("");
      const std::uint64_t key = pair_key(c.i, c.j);
      auto it = std::lower_bound(xi_cycle_start_.begin(), xi_cycle_start_.end(), std::pair(key, -HUGE_VAL));
      if (it != xi_cycle_start_.end() && it->first == key) dxi = c.plastic_slip() - it->second;
      put_num(o, dxi);
      o += c.sliding ? ",1\n" : ",0\n";
    });
  }
  if (file_->output.cycle_contacts) {
    const std::string head = std::to_string(step) + ',' + std::to_string(n) + ',';
    for (int i = 0; i < world.grain_count(); ++i) {
      std::string& o = out.cycle_grains;
      const auto k = static_cast<std::size_t>(i);
      const Vec2 x = world.position(i), u = x - reference_[k];
      o += head + std::to_string(i);
      for (const double v :
           {x.x(), x.y(), world.angle(i), u.x(), u.y(), world.angle(i) - reference_angle_[k]})
        put_num(o, v);
      o += '\n';
    }
  }
  xi_cycle_start_ = xi_now;
  ns_sum_ = 0.0, ns_count_ = 0;
  if (!tracked_chosen_ && n == file_->output.track_select_cycles) choose_tracked(out);
}

void Experiment::append_sample(std::uint64_t key, const Sample& s, int cycle, std::string& out) const {
  out += std::to_string(s.step);
  put_num(out, s.t);
  out += ',' + std::to_string(cycle);
  put_num(out, s.t_over_t0);
  out += ',' + std::to_string(key >> 32) + ',' + std::to_string(key & 0xffffffffu);
  for (const double v : {s.sigma1, s.fn, s.ft, s.xi_elastic, s.xi_total, s.xi_total - s.xi_elastic})
    put_num(out, v);
  out += s.sliding ? ",1" : ",0";
  out += s.formed ? ",1\n" : ",0\n";
}

void Experiment::sample_tracked(const World& world, ExperimentRows& out) {
  if (tracked_.empty() && file_->output.track_auto == 0) return;
  const double t_stage = protocol_.stage_time(world);
  const StageDef& st = protocol_.stage();
  const std::int64_t spc = protocol_.steps_per_cycle();
  const int cycle = static_cast<int>(protocol_.stage_steps(world) / spc);
  const std::set<std::pair<int, int>> wanted(tracked_.begin(), tracked_.end());
  world.for_each_contact([&](const ContactView& c) {
    if (c.wall >= 0) return;
    const std::uint64_t key = pair_key(c.i, c.j);
    const Sample s{world.step_count(),
                   world.time(),
                   t_stage / st.t0,
                   protocol_.sigma1_at(t_stage),
                   c.fn,
                   c.ft,
                   c.xi_elastic,
                   c.xi_total,
                   c.sliding,
                   cycle,
                   reformed_.erase(key) > 0};  // after the choice it holds tracked contacts only
    if (!tracked_chosen_) {
      window_[key].push_back(s);
      const double xi = c.plastic_slip();
      if (auto it = last_xi_.find(key); it != last_xi_.end()) slip_score_[key] += std::abs(xi - it->second);
      last_xi_[key] = xi;
    } else if (wanted.count({c.i, c.j})) {
      append_sample(key, s, cycle, out.tracked);
    }
  });
}

void Experiment::choose_tracked(ExperimentRows& out) {
  std::set<std::uint64_t> chosen;
  for (const auto& [i, j] : tracked_) chosen.insert(pair_key(i, j));
  std::vector<std::pair<double, std::uint64_t>> ranked;
  for (const auto& [key, score] : slip_score_)
    if (!chosen.count(key) && score > 0.0) ranked.emplace_back(-score, key);
  std::sort(ranked.begin(), ranked.end());
  for (std::size_t r = 0; r < ranked.size() && r < static_cast<std::size_t>(file_->output.track_auto); ++r) {
    const std::uint64_t key = ranked[r].second;
    tracked_.emplace_back(static_cast<int>(key >> 32), static_cast<int>(key & 0xffffffffu));
    chosen.insert(key);
  }
  // The window's rows of the chosen contacts, in step order (then tracked order).
  struct Row {
    std::int64_t step;
    std::size_t order;
    std::uint64_t key;
    const Sample* s;
  };
  std::vector<Row> rows;
  for (std::size_t o = 0; o < tracked_.size(); ++o) {
    const std::uint64_t key = pair_key(tracked_[o].first, tracked_[o].second);
    if (auto it = window_.find(key); it != window_.end())
      for (const Sample& s : it->second) rows.push_back({s.step, o, key, &s});
  }
  std::sort(rows.begin(), rows.end(),
            [](const Row& a, const Row& b) { return std::tie(a.step, a.order) < std::tie(b.step, b.order); });
  // Each row's cycle as taken: at the end of the last cycle the protocol has moved on (no cycles).
  for (const Row& r : rows) append_sample(r.key, *r.s, r.s->cycle, out.tracked);
  tracked_chosen_ = true;
  window_.clear(), slip_score_.clear(), last_xi_.clear();
  // A chosen contact that ended since its last sample keeps its mark for its next row.
  std::erase_if(reformed_, [&](std::uint64_t key) { return chosen.count(key) == 0; });
}

void Experiment::series_row(const World& world, ExperimentRows& out) {
  const double t_stage = protocol_.stage_time(world);
  const double s1 = protocol_.sigma1_at(t_stage), s2 = protocol_.sigma2_at(t_stage);
  const PackingReading pk = measure_packing(world);
  const bool strain = gauge_ && cycling();
  const StrainReading sr = strain ? gauge_->measure(positions(world)) : StrainReading{};
  std::string& o = out.series;
  o += std::to_string(world.step_count());
  put_num(o, world.time());
  o += ',' + (protocol_.done() ? std::string("done") : protocol_.stage().name);
  o += ',' + (cycling() ? std::to_string(protocol_.cycle(world)) : std::string());
  for (const double v : {s1, s2, 0.5 * (s1 + s2), 0.5 * (s1 - s2)}) put_num(o, v);
  for (int k = 0; k < kWallCount; ++k) put_num(o, Protocol::wall_stress(world, static_cast<WallSide>(k)));
  for (const double v :
       {pk.width, pk.height, strain ? sr.gamma : std::nan(""), strain ? sr.volumetric : std::nan(""), pk.phi,
        pk.coordination, pk.sliding_fraction, Protocol::ke_per_grain(world)})
    put_num(o, v);
  o += '\n';
}

FrameHud Experiment::hud(const World& world) const {
  FrameHud h;
  if (protocol_.done()) {
    h.stage = "done";
    return h;
  }
  h.stage = protocol_.stage().name;
  const double t = protocol_.stage_time(world);
  if (cycling()) {
    h.cycle = protocol_.cycle(world);
    h.t_over_t0 = t / protocol_.stage().t0;
    if (gauge_) h.gamma = gauge_->measure(positions(world)).gamma;
  }
  h.sigma1_over_p0 = protocol_.sigma1_at(t) / protocol_.def().p0;
  h.phi = measure_packing(world).phi;
  if (has_reference_) h.reference = "the start of cycling (N = 0)";
  return h;
}

FrameReference Experiment::frame_reference(const World& world) const {
  FrameReference r;
  if (has_reference_) r.positions = reference_, r.angles = reference_angle_;
  r.xi_at_cycle_start = xi_cycle_start_;
  if (gauge_) r.strain_set = gauge_->ids();
  r.hud = hud(world);
  return r;
}

Result<bool> Experiment::continue_after(const std::string& name, const World& world) {
  const int k = protocol_.find_stage(name);
  if (k < 0)
    return Result<bool>::failure("this scene's protocol has no stage '" + name + "' to continue after");
  protocol_.set_state({k + 1, world.step_count(), -1});
  has_reference_ = false;  // start() begins cycling afresh when the next stage cycles
  gauge_.reset();
  last_completed_ = name;
  return true;
}

// [SECTION] state

std::vector<std::uint8_t> Experiment::save() const {
  Bytes b;
  const auto protocol = save_protocol_state(protocol_.state());
  b.out.insert(b.out.end(), protocol.begin(), protocol.end());
  b.put(static_cast<std::uint8_t>(has_reference_));
  b.put(static_cast<std::uint64_t>(reference_.size()));
  for (std::size_t i = 0; i < reference_.size(); ++i)
    b.put(reference_[i].x()), b.put(reference_[i].y()), b.put(reference_angle_[i]);
  const std::vector<int> no_ids;
  const std::vector<int>& ids = gauge_ ? gauge_->ids() : no_ids;
  b.put(static_cast<std::uint64_t>(ids.size()));
  for (const int id : ids) b.put(static_cast<std::int32_t>(id));
  b.put(static_cast<std::int32_t>(cycle_)), b.put(last_gamma_), b.put(last_phi_);
  b.put(static_cast<std::uint64_t>(xi_cycle_start_.size()));
  for (const auto& [k, x] : xi_cycle_start_) b.put(k), b.put(x);
  b.put(static_cast<std::uint64_t>(tracked_.size()));
  for (const auto& [i, j] : tracked_)
    b.put(static_cast<std::int32_t>(i)), b.put(static_cast<std::int32_t>(j));
  b.put(static_cast<std::uint8_t>(tracked_chosen_));
  b.put(static_cast<std::uint64_t>(last_completed_.size()));
  b.out.insert(b.out.end(), last_completed_.begin(), last_completed_.end());
  // Appended later: the tracked contacts whose memory started again since their last sample.
  b.put(static_cast<std::uint64_t>(reformed_.size()));
  for (const std::uint64_t k : reformed_) b.put(k);
  return std::move(b.out);
}

Result<bool> Experiment::restore(std::span<const std::uint8_t> bytes, const World& world) {
  using R = Result<bool>;
  if (bytes.size() < 20) return R::failure("experiment state is truncated");
  // ProtocolState first (20 bytes), then the measurement state.
  const Result<ProtocolState> ps = load_protocol_state(bytes.first(20));
  if (!ps) return R::failure(ps.error());
  if (ps.value().stage < 0 || ps.value().stage > static_cast<int>(protocol_.def().stages.size()))
    return R::failure("checkpoint's protocol stage does not exist in this scene");
  Read r{bytes.subspan(20)};
  std::uint8_t has_ref = 0, chosen = 0;
  std::uint64_t n = 0;
  r.get(has_ref), r.get(n);
  if (!r.ok || n > static_cast<std::uint64_t>(world.grain_count()))
    return R::failure("experiment state is corrupt");
  std::vector<Vec2> ref(n);
  std::vector<double> ang(n);
  for (std::size_t i = 0; i < n; ++i) {
    double x = 0, y = 0;
    r.get(x), r.get(y), r.get(ang[i]);
    ref[i] = Vec2(x, y);
  }
  std::uint64_t nid = 0;
  r.get(nid);
  if (!r.ok || nid > n) return R::failure("experiment state is corrupt");
  std::vector<int> ids(nid);
  for (int& id : ids) {
    std::int32_t v = 0;
    r.get(v);
    id = v;
  }
  std::int32_t cycle = 0;
  double gamma = 0, phi = 0;
  r.get(cycle), r.get(gamma), r.get(phi);
  std::uint64_t m = 0;
  r.get(m);
  if (!r.ok || m > bytes.size()) return R::failure("experiment state is corrupt");
  std::vector<std::pair<std::uint64_t, double>> xi(m);
  for (auto& [k, x] : xi) r.get(k), r.get(x);
  r.get(m);
  if (!r.ok || m > bytes.size()) return R::failure("experiment state is corrupt");
  std::vector<std::pair<int, int>> tracked(m);
  for (auto& [i, j] : tracked) {
    std::int32_t a = 0, b = 0;
    r.get(a), r.get(b);
    i = a, j = b;
  }
  r.get(chosen), r.get(m);
  if (!r.ok || r.at + m > r.in.size()) return R::failure("experiment state is truncated or corrupt");
  last_completed_.assign(reinterpret_cast<const char*>(r.in.data() + r.at), m);
  r.at += m;
  std::set<std::uint64_t> reformed;
  if (r.at < r.in.size()) {  // absent in checkpoints written before it was kept
    r.get(m);
    if (!r.ok || m > r.in.size()) return R::failure("experiment state is corrupt");
    for (std::uint64_t k = 0, key = 0; k < m; ++k) r.get(key), reformed.insert(key);
  }
  if (!r.ok || r.at != r.in.size()) return R::failure("experiment state is truncated or corrupt");

  protocol_.set_state(ps.value());
  has_reference_ = has_ref != 0;
  reference_ = std::move(ref), reference_angle_ = std::move(ang);
  cycle_ = cycle, last_gamma_ = gamma, last_phi_ = phi;
  xi_cycle_start_ = std::move(xi);
  tracked_ = std::move(tracked);
  tracked_chosen_ = chosen != 0;
  gauge_.reset();
  window_.clear(), slip_score_.clear(), last_xi_.clear();
  reformed_ = std::move(reformed);
  ns_sum_ = 0.0, ns_count_ = 0;
  if (has_reference_ && !ids.empty()) {
    Result<StrainGauge> g = StrainGauge::create_from_ids(reference_, std::move(ids));
    if (!g) return R::failure("checkpoint's strain set: " + g.error());
    gauge_ = std::move(g).value();
  }
  // The selection window's first sample (a checkpoint at the start of cycling) is taken again.
  if (cycling() && !tracked_chosen_ && protocol_.stage_steps(world) == 0) {
    ExperimentRows ignored;
    sample_tracked(world, ignored);
  }
  return true;
}

}  // namespace ratchet::app
