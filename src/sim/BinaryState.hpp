#pragma once
/// Binary checkpoints: the engine's and the observers' state as a byte stream, so a run stopped
/// between events continues in another process exactly as it would have (writeState/readState).
///
/// Values are written in host byte order with no padding: a checkpoint is read back on the
/// machine kind that wrote it (the application's file header says so). Each section starts with
/// a four-letter tag, so a stream read by the wrong reader, or out of step, says which section
/// it expected. Every read checks that the bytes were there, and a length is checked against
/// what the reader expects (or a bound) before anything is allocated for it: a truncated or
/// corrupt stream throws std::runtime_error("checkpoint: truncated or corrupt (...)") naming
/// what was being read, never reads out of bounds and never allocates more than the stream held.
/// Bit flips inside values are not detected here; the application's file checksum does that.

#include "sim/Vec.hpp"

#include <algorithm>
#include <cstdint>
#include <istream>
#include <memory>
#include <ostream>
#include <stdexcept>
#include <streambuf>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace grainreel::sim {

/// The error of a truncated or corrupt checkpoint; `what` names the value being read.
inline std::runtime_error corruptCheckpoint(std::string_view what) {
    return std::runtime_error("checkpoint: truncated or corrupt (" + std::string(what) + ")");
}

template <class T>
concept StateValue = std::is_trivially_copyable_v<T> || std::is_same_v<T, Vec2>;

class StateWriter {
public:
    explicit StateWriter(std::ostream& out) : m_out(out) {}

    /// A trivially copyable value (bool as one byte 0/1), or a Vec2 as its two doubles.
    template <StateValue T>
    void put(const T& value) {
        if constexpr (std::is_same_v<T, Vec2>) {
            put(value.x());
            put(value.y());
        } else if constexpr (std::is_same_v<T, bool>) {
            put(static_cast<std::uint8_t>(value ? 1 : 0));
        } else {
            writeBytes(&value, sizeof(T));
        }
    }
    /// Its length, then its elements (any allocator: LargeVector too).
    template <StateValue T, class A>
    void putVector(const std::vector<T, A>& values) {
        put(static_cast<std::uint64_t>(values.size()));
        if constexpr (std::is_trivially_copyable_v<T> && !std::is_same_v<T, bool>) {
            if (!values.empty()) writeBytes(values.data(), values.size() * sizeof(T));
        } else {
            for (const T& v : values) put(v);
        }
    }
    void putString(std::string_view text) {
        put(static_cast<std::uint64_t>(text.size()));
        if (!text.empty()) writeBytes(text.data(), text.size());
    }
    /// A section's four-letter tag (StateReader::expectTag).
    void putTag(std::string_view tag) {
        if (tag.size() != 4) throw std::invalid_argument("StateWriter::putTag: a tag has four letters");
        writeBytes(tag.data(), 4);
    }
    /// Raw bytes (a state written elsewhere, passed on whole).
    void writeBytes(const void* data, std::size_t bytes) {
        m_out.write(static_cast<const char*>(data), static_cast<std::streamsize>(bytes));
        if (!m_out) throw std::runtime_error("checkpoint: writing failed");
    }

private:
    std::ostream& m_out;
};

class StateReader {
public:
    explicit StateReader(std::istream& in) : m_in(in) {}

    /// A length no checkpoint reaches: 2^40 bytes (a TiB). Lengths are checked against it, or
    /// against the count the reader expects, before anything is allocated.
    static constexpr std::uint64_t kMaxBytes = std::uint64_t(1) << 40;
    static constexpr std::uint64_t kAnyCount = ~std::uint64_t(0);

