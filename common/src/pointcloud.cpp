#include "foothold/common/pointcloud.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "foothold/common/validate.hpp"

namespace foothold {

const std::vector<float>* PointCloud::channel(const std::string& name) const {
  for (std::size_t c = 0; c < channel_names.size(); ++c) {
    if (channel_names[c] == name) return &channels[c];
  }
  return nullptr;
}

std::vector<float>& PointCloud::add_channel(const std::string& name) {
  for (std::size_t c = 0; c < channel_names.size(); ++c) {
    if (channel_names[c] == name) return channels[c];
  }
  channel_names.push_back(name);
  channels.emplace_back(points.size(), 0.0f);
  return channels.back();
}

void PointCloud::push_back(const Eigen::Vector3f& p, std::initializer_list<float> channel_values) {
  points.push_back(p);
  auto value = channel_values.begin();
  for (auto& ch : channels) {
    ch.push_back(value != channel_values.end() ? *value++ : 0.0f);
  }
}

void PointCloud::clear() {
  points.clear();
  for (auto& ch : channels) ch.clear();
}

PointCloud from_lcm(const bot_core::pointcloud_t& msg, std::size_t max_points) {
  require_count(msg.n_points, static_cast<int64_t>(max_points), "n_points");
  require_size(msg.points.size(), static_cast<std::size_t>(msg.n_points), "points");
  require_count(msg.n_channels, 64, "n_channels");
  require_size(msg.channel_names.size(), static_cast<std::size_t>(msg.n_channels), "channel_names");
  require_size(msg.channels.size(), static_cast<std::size_t>(msg.n_channels), "channels");
  PointCloud cloud;
  cloud.utime = msg.utime;
  cloud.frame_id = msg.frame_id;
  cloud.points.resize(msg.points.size());
  for (std::size_t i = 0; i < msg.points.size(); ++i) {
    const auto& p = msg.points[i];
    require_size(p.size(), 3, "points[i]");
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) {
      throw InvalidInput("points[" + std::to_string(i) + "] is not finite");
    }
    cloud.points[i] = Eigen::Vector3f(p[0], p[1], p[2]);
  }
  cloud.channel_names = msg.channel_names;
  cloud.channels.resize(msg.channels.size());
  for (std::size_t c = 0; c < msg.channels.size(); ++c) {
    require_size(msg.channels[c].size(), msg.points.size(), "channels[c]");
    cloud.channels[c] = msg.channels[c];
  }
  return cloud;
}

bot_core::pointcloud_t to_lcm(const PointCloud& cloud, int32_t seq) {
  bot_core::pointcloud_t msg;
  msg.utime = cloud.utime;
  msg.seq = seq;
  msg.frame_id = cloud.frame_id;
  msg.n_points = static_cast<int32_t>(cloud.points.size());
  msg.points.resize(cloud.points.size());
  for (std::size_t i = 0; i < cloud.points.size(); ++i) {
    msg.points[i] = {cloud.points[i].x(), cloud.points[i].y(), cloud.points[i].z()};
  }
  msg.n_channels = static_cast<int32_t>(cloud.channels.size());
  msg.channel_names = cloud.channel_names;
  msg.channels = cloud.channels;
  return msg;
}

// PCD files are read and written here without PCL, so that a program that only reads clouds
// does not load PCL and VTK (about 150 shared libraries, most of a one-shot tool's run time).
// Format: PCL's PCD v0.7 (pointclouds.org/documentation/tutorials/pcd_file_format.html): an
// ASCII header, then the points as text, as packed little-endian records, or LZF-compressed
// with each field's values stored contiguously.
namespace {

struct PcdField {
  std::string name;
  int size = 0;    // bytes per element
  char type = 0;   // 'F', 'I' or 'U'
  int count = 1;   // elements
  std::size_t offset = 0;  // within a packed record
};

struct PcdHeader {
  std::vector<PcdField> fields;
  std::size_t width = 0, height = 1, points = 0;
  bool has_points = false;
  std::string data;  // ascii, binary, binary_compressed
  std::size_t record_size = 0;
};

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw std::runtime_error(path + ": " + what);
}

std::vector<std::string> split_words(const std::string& line) {
  std::vector<std::string> words;
  std::istringstream in(line);
  for (std::string word; in >> word;) words.push_back(word);
  return words;
}

std::size_t parse_size(const std::string& path, const std::string& key, const std::string& text) {
  std::size_t value = 0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (ec != std::errc() || ptr != end) fail(path, "header " + key + ": '" + text + "' is not a non-negative integer");
  return value;
}

