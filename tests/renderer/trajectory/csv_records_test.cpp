#include "trajectory/csv_records.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "common/error.h"

namespace sonar {
namespace {

using Fields = std::vector<std::string>;

InputError records_error(const std::string& text) {
  try {
    read_csv_records("t.csv", text);
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "t.csv");
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
    return e;
  }
  ADD_FAILURE() << "no InputError for " << text;
  return InputError("", "", "");
}

TEST(CsvRecords, QuotedFieldsHoldCommasQuotesAndLineBreaks) {
  const CsvText t = read_csv_records("t.csv", "a,\"b,c\",\"say \"\"hi\"\"\"\n"
                                               "\"two\nlines\",x\r\n"
                                               "last");
  ASSERT_EQ(t.records.size(), 3u);
  EXPECT_EQ(t.records[0].fields, (Fields{"a", "b,c", "say \"hi\""}));
  EXPECT_EQ(t.records[1].fields, (Fields{"two\nlines", "x"}));
  EXPECT_EQ(t.records[2].fields, (Fields{"last"}));
  // Each record is located on the line it starts on: the second spans lines 2-3.
  EXPECT_EQ(t.records[0].line, 1u);
  EXPECT_EQ(t.records[1].line, 2u);
  EXPECT_EQ(t.records[2].line, 4u);
  EXPECT_TRUE(t.blank_lines.empty());
}

TEST(CsvRecords, BlanksAroundUnquotedFieldsGoQuotedOnesStay) {
  const CsvText t = read_csv_records("t.csv", " a ,\t\" b \" , c \r\n");
  ASSERT_EQ(t.records.size(), 1u);
  EXPECT_EQ(t.records[0].fields, (Fields{"a", " b ", "c"}));
}

TEST(CsvRecords, BlankLinesAreListedNotRecords) {
  const CsvText t = read_csv_records("t.csv", "\na\n \t\r\n\"q\n\nq\"\n\n");
  ASSERT_EQ(t.records.size(), 2u);
  EXPECT_EQ(t.records[0].line, 2u);
  EXPECT_EQ(t.records[1].fields, (Fields{"q\n\nq"}));  // the blank line inside quotes is data
  EXPECT_EQ(t.records[1].line, 4u);
  EXPECT_EQ(t.blank_lines, (std::vector<std::size_t>{1, 3, 7}));
}

TEST(CsvRecords, EmptyFieldsAndEmptyText) {
  EXPECT_TRUE(read_csv_records("t.csv", "").records.empty());
  const CsvText t = read_csv_records("t.csv", ",,\n");
  ASSERT_EQ(t.records.size(), 1u);
  EXPECT_EQ(t.records[0].fields, (Fields{"", "", ""}));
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

}  // namespace
}  // namespace sonar