    template <StateValue T>
    T get(std::string_view what) {
        if constexpr (std::is_same_v<T, Vec2>) {
            const double x = get<double>(what);
            const double y = get<double>(what);
            return Vec2(x, y);
        } else if constexpr (std::is_same_v<T, bool>) {
            const auto byte = get<std::uint8_t>(what);
            if (byte > 1) throw corruptCheckpoint(what);
            return byte == 1;
        } else {
            T value;
            readBytes(&value, sizeof(T), what);
            return value;
        }
    }
    /// A vector written by putVector. With expectedCount, any other length is corrupt.
    template <StateValue T, class A = std::allocator<T>>
    std::vector<T, A> getVector(std::string_view what, std::uint64_t expectedCount = kAnyCount) {
        const std::uint64_t count = getLength(what, sizeof(T), expectedCount);
        std::vector<T, A> values;
        if constexpr (std::is_trivially_copyable_v<T> && !std::is_same_v<T, bool>) {
            // In chunks, so a corrupt length costs at most a chunk beyond the bytes present.
            constexpr std::uint64_t kChunk = (std::uint64_t(1) << 20) / sizeof(T) + 1;
            for (std::uint64_t done = 0; done < count;) {
                const std::uint64_t chunk = std::min(kChunk, count - done);
                values.resize(done + chunk);
                readBytes(values.data() + done, chunk * sizeof(T), what);
                done += chunk;
            }
        } else {
            for (std::uint64_t k = 0; k < count; ++k) values.push_back(get<T>(what));
        }
        return values;
    }
    std::string getString(std::string_view what) {
        const std::uint64_t size = getLength(what, 1, kAnyCount);
        std::string text;
        constexpr std::uint64_t kChunk = std::uint64_t(1) << 20;
        for (std::uint64_t done = 0; done < size;) {
            const std::uint64_t chunk = std::min(kChunk, size - done);
            text.resize(done + chunk);
            readBytes(text.data() + done, chunk, what);
            done += chunk;
        }
        return text;
    }
    /// A length written before a sequence of elements of elementBytes each, checked as
    /// getVector checks it (for sequences the caller reads element by element).
    std::uint64_t getLength(std::string_view what, std::size_t elementBytes = 1,
                            std::uint64_t expectedCount = kAnyCount) {
        const auto count = get<std::uint64_t>(what);
        if (expectedCount != kAnyCount && count != expectedCount)
            throw corruptCheckpoint(std::string(what) + ": " + std::to_string(count) + " entries where " +
                                    std::to_string(expectedCount) + " were expected");
        if (count > kMaxBytes / std::max<std::size_t>(elementBytes, 1))
            throw corruptCheckpoint(std::string(what) + ": absurd length " + std::to_string(count));
        return count;
    }
    /// Reads a section's tag; throws naming both where it is another.
    void expectTag(std::string_view tag) {
        char found[4] = {};
        readBytes(found, 4, "section tag " + std::string(tag));
        if (std::string_view(found, 4) != tag) {
            std::string shown;
            for (char c : found) shown += (c >= 0x20 && c < 0x7f) ? c : '?';
            throw std::runtime_error("checkpoint: expected section " + std::string(tag) + ", found '" + shown +
                                     "' (not a checkpoint of this kind, or corrupt)");
        }
    }

private:
    void readBytes(void* data, std::size_t bytes, std::string_view what) {
        m_in.read(static_cast<char*>(data), static_cast<std::streamsize>(bytes));
        if (static_cast<std::size_t>(m_in.gcount()) != bytes || !m_in) throw corruptCheckpoint(what);
    }
    std::istream& m_in;
};

/// The 64-bit FNV-1a hash (Fowler, Noll, Vo): fast, and any changed byte changes it; not
/// cryptographic. `hash` continues an earlier one.
inline constexpr std::uint64_t kFnvOffsetBasis = 0xcbf29ce484222325ull;
inline constexpr std::uint64_t kFnvPrime = 0x100000001b3ull;
inline std::uint64_t fnv1a(std::string_view bytes, std::uint64_t hash = kFnvOffsetBasis) {
    for (const unsigned char c : bytes) {
        hash ^= c;
        hash *= kFnvPrime;
    }
    return hash;
}

/// A stream that keeps only the 64-bit FNV-1a hash of what is written to it: a state's digest
/// without holding its bytes.
class DigestBuffer : public std::streambuf {
public:
    std::uint64_t digest() const { return m_hash; }

protected:
    int_type overflow(int_type c) override {
        if (c != traits_type::eof()) add(static_cast<unsigned char>(c));
        return traits_type::not_eof(c);
    }
    std::streamsize xsputn(const char* s, std::streamsize n) override {
        for (std::streamsize k = 0; k < n; ++k) add(static_cast<unsigned char>(s[k]));
        return n;
    }

private:
    void add(unsigned char byte) {
        m_hash ^= byte;
        m_hash *= kFnvPrime;
    }
    std::uint64_t m_hash = kFnvOffsetBasis;
};

}  // namespace grainreel::sim
