#include "world/episode_file.h"

#include <hdf5.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <numeric>
#include <optional>
#include <stdexcept>

#include "world/util/input_error.h"

namespace dt {

namespace {

hid_t nativeType(Dtype t) {
  switch (t) {
    case Dtype::U8:
      return H5T_NATIVE_UINT8;
    case Dtype::U16:
      return H5T_NATIVE_UINT16;
    case Dtype::U32:
      return H5T_NATIVE_UINT32;
    case Dtype::I32:
      return H5T_NATIVE_INT32;
    case Dtype::F32:
      return H5T_NATIVE_FLOAT;
    case Dtype::F64:
      return H5T_NATIVE_DOUBLE;
  }
  return H5T_NATIVE_UINT8;
}

// Errors come back as return codes; HDF5's own printing to stderr is off.
// HDF5's exit handler is off too: after a write error (disk full) a file that
// failed to close stays in HDF5's tables, and closing it again at exit
// crashes. Every file we open is closed explicitly. Debian's HDF5 is built
// thread-safe, where the printing is set per thread: the loader's threads
// (learning/sequences) would print HDF5-DIAG stacks otherwise.
void quiet() {
  static const bool once = [] {
    H5dont_atexit();
    return true;
  }();
  thread_local const bool here = [] {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    return true;
  }();
  (void)once;
  (void)here;
}

void check(herr_t r, const std::string& what) {
  if (r < 0) throw std::runtime_error(what);
}
// A file that cannot be read is bad input (exit 2), unlike a failed write.
void checkRead(herr_t r, const std::string& what) {
  if (r < 0) throw InputError(what);
}
hid_t checkId(hid_t id, const std::string& what) {
  if (id < 0) throw std::runtime_error(what);
  return id;
}

size_t product(const std::vector<size_t>& v) {
  return std::accumulate(v.begin(), v.end(), size_t{1}, std::multiplies<size_t>());
}

}  // namespace

size_t dtypeSize(Dtype t) {
  switch (t) {
    case Dtype::U8:
      return 1;
    case Dtype::U16:
      return 2;
    case Dtype::U32:
    case Dtype::I32:
    case Dtype::F32:
      return 4;
    case Dtype::F64:
      return 8;
  }
  return 1;
}

struct EpisodeWriter::Impl {
  std::string path, partial;
  int deflate = 4;
  hid_t file = -1;
  struct Set {
    hid_t id;
    Dtype type;
    std::vector<size_t> frame;
    size_t n = 0;
  };
  std::map<std::string, Set> sets;
  bool finished = false;

  // Creates the groups above `name` (timestamps off) and returns its parent.
  hid_t parentOf(const std::string& name, std::string& leaf) {
    hid_t g = H5Gopen2(file, "/", H5P_DEFAULT);
    size_t start = 0;
    for (size_t slash = name.find('/'); slash != std::string::npos;
         start = slash + 1, slash = name.find('/', start)) {
      const std::string part = name.substr(start, slash - start);
      hid_t next;
      if (H5Lexists(g, part.c_str(), H5P_DEFAULT) > 0) {
        next = H5Gopen2(g, part.c_str(), H5P_DEFAULT);
      } else {
        hid_t gcpl = H5Pcreate(H5P_GROUP_CREATE);
        H5Pset_obj_track_times(gcpl, false);
        next = H5Gcreate2(g, part.c_str(), H5P_DEFAULT, gcpl, H5P_DEFAULT);
        H5Pclose(gcpl);
      }
      H5Gclose(g);
      g = checkId(next, partial + ": cannot create group " + part);
    }
    leaf = name.substr(start);
    return g;
  }

