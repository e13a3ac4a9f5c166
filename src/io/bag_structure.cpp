#include "fuzzy_slam/io/bag_structure.h"

#include <bzlib.h>
#include <roslz4/lz4s.h>

#include <cstring>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <stdexcept>
#include <vector>

namespace fuzzy_slam {
namespace io {

namespace {

// Record op codes of the bag format 2.0.
constexpr uint8_t kOpMessageDefinition = 0x01;
constexpr uint8_t kOpMessageData = 0x02;
constexpr uint8_t kOpFileHeader = 0x03;
constexpr uint8_t kOpIndexData = 0x04;
constexpr uint8_t kOpChunk = 0x05;
constexpr uint8_t kOpChunkInfo = 0x06;
constexpr uint8_t kOpConnection = 0x07;
const std::string kVersionLine = "#ROSBAG V2.0\n";
// Record headers hold a few fields and, in connection records, the message
// definition; ros::Header::parse refuses a field over 1e6 bytes.
constexpr uint32_t kMaxHeaderBytes = 16u << 20;
constexpr uint32_t kMaxFieldBytes = 1000000;

// Bytes of the file (read on demand) or of a decompressed chunk (in memory).
class ByteSource {
 public:
  virtual ~ByteSource() = default;
  virtual uint64_t size() const = 0;
  // Copies [offset, offset + n); the caller checked the range.
  virtual void copy(uint64_t offset, size_t n, char* out) = 0;
  // "offset 123" in the file, "byte 123 of the chunk at offset 4117" in a chunk.
  virtual std::string at(uint64_t offset) const = 0;
  virtual bool isFile() const = 0;

  std::string read(uint64_t offset, size_t n) {
    std::string s(n, '\0');
    if (n) copy(offset, n, &s[0]);
    return s;
  }
};

class FileBytes : public ByteSource {
 public:
  explicit FileBytes(const std::string& path) : in_(path, std::ios::binary) {
    if (!in_) throw std::runtime_error(path + ": cannot open");
    in_.seekg(0, std::ios::end);
    size_ = static_cast<uint64_t>(in_.tellg());
  }
  uint64_t size() const override { return size_; }
  void copy(uint64_t offset, size_t n, char* out) override {
    in_.clear();
    in_.seekg(static_cast<std::streamoff>(offset));
    in_.read(out, static_cast<std::streamsize>(n));
    if (static_cast<size_t>(in_.gcount()) != n)
      throw std::runtime_error("read error at offset " + std::to_string(offset));
  }
  std::string at(uint64_t offset) const override { return "offset " + std::to_string(offset); }
  bool isFile() const override { return true; }

 private:
  std::ifstream in_;
  uint64_t size_ = 0;
};

class ChunkBytes : public ByteSource {
 public:
  ChunkBytes(std::vector<char> data, uint64_t chunk_offset)
      : data_(std::move(data)), chunk_offset_(chunk_offset) {}
  uint64_t size() const override { return data_.size(); }
  void copy(uint64_t offset, size_t n, char* out) override {
    std::memcpy(out, data_.data() + offset, n);
  }
  std::string at(uint64_t offset) const override {
    return "byte " + std::to_string(offset) + " of the chunk at offset " +
           std::to_string(chunk_offset_);
  }
  bool isFile() const override { return false; }

 private:
  std::vector<char> data_;
  uint64_t chunk_offset_;
};

struct Record {
  uint64_t offset = 0;
  uint32_t header_len = 0;
  std::map<std::string, std::string> fields;
  uint64_t data_offset = 0;
  uint32_t data_len = 0;
  uint64_t end() const { return data_offset + data_len; }
};

struct ChunkInfo {
  uint64_t pos = 0;
  size_t connections = 0;  // distinct connections: one index record each after the chunk
};

class BagChecker {
 public:
  explicit BagChecker(std::string path) : path_(std::move(path)) {}

