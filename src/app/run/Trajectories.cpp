#include "app/run/Trajectories.hpp"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <limits>
#include <stdexcept>

namespace grainreel::app {

namespace {

using scene::TrajectoryField;
using scene::TrajectoryFormat;

/// Shortest digits that read back as x: the text formats carry the state to the bit.
void appendNumber(std::string& text, double x) {
    char buf[32];
    const auto result = std::to_chars(buf, buf + sizeof buf, x);
    text.append(buf, result.ptr);
}
void appendInteger(std::string& text, long long x) {
    char buf[24];
    const auto result = std::to_chars(buf, buf + sizeof buf, x);
    text.append(buf, result.ptr);
}

std::string frameFileName(const std::string& name, long frame) {
    char number[32];
    std::snprintf(number, sizeof number, "_%06ld.vtp", frame);
    return name + number;
}

}  // namespace

std::string trajectoryFileName(const scene::TrajectorySpec& trajectory) {
    switch (trajectory.format) {
    case TrajectoryFormat::Extxyz: return trajectory.name + ".extxyz";
    case TrajectoryFormat::Gsd: return trajectory.name + ".gsd";
    case TrajectoryFormat::Vtp: return trajectory.name + ".pvd";
    }
    return trajectory.name;
}

void checkTrajectoryPaths(const scene::SceneSpec& spec, const std::filesystem::path& dir) {
    if (spec.trajectories.empty()) return;
    if (::access(dir.c_str(), W_OK | X_OK) != 0)
        throw std::runtime_error(dir.string() + ": the trajectories cannot be written there: " + std::strerror(errno));
    for (const scene::TrajectorySpec& t : spec.trajectories) {
        const std::filesystem::path path = dir / trajectoryFileName(t);
        std::error_code ec;
        const auto status = std::filesystem::symlink_status(path, ec);
        if (!ec && std::filesystem::exists(status) && !std::filesystem::is_regular_file(status))
            throw std::runtime_error(path.string() + ": trajectory[" + t.name +
                                     "] cannot be written: something that "
                                     "is not a file is in the way");
    }
}

/// One trajectory: the particles and columns it writes, gathered at now(); the format's file(s).
class Trajectories::Writer {
public:
    Writer(const scene::TrajectorySpec& spec, sim::Engine& engine, OutputFiles& out, CollisionCounts counts)
        : m_spec(spec), m_engine(engine), m_out(out), m_counts(std::move(counts)) {
        if (spec.particles.empty()) {
            m_indices.resize(engine.size());
            for (int k = 0; k < engine.size(); ++k) m_indices[k] = k;
        } else {
            for (int number : spec.particles) {
                if (number > engine.size())
                    throw std::invalid_argument("trajectory[" + spec.name + "].particles: particle " +
                                                std::to_string(number) + " is not in the scene, which has " +
                                                std::to_string(engine.size()) + " particles");
                m_indices.push_back(number - 1);
            }
        }
    }
    virtual ~Writer() = default;

    bool has(TrajectoryField field) const {
        return std::find(m_spec.fields.begin(), m_spec.fields.end(), field) != m_spec.fields.end();
    }
    /// The frame at now(), index within the trajectory's schedule.
    virtual void frame(long index) = 0;
    virtual void finish() = 0;
    virtual void writeState(sim::StateWriter& out) = 0;
    virtual void readState(sim::StateReader& in, std::vector<std::string>& warnings) = 0;
    virtual std::vector<std::string> outputs() const = 0;

protected:
    /// The box a viewer shows: x in [0, width], y one largest diameter thick around 0, z the
    /// container's height or, with an open top, the particles' extent (and z = 0).
    struct Box {
        double lo[3], size[3];
    };
    Box box() const {
        double dmax = 0.0, zlo = 0.0, zhi = 0.0;
        for (int k = 0; k < m_engine.size(); ++k) {
            const double d = m_engine.diameter(k), z = m_engine.position(k).y();
            dmax = std::max(dmax, d);
            zlo = std::min(zlo, z - d / 2);
            zhi = std::max(zhi, z + d / 2);
        }
        const double width = m_engine.config().boundaries.width;
        const double height = m_engine.config().boundaries.height;
        if (height > 0.0) zlo = 0.0, zhi = height;
        return {{0.0, -dmax / 2, zlo}, {width, dmax, zhi - zlo}};
    }
    const std::vector<int>& counts() const { return m_counts(); }

