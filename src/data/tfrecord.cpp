#include "data/tfrecord.h"

#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "data/crc32c.h"

namespace dmcf::data {

namespace {

std::string errno_text() { return std::strerror(errno); }

std::string hex32(std::uint32_t v) {
  char s[16];
  std::snprintf(s, sizeof s, "0x%08x", v);
  return s;
}

std::uint64_t load_u64(const unsigned char* p) {
  std::uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}

std::uint32_t load_u32(const unsigned char* p) {
  return std::uint32_t(p[0]) | std::uint32_t(p[1]) << 8 | std::uint32_t(p[2]) << 16 | std::uint32_t(p[3]) << 24;
}

void store_u32(unsigned char* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<unsigned char>(v >> (8 * i));
}

void store_u64(unsigned char* p, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) p[i] = static_cast<unsigned char>(v >> (8 * i));
}

class FileSource final : public ByteSource {
 public:
  FileSource(std::FILE* f, std::uint64_t size) : f_(f), size_(size) {}
  ~FileSource() override { std::fclose(f_); }
  std::size_t read(void* dst, std::size_t n) override {
    const std::size_t got = std::fread(dst, 1, n, f_);
    done_ += got;
    return got;
  }
  std::uint64_t remaining() const override { return size_ - std::min(done_, size_); }
  std::uint64_t progress_done() const override { return done_; }
  std::uint64_t progress_total() const override { return size_; }

 private:
  std::FILE* f_;
  std::uint64_t size_, done_ = 0;
};

class GzipSource final : public ByteSource {
 public:
  GzipSource(gzFile g, std::uint64_t size, std::string path) : g_(g), size_(size), path_(std::move(path)) {}
  ~GzipSource() override { gzclose(g_); }
  std::size_t read(void* dst, std::size_t n) override {
    std::size_t total = 0;
    auto* out = static_cast<char*>(dst);
    while (total < n) {
      const unsigned chunk = unsigned(std::min<std::size_t>(n - total, 1u << 30));
      const int got = gzread(g_, out + total, chunk);
      if (got < 0) {
        int code = 0;
        throw std::runtime_error(path_ + ": GZIP stream is corrupt: " + gzerror(g_, &code));
      }
      if (got == 0) break;
      total += std::size_t(got);
    }
    return total;
  }
  std::uint64_t remaining() const override { return UINT64_MAX; }
  std::uint64_t progress_done() const override { return std::uint64_t(std::max<z_off_t>(0, gzoffset(g_))); }
  std::uint64_t progress_total() const override { return size_; }
  bool compressed() const override { return true; }

 private:
  gzFile g_;
  std::uint64_t size_;
  std::string path_;
};

class MemorySource final : public ByteSource {
 public:
  MemorySource(const void* data, std::size_t size) : p_(static_cast<const char*>(data)), size_(size) {}
  std::size_t read(void* dst, std::size_t n) override {
    n = std::min(n, size_ - pos_);
    if (n) std::memcpy(dst, p_ + pos_, n);
    pos_ += n;
    return n;
  }
  std::uint64_t remaining() const override { return size_ - pos_; }
  std::uint64_t progress_done() const override { return pos_; }
  std::uint64_t progress_total() const override { return size_; }

 private:
  const char* p_;
  std::size_t size_, pos_ = 0;
};

}  // namespace

std::unique_ptr<ByteSource> open_byte_source(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw std::runtime_error(path + ": cannot open: " + errno_text());
  unsigned char magic[2] = {0, 0};
  const std::size_t got = std::fread(magic, 1, 2, f);
  if (std::fseek(f, 0, SEEK_END) != 0) {
    std::fclose(f);
    throw std::runtime_error(path + ": cannot seek: " + errno_text());
  }
  const auto size = std::uint64_t(ftello(f));
  std::rewind(f);
  if (got == 2 && magic[0] == 0x1f && magic[1] == 0x8b) {
    std::fclose(f);
    gzFile g = gzopen(path.c_str(), "rb");
    if (!g) throw std::runtime_error(path + ": cannot open as GZIP: " + errno_text());
    gzbuffer(g, 1u << 20);
    return std::make_unique<GzipSource>(g, size, path);
  }
  // Records are read straight into their buffers; stdio's own buffer only serves the 12-byte headers.
  std::setvbuf(f, nullptr, _IOFBF, 1u << 16);
  return std::make_unique<FileSource>(f, size);
}

std::unique_ptr<ByteSource> memory_byte_source(const void* data, std::size_t size) {
  return std::make_unique<MemorySource>(data, size);
}

TFRecordReader::TFRecordReader(std::unique_ptr<ByteSource> source, std::string name)
    : source_(std::move(source)), name_(std::move(name)) {
  if (source_->compressed()) name_ += " (GZIP; offsets are in the decompressed stream)";
}

TFRecordReader::TFRecordReader(const std::string& path) : TFRecordReader(open_byte_source(path), path) {}

std::string TFRecordReader::where() const {
  return name_ + ": record " + std::to_string(index_ - 1) + " at byte offset " + std::to_string(record_offset_);
}