  void run() {
    FileBytes file(path_);
    file_size_ = file.size();
    checkVersion(file);
    const Record header = readRecord(file, kVersionLine.size(), "file header record");
    expectOp(header, kOpFileHeader, "file header record");
    const uint64_t index_pos = field<uint64_t>(header, "index_pos", "file header record");
    const uint32_t connection_count = field<uint32_t>(header, "conn_count", "file header record");
    const uint32_t chunk_count = field<uint32_t>(header, "chunk_count", "file header record");
    if (index_pos == 0)
      corrupt("the bag has no index (its recording was not closed); `rosbag reindex` rebuilds it");
    if (index_pos < header.end())
      corrupt("the index position " + std::to_string(index_pos) + " lies inside the file header");
    if (index_pos >= file_size_)
      truncated("the index should start at offset " + std::to_string(index_pos) +
                " but the file ends at " + std::to_string(file_size_) +
                " (cut short; `rosbag reindex` on a copy may recover the complete chunks)");

    uint64_t pos = index_pos;
    for (uint32_t i = 0; i < connection_count; ++i) {
      const std::string what =
          "connection record " + std::to_string(i + 1) + " of " + std::to_string(connection_count);
      const Record c = readRecord(file, pos, what);
      expectOp(c, kOpConnection, what);
      connections_.insert(field<uint32_t>(c, "conn", what));
      if (textField(c, "topic", what).empty())
        corrupt(what + " at " + file.at(pos) + ": empty topic");
      if (c.data_len > kMaxHeaderBytes)
        corrupt(what + " at " + file.at(pos) + ": connection header of " +
                std::to_string(c.data_len) + " bytes");
      parseFields(file.read(c.data_offset, c.data_len), what + " (its connection header)", file,
                  c.data_offset);
      pos = c.end();
    }
    std::vector<ChunkInfo> chunks;
    for (uint32_t i = 0; i < chunk_count; ++i) {
      const std::string what =
          "chunk info record " + std::to_string(i + 1) + " of " + std::to_string(chunk_count);
      const Record r = readRecord(file, pos, what);
      expectOp(r, kOpChunkInfo, what);
      if (field<uint32_t>(r, "ver", what) != 1) corrupt(what + ": version is not 1");
      ChunkInfo info;
      info.pos = field<uint64_t>(r, "chunk_pos", what);
      field<uint64_t>(r, "start_time", what);
      field<uint64_t>(r, "end_time", what);
      const uint32_t count = field<uint32_t>(r, "count", what);
      if (uint64_t(count) * 8 != r.data_len)
        corrupt(what + " at " + file.at(pos) + ": " + std::to_string(count) + " connections need " +
                std::to_string(uint64_t(count) * 8) + " bytes, the record has " +
                std::to_string(r.data_len));
      const std::string data = file.read(r.data_offset, r.data_len);
      std::set<uint32_t> ids;
      for (uint32_t k = 0; k < count; ++k) {
        uint32_t id;
        std::memcpy(&id, data.data() + 8 * k, 4);
        ids.insert(id);
      }
      info.connections = ids.size();
      if (info.pos < header.end() || info.pos >= index_pos)
        corrupt(what + ": chunk position " + std::to_string(info.pos) + " is outside the chunks (" +
                std::to_string(header.end()) + ".." + std::to_string(index_pos) + ")");
      chunks.push_back(info);
      pos = r.end();
    }
    for (const ChunkInfo& c : chunks) checkChunk(file, c, index_pos);
  }

 private:
  [[noreturn]] void corrupt(const std::string& what) const {
    throw std::runtime_error(path_ + ": corrupt bag: " + what);
  }
  [[noreturn]] void truncated(const std::string& what) const {
    throw std::runtime_error(path_ + ": truncated bag: " + what);
  }
  // A range past the end is a cut file in the file itself, a corrupt one
  // inside a chunk.
  [[noreturn]] void pastEnd(const ByteSource& src, const std::string& what, uint64_t offset,
                            uint64_t needed_end) const {
    const std::string msg =
        what + " at " + src.at(offset) + " needs bytes up to " + std::to_string(needed_end) + ", " +
        (src.isFile() ? "the file ends at " : "the chunk ends at ") + std::to_string(src.size());
    if (src.isFile()) truncated(msg);
    corrupt(msg);
  }

  void checkVersion(FileBytes& file) const {
    const std::string head = file.read(0, std::min<uint64_t>(file.size(), kVersionLine.size()));
    if (head == kVersionLine) return;
    if (head.rfind("#ROSBAG V", 0) == 0 && head.size() == kVersionLine.size())
      corrupt("version line '" + head.substr(0, head.size() - 1) +
              "': only bag format 2.0 is read");
    if (kVersionLine.compare(0, head.size(), head) == 0)
      truncated("the file ends inside the version line");
    corrupt("no '#ROSBAG V2.0' line at the start: not a ROS bag");
  }

