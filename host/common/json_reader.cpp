// json_reader.cpp: a SAX handler that builds the value, records positions and refuses duplicate
// keys, fed through an iterator that counts the bytes the parser has read.
#include "common/json_reader.h"

#include <cmath>
#include <cstddef>
#include <iterator>
#include <vector>

namespace clr::json {

namespace {

// A const char* that tells how far the parser has read; nlohmann reads its input forwards only.
class CountingIterator {
  public:
    using iterator_category = std::forward_iterator_tag;
    using value_type = char;
    using difference_type = std::ptrdiff_t;
    using pointer = const char*;
    using reference = const char&;

    CountingIterator(const char* p, const char* base, size_t* consumed)
        : p_(p), base_(base), consumed_(consumed) {}
    reference operator*() const { return *p_; }
    CountingIterator& operator++() {
        ++p_;
        *consumed_ = size_t(p_ - base_);
        return *this;
    }
    CountingIterator operator++(int) {
        CountingIterator before = *this;
        ++*this;
        return before;
    }
    bool operator==(const CountingIterator& other) const { return p_ == other.p_; }
    bool operator!=(const CountingIterator& other) const { return p_ != other.p_; }

  private:
    const char* p_;
    const char* base_;
    size_t* consumed_;
};

Position position_of(const std::string& text, size_t offset) {
    Position p{1, 1};
    for (size_t i = 0; i < offset && i < text.size(); ++i) {
        const unsigned char c = static_cast<unsigned char>(text[i]);
        if (c == '\n') {
            ++p.line;
            p.column = 1;
        } else if ((c & 0xC0) != 0x80) {  // a UTF-8 continuation byte is not a new character
            ++p.column;
        }
    }
    return p;
}

std::string position_text(Position p) {
    return std::to_string(p.line) + ":" + std::to_string(p.column);
}

class PositionedBuilder : public nlohmann::json_sax<Json> {
  public:
    PositionedBuilder(const std::string& text, const size_t* consumed, Document* document)
        : text_(text), consumed_(consumed), document_(document) {
        if (text.compare(0, 3, "\xEF\xBB\xBF") == 0) scanned_ = 3;
    }

    bool null() override { return value(nullptr); }
    bool boolean(bool b) override { return value(b); }
    bool number_integer(number_integer_t n) override { return value(n); }
    bool number_unsigned(number_unsigned_t n) override { return value(n); }
    bool number_float(number_float_t n, const string_t& raw) override {
        if (!std::isfinite(n)) return fail(token_start(), "number '" + raw + "' is out of range");
        return value(n);
    }
    bool string(string_t& s) override { return value(std::move(s)); }
    bool binary(binary_t&) override { return fail(token_start(), "binary values are not JSON"); }

    bool start_object(std::size_t) override { return open(Json::object()); }
    bool end_object() override { return close(); }
    bool start_array(std::size_t) override { return open(Json::array()); }
    bool end_array() override { return close(); }

    bool key(string_t& k) override {
        const size_t start = token_start();
        Frame& frame = stack_.back();
        const std::string pointer = child_pointer(frame.pointer, k);
        if (frame.value->contains(k)) {
            return fail(start, "duplicate key '" + k + "' (first at " +
                                   position_text(document_->key_positions[pointer]) + ")");
        }
        document_->key_positions[pointer] = position_of(text_, start);
        frame.key = k;
        return true;
    }

    bool parse_error(std::size_t, const std::string&, const nlohmann::detail::exception& e) override {
        // "[json.exception.parse_error.101] parse error at line 1, column 2: syntax error ...":
        // the problem is kept, placed at the start of the token that is wrong.
        std::string problem = e.what();
        if (problem.rfind("[json.exception.", 0) == 0) problem = problem.substr(problem.find("] ") + 2);
        if (problem.rfind("parse error at line ", 0) == 0) problem = problem.substr(problem.find(": ") + 2);
        return fail(token_start(), problem);
    }

    // The error that stopped the parse, if any.
    bool failed = false;
    Position error_at;
    std::string error;

  private:
    struct Frame {
        Json* value;
        std::string pointer;
        std::string key;  // the member being read, in an object
    };

