// bvh_instances: instanced scenes, one thread, our top-level tree of Instance<Tree> against
// Embree 3's instances (RTC_GEOMETRY_TYPE_INSTANCE over one scene per mesh, MEDIUM quality),
// the same rays.
//
//   bvh_instances [mesh.off ...] [--side N] [--rounds R] [--instances N]
//
// Scenes: "instanced16", the first mesh under bench::instanced16's 16 placements (as
// instances, not copies), and N (10,000) instances of all the meshes at random rotations and
// scales on a ground grid. Rays: bench::ray_sets (primary, incoherent from a shell, shadow
// rays from the primary hits) on the top tree's box. Rounds alternate ours and Embree's; the
// figures are medians of each side's times and of the per-round ratios (one-thread CPU time),
// as in trace_probe.cpp. Last, the top-level build time of the N instances, ours and Embree's.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <exception>
#include <string>
#include <vector>

#include <bvh/bvh.hpp>
#include <bvh/io/off.hpp>
#include <bvh/mesh.hpp>
#include <bvh_support/scenes.hpp>

#include "cpu_time.hpp"
#include "rays.hpp"
#ifdef BVH_HAVE_EMBREE
#include "embree_scene.hpp"
#endif

namespace {

using bench::median;
using bench::thread_seconds;

using Rays = std::vector<bvh::Ray<float>>;
using Triangles = std::vector<bvh::Triangle<float>>;
using Tree = bvh::Bvh<bvh::Triangle<float>>;
using Instance = bvh::Instance<Tree>;
using Top = bvh::Bvh<Instance>;

/// A placement of mesh `mesh`: object to world.
struct Placement {
    std::size_t mesh;
    glm::mat4 transform;
};

/// The object-to-world matrix of the linear map `m` ([row][column]) about `center`, then
/// `offset`: x -> m (x - center) + offset.
glm::mat4 placement_matrix(const double (&m)[3][3], const bvh::Vec3<double>& center, const bvh::Vec3<double>& offset) {
    glm::mat4 t(1.0f);
    for (int r = 0; r < 3; ++r) {
        double translation = offset[r];
        for (int col = 0; col < 3; ++col) {
            t[col][r] = float(m[r][col]);
            translation -= m[r][col] * center[col];
        }
        t[3][r] = float(translation);
    }
    return t;
}

/// bench::instanced16's placements of `mesh` (bench::instanced16_placement; its triangles there
/// are these transforms applied in double and rounded).
std::vector<Placement> instanced16(const Triangles& mesh) {
    const bvh::Aabb<float> box = bvh_support::bounds_of(mesh);
    std::vector<Placement> result;
    for (int k = 0; k < 16; ++k) {
        const bench::Instanced16Placement at = bench::instanced16_placement(k, box);
        const double c = at.cos * at.scale, s = at.sin * at.scale;
        const double m[3][3] = {{c, 0, s}, {0, at.scale, 0}, {-s, 0, c}};
        result.push_back({0, placement_matrix(m, bvh::Vec3<double>(box.center()), at.offset)});
    }
    return result;
}

/// `count` instances of the meshes in turn on a square grid of cells 0.8 wide in the xy plane
/// (which bench::camera_rays looks down on), each normalised to unit size, scaled by 0.6..1.4
/// (so neighbours overlap), turned about z at random and lifted a little at random.
std::vector<Placement> forest(const std::vector<Triangles>& meshes, std::size_t count) {
    bvh_support::Random random(20261217u);
    const auto side = std::size_t(std::ceil(std::sqrt(double(count))));
    std::vector<bvh::Aabb<float>> boxes;
    for (const auto& mesh : meshes) boxes.push_back(bvh_support::bounds_of(mesh));
    std::vector<Placement> result;
    for (std::size_t i = 0; i < count; ++i) {
        const std::size_t mesh = i % meshes.size();
        const bvh::Aabb<float> box = boxes[mesh];
        const bvh::Vec3<double> center(box.center()), extent(box.extent());
        const double unit = 1 / std::max({extent.x, extent.y, extent.z});
        const double scale = unit * random.uniform(0.6, 1.4), angle = random.uniform(0, 6.283185307179586);
        const double c = std::cos(angle), s = std::sin(angle);
        const double m[3][3] = {{c * scale, -s * scale, 0}, {s * scale, c * scale, 0}, {0, 0, scale}};
        const bvh::Vec3<double> offset(0.8 * double(i % side), 0.8 * double(i / side), random.uniform(0, 0.3));
        result.push_back({mesh, placement_matrix(m, center, offset)});
    }
    return result;
}

std::vector<Instance> make_instances(const std::deque<Tree>& trees, const std::vector<Placement>& placements) {
    std::vector<Instance> instances;
    instances.reserve(placements.size());
    for (std::size_t i = 0; i < placements.size(); ++i)
        instances.push_back({&trees[placements[i].mesh], placements[i].transform, std::uint32_t(i)});
    return instances;
}

#ifdef BVH_HAVE_EMBREE
/// Embree's two-level scene: one scene per mesh (committed once), instanced by the top scene.
class EmbreeInstances {
public:
    EmbreeInstances(const bench::EmbreeDevice& device, const std::deque<bench::EmbreeScene>& meshes,
                    const std::vector<Placement>& placements)
        : scene_(rtcNewScene(device.get())) {
        rtcSetSceneBuildQuality(scene_, RTC_BUILD_QUALITY_MEDIUM);
        for (const auto& p : placements) {
            RTCGeometry geometry = rtcNewGeometry(device.get(), RTC_GEOMETRY_TYPE_INSTANCE);
            rtcSetGeometryInstancedScene(geometry, meshes[p.mesh].get());
            float columns[12];
            for (int c = 0; c < 4; ++c)
                for (int r = 0; r < 3; ++r) columns[3 * c + r] = p.transform[c][r];
            rtcSetGeometryTransform(geometry, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, columns);
            rtcCommitGeometry(geometry);
            rtcAttachGeometry(scene_, geometry);
            rtcReleaseGeometry(geometry);
        }
    }
    ~EmbreeInstances() { rtcReleaseScene(scene_); }
    EmbreeInstances(const EmbreeInstances&) = delete;
    EmbreeInstances& operator=(const EmbreeInstances&) = delete;
    void commit() { rtcCommitScene(scene_); }

