// SPDX-License-Identifier: MIT
// FFTW backend of the dft interface.
//
// FFTW's planner is not thread-safe, but fftwf_execute_dft on an existing plan is: plans are
// created under one process-wide mutex and cached per layout, then executed lock-free on the
// caller's arrays. FFTW_UNALIGNED lets one plan serve arrays of any alignment.
#include "csipos/core/check.h"
#include "csipos/dsp/dft.h"

#include <fftw3.h>

#include <map>
#include <mutex>
#include <shared_mutex>
#include <tuple>
#include <vector>

namespace csipos::dsp {
namespace {

// The planner lock is global, not per object: FFTW's planner state is process-wide.
std::mutex& fftw_planner_mutex() {
  static std::mutex m;
  return m;
}

// FFTW's own planner lock (libfftw3f_threads), once per process: a process can hold more than
// one copy of this file - the Python package's two extension modules each link csipos_dsp, with
// their symbols hidden - and each copy's mutex above guards only its own callers, while the
// FFTW library they plan with is one.
void make_fftw_planner_thread_safe() {
  static std::once_flag once;
  std::call_once(once, [] { fftwf_make_planner_thread_safe(); });
}

struct plan_key {
  std::vector<int> dims;
  int batch;
  int sign;
  bool in_place;
  auto operator<=>(const plan_key&) const = default;
};

class dft_fftw final : public dft {
 public:
  ~dft_fftw() override {
    std::lock_guard planner_lock(fftw_planner_mutex());
    for (auto& [key, plan] : plans_) fftwf_destroy_plan(plan);
  }

  void transform(std::span<const cf32> in, std::span<cf32> out, std::span<const std::size_t> dims,
                 dft_direction direction) const override {
    CSIPOS_CHECK(!dims.empty());
    std::size_t block = 1;
    plan_key key;
    for (auto d : dims) {
      CSIPOS_CHECK(d > 0 && d < (1u << 30));
      block *= d;
      key.dims.push_back(static_cast<int>(d));
    }
    CSIPOS_CHECK_EQ(in.size(), out.size());
    CSIPOS_CHECK(in.size() % block == 0, "{} elements is not a batch of {}", in.size(), block);
    if (in.empty()) return;
    key.batch = static_cast<int>(in.size() / block);
    key.sign = direction == dft_direction::forward ? FFTW_FORWARD : FFTW_BACKWARD;
    key.in_place = static_cast<const void*>(in.data()) == static_cast<const void*>(out.data());

    const fftwf_plan plan = find_or_make_plan(key, block);
    // FFTW never writes its input for out-of-place complex transforms; the cast only
    // satisfies its C signature.
    auto* src = reinterpret_cast<fftwf_complex*>(const_cast<cf32*>(in.data()));
    auto* dst = reinterpret_cast<fftwf_complex*>(out.data());
    fftwf_execute_dft(plan, src, dst);
  }

 private:
  fftwf_plan find_or_make_plan(const plan_key& key, std::size_t block) const {
    {
      std::shared_lock read(cache_mutex_);
      if (auto it = plans_.find(key); it != plans_.end()) return it->second;
    }
    std::lock_guard planner_lock(fftw_planner_mutex());
    std::unique_lock write(cache_mutex_);
    if (auto it = plans_.find(key); it != plans_.end()) return it->second;
    // Plan on scratch arrays: FFTW_ESTIMATE does not touch them, but the plan must not be tied
    // to the caller's buffers.
    const std::size_t total = block * static_cast<std::size_t>(key.batch);
    auto* a = fftwf_alloc_complex(total);
    auto* b = key.in_place ? a : fftwf_alloc_complex(total);
    const int dist = static_cast<int>(block);
    fftwf_plan plan = fftwf_plan_many_dft(static_cast<int>(key.dims.size()), key.dims.data(),
                                          key.batch, a, nullptr, 1, dist, b, nullptr, 1, dist,
                                          key.sign, FFTW_ESTIMATE | FFTW_UNALIGNED);
    if (b != a) fftwf_free(b);
    fftwf_free(a);
    CSIPOS_CHECK(plan != nullptr, "fftw could not plan a transform of {} x {}", block, key.batch);
    plans_.emplace(key, plan);
    return plan;
  }

  mutable std::shared_mutex cache_mutex_;
  mutable std::map<plan_key, fftwf_plan> plans_;
};

}  // namespace

std::unique_ptr<dft> make_dft_fftw() {
  make_fftw_planner_thread_safe();
  return std::make_unique<dft_fftw>();
}

}  // namespace csipos::dsp