  hid_t create(const std::string& name, Dtype type, const std::vector<hsize_t>& dims,
               const std::vector<hsize_t>& maxdims, const std::vector<hsize_t>& chunk) {
    std::string leaf;
    hid_t parent = parentOf(name, leaf);
    hid_t space = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), maxdims.data());
    hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    H5Pset_obj_track_times(dcpl, false);
    if (!chunk.empty()) {
      H5Pset_chunk(dcpl, static_cast<int>(chunk.size()), chunk.data());
      if (dtypeSize(type) > 1) H5Pset_shuffle(dcpl);
      if (deflate > 0) H5Pset_deflate(dcpl, static_cast<unsigned>(deflate));
      // A checksum of every chunk as stored, checked on every read: a
      // flipped byte is found even when the manifest's hash was taken after.
      H5Pset_fletcher32(dcpl);
    }
    hid_t d =
        H5Dcreate2(parent, leaf.c_str(), nativeType(type), space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
    H5Pclose(dcpl);
    H5Sclose(space);
    H5Gclose(parent);
    return checkId(d, partial + ": cannot create dataset " + name);
  }

  void closeAll() {
    for (auto& [n, s] : sets) H5Dclose(s.id);
    sets.clear();
    if (file >= 0) H5Fclose(file);
    file = -1;
  }
};

EpisodeWriter::EpisodeWriter(const std::string& path, int deflate_level) : impl_(new Impl) {
  quiet();
  impl_->path = path;
  impl_->partial = path + ".partial";
  impl_->deflate = deflate_level;
  hid_t fcpl = H5Pcreate(H5P_FILE_CREATE);
  H5Pset_obj_track_times(fcpl, false);
  impl_->file = H5Fcreate(impl_->partial.c_str(), H5F_ACC_TRUNC, fcpl, H5P_DEFAULT);
  H5Pclose(fcpl);
  if (impl_->file < 0) {
    delete impl_;
    throw std::runtime_error("cannot create " + path + ".partial");
  }
}

EpisodeWriter::~EpisodeWriter() {
  if (!impl_->finished) {
    impl_->closeAll();
    std::error_code ec;
    std::filesystem::remove(impl_->partial, ec);
  }
  delete impl_;
}

namespace {

// A scalar attribute on the root group, of any HDF5 type.
void writeAttribute(hid_t file, const std::string& where, const std::string& name, hid_t type,
                    const void* value) {
  hid_t space = H5Screate(H5S_SCALAR);
  hid_t a = H5Acreate2(file, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT);
  herr_t r = a < 0 ? -1 : H5Awrite(a, type, value);
  if (a >= 0) H5Aclose(a);
  H5Sclose(space);
  check(r, where + ": cannot write attribute " + name);
}

}  // namespace

void EpisodeWriter::attribute(const std::string& name, const std::string& value) {
  hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, std::max<size_t>(1, value.size()));
  try {
    writeAttribute(impl_->file, impl_->partial, name, type, value.empty() ? " " : value.c_str());
  } catch (...) {
    H5Tclose(type);
    throw;
  }
  H5Tclose(type);
}

void EpisodeWriter::attribute(const std::string& name, double value) {
  writeAttribute(impl_->file, impl_->partial, name, H5T_NATIVE_DOUBLE, &value);
}

void EpisodeWriter::attribute(const std::string& name, int64_t value) {
  writeAttribute(impl_->file, impl_->partial, name, H5T_NATIVE_INT64, &value);
}

