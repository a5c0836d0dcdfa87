// The one table of canopyd's threads: who they are, what they do, and how
// they are scheduled by default. The config ([threads.<name>]) overrides
// policy, priority and CPU.
//
// | thread     | job                                              | default        |
// |------------|--------------------------------------------------|----------------|
// | capture    | source read() into free frame slots               | FIFO 80, cpu 0 |
// | perception | pipeline process() into free map slots            | FIFO 70, cpu 1 |
// | publish    | dds_write of maps and health (DDS allocations)    | OTHER, any cpu |
// | supervisor | signals, watchdog, STATUS=, health snapshot, report| OTHER, any cpu |
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "canopy/common/result.h"

namespace canopy::service {

enum class ThreadRole : uint8_t { kCapture, kPerception, kPublish, kSupervisor, kCount };
inline constexpr int kThreadCount = static_cast<int>(ThreadRole::kCount);

enum class SchedPolicy : uint8_t { kOther, kFifo, kRoundRobin };

struct ThreadSpec {
    const char* name;  // also the kernel thread name (<= 15 chars)
    const char* job;
    SchedPolicy policy;
    int priority;  // 1-99 for FIFO/RR, 0 for OTHER
    int cpu;       // -1: no affinity
};

using ThreadTable = std::array<ThreadSpec, kThreadCount>;

ThreadTable defaultThreadTable();
const char* toString(SchedPolicy policy);

// Applies name, policy and affinity to the calling thread. When the kernel
// refuses (no CAP_SYS_NICE / RLIMIT_RTPRIO, CPU absent), returns a warning
// text and leaves normal scheduling; empty string on success.
std::string applyToCurrentThread(const ThreadSpec& spec);

}  // namespace canopy::service
