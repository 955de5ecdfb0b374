// The two lock-free publication schemes between the real-time threads and everyone else.
//
//   TripleBuffer<T>  one writer publishes whole values, one reader takes the newest; neither
//                    ever waits, and the reader never sees a half-written value: the learner's
//                    parameter sets to propagation and to observers, settings and replacement
//                    sets to the learner, commands to the plant's clock thread and its
//                    measurements back. Where several threads may write (GUI commands), a
//                    mutex of the caller's makes them one writer at a time.
//   BroadcastRing    one writer appends fixed-size records that any number of readers follow,
//                    each at its own pace. The writer never waits: a reader that falls behind
//                    by more than the capacity loses the oldest records (telemetry; the stored
//                    states the learner photographs; the session's pushes). RecordStream<T> is
//                    its typed view, whose reader counts what it lost (about: a record being
//                    overwritten while read counts as one).
//
// Both allocate only at construction. The ring's records are copied through atomic words
// (release stores, acquire loads: no fences, which ThreadSanitizer cannot model) under a
// per-slot sequence number (a seqlock), so a reader racing the writer on a slot
// sees a torn copy only to detect and discard it; that keeps it free of data races in the
// C++ memory model, and clean under ThreadSanitizer.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <type_traits>
#include <utility>
#include <vector>

namespace robian {

template <typename T>
class TripleBuffer {
 public:
  explicit TripleBuffer(const T& initial = T{}) : slots_{initial, initial, initial} {}

  // Writer side: fill back(), then publish().
  T& back() { return slots_[back_]; }
  void publish() { back_ = middle_.exchange(back_ | kFresh, std::memory_order_acq_rel) & kIndex; }
  void publish(const T& value) {
    back() = value;
    publish();
  }

  // Reader side: takes the newest published value if there is one; returns whether it did.
  // front() stays valid and unchanged until the next successful update().
  bool update() {
    if ((middle_.load(std::memory_order_relaxed) & kFresh) == 0) return false;
    front_ = middle_.exchange(front_, std::memory_order_acq_rel) & kIndex;
    return true;
  }
  const T& front() const { return slots_[front_]; }

 private:
  static constexpr unsigned kIndex = 3, kFresh = 4;
  T slots_[3];
  unsigned front_ = 0, back_ = 1;    // owned by the reader and the writer
  std::atomic<unsigned> middle_{2};  // the third slot, with a flag for "not yet read"
};

// Records are trivially copyable values of `words` 64-bit words each; T is the record type
// for typed use (words = sizeof(T) / 8), or std::uint64_t for runtime-sized records.
class BroadcastRing {
 public:
  // capacity is rounded up to a power of two.
  BroadcastRing(std::size_t capacity, std::size_t words_per_record)
      : mask_(round_up(capacity) - 1),
        words_(words_per_record),
        seq_(mask_ + 1),
        data_((mask_ + 1) * words_) {
    for (auto& s : seq_) s.store(0, std::memory_order_relaxed);
    for (auto& w : data_) w.store(0, std::memory_order_relaxed);
  }

  std::size_t capacity() const { return mask_ + 1; }
  std::size_t words() const { return words_; }
  // How many records were ever written; the next record's index.
  std::uint64_t written() const { return head_.load(std::memory_order_acquire); }

  // Writer: appends one record of words() words. Wait-free.
  void write(const std::uint64_t* record) {
    const std::uint64_t i = head_.load(std::memory_order_relaxed);
    auto& seq = seq_[i & mask_];
    seq.store(2 * i + 1, std::memory_order_relaxed);  // odd: being written
    // Release stores (plain moves on x86): a reader that sees any new word also sees the odd
    // sequence number stored before it, and discards its copy.
    std::atomic<std::uint64_t>* slot = &data_[(i & mask_) * words_];
    for (std::size_t w = 0; w < words_; ++w) slot[w].store(record[w], std::memory_order_release);
    seq.store(2 * i + 2, std::memory_order_release);  // even: record i complete
    head_.store(i + 1, std::memory_order_release);
  }

  enum class Read { kOk, kNotYet, kLost };
  // Reader: copies record `index` if it is still there.
  Read read(std::uint64_t index, std::uint64_t* record) const {
    const auto& seq = seq_[index & mask_];
    const std::uint64_t before = seq.load(std::memory_order_acquire);
    if (before < 2 * index + 2)
      return before == 2 * index + 1 || index >= written() ? Read::kNotYet : Read::kLost;
    if (before != 2 * index + 2) return Read::kLost;
    const std::atomic<std::uint64_t>* slot = &data_[(index & mask_) * words_];
    for (std::size_t w = 0; w < words_; ++w) record[w] = slot[w].load(std::memory_order_acquire);
    return seq.load(std::memory_order_relaxed) == before ? Read::kOk : Read::kLost;
  }

 private:
  static std::size_t round_up(std::size_t n) {
    std::size_t c = 1;
    while (c < n) c <<= 1;
    return c;
  }
  std::size_t mask_, words_;
  std::atomic<std::uint64_t> head_{0};
  std::vector<std::atomic<std::uint64_t>> seq_;
  std::vector<std::atomic<std::uint64_t>> data_;
};

// A typed view of a BroadcastRing, and a reader that follows it.
template <typename T>
class RecordStream {
  static_assert(std::is_trivially_copyable_v<T> && sizeof(T) % 8 == 0 && alignof(T) <= 8);

 public:
  explicit RecordStream(std::size_t capacity) : ring_(capacity, sizeof(T) / 8) {}
  void write(const T& value) {
    std::uint64_t words[sizeof(T) / 8];
    std::memcpy(words, &value, sizeof(T));
    ring_.write(words);
  }
  const BroadcastRing& ring() const { return ring_; }

  class Reader {
   public:
    // Starts at the oldest record still held (or, with from_now, at the next one).
    explicit Reader(const RecordStream& stream, bool from_now = false)
        : ring_(&stream.ring_), next_(from_now ? stream.ring_.written() : oldest(stream.ring_)) {}
    // Calls f(const T&) for every new record; returns how many. Records lost to the writer
    // lapping this reader are counted in lost().
    template <typename F>
    std::size_t drain(F&& f, std::size_t at_most = SIZE_MAX) {
      std::size_t n = 0;
      std::uint64_t words[sizeof(T) / 8];
      T value;
      while (n < at_most) {
        switch (ring_->read(next_, words)) {
          case BroadcastRing::Read::kNotYet:
            return n;
          case BroadcastRing::Read::kLost: {
            const std::uint64_t resume = oldest(*ring_);
            lost_ += resume > next_ ? resume - next_ : 1;
            next_ = resume > next_ ? resume : next_ + 1;
            continue;
          }
          case BroadcastRing::Read::kOk:
            std::memcpy(&value, words, sizeof(T));
            ++next_;
            ++n;
            f(value);
        }
      }
      return n;
    }
    std::uint64_t lost() const { return lost_; }

   private:
    static std::uint64_t oldest(const BroadcastRing& r) {
      const std::uint64_t w = r.written();
      // Leave a margin of a quarter ring: the writer may be filling the next slots meanwhile.
      const std::uint64_t keep = r.capacity() - r.capacity() / 4;
      return w > keep ? w - keep : 0;
    }
    const BroadcastRing* ring_;
    std::uint64_t next_;
    std::uint64_t lost_ = 0;
  };

 private:
  BroadcastRing ring_;
};

}  // namespace robian
