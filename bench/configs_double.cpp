// The double half of the configuration matrix.
#include "dispatch.hpp"

namespace bench {

void register_double(const std::string& scene, const std::string& policy, std::size_t leaf, bool moller,
                     const Plan& plan, int width) {
    register_scalar<double>(scene, policy, leaf, moller, plan, width);
}

}  // namespace bench