    // Where the token just read began: the first byte after the previous token that is not
    // whitespace or a separator (the parser may have read one byte past a number).
    size_t token_start() {
        size_t i = scanned_;
        while (i < text_.size() && (text_[i] == ' ' || text_[i] == '\t' || text_[i] == '\n' ||
                                    text_[i] == '\r' || text_[i] == ',' || text_[i] == ':'))
            ++i;
        scanned_ = *consumed_;
        return i;
    }

    // Places a new value where the parser is: the root, the current member or the next item.
    Json* place(Json v, size_t start, std::string* pointer) {
        Json* slot = nullptr;
        if (stack_.empty()) {
            document_->root = std::move(v);
            slot = &document_->root;
            *pointer = "";
        } else {
            Frame& frame = stack_.back();
            if (frame.value->is_object()) {
                *pointer = child_pointer(frame.pointer, frame.key);
                slot = &((*frame.value)[frame.key] = std::move(v));
            } else {
                *pointer = child_pointer(frame.pointer, frame.value->size());
                frame.value->push_back(std::move(v));
                slot = &frame.value->back();
            }
        }
        document_->value_positions[*pointer] = position_of(text_, start);
        return slot;
    }

    bool value(Json v) {
        std::string pointer;
        place(std::move(v), token_start(), &pointer);
        return true;
    }

    bool open(Json container) {
        const size_t start = token_start();
        if (int(stack_.size()) >= kMaxDepth)
            return fail(start, "nesting deeper than " + std::to_string(kMaxDepth) + " levels");
        std::string pointer;
        Json* slot = place(std::move(container), start, &pointer);
        stack_.push_back({slot, pointer, ""});
        return true;
    }

    bool close() {
        token_start();
        stack_.pop_back();
        return true;
    }

    bool fail(size_t offset, const std::string& problem) {
        failed = true;
        error_at = position_of(text_, offset);
        error = problem;
        return false;
    }

    const std::string& text_;
    const size_t* consumed_;
    Document* document_;
    std::vector<Frame> stack_;
    size_t scanned_ = 0;  // bytes before the next token
};

Position find_position(const std::map<std::string, Position>& positions, const std::string& pointer) {
    auto found = positions.find(pointer);
    return found == positions.end() ? Position{} : found->second;
}

}  // namespace

ParseError::ParseError(Position at, const std::string& problem_text)
    : Error(position_text(at) + ": " + problem_text), where(at), problem(problem_text) {}

Position Document::value_position(const std::string& pointer) const {
    return find_position(value_positions, pointer);
}

Position Document::key_position(const std::string& pointer) const {
    return find_position(key_positions, pointer);
}

Document parse_with_positions(const std::string& text) {
    Document document;
    size_t consumed = 0;
    PositionedBuilder builder(text, &consumed, &document);
    const char* begin = text.data();
    Json::sax_parse(CountingIterator(begin, begin, &consumed),
                    CountingIterator(begin + text.size(), begin, &consumed), &builder);
    if (builder.failed) throw ParseError(builder.error_at, builder.error);
    return document;
}

std::string child_pointer(const std::string& pointer, const std::string& key) {
    std::string escaped;
    for (char c : key)
        escaped += c == '~' ? std::string("~0") : c == '/' ? std::string("~1") : std::string(1, c);
    return pointer + "/" + escaped;
}

std::string child_pointer(const std::string& pointer, size_t index) {
    return pointer + "/" + std::to_string(index);
}

const char* describe(const Json& value) {
    switch (value.type()) {
        case Json::value_t::null:
            return "null";
        case Json::value_t::boolean:
            return "a boolean";
        case Json::value_t::number_integer:
        case Json::value_t::number_unsigned:
        case Json::value_t::number_float:
            return "a number";
        case Json::value_t::string:
            return "a string";
        case Json::value_t::array:
            return "an array";
        case Json::value_t::object:
            return "an object";
        default:
            return "a value JSON does not have";
    }
}

std::string dump(const Json& value, int indent) {
    return value.dump(indent, ' ', false, Json::error_handler_t::replace);
}

double round_ms(double ms) {
    return std::round(ms * 1000.0) / 1000.0;
}

}  // namespace clr::json
