// bvh_animate: an animated scene, frame by frame, on one thread: refit + trace against
// rebuild + trace, beside Embree's refit (and its rebuild).
//
//   bvh_animate <mesh.off | soupN> [frames] [side] [out.csv]
//
// The mesh is twisted about its vertical axis by an angle that grows with the height and with
// the frame (3 radians from bottom to top at the last frame, 100 frames by default), and swayed
// sideways: neighbouring triangles move together, as a skinned mesh's do, but the tree built on
// the rest pose fits the moved mesh worse with every frame. Each frame: refit of the tree built
// on frame 0, a fresh build, Embree's refit (scene LOW, geometry REFIT) and Embree's MEDIUM
// build, each timed (CPU time of this thread); then side x side primary and as many incoherent
// rays, traced by our refitted tree, our rebuilt tree and Embree's refitted scene. The CSV has
// a row per frame; the summary has the medians over the frames and the trace speed of the
// refitted tree relative to the rebuilt one at a few frames.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <optional>
#include <string>
#include <vector>

#include <bvh/bvh.hpp>

#include "cpu_time.hpp"
#include "rays.hpp"
#include "scene_arg.hpp"
#ifdef BVH_HAVE_EMBREE
#include "embree_scene.hpp"
#endif

namespace {

using bench::median;
using bench::thread_seconds;

using Triangles = std::vector<bvh::Triangle<float>>;
using Rays = std::vector<bvh::Ray<float>>;

template <class F>
double seconds(F&& f) {
    const double start = thread_seconds();
    f();
    return thread_seconds() - start;
}

/// Frame `frame` of `frames` of the animation of `rest` (frame 0 is the rest pose).
Triangles pose(const Triangles& rest, int frame, int frames) {
    const bvh::Aabb<float> box = bvh_support::bounds_of(rest);
    const bvh::Vec3<float> c = box.center(), e = box.extent();
    // The vertical axis: the box's middle extent is the height of most scanned meshes (y up);
    // any axis works for the measurement.
    const double height = std::max(double(e.y), 1e-30), size = std::max({double(e.x), double(e.y), double(e.z)});
    const double progress = double(frame) / double(std::max(frames, 1));
    const auto move = [&](const bvh::Vec3<float>& p) {
        const double h = (double(p.y) - double(box.min.y)) / height;  // 0 at the bottom, 1 at the top
        const double angle = 3.0 * progress * h;
        const double x = double(p.x) - double(c.x), z = double(p.z) - double(c.z);
        const double sway = 0.1 * size * progress * h * h;
        return bvh::Vec3<float>{float(double(c.x) + x * std::cos(angle) - z * std::sin(angle) + sway), p.y,
                                float(double(c.z) + x * std::sin(angle) + z * std::cos(angle))};
    };
    Triangles out;
    out.reserve(rest.size());
    for (const auto& t : rest) out.push_back({move(t.p0), move(t.p1), move(t.p2)});
    return out;
}

template <class Tree>
double trace_seconds(const Tree& tree, const Rays& rays, std::size_t& hits) {
    hits = 0;
    return seconds([&] {
        for (const auto& ray : rays) hits += tree.closest_hit(ray).has_value();
    });
}

}  // namespace

