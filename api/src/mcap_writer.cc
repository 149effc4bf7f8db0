#include "ddrive/api/mcap_writer.h"

#include <zstd.h>

#include <array>
#include <bit>
#include <cstring>
#include <memory>
#include <stdexcept>

namespace ddrive::api::mcap {
namespace {

// CRC-32 by slicing-by-16 (Intel's slicing-by-8, twice as wide): sixteen tables, sixteen bytes
// a step. table[0] is the classic byte table; table[k][b] is table[0][b] advanced by k zero
// bytes. 16 KiB of tables: they stay in L1.
struct CrcTables {
  std::array<std::array<std::uint32_t, 256>, 16> table{};
  constexpr CrcTables() {
    for (std::uint32_t b = 0; b < 256; ++b) {
      std::uint32_t crc = b;
      for (int bit = 0; bit < 8; ++bit) crc = (crc & 1U) ? (crc >> 1) ^ 0xEDB88320U : crc >> 1;
      table[0][b] = crc;
    }
    for (std::uint32_t b = 0; b < 256; ++b) {
      for (std::size_t k = 1; k < 16; ++k) {
        const std::uint32_t previous = table[k - 1][b];
        table[k][b] = (previous >> 8) ^ table[0][previous & 0xFFU];
      }
    }
  }
};
constexpr CrcTables kCrc;

static_assert(std::endian::native == std::endian::little,
              "the record writer copies integers as they are in memory: little-endian only");

template <typename T>
void put(std::string& out, T value) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  out.append(bytes, sizeof(T));
}
void put_u8(std::string& out, std::uint8_t value) { out.push_back(static_cast<char>(value)); }
void put_u16(std::string& out, std::uint16_t value) { put(out, value); }
void put_u32(std::string& out, std::uint32_t value) { put(out, value); }
void put_u64(std::string& out, std::uint64_t value) { put(out, value); }

// A String: uint32 byte length, then the bytes.
void put_string(std::string& out, std::string_view text) {
  put_u32(out, static_cast<std::uint32_t>(text.size()));
  out.append(text);
}

// A Map<string, string>: uint32 byte length of the entries, then key, value, key, value...
void put_key_values(std::string& out, const KeyValues& entries) {
  std::size_t bytes = 0;
  for (const auto& [key, value] : entries) bytes += 8 + key.size() + value.size();
  put_u32(out, static_cast<std::uint32_t>(bytes));
  for (const auto& [key, value] : entries) {
    put_string(out, key);
    put_string(out, value);
  }
}

// Starts a record: opcode and a length placeholder; returns where the content starts.
std::size_t begin_record(std::string& out, Opcode opcode) {
  put_u8(out, static_cast<std::uint8_t>(opcode));
  put_u64(out, 0);
  return out.size();
}
// Fills the length of the record whose content starts at `content`.
void end_record(std::string& out, std::size_t content) {
  const std::uint64_t length = out.size() - content;
  std::memcpy(out.data() + content - 8, &length, 8);
}

void put_schema(std::string& out, const Schema& schema) {
  const std::size_t content = begin_record(out, Opcode::kSchema);
  put_u16(out, schema.id);
  put_string(out, schema.name);
  put_string(out, schema.encoding);
  put_string(out, schema.data);  // uint32 length-prefixed bytes: the same layout
  end_record(out, content);
}

void put_channel(std::string& out, const Channel& channel) {
  const std::size_t content = begin_record(out, Opcode::kChannel);
  put_u16(out, channel.id);
  put_u16(out, channel.schema_id);
  put_string(out, channel.topic);
  put_string(out, channel.message_encoding);
  put_key_values(out, channel.metadata);
  end_record(out, content);
}

}  // namespace

std::uint32_t crc32(std::string_view bytes, std::uint32_t crc) noexcept {
  const auto& t = kCrc.table;
  crc = ~crc;
  const auto* p = reinterpret_cast<const unsigned char*>(bytes.data());
  std::size_t n = bytes.size();
  while (n >= 16) {
    std::uint32_t w[4];
    std::memcpy(w, p, 16);
    w[0] ^= crc;
    crc = t[15][w[0] & 0xFFU] ^ t[14][(w[0] >> 8) & 0xFFU] ^ t[13][(w[0] >> 16) & 0xFFU] ^
          t[12][w[0] >> 24] ^ t[11][w[1] & 0xFFU] ^ t[10][(w[1] >> 8) & 0xFFU] ^
          t[9][(w[1] >> 16) & 0xFFU] ^ t[8][w[1] >> 24] ^ t[7][w[2] & 0xFFU] ^
          t[6][(w[2] >> 8) & 0xFFU] ^ t[5][(w[2] >> 16) & 0xFFU] ^ t[4][w[2] >> 24] ^
          t[3][w[3] & 0xFFU] ^ t[2][(w[3] >> 8) & 0xFFU] ^ t[1][(w[3] >> 16) & 0xFFU] ^
          t[0][w[3] >> 24];
    p += 16;
    n -= 16;
  }
  while (n-- > 0) crc = (crc >> 8) ^ t[0][(crc ^ *p++) & 0xFFU];
  return ~crc;
}

