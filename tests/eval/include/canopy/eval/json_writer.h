// Minimal streaming JSON writer for canopy-eval's report (no JSON library in
// the dependency set). Non-finite numbers are written as null.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace canopy::eval {

class JsonWriter {
  public:
    JsonWriter& beginObject();
    JsonWriter& endObject();
    JsonWriter& beginArray();
    JsonWriter& endArray();
    JsonWriter& key(const std::string& name);
    JsonWriter& value(double number);
    JsonWriter& value(int64_t number);
    JsonWriter& value(bool flag);
    JsonWriter& value(const std::string& text);
    JsonWriter& value(const char* text) { return value(std::string(text)); }
    JsonWriter& null();

    const std::string& text() const { return text_; }

  private:
    void separate();  // comma + newline/indent before an element
    void indent();
    static std::string escape(const std::string& text);

    std::string text_;
    std::vector<bool> hasElement_;  // per open container: anything written yet
    bool afterKey_ = false;
};

}  // namespace canopy::eval
