// Training data read on demand: HDF5 frame ranges against whole reads, the HDF5 copy of other formats, prefetch
// order, and runs that read from disk against runs in memory (the frame cache and clips: tests/scene).
#include <ATen/ATen.h>
#include <catch2/catch.hpp>
#include <torch/serialize.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <random>
#include <thread>

#include "config/config.h"
#include "data/dataset.h"
#include "data/formats.h"
#include "model_file/model_file.h"
#include "scene/source.h"
#include "train/trainer.h"
#include "train_test_util.h"

namespace fs = std::filesystem;
using namespace dmcf::train::test;
using dmcf::data::Trajectory;

namespace {

std::vector<float> frames_of(const std::vector<float>& v, int64_t first, int64_t count, int64_t row) {
  return {v.begin() + first * row, v.begin() + (first + count) * row};
}

// The train split's one file.
std::string split_file(const fs::path& dir) { return (dir / "train.h5").string(); }

}  // namespace

TEST_CASE("Hdf5Frames: every range of frames equals those frames of the whole trajectory, velocities computed "
          "from positions too", "[train][data]") {
  // 20,000 particles: 160 kB frames, 6 to a chunk, so that ranges start and end inside chunks and span several.
  for (const bool forward : {false, true}) {
    INFO("forward-difference velocities: " << forward);
    const fs::path dir = write_random("frames-" + std::to_string(forward), 23, 20000, forward);
    const auto ds = dmcf::data::open_dataset(dir.string());
    auto reader = ds.open(ds.split("train"));
    std::vector<Trajectory> whole(2);
    for (auto& t : whole) REQUIRE(reader->next(t));
    REQUIRE(!whole[0].velocity.empty());
    CHECK(whole[1].velocity.empty() == !forward);
    const dmcf::data::Hdf5Frames frames(split_file(dir), ds.metadata);
    REQUIRE(frames.size() == 2);
    CHECK(frames.header(1).frames == 23);
    CHECK(frames.header(1).position.empty());
    const int64_t row = 20000 * 2;
    for (std::size_t k = 0; k < 2; ++k)
      for (const auto& [first, count] : std::vector<std::pair<int64_t, int64_t>>{
               {0, 1}, {0, 23}, {22, 1}, {5, 2}, {4, 9}, {17, 6}, {11, 1}, {21, 2}}) {
        INFO("trajectory " << k << ", frames " << first << " + " << count);
        Trajectory part;
        frames.read(k, first, count, part);
        CHECK(part.frames == count);
        CHECK(part.position == frames_of(whole[k].position, first, count, row));
        CHECK(part.velocity.empty() == whole[k].velocity.empty());
        if (!whole[k].velocity.empty()) CHECK(part.velocity == frames_of(whole[k].velocity, first, count, row));
      }
    Trajectory none;
    CHECK_THROWS_AS(frames.read(0, 20, 4, none), std::out_of_range);
    fs::remove_all(dir);
  }
}

TEST_CASE("Hdf5Frames: a file that changes, is truncated or is corrupt names the file and the frames",
          "[train][data]") {
  const fs::path dir = write_random("changed", 23, 20000, false);
  const auto ds = dmcf::data::open_dataset(dir.string());
  const std::string file = split_file(dir);
  Trajectory t;
  {
    const dmcf::data::Hdf5Frames frames(file, ds.metadata);
    frames.read(1, 3, 4, t);
    std::ofstream(file, std::ios::app) << "appended";
    CHECK_THROWS_WITH(frames.read(1, 3, 4, t), Catch::StartsWith(file + ": changed since it was opened") &&
                                                   Catch::Contains("when reading frames 3 to 6 of trajectory 1"));
  }
  {
    const dmcf::data::Hdf5Frames frames(file, ds.metadata);
    fs::resize_file(file, fs::file_size(file) / 2);
    CHECK_THROWS_WITH(frames.read(0, 0, 2, t), Catch::StartsWith(file + ": changed since it was opened"));
  }
  // Bytes flipped inside the frames (of the second trajectory: the file's last quarter) fail their chunk's
  // checksum: the read names the group and the frames.
  fs::remove_all(dir);
  write_random("changed", 23, 20000, false);
  const auto size = fs::file_size(file);
  {
    std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(std::streamoff(size * 7 / 8));
    f.write("\x55\xaa\x55\xaa", 4);
  }
  const dmcf::data::Hdf5Frames frames(file, ds.metadata);
  int failed = 0;
  for (int64_t f = 0; f < 23; ++f) {
    try {
      frames.read(1, f, 1, t);
    } catch (const std::runtime_error& e) {
      ++failed;
      CHECK_THAT(e.what(), Catch::StartsWith(file + ": group '00001' (trajectory 1): cannot read frames " +
                                             std::to_string(f) + " to " + std::to_string(f)));
    }
  }
  CHECK(failed > 0);
  CHECK(failed < 23);
  fs::remove_all(dir);
}