namespace {

// One zstd context and output buffer a thread, kept between files: a context's workspace is
// a few hundred KiB, and a file of a few chunks would otherwise spend more time allocating
// and faulting it in than compressing.
struct ZstdScratch {
  ZSTD_CCtx* context = ZSTD_createCCtx();
  std::unique_ptr<char[]> buffer;
  std::size_t capacity = 0;
  ~ZstdScratch() { ZSTD_freeCCtx(context); }
  char* room(std::size_t bytes) {
    if (bytes > capacity) {
      buffer = std::make_unique_for_overwrite<char[]>(bytes);
      capacity = bytes;
    }
    return buffer.get();
  }
};

// The chunk buffer a thread's last writer let go: a chunk is a quarter MiB, and the next file
// written on the thread takes it back instead of faulting in a fresh one.
std::string& spare_chunk() {
  thread_local std::string spare;
  return spare;
}

ZstdScratch& zstd_scratch() {
  thread_local ZstdScratch scratch;
  if (!scratch.context) throw std::runtime_error("zstd: cannot create a compression context");
  return scratch;
}

}  // namespace

Writer::Writer(WriterOptions options) : options_(std::move(options)) {
  chunk_.swap(spare_chunk());
  chunk_.clear();
  out_.reserve(options_.chunk_bytes / 4 + 4096);
  chunk_.reserve(options_.chunk_bytes + 4096);
  out_.append(kMagic);
  const std::size_t content = begin_record(out_, Opcode::kHeader);
  put_string(out_, options_.profile);
  put_string(out_, options_.library);
  end_record(out_, content);
}

Writer::~Writer() {
  std::string& spare = spare_chunk();
  if (chunk_.capacity() > spare.capacity()) spare.swap(chunk_);
}

void Writer::check_open() const {
  if (finished_) throw std::invalid_argument("mcap: the file is finished");
}

void Writer::add_schema(const Schema& schema) {
  check_open();
  if (schema.id == 0) throw std::invalid_argument("mcap: a schema id must not be 0");
  if (!schemas_.emplace(schema.id, schema).second) {
    throw std::invalid_argument("mcap: schema id " + std::to_string(schema.id) + " is taken");
  }
  put_schema(chunk_, schema);
}

void Writer::add_channel(const Channel& channel) {
  check_open();
  if (channel.schema_id != 0 && !schemas_.contains(channel.schema_id)) {
    throw std::invalid_argument("mcap: channel " + std::to_string(channel.id) +
                                " names an unknown schema");
  }
  if (!channels_.emplace(channel.id, ChannelState{channel, 0, {}}).second) {
    throw std::invalid_argument("mcap: channel id " + std::to_string(channel.id) + " is taken");
  }
  put_channel(chunk_, channel);
}

void Writer::write_message(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time,
                           std::uint64_t publish_time, std::string_view data) {
  check_open();
  const auto it = channels_.find(channel_id);
  if (it == channels_.end()) {
    throw std::invalid_argument("mcap: unknown channel " + std::to_string(channel_id));
  }
  ChannelState& state = it->second;
  state.index.emplace_back(log_time, chunk_.size());
  ++state.message_count;
  // Message: channel_id u16, sequence u32, log_time u64, publish_time u64, data (the rest).
  // The 31 bytes before the data go in one append.
  char header[1 + 8 + 2 + 4 + 8 + 8];
  const std::uint64_t length = 2 + 4 + 8 + 8 + data.size();
  header[0] = static_cast<char>(Opcode::kMessage);
  std::memcpy(header + 1, &length, 8);
  std::memcpy(header + 9, &channel_id, 2);
  std::memcpy(header + 11, &sequence, 4);
  std::memcpy(header + 15, &log_time, 8);
  std::memcpy(header + 23, &publish_time, 8);
  chunk_.append(header, sizeof header);
  chunk_.append(data);

  if (!chunk_has_messages_ || log_time < chunk_start_time_) chunk_start_time_ = log_time;
  if (!chunk_has_messages_ || log_time > chunk_end_time_) chunk_end_time_ = log_time;
  if (message_count_ == 0 || log_time < start_time_) start_time_ = log_time;
  if (message_count_ == 0 || log_time > end_time_) end_time_ = log_time;
  chunk_has_messages_ = true;
  ++message_count_;
  if (chunk_.size() >= options_.chunk_bytes) flush_chunk();
}

