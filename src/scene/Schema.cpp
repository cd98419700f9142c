/// The rows of the scene format (see Schema.hpp) and the docs' tables made from them. A row's
/// meaning is the sentence docs/scene.md gives it; longer explanations stay in the docs' prose.

#include "scene/Schema.hpp"
#include "scene/Limits.hpp"
#include "scene/TomlText.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <map>
#include <stdexcept>
#include <type_traits>

namespace grainreel::scene {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr std::int64_t kIntMax = std::numeric_limits<int>::max();
constexpr std::int64_t kInt64Max = std::numeric_limits<std::int64_t>::max();

/// An interval of floats; infinite ends are written "inf".
struct Interval {
    double lo = -kInf;
    double hi = kInf;
    bool loOpen = true;
    bool hiOpen = true;
};
constexpr Interval positive{0.0, kInf, true, true};
constexpr Interval nonNegative{0.0, kInf, false, true};
constexpr Interval closedInterval(double lo, double hi) { return {lo, hi, false, false}; }
constexpr Interval openInterval(double lo, double hi) { return {lo, hi, true, true}; }

struct IntInterval {
    std::int64_t lo;
    std::int64_t hi;
};

const std::string kOutputNameAllowed =
    "one or more of `A-Z a-z 0-9 _ . -`; unique among all `[[movie]]`, `[[snapshots]]`, `[[figure]]` and "
    "`[[trajectory]]` names";

/// A value as TOML text, the way resolvedSceneToml writes it; nothing for an absent optional.
std::optional<std::string> tomlText(double value) { return tomlReal(value); }
std::optional<std::string> tomlText(bool value) { return std::string(tomlBool(value)); }
std::optional<std::string> tomlText(const std::string& value) { return tomlString(value); }
std::optional<std::string> tomlText(const std::vector<double>& values) { return realList(values); }
std::optional<std::string> tomlText(const std::vector<int>& values) { return intList(values); }
template <class T>
requires std::is_integral_v<T> std::optional<std::string> tomlText(T value) { return std::to_string(value); }
std::optional<std::string> tomlText(const std::optional<double>& value) {
    if (!value) return std::nullopt;
    return tomlReal(*value);
}

/// A default as the docs write it: everyday magnitudes as TOML writes them, small and large ones
/// with a short exponent (1.0e-3, 1.0e6), as scene files usually do.
std::string docText(double value) {
    const double magnitude = std::fabs(value);
    if (value == 0.0 || !std::isfinite(value) || (magnitude >= 1e-2 && magnitude < 1e5)) return tomlReal(value);
    char buffer[64];
    const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value, std::chars_format::scientific);
    const std::string text(buffer, result.ptr);  // "1e-03", "2.5e+06"
    const std::size_t e = text.find('e');
    std::string mantissa = text.substr(0, e);
    if (mantissa.find('.') == std::string::npos) mantissa += ".0";
    return mantissa + "e" + std::to_string(std::stoi(text.substr(e + 1)));
}
/// Text as Markdown code: `text`.
std::string code(const std::string& text) {
    std::string quoted;
    quoted.reserve(text.size() + 2);
    quoted += '`';
    quoted += text;
    quoted += '`';
    return quoted;
}

/// The docs' default column: `value`, or "absent" for an empty optional.
std::string docDefault(double value) { return code(docText(value)); }
template <class T>
std::string docDefault(const T& value) {
    const std::optional<std::string> text = tomlText(value);
    return text ? code(*text) : "absent";
}

/// A row builder: the common fields, then modifiers for the docs' columns.
struct Row : SchemaKey {
    /// The value is read from (and written as) the member of a spec; the default is the member's
    /// initializer, written as TOML unless the row states a phrase of its own.
    template <class Spec, class T>
    Row&& bind(T Spec::*member) && {
        owner = typeid(Spec);
        valueOf = [member](const void* spec) { return tomlText(static_cast<const Spec*>(spec)->*member); };
        if (defaultText.empty()) defaultText = docDefault(Spec{}.*member);
        return std::move(*this);
    }
    /// resolvedSceneToml writes the key with code of its own (it may leave it out).
    Row&& writtenByCode() && {
        valueOf = nullptr;
        owner = typeid(void);
        return std::move(*this);
    }
    Row&& defaulting(std::string text) && {
        defaultText = std::move(text);
        return std::move(*this);
    }
    Row&& allowing(std::string text) && {
        allowed = std::move(text);
        return std::move(*this);
    }
    /// A condition after the range: "[0, 0.5]; > 0 only with ...".
    Row&& note(const std::string& text) && {
        allowed += "; " + text;
        return std::move(*this);
    }
    Row&& choosing(std::span<const std::string_view> names) && {
        choices = names;
        allowed = choiceText(names);
        return std::move(*this);
    }

    static std::string choiceText(std::span<const std::string_view> names) {
        std::string text;
        for (auto name : names) text += (text.empty() ? "" : ", ") + code(tomlString(std::string(name)));
        return text;
    }
};

