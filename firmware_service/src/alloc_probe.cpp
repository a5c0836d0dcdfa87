// Allocation counting over osrf_testing_tools_cpp memory_tools (see alloc_probe.h).
#include "canopy/service/alloc_probe.h"

#include <atomic>

#include <osrf_testing_tools_cpp/memory_tools/memory_tools.hpp>

namespace canopy::service {
namespace mt = osrf_testing_tools_cpp::memory_tools;

namespace {
// Static TLS in the executable's image: reading it never allocates.
thread_local uint64_t tlsAllocations = 0;
std::atomic<bool> active{false};

void countAndIgnore(mt::MemoryToolsService& service) {
    ++tlsAllocations;
    service.ignore();  // no log line, no gtest failure: we only count
}
}  // namespace

bool startAllocationCounting() {
    if (active.load()) return true;
    mt::initialize();
    if (!mt::initialized()) return false;
    mt::on_malloc(countAndIgnore);
    mt::on_calloc(countAndIgnore);
    mt::on_realloc(countAndIgnore);
    mt::enable_monitoring_in_all_threads();
    active.store(true);
    return true;
}

void stopAllocationCounting() {
    if (!active.exchange(false)) return;
    mt::disable_monitoring_in_all_threads();
    mt::uninitialize();
}

bool allocationCountingActive() {
    return active.load(std::memory_order_relaxed);
}

uint64_t threadAllocations() {
    return tlsAllocations;
}

}  // namespace canopy::service