void Writer::write_metadata(const std::string& name, const KeyValues& metadata) {
  check_open();
  flush_chunk();
  MetadataIndex index;
  index.offset = offset();
  index.name = name;
  const std::size_t start = out_.size();
  const std::size_t content = begin_record(out_, Opcode::kMetadata);
  put_string(out_, name);
  put_key_values(out_, metadata);
  end_record(out_, content);
  index.length = out_.size() - start;
  metadata_indexes_.push_back(std::move(index));
}

void Writer::flush_chunk() {
  if (chunk_.empty()) return;
  ChunkIndex index;
  index.start_time = chunk_has_messages_ ? chunk_start_time_ : 0;
  index.end_time = chunk_has_messages_ ? chunk_end_time_ : 0;
  index.offset = offset();
  index.uncompressed_size = chunk_.size();

  std::string_view records = chunk_;
  std::string_view compression;
  if (options_.compress) {
    ZstdScratch& zstd = zstd_scratch();
    const std::size_t bound = ZSTD_compressBound(chunk_.size());
    char* room = zstd.room(bound);
    ZSTD_CCtx_reset(zstd.context, ZSTD_reset_session_and_parameters);
    ZSTD_CCtx_setParameter(zstd.context, ZSTD_c_compressionLevel, options_.zstd_level);
    if (options_.zstd_hash_log > 0) {
      ZSTD_CCtx_setParameter(zstd.context, ZSTD_c_hashLog, options_.zstd_hash_log);
    }
    const std::size_t size =
        ZSTD_compress2(zstd.context, room, bound, chunk_.data(), chunk_.size());
    if (ZSTD_isError(size)) {
      throw std::runtime_error(std::string("zstd: ") + ZSTD_getErrorName(size));
    }
    records = std::string_view(room, size);
    compression = "zstd";
  }
  index.compressed_size = records.size();

  // Chunk: start u64, end u64, uncompressed_size u64, uncompressed_crc u32, compression
  // String, records (uint64 length-prefixed bytes).
  const std::size_t start = out_.size();
  const std::size_t content = begin_record(out_, Opcode::kChunk);
  put_u64(out_, index.start_time);
  put_u64(out_, index.end_time);
  put_u64(out_, chunk_.size());
  put_u32(out_, crc32(chunk_));
  put_string(out_, compression);
  put_u64(out_, records.size());
  out_.append(records);
  end_record(out_, content);
  index.length = out_.size() - start;

  // One MessageIndex for each channel with messages in the chunk, by channel id.
  const std::uint64_t indexes_start = offset();
  for (auto& [id, state] : channels_) {
    if (state.index.empty()) continue;
    index.message_index_offsets.emplace_back(id, offset());
    const std::size_t index_content = begin_record(out_, Opcode::kMessageIndex);
    put_u16(out_, id);
    put_u32(out_, static_cast<std::uint32_t>(state.index.size() * 16));
    for (const auto& [time, at] : state.index) {
      put_u64(out_, time);
      put_u64(out_, at);
    }
    end_record(out_, index_content);
    state.index.clear();
  }
  index.message_index_length = offset() - indexes_start;
  chunk_indexes_.push_back(std::move(index));

  chunk_.clear();
  chunk_has_messages_ = false;
}

void Writer::update_data_crc() {
  data_crc_ = crc32(std::string_view(out_).substr(data_crc_done_), data_crc_);
  data_crc_done_ = out_.size();
}

std::string Writer::take_bytes() {
  if (!finished_) update_data_crc();
  written_ += out_.size();
  data_crc_done_ = 0;
  std::string bytes;
  bytes.swap(out_);
  out_.reserve(options_.chunk_bytes / 4 + 4096);
  return bytes;
}

