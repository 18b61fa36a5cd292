#include "trajectory/csv_records.h"

#include <csv.h>

#include <new>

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

// Collects libcsv's fields into one record, reused from record to record
// (its strings keep their capacity). libcsv's callbacks only store: the
// record is handed on once csv_parse has returned, so that nothing throws
// through libcsv's C frames.
struct Collector {
  CsvRecord record;
  std::size_t fields = 0;  // of record.fields in use
  bool open = false;       // a record has begun and not yet ended
  bool done = false;       // a record ended in the last call to csv_parse
};

void on_field(void* bytes, std::size_t size, void* data) {
  auto& c = *static_cast<Collector*>(data);
  const char* text = bytes ? static_cast<const char*>(bytes) : "";
  if (c.fields < c.record.fields.size())
    c.record.fields[c.fields].assign(text, size);
  else
    c.record.fields.emplace_back(text, size);
  ++c.fields;
}

void on_record(int /*terminator*/, void* data) {
  auto& c = *static_cast<Collector*>(data);
  c.record.fields.resize(c.fields);
  c.fields = 0;
  c.open = false;
  c.done = true;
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

void read_csv_records(const std::string& path, std::string_view text,
                      const std::function<void(const CsvRecord&)>& on_record_read) {
  Collector c;
  Parser parser;
  std::size_t line = 0, blank_before = 0;
  const auto deliver = [&] {
    if (!c.done) return;
    c.done = false;
    c.record.blank_line_before = blank_before;
    blank_before = 0;
    on_record_read(c.record);
  };
  while (!text.empty()) {
    const std::size_t nl = text.find('\n');
    const std::string_view chunk = text.substr(0, nl == std::string_view::npos ? nl : nl + 1);
    text.remove_prefix(chunk.size());
    ++line;
    if (!c.open && blank(chunk)) {
      if (blank_before == 0) blank_before = line;
      continue;
    }
    if (!c.open) c.record.line = line, c.open = true;
    const std::size_t done = csv_parse(parser.get(), chunk.data(), chunk.size(), on_field, on_record, &c);
    if (done != chunk.size()) {
      if (csv_error(parser.get()) != CSV_EPARSE) throw std::bad_alloc();
      throw InputError(path, "line " + std::to_string(line),
                       "malformed quoting at character " + std::to_string(done + 1) +
                           ": a quote inside an unquoted field, or text after a closing quote");
    }
    deliver();
  }
  if (csv_fini(parser.get(), on_field, on_record, &c) != 0)
    throw InputError(path, "line " + std::to_string(c.record.line),
                     "a quoted field that starts on this line is never closed");
  deliver();
}

}  // namespace sonar
