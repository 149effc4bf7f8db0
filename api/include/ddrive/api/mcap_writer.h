// An MCAP writer (format version 0, https://mcap.dev/spec): the records, CRC32, zstd chunks,
// message indexes, and a summary with chunk indexes, statistics and summary offsets, so that a
// reader can seek by time or topic without reading the whole file. It knows nothing of what the
// messages mean: ddrive's channels are in run_mcap.h.
//
// Layout it writes:
//   Magic Header
//   ( Metadata | Chunk(Schema* Channel* Message*) MessageIndex* )*   one MessageIndex a channel
//   DataEnd(data_section_crc)
//   Schema* Channel* ChunkIndex* MetadataIndex* Statistics          the summary, by opcode
//   SummaryOffset*                                                  one per summary group
//   Footer(summary_start, summary_offset_start, summary_crc) Magic
//
// A chunk is closed when its uncompressed records reach `chunk_bytes`, so a file cut anywhere
// (a crash while writing it) still reads, with a stream reader, up to its last whole chunk.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace ddrive::api::mcap {

// The magic that starts and ends every file: 0x89 "MCAP" '0' "\r\n".
inline constexpr std::string_view kMagic{"\x89MCAP0\r\n", 8};

enum class Opcode : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

// CRC-32 (IEEE 802.3, reflected polynomial 0xEDB88320, as zlib's crc32), continued from
// `crc` (0 to start): crc32(b, crc32(a)) == crc32(a + b).
std::uint32_t crc32(std::string_view bytes, std::uint32_t crc = 0) noexcept;

using KeyValues = std::vector<std::pair<std::string, std::string>>;

struct Schema {
  std::uint16_t id = 0;  // > 0
  std::string name;
  std::string encoding;  // e.g. "jsonschema"
  std::string data;
};

struct Channel {
  std::uint16_t id = 0;
  std::uint16_t schema_id = 0;  // 0: no schema
  std::string topic;
  std::string message_encoding;  // e.g. "json"
  KeyValues metadata;
};

struct WriterOptions {
  std::string profile;                   // empty: none of the well-known profiles
  std::string library = "ddrive";        // the Header's free-form writer name
  std::size_t chunk_bytes = 256 * 1024;  // [bytes] of uncompressed records before a chunk closes
  bool compress = true;                  // zstd; false: chunks stored as they are
  int zstd_level = 1;                    // ZSTD_compress's level (1: fastest of the positive ones)
  // zstd's match finder table, log2 of its entries (0: the level's own, 2^14 at level 1 for a
  // 256 KiB chunk); tests/bench/mcap_bench.cc compares smaller ones.
  int zstd_hash_log = 0;
};

class Writer {
 public:
  // Writes the magic and the Header.
  explicit Writer(WriterOptions options = {});
  ~Writer();
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  // Registers a schema or a channel; their records go into the open chunk, ahead of any
  // message that uses them, and into the summary.
  // @throws std::invalid_argument for id 0 (schema), an id already used, a channel whose
  //         schema is unknown, or a call after finish().
  void add_schema(const Schema& schema);
  void add_channel(const Channel& channel);

  // A Message record on `channel_id` into the open chunk; `log_time` and `publish_time` [ns].
  // @throws std::invalid_argument for an unknown channel or a call after finish().
  void write_message(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time,
                     std::uint64_t publish_time, std::string_view data);

  // A Metadata record in the data section (the open chunk is closed first).
  void write_metadata(const std::string& name, const KeyValues& metadata);

  // Closes the open chunk (its Chunk and MessageIndex records go to the output).
  void flush_chunk();

  // The bytes written so far that take_bytes() has not handed out: a caller that streams the
  // file to disk takes them after each chunk; one that wants the whole file takes them once,
  // after finish().
  std::string take_bytes();
  std::size_t pending_bytes() const { return out_.size(); }

  // Closes the data section and writes the summary, its offsets, the Footer and the magic.
  // Nothing can be written after.
  void finish();

  // Convenience: finish() and every byte not taken yet.
  std::string finish_and_take();

  std::uint64_t message_count() const { return message_count_; }
  std::uint32_t chunk_count() const { return static_cast<std::uint32_t>(chunk_indexes_.size()); }

 private:
  struct ChunkIndex {
    std::uint64_t start_time = 0;
    std::uint64_t end_time = 0;
    std::uint64_t offset = 0;  // of the Chunk record in the file
    std::uint64_t length = 0;  // of the Chunk record, opcode and length included
    std::vector<std::pair<std::uint16_t, std::uint64_t>> message_index_offsets;
    std::uint64_t message_index_length = 0;
    std::uint64_t compressed_size = 0;
    std::uint64_t uncompressed_size = 0;
  };
  struct MetadataIndex {
    std::uint64_t offset = 0;
    std::uint64_t length = 0;
    std::string name;
  };
  struct ChannelState {
    Channel channel;
    std::uint64_t message_count = 0;
    // (log_time, offset in the open chunk's records) of each of its messages there.
    std::vector<std::pair<std::uint64_t, std::uint64_t>> index;
  };

  void check_open() const;
  std::uint64_t offset() const { return written_ + out_.size(); }
  // Appends the bytes of out_ not yet in the data section's CRC to it.
  void update_data_crc();

  WriterOptions options_;
  std::string out_;                // bytes not yet taken
  std::uint64_t written_ = 0;      // bytes taken
  std::size_t data_crc_done_ = 0;  // how much of out_ data_crc_ already covers
  std::uint32_t data_crc_ = 0;
  bool finished_ = false;

  std::string chunk_;  // the open chunk's uncompressed records
  std::uint64_t chunk_start_time_ = 0;
  std::uint64_t chunk_end_time_ = 0;
  bool chunk_has_messages_ = false;

  std::map<std::uint16_t, Schema> schemas_;
  std::map<std::uint16_t, ChannelState> channels_;
  std::vector<ChunkIndex> chunk_indexes_;
  std::vector<MetadataIndex> metadata_indexes_;
  std::uint64_t message_count_ = 0;
  std::uint64_t start_time_ = 0;
  std::uint64_t end_time_ = 0;
};

}  // namespace ddrive::api::mcap
