#include "expression.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <limits>

namespace gs {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}

Extremes::Extremes() : lo(sampleNames().size(), kNaN), hi(sampleNames().size(), kNaN) {}

void Extremes::include(const std::vector<double>& v) {
    for (std::size_t k = 0; k < v.size() && k < lo.size(); ++k) {
        if (std::isnan(v[k])) continue;
        if (std::isnan(lo[k]) || v[k] < lo[k]) lo[k] = v[k];
        if (std::isnan(hi[k]) || v[k] > hi[k]) hi[k] = v[k];
    }
}

struct Expression::Node {
    enum Kind { Number, Column, Max, Min, Abs, Neg, Not, Add, Sub, Mul, Div, Lt, Le, Gt, Ge, Eq, Ne, And, Or };
    Kind kind = Number;
    double value = 0;
    int column = -1;
    std::shared_ptr<const Node> a, b;
};

namespace {

using NodeP = std::shared_ptr<const Expression::Node>;
using N = Expression::Node;

class Parser {
public:
    Parser(const std::string& text, std::vector<int>& columns) : s_(text), columns_(columns) {}

    NodeP parseAll() {
        NodeP n = parseOr();
        skip();
        if (pos_ < s_.size()) fail(fmt::format("unexpected '{}'", s_.substr(pos_)));
        return n;
    }

private:
    [[noreturn]] void fail(const std::string& what) const {
        throw ExpressionError(fmt::format("{} (at character {} of \"{}\")", what, pos_ + 1, s_));
    }
    void skip() {
        while (pos_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[pos_]))) ++pos_;
    }
    bool eat(const std::string& tok) {
        skip();
        if (s_.compare(pos_, tok.size(), tok) != 0) return false;
        // A word operator must not be the start of a longer name (orders, android, ...).
        if (std::isalpha(static_cast<unsigned char>(tok[0])) && pos_ + tok.size() < s_.size() &&
            (std::isalnum(static_cast<unsigned char>(s_[pos_ + tok.size()])) || s_[pos_ + tok.size()] == '_'))
            return false;
        pos_ += tok.size();
        return true;
    }
    static NodeP make(N::Kind k, NodeP a = nullptr, NodeP b = nullptr) {
        auto n = std::make_shared<N>();
        n->kind = k;
        n->a = std::move(a);
        n->b = std::move(b);
        return n;
    }
    NodeP parseOr() {
        NodeP l = parseAnd();
        while (eat("or") || eat("||")) l = make(N::Or, l, parseAnd());
        return l;
    }
    NodeP parseAnd() {
        NodeP l = parseNot();
        while (eat("and") || eat("&&")) l = make(N::And, l, parseNot());
        return l;
    }
    NodeP parseNot() {
        if (eat("not") || (peek('!') && !peekAt(1, '=') && eat("!"))) return make(N::Not, parseNot());
        return parseCompare();
    }
    bool peek(char c) {
        skip();
        return pos_ < s_.size() && s_[pos_] == c;
    }
    bool peekAt(std::size_t off, char c) const { return pos_ + off < s_.size() && s_[pos_ + off] == c; }
    NodeP parseCompare() {
        NodeP l = parseSum();
        static const std::pair<const char*, N::Kind> ops[] = {{"<=", N::Le}, {">=", N::Ge}, {"==", N::Eq},
                                                              {"!=", N::Ne}, {"<", N::Lt},  {">", N::Gt}};
        for (const auto& [tok, kind] : ops)
            if (eat(tok)) {
                NodeP r = parseSum();
                skip();
                if (pos_ < s_.size() && (s_[pos_] == '<' || s_[pos_] == '>' || s_[pos_] == '='))
                    fail("comparisons do not chain: write a < b and b < c");
                return make(kind, l, r);
            }
        return l;
    }
    NodeP parseSum() {
        NodeP l = parseProduct();
        for (;;) {
            if (eat("+")) l = make(N::Add, l, parseProduct());
            else if (eat("-")) l = make(N::Sub, l, parseProduct());
            else return l;
        }
    }
    NodeP parseProduct() {
        NodeP l = parseUnary();
        for (;;) {
            if (eat("*")) l = make(N::Mul, l, parseUnary());
            else if (eat("/")) l = make(N::Div, l, parseUnary());
            else return l;
        }
    }
    NodeP parseUnary() {
        if (eat("-")) return make(N::Neg, parseUnary());
        if (eat("+")) return parseUnary();
        return parsePrimary();
    }
    int column(const std::string& name) {
        const auto& names = sampleNames();
        const auto it = std::find(names.begin(), names.end(), name);
        if (it == names.end()) {
            std::string list;
            for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
            fail(fmt::format("unknown quantity '{}'; the series columns are: {}", name, list));
        }
        const int k = static_cast<int>(it - names.begin());
        if (std::find(columns_.begin(), columns_.end(), k) == columns_.end()) columns_.push_back(k);
        return k;
    }
    NodeP parsePrimary() {
        skip();
        if (pos_ >= s_.size()) fail("expected a number, a quantity or '(' but the expression ends");
        const char c = s_[pos_];
        if (std::isdigit(static_cast<unsigned char>(c)) || c == '.') {
            const char* begin = s_.c_str() + pos_;
            char* end = nullptr;
            const double v = std::strtod(begin, &end);
            if (end == begin) fail("expected a number");
            pos_ += static_cast<std::size_t>(end - begin);
            auto n = std::make_shared<N>();
            n->kind = N::Number;
            n->value = v;
            return n;
        }
        if (c == '(') {
            ++pos_;
            NodeP n = parseOr();
            if (!eat(")")) fail("expected ')'");
            return n;
        }
        if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') {
            const std::size_t start = pos_;
            while (pos_ < s_.size() && (std::isalnum(static_cast<unsigned char>(s_[pos_])) || s_[pos_] == '_')) ++pos_;
            const std::string word = s_.substr(start, pos_ - start);
            if (eat("(")) {
                if (word == "abs") {
                    NodeP a = parseOr();
                    if (!eat(")")) fail("expected ')' after abs's argument");
                    return make(N::Abs, a);
                }
                if (word != "max" && word != "min")
                    fail(fmt::format("unknown function '{}' (there are max(NAME), min(NAME) and abs(x))", word));
                skip();
                const std::size_t s2 = pos_;
                while (pos_ < s_.size() && (std::isalnum(static_cast<unsigned char>(s_[pos_])) || s_[pos_] == '_'))
                    ++pos_;
                const std::string name = s_.substr(s2, pos_ - s2);
                if (name.empty()) fail(fmt::format("{}() takes the name of a series column, e.g. {}(sliding)", word, word));
                auto n = std::make_shared<N>();
                n->kind = word == "max" ? N::Max : N::Min;
                pos_ = s2;
                n->column = column(name);
                pos_ = s2 + name.size();
                if (!eat(")")) fail(fmt::format("expected ')' after {}({}", word, name));
                return n;
            }
            pos_ = start;
            auto n = std::make_shared<N>();
            n->kind = N::Column;
            n->column = column(word);
            pos_ = start + word.size();
            return n;
        }
        fail(fmt::format("unexpected '{}'", std::string(1, c)));
    }

    const std::string& s_;
    std::vector<int>& columns_;
    std::size_t pos_ = 0;
};

