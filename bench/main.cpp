// bvh_bench: split policies x leaf sizes x scalars x triangle tests on real and generated
// scenes, beside Embree 3 when available. Google Benchmark runs everything; bench/plot.py
// turns its JSON into the CSV table and the plots (see bench/run.sh).
//
// Own options (the rest goes to Google Benchmark):
//   --full            the whole matrix (every policy x leaf x scalar, all scenes, 4M scaling)
//   --off=PATH        also measure this OFF mesh (repeatable; scene name = file name stem)
//   --scenes=A,B      only these scenes (names as printed by --list)
//   --image=N         primary rays N x N (default 128 quick, 512 full), as many incoherent
//   --error-rays=N    closest-hit rays judged against the brute force (default 512 quick,
//                     2048 full; half as many shadow rays)
//   --no-scaling      skip the build-time-vs-N runs
//   --list            print the scenes and exit
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <benchmark/benchmark.h>

#include <bvh/tree.hpp>

#include <bvh/io/off.hpp>
#include <bvh/mesh.hpp>
#include <bvh_support/scenes.hpp>

#include "configs.hpp"
#include "embree.hpp"
#include "harness.hpp"
#include "scenes.hpp"

#ifndef BVH_BENCH_FLAGS
#define BVH_BENCH_FLAGS "unknown"
#endif
#ifndef BVH_SCENES_DIR
#define BVH_SCENES_DIR "../shared/scenes"
#endif

namespace {

using namespace bench;

Triangles load(const std::string& path) { return bvh::triangles(bvh::io::load_off<float>(path)); }

std::string mesh_path(const char* file) { return std::string(BVH_SCENES_DIR) + "/" + file; }

bool starts_with(const char* arg, const char* prefix) { return std::strncmp(arg, prefix, std::strlen(prefix)) == 0; }

std::vector<std::string> split_list(const std::string& list) {
    std::vector<std::string> items;
    std::stringstream in(list);
    for (std::string item; std::getline(in, item, ',');)
        if (!item.empty()) items.push_back(item);
    return items;
}

const std::vector<Query> all_queries = {{RaySet::primary, false},
                                        {RaySet::primary, true},
                                        {RaySet::incoherent, false},
                                        {RaySet::incoherent, true},
                                        {RaySet::shadow, true}};
const std::vector<Query> main_queries = {
    {RaySet::primary, false}, {RaySet::incoherent, false}, {RaySet::shadow, true}};
const std::vector<std::string> policies = {"midpoint", "median", "binned8", "binned16", "binned32", "sweep"};

void register_ours(const std::string& scene, const std::string& policy, std::size_t leaf, bool is_double, bool moller,
                   const Plan& plan, int width = 0) {
    if (is_double)
        register_double(scene, policy, leaf, moller, plan, width);
    else
        register_float(scene, policy, leaf, moller, plan, width);
}

/// The default tree's other traversal layouts: binary, 4 and 8 wide, in both scalars.
void register_widths(const std::string& scene, const std::vector<Query>& queries) {
    for (const bool is_double : {false, true})
        for (const int width : {2, 4, 8})
            if (width != (is_double ? bvh::default_width<double> : bvh::default_width<float>))
                register_ours(scene, "binned16", 4, is_double, false, Plan{true, false, queries, {}, false}, width);
}

/// The quick subset (`make bench`, a few minutes on 2 cores): every policy at leaf 4 in
/// float; on small scenes the leaf sizes of binned and sweep SAH (the latter for the SAH
/// excess); double and Möller–Trumbore at the default configuration; all cores for the
/// default configuration only. Big scenes trace the three main queries only.
void register_quick(const std::string& scene, bool big) {
    // Plans are built whole (copy-constructed vectors): g++ 12 -O3 warns falsely (-Wnonnull)
    // on assigning to an empty std::vector<Query>.
    const std::vector<Query>& queries = big ? main_queries : all_queries;
    for (const auto& policy : policies) {
        const bool is_default = policy == "binned16";
        register_ours(scene, policy, 4, false, false,
                      Plan{true, is_default, is_default ? all_queries : queries,
                           is_default ? all_queries : std::vector<Query>{}, true, is_default});
    }
    // Leaf sizes on small scenes only: on the 1M scenes they would cost a minute of builds.
    if (!big)
        for (const std::string policy : {"binned16", "sweep"})
            for (const std::size_t leaf : {1, 2, 8, 16})
                register_ours(scene, policy, leaf, false, false, Plan{true, false, main_queries, {}, true});
    register_ours(scene, "binned16", 4, true, false, Plan{true, false, queries, {}, true});
    register_widths(scene, main_queries);
    // Möller–Trumbore: no build benchmark, its boxes and hence its tree are the watertight one's.
    const Plan moller{false, false, queries, {}, true};
    register_ours(scene, "binned16", 4, false, true, moller);
    register_ours(scene, "binned16", 4, true, true, moller);
}

void register_full(const std::string& scene) {
    for (const auto& policy : policies)
        for (const std::size_t leaf : {1, 2, 4, 8, 16})
            for (const bool is_double : {false, true})
                register_ours(scene, policy, leaf, is_double, false, Plan{true, true, all_queries, all_queries, true});
    for (const auto& policy : policies)
        for (const bool is_double : {false, true})
            register_ours(scene, policy, 4, is_double, true, Plan{false, false, all_queries, {}, true});
    register_widths(scene, all_queries);
}

void register_embree_all(const std::string& scene, bool full, bool big) {
    register_embree(scene, "medium", Plan{true, true, all_queries, all_queries, true});
    // Quick runs skip timing Embree's slow high-quality build on big scenes (its trees are
    // still built once and traced).
    register_embree(scene, "high",
                    Plan{full || !big, full, all_queries, full ? all_queries : std::vector<Query>{}, true});
}

}  // namespace

