#pragma once
// The dataset's COCO detection files (coco_polar.json, coco_fan.json):
// masks as COCO compressed RLE, the streaming writer (memory flat in the
// image count) and the merge of the shards that --frames A:B runs write.
//
// The file's text, one element a line, keys in this order (the same inputs
// give the same bytes; every number is an integer of pixels, bbox printed
// with ".0" as COCO's floats, area as the integer pixel count):
//
//   {"info": {"description":"...","version":"..."},
//   "categories": [
//   {"id": 1, "name": "barrel", "supercategory": "object"},
//   {"id": 2, "name": "cannon", "supercategory": "object"}
//   ],
//   "images": [
//   {"id": 7, "width": 96, "height": 512, "file_name": "frame_000007.png"},
//   {"id": 8, "width": 96, "height": 512, "file_name": "frame_000008.png"}
//   ],
//   "annotations": [
//   {"id": 458753, "image_id": 7, "category_id": 1, "bbox": [3.0, 10.0, 4.0, 7.0], "area": 21, ...
//    ... "segmentation": {"size": [512, 96], "counts": "..."}, "iscrowd": 0}
//   ]}
//
// An annotation is one line. "info" is the caller's object as nlohmann
// dumps it (keys sorted, no spaces); the catalogue comes before the images
// so that a streaming reader has it first. Images come in increasing id,
// annotations in increasing id and in their images' order. An empty list
// is "[" and "]" on two lines.
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace sonar {

// A binary mask of height rows x width columns as COCO's RLE: the lengths of
// its runs in column-major order (down the first column, then the next),
// alternating unset and set and starting with the unset run (0 when the
// first pixel is set). As pycocotools' mask.encode gives them: no other run
// is empty, and the last run is the last pixel's (an all-unset mask is one
// run, a 0 x 0 mask the single run 0).
struct RleMask {
  std::uint32_t height = 0, width = 0;
  std::vector<std::uint32_t> counts;
  bool operator==(const RleMask& o) const { return height == o.height && width == o.width && counts == o.counts; }
};

// Encodes a row-major mask (mask[row * width + col], nonzero = set).
// Throws std::invalid_argument when height * width does not fit 32 bits.
RleMask rle_encode(const std::uint8_t* mask, std::uint32_t height, std::uint32_t width);
// The row-major 0/1 mask again. Throws std::invalid_argument when the runs
// do not add up to height * width.
std::vector<std::uint8_t> rle_decode(const RleMask& rle);

// COCO's compressed "counts" string (pycocotools' rleToString): each count,
// less the count two before it from the fourth on, in 5-bit groups, least
// significant first, each group + 48 as a character with 0x20 set when more
// follow (signed: the last group's 0x10 bit is the sign).
std::string rle_to_string(const std::vector<std::uint32_t>& counts);
// The counts again (rleFrString). Throws std::invalid_argument (saying at
// which character) for a character outside '0'..'o', a string ending within
// a count, or a count outside 0..2^32-1.
std::vector<std::uint32_t> rle_from_string(const std::string& counts);

// A box in COCO's convention: x = first column, y = first row, w and h the
// inclusive extents + 1; all 0 for an empty mask.
struct CocoBox {
  std::uint32_t x = 0, y = 0, w = 0, h = 0;
  bool operator==(const CocoBox& o) const { return x == o.x && y == o.y && w == o.w && h == o.h; }
};
// Set pixels of the mask.
std::uint64_t rle_area(const RleMask& rle);
// The set pixels' extent (pycocotools' toBbox).
CocoBox rle_bbox(const RleMask& rle);

struct CocoCategory {
  int id = 0;  // 1..65535, unique in the catalogue
  std::string name;
};

struct CocoAnnotation {
  std::int64_t id = 0;     // unique in the file: frame * 65536 + instance id
  int category_id = 0;     // one of the catalogue's
  CocoBox bbox;            // rle_bbox(mask)
  std::uint64_t area = 0;  // rle_area(mask), > 0
  RleMask mask;            // the image's size
};

// The annotations of one image from its 16-bit instance mask (row-major,
// height rows x width columns, 0 = background): one per instance present,
// in increasing instance id, with id = image_id * 65536 + instance,
// category_id = category_of[instance], bbox, area and mask (instances ==
// instance). Throws std::invalid_argument when instances' size is not
// height * width, or an instance present has no category (past the end of
// category_of, or 0 there).
std::vector<CocoAnnotation> annotations_from_instances(const std::vector<std::uint16_t>& instances,
                                                       std::uint32_t height, std::uint32_t width, std::int64_t image_id,
                                                       const std::vector<int>& category_of);

// A shard's file name, "<stem>_frames_<A>-<B>.json", read: the frames
// first <= f < last it holds (an empty bound, as --frames A: or :B writes
// it, is the lowest or highest int64).
struct CocoShard {
  std::filesystem::path path;
  std::int64_t first = 0, last = 0;
};

// Writes a COCO file one image at a time: the images go to a temporary file
// in the output's folder, the annotations to a second one, and finish()
// joins them under the temporary name write_atomically gives and renames it
// into place. Until then nothing is under the output's name; a writer
// destroyed unfinished (an exception, an interrupted run) removes its
// temporaries, and the names of those a killed process leaves are
// atomic_file's, so remove_stale_temp_files() finds them. One thread at a
// time; it holds nothing of an image once added (memory flat in the count).
// `info` must be the same for every shard of a dataset (no frame range, no
// date): the merge checks it.
class CocoWriter {
 public:
  // Throws OutputError naming `path` when it exists and !overwrite, or when
  // the temporaries cannot be created; std::invalid_argument when the
  // categories' ids are not unique and in 1..65535 or a name is empty, or
  // info is not a JSON object.
  CocoWriter(const std::filesystem::path& path, const nlohmann::json& info, std::vector<CocoCategory> categories,
             bool overwrite = false);
  ~CocoWriter();
  CocoWriter(const CocoWriter&) = delete;
  CocoWriter& operator=(const CocoWriter&) = delete;

  // Appends an image and its annotations. Image ids must increase from one
  // call to the next, and so must annotation ids; an annotation's category
  // must be in the catalogue, its mask the image's size, its area and bbox
  // its mask's. Breaking any of that throws std::invalid_argument naming
  // the file, image and annotation (and the file stays as it was).
  // Throws OutputError when a temporary cannot be written.
  void add_image(std::int64_t image_id, const std::string& file_name, std::uint32_t width, std::uint32_t height,
                 const std::vector<CocoAnnotation>& annotations);
  // Writes the file. Throws OutputError (nothing is left under `path` or in
  // temporaries) when it cannot, or when `path` appeared meanwhile and
  // !overwrite. Calling add_image or finish after it throws std::logic_error.
  void finish();

  const std::filesystem::path& path() const { return path_; }
  std::size_t images() const { return images_; }
  std::size_t annotations() const { return annotations_; }

 private:
  friend std::size_t merge_coco_shards(const std::vector<CocoShard>&, const std::filesystem::path&, bool);
  // What is wrong with an annotation of a width x height image; empty when nothing.
  std::string annotation_problem(const CocoAnnotation& a, std::uint32_t width, std::uint32_t height) const;
  // Append, checking only that ids increase.
  void write_image(std::int64_t image_id, const std::string& file_name, std::uint32_t width, std::uint32_t height);
  void write_annotation(std::int64_t image_id, const CocoAnnotation& a);
  void check_streams();
  void check_not_there() const;
  void check_open(const char* call) const;
  void remove_temporaries() noexcept;

  std::filesystem::path path_;
  bool overwrite_ = false;
  std::vector<int> category_ids_;  // sorted
  std::filesystem::path images_tmp_, annotations_tmp_;
  std::ofstream images_out_, annotations_out_;
  std::size_t images_ = 0, annotations_ = 0;
  std::int64_t last_image_ = std::numeric_limits<std::int64_t>::min();
  std::int64_t last_annotation_ = std::numeric_limits<std::int64_t>::min();
  bool finished_ = false;
};

// The shards of `stem` ("coco_polar") in `dir`, by first frame.
std::vector<CocoShard> coco_shards_in(const std::filesystem::path& dir, const std::string& stem);

// Writes `out` (atomically) with every image and annotation of the shards,
// in frame order: the bytes one CocoWriter given all their images would
// have written. Each shard must be such a writer's file, its images within
// the range its name gives; their ranges must not overlap and their info
// and categories must be equal. Throws InputError naming the shard, with
// the line or field at fault (a shard cut short, an element that does not
// parse, an image outside its range), or OutputError when `out` exists
// and !overwrite, there are no shards, or ranges overlap (naming both).
// Gaps between ranges are not checked (the manifests' merge checks that
// every frame landed). Reads one line at a time: memory is flat in the
// image count but for 16 bytes an image of the shard being read. Returns
// the images merged.
std::size_t merge_coco_shards(const std::vector<CocoShard>& shards, const std::filesystem::path& out, bool overwrite);

}  // namespace sonar
