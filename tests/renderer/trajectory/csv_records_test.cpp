#include "trajectory/csv_records.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "common/error.h"

namespace sonar {
namespace {

using Fields = std::vector<std::string>;

// Every record of `text`, copied as it is delivered.
std::vector<CsvRecord> records_of(const std::string& text) {
  std::vector<CsvRecord> out;
  read_csv_records("t.csv", text, [&](const CsvRecord& r) { out.push_back(r); });
  return out;
}

InputError records_error(const std::string& text) {
  try {
    records_of(text);
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "t.csv");
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
    return e;
  }
  ADD_FAILURE() << "no InputError for " << text;
  return InputError("", "", "");
}

TEST(CsvRecords, QuotedFieldsHoldCommasQuotesAndLineBreaks) {
  const auto r = records_of("a,\"b,c\",\"say \"\"hi\"\"\"\n"
                            "\"two\nlines\",x\r\n"
                            "last");
  ASSERT_EQ(r.size(), 3u);
  EXPECT_EQ(r[0].fields, (Fields{"a", "b,c", "say \"hi\""}));
  EXPECT_EQ(r[1].fields, (Fields{"two\nlines", "x"}));
  EXPECT_EQ(r[2].fields, (Fields{"last"}));
  // Each record is located on the line it starts on: the second spans lines 2-3.
  EXPECT_EQ(r[0].line, 1u);
  EXPECT_EQ(r[1].line, 2u);
  EXPECT_EQ(r[2].line, 4u);
  for (const CsvRecord& x : r) EXPECT_EQ(x.blank_line_before, 0u);
}

TEST(CsvRecords, BlanksAroundUnquotedFieldsGoQuotedOnesStay) {
  const auto r = records_of(" a ,\t\" b \" , c \r\n");
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].fields, (Fields{"a", " b ", "c"}));
}

TEST(CsvRecords, BlankLinesAreReportedWithTheNextRecordNotAsRecords) {
  const auto r = records_of("\na\n \t\r\n\n\"q\n\nq\"\nz\n\n");
  ASSERT_EQ(r.size(), 3u);
  EXPECT_EQ(r[0].line, 2u);
  EXPECT_EQ(r[0].blank_line_before, 1u);
  EXPECT_EQ(r[1].fields, (Fields{"q\n\nq"}));  // the blank line inside quotes is data
  EXPECT_EQ(r[1].line, 5u);
  EXPECT_EQ(r[1].blank_line_before, 3u);       // the first of lines 3-4
  EXPECT_EQ(r[2].blank_line_before, 0u);
  EXPECT_EQ(r[2].line, 8u);                    // the trailing blank line 9 is reported with no record
}

TEST(CsvRecords, FieldCountsMayChangeFromRecordToRecord) {
  // The record handed on is reused; its fields are exactly each record's.
  const auto r = records_of("a,b,c,d\ne\n,,\nlonger than fifteen characters,x\n");
  ASSERT_EQ(r.size(), 4u);
  EXPECT_EQ(r[0].fields, (Fields{"a", "b", "c", "d"}));
  EXPECT_EQ(r[1].fields, (Fields{"e"}));
  EXPECT_EQ(r[2].fields, (Fields{"", "", ""}));
  EXPECT_EQ(r[3].fields, (Fields{"longer than fifteen characters", "x"}));
  EXPECT_TRUE(records_of("").empty());
}

TEST(CsvRecords, QuoteInsideAnUnquotedFieldNamesLineAndCharacter) {
  const InputError e = records_error("a,b\nab\"c,d\n");
  EXPECT_EQ(e.location(), "line 2");
  EXPECT_NE(e.message().find("at character 3"), std::string::npos) << e.what();
}

TEST(CsvRecords, TextAfterAClosingQuote) {
  const InputError e = records_error("a,b\nx,\"y\"z\n");
  EXPECT_EQ(e.location(), "line 2");
  EXPECT_NE(e.message().find("at character 6"), std::string::npos) << e.what();
}

TEST(CsvRecords, UnclosedQuoteNamesTheLineItOpensOn) {
  const InputError e = records_error("a,b\nc,\"d\ne,f\ng,h\n");
  EXPECT_EQ(e.location(), "line 2");
  EXPECT_NE(e.message().find("never closed"), std::string::npos) << e.what();
}

TEST(CsvRecords, ErrorsOfTheCallerPassThrough) {
  EXPECT_THROW(read_csv_records("t.csv", "a\nb\n", [](const CsvRecord&) { throw std::runtime_error("stop"); }),
               std::runtime_error);
}

}  // namespace
}  // namespace sonar