void EpisodeWriter::append(const std::string& name, Dtype type, const std::vector<size_t>& frame,
                           const void* data) {
  Impl& I = *impl_;
  auto it = I.sets.find(name);
  if (it == I.sets.end()) {
    // Frames of 16 KB or more (images) get a chunk each; small per-tick values
    // share chunks of up to 16 KB so that a scalar is not a chunk a tick.
    const size_t bytes = product(frame) * dtypeSize(type);
    const hsize_t per_chunk = bytes >= 16384 ? 1 : std::min<size_t>(1024, 16384 / bytes);
    std::vector<hsize_t> dims{0}, maxdims{H5S_UNLIMITED}, chunk{per_chunk};
    for (size_t d : frame) {
      dims.push_back(d);
      maxdims.push_back(d);
      chunk.push_back(d);
    }
    it = I.sets.emplace(name, Impl::Set{I.create(name, type, dims, maxdims, chunk), type, frame})
             .first;
  }
  Impl::Set& s = it->second;
  if (s.type != type || s.frame != frame)
    throw std::invalid_argument(I.partial + ": dataset " + name + " changed its frame shape");
  std::vector<hsize_t> dims{s.n + 1}, start{s.n}, count{1};
  for (size_t d : frame) {
    dims.push_back(d);
    start.push_back(0);
    count.push_back(d);
  }
  check(H5Dset_extent(s.id, dims.data()), I.partial + ": cannot extend " + name);
  hid_t space = H5Dget_space(s.id);
  H5Sselect_hyperslab(space, H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr);
  hid_t mem = H5Screate_simple(static_cast<int>(count.size()), count.data(), nullptr);
  const herr_t r = H5Dwrite(s.id, nativeType(type), mem, space, H5P_DEFAULT, data);
  H5Sclose(mem);
  H5Sclose(space);
  check(r, I.partial + ": cannot write " + name + " (disk full?)");
  ++s.n;
}

void EpisodeWriter::constant(const std::string& name, Dtype type, const std::vector<size_t>& dims,
                             const void* data) {
  std::vector<hsize_t> d(dims.begin(), dims.end());
  // One chunk of the whole array, so that it carries a checksum too.
  const bool whole = !d.empty() && std::all_of(d.begin(), d.end(), [](hsize_t n) { return n > 0; });
  hid_t id = impl_->create(name, type, d, d, whole ? d : std::vector<hsize_t>{});
  const herr_t r = H5Dwrite(id, nativeType(type), H5S_ALL, H5S_ALL, H5P_DEFAULT, data);
  H5Dclose(id);
  check(r, impl_->partial + ": cannot write " + name);
}

size_t EpisodeWriter::frames(const std::string& name) const {
  auto it = impl_->sets.find(name);
  return it == impl_->sets.end() ? 0 : it->second.n;
}

void EpisodeWriter::finish() {
  Impl& I = *impl_;
  if (I.finished) return;
  for (auto& [n, s] : I.sets) H5Dclose(s.id);
  I.sets.clear();
  const herr_t r = H5Fclose(I.file);
  I.file = -1;
  if (r < 0) throw std::runtime_error(I.partial + ": closing failed (disk full?)");
  std::error_code ec;
  std::filesystem::rename(I.partial, I.path, ec);
  if (ec) throw std::runtime_error("cannot rename " + I.partial + ": " + ec.message());
  I.finished = true;
}