    const scene::TrajectorySpec& m_spec;
    sim::Engine& m_engine;
    OutputFiles& m_out;
    CollisionCounts m_counts;
    std::vector<int> m_indices;  ///< input indices, ascending by paper number
};

namespace {

/// Extended XYZ: per frame the particle count, a comment line of key=value pairs (Lattice,
/// Origin, Properties, Time) and a row per particle.
class ExtxyzWriter : public Trajectories::Writer {
public:
    ExtxyzWriter(const scene::TrajectorySpec& spec, sim::Engine& engine, OutputFiles& out,
                 Trajectories::CollisionCounts counts)
        : Writer(spec, engine, out, std::move(counts)), m_name(trajectoryFileName(spec)), m_file(out.open(m_name)) {
        // species and pos are the format's own columns: ASE and OVITO need them.
        m_properties = "species:S:1:pos:R:3";
        if (has(TrajectoryField::Velocity)) m_properties += ":velo:R:3";
        if (has(TrajectoryField::Omega)) m_properties += ":omega:R:1";
        if (has(TrajectoryField::Diameter)) m_properties += ":diameter:R:1";
        if (has(TrajectoryField::Id)) m_properties += ":id:I:1";
        if (has(TrajectoryField::Collisions)) m_properties += ":collisions:I:1";
    }
    void frame(long) override {
        m_text.clear();
        appendInteger(m_text, static_cast<long long>(m_indices.size()));
        const Box b = box();
        m_text += "\nLattice=\"";
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) {
                if (i + j > 0) m_text += ' ';
                appendNumber(m_text, i == j ? b.size[i] : 0.0);
            }
        m_text += "\" Origin=\"";
        for (int i = 0; i < 3; ++i) {
            if (i > 0) m_text += ' ';
            appendNumber(m_text, b.lo[i]);
        }
        m_text += "\" Properties=" + m_properties + " Time=";
        appendNumber(m_text, m_engine.now());
        m_text += " pbc=\"";
        m_text += m_engine.config().boundaries.periodicX ? 'T' : 'F';
        m_text += " F ";
        m_text += m_engine.config().boundaries.periodicZ ? 'T' : 'F';
        m_text += "\"\n";
        const std::vector<int>* n = has(TrajectoryField::Collisions) ? &counts() : nullptr;
        for (int k : m_indices) {
            const sim::ParticleState s = m_engine.state(k);
            m_text += "X ";
            appendNumber(m_text, s.position.x());
            m_text += " 0 ";
            appendNumber(m_text, s.position.y());
            if (has(TrajectoryField::Velocity)) {
                m_text += ' ';
                appendNumber(m_text, s.velocity.x());
                m_text += " 0 ";
                appendNumber(m_text, s.velocity.y());
            }
            if (has(TrajectoryField::Omega)) m_text += ' ', appendNumber(m_text, s.omega);
            if (has(TrajectoryField::Diameter)) m_text += ' ', appendNumber(m_text, s.diameter);
            if (has(TrajectoryField::Id)) m_text += ' ', appendInteger(m_text, k + 1);
            if (n) m_text += ' ', appendInteger(m_text, (*n)[k]);
            m_text += '\n';
        }
        m_file.write(m_text.data(), static_cast<std::streamsize>(m_text.size()));
    }
    void finish() override {}
    void writeState(sim::StateWriter& out) override { out.putString(m_out.writtenSoFar(m_name)); }
    void readState(sim::StateReader& in, std::vector<std::string>&) override {
        const std::string bytes = in.getString("trajectory bytes");
        m_file.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    }
    std::vector<std::string> outputs() const override { return {m_name}; }

private:
    std::string m_name;
    std::ofstream& m_file;
    std::string m_properties;
    std::string m_text;  ///< one frame, reused
};

/// GSD file layer 2.0 (the gsd package's specification): a 256-byte header, data chunks, and at
/// the end the index (32 bytes per chunk, sorted by frame, then name) and the name list.
/// Chunks follow the HOOMD schema 1.4; what it has no chunk for goes under log/ (the gsd
/// package's HOOMD reader returns those as frame.log[...]).
class GsdWriter : public Trajectories::Writer {
public:
    GsdWriter(const scene::TrajectorySpec& spec, sim::Engine& engine, OutputFiles& out,
              Trajectories::CollisionCounts counts)
        : Writer(spec, engine, out, std::move(counts)), m_name(trajectoryFileName(spec)), m_file(out.open(m_name)) {}

