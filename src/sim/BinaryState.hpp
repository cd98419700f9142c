#pragma once
/// Byte streams of saved state (checkpoints): trivially copyable values in host byte order.

#include <cstdint>
#include <istream>
#include <ostream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace grainreel::sim {

class StateWriter {
public:
    explicit StateWriter(std::ostream& out) : m_out(out) {}
    template <class T> void put(const T& value) {
        static_assert(std::is_trivially_copyable_v<T>);
        m_out.write(reinterpret_cast<const char*>(&value), sizeof(T));
    }
    template <class V> void putVector(const V& values) {
        put<std::uint64_t>(values.size());
        if (!values.empty()) m_out.write(reinterpret_cast<const char*>(values.data()), sizeof(values[0]) * values.size());
    }
    void putString(const std::string& text) { putVector(text); }
    void putTag(const char (&tag)[5]) { m_out.write(tag, 4); }

private:
    std::ostream& m_out;
};

class StateReader {
public:
    explicit StateReader(std::istream& in) : m_in(in) {}
    template <class T> T get() {
        static_assert(std::is_trivially_copyable_v<T>);
        T value;
        read(reinterpret_cast<char*>(&value), sizeof(T), "value");
        return value;
    }
    template <class T> std::vector<T> getVector() {
        const auto n = get<std::uint64_t>();
        if (n > kMaxElements / sizeof(T)) fail("a length of " + std::to_string(n));
        std::vector<T> values(n);
        if (n) read(reinterpret_cast<char*>(values.data()), sizeof(T) * n, "array");
        return values;
    }
    std::string getString() {
        const auto bytes = getVector<char>();
        return std::string(bytes.begin(), bytes.end());
    }
    void expectTag(const char (&tag)[5]) {
        char found[4];
        read(found, 4, "section tag");
        if (std::string(found, 4) != std::string(tag, 4))
            fail("section '" + std::string(tag, 4) + "' expected, found '" + std::string(found, 4) + "'");
    }

private:
    static constexpr std::uint64_t kMaxElements = std::uint64_t(1) << 36;  // bytes: far beyond any run's state
    [[noreturn]] static void fail(const std::string& what) {
        throw std::runtime_error("checkpoint: truncated or corrupt (" + what + ")");
    }
    void read(char* to, std::size_t bytes, const char* what) {
        m_in.read(to, static_cast<std::streamsize>(bytes));
        if (static_cast<std::size_t>(m_in.gcount()) != bytes) fail(std::string("short read of a ") + what);
    }
    std::istream& m_in;
};

} // namespace grainreel::sim
