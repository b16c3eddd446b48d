// Data sets on disk: format detection, streaming readers per split, and writers. A data set is splits
// (train/valid/test) of trajectories; readers hand out one trajectory at a time so that a multi-GB split is
// never held whole.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "data/boundary.h"
#include "data/model.h"

namespace dmcf::data {

enum class Format { gns, dmcf, hdf5 };
const char* format_name(Format f);
Format format_from_name(const std::string& name);  // throws std::invalid_argument

struct ReadOptions {
  // false: fill shapes, types and the small arrays but leave position/velocity empty where the format can skip
  // the bulk data (HDF5); GNS and DMCF must read (and check) everything anyway.
  bool bulk = true;
};

class TrajectoryReader {
 public:
  virtual ~TrajectoryReader() = default;
  // Fills `out` with the next trajectory, reusing its buffers. Returns false after the last one. Throws
  // std::runtime_error naming the file and the trajectory.
  virtual bool next(Trajectory& out) = 0;
  // Bytes of the split's files read so far and in all, for progress.
  virtual std::uint64_t bytes_done() const = 0;
  virtual std::uint64_t bytes_total() const = 0;
};

struct Split {
  std::string name;                // train, valid, test, or the file's stem for a single file
  std::vector<std::string> files;  // the files holding it, in reading order
};

struct DataSet {
  Format format = Format::hdf5;
  std::string path;
  Metadata metadata;
  std::vector<Split> splits;

  std::unique_ptr<TrajectoryReader> open(const Split& split, ReadOptions options = {}) const;
  // The split called `name`; throws std::runtime_error naming the data set and its splits when it has none.
  const Split& split(const std::string& name) const;
};

// Detects the format of PATH: a GNS directory (metadata.json + *.tfrecord), a DMCF directory
// ({train,valid,test}/*.msgpack.zst) or single .msgpack.zst file, an HDF5 directory (*.h5 [+ metadata.json])
// or single .h5 file. Reads and checks the metadata; throws std::runtime_error naming what is wrong. DMCF files
// are 3D; a DMCF data set whose metadata.json says "dim": 2 holds 2D data with z = 0, which its reader drops
// (refusing any z != 0).
DataSet open_dataset(const std::string& path);

// Writes one data set into a directory, split by split.
class DataSetWriter {
 public:
  virtual ~DataSetWriter() = default;
  virtual void begin_split(const std::string& name) = 0;
  virtual void write(const Trajectory& t) = 0;
  virtual void end_split() = 0;
  // Writes what needs every trajectory seen (metadata.json with statistics computed where the source had none).
  virtual void finish() = 0;
};

// What a trajectory can hold beyond positions and particle types, by the names `dmcf convert --allow-loss` takes.
enum class Field { velocity, gravity, boundary, mass, viscosity, scene_id, step_context, particle_type };
const char* field_name(Field f);
Field field_from_name(const std::string& name);  // throws std::invalid_argument

// What a writer adds for formats that need more than the source has (DMCF: wall particles and normals), and
// what it may leave out.
struct WriteOptions {
  // Walls sampled from the bounds for trajectories without boundary samples (DMCF output only). Unset:
  // convert_dataset uses the reference sampling for GNS sources (whose walls are implicit in the bounds) unless
  // their metadata says the box is periodic, and none for other sources.
  std::optional<WallSampling> walls;
  // Kernel width for the normals of static non-fluid particles turned into boundary samples (DMCF output);
  // 0: half a cell of a 65-cell grid over the walls' outer extent, as the reference conversion.
  double normal_sigma = 0;
  // What the writer may leave out where its format cannot hold it. A writer refuses (std::runtime_error, before
  // writing the trajectory) to lose anything else: GNS holds velocities only as forward differences, gravity only
  // as one for the whole data set, boundary samples only as the walls sampled from the bounds (metadata.json
  // says so, and its reader makes them again), and no mass, viscosity or scene id; DMCF holds no step_context
  // and one fluid particle type. HDF5 holds everything.
  std::set<Field> allow_loss;
};

// A writer for `format` into directory `dir` (created if missing); `source` is the source's metadata.
std::unique_ptr<DataSetWriter> make_writer(Format format, const std::string& dir, const Metadata& source,
                                           const WriteOptions& options = {});

// Called with (bytes done, bytes total) of the split being read.
using ProgressFn = std::function<void(const std::string& split, std::uint64_t done, std::uint64_t total)>;

// Converts a whole data set into directory `dst` (output::write_directory: complete or not at all). An
// existing dst that is not an empty directory is refused unless `overwrite`; one that is or holds the source
// always is. A DMCF source whose metadata.json states no bounds and whose coordinates are z = 0 throughout
// (see is_planar) is converted as 2D.
void convert_dataset(const DataSet& src, const std::string& dst, Format to, const ProgressFn& progress = {},
                     const WriteOptions& options = {}, bool overwrite = false);

// The data set as HDF5, whose frames can be read on demand (Hdf5Frames): `ds` itself when it is HDF5, else a copy
// converted once into CACHE_ROOT/NAME-HASH (HASH of the source's absolute path) and reused while the source's
// files keep their sizes and modification times, which CACHE_ROOT/NAME-HASH/source.json records (written last,
// so an interrupted conversion is redone). Processes converting the same source at once agree on one copy.
DataSet hdf5_copy(const DataSet& ds, const std::string& cache_root, const ProgressFn& progress = {});

// Whether a DMCF data set may be 2D stored as 3D (3D and no bounds stated), and whether it is: z = 0 in every
// position, velocity, gravity, boundary sample and normal. Reads the whole data set.
bool may_be_planar(const DataSet& ds);
bool is_planar(const DataSet& ds);

// Per-split summary for `dmcf inspect`.
struct TypeCount {
  std::int64_t min = INT64_MAX, max = 0, total = 0;  // per trajectory (min, max) and over the split
  std::int64_t trajectories = 0;                      // trajectories that have the type
};
struct SplitSummary {
  std::string name;
  std::int64_t trajectories = 0;
  std::int64_t frames_min = INT64_MAX, frames_max = 0;
  std::int64_t particles_min = INT64_MAX, particles_max = 0;
  std::int64_t boundary_min = INT64_MAX, boundary_max = 0;
  std::map<std::int64_t, TypeCount> types;
  bool planar = true;  // z = 0 throughout (only determined for DMCF data that may_be_planar; else false)
};
SplitSummary summarize(const DataSet& ds, const Split& split, const ProgressFn& progress = {});

}  // namespace dmcf::data
