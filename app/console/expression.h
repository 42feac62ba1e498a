// The expressions of `until` and `get`: series columns (sampleNames()), numbers, + - * /,
// comparisons (< <= > >= == !=), and/or/not, parentheses, abs(x), and max(NAME) / min(NAME),
// the largest / smallest value of a column over the run so far. A comparison is 1 or 0; one
// with a NaN side is 0 (false).
#pragma once

#include "engine/observables.h"

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace gs {

class ExpressionError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// Running extremes of every column (positions of sampleNames()), NaN where none was seen.
struct Extremes {
    std::vector<double> lo, hi;
    Extremes();
    void include(const std::vector<double>& values); // NaN entries are skipped
};

class Expression {
public:
    struct Node;
    // Throws ExpressionError naming the position and what was expected (an unknown column
    // lists the columns there are).
    static Expression parse(const std::string& text);

    // What a row must measure to evaluate it, and which columns it reads (plain or in max/min).
    Needs needs() const { return needs_; }
    const std::vector<int>& columns() const { return columns_; }
    bool isCondition() const; // its outermost operation is a comparison or and/or/not
    const std::string& text() const { return text_; }

    // values: sampleValues() of a row; extremes: over the run so far.
    double evaluate(const std::vector<double>& values, const Extremes& extremes) const;

private:
    std::shared_ptr<const Node> root_;
    std::string text_;
    Needs needs_ = 0;
    std::vector<int> columns_;
};

} // namespace gs
