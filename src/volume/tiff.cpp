// TIFF stacks: multi-page files and folders of numbered slices. Pixels are read through ITK;
// libtiff checks the page sizes first and reads the ImageJ description, which is where ImageJ
// and Fiji keep the voxel size and unit.
#include <itkImageFileReader.h>
#include <itkImageSeriesReader.h>
#include <itkTIFFImageIO.h>
#include <tiffio.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstring>
#include <memory>
#include <sstream>

#include "boodle/core/units.hpp"
#include "detail.hpp"
#include "header_check.hpp"
#include "itk_bridge.hpp"

namespace boodle::volume::detail {
namespace {

struct TiffCloser {
  void operator()(TIFF* t) const {
    if (t != nullptr) TIFFClose(t);
  }
};
using TiffHandle = std::unique_ptr<TIFF, TiffCloser>;

// libtiff prints to stderr by default; keep quiet, the caller reports errors.
void silence_libtiff() {
  TIFFSetWarningHandler(nullptr);
  TIFFSetErrorHandler(nullptr);
}

double unit_to_um(std::string unit) {
  std::transform(unit.begin(), unit.end(), unit.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  if (unit == "micron" || unit == "um" || unit == "\xc2\xb5m" || unit == "\\u00b5m" ||
      unit == "microns")
    return 1.0;
  if (unit == "nm") return 1e-3;
  if (unit == "mm") return 1e3;
  if (unit == "cm") return 1e4;
  return 0.0;  // unknown ("pixel", "inch"...): no physical size
}

// Natural order: "s2.tif" before "s10.tif".
bool natural_less(const std::string& a, const std::string& b) {
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (std::isdigit(static_cast<unsigned char>(a[i])) &&
        std::isdigit(static_cast<unsigned char>(b[j]))) {
      std::size_t ie = i, je = j;
      while (ie < a.size() && std::isdigit(static_cast<unsigned char>(a[ie]))) ++ie;
      while (je < b.size() && std::isdigit(static_cast<unsigned char>(b[je]))) ++je;
      const auto na = std::stoull(a.substr(i, std::min<std::size_t>(ie - i, 18)));
      const auto nb = std::stoull(b.substr(j, std::min<std::size_t>(je - j, 18)));
      if (na != nb) return na < nb;
      i = ie;
      j = je;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i;
      ++j;
    }
  }
  return a.size() - i < b.size() - j;
}

}  // namespace

/// Pages of a multi-page TIFF: ITK's reader counts them in a uint16.
constexpr std::int64_t kMaxTiffPages = 65535;

Expected<TiffInfo> inspect_tiff(const fs::path& file) {
  silence_libtiff();
  TiffHandle tif(TIFFOpen(file.c_str(), "r"));
  if (!tif) {
    return make_error(ErrorCode::kFormat, file.string(), "not a readable TIFF file",
                      "a TIFF file");
  }
  TiffInfo info;
  std::uint32_t w = 0, h = 0;
  TIFFGetField(tif.get(), TIFFTAG_IMAGEWIDTH, &w);
  TIFFGetField(tif.get(), TIFFTAG_IMAGELENGTH, &h);
  info.width = w;
  info.height = h;
  if (w == 0 || h == 0 || w > kMaxAxisVoxels || h > kMaxAxisVoxels) {
    return make_error(ErrorCode::kFormat, file.string(),
                      "TIFF ImageWidth x ImageLength is " + std::to_string(w) + "x" +
                          std::to_string(h),
                      "1 to " + std::to_string(kMaxAxisVoxels) + " pixels along each side");
  }
  std::uint16_t spp = 1;
  TIFFGetFieldDefaulted(tif.get(), TIFFTAG_SAMPLESPERPIXEL, &spp);
  if (spp != 1) {
    return make_error(ErrorCode::kUnsupported, file.string(),
                      "pixels have " + std::to_string(spp) + " samples (colour)",
                      "one grey value per pixel");
  }
  std::uint16_t bits = 1;
  TIFFGetFieldDefaulted(tif.get(), TIFFTAG_BITSPERSAMPLE, &bits);
  if (bits != 8 && bits != 16 && bits != 32 && bits != 64) {
    return make_error(ErrorCode::kUnsupported, file.string(),
                      "TIFF BitsPerSample is " + std::to_string(bits),
                      "8, 16, 32 or 64 bits per sample");
  }
  info.bytes_per_sample = bits / 8;
  float xres = 0.0f, yres = 0.0f;
  const bool has_x = TIFFGetField(tif.get(), TIFFTAG_XRESOLUTION, &xres) == 1;
  const bool has_y = TIFFGetField(tif.get(), TIFFTAG_YRESOLUTION, &yres) == 1;
  char* desc = nullptr;
  std::string description;
  if (TIFFGetField(tif.get(), TIFFTAG_IMAGEDESCRIPTION, &desc) == 1 && desc != nullptr) {
    description = desc;
  }
  // Every page is read into one buffer sized from page 0 and the page count, so each must be a
  // slice like page 0. ITK's reader also counts pages by NewSubfileType: it sizes the stack by
  // the pages whose type is 0 when there are any, skips reduced-resolution and mask pages, and
  // writes every other page at its directory index; a thumbnail page before the slices, or
  // pages of type 0 mixed with others, overflow its buffer (a fuzz finding). So either every
  // page has type 0 or none has, and no page is a thumbnail or a mask.
  std::uint16_t photometric = 0, sample_format = 1;
  TIFFGetFieldDefaulted(tif.get(), TIFFTAG_SAMPLEFORMAT, &sample_format);
  TIFFGetField(tif.get(), TIFFTAG_PHOTOMETRIC, &photometric);
  std::int64_t page = 0, type_zero = 0;
  const auto refuse_page = [&](std::int64_t k, const std::string& what,
                               const std::string& expected) {
    return make_error(ErrorCode::kFormat, file.string(), "page " + std::to_string(k) + " " + what,
                      expected);
  };
  do {
    std::uint32_t pw = 0, ph = 0;
    TIFFGetField(tif.get(), TIFFTAG_IMAGEWIDTH, &pw);
    TIFFGetField(tif.get(), TIFFTAG_IMAGELENGTH, &ph);
    if (pw != w || ph != h) {
      return refuse_page(page,
                         "is " + std::to_string(pw) + "x" + std::to_string(ph) + " but page 0 is " +
                             std::to_string(w) + "x" + std::to_string(h),
                         "all pages of one size");
    }
    std::uint16_t p_spp = 1, p_bits = 1, p_format = 1, p_photometric = 0;
    TIFFGetFieldDefaulted(tif.get(), TIFFTAG_SAMPLESPERPIXEL, &p_spp);
    TIFFGetFieldDefaulted(tif.get(), TIFFTAG_BITSPERSAMPLE, &p_bits);
    TIFFGetFieldDefaulted(tif.get(), TIFFTAG_SAMPLEFORMAT, &p_format);
    TIFFGetField(tif.get(), TIFFTAG_PHOTOMETRIC, &p_photometric);
    if (p_spp != spp || p_bits != bits || p_format != sample_format ||
        p_photometric != photometric) {
      return refuse_page(page,
                         "has " + std::to_string(p_spp) + " sample(s) of " + std::to_string(p_bits) +
                             " bits (format " + std::to_string(p_format) + ", photometric " +
                             std::to_string(p_photometric) + ") but page 0 has " +
                             std::to_string(spp) + " of " + std::to_string(bits) + " (format " +
                             std::to_string(sample_format) + ", photometric " +
                             std::to_string(photometric) + ")",
                         "every page with page 0's pixel type");
    }
    std::uint32_t subfile = 0;
    if (TIFFGetField(tif.get(), TIFFTAG_SUBFILETYPE, &subfile) == 1) {
      if ((subfile & (FILETYPE_REDUCEDIMAGE | FILETYPE_MASK)) != 0) {
        char hex[16];
        std::snprintf(hex, sizeof hex, "0x%X", static_cast<unsigned>(subfile));
        return refuse_page(page,
                           std::string("is a reduced-resolution image or a mask (NewSubfileType ") +
                               hex + ")",
                           "every page a full-resolution slice");
      }
      type_zero += subfile == 0 ? 1 : 0;
    }
    if (++page > kMaxTiffPages) {
      return make_error(ErrorCode::kFormat, file.string(),
                        "the TIFF has more than " + std::to_string(kMaxTiffPages) + " pages",
                        "at most " + std::to_string(kMaxTiffPages) +
                            " pages (ITK's TIFF reader counts them in 16 bits; use a folder of "
                            "numbered slices for more)");
    }
  } while (TIFFReadDirectory(tif.get()) == 1);
  if (type_zero != 0 && type_zero != page) {
    return make_error(ErrorCode::kFormat, file.string(),
                      std::to_string(type_zero) + " of " + std::to_string(page) +
                          " pages have NewSubfileType 0 and the others another type or none",
                      "one NewSubfileType for every page");
  }
  info.pages = page;
  // ImageJ: "ImageJ=1.x\nimages=30\nslices=30\nunit=micron\nspacing=2.0\n...", and
  // XResolution = pixels per unit.
  if (description.rfind("ImageJ=", 0) == 0) {
    std::istringstream lines(description);
    std::string line, unit;
    double z = 0.0;
    while (std::getline(lines, line)) {
      if (line.rfind("unit=", 0) == 0) unit = line.substr(5);
      if (line.rfind("spacing=", 0) == 0) z = std::atof(line.c_str() + 8);
    }
    const double scale = unit_to_um(unit);
    if (scale > 0.0 && has_x && has_y && xres > 0.0f && yres > 0.0f) {
      info.spacing_um = {scale / xres, scale / yres, z > 0.0 ? z * scale : scale / xres};
      info.has_imagej_spacing = true;
    }
  }
  return info;
}

std::vector<fs::path> numbered_tiff_slices(const fs::path& folder) {
  std::vector<fs::path> out;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    if (!entry.is_regular_file()) continue;
    std::string ext = entry.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return std::tolower(c); });
    if (ext == ".tif" || ext == ".tiff") out.push_back(entry.path());
  }
  std::sort(out.begin(), out.end(), [](const fs::path& a, const fs::path& b) {
    return natural_less(a.filename().string(), b.filename().string());
  });
  return out;
}

