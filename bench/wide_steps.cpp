// bvh_wide_steps: how many sequential node steps a ray takes in our binary tree, and how many
// it would take in a 4- or 8-wide tree over the same leaves.
//
//   bvh_wide_steps <mesh.off | soupN | instanced16:mesh.off> [side]
//
// A binary walk is a chain of dependent steps: which pair to load next is known only once
// this pair's boxes are tested. Embree's BVH8 tests up to 8 boxes per step. To see
// how many steps that saves on our rays and scenes, this collapses the default tree (binned
// SAH, leaf 4): every binary node at a depth divisible by L becomes a wide node whose
// children are its descendants L levels down (up to 2^L of them, fewer where leaves come
// first), L = 2 for 4-wide and 3 for 8-wide. A ray steps into a wide node when our walk
// tests any pair inside it. That approximates a wide walk over the collapsed tree (which
// would sort up to 8 children and cull in its own order), and Embree's builder makes other
// wide nodes: an estimate of the step ratio, not of Embree's counts.
//
// The ray sets are the bench's (side x side primary and incoherent rays, shadow rays from
// the primary hits; 128 by default). The walk here mirrors Bvh::traverse_nodes over nodes()
// (same order, ties, cut-offs and early exit of any-hit); each closest-hit ray's box and
// triangle tests are checked against the library's counting walk (debug/traversal_cost.hpp),
// and a mismatch is reported and fails the run.

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <stdexcept>
#include <string>
#include <vector>

#include <bvh/bvh.hpp>
#include <bvh/debug/traversal_cost.hpp>

#include "rays.hpp"
#include "scene_arg.hpp"

namespace {

using Tree = bvh::Bvh<bvh::Triangle<float>>;

/// Per ray, what the walk did.
struct Steps {
    std::size_t box_tests = 0;  ///< the root's included, as closest_hit_counted counts
    std::size_t pairs = 0;      ///< inner nodes whose two children were tested
    std::size_t wide4 = 0;      ///< distinct 4-wide nodes those pairs lie in
    std::size_t wide8 = 0;      ///< distinct 8-wide nodes
    std::size_t triangles = 0;  ///< triangle tests
};

class WideSteps {
public:
    explicit WideSteps(const Tree& tree)
        : tree_(tree), wide4_head_(tree.nodes().size()), wide8_head_(tree.nodes().size()) {
        const auto& nodes = tree.nodes();
        std::vector<std::uint32_t> depth(nodes.size(), 0);
        for (std::uint32_t n = 0; n < nodes.size(); ++n) {
            if (nodes[n].is_leaf()) continue;
            // One pass works because the builder stores parents before children.
            if (nodes[n].index <= n) throw std::runtime_error("a child comes before its parent in nodes()");
            for (std::uint32_t c = nodes[n].index; c < nodes[n].index + 2; ++c) {
                depth[c] = depth[n] + 1;
                wide4_head_[c] = depth[c] % 2 == 0 ? c : wide4_head_[n];
                wide8_head_[c] = depth[c] % 3 == 0 ? c : wide8_head_[n];
            }
        }
    }

