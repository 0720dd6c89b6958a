#pragma once
/// \file bench/embree_scene.hpp
/// Intel Embree 3 on the bench's scenes and rays, for side-by-side figures. Only compiled
/// when CMake finds Embree (BVH_HAVE_EMBREE).

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>
#include <sys/types.h>

#include <embree3/rtcore.h>

#include <bvh/hit.hpp>
#include <bvh/ray.hpp>

#include "scenes.hpp"

namespace bench {

/// Our ray as Embree's.
inline void set_embree_ray(RTCRay& ray, const bvh::Ray<float>& r) {
    ray.org_x = r.origin.x, ray.org_y = r.origin.y, ray.org_z = r.origin.z;
    ray.dir_x = r.direction.x, ray.dir_y = r.direction.y, ray.dir_z = r.direction.z;
    ray.tnear = r.tmin, ray.tfar = r.tmax, ray.time = 0, ray.mask = ~0u, ray.id = 0, ray.flags = 0;
}

/// rtcIntersect1 on `scene`: the ray and hit records, or nothing.
inline std::optional<RTCRayHit> embree_intersect(RTCScene scene, const bvh::Ray<float>& r) {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    RTCRayHit ray_hit;
    set_embree_ray(ray_hit.ray, r);
    ray_hit.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    ray_hit.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(scene, &context, &ray_hit);
    if (ray_hit.hit.geomID == RTC_INVALID_GEOMETRY_ID) return std::nullopt;
    return ray_hit;
}

/// rtcOccluded1 on `scene`: true when anything is hit in [tmin, tmax].
inline bool embree_occluded(RTCScene scene, const bvh::Ray<float>& r) {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    RTCRay ray;
    set_embree_ray(ray, r);
    rtcOccluded1(scene, &context, &ray);
    return ray.tfar < 0;  // Embree sets tfar to -inf on a hit
}

/// An Embree device that counts the bytes it has allocated.
class EmbreeDevice {
public:
    /// `config` as for rtcNewDevice, e.g. "threads=1"; nullptr = all hardware threads.
    explicit EmbreeDevice(const char* config) : device_(rtcNewDevice(config)) {
        if (!device_) throw std::runtime_error("bvh_bench: rtcNewDevice failed");
        rtcSetDeviceMemoryMonitorFunction(device_, &EmbreeDevice::monitor, this);
    }
    ~EmbreeDevice() { rtcReleaseDevice(device_); }
    EmbreeDevice(const EmbreeDevice&) = delete;
    EmbreeDevice& operator=(const EmbreeDevice&) = delete;

    RTCDevice get() const { return device_; }
    /// Bytes currently allocated by the device.
    std::int64_t bytes() const { return bytes_.load(); }

private:
    static bool monitor(void* self, ssize_t bytes, bool) {
        static_cast<EmbreeDevice*>(self)->bytes_.fetch_add(std::int64_t(bytes));
        return true;
    }
    RTCDevice device_;
    std::atomic<std::int64_t> bytes_{0};
};

/// One triangle geometry (unshared vertices, like our primitives) in its own scene. The vertex
/// and index buffers belong to the application and are shared with Embree
/// (rtcSetSharedGeometryBuffer), as a renderer that already holds its meshes would do: the
/// device's memory monitor then counts what Embree itself allocates (its BVH and leaf data),
/// which is the figure to hold our tree's memory against.
class EmbreeScene {
public:
    /// Sets the geometry up; the acceleration structure is built by commit(). Embree refits
    /// (RTC_BUILD_QUALITY_REFIT for the geometry) only in a scene of RTC_BUILD_QUALITY_LOW,
    /// its two-level mode; `geometry_quality` defaults to the scene's.
    EmbreeScene(const EmbreeDevice& device, const Triangles& triangles, RTCBuildQuality quality,
                std::optional<RTCBuildQuality> geometry_quality = std::nullopt)
        : scene_(rtcNewScene(device.get())), vertices_(9 * triangles.size() + 1), indices_(3 * triangles.size()) {
        rtcSetSceneBuildQuality(scene_, quality);
        if (geometry_quality == RTC_BUILD_QUALITY_REFIT) rtcSetSceneFlags(scene_, RTC_SCENE_FLAG_DYNAMIC);
        RTCGeometry geometry = rtcNewGeometry(device.get(), RTC_GEOMETRY_TYPE_TRIANGLE);
        write_vertices(triangles);
        for (std::size_t i = 0; i < 3 * triangles.size(); ++i) indices_[i] = unsigned(i);
        // One float of padding: Embree may read 16 bytes at the last vertex.
        rtcSetSharedGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, vertices_.data(), 0,
                                   3 * sizeof(float), 3 * triangles.size());
        rtcSetSharedGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, indices_.data(), 0,
                                   3 * sizeof(unsigned), triangles.size());
        rtcSetGeometryBuildQuality(geometry, geometry_quality.value_or(quality));
        rtcCommitGeometry(geometry);
        rtcAttachGeometry(scene_, geometry);
        rtcReleaseGeometry(geometry);
    }
    ~EmbreeScene() { rtcReleaseScene(scene_); }
    EmbreeScene(const EmbreeScene&) = delete;
    EmbreeScene& operator=(const EmbreeScene&) = delete;

    /// Adds scene flags before the build (commit), e.g. RTC_SCENE_FLAG_ROBUST: Embree's
    /// conservative node test and edge test, its own answer to what our precision contract asks.
    void add_flags(RTCSceneFlags flags) { rtcSetSceneFlags(scene_, RTCSceneFlags(rtcGetSceneFlags(scene_) | flags)); }

    /// Builds the acceleration structure (or refits it, see the constructor).
    void commit() { rtcCommitScene(scene_); }
    /// The Embree scene (to instance it, bench/instances.cpp).
    RTCScene get() const { return scene_; }

    /// New positions for the same triangles; commit() then rebuilds or refits.
    void move(const Triangles& triangles) {
        write_vertices(triangles);
        RTCGeometry geometry = rtcGetGeometry(scene_, 0);
        rtcUpdateGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0);
        rtcCommitGeometry(geometry);
    }

    /// rtcIntersect1: the nearest hit, with Hit::primitive the input triangle index.
    std::optional<bvh::Hit<float>> closest_hit(const bvh::Ray<float>& r) const {
        const auto h = embree_intersect(scene_, r);
        if (!h) return std::nullopt;
        return bvh::Hit<float>{h->hit.primID, h->ray.tfar, h->hit.u, h->hit.v};
    }

    /// rtcOccluded1: true when anything is hit in [tmin, tmax].
    bool any_hit(const bvh::Ray<float>& r) const { return embree_occluded(scene_, r); }

private:
    void write_vertices(const Triangles& triangles) {
        for (std::size_t i = 0; i < triangles.size(); ++i) {
            const bvh::Vec3<float>* p[3] = {&triangles[i].p0, &triangles[i].p1, &triangles[i].p2};
            for (int k = 0; k < 3; ++k)
                for (int axis = 0; axis < 3; ++axis) vertices_[9 * i + 3 * k + axis] = (*p[k])[axis];
        }
    }

    RTCScene scene_;
    std::vector<float> vertices_;
    std::vector<unsigned> indices_;
};

}  // namespace bench
