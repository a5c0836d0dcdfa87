// Row kernels of BlockMatcher, included twice by block_matcher.cpp: once
// compiled for AVX2 and once for baseline x86-64 (picked at run time).
// Integer arithmetic only: both give the same output bit for bit.
// ND > 0: number of disparities fixed at compile time (unrolled loops);
// ND == 0: taken from ndRuntime.

template <int ND>
void accumulateRowKernel(const uint8_t* left, const uint8_t* reversed, int width, int ndRuntime, bool add,
                         uint16_t* columnSad) {
    const int nd = ND > 0 ? ND : ndRuntime;
    for (int x = 0; x < width; ++x) {
        const int l = left[x];
        const uint8_t* __restrict r = reversed + (width - 1 - x);
        uint16_t* __restrict col = columnSad + static_cast<size_t>(x) * static_cast<size_t>(nd);
        if (add)
            for (int d = 0; d < nd; ++d) col[d] = static_cast<uint16_t>(col[d] + std::abs(l - r[d]));
        else
            for (int d = 0; d < nd; ++d) col[d] = static_cast<uint16_t>(col[d] - std::abs(l - r[d]));
    }
}

// The decision at pixel x from its costs sad[0 .. n) and their minimum:
// the first disparity with that cost wins if it beats every non-adjacent
// disparity by the uniqueness ratio and lies strictly inside the range (so
// the V fit has both neighbours; at a range end the minimum may lie beyond).
// ND > 0: the range is the compile-time ND (the loop unrolls); 0: n.
template <int ND>
inline void decidePixel(const RowContext& c, const uint16_t* __restrict sad, int x, int rangeN, uint16_t best) {
    const int n = ND > 0 ? ND : rangeN;
    int bestD = 0;
    while (sad[bestD] != best) ++bestD;
    if (c.uniquenessPct > 0) {
        const int threshold = best + best * c.uniquenessPct / kPercent;
        int rivals = 0;
        for (int d = 0; d < n; ++d) rivals += (sad[d] <= threshold) & ((d < bestD - 1) | (d > bestD + 1));
        if (rivals > 0) return;
    }
    if (bestD == 0 || bestD == n - 1) return;
    const int next = sad[bestD + 1], prev = sad[bestD - 1];
    const int denom = 2 * (std::max(next, prev) - best);
    const int offset16 = denom > 0 ? ((prev - next) * kSubpixelScale + (prev > next ? denom / 2 : -denom / 2)) / denom : 0;
    c.out[x] = static_cast<int16_t>(bestD * kSubpixelScale + offset16);
    c.leftBestD[x] = bestD;
}

// Pixel x over the disparities [0, n) (ND > 0: n is ND): updates the
// right-reference winners (right pixel xr = x - d sees cost sad[d]; stored
// reversed, j = W-1-xr, so the d loop is contiguous), then decides.
template <int ND>
inline void matchPixel(const RowContext& c, const uint16_t* __restrict sad, int x, int rangeN) {
    const int n = ND > 0 ? ND : rangeN;
    const auto j = static_cast<size_t>(c.width - 1 - x);
    uint16_t* __restrict rightCost = c.rightBestCost + j;
    uint8_t* __restrict rightD = c.rightBestD + j;
    uint16_t best = sad[0];
    for (int d = 0; d < n; ++d) {
        const bool better = sad[d] < rightCost[d];
        rightCost[d] = better ? sad[d] : rightCost[d];
        rightD[d] = better ? static_cast<uint8_t>(d) : rightD[d];
        best = sad[d] < best ? sad[d] : best;
    }
    decidePixel<ND>(c, sad, x, n, best);
}

constexpr int kMinBandRange = 3;  // a band winner needs both neighbours inside its range

template <int ND>
void evaluateRowKernel(const RowContext& c) {
    const int nd = ND > 0 ? ND : c.numDisparities;
    const int r = c.radius;
    const int width = c.width;
    uint16_t* __restrict sad = c.blockSad;
    for (int d = 0; d < nd; ++d) sad[d] = 0;
    for (int x = 0; x < 2 * r + 1 && x < width; ++x) {
        const uint16_t* __restrict col = c.columnSad + static_cast<size_t>(x) * static_cast<size_t>(nd);
        for (int d = 0; d < nd; ++d) sad[d] = static_cast<uint16_t>(sad[d] + col[d]);
    }
    const int firstX = nd - 1 + r;
    for (int x = r; x < width - r; ++x) {
        if (x > r) {
            const uint16_t* __restrict in = c.columnSad + static_cast<size_t>(x + r) * static_cast<size_t>(nd);
            const uint16_t* __restrict out = c.columnSad + static_cast<size_t>(x - r - 1) * static_cast<size_t>(nd);
            for (int d = 0; d < nd; ++d) sad[d] = static_cast<uint16_t>(sad[d] + in[d] - out[d]);
        }
        if (x >= firstX) {
            matchPixel<ND>(c, sad, x, nd);
        } else if (c.leftBand && x - r + 1 >= kMinBandRange) {
            // The left band: only d <= x - r keeps the right block inside the
            // image, so the search is cut there, with the same rules.
            matchPixel<0>(c, sad, x, x - r + 1);
        }
    }
}

// Picks the compile-time instance for the common disparity counts.
inline void evaluateRowDispatch(const RowContext& c) {
    switch (c.numDisparities) {
        case 16: evaluateRowKernel<16>(c); break;
        case 32: evaluateRowKernel<32>(c); break;
        case 48: evaluateRowKernel<48>(c); break;
        case 64: evaluateRowKernel<64>(c); break;
        case 96: evaluateRowKernel<96>(c); break;
        case 128: evaluateRowKernel<128>(c); break;
        default: evaluateRowKernel<0>(c); break;
    }
}

inline void accumulateRowDispatch(const uint8_t* left, const uint8_t* reversed, int width, int nd, bool add,
                                  uint16_t* columnSad) {
    switch (nd) {
        case 16: accumulateRowKernel<16>(left, reversed, width, nd, add, columnSad); break;
        case 32: accumulateRowKernel<32>(left, reversed, width, nd, add, columnSad); break;
        case 48: accumulateRowKernel<48>(left, reversed, width, nd, add, columnSad); break;
        case 64: accumulateRowKernel<64>(left, reversed, width, nd, add, columnSad); break;
        case 96: accumulateRowKernel<96>(left, reversed, width, nd, add, columnSad); break;
        case 128: accumulateRowKernel<128>(left, reversed, width, nd, add, columnSad); break;
        default: accumulateRowKernel<0>(left, reversed, width, nd, add, columnSad); break;
    }
}
