// SPDX-License-Identifier: MIT
// Simulating whole measurement campaigns into dataset files: the robot's training and test
// paths, the channel at every packet for every AP, written chunk by chunk to train.h5 and
// test.h5 (docs/dataset-format.md). The simulator computes the channels (sim/); this floor writes
// them.
#pragma once

#include "csipos/io/dataset.h"
#include "csipos/sim/scenario.h"

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>

namespace csipos::pipeline {

/// What to simulate and where to put it.
struct campaign_request {
  sim::scenario scenario;
  /// Seed of everything random in the campaign (paths, people, impairments, noise).
  std::uint64_t seed = 1;
  /// Rows of train.h5 and test.h5, >= 1.
  std::size_t num_train = 16000;
  std::size_t num_test = 2000;
  /// Directory for train.h5 and test.h5 (created if missing).
  std::filesystem::path out_dir;
  /// Worker threads, >= 1.
  int num_threads = 2;
  /// Rows simulated and written per step (memory ~ rows x 16 KiB per 4x2 AP).
  std::size_t chunk_rows = 1024;
  /// Called after each chunk with (rows done, rows total); may be empty.
  std::function<void(std::size_t, std::size_t)> progress;
  /// Recorded as created_by.
  std::string created_by = "csipos simulate";
};

/// What was written.
struct campaign_summary {
  std::filesystem::path train_path, test_path;
  std::size_t num_train = 0, num_test = 0;
  double elapsed_s = 0.0;
};

/// Simulates and writes both files; throws csipos::error on invalid input or I/O failure,
/// in which case no partial file is left behind.
campaign_summary simulate_campaign(const campaign_request& request);

/// Checks a request (the scenario, row counts, threads, chunk size); throws csipos::error.
void validate(const campaign_request& request);

/// The header train.h5 and test.h5 get for a scenario (its numerology, APs and target area).
io::dataset_header campaign_header(const sim::scenario& s);

enum class campaign_split { train, test };
/// Receives the campaign's rows chunk by chunk: first_row is the chunk's first row in its split.
using campaign_consumer = std::function<void(campaign_split split, std::size_t first_row, const io::dataset_chunk& chunk)>;

/// The rows simulate_campaign writes, handed to `consume` instead of files (the training rows,
/// then the test rows; request.out_dir is not used): simulate_campaign is this with a writer,
/// so the rows are the same bit for bit. Throws csipos::error on invalid input.
void simulate_campaign_rows(const campaign_request& request, const campaign_consumer& consume);

}  // namespace csipos::pipeline
