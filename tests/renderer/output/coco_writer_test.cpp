// COCO files: the RLE of masks whose runs are counted by hand, its string
// worked out from the specification's algorithm, the writer's text against
// the documented format, and the merge of shards against one whole writer.
#include "output/coco_writer.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>

#include "common/atomic_file.h"
#include "common/error.h"
#include "support/file_bytes.h"
#include "writer_test_support.h"

namespace sonar {
namespace {

namespace fs = std::filesystem;
using sonar::test::file_bytes;
using nlohmann::json;
using Counts = std::vector<std::uint32_t>;

// A rows x cols mask from its rows written as strings of '0' and '1'.
std::vector<std::uint8_t> mask_of(const std::vector<std::string>& rows) {
  std::vector<std::uint8_t> m;
  for (const std::string& r : rows)
    for (const char c : r) m.push_back(c == '1');
  return m;
}

RleMask encode(const std::vector<std::string>& rows) {
  return rle_encode(mask_of(rows).data(), static_cast<std::uint32_t>(rows.size()),
                    rows.empty() ? 0 : static_cast<std::uint32_t>(rows[0].size()));
}

// A one-column mask made of the given runs (column-major is then the mask's own order).
std::vector<std::uint8_t> column_of_runs(const Counts& runs) {
  std::vector<std::uint8_t> m;
  for (std::size_t i = 0; i < runs.size(); ++i) m.insert(m.end(), runs[i], i % 2);
  return m;
}


void write_text(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << text;
}

// ---------------------------------------------------------------------------
// Run lengths, column-major, the first run unset

TEST(CocoRle, EmptyFullAndCornerPixelsHaveTheRunsCountedByHand) {
  EXPECT_EQ(rle_encode(nullptr, 0, 0).counts, Counts{0});
  EXPECT_EQ(encode({"0000", "0000", "0000"}).counts, Counts{12});
  EXPECT_EQ(encode({"1111", "1111", "1111"}).counts, (Counts{0, 12}));
  // 3 rows x 4 columns: pixel (row r, column c) is the (3c + r)-th down the columns.
  EXPECT_EQ(encode({"1000", "0000", "0000"}).counts, (Counts{0, 1, 11}));  // top left: first
  EXPECT_EQ(encode({"0000", "0000", "1000"}).counts, (Counts{2, 1, 9}));   // bottom left: third
  EXPECT_EQ(encode({"0001", "0000", "0000"}).counts, (Counts{9, 1, 2}));   // top right: tenth
  EXPECT_EQ(encode({"0000", "0000", "0001"}).counts, (Counts{11, 1}));     // bottom right: last, no run after
  // A row-major reading would give {1, 2, 9} here: the runs go down the columns.
  EXPECT_EQ(encode({"0100", "0000", "0000"}).counts, (Counts{3, 1, 8}));
  const RleMask r = encode({"01", "01", "01"});
  EXPECT_EQ(r.height, 3u);
  EXPECT_EQ(r.width, 2u);
  EXPECT_EQ(r.counts, (Counts{3, 3}));
}

TEST(CocoRle, StringsOfSingleCountsWorkedOutFromTheAlgorithm) {
  // One count: 5-bit groups, least significant first, + 48; 0x20 marks "more
  // follows"; the last group's 0x10 bit is the sign, so 16..31 take two.
  EXPECT_EQ(rle_to_string({0}), "0");
  EXPECT_EQ(rle_to_string({12}), "<");      // 12 + 48 = '<'
  EXPECT_EQ(rle_to_string({15}), "?");      // 63
  EXPECT_EQ(rle_to_string({16}), "`0");     // 16|0x20 + 48 = '`', then 0
  EXPECT_EQ(rle_to_string({31}), "o0");     // 31|0x20 + 48 = 'o', then 0
  EXPECT_EQ(rle_to_string({32}), "P1");     // 2^5: groups 0, 1
  EXPECT_EQ(rle_to_string({1000}), "Xo0");  // 1000 = 8 + 31 * 32: groups 8, 31, 0
  EXPECT_EQ(rle_to_string({1024}), "PP1");  // 2^10: groups 0, 0, 1
  EXPECT_EQ(rle_to_string({44}), "\\1");    // 12|0x20 + 48 = 92, a backslash
  EXPECT_EQ(rle_to_string({}), "");
}

TEST(CocoRle, FromTheFourthCountOnTheStringHoldsTheDifferenceWithTheCountTwoBefore) {
  // The first three counts as they are: 0, 1, 1.
  EXPECT_EQ(rle_to_string({0, 1, 1}), "011");
  // Fourth: 5 - 1 = 4.
  EXPECT_EQ(rle_to_string({0, 1, 1, 5}), "0114");
  // Deltas -1, -16, -17: one group 31 ('O'), one group 16 ('@'), groups 15 and 31 ('_', 'O').
  EXPECT_EQ(rle_to_string({0, 20, 1, 19}), "0d01O");  // 20 = "d0"; 19 - 20 = -1
  EXPECT_EQ(rle_to_string({0, 20, 1, 4}), "0d01@");   // 4 - 20 = -16
  EXPECT_EQ(rle_to_string({0, 20, 1, 3}), "0d01_O");  // 3 - 20 = -17
  // Large: 2^20 + 1 - 1 = 2^20 (groups 0, 0, 0, 0, 1).
  EXPECT_EQ(rle_to_string({0, 1, 1, 1048577}), "011PPPP1");
  // 1001 = 9 + 31 * 32 ("Yo0"); 1 - 1001 = -1000 = -1024 + 24: groups 24
  // (sign bit set, so more), 0, then -1 as 31 with its sign: 'h', 'P', 'O'.
  EXPECT_EQ(rle_to_string({0, 1001, 1, 1}), "0Yo01hPO");
  // The largest count, 2^32 - 1: six groups of 31 (each with "more": 'o') and 3.
  EXPECT_EQ(rle_to_string({4294967295u}), "oooooo3");
  EXPECT_EQ(rle_to_string({0, 1, 4294967295u, 0}), "01oooooo3O");  // 0 - 1 = -1
}

TEST(CocoRle, OneColumnOfLongRunsGivesItsRunsAndTheirStringByHand) {
  // Runs 3, 2, 40, 1000, 5: "3", "2", 40 = 8 + 32 ("X1"), 1000 - 2 = 998 =
  // 6 + 31 * 32 ("Vo0"), 5 - 40 = -35 = 29 - 64: groups 29 (sign set, more)
  // and -2 as 30 with its sign ("mN").
  const Counts runs{3, 2, 40, 1000, 5};
  const std::vector<std::uint8_t> m = column_of_runs(runs);
  const RleMask r = rle_encode(m.data(), static_cast<std::uint32_t>(m.size()), 1);
  EXPECT_EQ(r.counts, runs);
  EXPECT_EQ(rle_to_string(r.counts), "32X1Vo0mN");
  EXPECT_EQ(rle_from_string("32X1Vo0mN"), runs);
  EXPECT_EQ(rle_decode(r), m);
}

TEST(CocoRle, ASmallMaskByHand) {
  // Down the columns: 0 1 0 | 1 1 1 | 1 0 0 | 0 0 1: runs 1, 1, 1, 4, 4, 1;
  // string 1, 1, 1, 4 - 1 = 3, 4 - 1 = 3, 1 - 4 = -3 (29 with its sign: 'M').
  const std::vector<std::string> rows{"0110", "1100", "0101"};
  const RleMask r = encode(rows);
  EXPECT_EQ(r.counts, (Counts{1, 1, 1, 4, 4, 1}));
  EXPECT_EQ(rle_to_string(r.counts), "11133M");
  EXPECT_EQ(rle_area(r), 6u);
  EXPECT_EQ(rle_bbox(r), (CocoBox{0, 0, 4, 3}));
  EXPECT_EQ(rle_decode({3, 4, rle_from_string("11133M")}), mask_of(rows));
}

TEST(CocoRle, BoxesAndAreasOfMasks) {
  EXPECT_EQ(rle_bbox(encode({"0000", "0000"})), (CocoBox{0, 0, 0, 0}));
  EXPECT_EQ(rle_bbox(rle_encode(nullptr, 0, 0)), (CocoBox{0, 0, 0, 0}));
  EXPECT_EQ(rle_area(encode({"0000", "0000"})), 0u);
  const RleMask block = encode({"000000", "001110", "001110", "001110", "000000"});  // rows 1-3, columns 2-4
  EXPECT_EQ(rle_bbox(block), (CocoBox{2, 1, 3, 3}));
  EXPECT_EQ(rle_area(block), 9u);
  EXPECT_EQ(rle_bbox(encode({"0000", "0000", "0001"})), (CocoBox{3, 2, 1, 1}));
  // One run from the bottom of column 0 to the top of column 1: rows 0 and 3 both.
  const RleMask wrap = encode({"010", "000", "000", "100"});
  EXPECT_EQ(wrap.counts, (Counts{3, 2, 7}));
  EXPECT_EQ(rle_bbox(wrap), (CocoBox{0, 0, 2, 4}));
  EXPECT_EQ(rle_bbox(encode({"00000", "01000", "00010", "00000"})), (CocoBox{1, 1, 3, 2}));
}

TEST(CocoRle, RandomMasksOfSeveralShapesGoAndComeBackExactly) {
  std::mt19937 rng(25);
  const std::pair<std::uint32_t, std::uint32_t> shapes[] = {{1, 1}, {1, 17}, {17, 1}, {7, 13}, {64, 33}, {512, 96}};
  for (const auto& [h, w] : shapes)
    for (const double density : {0.02, 0.5, 0.98}) {
      for (int blobby = 0; blobby < 2; ++blobby) {
        // Independent pixels, or long runs (a pixel keeps its neighbour's value 95 % of the time).
        std::vector<std::uint8_t> m(static_cast<std::size_t>(h) * w);
        std::bernoulli_distribution set(density), keep(0.95);
        for (std::size_t i = 0; i < m.size(); ++i) m[i] = blobby && i > 0 && keep(rng) ? m[i - 1] : set(rng);
        const RleMask r = rle_encode(m.data(), h, w);
        EXPECT_EQ(rle_decode(r), m) << h << "x" << w;
        EXPECT_EQ(rle_from_string(rle_to_string(r.counts)), r.counts) << h << "x" << w;
        std::uint64_t area = 0;
        for (const std::uint8_t v : m) area += v;
        EXPECT_EQ(rle_area(r), area);
        for (std::size_t i = 1; i < r.counts.size(); ++i) EXPECT_GT(r.counts[i], 0u);
      }
    }
}

TEST(CocoRle, BadStringsAreRefusedSayingWhere) {
  auto message = [](const std::string& s) {
    try {
      rle_from_string(s);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("01~").find("character 2"), std::string::npos) << message("01~");
  EXPECT_NE(message("0/").find("character 1"), std::string::npos);
  EXPECT_NE(message("0P").find("end within a count"), std::string::npos);  // 'P' has "more" set
  EXPECT_NE(message("PPPPPPPP1").find("too long"), std::string::npos);
  EXPECT_NE(message("O").find("outside 0..2^32-1"), std::string::npos);  // -1 as a first count
  EXPECT_NE(message("00O").find("outside"), std::string::npos);
  EXPECT_EQ(rle_from_string("oooooo3"), (Counts{4294967295u}));
  EXPECT_THROW(rle_decode({2, 2, {1, 1}}), std::invalid_argument);
}

// ---------------------------------------------------------------------------
// Annotations from an instance mask

TEST(CocoAnnotations, EachInstancePresentGivesItsBoxAreaMaskAndCategory) {
  // 4 rows x 5 columns, instances 1 and 3 (2 absent).
  const std::vector<std::uint16_t> inst{0, 1, 1, 0, 0,  //
                                        0, 1, 0, 0, 3,  //
                                        0, 0, 0, 0, 3,  //
                                        3, 0, 0, 0, 0};
  const std::vector<int> category_of{0, 7, 0, 2};
  const auto anns = annotations_from_instances(inst, 4, 5, 12, category_of);
  ASSERT_EQ(anns.size(), 2u);
  EXPECT_EQ(anns[0].id, 12 * 65536 + 1);
  EXPECT_EQ(anns[0].category_id, 7);
  EXPECT_EQ(anns[0].bbox, (CocoBox{1, 0, 2, 2}));
  EXPECT_EQ(anns[0].area, 3u);
  EXPECT_EQ(anns[0].mask, encode({"01100", "01000", "00000", "00000"}));
  EXPECT_EQ(anns[0].mask.counts, (Counts{4, 2, 2, 1, 11}));
  EXPECT_EQ(anns[1].id, 12 * 65536 + 3);
  EXPECT_EQ(anns[1].category_id, 2);
  EXPECT_EQ(anns[1].bbox, (CocoBox{0, 1, 5, 3}));
  EXPECT_EQ(anns[1].area, 3u);
  EXPECT_EQ(anns[1].mask.counts, (Counts{3, 1, 13, 2, 1}));
  EXPECT_TRUE(annotations_from_instances(std::vector<std::uint16_t>(20, 0), 4, 5, 0, category_of).empty());
  EXPECT_THROW(annotations_from_instances(inst, 5, 5, 0, category_of), std::invalid_argument);   // size
  EXPECT_THROW(annotations_from_instances(inst, 4, 5, 0, {0, 7}), std::invalid_argument);        // 3 has none
  EXPECT_THROW(annotations_from_instances(inst, 4, 5, 0, {0, 0, 0, 2}), std::invalid_argument);  // 1 has 0
}

TEST(CocoAnnotations, RandomInstanceMasksAgreeWithEachInstancesOwnMask) {
  std::mt19937 rng(7);
  const std::uint32_t h = 61, w = 37;
  std::vector<std::uint16_t> inst(h * w, 0);
  std::uniform_int_distribution<int> id(0, 6);
  for (std::size_t i = 0; i < inst.size(); ++i)
    inst[i] = static_cast<std::uint16_t>(i > 0 && rng() % 8 ? inst[i - 1] : id(rng) * 1000);
  std::vector<int> category_of(6001, 0);
  for (int k = 1; k <= 6; ++k) category_of[static_cast<std::size_t>(k) * 1000] = k;
  const auto anns = annotations_from_instances(inst, h, w, 3, category_of);
  ASSERT_EQ(anns.size(), 6u);
  for (const CocoAnnotation& a : anns) {
    const auto instance = static_cast<std::uint16_t>(a.id - 3 * 65536);
    std::vector<std::uint8_t> own(inst.size());
    std::uint32_t x0 = w, x1 = 0, y0 = h, y1 = 0;
    for (std::uint32_t r = 0; r < h; ++r)
      for (std::uint32_t c = 0; c < w; ++c)
        if ((own[r * w + c] = inst[r * w + c] == instance)) {
          x0 = std::min(x0, c), x1 = std::max(x1, c), y0 = std::min(y0, r), y1 = std::max(y1, r);
        }
    EXPECT_EQ(a.mask, rle_encode(own.data(), h, w)) << instance;
    EXPECT_EQ(a.bbox, (CocoBox{x0, y0, x1 - x0 + 1, y1 - y0 + 1})) << instance;
    EXPECT_EQ(a.bbox, rle_bbox(a.mask));
    EXPECT_EQ(a.area, rle_area(a.mask));
    EXPECT_EQ(a.category_id, instance / 1000);
  }
}

// ---------------------------------------------------------------------------
// The writer

const std::vector<CocoCategory> kCategories{{1, "barrel"}, {2, "cannon"}, {14, "box"}};
const json kInfo{{"description", "test"}, {"version", "1"}};

using CocoFiles = testing::ScratchDir;

// Frame f's annotations: masks that differ from frame to frame (some frames none).
std::vector<CocoAnnotation> frame_annotations(std::int64_t f, std::uint32_t h, std::uint32_t w) {
  std::vector<std::uint16_t> inst(static_cast<std::size_t>(h) * w, 0);
  std::mt19937 rng(static_cast<unsigned>(f));
  for (int k = 1; k <= static_cast<int>(f % 3) + (f % 4 == 3 ? -2 : 0); ++k) {
    const std::uint32_t r0 = rng() % h, c0 = rng() % w, rh = 1 + rng() % 9, cw = 1 + rng() % 5;
    for (std::uint32_t r = r0; r < std::min(h, r0 + rh); ++r)
      for (std::uint32_t c = c0; c < std::min(w, c0 + cw); ++c) inst[r * w + c] = static_cast<std::uint16_t>(k);
  }
  return annotations_from_instances(inst, h, w, f, {0, 1, 14});
}

void write_frames(const fs::path& path, std::int64_t first, std::int64_t last) {
  CocoWriter writer(path, kInfo, kCategories);
  for (std::int64_t f = first; f < last; ++f) {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%06lld.png", static_cast<long long>(f));
    writer.add_image(f, name, 11, 23, frame_annotations(f, 23, 11));
  }
  writer.finish();
}

TEST_F(CocoFiles, TheTextIsTheDocumentedFormat) {
  const fs::path path = dir_ / "coco_polar.json";
  {
    CocoWriter writer(path, kInfo, kCategories);
    const RleMask m = encode({"0110", "1100", "0101"});
    writer.add_image(7, "frame_000007.png", 4, 3, {{7 * 65536 + 2, 14, {0, 0, 4, 3}, 6, m}});
    writer.add_image(8, "frame_000008.png", 4, 3, {});
    const RleMask corner{3, 4, {0, 1, 11}};  // 11 = ';'
    writer.add_image(
        9, "a \"quoted\" name.png", 4, 3,
        {{9 * 65536 + 1, 1, {0, 0, 1, 1}, 1, corner}, {9 * 65536 + 3, 2, {1, 2, 1, 1}, 1, {3, 4, {5, 1, 6}}}});
    EXPECT_FALSE(fs::exists(path));  // nothing under its name before finish()
    writer.finish();
  }
  const std::string expected =
      "{\"info\": {\"description\":\"test\",\"version\":\"1\"},\n"
      "\"categories\": [\n"
      "{\"id\": 1, \"name\": \"barrel\", \"supercategory\": \"object\"},\n"
      "{\"id\": 2, \"name\": \"cannon\", \"supercategory\": \"object\"},\n"
      "{\"id\": 14, \"name\": \"box\", \"supercategory\": \"object\"}\n"
      "],\n"
      "\"images\": [\n"
      "{\"id\": 7, \"width\": 4, \"height\": 3, \"file_name\": \"frame_000007.png\"},\n"
      "{\"id\": 8, \"width\": 4, \"height\": 3, \"file_name\": \"frame_000008.png\"},\n"
      "{\"id\": 9, \"width\": 4, \"height\": 3, \"file_name\": \"a \\\"quoted\\\" name.png\"}\n"
      "],\n"
      "\"annotations\": [\n"
      "{\"id\": 458754, \"image_id\": 7, \"category_id\": 14, \"bbox\": [0.0, 0.0, 4.0, 3.0], \"area\": 6, "
      "\"segmentation\": {\"size\": [3, 4], \"counts\": \"11133M\"}, \"iscrowd\": 0},\n"
      "{\"id\": 589825, \"image_id\": 9, \"category_id\": 1, \"bbox\": [0.0, 0.0, 1.0, 1.0], \"area\": 1, "
      "\"segmentation\": {\"size\": [3, 4], \"counts\": \"01;\"}, \"iscrowd\": 0},\n"
      "{\"id\": 589827, \"image_id\": 9, \"category_id\": 2, \"bbox\": [1.0, 2.0, 1.0, 1.0], \"area\": 1, "
      "\"segmentation\": {\"size\": [3, 4], \"counts\": \"516\"}, \"iscrowd\": 0}\n"
      "]}\n";
  EXPECT_EQ(file_bytes(path), expected);
  EXPECT_EQ(entries(dir_), std::set<std::string>{"coco_polar.json"});  // no temporary left
}

TEST_F(CocoFiles, AnEmptyDatasetIsValidJson) {
  const fs::path path = dir_ / "coco_fan.json";
  CocoWriter writer(path, json::object(), {});
  writer.finish();
  EXPECT_EQ(file_bytes(path), "{\"info\": {},\n\"categories\": [\n],\n\"images\": [\n],\n\"annotations\": [\n]}\n");
  const json doc = json::parse(file_bytes(path));
  EXPECT_TRUE(doc["images"].is_array() && doc["images"].empty());
}

TEST_F(CocoFiles, TheFileParsesWithTheFieldsAndTypesCocoReadersExpectAndItsMasksDecode) {
  const fs::path path = dir_ / "coco_polar.json";
  write_frames(path, 0, 12);
  const json doc = json::parse(file_bytes(path));
  ASSERT_TRUE(doc.is_object());
  for (const char* key : {"info", "images", "annotations", "categories"}) EXPECT_TRUE(doc.contains(key)) << key;
  EXPECT_EQ(doc["info"], kInfo);
  ASSERT_EQ(doc["categories"].size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(doc["categories"][i]["id"], kCategories[i].id);
    EXPECT_EQ(doc["categories"][i]["name"], kCategories[i].name);
    EXPECT_EQ(doc["categories"][i]["supercategory"], "object");
  }
  ASSERT_EQ(doc["images"].size(), 12u);
  for (std::size_t i = 0; i < 12; ++i) {
    const json& im = doc["images"][i];
    EXPECT_TRUE(im["id"].is_number_integer());
    EXPECT_EQ(im["id"], i);
    EXPECT_EQ(im["width"], 11);
    EXPECT_EQ(im["height"], 23);
    EXPECT_TRUE(im["file_name"].is_string());
  }
  std::size_t n = 0;
  for (std::int64_t f = 0; f < 12; ++f) n += frame_annotations(f, 23, 11).size();
  ASSERT_EQ(doc["annotations"].size(), n);
  ASSERT_GT(n, 8u);
  for (const json& a : doc["annotations"]) {
    EXPECT_TRUE(a["id"].is_number_integer());
    const std::int64_t image = a["image_id"];
    const auto expected = frame_annotations(image, 23, 11);
    const auto it = std::find_if(expected.begin(), expected.end(),
                                 [&](const CocoAnnotation& e) { return e.id == a["id"].get<std::int64_t>(); });
    ASSERT_NE(it, expected.end()) << a.dump();
    EXPECT_EQ(a["category_id"], it->category_id);
    ASSERT_TRUE(a["bbox"].is_array() && a["bbox"].size() == 4);
    for (const json& v : a["bbox"]) EXPECT_TRUE(v.is_number_float());
    EXPECT_EQ(a["bbox"], (json{it->bbox.x, it->bbox.y, it->bbox.w, it->bbox.h}));
    EXPECT_TRUE(a["area"].is_number_integer());
    EXPECT_EQ(a["iscrowd"], 0);
    EXPECT_EQ(a["segmentation"]["size"], (json{23, 11}));
    const RleMask m{23, 11, rle_from_string(a["segmentation"]["counts"].get<std::string>())};
    EXPECT_EQ(m, it->mask);
    std::uint64_t pixels = 0;
    for (const std::uint8_t v : rle_decode(m)) pixels += v;
    EXPECT_EQ(a["area"], pixels);
  }
}

TEST_F(CocoFiles, ABackslashInTheCountsIsEscapedAndReadBack) {
  const fs::path path = dir_ / "c.json";
  CocoWriter writer(path, kInfo, kCategories);
  const RleMask m = rle_encode(column_of_runs({44, 1}).data(), 45, 1);  // "\1" then "1"
  writer.add_image(0, "f.png", 1, 45, {{1, 1, {0, 44, 1, 1}, 1, m}});
  writer.finish();
  const std::string text = file_bytes(path);
  EXPECT_NE(text.find("\"counts\": \"\\\\11\""), std::string::npos) << text;
  EXPECT_EQ(json::parse(text)["annotations"][0]["segmentation"]["counts"], "\\11");
}

TEST_F(CocoFiles, WhileWritingOnlyTemporariesOfThisProcessAreThere) {
  const fs::path path = dir_ / "coco_polar.json";
  {
    CocoWriter writer(path, kInfo, kCategories);
    writer.add_image(0, "frame_000000.png", 11, 23, frame_annotations(2, 23, 11));
    const auto names = entries(dir_);
    EXPECT_EQ(names.size(), 2u);
    for (const std::string& name : names) {
      TempFileOwner owner;
      EXPECT_TRUE(parse_temp_name(name, owner)) << name;
      EXPECT_EQ(owner.pid, ::getpid());
    }
  }  // destroyed unfinished: nothing stays
  EXPECT_TRUE(entries(dir_).empty());
  {
    CocoWriter writer(path, kInfo, kCategories);
    writer.add_image(0, "frame_000000.png", 11, 23, frame_annotations(2, 23, 11));
    EXPECT_EQ(remove_own_temp_files(dir_), 2u);  // what a later run's clean-up finds
  }
}

TEST_F(CocoFiles, AnExistingFileIsReplacedOnlyWhenAsked) {
  const fs::path path = dir_ / "coco_polar.json";
  write_text(path, "earlier");
  testing::expect_output_error_naming(path, [&] { CocoWriter writer(path, kInfo, kCategories); });
  EXPECT_EQ(file_bytes(path), "earlier");
  {
    CocoWriter writer(dir_ / "other.json", kInfo, kCategories);
    writer.add_image(0, "f.png", 2, 2, {});
    fs::rename(path, dir_ / "other.json");  // appears while the writer runs
    testing::expect_output_error_naming(dir_ / "other.json", [&] { writer.finish(); });
    EXPECT_THROW(writer.finish(), std::logic_error);
  }
  EXPECT_EQ(entries(dir_), std::set<std::string>{"other.json"});
  EXPECT_EQ(file_bytes(dir_ / "other.json"), "earlier");
  CocoWriter writer(dir_ / "other.json", kInfo, kCategories, true);
  writer.finish();
  EXPECT_EQ(json::parse(file_bytes(dir_ / "other.json"))["info"], kInfo);
}

TEST_F(CocoFiles, WrongImagesAndAnnotationsAreRefusedAndLeaveTheFileAsItWas) {
  const fs::path good = dir_ / "good.json", path = dir_ / "coco.json";
  {
    CocoWriter writer(good, kInfo, kCategories);
    writer.add_image(3, "a.png", 4, 3, {{3, 2, {0, 0, 4, 3}, 6, encode({"0110", "1100", "0101"})}});
    writer.add_image(5, "b.png", 4, 3, {});
    writer.finish();
  }
  CocoWriter writer(path, kInfo, kCategories);
  const RleMask m = encode({"0110", "1100", "0101"});
  writer.add_image(3, "a.png", 4, 3, {{3, 2, {0, 0, 4, 3}, 6, m}});
  auto refused = [&](std::int64_t image, std::vector<CocoAnnotation> anns, const std::string& says) {
    try {
      writer.add_image(image, "b.png", 4, 3, anns);
      ADD_FAILURE() << "no error for " << says;
    } catch (const std::invalid_argument& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(path.string() + ": image " + std::to_string(image) + ": "), std::string::npos) << what;
      EXPECT_NE(what.find(says), std::string::npos) << what;
      EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    }
  };
  refused(3, {}, "comes after image 3");
  refused(2, {}, "image ids must increase");
  refused(5, {{9, 3, {0, 0, 4, 3}, 6, m}}, "annotation 9: category_id 3 is not in the catalogue");
  refused(5, {{9, 2, {0, 0, 4, 3}, 5, m}}, "annotation 9: area 5 is not its mask's 6");
  refused(5, {{9, 2, {0, 0, 4, 2}, 6, m}}, "annotation 9: bbox [0, 0, 4, 2] is not its mask's [0, 0, 4, 3]");
  refused(5, {{9, 2, {0, 0, 3, 4}, 6, encode({"011", "110", "010", "001"})}}, "mask of 4 x 3 in a 3 x 4 image");
  refused(5, {{9, 2, {0, 0, 0, 0}, 0, encode({"0000", "0000", "0000"})}}, "mask is empty");
  refused(5, {{9, 2, {0, 0, 1, 1}, 1, {3, 4, {0, 1, 0, 11}}}}, "run 2 is empty");
  refused(5, {{9, 2, {0, 0, 1, 1}, 1, {3, 4, {0, 1, 10}}}}, "add up to 11 pixels");
  refused(5, {{3, 2, {0, 0, 4, 3}, 6, m}}, "annotation 3: comes after annotation 3");
  refused(5, {{10, 2, {0, 0, 4, 3}, 6, m}, {10, 2, {0, 0, 4, 3}, 6, m}}, "annotation ids must increase");
  writer.add_image(5, "b.png", 4, 3, {});
  writer.finish();
  EXPECT_EQ(file_bytes(path), file_bytes(good));
}

TEST_F(CocoFiles, ADiskThatFillsUpLeavesNothing) {
  const fs::path path = dir_ / "coco_polar.json";
  try {
    testing::FileSizeLimit limit(4096);
    CocoWriter writer(path, kInfo, kCategories);
    for (std::int64_t f = 0; f < 400; ++f) writer.add_image(f, "frame.png", 11, 23, frame_annotations(f, 23, 11));
    writer.finish();
    ADD_FAILURE() << "no error";
  } catch (const OutputError& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
  }
  EXPECT_TRUE(entries(dir_).empty());
}

// ---------------------------------------------------------------------------
// Shards

TEST_F(CocoFiles, ShardsMergeIntoTheBytesOfOneWholeWriter) {
  write_frames(dir_ / "whole.json", 0, 20);
  fs::create_directories(dir_ / "shards");
  write_frames(dir_ / "shards" / "coco_polar_frames_7-13.json", 7, 13);
  write_frames(dir_ / "shards" / "coco_polar_frames_-7.json", 0, 7);
  write_frames(dir_ / "shards" / "coco_polar_frames_13-.json", 13, 20);
  write_frames(dir_ / "shards" / "coco_fan_frames_0-20.json", 0, 3);  // another stem: not read
  write_text(dir_ / "shards" / "coco_polar_frames_x-3.json", "not a shard's name");
  const auto shards = coco_shards_in(dir_ / "shards", "coco_polar");
  ASSERT_EQ(shards.size(), 3u);
  EXPECT_EQ(shards[0].path.filename(), "coco_polar_frames_-7.json");
  EXPECT_EQ(shards[0].first, std::numeric_limits<std::int64_t>::min());
  EXPECT_EQ(shards[0].last, 7);
  EXPECT_EQ(shards[1].first, 7);
  EXPECT_EQ(shards[2].last, std::numeric_limits<std::int64_t>::max());
  const fs::path merged = dir_ / "shards" / "coco_polar.json";
  EXPECT_EQ(merge_coco_shards({shards[2], shards[0], shards[1]}, merged, false), 20u);
  EXPECT_EQ(file_bytes(merged), file_bytes(dir_ / "whole.json"));
  testing::expect_output_error_naming(merged, [&] { merge_coco_shards(shards, merged, false); });
  EXPECT_EQ(merge_coco_shards(shards, merged, true), 20u);
  EXPECT_EQ(file_bytes(merged), file_bytes(dir_ / "whole.json"));
  EXPECT_EQ(coco_shards_in(dir_ / "shards", "coco_polar").size(), 3u);  // the merged file is no shard
}

TEST_F(CocoFiles, NegativeFramesAndEmptyShardsMergeToo) {
  write_frames(dir_ / "whole.json", -3, 4);
  write_frames(dir_ / "coco_polar_frames_-3-0.json", -3, 0);
  write_frames(dir_ / "coco_polar_frames_0-0.json", 0, 0);
  write_frames(dir_ / "coco_polar_frames_0-4.json", 0, 4);
  const auto shards = coco_shards_in(dir_, "coco_polar");
  ASSERT_EQ(shards.size(), 3u);
  EXPECT_EQ(shards[0].first, -3);
  EXPECT_EQ(merge_coco_shards(shards, dir_ / "coco_polar.json", false), 7u);
  EXPECT_EQ(file_bytes(dir_ / "coco_polar.json"), file_bytes(dir_ / "whole.json"));
}

class CocoShards : public testing::ScratchDir {
 protected:
  void SetUp() override {
    ScratchDir::SetUp();
    a_ = dir_ / "coco_polar_frames_0-5.json";
    b_ = dir_ / "coco_polar_frames_5-10.json";
    write_frames(a_, 0, 5);
    write_frames(b_, 5, 10);
  }
  // The merge's error, which must name `shard`, be one line and leave no output.
  std::string merge_error(const fs::path& shard) {
    std::string what = "no error";
    try {
      merge_coco_shards(coco_shards_in(dir_, "coco_polar"), dir_ / "coco_polar.json", false);
    } catch (const std::runtime_error& e) {
      what = e.what();
    }
    EXPECT_EQ(what.rfind(shard.string() + ": ", 0), 0u) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    EXPECT_FALSE(fs::exists(dir_ / "coco_polar.json"));
    for (const std::string& name : entries(dir_)) EXPECT_EQ(name.find(".tmp-"), std::string::npos) << name;
    return what;
  }
  // Replaces the first `from` in the file by `to`.
  static void edit(const fs::path& p, const std::string& from, const std::string& to) {
    std::string text = file_bytes(p);
    const auto at = text.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    write_text(p, text.replace(at, from.size(), to));
  }
  fs::path a_, b_;
};

TEST_F(CocoShards, OverlappingFramesAreRefusedNamingBoth) {
  write_frames(dir_ / "coco_polar_frames_8-12.json", 8, 12);
  const std::string what = merge_error(dir_ / "coco_polar_frames_8-12.json");
  EXPECT_NE(what.find("frames 8-12 overlap coco_polar_frames_5-10.json's 5-10"), std::string::npos) << what;
}

TEST_F(CocoShards, DisagreeingCategoriesOrInfoAreRefused) {
  edit(b_, "\"name\": \"cannon\"", "\"name\": \"canon\"");
  EXPECT_NE(merge_error(b_).find("field categories: differ from coco_polar_frames_0-5.json's"), std::string::npos);
  fs::remove(b_);
  write_frames(b_, 5, 10);
  edit(b_, "\"version\":\"1\"", "\"version\":\"2\"");
  EXPECT_NE(merge_error(b_).find("field info: differs from coco_polar_frames_0-5.json's"), std::string::npos);
}

TEST_F(CocoShards, ACutShardIsRefusedSayingWhere) {
  std::string text = file_bytes(b_);
  write_text(b_, text.substr(0, text.size() - 40));  // within its last annotation
  const std::string what = merge_error(b_);
  EXPECT_NE(what.find("the file ends within the annotations (cut short?)"), std::string::npos) << what;
  EXPECT_NE(what.find(": line "), std::string::npos) << what;
  write_text(b_, text.substr(0, text.find("\"annotations\"")));  // after its images
  EXPECT_NE(merge_error(b_).find("the file ends within its annotations"), std::string::npos);
  write_text(b_, "");
  EXPECT_NE(merge_error(b_).find("line 1: the file ends within its info"), std::string::npos);
}

TEST_F(CocoShards, ElementsThatAreWrongAreRefusedNamingTheLineAndField) {
  const std::string text = file_bytes(b_);
  auto with = [&](const std::string& from, const std::string& to) {
    write_text(b_, text);
    edit(b_, from, to);
    return merge_error(b_);
  };
  EXPECT_NE(with("{\"id\": 5, \"width\"", "{\"id\": 4, \"width\"").find("image 4: outside the shard's frames 5-10"),
            std::string::npos);
  EXPECT_NE(with("{\"id\": 6, \"width\"", "{\"id\": 5, \"width\"").find("image ids must increase"), std::string::npos);
  EXPECT_NE(with("\"width\": 11", "\"width\": -11").find("field width: a whole number expected"), std::string::npos);
  EXPECT_NE(with("\"iscrowd\": 0", "\"iscrowd\": 1").find("field iscrowd: 0 expected"), std::string::npos);
  EXPECT_NE(with("\"bbox\": [", "\"bbox\": [0.5, ").find("field bbox: [x, y, w, h] in whole pixels"),
            std::string::npos);
  EXPECT_NE(with("\"counts\": \"", "\"counts\": \"~").find("field counts: character 0"), std::string::npos);
  EXPECT_NE(with("\"area\": ", "\"area\": 1").find("is not its mask's"), std::string::npos);
  EXPECT_NE(with("\"image_id\": ", "\"image_id\": 9").find("is not one of the shard's images"), std::string::npos);
  EXPECT_NE(with("\"iscrowd\": 0}", "\"iscrowd\": 0").find("not an element of the annotations"), std::string::npos);
  EXPECT_NE(with("],\n\"annotations\"", "\"x\",\n],\n\"annotations\"").find("a comma is missing"), std::string::npos);
  EXPECT_NE(with("\"images\": [", "\"pictures\": [").find("\"images\": [\" expected"), std::string::npos);
  write_text(b_, text + "more\n");
  EXPECT_NE(merge_error(b_).find("text after the end"), std::string::npos);
}

}  // namespace
}  // namespace sonar
