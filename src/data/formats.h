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
std::unique_ptr<DataSetWriter> gns_writer(const std::string& dir, const Metadata& source);

// ---- DMCF msgpack.zst (data/dmcf_msgpack.cpp)
// Decodes a msgpack frame list (already decompressed) into trajectories, split where frame_id restarts at 0.
std::vector<Trajectory> decode_dmcf_frames(std::string_view msgpack_bytes);
std::string zstd_decompress(const std::string& file);
std::vector<Trajectory> read_dmcf_file(const std::string& file);
// One trajectory as a frame list: box/box_normals in the first frame only, as DeepLagrangianFluids writes.
std::string encode_dmcf_frames(const Trajectory& t);
void write_dmcf_file(const std::string& file, const Trajectory& t);
std::unique_ptr<TrajectoryReader> dmcf_reader(const std::vector<std::string>& files);
// Non-fluid particles must be static; they become boundary samples with estimated normals. Trajectories
// without boundary samples get walls sampled from the bounds when options.walls is set; missing velocities
// become forward differences (v_t = (x_{t+1} - x_t) / dt, the last frame repeating the one before), as in the
// reference conversion.
std::unique_ptr<DataSetWriter> dmcf_writer(const std::string& dir, const Metadata& source,
                                           const WriteOptions& options);
// The trajectory as DMCF holds it (see dmcf_writer).
Trajectory to_dmcf_trajectory(const Trajectory& t, const Metadata& md, const WriteOptions& options);

// ---- HDF5 (data/hdf5_format.cpp)
std::unique_ptr<TrajectoryReader> hdf5_reader(const std::string& file, const Metadata& md, ReadOptions options);
std::unique_ptr<DataSetWriter> hdf5_writer(const std::string& dir, const Metadata& source);
// The dim of the first trajectory's position in an .h5 file (for a data set without metadata.json).
int hdf5_probe_dim(const std::string& file);

// ---- shared (data/dataset.cpp)
// Our metadata.json beside HDF5 and DMCF data: the LagrangeBench keys (sequence_length = frames) plus
// "particle_roles". Every key is optional; a present key is checked.
Metadata read_metadata_json(const std::string& file);
nlohmann::json metadata_json(const Metadata& md);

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
