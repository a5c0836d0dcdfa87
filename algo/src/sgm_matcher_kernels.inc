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
                        uint8_t* __restrict cur, uint16_t* __restrict sum) {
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
            sum[d] = static_cast<uint16_t>(sum[d] + l);
    }
    return minL;
}

// A path's first pixel: L = C.
template <int ND, bool Assign>
inline uint8_t pathStart(const uint8_t* __restrict cost, int nd, uint8_t* __restrict cur, uint16_t* __restrict sum) {
    const int n = ND > 0 ? ND : nd;
    uint8_t minL = 255;
    for (int d = 0; d < n; ++d) {
        cur[d] = cost[d];
        minL = std::min(minL, cost[d]);
        if (Assign)
            sum[d] = cost[d];
        else
            sum[d] = static_cast<uint16_t>(sum[d] + cost[d]);
    }
    return minL;
}

// Left-right (Assign: the row's first path) or right-left along the row.
template <int ND, bool Reverse>
void horizontalPath(const SgmRowContext& c) {
    const int nd = ND > 0 ? ND : c.numDisparities;
    const auto ndz = static_cast<size_t>(nd);
    uint8_t* prev = c.horizontal + 1;
    uint8_t* cur = c.horizontal + c.stride + 1;
    const int x0 = Reverse ? c.width - 1 : 0;
    const int step = Reverse ? -1 : 1;
    uint8_t prevMin = pathStart<ND, !Reverse>(c.cost + static_cast<size_t>(x0) * ndz, nd, prev,
                                              c.sum + static_cast<size_t>(x0) * ndz);
    for (int i = 1; i < c.width; ++i) {
        const int xi = x0 + i * step;
        const auto x = static_cast<size_t>(xi);
        prevMin = pathStep<ND, !Reverse>(c.cost + x * ndz, prev, prevMin, nd, cur, c.sum + x * ndz);
        std::swap(prev, cur);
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
        uint16_t* sum = c.sum + static_cast<size_t>(x) * ndz;
        for (int p = 0; p < 3; ++p) {
            const int px = x + p - 1;  // the previous pixel's column on path p
            uint8_t* cur = c.curVertical + static_cast<size_t>(p) * plane + static_cast<size_t>(x) * stride + 1;
            uint8_t& curMin = c.curVerticalMin[static_cast<size_t>(p * c.width + x)];
            if (c.firstRow || px < 0 || px >= c.width) {
                curMin = pathStart<ND, false>(cost, nd, cur, sum);
                continue;
            }
            const uint8_t* prev = c.prevVertical + static_cast<size_t>(p) * plane + static_cast<size_t>(px) * stride + 1;
            curMin = pathStep<ND, false>(cost, prev, c.prevVerticalMin[static_cast<size_t>(p * c.width + px)], nd,
                                         cur, sum);
        }
    }
}

// The decision at pixel x over the sums s[0 .. n): updates the
// right-reference winners (right pixel x - d, stored reversed), then the
// first disparity holding the minimum wins if it beats every non-adjacent
// disparity by the uniqueness ratio and lies strictly inside the range;
// subpixel offset from a parabola through it and its neighbours.
template <int ND>
inline void decidePixel(const SgmRowContext& c, const uint16_t* __restrict s, int x, int rangeN) {
    const int n = ND > 0 ? ND : rangeN;
    const auto j = static_cast<size_t>(c.width - 1 - x);
    uint16_t* __restrict rightCost = c.rightBestCost + j;
    uint8_t* __restrict rightD = c.rightBestD + j;
    uint16_t best = s[0];
    for (int d = 0; d < n; ++d) {
        const bool better = s[d] < rightCost[d];
        rightCost[d] = better ? s[d] : rightCost[d];
        rightD[d] = better ? static_cast<uint8_t>(d) : rightD[d];
        best = s[d] < best ? s[d] : best;
    }
    int bestD = 0;
    while (s[bestD] != best) ++bestD;
    if (c.uniquenessPct > 0) {
        const int threshold = best + best * c.uniquenessPct / kSgmPercent;
        int rivals = 0;
        for (int d = 0; d < n; ++d) rivals += (s[d] <= threshold) & ((d < bestD - 1) | (d > bestD + 1));
        if (rivals > 0) return;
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
        const uint16_t* s = c.sum + static_cast<size_t>(x) * static_cast<size_t>(nd);
        if (x >= nd - 1)
            decidePixel<ND>(c, s, x, nd);
        else if (c.leftBand && x + 1 >= kSgmMinBandRange)
            decidePixel<0>(c, s, x, x + 1);
    }
}

template <int ND>
void processRow(const SgmRowContext& c) {
    costRow<ND>(c);
    horizontalPath<ND, false>(c);  // assigns the sums
    horizontalPath<ND, true>(c);
    verticalPaths<ND>(c);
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
