// json.cpp: a recursive-descent JSON parser with positions, and a writer.
#include "common/json.h"

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <unordered_map>

namespace clr::json {

const char* describe(Type type) {
    switch (type) {
        case Type::Null:
            return "null";
        case Type::Bool:
            return "a boolean";
        case Type::Number:
            return "a number";
        case Type::String:
            return "a string";
        case Type::Array:
            return "an array";
        case Type::Object:
            return "an object";
    }
    return "a value";
}

Value Value::boolean(bool b) {
    Value v;
    v.type_ = Type::Bool;
    v.bool_ = b;
    return v;
}

Value Value::number(double n) {
    Value v;
    v.type_ = Type::Number;
    v.number_ = n;
    return v;
}

Value Value::string(std::string s) {
    Value v;
    v.type_ = Type::String;
    v.string_ = std::move(s);
    return v;
}

Value Value::array() {
    Value v;
    v.type_ = Type::Array;
    return v;
}

Value Value::object() {
    Value v;
    v.type_ = Type::Object;
    return v;
}

static void require_type(const Value& v, Type wanted) {
    if (v.type() != wanted)
        throw Error(std::string("expected ") + describe(wanted) + ", found " + describe(v.type()));
}

bool Value::as_bool() const {
    require_type(*this, Type::Bool);
    return bool_;
}

double Value::as_number() const {
    require_type(*this, Type::Number);
    return number_;
}

const std::string& Value::as_string() const {
    require_type(*this, Type::String);
    return string_;
}

const std::vector<Value>& Value::items() const {
    require_type(*this, Type::Array);
    return items_;
}

const std::vector<Member>& Value::members() const {
    require_type(*this, Type::Object);
    return members_;
}

const Value* Value::find(const std::string& key) const {
    if (type_ != Type::Object) return nullptr;
    for (const Member& m : members_)
        if (m.key == key) return &m.value;
    return nullptr;
}

Value& Value::push_back(Value item) {
    require_type(*this, Type::Array);
    items_.push_back(std::move(item));
    return items_.back();
}

void Value::append_member(Member member) {
    require_type(*this, Type::Object);
    members_.push_back(std::move(member));
}

Value& Value::set(const std::string& key, Value value, Position key_position) {
    require_type(*this, Type::Object);
    for (Member& m : members_)
        if (m.key == key) return m.value = std::move(value);
    members_.push_back(Member{key, std::move(value), key_position});
    return members_.back().value;
}

ParseError::ParseError(Position at, const std::string& problem_text)
    : Error(std::to_string(at.line) + ":" + std::to_string(at.column) + ": " + problem_text),
      where(at),
      problem(problem_text) {}

namespace {

// Deep enough for any real job file; shallow enough that a hostile "[[[[..." cannot exhaust the
// stack of the recursive descent.
constexpr int kMaxDepth = 256;

class Parser {
  public:
    explicit Parser(const std::string& text) : text_(text) {}

    Value parse_document() {
        if (text_.compare(0, 3, "\xEF\xBB\xBF") == 0) pos_ = 3;  // UTF-8 byte order mark
        skip_whitespace();
        Value v = parse_value(0);
        skip_whitespace();
        if (!at_end()) fail("unexpected " + describe_next() + " after the JSON value");
        return v;
    }

  private:
    const std::string& text_;
    size_t pos_ = 0;
    Position here_{1, 1};

    bool at_end() const { return pos_ >= text_.size(); }
    char peek() const { return at_end() ? '\0' : text_[pos_]; }

    // Moves past one byte, keeping the line and column; UTF-8 continuation bytes do not start a
    // new column, so columns count characters as an editor shows them.
    void advance() {
        unsigned char c = static_cast<unsigned char>(text_[pos_++]);
        if (c == '\n') {
            ++here_.line;
            here_.column = 1;
        } else if ((c & 0xC0) != 0x80) {
            ++here_.column;
        }
    }

    [[noreturn]] void fail(const std::string& problem) const { throw ParseError(here_, problem); }
    [[noreturn]] void fail_at(Position at, const std::string& problem) const {
        throw ParseError(at, problem);
    }

    // What the parser is looking at, for messages.
    std::string describe_next() const {
        if (at_end()) return "end of input";
        unsigned char c = static_cast<unsigned char>(peek());
        if (c == '\n') return "a line break";
        if (c < 0x20 || c == 0x7F) {
            char code[8];
            std::snprintf(code, sizeof code, "0x%02X", c);
            return std::string("control character ") + code;
        }
        if (c >= 0x80) return "a non-ASCII character";
        return std::string("'") + char(c) + "'";
    }

