#pragma once
/// \file bench/embree.hpp
/// Registration of the Embree benchmarks; no-ops when the bench is built without Embree.

#include <string>

#include "configs.hpp"

namespace bench {

/// True when the bench was built with Embree 3.
bool embree_available();
/// Build, error and throughput benchmarks of Embree at build quality `quality`
/// ("medium" or "high"), named like ours with impl = embree-<quality>.
void register_embree(const std::string& scene, const std::string& quality, const Plan& plan);

}  // namespace bench
