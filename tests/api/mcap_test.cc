// The MCAP writer's records, read back by a small independent walker (the spec's layouts),
// and ddrive's mapping of runs onto channels. The reference reader (@mcap/core) reads the same
// files in tests/api/mcap (node).
#include <gtest/gtest.h>
#include <zstd.h>

#include <cstring>
#include <map>

#include "ddrive/api/config_json.h"
#include "ddrive/api/frame_codec.h"
#include "ddrive/api/json_input.h"
#include "ddrive/api/mcap_writer.h"
#include "ddrive/api/run_mcap.h"
#include "ddrive/core/simulation.h"

namespace ddrive::api {
namespace {

using mcap::Opcode;

// Little-endian reads at `at` in `bytes`, advancing it.
struct Cursor {
  std::string_view bytes;
  std::size_t at = 0;
  template <typename T>
  T read() {
    T value{};
    EXPECT_LE(at + sizeof(T), bytes.size());
    if (at + sizeof(T) > bytes.size()) return value;
    std::memcpy(&value, bytes.data() + at, sizeof(T));
    at += sizeof(T);
    return value;
  }
  std::string_view read_bytes(std::size_t n) {
    EXPECT_LE(at + n, bytes.size());
    const std::string_view out = bytes.substr(at, n);
    at += n;
    return out;
  }
  std::string_view read_string() { return read_bytes(read<std::uint32_t>()); }
};

struct Record {
  Opcode opcode;
  std::size_t offset;  // of the opcode
  std::string_view content;
};

// The records of `bytes` from `at` on, up to `end`.
std::vector<Record> records(std::string_view bytes, std::size_t at, std::size_t end) {
  std::vector<Record> out;
  while (at < end) {
    Cursor c{bytes, at};
    const auto opcode = static_cast<Opcode>(c.read<std::uint8_t>());
    const auto length = c.read<std::uint64_t>();
    out.push_back({opcode, at, c.read_bytes(length)});
    at = c.at;
  }
  EXPECT_EQ(at, end);
  return out;
}

std::string decompress(std::string_view compressed, std::size_t size) {
  std::string out(size, '\0');
  const std::size_t n = ZSTD_decompress(out.data(), size, compressed.data(), compressed.size());
  EXPECT_FALSE(ZSTD_isError(n));
  EXPECT_EQ(n, size);
  return out;
}

TEST(Crc32, MatchesTheStandardCheckValue) {
  // The CRC-32/ISO-HDLC check value of "123456789" (zlib's crc32): 0xCBF43926.
  EXPECT_EQ(mcap::crc32("123456789"), 0xCBF43926U);
  EXPECT_EQ(mcap::crc32(""), 0U);
  // Continued: crc32(b, crc32(a)) == crc32(a + b), across the 8-byte steps' boundaries.
  const std::string text = "The quick brown fox jumps over the lazy dog, twice and again.";
  for (std::size_t split = 0; split <= text.size(); split += 7) {
    const std::string_view a = std::string_view(text).substr(0, split);
    const std::string_view b = std::string_view(text).substr(split);
    EXPECT_EQ(mcap::crc32(b, mcap::crc32(a)), mcap::crc32(text)) << split;
  }
  EXPECT_EQ(mcap::crc32("The quick brown fox jumps over the lazy dog"), 0x414FA339U);
}

// A file of two channels, 1000 messages, small chunks: every record checked.
class WriterRecords : public ::testing::Test {
 protected:
  void SetUp() override {
    mcap::WriterOptions options;
    options.chunk_bytes = 4096;
    mcap::Writer writer(options);
    writer.add_schema({1, "test.Number", "jsonschema", R"({"type":"object"})"});
    writer.add_channel({1, 1, "/a", "json", {{"k", "v"}}});
    writer.add_channel({2, 1, "/b", "json", {}});
    writer.write_metadata("ddrive.test", {{"key", "value"}});
    for (std::uint32_t i = 0; i < 1000; ++i) {
      const std::string data = R"({"i":)" + std::to_string(i) + "}";
      const std::uint64_t time = 1000000ULL * i;
      writer.write_message(i % 3 == 0 ? 2 : 1, i, time, time, data);
    }
    // Streaming: bytes taken midway and at the end make the same file.
    file_ = writer.take_bytes();
    writer.finish();
    file_ += writer.take_bytes();
    chunks_ = writer.chunk_count();
  }

  // The messages met so far, walking the chunks in file order.
  struct MessageWalk {
    std::map<std::uint16_t, std::uint64_t> counts;  // by channel
    std::uint64_t last_time = 0;
    bool first = true;
  };