    void skip_whitespace() {
        while (!at_end()) {
            char c = peek();
            if (c != ' ' && c != '\t' && c != '\n' && c != '\r') break;
            advance();
        }
    }

    void expect(char c, const char* context) {
        if (peek() != c) fail(std::string("expected '") + c + "' " + context + ", found " + describe_next());
        advance();
    }

    Value parse_value(int depth) {
        Position start = here_;
        Value v;
        switch (peek()) {
            case '{':
                v = parse_object(depth);
                break;
            case '[':
                v = parse_array(depth);
                break;
            case '"':
                v = Value::string(parse_string());
                break;
            case 't':
                parse_literal("true");
                v = Value::boolean(true);
                break;
            case 'f':
                parse_literal("false");
                v = Value::boolean(false);
                break;
            case 'n':
                parse_literal("null");
                break;
            default:
                if (peek() == '-' || (peek() >= '0' && peek() <= '9')) {
                    v = Value::number(parse_number());
                    break;
                }
                fail("expected a JSON value, found " + describe_next());
        }
        v.set_position(start);
        return v;
    }

    void parse_literal(const char* word) {
        Position start = here_;
        for (const char* c = word; *c; ++c) {
            if (peek() != *c) fail_at(start, std::string("invalid literal (expected '") + word + "')");
            advance();
        }
        // "trueish" is not true followed by garbage the caller would report less clearly.
        char next = peek();
        if ((next >= 'a' && next <= 'z') || (next >= 'A' && next <= 'Z') || (next >= '0' && next <= '9'))
            fail_at(start, std::string("invalid literal (expected '") + word + "')");
    }

    Value parse_object(int depth) {
        if (depth >= kMaxDepth) fail("nesting deeper than " + std::to_string(kMaxDepth) + " levels");
        advance();  // '{'
        Value object = Value::object();
        std::unordered_map<std::string, Position> seen;  // key -> where it first stood
        skip_whitespace();
        if (peek() == '}') {
            advance();
            return object;
        }
        for (;;) {
            skip_whitespace();
            if (peek() != '"') {
                if (peek() == '}') fail("trailing comma before '}'");
                fail("expected a member name in double quotes, found " + describe_next());
            }
            Position key_at = here_;
            std::string key = parse_string();
            auto [first, inserted] = seen.emplace(key, key_at);
            if (!inserted)
                fail_at(key_at, "duplicate key '" + key + "' (first at " +
                                    std::to_string(first->second.line) + ":" +
                                    std::to_string(first->second.column) + ")");
            skip_whitespace();
            expect(':', "after the member name");
            skip_whitespace();
            Value value = parse_value(depth + 1);
            object.append_member(Member{std::move(key), std::move(value), key_at});
            skip_whitespace();
            if (peek() == ',') {
                advance();
                continue;
            }
            if (peek() == '}') {
                advance();
                return object;
            }
            fail("expected ',' or '}' after an object member, found " + describe_next());
        }
    }

    Value parse_array(int depth) {
        if (depth >= kMaxDepth) fail("nesting deeper than " + std::to_string(kMaxDepth) + " levels");
        advance();  // '['
        Value array = Value::array();
        skip_whitespace();
        if (peek() == ']') {
            advance();
            return array;
        }
        for (;;) {
            skip_whitespace();
            if (peek() == ']') fail("trailing comma before ']'");
            array.push_back(parse_value(depth + 1));
            skip_whitespace();
            if (peek() == ',') {
                advance();
                continue;
            }
            if (peek() == ']') {
                advance();
                return array;
            }
            fail("expected ',' or ']' after an array element, found " + describe_next());
        }
    }

