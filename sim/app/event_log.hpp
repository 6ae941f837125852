// Event log of the sim node (docs/architecture.md, "Lockstep performance"): the channels it may carry, the
// --log-channels parser, and the writer that keeps LCM event-log encoding and file writes off the stepping thread.
#pragma once

#include <pthread.h>
#include <signal.h>

#if defined(__SSE2__) && defined(__x86_64__)
#include <emmintrin.h>
#endif

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cerrno>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <iterator>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <type_traits>
#include <vector>

extern "C" {
#include "adcs_app_codec.h"
#include "adcs_truth_t.h"
}

namespace adcs::node {

// The channels of the event log, in the order a step writes them; the table and its status are always logged.
inline constexpr const char* kLogChannels[] = {"ADCS_FSW_TABLE", "ADCS_FSW_TABLE_STATUS", "ADCS_TRUTH", "ADCS_WHEEL_TACH",
                                        "ADCS_STAR_TRACKER", "ADCS_GYRO", "ADCS_FSW_TLM", "ADCS_WHEEL_CMD"};
inline constexpr int kAlwaysLogged = 2;  // the first two of kLogChannels

inline std::vector<std::string> parse_channels(const std::string& list) {
  std::vector<std::string> out;
  std::string known;
  for (const char* c : kLogChannels) known += (known.empty() ? "" : ", ") + std::string(c);
  std::size_t at = 0;
  while (true) {
    const std::size_t comma = list.find(',', at);
    const std::string name = list.substr(at, comma == std::string::npos ? std::string::npos : comma - at);
    if (std::find_if(std::begin(kLogChannels), std::end(kLogChannels),
                     [&](const char* c) { return name == c; }) == std::end(kLogChannels)) {
      throw std::runtime_error("--log-channels: unknown channel '" + name + "' (known: " + known + ")");
    }
    out.push_back(name);
    if (comma == std::string::npos) break;
    at = comma + 1;
  }
  return out;
}

// The encoder of each logged message type (lcm-gen's, at offset 0), chosen by overload.
inline int encode_msg(void* b, int n, const adcs_fsw_table_t* m) { return adcs_fsw_table_t_encode(b, 0, n, m); }
inline int encode_msg(void* b, int n, const adcs_fsw_table_status_t* m) { return adcs_fsw_table_status_t_encode(b, 0, n, m); }
inline int encode_msg(void* b, int n, const adcs_truth_t* m) { return adcs_truth_t_encode(b, 0, n, m); }
inline int encode_msg(void* b, int n, const adcs_wheel_tach_t* m) { return adcs_wheel_tach_t_encode(b, 0, n, m); }
inline int encode_msg(void* b, int n, const adcs_star_tracker_t* m) { return adcs_star_tracker_t_encode(b, 0, n, m); }
inline int encode_msg(void* b, int n, const adcs_gyro_t* m) { return adcs_gyro_t_encode(b, 0, n, m); }
inline int encode_msg(void* b, int n, const adcs_fsw_telemetry_t* m) { return adcs_fsw_telemetry_t_encode(b, 0, n, m); }
inline int encode_msg(void* b, int n, const adcs_wheel_cmd_t* m) { return adcs_wheel_cmd_t_encode(b, 0, n, m); }
inline int encoded_size(const adcs_fsw_table_t* m) { return adcs_fsw_table_t_encoded_size(m); }
inline int encoded_size(const adcs_fsw_table_status_t* m) { return adcs_fsw_table_status_t_encoded_size(m); }
inline int encoded_size(const adcs_truth_t* m) { return adcs_truth_t_encoded_size(m); }
inline int encoded_size(const adcs_wheel_tach_t* m) { return adcs_wheel_tach_t_encoded_size(m); }
inline int encoded_size(const adcs_star_tracker_t* m) { return adcs_star_tracker_t_encoded_size(m); }
inline int encoded_size(const adcs_gyro_t* m) { return adcs_gyro_t_encoded_size(m); }
inline int encoded_size(const adcs_fsw_telemetry_t* m) { return adcs_fsw_telemetry_t_encoded_size(m); }
inline int encoded_size(const adcs_wheel_cmd_t* m) { return adcs_wheel_cmd_t_encoded_size(m); }

// Event log writer; every event is stamped with sim time. With a channel list, the events of the other channels
// are skipped (the table and its status are always written). The stepping thread only copies each message (a
// fixed-size C struct) into a chunk; a writer thread encodes the chunk's messages in LCM's event-log format
// (big-endian: magic, event number, timestamp, channel and data lengths, channel, data: what
// lcm_eventlog_write_event writes) and writes them in one checked fwrite per chunk. Encoding and the kernel's
// page-cache copy (the cost of a run with a log) leave the stepping thread; no per-event library call,
// allocation or stdio lock remains on it, and no wake-up of the writer unless every chunk is in flight (the
// writer looks every kWriterPoll). At most kChunks chunks are in flight: a writer that falls behind holds the
// loop back instead of growing memory. The first write error stops the writer; the loop sees it at its next
// step (error()), a few chunks later at most; finish() writes the rest and checks the flush and the close.
class Log {
 public:
  static constexpr std::size_t kChunkBytes = 256 * 1024;  // about 200 steps of every channel
  static constexpr int kChunks = 8;                        // 2 MiB in flight at most
  // The writer's look at the handed-over chunks when nobody wakes it: 8 chunks are 4 ms of a 500k steps/s run.
  static constexpr std::chrono::milliseconds kWriterPoll{1};
  // After looks that found nothing the period doubles up to this (a --realtime run fills a chunk in seconds): a
  // loop that speeds up again wakes the writer itself once every chunk is in flight.
  static constexpr std::chrono::milliseconds kWriterPollMax{128};
  Log(const std::string& path, const std::vector<std::string>& channels) {
    if (!path.empty()) f_ = std::fopen(path.c_str(), "wb");
    for (int i = 0; i < static_cast<int>(std::size(kLogChannels)); ++i) {
      keep_[i] = channels.empty() || i < kAlwaysLogged ||
                 std::find(channels.begin(), channels.end(), kLogChannels[i]) != channels.end();
      name_len_[i] = static_cast<int32_t>(std::strlen(kLogChannels[i]));
    }
    if (!f_) return;
    std::setvbuf(f_, nullptr, _IONBF, 0);  // out_ is the only buffer: each chunk is one write
    for (auto& c : chunks_) {
      c.data.reset(new uint8_t[kChunkCapacity]);
      free_.push_back(&c);
    }
    out_.resize(2 * kChunkCapacity);  // grown by the writer if a chunk ever encodes larger
    cur_ = take_free();
    writer_ = std::thread([this] {
      sigset_t all;  // signals go to the stepping thread: its wait on the link is what SIGINT must interrupt
      sigfillset(&all);
      pthread_sigmask(SIG_BLOCK, &all, nullptr);
      drain();
    });
  }
  ~Log() {
    if (f_) (void)finish();  // an early return: what was logged still reaches the file
    stop_writer();
  }
  Log(const Log&) = delete;
  Log& operator=(const Log&) = delete;
  bool ok(const std::string& path) const { return path.empty() || f_ != nullptr; }
  bool enabled() const { return f_ != nullptr; }
  // The first write error (errno text); "" while every write succeeded.
  const std::string& error() {
    if (error_.empty() && failed_.load(std::memory_order_acquire)) error_ = writer_error_;
    return error_;
  }
  // Bytes of the log so far (those still to be written included).
  long long bytes() const { return f_ ? logged_ : 0; }
  // Write what is left, flush and close; false (error() says why) when any write, the flush or the close failed.
  bool finish() {
    if (!f_) return error().empty();
    if (cur_ && cur_->size != 0) hand_over();
    stop_writer();
    errno = 0;
    if ((std::fflush(f_) != 0 || std::ferror(f_)) && error().empty()) fail_here();
    errno = 0;
    if (std::fclose(f_) != 0 && error().empty()) fail_here();
    f_ = nullptr;
    return error().empty();
  }
  template <typename T>
  void write(int channel, int64_t utime, const T& msg) {
    static_assert(std::is_trivially_copyable<T>::value, "the log copies messages as bytes");
    if (!f_ || !keep_[channel] || !error().empty()) return;
    if (data_len_[channel] == 0) data_len_[channel] = encoded_size(&msg);  // fixed-size types: once per channel
    static_assert(sizeof(Record) + padded(sizeof(T)) <= kChunkCapacity - kChunkBytes, "a record fits a chunk");
    uint8_t* at = cur_->data.get() + cur_->size;
    const Record r{&encode_thunk<T>, utime, channel, data_len_[channel], static_cast<int64_t>(sizeof(T))};
    stream_copy(at, &r, sizeof r);
    stream_copy(at + sizeof(Record), &msg, sizeof(T));
    cur_->size += sizeof(Record) + padded(sizeof(T));
    logged_ += static_cast<long long>(kHeaderBytes) + name_len_[channel] + data_len_[channel];
    if (cur_->size >= kChunkBytes) hand_over();
  }

