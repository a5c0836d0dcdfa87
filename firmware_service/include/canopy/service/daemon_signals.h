// The signals canopyd takes through its supervisor's signalfd, and the
// blocking of them before anything else runs. Header-only and libc-only, so
// that the canopyd launcher (canopyd_launcher.cpp), which blocks them before
// the daemon's ~160 shared libraries are even loaded, and the supervisor
// share one list.
#pragma once

#include <signal.h>

namespace canopy::service {

// The four signals the supervisor acts on (TERM, INT: drain and stop; HUP:
// reload; USR1: report) and the unused ones it logs and ignores, whose
// default action would kill the daemon without a drain.
inline sigset_t daemonSignalSet() {
    sigset_t set;
    sigemptyset(&set);
    constexpr int kSignals[] = {SIGTERM, SIGINT,    SIGHUP,  SIGUSR1, SIGUSR2,
                                SIGALRM, SIGVTALRM, SIGPROF, SIGIO,   SIGPWR};
    for (int s : kSignals) sigaddset(&set, s);
    for (int s = SIGRTMIN; s <= SIGRTMAX; ++s) sigaddset(&set, s);
    return set;
}

// Blocks daemonSignalSet() (inherited by every thread, kept across execve)
// and ignores SIGPIPE and SIGXFSZ outright (they become EPIPE / EFBIG).
// For a single-threaded caller: the launcher, or main()'s first line.
inline void blockDaemonSignals() {
    const sigset_t set = daemonSignalSet();
    sigprocmask(SIG_BLOCK, &set, nullptr);
    signal(SIGPIPE, SIG_IGN);
    signal(SIGXFSZ, SIG_IGN);
}

}  // namespace canopy::service
