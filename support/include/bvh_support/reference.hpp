#pragma once
/// \file bvh_support/reference.hpp
/// An independent brute-force reference for the tree's queries over a triangle vector,
/// computed in long double with a different algorithm from the library's watertight test:
/// the signed volumes (Pluecker side tests) of the ray against the three edges decide the
/// hit, the plane equation gives t. It also says how *robust* each answer is, in world
/// units, so that a test excuses only genuinely ambiguous rays: those passing within a tiny
/// distance of an edge, starting or ending at a surface, or meeting two surfaces at nearly
/// the same t.
///
/// Margins are capped at `cull_distance`: the reference skips triangles whose box, grown by
/// that distance, the ray segment misses (it is brute force, not a tree), so a margin of
/// cull_distance means "at least that".

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include <bvh/aabb.hpp>
#include <bvh/hit.hpp>
#include <bvh/ray.hpp>
#include <bvh/triangle.hpp>

namespace bvh_support {

using Wide = long double;

/// The reference answer of a closest-hit query.
struct ReferenceHit {
    bool hit = false;
    std::uint32_t primitive = 0;  ///< input index of the nearest hit triangle
    Wide t = 0, u = 0, v = 0;     ///< ray parameter and barycentrics of p1 and p2
    Wide cosine = 1;              ///< |cos| of the angle between ray and triangle normal
    /// How far (world units) the ray may move before the nearest triangle stops being hit:
    /// distance to its nearest edge line, or to the ends of [tmin, tmax] along the ray.
    Wide edge_margin = 0;
    /// Distance along the ray (world units) from the nearest hit to the second-nearest.
    Wide t_gap = 0;
    /// Smallest distance by which a missed triangle is missed (edge or range), counting only
    /// triangles in front of the hit (or all of them when nothing is hit).
    Wide near_miss = 0;

    /// The answer is unambiguous for any computation whose error stays below margin().
    Wide margin() const { return hit ? std::min({edge_margin, t_gap, near_miss}) : near_miss; }
};

/// The reference answer of an any-hit (occlusion) query.
struct ReferenceAnyHit {
    bool hit = false;
    /// For a hit: the largest edge/range margin among the hit triangles (the most robust one);
    /// for a miss: the smallest near miss.
    Wide margin = 0;
};

/// How a library answer compares with the reference.
enum class Verdict {
    agree,            ///< same hit/miss, same primitive, t within tolerance
    excused,          ///< differs, but the reference says the ray is ambiguous at this tolerance
    missed,           ///< the reference hits robustly, the library reports nothing
    spurious,         ///< the library reports a hit where the reference robustly misses
    wrong_primitive,  ///< both hit, different primitives, and the difference is not ambiguous
    wrong_t,          ///< the same primitive, but t is off by more than the tolerance
};

inline const char* to_string(Verdict verdict) {
    switch (verdict) {
        case Verdict::agree: return "agree";
        case Verdict::excused: return "excused";
        case Verdict::missed: return "missed";
        case Verdict::spurious: return "spurious";
        case Verdict::wrong_primitive: return "wrong primitive";
        case Verdict::wrong_t: return "wrong t";
    }
    return "?";
}

/// Largest absolute coordinate of `box` (1 for an empty box): the scale that rounding
/// errors of coordinates are relative to.
template <class T>
Wide coordinate_scale(const bvh::Aabb<T>& box) {
    if (box.empty()) return 1;
    Wide scale = 0;
    for (int axis = 0; axis < 3; ++axis)
        scale = std::max({scale, std::fabs(Wide(box.min[axis])), std::fabs(Wide(box.max[axis]))});
    return scale > 0 ? scale : 1;
}

/// A tolerance in world units for a computation in T over coordinates up to `scale`:
/// `ulps` units of roundoff of the largest coordinate.
template <class T>
Wide tolerance_for(Wide scale, Wide ulps = 64) {
    return ulps * Wide(std::numeric_limits<T>::epsilon()) * scale;
}

/// Brute-force queries over a copy of `triangles` (input order = primitive index). Its
/// inside test takes Pluecker volumes of vertices relative to the ray origin, products of two
/// distances that cancel to distance times size: it is reliable for triangles larger than
/// about 2^-50 of their distance from the ray origin in long double (a triangle 2^-56 of it,
/// an instance far across a large world, was "hit" with barycentrics of 1e16).
template <class T>
class Reference {
public:
    /// `cull_distance` (world units) caps the margins; pass a few times the largest
    /// tolerance you will judge with.
    Reference(std::vector<bvh::Triangle<T>> triangles, Wide cull_distance)
        : triangles_(std::move(triangles)), cull_(cull_distance) {
        boxes_.reserve(triangles_.size());
        for (const auto& t : triangles_) {
            Box box;
            for (int axis = 0; axis < 3; ++axis) {
                box.lo[axis] = std::min({double(t.p0[axis]), double(t.p1[axis]), double(t.p2[axis])});
                box.hi[axis] = std::max({double(t.p0[axis]), double(t.p1[axis]), double(t.p2[axis])});
            }
            boxes_.push_back(box);
        }
    }