 private:
  // Records of copied messages; handed over once past kChunkBytes (a record is far smaller than the rest).
  static constexpr std::size_t kChunkCapacity = kChunkBytes + 8192;
  struct Chunk {
    std::unique_ptr<uint8_t[]> data;  // operator new[]: aligned for any message struct
    std::size_t size = 0;
  };
  using Encode = int (*)(void*, int, const void*);
  struct Record {  // followed by the message's bytes, padded to 8 (the next record stays aligned)
    Encode encode;
    int64_t utime;
    int32_t channel;
    int32_t data_len;  // [B] encoded
    int64_t raw_bytes;  // [B] the copy that follows (sizeof the struct)
  };
  static_assert(sizeof(Record) % 8 == 0, "records keep 8-byte alignment");
  template <typename T>
  static int encode_thunk(void* b, int n, const void* m) { return encode_msg(b, n, static_cast<const T*>(m)); }
  static constexpr std::size_t padded(std::size_t n) { return (n + 7) & ~static_cast<std::size_t>(7); }
  static constexpr uint32_t kMagic = 0xEDA1DA01u;  // LCM event-log sync word
  static constexpr std::size_t kHeaderBytes = 4 + 8 + 8 + 4 + 4;
  static uint8_t* put_be(uint8_t* p, uint64_t v, int bytes) {
    for (int i = bytes - 1; i >= 0; --i) *p++ = static_cast<uint8_t>(v >> (8 * i));
    return p;
  }
  // A free chunk. Waking a sleeping thread on another CPU is costly (an inter-processor interrupt, in a VM a
  // hypervisor exit on both sides: measured 3 % of an in-process run woken at every hand-over), so the stepping
  // thread wakes the writer only when it would otherwise wait for it: when every chunk is in flight.
  Chunk* take_free() {
    std::unique_lock<std::mutex> lk(mu_);
    if (free_.empty()) cv_full_.notify_one();
    cv_free_.wait(lk, [this] { return !free_.empty(); });
    Chunk* c = free_.back();
    free_.pop_back();
    return c;
  }
  // Copy n bytes to 8-aligned chunk memory. x86-64: non-temporal stores, which go to memory without first
  // reading the lines into this core's cache (the chunk was last read by the writer on the other core); the
  // sfence in hand_over() orders them before the hand-over.
  static void stream_copy(uint8_t* dst, const void* src, std::size_t n) {
#if defined(__SSE2__) && defined(__x86_64__)
    const auto* s8 = static_cast<const unsigned char*>(src);
    std::size_t i = 0;
    for (; i + 8 <= n; i += 8) {
      long long w;
      std::memcpy(&w, s8 + i, 8);
      _mm_stream_si64(reinterpret_cast<long long*>(dst + i), w);
    }
    if (i < n) std::memcpy(dst + i, s8 + i, n - i);
#else
    std::memcpy(dst, src, n);
#endif
  }
  void hand_over() {
#if defined(__SSE2__) && defined(__x86_64__)
    _mm_sfence();
#endif
    {
      std::lock_guard<std::mutex> lk(mu_);
      full_.push_back(cur_);  // no notify: the writer looks every kWriterPoll (see take_free)
    }
    cur_ = take_free();
  }
  // Writer thread: encode a chunk's records into out_, in order, and write it; the messages are copies owned by
  // the chunk (aligned: the chunk's storage comes from operator new, records are multiples of 8).
  bool encode_chunk(const Chunk& c) {
    out_len_ = 0;
    for (std::size_t at = 0; at < c.size;) {
      Record r;
      std::memcpy(&r, c.data.get() + at, sizeof r);
      const std::size_t name_len = static_cast<std::size_t>(name_len_[r.channel]);
      const std::size_t event = kHeaderBytes + name_len + static_cast<std::size_t>(r.data_len);
      if (out_len_ + event > out_.size()) out_.resize(2 * (out_len_ + event));
      uint8_t* p = out_.data() + out_len_;
      out_len_ += event;
      p = put_be(p, kMagic, 4);
      p = put_be(p, static_cast<uint64_t>(events_++), 8);
      p = put_be(p, static_cast<uint64_t>(r.utime), 8);
      p = put_be(p, name_len, 4);
      p = put_be(p, static_cast<uint64_t>(r.data_len), 4);
      std::memcpy(p, kLogChannels[r.channel], name_len);
      p += name_len;
      if (r.encode(p, r.data_len, c.data.get() + at + sizeof(Record)) != r.data_len) return false;  // a bug
      at += sizeof(Record) + padded(static_cast<std::size_t>(r.raw_bytes));
    }
    return true;
  }
  void drain() {  // chunks in order, one fwrite each; after an error they are only recycled
    std::unique_lock<std::mutex> lk(mu_);
    std::chrono::milliseconds poll = kWriterPoll;
    while (true) {
      cv_full_.wait_for(lk, poll, [this] { return !full_.empty() || stopping_; });
      if (full_.empty()) {
        if (stopping_) return;  // everything handed over is written
        poll = std::min(2 * poll, kWriterPollMax);  // nothing yet: look again later
        continue;
      }
      poll = kWriterPoll;
      Chunk* c = full_.front();
      full_.erase(full_.begin());
      lk.unlock();
      if (!failed_.load(std::memory_order_relaxed)) {
        errno = 0;
        if (!encode_chunk(*c)) {
          writer_error_ = "message encoding failed";
          failed_.store(true, std::memory_order_release);
        } else if (std::fwrite(out_.data(), 1, out_len_, f_) != out_len_ || std::ferror(f_)) {
          writer_error_ = std::strerror(errno != 0 ? errno : EIO);
          failed_.store(true, std::memory_order_release);
        }
      }
      c->size = 0;
      lk.lock();
      free_.push_back(c);
      cv_free_.notify_one();
    }
  }
  void stop_writer() {
    if (!writer_.joinable()) return;
    {
      std::lock_guard<std::mutex> lk(mu_);
      stopping_ = true;
    }
    cv_full_.notify_one();
    writer_.join();
  }
  void fail_here() { error_ = std::strerror(errno != 0 ? errno : EIO); }
  std::FILE* f_ = nullptr;
  std::string error_;         // the stepping thread's copy
  std::string writer_error_;  // set by the writer before failed_
  std::atomic<bool> failed_{false};
  Chunk chunks_[kChunks];
  Chunk* cur_ = nullptr;             // being filled by the stepping thread
  std::vector<Chunk*> free_, full_;  // guarded by mu_; full_ in file order
  std::mutex mu_;
  std::condition_variable cv_free_, cv_full_;
  bool stopping_ = false;
  std::thread writer_;
  std::vector<uint8_t> out_;  // the writer's encoded chunk: out_len_ bytes
  std::size_t out_len_ = 0;
  int64_t events_ = 0;  // the writer's event counter
  long long logged_ = 0;
  bool keep_[std::size(kLogChannels)] = {};
  int32_t name_len_[std::size(kLogChannels)] = {};
  int32_t data_len_[std::size(kLogChannels)] = {};
};

// Index of each channel in kLogChannels (Log::write takes the index: no name lookup per event).
enum LogChannel { kChTable, kChTableStatus, kChTruth, kChTach, kChStarTracker, kChGyro, kChTlm, kChCmd };

}  // namespace adcs::node
