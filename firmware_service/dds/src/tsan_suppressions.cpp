// ThreadSanitizer suppressions compiled into every executable that links
// canopy_dds in a CANOPY_SANITIZE=thread build. Cyclone DDS and GDAL (pulled
// in by OpenCV imgcodecs) are not built with TSan: their own synchronisation
// is invisible to it, so it reports races and lock cycles inside them.
// Reports with our code on the stack are not suppressed.

// TSan looks this symbol up at start-up (sanitizer interface, C linkage).
extern "C" const char*
__tsan_default_suppressions();  // NOLINT(bugprone-reserved-identifier,readability-identifier-naming)

extern "C" const char*
__tsan_default_suppressions() {  // NOLINT(bugprone-reserved-identifier,readability-identifier-naming)
    return "called_from_lib:libddsc.so\n"
           "race:libddsc.so\n"
           "mutex:libddsc.so\n"
           "deadlock:libgdal.so\n";
}
