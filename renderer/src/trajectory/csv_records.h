#pragma once
// The records of a CSV text as RFC 4180 defines them (a quoted field may hold
// commas, line breaks and doubled quotes), read by libcsv, each with the line
// of the file it starts on, for error messages.
#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace sonar {

struct CsvRecord {
  std::size_t line = 0;             // 1-based line where the record starts
  std::vector<std::string> fields;  // quotes removed; unquoted fields without surrounding blanks
};

struct CsvText {
  std::vector<CsvRecord> records;
  // Lines with nothing but blanks (space, tab, CR) outside any quoted field:
  // they hold no record.
  std::vector<std::size_t> blank_lines;
};

// Records end at LF; a CR before it counts as a blank, so CRLF files read the
// same. Throws InputError(path, "line N", ...) for a quote inside an unquoted
// field, text after a closing quote, or a quoted field that is never closed.
CsvText read_csv_records(const std::string& path, std::string_view text);

}  // namespace sonar
