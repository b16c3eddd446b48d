// The per-format pieces data/dataset.cpp assembles; tests and the fuzz target use them directly.
#pragma once

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "data/dataset.h"
#include "data/model.h"
#include "data/tfrecord.h"

namespace dmcf::data {

// ---- GNS (data/gns.cpp)
// metadata.json of a GNS data set; every key formats.md 1.3 requires is checked.
Metadata read_gns_metadata(const std::string& file);
nlohmann::json gns_metadata_json(const Metadata& md);
// Decodes one CRC-checked record (a tf.train.SequenceExample) into `out`. The record's storage becomes the
// positions (the buffers are swapped, not copied). Throws std::runtime_error without the file name.
void decode_gns_record(RecordBuffer& rec, const Metadata& md, Trajectory& out);
void write_gns_record(TFRecordWriter& w, const Trajectory& t);
std::unique_ptr<TrajectoryReader> gns_reader(const std::string& file, const Metadata& md);
std::unique_ptr<DataSetWriter> gns_writer(const std::string& dir, const Metadata& source,
                                          const WriteOptions& options);

// ---- DMCF msgpack.zst (data/dmcf_msgpack.cpp)
// Decodes a msgpack frame list (already decompressed) into trajectories as stored (3D), split where frame_id
// restarts at 0. Throws std::runtime_error without the file name.
std::vector<Trajectory> decode_dmcf_frames(std::string_view msgpack_bytes);
// Decompresses every zstd frame of `packed`, verifying the content checksum of each frame that has one.
// Throws std::runtime_error without the file name.
std::string zstd_decompress(std::string_view packed);
// zstd_decompress + decode_dmcf_frames: the trajectories of one .msgpack.zst file's bytes, as stored.
std::vector<Trajectory> decode_dmcf_file(std::string_view packed);
std::vector<Trajectory> read_dmcf_file(const std::string& file);  // decode_dmcf_file; errors name the file
// One trajectory as a frame list: box/box_normals in the first frame only, as DeepLagrangianFluids writes; 2D
// data padded with z = 0.
std::string encode_dmcf_frames(const Trajectory& t);
// Writes the frames zstd-compressed, with a content checksum.
void write_dmcf_file(const std::string& file, const Trajectory& t);
// Reads the files of a split as the data set `md` describes it: 2D (z dropped) where md.dim is 2, the particles
// of md's one fluid type, completed from md (complete_from_metadata).
std::unique_ptr<TrajectoryReader> dmcf_reader(const std::vector<std::string>& files, const Metadata& md);
// The one type id with the role fluid in a DMCF data set's role table; throws std::runtime_error otherwise.
std::int64_t dmcf_fluid_type(const Metadata& md);
// "" when z is 0 in every position, velocity, gravity, boundary sample and normal of a 3D trajectory, else where
// it is not ("position z = 0.5 at frame 3, particle 2"); 3D only.
std::string first_nonzero_z(const Trajectory& t);
// A planar 3D trajectory as 2D; when it is not planar, throws std::runtime_error "<expected>, but <where z is
// not 0>" (first_nonzero_z).
void drop_z(Trajectory& t, const std::string& expected);
// Non-fluid particles must be static; they become boundary samples with estimated normals. Trajectories
// without boundary samples get walls sampled from the bounds when options.walls is set; missing velocities
// become forward differences (forward_difference_velocity), as in the reference conversion.
std::unique_ptr<DataSetWriter> dmcf_writer(const std::string& dir, const Metadata& source,
                                           const WriteOptions& options);
// The trajectory as DMCF holds it (see dmcf_writer).
Trajectory to_dmcf_trajectory(const Trajectory& t, const Metadata& md, const WriteOptions& options);

// ---- HDF5 (data/hdf5_format.cpp)
std::unique_ptr<TrajectoryReader> hdf5_reader(const std::string& file, const Metadata& md, ReadOptions options);
std::unique_ptr<DataSetWriter> hdf5_writer(const std::string& dir, const Metadata& source);
// Random access to the trajectories of one HDF5 split file: their headers, read when it is opened, and any range
// of frames, read through hyperslabs of the chunked datasets (our writer's chunks hold whole frames). Safe to use
// from several threads (the reads of all instances are serialised: HDF5 is not thread-safe).
class Hdf5Frames {
 public:
  Hdf5Frames(const std::string& file, const Metadata& md);  // throws naming the file and the group
  ~Hdf5Frames();
  Hdf5Frames(const Hdf5Frames&) = delete;
  Hdf5Frames& operator=(const Hdf5Frames&) = delete;
  std::size_t size() const;
  // Trajectory k as hdf5_reader gives it with bulk = false (no position or velocity).
  const Trajectory& header(std::size_t k) const;
  // Frames per chunk of trajectory k's positions (1 when they are not chunked): a read decodes whole chunks.
  std::int64_t chunk_frames(std::size_t k) const;
  // Frames [first, first + count) of trajectory k into `out`: the header with those frames' positions and
  // velocities, as the whole trajectory has them (velocities computed from positions included), checked to be
  // finite. Throws std::runtime_error naming the file, the trajectory and the frames when they cannot be read or
  // when the file has changed (size or modification time) since it was opened.
  void read(std::size_t k, std::int64_t first, std::int64_t count, Trajectory& out) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};
// The dim of the first trajectory's position in an .h5 file (for a data set without metadata.json).
int hdf5_probe_dim(const std::string& file);

// ---- shared (data/dataset.cpp)
// Our metadata.json beside HDF5 and DMCF data: the LagrangeBench keys (sequence_length = frames) plus
// "particle_roles" and the shared keys. Every key is optional; a present key is checked.
Metadata read_metadata_json(const std::string& file);
nlohmann::json metadata_json(const Metadata& md);
// The keys of what every trajectory shares (Metadata::gravity, sampled_walls, forward_difference_velocity), the
// same in every format's metadata.json: "gravity" [dim], "sampled_walls" {"layers", "spacing"},
// "velocity_from_positions": "forward_difference". md.dim must be set before reading.
bool is_shared_key(const std::string& key);
void read_shared_keys(const nlohmann::json& j, Metadata& md, const std::string& file);
void write_shared_keys(const Metadata& md, nlohmann::json& j);

// Throws "trajectory K: FORMAT cannot hold WHAT, WHAT and WHAT (--allow-loss a,b leaves them out)" for the
// losses whose field options.allow_loss does not name; each loss says what is lost.
void refuse_losses(const Trajectory& t, Format format, const std::vector<std::pair<Field, std::string>>& losses,
                   const WriteOptions& options);

// Collects what metadata.json needs from the trajectories written: frame counts, bounds and finite-difference
// statistics where the source metadata has none.
class MetadataAccumulator {
 public:
  // derive_bounds: bounds from the positions' extent when the source has none (GNS needs bounds; the other
  // formats leave them unknown rather than guess).
  MetadataAccumulator(Metadata source, bool derive_bounds) : md_(std::move(source)), derive_bounds_(derive_bounds) {}
  void observe(const Trajectory& t);
  // The source metadata completed with what was observed.
  Metadata result() const;

 private:
  Metadata md_;
  bool derive_bounds_;
  std::int64_t frames_ = -1;  // -1 none seen, 0 differing
  std::vector<double> lo_, hi_;
  std::vector<double> vs_, vss_, as_, ass_;
  double vn_ = 0, an_ = 0;
  double dt_ = 0;
};

// Writes `bytes` to `file` (metadata.json, a .msgpack.zst); throws naming the file.
void write_whole_file(const std::string& file, const std::string& bytes);
nlohmann::json read_json_file(const std::string& file);

}  // namespace dmcf::data