  std::map<std::string, std::string> parseFields(const std::string& blob, const std::string& what,
                                                 const ByteSource& src, uint64_t offset) const {
    std::map<std::string, std::string> fields;
    size_t pos = 0;
    while (pos < blob.size()) {
      const std::string where = what + " at " + src.at(offset) + ": ";
      if (blob.size() - pos < 4) corrupt(where + "a field length is cut by the header's end");
      uint32_t len;
      std::memcpy(&len, blob.data() + pos, 4);
      pos += 4;
      if (len > blob.size() - pos)
        corrupt(where + "a field of " + std::to_string(len) + " bytes runs past the header (" +
                std::to_string(blob.size() - pos) + " bytes left)");
      if (len > kMaxFieldBytes) corrupt(where + "a field of " + std::to_string(len) + " bytes");
      const std::string f = blob.substr(pos, len);
      pos += len;
      const size_t eq = f.find('=');
      if (eq == std::string::npos) corrupt(where + "a header field without '='");
      fields[f.substr(0, eq)] = f.substr(eq + 1);
    }
    return fields;
  }

  Record readRecord(ByteSource& src, uint64_t offset, const std::string& what) const {
    Record r;
    r.offset = offset;
    const uint64_t size = src.size();
    if (offset > size || size - offset < 4) pastEnd(src, what, offset, offset + 4);
    uint32_t header_len;
    src.copy(offset, 4, reinterpret_cast<char*>(&header_len));
    if (header_len > kMaxHeaderBytes)
      corrupt(what + " at " + src.at(offset) + ": header length " + std::to_string(header_len));
    if (size - offset - 4 < uint64_t(header_len) + 4)
      pastEnd(src, what, offset, offset + 8 + uint64_t(header_len));
    r.header_len = header_len;
    r.fields = parseFields(src.read(offset + 4, header_len), what, src, offset);
    src.copy(offset + 4 + header_len, 4, reinterpret_cast<char*>(&r.data_len));
    r.data_offset = offset + 8 + header_len;
    if (r.data_len > size - r.data_offset)
      pastEnd(src, what + " (its data)", offset, r.data_offset + r.data_len);
    return r;
  }

  // A fixed-size field, as rosbag reads it (exactly sizeof(T) bytes).
  template <typename T>
  T field(const Record& r, const std::string& name, const std::string& what) const {
    const auto it = r.fields.find(name);
    if (it == r.fields.end())
      corrupt(what + " at offset " + std::to_string(r.offset) + ": no '" + name + "' field");
    if (it->second.size() != sizeof(T))
      corrupt(what + " at offset " + std::to_string(r.offset) + ": field '" + name + "' has " +
              std::to_string(it->second.size()) + " bytes, not " + std::to_string(sizeof(T)));
    T v;
    std::memcpy(&v, it->second.data(), sizeof(T));
    return v;
  }

  std::string textField(const Record& r, const std::string& name, const std::string& what) const {
    const auto it = r.fields.find(name);
    if (it == r.fields.end()) corrupt(what + ": no '" + name + "' field");
    return it->second;
  }

  void expectOp(const Record& r, uint8_t op, const std::string& what) const {
    const uint8_t got = field<uint8_t>(r, "op", what);
    if (got != op)
      corrupt(what + " at offset " + std::to_string(r.offset) + ": op code " +
              std::to_string(int(got)) + ", expected " + std::to_string(int(op)));
  }

