// Per-thread heap-allocation counting, for proving that the frame path does
// not allocate after warm-up.
//
// Counting needs osrf_testing_tools_cpp's interposer preloaded
// (LD_PRELOAD=libosrf_memory_tools_interpose.so) and is switched on by
// canopyd --count-allocations or by tests. Without it every count reads 0
// and allocationCountingActive() is false, so reports say "not measured".
// threadAllocations() is a thread-local read: safe on real-time threads.
#pragma once

#include <cstdint>

namespace canopy::service {

// Installs the malloc/calloc/realloc hooks. False when the interposer is
// not preloaded (counting then stays off).
bool startAllocationCounting();
void stopAllocationCounting();
bool allocationCountingActive();

// Allocations made so far by the calling thread (0 when counting is off).
uint64_t threadAllocations();

}  // namespace canopy::service
