// TFRecord files: uint64 length | masked CRC-32C of the length | payload | masked CRC-32C of the payload.
// Read record by record (a file can exceed 4 GiB), plain or GZIP-wrapped; the CRCs are verified on read and
// computed on write.
#pragma once

#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

namespace dmcf::data {

// Sequential bytes: a plain file, a GZIP file (decompressed on the fly) or memory.
class ByteSource {
 public:
  virtual ~ByteSource() = default;
  // Reads up to n bytes; returns fewer only at the end of the data.
  virtual std::size_t read(void* dst, std::size_t n) = 0;
  // Bytes left when known in advance (plain files and memory), else UINT64_MAX.
  virtual std::uint64_t remaining() const = 0;
  // Progress through the underlying file (compressed bytes for GZIP) and its size.
  virtual std::uint64_t progress_done() const = 0;
  virtual std::uint64_t progress_total() const = 0;
  virtual bool compressed() const { return false; }
};

// Opens a file, detecting GZIP by its magic bytes. Throws std::runtime_error naming the file.
std::unique_ptr<ByteSource> open_byte_source(const std::string& path);
// Reads from memory that outlives the source (tests and the fuzz target).
std::unique_ptr<ByteSource> memory_byte_source(const void* data, std::size_t size);

// A record's payload in 4-byte-aligned storage, so that float data can be moved into place and handed over
// (data/gns.cpp turns the buffer into the trajectory's positions without a second copy).
struct RecordBuffer {
  std::vector<float> storage;
  std::size_t size = 0;
  char* data() { return reinterpret_cast<char*>(storage.data()); }
  const char* data() const { return reinterpret_cast<const char*>(storage.data()); }
};

class TFRecordReader {
 public:
  TFRecordReader(std::unique_ptr<ByteSource> source, std::string name);
  explicit TFRecordReader(const std::string& path);

  // Reads and verifies the next record. Returns false at a clean end of file; throws std::runtime_error
  // "NAME: record I at byte offset O: ..." for a truncated record or a CRC mismatch.
  bool next(RecordBuffer& buf);

  std::uint64_t record_index() const { return index_ - 1; }  // of the record last returned
  // "NAME: record I at byte offset O" for error messages about the last record.
  std::string where() const;
  const ByteSource& source() const { return *source_; }

 private:
  std::unique_ptr<ByteSource> source_;
  std::string name_;
  std::uint64_t offset_ = 0;  // uncompressed bytes consumed
  std::uint64_t index_ = 0;
  std::uint64_t record_offset_ = 0;
};

// Writes records to a plain file. Large payloads can be streamed: begin(length), append()..., end().
class TFRecordWriter {
 public:
  explicit TFRecordWriter(const std::string& path);
  ~TFRecordWriter();
  TFRecordWriter(const TFRecordWriter&) = delete;
  TFRecordWriter& operator=(const TFRecordWriter&) = delete;

  void write(const void* data, std::size_t size);
  void begin(std::uint64_t length);
  void append(const void* data, std::size_t size);
  void end();
  // Flushes and closes; throws when the disk write failed.
  void close();

 private:
  void put(const void* data, std::size_t size);
  std::string path_;
  std::FILE* file_ = nullptr;
  std::uint64_t expected_ = 0, written_ = 0;
  std::uint32_t crc_ = 0;
  bool open_record_ = false;
};

}  // namespace dmcf::data