    std::optional<bvh::InstanceHit<float>> closest_hit(const bvh::Ray<float>& r) const {
        const auto h = bench::embree_intersect(scene_, r);
        if (!h) return std::nullopt;
        return bvh::InstanceHit<float>{h->hit.instID[0], h->hit.primID, h->ray.tfar, h->hit.u, h->hit.v};
    }
    bool any_hit(const bvh::Ray<float>& r) const { return bench::embree_occluded(scene_, r); }
    bvh::Aabb<float> bounds() const {
        RTCBounds b;
        rtcGetSceneBounds(scene_, &b);
        return {{b.lower_x, b.lower_y, b.lower_z}, {b.upper_x, b.upper_y, b.upper_z}};
    }

private:
    RTCScene scene_;
};
#endif

template <class Scene>
std::size_t trace(const Scene& scene, const Rays& rays, bool any) {
    std::size_t hits = 0;
    if (any)
        for (const auto& ray : rays) hits += scene.any_hit(ray);
    else
        for (const auto& ray : rays) hits += scene.closest_hit(ray).has_value();
    return hits;
}

struct Setup {
    const std::deque<Tree>& trees;
#ifdef BVH_HAVE_EMBREE
    const bench::EmbreeDevice& device;
    const std::deque<bench::EmbreeScene>& embree_meshes;
#endif
};

void run_scene(const char* name, const Setup& setup, const std::vector<Placement>& placements, std::size_t side,
               int rounds) {
    bvh::BuildOptions options;
    options.threads = 1;
    const Top top(make_instances(setup.trees, placements), options);
    const auto sets = bench::ray_sets(top, side);
    const char* names[3] = {"primary closest", "incoherent closest", "shadow any"};
#ifdef BVH_HAVE_EMBREE
    EmbreeInstances embree(setup.device, setup.embree_meshes, placements);
    embree.commit();
#endif
    std::printf("%s: %zu instances, top tree %zu bytes (%.0f per instance), %zu x %zu rays, medians of %d rounds\n",
                name, placements.size(), top.stats().memory_bytes,
                double(top.stats().memory_bytes) / double(placements.size()), side, side, rounds);
    for (int set = 0; set < 3; ++set) {
        const Rays& rays = sets[std::size_t(set)];
        std::vector<double> ours, theirs, ratios;
        std::size_t hits = 0, embree_hits = 0;
        for (int round = 0; round < rounds; ++round) {
            double start = thread_seconds();
            hits = trace(top, rays, set == 2);
            ours.push_back(thread_seconds() - start);
#ifdef BVH_HAVE_EMBREE
            start = thread_seconds();
            embree_hits = trace(embree, rays, set == 2);
            theirs.push_back(thread_seconds() - start);
            ratios.push_back(theirs.back() / ours.back());
#endif
        }
        const double n = double(rays.size());
        std::printf("  %-19s %7zu rays %7zu hits  ours %6.2f Mrays/s", names[set], rays.size(), hits,
                    n / median(ours) * 1e-6);
#ifdef BVH_HAVE_EMBREE
        std::printf("  Embree %6.2f Mrays/s  ratio %.2f (rounds %.2f..%.2f)%s", n / median(theirs) * 1e-6,
                    median(ratios), *std::min_element(ratios.begin(), ratios.end()),
                    *std::max_element(ratios.begin(), ratios.end()),
                    embree_hits == hits ? "" : "  (hit counts differ)");
#endif
        std::printf("\n");
    }
}

}  // namespace

