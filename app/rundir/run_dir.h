// Reading a run directory back (for `ratchet figures`, `ratchet render`, `ratchet inspect`): its
// scene (from run.json's scene text), its CSV tables by column name, and Frames of its cycle ends.
#pragma once

#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "ratchet/sim/frame.h"
#include "scene/scene_file.h"

namespace ratchet::app {

/// A CSV table of a run: '#' lines skipped, the first other line the column names.
class CsvTable {
 public:
  /// Reads `path`; throws UsageError (exit 2) naming the file if it is missing or has no header.
  static CsvTable read(const std::filesystem::path& path);
  std::size_t size() const { return rows_.size(); }
  bool has(const std::string& column) const;
  /// The index of a column; throws UsageError naming the file and the column.
  std::size_t col(const std::string& column) const;
  /// The number in a cell (NaN when empty); a cell that is not a number throws UsageError with
  /// the file, line and column. A row with the wrong number of fields throws at read(), except a
  /// torn last line (no newline yet: a running run's table).
  double num(std::size_t row, std::size_t col) const;
  const std::string& text(std::size_t row, std::size_t col) const { return rows_[row][col]; }
  /// A whole column as numbers.
  std::vector<double> column(const std::string& name) const;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  std::vector<std::string> columns_;
  std::vector<std::vector<std::string>> rows_;
  std::vector<std::size_t> lines_;  ///< each row's line number in the file
};

/// The unescaped value of a string field of run.json ("" when absent).
std::string json_string_field(const std::string& json, const std::string& key);

/// What a run's cycles.csv says about ratcheting: the rate is the least-squares slope of γ_N
/// against N over the second half of the cycles (N ≥ N_max / 2, N ≥ 1) [choice].
struct RateReading {
  double rate = std::numeric_limits<double>::quiet_NaN();
  int cycles = 0;
  double gamma = std::numeric_limits<double>::quiet_NaN();  ///< γ at the last cycle
  double phi0 = std::numeric_limits<double>::quiet_NaN(), phi = std::numeric_limits<double>::quiet_NaN();
  double z0 = std::numeric_limits<double>::quiet_NaN(), z = std::numeric_limits<double>::quiet_NaN();
};
RateReading ratchet_rate(const CsvTable& cycles);

class RunDir {
 public:
  /// Opens a run directory: run.json must be there and hold the scene text. Throws UsageError.
  explicit RunDir(std::filesystem::path dir);
  const std::filesystem::path& dir() const { return dir_; }
  const SceneFile& scene() const { return *scene_; }
  bool has(const std::string& file) const;
  /// A table of the run (cached). Throws UsageError if it is missing.
  const CsvTable& table(const std::string& file) const;
  /// The cycle numbers N of cycle_grains.csv (sorted).
  std::vector<int> frame_cycles() const;
  /// The Frame at the end of cycle N, from cycle_grains.csv and cycle_contacts.csv (contacts carry
  /// dξ over cycle N). Throws UsageError when the run has no such cycle.
  Frame cycle_frame(int n) const;
  /// run.json's status: "running" (also a run killed before its end), "completed", "stopped after
  /// stage", "failed: …".
  const std::string& status() const { return status_; }
  /// For the commands that read a run: one line on stderr when its status is "running", saying
  /// that its tables hold what it wrote up to its last checkpoint, or "failed: …", saying so. True
  /// when it said so.
  bool warn_if_unfinished(const char* command) const;
  /// Whether the run's scene gives any contact a Coulomb limit (Frame::friction).
  bool friction() const;
  /// The grain ids of the central strain set (run.json; empty when it has none).
  const std::vector<int>& strain_set() const { return strain_set_; }
  /// p0, μ and t0 of the scene's protocol (NaN when absent).
  double p0() const;
  double mu() const;
  double t0() const;

 private:
  std::filesystem::path dir_;
  std::unique_ptr<SceneFile> scene_;
  std::shared_ptr<const std::vector<ConvexPolygon>> shapes_;
  std::vector<int> strain_set_;  ///< run.json's strain_set ids (empty when it has none)
  std::string status_;
  mutable std::map<std::string, CsvTable> tables_;
};

}  // namespace ratchet::app