    void frame(long index) override {
        if (m_written == 0) writeHeader(0, 0, 0, 0);
        const auto frame = static_cast<std::uint64_t>(index);
        const auto n = static_cast<std::uint64_t>(m_indices.size());
        const std::uint64_t step = frame;
        const std::uint8_t dimensions = 3;
        const Box b = box();
        const std::array<float, 6> boxChunk{float(b.size[0]), float(b.size[1]), float(b.size[2]), 0.0f, 0.0f, 0.0f};
        const auto count = static_cast<std::uint32_t>(n);
        chunk(frame, kStep, kUint64, 1, 1, &step);
        chunk(frame, kDimensions, kUint8, 1, 1, &dimensions);
        chunk(frame, kBox, kFloat, 6, 1, boxChunk.data());
        chunk(frame, kN, kUint32, 1, 1, &count);
        if (n > 0) {
            m_floats.assign(3 * n, 0.0f);
            for (std::size_t i = 0; i < n; ++i) {
                const sim::Vec2 r = m_engine.position(m_indices[i]);
                m_floats[3 * i] = float(r.x());
                m_floats[3 * i + 2] = float(r.y());
            }
            chunk(frame, kPosition, kFloat, n, 3, m_floats.data());
            if (has(TrajectoryField::Velocity)) {
                for (std::size_t i = 0; i < n; ++i) {
                    const sim::Vec2 v = m_engine.velocity(m_indices[i]);
                    m_floats[3 * i] = float(v.x());
                    m_floats[3 * i + 2] = float(v.y());
                }
                chunk(frame, kVelocity, kFloat, n, 3, m_floats.data());
            }
            if (has(TrajectoryField::Diameter)) {
                for (std::size_t i = 0; i < n; ++i) m_floats[i] = float(m_engine.diameter(m_indices[i]));
                chunk(frame, kDiameter, kFloat, n, 1, m_floats.data());
            }
            if (has(TrajectoryField::Omega)) {
                m_doubles.resize(n);
                for (std::size_t i = 0; i < n; ++i) m_doubles[i] = m_engine.omega(m_indices[i]);
                chunk(frame, kOmega, kDouble, n, 1, m_doubles.data());
            }
            if (has(TrajectoryField::Id)) {
                m_integers.resize(n);
                for (std::size_t i = 0; i < n; ++i) m_integers[i] = static_cast<std::uint32_t>(m_indices[i] + 1);
                chunk(frame, kId, kUint32, n, 1, m_integers.data());
            }
            if (has(TrajectoryField::Collisions)) {
                const std::vector<int>& c = counts();
                m_integers.resize(n);
                for (std::size_t i = 0; i < n; ++i) m_integers[i] = static_cast<std::uint32_t>(c[m_indices[i]]);
                chunk(frame, kCollisions, kUint32, n, 1, m_integers.data());
            }
        }
        const double time = m_engine.now();
        chunk(frame, kTime, kDouble, 1, 1, &time);
    }

    void finish() override {
        if (m_written == 0) writeHeader(0, 0, 0, 0);
        // The index, then the names; the header points at both.
        const std::uint64_t indexAt = m_written;
        for (const Entry& e : m_index) {
            put(e.frame);
            put(e.n);
            put(e.location);
            put(e.m);
            put(e.id);
            put(e.type);
            put(std::uint8_t{0});  // flags
        }
        // File layer 2.0 packs the names, each with its terminator, in a block of 64-byte units
        // that ends in a zero byte (the empty name that ends the list).
        const std::uint64_t namesAt = m_written;
        std::string names;
        for (const char* name : kNames) names.append(name, std::strlen(name) + 1);
        names.resize((names.size() / kNameUnit + 1) * kNameUnit, '\0');
        m_file.write(names.data(), static_cast<std::streamsize>(names.size()));
        m_written += names.size();
        m_file.seekp(0);
        writeHeader(indexAt, m_index.size(), namesAt, names.size() / kNameUnit);
        m_file.seekp(0, std::ios::end);
    }

