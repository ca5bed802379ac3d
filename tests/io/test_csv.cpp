#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include "io_test_util.hpp"
#include "nbv/io/csv.hpp"

using namespace nbv;
using nbv::test::TempDir;

TEST(CsvSplit, FieldsAreTrimmedAndEmptyFieldsKept) {
  EXPECT_EQ(csv::splitRow("a,b,c"), (std::vector<std::string>{"a", "b", "c"}));
  EXPECT_EQ(csv::splitRow(" 1 , 2.5,\t3\r"), (std::vector<std::string>{"1", "2.5", "3"}));
  EXPECT_EQ(csv::splitRow("a,,b,"), (std::vector<std::string>{"a", "", "b", ""}));
  EXPECT_EQ(csv::splitRow(""), (std::vector<std::string>{""}));
}

TEST(CsvParse, AcceptsFiniteNumbers) {
  const csv::Location at{"f.csv", 3, 2, "x"};
  double v = 0.0;
  std::string why;
  ASSERT_TRUE(csv::parseDouble("-2.5e-3", at, &v, &why)) << why;
  EXPECT_EQ(v, -2.5e-3);
  ASSERT_TRUE(csv::parseDouble("+7", at, &v, &why)) << why;
  EXPECT_EQ(v, 7.0);
  ASSERT_TRUE(csv::parseDouble(".5", at, &v, &why)) << why;
  EXPECT_EQ(v, 0.5);
  int i = 0;
  ASSERT_TRUE(csv::parseInt("-42", at, &i, &why)) << why;
  EXPECT_EQ(i, -42);
  std::int64_t t = 0;
  ASSERT_TRUE(csv::parseInt64("1403636579763555584", at, &t, &why)) << why;
  EXPECT_EQ(t, 1403636579763555584LL);
}

TEST(CsvParse, RejectsNonNumbersNamingFileLineAndColumn) {
  const csv::Location at{"poses.csv", 7, 3, "y"};
  for (const char* bad : {"abc", "nan", "NaN", "-nan", "inf", "-inf", "infinity", "1x", "1e999",
                          "0x10", "1,2", " "}) {
    double v = 123.0;
    std::string why;
    EXPECT_FALSE(csv::parseDouble(bad, at, &v, &why)) << bad;
    EXPECT_EQ(v, 123.0) << "output must stay untouched on failure";
    EXPECT_NE(why.find("poses.csv:7: column 3 ('y')"), std::string::npos) << why;
    EXPECT_NE(why.find("not a finite number"), std::string::npos) << why;
  }
  double v = 0.0;
  std::string why;
  EXPECT_FALSE(csv::parseDouble("", at, &v, &why));
  EXPECT_EQ(why, "poses.csv:7: column 3 ('y'): empty value, expected a finite number");
}

TEST(CsvParse, IntegersRejectFractionsAndOverflow) {
  const csv::Location at{"t.csv", 2, 1, "id"};
  int i = 0;
  std::string why;
  EXPECT_FALSE(csv::parseInt("1.5", at, &i, &why));
  EXPECT_NE(why.find("t.csv:2: column 1 ('id'): '1.5' is not an integer"), std::string::npos)
      << why;
  EXPECT_FALSE(csv::parseInt("99999999999", at, &i, &why));
  EXPECT_NE(why.find("range of int"), std::string::npos) << why;
  EXPECT_FALSE(csv::parseInt("", at, &i, &why));
  EXPECT_FALSE(csv::parseInt("seven", at, &i, &why));
}

TEST(CsvFormat, DoublesRoundTripBitForBit) {
  std::mt19937_64 gen(7);
  std::uniform_int_distribution<std::uint64_t> bits;
  std::vector<double> values{
      0.0,  -0.0, 1.0 / 3.0, 0.1, 1e-300, 5e-324, -1.7976931348623157e308, 3.14159265358979323846,
      731.2};
  while (values.size() < 2000) {
    const std::uint64_t b = bits(gen);
    double d;
    std::memcpy(&d, &b, sizeof d);
    if (std::isfinite(d)) values.push_back(d);
  }
  const csv::Location at{"x.csv", 1, 1, ""};
  for (double d : values) {
    const std::string s = csv::formatDouble(d);
    double back = 1.0;
    std::string why;
    ASSERT_TRUE(csv::parseDouble(s, at, &back, &why)) << s << ": " << why;
    EXPECT_EQ(std::memcmp(&d, &back, sizeof d), 0) << s;
  }
  EXPECT_EQ(csv::formatDouble(std::nan("")), "nan");
}

TEST(CsvFile, WriterAndReaderRoundTripWithLineNumbers) {
  TempDir dir;
  const std::string path = dir / "a.csv";
  std::string why;
  {
    auto w = csv::Writer::create(path, false, &why);
    ASSERT_TRUE(w) << why;
    w->row({"k", "v", "note"});
    w->field(1).field(0.1).field(std::string("x")).endRow();
    w->field(std::int64_t{2}).field(-3.25).empty().endRow();
    ASSERT_TRUE(w->flush(&why)) << why;
  }
  // Blank and CRLF lines in the middle keep the numbering of the physical lines.
  nbv::test::writeText(path, nbv::test::readText(path) + "\r\n\n3,4,y\r\n");
  auto r = csv::Reader::open(path, &why);
  ASSERT_TRUE(r) << why;
  csv::Row row;
  ASSERT_TRUE(r->next(&row));
  EXPECT_EQ(row.line, 1);
  ASSERT_TRUE(r->next(&row));
  EXPECT_EQ(row.line, 2);
  EXPECT_EQ(row.fields, (std::vector<std::string>{"1", "0.1", "x"}));
  ASSERT_TRUE(r->next(&row));
  EXPECT_EQ(row.fields, (std::vector<std::string>{"2", "-3.25", ""}));
  ASSERT_TRUE(r->next(&row));
  EXPECT_EQ(row.line, 6);
  EXPECT_EQ(row.fields, (std::vector<std::string>{"3", "4", "y"}));
  const std::vector<std::string> header{"k", "v", "note"};
  EXPECT_EQ(r->at(row, 1, &header).str(), path + ":6: column 2 ('v')");
  EXPECT_FALSE(r->next(&row));
}

TEST(CsvFile, MissingFileIsAnErrorNamingIt) {
  std::string why;
  EXPECT_FALSE(csv::Reader::open("/nonexistent/dir/f.csv", &why));
  EXPECT_EQ(why, "/nonexistent/dir/f.csv: cannot open");
  EXPECT_FALSE(csv::Writer::create("/nonexistent/dir/f.csv", false, &why));
  EXPECT_EQ(why, "/nonexistent/dir/f.csv: cannot open for writing");
}