    const std::vector<bvh::Triangle<T>>& triangles() const { return triangles_; }
    Wide cull_distance() const { return cull_; }

    /// The nearest triangle hit with t in [tmin, tmax] (smallest index among equal t).
    ReferenceHit closest_hit(const bvh::Ray<T>& ray) const {
        ReferenceHit best;
        best.near_miss = cull_;
        if (!bvh::is_valid(ray)) return best;
        const Prepared r(ray, cull_);
        std::vector<Candidate> candidates;
        for (std::uint32_t i = 0; i < triangles_.size(); ++i) {
            if (!near(r, boxes_[i])) continue;
            const Candidate c = test(r, i);
            if (c.hit && (!best.hit || c.t < best.t)) {
                best.hit = true;
                best.primitive = i;
                best.t = c.t;
                best.u = c.u;
                best.v = c.v;
                best.cosine = c.cosine;
                best.edge_margin = std::min(c.margin, cull_);
            }
            candidates.push_back(c);
        }
        best.t_gap = cull_;
        for (const Candidate& c : candidates) {
            if (best.hit && c.index == best.primitive) continue;
            if (c.hit) {
                best.t_gap = std::min(best.t_gap, (c.t - best.t) * r.length);
            } else if (!best.hit || !(c.t > best.t)) {  // a NaN t (ray parallel to the plane) counts
                best.near_miss = std::min(best.near_miss, -c.margin);
            }
        }
        return best;
    }

    /// Whether any triangle is hit with t in [tmin, tmax], and how robustly.
    ReferenceAnyHit any_hit(const bvh::Ray<T>& ray) const {
        ReferenceAnyHit answer;
        answer.margin = cull_;
        if (!bvh::is_valid(ray)) return answer;
        const Prepared r(ray, cull_);
        Wide best_hit = -1, nearest_miss = cull_;
        for (std::uint32_t i = 0; i < triangles_.size(); ++i) {
            if (!near(r, boxes_[i])) continue;
            const Candidate c = test(r, i);
            if (c.hit)
                best_hit = std::max(best_hit, c.margin);
            else
                nearest_miss = std::min(nearest_miss, -c.margin);
        }
        answer.hit = best_hit >= 0;
        answer.margin = answer.hit ? std::min(best_hit, cull_) : nearest_miss;
        return answer;
    }

    /// Input indices (ascending) of the triangles whose vertex box overlaps the closed `region`.
    std::vector<std::uint32_t> query(const bvh::Aabb<T>& region) const {
        std::vector<std::uint32_t> result;
        for (std::uint32_t i = 0; i < triangles_.size(); ++i) {
            bool overlap = true;
            for (int axis = 0; axis < 3; ++axis)
                overlap = overlap && boxes_[i].lo[axis] <= double(region.max[axis]) &&
                          double(region.min[axis]) <= boxes_[i].hi[axis];
            if (overlap) result.push_back(i);
        }
        return result;
    }

