#include "cli/table.h"

#include <algorithm>
#include <iomanip>
#include <sstream>

namespace ats::cli {
namespace {

// Display width of UTF-8 text: count the bytes that start a code point.
std::size_t displayWidth(const std::string& text) {
  return static_cast<std::size_t>(std::count_if(text.begin(), text.end(), [](char c) {
    return (static_cast<unsigned char>(c) & 0xC0) != 0x80;
  }));
}

}  // namespace

void Table::row(std::vector<std::string> cells) {
  rows_.push_back(std::move(cells));
}

void Table::print(std::ostream& out) const {
  std::vector<std::size_t> widths;
  for (const auto& cells : rows_) {
    widths.resize(std::max(widths.size(), cells.size()), 0);
    for (std::size_t c = 0; c < cells.size(); ++c) {
      widths[c] = std::max(widths[c], displayWidth(cells[c]));
    }
  }
  for (const auto& cells : rows_) {
    for (std::size_t c = 0; c < cells.size(); ++c) {
      const std::string padding(widths[c] - displayWidth(cells[c]), ' ');
      out << (c == 0 ? "  " : "   ") << (c == 0 ? cells[c] + padding : padding + cells[c]);
    }
    out << "\n";
  }
}

std::string significant(double value, int digits) {
  std::ostringstream s;
  s << std::setprecision(digits) << value;
  return s.str();
}

}  // namespace ats::cli