    void writeState(sim::StateWriter& out) override {
        out.putString(m_out.writtenSoFar(m_name));
        out.put<std::uint64_t>(m_index.size());
        for (const Entry& e : m_index) {
            out.put(e.frame);
            out.put(e.n);
            out.put(e.location);
            out.put(e.m);
            out.put(e.id);
            out.put(e.type);
        }
    }
    void readState(sim::StateReader& in, std::vector<std::string>&) override {
        const std::string bytes = in.getString("trajectory bytes");
        m_file.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
        m_written = bytes.size();
        m_index.resize(in.getLength("gsd index", 32));
        for (Entry& e : m_index) {
            e.frame = in.get<std::uint64_t>("gsd frame");
            e.n = in.get<std::uint64_t>("gsd N");
            e.location = in.get<std::int64_t>("gsd location");
            e.m = in.get<std::uint32_t>("gsd M");
            e.id = in.get<std::uint16_t>("gsd id");
            e.type = in.get<std::uint8_t>("gsd type");
            if (e.location <= 0 || static_cast<std::uint64_t>(e.location) >= m_written || e.id >= kNames.size())
                throw sim::corruptCheckpoint("gsd index");
        }
    }
    std::vector<std::string> outputs() const override { return {m_name}; }

private:
    // The chunk names' ids are their places in this list; the index is sorted by frame, then id.
    static constexpr std::array<const char*, 11> kNames{"configuration/step",
                                                        "configuration/dimensions",
                                                        "configuration/box",
                                                        "particles/N",
                                                        "particles/position",
                                                        "particles/velocity",
                                                        "particles/diameter",
                                                        "log/particles/omega",
                                                        "log/particles/id",
                                                        "log/particles/collisions",
                                                        "log/time"};
    enum Name : std::uint16_t {
        kStep,
        kDimensions,
        kBox,
        kN,
        kPosition,
        kVelocity,
        kDiameter,
        kOmega,
        kId,
        kCollisions,
        kTime
    };
    // The specification's type codes.
    enum Type : std::uint8_t { kUint8 = 1, kUint32 = 3, kUint64 = 4, kFloat = 9, kDouble = 10 };
    static std::size_t typeSize(std::uint8_t type) {
        return type == kUint8 ? 1 : type == kUint32 || type == kFloat ? 4 : 8;
    }

    struct Entry {
        std::uint64_t frame = 0;
        std::uint64_t n = 0;
        std::int64_t location = 0;
        std::uint32_t m = 0;
        std::uint16_t id = 0;
        std::uint8_t type = 0;
    };

    static constexpr std::size_t kNameUnit = 64;  // the specification's GSD_NAME_SIZE

    // The file is little-endian; so is every machine grainreel builds for (x86-64, aarch64).
    template <class T>
    void put(const T& value) {
        m_file.write(reinterpret_cast<const char*>(&value), sizeof value);
        m_written += sizeof value;
    }
    void chunk(std::uint64_t frame, Name name, Type type, std::uint64_t n, std::uint32_t m, const void* data) {
        m_index.push_back({frame, n, static_cast<std::int64_t>(m_written), m, name, type});
        const std::size_t bytes = n * m * typeSize(type);
        m_file.write(static_cast<const char*>(data), static_cast<std::streamsize>(bytes));
        m_written += bytes;
    }
    void writeHeader(std::uint64_t indexAt, std::uint64_t entries, std::uint64_t namesAt, std::uint64_t names) {
        const std::uint64_t before = m_written;
        put<std::uint64_t>(0x65DF65DF65DF65DFull);  // the specification's magic number
        put(indexAt);
        put(entries);
        put(namesAt);
        put(names);
        put<std::uint32_t>((1u << 16) | 4u);  // HOOMD schema 1.4
        put<std::uint32_t>(2u << 16);         // file layer 2.0
        char text[64] = {};
        std::snprintf(text, sizeof text, "grainreel %s", GRAINREEL_VERSION);
        m_file.write(text, sizeof text);
        char schema[64] = {};
        std::strcpy(schema, "hoomd");
        m_file.write(schema, sizeof schema);
        const char reserved[80] = {};
        m_file.write(reserved, sizeof reserved);
        m_written = before == 0 ? 256 : before;  // rewritten in place at the end: the size stays
    }

