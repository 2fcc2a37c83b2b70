// The tracked contacts of a run (tracked.csv) as histories, and how a contact slides over a span
// of time: forward and back, in one direction with sticking between (slip-stick), or not at all.
// Used by `ratchet inspect` (a contact's whole history) and `ratchet figures` (fig3b–d: one cycle).
#pragma once

#include <string>
#include <vector>

#include "rundir/run_dir.h"

namespace ratchet::app {

struct TrackedSample {
  double t_over_t0, fn, ft, xi;
  int cycle;
  bool sliding;
  bool formed;  ///< the contact's memory started again since the sample before (tracked.csv `formed`)
};

/// How a contact's plastic slip moved between two instants: the sums of ξ's rises and falls between
/// samples (not across a break of the contact, where ξ started again: that is memory lost, not
/// slip), and the fraction of the samples at the Coulomb limit.
struct SlipTally {
  double forward = 0.0, back = 0.0, net = 0.0, sliding_fraction = 0.0;
  int samples = 0, breaks = 0;
  double total() const { return forward + back; }
};

enum class SlipMode {
  kSticks,       ///< never at the Coulomb limit, or no slip
  kForwardBack,  ///< slides both ways, each at least a tenth of the slip
  kSlipStick,    ///< slides in one direction and sticks in between
};
SlipMode slip_mode(const SlipTally& s);

struct TrackedHistory {
  int i = 0, j = 0;
  std::vector<TrackedSample> samples;
  SlipTally all;  ///< over every sample
  double net_per_cycle = 0.0;
  int cycles = 0;
  /// The tally of the samples with from ≤ t/t0 ≤ to.
  SlipTally between(double from, double to) const;
};

/// tracked.csv's contacts, in the order of their first rows.
std::vector<TrackedHistory> read_tracked(const RunDir& run);

}  // namespace ratchet::app
