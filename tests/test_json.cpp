// The JSON reader of job files (host/common/json_reader.h, nlohmann-json's SAX interface): the
// line and column of every value and key, errors at the right place, duplicate keys refused,
// the strictness that keeps typos from passing, and output that reads back.
#include <catch2/catch.hpp>
#include <string>

#include "common/json_reader.h"

using clr::json::Document;
using clr::json::Json;
using clr::json::parse_with_positions;
using clr::json::ParseError;

namespace {

// The "LINE:COLUMN: problem" message of a text that must not parse.
std::string parse_error(const std::string& text) {
    try {
        parse_with_positions(text);
    } catch (const ParseError& e) {
        return e.what();
    }
    return "(parsed)";
}

// The line and column of the first occurrence of `needle` in `text`, counted independently of
// the reader: lines from 1, columns in UTF-8 characters from 1.
std::string where_is(const std::string& text, const std::string& needle) {
    const size_t at = text.find(needle);
    REQUIRE(at != std::string::npos);
    int line = 1, column = 1;
    for (size_t i = 0; i < at; ++i) {
        if (text[i] == '\n') {
            ++line;
            column = 1;
        } else if ((static_cast<unsigned char>(text[i]) & 0xC0) != 0x80) {
            ++column;
        }
    }
    return std::to_string(line) + ":" + std::to_string(column);
}

std::string text_of(clr::json::Position p) {
    return std::to_string(p.line) + ":" + std::to_string(p.column);
}

}  // namespace

TEST_CASE("json: every value type, nested, with members in file order", "[json]") {
    const Document d = parse_with_positions(
        R"({"b": true, "a": [1, -2.5, 3e2, "x", null, {}], "c": {"d": false}, "e": []})");
    const Json& v = d.root;
    REQUIRE(v.is_object());
    REQUIRE(v.size() == 4);
    CHECK(v.begin().key() == "b");  // file order, not sorted
    CHECK(std::next(v.begin()).key() == "a");
    CHECK(v.at("b").get<bool>());
    const Json& a = v.at("a");
    REQUIRE(a.size() == 6);
    CHECK(a[0].get<double>() == 1.0);
    CHECK(a[1].get<double>() == -2.5);
    CHECK(a[2].get<double>() == 300.0);
    CHECK(a[3].get<std::string>() == "x");
    CHECK(a[4].is_null());
    CHECK(a[5].is_object());
    CHECK(v.at("c").at("d").get<bool>() == false);
    CHECK(v.at("e").empty());
    CHECK(parse_with_positions("  42  ").root.get<double>() == 42.0);
}

TEST_CASE("json: values and keys remember their line and column", "[json]") {
    const std::string text =
        "{\n  \"width\": 32,\n  \"list\": [\n    7, \"\xC3\xA9\xC3\xA9\", 8.5e1\n  ],\n"
        "  \"n\": {\"a/b\": true, \"t~\": null}, \"s\": \"x\"  , \"z\": -1\n}";
    const Document d = parse_with_positions(text);
    CHECK(text_of(d.value_position("")) == "1:1");
    CHECK(text_of(d.key_position("/width")) == where_is(text, "\"width\""));
    CHECK(text_of(d.value_position("/width")) == where_is(text, "32"));
    CHECK(text_of(d.value_position("/list")) == where_is(text, "["));
    CHECK(text_of(d.value_position("/list/0")) == where_is(text, "7"));
    CHECK(text_of(d.value_position("/list/1")) == where_is(text, "\"\xC3\xA9"));
    // After a two-character string of four bytes, columns still count characters.
    CHECK(text_of(d.value_position("/list/2")) == where_is(text, "8.5e1"));
    CHECK(d.value_position("/list/2").column == 14);
    CHECK(text_of(d.value_position("/n")) == where_is(text, "{\"a/b\""));
    CHECK(text_of(d.key_position("/n/a~1b")) == where_is(text, "\"a/b\""));
    CHECK(text_of(d.value_position("/n/a~1b")) == where_is(text, "true"));
    CHECK(text_of(d.value_position("/n/t~0")) == where_is(text, "null"));
    CHECK(text_of(d.value_position("/s")) == where_is(text, "\"x\""));
    CHECK(text_of(d.value_position("/z")) == where_is(text, "-1"));
    CHECK(d.value_position("/missing").line == 0);
    CHECK(clr::json::child_pointer("/a", "b/c~") == "/a/b~1c~0");
    CHECK(clr::json::child_pointer("", 3) == "/3");
}

