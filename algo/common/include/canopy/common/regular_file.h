// Reads a whole small file (a config, a calibration, sequence metadata, a
// frame image) as operators and other tools hand it over: it must be a
// regular file (a FIFO, a device such as /dev/zero or a directory in its
// place is refused, not waited on or read forever), at most `maxBytes`
// long, and it is opened without blocking. Errors name the file and say
// why, with the errno text. Start-up and decoder threads only (allocates,
// does I/O). Header-only: drivers/ and firmware_service/ share it.
#pragma once

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <string>

#include "canopy/common/result.h"

namespace canopy {

namespace detail {
inline const char* fileKind(mode_t mode) {
    if (S_ISDIR(mode)) return "a directory";
    if (S_ISFIFO(mode)) return "a FIFO";
    if (S_ISCHR(mode)) return "a character device";
    if (S_ISBLK(mode)) return "a block device";
    if (S_ISSOCK(mode)) return "a socket";
    return "not a regular file";
}
}  // namespace detail

inline Result<std::string> readRegularFile(const std::filesystem::path& file, int64_t maxBytes) {
    const std::string name = file.string();
    // O_NONBLOCK: opening a FIFO must not hang the caller; it is refused below.
    const int fd = ::open(file.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
    if (fd < 0) return Error{name + ": cannot open: " + std::strerror(errno)};
    struct FdCloser {
        int fd;
        ~FdCloser() { ::close(fd); }
    } closer{fd};
    struct stat st {};
    if (::fstat(fd, &st) != 0) return Error{name + ": cannot stat: " + std::strerror(errno)};
    if (!S_ISREG(st.st_mode)) {
        return Error{name + ": is " + detail::fileKind(st.st_mode) + ", must be a regular file"};
    }
    if (st.st_size > maxBytes) {
        return Error{name + ": " + std::to_string(st.st_size) + " bytes, larger than the " +
                     std::to_string(maxBytes) + "-byte limit"};
    }
    std::string text(static_cast<size_t>(st.st_size), '\0');
    size_t got = 0;
    while (got < text.size()) {
        const ssize_t n = ::read(fd, text.data() + got, text.size() - got);
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) return Error{name + ": read failed: " + std::strerror(errno)};
        if (n == 0) break;  // shrank while reading: what is there is what there is
        got += static_cast<size_t>(n);
    }
    text.resize(got);
    return text;
}

}  // namespace canopy
