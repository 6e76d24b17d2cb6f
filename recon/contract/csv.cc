#include "recon/contract/csv.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <system_error>
#include <utility>

namespace forcecap {

void append_double(std::string& out, double v) {
  // to_chars without a precision gives the shortest text that reads back to the same value
  char buf[64];
  const auto result = std::to_chars(buf, buf + sizeof(buf), v);
  out.append(buf, result.ptr);
}

std::string format_double(double v) {
  std::string s;
  append_double(s, v);
  return s;
}

std::string quote_field(std::string_view field) {
  constexpr std::size_t kMaxShown = 40;
  std::string out = "'";
  const std::size_t shown = field.size() < kMaxShown ? field.size() : kMaxShown;
  for (std::size_t i = 0; i < shown; ++i) {
    const unsigned char c = static_cast<unsigned char>(field[i]);
    if (c < 0x20 || c >= 0x7f || c == '\'' || c == '\\') {
      char hex[8];
      std::snprintf(hex, sizeof(hex), "\\x%02X", c);
      out += hex;
    } else {
      out += static_cast<char>(c);
    }
  }
  out += "'";
  if (field.size() > kMaxShown) out += "...";
  return out;
}

CsvWriter::CsvWriter(const std::vector<std::string>& columns) : columns_(columns.size()) {
  for (std::size_t i = 0; i < columns.size(); ++i) {
    if (i > 0) text_ += ',';
    text_ += columns[i];
  }
  text_ += '\n';
  complete_size_ = text_.size();
}

void CsvWriter::add(double v) {
  if (fields_in_row_ > 0) text_ += ',';
  append_double(text_, v);
  ++fields_in_row_;
}

void CsvWriter::add_int(std::int64_t v) {
  if (fields_in_row_ > 0) text_ += ',';
  char buf[32];
  const auto result = std::to_chars(buf, buf + sizeof(buf), v);
  text_.append(buf, result.ptr);
  ++fields_in_row_;
}

void CsvWriter::end_row() {
  // a wrong field count is a bug in the caller: abort rather than write an unreadable file
  if (fields_in_row_ != columns_) {
    std::fprintf(stderr, "CsvWriter: row has %zu fields, header has %zu columns\n", fields_in_row_,
                 columns_);
    std::abort();
  }
  text_ += '\n';
  fields_in_row_ = 0;
  complete_size_ = text_.size();
}

std::string CsvWriter::take() {
  std::string rows = text_.substr(0, complete_size_);
  text_.erase(0, complete_size_);
  complete_size_ = 0;
  return rows;
}

namespace {

// The text of one line starting at pos (without '\n' and a trailing '\r'), whether it was ended by
// '\n', and the position after it.
struct Line {
  std::string_view text;
  bool terminated = false;
  std::size_t next = 0;
};

Line read_line(std::string_view text, std::size_t pos) {
  Line line;
  const std::size_t nl = text.find('\n', pos);
  line.terminated = nl != std::string_view::npos;
  const std::size_t end = line.terminated ? nl : text.size();
  line.text = text.substr(pos, end - pos);
  line.next = line.terminated ? nl + 1 : text.size();
  if (!line.text.empty() && line.text.back() == '\r') line.text.remove_suffix(1);
  return line;
}

// Whether the field is a whole double (from_chars consumes all of it without error).
bool parses_as_double(std::string_view field) {
  double v = 0;
  const auto result = std::from_chars(field.data(), field.data() + field.size(), v);
  return !field.empty() && result.ec == std::errc() && result.ptr == field.data() + field.size();
}

}  // namespace

CsvReader::CsvReader(std::string_view text, std::string file, std::vector<std::string> columns)
    : text_(text), file_(std::move(file)), columns_(std::move(columns)) {
  // the header row must name exactly the expected columns, in order
  line_ = 1;
  std::string expected;
  for (std::size_t i = 0; i < columns_.size(); ++i) expected += (i ? "," : "") + columns_[i];
  if (text_.empty()) fail("empty file: expected the header row '" + expected + "'");
  const Line header = read_line(text_, 0);
  pos_ = header.next;
  split(header.text);
  for (std::size_t i = 0; i < columns_.size(); ++i) {
    const std::string col = std::to_string(i + 1);
    if (i >= fields_.size()) {
      fail("header: missing column " + col + " '" + columns_[i] + "'");
    }
    if (fields_[i] != columns_[i]) {
      fail("header: column " + col + " is " + quote_field(fields_[i]) + ", expected '" +
           columns_[i] + "'");
    }
  }
  if (fields_.size() > columns_.size()) {
    fail("header: unexpected extra column " + std::to_string(columns_.size() + 1) + " " +
         quote_field(fields_[columns_.size()]));
  }
}

void CsvReader::split(std::string_view line) {
  fields_.clear();
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    if (comma == std::string_view::npos) {
      fields_.push_back(line.substr(start));
      return;
    }
    fields_.push_back(line.substr(start, comma - start));
    start = comma + 1;
  }
}

bool CsvReader::next() {
  if (pos_ >= text_.size()) return false;
  ++line_;
  const Line line = read_line(text_, pos_);
  pos_ = line.next;
  split(line.text);

  // an unterminated short last line is what a killed writer leaves: drop it and say so
  if (!line.terminated) {
    const bool too_few = fields_.size() < columns_.size();
    const bool cut_field = fields_.size() == columns_.size() && !parses_as_double(fields_.back());
    if (too_few || cut_field) {
      warnings_.push_back({file_, line_,
                           "truncated last line dropped (no final newline, " +
                               std::to_string(fields_.size()) + " of " +
                               std::to_string(columns_.size()) + " fields" +
                               (cut_field ? ", last field cut off" : "") + ")"});
      return false;
    }
  }

  if (line.text.empty()) fail("empty line");
  if (fields_.size() != columns_.size()) {
    fail("expected " + std::to_string(columns_.size()) + " fields, found " +
         std::to_string(fields_.size()));
  }
  return true;
}

double CsvReader::number(std::size_t column) const {
  const std::string_view field = fields_[column];
  if (field.empty()) fail("column '" + columns_[column] + "': empty field");
  double v = 0;
  const auto result = std::from_chars(field.data(), field.data() + field.size(), v);
  if (result.ec == std::errc::result_out_of_range) {
    fail("column '" + columns_[column] + "': number out of range " + quote_field(field));
  }
  if (result.ec != std::errc() || result.ptr != field.data() + field.size()) {
    fail("column '" + columns_[column] + "': not a number: " + quote_field(field));
  }
  return v;
}

double CsvReader::time(std::size_t column) const {
  const double t = number(column);
  if (!std::isfinite(t)) {
    fail("column '" + columns_[column] + "': timestamp is not finite: " +
         quote_field(fields_[column]));
  }
  return t;
}

std::int64_t CsvReader::integer(std::size_t column, std::int64_t lo, std::int64_t hi) const {
  const std::string_view field = fields_[column];
  std::int64_t v = 0;
  const auto result = std::from_chars(field.data(), field.data() + field.size(), v);
  const bool whole = !field.empty() && result.ec == std::errc() &&
                     result.ptr == field.data() + field.size();
  if (!whole || v < lo || v > hi) {
    fail("column '" + columns_[column] + "': expected an integer in " + std::to_string(lo) + ".." +
         std::to_string(hi) + ", found " + quote_field(field));
  }
  return v;
}

void CsvReader::fail(const std::string& reason) const { throw SessionError(file_, line_, reason); }

}  // namespace forcecap