bool TFRecordReader::next(RecordBuffer& buf) {
  unsigned char header[12];
  record_offset_ = offset_;
  ++index_;
  const std::size_t got = source_->read(header, sizeof header);
  offset_ += got;
  if (got == 0) {
    --index_;
    return false;
  }
  if (got < sizeof header)
    throw std::runtime_error(where() + ": truncated: the 12-byte record header ends after " + std::to_string(got) +
                             " bytes");
  const std::uint64_t length = load_u64(header);
  const std::uint32_t stored_len_crc = load_u32(header + 8);
  const std::uint32_t len_crc = crc32c_mask(crc32c(header, 8));
  if (stored_len_crc != len_crc)
    throw std::runtime_error(where() + ": length CRC mismatch (stored " + hex32(stored_len_crc) +
                             " at byte offset " + std::to_string(record_offset_ + 8) + ", computed " +
                             hex32(len_crc) + " over the length " + std::to_string(length) + ")");
  const auto truncated = [&](std::uint64_t have) {
    return std::runtime_error(where() + ": truncated: expected " + std::to_string(length) +
                              " payload bytes and a 4-byte CRC, the file ends after " + std::to_string(have) +
                              " of them");
  };
  if (length > source_->remaining() || source_->remaining() - length < 4)
    throw truncated(source_->remaining());
  // Where the size is not known in advance (GZIP), grow as data arrives so a corrupt length cannot demand an
  // allocation the file could never fill.
  const std::uint64_t step = 64ull << 20;
  std::uint64_t have = 0;
  while (have < length) {
    const std::uint64_t want = std::min(length - have, source_->remaining() == UINT64_MAX ? step : length - have);
    const auto words = std::size_t((have + want + 3) / 4);
    if (words > buf.storage.size()) {
      // Growing a buffer that holds nothing yet: drop the old one first, so that two large buffers (old and
      // new) never exist at once and nothing is copied. The headroom spares a new allocation (and its page
      // faults) for each slightly larger record; untouched, it costs no resident memory.
      if (have == 0 && words > buf.storage.capacity()) {
        std::vector<float>().swap(buf.storage);
        buf.storage.reserve(words + words / 2);
      }
      buf.storage.resize(words);
    }
    const std::size_t n = source_->read(buf.data() + have, std::size_t(want));
    have += n;
    offset_ += n;
    if (n < want) throw truncated(have);
  }
  buf.size = std::size_t(length);
  unsigned char trailer[4];
  const std::size_t t = source_->read(trailer, 4);
  offset_ += t;
  if (t < 4) throw truncated(length + t);
  const std::uint32_t stored = load_u32(trailer);
  const std::uint32_t computed = crc32c_mask(crc32c(buf.data(), buf.size));
  if (stored != computed)
    throw std::runtime_error(where() + ": payload CRC mismatch (stored " + hex32(stored) + " at byte offset " +
                             std::to_string(record_offset_ + 12 + length) + ", computed " + hex32(computed) +
                             " over bytes " + std::to_string(record_offset_ + 12) + ".." +
                             std::to_string(record_offset_ + 12 + length - 1) + ")");
  return true;
}

TFRecordWriter::TFRecordWriter(const std::string& path) : path_(path) {
  file_ = std::fopen(path.c_str(), "wb");
  if (!file_) throw std::runtime_error(path + ": cannot create: " + errno_text());
  std::setvbuf(file_, nullptr, _IOFBF, 1u << 20);
}

TFRecordWriter::~TFRecordWriter() {
  if (file_) std::fclose(file_);
}

void TFRecordWriter::put(const void* data, std::size_t size) {
  if (size && std::fwrite(data, 1, size, file_) != size)
    throw std::runtime_error(path_ + ": write failed: " + errno_text());
}

void TFRecordWriter::write(const void* data, std::size_t size) {
  begin(size);
  append(data, size);
  end();
}

void TFRecordWriter::begin(std::uint64_t length) {
  if (open_record_) throw std::logic_error("TFRecordWriter::begin: the previous record is not finished");
  unsigned char header[12];
  store_u64(header, length);
  store_u32(header + 8, crc32c_mask(crc32c(header, 8)));
  put(header, sizeof header);
  expected_ = length;
  written_ = 0;
  crc_ = 0;
  open_record_ = true;
}

void TFRecordWriter::append(const void* data, std::size_t size) {
  if (!open_record_ || written_ + size > expected_)
    throw std::logic_error("TFRecordWriter::append: more bytes than the record's length");
  crc_ = crc32c_extend(crc_, data, size);
  written_ += size;
  put(data, size);
}

void TFRecordWriter::end() {
  if (!open_record_ || written_ != expected_)
    throw std::logic_error("TFRecordWriter::end: " + std::to_string(written_) + " bytes written, record length " +
                           std::to_string(expected_));
  unsigned char trailer[4];
  store_u32(trailer, crc32c_mask(crc_));
  put(trailer, 4);
  open_record_ = false;
}

void TFRecordWriter::close() {
  if (!file_) return;
  const bool ok = std::fflush(file_) == 0;
  const bool closed = std::fclose(file_) == 0;
  file_ = nullptr;
  if (!ok || !closed) throw std::runtime_error(path_ + ": write failed: " + errno_text());
}

}  // namespace dmcf::data