    /// Compares a library closest hit with the reference answer `ref` for `ray`, allowing
    /// `tolerance` world units of error. A disagreement is excused only when ref.margin() is
    /// below the tolerance and the library's triangle is itself a near hit at its t, and every
    /// reference hit it skipped could be lost to such an error (see nearest_unlosable_hit); a
    /// library miss likewise only when every reference hit could be lost.
    Verdict judge(const bvh::Ray<T>& ray, const ReferenceHit& ref, const std::optional<bvh::Hit<T>>& hit,
                  Wide tolerance) const {
        const Prepared r(ray, cull_);
        const auto t_ok = [&](Wide t_reference, Wide t_library, Wide cosine) {
            // A grazing ray meets the plane at an ill-conditioned t: allow 1/cos more.
            return std::fabs(t_library - t_reference) * r.length <= tolerance / std::max(cosine, Wide(1e-4));
        };
        if (!ref.hit && !hit) return Verdict::agree;
        if (ref.hit && hit && hit->primitive == ref.primitive)
            return t_ok(ref.t, Wide(hit->t), ref.cosine) ? Verdict::agree : Verdict::wrong_t;
        const bool ambiguous = ref.margin() < tolerance;
        if (hit && hit->primitive < triangles_.size()) {
            const Candidate c = test(r, hit->primitive);
            const Wide slack = tolerance / std::max(c.cosine, Wide(1e-4));
            bool nearest = !ref.hit || (c.t - ref.t) * r.length <= slack;
            if (!nearest && ambiguous) nearest = (c.t - nearest_unlosable_hit(r, tolerance)) * r.length <= slack;
            const bool plausible = c.margin > -tolerance && t_ok(c.t, Wide(hit->t), c.cosine) && nearest;
            if (ambiguous && plausible) return Verdict::excused;
        } else if (!hit && ambiguous && std::isinf(nearest_unlosable_hit(r, tolerance))) {
            return Verdict::excused;
        }
        if (ref.hit && !hit) return Verdict::missed;
        if (!ref.hit && hit) return Verdict::spurious;
        return Verdict::wrong_primitive;
    }

    /// Compares a library any-hit answer with the reference.
    static Verdict judge(const ReferenceAnyHit& ref, bool hit, Wide tolerance) {
        if (ref.hit == hit) return Verdict::agree;
        if (ref.margin < tolerance) return Verdict::excused;
        return ref.hit ? Verdict::missed : Verdict::spurious;
    }

private:
    /// A triangle's vertex box; double is exact for the float and double inputs.
    struct Box {
        double lo[3], hi[3];
    };
    struct Prepared {
        Wide o[3], d[3], tmin, tmax, length;
        double fast_o[3], fast_d[3], inverse[3], range_slack = 0;  // for the cheap culling test
        Prepared(const bvh::Ray<T>& ray, Wide cull) : tmin(ray.tmin), tmax(ray.tmax) {
            for (int axis = 0; axis < 3; ++axis) {
                o[axis] = ray.origin[axis];
                d[axis] = ray.direction[axis];
                fast_o[axis] = double(ray.origin[axis]);
                fast_d[axis] = double(ray.direction[axis]);
                inverse[axis] = 1 / fast_d[axis];
            }
            length = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
            range_slack = 2 * double(cull / length);
        }
    };
    struct Candidate {
        std::uint32_t index = 0;
        bool hit = false;
        Wide t = 0, u = 0, v = 0, cosine = 0;
        /// Signed distance to changing the answer: >= 0 for a hit (distance to the nearest
        /// edge line or range end), < 0 for a miss (minus the distance it is missed by).
        Wide margin = 0;
    };

    /// False when the ray segment stays farther than cull_ from the triangle's box, i.e. the
    /// triangle is missed by more than any margin we report.
    /// Computed in double with the reciprocal direction (fast); its rounding is far below
    /// cull_, which is at least 64 ulps of the scene's coordinates.
    bool near(const Prepared& r, const Box& box) const {
        const double cull = double(cull_);
        double enter = double(r.tmin), exit = double(r.tmax);
        for (int axis = 0; axis < 3; ++axis) {
            const double lo = box.lo[axis] - cull - r.fast_o[axis], hi = box.hi[axis] + cull - r.fast_o[axis];
            if (r.fast_d[axis] == 0) {
                if (lo > 0 || hi < 0) return false;
                continue;
            }
            const double t0 = lo * r.inverse[axis], t1 = hi * r.inverse[axis];
            enter = std::max(enter, std::min(t0, t1));
            exit = std::min(exit, std::max(t0, t1));
        }
        // The range ends are widened too (twice cull_ along the ray).
        return enter <= exit + r.range_slack;
    }

