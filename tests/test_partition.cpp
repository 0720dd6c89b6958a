// The binned SAH's partitions. The tree depends on the order a partition leaves, so
// block_partition must leave exactly the order of the Hoare scheme std::partition runs, and
// parallel_partition block_partition's, on any number of workers.

#include <algorithm>
#include <bvh/split/parallel_partition.hpp>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

#include "test_support.hpp"

namespace {

using Ref = bvh::PrimitiveRef<float>;

std::vector<Ref> random_refs(std::size_t n, std::uint32_t seed) {
    bvh_support::Random random(seed);
    std::vector<Ref> refs;
    for (std::uint32_t i = 0; i < n; ++i) {
        const bvh::Vec3<float> c(float(random.uniform(0, 1)), float(random.uniform(0, 1)), float(random.uniform(0, 1)));
        refs.push_back({{c - 0.01f, c + float(random.uniform(0.001, 0.05))}, c, i});
    }
    return refs;
}

/// Left when the centroid's x is below `position`; a type, as the library's BinSide is.
struct Below {
    float position;
    bool operator()(const Ref& ref) const { return ref.centroid.x < position; }
};

/// Left as a table says, by input index: patterns a random scene rarely makes.
struct BySide {
    const std::vector<char>* left;
    bool operator()(const Ref& ref) const { return (*left)[ref.index] != 0; }
};

/// Sides of n primitives in input order: every one misplaced, alternating, runs of 7, the
/// left-goers all at the end or all at the start, mostly one side, random.
std::vector<std::vector<char>> side_patterns(std::size_t n, std::uint32_t seed) {
    bvh_support::Random random(seed);
    std::vector<std::vector<char>> patterns(8, std::vector<char>(n));
    for (std::size_t i = 0; i < n; ++i) {
        patterns[0][i] = i >= n / 3;  // the first n/3 go right, where the left side will be
        patterns[1][i] = i % 2;
        patterns[2][i] = (i / 7) % 2;
        patterns[3][i] = i + 5 >= n;  // a few left-goers, all in the last piece
        patterns[4][i] = i < 5;       // a few, all in the first piece (already in place)
        patterns[5][i] = random.uniform(0, 1) < 0.9;
        patterns[6][i] = random.uniform(0, 1) < 0.1;
        patterns[7][i] = random.uniform(0, 1) < 0.5;
    }
    return patterns;
}

/// The specification, written out: the k-th primitive from the front that goes right trades
/// places with the k-th from the back that goes left, while the first lies before the second.
template <class GoesLeft>
std::vector<Ref> hoare_order(std::vector<Ref> refs, const GoesLeft& goes_left) {
    std::vector<std::size_t> to_right, to_left;
    for (std::size_t i = 0; i < refs.size(); ++i)
        if (!goes_left(refs[i])) to_right.push_back(i);
    for (std::size_t i = refs.size(); i-- > 0;)
        if (goes_left(refs[i])) to_left.push_back(i);
    for (std::size_t k = 0; k < std::min(to_right.size(), to_left.size()) && to_right[k] < to_left[k]; ++k)
        std::swap(refs[to_right[k]], refs[to_left[k]]);
    return refs;
}

bool same_order(const std::vector<Ref>& a, const std::vector<Ref>& b) {
    if (a.size() != b.size()) return false;
    for (std::size_t i = 0; i < a.size(); ++i)
        if (a[i].index != b[i].index) return false;
    return true;
}

template <class GoesLeft>
std::size_t count_left(const std::vector<Ref>& refs, const GoesLeft& goes_left) {
    return std::size_t(std::count_if(refs.begin(), refs.end(), goes_left));
}

const std::size_t sizes[] = {0,  1,  2,   3,   15,  16,  17,  31,  32,  33,   63,
                             64, 65, 127, 128, 129, 200, 255, 256, 257, 1000, 5000};
const float positions[] = {-1.0f, 0.05f, 0.5f, 0.93f, 2.0f};  // none left, few, half, most, all

}  // namespace

TEST_CASE("block_partition leaves the Hoare order and tells the boxes every primitive's side", "[build][partition]") {
    std::size_t swapped = 0;  // cases whose order differs from the input's, so the check can tell
    for (const std::size_t n : sizes) {
        for (const float position : positions) {
            CAPTURE(n, position);
            const std::vector<Ref> input = random_refs(n, std::uint32_t(n) + 7);
            const Below goes_left{position};
            const std::vector<Ref> expected = hoare_order(input, goes_left);
            std::vector<Ref> refs = input;
            bvh::detail::SideBounds<float> sides;
            const Ref* middle = bvh::detail::block_partition(refs.data(), refs.data() + n, sides, goes_left);
            CHECK(std::size_t(middle - refs.data()) == count_left(input, goes_left));
            CHECK(same_order(refs, expected));
            swapped += !same_order(refs, input);
            // The boxes of each side, against unions over the result.
            bvh::Aabb<float> boxes[2], centroids[2];
            for (std::size_t i = 0; i < n; ++i) {
                const int side = refs.data() + i < middle ? 0 : 1;
                boxes[side].extend(refs[i].bounds);
                centroids[side].extend(refs[i].centroid);
            }
            for (int side = 0; side < 2; ++side) {
                CHECK(test::same_box(sides.child(side).bounds, boxes[side]));
                CHECK(test::same_box(sides.child(side).centroid_bounds, centroids[side]));
            }
        }
    }
    CHECK(swapped > 20);
}