    std::string m_name;
    std::ofstream& m_file;
    std::uint64_t m_written = 0;  ///< bytes in the file
    std::vector<Entry> m_index;
    std::vector<float> m_floats;
    std::vector<double> m_doubles;
    std::vector<std::uint32_t> m_integers;
};

/// VTK XML PolyData: one vertex per particle, the columns as point data (ASCII, shortest digits);
/// the .pvd collection lists each frame's file with its time.
class VtpWriter : public Trajectories::Writer {
public:
    VtpWriter(const scene::TrajectorySpec& spec, sim::Engine& engine, OutputFiles& out,
              Trajectories::CollisionCounts counts)
        : Writer(spec, engine, out, std::move(counts)) {}

    void frame(long index) override {
        const std::string name = frameFileName(m_spec.name, index);
        const auto n = m_indices.size();
        const std::vector<int>* collisions = has(TrajectoryField::Collisions) ? &counts() : nullptr;
        m_text = "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
                 "<PolyData>\n<Piece NumberOfPoints=\"";
        appendInteger(m_text, static_cast<long long>(n));
        m_text += "\" NumberOfVerts=\"";
        appendInteger(m_text, static_cast<long long>(n));
        m_text +=
            "\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n"
            "<Points>\n<DataArray type=\"Float64\" Name=\"position\" NumberOfComponents=\"3\" format=\"ascii\">\n";
        for (int k : m_indices) {
            const sim::Vec2 r = m_engine.position(k);
            appendNumber(m_text, r.x());
            m_text += " 0 ";
            appendNumber(m_text, r.y());
            m_text += '\n';
        }
        m_text += "</DataArray>\n</Points>\n<PointData>\n";
        if (has(TrajectoryField::Velocity)) {
            m_text += "<DataArray type=\"Float64\" Name=\"velocity\" NumberOfComponents=\"3\" format=\"ascii\">\n";
            for (int k : m_indices) {
                const sim::Vec2 v = m_engine.velocity(k);
                appendNumber(m_text, v.x());
                m_text += " 0 ";
                appendNumber(m_text, v.y());
                m_text += '\n';
            }
            m_text += "</DataArray>\n";
        }
        const auto column = [&](const char* type, const char* title, auto value) {
            m_text += "<DataArray type=\"";
            m_text += type;
            m_text += "\" Name=\"";
            m_text += title;
            m_text += "\" format=\"ascii\">\n";
            for (int k : m_indices) {
                value(k);
                m_text += '\n';
            }
            m_text += "</DataArray>\n";
        };
        if (has(TrajectoryField::Omega))
            column("Float64", "omega", [&](int k) { appendNumber(m_text, m_engine.omega(k)); });
        if (has(TrajectoryField::Diameter))
            column("Float64", "diameter", [&](int k) { appendNumber(m_text, m_engine.diameter(k)); });
        if (has(TrajectoryField::Id)) column("Int64", "id", [&](int k) { appendInteger(m_text, k + 1); });
        if (collisions) column("Int32", "collisions", [&](int k) { appendInteger(m_text, (*collisions)[k]); });
        m_text += "</PointData>\n<Verts>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n";
        for (std::size_t i = 0; i < n; ++i) appendInteger(m_text, static_cast<long long>(i)), m_text += '\n';
        m_text += "</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
        for (std::size_t i = 1; i <= n; ++i) appendInteger(m_text, static_cast<long long>(i)), m_text += '\n';
        m_text += "</DataArray>\n</Verts>\n</Piece>\n</PolyData>\n</VTKFile>\n";
        // Written whole and closed now; put in place with the run's other outputs, or at a
        // checkpoint (commitFile rewrites the manifest, too dear for every frame).
        const std::filesystem::path path = m_out.reservePath(name);
        std::ofstream file(path, std::ios::binary);
        file.write(m_text.data(), static_cast<std::streamsize>(m_text.size()));
        file.close();
        if (!file)
            throw std::runtime_error(path.string() +
                                     ": the trajectory frame could not be written: " + std::strerror(errno));
        m_frames.push_back({m_engine.now(), name});
    }

