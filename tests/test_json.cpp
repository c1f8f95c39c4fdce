// The JSON reader and writer of job files and reports (host/common/json.h): every value type, the exact
// position of every syntax error, the strictness that keeps typos from passing, round trips.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <string>

#include "common/json.h"

using clr::json::parse;
using clr::json::ParseError;
using clr::json::serialize;
using clr::json::Type;
using clr::json::Value;

namespace {

// The "LINE:COLUMN: problem" message of a text that must not parse.
std::string parse_error(const std::string& text) {
    try {
        parse(text);
    } catch (const ParseError& e) {
        return e.what();
    }
    return "(parsed)";
}

}  // namespace

TEST_CASE("json: every value type, nested, with members in file order", "[json]") {
    Value v = parse(R"({"b": true, "a": [1, -2.5, 3e2, "x", null, {}], "c": {"d": false}, "e": []})");
    REQUIRE(v.is(Type::Object));
    const auto& m = v.members();
    REQUIRE(m.size() == 4);
    CHECK(m[0].key == "b");  // file order, not sorted
    CHECK(m[1].key == "a");
    CHECK(v.find("b")->as_bool() == true);
    const auto& a = v.find("a")->items();
    REQUIRE(a.size() == 6);
    CHECK(a[0].as_number() == 1.0);
    CHECK(a[1].as_number() == -2.5);
    CHECK(a[2].as_number() == 300.0);
    CHECK(a[3].as_string() == "x");
    CHECK(a[4].is(Type::Null));
    CHECK(a[5].is(Type::Object));
    CHECK(a[5].members().empty());
    CHECK(v.find("c")->find("d")->as_bool() == false);
    CHECK(v.find("e")->items().empty());
    CHECK(v.find("missing") == nullptr);
    CHECK(parse("  42  ").as_number() == 42.0);
    CHECK(parse("\"top\"").as_string() == "top");
}

TEST_CASE("json: values and keys remember their line and column", "[json]") {
    Value v = parse("{\n  \"width\": 32,\n  \"list\": [\n    7, \"\xC3\xA9\xC3\xA9\", 8\n  ]\n}");
    CHECK(v.position().line == 1);
    CHECK(v.position().column == 1);
    const Value* width = v.find("width");
    CHECK(width->position().line == 2);
    CHECK(width->position().column == 12);
    CHECK(v.members()[0].key_position.line == 2);
    CHECK(v.members()[0].key_position.column == 3);
    const auto& list = v.find("list")->items();
    CHECK(list[0].position().line == 4);
    CHECK(list[0].position().column == 5);
    // Columns count characters: the two-byte 'é's are one column each (bytes would give 16).
    CHECK(list[2].position().column == 14);
}

TEST_CASE("json: strings decode every escape and check UTF-8", "[json]") {
    CHECK(parse(R"("a\"b\\c\/d\b\f\n\r\t")").as_string() == "a\"b\\c/d\b\f\n\r\t");
    CHECK(parse(R"("\u0041\u00e9\u20AC")").as_string() == "A\xC3\xA9\xE2\x82\xAC");
    CHECK(parse(R"("\ud83d\ude00")").as_string() == "\xF0\x9F\x98\x80");  // surrogate pair -> U+1F600
    CHECK(parse("\"\xE2\x82\xAC raw\"").as_string() == "\xE2\x82\xAC raw");
    CHECK(parse(R"("")").as_string().empty());

    CHECK(parse_error(R"("\ude00")") == "1:2: \\u escape is a lone low surrogate");
    CHECK(parse_error(R"("\ud83d x")") == "1:2: \\u escape is a high surrogate without its pair");
    CHECK(parse_error(R"("\ud83d\u0041")") == "1:2: \\u escape is a high surrogate without its pair");
    CHECK(parse_error(R"("\u12G4")") == "1:6: expected a hexadecimal digit in \\u escape, found 'G'");
    CHECK(parse_error(R"("\q")") == "1:2: invalid escape '\\q' in string");
    CHECK(parse_error("\"tab\there\"") == "1:5: unescaped control character 0x09 in string");
    CHECK(parse_error("\"open") == "1:1: unterminated string");
    CHECK(parse_error("\"line\nbreak\"") == "1:1: unterminated string (line break inside it)");
    CHECK(parse_error("\"\xC3\"") == "1:2: invalid UTF-8 in string");          // truncated sequence
    CHECK(parse_error("\"\xC0\xAF\"") == "1:2: invalid UTF-8 in string");      // overlong '/'
    CHECK(parse_error("\"\xED\xA0\x80\"") == "1:2: invalid UTF-8 in string");  // encoded surrogate
    CHECK(parse_error("\"\xFF\"") == "1:2: invalid UTF-8 in string");
}

TEST_CASE("json: numbers follow the JSON grammar exactly", "[json]") {
    CHECK(parse("0").as_number() == 0.0);
    CHECK(parse("-0.125").as_number() == -0.125);
    CHECK(parse("1E+3").as_number() == 1000.0);
    CHECK(parse("2e-2").as_number() == 0.02);
    CHECK(parse("123456789012345").as_number() == 123456789012345.0);
    CHECK(parse("1e-400").as_number() == 0.0);  // underflow is a tiny number, not an error

    CHECK(parse_error("01") == "1:1: numbers must not have leading zeros");
    CHECK(parse_error("1.") == "1:3: expected a digit after the decimal point, found end of input");
    CHECK(parse_error("1.e5") == "1:3: expected a digit after the decimal point, found 'e'");
    CHECK(parse_error(".5") == "1:1: expected a JSON value, found '.'");
    CHECK(parse_error("+1") == "1:1: expected a JSON value, found '+'");
    CHECK(parse_error("-") == "1:2: expected a digit, found end of input");
    CHECK(parse_error("1e") == "1:3: expected a digit in the exponent, found end of input");
    CHECK(parse_error("1e999") == "1:1: number '1e999' is out of range");
    CHECK(parse_error("NaN") == "1:1: expected a JSON value, found 'N'");
    CHECK(parse_error("[Infinity]") == "1:2: expected a JSON value, found 'I'");
}

