// Minimal JSON writer (json_writer.h).
#include "canopy/eval/json_writer.h"

#include <cmath>
#include <cstdio>

namespace canopy::eval {

namespace {
constexpr int kIndentSpaces = 2;
}  // namespace

void JsonWriter::indent() {
    text_ += '\n';
    text_.append(hasElement_.size() * kIndentSpaces, ' ');
}

void JsonWriter::separate() {
    if (afterKey_) {
        afterKey_ = false;
        return;
    }
    if (hasElement_.empty()) return;
    if (hasElement_.back()) text_ += ',';
    hasElement_.back() = true;
    indent();
}

JsonWriter& JsonWriter::beginObject() {
    separate();
    text_ += '{';
    hasElement_.push_back(false);
    return *this;
}

JsonWriter& JsonWriter::endObject() {
    const bool any = hasElement_.back();
    hasElement_.pop_back();
    if (any) indent();
    text_ += '}';
    return *this;
}

JsonWriter& JsonWriter::beginArray() {
    separate();
    text_ += '[';
    hasElement_.push_back(false);
    return *this;
}

JsonWriter& JsonWriter::endArray() {
    const bool any = hasElement_.back();
    hasElement_.pop_back();
    if (any) indent();
    text_ += ']';
    return *this;
}

JsonWriter& JsonWriter::key(const std::string& name) {
    separate();
    text_ += escape(name) + ": ";
    afterKey_ = true;
    return *this;
}

JsonWriter& JsonWriter::value(double number) {
    if (!std::isfinite(number)) return null();
    separate();
    char text[32];
    std::snprintf(text, sizeof(text), "%.10g", number);
    text_ += text;
    return *this;
}

JsonWriter& JsonWriter::value(int64_t number) {
    separate();
    text_ += std::to_string(number);
    return *this;
}

JsonWriter& JsonWriter::value(bool flag) {
    separate();
    text_ += flag ? "true" : "false";
    return *this;
}

JsonWriter& JsonWriter::value(const std::string& text) {
    separate();
    text_ += escape(text);
    return *this;
}

JsonWriter& JsonWriter::null() {
    separate();
    text_ += "null";
    return *this;
}

std::string JsonWriter::escape(const std::string& text) {
    std::string out = "\"";
    for (const char ch : text) {
        if (ch == '"' || ch == '\\') {
            out += '\\';
            out += ch;
        } else if (static_cast<unsigned char>(ch) < 0x20) {
            char code[8];
            std::snprintf(code, sizeof(code), "\\u%04x",
                          static_cast<unsigned>(static_cast<unsigned char>(ch)));
            out += code;
        } else {
            out += ch;
        }
    }
    return out + "\"";
}

}  // namespace canopy::eval