TEST_CASE("parallel_partition leaves block_partition's order on any number of workers", "[build][partition][threads]") {
    bvh::ThreadPool pool(3);
    test::OneByOne two(2), five(5);
    bvh::Executor* executors[] = {&pool, &two, &five};
    for (const std::size_t n :
         {std::size_t(2), std::size_t(100), std::size_t(1000), std::size_t(4097), std::size_t(30000)}) {
        for (const float position : positions) {
            const std::vector<Ref> input = random_refs(n, std::uint32_t(n) + 11);
            const Below goes_left{position};
            std::vector<Ref> expected = input;
            bvh::detail::NoBoxes no_boxes;
            const std::size_t left =
                std::size_t(bvh::detail::block_partition(expected.data(), expected.data() + n, no_boxes, goes_left) -
                            expected.data());
            for (bvh::Executor* executor : executors) {
                for (const std::size_t min_parallel : {std::size_t(2), std::size_t(16), std::size_t(1000)}) {
                    CAPTURE(n, position, executor->size(), min_parallel);
                    std::vector<Ref> refs = input;
                    const Ref* middle = bvh::detail::parallel_partition(
                        bvh::Isa::automatic, refs.data(), refs.data() + n, left, goes_left, *executor, min_parallel);
                    REQUIRE(middle == refs.data() + left);
                    CHECK(same_order(refs, expected));
                    // A wrong count of the left side is refused, and nothing moves.
                    for (const std::size_t wrong : {left + 1, left - 1}) {
                        if (wrong > n) continue;
                        std::vector<Ref> untouched = input;
                        CHECK(bvh::detail::parallel_partition(bvh::Isa::automatic, untouched.data(),
                                                              untouched.data() + n, wrong, goes_left, *executor,
                                                              min_parallel) == nullptr);
                        CHECK(same_order(untouched, input));
                    }
                }
            }
        }
    }
}

TEST_CASE("parallel_partition pairs across pieces for any pattern of sides and any worker count",
          "[build][partition][threads]") {
    // Pieces without misplaced primitives, pairs whose partner starts a piece, partners several
    // pieces away: what uniform random sides with few pieces rarely give.
    std::size_t cases = 0;
    for (std::size_t n = 2; n <= 160; n += (n < 40 ? 1 : 7)) {
        const std::vector<Ref> input = random_refs(n, std::uint32_t(n));
        for (const std::vector<char>& sides : side_patterns(n, std::uint32_t(n) * 3 + 1)) {
            const BySide goes_left{&sides};
            const std::vector<Ref> expected = hoare_order(input, goes_left);
            const std::size_t left = count_left(input, goes_left);
            for (std::size_t workers = 1; workers <= 9; ++workers) {
                test::OneByOne executor(workers);
                std::vector<Ref> refs = input;
                const Ref* middle = bvh::detail::parallel_partition(bvh::Isa::automatic, refs.data(), refs.data() + n,
                                                                    left, goes_left, executor, 2);
                const bool right = middle == refs.data() + left && same_order(refs, expected);
                if (!right) {
                    CAPTURE(n, workers, left);
                    CHECK(middle == refs.data() + left);
                    CHECK(same_order(refs, expected));
                }
                ++cases;
            }
        }
    }
    CHECK(cases > 4000);
}

TEST_CASE("for_each_piece covers the range once, in contiguous pieces, one per worker at most", "[build][threads]") {
    test::OneByOne five(5);
    for (const std::size_t count :
         {std::size_t(0), std::size_t(1), std::size_t(7), std::size_t(100), std::size_t(1001)}) {
        for (const std::size_t min_parallel : {std::size_t(1), std::size_t(2), std::size_t(10), std::size_t(5000)}) {
            CAPTURE(count, min_parallel);
            std::vector<int> seen(count, 0);
            std::vector<std::size_t> begins(5, count + 1), ends(5, 0);
            const std::size_t pieces = bvh::detail::for_each_piece(
                five, count, min_parallel, [&](std::size_t piece, std::size_t begin, std::size_t end) {
                    begins.at(piece) = begin;
                    ends.at(piece) = end;
                    for (std::size_t i = begin; i < end; ++i) ++seen[i];
                });
            CHECK(pieces == bvh::detail::pieces_for(five, count, min_parallel));
            CHECK(pieces >= 1);
            CHECK(pieces <= 5);
            CHECK(std::count(seen.begin(), seen.end(), 1) == std::ptrdiff_t(count));
            CHECK(begins[0] == 0);
            for (std::size_t p = 1; p < pieces; ++p) CHECK(begins[p] == ends[p - 1]);
            CHECK(ends[pieces - 1] == count);
            if (count >= 2 * min_parallel) CHECK(pieces > 1);
        }
    }
}