  std::vector<char> decompress(FileBytes& file, const Record& chunk,
                               const std::string& what) const {
    const std::string compression = textField(chunk, "compression", what);
    const uint32_t size = field<uint32_t>(chunk, "size", what);
    if (size > kMaxBagChunkBytes)
      corrupt(what + ": declares " + std::to_string(size) + " bytes uncompressed, more than " +
              std::to_string(kMaxBagChunkBytes) + " a chunk may hold");
    if (chunk.data_len > kMaxBagChunkBytes + (kMaxBagChunkBytes >> 4))
      corrupt(what + ": " + std::to_string(chunk.data_len) + " bytes of data");
    std::string in = file.read(chunk.data_offset, chunk.data_len);
    std::vector<char> out(size);
    if (compression == "none") {
      if (chunk.data_len != size)
        corrupt(what + ": uncompressed, but its size field says " + std::to_string(size) +
                " bytes and it holds " + std::to_string(chunk.data_len));
      std::memcpy(out.data(), in.data(), size);
    } else if (compression == "bz2") {
      unsigned int out_len = size;
      const int rc = BZ2_bzBuffToBuffDecompress(out.data(), &out_len, &in[0],
                                                static_cast<unsigned int>(in.size()), 0, 0);
      if (rc != BZ_OK || out_len != size)
        corrupt(what + ": bz2 data does not decompress to its " + std::to_string(size) +
                " bytes (bzip2 error " + std::to_string(rc) + ")");
    } else if (compression == "lz4") {
      unsigned int out_len = size;
      const int rc = roslz4_buffToBuffDecompress(&in[0], static_cast<unsigned int>(in.size()),
                                                 out.data(), &out_len);
      if (rc != ROSLZ4_OK || out_len != size)
        corrupt(what + ": lz4 data does not decompress to its " + std::to_string(size) +
                " bytes (roslz4 error " + std::to_string(rc) + ")");
    } else {
      corrupt(what + ": unknown compression '" + compression + "'");
    }
    return out;
  }

  void checkChunk(FileBytes& file, const ChunkInfo& info, uint64_t index_pos) const {
    const std::string what = "chunk at offset " + std::to_string(info.pos);
    const Record chunk = readRecord(file, info.pos, what);
    expectOp(chunk, kOpChunk, what);
    if (chunk.end() > index_pos)
      corrupt(what + ": its data runs into the index at offset " + std::to_string(index_pos));
    // The index records right after the chunk: one per connection in it.
    std::vector<std::pair<uint32_t, uint32_t>> entries;  // (connection, offset in the chunk)
    uint64_t pos = chunk.end();
    for (size_t k = 0; k < info.connections; ++k) {
      const std::string iw = "index record " + std::to_string(k + 1) + " after the " + what;
      const Record r = readRecord(file, pos, iw);
      expectOp(r, kOpIndexData, iw);
      if (field<uint32_t>(r, "ver", iw) != 1) corrupt(iw + ": version is not 1");
      const uint32_t conn = field<uint32_t>(r, "conn", iw);
      if (!connections_.count(conn))
        corrupt(iw + ": connection " + std::to_string(conn) + " has no connection record");
      const uint32_t count = field<uint32_t>(r, "count", iw);
      if (uint64_t(count) * 12 != r.data_len)
        corrupt(iw + ": " + std::to_string(count) + " entries need " +
                std::to_string(uint64_t(count) * 12) + " bytes, the record has " +
                std::to_string(r.data_len));
      const std::string data = file.read(r.data_offset, r.data_len);
      for (uint32_t e = 0; e < count; ++e) {
        uint32_t nsec, offset;
        std::memcpy(&nsec, data.data() + 12 * e + 4, 4);
        std::memcpy(&offset, data.data() + 12 * e + 8, 4);
        if (nsec >= 1000000000u)
          corrupt(iw + ": entry " + std::to_string(e + 1) + " has " + std::to_string(nsec) +
                  " nanoseconds");
        entries.emplace_back(conn, offset);
      }
      pos = r.end();
    }
    ChunkBytes bytes(decompress(file, chunk, what), info.pos);
    for (const auto& [conn, offset] : entries) {
      // rosbag skips definition and connection records (their headers only)
      // until the message the entry points to.
      uint64_t at = offset;
      for (;;) {
        const std::string rw = "record of an index entry of connection " + std::to_string(conn);
        const Record r = readRecord(bytes, at, rw);
        const uint8_t op = field<uint8_t>(r, "op", rw);
        if (op == kOpMessageDefinition || op == kOpConnection) {
          at = r.data_offset;
          continue;
        }
        if (op != kOpMessageData)
          corrupt(rw + " at " + bytes.at(at) + ": op code " + std::to_string(int(op)) +
                  ", not a message");
        const uint32_t msg_conn = field<uint32_t>(r, "conn", rw);
        if (!connections_.count(msg_conn))
          corrupt(rw + " at " + bytes.at(at) + ": message of connection " +
                  std::to_string(msg_conn) + ", which has no connection record");
        break;
      }
    }
  }

  std::string path_;
  uint64_t file_size_ = 0;
  std::set<uint32_t> connections_;
};

}  // namespace

void checkBagStructure(const std::string& path) {
  BagChecker(path).run();
}

}  // namespace io
}  // namespace fuzzy_slam