Row base(std::string table, std::string key, KeyType type, std::string unit, std::string meaning) {
    Row row;
    row.table = std::move(table);
    row.key = std::move(key);
    row.type = type;
    row.unit = std::move(unit);
    row.meaning = std::move(meaning);
    return row;
}

/// "(0, inf)", "[0, 1]".
std::string intervalText(double lo, double hi, bool loOpen, bool hiOpen) {
    auto end = [](double x) { return std::isinf(x) ? std::string(x > 0 ? "inf" : "-inf") : formatShort(x); };
    return std::string(loOpen ? "(" : "[") + end(lo) + ", " + end(hi) + (hiOpen ? ")" : "]");
}

template <class Spec>
Row real(std::string table, std::string key, double Spec::*member, Interval range, std::string unit,
         std::string meaning) {
    Row row = base(std::move(table), std::move(key), KeyType::Float, std::move(unit), std::move(meaning));
    row.lo = range.lo, row.hi = range.hi, row.loOpen = range.loOpen, row.hiOpen = range.hiOpen;
    row.realDefault = Spec{}.*member;
    row.allowed = intervalText(range.lo, range.hi, range.loOpen, range.hiOpen);
    return std::move(row).bind(member);
}

template <class Spec, class T>
Row integer(std::string table, std::string key, T Spec::*member, IntInterval range, std::string unit,
            std::string meaning) {
    Row row = base(std::move(table), std::move(key), KeyType::Integer, std::move(unit), std::move(meaning));
    row.intLo = range.lo, row.intHi = range.hi;
    row.intDefault = static_cast<std::int64_t>(Spec{}.*member);
    row.allowed = range.hi == kInt64Max ? "≥ " + std::to_string(range.lo)
                                        : "[" + std::to_string(range.lo) + ", " + std::to_string(range.hi) + "]";
    return std::move(row).bind(member);
}

template <class Spec>
Row boolean(std::string table, std::string key, bool Spec::*member, std::string meaning) {
    Row row = base(std::move(table), std::move(key), KeyType::Boolean, "", std::move(meaning));
    row.boolDefault = Spec{}.*member;
    row.allowed = "`true`, `false`";
    return std::move(row).bind(member);
}

/// A string member: any string, or with choosing() one of a list.
template <class Spec>
Row text(std::string table, std::string key, std::string Spec::*member, std::string meaning) {
    Row row = base(std::move(table), std::move(key), KeyType::String, "", std::move(meaning));
    row.stringDefault = Spec{}.*member;
    row.allowed = "any string";
    return std::move(row).bind(member);
}

/// A string naming an enum member's value: one of `names` (in the order of the enum's values); the
/// default is the name of the member's initializer.
template <class Spec, class E>
requires std::is_enum_v<E> Row choice(std::string table, std::string key, std::span<const std::string_view> names,
                                      E Spec::*member, std::string meaning) {
    Row row = base(std::move(table), std::move(key), KeyType::String, "", std::move(meaning));
    row.stringDefault = std::string(names[static_cast<std::size_t>(Spec{}.*member)]);
    row.defaultText = code(tomlString(row.stringDefault));
    return std::move(row).choosing(names);
}

/// A key the parser reads with code of its own (arrays, mixed types, ranges that depend on other
/// keys); the docs' columns are given as they read.
Row other(std::string table, std::string key, std::string typeText, std::string unit, std::string defaultText,
          std::string allowed, std::string meaning) {
    Row row = base(std::move(table), std::move(key), KeyType::Other, std::move(unit), std::move(meaning));
    row.typeText = std::move(typeText);
    row.defaultText = std::move(defaultText);
    row.allowed = std::move(allowed);
    return row;
}

/// A row of the docs that stands for a group of keys (*picture style*).
Row note(std::string table, std::string name, std::string meaning) {
    Row row = base(std::move(table), std::move(name), KeyType::Other, "", std::move(meaning));
    return row;
}