int main(int argc, char** argv) try {
    if (argc < 2) {
        std::fprintf(stderr, "usage: %s <mesh.off | soupN> [frames] [side] [out.csv]\n", argv[0]);
        return 2;
    }
    const Triangles rest = bench::load_scene_arg(argv[1]);
    const int frames = argc > 2 ? std::max(1, std::stoi(argv[2])) : 100;
    const std::size_t side = argc > 3 ? std::stoul(argv[3]) : 64;
    std::FILE* csv = argc > 4 ? std::fopen(argv[4], "w") : nullptr;
    if (argc > 4 && !csv) throw std::runtime_error(std::string("cannot write ") + argv[4]);

    bvh::BuildOptions options;
    options.threads = 1;
    bvh::Bvh<bvh::Triangle<float>> refitted(rest, options);
    const double rest_sah = refitted.stats().sah_cost;
#ifdef BVH_HAVE_EMBREE
    const bench::EmbreeDevice device("threads=1");
    bench::EmbreeScene embree_refit(device, rest, RTC_BUILD_QUALITY_LOW, RTC_BUILD_QUALITY_REFIT);
    embree_refit.commit();
    bench::EmbreeScene embree_build(device, rest, RTC_BUILD_QUALITY_MEDIUM);
#endif
    std::printf("%s: %zu triangles, %d frames, %zu x %zu primary and as many incoherent rays per frame, 1 thread\n",
                argv[1], rest.size(), frames, side, side);
    if (csv)
        std::fprintf(csv, "frame,refit_ms,rebuild_ms,embree_refit_ms,embree_build_ms,sah_refit,sah_rebuild,"
                          "primary_refit_mrays,primary_rebuild_mrays,primary_embree_refit_mrays,"
                          "incoherent_refit_mrays,incoherent_rebuild_mrays,incoherent_embree_refit_mrays\n");
    std::vector<double> refit_ms, rebuild_ms, embree_refit_ms, embree_build_ms, stats_ms;
    struct Checkpoint {
        int frame;
        double sah_ratio, primary, incoherent;  // refitted relative to rebuilt (speed)
    };
    std::vector<Checkpoint> checkpoints;
    std::size_t mismatches = 0, embree_mismatches = 0;
    for (int frame = 1; frame <= frames; ++frame) {
        const Triangles moved = pose(rest, frame, frames);
        refit_ms.push_back(1e3 * seconds([&] { refitted.refit(moved); }));
        Triangles copy = moved;  // the constructor takes its input by value: not timed
        std::optional<bvh::Bvh<bvh::Triangle<float>>> rebuilt;
        rebuild_ms.push_back(1e3 * seconds([&] { rebuilt.emplace(std::move(copy), options); }));
        double embree_refit_time = 0, embree_build_time = 0;
#ifdef BVH_HAVE_EMBREE
        embree_refit.move(moved);
        embree_refit_time = seconds([&] { embree_refit.commit(); });
        embree_build.move(moved);
        embree_build_time = seconds([&] { embree_build.commit(); });
#endif
        embree_refit_ms.push_back(1e3 * embree_refit_time);
        embree_build_ms.push_back(1e3 * embree_build_time);

        const Rays sets[2] = {bench::camera_rays(rebuilt->bounds(), side, side),
                              bvh_support::rays_from_shell(rebuilt->bounds(), side * side, 20261217u)};
        double speed[2][3] = {};
        for (int s = 0; s < 2; ++s) {
            const double n = double(sets[s].size()) * 1e-6;
            std::size_t hits_refit = 0, hits_rebuild = 0, hits_embree = 0;
            speed[s][0] = n / trace_seconds(refitted, sets[s], hits_refit);
            speed[s][1] = n / trace_seconds(*rebuilt, sets[s], hits_rebuild);
#ifdef BVH_HAVE_EMBREE
            speed[s][2] = n / trace_seconds(embree_refit, sets[s], hits_embree);
            embree_mismatches += hits_embree != hits_rebuild;
#endif
            // The same exact triangle test in both trees: the same rays hit, however fit the boxes.
            mismatches += hits_refit != hits_rebuild;
        }
        double sah_refit = 0;
        stats_ms.push_back(1e3 * seconds([&] { sah_refit = refitted.stats().sah_cost; }));
        const double sah_rebuild = rebuilt->stats().sah_cost;
        if (csv)
            std::fprintf(csv, "%d,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f\n", frame, refit_ms.back(),
                         rebuild_ms.back(), embree_refit_ms.back(), embree_build_ms.back(), sah_refit, sah_rebuild,
                         speed[0][0], speed[0][1], speed[0][2], speed[1][0], speed[1][1], speed[1][2]);
        if (frame == 1 || frame == frames / 10 || frame == frames / 2 || frame == frames)
            checkpoints.push_back({frame, sah_refit / sah_rebuild, speed[0][0] / speed[0][1], speed[1][0] / speed[1][1]});
    }
    if (csv) std::fclose(csv);
    std::printf("  per frame (medians)   ours: refit %.3f ms, rebuild %.3f ms (refit %.1fx faster)\n", median(refit_ms),
                median(rebuild_ms), median(rebuild_ms) / median(refit_ms));
#ifdef BVH_HAVE_EMBREE
    std::printf("                        Embree: refit %.3f ms, MEDIUM build %.3f ms; our refit / Embree refit time %.2f\n",
                median(embree_refit_ms), median(embree_build_ms), median(refit_ms) / median(embree_refit_ms));
#endif
    std::printf("  rest pose SAH cost %.2f; stats() after a refit %.3f ms\n", rest_sah, median(stats_ms));
    for (const auto& c : checkpoints)
        std::printf("  frame %3d: SAH refitted / rebuilt %.2f; trace speed refitted / rebuilt: primary %.2f, incoherent %.2f\n",
                    c.frame, c.sah_ratio, c.primary, c.incoherent);
    if (embree_mismatches) std::printf("  (Embree's hit count differs from ours in %zu ray sets: its test is not watertight)\n", embree_mismatches);
    if (mismatches) std::printf("  ERROR: the refitted and the rebuilt tree hit different rays in %zu ray sets\n", mismatches);
    return mismatches ? 1 : 0;
} catch (const std::exception& e) {
    std::fprintf(stderr, "bvh_animate: %s\n", e.what());
    return 1;
}
