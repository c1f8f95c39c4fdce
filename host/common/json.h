// json.h: a small JSON (RFC 8259) reader and writer for job files and reports.
//
// The parser is strict, because a job file that is almost JSON is more likely a typo than an
// extension: no comments, no trailing commas, no duplicate keys, no NaN or Infinity, strings must
// be valid UTF-8. Every value remembers the line and column where it began, so later validation
// can point at the offending value ("job.json:12:9: ..."). Object members keep their file order.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "common/error.h"

namespace clr::json {

// 1-based line and column (columns count UTF-8 characters, not bytes); 0:0 for built values.
struct Position {
    int line = 0, column = 0;
};

enum class Type { Null, Bool, Number, String, Array, Object };

// "null", "a boolean", "a number", ... for messages ("expected a number, found a string").
const char* describe(Type type);

struct Member;

class Value {
  public:
    Value() = default;  // null
    static Value boolean(bool b);
    static Value number(double n);
    static Value string(std::string s);
    static Value array();
    static Value object();

    Type type() const { return type_; }
    bool is(Type t) const { return type_ == t; }
    Position position() const { return position_; }
    void set_position(Position p) { position_ = p; }

    // Accessors; each throws clr::Error when the value has another type.
    bool as_bool() const;
    double as_number() const;
    const std::string& as_string() const;
    const std::vector<Value>& items() const;
    const std::vector<Member>& members() const;

    // The member named `key` of an object, or nullptr (also for non-objects).
    const Value* find(const std::string& key) const;

    // Building: append to an array; append (or replace) a member of an object.
    Value& push_back(Value item);
    Value& set(const std::string& key, Value value, Position key_position = {});
    // The parser's append: the caller has already checked that the key is new.
    void append_member(Member member);

  private:
    Type type_ = Type::Null;
    bool bool_ = false;
    double number_ = 0.0;
    std::string string_;
    std::vector<Value> items_;
    std::vector<Member> members_;
    Position position_;
};

struct Member {
    std::string key;
    Value value;
    Position key_position;
};

// Thrown by parse(): what() is "LINE:COLUMN: problem"; `where` holds the same position.
struct ParseError : Error {
    ParseError(Position at, const std::string& problem);
    Position where;
    std::string problem;
};

// Parses one JSON text (an optional UTF-8 byte order mark, one value, whitespace).
Value parse(const std::string& text);

// The JSON text of a value: indent 0 writes one line, otherwise members and items one per line,
// indented by `indent` spaces per level. Numbers round-trip (integers print without a fraction);
// non-finite numbers, which JSON cannot hold, are written as null.
std::string serialize(const Value& value, int indent = 2);

}  // namespace clr::json