  // The records of Chunk record `chunk`, decompressed and checked against its CRC; each of
  // its messages within the chunk's time range and in time order across chunks.
  static std::string checked_chunk(const Record& chunk, MessageWalk& walk) {
    Cursor c{chunk.content};
    const auto start = c.read<std::uint64_t>();
    const auto end = c.read<std::uint64_t>();
    const auto size = c.read<std::uint64_t>();
    const auto crc = c.read<std::uint32_t>();
    EXPECT_EQ(c.read_string(), "zstd");
    std::string inner = decompress(c.read_bytes(c.read<std::uint64_t>()), size);
    EXPECT_EQ(crc, mcap::crc32(inner));
    EXPECT_LE(start, end);
    for (const Record& r : records(inner, 0, inner.size())) {
      if (r.opcode != Opcode::kMessage) continue;
      Cursor m{r.content};
      const auto channel = m.read<std::uint16_t>();
      m.read<std::uint32_t>();
      const auto time = m.read<std::uint64_t>();
      EXPECT_GE(time, start);
      EXPECT_LE(time, end);
      EXPECT_TRUE(walk.first || time >= walk.last_time);
      walk.first = false;
      walk.last_time = time;
      ++walk.counts[channel];
    }
    return inner;
  }

  // The message indexes after the chunk all[chunk] (records `inner`): one per channel with
  // messages, each entry at a Message record of that channel and time.
  static void expect_message_indexes(const std::vector<Record>& all, std::size_t chunk,
                                     const std::string& inner) {
    for (std::size_t j = chunk + 1; j < all.size() && all[j].opcode == Opcode::kMessageIndex; ++j) {
      Cursor x{all[j].content};
      const auto channel = x.read<std::uint16_t>();
      const auto bytes = x.read<std::uint32_t>();
      for (std::uint32_t e = 0; e < bytes / 16; ++e) {
        const auto time = x.read<std::uint64_t>();
        const auto at = x.read<std::uint64_t>();
        Cursor m{inner, at};
        EXPECT_EQ(m.read<std::uint8_t>(), 0x05);
        m.read<std::uint64_t>();
        EXPECT_EQ(m.read<std::uint16_t>(), channel);
        m.read<std::uint32_t>();
        EXPECT_EQ(m.read<std::uint64_t>(), time);
      }
    }
  }

  // After the data section (all[data_end] its DataEnd): each chunk index names its chunk's
  // place (a key of `chunks`) and length; the statistics count it all.
  void expect_chunk_indexes_and_statistics(const std::vector<Record>& all, std::size_t data_end,
                                           const std::map<std::size_t, std::string>& chunks) {
    for (std::size_t i = data_end + 1; i < all.size(); ++i) {
      Cursor c{all[i].content};
      if (all[i].opcode == Opcode::kChunkIndex) {
        c.read<std::uint64_t>();
        c.read<std::uint64_t>();
        const auto offset = c.read<std::uint64_t>();
        const auto length = c.read<std::uint64_t>();
        EXPECT_TRUE(chunks.contains(offset));
        Cursor chunk{file_, offset};
        EXPECT_EQ(chunk.read<std::uint8_t>(), 0x06);
        EXPECT_EQ(chunk.read<std::uint64_t>() + 9, length);
      } else if (all[i].opcode == Opcode::kStatistics) {
        EXPECT_EQ(c.read<std::uint64_t>(), 1000U);
        EXPECT_EQ(c.read<std::uint16_t>(), 1U);
        EXPECT_EQ(c.read<std::uint32_t>(), 2U);
        EXPECT_EQ(c.read<std::uint32_t>(), 0U);
        EXPECT_EQ(c.read<std::uint32_t>(), 1U);
        EXPECT_EQ(c.read<std::uint32_t>(), chunks_);
        EXPECT_EQ(c.read<std::uint64_t>(), 0U);
        EXPECT_EQ(c.read<std::uint64_t>(), 999000000U);
      }
    }
  }