std::vector<SchemaKey> makeRows() {
    std::vector<Row> rows{
        other("", "version", "integer", "", "*required*", "`1`", "Scene format version."),
        text("", "name", &SceneSpec::name, "Name of the scene, used for outputs.")
            .defaulting("the file's stem (`box` for `scenes/box.toml`)")
            .allowing("any string"),
        integer("", "seed", &SceneSpec::seed, {0, kInt64Max}, "",
                "Seed of the random numbers (initial velocities). The same seed gives the same run."),
        integer("particles", "count", &ParticlesSpec::count, {1, kIntMax}, "",
                "Number of particles, N. With `[start]` it may be left out (the file's rows give N); if given it must "
                "equal the file's rows (checked when the file is read, by `check` and `run`).")
            .writtenByCode()
            .defaulting("*required with `[lattice]`*"),
        real("particles", "diameter", &ParticlesSpec::diameter, positive, "m",
             "Diameter d of every particle that has no per-particle diameter."),
        other("particles", "diameters", "array of floats", "m", "absent",
              "each in (0, inf); length = `count` when `count` is given",
              "Per-particle diameters (polydisperse), in lattice order."),
        real("particles", "diameter_spread", &ParticlesSpec::diameterSpread, closedInterval(0.0, 0.5), "",
             "Polydispersity s: particle k gets the diameter d (1 − s u_k), u_k uniform in [0, 1) drawn from `seed`, "
             "so `diameter` stays the largest and the lattice is the monodisperse one. 0: every particle has "
             "`diameter`. The paper leaves polydispersity open; `examples/studies/crack_map.toml` measures it.")
            .note("> 0 only with `[lattice]` and no `diameters`"),
        real("particles", "density", &ParticlesSpec::density, positive, "kg/m^3",
             "Mass = density · π d³ / 6, unless a start file gives the column `m`."),
        real("particles", "inertia_factor", &ParticlesSpec::inertiaFactor, {0.0, 1.0, true, false}, "",
             "q in I = q m (d/2)²: 0.4 for solid spheres, 0.5 for disks."),
        integer("lattice", "row", &LatticeSpec::row, {2, kIntMax}, "", "Particles in the bottom row."),
        real("lattice", "gap", &LatticeSpec::gap, {0.0, 1.0, false, true}, "",
             "Δ: relative gap, lattice constant d (1 + Δ)."),
        text("start", "file", &StartFileSpec::file,
             "CSV file with a header row and columns `x,z` and optionally `id,vx,vz,omega,d,m`. A relative path is "
             "resolved against the scene file's folder (not the working directory) and stored as an absolute path.")
            .defaulting("*required in `[start]`*")
            .allowing("path of an existing file"),
        real("container", "width", &ContainerSpec::width, positive, "m", "L, box width; the period when `periodic_x`."),
        real("container", "height", &ContainerSpec::height, nonNegative, "m",
             "Box height; `0` = open top (no top wall). The period when `periodic_z`."),
        boolean("container", "periodic_x", &ContainerSpec::periodicX, "Periodic in x (no left or right wall)."),
        boolean("container", "periodic_z", &ContainerSpec::periodicZ, "Periodic in z (no bottom or top wall).")
            .allowing("`true` only with `height` > 0"),
        other("container", "walls", "array of strings", "", "see below",
              R"~(each of `"left"`, `"right"`, `"bottom"`, `"top"`, at most once)~",
              "The walls present. `[]` means none."),
        real("container", "plate_friction", &ContainerSpec::plateFriction, nonNegative, "",
             "κ, friction with the front and back plates per unit normal impulse of a pair collision; `0` = none "
             "(the paper's model). See below."),
        other("gravity", "g", "array of 2 floats", "m/s^2", "`[0.0, -9.81]`", "exactly 2 elements, each finite",
              "Gravitational acceleration (g_x, g_z); z points up."),
        real("material", "restitution", &MaterialSpec::restitution, closedInterval(0.0, 1.0), "",
             "ε, normal restitution."),
        real("material", "friction", &MaterialSpec::friction, closedInterval(0.0, kInf), "",
             "μ, Coulomb friction coefficient; `inf` = contacts never slide (β = β₀)."),
        real("material", "tangential_restitution", &MaterialSpec::tangentialRestitution, closedInterval(-1.0, 1.0), "",
             "β₀, maximum tangential restitution (−1 smooth, +1 perfectly rough)."),
        choice("relax", "mode", kRelaxModeNames, &RelaxSpec::mode,
               "`fixed`: relax for `duration`. `steady`: relax until the density and energy profiles settle."),
        real("relax", "duration", &RelaxSpec::duration, nonNegative, "s",
             "t_r, relaxation time for mode `fixed`; `0` = no relaxation."),
        real("relax", "mean_speed", &RelaxSpec::meanSpeed, positive, "m/s",
             "√⟨v²⟩ after relaxation (velocities rescaled); also the amplitude of the initial random velocities."),
        real("relax", "check_interval", &RelaxSpec::checkInterval, positive, "s",
             "Mode `steady`: time between profile comparisons."),
        real("relax", "tolerance", &RelaxSpec::tolerance, positive, "",
             R"~(Mode `steady`: relative L1 change of the profiles between two checks counted as "settled".)~"),
        integer("relax", "stable_checks", &RelaxSpec::stableChecks, {1, kIntMax}, "",
                "Mode `steady`: consecutive settled checks needed to stop."),
        real("relax", "max_duration", &RelaxSpec::maxDuration, positive, "s",
             "Mode `steady`: give up with an error after this long."),
        real("relax", "bin_height", &RelaxSpec::binHeight, nonNegative, "m",
             "Mode `steady`: height of the profile bins; `0` = 5 d."),
        real("run", "duration", &RunSpec::duration, positive, "s", "Simulated time after t = 0."),
        other(
            "run", "remove_bottom_at", "float or `\"never\"`", "s",
            R"~(`0.0`; `"never"` when there is no bottom wall)~", R"~([0, `duration`] or `"never"`)~",
            R"~(Time at which the bottom wall is removed (the flow starts); `"never"` keeps it. Without a bottom wall a number is an error.)~"),
        other(
            "run", "tc", "float or `\"auto\"`", "s", "`\"auto\"`", R"~([0, inf) or `"auto"`)~",
            R"~(t_c of the TC model (Luding & McNamara 1998): a collision less than t_c after the particle's previous one is treated as elastic; `0` disables. `"auto"` is 10⁻⁷ d_max / v with v = max(`relax.mean_speed`, √(\|g\| d_max)): 10⁻⁹ s in the paper's scenes, the largest value measured to leave their observables within the seed-to-seed spread (docs/tradeoffs.md). The value used is `tc` in summary.json.)~"),
        real("run", "sample_interval", &RunSpec::sampleInterval, nonNegative, "s",
             "Spacing of the time series (`timeseries.csv`); `0` = no time series."),
        other("run", "dump_times", "array of floats", "s", "", "each in [0, `duration`], no duplicates",
              "Times of per-particle state dumps; stored sorted.")
            .bind(&RunSpec::dumpTimes),
        other("run", "dump_interval", "float", "s", "absent = none", "(0, inf); with `dump_times` at most 10⁴ dumps",
              "Also dump at k · `dump_interval` for k = 1, 2, … up to `duration` (the last clamped to `duration`; a "
              "time also in `dump_times` dumps once). Written to the resolved scene only when given.")
            .bind(&RunSpec::dumpInterval),
        other("run", "checkpoint_interval", "float", "s", "absent = none", "(0, inf)",
              "Write a checkpoint every this much simulated time (`docs/checkpoints.md`); `grainreel run --resume` "
              "continues from the newest. Written to the resolved scene only when given.")
            .bind(&RunSpec::checkpointInterval),
        real(
            "run", "stall_rate", &RunSpec::stallRate, positive, "",
            R"~(The run stops as stalled (inelastic collapse, or a particle wedged under gravity) when, over a window of max(10⁵, 20 N) events, the events per particle per characteristic time d/v exceed this; d is the largest diameter and v the larger of `relax.mean_speed` and √(\|g\| d). A dense flow makes O(10²), a collapse grows without bound.)~"),
        real("engine", "cell_size", &EngineSpec::cellSize, nonNegative, "m",
             "Side of the neighbour-grid cells; `0` = automatic: the largest diameter, or, where the start is dilute "
             "(about one particle per 4 d² or less, area fraction under 0.2), cells of about one particle each, which "
             "saves most cell crossings (6× the collisions per second at area fraction 0.01); should the particles "
             "gather later (a pile settles, clusters form) so that a particle shares its cell with about three others, "
             "the cells go back to the largest diameter for the rest of the run.")
            .allowing("0, or ≥ the largest diameter"),
        real("engine", "resort_interval", &EngineSpec::resortInterval, nonNegative, "",
             "Collisions per particle between renumberings of the particles (in cell order, so that "
             "neighbours are neighbours in memory); `0` = never."),
        text("render", "backend", &SceneSpec::glBackend,
             "OpenGL backend of the pictures, all off-screen: `osmesa` is Mesa's software renderer, `egl` a "
             "surfaceless EGL context (llvmpipe or a GPU), `auto` tries OSMesa, then EGL.")
            .choosing(kBackendNames),
        text(
            "movie", "name", &MovieSpec::name,
            R"~(Output name: `NAME.mp4` (and `NAME_frames/`). Two unnamed movies would both be `"movie"`, which is an error: name them.)~")
            .allowing(kOutputNameAllowed),
        note("movie", "*picture style*", "`colour` … `msaa`, see [Picture-style keys](#picture-style-keys)."),
        real("movie", "frame_interval", &MovieSpec::frameInterval, positive, "s", "Simulated time between two frames."),
        other("movie", "start", "float", "s", "", "[0, `run.duration`]", "Time of the first frame.")
            .bind(&MovieSpec::start),
        other("movie", "end", "float", "s", "absent = `run.duration`", "[`start`, `run.duration`]",
              "Time of the last frame.")
            .bind(&MovieSpec::end),
        integer("movie", "fps", &MovieSpec::fps, {1, 240}, "frames/s", "Playback rate of the movie."),
        integer("movie", "width", &MovieSpec::width, {16, 7680}, "pixels", "Frame width."),
        integer("movie", "height", &MovieSpec::height, {16, 7680}, "pixels", "Frame height."),
        integer("movie", "crf", &MovieSpec::crf, {0, 51}, "",
                "x264 constant rate factor: 0 lossless, larger is smaller and worse."),
        text("movie", "preset", &MovieSpec::preset,
             "x264 preset: slower presets give smaller files for the same quality.")
            .choosing(kPresetNames),
        boolean("movie", "png_frames", &MovieSpec::pngFrames, "Also write every frame as `NAME_frames/NNNNNN.png`."),
        integer("movie", "png_compression", &MovieSpec::pngCompression, {0, 9}, "",
                "zlib level of the PNG frames (0 none, 9 smallest and slowest)."),
        boolean("movie", "key", &MovieSpec::key,
                "Draw the [key](#keys) right of the picture: a colour bar, the swatches of `spin` or the scale arrow "
                "of `dv`, with the quantity and its unit. It widens the picture (a movie by an even number of pixels, "
                "about a third of the default width)."),
        text("snapshots", "name", &SnapshotsSpec::name, "Output name: `NAME.png`.").allowing(kOutputNameAllowed),
        note("snapshots", "*picture style*", "`colour` … `msaa`, see [Picture-style keys](#picture-style-keys)."),
        other("snapshots", "times", "array of floats", "s", "*required*",
              "at least one; each in [0, `run.duration`], no duplicates", "Times of the panels; stored sorted.")
            .bind(&SnapshotsSpec::times),
        integer("snapshots", "panel_width", &SnapshotsSpec::panelWidth, {16, 4096}, "pixels",
                "Width of one panel; the image is `panel_width` × number of times wide, plus what the first panel's "
                "particle numbers need where they would otherwise be cut off at the left edge."),
        integer("snapshots", "height", &SnapshotsSpec::height, {16, 7680}, "pixels", "Image height."),
        integer("snapshots", "png_compression", &SnapshotsSpec::pngCompression, {0, 9}, "",
                "zlib level of the PNG (0 none, 9 smallest and slowest)."),
        boolean("snapshots", "key", &SnapshotsSpec::key, "Draw the [key](#keys) right of the last panel."),
        choice("picture", "colour", kColourNames, &PictureStyle::colour,
               "What colours the particles; see [Colour modes](#colour-modes)."),
        real("picture", "collision_window", &PictureStyle::collisionWindow, positive, "s",
             "Colour `collisions`: the window over which each particle's collisions are counted (paper: 1 ms)."),
        real("picture", "max_collisions", &PictureStyle::maxCollisions, positive, "",
             "Colour `collisions`: the count drawn white (paper: 10 in Fig. 1a, 20 in Fig. 1b)."),
        real("picture", "dv_interval", &PictureStyle::dvInterval, positive, "s",
             "Colour `dv`: δt, the interval of the velocity change (paper: 1 ms)."),
        real(
            "picture", "dv_scale", &PictureStyle::dvScale, nonNegative, "m per m/s",
            R"~(Colour `dv`: length of the drawn arrow per m/s of Δv; `0` = automatic: the 90th percentile of the non-zero \|Δv\| is drawn 1.5 diameters long, taken over every panel of a strip (once its last panel is drawn), and for a movie at the first frame that has any Δv, then kept. The key shows an arrow of a round Δv in m/s.)~"),
        real("picture", "max_speed", &PictureStyle::maxSpeed, nonNegative, "m/s",
             "Colour `speed`: the speed at the top of the colour map; `0` = automatic, see `scale`."),
        real("picture", "max_omega", &PictureStyle::maxOmega, nonNegative, "rad/s",
             R"~(Colour `omega`: the \|ω\| at the ends of the colour map; `0` = automatic, see `scale`.)~"),
        other(
            "picture", "scale", "array of floats or string", "the mode's", "`[]`",
            R"~(`[]`, `[min, max]` (finite, min < max), or `"run"`)~",
            R"~(The colour scale of the whole picture, the same in every frame and panel: `[min, max]` in the mode's unit (collisions per window, m/s, rad/s); `[]` = `max_collisions`, `max_speed`, `max_omega` where set, else automatic: over the strip as `"run"`, for a movie \|v\| up to \|g\| × `end` (free fall from rest by the last frame) and \|ω\| up to that over d_max; `"run"` = from 0 to the largest value over every panel or frame, for `omega` from −max \|ω\| to +max \|ω\|, over the discs drawn. A strip measures it once its last panel is drawn (a strip is written only then). A movie is encoded while the run goes on, so it is measured in a first pass: the physics runs once from t = 0 without pictures, measuring at the frame times, then again drawing the frames on that range (the engine is deterministic and pictures only read it, so both passes reach the same states). That costs the run's physics twice, and the engine's memory twice during the first pass; a checkpoint keeps the range, so a resumed run does not measure again. `summary.json` gives each movie's range (`"movies"`, `"colour_scale"`).)~"),
        other("picture", "particles", "array of integers", "", "",
              "each in [1, `particles.count`] (when the count is given), no duplicates",
              "Draw only these particles and their trajectories; numbers count from 1, in lattice order or the start "
              "file's row order. `[]` = every particle, no trajectories.")
            .bind(&PictureStyle::particles),
        other("picture", "mark_particles", "array of integers", "", "",
              "each in [1, `particles.count`] (when the count is given)",
              "Mark the height of each of these particles with a short bar left of the panel, as the paper marks #371 "
              "in Fig. 1(b).")
            .bind(&PictureStyle::markParticles),
        boolean(
            "picture", "shade_cracks", &PictureStyle::shadeCracks,
            R"~(Shade the crack bands of the crack measures at the panel's time (with the thresholds of the scene's first `kind = "crack_diagram"`, or their defaults), from each band's lower to its upper edge: diffuse bands in sky blue, open ones in orange.)~"),
        boolean("picture", "walls", &PictureStyle::walls, "Draw the container's walls."),
        boolean("picture", "time_label", &PictureStyle::timeLabel, "Print the time, `t = … s`."),
        other("picture", "view", "array of floats", "m", "",
              "`[]`, or exactly 4 finite floats `[xmin, zmin, xmax, zmax]` with xmin < xmax and zmin < zmax",
              "The part of the x–z plane shown; `[]` = automatic, see below.")
            .bind(&PictureStyle::view),
        other("picture", "msaa", "integer", "", "", "`0`, `4`",
              "`0`: analytic anti-aliasing of the discs only; `4`: also 4× multisampling.")
            .bind(&PictureStyle::msaa),
        text(
            "figure", "name", &FigureSpec::name,
            R"~(Output name: `NAME.png`, `NAME.svg`, `NAME.pdf`, `NAME.csv`. Two unnamed figures would both be `"figure"`, which is an error: name them.)~")
            .allowing(kOutputNameAllowed),
        other("figure", "kind", "string", "", "*required*", R"~(`"particle_series"`, `"profile"`, `"crack_diagram"`)~",
              "What is plotted; see below."),
        text(
            "figure", "title", &FigureSpec::title,
            R"~(Printed above the plot; `""` = no title. `_{…}` and `^{…}` write sub- and superscripts (`"V_{z} of #371"`); `_` and `^` without braces are themselves.)~")
            .allowing("any string"),
        integer(
            "figure", "width", &FigureSpec::width, {kMinFigureWidth, 7680}, "pixels",
            R"~(Width of the PNG; with `size_in` (the default), set from it. Given without `size_in`, the figure is sized in pixels: `width` × `height`, text and lines in pixels as on a screen (tick labels 16 px at 640 wide). The plot needs room for its y tick labels beside the axes; 160 px leave room for labels of a dozen characters.)~")
            .defaulting(R"~(`1020` (`640` when sized in pixels))~"),
        integer(
            "figure", "height", &FigureSpec::height, {kMinFigureHeight, 7680}, "pixels",
            R"~(Height of the PNG; with `size_in`, set from it; given without it, as `width`. The plot needs an axes box at least two label heights high below a title and above the x labels: 191 px at the largest automatic font (widths ≥ 920).)~")
            .defaulting(R"~(`780` (`480` when sized in pixels))~"),
        boolean("figure", "log_y", &FigureSpec::logY,
                "Logarithmic y axis: a log-lin plot (the paper's Figs. 4 and 6)."),
        other(
            "figure", "size_in", "array of floats", "in", R"~(`[3.4, 2.6]` (`[]` where `width` or `height` is given))~",
            R"~(`[]`, or `[width, height]`, each in [0.5, 40], giving at most 7680 pixels a side at `dpi`)~",
            R"~(The figure's printed size, by default one column (1020 × 780 pixels at 300 dpi); it sets `width` and `height` to `size_in` × `dpi`, text to 8 pt and lines to their widths at 96 dpi. `[]` = sized in pixels, `width` × `height`.)~")
            .bind(&FigureSpec::sizeIn),
        integer(
            "figure", "dpi", &FigureSpec::dpi, {72, 1200}, "pixels/in",
            R"~(The figure's resolution, in every output: the PNG's (its `pHYs` chunk), and the size in inches of `NAME.svg` and `NAME.pdf` (`width` / `dpi`). Sized in pixels, 96 is CSS's pixel: the SVG and PDF are as large as the PNG on a screen.)~")
            .defaulting(R"~(`300` (`96` when sized in pixels))~"),
        other("figure.particle_series", "particles", "array of integers", "", "*required*",
              "at least one; each in [1, `particles.count`] (when the count is given), no duplicates",
              "Particle numbers, counted from 1 in lattice order or the start file's row order.")
            .bind(&FigureSpec::particles),
        other(
            "figure.particle_series", "quantities", "array of strings", "", "*required*",
            R"~(at least one of `"x"`, `"z"`, `"vx"`, `"vz"`, `"omega"`, `"omega_r"`, `"collisions"`, no duplicates)~",
            "What is plotted of each particle; see below."),
        real("figure.particle_series", "sample_interval", &FigureSpec::sampleInterval, positive, "s",
             "Time between two points of a curve."),
        real("figure.particle_series", "collision_window", &FigureSpec::collisionWindow, positive, "s",
             "Quantity `collisions`: the window over which the collisions are counted (paper: 1 ms)."),
        boolean("figure.particle_series", "free_fall_line", &FigureSpec::freeFallLine,
                "Also draw the free-fall velocity −g t (g = −`gravity.g[1]`), as in Fig. 2."),
        choice("figure.profile", "quantity", kProfileQuantityNames, &FigureSpec::profile,
               "What is plotted; see below."),
        other("figure.profile", "times", "array of floats", "s", "*required*",
              "at least one; each in [0, `run.duration`], no duplicates", "Times of the curves; stored sorted.")
            .bind(&FigureSpec::times),
        real("figure.profile", "bin_height", &FigureSpec::binHeight, nonNegative, "m",
             "dz, the height of a layer; `0` = the paper's: 2 mm for `kinetic_energy`, √3 d for the pressures."),
        real("figure.profile", "integration_time", &FigureSpec::integrationTime, positive, "s",
             "dt: `pressure` and `wall_pressure` sum over [t − dt, t] (paper: 5 ms)."),
        boolean("figure.profile", "bottom_marker", &FigureSpec::bottomMarker,
                "Mark the height of the pile's bottom at each time (a vertical line, as in Fig. 5)."),
        real("figure.crack_diagram", "open_gap", &FigureSpec::openGap, openInterval(0.0, 3.0), "d",
             "A bottleneck of at least this is an open crack."),
        real("figure.crack_diagram", "diffuse_phi", &FigureSpec::diffusePhi, openInterval(0.0, 0.7), "",
             "A band with φ below this between dense parts (φ ≥ 0.7) is a diffuse crack."),
        real("figure.crack_diagram", "min_part_rows", &FigureSpec::minPartRows, positive, "rows",
             "M, the smallest part a bottleneck separates, in rows of the box: M = round(`min_part_rows` · L / d), at "
             "least 1 (60 particles for L = 20.2 d), so the fluidised top layers and particles raining out of the "
             "bottom make no bottleneck."),
        text("trajectory", "name", &TrajectorySpec::name,
             "Output name: `NAME.extxyz`, `NAME.gsd`, or `NAME.pvd` with `NAME_NNNNNN.vtp`.")
            .allowing(kOutputNameAllowed),
        choice("trajectory", "format", kTrajectoryFormatNames, &TrajectorySpec::format,
               "`extxyz`: extended XYZ, all frames in one text file (OVITO, ASE). `gsd`: HOOMD-blue's GSD, file layer "
               "2.0, HOOMD schema 1.4 (OVITO, HOOMD, freud, the `gsd` package). `vtp`: VTK XML PolyData, one file a "
               "frame, and the `.pvd` collection with each frame's time, which ParaView opens as a time series."),
        real("trajectory", "interval", &TrajectorySpec::interval, positive, "s",
             "A frame at t = 0, `interval`, 2 `interval`, … up to `run.duration` (k × `interval`, not a running sum).")
            .note("not with `times`")
            .writtenByCode(),
        other("trajectory", "times", "array of floats", "s", "absent",
              "non-empty, distinct, each in [0, `run.duration`]; not with `interval`",
              "A frame at each of these times instead."),
        other(
            "trajectory", "fields", "array of strings", "",
            R"~(`["position", "velocity", "omega", "diameter", "id"]`)~",
            R"~(distinct, from `"position"`, `"velocity"`, `"omega"`, `"diameter"`, `"id"`, `"collisions"`; `"collisions"` only in a scene with a `[[movie]]` or `[[snapshots]]` of colour `collisions`)~",
            "The columns written (in this order, whatever the order given). `collisions` is the count of the first "
            "such picture: collisions with particles and walls in its last `collision_window` (nothing is counted for "
            "a trajectory alone). Positions are always written in `extxyz` and `vtp`, whose readers need them; `gsd` "
            "writes `particles/position` always too."),
        other("trajectory", "particles", "array of integers", "", "",
              "distinct particle numbers, each in [1, `particles.count`]; `[]` = every particle",
              "Only these particles, in ascending number.")
            .bind(&TrajectorySpec::particles),
    };
    return {std::make_move_iterator(rows.begin()), std::make_move_iterator(rows.end())};
}

/// The docs' unit: "–" for none, superscripts for powers.
std::string docUnit(const std::string& unit) {
    if (unit.empty()) return "–";
    std::string text = unit;
    for (auto [ascii, superscript] : {std::pair{"^2", "²"}, std::pair{"^3", "³"}})
        for (std::size_t at = text.find(ascii); at != std::string::npos; at = text.find(ascii))
            text.replace(at, 2, superscript);
    return text;
}

std::string markerName(const std::string& table) { return table.empty() ? "top" : table; }
std::string tableOfMarker(const std::string& name) { return name == "top" ? "" : name; }

constexpr std::string_view kBegin = "<!-- schema:begin ";
constexpr std::string_view kEnd = "<!-- schema:end -->";

}  // namespace