namespace {
/// The pixels that an ITK reader (of one file or of a series, file names set) reads through
/// the TIFF image IO; a failure is kFormat at `where`, "`what`<ITK's message>".
template <class Reader>
Expected<Volume> read_pixels(Reader& reader, const std::string& where, const std::string& what,
                             const char* expected) {
  auto io = itk::TIFFImageIO::New();
  reader.SetImageIO(io);
  try {
    reader.Update();
  } catch (const std::exception& e) {
    return make_error(ErrorCode::kFormat, where, what + itk_message(e), expected);
  }
  return itk_bridge::from_itk(reader.GetOutput(), pixel_type_of(io->GetComponentType()));
}
}  // namespace

Expected<Volume> read_tiff(const std::vector<fs::path>& files, const ReadOptions& options,
                           Progress* progress) {
  const std::string where = files.size() == 1 ? files.front().string()
                                              : files.front().parent_path().string();
  auto first = inspect_tiff(files.front());
  if (!first) return first.error();
  HeaderFacts facts;
  facts.size = {static_cast<std::uint64_t>(first->width),
                static_cast<std::uint64_t>(first->height),
                static_cast<std::uint64_t>(files.size() == 1 ? first->pages : files.size())};
  facts.bytes_per_component = first->bytes_per_sample;
  if (auto r = check_memory_budget(facts, where, options); !r) return r.error();
  Volume v;
  if (files.size() == 1) {
    if (first->pages < 2) {
      return make_error(ErrorCode::kUnsupported, where,
                        "this TIFF has a single page (a 2D image, " +
                            std::to_string(first->width) + "x" + std::to_string(first->height) +
                            ")",
                        "a multi-page TIFF stack or a folder of numbered slices");
    }
    auto reader = itk::ImageFileReader<itk_bridge::FloatImage>::New();
    reader->SetFileName(files.front().string());
    auto pixels =
        read_pixels(*reader, where, "cannot read the TIFF stack: ", "a readable multi-page TIFF");
    if (!pixels) return pixels.error();
    v = std::move(*pixels);
  } else {
    for (std::size_t s = 1; s < files.size(); ++s) {
      auto info = inspect_tiff(files[s]);
      if (!info) return info.error();
      if (info->width != first->width || info->height != first->height || info->pages != 1) {
        return make_error(ErrorCode::kFormat, files[s].string(),
                          "slice is " + std::to_string(info->width) + "x" +
                              std::to_string(info->height) + " with " +
                              std::to_string(info->pages) + " page(s), but " +
                              files.front().filename().string() + " is " +
                              std::to_string(first->width) + "x" + std::to_string(first->height),
                          "single-page slices of one size");
      }
    }
    auto reader = itk::ImageSeriesReader<itk_bridge::FloatImage>::New();
    std::vector<std::string> names;
    for (const auto& f : files) names.push_back(f.string());
    reader->SetFileNames(names);
    auto pixels = read_pixels(*reader, where,
                              "cannot read the TIFF slices: ", "readable TIFF slices of one size");
    if (!pixels) return pixels.error();
    v = std::move(*pixels);
  }
  // TIFF has no origin or direction: the volume sits at the origin, axis-aligned.
  v.geometry.origin_um.setZero();
  v.geometry.direction.setIdentity();
  v.geometry.spacing_um = first->has_imagej_spacing ? first->spacing_um : Eigen::Vector3d::Ones();
  if (!first->has_imagej_spacing && !options.spacing_um && progress != nullptr) {
    progress->note("warning: " + where +
                   ": the TIFF stores no voxel size; assuming 1 µm (pass --spacing to set it)");
  }
  if (progress) progress->update(1.0);
  return v;
}