TEST_CASE("hdf5_copy: converts once, reuses the copy while the source is unchanged, converts again when it "
          "changes", "[train][data]") {
  const fs::path cache_root = temp("hdf5-copy"), gns = temp("gns-copy");
  const RemoveAtExit cleanup{cache_root}, gns_cleanup{gns};
  fs::remove_all(gns);
  dmcf::data::convert_dataset(dmcf::data::open_dataset(tiny_data()), gns.string(), dmcf::data::Format::gns, {},
                              gns_losses());
  const auto ds = dmcf::data::open_dataset(gns.string());
  CHECK(dmcf::data::hdf5_copy(dmcf::data::open_dataset(tiny_data()), cache_root.string()).path ==
        dmcf::data::open_dataset(tiny_data()).path);  // HDF5 is read as it is
  const auto first = dmcf::data::hdf5_copy(ds, cache_root.string());
  const fs::path stamp = fs::path(first.path) / "source.json";
  REQUIRE(fs::exists(stamp));
  CHECK(fs::path(first.path).parent_path() == cache_root);
  const auto written = fs::last_write_time(stamp);
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  CHECK(dmcf::data::hdf5_copy(ds, cache_root.string()).path == first.path);
  CHECK(fs::last_write_time(stamp) == written);
  const fs::path train = gns / "train.tfrecord";
  fs::last_write_time(train, fs::last_write_time(train) + std::chrono::seconds(1));
  CHECK(dmcf::data::hdf5_copy(ds, cache_root.string()).path == first.path);
  CHECK(fs::last_write_time(stamp) != written);
  // One copy per source: no temporaries are left beside it.
  CHECK(std::distance(fs::directory_iterator(cache_root), fs::directory_iterator()) == 1);
}

TEST_CASE("BatchLoader: each iteration's prefetched share equals the batch drawn and read then, for every rank",
          "[train][data]") {
  const fs::path cfg = write_config("loader.yaml", "  batch_size: 3\n  window: [2]\n  window_boundaries: []\n"
                                                   "  wmax: [0, 3]\n  wmax_boundaries: [2]\n");
  const auto config = dmcf::config::load_config(cfg.string());
  fs::remove(cfg);
  const dmcf::ModelPtr model = dmcf::build_model(config);
  const auto ds = dmcf::data::open_dataset(tiny_data());
  const auto source = dmcf::scene::open_source(ds, "train", {{}, 2}, 1.0,
                                               std::make_shared<dmcf::scene::FrameCache>(1 << 20));
  const auto memory = dmcf::scene::open_source(ds, "train", {{}, 2}, 1.0, nullptr);
  for (int world : {1, 2}) {
    for (int rank = 0; rank < world; ++rank) {
      dmcf::train::BatchLoader loader(config.train, *source, *model, rank, world);
      for (int64_t it : {0, 1, 2, 3, 7, 8}) {  // 7 is not the prefetched 4: it is read then
        INFO("world " << world << " rank " << rank << " iteration " << it);
        const auto items = loader.take(it, 9);
        const auto batch = dmcf::train::draw_batch(config.train, it, source->trajectories(), *model);
        std::size_t b = std::size_t(rank);
        for (const auto& x : items) {
          REQUIRE(b < batch.size());
          const auto& want = batch[b].sample;
          const auto& got = x.item.sample;
          CHECK(got.trajectory == want.trajectory);
          CHECK(got.start + x.clip.offset == want.start);
          CHECK(got.pre_steps == want.pre_steps);
          CHECK(got.window == want.window);
          CHECK(got.scene == x.clip.scene.get());
          CHECK(at::equal(x.item.noise.positions, batch[b].noise.positions));
          // The clip holds the sample's frames as the whole trajectory does.
          const auto& whole = *memory->clip(want.trajectory, 0, 1).scene;
          const auto [first, end] = dmcf::train::sample_frames(want, model->input_frames());
          CHECK(at::equal(got.scene->positions.slice(0, first - x.clip.offset, end - x.clip.offset),
                          whole.positions.slice(0, first, end)));
          b += std::size_t(world);
        }
        CHECK(b >= batch.size());
        CHECK(b < batch.size() + std::size_t(world));
      }
    }
  }
}

