#include "output/coco_writer.h"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <optional>
#include <regex>
#include <stdexcept>

#include "common/atomic_file.h"
#include "common/error.h"

namespace sonar {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr std::uint64_t kMaxPixels = std::numeric_limits<std::uint32_t>::max();

std::uint32_t pixel_count(std::uint32_t height, std::uint32_t width) {
  const std::uint64_t a = static_cast<std::uint64_t>(height) * width;
  if (a > kMaxPixels)
    throw std::invalid_argument("a " + std::to_string(height) + " x " + std::to_string(width) +
                                " mask has more pixels than COCO's 32-bit run lengths count");
  return static_cast<std::uint32_t>(a);
}

std::uint64_t sum(const std::vector<std::uint32_t>& counts) {
  std::uint64_t s = 0;
  for (const std::uint32_t c : counts) s += c;
  return s;
}

std::string quoted(const std::string& s) { return json(s).dump(); }

std::string category_line(const CocoCategory& c) {
  return "{\"id\": " + std::to_string(c.id) + ", \"name\": " + quoted(c.name) + ", \"supercategory\": \"object\"}";
}

std::string image_line(std::int64_t id, const std::string& file_name, std::uint32_t width, std::uint32_t height) {
  return "{\"id\": " + std::to_string(id) + ", \"width\": " + std::to_string(width) +
         ", \"height\": " + std::to_string(height) + ", \"file_name\": " + quoted(file_name) + "}";
}

std::string annotation_line(std::int64_t image_id, const CocoAnnotation& a) {
  auto f = [](std::uint32_t v) { return std::to_string(v) + ".0"; };  // integers, printed as COCO's floats
  return "{\"id\": " + std::to_string(a.id) + ", \"image_id\": " + std::to_string(image_id) +
         ", \"category_id\": " + std::to_string(a.category_id) + ", \"bbox\": [" + f(a.bbox.x) + ", " + f(a.bbox.y) +
         ", " + f(a.bbox.w) + ", " + f(a.bbox.h) + "], \"area\": " + std::to_string(a.area) +
         ", \"segmentation\": {\"size\": [" + std::to_string(a.mask.height) + ", " + std::to_string(a.mask.width) +
         "], \"counts\": " + quoted(rle_to_string(a.mask.counts)) + "}, \"iscrowd\": 0}";
}

// The lines between a list's opening and closing lines.
const char* const kCategoriesOpen = "\"categories\": [";
const char* const kImagesOpen = "\"images\": [";
const char* const kAnnotationsOpen = "\"annotations\": [";
const char* const kListClose = "],";
const char* const kFileClose = "]}";

// The separator before a list's element: its first is on the line after the "[".
const char* separator(bool first) { return first ? "\n" : ",\n"; }

std::string header_text(const json& info, const std::vector<CocoCategory>& categories) {
  std::string s = "{\"info\": " + info.dump() + ",\n" + kCategoriesOpen;
  for (std::size_t i = 0; i < categories.size(); ++i) s += separator(i == 0) + category_line(categories[i]);
  return s + "\n" + kListClose + "\n" + kImagesOpen;
}

}  // namespace

RleMask rle_encode(const std::uint8_t* mask, std::uint32_t height, std::uint32_t width) {
  pixel_count(height, width);
  RleMask rle{height, width, {}};
  bool value = false;  // the first run is of unset pixels
  std::uint32_t run = 0;
  for (std::uint32_t col = 0; col < width; ++col)
    for (std::uint32_t row = 0; row < height; ++row) {
      const bool set = mask[static_cast<std::size_t>(row) * width + col] != 0;
      if (set != value) {
        rle.counts.push_back(run);
        run = 0;
        value = set;
      }
      ++run;
    }
  rle.counts.push_back(run);
  return rle;
}

