// The per-format pieces data/dataset.cpp assembles; tests and the fuzz target use them directly.
#pragma once

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "data/dataset.h"
#include "data/fluid_view.h"
#include "data/hdf5_frames.h"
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
// Writes each trajectory's fluid_and_boundary view.
std::unique_ptr<DataSetWriter> dmcf_writer(const std::string& dir, const Metadata& source,
                                           const WriteOptions& options);

// ---- HDF5 (data/hdf5_format.cpp)
std::unique_ptr<TrajectoryReader> hdf5_reader(const std::string& file, const Metadata& md, ReadOptions options);
std::unique_ptr<DataSetWriter> hdf5_writer(const std::string& dir, const Metadata& source);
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

nlohmann::json read_json_file(const std::string& file);

}  // namespace dmcf::data