// The reader treats every failure as bad input (InputError, exit 2): a file
// that HDF5 opens may still be damaged or foreign anywhere inside.
namespace {

// An HDF5 id closed when it goes out of scope, whichever way that is.
struct Handle {
  hid_t id;
  herr_t (*close)(hid_t);
  Handle(hid_t i, herr_t (*c)(hid_t)) : id(i), close(c) {}
  ~Handle() {
    if (id >= 0) close(id);
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
};

hid_t readId(hid_t id, const std::string& what) {
  if (id < 0) throw InputError(what);
  return id;
}

// The Dtype of an HDF5 element type, if it is one our writer writes.
std::optional<Dtype> elementType(hid_t t) {
  const H5T_class_t c = H5Tget_class(t);
  const size_t size = H5Tget_size(t);
  if (c == H5T_FLOAT && (size == 4 || size == 8)) return size == 4 ? Dtype::F32 : Dtype::F64;
  if (c != H5T_INTEGER) return std::nullopt;
  const H5T_sign_t sign = H5Tget_sign(t);
  if (sign == H5T_SGN_2 && size == 4) return Dtype::I32;
  if (sign != H5T_SGN_NONE) return std::nullopt;
  if (size == 1) return Dtype::U8;
  if (size == 2) return Dtype::U16;
  if (size == 4) return Dtype::U32;
  return std::nullopt;
}

// More than any episode holds (a front-camera episode of 10,000 ticks is
// about 8 GB raw): dimensions beyond it are damage, not data.
constexpr uint64_t kMaxDatasetBytes = uint64_t{1} << 36;

}  // namespace

struct EpisodeReader::Impl {
  std::string path;
  hid_t file = -1;
  hid_t open(const std::string& name) const {
    return readId(H5Dopen2(file, name.c_str(), H5P_DEFAULT), path + ": no dataset " + name);
  }
  // Dimensions, element type and, checked against what the file stores, the
  // size in bytes of dataset `name`.
  struct Info {
    std::vector<size_t> dims;
    Dtype type = Dtype::U8;
    uint64_t bytes = 0;
  };
  Info info(const std::string& name, hid_t d) const {
    Info out;
    const std::string where = path + ": dataset " + name;
    Handle space(readId(H5Dget_space(d), where + ": no dataspace"), H5Sclose);
    const int n = H5Sget_simple_extent_ndims(space.id);
    if (n < 0 || n > 8) throw InputError(where + ": bad dataspace (corrupted?)");
    std::vector<hsize_t> dims(static_cast<size_t>(n));
    if (n > 0 && H5Sget_simple_extent_dims(space.id, dims.data(), nullptr) < 0)
      throw InputError(where + ": bad dataspace (corrupted?)");
    Handle t(readId(H5Dget_type(d), where + ": no element type"), H5Tclose);
    const std::optional<Dtype> type = elementType(t.id);
    if (!type) throw InputError(where + ": element type is not one of u8, u16, u32, i32, f32, f64");
    out.type = *type;
    // Deflate expands at most about 1032 times, and the writer stores every
    // chunk: a dataset that claims far more than its storage is damaged.
    uint64_t bytes = dtypeSize(out.type);
    for (hsize_t k : dims) {
      if (k != 0 && bytes > kMaxDatasetBytes / k)
        throw InputError(where + ": claims more than 64 GiB (corrupted?)");
      bytes *= k;
    }
    const uint64_t stored = H5Dget_storage_size(d);
    if (bytes > 2048 * stored + (uint64_t{1} << 20))
      throw InputError(where + ": claims " + std::to_string(bytes) + " bytes but stores " +
                       std::to_string(stored) + " (corrupted?)");
    out.dims.assign(dims.begin(), dims.end());
    out.bytes = bytes;
    return out;
  }
  // A root attribute holding one value; its type class must be `want`.
  hid_t attribute(const std::string& name, H5T_class_t want, const char* what) const {
    const std::string where = path + ": attribute " + name;
    hid_t a = readId(H5Aopen(file, name.c_str(), H5P_DEFAULT), path + ": no attribute " + name);
    Handle space(H5Aget_space(a), H5Sclose);
    Handle t(H5Aget_type(a), H5Tclose);
    const bool one = space.id >= 0 && H5Sget_simple_extent_npoints(space.id) == 1;
    const H5T_class_t c = t.id >= 0 ? H5Tget_class(t.id) : H5T_NO_CLASS;
    const bool ok = one && (c == want || (want == H5T_FLOAT && c == H5T_INTEGER)) &&
                    (c != H5T_STRING || H5Tis_variable_str(t.id) == 0);
    if (!ok) {
      H5Aclose(a);
      throw InputError(where + ": not " + what + " (corrupted?)");
    }
    return a;
  }
};

EpisodeReader::EpisodeReader(const std::string& path) : impl_(new Impl) {
  quiet();
  impl_->path = path;
  impl_->file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (impl_->file < 0) {
    delete impl_;
    throw InputError(path + ": not a readable HDF5 file (truncated or corrupted?)");
  }
}

EpisodeReader::~EpisodeReader() {
  if (impl_->file >= 0) H5Fclose(impl_->file);
  delete impl_;
}

std::vector<std::string> EpisodeReader::datasets() const {
  std::vector<std::string> out;
  auto visit = [](hid_t, const char* name, const H5O_info_t* info, void* op) -> herr_t {
    if (info->type == H5O_TYPE_DATASET)
      static_cast<std::vector<std::string>*>(op)->push_back(std::string("/") + name);
    return 0;
  };
  checkRead(H5Ovisit(impl_->file, H5_INDEX_NAME, H5_ITER_INC, visit, &out),
            impl_->path + ": cannot list datasets (corrupted?)");
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<size_t> EpisodeReader::shape(const std::string& name) const {
  Handle d(impl_->open(name), H5Dclose);
  return impl_->info(name, d.id).dims;
}

Dtype EpisodeReader::dtype(const std::string& name) const {
  Handle d(impl_->open(name), H5Dclose);
  return impl_->info(name, d.id).type;
}

std::vector<uint8_t> EpisodeReader::read(const std::string& name) const {
  Handle d(impl_->open(name), H5Dclose);
  const Impl::Info in = impl_->info(name, d.id);
  std::vector<uint8_t> out(in.bytes);
  checkRead(H5Dread(d.id, nativeType(in.type), H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()),
            impl_->path + ": cannot read " + name + " (corrupted?)");
  return out;
}

std::vector<uint8_t> EpisodeReader::frame(const std::string& name, size_t index) const {
  return frames(name, index, 1);
}

std::vector<uint8_t> EpisodeReader::frames(const std::string& name, size_t first,
                                           size_t count) const {
  Handle d(impl_->open(name), H5Dclose);
  const Impl::Info in = impl_->info(name, d.id);
  const auto& dims = in.dims;
  if (dims.empty() || count == 0 || first >= dims[0] || count > dims[0] - first)
    throw std::out_of_range(impl_->path + ": " + name + " has no frames " + std::to_string(first) +
                            ".." + std::to_string(first + count - 1));
  std::vector<hsize_t> start(dims.size(), 0), n(dims.begin(), dims.end());
  start[0] = first;
  n[0] = count;
  std::vector<uint8_t> out(in.bytes / dims[0] * count);
  Handle space(readId(H5Dget_space(d.id), impl_->path + ": " + name + ": no dataspace"), H5Sclose);
  H5Sselect_hyperslab(space.id, H5S_SELECT_SET, start.data(), nullptr, n.data(), nullptr);
  Handle mem(H5Screate_simple(static_cast<int>(n.size()), n.data(), nullptr), H5Sclose);
  checkRead(H5Dread(d.id, nativeType(in.type), mem.id, space.id, H5P_DEFAULT, out.data()),
            impl_->path + ": cannot read " + name + " frames " + std::to_string(first) + ".." +
                std::to_string(first + count - 1) + " (corrupted?)");
  return out;
}

std::string EpisodeReader::stringAttribute(const std::string& name) const {
  Handle a(impl_->attribute(name, H5T_STRING, "a string"), H5Aclose);
  Handle t(H5Aget_type(a.id), H5Tclose);
  const size_t size = H5Tget_size(t.id);
  if (size == 0 || size > (1u << 20))
    throw InputError(impl_->path + ": attribute " + name + ": not a string (corrupted?)");
  std::string s(size, '\0');
  checkRead(H5Aread(a.id, t.id, s.data()), impl_->path + ": cannot read attribute " + name);
  while (!s.empty() && s.back() == '\0') s.pop_back();
  if (s == " ") s.clear();  // how the writer stores an empty string
  return s;
}

double EpisodeReader::numberAttribute(const std::string& name) const {
  Handle a(impl_->attribute(name, H5T_FLOAT, "a number"), H5Aclose);
  double v = 0;
  checkRead(H5Aread(a.id, H5T_NATIVE_DOUBLE, &v), impl_->path + ": cannot read attribute " + name);
  return v;
}

}  // namespace dt