    void finish() override {
        std::ofstream& pvd = m_out.open(trajectoryFileName(m_spec));
        pvd << "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
               "<Collection>\n";
        for (const auto& [time, file] : m_frames) {
            std::string t;
            appendNumber(t, time);
            pvd << "<DataSet timestep=\"" << t << "\" part=\"0\" file=\"" << file << "\"/>\n";
        }
        pvd << "</Collection>\n</VTKFile>\n";
    }

    void writeState(sim::StateWriter& out) override {
        // The frames so far outlive a killed run: a resumed one adopts them.
        for (; m_committed < m_frames.size(); ++m_committed) m_out.commitFile(m_frames[m_committed].second);
        out.put<std::uint64_t>(m_frames.size());
        for (const auto& [time, file] : m_frames) {
            out.put(time);
            out.putString(file);
        }
    }
    void readState(sim::StateReader& in, std::vector<std::string>& warnings) override {
        m_frames.resize(in.getLength("vtp frames", 16));
        for (auto& [time, file] : m_frames) {
            time = in.get<double>("vtp time");
            file = in.getString("vtp file");
            if (!m_out.adopt(file))
                warnings.push_back((m_out.dir() / file).string() + ": this trajectory frame, written before the "
                                                                   "checkpoint, is missing");
        }
        m_committed = m_frames.size();
    }
    std::vector<std::string> outputs() const override {
        std::vector<std::string> all{trajectoryFileName(m_spec)};
        for (const auto& frame : m_frames) all.push_back(frame.second);
        return all;
    }

private:
    std::vector<std::pair<double, std::string>> m_frames;  ///< time and file of each frame written
    std::size_t m_committed = 0;                           ///< frames put in place (at checkpoints)
    std::string m_text;
};

}  // namespace

Trajectories::Trajectories(const scene::SceneSpec& spec, sim::Engine& engine, Timetable& timetable, OutputFiles& out,
                           CollisionCounts collisionCounts) {
    for (const scene::TrajectorySpec& t : spec.trajectories) {
        std::unique_ptr<Writer> writer;
        switch (t.format) {
        case TrajectoryFormat::Extxyz: writer = std::make_unique<ExtxyzWriter>(t, engine, out, collisionCounts); break;
        case TrajectoryFormat::Gsd: writer = std::make_unique<GsdWriter>(t, engine, out, collisionCounts); break;
        case TrajectoryFormat::Vtp: writer = std::make_unique<VtpWriter>(t, engine, out, collisionCounts); break;
        }
        Writer* w = writer.get();
        const auto action = [w](const Timetable::Occurrence& at) { w->frame(at.index); };
        const double end = spec.run.duration;
        if (t.times.empty())
            timetable.add("trajectory:" + t.name, {0, 0.0}, Timetable::everyInterval(t.interval, end), action);
        else
            timetable.add("trajectory:" + t.name, {0, t.times.front()}, Timetable::listed(t.times), action);
        m_writers.push_back(std::move(writer));
    }
}

Trajectories::~Trajectories() = default;

void Trajectories::finish() {
    m_outputs.clear();
    for (auto& w : m_writers) {
        w->finish();
        for (std::string& name : w->outputs()) m_outputs.push_back(std::move(name));
    }
}

void Trajectories::writeState(sim::StateWriter& out) {
    out.putTag("TRAJ");
    out.put<std::uint64_t>(m_writers.size());
    for (auto& w : m_writers) w->writeState(out);
}

void Trajectories::readState(sim::StateReader& in, std::vector<std::string>& warnings) {
    in.expectTag("TRAJ");
    in.getLength("trajectories", 8, m_writers.size());
    for (auto& w : m_writers) w->readState(in, warnings);
}

}  // namespace grainreel::app
