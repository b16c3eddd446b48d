#include "data/hdf5_handle.h"

#include <algorithm>
#include <stdexcept>
#include <utility>

namespace dmcf::data::h5 {

namespace {

std::runtime_error error(const std::string& where, const std::string& what) {
  return std::runtime_error(where.empty() ? what : where + ": " + what);
}

Handle dataspace(const std::vector<hsize_t>& dims, const std::string& where) {
  const hid_t id = dims.empty() ? H5Screate(H5S_SCALAR) : H5Screate_simple(int(dims.size()), dims.data(), nullptr);
  if (id < 0) throw error(where, "cannot create a dataspace");
  return Handle(id, H5Sclose);
}

template <class T>
hid_t native_type();
template <>
hid_t native_type<float>() { return H5T_NATIVE_FLOAT; }
template <>
hid_t native_type<double>() { return H5T_NATIVE_DOUBLE; }
template <>
hid_t native_type<std::int64_t>() { return H5T_NATIVE_INT64; }

}  // namespace

Handle::Handle(hid_t id, herr_t (*close)(hid_t), const std::string& error) : Handle(id, close) {
  if (id_ < 0) throw std::runtime_error(error);
}

Handle::Handle(Handle&& o) noexcept : id_(o.id_), close_(o.close_) { o.id_ = -1; }

Handle& Handle::operator=(Handle&& o) noexcept {
  std::swap(id_, o.id_);
  std::swap(close_, o.close_);
  return *this;
}

Handle::~Handle() {
  if (id_ >= 0 && close_) close_(id_);
}

void quiet_errors() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

bool has_link(hid_t loc, const char* name) { return H5Lexists(loc, name, H5P_DEFAULT) > 0; }

std::vector<hsize_t> dims(hid_t dataset) {
  Handle space(H5Dget_space(dataset), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  std::vector<hsize_t> d(std::size_t(std::max(rank, 0)));
  if (rank > 0) H5Sget_simple_extent_dims(space.get(), d.data(), nullptr);
  return d;
}

std::string shape_text(const std::vector<hsize_t>& dims) {
  std::string s = "[";
  for (std::size_t i = 0; i < dims.size(); ++i) s += (i ? ", " : "") + std::to_string(dims[i]);
  return s + "]";
}

Handle string_type(std::size_t size) {
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type.get(), size);
  return type;
}

Attribute::Attribute(hid_t loc, const char* name)
    : name_(name), id_(H5Aopen(loc, name, H5P_DEFAULT), H5Aclose), type_(H5Aget_type(id_.get()), H5Tclose) {}

H5T_class_t Attribute::type_class() const { return H5Tget_class(type_.get()); }

hssize_t Attribute::count() const {
  Handle space(H5Aget_space(id_.get()), H5Sclose);
  return H5Sget_simple_extent_npoints(space.get());
}

template <class T>
std::vector<T> Attribute::numbers(const std::string& where) const {
  const hssize_t n = count();
  std::vector<T> out(std::size_t(std::max<hssize_t>(n, 0)));
  if (n > 0 && H5Aread(id_.get(), native_type<T>(), out.data()) < 0)
    throw error(where, "cannot read attribute '" + name_ + "'");
  return out;
}
template std::vector<float> Attribute::numbers<float>(const std::string&) const;
template std::vector<double> Attribute::numbers<double>(const std::string&) const;
template std::vector<std::int64_t> Attribute::numbers<std::int64_t>(const std::string&) const;

std::string Attribute::text(const std::string& where) const {
  if (type_class() != H5T_STRING) throw error(where, "attribute '" + name_ + "' must be a string");
  if (H5Tis_variable_str(type_.get()) > 0) {
    char* s = nullptr;
    const Handle mem = string_type(H5T_VARIABLE);
    if (H5Aread(id_.get(), mem.get(), &s) < 0) throw error(where, "cannot read attribute '" + name_ + "'");
    std::string out = s ? s : "";
    H5free_memory(s);
    return out;
  }
  std::string out(H5Tget_size(type_.get()), '\0');
  if (H5Aread(id_.get(), type_.get(), out.data()) < 0) throw error(where, "cannot read attribute '" + name_ + "'");
  return out.substr(0, out.find('\0'));
}

void write_dataset(hid_t loc, const char* name, hid_t file_type, hid_t mem_type, const void* data,
                   const std::vector<hsize_t>& dims, const std::string& where, hid_t create) {
  const Handle space = dataspace(dims, where);
  const Handle d(H5Dcreate2(loc, name, file_type, space.get(), H5P_DEFAULT, create, H5P_DEFAULT), H5Dclose);
  if (!d.ok()) throw error(where, std::string("cannot create dataset '") + name + "'");
  hsize_t elems = 1;
  for (auto x : dims) elems *= x;
  if (elems > 0 && H5Dwrite(d.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0)
    throw error(where, std::string("cannot write dataset '") + name + "'");
}

void write_attribute(hid_t loc, const char* name, hid_t type, const void* data, const std::vector<hsize_t>& dims,
                     const std::string& where) {
  const Handle space = dataspace(dims, where);
  const Handle a(H5Acreate2(loc, name, type, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!a.ok()) throw error(where, std::string("cannot create attribute '") + name + "'");
  if (H5Awrite(a.get(), type, data) < 0) throw error(where, std::string("cannot write attribute '") + name + "'");
}

}  // namespace dmcf::data::h5
