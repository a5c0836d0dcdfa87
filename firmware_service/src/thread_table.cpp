#include "canopy/service/thread_table.h"

#include <pthread.h>
#include <sched.h>

#include <cerrno>
#include <cstring>

namespace canopy::service {

ThreadTable defaultThreadTable() {
    constexpr int kCapturePriority = 80;
    constexpr int kPerceptionPriority = 70;
    return {{
        {"capture", "source read into frame slots", SchedPolicy::kFifo, kCapturePriority, 0},
        {"perception", "pipeline into map slots", SchedPolicy::kFifo, kPerceptionPriority, 1},
        {"publish", "dds_write of maps and health", SchedPolicy::kOther, 0, -1},
        {"supervisor", "signals, watchdog, status, report", SchedPolicy::kOther, 0, -1},
    }};
}

const char* toString(SchedPolicy policy) {
    switch (policy) {
        case SchedPolicy::kOther:
            return "other";
        case SchedPolicy::kFifo:
            return "fifo";
        case SchedPolicy::kRoundRobin:
            return "rr";
    }
    return "other";
}

std::string applyToCurrentThread(const ThreadSpec& spec) {
    pthread_t self = pthread_self();
    pthread_setname_np(self, spec.name);
    std::string warning;
    if (spec.cpu >= 0) {
        cpu_set_t set;
        CPU_ZERO(&set);
        CPU_SET(spec.cpu, &set);
        const int rc = pthread_setaffinity_np(self, sizeof(set), &set);
        if (rc != 0) {
            warning += std::string("thread ") + spec.name + ": cannot pin to cpu " +
                       std::to_string(spec.cpu) + " (" + std::strerror(rc) +
                       "), running unpinned. ";
        }
    }
    if (spec.policy != SchedPolicy::kOther) {
        sched_param param{};
        param.sched_priority = spec.priority;
        const int policy = spec.policy == SchedPolicy::kFifo ? SCHED_FIFO : SCHED_RR;
        const int rc = pthread_setschedparam(self, policy, &param);
        if (rc != 0) {
            warning += std::string("thread ") + spec.name + ": cannot set " +
                       toString(spec.policy) + " priority " + std::to_string(spec.priority) + " (" +
                       std::strerror(rc) +
                       "; grant LimitRTPRIO= or CAP_SYS_NICE), using normal scheduling.";
        }
    }
    return warning;
}

}  // namespace canopy::service
