// Kernels of SgmMatcher, included twice by sgm_matcher.cpp: once compiled
// for AVX2 and once for baseline x86-64 (picked at run time). Integer
// arithmetic only: both give the same output bit for bit.
// ND > 0: number of disparities fixed at compile time (unrolled loops);
// ND == 0: taken from the row context.

// One census byte plane of a row: bit i of out[x] is set when neighbour i of
// the plane is darker than the centre. rows: the 5 padded rows around the
// centre row, centre column x + kSgmCensusRadiusPx.
inline void censusPlaneRow(const uint8_t* const* rows, const int (*offsets)[2], int width, uint8_t* out) {
    const uint8_t* centre = rows[kSgmCensusRadiusPx] + kSgmCensusRadiusPx;
    const uint8_t* n[8];
    for (int i = 0; i < 8; ++i) n[i] = rows[offsets[i][0]] + offsets[i][1];
    for (int x = 0; x < width; ++x) {
        const uint8_t c = centre[x];
        uint8_t bits = 0;
        for (int i = 0; i < 8; ++i) bits = static_cast<uint8_t>(bits | ((n[i][x] < c ? 1 : 0) << i));
        out[x] = bits;
    }
}

// Per-nibble bit counts of a byte (each nibble 0..4): three of them still
// fit a nibble, so the planes are summed before the last folding step.
inline uint8_t nibbleCounts(uint8_t v) {
    v = static_cast<uint8_t>(v - ((v >> 1) & 0x55));
    return static_cast<uint8_t>((v & 0x33) + ((v >> 2) & 0x33));
}

// Census Hamming costs of row pixel x over d: the right census is stored
// reversed per plane, so right[x - d] is reversed[W-1-x+d], contiguous in d.
// Left of the right image (d > x) the cost is the maximum: no evidence.
template <int ND>
void costRow(const SgmRowContext& c) {
    const int nd = ND > 0 ? ND : c.numDisparities;
    for (int x = 0; x < c.width; ++x) {
        const uint8_t a0 = c.left[0][x], a1 = c.left[1][x], a2 = c.left[2][x];
        const auto j = static_cast<size_t>(c.width - 1 - x);
        const uint8_t* __restrict r0 = c.rightReversed[0] + j;
        const uint8_t* __restrict r1 = c.rightReversed[1] + j;
        const uint8_t* __restrict r2 = c.rightReversed[2] + j;
        uint8_t* __restrict cost = c.cost + static_cast<size_t>(x) * static_cast<size_t>(nd);
        for (int d = 0; d < nd; ++d) {
            const auto s = static_cast<uint8_t>(nibbleCounts(static_cast<uint8_t>(a0 ^ r0[d])) +
                                                nibbleCounts(static_cast<uint8_t>(a1 ^ r1[d])) +
                                                nibbleCounts(static_cast<uint8_t>(a2 ^ r2[d])));
            cost[d] = static_cast<uint8_t>((s & 0x0F) + (s >> 4));
        }
        for (int d = x + 1; d < nd; ++d) cost[d] = static_cast<uint8_t>(kSgmMaxCost);
    }
}

// One step of a path: L(d) = C(d) + min(L'(d), L'(d-1) + P1, L'(d+1) + P1,
// min L' + P2) - min L'. prev[-1] and prev[nd] are guards that never win.
// Adds L to sum (Assign: stores it, the first path of the row). Returns min L.
template <int ND, bool Assign>
inline uint8_t pathStep(const uint8_t* __restrict cost, const uint8_t* __restrict prev, uint8_t prevMin, int nd,
                        uint8_t* __restrict cur, uint8_t* __restrict sum) {
    const int n = ND > 0 ? ND : nd;
    const auto jump = static_cast<uint8_t>(prevMin + kSgmP2);
    uint8_t minL = 255;
    for (int d = 0; d < n; ++d) {
        const auto side = static_cast<uint8_t>(std::min(prev[d - 1], prev[d + 1]) + kSgmP1);
        const uint8_t best = std::min(std::min(prev[d], jump), side);
        const auto l = static_cast<uint8_t>(cost[d] + best - prevMin);
        cur[d] = l;
        minL = std::min(minL, l);
        if (Assign)
            sum[d] = l;
        else
            sum[d] = static_cast<uint8_t>(sum[d] + l);
    }
    return minL;
}

