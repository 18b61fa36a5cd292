#include "trajectory/csv_records.h"

#include <csv.h>

#include <new>
#include <utility>

#include "common/error.h"

namespace sonar {

namespace {

int is_blank(unsigned char c) { return c == ' ' || c == '\t' || c == '\r'; }
int is_record_end(unsigned char c) { return c == '\n'; }

bool blank(std::string_view line) {
  for (const char c : line)
    if (!is_blank(static_cast<unsigned char>(c)) && c != '\n') return false;
  return true;
}

// Collects libcsv's fields and records. The text is fed a line at a time, so
// that each record knows the line it started on.
struct Collector {
  CsvText* out = nullptr;
  std::size_t line = 0;   // the line being fed
  std::size_t start = 0;  // where the open record started
  bool open = false;      // a record has begun and not yet ended
  CsvRecord current;
};

void on_field(void* bytes, std::size_t size, void* data) {
  auto& c = *static_cast<Collector*>(data);
  c.current.fields.emplace_back(bytes ? static_cast<const char*>(bytes) : "", size);
}

void on_record(int /*terminator*/, void* data) {
  auto& c = *static_cast<Collector*>(data);
  c.current.line = c.start;
  c.out->records.push_back(std::move(c.current));
  c.current = CsvRecord{};
  c.open = false;
}

class Parser {
 public:
  Parser() {
    if (csv_init(&p_, CSV_STRICT | CSV_STRICT_FINI) != 0) throw std::bad_alloc();
    csv_set_space_func(&p_, is_blank);
    csv_set_term_func(&p_, is_record_end);
  }
  ~Parser() { csv_free(&p_); }
  Parser(const Parser&) = delete;
  Parser& operator=(const Parser&) = delete;
  csv_parser* get() { return &p_; }

 private:
  csv_parser p_{};
};

}  // namespace

CsvText read_csv_records(const std::string& path, std::string_view text) {
  CsvText out;
  Collector c;
  c.out = &out;
  Parser parser;
  while (!text.empty()) {
    const std::size_t nl = text.find('\n');
    const std::string_view line = text.substr(0, nl == std::string_view::npos ? nl : nl + 1);
    text.remove_prefix(line.size());
    ++c.line;
    if (!c.open && blank(line)) {
      out.blank_lines.push_back(c.line);
      continue;
    }
    if (!c.open) c.start = c.line, c.open = true;
    const std::size_t done = csv_parse(parser.get(), line.data(), line.size(), on_field, on_record, &c);
    if (done != line.size()) {
      if (csv_error(parser.get()) != CSV_EPARSE) throw std::bad_alloc();
      throw InputError(path, "line " + std::to_string(c.line),
                       "malformed quoting at character " + std::to_string(done + 1) +
                           ": a quote inside an unquoted field, or text after a closing quote");
    }
  }
  if (csv_fini(parser.get(), on_field, on_record, &c) != 0)
    throw InputError(path, "line " + std::to_string(c.start), "a quoted field that starts on this line is never closed");
  return out;
}

}  // namespace sonar
