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

// Where and why YAML text leaves the block subset that cv::FileStorage
// writes: a "%YAML" directive on line 1 only, "---" alone, then "key: value"
// lines whose top level starts in column 1; deeper indentation only under a
// "key:" or "key: !!tag" line, and back only to an indentation in use;
// "- item" lines only as such a key's list; values plain, quoted or
// flow ("[ ... ]" / "{ ... }", which may run over lines). Anchors, aliases,
// block scalars and tabs are refused. OpenCV 4.6's YAML reader never returns
// on some inputs outside this subset (found by tests/fuzz), so untrusted
// text is held to it. line: 1-based, 0 when the text is in the subset.
struct YamlStructureError {
    size_t line = 0;
    const char* what = "";
};

// Flow brackets and quotes of one value, from `value` on: updates the
// bracket depth; false on a stray closing bracket or an unclosed quote.
inline bool scanFlow(std::string_view value, int& depth) {
    for (size_t i = 0; i < value.size(); ++i) {
        const char c = value[i];
        if (c == '"' || c == '\'') {
            size_t j = i + 1;
            while (j < value.size() && value[j] != c) j += (value[j] == '\\' && c == '"') ? 2 : 1;
            if (j >= value.size()) return false;
            i = j;
        } else if (c == '[' || c == '{') {
            ++depth;
        } else if (c == ']' || c == '}') {
            if (--depth < 0) return false;
        } else if (c == '#' && (i == 0 || value[i - 1] == ' ') && depth == 0) {
            return true;  // a comment
        }
    }
    return true;
}

inline YamlStructureError yamlStructure(std::string_view text) {
    constexpr size_t kMaxDepth = 16;
    size_t indents[kMaxDepth];  // open blocks, outermost first
    bool listBlock[kMaxDepth];
    size_t depth = 0;
    bool mayNest = true;  // the next content line may open a deeper block
    bool content = false;
    int flowDepth = 0;
    size_t flowIndent = 0;
    size_t line = 0;
    for (size_t start = 0; start <= text.size(); ++line) {
        size_t end = text.find('\n', start);
        if (end == std::string_view::npos) end = text.size();
        std::string_view row = text.substr(start, end - start);
        start = end + 1;
        if (!row.empty() && row.back() == '\r') row.remove_suffix(1);
        const size_t n = line + 1;
        const size_t indent = row.find_first_not_of(' ');
        if (indent == std::string_view::npos) continue;  // blank
        std::string_view body = row.substr(indent);
        if (flowDepth > 0) {
            if (indent <= flowIndent) return {n, "a '[' or '{' list is not closed"};
            if (!scanFlow(body, flowDepth)) return {n, "unbalanced brackets or quotes"};
            continue;
        }
        if (body[0] == '\t') return {n, "a tab in the indentation"};
        if (body[0] == '#') continue;
        if (body[0] == '%') {
            if (n != 1 || indent != 0 ||
                (body.rfind("%YAML:1.", 0) != 0 && body.rfind("%YAML 1.", 0) != 0))
                return {n, "a directive other than '%YAML:1.x' on the first line"};
            continue;
        }
        if (body.rfind("---", 0) == 0 || body.rfind("...", 0) == 0) {
            if (indent != 0 || content ||
                body.find_first_not_of(" \t", 3) != std::string_view::npos)
                return {n, "a document marker that is not '---' alone before the first key"};
            continue;
        }
        content = true;
        const bool item = body[0] == '-' && (body.size() == 1 || body[1] == ' ');
        if (mayNest && (depth == 0 || indent > indents[depth - 1])) {
            if (depth == 0 && indent != 0) return {n, "the top-level keys must start in column 1"};
            if (depth == kMaxDepth) return {n, "nested too deeply"};
            indents[depth] = indent;
            listBlock[depth] = item;
            ++depth;
        } else {
            while (depth > 0 && indent < indents[depth - 1]) --depth;
            if (depth == 0 || indent != indents[depth - 1])
                return {n, "indentation that matches no enclosing key"};
        }
        if (item != listBlock[depth - 1])
            return {n, item ? "a '- ' list item among keys" : "a key among '- ' list items"};
        std::string_view value;
        if (item) {
            value = body.substr(1);
        } else {
            const size_t colon = body.find(':');
            if (colon == std::string_view::npos || colon == 0 ||
                (colon + 1 < body.size() && body[colon + 1] != ' '))
                return {n, "expected 'key: value'"};
            for (const char c : body.substr(0, colon)) {
                const bool ok = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') ||
                                (c >= '0' && c <= '9') || c == '_' || c == '-' || c == '.';
                if (!ok)
                    return {n, "a key with characters other than letters, digits, '_', '-', '.'"};
            }
            value = body.substr(colon + 1);
        }
        value.remove_prefix(std::min(value.size(), value.find_first_not_of(' ')));
        mayNest = false;
        if (value.rfind("!!", 0) == 0) {  // a type tag, e.g. !!opencv-matrix
            const size_t tagEnd = value.find(' ');
            value =
                tagEnd == std::string_view::npos ? std::string_view{} : value.substr(tagEnd + 1);
            value.remove_prefix(std::min(value.size(), value.find_first_not_of(' ')));
        }
        if (value.empty() || value[0] == '#') {
            if (item) return {n, "an empty '- ' list item"};
            mayNest = true;
            continue;
        }
        const char first = value[0];
        if (first == '&' || first == '*' || first == '|' || first == '>' || first == '!' ||
            first == '%' || first == '@' || first == '`' || first == '?' ||
            (first == '-' && (value.size() == 1 || value[1] == ' ')) ||
            (first == ':' && (value.size() == 1 || value[1] == ' ')))
            return {n, "a value form FileStorage does not write (anchor, alias, tag, block)"};
        if (!scanFlow(value, flowDepth)) return {n, "unbalanced brackets or quotes"};
        if (first != '[' && first != '{' && flowDepth != 0)
            return {n, "a bracket inside a plain value"};
        flowIndent = indent;
    }
    if (flowDepth > 0) return {line, "a '[' or '{' list is not closed at the end of the text"};
    return {};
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
    // OpenCV reads JSON when the text starts with '{' (after white space).
    const size_t first = body.find_first_not_of(" \t\r\n");
    const bool json = first != std::string_view::npos && body[first] == '{';
    if (const detail::YamlStructureError e =
            json ? detail::YamlStructureError{} : detail::yamlStructure(body);
        e.line != 0) {
        return Error{file.string() + ": line " + std::to_string(e.line) + ": " + e.what +
                     " (not the YAML that cv::FileStorage writes)"};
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
