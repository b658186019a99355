// BROAD-layout HDF5 files written by the tests themselves (the shared data
// stays outside the project): the writer, and a synthetic trial with exact
// sensor signals for a known orientation.
#pragma once

#include <set>
#include <string>

#include "eval/broad.hpp"

namespace imulab::eval::test {

struct WriteOptions {
  bool movement_as_enum = true;        // BROAD: enum over int8 {FALSE=0, TRUE=1}; else plain uint8
  std::set<std::string> leave_out;     // dataset or attribute names not to write
  std::string two_column_dataset;      // write this (N,3) dataset as (N,2) instead
  int movement_value_override = -1;    // >= 0: the first movement row holds this value
  std::string short_dataset;           // write this dataset one row short
  bool gzip = false;                   // chunked and gzip-compressed, as BROAD's own files are
  unsigned long long oversize_rows = 0;  // > 0: imu_gyr declared with this many rows, chunked, none written
};

// Fails the calling test (gtest ADD_FAILURE) when HDF5 refuses.
void write_broad_file(const std::string& path, const BroadTrial& trial, const WriteOptions& options = {});

// 5 s still, 20 s turning at a constant body rate (0.3, −0.2, 0.5) rad/s,
// 5 s still, at `rate_hz`; ideal gyro, specific force R^T·(0, 0, 9.81) and
// field R^T·(0, 20, −40) µT (north on +y, dipping down). opt_quat is the
// true orientation, NaN in 10 rows during the turn; movement = 1 during it.
// `heading_offset_rad` turns the reference (only) about up: an estimate
// that is right then has exactly that heading error.
BroadTrial synthetic_trial(const std::string& name, double rate_hz = 100.0, double heading_offset_rad = 0.0);

}  // namespace imulab::eval::test