std::string SchemaKey::typeName() const {
    switch (type) {
    case KeyType::Integer: return "integer";
    case KeyType::Float: return "float";
    case KeyType::Boolean: return "boolean";
    case KeyType::String: return "string";
    case KeyType::Other: return typeText;
    }
    return typeText;
}

const std::vector<SchemaKey>& schemaKeys() {
    static const std::vector<SchemaKey> rows = makeRows();
    return rows;
}

const SchemaKey& schemaKey(std::string_view path) {
    static const std::map<std::string, const SchemaKey*, std::less<>> byPath = [] {
        std::map<std::string, const SchemaKey*, std::less<>> map;
        for (const SchemaKey& row : schemaKeys())
            if (!row.isNote()) map.emplace(row.path(), &row);
        return map;
    }();
    const auto it = byPath.find(path);
    if (it == byPath.end()) throw std::logic_error("schemaKey: no row for key " + std::string(path));
    return *it->second;
}

std::vector<const SchemaKey*> schemaTable(std::string_view table) {
    std::vector<const SchemaKey*> rows;
    for (const SchemaKey& row : schemaKeys())
        if (row.table == table) rows.push_back(&row);
    return rows;
}

std::vector<std::string> schemaTableNames() {
    std::vector<std::string> names;
    for (const SchemaKey& row : schemaKeys())
        if (names.empty() || names.back() != markerName(row.table)) names.push_back(markerName(row.table));
    return names;
}