std::vector<std::uint8_t> rle_decode(const RleMask& rle) {
  const std::uint32_t a = pixel_count(rle.height, rle.width);
  if (sum(rle.counts) != a)
    throw std::invalid_argument("runs of " + std::to_string(sum(rle.counts)) + " pixels for a " +
                                std::to_string(rle.height) + " x " + std::to_string(rle.width) + " mask");
  std::vector<std::uint8_t> mask(a, 0);
  std::uint32_t p = 0;
  for (std::size_t i = 0; i < rle.counts.size(); ++i) {
    if (i % 2 == 1)
      for (std::uint32_t k = p; k < p + rle.counts[i]; ++k)
        mask[static_cast<std::size_t>(k % rle.height) * rle.width + k / rle.height] = 1;
    p += rle.counts[i];
  }
  return mask;
}

std::string rle_to_string(const std::vector<std::uint32_t>& counts) {
  std::string s;
  for (std::size_t i = 0; i < counts.size(); ++i) {
    std::int64_t x = counts[i];
    if (i > 2) x -= counts[i - 2];
    for (bool more = true; more;) {
      int c = static_cast<int>(x & 0x1f);
      x >>= 5;  // arithmetic: a negative delta's groups end when only its sign is left
      more = (c & 0x10) ? x != -1 : x != 0;
      if (more) c |= 0x20;
      s += static_cast<char>(c + 48);
    }
  }
  return s;
}

std::vector<std::uint32_t> rle_from_string(const std::string& s) {
  std::vector<std::uint32_t> counts;
  std::size_t p = 0;
  while (p < s.size()) {
    const std::size_t start = p;
    std::uint64_t x = 0;
    int k = 0;
    for (bool more = true; more; ++k) {
      if (p == s.size())
        throw std::invalid_argument("counts end within a count (character " + std::to_string(start) + " on)");
      const int c = static_cast<unsigned char>(s[p]) - 48;
      if (c < 0 || c > 63)
        throw std::invalid_argument("character " + std::to_string(p) + " of the counts is not one of '0'..'o'");
      if (k == 7)  // 7 groups hold 35 bits: more than any difference of two 32-bit counts needs
        throw std::invalid_argument("count at character " + std::to_string(start) + " is too long");
      x |= static_cast<std::uint64_t>(c & 0x1f) << (5 * k);
      more = (c & 0x20) != 0;
      ++p;
      if (!more && (c & 0x10)) x |= ~std::uint64_t{0} << (5 * (k + 1));  // negative: extend the sign
    }
    std::int64_t v = static_cast<std::int64_t>(x);
    if (counts.size() > 2) v += counts[counts.size() - 2];
    if (v < 0 || static_cast<std::uint64_t>(v) > kMaxPixels)
      throw std::invalid_argument("count " + std::to_string(counts.size()) + " (character " + std::to_string(start) +
                                  ") is " + std::to_string(v) + ", outside 0..2^32-1");
    counts.push_back(static_cast<std::uint32_t>(v));
  }
  return counts;
}

std::uint64_t rle_area(const RleMask& rle) {
  std::uint64_t a = 0;
  for (std::size_t i = 1; i < rle.counts.size(); i += 2) a += rle.counts[i];
  return a;
}

CocoBox rle_bbox(const RleMask& rle) {
  const std::uint32_t h = rle.height;
  std::uint32_t x0 = rle.width, x1 = 0, y0 = h, y1 = 0;
  std::uint64_t p = 0;
  bool any = false;
  for (std::size_t i = 0; i < rle.counts.size(); p += rle.counts[i], ++i) {
    if (i % 2 == 0 || rle.counts[i] == 0) continue;
    const std::uint64_t first = p, last = p + rle.counts[i] - 1;
    const auto c0 = static_cast<std::uint32_t>(first / h), c1 = static_cast<std::uint32_t>(last / h);
    x0 = std::min(x0, c0);
    x1 = std::max(x1, c1);
    if (c0 == c1) {
      y0 = std::min(y0, static_cast<std::uint32_t>(first % h));
      y1 = std::max(y1, static_cast<std::uint32_t>(last % h));
    } else {  // the run goes through the bottom row of one column and the top row of the next
      y0 = 0;
      y1 = h - 1;
    }
    any = true;
  }
  if (!any) return {};
  return {x0, y0, x1 - x0 + 1, y1 - y0 + 1};
}