    double parse_number() {
        Position start = here_;
        size_t first = pos_;
        auto digits = [&] {
            size_t n = 0;
            while (peek() >= '0' && peek() <= '9') {
                advance();
                ++n;
            }
            return n;
        };
        if (peek() == '-') advance();
        if (peek() == '0') {
            advance();
            if (peek() >= '0' && peek() <= '9') fail_at(start, "numbers must not have leading zeros");
        } else if (digits() == 0) {
            fail("expected a digit, found " + describe_next());
        }
        if (peek() == '.') {
            advance();
            if (digits() == 0) fail("expected a digit after the decimal point, found " + describe_next());
        }
        if (peek() == 'e' || peek() == 'E') {
            advance();
            if (peek() == '+' || peek() == '-') advance();
            if (digits() == 0) fail("expected a digit in the exponent, found " + describe_next());
        }
        double value = 0.0;
        const char* begin = text_.data() + first;
        const char* end = text_.data() + pos_;
        // from_chars: no locale can turn the decimal point into a comma.
        auto [ptr, ec] = std::from_chars(begin, end, value);
        if (ec == std::errc::result_out_of_range) {
            // It leaves the value alone both for overflow and for underflow; only overflow is
            // an error (a tiny number is near enough to zero), and strtod tells them apart.
            value = std::strtod(std::string(begin, end).c_str(), nullptr);
            if (std::isinf(value)) fail_at(start, "number '" + std::string(begin, end) + "' is out of range");
        } else if (ptr != end) {
            fail_at(start, "number '" + std::string(begin, end) + "' is not a number");
        }
        return value;
    }

    unsigned parse_hex4() {
        unsigned code = 0;
        for (int i = 0; i < 4; ++i) {
            char c = peek();
            unsigned digit;
            if (c >= '0' && c <= '9')
                digit = unsigned(c - '0');
            else if (c >= 'a' && c <= 'f')
                digit = unsigned(c - 'a' + 10);
            else if (c >= 'A' && c <= 'F')
                digit = unsigned(c - 'A' + 10);
            else
                fail("expected a hexadecimal digit in \\u escape, found " + describe_next());
            code = code * 16 + digit;
            advance();
        }
        return code;
    }

    static void append_utf8(std::string& out, uint32_t code) {
        if (code < 0x80) {
            out += char(code);
        } else if (code < 0x800) {
            out += char(0xC0 | (code >> 6));
            out += char(0x80 | (code & 0x3F));
        } else if (code < 0x10000) {
            out += char(0xE0 | (code >> 12));
            out += char(0x80 | ((code >> 6) & 0x3F));
            out += char(0x80 | (code & 0x3F));
        } else {
            out += char(0xF0 | (code >> 18));
            out += char(0x80 | ((code >> 12) & 0x3F));
            out += char(0x80 | ((code >> 6) & 0x3F));
            out += char(0x80 | (code & 0x3F));
        }
    }

    // One UTF-8 sequence copied through after checking it is well formed (no overlong forms, no
    // surrogates, nothing above U+10FFFF).
    void copy_utf8_sequence(std::string& out) {
        Position start = here_;
        unsigned char lead = static_cast<unsigned char>(peek());
        int length = lead >= 0xF0 && lead <= 0xF4   ? 4
                     : lead >= 0xE0                 ? 3
                     : lead >= 0xC2 && lead <= 0xDF ? 2
                                                    : 0;
        if (length == 0) fail_at(start, "invalid UTF-8 in string");
        uint32_t code = lead & (0x7F >> length);
        out += char(lead);
        advance();
        for (int i = 1; i < length; ++i) {
            unsigned char c = static_cast<unsigned char>(peek());
            if (at_end() || (c & 0xC0) != 0x80) fail_at(start, "invalid UTF-8 in string");
            code = (code << 6) | (c & 0x3F);
            out += char(c);
            advance();
        }
        static const uint32_t kSmallest[5] = {0, 0, 0x80, 0x800, 0x10000};
        if (code < kSmallest[length] || code > 0x10FFFF || (code >= 0xD800 && code <= 0xDFFF))
            fail_at(start, "invalid UTF-8 in string");
    }

