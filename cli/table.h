#pragma once

#include <ostream>
#include <string>
#include <vector>

namespace ats::cli {

/// A plain-text table for terminals: columns padded to their widest cell, the first left-aligned,
/// the others right-aligned (numbers).
class Table {
 public:
  void row(std::vector<std::string> cells);
  void print(std::ostream& out) const;

 private:
  std::vector<std::vector<std::string>> rows_;
};

/// `value` with `digits` significant digits, e.g. fixed(7.0412, 3) == "7.04".
std::string significant(double value, int digits);

}  // namespace ats::cli