TEST_CASE("json: duplicate keys are refused where the second one stands", "[json]") {
    const std::string text = "{\"a\": 1,\n \"b\": {\"a\": 2, \"c\": 3},\n  \"a\": 2}";
    CHECK(parse_error(text) == where_is(text, "\"a\": 2}") + ": duplicate key 'a' (first at 1:2)");
    // The same name in different objects is fine.
    CHECK_NOTHROW(parse_with_positions("{\"a\": {\"a\": 1}, \"b\": [{\"a\": 1}, {\"a\": 2}]}"));
}

TEST_CASE("json: syntax errors name the line and column where the text goes wrong", "[json]") {
    const std::string trailing = "{\n  \"renders\": [\n    {\"scene\": \"x\",}\n  ]\n}";
    const std::string error = parse_error(trailing);
    CHECK(error.rfind(where_is(trailing, "}\n  ]") + ": ", 0) == 0);
    CHECK_THAT(error, Catch::Contains("'}'"));
    CHECK(parse_error("{\"renders\": [").rfind("1:14: ", 0) == 0);
    CHECK_THAT(parse_error("{\"renders\": ["), Catch::Contains("end of input"));
    CHECK(parse_error("").rfind("1:1: ", 0) == 0);
    CHECK(parse_error("   \n  ").rfind("2:3: ", 0) == 0);
    CHECK(parse_error("[1, 2,]").rfind("1:7: ", 0) == 0);
    CHECK(parse_error("{a: 1}").rfind("1:2: ", 0) == 0);
    CHECK(parse_error("{} {}").rfind("1:4: ", 0) == 0);
    CHECK(parse_error("[1] // comment").rfind("1:5: ", 0) == 0);
    CHECK(parse_error("NaN").rfind("1:1: ", 0) == 0);
    CHECK(parse_error("[1,\n\n    \x01]").rfind("3:5: ", 0) == 0);
    CHECK(parse_error("[1e999]") == "1:2: number overflow parsing '1e999'");
    CHECK(parse_error("[\"\xFF\"]").rfind("1:", 0) == 0);  // not UTF-8
    // The position also as numbers, without the prefix nlohmann puts on its messages.
    try {
        parse_with_positions("[1,\n  x]");
        FAIL("parsed");
    } catch (const ParseError& e) {
        CHECK(e.where.line == 2);
        CHECK(e.where.column == 3);
        CHECK(e.problem.find("json.exception") == std::string::npos);
        CHECK(std::string(e.what()) == "2:3: " + e.problem);
    }
}

TEST_CASE("json: a byte order mark is skipped and nesting is bounded", "[json]") {
    const Document d = parse_with_positions("\xEF\xBB\xBF{\"a\": 1}");
    CHECK(d.root.at("a").get<double>() == 1.0);
    CHECK(text_of(d.value_position("/a")) == "1:8");  // the mark is three bytes of one character
    std::string deep_ok(200, '['), deep_bad(size_t(clr::json::kMaxDepth) + 44, '[');
    deep_ok += std::string(200, ']');
    CHECK_NOTHROW(parse_with_positions(deep_ok));
    CHECK(parse_error(deep_bad) == "1:" + std::to_string(clr::json::kMaxDepth + 1) +
                                       ": nesting deeper than " + std::to_string(clr::json::kMaxDepth) +
                                       " levels");
}

TEST_CASE("json: output escapes control characters and keeps UTF-8, and reads back", "[json]") {
    Json v = Json::object();
    const std::string name = "quote \" backslash \\ newline \n tab \t bell \x07 \xC3\xA9 \xE2\x82\xAC";
    v["name"] = name;
    v["int"] = 120;
    v["fraction"] = 0.1;
    v["third"] = 1.0 / 3.0;
    v["list"] = Json::array({true, nullptr, 2.5});
    for (int indent : {-1, 2}) {
        const std::string text = clr::json::dump(v, indent);
        const Json back = parse_with_positions(text).root;
        CHECK(back == v);
        CHECK(back.at("name").get<std::string>() == name);
        CHECK(back.at("third").get<double>() == 1.0 / 3.0);
        CHECK(text.find("\\u0007") != std::string::npos);
        CHECK(text.find("\\t") != std::string::npos);
        CHECK(text.find("\xC3\xA9") != std::string::npos);  // not \u00e9
    }
    CHECK(clr::json::dump(v, -1).find('\n') == std::string::npos);
    CHECK(clr::json::dump(v, 2).find("\n  \"int\": 120,\n") != std::string::npos);
    // Bytes that are not UTF-8 (a Latin-1 file name) do not stop the output.
    Json latin1 = Json::object();
    latin1["path"] = std::string("caf\xE9.gltf");
    const Json back = parse_with_positions(clr::json::dump(latin1)).root;
    CHECK(back.at("path").get<std::string>() == "caf\xEF\xBF\xBD.gltf");
}