std::vector<CocoAnnotation> annotations_from_instances(const std::vector<std::uint16_t>& instances,
                                                       std::uint32_t height, std::uint32_t width, std::int64_t image_id,
                                                       const std::vector<int>& category_of) {
  const std::uint32_t a = pixel_count(height, width);
  if (instances.size() != a)
    throw std::invalid_argument("an instance mask of " + std::to_string(instances.size()) + " pixels for " +
                                std::to_string(height) + " x " + std::to_string(width));
  if (a == 0) return {};
  // The columns with an instance's pixel and the highest instance id, in a
  // pass along the rows; only those columns count (a run is placed by its
  // position in the mask, and the background's runs are not kept).
  std::vector<std::uint16_t> column_top(width, 0);
  for (std::uint32_t r = 0; r < height; ++r) {
    const std::uint16_t* row = instances.data() + static_cast<std::size_t>(r) * width;
    for (std::uint32_t c = 0; c < width; ++c) column_top[c] = std::max(column_top[c], row[c]);
  }
  const std::uint16_t top = *std::max_element(column_top.begin(), column_top.end());  // the highest instance id
  if (top == 0) return {};
  std::uint32_t first = 0, last = width - 1;
  while (column_top[first] == 0) ++first;
  while (column_top[last] == 0) --last;
  // Those columns of the mask down its columns (a transpose by tiles, which
  // the cache takes better than reading down the columns of the row-major mask).
  std::vector<std::uint16_t> down(static_cast<std::size_t>(last - first + 1) * height);
  constexpr std::uint32_t kTile = 32;
  for (std::uint32_t r0 = 0; r0 < height; r0 += kTile)
    for (std::uint32_t c0 = first; c0 <= last; c0 += kTile)
      for (std::uint32_t r = r0; r < std::min(height, r0 + kTile); ++r)
        for (std::uint32_t c = c0; c < std::min(last + 1, c0 + kTile); ++c)
          down[static_cast<std::size_t>(c - first) * height + r] = instances[static_cast<std::size_t>(r) * width + c];
  // One pass down the columns, a run of equal values within a column at a
  // time, each instance's runs growing as they come (one that goes on into
  // the next column is joined to it).
  struct Instance {
    std::vector<std::uint32_t> counts;
    std::uint32_t end = 0;  // after its last pixel so far
    std::uint32_t x0 = 0, x1 = 0, y0 = 0, y1 = 0;
    std::uint64_t area = 0;
  };
  std::vector<std::int32_t> slot(static_cast<std::size_t>(top) + 1, -1);
  std::vector<Instance> found;
  for (std::uint32_t col = first; col <= last; ++col) {
    if (column_top[col] == 0) continue;
    const std::uint16_t* column = down.data() + static_cast<std::size_t>(col - first) * height;
    for (std::uint32_t row = 0; row < height;) {
      const std::uint16_t id = column[row];
      std::uint32_t next = row + 1;
      while (next < height && column[next] == id) ++next;
      if (id != 0) {
        if (slot[id] < 0) {
          if (id >= category_of.size() || category_of[id] <= 0)
            throw std::invalid_argument("instance " + std::to_string(id) + " of image " + std::to_string(image_id) +
                                        " has no category");
          slot[id] = static_cast<std::int32_t>(found.size());
          found.push_back({{}, 0, col, col, row, row, 0});
        }
        Instance& s = found[static_cast<std::size_t>(slot[id])];
        const std::uint32_t p = col * height + row, n = next - row;
        if (!s.counts.empty() && p == s.end) {
          s.counts.back() += n;
        } else {
          s.counts.push_back(p - s.end);
          s.counts.push_back(n);
        }
        s.end = p + n;
        s.x1 = col;  // columns come in order
        s.y0 = std::min(s.y0, row);
        s.y1 = std::max(s.y1, next - 1);
        s.area += n;
      }
      row = next;
    }
  }
  std::vector<CocoAnnotation> out;
  for (std::uint32_t id = 1; id <= top; ++id) {
    if (slot[id] < 0) continue;
    Instance& s = found[static_cast<std::size_t>(slot[id])];
    if (s.end < a) s.counts.push_back(a - s.end);
    out.push_back({image_id * 65536 + id,
                   category_of[id],
                   {s.x0, s.y0, s.x1 - s.x0 + 1, s.y1 - s.y0 + 1},
                   s.area,
                   {height, width, std::move(s.counts)}});
  }
  return out;
}

