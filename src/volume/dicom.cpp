// DICOM series: discovery, geometry checks (gantry tilt, uneven slices), reading and writing.
#include <gdcmScanner.h>
#include <gdcmUIDGenerator.h>
#include <itkGDCMImageIO.h>
#include <itkGDCMSeriesFileNames.h>
#include <itkImageFileReader.h>
#include <itkImageSeriesReader.h>
#include <itkImageSeriesWriter.h>
#include <itkMetaDataObject.h>
#include <itkNumericSeriesFileNames.h>

#include <cmath>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "boodle/core/units.hpp"
#include "detail.hpp"
#include "header_check.hpp"
#include "itk_bridge.hpp"

namespace boodle::volume::detail {
namespace {

Eigen::Vector3d parse_triplet(const char* text, bool* okay) {
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  *okay = false;
  if (text == nullptr) return v;
  std::string s(text);
  for (char& c : s) {
    if (c == '\\') c = ' ';
  }
  std::istringstream in(s);
  in >> v[0] >> v[1] >> v[2];
  *okay = !in.fail();
  return v;
}

bool parse_orientation(const char* text, Eigen::Vector3d* row, Eigen::Vector3d* col) {
  if (text == nullptr) return false;
  std::string s(text);
  for (char& c : s) {
    if (c == '\\') c = ' ';
  }
  std::istringstream in(s);
  in >> (*row)[0] >> (*row)[1] >> (*row)[2] >> (*col)[0] >> (*col)[1] >> (*col)[2];
  return !in.fail();
}

// Real series sometimes have tilted gantries or missing slices. ITK would read them onto a
// regular, untilted grid and silently misplace every voxel, so refuse them.
Expected<void> check_slice_geometry(const DicomSeries& series) {
  if (series.files.size() < 2) return ok();
  const gdcm::Tag ipp(0x0020, 0x0032);
  const gdcm::Tag iop(0x0020, 0x0037);
  gdcm::Scanner scanner;
  scanner.AddTag(ipp);
  scanner.AddTag(iop);
  std::vector<std::string> names;
  names.reserve(series.files.size());
  for (const auto& f : series.files) names.push_back(f.string());
  if (!scanner.Scan(names)) return ok();  // the reader reports unreadable files
  Eigen::Vector3d row, col;
  if (!parse_orientation(scanner.GetValue(names.front().c_str(), iop), &row, &col)) return ok();
  const Eigen::Vector3d normal = row.cross(col).normalized();
  std::vector<Eigen::Vector3d> positions;
  for (const auto& n : names) {
    bool okay = false;
    const Eigen::Vector3d p = parse_triplet(scanner.GetValue(n.c_str(), ipp), &okay);
    if (!okay) return ok();  // no positions: let ITK use its defaults
    positions.push_back(p);
  }
  const std::string where = series.files.front().parent_path().string();
  double min_gap = 1e300, max_gap = 0.0;
  for (std::size_t i = 1; i < positions.size(); ++i) {
    const Eigen::Vector3d d = positions[i] - positions[i - 1];
    const double along = d.dot(normal);
    const double across = (d - along * normal).norm();
    if (std::abs(along) < 1e-6) {
      return make_error(ErrorCode::kFormat, where,
                        "two slices share the same position (" + names[i] + ")",
                        "one slice per position along the slice normal");
    }
    if (across > 1e-3 * std::abs(along) + 1e-4) {
      const double tilt_deg = std::atan2(across, std::abs(along)) * 180.0 / M_PI;
      std::ostringstream m;
      m << std::fixed << std::setprecision(1) << "gantry tilt of " << tilt_deg
        << " degrees: slices are shifted across the slice plane";
      return make_error(ErrorCode::kUnsupported, where, m.str(),
                        "slices stacked along the slice normal; resample the series first (e.g. "
                        "3D Slicer or dcm2niix)");
    }
    min_gap = std::min(min_gap, std::abs(along));
    max_gap = std::max(max_gap, std::abs(along));
  }
  if (max_gap > min_gap * 1.01 + 1e-4) {
    std::ostringstream m;
    m << std::setprecision(4) << "slice spacing varies from " << min_gap << " to " << max_gap
      << " mm (missing slices?)";
    return make_error(ErrorCode::kUnsupported, where, m.str(), "evenly spaced slices");
  }
  return ok();
}

/// Rows, Columns, BitsAllocated, SamplesPerPixel and NumberOfFrames of the series' first
/// slice, checked (GDCM's scanner reads only these tags), then the whole series held to the
/// memory budget before ITK allocates it.
Expected<void> check_dicom_header(const DicomSeries& series, const ReadOptions& options) {
  const gdcm::Tag rows(0x0028, 0x0010), columns(0x0028, 0x0011), bits(0x0028, 0x0100),
      samples(0x0028, 0x0002), frames(0x0028, 0x0008);
  gdcm::Scanner scanner;
  for (const auto& tag : {rows, columns, bits, samples, frames}) scanner.AddTag(tag);
  const std::string first = series.files.front().string();
  if (!scanner.Scan({first})) return ok();  // the reader reports an unreadable file
  const auto value = [&](const gdcm::Tag& tag, std::uint64_t fallback) -> std::uint64_t {
    const char* text = scanner.GetValue(first.c_str(), tag);
    if (text == nullptr) return fallback;
    std::string_view t(text);
    t = t.substr(0, t.find('\\'));  // the first of several values
    while (!t.empty() && t.back() == ' ') t.remove_suffix(1);
    while (!t.empty() && t.front() == ' ') t.remove_prefix(1);
    return parse_count(t).value_or(0);
  };
  const std::uint64_t r = value(rows, 0), c = value(columns, 0), b = value(bits, 16),
                      spp = value(samples, 1), n = value(frames, 1);
  const auto refuse = [&](const char* field, std::uint64_t held, const char* expected) {
    return make_error(ErrorCode::kFormat, first,
                      std::string("DICOM ") + field + " is " + std::to_string(held), expected);
  };
  if (r == 0 || r > kMaxAxisVoxels) return refuse("Rows (0028,0010)", r, "1 to 2^20 rows");
  if (c == 0 || c > kMaxAxisVoxels) return refuse("Columns (0028,0011)", c, "1 to 2^20 columns");
  if (b != 8 && b != 16 && b != 32 && b != 64)
    return refuse("BitsAllocated (0028,0100)", b, "8, 16, 32 or 64");
  if (spp == 0 || spp > kMaxComponents)
    return refuse("SamplesPerPixel (0028,0002)", spp, "1 (a grey value per pixel)");
  if (n == 0 || n > kMaxAxisVoxels)
    return refuse("NumberOfFrames (0028,0008)", n, "1 to 2^20 frames");
  HeaderFacts facts;
  facts.size = {c, r, static_cast<std::uint64_t>(series.files.size()) * n};
  facts.components = spp;
  facts.bytes_per_component = b / 8;
  return check_memory_budget(facts, series.files.front().parent_path(), options);
}

}  // namespace

bool looks_like_dicom(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  char magic[4] = {};
  in.seekg(128);
  in.read(magic, 4);
  if (in.gcount() == 4 && std::string(magic, 4) == "DICM") return true;
  auto io = itk::GDCMImageIO::New();
  return io->CanReadFile(file.c_str());
}

Expected<DicomSeries> find_dicom_series(const fs::path& folder, const std::string& wanted_uid) {
  const std::string where = folder.string();
  auto names = itk::GDCMSeriesFileNames::New();
  names->SetUseSeriesDetails(true);
  names->SetRecursive(false);
  std::vector<std::string> uids;
  try {
    names->SetDirectory(folder.string());
    uids = names->GetSeriesUIDs();
  } catch (const std::exception& e) {
    return make_error(ErrorCode::kFormat, where, "cannot scan for DICOM files: " + itk_message(e));
  }
  if (uids.empty()) {
    return make_error(ErrorCode::kFormat, where,
                      "the folder holds no DICOM series and no numbered TIFF slices",
                      "a DICOM series folder or a folder of .tif slices");
  }
  // With series details GDCM appends extra fields to the SeriesInstanceUID; match on the prefix.
  std::vector<std::string> matching;
  for (const auto& uid : uids) {
    if (wanted_uid.empty() || uid.rfind(wanted_uid, 0) == 0) matching.push_back(uid);
  }
  if (matching.empty()) {
    std::string list;
    for (const auto& uid : uids) list += (list.empty() ? "" : ", ") + uid;
    return make_error(ErrorCode::kNotFound, where, "no DICOM series matches '" + wanted_uid + "'",
                      "one of: " + list);
  }
  if (matching.size() > 1) {
    std::string list;
    for (const auto& uid : matching) {
      list += (list.empty() ? "" : "; ") + uid + " (" +
              std::to_string(names->GetFileNames(uid).size()) + " files)";
    }
    return make_error(ErrorCode::kInvalidArgument, where,
                      "the folder holds " + std::to_string(matching.size()) +
                          " DICOM series: " + list,
                      "--dicom-series UID to choose one");
  }
  DicomSeries series;
  series.uid = matching.front();
  for (const auto& f : names->GetFileNames(series.uid)) series.files.emplace_back(f);
  if (series.files.size() < 2) {
    return make_error(ErrorCode::kUnsupported, where,
                      "DICOM series " + series.uid + " has a single slice (a 2D image)",
                      "a 3D series of at least 2 slices");
  }
  return series;
}

Expected<Volume> read_dicom_series(const DicomSeries& series, const ReadOptions& options,
                                   Progress* progress) {
  if (auto r = check_dicom_header(series, options); !r) return r.error();
  if (auto r = check_slice_geometry(series); !r) return r.error();
  using Reader = itk::ImageSeriesReader<itk_bridge::FloatImage>;
  auto io = itk::GDCMImageIO::New();
  auto reader = Reader::New();
  reader->SetImageIO(io);
  std::vector<std::string> names;
  for (const auto& f : series.files) names.push_back(f.string());
  reader->SetFileNames(names);
  try {
    reader->Update();
  } catch (const std::exception& e) {
    return make_error(ErrorCode::kFormat, series.files.front().parent_path().string(),
                      "cannot read DICOM series " + series.uid + ": " + itk_message(e),
                      "readable DICOM slices of one size");
  }
  if (progress) progress->update(1.0);
  // GDCM applies RescaleSlope/Intercept when the output is float, so values are in HU for CT.
  Volume v = itk_bridge::from_itk(reader->GetOutput(), pixel_type_of(io->GetComponentType()),
                                  kUmPerMm);
  if (auto r = check_geometry(v.geometry, series.files.front().string()); !r) return r.error();
  return v;
}

namespace {

using DicomPixel = std::int16_t;  // CT convention: signed 16 bit
using DicomImage = itk::Image<DicomPixel, 3>;

/// The values as stored = value - intercept in int16, with the intercept that makes uint16-range
/// data fit.
struct StoredSlices {
  DicomImage::Pointer image;
  double intercept = 0.0;
};

Expected<StoredSlices> stored_values(const Volume& v, const fs::path& folder) {
  StoredSlices out;
  out.image = DicomImage::New();
  itk_bridge::apply_geometry(out.image.GetPointer(), v.geometry, 1.0 / kUmPerMm);
  out.image->Allocate();
  float lo = 0.0f, hi = 0.0f;
  if (!v.values.empty()) {
    const auto [mn, mx] = std::minmax_element(v.values.begin(), v.values.end());
    lo = *mn;
    hi = *mx;
  }
  out.intercept = (hi > 32767.0f || lo < -32768.0f) ? std::floor(lo) : 0.0;
  if (hi - out.intercept > 32767.0) {
    return make_error(ErrorCode::kInvalidArgument, folder.string(),
                      "grey values span more than 16 bits", "a range of at most 65535");
  }
  DicomPixel* stored = out.image->GetBufferPointer();
  for (std::size_t i = 0; i < v.values.size(); ++i) {
    stored[i] = static_cast<DicomPixel>(std::lround(v.values[i] - out.intercept));
  }
  return out;
}

/// DICOM decimal strings: 10 significant digits.
std::string decimal(double x) {
  std::ostringstream s;
  s << std::setprecision(10) << x;
  return s.str();
}

/// The CT header of every slice: one study, series and frame of reference; each slice's position,
/// and the grid's orientation, spacing and rescale intercept.
std::vector<itk::MetaDataDictionary> slice_headers(const Geometry& g, double intercept) {
  gdcm::UIDGenerator uid;
  const std::string study = uid.Generate();
  const std::string series = uid.Generate();
  const std::string frame = uid.Generate();
  std::vector<itk::MetaDataDictionary> dicts(static_cast<std::size_t>(g.size[2]));
  const Eigen::Vector3d row = g.direction.col(0), col = g.direction.col(1);
  for (std::int64_t k = 0; k < g.size[2]; ++k) {
    auto& d = dicts[static_cast<std::size_t>(k)];
    const Eigen::Vector3d p = g.index_to_world({0.0, 0.0, static_cast<double>(k)}) / kUmPerMm;
    auto set = [&d](const char* tag, const std::string& value) {
      itk::EncapsulateMetaData<std::string>(d, tag, value);
    };
    set("0008|0016", "1.2.840.10008.5.1.4.1.1.2");  // CT Image Storage
    set("0008|0018", uid.Generate());
    set("0008|0060", "CT");
    set("0028|0004", "MONOCHROME2");
    set("0008|0008", "DERIVED\\SECONDARY\\AXIAL");
    set("0010|0010", "Boodle^Phantom");
    set("0010|0020", "BOODLE");
    set("0020|000d", study);
    set("0020|000e", series);
    set("0020|0052", frame);
    set("0020|0013", std::to_string(k + 1));
    set("0020|0032", decimal(p[0]) + "\\" + decimal(p[1]) + "\\" + decimal(p[2]));
    set("0020|0037", decimal(row[0]) + "\\" + decimal(row[1]) + "\\" + decimal(row[2]) + "\\" +
                         decimal(col[0]) + "\\" + decimal(col[1]) + "\\" + decimal(col[2]));
    // PixelSpacing is row spacing (between rows, along j) then column spacing (along i).
    set("0028|0030",
        decimal(g.spacing_um[1] / kUmPerMm) + "\\" + decimal(g.spacing_um[0] / kUmPerMm));
    set("0018|0050", decimal(g.spacing_um[2] / kUmPerMm));
    set("0018|0088", decimal(g.spacing_um[2] / kUmPerMm));
    set("0028|1052", decimal(intercept));
    set("0028|1053", "1");
  }
  return dicts;
}

}  // namespace

Expected<void> write_dicom_series(const Volume& v, const fs::path& folder, PixelType type) {
  std::error_code ec;
  fs::create_directories(folder, ec);
  if (ec) {
    return make_error(ErrorCode::kIo, folder.string(), "cannot create folder: " + ec.message());
  }
  (void)type;
  auto stored = stored_values(v, folder);
  if (!stored) return stored.error();
  auto dicts = slice_headers(v.geometry, stored->intercept);
  std::vector<itk::MetaDataDictionary*> dict_ptrs;
  std::vector<std::string> names;
  for (std::size_t k = 0; k < dicts.size(); ++k) {
    dict_ptrs.push_back(&dicts[k]);
    std::ostringstream name;
    name << "slice" << std::setw(4) << std::setfill('0') << k << ".dcm";
    names.push_back((folder / name.str()).string());
  }
  auto io = itk::GDCMImageIO::New();
  io->KeepOriginalUIDOn();
  auto writer = itk::ImageSeriesWriter<DicomImage, itk::Image<DicomPixel, 2>>::New();
  writer->SetInput(stored->image);
  writer->SetImageIO(io);
  writer->SetFileNames(names);
  writer->SetMetaDataDictionaryArray(&dict_ptrs);
  try {
    writer->Update();
  } catch (const std::exception& e) {
    return make_error(ErrorCode::kIo, folder.string(),
                      "cannot write the DICOM series: " + itk_message(e));
  }
  return ok();
}

}  // namespace boodle::volume::detail