    /// The walk of Bvh::closest_hit (any = false) or any_hit (any = true) for `ray`.
    Steps walk(bvh::Ray<float> ray, bool any) const {
        const auto& nodes = tree_.nodes();
        Steps steps;
        if (nodes.empty() || !bvh::is_valid(ray)) return steps;  // as traverse(): nothing visited
        bvh::BoxRay<float> box_ray(ray);
        bvh::WatertightRay<float> prepared(ray);
        float cut = bvh::BoxRay<float>::padded_far(ray.tmax);
        std::vector<std::uint32_t> seen4, seen8;
        struct Pending {
            std::uint32_t node;
            float key;
        };
        std::vector<Pending> stack;
        float key = 0;
        ++steps.box_tests;
        if (!box_ray.intersect(nodes[0].bounds, key)) return steps;
        std::uint32_t current = 0;
        for (;;) {
            const bvh::BvhNode<float>& node = nodes[current];
            bool descended = false;
            if (node.is_leaf()) {
                for (std::uint32_t i = node.index; i < node.index + node.count; ++i) {
                    ++steps.triangles;
                    const auto hit = tree_.primitives()[i].intersect(prepared);
                    if (!hit) continue;
                    if (any) return finish(steps, seen4, seen8);
                    ray.tmax = prepared.tmax = hit->t;
                    box_ray = bvh::BoxRay<float>(ray);
                    cut = bvh::BoxRay<float>::padded_far(ray.tmax);
                }
            } else {
                ++steps.pairs;
                steps.box_tests += 2;
                seen4.push_back(wide4_head_[current]);
                seen8.push_back(wide8_head_[current]);
                const std::uint32_t left = node.index, right = node.index + 1;
                float keys[2];
                const bool hit_left = box_ray.intersect(nodes[left].bounds, keys[0]);
                const bool hit_right = box_ray.intersect(nodes[right].bounds, keys[1]);
                if (hit_left && hit_right) {  // ties go left, as in traverse_nodes
                    const bool right_first = keys[1] < keys[0];
                    stack.push_back(right_first ? Pending{left, keys[0]} : Pending{right, keys[1]});
                    current = right_first ? right : left;
                    descended = true;
                } else if (hit_left || hit_right) {
                    current = hit_left ? left : right;
                    descended = true;
                }
            }
            if (descended) continue;
            while (!stack.empty() && stack.back().key > cut) stack.pop_back();
            if (stack.empty()) return finish(steps, seen4, seen8);
            current = stack.back().node;
            stack.pop_back();
        }
    }

private:
    static Steps finish(Steps steps, std::vector<std::uint32_t>& seen4, std::vector<std::uint32_t>& seen8) {
        const auto distinct = [](std::vector<std::uint32_t>& v) {
            std::sort(v.begin(), v.end());
            return std::size_t(std::unique(v.begin(), v.end()) - v.begin());
        };
        steps.wide4 = distinct(seen4);
        steps.wide8 = distinct(seen8);
        return steps;
    }

    const Tree& tree_;
    std::vector<std::uint32_t> wide4_head_, wide8_head_;  ///< per node: the node heading its wide node
};

}  // namespace

int main(int argc, char** argv) try {
    if (argc < 2) {
        std::fprintf(stderr, "usage: %s <mesh.off | soupN | instanced16:mesh.off> [side]\n", argv[0]);
        return 2;
    }
    const std::vector<bvh::Triangle<float>> triangles = bench::load_scene_arg(argv[1]);
    if (triangles.empty()) throw std::invalid_argument(std::string("scene '") + argv[1] + "' has no triangles");
    const std::size_t side = argc > 2 ? std::stoul(argv[2]) : 128;
    bvh::BuildOptions options;
    options.threads = 1;
    const Tree tree(triangles, options);

    const auto sets = bench::ray_sets(tree, side);
    const char* names[3] = {"primary closest", "incoherent closest", "shadow any"};

    std::printf("%s: %zu triangles, %zu nodes, per ray (means): steps of the binary walk and of the same tree "
                "collapsed to 4 and 8 wide\n",
                argv[1], triangles.size(), tree.nodes().size());
    const WideSteps counter(tree);
    std::size_t mismatches = 0;
    for (int set = 0; set < 3; ++set) {
        const bool any = set == 2;
        Steps sum;
        if (sets[set].empty()) continue;  // no primary hit, no shadow rays
        for (const auto& ray : sets[set]) {
            const Steps steps = counter.walk(ray, any);
            if (!any) {
                const auto library = bvh::debug::closest_hit_counted(tree, ray);
                mismatches += steps.box_tests != library.nodes_visited || steps.triangles != library.primitives_tested;
            }
            sum.pairs += steps.pairs;
            sum.wide4 += steps.wide4;
            sum.wide8 += steps.wide8;
            sum.triangles += steps.triangles;
        }
        const double n = double(sets[set].size());
        std::printf("  %-19s %7zu rays  pairs %5.1f  4-wide %5.1f (%.2fx fewer)  8-wide %5.1f (%.2fx fewer)  "
                    "triangle tests %4.1f\n",
                    names[set], sets[set].size(), double(sum.pairs) / n, double(sum.wide4) / n,
                    double(sum.pairs) / double(sum.wide4), double(sum.wide8) / n, double(sum.pairs) / double(sum.wide8),
                    double(sum.triangles) / n);
    }
    if (mismatches != 0) {
        std::fprintf(stderr, "bvh_wide_steps: %zu closest-hit rays took a different walk than the library's\n",
                     mismatches);
        return 1;
    }
    return 0;
} catch (const std::exception& e) {
    std::fprintf(stderr, "bvh_wide_steps: %s\n", e.what());
    return 1;
}