int main(int argc, char** argv) {
    Options& opts = options();
    std::vector<std::string> off_files, only;
    bool scaling = true, list = false, image_given = false, error_rays_given = false;
    std::vector<char*> rest{argv[0]};
    for (int i = 1; i < argc; ++i) {
        const char* arg = argv[i];
        if (std::strcmp(arg, "--full") == 0) {
            opts.full = true;
        } else if (std::strcmp(arg, "--quick") == 0) {
            opts.full = false;
        } else if (starts_with(arg, "--off=")) {
            off_files.emplace_back(arg + 6);
        } else if (starts_with(arg, "--scenes=")) {
            only = split_list(arg + 9);
        } else if (starts_with(arg, "--image=")) {
            opts.image_size = std::stoul(arg + 8);
            image_given = true;
        } else if (starts_with(arg, "--error-rays=")) {
            opts.error_rays = std::stoul(arg + 13);
            error_rays_given = true;
        } else if (std::strcmp(arg, "--no-scaling") == 0) {
            scaling = false;
        } else if (std::strcmp(arg, "--list") == 0) {
            list = true;
        } else {
            rest.push_back(argv[i]);
        }
    }
    if (!image_given) opts.image_size = opts.full ? 512 : 128;
    if (!error_rays_given) opts.error_rays = opts.full ? 2048 : 512;
    int rest_count = int(rest.size());
    benchmark::Initialize(&rest_count, rest.data());
    if (benchmark::ReportUnrecognizedArguments(rest_count, rest.data())) return 1;

    // Scenes: the real meshes when present, then the generated ones (fixed seeds).
    std::vector<std::string> quick_scenes, full_scenes, big_scenes;
    const auto add = [&](const std::string& name, std::function<Triangles()> make, bool quick, bool big = false) {
        add_scene(name, std::move(make));
        full_scenes.push_back(name);
        if (quick) quick_scenes.push_back(name);
        if (big) big_scenes.push_back(name);
    };
    namespace fs = std::filesystem;
    const bool have_bunny = fs::exists(mesh_path("stanford-bunny.off"));
    if (have_bunny) add("bunny", [] { return load(mesh_path("stanford-bunny.off")); }, true);
    if (fs::exists(mesh_path("armadillo.off"))) add("armadillo", [] { return load(mesh_path("armadillo.off")); }, true);
    if (fs::exists(mesh_path("refined_elephant.off")))
        add("elephant", [] { return load(mesh_path("refined_elephant.off")); }, false);
    if (fs::exists(mesh_path("fandisk_large.off")))
        add("fandisk", [] { return load(mesh_path("fandisk_large.off")); }, false);
    // The small dense object: the bunny, or a closed icosphere (81920 triangles) without it.
    const auto object = [have_bunny] {
        return have_bunny ? load(mesh_path("stanford-bunny.off")) : bvh_support::icosphere<float>(6);
    };
    add("instanced16", [object] { return instanced16(object()); }, true, true);
    // The scaling runs use the same generator and seed, so soup1M is their 1M point too.
    add("soup1M", [] { return soup(std::size_t(1) << 20, soup_seed); }, true, true);
    add("stadium", [object] { return teapot_in_stadium(512, object()); }, false, true);
    add("slivers", [] { return slivers(std::size_t(1) << 18, 2u); }, false);
    for (const auto& path : off_files) {
        const std::string name = fs::path(path).stem().string();
        add(name, [path] { return load(path); }, true);
    }
    if (list) {
        for (const auto& name : full_scenes) std::printf("%s\n", name.c_str());
        return 0;
    }

    std::vector<std::string> chosen = opts.full ? full_scenes : quick_scenes;
    if (!only.empty()) chosen = only;
    for (const auto& name : chosen) {
        const bool big = std::find(big_scenes.begin(), big_scenes.end(), name) != big_scenes.end();
        if (opts.full)
            register_full(name);
        else
            register_quick(name, big);
        register_embree_all(name, opts.full, big);
    }
    if (scaling) {
        // Quick: 1k..256k here; plot.py takes the 1M point from the soup1M scene's builds.
        std::vector<std::size_t> sizes = {1 << 10, 1 << 12, 1 << 14, 1 << 16, 1 << 18};
        if (opts.full || std::find(chosen.begin(), chosen.end(), "soup1M") == chosen.end()) sizes.push_back(1 << 20);
        if (opts.full) sizes.push_back(1 << 22);
        register_scaling_all(sizes, 1);
        if (opts.full) register_scaling_all(sizes, opts.threads);
    }

    benchmark::AddCustomContext("bvh_bench_mode", opts.full ? "full" : "quick");
    benchmark::AddCustomContext("bvh_bench_flags", BVH_BENCH_FLAGS);
    benchmark::AddCustomContext("bvh_bench_embree", embree_available() ? "yes" : "no");
    benchmark::AddCustomContext("bvh_bench_threads", std::to_string(opts.threads));
    benchmark::AddCustomContext("bvh_bench_image", std::to_string(opts.image_size));
    benchmark::AddCustomContext("bvh_bench_error_rays", std::to_string(opts.error_rays));
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