Expected<void> write_tiff(const Volume& v, const fs::path& path, PixelType type) {
  silence_libtiff();
  TiffHandle tif(TIFFOpen(path.c_str(), "w"));
  if (!tif) return make_error(ErrorCode::kIo, path.string(), "cannot create the TIFF file");
  const auto& g = v.geometry;
  const bool eight = type == PixelType::kUInt8;
  const bool as_float = type == PixelType::kFloat32 || type == PixelType::kFloat64;
  const std::uint16_t bits = eight ? 8 : (as_float ? 32 : 16);
  std::ostringstream desc;
  desc << "ImageJ=1.54f\nimages=" << g.size[2] << "\nslices=" << g.size[2]
       << "\nunit=micron\nspacing=" << g.spacing_um[2] << "\nloop=false\n";
  const std::string description = desc.str();
  std::vector<unsigned char> row(static_cast<std::size_t>(g.size[0]) * (bits / 8));
  for (std::int64_t k = 0; k < g.size[2]; ++k) {
    TIFFSetField(tif.get(), TIFFTAG_IMAGEWIDTH, static_cast<std::uint32_t>(g.size[0]));
    TIFFSetField(tif.get(), TIFFTAG_IMAGELENGTH, static_cast<std::uint32_t>(g.size[1]));
    TIFFSetField(tif.get(), TIFFTAG_BITSPERSAMPLE, bits);
    TIFFSetField(tif.get(), TIFFTAG_SAMPLESPERPIXEL, 1);
    TIFFSetField(tif.get(), TIFFTAG_SAMPLEFORMAT,
                 as_float ? SAMPLEFORMAT_IEEEFP : SAMPLEFORMAT_UINT);
    TIFFSetField(tif.get(), TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_MINISBLACK);
    TIFFSetField(tif.get(), TIFFTAG_PLANARCONFIG, PLANARCONFIG_CONTIG);
    TIFFSetField(tif.get(), TIFFTAG_COMPRESSION, COMPRESSION_NONE);
    TIFFSetField(tif.get(), TIFFTAG_ROWSPERSTRIP, static_cast<std::uint32_t>(g.size[1]));
    TIFFSetField(tif.get(), TIFFTAG_XRESOLUTION, static_cast<float>(1.0 / g.spacing_um[0]));
    TIFFSetField(tif.get(), TIFFTAG_YRESOLUTION, static_cast<float>(1.0 / g.spacing_um[1]));
    TIFFSetField(tif.get(), TIFFTAG_RESOLUTIONUNIT, RESUNIT_NONE);
    TIFFSetField(tif.get(), TIFFTAG_SUBFILETYPE, FILETYPE_PAGE);
    TIFFSetField(tif.get(), TIFFTAG_PAGENUMBER, static_cast<std::uint16_t>(k),
                 static_cast<std::uint16_t>(g.size[2]));
    if (k == 0) TIFFSetField(tif.get(), TIFFTAG_IMAGEDESCRIPTION, description.c_str());
    for (std::int64_t j = 0; j < g.size[1]; ++j) {
      for (std::int64_t i = 0; i < g.size[0]; ++i) {
        const float x = v.at(i, j, k);
        const auto at = static_cast<std::size_t>(i);
        if (eight) {
          row[at] = static_cast<std::uint8_t>(std::clamp(std::lround(x), 0L, 255L));
        } else if (as_float) {
          std::memcpy(&row[at * 4], &x, 4);
        } else {
          const auto u = static_cast<std::uint16_t>(std::clamp(std::lround(x), 0L, 65535L));
          std::memcpy(&row[at * 2], &u, 2);
        }
      }
      if (TIFFWriteScanline(tif.get(), row.data(), static_cast<std::uint32_t>(j), 0) < 0) {
        return make_error(ErrorCode::kIo, path.string(), "TIFF write failed");
      }
    }
    if (TIFFWriteDirectory(tif.get()) != 1) {
      return make_error(ErrorCode::kIo, path.string(), "TIFF write failed");
    }
  }
  return ok();
}

}  // namespace boodle::volume::detail
