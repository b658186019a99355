// The BROAD orientation benchmark (D. Laidig, M. Caruso, A. Cereatti,
// T. Seel, "BROAD — A Benchmark for Robust Inertial Orientation
// Estimation", Data 6(7):72, 2021): one trial file, its error metric and
// the trial groups. Layout and metric: ../shared/data/README.md (BROAD).
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "core/result.hpp"
#include "core/vec.hpp"

namespace imulab::eval {

// One trial, row i at t_i = i / sampling_rate_hz (the files have no time
// vector). Sensor frame: the IMU's axes. opt_quat rotates sensor → ENU and
// is NaN in all four components where the optical tracking was lost.
struct BroadTrial {
  std::string name;  // file stem, "02_undisturbed_slow_rotation_B"
  double sampling_rate_hz = 0.0;
  std::vector<Vec3> gyr_rad_s;
  std::vector<Vec3> acc_mps2;
  std::vector<Vec3> mag_uT;
  std::vector<Quat> opt_quat;
  std::vector<uint8_t> movement;  // 1: the sample counts in the metric
  size_t size() const { return gyr_rad_s.size(); }
};

// The most rows a trial may have: 20 000 000 (19 h at BROAD's 285.7 Hz;
// its trials have 47 000-60 000). A larger one is refused in one line
// before anything is read, so the memory bound (README) stays a number.
constexpr size_t kMaxTrialRows = 20'000'000;

// Bytes a loaded trial holds per row (three Vec3, a Quat and the flag).
constexpr size_t kTrialBytesPerRow = 3 * sizeof(Vec3) + sizeof(Quat) + sizeof(uint8_t);

// Reads one BROAD HDF5 file. Errors name the file and the dataset or
// attribute (missing, wrong shape, rows disagreeing, unsupported type, more
// than kMaxTrialRows). The datasets are read straight into the trial's
// vectors: no second copy of a trial is held while it loads.
Result<BroadTrial> load_broad_trial(const std::string& path);

// The *.hdf5 files of a directory, sorted by name (the trial number first).
Result<std::vector<std::string>> list_broad_trials(const std::string& dir);

// The per-sample error of an estimate against the reference, after the
// benchmark's definition: d = normalise(q_est ⊗ conj(q_ref)), an error in
// the earth frame, split into a rotation about the vertical (heading) and
// the rest (inclination).
struct ErrorAngles {
  double total_deg = 0.0;        // 2·acos(min(|d_w|, 1))
  double heading_deg = 0.0;      // 2·atan(|d_z / d_w|)
  double inclination_deg = 0.0;  // 2·acos(min(sqrt(d_w² + d_z²), 1))
};
ErrorAngles orientation_error(const Quat& est, const Quat& ref);

// Root mean square of each error over the samples with movement == 1 and a
// reference (NaN rows left out), in degrees.
struct Rmse {
  double total_deg = 0.0;
  double heading_deg = 0.0;
  double inclination_deg = 0.0;
  size_t samples = 0;          // samples that entered the mean
  size_t reference_lost = 0;   // movement == 1 but no reference (NaN opt_quat: tracking lost), left out
};

// The metric one sample at a time, in any order, so that no estimate need
// be stored: sums of squares, not errors, are kept.
class RmseAccumulator {
 public:
  // Sample `row`'s estimate against its reference. Left out: movement != 1,
  // and a NaN reference (counted in reference_lost). A non-finite estimate
  // on a counted sample is an error naming the row.
  Status add(size_t row, const Quat& est, const Quat& ref, uint8_t movement);
  // Errors: no sample counted.
  Result<Rmse> result() const;

 private:
  double sum_total_ = 0.0, sum_heading_ = 0.0, sum_incl_ = 0.0;
  Rmse counts_;
};
// Errors: sizes that differ, or no sample left to average.
Result<Rmse> broad_rmse(const std::vector<Quat>& est, const std::vector<Quat>& ref,
                        const std::vector<uint8_t>& movement);

// trials.json: group names in file order, and each trial's groups.
struct BroadGroups {
  std::vector<std::string> names;
  std::map<std::string, std::vector<std::string>> groups_of_trial;
};
Result<BroadGroups> load_broad_groups(const std::string& path);

// A group's score is the plain mean of its trials' RMSEs (README, metric
// step 4); groups with no evaluated trial are left out, file order kept.
struct GroupScore {
  std::string name;
  size_t trials = 0;
  Rmse mean;  // samples: the sum over its trials
};
struct TrialScore {
  std::string trial;
  Rmse rmse;
};
std::vector<GroupScore> group_means(const std::vector<TrialScore>& trials, const BroadGroups& groups);

// The plain mean of the trials' RMSEs (samples: their sum); all zero for none.
Rmse mean_rmse(const std::vector<TrialScore>& scores);

}  // namespace imulab::eval