// ---------------------------------------------------------------------------
// The writer

CocoWriter::CocoWriter(const fs::path& path, const json& info, std::vector<CocoCategory> categories, bool overwrite)
    : path_(path), overwrite_(overwrite) {
  if (!info.is_object()) throw std::invalid_argument(path.string() + ": info: must be a JSON object");
  for (const CocoCategory& c : categories) {
    if (c.id < 1 || c.id > 65535)
      throw std::invalid_argument(path.string() + ": category " + std::to_string(c.id) + ": id outside 1..65535");
    if (c.name.empty())
      throw std::invalid_argument(path.string() + ": category " + std::to_string(c.id) + ": empty name");
    category_ids_.push_back(c.id);
  }
  std::sort(category_ids_.begin(), category_ids_.end());
  const auto twin = std::adjacent_find(category_ids_.begin(), category_ids_.end());
  if (twin != category_ids_.end())
    throw std::invalid_argument(path.string() + ": category " + std::to_string(*twin) + ": id given twice");
  const std::string header = header_text(info, categories);  // before any file: dump() may throw (bad UTF-8)
  check_not_there();
  images_tmp_ = temporary_path(path_);
  annotations_tmp_ = temporary_path(path_);
  images_out_.open(images_tmp_, std::ios::binary | std::ios::trunc);
  if (images_out_) annotations_out_.open(annotations_tmp_, std::ios::binary | std::ios::trunc);
  if (!images_out_ || !annotations_out_) {
    const std::string reason = std::strerror(errno);
    remove_temporaries();
    throw OutputError(path_.string() + ": cannot create a temporary file: " + reason);
  }
  images_out_ << header;
  check_streams();
}

CocoWriter::~CocoWriter() {
  if (!finished_) remove_temporaries();
}

void CocoWriter::remove_temporaries() noexcept {
  images_out_.close();
  annotations_out_.close();
  std::error_code ec;
  if (!images_tmp_.empty()) fs::remove(images_tmp_, ec);
  if (!annotations_tmp_.empty()) fs::remove(annotations_tmp_, ec);
}

void CocoWriter::check_not_there() const {
  std::error_code ec;
  if (!overwrite_ && fs::symlink_status(path_, ec).type() != fs::file_type::not_found)
    throw OutputError(path_.string() + ": exists already (not replaced unless asked to overwrite)");
}

void CocoWriter::check_open(const char* call) const {
  if (finished_) throw std::logic_error(path_.string() + ": " + call + " after finish()");
}

void CocoWriter::check_streams() {
  if (!images_out_ || !annotations_out_) {
    const std::string reason = std::strerror(errno ? errno : EIO);
    remove_temporaries();
    finished_ = true;
    throw OutputError(path_.string() + ": cannot write its temporary file: " + reason);
  }
}