double eval(const N& n, const std::vector<double>& v, const Extremes& x) {
    auto at = [](const std::vector<double>& w, int k) { return k >= 0 && k < static_cast<int>(w.size()) ? w[k] : kNaN; };
    auto truth = [](double d) { return !std::isnan(d) && d != 0; };
    switch (n.kind) {
    case N::Number: return n.value;
    case N::Column: return at(v, n.column);
    case N::Max: return at(x.hi, n.column);
    case N::Min: return at(x.lo, n.column);
    case N::Abs: return std::abs(eval(*n.a, v, x));
    case N::Neg: return -eval(*n.a, v, x);
    case N::Not: return truth(eval(*n.a, v, x)) ? 0 : 1;
    case N::And: return truth(eval(*n.a, v, x)) && truth(eval(*n.b, v, x)) ? 1 : 0;
    case N::Or: return truth(eval(*n.a, v, x)) || truth(eval(*n.b, v, x)) ? 1 : 0;
    default: break;
    }
    const double a = eval(*n.a, v, x), b = eval(*n.b, v, x);
    switch (n.kind) {
    case N::Add: return a + b;
    case N::Sub: return a - b;
    case N::Mul: return a * b;
    case N::Div: return a / b;
    case N::Lt: return a < b ? 1 : 0; // NaN compares false
    case N::Le: return a <= b ? 1 : 0;
    case N::Gt: return a > b ? 1 : 0;
    case N::Ge: return a >= b ? 1 : 0;
    case N::Eq: return a == b ? 1 : 0;
    case N::Ne: return !std::isnan(a) && !std::isnan(b) && a != b ? 1 : 0;
    default: return kNaN;
    }
}

} // namespace

Expression Expression::parse(const std::string& text) {
    Expression e;
    e.text_ = text;
    if (text.find_first_not_of(" \t") == std::string::npos) throw ExpressionError("an expression is needed, e.g. f_over_f0 >= 1.7");
    Parser p(text, e.columns_);
    e.root_ = p.parseAll();
    std::vector<std::string> names;
    for (int k : e.columns_) names.push_back(sampleNames()[k]);
    e.needs_ = needsOfColumns(names);
    return e;
}

bool Expression::isCondition() const {
    switch (root_->kind) {
    case N::Lt: case N::Le: case N::Gt: case N::Ge: case N::Eq: case N::Ne: case N::And: case N::Or: case N::Not:
        return true;
    default: return false;
    }
}

double Expression::evaluate(const std::vector<double>& values, const Extremes& extremes) const {
    return eval(*root_, values, extremes);
}

} // namespace gs