  std::string file_;
  std::uint32_t chunks_ = 0;
};

TEST_F(WriterRecords, StartsAndEndsWithTheMagicAndTheFooterPointsAtTheSummary) {
  ASSERT_GT(file_.size(), 2 * mcap::kMagic.size());
  EXPECT_EQ(std::string_view(file_).substr(0, 8), mcap::kMagic);
  EXPECT_EQ(std::string_view(file_).substr(file_.size() - 8), mcap::kMagic);
  // Footer: opcode, length 20, summary_start, summary_offset_start, summary_crc.
  const std::size_t footer = file_.size() - 8 - (1 + 8 + 20);
  Cursor c{file_, footer};
  EXPECT_EQ(c.read<std::uint8_t>(), 0x02);
  EXPECT_EQ(c.read<std::uint64_t>(), 20U);
  const auto summary_start = c.read<std::uint64_t>();
  const auto summary_offset_start = c.read<std::uint64_t>();
  const auto summary_crc = c.read<std::uint32_t>();
  ASSERT_GT(summary_start, 0U);
  ASSERT_GT(summary_offset_start, summary_start);
  // The CRC covers the summary, its offsets and the footer up to the CRC: opcode (1), length
  // (8), summary_start (8), summary_offset_start (8).
  EXPECT_EQ(summary_crc, mcap::crc32(std::string_view(file_).substr(summary_start,
                                                                    footer + 25 - summary_start)));

  // Every summary offset names a group of records of its opcode, back to back.
  const auto offsets = records(file_, summary_offset_start, footer);
  std::map<int, int> groups;
  std::size_t next = summary_start;
  for (const Record& r : offsets) {
    ASSERT_EQ(r.opcode, Opcode::kSummaryOffset);
    Cursor o{r.content};
    const auto opcode = o.read<std::uint8_t>();
    const auto start = o.read<std::uint64_t>();
    const auto length = o.read<std::uint64_t>();
    EXPECT_EQ(start, next) << "groups are contiguous, in order";
    next = start + length;
    const auto group = records(file_, start, start + length);
    groups[opcode] = static_cast<int>(group.size());
    for (const Record& g : group) EXPECT_EQ(static_cast<int>(g.opcode), opcode);
  }
  EXPECT_EQ(next, summary_offset_start);
  EXPECT_EQ(groups[0x03], 1);  // schema
  EXPECT_EQ(groups[0x04], 2);  // channels
  EXPECT_EQ(groups[0x08], static_cast<int>(chunks_));
  EXPECT_EQ(groups[0x0D], 1);  // metadata index
  EXPECT_EQ(groups[0x0B], 1);  // statistics
}

TEST_F(WriterRecords, DataSectionHoldsCheckedChunksAndIndexesThatPointAtTheirMessages) {
  const auto all = records(file_, 8, file_.size() - 8);
  // The data section ends with DataEnd, whose CRC covers every byte before it.
  std::size_t data_end = 0;
  for (std::size_t i = 0; i < all.size(); ++i) {
    if (all[i].opcode == Opcode::kDataEnd) data_end = i;
  }
  ASSERT_GT(data_end, 0U);
  Cursor d{all[data_end].content};
  EXPECT_EQ(d.read<std::uint32_t>(),
            mcap::crc32(std::string_view(file_).substr(0, all[data_end].offset)));
  EXPECT_EQ(all.front().opcode, Opcode::kHeader);

  std::map<std::size_t, std::string> chunk_records;  // chunk offset -> its records
  MessageWalk walk;
  for (std::size_t i = 0; i < data_end; ++i) {
    if (all[i].opcode != Opcode::kChunk) continue;
    const std::string inner = checked_chunk(all[i], walk);
    expect_message_indexes(all, i, inner);
    chunk_records[all[i].offset] = inner;
  }
  EXPECT_EQ(chunk_records.size(), chunks_);
  EXPECT_GT(chunks_, 3U) << "4 KiB chunks of 1000 messages";
  // i % 3 == 0 went to channel 2: 334 of 1000.
  EXPECT_EQ(walk.counts[2], 334U);
  EXPECT_EQ(walk.counts[1], 666U);
  expect_chunk_indexes_and_statistics(all, data_end, chunk_records);
}

TEST(Writer, RefusesUnknownChannelsTakenIdsAndWritesAfterFinish) {
  mcap::Writer writer;
  EXPECT_THROW(writer.add_schema({0, "s", "jsonschema", "{}"}), std::invalid_argument);
  writer.add_schema({1, "s", "jsonschema", "{}"});
  EXPECT_THROW(writer.add_schema({1, "t", "jsonschema", "{}"}), std::invalid_argument);
  EXPECT_THROW(writer.add_channel({1, 7, "/x", "json", {}}), std::invalid_argument);
  writer.add_channel({1, 1, "/x", "json", {}});
  EXPECT_THROW(writer.write_message(2, 0, 0, 0, "{}"), std::invalid_argument);
  writer.finish();
  EXPECT_THROW(writer.write_message(1, 0, 0, 0, "{}"), std::invalid_argument);
  // An empty file: magic, header, a chunk of the schema and channel, data end, summary.
  const std::string file = writer.take_bytes();
  EXPECT_EQ(std::string_view(file).substr(file.size() - 8), mcap::kMagic);
}

RunConfig realistic_config() {
  RunConfig config;
  config.duration = 6.0;
  config.plant = PlantConfig{};
  config.plant->encoder_ticks = 1000;
  config.plant->pose_source = PoseSource::kExternal;
  config.plant->pose_noise = {0.002, 0.01};
  return config;
}

std::vector<Frame> run_frames(const RunConfig& config) {
  std::vector<Frame> frames;
  Simulation simulation(config);
  while (std::optional<Frame> frame = simulation.step()) frames.push_back(*frame);
  return frames;
}

void expect_same(const Frame& a, const Frame& b) {
  // Shortest round-trip digits: every double reads back to the same bits.
  EXPECT_EQ(a.step, b.step);
  EXPECT_EQ(a.t, b.t);
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.y, b.y);
  EXPECT_EQ(a.theta, b.theta);
  EXPECT_EQ(a.x_ref, b.x_ref);
  EXPECT_EQ(a.theta_ref, b.theta_ref);
  EXPECT_EQ(a.error, b.error);
  EXPECT_EQ(a.omega_right, b.omega_right);
  EXPECT_EQ(a.cmd_left, b.cmd_left);
  EXPECT_EQ(a.saturated, b.saturated);
  EXPECT_EQ(a.waypoint, b.waypoint);
  EXPECT_EQ(a.k, b.k);
  EXPECT_EQ(a.measured_right, b.measured_right);
  EXPECT_EQ(a.tau, b.tau);
  ASSERT_EQ(a.true_pose.has_value(), b.true_pose.has_value());
  if (a.true_pose) {
    EXPECT_EQ(a.true_pose->x, b.true_pose->x);
    EXPECT_EQ(a.true_pose->theta, b.true_pose->theta);
  }
}

TEST(DecodeFrameJson, ReadsBackWhatTheCodecWrote) {
  RunConfig path;
  path.mode = Mode::kPath;
  path.constraints.enabled = true;
  path.path.waypoints = {{0.5, 0.0}, {1.0, 0.5}, {0.5, 1.0}};
  for (const RunConfig& config : {RunConfig{}, realistic_config(), path}) {
    for (const Frame& frame : run_frames(config)) {
      std::string text;
      append_frame_json(text, frame);
      const std::optional<Frame> back = decode_frame_json(text);
      ASSERT_TRUE(back) << text;
      expect_same(frame, *back);
    }
  }
}

TEST(DecodeFrameJson, RefusesWhatIsNotAWholeFrame) {
  std::string text;
  append_frame_json(text, run_frames(RunConfig{}).at(3));
  EXPECT_TRUE(decode_frame_json(text));
  EXPECT_TRUE(decode_frame_json(" " + text + "\n"));
  // Unknown keys are skipped, whatever their value.
  EXPECT_TRUE(decode_frame_json(R"({"extra":{"a":[1,"]}"]},)" + text.substr(1)));
  EXPECT_FALSE(decode_frame_json(""));
  EXPECT_FALSE(decode_frame_json("{}"));
  EXPECT_FALSE(decode_frame_json(text.substr(0, text.size() - 1)));
  EXPECT_FALSE(decode_frame_json(text + "x"));
  std::string no_step = text;
  no_step.replace(no_step.find("\"step\""), 6, "\"stop\"");
  EXPECT_FALSE(decode_frame_json(no_step));
  std::string bad_number = text;
  bad_number.replace(bad_number.find("\"t\":") + 4, 1, "x");
  EXPECT_FALSE(decode_frame_json(bad_number));
  // Half a true pose is no true pose.
  EXPECT_FALSE(decode_frame_json(text.substr(0, text.size() - 1) + R"(,"x_true":1})"));
}

