// A trunk found in one frame, before it becomes a TrunkObject, and the
// frame's fixed-capacity list of them: what every stage of the trunk
// detector (trunk_detector.h) hands to the next.
// Frame path: the list is sized once (create()); nothing here allocates.
#pragma once

#include <algorithm>
#include <vector>

namespace canopy::algo::trunks {

// Its axis u = centre + slope * (v - vRef), its edge lines (first and last
// trunk column) through leftEdge/rightEdge at vRef, spreading from the axis
// with the width (edge fit), and its disparity d = dRef + dSlope * (v - vRef).
struct Candidate {
    double vRef = 0.0;
    double slope = 0.0;  // columns per row (tan of the image tilt)
    double leftEdge = 0.0;
    double rightEdge = 0.0;
    double dRef = 0.0;
    double dSlope = 0.0;
    double dSigmaPx = 0.0;  // residual of the disparity fit
    double meanDisparityPx = 0.0;
    int vTop = 0;
    int vBottom = 0;
    int pixelCount = 0;
    double edgeStrength = 0.0;  // mean |intensity step| along both edges, grey levels
    double visibleHeightM = 0.0;
    double regionWidthPx = 0.0;    // the grown region's width from its second moments
    double confidenceScale = 1.0;  // < 1: carried by tracking, not found this frame
    bool carried = false;
    // Its strip reaches the image's left/right side: the edge lies where
    // matching stops, with no silhouette seen beyond it (step 4b).
    bool openLeft = false;
    bool openRight = false;
    // Short and at the image side with another depth above it: a trunk
    // only as the continuation of a track (step 6), else dropped.
    bool needsTrack = false;

    // Relative change of the image width per row (step 4): width(v) =
    // width(vRef) * (1 + widthGrowthPerRow * (v - vRef)).
    double widthGrowthPerRow = 0.0;

    double disparityAt(double v) const { return dRef + dSlope * (v - vRef); }
    // Columns per row of one edge line: the axis's slant, minus (left)
    // or plus (right) half the width's change per row.
    double edgeSlope(bool left) const {
        const double spread = 0.5 * (rightEdge - leftEdge + 1.0) * widthGrowthPerRow;
        return left ? slope - spread : slope + spread;
    }
    // The edge line's column at row v (not clamped to the image).
    double edgeAt(bool left, double v) const {
        return (left ? leftEdge : rightEdge) + edgeSlope(left) * (v - vRef);
    }
    // The edge line's outermost column over rows vTop..vBottom.
    double outerColumn(bool left) const {
        const double top = edgeAt(left, vTop), bottom = edgeAt(left, vBottom);
        return left ? std::min(top, bottom) : std::max(top, bottom);
    }
    // widthGrowthPerRow for a reference row moved to v.
    double widthGrowthAt(double v) const {
        const double factor = 1.0 + widthGrowthPerRow * (v - vRef);
        return factor > 0.0 ? widthGrowthPerRow / factor : 0.0;
    }
};

// This frame's candidates, in a buffer sized once: the first count() used.
class CandidateList {
  public:
    CandidateList() = default;
    explicit CandidateList(int capacity) : items_(static_cast<size_t>(capacity)) {}

    int count() const { return count_; }
    int capacity() const { return static_cast<int>(items_.size()); }
    bool full() const { return count_ >= capacity(); }
    void clear() { count_ = 0; }

    Candidate& operator[](int i) { return items_[static_cast<size_t>(i)]; }
    const Candidate& operator[](int i) const { return items_[static_cast<size_t>(i)]; }
    // The slot after the last one; push() keeps what was written there.
    Candidate& next() { return items_[static_cast<size_t>(count_)]; }
    void push() { ++count_; }
    void push(const Candidate& c) { items_[static_cast<size_t>(count_++)] = c; }
    // Keeps the first n.
    void truncate(int n) { count_ = n; }
    // Removes entry i by moving the last one into its place.
    void swapRemove(int i) {
        items_[static_cast<size_t>(i)] = items_[static_cast<size_t>(--count_)];
    }

  private:
    std::vector<Candidate> items_;
    int count_ = 0;
};

}  // namespace canopy::algo::trunks
