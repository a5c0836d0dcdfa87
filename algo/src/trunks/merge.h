// Trunk detector, step 3b (trunk_detector.h): a close, thick trunk whose
// bark has disparity only in patches gives several candidates, side by
// side with a gap of no disparity between them, or a streak inside a wider
// one. Pairs at the same depth whose gap shows no other surface become one.
// Frame path: allocation-free.
#pragma once

#include <opencv2/core.hpp>

#include "trunks/context.h"

namespace canopy::algo::trunks {

// Merges such pairs in place, repeated until none merge.
void mergeSplitCandidates(const TrunkContext& context, const cv::Mat& disparityPx,
                          const cv::Mat& labels, CandidateList& candidates);

}  // namespace canopy::algo::trunks