TEST(RunMcap, WritesEveryFrameOnItsChannelsAndTheEventsOnTheLog) {
  RunConfig config;
  config.mode = Mode::kPath;
  config.duration = 30.0;
  config.path.waypoints = {{0.5, 0.0}, {1.0, 0.5}};
  const std::vector<Frame> frames = run_frames(config);
  ASSERT_GT(frames.size(), 10U);
  const std::string file = run_to_mcap(config, dump(encode_config(config)), frames,
                                       {"finished", StopReason::kReached, std::nullopt});
  // Counts from the statistics record (the summary's last group before the offsets).
  const auto all = records(file, 8, file.size() - 8);
  std::map<std::uint16_t, std::uint64_t> counts;
  for (const Record& r : all) {
    if (r.opcode != Opcode::kStatistics) continue;
    Cursor c{r.content};
    c.at = 8 + 2 + 4 * 4 + 8 + 8;
    const auto bytes = c.read<std::uint32_t>();
    for (std::uint32_t i = 0; i < bytes / 10; ++i) {
      const auto id = c.read<std::uint16_t>();
      counts[id] = c.read<std::uint64_t>();
    }
  }
  const auto n = static_cast<std::uint64_t>(frames.size());
  EXPECT_EQ(counts[RunMcap::channel_id(RunTopic::kPose)], n);
  EXPECT_EQ(counts[RunMcap::channel_id(RunTopic::kPoseTrue)], 0U) << "ideal plant";
  EXPECT_EQ(counts[RunMcap::channel_id(RunTopic::kReference)], n);
  EXPECT_EQ(counts[RunMcap::channel_id(RunTopic::kFrame)], n);
  EXPECT_EQ(counts[RunMcap::channel_id(RunTopic::kScene)], 1U);
  // Started, each waypoint the tracker moved on from, and the end.
  std::uint64_t moves = 0;
  for (std::size_t i = 1; i < frames.size(); ++i) {
    if (frames[i].waypoint > frames[i - 1].waypoint && frames[i - 1].waypoint >= 0) ++moves;
  }
  EXPECT_GE(moves, 1U);
  EXPECT_EQ(counts[RunMcap::channel_id(RunTopic::kLog)], 2 + moves);
}