TEST_CASE("dmcf train: frames read on demand without a cache train as the data in memory, bit for bit",
          "[train][data]") {
  const fs::path cfg = write_config("on-demand.yaml", "  iterations: 4\n  batch_size: 2\n  window: [2]\n"
                                                      "  window_boundaries: []\n  wmax: [2]\n  wmax_boundaries: []\n"
                                                      "  validate_every: 2\n");
  const fs::path disk = temp("run-disk"), memory = temp("run-memory");
  fs::remove_all(disk);
  fs::remove_all(memory);
  const std::string common = " --data " + tiny_data() + " --threads 1 --config " + cfg.string();
  REQUIRE(run_dmcf("train --out " + disk.string() + common + " --set data.cache_mb=0").first == 0);
  REQUIRE(run_dmcf("train --out " + memory.string() + common + " --set data.cache_mb=all").first == 0);
  // Every column but the seconds (loss, pre-rollout steps, validation distance) is the same.
  const auto rows = [](const fs::path& run) {
    std::vector<std::string> out;
    std::istringstream in(read(run / "metrics.csv"));
    for (std::string line; std::getline(in, line);) {
      const auto seconds = line.rfind(',', line.rfind(',') - 1);
      out.push_back(line.substr(0, seconds) + line.substr(line.rfind(',')));
    }
    return out;
  };
  CHECK(rows(disk).size() == 5);
  CHECK(rows(disk) == rows(memory));
  const auto a = dmcf::load_model((disk / "model").string()), b = dmcf::load_model((memory / "model").string());
  for (const auto& p : a.model->named_parameters()) CHECK(at::equal(p.value(), b.model->named_parameters()[p.key()]));
  const auto bad = run_dmcf("train --out " + temp("run-bad").string() + common + " --set data.cache_mb=lots");
  CHECK(bad.first == 1);
  CHECK_THAT(bad.second, Catch::Contains("data.cache_mb") && Catch::Contains("an integer >= 0 (MB) or all"));
  fs::remove_all(disk);
  fs::remove_all(memory);
  fs::remove(cfg);
}

TEST_CASE("dmcf train: a data file that changes during training stops the run with one line naming it and the "
          "frames, and leaves the last checkpoint intact", "[train][data]") {
  const fs::path cfg = write_config("changing.yaml", "  iterations: 100000\n  window: [1]\n  window_boundaries: []\n"
                                                     "  wmax: [0]\n  wmax_boundaries: []\n  validate_every: 0\n"
                                                     "  checkpoint_every: 2\n");
  const fs::path data = temp("changing-data"), run = temp("run-changing");
  fs::remove_all(data);
  fs::remove_all(run);
  fs::copy(tiny_data(), data);
  std::pair<int, std::string> result;
  std::thread train([&] {
    result = run_dmcf("train --config " + cfg.string() + " --data " + data.string() + " --out " + run.string() +
                      " --threads 1 --set data.cache_mb=0");
  });
  // Once a checkpoint is written (the first at iteration 2), the training file changes.
  const auto checkpointed = [&] {
    std::error_code ec;
    return !fs::is_empty(run / "checkpoints", ec) && !ec;
  };
  for (int k = 0; k < 600 && !checkpointed(); ++k) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  CHECK(checkpointed());
  std::ofstream(data / "train.h5", std::ios::app) << "appended";
  train.join();
  CHECK(result.first == 1);
  INFO(result.second);
  // The last line of stderr (after the progress lines) is the error.
  REQUIRE(result.second.size() > 1);
  const std::string error = result.second.substr(result.second.rfind('\n', result.second.size() - 2) + 1);
  CHECK_THAT(error, Catch::StartsWith("dmcf train: error: " + (data / "train.h5").string() +
                                      ": changed since it was opened") &&
                        Catch::Contains("when reading frames"));
  std::vector<fs::path> kept;
  for (const auto& e : fs::directory_iterator(run / "checkpoints")) kept.push_back(e.path());
  REQUIRE(!kept.empty());
  torch::serialize::InputArchive archive;
  CHECK_NOTHROW(archive.load_from(std::max_element(kept.begin(), kept.end())->string()));
  fs::remove_all(data);
  fs::remove_all(run);
  fs::remove(cfg);
}

TEST_CASE("dmcf train on GNS data trains from an HDF5 copy in DMCF_CACHE, made once", "[train][data]") {
  const fs::path gns = temp("gns-train"), cache = temp("gns-cache"), run = temp("run-gns");
  const RemoveAtExit cleanup{gns}, cache_cleanup{cache}, run_cleanup{run};
  fs::remove_all(gns);
  dmcf::data::convert_dataset(dmcf::data::open_dataset(tiny_data()), gns.string(), dmcf::data::Format::gns, {},
                              gns_losses());
  const fs::path cfg = write_config("gns-train.yaml", "  iterations: 2\n  window: [1]\n  window_boundaries: []\n"
                                                      "  wmax: [0]\n  wmax_boundaries: []\n  validate_every: 1\n");
  const std::string train = "DMCF_CACHE=" + cache.string() + " " + DMCF_BINARY + " train --config " + cfg.string() +
                            " --data " + gns.string() + " --threads 1 --overwrite --out " + run.string();
  const auto first = run_command(train);
  INFO(first.second);
  REQUIRE(first.first == 0);
  CHECK_THAT(first.second, Catch::Contains(gns.string() + " is gns data: reading its frames on demand from an HDF5 "
                                           "copy in " + (cache / "hdf5").string()));
  std::vector<fs::path> copies;
  for (const auto& e : fs::directory_iterator(cache / "hdf5")) copies.push_back(e.path());
  REQUIRE(copies.size() == 1);
  const auto made = fs::last_write_time(copies[0] / "source.json");
  REQUIRE(run_command(train).first == 0);
  CHECK(fs::last_write_time(copies[0] / "source.json") == made);
  fs::remove(cfg);
}