    std::string parse_string() {
        Position start = here_;
        advance();  // opening quote
        std::string out;
        for (;;) {
            if (at_end()) fail_at(start, "unterminated string");
            unsigned char c = static_cast<unsigned char>(peek());
            if (c == '"') {
                advance();
                return out;
            }
            if (c < 0x20) {
                if (c == '\n') fail_at(start, "unterminated string (line break inside it)");
                fail("unescaped " + describe_next() + " in string");
            }
            if (c >= 0x80) {
                copy_utf8_sequence(out);
                continue;
            }
            if (c != '\\') {
                out += char(c);
                advance();
                continue;
            }
            Position escape_at = here_;
            advance();
            char e = peek();
            if (at_end()) fail_at(start, "unterminated string");
            advance();
            switch (e) {
                case '"':
                    out += '"';
                    break;
                case '\\':
                    out += '\\';
                    break;
                case '/':
                    out += '/';
                    break;
                case 'b':
                    out += '\b';
                    break;
                case 'f':
                    out += '\f';
                    break;
                case 'n':
                    out += '\n';
                    break;
                case 'r':
                    out += '\r';
                    break;
                case 't':
                    out += '\t';
                    break;
                case 'u': {
                    uint32_t code = parse_hex4();
                    if (code >= 0xDC00 && code <= 0xDFFF)
                        fail_at(escape_at, "\\u escape is a lone low surrogate");
                    if (code >= 0xD800 && code <= 0xDBFF) {
                        // A high surrogate must be followed by an escaped low surrogate.
                        if (peek() != '\\')
                            fail_at(escape_at, "\\u escape is a high surrogate without its pair");
                        advance();
                        if (peek() != 'u')
                            fail_at(escape_at, "\\u escape is a high surrogate without its pair");
                        advance();
                        uint32_t low = parse_hex4();
                        if (low < 0xDC00 || low > 0xDFFF)
                            fail_at(escape_at, "\\u escape is a high surrogate without its pair");
                        code = 0x10000 + ((code - 0xD800) << 10) + (low - 0xDC00);
                    }
                    append_utf8(out, code);
                    break;
                }
                default: {
                    bool printable =
                        static_cast<unsigned char>(e) >= 0x20 && static_cast<unsigned char>(e) < 0x7F;
                    fail_at(escape_at, std::string("invalid escape '\\") +
                                           (printable ? std::string(1, e) : "?") + "' in string");
                }
            }
        }
    }
};

void write_string(std::string& out, const std::string& s) {
    out += '"';
    for (unsigned char c : s) {
        switch (c) {
            case '"':
                out += "\\\"";
                break;
            case '\\':
                out += "\\\\";
                break;
            case '\n':
                out += "\\n";
                break;
            case '\r':
                out += "\\r";
                break;
            case '\t':
                out += "\\t";
                break;
            case '\b':
                out += "\\b";
                break;
            case '\f':
                out += "\\f";
                break;
            default:
                if (c < 0x20) {
                    char code[8];
                    std::snprintf(code, sizeof code, "\\u%04X", c);
                    out += code;
                } else {
                    out += char(c);
                }
        }
    }
    out += '"';
}

void write_number(std::string& out, double n) {
    if (!std::isfinite(n)) {
        out += "null";
        return;
    }
    char buffer[32];
    // Integers up to 2^53 print exactly without a fraction; anything else in the fewest digits
    // that read back as the same double.
    if (n == std::floor(n) && std::fabs(n) < 9007199254740992.0) {
        std::snprintf(buffer, sizeof buffer, "%.0f", n);
    } else {
        std::snprintf(buffer, sizeof buffer, "%.15g", n);
        if (std::strtod(buffer, nullptr) != n) std::snprintf(buffer, sizeof buffer, "%.17g", n);
    }
    out += buffer;
}

void write_value(std::string& out, const Value& v, int indent, int level) {
    auto newline = [&](int at_level) {
        if (indent == 0) return;
        out += '\n';
        out.append(size_t(indent) * size_t(at_level), ' ');
    };
    switch (v.type()) {
        case Type::Null:
            out += "null";
            break;
        case Type::Bool:
            out += v.as_bool() ? "true" : "false";
            break;
        case Type::Number:
            write_number(out, v.as_number());
            break;
        case Type::String:
            write_string(out, v.as_string());
            break;
        case Type::Array: {
            const std::vector<Value>& items = v.items();
            if (items.empty()) {
                out += "[]";
                break;
            }
            out += '[';
            for (size_t i = 0; i < items.size(); ++i) {
                if (i) out += indent ? "," : ", ";
                newline(level + 1);
                write_value(out, items[i], indent, level + 1);
            }
            newline(level);
            out += ']';
            break;
        }
        case Type::Object: {
            const std::vector<Member>& members = v.members();
            if (members.empty()) {
                out += "{}";
                break;
            }
            out += '{';
            for (size_t i = 0; i < members.size(); ++i) {
                if (i) out += indent ? "," : ", ";
                newline(level + 1);
                write_string(out, members[i].key);
                out += ": ";
                write_value(out, members[i].value, indent, level + 1);
            }
            newline(level);
            out += '}';
            break;
        }
    }
}

}  // namespace

Value parse(const std::string& text) {
    return Parser(text).parse_document();
}

std::string serialize(const Value& value, int indent) {
    std::string out;
    write_value(out, value, indent, 0);
    return out;
}

}  // namespace clr::json