TEST(RunMcap, EventsNameTheWaypointsAndTheFault) {
  RunEventFinder finder;
  Frame frame;
  frame.waypoint = 0;
  const std::optional<RunEvent> started = finder.on_frame(frame);
  ASSERT_TRUE(started);
  EXPECT_EQ(started->message, "run started");
  EXPECT_FALSE(finder.on_frame(frame));
  frame.waypoint = 1;
  frame.t = 2.5;
  const std::optional<RunEvent> reached = finder.on_frame(frame);
  ASSERT_TRUE(reached);
  EXPECT_EQ(reached->message, "waypoint 0 reached");
  EXPECT_EQ(reached->t, 2.5);
  const std::optional<RunEvent> fault =
      RunEventFinder::on_end({"faulted", StopReason::kFault, "robot link lost"}, 3.0);
  ASSERT_TRUE(fault);
  EXPECT_EQ(fault->level, LogLevel::kError);
  EXPECT_EQ(fault->message, "run faulted: robot link lost");
  EXPECT_FALSE(RunEventFinder::on_end({"", StopReason::kNone, std::nullopt}, 3.0));
}

TEST(RunMcap, PayloadsAreTheFoxgloveShapes) {
  std::string pose;
  // Heading pi/2: the quaternion (0, 0, sin(pi/4), cos(pi/4)); t = 1.25 s is 1 s 250,000,000 ns.
  append_pose_in_frame(pose, 1.25, 1.0, -2.0, std::acos(-1.0) / 2.0);
  const nlohmann::json p = parse_json(pose);
  EXPECT_EQ(p["timestamp"]["sec"], 1);
  EXPECT_EQ(p["timestamp"]["nsec"], 250000000);
  EXPECT_EQ(p["frame_id"], "world");
  EXPECT_EQ(p["pose"]["position"]["y"], -2.0);
  EXPECT_NEAR(p["pose"]["orientation"]["z"].get<double>(), std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(p["pose"]["orientation"]["w"].get<double>(), std::sqrt(0.5), 1e-15);

  RunConfig path;
  path.mode = Mode::kPath;
  path.path.waypoints = {{0.0, 0.0}, {1.0, 0.5}, {2.0, 0.0}};
  std::string scene;
  append_scene_update(scene, path, 0.0);
  const nlohmann::json s = parse_json(scene);
  ASSERT_EQ(s["entities"].size(), 1U);
  EXPECT_EQ(s["entities"][0]["lines"][0]["points"].size(), 3U);
  ASSERT_EQ(s["entities"][0]["cylinders"].size(), 3U);
  EXPECT_EQ(s["entities"][0]["cylinders"][1]["size"]["x"], 0.1) << "2 x the 5 cm tolerance";

  std::string curve;
  append_scene_update(curve, RunConfig{}, 0.0);  // 20 s at 0.05 s: 400 steps, 400 segments
  EXPECT_EQ(parse_json(curve)["entities"][0]["lines"][0]["points"].size(), 401U);

  for (const RunTopicInfo& topic : run_topics()) {
    EXPECT_NO_THROW(parse_json(topic.schema)) << topic.name;
    EXPECT_EQ(parse_json(topic.schema)["title"], topic.schema_name);
  }
}

}  // namespace
}  // namespace ddrive::api
