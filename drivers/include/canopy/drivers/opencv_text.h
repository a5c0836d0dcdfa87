// Checks on untrusted OpenCV FileStorage text (YAML/XML/JSON) before it
// reaches cv::FileStorage, for the inputs OpenCV 4.6 does not survive.
//
// Found by tests/fuzz: OpenCV 4.6's parsers read NUL bytes as the end of
// the text; its YAML reader never returns when a document-start line "---"
// carries anything after the marker (e.g. "--- x" or "---%YAML:1.0");
// its XML reader dereferences null when the text ends inside a tag
// (e.g. "<?xml version=" or an unquoted attribute value); its matrix reader
// allocates rows x cols before it checks the data (a typo'd "rows: 100000"
// asks for gigabytes). A corrupt calibration or sequence file would crash
// canopyd instead of naming itself. Start-up code.
#pragma once

#include <algorithm>
#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>

#include <opencv2/core/persistence.hpp>

#include "canopy/common/result.h"

namespace canopy::drivers {

namespace detail {

// True when every '<' opens a tag that is closed by '>' with each attribute
// value quoted, and every comment is closed: OpenCV's XML reader then never
// reaches the end of the text inside a tag.
inline bool xmlTagsAreComplete(std::string_view text) {
    const size_t n = text.size();
    for (size_t i = text.find('<'); i != std::string_view::npos; i = text.find('<', i)) {
        if (text.compare(i, 4, "<!--") == 0) {
            const size_t end = text.find("-->", i + 4);
            if (end == std::string_view::npos) return false;
            i = end + 3;
            continue;
        }
        size_t j = i + 1;
        for (; j < n && text[j] != '>'; ++j) {
            if (text[j] == '<') return false;
            if (text[j] == '=') {
                const size_t v = text.find_first_not_of(" \t\r\n", j + 1);
                if (v == std::string_view::npos || (text[v] != '"' && text[v] != '\''))
                    return false;
                const size_t close = text.find(text[v], v + 1);
                if (close == std::string_view::npos) return false;
                j = close;
            }
        }
        if (j >= n) return false;
        i = j + 1;
    }
    return true;
}

// The 1-based line of the first "---" document marker followed by more text
// on its line, or 0 when there is none (OpenCV writes "---" alone).
inline size_t yamlInlineDocumentStart(std::string_view text) {
    size_t line = 1;
    for (size_t start = 0; start < text.size(); ++line) {
        const size_t end = std::min(text.find('\n', start), text.size());
        const std::string_view row = text.substr(start, end - start);
        if (row.rfind("---", 0) == 0 && row.find_first_not_of(" \t\r", 3) != std::string_view::npos)
            return line;
        start = end + 1;
    }
    return 0;
}

}  // namespace detail

// Ok when `text` may be given to cv::FileStorage (MEMORY); else an error
// naming `file`.
inline Status checkOpenCvText(std::string_view text, const std::filesystem::path& file) {
    if (const size_t nul = text.find('\0'); nul != std::string_view::npos) {
        return Error{file.string() + ": NUL byte at offset " + std::to_string(nul) +
                     " (not a text file)"};
    }
    // OpenCV reads XML when the text starts with "<?xml" (after a UTF-8 BOM).
    std::string_view body = text;
    if (body.rfind("\xEF\xBB\xBF", 0) == 0) body.remove_prefix(3);
    if (body.rfind("<?xml", 0) == 0) {
        if (!detail::xmlTagsAreComplete(body)) {
            return Error{file.string() +
                         ": truncated or malformed XML (a tag or comment is not "
                         "closed, or an attribute value is not quoted)"};
        }
        return {};
    }
    if (const size_t line = detail::yamlInlineDocumentStart(body); line != 0) {
        return Error{file.string() + ": line " + std::to_string(line) +
                     ": text after the YAML document start '---' (put '---' on a line of "
                     "its own)"};
    }
    return {};
}

// Largest matrix the readers accept (calibration matrices are 3x4 or smaller,
// distortion vectors 1x14 at most).
inline constexpr int kMaxFileMatrixElements = 1024;

// Ok when `node` is an "opencv-matrix" map with int rows and cols, at most
// kMaxFileMatrixElements elements and a data list no longer than that allows:
// only then may `node >> mat` run. Errors name `file` and `key`.
inline Status checkMatrixNode(const cv::FileNode& node, const std::filesystem::path& file,
                              const char* key) {
    constexpr int kMaxChannels = 4;  // OpenCV's dt allows up to 4 channels per element
    const auto fail = [&](const std::string& what) {
        return Error{file.string() + ": key '" + key + "': " + what};
    };
    if (!node.isMap()) return fail("not an OpenCV matrix (expected rows, cols, dt, data)");
    const cv::FileNode rows = node["rows"];
    const cv::FileNode cols = node["cols"];
    const cv::FileNode data = node["data"];
    if (!rows.isInt() || !cols.isInt() || !data.isSeq()) {
        return fail("not an OpenCV matrix (expected integer rows and cols and a data list)");
    }
    const long long r = static_cast<int>(rows);
    const long long c = static_cast<int>(cols);
    if (r < 0 || c < 0 || r * c > kMaxFileMatrixElements ||
        data.size() > static_cast<size_t>(kMaxFileMatrixElements) * kMaxChannels) {
        return fail("matrix " + std::to_string(r) + "x" + std::to_string(c) +
                    " is not a calibration matrix (at most " +
                    std::to_string(kMaxFileMatrixElements) + " elements)");
    }
    return {};
}

}  // namespace canopy::drivers