    static void cross(const Wide* a, const Wide* b, Wide* out) {
        out[0] = a[1] * b[2] - a[2] * b[1];
        out[1] = a[2] * b[0] - a[0] * b[2];
        out[2] = a[0] * b[1] - a[1] * b[0];
    }
    static Wide dot(const Wide* a, const Wide* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
    /// The vertices of triangle `index` relative to the ray origin, in Wide (exact).
    void relative_vertices(const Prepared& r, std::uint32_t index, Wide (&p)[3][3]) const {
        const bvh::Triangle<T>& tri = triangles_[index];
        const bvh::Vec3<T>* vertices[3] = {&tri.p0, &tri.p1, &tri.p2};
        for (int k = 0; k < 3; ++k)
            for (int axis = 0; axis < 3; ++axis) p[k][axis] = Wide((*vertices[k])[axis]) - r.o[axis];
    }

    /// The Pluecker test: the sign of dot(d, cross(a, b)) (a, b = edge ends relative to the
    /// origin) tells on which side of edge ab the ray passes; |value| / |cross(d, b - a)| is
    /// the distance between the ray line and the edge line.
    Candidate test(const Prepared& r, std::uint32_t index) const {
        Wide p[3][3];
        relative_vertices(r, index, p);
        Wide volume[3], distance_scale[3];
        for (int k = 0; k < 3; ++k) {  // edge k runs from vertex k to vertex k+1, opposite vertex k+2
            const Wide* a = p[k];
            const Wide* b = p[(k + 1) % 3];
            Wide c[3], e[3], de[3];
            cross(a, b, c);
            volume[k] = dot(r.d, c);
            for (int axis = 0; axis < 3; ++axis) e[axis] = b[axis] - a[axis];
            cross(r.d, e, de);
            distance_scale[k] = std::sqrt(dot(de, de));
        }
        Candidate result;
        result.index = index;
        // The edges from the vertices themselves (exact in Wide for vertices of like exponents),
        // not from p: p carries the rounding of vertex - origin, which is relative to the
        // distance from the origin, not to the triangle's size.
        const bvh::Triangle<T>& tri = triangles_[index];
        Wide e1[3], e2[3], n[3];
        for (int axis = 0; axis < 3; ++axis) {
            e1[axis] = Wide(tri.p1[axis]) - Wide(tri.p0[axis]);
            e2[axis] = Wide(tri.p2[axis]) - Wide(tri.p0[axis]);
        }
        cross(e1, e2, n);
        // dot(d, n), which the three volumes also sum to; but each volume is of the order of
        // distance^2 and their sum of size^2, so summing them cancels: for a triangle 10^4 times
        // smaller than its distance from the origin it lost 11 digits of the 19, enough to put
        // t 200 ulps of double off (a double soup at 1e-173).
        const Wide sum = dot(r.d, n);
        const Wide n_length = std::sqrt(dot(n, n));
        if (sum == 0 || n_length == 0) {  // ray parallel to the plane, or a degenerate triangle
            result.t = std::numeric_limits<Wide>::quiet_NaN();
            result.margin = -0.0L;
            return result;
        }
        result.t = dot(n, p[0]) / sum;
        result.cosine = std::fabs(sum) / (n_length * r.length);
        // Barycentric weight of vertex k+2 is volume[k] / sum.
        result.u = volume[2] / sum;  // edge 2 (p2 -> p0) is opposite p1
        result.v = volume[0] / sum;  // edge 0 (p0 -> p1) is opposite p2
        Wide margin = std::numeric_limits<Wide>::infinity();
        for (int k = 0; k < 3; ++k) {
            const Wide signed_volume = sum > 0 ? volume[k] : -volume[k];
            const Wide distance = distance_scale[k] > 0 ? signed_volume / distance_scale[k] : 0;
            margin = std::min(margin, distance);
        }
        margin = std::min(margin, (result.t - r.tmin) * r.length);
        if (std::isfinite(r.tmax)) margin = std::min(margin, (r.tmax - result.t) * r.length);
        result.margin = margin;
        result.hit = margin >= 0;
        return result;
    }

    /// The smallest t of the reference hits that no error within `tolerance` can lose
    /// (infinity if none). A hit can be lost when it lies within the tolerance of tmin (a ray
    /// starting just past it), or within the tolerance of an edge where no other triangle
    /// comes as close at that t from across that edge: a ray moved off one triangle falls on
    /// the other, so skipping both is a crack, not rounding. A triangle on the same side (a
    /// duplicate, or an overlapping one) is no such neighbour: at an edge of an open surface
    /// every copy can be missed alike.
    Wide nearest_unlosable_hit(const Prepared& r, Wide tolerance) const {
        std::vector<Candidate> candidates;
        for (std::uint32_t i = 0; i < triangles_.size(); ++i)
            if (near(r, boxes_[i])) candidates.push_back(test(r, i));
        Wide nearest = std::numeric_limits<Wide>::infinity();
        for (const Candidate& h : candidates) {
            if (!h.hit) continue;
            bool losable = (h.t - r.tmin) * r.length < tolerance;
            if (!losable && h.margin < tolerance) {
                const Wide slack = tolerance / std::max(h.cosine, Wide(1e-4));
                losable = std::none_of(candidates.begin(), candidates.end(), [&](const Candidate& other) {
                    return other.index != h.index && std::fabs(other.margin) < tolerance &&
                           std::fabs(other.t - h.t) * r.length <= slack &&
                           across_near_edge(r, h.index, other.index, tolerance);
                });
            }
            if (!losable) nearest = std::min(nearest, h.t);
        }
        return nearest;
    }

    /// Whether triangle `other` reaches across an edge of triangle `index` that the ray passes
    /// within `tolerance` of: seen along the ray (sides of the plane through the edge and the
    /// ray's direction), one of its vertices lies beyond that edge by more than the tolerance,
    /// opposite the third vertex of `index`. True as well when that vertex itself lies within
    /// the tolerance of the plane (a triangle seen edge-on: no side to tell), so that only
    /// clear cases count as the same side.
    bool across_near_edge(const Prepared& r, std::uint32_t index, std::uint32_t other, Wide tolerance) const {
        Wide p[3][3], q[3][3];
        relative_vertices(r, index, p);
        relative_vertices(r, other, q);
        for (int k = 0; k < 3; ++k) {
            const Wide* a = p[k];
            const Wide* b = p[(k + 1) % 3];
            const Wide* c = p[(k + 2) % 3];
            Wide ab[3], normal[3], ac[3];
            for (int axis = 0; axis < 3; ++axis) ab[axis] = b[axis] - a[axis], ac[axis] = c[axis] - a[axis];
            cross(r.d, ab, normal);  // of the plane through the edge along the ray
            const Wide normal_length = std::sqrt(dot(normal, normal));
            if (!(normal_length > 0)) continue;
            Wide ends[3];
            cross(a, b, ends);
            if (!(std::fabs(dot(r.d, ends)) < tolerance * normal_length)) continue;  // not near this edge
            const Wide own_side = dot(normal, ac) / normal_length;
            if (!(std::fabs(own_side) > tolerance)) return true;
            for (const auto& vertex : q) {
                Wide av[3];
                for (int axis = 0; axis < 3; ++axis) av[axis] = vertex[axis] - a[axis];
                const Wide side = dot(normal, av) / normal_length;
                if (own_side > 0 ? side < -tolerance : side > tolerance) return true;
            }
        }
        return false;
    }

    std::vector<bvh::Triangle<T>> triangles_;
    std::vector<Box> boxes_;
    Wide cull_;
};

}  // namespace bvh_support
