// The accuracy study (app/commands/accuracy, `ratchet bench accuracy`): its pure helpers on
// synthetic data, and a small, fast version of the study on paper_small.toml (issue 7, §4): the
// error shrinks as dt shrinks at the order this model shows, the reference is the most accurate
// point, the Pareto front is non-dominated, skins change nothing, a second invocation reuses the
// cached settings.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "commands/accuracy/study.h"
#include "commands/commands.h"

namespace acc = ratchet::app::accuracy;
using ratchet::IntegratorKind;

namespace {

/// Is point i dominated by point j (cost and error no larger, one strictly smaller)?
bool dominates(const std::vector<double>& c, const std::vector<double>& e, std::size_t j, std::size_t i) {
  return c[j] <= c[i] && e[j] <= e[i] && (c[j] < c[i] || e[j] < e[i]);
}

}  // namespace

TEST_CASE("pareto_front keeps exactly the non-dominated points, by increasing cost", "[app][accuracy]") {
  //                              0    1    2    3    4    5     6    7
  const std::vector<double> cost{1.0, 2.0, 3.0, 4.0, 2.5, 0.5, NAN, 3.0};
  const std::vector<double> err{0.5, 0.2, 0.3, 0.01, 0.2, 0.9, 0.0, 0.1};
  // 2 is beaten by 1 (cheaper, smaller error), 4 by 1 (same error, cheaper); 6 has no cost; 7
  // beats 2 at equal cost.
  CHECK(acc::pareto_front(cost, err) == std::vector<int>{5, 0, 1, 7, 3});
  const std::vector<int> front = acc::pareto_front(cost, err);
  for (const int i : front)
    for (std::size_t j = 0; j < cost.size(); ++j)
      if (std::isfinite(cost[j])) CHECK_FALSE(dominates(cost, err, j, static_cast<std::size_t>(i)));
  CHECK(acc::pareto_front({}, {}).empty());
  CHECK(acc::pareto_front({1.0, 1.0}, {0.5, 0.5}) == std::vector<int>{0});  // a duplicate adds nothing
}

TEST_CASE("successive_orders recovers the order of a power law without a reference", "[app][accuracy]") {
  for (const double p : {1.0, 2.0, 5.0}) {
    std::vector<double> x;
    for (double dt = 0.1; dt > 0.005; dt /= 2) x.push_back(3.0 + 7.0 * std::pow(dt, p));
    for (const double q : acc::successive_orders(x)) CHECK(q == Approx(p).epsilon(1e-6));
  }
  CHECK(std::isnan(acc::successive_orders({1.0, 1.0, 1.0})[0]));
}

TEST_CASE("parse_tolerance reads percentages and fractions, refuses the rest", "[app][accuracy]") {
  CHECK(acc::parse_tolerance("1%") == Approx(0.01));
  CHECK(acc::parse_tolerance("0.5 %") == Approx(0.005));
  CHECK(acc::parse_tolerance("0.02") == Approx(0.02));
  // 100 % or more bounds nothing: "5" was surely meant as 5 %.
  for (const char* bad : {"", "%", "abc", "-1%", "0", "1%%", "nan", "5", "1", "100%", "150%"})
    CHECK_THROWS_AS(acc::parse_tolerance(bad), ratchet::app::UsageError);
}