// A path's first pixel: L = C.
template <int ND, bool Assign>
inline uint8_t pathStart(const uint8_t* __restrict cost, int nd, uint8_t* __restrict cur, uint8_t* __restrict sum) {
    const int n = ND > 0 ? ND : nd;
    uint8_t minL = 255;
    for (int d = 0; d < n; ++d) {
        cur[d] = cost[d];
        minL = std::min(minL, cost[d]);
        if (Assign)
            sum[d] = cost[d];
        else
            sum[d] = static_cast<uint8_t>(sum[d] + cost[d]);
    }
    return minL;
}

// Left-right and right-left along the row, interleaved: each step waits
// for the previous one's minimum, so two independent chains keep the core busy.
template <int ND>
void horizontalPaths(const SgmRowContext& c) {
    const int nd = ND > 0 ? ND : c.numDisparities;
    const auto ndz = static_cast<size_t>(nd);
    const auto stride = static_cast<size_t>(c.stride);
    uint8_t* prevLr = c.horizontal + 1;
    uint8_t* curLr = c.horizontal + stride + 1;
    uint8_t* prevRl = c.horizontal + 2 * stride + 1;
    uint8_t* curRl = c.horizontal + 3 * stride + 1;
    const auto last = static_cast<size_t>(c.width - 1);
    uint8_t* sum = c.sumHorizontal;
    std::fill(sum, sum + static_cast<size_t>(c.width) * ndz, uint8_t{0});
    uint8_t minLr = pathStart<ND, false>(c.cost, nd, prevLr, sum);
    uint8_t minRl = pathStart<ND, false>(c.cost + last * ndz, nd, prevRl, sum + last * ndz);
    for (size_t i = 1; i <= last; ++i) {
        const size_t xRl = last - i;
        minLr = pathStep<ND, false>(c.cost + i * ndz, prevLr, minLr, nd, curLr, sum + i * ndz);
        minRl = pathStep<ND, false>(c.cost + xRl * ndz, prevRl, minRl, nd, curRl, sum + xRl * ndz);
        std::swap(prevLr, curLr);
        std::swap(prevRl, curRl);
    }
}

// The three downward paths (from above-left, above, above-right), from the
// previous row's path costs; the first row starts them.
template <int ND>
void verticalPaths(const SgmRowContext& c) {
    const int nd = ND > 0 ? ND : c.numDisparities;
    const auto ndz = static_cast<size_t>(nd);
    const auto stride = static_cast<size_t>(c.stride);
    const auto plane = static_cast<size_t>(c.width) * stride;
    for (int x = 0; x < c.width; ++x) {
        const uint8_t* cost = c.cost + static_cast<size_t>(x) * ndz;
        uint8_t* sum = c.sumVertical + static_cast<size_t>(x) * ndz;
        for (int p = 0; p < 3; ++p) {
            const int px = x + p - 1;  // the previous pixel's column on path p
            uint8_t* cur = c.curVertical + static_cast<size_t>(p) * plane + static_cast<size_t>(x) * stride + 1;
            uint8_t& curMin = c.curVerticalMin[static_cast<size_t>(p * c.width + x)];
            const bool start = c.firstRow || px < 0 || px >= c.width;
            if (start && p == 0)
                curMin = pathStart<ND, true>(cost, nd, cur, sum);
            else if (start)
                curMin = pathStart<ND, false>(cost, nd, cur, sum);
            if (start) continue;
            const uint8_t* prev = c.prevVertical + static_cast<size_t>(p) * plane + static_cast<size_t>(px) * stride + 1;
            const uint8_t prevMin = c.prevVerticalMin[static_cast<size_t>(p * c.width + px)];
            if (p == 0)
                curMin = pathStep<ND, true>(cost, prev, prevMin, nd, cur, sum);
            else
                curMin = pathStep<ND, false>(cost, prev, prevMin, nd, cur, sum);
        }
    }
}