// Parses the header from `bytes`; *data_start is the offset of the first data byte.
PcdHeader parse_header(const std::string& path, const std::string& bytes, std::size_t* data_start) {
  PcdHeader header;
  std::vector<std::string> sizes, types, counts;
  std::size_t pos = 0;
  bool have_width = false;
  while (header.data.empty()) {
    if (pos >= bytes.size()) fail(path, "not a PCD file (no DATA line in the header)");
    std::size_t eol = bytes.find('\n', pos);
    if (eol == std::string::npos) eol = bytes.size();
    std::string line = bytes.substr(pos, eol - pos);
    pos = std::min(bytes.size(), eol + 1);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::vector<std::string> words = split_words(line);
    if (words.empty() || words[0][0] == '#') continue;
    const std::string& key = words[0];
    const std::vector<std::string> values(words.begin() + 1, words.end());
    if (key == "VERSION" || key == "VIEWPOINT") continue;
    if (key == "FIELDS" || key == "COLUMNS") {
      for (const std::string& name : values) header.fields.push_back(PcdField{name});
    } else if (key == "SIZE") {
      sizes = values;
    } else if (key == "TYPE") {
      types = values;
    } else if (key == "COUNT") {
      counts = values;
    } else if (key == "WIDTH" && values.size() == 1) {
      header.width = parse_size(path, key, values[0]);
      have_width = true;
    } else if (key == "HEIGHT" && values.size() == 1) {
      header.height = parse_size(path, key, values[0]);
    } else if (key == "POINTS" && values.size() == 1) {
      header.points = parse_size(path, key, values[0]);
      header.has_points = true;
    } else if (key == "DATA" && values.size() == 1) {
      header.data = values[0];
      std::transform(header.data.begin(), header.data.end(), header.data.begin(),
                     [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
      if (header.data != "ascii" && header.data != "binary" && header.data != "binary_compressed") {
        fail(path, "header DATA: unknown encoding '" + values[0] + "'");
      }
    } else {
      fail(path, "not a PCD file (header line '" + line + "')");
    }
  }
  *data_start = pos;
  if (header.fields.empty()) fail(path, "header FIELDS is missing");
  if (sizes.size() != header.fields.size()) fail(path, "header SIZE does not have one entry per field");
  if (types.size() != header.fields.size()) fail(path, "header TYPE does not have one entry per field");
  if (!counts.empty() && counts.size() != header.fields.size()) fail(path, "header COUNT does not have one entry per field");
  if (!have_width) fail(path, "header WIDTH is missing");
  std::size_t offset = 0;
  for (std::size_t f = 0; f < header.fields.size(); ++f) {
    PcdField& field = header.fields[f];
    field.size = static_cast<int>(parse_size(path, "SIZE", sizes[f]));
    field.type = types[f].size() == 1 ? types[f][0] : '?';
    field.count = counts.empty() ? 1 : static_cast<int>(parse_size(path, "COUNT", counts[f]));
    const bool valid = (field.type == 'F' && (field.size == 4 || field.size == 8)) ||
                       ((field.type == 'I' || field.type == 'U') &&
                        (field.size == 1 || field.size == 2 || field.size == 4 || field.size == 8));
    if (!valid) fail(path, "field '" + field.name + "': unsupported TYPE " + types[f] + " with SIZE " + sizes[f]);
    if (field.count < 1 || field.count > 1 << 20) fail(path, "field '" + field.name + "': COUNT " + counts[f] + " is out of range");
    field.offset = offset;
    offset += static_cast<std::size_t>(field.size) * static_cast<std::size_t>(field.count);
  }
  header.record_size = offset;
  if (header.height != 0 && header.width > std::numeric_limits<std::size_t>::max() / header.height) {
    fail(path, "header WIDTH x HEIGHT overflows");
  }
  const std::size_t declared = header.width * header.height;
  if (header.has_points && header.points != declared) {
    fail(path, "header POINTS (" + std::to_string(header.points) + ") is not WIDTH x HEIGHT (" +
                   std::to_string(declared) + ")");
  }
  header.points = declared;
  return header;
}

// One element of a field as float (little-endian, as PCL writes on every platform it runs on).
float element_as_float(const unsigned char* at, char type, int size) {
  auto load = [at](auto value) {
    std::memcpy(&value, at, sizeof value);
    return value;
  };
  switch (type) {
    case 'F': return size == 4 ? load(float{}) : static_cast<float>(load(double{}));
    case 'I':
      switch (size) {
        case 1: return load(int8_t{});
        case 2: return load(int16_t{});
        case 4: return static_cast<float>(load(int32_t{}));
        default: return static_cast<float>(load(int64_t{}));
      }
    default:
      switch (size) {
        case 1: return load(uint8_t{});
        case 2: return load(uint16_t{});
        case 4: return static_cast<float>(load(uint32_t{}));
        default: return static_cast<float>(load(uint64_t{}));
      }
  }
}

// LZF (liblzf's format, which PCL uses): a control byte below 32 starts a run of that many
// plus one literal bytes; otherwise its top 3 bits (7: plus the next byte) plus 2 give the
// length of a copy from earlier output, at a distance of its low 5 bits, the next byte and
// one. Throws on a stream that runs past either buffer.
void lzf_decompress(const std::string& path, const unsigned char* in, std::size_t in_size, unsigned char* out,
                    std::size_t out_size) {
  const unsigned char* const in_end = in + in_size;
  unsigned char* op = out;
  unsigned char* const out_end = out + out_size;
  auto corrupt = [&]() { fail(path, "binary_compressed data is corrupt"); };
  while (in < in_end) {
    const unsigned ctrl = *in++;
    if (ctrl < 32) {
      const std::size_t length = ctrl + 1;
      if (static_cast<std::size_t>(in_end - in) < length || static_cast<std::size_t>(out_end - op) < length) corrupt();
      std::memcpy(op, in, length);
      op += length;
      in += length;
      continue;
    }
    std::size_t length = ctrl >> 5;
    if (length == 7) {
      if (in >= in_end) corrupt();
      length += *in++;
    }
    length += 2;
    if (in >= in_end) corrupt();
    const std::size_t distance = ((ctrl & 0x1f) << 8) + *in++ + 1;
    if (distance > static_cast<std::size_t>(op - out) || static_cast<std::size_t>(out_end - op) < length) corrupt();
    const unsigned char* ref = op - distance;
    for (std::size_t b = 0; b < length; ++b) *op++ = *ref++;  // the copy may overlap its source
  }
  if (op != out_end) corrupt();
}

}  // namespace

PointCloud read_pcd(const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  if (!file) fail(path, "cannot open PCD file");
  std::string bytes((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  if (file.bad()) fail(path, "cannot read PCD file");
  std::size_t data_start = 0;
  const PcdHeader header = parse_header(path, bytes, &data_start);

  const PcdField* axes[3] = {nullptr, nullptr, nullptr};
  std::vector<const PcdField*> extra;
  for (const PcdField& field : header.fields) {
    if (field.name == "x") axes[0] = &field;
    else if (field.name == "y") axes[1] = &field;
    else if (field.name == "z") axes[2] = &field;
    else if (field.name != "_" && !field.name.empty()) extra.push_back(&field);
  }
  const char* axis_names[3] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a) {
    if (!axes[a]) fail(path, std::string("field '") + axis_names[a] + "' is missing");
    if (axes[a]->type != 'F') fail(path, std::string("field '") + axis_names[a] + "' is not a float type");
  }
  const std::size_t n = header.points;
  const std::size_t available = bytes.size() - data_start;
  auto too_short = [&]() {
    fail(path, "data is shorter than its header declares (" + std::to_string(n) + " points)");
  };

  // Every encoding is brought to packed records, then converted in one place.
  std::vector<unsigned char> records;
  const unsigned char* data = reinterpret_cast<const unsigned char*>(bytes.data()) + data_start;
  if (header.data == "binary") {
    if (header.record_size != 0 && available / header.record_size < n) too_short();
  } else if (header.data == "binary_compressed") {
    if (available < 8) too_short();
    uint32_t compressed = 0, uncompressed = 0;
    std::memcpy(&compressed, data, 4);
    std::memcpy(&uncompressed, data + 4, 4);
    if (compressed > available - 8) too_short();
    if (n > 0xFFFFFFFFull / header.record_size) fail(path, "header declares more points than binary_compressed can hold");
    // An LZF back-reference of 3 bytes yields at most 264: a larger claim is corrupt, and would
    // only make us allocate memory for it.
    if (uncompressed > 88ull * compressed + 64) fail(path, "binary_compressed data is corrupt");
    if (static_cast<uint64_t>(uncompressed) != static_cast<uint64_t>(n) * header.record_size) {
      fail(path, "binary_compressed data holds " + std::to_string(uncompressed) + " bytes, not the " +
                     std::to_string(n * header.record_size) + " its header declares");
    }
    std::vector<unsigned char> by_field(uncompressed);
    lzf_decompress(path, data + 8, compressed, by_field.data(), by_field.size());
    // Each field's values are stored together, point after point: interleave them.
    records.resize(uncompressed);
    std::size_t field_start = 0;
    for (const PcdField& field : header.fields) {
      const std::size_t bytes_per_point = static_cast<std::size_t>(field.size) * field.count;
      for (std::size_t i = 0; i < n; ++i) {
        std::memcpy(&records[i * header.record_size + field.offset], &by_field[field_start + i * bytes_per_point],
                    bytes_per_point);
      }
      field_start += bytes_per_point * n;
    }
    data = records.data();
  } else {
    // ascii: one point a line, each element as text; stored back into packed records.
    // Each element takes at least two characters: this bounds the memory a header can claim.
    std::size_t elements_per_point = 0;
    for (const PcdField& field : header.fields) elements_per_point += static_cast<std::size_t>(field.count);
    if (n > available / (2 * elements_per_point)) too_short();
    records.resize(n * header.record_size);
    const char* at = bytes.data() + data_start;
    const char* const end = bytes.data() + bytes.size();
    for (std::size_t i = 0; i < n; ++i) {
      for (const PcdField& field : header.fields) {
        for (int e = 0; e < field.count; ++e) {
          while (at < end && std::isspace(static_cast<unsigned char>(*at))) ++at;
          if (at == end) too_short();
          double value = 0;
          const auto [next, ec] = std::from_chars(at, end, value);  // reads nan, -nan and inf too
          if (ec == std::errc::result_out_of_range) {
            value = std::numeric_limits<double>::infinity();
          } else if (ec != std::errc() || (next != end && !std::isspace(static_cast<unsigned char>(*next)))) {
            fail(path, "point " + std::to_string(i) + ", field '" + field.name + "': not a number");
          }
          at = next;
          unsigned char* slot = &records[i * header.record_size + field.offset + static_cast<std::size_t>(e) * field.size];
          if (field.type == 'F' && field.size == 4) {
            const float f = static_cast<float>(value);
            std::memcpy(slot, &f, 4);
          } else if (field.type == 'F') {
            std::memcpy(slot, &value, 8);
          } else if (field.type == 'I') {
            const int64_t v = std::isfinite(value) ? static_cast<int64_t>(value) : 0;
            std::memcpy(slot, &v, static_cast<std::size_t>(field.size));
          } else {
            const uint64_t v = std::isfinite(value) && value >= 0 ? static_cast<uint64_t>(value) : 0;
            std::memcpy(slot, &v, static_cast<std::size_t>(field.size));
          }
        }
      }
    }
    data = records.data();
  }

  PointCloud cloud;
  cloud.points.reserve(n);
  for (const PcdField* field : extra) cloud.channel_names.push_back(field->name);
  cloud.channels.resize(extra.size());
  for (auto& ch : cloud.channels) ch.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const unsigned char* record = data + i * header.record_size;
    const Eigen::Vector3f p(element_as_float(record + axes[0]->offset, 'F', axes[0]->size),
                            element_as_float(record + axes[1]->offset, 'F', axes[1]->size),
                            element_as_float(record + axes[2]->offset, 'F', axes[2]->size));
    if (!p.allFinite()) continue;  // organized clouds mark missing returns with NaN
    cloud.points.push_back(p);
    for (std::size_t c = 0; c < extra.size(); ++c) {
      cloud.channels[c].push_back(element_as_float(record + extra[c]->offset, extra[c]->type, extra[c]->size));
    }
  }
  return cloud;
}

void write_pcd(const std::string& path, const PointCloud& cloud) {
  for (const std::string& name : cloud.channel_names) {
    const bool bad = name.empty() || std::any_of(name.begin(), name.end(), [](unsigned char c) { return std::isspace(c); });
    if (bad) fail(path, "channel name '" + name + "' cannot be a PCD field name");
  }
  for (const std::vector<float>& channel : cloud.channels) {
    if (channel.size() != cloud.points.size()) fail(path, "a channel's size differs from the point count");
  }
  const std::size_t n_fields = 3 + cloud.channels.size();
  std::ostringstream header;
  header << "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z";
  for (const std::string& name : cloud.channel_names) header << ' ' << name;
  header << "\nSIZE";
  for (std::size_t f = 0; f < n_fields; ++f) header << " 4";
  header << "\nTYPE";
  for (std::size_t f = 0; f < n_fields; ++f) header << " F";
  header << "\nCOUNT";
  for (std::size_t f = 0; f < n_fields; ++f) header << " 1";
  header << "\nWIDTH " << cloud.points.size() << "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS "
         << cloud.points.size() << "\nDATA binary\n";
  std::vector<float> rows(cloud.points.size() * n_fields);
  for (std::size_t i = 0; i < cloud.points.size(); ++i) {
    float* row = rows.data() + i * n_fields;
    row[0] = cloud.points[i].x();
    row[1] = cloud.points[i].y();
    row[2] = cloud.points[i].z();
    for (std::size_t c = 0; c < cloud.channels.size(); ++c) row[3 + c] = cloud.channels[c][i];
  }
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  const std::string text = header.str();
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
  out.write(reinterpret_cast<const char*>(rows.data()), static_cast<std::streamsize>(rows.size() * sizeof(float)));
  out.close();
  if (!out) fail(path, "cannot write PCD file");
}

}  // namespace foothold
