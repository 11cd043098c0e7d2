#include "boodle/volume/io.hpp"

#include <itkImageFileReader.h>
#include <itkImageFileWriter.h>
#include <itkMetaImageIO.h>
#include <itkNiftiImageIO.h>
#include <itkNrrdImageIO.h>

#include <algorithm>
#include <cctype>
#include <fstream>

#include "boodle/core/units.hpp"
#include "detail.hpp"
#include "header_check.hpp"
#include "itk_bridge.hpp"
#include "itk_progress.hpp"

namespace boodle::volume {
namespace fs = std::filesystem;
using itk_bridge::FloatImage;
using itk_bridge::LabelImage;

const char* to_string(Format f) {
  switch (f) {
    case Format::kAuto: return "auto";
    case Format::kDicom: return "dicom";
    case Format::kNrrd: return "nrrd";
    case Format::kNifti: return "nifti";
    case Format::kMeta: return "meta";
    case Format::kTiff: return "tiff";
  }
  return "?";
}

Expected<Format> parse_format(const std::string& name) {
  std::string n = name;
  std::transform(n.begin(), n.end(), n.begin(), [](unsigned char c) { return std::tolower(c); });
  if (n == "auto") return Format::kAuto;
  if (n == "dicom" || n == "dcm") return Format::kDicom;
  if (n == "nrrd" || n == "nhdr") return Format::kNrrd;
  if (n == "nifti" || n == "nii") return Format::kNifti;
  if (n == "meta" || n == "mha" || n == "mhd" || n == "metaimage") return Format::kMeta;
  if (n == "tiff" || n == "tif") return Format::kTiff;
  return make_error(ErrorCode::kInvalidArgument, "--format", "unknown format '" + name + "'",
                    "one of dicom, nrrd, nifti, meta, tiff");
}

namespace detail {

std::string itk_message(const std::exception& e) {
  std::string m;
  if (const auto* ie = dynamic_cast<const itk::ExceptionObject*>(&e)) {
    m = ie->GetDescription();
  } else {
    m = e.what();
  }
  // ITK descriptions are multi-line; keep one line.
  std::replace(m.begin(), m.end(), '\n', ' ');
  while (!m.empty() && std::isspace(static_cast<unsigned char>(m.back()))) m.pop_back();
  return m;
}

PixelType pixel_type_of(itk::IOComponentEnum c) {
  using C = itk::IOComponentEnum;
  switch (c) {
    case C::UCHAR: return PixelType::kUInt8;
    case C::CHAR: return PixelType::kInt8;
    case C::USHORT: return PixelType::kUInt16;
    case C::SHORT: return PixelType::kInt16;
    case C::UINT: return PixelType::kUInt32;
    case C::INT: return PixelType::kInt32;
    case C::DOUBLE: return PixelType::kFloat64;
    default: return PixelType::kFloat32;
  }
}

Expected<void> check_geometry(const Geometry& g, const std::string& where) {
  for (int d = 0; d < 3; ++d) {
    if (!(g.spacing_um[d] > 0.0) || !std::isfinite(g.spacing_um[d])) {
      return make_error(ErrorCode::kFormat, where,
                        "voxel spacing along axis " + std::to_string(d) + " is " +
                            std::to_string(g.spacing_um[d] / kUmPerMm) + " mm",
                        "a positive spacing on every axis");
    }
  }
  if (std::abs(g.direction.determinant()) < 1e-6) {
    return make_error(ErrorCode::kFormat, where, "the direction matrix is singular",
                      "three independent axis directions");
  }
  return ok();
}


Expected<Volume> read_itk_file(itk::ImageIOBase* io, const fs::path& path, Progress* progress) {
  const std::string where = path.string();
  try {
    io->SetFileName(path.string());
    io->ReadImageInformation();
  } catch (const std::exception& e) {
    return make_error(ErrorCode::kFormat, where, "cannot read the header: " + itk_message(e),
                      std::string("a valid ") + io->GetNameOfClass() + " file");
  }
  const unsigned ndims = io->GetNumberOfDimensions();
  if (ndims < 3 || io->GetDimensions(2) <= 1) {
    std::string shape = std::to_string(io->GetDimensions(0));
    if (ndims > 1) shape += "x" + std::to_string(io->GetDimensions(1));
    return make_error(ErrorCode::kUnsupported, where, "this is a 2D image (" + shape + ")",
                      "a 3D volume with at least 2 slices");
  }
  for (unsigned d = 3; d < ndims; ++d) {
    if (io->GetDimensions(d) > 1) {
      return make_error(ErrorCode::kUnsupported, where,
                        "this is a " + std::to_string(ndims) + "D image with " +
                            std::to_string(io->GetDimensions(d)) + " volumes",
                        "a single 3D volume; split the series first");
    }
  }
  if (io->GetNumberOfComponents() != 1) {
    return make_error(ErrorCode::kUnsupported, where,
                      "pixels have " + std::to_string(io->GetNumberOfComponents()) +
                          " components (colour or vector data)",
                      "one grey value per voxel");
  }
  for (unsigned d = 0; d < 3; ++d) {
    if (!(io->GetSpacing(d) > 0.0)) {
      return make_error(ErrorCode::kFormat, where,
                        "voxel spacing along axis " + std::to_string(d) + " is " +
                            std::to_string(io->GetSpacing(d)),
                        "a positive spacing on every axis");
    }
  }
  const PixelType source = pixel_type_of(io->GetComponentType());
  auto reader = itk::ImageFileReader<FloatImage>::New();
  reader->SetImageIO(io);
  reader->SetFileName(path.string());
  itk_bridge::observe(reader, progress);
  try {
    reader->Update();
  } catch (const std::exception& e) {
    return make_error(ErrorCode::kFormat, where,
                      "cannot read the voxel data (truncated or corrupt?): " + itk_message(e),
                      "as many voxels as the header declares");
  }
  Volume v = itk_bridge::from_itk(reader->GetOutput(), source, kUmPerMm);
  if (auto r = check_geometry(v.geometry, where); !r) return r.error();
  return v;
}

}  // namespace detail

namespace {

std::string lower_ext(const fs::path& p) {
  std::string name = p.filename().string();
  std::transform(name.begin(), name.end(), name.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  for (const char* e : {".nii.gz", ".nrrd", ".nhdr", ".nii", ".mha", ".mhd", ".tiff", ".tif",
                        ".dcm", ".ima"}) {
    const std::string ext(e);
    if (name.size() > ext.size() && name.compare(name.size() - ext.size(), ext.size(), ext) == 0)
      return ext;
  }
  return p.extension().string();
}

Format format_from_extension(const fs::path& p) {
  const std::string e = lower_ext(p);
  if (e == ".nrrd" || e == ".nhdr") return Format::kNrrd;
  if (e == ".nii" || e == ".nii.gz") return Format::kNifti;
  if (e == ".mha" || e == ".mhd") return Format::kMeta;
  if (e == ".tif" || e == ".tiff") return Format::kTiff;
  if (e == ".dcm" || e == ".ima") return Format::kDicom;
  return Format::kAuto;
}

itk::ImageIOBase::Pointer make_io(Format f) {
  switch (f) {
    case Format::kNrrd: return itk::NrrdImageIO::New().GetPointer();
    case Format::kNifti: return itk::NiftiImageIO::New().GetPointer();
    case Format::kMeta: return itk::MetaImageIO::New().GetPointer();
    default: return nullptr;
  }
}

constexpr const char* kAccepted =
    "a DICOM series folder, .nrrd/.nhdr, .nii/.nii.gz, .mha/.mhd, a .tif/.tiff stack or a "
    "folder of numbered TIFF slices";

// Detached headers name their data files; both belong to the content hash.
std::vector<fs::path> detached_data_files(const fs::path& header, Format f) {
  std::vector<fs::path> out;
  std::ifstream in(header);
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::string value;
    if (f == Format::kMeta && line.rfind("ElementDataFile", 0) == 0) {
      value = line.substr(line.find('=') + 1);
    } else if (f == Format::kNrrd &&
               (line.rfind("data file:", 0) == 0 || line.rfind("datafile:", 0) == 0)) {
      value = line.substr(line.find(':') + 1);
    } else {
      continue;
    }
    value.erase(0, value.find_first_not_of(" \t"));
    value.erase(value.find_last_not_of(" \t") + 1);
    if (!value.empty() && value != "LOCAL" && value.find(' ') == std::string::npos &&
        value.rfind("LIST", 0) != 0) {
      out.push_back(header.parent_path() / value);
    }
    break;
  }
  return out;
}

}  // namespace

Expected<SourceInfo> inspect_source(const fs::path& path, const ReadOptions& options) {
  const std::string where = path.string();
  std::error_code ec;
  if (!fs::exists(path, ec)) {
    return make_error(ErrorCode::kNotFound, where, "no such file or folder", kAccepted);
  }
  SourceInfo info;
  if (fs::is_directory(path, ec)) {
    auto tiffs = detail::numbered_tiff_slices(path);
    if (!tiffs.empty()) {
      info.format = Format::kTiff;
      info.files = std::move(tiffs);
      return info;
    }
    auto series = detail::find_dicom_series(path, options.dicom_series);
    if (!series) return series.error();
    info.format = Format::kDicom;
    info.series_uid = series->uid;
    info.files = std::move(series->files);
    return info;
  }
  {
    std::ifstream probe(path, std::ios::binary);
    if (!probe) {
      return make_error(ErrorCode::kIo, where, "cannot open the file (permission denied?)",
                        "a readable file");
    }
  }
  Format f = format_from_extension(path);
  if (f == Format::kAuto && detail::looks_like_dicom(path)) f = Format::kDicom;
  if (f == Format::kAuto) {
    for (Format candidate : {Format::kNrrd, Format::kNifti, Format::kMeta}) {
      if (make_io(candidate)->CanReadFile(path.c_str())) {
        f = candidate;
        break;
      }
    }
  }
  switch (f) {
    case Format::kDicom: {
      // A single slice stands for its series.
      auto series = detail::find_dicom_series(path.parent_path(), options.dicom_series);
      if (!series) return series.error();
      info.format = Format::kDicom;
      info.series_uid = series->uid;
      info.files = std::move(series->files);
      return info;
    }
    case Format::kNrrd:
    case Format::kMeta: {
      info.format = f;
      info.files.push_back(path);
      for (auto& data : detached_data_files(path, f)) {
        // The non-throwing overload: a name the file system refuses (too long, say) is an
        // error here, not an exception (a volume_read fuzz finding).
        std::error_code ec;
        if (!fs::exists(data, ec)) {
          std::string name = data.string();
          if (name.size() > 200) name = name.substr(0, 200) + "...";
          return make_error(ErrorCode::kNotFound, where,
                            ec ? "the header names a data file that cannot be looked up (" +
                                     ec.message() + "): " + name
                               : "the header names a data file that does not exist: " + name,
                            "the detached data file beside its header");
        }
        info.files.push_back(std::move(data));
      }
      return info;
    }
    case Format::kNifti:
    case Format::kTiff:
      info.format = f;
      info.files.push_back(path);
      return info;
    case Format::kAuto:
      break;
  }
  return make_error(ErrorCode::kUnsupported, where, "unrecognised file format", kAccepted);
}

namespace {
bool has_dicom_preamble(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  char magic[4] = {};
  in.seekg(128);
  in.read(magic, 4);
  return in.gcount() == 4 && std::string(magic, 4) == "DICM";
}

Format guess_file_format(const fs::path& file) {
  const Format f = format_from_extension(file);
  if (f != Format::kAuto) return f;
  return has_dicom_preamble(file) ? Format::kDicom : Format::kAuto;
}
}  // namespace

Format guess_format(const fs::path& path) {
  std::error_code ec;
  if (!fs::is_directory(path, ec)) {
    return fs::is_regular_file(path, ec) ? guess_file_format(path) : Format::kAuto;
  }
  // As inspect_source decides: TIFF slices first, then a DICOM series.
  bool dicom = false;
  int looked = 0;
  for (const auto& entry : fs::directory_iterator(path, ec)) {
    if (!entry.is_regular_file(ec)) continue;
    const Format f = guess_file_format(entry.path());
    if (f == Format::kTiff) return Format::kTiff;
    dicom = dicom || f == Format::kDicom;
    if (++looked == kGuessFilesLooked) break;
  }
  return dicom ? Format::kDicom : Format::kAuto;
}

namespace {
/// Boodle's own check of a NRRD, MetaImage or NIfTI header and the memory budget, before ITK
/// parses the header or allocates (see header_check.hpp for why).
Expected<void> check_header(const fs::path& path, Format format, const ReadOptions& options) {
  auto facts = format == Format::kNrrd   ? detail::check_nrrd_header(path)
               : format == Format::kMeta ? detail::check_meta_header(path)
                                         : detail::check_nifti_header(path);
  if (!facts) return facts.error();
  return detail::check_memory_budget(*facts, path, options);
}
}  // namespace

Expected<Volume> read_volume(const fs::path& path, const ReadOptions& options,
                             Progress* progress) {
  auto source = inspect_source(path, options);
  if (!source) return source.error();
  Expected<Volume> result = make_error(ErrorCode::kInternal, path.string(), "not read");
  switch (source->format) {
    case Format::kDicom:
      result = detail::read_dicom_series({source->series_uid, source->files}, options, progress);
      break;
    case Format::kTiff:
      result = detail::read_tiff(source->files, options, progress);
      break;
    default: {
      if (auto r = check_header(path, source->format, options); !r) return r.error();
      auto io = make_io(source->format);
      if (!io->CanReadFile(path.c_str())) {
        return make_error(ErrorCode::kFormat, path.string(),
                          std::string("not a valid ") + to_string(source->format) +
                              " file (the header could not be parsed)",
                          std::string("a ") + to_string(source->format) + " header");
      }
      result = detail::read_itk_file(io.GetPointer(), path, progress);
      break;
    }
  }
  if (!result) return result;
  if (options.spacing_um) {
    const auto& s = *options.spacing_um;
    if ((s.array() <= 0.0).any()) {
      return make_error(ErrorCode::kInvalidArgument, "--spacing", "spacing must be positive",
                        "three positive lengths");
    }
    result->geometry.spacing_um = s;
  }
  return result;
}

namespace {

/// Writes `image` to `path` through the ITK image IO of format `f`.
template <class Image>
Expected<void> write_image(const Image* image, const fs::path& path, Format f, bool compress) {
  auto writer = itk::ImageFileWriter<Image>::New();
  writer->SetImageIO(make_io(f));
  writer->SetFileName(path.string());
  writer->SetInput(image);
  writer->SetUseCompression(compress);
  try {
    writer->Update();
  } catch (const std::exception& e) {
    return make_error(ErrorCode::kIo, path.string(), "cannot write: " + detail::itk_message(e));
  }
  return ok();
}

template <class T>
Expected<void> write_typed(const Volume& v, const fs::path& path, Format f, bool compress) {
  using Image = itk::Image<T, 3>;
  auto image = Image::New();
  itk_bridge::apply_geometry(image.GetPointer(), v.geometry, 1.0 / kUmPerMm);
  image->Allocate();
  T* out = image->GetBufferPointer();
  for (std::size_t i = 0; i < v.values.size(); ++i) {
    float x = v.values[i];
    if constexpr (std::is_integral_v<T>) {
      x = std::clamp(x, static_cast<float>(std::numeric_limits<T>::lowest()),
                     static_cast<float>(std::numeric_limits<T>::max()));
      x = std::round(x);
    }
    out[i] = static_cast<T>(x);
  }
  return write_image(image.GetPointer(), path, f, compress);
}

}  // namespace

Expected<void> write_volume(const Volume& v, const fs::path& path, const WriteOptions& options) {
  if (v.values.size() != static_cast<std::size_t>(v.geometry.voxel_count())) {
    return make_error(ErrorCode::kInvalidArgument, path.string(),
                      "volume holds " + std::to_string(v.values.size()) + " values",
                      std::to_string(v.geometry.voxel_count()) + " values for its grid");
  }
  Format f = options.format == Format::kAuto ? format_from_extension(path) : options.format;
  if (f == Format::kAuto) {
    return make_error(ErrorCode::kInvalidArgument, path.string(),
                      "cannot tell the format from the file name",
                      ".nrrd, .nii, .nii.gz, .mha, .tif or a DICOM format option");
  }
  if (f == Format::kDicom) return detail::write_dicom_series(v, path, options);
  if (options.gantry_tilt_deg != 0.0) {
    return make_error(ErrorCode::kInvalidArgument, path.string(),
                      std::string("a gantry tilt for a ") + to_string(f) + " file",
                      "a gantry tilt only for a DICOM series");
  }
  if (f == Format::kTiff) return detail::write_tiff(v, path, options.pixel_type);
  switch (options.pixel_type) {
    case PixelType::kUInt8: return write_typed<std::uint8_t>(v, path, f, options.compress);
    case PixelType::kInt8: return write_typed<std::int8_t>(v, path, f, options.compress);
    case PixelType::kUInt16: return write_typed<std::uint16_t>(v, path, f, options.compress);
    case PixelType::kInt16: return write_typed<std::int16_t>(v, path, f, options.compress);
    case PixelType::kUInt32: return write_typed<std::uint32_t>(v, path, f, options.compress);
    case PixelType::kInt32: return write_typed<std::int32_t>(v, path, f, options.compress);
    case PixelType::kFloat64: return write_typed<double>(v, path, f, options.compress);
    case PixelType::kFloat32: break;
  }
  return write_typed<float>(v, path, f, options.compress);
}

Expected<void> write_labels(const LabelVolume& labels, const fs::path& path) {
  const Format f = format_from_extension(path);
  if (f != Format::kNrrd && f != Format::kNifti && f != Format::kMeta) {
    return make_error(ErrorCode::kInvalidArgument, path.string(), "unsupported label map format",
                      ".nrrd, .nii, .nii.gz or .mha");
  }
  auto image = itk_bridge::to_itk(labels, 1.0 / kUmPerMm);
  return write_image(image.GetPointer(), path, f, true);
}

namespace {

/// A NRRD of one 3D scalar grid of component type `component` read straight into `values` (no
/// copy through an ITK image; NrrdIO inflates a gzip body into it too), with its geometry in µm.
/// False when the file is another kind of NRRD (the caller reads it the general way); errors for
/// a header or body ITK cannot read. The header has passed check_header.
template <class T>
Expected<bool> read_nrrd_into(const fs::path& path, itk::IOComponentEnum component,
                              Geometry* geometry, std::vector<T>* values) {
  auto io = itk::NrrdImageIO::New();
  try {
    io->SetFileName(path.string());
    io->ReadImageInformation();
    if (io->GetNumberOfDimensions() != 3 || io->GetNumberOfComponents() != 1 ||
        io->GetComponentType() != component)
      return false;
    itk::ImageIORegion region(3);
    for (unsigned d = 0; d < 3; ++d) {
      geometry->size[d] = static_cast<std::int64_t>(io->GetDimensions(d));
      geometry->spacing_um[d] = io->GetSpacing(d) * kUmPerMm;
      geometry->origin_um[d] = io->GetOrigin(d) * kUmPerMm;
      // As itk::ImageFileReader fills an image's direction: column d is axis d's direction.
      for (unsigned e = 0; e < 3; ++e) geometry->direction(e, d) = io->GetDirection(d)[e];
      region.SetSize(d, io->GetDimensions(d));
    }
    values->resize(static_cast<std::size_t>(geometry->voxel_count()));
    io->SetIORegion(region);
    io->Read(values->data());
  } catch (const std::exception& e) {
    return make_error(ErrorCode::kFormat, path.string(),
                      "cannot read the grid: " + detail::itk_message(e),
                      "a NRRD grid as Boodle stores it");
  }
  return true;
}

}  // namespace

Expected<Volume> read_stored_volume(const fs::path& path) {
  if (format_from_extension(path) == Format::kNrrd) {
    if (auto r = check_header(path, Format::kNrrd, {}); !r) return r.error();
    Volume v;
    auto read = read_nrrd_into(path, itk::IOComponentEnum::FLOAT, &v.geometry, &v.values);
    if (!read) return read.error();
    if (*read) {
      if (auto r = detail::check_geometry(v.geometry, path.string()); !r) return r.error();
      return v;
    }
  }
  return read_volume(path);
}

Expected<LabelVolume> read_labels(const fs::path& path) {
  const Format f = format_from_extension(path);
  auto io = make_io(f);
  if (!io) {
    return make_error(ErrorCode::kUnsupported, path.string(), "unsupported label map format",
                      ".nrrd, .nii, .nii.gz or .mha");
  }
  // Label maps are the project's own blobs, but a damaged project must not crash ITK either.
  if (auto r = check_header(path, f, {}); !r) return r.error();
  if (f == Format::kNrrd) {
    LabelVolume v;
    auto read = read_nrrd_into(path, itk::IOComponentEnum::UCHAR, &v.geometry, &v.labels);
    if (!read) return read.error();
    if (*read) return v;
  }
  auto reader = itk::ImageFileReader<LabelImage>::New();
  reader->SetImageIO(io);
  reader->SetFileName(path.string());
  try {
    reader->Update();
  } catch (const std::exception& e) {
    return make_error(ErrorCode::kFormat, path.string(),
                      "cannot read the label map: " + detail::itk_message(e));
  }
  return itk_bridge::from_itk(reader->GetOutput(), kUmPerMm);
}

}  // namespace boodle::volume
