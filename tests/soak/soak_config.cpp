// canopy-soak's canopyd config (soak_config.h).
#include "soak_config.h"

#include <fstream>
#include <sstream>

#include "soak_log.h"

namespace canopy::soak {

namespace fs = std::filesystem;

std::string DaemonConfig::text(bool forStart) const {
    std::ostringstream t;
    t << "# written by canopy-soak\n[service]\nlock_memory = " << (lockMemory_ ? "true" : "false")
      << "\nstatus_interval_ms = 250\n"
      << "capture_timeout_ms = 200\ndeadline_ms = " << o_.deadlineMs << "\nstate_dir = \""
      << reportsDir_.string() << "\"\n[camera]\nimage_width = " << o_.widthPx
      << "\nimage_height = " << o_.heightPx << "\n[source]\nkind = \"" << o_.source
      << "\"\n[source.camera]\nfps = " << o_.fps << "\n";
    if (o_.source == "sim") {
        t << "sim_path = \"" << o_.simPath.string() << "\"\nsim_faults = \"" << simFaults_
          << "\"\n";
    } else {
        t << "guid = \"" << o_.guid << "\"\nmount_height_m = " << o_.mountHeightM
          << "\nmount_pitch_deg = " << o_.mountPitchDeg << "\n";
    }
    if (o_.source == "dc1394") {
        t << "[perception]\ncalibration_file = \"" << fs::absolute(o_.calibration).string()
          << "\"\n";
    }
    // sighup-good changes a reloadable key; it stays changed for the run.
    t << "[perception.disparity]\nnum_disparities = 32\nblock_size_px = 9\n"
      << "uniqueness_ratio_pct = " << (goodReloadApplied_ ? 15 : 10)
      << "\n[dds]\ndomain_id = " << o_.domainId << "\n";
    for (const char* thread : {"capture", "perception", "publish"}) {
        if (o_.normalScheduling) t << "[threads." << thread << "]\npolicy = \"other\"\ncpu = -1\n";
    }
    if (!forStart && stallInConfig_) {
        t << "[test]\nstall_frame = " << stallFrame_
          << "\nstall_ms = " << static_cast<int64_t>(o_.watchdogS * kStallWatchdogFactor * kMsPerS)
          << "\n";
    }
    return t.str();
}

void DaemonConfig::write(const std::string& text) const {
    const fs::path tmp = file_.string() + ".tmp";
    std::ofstream(tmp, std::ios::trunc) << text;
    fs::rename(tmp, file_);
}

void DaemonConfig::writeCorrupt() const {
    write("[service\ndeadline_ms = \"fifteen\"\n# corrupted by canopy-soak\n");
}

}  // namespace canopy::soak
