#pragma once
// The records of a CSV text as RFC 4180 defines them (a quoted field may hold
// commas, line breaks and doubled quotes), read by libcsv, each with the line
// of the file it starts on, for error messages.
#include <cstddef>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace sonar {

struct CsvRecord {
  std::size_t line = 0;             // 1-based line where the record starts
  // The first line, since the previous record (or the start of the text),
  // with nothing but blanks (space, tab, CR) outside any quoted field; 0 if
  // there was none. Blank lines hold no record.
  std::size_t blank_line_before = 0;
  std::vector<std::string> fields;  // quotes removed; unquoted fields without surrounding blanks
};

// Calls `on_record` for every record in order as it is read; nothing is kept,
// so texts of millions of rows cost one record's memory. Records end at LF; a
// CR before it counts as a blank, so CRLF files read the same. Throws
// InputError(path, "line N", ...) for a quote inside an unquoted field, text
// after a closing quote, or a quoted field that is never closed; exceptions
// from `on_record` pass through.
void read_csv_records(const std::string& path, std::string_view text,
                      const std::function<void(const CsvRecord&)>& on_record);

}  // namespace sonar
