// The float half of the configuration matrix, and the scaling runs (float only).
#include "dispatch.hpp"

namespace bench {

void register_float(const std::string& scene, const std::string& policy, std::size_t leaf, bool moller,
                    const Plan& plan, int width) {
    register_scalar<float>(scene, policy, leaf, moller, plan, width);
}

void register_scaling_all(const std::vector<std::size_t>& sizes, unsigned threads) {
    register_scaling<bvh::MidpointSplit>("midpoint", sizes, threads);
    register_scaling<bvh::MedianSplit>("median", sizes, threads);
    register_scaling<bvh::BinnedSahSplit<8>>("binned8", sizes, threads);
    register_scaling<bvh::BinnedSahSplit<16>>("binned16", sizes, threads);
    register_scaling<bvh::BinnedSahSplit<32>>("binned32", sizes, threads);
    register_scaling<bvh::SweepSahSplit>("sweep", sizes, threads);
}

}  // namespace bench