std::string CocoWriter::annotation_problem(const CocoAnnotation& a, std::uint32_t width, std::uint32_t height) const {
  if (!std::binary_search(category_ids_.begin(), category_ids_.end(), a.category_id))
    return "category_id " + std::to_string(a.category_id) + " is not in the catalogue";
  const RleMask& m = a.mask;
  if (m.height != height || m.width != width)
    return "mask of " + std::to_string(m.height) + " x " + std::to_string(m.width) + " in a " + std::to_string(height) +
           " x " + std::to_string(width) + " image (rows x columns)";
  if (m.counts.empty() || sum(m.counts) != static_cast<std::uint64_t>(height) * width)
    return "mask's runs add up to " + std::to_string(sum(m.counts)) + " pixels, not the image's " +
           std::to_string(static_cast<std::uint64_t>(height) * width);
  for (std::size_t i = 1; i < m.counts.size(); ++i)
    if (m.counts[i] == 0) return "mask's run " + std::to_string(i) + " is empty (not as COCO encodes masks)";
  const std::uint64_t area = rle_area(m);
  if (area == 0) return "mask is empty";
  if (a.area != area) return "area " + std::to_string(a.area) + " is not its mask's " + std::to_string(area);
  const CocoBox b = rle_bbox(m);
  if (!(a.bbox == b))
    return "bbox [" + std::to_string(a.bbox.x) + ", " + std::to_string(a.bbox.y) + ", " + std::to_string(a.bbox.w) +
           ", " + std::to_string(a.bbox.h) + "] is not its mask's [" + std::to_string(b.x) + ", " +
           std::to_string(b.y) + ", " + std::to_string(b.w) + ", " + std::to_string(b.h) + "]";
  return {};
}

void CocoWriter::write_image(std::int64_t image_id, const std::string& file_name, std::uint32_t width,
                             std::uint32_t height) {
  const std::string line = image_line(image_id, file_name, width, height);  // may throw (a name not UTF-8): first
  images_out_ << separator(images_ == 0) << line;
  last_image_ = image_id;
  ++images_;
}

void CocoWriter::write_annotation(std::int64_t image_id, const CocoAnnotation& a) {
  const std::string line = annotation_line(image_id, a);
  annotations_out_ << separator(annotations_ == 0) << line;
  last_annotation_ = a.id;
  ++annotations_;
}

void CocoWriter::add_image(std::int64_t image_id, const std::string& file_name, std::uint32_t width,
                           std::uint32_t height, const std::vector<CocoAnnotation>& annotations) {
  check_open("add_image");
  const std::string where = path_.string() + ": image " + std::to_string(image_id) + ": ";
  if (images_ > 0 && image_id <= last_image_)
    throw std::invalid_argument(where + "comes after image " + std::to_string(last_image_) +
                                " (image ids must increase)");
  if (file_name.empty()) throw std::invalid_argument(where + "empty file_name");
  std::int64_t last = last_annotation_;
  for (std::size_t i = 0; i < annotations.size(); ++i) {
    const CocoAnnotation& a = annotations[i];
    const std::string problem = annotation_problem(a, width, height);
    if (!problem.empty()) throw std::invalid_argument(where + "annotation " + std::to_string(a.id) + ": " + problem);
    if ((annotations_ > 0 || i > 0) && a.id <= last)
      throw std::invalid_argument(where + "annotation " + std::to_string(a.id) + ": comes after annotation " +
                                  std::to_string(last) + " (annotation ids must increase)");
    last = a.id;
  }
  write_image(image_id, file_name, width, height);
  for (const CocoAnnotation& a : annotations) write_annotation(image_id, a);
  check_streams();
}

