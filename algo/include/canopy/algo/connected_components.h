// Connected components by breadth-first growth over a preallocated queue:
// the one flood fill of algo, used by the trunk regions (trunk_detector),
// the water bodies (water) and the obstacle groups of the map
// (obstacle_clusterer).
//
// The caller owns the marks (which cells are open, which taken): it claims
// the seed, and its visit/claim callbacks claim each neighbour they push, so
// every cell enters the queue at most once and the queue never holds more
// than `capacity` cells. The queue is also the component's member list, in
// visiting order, until the next grow().
//
// Allocation: the constructor sizes the queue (start-up); grow() does not
// allocate. One thread at a time (the stage's own).
#pragma once

#include <cstddef>
#include <span>
#include <vector>

namespace canopy::algo {

class ComponentGrower {
  public:
    ComponentGrower() = default;
    // capacity: the most cells one component can have (the raster's size).
    explicit ComponentGrower(size_t capacity) : queue_(capacity) {}

    // Grows the component of `seed` (already claimed): takes cells first in,
    // first out and calls visit(index, push) for each; visit pushes the
    // neighbours it claims with push(index). Returns the member count.
    template <typename Visit>
    size_t grow(int seed, Visit&& visit) {
        size_t head = 0;
        count_ = 0;
        queue_[count_++] = seed;
        const auto push = [this](int index) { queue_[count_++] = index; };
        while (head < count_) visit(queue_[head++], push);
        return count_;
    }

    // 4-connected growth in a row-major raster `width` wide, limited to rows
    // [rowBegin, rowEnd): claim(index) says whether a neighbour joins (and
    // marks it taken); onMember(index) sees every member once, in visiting
    // order. Neighbours are tried left, right, up, down.
    template <typename Claim, typename OnMember>
    size_t grow4(int seed, int width, int rowBegin, int rowEnd, Claim&& claim,
                 OnMember&& onMember) {
        return grow(seed, [&](int index, const auto& push) {
            onMember(index);
            const int row = index / width;
            const int col = index % width;
            if (col > 0 && claim(index - 1)) push(index - 1);
            if (col + 1 < width && claim(index + 1)) push(index + 1);
            if (row > rowBegin && claim(index - width)) push(index - width);
            if (row + 1 < rowEnd && claim(index + width)) push(index + width);
        });
    }

    // The members of the last component, in visiting order (the caller may
    // reorder them in place).
    std::span<int> members() { return {queue_.data(), count_}; }
    std::span<const int> members() const { return {queue_.data(), count_}; }
    size_t capacity() const { return queue_.size(); }

  private:
    std::vector<int> queue_;
    size_t count_ = 0;
};

}  // namespace canopy::algo
