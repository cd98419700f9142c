// PNG through libpng. libpng reports errors by longjmp: every setjmp lives in a small function
// (writeBody / readHeader / readBody) whose locals are plain C data, so the jump skips no C++
// destructor; C++ objects (vectors, strings) are owned by the callers, which turn a failure
// into an exception after the jump. The error callback keeps libpng's message and jumps
// (png_longjmp) instead of printing to stderr.
//
// Writing: the image's rows are handed to libpng as pointers into Image::pixels (no copy). A
// fully opaque image is written as 8-bit RGB, libpng stripping the alpha byte while it reads
// the rows (png_set_filler); anything else as RGBA. The file is written as "<path>.tmp-<pid>-<n>",
// flushed, closed (every step checked: a full disk shows up at fwrite, fflush or fclose), and
// renamed over `path`; on any failure the temporary file is removed. (The name has the pid and
// a counter, so concurrent writers of one path never share a temporary file.)

#include "render/Png.hpp"

#include <png.h>

#include <atomic>
#include <cerrno>
#include <csetjmp>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include <unistd.h>

namespace grainreel::render {
namespace {

/// What the libpng callbacks share with the caller: plain data only (see the top).
struct PngIo {
    std::FILE* file = nullptr;
    int savedErrno = 0;  // errno of the failed fwrite/fflush, 0 if libpng itself failed
    char message[256] = {};
};

void pngError(png_structp png, png_const_charp message) {
    auto* io = static_cast<PngIo*>(png_get_error_ptr(png));
    if (io) std::snprintf(io->message, sizeof io->message, "%s", message ? message : "libpng error");
    png_longjmp(png, 1);
}

void pngWarning(png_structp, png_const_charp) {}

void pngWrite(png_structp png, png_bytep data, png_size_t length) {
    auto* io = static_cast<PngIo*>(png_get_io_ptr(png));
    if (std::fwrite(data, 1, length, io->file) != length) {
        io->savedErrno = errno ? errno : EIO;
        png_error(png, "write failed");
    }
}

void pngFlush(png_structp png) {
    auto* io = static_cast<PngIo*>(png_get_io_ptr(png));
    if (std::fflush(io->file) != 0) {
        io->savedErrno = errno ? errno : EIO;
        png_error(png, "flush failed");
    }
}

void pngRead(png_structp png, png_bytep data, png_size_t length) {
    auto* io = static_cast<PngIo*>(png_get_io_ptr(png));
    if (std::fread(data, 1, length, io->file) != length) {
        io->savedErrno = std::ferror(io->file) ? (errno ? errno : EIO) : 0;
        png_error(png, std::feof(io->file) ? "file truncated" : "read failed");
    }
}

/// Returns false after a libpng error (message in io).
bool writeBody(png_structp png, png_infop info, int width, int height, bool opaque, const PngOptions* options,
               png_bytep* rows) {
    if (setjmp(png_jmpbuf(png))) return false;
    png_set_IHDR(png, info, png_uint_32(width), png_uint_32(height), 8,
                 opaque ? PNG_COLOR_TYPE_RGB : PNG_COLOR_TYPE_RGB_ALPHA, PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    if (options->dpi > 0.0) {
        const auto perMetre = png_uint_32(std::lround(options->dpi / 0.0254));
        png_set_pHYs(png, info, perMetre, perMetre, PNG_RESOLUTION_METER);
    }
    png_set_compression_level(png, options->compressionLevel);
    png_set_filter(png, PNG_FILTER_TYPE_BASE, options->filters ? PNG_ALL_FILTERS : PNG_FILTER_NONE);
    png_write_info(png, info);
    if (opaque) png_set_filler(png, 0, PNG_FILLER_AFTER);  // rows stay RGBA in memory
    png_write_image(png, rows);
    png_write_end(png, nullptr);
    return true;
}

std::string describe(const std::string& path, const PngIo& io) {
    std::string why = io.savedErrno ? std::strerror(io.savedErrno) : io.message;
    return "PNG '" + path + "': " + why;
}

bool readHeader(png_structp png, png_infop info, png_uint_32* width, png_uint_32* height) {
    if (setjmp(png_jmpbuf(png))) return false;
    png_set_sig_bytes(png, 8);
    png_read_info(png, info);
    int bitDepth = 0, colourType = 0, interlace = 0;
    png_get_IHDR(png, info, width, height, &bitDepth, &colourType, &interlace, nullptr, nullptr);
    // To 8-bit RGBA whatever the file holds.
    if (colourType == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
    if (colourType == PNG_COLOR_TYPE_GRAY && bitDepth < 8) png_set_expand_gray_1_2_4_to_8(png);
    if (png_get_valid(png, info, PNG_INFO_tRNS)) png_set_tRNS_to_alpha(png);
    if (bitDepth == 16) png_set_strip_16(png);
    if (colourType == PNG_COLOR_TYPE_GRAY || colourType == PNG_COLOR_TYPE_GRAY_ALPHA) png_set_gray_to_rgb(png);
    if (!(colourType & PNG_COLOR_MASK_ALPHA) && !png_get_valid(png, info, PNG_INFO_tRNS))
        png_set_add_alpha(png, 0xFF, PNG_FILLER_AFTER);
    if (interlace != PNG_INTERLACE_NONE) png_set_interlace_handling(png);
    png_read_update_info(png, info);
    if (png_get_rowbytes(png, info) != png_size_t(*width) * 4) png_error(png, "unsupported pixel format");
    if (std::size_t(*width) * *height > (std::size_t(1) << 28)) png_error(png, "image too large");
    return true;
}

bool readBody(png_structp png, png_infop info, png_bytep* rows) {
    if (setjmp(png_jmpbuf(png))) return false;
    png_read_image(png, rows);
    png_read_end(png, info);
    return true;
}

}  // namespace

void writePng(const std::string& path, const Image& image, const PngOptions& options) {
    if (options.compressionLevel < 0 || options.compressionLevel > 9)
        throw std::invalid_argument("PNG '" + path + "': compression level " +
                                    std::to_string(options.compressionLevel) + " outside 0-9");
    if (image.width < 1 || image.height < 1 ||
        image.pixels.size() != std::size_t(image.width) * std::size_t(image.height) * 4)
        throw std::invalid_argument("PNG '" + path + "': image " + std::to_string(image.width) + "x" +
                                    std::to_string(image.height) + " is empty or inconsistent");
    bool opaque = true;
    for (std::size_t k = 3; k < image.pixels.size() && opaque; k += 4) opaque = image.pixels[k] == 255;

    // Row pointers into the image itself (libpng only reads them).
    std::vector<png_bytep> rows(std::size_t(image.height));
    auto* base = const_cast<png_bytep>(image.pixels.data());
    for (int y = 0; y < image.height; ++y) rows[std::size_t(y)] = base + std::size_t(y) * image.width * 4;

    static std::atomic<unsigned> counter{0};
    const std::string temporary =
        path + ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter.fetch_add(1));
    PngIo io;
    io.file = std::fopen(temporary.c_str(), "wb");
    if (!io.file) {
        const int e = errno;
        throw std::runtime_error("PNG '" + path + "': cannot create '" + temporary + "': " + std::strerror(e));
    }
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &io, pngError, pngWarning);
    png_infop info = png ? png_create_info_struct(png) : nullptr;
    bool ok = png && info;
    if (!ok) std::snprintf(io.message, sizeof io.message, "out of memory");
    if (ok) {
        png_set_write_fn(png, &io, pngWrite, pngFlush);
        ok = writeBody(png, info, image.width, image.height, opaque, &options, rows.data());
    }
    png_destroy_write_struct(png ? &png : nullptr, info ? &info : nullptr);
    if (ok && std::fflush(io.file) != 0) {
        io.savedErrno = errno;
        ok = false;
    }
    if (std::fclose(io.file) != 0 && ok) {
        io.savedErrno = errno;
        ok = false;
    }
    if (ok && std::rename(temporary.c_str(), path.c_str()) != 0) {
        io.savedErrno = errno;
        ok = false;
    }
    if (!ok) {
        std::remove(temporary.c_str());
        throw std::runtime_error(describe(path, io));
    }
}

Image readPng(const std::string& path) {
    PngIo io;
    io.file = std::fopen(path.c_str(), "rb");
    if (!io.file) {
        const int e = errno;
        throw std::runtime_error("PNG '" + path + "': " + std::strerror(e));
    }
    unsigned char signature[8] = {};
    if (std::fread(signature, 1, 8, io.file) != 8 || png_sig_cmp(signature, 0, 8) != 0) {
        std::fclose(io.file);
        throw std::runtime_error("PNG '" + path + "': not a PNG file");
    }
    png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &io, pngError, pngWarning);
    png_infop info = png ? png_create_info_struct(png) : nullptr;
    bool ok = png && info;
    if (!ok) std::snprintf(io.message, sizeof io.message, "out of memory");
    png_uint_32 width = 0, height = 0;
    Image image;
    if (ok) {
        png_set_read_fn(png, &io, pngRead);
        ok = readHeader(png, info, &width, &height);
    }
    if (ok) {
        image.width = int(width);
        image.height = int(height);
        image.pixels.resize(std::size_t(width) * height * 4);
        std::vector<png_bytep> rows(height);
        for (png_uint_32 y = 0; y < height; ++y) rows[y] = image.pixels.data() + std::size_t(y) * width * 4;
        ok = readBody(png, info, rows.data());
    }
    png_destroy_read_struct(png ? &png : nullptr, info ? &info : nullptr, nullptr);
    std::fclose(io.file);
    if (!ok) throw std::runtime_error(describe(path, io));
    return image;
}

}  // namespace grainreel::render