void CocoWriter::finish() {
  check_open("finish");
  finished_ = true;  // whatever happens now, the temporaries go
  try {
    check_not_there();
    images_out_ << "\n" << kListClose << "\n" << kAnnotationsOpen;
    images_out_.close();
    annotations_out_ << "\n" << kFileClose << "\n";
    annotations_out_.close();
    if (images_out_.fail() || annotations_out_.fail())
      throw OutputError(path_.string() + ": cannot write its temporary file: " + std::strerror(errno ? errno : EIO));
    write_atomically(path_, [&](const fs::path& tmp) {
      // The images' temporary becomes the file's; the annotations follow them.
      std::error_code ec;
      fs::rename(images_tmp_, tmp, ec);
      if (ec) throw OutputError(path_.string() + ": cannot rename its temporary file: " + ec.message());
      images_tmp_.clear();
      std::ofstream out(tmp, std::ios::binary | std::ios::app);
      std::ifstream in(annotations_tmp_, std::ios::binary);
      errno = 0;
      if (out && in) out << in.rdbuf();
      out.flush();
      if (!out || !in || in.bad())
        throw OutputError(path_.string() + ": cannot write: " + std::strerror(errno ? errno : EIO));
    });
  } catch (...) {
    remove_temporaries();
    throw;
  }
  remove_temporaries();
}

// ---------------------------------------------------------------------------
// Shards

std::vector<CocoShard> coco_shards_in(const fs::path& dir, const std::string& stem) {
  static const std::regex range(R"((|-?[0-9]{1,18})-(|-?[0-9]{1,18})\.json)");
  const std::string prefix = stem + "_frames_";
  std::vector<CocoShard> shards;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    std::smatch m;
    if (name.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string rest = name.substr(prefix.size());
    if (!std::regex_match(rest, m, range)) continue;
    const std::int64_t lo = std::numeric_limits<std::int64_t>::min(), hi = std::numeric_limits<std::int64_t>::max();
    shards.push_back(
        {it->path(), m[1].length() ? std::stoll(m[1].str()) : lo, m[2].length() ? std::stoll(m[2].str()) : hi});
  }
  std::sort(shards.begin(), shards.end(), [](const CocoShard& a, const CocoShard& b) {
    return a.first != b.first ? a.first < b.first : a.last != b.last ? a.last < b.last : a.path < b.path;
  });
  return shards;
}

namespace {

std::string bound_text(std::int64_t v) {
  return v == std::numeric_limits<std::int64_t>::min() || v == std::numeric_limits<std::int64_t>::max()
             ? std::string()
             : std::to_string(v);
}
std::string range_text(const CocoShard& s) { return bound_text(s.first) + "-" + bound_text(s.last); }

// A shard read one line at a time, each error an InputError naming it and the line.
class ShardLines {
 public:
  explicit ShardLines(const CocoShard& shard) : shard_(shard), in_(shard.path, std::ios::binary) {
    if (!in_) throw InputError(shard.path.string(), "", std::string("cannot read: ") + std::strerror(errno));
  }

  [[noreturn]] void fail(const std::string& message) const {
    throw InputError(shard_.path.string(), "line " + std::to_string(line_number_), message);
  }

  // The next line; `within` says what a file ending there was cut in.
  const std::string& next(const char* within) {
    if (!std::getline(in_, line_)) {
      ++line_number_;
      fail(std::string("the file ends within ") + within + " (cut short?)");
    }
    ++line_number_;
    return line_;
  }

  void expect(const std::string& text, const char* within) {
    if (next(within) != text) fail("\"" + text + "\" expected (not a file sonar-render wrote?)");
  }

  // The elements of a list whose "[" was the last line, up to its closing line.
  template <class F>
  void elements(const char* list, const std::string& close, F&& each) {
    bool more = true;  // an element may come
    std::size_t n = 0;
    while (true) {
      const std::string& line = next(list);
      if (line == close) {
        if (n > 0 && more) fail(std::string("the ") + list + " end with a comma");
        return;
      }
      if (!more) fail(std::string("a comma is missing after the element before, in the ") + list);
      more = !line.empty() && line.back() == ',';
      const json value = json::parse(more ? line.substr(0, line.size() - 1) : line, nullptr, false);
      if ((value.is_discarded() || !value.is_object()) && in_.eof())
        fail(std::string("the file ends within the ") + list + " (cut short?)");
      if (value.is_discarded() || !value.is_object())
        fail(std::string("not an element of the ") + list + " (one JSON object a line)");
      each(value);
      ++n;
    }
  }

