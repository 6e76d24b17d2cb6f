// The strict CSV dialect of session streams (docs/session_format.md): a header row of column
// names, then rows of numbers separated by commas, each row ended by '\n'. No quoting, no spaces,
// no comments. Doubles are written in the shortest form that reads back to the same bits.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "recon/contract/session.h"

namespace forcecap {

// Appends the shortest decimal text that parses back to exactly v (nan, -nan, inf, -inf for the
// non-finite values) to out.
void append_double(std::string& out, double v);

// The shortest round-trip text of v, for data files and error messages alike.
std::string format_double(double v);

// Quotes a field for an error message: at most 40 characters, control and non-ASCII bytes as \xNN.
std::string quote_field(std::string_view field);

// Accumulates CSV text: the header row on construction, then rows field by field. The text is
// taken out with take() (by a recorder that writes it to disk) or read with text().
class CsvWriter {
 public:
  // Starts the text with the header row of the given column names.
  explicit CsvWriter(const std::vector<std::string>& columns);

  // Appends one double field.
  void add(double v);
  // Appends one integer field.
  void add_int(std::int64_t v);
  // Ends the current row. Aborts if the row does not have one field per column (a programming
  // error of the caller, not bad input).
  void end_row();

  // Number of columns of the header.
  std::size_t columns() const { return columns_; }
  // The text accumulated so far.
  const std::string& text() const { return text_; }
  // Returns the accumulated text (whole rows only) and clears it.
  std::string take();

 private:
  std::size_t columns_ = 0;
  std::size_t fields_in_row_ = 0;
  std::size_t complete_size_ = 0;  // text_ length up to the end of the last complete row
  std::string text_;
};

// Reads CSV text row by row against an expected header. Every error throws SessionError naming the
// file, the 1-based line (the header is line 1) and the reason. A last line that is not ended by
// '\n' and is short (too few fields, an empty last field, or a last field that is not a whole
// number) is taken as cut off by a killed writer: it is dropped and reported in warnings().
class CsvReader {
 public:
  // Checks the header row; the first column that differs is named in the error. The reader keeps a
  // view of text, which must outlive it.
  CsvReader(std::string_view text, std::string file, std::vector<std::string> columns);

  // Advances to the next data row and checks its field count. Returns false at the end.
  bool next();

  // 1-based line number of the current row.
  int line() const { return line_; }
  // Name of the file, as given.
  const std::string& file() const { return file_; }

  // Field `column` as a double; nan and inf are accepted.
  double number(std::size_t column) const;
  // Field `column` as a timestamp: a finite double.
  double time(std::size_t column) const;
  // Field `column` as an integer in lo..hi.
  std::int64_t integer(std::size_t column, std::int64_t lo, std::int64_t hi) const;

  // Throws SessionError at the current line.
  [[noreturn]] void fail(const std::string& reason) const;

  // Recoveries applied so far (a dropped truncated last line).
  const std::vector<SessionWarning>& warnings() const { return warnings_; }

 private:
  void split(std::string_view line);

  std::string_view text_;
  std::size_t pos_ = 0;  // start of the next unread line
  std::string file_;
  std::vector<std::string> columns_;
  std::vector<std::string_view> fields_;
  int line_ = 0;
  std::vector<SessionWarning> warnings_;
};

}  // namespace forcecap
