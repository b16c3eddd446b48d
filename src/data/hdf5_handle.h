// The small layer over the HDF5 C API that the data sets (data/hdf5_format.cpp), the rollout reader
// (render/rollout_file.cpp) and the rollout writer (eval/rollout.cpp) share: an owning handle and the checks and
// reads/writes they all need. No torch here. Helpers that throw put `where` (when not empty) and ": " before
// their message, so each caller's messages keep naming its file and group.
#pragma once

#include <hdf5.h>

#include <cstdint>
#include <string>
#include <vector>

namespace dmcf::data::h5 {

// Owns an HDF5 id and closes it with the matching function (H5Fclose, H5Dclose, ...). Move-only.
class Handle {
 public:
  Handle() = default;
  Handle(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  // As above, but a failed call (a negative id) throws std::runtime_error(error).
  Handle(hid_t id, herr_t (*close)(hid_t), const std::string& error);
  Handle(Handle&& o) noexcept;
  Handle& operator=(Handle&& o) noexcept;
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle();

  hid_t get() const { return id_; }
  bool ok() const { return id_ >= 0; }

 private:
  hid_t id_ = -1;
  herr_t (*close_)(hid_t) = nullptr;
};

// HDF5 prints its own error stack by default; our messages say what went wrong instead.
void quiet_errors();

bool has_link(hid_t loc, const char* name);
// The extent of a dataset ({} for a scalar one).
std::vector<hsize_t> dims(hid_t dataset);
// "[T, N, 3]".
std::string shape_text(const std::vector<hsize_t>& dims);
// A C string type of `size` bytes, or of variable length with size H5T_VARIABLE.
Handle string_type(std::size_t size);

// An attribute opened for reading (callers check that it exists first).
class Attribute {
 public:
  Attribute(hid_t loc, const char* name);
  H5T_class_t type_class() const;
  hssize_t count() const;  // the number of values
  // Every value converted to T (float, double or std::int64_t); "cannot read attribute 'NAME'" when HDF5 cannot.
  template <class T>
  std::vector<T> numbers(const std::string& where) const;
  // A fixed- or variable-length string, up to its first NUL; "attribute 'NAME' must be a string" otherwise.
  std::string text(const std::string& where) const;

 private:
  std::string name_;
  Handle id_, type_;
};

// A dataset `name` of `file_type` with extent `dims` ({} = scalar) from `data` in `mem_type`, created with the
// dataset creation properties `create` (chunking, filters).
void write_dataset(hid_t loc, const char* name, hid_t file_type, hid_t mem_type, const void* data,
                   const std::vector<hsize_t>& dims, const std::string& where, hid_t create = H5P_DEFAULT);
// An attribute `name` of `type` with extent `dims` ({} = scalar) from `data`.
void write_attribute(hid_t loc, const char* name, hid_t type, const void* data, const std::vector<hsize_t>& dims,
                     const std::string& where);

}  // namespace dmcf::data::h5