  void expect_end() {
    if (std::getline(in_, line_) || !in_.eof()) {
      ++line_number_;
      fail("text after the end of the file's JSON");
    }
  }

  // A field's value, checked; the error names the field.
  const json& field(const json& object, const char* key, json::value_t type, const char* kind) const {
    const auto it = object.find(key);
    if (it == object.end()) fail(std::string("field ") + key + ": missing");
    const bool ok = type == json::value_t::number_unsigned  ? it->is_number_unsigned()
                    : type == json::value_t::number_integer ? it->is_number_integer()
                                                            : it->type() == type;
    if (!ok) fail(std::string("field ") + key + ": " + kind + " expected");
    return *it;
  }
  std::int64_t integer(const json& o, const char* key) const {
    return field(o, key, json::value_t::number_integer, "an integer").get<std::int64_t>();
  }
  std::uint32_t count(const json& o, const char* key, const json* value = nullptr) const {
    const json& v = value ? *value : field(o, key, json::value_t::number_unsigned, "a whole number");
    if (!v.is_number_unsigned() || v.get<std::uint64_t>() > kMaxPixels)
      fail(std::string("field ") + key + ": a whole number of pixels expected");
    return v.get<std::uint32_t>();
  }
  std::string text(const json& o, const char* key) const {
    return field(o, key, json::value_t::string, "a string").get<std::string>();
  }

  const CocoShard& shard() const { return shard_; }

 private:
  const CocoShard& shard_;
  std::ifstream in_;
  std::string line_;
  std::size_t line_number_ = 0;
};

struct ShardHead {
  json info;
  std::vector<CocoCategory> categories;
};

ShardHead read_head(ShardLines& in) {
  ShardHead head;
  const std::string& first = in.next("its info");
  const std::string open = "{\"info\": ";
  if (first.compare(0, open.size(), open) != 0 || first.size() < open.size() + 1 || first.back() != ',')
    in.fail("{\"info\": {...}, expected (not a file sonar-render wrote?)");
  head.info = json::parse(first.substr(open.size(), first.size() - open.size() - 1), nullptr, false);
  if (!head.info.is_object()) in.fail("field info: a JSON object expected");
  in.expect(kCategoriesOpen, "its categories");
  in.elements("categories", kListClose, [&](const json& c) {
    const std::int64_t id = in.integer(c, "id");
    if (id < 1 || id > 65535) in.fail("field id: a category id in 1..65535 expected");
    head.categories.push_back({static_cast<int>(id), in.text(c, "name")});
  });
  return head;
}

}  // namespace

