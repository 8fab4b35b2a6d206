// quatfeat-fuzz-colmap: the COLMAP model reader on arbitrary bytes. The first byte picks the
// file (cameras, images, points3D, rigs or frames) and the format (text or binary); the rest
// is the file. Only ColmapParseError may escape parsing. What parses is written back in its
// own format and must parse to the same model (compared as binary bytes, which is bit-exact)
// and write to the same content again; written in the other format it must also read back
// the same, unless the text format cannot hold it (an image name from a binary file).
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "bundle_adjustment/colmap_model.hpp"
#include "fuzz_check.hpp"

namespace {

namespace colmap = quatfeat::bundle_adjustment::colmap;
using quatfeat::fuzz::require;

constexpr const char* kKinds[] = {"cameras", "images", "points3D", "rigs", "frames"};

colmap::Model parse(const char* kind, const std::string& content, colmap::Format format) {
  colmap::Model model;
  colmap::parseModelFile(kind, content, format == colmap::Format::kText ? "fuzz.txt" : "fuzz.bin",
                         format, &model);
  return model;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const char* kind = kKinds[data[0] % 5];
  const colmap::Format format =
      (data[0] / 5) % 2 == 0 ? colmap::Format::kText : colmap::Format::kBinary;
  const std::string content(reinterpret_cast<const char*>(data + 1), size - 1);
  colmap::Model model;
  try {
    model = parse(kind, content, format);
  } catch (const colmap::ColmapParseError&) {
    return 0;
  }
  try {
    colmap::validateModel(model, "fuzz");  // one file alone: references may dangle
  } catch (const colmap::ColmapParseError&) {
  }
  const std::string bytes = colmap::formatModelFile(kind, model, colmap::Format::kBinary);
  const std::string same = colmap::formatModelFile(kind, model, format);
  const colmap::Model back = parse(kind, same, format);
  require(colmap::formatModelFile(kind, back, format) == same, "writing is idempotent");
  require(colmap::formatModelFile(kind, back, colmap::Format::kBinary) == bytes,
          "a written file reads back bit for bit");
  const colmap::Format other =
      format == colmap::Format::kText ? colmap::Format::kBinary : colmap::Format::kText;
  std::string converted;
  try {
    converted = colmap::formatModelFile(kind, model, other);
  } catch (const std::invalid_argument&) {
    require(other == colmap::Format::kText, "only text refuses what parsed (an image name)");
    return 0;
  }
  require(colmap::formatModelFile(kind, parse(kind, converted, other), colmap::Format::kBinary) ==
              bytes,
          "the other format reads back bit for bit");
  return 0;
}