// The decision at pixel x over the sums s[0 .. n) of its two partial sums
// (3 downward paths, 2 horizontal, each fits 8 bits): updates the
// right-reference winners (right pixel x - d, stored reversed), then the
// first disparity holding the minimum wins if it beats every non-adjacent
// disparity by the uniqueness ratio and lies strictly inside the range;
// subpixel offset from a parabola through it and its neighbours.
template <int ND>
inline void decidePixel(const SgmRowContext& c, const uint8_t* __restrict vertical,
                        const uint8_t* __restrict horizontal, int x, int rangeN) {
    const int n = ND > 0 ? ND : rangeN;
    uint16_t s[ND > 0 ? ND : kSgmMaxDisparities] = {};
    for (int d = 0; d < n; ++d) s[d] = static_cast<uint16_t>(vertical[d] + horizontal[d]);
    const auto j = static_cast<size_t>(c.width - 1 - x);
    uint16_t* __restrict rightCost = c.rightBestCost + j;
    uint16_t* __restrict rightD = c.rightBestD + j;
    uint16_t best = s[0];
    for (int d = 0; d < n; ++d) {
        const bool better = s[d] < rightCost[d];
        rightCost[d] = better ? s[d] : rightCost[d];
        rightD[d] = better ? static_cast<uint16_t>(d) : rightD[d];
        best = s[d] < best ? s[d] : best;
    }
    // The first disparity holding the minimum, as a min-reduction (vectorises).
    uint16_t firstBest = static_cast<uint16_t>(n);
    for (int d = 0; d < n; ++d) {
        const auto index = s[d] == best ? static_cast<uint16_t>(d) : static_cast<uint16_t>(n);
        firstBest = std::min(firstBest, index);
    }
    const int bestD = firstBest;
    if (c.uniquenessPct > 0) {
        // Every disparity within the ratio, less the winner and its neighbours.
        const auto threshold = static_cast<uint16_t>(best + best * c.uniquenessPct / kSgmPercent);
        uint16_t within = 0;
        for (int d = 0; d < n; ++d) within = static_cast<uint16_t>(within + (s[d] <= threshold ? 1 : 0));
        int near = 1;
        if (bestD > 0) near += s[bestD - 1] <= threshold ? 1 : 0;
        if (bestD < n - 1) near += s[bestD + 1] <= threshold ? 1 : 0;
        if (within > near) return;
    }
    if (bestD == 0 || bestD == n - 1) return;
    const int next = s[bestD + 1], prev = s[bestD - 1];
    const int denom = 2 * (prev + next - 2 * best);
    const int num = (prev - next) * kSgmSubpixelScale;
    const int offset16 = denom > 0 ? (num + (num >= 0 ? denom / 2 : -denom / 2)) / denom : 0;
    c.out[x] = static_cast<int16_t>(bestD * kSgmSubpixelScale + offset16);
    c.leftBestD[x] = bestD;
}

template <int ND>
void decideRow(const SgmRowContext& c) {
    const int nd = ND > 0 ? ND : c.numDisparities;
    for (int x = 0; x < c.width; ++x) {
        const size_t offset = static_cast<size_t>(x) * static_cast<size_t>(nd);
        const uint8_t* vertical = c.sumVertical + offset;
        const uint8_t* horizontal = c.sumHorizontal + offset;
        if (x >= nd - 1)
            decidePixel<ND>(c, vertical, horizontal, x, nd);
        else if (c.leftBand && x + 1 >= kSgmMinBandRange)
            decidePixel<0>(c, vertical, horizontal, x, x + 1);
    }
}

template <int ND>
void processRow(const SgmRowContext& c) {
    costRow<ND>(c);
    verticalPaths<ND>(c);  // assigns the sums
    horizontalPaths<ND>(c);
    decideRow<ND>(c);
}

// Picks the compile-time instance for the common disparity counts.
inline void processRowDispatch(const SgmRowContext& c) {
    switch (c.numDisparities) {
        case 16: processRow<16>(c); break;
        case 32: processRow<32>(c); break;
        case 48: processRow<48>(c); break;
        case 64: processRow<64>(c); break;
        case 96: processRow<96>(c); break;
        case 128: processRow<128>(c); break;
        default: processRow<0>(c); break;
    }
}