std::string schemaText() {
    std::string text;
    for (const SchemaKey& row : schemaKeys()) {
        if (row.isNote()) continue;
        for (const std::string& cell : {row.path(), row.typeName(), docUnit(row.unit), row.defaultText, row.allowed})
            text += cell + '\t';
        text += row.meaning + '\n';
    }
    return text;
}

std::string schemaMarkdownTable(std::string_view table) {
    std::string text = "| key | type | unit | default | allowed | meaning |\n| --- | --- | --- | --- | --- | --- |\n";
    for (const SchemaKey* row : schemaTable(table)) {
        if (row->isNote()) {
            text += "| " + row->key + " | | | | | " + row->meaning + " |\n";
            continue;
        }
        text += "| `" + row->key + "` | " + row->typeName() + " | " + docUnit(row->unit) + " | " + row->defaultText +
                " | " + row->allowed + " | " + row->meaning + " |\n";
    }
    return text;
}

std::string schemaMarkdown() {
    std::string text;
    for (const std::string& name : schemaTableNames()) {
        if (!text.empty()) text += '\n';
        text +=
            std::string(kBegin) + name + " -->\n" + schemaMarkdownTable(tableOfMarker(name)) + std::string(kEnd) + '\n';
    }
    return text;
}

std::string withSchemaTables(std::string_view doc) {
    const std::vector<std::string> names = schemaTableNames();
    std::vector<std::string> seen;
    std::string out;
    std::size_t at = 0;
    auto lineOf = [&](std::size_t offset) {
        return std::to_string(1 + std::count(doc.begin(), doc.begin() + static_cast<std::ptrdiff_t>(offset), '\n'));
    };
    while (true) {
        const std::size_t begin = doc.find(kBegin, at);
        if (begin == std::string_view::npos) break;
        const std::size_t nameEnd = doc.find(" -->", begin);
        const std::size_t lineEnd = doc.find('\n', begin);
        if (nameEnd == std::string_view::npos || lineEnd == std::string_view::npos || nameEnd > lineEnd)
            throw std::runtime_error("line " + lineOf(begin) + ": expected <!-- schema:begin TABLE -->");
        const std::string name(doc.substr(begin + kBegin.size(), nameEnd - begin - kBegin.size()));
        if (std::find(names.begin(), names.end(), name) == names.end())
            throw std::runtime_error("line " + lineOf(begin) + ": no schema table \"" + name + "\"");
        const std::size_t end = doc.find(kEnd, lineEnd);
        const std::size_t nextBegin = doc.find(kBegin, lineEnd);
        if (end == std::string_view::npos || (nextBegin != std::string_view::npos && nextBegin < end))
            throw std::runtime_error("line " + lineOf(begin) + ": schema table \"" + name + "\" has no " +
                                     std::string(kEnd));
        out += doc.substr(at, lineEnd + 1 - at);
        out += schemaMarkdownTable(tableOfMarker(name));
        seen.push_back(name);
        at = end;
    }
    out += doc.substr(at);
    std::string missing;
    for (const std::string& name : names)
        if (std::find(seen.begin(), seen.end(), name) == seen.end()) missing += (missing.empty() ? "" : ", ") + name;
    if (!missing.empty()) throw std::runtime_error("no schema markers for the tables " + missing);
    return out;
}

}  // namespace grainreel::scene