namespace {

// The summary's records, each from the Writer's private records of the file (ChunkIndex,
// MetadataIndex, the channels' ChannelState by id), which is why they take them as `auto`.

void put_data_end(std::string& out, std::uint32_t data_crc) {
  const std::size_t content = begin_record(out, Opcode::kDataEnd);
  put_u32(out, data_crc);
  end_record(out, content);
}

void put_chunk_index(std::string& out, const auto& index, std::string_view compression) {
  const std::size_t content = begin_record(out, Opcode::kChunkIndex);
  put_u64(out, index.start_time);
  put_u64(out, index.end_time);
  put_u64(out, index.offset);
  put_u64(out, index.length);
  put_u32(out, static_cast<std::uint32_t>(index.message_index_offsets.size() * 10));
  for (const auto& [id, at] : index.message_index_offsets) {
    put_u16(out, id);
    put_u64(out, at);
  }
  put_u64(out, index.message_index_length);
  put_string(out, compression);
  put_u64(out, index.compressed_size);
  put_u64(out, index.uncompressed_size);
  end_record(out, content);
}

void put_metadata_index(std::string& out, const auto& index) {
  const std::size_t content = begin_record(out, Opcode::kMetadataIndex);
  put_u64(out, index.offset);
  put_u64(out, index.length);
  put_string(out, index.name);
  end_record(out, content);
}

// The file's counts and time span [ns], and the message count of each channel by id.
struct Statistics {
  std::uint64_t message_count = 0;
  std::size_t schemas = 0;
  std::size_t metadata = 0;
  std::size_t chunks = 0;
  std::uint64_t start_time = 0;
  std::uint64_t end_time = 0;
};

void put_statistics(std::string& out, const Statistics& statistics, const auto& channels) {
  const std::size_t content = begin_record(out, Opcode::kStatistics);
  put_u64(out, statistics.message_count);
  put_u16(out, static_cast<std::uint16_t>(statistics.schemas));
  put_u32(out, static_cast<std::uint32_t>(channels.size()));
  put_u32(out, 0);  // attachments
  put_u32(out, static_cast<std::uint32_t>(statistics.metadata));
  put_u32(out, static_cast<std::uint32_t>(statistics.chunks));
  put_u64(out, statistics.message_count > 0 ? statistics.start_time : 0);
  put_u64(out, statistics.message_count > 0 ? statistics.end_time : 0);
  put_u32(out, static_cast<std::uint32_t>(channels.size() * 10));
  for (const auto& [id, state] : channels) {
    put_u16(out, id);
    put_u64(out, state.message_count);
  }
  end_record(out, content);
}

// Where a group of the summary's records of one opcode is in the file.
struct SummaryGroup {
  Opcode opcode;
  std::uint64_t start;
  std::uint64_t length;
};

void put_summary_offsets(std::string& out, const std::vector<SummaryGroup>& groups) {
  for (const SummaryGroup& group : groups) {
    const std::size_t content = begin_record(out, Opcode::kSummaryOffset);
    put_u8(out, static_cast<std::uint8_t>(group.opcode));
    put_u64(out, group.start);
    put_u64(out, group.length);
    end_record(out, content);
  }
}

// Footer: summary_start u64, summary_offset_start u64, summary_crc u32 over the summary, its
// offsets and the footer up to the CRC (the bytes of `out` from `summary_start_in_out` on).
void put_footer(std::string& out, std::uint64_t summary_start, std::uint64_t summary_offset_start,
                std::size_t summary_start_in_out) {
  put_u8(out, static_cast<std::uint8_t>(Opcode::kFooter));
  put_u64(out, 8 + 8 + 4);
  put_u64(out, summary_start);
  put_u64(out, summary_offset_start);
  put_u32(out, crc32(std::string_view(out).substr(summary_start_in_out)));
}

}  // namespace

void Writer::finish() {
  check_open();
  flush_chunk();
  update_data_crc();
  finished_ = true;
  put_data_end(out_, data_crc_);

  // The summary, grouped by opcode; each group's place goes into a Summary Offset.
  const std::size_t summary_start = out_.size();
  std::vector<SummaryGroup> groups;
  const auto group = [&](Opcode opcode, auto&& write) {
    const std::uint64_t start = offset();
    write();
    if (offset() > start) groups.push_back({opcode, start, offset() - start});
  };
  group(Opcode::kSchema, [&] {
    for (const auto& [id, schema] : schemas_) put_schema(out_, schema);
  });
  group(Opcode::kChannel, [&] {
    for (const auto& [id, state] : channels_) put_channel(out_, state.channel);
  });
  group(Opcode::kChunkIndex, [&] {
    for (const ChunkIndex& index : chunk_indexes_)
      put_chunk_index(out_, index, options_.compress ? "zstd" : "");
  });
  group(Opcode::kMetadataIndex, [&] {
    for (const MetadataIndex& index : metadata_indexes_) put_metadata_index(out_, index);
  });
  group(Opcode::kStatistics, [&] {
    const Statistics statistics{.message_count = message_count_,
                                .schemas = schemas_.size(),
                                .metadata = metadata_indexes_.size(),
                                .chunks = chunk_indexes_.size(),
                                .start_time = start_time_,
                                .end_time = end_time_};
    put_statistics(out_, statistics, channels_);
  });

  const std::uint64_t summary_offset_start = offset();
  put_summary_offsets(out_, groups);
  put_footer(out_, written_ + summary_start, summary_offset_start, summary_start);
  out_.append(kMagic);
}

std::string Writer::finish_and_take() {
  finish();
  return take_bytes();
}

}  // namespace ddrive::api::mcap