std::size_t merge_coco_shards(const std::vector<CocoShard>& given, const fs::path& out, bool overwrite) {
  if (given.empty()) throw OutputError(out.string() + ": no shards to merge");
  std::vector<CocoShard> shards = given;
  std::sort(shards.begin(), shards.end(), [](const CocoShard& a, const CocoShard& b) {
    return a.first != b.first ? a.first < b.first : a.last < b.last;
  });
  for (std::size_t i = 1; i < shards.size(); ++i)
    if (shards[i].first < shards[i - 1].last)
      throw OutputError(shards[i].path.string() + ": frames " + range_text(shards[i]) + " overlap " +
                        shards[i - 1].path.filename().string() + "'s " + range_text(shards[i - 1]));

  std::optional<CocoWriter> writer;
  std::optional<ShardHead> first_head;
  for (const CocoShard& shard : shards) {
    ShardLines in(shard);
    ShardHead head = read_head(in);
    if (!writer) {
      try {
        writer.emplace(out, head.info, head.categories, overwrite);
      } catch (const std::invalid_argument& e) {
        throw InputError(shard.path.string(), "field categories", e.what());
      }
      first_head = std::move(head);
    } else {
      const std::string first_name = shards.front().path.filename().string();
      if (head.info != first_head->info)
        throw InputError(shard.path.string(), "field info", "differs from " + first_name + "'s");
      const bool same =
          head.categories.size() == first_head->categories.size() &&
          std::equal(head.categories.begin(), head.categories.end(), first_head->categories.begin(),
                     [](const CocoCategory& a, const CocoCategory& b) { return a.id == b.id && a.name == b.name; });
      if (!same)
        throw InputError(shard.path.string(), "field categories",
                         "differ from " + first_name + "'s (shards of one dataset must be rendered alike)");
    }

    struct Image {
      std::int64_t id;
      std::uint32_t width, height;
    };
    std::vector<Image> images;  // this shard's, for its annotations
    in.expect(kImagesOpen, "its images");
    in.elements("images", kListClose, [&](const json& o) {
      const Image im{in.integer(o, "id"), in.count(o, "width"), in.count(o, "height")};
      if (im.id < shard.first || im.id >= shard.last)
        in.fail("image " + std::to_string(im.id) + ": outside the shard's frames " + range_text(shard));
      if (!images.empty() && im.id <= images.back().id)
        in.fail("image " + std::to_string(im.id) + ": comes after image " + std::to_string(images.back().id) +
                " (image ids must increase)");
      writer->write_image(im.id, in.text(o, "file_name"), im.width, im.height);
      images.push_back(im);
    });

    std::size_t cursor = 0;
    in.expect(kAnnotationsOpen, "its annotations");
    in.elements("annotations", kFileClose, [&](const json& o) {
      CocoAnnotation a;
      a.id = in.integer(o, "id");
      const std::int64_t image_id = in.integer(o, "image_id");
      a.category_id = static_cast<int>(std::clamp<std::int64_t>(in.integer(o, "category_id"), -1, 65536));
      const json& box = in.field(o, "bbox", json::value_t::array, "[x, y, w, h]");
      std::uint32_t b[4];
      for (std::size_t k = 0; k < 4; ++k) {
        const bool whole =
            box.size() == 4 && box[k].is_number() && box[k].get<double>() >= 0 &&
            box[k].get<double>() <= static_cast<double>(kMaxPixels) &&
            box[k].get<double>() == static_cast<double>(static_cast<std::uint64_t>(box[k].get<double>()));
        if (!whole) in.fail("field bbox: [x, y, w, h] in whole pixels expected");
        b[k] = static_cast<std::uint32_t>(box[k].get<double>());
      }
      a.bbox = {b[0], b[1], b[2], b[3]};
      a.area = in.count(o, "area");
      const json& seg = in.field(o, "segmentation", json::value_t::object, "an RLE object");
      const json& size = in.field(seg, "size", json::value_t::array, "[height, width]");
      if (size.size() != 2) in.fail("field size: [height, width] expected");
      a.mask.height = in.count(seg, "size", &size[0]);
      a.mask.width = in.count(seg, "size", &size[1]);
      try {
        a.mask.counts = rle_from_string(in.text(seg, "counts"));
      } catch (const std::invalid_argument& e) {
        in.fail(std::string("field counts: ") + e.what());
      }
      if (in.integer(o, "iscrowd") != 0) in.fail("field iscrowd: 0 expected");
      while (cursor < images.size() && images[cursor].id < image_id) ++cursor;
      if (cursor == images.size() || images[cursor].id != image_id)
        in.fail("annotation " + std::to_string(a.id) + ": image_id " + std::to_string(image_id) +
                " is not one of the shard's images, after the annotations of the image before");
      if (writer->annotations() > 0 && a.id <= writer->last_annotation_)
        in.fail("annotation " + std::to_string(a.id) + ": comes after annotation " +
                std::to_string(writer->last_annotation_) + " (annotation ids must increase)");
      const std::string problem = writer->annotation_problem(a, images[cursor].width, images[cursor].height);
      if (!problem.empty()) in.fail("annotation " + std::to_string(a.id) + ": " + problem);
      writer->write_annotation(image_id, a);
    });
    in.expect_end();
    writer->check_streams();
  }
  writer->finish();
  return writer->images();
}

}  // namespace sonar