int main(int argc, char** argv) try {
    std::vector<std::string> paths;
    std::size_t side = 128, count = 10000;
    int rounds = 11;
    for (int i = 1; i < argc; ++i) {
        const std::string arg = argv[i];
        if (arg == "--side" && i + 1 < argc)
            side = std::stoul(argv[++i]);
        else if (arg == "--rounds" && i + 1 < argc)
            rounds = std::max(1, std::stoi(argv[++i]));
        else if (arg == "--instances" && i + 1 < argc)
            count = std::stoul(argv[++i]);
        else
            paths.push_back(arg);
    }
    if (paths.empty()) paths.push_back("scenes/stanford-bunny.off");
    std::vector<Triangles> meshes;
    for (const auto& path : paths) meshes.push_back(bvh::triangles(bvh::io::load_off<float>(path)));
    bvh::BuildOptions options;
    options.threads = 1;
    std::deque<Tree> trees;
    for (const auto& mesh : meshes) trees.emplace_back(mesh, options);
#ifdef BVH_HAVE_EMBREE
    const bench::EmbreeDevice device("threads=1");
    std::deque<bench::EmbreeScene> embree_meshes;
    for (const auto& mesh : meshes) {
        embree_meshes.emplace_back(device, mesh, RTC_BUILD_QUALITY_MEDIUM);
        embree_meshes.back().commit();
    }
    const Setup setup{trees, device, embree_meshes};
#else
    const Setup setup{trees};
#endif
    std::printf("bvh_instances: ours (Bvh<Instance<Bvh<Triangle<float>>>>, %s kernels)%s, one thread\n",
                bvh::to_string(trees[0].isa()),
#ifdef BVH_HAVE_EMBREE
                " vs Embree MEDIUM instances"
#else
                "; no Embree"
#endif
    );
    run_scene("instanced16", setup, instanced16(meshes[0]), side, rounds);
    const auto many = forest(meshes, count);
    run_scene("forest", setup, many, side, rounds);

    // Top-level build of the forest, from the instances (bottom trees built already).
    const auto instances = make_instances(trees, many);
    std::vector<double> ours, theirs;
    for (int round = 0; round < 3 * rounds; ++round) {
        double start = thread_seconds();
        const Top top(instances, options);
        ours.push_back(thread_seconds() - start);
#ifdef BVH_HAVE_EMBREE
        // Embree's whole top level: geometry set-up and commit.
        start = thread_seconds();
        EmbreeInstances embree(device, embree_meshes, many);
        embree.commit();
        theirs.push_back(thread_seconds() - start);
#endif
    }
    std::printf("top-level build of %zu instances: ours %.2f ms", many.size(), 1e3 * median(ours));
#ifdef BVH_HAVE_EMBREE
    std::printf(", Embree %.2f ms (geometries + commit)", 1e3 * median(theirs));
#endif
    std::printf(" (medians of %d)\n", 3 * rounds);
    return 0;
} catch (const std::exception& e) {
    std::fprintf(stderr, "bvh_instances: %s\n", e.what());
    return 1;
}