TEST_CASE("json: syntax errors name the line, column and what was found", "[json]") {
    CHECK(parse_error("") == "1:1: expected a JSON value, found end of input");
    CHECK(parse_error("   \n  ") == "2:3: expected a JSON value, found end of input");
    CHECK(parse_error("{\n  \"a\": 1,\n  \"b\": }") == "3:8: expected a JSON value, found '}'");
    CHECK(parse_error("{\"a\": 1,}") == "1:9: trailing comma before '}'");
    CHECK(parse_error("[1, 2,]") == "1:7: trailing comma before ']'");
    CHECK(parse_error("{\"a\" 1}") == "1:6: expected ':' after the member name, found '1'");
    CHECK(parse_error("{\"a\": 1 \"b\": 2}") ==
          "1:9: expected ',' or '}' after an object member, found '\"'");
    CHECK(parse_error("[1 2]") == "1:4: expected ',' or ']' after an array element, found '2'");
    CHECK(parse_error("{a: 1}") == "1:2: expected a member name in double quotes, found 'a'");
    CHECK(parse_error("{\"a\": 1,\n \"a\": 2}") == "2:2: duplicate key 'a' (first at 1:2)");
    CHECK(parse_error("{} {}") == "1:4: unexpected '{' after the JSON value");
    CHECK(parse_error("[1] // comment") == "1:5: unexpected '/' after the JSON value");
    CHECK(parse_error("tru") == "1:1: invalid literal (expected 'true')");
    CHECK(parse_error("nul") == "1:1: invalid literal (expected 'null')");
    CHECK(parse_error("falsey") == "1:1: invalid literal (expected 'false')");
    CHECK(parse_error("[1,\n\n    \x01]") == "3:5: expected a JSON value, found control character 0x01");
    CHECK(parse_error("[\n") == "2:1: expected a JSON value, found end of input");
    CHECK(parse_error("{\"a\": [1, 2}") == "1:12: expected ',' or ']' after an array element, found '}'");
    // The message also carries the position as numbers.
    try {
        parse("[1,\n  x]");
        FAIL("parsed");
    } catch (const ParseError& e) {
        CHECK(e.where.line == 2);
        CHECK(e.where.column == 3);
        CHECK(e.problem == "expected a JSON value, found 'x'");
    }
}

TEST_CASE("json: a byte order mark is skipped and nesting is bounded", "[json]") {
    CHECK(parse("\xEF\xBB\xBF{\"a\": 1}").find("a")->as_number() == 1.0);
    std::string deep_ok(200, '['), deep_bad(300, '[');
    deep_ok += std::string(200, ']');
    CHECK_NOTHROW(parse(deep_ok));
    CHECK(parse_error(deep_bad) == "1:257: nesting deeper than 256 levels");
}

TEST_CASE("json: accessors refuse the wrong type", "[json]") {
    Value v = parse(R"({"n": 1})");
    CHECK_THROWS_WITH(v.find("n")->as_string(), "expected a string, found a number");
    CHECK_THROWS_WITH(v.items(), "expected an array, found an object");
    CHECK_THROWS_WITH(Value().as_bool(), "expected a boolean, found null");
    CHECK(Value().find("x") == nullptr);
}

TEST_CASE("json: serialize writes what parse reads back", "[json]") {
    Value v = Value::object();
    v.set("name", Value::string("quote \" backslash \\ newline \n tab \t bell \x07 \xC3\xA9"));
    v.set("int", Value::number(120));
    v.set("negative", Value::number(-3));
    v.set("fraction", Value::number(0.1));
    v.set("tiny", Value::number(1e-300));
    v.set("big", Value::number(123456789012.0));
    v.set("third", Value::number(1.0 / 3.0));
    v.set("flags", Value::array());
    v.set("empty", Value::object());
    Value& list = v.set("list", Value::array());
    list.push_back(Value::boolean(true));
    list.push_back(Value());
    list.push_back(Value::number(2.5));

    for (int indent : {0, 2, 4}) {
        std::string text = serialize(v, indent);
        Value back = parse(text);
        CHECK(serialize(back, 0) == serialize(v, 0));
        CHECK(back.find("fraction")->as_number() == 0.1);
        CHECK(back.find("tiny")->as_number() == 1e-300);
        CHECK(back.find("third")->as_number() == 1.0 / 3.0);
        CHECK(back.find("name")->as_string() == v.find("name")->as_string());
    }
    std::string compact = serialize(v, 0);
    CHECK(compact.find('\n') == std::string::npos);
    CHECK(compact.find("\"int\": 120,") != std::string::npos);  // integers without a fraction
    CHECK(compact.find("\"fraction\": 0.1,") != std::string::npos);
    CHECK(compact.find("\\u0007") != std::string::npos);
    CHECK(compact.find("\"flags\": [],") != std::string::npos);
    CHECK(serialize(v, 2).find("\n  \"int\": 120,\n") != std::string::npos);

    // set() replaces an existing member in place.
    v.set("int", Value::number(7));
    CHECK(v.members()[1].key == "int");
    CHECK(v.find("int")->as_number() == 7.0);

    // JSON has no infinities: they are written as null rather than as invalid text.
    Value inf = Value::array();
    inf.push_back(Value::number(std::numeric_limits<double>::infinity()));
    inf.push_back(Value::number(std::nan("")));
    CHECK(serialize(inf, 0) == "[null, null]");
}
