#pragma once
/// \file bench/cpu_time.hpp
/// The small bench tools' clock and summary: CPU time of the calling thread (what one-thread
/// figures are, whatever else the shared machine runs) and the median of repeated rounds.

#include <time.h>

#include <algorithm>
#include <vector>

namespace bench {

inline double thread_seconds() {
    timespec now{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &now);
    return double(now.tv_sec) + 1e-9 * double(now.tv_nsec);
}

inline double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0.0 : v[v.size() / 2];
}

}  // namespace bench