// The CI version of the study: paper_small.toml (64 grains), K = 2 cycles after a 50 t_s hold, the
// dt sweep (0.1 … 0.00625, both integrators) at t0 = 25, the t0 sweep 25, 50, skins 0.02, 0.1, 0.3,
// and the reference (Gear-5 at dt = 0.00625, t0 = 50) checked against a run at half its dt, 0.003125. About 6
// s of CPU. One test case without SECTIONs: Catch2 would run the study again for each section.
TEST_CASE("the accuracy study on paper_small: convergence, reference, front, skins, cache",
          "[app][accuracy]") {
  const std::filesystem::path dir = RATCHET_ACCURACY_TEST_DIR;
  std::filesystem::remove_all(dir);
  acc::Options o;
  o.scene = std::string(RATCHET_SCENES_DIR) + "/paper_small.toml";
  o.out = dir.string();
  o.cycles = 2;
  o.hold = 50.0;
  o.t0s = {25.0, 50.0};
  o.verify_reference = true;
  std::FILE* log = std::fopen((dir.string() + ".log").c_str(), "w");
  REQUIRE(log);
  const acc::Study st = acc::run_study(o, log);
  acc::write_report(st);
  std::fclose(log);
  for (const acc::Row& r : st.rows) {
    INFO(r.outcome.setting.label() << ": " << r.outcome.failure);
    REQUIRE(r.outcome.ok);
    CHECK_FALSE(r.outcome.cached);
  }
  const acc::Outcome& ref = st.rows[static_cast<std::size_t>(st.reference)].outcome;
  CHECK(ref.setting == acc::Setting{IntegratorKind::kGear5, 0.00625, 50.0, 0.1});
  REQUIRE(ref.dxi.size() > 50);  // the ratchet field has contacts to compare

  {  // the error shrinks as dt halves, at first order for both integrators
    // Both integrators are high-order for smooth forces (tests/sim/world/test_integrators.cpp:
    // Gear-5 ≈ 5, Verlet ≈ 2 on a contact oscillator), but in this packing the force history is not
    // smooth: the tangential spring is advanced by a forward-Euler step inside the contact law
    // (ξ* = ξ_e + v_t dt, sim/contact/contact_law.h, the paper's Eq. 1 as usually read), Coulomb
    // sliding switches on and off at a threshold, and contacts open and close within a step. Each
    // is an O(dt) error per unit time, so γ_K converges at first order whatever the integrator.
    // Measured here: Gear-5 0.74, 0.92, 0.94; Verlet 0.98, 0.97, 0.99 (orders from successive
    // halvings). The margin [0.5, 1.5] for each and [0.7, 1.3] for the mean says "first order":
    // an integrator stuck at a constant error (order 0) or a second-order one fails it.
    for (const IntegratorKind k : {IntegratorKind::kGear5, IntegratorKind::kVerlet}) {
      std::vector<double> gamma, err;
      for (const double dt : st.grid.dts) {
        const acc::Row* r = st.find(acc::Setting{k, dt, st.grid.dt_sweep_t0, 0.1});
        REQUIRE(r);
        gamma.push_back(r->outcome.gamma_k());
        err.push_back(r->vs_dt_reference.gamma);
      }
      INFO(acc::integrator_name(k));
      // The error against Gear-5 at the smallest dt (same t0) shrinks at every halving.
      for (std::size_t i = 0; i + 2 < err.size(); ++i) CHECK(err[i + 1] < err[i]);
      const std::vector<double> p = acc::successive_orders(gamma);
      REQUIRE(p.size() == 3);
      double mean = 0.0;
      for (const double q : p) {
        CHECK(q > 0.5);
        CHECK(q < 1.5);
        mean += q / static_cast<double>(p.size());
      }
      CHECK(mean > 0.7);
      CHECK(mean < 1.3);
    }
  }

  {  // the reference is the most accurate point of the grid
    // Against a run at half its dt, the reference is closer than any other setting, in every
    // measured quantity: γ_K, Φ_K, Δγ_K, mean |f_n| and the ratchet field.
    REQUIRE(st.verify);
    REQUIRE(st.verify->ok);
    REQUIRE(st.reference_vs_verify);
    const acc::Errors& e_ref = *st.reference_vs_verify;
    for (const acc::Row& r : st.rows) {
      if (&r == &st.rows[static_cast<std::size_t>(st.reference)]) continue;
      const acc::Errors e = acc::compare(r.outcome, *st.verify);
      INFO(r.outcome.setting.label());
      CHECK(e_ref.gamma < e.gamma);
      CHECK(e_ref.phi < e.phi);
      CHECK(e_ref.dgamma < e.dgamma);
      CHECK(e_ref.fn < e.fn);
      CHECK(e_ref.xi < e.xi);
    }
    // And it is converged: within 0.1 % of the finer run in γ_K (measured 0.008 %).
    CHECK(e_ref.gamma < 1e-3);
  }

  {  // the Pareto front is non-dominated and complete; the recommendation is the cheapest within tolerance
    std::vector<double> cost, err;
    for (const acc::Row& r : st.rows)
      cost.push_back(r.outcome.seconds_per_cycle()), err.push_back(r.vs_reference.gamma);
    REQUIRE(st.front.size() >= 2);
    for (std::size_t i = 0; i < st.rows.size(); ++i) {
      INFO(st.rows[i].outcome.setting.label());
      CHECK(st.rows[i].on_front ==
            (std::find(st.front.begin(), st.front.end(), static_cast<int>(i)) != st.front.end()));
      bool dominated = false;
      for (std::size_t j = 0; j < st.rows.size(); ++j) dominated = dominated || dominates(cost, err, j, i);
      // On the front: beaten by nobody. Off it: beaten by somebody, or a duplicate of a front point.
      if (st.rows[i].on_front)
        CHECK_FALSE(dominated);
      else {
        bool duplicate = false;
        for (const int f : st.front)
          duplicate = duplicate || (cost[static_cast<std::size_t>(f)] == cost[i] &&
                                    err[static_cast<std::size_t>(f)] == err[i]);
        CHECK((dominated || duplicate));
      }
    }
    // By increasing cost, decreasing error; the reference (error 0) is on it.
    for (std::size_t k = 0; k + 1 < st.front.size(); ++k) {
      CHECK(cost[static_cast<std::size_t>(st.front[k])] <= cost[static_cast<std::size_t>(st.front[k + 1])]);
      CHECK(err[static_cast<std::size_t>(st.front[k])] > err[static_cast<std::size_t>(st.front[k + 1])]);
    }
    CHECK(st.rows[static_cast<std::size_t>(st.reference)].on_front);
    REQUIRE(st.recommended >= 0);
    CHECK(err[static_cast<std::size_t>(st.recommended)] <= st.tolerance);
    for (std::size_t i = 0; i < st.rows.size(); ++i)
      if (err[i] <= st.tolerance) CHECK(cost[i] >= cost[static_cast<std::size_t>(st.recommended)]);
    // The recommendation is on the front (the cheapest point within a tolerance always is).
    CHECK(st.rows[static_cast<std::size_t>(st.recommended)].on_front);
  }

  {  // the skin changes the cost, not the result
    int n = 0;
    for (const acc::Row& r : st.rows) {
      if (!r.in_skin_sweep) continue;
      ++n;
      const acc::Row* base = st.find(
          acc::Setting{r.outcome.setting.integrator, r.outcome.setting.dt, r.outcome.setting.t0, 0.1});
      REQUIRE(base);
      CHECK(r.outcome.state_hash == base->outcome.state_hash);
      CHECK(r.vs_reference.gamma == base->vs_reference.gamma);
      CHECK(r.vs_reference.xi == base->vs_reference.xi);
    }
    CHECK(n == 3);
  }

  {  // a second invocation reuses every setting and reports the same
    std::FILE* quiet = std::fopen((dir.string() + ".log2").c_str(), "w");
    REQUIRE(quiet);
    const acc::Study again = acc::run_study(o, quiet);
    std::fclose(quiet);
    REQUIRE(again.rows.size() == st.rows.size());
    REQUIRE(again.verify);
    CHECK(again.verify->cached);
    for (std::size_t i = 0; i < st.rows.size(); ++i) {
      CHECK(again.rows[i].outcome.cached);
      CHECK(again.rows[i].outcome.gamma == st.rows[i].outcome.gamma);
      CHECK(again.rows[i].outcome.seconds == st.rows[i].outcome.seconds);
      CHECK(again.rows[i].outcome.dxi == st.rows[i].outcome.dxi);
    }
    CHECK(again.front == st.front);
    CHECK(again.recommended == st.recommended);
    CHECK(again.prepare_seconds == 0.0);  // the prepared sample came from the cache too
  }

  for (const char* f : {"accuracy.csv", "accuracy.md", "pareto.png", "pareto.csv"})
    CHECK(std::filesystem::file_size(dir / f) > 100);
}
