// GridMapper (see grid_mapper.h).
#include "canopy/algo/grid_mapper.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "canopy/common/class_ids.h"

namespace canopy::algo {

namespace {

constexpr int kSlotCount = 4;  // ground, trunk, water, obstacle = ClassId 1..4
constexpr ClassId kSlotClass[kSlotCount] = {ClassId::kGround, ClassId::kTrunk, ClassId::kWater,
                                            ClassId::kObstacle};

int slotOf(uint8_t label) {
    const int slot = static_cast<int>(label) - 1;
    return slot >= 0 && slot < kSlotCount ? slot : -1;
}

int cellsAlong(double minM, double maxM, double cellM) {
    return static_cast<int>(std::lround((maxM - minM) / cellM));
}

}  // namespace

// Each parameter's own range is the config's [perception.grid] table's; here
// the extent and the cell count it makes (cell_m > 0 so that count means it).
Status GridMapper::validate(const GridParams& p) {
    if (!(p.cellM > 0.0)) return Error{"grid.cell_m: must be > 0"};
    if (!(p.xMaxM > p.xMinM)) return Error{"grid.x_max_m: must be > grid.x_min_m"};
    if (!(p.yMaxM > p.yMinM)) return Error{"grid.y_max_m: must be > grid.y_min_m"};
    const double cells = ((p.xMaxM - p.xMinM) / p.cellM) * ((p.yMaxM - p.yMinM) / p.cellM);
    if (cells > 4.0e6) return Error{"grid.cell_m: grid would exceed 4e6 cells"};
    return Status::success();
}

Result<GridMapper> GridMapper::create(const GridParams& params, int imageWidthPx) {
    if (Status valid = validate(params); !valid) return valid.error();
    if (imageWidthPx <= 0) return Error{"grid: image width must be > 0"};
    GridMapper mapper;
    mapper.params_ = params;
    mapper.widthCells_ = cellsAlong(params.yMinM, params.yMaxM, params.cellM);
    mapper.heightCells_ = cellsAlong(params.xMinM, params.xMaxM, params.cellM);
    const auto n =
        static_cast<size_t>(mapper.widthCells_) * static_cast<size_t>(mapper.heightCells_);
    mapper.classCount_.assign(n, {});
    mapper.confidenceSum_.assign(n, {});
    mapper.obstacleHeightM_.assign(n, {});
    mapper.previousGroundCell_.assign(static_cast<size_t>(imageWidthPx), -1);
    mapper.maxFillCells_ = static_cast<int>(std::floor(params.fillGapM / params.cellM));
    return mapper;
}

void GridMapper::prepare(TerrainGrid& grid) const {
    grid.allocate(widthCells_, heightCells_);
    grid.cellM = params_.cellM;
    grid.originXM = params_.xMinM;
    grid.originYM = params_.yMinM;
}

void GridMapper::clear(TerrainGrid& grid) {
    std::fill(classCount_.begin(), classCount_.end(), std::array<uint16_t, 4>{});
    std::fill(confidenceSum_.begin(), confidenceSum_.end(), std::array<uint32_t, 4>{});
    std::fill(obstacleHeightM_.begin(), obstacleHeightM_.end(), HeightRange{});
    std::fill(grid.classId.begin(), grid.classId.end(), toByte(ClassId::kUnknown));
    std::fill(grid.confidence.begin(), grid.confidence.end(), uint8_t{0});
    std::fill(grid.heightM.begin(), grid.heightM.end(), 0.0f);
    std::fill(grid.observations.begin(), grid.observations.end(), uint16_t{0});
    std::fill(grid.cost.begin(), grid.cost.end(), kCostUnknown);
}

void GridMapper::accumulate(int cell, uint8_t label, uint8_t confidence, float heightM,
                            TerrainGrid& grid) {
    const int slot = slotOf(label);
    auto& count = classCount_[static_cast<size_t>(cell)];
    if (count[static_cast<size_t>(slot)] == std::numeric_limits<uint16_t>::max()) return;
    ++count[static_cast<size_t>(slot)];
    confidenceSum_[static_cast<size_t>(cell)][static_cast<size_t>(slot)] += confidence;
    if (label == toByte(ClassId::kObstacle)) {
        HeightRange& range = obstacleHeightM_[static_cast<size_t>(cell)];
        range.lowM = std::min(range.lowM, heightM);
        range.highM = std::max(range.highM, heightM);
    }
    auto& observations = grid.observations[static_cast<size_t>(cell)];
    if (observations == 0 || heightM > grid.heightM[static_cast<size_t>(cell)])
        grid.heightM[static_cast<size_t>(cell)] = heightM;
    if (observations < std::numeric_limits<uint16_t>::max()) ++observations;
}

void GridMapper::update(const cv::Mat& labels, const cv::Mat& confidence,
                        const cv::Mat& disparityPx, const GroundGeometry& geometry,
                        TerrainGrid& grid) {
    clear(grid);
    std::fill(previousGroundCell_.begin(), previousGroundCell_.end(), -1);
    const int fillColumns = std::min(labels.cols, static_cast<int>(previousGroundCell_.size()));
    const double baselineM = geometry.camera().baselineM;
    const double cxPx = geometry.camera().cxPx;
    for (int v = 0; v < labels.rows; ++v) {
        const uint8_t* label = labels.ptr<uint8_t>(v);
        const uint8_t* conf = confidence.ptr<uint8_t>(v);
        const float* d = disparityPx.ptr<float>(v);
        const double heightFactor = baselineM * geometry.rowHeightFactor(v);
        const double forwardFactor = baselineM * geometry.rowForwardFactor(v);
        for (int u = 0; u < labels.cols; ++u) {
            int* previous =
                u < fillColumns ? &previousGroundCell_[static_cast<size_t>(u)] : nullptr;
            const int fromCell = previous != nullptr ? *previous : -1;
            if (previous != nullptr) *previous = -1;
            if (slotOf(label[u]) < 0 || !(d[u] > 0.0f)) continue;
            const double inverseD = 1.0 / static_cast<double>(d[u]);  // one division per pixel
            const double xM = forwardFactor * inverseD;
            const double yM = (cxPx - u) * baselineM * inverseD;  // = geometry.lateralM(u, d)
            const std::optional<int> inGrid = grid.cellAt(xM, yM);
            if (!inGrid) continue;
            const int cell = *inGrid;
            const auto heightM = static_cast<float>(geometry.heightM() - heightFactor * inverseD);
            accumulate(cell, label[u], conf[u], heightM, grid);
            if (label[u] != toByte(ClassId::kGround) || previous == nullptr) continue;
            if (fromCell >= 0) fillGroundGap(grid, fromCell, cell, conf[u]);
            *previous = cell;
        }
    }
    finalize(grid);
}

// Ground votes for the cells strictly between two cells (a straight walk in
// cell coordinates), when they are at most maxFillCells_ apart.
void GridMapper::fillGroundGap(const TerrainGrid& grid, int fromCell, int toCell,
                               uint8_t confidence) {
    const int r0 = grid.rowOf(fromCell), c0 = grid.colOf(fromCell);
    const int r1 = grid.rowOf(toCell), c1 = grid.colOf(toCell);
    const int steps = std::max(std::abs(r1 - r0), std::abs(c1 - c0));
    if (steps < 2 || steps > maxFillCells_) return;
    for (int k = 1; k < steps; ++k) {
        const int r = r0 + (r1 - r0) * k / steps, c = c0 + (c1 - c0) * k / steps;
        const auto cell = static_cast<size_t>(grid.cellIndex(r, c));
        auto& groundCount = classCount_[cell][0];
        if (groundCount == std::numeric_limits<uint16_t>::max()) continue;
        ++groundCount;
        confidenceSum_[cell][0] += confidence;
    }
}

void GridMapper::finalize(TerrainGrid& grid) const {
    const auto ground = static_cast<size_t>(0);
    for (size_t cell = 0; cell < classCount_.size(); ++cell) {
        const auto& count = classCount_[cell];
        if (grid.observations[cell] == 0 && count[0] == 0) continue;  // no pixel, no gap-fill vote
        // Non-ground slots win over ground once they reach minObstaclePixels;
        // among them, and otherwise, the majority wins (ties: lower slot).
        size_t best = ground;
        for (size_t s = 1; s < count.size(); ++s)
            if (count[s] >= params_.minObstaclePixels && (best == ground || count[s] > count[best]))
                best = s;
        if (best == ground)
            for (size_t s = 1; s < count.size(); ++s)
                if (count[s] > count[best]) best = s;
        grid.classId[cell] = toByte(kSlotClass[best]);
        grid.confidence[cell] =
            static_cast<uint8_t>(confidenceSum_[cell][best] / std::max<uint32_t>(count[best], 1));
        grid.cost[cell] = best == ground ? kCostFree : kCostLethal;
        // A cell whose obstacle pixels all lie below the ground is a negative
        // obstacle (ditch, drop-off): it carries its depth, a negative height.
        const HeightRange& obstacle = obstacleHeightM_[cell];
        if (kSlotClass[best] == ClassId::kObstacle && obstacle.highM < 0.0f)
            grid.heightM[cell] = obstacle.lowM;
    }
}

}  // namespace canopy::algo
