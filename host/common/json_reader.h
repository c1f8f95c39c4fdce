// json_reader.h: strict JSON (RFC 8259) for job files, read with nlohmann-json's SAX interface so
// that every value and key keeps the line and column where it began ("job.json:12:9: ...") and a
// key given twice is an error rather than silently the last one. Objects keep their file order.
// No comments, no trailing commas, no NaN or Infinity, strings must be valid UTF-8.
#pragma once

#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "common/error.h"

namespace clr::json {

using Json = nlohmann::ordered_json;

// 1-based line and column (columns count UTF-8 characters, not bytes); 0:0 when unknown.
struct Position {
    int line = 0, column = 0;
};

// Thrown by parse_with_positions(): what() is "LINE:COLUMN: problem".
struct ParseError : Error {
    ParseError(Position at, const std::string& problem);
    Position where;
    std::string problem;
};

// A parsed text and where each of its values and keys began, by JSON pointer ("" for the root,
// "/renders/0/width" for a member's value or its key).
struct Document {
    Json root;
    std::map<std::string, Position> value_positions, key_positions;

    Position value_position(const std::string& pointer) const;
    Position key_position(const std::string& pointer) const;
};

// Parses one JSON text (an optional UTF-8 byte order mark, one value, whitespace). Nesting is
// bounded at kMaxDepth levels.
constexpr int kMaxDepth = 256;
Document parse_with_positions(const std::string& text);

// The pointer of a member or an item below `pointer` (~ and / escaped as RFC 6901 says).
std::string child_pointer(const std::string& pointer, const std::string& key);
std::string child_pointer(const std::string& pointer, size_t index);

// "a number", "a string", ... for messages ("expected a number, found a string").
const char* describe(const Json& value);

// JSON text for output: UTF-8 kept as it is (bytes that are not UTF-8 become U+FFFD), control
// characters escaped, `indent` spaces per level (-1: one line).
std::string dump(const Json& value, int indent = 2);

// Milliseconds rounded to microseconds, as reports write times.
double round_ms(double ms);

}  // namespace clr::json
