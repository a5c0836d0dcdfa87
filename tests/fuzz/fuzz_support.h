// Shared pieces of the libFuzzer targets in tests/fuzz: the invariant check
// and the input as the text the readers parse, and the rule that a rejected
// input gets an error naming what was read.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

namespace canopy::fuzz {

// A failed check is a crash for the fuzzer: it reports the input.
inline void check(bool condition) {
    if (!condition) std::abort();
}

// The fuzzer's bytes as text, for the readers that parse text.
inline std::string inputText(const uint8_t* data, size_t size) {
    return std::string(reinterpret_cast<const char*>(data), size);
}

// True when the reader rejected the input (`result` holds an error); the
// error message must then start with `prefix`, the name of what was read.
template <typename Result>
bool rejectedNaming(const Result& result, const std::string& prefix) {
    if (result) return false;
    check(result.error().message.rfind(prefix, 0) == 0);
    return true;
}

}  // namespace canopy::fuzz
